/* GET /v1/models: what a "model" object may contain.  Every model type with
 * its parameters (unit, default, valid range, meaning), the presets with all
 * their parameters, and the conventions the numbers of every endpoint follow.
 * The ranges and defaults are the ones validation enforces (core/connection.h
 * GD_* bounds, api_model_defaults, api_model_preset), not a copy. */
#include <stdlib.h>

#include "api.h"
#include "connection.h"
#include "validate.h"

#define MODELS_VERSION "models-1"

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

static json_t *purcell_type(void)
{
    gd_model_t d = api_model_defaults(GD_MODEL_PURCELL);
    return json_pack(
        "{s:s,s:s,s:[o,o,o]}", "type", "purcell", "description",
        "Purcell's swimmer at low Reynolds number (resistive force theory).  Each link's drag in "
        "its own frame is diag(c_t L, c_n L, c_n L^3/12) on the (longitudinal, lateral, angular) "
        "velocity of its centre, c_n = drag_ratio * c_t; zero net force and torque give "
        "A = -C_q^-1 C_phi.  A does not depend on drag_coefficient (it scales all drag).",
        "parameters", links_param(&d),
        param("drag_coefficient", "force / (velocity * length)", json_real(d.drag_coefficient),
              GD_DRAG_COEFFICIENT_MIN, GD_DRAG_COEFFICIENT_MAX,
              "c_t, longitudinal drag per unit length."),
        param("drag_ratio", "dimensionless", json_real(d.drag_ratio), GD_DRAG_RATIO_MIN,
              GD_DRAG_RATIO_MAX, "c_n / c_t, lateral over longitudinal drag."));
}

static json_t *perfect_fluid_type(void)
{
    gd_model_t d = api_model_defaults(GD_MODEL_PERFECT_FLUID);
    return json_pack(
        "{s:s,s:s,s:[o,o,o,o]}", "type", "perfect_fluid", "description",
        "Perfect-fluid swimmer (inviscid potential flow).  Links are ellipses with semi-major "
        "axis a = L/2 along the link and semi-minor b = aspect_ratio * a: mass m = rho_body pi a "
        "b, inertia m (a^2 + b^2)/4, added mass pi rho_fluid diag(b^2, a^2, (a^2 - b^2)^2/8).  "
        "Conservation of momentum from rest gives A = -M_bb^-1 M_bs.",
        "parameters", links_param(&d),
        param("aspect_ratio", "dimensionless", json_real(d.aspect_ratio), GD_ASPECT_RATIO_MIN,
              GD_ASPECT_RATIO_MAX, "alpha = b/a, semi-minor over semi-major axis."),
        param("fluid_density", "mass / length^2 (planar)", json_real(d.fluid_density),
              GD_FLUID_DENSITY_MIN, GD_FLUID_DENSITY_MAX, "rho_fluid."),
        param("body_density", "mass / length^2 (planar)", json_real(d.body_density),
              GD_BODY_DENSITY_MIN, GD_BODY_DENSITY_MAX,
              "rho_body; when absent it equals fluid_density (neutral buoyancy)."));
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
        api_error_set(err, 500, "out_of_memory", "", "out of memory");
        return NULL;
    }
    return &request;
}

static json_t *run(const void *req, const api_ctx_t *ctx, api_error_t *err)
{
    (void)req;
    (void)ctx;
    json_t *out = json_pack("{s:[o,o],s:o,s:o,s:{s:s},s:s}", "models", purcell_type(),
                            perfect_fluid_type(), "presets", presets(), "conventions",
                            conventions(), "tolerances", "note", "no computation",
                            "version", MODELS_VERSION);
    if (!out)
        api_error_set(err, 500, "internal", "", "could not build the model list");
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
