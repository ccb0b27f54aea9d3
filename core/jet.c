/* jet: truncated 2-variable Taylor arithmetic (see jet.h).  This is how the
 * derivatives of A up to order 3 stay exact through a frame change: every
 * step of it is an algebraic or trigonometric operation, done here on Taylor
 * coefficients, so no finite-difference error enters. */
#include "internal/jet.h"

#include <math.h>
#include <string.h>

const int gd_jet_pow1[GD_NDERIV] = {0, 1, 0, 2, 1, 0, 3, 2, 1, 0};
const int gd_jet_pow2[GD_NDERIV] = {0, 0, 1, 0, 1, 2, 0, 1, 2, 3};
static const double factorial[4] = {1, 1, 2, 6};

const unsigned char gd_jet_triples[35][3] = {
    {0, 0, 0}, {1, 0, 1}, {1, 1, 0}, {2, 0, 2}, {2, 2, 0}, {3, 0, 3}, {3, 1, 1}, {3, 3, 0},
    {4, 0, 4}, {4, 1, 2}, {4, 2, 1}, {4, 4, 0}, {5, 0, 5}, {5, 2, 2}, {5, 5, 0}, {6, 0, 6},
    {6, 1, 3}, {6, 3, 1}, {6, 6, 0}, {7, 0, 7}, {7, 1, 4}, {7, 2, 3}, {7, 3, 2}, {7, 4, 1},
    {7, 7, 0}, {8, 0, 8}, {8, 1, 5}, {8, 2, 4}, {8, 4, 2}, {8, 5, 1}, {8, 8, 0}, {9, 0, 9},
    {9, 2, 5}, {9, 5, 2}, {9, 9, 0}};
const int gd_jet_ntriples[GD_MAX_ORDER + 1] = {1, 5, 15, 35};

int gd_jet_index(int i, int j)
{
    int n = i + j;
    return n * (n + 1) / 2 + j;
}

/* cos(a0 + d) = cos a0 cos d - sin a0 sin d with d of order >= 1, so to total
 * order 3: cos d = 1 - d^2/2 and sin d = d - d^3/6. */
void gd_jet_cos_sin(gd_jet_t a, int order, gd_jet_t *c, gd_jet_t *s)
{
    double c0 = cos(a.c[0]), s0 = sin(a.c[0]);
    gd_jet_t d = a;
    d.c[0] = 0;
    gd_jet_t cd = gd_jet_const(1), sd = d;
    if (order >= 2) {
        gd_jet_t d2 = gd_jet_mul(d, d, order);
        cd = gd_jet_sub(cd, gd_jet_scale(d2, 0.5, order), order);
        if (order >= 3)
            sd = gd_jet_sub(sd, gd_jet_scale(gd_jet_mul(d2, d, order), 1.0 / 6, order), order);
    }
    *c = gd_jet_sub(gd_jet_scale(cd, c0, order), gd_jet_scale(sd, s0, order), order);
    *s = gd_jet_add(gd_jet_scale(cd, s0, order), gd_jet_scale(sd, c0, order), order);
}

gd_jet_t gd_jet_diff(gd_jet_t a, int k, int order)
{
    gd_jet_t r;
    memset(&r, 0, sizeof r);
    int n = GD_NDERIV_OF_ORDER(order);
    for (int p = 0; p < n; p++) {
        int i = gd_jet_pow1[p], j = gd_jet_pow2[p];
        if (k == 0)
            r.c[p] = (i + 1) * a.c[gd_jet_index(i + 1, j)];
        else
            r.c[p] = (j + 1) * a.c[gd_jet_index(i, j + 1)];
    }
    return r;
}

gd_jet_t gd_jet_from_partials(const double *d, size_t stride, int order)
{
    gd_jet_t r;
    memset(&r, 0, sizeof r);
    int n = GD_NDERIV_OF_ORDER(order);
    for (int p = 0; p < n; p++)
        r.c[p] = d[p * stride] / (factorial[gd_jet_pow1[p]] * factorial[gd_jet_pow2[p]]);
    return r;
}

void gd_jet_to_partials(gd_jet_t a, int order, double *d, size_t stride)
{
    int n = GD_NDERIV_OF_ORDER(order);
    for (int p = 0; p < n; p++)
        d[p * stride] = a.c[p] * factorial[gd_jet_pow1[p]] * factorial[gd_jet_pow2[p]];
}
