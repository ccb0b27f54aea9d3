/* test_api_optimal_gait: POST /v1/optimal-gait through the real daemon.
 *
 * The numbers asserted are relations the endpoint must satisfy by
 * construction or by derivation (x > 0 in the reported direction, the gait
 * object is accepted unchanged by POST /v1/displacement and gives the same
 * exact x to that endpoint's accuracy ~1e-9, the quarter construction agrees
 * with the exact re-integration, the forward gait beats the best circle and
 * square (margins from tests/test_pmp.c's convergence study)); the
 * zero-level distance bound comes from a measured 0.022 rad (minimum-
 * perturbation frame, default region and grid) with a factor ~2 margin for
 * the grid of the contour; bad inputs must be 422 naming the field. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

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
    return td_daemon_stop(&daemon_);
}

static json_t *post_ok(const char *body)
{
    return td_post_ok(&daemon_, "/v1/optimal-gait", body, NULL);
}

static double num(const json_t *o, const char *key)
{
    const json_t *v = json_object_get(o, key);
    assert_true(json_is_number(v));
    return json_number_value(v);
}

static void test_purcell_forward(void **state)
{
    (void)state;
    json_t *j = post_ok("{\"model\": {\"preset\": \"purcell\"}, \"compare_zero_level\": true}");
    assert_string_equal(json_string_value(json_object_get(j, "frame")), "minimum_perturbation");
    assert_string_equal(json_string_value(json_object_get(j, "displacement_frame")), "middle");
    assert_non_null(json_object_get(j, "version"));
    assert_non_null(json_object_get(j, "tolerance"));
    assert_true(json_is_object(json_object_get(j, "model")));
    json_t *sols = json_object_get(j, "solutions");
    assert_int_equal(json_array_size(sols), 1);
    json_t *s = json_array_get(sols, 0);
    assert_string_equal(json_string_value(json_object_get(s, "direction")), "cw");
    double x = num(json_object_get(s, "displacement"), "x");
    double xq = num(json_object_get(s, "displacement_quarter"), "x");
    assert_true(x > 0);
    assert_true(fabs(x - xq) < 1e-8);
    assert_true(x - num(json_object_get(json_object_get(s, "best_circle"), "displacement"), "x") >
                0.05);
    assert_true(x - num(json_object_get(json_object_get(s, "best_square"), "displacement"), "x") >
                0.06);
    assert_true(json_is_true(json_object_get(json_object_get(s, "local_optimality"), "passed")));
    json_t *arcs = json_object_get(s, "arcs");
    assert_int_equal(json_array_size(arcs), 1);
    assert_string_equal(json_string_value(json_object_get(json_array_get(arcs, 0), "kind")),
                        "singular");
    /* the zero-level loop of H_x in minimum-perturbation coordinates is the
     * paper's predictor of this gait */
    json_t *zl = json_object_get(s, "zero_level");
    assert_true(json_is_true(json_object_get(zl, "closed")));
    assert_true(num(zl, "hausdorff") < 0.05);
    /* the reversed gait is missing and failures say why */
    json_t *fails = json_object_get(j, "failures");
    assert_true(json_array_size(fails) >= 1);
    for (size_t i = 0; i < json_array_size(fails); i++) {
        json_t *f = json_array_get(fails, i);
        assert_true(json_is_string(json_object_get(f, "kind")));
        assert_true(strlen(json_string_value(json_object_get(f, "message"))) > 10);
    }
    assert_true(json_array_size(json_object_get(j, "scan")) == 24);

    /* the gait object goes back into POST /v1/displacement unchanged */
    json_t *body = json_pack("{s:{s:s}, s:O}", "model", "preset", "purcell", "gait",
                             json_object_get(s, "gait"));
    char *text = json_dumps(body, JSON_COMPACT);
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, "/v1/displacement", text, &r), 0);
    assert_int_equal(r.status, 200);
    json_t *d = td_json(&r);
    double xd = num(json_object_get(d, "exact"), "x");
    assert_true(fabs(xd - x) < 1e-8);
    json_decref(d);
    td_response_free(&r);
    free(text);
    json_decref(body);
    json_decref(j);
}

static void test_purcell_bounded(void **state)
{
    (void)state;
    json_t *j = post_ok("{\"model\": {\"preset\": \"purcell\"}, \"bound\": 3.2, "
                        "\"frame\": \"middle\"}");
    json_t *sols = json_object_get(j, "solutions");
    assert_int_equal(json_array_size(sols), 2);
    json_t *rev = json_array_get(sols, 0), *fwd = json_array_get(sols, 1);
    assert_string_equal(json_string_value(json_object_get(rev, "direction")), "ccw");
    assert_string_equal(json_string_value(json_object_get(fwd, "direction")), "cw");
    double xr = num(json_object_get(rev, "displacement"), "x");
    double xf = num(json_object_get(fwd, "displacement"), "x");
    assert_true(xr > 2 * xf && xf > 0);
    int on_bound = 0;
    json_t *arcs = json_object_get(rev, "arcs");
    for (size_t i = 0; i < json_array_size(arcs); i++) {
        json_t *a = json_array_get(arcs, i);
        if (strcmp(json_string_value(json_object_get(a, "kind")), "on_bound") == 0) {
            on_bound++;
            assert_true(json_is_true(json_object_get(a, "nu_nonnegative")));
            assert_true(fabs(fabs(num(a, "bound_value")) - 3.2) < 1e-12);
        }
    }
    assert_true(on_bound >= 1);
    assert_true(json_is_null(json_object_get(j, "bound")) == 0);
    json_decref(j);
}

/* "search": {"phi1_0": [lo, b]} with "bound": b reads as "up to the bound":
 * the interior scan ends at b - min(0.01, 0.1 b), the margin the default
 * range keeps (README, optimal gait), and the start on the bound is the
 * corner family; so it is the same request as [lo, b - 0.01] for b = 1 (the
 * same answer, byte for byte), and beyond the bound is still a 422. */
static void test_search_up_to_the_bound(void **state)
{
    (void)state;
    td_response_t a, b;
    json_t *ja = td_post_ok(&daemon_, "/v1/optimal-gait",
                            "{\"model\": {\"preset\": \"purcell\"}, \"bound\": 1.0, "
                            "\"search\": {\"phi1_0\": [0.05, 1.0], \"samples\": 8}, \"points\": 64}", &a);
    json_t *jb = td_post_ok(&daemon_, "/v1/optimal-gait",
                            "{\"model\": {\"preset\": \"purcell\"}, \"bound\": 1.0, "
                            "\"search\": {\"phi1_0\": [0.05, 0.99], \"samples\": 8}, \"points\": 64}", &b);
    assert_int_equal(a.body_len, b.body_len);
    assert_memory_equal(a.body, b.body, a.body_len);
    assert_string_equal(td_header(&a, "ETag"), td_header(&b, "ETag"));
    /* the corner family is searched: the bounded cw optimum starts there */
    json_t *sols = json_object_get(ja, "solutions");
    assert_true(json_array_size(sols) >= 1);
    int corner = 0;
    for (size_t i = 0; i < json_array_size(sols); i++)
        corner |= strcmp(json_string_value(json_object_get(json_array_get(sols, i), "start")),
                         "corner") == 0;
    assert_true(corner);
    json_decref(ja);
    json_decref(jb);
    td_response_free(&a);
    td_response_free(&b);
    /* hi = b with lo past the scan's end, and hi beyond b: refused */
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, "/v1/optimal-gait",
                                  "{\"model\": {\"preset\": \"purcell\"}, \"bound\": 1.0, "
                                  "\"search\": {\"phi1_0\": [0.995, 1.0]}}", &r), 0);
    json_decref(td_assert_problem(&r, 422, "/search/phi1_0"));
    td_response_free(&r);
    assert_int_equal(td_post_json(&daemon_, "/v1/optimal-gait",
                                  "{\"model\": {\"preset\": \"purcell\"}, \"bound\": 1.0, "
                                  "\"search\": {\"phi1_0\": [0.05, 1.0000001]}}", &r), 0);
    json_decref(td_assert_problem(&r, 422, "/search/phi1_0"));
    td_response_free(&r);
}

static void expect_422(const char *body, const char *field)
{
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, "/v1/optimal-gait", body, &r), 0);
    json_t *p = td_assert_problem(&r, 422, field);
    json_decref(p);
    td_response_free(&r);
}

static void test_bad_inputs(void **state)
{
    (void)state;
    expect_422("{}", "/model");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"bogus\": 1}", "/bogus");
    expect_422("{\"model\": {\"type\": \"purcell\", \"links\": [1, 1, 0.5]}}", "/model/links");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"bound\": -1}", "/bound");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"bound\": \"big\"}", "/bound");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"search\": {\"phi1_0\": [2, 1]}}",
               "/search/phi1_0");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"search\": {\"phi1_0\": [0.1]}}",
               "/search/phi1_0");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"bound\": 2, "
               "\"search\": {\"phi1_0\": [0.5, 2.5]}}",
               "/search/phi1_0");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"search\": {\"samples\": 1}}",
               "/search/samples");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"search\": {\"samples\": 100000}}",
               "/search/samples");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"search\": {\"step\": 1}}",
               "/search/step");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"points\": 3}", "/points");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"tolerance\": {\"rtol\": 1}}",
               "/tolerance/rtol");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"compare_zero_level\": 3}",
               "/compare_zero_level");
    expect_422("{\"model\": {\"preset\": \"purcell\"}, \"frame\": \"nowhere\"}", "/frame");
}

static void test_no_solution_is_200(void **state)
{
    (void)state;
    json_t *j = post_ok("{\"model\": {\"preset\": \"purcell\"}, "
                        "\"search\": {\"phi1_0\": [2.0, 3.5], \"samples\": 8}}");
    assert_int_equal(json_array_size(json_object_get(j, "solutions")), 0);
    json_t *fails = json_object_get(j, "failures");
    int no_sign = 0;
    for (size_t i = 0; i < json_array_size(fails); i++)
        no_sign += strcmp(json_string_value(json_object_get(json_array_get(fails, i), "kind")),
                          "no_sign_change") == 0;
    assert_int_equal(no_sign, 1);
    json_decref(j);
}

/* The smallest bounds: the default search range must shrink inside the bound
 * (it once came out empty below b = 0.01 and the 422 named /search/phi1_0, a
 * member the client never sent).  Whatever is found must respect the bound,
 * the constraint |phi_i| <= b itself. */
static void test_tiny_bound(void **state)
{
    (void)state;
    const double b = 0.005;
    json_t *j = post_ok("{\"model\": {\"preset\": \"purcell\"}, \"bound\": 0.005}");
    json_t *range = json_object_get(json_object_get(j, "search"), "phi1_0");
    double lo = json_real_value(json_array_get(range, 0)), hi = json_real_value(json_array_get(range, 1));
    assert_true(lo > 0 && lo < hi && hi < b);
    json_t *sols = json_object_get(j, "solutions");
    for (size_t i = 0; i < json_array_size(sols); i++) {
        json_t *pts = json_object_get(json_object_get(json_array_get(sols, i), "gait"), "points");
        assert_true(json_array_size(pts) > 0);
        for (size_t k = 0; k < json_array_size(pts); k++)
            for (size_t c = 0; c < 2; c++)
                assert_true(fabs(json_real_value(json_array_get(json_array_get(pts, k), c))) <=
                            b * (1 + 1e-12));
    }
    json_decref(j);
}

/* The best circle and square depend on the model, the amplitude limit, the
 * directions and the displacement tolerances only: kept in the blob store,
 * a request that differs in anything else (here the reported polyline's
 * points) reuses them and reports the same numbers; another displacement
 * tolerance is another key. */
static void test_best_gaits_stored(void **state)
{
    (void)state;
    const char *bodies[3] = {
        "{\"model\": {\"preset\": \"purcell\"}, \"search\": {\"phi1_0\": [1, 2], \"samples\": 3},"
        " \"points\": 64}",
        "{\"model\": {\"preset\": \"purcell\"}, \"search\": {\"phi1_0\": [1, 2], \"samples\": 3},"
        " \"points\": 96}",
        "{\"model\": {\"preset\": \"purcell\"}, \"search\": {\"phi1_0\": [1, 2], \"samples\": 3},"
        " \"points\": 64, \"tolerance\": {\"displacement_rtol\": 1e-10}}"};
    double circle[3], square[3], hits[4], misses[4];
    for (int k = 0; k < 3; k++) {
        hits[k] = td_metric(&daemon_, "gaitd_blob_hits_total");
        misses[k] = td_metric(&daemon_, "gaitd_blob_misses_total");
        json_t *j = post_ok(bodies[k]);
        json_t *s = json_array_get(json_object_get(j, "solutions"), 0);
        assert_non_null(s);
        circle[k] = num(json_object_get(json_object_get(s, "best_circle"), "displacement"), "x");
        square[k] = num(json_object_get(json_object_get(s, "best_square"), "displacement"), "x");
        assert_true(json_is_true(json_object_get(json_object_get(s, "local_optimality"), "passed")));
        json_decref(j);
    }
    hits[3] = td_metric(&daemon_, "gaitd_blob_hits_total");
    misses[3] = td_metric(&daemon_, "gaitd_blob_misses_total");
    /* the second request found the first one's best gaits ... */
    assert_true(hits[2] >= hits[1] + 1);
    assert_true(circle[1] == circle[0] && square[1] == square[0]);
    /* ... the third, another tolerance, did not (a miss, then computed: the
     * same best gaits to that tolerance's accuracy) */
    assert_true(misses[3] >= misses[2] + 1);
    assert_true(fabs(circle[2] - circle[0]) < 1e-8 && fabs(square[2] - square[0]) < 1e-8);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_purcell_forward),
        cmocka_unit_test(test_purcell_bounded),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_search_up_to_the_bound),
        cmocka_unit_test(test_no_solution_is_200),
        cmocka_unit_test(test_tiny_bound),
        cmocka_unit_test(test_best_gaits_stored),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
