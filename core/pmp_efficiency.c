/* pmp_efficiency: the PMP extremals of the efficiency x / L (paper section
 * "Optimal control using PMP", eqs. z_dot and dot_lambda with the metric
 * length as cost) and the Newton shooting of the symmetric quarter gait.
 *
 * Derivation (middle-link frame, xi = +A(phi) u; notation of core/pmp.c:
 * g_i = cos th A_xi - sin th A_yi, s_i = sin th A_xi + cos th A_yi,
 * pq_i = A_thi; goal sigma = +1 maximises x, -1 maximises -x):
 *
 *   Efficiency rho* = max x / L is, by Dinkelbach's argument, the value of
 *   rho for which max (sigma x(T) - rho L) = 0: the maximum of the
 *   difference is positive for rho < rho* and negative above.  L is
 *   parametrisation independent, so take time as metric length,
 *   u^T G u = 1 and L = T (T free).  The Hamiltonian of
 *   sigma x(T) - rho int sqrt(u^T G u) dt is
 *     H = w.u - rho sqrt(u^T G u),   w = sigma g + lambda_phi + lambda3 pq,
 *   w the switching vector of the displacement PMP.  On the ellipse
 *   u^T G u = 1 the maximiser of w.u is
 *     u = G^-1 w / sqrt(w^T G^-1 w),   H = sqrt(w^T G^-1 w) - rho,
 *   unique whenever w != 0: the extremals are regular (H is strictly concave
 *   in the direction of u on the ellipse), with no singular arcs.  The
 *   costates:
 *     lambda_k dot = -dH/dphi_k
 *                  = -(sigma dg/dphi_k + lambda3 dpq/dphi_k).u + (rho/2) u^T (dG/dphi_k) u,
 *     lambda3 dot  = -dH/dtheta = sigma s.u = sigma ydot,
 *   so lambda3 = sigma (y(t) - y(T)) as in core/pmp.c.  T is free, so
 *   H = 0 at the end and, H being autonomous, along the whole extremal:
 *   sqrt(w^T G^-1 w) = rho.  Symmetric quarter (start on the diagonal at
 *   (a, a), end on the anti-diagonal phi1 = -phi2, as in core/pmp.c):
 *   a start free along the diagonal gives the transversality
 *   lambda_phi(0).(1, 1) = 0, lambda1(0) = -lambda2(0) = l; theta(T) free
 *   gives lambda3(T) = 0; an end free along the anti-diagonal gives
 *   lambda_phi(T).(1, -1) = 0, lambda1(T) = lambda2(T).  Unknowns a, l,
 *   lambda3(0) = m and rho; residuals
 *     H(0) = 0,  lambda3(T) = 0,  lambda1(T) - lambda2(T) = 0,
 *     sigma x(T) / T - rho = 0
 *   (the last: the quarter's efficiency is the full gait's, x = 4 x_q,
 *   L = 4 T, and Dinkelbach's fixed point is rho = x / L).  Newton with a
 *   forward-difference Jacobian; the seed comes from the direct optimum:
 *   rho its efficiency, a its phi1(0), m = -sigma y(quarter), and
 *   lambda_phi(0) = rho G u - sigma g - m pq from w = rho G u with u the
 *   direct loop's unit tangent (l = half the difference of its
 *   components).
 *
 *   Fixed length L0 (a point of the displacement-length front): maximise
 *   sigma x(T) with u^T G u = 1 and T = L0/4 fixed.  The pointwise
 *   constraint's multiplier mu/2 gives stationarity w = mu G u, so
 *   mu = sqrt(w^T G^-1 w) = H, constant along the extremal: the same
 *   equations with rho replaced by eta = H, the multiplier of L <= L0
 *   (eta = dx/dL along the front).  Residuals H(0) = 0 (with eta), the two
 *   end conditions and T - L0/4 = 0. */
#include "pmp_efficiency.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "connection.h"
#include "internal/ode.h"
#include "metric.h"

enum { Z_PHI1 = 0, Z_PHI2, Z_TH, Z_L1, Z_L2, Z_L3, Z_X, Z_Y };

#define PMPE_MAX_STEP 0.1
#define PMPE_MAX_STEPS 200000L
#define PMPE_FD_STEP 1e-7      /* relative step of the Jacobian's differences */

static gd_status_t eval_terms(const gd_model_t *model, const double z[GD_PMPE_NZ], gd_conn_t *cn,
                              gd_metric_t *mt, gd_error_t *err)
{
    double phi[2] = {z[Z_PHI1], z[Z_PHI2]};
    gd_status_t st = gd_connection_eval(model, NULL, phi, 1, cn, err);
    if (st == GD_OK)
        st = gd_metric_eval(model, NULL, phi, 1, mt, err);
    return st;
}

gd_status_t gd_pmpe_local(const gd_model_t *model, const double z[GD_PMPE_NZ], double rho,
                          double goal, gd_pmpe_local_t *out, gd_error_t *err)
{
    gd_conn_t cn;
    gd_metric_t mt;
    gd_status_t st = eval_terms(model, z, &cn, &mt, err);
    if (st != GD_OK)
        return st;
    double ct = cos(z[Z_TH]), stt = sin(z[Z_TH]);
    const double (*a0)[2] = cn.A[GD_D0];
    double g[2], s[2], pq[2];
    for (int i = 0; i < 2; i++) {
        g[i] = ct * a0[0][i] - stt * a0[1][i];
        s[i] = stt * a0[0][i] + ct * a0[1][i];
        pq[i] = a0[2][i];
        out->w[i] = goal * g[i] + z[Z_L1 + i] + z[Z_L3] * pq[i];
    }
    const double (*G)[2] = mt.G[0];
    double det = G[0][0] * G[1][1] - G[0][1] * G[1][0];
    double v[2] = {(G[1][1] * out->w[0] - G[0][1] * out->w[1]) / det,
                   (-G[1][0] * out->w[0] + G[0][0] * out->w[1]) / det};
    double n2 = out->w[0] * v[0] + out->w[1] * v[1];
    if (!(det > 0) || !(n2 > 0) || !isfinite(n2))
        return gd_error_set(err, GD_ESINGULAR, "lambda",
                            "switching vector w = 0 (or G singular) at (%g, %g)", z[0], z[1]);
    out->norm = sqrt(n2);
    out->hamiltonian = out->norm - rho;
    const double *u = out->u;
    out->u[0] = v[0] / out->norm;
    out->u[1] = v[1] / out->norm;
    double *zd = out->zdot;
    zd[Z_PHI1] = u[0];
    zd[Z_PHI2] = u[1];
    zd[Z_TH] = pq[0] * u[0] + pq[1] * u[1];
    zd[Z_X] = g[0] * u[0] + g[1] * u[1];
    zd[Z_Y] = s[0] * u[0] + s[1] * u[1];
    zd[Z_L3] = goal * zd[Z_Y];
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
        zd[Z_L1 + k] = -(goal * dgu + z[Z_L3] * dpqu) + 0.5 * rho * udgu;
    }
    for (int i = 0; i < GD_PMPE_NZ; i++)
        if (!isfinite(zd[i]))
            return gd_error_set(err, GD_ESINGULAR, "phi", "extremal not finite at (%g, %g)", z[0],
                                z[1]);
    return GD_OK;
}

gd_status_t gd_pmpe_hamiltonian_at(const gd_model_t *model, const double z[GD_PMPE_NZ],
                                   const double u[2], double rho, double goal, double *h,
                                   gd_error_t *err)
{
    gd_conn_t cn;
    gd_metric_t mt;
    gd_status_t st = eval_terms(model, z, &cn, &mt, err);
    if (st != GD_OK)
        return st;
    double ct = cos(z[Z_TH]), stt = sin(z[Z_TH]);
    const double (*a0)[2] = cn.A[GD_D0];
    const double (*G)[2] = mt.G[0];
    double wu = 0;
    for (int i = 0; i < 2; i++)
        wu += (goal * (ct * a0[0][i] - stt * a0[1][i]) + z[Z_L1 + i] + z[Z_L3] * a0[2][i]) * u[i];
    double ugu = u[0] * (G[0][0] * u[0] + G[0][1] * u[1]) + u[1] * (G[1][0] * u[0] + G[1][1] * u[1]);
    *h = wu - rho * sqrt(ugu);
    return GD_OK;
}

/* ---- integration of one quarter ---- */

typedef struct {
    const gd_model_t *model;
    double rho, goal;
    gd_ode_guard_t guard;   /* the first failure of the extremal's terms */
} rhs_ctx_t;

static int rhs(double t, const double *z, double *zdot, void *user)
{
    (void)t;
    rhs_ctx_t *c = user;
    gd_pmpe_local_t l;
    gd_status_t st = gd_pmpe_local(c->model, z, c->rho, c->goal, &l, c->guard.err);
    if (st != GD_OK)
        return gd_ode_guard_fail(&c->guard, st);
    memcpy(zdot, l.zdot, sizeof l.zdot);
    return 0;
}

/* 0: anti-diagonal (phi1 + phi2 falls through 0); 1: back to the diagonal;
 * 2, 3: the region's edge |phi_i| = GD_DIRECT-like limit 6.5 */
static int roots(double t, const double *z, double *g, void *user)
{
    (void)t;
    (void)user;
    g[0] = z[Z_PHI1] + z[Z_PHI2];
    g[1] = z[Z_PHI1] - z[Z_PHI2];
    g[2] = 6.5 - fabs(z[Z_PHI1]);
    g[3] = 6.5 - fabs(z[Z_PHI2]);
    return 0;
}

static void start_state(const gd_pmpe_unknowns_t *q, double z[GD_PMPE_NZ])
{
    memset(z, 0, GD_PMPE_NZ * sizeof *z);
    z[Z_PHI1] = z[Z_PHI2] = q->a;
    z[Z_L1] = q->l;
    z[Z_L2] = -q->l;
    z[Z_L3] = q->m;
}

/* Integrate to the anti-diagonal; tout > 0: stop at that time instead
 * (for the dense points). */
static gd_status_t integrate(const gd_model_t *model, const gd_pmpe_unknowns_t *q, double goal,
                             double t_target, const gd_budget_t *budget, gd_pmpe_quarter_t *out,
                             size_t nout, double t_end, double (*points)[2], gd_error_t *err)
{
    memset(out, 0, sizeof *out);
    rhs_ctx_t c = {.model = model, .rho = q->rho, .goal = goal};
    gd_ode_guard_init(&c.guard, err);
    double z0[GD_PMPE_NZ];
    start_state(q, z0);
    gd_pmpe_local_t l0;
    gd_status_t st = gd_pmpe_local(model, z0, q->rho, goal, &l0, err);
    if (st != GD_OK)
        return st;
    out->residual[0] = l0.hamiltonian;
    gd_ode_t *o = NULL;
    st = gd_ode_new(&o, GD_PMPE_NZ, rhs, &c, err);
    if (st != GD_OK)
        return st;
    int dir[4] = {-1, -1, -1, -1};
    st = gd_ode_start(o, 0, z0, err);
    if (st == GD_OK)
        st = gd_ode_set_tolerances(o, GD_PMPE_RTOL, GD_PMPE_ATOL, err);
    if (st == GD_OK)
        st = gd_ode_set_max_step(o, PMPE_MAX_STEP, err);
    if (st == GD_OK)
        st = gd_ode_set_stop_time(o, t_end > 0 ? t_end : GD_PMPE_MAX_TIME, err);
    if (st == GD_OK && t_end <= 0)
        st = gd_ode_set_roots(o, 4, roots, dir, err);
    gd_ode_set_step_limit(o, PMPE_MAX_STEPS);
    double t = 0;
    if (points && nout > 0) {
        points[0][0] = z0[0];
        points[0][1] = z0[1];
    }
    size_t next = 1;
    while (st == GD_OK) {
        if ((st = gd_budget_check(budget, "efficiency PMP", err)) != GD_OK)
            break;
        gd_ode_event_t ev;
        double target = t_end > 0 ? t_end : GD_PMPE_MAX_TIME;
        if (points && nout > 0)
            target = t_end * (double)next / (double)nout;
        st = gd_ode_advance(o, target, &t, &ev, err);
        if (st != GD_OK)
            break;
        const double *z = gd_ode_state(o);
        if (points && nout > 0) {
            points[next][0] = z[0];
            points[next][1] = z[1];
            if (++next > nout)
                break;
            continue;
        }
        if (ev == GD_ODE_ROOT) {
            int found[4] = {0};
            st = gd_ode_roots_found(o, found, err);
            if (st == GD_OK && found[0])
                out->reached = 1;
            break;
        }
        if (ev == GD_ODE_STOP_TIME || t >= target)
            break;
    }
    st = gd_ode_guard_resolve(&c.guard, st);
    const double *z = gd_ode_state(o);
    memcpy(out->z_f, z, sizeof out->z_f);
    out->t_f = t;
    out->steps = gd_ode_num_steps(o);
    gd_ode_free(o);
    if (st != GD_OK)
        return st;
    gd_pmpe_local_t lf;
    st = gd_pmpe_local(model, out->z_f, q->rho, goal, &lf, err);
    if (st != GD_OK)
        return st;
    out->hamiltonian_f = lf.hamiltonian;
    out->residual[1] = out->z_f[Z_L3];
    out->residual[2] = out->z_f[Z_L1] - out->z_f[Z_L2];
    out->residual[3] = t_target > 0 ? t - t_target : (t > 0 ? goal * out->z_f[Z_X] / t - q->rho : NAN);
    return GD_OK;
}

gd_status_t gd_pmpe_quarter(const gd_model_t *model, const gd_pmpe_unknowns_t *q, double goal,
                            const gd_budget_t *budget, gd_pmpe_quarter_t *out, gd_error_t *err)
{
    return integrate(model, q, goal, 0, budget, out, 0, 0, NULL, err);
}

static gd_status_t quarter_mode(const gd_model_t *model, const gd_pmpe_unknowns_t *q,
                                double goal, double t_target, const gd_budget_t *budget,
                                gd_pmpe_quarter_t *out, gd_error_t *err)
{
    return integrate(model, q, goal, t_target, budget, out, 0, 0, NULL, err);
}

static double *unknown_ref(gd_pmpe_unknowns_t *q, int i)
{
    return i == 0 ? &q->a : i == 1 ? &q->l : i == 2 ? &q->m : &q->rho;
}

/* Solve the 4x4 system J d = -r by Gaussian elimination with partial pivoting. */
static int solve4(double J[4][4], double r[4], double d[4])
{
    double M[4][5];
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 4; j++)
            M[i][j] = J[i][j];
        M[i][4] = -r[i];
    }
    for (int c = 0; c < 4; c++) {
        int p = c;
        for (int i = c + 1; i < 4; i++)
            if (fabs(M[i][c]) > fabs(M[p][c]))
                p = i;
        if (!(fabs(M[p][c]) > 0))
            return 0;
        for (int j = 0; j < 5; j++) {
            double tmp = M[c][j];
            M[c][j] = M[p][j];
            M[p][j] = tmp;
        }
        for (int i = c + 1; i < 4; i++) {
            double f = M[i][c] / M[c][c];
            for (int j = c; j < 5; j++)
                M[i][j] -= f * M[c][j];
        }
    }
    for (int i = 3; i >= 0; i--) {
        double s = M[i][4];
        for (int j = i + 1; j < 4; j++)
            s -= M[i][j] * d[j];
        d[i] = s / M[i][i];
    }
    return isfinite(d[0]) && isfinite(d[1]) && isfinite(d[2]) && isfinite(d[3]);
}

static double max_abs4(const double r[4])
{
    return fmax(fmax(fabs(r[0]), fabs(r[1])), fmax(fabs(r[2]), fabs(r[3])));
}

gd_status_t gd_pmpe_solve(const gd_model_t *model, const gd_pmpe_unknowns_t *seed, double goal,
                          const gd_budget_t *budget, gd_pmpe_result_t *res, gd_error_t *err)
{
    return gd_pmpe_solve_length(model, seed, goal, 0, budget, res, err);
}

gd_status_t gd_pmpe_solve_length(const gd_model_t *model, const gd_pmpe_unknowns_t *seed,
                                 double goal, double length, const gd_budget_t *budget,
                                 gd_pmpe_result_t *res, gd_error_t *err)
{
    double t_target = length > 0 ? length / 4 : 0;
    memset(res, 0, sizeof *res);
    gd_pmpe_unknowns_t q = *seed;
    gd_pmpe_quarter_t cur;
    gd_budget_t quiet = gd_budget_quiet(budget);
    gd_status_t st = quarter_mode(model, &q, goal, t_target, &quiet, &cur, err);
    res->integrations++;
    if (st != GD_OK)
        return st;
    if (!cur.reached)
        return gd_error_set(err, GD_ENOCONV, "seed",
                            "the seeded extremal does not reach the anti-diagonal");
    for (int it = 0; it < GD_PMPE_MAX_ITER; it++) {
        res->iterations = it;
        if (max_abs4(cur.residual) <= GD_PMPE_RESIDUAL_TOL)
            break;
        double J[4][4];
        for (int j = 0; j < 4; j++) {
            gd_pmpe_unknowns_t qp = q;
            double *v = unknown_ref(&qp, j);
            double h = PMPE_FD_STEP * fmax(1.0, fabs(*v));
            *v += h;
            gd_pmpe_quarter_t qq;
            st = quarter_mode(model, &qp, goal, t_target, &quiet, &qq, err);
            res->integrations++;
            if (st != GD_OK)
                return st;
            if (!qq.reached)
                return gd_error_set(err, GD_ENOCONV, "seed",
                                    "a Newton probe left the anti-diagonal's reach");
            for (int i = 0; i < 4; i++)
                J[i][j] = (qq.residual[i] - cur.residual[i]) / h;
        }
        double d[4];
        if (!solve4(J, cur.residual, d))
            return gd_error_set(err, GD_ESINGULAR, "seed", "singular shooting Jacobian");
        /* damped: halve the step until the residual falls */
        double lam = 1;
        int accepted = 0;
        for (int tries = 0; tries < 12 && !accepted; tries++, lam *= 0.5) {
            gd_pmpe_unknowns_t qn = q;
            for (int j = 0; j < 4; j++)
                *unknown_ref(&qn, j) += lam * d[j];
            gd_pmpe_quarter_t qq;
            gd_error_t e2;
            gd_error_init(&e2);
            st = quarter_mode(model, &qn, goal, t_target, &quiet, &qq, &e2);
            res->integrations++;
            if (st == GD_ECANCELLED || (st == GD_ELIMIT && gd_budget_exhausted(budget))) {
                *err = e2;
                return st;
            }
            if (st == GD_OK && qq.reached && max_abs4(qq.residual) < max_abs4(cur.residual)) {
                q = qn;
                cur = qq;
                accepted = 1;
            }
        }
        if (!accepted)
            break;
        gd_budget_progress(budget, (double)(it + 1) / GD_PMPE_MAX_ITER, "pmp");
    }
    res->solution = q;
    res->quarter = cur;
    res->max_residual = max_abs4(cur.residual);
    res->efficiency = q.rho;
    res->x = 4 * goal * cur.z_f[Z_X];
    res->length = 4 * cur.t_f;
    if (!(res->max_residual <= 1e3 * GD_PMPE_RESIDUAL_TOL))
        return gd_error_set(err, GD_ENOCONV, "seed",
                            "efficiency shooting did not converge (max residual %.3g)",
                            res->max_residual);
    return GD_OK;
}

gd_status_t gd_pmpe_quarter_points(const gd_model_t *model, const gd_pmpe_result_t *res,
                                   double goal, size_t n, double (*points)[2], gd_error_t *err)
{
    gd_pmpe_quarter_t q;
    return integrate(model, &res->solution, goal, 0, NULL, &q, n, res->quarter.t_f, points, err);
}

gd_status_t gd_pmpe_seed(const gd_model_t *model, double a, const double tangent[2],
                         double y_quarter, double rho, double goal, gd_pmpe_unknowns_t *seed,
                         gd_error_t *err)
{
    double z[GD_PMPE_NZ] = {a, a, 0, 0, 0, 0, 0, 0};
    gd_conn_t cn;
    gd_metric_t mt;
    gd_status_t st = eval_terms(model, z, &cn, &mt, err);
    if (st != GD_OK)
        return st;
    const double (*G)[2] = mt.G[0];
    const double (*a0)[2] = cn.A[GD_D0];
    double n2 = tangent[0] * (G[0][0] * tangent[0] + G[0][1] * tangent[1]) +
                tangent[1] * (G[1][0] * tangent[0] + G[1][1] * tangent[1]);
    if (!(n2 > 0))
        return gd_error_set(err, GD_EINVAL, "seed", "zero tangent");
    double u[2] = {tangent[0] / sqrt(n2), tangent[1] / sqrt(n2)};
    double m = -goal * y_quarter, lam[2];
    for (int i = 0; i < 2; i++)
        lam[i] = rho * (G[i][0] * u[0] + G[i][1] * u[1]) - goal * a0[0][i] - m * a0[2][i];
    seed->a = a;
    seed->l = 0.5 * (lam[0] - lam[1]);
    seed->m = m;
    seed->rho = rho;
    return GD_OK;
}
