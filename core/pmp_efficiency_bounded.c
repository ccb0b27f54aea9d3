/* pmp_efficiency_bounded: the efficiency PMP of pmp_efficiency.c with a
 * joint bound |phi_j| <= b that cuts the unbounded optimum: the quarter
 * starting inside the bound (a < b), or at the corner (b, b) of the bounds
 * when the bound cuts the diagonal crossing (the corner family, below).
 *
 * Derivation (notation of pmp_efficiency.c; S = b - s phi_j >= 0, s the
 * side, a first-order state constraint since dS/dt = -s u_j):
 *   On the bound u_j = 0 and the maximiser of w.u - rho sqrt(u^T G u) on
 *   the line u_j = 0 is u_i = sign(w_i) / sqrt(G_ii) (unit metric speed
 *   along the bound); H = |w_i| / sqrt(G_ii) - rho.  Adjoining the
 *   constraint indirectly (Bryson, Denham and Dreyfus), mu (-s u_j) with
 *   mu >= 0: stationarity in u_j gives mu = s (w_j - rho (G u)_j), the
 *   costate equations keep the form of the free arc with this u, and the
 *   arc ends where mu reaches zero (where G^-1 w stops pointing outward).
 *   At the entry time t1 the interior-point condition S(t1) = 0 brings a
 *   costate jump lambda_j(t1+) = lambda_j(t1-) + s k and H continuous.
 *   H = 0 on the free arc is sqrt(w^T G^-1 w) = rho, and |w_i| / sqrt(G_ii)
 *   <= sqrt(w^T G^-1 w) with equality only when (G^-1 w)_j = 0: H is
 *   continuous only if the free arc meets the bound tangentially.  Right
 *   after the jump mu(t1+) = k (w_j = rho (G u)_j before it), so k >= 0 is
 *   the multiplier's starting value and fixes the arc's length.
 *   Shooting, smooth in its unknowns: the free arc runs to the maximum of
 *   s phi_j (where s (G^-1 w)_j falls through 0, the tangency), the bound
 *   arc starts there with the jump k, and the quarter ends on the
 *   anti-diagonal.  Unknowns a, l, m, rho, k; residuals H(0), lambda3(T),
 *   lambda1(T) - lambda2(T), x/T - rho and s phi_j(t1) - b.  A start from
 *   the unbounded extremal (k = 0, b at its maximum of |phi_j|) is carried
 *   to the requested b by continuation in b; the start moves inward as b
 *   falls, so a bound below the unbounded diagonal crossing is still this
 *   family as long as the bounded extremal's start stays inside (for the
 *   presets down to b = 0.3 it does: a is about 0.7 b).
 *
 * The corner family: when the bound cuts the diagonal crossing (the
 * unbounded a >= b) the gait crosses the diagonal at the corner
 * c = (s b, s b) and, there, turns from the bound phi_i = s b of the
 * mirrored quarter onto phi_j = s b.  The start is fixed, so there is no
 * transversality at t = 0: lambda1(0) and lambda2(0) are both free.  The
 * quarter opens with the bound arc (u_j = 0, u_i = sign(w_i) / sqrt(G_ii),
 * which must point inward, sign(w_i) = -s), leaves it where mu =
 * s (w_j - rho (G u)_j) reaches zero (mu(0) >= 0 is the multiplier's
 * starting value, now carried by lambda_j(0) instead of a jump k), and
 * runs free to the anti-diagonal.  Unknowns lambda1(0), lambda2(0),
 * lambda3(0), rho; the same four residuals H(0) = |w_i| / sqrt(G_ii) - rho
 * (the on-bound Hamiltonian, 0 since T is free), lambda3(T),
 * lambda1(T) - lambda2(T) and x/T - rho.  The seed is the bounded direct
 * optimum: rho its efficiency, lambda3(0) = -sigma y(quarter) and
 * stationarity on the bound w = rho G u + s mu e_j, i.e.
 * lambda_phi(0) = rho G u + s mu e_j - sigma g - lambda3 pq with u the
 * on-bound unit velocity, with the multiplier's mu(0) > 0 taken as the best
 * of a few values on a log scale. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "connection.h"
#include "internal/ode.h"
#include "metric.h"
#include "pmp_efficiency.h"

enum { Z_PHI1 = 0, Z_PHI2, Z_TH, Z_L1, Z_L2, Z_L3, Z_X, Z_Y };
enum { MODE_BEFORE = 0, MODE_BOUND, MODE_AFTER };

#define NU 5
#define BMAX_STEP 0.1
#define BMAX_STEPS 200000L
#define BFD_STEP 1e-7
#define BREGION 6.5
#define BHALVINGS 8     /* continuation step halvings */
#define CORNER_SEEDS 41 /* mu(0) from rho 1e-3 to rho 1e1, ten a decade */

typedef struct {
    const gd_model_t *model;
    double rho, goal, bound, side, k;
    int jj;                /* index of the bounded joint (0, 1) */
    int mode;
    gd_ode_guard_t guard;  /* the first failure of the terms in brhs, broots */
} bctx_t;

typedef struct {
    double u[2], w[2], v[2];
    double hamiltonian, mu;
    double zdot[GD_PMPE_NZ];
} bterms_t;

static gd_status_t terms(const bctx_t *c, const double *z, int on_bound, bterms_t *o,
                         gd_error_t *err)
{
    double phi[2] = {z[Z_PHI1], z[Z_PHI2]};
    gd_conn_t cn;
    gd_metric_t mt;
    gd_status_t st = gd_connection_eval(c->model, NULL, phi, 1, &cn, err);
    if (st == GD_OK)
        st = gd_metric_eval(c->model, NULL, phi, 1, &mt, err);
    if (st != GD_OK)
        return st;
    double ct = cos(z[Z_TH]), stt = sin(z[Z_TH]);
    const double (*a0)[2] = cn.A[GD_D0];
    const double (*G)[2] = mt.G[0];
    double g[2], s[2], pq[2];
    for (int i = 0; i < 2; i++) {
        g[i] = ct * a0[0][i] - stt * a0[1][i];
        s[i] = stt * a0[0][i] + ct * a0[1][i];
        pq[i] = a0[2][i];
        o->w[i] = c->goal * g[i] + z[Z_L1 + i] + z[Z_L3] * pq[i];
    }
    double det = G[0][0] * G[1][1] - G[0][1] * G[1][0];
    o->v[0] = (G[1][1] * o->w[0] - G[0][1] * o->w[1]) / det;
    o->v[1] = (-G[1][0] * o->w[0] + G[0][0] * o->w[1]) / det;
    double n2 = o->w[0] * o->v[0] + o->w[1] * o->v[1];
    if (!(det > 0) || !(n2 > 0) || !isfinite(n2))
        return gd_error_set(err, GD_ESINGULAR, "lambda", "switching vector w = 0 at (%g, %g)",
                            z[0], z[1]);
    int jj = c->jj, ii = 1 - jj;
    if (!on_bound) {
        double n = sqrt(n2);
        o->u[0] = o->v[0] / n;
        o->u[1] = o->v[1] / n;
        o->hamiltonian = n - c->rho;
        o->mu = 0;
    } else {
        double gi = sqrt(G[ii][ii]);
        o->u[jj] = 0;
        o->u[ii] = (o->w[ii] >= 0 ? 1 : -1) / gi;
        o->hamiltonian = fabs(o->w[ii]) / gi - c->rho;
        o->mu = c->side * (o->w[jj] - c->rho * G[jj][ii] * o->u[ii]);
    }
    const double *u = o->u;
    double *zd = o->zdot;
    zd[Z_PHI1] = u[0];
    zd[Z_PHI2] = u[1];
    zd[Z_TH] = pq[0] * u[0] + pq[1] * u[1];
    zd[Z_X] = g[0] * u[0] + g[1] * u[1];
    zd[Z_Y] = s[0] * u[0] + s[1] * u[1];
    zd[Z_L3] = c->goal * zd[Z_Y];
    for (int k = 0; k < 2; k++) {
        const double (*dk)[2] = cn.A[1 + k];
        const double (*dG)[2] = mt.G[1 + k];
        double dgu = 0, dpqu = 0;
        for (int i = 0; i < 2; i++) {
            dgu += (ct * dk[0][i] - stt * dk[1][i]) * u[i];
            dpqu += dk[2][i] * u[i];
        }
        double udgu = u[0] * (dG[0][0] * u[0] + dG[0][1] * u[1]) +
                      u[1] * (dG[1][0] * u[0] + dG[1][1] * u[1]);
        zd[Z_L1 + k] = -(c->goal * dgu + z[Z_L3] * dpqu) + 0.5 * c->rho * udgu;
    }
    for (int i = 0; i < GD_PMPE_NZ; i++)
        if (!isfinite(zd[i]))
            return gd_error_set(err, GD_ESINGULAR, "phi", "extremal not finite at (%g, %g)",
                                z[0], z[1]);
    return GD_OK;
}

static int brhs(double t, const double *z, double *zdot, void *user)
{
    (void)t;
    bctx_t *c = user;
    bterms_t o;
    gd_status_t st = terms(c, z, c->mode == MODE_BOUND, &o, c->guard.err);
    if (st != GD_OK)
        return gd_ode_guard_fail(&c->guard, st);
    memcpy(zdot, o.zdot, sizeof o.zdot);
    return 0;
}

/* 0: anti-diagonal; 1: the diagonal (free) / the exit mu = 0 (bound);
 * 2: the tangency s (G^-1 w)_j = 0 (before) / the other joint at +b (bound)
 * / unused (after); 3: the region's edge (free) / the other joint at -b. */
static int broots(double t, const double *z, double *g, void *user)
{
    (void)t;
    bctx_t *c = user;
    bterms_t o;
    gd_status_t st = terms(c, z, c->mode == MODE_BOUND, &o, c->guard.err);
    if (st != GD_OK)
        return gd_ode_guard_fail(&c->guard, st);
    g[0] = z[Z_PHI1] + z[Z_PHI2];
    if (c->mode == MODE_BOUND) {
        int other = 1 - c->jj;
        g[1] = o.mu;
        g[2] = z[other] - c->bound;
        g[3] = z[other] + c->bound;
    } else {
        g[1] = z[Z_PHI1] - z[Z_PHI2];
        /* the tangency only where the joint is near its bound (other extrema ignored) */
        g[2] = c->mode == MODE_BEFORE && c->side * z[c->jj] > 0.5 * c->bound
                   ? c->side * o.v[c->jj]
                   : 1;
        g[3] = BREGION - fmax(fabs(z[Z_PHI1]), fabs(z[Z_PHI2]));
    }
    return 0;
}

static gd_status_t restart(gd_ode_t *o, bctx_t *c, double t, const double *z, gd_error_t *err)
{
    static const int dir_free[4] = {-1, -1, -1, -1};
    static const int dir_bound[4] = {-1, -1, 1, -1};
    gd_status_t st = gd_ode_start(o, t, z, err);
    if (st == GD_OK)
        st = gd_ode_set_tolerances(o, GD_PMPE_RTOL, GD_PMPE_ATOL, err);
    if (st == GD_OK)
        st = gd_ode_set_max_step(o, BMAX_STEP, err);
    if (st == GD_OK)
        st = gd_ode_set_stop_time(o, GD_PMPE_MAX_TIME, err);
    if (st == GD_OK)
        st = gd_ode_set_roots(o, 4, broots, c->mode == MODE_BOUND ? dir_bound : dir_free, err);
    return st;
}

typedef struct {
    double r[NU];
    int reached;
    double t_f, z_f[GD_PMPE_NZ];
    double entry[2], exit[2], t_entry, t_exit;
    double mu0;          /* corner: the bound's multiplier at the start */
} bquarter_t;

/* x = (a, l, m, rho, k); corner: x = (lambda1(0), lambda2(0), m, rho), the
 * start (s b, s b) on the bound arc */
static gd_status_t bquarter(const gd_model_t *model, const double x[NU], double goal, int jj,
                            double side, double bound, int corner, const gd_budget_t *budget,
                            bquarter_t *q, gd_error_t *err)
{
    memset(q, 0, sizeof *q);
    bctx_t c = {.model = model, .rho = x[3], .goal = goal, .bound = bound, .side = side,
                .k = corner ? 0 : x[4], .jj = jj, .mode = corner ? MODE_BOUND : MODE_BEFORE};
    gd_ode_guard_init(&c.guard, err);
    double z[GD_PMPE_NZ] = {x[0], x[0], 0, x[1], -x[1], x[2], 0, 0};
    if (corner) {
        z[Z_PHI1] = z[Z_PHI2] = side * bound;
        z[Z_L2] = x[1];
        z[Z_L1] = x[0];
    }
    bterms_t t0;
    gd_status_t st = terms(&c, z, corner, &t0, err);
    if (st != GD_OK)
        return st;
    q->r[0] = t0.hamiltonian;
    q->mu0 = corner ? t0.mu : 0;
    if (corner && !(t0.u[1 - jj] * side < 0 && t0.mu >= 0))
        return GD_OK; /* the bound arc would leave the box, or mu(0) < 0: not reached */
    if (corner) {
        q->entry[0] = z[0];
        q->entry[1] = z[1];
    }
    gd_ode_t *o = NULL;
    if ((st = gd_ode_new(&o, GD_PMPE_NZ, brhs, &c, err)) != GD_OK)
        return st;
    st = restart(o, &c, 0, z, err);
    gd_ode_set_step_limit(o, BMAX_STEPS);
    double t = 0;
    int entered = corner;
    while (st == GD_OK) {
        if ((st = gd_budget_check(budget, "bounded efficiency PMP", err)) != GD_OK)
            break;
        gd_ode_event_t ev;
        st = gd_ode_advance(o, GD_PMPE_MAX_TIME, &t, &ev, err);
        if (st != GD_OK)
            break;
        if (ev != GD_ODE_ROOT)
            break;
        int found[4] = {0};
        if ((st = gd_ode_roots_found(o, found, err)) != GD_OK)
            break;
        memcpy(z, gd_ode_state(o), sizeof z);
        if (c.mode == MODE_BEFORE && found[2]) {
            /* tangency: onto the bound, costate jump k */
            q->r[4] = side * z[jj] - bound;
            q->t_entry = t;
            q->entry[0] = z[0];
            q->entry[1] = z[1];
            z[Z_L1 + jj] += side * c.k;
            c.mode = MODE_BOUND;
            entered = 1;
            st = restart(o, &c, t, z, err);
            continue;
        }
        if (c.mode == MODE_BOUND && found[1]) {
            q->t_exit = t;
            q->exit[0] = z[0];
            q->exit[1] = z[1];
            c.mode = MODE_AFTER;
            st = restart(o, &c, t, z, err);
            continue;
        }
        if (found[0] && c.mode == MODE_AFTER)
            q->reached = 1;
        break;
    }
    st = gd_ode_guard_resolve(&c.guard, st);
    memcpy(q->z_f, gd_ode_state(o), sizeof q->z_f);
    q->t_f = t;
    gd_ode_free(o);
    if (st != GD_OK)
        return st;
    if (!entered)
        q->reached = 0;
    q->r[1] = q->z_f[Z_L3];
    q->r[2] = q->z_f[Z_L1] - q->z_f[Z_L2];
    q->r[3] = t > 0 ? goal * q->z_f[Z_X] / t - x[3] : NAN;
    return GD_OK;
}

static int solve_n(int n, double J[NU][NU], const double r[NU], double d[NU])
{
    double M[NU][NU + 1];
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            M[i][j] = J[i][j];
        M[i][n] = -r[i];
    }
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int i = c + 1; i < n; i++)
            if (fabs(M[i][c]) > fabs(M[p][c]))
                p = i;
        if (!(fabs(M[p][c]) > 0))
            return 0;
        for (int j = 0; j <= n; j++) {
            double tmp = M[c][j];
            M[c][j] = M[p][j];
            M[p][j] = tmp;
        }
        for (int i = c + 1; i < n; i++) {
            double f = M[i][c] / M[c][c];
            for (int j = c; j <= n; j++)
                M[i][j] -= f * M[c][j];
        }
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = M[i][n];
        for (int j = i + 1; j < n; j++)
            s -= M[i][j] * d[j];
        d[i] = s / M[i][i];
        if (!isfinite(d[i]))
            return 0;
    }
    return 1;
}

static double max_abs(const double r[NU])
{
    double m = 0;
    for (int i = 0; i < NU; i++)
        m = fmax(m, fabs(r[i]));
    return m;
}

/* One trial quarter of a seed search from xt: *r the largest entry of its
 * residual, INFINITY when it failed or did not reach its end (a failing
 * seed is only a bad seed).  Only a cancellation or a spent deadline ends
 * the search (its message in err). */
static gd_status_t seed_residual(const gd_model_t *model, const double xt[NU], double goal,
                                 int jj, double side, double bound, int corner,
                                 const gd_budget_t *quiet, const gd_budget_t *budget, double *r,
                                 long *integrations, gd_error_t *err)
{
    bquarter_t qq;
    gd_error_t e2;
    gd_error_init(&e2);
    gd_status_t st = bquarter(model, xt, goal, jj, side, bound, corner, quiet, &qq, &e2);
    (*integrations)++;
    if (st == GD_ECANCELLED || (st == GD_ELIMIT && gd_budget_exhausted(budget))) {
        *err = e2;
        return st;
    }
    *r = st == GD_OK && qq.reached ? max_abs(qq.r) : INFINITY;
    return GD_OK;
}

/* Newton on x (in place) at bound b (corner: the first four unknowns). */
static gd_status_t newton(const gd_model_t *model, double x[NU], double goal, int jj, double side,
                          double bound, int corner, const gd_budget_t *budget, bquarter_t *cur,
                          int *iters, long *integrations, gd_error_t *err)
{
    const int n = corner ? NU - 1 : NU;
    gd_status_t st = bquarter(model, x, goal, jj, side, bound, corner, budget, cur, err);
    (*integrations)++;
    if (st != GD_OK)
        return st;
    if (!cur->reached)
        return gd_error_set(err, GD_ENOCONV, "bound",
                            "the bounded extremal does not touch the bound and reach the "
                            "anti-diagonal");
    for (int it = 0; it < GD_PMPE_MAX_ITER; it++) {
        *iters = it;
        if (max_abs(cur->r) <= GD_PMPE_RESIDUAL_TOL)
            return GD_OK;
        double J[NU][NU];
        for (int j = 0; j < n; j++) {
            double xp[NU];
            memcpy(xp, x, sizeof xp);
            double h = BFD_STEP * fmax(1.0, fabs(xp[j]));
            xp[j] += h;
            bquarter_t qq;
            st = bquarter(model, xp, goal, jj, side, bound, corner, budget, &qq, err);
            (*integrations)++;
            if (st != GD_OK)
                return st;
            if (!qq.reached)
                return gd_error_set(err, GD_ENOCONV, "bound",
                                    "a Newton probe lost the bound arc");
            for (int i = 0; i < n; i++)
                J[i][j] = (qq.r[i] - cur->r[i]) / h;
        }
        double d[NU] = {0};
        if (!solve_n(n, J, cur->r, d))
            return gd_error_set(err, GD_ESINGULAR, "bound", "singular shooting Jacobian");
        double lam = 1;
        int accepted = 0;
        for (int tries = 0; tries < 12 && !accepted; tries++, lam *= 0.5) {
            double xn[NU];
            for (int j = 0; j < NU; j++)
                xn[j] = x[j] + lam * d[j];
            if (!corner && xn[4] < 0)
                continue;
            bquarter_t qq;
            gd_error_t e2;
            gd_error_init(&e2);
            st = bquarter(model, xn, goal, jj, side, bound, corner, budget, &qq, &e2);
            (*integrations)++;
            if (st == GD_ECANCELLED || (st == GD_ELIMIT && gd_budget_exhausted(budget))) {
                *err = e2;
                return st;
            }
            if (st == GD_OK && qq.reached && max_abs(qq.r) < max_abs(cur->r)) {
                memcpy(x, xn, sizeof xn);
                *cur = qq;
                accepted = 1;
            }
        }
        if (!accepted)
            break;
    }
    if (max_abs(cur->r) <= 1e3 * GD_PMPE_RESIDUAL_TOL)
        return GD_OK;
    return gd_error_set(err, GD_ENOCONV, "bound",
                        "bounded efficiency shooting did not converge (max residual %.3g)",
                        max_abs(cur->r));
}

gd_status_t gd_pmpe_solve_bounded(const gd_model_t *model, const gd_pmpe_result_t *unbounded,
                                  double goal, double bound, int steps,
                                  const gd_budget_t *budget, gd_pmpe_bounded_t *res,
                                  gd_error_t *err)
{
    memset(res, 0, sizeof *res);
    /* where the unbounded quarter reaches its largest |phi_j| */
    enum { NPTS = 400 };
    double (*pts)[2] = malloc((NPTS + 1) * sizeof *pts);
    if (!pts)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    gd_status_t st = gd_pmpe_quarter_points(model, unbounded, goal, NPTS, pts, err);
    if (st != GD_OK) {
        free(pts);
        return st;
    }
    double top = 0;
    int jj = 0;
    double side = 1;
    for (int i = 0; i <= NPTS; i++)
        for (int j = 0; j < 2; j++)
            if (fabs(pts[i][j]) > top) {
                top = fabs(pts[i][j]);
                jj = j;
                side = pts[i][j] > 0 ? 1 : -1;
            }
    free(pts);
    if (!(bound < top))
        return gd_error_set(err, GD_EINVAL, "bound", "the bound %g does not cut the optimum (%g)",
                            bound, top);
    if (steps < 1)
        steps = 1;
    double x[NU] = {unbounded->solution.a, unbounded->solution.l, unbounded->solution.m,
                    unbounded->solution.rho, 0};
    bquarter_t cur;
    gd_budget_t quiet = gd_budget_quiet(budget);
    /* the first step: k = 0 is the degenerate zero-length arc, so start
     * from the best of a few jumps on a log scale */
    double b = top + (bound - top) / steps;
    {
        double best = INFINITY, kbest = 0;
        for (int i = 0; i < 9; i++) {
            double xt[NU];
            memcpy(xt, x, sizeof xt);
            xt[4] = 1e-5 * pow(10, 0.5 * i);
            double r;
            if ((st = seed_residual(model, xt, goal, jj, side, b, 0, &quiet, budget, &r,
                                    &res->integrations, err)) != GD_OK)
                return st;
            if (r < best) {
                best = r;
                kbest = xt[4];
            }
        }
        if (!(kbest > 0))
            return gd_error_set(err, GD_ENOCONV, "bound",
                                "no bound arc reaches the anti-diagonal from the unbounded "
                                "extremal");
        x[4] = kbest;
    }
    /* continuation in b: `steps` equal steps, a failed one retried at half
     * its length from the last converged extremal (BHALVINGS times at most);
     * the start moves inward with b (Purcell's a = 1.044 unbounded, 0.736 at
     * b = 1), and a start reaching the bound hands over to the corner family */
    double done_b = top, db = (bound - top) / steps;
    int halvings = 0;
    while (1) {
        double xs[NU];
        memcpy(xs, x, sizeof xs);
        int iters = 0;
        gd_error_t e2;
        gd_error_init(&e2);
        st = newton(model, x, goal, jj, side, b, 0, &quiet, &cur, &iters, &res->integrations, &e2);
        if (st == GD_OK && !(fabs(x[0]) < b)) {
            *err = e2;
            return gd_error_set(err, GD_EINVAL, "bound",
                                "the diagonal start reaches the bound (%g at b = %g): the corner "
                                "family", x[0], b);
        }
        if (st == GD_ECANCELLED || (st == GD_ELIMIT && gd_budget_exhausted(budget))) {
            *err = e2;
            return st;
        }
        if (st != GD_OK) {
            if (++halvings > BHALVINGS) {
                *err = e2;
                return st;
            }
            memcpy(x, xs, sizeof xs);
            db *= 0.5;
            b = fmax(done_b + db, bound);
            continue;
        }
        res->iterations += iters;
        res->steps++;
        done_b = b;
        gd_budget_progress(budget, (top - done_b) / (top - bound), "bounded pmp");
        if (done_b == bound)
            break;
        b = fmax(done_b + db, bound);
    }
    res->solution.a = x[0];
    res->solution.l = x[1];
    res->lambda2_0 = -x[1];
    res->solution.m = x[2];
    res->solution.rho = x[3];
    res->jump = x[4];
    res->joint = jj + 1;
    res->side = side;
    res->touch = top;
    res->efficiency = x[3];
    res->x = 4 * goal * cur.z_f[Z_X];
    res->length = 4 * cur.t_f;
    memcpy(res->residual, cur.r, sizeof res->residual);
    res->max_residual = max_abs(cur.r);
    res->entry[0] = cur.entry[0];
    res->entry[1] = cur.entry[1];
    res->exit[0] = cur.exit[0];
    res->exit[1] = cur.exit[1];
    res->t_entry = cur.t_entry;
    res->t_exit = cur.t_exit;
    return GD_OK;
}

gd_status_t gd_pmpe_corner_residuals(const gd_model_t *model, const double x[4], double goal,
                                     int joint, double side, double bound, double residual[4],
                                     int *reached, gd_error_t *err)
{
    double xx[NU] = {x[0], x[1], x[2], x[3], 0};
    bquarter_t q;
    gd_status_t st = bquarter(model, xx, goal, joint - 1, side, bound, 1, NULL, &q, err);
    if (st != GD_OK)
        return st;
    memcpy(residual, q.r, 4 * sizeof *residual);
    *reached = q.reached;
    return GD_OK;
}

gd_status_t gd_pmpe_solve_corner(const gd_model_t *model, const gd_pmpe_result_t *unbounded,
                                 double goal, double bound, double rho, double y_quarter,
                                 const gd_budget_t *budget, gd_pmpe_bounded_t *res,
                                 gd_error_t *err)
{
    memset(res, 0, sizeof *res);
    double a = unbounded->solution.a;
    if (!(bound > 0) || !(fabs(a) >= bound))
        return gd_error_set(err, GD_EINVAL, "bound",
                            "the bound %g does not cut the diagonal crossing (%g)", bound, a);
    double side = a > 0 ? 1 : -1;
    /* the joint the unbounded extremal pushes outward at its start */
    double z0[GD_PMPE_NZ] = {a, a, 0, unbounded->solution.l, -unbounded->solution.l,
                             unbounded->solution.m, 0, 0};
    gd_pmpe_local_t loc;
    gd_status_t st = gd_pmpe_local(model, z0, unbounded->solution.rho, goal, &loc, err);
    if (st != GD_OK)
        return st;
    int jj = loc.u[0] * side > loc.u[1] * side ? 0 : 1, ii = 1 - jj;
    /* the seed: stationarity on the bound at the corner */
    double c = side * bound;
    double zc[GD_PMPE_NZ] = {c, c, 0, 0, 0, 0, 0, 0};
    gd_conn_t cn;
    gd_metric_t mt;
    if ((st = gd_connection_eval(model, NULL, zc, 1, &cn, err)) != GD_OK ||
        (st = gd_metric_eval(model, NULL, zc, 1, &mt, err)) != GD_OK)
        return st;
    const double (*G)[2] = mt.G[0];
    const double (*a0)[2] = cn.A[GD_D0];
    double u[2];
    u[jj] = 0;
    u[ii] = -side / sqrt(G[ii][ii]);
    double m = -goal * y_quarter, lam[2];
    for (int i = 0; i < 2; i++)
        lam[i] = rho * (G[i][0] * u[0] + G[i][1] * u[1]) - goal * a0[0][i] - m * a0[2][i];
    gd_budget_t quiet = gd_budget_quiet(budget);
    double best = INFINITY, x[NU] = {0};
    for (int i = 0; i < CORNER_SEEDS; i++) {
        double mu = rho * 1e-3 * pow(10, 0.1 * i);
        double xt[NU] = {lam[0], lam[1], m, rho, 0};
        xt[jj] += side * mu;
        double r;
        if ((st = seed_residual(model, xt, goal, jj, side, bound, 1, &quiet, budget, &r,
                                &res->integrations, err)) != GD_OK)
            return st;
        if (r < best) {
            best = r;
            memcpy(x, xt, sizeof x);
        }
    }
    if (!isfinite(best))
        return gd_error_set(err, GD_ENOCONV, "bound",
                            "no corner-start bound arc reaches the anti-diagonal from the "
                            "direct optimum's seed");
    bquarter_t cur;
    int iters = 0;
    st = newton(model, x, goal, jj, side, bound, 1, &quiet, &cur, &iters, &res->integrations, err);
    if (st != GD_OK)
        return st;
    gd_budget_progress(budget, 1.0, "bounded pmp");
    res->corner = 1;
    res->solution.a = c;
    res->solution.l = x[0];
    res->lambda2_0 = x[1];
    res->solution.m = x[2];
    res->solution.rho = x[3];
    res->mu_0 = cur.mu0;
    res->joint = jj + 1;
    res->side = side;
    res->touch = fabs(a);
    res->efficiency = x[3];
    res->x = 4 * goal * cur.z_f[Z_X];
    res->length = 4 * cur.t_f;
    memcpy(res->residual, cur.r, sizeof res->residual);
    res->max_residual = max_abs(cur.r);
    res->entry[0] = cur.entry[0];
    res->entry[1] = cur.entry[1];
    res->exit[0] = cur.exit[0];
    res->exit[1] = cur.exit[1];
    res->t_entry = 0;
    res->t_exit = cur.t_exit;
    res->iterations = iters;
    res->steps = 0;
    return GD_OK;
}
