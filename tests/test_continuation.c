/* test_continuation: core/continuation.h, the branches of PMP extremals
 * followed over a parameter.
 *
 * Synthetic residuals of a known shape check the numerics exactly: R = (u -
 * 2)^2 + p - 2 has a fold at p = 2 (u = 2) and two roots 2 -+ sqrt(2 - p)
 * below it; R = u - p with a failing region p > 2.5 ends at 2.5; an arc
 * sequence that changes at p = 1.7 is located there.  Each location must
 * be within 1e-6 and the same under smaller max_step.
 *
 * On Purcell's swimmer with the bound as the parameter (b from 2.6), the
 * points are checked against independent gd_pmp_solve runs at their
 * parameter value (the shooting's Brent refinement, phi_tol 1e-10) to 1e-9,
 * on each branch kind the range holds: the diagonal forward gait, the
 * corner-start reversed gait and the diagonal-start reversed gait; the
 * located events are checked by direct solves 2e-6 either side, which must
 * show the arc sequences before and after.  The zero-level events (a
 * saddle of H_x crossing 0, Purcell's drag ratio) are checked by H_x at the
 * reported saddle on both sides. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "continuation.h"
#include "height.h"
#include "minpert.h"

/* ---- synthetic residuals ---- */

static int fold_residual(void *user, int family, double u, double p, double *r,
                         char sig[GD_CONT_SIG_LEN])
{
    (void)user;
    (void)family;
    (void)sig;
    *r = (u - 2) * (u - 2) + p - 2;
    return 0;
}

static int end_residual(void *user, int family, double u, double p, double *r,
                        char sig[GD_CONT_SIG_LEN])
{
    (void)user;
    (void)family;
    *r = u - p;
    snprintf(sig, GD_CONT_SIG_LEN, "%s", p < 1.7 ? "S" : "S B1+");
    return p > 2.5;
}

static void synthetic_req(gd_cont_req_t *r, int (*fn)(void *, int, double, double, double *,
                                                      char *), double from, double to,
                          double max_step)
{
    memset(r, 0, sizeof *r);
    gd_pmp_req_default(&r->pmp);
    r->model.links[0] = r->model.links[1] = r->model.links[2] = 1;
    r->param = GD_CONT_ETA; /* sets links only: no model is evaluated */
    r->from = from;
    r->to = to;
    r->max_step = max_step;
    r->synthetic = fn;
}

static size_t count_events(const gd_cont_result_t *res, gd_cont_event_kind_t k)
{
    size_t n = 0;
    for (size_t i = 0; i < res->nevents; i++)
        n += res->events[i].kind == k;
    return n;
}

static const gd_cont_event_t *find_event(const gd_cont_result_t *res, gd_cont_event_kind_t k)
{
    for (size_t i = 0; i < res->nevents; i++)
        if (res->events[i].kind == k)
            return &res->events[i];
    return NULL;
}

static void test_synthetic_fold(void **state)
{
    (void)state;
    const double steps[3] = {0.1, 0.05, 0.0125};
    for (int k = 0; k < 3; k++) {
        gd_cont_req_t r;
        synthetic_req(&r, fold_residual, 1, 3, steps[k]);
        gd_cont_result_t res;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_continuation(&r, NULL, &res, &e), GD_OK);
        /* both roots at p = 1 (u = 1 and 3) are one branch around the fold */
        assert_int_equal(res.nbranches, 1);
        assert_int_equal(count_events(&res, GD_CONT_EV_FOLD), 1);
        const gd_cont_event_t *f = find_event(&res, GD_CONT_EV_FOLD);
        assert_true(fabs(f->parameter - 2) < 1e-6);
        assert_true(f->bracket[0] <= f->parameter && f->parameter <= f->bracket[1]);
        assert_true(fabs(f->unknown - 2) < 1e-3);
        /* every point is a root, and the branch covers [1, 2] twice */
        double umin = INFINITY, umax = -INFINITY, pmax = -INFINITY;
        for (size_t i = 0; i < res.npoints; i++) {
            const gd_cont_point_t *p = &res.points[i];
            double u = p->unknown;
            assert_true(fabs((u - 2) * (u - 2) + p->parameter - 2) < 1e-10);
            assert_true(p->parameter <= 2 + 1e-12);
            umin = fmin(umin, u);
            umax = fmax(umax, u);
            pmax = fmax(pmax, p->parameter);
        }
        assert_true(fabs(umin - 1) < 1e-9 && fabs(umax - 3) < 1e-9);
        assert_true(pmax > 2 - 1e-3);
        gd_cont_result_free(&res);
    }
}

static void test_synthetic_end_and_sequence(void **state)
{
    (void)state;
    const double steps[2] = {0.1, 0.03};
    for (int k = 0; k < 2; k++) {
        gd_cont_req_t r;
        synthetic_req(&r, end_residual, 1, 3, steps[k]);
        gd_cont_result_t res;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_continuation(&r, NULL, &res, &e), GD_OK);
        assert_int_equal(res.nbranches, 1);
        const gd_cont_event_t *end = find_event(&res, GD_CONT_EV_END);
        assert_non_null(end);
        assert_string_equal(end->cause, "left_region");
        assert_true(fabs(end->parameter - 2.5) < 1e-6);
        assert_true(end->bracket[0] <= 2.5 && 2.5 <= end->bracket[1] + 1e-12);
        assert_true(end->bracket[1] - end->bracket[0] < 1e-6);
        assert_int_equal(count_events(&res, GD_CONT_EV_ARC_SEQUENCE), 1);
        const gd_cont_event_t *sq = find_event(&res, GD_CONT_EV_ARC_SEQUENCE);
        assert_true(fabs(sq->parameter - 1.7) < 1e-6);
        assert_string_equal(sq->before, "S");
        assert_string_equal(sq->after, "S B1+");
        assert_string_equal(res.branches[0].end_forward, "left_region");
        gd_cont_result_free(&res);
    }
}

static void cancel_on_progress(void *user, double fraction, const char *phase)
{
    (void)fraction;
    (void)phase;
    atomic_store((atomic_int *)user, 1);
}

static void test_cancelled(void **state)
{
    (void)state;
    gd_cont_req_t r;
    synthetic_req(&r, fold_residual, 1, 3, 0.01);
    atomic_int flag = 0;
    gd_budget_t b = {.cancel = &flag, .progress = cancel_on_progress, .progress_user = &flag,
                     .span_hi = 1};
    gd_cont_result_t res;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_continuation(&r, &b, &res, &e), GD_ECANCELLED);
    assert_null(res.points);
}

/* ---- Purcell's swimmer, the bound from 2.6 ---- */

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

static void purcell_bound(double from, double to, double max_step, gd_cont_result_t *res)
{
    gd_cont_req_t r;
    memset(&r, 0, sizeof r);
    r.model = purcell();
    gd_pmp_req_default(&r.pmp);
    r.param = GD_CONT_BOUND;
    r.from = from;
    r.to = to;
    r.max_step = max_step;
    r.pmp.bound = from;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_continuation(&r, NULL, res, &e), GD_OK);
}

/* The direct solve at bound b: the solution of the family, or NULL. */
static const gd_pmp_solution_t *direct(double b, int samples, int corner, gd_direction_t dir,
                                       gd_pmp_result_t *res)
{
    gd_model_t m = purcell();
    gd_pmp_req_t r;
    gd_pmp_req_default(&r);
    r.bound = b;
    r.phi1_0[1] = b - 0.01;
    r.samples = samples;
    r.local_check = 0;
    r.best_gaits = 0;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_pmp_solve(&m, &r, NULL, res, &e), GD_OK);
    for (size_t i = 0; i < res->nsolutions; i++)
        if (res->solutions[i].quarter.corner_start == corner &&
            res->solutions[i].direction == dir)
            return &res->solutions[i];
    return NULL;
}

static void test_purcell_points_equal_direct_solves(void **state)
{
    (void)state;
    /* the forward diagonal gait and the corner-start reversed gait from
     * 2.6 (whose excess the direct scan brackets down to 2.64), the
     * diagonal-start reversed gait from 2.8 (inside the direct scan's range
     * b - 0.01 from 2.72 on) */
    int checked[3] = {0, 0, 0};
    for (int run = 0; run < 2; run++) {
    gd_cont_result_t res;
    if (run == 0)
        purcell_bound(2.6, 2.66, 0.02, &res);
    else
        purcell_bound(2.8, 3.0, 0.1, &res);
    for (size_t i = 0; i < res.npoints; i++) {
        const gd_cont_point_t *p = &res.points[i];
        int kind = p->family == GD_CONT_CORNER ? 1 : p->direction == GD_DIR_CW ? 0 : 2;
        /* up to three points of each kind */
        if (checked[kind] >= 3)
            continue;
        gd_pmp_result_t d;
        const gd_pmp_solution_t *s = direct(p->parameter, GD_PMP_DEFAULT_SAMPLES, p->family == GD_CONT_CORNER,
                                            p->direction, &d);
        if (!s && !p->on_grid) {
            gd_pmp_result_free(&d);
            continue; /* off the grid the direct scan may miss it: not compared */
        }
        assert_non_null(s);
        double want = p->family == GD_CONT_CORNER ? s->quarter.corner_excess : s->phi1_0;
        assert_true(fabs(p->unknown - want) < 1e-9);
        assert_true(fabs(p->x - s->displacement_quarter[0]) < 1e-9);
        checked[kind]++;
        gd_pmp_result_free(&d);
    }
    gd_cont_result_free(&res);
    }
    for (int k = 0; k < 3; k++)
        assert_true(checked[k] >= 2);
}

static void test_purcell_events_reproducible(void **state)
{
    (void)state;
    gd_cont_result_t a, b;
    purcell_bound(2.6, 2.8, 0.1, &a);
    purcell_bound(2.6, 2.8, 0.05, &b);
    /* the corner family's arc sequence changes (a second contact with the
     * bound appears), then its start leaves the corner for the diagonal;
     * the diagonal reversed family ends there reaching the corner */
    assert_int_equal(count_events(&a, GD_CONT_EV_ARC_SEQUENCE),
                     count_events(&b, GD_CONT_EV_ARC_SEQUENCE));
    assert_int_equal(count_events(&a, GD_CONT_EV_END), count_events(&b, GD_CONT_EV_END));
    for (size_t i = 0; i < a.nevents; i++) {
        const gd_cont_event_t *x = &a.events[i];
        if (x->kind == GD_CONT_EV_NEW_BRANCH)
            continue;
        int matched = 0;
        for (size_t k = 0; k < b.nevents; k++) {
            const gd_cont_event_t *y = &b.events[k];
            if (y->kind == x->kind && strcmp(y->cause, x->cause) == 0 &&
                fabs(y->parameter - x->parameter) < 1e-6)
                matched = 1;
        }
        assert_true(matched);
    }
    const gd_cont_event_t *sq = find_event(&a, GD_CONT_EV_ARC_SEQUENCE);
    assert_non_null(sq);
    assert_string_equal(sq->before, "B1+ corner");
    assert_string_equal(sq->after, "B1+ S B1+ corner");
    /* independent: the direct solves either side show both sequences (100
     * samples: the corner excess there, 0.02, is below the default scan's
     * first excess) */
    gd_pmp_result_t d;
    const gd_pmp_solution_t *s = direct(sq->parameter - 2e-6, 100, 1, GD_DIR_CCW, &d);
    assert_non_null(s);
    assert_int_equal(s->quarter.narcs, 1);
    gd_pmp_result_free(&d);
    s = direct(sq->parameter + 2e-6, 100, 1, GD_DIR_CCW, &d);
    assert_non_null(s);
    assert_int_equal(s->quarter.narcs, 3);
    gd_pmp_result_free(&d);
    /* the corner family ends where its excess reaches 0 (its start leaves
     * the corner for the diagonal); the diagonal reversed family, followed
     * back from 2.8, ends there reaching the corner: two families' ends,
     * located independently, at one bound */
    const gd_cont_event_t *corner_end = NULL, *diagonal_end = NULL;
    for (size_t i = 0; i < a.nevents; i++) {
        if (a.events[i].kind != GD_CONT_EV_END)
            continue;
        if (strcmp(a.events[i].cause, "unknown_reached_zero") == 0)
            corner_end = &a.events[i];
        if (strcmp(a.events[i].cause, "reached_corner") == 0)
            diagonal_end = &a.events[i];
    }
    assert_non_null(corner_end);
    assert_non_null(diagonal_end);
    assert_true(corner_end->unknown < 1e-6);
    assert_true(fabs(corner_end->parameter - diagonal_end->parameter) < 1e-6);
    assert_true(fabs(diagonal_end->unknown - diagonal_end->parameter) < 1e-6);
    gd_cont_result_free(&a);
    gd_cont_result_free(&b);
}


/* ---- the zero-level topology of H_x: Purcell's drag ratio ---- */

/* H_x in the minimum-perturbation frame of the model at drag ratio d (the
 * default region and grid of the API), at one point. */
static double hx_at(double d, const double phi[2])
{
    gd_model_t m = purcell();
    m.params[1] = d;
    double w = m.desc->default_half_width;
    const double region[2][2] = {{-w, w}, {-w, w}};
    gd_minpert_field_t *f = NULL;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_minpert_solve(&m, region, 41, NULL, &f, &e), GD_OK);
    gd_frame_t fr = gd_minpert_frame(f);
    gd_height_fn_t fn = {.model = &m, .frame = &fr, .component = GD_HX};
    double h;
    assert_int_equal(gd_height_point(&fn, phi, 0, &h, NULL, NULL, &e), GD_OK);
    gd_minpert_free(f);
    return h;
}

static void drag_ratio_run(double max_step, gd_cont_result_t *res)
{
    gd_cont_req_t r;
    memset(&r, 0, sizeof r);
    r.model = purcell();
    gd_pmp_req_default(&r.pmp);
    r.param = GD_CONT_DRAG_RATIO;
    r.from = 6;
    r.to = 10;
    r.max_step = max_step;
    r.zero_level = 1;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_continuation(&r, NULL, res, &e), GD_OK);
}

/* The four mirror-image saddles of H_x (near (-0.78, -1.95)) change sign
 * between drag ratios 6 and 10: the located value is the same under
 * another rescan grid, and H_x at the reported saddle has opposite signs
 * 1e-5 either side (H_x there moves by ~1.5e-3 per unit of drag ratio; the
 * saddle's location error, ~1e-7, changes H_x by ~1e-14). */
static void test_purcell_zero_level_topology(void **state)
{
    (void)state;
    gd_cont_result_t a, b;
    drag_ratio_run(0.5, &a);
    drag_ratio_run(0.3, &b);
    assert_int_equal(count_events(&a, GD_CONT_EV_ZERO_LEVEL), 1);
    assert_int_equal(count_events(&b, GD_CONT_EV_ZERO_LEVEL), 1);
    const gd_cont_event_t *x = find_event(&a, GD_CONT_EV_ZERO_LEVEL),
                          *y = find_event(&b, GD_CONT_EV_ZERO_LEVEL);
    assert_int_equal(x->images, 4);
    assert_true(x->bracket[1] - x->bracket[0] < 1e-6);
    assert_true(fabs(x->parameter - y->parameter) < 1e-6);
    assert_true(fabs(x->where[0] - y->where[0]) < 1e-5 && fabs(x->where[1] - y->where[1]) < 1e-5);
    double below = hx_at(x->parameter - 1e-5, x->where), above = hx_at(x->parameter + 1e-5, x->where);
    assert_true(below * above < 0);
    gd_cont_result_free(&a);
    gd_cont_result_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_synthetic_fold),
        cmocka_unit_test(test_synthetic_end_and_sequence),
        cmocka_unit_test(test_cancelled),
        cmocka_unit_test(test_purcell_points_equal_direct_solves),
        cmocka_unit_test(test_purcell_events_reproducible),
        cmocka_unit_test(test_purcell_zero_level_topology),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
