/* ode: CVODE (Adams-Moulton, fixed-point iteration) behind one interface
 * (see ode.h).  Everything that differs between SUNDIALS 6 and 7 -- the
 * context's communicator argument and the error handler, per integrator in
 * 6 and per context in 7 -- is in the guarded block below. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "internal/ode.h"

struct gd_ode {
    SUNContext ctx;
    void *mem;
    N_Vector y, dense;          /* dense: lazily, for gd_ode_dense */
    SUNNonlinearSolver nls;
    int n, initialised;
    gd_ode_rhs_fn rhs;
    gd_ode_root_fn root;
    void *user;
    /* counters of finished histories (CVodeReInit resets CVODE's own) */
    long steps_before, rhs_before;
    long steps_now, rhs_now;    /* of the current history */
    long limit, limit_base;     /* step limit and the total when it was set */
    int last_flag;
    char message[160];          /* CVODE's last message, "function: text" */
};

static void keep_message(gd_ode_t *o, const char *function, const char *msg)
{
    snprintf(o->message, sizeof o->message, "%s: %s", function ? function : "cvode",
             msg ? msg : "");
}

#if SUNDIALS_VERSION_MAJOR >= 7
/* SUNDIALS 7: contexts take a communicator; errors go to a stack of
 * handlers on the context (the default one prints: replaced). */
static void capture(int line, const char *function, const char *file, const char *msg,
                    SUNErrCode code, void *data, SUNContext ctx)
{
    (void)line;
    (void)file;
    (void)code;
    (void)ctx;
    keep_message(data, function, msg);
}

static int context_create(SUNContext *ctx)
{
    return SUNContext_Create(SUN_COMM_NULL, ctx);
}

static int capture_errors(gd_ode_t *o)
{
    if (SUNContext_ClearErrHandlers(o->ctx) != SUN_SUCCESS)
        return -1;
    return SUNContext_PushErrHandler(o->ctx, capture, o) == SUN_SUCCESS ? CV_SUCCESS : -1;
}
#else
/* SUNDIALS 6: contexts take an optional profiler; each integrator has one
 * error handler (the default prints to stderr: replaced). */
static void capture(int code, const char *module, const char *function, char *msg, void *data)
{
    (void)code;
    (void)module;
    keep_message(data, function, msg);
}

static int context_create(SUNContext *ctx)
{
    return SUNContext_Create(NULL, ctx);
}

static int capture_errors(gd_ode_t *o)
{
    return CVodeSetErrHandlerFn(o->mem, capture, o);
}
#endif

/* CVODE's flag as a status, with the call that failed and CVODE's text. */
static gd_status_t fail(gd_ode_t *o, int flag, const char *call, gd_error_t *err)
{
    o->last_flag = flag;
    gd_status_t st = flag == CV_TOO_MUCH_WORK ? GD_ELIMIT
                     : flag == CV_MEM_FAIL    ? GD_ENOMEM
                                              : GD_ENOCONV;
    if (flag == CV_TOO_MUCH_WORK && o->limit >= 0)
        return gd_error_set(err, st, NULL, "%s: integration step limit of %ld steps reached",
                            call, o->limit);
    return gd_error_set(err, st, NULL, "%s failed (CVODE flag %d)%s%s", call, flag,
                        o->message[0] ? ": " : "", o->message);
}

/* ---- the state vector's element operations, compiled here ----
 *
 * CVODE's own work per step is a few dozen operations on vectors of 3 to 8
 * doubles (the Adams predictor alone adds q(q+1)/2 pairs of Nordsieck
 * columns), and the distribution's SUNDIALS library is built without
 * optimisation: its serial vector ran ~25 instructions an element, a third
 * of a PMP shooting's time.  The state vector gets these implementations of
 * the operations CVODE calls per step instead; CVODE clones every vector it
 * uses from the state vector, with its operations.  Each one does the
 * serial vector's arithmetic in the same order, case for case (the special
 * cases of the linear sum round differently, so they are kept), hence the
 * same bits: tests/test_ode.c compares them with the library's on every
 * case. */
/* Element-wise z = EXPR(X, Y), two elements at a time as a GCC vector
 * pair (each lane's arithmetic is the scalar expression's) and the odd
 * one alone.  z may be x or y: each pair is read before it is written. */
typedef double vec_pair_t __attribute__((vector_size(16)));
#define VEC_MAP(n, zd, xd, yd, EXPR)                                                      \
    do {                                                                                  \
        sunindextype i_ = 0;                                                              \
        for (; i_ + 2 <= (n); i_ += 2) {                                                  \
            vec_pair_t X, Y, Z;                                                           \
            memcpy(&X, (xd) + i_, sizeof X);                                              \
            memcpy(&Y, (yd) + i_, sizeof Y);                                              \
            (void)Y;                                                                      \
            Z = (EXPR);                                                                   \
            memcpy((zd) + i_, &Z, sizeof Z);                                              \
        }                                                                                 \
        for (; i_ < (n); i_++) {                                                          \
            sunrealtype X = (xd)[i_], Y = (yd)[i_];                                       \
            (void)Y;                                                                      \
            (zd)[i_] = (EXPR);                                                            \
        }                                                                                 \
    } while (0)

static void vec_linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z)
{
    sunindextype n = NV_LENGTH_S(x);
    sunrealtype *xd = NV_DATA_S(x), *yd = NV_DATA_S(y), *zd = NV_DATA_S(z);
    int into_y = b == 1 && z == y;
    if (into_y || (a == 1 && z == x)) {
        /* y <- a x + y (or x <- b y + x): w <- w + c v */
        sunrealtype c = into_y ? a : b;
        const sunrealtype *v = into_y ? xd : yd;
        sunrealtype *w = into_y ? yd : xd;
        if (c == 1)
            VEC_MAP(n, w, v, w, Y + X);
        else if (c == -1)
            VEC_MAP(n, w, v, w, Y - X);
        else
            VEC_MAP(n, w, v, w, Y + c * X);
    } else if (a == 1 && b == 1) {
        VEC_MAP(n, zd, xd, yd, X + Y);
    } else if ((a == 1 && b == -1) || (a == -1 && b == 1)) {
        /* z = v2 - v1 */
        const sunrealtype *v1 = (a == 1) ? yd : xd, *v2 = (a == 1) ? xd : yd;
        VEC_MAP(n, zd, v1, v2, Y - X);
    } else if (a == 1 || b == 1) {
        /* z = c v1 + v2 */
        sunrealtype c = (a == 1) ? b : a;
        const sunrealtype *v1 = (a == 1) ? yd : xd, *v2 = (a == 1) ? xd : yd;
        VEC_MAP(n, zd, v1, v2, (c * X) + Y);
    } else if (a == -1 || b == -1) {
        /* z = c v1 - v2 */
        sunrealtype c = (a == -1) ? b : a;
        const sunrealtype *v1 = (a == -1) ? yd : xd, *v2 = (a == -1) ? xd : yd;
        VEC_MAP(n, zd, v1, v2, (c * X) - Y);
    } else if (a == b) {
        VEC_MAP(n, zd, xd, yd, a * (X + Y));
    } else if (a == -b) {
        VEC_MAP(n, zd, xd, yd, a * (X - Y));
    } else {
        VEC_MAP(n, zd, xd, yd, (a * X) + (b * Y));
    }
}

static void vec_const(sunrealtype c, N_Vector z)
{
    sunindextype n = NV_LENGTH_S(z);
    sunrealtype *zd = NV_DATA_S(z);
    for (sunindextype i = 0; i < n; i++)
        zd[i] = c;
}

static void vec_scale(sunrealtype c, N_Vector x, N_Vector z)
{
    sunindextype n = NV_LENGTH_S(x);
    sunrealtype *xd = NV_DATA_S(x), *zd = NV_DATA_S(z);
    if (z == x)
        VEC_MAP(n, xd, xd, xd, X * c);
    else if (c == 1)
        VEC_MAP(n, zd, xd, xd, X);
    else if (c == -1)
        VEC_MAP(n, zd, xd, xd, -X);
    else
        VEC_MAP(n, zd, xd, xd, c * X);
}

static void vec_abs(N_Vector x, N_Vector z)
{
    sunindextype n = NV_LENGTH_S(x);
    sunrealtype *xd = NV_DATA_S(x), *zd = NV_DATA_S(z);
    for (sunindextype i = 0; i < n; i++)
        zd[i] = fabs(xd[i]);
}

static void vec_inv(N_Vector x, N_Vector z)
{
    sunindextype n = NV_LENGTH_S(x);
    sunrealtype *xd = NV_DATA_S(x), *zd = NV_DATA_S(z);
    for (sunindextype i = 0; i < n; i++)
        zd[i] = 1 / xd[i];
}

static void vec_add_const(N_Vector x, sunrealtype b, N_Vector z)
{
    sunindextype n = NV_LENGTH_S(x);
    sunrealtype *xd = NV_DATA_S(x), *zd = NV_DATA_S(z);
    for (sunindextype i = 0; i < n; i++)
        zd[i] = xd[i] + b;
}

/* sum of (x_i w_i)^2 in index order (a reduction: not reassociated) */
static sunrealtype vec_wsqr_sum(N_Vector x, N_Vector w)
{
    sunindextype n = NV_LENGTH_S(x);
    sunrealtype *xd = NV_DATA_S(x), *wd = NV_DATA_S(w), sum = 0;
    for (sunindextype i = 0; i < n; i++) {
        sunrealtype p = xd[i] * wd[i];
        sum += p * p;
    }
    return sum;
}

static sunrealtype vec_wrms_norm(N_Vector x, N_Vector w)
{
    sunrealtype m = vec_wsqr_sum(x, w) / NV_LENGTH_S(x);
    return m <= 0 ? 0 : sqrt(m);
}

/* Z[i] = a[i] x + Y[i], i = 0 .. nvec - 1, in order: what the library does
 * without a fused operation (the linear sum with b = 1 for each i), whose
 * every branch (y + x, y - x, a x + y, x + y) is the value (a x) + y to
 * the bit (1 x = x, (-1) x + y = y - x, signed zeros included); one call
 * instead of nvec. */
static int vec_scale_add_multi(int nvec, sunrealtype *a, N_Vector x, N_Vector *Y, N_Vector *Z)
{
    sunindextype n = NV_LENGTH_S(x);
    const sunrealtype *xd = NV_DATA_S(x);
    for (int i = 0; i < nvec; i++) {
        sunrealtype c = a[i], *yd = NV_DATA_S(Y[i]), *zd = NV_DATA_S(Z[i]);
        VEC_MAP(n, zd, xd, yd, (c * X) + Y);
    }
    return 0;
}

void gd_ode_vector_ops(void *vector)
{
    N_Vector v = vector;
    v->ops->nvlinearsum = vec_linear_sum;
    v->ops->nvconst = vec_const;
    v->ops->nvscale = vec_scale;
    v->ops->nvabs = vec_abs;
    v->ops->nvinv = vec_inv;
    v->ops->nvaddconst = vec_add_const;
    v->ops->nvwrmsnorm = vec_wrms_norm;
    v->ops->nvwsqrsumlocal = vec_wsqr_sum;
    v->ops->nvscaleaddmulti = vec_scale_add_multi;
}

static int rhs_trampoline(sunrealtype t, N_Vector y, N_Vector ydot, void *data)
{
    gd_ode_t *o = data;
    return o->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), o->user);
}

static int root_trampoline(sunrealtype t, N_Vector y, sunrealtype *gout, void *data)
{
    gd_ode_t *o = data;
    return o->root(t, N_VGetArrayPointer(y), gout, o->user);
}

gd_status_t gd_ode_new(gd_ode_t **out, int n, gd_ode_rhs_fn rhs, void *user, gd_error_t *err)
{
    *out = NULL;
    if (n < 1 || !rhs)
        return gd_error_set(err, GD_EINVAL, NULL, "ode: need n >= 1 and a right-hand side");
    gd_ode_t *o = calloc(1, sizeof *o);
    if (!o)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the integrator");
    o->n = n;
    o->rhs = rhs;
    o->user = user;
    o->limit = -1;
    int flag;
    if (context_create(&o->ctx) != 0 || !o->ctx) {
        o->ctx = NULL;
        gd_ode_free(o);
        return gd_error_set(err, GD_ENOMEM, NULL, "cannot create a SUNDIALS context");
    }
    o->y = N_VNew_Serial(n, o->ctx);
    if (o->y)
        gd_ode_vector_ops(o->y); /* before anything clones it */
    o->mem = o->y ? CVodeCreate(CV_ADAMS, o->ctx) : NULL;
    o->nls = o->mem ? SUNNonlinSol_FixedPoint(o->y, 0, o->ctx) : NULL;
    if (!o->nls) {
        gd_ode_free(o);
        return gd_error_set(err, GD_ENOMEM, NULL, "cannot allocate the integrator");
    }
    memset(N_VGetArrayPointer(o->y), 0, (size_t)n * sizeof(double));
    if ((flag = capture_errors(o)) != CV_SUCCESS ||
        (flag = CVodeSetUserData(o->mem, o)) != CV_SUCCESS) {
        fail(o, flag, "integrator setup", err);
        gd_ode_free(o);
        return err ? err->status : GD_ENOCONV;
    }
    *out = o;
    return GD_OK;
}

void gd_ode_free(gd_ode_t *o)
{
    if (!o)
        return;
    if (o->mem)
        CVodeFree(&o->mem);
    if (o->nls)
        SUNNonlinSolFree(o->nls);
    if (o->dense)
        N_VDestroy(o->dense);
    if (o->y)
        N_VDestroy(o->y);
    if (o->ctx)
        SUNContext_Free(&o->ctx);
    free(o);
}

/* CVODE's counters of the current history into steps_now / rhs_now. */
static gd_status_t read_counters(gd_ode_t *o, gd_error_t *err)
{
    long nst = 0, nfe = 0;
    int flag;
    if ((flag = CVodeGetNumSteps(o->mem, &nst)) != CV_SUCCESS ||
        (flag = CVodeGetNumRhsEvals(o->mem, &nfe)) != CV_SUCCESS)
        return fail(o, flag, "reading the integrator's counters", err);
    o->steps_now = nst;
    o->rhs_now = nfe;
    return GD_OK;
}

gd_status_t gd_ode_start(gd_ode_t *o, double t0, const double *y0, gd_error_t *err)
{
    double *y = N_VGetArrayPointer(o->y);
    if (y0 != y)
        memcpy(y, y0, (size_t)o->n * sizeof *y);
    int flag;
    if (!o->initialised) {
        if ((flag = CVodeInit(o->mem, rhs_trampoline, t0, o->y)) != CV_SUCCESS ||
            (flag = CVodeSetNonlinearSolver(o->mem, o->nls)) != CV_SUCCESS)
            return fail(o, flag, "integrator initialisation", err);
        o->initialised = 1;
        return GD_OK;
    }
    gd_status_t st = read_counters(o, err);
    if (st != GD_OK)
        return st;
    o->steps_before += o->steps_now;
    o->rhs_before += o->rhs_now;
    o->steps_now = o->rhs_now = 0;
    if ((flag = CVodeReInit(o->mem, t0, o->y)) != CV_SUCCESS)
        return fail(o, flag, "integrator restart", err);
    return GD_OK;
}

gd_status_t gd_ode_set_tolerances(gd_ode_t *o, double rtol, double atol, gd_error_t *err)
{
    int flag = CVodeSStolerances(o->mem, rtol, atol);
    return flag == CV_SUCCESS ? GD_OK : fail(o, flag, "setting the tolerances", err);
}

gd_status_t gd_ode_set_max_step(gd_ode_t *o, double hmax, gd_error_t *err)
{
    int flag = CVodeSetMaxStep(o->mem, hmax);
    return flag == CV_SUCCESS ? GD_OK : fail(o, flag, "setting the maximum step", err);
}

gd_status_t gd_ode_set_stop_time(gd_ode_t *o, double tstop, gd_error_t *err)
{
    int flag = CVodeSetStopTime(o->mem, tstop);
    return flag == CV_SUCCESS ? GD_OK : fail(o, flag, "setting the stop time", err);
}

gd_status_t gd_ode_set_nonlin_conv_coef(gd_ode_t *o, double coef, gd_error_t *err)
{
    int flag = CVodeSetNonlinConvCoef(o->mem, coef);
    return flag == CV_SUCCESS ? GD_OK : fail(o, flag, "setting the convergence factor", err);
}

gd_status_t gd_ode_set_roots(gd_ode_t *o, int nroot, gd_ode_root_fn g, const int *direction,
                             gd_error_t *err)
{
    if (nroot < 1 || nroot > GD_ODE_MAX_ROOTS || !g)
        return gd_error_set(err, GD_EINVAL, NULL, "ode: 1..%d root functions", GD_ODE_MAX_ROOTS);
    o->root = g;
    int dir[GD_ODE_MAX_ROOTS], flag;
    memcpy(dir, direction, (size_t)nroot * sizeof *dir);
    if ((flag = CVodeRootInit(o->mem, nroot, root_trampoline)) != CV_SUCCESS ||
        (flag = CVodeSetRootDirection(o->mem, dir)) != CV_SUCCESS)
        return fail(o, flag, "setting the root functions", err);
    return GD_OK;
}

void gd_ode_set_step_limit(gd_ode_t *o, long max_steps)
{
    o->limit = max_steps;
    o->limit_base = o->steps_before + o->steps_now;
}

long gd_ode_steps_left(const gd_ode_t *o)
{
    if (o->limit < 0)
        return -1; /* no limit set: never reached */
    long left = o->limit - (o->steps_before + o->steps_now - o->limit_base);
    return left > 0 ? left : 0;
}

static gd_status_t limit_reached(gd_ode_t *o, gd_error_t *err)
{
    o->last_flag = CV_TOO_MUCH_WORK;
    return gd_error_set(err, GD_ELIMIT, NULL, "integration step limit of %ld steps reached",
                        o->limit);
}

/* After CVode: counters, the event, or the failure. */
static gd_status_t after_call(gd_ode_t *o, int flag, const char *call, gd_ode_event_t *ev,
                              gd_error_t *err)
{
    if (flag < 0) {
        read_counters(o, NULL); /* the failure is what the caller hears of */
        return fail(o, flag, call, err);
    }
    gd_status_t st = read_counters(o, err);
    if (st != GD_OK)
        return st;
    if (ev)
        *ev = flag == CV_ROOT_RETURN    ? GD_ODE_ROOT
              : flag == CV_TSTOP_RETURN ? GD_ODE_STOP_TIME
                                        : GD_ODE_REACHED;
    return GD_OK;
}

gd_status_t gd_ode_step(gd_ode_t *o, double tout, double *t, gd_ode_event_t *ev,
                        gd_error_t *err)
{
    if (gd_ode_steps_left(o) == 0)
        return limit_reached(o, err);
    int flag = CVode(o->mem, tout, o->y, t, CV_ONE_STEP);
    return after_call(o, flag, "integration step", ev, err);
}

gd_status_t gd_ode_advance(gd_ode_t *o, double tout, double *t, gd_ode_event_t *ev,
                           gd_error_t *err)
{
    long left = gd_ode_steps_left(o);
    if (left >= 0) {
        double tcur = 0;
        gd_status_t st = gd_ode_time(o, &tcur, err);
        if (st != GD_OK)
            return st;
        /* a call that has nothing left to integrate takes no step */
        if (left == 0 && tcur < tout)
            return limit_reached(o, err);
        int flag;
        if (left > 0 && (flag = CVodeSetMaxNumSteps(o->mem, left)) != CV_SUCCESS)
            return fail(o, flag, "setting the step limit", err);
    }
    int flag = CVode(o->mem, tout, o->y, t, CV_NORMAL);
    return after_call(o, flag, "integration", ev, err);
}

gd_status_t gd_ode_dense(gd_ode_t *o, double t, double *y, gd_error_t *err)
{
    if (!o->dense && !(o->dense = N_VClone(o->y)))
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for dense output");
    int flag = CVodeGetDky(o->mem, t, 0, o->dense);
    if (flag != CV_SUCCESS)
        return fail(o, flag, "dense output", err);
    memcpy(y, N_VGetArrayPointer(o->dense), (size_t)o->n * sizeof *y);
    return GD_OK;
}

gd_status_t gd_ode_roots_found(gd_ode_t *o, int *found, gd_error_t *err)
{
    int flag = CVodeGetRootInfo(o->mem, found);
    return flag == CV_SUCCESS ? GD_OK : fail(o, flag, "reading the roots found", err);
}

gd_status_t gd_ode_time(gd_ode_t *o, double *t, gd_error_t *err)
{
    sunrealtype tc = 0;
    int flag = CVodeGetCurrentTime(o->mem, &tc);
    if (flag != CV_SUCCESS)
        return fail(o, flag, "reading the current time", err);
    *t = tc;
    return GD_OK;
}

double *gd_ode_state(gd_ode_t *o)
{
    return N_VGetArrayPointer(o->y);
}

long gd_ode_num_steps(const gd_ode_t *o)
{
    return o->steps_before + o->steps_now;
}

long gd_ode_num_rhs_evals(const gd_ode_t *o)
{
    return o->rhs_before + o->rhs_now;
}

int gd_ode_last_flag(const gd_ode_t *o)
{
    return o->last_flag;
}

const char *gd_ode_last_message(const gd_ode_t *o)
{
    return o->message;
}

/* ---- the callbacks' failure recorder ---- */

void gd_ode_guard_init(gd_ode_guard_t *g, gd_error_t *err)
{
    g->err = err;
    g->status = GD_OK;
}

int gd_ode_guard_fail(gd_ode_guard_t *g, gd_status_t st)
{
    if (g->status == GD_OK)
        g->status = st;
    return -1;
}

int gd_ode_guard_enter(gd_ode_guard_t *g, const gd_budget_t *budget, const char *what)
{
    if (g->status != GD_OK)
        return -1;
    gd_status_t st = gd_budget_check(budget, what, g->err);
    return st == GD_OK ? 0 : gd_ode_guard_fail(g, st);
}

int gd_ode_guard_finite(gd_ode_guard_t *g, const double *v, int n, const char *what,
                        const double phi[2])
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return gd_ode_guard_fail(g, gd_error_set(g->err, GD_ESINGULAR, NULL,
                                                     "%s is not finite at phi = (%.6g, %.6g)",
                                                     what, phi[0], phi[1]));
    return 0;
}

gd_status_t gd_ode_guard_resolve(const gd_ode_guard_t *g, gd_status_t st)
{
    return st != GD_OK && g->status != GD_OK ? g->status : st;
}
