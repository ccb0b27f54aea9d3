/* encode: the JSON pieces several endpoints answer with, written once so
 * that one thing reads the same in every answer.
 *
 * Two rules for a value that is not finite: the api_real family returns
 * NULL (the caller answers 500 instead of a 200 with NaN in it), the
 * _or_null family writes JSON null where a quantity does not exist (a
 * failed shooting's residual, an arc that has no exit). */
#ifndef API_ENCODE_H
#define API_ENCODE_H

#include <jansson.h>
#include <stddef.h>

#include "api.h"
#include "frame.h"

/* A finite real, NULL otherwise; an array of them, NULL if any is not. */
json_t *api_real(double v);
json_t *api_real_array(const double *v, size_t n);
/* {"x", "y", "theta"} of an SE(2) displacement, NULL on a non-finite entry. */
json_t *api_pose_json(const double g[3]);
/* {"x": x, "y": y, "theta": theta}, taking over the three references; NULL
 * (all three released) when any is NULL. */
json_t *api_xytheta_json(json_t *x, json_t *y, json_t *theta);

/* A finite real, else null; [a, b] of two finite reals, else null;
 * {"x", "y", "theta"} with null for each non-finite entry. */
json_t *api_real_or_null(double v);
json_t *api_pair_or_null(const double v[2]);
json_t *api_pose_or_null(const double g[3]);

/* The integration methods of a displacement (core/displacement.h) by name,
 * in their fixed order: bit 0 "exact", bit 1 "bvi", bit 2 "cbvi". */
extern const char *const api_method_names[];   /* NULL-terminated */
json_t *api_methods_json(unsigned methods);

/* "frame_options" of a minimum-perturbation frame as the request's
 * canonical form and every answer echo it:
 * {"region": {"phi1": [lo, hi], "phi2": [lo, hi]}, "grid": n}. */
json_t *api_frame_options_json(const api_frame_req_t *frame);

/* o[key] = v (v's reference is taken over).  v NULL, or the set failing,
 * is a 500 naming the key ("non-finite value?") and returns 0, so answers
 * are built as a chain of api_put(...) && api_put(...). */
int api_put(json_t *o, const char *key, json_t *v, api_error_t *err);
/* The same without an error: 1 when set. */
int api_set(json_t *o, const char *key, json_t *v);

#endif
