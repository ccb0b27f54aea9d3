/* displacement_options: the request members POST /v1/displacement and
 * POST /v1/sweep share ("methods", "tolerance"), parsed and encoded by
 * api/displacement.c. */
#ifndef API_DISPLACEMENT_OPTIONS_H
#define API_DISPLACEMENT_OPTIONS_H

#include <jansson.h>

#include "api.h"
#include "displacement.h" /* core: gd_disp_tol_t */

/* "methods": non-empty array of "exact", "bvi", "cbvi" -> bits 1, 2, 4;
 * absent -> dflt.  Errors name "/methods/i". */
int api_displacement_parse_methods(const json_t *body, unsigned dflt, unsigned *out,
                                   api_error_t *err);
/* "tolerance": {"rtol", "atol"}, each in (0, 1e-3], raised to the floors
 * of core/displacement.h; absent -> defaults.  *tol is what is used. */
int api_displacement_parse_tolerance(const json_t *body, gd_disp_tol_t *tol, api_error_t *err);
/* The tolerances used, for answers and cache keys. */
json_t *api_displacement_tolerance_json(const gd_disp_tol_t *tol);

#endif
