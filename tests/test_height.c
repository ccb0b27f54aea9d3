/* test_height: height-function grids (core/height.h) against independent
 * finite differences, the Stokes identity for the loop quadrature, and the
 * zero-level topology of H_x in minimum-perturbation coordinates. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "connection.h"
#include "contour.h"
#include "curvature.h"
#include "displacement.h"
#include "gait.h"
#include "height.h"
#include "minpert.h"

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};
static const gd_model_t fluid3 = {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3},
                                  .params = {0.2, 1, 1}};
static const gd_model_t fluid2 = {.desc = &gd_model_perfect_fluid, .links = {0.5, 1, 0.5},
                                  .params = {0.2, 1, 1}};

/* DA = dA + [A1, A2] from central differences of A (order-0 evaluations
 * only), the definition with xi = +A phidot (core/curvature.h). */
static void fd_curvature(const gd_model_t *m, const gd_frame_t *fr, const double p[2], double h,
                         double out[3])
{
    gd_conn_t c0, c[4];
    gd_error_t err;
    gd_error_init(&err);
    double q[4][2] = {{p[0] + h, p[1]}, {p[0] - h, p[1]}, {p[0], p[1] + h}, {p[0], p[1] - h}};
    assert_int_equal(gd_connection_eval(m, fr, p, 0, &c0, &err), GD_OK);
    for (int k = 0; k < 4; k++)
        assert_int_equal(gd_connection_eval(m, fr, q[k], 0, &c[k], &err), GD_OK);
    double a1[3], a2[3], br[3];
    for (int r = 0; r < 3; r++) {
        a1[r] = c0.A[GD_D0][r][0];
        a2[r] = c0.A[GD_D0][r][1];
    }
    gd_se2_bracket(a1, a2, br);
    for (int r = 0; r < 3; r++) {
        double d1A2 = (c[0].A[GD_D0][r][1] - c[1].A[GD_D0][r][1]) / (2 * h);
        double d2A1 = (c[2].A[GD_D0][r][0] - c[3].A[GD_D0][r][0]) / (2 * h);
        out[r] = d1A2 - d2A1 + br[r];
    }
}

/* The grid tabulates the outer links' parts once per axis node and solves
 * only what DA needs; gd_curvature_eval evaluates the whole connection at
 * each shape.  Both are the same operations on the same doubles, so every
 * grid value must equal the point evaluation bit for bit (and the order-0
 * value path must equal the value of the order-1 jet path), for both models,
 * unequal outer links (no symmetry to lean on), links over 2 (a moment
 * scale other than 1), the middle and com_mean frames and a skewed,
 * unsymmetric grid of odd width (the middle frame's nodes go in pairs, the
 * last of a row alone). */
static void test_grid_equals_point_evaluation(void **state)
{
    (void)state;
    const gd_model_t skew = {.desc = &gd_model_purcell, .links = {0.7, 1.3, 1.1},
                             .params = {1, 2.5}};
    /* links of 2 and more: the LU's moment scale is 1/2, not 1 */
    const gd_model_t longer = {.desc = &gd_model_purcell, .links = {2.5, 3.25, 2.1},
                               .params = {1, 2}};
    const gd_model_t *models[] = {&purcell, &fluid3, &skew, &longer};
    const gd_frame_t frames[] = {{.kind = GD_FRAME_MIDDLE}, {.kind = GD_FRAME_COM_MEAN}};
    gd_axis_t ax[2] = {{-2.9, 2.3, 23}, {-1.7, 3.1, 19}};
    gd_error_t err;
    gd_error_init(&err);
    long compared = 0;
    for (size_t m = 0; m < sizeof models / sizeof *models; m++)
        for (size_t f = 0; f < sizeof frames / sizeof *frames; f++) {
            gd_height_grid_t g;
            assert_int_equal(gd_height_grid(models[m], &frames[f], ax, 7, NULL, &g, &err), GD_OK);
            for (int j = 0; j < ax[1].count; j++)
                for (int i = 0; i < ax[0].count; i++) {
                    double phi[2] = {gd_axis_node(&ax[0], i), gd_axis_node(&ax[1], j)};
                    gd_curv_t c0, c1;
                    assert_int_equal(gd_curvature_eval(models[m], &frames[f], phi, 0, &c0, &err),
                                     GD_OK);
                    assert_int_equal(gd_curvature_eval(models[m], &frames[f], phi, 1, &c1, &err),
                                     GD_OK);
                    for (int c = 0; c < 3; c++) {
                        double v = g.H[c][(size_t)j * (size_t)ax[0].count + (size_t)i];
                        if (memcmp(&v, &c0.H[c], sizeof v) != 0 ||
                            memcmp(&c0.H[c], &c1.H[c], sizeof v) != 0)
                            fail_msg("model %zu frame %zu H[%d] at (%g, %g): grid %.17g, point "
                                     "%.17g, order 1 %.17g", m, f, c, phi[0], phi[1], v,
                                     c0.H[c], c1.H[c]);
                        compared++;
                    }
                }
            gd_height_grid_free(&g);
        }
    assert_int_equal(compared, 4L * 2 * 23 * 19 * 3);
}

/* Grid values (exact derivatives) vs central differences: the difference
 * must fall as h^2 (ratio ~4 per halving, asserted >= 3) in the middle, the
 * com_mean and the minimum-perturbation frame (in the last, the FD of A'
 * includes the frame's derivative terms, so agreement also checks that
 * DA' = Ad(beta^-1) DA).  Measured max differences for h = 4e-3, 2e-3,
 * 1e-3: 2.4e-6, 6.0e-7, 1.5e-7 (middle and com_mean), 6.3e-7, 1.6e-7,
 * 4.0e-8 (minimum perturbation): ratio 4.0. */
static void test_grid_vs_fd(void **state)
{
    (void)state;
    gd_minpert_field_t *f = NULL;
    gd_error_t err;
    gd_error_init(&err);
    double reg[2][2] = {{-2.5, 2.5}, {-2.5, 2.5}};
    assert_int_equal(gd_minpert_solve(&purcell, (const double (*)[2])reg, 41, NULL, &f, &err), GD_OK);
    gd_frame_t frs[3] = {{.kind = GD_FRAME_MIDDLE}, {.kind = GD_FRAME_COM_MEAN}, gd_minpert_frame(f)};
    gd_axis_t ax[2] = {{-1.9, 1.7, 5}, {-1.3, 2.1, 4}};
    for (int k = 0; k < 3; k++) {
        gd_height_grid_t g;
        assert_int_equal(gd_height_grid(&purcell, &frs[k], ax, 7, NULL, &g, &err), GD_OK);
        double e_prev = 0;
        for (double h = 4e-3; h >= 1e-3; h /= 2) {
            double e = 0;
            for (int j = 0; j < ax[1].count; j++)
                for (int i = 0; i < ax[0].count; i++) {
                    double p[2] = {gd_axis_node(&ax[0], i), gd_axis_node(&ax[1], j)}, fd[3];
                    fd_curvature(&purcell, &frs[k], p, h, fd);
                    for (int c = 0; c < 3; c++)
                        e = fmax(e, fabs(fd[c] - g.H[c][j * ax[0].count + i]));
                }
            print_message("frame %d h %.0e: max |FD - exact| %.3e\n", k, h, e);
            if (e_prev > 0)
                assert_true(e < e_prev / 3);
            e_prev = e;
        }
        assert_true(e_prev < 1e-5);
        gd_height_grid_free(&g);
    }
    gd_minpert_free(f);
}

/* Stokes: iint dA (no bracket) over a polygon equals oint A dphi along it.
 * Line integral: 5-point Gauss-Legendre per edge (independent of the cell
 * quadrature), checked against core/displacement's BVI of the same
 * polygon; the polygon's edges are straight, so both sides integrate the
 * same region exactly and the difference is the quadratures' error
 * (degree-5 rules on cells of 0.05 and 1/120 of an ellipse per edge:
 * measured 6e-14; asserted 1e-8 relative). */
typedef struct {
    const gd_model_t *m;
    int comp;
} dA_t;

static gd_status_t dA_fn(const void *d, const double p[2], int order, double *v, double g[2],
                         double h[3], gd_error_t *err)
{
    const dA_t *a = d;
    gd_curv_t cv;
    gd_status_t st = gd_curvature_eval_signed(a->m, NULL, p, 0, 0.0, &cv, err);
    *v = cv.H[a->comp];
    return st;
}

static void test_stokes(void **state)
{
    (void)state;
    static const double gx[5] = {-0.9061798459386640, -0.5384693101056831, 0,
                                 0.5384693101056831, 0.9061798459386640};
    static const double gw[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                 0.4786286704993665, 0.2369268850561891};
    const gd_model_t *ms[2] = {&purcell, &fluid3};
    double radii[3] = {0.5, 1.2, 2.0};
    enum { NP = 120 };
    double worst = 0;
    for (int k = 0; k < 2; k++)
        for (int r = 0; r < 3; r++) {
            double pts[NP][2];
            for (int q = 0; q < NP; q++) {
                double t = 2 * M_PI * q / NP;
                /* an off-centre ellipse so nothing is symmetric */
                pts[q][0] = 0.2 + radii[r] * cos(t);
                pts[q][1] = -0.1 + 0.7 * radii[r] * sin(t);
            }
            double line[3] = {0, 0, 0};
            for (int q = 0; q < NP; q++) {
                const double *a = pts[q], *b = pts[(q + 1) % NP];
                for (int g = 0; g < 5; g++) {
                    double s = 0.5 * (1 + gx[g]);
                    double p[2] = {a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])};
                    gd_conn_t c;
                    gd_error_t err;
                    gd_error_init(&err);
                    assert_int_equal(gd_connection_eval(ms[k], NULL, p, 0, &c, &err), GD_OK);
                    for (int row = 0; row < 3; row++)
                        line[row] += 0.5 * gw[g] * (c.A[GD_D0][row][0] * (b[0] - a[0]) +
                                                    c.A[GD_D0][row][1] * (b[1] - a[1]));
                }
            }
            /* core/displacement's BVI of the same polygon (linear
             * polyline gait) is a third, independent line integral */
            gd_gait_t gait = {0};
            gd_error_t gerr;
            gd_error_init(&gerr);
            assert_int_equal(gd_gait_polyline(&gait, (const double (*)[2])pts, NP, GD_INTERP_LINEAR,
                                              &gerr), GD_OK);
            double bvi[3];
            assert_int_equal(gd_displacement_bvi(ms[k], NULL, &gait, NULL, NULL, bvi, &gerr), GD_OK);
            gd_gait_free(&gait);
            for (int row = 0; row < 3; row++)
                assert_true(fabs(bvi[row] - line[row]) < 1e-8 * (1 + fabs(line[row])));
            gd_axis_t ax[2] = {{-2.5, 2.5, 101}, {-2.5, 2.5, 101}};
            for (int row = 0; row < 3; row++) {
                dA_t d = {ms[k], row};
                double area;
                gd_error_t err;
                gd_error_init(&err);
                assert_int_equal(gd_loop_integral((const double (*)[2])pts, NP, ax, 1, NULL, dA_fn, &d, NULL,
                                                  &area, &err), GD_OK);
                assert_true(fabs(area - line[row]) < 1e-8 * (1 + fabs(line[row])));
                worst = fmax(worst, fabs(area - line[row]));
            }
        }
    print_message("Stokes: max |area - line| = %.2e\n", worst);
}

/* Zero-level topology of H_x in minimum-perturbation coordinates. */
typedef struct {
    size_t nclosed, nopen, njunctions;
    double loop_integral, diag_phi1, loop_extent, hmax;
    gd_zero_set_t z;
} topo_t;

static void topology_tol(const gd_model_t *m, double R, int count, double tol, topo_t *t)
{
    gd_minpert_field_t *f = NULL;
    gd_error_t err;
    gd_error_init(&err);
    double reg[2][2] = {{-R, R}, {-R, R}};
    assert_int_equal(gd_minpert_solve(m, (const double (*)[2])reg, 41, NULL, &f, &err), GD_OK);
    gd_frame_t fr = gd_minpert_frame(f);
    gd_axis_t ax[2] = {{-R, R, count}, {-R, R, count}};
    gd_height_grid_t g;
    assert_int_equal(gd_height_grid(m, &fr, ax, 1u << GD_HX, NULL, &g, &err), GD_OK);
    gd_height_fn_t hf = {.model = m, .frame = &fr, .component = GD_HX};
    gd_contour_opts_t o = {.fn = gd_height_point, .data = &hf, .junction_tol = tol};
    assert_int_equal(gd_zero_level(g.H[GD_HX], ax, &o, &t->z, &err), GD_OK);
    t->hmax = 0;
    for (int k = 0; k < count * count; k++)
        t->hmax = fmax(t->hmax, fabs(g.H[GD_HX][k]));
    t->nclosed = t->nopen = 0;
    t->njunctions = t->z.njunctions;
    t->diag_phi1 = NAN;
    t->loop_integral = NAN;
    t->loop_extent = 0;
    for (size_t c = 0; c < t->z.ncurves; c++) {
        const gd_curve_t *cv = &t->z.curves[c];
        if (!cv->closed) {
            t->nopen++;
            continue;
        }
        t->nclosed++;
        /* does it wind around the origin? (ray along +phi1) */
        int w = 0;
        for (size_t q = 0; q < cv->npoints; q++) {
            const double *a = cv->points[q], *b = cv->points[(q + 1) % cv->npoints];
            if ((a[1] <= 0) != (b[1] <= 0) && a[0] + (0 - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) > 0)
                w++;
            /* crossing of the diagonal phi1 = phi2 in the first quadrant */
            double da = a[0] - a[1], db = b[0] - b[1];
            if ((da <= 0) != (db <= 0) && a[0] + b[0] > 0) {
                double s = da / (da - db);
                t->diag_phi1 = a[0] + s * (b[0] - a[0]);
            }
            t->loop_extent = fmax(t->loop_extent, fabs(a[0]));
        }
        if (w % 2 == 1)
            t->loop_integral = cv->integral;
    }
    gd_height_grid_free(&g);
    gd_minpert_free(f);
}

static void topology(const gd_model_t *m, double R, int count, topo_t *t)
{
    topology_tol(m, R, count, -1, t);
}

/* Purcell: on the default region (+-2.5) exactly one closed loop, around
 * the origin (the forward optimal gait), with a negative enclosed integral
 * (a counter-clockwise gait along it moves toward -x, like every small CCW
 * circle).  Measured: crosses the diagonal at phi1 = phi2 = 1.416, integral
 * -0.313, no junction.  Over +-4 an outer zero-level curve (open, reaching
 * the boundary) appears with junctions: four saddles, symmetric under
 * (phi1, phi2) -> (phi2, phi1) and -> (-phi1, -phi2), at (1.17, 3.58) with
 * H_x = -2.7e-3 (2% of max |H_x|), and the inner loop persists. */
static void test_purcell_topology(void **state)
{
    (void)state;
    topo_t t;
    topology(&purcell, 2.5, 101, &t);
    print_message("purcell +-2.5: %zu closed, %zu open, %zu junctions, loop integral %.4f, "
                  "diagonal at %.4f\n", t.nclosed, t.nopen, t.njunctions, t.loop_integral, t.diag_phi1);
    assert_int_equal(t.nclosed, 1);
    assert_true(t.loop_integral < 0);
    /* Independent method: the PMP forward optimal gait (POST /v1/optimal-gait,
     * core/pmp, exact re-integration) starts on the diagonal at phi1(0) =
     * 1.4117 with |x| = 0.3106 per cycle.  The loop crosses at 1.4161 and
     * its cBVI integral is -0.3127 (0.7% from the exact value along the PMP
     * gait, the size of the minpert cBVI errors in test_minpert.c). */
    assert_true(fabs(t.diag_phi1 - 1.4117) < 0.02);
    assert_true(fabs(fabs(t.loop_integral) - 0.3106) < 0.02 * 0.3106);
    assert_int_equal(t.njunctions, 0);
    gd_zero_set_free(&t.z);

    topology(&purcell, 4.0, 161, &t);
    print_message("purcell +-4: %zu closed, %zu open, %zu junctions, loop integral %.4f\n",
                  t.nclosed, t.nopen, t.njunctions, t.loop_integral);
    assert_true(t.loop_integral < 0);
    assert_true(t.nopen >= 2);
    assert_true(t.njunctions >= 4 && t.njunctions % 2 == 0);
    for (size_t k = 0; k < t.z.njunctions; k++) {
        const gd_junction_t *J = &t.z.junctions[k];
        assert_true(J->eig[0] < 0 && J->eig[1] > 0);
        assert_true(fabs(J->value) <= t.z.junction_tol);
        /* outside the inner loop */
        assert_true(hypot(J->phi[0], J->phi[1]) > 2);
    }
    gd_zero_set_free(&t.z);
}

/* Perfect fluid, alpha = 0.2: reported, not matched to the paper's
 * picture.  Measured (minimum-perturbation region +-3, then +-4):
 *  eta = 1/3: one closed loop around the origin (integral -0.1025), open
 *             outer curves; over +-4 four junctions near (0.03, -3.14)
 *             (H_x = -1.6e-3) - the paper's "outer curve with junctions";
 *  eta = 1/2: one closed loop (integral -0.316), outer open curves, no
 *             junction and no second closed loop on either region - the
 *             paper's second eta = 1/2 loop is not reproduced.
 * Listing every saddle over +-4 (tolerance infinite) shows why: both have
 * saddles of H_x near (0, -pi) and its images, with |H_x| = 4.6% of
 * max |H_x| for eta = 1/3 (below the 5% default, hence junctions) and 7.8%
 * for eta = 1/2.  Asserted: the inner loop around the origin for both;
 * the four eta = 1/3 junctions at the default tolerance; and that the
 * near-(0, -pi) saddle is relatively closer to zero for eta = 1/3 (all
 * stable from 81 to 161 grid nodes and from 21 to 81 frame nodes). */
static void test_fluid_topology(void **state)
{
    (void)state;
    const gd_model_t *ms[2] = {&fluid3, &fluid2};
    const char *names[2] = {"eta 1/3", "eta 1/2"};
    for (int k = 0; k < 2; k++) {
        topo_t t;
        topology(ms[k], 3.0, 121, &t);
        print_message("fluid %s +-3: %zu closed, %zu open, %zu junctions, loop integral %.4f\n",
                      names[k], t.nclosed, t.nopen, t.njunctions, t.loop_integral);
        assert_true(isfinite(t.loop_integral) && t.loop_integral < 0);
        gd_zero_set_free(&t.z);
    }
    topo_t t;
    topology(&fluid3, 4.0, 121, &t);
    assert_int_equal(t.njunctions, 4);
    for (size_t k = 0; k < t.z.njunctions; k++)
        assert_true(fabs(hypot(t.z.junctions[k].phi[0], t.z.junctions[k].phi[1]) - M_PI) < 0.1);
    gd_zero_set_free(&t.z);
    double rel[2];
    for (int k = 0; k < 2; k++) {
        topology_tol(ms[k], 4.0, 121, 1e300, &t);
        double hmax = t.hmax, best = INFINITY;
        for (size_t q = 0; q < t.z.njunctions; q++) {
            const gd_junction_t *J = &t.z.junctions[q];
            if (hypot(J->phi[0], J->phi[1] + M_PI) < 0.3)
                best = fabs(J->value) / hmax;
        }
        assert_true(isfinite(best));
        rel[k] = best;
        gd_zero_set_free(&t.z);
    }
    print_message("saddle near (0, -pi): |H|/max %.3f (eta 1/3), %.3f (eta 1/2)\n", rel[0], rel[1]);
    assert_true(rel[0] < rel[1]);
}

static void test_bad_grid(void **state)
{
    (void)state;
    gd_height_grid_t g;
    gd_error_t err;
    gd_error_init(&err);
    gd_axis_t bad[2] = {{1, 1, 5}, {-1, 1, 5}};
    assert_int_equal(gd_height_grid(&purcell, NULL, bad, 7, NULL, &g, &err), GD_EINVAL);
    gd_axis_t big[2] = {{-1, 1, 1002}, {-1, 1, 5}};
    gd_error_init(&err);
    assert_int_equal(gd_height_grid(&purcell, NULL, big, 7, NULL, &g, &err), GD_EINVAL);
    gd_axis_t ok[2] = {{-1, 1, 5}, {-1, 1, 5}};
    gd_error_init(&err);
    assert_int_equal(gd_height_grid(&purcell, NULL, ok, 0, NULL, &g, &err), GD_EINVAL);
    gd_error_init(&err);
    gd_budget_t passed = gd_budget_deadline(gd_clock_now() - 1); /* already passed */
    assert_int_equal(gd_height_grid(&purcell, NULL, ok, 7, &passed, &g, &err), GD_ELIMIT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grid_vs_fd),
        cmocka_unit_test(test_grid_equals_point_evaluation),
        cmocka_unit_test(test_stokes),
        cmocka_unit_test(test_purcell_topology),
        cmocka_unit_test(test_fluid_topology),
        cmocka_unit_test(test_bad_grid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
