/* ode (core internals): the one door to SUNDIALS CVODE, for the exact reconstruction
 * g' = g xi of core/displacement (paper eq. EOM3link) and the state-costate
 * system of the PMP quarter in core/pmp (eqs. z_dot, dot_lambda).
 *
 * Both are smooth, non-stiff and small (3 to 8 unknowns): Adams-Moulton
 * with fixed-point iteration, no linear solver.  The wrapper owns the
 * SUNDIALS context, the state vector, the nonlinear solver and the error
 * capture, so no other core file includes a SUNDIALS header; every SUNDIALS call
 * is checked, and a failure comes back as a gd_error_t naming the call,
 * CVODE's flag and CVODE's own message.
 *
 * Step limit, one rule: gd_ode_set_step_limit(o, n) allows n internal steps
 * from then on, counted across restarts; a call that would need more is
 * GD_ELIMIT ("step limit").  gd_ode_advance hands CVODE exactly the steps
 * left, gd_ode_step refuses to start a step when none is left.
 *
 * A callback cannot return a gd_error_t through CVODE, only "failed" (-1):
 * a gd_ode_guard_t (below) carries the callback's own status and message
 * past CVODE, so the caller reports the root cause ("the connection is
 * outside the grid", "deadline exceeded"), not CVODE's consequence of it
 * ("the right-hand side failed").
 *
 * Not thread-safe: one gd_ode_t per computation. */
#ifndef GD_ODE_H
#define GD_ODE_H

#include "budget.h"
#include "gd_error.h"

/* Right-hand side y' = f(t, y) and root functions g(t, y) (nroot values),
 * with CVODE's convention: 0 success, > 0 recoverable (CVODE retries with a
 * smaller step), < 0 unrecoverable (the integration stops). */
typedef int (*gd_ode_rhs_fn)(double t, const double *y, double *ydot, void *user);
typedef int (*gd_ode_root_fn)(double t, const double *y, double *gout, void *user);

typedef struct gd_ode gd_ode_t;

/* How a successful step or advance ended. */
typedef enum {
    GD_ODE_REACHED = 0,   /* a step taken, or tout reached */
    GD_ODE_ROOT,          /* stopped at a root of the root functions */
    GD_ODE_STOP_TIME      /* stopped at the stop time */
} gd_ode_event_t;

/* A solver for n unknowns; rhs and user are used from gd_ode_start on. */
gd_status_t gd_ode_new(gd_ode_t **out, int n, gd_ode_rhs_fn rhs, void *user, gd_error_t *err);
void gd_ode_free(gd_ode_t *o);

/* (Re)start at (t0, y0): the first call initialises, later ones restart
 * (new history, same options).  y0 may be gd_ode_state(o) itself. */
gd_status_t gd_ode_start(gd_ode_t *o, double t0, const double *y0, gd_error_t *err);

/* Options; valid after gd_ode_start (CVODE keeps them across restarts,
 * except the stop time, which is set again for every restart that needs
 * one). */
gd_status_t gd_ode_set_tolerances(gd_ode_t *o, double rtol, double atol, gd_error_t *err);
gd_status_t gd_ode_set_max_step(gd_ode_t *o, double hmax, gd_error_t *err);
gd_status_t gd_ode_set_stop_time(gd_ode_t *o, double tstop, gd_error_t *err);
/* CVODE's safety factor in the fixed-point convergence test (default 0.1). */
gd_status_t gd_ode_set_nonlin_conv_coef(gd_ode_t *o, double coef, gd_error_t *err);
/* Root functions (nroot <= GD_ODE_MAX_ROOTS); direction[i] = +1 / -1 / 0:
 * only increasing / decreasing / any crossings of g_i count.  Set again
 * after every gd_ode_start that needs them. */
#define GD_ODE_MAX_ROOTS 16
gd_status_t gd_ode_set_roots(gd_ode_t *o, int nroot, gd_ode_root_fn g, const int *direction,
                             gd_error_t *err);

/* The step limit (see above); counting starts at this call.  Without one,
 * gd_ode_step is unlimited and gd_ode_advance takes CVODE's default of 500
 * steps per call. */
void gd_ode_set_step_limit(gd_ode_t *o, long max_steps);
/* Steps the limit still allows (-1: no limit set). */
long gd_ode_steps_left(const gd_ode_t *o);

/* One internal step toward tout; *t the time reached, the state is
 * gd_ode_state(o). */
gd_status_t gd_ode_step(gd_ode_t *o, double tout, double *t, gd_ode_event_t *ev,
                        gd_error_t *err);
/* Integrate to tout (or a root, or the stop time). */
gd_status_t gd_ode_advance(gd_ode_t *o, double tout, double *t, gd_ode_event_t *ev,
                           gd_error_t *err);
/* The dense-output state at t within the last step, into y[n]. */
gd_status_t gd_ode_dense(gd_ode_t *o, double t, double *y, gd_error_t *err);
/* found[i] != 0 for the root functions that have a root where the last
 * step stopped with GD_ODE_ROOT. */
gd_status_t gd_ode_roots_found(gd_ode_t *o, int *found, gd_error_t *err);
/* Time the integrator has reached. */
gd_status_t gd_ode_time(gd_ode_t *o, double *t, gd_error_t *err);

/* The state (n values) the integration works on. */
double *gd_ode_state(gd_ode_t *o);
/* Totals since gd_ode_new, across restarts. */
long gd_ode_num_steps(const gd_ode_t *o);
long gd_ode_num_rhs_evals(const gd_ode_t *o);
/* CVODE's flag of the last failed call and the last message CVODE
 * reported ("" when none), for diagnoses that quote the integrator. */
int gd_ode_last_flag(const gd_ode_t *o);
const char *gd_ode_last_message(const gd_ode_t *o);

/* The failure recorder of the callbacks (right-hand side, root functions)
 * of one integration, kept in their user data.  The first failure wins:
 * its message goes to err (the caller's, first failure wins there too;
 * may be NULL) and its status is kept, and every recording helper returns
 * -1, CVODE's "unrecoverable", for the callback to return.  After
 * gd_ode_step / gd_ode_advance, gd_ode_guard_resolve prefers the recorded
 * status over the integrator's. */
typedef struct {
    gd_error_t *err;      /* where the first failure's message goes */
    gd_status_t status;   /* the first failure's status; GD_OK while none */
} gd_ode_guard_t;

void gd_ode_guard_init(gd_ode_guard_t *g, gd_error_t *err);
/* Record st (!= GD_OK), whose message the failing call already put in
 * g->err; returns -1. */
int gd_ode_guard_fail(gd_ode_guard_t *g, gd_status_t st);
/* At a callback's start: -1 when a failure is recorded already (every
 * later call would fail the same way: stop at once rather than let CVODE
 * retry ever smaller steps) or the budget is spent (recorded, the message
 * naming `what`); else 0. */
int gd_ode_guard_enter(gd_ode_guard_t *g, const gd_budget_t *budget, const char *what);
/* 0 when v[0 .. n) are all finite; else records GD_ESINGULAR "<what> is
 * not finite at phi = (phi1, phi2)" and returns -1. */
int gd_ode_guard_finite(gd_ode_guard_t *g, const double *v, int n, const char *what,
                        const double phi[2]);
/* The status of a call that ran the callbacks: st itself when it succeeded
 * or no callback failed, else the callback's recorded status. */
gd_status_t gd_ode_guard_resolve(const gd_ode_guard_t *g, gd_status_t st);

/* Install the wrapper's element operations (core/ode.c: the serial
 * vector's arithmetic, the same bits, compiled with the project) on a
 * SUNDIALS serial N_Vector, passed as void * so that no header but ode.c's
 * names SUNDIALS types.  For tests/test_ode.c, which compares them with
 * the library's own. */
void gd_ode_vector_ops(void *n_vector);

#endif
