/* frame: body-frame changes (paper section "Minimum Perturbation Body Frames"
 * and GeometricSystemPlotter's "com-mean" frame).
 *
 * A frame is beta(phi) in SE(2), the new frame's pose in the middle frame, so
 * the new pose is h = g beta.  Then h^-1 dh/dt = Ad(beta^-1) (g^-1 dg/dt) +
 * beta^-1 dbeta/dt, and with xi = +A phidot:
 *   A'_k = Ad(beta^-1) A_k + beta^-1 dbeta/dphi_k,
 * where beta^-1 dbeta/dphi_k as a twist is (R(theta_b)^T dp_b/dphi_k,
 * dtheta_b/dphi_k).  The second term is a gradient, so it drops out of the
 * curvature and DA' = Ad(beta^-1) DA.
 *
 * com_mean: position at the length-weighted centroid of the three link
 * centres, orientation at the length-weighted mean of the link angles
 * (-phi1, 0, phi2) relative to the middle link.  Weighted by length for both
 * models, so for perfect-fluid links it is not exactly the centre of mass
 * (the mass of an ellipse goes with L^2, not L). */
#include "internal/frame_jets.h"

#include <math.h>
#include <string.h>

static void com_mean_jets(const double links[3], const double phi[2], int order, gd_jet_t b[3],
                          gd_jet_t db[2][3])
{
    double lr = links[0], lm = links[1], lf = links[2], lt = lr + lm + lf;
    gd_jet_t c1, s1, c2, s2;
    gd_jet_cos_sin(gd_jet_var(phi[0], 0), order, &c1, &s1);
    gd_jet_cos_sin(gd_jet_var(phi[1], 1), order, &c2, &s2);
    /* centres: rear (-lm/2 - lr/2 c1, lr/2 s1), front (lm/2 + lf/2 c2, lf/2 s2) */
    double wr = lr / lt, wf = lf / lt;
    b[0] = gd_jet_add(gd_jet_const(wr * (-lm / 2) + wf * (lm / 2)),
                      gd_jet_add(gd_jet_scale(c1, -wr * lr / 2, order),
                                 gd_jet_scale(c2, wf * lf / 2, order), order),
                      order);
    b[1] = gd_jet_add(gd_jet_scale(s1, wr * lr / 2, order), gd_jet_scale(s2, wf * lf / 2, order),
                      order);
    b[2] = gd_jet_add(gd_jet_scale(gd_jet_var(phi[0], 0), -wr, order),
                      gd_jet_scale(gd_jet_var(phi[1], 1), wf, order), order);
    /* d/dphi1: (wr lr/2 s1, wr lr/2 c1, -wr); d/dphi2: (-wf lf/2 s2, wf lf/2 c2, wf) */
    db[0][0] = gd_jet_scale(s1, wr * lr / 2, order);
    db[0][1] = gd_jet_scale(c1, wr * lr / 2, order);
    db[0][2] = gd_jet_const(-wr);
    db[1][0] = gd_jet_scale(s2, -wf * lf / 2, order);
    db[1][1] = gd_jet_scale(c2, wf * lf / 2, order);
    db[1][2] = gd_jet_const(wf);
}

void gd_frame_com_mean(const double links[3], const double phi[2], double b[3], double db[2][3])
{
    double lr = links[0], lm = links[1], lf = links[2], lt = lr + lm + lf;
    double wr = lr / lt, wf = lf / lt;
    double c1 = cos(phi[0]), s1 = sin(phi[0]), c2 = cos(phi[1]), s2 = sin(phi[1]);
    b[0] = wr * (-lm / 2 - lr / 2 * c1) + wf * (lm / 2 + lf / 2 * c2);
    b[1] = wr * lr / 2 * s1 + wf * lf / 2 * s2;
    b[2] = -wr * phi[0] + wf * phi[1];
    db[0][0] = wr * lr / 2 * s1;
    db[0][1] = wr * lr / 2 * c1;
    db[0][2] = -wr;
    db[1][0] = -wf * lf / 2 * s2;
    db[1][1] = wf * lf / 2 * c2;
    db[1][2] = wf;
}

static gd_status_t custom_beta(const gd_frame_t *frame, const double phi[2], int order,
                               gd_beta_t *out, gd_error_t *err)
{
    const char *name = frame->name ? frame->name : "custom";
    if (!frame->beta_fn)
        return gd_error_set(err, GD_EINVAL, "frame", "frame \"%s\" has no beta function", name);
    if (order > GD_MAX_ORDER)
        return gd_error_set(err, GD_EINVAL, "frame",
                            "frame \"%s\" supplies beta only to order %d, %d needed", name,
                            GD_MAX_ORDER, order);
    memset(out, 0, sizeof *out);
    gd_status_t st = frame->beta_fn(frame->beta_data, phi, order, out, err);
    if (st != GD_OK)
        return gd_error_set(err, st, "frame", "frame \"%s\": beta failed", name);
    if (out->order < order)
        return gd_error_set(err, GD_EINVAL, "frame",
                            "frame \"%s\" supplied beta to order %d, %d needed", name, out->order,
                            order);
    for (int p = 0; p < GD_NDERIV_OF_ORDER(order); p++)
        for (int i = 0; i < 3; i++)
            if (!isfinite(out->b[p][i]))
                return gd_error_set(err, GD_EINVAL, "frame",
                                    "frame \"%s\" returned a non-finite beta", name);
    return GD_OK;
}

gd_status_t gd_eval_point_check(int order, const double phi[2], gd_error_t *err)
{
    if (order < 0 || order > GD_MAX_ORDER)
        return gd_error_set(err, GD_EINVAL, "order", "derivative order %d outside 0..%d", order,
                            GD_MAX_ORDER);
    if (!isfinite(phi[0]) || !isfinite(phi[1]))
        return gd_error_set(err, GD_EINVAL, "phi", "shape is not finite");
    return GD_OK;
}

gd_status_t gd_frame_beta(const gd_model_t *model, const gd_frame_t *frame, const double phi[2],
                          int order, gd_beta_t *out, gd_error_t *err)
{
    gd_status_t st = gd_eval_point_check(order, phi, err);
    if (st != GD_OK)
        return st;
    gd_frame_kind_t kind = frame ? frame->kind : GD_FRAME_MIDDLE;
    if (kind == GD_FRAME_CUSTOM)
        return custom_beta(frame, phi, order, out, err);
    memset(out, 0, sizeof *out);
    out->order = order;
    if (kind == GD_FRAME_MIDDLE)
        return GD_OK;
    if (kind != GD_FRAME_COM_MEAN)
        return gd_error_set(err, GD_EINVAL, "frame", "unknown frame kind %d", (int)kind);
    gd_jet_t b[3], db[2][3];
    com_mean_jets(model->links, phi, order, b, db);
    for (int i = 0; i < 3; i++)
        gd_jet_to_partials(b[i], order, &out->b[0][i], 3);
    return GD_OK;
}

gd_status_t gd_frame_jets(const gd_model_t *model, const gd_frame_t *frame, const double phi[2],
                          int order, gd_jet_t b[3], gd_jet_t db[2][3], gd_error_t *err)
{
    gd_frame_kind_t kind = frame ? frame->kind : GD_FRAME_MIDDLE;
    if (kind == GD_FRAME_MIDDLE) {
        for (int i = 0; i < 3; i++) {
            b[i] = gd_jet_const(0);
            db[0][i] = db[1][i] = gd_jet_const(0);
        }
        return GD_OK;
    }
    if (kind == GD_FRAME_COM_MEAN) {
        com_mean_jets(model->links, phi, order, b, db);
        return GD_OK;
    }
    if (kind != GD_FRAME_CUSTOM)
        return gd_error_set(err, GD_EINVAL, "frame", "unknown frame kind %d", (int)kind);
    gd_beta_t beta;
    gd_status_t st = custom_beta(frame, phi, order + 1, &beta, err);
    if (st != GD_OK)
        return st;
    for (int i = 0; i < 3; i++) {
        gd_jet_t full = gd_jet_from_partials(&beta.b[0][i], 3, order + 1);
        b[i] = full;
        db[0][i] = gd_jet_diff(full, 0, order);
        db[1][i] = gd_jet_diff(full, 1, order);
    }
    return GD_OK;
}

void gd_frame_apply_jets(const gd_jet_t a[3][2], const gd_jet_t b[3], const gd_jet_t db[2][3],
                         int order, gd_jet_t out[3][2])
{
    gd_jet_t c, s;
    gd_jet_cos_sin(b[2], order, &c, &s);
    /* translation of beta^-1: (x', y') = -R^T p */
    gd_jet_t xp = gd_jet_scale(gd_jet_add(gd_jet_mul(c, b[0], order), gd_jet_mul(s, b[1], order),
                                          order), -1, order);
    gd_jet_t yp = gd_jet_sub(gd_jet_mul(s, b[0], order), gd_jet_mul(c, b[1], order), order);
    for (int k = 0; k < 2; k++) {
        gd_jet_t t0 = gd_jet_add(gd_jet_mul(c, db[k][0], order), gd_jet_mul(s, db[k][1], order), order);
        gd_jet_t t1 = gd_jet_sub(gd_jet_mul(c, db[k][1], order), gd_jet_mul(s, db[k][0], order), order);
        gd_jet_t ax = a[0][k], ay = a[1][k], aw = a[2][k];
        out[0][k] = gd_jet_add(gd_jet_add(gd_jet_mul(c, ax, order), gd_jet_mul(s, ay, order), order),
                               gd_jet_add(gd_jet_mul(yp, aw, order), t0, order), order);
        out[1][k] = gd_jet_add(gd_jet_sub(gd_jet_mul(c, ay, order), gd_jet_mul(s, ax, order), order),
                               gd_jet_sub(t1, gd_jet_mul(xp, aw, order), order), order);
        out[2][k] = gd_jet_add(aw, db[k][2], order);
    }
}

void gd_frame_apply(const double a[3][2], const double b[3], const double db[2][3],
                    double out[3][2])
{
    double c = cos(b[2]), s = sin(b[2]);
    double xp = -(c * b[0] + s * b[1]), yp = s * b[0] - c * b[1];
    for (int k = 0; k < 2; k++) {
        double ax = a[0][k], ay = a[1][k], aw = a[2][k];
        out[0][k] = c * ax + s * ay + yp * aw + c * db[k][0] + s * db[k][1];
        out[1][k] = -s * ax + c * ay - xp * aw + c * db[k][1] - s * db[k][0];
        out[2][k] = aw + db[k][2];
    }
}

gd_status_t gd_frame_transform(const gd_conn_t *a, const gd_beta_t *beta, int order,
                               gd_conn_t *out, gd_error_t *err)
{
    if (order < 0 || order > a->order || order + 1 > beta->order || order + 1 > GD_MAX_ORDER)
        return gd_error_set(err, GD_EINVAL, "order",
                            "frame change to order %d needs A to order %d (have %d) and beta to "
                            "order %d (have %d, at most %d)", order, order, a->order, order + 1,
                            beta->order, GD_MAX_ORDER);
    gd_jet_t aj[3][2], b[3], db[2][3], r[3][2];
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 2; k++)
            aj[i][k] = gd_jet_from_partials(&a->A[0][i][k], 6, order);
        gd_jet_t full = gd_jet_from_partials(&beta->b[0][i], 3, order + 1);
        b[i] = full;
        db[0][i] = gd_jet_diff(full, 0, order);
        db[1][i] = gd_jet_diff(full, 1, order);
    }
    gd_frame_apply_jets(aj, b, db, order, r);
    memset(out, 0, sizeof *out);
    out->order = order;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 2; k++)
            gd_jet_to_partials(r[i][k], order, &out->A[0][i][k], 6);
    return GD_OK;
}
