/* linalg3 (core internals): a 3x3 LU solver with partial pivoting, for the
 * body block M_bb of the connection A = -M_bb^-1 M_bs (paper eq.
 * body_vel_connection; core/connection.c).  On the stack, no allocation;
 * inline, because a height grid factors and solves at every node and the
 * calls and the loops' indexing cost as much as the arithmetic there. */
#ifndef GD_LINALG3_H
#define GD_LINALG3_H

#include <math.h>

/* LU of a plain 3x3 matrix with partial pivoting, and a solve with it;
 * gd_lu3_factor returns 0 when a pivot is below GD_LU3_PIVOT_REL times the
 * largest entry (or the matrix is zero or not finite). */
#define GD_LU3_PIVOT_REL 1e-14

typedef struct {
    double lu[3][3];
    int perm[3];
} gd_lu3_t;

/* always inlined: the compiler kept the unrolled factorisation out of line,
 * and a grid node then paid for the call and the factors through memory */
static inline __attribute__((always_inline)) int gd_lu3_factor(const double m[3][3], gd_lu3_t *lu)
{
    double scale = 0;
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++)
        #pragma GCC unroll 3
        for (int j = 0; j < 3; j++) {
            lu->lu[i][j] = m[i][j];
            if (fabs(m[i][j]) > scale)
                scale = fabs(m[i][j]);
        }
    if (!(scale > 0) || !isfinite(scale))
        return 0;
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++)
        lu->perm[i] = i;
    #pragma GCC unroll 3
    for (int k = 0; k < 3; k++) {
        int piv = k;
        #pragma GCC unroll 3
        for (int i = k + 1; i < 3; i++)
            if (fabs(lu->lu[i][k]) > fabs(lu->lu[piv][k]))
                piv = i;
        if (!(fabs(lu->lu[piv][k]) > GD_LU3_PIVOT_REL * scale))
            return 0;
        if (piv != k) {
            #pragma GCC unroll 3
            for (int j = 0; j < 3; j++) {
                double t = lu->lu[k][j];
                lu->lu[k][j] = lu->lu[piv][j];
                lu->lu[piv][j] = t;
            }
            int t = lu->perm[k];
            lu->perm[k] = lu->perm[piv];
            lu->perm[piv] = t;
        }
        #pragma GCC unroll 3
        for (int i = k + 1; i < 3; i++) {
            double f = lu->lu[i][k] / lu->lu[k][k];
            lu->lu[i][k] = f;
            #pragma GCC unroll 3
            for (int j = k + 1; j < 3; j++)
                lu->lu[i][j] -= f * lu->lu[k][j];
        }
    }
    return 1;
}

static inline void gd_lu3_solve(const gd_lu3_t *lu, const double b[3], double x[3])
{
    double y[3];
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++) {
        double s = b[lu->perm[i]];
        #pragma GCC unroll 3
        for (int j = 0; j < i; j++)
            s -= lu->lu[i][j] * y[j];
        y[i] = s;
    }
    #pragma GCC unroll 3
    for (int i = 2; i >= 0; i--) {
        double s = y[i];
        #pragma GCC unroll 3
        for (int j = i + 1; j < 3; j++)
            s -= lu->lu[i][j] * x[j];
        x[i] = s / lu->lu[i][i];
    }
}

/* Two independent solves with the same factors, interleaved so that their
 * divisions overlap; each is gd_lu3_solve's operations exactly. */
static inline void gd_lu3_solve2(const gd_lu3_t *lu, const double b0[3], const double b1[3], double x0[3],
                   double x1[3])
{
    const double (*m)[3] = lu->lu;
    const int *pm = lu->perm;
    /* forward: y_i = b[perm i] - sum_{j < i} L_ij y_j, in gd_lu3_solve's order */
    double y0 = b0[pm[0]], z0 = b1[pm[0]];
    double y1 = b0[pm[1]], z1 = b1[pm[1]];
    y1 -= m[1][0] * y0;
    z1 -= m[1][0] * z0;
    double y2 = b0[pm[2]], z2 = b1[pm[2]];
    y2 -= m[2][0] * y0;
    z2 -= m[2][0] * z0;
    y2 -= m[2][1] * y1;
    z2 -= m[2][1] * z1;
    /* backward: x_i = (y_i - sum_{j > i} U_ij x_j) / U_ii */
    double a2 = y2 / m[2][2], c2 = z2 / m[2][2];
    double s1 = y1, t1 = z1;
    s1 -= m[1][2] * a2;
    t1 -= m[1][2] * c2;
    double a1 = s1 / m[1][1], c1 = t1 / m[1][1];
    double s0 = y0, t0 = z0;
    s0 -= m[0][1] * a1;
    t0 -= m[0][1] * c1;
    s0 -= m[0][2] * a2;
    t0 -= m[0][2] * c2;
    double a0 = s0 / m[0][0], c0 = t0 / m[0][0];
    x0[0] = a0;
    x0[1] = a1;
    x0[2] = a2;
    x1[0] = c0;
    x1[1] = c1;
    x1[2] = c2;
}

#endif
