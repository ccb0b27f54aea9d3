/* model_perfect_fluid: the perfect-fluid swimmer (paper subsection "Perfect
 * fluid swimmer", eq. kinetic).  Each link is an ellipse with semi-axes
 * a = L/2 along it and b = alpha a across it: body mass m = rho_b pi a b,
 * inertia I = m (a^2 + b^2) / 4, and the classical potential-flow added mass
 * of an ellipse pi rho_f diag(b^2, a^2, (a^2 - b^2)^2 / 8) (Lamb, Hydrodynamics
 * sec. 72; the paper prints (a^2 - b^2)/8 without the square, which is not
 * even dimensionally an inertia).  Added mass for motion along the major axis
 * is set by the minor axis and vice versa. */
#include "model.h"

void gd_model_perfect_fluid_tensors(const gd_model_t *model, double k[3][3])
{
    const double pi = 3.14159265358979323846;
    for (int i = 0; i < 3; i++) {
        double a = model->links[i] / 2, b = model->aspect_ratio * a;
        double m = model->body_density * pi * a * b;
        double inertia = m * (a * a + b * b) / 4;
        double d = a * a - b * b;
        k[i][0] = m + pi * model->fluid_density * b * b;
        k[i][1] = m + pi * model->fluid_density * a * a;
        k[i][2] = inertia + pi * model->fluid_density * d * d / 8;
    }
}
