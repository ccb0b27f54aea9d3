/* registry: the one list of endpoints the server routes to.  Each endpoint
 * lives in its own file and exports one api_endpoint_t. */
#include <string.h>

#include "api.h"

/* Each endpoint file defines one of these; add a line per endpoint. */
/* ENDPOINT DECLARATIONS (one per line) */
extern const api_endpoint_t api_models_endpoint;
extern const api_endpoint_t api_connection_endpoint;
extern const api_endpoint_t api_endpoint_displacement;
extern const api_endpoint_t api_endpoint_sweep;
extern const api_endpoint_t api_height_functions;
extern const api_endpoint_t api_endpoint_optimal_gait;

const api_endpoint_t *const api_endpoints[] = {
    /* ENDPOINT LIST (one per line) */
    &api_models_endpoint,
    &api_connection_endpoint,
    &api_endpoint_displacement,
    &api_endpoint_sweep,
    &api_height_functions,
    &api_endpoint_optimal_gait,
    NULL
};

const api_endpoint_t *api_find(const char *method, const char *path, int *path_known)
{
    if (path_known)
        *path_known = 0;
    for (size_t i = 0; api_endpoints[i]; i++) {
        if (strcmp(api_endpoints[i]->path, path) != 0)
            continue;
        if (path_known)
            *path_known = 1;
        if (strcmp(api_endpoints[i]->method, method) == 0)
            return api_endpoints[i];
    }
    return NULL;
}
