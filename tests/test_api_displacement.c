/* test_api_displacement: POST /v1/displacement and POST /v1/sweep through the
 * real daemon (tests/support/daemon.h).
 *
 * Good answers are checked against the core library called in-process (the
 * HTTP path must carry core's doubles exactly) and against the sweep values
 * of the convergence study recorded in test_sweep.c; every gait type is
 * accepted; every bad input is a 422 (400 for malformed JSON) naming the
 * field; a computation past the deadline is a 504. */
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
#include "daemon.h"
#include "displacement.h"
#include "gait_json.h"
#include "json_text.h"

static td_daemon_t daemon_;
/* the endpoint itself, for the in-process checks (api/registry.c lists it) */
extern const api_endpoint_t api_displacement_endpoint;
static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};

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

static json_t *post_ok(const char *path, const char *body, td_response_t *r)
{
    return td_post_ok(&daemon_, path, body, r);
}

static void expect_problem(const char *path, const char *body, long status, const char *field)
{
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, path, body, &r), 0);
    if (r.status != status)
        fprintf(stderr, "body %s -> %ld %s\n", body, r.status, r.body);
    json_t *j = td_assert_problem(&r, status, field);
    json_decref(j);
    td_response_free(&r);
}

static double getnum(const json_t *o, const char *a, const char *b)
{
    const json_t *v = json_object_get(json_object_get(o, a), b);
    assert_true(json_is_number(v));
    double x = json_number_value(v);
    assert_true(isfinite(x));
    return x;
}

static void check_common(const json_t *j, const char *frame)
{
    assert_string_equal(json_string_value(json_object_get(j, "version")), "displacement-7");
    assert_string_equal(json_string_value(json_object_get(j, "frame")), frame);
    assert_true(json_is_object(json_object_get(j, "model")));
    assert_true(json_is_object(json_object_get(j, "gait")));
    assert_true(getnum(j, "tolerance", "rtol") == GD_DISP_RTOL_DEFAULT);
    assert_true(getnum(j, "tolerance", "atol") == GD_DISP_ATOL_DEFAULT);
}

#define PURCELL "\"model\": {\"preset\": \"purcell\"}"

static void test_every_gait_type(void **state)
{
    (void)state;
    static const char *const gaits[] = {
        "{\"type\": \"circle\", \"amplitude\": 0.8, \"center\": [0.1, 0.2], \"phase\": 0.3}",
        "{\"type\": \"circle\", \"amplitude\": 0.8, \"direction\": \"cw\"}",
        "{\"type\": \"ellipse\", \"radii\": [1.0, 0.4], \"rotation\": 0.5, \"center\": [0, 0.3]}",
        "{\"type\": \"square\", \"half_width\": 0.7, \"center\": [0.2, 0.0], \"direction\": \"ccw\"}",
        "{\"type\": \"fourier\", \"phi1\": {\"a0\": 0.1, \"cos\": [0.8]}, "
        "\"phi2\": {\"sin\": [0.8, 0.2]}}",
        "{\"type\": \"polyline\", \"points\": [[0.8, 0], [0, 0.8], [-0.8, 0], [0, -0.8]]}",
        "{\"type\": \"polyline\", \"points\": [[0.8, 0], [0, 0.8], [-0.8, 0], [0, -0.8], [0.8, 0]], "
        "\"interpolation\": \"spline\"}",
    };
    for (size_t i = 0; i < sizeof gaits / sizeof gaits[0]; i++) {
        char body[1024];
        snprintf(body, sizeof body, "{" PURCELL ", \"gait\": %s}", gaits[i]);
        td_response_t r;
        json_t *j = post_ok("/v1/displacement", body, &r);
        check_common(j, "middle");
        for (int m = 0; m < 3; m++) {
            const char *name = m == 0 ? "exact" : m == 1 ? "bvi" : "cbvi";
            getnum(j, name, "x");
            getnum(j, name, "y");
            getnum(j, name, "theta");
        }
        const json_t *err = json_object_get(j, "error");
        double ex = getnum(j, "exact", "x"), bx = getnum(j, "bvi", "x");
        assert_true(fabs(getnum(err, "bvi", "x") - (bx - ex)) < 1e-15);
        assert_true(fabs(ex) > 1e-3);
        json_decref(j);
        td_response_free(&r);
    }
}

static void test_matches_core(void **state)
{
    (void)state;
    td_response_t r;
    json_t *j = post_ok("/v1/displacement",
                        "{" PURCELL ", \"frame\": \"com_mean\", \"methods\": [\"exact\", \"cbvi\"],"
                        " \"gait\": {\"type\": \"circle\", \"amplitude\": 1, \"center\": [0.2, -0.1],"
                        " \"phase\": 0.7}, \"samples\": 5}", &r);
    check_common(j, "com_mean");
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {0.2, -0.1}, x[3], tw[3], cb[3];
    gd_frame_t com = {.kind = GD_FRAME_COM_MEAN, .name = "com_mean"};
    assert_int_equal(gd_gait_circle(&g, 1, c, 0.7, GD_DIR_CCW, &e), GD_OK);
    assert_int_equal(gd_displacement_exact(&purcell, &com, &g, NULL, NULL, x, NULL, NULL, 0, &e), GD_OK);
    assert_int_equal(gd_displacement_cbvi(&purcell, &com, &g, NULL, NULL, tw, cb, &e), GD_OK);
    assert_true(getnum(j, "exact", "x") == x[0] && getnum(j, "exact", "y") == x[1] &&
                getnum(j, "exact", "theta") == x[2]);
    assert_true(getnum(j, "cbvi", "x") == cb[0] && getnum(j, "cbvi", "y") == cb[1]);
    assert_null(json_object_get(j, "bvi"));
    const json_t *s = json_object_get(j, "samples");
    assert_int_equal(json_array_size(s), 5);
    const json_t *last = json_array_get(s, 4);
    assert_true(json_number_value(json_object_get(last, "s")) == 1.0);
    assert_true(fabs(json_number_value(json_object_get(last, "x")) - x[0]) < 1e-12);
    const json_t *first = json_array_get(s, 0);
    assert_true(json_number_value(json_object_get(first, "phi1")) == 0.2 + cos(0.7));
    gd_gait_free(&g);
    json_decref(j);
    td_response_free(&r);
}

/* cBVI of loops of any size (core/cbvi_fourier.c): circles of amplitude 20
 * and 60, a square and an ellipse of 60 answer 200 with core's doubles
 * (compared exactly with the in-process call); a loop wider than 2 pi where
 * only the direct quadrature applies (minimum perturbation over +-6 rad)
 * and a spline loop too long for the Fourier boundary sum are 422s naming
 * cBVI and the gait. */
static void test_cbvi_large_loops(void **state)
{
    (void)state;
    const double amps[2] = {20, 60};
    for (int k = 0; k < 2; k++) {
        char body[256];
        snprintf(body, sizeof body,
                 "{" PURCELL ", \"methods\": [\"cbvi\"], \"gait\": {\"type\": \"circle\","
                 " \"amplitude\": %g, \"phase\": 0.7853981633974483}}", amps[k]);
        td_response_t r;
        json_t *j = post_ok("/v1/displacement", body, &r);
        gd_gait_t g;
        gd_error_t e;
        gd_error_init(&e);
        double c[2] = {0, 0}, tw[3], cb[3];
        assert_int_equal(gd_gait_circle(&g, amps[k], c, M_PI / 4, GD_DIR_CCW, &e), GD_OK);
        assert_int_equal(gd_displacement_cbvi(&purcell, NULL, &g, NULL, NULL, tw, cb, &e), GD_OK);
        assert_true(getnum(j, "cbvi", "x") == cb[0] && getnum(j, "cbvi", "y") == cb[1] &&
                    getnum(j, "cbvi", "theta") == cb[2]);
        assert_true(getnum(j, "cbvi_twist", "x") == tw[0]);
        /* the mean of DA times the area dominates: x grows like a^2 */
        assert_true(fabs(tw[0]) > 0.02 * amps[k] * amps[k]);
        gd_gait_free(&g);
        json_decref(j);
        td_response_free(&r);
    }
    const char *bodies[2] = {
        "{" PURCELL ", \"frame\": \"com_mean\", \"methods\": [\"cbvi\"],"
        " \"gait\": {\"type\": \"square\", \"half_width\": 60, \"center\": [0.3, -0.2]}}",
        "{\"model\": {\"preset\": \"perfect_fluid_eta_1_3\"}, \"methods\": [\"bvi\", \"cbvi\"],"
        " \"gait\": {\"type\": \"ellipse\", \"radii\": [60, 30], \"rotation\": 0.3,"
        " \"direction\": \"cw\"}}"};
    for (int k = 0; k < 2; k++) {
        td_response_t r;
        json_t *j = post_ok("/v1/displacement", bodies[k], &r);
        double th = getnum(j, "cbvi_twist", "theta");
        getnum(j, "cbvi", "x");
        getnum(j, "cbvi", "y");
        /* Stokes: the theta of the area integral is the BVI's */
        if (k == 1)
            assert_true(fabs(th - getnum(j, "bvi", "theta")) < 1e-9 * (1 + fabs(th)));
        json_decref(j);
        td_response_free(&r);
    }
    const char *refused[2] = {
        "{" PURCELL ", \"frame\": \"minimum_perturbation\", \"frame_options\": {\"region\":"
        " {\"phi1\": [-6, 6], \"phi2\": [-6, 6]}}, \"methods\": [\"cbvi\"],"
        " \"gait\": {\"type\": \"circle\", \"amplitude\": 3.5}}",
        "{" PURCELL ", \"frame\": \"com_mean\", \"methods\": [\"cbvi\"], \"gait\":"
        " {\"type\": \"polyline\", \"interpolation\": \"spline\", \"points\": [[20, 0],"
        " [12, 16], [-5, 19], [-18, 8], [-18, -8], [-5, -19], [12, -16]]}}"};
    for (int k = 0; k < 2; k++) {
        td_response_t r;
        assert_int_equal(td_post_json(&daemon_, "/v1/displacement", refused[k], &r), 0);
        json_t *p = td_assert_problem(&r, 422, "/gait");
        const char *detail = json_string_value(json_object_get(p, "detail"));
        assert_non_null(detail);
        if (!strstr(detail, "cBVI"))
            fail_msg("detail \"%s\" does not name cBVI", detail);
        assert_non_null(strstr(json_string_value(json_object_get(p, "type")), "limit_exceeded"));
        json_decref(p);
        td_response_free(&r);
    }
}

static void test_cache_and_equivalent_inputs(void **state)
{
    (void)state;
    /* defaults spelled out, different key order and an integer-valued real:
     * the same canonical request, so the second is a cache hit */
    td_response_t a, b;
    json_t *ja = post_ok("/v1/displacement",
                         "{" PURCELL ", \"gait\": {\"type\": \"square\", \"half_width\": 1}}", &a);
    json_t *jb = post_ok("/v1/displacement",
                         "{\"gait\": {\"center\": [0, 0], \"half_width\": 1.0, \"type\": \"square\","
                         " \"direction\": \"ccw\"}, \"frame\": \"middle\", \"samples\": 0,"
                         " \"methods\": [\"cbvi\", \"bvi\", \"exact\"], " PURCELL "}", &b);
    const char *hit = td_header(&b, "X-Cache");
    assert_non_null(hit);
    assert_string_equal(hit, "HIT");
    assert_true(getnum(ja, "exact", "x") == getnum(jb, "exact", "x"));
    json_decref(ja);
    json_decref(jb);
    td_response_free(&a);
    td_response_free(&b);
}

static void test_bad_displacement_inputs(void **state)
{
    (void)state;
    const char *P = "/v1/displacement";
#define BODY(g) "{" PURCELL ", \"gait\": " g "}"
    expect_problem(P, "{" PURCELL "}", 422, "/gait");
    expect_problem(P, BODY("[1, 2]"), 422, "/gait");
    expect_problem(P, BODY("{\"type\": \"hexagon\"}"), 422, "/gait/type");
    expect_problem(P, BODY("{\"amplitude\": 1}"), 422, "/gait/type");
    expect_problem(P, BODY("{\"type\": \"circle\"}"), 422, "/gait/amplitude");
    expect_problem(P, BODY("{\"type\": \"circle\", \"amplitude\": 0}"), 422, "/gait/amplitude");
    expect_problem(P, BODY("{\"type\": \"circle\", \"amplitude\": -1}"), 422, "/gait/amplitude");
    expect_problem(P, BODY("{\"type\": \"circle\", \"amplitude\": \"1\"}"), 422, "/gait/amplitude");
    expect_problem(P, BODY("{\"type\": \"circle\", \"amplitude\": 1000}"), 422, "/gait/amplitude");
    expect_problem(P, BODY("{\"type\": \"circle\", \"amplitude\": 1e999}"), 400, NULL);
    expect_problem(P, BODY("{\"type\": \"circle\", \"amplitude\": 1, \"center\": [0]}"), 422, "/gait/center");
    expect_problem(P, BODY("{\"type\": \"circle\", \"amplitude\": 1, \"center\": [0, \"a\"]}"), 422, "/gait/center/1");
    expect_problem(P, BODY("{\"type\": \"circle\", \"amplitude\": 1, \"center\": [0, 500]}"), 422, "/gait/center/1");
    expect_problem(P, BODY("{\"type\": \"circle\", \"amplitude\": 1, \"direction\": \"up\"}"), 422, "/gait/direction");
    expect_problem(P, BODY("{\"type\": \"circle\", \"amplitude\": 1, \"radius\": 1}"), 422, "/gait/radius");
    expect_problem(P, BODY("{\"type\": \"ellipse\", \"radii\": [1, 0]}"), 422, "/gait/radii/1");
    expect_problem(P, BODY("{\"type\": \"ellipse\", \"radii\": [1]}"), 422, "/gait/radii");
    expect_problem(P, BODY("{\"type\": \"square\", \"half_width\": 0}"), 422, "/gait/half_width");
    expect_problem(P, BODY("{\"type\": \"square\", \"half_width\": 1, \"phase\": 1}"), 422, "/gait/phase");
    expect_problem(P, BODY("{\"type\": \"fourier\", \"phi1\": {\"a0\": 1}, \"phi2\": {}}"), 422, "/gait/phi1");
    expect_problem(P, BODY("{\"type\": \"fourier\", \"phi1\": {\"cos\": [1]}}"), 422, "/gait/phi2");
    expect_problem(P, BODY("{\"type\": \"fourier\", \"phi1\": {\"cos\": [\"x\"]}, \"phi2\": {}}"), 422, "/gait/phi1/cos/0");
    expect_problem(P, BODY("{\"type\": \"fourier\", \"phi1\": {\"cos\": [1], \"tan\": [1]}, \"phi2\": {}}"), 422, "/gait/phi1/tan");
    expect_problem(P, BODY("{\"type\": \"polyline\", \"points\": [[0, 0], [1, 1]]}"), 422, "/gait/points");
    expect_problem(P, BODY("{\"type\": \"polyline\", \"points\": [[0, 0], [1, 0], [1, 0], [0, 1]]}"), 422, "/gait/points/2");
    expect_problem(P, BODY("{\"type\": \"polyline\", \"points\": [[0, 0], [1, 0, 2], [0, 1]]}"), 422, "/gait/points/1");
    expect_problem(P, BODY("{\"type\": \"polyline\", \"points\": [[0, 0], [null, 0], [0, 1]]}"), 422, "/gait/points/1/0");
    expect_problem(P, BODY("{\"type\": \"polyline\", \"points\": [[0, 0], [1, 0], [0, 200]]}"), 422, "/gait/points/2/1");
    expect_problem(P, BODY("{\"type\": \"polyline\", \"points\": [[0, 0], [1, 0], [0, 1]], \"interpolation\": \"cubic\"}"), 422, "/gait/interpolation");
    expect_problem(P, BODY("{\"type\": \"polyline\", \"points\": [[0, 0], [1, 0], [0, 1]], \"direction\": \"cw\"}"), 422, "/gait/direction");
    /* too many points and harmonics */
    size_t cap = (size_t)(GD_GAIT_MAX_POINTS + 2) * 24 + 256;
    char *big = malloc(cap);
    assert_non_null(big);
    size_t n = (size_t)snprintf(big, cap, "{" PURCELL ", \"gait\": {\"type\": \"polyline\", \"points\": [");
    for (int i = 0; i < GD_GAIT_MAX_POINTS + 2; i++)
        n += (size_t)snprintf(big + n, cap - n, "%s[%.6f, %.6f]", i ? "," : "", cos(i * 1e-3), sin(i * 1e-3));
    snprintf(big + n, cap - n, "]}}");
    expect_problem(P, big, 422, "/gait/points");
    n = (size_t)snprintf(big, cap, "{" PURCELL ", \"gait\": {\"type\": \"fourier\", \"phi1\": {\"cos\": [1]}, \"phi2\": {\"sin\": [");
    for (int i = 0; i < GD_GAIT_MAX_HARMONICS + 1; i++)
        n += (size_t)snprintf(big + n, cap - n, "%s0.01", i ? "," : "");
    snprintf(big + n, cap - n, "]}}}");
    expect_problem(P, big, 422, "/gait/phi2/sin");
    free(big);
#define CIRCLE "\"gait\": {\"type\": \"circle\", \"amplitude\": 1}"
    expect_problem(P, "{" CIRCLE "}", 422, "/model");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"gaits\": 1}", 422, "/gaits");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"frame\": \"bogus\"}", 422, "/frame");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"methods\": []}", 422, "/methods");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"methods\": \"exact\"}", 422, "/methods");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"methods\": [\"exact\", \"magnus\"]}", 422, "/methods/1");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"tolerance\": {\"rtol\": 0}}", 422, "/tolerance/rtol");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"tolerance\": {\"rtol\": 0.5}}", 422, "/tolerance/rtol");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"tolerance\": {\"atol\": -1}}", 422, "/tolerance/atol");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"tolerance\": {\"eps\": 1e-9}}", 422, "/tolerance/eps");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"samples\": 1}", 422, "/samples");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"samples\": -3}", 422, "/samples");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"samples\": 20000}", 422, "/samples");
    expect_problem(P, "{" PURCELL ", " CIRCLE ", \"samples\": 2.5}", 422, "/samples");
#undef BODY
}

static void test_tolerance_floor_reported(void **state)
{
    (void)state;
    td_response_t r;
    json_t *j = post_ok("/v1/displacement",
                        "{" PURCELL ", " CIRCLE ", \"methods\": [\"exact\"],"
                        " \"tolerance\": {\"rtol\": 1e-20, \"atol\": 1e-9}}", &r);
    assert_true(getnum(j, "tolerance", "rtol") == GD_DISP_RTOL_FLOOR);
    assert_true(getnum(j, "tolerance", "atol") == 1e-9);
    json_decref(j);
    td_response_free(&r);
}

static void test_sweep(void **state)
{
    (void)state;
    td_response_t r;
    json_t *j = post_ok("/v1/sweep",
                        "{" PURCELL ", \"family\": \"circle\", \"methods\": [\"exact\", \"bvi\"],"
                        " \"amplitudes\": {\"from\": 0.1, \"to\": 5, \"count\": 30}}", &r);
    assert_string_equal(json_string_value(json_object_get(j, "version")), "sweep-5");
    assert_true(json_number_value(json_object_get(j, "phase")) == M_PI / 4);
    assert_int_equal(json_array_size(json_object_get(j, "amplitude")), 30);
    assert_int_equal(json_array_size(json_object_get(json_object_get(j, "exact"), "x")), 30);
    assert_int_equal(json_array_size(json_object_get(json_object_get(j, "bvi"), "theta")), 30);
    assert_null(json_object_get(j, "cbvi"));
    const json_t *ex = json_object_get(j, "extrema");
    assert_int_equal(json_array_size(ex), 2);
    const json_t *e0 = json_array_get(ex, 0), *e1 = json_array_get(ex, 1);
    assert_string_equal(json_string_value(json_object_get(e0, "kind")), "min");
    assert_string_equal(json_string_value(json_object_get(e1, "kind")), "max");
    /* test_sweep.c's convergence study */
    assert_true(fabs(json_number_value(json_object_get(e0, "amplitude")) - 1.6331625060) < 1e-8);
    assert_true(fabs(json_number_value(json_object_get(e0, "x")) + 0.2468561794) < 1e-9);
    assert_true(fabs(json_number_value(json_object_get(e1, "amplitude")) - 3.6474145726) < 1e-8);
    const json_t *z = json_object_get(j, "zero_crossings");
    assert_int_equal(json_array_size(z), 2);
    assert_true(fabs(json_number_value(json_array_get(z, 0)) - 2.4366640147) < 1e-8);
    json_decref(j);
    td_response_free(&r);
    j = post_ok("/v1/sweep", "{" PURCELL ", \"family\": \"square\", \"direction\": \"cw\","
                             " \"frame\": \"com_mean\", \"amplitudes\": {\"from\": 1, \"to\": 2, \"count\": 5}}", &r);
    assert_null(json_object_get(j, "phase"));
    assert_string_equal(json_string_value(json_object_get(j, "frame")), "com_mean");
    /* cw squares reverse the ccw minimum at 1.39 into a maximum */
    ex = json_object_get(j, "extrema");
    assert_int_equal(json_array_size(ex), 1);
    assert_string_equal(json_string_value(json_object_get(json_array_get(ex, 0), "kind")), "max");
    json_decref(j);
    td_response_free(&r);
}

static void test_gait_json_round_trip(void **state)
{
    (void)state;
    /* parse -> encode -> parse -> encode is a fixed point, and the encoding
     * fills every default (in-process, api/gait_json.c) */
    static const char *const gaits[] = {
        "{\"type\": \"circle\", \"amplitude\": 0.8}",
        "{\"type\": \"ellipse\", \"radii\": [1, 0.5], \"direction\": \"cw\"}",
        "{\"type\": \"square\", \"half_width\": 2, \"center\": [1, -1]}",
        "{\"type\": \"fourier\", \"phi1\": {\"cos\": [1, 0, 0]}, \"phi2\": {\"a0\": 1, \"sin\": [0.5]}}",
        "{\"type\": \"polyline\", \"points\": [[0, 0], [1, 0], [0, 1], [0, 0]], \"interpolation\": \"spline\"}",
    };
    for (size_t i = 0; i < sizeof gaits / sizeof gaits[0]; i++) {
        json_t *in = json_loads(gaits[i], 0, NULL);
        assert_non_null(in);
        gd_gait_t g1, g2;
        json_t *c1, *c2;
        api_error_t err;
        api_error_init(&err);
        assert_int_equal(api_gait_parse_value(in, "/gait", &g1, &c1, &err), 1);
        assert_int_equal(api_gait_parse_value(c1, "/gait", &g2, &c2, &err), 1);
        assert_true(json_equal(c1, c2));
        assert_non_null(json_object_get(c1, "type"));
        if (g1.kind == GD_GAIT_CIRCLE)
            assert_true(json_is_number(json_object_get(c1, "phase")) &&
                        json_is_array(json_object_get(c1, "center")));
        if (g1.kind == GD_GAIT_POLYLINE)      /* explicit closure dropped */
            assert_int_equal(json_array_size(json_object_get(c1, "points")), 3);
        if (g1.kind == GD_GAIT_FOURIER)       /* trailing zero harmonics dropped */
            assert_int_equal(json_array_size(json_object_get(json_object_get(c1, "phi1"), "cos")), 1);
        gd_gait_free(&g1);
        gd_gait_free(&g2);
        json_decref(c1);
        json_decref(c2);
        json_decref(in);
    }
}

/* One default per concept: a circle without "phase" is the same gait on
 * /v1/displacement and /v1/sweep (both start at pi/4, the diagonal), so x
 * agrees to the integration tolerance (rtol 1e-11 on |x| ~ 0.15; the sweep
 * integrates dx/da alongside, so its steps differ) and equals the explicit
 * phase pi/4 answer exactly; on the diagonal the centred circle's y and theta
 * vanish.  An ellipse with equal radii and no phase is the same circle. */
static void test_circle_default_phase_same_on_both_endpoints(void **state)
{
    (void)state;
    td_response_t r;
    json_t *d = post_ok("/v1/displacement", "{" PURCELL ", \"methods\": [\"exact\"],"
                        " \"gait\": {\"type\": \"circle\", \"amplitude\": 1}}", &r);
    td_response_free(&r);
    assert_true(json_number_value(json_object_get(json_object_get(d, "gait"), "phase")) == M_PI / 4);
    double xd = getnum(d, "exact", "x");
    assert_true(fabs(getnum(d, "exact", "y")) < 1e-12);
    assert_true(fabs(getnum(d, "exact", "theta")) < 1e-12);
    json_t *s = post_ok("/v1/sweep", "{" PURCELL ", \"family\": \"circle\","
                        " \"amplitudes\": {\"from\": 1, \"to\": 1, \"count\": 1}}", &r);
    td_response_free(&r);
    const json_t *xs = json_object_get(json_object_get(s, "exact"), "x");
    assert_int_equal(json_array_size(xs), 1);
    double xsw = json_number_value(json_array_get(xs, 0));
    if (!(fabs(xd - xsw) < 1e-9))
        fail_msg("default circle: displacement x = %.17g, sweep x = %.17g", xd, xsw);
    json_t *e = post_ok("/v1/displacement", "{" PURCELL ", \"methods\": [\"exact\"],"
                        " \"gait\": {\"type\": \"circle\", \"amplitude\": 1,"
                        " \"phase\": 0.7853981633974483}}", &r);
    td_response_free(&r);
    assert_true(getnum(e, "exact", "x") == xd);
    json_t *el = post_ok("/v1/displacement", "{" PURCELL ", \"methods\": [\"exact\"],"
                         " \"gait\": {\"type\": \"ellipse\", \"radii\": [1, 1]}}", &r);
    td_response_free(&r);
    assert_true(json_number_value(json_object_get(json_object_get(el, "gait"), "phase")) == M_PI / 4);
    if (!(fabs(getnum(el, "exact", "x") - xd) < 1e-9))
        fail_msg("ellipse [1, 1]: x = %.17g, circle x = %.17g", getnum(el, "exact", "x"), xd);
    json_decref(el);
    json_decref(e);
    json_decref(s);
    json_decref(d);
}

static void test_bad_sweep_inputs(void **state)
{
    (void)state;
    const char *P = "/v1/sweep";
#define AMPS "\"amplitudes\": {\"from\": 0.1, \"to\": 1, \"count\": 5}"
    expect_problem(P, "{" PURCELL ", " AMPS "}", 422, "/family");
    expect_problem(P, "{" PURCELL ", \"family\": \"triangle\", " AMPS "}", 422, "/family");
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\"}", 422, "/amplitudes");
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\", \"amplitudes\": {\"from\": 0.1, \"to\": 1}}", 422, "/amplitudes/count");
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\", \"amplitudes\": {\"from\": 0.1, \"to\": 1, \"count\": 0}}", 422, "/amplitudes/count");
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\", \"amplitudes\": {\"from\": 0.1, \"to\": 1, \"count\": 2001}}", 422, "/amplitudes/count");
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\", \"amplitudes\": {\"from\": 0, \"to\": 1, \"count\": 5}}", 422, "/amplitudes/from");
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\", \"amplitudes\": {\"from\": 1, \"to\": 1, \"count\": 5}}", 422, "/amplitudes/to");
    /* reversed: refused, naming from (amplitudes are swept upward) */
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\", \"amplitudes\": {\"from\": 1, \"to\": 0.5, \"count\": 5}}", 422, "/amplitudes/from");
    expect_problem(P, "{" PURCELL ", \"family\": \"square\", \"amplitudes\": {\"from\": 0.5, \"to\": 0.2, \"count\": 1}}", 422, "/amplitudes/from");
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\", \"amplitudes\": {\"from\": 1, \"to\": 2, \"count\": 5, \"step\": 1}}", 422, "/amplitudes/step");
    expect_problem(P, "{" PURCELL ", \"family\": \"square\", \"phase\": 0, " AMPS "}", 422, "/phase");
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\", \"center\": [200, 0], " AMPS "}", 422, "/center/0");
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\", \"direction\": \"left\", " AMPS "}", 422, "/direction");
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\", \"methods\": [\"x\"], " AMPS "}", 422, "/methods/0");
    expect_problem(P, "{" PURCELL ", \"family\": \"circle\", \"gait\": {}, " AMPS "}", 422, "/gait");
#undef AMPS
}

/* The server answers from run_text (samples written straight into the
 * text); it must be run()'s answer byte for byte as api_json_dump writes it,
 * with and without samples, with costs, and in the com_mean frame. */
static void test_text_path_equals_json_path(void **state)
{
    (void)state;
    const api_endpoint_t *ep = &api_displacement_endpoint;
    assert_non_null(ep->run_text);
    const char *bodies[] = {
        "{" PURCELL ", \"gait\": {\"type\": \"circle\", \"amplitude\": 0.8}, \"samples\": 257}",
        "{" PURCELL ", \"frame\": \"com_mean\", \"methods\": [\"exact\"], \"samples\": 9,"
        " \"gait\": {\"type\": \"polyline\", \"points\": [[0, 0], [1, 0.2], [0.4, 1.1]],"
        " \"interpolation\": \"spline\"}}",
        "{" PURCELL ", \"methods\": [\"exact\", \"bvi\"], \"costs\": true, \"samples\": 5,"
        " \"gait\": {\"type\": \"square\", \"half_width\": 0.7}}",
        "{" PURCELL ", \"gait\": {\"type\": \"ellipse\", \"radii\": [1, 0.5]}}"};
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
        if (!a)
            fail_msg("body %zu: %s", b, e.detail);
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

static void test_deadline_gives_504(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--workers 1 --deadline-ms 100"), 0);
    td_response_t r;
    assert_int_equal(td_post_json(&d, "/v1/sweep",
                                  "{" PURCELL ", \"family\": \"circle\", \"methods\": [\"cbvi\"],"
                                  " \"amplitudes\": {\"from\": 0.1, \"to\": 6, \"count\": 2000}}", &r), 0);
    json_t *j = td_assert_problem(&r, 504, NULL);
    json_decref(j);
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_gait_type),
        cmocka_unit_test(test_matches_core),
        cmocka_unit_test(test_cbvi_large_loops),
        cmocka_unit_test(test_cache_and_equivalent_inputs),
        cmocka_unit_test(test_bad_displacement_inputs),
        cmocka_unit_test(test_tolerance_floor_reported),
        cmocka_unit_test(test_sweep),
        cmocka_unit_test(test_circle_default_phase_same_on_both_endpoints),
        cmocka_unit_test(test_bad_sweep_inputs),
        cmocka_unit_test(test_gait_json_round_trip),
        cmocka_unit_test(test_text_path_equals_json_path),
        cmocka_unit_test(test_deadline_gives_504),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
