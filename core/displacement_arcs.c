/* displacement_arcs: the exact reconstruction g' = g xi, xi = A(phi) phi'
 * (paper eqs. body_vel_connection, EOM3link) along a loop given as smooth
 * arcs with their own parametrisation, rather than as a gd_gait_t.
 *
 * A curve that comes from an integration (the PMP extremal's quarter, whose
 * only kinks are the junctions of its singular and on-bound arcs) is smooth
 * between those junctions.  The reconstruction is rate independent, so the
 * arcs' parameter (path length, say) needs no normalisation.
 *
 * An analytic arc (gd_disp_arc_t.smooth) is integrated spectrally.  In
 * SE(2) with g = (x, y, theta) the reconstruction reads
 *     theta' = xi_theta,    (x + i y)' = e^{i theta} (xi_x + i xi_y):
 * theta does not depend on x and y, so the arc's motion is two nested
 * quadratures, not an ODE.  On the arc mapped to s in [-1, 1], with the
 * body velocity sampled at the Chebyshev-Lobatto points s_j = cos(pi j / n):
 *  - the Chebyshev series of xi_theta dt/ds (a DCT-I of the samples),
 *    integrated term by term (int T_0 = T_1, int T_k = T_{k+1} / 2(k+1) -
 *    T_{k-1} / 2(k-1)) and summed back at the nodes, gives theta(s_j);
 *  - w_j = e^{i theta(s_j)} (xi_x + i xi_y) dt/ds, integrated by
 *    Clenshaw-Curtis (int T_k = 2 / (1 - k^2), k even), gives x + i y.
 * Both converge geometrically on an analytic arc.  The levels n = 16, 32,
 * ... CHEB_LEVEL_MAX are nested (each reuses the previous samples); a level
 * is accepted when it and the previous one agree to the tolerance (the
 * difference bounds the coarser one's error, and the finer is far better).
 * An arc that does not settle by CHEB_LEVEL_MAX is halved, down to
 * CHEB_SPLIT_DEPTH.
 *
 * An arc that is only piecewise smooth (a cubic Hermite curve through
 * samples), or an analytic one that never settles, is integrated by CVODE,
 * with the settings of gd_displacement_exact (core/displacement.c),
 * restarted only at the arc's ends. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "displacement.h"
#include "internal/fft.h"
#include "internal/ode.h"

/* ---- the velocity along an arc (shared by both methods) ---- */

typedef struct {
    const gd_model_t *model;
    const gd_frame_t *frame;
    const gd_disp_arc_t *arc;
    const gd_budget_t *budget;
    long conn_evals;
    gd_error_t *err;
    gd_ode_guard_t guard;        /* CVODE's callbacks: the first failure */
} arcs_rhs_t;

/* xi = A(phi(t)) phi'(t) at t of the current arc. */
static gd_status_t body_velocity(arcs_rhs_t *d, double t, double xi[3])
{
    double phi[2], dphi[2];
    d->arc->eval(d->arc->data, t, phi, dphi);
    gd_conn_t c;
    gd_status_t st = gd_connection_eval(d->model, d->frame, phi, 0, &c, d->err);
    d->conn_evals++;
    if (st != GD_OK)
        return st;
    for (int r = 0; r < 3; r++) {
        xi[r] = c.A[GD_D0][r][0] * dphi[0] + c.A[GD_D0][r][1] * dphi[1];
        if (!isfinite(xi[r]))
            return gd_error_set(d->err, GD_ESINGULAR, NULL,
                                "body velocity is not finite at phi = (%.6g, %.6g)", phi[0],
                                phi[1]);
    }
    return GD_OK;
}

static int arcs_rhs(double t, const double *y, double *yd, void *user)
{
    arcs_rhs_t *d = user;
    if (gd_ode_guard_enter(&d->guard, d->budget, "integration"))
        return -1;
    double xi[3];
    gd_status_t st = body_velocity(d, t, xi);
    if (st != GD_OK)
        return gd_ode_guard_fail(&d->guard, st);
    double ct = cos(y[2]), sn = sin(y[2]);
    yd[0] = ct * xi[0] - sn * xi[1];
    yd[1] = sn * xi[0] + ct * xi[1];
    yd[2] = xi[2];
    return 0;
}

/* ---- spectral quadrature of one analytic arc ---- */

#define CHEB_LEVEL_MIN 16
#define CHEB_LEVEL_MAX 512
#define CHEB_SPLIT_DEPTH 4

/* The samples of one piece [t0, t1] of an arc at the Lobatto points of the
 * finest level reached so far: xi[j] at s_j = cos(pi j / CHEB_LEVEL_MAX),
 * scaled by dt/ds; level n uses every (CHEB_LEVEL_MAX / n)-th. */
typedef struct {
    double xi[CHEB_LEVEL_MAX + 1][3];
    double cs[CHEB_LEVEL_MAX + 1];               /* cos(pi j / CHEB_LEVEL_MAX) */
    gd_cplx tw[CHEB_LEVEL_MAX];                  /* twiddles of length 2 CHEB_LEVEL_MAX */
    gd_cplx buf[2 * CHEB_LEVEL_MAX];
    double a[CHEB_LEVEL_MAX + 2], c[CHEB_LEVEL_MAX + 2], v[CHEB_LEVEL_MAX + 1];
    double w[2][CHEB_LEVEL_MAX + 1];
} cheb_work_t;

/* Chebyshev coefficients a[0..n] of the values f[j * stride] at the
 * Lobatto points of level n (f = sum a_k T_k): the DCT-I over n, a_0 and
 * a_n halved. */
static void lobatto_coefficients(cheb_work_t *w, const double *f, size_t stride, int n,
                                 double *a)
{
    gd_dct1(f, stride, n, w->tw, CHEB_LEVEL_MAX / n, w->buf, a);
    for (int k = 0; k <= n; k++)
        a[k] /= n;
    a[0] *= 0.5;
    a[n] *= 0.5;
}

/* One level's integrals over the piece, from (x, y, theta) = (0, 0, theta0):
 * out = (x, y, dtheta). */
static void arc_level(cheb_work_t *w, int n, double theta0, double out[3])
{
    int step = CHEB_LEVEL_MAX / n;
    double *a = w->a, *C = w->c;
    lobatto_coefficients(w, &w->xi[0][2], 3 * (size_t)step, n, a);
    /* the antiderivative's series C_0..C_{n+1}, C(-1) = 0 */
    a[n + 1] = 0;
    C[1] = a[0] - 0.5 * (n >= 2 ? a[2] : 0);
    for (int k = 2; k <= n + 1; k++)
        C[k] = (a[k - 1] - (k + 1 <= n ? a[k + 1] : 0)) / (2.0 * k);
    double at_minus1 = 0;
    for (int k = 1; k <= n + 1; k++)
        at_minus1 += k % 2 ? -C[k] : C[k];
    C[0] = -at_minus1;
    /* theta(s_j) = sum_{k<=n} C_k cos(pi j k / n) + C_{n+1} (-1)^j cos(pi j / n),
     * the first sum (D_j + C_0 + (-1)^j C_n) / 2 with D the DCT-I of C */
    gd_dct1(C, 1, n, w->tw, step, w->buf, w->v);
    for (int j = 0; j <= n; j++) {
        double sgn = j % 2 ? -1 : 1;
        double th = 0.5 * (w->v[j] + C[0] + sgn * C[n]) +
                    sgn * C[n + 1] * w->cs[(size_t)j * (size_t)step];
        if (j == 0)
            out[2] = th; /* s_0 = 1: the whole piece */
        double tj = theta0 + th, ct = cos(tj), sn = sin(tj);
        const double *xi = w->xi[(size_t)j * (size_t)step];
        w->w[0][j] = ct * xi[0] - sn * xi[1];
        w->w[1][j] = sn * xi[0] + ct * xi[1];
    }
    for (int d = 0; d < 2; d++) {
        lobatto_coefficients(w, w->w[d], 1, n, a);
        double sum = 0;
        for (int k = 0; k <= n; k += 2)
            sum += 2 * a[k] / (1.0 - (double)k * k);
        out[d] = sum;
    }
}

/* Sample the velocity at the level-n points not sampled at level n / 2
 * (all of them for the first level). */
static gd_status_t sample_level(arcs_rhs_t *d, cheb_work_t *w, double t0, double t1, int n)
{
    int step = CHEB_LEVEL_MAX / n;
    double half = 0.5 * (t1 - t0), mid = 0.5 * (t0 + t1);
    gd_status_t st = gd_budget_check(d->budget, "integration", d->err);
    for (int j = (n == CHEB_LEVEL_MIN ? 0 : 1); j <= n && st == GD_OK;
         j += (n == CHEB_LEVEL_MIN ? 1 : 2)) {
        size_t i = (size_t)j * (size_t)step;
        /* the ends exactly, so pieces meet where the arc's junctions are */
        double t = j == 0 ? t1 : j == n ? t0 : mid + half * w->cs[i];
        st = body_velocity(d, t, w->xi[i]);
        for (int r = 0; r < 3; r++)
            w->xi[i][r] *= half;
    }
    return st;
}

/* g of the piece [t0, t1] from (0, 0, theta0), *settled 0 when no level
 * settled (g is then the finest level's). */
static gd_status_t arc_piece(arcs_rhs_t *d, cheb_work_t *w, double t0, double t1,
                             double theta0, double rtol, double atol, double g[3],
                             int *settled)
{
    double prev[3] = {0, 0, 0};
    *settled = 0;
    for (int n = CHEB_LEVEL_MIN; n <= CHEB_LEVEL_MAX; n *= 2) {
        gd_status_t st = sample_level(d, w, t0, t1, n);
        if (st != GD_OK)
            return st;
        arc_level(w, n, theta0, g);
        for (int r = 0; r < 3; r++)
            if (!isfinite(g[r]))
                return gd_error_set(d->err, GD_ENOCONV, NULL,
                                    "integration produced a non-finite value");
        if (n > CHEB_LEVEL_MIN) {
            int ok = 1;
            for (int r = 0; r < 3; r++)
                ok &= fabs(g[r] - prev[r]) <= rtol * fabs(g[r]) + atol;

            if (ok) {
                *settled = 1;
                return GD_OK;
            }
        }
        memcpy(prev, g, sizeof prev);
    }
    return GD_OK;
}

/* g of the arc [t0, t1] from y (x, y, theta), into y; halved where a piece
 * does not settle.  *settled 0: some piece did not settle at
 * CHEB_SPLIT_DEPTH (y is then unchanged). */
static gd_status_t arc_spectral(arcs_rhs_t *d, cheb_work_t *w, double t0, double t1,
                                double rtol, double atol, int depth, double y[3],
                                int *settled)
{
    double g[3];
    gd_status_t st = arc_piece(d, w, t0, t1, y[2], rtol, atol, g, settled);
    if (st != GD_OK)
        return st;
    if (*settled) {
        y[0] += g[0];
        y[1] += g[1];
        y[2] += g[2];
        return GD_OK;
    }
    if (depth >= CHEB_SPLIT_DEPTH)
        return GD_OK;
    /* each half gets half the allowance, so the errors still add up to it */
    double half[3] = {y[0], y[1], y[2]}, tm = 0.5 * (t0 + t1);
    st = arc_spectral(d, w, t0, tm, 0.5 * rtol, 0.5 * atol, depth + 1, half, settled);
    if (st == GD_OK && *settled)
        st = arc_spectral(d, w, tm, t1, 0.5 * rtol, 0.5 * atol, depth + 1, half, settled);
    if (st == GD_OK && *settled)
        memcpy(y, half, sizeof half);
    return st;
}

/* ---- CVODE on one arc ---- */

/* CVODE's fixed-point convergence factor, as in core/displacement.c (where
 * it was measured). */
#define ARCS_NONLIN_CONV_COEF 0.3

static gd_status_t arc_cvode(arcs_rhs_t *d, gd_ode_t **ode, const gd_disp_tol_t *tol,
                             double rtol, double atol, double y[3])
{
    const gd_disp_arc_t *arc = d->arc;
    gd_status_t st = GD_OK;
    double t;
    gd_error_t *err = d->err;
    if (!*ode) {
        st = gd_ode_new(ode, 3, arcs_rhs, d, err);
        if (st == GD_OK)
            st = gd_ode_start(*ode, arc->t0, y, err);
        if (st == GD_OK)
            st = gd_ode_set_tolerances(*ode, rtol, atol, err);
        if (st == GD_OK)
            st = gd_ode_set_nonlin_conv_coef(*ode, ARCS_NONLIN_CONV_COEF, err);
        if (st != GD_OK)
            return st;
        gd_ode_set_step_limit(*ode, tol->max_steps);
    } else if ((st = gd_ode_start(*ode, arc->t0, y, err)) != GD_OK) {
        return st;
    }
    if (gd_ode_steps_left(*ode) == 0)
        return gd_error_set(err, GD_ELIMIT, NULL, "integration step limit of %ld steps reached",
                            tol->max_steps);
    if ((st = gd_ode_set_stop_time(*ode, arc->t1, err)) != GD_OK)
        return st;
    if ((st = gd_ode_advance(*ode, arc->t1, &t, NULL, err)) != GD_OK)
        return gd_ode_guard_resolve(&d->guard, st);
    memcpy(y, gd_ode_state(*ode), 3 * sizeof y[0]);
    return GD_OK;
}

gd_status_t gd_displacement_exact_arcs(const gd_model_t *model, const gd_frame_t *frame,
                                       const gd_disp_arc_t *arcs, size_t narcs,
                                       const gd_disp_tol_t *tol_in, const gd_budget_t *budget,
                                       double g[3], gd_disp_stats_t *stats, gd_error_t *err)
{
    if (!arcs || narcs == 0)
        return gd_error_set(err, GD_EINVAL, "arcs", "no arcs to integrate");
    for (size_t k = 0; k < narcs; k++)
        if (!arcs[k].eval || !(arcs[k].t1 > arcs[k].t0) || !isfinite(arcs[k].t0) ||
            !isfinite(arcs[k].t1))
            return gd_error_set(err, GD_EINVAL, "arcs", "arc %zu needs t0 < t1 and a curve", k);
    gd_disp_tol_t tol;
    gd_disp_tol_effective(tol_in, &tol);
    /* each arc adds its own error: sqrt(narcs) times less per arc, as
     * gd_displacement_exact asks of a gait's segments */
    double scale = narcs > 1 ? sqrt((double)narcs) : 1.0;
    double rtol = fmax(tol.rtol / scale, GD_DISP_RTOL_FLOOR);
    double atol = fmax(tol.atol / scale, GD_DISP_ATOL_FLOOR);
    arcs_rhs_t d = {.model = model, .frame = frame, .arc = &arcs[0], .budget = budget,
                    .err = err};
    gd_ode_guard_init(&d.guard, err);
    gd_ode_t *ode = NULL;
    cheb_work_t *w = NULL;
    double y[3] = {0, 0, 0};
    gd_status_t st = GD_OK;
    for (size_t k = 0; k < narcs && st == GD_OK; k++) {
        gd_budget_progress(budget, (double)k / (double)narcs, "exact");
        d.arc = &arcs[k];
        int settled = 0;
        if (arcs[k].smooth) {
            if (!w) {
                if (!(w = malloc(sizeof *w))) {
                    st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
                    break;
                }
                for (int j = 0; j <= CHEB_LEVEL_MAX; j++)
                    w->cs[j] = cos(M_PI * j / CHEB_LEVEL_MAX);
                gd_fft_twiddles(w->tw, 2 * CHEB_LEVEL_MAX);
            }
            st = arc_spectral(&d, w, arcs[k].t0, arcs[k].t1, rtol, atol, 0, y, &settled);
        }
        if (st == GD_OK && !settled)
            st = arc_cvode(&d, &ode, &tol, rtol, atol, y);
    }
    if (st == GD_OK) {
        gd_budget_progress(budget, 1.0, "exact");
        for (int i = 0; i < 3; i++) {
            if (!isfinite(y[i])) {
                st = gd_error_set(err, GD_ENOCONV, NULL, "integration produced a non-finite value");
                break;
            }
            g[i] = y[i];
        }
    }
    if (stats) {
        stats->steps = ode ? gd_ode_num_steps(ode) : 0;
        stats->rhs_evals = ode ? gd_ode_num_rhs_evals(ode) : 0;
        stats->connection_evals = d.conn_evals;
    }
    free(w);
    gd_ode_free(ode);
    return st;
}
