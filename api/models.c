/* GET /v1/models: what a "model" object may contain.  Every model type with
 * its parameters (unit, default, valid range, meaning), the presets with all
 * their parameters, and the conventions the numbers of every endpoint follow.
 * All of it is read from the model descriptors (core/model.h) that
 * validation reads too, so the list is never a copy. */
#include <stdlib.h>

#include "api.h"
#include "connection.h"
#include "encode.h"
#include "validate.h"

#define MODELS_VERSION "models-2"

static json_t *param(const char *name, const char *unit, json_t *dflt, double lo, double hi,
                     const char *description)
{
    return json_pack("{s:s,s:s,s:o,s:{s:f,s:f},s:s}", "name", name, "unit", unit, "default", dflt,
                     "range", "min", lo, "max", hi, "description", description);
}

static json_t *links_param(const gd_model_t *d)
{
    json_t *p = param("links", "length (the caller's unit)", api_real_array(d->links, 3),
                      GD_LINK_MIN, GD_LINK_MAX,
                      "Link lengths [rear, middle, front]; any positive lengths, the longest "
                      "at most max_length_ratio times the shortest.");
    if (p)
        json_object_set_new(p, "max_length_ratio", json_real(GD_LINK_RATIO_MAX));
    return p;
}

static json_t *model_type(const gd_model_desc_t *desc)
{
    gd_model_t d = gd_model_defaults(desc);
    json_t *params = json_array();
    if (!params || json_array_append_new(params, links_param(&d)) != 0) {
        json_decref(params);
        return NULL;
    }
    for (size_t i = 0; i < desc->nparams; i++) {
        const gd_model_param_t *p = &desc->params[i];
        if (json_array_append_new(params, param(p->name, p->unit, json_real(d.params[i]), p->min,
                                                p->max, p->description)) != 0) {
            json_decref(params);
            return NULL;
        }
    }
    return json_pack("{s:s,s:s,s:o}", "type", desc->name, "description", desc->description,
                     "parameters", params);
}

static json_t *model_types(void)
{
    json_t *a = json_array();
    const gd_model_desc_t *d;
    for (size_t i = 0; a && (d = gd_model_at(i)) != NULL; i++)
        if (json_array_append_new(a, model_type(d)) != 0) {
            json_decref(a);
            return NULL;
        }
    return a;
}

static json_t *presets(void)
{
    json_t *a = json_array();
    const char *name;
    gd_model_t m;
    for (size_t i = 0; a && api_model_preset(i, &name, &m); i++) {
        json_t *p = api_model_to_json(&m);
        if (!p || json_object_set_new(p, "preset", json_string(name)) != 0 ||
            json_array_append_new(a, p) != 0) {
            json_decref(a);
            return NULL;
        }
        double eta = m.links[0] / m.links[1];
        json_object_set_new(p, "eta", json_real(eta));
    }
    return a;
}

static json_t *conventions(void)
{
    return json_pack(
        "{s:s,s:s,s:s,s:s,s:s,s:s,s:s,s:s}",
        "joint_angles", "phi1 = theta_middle - theta_rear, phi2 = theta_front - theta_middle",
        "middle_frame", "origin at the middle link's centre; x axis along the middle link, "
                        "pointing from the rear joint to the front joint",
        "links", "lengths are given [rear, middle, front]",
        "connection", "body velocity xi = (v_x, v_y, omega) = +A(phi) phidot (no minus sign; "
                      "GeometricSystemPlotter's local connection carries the opposite sign); "
                      "rows of A are x, y, theta, columns phi1, phi2",
        "orientation", "counter-clockwise in the (phi1, phi2) plane is the positive gait "
                       "direction; a small counter-clockwise circle moves Purcell's swimmer "
                       "toward -x",
        "eta", "eta = l_outer / l_middle (outer link length over middle link length)",
        "frames", "a frame is beta(phi) in SE(2), the new frame's pose in the middle frame "
                  "(h = g beta); A' = Ad(beta^-1) A + beta^-1 dbeta/dphi; com_mean is the "
                  "length-weighted centroid of the link centres with the length-weighted mean "
                  "link angle (not exactly the centre of mass for perfect-fluid links)",
        "units", "lengths in the caller's unit, angles in radians");
}

static void *parse(const json_t *body, json_t **canonical, api_error_t *err)
{
    static int request; /* no parameters: any non-NULL pointer will do */
    (void)body;
    *canonical = json_object();
    if (!*canonical) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    return &request;
}

static json_t *run(const void *req, const api_ctx_t *ctx, api_error_t *err)
{
    (void)req;
    (void)ctx;
    json_t *out = json_pack("{s:o,s:o,s:o,s:{s:s},s:s}", "models", model_types(),
                            "presets", presets(), "conventions",
                            conventions(), "tolerances", "note", "no computation",
                            "version", MODELS_VERSION);
    if (!out)
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not build the model list");
    return out;
}

const api_endpoint_t api_models_endpoint = {
    .method = "GET",
    .path = "/v1/models",
    .name = "models",
    .version = MODELS_VERSION,
    .compute = 0,
    .parse = parse,
    .run = run,
    .free_req = NULL,
};
