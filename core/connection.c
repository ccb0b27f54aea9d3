/* connection: the local connection A(phi) of any model (core/model.h) and
 * its partial derivatives, in any body frame (paper eq. body_vel_connection:
 * Purcell A = -C_q^-1 C_phi, perfect fluid A = -M_bb^-1 M_bs; both, and any
 * model described by link tensors, are A = -M_bb^-1 M_bs with M built in
 * three_link.c from the model's tensors).  Order 0 in the middle and com_mean frames runs on plain doubles
 * (no jets); derivatives are exact: in the middle frame by Leibniz's rule on
 * M A = -B (doubles), through a frame change by Taylor jets. */
#include "connection.h"

#include <math.h>
#include <string.h>

#include "internal/conn_outer.h"
#include "internal/frame_jets.h"
#include "internal/linalg3.h"
#include "internal/three_link.h"
#include "model.h"

/* M_bb mixes units: its x and y rows and columns are forces, the theta row
 * and column a moment, one power of length higher (Purcell c L vs c L^3,
 * perfect fluid rho L^2 vs rho L^4), so the LU's pivot test relative to the
 * largest entry depended on the caller's length unit: a valid needle-like
 * perfect-fluid swimmer with links of 1e6 was "singular" at phi = 0 while
 * the same swimmer with links of 1 was fine.  Factoring S M S, S =
 * diag(1, 1, 1/L) with L the power of two at or below the longest link,
 * makes the test unit independent; S is exact in binary and is 1 for links
 * in [1, 2), so those answers are unchanged bit for bit. */
static double moment_scale(const gd_model_t *m)
{
    double lmax = fmax(m->links[0], fmax(m->links[1], m->links[2]));
    return ldexp(1.0, -ilogb(lmax));
}

/* With S = 1 (the longest link in [1, 2)) the products by S are exact and
 * skipped: the same bits, fewer operations at every node of a grid. */
static inline int factor_scaled(const double m[3][3], double s, gd_lu3_t *lu)
{
    if (s == 1.0)
        return gd_lu3_factor(m, lu);
    double ms[3][3];
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++)
        #pragma GCC unroll 3
        for (int j = 0; j < 3; j++)
            ms[i][j] = m[i][j] * (i == 2 ? s : 1) * (j == 2 ? s : 1);
    return gd_lu3_factor(ms, lu);
}

/* M x = b through the factors of S M S: x = S (S M S)^-1 S b. */
static inline void solve_scaled(const gd_lu3_t *lu, double s, const double b[3], double x[3])
{
    double bs[3] = {b[0], b[1], b[2] * s};
    gd_lu3_solve(lu, bs, x);
    x[2] *= s;
}

/* Two solves of solve_scaled at once (gd_lu3_solve2). */
static inline void solve_scaled2(const gd_lu3_t *lu, double s, const double b0[3],
                                 const double b1[3], double x0[3], double x1[3])
{
    if (s == 1.0) {
        gd_lu3_solve2(lu, b0, b1, x0, x1);
        return;
    }
    double c0[3] = {b0[0], b0[1], b0[2] * s}, c1[3] = {b1[0], b1[1], b1[2] * s};
    gd_lu3_solve2(lu, c0, c1, x0, x1);
    x0[2] *= s;
    x1[2] *= s;
}

/* Middle-frame A at order 0: M_bb is symmetric positive definite for valid
 * parameters, but the pivot test still guards against a degenerate input. */
static gd_status_t middle_value(const gd_model_t *m, const double k[3][3], const double phi[2],
                                double a[3][2], gd_error_t *err)
{
    double mbb[3][3], mbs[3][2];
    gd_three_link_blocks(m->links, k, phi, mbb, mbs);
    gd_lu3_t lu;
    double s = moment_scale(m);
    if (!factor_scaled(mbb, s, &lu))
        return gd_error_set(err, GD_ESINGULAR, NULL, "singular body matrix at phi = (%g, %g)",
                            phi[0], phi[1]);
    for (int c = 0; c < 2; c++) {
        double rhs[3] = {-mbs[0][c], -mbs[1][c], -mbs[2][c]}, x[3];
        solve_scaled(&lu, s, rhs, x);
        for (int r = 0; r < 3; r++)
            a[r][c] = x[r];
    }
    return GD_OK;
}

/* Derivatives of A in the middle frame on doubles, any order up to 3.
 *
 * M_bb = K_m + M_r(phi1) + M_f(phi2) and the columns of M_bs are b_r(phi1)
 * and b_f(phi2), so every mixed derivative of M vanishes and Leibniz's rule
 * on M A = -B gives, for a multi-index a = (a1, a2),
 *   M d^a A = -d^a B - sum_{b=1..a1} C(a1,b) M_r^(b) d^(a1-b, a2) A
 *                    - sum_{b=1..a2} C(a2,b) M_f^(b) d^(a1, a2-b) A,
 * solved in order of total degree with one LU of M.  Each outer link's
 * Ad(h^-1) is a constant plus a trigonometric part T with T'' = -T, so its
 * derivatives are ad, T', -T, -T'; then M^(n) = sum C(n,j) ad^(j)T K ad^(n-j)
 * and b^(n) = ad^(n)T K B (B constant, see three_link.c). */
static void outer_derivs(const double ad[3][3], const double dad[3][3], const double adc[3][3],
                         const double k[3], const double bvec[3], int order, double m[4][3][3],
                         double b[4][3])
{
    static const int binom[4][4] = {{1}, {1, 1}, {1, 2, 1}, {1, 3, 3, 1}};
    double d[4][3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            d[0][i][j] = ad[i][j];
            d[1][i][j] = dad[i][j];
            d[2][i][j] = adc[i][j] - ad[i][j];
            d[3][i][j] = -dad[i][j];
        }
    for (int n = 0; n <= order; n++) {
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) {
                double v = 0;
                for (int q = 0; q <= n; q++)
                    for (int r = 0; r < 3; r++)
                        v += binom[n][q] * k[r] * d[q][r][i] * d[n - q][r][j];
                m[n][i][j] = v;
            }
            b[n][i] = 0;
            for (int r = 0; r < 3; r++)
                b[n][i] += d[n][r][i] * k[r] * bvec[r];
        }
    }
}

void gd_connection_outer_jet(const gd_model_t *m, const double k[3][3], int link, double angle,
                             int order, gd_outer_jet_t *out)
{
    double lr = m->links[0], lm = m->links[1], lf = m->links[2];
    double c = cos(angle), s = sin(angle);
    out->order = order;
    out->scale = moment_scale(m);
    if (link == GD_LINK_REAR) {
        const double adr[3][3] = {{c, -s, lm / 2 * s}, {s, c, -(lr / 2 + lm / 2 * c)}, {0, 0, 1}};
        const double dadr[3][3] = {{-s, -c, lm / 2 * c}, {c, -s, lm / 2 * s}, {0, 0, 0}};
        const double cr[3][3] = {{0, 0, 0}, {0, 0, -lr / 2}, {0, 0, 1}};
        const double br[3] = {0, lr / 2, -1};
        outer_derivs(adr, dadr, cr, k[0], br, order, out->m, out->b);
    } else {
        const double adf[3][3] = {{c, s, lm / 2 * s}, {-s, c, lf / 2 + lm / 2 * c}, {0, 0, 1}};
        const double dadf[3][3] = {{-s, c, lm / 2 * c}, {-c, -s, -lm / 2 * s}, {0, 0, 0}};
        const double cf[3][3] = {{0, 0, 0}, {0, 0, lf / 2}, {0, 0, 1}};
        const double bf[3] = {0, lf / 2, 1};
        outer_derivs(adf, dadf, cf, k[2], bf, order, out->m, out->b);
    }
}

static gd_status_t middle_from_outer(const gd_model_t *m, const double k[3][3],
                                     const gd_outer_jet_t *rear, const gd_outer_jet_t *front,
                                     const double phi[2], int order, double a[GD_NDERIV][3][2],
                                     gd_error_t *err)
{
    static const int binom[4][4] = {{1}, {1, 1}, {1, 2, 1}, {1, 3, 3, 1}};
    const double (*mr)[3][3] = rear->m, (*mf)[3][3] = front->m;
    const double (*vr)[3] = rear->b, (*vf)[3] = front->b;
    double m0[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            m0[i][j] = mr[0][i][j] + mf[0][i][j] + (i == j ? k[1][i] : 0);
    gd_lu3_t lu;
    double sc = rear->scale;
    if (!factor_scaled(m0, sc, &lu))
        return gd_error_set(err, GD_ESINGULAR, NULL, "singular body matrix at phi = (%g, %g)",
                            phi[0], phi[1]);
    /* By total degree n: the right-hand sides of degree n use only lower
     * degrees, so they are built first and solved two at a time (their
     * divisions overlap; each solve is gd_lu3_solve's operations). */
    for (int n = 0; n <= order; n++) {
        double rhs[2 * (GD_MAX_ORDER + 1)][3], x[2 * (GD_MAX_ORDER + 1)][3];
        int pc[2 * (GD_MAX_ORDER + 1)][2], cnt = 0;
        for (int p = n * (n + 1) / 2; p < (n + 1) * (n + 2) / 2; p++) {
            int a1 = gd_jet_pow1[p], a2 = gd_jet_pow2[p];
            for (int c = 0; c < 2; c++) {
                for (int i = 0; i < 3; i++) {
                    /* d^a of column c of B: b_r depends on phi1 only, b_f on phi2 only */
                    double v = 0;
                    if (c == 0 && a2 == 0)
                        v = vr[a1][i];
                    else if (c == 1 && a1 == 0)
                        v = vf[a2][i];
                    for (int q = 1; q <= a1; q++) {
                        const double *prev = &a[gd_jet_index(a1 - q, a2)][0][c];
                        for (int j = 0; j < 3; j++)
                            v += binom[a1][q] * mr[q][i][j] * prev[2 * j];
                    }
                    for (int q = 1; q <= a2; q++) {
                        const double *prev = &a[gd_jet_index(a1, a2 - q)][0][c];
                        for (int j = 0; j < 3; j++)
                            v += binom[a2][q] * mf[q][i][j] * prev[2 * j];
                    }
                    rhs[cnt][i] = -v;
                }
                pc[cnt][0] = p;
                pc[cnt][1] = c;
                cnt++;
            }
        }
        int q = 0;
        for (; q + 1 < cnt; q += 2)
            solve_scaled2(&lu, sc, rhs[q], rhs[q + 1], x[q], x[q + 1]);
        if (q < cnt)
            solve_scaled(&lu, sc, rhs[q], x[q]);
        for (q = 0; q < cnt; q++)
            for (int i = 0; i < 3; i++)
                a[pc[q][0]][i][pc[q][1]] = x[q][i];
    }
    return GD_OK;
}

gd_status_t gd_connection_middle_from_outer(const gd_model_t *m, const double k[3][3],
                                            const gd_outer_jet_t *rear,
                                            const gd_outer_jet_t *front, const double phi[2],
                                            int order, double a[GD_NDERIV][3][2],
                                            gd_error_t *err)
{
    return middle_from_outer(m, k, rear, front, phi, order, a, err);
}

/* middle_from_outer at order 1 for the two partials DA needs at order 0,
 * written out: degree 0 solves the two columns of -B for A, degree 1 the
 * right-hand sides -(M_r' A_2) and -(M_f' A_1) for dA2/dphi1 and dA1/dphi2,
 * with the loops' operations in their order (their binomials are 1 and
 * multiply exactly; the sums start from 0 as there, which keeps the sign
 * of a zero), so the bits are those of middle_from_outer.  Each (partial,
 * column) is its own solve, so skipping the other two changes none of
 * these.  A height grid runs this at every node, where the general loops'
 * index arithmetic cost more than the solves.  In three phases, so that
 * gd_connection_middle_curl2 can run each for two shapes before the next
 * (their chains of dependent divisions then overlap): the LU of M_bb, ... */
static inline __attribute__((always_inline)) int curl_factor(const double k[3][3],
                                                             const gd_outer_jet_t *rear,
                                                             const gd_outer_jet_t *front,
                                                             gd_lu3_t *lu)
{
    const double (*mr0)[3] = rear->m[0], (*mf0)[3] = front->m[0];
    double m0[3][3];
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++)
        #pragma GCC unroll 3
        for (int j = 0; j < 3; j++)
            m0[i][j] = mr0[i][j] + mf0[i][j] + (i == j ? k[1][i] : 0);
    return factor_scaled(m0, rear->scale, lu);
}

/* ... A from the degree-0 solves (x0, x1: its two columns) ... */
static inline __attribute__((always_inline)) void curl_value(const gd_lu3_t *lu,
                                                             const gd_outer_jet_t *rear,
                                                             const gd_outer_jet_t *front,
                                                             double x0[3], double x1[3],
                                                             double a[GD_NDERIV][3][2])
{
    double r0[3], r1[3];
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++) {
        r0[i] = -rear->b[0][i];
        r1[i] = -front->b[0][i];
    }
    solve_scaled2(lu, rear->scale, r0, r1, x0, x1);
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++) {
        a[GD_D0][i][0] = x0[i];
        a[GD_D0][i][1] = x1[i];
    }
}

/* ... and the two partials from A's columns. */
static inline __attribute__((always_inline)) void curl_partials(const gd_lu3_t *lu,
                                                                const gd_outer_jet_t *rear,
                                                                const gd_outer_jet_t *front,
                                                                const double x0[3],
                                                                const double x1[3],
                                                                double a[GD_NDERIV][3][2])
{
    const double (*mr1)[3] = rear->m[1], (*mf1)[3] = front->m[1];
    double r0[3], r1[3], y0[3], y1[3];
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++) {
        double v = 0, w = 0;
        #pragma GCC unroll 3
        for (int j = 0; j < 3; j++) {
            v += mr1[i][j] * x1[j];
            w += mf1[i][j] * x0[j];
        }
        r0[i] = -v;
        r1[i] = -w;
    }
    solve_scaled2(lu, rear->scale, r0, r1, y0, y1);
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++) {
        a[GD_D1][i][1] = y0[i];
        a[GD_D2][i][0] = y1[i];
    }
}

gd_status_t gd_connection_middle_curl(const gd_model_t *m, const double k[3][3],
                                      const gd_outer_jet_t *rear, const gd_outer_jet_t *front,
                                      const double phi[2], double a[GD_NDERIV][3][2],
                                      gd_error_t *err)
{
    gd_lu3_t lu;
    if (!curl_factor(k, rear, front, &lu))
        return gd_error_set(err, GD_ESINGULAR, NULL, "singular body matrix at phi = (%g, %g)",
                            phi[0], phi[1]);
    double x0[3], x1[3];
    curl_value(&lu, rear, front, x0, x1, a);
    curl_partials(&lu, rear, front, x0, x1, a);
    return GD_OK;
}

unsigned gd_connection_middle_curl2(const double k[3][3], const gd_outer_jet_t *const rear[2],
                                    const gd_outer_jet_t *front, double a[2][GD_NDERIV][3][2])
{
    gd_lu3_t lu[2];
    unsigned singular = 0;
    #pragma GCC unroll 2
    for (int s = 0; s < 2; s++)
        if (!curl_factor(k, rear[s], front, &lu[s]))
            singular |= 1u << s;
    if (singular)
        return singular;
    double x0[2][3], x1[2][3];
    #pragma GCC unroll 2
    for (int s = 0; s < 2; s++)
        curl_value(&lu[s], rear[s], front, x0[s], x1[s], a[s]);
    #pragma GCC unroll 2
    for (int s = 0; s < 2; s++)
        curl_partials(&lu[s], rear[s], front, x0[s], x1[s], a[s]);
    return 0;
}

/* ---- the PMP's order-2 terms (core/pmp.c), bit for bit ----
 *
 * The singular-arc equations need A, its first partials and the partials
 * of the curl at every right-hand side of the shooting: most of a solve's
 * time.  outer_derivs and middle_from_outer at order 2, written out for
 * that: the same operations in the same order (the binomials 1 and 2
 * multiply exactly), without the terms that are zero by structure (row 2
 * of every Ad(h^-1) derivative except the value's (0, 0, 1), so a product
 * with it is +-0, and adding +-0 to a sum that started at +0 changes no
 * bit: such a sum is never -0), without b'' and without the two
 * second-order solves the curl's partials do not use.  Each (partial,
 * column) is its own solve, so skipping those changes none of the others.
 * tests/test_connection.c compares the two paths bit for bit. */
/* The two outer links run side by side as the two lanes of a GCC vector
 * pair (rear, front): element-wise arithmetic, so each lane's bits are the
 * scalar code's. */
typedef double link_pair_t __attribute__((vector_size(16)));

static inline __attribute__((always_inline)) void outer_derivs2(
    const link_pair_t ad[3][3], const link_pair_t dad[3][3], const link_pair_t adc[3][3],
    const link_pair_t k[3], const link_pair_t bvec[3], int second, link_pair_t m[3][3][3],
    link_pair_t b[2][3])
{
    link_pair_t d[3][3][3];
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++)
        #pragma GCC unroll 3
        for (int j = 0; j < 3; j++) {
            d[0][i][j] = ad[i][j];
            d[1][i][j] = dad[i][j];
            d[2][i][j] = adc[i][j] - ad[i][j];
        }
    /* m[n] = sum_q C(n, q) d[q]^T K d[n - q], rows r = 0, 1 of d (and the
     * value's k[2] at (2, 2)) */
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++)
        #pragma GCC unroll 3
        for (int j = 0; j < 3; j++) {
            link_pair_t v = {0, 0};
            v += k[0] * d[0][0][i] * d[0][0][j];
            v += k[1] * d[0][1][i] * d[0][1][j];
            if (i == 2 && j == 2)
                v += k[2] * d[0][2][i] * d[0][2][j];
            m[0][i][j] = v;
            v = (link_pair_t){0, 0};
            v += k[0] * d[0][0][i] * d[1][0][j];
            v += k[1] * d[0][1][i] * d[1][1][j];
            v += k[0] * d[1][0][i] * d[0][0][j];
            v += k[1] * d[1][1][i] * d[0][1][j];
            m[1][i][j] = v;
            if (!second)
                continue;
            v = (link_pair_t){0, 0};
            v += k[0] * d[0][0][i] * d[2][0][j];
            v += k[1] * d[0][1][i] * d[2][1][j];
            v += 2 * k[0] * d[1][0][i] * d[1][0][j];
            v += 2 * k[1] * d[1][1][i] * d[1][1][j];
            v += k[0] * d[2][0][i] * d[0][0][j];
            v += k[1] * d[2][1][i] * d[0][1][j];
            m[2][i][j] = v;
        }
    #pragma GCC unroll 2
    for (int n = 0; n < 2; n++)
        #pragma GCC unroll 3
        for (int i = 0; i < 3; i++) {
            b[n][i] = (link_pair_t){0, 0};
            #pragma GCC unroll 3
            for (int r = 0; r < 3; r++)
                b[n][i] += d[n][r][i] * k[r] * bvec[r];
        }
}

/* gd_connection_outer_jet at order 2 (second = 0: order 1) of both outer
 * links (rear at phi1, front at phi2) through outer_derivs2 (b[2] not
 * computed). */
static inline __attribute__((always_inline)) void outer_jets2(const gd_model_t *m,
                                                              const double k[3][3],
                                                              const double phi[2], int second,
                                                              double mr[3][3][3],
                                                              double mf[3][3][3],
                                                              double vr[2][3], double vf[2][3])
{
    double lr = m->links[0], lm = m->links[1], lf = m->links[2];
    double c = cos(phi[0]), s = sin(phi[0]), cf = cos(phi[1]), sf = sin(phi[1]);
#define LP(r, f) ((link_pair_t){(r), (f)})
    const link_pair_t ad[3][3] = {
        {LP(c, cf), LP(-s, sf), LP(lm / 2 * s, lm / 2 * sf)},
        {LP(s, -sf), LP(c, cf), LP(-(lr / 2 + lm / 2 * c), lf / 2 + lm / 2 * cf)},
        {LP(0, 0), LP(0, 0), LP(1, 1)}};
    const link_pair_t dad[3][3] = {
        {LP(-s, -sf), LP(-c, cf), LP(lm / 2 * c, lm / 2 * cf)},
        {LP(c, -cf), LP(-s, -sf), LP(lm / 2 * s, -lm / 2 * sf)},
        {LP(0, 0), LP(0, 0), LP(0, 0)}};
    const link_pair_t adc[3][3] = {{LP(0, 0), LP(0, 0), LP(0, 0)},
                                   {LP(0, 0), LP(0, 0), LP(-lr / 2, lf / 2)},
                                   {LP(0, 0), LP(0, 0), LP(1, 1)}};
    const link_pair_t bvec[3] = {LP(0, 0), LP(lr / 2, lf / 2), LP(-1, 1)};
    const link_pair_t kp[3] = {LP(k[0][0], k[2][0]), LP(k[0][1], k[2][1]), LP(k[0][2], k[2][2])};
#undef LP
    link_pair_t mo[3][3][3], bo[2][3];
    outer_derivs2(ad, dad, adc, kp, bvec, second, mo, bo);
    #pragma GCC unroll 3
    for (int n = 0; n < 2 + second; n++)
        #pragma GCC unroll 3
        for (int i = 0; i < 3; i++)
            #pragma GCC unroll 3
            for (int j = 0; j < 3; j++) {
                mr[n][i][j] = mo[n][i][j][0];
                mf[n][i][j] = mo[n][i][j][1];
            }
    #pragma GCC unroll 2
    for (int n = 0; n < 2; n++)
        #pragma GCC unroll 3
        for (int i = 0; i < 3; i++) {
            vr[n][i] = bo[n][i][0];
            vf[n][i] = bo[n][i][1];
        }
}

/* -(sum_j f m[i][j] x[j][c] + ...) terms of middle_from_outer's
 * right-hand sides: v += f m[i][j] x[j][c] for j = 0, 1, 2. */
static inline __attribute__((always_inline)) double mul_add3(double v, double f,
                                                             const double m[3],
                                                             const double x[3][2], int c)
{
    v += f * m[0] * x[0][c];
    v += f * m[1] * x[1][c];
    v += f * m[2] * x[2][c];
    return v;
}

/* The middle-frame A with its first partials (second = 0) or also the
 * PMP's second partials (second = 1; see gd_connection_middle_pmp). */
static inline __attribute__((always_inline)) gd_status_t middle_low_order(
    const gd_model_t *m, const double k[3][3], const double phi[2], int second,
    double a[GD_NDERIV][3][2], gd_error_t *err)
{
    double mr[3][3][3], mf[3][3][3], vr[2][3], vf[2][3];
    outer_jets2(m, k, phi, second, mr, mf, vr, vf);
    double m0[3][3];
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++)
        #pragma GCC unroll 3
        for (int j = 0; j < 3; j++)
            m0[i][j] = mr[0][i][j] + mf[0][i][j] + (i == j ? k[1][i] : 0);
    gd_lu3_t lu;
    double sc = moment_scale(m);
    if (!factor_scaled(m0, sc, &lu))
        return gd_error_set(err, GD_ESINGULAR, NULL, "singular body matrix at phi = (%g, %g)",
                            phi[0], phi[1]);
    double r0[3], r1[3], r2[3], r3[3], x0[3], x1[3], x2[3], x3[3];
    /* degree 0: A */
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++) {
        r0[i] = -vr[0][i];
        r1[i] = -vf[0][i];
    }
    solve_scaled2(&lu, sc, r0, r1, x0, x1);
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++) {
        a[GD_D0][i][0] = x0[i];
        a[GD_D0][i][1] = x1[i];
    }
    /* degree 1: d1 A (columns 0, 1), d2 A (columns 0, 1) */
    const double (*a0)[2] = a[GD_D0];
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++) {
        r0[i] = -mul_add3(vr[1][i], 1, mr[1][i], a0, 0);
        r1[i] = -mul_add3(0, 1, mr[1][i], a0, 1);
        r2[i] = -mul_add3(0, 1, mf[1][i], a0, 0);
        r3[i] = -mul_add3(vf[1][i], 1, mf[1][i], a0, 1);
    }
    solve_scaled2(&lu, sc, r0, r1, x0, x1);
    solve_scaled2(&lu, sc, r2, r3, x2, x3);
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++) {
        a[GD_D1][i][0] = x0[i];
        a[GD_D1][i][1] = x1[i];
        a[GD_D2][i][0] = x2[i];
        a[GD_D2][i][1] = x3[i];
    }
    if (!second)
        return GD_OK;
    /* degree 2: d11 A column 1, d12 A (columns 0, 1), d22 A column 0 */
    const double (*a1)[2] = a[GD_D1], (*a2)[2] = a[GD_D2];
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++) {
        r0[i] = -mul_add3(mul_add3(0, 2, mr[1][i], a1, 1), 1, mr[2][i], a0, 1);
        r1[i] = -mul_add3(mul_add3(0, 1, mr[1][i], a2, 0), 1, mf[1][i], a1, 0);
        r2[i] = -mul_add3(mul_add3(0, 1, mr[1][i], a2, 1), 1, mf[1][i], a1, 1);
        r3[i] = -mul_add3(mul_add3(0, 2, mf[1][i], a2, 0), 1, mf[2][i], a0, 0);
    }
    solve_scaled2(&lu, sc, r0, r1, x0, x1);
    solve_scaled2(&lu, sc, r2, r3, x2, x3);
    #pragma GCC unroll 3
    for (int i = 0; i < 3; i++) {
        a[GD_D11][i][1] = x0[i];
        a[GD_D12][i][0] = x1[i];
        a[GD_D12][i][1] = x2[i];
        a[GD_D22][i][0] = x3[i];
    }
    return GD_OK;
}

gd_status_t gd_connection_middle_pmp(const gd_model_t *m, const double k[3][3],
                                     const double phi[2], double a[GD_NDERIV][3][2],
                                     gd_error_t *err)
{
    return middle_low_order(m, k, phi, 1, a, err);
}

/* The outer links' parts at phi1 and phi2, then the solve: the same
 * operations, in the same order, as a grid that tabulates the parts once per
 * node of each axis (core/height.c), so both give the same bits. */
static gd_status_t middle_derivs(const gd_model_t *m, const double k[3][3], const double phi[2],
                                 int order, double a[GD_NDERIV][3][2], gd_error_t *err)
{
    gd_outer_jet_t rear, front;
    gd_connection_outer_jet(m, k, GD_LINK_REAR, phi[0], order, &rear);
    gd_connection_outer_jet(m, k, GD_LINK_FRONT, phi[1], order, &front);
    return gd_connection_middle_from_outer(m, k, &rear, &front, phi, order, a, err);
}

gd_status_t gd_connection_eval(const gd_model_t *model, const gd_frame_t *frame,
                               const double phi[2], int order, gd_conn_t *out, gd_error_t *err)
{
    gd_status_t st = gd_model_validate(model, err);
    if (st != GD_OK)
        return st;
    if ((st = gd_eval_point_check(order, phi, err)) != GD_OK)
        return st;
    gd_frame_kind_t kind = frame ? frame->kind : GD_FRAME_MIDDLE;
    double k[3][3];
    gd_model_tensors(model, k);
    out->order = order;

    if (order == 0 && kind != GD_FRAME_CUSTOM) {
        double a[3][2];
        st = middle_value(model, k, phi, a, err);
        if (st != GD_OK)
            return st;
        if (kind == GD_FRAME_COM_MEAN) {
            double b[3], db[2][3];
            gd_frame_com_mean(model->links, phi, b, db);
            gd_frame_apply(a, b, db, out->A[0]);
        } else if (kind == GD_FRAME_MIDDLE) {
            memcpy(out->A[0], a, sizeof a);
        } else {
            return gd_error_set(err, GD_EINVAL, "frame", "unknown frame kind %d", (int)kind);
        }
        return GD_OK;
    }

    double ad[GD_NDERIV][3][2];
    /* order 1: middle_low_order's degree-0 and degree-1 solves are the
     * outer jets' and middle_from_outer's, the same bits */
    st = order == 1 ? middle_low_order(model, k, phi, 0, ad, err)
                    : middle_derivs(model, k, phi, order, ad, err);
    if (st != GD_OK)
        return st;
    if (kind == GD_FRAME_MIDDLE) {
        memcpy(out->A, ad, (size_t)GD_NDERIV_OF_ORDER(order) * sizeof ad[0]);
        return GD_OK;
    }
    gd_jet_t a[3][2];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 2; c++)
            a[r][c] = gd_jet_from_partials(&ad[0][r][c], 6, order);
    /* the frame change carries jets: beta is a composition of trigonometric
     * functions, and the product rule through Ad(beta^-1) A is what jets do */
    gd_jet_t b[3], db[2][3], t[3][2];
    st = gd_frame_jets(model, frame, phi, order, b, db, err);
    if (st != GD_OK)
        return st;
    gd_frame_apply_jets(a, b, db, order, t);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 2; c++)
            gd_jet_to_partials(t[r][c], order, &out->A[0][r][c], 6);
    return GD_OK;
}
