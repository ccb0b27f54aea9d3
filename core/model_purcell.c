/* model_purcell: Purcell's swimmer at low Reynolds number (paper subsection
 * "Purcell's swimmer", F_i = -D_i v_i).  Resistive force theory for a slender
 * link of length L: drag per unit length c_t along the link and c_n across
 * it, so a link translating along itself feels c_t L, across itself c_n L,
 * and spinning about its centre the lateral drag c_n |s| omega at arm s
 * integrates to c_n L^3 / 12 (int_{-L/2}^{L/2} s^2 ds = L^3 / 12). */
#include "model.h"

void gd_model_purcell_tensors(const gd_model_t *model, double k[3][3])
{
    double ct = model->drag_coefficient, cn = model->drag_ratio * model->drag_coefficient;
    for (int i = 0; i < 3; i++) {
        double l = model->links[i];
        k[i][0] = ct * l;
        k[i][1] = cn * l;
        k[i][2] = cn * l * l * l / 12;
    }
}
