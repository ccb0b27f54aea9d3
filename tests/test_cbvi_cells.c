/* test_cbvi_cells: the minimum-perturbation frame's cBVI area integral cell
 * by cell (core/cbvi_cells.c, taken by gd_displacement_area_integral)
 * against the direct Green quadrature (gd_displacement_area_integral_green
 * at rtol 1e-13, atol 1e-15, the reference).
 *
 * Convergence study (fields on the models' default regions, Purcell +-2.5,
 * perfect fluid +-3, 41 nodes, so cells of 0.125 and 0.15 rad; circles of
 * radius 0.1 ... 2.5 (fluid 0.12 ... 3, touching the region's edge), squares
 * of half-width 0.05 ... 2.5 (edges on grid lines), ellipses, centred and
 * off-centre, both directions; 24 loops), the largest difference over the
 * three components relative to the largest |I_r|:
 *   Gauss-Legendre 4 x 4 a cell, Chebyshev 7 x 7 a cut cell:  1.7e-12
 *   5 x 5 and 8 x 8 (the method's):                           3.9e-13
 *   7 x 7 and 12 x 12:                                        3.3e-13
 * the last two within 4e-14 of each other but for one loop, the centred
 * Purcell square of half-width 2, whose I_x = 0.0025 is a cancellation
 * (3e-13 relative, 1e-15 absolute, in both: the reference's own error).
 * The tests assert 1e-11 relative (plus 1e-15 absolute), at the default
 * tolerances (1e-11, 1e-12) of the method under test, on a selection of
 * those loops, a coarse grid's (refined cells) and other gait kinds. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "displacement.h"
#include "internal/cbvi_cells.h"
#include "minpert.h"

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};
static const gd_model_t fluid = {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3},
                                 .params = {0.2, 1, 1}};
static const gd_disp_tol_t tight = {1e-13, 1e-15, 0};

static gd_minpert_field_t *field(const gd_model_t *m, double half_width, int n)
{
    double reg[2][2] = {{-half_width, half_width}, {-half_width, half_width}};
    gd_minpert_field_t *f = NULL;
    gd_error_t err;
    gd_error_init(&err);
    assert_int_equal(gd_minpert_solve(m, (const double (*)[2])reg, n, NULL, &f, &err), GD_OK);
    return f;
}

typedef struct {
    int kind;          /* 0 circle, 1 ellipse, 2 square */
    double a, b;       /* radius / half-width; ellipse radii (a, b) */
    double c[2];
    int dir;
} loop_t;

static void make_loop(const loop_t *l, gd_gait_t *g)
{
    gd_error_t err;
    gd_error_init(&err);
    gd_status_t st;
    if (l->kind == 0) {
        st = gd_gait_circle(g, l->a, l->c, M_PI / 4, (gd_direction_t)l->dir, &err);
    } else if (l->kind == 1) {
        double r[2] = {l->a, l->b};
        st = gd_gait_ellipse(g, r, 0.3, l->c, 0.2, (gd_direction_t)l->dir, &err);
    } else {
        st = gd_gait_square(g, l->a, l->c, (gd_direction_t)l->dir, &err);
    }
    assert_int_equal(st, GD_OK);
}

/* the dispatcher's answer is the cell method's, within 1e-11 relative of
 * the direct quadrature's */
static void check_gait(const gd_model_t *m, const gd_minpert_field_t *f, const gd_gait_t *gait,
                       size_t i)
{
    gd_frame_t fr = gd_minpert_frame(f);
    const gd_gait_t g = *gait;
    {
        gd_error_t err;
        gd_error_init(&err);
        double I[3], C[3], R[3];
        int applied = 0;
        assert_int_equal(gd_displacement_area_integral(m, &fr, &g, 1.0, NULL, NULL, I, &err), GD_OK);
        /* the dispatcher took the cell method */
        assert_int_equal(gd_cbvi_cells_area_integral(m, &fr, &g, NULL, NULL, C, &applied, &err),
                         GD_OK);
        assert_int_equal(applied, 1);
        assert_memory_equal(I, C, sizeof I);
        assert_int_equal(gd_displacement_area_integral_green(m, &fr, &g, 1.0, &tight, NULL, R, &err),
                         GD_OK);
        double scale = fmax(fabs(R[0]), fmax(fabs(R[1]), fabs(R[2])));
        for (int r = 0; r < 3; r++) {
            if (!(fabs(I[r] - R[r]) <= 1e-11 * scale + 1e-15))
                print_error("loop %zu component %d: cells %.17g, direct %.17g\n", i, r, I[r], R[r]);
            assert_true(fabs(I[r] - R[r]) <= 1e-11 * scale + 1e-15);
        }
    }
}

static void check_loops(const gd_model_t *m, const gd_minpert_field_t *f, const loop_t *loops,
                        size_t n)
{
    for (size_t i = 0; i < n; i++) {
        gd_gait_t g;
        make_loop(&loops[i], &g);
        check_gait(m, f, &g, i);
        gd_gait_free(&g);
    }
}

static void test_purcell_loops(void **state)
{
    (void)state;
    gd_minpert_field_t *f = field(&purcell, 2.5, 41);
    const loop_t loops[] = {
        {0, 2, 0, {0, 0}, 0},        /* the 50 ms goal's circle */
        {0, 2.3, 0, {0, 0}, 1},      /* clockwise; a sample of the loop on a grid line */
        {0, 2.5, 0, {0, 0}, 0},      /* touching the region's edge */
        {2, 2, 0, {0, 0}, 0},        /* edges on grid lines */
        {2, 1, 0, {0.3, -0.7}, 1},
        {1, 2, 1, {0.3, -0.2}, 0},
        {0, 0.1, 0, {1.3, 1.2}, 0},  /* inside one or two cells */
        {2, 0.05, 0, {-0.4, 0.6}, 0},
        {0, 0.02, 0, {0.0625, 0.0625}, 0}, /* inside one cell: no cut at all */
        {2, 0.01, 0, {-0.0625, 0.0625}, 1},
    };
    check_loops(&purcell, f, loops, sizeof loops / sizeof loops[0]);
    gd_minpert_free(f);
}

static void test_fluid_loops(void **state)
{
    (void)state;
    gd_minpert_field_t *f = field(&fluid, 3, 41);
    const loop_t loops[] = {
        {0, 1.56, 0, {0.9, -0.8}, 0},
        {2, 1.2, 0, {0.3, -0.7}, 1},
        {1, 0.48, 1.9, {0, 0.1}, 1},
    };
    check_loops(&fluid, f, loops, sizeof loops / sizeof loops[0]);
    gd_minpert_free(f);
}

/* A coarse grid (step 0.5, refined to cells of 0.125) */
static void test_coarse_grid(void **state)
{
    (void)state;
    gd_minpert_field_t *f = field(&purcell, 2.5, 11);
    const loop_t loops[] = {{0, 1.7, 0, {0.2, 0.1}, 0}, {2, 1.5, 0, {0, 0}, 1}};
    check_loops(&purcell, f, loops, sizeof loops / sizeof loops[0]);
    gd_minpert_free(f);
}

/* Other gaits take the same method: a Fourier gait whose 40th harmonic
 * makes the angles turn 80 times a cycle, a linear and a spline polyline. */
static void test_other_gaits(void **state)
{
    (void)state;
    gd_minpert_field_t *f = field(&purcell, 2.5, 41);
    gd_error_t err;
    gd_error_init(&err);
    gd_fourier_series_t a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    a.n = b.n = 40;
    a.a0 = 0.1;
    a.cos_k[0] = b.sin_k[0] = 1.5;
    a.cos_k[39] = 0.03;
    b.sin_k[39] = 0.02;
    gd_gait_t g;
    assert_int_equal(gd_gait_fourier(&g, &a, &b, &err), GD_OK);
    check_gait(&purcell, f, &g, 0);
    gd_gait_free(&g);
    const double pts[5][2] = {{-1.9, -1.2}, {1.7, -1.5}, {2.0, 0.0}, {0.4, 1.75}, {-1.1, 0.9}};
    for (int interp = 0; interp < 2; interp++) {
        assert_int_equal(gd_gait_polyline(&g, pts, 5, (gd_interp_t)interp, &err), GD_OK);
        check_gait(&purcell, f, &g, 1 + (size_t)interp);
        gd_gait_free(&g);
    }
    gd_minpert_free(f);
}

/* A loop leaving the region fails naming the region, as the direct
 * quadrature does; a deadline already past is GD_ELIMIT. */
static void test_errors(void **state)
{
    (void)state;
    gd_minpert_field_t *f = field(&purcell, 2.5, 41);
    gd_frame_t fr = gd_minpert_frame(f);
    gd_gait_t g;
    loop_t out = {0, 1, 0, {2, 0}, 0};
    make_loop(&out, &g);
    gd_error_t err;
    gd_error_init(&err);
    double I[3];
    assert_int_equal(gd_displacement_area_integral(&purcell, &fr, &g, 1.0, NULL, NULL, I, &err),
                     GD_EINVAL);
    assert_string_equal(err.field, "region/phi1");
    gd_gait_free(&g);
    loop_t in = {0, 2, 0, {0, 0}, 0};
    make_loop(&in, &g);
    gd_error_init(&err);
    gd_budget_t passed = gd_budget_deadline(gd_clock_now() - 1);
    double tw[3], x[3];
    assert_int_equal(gd_displacement_cbvi(&purcell, &fr, &g, NULL, &passed, tw, x, &err), GD_ELIMIT);
    assert_non_null(strstr(err.text, "cBVI"));
    gd_gait_free(&g);
    gd_minpert_free(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_purcell_loops),
        cmocka_unit_test(test_fluid_loops),
        cmocka_unit_test(test_coarse_grid),
        cmocka_unit_test(test_other_gaits),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
