/* optimal_gait_efficiency: the "efficiency" and "pareto" objectives of
 * POST /v1/optimal-gait (api/optimal_gait.c dispatches to them). */
#ifndef API_OPTIMAL_GAIT_EFFICIENCY_H
#define API_OPTIMAL_GAIT_EFFICIENCY_H

#include <jansson.h>

#include "api.h"

/* The tag both request structs start with (0: displacement). */
#define API_OG_KIND_DISPLACEMENT 0
#define API_OG_KIND_EFFICIENCY 1

/* Members that belong to these objectives only, for the displacement
 * objective's 422 (NULL-terminated). */
extern const char *const api_og_efficiency_only_members[];

void *api_og_efficiency_parse(const json_t *body, const char *objective, json_t **canonical,
                              api_error_t *err);
/* The answer as JSON text (malloc'd, *len set), its "version" member
 * `version`; NULL with err filled. */
char *api_og_efficiency_run_text(const void *req, const api_ctx_t *ctx, const char *version,
                                 size_t *len, api_error_t *err);
void api_og_efficiency_free(void *req);

#endif
