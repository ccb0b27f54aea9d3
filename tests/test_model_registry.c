/* test_model_registry: a third physics defined in this file alone, registered
 * at run time, goes through the endpoints like a built-in one.
 *
 * The model ("anisotropic_test") gives link i of length L the diagonal
 * tensor s diag(L, 3 L, L^3 / 2) on its (longitudinal, lateral, angular)
 * velocity, the front link's multiplied by front_factor.  It is not
 * Purcell's swimmer for any drag ratio: Purcell's lateral/longitudinal ratio
 * 3 would need an angular term 3 L^3 / 12 = L^3 / 4, not L^3 / 2.  Its
 * descriptor says it is its own front-back mirror image when the outer
 * links are equal and front_factor is 1.
 *
 * The endpoints' parse and run functions are called in-process (found with
 * api_find), since a daemon started by a test cannot see a model defined in
 * one.  A is checked against an independent solve: the force and torque
 * balance of the three links assembled here from the link geometry (centre
 * positions, angles and their rates written out from the joint-angle
 * convention), solved by Cramer's rule, not through core's three_link.c,
 * connection.c or LU. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <jansson.h>

#include "api.h"
#include "model.h"

enum { SCALE, FRONT_FACTOR, NPARAMS };

static const gd_model_param_t params[NPARAMS] = {
    [SCALE] = {"scale", "force / velocity per length", 1, 1e-3, 1e3, "s, overall magnitude.", 0},
    [FRONT_FACTOR] = {"front_factor", "dimensionless", 1, 0.1, 10,
                      "the front link's tensor over the others'.", 0},
};

static void tensors(const gd_model_t *m, double k[3][3])
{
    for (int i = 0; i < 3; i++) {
        double l = m->links[i], f = m->params[SCALE] * (i == 2 ? m->params[FRONT_FACTOR] : 1);
        k[i][0] = f * l;
        k[i][1] = f * 3 * l;
        k[i][2] = f * l * l * l / 2;
    }
}

static int mirror(const gd_model_t *m)
{
    return m->links[0] == m->links[2] && m->params[FRONT_FACTOR] == 1;
}

static int never(const gd_model_t *m)
{
    (void)m;
    return 0;
}

static const gd_model_preset_t presets[] = {
    {"anisotropic_test_default", {0.7, 1, 0.7}, {[SCALE] = 2, [FRONT_FACTOR] = 1}},
};

static const gd_model_desc_t anisotropic = {
    .name = "anisotropic_test",
    .description = "A test physics: s diag(L, 3L, L^3/2) per link.",
    .nparams = NPARAMS,
    .params = params,
    .tensors = tensors,
    .mirror_symmetric = mirror,
    .default_half_width = 2.0,
    .npresets = 1,
    .presets = presets,
};

/* The same physics claiming no symmetry: the displacement integrates every
 * quarter, the reference for the symmetric path's answer. */
static const gd_model_desc_t anisotropic_asym = {
    .name = "anisotropic_test_asym",
    .description = "anisotropic_test without the mirror claim.",
    .nparams = NPARAMS,
    .params = params,
    .tensors = tensors,
    .mirror_symmetric = never,
    .default_half_width = 2.0,
};

static int setup(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    if (gd_model_register(&anisotropic, &e) != GD_OK)
        return -1;
    if (gd_model_register(&anisotropic_asym, &e) != GD_OK)
        return -1;
    return 0;
}

/* ---- in-process endpoint calls ------------------------------------------ */

static json_t *call(const char *method, const char *path, const char *body_text,
                    api_error_t *err)
{
    const api_endpoint_t *ep = api_find(method, path, NULL);
    assert_non_null(ep);
    json_error_t jerr;
    json_t *body = body_text ? json_loads(body_text, 0, &jerr) : NULL;
    if (body_text)
        assert_non_null(body);
    json_t *canonical = NULL;
    api_error_init(err);
    void *req = ep->parse(body, &canonical, err);
    json_decref(body);
    if (!req)
        return NULL;
    assert_non_null(canonical);
    json_decref(canonical);
    gd_budget_t budget = gd_budget_deadline(0);
    api_ctx_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.budget = &budget;
    json_t *out = ep->run(req, &ctx, err);
    if (out && ep->run_text) {
        /* the server calls run_text when there is one: same answer */
        size_t len = 0;
        char *text = ep->run_text(req, &ctx, &len, err);
        assert_non_null(text);
        json_t *again = json_loadb(text, len, 0, &jerr);
        free(text);
        assert_non_null(again);
        assert_true(json_equal(out, again));
        json_decref(again);
    }
    if (ep->free_req)
        ep->free_req(req);
    return out;
}

/* ---- the independent solve ---------------------------------------------- */

/* Link i's centre p, angle th and their rates per unit phidot_k, in the
 * middle frame: the rear link hangs back from the joint (-L_m/2, 0) at
 * angle -phi1 (phi1 = theta_middle - theta_rear), the front one forward from
 * (L_m/2, 0) at angle +phi2. */
static void link_geometry(const double links[3], const double phi[2], int i, double p[2],
                          double *th, double dp[2][2], double dth[2])
{
    double lr = links[0], lm = links[1], lf = links[2];
    memset(dp, 0, 4 * sizeof(double));
    dth[0] = dth[1] = 0;
    if (i == 1) {
        p[0] = p[1] = 0;
        *th = 0;
    } else if (i == 0) {
        *th = -phi[0];
        /* centre = joint - (L_r/2)(cos th, sin th) */
        p[0] = -lm / 2 - lr / 2 * cos(*th);
        p[1] = -lr / 2 * sin(*th);
        dp[0][0] = -lr / 2 * sin(*th);   /* d/dphi1 = -d/dth */
        dp[1][0] = lr / 2 * cos(*th);
        dth[0] = -1;
    } else {
        *th = phi[1];
        p[0] = lm / 2 + lf / 2 * cos(*th);
        p[1] = lf / 2 * sin(*th);
        dp[0][1] = -lf / 2 * sin(*th);
        dp[1][1] = lf / 2 * cos(*th);
        dth[1] = 1;
    }
}

/* Net force and torque (about the middle origin) on the swimmer moving with
 * middle-frame body twist xi and joint rates u: each link resists its own
 * centre velocity and spin with -K in its own frame. */
static void net_wrench(const gd_model_t *m, const double phi[2], const double xi[3],
                       const double u[2], double out[3])
{
    double k[3][3];
    tensors(m, k);
    out[0] = out[1] = out[2] = 0;
    for (int i = 0; i < 3; i++) {
        double p[2], th, dp[2][2], dth[2];
        link_geometry(m->links, phi, i, p, &th, dp, dth);
        double v[2] = {xi[0] - xi[2] * p[1] + dp[0][0] * u[0] + dp[0][1] * u[1],
                       xi[1] + xi[2] * p[0] + dp[1][0] * u[0] + dp[1][1] * u[1]};
        double w = xi[2] + dth[0] * u[0] + dth[1] * u[1];
        double c = cos(th), s = sin(th);
        double along = c * v[0] + s * v[1], across = -s * v[0] + c * v[1];
        double f[2] = {-(k[i][0] * along * c - k[i][1] * across * s),
                       -(k[i][0] * along * s + k[i][1] * across * c)};
        out[0] += f[0];
        out[1] += f[1];
        out[2] += -k[i][2] * w + p[0] * f[1] - p[1] * f[0];
    }
}

static double det3(const double a[3][3])
{
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

/* A: the xi that makes the net wrench zero for u = e_c.  The wrench is
 * linear in (xi, u): W = Mxi xi + Mu u, both read off by unit inputs. */
static void independent_A(const gd_model_t *m, const double phi[2], double a[3][2])
{
    double mxi[3][3], zero2[2] = {0, 0};
    for (int j = 0; j < 3; j++) {
        double e[3] = {0, 0, 0}, w[3];
        e[j] = 1;
        net_wrench(m, phi, e, zero2, w);
        for (int r = 0; r < 3; r++)
            mxi[r][j] = w[r];
    }
    double d = det3(mxi);
    for (int c = 0; c < 2; c++) {
        double u[2] = {c == 0, c == 1}, zero3[3] = {0, 0, 0}, rhs[3];
        net_wrench(m, phi, zero3, u, rhs);
        for (int j = 0; j < 3; j++) {
            double t[3][3];
            memcpy(t, mxi, sizeof t);
            for (int r = 0; r < 3; r++)
                t[r][j] = -rhs[r];
            a[j][c] = det3(t) / d;
        }
    }
}

/* ---- tests --------------------------------------------------------------- */

static void test_registry(void **state)
{
    (void)state;
    assert_ptr_equal(gd_model_find("anisotropic_test"), &anisotropic);
    assert_ptr_equal(gd_model_find("purcell"), &gd_model_purcell);
    assert_ptr_equal(gd_model_at(0), &gd_model_purcell);
    assert_ptr_equal(gd_model_at(1), &gd_model_perfect_fluid);
    assert_int_equal(gd_model_count(), 4);
    const gd_model_desc_t *d = NULL;
    assert_non_null(gd_model_find_preset("anisotropic_test_default", &d));
    assert_ptr_equal(d, &anisotropic);
    gd_error_t e;
    /* a second registration of a known name, or of an inconsistent
     * descriptor, is refused */
    gd_error_init(&e);
    assert_int_equal(gd_model_register(&anisotropic, &e), GD_EINVAL);
    gd_model_desc_t bad = anisotropic_asym;
    bad.name = "bad_default";
    gd_model_param_t bad_params[NPARAMS];
    memcpy(bad_params, params, sizeof bad_params);
    bad_params[SCALE].default_value = 1e4; /* outside [1e-3, 1e3] */
    bad.params = bad_params;
    gd_error_init(&e);
    assert_int_equal(gd_model_register(&bad, &e), GD_EINVAL);
    assert_null(gd_model_find("bad_default"));
    gd_error_init(&e);
    assert_int_equal(gd_model_register(NULL, &e), GD_EINVAL);
}

/* Over a spread of shapes and parameters the endpoint's A equals the
 * independent solve.  Both are double-precision solves of the same 3x3
 * system (M_bb's condition number is below 1e3 here), so they agree to a
 * few ulps of the entries: 1e-13 (1 + |A|) leaves two orders of margin over
 * the measured 1.2e-16. */
static void test_connection_against_independent_solve(void **state)
{
    (void)state;
    static const char *const bodies[] = {
        "{\"model\": {\"type\": \"anisotropic_test\"}, \"shapes\": "
        "[[0, 0], [0.4, -0.3], [1.2, 0.9], [-2, 1.5]]}",
        "{\"model\": {\"type\": \"anisotropic_test\", \"links\": [0.6, 1.3, 0.9], \"scale\": 3, "
        "\"front_factor\": 2.5}, \"shapes\": [[0, 0], [0.4, -0.3], [1.2, 0.9], [-2, 1.5]]}",
        "{\"model\": {\"preset\": \"anisotropic_test_default\", \"front_factor\": 0.4}, "
        "\"shapes\": [[0.1, 0.2], [2.5, -2.5]]}",
    };
    double worst = 0;
    for (size_t b = 0; b < sizeof bodies / sizeof bodies[0]; b++) {
        api_error_t err;
        json_t *out = call("POST", "/v1/connection", bodies[b], &err);
        assert_non_null(out);
        json_t *mj = json_object_get(out, "model");
        assert_string_equal(json_string_value(json_object_get(mj, "type")), "anisotropic_test");
        gd_model_t m = gd_model_defaults(&anisotropic);
        json_t *lj = json_object_get(mj, "links");
        for (int i = 0; i < 3; i++)
            m.links[i] = json_number_value(json_array_get(lj, (size_t)i));
        m.params[SCALE] = json_number_value(json_object_get(mj, "scale"));
        m.params[FRONT_FACTOR] = json_number_value(json_object_get(mj, "front_factor"));
        json_error_t jerr;
        json_t *body = json_loads(bodies[b], 0, &jerr);
        json_t *shapes = json_object_get(body, "shapes");
        json_t *as = json_object_get(out, "A");
        assert_int_equal(json_array_size(as), json_array_size(shapes));
        for (size_t s = 0; s < json_array_size(shapes); s++) {
            double phi[2] = {json_number_value(json_array_get(json_array_get(shapes, s), 0)),
                             json_number_value(json_array_get(json_array_get(shapes, s), 1))};
            double a[3][2];
            independent_A(&m, phi, a);
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 2; c++) {
                    double got = json_number_value(
                        json_array_get(json_array_get(json_array_get(as, s), (size_t)r), (size_t)c));
                    double d = fabs(got - a[r][c]) / (1 + fabs(a[r][c]));
                    worst = fmax(worst, d);
                    assert_true(d <= 1e-13);
                }
        }
        json_decref(body);
        json_decref(out);
    }
    print_message("max |A - independent| / (1 + |A|) = %.3g\n", worst);
}

/* The physics is not Purcell's: at a generic shape its A differs from
 * Purcell's with the same lateral/longitudinal ratio 3 by far more than any
 * rounding (measured 8e-3 at phi = (0.8, -0.5)). */
static void test_not_purcell(void **state)
{
    (void)state;
    api_error_t err;
    json_t *mine = call("POST", "/v1/connection",
                        "{\"model\": {\"type\": \"anisotropic_test\"}, \"shapes\": [[0.8, -0.5]]}",
                        &err);
    json_t *purcell = call("POST", "/v1/connection",
                           "{\"model\": {\"type\": \"purcell\", \"drag_ratio\": 3}, "
                           "\"shapes\": [[0.8, -0.5]]}",
                           &err);
    assert_non_null(mine);
    assert_non_null(purcell);
    double diff = 0;
    for (size_t r = 0; r < 3; r++)
        for (size_t c = 0; c < 2; c++) {
            json_t *x = json_array_get(json_array_get(json_array_get(json_object_get(mine, "A"), 0), r), c);
            json_t *y = json_array_get(json_array_get(json_array_get(json_object_get(purcell, "A"), 0), r), c);
            diff = fmax(diff, fabs(json_number_value(x) - json_number_value(y)));
        }
    print_message("max |A - A_purcell(ratio 3)| = %.3g\n", diff);
    assert_true(diff > 1e-3);
    json_decref(mine);
    json_decref(purcell);
}

/* Validation and the canonical request come from the descriptor: defaults
 * filled, ranges enforced with the field named, unknown members refused,
 * and GET /v1/models lists the model with its parameters. */
static void test_parse_and_list(void **state)
{
    (void)state;
    api_error_t err;
    json_t *out = call("POST", "/v1/connection",
                       "{\"model\": {\"type\": \"anisotropic_test\", \"front_factor\": 11}, "
                       "\"shapes\": [[0, 0]]}",
                       &err);
    assert_null(out);
    assert_int_equal(err.status, 422);
    assert_string_equal(err.field, "/model/front_factor");
    out = call("POST", "/v1/connection",
               "{\"model\": {\"type\": \"anisotropic_test\", \"drag_ratio\": 2}, "
               "\"shapes\": [[0, 0]]}",
               &err);
    assert_null(out);
    assert_string_equal(err.field, "/model/drag_ratio");
    out = call("POST", "/v1/connection",
               "{\"model\": {\"preset\": \"anisotropic_test_default\", \"type\": \"purcell\"}, "
               "\"shapes\": [[0, 0]]}",
               &err);
    assert_null(out);
    assert_string_equal(err.field, "/model/type");

    out = call("POST", "/v1/connection",
               "{\"model\": {\"preset\": \"anisotropic_test_default\"}, \"shapes\": [[0, 0]]}",
               &err);
    assert_non_null(out);
    json_t *mj = json_object_get(out, "model");
    assert_string_equal(json_string_value(json_object_get(mj, "preset")),
                        "anisotropic_test_default");
    assert_true(json_number_value(json_object_get(mj, "scale")) == 2);
    assert_true(json_number_value(json_object_get(mj, "front_factor")) == 1);
    assert_true(json_number_value(json_array_get(json_object_get(mj, "links"), 0)) == 0.7);
    json_decref(out);

    json_t *models = call("GET", "/v1/models", NULL, &err);
    assert_non_null(models);
    json_t *types = json_object_get(models, "models");
    assert_int_equal(json_array_size(types), 4);
    json_t *t = json_array_get(types, 2);
    assert_string_equal(json_string_value(json_object_get(t, "type")), "anisotropic_test");
    json_t *ps = json_object_get(t, "parameters");
    assert_int_equal(json_array_size(ps), 3);
    assert_string_equal(json_string_value(json_object_get(json_array_get(ps, 0), "name")), "links");
    assert_string_equal(json_string_value(json_object_get(json_array_get(ps, 2), "name")),
                        "front_factor");
    json_t *range = json_object_get(json_array_get(ps, 2), "range");
    assert_true(json_number_value(json_object_get(range, "max")) == 10);
    json_decref(models);
}

static json_t *displacement(const char *type, const char *links, double front_factor)
{
    char body[512];
    snprintf(body, sizeof body,
             "{\"model\": {\"type\": \"%s\", \"links\": %s, \"front_factor\": %.17g}, "
             "\"gait\": {\"type\": \"square\", \"half_width\": 0.8}, \"methods\": [\"exact\"]}",
             type, links, front_factor);
    api_error_t err;
    json_t *out = call("POST", "/v1/displacement", body, &err);
    assert_non_null(out);
    return out;
}

static int quarter_used(const json_t *out)
{
    json_t *q = json_object_get(json_object_get(out, "stats"), "quarter_symmetry");
    assert_true(json_is_boolean(q));
    return json_is_true(q);
}

static double exact(const json_t *out, size_t i)
{
    static const char *const keys[3] = {"x", "y", "theta"};
    return json_number_value(json_object_get(json_object_get(out, "exact"), keys[i]));
}

/* The displacement takes the quarter-cycle path exactly when the descriptor
 * says the swimmer is its own mirror image, and that path's answer matches
 * the full integration of the same physics (the twin descriptor claiming
 * no symmetry).  Tolerance: the exact method's error is below
 * 1e-9 (1 + |g|) at default tolerances (tests/test_displacement.c); the
 * quarter assembly gives y = theta = 0 identically. */
static void test_displacement_symmetry_follows_descriptor(void **state)
{
    (void)state;
    json_t *sym = displacement("anisotropic_test", "[0.8, 1, 0.8]", 1);
    json_t *full = displacement("anisotropic_test_asym", "[0.8, 1, 0.8]", 1);
    json_t *front = displacement("anisotropic_test", "[0.8, 1, 0.8]", 1.5);
    json_t *lopsided = displacement("anisotropic_test", "[0.8, 1, 0.7]", 1);
    assert_true(quarter_used(sym));
    assert_false(quarter_used(full));
    assert_false(quarter_used(front));
    assert_false(quarter_used(lopsided));

    assert_true(exact(sym, 1) == 0 && exact(sym, 2) == 0);
    double gx = exact(sym, 0);
    print_message("square 0.8: x = %.17g (quarter) vs %.17g (full), full y %.3g theta %.3g\n", gx,
                  exact(full, 0), exact(full, 1), exact(full, 2));
    assert_true(fabs(gx) > 1e-3); /* it does swim */
    for (size_t i = 0; i < 3; i++)
        assert_true(fabs(exact(sym, i) - exact(full, i)) <= 1e-9 * (1 + fabs(gx)));
    /* without the symmetry the net motion has y and theta parts */
    assert_true(fabs(exact(front, 1)) + fabs(exact(front, 2)) > 1e-4);
    json_decref(sym);
    json_decref(full);
    json_decref(front);
    json_decref(lopsided);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_registry),
        cmocka_unit_test(test_connection_against_independent_solve),
        cmocka_unit_test(test_not_purcell),
        cmocka_unit_test(test_parse_and_list),
        cmocka_unit_test(test_displacement_symmetry_follows_descriptor),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
