/* test_sweep: amplitude sweeps, refined extrema and zero crossings, the best
 * family member (core/sweep.h), and the Brent root finder / minimiser they
 * stand on (core/roots.h).
 *
 * Purcell's swimmer (links 1, 1, 1, drag ratio 2), centred gaits, circles
 * starting at phase pi/4, counter-clockwise.  Convergence study behind the
 * asserted values: amplitudes 0.1 ... 5 with 50, 97 and 200 grid points, at
 * the default tolerances (1e-11, 1e-12) and at (1e-13, 1e-15):
 *   circles: min  a = 1.6331625060  x = -0.2468561794   (all six runs agree
 *            max  a = 3.6474145726  x =  0.6448973930    to 3e-11 in x and
 *            zero a = 2.4366640147, 4.5003173227          1e-10 in a)
 *   squares: min  a = 1.3906076694 (+-3e-10)  x = -0.2347824793
 *            max  a = 3.1098305232            x =  0.8435523806 (+-1.1e-10)
 *            min  a = 4.4331560668            x = -0.2861126361
 *            zero a = 2.0158024717, 4.0188629010, 4.8683134685 (+-4e-10)
 * The same numbers came out of a 0.05 ... 6 grid of 120 points.  So the
 * first extremum of x is a minimum (small ccw gaits move toward -x), then
 * the reversal, then a maximum: the paper's Fig. 2 mirrored by our sign
 * conventions.  Asserted to 1e-8 in amplitude and 1e-9 in x. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "internal/roots.h"
#include "sweep.h"

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};

/* ------------------------------------------------------------------ roots */

static gd_status_t cos_minus_x(void *data, double x, double *f, gd_error_t *err)
{
    (void)err;
    int *calls = data;
    (*calls)++;
    *f = cos(x) - x;
    return GD_OK;
}

static gd_status_t parabola(void *data, double x, double *f, gd_error_t *err)
{
    (void)data;
    (void)err;
    *f = (x - 2.0) * (x - 2.0) + 1.0;
    return GD_OK;
}

static gd_status_t failing(void *data, double x, double *f, gd_error_t *err)
{
    (void)data;
    *f = x;
    return gd_error_set(err, GD_ESINGULAR, "q", "failing on purpose");
}

static void test_brent_root(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    int calls = 0;
    double r, fr;
    /* the Dottie number, the fixed point of cos: 0.73908513321516064... */
    assert_int_equal(gd_root_brent(cos_minus_x, &calls, 0, 1, NAN, NAN, 1e-14, 100, NULL, &r, &fr, &e), GD_OK);
    assert_true(fabs(r - 0.7390851332151607) < 1e-14);
    assert_true(calls < 15);                  /* superlinear, not bisection (~47) */
    assert_int_equal(gd_root_brent(cos_minus_x, &calls, 1, 2, NAN, NAN, 1e-12, 100, NULL, &r, NULL, &e), GD_EINVAL);
    gd_error_init(&e);
    assert_int_equal(gd_root_brent(cos_minus_x, &calls, 0, 1, NAN, NAN, 1e-14, 2, NULL, &r, NULL, &e), GD_ELIMIT);
    gd_error_init(&e);
    gd_budget_t passed = gd_budget_deadline(gd_clock_now() - 1); /* already passed */
    assert_int_equal(gd_root_brent(cos_minus_x, &calls, 0, 1, NAN, NAN, 1e-14, 100,
                                   &passed, &r, NULL, &e), GD_ELIMIT);
    gd_error_init(&e);
    assert_int_equal(gd_root_brent(failing, NULL, -1, 1, NAN, NAN, 1e-12, 100, NULL, &r, NULL, &e), GD_ESINGULAR);
    assert_string_equal(e.field, "q");
}

static void test_brent_minimize(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    double x, f;
    assert_int_equal(gd_minimize_brent(parabola, NULL, -3, 5, 1e-8, 200, NULL, &x, &f, &e), GD_OK);
    assert_true(fabs(x - 2) < 1e-7);
    assert_true(fabs(f - 1) < 1e-14);
    assert_int_equal(gd_minimize_brent(parabola, NULL, 1, 1, 1e-8, 200, NULL, &x, &f, &e), GD_EINVAL);
    gd_error_init(&e);
    gd_budget_t passed = gd_budget_deadline(gd_clock_now() - 1); /* already passed */
    assert_int_equal(gd_minimize_brent(parabola, NULL, -3, 5, 1e-8, 200, &passed, &x, &f, &e), GD_ELIMIT);
}

/* ------------------------------------------------------------------ sweep */

static void run_sweep(gd_family_t fam, gd_direction_t dir, size_t count, unsigned methods,
                      gd_sweep_result_t *res)
{
    gd_sweep_req_t r = {.family = fam, .direction = dir, .center = {0, 0}, .phase = M_PI / 4,
                        .from = 0.1, .to = 5.0, .count = count, .methods = methods};
    gd_disp_tol_default(&r.tol);
    gd_error_t e;
    gd_error_init(&e);
    gd_status_t st = gd_sweep_run(&purcell, NULL, &r, NULL, res, &e);
    if (st != GD_OK)
        print_error("sweep: %s\n", e.text);
    assert_int_equal(st, GD_OK);
}

static void assert_extremum(const gd_extremum_t *x, int kind, double a, double v)
{
    assert_int_equal(x->kind, kind);
    if (!(fabs(x->amplitude - a) < 1e-8 && fabs(x->x - v) < 1e-9)) {
        print_error("extremum a = %.12f x = %.12f, expected %.10f %.10f\n", x->amplitude, x->x, a, v);
        fail();
    }
}

static void test_purcell_circles(void **state)
{
    (void)state;
    gd_sweep_result_t res;
    run_sweep(GD_FAMILY_CIRCLE, GD_DIR_CCW, 50, GD_METHOD_EXACT, &res);
    assert_int_equal(res.count, 50);
    assert_true(res.amplitude[0] == 0.1 && res.amplitude[49] == 5.0);
    assert_true(res.exact[0][0] < 0);                      /* small ccw circles: -x */
    assert_int_equal(res.nextrema, 2);
    assert_extremum(&res.extrema[0], -1, 1.6331625060, -0.2468561794);
    assert_extremum(&res.extrema[1], +1, 3.6474145726, 0.6448973930);
    assert_int_equal(res.nzeros, 2);
    assert_true(fabs(res.zeros[0] - 2.4366640147) < 1e-8);
    assert_true(fabs(res.zeros[1] - 4.5003173227) < 1e-8);
    /* minimum, then the reversal, then the maximum */
    assert_true(res.extrema[0].amplitude < res.zeros[0] && res.zeros[0] < res.extrema[1].amplitude);
    assert_null(res.bvi[0]);
    gd_sweep_result_free(&res);
}

static void test_purcell_squares(void **state)
{
    (void)state;
    gd_sweep_result_t res;
    run_sweep(GD_FAMILY_SQUARE, GD_DIR_CCW, 50, GD_METHOD_EXACT | GD_METHOD_BVI, &res);
    assert_int_equal(res.nextrema, 3);
    assert_extremum(&res.extrema[0], -1, 1.3906076694, -0.2347824793);
    assert_extremum(&res.extrema[1], +1, 3.1098305232, 0.8435523806);
    assert_extremum(&res.extrema[2], -1, 4.4331560668, -0.2861126361);
    assert_int_equal(res.nzeros, 3);
    const double zeros[3] = {2.0158024717, 4.0188629010, 4.8683134685};
    for (int i = 0; i < 3; i++)
        assert_true(fabs(res.zeros[i] - zeros[i]) < 1e-8);
    /* the per-method arrays are the single-gait results */
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0, 0}, b[3], x[3];
    assert_int_equal(gd_gait_square(&g, res.amplitude[17], c, GD_DIR_CCW, &e), GD_OK);
    assert_int_equal(gd_displacement_bvi(&purcell, NULL, &g, NULL, NULL, b, &e), GD_OK);
    assert_int_equal(gd_displacement_exact(&purcell, NULL, &g, NULL, NULL, x, NULL, NULL, 0, &e), GD_OK);
    for (int k = 0; k < 3; k++) {
        assert_true(res.bvi[k][17] == b[k]);
        assert_true(res.exact[k][17] == x[k]);
    }
    gd_gait_free(&g);
    gd_sweep_result_free(&res);
}

static void test_clockwise_mirrors(void **state)
{
    (void)state;
    /* centred diagonal-start gaits move purely along x, so the reversed
     * gait (the inverse element) moves by -x: extrema swap kind */
    gd_sweep_result_t ccw, cw;
    run_sweep(GD_FAMILY_CIRCLE, GD_DIR_CCW, 20, GD_METHOD_EXACT, &ccw);
    run_sweep(GD_FAMILY_CIRCLE, GD_DIR_CW, 20, GD_METHOD_EXACT, &cw);
    for (size_t i = 0; i < 20; i++) {
        assert_true(fabs(ccw.exact[0][i] + cw.exact[0][i]) < 1e-9);
        assert_true(fabs(ccw.exact[1][i]) < 1e-9 && fabs(ccw.exact[2][i]) < 1e-9);
    }
    assert_int_equal(cw.nextrema, ccw.nextrema);
    for (size_t i = 0; i < cw.nextrema; i++) {
        assert_int_equal(cw.extrema[i].kind, -ccw.extrema[i].kind);
        assert_true(fabs(cw.extrema[i].amplitude - ccw.extrema[i].amplitude) < 1e-8);
    }
    gd_sweep_result_free(&ccw);
    gd_sweep_result_free(&cw);
}

static void test_best_gaits(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    gd_best_gait_t b;
    double c[2] = {0, 0};
    /* the largest +x circle is the ccw maximum, the largest -x circle its
     * reverse (|0.645| beats the ccw minimum's |0.247|) */
    assert_int_equal(gd_sweep_best(&purcell, NULL, GD_FAMILY_CIRCLE, c, 5.0, 1, 0, NULL, NULL, &b, &e), GD_OK);
    assert_int_equal(b.direction, GD_DIR_CCW);
    assert_int_equal(b.at_bound, 0);
    assert_true(fabs(b.amplitude - 3.6474145726) < 1e-8 && fabs(b.g[0] - 0.6448973930) < 1e-9);
    assert_int_equal(gd_sweep_best(&purcell, NULL, GD_FAMILY_CIRCLE, c, 5.0, -1, 0, NULL, NULL, &b, &e), GD_OK);
    assert_int_equal(b.direction, GD_DIR_CW);
    assert_true(fabs(b.amplitude - 3.6474145726) < 1e-8 && fabs(b.g[0] + 0.6448973930) < 1e-9);
    /* capped below the optimum: the best is on the bound, the cw gait
     * at the cap (its x beats the ccw minimum there) */
    assert_int_equal(gd_sweep_best(&purcell, NULL, GD_FAMILY_SQUARE, c, 1.0, 1, 16, NULL, NULL, &b, &e), GD_OK);
    assert_int_equal(b.at_bound, 1);
    assert_true(b.amplitude == 1.0 && b.direction == GD_DIR_CW && b.g[0] > 0);
    assert_int_equal(gd_sweep_best(&purcell, NULL, GD_FAMILY_SQUARE, c, 5.0, 1, 0, NULL, NULL, &b, &e), GD_OK);
    assert_true(fabs(b.amplitude - 3.1098305232) < 1e-8 && b.direction == GD_DIR_CCW);
    gd_error_init(&e);
    assert_int_equal(gd_sweep_best(&purcell, NULL, GD_FAMILY_SQUARE, c, 5.0, 2, 0, NULL, NULL, &b, &e), GD_EINVAL);
}

static void test_sweep_validation(void **state)
{
    (void)state;
    gd_sweep_req_t r = {.family = GD_FAMILY_CIRCLE, .from = 0.1, .to = 1, .count = 0};
    gd_sweep_result_t res;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_sweep_run(&purcell, NULL, &r, NULL, &res, &e), GD_EINVAL);
    assert_string_equal(e.field, "count");
    r.count = GD_SWEEP_MAX_COUNT + 1;
    gd_error_init(&e);
    assert_int_equal(gd_sweep_run(&purcell, NULL, &r, NULL, &res, &e), GD_EINVAL);
    r.count = 5;
    r.from = 0;
    gd_error_init(&e);
    assert_int_equal(gd_sweep_run(&purcell, NULL, &r, NULL, &res, &e), GD_EINVAL);
    assert_string_equal(e.field, "from");
    r.from = 1;
    gd_error_init(&e);
    assert_int_equal(gd_sweep_run(&purcell, NULL, &r, NULL, &res, &e), GD_EINVAL);
    assert_string_equal(e.field, "to");
    r.from = 0.1;
    gd_error_init(&e);
    gd_budget_t passed = gd_budget_deadline(gd_clock_now() - 1); /* already passed */
    assert_int_equal(gd_sweep_run(&purcell, NULL, &r, &passed, &res, &e), GD_ELIMIT);
    r.count = 1;                /* a single amplitude is allowed, from is used */
    gd_error_init(&e);
    assert_int_equal(gd_sweep_run(&purcell, NULL, &r, NULL, &res, &e), GD_OK);
    assert_true(res.count == 1 && res.amplitude[0] == 0.1 && res.nextrema == 0 && res.nzeros == 0);
    gd_sweep_result_free(&res);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_brent_root),
        cmocka_unit_test(test_brent_minimize),
        cmocka_unit_test(test_purcell_circles),
        cmocka_unit_test(test_purcell_squares),
        cmocka_unit_test(test_clockwise_mirrors),
        cmocka_unit_test(test_best_gaits),
        cmocka_unit_test(test_sweep_validation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
