/* budget: how long a core computation may run, whether it should stop, and
 * how far it has got.
 *
 * One object is passed (as `const gd_budget_t *`, NULL = unlimited) to every
 * long core computation instead of a bare deadline.  Core checks it at the
 * places where work can be abandoned cheaply (between integrations, grid
 * rows, shooting samples, solver iterations) and reports progress there.
 *
 * - deadline: absolute seconds on gd_clock_now(); 0 = none.  Passing it is
 *   GD_ELIMIT.
 * - cancel: a flag owned by the caller (the server's job), set from another
 *   thread when nobody will read the answer (client gone, shutdown, a DELETE
 *   of an asynchronous job).  Non-zero is GD_ECANCELLED.
 * - progress: optional callback with the fraction done in [0, 1] of the
 *   whole computation and a short phase name ("scan", "refine",
 *   "reintegrate").  A computation made of steps hands each step a span of
 *   its own range with gd_budget_span(), so nested steps report fractions of
 *   the whole without knowing where they sit in it.
 *
 * A budget is a small value: spans are copies sharing the caller's flag and
 * callback; nothing here allocates.  Safe to read from any thread. */
#ifndef GD_BUDGET_H
#define GD_BUDGET_H

#include <stdatomic.h>

#include "gd_error.h"

typedef void (*gd_progress_fn)(void *user, double fraction, const char *phase);

typedef struct gd_budget {
    double deadline;               /* absolute gd_clock_now() seconds, 0 = none */
    const atomic_int *cancel;      /* non-zero = stop; NULL = never cancelled */
    gd_progress_fn progress;       /* may be NULL */
    void *progress_user;
    double span_lo, span_hi;       /* this budget's part of the whole, [0, 1] */
} gd_budget_t;

/* Seconds on CLOCK_MONOTONIC: the one clock of deadlines, logs and timings. */
double gd_clock_now(void);

/* A budget with only a deadline (0 = none), no cancellation, no progress. */
gd_budget_t gd_budget_deadline(double deadline);

/* The sub-budget for a step covering [lo, hi] of b's own range (0 <= lo <=
 * hi <= 1): same deadline, flag and callback.  b may be NULL (then the span
 * is unlimited too). */
gd_budget_t gd_budget_span(const gd_budget_t *b, double lo, double hi);

/* GD_OK while the computation may go on; otherwise records in err (first
 * failure wins) GD_ECANCELLED or GD_ELIMIT with a text naming `what` (the
 * step that was running, e.g. "cbvi area integral") and returns it. */
gd_status_t gd_budget_check(const gd_budget_t *b, const char *what, gd_error_t *err);

/* The same deadline and flag without the progress callback: for a step
 * that runs many times inside one report (a root finder's evaluations, the
 * integrations of a perturbation check), whose own 0..1 would make the
 * whole's progress go backwards.  b may be NULL. */
gd_budget_t gd_budget_quiet(const gd_budget_t *b);

/* 1 when the deadline has passed or the flag is set (no error recorded). */
int gd_budget_exhausted(const gd_budget_t *b);

/* Report `fraction` of this budget's span done, in `phase`.  No-op without a
 * callback; fractions outside [0, 1] are clamped. */
void gd_budget_progress(const gd_budget_t *b, double fraction, const char *phase);

/* The deadline of b, 0 when b is NULL or has none (for code that hands a
 * deadline to a library, e.g. the time CVODE may take). */
double gd_budget_deadline_of(const gd_budget_t *b);

#endif
