/* test_api_height: POST /v1/height-functions through the real daemon
 * (tests/support/daemon.h): answer shape, row-major layout, agreement with
 * core, the minimum-perturbation frame (and its reuse from the store), and
 * bad inputs naming their field. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "api.h"
#include "curvature.h"
#include "daemon.h"
#include "json_text.h"

static td_daemon_t daemon_;
/* the endpoint itself, for the in-process checks (api/registry.c lists it) */
extern const api_endpoint_t api_height_functions_endpoint;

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

static json_t *post_ok(const char *body)
{
    return td_post_ok(&daemon_, "/v1/height-functions", body, NULL);
}

/* height.x[j][i] is H_x at (phi1[i], phi2[j]): checked against core at an
 * off-diagonal node on a non-square grid, so a transposed layout fails. */
static void test_layout_and_values(void **state)
{
    (void)state;
    json_t *j = post_ok("{\"model\":{\"preset\":\"purcell\"},\"grid\":{\"phi1\":{\"from\":-1,\"to\":2,"
                        "\"count\":7},\"phi2\":{\"from\":-0.5,\"to\":1.5,\"count\":5}},"
                        "\"components\":[\"theta\",\"x\"],\"zero_level\":false}");
    assert_string_equal(json_string_value(json_object_get(j, "frame")), "middle");
    assert_non_null(json_object_get(j, "version"));
    assert_non_null(json_object_get(j, "tolerances"));
    assert_non_null(json_object_get(json_object_get(j, "model"), "drag_ratio"));
    json_t *p1 = json_object_get(j, "phi1"), *p2 = json_object_get(j, "phi2");
    assert_int_equal(json_array_size(p1), 7);
    assert_int_equal(json_array_size(p2), 5);
    json_t *h = json_object_get(j, "height");
    assert_null(json_object_get(h, "y"));
    assert_null(json_object_get(j, "zero_level"));
    json_t *hx = json_object_get(h, "x"), *ht = json_object_get(h, "theta");
    assert_int_equal(json_array_size(hx), 5);
    assert_int_equal(json_array_size(json_array_get(hx, 0)), 7);
    gd_model_t m = {.desc = &gd_model_purcell, .links = {1, 1, 1}, .params = {1, 2}};
    int i = 5, jj = 1;
    double phi[2] = {json_real_value(json_array_get(p1, i)), json_real_value(json_array_get(p2, jj))};
    assert_true(fabs(phi[0] - 1.5) < 1e-15 && fabs(phi[1]) < 1e-15);
    gd_curv_t cv;
    gd_error_t err;
    gd_error_init(&err);
    assert_int_equal(gd_curvature_eval(&m, NULL, phi, 0, &cv, &err), GD_OK);
    assert_true(fabs(json_real_value(json_array_get(json_array_get(hx, jj), i)) - cv.H[0]) < 1e-13);
    assert_true(fabs(json_real_value(json_array_get(json_array_get(ht, jj), i)) - cv.H[2]) < 1e-13);
    json_decref(j);
}

/* The smallest grid, 2 x 2 (one cell): its four nodes are the corners of
 * the box, so each value equals core's H at that corner (as on any grid,
 * see test_layout_and_values), and the zero levels are still traced. */
static void test_two_by_two(void **state)
{
    (void)state;
    json_t *j = post_ok("{\"model\":{\"preset\":\"purcell\"},\"grid\":{\"phi1\":{\"from\":-1,\"to\":2,"
                        "\"count\":2},\"phi2\":{\"from\":-0.5,\"to\":1.5,\"count\":2}}}");
    json_t *p1 = json_object_get(j, "phi1"), *p2 = json_object_get(j, "phi2");
    assert_int_equal(json_array_size(p1), 2);
    assert_int_equal(json_array_size(p2), 2);
    assert_non_null(json_object_get(j, "zero_level"));
    json_t *hy = json_object_get(json_object_get(j, "height"), "y");
    assert_int_equal(json_array_size(hy), 2);
    gd_model_t m = {.desc = &gd_model_purcell, .links = {1, 1, 1}, .params = {1, 2}};
    for (int jj = 0; jj < 2; jj++)
        for (int i = 0; i < 2; i++) {
            double phi[2] = {i ? 2 : -1, jj ? 1.5 : -0.5};
            assert_true(json_real_value(json_array_get(p1, i)) == phi[0]);
            assert_true(json_real_value(json_array_get(p2, jj)) == phi[1]);
            gd_curv_t cv;
            gd_error_t err;
            gd_error_init(&err);
            assert_int_equal(gd_curvature_eval(&m, NULL, phi, 0, &cv, &err), GD_OK);
            assert_true(fabs(json_real_value(json_array_get(json_array_get(hy, jj), i)) - cv.H[1]) < 1e-13);
        }
    json_decref(j);
}

/* Minimum-perturbation frame on the default region: the closed loop of
 * H_x around the origin with its integral (-0.313, test_height.c), the
 * frame_options echoed with defaults; the second request for another grid
 * reuses the stored field (same numbers at a shared node). */
static void test_minpert_zero_level(void **state)
{
    (void)state;
    json_t *j = post_ok("{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
                        "\"components\":[\"x\"]}");
    json_t *fo = json_object_get(j, "frame_options");
    assert_int_equal(json_integer_value(json_object_get(fo, "grid")), 41);
    assert_true(fabs(json_real_value(json_array_get(json_object_get(json_object_get(fo, "region"),
                                                                    "phi1"), 1)) - 2.5) < 1e-15);
    json_t *zx = json_object_get(json_object_get(j, "zero_level"), "x");
    json_t *curves = json_object_get(zx, "curves");
    int closed = 0;
    for (size_t k = 0; k < json_array_size(curves); k++) {
        json_t *c = json_array_get(curves, k);
        if (json_is_true(json_object_get(c, "closed"))) {
            closed++;
            double v = json_real_value(json_object_get(c, "integral"));
            assert_true(v < -0.25 && v > -0.35);
        } else {
            assert_true(json_is_null(json_object_get(c, "integral")));
        }
    }
    assert_int_equal(closed, 1);
    assert_int_equal(json_array_size(json_object_get(zx, "junctions")), 0);
    double a = json_real_value(json_array_get(json_array_get(json_object_get(json_object_get(j, "height"), "x"), 50), 50));
    json_decref(j);
    /* the field went into the store (one miss) ... */
    double hits0 = td_metric(&daemon_, "gaitd_blob_hits_total");
    assert_true(hits0 >= 0);
    assert_true(td_metric(&daemon_, "gaitd_blob_misses_total") >= 1);
    j = post_ok("{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
                "\"grid\":{\"phi1\":{\"from\":0,\"to\":1,\"count\":3},\"phi2\":{\"from\":0,\"to\":1,\"count\":3}},"
                "\"components\":[\"x\"]}");
    double b = json_real_value(json_array_get(json_array_get(json_object_get(json_object_get(j, "height"), "x"), 0), 0));
    assert_true(fabs(a - b) < 1e-15);
    /* ... and a different answer for the same model and frame reused it */
    assert_true(td_metric(&daemon_, "gaitd_blob_hits_total") >= hits0 + 1);
    json_decref(j);
}

/* Across endpoints (measured: integral -0.312684, cBVI x -0.312684, exact
 * x -0.310445): the closed zero-level loop of H_x, used as a linear
 * polyline gait in POST /v1/displacement (same frame), has a cBVI x equal to
 * the loop's integral (two independent area quadratures of the same DA over
 * the same polygon: Green potential + adaptive Gauss-Kronrod there, cell
 * rules here; the y and theta integrals vanish by symmetry so exp() changes
 * x only at second order), and the exact displacement along it is within the
 * minimum-perturbation cBVI error (~1%, test_minpert.c) of it. */
static void test_loop_as_gait(void **state)
{
    (void)state;
    json_t *j = post_ok("{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
                        "\"components\":[\"x\"]}");
    json_t *curves = json_object_get(json_object_get(json_object_get(j, "zero_level"), "x"), "curves");
    json_t *loop = NULL;
    for (size_t k = 0; k < json_array_size(curves); k++)
        if (json_is_true(json_object_get(json_array_get(curves, k), "closed")))
            loop = json_array_get(curves, k);
    assert_non_null(loop);
    double integral = json_real_value(json_object_get(loop, "integral"));
    json_t *req = json_pack("{s:{s:s},s:s,s:{s:s,s:O,s:s},s:[s,s]}", "model", "preset", "purcell",
                            "frame", "minimum_perturbation", "gait", "type", "polyline", "points",
                            json_object_get(loop, "points"), "interpolation", "linear", "methods",
                            "exact", "cbvi");
    char *body = json_dumps(req, JSON_COMPACT);
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, "/v1/displacement", body, &r), 0);
    assert_int_equal(r.status, 200);
    json_t *d = td_json(&r);
    double cb = json_real_value(json_object_get(json_object_get(d, "cbvi"), "x"));
    double ex = json_real_value(json_object_get(json_object_get(d, "exact"), "x"));
    print_message("loop integral %.6f, cbvi x %.6f, exact x %.6f\n", integral, cb, ex);
    assert_true(fabs(cb - integral) < 1e-4 * fabs(integral));
    assert_true(fabs(ex - integral) < 0.02 * fabs(integral));
    json_decref(d);
    td_response_free(&r);
    free(body);
    json_decref(req);
    json_decref(j);
}

static void expect_problem(const char *body, long status, const char *field)
{
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, "/v1/height-functions", body, &r), 0);
    json_t *p = td_assert_problem(&r, status, field);
    json_decref(p);
    td_response_free(&r);
}

static void test_bad_inputs(void **state)
{
    (void)state;
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"grid\":{\"phi1\":{\"from\":-1,\"to\":1,\"count\":1002}}}",
                   413, "/grid/phi1/count");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"grid\":{\"phi1\":{\"from\":-1,\"to\":1,\"count\":1}}}",
                   422, "/grid/phi1/count");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"grid\":{\"phi1\":{\"from\":1,\"to\":-1}}}",
                   422, "/grid/phi1/to");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"grid\":{\"phi1\":{\"from\":1,\"to\":2,\"cnt\":3}}}",
                   422, "/grid/phi1/cnt");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"components\":[\"x\",\"z\"]}", 422, "/components/1");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"components\":[\"x\",\"x\"]}", 422, "/components/1");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"components\":[]}", 422, "/components");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"zero_level\":1}", 422, "/zero_level");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"frame\":\"rear\"}", 422, "/frame");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"frame\":\"middle\",\"frame_options\":{\"grid\":21}}",
                   422, "/frame_options");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
                   "\"frame_options\":{\"grid\":4}}", 422, "/frame_options/grid");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
                   "\"frame_options\":{\"region\":{\"phi1\":[1,1]}}}", 422, "/frame_options/region/phi1");
    /* a region of 1e-100 rad once gave a 200 with derivatives ~1e87 (finite noise) */
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
                   "\"frame_options\":{\"region\":{\"phi2\":[0,1e-100]}}}", 422,
                   "/frame_options/region/phi2");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
                   "\"grid\":{\"phi1\":{\"from\":-3,\"to\":3}}}", 422, "/grid/phi1");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"grid\":{\"phi1\":{\"from\":-1,\"to\":1,\"count\":1001},"
                   "\"phi2\":{\"from\":-1,\"to\":1,\"count\":1001}}}", 413, "/grid");
    expect_problem("{\"grid\":{}}", 422, "/model");
    expect_problem("{\"model\":{\"preset\":\"purcell\"},\"extra\":1}", 422, "/extra");
}

/* The server answers from run_text (the grid written straight into the
 * text); it must be run()'s answer byte for byte, as api_json_dump writes it:
 * middle frame without zero level, a single component in com_mean, and the
 * minimum-perturbation frame with zero-level curves and junctions. */
static void test_text_path_equals_json_path(void **state)
{
    (void)state;
    const api_endpoint_t *ep = &api_height_functions_endpoint;
    assert_non_null(ep->run_text);
    const char *bodies[] = {
        "{\"model\": {\"preset\": \"purcell\"}, \"zero_level\": false,"
        " \"grid\": {\"phi1\": {\"from\": -2.5, \"to\": 2.5, \"count\": 31},"
        " \"phi2\": {\"from\": -1, \"to\": 2, \"count\": 17}}}",
        "{\"model\": {\"preset\": \"perfect_fluid_eta_1_3\"}, \"frame\": \"com_mean\","
        " \"components\": [\"theta\"], \"zero_level\": false,"
        " \"grid\": {\"phi1\": {\"from\": -3, \"to\": 3, \"count\": 9},"
        " \"phi2\": {\"from\": -3, \"to\": 3, \"count\": 12}}}",
        "{\"model\": {\"preset\": \"purcell\"}, \"frame\": \"minimum_perturbation\","
        " \"frame_options\": {\"grid\": 21},"
        " \"grid\": {\"phi1\": {\"from\": -2.5, \"to\": 2.5, \"count\": 41},"
        " \"phi2\": {\"from\": -2.5, \"to\": 2.5, \"count\": 41}}}"};
    for (size_t b = 0; b < sizeof bodies / sizeof bodies[0]; b++) {
        json_error_t je;
        json_t *body = json_loads(bodies[b], 0, &je);
        assert_non_null(body);
        json_t *canon = NULL;
        api_error_t e;
        api_error_init(&e);
        void *req = ep->parse(body, &canon, &e);
        if (!req)
            fail_msg("body %zu: %s %s", b, e.field, e.detail);
        api_ctx_t ctx = {0};
        json_t *a = ep->run(req, &ctx, &e);
        assert_non_null(a);
        size_t dlen = 0, tlen = 0;
        char *dump = api_json_dump(a, &dlen);
        char *text = ep->run_text(req, &ctx, &tlen, &e);
        assert_non_null(dump);
        assert_non_null(text);
        assert_int_equal(tlen, strlen(text));
        if (dlen != tlen || memcmp(dump, text, dlen) != 0)
            fail_msg("body %zu: run_text (%zu bytes) differs from run()'s dump (%zu bytes)", b,
                     tlen, dlen);
        free(text);
        free(dump);
        json_decref(a);
        json_decref(canon);
        json_decref(body);
        ep->free_req(req);
    }
}

/* The computation checks its budget while it encodes too: a cancellation
 * raised once the grid is done (its progress reaches 1 in phase "grid") stops
 * the encoding of a 1001 x 1001 answer, which answers cancelled (503) and
 * no text, instead of writing ~20 MB nobody will read. */
static void cancel_after_grid(void *user, double fraction, const char *phase)
{
    if (fraction >= 1.0 && strcmp(phase, "grid") == 0)
        atomic_store((atomic_int *)user, 1);
}

static void test_encoding_checks_the_budget(void **state)
{
    (void)state;
    const api_endpoint_t *ep = &api_height_functions_endpoint;
    json_error_t je;
    json_t *body = json_loads("{\"model\": {\"preset\": \"purcell\"}, \"components\": [\"x\"],"
                              " \"zero_level\": false,"
                              " \"grid\": {\"phi1\": {\"from\": -2, \"to\": 2, \"count\": 1001},"
                              " \"phi2\": {\"from\": -2, \"to\": 2, \"count\": 1001}}}", 0, &je);
    assert_non_null(body);
    json_t *canon = NULL;
    api_error_t e;
    api_error_init(&e);
    void *req = ep->parse(body, &canon, &e);
    assert_non_null(req);
    atomic_int cancel = 0;
    gd_budget_t budget = gd_budget_deadline(0);
    budget.cancel = &cancel;
    budget.progress = cancel_after_grid;
    budget.progress_user = &cancel;
    api_ctx_t ctx = {.budget = &budget};
    size_t len = 0;
    char *text = ep->run_text(req, &ctx, &len, &e);
    assert_null(text);
    assert_int_equal(atomic_load(&cancel), 1);
    assert_int_equal(e.status, 503);
    assert_non_null(strstr(e.detail, "encoding height functions"));
    json_decref(canon);
    json_decref(body);
    ep->free_req(req);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_layout_and_values),
        cmocka_unit_test(test_two_by_two),
        cmocka_unit_test(test_minpert_zero_level),
        cmocka_unit_test(test_loop_as_gait),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_text_path_equals_json_path),
        cmocka_unit_test(test_encoding_checks_the_budget),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
