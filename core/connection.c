/* connection: the local connection A(phi) of both models and its partial
 * derivatives, in any body frame (paper eq. body_vel_connection: Purcell
 * A = -C_q^-1 C_phi, perfect fluid A = -M_bb^-1 M_bs; both are
 * A = -M_bb^-1 M_bs with M built in three_link.c from the model's link
 * tensors).  Order 0 in the middle and com_mean frames runs on plain doubles
 * (no jets); derivatives are exact, carried by Taylor jets through the solve
 * and the frame change. */
#include "connection.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "frame_jets.h"
#include "model.h"
#include "three_link.h"


gd_model_tensor_fn gd_model_tensor_fn_of(gd_model_kind_t kind)
{
    switch (kind) {
    case GD_MODEL_PURCELL: return gd_model_purcell_tensors;
    case GD_MODEL_PERFECT_FLUID: return gd_model_perfect_fluid_tensors;
    }
    return NULL;
}

static int in_range(double v, double lo, double hi)
{
    return isfinite(v) && v >= lo && v <= hi;
}

gd_status_t gd_model_validate(const gd_model_t *m, gd_error_t *err)
{
    if (!m)
        return gd_error_set(err, GD_EINVAL, "", "no model");
    if (!gd_model_tensor_fn_of(m->kind))
        return gd_error_set(err, GD_EINVAL, "/type", "unknown model kind %d", (int)m->kind);
    double lmin = INFINITY, lmax = 0;
    for (int i = 0; i < 3; i++) {
        if (!in_range(m->links[i], GD_LINK_MIN, GD_LINK_MAX)) {
            char field[32];
            snprintf(field, sizeof field, "/links/%d", i);
            return gd_error_set(err, GD_EINVAL, field, "link length %.17g is outside [%g, %g]",
                                m->links[i], GD_LINK_MIN, GD_LINK_MAX);
        }
        lmin = fmin(lmin, m->links[i]);
        lmax = fmax(lmax, m->links[i]);
    }
    if (lmax > GD_LINK_RATIO_MAX * lmin)
        return gd_error_set(err, GD_EINVAL, "/links",
                            "longest link is more than %g times the shortest", GD_LINK_RATIO_MAX);
    if (m->kind == GD_MODEL_PURCELL) {
        if (!in_range(m->drag_coefficient, GD_DRAG_COEFFICIENT_MIN, GD_DRAG_COEFFICIENT_MAX))
            return gd_error_set(err, GD_EINVAL, "/drag_coefficient",
                                "drag_coefficient %.17g is outside [%g, %g]", m->drag_coefficient,
                                GD_DRAG_COEFFICIENT_MIN, GD_DRAG_COEFFICIENT_MAX);
        if (!in_range(m->drag_ratio, GD_DRAG_RATIO_MIN, GD_DRAG_RATIO_MAX))
            return gd_error_set(err, GD_EINVAL, "/drag_ratio", "drag_ratio %.17g is outside [%g, %g]",
                                m->drag_ratio, GD_DRAG_RATIO_MIN, GD_DRAG_RATIO_MAX);
    } else {
        if (!in_range(m->aspect_ratio, GD_ASPECT_RATIO_MIN, GD_ASPECT_RATIO_MAX))
            return gd_error_set(err, GD_EINVAL, "/aspect_ratio",
                                "aspect_ratio %.17g is outside [%g, %g]", m->aspect_ratio,
                                GD_ASPECT_RATIO_MIN, GD_ASPECT_RATIO_MAX);
        if (!in_range(m->fluid_density, GD_FLUID_DENSITY_MIN, GD_FLUID_DENSITY_MAX))
            return gd_error_set(err, GD_EINVAL, "/fluid_density",
                                "fluid_density %.17g is outside [%g, %g]", m->fluid_density,
                                GD_FLUID_DENSITY_MIN, GD_FLUID_DENSITY_MAX);
        if (!in_range(m->body_density, GD_BODY_DENSITY_MIN, GD_BODY_DENSITY_MAX))
            return gd_error_set(err, GD_EINVAL, "/body_density",
                                "body_density %.17g is outside [%g, %g]", m->body_density,
                                GD_BODY_DENSITY_MIN, GD_BODY_DENSITY_MAX);
    }
    return GD_OK;
}

/* Middle-frame A at order 0: M_bb is symmetric positive definite for valid
 * parameters, but the pivot test still guards against a degenerate input. */
static gd_status_t middle_value(const gd_model_t *m, const double k[3][3], const double phi[2],
                                double a[3][2], gd_error_t *err)
{
    double mbb[3][3], mbs[3][2];
    gd_three_link_blocks(m->links, k, phi, mbb, mbs);
    gd_lu3_t lu;
    if (!gd_lu3_factor(mbb, &lu))
        return gd_error_set(err, GD_ESINGULAR, "", "singular body matrix at phi = (%g, %g)",
                            phi[0], phi[1]);
    for (int c = 0; c < 2; c++) {
        double rhs[3] = {-mbs[0][c], -mbs[1][c], -mbs[2][c]}, x[3];
        gd_lu3_solve(&lu, rhs, x);
        for (int r = 0; r < 3; r++)
            a[r][c] = x[r];
    }
    return GD_OK;
}

/* One outer link's share of M_bb, M_bs and their derivative along its own
 * joint angle: M = ad^T K ad, dM = dad^T K ad + ad^T K dad, col = ad^T K B,
 * dcol = dad^T K B (B is constant, see three_link.c). */
static void outer_first(const double ad[3][3], const double dad[3][3], const double k[3],
                        const double bvec[3], double m[3][3], double dm[3][3], double col[3],
                        double dcol[3])
{
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            double v = 0, dv = 0;
            for (int r = 0; r < 3; r++) {
                v += k[r] * ad[r][i] * ad[r][j];
                dv += k[r] * (dad[r][i] * ad[r][j] + ad[r][i] * dad[r][j]);
            }
            m[i][j] += v;
            dm[i][j] = dv;
        }
        col[i] = dcol[i] = 0;
        for (int r = 0; r < 3; r++) {
            col[i] += ad[r][i] * k[r] * bvec[r];
            dcol[i] += dad[r][i] * k[r] * bvec[r];
        }
    }
}

/* Middle-frame A and its first derivatives on doubles: A = -M^-1 B gives
 * dA/dphi_k = -M^-1 (dM/dphi_k A + dB/dphi_k), where only the rear link
 * moves with phi1 and only the front link with phi2.  a[d] = GD_D0, D1, D2. */
static gd_status_t middle_first(const gd_model_t *m, const double k[3][3], const double phi[2],
                                double a[3][3][2], gd_error_t *err)
{
    double lr = m->links[0], lm = m->links[1], lf = m->links[2];
    double c1 = cos(phi[0]), s1 = sin(phi[0]), c2 = cos(phi[1]), s2 = sin(phi[1]);
    double adr[3][3] = {{c1, -s1, lm / 2 * s1}, {s1, c1, -(lr / 2 + lm / 2 * c1)}, {0, 0, 1}};
    double dadr[3][3] = {{-s1, -c1, lm / 2 * c1}, {c1, -s1, lm / 2 * s1}, {0, 0, 0}};
    double adf[3][3] = {{c2, s2, lm / 2 * s2}, {-s2, c2, lf / 2 + lm / 2 * c2}, {0, 0, 1}};
    double dadf[3][3] = {{-s2, c2, lm / 2 * c2}, {-c2, -s2, -lm / 2 * s2}, {0, 0, 0}};
    double br[3] = {0, lr / 2, -1}, bf[3] = {0, lf / 2, 1};
    double mbb[3][3] = {{0}}, dm1[3][3], dm2[3][3], col1[3], dcol1[3], col2[3], dcol2[3];
    for (int i = 0; i < 3; i++)
        mbb[i][i] = k[1][i];
    outer_first(adr, dadr, k[0], br, mbb, dm1, col1, dcol1);
    outer_first(adf, dadf, k[2], bf, mbb, dm2, col2, dcol2);
    gd_lu3_t lu;
    if (!gd_lu3_factor(mbb, &lu))
        return gd_error_set(err, GD_ESINGULAR, "", "singular body matrix at phi = (%g, %g)",
                            phi[0], phi[1]);
    double x[3], rhs[3];
    for (int i = 0; i < 3; i++)
        rhs[i] = -col1[i];
    gd_lu3_solve(&lu, rhs, x);
    for (int i = 0; i < 3; i++) {
        a[0][i][0] = x[i];
        rhs[i] = -col2[i];
    }
    gd_lu3_solve(&lu, rhs, x);
    for (int i = 0; i < 3; i++)
        a[0][i][1] = x[i];
    for (int d = 0; d < 2; d++) {
        const double(*dm)[3] = d == 0 ? dm1 : dm2;
        for (int c = 0; c < 2; c++) {
            for (int i = 0; i < 3; i++) {
                double v = 0;
                for (int j = 0; j < 3; j++)
                    v += dm[i][j] * a[0][j][c];
                if (c == d)
                    v += d == 0 ? dcol1[i] : dcol2[i];
                rhs[i] = -v;
            }
            gd_lu3_solve(&lu, rhs, x);
            for (int i = 0; i < 3; i++)
                a[1 + d][i][c] = x[i];
        }
    }
    return GD_OK;
}

gd_status_t gd_connection_eval(const gd_model_t *model, const gd_frame_t *frame,
                               const double phi[2], int order, gd_conn_t *out, gd_error_t *err)
{
    gd_status_t st = gd_model_validate(model, err);
    if (st != GD_OK)
        return st;
    if (order < 0 || order > GD_MAX_ORDER)
        return gd_error_set(err, GD_EINVAL, "order", "derivative order %d outside 0..%d", order,
                            GD_MAX_ORDER);
    if (!isfinite(phi[0]) || !isfinite(phi[1]))
        return gd_error_set(err, GD_EINVAL, "phi", "shape is not finite");
    gd_frame_kind_t kind = frame ? frame->kind : GD_FRAME_MIDDLE;
    double k[3][3];
    gd_model_tensor_fn_of(model->kind)(model, k);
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

    gd_jet_t a[3][2];
    if (order == 1) {
        /* the most used derivative order (curvature, height functions) */
        double a1[3][3][2];
        st = middle_first(model, k, phi, a1, err);
        if (st != GD_OK)
            return st;
        if (kind == GD_FRAME_MIDDLE) {
            memcpy(out->A, a1, sizeof a1);
            return GD_OK;
        }
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 2; c++)
                a[r][c] = gd_jet_from_partials(&a1[0][r][c], 6, 1);
    } else {
        gd_jet_t mbb[3][3], mbs[3][2], rhs[3][2];
        gd_three_link_blocks_jet(model->links, k, phi, order, mbb, mbs);
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 2; c++)
                rhs[r][c] = gd_jet_scale(mbs[r][c], -1, order);
        st = gd_jet_solve3(mbb, rhs, order, a, err);
        if (st != GD_OK)
            return st;
    }
    if (kind != GD_FRAME_MIDDLE) {
        gd_jet_t b[3], db[2][3], t[3][2];
        st = gd_frame_jets(model, frame, phi, order, b, db, err);
        if (st != GD_OK)
            return st;
        gd_frame_apply_jets(a, b, db, order, t);
        memcpy(a, t, sizeof t);
    }
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 2; c++)
            gd_jet_to_partials(a[r][c], order, &out->A[0][r][c], 6);
    return GD_OK;
}
