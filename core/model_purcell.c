/* model_purcell: Purcell's swimmer at low Reynolds number (paper subsection
 * "Purcell's swimmer", F_i = -D_i v_i).  Resistive force theory for a slender
 * link of length L: drag per unit length c_t along the link and c_n across
 * it, so a link translating along itself feels c_t L, across itself c_n L,
 * and spinning about its centre the lateral drag c_n |s| omega at arm s
 * integrates to c_n L^3 / 12 (int_{-L/2}^{L/2} s^2 ds = L^3 / 12). */
#include "model.h"

enum { DRAG_COEFFICIENT, DRAG_RATIO, NPARAMS };

static const gd_model_param_t params[NPARAMS] = {
    [DRAG_COEFFICIENT] = {"drag_coefficient", "force / (velocity * length)", 1, 1e-9, 1e9,
                          "c_t, longitudinal drag per unit length.", 0},
    [DRAG_RATIO] = {"drag_ratio", "dimensionless", 2, 0.01, 100,
                    "c_n / c_t, lateral over longitudinal drag.", 0},
};

static void tensors(const gd_model_t *model, double k[3][3])
{
    double ct = model->params[DRAG_COEFFICIENT], cn = model->params[DRAG_RATIO] * ct;
    for (int i = 0; i < 3; i++) {
        double l = model->links[i];
        k[i][0] = ct * l;
        k[i][1] = cn * l;
        k[i][2] = cn * l * l * l / 12;
    }
}

/* Every link has the same drag per unit length: equal outer lengths are
 * enough. */
static int mirror_symmetric(const gd_model_t *model)
{
    return model->links[0] == model->links[2];
}

static const gd_model_preset_t presets[] = {
    {"purcell", {1, 1, 1}, {[DRAG_COEFFICIENT] = 1, [DRAG_RATIO] = 2}},
};

const gd_model_desc_t gd_model_purcell = {
    .name = "purcell",
    .description =
        "Purcell's swimmer at low Reynolds number (resistive force theory).  Each link's drag in "
        "its own frame is diag(c_t L, c_n L, c_n L^3/12) on the (longitudinal, lateral, angular) "
        "velocity of its centre, c_n = drag_ratio * c_t; zero net force and torque give "
        "A = -C_q^-1 C_phi.  A does not depend on drag_coefficient (it scales all drag).",
    .nparams = NPARAMS,
    .params = params,
    .tensors = tensors,
    .check = NULL,
    .mirror_symmetric = mirror_symmetric,
    /* the paper plots Purcell's swimmer over about +-2.5 rad */
    .default_half_width = 2.5,
    .npresets = sizeof presets / sizeof presets[0],
    .presets = presets,
    .shape_block = NULL,
    .metric_meaning = GD_METRIC_DISSIPATION_POWER,
};
