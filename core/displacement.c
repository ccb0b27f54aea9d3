/* displacement: net displacement of a gait cycle, exact (CVODE), BVI and
 * cBVI (paper eqs. EOM3link, line_int and surfint).
 *
 * exact: g' = g xi, xi = A(phi(s)) phi'(s) in SE(2) coordinates
 *   x' = cos(th) xi_x - sin(th) xi_y,  y' = sin(th) xi_x + cos(th) xi_y,
 *   th' = xi_th,
 * from the identity at s = 0 to s = 1, Adams-Moulton with fixed-point
 * iteration (the problem is smooth and not stiff), restarted at every
 * segment boundary so corners are never integrated across.  Symmetric
 * swimmers and gaits integrate a quarter and assemble the cycle from it
 * (section "symmetric assembly" below).
 *
 * bvi: oint A dphi, globally adaptive Gauss-Kronrod (7/15) over the
 *   segments with QUADPACK's error estimate; refinement stops when the sum
 *   of the interval estimates is below max(atol, rtol |I|).
 *
 * cbvi: exp of I = iint w(phi) DA(phi) dphi1 dphi2, w the winding number,
 *   by Green's theorem on the potential P(phi1, phi2) = int_{r1}^{phi1}
 *   DA(t, phi2) dt (dP/dphi1 = DA):  I = oint P dphi2.  This holds for any
 *   closed piecewise smooth curve, so winding numbers (clockwise loops,
 *   figure eights) come out right with no inside test.  Both the outer line
 *   integral and the inner P are adaptive Gauss-Kronrod; the outer is asked
 *   for (atol/2, rtol/2) and the inner for atol / (4 (1 + V2)) and rtol/4,
 *   V2 = oint |dphi2|, so the total error is below about atol + rtol |I|. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "curvature.h"
#include "displacement.h"
#include "internal/cbvi_cells.h"
#include "internal/cbvi_fourier.h"
#include "internal/ode.h"
#include "internal/quadrature.h"
#include "internal/se2.h"
#include "minpert.h"

void gd_disp_tol_default(gd_disp_tol_t *tol)
{
    tol->rtol = GD_DISP_RTOL_DEFAULT;
    tol->atol = GD_DISP_ATOL_DEFAULT;
    tol->max_steps = GD_DISP_MAX_STEPS;
}

void gd_disp_tol_effective(const gd_disp_tol_t *in, gd_disp_tol_t *out)
{
    gd_disp_tol_t t;
    gd_disp_tol_default(&t);
    if (in) {
        if (isfinite(in->rtol) && in->rtol > 0) t.rtol = in->rtol;
        if (isfinite(in->atol) && in->atol > 0) t.atol = in->atol;
        if (in->max_steps > 0 && in->max_steps < GD_DISP_MAX_STEPS) t.max_steps = in->max_steps;
    }
    t.rtol = fmin(fmax(t.rtol, GD_DISP_RTOL_FLOOR), GD_DISP_RTOL_MAX);
    t.atol = fmin(fmax(t.atol, GD_DISP_ATOL_FLOOR), GD_DISP_ATOL_MAX);
    *out = t;
}

void gd_disp_se2_exp(const double twist[3], double g[3])
{
    gd_se2_t e = gd_se2_exp(twist);
    g[0] = e.x;
    g[1] = e.y;
    g[2] = e.theta;
}

void gd_disp_se2_compose(const double a[3], const double b[3], double out[3])
{
    gd_se2_t r = gd_se2_compose((gd_se2_t){a[0], a[1], a[2]}, (gd_se2_t){b[0], b[1], b[2]});
    out[0] = r.x;
    out[1] = r.y;
    out[2] = r.theta;
}

void gd_disp_se2_inverse(const double a[3], double out[3])
{
    gd_se2_t r = gd_se2_inverse((gd_se2_t){a[0], a[1], a[2]});
    out[0] = r.x;
    out[1] = r.y;
    out[2] = r.theta;
}

/* A deadline, cancellation or limit met inside a shared piece (the
 * quadrature, the integrator) names the method that was running, so a 504
 * or 422 says which of exact, BVI and cBVI ran out of time. */
static gd_status_t name_method(gd_status_t st, const char *method, gd_error_t *err)
{
    /* a message already naming it ("cBVI: ...", "exact integration: ...")
     * starts with the method's first word */
    size_t tag = strcspn(method, " ");
    if ((st != GD_ELIMIT && st != GD_ECANCELLED) || !err ||
        (strncmp(err->text, method, tag) == 0 && (err->text[tag] == ' ' || err->text[tag] == ':')))
        return st;
    char text[GD_ERROR_TEXT_LEN], field[GD_ERROR_FIELD_LEN];
    snprintf(text, sizeof text, "%s", err->text);
    snprintf(field, sizeof field, "%s", err->field);
    gd_error_init(err);
    return gd_error_set(err, st, field, "%s: %s", method, text);
}

/* ------------------------------------------------------------------ exact */

typedef struct {
    const gd_model_t *model;
    const gd_frame_t *frame;
    const gd_gait_t *gait;
    size_t seg;
    int with_da;
    const gd_budget_t *budget;
    long conn_evals;
    gd_ode_guard_t guard;        /* the first failure seen inside the RHS */
} rhs_data_t;

static int reconstruction_rhs(double s, const double *y, double *yd, void *user)
{
    rhs_data_t *d = user;
    /* Once the connection failed (e.g. the gait left a grid frame's region)
     * every later call fails too: the guard stops at once rather than let
     * CVODE retry ever smaller steps against the edge (~10^5 evaluations). */
    if (gd_ode_guard_enter(&d->guard, d->budget, "exact integration") != 0)
        return -1;
    double ph[3][2];
    gd_gait_eval(d->gait, d->seg, s, 1, ph);
    gd_conn_t c;
    gd_status_t st = gd_connection_eval(d->model, d->frame, ph[0], d->with_da ? 1 : 0, &c,
                                        d->guard.err);
    d->conn_evals++;
    if (st != GD_OK)
        return gd_ode_guard_fail(&d->guard, st);
    double xi[3];
    for (int r = 0; r < 3; r++)
        xi[r] = c.A[GD_D0][r][0] * ph[1][0] + c.A[GD_D0][r][1] * ph[1][1];
    double ct = cos(y[2]), st_ = sin(y[2]);
    yd[0] = ct * xi[0] - st_ * xi[1];
    yd[1] = st_ * xi[0] + ct * xi[1];
    yd[2] = xi[2];
    if (d->with_da) {
        /* phi = c + a u(s): dphi/da = (phi - c)/a, dphi'/da = phi'/a */
        double a = d->gait->kind == GD_GAIT_SQUARE ? d->gait->half_width : d->gait->amplitude;
        double u[2] = {(ph[0][0] - d->gait->center[0]) / a, (ph[0][1] - d->gait->center[1]) / a};
        double xa[3];
        for (int r = 0; r < 3; r++) {
            double dA0 = c.A[GD_D1][r][0] * u[0] + c.A[GD_D2][r][0] * u[1];
            double dA1 = c.A[GD_D1][r][1] * u[0] + c.A[GD_D2][r][1] * u[1];
            xa[r] = dA0 * ph[1][0] + dA1 * ph[1][1] + xi[r] / a;
        }
        double qth = y[5];
        yd[3] = -st_ * qth * xi[0] + ct * xa[0] - ct * qth * xi[1] - st_ * xa[1];
        yd[4] = ct * qth * xi[0] + st_ * xa[0] - st_ * qth * xi[1] + ct * xa[1];
        yd[5] = xa[2];
    }
    return gd_ode_guard_finite(&d->guard, yd, d->with_da ? 6 : 3, "body velocity", ph[0]);
}

/* CVODE's safety factor in the fixed-point convergence test (default 0.1).
 * Measured over a 200-amplitude Purcell circle sweep: 0.3 needs 19% fewer
 * right-hand sides (38677 instead of 47553) for the same steps, and the
 * error against (1e-13, 1e-15) stayed at 2.2e-10 (1 + |g|) over circles
 * and squares 0.05 ... 5 of three models; 1 and above cost accuracy
 * (2.9e-10) for little more.  Maximum order 12 (the default; 8 and below
 * take more steps), CVODE's own initial step (1e-5 ... 1e-2 given took
 * more) and the fixed-point iteration limit (2 ... 5: no change) are
 * left as they are. */
#define NONLIN_CONV_COEF 0.3

/* The poses at the sample times ts[*next ..] that fall in the segment
 * [s0, s1] (`last`: the final one, which owns s1 too), read from the dense
 * output in one-step mode towards s1, so the step sequence and the answer
 * are exactly those of a run without samples. */
static gd_status_t sample_segment(gd_ode_t *ode, const rhs_data_t *d, double s0, double s1,
                                  int last, const double *ts, size_t nts, size_t *next,
                                  double (*ys)[3], gd_error_t *err)
{
    const double *yv = gd_ode_state(ode);
    gd_status_t st;
    while (*next < nts) {
        double tn = ts[*next];
        if (tn > s1 || (tn == s1 && !last))
            break;              /* a knot is read at the next segment's start */
        if (tn <= s0) {
            memcpy(ys[(*next)++], yv, 3 * sizeof *yv);
            continue;
        }
        double tcur = 0, t, y[6];
        if ((st = gd_ode_time(ode, &tcur, err)) != GD_OK)
            return st;
        if (tcur < tn) {
            if ((st = gd_ode_step(ode, s1, &t, NULL, err)) != GD_OK)
                return gd_ode_guard_resolve(&d->guard, st);
            continue;
        }
        if ((st = gd_ode_dense(ode, tn, y, err)) != GD_OK)
            return st;
        memcpy(ys[(*next)++], y, 3 * sizeof *y);
    }
    return GD_OK;
}

/* Integrate from the identity at s = 0 to s_end (1: the cycle; 1/4: the
 * quarter of the symmetric assembly below), segment by segment, restarting
 * at every segment boundary so corners are never integrated across; the
 * poses at the nts times ts (ascending, in [0, s_end]) go to ys.  One step
 * limit (tol.max_steps) covers the whole computation. */
static gd_status_t integrate(const gd_model_t *model, const gd_frame_t *frame,
                             const gd_gait_t *gait, const gd_disp_tol_t *tol_in,
                             const gd_budget_t *budget, int with_da, double s_end,
                             const double *ts, size_t nts, double (*ys)[3], double *yout,
                             gd_disp_stats_t *stats, gd_error_t *err)
{
    gd_disp_tol_t tol;
    gd_disp_tol_effective(tol_in, &tol);
    int n = with_da ? 6 : 3;
    rhs_data_t d = {model, frame, gait, 0, with_da, budget, 0, {0}};
    gd_ode_guard_init(&d.guard, err);
    size_t next = 0;

    /* Every restart adds its own local error, so a gait of many segments
     * asks each one for sqrt(nseg) times less (measured: 4000-segment
     * polylines kept the global error near 1e-10 instead of 6e-9); the
     * floors still apply. */
    double seg_scale = gait->nseg > 1 ? sqrt((double)gait->nseg) : 1.0;
    double rtol_seg = fmax(tol.rtol / seg_scale, GD_DISP_RTOL_FLOOR);
    double atol_seg = fmax(tol.atol / seg_scale, GD_DISP_ATOL_FLOOR);
    const double identity[6] = {0, 0, 0, 0, 0, 0};
    gd_ode_t *ode = NULL;
    gd_status_t st = gd_ode_new(&ode, n, reconstruction_rhs, &d, err);
    if (st == GD_OK)
        st = gd_ode_start(ode, 0.0, identity, err);
    if (st == GD_OK)
        st = gd_ode_set_tolerances(ode, rtol_seg, atol_seg, err);
    if (st == GD_OK)
        st = gd_ode_set_nonlin_conv_coef(ode, NONLIN_CONV_COEF, err);
    if (st != GD_OK)
        goto done;
    gd_ode_set_step_limit(ode, tol.max_steps);
    double *yv = gd_ode_state(ode);
    for (size_t seg = 0; seg < gait->nseg; seg++) {
        double s0, s1, t;
        gd_gait_segment_range(gait, seg, &s0, &s1);
        if (s0 >= s_end)
            break;
        int last = s1 >= s_end;
        s1 = fmin(s1, s_end);
        if ((st = gd_budget_check(budget, "exact integration", err)) != GD_OK)
            goto done;
        gd_budget_progress(budget, s0 / s_end, "exact");
        if (s1 <= s0)
            continue;
        d.seg = seg;
        if (gd_ode_steps_left(ode) == 0) {
            st = gd_error_set(err, GD_ELIMIT, NULL,
                              "integration step limit of %ld steps reached", tol.max_steps);
            goto done;
        }
        if ((seg > 0 && (st = gd_ode_start(ode, s0, yv, err)) != GD_OK) ||
            (st = gd_ode_set_stop_time(ode, s1, err)) != GD_OK ||
            (st = sample_segment(ode, &d, s0, s1, last, ts, nts, &next, ys, err)) != GD_OK)
            goto done;
        /* a failure of the right-hand side (the connection, the budget) is
         * reported as itself, not as the integrator's */
        if ((st = gd_ode_guard_resolve(&d.guard, gd_ode_advance(ode, s1, &t, NULL, err))) != GD_OK)
            goto done;
    }
    gd_budget_progress(budget, 1.0, "exact");
    for (; next < nts; next++)
        memcpy(ys[next], yv, 3 * sizeof *yv);
    for (int i = 0; i < n; i++) {
        if (!isfinite(yv[i])) {
            st = gd_error_set(err, GD_ENOCONV, NULL, "integration produced a non-finite value");
            goto done;
        }
        yout[i] = yv[i];
    }
done:
    if (stats) {
        stats->steps = ode ? gd_ode_num_steps(ode) : 0;
        stats->rhs_evals = ode ? gd_ode_num_rhs_evals(ode) : 0;
        stats->connection_evals = d.conn_evals;
    }
    gd_ode_free(ode);
    return st;
}

/* ------------------------------------------------- symmetric assembly
 *
 * A swimmer whose rear and front links are equal (same length; Purcell's
 * and the perfect-fluid links share every other property) looks the same
 * after relabelling front and back, and after a mirror.  In the middle
 * frame these act on shape and body velocity as (derived in
 * core/pmp_solve.c, checked in tests/test_displacement.c):
 *   S1 phi = (-phi2, -phi1):  A(S1 phi) S1 = diag(-1, -1, 1) A(phi)
 *   -phi:                     A(-phi) (-1) = diag(1, -1, -1) A(phi).
 * If A(L phi) L = M A(phi) and M is the derivative of a group automorphism
 * mu of SE(2), the image curve L gamma has body velocity M xi and net
 * displacement mu(G(gamma)); a reversed curve has G^-1.  Here
 *   mu_C (x, y, th) = (-x, -y, th)   (conjugation by the rotation by pi),
 *   mu_X (x, y, th) = (x, -y, -th)   (the mirror in the x axis).
 * A circle centred at the origin and started on the diagonal (phase
 * pi/4 mod pi), or the centred square started at its first corner, in
 * either direction, is four quarters: Q1 from the diagonal to the
 * anti-diagonal (s in [0, 1/4]); Q2(s) = S1 Q1(1/2 - s), Q2 = S1 Q1
 * reversed; Q3(s) = -Q1(s - 1/2) and Q4 = -Q2.  With g1 = G(Q1):
 *   G(Q2) = mu_C(g1)^-1,  G(Q1 Q2) = g1 mu_C(g1^-1) = (2 x1, 2 y1, 0) = H,
 *   G = H mu_X(H) = (4 x1, 0, 0),
 * and along the cycle g(s) = q(s) on Q1 (q the quarter's trajectory),
 * g1 mu_C(g1^-1 q(1/2 - s)) on Q2, H mu_X(g(s - 1/2)) on the second half.
 * So a quarter of the integration gives the cycle; its integration error
 * is that of x1 times 4, as the full cycle's is about the sum over its
 * quarters (measured in tests/test_displacement.c against the full
 * integration of the same curve). */

/* Whether the assembly provably holds for this computation.  Whether the
 * swimmer is its own front-back mirror image is the model's to say
 * (gd_model_desc_t.mirror_symmetric: equal outer links, and for a model
 * with per-link properties, equal ones). */
static int quarter_symmetric(const gd_model_t *model, const gd_frame_t *frame,
                             const gd_gait_t *gait)
{
    if (frame && frame->kind != GD_FRAME_MIDDLE)
        return 0;
    if (!gd_model_mirror_symmetric(model))
        return 0;
    if (gait->center[0] != 0 || gait->center[1] != 0)
        return 0;
    if (gait->kind == GD_GAIT_SQUARE)
        return 1;
    /* the start point on the diagonal to rounding (pi/4 itself is inexact) */
    return gait->kind == GD_GAIT_CIRCLE &&
           fabs(remainder(gait->phase - M_PI / 4, M_PI)) <= 1e-15;
}

static void mu_c(const double g[3], double out[3])
{
    out[0] = -g[0];
    out[1] = -g[1];
    out[2] = g[2];
}

static void mu_x(const double g[3], double out[3])
{
    out[0] = g[0];
    out[1] = -g[1];
    out[2] = -g[2];
}

/* Pose at s in [0, 1/2] from the quarter's trajectory: q_sigma is q(sigma),
 * sigma = s on Q1 and 1/2 - s on Q2 (on_q2). */
static void first_half_pose(const double g1[3], const double q_sigma[3], int on_q2, double out[3])
{
    if (!on_q2) {
        memcpy(out, q_sigma, 3 * sizeof *out);
        return;
    }
    double inv[3], t[3], m[3];
    gd_disp_se2_inverse(g1, inv);
    gd_disp_se2_compose(inv, q_sigma, t);
    mu_c(t, m);
    gd_disp_se2_compose(g1, m, out);
}

typedef struct {
    double sigma;
    size_t index;
} sample_map_t;

static int cmp_sample_map(const void *a, const void *b)
{
    double x = ((const sample_map_t *)a)->sigma, y = ((const sample_map_t *)b)->sigma;
    return (x > y) - (x < y);
}

/* The cycle (g, and dg/da after it when with_da) and its samples. */
static gd_status_t exact_cycle(const gd_model_t *model, const gd_frame_t *frame,
                               const gd_gait_t *gait, const gd_disp_tol_t *tol,
                               const gd_budget_t *budget,
                               int with_da, int allow_quarter, double *yout,
                               gd_disp_stats_t *stats, gd_disp_sample_t *samples, size_t nsamples,
                               gd_error_t *err)
{
    if (!gait || !gait->prepared)
        return gd_error_set(err, GD_EINVAL, "gait", "gait is not prepared");
    if (samples && nsamples == 1)
        return gd_error_set(err, GD_EINVAL, "samples", "need at least 2 samples");
    if (nsamples > GD_DISP_MAX_SAMPLES)
        return gd_error_set(err, GD_EINVAL, "samples", "at most %d samples", GD_DISP_MAX_SAMPLES);
    if (!samples)
        nsamples = 0;
    int quarter = allow_quarter && quarter_symmetric(model, frame, gait);
    sample_map_t *map = NULL;
    double *ts = NULL, (*ys)[3] = NULL;
    if (nsamples) {
        map = malloc(nsamples * sizeof *map);
        ts = malloc(nsamples * sizeof *ts);
        ys = malloc(nsamples * sizeof *ys);
        if (!map || !ts || !ys) {
            free(map);
            free(ts);
            free(ys);
            return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for samples");
        }
        for (size_t i = 0; i < nsamples; i++) {
            double s = (double)i / (double)(nsamples - 1), h = s < 0.5 ? s : s - 0.5;
            map[i] = (sample_map_t){quarter ? (h <= 0.25 ? h : 0.5 - h) : s, i};
        }
        if (quarter)
            qsort(map, nsamples, sizeof *map, cmp_sample_map);
        for (size_t i = 0; i < nsamples; i++)
            ts[i] = map[i].sigma;
    }
    double y[6];
    gd_status_t st = integrate(model, frame, gait, tol, budget, with_da, quarter ? 0.25 : 1.0,
                               ts, nsamples, ys, y, stats, err);
    if (st == GD_OK && quarter) {
        double g1[3] = {y[0], y[1], y[2]}, H[3] = {2 * y[0], 2 * y[1], 0};
        for (size_t k = 0; k < nsamples; k++) {
            size_t i = map[k].index;
            double s = (double)i / (double)(nsamples - 1), h = s < 0.5 ? s : s - 0.5, p[3];
            first_half_pose(g1, ys[k], h > 0.25, p);
            if (s >= 0.5) {
                double m[3];
                mu_x(p, m);
                gd_disp_se2_compose(H, m, p);
            }
            memcpy(samples[i].g, p, sizeof p);
        }
        yout[0] = 4 * y[0];
        yout[1] = yout[2] = 0;
        if (with_da) {
            yout[3] = 4 * y[3];
            yout[4] = yout[5] = 0;
        }
    } else if (st == GD_OK) {
        for (size_t i = 0; i < nsamples; i++)
            memcpy(samples[i].g, ys[i], sizeof ys[i]);
        memcpy(yout, y, (size_t)(with_da ? 6 : 3) * sizeof *y);
    }
    for (size_t i = 0; st == GD_OK && i < nsamples; i++) {
        double ph[3][2], s = (double)i / (double)(nsamples - 1);
        gd_gait_eval(gait, (size_t)-1, s, 0, ph);
        samples[i].s = s;
        samples[i].phi[0] = ph[0][0];
        samples[i].phi[1] = ph[0][1];
    }
    if (st == GD_OK && nsamples)
        memcpy(samples[nsamples - 1].g, yout, 3 * sizeof *yout); /* g(1) itself */
    free(map);
    free(ts);
    free(ys);
    return name_method(st, "exact integration", err);
}

gd_status_t gd_displacement_exact(const gd_model_t *model, const gd_frame_t *frame,
                                  const gd_gait_t *gait, const gd_disp_tol_t *tol,
                                  const gd_budget_t *budget, double g[3], gd_disp_stats_t *stats,
                                  gd_disp_sample_t *samples, size_t nsamples, gd_error_t *err)
{
    double y[3];
    gd_status_t st = exact_cycle(model, frame, gait, tol, budget, 0, 1, y, stats, samples,
                                 nsamples, err);
    if (st == GD_OK)
        memcpy(g, y, sizeof y);
    return st;
}

gd_status_t gd_displacement_exact_full(const gd_model_t *model, const gd_frame_t *frame,
                                       const gd_gait_t *gait, const gd_disp_tol_t *tol,
                                       const gd_budget_t *budget, double g[3],
                                       gd_disp_stats_t *stats, gd_error_t *err)
{
    double y[3];
    gd_status_t st = exact_cycle(model, frame, gait, tol, budget, 0, 0, y, stats, NULL, 0, err);
    if (st == GD_OK)
        memcpy(g, y, sizeof y);
    return st;
}

int gd_displacement_uses_quarter(const gd_model_t *model, const gd_frame_t *frame,
                                 const gd_gait_t *gait)
{
    return gait && gait->prepared && quarter_symmetric(model, frame, gait);
}

gd_status_t gd_displacement_exact_da(const gd_model_t *model, const gd_frame_t *frame,
                                     const gd_gait_t *gait, const gd_disp_tol_t *tol,
                                     const gd_budget_t *budget, double g[3], double dg_da[3],
                                     gd_disp_stats_t *stats, gd_error_t *err)
{
    if (!gait || (gait->kind != GD_GAIT_CIRCLE && gait->kind != GD_GAIT_SQUARE))
        return gd_error_set(err, GD_EINVAL, "gait", "amplitude derivative needs a circle or square");
    double y[6];
    /* the family stays symmetric as the amplitude varies, so the
     * assembly's derivative is 4 dx1/da as well */
    gd_status_t st = exact_cycle(model, frame, gait, tol, budget, 1, 1, y, stats, NULL, 0, err);
    if (st == GD_OK) {
        memcpy(g, y, 3 * sizeof *y);
        memcpy(dg_da, y + 3, 3 * sizeof *y);
    }
    return st;
}

/* ------------------------------------------------------- Gauss-Kronrod */

/* Every quadrature here is core/quadrature.c's adaptive Gauss-Kronrod 7/15
 * over the gait's segments (piece index = segment index). */

static gd_status_t gait_pieces(const gd_gait_t *gait, double **lo, double **hi, gd_error_t *err)
{
    *lo = malloc(gait->nseg * sizeof **lo);
    *hi = malloc(gait->nseg * sizeof **hi);
    if (!*lo || !*hi) {
        free(*lo);
        free(*hi);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    }
    for (size_t i = 0; i < gait->nseg; i++)
        gd_gait_segment_range(gait, i, &(*lo)[i], &(*hi)[i]);
    return GD_OK;
}

/* ------------------------------------------------------------------ bvi */

typedef struct {
    const gd_model_t *model;
    const gd_frame_t *frame;
    const gd_gait_t *gait;
    const gd_budget_t *budget;
    double bracket_sign;
    double r1;                 /* reference line phi1 = r1 of the potential */
    double inner_atol, inner_rtol;
    /* knot lines phi_k = knot_lo[k] + i knot_h[k], i < knot_n, of a
     * piecewise-polynomial frame (knot_n = 0: none) */
    double knot_lo[2], knot_h[2];
    int knot_n;
    const size_t *piece_seg;   /* outer piece -> gait segment (NULL: the same) */
    struct knot_rows *rows;    /* the tables of P on the knot grid (knot_n > 0) */
} quad_data_t;

/* The minimum-perturbation frame's beta is a tensor cubic B-spline on its
 * grid (core/minpert.h): C2 across the grid lines, a jump in the third
 * derivative there, across which Gauss-Kronrod converges only
 * algebraically (every inner integral crossed up to 200 of them and
 * bisected at each: 17.7 s for a circle of amplitude 3 on the default
 * 41-node grid over +-6 rad, 0.23 s on a 5-node one).  The inner integrals
 * are split at the phi1 grid lines instead, and the outer one where the
 * gait crosses a grid line of either angle (P is C3 across phi1 lines, C2
 * across phi2 ones): smooth piece by piece (3.8 s with the inner split
 * alone, 1.0 s with both; on grids finer than ROWS_MAX_GRID_STEP the
 * potential's row tables below take it to 0.35 s, and the 308-vertex
 * zero-level loop of tests/test_api_height.c from 12-19 s to 0.35 s). */
static void frame_knots(const gd_frame_t *frame, quad_data_t *q)
{
    q->knot_n = 0;
    if (!frame || frame->kind != GD_FRAME_CUSTOM || frame->beta_fn != gd_minpert_beta ||
        !frame->beta_data)
        return;
    const gd_minpert_field_t *f = frame->beta_data;
    for (int k = 0; k < 2; k++) {
        q->knot_lo[k] = f->region[k][0];
        q->knot_h[k] = (f->region[k][1] - f->region[k][0]) / (f->n - 1);
    }
    q->knot_n = f->n;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The cell index of phi_k on the knot grid */
static long knot_cell(const quad_data_t *q, int k, double v)
{
    return (long)floor((v - q->knot_lo[k]) / q->knot_h[k]);
}

/* The outer pieces: every segment cut where phi1 or phi2 crosses a knot
 * line (found on 256 samples a segment, then by bisection to rounding). */
static gd_status_t knot_pieces(const gd_gait_t *gait, const quad_data_t *q, double **lo,
                               double **hi, size_t **seg_of, size_t *np, gd_error_t *err)
{
    enum { SAMPLES = 256 };
    size_t cap = gait->nseg + 64, n = 0, ncut = 0, cut_cap = 64;
    *lo = malloc(cap * sizeof **lo);
    *hi = malloc(cap * sizeof **hi);
    *seg_of = malloc(cap * sizeof **seg_of);
    double *cuts = malloc(cut_cap * sizeof *cuts);
    if (!*lo || !*hi || !*seg_of || !cuts)
        goto oom;
    for (size_t seg = 0; seg < gait->nseg; seg++) {
        double s0, s1, ph[3][2], sp = 0;
        long prev[2] = {0, 0};
        gd_gait_segment_range(gait, seg, &s0, &s1);
        ncut = 0;
        for (int j = 0; j <= SAMPLES; j++) {
            double sj = s0 + (s1 - s0) * j / SAMPLES;
            gd_gait_eval(gait, seg, sj, 0, ph);
            for (int k = 0; k < 2; k++) {
                long c = knot_cell(q, k, ph[0][k]);
                if (j > 0 && c != prev[k]) {
                    /* each line between the two cells: bisect for it */
                    for (long line = (c > prev[k] ? prev[k] + 1 : c + 1);
                         line <= (c > prev[k] ? c : prev[k]); line++) {
                        double x = q->knot_lo[k] + (double)line * q->knot_h[k], a = sp, b = sj;
                        gd_gait_eval(gait, seg, a, 0, ph);
                        double fa = ph[0][k] - x;
                        for (int it = 0; it < 60 && b - a > 1e-15; it++) {
                            double m = 0.5 * (a + b);
                            gd_gait_eval(gait, seg, m, 0, ph);
                            if ((ph[0][k] - x > 0) == (fa > 0))
                                a = m;
                            else
                                b = m;
                        }
                        if (ncut == cut_cap) {
                            double *grown = realloc(cuts, 2 * cut_cap * sizeof *cuts);
                            if (!grown)
                                goto oom;
                            cuts = grown;
                            cut_cap *= 2;
                        }
                        cuts[ncut++] = 0.5 * (a + b);
                    }
                    gd_gait_eval(gait, seg, sj, 0, ph);
                }
                prev[k] = c;
            }
            sp = sj;
        }
        qsort(cuts, ncut, sizeof *cuts, cmp_double);
        double start = s0;
        for (size_t c = 0; c <= ncut; c++) {
            double end = c < ncut ? cuts[c] : s1;
            if (end - start <= 1e-13 * (s1 - s0) && c < ncut)
                continue;
            if (n == cap) {
                cap *= 2;
                double *l2 = realloc(*lo, cap * sizeof **lo), *h2 = NULL;
                size_t *g2 = NULL;
                if (l2)
                    *lo = l2;
                if (l2 && (h2 = realloc(*hi, cap * sizeof **hi)))
                    *hi = h2;
                if (h2 && (g2 = realloc(*seg_of, cap * sizeof **seg_of)))
                    *seg_of = g2;
                if (!g2)
                    goto oom;
            }
            (*lo)[n] = start;
            (*hi)[n] = end;
            (*seg_of)[n++] = seg;
            start = end;
        }
    }
    free(cuts);
    *np = n;
    return GD_OK;
oom:
    free(cuts);
    free(*lo);
    free(*hi);
    free(*seg_of);
    *lo = *hi = NULL;
    *seg_of = NULL;
    return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
}

static gd_status_t bvi_integrand(void *data, size_t seg, double s, double out[3], gd_error_t *err)
{
    const quad_data_t *q = data;
    double ph[3][2];
    gd_gait_eval(q->gait, seg, s, 1, ph);
    gd_conn_t c;
    gd_status_t st = gd_connection_eval(q->model, q->frame, ph[0], 0, &c, err);
    if (st != GD_OK)
        return st;
    for (int r = 0; r < 3; r++)
        out[r] = c.A[GD_D0][r][0] * ph[1][0] + c.A[GD_D0][r][1] * ph[1][1];
    return GD_OK;
}

static int pieces_split(const gd_gait_t *gait)
{
    /* a smooth full-period piece starts in halves; adaptivity does the rest */
    return gait->nseg == 1 ? 2 : 1;
}

gd_status_t gd_displacement_bvi(const gd_model_t *model, const gd_frame_t *frame,
                                const gd_gait_t *gait, const gd_disp_tol_t *tol_in,
                                const gd_budget_t *budget, double bvi[3], gd_error_t *err)
{
    if (!gait || !gait->prepared)
        return gd_error_set(err, GD_EINVAL, "gait", "gait is not prepared");
    gd_disp_tol_t tol;
    gd_disp_tol_effective(tol_in, &tol);
    quad_data_t q = {model, frame, gait, budget, 0, 0, 0, 0, {0, 0}, {0, 0}, 0, NULL, NULL};
    gd_budget_progress(budget, 0.0, "bvi");
    double *lo, *hi;
    gd_status_t st = gait_pieces(gait, &lo, &hi, err);
    if (st != GD_OK)
        return st;
    st = gd_quad_gk_pieces(bvi_integrand, &q, gait->nseg, lo, hi, pieces_split(gait), tol.atol,
                           tol.rtol, budget, bvi, NULL, NULL, err);
    if (st == GD_OK)
        gd_budget_progress(budget, 1.0, "bvi");
    free(lo);
    free(hi);
    return name_method(st, "BVI quadrature", err);
}

/* ------------------------------------------------------ area integral */

typedef struct {
    const quad_data_t *q;
    double phi2;               /* the horizontal line of the inner integral */
} inner_data_t;

static gd_status_t inner_integrand(void *data, size_t seg, double t, double out[3], gd_error_t *err)
{
    const inner_data_t *in = data;
    (void)seg;
    double phi[2] = {t, in->phi2};
    gd_curv_t cv;
    gd_status_t st = gd_curvature_eval_signed(in->q->model, in->q->frame, phi, 0,
                                              in->q->bracket_sign, &cv, err);
    if (st != GD_OK)
        return st;
    memcpy(out, cv.H, sizeof cv.H);
    return GD_OK;
}

/* ---- the potential on a grid frame's rows ----
 *
 * On a grid frame the potential P(phi1, phi2) = int_{r1}^{phi1} DA(t, phi2) dt
 * is tabulated instead of integrated afresh at every outer node.  The grid
 * is refined to cells at most ROW_MAX_WIDTH wide (f = ceil(h / 0.25) fine
 * cells a grid cell, every grid line a fine line), on which DA is smooth.
 * For every fine row [y_j, y_j + h2] and its ROW_NODES Chebyshev nodes y_q,
 * C(x_i, y_q) = int_{r1}^{x_i} DA(t, y_q) dt at every fine line x_i, by
 * CELL_NODES-point Gauss-Legendre a cell, cumulatively from r1; then
 *   P(phi1, phi2) = C(x_i*, phi2) + int_{x_i*}^{phi1} DA(t, phi2) dt,
 * x_i* the fine line nearest phi1 on r1's side, C interpolated in phi2
 * (barycentric, the row's Chebyshev nodes: C is smooth inside a row, C2
 * across grid lines) and the last partial cell by Gauss-Legendre.  Rows
 * are filled the first time the gait enters them.  Accuracy, against the
 * adaptive quadrature at (rtol, atol) = (1e-13, 1e-15), circles of radius 2
 * and 3 on grids of 5, 11 and 41 nodes: within 2e-14 with 8 nodes and
 * cells of 0.125 rad (cells of 0.25 rad left 1.5e-13 in theta: too
 * coarse).  The cost is ROW_NODES x CELL_NODES samples per fine cell of the
 * gait's bounding box, once, plus CELL_NODES per outer node. */
#define ROW_MAX_WIDTH 0.125
/* Coarser grids keep the adaptive inner integrals (split at their few
 * lines), cheaper there than tabulating every fine row of the box. */
#define ROWS_MAX_GRID_STEP 0.5
#define ROW_NODES 8
#define CELL_NODES 8

static const double gl_x[CELL_NODES] = {
    -0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
    0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363};
static const double gl_w[CELL_NODES] = {
    0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
    0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};

typedef struct knot_rows {
    double lo[2], h[2];        /* fine lines lo + i h */
    long i0, ni;               /* fine phi1 lines i0 .. i0 + ni - 1 in the table */
    long j0, nj;               /* fine rows j0 .. j0 + nj - 1 */
    long cr;                   /* r1's fine cell */
    double node[ROW_NODES], bw[ROW_NODES]; /* Chebyshev nodes on [-1, 1], barycentric weights */
    double (*C)[3];            /* [((row * ROW_NODES) + node) * ni + (i - i0)] */
    unsigned char *filled;     /* per row */
} knot_rows_t;

/* int_a^b DA(t, phi2) dt (oriented) by Gauss-Legendre */
static gd_status_t gl_line(const quad_data_t *q, double a, double b, double phi2, double out[3],
                           gd_error_t *err)
{
    inner_data_t in = {q, phi2};
    double c = 0.5 * (a + b), h = 0.5 * (b - a), v[3];
    out[0] = out[1] = out[2] = 0;
    if (h == 0)
        return GD_OK;
    for (int k = 0; k < CELL_NODES; k++) {
        gd_status_t st = inner_integrand(&in, 0, c + h * gl_x[k], v, err);
        if (st != GD_OK)
            return st;
        for (int r = 0; r < 3; r++)
            out[r] += gl_w[k] * h * v[r];
    }
    return GD_OK;
}

static double fine_line(const knot_rows_t *kr, int axis, long i)
{
    return kr->lo[axis] + (double)i * kr->h[axis];
}

/* The table over the gait's bounding box (one fine cell of margin). */
static gd_status_t rows_new(const quad_data_t *q, const gd_gait_t *gait, knot_rows_t **out,
                            gd_error_t *err)
{
    double bb[2][2] = {{INFINITY, -INFINITY}, {INFINITY, -INFINITY}};
    for (size_t seg = 0; seg < gait->nseg; seg++) {
        double s0, s1;
        gd_gait_segment_range(gait, seg, &s0, &s1);
        for (int j = 0; j <= 256; j++) {
            double ph[3][2];
            gd_gait_eval(gait, seg, s0 + (s1 - s0) * j / 256.0, 0, ph);
            for (int k = 0; k < 2; k++) {
                bb[k][0] = fmin(bb[k][0], ph[0][k]);
                bb[k][1] = fmax(bb[k][1], ph[0][k]);
            }
        }
    }
    knot_rows_t *kr = calloc(1, sizeof *kr);
    if (!kr)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    long lim[2];
    for (int k = 0; k < 2; k++) {
        long f = (long)ceil(q->knot_h[k] / ROW_MAX_WIDTH - 1e-12);
        if (f < 1)
            f = 1;
        kr->lo[k] = q->knot_lo[k];
        kr->h[k] = q->knot_h[k] / (double)f;
        lim[k] = (long)(q->knot_n - 1) * f;   /* the last fine line */
    }
    long a = (long)floor((fmin(bb[0][0], q->r1) - kr->lo[0]) / kr->h[0]) - 1;
    long b = (long)ceil((fmax(bb[0][1], q->r1) - kr->lo[0]) / kr->h[0]) + 1;
    a = a < 0 ? 0 : a;
    b = b > lim[0] ? lim[0] : b;
    kr->i0 = a;
    kr->ni = b - a + 1;
    long c = (long)floor((bb[1][0] - kr->lo[1]) / kr->h[1]) - 1;
    long d = (long)ceil((bb[1][1] - kr->lo[1]) / kr->h[1]) + 1;
    c = c < 0 ? 0 : c;
    d = d > lim[1] ? lim[1] : d;
    kr->j0 = c;
    kr->nj = d - c > 0 ? d - c : 1;
    kr->cr = (long)floor((q->r1 - kr->lo[0]) / kr->h[0]);
    if (kr->cr >= lim[0])
        kr->cr = lim[0] - 1;
    for (int k = 0; k < ROW_NODES; k++) {
        double t = (2 * k + 1) * M_PI / (2 * ROW_NODES);
        kr->node[k] = cos(t);
        kr->bw[k] = (k % 2 ? -1 : 1) * sin(t);
    }
    kr->C = malloc((size_t)kr->nj * ROW_NODES * (size_t)kr->ni * sizeof *kr->C);
    kr->filled = calloc((size_t)kr->nj, 1);
    if (!kr->C || !kr->filled) {
        free(kr->C);
        free(kr->filled);
        free(kr);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the potential's rows");
    }
    *out = kr;
    return GD_OK;
}

static void rows_free(knot_rows_t *kr)
{
    if (!kr)
        return;
    free(kr->C);
    free(kr->filled);
    free(kr);
}

/* C at every fine line of the table, on the row's Chebyshev nodes */
static gd_status_t rows_fill(const quad_data_t *q, knot_rows_t *kr, long row, gd_error_t *err)
{
    gd_status_t st = gd_budget_check(q->budget, "cBVI area integral", err);
    if (st != GD_OK)
        return st;
    double yc = fine_line(kr, 1, kr->j0 + row) + 0.5 * kr->h[1];
    for (int n = 0; n < ROW_NODES; n++) {
        double y = yc + 0.5 * kr->h[1] * kr->node[n], v[3];
        double (*C)[3] = kr->C + ((size_t)row * ROW_NODES + (size_t)n) * (size_t)kr->ni;
        double acc[3];
        /* right of r1 */
        long i = kr->cr + 1;
        if ((st = gl_line(q, q->r1, fine_line(kr, 0, i), y, acc, err)) != GD_OK)
            return st;
        for (; i < kr->i0 + kr->ni; i++) {
            if (i > kr->cr + 1) {
                if ((st = gl_line(q, fine_line(kr, 0, i - 1), fine_line(kr, 0, i), y, v, err)) != GD_OK)
                    return st;
                for (int r = 0; r < 3; r++)
                    acc[r] += v[r];
            }
            if (i >= kr->i0)
                memcpy(C[i - kr->i0], acc, sizeof acc);
        }
        /* left of r1 */
        i = kr->cr;
        if ((st = gl_line(q, q->r1, fine_line(kr, 0, i), y, acc, err)) != GD_OK)
            return st;
        for (; i >= kr->i0; i--) {
            if (i < kr->cr) {
                if ((st = gl_line(q, fine_line(kr, 0, i + 1), fine_line(kr, 0, i), y, v, err)) != GD_OK)
                    return st;
                for (int r = 0; r < 3; r++)
                    acc[r] += v[r];
            }
            if (i < kr->i0 + kr->ni)
                memcpy(C[i - kr->i0], acc, sizeof acc);
        }
    }
    kr->filled[row] = 1;
    return GD_OK;
}

/* P(phi) = int_{r1}^{phi1} DA(t, phi2) dt from the table */
static gd_status_t rows_potential(const quad_data_t *q, const double phi[2], double P[3],
                                  gd_error_t *err)
{
    knot_rows_t *kr = q->rows;
    long c = (long)floor((phi[0] - kr->lo[0]) / kr->h[0]);
    if (c == kr->cr)
        return gl_line(q, q->r1, phi[0], phi[1], P, err);
    long line = c > kr->cr ? c : c + 1;
    long row = (long)floor((phi[1] - kr->lo[1]) / kr->h[1]) - kr->j0;
    if (line < kr->i0 || line >= kr->i0 + kr->ni || row < 0 || row >= kr->nj) {
        /* off the table (rounding at its edge): the adaptive way */
        inner_data_t in = {q, phi[1]};
        double a = fmin(q->r1, phi[0]), b = fmax(q->r1, phi[0]);
        gd_status_t st = gd_quad_gk_pieces(inner_integrand, &in, 1, &a, &b, 1, q->inner_atol,
                                           q->inner_rtol, q->budget, P, NULL, NULL, err);
        if (st == GD_OK && phi[0] < q->r1)
            for (int r = 0; r < 3; r++)
                P[r] = -P[r];
        return st;
    }
    gd_status_t st;
    if (!kr->filled[row] && (st = rows_fill(q, kr, row, err)) != GD_OK)
        return st;
    /* barycentric interpolation in phi2 over the row's nodes */
    double u = 2 * (phi[1] - fine_line(kr, 1, kr->j0 + row)) / kr->h[1] - 1, num[3] = {0, 0, 0}, den = 0;
    for (int n = 0; n < ROW_NODES; n++) {
        const double *Cn = kr->C[((size_t)row * ROW_NODES + (size_t)n) * (size_t)kr->ni +
                                 (size_t)(line - kr->i0)];
        double d = u - kr->node[n];
        if (d == 0) {
            memcpy(num, Cn, sizeof num);
            den = 1;
            break;
        }
        double w = kr->bw[n] / d;
        for (int r = 0; r < 3; r++)
            num[r] += w * Cn[r];
        den += w;
    }
    double tail[3];
    if ((st = gl_line(q, fine_line(kr, 0, line), phi[0], phi[1], tail, err)) != GD_OK)
        return st;
    for (int r = 0; r < 3; r++)
        P[r] = num[r] / den + tail[r];
    return GD_OK;
}

/* P(phi(s)) phi2'(s), P = int_{r1}^{phi1} DA(t, phi2) dt */
static gd_status_t green_integrand(void *data, size_t seg, double s, double out[3], gd_error_t *err)
{
    const quad_data_t *q = data;
    /* Each outer node runs a whole inner quadrature, and the inner one only
     * looks at the clock when it refines: on large loops (many periods of DA
     * inside) one outer step can take seconds, so look here too. */
    gd_status_t st = gd_budget_check(q->budget, "cBVI area integral", err);
    if (st != GD_OK)
        return st;
    double ph[3][2];
    gd_gait_eval(q->gait, q->piece_seg ? q->piece_seg[seg] : seg, s, 1, ph);
    memset(out, 0, 3 * sizeof *out);
    if (ph[1][1] == 0 || ph[0][0] == q->r1)
        return GD_OK;
    if (q->rows) {
        double P[3];
        if ((st = rows_potential(q, ph[0], P, err)) != GD_OK)
            return st;
        for (int r = 0; r < 3; r++)
            out[r] = P[r] * ph[1][1];
        return GD_OK;
    }
    inner_data_t in = {q, ph[0][1]};
    double a = fmin(q->r1, ph[0][0]), b = fmax(q->r1, ph[0][0]), P[3];
    double lo[GD_MINPERT_GRID_MAX + 1], hi[GD_MINPERT_GRID_MAX + 1];
    size_t np = 0;
    lo[0] = a;
    if (q->knot_n > 0) {
        /* the knots strictly inside (a, b) */
        long first = (long)ceil((a - q->knot_lo[0]) / q->knot_h[0]);
        long last = (long)floor((b - q->knot_lo[0]) / q->knot_h[0]);
        for (long i = first < 0 ? 0 : first; i <= last && i < q->knot_n; i++) {
            double x = q->knot_lo[0] + (double)i * q->knot_h[0];
            if (x > lo[np] && x < b) {
                hi[np] = x;
                lo[++np] = x;
            }
        }
    }
    hi[np++] = b;
    st = gd_quad_gk_pieces(inner_integrand, &in, np, lo, hi, 1, q->inner_atol, q->inner_rtol,
                           q->budget, P, NULL, NULL, err);
    if (st != GD_OK)
        return st;
    double sign = ph[0][0] >= q->r1 ? 1.0 : -1.0;
    for (int r = 0; r < 3; r++)
        out[r] = sign * P[r] * ph[1][1];
    return GD_OK;
}

/* oint |dphi2|, for scaling the inner tolerance (a coarse sum is enough) */
static double phi2_variation(const gd_gait_t *gait)
{
    double v = 0;
    for (size_t seg = 0; seg < gait->nseg; seg++) {
        double s0, s1, prev = 0;
        gd_gait_segment_range(gait, seg, &s0, &s1);
        for (int k = 0; k <= 64; k++) {
            double ph[3][2];
            gd_gait_eval(gait, seg, s0 + (s1 - s0) * k / 64.0, 0, ph);
            if (k > 0)
                v += fabs(ph[0][1] - prev);
            prev = ph[0][1];
        }
    }
    return v;
}

/* The larger side of the gait's bounding box (vertices for polylines, 256
 * samples a segment otherwise: a cost estimate, not geometry). */
static double gait_extent(const gd_gait_t *gait)
{
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    if (gait->kind == GD_GAIT_POLYLINE) {
        for (size_t i = 0; i < gait->npoints; i++)
            for (int k = 0; k < 2; k++) {
                lo[k] = fmin(lo[k], gait->points[i][k]);
                hi[k] = fmax(hi[k], gait->points[i][k]);
            }
    } else {
        for (size_t seg = 0; seg < gait->nseg; seg++) {
            double s0, s1;
            gd_gait_segment_range(gait, seg, &s0, &s1);
            for (int j = 0; j <= 256; j++) {
                double ph[3][2];
                gd_gait_eval(gait, seg, s0 + (s1 - s0) * j / 256.0, 0, ph);
                for (int k = 0; k < 2; k++) {
                    lo[k] = fmin(lo[k], ph[0][k]);
                    hi[k] = fmax(hi[k], ph[0][k]);
                }
            }
        }
    }
    return fmax(hi[0] - lo[0], hi[1] - lo[1]);
}

/* DA at 64 points a segment (and every polyline vertex): the first failure
 * (a point outside a grid frame's region) or GD_OK. */
static gd_status_t probe_gait(const gd_model_t *model, const gd_frame_t *frame,
                              const gd_gait_t *gait, gd_error_t *err)
{
    gd_curv_t cv;
    gd_status_t st = GD_OK;
    for (size_t i = 0; st == GD_OK && gait->kind == GD_GAIT_POLYLINE && i < gait->npoints; i++)
        st = gd_curvature_eval(model, frame, gait->points[i], 0, &cv, err);
    for (size_t seg = 0; st == GD_OK && seg < gait->nseg; seg++) {
        double s0, s1;
        gd_gait_segment_range(gait, seg, &s0, &s1);
        for (int j = 0; st == GD_OK && j < 64; j++) {
            double ph[3][2];
            gd_gait_eval(gait, seg, s0 + (s1 - s0) * j / 64.0, 0, ph);
            st = gd_curvature_eval(model, frame, ph[0], 0, &cv, err);
        }
    }
    return st;
}

/* The Green quadrature below (Gauss-Kronrod inside Gauss-Kronrod) costs
 * about the square of the number of DA oscillations the loop spans:
 * measured for Purcell's centred circle, 3.5 ms at amplitude 1, 38 ms at 3,
 * 640 ms at 6 and 1.8 s at 20 (one core).  The Fourier method
 * (core/cbvi_fourier.c) costs 5 to 10 ms at every size, so it takes every
 * loop wider than GD_CBVI_DIRECT_CHEAP_EXTENT in the frames where it
 * applies; the direct quadrature keeps the small ones (where it is the
 * cheaper and the answers of smaller loops stay what they were) and the
 * frames the series cannot represent (minimum_perturbation), up to
 * GD_CBVI_DIRECT_MAX_EXTENT, beyond which it is refused at once rather
 * than left to run into the deadline.  In the minimum-perturbation frame on
 * grids of at most ROWS_MAX_GRID_STEP the cell method (core/cbvi_cells.c,
 * 2 to 16 ms for loops within the default field's region, a tenth of this
 * quadrature's time) answers instead whenever the loop stays inside the
 * region; a loop leaving it comes here, which names the point outside. */
#define GD_CBVI_DIRECT_CHEAP_EXTENT 2.5
#define GD_CBVI_DIRECT_MAX_EXTENT (2 * M_PI)

gd_status_t gd_displacement_area_integral_green(const gd_model_t *model, const gd_frame_t *frame,
                                                const gd_gait_t *gait, double bracket_sign,
                                                const gd_disp_tol_t *tol_in,
                                                const gd_budget_t *budget, double integral[3],
                                                gd_error_t *err)
{
    if (!gait || !gait->prepared)
        return gd_error_set(err, GD_EINVAL, "gait", "gait is not prepared");
    gd_disp_tol_t tol;
    gd_disp_tol_effective(tol_in, &tol);
    double ref[2];
    gd_gait_reference_point(gait, ref);
    double v2 = phi2_variation(gait);
    quad_data_t q = {model, frame, gait, budget, bracket_sign, ref[0],
                     tol.atol / (4 * (1 + v2)), tol.rtol / 4, {0, 0}, {0, 0}, 0, NULL, NULL};
    frame_knots(frame, &q);
    double *lo, *hi;
    size_t *seg_of = NULL, np = gait->nseg;
    gd_status_t st = q.knot_n > 0 ? knot_pieces(gait, &q, &lo, &hi, &seg_of, &np, err)
                                  : gait_pieces(gait, &lo, &hi, err);
    if (st != GD_OK)
        return st;
    q.piece_seg = seg_of;
    if (q.knot_n > 0 && q.knot_h[0] <= ROWS_MAX_GRID_STEP && q.knot_h[1] <= ROWS_MAX_GRID_STEP)
        st = rows_new(&q, gait, &q.rows, err);
    if (st == GD_OK)
        st = gd_quad_gk_pieces(green_integrand, &q, np, lo, hi, seg_of ? 1 : pieces_split(gait),
                               tol.atol / 2, tol.rtol / 2, budget, integral, NULL, NULL, err);
    rows_free(q.rows);
    free(lo);
    free(hi);
    free(seg_of);
    return st;
}

gd_status_t gd_displacement_area_integral(const gd_model_t *model, const gd_frame_t *frame,
                                          const gd_gait_t *gait, double bracket_sign,
                                          const gd_disp_tol_t *tol, const gd_budget_t *budget,
                                          double integral[3], gd_error_t *err)
{
    if (!gait || !gait->prepared)
        return gd_error_set(err, GD_EINVAL, "gait", "gait is not prepared");
    double extent = gait_extent(gait);
    gd_error_t fourier_err;
    gd_error_init(&fourier_err);
    int tried_fourier = 0;
    if (bracket_sign == 1.0 && gd_cbvi_fourier_applies(frame) &&
        extent > GD_CBVI_DIRECT_CHEAP_EXTENT) {
        gd_status_t st = gd_cbvi_fourier_area_integral(model, frame, gait, tol, budget, integral,
                                                       NULL, &fourier_err);
        if (st == GD_OK)
            return GD_OK;
        /* a deadline, a cancellation or a failure of the model is final;
         * a series too slow or too coarse for this gait leaves the direct
         * quadrature, when it is affordable */
        if (!(st == GD_ENOCONV || st == GD_ELIMIT) ||
            gd_budget_check(budget, "cBVI area integral", err) != GD_OK) {
            gd_error_set(err, st, fourier_err.field, "%s", fourier_err.text);
            return st;
        }
        tried_fourier = 1;
    }
    if (extent > GD_CBVI_DIRECT_MAX_EXTENT) {
        /* a loop that leaves the frame's region fails for that reason
         * (outside the region), not for its size */
        gd_status_t st = probe_gait(model, frame, gait, err);
        if (st != GD_OK)
            return st;
        const char *name = frame && frame->name ? frame->name : "middle";
        if (tried_fourier)
            return gd_error_set(err, GD_ELIMIT, NULL,
                                "%s; the direct quadrature is not tried on a loop %.3g rad "
                                "wide (at most %.3g)",
                                fourier_err.text, extent, GD_CBVI_DIRECT_MAX_EXTENT);
        return gd_error_set(err, GD_ELIMIT, NULL,
                            "cBVI: in the %s frame the area integral is a direct quadrature, "
                            "whose cost grows with the square of the loop's size: a loop %.3g "
                            "rad wide would take minutes (at most %.3g rad)",
                            name, extent, GD_CBVI_DIRECT_MAX_EXTENT);
    }
    if (bracket_sign == 1.0 && gd_cbvi_cells_applies(frame, ROWS_MAX_GRID_STEP)) {
        int applied = 0;
        gd_status_t st = gd_cbvi_cells_area_integral(model, frame, gait, tol, budget, integral,
                                                     &applied, err);
        if (st != GD_OK || applied)
            return st;
    }
    return gd_displacement_area_integral_green(model, frame, gait, bracket_sign, tol, budget,
                                               integral, err);
}

gd_status_t gd_displacement_cbvi(const gd_model_t *model, const gd_frame_t *frame,
                                 const gd_gait_t *gait, const gd_disp_tol_t *tol,
                                 const gd_budget_t *budget, double twist[3], double g[3],
                                 gd_error_t *err)
{
    double I[3];
    gd_budget_progress(budget, 0.0, "cbvi");
    gd_status_t st = gd_displacement_area_integral(model, frame, gait, 1.0, tol, budget, I, err);
    if (st != GD_OK)
        return name_method(st, "cBVI area integral", err);
    gd_budget_progress(budget, 1.0, "cbvi");
    if (twist)
        memcpy(twist, I, sizeof I);
    gd_disp_se2_exp(I, g);
    return GD_OK;
}
