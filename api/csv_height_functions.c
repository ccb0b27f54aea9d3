/* csv_height_functions: the CSV layout of POST /v1/height-functions (its
 * endpoint's csv hook, registered in api/height_functions.c): one row per
 * grid node, phi2 rows in order and phi1 within each, the columns phi1,
 * phi2, then H_<c> for each component answered, in the answer's (the
 * request's) order. */
#include <stdio.h>
#include <stdlib.h>

#include "api.h"

int api_height_functions_csv(const json_t *request, const json_t *ans, api_csv_t *csv);

int api_height_functions_csv(const json_t *request, const json_t *ans, api_csv_t *csv)
{
    const json_t *p1 = json_object_get(ans, "phi1"), *p2 = json_object_get(ans, "phi2");
    const json_t *h = json_object_get(ans, "height");
    if (!json_is_array(p1) || !json_is_array(p2) || !json_is_object(h))
        return -1;
    size_t n1 = json_array_size(p1), n2 = json_array_size(p2), nc = json_object_size(h);
    const json_t **comp = calloc(nc ? nc : 1, sizeof *comp);
    if (!comp)
        return -1;
    int rc = 0;
    api_csv_text(csv, "phi1");
    api_csv_text(csv, "phi2");
    size_t k = 0;
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)h, key, v) {
        if (json_array_size(v) != n2)
            rc = -1;
        comp[k++] = v;
        char name[32];
        snprintf(name, sizeof name, "H_%s", key);
        api_csv_text(csv, name);
    }
    api_csv_end_row(csv);
    for (size_t j = 0; rc == 0 && j < n2; j++) {
        for (size_t c = 0; c < nc; c++)
            if (json_array_size(json_array_get(comp[c], j)) != n1)
                rc = -1;
        for (size_t i = 0; rc == 0 && i < n1; i++) {
            rc |= api_csv_number(csv, json_array_get(p1, i));
            rc |= api_csv_number(csv, json_array_get(p2, j));
            for (size_t c = 0; c < nc; c++)
                rc |= api_csv_number(csv, json_array_get(json_array_get(comp[c], j), i));
            api_csv_end_row(csv);
        }
    }
    free(comp);
    return rc;
}
