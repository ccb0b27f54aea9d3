/* curvature: DA = dA + [A1, A2] (paper eq. surfint, with the bracket sign
 * for our xi = +A phidot; see curvature.h for the derivation) and its first
 * and second partial derivatives, in any frame via DA' = Ad(beta^-1) DA.
 *
 * Why Ad(beta^-1) DA and not the curvature of A' directly: for h = g beta,
 * A' = Ad(beta^-1) A + beta^-1 dbeta, and the Maurer-Cartan term cancels in
 * dA' + [A'1, A'2] (a gauge transformation), so only beta itself enters;
 * tests/test_curvature.c checks this against dA' + [A'1, A'2] from the
 * transformed connection.  Derivatives are carried by a small second-order
 * jet of partial derivatives (value, gradient, Hessian). */
#include <math.h>
#include <string.h>

#include "curvature.h"
#include "internal/curvature_parts.h"

typedef struct {
    double v, g[2], h[3];      /* value, d/dphi1, d/dphi2, d11, d12, d22 */
} pj_t;

static const int hess_index[2][2] = {{0, 1}, {1, 2}};

static pj_t pj_add(pj_t a, pj_t b, double sb)
{
    pj_t r;
    r.v = a.v + sb * b.v;
    for (int i = 0; i < 2; i++)
        r.g[i] = a.g[i] + sb * b.g[i];
    for (int i = 0; i < 3; i++)
        r.h[i] = a.h[i] + sb * b.h[i];
    return r;
}

static pj_t pj_mul(pj_t a, pj_t b)
{
    pj_t r;
    r.v = a.v * b.v;
    for (int i = 0; i < 2; i++)
        r.g[i] = a.g[i] * b.v + a.v * b.g[i];
    for (int i = 0; i < 2; i++)
        for (int j = i; j < 2; j++) {
            int k = hess_index[i][j];
            r.h[k] = a.h[k] * b.v + a.g[i] * b.g[j] + a.g[j] * b.g[i] + a.v * b.h[k];
        }
    return r;
}

/* cos or sin of a jet */
static pj_t pj_trig(pj_t a, int want_sin)
{
    double c = cos(a.v), s = sin(a.v);
    double f = want_sin ? s : c, f1 = want_sin ? c : -s, f2 = -f;
    pj_t r;
    r.v = f;
    for (int i = 0; i < 2; i++)
        r.g[i] = f1 * a.g[i];
    for (int i = 0; i < 2; i++)
        for (int j = i; j < 2; j++) {
            int k = hess_index[i][j];
            r.h[k] = f2 * a.g[i] * a.g[j] + f1 * a.h[k];
        }
    return r;
}

/* Index of the partial derivative with n1 d/dphi1 and n2 d/dphi2. */
static int deriv_index(int n1, int n2)
{
    int m = n1 + n2;
    return m * (m + 1) / 2 + n2;
}

/* Jet of d^(e1,e2) A[row][col] (extra derivatives e1, e2 applied first). */
static pj_t conn_jet(const gd_conn_t *c, int row, int col, int e1, int e2, int order)
{
    pj_t r;
    memset(&r, 0, sizeof r);
    r.v = c->A[deriv_index(e1, e2)][row][col];
    if (order >= 1) {
        r.g[0] = c->A[deriv_index(e1 + 1, e2)][row][col];
        r.g[1] = c->A[deriv_index(e1, e2 + 1)][row][col];
    }
    if (order >= 2) {
        r.h[0] = c->A[deriv_index(e1 + 2, e2)][row][col];
        r.h[1] = c->A[deriv_index(e1 + 1, e2 + 1)][row][col];
        r.h[2] = c->A[deriv_index(e1, e2 + 2)][row][col];
    }
    return r;
}

static pj_t beta_jet(const gd_beta_t *b, int comp, int order)
{
    pj_t r;
    memset(&r, 0, sizeof r);
    r.v = b->b[GD_D0][comp];
    if (order >= 1) {
        r.g[0] = b->b[GD_D1][comp];
        r.g[1] = b->b[GD_D2][comp];
    }
    if (order >= 2) {
        r.h[0] = b->b[GD_D11][comp];
        r.h[1] = b->b[GD_D12][comp];
        r.h[2] = b->b[GD_D22][comp];
    }
    return r;
}

void gd_se2_bracket(const double a[3], const double b[3], double out[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    out[0] = x;
    out[1] = y;
    out[2] = 0;
}

/* [a, b] on jets: the bilinear bracket's product rule */
static void pj_bracket(const pj_t a[3], const pj_t b[3], pj_t out[3])
{
    out[0] = pj_add(pj_mul(a[1], b[2]), pj_mul(a[2], b[1]), -1);
    out[1] = pj_add(pj_mul(a[2], b[0]), pj_mul(a[0], b[2]), -1);
    memset(&out[2], 0, sizeof out[2]);
}

/* Order 0 on plain doubles: the value parts of the jet arithmetic below
 * (gd_curvature_da_value, then the frame change's), operation for
 * operation, so the bits are those of the jet path. */
static gd_status_t curvature_value(const gd_model_t *model, const gd_frame_t *frame,
                                   const double phi[2], double bracket_sign, int covariant,
                                   const gd_conn_t *conn, gd_curv_t *out, gd_error_t *err)
{
    double da[3], H[3];
    gd_curvature_da_value(conn->A, bracket_sign, da);
    if (!covariant) {
        memcpy(H, da, sizeof H);
    } else {
        gd_beta_t beta;
        memset(&beta, 0, sizeof beta);
        gd_status_t st = gd_frame_beta(model, frame, phi, 0, &beta, err);
        if (st != GD_OK)
            return st;
        gd_curvature_ad_value(da, beta.b[GD_D0], H);
    }
    memset(out, 0, sizeof *out);
    #pragma GCC unroll 3
    for (int r = 0; r < 3; r++) {
        out->H[r] = H[r];
        if (!isfinite(out->H[r]))
            return gd_error_set(err, GD_ESINGULAR, NULL,
                                "curvature is not finite at (%.6g, %.6g)", phi[0], phi[1]);
    }
    return GD_OK;
}

/* DA from a connection already evaluated to order + 1: in `frame` itself
 * (covariant 0) or in the middle frame, then moved by Ad(beta^-1) (1). */
static gd_status_t curvature_from_conn(const gd_model_t *model, const gd_frame_t *frame,
                                       const double phi[2], int order, double bracket_sign,
                                       int covariant, const gd_conn_t *conn, gd_curv_t *out,
                                       gd_error_t *err)
{
    gd_status_t st;
    if (order == 0)
        return curvature_value(model, frame, phi, bracket_sign, covariant, conn, out, err);
    pj_t a1[3], a2[3], br[3], da[3];
    for (int r = 0; r < 3; r++) {
        a1[r] = conn_jet(conn, r, 0, 0, 0, order);
        a2[r] = conn_jet(conn, r, 1, 0, 0, order);
    }
    pj_bracket(a1, a2, br);
    for (int r = 0; r < 3; r++) {
        /* row-wise curl: dA2/dphi1 - dA1/dphi2 */
        pj_t curl = pj_add(conn_jet(conn, r, 1, 1, 0, order), conn_jet(conn, r, 0, 0, 1, order), -1);
        da[r] = pj_add(curl, br[r], bracket_sign);
    }
    pj_t H[3];
    if (!covariant) {
        memcpy(H, da, sizeof H);
    } else {
        gd_beta_t beta;
        memset(&beta, 0, sizeof beta);
        if ((st = gd_frame_beta(model, frame, phi, order, &beta, err)) != GD_OK)
            return st;
        pj_t px = beta_jet(&beta, 0, order), py = beta_jet(&beta, 1, order);
        pj_t th = beta_jet(&beta, 2, order);
        pj_t c = pj_trig(th, 0), s = pj_trig(th, 1);
        /* Ad(beta^-1)(v, w) = (R(th)^T (v - w (p_y, -p_x)), w) */
        pj_t wx = pj_add(da[0], pj_mul(da[2], py), -1);
        pj_t wy = pj_add(da[1], pj_mul(da[2], px), +1);
        H[0] = pj_add(pj_mul(c, wx), pj_mul(s, wy), +1);
        H[1] = pj_add(pj_mul(c, wy), pj_mul(s, wx), -1);
        H[2] = da[2];
    }
    memset(out, 0, sizeof *out);
    out->order = order;
    for (int r = 0; r < 3; r++) {
        out->H[r] = H[r].v;
        if (order >= 1)
            for (int i = 0; i < 2; i++)
                out->grad[r][i] = H[r].g[i];
        if (order >= 2)
            for (int i = 0; i < 3; i++)
                out->hess[r][i] = H[r].h[i];
        if (!isfinite(out->H[r]))
            return gd_error_set(err, GD_ESINGULAR, NULL,
                                "curvature is not finite at (%.6g, %.6g)", phi[0], phi[1]);
    }
    return GD_OK;
}

gd_status_t gd_curvature_eval_signed(const gd_model_t *model, const gd_frame_t *frame,
                                     const double phi[2], int order, double bracket_sign,
                                     gd_curv_t *out, gd_error_t *err)
{
    if (order < 0 || order > GD_CURV_MAX_ORDER)
        return gd_error_set(err, GD_EINVAL, NULL, "curvature order must be 0..%d",
                            GD_CURV_MAX_ORDER);
    int middle = !frame || frame->kind == GD_FRAME_MIDDLE;
    /* The full curvature (bracket_sign +1) is covariant, so it is built in the
     * middle frame and moved by Ad(beta^-1); dA alone (or any other bracket
     * weight) is not, so it is taken from the frame's own connection A'. */
    int covariant = !middle && bracket_sign == 1.0;
    gd_conn_t conn;
    memset(&conn, 0, sizeof conn);
    gd_status_t st = gd_connection_eval(model, covariant ? NULL : frame, phi, order + 1, &conn, err);
    if (st != GD_OK)
        return st;
    return curvature_from_conn(model, frame, phi, order, bracket_sign, covariant, &conn, out, err);
}

gd_status_t gd_curvature_from_middle(const gd_model_t *model, const gd_frame_t *frame,
                                     const double phi[2], int order, const gd_conn_t *middle,
                                     gd_curv_t *out, gd_error_t *err)
{
    int covariant = frame && frame->kind != GD_FRAME_MIDDLE;
    return curvature_from_conn(model, frame, phi, order, 1.0, covariant, middle, out, err);
}

gd_status_t gd_curvature_eval(const gd_model_t *model, const gd_frame_t *frame,
                              const double phi[2], int order, gd_curv_t *out, gd_error_t *err)
{
    return gd_curvature_eval_signed(model, frame, phi, order, 1.0, out, err);
}
