/* linalg3: LU factorisation with partial pivoting of a plain 3x3 matrix and
 * the solve with its factors (core/internal/linalg3.h), for the body block
 * M_bb of the connection A = -M_bb^-1 M_bs (paper eq. body_vel_connection). */
#include "internal/linalg3.h"

#include <math.h>

int gd_lu3_factor(const double m[3][3], gd_lu3_t *lu)
{
    double scale = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            lu->lu[i][j] = m[i][j];
            if (fabs(m[i][j]) > scale)
                scale = fabs(m[i][j]);
        }
    if (!(scale > 0) || !isfinite(scale))
        return 0;
    for (int i = 0; i < 3; i++)
        lu->perm[i] = i;
    for (int k = 0; k < 3; k++) {
        int piv = k;
        for (int i = k + 1; i < 3; i++)
            if (fabs(lu->lu[i][k]) > fabs(lu->lu[piv][k]))
                piv = i;
        if (!(fabs(lu->lu[piv][k]) > GD_LU3_PIVOT_REL * scale))
            return 0;
        if (piv != k) {
            for (int j = 0; j < 3; j++) {
                double t = lu->lu[k][j];
                lu->lu[k][j] = lu->lu[piv][j];
                lu->lu[piv][j] = t;
            }
            int t = lu->perm[k];
            lu->perm[k] = lu->perm[piv];
            lu->perm[piv] = t;
        }
        for (int i = k + 1; i < 3; i++) {
            double f = lu->lu[i][k] / lu->lu[k][k];
            lu->lu[i][k] = f;
            for (int j = k + 1; j < 3; j++)
                lu->lu[i][j] -= f * lu->lu[k][j];
        }
    }
    return 1;
}

void gd_lu3_solve(const gd_lu3_t *lu, const double b[3], double x[3])
{
    double y[3];
    for (int i = 0; i < 3; i++) {
        double s = b[lu->perm[i]];
        for (int j = 0; j < i; j++)
            s -= lu->lu[i][j] * y[j];
        y[i] = s;
    }
    for (int i = 2; i >= 0; i--) {
        double s = y[i];
        for (int j = i + 1; j < 3; j++)
            s -= lu->lu[i][j] * x[j];
        x[i] = s / lu->lu[i][i];
    }
}
