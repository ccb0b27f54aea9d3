/* test_api_optimal_gait_efficiency: POST /v1/optimal-gait with "objective":
 * "efficiency" and "pareto" through the real daemon (tests/support/daemon.h).
 *
 * Method "both" reports PMP and direct agreeing to the contract's 1e-6 in
 * efficiency and 1e-5 in phi1(0); "direct" alone gives the same direct
 * numbers; the optimum beats the best circle, square and the displacement
 * optimum; the reported polyline re-integrated exactly has the efficiency of
 * the Fourier optimum to 1e-6 (spline of 512 vertices); a bound above the
 * optimum's amplitude changes no number; the front is monotone; members of
 * another objective are 422s naming them; the default displacement request's
 * answer does not mention the objective. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <jansson.h>

#include "daemon.h"

static td_daemon_t daemon_;

static int setup(void **state)
{
    (void)state;
    return td_daemon_start(&daemon_, "--workers 2");
}

static int teardown(void **state)
{
    (void)state;
    return td_daemon_stop(&daemon_) == 0 ? 0 : -1;
}

static double num(const json_t *o, const char *path)
{
    const json_t *v = o;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", path);
    for (char *tok = strtok(buf, "/"); tok && v; tok = strtok(NULL, "/"))
        v = json_object_get(v, tok);
    assert_non_null(v);
    assert_true(json_is_number(v));
    return json_number_value(v);
}

static void test_both_methods_agree(void **state)
{
    (void)state;
    const char *presets[3] = {"purcell", "perfect_fluid_eta_1_3", "perfect_fluid_eta_1_2"};
    for (int i = 0; i < 3; i++) {
        char body[256];
        snprintf(body, sizeof body,
                 "{\"model\": {\"preset\": \"%s\"}, \"objective\": \"efficiency\"}", presets[i]);
        json_t *j = td_post_ok(&daemon_, "/v1/optimal-gait", body, NULL);
        assert_non_null(j);
        assert_true(json_is_true(json_object_get(json_object_get(j, "agreement"), "passed")));
        assert_true(num(j, "agreement/efficiency_relative") <= 1e-6);
        assert_true(num(j, "agreement/phi1_0") <= 1e-5);
        double eff = num(j, "efficiency");
        assert_true(eff > num(j, "comparison/best_circle/efficiency"));
        assert_true(eff > num(j, "comparison/best_square/efficiency"));
        assert_true(eff > num(j, "comparison/displacement_optimum/efficiency"));
        assert_true(fabs(num(j, "exact/efficiency") - eff) <= 1e-6 * eff);
        assert_true(json_is_true(json_object_get(json_object_get(j, "local_optimality"), "passed")));
        assert_int_equal(json_array_size(json_object_get(j, "points")), 512);
        assert_true(num(j, "x") > 0);
        /* direct alone: the same direct optimum, no PMP */
        snprintf(body, sizeof body,
                 "{\"model\": {\"preset\": \"%s\"}, \"objective\": \"efficiency\", "
                 "\"method\": \"direct\"}", presets[i]);
        json_t *d = td_post_ok(&daemon_, "/v1/optimal-gait", body, NULL);
        assert_non_null(d);
        assert_true(json_is_null(json_object_get(d, "pmp")));
        assert_true(num(d, "efficiency") == num(j, "direct/efficiency"));
        assert_true(num(d, "phi1_0") == num(j, "direct/phi1_0"));
        /* a bound above the optimum's amplitude changes nothing */
        double amp = num(j, "direct/max_abs_phi");
        snprintf(body, sizeof body,
                 "{\"model\": {\"preset\": \"%s\"}, \"objective\": \"efficiency\", "
                 "\"bound\": %.17g}", presets[i], amp + 0.1);
        json_t *b = td_post_ok(&daemon_, "/v1/optimal-gait", body, NULL);
        assert_non_null(b);
        assert_true(json_is_false(json_object_get(b, "bound_active")));
        assert_true(num(b, "efficiency") == eff);
        assert_true(num(b, "phi1_0") == num(j, "phi1_0"));
        json_decref(b);
        json_decref(d);
        json_decref(j);
    }
}

/* A bound that cuts the optimum (Purcell's reaches |phi1| = 1.437): the
 * direct method keeps every node within it, loses efficiency, still beats
 * the best circle within the bound; the bounded PMP runs along phi1 = b and
 * agrees to what the algebraically converging Fourier gaits reach
 * (measured 2.1e-6).  b = 1.0 cuts the unbounded diagonal crossing
 * (a = 1.044), but the bounded optimum crosses inside the bound: the
 * diagonal-start PMP is served (a = 0.7363; the corner-start extremal,
 * 12% less efficient than the direct gait, is not the optimum) and agrees
 * with the direct method as at b = 1.2 (measured 3.0e-5 relative
 * efficiency, 1.6e-4 in phi1(0) at 24 harmonics), with method pmp too. */
static void test_bound_that_cuts(void **state)
{
    (void)state;
    json_t *j = td_post_ok(&daemon_, "/v1/optimal-gait",
                           "{\"model\": {\"preset\": \"purcell\"}, \"objective\": "
                           "\"efficiency\", \"bound\": 1.2, \"points\": 64}", NULL);
    assert_non_null(j);
    assert_true(json_is_true(json_object_get(j, "bound_active")));
    assert_int_equal(num(j, "pmp/joint"), 1);
    assert_true(num(j, "pmp/max_residual") <= 1e-10);
    assert_true(num(j, "agreement/efficiency_relative") <= 1e-5);
    assert_true(num(j, "efficiency") == num(j, "pmp/efficiency"));
    assert_true(num(j, "direct/max_abs_phi") <= 1.2 + 1e-9);
    double eff = num(j, "efficiency");
    assert_true(eff < 0.0641980130);               /* the unbounded optimum */
    assert_true(eff >= num(j, "direct/efficiency"));  /* the Fourier gaits are a subset */
    assert_true(eff > num(j, "comparison/best_circle/efficiency"));
    assert_true(num(j, "comparison/best_circle/amplitude") <= 1.2 * sqrt(2) + 1e-9);
    const json_t *pts = json_object_get(j, "points");
    for (size_t i = 0; i < json_array_size(pts); i++)
        for (size_t k = 0; k < 2; k++)
            assert_true(fabs(json_number_value(json_array_get(json_array_get(pts, i), k))) <=
                        1.2 + 1e-6);
    /* algebraic convergence: the efficiency still grows with the harmonics */
    const json_t *ref = json_object_get(json_object_get(j, "direct"), "refinement");
    assert_true(json_array_size(ref) >= 3);
    for (size_t i = 1; i < json_array_size(ref); i++)
        assert_true(num(json_array_get(ref, i), "objective") >=
                    num(json_array_get(ref, i - 1), "objective"));
    json_decref(j);
    j = td_post_ok(&daemon_, "/v1/optimal-gait",
                   "{\"model\": {\"preset\": \"purcell\"}, \"objective\": "
                   "\"efficiency\", \"bound\": 1.0, \"points\": 64}", NULL);
    assert_non_null(j);
    assert_null(json_object_get(j, "pmp_note"));
    assert_string_equal(json_string_value(json_object_get(json_object_get(j, "pmp"), "start")),
                        "diagonal");
    assert_true(num(j, "pmp/max_residual") <= 1e-10);
    assert_true(num(j, "pmp/phi1_0") < 1.0);
    assert_true(fabs(num(j, "pmp/bound_value") - 1.0) <= 1e-9);
    assert_true(num(j, "agreement/efficiency_relative") <= 1e-4);
    assert_true(num(j, "agreement/phi1_0") <= 1e-3);
    assert_int_equal(num(j, "agreement/harmonics"), 24);
    assert_true(num(j, "efficiency") == num(j, "pmp/efficiency"));
    assert_true(num(j, "efficiency") >= num(j, "direct/efficiency"));
    assert_true(num(j, "direct/max_abs_phi") <= 1.0 + 1e-9);
    double eff_both = num(j, "efficiency");
    json_decref(j);
    j = td_post_ok(&daemon_, "/v1/optimal-gait",
                   "{\"model\": {\"preset\": \"purcell\"}, \"objective\": "
                   "\"efficiency\", \"bound\": 1.0, \"points\": 64, \"method\": \"pmp\"}", NULL);
    assert_non_null(j);
    assert_true(json_is_null(json_object_get(j, "direct")));
    assert_true(num(j, "efficiency") == eff_both);
    assert_true(num(j, "seed/efficiency") < eff_both);
    json_decref(j);
}

static void test_pareto_front(void **state)
{
    (void)state;
    json_t *j = td_post_ok(&daemon_, "/v1/optimal-gait",
                           "{\"model\": {\"preset\": \"perfect_fluid_eta_1_3\"}, "
                           "\"objective\": \"pareto\", \"count\": 5}", NULL);
    assert_non_null(j);
    assert_true(json_is_true(json_object_get(j, "monotone")));
    const json_t *f = json_object_get(j, "front");
    assert_int_equal(json_array_size(f), 5);
    double prev = 0;
    for (size_t i = 0; i < 5; i++) {
        double x = num(json_array_get(f, i), "x");
        assert_true(x > prev);
        prev = x;
    }
    assert_true(num(json_array_get(f, 0), "efficiency") ==
                num(j, "ends/efficiency_optimum/efficiency"));
    assert_int_equal(json_array_size(json_object_get(j, "pmp_checks")), 2);
    json_decref(j);
}

static void expect_422(const char *body, const char *field)
{
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, "/v1/optimal-gait", body, &r), 0);
    json_t *j = td_assert_problem(&r, 422, field);
    json_decref(j);
    td_response_free(&r);
}

static void test_members_of_another_objective(void **state)
{
    (void)state;
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"count\": 4}", "/count");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"objective\": \"efficiency\", "
               "\"count\": 4}", "/count");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"method\": \"direct\"}", "/method");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"objective\": \"displacement\", "
               "\"method\": \"pmp\"}", "/method");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"objective\": \"efficiency\", "
               "\"compare_zero_level\": true}", "/compare_zero_level");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"objective\": \"efficiency\", "
               "\"search\": {\"samples\": 4}}", "/search");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"objective\": \"speed\"}", "/objective");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"objective\": \"efficiency\", "
               "\"method\": \"sqp\"}", "/method");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"objective\": \"pareto\", "
               "\"count\": 1}", "/count");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"objective\": \"efficiency\", "
               "\"bound\": -1}", "/bound");
}

/* The three objectives read "model" and "bound" with one reader: the same
 * 422s, naming the same members; the unequal-links detail says what needs
 * equal outer links in each. */
static void test_model_and_bound_read_alike(void **state)
{
    (void)state;
    static const char *const objectives[] = {"displacement", "efficiency", "pareto"};
    static const char *const needs[] = {"the symmetric quarter-gait construction needs",
                                        "the symmetric gaits need", "the symmetric gaits need"};
    for (int o = 0; o < 3; o++) {
        char body[256];
        td_response_t r;
        snprintf(body, sizeof body,
                 "{\"model\": {\"type\": \"purcell\", \"links\": [1, 1, 0.5]}, "
                 "\"objective\": \"%s\"}", objectives[o]);
        assert_int_equal(td_post_json(&daemon_, "/v1/optimal-gait", body, &r), 0);
        json_t *p = td_assert_problem(&r, 422, "/model/links");
        const char *detail = json_string_value(json_object_get(p, "detail"));
        assert_non_null(detail);
        char want[160];
        snprintf(want, sizeof want, "%s equal outer links (links[0] = links[2]); got 1 and 0.5",
                 needs[o]);
        assert_string_equal(detail, want);
        json_decref(p);
        td_response_free(&r);
        static const char *const bounds[] = {"-1", "0", "\"big\"", "100"};
        for (int b = 0; b < 4; b++) {
            snprintf(body, sizeof body,
                     "{\"model\": {\"preset\": \"purcell\"}, \"objective\": \"%s\", "
                     "\"bound\": %s}", objectives[o], bounds[b]);
            expect_422(body, "/bound");
        }
        snprintf(body, sizeof body, "{\"model\": {\"preset\": \"nope\"}, \"objective\": \"%s\"}",
                 objectives[o]);
        assert_int_equal(td_post_json(&daemon_, "/v1/optimal-gait", body, &r), 0);
        assert_int_equal(r.status, 422);
        json_t *j = json_loads(r.body, 0, NULL);
        assert_non_null(j);
        const char *field = json_string_value(json_object_get(j, "field"));
        assert_non_null(field);
        assert_true(strncmp(field, "/model", 6) == 0);
        json_decref(j);
        td_response_free(&r);
    }
}

static void test_displacement_default_unchanged(void **state)
{
    (void)state;
    td_response_t a, b;
    const char *base = "{\"model\": {\"preset\": \"purcell\"}, \"points\": 16, "
                       "\"search\": {\"samples\": 4}}";
    const char *expl = "{\"model\": {\"preset\": \"purcell\"}, \"points\": 16, "
                       "\"search\": {\"samples\": 4}, \"objective\": \"displacement\"}";
    json_t *ja = td_post_ok(&daemon_, "/v1/optimal-gait", base, &a);
    json_t *jb = td_post_ok(&daemon_, "/v1/optimal-gait", expl, &b);
    assert_non_null(ja);
    assert_non_null(jb);
    assert_null(json_object_get(ja, "objective"));
    assert_string_equal(td_header(&a, "ETag"), td_header(&b, "ETag"));
    json_decref(ja);
    json_decref(jb);
    td_response_free(&a);
    td_response_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_both_methods_agree),
        cmocka_unit_test(test_bound_that_cuts),
        cmocka_unit_test(test_pareto_front),
        cmocka_unit_test(test_members_of_another_objective),
        cmocka_unit_test(test_model_and_bound_read_alike),
        cmocka_unit_test(test_displacement_default_unchanged),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
