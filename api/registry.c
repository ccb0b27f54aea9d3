/* registry: the one list of endpoints the server routes to.  Each endpoint
 * lives in its own file and exports one api_endpoint_t. */
#include <string.h>

#include "api.h"

/* Each endpoint file defines one of these, named api_<name>_endpoint after
 * its metrics name; add a line per endpoint. */
/* ENDPOINT DECLARATIONS (one per line) */
extern const api_endpoint_t api_models_endpoint;
extern const api_endpoint_t api_connection_endpoint;
extern const api_endpoint_t api_displacement_endpoint;
extern const api_endpoint_t api_sweep_endpoint;
extern const api_endpoint_t api_height_functions_endpoint;
extern const api_endpoint_t api_optimal_gait_endpoint;

const api_endpoint_t *const api_endpoints[] = {
    /* ENDPOINT LIST (one per line) */
    &api_models_endpoint,
    &api_connection_endpoint,
    &api_displacement_endpoint,
    &api_sweep_endpoint,
    &api_height_functions_endpoint,
    &api_optimal_gait_endpoint,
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
