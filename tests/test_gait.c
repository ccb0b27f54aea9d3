/* test_gait: closed shape-space curves (core/gait.h).
 *
 * Numbers asserted come from the curves' definitions (corners, start points,
 * knots), from central-difference truncation bounds (h^2 |phi'''| / 6), and
 * from the cubic-spline interpolation bound 5/384 h^4 |f''''| (de Boor,
 * A Practical Guide to Splines, ch. IV). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gait.h"

#define TWO_PI 6.283185307179586

/* central differences of phi and phi' against phi' and phi'' (h = 1e-5:
 * truncation ~ h^2 (2 pi)^3 r / 6 ~ 4e-9 r, rounding ~ 1e-16 / h) */
static void check_derivatives(const gd_gait_t *g, double tol)
{
    for (size_t seg = 0; seg < g->nseg; seg++) {
        double s0, s1;
        gd_gait_segment_range(g, seg, &s0, &s1);
        for (int k = 1; k < 8; k++) {
            double s = s0 + (s1 - s0) * k / 8.0, h = 1e-5 * (s1 - s0);
            double d[3][2], dp[3][2], dm[3][2];
            gd_gait_eval(g, seg, s, 2, d);
            gd_gait_eval(g, seg, s + h, 2, dp);
            gd_gait_eval(g, seg, s - h, 2, dm);
            for (int i = 0; i < 2; i++) {
                double scale = 1 + fabs(d[1][i]) + fabs(d[2][i]);
                assert_true(fabs((dp[0][i] - dm[0][i]) / (2 * h) - d[1][i]) < tol * scale);
                assert_true(fabs((dp[1][i] - dm[1][i]) / (2 * h) - d[2][i]) < tol * scale);
            }
        }
    }
}

static void test_circle(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0.5, -0.25};
    assert_int_equal(gd_gait_circle(&g, 0.7, c, M_PI / 4, GD_DIR_CCW, &e), GD_OK);
    double p[3][2];
    gd_gait_eval(&g, (size_t)-1, 0, 1, p);
    /* start on the diagonal through the centre; velocity 2 pi r, ccw */
    assert_true(fabs(p[0][0] - (0.5 + 0.7 * M_SQRT1_2)) < 1e-15);
    assert_true(fabs(p[0][1] - (-0.25 + 0.7 * M_SQRT1_2)) < 1e-15);
    assert_true(fabs(p[1][0] + TWO_PI * 0.7 * M_SQRT1_2) < 1e-13);
    assert_true(fabs(p[1][1] - TWO_PI * 0.7 * M_SQRT1_2) < 1e-13);
    check_derivatives(&g, 1e-7);
    /* cw: the same curve backwards from the same start */
    gd_gait_t w;
    assert_int_equal(gd_gait_circle(&w, 0.7, c, M_PI / 4, GD_DIR_CW, &e), GD_OK);
    for (int k = 0; k <= 10; k++) {
        double a[3][2], b[3][2];
        gd_gait_eval(&g, (size_t)-1, k / 10.0, 1, a);
        gd_gait_eval(&w, (size_t)-1, 1 - k / 10.0, 1, b);
        for (int i = 0; i < 2; i++) {
            assert_true(fabs(a[0][i] - b[0][i]) < 1e-14);
            assert_true(fabs(a[1][i] + b[1][i]) < 1e-12);
        }
    }
    gd_gait_free(&g);
    gd_gait_free(&w);
}

static void test_ellipse_and_fourier_agree(void **state)
{
    (void)state;
    /* an unrotated ellipse with phase 0 is the Fourier loop
     * (c1 + r1 cos 2 pi s, c2 + r2 sin 2 pi s): same curve, same speed */
    gd_gait_t el, fo;
    gd_error_t e;
    gd_error_init(&e);
    double r[2] = {0.8, 0.3}, c[2] = {0.1, 0.2};
    assert_int_equal(gd_gait_ellipse(&el, r, 0, c, 0, GD_DIR_CCW, &e), GD_OK);
    gd_fourier_series_t f1 = {.a0 = 0.1, .n = 1, .cos_k = {0.8}}, f2 = {.a0 = 0.2, .n = 1, .sin_k = {0.3}};
    assert_int_equal(gd_gait_fourier(&fo, &f1, &f2, &e), GD_OK);
    for (int k = 0; k < 16; k++) {
        double a[3][2], b[3][2];
        gd_gait_eval(&el, (size_t)-1, k / 16.0, 2, a);
        gd_gait_eval(&fo, (size_t)-1, k / 16.0, 2, b);
        for (int d = 0; d < 3; d++)
            for (int i = 0; i < 2; i++)
                assert_true(fabs(a[d][i] - b[d][i]) < 1e-12);
    }
    check_derivatives(&el, 1e-7);
    check_derivatives(&fo, 1e-7);
    /* rotation by pi/2 swaps the axes: first point (c1, c2 + r1) */
    gd_gait_t rot;
    assert_int_equal(gd_gait_ellipse(&rot, r, M_PI / 2, c, 0, GD_DIR_CCW, &e), GD_OK);
    double p[3][2];
    gd_gait_eval(&rot, 0, 0, 0, p);
    assert_true(fabs(p[0][0] - 0.1) < 1e-15 && fabs(p[0][1] - 1.0) < 1e-15);
    gd_gait_free(&el);
    gd_gait_free(&fo);
    gd_gait_free(&rot);
}

/* phi^(order)_c(s) of a Fourier series as the direct sum, in long double
 * (64-bit mantissa: its own rounding, ~1e-19 k relative, is far below the
 * double evaluation's) */
static long double fourier_direct(const gd_fourier_series_t *f, long double s, int order)
{
    const long double two_pi = 6.283185307179586476925286766559L;
    long double v = order == 0 ? f->a0 : 0;
    for (int k = 1; k <= f->n; k++) {
        long double w = two_pi * k, ck = cosl(w * s), sk = sinl(w * s);
        long double a = f->cos_k[k - 1], b = f->sin_k[k - 1];
        v += order == 0 ? a * ck + b * sk
           : order == 1 ? w * (-a * sk + b * ck)
                        : -w * w * (a * ck + b * sk);
    }
    return v;
}

static void test_fourier_many_harmonics(void **state)
{
    (void)state;
    /* gd_gait_eval sums Fourier series with the angle-addition recurrence
     * (one sincos per evaluation); its rounding error grows like k ulp, so
     * against the direct sum of cos/sin(2 pi k s) (long double, and the
     * the plain double formula) it must stay below 1e-13 of
     * the scale sum_k (2 pi k)^order (|a_k| + |b_k|) (+ |a0|) at every
     * order, with the maximum number of harmonics, coefficients of mixed
     * sign and size (decaying like 1/k and not), and s over [0, 1]
     * including the ends and points where k s is nearly an integer. */
    gd_fourier_series_t f[2];
    memset(f, 0, sizeof f);
    f[0].n = GD_GAIT_MAX_HARMONICS;
    f[1].n = GD_GAIT_MAX_HARMONICS / 2 + 3;  /* unequal lengths */
    uint64_t r = 0x9E3779B97F4A7C15u;
    for (int c = 0; c < 2; c++) {
        f[c].a0 = 0.3 * (c + 1);
        for (int k = 0; k < f[c].n; k++) {
            r = r * 6364136223846793005u + 1442695040888963407u;
            double u1 = (double)(r >> 11) / 9007199254740992.0 - 0.5;
            r = r * 6364136223846793005u + 1442695040888963407u;
            double u2 = (double)(r >> 11) / 9007199254740992.0 - 0.5;
            double decay = c == 0 ? 1.0 : 1.0 / (k + 1);
            f[c].cos_k[k] = 2 * u1 * decay;
            f[c].sin_k[k] = 2 * u2 * decay;
        }
    }
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_fourier(&g, &f[0], &f[1], &e), GD_OK);
    double worst = 0;
    for (int i = 0; i <= 1000; i++) {
        double s = i / 1000.0;
        if (i % 7 == 3)
            s = nextafter(s, 0);     /* k s just below an integer for many k */
        double d[3][2];
        gd_gait_eval(&g, (size_t)-1, s, 2, d);
        for (int c = 0; c < 2; c++)
            for (int order = 0; order < 3; order++) {
                double scale = order == 0 ? fabs(f[c].a0) : 0, direct = order == 0 ? f[c].a0 : 0;
                for (int k = 1; k <= f[c].n; k++) {
                    double w = TWO_PI * k, ck = cos(w * s), sk = sin(w * s);
                    double a = f[c].cos_k[k - 1], b = f[c].sin_k[k - 1];
                    scale += pow(w, order) * (fabs(a) + fabs(b));
                    direct += order == 0 ? a * ck + b * sk
                            : order == 1 ? w * (-a * sk + b * ck)
                                         : -w * w * (a * ck + b * sk);
                }
                double ref = (double)fourier_direct(&f[c], s, order);
                double err_ref = fabs(d[order][c] - ref) / scale;
                double err_direct = fabs(d[order][c] - direct) / scale;
                assert_true(err_ref < 1e-13);
                assert_true(err_direct < 1e-13);
                if (err_ref > worst)
                    worst = err_ref;
            }
    }
    /* not vacuous: the evaluation is not bit-for-bit the reference */
    assert_true(worst > 0);
    gd_gait_free(&g);
}

static void test_square(void **state)
{
    (void)state;
    gd_gait_t g, w;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {1, 2};
    assert_int_equal(gd_gait_square(&g, 0.5, c, GD_DIR_CCW, &e), GD_OK);
    assert_int_equal(g.nseg, 4);
    /* the corners, ccw from (c1 + a, c2 + a), at s = 0, 1/4, 1/2, 3/4 */
    const double corners[5][2] = {{1.5, 2.5}, {0.5, 2.5}, {0.5, 1.5}, {1.5, 1.5}, {1.5, 2.5}};
    for (size_t k = 0; k < 4; k++) {
        double s0, s1, a[3][2], b[3][2];
        gd_gait_segment_range(&g, k, &s0, &s1);
        assert_true(fabs(s0 - 0.25 * k) < 1e-15 && fabs(s1 - 0.25 * (k + 1)) < 1e-15);
        gd_gait_eval(&g, k, s0, 1, a);
        gd_gait_eval(&g, k, s1, 1, b);
        for (int i = 0; i < 2; i++) {
            assert_true(fabs(a[0][i] - corners[k][i]) < 1e-15);
            assert_true(fabs(b[0][i] - corners[k + 1][i]) < 1e-14);
            /* one side in a quarter period: speed 4 * side length */
            assert_true(fabs(a[1][i] - 4 * (corners[k + 1][i] - corners[k][i])) < 1e-14);
        }
    }
    assert_int_equal(gd_gait_square(&w, 0.5, c, GD_DIR_CW, &e), GD_OK);
    double p[3][2];
    gd_gait_eval(&w, 0, 0.25, 0, p);           /* cw reaches (c1 + a, c2 - a) first */
    assert_true(fabs(p[0][0] - 1.5) < 1e-15 && fabs(p[0][1] - 1.5) < 1e-15);
    gd_gait_free(&g);
    gd_gait_free(&w);
}

static void test_polyline_linear(void **state)
{
    (void)state;
    /* a 3-4-5 triangle: chord-length knots at 3/12 and 7/12 */
    const double pts[4][2] = {{0, 0}, {3, 0}, {3, 4}, {0, 0}};
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_polyline(&g, pts, 4, GD_INTERP_LINEAR, &e), GD_OK);
    assert_int_equal(g.npoints, 3);                   /* explicit closure dropped */
    assert_int_equal(g.nseg, 3);
    assert_true(fabs(g.knots[1] - 0.25) < 1e-15);
    assert_true(fabs(g.knots[2] - 7.0 / 12) < 1e-15);
    double d[3][2];
    gd_gait_eval(&g, 2, g.knots[2], 1, d);
    assert_true(fabs(d[0][0] - 3) < 1e-14 && fabs(d[0][1] - 4) < 1e-14);
    /* constant speed = perimeter 12 along every side */
    assert_true(fabs(hypot(d[1][0], d[1][1]) - 12) < 1e-12);
    gd_gait_eval(&g, (size_t)-1, 0.125, 0, d);         /* halfway along the first side */
    assert_true(fabs(d[0][0] - 1.5) < 1e-14 && fabs(d[0][1]) < 1e-14);
    gd_gait_t c;
    assert_int_equal(gd_gait_copy(&c, &g, &e), GD_OK);
    gd_gait_free(&g);
    gd_gait_eval(&c, 1, 0.5, 0, d);
    assert_true(fabs(d[0][0] - 3) < 1e-14);
    gd_gait_free(&c);
}

static void test_polyline_spline(void **state)
{
    (void)state;
    enum { N = 64 };
    double pts[N][2];
    for (int i = 0; i < N; i++) {
        pts[i][0] = cos(TWO_PI * i / N);
        pts[i][1] = sin(TWO_PI * i / N);
    }
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_polyline(&g, (const double (*)[2])pts, N, GD_INTERP_SPLINE, &e), GD_OK);
    /* interpolates, and is C2 across every knot (periodic spline) */
    for (size_t k = 0; k < g.nseg; k++) {
        size_t prev = (k + g.nseg - 1) % g.nseg;
        double a[3][2], b[3][2];
        gd_gait_eval(&g, k, g.knots[k], 2, a);
        gd_gait_eval(&g, prev, g.knots[prev + 1], 2, b);
        for (int i = 0; i < 2; i++) {
            assert_true(fabs(a[0][i] - pts[k][i]) < 1e-14);
            assert_true(fabs(a[0][i] - b[0][i]) < 1e-13);
            assert_true(fabs(a[1][i] - b[1][i]) < 1e-9 * (1 + fabs(a[1][i])));
            assert_true(fabs(a[2][i] - b[2][i]) < 1e-8 * (1 + fabs(a[2][i])));
        }
    }
    /* between knots it stays on the unit circle to the spline bound
     * 5/384 h^4 max|f''''| with h = 2 pi / 64 in arc length: 1.2e-6 */
    double worst = 0;
    for (int k = 0; k < 1000; k++) {
        double d[3][2];
        gd_gait_eval(&g, (size_t)-1, (k + 0.5) / 1000, 0, d);
        worst = fmax(worst, fabs(hypot(d[0][0], d[0][1]) - 1));
    }
    assert_true(worst < 1.2e-6);
    assert_true(worst > 0);          /* it is not the circle itself */
    check_derivatives(&g, 1e-5);
    gd_gait_free(&g);
}

static void expect_invalid(gd_status_t st, const gd_error_t *e, const char *field)
{
    assert_int_equal(st, GD_EINVAL);
    assert_string_equal(e->field, field);
}

static void test_validation(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    double c[2] = {0, 0};
    gd_error_init(&e);
    expect_invalid(gd_gait_circle(&g, 0, c, 0, GD_DIR_CCW, &e), &e, "amplitude");
    gd_error_init(&e);
    expect_invalid(gd_gait_circle(&g, NAN, c, 0, GD_DIR_CCW, &e), &e, "amplitude");
    gd_error_init(&e);
    expect_invalid(gd_gait_circle(&g, GD_GAIT_MAX_ABS_PHI * 2, c, 0, GD_DIR_CCW, &e), &e, "amplitude");
    gd_error_init(&e);
    double bad_c[2] = {0, INFINITY};
    expect_invalid(gd_gait_square(&g, 1, bad_c, GD_DIR_CCW, &e), &e, "center/1");
    gd_error_init(&e);
    double r[2] = {1, -1};
    expect_invalid(gd_gait_ellipse(&g, r, 0, c, 0, GD_DIR_CCW, &e), &e, "radii/1");
    gd_error_init(&e);
    expect_invalid(gd_gait_square(&g, -1, c, GD_DIR_CCW, &e), &e, "half_width");

    const double two[2][2] = {{0, 0}, {1, 1}};
    gd_error_init(&e);
    expect_invalid(gd_gait_polyline(&g, two, 2, GD_INTERP_LINEAR, &e), &e, "points");
    const double closed_tri[3][2] = {{0, 0}, {1, 1}, {0, 0}};   /* 2 distinct after closure */
    gd_error_init(&e);
    expect_invalid(gd_gait_polyline(&g, closed_tri, 3, GD_INTERP_LINEAR, &e), &e, "points");
    const double rep[4][2] = {{0, 0}, {1, 0}, {1, 0}, {0, 1}};
    gd_error_init(&e);
    expect_invalid(gd_gait_polyline(&g, rep, 4, GD_INTERP_SPLINE, &e), &e, "points/2");
    const double nan_pt[3][2] = {{0, 0}, {1, NAN}, {0, 1}};
    gd_error_init(&e);
    expect_invalid(gd_gait_polyline(&g, nan_pt, 3, GD_INTERP_LINEAR, &e), &e, "points/1/1");
    double (*many)[2] = calloc(GD_GAIT_MAX_POINTS + 2, sizeof *many);
    assert_non_null(many);
    for (int i = 0; i < GD_GAIT_MAX_POINTS + 2; i++) {
        many[i][0] = cos(i * 1e-3);
        many[i][1] = sin(i * 1e-3);
    }
    gd_error_init(&e);
    expect_invalid(gd_gait_polyline(&g, (const double (*)[2])many, GD_GAIT_MAX_POINTS + 2,
                                    GD_INTERP_LINEAR, &e), &e, "points");
    gd_error_init(&e);      /* exactly the limit is accepted */
    assert_int_equal(gd_gait_polyline(&g, (const double (*)[2])many, GD_GAIT_MAX_POINTS,
                                      GD_INTERP_LINEAR, &e), GD_OK);
    gd_gait_free(&g);
    free(many);

    gd_fourier_series_t z = {.a0 = 1}, f = {.n = 1, .cos_k = {1}};
    gd_error_init(&e);
    expect_invalid(gd_gait_fourier(&g, &z, &z, &e), &e, "phi1");
    gd_fourier_series_t big = {.n = GD_GAIT_MAX_HARMONICS + 1};
    gd_error_init(&e);
    expect_invalid(gd_gait_fourier(&g, &f, &big, &e), &e, "phi2/cos");
    gd_fourier_series_t inf = {.n = 2, .sin_k = {0, INFINITY}};
    gd_error_init(&e);
    expect_invalid(gd_gait_fourier(&g, &f, &inf, &e), &e, "phi2/sin/1");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_circle),
        cmocka_unit_test(test_ellipse_and_fourier_agree),
        cmocka_unit_test(test_fourier_many_harmonics),
        cmocka_unit_test(test_square),
        cmocka_unit_test(test_polyline_linear),
        cmocka_unit_test(test_polyline_spline),
        cmocka_unit_test(test_validation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
