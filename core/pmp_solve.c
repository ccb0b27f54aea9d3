/* pmp_solve: the shooting search of the paper's section "Maximum-
 * displacement gaits for three-link swimmers" (phi1(0) such that
 * lambda3(t_f) = 0), the symmetric assembly of the full gait from its
 * quarter, its exact re-integration, and the checks.
 *
 * Assembly (equal outer links).  The swimmer's mirror images act on shape
 * and motion as: anti-diagonal mirror S1 phi = (-phi2, -phi1) (front-back
 * relabelling; the body frame turns by pi: A(S1 phi) S1 = diag(-1,-1,1) A),
 * diagonal mirror P phi = (phi2, phi1) (A(P phi) P = diag(-1,1,-1) A) and
 * their product phi -> -phi (A(-phi) = diag(-1,1,1) A).  The clockwise loop
 * Q1 (quarter, (a,a) -> (c,-c)), Q2 = S1 Q1 backwards (-> (-a,-a)), then
 * -Q1, -Q2: with g1 = (x1, y1, th1) the quarter's displacement, Q2 gives
 * c g1^-1 c^-1 (c = rotation by pi), so the half is g1 c g1^-1 c^-1 =
 * (2 x1, 2 y1, 0); the second half is its image under (x,y,th) ->
 * (x,-y,-th), so the loop gives exactly (4 x1, 0, 0).  Every symmetric loop
 * is such an assembly, so maximising x over symmetric loops is maximising
 * x1 over quarters, the paper's quarter problem.  (It is not stationarity
 * over all loops: lambda3 of the full problem differs by y1, and an
 * asymmetric bump gains y1 D_theta S at first order while also rotating
 * the swimmer.)  The quarter's number is displacement_quarter; the loop is
 * always re-integrated along its own arcs by core/displacement_arcs
 * (displacement; see "the loop as the quarter's own smooth arcs" below). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pmp.h"
#include "internal/roots.h"

/* Progress of gd_pmp_solve: the search (scan and refinement of every goal),
 * then the solutions (quarter, re-integration, check), then the comparison
 * with the best circle and square.  Within a goal's share the scan takes
 * SCAN_SHARE, the brackets BRACKET_SHARE, the corner family the rest; within
 * a solution's share the re-integration REINTEGRATE_SHARE, the check the
 * rest.  The shares are rough guides to the work; what the callback can
 * rely on is that the fraction never decreases and ends at 1. */
#define SEARCH_SHARE 0.6
#define SOLUTIONS_SHARE 0.3
#define SCAN_SHARE 0.5
#define BRACKET_SHARE 0.4
#define REINTEGRATE_SHARE 0.3

void gd_pmp_req_default(gd_pmp_req_t *req)
{
    memset(req, 0, sizeof *req);
    req->bound = 0;
    req->phi1_0[0] = GD_PMP_DEFAULT_PHI1_0_LO;
    req->phi1_0[1] = GD_PMP_DEFAULT_PHI1_0_HI;
    req->samples = GD_PMP_DEFAULT_SAMPLES;
    req->points = GD_PMP_DEFAULT_POINTS;
    req->rtol = GD_PMP_RTOL_DEFAULT;
    req->atol = GD_PMP_ATOL_DEFAULT;
    req->phi_tol = GD_PMP_PHI_TOL_DEFAULT;
    gd_disp_tol_default(&req->disp_tol);
    req->local_check = 1;
    req->check_points = GD_PMP_CHECK_POINTS;
    req->check_mode = GD_PMP_CHECK_AUTO;
    req->best_gaits = 1;
}

void gd_pmp_result_free(gd_pmp_result_t *res)
{
    if (!res)
        return;
    for (size_t i = 0; i < res->nsolutions; i++) {
        gd_pmp_quarter_free(&res->solutions[i].quarter);
        free(res->solutions[i].points);
    }
    free(res->scan_phi);
    free(res->scan_residual);
    free(res->scan_lambda3_0);
    free(res->scan_outcome);
    memset(res, 0, sizeof *res);
}

typedef struct {
    gd_pmp_integrator_t *it;
    const gd_model_t *model;
    gd_pmp_opts_t opts;
    gd_budget_t budget;        /* quiet: the search reports progress itself */
    gd_pmp_quarter_t q;
    long *count;
    int failed;                /* the last evaluation's arc failed */
} shoot_t;

static gd_status_t residual_fn(void *data, double a, double *r, gd_error_t *err)
{
    shoot_t *s = data;
    if (s->opts.corner_start)
        s->opts.corner_excess = a; /* the unknown of the corner family */
    gd_status_t st = gd_pmp_quarter(s->it, s->model, &s->opts, s->opts.corner_start ? s->opts.bound : a,
                                    0, &s->budget, &s->q, err);
    (*s->count)++;
    if (st != GD_OK)
        return st;
    if (s->q.outcome != GD_PMP_OK) {
        s->failed = 1;
        return gd_error_set(err, GD_ENOCONV, NULL, "%s", s->q.message);
    }
    *r = s->q.residual;
    return GD_OK;
}

static gd_pmp_failure_t *add_failure(gd_pmp_result_t *res, gd_pmp_outcome_t kind, int goal,
                                     double lo, double hi, const double where[2], double value)
{
    if (res->nfailures >= GD_PMP_MAX_FAILURES)
        return NULL;
    gd_pmp_failure_t *f = &res->failures[res->nfailures++];
    memset(f, 0, sizeof *f);
    f->kind = kind;
    f->goal = goal;
    f->phi1_0[0] = lo;
    f->phi1_0[1] = hi;
    f->where[0] = where ? where[0] : NAN;
    f->where[1] = where ? where[1] : NAN;
    f->value = value;
    f->near[0] = f->near[1] = f->near_ratio = NAN;
    return f;
}

static const char *goal_text(int goal)
{
    return goal > 0 ? "maximising x clockwise: " : goal < 0 ? "maximising x counter-clockwise: "
                                                            : "";
}

/* Cubic Hermite point of the quarter at path length t (samples sorted by t,
 * duplicates at kinks: the segment is chosen from the right). */
static void quarter_point(const gd_pmp_quarter_t *q, double t, double out[2])
{
    size_t lo = 0, hi = q->nsamples - 1;
    if (t <= q->samples[0].t) {
        out[0] = q->samples[0].z[0];
        out[1] = q->samples[0].z[1];
        return;
    }
    if (t >= q->samples[hi].t) {
        out[0] = q->samples[hi].z[0];
        out[1] = q->samples[hi].z[1];
        return;
    }
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (q->samples[mid].t <= t)
            lo = mid;
        else
            hi = mid;
    }
    const gd_pmp_sample_t *a = &q->samples[lo], *b = &q->samples[hi];
    double h = b->t - a->t;
    if (!(h > 0)) {
        out[0] = b->z[0];
        out[1] = b->z[1];
        return;
    }
    double s = (t - a->t) / h, s2 = s * s, s3 = s2 * s;
    double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
           h11 = s3 - s2;
    for (int k = 0; k < 2; k++)
        out[k] = h00 * a->z[k] + h10 * h * a->u[k] + h01 * b->z[k] + h11 * h * b->u[k];
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Quarter times closer than this (relative to 1 + t_f) are one vertex. */
#define ASSEMBLE_SAME_T 1e-9

/* The full clockwise loop from the quarter; *n points, malloc'd. */
static gd_status_t assemble(const gd_pmp_quarter_t *q, int points, double (**out)[2], size_t *n,
                            gd_error_t *err)
{
    size_t m = (size_t)(points + 3) / 4;
    size_t cap = m + 1 + q->narcs + 1;
    double *ts = malloc(cap * sizeof *ts);
    if (!ts)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    size_t nt = 0;
    for (size_t k = 0; k <= m; k++)
        ts[nt++] = q->t_f * (double)k / (double)m;
    for (size_t i = 1; i < q->narcs; i++)
        ts[nt++] = q->arcs[i].t_entry; /* kinks are vertices */
    qsort(ts, nt, sizeof *ts, cmp_double);
    size_t u = 0;
    double tol = ASSEMBLE_SAME_T * (1 + q->t_f);
    for (size_t k = 0; k < nt; k++)
        if (u == 0 || ts[k] - ts[u - 1] > tol)
            ts[u++] = ts[k];
    if (fabs(ts[u - 1] - q->t_f) > tol)
        ts[u++] = q->t_f;
    else
        ts[u - 1] = q->t_f;
    size_t M = u - 1; /* quarter points 0..M */
    double (*p)[2] = malloc(4 * M * sizeof *p);
    double (*q1)[2] = malloc((M + 1) * sizeof *q1);
    if (!p || !q1) {
        free(ts);
        free(p);
        free(q1);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    }
    for (size_t k = 0; k <= M; k++)
        quarter_point(q, ts[k], q1[k]);
    /* exact symmetry points */
    q1[0][0] = q1[0][1] = q->phi1_0;
    double c = 0.5 * (q1[M][0] - q1[M][1]);
    q1[M][0] = c;
    q1[M][1] = -c;
    size_t w = 0;
    for (size_t k = 0; k <= M; k++) {
        p[w][0] = q1[k][0];
        p[w++][1] = q1[k][1];
    }
    for (size_t k = M; k-- > 0;) {
        p[w][0] = -q1[k][1];
        p[w++][1] = -q1[k][0];
    }
    for (size_t k = 1; k <= M; k++) {
        p[w][0] = -q1[k][0];
        p[w++][1] = -q1[k][1];
    }
    for (size_t k = M; k-- > 1;) {
        p[w][0] = q1[k][1];
        p[w++][1] = q1[k][0];
    }
    free(ts);
    free(q1);
    *out = p;
    *n = w;
    return GD_OK;
}

/* The loop in its direction (x > 0), starting at the quarter's start. */
static gd_status_t loop_points(const gd_pmp_quarter_t *q, int points, gd_direction_t dir,
                               double (**out)[2], size_t *n, gd_error_t *err)
{
    gd_status_t st = assemble(q, points, out, n, err);
    if (st != GD_OK || dir != GD_DIR_CCW)
        return st;
    double (*p)[2] = *out;
    for (size_t i = 1, j = *n - 1; i < j; i++, j--) {
        double t0 = p[i][0], t1 = p[i][1];
        p[i][0] = p[j][0];
        p[i][1] = p[j][1];
        p[j][0] = t0;
        p[j][1] = t1;
    }
    return GD_OK;
}

static gd_status_t exact_of_points(const gd_model_t *model, const double (*pts)[2], size_t n,
                                   gd_interp_t interp, const gd_disp_tol_t *tol,
                                   const gd_budget_t *budget, double g[3], gd_error_t *err)
{
    gd_gait_t gait;
    memset(&gait, 0, sizeof gait);
    gd_status_t st = gd_gait_polyline(&gait, pts, n, interp, err);
    if (st == GD_OK)
        st = gd_displacement_exact(model, NULL, &gait, tol, budget, g, NULL, NULL, 0, err);
    gd_gait_free(&gait);
    return st;
}

/* ---- the loop as the quarter's own smooth arcs ----
 *
 * The quarter's dense record holds every CVODE step (state and control
 * u = phi', |u| = 1) and, at each arc junction, the junction twice (with the
 * old and the new arc's control).  Between junctions the extremal is smooth,
 * so each arc is the cubic Hermite interpolant of its own samples (values
 * and slopes at the steps: error O(h^4) in the step h, ~1e-12 at the
 * steps the shooting's rtol takes) and the loop is the quarter's arcs and
 * their three symmetry images (assembly above), in order:
 *   Q1 = the arcs forward, Q2 = S1 Q1 backwards, Q3 = -Q1, Q4 = P Q1
 * backwards (S1 phi = (-phi2, -phi1), P phi = (phi2, phi1)); the
 * counter-clockwise loop is the same sequence reversed.  The exact
 * integrator restarts only at these 4 narcs junctions (where the gait has
 * its only kinks), not at every vertex of a polyline, and integrates the
 * curve the extremal itself follows, with no chord error. */
typedef struct cheb_arc cheb_arc_t;
typedef struct {
    const gd_pmp_sample_t *s;   /* the quarter's dense record */
    size_t lo, hi;              /* this arc's samples, lo < hi */
    const cheb_arc_t *cheb;     /* its Chebyshev series, NULL: the Hermite curve */
    double m[2][2];             /* the symmetry image */
    int reversed;               /* backwards: quarter time t_lo + t_hi - t */
    int bump_mode;              /* the local check's radial bump (bump_eps 0: none) */
    double bump_eps;
} loop_arc_t;
static void cheb_eval_memo(const cheb_arc_t *ca, double t, double p[2], double dp[2]);

/* Cubic Hermite value and slope at t on samples lo..hi (t ascending). */
static void arc_hermite(const gd_pmp_sample_t *smp, size_t lo, size_t hi, double t, double p[2],
                        double dp[2])
{
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (smp[mid].t <= t)
            lo = mid;
        else
            hi = mid;
    }
    const gd_pmp_sample_t *a = &smp[lo], *b = &smp[hi];
    double h = b->t - a->t;
    double s = h > 0 ? (t - a->t) / h : 0;
    s = fmin(1, fmax(0, s));
    double s2 = s * s, s3 = s2 * s;
    double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
           h11 = s3 - s2;
    /* d/dt = (1/h) d/ds */
    double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1, d01 = -6 * s2 + 6 * s,
           d11 = 3 * s2 - 2 * s;
    for (int k = 0; k < 2; k++) {
        p[k] = h00 * a->z[k] + h10 * h * a->u[k] + h01 * b->z[k] + h11 * h * b->u[k];
        dp[k] = h > 0 ? (d00 * a->z[k] + d01 * b->z[k]) / h + d10 * a->u[k] + d11 * b->u[k]
                      : a->u[k];
    }
}

static void loop_arc_eval(const void *data, double t, double phi[2], double dphi[2])
{
    const loop_arc_t *a = data;
    double tq = a->reversed ? a->s[a->lo].t + a->s[a->hi].t - t : t;
    double p[2], dp[2], sg = a->reversed ? -1 : 1;
    if (a->cheb)
        cheb_eval_memo(a->cheb, tq, p, dp);
    else
        arc_hermite(a->s, a->lo, a->hi, tq, p, dp);
    double r2 = p[0] * p[0] + p[1] * p[1];
    if (a->bump_eps != 0 && r2 > 0) {
        /* p f(psi), f = 1 + eps cos(2 mode (psi - pi/4)): it commutes with
         * the symmetry images (psi -> -pi/2 - psi, psi + pi, pi/2 - psi), so
         * bumping the quarter bumps the loop */
        double psi = atan2(p[1], p[0]), w = 2 * a->bump_mode * (psi - M_PI / 4);
        double f = 1 + a->bump_eps * cos(w), fpsi = -2 * a->bump_mode * a->bump_eps * sin(w);
        double psidot = (p[0] * dp[1] - p[1] * dp[0]) / r2;
        for (int k = 0; k < 2; k++) {
            dp[k] = dp[k] * f + p[k] * fpsi * psidot;
            p[k] *= f;
        }
    }
    for (int k = 0; k < 2; k++) {
        phi[k] = a->m[k][0] * p[0] + a->m[k][1] * p[1];
        dphi[k] = sg * (a->m[k][0] * dp[0] + a->m[k][1] * dp[1]);
    }
}

/* Chebyshev series of one quarter arc: phi(t) = sum c_k T_k(x), x the
 * arc's time mapped to [-1, 1]; dc the series of dphi/dx. */
#define CHEB_MAX 256
/* The series' values at the times already asked for: the exact
 * displacement and the local check's bumped loops sample the same
 * Chebyshev-Lobatto nodes of the same arcs (the bump is applied to the
 * value), so most evaluations repeat one; a repeat returns the stored
 * value, the same bits.  Direct-mapped on the time's bits. */
#define CHEB_MEMO_BITS 10
typedef struct {
    uint64_t key;               /* the time's bits; CHEB_MEMO_EMPTY: unused */
    double p[2], dp[2];
} cheb_memo_t;
#define CHEB_MEMO_EMPTY UINT64_MAX /* a NaN's bits: never a time's */

struct cheb_arc {
    double t0, t1;
    int n;                      /* coefficients per series */
    double c[2][CHEB_MAX + 1], dc[2][CHEB_MAX + 1];
    /* the same interleaved, [k] = {c[0][k], c[1][k], dc[0][k], dc[1][k]}:
     * one Clenshaw recurrence runs the four series side by side */
    double v[CHEB_MAX + 1][4];
    cheb_memo_t *memo;          /* 1 << CHEB_MEMO_BITS entries (arc_set_build) */
};

/* Two lanes of doubles: the four series' recurrences run as two pairs
 * (element-wise arithmetic, so each lane's bits are the scalar ones). */
typedef double cheb_pair_t __attribute__((vector_size(16)));

static void cheb_eval(const cheb_arc_t *ca, double t, double p[2], double dp[2])
{
    double x = (2 * t - ca->t0 - ca->t1) / (ca->t1 - ca->t0);
    x = fmin(1, fmax(-1, x));
    double x2 = 2 * x;
    cheb_pair_t b1[2] = {{0, 0}, {0, 0}}, b2[2] = {{0, 0}, {0, 0}};
    const cheb_pair_t x2v = {x2, x2}, xv = {x, x};
    for (int k = ca->n - 1; k >= 1; k--)
        for (int h = 0; h < 2; h++) {
            cheb_pair_t vk;
            memcpy(&vk, &ca->v[k][2 * h], sizeof vk);
            cheb_pair_t b0 = x2v * b1[h] - b2[h] + vk;
            b2[h] = b1[h];
            b1[h] = b0;
        }
    double r[4];
    for (int h = 0; h < 2; h++) {
        cheb_pair_t v0;
        memcpy(&v0, &ca->v[0][2 * h], sizeof v0);
        cheb_pair_t rh = xv * b1[h] - b2[h] + v0;
        r[2 * h] = rh[0];
        r[2 * h + 1] = rh[1];
    }
    double scale = 2 / (ca->t1 - ca->t0);
    p[0] = r[0];
    p[1] = r[1];
    dp[0] = r[2] * scale;
    dp[1] = r[3] * scale;
}

/* cheb_eval through the arc's memo (see cheb_memo_t). */
static void cheb_eval_memo(const cheb_arc_t *ca, double t, double p[2], double dp[2])
{
    uint64_t key;
    memcpy(&key, &t, sizeof key);
    cheb_memo_t *e = &ca->memo[(key * 0x9E3779B97F4A7C15ull) >> (64 - CHEB_MEMO_BITS)];
    if (e->key != key) {
        cheb_eval(ca, t, e->p, e->dp);
        e->key = key;
    }
    p[0] = e->p[0];
    p[1] = e->p[1];
    dp[0] = e->dp[0];
    dp[1] = e->dp[1];
}

/* Interpolate the arc's Hermite curve at n + 1 Chebyshev points (x_j =
 * cos(pi j / n), ends included so the junctions stay where they are);
 * *tail: the largest of the last four coefficients, relative to
 * 1 + max |phi|. */
static void cheb_fit(const gd_pmp_sample_t *smp, size_t lo, size_t hi, int n, cheb_arc_t *ca,
                     double *tail)
{
    double f[2][CHEB_MAX + 1], cs[2 * CHEB_MAX];
    double t0 = smp[lo].t, t1 = smp[hi].t, fmaxv = 0;
    ca->t0 = t0;
    ca->t1 = t1;
    ca->n = n + 1;
    for (int j = 0; j < 2 * n; j++)
        cs[j] = cos(M_PI * j / n);
    for (int j = 0; j <= n; j++) {
        double t = j == 0 ? t1 : j == n ? t0 : 0.5 * (t0 + t1) + 0.5 * (t1 - t0) * cs[j];
        double p[2], dp[2];
        arc_hermite(smp, lo, hi, t, p, dp);
        f[0][j] = p[0];
        f[1][j] = p[1];
        fmaxv = fmax(fmaxv, fmax(fabs(p[0]), fabs(p[1])));
    }
    for (int d = 0; d < 2; d++) {
        for (int k = 0; k <= n; k++) {
            double sum = 0.5 * (f[d][0] + (k % 2 ? -f[d][n] : f[d][n]));
            for (int j = 1, kj = k; j < n; j++, kj = (kj + k) % (2 * n))
                sum += f[d][j] * cs[kj];
            ca->c[d][k] = 2 * sum / n;
        }
        ca->c[d][0] *= 0.5;
        ca->c[d][n] *= 0.5;
        /* the derivative's series: d_{k-1} = d_{k+1} + 2 k c_k, d_0 halved */
        ca->dc[d][n] = 0;
        ca->dc[d][n - 1] = 2 * n * ca->c[d][n];
        for (int k = n - 1; k >= 1; k--)
            ca->dc[d][k - 1] = (k + 1 <= n ? ca->dc[d][k + 1] : 0) + 2 * k * ca->c[d][k];
        ca->dc[d][0] *= 0.5;
    }
    for (int k = 0; k <= n; k++) {
        ca->v[k][0] = ca->c[0][k];
        ca->v[k][1] = ca->c[1][k];
        ca->v[k][2] = ca->dc[0][k];
        ca->v[k][3] = ca->dc[1][k];
    }
    double tl = 0;
    for (int d = 0; d < 2; d++)
        for (int k = n - 3; k <= n; k++)
            tl = fmax(tl, fabs(ca->c[d][k]));
    *tail = tl / (1 + fmaxv);
}

/* The arc as a Chebyshev series, degree 16, 32, ... CHEB_MAX until its tail
 * is below CHEB_TAIL: the arc is analytic, so its coefficients fall
 * geometrically (default Purcell extremal, path length 2.8: 2e-4, 1e-6,
 * 2e-10, 3e-11 at 16 ... 128) down to the Hermite values' own error (~3e-11
 * there, where they level off).  0 when even CHEB_MAX leaves more than
 * CHEB_TAIL_MAX: the arc is then integrated on its Hermite curve. */
#define CHEB_TAIL 1e-10
#define CHEB_TAIL_MAX 1e-8
static int cheb_arc(const gd_pmp_sample_t *smp, size_t lo, size_t hi, cheb_arc_t *ca)
{
    double tail = INFINITY;
    for (int deg = 16; deg <= CHEB_MAX; deg *= 2) {
        cheb_fit(smp, lo, hi, deg, ca, &tail);
        if (tail < CHEB_TAIL)
            return 1;
    }
    return tail < CHEB_TAIL_MAX;
}

/* The sample range of each of the quarter's arcs: a junction is a repeated
 * time; arcs without length (none in practice) get lo = hi. */
static gd_status_t arc_ranges(const gd_pmp_quarter_t *q, size_t *lo, size_t *hi,
                              gd_error_t *err)
{
    size_t k = 0;
    lo[0] = 0;
    for (size_t i = 1; i < q->nsamples; i++) {
        if (q->samples[i].t != q->samples[i - 1].t)
            continue;
        if (k + 1 >= q->narcs)
            return gd_error_set(err, GD_ENOCONV, NULL,
                                "the quarter's record has more junctions than its %zu arcs",
                                q->narcs);
        hi[k++] = i - 1;
        lo[k] = i;
    }
    hi[k] = q->nsamples - 1;
    if (k + 1 != q->narcs)
        return gd_error_set(err, GD_ENOCONV, NULL,
                            "the quarter's record has %zu arcs, its arcs list %zu", k + 1,
                            q->narcs);
    return GD_OK;
}

/* The quarter's arcs, ready to integrate: sample ranges and series. */
typedef struct {
    size_t na, lo[GD_PMP_MAX_ARCS], hi[GD_PMP_MAX_ARCS];
    int use_cheb[GD_PMP_MAX_ARCS];
    int all_cheb;               /* every arc with length has its series */
    cheb_arc_t *cheb;
    cheb_memo_t *memo;          /* the series' memos, one block per arc */
} arc_set_t;

static void arc_set_free(arc_set_t *set)
{
    free(set->cheb);
    set->cheb = NULL;
    free(set->memo);
    set->memo = NULL;
}

static gd_status_t arc_set_build(const gd_pmp_quarter_t *q, arc_set_t *set, gd_error_t *err)
{
    memset(set, 0, sizeof *set);
    set->na = q->narcs;
    if (set->na == 0 || set->na > GD_PMP_MAX_ARCS || q->nsamples < 2)
        return gd_error_set(err, GD_ENOCONV, NULL, "the quarter has no dense record");
    gd_status_t st = arc_ranges(q, set->lo, set->hi, err);
    if (st != GD_OK)
        return st;
    set->cheb = malloc(set->na * sizeof *set->cheb);
    if (!set->cheb)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    size_t nmemo = set->na << CHEB_MEMO_BITS;
    set->memo = malloc(nmemo * sizeof *set->memo);
    if (!set->memo)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    for (size_t i = 0; i < nmemo; i++)
        set->memo[i].key = CHEB_MEMO_EMPTY;
    set->all_cheb = 1;
    for (size_t k = 0; k < set->na; k++) {
        int has_length = q->samples[set->hi[k]].t > q->samples[set->lo[k]].t;
        set->use_cheb[k] = has_length && cheb_arc(q->samples, set->lo[k], set->hi[k],
                                                  &set->cheb[k]);
        set->cheb[k].memo = set->memo + (k << CHEB_MEMO_BITS);
        if (has_length && !set->use_cheb[k])
            set->all_cheb = 0;
    }
    return GD_OK;
}

/* Exact displacement along the quarter's arcs (see above), each point bumped
 * by (bump_mode, bump_eps) (eps 0: none): whole = 1 the loop in direction
 * dir (the quarter's arcs and their images); whole = 0 the quarter alone,
 * and the loop's (4 x1, 0, 0) from the assembly, negated for the
 * counter-clockwise loop (the same curve backwards). */
static gd_status_t arcs_displacement(const gd_model_t *model, const gd_pmp_quarter_t *q,
                                     const arc_set_t *set, gd_direction_t dir, int whole,
                                     int bump_mode, double bump_eps, const gd_disp_tol_t *tol,
                                     const gd_budget_t *budget, double g[3], gd_error_t *err)
{
    size_t na = set->na;
    static const double maps[4][2][2] = {
        {{1, 0}, {0, 1}}, {{0, -1}, {-1, 0}}, {{-1, 0}, {0, -1}}, {{0, 1}, {1, 0}}};
    loop_arc_t *la = malloc(4 * na * sizeof *la);
    gd_disp_arc_t *da = malloc(4 * na * sizeof *da);
    if (!la || !da) {
        free(la);
        free(da);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    }
    size_t n = 0;
    for (int piece = 0; piece < (whole ? 4 : 1); piece++) {
        int backwards = piece % 2; /* Q2 and Q4 run the quarter backwards */
        for (size_t j = 0; j < na; j++) {
            size_t k = backwards ? na - 1 - j : j;
            if (!(q->samples[set->hi[k]].t > q->samples[set->lo[k]].t))
                continue;
            loop_arc_t *a = &la[n];
            a->s = q->samples;
            a->lo = set->lo[k];
            a->hi = set->hi[k];
            a->cheb = set->use_cheb[k] ? &set->cheb[k] : NULL;
            memcpy(a->m, maps[piece], sizeof a->m);
            a->reversed = backwards;
            a->bump_mode = bump_mode;
            a->bump_eps = bump_eps;
            n++;
        }
    }
    if (n == 0) {
        free(la);
        free(da);
        return gd_error_set(err, GD_ENOCONV, NULL, "the quarter's arcs have no length");
    }
    if (whole && dir == GD_DIR_CCW) {
        /* the same loop backwards: arcs in reverse order, each reversed */
        for (size_t i = 0, j = n - 1; i < j; i++, j--) {
            loop_arc_t t = la[i];
            la[i] = la[j];
            la[j] = t;
        }
        for (size_t i = 0; i < n; i++)
            la[i].reversed = !la[i].reversed;
    }
    for (size_t i = 0; i < n; i++)
        da[i] = (gd_disp_arc_t){q->samples[la[i].lo].t, q->samples[la[i].hi].t, loop_arc_eval,
                                &la[i], la[i].cheb != NULL};
    gd_status_t st = gd_displacement_exact_arcs(model, NULL, da, n, tol, budget, g, NULL, err);
    if (st == GD_OK && !whole) {
        g[0] *= dir == GD_DIR_CW ? 4 : -4;
        g[1] = g[2] = 0;
    }
    free(la);
    free(da);
    return st;
}

/* Symmetric radial bumps phi (1 + eps cos(2k(psi - pi/4))), clipped to the
 * bound: they keep the loop's symmetry and its start on the diagonal.  Each
 * dx compares two loops of the same representation, so its errors cancel
 * except the integrator's.  Every polyline vertex is a restart of the exact
 * integrator, so by default the loops are represented more cheaply, each
 * way shown to reproduce the check on the reported polyline
 * (tests/test_pmp.c):
 *  - when no bump is clipped, by the extremal's own arcs (the Chebyshev
 *    series above), each point bumped: the bump commutes with the symmetry
 *    images, so a bumped loop is the assembly of its bumped quarter and
 *    moves by (4 x1, 0, 0); only the quarter is integrated (dx within
 *    3.4e-10 of the 512-vertex check).  Used when every arc has its series
 *    and the quarter's 4 x1 reproduces the reported x to 1e-9 (1 + |x|);
 *    otherwise
 *  - a smooth loop (spline, no clipping) by the Fourier series fitted to its
 *    vertices, which are uniform in path length (one smooth segment; dx
 *    within 1e-10 of the 512-vertex check).  Used only when the spectrum
 *    beyond GD_PMP_CHECK_HARMONICS is negligible and the series reproduces
 *    the reported x to 1e-9 (1 + |x|); otherwise
 *  - a spline loop is resampled to check_points vertices when it has more
 *    (x converges as h^4: dx within 2e-10 at 256);
 *  - a linear loop (bound arcs; it converges as h^2, so it keeps its own
 *    vertices) is checked on its first half, (a, a) -> (-a, -a), closed by
 *    the diagonal chord.  The half moves by (2 x1, 2 y1, 0) (assembly
 *    above) and along the diagonal the diagonal mirror P leaves phi and
 *    phi' fixed, so A(phi) phi' = diag(-1, 1, -1) A(phi) phi': the chord is
 *    a pure y translation and the closed half moves by exactly x / 2.  The
 *    bumps and the clipping are symmetric, so this holds for every
 *    perturbed loop too.  (A spline through the half would round the chord
 *    off.) */
#define CHECK_BUMP 0.01        /* relative amplitude eps of the bumps */
/* dx allowed above 0, relative to 1 + |x|: four times the exact
 * integration's error bound of 1e-9 (1 + |g|) (displacement.h), for the
 * two integrations a dx compares, with a margin */
#define CHECK_NOISE 4e-9
#define FOURIER_TAIL_MAX 1e-7  /* spectrum beyond the harmonics, relative to max |phi| */
#define FOURIER_MATCH 1e-9     /* the series' x against the reported x, relative to 1 + |x| */

typedef struct {
    const gd_model_t *model;
    const gd_disp_tol_t *tol;
    gd_budget_t budget;        /* quiet: local_check reports per perturbation */
    gd_interp_t interp;
    double scale;              /* 2 on a half loop */
    int harmonics;             /* > 0: the Fourier series of the vertices */
    size_t n;
    double *ct, *st;           /* cos, sin (2 pi j / n) */
    const gd_pmp_quarter_t *q; /* arcs: the quarter, its arcs, the loop's direction */
    arc_set_t *arcs;
    gd_direction_t dir;
} check_t;

/* Coefficient m of the vertices' discrete Fourier series. */
static void dft_term(const check_t *c, const double (*p)[2], int k, int m, double *a, double *b)
{
    double ca = 0, sa = 0;
    size_t j = 0;
    for (size_t i = 0; i < c->n; i++) {
        ca += p[i][k] * c->ct[j];
        sa += p[i][k] * c->st[j];
        j += (size_t)m;
        if (j >= c->n)
            j -= c->n;
    }
    *a = 2 * ca / (double)c->n;
    *b = 2 * sa / (double)c->n;
}

static gd_status_t check_x(const check_t *c, const double (*p)[2], size_t n, double *x,
                           gd_error_t *err)
{
    double g[3];
    gd_status_t st;
    if (c->harmonics > 0) {
        gd_fourier_series_t f[2];
        memset(f, 0, sizeof f);
        for (int k = 0; k < 2; k++) {
            double a0 = 0;
            for (size_t i = 0; i < c->n; i++)
                a0 += p[i][k];
            f[k].a0 = a0 / (double)c->n;
            f[k].n = c->harmonics;
            for (int m = 1; m <= c->harmonics; m++)
                dft_term(c, p, k, m, &f[k].cos_k[m - 1], &f[k].sin_k[m - 1]);
        }
        gd_gait_t gait;
        memset(&gait, 0, sizeof gait);
        st = gd_gait_fourier(&gait, &f[0], &f[1], err);
        if (st == GD_OK)
            st = gd_displacement_exact(c->model, NULL, &gait, c->tol, &c->budget, g, NULL, NULL,
                                       0, err);
        gd_gait_free(&gait);
    } else {
        st = exact_of_points(c->model, p, n, c->interp, c->tol, &c->budget, g, err);
    }
    *x = c->scale * g[0];
    return st;
}

/* Try the Fourier representation of a smooth loop (see above); 1 if used. */
static gd_status_t try_fourier(check_t *c, const gd_pmp_solution_t *sol, double bound,
                               double eps, double *x_base, int *used, gd_error_t *err)
{
    *used = 0;
    const int h = GD_PMP_CHECK_HARMONICS;
    size_t n = sol->npoints;
    if (sol->interpolation != GD_INTERP_SPLINE || sol->quarter.narcs != 1 ||
        n < (size_t)(4 * h) || n % 2)
        return GD_OK;
    double rmax = 0;
    for (size_t i = 0; i < n; i++)
        rmax = fmax(rmax, fmax(fabs(sol->points[i][0]), fabs(sol->points[i][1])));
    if (bound > 0 && !(rmax * (1 + eps) < bound))
        return GD_OK; /* clipping would put corners into the perturbed loops */
    c->ct = malloc(n * sizeof *c->ct);
    c->st = malloc(n * sizeof *c->st);
    if (!c->ct || !c->st)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    for (size_t j = 0; j < n; j++) {
        c->ct[j] = cos(2 * M_PI * (double)j / (double)n);
        c->st[j] = sin(2 * M_PI * (double)j / (double)n);
    }
    c->n = n;
    const double (*p)[2] = (const double (*)[2])sol->points;
    /* shape error of the truncation: the spectrum beyond h, below Nyquist
     * (up to 8 h: a smooth loop's spectrum has long decayed there, and the
     * cost stays O(n h) for the largest requests) */
    double tail = 0;
    int mmax = (int)(n / 2) - 1 < 8 * h ? (int)(n / 2) - 1 : 8 * h;
    for (int k = 0; k < 2; k++)
        for (int m = h + 1; m <= mmax; m++) {
            double a, b;
            dft_term(c, p, k, m, &a, &b);
            tail += a * a + b * b;
        }
    if (!(sqrt(tail) < FOURIER_TAIL_MAX * rmax))
        return GD_OK;
    c->harmonics = h;
    c->interp = GD_INTERP_SPLINE;
    c->scale = 1;
    double x;
    gd_status_t st = check_x(c, p, n, &x, err);
    if (st != GD_OK)
        return st;
    if (fabs(x - sol->displacement[0]) < FOURIER_MATCH * (1 + fabs(sol->displacement[0]))) {
        *x_base = x;
        *used = 1;
    } else {
        c->harmonics = 0; /* the reported x is not reproduced: keep the polyline */
    }
    return GD_OK;
}

/* Try the quarter's own arcs (see the comment above; set: the arcs the
 * exact displacement followed, with their series and memos): every arc has
 * its series, no bump is clipped, and the quarter's 4 x1 along them
 * reproduces the reported x; 1 if used. */
static gd_status_t try_arcs(check_t *c, const gd_pmp_solution_t *sol, arc_set_t *set,
                            double bound, double eps, double *x_base, int *used,
                            gd_error_t *err)
{
    *used = 0;
    double rmax = 0;
    for (size_t i = 0; i < sol->npoints; i++)
        rmax = fmax(rmax, fmax(fabs(sol->points[i][0]), fabs(sol->points[i][1])));
    if (bound > 0 && !(rmax * (1 + eps) < bound))
        return GD_OK; /* clipping would put kinks inside the arcs */
    gd_status_t st = GD_OK;
    double g[3];
    if (set->all_cheb)
        st = arcs_displacement(c->model, &sol->quarter, set, sol->direction, 0, 0, 0, c->tol,
                               &c->budget, g, err);
    if (st == GD_OK && set->all_cheb &&
        fabs(g[0] - sol->displacement[0]) < FOURIER_MATCH * (1 + fabs(sol->displacement[0]))) {
        c->q = &sol->quarter;
        c->arcs = set;
        c->dir = sol->direction;
        *x_base = g[0];
        *used = 1;
    }
    return st;
}

static gd_status_t local_check(const gd_model_t *model, const gd_pmp_req_t *req,
                               gd_pmp_solution_t *sol, arc_set_t *set,
                               const gd_budget_t *budget, gd_error_t *err)
{
    gd_pmp_local_check_t *lc = &sol->local;
    const double eps = CHECK_BUMP;
    int cp = req->check_points > 0 ? req->check_points : GD_PMP_CHECK_POINTS;
    double (*base)[2] = sol->points;
    check_t c = {model, &req->disp_tol, gd_budget_quiet(budget), sol->interpolation, 1, 0,
                 sol->npoints, NULL, NULL, NULL, NULL, sol->direction};
    gd_status_t st = GD_OK;
    int fourier = 0, arcs = 0;
    lc->x_base = sol->displacement[0];
    lc->representation = GD_PMP_CHECK_POLYLINE;
    lc->harmonics = 0;
    if (req->check_mode == GD_PMP_CHECK_AUTO || req->check_mode == GD_PMP_CHECK_ARCS)
        st = try_arcs(&c, sol, set, req->bound, eps, &lc->x_base, &arcs, err);
    if (st == GD_OK && !arcs &&
        (req->check_mode == GD_PMP_CHECK_AUTO || req->check_mode == GD_PMP_CHECK_FOURIER))
        st = try_fourier(&c, sol, req->bound, eps, &lc->x_base, &fourier, err);
    if (st == GD_OK && arcs) {
        lc->representation = GD_PMP_CHECK_ARCS;
        c.n = 0;
    } else if (st == GD_OK && fourier) {
        lc->representation = GD_PMP_CHECK_FOURIER;
        lc->harmonics = c.harmonics;
    } else if (st == GD_OK && req->check_mode != GD_PMP_CHECK_POLYLINE &&
               sol->interpolation == GD_INTERP_SPLINE && cp < req->points) {
        st = loop_points(&sol->quarter, cp, sol->direction, &base, &c.n, err);
        lc->representation = GD_PMP_CHECK_RESAMPLED;
    } else if (st == GD_OK && req->check_mode != GD_PMP_CHECK_POLYLINE &&
               sol->interpolation == GD_INTERP_LINEAR && c.n % 4 == 0 &&
               base[0][0] == base[0][1] && base[c.n / 2][0] == -base[0][0] &&
               base[c.n / 2][1] == -base[0][1]) {
        c.n = c.n / 2 + 1; /* vertices 0 .. 2M: (a, a) -> (-a, -a); the closure is the chord */
        c.scale = 2;
        lc->representation = GD_PMP_CHECK_HALF_LOOP;
    }
    /* the base x in the bumps' own representation (the reported
     * displacement follows the arcs themselves, not the polyline) */
    if (st == GD_OK && !fourier && !arcs)
        st = check_x(&c, (const double (*)[2])base, c.n, &lc->x_base, err);
    lc->npoints = c.n;
    double (*pp)[2] = st == GD_OK && !arcs ? malloc(c.n * sizeof *pp) : NULL;
    if (st == GD_OK && !arcs && !pp)
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    lc->tolerance = CHECK_NOISE * (1 + fabs(sol->displacement[0]));
    lc->max_dx = -INFINITY;
    lc->passed = 1;
    int n = 0;
    for (int mode = 0; mode < GD_PMP_NPERTURB / 2 && st == GD_OK; mode++) {
        for (int sg = -1; sg <= 1 && st == GD_OK; sg += 2) {
            gd_budget_progress(budget, (double)n / GD_PMP_NPERTURB, "check");
            double e = sg * eps, x = NAN;
            if (arcs) {
                double g[3];
                st = arcs_displacement(model, c.q, c.arcs, c.dir, 0, mode, e, c.tol, &c.budget,
                                       g, err);
                x = g[0];
            }
            size_t w = 0;
            for (size_t i = 0; !arcs && i < c.n; i++) {
                double psi = atan2(base[i][1], base[i][0]);
                double f = 1 + e * cos(2 * mode * (psi - M_PI / 4));
                for (int k = 0; k < 2; k++) {
                    double v = base[i][k] * f;
                    if (req->bound > 0)
                        v = fmax(-req->bound, fmin(req->bound, v));
                    pp[w][k] = v;
                }
                /* clipping can merge neighbours at a corner of the bounds: a
                 * repeated vertex is no part of the curve (the Fourier
                 * representation is never clipped, see try_fourier) */
                if (c.harmonics > 0 || w == 0 || pp[w][0] != pp[w - 1][0] ||
                    pp[w][1] != pp[w - 1][1])
                    w++;
            }
            if (!arcs)
                st = check_x(&c, (const double (*)[2])pp, w, &x, err);
            if (st != GD_OK)
                break;
            double dx = x - lc->x_base;
            lc->p[n].mode = mode;
            lc->p[n].eps = e;
            lc->p[n].dx = dx;
            n++;
            if (dx > lc->max_dx)
                lc->max_dx = dx;
            if (dx > lc->tolerance)
                lc->passed = 0;
        }
    }
    free(pp);
    free(c.ct);
    free(c.st);
    if (base != sol->points)
        free(base);
    if (st != GD_OK)
        return st;
    lc->done = 1;
    return GD_OK;
}

static gd_status_t build_solution(const gd_model_t *model, const gd_pmp_req_t *req,
                                  gd_pmp_integrator_t *it, const gd_pmp_opts_t *opts, double a,
                                  const gd_budget_t *budget, gd_pmp_solution_t *sol, long *count,
                                  gd_error_t *err)
{
    memset(sol, 0, sizeof *sol);
    sol->best_index = -1;
    gd_budget_progress(budget, 0.0, "reintegrate");
    gd_budget_t quiet = gd_budget_quiet(budget);
    gd_status_t st = gd_pmp_quarter(it, model, opts, a, 1, &quiet, &sol->quarter, err);
    (*count)++;
    if (st != GD_OK)
        return st;
    gd_pmp_quarter_t *q = &sol->quarter;
    if (q->outcome != GD_PMP_OK || q->nsamples < 2)
        return gd_error_set(err, GD_ENOCONV, NULL, "the refined quarter failed: %s", q->message);
    sol->phi1_0 = a;
    sol->goal = opts->goal < 0 ? -1 : 1;
    double x1 = q->z_f[6];
    sol->direction = x1 >= 0 ? GD_DIR_CW : GD_DIR_CCW;
    sol->displacement_quarter[0] = 4 * fabs(x1);
    sol->displacement_quarter[1] = 0;
    sol->displacement_quarter[2] = 0;
    sol->path_length = 4 * q->t_f;
    int on_bound = 0;
    for (size_t i = 0; i < q->narcs; i++)
        on_bound |= q->arcs[i].kind == GD_PMP_ARC_ON_BOUND;
    /* kinks at bound entry/exit: a spline would ring there */
    sol->interpolation = on_bound ? GD_INTERP_LINEAR : GD_INTERP_SPLINE;
    if ((st = loop_points(q, req->points, sol->direction, &sol->points, &sol->npoints, err)) !=
        GD_OK)
        return st;
    /* the exact displacement of the loop along the quarter's arcs and
     * their images; the local check follows the same arcs (one set: their
     * series and memos are shared) */
    arc_set_t set;
    st = arc_set_build(q, &set, err);
    if (st == GD_OK)
        st = arcs_displacement(model, q, &set, sol->direction, 1, 0, 0, &req->disp_tol, &quiet,
                               sol->displacement, err);
    gd_budget_t check = gd_budget_span(budget, REINTEGRATE_SHARE, 1.0);
    if (st == GD_OK && req->local_check)
        st = local_check(model, req, sol, &set, &check, err);
    arc_set_free(&set);
    return st;
}


/* Contiguous scan samples with the same failure -> one failure record. */
static void scan_failures(gd_pmp_result_t *res, int goal, const double *phi, const int *outc,
                          const gd_pmp_quarter_t *qs, int n)
{
    for (int i = 0; i < n;) {
        if (outc[i] == GD_PMP_OK) {
            i++;
            continue;
        }
        int j = i, best = i;
        while (j + 1 < n && outc[j + 1] == outc[i])
            j++;
        for (int k = i; k <= j; k++)
            if (qs[k].tangent_min < qs[best].tangent_min)
                best = k;
        const gd_pmp_quarter_t *q = &qs[best];
        int tangent = outc[i] == GD_PMP_TANGENT_UNDEFINED || outc[i] == GD_PMP_INTEGRATOR;
        gd_pmp_failure_t *f = add_failure(res, outc[i], goal, phi[i], phi[j],
                                          tangent ? q->tangent_min_at : q->where, q->tangent_min);
        if (f) {
            f->near[0] = q->tangent_min_at[0];
            f->near[1] = q->tangent_min_at[1];
            f->near_ratio = q->tangent_min;
        }
        if (f)
            snprintf(f->message, sizeof f->message,
                     "%sfor phi1(0) in [%.4f, %.4f] (%d of the scanned starts) no extremal: %.150s; "
                     "closest approach to A = B = 0: sqrt(A^2+B^2) = %.2g of its arc maximum "
                     "at (%.4f, %.4f)",
                     goal_text(goal), phi[i], phi[j], j - i + 1, q->message, q->tangent_min,
                     q->tangent_min_at[0], q->tangent_min_at[1]);
        i = j + 1;
    }
}

typedef struct {
    double a;
    int goal;
    int corner;        /* corner-start family: a is the lambda3 excess */
} root_t;

/* D_theta on the diagonal: lambda3(0) = Psi(lambda3 = 0) / D_theta has a
 * pole where it vanishes, and the residual changes sign through infinity. */
static gd_status_t dtheta_fn(void *data, double a, double *f, gd_error_t *err)
{
    gd_pmp_local_t l;
    const double phi[2] = {a, a};
    gd_status_t st = gd_pmp_local(data, phi, 0, 0, &l, err);
    *f = l.curv[2];
    return st;
}

/* A root finder's GD_ELIMIT is its iteration cap unless the budget ran out
 * (and GD_ECANCELLED always is the budget): 1 with *st and err set then. */
static int budget_stopped(const gd_budget_t *budget, gd_status_t rs, const char *what,
                          gd_error_t *err, gd_status_t *st)
{
    if (rs != GD_ELIMIT && rs != GD_ECANCELLED)
        return 0;
    *st = gd_budget_check(budget, what, err);
    return *st != GD_OK;
}

/* A status that ends the whole search rather than one start's attempt. */
static int search_fatal(gd_status_t rs)
{
    return rs == GD_ELIMIT || rs == GD_ECANCELLED || rs == GD_ENOMEM;
}

#define MAX_POLES 16
#define CORNER_EDGE_STEPS 16  /* bisections toward a failing neighbour (2^-16 of a grid step) */
#define PMP_BRENT_MAX_ITER 200 /* Brent on the shooting residual and on D_theta's poles */
#define PMP_POLE_XTOL 1e-12    /* rad: where D_theta vanishes on the diagonal */
/* Two diagonal starts closer than this (rad) are one extremal: refined
 * roots of the same sign change found from both goals or twice. */
#define PMP_SAME_START 1e-7
/* A scan residual above this many times the scan's rtol (scaled by
 * 1 + |lambda3(0)|) keeps its sign at any tighter tolerance. */
#define SCAN_SIGN_SURE 1e3
/* The scan's atol relative to its rtol. */
#define SCAN_ATOL_RATIO 1e-2
/* The residual-jump test (residual_jumps): slope x tolerance with this
 * margin, plus this many times rtol of integration noise. */
#define JUMP_SLOPE_MARGIN 10
#define JUMP_NOISE 1e3
/* Outer links equal to this relative tolerance have the symmetries. */
#define EQUAL_LINKS_RTOL 1e-12

/* The scan only needs signs: a looser tolerance; the refinement
 * re-evaluates its bracket at the requested one. */
static void scan_tolerances(const gd_pmp_req_t *req, gd_pmp_opts_t *o)
{
    o->rtol = fmax(req->rtol, GD_PMP_SCAN_RTOL);
    o->atol = fmax(req->atol, GD_PMP_SCAN_RTOL * SCAN_ATOL_RATIO);
}

/* Whether a refined sign change of the residual on [lo, hi] (values flo,
 * fhi, froot at the refined point) is a jump across zero rather than a
 * root.  Continuous: |r| ~ slope x tolerance (+ integration noise) at the
 * refined root; a jump across zero leaves |r| ~ half the jump, which the
 * bracket's slope times the tolerance never reaches. */
static int residual_jumps(const gd_pmp_req_t *req, double lo, double hi, double flo, double fhi,
                          double froot)
{
    double slope = fabs(fhi - flo) / (hi - lo);
    double allowed = JUMP_SLOPE_MARGIN * slope * req->phi_tol +
                     JUMP_NOISE * req->rtol * (1 + fabs(flo) + fabs(fhi));
    return fabs(froot) > allowed;
}

/* The search: what every step reads and writes. */
typedef struct {
    const gd_model_t *model;
    const gd_pmp_req_t *req;
    const gd_budget_t *budget;  /* the caller's: progress, and the check after a root finder */
    gd_pmp_result_t *res;
    gd_pmp_integrator_t *it;
    gd_pmp_quarter_t *qs;       /* the scan's quarters (of the goal being searched) */
    shoot_t sh;                 /* quarters for the root finders, with a quiet budget */
    root_t roots[GD_PMP_MAX_SOLUTIONS];
    int nroots;
    double poles[MAX_POLES];    /* of lambda3(0), on the diagonal */
    int npoles;
} search_t;

/* One goal of the search (a direction of the bounded case, or the only one). */
typedef struct {
    int index;                  /* 0 or 1: its rows of the scan arrays */
    int goal;                   /* +1 / -1 (gd_pmp_opts_t.goal) */
    int fgoal;                  /* as failures report it: 0 when unbounded */
    double *r;                  /* scan residuals (NAN where the quarter failed) */
    int *oc;                    /* scan outcomes */
    gd_budget_t span;           /* this goal's part of the progress */
    int found;                  /* sign changes refined to an extremal */
} goal_t;

static void add_root(search_t *s, goal_t *g, double a, int corner)
{
    g->found++;
    if (s->nroots < GD_PMP_MAX_SOLUTIONS) {
        s->roots[s->nroots].a = a;
        s->roots[s->nroots].goal = g->goal;
        s->roots[s->nroots].corner = corner;
        s->nroots++;
    }
}

/* ---- scan: one quarter per start on an even grid of phi1(0) ---- */

static gd_status_t scan(search_t *s, goal_t *g, gd_error_t *err)
{
    const gd_pmp_req_t *req = s->req;
    gd_pmp_result_t *res = s->res;
    int n = req->samples;
    double lo = req->phi1_0[0], hi = req->phi1_0[1];
    gd_pmp_opts_t scan_opts = s->sh.opts;
    scan_tolerances(req, &scan_opts);
    gd_status_t st = GD_OK;
    for (int i = 0; i < n && st == GD_OK; i++) {
        double a = lo + (hi - lo) * i / (n - 1);
        res->scan_phi[i] = a;
        gd_budget_progress(&g->span, SCAN_SHARE * i / n, "scan");
        st = gd_pmp_quarter(s->it, s->model, &scan_opts, a, 0, &s->sh.budget, &s->qs[i], err);
        res->quarters++;
        g->oc[i] = s->qs[i].outcome;
        res->scan_lambda3_0[i] = s->qs[i].lambda3_0;
        g->r[i] = s->qs[i].outcome == GD_PMP_OK ? s->qs[i].residual : NAN;
    }
    return st;
}

/* Where D_theta changes sign between scanned starts: the poles of
 * lambda3(0), each reported once (they do not depend on the goal). */
static gd_status_t find_poles(search_t *s, gd_error_t *err)
{
    gd_pmp_result_t *res = s->res;
    const double *phi = res->scan_phi;
    gd_status_t st = GD_OK;
    for (int i = 0; i + 1 < s->req->samples && s->npoles < MAX_POLES; i++) {
        double d0 = s->qs[i].dtheta_0, d1 = s->qs[i + 1].dtheta_0;
        if (!((d0 < 0 && d1 > 0) || (d0 > 0 && d1 < 0)))
            continue;
        gd_error_t e;
        gd_error_init(&e);
        double p = NAN;
        gd_status_t ps = gd_root_brent(dtheta_fn, (void *)s->model, phi[i], phi[i + 1], d0, d1,
                                       PMP_POLE_XTOL, PMP_BRENT_MAX_ITER, &s->sh.budget, &p,
                                       NULL, &e);
        if (budget_stopped(s->budget, ps, "the scan", err, &st))
            return st;
        if (ps != GD_OK)
            p = 0.5 * (phi[i] + phi[i + 1]);
        s->poles[s->npoles++] = p;
        double w[2] = {p, p};
        gd_pmp_failure_t *f = add_failure(res, GD_PMP_START_SINGULAR, 0, phi[i], phi[i + 1], w, 0);
        if (f)
            snprintf(f->message, sizeof f->message,
                     "the rotational curvature D_theta vanishes on the diagonal at "
                     "phi1(0) = %.8f: lambda3(0) = Psi/D_theta has a pole there and the "
                     "residual changes sign through infinity (no extremal starts there)",
                     p);
    }
    return st;
}

/* ---- bracket and refine: sign changes of the scan's residual ---- */

/* Whether scan interval [i, i + 1] brackets a sign change worth refining:
 * both ends reach the anti-diagonal, the signs differ (a zero belongs to
 * the bracket on its left) and no pole of lambda3(0) lies between. */
static int is_bracket(const search_t *s, const goal_t *g, int i)
{
    const double *r = g->r, *phi = s->res->scan_phi;
    if (g->oc[i] != GD_PMP_OK || g->oc[i + 1] != GD_PMP_OK)
        return 0;
    if (r[i] == 0 && i > 0)
        return 0; /* taken as the right end of the previous bracket */
    if ((r[i] > 0) == (r[i + 1] > 0) && r[i] != 0 && r[i + 1] != 0)
        return 0;
    for (int k = 0; k < s->npoles; k++)
        if (s->poles[k] > phi[i] && s->poles[k] < phi[i + 1])
            return 0; /* a sign change through the pole of lambda3(0), reported already */
    return 1;
}

/* Refine the bracket [i, i + 1] at the requested tolerance: an extremal
 * (a root), a failing start met on the way, or a jump (failures). */
static gd_status_t refine_bracket(search_t *s, goal_t *g, int i, gd_error_t *err)
{
    const gd_pmp_req_t *req = s->req;
    gd_pmp_result_t *res = s->res;
    const double a0 = res->scan_phi[i], a1 = res->scan_phi[i + 1];
    gd_error_t e;
    gd_error_init(&e);
    double root = NAN, froot = NAN;
    s->sh.failed = 0;
    /* a scan value far above the scan's integration error keeps its sign
     * at the requested tolerance; only small ones are redone */
    double fa = g->r[i], fb = g->r[i + 1];
    gd_status_t rs = GD_OK, st = GD_OK;
    if (!(fabs(fa) > SCAN_SIGN_SURE * GD_PMP_SCAN_RTOL * (1 + fabs(s->qs[i].lambda3_0))))
        rs = residual_fn(&s->sh, a0, &fa, &e);
    if (rs == GD_OK &&
        !(fabs(fb) > SCAN_SIGN_SURE * GD_PMP_SCAN_RTOL * (1 + fabs(s->qs[i + 1].lambda3_0))))
        rs = residual_fn(&s->sh, a1, &fb, &e);
    if (rs == GD_OK && (fa > 0) == (fb > 0) && fa != 0 && fb != 0)
        return GD_OK; /* the sign change was below the scan's accuracy */
    gd_budget_progress(&g->span, SCAN_SHARE + BRACKET_SHARE * (i + 0.5) / (req->samples - 1),
                       "refine");
    if (rs == GD_OK)
        rs = gd_root_brent(residual_fn, &s->sh, a0, a1, fa, fb, req->phi_tol, PMP_BRENT_MAX_ITER,
                           &s->sh.budget, &root, &froot, &e);
    if (budget_stopped(s->budget, rs, "the shooting", err, &st))
        return st;
    if (rs != GD_OK) {
        gd_pmp_failure_t *f = add_failure(res, s->sh.failed ? s->sh.q.outcome : GD_PMP_INTEGRATOR,
                                          g->fgoal, a0, a1, s->sh.failed ? s->sh.q.where : NULL,
                                          NAN);
        if (f)
            snprintf(f->message, sizeof f->message,
                     "%sthe residual changes sign on [%.4f, %.4f] but the refinement "
                     "met a failing start: %.150s",
                     goal_text(g->fgoal), a0, a1, e.text);
        return GD_OK;
    }
    if (residual_jumps(req, a0, a1, fa, fb, froot)) {
        double w[2] = {root, root};
        gd_pmp_failure_t *f = add_failure(res, GD_PMP_DISCONTINUITY, g->fgoal, root, root, w,
                                          froot);
        if (f)
            snprintf(f->message, sizeof f->message,
                     "%sthe residual lambda3(t_f) jumps across zero at phi1(0) = %.10f "
                     "(|lambda3(t_f)| = %.3g there): not an extremal",
                     goal_text(g->fgoal), root, fabs(froot));
        return GD_OK;
    }
    add_root(s, g, root, 0);
    return GD_OK;
}

static gd_status_t bracket_and_refine(search_t *s, goal_t *g, gd_error_t *err)
{
    int n = s->req->samples;
    gd_status_t st = GD_OK;
    for (int i = 0; i + 1 < n && st == GD_OK; i++) {
        gd_budget_progress(&g->span, SCAN_SHARE + BRACKET_SHARE * i / (n - 1), "bracket");
        if (is_bracket(s, g, i))
            st = refine_bracket(s, g, i, err);
    }
    gd_budget_progress(&g->span, SCAN_SHARE + BRACKET_SHARE, "refine");
    return st;
}

/* ---- the corner family (bounded) ----
 *
 * The gait crosses the diagonal at the corner (b, b) of the bounds and
 * starts along phi1 = b; the unknown is how far lambda3(0) exceeds its
 * singular-start value Psi/D_theta at (b, b) (the family continues the
 * diagonal one at a = b).  Excess scanned on s tau / (1 - tau), tau
 * uniform, s = max(1, |Psi/D_theta|): lambda3 = y - y(t_f) is bounded by the
 * swimmer's y excursion, so the roots sit at an excess near |Psi/D_theta|,
 * which has a pole where D_theta(b, b) = 0 (b = pi for Purcell and the
 * perfect fluid).  An unscaled range (up to 24) missed the perfect-fluid
 * eta = 1/3 reversed gait at b = 3.1 .. 3.4 (root at an excess of 31 for
 * b = 3.2). */

typedef struct {
    double *ex, *r;             /* scanned excesses and their residuals */
    int *ok;                    /* the quarter reached the anti-diagonal */
} corner_scan_t;

/* s = max(1, |Psi/D_theta|) at (b, b) */
static gd_status_t corner_scale(const search_t *s, double *scale, gd_error_t *err)
{
    gd_pmp_local_t l;
    const double corner[2] = {s->req->bound, s->req->bound};
    *scale = 1;
    gd_status_t st = gd_pmp_local(s->model, corner, 0, 0, &l, err);
    if (st != GD_OK)
        return st;
    double l3 = l.psi / l.curv[2];
    if (isfinite(l3) && fabs(l3) > 1)
        *scale = fabs(l3);
    return GD_OK;
}

/* Scan the excess; contiguous failing excesses of one kind -> one failure
 * record. */
static gd_status_t corner_scan(search_t *s, goal_t *g, double scale, corner_scan_t *c,
                               gd_error_t *err)
{
    const gd_pmp_req_t *req = s->req;
    shoot_t *sh = &s->sh;
    int n = req->samples, run_kind = -1, run_lo = 0;
    char run_msg[160] = "";
    double run_where[2] = {NAN, NAN};
    for (int i = 0; i <= n; i++) {
        int kind = GD_PMP_OK;
        if (i < n) {
            double tau = (i + 1.0) / (n + 1.0);
            c->ex[i] = scale * tau / (1 - tau);
            gd_error_t e;
            gd_error_init(&e);
            sh->failed = 0;
            gd_status_t rs = residual_fn(sh, c->ex[i], &c->r[i], &e);
            c->ok[i] = rs == GD_OK;
            if (search_fatal(rs))
                return gd_error_set(err, rs, NULL, "%s", e.text);
            kind = c->ok[i] ? (int)GD_PMP_OK : (int)sh->q.outcome;
        }
        if (run_kind >= 0 && kind != run_kind) {
            gd_pmp_failure_t *f = add_failure(s->res, (gd_pmp_outcome_t)run_kind, g->goal,
                                              req->bound, req->bound, run_where, c->ex[i - 1]);
            if (f)
                snprintf(f->message, sizeof f->message,
                         "%scorner start at (b, b), lambda3(0) excess in [%.3g, %.3g] (%d "
                         "samples): %.150s",
                         goal_text(g->goal), c->ex[run_lo], c->ex[i - 1], i - run_lo, run_msg);
            run_kind = -1;
        }
        if (i < n && kind != GD_PMP_OK && run_kind < 0) {
            run_kind = kind;
            run_lo = i;
            snprintf(run_msg, sizeof run_msg, "%s", sh->q.message);
            run_where[0] = sh->q.where[0];
            run_where[1] = sh->q.where[1];
        }
    }
    return GD_OK;
}

/* A failing neighbour (typically exit_outward: past the edge of the family
 * the exit would reverse the other joint) can hide a root close to the edge
 * (eta = 1/3, b = 3.2: 0.3 inside it, the grid step there is 5): bisect
 * toward the edge, at the scan's tolerance, while the residual keeps the
 * sign of the good end.  *bracket = 1 with [*lo, *hi] when a sign change
 * turned up. */
static gd_status_t corner_edge_bracket(search_t *s, const corner_scan_t *c, int i, double *lo,
                                       double *hi, int *bracket, gd_error_t *err)
{
    shoot_t *sh = &s->sh;
    const int *ok = c->ok;
    double good = ok[i] ? c->ex[i] : c->ex[i + 1], bad = ok[i] ? c->ex[i + 1] : c->ex[i];
    double fgood = ok[i] ? c->r[i] : c->r[i + 1];
    gd_status_t st = GD_OK;
    *bracket = 0;
    scan_tolerances(s->req, &sh->opts);
    for (int k = 0; k < CORNER_EDGE_STEPS && !*bracket; k++) {
        double mid = 0.5 * (good + bad), fm = NAN;
        gd_error_t e;
        gd_error_init(&e);
        sh->failed = 0;
        gd_status_t rs = residual_fn(sh, mid, &fm, &e);
        if (search_fatal(rs)) {
            st = gd_error_set(err, rs, NULL, "%s", e.text);
            break;
        }
        if (rs != GD_OK)
            bad = mid;
        else if ((fm > 0) != (fgood > 0) || fm == 0)
            *bracket = 1, *lo = fmin(mid, good), *hi = fmax(mid, good);
        else
            good = mid, fgood = fm;
    }
    sh->opts.rtol = s->req->rtol;
    sh->opts.atol = s->req->atol;
    return st;
}

/* Refine a corner bracket [lo, hi] at the requested tolerance. */
static gd_status_t corner_refine(search_t *s, goal_t *g, double lo, double hi, gd_error_t *err)
{
    const gd_pmp_req_t *req = s->req;
    shoot_t *sh = &s->sh;
    gd_error_t e;
    gd_error_init(&e);
    double fa = NAN, fb = NAN, root = NAN, froot = NAN;
    /* the scan ran at its looser tolerance: refine at the requested one */
    sh->opts.rtol = req->rtol;
    sh->opts.atol = req->atol;
    gd_status_t st = GD_OK, rs = residual_fn(sh, lo, &fa, &e);
    if (rs == GD_OK)
        rs = residual_fn(sh, hi, &fb, &e);
    if (rs == GD_OK && (fa > 0) == (fb > 0) && fa != 0 && fb != 0)
        return GD_OK;
    if (rs == GD_OK)
        rs = gd_root_brent(residual_fn, sh, lo, hi, fa, fb, req->phi_tol, PMP_BRENT_MAX_ITER,
                           &sh->budget, &root, &froot, &e);
    if (budget_stopped(s->budget, rs, "the shooting", err, &st))
        return st;
    if (rs != GD_OK || residual_jumps(req, lo, hi, fa, fb, froot)) {
        double w[2] = {req->bound, req->bound};
        gd_pmp_failure_t *f =
            add_failure(s->res, rs != GD_OK ? GD_PMP_INTEGRATOR : GD_PMP_DISCONTINUITY, g->goal,
                        req->bound, req->bound, w, froot);
        if (f)
            snprintf(f->message, sizeof f->message,
                     "%scorner start at (b, b): the residual changes sign for a lambda3(0) "
                     "excess in [%.4g, %.4g] but %.200s",
                     goal_text(g->goal), lo, hi,
                     rs != GD_OK ? e.text : "jumps there (not an extremal)");
        return GD_OK;
    }
    add_root(s, g, root, 1);
    return GD_OK;
}

static gd_status_t corner_search(search_t *s, goal_t *g, gd_error_t *err)
{
    const gd_pmp_req_t *req = s->req;
    shoot_t *sh = &s->sh;
    int n = req->samples;
    corner_scan_t c = {malloc((size_t)n * sizeof *c.ex), malloc((size_t)n * sizeof *c.r),
                       malloc((size_t)n * sizeof *c.ok)};
    double scale = 1;
    gd_status_t st = !c.ex || !c.r || !c.ok ? gd_error_set(err, GD_ENOMEM, NULL, "out of memory")
                                            : corner_scale(s, &scale, err);
    gd_pmp_opts_t saved = sh->opts;
    sh->opts.corner_start = 1;
    scan_tolerances(req, &sh->opts);
    if (st == GD_OK)
        st = corner_scan(s, g, scale, &c, err);
    for (int i = 0; i + 1 < n && st == GD_OK; i++) {
        double lo = c.ex[i], hi = c.ex[i + 1];
        if (c.ok[i] != c.ok[i + 1]) {
            int bracket = 0;
            st = corner_edge_bracket(s, &c, i, &lo, &hi, &bracket, err);
            if (st != GD_OK || !bracket)
                continue;
        } else if (!c.ok[i] ||
                   ((c.r[i] > 0) == (c.r[i + 1] > 0) && c.r[i] != 0 && c.r[i + 1] != 0)) {
            continue;
        }
        st = corner_refine(s, g, lo, hi, err);
    }
    sh->opts = saved;
    free(c.ex);
    free(c.r);
    free(c.ok);
    return st;
}

/* No extremal for this goal: say how close the scan came. */
static void report_no_sign_change(search_t *s, const goal_t *g)
{
    int any_ok = 0;
    double rmin = INFINITY, rmin_at = NAN;
    for (int i = 0; i < s->req->samples; i++)
        if (g->oc[i] == GD_PMP_OK) {
            any_ok = 1;
            if (fabs(g->r[i]) < rmin) {
                rmin = fabs(g->r[i]);
                rmin_at = s->res->scan_phi[i];
            }
        }
    gd_pmp_failure_t *f = add_failure(s->res, GD_PMP_NO_SIGN_CHANGE, g->fgoal, s->req->phi1_0[0],
                                      s->req->phi1_0[1], NULL, any_ok ? rmin : NAN);
    if (!f)
        return;
    if (any_ok)
        snprintf(f->message, sizeof f->message,
                 "%sthe shooting residual lambda3(t_f) does not change sign between "
                 "scanned starts that reach the anti-diagonal (smallest |lambda3(t_f)| "
                 "= %.3g at phi1(0) = %.4f)",
                 goal_text(g->fgoal), rmin, rmin_at);
    else
        snprintf(f->message, sizeof f->message,
                 "%sno scanned start reaches the anti-diagonal as an extremal",
                 goal_text(g->fgoal));
}

/* Scan, bracket and refine one goal (with the corner family when bounded). */
static gd_status_t search_goal(search_t *s, int index, int ngoals, gd_error_t *err)
{
    int n = s->req->samples;
    goal_t g = {.index = index, .goal = index == 0 ? 1 : -1};
    g.fgoal = ngoals == 1 ? 0 : g.goal;
    g.r = s->res->scan_residual + index * n;
    g.oc = s->res->scan_outcome + index * n;
    g.span = gd_budget_span(s->budget, SEARCH_SHARE * index / ngoals,
                            SEARCH_SHARE * (index + 1) / ngoals);
    s->sh.opts.goal = g.goal;
    gd_status_t st = scan(s, &g, err);
    if (st == GD_OK && index == 0)
        st = find_poles(s, err);
    if (st != GD_OK)
        return st;
    scan_failures(s->res, g.fgoal, s->res->scan_phi, g.oc, s->qs, n);
    st = bracket_and_refine(s, &g, err);
    if (st == GD_OK && s->req->bound > 0)
        st = corner_search(s, &g, err);
    if (st == GD_OK && !g.found)
        report_no_sign_change(s, &g);
    return st;
}

/* ---- collect: one solution per distinct root ---- */

static int has_bound_arc(const gd_pmp_quarter_t *q)
{
    for (size_t k = 0; k < q->narcs; k++)
        if (q->arcs[k].kind == GD_PMP_ARC_ON_BOUND)
            return 1;
    return 0;
}

/* A diagonal start within PMP_SAME_START of a solution without bound arcs
 * (the first `upto` solutions): the same extremal whatever the goal. */
static int same_singular_start(const gd_pmp_result_t *res, size_t upto, double a)
{
    for (size_t k = 0; k < upto; k++)
        if (fabs(res->solutions[k].phi1_0 - a) < PMP_SAME_START &&
            res->solutions[k].quarter.narcs == 1 && !res->solutions[k].quarter.corner_start)
            return 1;
    return 0;
}

/* A start within PMP_SAME_START of any solution before the last one. */
static int same_start_before(const gd_pmp_result_t *res, double a)
{
    for (size_t k = 0; k + 1 < res->nsolutions; k++)
        if (fabs(res->solutions[k].phi1_0 - a) < PMP_SAME_START)
            return 1;
    return 0;
}

static void drop_last_solution(gd_pmp_result_t *res)
{
    gd_pmp_solution_t *sol = &res->solutions[--res->nsolutions];
    gd_pmp_quarter_free(&sol->quarter);
    free(sol->points);
}

/* With bound arcs the sign of nu fixed the goal: an extremal whose x has
 * the other sign satisfies the conditions of minimising x in the direction
 * that makes it positive.  Recorded as a failure; 1 when rejected. */
static int reject_other_sign(gd_pmp_result_t *res, const gd_pmp_solution_t *sol, int goal)
{
    double x1 = sol->quarter.z_f[6];
    if (!has_bound_arc(&sol->quarter) || !(goal * x1 < 0))
        return 0;
    double w[2] = {sol->phi1_0, sol->phi1_0};
    gd_pmp_failure_t *f = add_failure(res, GD_PMP_NU_NEGATIVE, goal, sol->phi1_0, sol->phi1_0, w,
                                      x1);
    if (f)
        snprintf(f->message, sizeof f->message,
                 "%san extremal%s from phi1(0) = %.8f has x of the other sign "
                 "(quarter x %.3g): run so that x > 0 its bound multiplier is "
                 "negative, a minimum-type arc, not a solution",
                 goal_text(goal), sol->quarter.corner_start ? " with a corner start" : "",
                 sol->phi1_0, x1);
    return 1;
}

static gd_status_t collect_solutions(search_t *s, gd_error_t *err)
{
    gd_pmp_result_t *res = s->res;
    gd_status_t st = GD_OK;
    for (int i = 0; i < s->nroots && st == GD_OK; i++) {
        const root_t *rt = &s->roots[i];
        if (!rt->corner && same_singular_start(res, res->nsolutions, rt->a))
            continue;
        s->sh.opts.goal = rt->goal;
        s->sh.opts.corner_start = rt->corner;
        s->sh.opts.corner_excess = rt->corner ? rt->a : 0;
        gd_pmp_solution_t *sol = &res->solutions[res->nsolutions];
        gd_budget_t rb = gd_budget_span(s->budget, SEARCH_SHARE + SOLUTIONS_SHARE * i / s->nroots,
                                        SEARCH_SHARE + SOLUTIONS_SHARE * (i + 1) / s->nroots);
        st = build_solution(s->model, s->req, s->it, &s->sh.opts,
                            rt->corner ? s->req->bound : rt->a, &rb, sol, &res->quarters, err);
        s->sh.opts.corner_start = 0;
        res->nsolutions++;
        if (st != GD_OK)
            break;
        if (reject_other_sign(res, sol, rt->goal) ||
            (sol->quarter.narcs == 1 && !sol->quarter.corner_start &&
             same_start_before(res, sol->phi1_0)))
            drop_last_solution(res);
    }
    return st;
}

/* ---- rank by displacement, largest first (stable) ---- */

static void rank_solutions(gd_pmp_result_t *res)
{
    for (size_t i = 1; i < res->nsolutions; i++)
        for (size_t k = i; k > 0 && res->solutions[k].displacement[0] >
                                        res->solutions[k - 1].displacement[0];
             k--) {
            gd_pmp_solution_t t = res->solutions[k];
            res->solutions[k] = res->solutions[k - 1];
            res->solutions[k - 1] = t;
        }
}

/* ---- compare: the best circle and square of each solution's direction
 * (pmp_best.c) ---- */

static gd_status_t compare_best_gaits(search_t *s, gd_error_t *err)
{
    int need[2];
    gd_pmp_best_t best[2];
    gd_pmp_best_needed(s->res, need);
    gd_budget_t span = gd_budget_span(s->budget, SEARCH_SHARE + SOLUTIONS_SHARE, 1.0);
    gd_status_t st = gd_pmp_best_compute(s->model, s->req, need, &span, best, err);
    if (st == GD_OK)
        gd_pmp_best_attach(s->res, best);
    return st;
}

/* ---- the whole search ---- */

static gd_status_t check_request(const gd_model_t *model, const gd_pmp_req_t *req,
                                 gd_error_t *err)
{
    gd_status_t st = gd_model_validate(model, err);
    if (st != GD_OK)
        return st;
    double l0 = model->links[0], l2 = model->links[2];
    if (fabs(l0 - l2) > EQUAL_LINKS_RTOL * (l0 + l2))
        return gd_error_set(err, GD_EINVAL, "links",
                            "the quarter-gait construction needs equal outer links (%g != %g)",
                            l0, l2);
    double lo = req->phi1_0[0], hi = req->phi1_0[1];
    if (!(lo > 0) || !(hi > lo) || !isfinite(hi))
        return gd_error_set(err, GD_EINVAL, "phi1_0",
                            "search range must satisfy 0 < lo < hi");
    if (req->bound > 0 && !(hi < req->bound))
        return gd_error_set(err, GD_EINVAL, "phi1_0",
                            "search range must lie inside the bound (hi %g >= bound %g)", hi,
                            req->bound);
    if (req->samples < GD_PMP_MIN_SAMPLES || req->samples > GD_PMP_MAX_SAMPLES)
        return gd_error_set(err, GD_EINVAL, "samples", "samples must be in %d..%d",
                            GD_PMP_MIN_SAMPLES, GD_PMP_MAX_SAMPLES);
    if (req->points < GD_PMP_MIN_POINTS || req->points > GD_PMP_MAX_POINTS)
        return gd_error_set(err, GD_EINVAL, "points", "points must be in %d..%d",
                            GD_PMP_MIN_POINTS, GD_PMP_MAX_POINTS);
    return GD_OK;
}

/* The scan arrays of res, the scan's quarters and the integrator. */
static gd_status_t search_init(search_t *s, int ngoals, gd_error_t *err)
{
    gd_pmp_result_t *res = s->res;
    size_t n = (size_t)s->req->samples;
    res->nscan = (int)n;
    res->scan_phi = malloc(n * sizeof(double));
    res->scan_residual = malloc(n * (size_t)ngoals * sizeof(double));
    res->scan_outcome = malloc(n * (size_t)ngoals * sizeof(int));
    res->scan_lambda3_0 = malloc(n * sizeof(double));
    s->qs = calloc(n, sizeof *s->qs);
    if (!res->scan_phi || !res->scan_residual || !res->scan_outcome || !res->scan_lambda3_0 ||
        !s->qs)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    gd_status_t st = gd_pmp_integrator_new(&s->it, err);
    if (st != GD_OK)
        return st;
    shoot_t *sh = &s->sh;
    sh->it = s->it;
    sh->model = s->model;
    sh->budget = gd_budget_quiet(s->budget);
    sh->count = &res->quarters;
    sh->opts.bound = s->req->bound > 0 ? s->req->bound : 0;
    sh->opts.rtol = s->req->rtol;
    sh->opts.atol = s->req->atol;
    sh->opts.max_angle = GD_PMP_MAX_ANGLE;
    sh->opts.max_length = GD_PMP_MAX_LENGTH;
    return GD_OK;
}

static void free_scan_quarters(search_t *s)
{
    for (int i = 0; s->qs && i < s->req->samples; i++)
        gd_pmp_quarter_free(&s->qs[i]);
    free(s->qs);
    s->qs = NULL;
    gd_pmp_quarter_free(&s->sh.q);
}

gd_status_t gd_pmp_solve(const gd_model_t *model, const gd_pmp_req_t *req,
                         const gd_budget_t *budget, gd_pmp_result_t *res, gd_error_t *err)
{
    memset(res, 0, sizeof *res);
    gd_status_t st = check_request(model, req, err);
    if (st != GD_OK)
        return st;
    search_t s;
    memset(&s, 0, sizeof s);
    s.model = model;
    s.req = req;
    s.budget = budget;
    s.res = res;
    int ngoals = req->bound > 0 ? 2 : 1;
    st = search_init(&s, ngoals, err);
    for (int gi = 0; gi < ngoals && st == GD_OK; gi++)
        st = search_goal(&s, gi, ngoals, err);
    free_scan_quarters(&s);
    if (st == GD_OK)
        st = collect_solutions(&s, err);
    gd_pmp_integrator_free(s.it);
    if (st == GD_OK) {
        rank_solutions(res);
        if (req->best_gaits && res->nsolutions > 0)
            st = compare_best_gaits(&s, err);
    }
    if (st != GD_OK) {
        gd_pmp_result_free(res);
        return st;
    }
    gd_budget_progress(budget, 1.0, "compare");
    return GD_OK;
}

/* ---- one family's residual and one solution, for callers that find the
 * roots themselves (core/continuation.c) ---- */

gd_status_t gd_pmp_shoot(gd_pmp_integrator_t *it, const gd_model_t *model,
                         const gd_pmp_opts_t *opts, double unknown, const gd_budget_t *budget,
                         gd_pmp_quarter_t *q, gd_error_t *err)
{
    gd_pmp_opts_t o = *opts;
    if (o.corner_start)
        o.corner_excess = unknown;
    return gd_pmp_quarter(it, model, &o, o.corner_start ? o.bound : unknown, 0, budget, q, err);
}

gd_status_t gd_pmp_solution_at(const gd_model_t *model, const gd_pmp_req_t *req,
                               const gd_pmp_opts_t *opts, double unknown,
                               const gd_budget_t *budget, gd_pmp_solution_t *sol,
                               gd_error_t *err)
{
    gd_pmp_integrator_t *it = NULL;
    gd_status_t st = gd_pmp_integrator_new(&it, err);
    if (st != GD_OK)
        return st;
    gd_pmp_opts_t o = *opts;
    if (o.corner_start)
        o.corner_excess = unknown;
    long count = 0;
    st = build_solution(model, req, it, &o, o.corner_start ? o.bound : unknown, budget, sol,
                        &count, err);
    gd_pmp_integrator_free(it);
    if (st != GD_OK)
        gd_pmp_solution_free(sol);
    return st;
}

void gd_pmp_solution_free(gd_pmp_solution_t *sol)
{
    if (!sol)
        return;
    gd_pmp_quarter_free(&sol->quarter);
    free(sol->points);
    sol->points = NULL;
    sol->npoints = 0;
}
