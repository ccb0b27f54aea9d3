/* gait_json: the "gait" JSON object <-> core gd_gait_t.
 *
 *   {"type": "circle", "amplitude", "center", "direction", "phase"}
 *   {"type": "ellipse", "radii", "rotation", "center", "direction", "phase"}
 *   {"type": "square", "half_width", "center", "direction"}
 *   {"type": "fourier", "phi1": {"a0", "cos", "sin"}, "phi2": {...}}
 *   {"type": "polyline", "points": [[phi1, phi2], ...], "interpolation": "linear"|"spline"}
 * Defaults: center [0, 0], direction "ccw", phase 0, rotation 0, a0 0,
 * cos/sin [], interpolation "linear". */
#ifndef API_GAIT_JSON_H
#define API_GAIT_JSON_H

#include <jansson.h>

#include "api.h"
#include "displacement.h"
#include "gait.h"

/* Parse and validate body member `name` ("gait") into *out (prepared; free
 * with gd_gait_free).  Errors are 422 naming the field ("/gait/points/3").
 * *canonical (may be NULL) receives the gait with every default filled. */
int api_gait_parse(const json_t *body, const char *name, gd_gait_t *out, json_t **canonical,
                   api_error_t *err);
/* Parse a gait object that sits at JSON pointer `path`. */
int api_gait_parse_value(const json_t *gait, const char *path, gd_gait_t *out,
                         json_t **canonical, api_error_t *err);
/* The gait as the same JSON (NULL on a non-finite value). */
json_t *api_gait_to_json(const gd_gait_t *gait);

/* Shared by POST /v1/displacement and POST /v1/sweep (api/displacement.c). */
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
