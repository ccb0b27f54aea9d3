/* jet (core internals): truncated Taylor polynomials in the two shape variables (phi1, phi2),
 * total order <= 3, the arithmetic that carries exact partial derivatives of
 * A(phi) (paper eq. body_vel_connection) through the frame change.
 * Coefficients are Taylor coefficients (d^(i+j) f / dphi1^i dphi2^j divided
 * by i! j!), stored in the GD_D* order of connection.h:
 * index(i, j) = n (n + 1) / 2 + j with n = i + j.  Every operation takes the
 * order to which it is exact and leaves higher coefficients unspecified. */
#ifndef GD_JET_H
#define GD_JET_H

#include <stddef.h>

#include "connection.h"

typedef struct {
    double c[GD_NDERIV];
} gd_jet_t;

/* Power of phi1 and phi2 of each coefficient index. */
extern const int gd_jet_pow1[GD_NDERIV];
extern const int gd_jet_pow2[GD_NDERIV];
int gd_jet_index(int i, int j);

/* Products c_p += a_q b_r over all (p, q, r) with multi-index p = q + r,
 * sorted by p; the first gd_jet_ntriples[order] of them reach that order. */
extern const unsigned char gd_jet_triples[35][3];
extern const int gd_jet_ntriples[GD_MAX_ORDER + 1];

/* The arithmetic is inline: the connection's derivative path is thousands of
 * these per evaluation, and passing 80-byte jets through calls dominated. */
static inline gd_jet_t gd_jet_const(double v)
{
    gd_jet_t r = {{0}};
    r.c[0] = v;
    return r;
}

/* The variable phi_k (k = 0 or 1) at value v. */
static inline gd_jet_t gd_jet_var(double v, int k)
{
    gd_jet_t r = gd_jet_const(v);
    r.c[k == 0 ? GD_D1 : GD_D2] = 1;
    return r;
}

static inline gd_jet_t gd_jet_add(gd_jet_t a, gd_jet_t b, int order)
{
    int n = GD_NDERIV_OF_ORDER(order);
    for (int i = 0; i < n; i++)
        a.c[i] += b.c[i];
    return a;
}

static inline gd_jet_t gd_jet_sub(gd_jet_t a, gd_jet_t b, int order)
{
    int n = GD_NDERIV_OF_ORDER(order);
    for (int i = 0; i < n; i++)
        a.c[i] -= b.c[i];
    return a;
}

static inline gd_jet_t gd_jet_scale(gd_jet_t a, double s, int order)
{
    int n = GD_NDERIV_OF_ORDER(order);
    for (int i = 0; i < n; i++)
        a.c[i] *= s;
    return a;
}

static inline gd_jet_t gd_jet_mul(gd_jet_t a, gd_jet_t b, int order)
{
    gd_jet_t r = {{0}};
    int n = gd_jet_ntriples[order];
    for (int t = 0; t < n; t++)
        r.c[gd_jet_triples[t][0]] += a.c[gd_jet_triples[t][1]] * b.c[gd_jet_triples[t][2]];
    return r;
}

/* cos and sin of a jet. */
void gd_jet_cos_sin(gd_jet_t a, int order, gd_jet_t *c, gd_jet_t *s);
/* d/dphi_k of a jet exact to order+1, exact to `order`. */
gd_jet_t gd_jet_diff(gd_jet_t a, int k, int order);
/* Between Taylor coefficients and partial derivatives (i! j! factors). */
gd_jet_t gd_jet_from_partials(const double *d, size_t stride, int order);
void gd_jet_to_partials(gd_jet_t a, int order, double *d, size_t stride);

#endif
