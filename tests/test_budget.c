/* test_budget: the job budget of core/budget.h as the long computations
 * see it -- a cancellation flag set from another thread stops them at their
 * next check with GD_ECANCELLED, a passed deadline is GD_ELIMIT, and the
 * progress they report never goes back, stays in [0, 1], ends at 1 and
 * names its phases.
 *
 * "Promptly" is checked without clocks: the computation's own progress
 * callback hands over to a second thread, which sets the flag and hands
 * back; from then on the computation must report nothing more (its next
 * budget check comes before its next report) and return GD_ECANCELLED. */
#include <math.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "budget.h"
#include "contour.h"
#include "displacement.h"
#include "height.h"
#include "minpert.h"
#include "pmp.h"
#include "internal/roots.h"
#include "sweep.h"

static gd_model_t purcell(void)
{
    gd_model_t m;
    memset(&m, 0, sizeof m);
    m.desc = &gd_model_purcell;
    m.links[0] = m.links[1] = m.links[2] = 1;
    m.params[0] = 1; /* drag_coefficient */
    m.params[1] = 2; /* drag_ratio */
    return m;
}

/* A 40-amplitude circle sweep with both approximations and its refinement:
 * long enough to be cancelled in the middle. */
static gd_sweep_req_t circle_sweep(void)
{
    gd_sweep_req_t r;
    memset(&r, 0, sizeof r);
    r.family = GD_FAMILY_CIRCLE;
    r.count = 40;
    r.from = 0.1;
    r.to = 3.0;
    r.direction = GD_DIR_CCW;
    r.methods = GD_METHOD_EXACT | GD_METHOD_BVI | GD_METHOD_CBVI;
    gd_disp_tol_default(&r.tol);
    return r;
}

/* ------------------------------------------------------- progress record */

#define MAX_PHASES 16

typedef struct {
    size_t n;
    double first, last;
    int monotone, in_range;
    char phases[MAX_PHASES][16];
    int nphases;
    /* cancellation hand-over */
    double cancel_at;          /* fraction at which the canceller is woken; > 1: never */
    int handed_over;
    size_t after_cancel;       /* reports once the flag was set */
    atomic_int flag;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int want_cancel, cancelled;
} record_t;

static void record_init(record_t *r, double cancel_at)
{
    memset(r, 0, sizeof *r);
    r->first = NAN;
    r->last = -1;
    r->monotone = r->in_range = 1;
    r->cancel_at = cancel_at;
    atomic_init(&r->flag, 0);
    pthread_mutex_init(&r->mu, NULL);
    pthread_cond_init(&r->cv, NULL);
}

static void record_destroy(record_t *r)
{
    pthread_mutex_destroy(&r->mu);
    pthread_cond_destroy(&r->cv);
}

static int has_phase(const record_t *r, const char *phase)
{
    for (int i = 0; i < r->nphases; i++)
        if (strcmp(r->phases[i], phase) == 0)
            return 1;
    return 0;
}

static void on_progress(void *user, double fraction, const char *phase)
{
    record_t *r = user;
    if (r->handed_over)
        r->after_cancel++;
    if (r->n == 0)
        r->first = fraction;
    r->n++;
    if (fraction < r->last)
        r->monotone = 0;
    if (!(fraction >= 0 && fraction <= 1))
        r->in_range = 0;
    r->last = fraction;
    if (!has_phase(r, phase) && r->nphases < MAX_PHASES)
        snprintf(r->phases[r->nphases++], sizeof r->phases[0], "%s", phase);
    if (!r->handed_over && fraction >= r->cancel_at) {
        /* wake the canceller and wait until it has set the flag */
        pthread_mutex_lock(&r->mu);
        r->want_cancel = 1;
        pthread_cond_broadcast(&r->cv);
        while (!r->cancelled)
            pthread_cond_wait(&r->cv, &r->mu);
        pthread_mutex_unlock(&r->mu);
        r->handed_over = 1;
    }
}

static void *canceller(void *arg)
{
    record_t *r = arg;
    pthread_mutex_lock(&r->mu);
    while (!r->want_cancel)
        pthread_cond_wait(&r->cv, &r->mu);
    atomic_store(&r->flag, 1);
    r->cancelled = 1;
    pthread_cond_broadcast(&r->cv);
    pthread_mutex_unlock(&r->mu);
    return NULL;
}

static gd_budget_t budget_of(record_t *r)
{
    gd_budget_t b = gd_budget_deadline(0);
    b.cancel = &r->flag;
    b.progress = on_progress;
    b.progress_user = r;
    return b;
}

/* ---------------------------------------------------------------- tests */

static void test_span_and_clamp(void **state)
{
    (void)state;
    record_t r;
    record_init(&r, 2);
    gd_budget_t b = budget_of(&r);
    gd_budget_t half = gd_budget_span(&b, 0.5, 1.0);
    gd_budget_t quarter = gd_budget_span(&half, 0.0, 0.5); /* [0.5, 0.75] of the whole */
    gd_budget_progress(&quarter, 0.5, "x");
    assert_true(r.last == 0.625);
    gd_budget_progress(&quarter, 7, "x"); /* clamped to its span's end */
    assert_true(r.last == 0.75);
    gd_budget_t quiet = gd_budget_quiet(&quarter);
    gd_budget_progress(&quiet, 1, "x");
    assert_int_equal(r.n, 2);
    assert_true(quiet.cancel == &r.flag);
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_budget_check(&quiet, "step", &e), GD_OK);
    atomic_store(&r.flag, 1);
    assert_int_equal(gd_budget_check(&quiet, "step", &e), GD_ECANCELLED);
    assert_int_equal(gd_budget_check(NULL, "step", &e), GD_OK);
    record_destroy(&r);
}

static void test_sweep_progress(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    gd_sweep_req_t req = circle_sweep();
    record_t r;
    record_init(&r, 2);
    gd_budget_t b = budget_of(&r);
    gd_sweep_result_t res;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_sweep_run(&m, NULL, &req, &b, &res, &e), GD_OK);
    assert_true(r.n > (size_t)req.count);
    assert_true(r.monotone);
    assert_true(r.in_range);
    assert_true(r.first == 0);
    assert_true(r.last == 1);
    assert_true(has_phase(&r, "sweep"));
    assert_true(has_phase(&r, "refine"));
    assert_true(res.nextrema > 0); /* the refinement did run */
    gd_sweep_result_free(&res);
    record_destroy(&r);
}

static void test_sweep_cancelled_from_another_thread(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    gd_sweep_req_t req = circle_sweep();
    record_t r;
    record_init(&r, 0.3);
    gd_budget_t b = budget_of(&r);
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, canceller, &r), 0);
    gd_sweep_result_t res;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_sweep_run(&m, NULL, &req, &b, &res, &e), GD_ECANCELLED);
    assert_int_equal(e.status, GD_ECANCELLED);
    pthread_join(th, NULL);
    assert_true(r.handed_over);
    assert_int_equal(r.after_cancel, 0); /* stopped at the next check */
    assert_true(r.last < 0.5);
    assert_null(res.amplitude);          /* nothing half-built is left */
    record_destroy(&r);
}

static void test_pmp_progress(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    gd_pmp_req_t req;
    gd_pmp_req_default(&req);
    record_t r;
    record_init(&r, 2);
    gd_budget_t b = budget_of(&r);
    gd_pmp_result_t res;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_pmp_solve(&m, &req, &b, &res, &e), GD_OK);
    assert_true(res.nsolutions > 0);
    assert_true(r.monotone);
    assert_true(r.in_range);
    assert_true(r.first == 0);
    assert_true(r.last == 1);
    const char *phases[] = {"scan", "bracket", "refine", "reintegrate", "check", "compare"};
    for (size_t i = 0; i < sizeof phases / sizeof *phases; i++)
        assert_true(has_phase(&r, phases[i]));
    gd_pmp_result_free(&res);
    record_destroy(&r);
}

static void test_pmp_cancelled_from_another_thread(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    gd_pmp_req_t req;
    gd_pmp_req_default(&req);
    record_t r;
    record_init(&r, 0.1); /* during the scan */
    gd_budget_t b = budget_of(&r);
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, canceller, &r), 0);
    gd_pmp_result_t res;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_pmp_solve(&m, &req, &b, &res, &e), GD_ECANCELLED);
    pthread_join(th, NULL);
    assert_true(r.handed_over);
    assert_int_equal(r.after_cancel, 0);
    assert_int_equal(res.nsolutions, 0);
    assert_null(res.scan_phi);
    record_destroy(&r);
}

static void test_passed_deadline_is_limit(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    gd_budget_t passed = gd_budget_deadline(gd_clock_now() - 1);
    gd_error_t e;
    gd_error_init(&e);
    gd_pmp_req_t preq;
    gd_pmp_req_default(&preq);
    gd_pmp_result_t pres;
    assert_int_equal(gd_pmp_solve(&m, &preq, &passed, &pres, &e), GD_ELIMIT);
    gd_error_init(&e);
    gd_sweep_req_t sreq = circle_sweep();
    gd_sweep_result_t sres;
    assert_int_equal(gd_sweep_run(&m, NULL, &sreq, &passed, &sres, &e), GD_ELIMIT);
    assert_int_equal(e.status, GD_ELIMIT);
}

/* Every long entry point stops on a flag that is already set: the budget is
 * checked the same way everywhere. */
static void test_every_entry_point_sees_the_flag(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    atomic_int flag;
    atomic_init(&flag, 1);
    gd_budget_t b = gd_budget_deadline(0);
    b.cancel = &flag;
    gd_error_t e;
    gd_gait_t g;
    double c[2] = {0, 0}, x[3];
    gd_error_init(&e);
    assert_int_equal(gd_gait_circle(&g, 1, c, 0, GD_DIR_CCW, &e), GD_OK);
    assert_int_equal(gd_displacement_exact(&m, NULL, &g, NULL, &b, x, NULL, NULL, 0, &e),
                     GD_ECANCELLED);
    gd_error_init(&e);
    assert_int_equal(gd_displacement_bvi(&m, NULL, &g, NULL, &b, x, &e), GD_ECANCELLED);
    gd_error_init(&e);
    assert_int_equal(gd_displacement_cbvi(&m, NULL, &g, NULL, &b, NULL, x, &e), GD_ECANCELLED);
    gd_gait_free(&g);

    gd_axis_t ax[2] = {{-1, 1, 21}, {-1, 1, 21}};
    gd_height_grid_t grid;
    gd_error_init(&e);
    assert_int_equal(gd_height_grid(&m, NULL, ax, 7, &b, &grid, &e), GD_ECANCELLED);
    /* the zero set of a computed grid, cancelled while it is traced */
    gd_error_init(&e);
    assert_int_equal(gd_height_grid(&m, NULL, ax, 1u << GD_HX, NULL, &grid, &e), GD_OK);
    gd_height_fn_t hfn = {.model = &m, .frame = NULL, .component = GD_HX};
    gd_contour_opts_t o = {.fn = gd_height_point, .data = &hfn, .junction_tol = -1, .budget = &b};
    gd_zero_set_t z;
    gd_error_init(&e);
    assert_int_equal(gd_zero_level(grid.H[GD_HX], ax, &o, &z, &e), GD_ECANCELLED);
    gd_height_grid_free(&grid);

    const double region[2][2] = {{-1, 1}, {-1, 1}};
    gd_minpert_field_t *f = NULL;
    gd_error_init(&e);
    assert_int_equal(gd_minpert_solve(&m, region, 11, &b, &f, &e), GD_ECANCELLED);
    assert_null(f);

    gd_best_gait_t best;
    gd_error_init(&e);
    assert_int_equal(gd_sweep_best(&m, NULL, GD_FAMILY_SQUARE, c, 2, 1, 16, NULL, &b, &best, &e),
                     GD_ECANCELLED);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_span_and_clamp),
        cmocka_unit_test(test_sweep_progress),
        cmocka_unit_test(test_sweep_cancelled_from_another_thread),
        cmocka_unit_test(test_pmp_progress),
        cmocka_unit_test(test_pmp_cancelled_from_another_thread),
        cmocka_unit_test(test_passed_deadline_is_limit),
        cmocka_unit_test(test_every_entry_point_sees_the_flag),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
