/* pmp: the singular-arc equations of the paper's section "Optimal control
 * using PMP" (eqs. z_dot, dot_lambda, Hu, Hu_dot, Hudd and the bounded case)
 * and the CVODE integration of one quarter gait.  The search over phi1(0)
 * and the full gait are in pmp_solve.c.
 *
 * Derivation (middle-link frame, xi = +A(phi) u, u = phidot; rows x, y,
 * theta of A, columns phi1, phi2; subscripts k = d/dphi_k):
 *
 *   State z = (phi1, phi2, theta); world velocity R(theta) xi gives
 *     xdot = g.u,  g_i = cos(th) A_xi - sin(th) A_yi       (g_1 = g, g_2 = h)
 *     ydot = s.u,  s_i = sin(th) A_xi + cos(th) A_yi       (= -dg_i/dtheta)
 *     thdot = pq.u, pq_i = A_thi                           (p, q)
 *   J = x(t_f) = int g.u dt.  H = (g + lambda_phi + lambda3 pq).u,
 *     lambda_k dot = -(g_k + lambda3 pq_k).u  (k = 1, 2),
 *     lambda3 dot  = -dH/dtheta = s.u = ydot.
 *   So lambda3 = y(t) - y(t_f): the sensitivity of x(t_f) to a rotation at
 *   time t is minus the y-displacement still to come (a rotation about the
 *   current position swings the rest of the path).  The code integrates
 *   lambda3 and y separately and reports max |lambda3 - lambda3(0) - y|.
 *   H_u = g + lambda_phi + lambda3 pq.  Differentiating along the motion, the
 *   u1 terms of d/dt H_u1 cancel and
 *     d/dt H_u = (u2, -u1) Psi,
 *     Psi = g_2,1 - g_1,2 + g_1,th q - g_2,th p + lambda3 (p_2 - q_1)
 *   (g_i,k = dg_i/dphi_k).  The paper prints lambda3 (p_phi1 - q_phi1); the
 *   derivation gives the curl p_phi2 - q_phi1 = -(dA_th), like the other
 *   terms.  In terms of the curvature D = dA + [A1, A2] (dA_r = d1 A_r2 -
 *   d2 A_r1; [A1,A2]_x = A_y1 A_th2 - A_y2 A_th1, [A1,A2]_y = A_x2 A_th1 -
 *   A_x1 A_th2 — the curvature for xi = +A u, whose small counter-clockwise
 *   loop of area S moves the body by D S):
 *     Psi = -(cos th D_x - sin th D_y) - lambda3 D_th,
 *   minus the first-order gain in x(t_f) from a small counter-clockwise loop
 *   inserted at time t (the world displacement R(th) D S of the loop, plus
 *   its rotation D_th S swinging the rest of the path: -lambda3 D_th S).
 *   Singular arc: Psi = 0 and
 *     dPsi/dt = A u1 + B u2 = 0,
 *     A = Psi_1 + Psi_th p - D_th s_1,  B = Psi_2 + Psi_th q - D_th s_2,
 *     Psi_k = -cos th D_x,k + sin th D_y,k - lambda3 D_th,k,
 *     Psi_th = sin th D_x + cos th D_y,
 *   which needs second derivatives of A; u = sigma (B, -A) / sqrt(A^2 + B^2)
 *   (|u| = 1, so time is path length), sigma fixing the direction.
 *
 *   Start (a, a), theta = 0: Psi = 0 gives lambda3(0) = Psi(lambda3=0)/D_th.
 *   With equal outer links (mirror phi -> (phi2, phi1): A_x, A_th odd, A_y
 *   even), on the diagonal A = B, so the arc leaves the diagonal at right
 *   angles, and lambda1(0) = -lambda2(0) from H_u = 0 holds by itself.  The
 *   end is the anti-diagonal phi1 = -phi2; theta(t_f) free gives
 *   lambda3(t_f) = 0, the shooting residual.  On the anti-diagonal (mirror
 *   phi -> (-phi2, -phi1)) A_x1 = A_x2, A_y1 = A_y2, A_th1 = -A_th2, so on a
 *   singular arc lambda1 - lambda2 = -2 lambda3 p there: the paper's end
 *   condition lambda1(t_f) = lambda2(t_f) is the same as lambda3(t_f) = 0.
 *   Both are reported as checks.
 *
 *   Bound |phi_j| <= b (side s = sign phi_j): L = H + nu (b - s phi_j),
 *   nu >= 0 (a maximum under b - s phi_j >= 0).  On the bound u_j = 0 and
 *   the other joint moves with u_i = eps = +-1 (its direction at entry).
 *   Stationarity of L in u keeps H_u = 0 (both components), so lambda_phi
 *   stays the algebraic -g - lambda3 pq and is continuous at entry and exit;
 *   lambda_j dot gains + s nu, and d/dt H_uj = 0 gives
 *     j = 2: nu = s u1 Psi,    j = 1: nu = -s u2 Psi.
 *   Psi is continuous (it depends on z and lambda3 only) and zero on the
 *   singular arc before entry, so the exit back onto a singular arc is the
 *   next zero of Psi on the bound (no shooting on the exit time); nu >= 0
 *   fixes the sign Psi must take on the bound, checked along every on-bound
 *   arc.  A quarter may end on a bound only at a corner (b, -b).  When the
 *   bound cuts the unbounded optimum the gait crosses the diagonal at the
 *   corner (b, b) instead: it starts along phi1 = b, where a state
 *   constraint allows a costate jump, so lambda3(0) is no longer fixed by
 *   Psi = 0 and becomes the shooting unknown (the corner family; its
 *   lambda3(0) exceeds the singular value on the side nu >= 0 needs).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal/conn_outer.h"
#include "internal/frame_jets.h"
#include "internal/ode.h"
#include "pmp.h"

#define NZ 8
enum { Z_PHI1 = 0, Z_PHI2, Z_TH, Z_L1, Z_L2, Z_L3, Z_X, Z_Y };

static const int d1_index[2] = {GD_D1, GD_D2};
static const int d2_index[2][2] = {{GD_D11, GD_D12}, {GD_D12, GD_D22}};

const char *gd_pmp_outcome_name(gd_pmp_outcome_t o)
{
    static const char *const names[GD_PMP_NOUTCOMES] = {
        "ok", "tangent_undefined", "left_region", "returned_to_diagonal", "length_limit",
        "integrator_failure", "start_singular", "nu_negative", "exit_outward",
        "too_many_arcs", "bad_corner", "no_sign_change", "residual_discontinuity"};
    return (o >= 0 && o < GD_PMP_NOUTCOMES) ? names[o] : "unknown";
}

/* gd_pmp_local for a valid model with tensors k: the integrator's
 * right-hand side validates the model once per quarter, not per call.
 * The connection's order-2 terms come from gd_connection_middle_pmp, the
 * bits of gd_connection_eval's middle frame for the entries read here. */
static gd_status_t local_terms(const gd_model_t *model, const double k[3][3],
                               const double phi[2], double theta, double lambda3,
                               gd_pmp_local_t *out, gd_error_t *err)
{
    gd_status_t st = gd_eval_point_check(2, phi, err);
    if (st != GD_OK)
        return st;
    gd_conn_t c;
    if ((st = gd_connection_middle_pmp(model, k, phi, c.A, err)) != GD_OK)
        return st;
    double (*a0)[2] = c.A[GD_D0];
    double dcurv[2][3];
    double curl[3];
    for (int r = 0; r < 3; r++)
        curl[r] = c.A[GD_D1][r][1] - c.A[GD_D2][r][0];
    /* bracket terms and their derivatives */
    double bx = a0[1][0] * a0[2][1] - a0[1][1] * a0[2][0];
    double by = a0[0][1] * a0[2][0] - a0[0][0] * a0[2][1];
    for (int k = 0; k < 2; k++) {
        double (*dk)[2] = c.A[d1_index[k]];
        for (int r = 0; r < 3; r++)
            dcurv[k][r] = c.A[d2_index[k][0]][r][1] - c.A[d2_index[k][1]][r][0];
        dcurv[k][0] += dk[1][0] * a0[2][1] + a0[1][0] * dk[2][1] - dk[1][1] * a0[2][0] -
                       a0[1][1] * dk[2][0];
        dcurv[k][1] += dk[0][1] * a0[2][0] + a0[0][1] * dk[2][0] - dk[0][0] * a0[2][1] -
                       a0[0][0] * dk[2][1];
    }
    out->curv[0] = curl[0] + bx;
    out->curv[1] = curl[1] + by;
    out->curv[2] = curl[2];
    double ct = cos(theta), stt = sin(theta);
    const double *D = out->curv;
    out->psi = -ct * D[0] + stt * D[1] - lambda3 * D[2];
    double psi_th = stt * D[0] + ct * D[1];
    for (int i = 0; i < 2; i++) {
        out->g[i] = ct * a0[0][i] - stt * a0[1][i];
        out->s[i] = stt * a0[0][i] + ct * a0[1][i];
        out->pq[i] = a0[2][i];
    }
    double psi_k[2];
    for (int k = 0; k < 2; k++) {
        psi_k[k] = -ct * dcurv[k][0] + stt * dcurv[k][1] - lambda3 * dcurv[k][2];
        double (*dk)[2] = c.A[d1_index[k]];
        for (int i = 0; i < 2; i++) {
            out->dg[k][i] = ct * dk[0][i] - stt * dk[1][i];
            out->dpq[k][i] = dk[2][i];
        }
    }
    out->a = psi_k[0] + psi_th * out->pq[0] - D[2] * out->s[0];
    out->b = psi_k[1] + psi_th * out->pq[1] - D[2] * out->s[1];
    if (!isfinite(out->psi) || !isfinite(out->a) || !isfinite(out->b))
        return gd_error_set(err, GD_ESINGULAR, "phi", "singular-arc terms not finite at (%g, %g)",
                            phi[0], phi[1]);
    return GD_OK;
}

gd_status_t gd_pmp_local(const gd_model_t *model, const double phi[2], double theta,
                         double lambda3, gd_pmp_local_t *out, gd_error_t *err)
{
    gd_status_t st = gd_model_validate(model, err);
    if (st != GD_OK)
        return st;
    double k[3][3];
    gd_model_tensors(model, k);
    return local_terms(model, k, phi, theta, lambda3, out, err);
}

/* ---- integrator ---- */

enum { MODE_SINGULAR = 0, MODE_BOUND = 1 };

/* Slots of the root function.  Both arcs end at the anti-diagonal. */
enum { ROOT_ANTI_DIAGONAL = 0 };
/* A singular arc also watches the diagonal (a return ends the quarter) and
 * the level lim of |phi1| and |phi2| (a joint bound, or the allowed
 * region's edge).  A^2 + B^2 -> 0 is watched step by step (the step size
 * collapses there anyway), so its events need no connection. */
enum {
    SING_DIAGONAL = 1,
    SING_PHI1_HIGH,        /* phi1 = +lim */
    SING_PHI1_LOW,         /* phi1 = -lim */
    SING_PHI2_HIGH,
    SING_PHI2_LOW,
    NROOT_SINGULAR
};
/* An on-bound arc watches Psi (its zero is the exit onto a singular arc),
 * the moving joint reaching its own bound, and the diagonal. */
enum { BOUND_PSI = 1, BOUND_OTHER_JOINT, BOUND_DIAGONAL, NROOT_BOUND };

/* Largest step (path length): keeps the event functions' sign changes
 * from being stepped over on short arcs. */
#define PMP_MAX_STEP 0.25
/* Entry to a bound followed by a Psi zero within this path length is the
 * singular arc crossing the bound (nu < 0 at once), not an on-bound arc. */
#define PMP_MIN_BOUND_ARC 1e-6
/* D_theta (start) and A + B (start direction) below these fractions of
 * their scale are zero: the start is singular. */
#define PMP_START_DTHETA_RATIO 1e-12
#define PMP_START_TANGENT_RATIO 1e-9
/* nu < 0 is reported only where |Psi| exceeds this (relative to the
 * curvature's scale): on entry to a bound Psi is zero up to rounding. */
#define PMP_NU_PSI_NOISE 1e-7
/* |u_j| below this is tangent to the bound when leaving it. */
#define PMP_EXIT_TANGENT 1e-12

struct gd_pmp_integrator {
    gd_ode_t *ode;
    /* the current arc, read by rhs() and roots() */
    const gd_model_t *model;
    double k[3][3];        /* its tensors (gd_model_tensors) */
    int mode;
    double sigma;          /* singular: direction */
    int joint;             /* bound: 1 or 2 */
    double side;           /* bound: +-1 */
    double eps;            /* bound: u of the moving joint */
    double lim;            /* singular: |phi_i| event level (bound or region) */
    double bound;
    double goal;           /* +1: maximise x of the clockwise quarter, -1: minimise */
    int rhs_failed;
    gd_error_t rhs_err;
    /* the root function and the step observer see the same state */
    int cache_valid;
    double cache_key[4];
    gd_pmp_local_t cache;
    long evals;
};

static gd_status_t local_cached(gd_pmp_integrator_t *it, const double *z, gd_pmp_local_t *l,
                                gd_error_t *err)
{
    double key[4] = {z[Z_PHI1], z[Z_PHI2], z[Z_TH], z[Z_L3]};
    if (it->cache_valid && memcmp(key, it->cache_key, sizeof key) == 0) {
        *l = it->cache;
        return GD_OK;
    }
    it->evals++;
    gd_status_t st = local_terms(it->model, it->k, z, z[Z_TH], z[Z_L3], l, err);
    if (st != GD_OK)
        return st;
    memcpy(it->cache_key, key, sizeof key);
    it->cache = *l;
    it->cache_valid = 1;
    return GD_OK;
}

/* Control of the current arc at a state; also nu on a bound. */
static void arc_control(const gd_pmp_integrator_t *it, const gd_pmp_local_t *l, double u[2],
                        double *nu)
{
    *nu = 0;
    if (it->mode == MODE_SINGULAR) {
        double n = hypot(l->a, l->b);
        u[0] = it->sigma * l->b / n;
        u[1] = -it->sigma * l->a / n;
        return;
    }
    int j = it->joint - 1, i = 1 - j;
    u[j] = 0;
    u[i] = it->eps;
    *nu = (it->joint == 2) ? it->side * u[0] * l->psi : -it->side * u[1] * l->psi;
}

/* nu in the convention of the goal: >= 0 is what the extremum requires. */
static double goal_nu(const gd_pmp_integrator_t *it, double nu)
{
    return it->goal * nu;
}

static void state_rates(const gd_pmp_integrator_t *it, const double *z, const gd_pmp_local_t *l,
                        const double u[2], double nu, double *dz)
{
    dz[Z_PHI1] = u[0];
    dz[Z_PHI2] = u[1];
    dz[Z_TH] = l->pq[0] * u[0] + l->pq[1] * u[1];
    for (int k = 0; k < 2; k++)
        dz[Z_L1 + k] = -((l->dg[k][0] + z[Z_L3] * l->dpq[k][0]) * u[0] +
                         (l->dg[k][1] + z[Z_L3] * l->dpq[k][1]) * u[1]);
    if (it->mode == MODE_BOUND)
        dz[Z_L1 + it->joint - 1] += it->side * nu;
    dz[Z_L3] = l->s[0] * u[0] + l->s[1] * u[1];
    dz[Z_X] = l->g[0] * u[0] + l->g[1] * u[1];
    dz[Z_Y] = dz[Z_L3];
}

/* The local quantities at z for a CVODE callback, which can only return
 * -1: the first failure's record is kept for the caller of the integrator. */
static int local_for_cvode(gd_pmp_integrator_t *it, const double *z, gd_pmp_local_t *l)
{
    gd_error_t e;
    gd_error_init(&e);
    if (local_cached(it, z, l, &e) == GD_OK)
        return 0;
    if (!it->rhs_failed)
        it->rhs_err = e;
    it->rhs_failed = 1;
    return -1;
}

static int rhs(double t, const double *z, double *dz, void *data)
{
    gd_pmp_integrator_t *it = data;
    gd_pmp_local_t l;
    if (local_for_cvode(it, z, &l) != 0)
        return -1;
    if (it->mode == MODE_SINGULAR && hypot(l.a, l.b) == 0)
        return 1;
    double u[2], nu;
    arc_control(it, &l, u, &nu);
    state_rates(it, z, &l, u, nu, dz);
    (void)t;
    return 0;
}

static int roots(double t, const double *z, double *gout, void *data)
{
    gd_pmp_integrator_t *it = data;
    gout[ROOT_ANTI_DIAGONAL] = z[Z_PHI1] + z[Z_PHI2];
    if (it->mode == MODE_SINGULAR) {
        gout[SING_DIAGONAL] = z[Z_PHI1] - z[Z_PHI2];
        gout[SING_PHI1_HIGH] = z[Z_PHI1] - it->lim;
        gout[SING_PHI1_LOW] = z[Z_PHI1] + it->lim;
        gout[SING_PHI2_HIGH] = z[Z_PHI2] - it->lim;
        gout[SING_PHI2_LOW] = z[Z_PHI2] + it->lim;
    } else {
        gd_pmp_local_t l;
        if (local_for_cvode(it, z, &l) != 0)
            return -1;
        int i = 2 - it->joint; /* index of the moving joint */
        gout[BOUND_PSI] = l.psi;
        gout[BOUND_OTHER_JOINT] = z[i] - it->eps * it->bound;
        gout[BOUND_DIAGONAL] = z[Z_PHI1] - z[Z_PHI2];
    }
    (void)t;
    return 0;
}

gd_status_t gd_pmp_integrator_new(gd_pmp_integrator_t **out, gd_error_t *err)
{
    gd_pmp_integrator_t *it = calloc(1, sizeof *it);
    *out = NULL;
    if (!it)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    gd_status_t st = gd_ode_new(&it->ode, NZ, rhs, it, err);
    if (st != GD_OK) {
        free(it);
        return st;
    }
    *out = it;
    return GD_OK;
}

void gd_pmp_integrator_free(gd_pmp_integrator_t *it)
{
    if (!it)
        return;
    gd_ode_free(it->ode);
    free(it);
}

void gd_pmp_quarter_free(gd_pmp_quarter_t *q)
{
    if (!q)
        return;
    free(q->samples);
    q->samples = NULL;
    q->nsamples = q->cap = 0;
}

static gd_status_t push_sample(gd_pmp_quarter_t *q, double t, const double *z, const double u[2],
                               gd_error_t *err)
{
    if (q->nsamples == q->cap) {
        size_t cap = q->cap ? 2 * q->cap : 256;
        gd_pmp_sample_t *s = realloc(q->samples, cap * sizeof *s);
        if (!s)
            return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
        q->samples = s;
        q->cap = cap;
    }
    gd_pmp_sample_t *s = &q->samples[q->nsamples++];
    s->t = t;
    memcpy(s->z, z, sizeof s->z);
    s->u[0] = u[0];
    s->u[1] = u[1];
    return GD_OK;
}

/* (Re)start the integration at (t, z) for the current arc. */
static gd_status_t restart(gd_pmp_integrator_t *it, double t, const double *z,
                           const gd_pmp_opts_t *o, gd_error_t *err)
{
    int dir[GD_ODE_MAX_ROOTS];
    int nroot;
    dir[ROOT_ANTI_DIAGONAL] = -1;            /* phi1 + phi2 falls through 0 */
    if (it->mode == MODE_SINGULAR) {
        nroot = NROOT_SINGULAR;
        dir[SING_DIAGONAL] = -1;             /* phi1 - phi2 back to 0 */
        dir[SING_PHI1_HIGH] = dir[SING_PHI2_HIGH] = 1;
        dir[SING_PHI1_LOW] = dir[SING_PHI2_LOW] = -1;
    } else {
        /* nu >= 0 needs Psi of sign kappa on the bound, so the exit is a
         * crossing from kappa toward 0 (direction -kappa); a crossing the
         * other way right after entry is rounding noise of Psi = 0 at entry. */
        double kappa = it->goal * ((it->joint == 2) ? it->side * it->eps : -it->side * it->eps);
        nroot = NROOT_BOUND;
        dir[BOUND_PSI] = kappa > 0 ? -1 : 1;
        dir[BOUND_OTHER_JOINT] = it->eps > 0 ? 1 : -1;
        dir[BOUND_DIAGONAL] = -1;
    }
    gd_status_t st = gd_ode_start(it->ode, t, z, err);
    if (st == GD_OK)
        st = gd_ode_set_tolerances(it->ode, o->rtol, o->atol, err);
    if (st == GD_OK)
        st = gd_ode_set_max_step(it->ode, PMP_MAX_STEP, err);
    if (st == GD_OK)
        st = gd_ode_set_stop_time(it->ode, o->max_length, err);
    if (st == GD_OK)
        st = gd_ode_set_roots(it->ode, nroot, roots, dir, err);
    return st;
}

static void set_fail(gd_pmp_quarter_t *q, gd_pmp_outcome_t o, const double *z, const char *fmt,
                     ...) __attribute__((format(printf, 4, 5)));
static void set_fail(gd_pmp_quarter_t *q, gd_pmp_outcome_t o, const double *z, const char *fmt,
                     ...)
{
    va_list ap;
    q->outcome = o;
    q->where[0] = z[Z_PHI1];
    q->where[1] = z[Z_PHI2];
    va_start(ap, fmt);
    vsnprintf(q->message, sizeof q->message, fmt, ap);
    va_end(ap);
}

static void arc_open(gd_pmp_quarter_t *q, gd_pmp_arc_kind_t kind, double t, const double *z,
                     const gd_pmp_integrator_t *it)
{
    gd_pmp_arc_t *a = &q->arcs[q->narcs++];
    memset(a, 0, sizeof *a);
    a->kind = kind;
    a->t_entry = a->t_exit = t;
    a->entry[0] = a->exit[0] = z[Z_PHI1];
    a->entry[1] = a->exit[1] = z[Z_PHI2];
    a->tangent_min = 1;
    a->n_min = INFINITY;
    a->n_max = 0;
    a->n_min_at[0] = z[Z_PHI1];
    a->n_min_at[1] = z[Z_PHI2];
    a->psi_max = 0;
    if (kind == GD_PMP_ARC_ON_BOUND) {
        a->joint = it->joint;
        a->side = it->side;
        a->nu_min = INFINITY;
        a->nu_max = -INFINITY;
    } else {
        a->nu_min = a->nu_max = NAN;
    }
}

/* Statistics and checks at an accepted state. */
static gd_status_t observe(gd_pmp_quarter_t *q, gd_pmp_integrator_t *it, double t,
                           const double *z, int keep, double lambda3_0, double u_out[2],
                           gd_pmp_local_t *l_out, double *nu_out, int exact, gd_error_t *err)
{
    /* Between events of a scan (nothing kept) the terms of the last rhs()
     * call, a point inside the step just taken, are close enough for the
     * diagnostics (closest approach to A = B = 0); this saves one
     * second-order connection evaluation per step.  Everything reported for
     * a solution, every event and every on-bound step is exact. */
    gd_pmp_local_t l;
    gd_status_t st = GD_OK;
    int approx = !exact && !keep && it->mode == MODE_SINGULAR && it->cache_valid;
    if (approx)
        l = it->cache;
    else if ((st = local_cached(it, z, &l, err)) != GD_OK)
        return st;
    double u[2], nu;
    arc_control(it, &l, u, &nu);
    gd_pmp_arc_t *a = &q->arcs[q->narcs - 1];
    a->t_exit = t;
    a->exit[0] = z[Z_PHI1];
    a->exit[1] = z[Z_PHI2];
    if (it->mode == MODE_SINGULAR) {
        /* relative to the arc's own maximum: a huge lambda3(0) (D_theta
         * near 0 at the start) inflates the start value */
        double n = hypot(l.a, l.b);
        if (n < a->n_min) {
            a->n_min = n;
            a->n_min_at[0] = z[Z_PHI1];
            a->n_min_at[1] = z[Z_PHI2];
        }
        if (n > a->n_max)
            a->n_max = n;
        a->tangent_min = a->n_max > 0 ? a->n_min / a->n_max : 0;
        if (a->tangent_min < q->tangent_min) {
            q->tangent_min = a->tangent_min;
            q->tangent_min_at[0] = a->n_min_at[0];
            q->tangent_min_at[1] = a->n_min_at[1];
        }
        if (!approx && fabs(l.psi) > a->psi_max)
            a->psi_max = fabs(l.psi);
    } else {
        nu = goal_nu(it, nu);
        if (nu < a->nu_min)
            a->nu_min = nu;
        if (nu > a->nu_max)
            a->nu_max = nu;
    }
    double dev = fabs(z[Z_L3] - lambda3_0 - z[Z_Y]);
    if (dev > q->lambda3_y_dev)
        q->lambda3_y_dev = dev;
    for (int k = 0; k < 2 && !approx; k++) {
        double alg = -l.g[k] - z[Z_L3] * l.pq[k];
        double d = fabs(z[Z_L1 + k] - alg);
        if (d > q->costate_dev)
            q->costate_dev = d;
    }
    if (keep && (st = push_sample(q, t, z, u, err)) != GD_OK)
        return st;
    if (u_out) {
        u_out[0] = u[0];
        u_out[1] = u[1];
    }
    if (l_out)
        *l_out = l;
    if (nu_out)
        *nu_out = nu;
    return GD_OK;
}

/* ---- one quarter, in steps: start, integrate the arc, accept a root ---- */

/* The state of one quarter's integration, shared by its steps. */
typedef struct {
    gd_pmp_integrator_t *it;
    const gd_model_t *model;
    const gd_pmp_opts_t *opts;
    gd_pmp_quarter_t *q;
    int keep;                  /* record the dense path */
    double lambda3_0;
    double t;
    double *y;                 /* the integrator's state */
    double u[2];               /* control at the last accepted state */
    gd_pmp_local_t l;          /* singular-arc terms there */
    double nu;                 /* bound multiplier there (goal convention) */
} quarter_run_t;

/* Clear q for a new quarter from (a, a), keeping its sample buffer. */
static void quarter_reset(gd_pmp_quarter_t *q, double a)
{
    gd_pmp_sample_t *keep_buf = q->samples;
    size_t keep_cap = q->cap;
    memset(q, 0, sizeof *q);
    q->samples = keep_buf;
    q->cap = keep_cap;
    q->residual = NAN;
    q->where[0] = q->where[1] = NAN;
    q->crossing_angle_f = NAN;
    q->tangent_min = 1;
    q->tangent_min_at[0] = q->tangent_min_at[1] = a;
}

/* The start state z at (a, a) (the corner (b, b) for a corner start):
 * lambda3(0) from Psi = 0 (or the corner's excess over it), lambda1,2(0)
 * from H_u = 0.  *started = 0 with q->outcome set when the start is
 * singular. */
static gd_status_t quarter_start(quarter_run_t *r, double a, double z[NZ], int *started,
                                 gd_error_t *err)
{
    const gd_pmp_opts_t *opts = r->opts;
    gd_pmp_quarter_t *q = r->q;
    gd_pmp_integrator_t *it = r->it;
    *started = 0;
    int corner = opts->corner_start && opts->bound > 0;
    if (corner) {
        a = opts->bound;
        q->tangent_min_at[0] = q->tangent_min_at[1] = a;
        q->corner_start = 1;
        q->corner_excess = opts->corner_excess;
        if (!(opts->corner_excess > 0) || !isfinite(opts->corner_excess))
            return gd_error_set(err, GD_EINVAL, NULL, "corner start needs a positive excess");
    }
    q->phi1_0 = a;
    if (!isfinite(a) || !(a > 0))
        return gd_error_set(err, GD_EINVAL, "phi1_0", "start %g must be positive", a);
    if (!corner && opts->bound > 0 && !(a < opts->bound))
        return gd_error_set(err, GD_EINVAL, "phi1_0",
                            "start %g is not inside the bound %g", a, opts->bound);
    it->model = r->model;
    it->bound = opts->bound;
    it->goal = opts->goal < 0 ? -1 : 1;
    it->lim = opts->bound > 0 ? opts->bound : opts->max_angle;
    it->rhs_failed = 0;
    it->cache_valid = 0;
    gd_error_init(&it->rhs_err);

    memset(z, 0, NZ * sizeof *z);
    z[Z_PHI1] = z[Z_PHI2] = a;
    gd_pmp_local_t l;
    gd_status_t st = gd_pmp_local(r->model, z, 0, 0, &l, err);
    if (st != GD_OK)
        return st;
    gd_model_tensors(r->model, it->k); /* the model is valid: gd_pmp_local checked it */
    double dth = l.curv[2];
    q->dtheta_0 = dth;
    double scale = fabs(l.curv[0]) + fabs(l.curv[1]) + fabs(dth);
    if (!(fabs(dth) > PMP_START_DTHETA_RATIO * scale) || scale == 0) {
        set_fail(q, GD_PMP_START_SINGULAR, z, "D_theta = 0 at the start: lambda3(0) undefined");
        return GD_OK;
    }
    /* Psi is affine in lambda3 with slope -D_theta */
    double lambda3_0 = l.psi / dth;
    if (corner) {
        /* Corner start (b, b), clockwise along phi1 = b (u2 = -1): there
         * nu = Psi (j = 1, s = +1), so the goal needs goal Psi(0) > 0, i.e.
         * lambda3(0) = Psi/D_theta - goal sign(D_theta) excess, excess > 0
         * (excess -> 0 is the singular start at a = b).  lambda3(0) is free:
         * a state-constrained start allows a costate jump. */
        lambda3_0 -= it->goal * (dth > 0 ? 1 : -1) * opts->corner_excess;
    }
    q->lambda3_0 = r->lambda3_0 = lambda3_0;
    z[Z_L3] = lambda3_0;
    if ((st = gd_pmp_local(r->model, z, 0, lambda3_0, &l, err)) != GD_OK)
        return st;
    double n = hypot(l.a, l.b);
    if (!corner && (!(fabs(l.a + l.b) > PMP_START_TANGENT_RATIO * n) || n == 0)) {
        set_fail(q, GD_PMP_START_SINGULAR, z, "A = B = 0 at the start: tangent undefined");
        return GD_OK;
    }
    z[Z_L1] = -l.g[0] - lambda3_0 * l.pq[0];
    z[Z_L2] = -l.g[1] - lambda3_0 * l.pq[1];
    q->lambda_sum_0 = z[Z_L1] + z[Z_L2];
    if (corner) {
        it->mode = MODE_BOUND;
        it->joint = 1;
        it->side = 1;
        it->eps = -1;
    } else {
        it->mode = MODE_SINGULAR;
        it->sigma = (l.a + l.b) > 0 ? 1 : -1; /* u1 - u2 = sigma (A + B)/n > 0: clockwise */
    }
    *started = 1;
    return GD_OK;
}

/* Why CVODE gave up, in the quarter's message: how close the arc came to
 * A = B = 0 (the usual cause: the step size collapses there). */
static void diagnose_integrator_failure(quarter_run_t *r)
{
    gd_pmp_quarter_t *q = r->q;
    const double *y = r->y;
    /* its own error record, so a failure here cannot leave a stale
     * message in err behind a GD_OK return */
    gd_error_t diag;
    gd_error_init(&diag);
    gd_pmp_local_t l;
    double nmax = q->arcs[q->narcs - 1].n_max, lr = 0;
    int have_lr = gd_pmp_local(r->model, y, y[Z_TH], y[Z_L3], &l, &diag) == GD_OK;
    if (have_lr && nmax > 0)
        lr = hypot(l.a, l.b) / nmax;
    set_fail(q, GD_PMP_INTEGRATOR, y,
             "CVODE failed (%d) at sqrt(A^2+B^2) = %.3g of its maximum on the arc: %s",
             gd_ode_last_flag(r->it->ode), lr, gd_ode_last_message(r->it->ode));
    if (have_lr && lr < q->tangent_min) {
        q->tangent_min = lr;
        q->tangent_min_at[0] = y[0];
        q->tangent_min_at[1] = y[1];
    }
}

/* One integration step of the current arc and its checks.  *stop = 1 when
 * the quarter ended (q->outcome says why); *ev how the step ended. */
static gd_status_t integrate_arc_step(quarter_run_t *r, const gd_budget_t *budget,
                                      gd_ode_event_t *ev, int *stop, gd_error_t *err)
{
    gd_pmp_quarter_t *q = r->q;
    gd_pmp_integrator_t *it = r->it;
    const double *y = r->y;
    gd_status_t st = gd_budget_check(budget, "the PMP shooting", err);
    if (st != GD_OK)
        return st;
    *stop = 1;
    if (gd_ode_steps_left(it->ode) == 0) {
        set_fail(q, GD_PMP_INTEGRATOR, y,
                 "step budget of %d CVODE steps used up at (%.6f, %.6f) (sqrt(A^2+B^2) down "
                 "to %.2g of its arc maximum on the way)",
                 GD_PMP_MAX_STEPS, y[0], y[1], q->tangent_min);
        return GD_OK;
    }
    gd_error_t step_err; /* a failing step is an outcome, not an error */
    gd_error_init(&step_err);
    gd_status_t ss = gd_ode_step(it->ode, r->opts->max_length, &r->t, ev, &step_err);
    q->steps++;
    if (it->rhs_failed) {
        set_fail(q, GD_PMP_INTEGRATOR, y, "connection failed: %s", it->rhs_err.text);
        return GD_OK;
    }
    if (ss != GD_OK) {
        diagnose_integrator_failure(r);
        return GD_OK;
    }
    if ((st = observe(q, it, r->t, y, r->keep, r->lambda3_0, r->u, &r->l, &r->nu,
                      *ev != GD_ODE_REACHED, err)) != GD_OK)
        return st;
    if (it->mode == MODE_SINGULAR &&
        hypot(r->l.a, r->l.b) < GD_PMP_TANGENT_RATIO * q->arcs[q->narcs - 1].n_max) {
        set_fail(q, GD_PMP_TANGENT_UNDEFINED, y,
                 "A^2 + B^2 -> 0 (below %.0e of its maximum on the arc) at (%.6f, %.6f): "
                 "the singular direction is undefined",
                 GD_PMP_TANGENT_RATIO, y[0], y[1]);
        return GD_OK;
    }
    if (*ev == GD_ODE_STOP_TIME) {
        set_fail(q, GD_PMP_LENGTH_LIMIT, y, "path length %g reached before the anti-diagonal",
                 r->opts->max_length);
        return GD_OK;
    }
    if (it->mode == MODE_BOUND && r->nu < 0 &&
        fabs(r->l.psi) > PMP_NU_PSI_NOISE * (1 + fabs(r->l.curv[0]) + fabs(r->l.curv[1]))) {
        set_fail(q, GD_PMP_NU_NEGATIVE, y, "on the bound phi%d = %+g the multiplier nu = %.3g < 0",
                 it->joint, it->side * it->bound, r->nu);
        return GD_OK;
    }
    *stop = 0;
    return GD_OK;
}

/* What a root means for the quarter. */
typedef enum { ROOT_IGNORED, ROOT_ENDS_QUARTER, ROOT_NEW_ARC } root_action_t;

/* A singular arc met the diagonal or a level |phi_j| = lim: a return, the
 * region's edge, or the entry onto the bound. */
static root_action_t singular_arc_root(quarter_run_t *r, const int *found)
{
    gd_pmp_quarter_t *q = r->q;
    gd_pmp_integrator_t *it = r->it;
    double *y = r->y;
    if (found[SING_DIAGONAL]) {
        set_fail(q, GD_PMP_RETURNED_TO_DIAGONAL, y,
                 "the arc came back to the diagonal at (%.6f, %.6f)", y[0], y[1]);
        return ROOT_ENDS_QUARTER;
    }
    int j = 0;
    double side = 0;
    if (found[SING_PHI1_HIGH] || found[SING_PHI1_LOW]) {
        j = 1;
        side = found[SING_PHI1_HIGH] ? 1 : -1;
    } else if (found[SING_PHI2_HIGH] || found[SING_PHI2_LOW]) {
        j = 2;
        side = found[SING_PHI2_HIGH] ? 1 : -1;
    }
    if (!j)
        return ROOT_IGNORED;
    if (!(r->opts->bound > 0)) {
        set_fail(q, GD_PMP_LEFT_REGION, y,
                 "the arc left the allowed region |phi| < %g at (%.6f, %.6f)",
                 r->opts->max_angle, y[0], y[1]);
        return ROOT_ENDS_QUARTER;
    }
    if (q->narcs >= GD_PMP_MAX_ARCS) {
        set_fail(q, GD_PMP_TOO_MANY_ARCS, y, "more than %d arcs", GD_PMP_MAX_ARCS);
        return ROOT_ENDS_QUARTER;
    }
    /* enter the bound, the other joint going on as it went */
    y[j - 1] = side * r->opts->bound;
    int i = 2 - j;
    it->mode = MODE_BOUND;
    it->joint = j;
    it->side = side;
    it->eps = r->u[i] >= 0 ? 1 : -1;
    arc_open(q, GD_PMP_ARC_ON_BOUND, r->t, y, it);
    return ROOT_NEW_ARC;
}

/* An on-bound arc met the other joint's bound, the diagonal, or Psi = 0:
 * the exit onto a singular arc, leaving the bound inward. */
static root_action_t bound_arc_root(quarter_run_t *r, const int *found)
{
    gd_pmp_quarter_t *q = r->q;
    gd_pmp_integrator_t *it = r->it;
    const double *y = r->y;
    if (found[BOUND_OTHER_JOINT]) {
        set_fail(q, GD_PMP_BAD_CORNER, y,
                 "on the bound phi%d = %+g the other joint reached its bound at (%.6f, "
                 "%.6f), off the anti-diagonal",
                 it->joint, it->side * it->bound, y[0], y[1]);
        return ROOT_ENDS_QUARTER;
    }
    if (found[BOUND_DIAGONAL]) {
        set_fail(q, GD_PMP_RETURNED_TO_DIAGONAL, y,
                 "the arc came back to the diagonal at (%.6f, %.6f)", y[0], y[1]);
        return ROOT_ENDS_QUARTER;
    }
    if (!found[BOUND_PSI])
        return ROOT_IGNORED;
    const gd_pmp_arc_t *arc = &q->arcs[q->narcs - 1];
    if (r->t - arc->t_entry < PMP_MIN_BOUND_ARC) {
        set_fail(q, GD_PMP_NU_NEGATIVE, y,
                 "at the entry to phi%d = %+g the multiplier nu would be negative: the "
                 "singular arc crosses the bound",
                 it->joint, it->side * it->bound);
        return ROOT_ENDS_QUARTER;
    }
    if (q->narcs >= GD_PMP_MAX_ARCS) {
        set_fail(q, GD_PMP_TOO_MANY_ARCS, y, "more than %d arcs", GD_PMP_MAX_ARCS);
        return ROOT_ENDS_QUARTER;
    }
    int j = it->joint - 1, i = 1 - j;
    double n_exit = hypot(r->l.a, r->l.b);
    if (n_exit == 0) {
        set_fail(q, GD_PMP_TANGENT_UNDEFINED, y,
                 "A = B = 0 at the exit from the bound at (%.6f, %.6f)", y[0], y[1]);
        return ROOT_ENDS_QUARTER;
    }
    double us[2] = {r->l.b / n_exit, -r->l.a / n_exit};
    double sig = (it->side * us[j] < 0) ? 1 : -1;
    if (fabs(us[j]) < PMP_EXIT_TANGENT)
        sig = (us[i] * it->eps > 0) ? 1 : -1;
    if (sig * us[i] * it->eps < 0) {
        set_fail(q, GD_PMP_EXIT_OUTWARD, y,
                 "leaving the bound phi%d = %+g at (%.6f, %.6f) the singular direction "
                 "reverses the motion of phi%d",
                 it->joint, it->side * it->bound, y[0], y[1], i + 1);
        return ROOT_ENDS_QUARTER;
    }
    it->mode = MODE_SINGULAR;
    it->sigma = sig;
    arc_open(q, GD_PMP_ARC_SINGULAR, r->t, y, it);
    return ROOT_NEW_ARC;
}

/* Accept the root a step stopped at: the end of the quarter, an event the
 * quarter ends with, or the start of a new arc (restarted here). */
static gd_status_t accept_root(quarter_run_t *r, root_action_t *act, gd_error_t *err)
{
    int found[GD_ODE_MAX_ROOTS] = {0};
    gd_status_t st = gd_ode_roots_found(r->it->ode, found, err);
    if (st != GD_OK)
        return st;
    if (found[ROOT_ANTI_DIAGONAL]) {
        if (r->it->mode == MODE_BOUND)
            r->q->corner_end = 1;
        *act = ROOT_ENDS_QUARTER;
        return GD_OK;
    }
    *act = r->it->mode == MODE_SINGULAR ? singular_arc_root(r, found) : bound_arc_root(r, found);
    if (*act != ROOT_NEW_ARC)
        return GD_OK;
    if ((st = restart(r->it, r->t, r->y, r->opts, err)) != GD_OK ||
        (st = observe(r->q, r->it, r->t, r->y, 0, r->lambda3_0, r->u, &r->l, &r->nu, 1, err)) !=
            GD_OK)
        return st;
    /* the event point again, with the new arc's control (a kink) */
    if (r->keep && r->q->nsamples)
        st = push_sample(r->q, r->t, r->y, r->u, err);
    return st;
}

/* The end state, the shooting residual and the end checks. */
static void quarter_finish(quarter_run_t *r)
{
    gd_pmp_quarter_t *q = r->q;
    const double *y = r->y;
    q->t_f = r->t;
    memcpy(q->z_f, y, sizeof q->z_f);
    if (q->outcome != GD_PMP_OK)
        return;
    q->residual = y[Z_L3];
    q->lambda_diff_f = y[Z_L1] - y[Z_L2];
    /* clockwise crossing of the anti-diagonal is along -(1, 1)/sqrt 2 */
    q->crossing_angle_f = atan2(fabs(r->u[0] - r->u[1]), -(r->u[0] + r->u[1]));
}

gd_status_t gd_pmp_quarter(gd_pmp_integrator_t *it, const gd_model_t *model,
                           const gd_pmp_opts_t *opts, double a, int keep_samples,
                           const gd_budget_t *budget, gd_pmp_quarter_t *q, gd_error_t *err)
{
    quarter_reset(q, a);
    quarter_run_t r = {.it = it, .model = model, .opts = opts, .q = q, .keep = keep_samples};
    double z[NZ];
    int started = 0;
    gd_status_t st = quarter_start(&r, a, z, &started, err);
    if (st != GD_OK || !started)
        return st;
    r.t = 0;
    r.y = gd_ode_state(it->ode);
    if ((st = restart(it, r.t, z, opts, err)) != GD_OK)
        return st;
    gd_ode_set_step_limit(it->ode, GD_PMP_MAX_STEPS);
    arc_open(q, it->mode == MODE_BOUND ? GD_PMP_ARC_ON_BOUND : GD_PMP_ARC_SINGULAR, r.t, z, it);
    if ((st = observe(q, it, r.t, z, keep_samples, r.lambda3_0, r.u, NULL, NULL, 1, err)) !=
        GD_OK)
        return st;
    for (;;) {
        gd_ode_event_t ev = GD_ODE_REACHED;
        int stop = 0;
        if ((st = integrate_arc_step(&r, budget, &ev, &stop, err)) != GD_OK)
            return st;
        if (stop)
            break;
        if (ev != GD_ODE_ROOT)
            continue;
        root_action_t act;
        if ((st = accept_root(&r, &act, err)) != GD_OK)
            return st;
        if (act == ROOT_ENDS_QUARTER)
            break;
    }
    quarter_finish(&r);
    return GD_OK;
}
