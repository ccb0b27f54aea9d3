/* test_connection_frames: body-frame changes.
 *
 * - com_mean beta against the definition (length-weighted centroid of link
 *   centres from the joint geometry, length-weighted mean link angle);
 * - A' against Ad(beta^-1) A + beta^-1 dbeta/dphi built from the SE(2)
 *   functions with dbeta from Richardson-extrapolated differences of beta;
 * - integrating the body velocity in both frames along a gait gives poses
 *   related by h = g beta(phi) at every time (the frame-change law itself);
 * - curvature covariance DA' = Ad(beta^-1) DA, which holds only with the
 *   bracket sign belonging to xi = +A phidot (derived below);
 * - custom frames through beta_fn, and their order limits;
 * - the sign convention: a small counter-clockwise circle moves Purcell's
 *   swimmer toward -x (the API contract's convention as the README documents
 *   it, as in GeometricSystemPlotter). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "connection.h"
#include "internal/se2.h"

static const gd_model_t models[] = {
    {.desc = &gd_model_purcell, .links = {1, 1, 1}, .params = {1, 2}},
    {.desc = &gd_model_purcell, .links = {0.6, 1.3, 0.9}, .params = {2, 1.4}},
    {.desc = &gd_model_perfect_fluid, .links = {0.5, 1, 0.5}, .params = {0.2, 1, 1}},
    {.desc = &gd_model_perfect_fluid, .links = {0.8, 1, 0.4}, .params = {0.5, 1.2, 0.7}},
};
#define NM (sizeof models / sizeof models[0])
static const gd_frame_t com_mean = {.kind = GD_FRAME_COM_MEAN, .name = "com_mean"};

static void conn(const gd_model_t *m, const gd_frame_t *f, const double phi[2], int order,
                 gd_conn_t *c)
{
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_connection_eval(m, f, phi, order, c, &e), GD_OK);
}

static gd_se2_t beta0(const gd_model_t *m, const double phi[2])
{
    gd_beta_t b;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_frame_beta(m, &com_mean, phi, 0, &b, &e), GD_OK);
    return (gd_se2_t){b.b[0][0], b.b[0][1], b.b[0][2]};
}

static void test_com_mean_beta_definition(void **state)
{
    (void)state;
    for (size_t i = 0; i < NM; i++) {
        const double *l = models[i].links;
        for (double p1 = -2; p1 <= 2; p1 += 0.8)
            for (double p2 = -2; p2 <= 2; p2 += 0.8) {
                double phi[2] = {p1, p2};
                /* rear joint (-l_m/2, 0), rear link direction angle -phi1 */
                double rc[2] = {-l[1] / 2 - l[0] / 2 * cos(-p1), -l[0] / 2 * sin(-p1)};
                double fc[2] = {l[1] / 2 + l[2] / 2 * cos(p2), l[2] / 2 * sin(p2)};
                double lt = l[0] + l[1] + l[2];
                gd_se2_t b = beta0(&models[i], phi);
                assert_true(fabs(b.x - (l[0] * rc[0] + l[2] * fc[0]) / lt) < 1e-15);
                assert_true(fabs(b.y - (l[0] * rc[1] + l[2] * fc[1]) / lt) < 1e-15);
                assert_true(fabs(b.theta - (-l[0] * p1 + l[2] * p2) / lt) < 1e-15);
            }
    }
    /* middle: identity with no derivatives */
    gd_beta_t b;
    gd_error_t e;
    gd_error_init(&e);
    double phi[2] = {0.3, 0.4};
    assert_int_equal(gd_frame_beta(&models[0], NULL, phi, 3, &b, &e), GD_OK);
    for (int d = 0; d < GD_NDERIV; d++)
        for (int k = 0; k < 3; k++)
            assert_true(b.b[d][k] == 0);
}

/* dbeta/dphi_k by Richardson-extrapolated central differences (error ~h^4). */
static void beta_gradient_fd(const gd_model_t *m, const double phi[2], int k, double out[3])
{
    double d[2][3];
    for (int s = 0; s < 2; s++) {
        double h = s ? 1e-3 : 2e-3;
        double pp[2] = {phi[0], phi[1]}, pm[2] = {phi[0], phi[1]};
        pp[k] += h;
        pm[k] -= h;
        gd_se2_t a = beta0(m, pp), b = beta0(m, pm);
        d[s][0] = (a.x - b.x) / (2 * h);
        d[s][1] = (a.y - b.y) / (2 * h);
        d[s][2] = (a.theta - b.theta) / (2 * h);
    }
    for (int i = 0; i < 3; i++)
        out[i] = (4 * d[1][i] - d[0][i]) / 3;
}

static void test_com_mean_is_transformed_middle(void **state)
{
    (void)state;
    for (size_t i = 0; i < NM; i++)
        for (double p1 = -2.2; p1 <= 2.2; p1 += 0.55)
            for (double p2 = -2.2; p2 <= 2.2; p2 += 0.55) {
                double phi[2] = {p1, p2};
                gd_conn_t a, ac;
                conn(&models[i], NULL, phi, 0, &a);
                conn(&models[i], &com_mean, phi, 0, &ac);
                gd_se2_t b = beta0(&models[i], phi);
                double ad[3][3];
                gd_se2_adjoint(gd_se2_inverse(b), ad);
                for (int k = 0; k < 2; k++) {
                    double db[3];
                    beta_gradient_fd(&models[i], phi, k, db);
                    /* beta^-1 dbeta as a twist: (R(theta_b)^T dp, dtheta) */
                    double c = cos(b.theta), s = sin(b.theta);
                    double tw[3] = {c * db[0] + s * db[1], -s * db[0] + c * db[1], db[2]};
                    for (int r = 0; r < 3; r++) {
                        double want = tw[r];
                        for (int j = 0; j < 3; j++)
                            want += ad[r][j] * a.A[0][j][k];
                        assert_true(fabs(ac.A[0][r][k] - want) < 1e-9);
                    }
                }
            }
}

/* RK4 on (x, y, theta) with dq/dt = R(theta) A(phi(t)) phidot(t) for the gait
 * phi(t) = c + r (cos t, sin t) (counter-clockwise for r > 0), t in [0, 2 pi]. */
typedef struct {
    const gd_model_t *m;
    const gd_frame_t *f;
    double c[2], r;
} gait_t;

static void rhs(const gait_t *g, double t, const double q[3], double dq[3])
{
    double phi[2] = {g->c[0] + g->r * cos(t), g->c[1] + g->r * sin(t)};
    double dphi[2] = {-g->r * sin(t), g->r * cos(t)};
    gd_conn_t a;
    conn(g->m, g->f, phi, 0, &a);
    double xi[3];
    for (int i = 0; i < 3; i++)
        xi[i] = a.A[0][i][0] * dphi[0] + a.A[0][i][1] * dphi[1];
    dq[0] = cos(q[2]) * xi[0] - sin(q[2]) * xi[1];
    dq[1] = sin(q[2]) * xi[0] + cos(q[2]) * xi[1];
    dq[2] = xi[2];
}

static void integrate(const gait_t *g, double t1, int steps, double q[3])
{
    double h = t1 / steps;
    for (int n = 0; n < steps; n++) {
        double t = n * h, k1[3], k2[3], k3[3], k4[3], y[3];
        rhs(g, t, q, k1);
        for (int i = 0; i < 3; i++)
            y[i] = q[i] + h / 2 * k1[i];
        rhs(g, t + h / 2, y, k2);
        for (int i = 0; i < 3; i++)
            y[i] = q[i] + h / 2 * k2[i];
        rhs(g, t + h / 2, y, k3);
        for (int i = 0; i < 3; i++)
            y[i] = q[i] + h * k3[i];
        rhs(g, t + h, y, k4);
        for (int i = 0; i < 3; i++)
            q[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
}

/* Both body frames are attached to the same swimmer: with h(0) = g(0)
 * beta(phi(0)), h(t) = g(t) beta(phi(t)) for all t.  RK4 with 1000 steps on
 * this smooth problem is accurate to ~1e-11; the check is at 1e-8. */
static void test_integrated_motion_in_both_frames(void **state)
{
    (void)state;
    for (size_t i = 0; i < NM; i++) {
        gait_t gm = {&models[i], NULL, {0.3, -0.2}, 0.9};
        gait_t gc = gm;
        gc.f = &com_mean;
        double phi0[2] = {gm.c[0] + gm.r, gm.c[1]};
        for (double t1 = 1.3; t1 < 7; t1 += 2.5) {
            double qm[3] = {0, 0, 0};
            gd_se2_t h0 = gd_se2_compose((gd_se2_t){0, 0, 0}, beta0(&models[i], phi0));
            double qc[3] = {h0.x, h0.y, h0.theta};
            integrate(&gm, t1, 1000, qm);
            integrate(&gc, t1, 1000, qc);
            double phi1[2] = {gm.c[0] + gm.r * cos(t1), gm.c[1] + gm.r * sin(t1)};
            gd_se2_t want = gd_se2_compose((gd_se2_t){qm[0], qm[1], qm[2]}, beta0(&models[i], phi1));
            assert_true(fabs(qc[0] - want.x) < 1e-8);
            assert_true(fabs(qc[1] - want.y) < 1e-8);
            assert_true(fabs(qc[2] - want.theta) < 1e-8);
        }
    }
}

/* se(2) bracket of twists, from [xi1^, xi2^] with xi^ = [[w J, v], [0, 0]]:
 * [xi1, xi2] = (w1 J v2 - w2 J v1, 0), J the +90 degree rotation. */
static void bracket(const double a[3], const double b[3], double out[3])
{
    out[0] = -a[2] * b[1] + b[2] * a[1];
    out[1] = a[2] * b[0] - b[2] * a[0];
    out[2] = 0;
}

/* With xi = +A phidot, g^-1 dg = A dphi and flatness of the frame-changed
 * connection requires the curvature dA + [A, A] in the form
 *   DA = dA2/dphi1 - dA1/dphi2 + [A1, A2]
 * (the paper's dA - [A1, A2] is for xi = -A phidot).  Under A' = Ad(b^-1) A +
 * b^-1 db this transforms as DA' = Ad(b^-1) DA: check at a grid of shapes. */
static void curvature(const gd_conn_t *c, double out[3])
{
    double a1[3], a2[3], br[3];
    for (int r = 0; r < 3; r++) {
        a1[r] = c->A[GD_D0][r][0];
        a2[r] = c->A[GD_D0][r][1];
    }
    bracket(a1, a2, br);
    for (int r = 0; r < 3; r++)
        out[r] = c->A[GD_D1][r][1] - c->A[GD_D2][r][0] + br[r];
}

static void test_curvature_covariance(void **state)
{
    (void)state;
    for (size_t i = 0; i < NM; i++)
        for (double p1 = -2; p1 <= 2; p1 += 0.5)
            for (double p2 = -2; p2 <= 2; p2 += 0.5) {
                double phi[2] = {p1, p2}, dm[3], dc[3], ad[3][3];
                gd_conn_t a, ac;
                conn(&models[i], NULL, phi, 1, &a);
                conn(&models[i], &com_mean, phi, 1, &ac);
                curvature(&a, dm);
                curvature(&ac, dc);
                gd_se2_adjoint(gd_se2_inverse(beta0(&models[i], phi)), ad);
                for (int r = 0; r < 3; r++) {
                    double want = ad[r][0] * dm[0] + ad[r][1] * dm[1] + ad[r][2] * dm[2];
                    assert_true(fabs(dc[r] - want) < 1e-12);
                }
            }
}

/* A custom frame whose beta_fn hands out com_mean's beta up to max_order. */
typedef struct {
    const gd_model_t *m;
    int max_order;
} custom_t;

static gd_status_t custom_beta(const void *data, const double phi[2], int order, gd_beta_t *out,
                               gd_error_t *err)
{
    const custom_t *c = data;
    int o = order < c->max_order ? order : c->max_order;
    gd_status_t st = gd_frame_beta(c->m, &com_mean, phi, o, out, err);
    out->order = o;
    return st;
}

static void test_custom_frame(void **state)
{
    (void)state;
    for (size_t i = 0; i < NM; i++) {
        custom_t data = {&models[i], 3};
        gd_frame_t f = {.kind = GD_FRAME_CUSTOM, .beta_fn = custom_beta, .beta_data = &data,
                        .name = "test_custom"};
        double phi[2] = {0.7, -1.2};
        for (int order = 0; order <= 2; order++) {
            gd_conn_t a, b, t, mid;
            conn(&models[i], &f, phi, order, &a);
            conn(&models[i], &com_mean, phi, order, &b);
            /* the public transform, from the middle connection and beta */
            conn(&models[i], NULL, phi, order, &mid);
            gd_beta_t beta;
            gd_error_t e;
            gd_error_init(&e);
            assert_int_equal(gd_frame_beta(&models[i], &com_mean, phi, order + 1, &beta, &e), GD_OK);
            assert_int_equal(gd_frame_transform(&mid, &beta, order, &t, &e), GD_OK);
            for (int d = 0; d < GD_NDERIV_OF_ORDER(order); d++)
                for (int r = 0; r < 3; r++)
                    for (int k = 0; k < 2; k++) {
                        double tol = 1e-13 * (1 + fabs(b.A[d][r][k]));
                        assert_true(fabs(a.A[d][r][k] - b.A[d][r][k]) < tol);
                        assert_true(fabs(t.A[d][r][k] - b.A[d][r][k]) < tol);
                    }
        }
        /* order 3 needs beta to order 4, which gd_beta_t cannot carry */
        gd_conn_t a;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_connection_eval(&models[i], &f, phi, 3, &a, &e), GD_EINVAL);
        assert_string_equal(e.field, "frame");
        /* a beta_fn that only knows beta itself cannot give even A' */
        data.max_order = 0;
        gd_error_init(&e);
        assert_int_equal(gd_connection_eval(&models[i], &f, phi, 0, &a, &e), GD_EINVAL);
        assert_non_null(strstr(e.text, "test_custom"));
        f.beta_fn = NULL;
        gd_error_init(&e);
        assert_int_equal(gd_connection_eval(&models[i], &f, phi, 0, &a, &e), GD_EINVAL);
    }
}

/* A small counter-clockwise circle about phi = 0 moves Purcell's swimmer toward
 * -x after one cycle (the README's sign convention, as in GeometricSystemPlotter).
 * The net rotation is exactly zero: theta_net = loop integral of A_theta dphi
 * does not depend on the start point, and the composite of both mirrors maps
 * (phi1, phi2) -> (-phi2, -phi1), which reverses this circle while keeping
 * A_theta's row (signs -1 * -1), so theta_net = -theta_net. */
static void test_ccw_circle_moves_toward_minus_x(void **state)
{
    (void)state;
    gait_t g = {&models[0], NULL, {0, 0}, 0.2};
    double q[3] = {0, 0, 0};
    integrate(&g, 2 * M_PI, 400, q);
    assert_true(q[0] < -1e-4);
    assert_true(fabs(q[2]) < 1e-12);
}

/* gd_frame_beta's derivatives (orders 1..3) against Richardson-extrapolated
 * central differences of its value: first-order stencils of beta and of its
 * own lower derivatives (each O(h^2), extrapolated to O(h^4)). */
static void test_com_mean_beta_derivatives(void **state)
{
    (void)state;
    static const int pw1[GD_NDERIV] = {0, 1, 0, 2, 1, 0, 3, 2, 1, 0};
    static const int pw2[GD_NDERIV] = {0, 0, 1, 0, 1, 2, 0, 1, 2, 3};
    for (size_t i = 0; i < NM; i++)
        for (double p1 = -2; p1 <= 2; p1 += 1.3)
            for (double p2 = -2; p2 <= 2; p2 += 1.3) {
                double phi[2] = {p1, p2};
                gd_beta_t b;
                gd_error_t e;
                gd_error_init(&e);
                assert_int_equal(gd_frame_beta(&models[i], &com_mean, phi, 3, &b, &e), GD_OK);
                assert_int_equal(b.order, 3);
                /* d^a beta = d/dphi_k of d^(a - e_k) beta, differencing the exact
                 * lower derivative (itself checked one order down) */
                for (int d = 1; d < GD_NDERIV; d++) {
                    int k = pw1[d] > 0 ? 0 : 1;
                    int lower = k == 0 ? (pw1[d] - 1 + pw2[d]) * (pw1[d] + pw2[d]) / 2 + pw2[d]
                                       : (pw1[d] + pw2[d] - 1) * (pw1[d] + pw2[d]) / 2 + pw2[d] - 1;
                    double est[2][3];
                    for (int s = 0; s < 2; s++) {
                        double h = s ? 1e-3 : 2e-3;
                        double pp[2] = {phi[0], phi[1]}, pm[2] = {phi[0], phi[1]};
                        pp[k] += h;
                        pm[k] -= h;
                        gd_beta_t bp, bm;
                        assert_int_equal(gd_frame_beta(&models[i], &com_mean, pp, 3, &bp, &e), GD_OK);
                        assert_int_equal(gd_frame_beta(&models[i], &com_mean, pm, 3, &bm, &e), GD_OK);
                        for (int c = 0; c < 3; c++)
                            est[s][c] = (bp.b[lower][c] - bm.b[lower][c]) / (2 * h);
                    }
                    for (int c = 0; c < 3; c++) {
                        double ref = (4 * est[1][c] - est[0][c]) / 3;
                        assert_true(fabs(b.b[d][c] - ref) < 1e-9);
                    }
                }
            }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_com_mean_beta_definition),
        cmocka_unit_test(test_com_mean_is_transformed_middle),
        cmocka_unit_test(test_com_mean_beta_derivatives),
        cmocka_unit_test(test_integrated_motion_in_both_frames),
        cmocka_unit_test(test_curvature_covariance),
        cmocka_unit_test(test_custom_frame),
        cmocka_unit_test(test_ccw_circle_moves_toward_minus_x),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
