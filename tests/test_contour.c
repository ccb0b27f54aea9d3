/* test_contour: marching squares, stitching, junctions and loop integrals
 * (core/contour.h) on analytic functions whose zero sets are known in
 * closed form. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>

#include <cmocka.h>

#include "contour.h"

/* H = phi1^2 - phi2^2 + c: saddle at the origin with H = c, Hessian
 * eigenvalues -2 and 2; for c > 0 the zero set is the hyperbola opening
 * along phi2 (two arcs, top and bottom), for c < 0 along phi1, for c = 0 the
 * two diagonals crossing at the origin. */
typedef struct {
    double c;
} saddle_t;

static gd_status_t saddle_fn(const void *d, const double p[2], int order, double *v, double g[2],
                             double h[3], gd_error_t *err)
{
    const saddle_t *s = d;
    *v = p[0] * p[0] - p[1] * p[1] + s->c;
    if (order >= 1 && g) {
        g[0] = 2 * p[0];
        g[1] = -2 * p[1];
    }
    if (order >= 2 && h) {
        h[0] = 2;
        h[1] = 0;
        h[2] = -2;
    }
    return GD_OK;
}

/* H = phi1^2 + phi2^2 - r^2 shifted to centre (x0, y0). */
typedef struct {
    double r, x0, y0;
} bowl_t;

static gd_status_t bowl_fn(const void *d, const double p[2], int order, double *v, double g[2],
                           double h[3], gd_error_t *err)
{
    const bowl_t *b = d;
    double x = p[0] - b->x0, y = p[1] - b->y0;
    *v = x * x + y * y - b->r * b->r;
    if (order >= 1 && g) {
        g[0] = 2 * x;
        g[1] = 2 * y;
    }
    if (order >= 2 && h) {
        h[0] = 2;
        h[1] = 0;
        h[2] = 2;
    }
    return GD_OK;
}

static double *sample(gd_field_fn fn, const void *d, const gd_axis_t ax[2])
{
    double *F = malloc(sizeof(double) * ax[0].count * ax[1].count);
    assert_non_null(F);
    for (int j = 0; j < ax[1].count; j++)
        for (int i = 0; i < ax[0].count; i++) {
            double p[2] = {gd_axis_node(&ax[0], i), gd_axis_node(&ax[1], j)};
            fn(d, p, 0, &F[(size_t)j * ax[0].count + i], NULL, NULL, NULL);
        }
    return F;
}

static int on_boundary(const double p[2], const gd_axis_t ax[2])
{
    double e = 1e-12;
    return fabs(p[0] - ax[0].from) < e || fabs(p[0] - ax[0].to) < e || fabs(p[1] - ax[1].from) < e ||
           fabs(p[1] - ax[1].to) < e;
}

static void test_saddle_topology(void **state)
{
    (void)state;
    gd_axis_t ax[2] = {{-1, 1, 40}, {-1, 1, 40}};
    double cs[3] = {0.05, -0.05, 0.0};
    for (int k = 0; k < 3; k++) {
        saddle_t s = {cs[k]};
        double *F = sample(saddle_fn, &s, ax);
        gd_contour_opts_t o = {.fn = saddle_fn, .data = &s, .junction_tol = -1};
        gd_zero_set_t z;
        gd_error_t err;
        gd_error_init(&err);
        assert_int_equal(gd_zero_level(F, ax, &o, &z, &err), GD_OK);
        /* the default tolerance is 5% of max |H| on the grid */
        double fmax_abs = 0;
        for (int q = 0; q < 40 * 40; q++)
            fmax_abs = fmax(fmax_abs, fabs(F[q]));
        assert_true(fabs(z.junction_tol - GD_JUNCTION_TOL_REL * fmax_abs) < 1e-15);
        assert_int_equal(z.ncurves, 2);
        for (size_t c = 0; c < z.ncurves; c++) {
            const gd_curve_t *cv = &z.curves[c];
            assert_false(cv->closed);
            assert_true(on_boundary(cv->points[0], ax));
            assert_true(on_boundary(cv->points[cv->npoints - 1], ax));
            /* vertices refined to the exact zero along their grid edge */
            for (size_t q = 0; q < cv->npoints; q++) {
                double v;
                saddle_fn(&s, cv->points[q], 0, &v, NULL, NULL, NULL);
                assert_true(fabs(v) < 1e-11);
            }
            /* c > 0: each arc stays on one side of phi2 = 0 (top or bottom);
             * c < 0: on one side of phi1 = 0 */
            int axis = cs[k] > 0 ? 1 : 0;
            if (cs[k] != 0) {
                double sgn = cv->points[0][axis] > 0 ? 1 : -1;
                for (size_t q = 0; q < cv->npoints; q++)
                    assert_true(sgn * cv->points[q][axis] > 0);
            }
        }
        /* the saddle (H = c there) is a junction when |c| is within the
         * tolerance (about 0.05 here, so c = +-0.05 sits at the edge) */
        if (cs[k] == 0) {
            assert_int_equal(z.njunctions, 1);
            assert_true(hypot(z.junctions[0].phi[0], z.junctions[0].phi[1]) < 1e-12);
            assert_true(fabs(z.junctions[0].value) < 1e-12);
            assert_true(fabs(z.junctions[0].eig[0] + 2) < 1e-12);
            assert_true(fabs(z.junctions[0].eig[1] - 2) < 1e-12);
        } else {
            assert_int_equal(z.njunctions, fabs(cs[k]) <= z.junction_tol ? 1 : 0);
        }
        gd_zero_set_free(&z);
        free(F);
    }
}

/* With an explicit tolerance above |c| the near-crossing is reported, with
 * H at the saddle equal to c (derivation: H(0, 0) = c). */
static void test_junction_tolerance(void **state)
{
    (void)state;
    gd_axis_t ax[2] = {{-1, 1, 31}, {-1.2, 0.8, 27}};
    saddle_t s = {0.03};
    double *F = sample(saddle_fn, &s, ax);
    gd_contour_opts_t o = {.fn = saddle_fn, .data = &s, .junction_tol = 0.031};
    gd_zero_set_t z;
    gd_error_t err;
    gd_error_init(&err);
    assert_int_equal(gd_zero_level(F, ax, &o, &z, &err), GD_OK);
    assert_int_equal(z.njunctions, 1);
    assert_true(fabs(z.junctions[0].value - 0.03) < 1e-12);
    gd_zero_set_free(&z);
    o.junction_tol = 0.029;
    assert_int_equal(gd_zero_level(F, ax, &o, &z, &err), GD_OK);
    assert_int_equal(z.njunctions, 0);
    gd_zero_set_free(&z);
    free(F);
}

/* Closed circle r = 0.6 around (0.1, -0.05): one closed curve, integral of
 * H = rho^2 - r^2 over the disc = 2 pi r^4 / 4 - pi r^4 = -pi r^4 / 2. */
static void test_closed_loop_and_integral(void **state)
{
    (void)state;
    bowl_t b = {0.6, 0.1, -0.05};
    double exact = -M_PI * pow(b.r, 4) / 2;
    double prev = 0;
    for (int n = 21; n <= 81; n = 2 * n - 1) {
        gd_axis_t ax[2] = {{-1, 1, n}, {-1, 1, n}};
        double *F = sample(bowl_fn, &b, ax);
        gd_contour_opts_t o = {.fn = bowl_fn, .data = &b, .junction_tol = -1};
        gd_zero_set_t z;
        gd_error_t err;
        gd_error_init(&err);
        assert_int_equal(gd_zero_level(F, ax, &o, &z, &err), GD_OK);
        assert_int_equal(z.ncurves, 1);
        assert_true(z.curves[0].closed);
        assert_true(z.curves[0].has_integral);
        assert_true(gd_polygon_area((const double (*)[2])z.curves[0].points, z.curves[0].npoints) > 0);
        assert_int_equal(z.njunctions, 0); /* a minimum, not a saddle */
        double e = fabs(z.curves[0].integral - exact);
        print_message("bowl n %d: integral error %.3e\n", n, e);
        /* the polygon is inscribed (vertices on the circle), so the error is
         * the integral of H over the lunes between chord and arc: O(h^4)
         * because H vanishes on the arc.  Convergence study: each halving of
         * h must shrink it by at least 8 (measured 6.8e-6, 4.0e-7, 2.2e-8 for
         * 21, 41, 81 nodes: ratios 17, 18). */
        if (prev > 0)
            assert_true(e < prev / 8);
        assert_true(e < 1e-3 * fabs(exact));
        prev = e;
        gd_zero_set_free(&z);
        free(F);
    }
}

/* Without an exact function vertices are linear interpolants: their
 * distance to the true curve (|H| / |grad H| to first order) is O(h^2).
 * Measured worst distances 1.7e-2, 3.0e-3, 9.2e-4, 2.3e-4, 6.1e-5 for 11 to
 * 161 nodes (ratios 5.6, 3.2, 4.0, 3.8). */
static void test_vertex_convergence_linear(void **state)
{
    (void)state;
    saddle_t s = {0.1};
    double prev = 0;
    for (int n = 11; n <= 161; n = 2 * n - 1) {
        gd_axis_t ax[2] = {{-1, 1, n}, {-1, 1, n}};
        double *F = sample(saddle_fn, &s, ax);
        gd_contour_opts_t o = {.fn = NULL, .junction_tol = -1};
        gd_zero_set_t z;
        gd_error_t err;
        gd_error_init(&err);
        assert_int_equal(gd_zero_level(F, ax, &o, &z, &err), GD_OK);
        double worst = 0;
        for (size_t c = 0; c < z.ncurves; c++)
            for (size_t q = 0; q < z.curves[c].npoints; q++) {
                double v, g[2];
                saddle_fn(&s, z.curves[c].points[q], 1, &v, g, NULL, NULL);
                worst = fmax(worst, fabs(v) / hypot(g[0], g[1]));
            }
        print_message("saddle n %d: worst vertex distance %.3e\n", n, worst);
        if (prev > 0) /* O(h^2): ratio 4 per halving, allow 3 */
            assert_true(worst < prev / 3);
        prev = worst;
        gd_zero_set_free(&z);
        free(F);
    }
    assert_true(prev < 1e-3);
}

/* Ambiguous cells: H = phi1 phi2 + c on the single cell [-1,1]^2 has
 * corners 1+c, -1+c, 1+c, -1+c (alternating for |c| < 1) and is its own
 * bilinear interpolant, so the asymptotic decider must reproduce the true
 * topology: the zero set phi1 phi2 = -c lies in quadrants II and IV for
 * c > 0 and I and III for c < 0, each arc within one quadrant. */
static gd_status_t cross_fn(const void *d, const double p[2], int order, double *v, double g[2],
                            double h[3], gd_error_t *err)
{
    *v = p[0] * p[1] + ((const saddle_t *)d)->c;
    return GD_OK;
}

static void test_ambiguous_cell(void **state)
{
    (void)state;
    gd_axis_t ax[2] = {{-1, 1, 2}, {-1, 1, 2}};
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        saddle_t s = {0.3 * sgn};
        double *F = sample(cross_fn, &s, ax);
        gd_contour_opts_t o = {.fn = NULL, .junction_tol = -1};
        gd_zero_set_t z;
        gd_error_t err;
        gd_error_init(&err);
        assert_int_equal(gd_zero_level(F, ax, &o, &z, &err), GD_OK);
        assert_int_equal(z.ncurves, 2);
        for (size_t c = 0; c < 2; c++) {
            assert_int_equal(z.curves[c].npoints, 2);
            const double *p = z.curves[c].points[0], *q = z.curves[c].points[1];
            double mid[2] = {0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])};
            assert_true(mid[0] * mid[1] * sgn < 0);
            assert_true(p[0] * q[0] >= 0 && p[1] * q[1] >= 0);
        }
        gd_zero_set_free(&z);
        free(F);
    }
}

/* Loop integrals are exact (to rounding) for polynomials of degree <= 5 on
 * any polygon: compare with Green's-theorem polygon moments. */
static gd_status_t quad_fn(const void *d, const double p[2], int order, double *v, double g[2],
                           double h[3], gd_error_t *err)
{
    double x = p[0], y = p[1];
    *v = 1 + 0.5 * x - 0.3 * y + 2 * x * x - y * y + 0.7 * x * y;
    return GD_OK;
}

static void test_loop_integral_polynomial(void **state)
{
    (void)state;
    /* a non-convex star polygon, counter-clockwise */
    enum { NP = 37 };
    double pts[NP][2];
    for (int k = 0; k < NP; k++) {
        double t = 2 * M_PI * k / NP, r = 0.5 + 0.25 * cos(5 * t);
        pts[k][0] = 0.05 + r * cos(t);
        pts[k][1] = -0.1 + r * sin(t);
    }
    /* exact moments by Green's theorem */
    double A = 0, Sx = 0, Sy = 0, Sxx = 0, Syy = 0, Sxy = 0;
    for (int k = 0; k < NP; k++) {
        double x0 = pts[k][0], y0 = pts[k][1], x1 = pts[(k + 1) % NP][0], y1 = pts[(k + 1) % NP][1];
        double cr = x0 * y1 - x1 * y0;
        A += cr / 2;
        Sx += cr * (x0 + x1) / 6;
        Sy += cr * (y0 + y1) / 6;
        Sxx += cr * (x0 * x0 + x0 * x1 + x1 * x1) / 12;
        Syy += cr * (y0 * y0 + y0 * y1 + y1 * y1) / 12;
        Sxy += cr * (x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0) / 24;
    }
    double exact = A + 0.5 * Sx - 0.3 * Sy + 2 * Sxx - Syy + 0.7 * Sxy;
    gd_axis_t ax[2] = {{-1, 1, 23}, {-1, 1, 17}};
    double v;
    gd_error_t err;
    gd_error_init(&err);
    assert_int_equal(gd_loop_integral((const double (*)[2])pts, NP, ax, 1, NULL, quad_fn, NULL, NULL, &v, &err),
                     GD_OK);
    assert_true(fabs(v - exact) < 1e-12);
    assert_true(fabs(A - gd_polygon_area((const double (*)[2])pts, NP)) < 1e-15);
    /* the same with node values for interior cells (exact for bicubics) */
    double *F = sample(quad_fn, NULL, ax);
    assert_int_equal(gd_loop_integral((const double (*)[2])pts, NP, ax, 1, F, quad_fn, NULL, NULL, &v, &err),
                     GD_OK);
    assert_true(fabs(v - exact) < 1e-12);
    free(F);
    /* clockwise traversal flips the sign (winding -1) */
    double rev[NP][2];
    for (int k = 0; k < NP; k++) {
        rev[k][0] = pts[NP - 1 - k][0];
        rev[k][1] = pts[NP - 1 - k][1];
    }
    assert_int_equal(gd_loop_integral((const double (*)[2])rev, NP, ax, 2, NULL, quad_fn, NULL, NULL, &v, &err),
                     GD_OK);
    assert_true(fabs(v + exact) < 1e-12);
    /* a polygon leaving the grid is refused */
    pts[3][0] = 1.5;
    assert_int_equal(gd_loop_integral((const double (*)[2])pts, NP, ax, 1, NULL, quad_fn, NULL, NULL, &v, &err),
                     GD_EINVAL);
}

/* H = -(phi1^2 + phi2^2) on an odd grid touches zero only at the origin
 * node: the segments the marching rule draws there all collapse onto that
 * node, and no curve is reported.  H = phi1 on an odd grid is zero along a
 * whole grid line: one open curve, the line itself, without repeated
 * vertices. */
static gd_status_t dome_fn(const void *d, const double p[2], int order, double *v, double g[2],
                           double h[3], gd_error_t *err)
{
    *v = -(p[0] * p[0] + p[1] * p[1]);
    return GD_OK;
}

static gd_status_t plane_fn(const void *d, const double p[2], int order, double *v, double g[2],
                            double h[3], gd_error_t *err)
{
    *v = p[0];
    return GD_OK;
}

static void test_zeros_on_nodes(void **state)
{
    (void)state;
    gd_axis_t ax[2] = {{-1, 1, 21}, {-1, 1, 21}};
    gd_contour_opts_t o = {.fn = NULL, .junction_tol = -1};
    gd_zero_set_t z;
    gd_error_t err;
    gd_error_init(&err);
    double *F = sample(dome_fn, NULL, ax);
    assert_int_equal(gd_zero_level(F, ax, &o, &z, &err), GD_OK);
    assert_int_equal(z.ncurves, 0);
    gd_zero_set_free(&z);
    free(F);
    F = sample(plane_fn, NULL, ax);
    assert_int_equal(gd_zero_level(F, ax, &o, &z, &err), GD_OK);
    assert_int_equal(z.ncurves, 1);
    assert_false(z.curves[0].closed);
    assert_int_equal(z.curves[0].npoints, 21);
    for (size_t q = 0; q < z.curves[0].npoints; q++)
        assert_true(fabs(z.curves[0].points[q][0]) < 1e-15);
    gd_zero_set_free(&z);
    free(F);
}

/* Guards the deadline while stitching: every vertex of a zero-level curve
 * is refined on its grid edge by up to 60 evaluations of the exact field,
 * and before the fix that whole pass ran without looking at the clock (at
 * the API's largest height grid, 1001 x 1001 over +-100 rad, about 1 s past
 * an already-passed deadline).  With the deadline passed, at most one
 * clock interval of 64 edges may be refined (64 x 60 evaluations); the
 * circle of radius 0.8 on a 1001-node grid crosses about 3200 edges
 * (perimeter over spacing times 4/pi), which took about 25000 evaluations
 * before. */
typedef struct {
    bowl_t bowl;
    long evals;
} counted_bowl_t;

static gd_status_t counted_bowl_fn(const void *d, const double p[2], int order, double *v,
                                   double g[2], double h[3], gd_error_t *err)
{
    counted_bowl_t *c = (counted_bowl_t *)d;
    c->evals++;
    return bowl_fn(&c->bowl, p, order, v, g, h, err);
}

static void test_deadline_while_stitching(void **state)
{
    (void)state;
    gd_axis_t ax[2] = {{-1, 1, 1001}, {-1, 1, 1001}};
    counted_bowl_t c = {{0.8, 0.01, -0.02}, 0};
    double *F = sample(bowl_fn, &c.bowl, ax);
    gd_budget_t passed = gd_budget_deadline(1e-9); /* long passed */
    gd_contour_opts_t o = {.fn = counted_bowl_fn, .data = &c, .junction_tol = -1,
                           .budget = &passed};
    gd_zero_set_t z;
    gd_error_t err;
    gd_error_init(&err);
    assert_int_equal(gd_zero_level(F, ax, &o, &z, &err), GD_ELIMIT);
    assert_true(c.evals <= 64 * 60);
    assert_int_equal(z.ncurves, 0);
    /* without a deadline the same call succeeds: one closed curve */
    c.evals = 0;
    o.budget = NULL;
    gd_error_init(&err);
    assert_int_equal(gd_zero_level(F, ax, &o, &z, &err), GD_OK);
    assert_int_equal(z.ncurves, 1);
    assert_true(z.curves[0].closed);
    assert_true(c.evals > 64 * 60);
    gd_zero_set_free(&z);
    free(F);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_saddle_topology),
        cmocka_unit_test(test_junction_tolerance),
        cmocka_unit_test(test_closed_loop_and_integral),
        cmocka_unit_test(test_vertex_convergence_linear),
        cmocka_unit_test(test_ambiguous_cell),
        cmocka_unit_test(test_loop_integral_polynomial),
        cmocka_unit_test(test_zeros_on_nodes),
        cmocka_unit_test(test_deadline_while_stitching),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
