/* continuation: following the branches of PMP extremals (the shooting of
 * the paper's section "Optimal control using PMP", lambda3(t_f) = 0) over a
 * parameter by pseudo-arclength continuation, with the events where they
 * change; the method is described in continuation.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "continuation.h"
#include "internal/roots.h"
#include "internal/zero_level_saddles.h"

/* Causes of a failed evaluation beyond the quarter's outcomes. */
#define CAUSE_CORNER (GD_PMP_NOUTCOMES + 1)    /* a diagonal start reached the bound's corner */
#define CAUSE_NONPOSITIVE (GD_PMP_NOUTCOMES + 2) /* phi1(0) or the excess reached 0 */
#define CAUSE_OTHER_SIGN (GD_PMP_NOUTCOMES + 3)  /* bound arcs with x of the other sign */
#define CAUSE_NOCONV (GD_PMP_NOUTCOMES + 4)      /* the corrector did not converge */

#define CORRECTOR_MAX_ITER 12
#define CORRECTOR_TOL 1e-11      /* |dY| relative to 1 + |Y|: converged */
#define CORRECTOR_NOISE 1e-9     /* |dY| accepted when the iterations stall below it */
#define FD_REL 1e-7              /* forward-difference steps, relative to 1 + |value| */
#define SAME_ROOT 1e-7           /* two roots of one (family, goal) at one value: the same */
#define FOLD_S_TOL 1e-6          /* arclength bracket of a fold (p is quadratic there) */
#define MAX_HALVINGS 4           /* step halvings before an end is located */
#define MAX_SLOW_ENDS 3          /* corrector-only failures located before giving up */
#define BRENT_MAX_ITER 200
#define SCAN_ATOL_RATIO 1e-2     /* as gd_pmp_solve's scan */
#define JUMP_SLOPE_MARGIN 10
#define JUMP_NOISE 1e3

const char *gd_cont_param_name(gd_cont_param_t p)
{
    static const char *const n[GD_CONT_NPARAMS] = {"bound", "drag_ratio", "aspect_ratio",
                                                   "eta"};
    return p >= 0 && p < GD_CONT_NPARAMS ? n[p] : "unknown";
}

const char *gd_cont_event_name(gd_cont_event_kind_t k)
{
    static const char *const n[GD_CONT_NEVENTS] = {"fold", "end", "arc_sequence", "new_branch",
                                                   "zero_level"};
    return k >= 0 && k < GD_CONT_NEVENTS ? n[k] : "unknown";
}

static const char *cause_name(int cause)
{
    switch (cause) {
    case CAUSE_CORNER:
        return "reached_corner";
    case CAUSE_NONPOSITIVE:
        return "unknown_reached_zero"; /* corner family: the start leaves the corner for the diagonal */
    case CAUSE_OTHER_SIGN:
        return "other_sign";
    case CAUSE_NOCONV:
        return "corrector_failed";
    default:
        return gd_pmp_outcome_name((gd_pmp_outcome_t)cause);
    }
}

gd_status_t gd_cont_apply(gd_cont_param_t param, double value, gd_model_t *model,
                          gd_pmp_req_t *pmp, gd_error_t *err)
{
    int idx;
    switch (param) {
    case GD_CONT_BOUND:
        pmp->bound = value;
        /* the scan of diagonal starts stays inside the bound as the API's
         * default does (the start on the bound is the corner family) */
        if (pmp->phi1_0[1] > value - fmin(0.01, 0.1 * value))
            pmp->phi1_0[1] = value - fmin(0.01, 0.1 * value);
        if (!(pmp->phi1_0[1] > pmp->phi1_0[0]))
            pmp->phi1_0[0] = 0.5 * pmp->phi1_0[1];
        return GD_OK;
    case GD_CONT_DRAG_RATIO:
    case GD_CONT_ASPECT_RATIO:
        idx = gd_model_param_index(model->desc, gd_cont_param_name(param));
        if (idx < 0)
            return gd_error_set(err, GD_EINVAL, "parameter", "the model %s has no parameter %s",
                                model->desc ? model->desc->name : "?", gd_cont_param_name(param));
        model->params[idx] = value;
        return GD_OK;
    case GD_CONT_ETA:
        model->links[0] = model->links[2] = value * model->links[1];
        return GD_OK;
    default:
        return gd_error_set(err, GD_EINVAL, "parameter", "unknown parameter");
    }
}

typedef struct {
    int family, goal;
} fam_t;

typedef struct {
    int k;                     /* grid index */
    fam_t f;
    double u;
    int singular_only;         /* no bound arc: the same extremal for both goals */
} crossing_t;

typedef struct {
    double u, p;
} pt2_t;

typedef struct {
    const gd_cont_req_t *req;
    const gd_budget_t *budget;
    gd_budget_t quiet;
    gd_cont_result_t *res;
    gd_pmp_integrator_t *it;
    gd_pmp_quarter_t q;        /* the last evaluation's quarter */
    double pmin, pmax, dirp;
    int ngrid;
    double *grid;
    crossing_t *cross;
    size_t ncross, capcross, cappoints;
    int branch;                /* being followed */
    double s;                  /* its arclength */
    char synthetic_sig[GD_CONT_SIG_LEN]; /* the synthetic residual's arc sequence */
    double last_fold[2];       /* (u, p) of the branch's last fold reported */
} cont_t;

/* ---- the residual ---- */

static int has_bound_arc(const gd_pmp_quarter_t *q)
{
    for (size_t k = 0; k < q->narcs; k++)
        if (q->arcs[k].kind == GD_PMP_ARC_ON_BOUND)
            return 1;
    return 0;
}

/* R(u, p) of family f into *r; *cause 0 when the quarter reached the
 * anti-diagonal as an extremal of the goal, else why not.  scan: the scan's
 * looser tolerance (signs only). */
static gd_status_t eval(cont_t *c, fam_t f, double u, double p, int scan, double *r, int *cause,
                        gd_error_t *err)
{
    const gd_cont_req_t *req = c->req;
    gd_model_t m = req->model;
    gd_pmp_req_t pr = req->pmp;
    *r = NAN;
    *cause = 0;
    gd_status_t st = gd_cont_apply(req->param, p, &m, &pr, err);
    if (st != GD_OK)
        return st;
    if (req->synthetic) {
        memset(&c->q, 0, sizeof c->q);
        c->res->quarters++;
        char sig[GD_CONT_SIG_LEN] = "";
        int fail = req->synthetic(req->user, f.family, u, p, r, sig);
        if (fail) {
            *r = NAN;
            *cause = GD_PMP_LEFT_REGION;
        }
        snprintf(c->synthetic_sig, sizeof c->synthetic_sig, "%s", sig);
        return GD_OK;
    }
    if (!(u > 0)) {
        *cause = CAUSE_NONPOSITIVE;
        return GD_OK;
    }
    if (f.family == GD_CONT_DIAGONAL && pr.bound > 0 && !(u < pr.bound)) {
        *cause = CAUSE_CORNER;
        return GD_OK;
    }
    gd_pmp_opts_t o;
    memset(&o, 0, sizeof o);
    o.bound = pr.bound > 0 ? pr.bound : 0;
    o.rtol = scan ? fmax(pr.rtol, GD_PMP_SCAN_RTOL) : pr.rtol;
    o.atol = scan ? fmax(pr.atol, GD_PMP_SCAN_RTOL * SCAN_ATOL_RATIO) : pr.atol;
    o.max_angle = GD_PMP_MAX_ANGLE;
    o.max_length = GD_PMP_MAX_LENGTH;
    o.goal = f.goal;
    o.corner_start = f.family == GD_CONT_CORNER;
    st = gd_pmp_shoot(c->it, &m, &o, u, &c->quiet, &c->q, err);
    c->res->quarters++;
    if (st != GD_OK)
        return st;
    if (c->q.outcome != GD_PMP_OK) {
        *cause = (int)c->q.outcome;
        return GD_OK;
    }
    if (has_bound_arc(&c->q) && f.goal * c->q.z_f[6] < 0) {
        *cause = CAUSE_OTHER_SIGN;
        return GD_OK;
    }
    *r = c->q.residual;
    return GD_OK;
}

static void signature(const gd_pmp_quarter_t *q, char out[GD_CONT_SIG_LEN])
{
    size_t n = 0;
    out[0] = '\0';
    for (size_t k = 0; k < q->narcs && n + 8 < GD_CONT_SIG_LEN; k++) {
        const gd_pmp_arc_t *a = &q->arcs[k];
        if (a->kind == GD_PMP_ARC_SINGULAR)
            n += (size_t)snprintf(out + n, GD_CONT_SIG_LEN - n, "%sS", k ? " " : "");
        else
            n += (size_t)snprintf(out + n, GD_CONT_SIG_LEN - n, "%sB%d%c", k ? " " : "", a->joint,
                                  a->side > 0 ? '+' : '-');
    }
    if (q->corner_end && n + 8 < GD_CONT_SIG_LEN)
        snprintf(out + n, GD_CONT_SIG_LEN - n, " corner");
}

/* ---- Jacobian, tangent, corrector ---- */

typedef struct {
    double u, p;               /* the point */
    double ju, jp;             /* R_u, R_p */
    double tu, tp;             /* unit tangent */
    char sig[GD_CONT_SIG_LEN];
    double lambda3_0, x1;
    int iterations;
} state_t;

/* J at (u, p) by forward differences (backward where the forward point
 * fails), then the quarter at the point itself (left in c->q), its
 * signature and numbers.  *cause set when the point itself fails. */
static gd_status_t jacobian(cont_t *c, fam_t f, state_t *y, int *cause, gd_error_t *err)
{
    double r0, r1, ru = NAN, rp = NAN;
    int cs;
    double du = FD_REL * (1 + fabs(y->u)), dp = FD_REL * (1 + fabs(y->p));
    gd_status_t st = eval(c, f, y->u + du, y->p, 0, &r1, &cs, err);
    if (st == GD_OK && cs) {
        du = -du;
        st = eval(c, f, y->u + du, y->p, 0, &r1, &cs, err);
    }
    if (st != GD_OK)
        return st;
    ru = r1;
    int csu = cs;
    st = eval(c, f, y->u, y->p + dp, 0, &r1, &cs, err);
    if (st == GD_OK && cs) {
        dp = -dp;
        st = eval(c, f, y->u, y->p + dp, 0, &r1, &cs, err);
    }
    if (st != GD_OK)
        return st;
    rp = r1;
    int csp = cs;
    st = eval(c, f, y->u, y->p, 0, &r0, cause, err);
    if (st != GD_OK || *cause)
        return st;
    if (csu || csp) {
        *cause = csu ? csu : csp;
        return GD_OK;
    }
    y->ju = (ru - r0) / du;
    y->jp = (rp - r0) / dp;
    if (c->req->synthetic)
        snprintf(y->sig, sizeof y->sig, "%s", c->synthetic_sig);
    else
        signature(&c->q, y->sig);
    y->lambda3_0 = c->q.lambda3_0;
    y->x1 = c->q.z_f[6];
    return GD_OK;
}

/* The unit tangent (-R_p, R_u), oriented along (ou, op). */
static void tangent(state_t *y, double ou, double op)
{
    double tu = -y->jp, tp = y->ju, n = hypot(tu, tp);
    if (!(n > 0)) {
        tu = 0;
        tp = 1;
        n = 1;
    }
    tu /= n;
    tp /= n;
    if (tu * ou + tp * op < 0) {
        tu = -tu;
        tp = -tp;
    }
    y->tu = tu;
    y->tp = tp;
}

/* Newton (chord: the Jacobian of y) on {R(Y) = 0, t.(Y - y) = s} from the
 * predictor y + s t.  *cause non-zero when it failed (the quarter's outcome
 * at the last iterate, or CAUSE_NOCONV). */
static gd_status_t correct(cont_t *c, fam_t f, const state_t *y, double s, double *U, double *P,
                           int *iters, int *cause, gd_error_t *err)
{
    double u = y->u + s * y->tu, p = y->p + s * y->tp;
    double a = y->ju, b = y->jp, cc = y->tu, d = y->tp;
    double det = a * d - b * cc;
    *cause = 0;
    *iters = 0;
    if (!(fabs(det) > 0) || !isfinite(det)) {
        *cause = CAUSE_NOCONV;
        return GD_OK;
    }
    double prev = INFINITY;
    for (int k = 0; k < CORRECTOR_MAX_ITER; k++) {
        double r;
        gd_status_t st = eval(c, f, u, p, 0, &r, cause, err);
        if (st != GD_OK || *cause)
            return st;
        double g = cc * (u - y->u) + d * (p - y->p) - s;
        /* [a b; cc d] (du, dp) = (-r, -g) */
        double du = (b * g - r * d) / det, dp = (cc * r - a * g) / det;
        u += du;
        p += dp;
        *iters = k + 1;
        double n = hypot(du, dp), scale = 1 + hypot(u, p);
        if (n <= CORRECTOR_TOL * scale || (k >= 6 && n < CORRECTOR_NOISE * scale && n >= prev)) {
            *U = u;
            *P = p;
            return GD_OK;
        }
        if (k >= 2 && n > 2 * prev)
            break;             /* diverging */
        prev = n;
    }
    *cause = CAUSE_NOCONV;
    return GD_OK;
}

/* ---- output ---- */

static gd_status_t emit_point(cont_t *c, fam_t f, const state_t *y, double step, int on_grid,
                              gd_error_t *err)
{
    gd_cont_result_t *res = c->res;
    size_t maxp = c->req->max_points ? c->req->max_points : GD_CONT_MAX_POINTS;
    if (res->npoints >= maxp) {
        res->truncated = 1;
        return GD_OK;
    }
    if (res->npoints == c->cappoints) {
        size_t cap = c->cappoints ? 2 * c->cappoints : 256;
        gd_cont_point_t *np = realloc(res->points, cap * sizeof *np);
        if (!np)
            return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
        res->points = np;
        c->cappoints = cap;
    }
    gd_cont_point_t *pt = &res->points[res->npoints];
    memset(pt, 0, sizeof *pt);
    pt->branch = c->branch;
    pt->family = (gd_cont_family_t)f.family;
    pt->goal = f.goal;
    pt->parameter = y->p;
    pt->unknown = y->u;
    gd_model_t m = c->req->model;
    gd_pmp_req_t pr = c->req->pmp;
    gd_status_t st = gd_cont_apply(c->req->param, y->p, &m, &pr, err);
    if (st != GD_OK)
        return st;
    pt->phi1_0 = f.family == GD_CONT_CORNER ? pr.bound : y->u;
    pt->lambda3_0 = y->lambda3_0;
    pt->x = 4 * fabs(y->x1);
    pt->direction = y->x1 >= 0 ? GD_DIR_CW : GD_DIR_CCW;
    snprintf(pt->arcs, sizeof pt->arcs, "%s%.80s", f.family == GD_CONT_CORNER ? "corner " : "",
             y->sig);
    pt->jacobian[0] = y->ju;
    pt->jacobian[1] = y->jp;
    pt->tangent[0] = y->tu;
    pt->tangent[1] = y->tp;
    pt->step = step;
    pt->iterations = y->iterations;
    pt->on_grid = on_grid;
    pt->s = c->s;
    if (c->req->local_check) {
        gd_pmp_opts_t o;
        memset(&o, 0, sizeof o);
        o.bound = pr.bound > 0 ? pr.bound : 0;
        o.rtol = pr.rtol;
        o.atol = pr.atol;
        o.max_angle = GD_PMP_MAX_ANGLE;
        o.max_length = GD_PMP_MAX_LENGTH;
        o.goal = f.goal;
        o.corner_start = f.family == GD_CONT_CORNER;
        pr.local_check = 1;
        gd_pmp_solution_t sol;
        gd_error_t e;
        gd_error_init(&e);
        st = gd_pmp_solution_at(&m, &pr, &o, y->u, &c->quiet, &sol, &e);
        c->res->quarters++;
        if (st == GD_OK) {
            pt->x = sol.displacement[0];
            pt->local_done = sol.local.done;
            pt->local_passed = sol.local.done && sol.local.passed;
            pt->local_max_dx = sol.local.max_dx;
            pt->local_tolerance = sol.local.tolerance;
            gd_pmp_solution_free(&sol);
        } else if (st == GD_ECANCELLED || st == GD_ELIMIT || st == GD_ENOMEM) {
            *err = e;
            return st;
        }
    }
    res->npoints++;
    gd_cont_branch_t *br = &res->branches[c->branch];
    br->npoints++;
    br->range[0] = fmin(br->range[0], y->p);
    br->range[1] = fmax(br->range[1], y->p);
    if (c->req->on_point)
        c->req->on_point(c->req->user, pt);
    return GD_OK;
}

static void emit_event_at(cont_t *c, gd_cont_event_kind_t kind, double p, double lo, double hi,
                          double u, const char *cause, const char *before, const char *after,
                          const char *message, const double where[2], int images)
{
    gd_cont_result_t *res = c->res;
    if (res->nevents >= GD_CONT_MAX_EVENTS)
        return;
    gd_cont_event_t *ev = &res->events[res->nevents++];
    memset(ev, 0, sizeof *ev);
    ev->kind = kind;
    ev->branch = c->branch;
    ev->parameter = p;
    ev->bracket[0] = fmin(lo, hi);
    ev->bracket[1] = fmax(lo, hi);
    ev->unknown = u;
    ev->where[0] = where ? where[0] : NAN;
    ev->where[1] = where ? where[1] : NAN;
    ev->images = images;
    snprintf(ev->cause, sizeof ev->cause, "%s", cause ? cause : "");
    snprintf(ev->before, sizeof ev->before, "%s", before ? before : "");
    snprintf(ev->after, sizeof ev->after, "%s", after ? after : "");
    snprintf(ev->message, sizeof ev->message, "%s", message ? message : "");
    if (c->req->on_event)
        c->req->on_event(c->req->user, ev);
}

static void emit_event(cont_t *c, gd_cont_event_kind_t kind, double p, double lo, double hi,
                       double u, const char *cause, const char *before, const char *after,
                       const char *message)
{
    emit_event_at(c, kind, p, lo, hi, u, cause, before, after, message, NULL, 0);
}

/* ---- grid values: exact solves where a branch crosses them ---- */

static int is_known(const cont_t *c, int k, fam_t f, double u, int singular_only)
{
    for (size_t i = 0; i < c->ncross; i++) {
        const crossing_t *x = &c->cross[i];
        if (x->k != k || x->f.family != f.family)
            continue;
        if (x->f.goal != f.goal && !(x->singular_only && singular_only))
            continue;
        if (fabs(x->u - u) < SAME_ROOT * (1 + fabs(u)))
            return 1;
    }
    return 0;
}

static gd_status_t add_crossing(cont_t *c, int k, fam_t f, double u, int singular_only,
                                gd_error_t *err)
{
    if (c->ncross == c->capcross) {
        size_t cap = c->capcross ? 2 * c->capcross : 64;
        crossing_t *n = realloc(c->cross, cap * sizeof *n);
        if (!n)
            return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
        c->cross = n;
        c->capcross = cap;
    }
    c->cross[c->ncross++] = (crossing_t){k, f, u, singular_only};
    return GD_OK;
}

/* Solve R(u, p) = 0 at fixed p by the secant method from u0 (slope ju). */
static gd_status_t solve_at(cont_t *c, fam_t f, double p, double u0, double ju, double *u,
                            int *cause, gd_error_t *err)
{
    double ua = u0, ra;
    gd_status_t st = eval(c, f, ua, p, 0, &ra, cause, err);
    if (st != GD_OK || *cause)
        return st;
    if (!(fabs(ju) > 0)) {
        *cause = CAUSE_NOCONV;
        return GD_OK;
    }
    double ub = ua - ra / ju, rb;
    for (int k = 0; k < 30; k++) {
        st = eval(c, f, ub, p, 0, &rb, cause, err);
        if (st != GD_OK || *cause)
            return st;
        if (rb == 0 || fabs(ub - ua) <= 1e-13 * (1 + fabs(ub))) {
            *u = ub;
            return GD_OK;
        }
        double slope = (rb - ra) / (ub - ua);
        if (!(fabs(slope) > 0) || !isfinite(slope))
            break;
        ua = ub;
        ra = rb;
        ub = ub - rb / slope;
    }
    /* noise-limited: accept the last iterate when it moved little */
    if (fabs(ub - ua) < 1e-10 * (1 + fabs(ub))) {
        *u = ub;
        return GD_OK;
    }
    *cause = CAUSE_NOCONV;
    return GD_OK;
}

/* Grid values strictly between y and Y (and Y's own when on one). */
static gd_status_t cross_grid(cont_t *c, fam_t f, const state_t *y, const state_t *Y,
                              gd_error_t *err)
{
    double lo = fmin(y->p, Y->p), hi = fmax(y->p, Y->p);
    for (int k = 0; k < c->ngrid; k++) {
        double g = c->grid[k];
        if (!(g > lo && g <= hi) && !(g == y->p && Y->p == y->p))
            continue;
        if (g == y->p)
            continue;
        double w = (g - y->p) / (Y->p - y->p);
        double u0 = y->u + w * (Y->u - y->u), ju = y->ju + w * (Y->ju - y->ju), u;
        int cause;
        gd_status_t st = solve_at(c, f, g, u0, ju, &u, &cause, err);
        if (st != GD_OK)
            return st;
        if (cause)
            continue;
        state_t z = {.u = u, .p = g};
        st = jacobian(c, f, &z, &cause, err);
        if (st != GD_OK)
            return st;
        if (cause)
            continue;
        tangent(&z, Y->tu, Y->tp);
        if ((st = add_crossing(c, k, f, u, !has_bound_arc(&c->q), err)) != GD_OK)
            return st;
        st = emit_point(c, f, &z, 0, 1, err); /* s: the step's start */
        if (st != GD_OK)
            return st;
    }
    return GD_OK;
}

/* ---- events: bisection on the arclength of a step ---- */

/* The corrected point at arclength s from y with its Jacobian; *cause when
 * it fails. */
static gd_status_t point_at(cont_t *c, fam_t f, const state_t *y, double s, state_t *z,
                            int *cause, gd_error_t *err)
{
    double U, P;
    int iters;
    gd_status_t st = correct(c, f, y, s, &U, &P, &iters, cause, err);
    if (st != GD_OK || *cause)
        return st;
    z->u = U;
    z->p = P;
    z->iterations = iters;
    st = jacobian(c, f, z, cause, err);
    if (st != GD_OK || *cause)
        return st;
    tangent(z, y->tu, y->tp);
    return GD_OK;
}

/* A fold inside (0, h): where the tangent's p component changes sign. */
static gd_status_t locate_fold(cont_t *c, fam_t f, const state_t *y, double h, state_t *fold,
                               double bracket[2], gd_error_t *err)
{
    double s0 = 0, s1 = h;
    state_t a = *y, b = *y;
    int have_b = 0;
    while (s1 - s0 > FOLD_S_TOL) {
        double sm = 0.5 * (s0 + s1);
        state_t z;
        int cause;
        gd_status_t st = point_at(c, f, y, sm, &z, &cause, err);
        if (st != GD_OK)
            return st;
        if (cause)
            break;
        if (z.tp * y->tp > 0) {
            s0 = sm;
            a = z;
        } else {
            s1 = sm;
            b = z;
            have_b = 1;
        }
    }
    *fold = a;
    bracket[0] = a.p;
    bracket[1] = have_b ? b.p : a.p;
    /* the extremal p of the bracket is the fold's value (p is quadratic in s) */
    if (have_b && (b.p - a.p) * y->tp > 0)
        *fold = b;
    return GD_OK;
}

/* The first change of the arc sequence inside (0, h]. */
static gd_status_t locate_sequence(cont_t *c, fam_t f, const state_t *y, double h,
                                   state_t *before, state_t *after, double bracket[2],
                                   gd_error_t *err)
{
    double s0 = 0, s1 = h;
    *before = *y;
    while ((s1 - s0) > GD_CONT_EVENT_TOL) {
        double sm = 0.5 * (s0 + s1);
        state_t z;
        int cause;
        gd_status_t st = point_at(c, f, y, sm, &z, &cause, err);
        if (st != GD_OK)
            return st;
        if (!cause && strcmp(z.sig, y->sig) == 0) {
            s0 = sm;
            *before = z;
        } else {
            s1 = sm; /* a failing trial counts as changed: it is no longer the same sequence */
            if (!cause)
                *after = z;
        }
    }
    /* the bracket in p: the last point with the old sequence and the
     * predicted p of the first trial without it */
    bracket[0] = before->p;
    bracket[1] = before->p + (s1 - s0) * before->tp;
    return GD_OK;
}

/* Where the corrector stops succeeding inside (0, h): *good the last
 * point that works (y itself when none), *bad_p the predicted parameter of
 * the first that fails, *cause its cause. */
static gd_status_t locate_end(cont_t *c, fam_t f, const state_t *y, double h, state_t *good,
                              double *good_s, double *bad_p, int *bad_cause, gd_error_t *err)
{
    double s0 = 0, s1 = h;
    *good = *y;
    *good_s = 0;
    *bad_p = y->p + h * y->tp;
    while (s1 - s0 > GD_CONT_EVENT_TOL) {
        double sm = 0.5 * (s0 + s1);
        state_t z;
        int cause;
        gd_status_t st = point_at(c, f, y, sm, &z, &cause, err);
        if (st != GD_OK)
            return st;
        if (cause) {
            s1 = sm;
            *bad_cause = cause;
            *bad_p = y->p + sm * y->tp;
        } else {
            s0 = sm;
            *good = z;
            *good_s = sm;
        }
    }
    return GD_OK;
}

/* ---- following one branch one way ---- */

static int in_range(const cont_t *c, double p)
{
    return p >= c->pmin && p <= c->pmax;
}

/* A point whose parameter is a grid value was emitted by cross_grid. */
static int on_grid_value(const cont_t *c, double p)
{
    for (int k = 0; k < c->ngrid; k++)
        if (fabs(c->grid[k] - p) <= 1e-12 * (1 + fabs(p)))
            return 1; /* from + k max_step and a step's sum may differ in the last bit */
    return 0;
}

static gd_status_t follow(cont_t *c, fam_t f, state_t y, char end[48], gd_error_t *err)
{
    const gd_cont_req_t *req = c->req;
    double h = req->max_step;
    int halvings = 0, slow_ends = 0, last_cause = 0;
    gd_status_t st = GD_OK;
    c->s = 0;
    c->last_fold[0] = c->last_fold[1] = NAN;
    double sdir = 1;
    for (;;) {
        if ((st = gd_budget_check(c->budget, "the continuation", err)) != GD_OK)
            return st;
        size_t maxp = req->max_points ? req->max_points : GD_CONT_MAX_POINTS;
        if (c->res->npoints >= maxp) {
            c->res->truncated = 1;
            snprintf(end, 48, "max_points");
            return GD_OK;
        }
        double U, P;
        int iters, cause;
        if ((st = correct(c, f, &y, h, &U, &P, &iters, &cause, err)) != GD_OK)
            return st;
        state_t Y = {.u = U, .p = P, .iterations = iters};
        if (!cause) {
            if ((st = jacobian(c, f, &Y, &cause, err)) != GD_OK)
                return st;
            if (!cause)
                tangent(&Y, y.tu, y.tp);
        }
        if (cause) {
            last_cause = cause;
            if (halvings < MAX_HALVINGS) {
                halvings++;
                h *= 0.5;
                continue;
            }
            state_t good;
            double good_s, bad_p;
            int bad_cause = cause;
            if ((st = locate_end(c, f, &y, h, &good, &good_s, &bad_p, &bad_cause, err)) != GD_OK)
                return st;
            if (good_s > 0) {
                if ((st = cross_grid(c, f, &y, &good, err)) != GD_OK)
                    return st;
                if (!in_range(c, good.p)) {
                    snprintf(end, 48, "parameter_range");
                    return GD_OK;
                }
                c->s += sdir * good_s;
                if ((st = emit_point(c, f, &good, good_s, 0, err)) != GD_OK)
                    return st;
            }
            if (bad_cause == CAUSE_NOCONV && ++slow_ends <= MAX_SLOW_ENDS && good_s > 0) {
                /* the corrector, not the branch: go on with smaller steps */
                y = good;
                h = 0.5 * good_s;
                halvings = 0;
                continue;
            }
            char msg[256];
            snprintf(msg, sizeof msg,
                     "the branch ends between %s = %.10g and %.10g: %s (last point %s, unknown "
                     "%.10g)",
                     gd_cont_param_name(req->param), good.p, bad_p, cause_name(bad_cause),
                     good.sig, good.u);
            emit_event(c, GD_CONT_EV_END, good.p, good.p, bad_p, good.u, cause_name(bad_cause),
                       good.sig, "", msg);
            snprintf(end, 48, "%s", cause_name(bad_cause));
            return GD_OK;
        }
        (void)last_cause;
        /* a fold in this step */
        if (Y.tp * y.tp < 0) {
            state_t fold;
            double br[2];
            if ((st = locate_fold(c, f, &y, h, &fold, br, err)) != GD_OK)
                return st;
            /* noise at the fold can flip the tangent twice more: one fold */
            int again = fabs(fold.p - c->last_fold[1]) < 10 * GD_CONT_EVENT_TOL &&
                        fabs(fold.u - c->last_fold[0]) < 1e-4 * (1 + fabs(fold.u));
            c->last_fold[0] = fold.u;
            c->last_fold[1] = fold.p;
            char msg[256];
            snprintf(msg, sizeof msg,
                     "fold at %s = %.10g (unknown %.10g): two extremals of the family meet; "
                     "followed around it",
                     gd_cont_param_name(req->param), fold.p, fold.u);
            if (!again)
                emit_event(c, GD_CONT_EV_FOLD, fold.p, br[0], br[1], fold.u, "", fold.sig,
                           fold.sig, msg);
        }
        if (strcmp(Y.sig, y.sig) != 0) {
            state_t before, after = Y;
            double br[2];
            if ((st = locate_sequence(c, f, &y, h, &before, &after, br, err)) != GD_OK)
                return st;
            char msg[256];
            double at = 0.5 * (br[0] + br[1]);
            snprintf(msg, sizeof msg, "arc sequence %.90s -> %.90s at %s = %.10g", before.sig,
                     after.sig, gd_cont_param_name(req->param), at);
            emit_event(c, GD_CONT_EV_ARC_SEQUENCE, at, br[0], br[1], before.u, "", before.sig,
                       after.sig, msg);
        }
        if ((st = cross_grid(c, f, &y, &Y, err)) != GD_OK)
            return st;
        if (!in_range(c, Y.p)) {
            snprintf(end, 48, "parameter_range");
            return GD_OK;
        }
        c->s += sdir * h;
        if (!on_grid_value(c, Y.p) && (st = emit_point(c, f, &Y, h, 0, err)) != GD_OK)
            return st;
        y = Y;
        halvings = 0;
        if (iters <= 2)
            h = fmin(1.5 * h, req->max_step);
        else if (iters >= 6)
            h *= 0.7;
    }
}

/* ---- rescans ---- */

typedef struct {
    fam_t f;
    double u;
} seed_t;

typedef struct {
    seed_t s[GD_PMP_MAX_SOLUTIONS * 4];
    int n;
} seeds_t;

static gd_status_t brent_fn(void *data, double x, double *fx, gd_error_t *err);

typedef struct {
    cont_t *c;
    fam_t f;
    double p;
    int cause;
} bdata_t;

static gd_status_t brent_fn(void *data, double x, double *fx, gd_error_t *err)
{
    bdata_t *b = data;
    gd_status_t st = eval(b->c, b->f, x, b->p, 0, fx, &b->cause, err);
    if (st == GD_OK && b->cause)
        return gd_error_set(err, GD_ENOCONV, NULL, "%s", cause_name(b->cause));
    return st;
}

/* One (family, goal) at grid value k: sign changes of the scan not
 * explained by a known crossing, refined to roots. */
static gd_status_t rescan_family(cont_t *c, int k, fam_t f, seeds_t *out, gd_error_t *err)
{
    const gd_cont_req_t *req = c->req;
    double p = c->grid[k];
    gd_model_t m = req->model;
    gd_pmp_req_t pr = req->pmp;
    gd_status_t st = gd_cont_apply(req->param, p, &m, &pr, err);
    if (st != GD_OK)
        return st;
    if (f.family == GD_CONT_CORNER && !(pr.bound > 0))
        return GD_OK;
    int n = pr.samples;
    double *x = malloc((size_t)n * sizeof *x), *r = malloc((size_t)n * sizeof *r),
           *dt = malloc((size_t)n * sizeof *dt);
    if (!x || !r || !dt) {
        free(x);
        free(r);
        free(dt);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    }
    double scale = 1;
    if (f.family == GD_CONT_CORNER) {
        gd_pmp_local_t l;
        const double corner[2] = {pr.bound, pr.bound};
        gd_error_t e;
        gd_error_init(&e);
        if (gd_pmp_local(&m, corner, 0, 0, &l, &e) == GD_OK) {
            double l3 = l.psi / l.curv[2];
            if (isfinite(l3) && fabs(l3) > 1)
                scale = fabs(l3);
        }
    }
    for (int i = 0; i < n && st == GD_OK; i++) {
        if (f.family == GD_CONT_DIAGONAL) {
            x[i] = pr.phi1_0[0] + (pr.phi1_0[1] - pr.phi1_0[0]) * i / (n - 1);
        } else {
            double tau = (i + 1.0) / (n + 1.0);
            x[i] = scale * tau / (1 - tau);
        }
        int cause;
        st = eval(c, f, x[i], p, 1, &r[i], &cause, err);
        dt[i] = c->q.dtheta_0;
        if (cause)
            r[i] = NAN;
    }
    for (int i = 0; i + 1 < n && st == GD_OK; i++) {
        if (!isfinite(r[i]) || !isfinite(r[i + 1]))
            continue;
        if ((r[i] > 0) == (r[i + 1] > 0) && r[i] != 0 && r[i + 1] != 0)
            continue;
        if (r[i] == 0 && i > 0)
            continue;
        if (f.family == GD_CONT_DIAGONAL && dt[i] * dt[i + 1] < 0)
            continue; /* through the pole of lambda3(0) where D_theta = 0 */
        int known = 0;
        for (size_t q = 0; q < c->ncross && !known; q++) {
            const crossing_t *cr = &c->cross[q];
            known = cr->k == k && cr->f.family == f.family &&
                    (cr->f.goal == f.goal || cr->singular_only) && cr->u >= x[i] &&
                    cr->u <= x[i + 1];
        }
        if (known)
            continue;
        bdata_t bd = {c, f, p, 0};
        double fa, fb, root, froot;
        gd_error_t e;
        gd_error_init(&e);
        gd_status_t rs = brent_fn(&bd, x[i], &fa, &e);
        if (rs == GD_OK)
            rs = brent_fn(&bd, x[i + 1], &fb, &e);
        if (rs == GD_OK && (fa > 0) == (fb > 0) && fa != 0 && fb != 0)
            continue;
        if (rs == GD_OK)
            rs = gd_root_brent(brent_fn, &bd, x[i], x[i + 1], fa, fb, pr.phi_tol, BRENT_MAX_ITER,
                               &c->quiet, &root, &froot, &e);
        if (rs == GD_ECANCELLED || rs == GD_ELIMIT || rs == GD_ENOMEM) {
            st = gd_budget_check(c->budget, "the continuation's rescan", err);
            if (st == GD_OK && rs == GD_ENOMEM)
                st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
            if (st != GD_OK)
                break;
            continue;
        }
        if (rs != GD_OK)
            continue;
        double slope = fabs(fb - fa) / (x[i + 1] - x[i]);
        double allowed = JUMP_SLOPE_MARGIN * slope * pr.phi_tol +
                         JUMP_NOISE * pr.rtol * (1 + fabs(fa) + fabs(fb));
        if (fabs(froot) > allowed)
            continue; /* a jump across zero, not an extremal */
        int cause;
        double rr;
        if ((st = eval(c, f, root, p, 0, &rr, &cause, err)) != GD_OK)
            break;
        if (cause)
            continue;
        int sing = !has_bound_arc(&c->q);
        if (is_known(c, k, f, root, sing))
            continue;
        int dup = 0;
        for (int q = 0; q < out->n; q++)
            dup |= out->s[q].f.family == f.family &&
                   (out->s[q].f.goal == f.goal || sing) &&
                   fabs(out->s[q].u - root) < SAME_ROOT * (1 + fabs(root));
        if (!dup && out->n < (int)(sizeof out->s / sizeof out->s[0]))
            out->s[out->n++] = (seed_t){f, root};
    }
    free(x);
    free(r);
    free(dt);
    return st;
}

static gd_status_t rescan(cont_t *c, int k, seeds_t *out, gd_error_t *err)
{
    out->n = 0;
    int bounded = c->req->pmp.bound > 0 || c->req->param == GD_CONT_BOUND;
    gd_status_t st = GD_OK;
    for (int g = 0; g < (bounded ? 2 : 1) && st == GD_OK; g++)
        for (int fam = 0; fam < (bounded ? 2 : 1) && st == GD_OK; fam++)
            st = rescan_family(c, k, (fam_t){fam, g == 0 ? 1 : -1}, out, err);
    return st;
}

/* Follow a seed found at grid value k both ways (only inward at the ends). */
static gd_status_t follow_seed(cont_t *c, int k, const seed_t *sd, gd_error_t *err)
{
    gd_cont_result_t *res = c->res;
    if (res->nbranches >= GD_CONT_MAX_BRANCHES)
        return GD_OK;
    double p = c->grid[k];
    state_t y = {.u = sd->u, .p = p};
    int cause;
    gd_status_t st = jacobian(c, sd->f, &y, &cause, err);
    if (st != GD_OK || cause)
        return st;
    gd_cont_branch_t *br = &res->branches[res->nbranches];
    memset(br, 0, sizeof *br);
    br->id = (int)res->nbranches;
    br->family = (gd_cont_family_t)sd->f.family;
    br->goal = sd->f.goal;
    br->seed_parameter = p;
    br->seed_unknown = sd->u;
    br->range[0] = br->range[1] = p;
    c->branch = br->id;
    res->nbranches++;
    if (k > 0) {
        char msg[256];
        snprintf(msg, sizeof msg,
                 "a new %s branch (goal %+d) found by the rescan at %s = %.10g, unknown %.10g",
                 sd->f.family == GD_CONT_CORNER ? "corner" : "diagonal", sd->f.goal,
                 gd_cont_param_name(c->req->param), p, sd->u);
        emit_event(c, GD_CONT_EV_NEW_BRANCH, p, p, p, sd->u, "", y.sig, "", msg);
    }
    if ((st = add_crossing(c, k, sd->f, sd->u, !has_bound_arc(&c->q), err)) != GD_OK)
        return st;
    tangent(&y, 0, c->dirp);
    c->s = 0;
    if ((st = emit_point(c, sd->f, &y, 0, 1, err)) != GD_OK)
        return st;
    snprintf(br->end_forward, sizeof br->end_forward, "parameter_range");
    snprintf(br->end_backward, sizeof br->end_backward, "parameter_range");
    if (k + 1 < c->ngrid && (st = follow(c, sd->f, y, br->end_forward, err)) != GD_OK)
        return st;
    if (k > 0) {
        state_t b = y;
        b.tu = -y.tu;
        b.tp = -y.tp;
        st = follow(c, sd->f, b, br->end_backward, err);
    }
    return st;
}

/* ---- zero-level topology: saddles of H_x crossing 0 ---- */

#define SADDLE_MATCH 0.3        /* rad: a saddle at the next rescan value is the same one */
#define SADDLE_VALUE_FLOOR 1e-12 /* |H| below this has no sign (a degenerate model: H = 0) */

typedef struct {
    double p, lo, hi;
    double where[2];
    int images;
} zl_cross_t;

/* The model at parameter p. */
static gd_status_t model_at(const cont_t *c, double p, gd_model_t *m, gd_error_t *err)
{
    gd_pmp_req_t pr = c->req->pmp;
    *m = c->req->model;
    return gd_cont_apply(c->req->param, p, m, &pr, err);
}

/* The saddles at grid value k against those at k - 1 (in *prev, replaced
 * by the new ones): every sign change bisected to GD_CONT_EVENT_TOL and
 * reported, mirror images at one value as one event. */
static gd_status_t zero_level_step(cont_t *c, int k, gd_zl_saddles_t *prev, gd_error_t *err)
{
    gd_model_t m;
    gd_status_t st = model_at(c, c->grid[k], &m, err);
    if (st != GD_OK)
        return st;
    gd_zl_saddles_t cur;
    if ((st = gd_zl_saddles(&m, &c->quiet, &cur, err)) != GD_OK)
        return st;
    zl_cross_t xs[GD_ZL_MAX_SADDLES];
    int nx = 0;
    for (int i = 0; k > 0 && i < prev->n && st == GD_OK; i++) {
        const gd_zl_saddle_t *a = &prev->s[i];
        int best = -1;
        double bd = SADDLE_MATCH;
        for (int q = 0; q < cur.n; q++) {
            double d = hypot(cur.s[q].phi[0] - a->phi[0], cur.s[q].phi[1] - a->phi[1]);
            if (d < bd) {
                bd = d;
                best = q;
            }
        }
        if (best < 0 || !(fabs(a->h) > SADDLE_VALUE_FLOOR) ||
            !(fabs(cur.s[best].h) > SADDLE_VALUE_FLOOR) || (a->h > 0) == (cur.s[best].h > 0))
            continue;
        double lo = c->grid[k - 1], hi = c->grid[k];
        gd_zl_saddle_t slo = *a, shi = cur.s[best];
        while (fabs(hi - lo) > GD_CONT_EVENT_TOL) {
            double mid = 0.5 * (lo + hi);
            double w = (mid - c->grid[k - 1]) / (c->grid[k] - c->grid[k - 1]);
            double p0[2] = {a->phi[0] + w * (cur.s[best].phi[0] - a->phi[0]),
                            a->phi[1] + w * (cur.s[best].phi[1] - a->phi[1])};
            gd_zl_saddle_t s;
            int found;
            if ((st = model_at(c, mid, &m, err)) != GD_OK ||
                (st = gd_zl_saddle_near(&m, p0, &c->quiet, &s, &found, err)) != GD_OK)
                break;
            if (!found)
                break; /* the saddle is lost between: report the bracket reached */
            if ((s.h > 0) == (a->h > 0)) {
                lo = mid;
                slo = s;
            } else {
                hi = mid;
                shi = s;
            }
        }
        if (st != GD_OK)
            break;
        double at = 0.5 * (lo + hi);
        int merged = 0;
        for (int q = 0; q < nx && !merged; q++)
            if (fabs(xs[q].p - at) < 10 * GD_CONT_EVENT_TOL) {
                xs[q].images++;
                merged = 1;
            }
        if (!merged && nx < GD_ZL_MAX_SADDLES)
            xs[nx++] = (zl_cross_t){at, lo, hi, {0.5 * (slo.phi[0] + shi.phi[0]),
                                                 0.5 * (slo.phi[1] + shi.phi[1])}, 1};
    }
    for (int q = 0; q < nx && st == GD_OK; q++) {
        char msg[256];
        snprintf(msg, sizeof msg,
                 "a saddle of H_x at (%.6f, %.6f) (and %d mirror images) crosses 0 at %s = "
                 "%.10g: the zero-level set of H_x changes topology there",
                 xs[q].where[0], xs[q].where[1], xs[q].images - 1,
                 gd_cont_param_name(c->req->param), xs[q].p);
        int save = c->branch;
        c->branch = -1;
        emit_event_at(c, GD_CONT_EV_ZERO_LEVEL, xs[q].p, xs[q].lo, xs[q].hi, NAN, "", "H_x > 0"
                      , "H_x < 0", msg, xs[q].where, xs[q].images);
        c->branch = save;
    }
    *prev = cur;
    return st;
}

/* A seed at an accepted point of a branch of its family and goal: a
 * branch that ended on the grid value without crossing it. */
static int near_point(const cont_t *c, fam_t f, double u, double p)
{
    for (size_t i = 0; i < c->res->npoints; i++) {
        const gd_cont_point_t *q = &c->res->points[i];
        if (q->family == (gd_cont_family_t)f.family && q->goal == f.goal &&
            fabs(q->parameter - p) < 10 * GD_CONT_EVENT_TOL &&
            fabs(q->unknown - u) < 1e-5 * (1 + fabs(u)))
            return 1;
    }
    return 0;
}

gd_status_t gd_continuation(const gd_cont_req_t *req, const gd_budget_t *budget,
                            gd_cont_result_t *res, gd_error_t *err)
{
    memset(res, 0, sizeof *res);
    if (!(req->max_step > 0) || !isfinite(req->from) || !isfinite(req->to) ||
        req->from == req->to)
        return gd_error_set(err, GD_EINVAL, "parameter",
                            "a continuation needs from != to and max_step > 0");
    if (req->param == GD_CONT_BOUND && !(fmin(req->from, req->to) > 0))
        return gd_error_set(err, GD_EINVAL, "parameter", "the bound must stay positive");
    double span = fabs(req->to - req->from);
    double nsteps = ceil(span / req->max_step - 1e-9);
    if (nsteps + 1 > GD_CONT_MAX_GRID)
        return gd_error_set(err, GD_EINVAL, "max_step",
                            "max_step gives more than %d rescans of the range",
                            GD_CONT_MAX_GRID - 1);
    cont_t c;
    memset(&c, 0, sizeof c);
    c.req = req;
    c.budget = budget;
    c.quiet = gd_budget_quiet(budget);
    c.res = res;
    c.pmin = fmin(req->from, req->to);
    c.pmax = fmax(req->from, req->to);
    c.dirp = req->to > req->from ? 1 : -1;
    c.ngrid = (int)nsteps + 1;
    c.grid = malloc((size_t)c.ngrid * sizeof *c.grid);
    if (!c.grid)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    for (int k = 0; k < c.ngrid; k++)
        c.grid[k] = k + 1 == c.ngrid ? req->to : req->from + c.dirp * req->max_step * k;
    gd_status_t st = gd_pmp_integrator_new(&c.it, err);
    int zero_level = req->zero_level && req->param != GD_CONT_BOUND && !req->synthetic;
    gd_zl_saddles_t *saddles = zero_level ? calloc(1, sizeof *saddles) : NULL;
    if (st == GD_OK && zero_level && !saddles)
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    for (int k = 0; k < c.ngrid && st == GD_OK; k++) {
        if (zero_level && (st = zero_level_step(&c, k, saddles, err)) != GD_OK)
            break;
        gd_budget_progress(budget, (double)k / c.ngrid, "rescan");
        seeds_t seeds;
        st = rescan(&c, k, &seeds, err);
        res->ngrid = k + 1;
        for (int i = 0; i < seeds.n && st == GD_OK; i++) {
            /* a branch followed from an earlier seed may have crossed it */
            int cause;
            double rr;
            st = eval(&c, seeds.s[i].f, seeds.s[i].u, c.grid[k], 0, &rr, &cause, err);
            if (st != GD_OK)
                break;
            if (cause || is_known(&c, k, seeds.s[i].f, seeds.s[i].u, !has_bound_arc(&c.q)) ||
                near_point(&c, seeds.s[i].f, seeds.s[i].u, c.grid[k]))
                continue;
            gd_budget_progress(budget, (k + 0.5) / c.ngrid, "follow");
            st = follow_seed(&c, k, &seeds.s[i], err);
        }
    }
    free(saddles);
    gd_pmp_quarter_free(&c.q);
    gd_pmp_integrator_free(c.it);
    free(c.grid);
    free(c.cross);
    if (st != GD_OK) {
        gd_cont_result_free(res);
        return st;
    }
    gd_budget_progress(budget, 1.0, "follow");
    return GD_OK;
}

void gd_cont_result_free(gd_cont_result_t *res)
{
    if (!res)
        return;
    free(res->points);
    res->points = NULL;
    res->npoints = 0;
}
