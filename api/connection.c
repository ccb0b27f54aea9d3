/* POST /v1/connection: the local connection A(phi) (paper eq.
 * body_vel_connection, xi = +A phidot) at a list of shapes, in a chosen body
 * frame, optionally with its first partial derivatives.
 *
 * {"model", "frame", "frame_options", "shapes": [[phi1, phi2], ...], "derivatives": false,
 *  "metric": false}
 * -> {"model", "frame", ["frame_options"], "A": [[[Ax1, Ax2], [Ay1, Ay2], [Ath1, Ath2]], ...],
 *     ["dA_dphi1", "dA_dphi2"], ["G": [[[G11, G12], [G21, G22]], ...], ["dG_dphi1",
 *     "dG_dphi2"]], "tolerances", "version"}
 * With "metric": true the answer carries the shape-space metric G of
 * core/metric.h at each shape (computed from the blocks of M in the
 * requested frame); "metric" enters the cache key only when true, so every
 * answer without it keeps its key.
 *
 * Up to API_CONNECTION_MAX_SHAPES shapes (a documented limit).  The shapes
 * enter the cache key as the hex bit patterns of their doubles: exact, and
 * much cheaper on the HTTP thread than 200,000 formatted reals.
 * As CSV (Accept: text/csv; see csv_table): one row per shape. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "connection.h"
#include "connection_text.h"
#include "frame.h"
#include "json_text.h"
#include "metric.h"
#include "encode.h"
#include "validate.h"

#define CONNECTION_VERSION "connection-2"
#define API_CONNECTION_MAX_SHAPES 100000

static const char *const members[] = {"model", "frame", "frame_options", "shapes", "derivatives",
                                      "metric", NULL};

typedef struct {
    gd_model_t model;
    char preset[64];          /* "" when none was named */
    api_frame_req_t frame;
    size_t n;
    double (*shapes)[2];
    int derivatives;
    int metric;               /* also G (and dG with derivatives) */
} conn_req_t;

static void free_req(void *p)
{
    conn_req_t *r = p;
    if (r)
        free(r->shapes);
    free(r);
}

static void hex_double(double v, char out[17])
{
    static const char digits[] = "0123456789abcdef";
    if (v == 0)
        v = 0; /* -0 and 0 are the same shape */
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    for (int i = 15; i >= 0; i--) {
        out[i] = digits[bits & 15];
        bits >>= 4;
    }
    out[16] = '\0';
}

static int parse_shapes(const json_t *body, conn_req_t *r, json_t *canonical, api_error_t *err)
{
    const json_t *s = json_object_get(body, "shapes");
    if (!s || json_is_null(s))
        return api_error_set(err, API_PROBLEM_MISSING_FIELD, "/shapes",
                             "\"shapes\" is required: an array of [phi1, phi2] pairs");
    if (!json_is_array(s))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, "/shapes",
                             "/shapes must be an array of [phi1, phi2] pairs");
    size_t n = json_array_size(s);
    if (n == 0)
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, "/shapes",
                             "/shapes must contain at least one shape");
    if (n > API_CONNECTION_MAX_SHAPES)
        return api_error_set(err, API_PROBLEM_TOO_MANY_SHAPES, "/shapes",
                             "%zu shapes given; at most %d per request", n,
                             API_CONNECTION_MAX_SHAPES);
    r->shapes = malloc(n * sizeof *r->shapes);
    char *hex = malloc(n * 34 + 1);
    if (!r->shapes || !hex) {
        free(hex);
        return api_error_set(err, API_PROBLEM_INTERNAL, "/shapes", "out of memory");
    }
    r->n = n;
    for (size_t i = 0; i < n; i++) {
        const json_t *p = json_array_get(s, i);
        char path[API_FIELD_LEN];
        api_path_index(path, sizeof path, "/shapes", i);
        if (!json_is_array(p) || json_array_size(p) != 2) {
            free(hex);
            return api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                                 "%s must be a pair [phi1, phi2] of numbers", path);
        }
        for (size_t k = 0; k < 2; k++) {
            char ip[API_FIELD_LEN];
            api_path_index(ip, sizeof ip, path, k);
            if (!api_number_value(json_array_get(p, k), ip, &r->shapes[i][k], err)) {
                free(hex);
                return 0;
            }
            hex_double(r->shapes[i][k], hex + i * 34 + k * 17);
            hex[i * 34 + k * 17 + 16] = k ? ';' : ',';
        }
    }
    hex[n * 34] = '\0';
    int ok = json_object_set_new(canonical, "shapes", json_string(hex)) == 0;
    free(hex);
    if (!ok)
        return api_error_set(err, API_PROBLEM_INTERNAL, "/shapes", "out of memory");
    return 1;
}

static void *parse(const json_t *body, json_t **canonical, api_error_t *err)
{
    *canonical = NULL;
    json_t *c, *model = NULL;
    conn_req_t *r = api_request_new(body, members, sizeof *r, &c, err);
    if (!r)
        return NULL;
    if (!api_model_parse(body, "model", &r->model, &model, err))
        goto fail;
    const char *preset = json_string_value(json_object_get(model, "preset"));
    snprintf(r->preset, sizeof r->preset, "%s", preset ? preset : "");
    if (json_object_set_new(c, "model", model) != 0) {
        model = NULL;
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto fail;
    }
    model = NULL;
    if (!api_frame_parse(body, &r->model, API_FRAME_MIDDLE, &r->frame, c, err))
        goto fail;
    if (!api_get_bool(body, "derivatives", "", 0, &r->derivatives, err))
        goto fail;
    if (json_object_set_new(c, "derivatives", json_boolean(r->derivatives)) != 0) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto fail;
    }
    if (!api_get_bool(body, "metric", "", 0, &r->metric, err))
        goto fail;
    if (r->metric && json_object_set_new(c, "metric", json_true()) != 0) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto fail;
    }
    if (!parse_shapes(body, r, c, err))
        goto fail;
    *canonical = c;
    return r;
fail:
    json_decref(model);
    json_decref(c);
    free_req(r);
    return NULL;
}

/* A core failure at shape i: core names the shape "phi" and the frame's
 * inputs; anything else is the model's (a metric that is not positive
 * definite names nothing: the model). */
static void shape_error(api_error_t *err, const gd_error_t *ce, size_t i)
{
    char shape[API_FIELD_LEN];
    api_path_index(shape, sizeof shape, "/shapes", i);
    const api_arg_member_t args[] = {{"phi", shape}, API_FRAME_ARGS, {NULL, NULL}};
    api_error_from_core_at(err, ce, args, "/model");
}

/* Evaluate every shape into vals (derivative d of shape i at
 * vals[(d n + i) 6 + row 2 + col], d = 0 only or 0..2 with derivatives),
 * with "metric" G likewise into gvals[(d n + i) 4 + row 2 + col], and
 * return the answer's other members (model, frame, tolerances, version). */
static json_t *compute(const conn_req_t *r, const api_ctx_t *ctx, double *vals, double *gvals,
                       api_error_t *err)
{
    api_frame_t frame;
    if (!api_frame_resolve(&r->frame, &r->model, ctx, &frame, err)) {
        api_frame_release(&frame);
        return NULL;
    }
    int order = r->derivatives ? 1 : 0;
    int ok = 1;
    for (size_t i = 0; ok && i < r->n; i++) {
        if ((i & 1023) == 0 && ctx && ctx->budget) {
            gd_error_t be;
            gd_error_init(&be);
            char what[64];
            snprintf(what, sizeof what, "after %zu of %zu shapes", i, r->n);
            if (gd_budget_check(ctx->budget, what, &be) != GD_OK) {
                api_error_from_core(err, &be, "/shapes");
                ok = 0;
                break;
            }
            gd_budget_progress(ctx->budget, (double)i / (double)r->n, "evaluate");
        }
        gd_conn_t c;
        gd_error_t ce;
        gd_error_init(&ce);
        if (gd_connection_eval(&r->model, &frame.frame, r->shapes[i], order, &c, &ce) != GD_OK) {
            shape_error(err, &ce, i);
            ok = 0;
            break;
        }
        for (int d = 0; d <= 2 * order; d++)
            memcpy(vals + ((size_t)d * r->n + i) * 6, c.A[d], 6 * sizeof(double));
        if (r->metric) {
            gd_metric_t g;
            if (gd_metric_eval(&r->model, &frame.frame, r->shapes[i], order, &g, &ce) != GD_OK) {
                shape_error(err, &ce, i);
                ok = 0;
                break;
            }
            for (int d = 0; d <= 2 * order; d++)
                memcpy(gvals + ((size_t)d * r->n + i) * 4, g.G[d], 4 * sizeof(double));
        }
    }
    api_frame_release(&frame);
    if (!ok)
        return NULL;
    json_t *out = json_object();
    json_t *model = api_model_to_json(&r->model);
    if (model && r->preset[0])
        json_object_set_new(model, "preset", json_string(r->preset));
    json_t *tol = r->frame.name == API_FRAME_MINIMUM_PERTURBATION
                      ? json_pack("{s:s,s:s}", "method", "exact connection, grid-based frame",
                                  "note", "A in the middle frame is exact; beta and its "
                                          "derivatives come from the minimum-perturbation grid "
                                          "solve (frame_options.grid) and carry its accuracy")
                      : json_pack("{s:s,s:s}", "method", "exact",
                                  "note", "direct 3x3 solve; derivatives by Leibniz's rule "
                                          "and truncated Taylor arithmetic; exact up to "
                                          "double-precision rounding");
    ok = out && model && tol && json_object_set_new(out, "model", model) == 0 &&
         json_object_set_new(out, "frame", json_string(api_frame_name(r->frame.name))) == 0 &&
         json_object_set_new(out, "tolerances", tol) == 0 &&
         json_object_set_new(out, "version", json_string(CONNECTION_VERSION)) == 0;
    model = tol = NULL;
    if (ok && r->frame.name == API_FRAME_MINIMUM_PERTURBATION) {
        json_t *fo = api_frame_options_json(&r->frame);
        ok = fo && json_object_set_new(out, "frame_options", fo) == 0;
    }
    if (!ok) {
        json_decref(model);
        json_decref(tol);
        json_decref(out);
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    return out;
}

static json_t *matrices_json(const double *a, size_t n)
{
    json_t *list = json_array();
    for (size_t i = 0; list && i < n; i++) {
        json_t *m = json_array();
        for (int r = 0; m && r < 3; r++) {
            json_t *row = api_real_array(a + i * 6 + (size_t)r * 2, 2);
            if (!row || json_array_append_new(m, row) != 0) {
                json_decref(m);
                m = NULL;
            }
        }
        if (!m || json_array_append_new(list, m) != 0) {
            json_decref(list);
            return NULL;
        }
    }
    return list;
}

/* The metrics of n shapes as [[[G11, G12], [G21, G22]], ...]. */
static json_t *metrics_json(const double *g, size_t n)
{
    json_t *list = json_array();
    for (size_t i = 0; list && i < n; i++) {
        json_t *row0 = api_real_array(g + i * 4, 2), *row1 = api_real_array(g + i * 4 + 2, 2);
        json_t *m = row0 && row1 ? json_pack("[o, o]", row0, row1) : NULL;
        if (!m) {
            json_decref(row0);
            json_decref(row1);
        }
        if (!m || json_array_append_new(list, m) != 0) {
            json_decref(list);
            return NULL;
        }
    }
    return list;
}

/* vals and (with "metric") gvals for compute(); 0 when out of memory. */
static int alloc_values(const conn_req_t *r, double **vals, double **gvals, api_error_t *err)
{
    size_t nd = r->derivatives ? 3 : 1;
    *vals = malloc(r->n * nd * 6 * sizeof **vals);
    *gvals = r->metric ? malloc(r->n * nd * 4 * sizeof **gvals) : NULL;
    if (!*vals || (r->metric && !*gvals)) {
        free(*vals);
        free(*gvals);
        *vals = *gvals = NULL;
        return api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
    }
    return 1;
}

static const char *const metric_names[3] = {"G", "dG_dphi1", "dG_dphi2"};

static json_t *run(const void *vreq, const api_ctx_t *ctx, api_error_t *err)
{
    const conn_req_t *r = vreq;
    int nd = r->derivatives ? 3 : 1;
    double *vals, *gvals;
    if (!alloc_values(r, &vals, &gvals, err))
        return NULL;
    json_t *out = compute(r, ctx, vals, gvals, err);
    static const char *const names[3] = {"A", "dA_dphi1", "dA_dphi2"};
    for (int d = 0; out && d < nd; d++) {
        json_t *list = matrices_json(vals + (size_t)d * 6 * r->n, r->n);
        int ok = list && json_object_set_new(out, names[d], list) == 0;
        if (ok && r->metric) {
            json_t *glist = metrics_json(gvals + (size_t)d * 4 * r->n, r->n);
            ok = glist && json_object_set_new(out, metric_names[d], glist) == 0;
        }
        if (!ok) {
            /* api_real refuses non-finite numbers: never a NaN in a 200 */
            api_error_set(err, API_PROBLEM_INTERNAL, NULL, "non-finite or unencodable connection");
            json_decref(out);
            out = NULL;
        }
    }
    free(vals);
    free(gvals);
    return out;
}

/* ---- fast text encoding -------------------------------------------------
 * json_t for 60,000 reals and a dump of it cost ~10x the computation
 * (tests/bench/bench_connection.c).  This writes the same answer as text
 * directly, each number in its shortest round-trip form (api/json_text.h). */

/* "[[[a,b],...],...]": n matrices of rows x 2 reals each, row-major one
 * after the other; fails on a non-finite entry. */
static int text_matrices(api_text_t *t, const double *a, size_t n, int rows)
{
    /* a number takes at most API_DOUBLE_TEXT_MAX bytes, plus its separator;
     * the brackets and commas of one matrix at most 12 */
    if (api_text_reserve(t, n * ((size_t)rows * 2 * (API_DOUBLE_TEXT_MAX + 1) + 12) + 2) != 0)
        return 0;
    char *o = t->data + t->len;
    *o++ = '[';
    for (size_t i = 0; i < n; i++) {
        if (i)
            *o++ = ',';
        *o++ = '[';
        for (int r = 0; r < rows; r++) {
            if (r)
                *o++ = ',';
            *o++ = '[';
            for (int c = 0; c < 2; c++) {
                double v = a[(i * (size_t)rows + (size_t)r) * 2 + (size_t)c];
                if (!isfinite(v))
                    return 0;
                if (c)
                    *o++ = ',';
                o += api_format_double(v, o);
            }
            *o++ = ']';
        }
        *o++ = ']';
    }
    *o++ = ']';
    *o = '\0';
    t->len = (size_t)(o - t->data);
    return 1;
}

char *api_connection_run_text(const void *vreq, const api_ctx_t *ctx, size_t *len, api_error_t *err)
{
    const conn_req_t *r = vreq;
    int nd = r->derivatives ? 3 : 1;
    double *vals, *gvals;
    if (!alloc_values(r, &vals, &gvals, err))
        return NULL;
    json_t *head = compute(r, ctx, vals, gvals, err);
    api_text_t t;
    api_text_init(&t);
    int ok = head != NULL;
    size_t hl = 0;
    char *h = ok ? api_json_dump(head, &hl) : NULL;
    json_decref(head);
    if (ok && h)
        api_text_append(&t, h, hl - 1); /* without the closing brace */
    ok = ok && h && !t.failed;
    free(h);
    static const char *const names[3] = {",\"A\":", ",\"dA_dphi1\":", ",\"dA_dphi2\":"};
    for (int d = 0; ok && d < nd; d++) {
        api_text_puts(&t, names[d]);
        /* matrices of derivative d are vals[d * 6 n ...] */
        ok = text_matrices(&t, vals + (size_t)d * 6 * r->n, r->n, 3);
    }
    static const char *const gnames[3] = {",\"G\":", ",\"dG_dphi1\":", ",\"dG_dphi2\":"};
    for (int d = 0; ok && r->metric && d < nd; d++) {
        api_text_puts(&t, gnames[d]);
        ok = text_matrices(&t, gvals + (size_t)d * 4 * r->n, r->n, 2);
    }
    api_text_puts(&t, "}");
    ok = ok && !t.failed;
    free(vals);
    free(gvals);
    if (!ok) {
        if (err->status == 0)
            api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
        api_text_free(&t);
        return NULL;
    }
    char *text = api_text_finish(&t, len);
    if (!text)
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
    return text;
}

/* The answer as CSV: one row per shape, in request order: phi1, phi2, then
 * A_<r>_<k> (row r of x, y, theta; column k = 1, 2 for phi1, phi2), then
 * with derivatives dA_dphi1_<r>_<k> and dA_dphi2_<r>_<k>, then with metric
 * G_<i><j> and dG_dphi1_<i><j>, dG_dphi2_<i><j>.  The shapes are not in the
 * answer: they are read from the request. */
typedef struct {
    const char *member;    /* answer member: one 3x2 (A) or 2x2 (G) matrix per shape, and column prefix */
    int rows;              /* 3: x, y, theta rows named; 2: G's indices 1, 2 */
} matrix_col_t;

static int csv_table(const json_t *request, const json_t *ans, api_csv_t *csv)
{
    static const char *const xyz[] = {"x", "y", "theta"};
    static const matrix_col_t cols[] = {
        {"A", 3}, {"dA_dphi1", 3}, {"dA_dphi2", 3}, {"G", 2}, {"dG_dphi1", 2}, {"dG_dphi2", 2},
    };
    enum { NCOLS = sizeof cols / sizeof cols[0] };
    const json_t *m[NCOLS];
    const json_t *shapes = json_object_get(request, "shapes");
    size_t n = json_array_size(shapes);
    if (!json_is_array(shapes) || !json_is_array(json_object_get(ans, "A")))
        return -1;
    api_csv_text(csv, "phi1");
    api_csv_text(csv, "phi2");
    for (size_t k = 0; k < NCOLS; k++) {
        m[k] = json_object_get(ans, cols[k].member);
        if (!m[k])
            continue;
        if (json_array_size(m[k]) != n)
            return -1;
        for (int r = 0; r < cols[k].rows; r++)
            for (int c = 0; c < 2; c++) {
                char name[48];
                if (cols[k].rows == 3)
                    snprintf(name, sizeof name, "%s_%s_%d", cols[k].member, xyz[r], c + 1);
                else
                    snprintf(name, sizeof name, "%s_%d%d", cols[k].member, r + 1, c + 1);
                api_csv_text(csv, name);
            }
    }
    api_csv_end_row(csv);
    for (size_t i = 0; i < n; i++) {
        const json_t *s = json_array_get(shapes, i);
        if (api_csv_number(csv, json_array_get(s, 0)) != 0 ||
            api_csv_number(csv, json_array_get(s, 1)) != 0)
            return -1;
        for (size_t k = 0; k < NCOLS; k++) {
            if (!m[k])
                continue;
            const json_t *mat = json_array_get(m[k], i);
            for (int r = 0; r < cols[k].rows; r++)
                for (int c = 0; c < 2; c++)
                    if (api_csv_number(csv, json_array_get(json_array_get(mat, (size_t)r),
                                                           (size_t)c)) != 0)
                        return -1;
        }
        api_csv_end_row(csv);
    }
    return 0;
}

API_COMPUTE_ENDPOINT(connection, "/v1/connection", CONNECTION_VERSION,
                     .run_text = api_connection_run_text, .csv = csv_table);
