/* POST /v1/sweep: net displacement against amplitude for a circle or
 * square family (the paper's Fig. 2), with the exact x's extrema and zero
 * crossings refined beyond the grid (core/sweep.h).
 *
 * {"model", "frame", "frame_options", "family": "circle"|"square",
 *  "direction": "ccw", "center": [c1, c2], "phase": pi/4 (circles),
 *  "amplitudes": {"from", "to", "count"}, "methods": ["exact"], "tolerance"}
 * -> {"amplitude": [...], "exact": {"x": [...], "y": [...], "theta": [...]},
 *     "bvi"/"cbvi" likewise when asked, "extrema": [{"amplitude", "x", "kind"}],
 *     "zero_crossings": [...], plus the request echo and "version"}
 * As CSV (Accept: text/csv; see csv_table): one row per amplitude. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "displacement_options.h"
#include "frame.h"
#include "gait_json.h"
#include "sweep.h"
#include "encode.h"
#include "validate.h"

#define SWEEP_VERSION "sweep-5"

static const char *const members[] = {"model", "frame", "frame_options", "family", "direction",
                                      "center", "phase", "amplitudes", "methods", "tolerance",
                                      NULL};
static const char *const amplitude_members[] = {"from", "to", "count", NULL};
static const char *const families[] = {"circle", "square", NULL};
static const char *const directions[] = {"ccw", "cw", NULL};
/* The arguments of the family's gaits and of gd_sweep_run, and the members
 * they come from. */
static const api_arg_member_t sweep_args[] = {
    {"family", "/family"},        {"direction", "/direction"}, {"center", "/center"},
    {"phase", "/phase"},          {"count", "/amplitudes/count"}, {"from", "/amplitudes/from"},
    {"to", "/amplitudes/to"},     API_FRAME_ARGS,              {NULL, NULL}};

typedef struct {
    gd_model_t model;
    json_t *model_json;
    api_frame_req_t frame;
    json_t *frame_options;       /* canonical frame_options (minimum_perturbation), or NULL */
    gd_sweep_req_t sweep;
} sweep_req_t;

static void free_req(void *p)
{
    sweep_req_t *r = p;
    if (r) {
        json_decref(r->model_json);
        json_decref(r->frame_options);
    }
    free(r);
}

static json_t *echo(const sweep_req_t *r)
{
    const gd_sweep_req_t *s = &r->sweep;
    json_t *o = json_pack("{s:O, s:s, s:s, s:s, s:[f, f], s:{s:f, s:f, s:I}, s:o, s:o}",
                          "model", r->model_json, "frame", api_frame_name(r->frame.name),
                          "family", families[s->family], "direction", directions[s->direction],
                          "center", s->center[0], s->center[1], "amplitudes", "from", s->from,
                          "to", s->to, "count", (json_int_t)s->count,
                          "methods", api_methods_json(s->methods),
                          "tolerance", api_displacement_tolerance_json(&s->tol));
    if (o && r->frame_options && json_object_set(o, "frame_options", r->frame_options) != 0) {
        json_decref(o);
        return NULL;
    }
    if (o && s->family == GD_FAMILY_CIRCLE && json_object_set_new(o, "phase", json_real(s->phase)) != 0) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static void *parse(const json_t *body, json_t **canonical, api_error_t *err)
{
    *canonical = NULL;
    if (!api_check_members(body, "", members, err))
        return NULL;
    sweep_req_t *r = calloc(1, sizeof *r);
    if (!r) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    gd_sweep_req_t *s = &r->sweep;
    int family = 0, dir = 0;
    long count = 0;
    s->phase = API_GAIT_DEFAULT_PHASE;
    const json_t *amps = json_object_get(body, "amplitudes");
    json_t *frame_c = json_object();
    if (!frame_c ||
        !api_model_parse(body, "model", &r->model, &r->model_json, err) ||
        !api_frame_parse(body, &r->model, API_FRAME_MIDDLE, &r->frame, frame_c, err) ||
        !api_get_enum(body, "family", "", 1, families, &family, err) ||
        !api_get_enum(body, "direction", "", 0, directions, &dir, err) ||
        !api_get_vec(body, "center", "", 0, 2, s->center, err) ||
        !api_get_number(body, "phase", "", 0, -1000, 1000, &s->phase, err))
        goto fail;
    if (family == GD_FAMILY_SQUARE && json_object_get(body, "phase") &&
        !json_is_null(json_object_get(body, "phase"))) {
        api_error_set(err, API_PROBLEM_INVALID_FIELD, "/phase",
                      "/phase applies to circles only; squares start at their first corner");
        goto fail;
    }
    if (!amps || json_is_null(amps)) {
        api_error_set(err, API_PROBLEM_MISSING_FIELD, "/amplitudes",
                      "\"amplitudes\" is required: {\"from\", \"to\", \"count\"}");
        goto fail;
    }
    if (!api_check_members(amps, "/amplitudes", amplitude_members, err) ||
        !api_get_number(amps, "from", "/amplitudes", 1, 0, GD_GAIT_MAX_ABS_PHI, &s->from, err) ||
        !api_get_number(amps, "to", "/amplitudes", 1, 0, GD_GAIT_MAX_ABS_PHI, &s->to, err) ||
        !api_get_int(amps, "count", "/amplitudes", 1, 1, GD_SWEEP_MAX_COUNT, &count, err) ||
        !api_displacement_parse_methods(body, GD_METHOD_EXACT, &s->methods, err) ||
        !api_displacement_parse_tolerance(body, &s->tol, err))
        goto fail;
    if (!(s->from > 0)) {
        api_error_set(err, API_PROBLEM_OUT_OF_RANGE, "/amplitudes/from",
                      "/amplitudes/from must be positive (zero amplitude is no gait)");
        goto fail;
    }
    if (!(s->to > 0)) {
        api_error_set(err, API_PROBLEM_OUT_OF_RANGE, "/amplitudes/to",
                      "/amplitudes/to must be positive (zero amplitude is no gait)");
        goto fail;
    }
    /* A reversed range is refused rather than reversed: the series, its
     * extrema and zero crossings are in increasing amplitude, and an answer
     * ordered otherwise than asked would need its own reading. */
    if (s->from > s->to) {
        api_error_set(err, API_PROBLEM_INVALID_FIELD, "/amplitudes/from",
                      "/amplitudes/from (%g) is above /amplitudes/to (%g): amplitudes are swept "
                      "upward; swap them", s->from, s->to);
        goto fail;
    }
    if (count > 1 && s->from == s->to) {
        api_error_set(err, API_PROBLEM_INVALID_FIELD, "/amplitudes/to",
                      "/amplitudes/to must differ from /amplitudes/from when count > 1");
        goto fail;
    }
    s->family = (gd_family_t)family;
    s->direction = (gd_direction_t)dir;
    s->count = (size_t)count;
    s->methods |= GD_METHOD_EXACT;   /* extrema and zero crossings are of the exact x */
    /* the first and last members must be valid gaits (centre + amplitude limits) */
    for (int k = 0; k < 2; k++) {
        gd_gait_t g;
        gd_error_t ce;
        gd_error_init(&ce);
        if (gd_family_gait(s->family, k ? s->to : s->from, s->center, s->phase, s->direction, &g,
                           &ce) != GD_OK) {
            char path[API_FIELD_LEN];
            api_core_member(path, &ce, sweep_args, k ? "/amplitudes/to" : "/amplitudes/from");
            api_error_set(err, API_PROBLEM_INVALID_FIELD, path, "%s", ce.text);
            goto fail;
        }
        gd_gait_free(&g);
    }
    r->frame_options = json_incref(json_object_get(frame_c, "frame_options"));
    json_t *c = echo(r);
    if (!c || json_object_update(c, frame_c) != 0) {
        json_decref(c);
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto fail;
    }
    json_decref(frame_c);
    *canonical = c;
    return r;
fail:
    json_decref(frame_c);
    free_req(r);
    return NULL;
}

static json_t *series_json(double *const v[3], size_t n)
{
    return api_xytheta_json(api_real_array(v[0], n), api_real_array(v[1], n),
                            api_real_array(v[2], n));
}

static json_t *run(const void *req, const api_ctx_t *ctx, api_error_t *err)
{
    const sweep_req_t *r = req;
    api_frame_t fr;
    if (!api_frame_resolve(&r->frame, &r->model, ctx, &fr, err))
        return NULL;
    gd_error_t ce;
    gd_error_init(&ce);
    gd_sweep_result_t res;
    json_t *out = NULL;
    if (gd_sweep_run(&r->model, &fr.frame, &r->sweep, ctx ? ctx->budget : NULL, &res, &ce) !=
        GD_OK) {
        /* a failed integration belongs to the swept family: name it */
        api_error_from_core_at(err, &ce, sweep_args, "/amplitudes");
        api_frame_release(&fr);
        return NULL;
    }
    out = echo(r);
    if (!out || !api_put(out, "version", json_string(SWEEP_VERSION), err) ||
        !api_put(out, "amplitude", api_real_array(res.amplitude, res.count), err) ||
        !api_put(out, "exact", series_json(res.exact, res.count), err) ||
        ((r->sweep.methods & GD_METHOD_BVI) && !api_put(out, "bvi", series_json(res.bvi, res.count), err)) ||
        ((r->sweep.methods & GD_METHOD_CBVI) && !api_put(out, "cbvi", series_json(res.cbvi, res.count), err)) ||
        !api_put(out, "zero_crossings", api_real_array(res.zeros, res.nzeros), err))
        goto fail;
    json_t *ex = json_array();
    if (!api_put(out, "extrema", ex, err))
        goto fail;
    for (size_t i = 0; i < res.nextrema; i++) {
        json_t *a = api_real(res.extrema[i].amplitude), *x = api_real(res.extrema[i].x);
        if (!a || !x) {
            json_decref(a);
            json_decref(x);
            api_error_set(err, API_PROBLEM_INTERNAL, NULL, "non-finite extremum");
            goto fail;
        }
        if (json_array_append_new(ex, json_pack("{s:o, s:o, s:s}", "amplitude", a, "x", x, "kind",
                                                res.extrema[i].kind > 0 ? "max" : "min")) != 0) {
            api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
            goto fail;
        }
    }
    goto done;
fail:
    json_decref(out);
    out = NULL;
done:
    gd_sweep_result_free(&res);
    api_frame_release(&fr);
    return out;
}

/* The answer as CSV: one row per amplitude, the columns amplitude, then for
 * each method answered (exact, bvi, cbvi) <method>_x, <method>_y,
 * <method>_theta. */
static int csv_table(const json_t *request, const json_t *ans, api_csv_t *csv)
{
    static const char *const methods[] = {"exact", "bvi", "cbvi"};
    static const char *const xyz[] = {"x", "y", "theta"};
    const json_t *amp = json_object_get(ans, "amplitude");
    if (!json_is_array(amp))
        return -1;
    size_t n = json_array_size(amp);
    const json_t *series[3][3];
    int have[3];
    api_csv_text(csv, "amplitude");
    for (int m = 0; m < 3; m++) {
        const json_t *o = json_object_get(ans, methods[m]);
        have[m] = json_is_object(o);
        for (int c = 0; have[m] && c < 3; c++) {
            series[m][c] = json_object_get(o, xyz[c]);
            if (json_array_size(series[m][c]) != n)
                return -1;
            char name[32];
            snprintf(name, sizeof name, "%s_%s", methods[m], xyz[c]);
            api_csv_text(csv, name);
        }
    }
    api_csv_end_row(csv);
    for (size_t i = 0; i < n; i++) {
        if (api_csv_number(csv, json_array_get(amp, i)) != 0)
            return -1;
        for (int m = 0; m < 3; m++)
            for (int c = 0; have[m] && c < 3; c++)
                if (api_csv_number(csv, json_array_get(series[m][c], i)) != 0)
                    return -1;
        api_csv_end_row(csv);
    }
    return 0;
}

API_COMPUTE_ENDPOINT(sweep, "/v1/sweep", SWEEP_VERSION, .csv = csv_table);
