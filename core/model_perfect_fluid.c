/* model_perfect_fluid: the perfect-fluid swimmer (paper subsection "Perfect
 * fluid swimmer", eq. kinetic).  Each link is an ellipse with semi-axes
 * a = L/2 along it and b = alpha a across it: body mass m = rho_b pi a b,
 * inertia I = m (a^2 + b^2) / 4, and the classical potential-flow added mass
 * of an ellipse pi rho_f diag(b^2, a^2, (a^2 - b^2)^2 / 8) (Lamb, Hydrodynamics
 * sec. 72; the paper prints (a^2 - b^2)/8 without the square, which is not
 * even dimensionally an inertia).  Added mass for motion along the major axis
 * is set by the minor axis and vice versa. */
#include "model.h"

#include <math.h>

enum { ASPECT_RATIO, FLUID_DENSITY, BODY_DENSITY, NPARAMS };

static const gd_model_param_t params[NPARAMS] = {
    [ASPECT_RATIO] = {"aspect_ratio", "dimensionless", 0.2, 1e-3, 1.0,
                      "alpha = b/a, semi-minor over semi-major axis.", 0},
    [FLUID_DENSITY] = {"fluid_density", "mass / length^2 (planar)", 1, 1e-6, 1e6, "rho_fluid.", 0},
    /* absent from a request, the body density is the fluid's (a neutrally
     * buoyant swimmer), also when only the fluid density is overridden */
    [BODY_DENSITY] = {"body_density", "mass / length^2 (planar)", 1, 1e-6, 1e6,
                      "rho_body; when absent it equals fluid_density (neutral buoyancy).",
                      FLUID_DENSITY + 1},
};

static void tensors(const gd_model_t *model, double k[3][3])
{
    for (int i = 0; i < 3; i++) {
        double a = model->links[i] / 2, b = model->params[ASPECT_RATIO] * a;
        double m = model->params[BODY_DENSITY] * M_PI * a * b;
        double inertia = m * (a * a + b * b) / 4;
        double d = a * a - b * b;
        k[i][0] = m + M_PI * model->params[FLUID_DENSITY] * b * b;
        k[i][1] = m + M_PI * model->params[FLUID_DENSITY] * a * a;
        k[i][2] = inertia + M_PI * model->params[FLUID_DENSITY] * d * d / 8;
    }
}

/* Every link has the same aspect ratio and densities: equal outer lengths
 * are enough. */
static int mirror_symmetric(const gd_model_t *model)
{
    return model->links[0] == model->links[2];
}

/* eta = outer / middle length 1/3 and 1/2, the paper's two perfect-fluid
 * swimmers. */
static const gd_model_preset_t presets[] = {
    {"perfect_fluid_eta_1_3", {1.0 / 3, 1, 1.0 / 3},
     {[ASPECT_RATIO] = 0.2, [FLUID_DENSITY] = 1, [BODY_DENSITY] = 1}},
    {"perfect_fluid_eta_1_2", {0.5, 1, 0.5},
     {[ASPECT_RATIO] = 0.2, [FLUID_DENSITY] = 1, [BODY_DENSITY] = 1}},
};

const gd_model_desc_t gd_model_perfect_fluid = {
    .name = "perfect_fluid",
    .description =
        "Perfect-fluid swimmer (inviscid potential flow).  Links are ellipses with semi-major "
        "axis a = L/2 along the link and semi-minor b = aspect_ratio * a: mass m = rho_body pi a "
        "b, inertia m (a^2 + b^2)/4, added mass pi rho_fluid diag(b^2, a^2, (a^2 - b^2)^2/8).  "
        "Conservation of momentum from rest gives A = -M_bb^-1 M_bs.",
    .nparams = NPARAMS,
    .params = params,
    .tensors = tensors,
    .check = NULL,
    .mirror_symmetric = mirror_symmetric,
    /* the presets' second, large-amplitude zero-level curve sits near 3 rad */
    .default_half_width = 3.0,
    .npresets = sizeof presets / sizeof presets[0],
    .presets = presets,
    .shape_block = NULL,
    /* mass and added mass: phidot^T G phidot is twice the kinetic energy */
    .metric_meaning = GD_METRIC_TWICE_KINETIC_ENERGY,
};
