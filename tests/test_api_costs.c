/* test_api_costs: the metric on POST /v1/connection ("metric": true) and the
 * costs on POST /v1/displacement ("costs": true, "period") through the real
 * daemon (tests/support/daemon.h).
 *
 * Answers carry core's doubles exactly (compared with core/metric.h and
 * core/costs.h called in-process); G is the same in every frame; the least
 * cost is named by what the model's metric means (energy for Purcell, action
 * for the perfect fluid); these members at their defaults leave the cache
 * key (ETag) of a request without them unchanged, and set they change it; every
 * bad value is a 422 naming its member.
 *
 * Three physics defined here and registered at run time (their answers are
 * taken in-process through the endpoints' parse and run, since the daemon
 * cannot see them):
 * - constant_metric_test: Purcell's tensors times 1e-12 plus a constant
 *   shape block C, so G = C to 1e-12 and the metric length of a circle of
 *   radius a is the perimeter of the ellipse with semi-axes a sqrt(lambda_i(C)),
 *   4 A E(e) by the arithmetic-geometric mean; it declares its metric twice a
 *   kinetic energy, so it answers a kinetic_action although its tensors are
 *   Purcell's (the name of the cost follows the descriptor, not the physics);
 * - indefinite_body_test: a negative angular tensor on the middle link, so
 *   M_bb is not positive definite (its connection is still computable);
 * - negative_shape_test: Purcell's tensors with -10 I added to M_ss, so
 *   M_bb is fine and G is not positive definite.
 * Each bad one is a 422 naming /model wherever G is needed. */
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
#include "model.h"

static td_daemon_t daemon_;
/* the presets purcell and perfect_fluid_eta_1_3 */
static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};
static const gd_model_t fluid_1_3 = {.desc = &gd_model_perfect_fluid,
                                     .links = {1.0 / 3, 1, 1.0 / 3}, .params = {0.2, 1, 1}};

static const double PI = 3.14159265358979323846;

/* ---- physics defined here ---------------------------------------------- */

static const gd_model_param_t no_params[1] = {{"unused", "none", 1, 0, 2, "unused.", 0}};

static void purcell_tensors(const gd_model_t *m, double k[3][3])
{
    for (int i = 0; i < 3; i++) {
        double l = m->links[i];
        k[i][0] = l;
        k[i][1] = 2 * l;
        k[i][2] = 2 * l * l * l / 12;
    }
}

static void faint_tensors(const gd_model_t *m, double k[3][3])
{
    purcell_tensors(m, k);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            k[i][j] *= 1e-12;
}

static const double constant_g[2][2] = {{2, 0.5}, {0.5, 1}};

static void constant_block(const gd_model_t *m, const double phi[2], double mss[2][2])
{
    (void)m;
    (void)phi;
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            mss[i][j] += constant_g[i][j];
}

static void indefinite_tensors(const gd_model_t *m, double k[3][3])
{
    purcell_tensors(m, k);
    k[1][2] = -10 * m->links[1] * m->links[1] * m->links[1];
}

static void negative_block(const gd_model_t *m, const double phi[2], double mss[2][2])
{
    (void)m;
    (void)phi;
    mss[0][0] -= 10;
    mss[1][1] -= 10;
}

static const gd_model_desc_t constant_metric = {
    .name = "constant_metric_test",
    .description = "faint Purcell tensors plus a constant shape block",
    .nparams = 1, .params = no_params, .tensors = faint_tensors,
    .default_half_width = 2.0, .shape_block = constant_block,
    .metric_meaning = GD_METRIC_TWICE_KINETIC_ENERGY,
};
static const gd_model_desc_t indefinite_body = {
    .name = "indefinite_body_test",
    .description = "a negative angular tensor on the middle link",
    .nparams = 1, .params = no_params, .tensors = indefinite_tensors,
    .default_half_width = 2.0,
};
static const gd_model_desc_t negative_shape = {
    .name = "negative_shape_test",
    .description = "Purcell's tensors with -10 I added to M_ss",
    .nparams = 1, .params = no_params, .tensors = purcell_tensors,
    .default_half_width = 2.0, .shape_block = negative_block,
};

static int setup(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    const gd_model_desc_t *mine[3] = {&constant_metric, &indefinite_body, &negative_shape};
    for (int i = 0; i < 3; i++)
        if (gd_model_register(mine[i], &e) != GD_OK)
            return -1;
    return td_daemon_start(&daemon_, "--workers 2");
}

/* POST path body through the endpoint's parse and run in this process. */
static json_t *call(const char *path, const char *body_text, api_error_t *err)
{
    const api_endpoint_t *ep = api_find("POST", path, NULL);
    assert_non_null(ep);
    json_error_t jerr;
    json_t *body = json_loads(body_text, 0, &jerr);
    assert_non_null(body);
    json_t *canonical = NULL;
    api_error_init(err);
    void *req = ep->parse(body, &canonical, err);
    json_decref(body);
    if (!req)
        return NULL;
    json_decref(canonical);
    gd_budget_t budget = gd_budget_deadline(0);
    api_ctx_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.budget = &budget;
    json_t *out = ep->run(req, &ctx, err);
    ep->free_req(req);
    return out;
}

/* E(e) by the arithmetic-geometric mean (Abramowitz & Stegun 17.6). */
static double elliptic_e(double e)
{
    double a = 1, b = sqrt(1 - e * e), c = e, sum = 0.5 * c * c, pow2 = 0.5;
    for (int n = 0; n < 60 && fabs(c) > 1e-300; n++) {
        double an = 0.5 * (a + b), bn = sqrt(a * b);
        c = 0.5 * (a - b);
        a = an;
        b = bn;
        pow2 *= 2;
        sum += pow2 * c * c;
    }
    return PI / (2 * a) * (1 - sum);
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

static void test_injected_constant_metric(void **state)
{
    (void)state;
    api_error_t e;
    json_t *j = call("/v1/connection",
                     "{\"model\": {\"type\": \"constant_metric_test\"}, \"metric\": true, "
                     "\"derivatives\": true, \"shapes\": [[0.3, -1.1], [2, 1]]}", &e);
    if (!j)
        fail_msg("connection: %s", e.detail);
    for (size_t i = 0; i < 2; i++) {
        double g[2][2], dg[2][2];
        answer_metric(j, "G", i, g);
        answer_metric(j, "dG_dphi1", i, dg);
        for (int r = 0; r < 2; r++)
            for (int c = 0; c < 2; c++) {
                assert_true(fabs(g[r][c] - constant_g[r][c]) < 1e-11);
                assert_true(fabs(dg[r][c]) < 1e-9);
            }
    }
    json_decref(j);

    const double a = 0.8, T = 3;
    j = call("/v1/displacement",
             "{\"model\": {\"type\": \"constant_metric_test\"}, \"costs\": true, "
             "\"period\": 3, \"gait\": {\"type\": \"circle\", \"amplitude\": 0.8, "
             "\"center\": [0.2, 0.1]}}", &e);
    if (!j)
        fail_msg("displacement: %s", e.detail);
    const json_t *c = json_object_get(j, "costs");
    double mean = 1.5, rad = hypot(0.5, 0.5), l1 = mean + rad, l2 = mean - rad;
    double ref = 4 * a * sqrt(l1) * elliptic_e(sqrt(1 - l2 / l1));
    double len = num(json_object_get(c, "metric_length"));
    if (!(fabs(len - ref) < 1e-10 * ref))
        fail_msg("metric length %.17g, 4 A E(e) = %.17g", len, ref);
    assert_null(json_object_get(c, "energy_per_cycle"));
    const json_t *act = json_object_get(c, "kinetic_action");
    assert_true(fabs(num(json_object_get(act, "value")) - 0.5 * len * len / T) < 1e-15 * len * len);
    /* constant G on a circle: constant speed in s is already constant
     * power only if G is isotropic; here it is not, so t(s) is not T s */
    const json_t *tl = json_object_get(act, "time_law");
    double t16 = num(json_array_get(json_array_get(tl, 16), 0));
    assert_true(fabs(t16 - T * 0.25) > 1e-3);
    json_decref(j);
}

static void test_injected_bad_descriptors(void **state)
{
    (void)state;
    const char *bad[2] = {"indefinite_body_test", "negative_shape_test"};
    const char *why[2] = {"M_bb", "metric G"};
    for (int i = 0; i < 2; i++) {
        char body[512];
        api_error_t e;
        snprintf(body, sizeof body,
                 "{\"model\": {\"type\": \"%s\"}, \"metric\": true, \"shapes\": [[0.3, 0.4]]}",
                 bad[i]);
        assert_null(call("/v1/connection", body, &e));
        assert_int_equal(e.status, 422);
        assert_string_equal(e.field, "/model");
        assert_non_null(strstr(e.detail, why[i]));
        assert_non_null(strstr(e.detail, "not positive definite"));
        snprintf(body, sizeof body,
                 "{\"model\": {\"type\": \"%s\"}, \"costs\": true, "
                 "\"gait\": {\"type\": \"circle\", \"amplitude\": 0.5}}", bad[i]);
        assert_null(call("/v1/displacement", body, &e));
        assert_int_equal(e.status, 422);
        assert_string_equal(e.field, "/model");
        assert_non_null(strstr(e.detail, why[i]));
        /* without the metric nothing needs G: the connection is answered */
        snprintf(body, sizeof body,
                 "{\"model\": {\"type\": \"%s\"}, \"shapes\": [[0.3, 0.4]]}", bad[i]);
        json_t *j = call("/v1/connection", body, &e);
        assert_non_null(j);
        json_decref(j);
    }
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
        cmocka_unit_test(test_injected_constant_metric),
        cmocka_unit_test(test_injected_bad_descriptors),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
