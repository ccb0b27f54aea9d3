/* POST /v1/height-functions: the paper's height functions H_x, H_y, H_theta
 * (components of DA, core/height.h) on a grid of shape space, with the
 * zero-level curves, their junctions and each closed curve's enclosed
 * integral (core/contour.h), in any frame (api/frame.h).
 *
 * height.<c>[j][i] is H_c at (phi1[i], phi2[j]): one inner array per phi2 row. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "contour.h"
#include "frame.h"
#include "height.h"
#include "minpert.h"
#include "encode.h"
#include "json_text.h"
#include "validate.h"

/* The answer cache keys on this: it carries the minimum-perturbation
 * algorithm version so a changed frame never serves stale answers. */
#define STR2(x) #x
#define STR(x) STR2(x)
#define VERSION "height-functions/2-minpert" STR(GD_MINPERT_VERSION)
#define DEFAULT_COUNT 101
/* Values in one answer: 1001 x 1001 for one component (3 x 8 bytes of JSON
 * text per value is ~24 MB); beyond it 413. */
#define MAX_VALUES (1001L * 1001L)

static const char *const comp_names[] = {"x", "y", "theta", NULL};

typedef struct {
    gd_model_t model;
    json_t *model_json;
    api_frame_req_t frame;
    gd_axis_t axis[2];
    unsigned components;
    int zero_level;
    double junction_tol;     /* < 0: relative default */
} hf_req_t;

static void free_req(void *p)
{
    hf_req_t *r = p;
    if (r)
        json_decref(r->model_json);
    free(r);
}

static int parse_axis(const json_t *grid, const char *name, double def_lo, double def_hi,
                      gd_axis_t *ax, api_error_t *err)
{
    char base[API_FIELD_LEN];
    api_path(base, sizeof base, "/grid", name);
    ax->from = def_lo;
    ax->to = def_hi;
    ax->count = DEFAULT_COUNT;
    const json_t *o = grid ? json_object_get(grid, name) : NULL;
    if (!o || json_is_null(o))
        return 1;
    static const char *const members[] = {"from", "to", "count", NULL};
    long count = DEFAULT_COUNT;
    if (!api_check_members(o, base, members, err) ||
        !api_get_number(o, "from", base, 0, -100, 100, &ax->from, err) ||
        !api_get_number(o, "to", base, 0, -100, 100, &ax->to, err) ||
        !api_get_int(o, "count", base, 0, 0, 1L << 40, &count, err))
        return 0;
    char path[API_FIELD_LEN];
    if (!(ax->from < ax->to)) {
        api_path(path, sizeof path, base, "to");
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path, "%s must be greater than from", path);
    }
    api_path(path, sizeof path, base, "count");
    if (count > GD_HEIGHT_MAX_COUNT)
        return api_error_set(err, API_PROBLEM_GRID_TOO_LARGE, path,
                             "%s is %ld; at most %d nodes per axis", path, count, GD_HEIGHT_MAX_COUNT);
    if (count < GD_HEIGHT_MIN_COUNT)
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path, "%s must be at least %d", path,
                             GD_HEIGHT_MIN_COUNT);
    ax->count = (int)count;
    return 1;
}

static void *parse(const json_t *body, json_t **canonical, api_error_t *err)
{
    *canonical = NULL;
    static const char *const members[] = {"model", "frame", "frame_options", "grid", "components",
                                          "zero_level", "junction_tolerance", NULL};
    json_t *canon;
    hf_req_t *r = api_request_new(body, members, sizeof *r, &canon, err);
    if (!r)
        return NULL;
    if (!api_model_parse(body, "model", &r->model, &r->model_json, err))
        goto fail;
    if (!api_frame_parse(body, &r->model, API_FRAME_MIDDLE, &r->frame, canon, err))
        goto fail;

    /* default grid: the frame's region, else the model's usual plotting box */
    double hw = r->model.desc->default_half_width;
    double def[2][2] = {{-hw, hw}, {-hw, hw}};
    if (r->frame.name == API_FRAME_MINIMUM_PERTURBATION)
        memcpy(def, r->frame.region, sizeof def);
    const json_t *grid = json_object_get(body, "grid");
    if (grid && json_is_null(grid))
        grid = NULL;
    if (grid) {
        static const char *const gm[] = {"phi1", "phi2", NULL};
        if (!api_check_members(grid, "/grid", gm, err))
            goto fail;
    }
    if (!parse_axis(grid, "phi1", def[0][0], def[0][1], &r->axis[0], err) ||
        !parse_axis(grid, "phi2", def[1][0], def[1][1], &r->axis[1], err))
        goto fail;
    if (r->frame.name == API_FRAME_MINIMUM_PERTURBATION)
        for (int d = 0; d < 2; d++) {
            double lo = r->frame.region[d][0], hi = r->frame.region[d][1];
            if (r->axis[d].from < lo - 1e-12 || r->axis[d].to > hi + 1e-12) {
                api_error_set(err, API_PROBLEM_OUTSIDE_FRAME_REGION, d ? "/grid/phi2" : "/grid/phi1",
                              "grid phi%d [%g, %g] leaves the minimum-perturbation region [%g, %g]; "
                              "widen frame_options.region or shrink the grid", d + 1,
                              r->axis[d].from, r->axis[d].to, lo, hi);
                goto fail;
            }
        }

    const json_t *comps = json_object_get(body, "components");
    if (comps && !json_is_null(comps)) {
        if (!json_is_array(comps) || json_array_size(comps) == 0) {
            api_error_set(err, API_PROBLEM_INVALID_FIELD, "/components",
                          "/components must be a non-empty array of \"x\", \"y\", \"theta\"");
            goto fail;
        }
        for (size_t k = 0; k < json_array_size(comps); k++) {
            const json_t *c = json_array_get(comps, k);
            char path[API_FIELD_LEN];
            api_path_index(path, sizeof path, "/components", k);
            int idx = -1;
            for (int q = 0; comp_names[q]; q++)
                if (json_is_string(c) && strcmp(json_string_value(c), comp_names[q]) == 0)
                    idx = q;
            if (idx < 0 || (r->components & (1u << idx))) {
                api_error_set(err, API_PROBLEM_INVALID_FIELD, path, idx < 0 ?
                              "%s must be \"x\", \"y\" or \"theta\"" : "%s repeats a component", path);
                goto fail;
            }
            r->components |= 1u << idx;
        }
    } else {
        r->components = 7;
    }
    int ncomp = (r->components & 1) + ((r->components >> 1) & 1) + ((r->components >> 2) & 1);
    if ((long)r->axis[0].count * r->axis[1].count * ncomp > MAX_VALUES) {
        api_error_set(err, API_PROBLEM_GRID_TOO_LARGE, "/grid",
                      "%d x %d nodes x %d components exceeds %ld values per answer",
                      r->axis[0].count, r->axis[1].count, ncomp, MAX_VALUES);
        goto fail;
    }
    r->zero_level = 1;
    if (!api_get_bool(body, "zero_level", "", 0, &r->zero_level, err))
        goto fail;
    r->junction_tol = -1;
    if (!api_get_number(body, "junction_tolerance", "", 0, 0, 1e300, &r->junction_tol, err))
        goto fail;

    json_t *cl = json_array();
    for (int q = 0; q < 3; q++)
        if (r->components & (1u << q))
            json_array_append_new(cl, json_string(comp_names[q]));
    json_t *g = json_pack("{s:{s:f,s:f,s:I},s:{s:f,s:f,s:I}}", "phi1", "from", r->axis[0].from,
                          "to", r->axis[0].to, "count", (json_int_t)r->axis[0].count, "phi2",
                          "from", r->axis[1].from, "to", r->axis[1].to, "count",
                          (json_int_t)r->axis[1].count);
    int ok = cl && g;
    ok = ok && json_object_set(canon, "model", r->model_json) == 0;
    ok = ok && json_object_set_new(canon, "grid", g) == 0;
    g = NULL;
    ok = ok && json_object_set_new(canon, "components", cl) == 0;
    cl = NULL;
    ok = ok && json_object_set_new(canon, "zero_level", json_boolean(r->zero_level)) == 0;
    if (r->junction_tol >= 0)
        ok = ok && json_object_set_new(canon, "junction_tolerance", json_real(r->junction_tol)) == 0;
    json_decref(cl);
    json_decref(g);
    if (!ok) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto fail;
    }
    *canonical = canon;
    return r;
fail:
    json_decref(canon);
    free_req(r);
    return NULL;
}

static json_t *axis_json(const gd_axis_t *a)
{
    json_t *arr = json_array();
    for (int i = 0; arr && i < a->count; i++)
        if (json_array_append_new(arr, json_real(gd_axis_node(a, i))) != 0) {
            json_decref(arr);
            return NULL;
        }
    return arr;
}

static json_t *grid_json(const double *H, const gd_axis_t axis[2])
{
    json_t *rows = json_array();
    for (int j = 0; rows && j < axis[1].count; j++) {
        json_t *row = api_real_array(H + (size_t)j * axis[0].count, (size_t)axis[0].count);
        if (!row || json_array_append_new(rows, row) != 0) {
            json_decref(rows);
            return NULL;
        }
    }
    return rows;
}

static json_t *zero_set_json(const gd_zero_set_t *z)
{
    json_t *curves = json_array(), *junctions = json_array();
    int ok = curves && junctions;
    for (size_t c = 0; ok && c < z->ncurves; c++) {
        const gd_curve_t *cv = &z->curves[c];
        json_t *pts = json_array();
        for (size_t k = 0; pts && k < cv->npoints; k++) {
            json_t *p = api_real_array(cv->points[k], 2);
            if (!p || json_array_append_new(pts, p) != 0) {
                json_decref(pts);
                pts = NULL;
            }
        }
        json_t *integral = cv->has_integral ? api_real(cv->integral) : json_null();
        json_t *o = pts && integral ? json_pack("{s:o,s:b,s:o}", "points", pts, "closed",
                                                cv->closed, "integral", integral) : NULL;
        if (!o) {
            json_decref(pts);
            json_decref(integral);
            ok = 0;
        } else {
            ok = json_array_append_new(curves, o) == 0;
        }
    }
    for (size_t k = 0; ok && k < z->njunctions; k++) {
        const gd_junction_t *J = &z->junctions[k];
        json_t *phi = api_real_array(J->phi, 2), *eig = api_real_array(J->eig, 2);
        json_t *v = api_real(J->value);
        json_t *o = phi && eig && v ? json_pack("{s:o,s:o,s:o}", "phi", phi, "value", v,
                                                "hessian_eigenvalues", eig) : NULL;
        if (!o) {
            json_decref(phi);
            json_decref(eig);
            json_decref(v);
            ok = 0;
        } else {
            ok = json_array_append_new(junctions, o) == 0;
        }
    }
    json_t *out = ok ? json_pack("{s:o,s:o}", "curves", curves, "junctions", junctions) : NULL;
    if (!out) {
        json_decref(curves);
        json_decref(junctions);
    }
    return out;
}

/* The grid's values written straight into the answer text (the run_text
 * path): {"x": [[...], ...], ...} in the order the json_t path uses, each
 * row's numbers written into one reserved stretch, the budget checked every
 * few rows so that a deadline ends the encoding too. */
typedef struct {
    const gd_height_grid_t *grid;
    const gd_budget_t *budget;
    api_error_t *err;
} height_text_t;

#define ENCODE_CHECK_ROWS 16

static int write_height(api_text_t *t, const void *data)
{
    const height_text_t *h = data;
    const gd_height_grid_t *g = h->grid;
    size_t nx = (size_t)g->axis[0].count, ny = (size_t)g->axis[1].count;
    api_text_append(t, "{", 1);
    int first = 1;
    for (int c = 0; c < 3; c++) {
        if (!g->H[c])
            continue;
        if (!first)
            api_text_append(t, ",", 1);
        first = 0;
        api_text_string(t, comp_names[c], strlen(comp_names[c]));
        api_text_append(t, ":[", 2);
        for (size_t j = 0; j < ny; j++) {
            if (j % ENCODE_CHECK_ROWS == 0) {
                gd_error_t ge;
                gd_error_init(&ge);
                if (gd_budget_check(h->budget, "encoding height functions", &ge) != GD_OK) {
                    api_error_from_core(h->err, &ge, NULL);
                    return 0;
                }
            }
            if (api_text_reserve(t, nx * (API_DOUBLE_TEXT_MAX + 1) + 4) != 0)
                return 0;
            char *o = t->data + t->len;
            if (j)
                *o++ = ',';
            *o++ = '[';
            const double *row = g->H[c] + j * nx;
            for (size_t i = 0; i < nx; i++) {
                if (!isfinite(row[i])) {
                    api_error_set(h->err, API_PROBLEM_INTERNAL, NULL,
                                  "could not encode the answer (non-finite value?)");
                    return 0;
                }
                if (i)
                    *o++ = ',';
                o += api_format_double(row[i], o);
            }
            *o++ = ']';
            *o = '\0';
            t->len = (size_t)(o - t->data);
        }
        api_text_append(t, "]", 1);
    }
    api_text_append(t, "}", 1);
    return !t->failed;
}

/* The answer.  With height_at (the run_text path) "height" is that
 * placeholder and the grid is handed to the caller in *grid_out to be
 * written by write_height; without it the grid goes into json_t. */
static json_t *run_answer(const void *p, const api_ctx_t *ctx, json_t *height_at,
                          gd_height_grid_t *grid_out, api_error_t *err)
{
    const hf_req_t *r = p;
    api_frame_t fr;
    if (!api_frame_resolve(&r->frame, &r->model, ctx, &fr, err))
        return NULL;
    gd_error_t ge;
    gd_error_init(&ge);
    /* the grid, then (when asked) one zero set per component, in spans */
    const gd_budget_t *budget = ctx ? ctx->budget : NULL;
    int nzl = 0;
    for (int c = 0; c < 3; c++)
        nzl += r->zero_level && (r->components & (1u << c));
    double grid_share = nzl ? 0.5 : 1.0;
    gd_budget_t span = gd_budget_span(budget, 0.0, grid_share);
    gd_height_grid_t grid;
    json_t *ans = NULL, *height = NULL, *zl = NULL, *tol_abs = NULL;
    gd_status_t st = gd_height_grid(&r->model, &fr.frame, r->axis, r->components, &span, &grid,
                                    &ge);
    if (st != GD_OK) {
        /* a value that cannot be computed is a node of the requested grid */
        static const api_arg_member_t args[] = {{"axis", "/grid"}, {"components", "/components"},
                                                API_FRAME_ARGS, {NULL, NULL}};
        api_error_from_core_at(err, &ge, args, "/grid");
        api_frame_release(&fr);
        return NULL;
    }
    int ok = 1;
    height = height_at ? json_incref(height_at) : json_object();
    zl = r->zero_level ? json_object() : NULL;
    tol_abs = json_object();
    ok = height && tol_abs && (!r->zero_level || zl);
    for (int c = 0, k = 0; ok && c < 3; c++) {
        if (!grid.H[c])
            continue;
        if (!height_at) {
            json_t *g = grid_json(grid.H[c], r->axis);
            ok = g && json_object_set_new(height, comp_names[c], g) == 0;
        }
        if (!ok || !r->zero_level)
            continue;
        gd_height_fn_t hfn = {.model = &r->model, .frame = &fr.frame, .component = c};
        span = gd_budget_span(budget, grid_share + (1 - grid_share) * k / nzl,
                              grid_share + (1 - grid_share) * (k + 1) / nzl);
        k++;
        gd_contour_opts_t o = {.fn = gd_height_point, .data = &hfn,
                               .junction_tol = r->junction_tol, .budget = &span};
        gd_zero_set_t z;
        st = gd_zero_level(grid.H[c], r->axis, &o, &z, &ge);
        if (st != GD_OK) {
            static const api_arg_member_t args[] = {{"grid", "/grid"}, API_FRAME_ARGS,
                                                    {NULL, NULL}};
            api_error_from_core_at(err, &ge, args, "/zero_level");
            ok = 0;
            break;
        }
        json_t *zj = zero_set_json(&z);
        ok = zj && json_object_set_new(zl, comp_names[c], zj) == 0 &&
             json_object_set_new(tol_abs, comp_names[c], json_real(z.junction_tol)) == 0;
        gd_zero_set_free(&z);
    }
    if (!ok)
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
    if (ok) {
        json_t *tol = json_pack("{s:o,s:f,s:f,s:s}", "junction_abs", tol_abs,
                                "junction_rel_default", GD_JUNCTION_TOL_REL,
                                "vertex_edge_tol", 1e-13, "integral_rule",
                                "O(h^4): cubic rule on grid values inside, degree-5 rule on polygon-clipped cells");
        tol_abs = NULL;
        ans = tol ? json_pack("{s:O,s:s,s:o,s:o,s:o,s:o,s:s}", "model", r->model_json, "frame",
                              api_frame_name(r->frame.name), "phi1", axis_json(&r->axis[0]),
                              "phi2", axis_json(&r->axis[1]), "height", height, "tolerances", tol,
                              "version", VERSION) : NULL;
        height = NULL;
        if (ans && r->frame.name == API_FRAME_MINIMUM_PERTURBATION) {
            json_t *fo = api_frame_options_json(&r->frame);
            if (!fo || json_object_set_new(ans, "frame_options", fo) != 0) {
                json_decref(ans);
                ans = NULL;
            }
        }
        if (ans && zl) {
            if (json_object_set_new(ans, "zero_level", zl) != 0) {
                json_decref(ans);
                ans = NULL;
            }
            zl = NULL;
        }
        if (!ans)
            api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
    }
    json_decref(height);
    json_decref(zl);
    json_decref(tol_abs);
    if (ans && grid_out)
        *grid_out = grid;
    else
        gd_height_grid_free(&grid);
    api_frame_release(&fr);
    return ans;
}

static json_t *run(const void *p, const api_ctx_t *ctx, api_error_t *err)
{
    return run_answer(p, ctx, NULL, NULL, err);
}

/* The same answer as run(), byte for byte, without json_t for the grid:
 * a 201 x 201 three-component grid is 121,203 numbers, 2.5 MB of text. */
static char *run_text(const void *p, const api_ctx_t *ctx, size_t *len, api_error_t *err)
{
    json_t *height_at = json_object();
    if (!height_at) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    gd_height_grid_t grid;
    memset(&grid, 0, sizeof grid);
    json_t *ans = run_answer(p, ctx, height_at, &grid, err);
    char *text = NULL;
    if (ans) {
        api_text_t t;
        api_text_init(&t);
        size_t nx = (size_t)grid.axis[0].count, ny = (size_t)grid.axis[1].count, nc = 0;
        for (int c = 0; c < 3; c++)
            nc += grid.H[c] != NULL;
        /* room for the grid's and the axes' text at their longest (about 21
         * bytes a number are used; pages never written are never touched),
         * so the rows' reserves never move the 2.5 MB already written */
        api_text_reserve(&t, (nc * nx * ny + nx + ny) * (API_DOUBLE_TEXT_MAX + 1) +
                                 4 * nc * ny + 4096);
        height_text_t h = {&grid, ctx ? ctx->budget : NULL, err};
        api_text_splice_t sp = {height_at, write_height, &h};
        int ok = api_text_json_splice(&t, ans, &sp, 1);
        if (ok)
            text = api_text_finish(&t, len);
        else
            api_text_free(&t);
        if (!text && err->status == 0)
            api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
    }
    json_decref(ans);
    json_decref(height_at);
    gd_height_grid_free(&grid);
    return text;
}

/* The answer as CSV: api/csv_height_functions.c. */
int api_height_functions_csv(const json_t *request, const json_t *ans, api_csv_t *csv);
API_COMPUTE_ENDPOINT(height_functions, "/v1/height-functions", VERSION, .run_text = run_text,
                     .csv = api_height_functions_csv);
