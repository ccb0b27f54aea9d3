/* test_displacement_cbvi: BVI, the area integral and cBVI
 * (core/displacement.h, core/curvature.h).
 *
 * - Stokes: the winding-number-weighted area integral of dA alone equals the
 *   BVI line integral oint A dphi for any closed curve (circle, ellipse,
 *   square, spline polyline, figure eight, a doubly traversed circle), to
 *   the quadratures' accuracy (atol 1e-12 by default; asserted 1e-10).
 * - Sign of the bracket (derivation in core/curvature.h: for xi = +A phidot
 *   the Magnus expansion gives Omega = iint dA + [A1, A2] + O(eps^3)).  The
 *   convergence study (tight tolerances, amplitudes eps = 0.4 ... 0.0125,
 *   phase pi/4) measured the cBVI x error against exact as:
 *     Purcell centred:           order 3.877, 3.971, 3.993, 3.998  -> O(eps^4)
 *     Purcell centre (0.3,-0.2): order 2.998, 3.003, 3.002, 3.001  -> O(eps^3)
 *     perfect fluid centred:     order 4.233, 4.066, 4.020, 4.023
 *     perfect fluid off-centre:  order 2.849, 2.938, 2.972, 2.986
 *   and with the paper's printed sign applied to our A (bracket -1) the
 *   error is O(eps^2), about 2.8 |x| for Purcell centred, i.e. no agreement
 *   at any amplitude.  The tests assert those orders on eps in
 *   [0.025, 0.1] with margins of +-0.2, and the wrong-sign failure. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "curvature.h"
#include "displacement.h"

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};
static const gd_model_t fluid = {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3},
                                 .params = {0.2, 1, 1}};
static const gd_frame_t com = {.kind = GD_FRAME_COM_MEAN, .name = "com_mean"};
static const gd_disp_tol_t tight = {1e-13, 1e-15, 0};

static void check_stokes(const gd_model_t *m, const gd_frame_t *f, const gd_gait_t *g)
{
    gd_error_t e;
    gd_error_init(&e);
    double area[3], line[3];
    assert_int_equal(gd_displacement_area_integral(m, f, g, 0.0, NULL, NULL, area, &e), GD_OK);
    assert_int_equal(gd_displacement_bvi(m, f, g, NULL, NULL, line, &e), GD_OK);
    for (int r = 0; r < 3; r++)
        if (!(fabs(area[r] - line[r]) < 1e-10 * (1 + fabs(line[r])))) {
            print_error("component %d: area %.17g line %.17g\n", r, area[r], line[r]);
            fail();
        }
}

static void test_stokes(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0.3, -0.2}, r[2] = {1.1, 0.4};
    const double pts[5][2] = {{0.8, 0.1}, {0.5, 0.9}, {-0.4, 0.6}, {-0.9, -0.3}, {0.1, -0.7}};
    for (int mi = 0; mi < 2; mi++) {
        const gd_model_t *m = mi ? &fluid : &purcell;
        for (int fi = 0; fi < 2; fi++) {
            const gd_frame_t *f = fi ? &com : NULL;
            assert_int_equal(gd_gait_circle(&g, 0.9, c, 0.2, GD_DIR_CCW, &e), GD_OK);
            check_stokes(m, f, &g);
            gd_gait_free(&g);
            assert_int_equal(gd_gait_ellipse(&g, r, 0.7, c, 1.0, GD_DIR_CW, &e), GD_OK);
            check_stokes(m, f, &g);
            gd_gait_free(&g);
            assert_int_equal(gd_gait_square(&g, 0.8, c, GD_DIR_CCW, &e), GD_OK);
            check_stokes(m, f, &g);
            gd_gait_free(&g);
            assert_int_equal(gd_gait_polyline(&g, pts, 5, GD_INTERP_SPLINE, &e), GD_OK);
            check_stokes(m, f, &g);
            gd_gait_free(&g);
        }
    }
    /* figure eight (lobes of winding +1 and -1) and a circle run twice */
    gd_fourier_series_t e1 = {.a0 = 0.2, .n = 1, .sin_k = {1.0}};
    gd_fourier_series_t e2 = {.a0 = 0.1, .n = 2, .sin_k = {0, 0.6}};
    assert_int_equal(gd_gait_fourier(&g, &e1, &e2, &e), GD_OK);
    check_stokes(&purcell, NULL, &g);
    check_stokes(&fluid, &com, &g);
    gd_gait_free(&g);
    gd_fourier_series_t t1 = {.a0 = 0.3, .n = 2, .cos_k = {0, 0.7}};
    gd_fourier_series_t t2 = {.a0 = 0.0, .n = 2, .sin_k = {0, 0.7}};
    assert_int_equal(gd_gait_fourier(&g, &t1, &t2, &e), GD_OK);
    check_stokes(&purcell, &com, &g);
    gd_gait_free(&g);
}

static void test_winding_number(void **state)
{
    (void)state;
    /* the twice-run circle has winding number 2 inside: twice the twist of
     * the once-run circle; the clockwise circle has -1 */
    gd_gait_t once, twice, cw;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0.3, 0};
    assert_int_equal(gd_gait_circle(&once, 0.7, c, 0, GD_DIR_CCW, &e), GD_OK);
    assert_int_equal(gd_gait_circle(&cw, 0.7, c, 0, GD_DIR_CW, &e), GD_OK);
    gd_fourier_series_t t1 = {.a0 = 0.3, .n = 2, .cos_k = {0, 0.7}};
    gd_fourier_series_t t2 = {.a0 = 0.0, .n = 2, .sin_k = {0, 0.7}};
    assert_int_equal(gd_gait_fourier(&twice, &t1, &t2, &e), GD_OK);
    double a[3], b[3], w[3], g[3];
    assert_int_equal(gd_displacement_cbvi(&purcell, NULL, &once, NULL, NULL, a, g, &e), GD_OK);
    assert_int_equal(gd_displacement_cbvi(&purcell, NULL, &twice, NULL, NULL, b, g, &e), GD_OK);
    assert_int_equal(gd_displacement_cbvi(&purcell, NULL, &cw, NULL, NULL, w, g, &e), GD_OK);
    for (int r = 0; r < 3; r++) {
        assert_true(fabs(b[r] - 2 * a[r]) < 1e-10 * (1 + fabs(a[r])));
        assert_true(fabs(w[r] + a[r]) < 1e-10 * (1 + fabs(a[r])));
    }
    assert_true(fabs(a[0]) > 1e-3);
    gd_gait_free(&once);
    gd_gait_free(&twice);
    gd_gait_free(&cw);
}

/* cBVI (with the given bracket sign) minus exact, x component */
static double cbvi_error(const gd_model_t *m, const gd_frame_t *f, double eps, const double c[2],
                         double sign, double *x_exact)
{
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_circle(&g, eps, c, M_PI / 4, GD_DIR_CCW, &e), GD_OK);
    double x[3], I[3], cb[3];
    assert_int_equal(gd_displacement_exact(m, f, &g, &tight, NULL, x, NULL, NULL, 0, &e), GD_OK);
    assert_int_equal(gd_displacement_area_integral(m, f, &g, sign, &tight, NULL, I, &e), GD_OK);
    gd_disp_se2_exp(I, cb);
    gd_gait_free(&g);
    if (x_exact)
        *x_exact = x[0];
    return fabs(cb[0] - x[0]);
}

static void check_order(const gd_model_t *m, const gd_frame_t *f, const double c[2], double sign,
                        double lo, double hi)
{
    const double eps[3] = {0.1, 0.05, 0.025};
    double err[3];
    for (int i = 0; i < 3; i++)
        err[i] = cbvi_error(m, f, eps[i], c, sign, NULL);
    for (int i = 1; i < 3; i++) {
        double order = log2(err[i - 1] / err[i]);
        if (!(order > lo && order < hi)) {
            print_error("order %.3f between eps %.3f and %.3f not in (%.2f, %.2f)\n", order,
                        eps[i - 1], eps[i], lo, hi);
            fail();
        }
    }
}

static void test_cbvi_order_centred(void **state)
{
    (void)state;
    const double c[2] = {0, 0};
    check_order(&purcell, NULL, c, 1.0, 3.8, 4.2);
    check_order(&purcell, &com, c, 1.0, 3.8, 4.2);
    check_order(&fluid, NULL, c, 1.0, 3.8, 4.3);
}

static void test_cbvi_order_off_centre(void **state)
{
    (void)state;
    const double c[2] = {0.3, -0.2};
    check_order(&purcell, NULL, c, 1.0, 2.8, 3.2);
    check_order(&fluid, NULL, c, 1.0, 2.75, 3.2);
}

static void test_wrong_bracket_sign_fails(void **state)
{
    (void)state;
    const double c[2] = {0, 0};
    double x;
    double good = cbvi_error(&purcell, NULL, 0.05, c, 1.0, &x);
    double bad = cbvi_error(&purcell, NULL, 0.05, c, -1.0, NULL);
    /* measured: good 8.0e-9, bad 1.36e-3 with |x| = 4.8e-4 */
    assert_true(good < 1e-4 * fabs(x));
    assert_true(bad > 1.0 * fabs(x));
    check_order(&purcell, NULL, c, -1.0, 1.8, 2.2);     /* only O(eps^2): no agreement */
    const double off[2] = {0.3, -0.2};
    check_order(&fluid, NULL, off, -1.0, 1.8, 2.2);
}

static void test_cbvi_matches_exact_theta(void **state)
{
    (void)state;
    /* theta of cBVI is iint dA_theta = oint A_theta dphi = exact theta */
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0.5, 0.4};
    assert_int_equal(gd_gait_circle(&g, 0.6, c, 0, GD_DIR_CCW, &e), GD_OK);
    double x[3], tw[3], cb[3];
    assert_int_equal(gd_displacement_exact(&fluid, &com, &g, NULL, NULL, x, NULL, NULL, 0, &e), GD_OK);
    assert_int_equal(gd_displacement_cbvi(&fluid, &com, &g, NULL, NULL, tw, cb, &e), GD_OK);
    assert_true(fabs(cb[2] - x[2]) < 1e-9);
    assert_true(fabs(tw[2] - cb[2]) < 1e-15);
    assert_true(fabs(x[2]) > 1e-3);
    gd_gait_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stokes),
        cmocka_unit_test(test_winding_number),
        cmocka_unit_test(test_cbvi_order_centred),
        cmocka_unit_test(test_cbvi_order_off_centre),
        cmocka_unit_test(test_wrong_bracket_sign_fails),
        cmocka_unit_test(test_cbvi_matches_exact_theta),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
