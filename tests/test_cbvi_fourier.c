/* test_cbvi_fourier: the cBVI area integral by the Fourier series of DA
 * (core/cbvi_fourier.c) against independent references, and the limits of
 * gd_displacement_area_integral's choice of method.
 *
 * - Agreement with the direct Green quadrature
 *   (gd_displacement_area_integral_green) where that is affordable: circles,
 *   clockwise ellipses, squares, a linear heptagon (amplitudes 1 and 3, and
 *   6 for a circle and a square) and a spline through it (amplitude 1), off-centre at
 *   (0.3, -0.2), three models (Purcell 1 1 1 drag ratio 2, an asymmetric
 *   Purcell 0.7 1 1.4 drag ratio 3, the perfect fluid 1/3 1 1/3 aspect 0.2)
 *   in the middle and com_mean frames.  Measured: largest difference 2.7e-15
 *   (typically 1e-16), against the stated
 *   tolerance max(atol, rtol |I|) = 1e-12 ... 7e-12 of each method; asserted
 *   within twice that.  Convergence of the series itself (the outer band
 *   bound of the file header) at the default tolerance: 32 x 32 modes leave
 *   1e-7 to 1e-5, 64 x 64 1e-15 to 1e-11 (every closed form here converges
 *   at 64; the com_mean heptagon of amplitude 20 and 60 needs 128).
 * - Whole period cells: in the middle frame DA is 2 pi periodic, so over
 *   a square of half-width m pi (side 2 m pi, m^2 whole cells) every
 *   non-constant mode integrates to zero and I = m^2 I(one cell); m = 30
 *   (half-width 94.2, near the 100 rad limit of a gait) against m^2 times
 *   the direct quadrature over one cell.  Measured relative difference
 *   4.4e-16 (Purcell) and 1.0e-14 (fluid).
 * - Stokes for the theta component (DA_theta = dA_theta, no bracket):
 *   I_theta = oint A_theta dphi = the BVI's theta, a line integral whose
 *   cost is linear in the loop's length: circles of amplitude 20, 60 and
 *   100, an ellipse and a square of 60, both frames.  Measured agreement
 *   within 2.6e-14 (1 + |I|).
 * - Winding numbers: a doubly traversed circle (a Fourier gait, the
 *   Gauss-Kronrod boundary sum) gives twice the closed form's integral.
 * - The minimum-perturbation frame's row tables (core/displacement.c, grids
 *   finer than 0.5 rad): Stokes in that frame, the area integral of dA'
 *   alone (bracket 0) equals the frame's BVI, a line integral that shares
 *   no code with the tables, for a circle and the spline heptagon on the
 *   default 41-node grid over +-2.5 rad, both at (rtol, atol) = (1e-13,
 *   1e-15): measured within 2.3e-14 (asserted 4e-13 |I|); and the theta of
 *   DA' (frame independent) equals the middle frame's at the defaults.
 * - Limits: loops wider than 2 pi in a frame the series cannot represent
 *   (a custom frame), a spline too long for the boundary sum, a model whose
 *   DA the series does not resolve: GD_ELIMIT naming cBVI, at once (no
 *   timed assertion: the messages say which path refused). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "displacement.h"
#include "internal/cbvi_fourier.h"
#include "minpert.h"

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1}, .params = {1, 2}};
static const gd_model_t purcell_asym = {.desc = &gd_model_purcell, .links = {0.7, 1, 1.4},
                                        .params = {1, 3}};
static const gd_model_t fluid = {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3},
                                 .params = {0.2, 1, 1}};
static const gd_frame_t com = {.kind = GD_FRAME_COM_MEAN, .name = "com_mean"};

static const gd_disp_tol_t tight = {1e-13, 1e-15, 0};

static double max3(const double v[3])
{
    return fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
}

/* the stated tolerance of one method at the default tolerances */
static double stated(const double v[3])
{
    return fmax(GD_DISP_ATOL_DEFAULT, GD_DISP_RTOL_DEFAULT * max3(v));
}

static void heptagon(double a, double (*pts)[2])
{
    for (int k = 0; k < 7; k++) {
        double t = 2 * M_PI * k / 7;
        pts[k][0] = 0.3 + a * cos(t) * (1 + 0.3 * sin(3 * t));
        pts[k][1] = -0.2 + a * sin(t);
    }
}

static void make_gait(int kind, double a, gd_gait_t *g)
{
    gd_error_t e;
    gd_error_init(&e);
    const double c[2] = {0.3, -0.2};
    double r[2] = {a, 0.5 * a}, pts[7][2];
    gd_status_t st = GD_EINVAL;
    switch (kind) {
    case 0: st = gd_gait_circle(g, a, c, 0.4, GD_DIR_CCW, &e); break;
    case 1: st = gd_gait_ellipse(g, r, 0.3, c, 0.1, GD_DIR_CW, &e); break;
    case 2: st = gd_gait_square(g, a, c, GD_DIR_CCW, &e); break;
    case 3:
        heptagon(a, pts);
        st = gd_gait_polyline(g, (const double (*)[2])pts, 7, GD_INTERP_LINEAR, &e);
        break;
    default:
        heptagon(a, pts);
        st = gd_gait_polyline(g, (const double (*)[2])pts, 7, GD_INTERP_SPLINE, &e);
        break;
    }
    assert_int_equal(st, GD_OK);
}

static double worst_difference;   /* largest |Fourier - direct| seen, for the log */

static void check_agreement(const gd_model_t *m, const gd_frame_t *f, int kind, double a)
{
    gd_gait_t g;
    make_gait(kind, a, &g);
    gd_error_t e;
    gd_error_init(&e);
    double fo[3], di[3];
    int n = 0;
    gd_status_t st = gd_cbvi_fourier_area_integral(m, f, &g, NULL, NULL, fo, &n, &e);
    if (st != GD_OK)
        print_error("kind %d amplitude %g: %s\n", kind, a, e.text);
    assert_int_equal(st, GD_OK);
    assert_int_equal(gd_displacement_area_integral_green(m, f, &g, 1.0, NULL, NULL, di, &e), GD_OK);
    double allowed = 2 * (stated(fo) + stated(di));
    for (int r = 0; r < 3; r++)
        worst_difference = fmax(worst_difference, fabs(fo[r] - di[r]));
    for (int r = 0; r < 3; r++)
        if (!(fabs(fo[r] - di[r]) <= allowed)) {
            print_error("kind %d amplitude %g component %d: Fourier %.17g direct %.17g (%d modes)\n",
                        kind, a, r, fo[r], di[r], n);
            fail();
        }
    assert_true(max3(di) > 1e-3);
    gd_gait_free(&g);
}

static void test_agrees_with_direct(void **state)
{
    (void)state;
    const gd_model_t *models[3] = {&purcell, &purcell_asym, &fluid};
    const gd_frame_t *frames[2] = {NULL, &com};
    for (int mi = 0; mi < 3; mi++)
        for (int fi = 0; fi < 2; fi++)
            for (int kind = 0; kind < 5; kind++)
                for (int ai = 0; ai < 2; ai++) {
                    /* the spline of amplitude 3 is beyond the boundary
                     * sum's budget (test_limits) */
                    if (kind == 4 && ai == 1)
                        continue;
                    check_agreement(models[mi], frames[fi], kind, ai == 0 ? 1.0 : 3.0);
                }
    check_agreement(&purcell, NULL, 0, 6.0);
    check_agreement(&purcell_asym, &com, 2, 6.0);
    print_message("largest |Fourier - direct| %.3g\n", worst_difference);
}

static void test_whole_cells(void **state)
{
    (void)state;
    const gd_model_t *models[2] = {&purcell, &fluid};
    const double c[2] = {0.3, -0.2};
    for (int mi = 0; mi < 2; mi++) {
        gd_gait_t cell, big;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_gait_square(&cell, M_PI, c, GD_DIR_CCW, &e), GD_OK);
        assert_int_equal(gd_gait_square(&big, 30 * M_PI, c, GD_DIR_CCW, &e), GD_OK);
        double one[3], many[3];
        assert_int_equal(gd_displacement_area_integral_green(models[mi], NULL, &cell, 1.0, NULL,
                                                             NULL, one, &e), GD_OK);
        assert_int_equal(gd_displacement_area_integral(models[mi], NULL, &big, 1.0, NULL, NULL,
                                                       many, &e), GD_OK);
        /* errors: 900 times the cell's, plus the big one's own */
        double allowed = 2 * (900 * stated(one) + stated(many));
        print_message("whole cells, model %d: relative difference %.3g\n", mi,
                      fmax(fabs(many[0] - 900 * one[0]), fmax(fabs(many[1] - 900 * one[1]),
                                                             fabs(many[2] - 900 * one[2]))) /
                          max3(many));
        for (int r = 0; r < 3; r++)
            assert_true(fabs(many[r] - 900 * one[r]) <= allowed);
        assert_true(fabs(many[0]) > 1);
        gd_gait_free(&cell);
        gd_gait_free(&big);
    }
}

static void test_theta_is_bvi(void **state)
{
    (void)state;
    const gd_model_t *models[2] = {&purcell, &fluid};
    const gd_frame_t *frames[2] = {NULL, &com};
    const double c[2] = {0.3, -0.2};
    worst_difference = 0;
    for (int mi = 0; mi < 2; mi++)
        for (int fi = 0; fi < 2; fi++)
            for (int k = 0; k < 5; k++) {
                gd_gait_t g;
                gd_error_t e;
                gd_error_init(&e);
                double r[2] = {60, 35};
                if (k < 3)
                    assert_int_equal(gd_gait_circle(&g, k == 0 ? 20 : k == 1 ? 60 : 100, c, 0.4,
                                                    GD_DIR_CCW, &e), GD_OK);
                else if (k == 3)
                    assert_int_equal(gd_gait_ellipse(&g, r, 0.3, c, 0.1, GD_DIR_CW, &e), GD_OK);
                else
                    assert_int_equal(gd_gait_square(&g, 60, c, GD_DIR_CCW, &e), GD_OK);
                double tw[3], cb[3], line[3];
                assert_int_equal(gd_displacement_cbvi(models[mi], frames[fi], &g, NULL, NULL, tw,
                                                      cb, &e), GD_OK);
                assert_int_equal(gd_displacement_bvi(models[mi], frames[fi], &g, NULL, NULL, line,
                                                     &e), GD_OK);
                for (int q = 0; q < 3; q++)
                    assert_true(isfinite(tw[q]) && isfinite(cb[q]));
                worst_difference = fmax(worst_difference, fabs(tw[2] - line[2]) / (1 + max3(tw)));
                if (!(fabs(tw[2] - line[2]) <= 2 * (stated(tw) + stated(line)))) {
                    print_error("model %d frame %d gait %d: theta %.17g, BVI %.17g\n", mi, fi, k,
                                tw[2], line[2]);
                    fail();
                }
                gd_gait_free(&g);
            }
    print_message("largest |theta - BVI theta| / (1 + |I|) %.3g\n", worst_difference);
}

static void test_winding_number(void **state)
{
    (void)state;
    gd_gait_t once, twice;
    gd_error_t e;
    gd_error_init(&e);
    const double c[2] = {0.3, 0};
    assert_int_equal(gd_gait_circle(&once, 1.2, c, 0, GD_DIR_CCW, &e), GD_OK);
    gd_fourier_series_t t1 = {.a0 = 0.3, .n = 2, .cos_k = {0, 1.2}};
    gd_fourier_series_t t2 = {.a0 = 0.0, .n = 2, .sin_k = {0, 1.2}};
    assert_int_equal(gd_gait_fourier(&twice, &t1, &t2, &e), GD_OK);
    const gd_frame_t *frames[2] = {NULL, &com};
    for (int fi = 0; fi < 2; fi++) {
        double a[3], b[3];
        assert_int_equal(gd_cbvi_fourier_area_integral(&purcell, frames[fi], &once, NULL, NULL, a,
                                                       NULL, &e), GD_OK);
        assert_int_equal(gd_cbvi_fourier_area_integral(&purcell, frames[fi], &twice, NULL, NULL,
                                                       b, NULL, &e), GD_OK);
        for (int r = 0; r < 3; r++)
            assert_true(fabs(b[r] - 2 * a[r]) <= 2 * (stated(a) + stated(b)));
        assert_true(max3(a) > 0.1);
    }
    gd_gait_free(&once);
    gd_gait_free(&twice);
}

static void test_grid_frame_rows(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    const double region[2][2] = {{-2.5, 2.5}, {-2.5, 2.5}};
    gd_minpert_field_t *field;
    assert_int_equal(gd_minpert_solve(&purcell, region, 41, NULL, &field, &e), GD_OK);
    gd_frame_t mp = gd_minpert_frame(field);
    double worst = 0;
    for (int k = 0; k < 2; k++) {
        gd_gait_t g;
        const double c[2] = {0.2, -0.1};
        if (k == 0)
            assert_int_equal(gd_gait_circle(&g, 1.8, c, 0.3, GD_DIR_CCW, &e), GD_OK);
        else
            make_gait(4, 1.5, &g);
        double curl[3], line[3], full[3], mid[3];
        assert_int_equal(gd_displacement_area_integral(&purcell, &mp, &g, 0.0, &tight, NULL, curl, &e), GD_OK);
        assert_int_equal(gd_displacement_bvi(&purcell, &mp, &g, &tight, NULL, line, &e), GD_OK);
        assert_int_equal(gd_displacement_area_integral(&purcell, &mp, &g, 1.0, NULL, NULL, full, &e), GD_OK);
        assert_int_equal(gd_displacement_area_integral_green(&purcell, NULL, &g, 1.0, NULL, NULL, mid, &e), GD_OK);
        for (int r = 0; r < 3; r++) {
            worst = fmax(worst, fabs(curl[r] - line[r]));
            assert_true(fabs(curl[r] - line[r]) <= 4 * fmax(1e-15, 1e-13 * max3(line)));
        }
        worst = fmax(worst, fabs(full[2] - mid[2]));
        assert_true(fabs(full[2] - mid[2]) <= 2 * (stated(full) + stated(mid)));
        assert_true(max3(line) > 0.05);
        gd_gait_free(&g);
    }
    print_message("grid frame: largest difference %.3g\n", worst);
    gd_minpert_free(field);
}

static gd_status_t identity_beta(const void *data, const double phi[2], int order,
                                 gd_beta_t *out, gd_error_t *err)
{
    (void)data;
    (void)phi;
    (void)err;
    memset(out, 0, sizeof *out);
    out->order = order;
    return GD_OK;
}

static void expect_limit(const gd_model_t *m, const gd_frame_t *f, const gd_gait_t *g,
                         const char *words)
{
    gd_error_t e;
    gd_error_init(&e);
    double I[3];
    assert_int_equal(gd_displacement_area_integral(m, f, g, 1.0, NULL, NULL, I, &e), GD_ELIMIT);
    if (!strstr(e.text, "cBVI") || !strstr(e.text, words)) {
        print_error("message \"%s\" should name cBVI and say \"%s\"\n", e.text, words);
        fail();
    }
}

static void test_limits(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    /* a frame the series cannot take: the direct quadrature, refused when
     * wider than 2 pi; a narrower loop still runs */
    const gd_frame_t custom = {.kind = GD_FRAME_CUSTOM, .beta_fn = identity_beta, .name = "custom"};
    gd_gait_t g;
    const double c[2] = {0, 0};
    assert_int_equal(gd_gait_circle(&g, 3.5, c, 0, GD_DIR_CCW, &e), GD_OK);
    expect_limit(&purcell, &custom, &g, "direct quadrature");
    gd_gait_free(&g);
    assert_int_equal(gd_gait_circle(&g, 1.5, c, 0, GD_DIR_CCW, &e), GD_OK);
    double I[3], J[3];
    assert_int_equal(gd_displacement_area_integral(&purcell, &custom, &g, 1.0, NULL, NULL, I, &e),
                     GD_OK);
    /* the identity frame is the middle frame: the series agrees */
    assert_int_equal(gd_displacement_area_integral(&purcell, NULL, &g, 1.0, NULL, NULL, J, &e), GD_OK);
    for (int r = 0; r < 3; r++)
        assert_true(fabs(I[r] - J[r]) <= 2 * (stated(I) + stated(J)));
    gd_gait_free(&g);
    /* a spline too long for the boundary sum, and too wide for the direct
     * quadrature */
    make_gait(4, 20, &g);
    expect_limit(&purcell, &com, &g, "boundary sum");
    gd_gait_free(&g);
    /* nearly colliding links: DA is not resolved by 128 x 128 modes */
    const gd_model_t rough = {.desc = &gd_model_perfect_fluid, .links = {10, 0.1, 10},
                              .params = {0.001, 1, 1}};
    assert_int_equal(gd_gait_circle(&g, 20, c, 0, GD_DIR_CCW, &e), GD_OK);
    expect_limit(&rough, NULL, &g, "not resolved");
    gd_gait_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_agrees_with_direct),
        cmocka_unit_test(test_whole_cells),
        cmocka_unit_test(test_theta_is_bvi),
        cmocka_unit_test(test_winding_number),
        cmocka_unit_test(test_grid_frame_rows),
        cmocka_unit_test(test_limits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
