/* test_displacement: the exact net displacement (CVODE reconstruction,
 * core/displacement.h).
 *
 * References for the asserted numbers:
 * - an independent fixed-step classical RK4 of the same ODE written here,
 *   with its own Richardson error estimate (|y_N - y_2N| / 15);
 * - group identities: reversal gives the inverse, a back-and-forth path
 *   gives the identity, the frame change conjugates by beta(phi0)
 *   (h = g beta, so h(0)^-1 h(1) = beta0^-1 g(1) beta0 on a closed gait);
 * - theta' = xi_theta commutes, so exact theta equals the BVI theta;
 * - rate independence: the same curve at a +-30% varying speed;
 * - the quarter assembly of symmetric swimmers and gaits against the full
 *   integration of the same cycle (gd_displacement_exact_full);
 * - the tolerance study: default (1e-11, 1e-12) against (1e-13, 1e-15)
 *   differed by at most 2.2e-10 (1 + |g|) over centre (0.2, -0.1) circles
 *   and squares of amplitude 0.05 ... 5, Purcell and perfect fluid, below
 *   the promised 1e-9 (1 + |g|); (1e-10, 1e-11) gave 1.9e-9, too loose. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "pose.h"

#include "displacement.h"
#include "internal/roots.h"

#define TWO_PI 6.283185307179586

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};
static const gd_model_t fluid = {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3},
                                 .params = {0.2, 1, 1}};
static const gd_frame_t com = {.kind = GD_FRAME_COM_MEAN, .name = "com_mean"};
static const gd_disp_tol_t tight = {1e-13, 1e-15, 0};

static void exact(const gd_model_t *m, const gd_frame_t *f, const gd_gait_t *g,
                  const gd_disp_tol_t *tol, double out[3])
{
    gd_error_t e;
    gd_error_init(&e);
    gd_status_t st = gd_displacement_exact(m, f, g, tol, NULL, out, NULL, NULL, 0, &e);
    if (st != GD_OK)
        print_error("exact failed: %s\n", e.text);
    assert_int_equal(st, GD_OK);
}

/* ---------------------------------------------- independent RK4 reference */

static void rk4_rhs(const gd_model_t *m, const gd_gait_t *g, size_t seg, double s, const double y[3],
                    double dy[3])
{
    double ph[3][2];
    gd_gait_eval(g, seg, s, 1, ph);
    gd_conn_t c;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_connection_eval(m, NULL, ph[0], 0, &c, &e), GD_OK);
    double xi[3];
    for (int r = 0; r < 3; r++)
        xi[r] = c.A[GD_D0][r][0] * ph[1][0] + c.A[GD_D0][r][1] * ph[1][1];
    dy[0] = cos(y[2]) * xi[0] - sin(y[2]) * xi[1];
    dy[1] = sin(y[2]) * xi[0] + cos(y[2]) * xi[1];
    dy[2] = xi[2];
}

/* RK4 from s = 0 to s_end (segment by segment) */
static void rk4_to(const gd_model_t *m, const gd_gait_t *g, int steps_per_seg, double s_end,
                   double y[3])
{
    y[0] = y[1] = y[2] = 0;
    for (size_t seg = 0; seg < g->nseg; seg++) {
        double s0, s1;
        gd_gait_segment_range(g, seg, &s0, &s1);
        if (s0 >= s_end)
            break;
        s1 = fmin(s1, s_end);
        double h = (s1 - s0) / steps_per_seg;
        for (int k = 0; k < steps_per_seg; k++) {
            double s = s0 + k * h, k1[3], k2[3], k3[3], k4[3], t[3];
            rk4_rhs(m, g, seg, s, y, k1);
            for (int i = 0; i < 3; i++) t[i] = y[i] + 0.5 * h * k1[i];
            rk4_rhs(m, g, seg, s + 0.5 * h, t, k2);
            for (int i = 0; i < 3; i++) t[i] = y[i] + 0.5 * h * k2[i];
            rk4_rhs(m, g, seg, s + 0.5 * h, t, k3);
            for (int i = 0; i < 3; i++) t[i] = y[i] + h * k3[i];
            rk4_rhs(m, g, seg, s + h, t, k4);
            for (int i = 0; i < 3; i++)
                y[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        }
    }
}

static void rk4(const gd_model_t *m, const gd_gait_t *g, int steps_per_seg, double y[3])
{
    rk4_to(m, g, steps_per_seg, 1.0, y);
}

static void check_against_rk4(const gd_model_t *m, const gd_gait_t *g, int n)
{
    double a[3], b[3], cv[3];
    rk4(m, g, n, a);
    rk4(m, g, 2 * n, b);
    double rk_err = 0;
    for (int i = 0; i < 3; i++)
        rk_err = fmax(rk_err, fabs(a[i] - b[i]) / 15);
    assert_true(rk_err < 1e-11);              /* the reference is good enough */
    exact(m, NULL, g, NULL, cv);              /* default tolerances */
    td_assert_pose_near(cv, b, 1e-9 * (1 + td_pose_norm(b)));
    assert_true(td_pose_norm(b) > 1e-3);             /* and it is not trivially zero */
}

static void test_against_rk4(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double c0[2] = {0, 0}, c1[2] = {0.4, -0.3}, r[2] = {0.9, 0.4};
    assert_int_equal(gd_gait_circle(&g, 1.0, c0, M_PI / 4, GD_DIR_CCW, &e), GD_OK);
    check_against_rk4(&purcell, &g, 2000);
    check_against_rk4(&fluid, &g, 2000);
    gd_gait_free(&g);
    assert_int_equal(gd_gait_ellipse(&g, r, 0.6, c1, 0.3, GD_DIR_CW, &e), GD_OK);
    check_against_rk4(&purcell, &g, 2000);
    gd_gait_free(&g);
    assert_int_equal(gd_gait_square(&g, 0.8, c1, GD_DIR_CCW, &e), GD_OK);
    check_against_rk4(&fluid, &g, 500);
    gd_gait_free(&g);
}

static void test_tolerance_convergence(void **state)
{
    (void)state;
    const double amps[] = {0.25, 1.0, 2.5};
    for (int k = 0; k < 3; k++) {
        gd_gait_t g;
        gd_error_t e;
        gd_error_init(&e);
        double c[2] = {0.2, 0.1};
        for (int fam = 0; fam < 2; fam++) {
            if (fam == 0)
                assert_int_equal(gd_gait_circle(&g, amps[k], c, 1.0, GD_DIR_CCW, &e), GD_OK);
            else
                assert_int_equal(gd_gait_square(&g, amps[k], c, GD_DIR_CCW, &e), GD_OK);
            for (int mi = 0; mi < 2; mi++) {
                const gd_model_t *m = mi ? &fluid : &purcell;
                double d[3], t[3];
                exact(m, NULL, &g, NULL, d);
                exact(m, NULL, &g, &tight, t);
                td_assert_pose_near(d, t, 1e-9 * (1 + td_pose_norm(t)));
            }
            gd_gait_free(&g);
        }
    }
}

/* Fourier coefficients (by a 64-point DFT) of the circle traversed with
 * s -> sigma(s) = s + eps sin(2 pi s) / (2 pi): the components are
 * sums of Bessel functions J_k(eps), below 1e-16 beyond k = 12 for
 * eps = 0.3, so 24 harmonics reproduce the curve to rounding. */
static void reparametrised_circle(double r, const double c[2], double phase, double eps,
                                  gd_fourier_series_t out[2])
{
    enum { M = 64, K = 24 };
    memset(out, 0, 2 * sizeof *out);
    for (int d = 0; d < 2; d++) {
        out[d].n = K;
        for (int j = 0; j < M; j++) {
            double s = (double)j / M, sig = s + eps * sin(TWO_PI * s) / TWO_PI;
            double t = TWO_PI * sig + phase;
            double v = c[d] + r * (d == 0 ? cos(t) : sin(t));
            out[d].a0 += v / M;
            for (int k = 1; k <= K; k++) {
                out[d].cos_k[k - 1] += 2 * v * cos(TWO_PI * k * s) / M;
                out[d].sin_k[k - 1] += 2 * v * sin(TWO_PI * k * s) / M;
            }
        }
    }
}

static void test_many_segments(void **state)
{
    (void)state;
    /* restarts add local errors: a 2000-side polyline (and its spline) of a
     * smooth loop still meets 1e-9 (1 + |g|) at the default tolerances
     * (each side gets tolerances / sqrt(nseg); without that the 4000-side
     * version measured 6e-9) */
    enum { N = 2000 };
    static double pts[N][2];
    for (int i = 0; i < N; i++) {
        double t = 2 * M_PI * i / N, r = 1.5 + 0.3 * sin(3 * t);
        pts[i][0] = r * cos(t + M_PI / 4);
        pts[i][1] = 0.3 + r * sin(t + M_PI / 4);
    }
    for (int interp = 0; interp < 2; interp++) {
        gd_gait_t g;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_gait_polyline(&g, (const double (*)[2])pts, N, (gd_interp_t)interp, &e), GD_OK);
        double d[3], t[3];
        exact(&purcell, NULL, &g, NULL, d);
        exact(&purcell, NULL, &g, &tight, t);
        td_assert_pose_near(d, t, 1e-9 * (1 + td_pose_norm(t)));
        gd_gait_free(&g);
    }
}

static void test_reparametrisation_invariance(void **state)
{
    (void)state;
    double c[2] = {0.3, -0.2};
    gd_fourier_series_t fs[2];
    reparametrised_circle(0.9, c, 0.5, 0.3, fs);
    gd_gait_t circ, slow;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_circle(&circ, 0.9, c, 0.5, GD_DIR_CCW, &e), GD_OK);
    assert_int_equal(gd_gait_fourier(&slow, &fs[0], &fs[1], &e), GD_OK);
    /* the speeds really differ: |phi'| at s = 0 is (1 + eps) 2 pi r */
    double a[3][2], b[3][2];
    gd_gait_eval(&circ, 0, 0, 1, a);
    gd_gait_eval(&slow, 0, 0, 1, b);
    assert_true(fabs(hypot(b[1][0], b[1][1]) / hypot(a[1][0], a[1][1]) - 1.3) < 1e-9);
    assert_true(fabs(b[0][0] - a[0][0]) < 1e-14 && fabs(b[0][1] - a[0][1]) < 1e-14);
    for (int mi = 0; mi < 2; mi++) {
        const gd_model_t *m = mi ? &fluid : &purcell;
        double x[3], y[3];
        exact(m, NULL, &circ, &tight, x);
        exact(m, NULL, &slow, &tight, y);
        td_assert_pose_near(x, y, 1e-10);
        assert_true(td_pose_norm(x) > 1e-3);
    }
    gd_gait_free(&circ);
    gd_gait_free(&slow);
}

static void test_reversal_is_inverse(void **state)
{
    (void)state;
    gd_gait_t f, r;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0.5, 0.2};
    for (int mi = 0; mi < 2; mi++) {
        const gd_model_t *m = mi ? &fluid : &purcell;
        double gf[3], gr[3], inv[3];
        assert_int_equal(gd_gait_circle(&f, 0.8, c, 0.3, GD_DIR_CCW, &e), GD_OK);
        assert_int_equal(gd_gait_circle(&r, 0.8, c, 0.3, GD_DIR_CW, &e), GD_OK);
        exact(m, NULL, &f, NULL, gf);
        exact(m, NULL, &r, NULL, gr);
        gd_disp_se2_inverse(gf, inv);
        td_assert_pose_near(gr, inv, 1e-9 * (1 + td_pose_norm(gf)));
        assert_true(fabs(gf[1]) > 1e-4);     /* off-centre: a real SE(2) inverse */
        gd_gait_free(&f);
        gd_gait_free(&r);
    }
    /* a spline polyline and its vertices in reverse order from the same start */
    const double pts[5][2] = {{0.2, 0.1}, {1.0, 0.4}, {0.6, 1.1}, {-0.5, 0.7}, {-0.3, -0.4}};
    const double rev[5][2] = {{0.2, 0.1}, {-0.3, -0.4}, {-0.5, 0.7}, {0.6, 1.1}, {1.0, 0.4}};
    assert_int_equal(gd_gait_polyline(&f, pts, 5, GD_INTERP_SPLINE, &e), GD_OK);
    assert_int_equal(gd_gait_polyline(&r, rev, 5, GD_INTERP_SPLINE, &e), GD_OK);
    double gf[3], gr[3], inv[3];
    exact(&purcell, NULL, &f, NULL, gf);
    exact(&purcell, NULL, &r, NULL, gr);
    gd_disp_se2_inverse(gf, inv);
    td_assert_pose_near(gr, inv, 1e-9 * (1 + td_pose_norm(gf)));
    gd_gait_free(&f);
    gd_gait_free(&r);
}

static void test_degenerate_back_and_forth(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    /* out along a segment and straight back: encloses no area */
    const double pts[3][2] = {{-0.4, -0.2}, {0.3, 0.5}, {0.9, 1.1}};
    assert_int_equal(gd_gait_polyline(&g, pts, 3, GD_INTERP_LINEAR, &e), GD_OK);
    double x[3], b[3], cb[3];
    exact(&purcell, NULL, &g, NULL, x);
    assert_true(td_pose_norm(x) < 1e-10);
    assert_int_equal(gd_displacement_bvi(&purcell, NULL, &g, NULL, NULL, b, &e), GD_OK);
    assert_true(td_pose_norm(b) < 1e-12);
    assert_int_equal(gd_displacement_cbvi(&purcell, NULL, &g, NULL, NULL, NULL, cb, &e), GD_OK);
    assert_true(td_pose_norm(cb) < 1e-12);
    gd_gait_free(&g);
    /* a smooth version: phi = (0.5, 0.3) sin(2 pi s) + offset */
    gd_fourier_series_t f1 = {.a0 = 0.2, .n = 1, .sin_k = {0.5}}, f2 = {.a0 = -0.1, .n = 1, .sin_k = {0.3}};
    assert_int_equal(gd_gait_fourier(&g, &f1, &f2, &e), GD_OK);
    exact(&fluid, &com, &g, NULL, x);
    assert_true(td_pose_norm(x) < 1e-10);
    gd_gait_free(&g);
}

static void check_conjugation(const gd_model_t *m, const gd_gait_t *g)
{
    double gm[3], gc[3], phi0[2], conj[3], tmp[3], binv[3];
    gd_error_t e;
    gd_error_init(&e);
    exact(m, NULL, g, NULL, gm);
    exact(m, &com, g, NULL, gc);
    gd_gait_start(g, phi0);
    gd_beta_t beta;
    assert_int_equal(gd_frame_beta(m, &com, phi0, 0, &beta, &e), GD_OK);
    gd_disp_se2_inverse(beta.b[GD_D0], binv);
    gd_disp_se2_compose(binv, gm, tmp);
    gd_disp_se2_compose(tmp, beta.b[GD_D0], conj);
    td_assert_pose_near(gc, conj, 1e-9 * (1 + td_pose_norm(gm)));
    /* the frames genuinely disagree here */
    assert_true(fabs(gc[0] - gm[0]) + fabs(gc[1] - gm[1]) > 1e-5);
}

static void test_frame_conjugation(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0.6, -0.4};
    const double pts[4][2] = {{0.9, 0.1}, {0.2, 1.0}, {-0.7, 0.3}, {0.1, -0.8}};
    for (int mi = 0; mi < 2; mi++) {
        const gd_model_t *m = mi ? &fluid : &purcell;
        assert_int_equal(gd_gait_circle(&g, 0.7, c, 2.0, GD_DIR_CCW, &e), GD_OK);
        check_conjugation(m, &g);
        gd_gait_free(&g);
        assert_int_equal(gd_gait_square(&g, 0.6, c, GD_DIR_CW, &e), GD_OK);
        check_conjugation(m, &g);
        gd_gait_free(&g);
        assert_int_equal(gd_gait_polyline(&g, pts, 4, GD_INTERP_SPLINE, &e), GD_OK);
        check_conjugation(m, &g);
        gd_gait_free(&g);
    }
}

static void test_square_is_its_polyline(void **state)
{
    (void)state;
    gd_gait_t sq, pl;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0.1, 0.3};
    const double pts[4][2] = {{0.9, 1.1}, {-0.7, 1.1}, {-0.7, -0.5}, {0.9, -0.5}};
    assert_int_equal(gd_gait_square(&sq, 0.8, c, GD_DIR_CCW, &e), GD_OK);
    assert_int_equal(gd_gait_polyline(&pl, pts, 4, GD_INTERP_LINEAR, &e), GD_OK);
    double a[3], b[3];
    exact(&purcell, NULL, &sq, NULL, a);
    exact(&purcell, NULL, &pl, NULL, b);
    td_assert_pose_near(a, b, 1e-11);
    gd_gait_free(&sq);
    gd_gait_free(&pl);
}

static void test_theta_is_bvi_theta(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double r[2] = {1.2, 0.5}, c[2] = {0.4, 0.6};
    assert_int_equal(gd_gait_ellipse(&g, r, 0.4, c, 0, GD_DIR_CCW, &e), GD_OK);
    for (int fi = 0; fi < 2; fi++) {
        double x[3], b[3];
        exact(&fluid, fi ? &com : NULL, &g, NULL, x);
        assert_int_equal(gd_displacement_bvi(&fluid, fi ? &com : NULL, &g, NULL, NULL, b, &e), GD_OK);
        assert_true(fabs(x[2] - b[2]) < 1e-9 * (1 + fabs(x[2])));
        assert_true(fabs(x[2]) > 1e-3);
    }
    gd_gait_free(&g);
}

static void test_samples(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0, 0};
    assert_int_equal(gd_gait_square(&g, 0.7, c, GD_DIR_CCW, &e), GD_OK);
    gd_disp_sample_t smp[9];
    double x[3], y[3];
    gd_disp_stats_t st;
    assert_int_equal(gd_displacement_exact(&purcell, NULL, &g, NULL, NULL, x, &st, smp, 9, &e), GD_OK);
    exact(&purcell, NULL, &g, NULL, y);
    /* sampling does not change the answer (same step sequence) */
    assert_true(x[0] == y[0] && x[1] == y[1] && x[2] == y[2]);
    assert_true(st.steps > 0 && st.rhs_evals >= st.steps);
    assert_true(td_pose_norm(smp[0].g) == 0 && smp[0].s == 0);
    td_assert_pose_near(smp[8].g, x, 1e-12);
    /* the interpolated samples agree with RK4 run to the same s
     * (0.25: the end of the first side, a restart point; 0.375: mid side);
     * RK4 with 1000 steps per side has error ~1e-13 here */
    double ref[3];
    rk4_to(&purcell, &g, 1000, 0.25, ref);
    td_assert_pose_near(smp[2].g, ref, 1e-9);
    rk4_to(&purcell, &g, 1000, 0.375, ref);
    td_assert_pose_near(smp[3].g, ref, 1e-9);
    for (int i = 0; i < 9; i++) {
        double d[3][2];
        assert_true(fabs(smp[i].s - i / 8.0) < 1e-15);
        gd_gait_eval(&g, (size_t)-1, smp[i].s, 0, d);
        assert_true(fabs(d[0][0] - smp[i].phi[0]) < 1e-14 && fabs(d[0][1] - smp[i].phi[1]) < 1e-14);
    }
    assert_true(td_pose_norm(smp[4].g) > 1e-4);      /* mid-cycle pose is a real motion */
    gd_gait_free(&g);
}

static void test_limits(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0, 0}, x[3];
    assert_int_equal(gd_gait_circle(&g, 1, c, 0, GD_DIR_CCW, &e), GD_OK);
    gd_budget_t past_b = gd_budget_deadline(gd_clock_now() - 1), *past = &past_b;
    assert_int_equal(gd_displacement_exact(&purcell, NULL, &g, NULL, past, x, NULL, NULL, 0, &e), GD_ELIMIT);
    gd_error_init(&e);
    assert_int_equal(gd_displacement_cbvi(&purcell, NULL, &g, NULL, past, NULL, x, &e), GD_ELIMIT);
    gd_error_init(&e);
    gd_disp_tol_t few = {1e-11, 1e-12, 5};
    assert_int_equal(gd_displacement_exact(&purcell, NULL, &g, &few, NULL, x, NULL, NULL, 0, &e), GD_ELIMIT);
    gd_error_init(&e);
    gd_disp_sample_t one[1];
    assert_int_equal(gd_displacement_exact(&purcell, NULL, &g, NULL, NULL, x, NULL, one, 1, &e), GD_EINVAL);
    gd_gait_free(&g);
    gd_gait_t raw;
    memset(&raw, 0, sizeof raw);
    gd_error_init(&e);
    assert_int_equal(gd_displacement_exact(&purcell, NULL, &raw, NULL, NULL, x, NULL, NULL, 0, &e), GD_EINVAL);
    /* tolerances below the floors are raised to them */
    gd_disp_tol_t in = {1e-20, 0, 0}, out;
    gd_disp_tol_effective(&in, &out);
    assert_true(out.rtol == GD_DISP_RTOL_FLOOR && out.atol == GD_DISP_ATOL_DEFAULT);
}

/* Guards the step budget when samples are asked for: the samples are read
 * from the dense output one CVODE step per call, and CVODE's own limit
 * counts steps per call, so before the fix max_steps was never met with
 * samples (a circle needing 234 steps finished with a budget of 5, 117 or
 * 233; without samples the same request is GD_ELIMIT).  Sampling must not
 * change the outcome at any budget: for every budget around the number of
 * steps S the run takes (S from the run itself, on one segment, on the
 * quarter of a square and on a 5-vertex spline loop), both give the same
 * status, and when they succeed the same g to the bit. */
static void test_step_budget_with_samples(void **state)
{
    (void)state;
    gd_gait_t gaits[3];
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0, 0};
    const double pts[5][2] = {{0, 0}, {1, 0.2}, {1.1, 1}, {0.2, 1.3}, {-0.5, 0.4}};
    assert_int_equal(gd_gait_circle(&gaits[0], 1, c, 0, GD_DIR_CCW, &e), GD_OK);
    assert_int_equal(gd_gait_square(&gaits[1], 1, c, GD_DIR_CW, &e), GD_OK);
    assert_int_equal(gd_gait_polyline(&gaits[2], pts, 5, GD_INTERP_SPLINE, &e), GD_OK);
    for (int q = 0; q < 3; q++) {
        gd_disp_stats_t st;
        gd_disp_sample_t smp[37];
        double x[3], y[3];
        assert_int_equal(gd_displacement_exact(&purcell, NULL, &gaits[q], NULL, NULL, x, &st, NULL, 0,
                                               &e), GD_OK);
        long S = st.steps;
        assert_true(S > 10);
        const long budgets[] = {5, S / 2, S - 1, S, S + 1};
        for (size_t b = 0; b < sizeof budgets / sizeof budgets[0]; b++) {
            gd_disp_tol_t tol;
            gd_disp_tol_default(&tol);
            tol.max_steps = budgets[b];
            gd_error_init(&e);
            gd_status_t plain = gd_displacement_exact(&purcell, NULL, &gaits[q], &tol, NULL, x, NULL,
                                                      NULL, 0, &e);
            gd_error_init(&e);
            gd_status_t sampled = gd_displacement_exact(&purcell, NULL, &gaits[q], &tol, NULL, y,
                                                        NULL, smp, 37, &e);
            assert_int_equal(plain, budgets[b] < S ? GD_ELIMIT : GD_OK);
            assert_int_equal(sampled, plain);
            if (plain == GD_OK)
                assert_true(x[0] == y[0] && x[1] == y[1] && x[2] == y[2]);
        }
        gd_gait_free(&gaits[q]);
    }
}

static void test_amplitude_derivative(void **state)
{
    (void)state;
    /* dg/da by the variational equation against a central difference of the
     * exact result (h = 1e-4: truncation h^2 |g'''| / 6 ~ 1e-9, noise from
     * the 1e-13 tolerance 1e-13 / h = 1e-9) */
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0.2, -0.1};
    for (int fam = 0; fam < 2; fam++) {
        gd_gait_t g, gp, gm;
        double a = 1.3, h = 1e-4;
        if (fam == 0) {
            assert_int_equal(gd_gait_circle(&g, a, c, 0.7, GD_DIR_CCW, &e), GD_OK);
            assert_int_equal(gd_gait_circle(&gp, a + h, c, 0.7, GD_DIR_CCW, &e), GD_OK);
            assert_int_equal(gd_gait_circle(&gm, a - h, c, 0.7, GD_DIR_CCW, &e), GD_OK);
        } else {
            assert_int_equal(gd_gait_square(&g, a, c, GD_DIR_CW, &e), GD_OK);
            assert_int_equal(gd_gait_square(&gp, a + h, c, GD_DIR_CW, &e), GD_OK);
            assert_int_equal(gd_gait_square(&gm, a - h, c, GD_DIR_CW, &e), GD_OK);
        }
        double x[3], dx[3], xp[3], xm[3], x0[3];
        assert_int_equal(gd_displacement_exact_da(&purcell, &com, &g, &tight, NULL, x, dx, NULL, &e), GD_OK);
        exact(&purcell, &com, &g, &tight, x0);
        exact(&purcell, &com, &gp, &tight, xp);
        exact(&purcell, &com, &gm, &tight, xm);
        td_assert_pose_near(x, x0, 1e-11);
        for (int i = 0; i < 3; i++)
            assert_true(fabs((xp[i] - xm[i]) / (2 * h) - dx[i]) < 1e-7 * (1 + fabs(dx[i])));
        assert_true(td_pose_norm(dx) > 1e-2);
        gd_gait_free(&g);
        gd_gait_free(&gp);
        gd_gait_free(&gm);
    }
    gd_gait_t el;
    double r[2] = {1, 0.5}, x[3], dx[3];
    assert_int_equal(gd_gait_ellipse(&el, r, 0, c, 0, GD_DIR_CCW, &e), GD_OK);
    assert_int_equal(gd_displacement_exact_da(&purcell, NULL, &el, NULL, NULL, x, dx, NULL, &e), GD_EINVAL);
    gd_gait_free(&el);
}

/* ------------------------------------------------ the quarter assembly */

static void connection(const gd_model_t *m, double p1, double p2, double A[3][2])
{
    gd_conn_t c;
    gd_error_t e;
    gd_error_init(&e);
    double phi[2] = {p1, p2};
    assert_int_equal(gd_connection_eval(m, NULL, phi, 0, &c, &e), GD_OK);
    memcpy(A, c.A[GD_D0], sizeof c.A[GD_D0]);
}

static void test_quarter_symmetries(void **state)
{
    (void)state;
    /* The premise of the assembly (core/displacement.c): for equal rear and
     * front links, A(S1 phi) S1 = diag(-1, -1, 1) A(phi), S1 phi =
     * (-phi2, -phi1) (front-back relabelling), and A(-phi) (-1) =
     * diag(1, -1, -1) A(phi) (the mirror), checked on a grid of shapes for
     * both models; with unequal outer links the first fails. */
    const gd_model_t wide = {.desc = &gd_model_purcell, .links = {2, 1, 2},
                             .params = {1, 3}};
    const gd_model_t lopsided = {.desc = &gd_model_purcell, .links = {1, 1, 0.7},
                                 .params = {1, 2}};
    const gd_model_t *ms[3] = {&purcell, &fluid, &wide};
    const double C[3] = {-1, -1, 1}, X[3] = {1, -1, -1};
    for (int mi = 0; mi < 3; mi++)
        for (int i = -3; i <= 3; i++)
            for (int j = -3; j <= 3; j++) {
                double p1 = 0.7 * i + 0.05, p2 = 0.6 * j - 0.03, A[3][2], As[3][2], Am[3][2];
                connection(ms[mi], p1, p2, A);
                connection(ms[mi], -p2, -p1, As);
                connection(ms[mi], -p1, -p2, Am);
                for (int r = 0; r < 3; r++) {
                    double scale = 1 + fabs(A[r][0]) + fabs(A[r][1]);
                    /* (A S1)[r] = (-A[r][1], -A[r][0]) */
                    assert_true(fabs(-As[r][1] - C[r] * A[r][0]) < 1e-12 * scale);
                    assert_true(fabs(-As[r][0] - C[r] * A[r][1]) < 1e-12 * scale);
                    assert_true(fabs(-Am[r][0] - X[r] * A[r][0]) < 1e-12 * scale);
                    assert_true(fabs(-Am[r][1] - X[r] * A[r][1]) < 1e-12 * scale);
                }
            }
    double A[3][2], As[3][2];
    connection(&lopsided, 0.8, 0.3, A);
    connection(&lopsided, -0.3, -0.8, As);
    assert_true(fabs(-As[0][1] + A[0][0]) > 1e-3);
}

static void test_quarter_applies(void **state)
{
    (void)state;
    const gd_model_t lopsided = {.desc = &gd_model_purcell, .links = {1, 1, 0.7},
                                 .params = {1, 2}};
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double c0[2] = {0, 0}, c1[2] = {0.1, 0.1}, r[2] = {1, 1};
    const gd_frame_t middle = {.kind = GD_FRAME_MIDDLE, .name = "middle"};
    assert_int_equal(gd_gait_circle(&g, 1.2, c0, M_PI / 4, GD_DIR_CW, &e), GD_OK);
    assert_true(gd_displacement_uses_quarter(&purcell, NULL, &g));
    assert_true(gd_displacement_uses_quarter(&fluid, &middle, &g));
    assert_false(gd_displacement_uses_quarter(&purcell, &com, &g));
    assert_false(gd_displacement_uses_quarter(&lopsided, NULL, &g));
    gd_gait_free(&g);
    assert_int_equal(gd_gait_circle(&g, 1.2, c0, 5 * M_PI / 4, GD_DIR_CCW, &e), GD_OK);
    assert_true(gd_displacement_uses_quarter(&purcell, NULL, &g));
    gd_gait_free(&g);
    assert_int_equal(gd_gait_circle(&g, 1.2, c0, 3 * M_PI / 4, GD_DIR_CCW, &e), GD_OK);
    assert_false(gd_displacement_uses_quarter(&purcell, NULL, &g));  /* anti-diagonal start */
    gd_gait_free(&g);
    assert_int_equal(gd_gait_circle(&g, 1.2, c1, M_PI / 4, GD_DIR_CCW, &e), GD_OK);
    assert_false(gd_displacement_uses_quarter(&purcell, NULL, &g));
    gd_gait_free(&g);
    assert_int_equal(gd_gait_square(&g, 0.9, c0, GD_DIR_CW, &e), GD_OK);
    assert_true(gd_displacement_uses_quarter(&purcell, NULL, &g));
    gd_gait_free(&g);
    assert_int_equal(gd_gait_ellipse(&g, r, 0, c0, M_PI / 4, GD_DIR_CCW, &e), GD_OK);
    assert_false(gd_displacement_uses_quarter(&purcell, NULL, &g));
    gd_gait_free(&g);
    /* where it does not apply the answer is the full integration, and it
     * is not a pure x translation (so the link check is needed) */
    assert_int_equal(gd_gait_circle(&g, 1.2, c0, M_PI / 4, GD_DIR_CCW, &e), GD_OK);
    double x[3], f[3];
    exact(&lopsided, NULL, &g, NULL, x);
    assert_int_equal(gd_displacement_exact_full(&lopsided, NULL, &g, NULL, NULL, f, NULL, &e), GD_OK);
    assert_true(x[0] == f[0] && x[1] == f[1] && x[2] == f[2]);
    assert_true(fabs(x[1]) + fabs(x[2]) > 1e-4);
    gd_gait_free(&g);
}

static void test_quarter_against_full(void **state)
{
    (void)state;
    /* The assembled cycle against the full integration of the same curve at
     * (1e-13, 1e-15).  Study (60 amplitudes 0.05 ... 5, circles and squares,
     * both directions, Purcell (1,1,1), perfect fluid (1/3,1,1/3), Purcell
     * (2,1,2)): the assembly at the default tolerances was within
     * 2.2e-10 (1 + |g|) of it (the full integration at the defaults:
     * 2.5e-10), and at the tight tolerances within 4e-12, i.e. the assembly
     * itself is exact up to integration error.  Asserted: the contract
     * 1e-9 (1 + |g|), and 3e-11 (1 + |g|) at the tight tolerances. */
    const gd_model_t wide = {.desc = &gd_model_purcell, .links = {2, 1, 2},
                             .params = {1, 3}};
    const gd_model_t *ms[3] = {&purcell, &fluid, &wide};
    const double amps[] = {0.05, 0.4, 1.3, 2.5, 3.6, 5.0};
    double c[2] = {0, 0};
    gd_error_t e;
    gd_error_init(&e);
    for (int mi = 0; mi < 3; mi++)
        for (int fam = 0; fam < 2; fam++)
            for (int dir = 0; dir < 2; dir++)
                for (int k = 0; k < 6; k++) {
                    gd_gait_t g;
                    gd_direction_t d = dir ? GD_DIR_CW : GD_DIR_CCW;
                    if (fam == 0)
                        assert_int_equal(gd_gait_circle(&g, amps[k], c, M_PI / 4, d, &e), GD_OK);
                    else
                        assert_int_equal(gd_gait_square(&g, amps[k], c, d, &e), GD_OK);
                    assert_true(gd_displacement_uses_quarter(ms[mi], NULL, &g));
                    double q[3], qt[3], ft[3];
                    gd_disp_stats_t sq, sf;
                    assert_int_equal(gd_displacement_exact(ms[mi], NULL, &g, NULL, NULL, q, &sq, NULL, 0, &e), GD_OK);
                    exact(ms[mi], NULL, &g, &tight, qt);
                    assert_int_equal(gd_displacement_exact_full(ms[mi], NULL, &g, &tight, NULL, ft, &sf, &e), GD_OK);
                    td_assert_pose_near(q, ft, 1e-9 * (1 + td_pose_norm(ft)));
                    td_assert_pose_near(qt, ft, 3e-11 * (1 + td_pose_norm(ft)));
                    assert_true(q[1] == 0 && q[2] == 0);
                    assert_true(fabs(ft[0]) > 1e-4);   /* a real motion */
                    gd_gait_free(&g);
                }
}

static void test_quarter_samples_and_derivative(void **state)
{
    (void)state;
    /* Samples of an assembled circle cycle land on every quarter; each
     * against the independent RK4 of the full curve to that s (4000 steps,
     * its Richardson estimate asserted below 1e-11).  And the assembled dx/da
     * against a central difference of the full integration (h = 1e-4, as
     * in test_amplitude_derivative). */
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0, 0};
    assert_int_equal(gd_gait_circle(&g, 1.7, c, M_PI / 4, GD_DIR_CW, &e), GD_OK);
    assert_true(gd_displacement_uses_quarter(&purcell, NULL, &g));
    gd_disp_sample_t smp[13];
    double x[3], y[3];
    assert_int_equal(gd_displacement_exact(&purcell, NULL, &g, NULL, NULL, x, NULL, smp, 13, &e), GD_OK);
    exact(&purcell, NULL, &g, NULL, y);
    assert_true(x[0] == y[0] && x[1] == y[1] && x[2] == y[2]);
    for (int i = 0; i < 13; i++) {
        double ref[3];
        assert_true(fabs(smp[i].s - i / 12.0) < 1e-15);
        rk4_to(&purcell, &g, 4000, smp[i].s, ref);
        td_assert_pose_near(smp[i].g, ref, 1e-9 * (1 + td_pose_norm(ref)));
    }
    assert_true(td_pose_norm(smp[5].g) > 1e-2 && td_pose_norm(smp[9].g) > 1e-2);
    double r2[3], r4[3];
    rk4_to(&purcell, &g, 2000, 1.0, r2);
    rk4_to(&purcell, &g, 4000, 1.0, r4);
    for (int i = 0; i < 3; i++)
        assert_true(fabs(r2[i] - r4[i]) / 15 < 1e-11);
    gd_gait_free(&g);
    for (int fam = 0; fam < 2; fam++) {
        gd_gait_t gp, gm;
        double a = 1.3, h = 1e-4, dx[3], xp[3], xm[3];
        if (fam == 0) {
            assert_int_equal(gd_gait_circle(&g, a, c, M_PI / 4, GD_DIR_CCW, &e), GD_OK);
            assert_int_equal(gd_gait_circle(&gp, a + h, c, M_PI / 4, GD_DIR_CCW, &e), GD_OK);
            assert_int_equal(gd_gait_circle(&gm, a - h, c, M_PI / 4, GD_DIR_CCW, &e), GD_OK);
        } else {
            assert_int_equal(gd_gait_square(&g, a, c, GD_DIR_CW, &e), GD_OK);
            assert_int_equal(gd_gait_square(&gp, a + h, c, GD_DIR_CW, &e), GD_OK);
            assert_int_equal(gd_gait_square(&gm, a - h, c, GD_DIR_CW, &e), GD_OK);
        }
        assert_int_equal(gd_displacement_exact_da(&fluid, NULL, &g, &tight, NULL, x, dx, NULL, &e), GD_OK);
        assert_int_equal(gd_displacement_exact_full(&fluid, NULL, &gp, &tight, NULL, xp, NULL, &e), GD_OK);
        assert_int_equal(gd_displacement_exact_full(&fluid, NULL, &gm, &tight, NULL, xm, NULL, &e), GD_OK);
        for (int i = 0; i < 3; i++)
            assert_true(fabs((xp[i] - xm[i]) / (2 * h) - dx[i]) < 1e-7 * (1 + fabs(dx[i])));
        assert_true(fabs(dx[0]) > 1e-3);
        gd_gait_free(&g);
        gd_gait_free(&gp);
        gd_gait_free(&gm);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_against_rk4),
        cmocka_unit_test(test_tolerance_convergence),
        cmocka_unit_test(test_many_segments),
        cmocka_unit_test(test_reparametrisation_invariance),
        cmocka_unit_test(test_reversal_is_inverse),
        cmocka_unit_test(test_degenerate_back_and_forth),
        cmocka_unit_test(test_frame_conjugation),
        cmocka_unit_test(test_square_is_its_polyline),
        cmocka_unit_test(test_theta_is_bvi_theta),
        cmocka_unit_test(test_samples),
        cmocka_unit_test(test_limits),
        cmocka_unit_test(test_step_budget_with_samples),
        cmocka_unit_test(test_amplitude_derivative),
        cmocka_unit_test(test_quarter_symmetries),
        cmocka_unit_test(test_quarter_applies),
        cmocka_unit_test(test_quarter_against_full),
        cmocka_unit_test(test_quarter_samples_and_derivative),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
