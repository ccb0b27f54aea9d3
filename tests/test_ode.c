/* test_ode: the CVODE wrapper of core/internal/ode.h on problems with known
 * solutions -- y' = -y (y = e^-t) and the harmonic oscillator
 * y1' = y2, y2' = -y1 from (1, 0) (y1 = cos t, zeros at pi/2 + k pi) --
 * and its rules: one step limit across restarts, root functions with
 * directions, dense output, counters summed over restarts, a failing
 * right-hand side reported as a status with CVODE's own message, and the
 * callbacks' failure recorder (gd_ode_guard_t) handing the right-hand
 * side's own status and message past CVODE; and the wrapper's own vector
 * operations (gd_ode_vector_ops) against the SUNDIALS serial vector's,
 * bit for bit, on every special case of each. */
#include <math.h>
#include <setjmp.h>
#include <stdatomic.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sundials/sundials_context.h>

#include "internal/ode.h"

static int decay(double t, const double *y, double *yd, void *user)
{
    (void)t;
    (void)user;
    yd[0] = -y[0];
    return 0;
}

static int oscillator(double t, const double *y, double *yd, void *user)
{
    (void)t;
    (void)user;
    yd[0] = y[1];
    yd[1] = -y[0];
    return 0;
}

static int first_component(double t, const double *y, double *g, void *user)
{
    (void)t;
    (void)user;
    g[0] = y[0];
    return 0;
}

static int failing(double t, const double *y, double *yd, void *user)
{
    (void)t;
    (void)y;
    (void)yd;
    (void)user;
    return -1;
}

/* y' = -y through a guard: the budget is checked at every call, and from
 * t = nan_after on the value is NaN (as a connection outside its domain
 * would give), at phi = (t, 2t). */
typedef struct {
    gd_ode_guard_t guard;
    const gd_budget_t *budget;
    double nan_after;
    long calls, calls_after_failure;
} guarded_t;

static int guarded_decay(double t, const double *y, double *yd, void *user)
{
    guarded_t *g = user;
    g->calls++;
    if (g->guard.status != GD_OK)
        g->calls_after_failure++;
    if (gd_ode_guard_enter(&g->guard, g->budget, "guarded decay") != 0)
        return -1;
    yd[0] = t >= g->nan_after ? NAN : -y[0];
    const double phi[2] = {t, 2 * t};
    return gd_ode_guard_finite(&g->guard, yd, 1, "decay rate", phi);
}

/* Solver for f from y0 at t = 0 with (rtol, atol) = (1e-10, 1e-12). */
static gd_ode_t *start(gd_ode_rhs_fn f, int n, const double *y0)
{
    gd_ode_t *o = NULL;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_ode_new(&o, n, f, NULL, &e), GD_OK);
    assert_int_equal(gd_ode_start(o, 0.0, y0, &e), GD_OK);
    assert_int_equal(gd_ode_set_tolerances(o, 1e-10, 1e-12, &e), GD_OK);
    return o;
}

/* The global error of a contracting problem stays within a small multiple
 * of the local tolerance (rtol 1e-10); measured here: |y(2) - e^-2| =
 * 2.1e-12 in 61 steps, and the same at t = 1.999 from the dense output.
 * The bound 1e-9 = 10 rtol leaves that room and still fails by orders for a
 * wrong right-hand side, tolerance or output time. */
static void test_decay_matches_exp(void **state)
{
    (void)state;
    const double y0 = 1;
    gd_ode_t *o = start(decay, 1, &y0);
    gd_error_t e;
    gd_error_init(&e);
    gd_ode_set_step_limit(o, 10000);
    double t = 0;
    gd_ode_event_t ev;
    assert_int_equal(gd_ode_advance(o, 2.0, &t, &ev, &e), GD_OK);
    assert_int_equal(ev, GD_ODE_REACHED);
    assert_true(t == 2.0);
    assert_true(fabs(gd_ode_state(o)[0] - exp(-2.0)) < 1e-9);
    /* dense output inside the last step */
    double tin = 0, y = 0;
    long steps = gd_ode_num_steps(o);
    assert_true(steps > 10 && gd_ode_num_rhs_evals(o) >= steps);
    assert_int_equal(gd_ode_time(o, &tin, &e), GD_OK);
    assert_true(tin >= 2.0);
    assert_int_equal(gd_ode_dense(o, 1.999, &y, &e), GD_OK);
    assert_true(fabs(y - exp(-1.999)) < 1e-9);
    gd_ode_free(o);
}

static void test_step_limit_spans_restarts(void **state)
{
    (void)state;
    const double y0[2] = {1, 0};
    gd_ode_t *o = start(oscillator, 2, y0);
    gd_error_t e;
    gd_error_init(&e);
    gd_ode_set_step_limit(o, 30);
    assert_int_equal(gd_ode_steps_left(o), 30);
    double t = 0;
    for (int k = 0; k < 10; k++)
        assert_int_equal(gd_ode_step(o, 100.0, &t, NULL, &e), GD_OK);
    assert_int_equal(gd_ode_steps_left(o), 20);
    long before = gd_ode_num_steps(o), rhs_before = gd_ode_num_rhs_evals(o);
    /* a restart starts a new CVODE history; the limit and counters go on */
    assert_int_equal(gd_ode_start(o, t, gd_ode_state(o), &e), GD_OK);
    assert_int_equal(gd_ode_num_steps(o), before);
    assert_int_equal(gd_ode_num_rhs_evals(o), rhs_before);
    assert_int_equal(gd_ode_steps_left(o), 20);
    /* 20 steps cannot reach t = 100 (the period 2 pi needs dozens) */
    assert_int_equal(gd_ode_advance(o, 100.0, &t, NULL, &e), GD_ELIMIT);
    assert_int_equal(e.status, GD_ELIMIT);
    assert_non_null(strstr(e.text, "step limit of 30 steps"));
    assert_int_equal(gd_ode_steps_left(o), 0);
    assert_int_equal(gd_ode_num_steps(o), before + 20);
    gd_error_init(&e);
    assert_int_equal(gd_ode_step(o, 100.0, &t, NULL, &e), GD_ELIMIT);
    gd_ode_free(o);
}

/* cos t falls through 0 at pi/2 and rises through 0 at 3 pi/2. */
static void test_roots_with_direction(void **state)
{
    (void)state;
    const double y0[2] = {1, 0};
    for (int dir = -1; dir <= 1; dir += 2) {
        gd_ode_t *o = start(oscillator, 2, y0);
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_ode_set_roots(o, 1, first_component, &dir, &e), GD_OK);
        gd_ode_set_step_limit(o, 10000);
        double t = 0;
        gd_ode_event_t ev;
        assert_int_equal(gd_ode_advance(o, 10.0, &t, &ev, &e), GD_OK);
        assert_int_equal(ev, GD_ODE_ROOT);
        assert_true(fabs(t - (dir < 0 ? M_PI / 2 : 3 * M_PI / 2)) < 1e-8);
        int found[1] = {0};
        assert_int_equal(gd_ode_roots_found(o, found, &e), GD_OK);
        assert_int_equal(found[0], dir);
        gd_ode_free(o);
    }
}

static void test_stop_time(void **state)
{
    (void)state;
    const double y0 = 1;
    gd_ode_t *o = start(decay, 1, &y0);
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_ode_set_stop_time(o, 0.75, &e), GD_OK);
    double t = 0;
    gd_ode_event_t ev = GD_ODE_REACHED;
    while (ev != GD_ODE_STOP_TIME)
        assert_int_equal(gd_ode_step(o, 5.0, &t, &ev, &e), GD_OK);
    assert_true(t == 0.75);
    assert_true(fabs(gd_ode_state(o)[0] - exp(-0.75)) < 1e-9);
    gd_ode_free(o);
}

static void test_failing_rhs_is_a_status(void **state)
{
    (void)state;
    const double y0 = 0;
    gd_ode_t *o = start(failing, 1, &y0);
    gd_error_t e;
    gd_error_init(&e);
    gd_ode_set_step_limit(o, 10000);
    double t = 0;
    assert_int_equal(gd_ode_advance(o, 1.0, &t, NULL, &e), GD_ENOCONV);
    assert_true(gd_ode_last_flag(o) < 0);
    assert_non_null(strstr(e.text, "integration failed (CVODE flag"));
    /* CVODE's own words, captured instead of printed */
    assert_true(strlen(gd_ode_last_message(o)) > 0);
    assert_non_null(strstr(e.text, gd_ode_last_message(o)));
    gd_ode_free(o);
}

/* The right-hand side's own failure is the answer, not CVODE's "the
 * right-hand side failed": its status, its message naming phi. */
static void test_guard_reports_the_rhs_failure(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    guarded_t g = {.nan_after = 0.5};
    gd_ode_guard_init(&g.guard, &e);
    gd_ode_t *o = NULL;
    const double y0 = 1;
    assert_int_equal(gd_ode_new(&o, 1, guarded_decay, &g, &e), GD_OK);
    assert_int_equal(gd_ode_start(o, 0.0, &y0, &e), GD_OK);
    assert_int_equal(gd_ode_set_tolerances(o, 1e-10, 1e-12, &e), GD_OK);
    double t = 0;
    gd_status_t st = gd_ode_advance(o, 1.0, &t, NULL, &e);
    assert_int_equal(st, GD_ENOCONV); /* the integrator's own view */
    assert_int_equal(gd_ode_guard_resolve(&g.guard, st), GD_ESINGULAR);
    assert_int_equal(e.status, GD_ESINGULAR);
    assert_non_null(strstr(e.text, "decay rate is not finite at phi = ("));
    /* the first failure's message stays (CVODE's came later) */
    assert_null(strstr(e.text, "CVODE"));
    /* a success is a success, whatever was recorded */
    assert_int_equal(gd_ode_guard_resolve(&g.guard, GD_OK), GD_OK);
    /* the first status wins */
    assert_int_equal(gd_ode_guard_fail(&g.guard, GD_ENOMEM), -1);
    assert_int_equal(g.guard.status, GD_ESINGULAR);
    gd_ode_free(o);
}

/* A spent budget inside the right-hand side: the cancellation, named. */
static void test_guard_checks_the_budget(void **state)
{
    (void)state;
    atomic_int cancel = 1;
    gd_budget_t b = gd_budget_deadline(0);
    b.cancel = &cancel;
    gd_error_t e;
    gd_error_init(&e);
    guarded_t g = {.budget = &b, .nan_after = INFINITY};
    gd_ode_guard_init(&g.guard, &e);
    gd_ode_t *o = NULL;
    const double y0 = 1;
    assert_int_equal(gd_ode_new(&o, 1, guarded_decay, &g, &e), GD_OK);
    assert_int_equal(gd_ode_start(o, 0.0, &y0, &e), GD_OK);
    assert_int_equal(gd_ode_set_tolerances(o, 1e-10, 1e-12, &e), GD_OK);
    double t = 0;
    gd_status_t st = gd_ode_advance(o, 1.0, &t, NULL, &e);
    assert_int_equal(gd_ode_guard_resolve(&g.guard, st), GD_ECANCELLED);
    assert_string_equal(e.text, "guarded decay: cancelled");
    /* CVODE stops at the first -1: the guard is consulted once per call */
    assert_int_equal(g.calls, 1);
    assert_int_equal(g.calls_after_failure, 0);
    /* once failed, a later call stops at once without looking further */
    cancel = 0;
    double yd = 0;
    assert_int_equal(guarded_decay(0.0, &y0, &yd, &g), -1);
    assert_true(yd == 0);
    gd_ode_free(o);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    gd_ode_t *o = NULL;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_ode_new(&o, 0, decay, NULL, &e), GD_EINVAL);
    assert_null(o);
    const double y0 = 1;
    o = start(decay, 1, &y0);
    gd_error_init(&e);
    int dir = 0;
    assert_int_equal(gd_ode_set_roots(o, 0, first_component, &dir, &e), GD_EINVAL);
    gd_error_init(&e);
    /* negative tolerances are CVODE's CV_ILL_INPUT, reported, not printed */
    assert_int_equal(gd_ode_set_tolerances(o, -1, 1e-12, &e), GD_ENOCONV);
    assert_non_null(strstr(e.text, "setting the tolerances failed"));
    gd_ode_free(o);
}

/* ---- the vector operations: the wrapper's against the library's ---- */

enum { VEC_SETS = 5 }; /* x, y, z, w and a spare, in each of the two sets */

typedef struct {
    N_Vector ref[VEC_SETS], own[VEC_SETS];
    sunindextype n;
} vec_pair_t;

/* Deterministic data spanning signs, zeros (both signs), tiny and large
 * magnitudes and ordinary values. */
static double vec_value(unsigned *seed, int moderate)
{
    *seed = *seed * 1103515245u + 12345u;
    unsigned r = (*seed >> 8) & 0xffff;
    if (moderate)
        return ((double)r - 32768) / 4097.0;
    switch (r % 8) {
    case 0: return 0.0;
    case 1: return -0.0;
    case 2: return ((double)r - 32768) * 1e-300;
    case 3: return ((double)r - 32768) * 1e250;
    default: return ((double)r - 32768) / 4097.0;
    }
}

/* moderate: no zeros and no extreme magnitudes (norms that neither
 * overflow nor vanish, so that their rounding is seen) */
static void vec_fill_as(vec_pair_t *p, unsigned seed, int moderate)
{
    for (int v = 0; v < VEC_SETS; v++) {
        sunrealtype *a = N_VGetArrayPointer(p->ref[v]), *b = N_VGetArrayPointer(p->own[v]);
        for (sunindextype i = 0; i < p->n; i++)
            a[i] = b[i] = vec_value(&seed, moderate);
    }
}

static void vec_fill(vec_pair_t *p, unsigned seed)
{
    vec_fill_as(p, seed, 0);
}

static void vec_same(const vec_pair_t *p)
{
    for (int v = 0; v < VEC_SETS; v++)
        assert_memory_equal(N_VGetArrayPointer(p->ref[v]), N_VGetArrayPointer(p->own[v]),
                            (size_t)p->n * sizeof(sunrealtype));
}

static void assert_same_double(double a, double b)
{
    assert_memory_equal(&a, &b, sizeof a);
}

/* Every branch of the serial linear sum (a, b in {1, -1, equal, opposite,
 * other, 0}; z distinct, z = x, z = y, x = y, x = y = z), the scale (z = x
 * or not, c = +-1 or other), const, abs, inv, add-const and the weighted
 * norms and the scale-add-multi, at lengths 1, 3, 8 (the PMP state) and 13,
 * against the library's functions on copies of the same data. */
static void test_vector_ops_match_the_library(void **state)
{
    (void)state;
    SUNContext ctx = NULL;
#if SUNDIALS_VERSION_MAJOR >= 7
    assert_int_equal(SUNContext_Create(SUN_COMM_NULL, &ctx), 0);
#else
    assert_int_equal(SUNContext_Create(NULL, &ctx), 0);
#endif
    static const double coef[] = {1, -1, 0, 2.5, -2.5, 0.1, -0.1, 3};
    const int nc = (int)(sizeof coef / sizeof coef[0]);
    static const sunindextype lengths[] = {1, 3, 8, 13};
    long checks = 0;
    for (size_t li = 0; li < sizeof lengths / sizeof lengths[0]; li++) {
        vec_pair_t p = {.n = lengths[li]};
        for (int v = 0; v < VEC_SETS; v++) {
            p.ref[v] = N_VNew_Serial(p.n, ctx);
            p.own[v] = N_VNew_Serial(p.n, ctx);
            assert_non_null(p.ref[v]);
            assert_non_null(p.own[v]);
            gd_ode_vector_ops(p.own[v]);
        }
        unsigned seed = 7u + (unsigned)li;
        for (int ia = 0; ia < nc; ia++)
            for (int ib = 0; ib < nc; ib++)
                for (int mode = 0; mode < 5; mode++) {
                    /* x, y, z as indices into the sets */
                    static const int alias[5][3] = {
                        {0, 1, 2}, {0, 1, 0}, {0, 1, 1}, {0, 0, 2}, {0, 0, 0}};
                    const int *m = alias[mode];
                    vec_fill(&p, seed++);
                    N_VLinearSum(coef[ia], p.ref[m[0]], coef[ib], p.ref[m[1]], p.ref[m[2]]);
                    N_VLinearSum(coef[ia], p.own[m[0]], coef[ib], p.own[m[1]], p.own[m[2]]);
                    vec_same(&p);
                    checks++;
                }
        for (int ic = 0; ic < nc; ic++) {
            for (int same = 0; same < 2; same++) {
                vec_fill(&p, seed++);
                N_VScale(coef[ic], p.ref[0], p.ref[same ? 0 : 1]);
                N_VScale(coef[ic], p.own[0], p.own[same ? 0 : 1]);
                vec_same(&p);
                vec_fill(&p, seed++);
                N_VAddConst(p.ref[0], coef[ic], p.ref[same ? 0 : 1]);
                N_VAddConst(p.own[0], coef[ic], p.own[same ? 0 : 1]);
                vec_same(&p);
                checks += 2;
            }
            vec_fill(&p, seed++);
            N_VConst(coef[ic], p.ref[2]);
            N_VConst(coef[ic], p.own[2]);
            vec_same(&p);
            checks++;
        }
        for (int rep = 0; rep < 64; rep++) {
            vec_fill_as(&p, seed++, rep % 2);
            N_VAbs(p.ref[0], p.ref[1]);
            N_VAbs(p.own[0], p.own[1]);
            N_VInv(p.ref[2], p.ref[3]);
            N_VInv(p.own[2], p.own[3]);
            vec_same(&p);
            /* weights as CVODE's: positive; and a zero vector's norm */
            N_VAbs(p.ref[4], p.ref[4]);
            N_VAbs(p.own[4], p.own[4]);
            if (rep == 0) {
                N_VConst(0, p.ref[0]);
                N_VConst(0, p.own[0]);
            }
            assert_same_double(N_VWrmsNorm(p.ref[0], p.ref[4]), N_VWrmsNorm(p.own[0], p.own[4]));
            assert_same_double(N_VWSqrSumLocal(p.ref[1], p.ref[4]),
                               N_VWSqrSumLocal(p.own[1], p.own[4]));
            checks += 4;
        }
        /* scale-add-multi (the library without a fused operation: one
         * linear sum per vector): Z = Y, Z distinct, and Z[0] = x (later
         * sums then read the updated x) */
        for (int nvec = 1; nvec <= 3; nvec++)
            for (int mode = 0; mode < 3; mode++)
                for (int ia = 0; ia < nc; ia++) {
                    sunrealtype cs[3] = {coef[ia], coef[(ia + 3) % nc], coef[(ia + 5) % nc]};
                    N_Vector yr[3] = {p.ref[1], p.ref[2], p.ref[3]};
                    N_Vector yo[3] = {p.own[1], p.own[2], p.own[3]};
                    N_Vector zr[3] = {p.ref[4], p.ref[3], p.ref[2]};
                    N_Vector zo[3] = {p.own[4], p.own[3], p.own[2]};
                    if (mode == 2) {
                        zr[0] = p.ref[0];
                        zo[0] = p.own[0];
                    }
                    vec_fill(&p, seed++);
                    N_VScaleAddMulti(nvec, cs, p.ref[0], yr, mode == 0 ? yr : zr);
                    N_VScaleAddMulti(nvec, cs, p.own[0], yo, mode == 0 ? yo : zo);
                    vec_same(&p);
                    checks++;
                }
        for (int v = 0; v < VEC_SETS; v++) {
            N_VDestroy(p.ref[v]);
            N_VDestroy(p.own[v]);
        }
    }
    assert_int_equal(checks, 4 * (8 * 8 * 5 + 8 * 5 + 64 * 4 + 3 * 3 * 8));
    SUNContext_Free(&ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decay_matches_exp),
        cmocka_unit_test(test_step_limit_spans_restarts),
        cmocka_unit_test(test_roots_with_direction),
        cmocka_unit_test(test_stop_time),
        cmocka_unit_test(test_failing_rhs_is_a_status),
        cmocka_unit_test(test_guard_reports_the_rhs_failure),
        cmocka_unit_test(test_guard_checks_the_budget),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_vector_ops_match_the_library),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
