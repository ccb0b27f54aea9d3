/* budget: deadline, cancellation and progress of a core computation (see
 * budget.h).  The flag is read with relaxed ordering: it only ever goes from
 * 0 to non-zero, and a check that misses a just-set flag sees it at the next
 * check. */
#include <time.h>

#include "budget.h"

double gd_clock_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

gd_budget_t gd_budget_deadline(double deadline)
{
    gd_budget_t b = {deadline, NULL, NULL, NULL, 0.0, 1.0};
    return b;
}

static double clamp01(double x)
{
    return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
}

gd_budget_t gd_budget_span(const gd_budget_t *b, double lo, double hi)
{
    if (!b)
        return gd_budget_deadline(0.0);
    gd_budget_t s = *b;
    double w = b->span_hi - b->span_lo;
    s.span_lo = b->span_lo + w * clamp01(lo);
    s.span_hi = b->span_lo + w * clamp01(hi < lo ? lo : hi);
    return s;
}

gd_budget_t gd_budget_quiet(const gd_budget_t *b)
{
    gd_budget_t q = gd_budget_span(b, 0.0, 1.0);
    q.progress = NULL;
    q.progress_user = NULL;
    return q;
}

static int cancelled(const gd_budget_t *b)
{
    return b && b->cancel && atomic_load_explicit(b->cancel, memory_order_relaxed) != 0;
}

static int past_deadline(const gd_budget_t *b)
{
    return b && b->deadline > 0 && gd_clock_now() > b->deadline;
}

int gd_budget_exhausted(const gd_budget_t *b)
{
    return cancelled(b) || past_deadline(b);
}

gd_status_t gd_budget_check(const gd_budget_t *b, const char *what, gd_error_t *err)
{
    if (cancelled(b))
        return gd_error_set(err, GD_ECANCELLED, NULL, "%s: cancelled", what ? what : "computation");
    if (past_deadline(b))
        return gd_error_set(err, GD_ELIMIT, NULL, "%s: deadline exceeded",
                            what ? what : "computation");
    return GD_OK;
}

void gd_budget_progress(const gd_budget_t *b, double fraction, const char *phase)
{
    if (!b || !b->progress)
        return;
    double f = b->span_lo + (b->span_hi - b->span_lo) * clamp01(fraction);
    b->progress(b->progress_user, f, phase ? phase : "");
}

double gd_budget_deadline_of(const gd_budget_t *b)
{
    return b ? b->deadline : 0.0;
}
