/* metric: G(phi) = M_ss - M_bs^T M_bb^-1 M_bs, the Schur complement of the
 * body block of M = sum_i J_i^T K_i J_i (paper eqs. jacobian and
 * T_M_blocks; derivation of the frame change in metric.h).
 *
 * Derivatives of the blocks come from the link Jacobians: B_i = h_i^-1
 * dh_i/dphi is constant, and differentiating Ad(h_i^-1) Ad(h_i) = I with
 * d Ad(h_i) = Ad(h_i) ad(h_i^-1 dh_i) gives
 *     d Ad(h_i^-1) / dphi_k = -ad(B_i e_k) Ad(h_i^-1),
 * with ad(v_x, v_y, w) = [[0, -w, v_y], [w, 0, -v_x], [0, 0, 0]] (the
 * derivative of se2.h's Ad at the identity).  A frame change is carried by
 * the Taylor jets of core/jet.h (order 1), through which beta and dbeta
 * arrive from core/frame.c. */
#include "metric.h"

#include <math.h>
#include <string.h>

#include "internal/frame_jets.h"
#include "internal/jet.h"
#include "internal/three_link.h"
#include "model.h"

gd_metric_meaning_t gd_metric_meaning_of(const gd_model_t *model)
{
    return model->desc->metric_meaning;
}

static void ad_of_twist(const double v[3], double m[3][3])
{
    double a[3][3] = {{0, -v[2], v[1]}, {v[2], 0, -v[0]}, {0, 0, 0}};
    memcpy(m, a, sizeof a);
}

/* d M_ss / dphi_k of a descriptor's own shape-block terms (the links'
 * part, sum B^T K B, is constant): the descriptor gives values only, so
 * these come from central differences with steps h and h/2 combined by
 * Richardson extrapolation (error O(h^4), about 1e-11 relative for smooth
 * terms at h = 1e-3). */
#define GD_METRIC_SHAPE_BLOCK_STEP 1e-3

static void shape_block_derivs(const gd_model_t *model, const double phi[2], double d[2][2][2])
{
    for (int k = 0; k < 2; k++) {
        double est[2][2][2];
        for (int s = 0; s < 2; s++) {
            double h = s == 0 ? GD_METRIC_SHAPE_BLOCK_STEP : GD_METRIC_SHAPE_BLOCK_STEP / 2;
            double pp[2] = {phi[0], phi[1]}, pm[2] = {phi[0], phi[1]}, mp[2][2], mm[2][2];
            pp[k] += h;
            pm[k] -= h;
            gd_model_shape_block(model, pp, mp);
            gd_model_shape_block(model, pm, mm);
            for (int i = 0; i < 2; i++)
                for (int j = 0; j < 2; j++)
                    est[s][i][j] = (mp[i][j] - mm[i][j]) / (2 * h);
        }
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                d[k][i][j] = (4 * est[1][i][j] - est[0][i][j]) / 3;
    }
}

/* Middle-frame blocks: values and, at order 1, partial derivatives. */
static void middle_blocks(const gd_model_t *model, const double k[3][3], const double phi[2],
                          int order, gd_metric_blocks_t *out)
{
    memset(out, 0, sizeof *out);
    out->order = order;
    gd_three_link_blocks(model->links, k, phi, out->mbb[0], out->mbs[0]);
    gd_model_shape_block(model, phi, out->mss[0]);
    if (order >= 1 && model->desc->shape_block) {
        double d[2][2][2];
        shape_block_derivs(model, phi, d);
        memcpy(out->mss[1], d[0], sizeof d[0]);
        memcpy(out->mss[2], d[1], sizeof d[1]);
    }
    for (int link = 0; order >= 1 && link < 3; link++) {
        double ad[3][3], b[3][2];
        gd_three_link_jacobian(model->links, phi, link, ad, b);
        const double *kk = k[link];
        for (int d = 0; d < 2; d++) {
            double col[3] = {b[0][d], b[1][d], b[2][d]}, adv[3][3], dad[3][3];
            ad_of_twist(col, adv);
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    dad[i][j] = 0;
                    for (int r = 0; r < 3; r++)
                        dad[i][j] -= adv[i][r] * ad[r][j];
                }
            for (int i = 0; i < 3; i++) {
                for (int j = 0; j < 3; j++) {
                    double v = 0;
                    for (int r = 0; r < 3; r++)
                        v += kk[r] * (dad[r][i] * ad[r][j] + ad[r][i] * dad[r][j]);
                    out->mbb[1 + d][i][j] += v;
                }
                for (int q = 0; q < 2; q++) {
                    double v = 0;
                    for (int r = 0; r < 3; r++)
                        v += dad[r][i] * kk[r] * b[r][q];
                    out->mbs[1 + d][i][q] += v;
                }
            }
        }
    }
}

/* ---- frame change on order-1 jets -------------------------------------- */

static gd_jet_t jet_of(const double *d0, const double *d1, const double *d2, int order)
{
    gd_jet_t j = gd_jet_const(*d0);
    if (order >= 1) {
        j.c[GD_D1] = *d1;
        j.c[GD_D2] = *d2;
    }
    return j;
}

static void store(gd_jet_t j, int order, double *d0, double *d1, double *d2)
{
    *d0 = j.c[GD_D0];
    if (order >= 1) {
        *d1 = j.c[GD_D1];
        *d2 = j.c[GD_D2];
    }
}

/* sum_r a[r][i] b[r][j] over jets: (a^T b)[i][j] */
static gd_jet_t dot_col(const gd_jet_t *a, int sa, int ia, const gd_jet_t *b, int sb, int ib,
                        int order)
{
    gd_jet_t s = gd_jet_const(0);
    for (int r = 0; r < 3; r++)
        s = gd_jet_add(s, gd_jet_mul(a[r * sa + ia], b[r * sb + ib], order), order);
    return s;
}

static gd_status_t transform_blocks(const gd_model_t *model, const gd_frame_t *frame,
                                    const double phi[2], gd_metric_blocks_t *bl, gd_error_t *err)
{
    int o = bl->order;
    gd_jet_t b[3], db[2][3];
    gd_status_t st = gd_frame_jets(model, frame, phi, o, b, db, err);
    if (st != GD_OK)
        return st;
    gd_jet_t c, s;
    gd_jet_cos_sin(b[2], o, &c, &s);
    /* T = Ad(beta) = [[c, -s, y], [s, c, -x], [0, 0, 1]] */
    gd_jet_t t[3][3] = {{c, gd_jet_scale(s, -1, o), b[1]},
                        {s, c, gd_jet_scale(b[0], -1, o)},
                        {gd_jet_const(0), gd_jet_const(0), gd_jet_const(1)}};
    /* Gamma_k = (R^T dp_k, dtheta_k), V = T Gamma */
    gd_jet_t gam[3][2], v[3][2];
    for (int kk = 0; kk < 2; kk++) {
        gam[0][kk] = gd_jet_add(gd_jet_mul(c, db[kk][0], o), gd_jet_mul(s, db[kk][1], o), o);
        gam[1][kk] = gd_jet_sub(gd_jet_mul(c, db[kk][1], o), gd_jet_mul(s, db[kk][0], o), o);
        gam[2][kk] = db[kk][2];
    }
    for (int i = 0; i < 3; i++)
        for (int kk = 0; kk < 2; kk++) {
            gd_jet_t acc = gd_jet_const(0);
            for (int r = 0; r < 3; r++)
                acc = gd_jet_add(acc, gd_jet_mul(t[i][r], gam[r][kk], o), o);
            v[i][kk] = acc;
        }
    gd_jet_t m[3][3], bs[3][2], ss[2][2];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            m[i][j] = jet_of(&bl->mbb[0][i][j], &bl->mbb[1][i][j], &bl->mbb[2][i][j], o);
        for (int q = 0; q < 2; q++)
            bs[i][q] = jet_of(&bl->mbs[0][i][q], &bl->mbs[1][i][q], &bl->mbs[2][i][q], o);
    }
    for (int p = 0; p < 2; p++)
        for (int q = 0; q < 2; q++)
            ss[p][q] = jet_of(&bl->mss[0][p][q], &bl->mss[1][p][q], &bl->mss[2][p][q], o);
    /* M T, M V, then the new blocks */
    gd_jet_t mt[3][3], mv[3][2], w[3][2];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            gd_jet_t acc = gd_jet_const(0);
            for (int r = 0; r < 3; r++)
                acc = gd_jet_add(acc, gd_jet_mul(m[i][r], t[r][j], o), o);
            mt[i][j] = acc;
        }
        for (int q = 0; q < 2; q++) {
            gd_jet_t acc = gd_jet_const(0);
            for (int r = 0; r < 3; r++)
                acc = gd_jet_add(acc, gd_jet_mul(m[i][r], v[r][q], o), o);
            mv[i][q] = acc;
            w[i][q] = gd_jet_sub(bs[i][q], acc, o);
        }
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            store(dot_col(&t[0][0], 3, i, &mt[0][0], 3, j, o), o, &bl->mbb[0][i][j],
                  &bl->mbb[1][i][j], &bl->mbb[2][i][j]);
        for (int q = 0; q < 2; q++)
            store(dot_col(&t[0][0], 3, i, &w[0][0], 2, q, o), o, &bl->mbs[0][i][q],
                  &bl->mbs[1][i][q], &bl->mbs[2][i][q]);
    }
    for (int p = 0; p < 2; p++)
        for (int q = 0; q < 2; q++) {
            gd_jet_t e = ss[p][q];
            e = gd_jet_sub(e, dot_col(&v[0][0], 2, p, &bs[0][0], 2, q, o), o);
            e = gd_jet_sub(e, dot_col(&bs[0][0], 2, p, &v[0][0], 2, q, o), o);
            e = gd_jet_add(e, dot_col(&v[0][0], 2, p, &mv[0][0], 2, q, o), o);
            store(e, o, &bl->mss[0][p][q], &bl->mss[1][p][q], &bl->mss[2][p][q]);
        }
    return GD_OK;
}

gd_status_t gd_metric_blocks(const gd_model_t *model, const gd_frame_t *frame,
                             const double phi[2], int order, gd_metric_blocks_t *out,
                             gd_error_t *err)
{
    gd_status_t st = gd_model_validate(model, err);
    if (st != GD_OK)
        return st;
    if (order < 0 || order > 1)
        return gd_error_set(err, GD_EINVAL, "order", "metric derivative order %d outside 0..1",
                            order);
    if (!isfinite(phi[0]) || !isfinite(phi[1]))
        return gd_error_set(err, GD_EINVAL, "phi", "shape is not finite");
    double k[3][3];
    gd_model_tensors(model, k);
    middle_blocks(model, k, phi, order, out);
    gd_frame_kind_t kind = frame ? frame->kind : GD_FRAME_MIDDLE;
    if (kind == GD_FRAME_MIDDLE)
        return GD_OK;
    return transform_blocks(model, frame, phi, out, err);
}

/* ---- the Schur complement ---------------------------------------------- */

/* Cholesky of D M D, D = diag(1/sqrt(M_ii)): unit diagonal, so the pivot
 * test below is independent of the length unit (M_bb mixes forces and
 * moments) and of the frame.  Returns 0 when M is not positive definite. */
#define GD_METRIC_PIVOT_MIN 1e-13

static int cholesky_scaled(const double m[3][3], double l[3][3], double dscale[3])
{
    for (int i = 0; i < 3; i++) {
        if (!(m[i][i] > 0) || !isfinite(m[i][i]))
            return 0;
        dscale[i] = 1 / sqrt(m[i][i]);
    }
    memset(l, 0, 9 * sizeof(double));
    for (int j = 0; j < 3; j++) {
        double d = m[j][j] * dscale[j] * dscale[j];
        for (int r = 0; r < j; r++)
            d -= l[j][r] * l[j][r];
        if (!(d > GD_METRIC_PIVOT_MIN))
            return 0;
        l[j][j] = sqrt(d);
        for (int i = j + 1; i < 3; i++) {
            double v = m[i][j] * dscale[i] * dscale[j];
            for (int r = 0; r < j; r++)
                v -= l[i][r] * l[j][r];
            l[i][j] = v / l[j][j];
        }
    }
    return 1;
}

/* x = M^-1 y through the scaled factor: M = D^-1 L L^T D^-1. */
static void cholesky_solve(const double l[3][3], const double dscale[3], const double y[3],
                           double x[3])
{
    double z[3];
    for (int i = 0; i < 3; i++) {
        double v = y[i] * dscale[i];
        for (int r = 0; r < i; r++)
            v -= l[i][r] * z[r];
        z[i] = v / l[i][i];
    }
    for (int i = 2; i >= 0; i--) {
        double v = z[i];
        for (int r = i + 1; r < 3; r++)
            v -= l[r][i] * x[r];
        x[i] = v / l[i][i];
    }
    for (int i = 0; i < 3; i++)
        x[i] *= dscale[i];
}

/* Smallest eigenvalue of a symmetric 2x2 relative to the largest, below
 * which G is refused: a metric this degenerate makes the metric length of
 * some gaits meaningless (a direction costs nothing). */
#define GD_METRIC_EIG_RATIO_MIN 1e-12

gd_status_t gd_metric_schur(const gd_metric_blocks_t *bl, const double phi[2], gd_metric_t *out,
                            double a_out[3][2], gd_error_t *err)
{
    double l[3][3], dscale[3], a[3][2];
    if (!cholesky_scaled(bl->mbb[0], l, dscale))
        return gd_error_set(err, GD_ESINGULAR, NULL,
                            "the body block M_bb of the model's matrix M is not positive "
                            "definite at phi = (%g, %g): its link tensors are not a "
                            "dissipation or a kinetic energy", phi[0], phi[1]);
    for (int c = 0; c < 2; c++) {
        double y[3] = {-bl->mbs[0][0][c], -bl->mbs[0][1][c], -bl->mbs[0][2][c]}, x[3];
        cholesky_solve(l, dscale, y, x);
        for (int r = 0; r < 3; r++)
            a[r][c] = x[r];
    }
    memset(out, 0, sizeof *out);
    out->order = bl->order;
    /* G = M_ss + M_bs^T A (= M_ss - M_bs^T M_bb^-1 M_bs) */
    for (int p = 0; p < 2; p++)
        for (int q = 0; q < 2; q++) {
            double v = 0, w = 0;
            for (int r = 0; r < 3; r++) {
                v += bl->mbs[0][r][p] * a[r][q];
                w += bl->mbs[0][r][q] * a[r][p];
            }
            out->G[0][p][q] = bl->mss[0][p][q] + 0.5 * (v + w);
        }
    for (int d = 1; d <= 2 * bl->order; d++)
        for (int p = 0; p < 2; p++)
            for (int q = 0; q < 2; q++) {
                /* dM_ss + dM_bs^T A + A^T dM_bs + A^T dM_bb A */
                double v = bl->mss[d][p][q];
                for (int r = 0; r < 3; r++) {
                    v += bl->mbs[d][r][p] * a[r][q] + a[r][p] * bl->mbs[d][r][q];
                    for (int c = 0; c < 3; c++)
                        v += a[r][p] * bl->mbb[d][r][c] * a[c][q];
                }
                out->G[d][p][q] = v;
            }
    for (int d = 0; d <= 2 * bl->order; d++) {
        /* the blocks of a changed frame are symmetric only to rounding */
        double sym = 0.5 * (out->G[d][0][1] + out->G[d][1][0]);
        out->G[d][0][1] = out->G[d][1][0] = sym;
    }
    double g00 = out->G[0][0][0], g11 = out->G[0][1][1], g01 = out->G[0][0][1];
    double mean = 0.5 * (g00 + g11), rad = hypot(0.5 * (g00 - g11), g01);
    double lmax = mean + rad, lmin = mean - rad;
    if (!isfinite(lmax) || !isfinite(lmin))
        return gd_error_set(err, GD_EINVAL, NULL, "the metric G at phi = (%g, %g) is not finite",
                            phi[0], phi[1]);
    if (!(lmax > 0) || !(lmin > GD_METRIC_EIG_RATIO_MIN * lmax))
        return gd_error_set(err, GD_ESINGULAR, NULL,
                            "the metric G at phi = (%g, %g) is not positive definite "
                            "(eigenvalues %.6g, %.6g): the model's link tensors are not a "
                            "dissipation or a kinetic energy", phi[0], phi[1], lmin, lmax);
    if (a_out)
        memcpy(a_out, a, sizeof a);
    return GD_OK;
}

gd_status_t gd_metric_eval(const gd_model_t *model, const gd_frame_t *frame, const double phi[2],
                           int order, gd_metric_t *out, gd_error_t *err)
{
    gd_metric_blocks_t bl;
    gd_status_t st = gd_metric_blocks(model, frame, phi, order, &bl, err);
    if (st != GD_OK)
        return st;
    return gd_metric_schur(&bl, phi, out, NULL, err);
}
