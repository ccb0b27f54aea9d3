/* test_api_connection: GET /v1/models and POST /v1/connection through the
 * real daemon (tests/support/daemon.h).
 *
 * Good answers are checked against numbers derived by hand (Purcell at the
 * straight shape: A_x = 0, A_y = -1/6, A_theta = +-7/27 for unit links, see
 * test_connection.c) and against the core library called directly (the HTTP
 * path must carry core's doubles exactly: 17 significant digits round-trip).
 * Every bad input is a 422 (or 400 for malformed JSON) naming the field. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "connection.h"
#include "connection_text.h"
#include "encode.h"
#include "validate.h"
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

static json_t *post_ok(const char *body, td_response_t *r)
{
    return td_post_ok(&daemon_, "/v1/connection", body, r);
}

static void expect_problem(const char *body, long status, const char *field)
{
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, "/v1/connection", body, &r), 0);
    json_t *j = td_assert_problem(&r, status, field);
    json_decref(j);
    td_response_free(&r);
}

static double num(const json_t *a, size_t s, size_t row, size_t col)
{
    const json_t *v = json_array_get(json_array_get(json_array_get(a, s), row), col);
    assert_true(json_is_number(v));
    return json_number_value(v);
}

static void test_models_listing(void **state)
{
    (void)state;
    td_response_t r;
    assert_int_equal(td_get(&daemon_, "/v1/models", &r), 0);
    assert_int_equal(r.status, 200);
    json_t *j = td_json(&r);
    assert_non_null(j);
    json_t *models = json_object_get(j, "models");
    assert_int_equal(json_array_size(models), 2);
    assert_string_equal(json_string_value(json_object_get(json_array_get(models, 0), "type")),
                        "purcell");
    assert_string_equal(json_string_value(json_object_get(json_array_get(models, 1), "type")),
                        "perfect_fluid");
    /* every parameter carries a unit, a default, a range and a description */
    for (size_t m = 0; m < 2; m++) {
        json_t *params = json_object_get(json_array_get(models, m), "parameters");
        assert_true(json_array_size(params) >= 3);
        for (size_t i = 0; i < json_array_size(params); i++) {
            json_t *p = json_array_get(params, i);
            assert_true(json_is_string(json_object_get(p, "name")));
            assert_true(json_is_string(json_object_get(p, "unit")));
            assert_non_null(json_object_get(p, "default"));
            assert_true(json_is_number(json_object_get(json_object_get(p, "range"), "min")));
            assert_true(json_is_number(json_object_get(json_object_get(p, "range"), "max")));
            assert_true(json_is_string(json_object_get(p, "description")));
        }
    }
    /* the presets the README documents, with eta = l_outer / l_middle */
    json_t *presets = json_object_get(j, "presets");
    assert_int_equal(json_array_size(presets), 3);
    const char *names[3] = {"purcell", "perfect_fluid_eta_1_3", "perfect_fluid_eta_1_2"};
    const double outer[3] = {1, 1.0 / 3, 0.5};
    for (size_t i = 0; i < 3; i++) {
        json_t *p = json_array_get(presets, i);
        assert_string_equal(json_string_value(json_object_get(p, "preset")), names[i]);
        json_t *links = json_object_get(p, "links");
        assert_true(json_number_value(json_array_get(links, 0)) == outer[i]);
        assert_true(json_number_value(json_array_get(links, 1)) == 1);
        assert_true(json_number_value(json_array_get(links, 2)) == outer[i]);
        assert_true(json_number_value(json_object_get(p, "eta")) == outer[i]);
        if (i == 0)
            assert_true(json_number_value(json_object_get(p, "drag_ratio")) == 2);
        else
            assert_true(json_number_value(json_object_get(p, "aspect_ratio")) == 0.2);
    }
    json_t *conv = json_object_get(j, "conventions");
    assert_non_null(strstr(json_string_value(json_object_get(conv, "eta")), "l_outer / l_middle"));
    assert_non_null(strstr(json_string_value(json_object_get(conv, "joint_angles")),
                           "phi1 = theta_middle - theta_rear"));
    assert_true(json_is_string(json_object_get(j, "version")));
    json_decref(j);
    td_response_free(&r);
}

static void test_straight_purcell(void **state)
{
    (void)state;
    td_response_t r;
    json_t *j = post_ok("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0]]}", &r);
    json_t *a = json_object_get(j, "A");
    assert_int_equal(json_array_size(a), 1);
    assert_true(fabs(num(a, 0, 0, 0)) < 1e-15 && fabs(num(a, 0, 0, 1)) < 1e-15);
    assert_true(fabs(num(a, 0, 1, 0) + 1.0 / 6) < 1e-15);
    assert_true(fabs(num(a, 0, 1, 1) + 1.0 / 6) < 1e-15);
    assert_true(fabs(num(a, 0, 2, 0) - 7.0 / 27) < 1e-15);
    assert_true(fabs(num(a, 0, 2, 1) + 7.0 / 27) < 1e-15);
    json_t *model = json_object_get(j, "model");
    assert_string_equal(json_string_value(json_object_get(model, "type")), "purcell");
    assert_string_equal(json_string_value(json_object_get(model, "preset")), "purcell");
    assert_true(json_number_value(json_object_get(model, "drag_ratio")) == 2);
    assert_true(json_number_value(json_object_get(model, "drag_coefficient")) == 1);
    assert_string_equal(json_string_value(json_object_get(j, "frame")), "middle");
    assert_true(json_is_string(json_object_get(j, "version")));
    assert_true(json_is_object(json_object_get(j, "tolerances")));
    assert_null(json_object_get(j, "dA_dphi1"));
    json_decref(j);
    td_response_free(&r);
}

/* The HTTP answer carries exactly core's numbers, for every shape in order,
 * for both models and both closed-form frames, with derivatives. */
static void test_matches_core(void **state)
{
    (void)state;
    const char *models_json[2] = {
        "{\"type\": \"purcell\", \"links\": [0.6, 1.3, 0.9], \"drag_ratio\": 1.4}",
        "{\"preset\": \"perfect_fluid_eta_1_3\"}"};
    gd_model_t models[2] = {
        {.desc = &gd_model_purcell, .links = {0.6, 1.3, 0.9}, .params = {1, 1.4}},
        {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3}, .params = {0.2, 1, 1}}};
    const char *frames[2] = {"middle", "com_mean"};
    const double shapes[4][2] = {{0.3, -0.2}, {-1.7, 2.1}, {0, 0}, {2.9, 0.4}};
    for (int m = 0; m < 2; m++)
        for (int f = 0; f < 2; f++) {
            char body[512];
            snprintf(body, sizeof body,
                     "{\"model\": %s, \"frame\": \"%s\", \"derivatives\": true, \"shapes\": "
                     "[[0.3, -0.2], [-1.7, 2.1], [0, 0], [2.9, 0.4]]}",
                     models_json[m], frames[f]);
            td_response_t r;
            json_t *j = post_ok(body, &r);
            assert_string_equal(json_string_value(json_object_get(j, "frame")), frames[f]);
            gd_frame_t frame = {.kind = f ? GD_FRAME_COM_MEAN : GD_FRAME_MIDDLE};
            const char *keys[3] = {"A", "dA_dphi1", "dA_dphi2"};
            for (int s = 0; s < 4; s++) {
                gd_conn_t c;
                gd_error_t e;
                gd_error_init(&e);
                assert_int_equal(gd_connection_eval(&models[m], &frame, shapes[s], 1, &c, &e), GD_OK);
                for (int d = 0; d < 3; d++) {
                    json_t *a = json_object_get(j, keys[d]);
                    assert_int_equal(json_array_size(a), 4);
                    for (int row = 0; row < 3; row++)
                        for (int col = 0; col < 2; col++)
                            assert_true(num(a, (size_t)s, (size_t)row, (size_t)col) ==
                                        c.A[d][row][col]);
                }
            }
            json_decref(j);
            td_response_free(&r);
        }
}

/* A preset is a starting point; explicit members override it. */
static void test_preset_with_override(void **state)
{
    (void)state;
    td_response_t r;
    json_t *j = post_ok("{\"model\": {\"preset\": \"perfect_fluid_eta_1_2\", \"aspect_ratio\": 0.1, "
                        "\"body_density\": 3}, \"shapes\": [[0.5, 0.5]]}", &r);
    json_t *model = json_object_get(j, "model");
    assert_string_equal(json_string_value(json_object_get(model, "preset")), "perfect_fluid_eta_1_2");
    assert_true(json_number_value(json_object_get(model, "aspect_ratio")) == 0.1);
    assert_true(json_number_value(json_object_get(model, "body_density")) == 3);
    assert_true(json_number_value(json_object_get(model, "fluid_density")) == 1);
    assert_true(json_number_value(json_array_get(json_object_get(model, "links"), 0)) == 0.5);
    json_decref(j);
    td_response_free(&r);
}

/* The second identical request is a cache hit with the same bytes; 1 and 1.0
 * are the same number, so they share the cache entry. */
static void test_cache(void **state)
{
    (void)state;
    td_response_t a, b, c;
    const char *q1 = "{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[1, 0.25], [0.5, -2]]}";
    const char *q2 = "{\"shapes\": [[1.0, 0.25], [0.5, -2.0]], \"model\": {\"preset\": \"purcell\"}, "
                     "\"derivatives\": false, \"frame\": \"middle\"}";
    json_decref(post_ok(q1, &a));
    json_decref(post_ok(q1, &b));
    json_decref(post_ok(q2, &c));
    assert_string_equal(td_header(&b, "X-Cache"), "HIT");
    assert_string_equal(td_header(&c, "X-Cache"), "HIT");
    assert_int_equal(a.body_len, b.body_len);
    assert_memory_equal(a.body, b.body, a.body_len);
    assert_memory_equal(a.body, c.body, a.body_len);
    td_response_free(&a);
    td_response_free(&b);
    td_response_free(&c);
}

/* The 422's detail for an unknown member says what was probably meant:
 * a name people send for a member, a near spelling, a parameter of the
 * other model type, else the members allowed there. */
static void expect_suggestion(const char *path, const char *body, const char *field,
                              const char *detail)
{
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, path, body, &r), 0);
    json_t *p = td_assert_problem(&r, 422, field);
    const char *d = json_string_value(json_object_get(p, "detail"));
    if (!d || !strstr(d, detail))
        fprintf(stderr, "detail \"%s\" lacks \"%s\"\n", d ? d : "(none)", detail);
    assert_non_null(d);
    assert_non_null(strstr(d, detail));
    assert_string_equal(json_string_value(json_object_get(p, "type")), "urn:gaitd:problem:unknown_member");
    json_decref(p);
    td_response_free(&r);
}

static void test_unknown_member_suggestions(void **state)
{
    (void)state;
    expect_suggestion("/v1/displacement",
                      "{\"model\": {\"preset\": \"purcell\"}, \"gait\": {\"type\": \"circle\", \"radius\": 1}}",
                      "/gait/radius", "did you mean amplitude?");
    expect_suggestion("/v1/connection",
                      "{\"model\": {\"preset\": \"purcell\", \"aspect_ratio\": 0.2}, \"shapes\": [[0, 0]]}",
                      "/model/aspect_ratio", "aspect_ratio belongs to perfect_fluid");
    expect_suggestion("/v1/connection",
                      "{\"model\": {\"type\": \"perfect_fluid\", \"drag_ratio\": 2}, \"shapes\": [[0, 0]]}",
                      "/model/drag_ratio", "drag_ratio belongs to purcell");
    expect_suggestion("/v1/connection",
                      "{\"model\": {\"preset\": \"purcell\", \"dragratio\": 2}, \"shapes\": [[0, 0]]}",
                      "/model/dragratio", "did you mean drag_ratio?");
    expect_suggestion("/v1/connection", "{\"model\": {\"preset\": \"purcell\"}, \"shape\": [[0, 0]]}",
                      "/shape", "did you mean shapes?");
    expect_suggestion("/v1/sweep",
                      "{\"model\": {\"preset\": \"purcell\"}, \"family\": \"circle\", "
                      "\"amplitudes\": {\"start\": 0.1, \"to\": 1, \"count\": 3}}",
                      "/amplitudes/start", "did you mean from?");
    expect_suggestion("/v1/height-functions",
                      "{\"model\": {\"preset\": \"purcell\"}, \"grid\": {\"phi1\": {\"cnt\": 3}}}",
                      "/grid/phi1/cnt", "did you mean count?");
    /* nothing near: the members allowed there */
    expect_suggestion("/v1/connection", "{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0]], \"zzz\": 1}",
                      "/zzz", "the members here are model, frame, frame_options, shapes, derivatives, metric");
    /* a synonym is offered only where its target is a member: a square has
     * no amplitude */
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, "/v1/displacement",
                                  "{\"model\": {\"preset\": \"purcell\"}, \"gait\": {\"type\": \"square\", \"radius\": 1}}",
                                  &r), 0);
    json_t *p = td_assert_problem(&r, 422, "/gait/radius");
    assert_null(strstr(json_string_value(json_object_get(p, "detail")), "amplitude"));
    json_decref(p);
    td_response_free(&r);
}

static void test_bad_models(void **state)
{
    (void)state;
    expect_problem("{\"shapes\": [[0, 0]]}", 422, "/model");
    expect_problem("{\"model\": [], \"shapes\": [[0, 0]]}", 422, "/model");
    expect_problem("{\"model\": {}, \"shapes\": [[0, 0]]}", 422, "/model/type");
    expect_problem("{\"model\": {\"type\": \"stokes\"}, \"shapes\": [[0, 0]]}", 422, "/model/type");
    expect_problem("{\"model\": {\"preset\": \"purcel\"}, \"shapes\": [[0, 0]]}", 422, "/model/preset");
    expect_problem("{\"model\": {\"preset\": 3}, \"shapes\": [[0, 0]]}", 422, "/model/preset");
    expect_problem("{\"model\": {\"preset\": \"purcell\", \"type\": \"perfect_fluid\"}, \"shapes\": [[0, 0]]}",
                   422, "/model/type");
    expect_problem("{\"model\": {\"preset\": \"purcell\", \"dragratio\": 2}, \"shapes\": [[0, 0]]}",
                   422, "/model/dragratio");
    /* a parameter of the other model is unknown for this one */
    expect_problem("{\"model\": {\"type\": \"purcell\", \"aspect_ratio\": 0.2}, \"shapes\": [[0, 0]]}",
                   422, "/model/aspect_ratio");
    expect_problem("{\"model\": {\"type\": \"purcell\", \"links\": [1, -1, 1]}, \"shapes\": [[0, 0]]}",
                   422, "/model/links/1");
    expect_problem("{\"model\": {\"type\": \"purcell\", \"links\": [1, 0, 1]}, \"shapes\": [[0, 0]]}",
                   422, "/model/links/1");
    expect_problem("{\"model\": {\"type\": \"purcell\", \"links\": [1, 1, 1e308]}, \"shapes\": [[0, 0]]}",
                   422, "/model/links/2");
    expect_problem("{\"model\": {\"type\": \"purcell\", \"links\": [\"1\", 1, 1]}, \"shapes\": [[0, 0]]}",
                   422, "/model/links/0");
    expect_problem("{\"model\": {\"type\": \"purcell\", \"links\": [1, 1]}, \"shapes\": [[0, 0]]}",
                   422, "/model/links");
    expect_problem("{\"model\": {\"type\": \"purcell\", \"links\": [1, 1, 2000]}, \"shapes\": [[0, 0]]}",
                   422, "/model/links");
    expect_problem("{\"model\": {\"type\": \"purcell\", \"drag_ratio\": 0}, \"shapes\": [[0, 0]]}",
                   422, "/model/drag_ratio");
    expect_problem("{\"model\": {\"type\": \"purcell\", \"drag_coefficient\": -1}, \"shapes\": [[0, 0]]}",
                   422, "/model/drag_coefficient");
    expect_problem("{\"model\": {\"type\": \"perfect_fluid\", \"aspect_ratio\": 1.5}, \"shapes\": [[0, 0]]}",
                   422, "/model/aspect_ratio");
    expect_problem("{\"model\": {\"type\": \"perfect_fluid\", \"fluid_density\": -2}, \"shapes\": [[0, 0]]}",
                   422, "/model/fluid_density");
    expect_problem("{\"model\": {\"type\": \"perfect_fluid\", \"body_density\": 0}, \"shapes\": [[0, 0]]}",
                   422, "/model/body_density");
    /* JSON has no NaN or Infinity; 1e999 overflows a double, and the body is
     * rejected as malformed JSON before any endpoint sees it */
    expect_problem("{\"model\": {\"type\": \"purcell\", \"drag_ratio\": 1e999}, \"shapes\": [[0, 0]]}",
                   400, NULL);
    expect_problem("{\"model\": {\"type\": \"purcell\", \"drag_ratio\": NaN}, \"shapes\": [[0, 0]]}",
                   400, NULL);
}

static void test_bad_requests(void **state)
{
    (void)state;
    expect_problem("{\"model\": {\"preset\": \"purcell\"}}", 422, "/shapes");
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": {}}", 422, "/shapes");
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": []}", 422, "/shapes");
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [0, 0]}", 422, "/shapes/0");
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0], [1]]}", 422, "/shapes/1");
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0], [1, 2, 3]]}", 422,
                   "/shapes/1");
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0], [0, 0], [0, 0], [0, \"x\"]]}",
                   422, "/shapes/3/1");
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0], [null, 0]]}", 422,
                   "/shapes/1/0");
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0], [0, 1e999]]}", 400, NULL);
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0]], \"frame\": \"head\"}",
                   422, "/frame");
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0]], \"frame\": \"middle\", "
                   "\"frame_options\": {\"grid\": 9}}", 422, "/frame_options");
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0]], \"derivatives\": 1}",
                   422, "/derivatives");
    expect_problem("{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0]], \"shape\": [[0, 0]]}",
                   422, "/shape");
    expect_problem("[1, 2]", 422, NULL);
}

/* The documented limit: 100,000 shapes pass, 100,001 are a 422 on /shapes. */
static void test_shape_limit(void **state)
{
    (void)state;
    for (int extra = 0; extra < 2; extra++) {
        size_t n = 100000 + (size_t)extra;
        size_t cap = 64 + n * 6;
        char *body = malloc(cap);
        assert_non_null(body);
        size_t len = (size_t)snprintf(body, cap, "{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [");
        for (size_t i = 0; i < n; i++)
            len += (size_t)snprintf(body + len, cap - len, "%s[0,0]", i ? "," : "");
        snprintf(body + len, cap - len, "]}");
        if (extra) {
            expect_problem(body, 422, "/shapes");
        } else {
            td_response_t r;
            json_t *j = post_ok(body, &r);
            assert_int_equal(json_array_size(json_object_get(j, "A")), n);
            json_decref(j);
            td_response_free(&r);
        }
        free(body);
    }
}

/* run_text and run (the json_t path the server uses) answer the same JSON. */
static void test_text_path_equals_json_path(void **state)
{
    (void)state;
    const char *bodies[] = {
        "{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0, 0], [0.3, -2.2], [1e-9, 3]]}",
        "{\"model\": {\"preset\": \"perfect_fluid_eta_1_3\"}, \"frame\": \"com_mean\", "
        "\"derivatives\": true, \"shapes\": [[0.1, 0.2], [-1.5, 0.7]]}",
        "{\"model\": {\"type\": \"purcell\", \"links\": [1e5, 2e5, 3e4]}, \"derivatives\": true, "
        "\"shapes\": [[0.5, 0.5], [2, -2]]}",
        /* tiny lengths: translational entries near 1e-7 .. 1e-12, the longest texts */
        "{\"model\": {\"type\": \"perfect_fluid\", \"links\": [1e-6, 2e-6, 1.5e-6]}, "
        "\"derivatives\": true, \"shapes\": [[1e-5, 0.3], [2.9, -1e-7]]}"};
    for (size_t b = 0; b < sizeof bodies / sizeof bodies[0]; b++) {
        json_error_t je;
        json_t *body = json_loads(bodies[b], 0, &je);
        assert_non_null(body);
        json_t *canon = NULL;
        api_error_t e;
        api_error_init(&e);
        void *req = api_connection_endpoint.parse(body, &canon, &e);
        assert_non_null(req);
        api_ctx_t ctx = {0};
        json_t *a = api_connection_endpoint.run(req, &ctx, &e);
        assert_non_null(a);
        size_t len = 0;
        char *text = api_connection_run_text(req, &ctx, &len, &e);
        assert_non_null(text);
        assert_int_equal(len, strlen(text));
        json_t *t = json_loads(text, 0, &je);
        if (!t)
            fail_msg("run_text gave invalid JSON: %s", je.text);
        assert_true(json_equal(a, t));
        json_decref(t);
        free(text);
        json_decref(a);
        json_decref(canon);
        json_decref(body);
        api_connection_endpoint.free_req(req);
    }
}

/* GET /v1/models is the real validation data: for every numeric parameter of
 * every type, its listed min and max are accepted and a value just outside
 * is a 422 naming that parameter. */
static void test_listed_ranges_are_enforced(void **state)
{
    (void)state;
    td_response_t r;
    assert_int_equal(td_get(&daemon_, "/v1/models", &r), 0);
    json_t *j = td_json(&r);
    assert_non_null(j);
    json_t *models = json_object_get(j, "models");
    int checked = 0;
    for (size_t m = 0; m < json_array_size(models); m++) {
        const char *type = json_string_value(json_object_get(json_array_get(models, m), "type"));
        json_t *params = json_object_get(json_array_get(models, m), "parameters");
        for (size_t i = 0; i < json_array_size(params); i++) {
            json_t *p = json_array_get(params, i);
            const char *name = json_string_value(json_object_get(p, "name"));
            double lo = json_number_value(json_object_get(json_object_get(p, "range"), "min"));
            double hi = json_number_value(json_object_get(json_object_get(p, "range"), "max"));
            double vals[4] = {lo, hi, lo > 0 ? lo * 0.99 : -1e-3, hi * 1.01};
            for (int v = 0; v < 4; v++) {
                char body[512], field[64];
                if (strcmp(name, "links") == 0)
                    snprintf(body, sizeof body,
                             "{\"model\": {\"type\": \"%s\", \"links\": [%.17g, %.17g, %.17g]}, "
                             "\"shapes\": [[0.1, 0.2]]}", type, vals[v], vals[v], vals[v]);
                else
                    snprintf(body, sizeof body,
                             "{\"model\": {\"type\": \"%s\", \"%s\": %.17g}, \"shapes\": [[0.1, 0.2]]}",
                             type, name, vals[v]);
                snprintf(field, sizeof field, "/model/%s%s", name,
                         strcmp(name, "links") == 0 ? "/0" : "");
                if (v < 2) {
                    td_response_t ok;
                    json_decref(post_ok(body, &ok));
                    td_response_free(&ok);
                } else {
                    expect_problem(body, 422, field);
                }
                checked++;
            }
        }
    }
    assert_int_equal(checked, 4 * 7);
    json_decref(j);
    td_response_free(&r);
}

/* A computation that passes its deadline answers 504, not a partial 200. */
static void test_deadline(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--workers 1 --deadline-ms 2"), 0);
    size_t n = 100000, cap = 128 + n * 16;
    char *body = malloc(cap);
    assert_non_null(body);
    size_t len = (size_t)snprintf(body, cap, "{\"model\": {\"preset\": \"purcell\"}, \"frame\": "
                                  "\"com_mean\", \"derivatives\": true, \"shapes\": [");
    for (size_t i = 0; i < n; i++)
        len += (size_t)snprintf(body + len, cap - len, "%s[%zu.5,-1]", i ? "," : "", i % 3);
    snprintf(body + len, cap - len, "]}");
    td_response_t r;
    assert_int_equal(td_post_json(&d, "/v1/connection", body, &r), 0);
    json_decref(td_assert_problem(&r, 504, NULL));
    td_response_free(&r);
    free(body);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* The grid-based frame plugs into the same endpoint: its options are echoed,
 * its accuracy is not claimed to be exact, and a shape outside its region is
 * a 422 naming the region. */
static void test_minimum_perturbation_frame(void **state)
{
    (void)state;
    td_response_t r;
    json_t *j = post_ok("{\"model\": {\"preset\": \"purcell\"}, \"frame\": \"minimum_perturbation\", "
                        "\"derivatives\": true, \"shapes\": [[0.1, 0.2], [1, -1]]}", &r);
    assert_string_equal(json_string_value(json_object_get(j, "frame")), "minimum_perturbation");
    assert_true(json_is_object(json_object_get(j, "frame_options")));
    assert_int_equal(json_array_size(json_object_get(j, "dA_dphi2")), 2);
    const char *method =
        json_string_value(json_object_get(json_object_get(j, "tolerances"), "method"));
    assert_non_null(strstr(method, "grid"));
    json_decref(j);
    td_response_free(&r);
    assert_int_equal(td_post_json(&daemon_, "/v1/connection",
                                  "{\"model\": {\"preset\": \"purcell\"}, \"frame\": "
                                  "\"minimum_perturbation\", \"shapes\": [[0, 0], [3, 3]]}", &r), 0);
    j = td_assert_problem(&r, 422, NULL);
    assert_true(strncmp(json_string_value(json_object_get(j, "field")), "/frame_options", 14) == 0);
    json_decref(j);
    td_response_free(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_models_listing),
        cmocka_unit_test(test_straight_purcell),
        cmocka_unit_test(test_matches_core),
        cmocka_unit_test(test_preset_with_override),
        cmocka_unit_test(test_cache),
        cmocka_unit_test(test_bad_models),
        cmocka_unit_test(test_unknown_member_suggestions),
        cmocka_unit_test(test_bad_requests),
        cmocka_unit_test(test_shape_limit),
        cmocka_unit_test(test_text_path_equals_json_path),
        cmocka_unit_test(test_listed_ranges_are_enforced),
        cmocka_unit_test(test_deadline),
        cmocka_unit_test(test_minimum_perturbation_frame),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
