/* encode: the shared JSON encoders of the endpoints (api/encode.h). */
#include "encode.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

const char *const api_method_names[] = {"exact", "bvi", "cbvi", NULL};

json_t *api_real(double v)
{
    return isfinite(v) ? json_real(v) : NULL;
}

json_t *api_real_array(const double *v, size_t n)
{
    json_t *a = json_array();
    if (!a)
        return NULL;
    for (size_t i = 0; i < n; i++) {
        json_t *x = api_real(v[i]);
        if (!x || json_array_append_new(a, x) != 0) {
            json_decref(a);
            return NULL;
        }
    }
    return a;
}

json_t *api_xytheta_json(json_t *x, json_t *y, json_t *theta)
{
    if (!x || !y || !theta) {
        json_decref(x);
        json_decref(y);
        json_decref(theta);
        return NULL;
    }
    return json_pack("{s:o, s:o, s:o}", "x", x, "y", y, "theta", theta);
}

json_t *api_pose_json(const double g[3])
{
    return api_xytheta_json(api_real(g[0]), api_real(g[1]), api_real(g[2]));
}

json_t *api_real_or_null(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

json_t *api_pair_or_null(const double v[2])
{
    if (!isfinite(v[0]) || !isfinite(v[1]))
        return json_null();
    return json_pack("[f,f]", v[0], v[1]);
}

json_t *api_pose_or_null(const double g[3])
{
    return json_pack("{s:o, s:o, s:o}", "x", api_real_or_null(g[0]), "y",
                     api_real_or_null(g[1]), "theta", api_real_or_null(g[2]));
}

json_t *api_methods_json(unsigned methods)
{
    json_t *a = json_array();
    for (int k = 0; a && api_method_names[k]; k++)
        if ((methods & (1u << k)) &&
            json_array_append_new(a, json_string(api_method_names[k])) != 0) {
            json_decref(a);
            return NULL;
        }
    return a;
}

json_t *api_frame_options_json(const api_frame_req_t *frame)
{
    return json_pack("{s:{s:[f,f],s:[f,f]},s:I}", "region", "phi1", frame->region[0][0],
                     frame->region[0][1], "phi2", frame->region[1][0], frame->region[1][1],
                     "grid", (json_int_t)frame->grid);
}

int api_put(json_t *o, const char *key, json_t *v, api_error_t *err)
{
    if (!v || json_object_set_new(o, key, v) != 0)
        return api_error_set(err, API_PROBLEM_INTERNAL, NULL,
                             "cannot encode \"%s\" (non-finite value?)", key);
    return 1;
}

int api_set(json_t *o, const char *key, json_t *v)
{
    return v && json_object_set_new(o, key, v) == 0;
}
