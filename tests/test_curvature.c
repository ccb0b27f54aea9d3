/* test_curvature: DA = dA + [A1, A2] in any frame, and its derivatives
 * (core/curvature.h).
 *
 * - Gauge covariance: Ad(beta^-1) DA_middle (what core computes) equals the
 *   curvature computed directly from the com_mean frame's own connection,
 *   dA' + [A'1, A'2] with A' = Ad(beta^-1) A + beta^-1 dbeta from
 *   gd_connection_eval (an independent route through the frame change).
 * - The theta component is the same in every frame (Ad leaves omega alone).
 * - Gradients and Hessians match central differences (h = 1e-5: truncation
 *   h^2 |H'''| / 6 ~ 1e-10, rounding ~ 1e-16 / h = 1e-11; asserted 1e-7).
 * - The bracket equals the se(2) matrix commutator XY - YX. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "curvature.h"

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};
static const gd_model_t fluid = {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3},
                                 .params = {0.2, 1, 1}};
static const gd_frame_t com = {.kind = GD_FRAME_COM_MEAN, .name = "com_mean"};
static const double shapes[][2] = {{0, 0}, {0.4, -0.3}, {-1.1, 0.7}, {1.3, 1.2}, {-0.5, -1.6}};
#define NSHAPES (sizeof shapes / sizeof shapes[0])

static void test_bracket_is_commutator(void **state)
{
    (void)state;
    const double a[3] = {0.3, -1.2, 0.7}, b[3] = {-0.4, 0.9, 1.5};
    /* se(2) matrices [[0, -w, vx], [w, 0, vy], [0, 0, 0]] */
    double X[3][3] = {{0, -a[2], a[0]}, {a[2], 0, a[1]}, {0, 0, 0}};
    double Y[3][3] = {{0, -b[2], b[0]}, {b[2], 0, b[1]}, {0, 0, 0}};
    double C[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            C[i][j] = 0;
            for (int k = 0; k < 3; k++)
                C[i][j] += X[i][k] * Y[k][j] - Y[i][k] * X[k][j];
        }
    double br[3];
    gd_se2_bracket(a, b, br);
    assert_true(fabs(br[0] - C[0][2]) < 1e-15);
    assert_true(fabs(br[1] - C[1][2]) < 1e-15);
    assert_true(fabs(br[2] - C[1][0]) < 1e-15);
    assert_true(fabs(C[1][0]) < 1e-15);
}

static void direct_curvature(const gd_model_t *m, const gd_frame_t *f, const double phi[2],
                             double out[3])
{
    gd_conn_t c;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_connection_eval(m, f, phi, 1, &c, &e), GD_OK);
    double a1[3], a2[3], br[3];
    for (int r = 0; r < 3; r++) {
        a1[r] = c.A[GD_D0][r][0];
        a2[r] = c.A[GD_D0][r][1];
    }
    gd_se2_bracket(a1, a2, br);
    for (int r = 0; r < 3; r++)
        out[r] = c.A[GD_D1][r][1] - c.A[GD_D2][r][0] + br[r];
}

static void check_covariance(const gd_model_t *m)
{
    gd_error_t e;
    gd_error_init(&e);
    for (size_t i = 0; i < NSHAPES; i++) {
        gd_curv_t cm, cc;
        double direct[3], direct_mid[3];
        assert_int_equal(gd_curvature_eval(m, &com, shapes[i], 0, &cc, &e), GD_OK);
        assert_int_equal(gd_curvature_eval(m, NULL, shapes[i], 0, &cm, &e), GD_OK);
        direct_curvature(m, &com, shapes[i], direct);
        direct_curvature(m, NULL, shapes[i], direct_mid);
        for (int r = 0; r < 3; r++) {
            double scale = 1 + fabs(direct[r]);
            assert_true(fabs(cc.H[r] - direct[r]) < 1e-11 * scale);
            assert_true(fabs(cm.H[r] - direct_mid[r]) < 1e-12 * (1 + fabs(direct_mid[r])));
        }
        assert_true(fabs(cc.H[2] - cm.H[2]) < 1e-12 * (1 + fabs(cm.H[2])));
        /* away from the straight shape the frames really differ */
        if (i > 0)
            assert_true(fabs(cc.H[0] - cm.H[0]) + fabs(cc.H[1] - cm.H[1]) > 1e-4);
    }
}

static void test_covariance_purcell(void **state)
{
    (void)state;
    check_covariance(&purcell);
}

static void test_covariance_fluid(void **state)
{
    (void)state;
    check_covariance(&fluid);
}

static void check_derivatives(const gd_model_t *m, const gd_frame_t *f)
{
    gd_error_t e;
    gd_error_init(&e);
    const double h = 1e-5;
    for (size_t i = 0; i < NSHAPES; i++) {
        gd_curv_t c;
        assert_int_equal(gd_curvature_eval(m, f, shapes[i], 2, &c, &e), GD_OK);
        for (int k = 0; k < 2; k++) {
            double pp[2] = {shapes[i][0], shapes[i][1]}, pm[2] = {shapes[i][0], shapes[i][1]};
            pp[k] += h;
            pm[k] -= h;
            gd_curv_t cp, cmn;
            assert_int_equal(gd_curvature_eval(m, f, pp, 1, &cp, &e), GD_OK);
            assert_int_equal(gd_curvature_eval(m, f, pm, 1, &cmn, &e), GD_OK);
            for (int r = 0; r < 3; r++) {
                double fd = (cp.H[r] - cmn.H[r]) / (2 * h);
                assert_true(fabs(fd - c.grad[r][k]) < 1e-7 * (1 + fabs(c.grad[r][k])));
                /* d/dphi_k of the gradient: Hessian entries (k, 0) and (k, 1) */
                for (int j = 0; j < 2; j++) {
                    double fd2 = (cp.grad[r][j] - cmn.grad[r][j]) / (2 * h);
                    int idx = k + j;        /* (0,0)->0, (0,1)/(1,0)->1, (1,1)->2 */
                    assert_true(fabs(fd2 - c.hess[r][idx]) < 1e-6 * (1 + fabs(c.hess[r][idx])));
                }
            }
        }
    }
}

static void test_derivatives(void **state)
{
    (void)state;
    check_derivatives(&purcell, NULL);
    check_derivatives(&purcell, &com);
    check_derivatives(&fluid, NULL);
    check_derivatives(&fluid, &com);
}

static void test_signed_variants(void **state)
{
    (void)state;
    /* +1 and -1 differ by twice the bracket, 0 sits halfway; at the straight
     * shape Purcell's bracket is nonzero, so the sign matters there */
    gd_error_t e;
    gd_error_init(&e);
    const double phi[2] = {0, 0};
    gd_curv_t p, z, n;
    assert_int_equal(gd_curvature_eval_signed(&purcell, NULL, phi, 0, 1, &p, &e), GD_OK);
    assert_int_equal(gd_curvature_eval_signed(&purcell, NULL, phi, 0, 0, &z, &e), GD_OK);
    assert_int_equal(gd_curvature_eval_signed(&purcell, NULL, phi, 0, -1, &n, &e), GD_OK);
    for (int r = 0; r < 3; r++)
        assert_true(fabs(p.H[r] + n.H[r] - 2 * z.H[r]) < 1e-14);
    assert_true(fabs(p.H[0] - z.H[0]) > 1e-2);
    gd_error_init(&e);
    assert_int_equal(gd_curvature_eval(&purcell, NULL, phi, 3, &p, &e), GD_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bracket_is_commutator),
        cmocka_unit_test(test_covariance_purcell),
        cmocka_unit_test(test_covariance_fluid),
        cmocka_unit_test(test_derivatives),
        cmocka_unit_test(test_signed_variants),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
