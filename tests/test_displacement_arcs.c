/* test_displacement_arcs: the exact reconstruction along smooth arcs
 * (core/displacement_arcs.c): nested Clenshaw-Curtis quadrature on
 * analytic arcs, CVODE on the others and on arcs that never settle.
 *
 * References for the asserted numbers:
 * - gd_displacement_exact (core/displacement.c, CVODE) on the same curve at
 *   tight tolerances (1e-13, 1e-15), whose own error test_displacement.c
 *   bounds; the agreement allowed, 1e-10 (1 + |g|), is the exact
 *   integration's promised 1e-9 (1 + |g|) with a margin of ten, and the
 *   spectral answers measured here agree to 4e-15 (circles) and 1e-13
 *   (the square's sides as arcs);
 * - the quadrature's path independence of the parametrisation (rate
 *   independence of g' = g xi): the same circle run at a speed varying by
 *   +-30%, and the circle cut into three arcs at irregular angles;
 * - the group structure: a circle wound 100 times in one arc (too many
 *   oscillations for one quadrature level, so the arc is halved) moves the
 *   body by g1^100, g1 the circle's own displacement;
 * - the symmetry of a centred circle of Purcell's swimmer (equal links):
 *   the loop is its own image under phi -> -phi, so y = theta = 0 (to
 *   rounding, 1e-15), as the quarter assembly of core/displacement.c
 *   gives;
 * - the method taken: an analytic arc takes no CVODE step (stats.steps 0),
 *   an arc declared only piecewise smooth does, and so does an arc
 *   declared smooth that has a kink at an irrational place (halving never
 *   puts it on a piece boundary, so no piece settles). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "pose.h"

#include "displacement.h"

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};
static const gd_model_t fluid = {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3},
                                 .params = {0.2, 1, 1}};
static const gd_disp_tol_t tight = {1e-13, 1e-15, 0};

/* A gait's one smooth segment as an arc, its parameter s warped by
 * s(t) = t + warp sin(2 pi t) / (2 pi) (speed 1 + warp cos(2 pi t)); with
 * windings > 1, the closed gait run that many times over t in [0, 1]
 * (s = windings t, taken modulo 1). */
typedef struct {
    const gd_gait_t *gait;
    double warp;
    int windings;
} gait_arc_t;

static void gait_arc_eval(const void *data, double t, double phi[2], double dphi[2])
{
    const gait_arc_t *a = data;
    double s = t + a->warp * sin(2 * M_PI * t) / (2 * M_PI);
    double ds = 1 + a->warp * cos(2 * M_PI * t);
    if (a->windings > 1) {
        s *= a->windings;
        s -= floor(s);
        ds *= a->windings;
    }
    double d[3][2];
    gd_gait_eval(a->gait, (size_t)-1, fmin(1, fmax(0, s)), 1, d);
    for (int k = 0; k < 2; k++) {
        phi[k] = d[0][k];
        dphi[k] = d[1][k] * ds;
    }
}

static void reference(const gd_model_t *m, const gd_gait_t *g, double out[3])
{
    gd_error_t e;
    gd_error_init(&e);
    gd_status_t st = gd_displacement_exact(m, NULL, g, &tight, NULL, out, NULL, NULL, 0, &e);
    if (st != GD_OK)
        print_error("reference failed: %s\n", e.text);
    assert_int_equal(st, GD_OK);
}

static void arcs_tol(const gd_model_t *m, const gd_disp_arc_t *a, size_t n,
                     const gd_disp_tol_t *tol, double out[3], gd_disp_stats_t *stats)
{
    gd_error_t e;
    gd_error_init(&e);
    gd_status_t st = gd_displacement_exact_arcs(m, NULL, a, n, tol, NULL, out, stats, &e);
    if (st != GD_OK)
        print_error("arcs failed: %s\n", e.text);
    assert_int_equal(st, GD_OK);
}

static void arcs(const gd_model_t *m, const gd_disp_arc_t *a, size_t n, double out[3],
                 gd_disp_stats_t *stats)
{
    arcs_tol(m, a, n, NULL, out, stats);
}

static void circle_case(const gd_model_t *m, double amplitude, const double center[2])
{
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_circle(&g, amplitude, center, 0.3, GD_DIR_CW, &e), GD_OK);
    double ref[3], got[3];
    reference(m, &g, ref);
    double tol = 1e-10 * (1 + td_pose_norm(ref));

    /* one analytic arc, then the same at a varying speed */
    gait_arc_t plain = {&g, 0, 1}, warped = {&g, 0.3, 1};
    gd_disp_arc_t one = {0, 1, gait_arc_eval, &plain, 1};
    gd_disp_stats_t stats;
    arcs(m, &one, 1, got, &stats);
    td_assert_pose_near(got, ref, tol);
    assert_int_equal(stats.steps, 0);
    assert_true(stats.connection_evals > 0 && stats.connection_evals <= 2 * 513);
    one.data = &warped;
    arcs(m, &one, 1, got, &stats);
    td_assert_pose_near(got, ref, tol);
    assert_int_equal(stats.steps, 0);

    /* three arcs cut at irregular places */
    gd_disp_arc_t three[3] = {{0, 0.217, gait_arc_eval, &plain, 1},
                              {0.217, 0.61, gait_arc_eval, &plain, 1},
                              {0.61, 1, gait_arc_eval, &plain, 1}};
    arcs(m, three, 3, got, &stats);
    td_assert_pose_near(got, ref, tol);
    assert_int_equal(stats.steps, 0);

    /* the same arcs declared piecewise smooth: CVODE */
    for (int k = 0; k < 3; k++)
        three[k].smooth = 0;
    arcs(m, three, 3, got, &stats);
    td_assert_pose_near(got, ref, tol);
    assert_true(stats.steps > 0);
    gd_gait_free(&g);
}

static void test_circles_match_cvode(void **state)
{
    (void)state;
    const double off[2] = {0.2, -0.1}, origin[2] = {0, 0};
    circle_case(&purcell, 0.5, off);
    circle_case(&purcell, 2.0, off);
    circle_case(&fluid, 1.0, origin);
    circle_case(&fluid, 3.0, off);
}

/* A circle wound K times in one arc: too many oscillations for one level
 * of CHEB_LEVEL_MAX = 512 points (K = 100 is 628 rad of phase), so the arc
 * is halved until its pieces settle.  Each winding moves the body by the
 * same group element g1, so the whole is g1^K (composed in SE(2)). */
static void compose(double g[3], const double h[3])
{
    double c = cos(g[2]), s = sin(g[2]);
    double x = g[0] + c * h[0] - s * h[1], y = g[1] + s * h[0] + c * h[1];
    g[0] = x;
    g[1] = y;
    g[2] += h[2];
}

static void test_wound_circle_is_halved(void **state)
{
    (void)state;
    const double off[2] = {0.2, -0.1};
    const int K = 100;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_circle(&g, 0.7, off, 0, GD_DIR_CW, &e), GD_OK);
    gait_arc_t plain = {&g, 0, 1};
    gd_disp_arc_t one = {0, 1, gait_arc_eval, &plain, 1};
    double g1[3], want[3] = {0, 0, 0}, got[3];
    arcs(&purcell, &one, 1, g1, NULL);
    for (int k = 0; k < K; k++)
        compose(want, g1);
    gait_arc_t w = {&g, 0, K};
    gd_disp_arc_t wound = {0, 1, gait_arc_eval, &w, 1};
    gd_disp_stats_t stats;
    arcs(&purcell, &wound, 1, got, &stats);
    assert_int_equal(stats.steps, 0);
    assert_true(stats.connection_evals > 513); /* more than one level-512 pass */
    td_assert_pose_near(got, want, 1e-10 * (1 + td_pose_norm(want)));
    gd_gait_free(&g);
}

static void test_centred_circle_is_symmetric(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_circle(&g, 1.2, NULL, M_PI / 4, GD_DIR_CW, &e), GD_OK);
    gait_arc_t plain = {&g, 0, 1};
    gd_disp_arc_t one = {0, 1, gait_arc_eval, &plain, 1};
    double got[3], ref[3];
    arcs(&purcell, &one, 1, got, NULL);
    reference(&purcell, &g, ref);
    assert_true(fabs(got[0]) > 0.01);
    assert_true(fabs(got[1]) <= 1e-14 && fabs(got[2]) <= 1e-14);
    assert_true(fabs(got[0] - ref[0]) <= 1e-10 * (1 + fabs(ref[0])));
    gd_gait_free(&g);
}

/* The square's sides as arcs; two neighbouring sides joined into one arc
 * with its corner at t = 1 / pi of the joined parameter. */
typedef struct {
    double c[2], h;
    int side0;      /* first side: corners k, k + 1 (clockwise from (c + h, c + h)) */
    double split;   /* 0: one side on [0, 1]; else two sides, the corner at split */
} side_arc_t;

static void corner(const side_arc_t *a, int k, double p[2])
{
    static const double sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, -1, 1};
    p[0] = a->c[0] + a->h * sx[k % 4];
    p[1] = a->c[1] + a->h * sy[k % 4];
}

static void side_arc_eval(const void *data, double t, double phi[2], double dphi[2])
{
    const side_arc_t *a = data;
    int k = a->side0;
    double u = t, len = 1;
    if (a->split > 0) {
        if (t > a->split) {
            k++;
            u = (t - a->split) / (1 - a->split);
            len = 1 - a->split;
        } else {
            u = t / a->split;
            len = a->split;
        }
    }
    double p0[2], p1[2];
    corner(a, k, p0);
    corner(a, k + 1, p1);
    for (int j = 0; j < 2; j++) {
        phi[j] = p0[j] + u * (p1[j] - p0[j]);
        dphi[j] = (p1[j] - p0[j]) / len;
    }
}

static void test_square_sides_and_a_hidden_kink(void **state)
{
    (void)state;
    const double c[2] = {0.3, 0.1}, h = 0.8;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_square(&g, h, c, GD_DIR_CW, &e), GD_OK);
    double ref[3], got[3];
    reference(&purcell, &g, ref);
    double tol = 1e-10 * (1 + td_pose_norm(ref));
    gd_gait_free(&g);

    /* four straight sides, each analytic: quadrature only */
    side_arc_t s[4];
    gd_disp_arc_t four[4];
    for (int k = 0; k < 4; k++) {
        s[k] = (side_arc_t){{c[0], c[1]}, h, k, 0};
        four[k] = (gd_disp_arc_t){0, 1, side_arc_eval, &s[k], 1};
    }
    /* the square starts at its corner (c + h, c + h) going clockwise */
    gd_disp_stats_t stats;
    arcs(&purcell, four, 4, got, &stats);
    td_assert_pose_near(got, ref, tol);
    assert_int_equal(stats.steps, 0);

    /* sides 0 + 1 as one arc declared smooth, its corner at 1 / pi: the
     * quadrature does not settle there, CVODE takes that arc.  CVODE steps
     * over a kink inside an arc with more than its usual error (this one
     * is 6e-9 off at the default tolerances, 3.1e-10 at the tight ones:
     * gaits restart it at their knots for that reason), so this case runs
     * at the tight ones and is held to the promised 1e-9 (1 + |g|). */
    side_arc_t joined = {{c[0], c[1]}, h, 0, 1 / M_PI};
    gd_disp_arc_t three[3] = {{0, 1, side_arc_eval, &joined, 1},
                              {0, 1, side_arc_eval, &s[2], 1},
                              {0, 1, side_arc_eval, &s[3], 1}};
    arcs_tol(&purcell, three, 3, &tight, got, &stats);
    td_assert_pose_near(got, ref, 1e-9 * (1 + td_pose_norm(ref)));
    assert_true(stats.steps > 0);
}

static void test_bad_arcs_and_cancel(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_circle(&g, 1, NULL, 0, GD_DIR_CW, &e), GD_OK);
    gait_arc_t plain = {&g, 0, 1};
    double out[3];
    gd_disp_arc_t backwards = {1, 0, gait_arc_eval, &plain, 1};
    assert_int_equal(gd_displacement_exact_arcs(&purcell, NULL, &backwards, 1, NULL, NULL, out,
                                                NULL, &e),
                     GD_EINVAL);
    assert_string_equal(e.field, "arcs");
    gd_error_init(&e);
    assert_int_equal(gd_displacement_exact_arcs(&purcell, NULL, NULL, 0, NULL, NULL, out, NULL,
                                                &e),
                     GD_EINVAL);
    /* a cancelled budget stops the quadrature before any work */
    atomic_int flag = 1;
    gd_budget_t b = gd_budget_deadline(0);
    b.cancel = &flag;
    gd_disp_arc_t one = {0, 1, gait_arc_eval, &plain, 1};
    gd_error_init(&e);
    assert_int_equal(gd_displacement_exact_arcs(&purcell, NULL, &one, 1, NULL, &b, out, NULL, &e),
                     GD_ECANCELLED);
    gd_gait_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_circles_match_cvode),
        cmocka_unit_test(test_centred_circle_is_symmetric),
        cmocka_unit_test(test_wound_circle_is_halved),
        cmocka_unit_test(test_square_sides_and_a_hidden_kink),
        cmocka_unit_test(test_bad_arcs_and_cancel),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
