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

#endif
