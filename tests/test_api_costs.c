/* test_api_costs: the metric on POST /v1/connection ("metric": true) and the
 * costs on POST /v1/displacement ("costs": true, "period") through the real
 * daemon (tests/support/daemon.h).
 *
 * Answers carry core's doubles exactly (compared with core/metric.h and
 * core/costs.h called in-process); G is the same in every frame; the least
 * cost is named by what the model's metric means (energy for Purcell, action
 * for the perfect fluid); the new members at their defaults leave the cache
 * key (ETag) of every old request unchanged, and set they change it; every
 * bad value is a 422 naming its member. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "api.h"
#include "connection_text.h"
#include "costs.h"
#include "daemon.h"
#include "metric.h"

static td_daemon_t daemon_;
static const gd_model_t purcell = {.kind = GD_MODEL_PURCELL, .links = {1, 1, 1},
                                   .drag_coefficient = 1, .drag_ratio = 2};
static const gd_model_t fluid_1_3 = {.kind = GD_MODEL_PERFECT_FLUID,
                                     .links = {1.0 / 3, 1, 1.0 / 3}, .aspect_ratio = 0.2,
                                     .fluid_density = 1, .body_density = 1};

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

static void expect_problem(const char *path, const char *body, const char *field)
{
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, path, body, &r), 0);
    if (r.status != 422)
        fprintf(stderr, "body %s -> %ld %s\n", body, r.status, r.body);
    json_t *j = td_assert_problem(&r, 422, field);
    json_decref(j);
    td_response_free(&r);
}

static double num(const json_t *v)
{
    assert_true(json_is_number(v));
    return json_number_value(v);
}

/* G of shape i of an answer, member name ("G", "dG_dphi1", ...). */
static void answer_metric(const json_t *j, const char *name, size_t i, double g[2][2])
{
    const json_t *m = json_array_get(json_object_get(j, name), i);
    assert_int_equal(json_array_size(m), 2);
    for (size_t r = 0; r < 2; r++)
        for (size_t c = 0; c < 2; c++)
            g[r][c] = num(json_array_get(json_array_get(m, r), c));
}

#define SHAPES "[[0, 0], [0.5, -0.3], [-1.2, 2.1]]"
static const double shapes[3][2] = {{0, 0}, {0.5, -0.3}, {-1.2, 2.1}};

static void test_connection_metric_exact_doubles(void **state)
{
    (void)state;
    const char *bodies[2] = {
        "{\"model\": {\"preset\": \"purcell\"}, \"metric\": true, \"derivatives\": true, "
        "\"shapes\": " SHAPES "}",
        "{\"model\": {\"preset\": \"perfect_fluid_eta_1_3\"}, \"metric\": true, "
        "\"derivatives\": true, \"shapes\": " SHAPES "}"};
    const gd_model_t *models[2] = {&purcell, &fluid_1_3};
    for (int k = 0; k < 2; k++) {
        json_t *j = td_post_ok(&daemon_, "/v1/connection", bodies[k], NULL);
        for (size_t i = 0; i < 3; i++) {
            gd_metric_t g;
            gd_error_t e;
            gd_error_init(&e);
            assert_int_equal(gd_metric_eval(models[k], NULL, shapes[i], 1, &g, &e), GD_OK);
            const char *names[3] = {"G", "dG_dphi1", "dG_dphi2"};
            for (int d = 0; d < 3; d++) {
                double a[2][2];
                answer_metric(j, names[d], i, a);
                for (int r = 0; r < 2; r++)
                    for (int c = 0; c < 2; c++)
                        assert_true(a[r][c] == g.G[d][r][c]);
            }
        }
        assert_non_null(json_object_get(j, "A"));
        json_decref(j);
    }
    /* without derivatives: G only */
    json_t *j = td_post_ok(&daemon_, "/v1/connection",
                           "{\"model\": {\"preset\": \"purcell\"}, \"metric\": true, "
                           "\"shapes\": [[0.5, -0.3]]}", NULL);
    assert_non_null(json_object_get(j, "G"));
    assert_null(json_object_get(j, "dG_dphi1"));
    assert_null(json_object_get(j, "dA_dphi1"));
    json_decref(j);
    /* without metric: no G */
    j = td_post_ok(&daemon_, "/v1/connection",
                   "{\"model\": {\"preset\": \"purcell\"}, \"derivatives\": true, "
                   "\"shapes\": [[0.5, -0.3]]}", NULL);
    assert_null(json_object_get(j, "G"));
    assert_null(json_object_get(j, "dG_dphi1"));
    json_decref(j);
}

static void test_connection_metric_every_frame(void **state)
{
    (void)state;
    const char *frames[3] = {"middle", "com_mean", "minimum_perturbation"};
    double ref[3][3][2][2];
    for (int f = 0; f < 3; f++) {
        char body[512];
        snprintf(body, sizeof body,
                 "{\"model\": {\"preset\": \"perfect_fluid_eta_1_2\"}, \"frame\": \"%s\", "
                 "\"metric\": true, \"derivatives\": true, \"shapes\": [[0.4, 0.9], [-1, -0.2]]}",
                 frames[f]);
        json_t *j = td_post_ok(&daemon_, "/v1/connection", body, NULL);
        const char *names[3] = {"G", "dG_dphi1", "dG_dphi2"};
        for (size_t i = 0; i < 2; i++)
            for (int d = 0; d < 3; d++) {
                double g[2][2];
                answer_metric(j, names[d], i, g);
                for (int r = 0; r < 2; r++)
                    for (int c = 0; c < 2; c++) {
                        if (f == 0)
                            ref[i][d][r][c] = g[r][c];
                        else
                            assert_true(fabs(g[r][c] - ref[i][d][r][c]) <=
                                        1e-10 * (fabs(ref[i][0][0][0]) + fabs(ref[i][0][1][1])));
                    }
            }
        json_decref(j);
    }
}

/* run_text (what the server sends) and run answer the same JSON. */
static void test_connection_text_path_with_metric(void **state)
{
    (void)state;
    const char *bodies[2] = {
        "{\"model\": {\"preset\": \"purcell\"}, \"metric\": true, \"shapes\": " SHAPES "}",
        "{\"model\": {\"type\": \"perfect_fluid\", \"links\": [1e-6, 2e-6, 1.5e-6]}, "
        "\"frame\": \"com_mean\", \"metric\": true, \"derivatives\": true, \"shapes\": " SHAPES
        "}"};
    for (int b = 0; b < 2; b++) {
        json_error_t je;
        json_t *body = json_loads(bodies[b], 0, &je);
        assert_non_null(body);
        json_t *canon = NULL;
        api_error_t e;
        api_error_init(&e);
        void *req = api_connection_endpoint.parse(body, &canon, &e);
        assert_non_null(req);
        assert_true(json_is_true(json_object_get(canon, "metric")));
        api_ctx_t ctx = {0};
        json_t *a = api_connection_endpoint.run(req, &ctx, &e);
        assert_non_null(a);
        size_t len = 0;
        char *text = api_connection_run_text(req, &ctx, &len, &e);
        assert_non_null(text);
        json_t *t = json_loads(text, 0, &je);
        assert_non_null(t);
        assert_true(json_equal(a, t));
        assert_non_null(json_object_get(t, "G"));
        json_decref(t);
        free(text);
        json_decref(a);
        json_decref(canon);
        json_decref(body);
        api_connection_endpoint.free_req(req);
    }
}

static char *etag_of(const char *path, const char *body)
{
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, path, body, &r), 0);
    assert_int_equal(r.status, 200);
    const char *e = td_header(&r, "ETag");
    assert_non_null(e);
    char *copy = strdup(e);
    td_response_free(&r);
    return copy;
}

/* Members at their defaults are not part of the cache key. */
static void test_defaults_keep_the_cache_key(void **state)
{
    (void)state;
    const char *groups[2][3] = {
        {"{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0.1, 0.2]]}",
         "{\"model\": {\"preset\": \"purcell\"}, \"metric\": false, \"shapes\": [[0.1, 0.2]]}",
         "{\"model\": {\"preset\": \"purcell\"}, \"metric\": true, \"shapes\": [[0.1, 0.2]]}"},
        {"{\"model\": {\"preset\": \"purcell\"}, \"gait\": {\"type\": \"circle\", \"amplitude\": 0.5}}",
         "{\"model\": {\"preset\": \"purcell\"}, \"costs\": false, "
         "\"gait\": {\"type\": \"circle\", \"amplitude\": 0.5}}",
         "{\"model\": {\"preset\": \"purcell\"}, \"costs\": true, "
         "\"gait\": {\"type\": \"circle\", \"amplitude\": 0.5}}"}};
    const char *paths[2] = {"/v1/connection", "/v1/displacement"};
    for (int g = 0; g < 2; g++) {
        char *plain = etag_of(paths[g], groups[g][0]);
        char *off = etag_of(paths[g], groups[g][1]);
        char *on = etag_of(paths[g], groups[g][2]);
        assert_string_equal(plain, off);
        assert_string_not_equal(plain, on);
        free(plain);
        free(off);
        free(on);
    }
    /* the default period is the explicit period 1; another period is another answer */
    char *dflt = etag_of("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, "
                         "\"costs\": true, \"gait\": {\"type\": \"circle\", \"amplitude\": 0.5}}");
    char *one = etag_of("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, "
                        "\"costs\": true, \"period\": 1.0, "
                        "\"gait\": {\"type\": \"circle\", \"amplitude\": 0.5}}");
    char *two = etag_of("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, "
                        "\"costs\": true, \"period\": 2, "
                        "\"gait\": {\"type\": \"circle\", \"amplitude\": 0.5}}");
    assert_string_equal(dflt, one);
    assert_string_not_equal(dflt, two);
    free(dflt);
    free(one);
    free(two);
}

static void check_costs(const char *preset, const gd_model_t *m, const char *least_name,
                        double factor)
{
    char body[512];
    snprintf(body, sizeof body,
             "{\"model\": {\"preset\": \"%s\"}, \"methods\": [\"exact\"], \"costs\": true, "
             "\"period\": 2.5, \"samples\": 5, \"gait\": {\"type\": \"circle\", "
             "\"amplitude\": 1, \"phase\": 0.78539816339744831}}", preset);
    json_t *j = td_post_ok(&daemon_, "/v1/displacement", body, NULL);
    const json_t *c = json_object_get(j, "costs");
    assert_true(json_is_object(c));
    /* the same computation in-process */
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_circle(&g, 1, (double[2]){0, 0}, 0.78539816339744831, GD_DIR_CCW, &e),
                     GD_OK);
    double law[5][2];
    gd_costs_t ref;
    assert_int_equal(gd_costs_of_gait(m, NULL, &g, NULL, NULL, 2.5, 5, law, NULL, &ref, &e), GD_OK);
    gd_gait_free(&g);
    assert_true(num(json_object_get(c, "metric_length")) == ref.metric_length);
    assert_true(num(json_object_get(c, "coordinate_length")) == ref.coordinate_length);
    assert_true(num(json_object_get(c, "efficiency")) == ref.efficiency);
    double x = num(json_object_get(json_object_get(j, "exact"), "x"));
    assert_true(num(json_object_get(c, "efficiency")) == fabs(x) / ref.metric_length);
    assert_null(json_object_get(c, strcmp(least_name, "kinetic_action") == 0 ? "energy_per_cycle"
                                                                            : "kinetic_action"));
    const json_t *l = json_object_get(c, least_name);
    assert_true(json_is_object(l));
    assert_true(num(json_object_get(l, "period")) == 2.5);
    assert_true(num(json_object_get(l, "value")) == ref.least);
    assert_true(fabs(ref.least - factor * ref.metric_length * ref.metric_length / 2.5) <=
                1e-15 * ref.least);
    const json_t *tl = json_object_get(l, "time_law");
    assert_int_equal(json_array_size(tl), 5);   /* = samples */
    for (size_t i = 0; i < 5; i++) {
        const json_t *row = json_array_get(tl, i);
        assert_true(num(json_array_get(row, 0)) == law[i][0]);
        assert_true(num(json_array_get(row, 1)) == law[i][1]);
    }
    json_decref(j);
}

static void test_displacement_costs_both_models(void **state)
{
    (void)state;
    check_costs("purcell", &purcell, "energy_per_cycle", 1.0);
    check_costs("perfect_fluid_eta_1_3", &fluid_1_3, "kinetic_action", 0.5);
}

static void test_displacement_costs_defaults(void **state)
{
    (void)state;
    /* period 1 by default, 65 time-law points without samples; costs need
     * the exact displacement but do not add it to the answer */
    json_t *j = td_post_ok(&daemon_, "/v1/displacement",
                           "{\"model\": {\"preset\": \"purcell\"}, \"methods\": [\"bvi\"], "
                           "\"costs\": true, \"gait\": {\"type\": \"polyline\", \"points\": "
                           "[[0, 0], [1, 0], [1, 1], [0, 1]]}}", NULL);
    const json_t *l = json_object_get(json_object_get(j, "costs"), "energy_per_cycle");
    assert_true(num(json_object_get(l, "period")) == 1);
    assert_int_equal(json_array_size(json_object_get(l, "time_law")), GD_COSTS_TIME_LAW_POINTS);
    assert_null(json_object_get(j, "exact"));
    assert_non_null(json_object_get(j, "bvi"));
    /* the unit square: coordinate length 4 */
    assert_true(fabs(num(json_object_get(json_object_get(j, "costs"), "coordinate_length")) - 4) <
                1e-13);
    json_decref(j);
}

static void test_bad_members(void **state)
{
    (void)state;
#define GAIT "\"gait\": {\"type\": \"circle\", \"amplitude\": 1}"
    expect_problem("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, " GAIT
                   ", \"costs\": true, \"period\": 0}", "/period");
    expect_problem("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, " GAIT
                   ", \"costs\": true, \"period\": -1}", "/period");
    expect_problem("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, " GAIT
                   ", \"costs\": true, \"period\": \"1\"}", "/period");
    expect_problem("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, " GAIT
                   ", \"costs\": true, \"period\": [1]}", "/period");
    expect_problem("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, " GAIT
                   ", \"costs\": true, \"period\": 1e300}", "/period");
    expect_problem("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, " GAIT
                   ", \"period\": 2}", "/period");
    expect_problem("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, " GAIT
                   ", \"costs\": false, \"period\": 2}", "/period");
    expect_problem("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, " GAIT
                   ", \"costs\": \"yes\"}", "/costs");
    expect_problem("/v1/displacement", "{\"model\": {\"preset\": \"purcell\"}, " GAIT
                   ", \"costs\": 1}", "/costs");
    expect_problem("/v1/connection", "{\"model\": {\"preset\": \"purcell\"}, "
                   "\"shapes\": [[0, 0]], \"metric\": \"true\"}", "/metric");
    expect_problem("/v1/connection", "{\"model\": {\"preset\": \"purcell\"}, "
                   "\"shapes\": [[0, 0]], \"metric\": null, \"metrics\": true}", "/metrics");
#undef GAIT
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_connection_metric_exact_doubles),
        cmocka_unit_test(test_connection_metric_every_frame),
        cmocka_unit_test(test_connection_text_path_with_metric),
        cmocka_unit_test(test_defaults_keep_the_cache_key),
        cmocka_unit_test(test_displacement_costs_both_models),
        cmocka_unit_test(test_displacement_costs_defaults),
        cmocka_unit_test(test_bad_members),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
