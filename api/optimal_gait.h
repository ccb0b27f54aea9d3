/* optimal_gait: what other API files use of a parsed /v1/optimal-gait
 * request (api/continuation.c follows its extremals over a parameter). */
#ifndef API_OPTIMAL_GAIT_H
#define API_OPTIMAL_GAIT_H

#include <jansson.h>

#include "api.h"
#include "model.h"
#include "pmp.h"

/* The model (and its canonical JSON, a new reference) and the shooting
 * request of a request parsed by api_optimal_gait_endpoint.parse. */
void api_optimal_gait_problem(const void *req, gd_model_t *model, json_t **model_json,
                              gd_pmp_req_t *pmp);

/* What both objectives of the endpoint read alike (api/optimal_gait.c and
 * api/optimal_gait_efficiency.c): "model", whose outer links must be equal
 * (the 422 on /model/links begins with `needs`, what needs them and its
 * verb: "the symmetric gaits need"), and "bound" in
 * (0, GD_PMP_MAX_ANGLE] (*bound is left alone when it is absent or null:
 * no bound).  0 with err filled. */
int api_og_model_bound_parse(const json_t *body, const char *needs, gd_model_t *model,
                             json_t **model_json, double *bound, api_error_t *err);
/* The bound as the request's canonical form and the answers echo it: the
 * number, or null for none (0). */
json_t *api_og_bound_json(double bound);

#endif
