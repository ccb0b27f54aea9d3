/* POST /v1/displacement: net displacement of one gait cycle, exact / BVI /
 * cBVI in a chosen body frame (core/displacement.h), with each
 * approximation's difference from the exact result and, on request, the
 * trajectory for plotting.
 *
 * {"model", "frame", "frame_options", "gait", "methods": ["exact","bvi","cbvi"],
 *  "tolerance": {"rtol", "atol"}, "samples": n, "costs": false, "period": 1}
 * -> {"exact": {"x","y","theta"}, "bvi": {...}, "cbvi": {...},
 *     "error": {"bvi": {...}, "cbvi": {...}}, "samples": [...],
 *     "costs": {"metric_length", "coordinate_length", "efficiency",
 *               "energy_per_cycle" | "kinetic_action": {"period", "value", "time_law"}},
 *     "model", "frame", "gait", "methods", "tolerance", "stats", "version"}
 * "costs" (core/costs.h) enters the cache key, with its period, only when
 * true, so answers without it keep their keys; "period" without "costs" is
 * a 422 (it would otherwise be silently ignored). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "costs.h"
#include "displacement.h"
#include "displacement_options.h"
#include "frame.h"
#include "gait_json.h"
#include "encode.h"
#include "json_text.h"
#include "validate.h"

#define DISPLACEMENT_VERSION "displacement-7"

static const char *const members[] = {"model", "frame", "frame_options", "gait", "methods",
                                      "tolerance", "samples", "costs", "period", NULL};
static const char *const tolerance_members[] = {"rtol", "atol", NULL};

typedef struct {
    gd_model_t model;
    json_t *model_json;
    api_frame_req_t frame;
    json_t *frame_options;       /* canonical frame_options (minimum_perturbation), or NULL */
    gd_gait_t gait;
    json_t *gait_json;
    unsigned methods;            /* bit i = api_method_names[i] */
    gd_disp_tol_t tol;
    long samples;
    int costs;                   /* also the costs of the gait */
    double period;               /* of the cycle, for the least energy or action */
} disp_req_t;

static void free_req(void *p)
{
    disp_req_t *r = p;
    if (!r)
        return;
    json_decref(r->model_json);
    json_decref(r->frame_options);
    json_decref(r->gait_json);
    gd_gait_free(&r->gait);
    free(r);
}

int api_displacement_parse_methods(const json_t *body, unsigned dflt, unsigned *out,
                                   api_error_t *err)
{
    const json_t *m = json_object_get(body, "methods");
    *out = dflt;
    if (!m || json_is_null(m))
        return 1;
    if (!json_is_array(m) || json_array_size(m) == 0)
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, "/methods",
                             "/methods must be a non-empty array of \"exact\", \"bvi\", \"cbvi\"");
    *out = 0;
    for (size_t i = 0; i < json_array_size(m); i++) {
        const json_t *v = json_array_get(m, i);
        char path[API_FIELD_LEN];
        api_path_index(path, sizeof path, "/methods", i);
        int found = -1;
        for (int k = 0; api_method_names[k]; k++)
            if (json_is_string(v) && strcmp(json_string_value(v), api_method_names[k]) == 0)
                found = k;
        if (found < 0)
            return api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                                 "%s must be one of \"exact\", \"bvi\", \"cbvi\"", path);
        *out |= 1u << found;
    }
    return 1;
}

int api_displacement_parse_tolerance(const json_t *body, gd_disp_tol_t *tol, api_error_t *err)
{
    gd_disp_tol_t t;
    gd_disp_tol_default(&t);
    const json_t *o = json_object_get(body, "tolerance");
    if (o && !json_is_null(o)) {
        if (!api_check_members(o, "/tolerance", tolerance_members, err) ||
            !api_get_number(o, "rtol", "/tolerance", 0, 0, GD_DISP_RTOL_MAX, &t.rtol, err) ||
            !api_get_number(o, "atol", "/tolerance", 0, 0, GD_DISP_ATOL_MAX, &t.atol, err))
            return 0;
        if (!(t.rtol > 0))
            return api_error_set(err, API_PROBLEM_OUT_OF_RANGE, "/tolerance/rtol",
                                 "/tolerance/rtol must be positive");
        if (!(t.atol > 0))
            return api_error_set(err, API_PROBLEM_OUT_OF_RANGE, "/tolerance/atol",
                                 "/tolerance/atol must be positive");
    }
    gd_disp_tol_effective(&t, tol);
    return 1;
}

json_t *api_displacement_tolerance_json(const gd_disp_tol_t *tol)
{
    return json_pack("{s:f, s:f, s:I, s:f, s:f}", "rtol", tol->rtol, "atol", tol->atol,
                     "max_steps", (json_int_t)tol->max_steps, "rtol_floor", GD_DISP_RTOL_FLOOR,
                     "atol_floor", GD_DISP_ATOL_FLOOR);
}

/* "costs" and "period"; into the canonical request only with costs. */
static int parse_costs(const json_t *body, disp_req_t *r, json_t *canonical, api_error_t *err)
{
    r->period = 1;
    if (!api_get_bool(body, "costs", "", 0, &r->costs, err) ||
        !api_get_number(body, "period", "", 0, GD_COSTS_PERIOD_MIN, GD_COSTS_PERIOD_MAX,
                        &r->period, err))
        return 0;
    const json_t *p = json_object_get(body, "period");
    if (!r->costs && p && !json_is_null(p))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, "/period",
                             "/period applies only with \"costs\": true");
    if (r->costs && (json_object_set_new(canonical, "costs", json_true()) != 0 ||
                     json_object_set_new(canonical, "period", json_real(r->period)) != 0))
        return api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
    return 1;
}

static void *parse(const json_t *body, json_t **canonical, api_error_t *err)
{
    *canonical = NULL;
    json_t *c;
    disp_req_t *r = api_request_new(body, members, sizeof *r, &c, err);
    if (!r)
        return NULL;
    if (!api_model_parse(body, "model", &r->model, &r->model_json, err) ||
        !api_frame_parse(body, &r->model, API_FRAME_MIDDLE, &r->frame, c, err) ||
        !api_gait_parse(body, "gait", &r->gait, &r->gait_json, err) ||
        !api_displacement_parse_methods(body, 7u, &r->methods, err) ||
        !api_displacement_parse_tolerance(body, &r->tol, err) ||
        !api_get_int(body, "samples", "", 0, 0, GD_DISP_MAX_SAMPLES, &r->samples, err))
        goto fail;
    r->frame_options = json_incref(json_object_get(c, "frame_options"));
    if (r->samples == 1) {
        api_error_set(err, API_PROBLEM_OUT_OF_RANGE, "/samples",
                      "/samples must be 0 (none) or at least 2");
        goto fail;
    }
    if (!parse_costs(body, r, c, err))
        goto fail;
    if (json_object_set(c, "model", r->model_json) != 0 ||
        json_object_set(c, "gait", r->gait_json) != 0 ||
        json_object_set_new(c, "methods", api_methods_json(r->methods)) != 0 ||
        json_object_set_new(c, "tolerance", api_displacement_tolerance_json(&r->tol)) != 0 ||
        json_object_set_new(c, "samples", json_integer(r->samples)) != 0) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto fail;
    }
    *canonical = c;
    return r;
fail:
    json_decref(c);
    free_req(r);
    return NULL;
}

/* A failed cost computation: a metric that is not positive definite is the
 * model's fault, anything else the gait's. */
static void costs_error(api_error_t *err, const gd_error_t *ce)
{
    static const api_arg_member_t args[] = {{"gait", "/gait"}, {"phi", "/gait"},
                                            {"period", "/period"}, API_FRAME_ARGS, {NULL, NULL}};
    int models = ce->status == GD_ESINGULAR || ce->status == GD_EINVAL;
    api_error_from_core_at(err, ce, args, models ? "/model" : "/gait");
}

/* The member of the least cost: what phidot^T G phidot means for the model
 * decides between energy (dissipation) and action (kinetic energy). */
static const char *least_cost_name(gd_metric_meaning_t meaning)
{
    return meaning == GD_METRIC_DISSIPATION_POWER ? "energy_per_cycle" : "kinetic_action";
}

/* "costs" of the answer; ex is the exact displacement in the request's frame. */
static json_t *costs_json(const disp_req_t *r, const api_frame_t *fr, const double ex[3],
                          const gd_budget_t *budget, api_error_t *err)
{
    size_t n = r->samples >= 2 ? (size_t)r->samples : GD_COSTS_TIME_LAW_POINTS;
    double (*law)[2] = malloc(n * sizeof *law);
    if (!law) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    gd_costs_t c;
    gd_error_t ce;
    gd_error_init(&ce);
    json_t *out = NULL, *tl;
    if (gd_costs_of_gait(&r->model, &fr->frame, &r->gait, ex, &r->tol, r->period, n, law,
                         budget, &c, &ce) != GD_OK) {
        costs_error(err, &ce);
        goto done;
    }
    tl = json_array();
    for (size_t i = 0; tl && i < n; i++)
        if (json_array_append_new(tl, api_real_array(law[i], 2)) != 0) {
            json_decref(tl);
            tl = NULL;
        }
    /* json_object_set keeps its own references: every piece is released
     * below whatever happened */
    json_t *least = json_object(), *pv = api_real(c.period), *vv = api_real(c.least);
    int ok = least && pv && vv && tl && json_object_set(least, "period", pv) == 0 &&
             json_object_set(least, "value", vv) == 0 &&
             json_object_set(least, "time_law", tl) == 0;
    json_decref(pv);
    json_decref(vv);
    json_decref(tl);
    out = json_object();
    json_t *ml = api_real(c.metric_length), *cl = api_real(c.coordinate_length),
           *ef = api_real(c.efficiency);
    ok = ok && out && ml && cl && ef && json_object_set(out, "metric_length", ml) == 0 &&
         json_object_set(out, "coordinate_length", cl) == 0 &&
         json_object_set(out, "efficiency", ef) == 0 &&
         json_object_set(out, least_cost_name(c.meaning), least) == 0;
    json_decref(ml);
    json_decref(cl);
    json_decref(ef);
    json_decref(least);
    if (!ok) {
        json_decref(out);
        out = NULL;
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "cannot encode the costs (non-finite value?)");
    }
done:
    free(law);
    return out;
}

/* The answer.  With samples_at (the run_text path) "samples" is that
 * placeholder and the samples are handed to the caller in *samples_out, to
 * be written by write_samples; without it they go into json_t. */
static json_t *run_answer(const void *req, const api_ctx_t *ctx, json_t *samples_at,
                          gd_disp_sample_t **samples_out, api_error_t *err)
{
    const disp_req_t *r = req;
    api_frame_t fr;
    if (!api_frame_resolve(&r->frame, &r->model, ctx, &fr, err))
        return NULL;
    gd_error_t ce;
    gd_error_init(&ce);
    /* one span per method asked for, in the order they run */
    const gd_budget_t *budget = ctx ? ctx->budget : NULL;
    int want_exact = (r->methods & 1u) || r->samples > 0 || r->costs;
    int nsteps = want_exact + !!(r->methods & 2u) + !!(r->methods & 4u) + !!r->costs, step = 0;
    gd_budget_t span;
    double ex[3] = {0}, bvi[3] = {0}, cb[3] = {0}, twist[3] = {0};
    gd_disp_stats_t stats = {0, 0, 0};
    gd_disp_sample_t *samples = NULL;
    json_t *out = NULL;
    gd_status_t st = GD_OK;
    if (r->samples > 0 && !(samples = calloc((size_t)r->samples, sizeof *samples))) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto done;
    }
    if (r->costs) {
        /* a model whose metric is not positive definite fails here, named,
         * before any integration */
        double phi0[2];
        gd_metric_t m0;
        gd_gait_start(&r->gait, phi0);
        if (gd_metric_eval(&r->model, NULL, phi0, 0, &m0, &ce) != GD_OK) {
            costs_error(err, &ce);
            goto done;
        }
    }
    if (want_exact) {
        span = gd_budget_span(budget, (double)step / nsteps, (double)(step + 1) / nsteps);
        step++;
        st = gd_displacement_exact(&r->model, &fr.frame, &r->gait, &r->tol, &span, ex, &stats,
                                   samples, (size_t)r->samples, &ce);
    }
    if (st == GD_OK && (r->methods & 2u)) {
        span = gd_budget_span(budget, (double)step / nsteps, (double)(step + 1) / nsteps);
        step++;
        st = gd_displacement_bvi(&r->model, &fr.frame, &r->gait, &r->tol, &span, bvi, &ce);
    }
    if (st == GD_OK && (r->methods & 4u)) {
        span = gd_budget_span(budget, (double)step / nsteps, (double)(step + 1) / nsteps);
        st = gd_displacement_cbvi(&r->model, &fr.frame, &r->gait, &r->tol, &span, twist, cb, &ce);
    }
    if (st != GD_OK) {
        /* Every integration failure comes from the gait (the model and
         * frame were validated in parse) unless core names another argument. */
        static const api_arg_member_t args[] = {{"gait", "/gait"}, {"samples", "/samples"},
                                                API_FRAME_ARGS, {NULL, NULL}};
        api_error_from_core_at(err, &ce, args, "/gait");
        goto done;
    }
    out = json_object();
    if (!out || !api_put(out, "model", json_incref(r->model_json), err) ||
        !api_put(out, "frame", json_string(api_frame_name(r->frame.name)), err) ||
        (r->frame_options && !api_put(out, "frame_options", json_incref(r->frame_options), err)) ||
        !api_put(out, "gait", json_incref(r->gait_json), err) ||
        !api_put(out, "methods", api_methods_json(r->methods), err) ||
        !api_put(out, "tolerance", api_displacement_tolerance_json(&r->tol), err) ||
        !api_put(out, "version", json_string(DISPLACEMENT_VERSION), err))
        goto fail;
    if (r->methods & 1u) {
        if (!api_put(out, "exact", api_pose_json(ex), err) ||
            !api_put(out, "stats", json_pack("{s:I, s:I, s:b}", "steps", (json_int_t)stats.steps,
                                         "rhs_evals", (json_int_t)stats.rhs_evals,
                                         "quarter_symmetry",
                                         gd_displacement_uses_quarter(&r->model, &fr.frame,
                                                                      &r->gait)), err))
            goto fail;
    }
    if ((r->methods & 2u) && !api_put(out, "bvi", api_pose_json(bvi), err))
        goto fail;
    if (r->costs) {
        /* the last span: the costs run after every method */
        gd_budget_t costs_span = gd_budget_span(budget, (double)(nsteps - 1) / nsteps, 1.0);
        json_t *cj = costs_json(r, &fr, ex, &costs_span, err);
        if (!cj || !api_put(out, "costs", cj, err))
            goto fail;
    }
    if ((r->methods & 4u) && (!api_put(out, "cbvi", api_pose_json(cb), err) ||
                              !api_put(out, "cbvi_twist", api_pose_json(twist), err)))
        goto fail;
    if ((r->methods & 1u) && (r->methods & 6u)) {
        json_t *e = json_object();
        if (!api_put(out, "error", e, err))
            goto fail;
        for (int k = 1; k <= 2; k++) {
            if (!(r->methods & (1u << k)))
                continue;
            const double *a = k == 1 ? bvi : cb;
            double d[3] = {a[0] - ex[0], a[1] - ex[1], a[2] - ex[2]};
            if (!api_put(e, api_method_names[k], api_pose_json(d), err))
                goto fail;
        }
    }
    if (r->samples > 0 && samples_at) {
        if (!api_put(out, "samples", json_incref(samples_at), err))
            goto fail;
        *samples_out = samples;
        samples = NULL;
    } else if (r->samples > 0) {
        json_t *a = json_array();
        if (!api_put(out, "samples", a, err))
            goto fail;
        for (long i = 0; i < r->samples; i++) {
            const gd_disp_sample_t *s = &samples[i];
            json_t *v[6] = {api_real(s->s), api_real(s->phi[0]), api_real(s->phi[1]),
                            api_real(s->g[0]), api_real(s->g[1]), api_real(s->g[2])};
            int finite = 1;
            for (int k = 0; k < 6; k++)
                finite &= v[k] != NULL;
            if (!finite) {
                for (int k = 0; k < 6; k++)
                    json_decref(v[k]);
                api_error_set(err, API_PROBLEM_INTERNAL, NULL, "non-finite sample");
                goto fail;
            }
            if (json_array_append_new(a, json_pack("{s:o, s:o, s:o, s:o, s:o, s:o}", "s", v[0],
                                                   "phi1", v[1], "phi2", v[2], "x", v[3],
                                                   "y", v[4], "theta", v[5])) != 0) {
                api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
                goto fail;
            }
        }
    }
    goto done;
fail:
    json_decref(out);
    out = NULL;
done:
    free(samples);
    api_frame_release(&fr);
    return out;
}

static json_t *run(const void *req, const api_ctx_t *ctx, api_error_t *err)
{
    return run_answer(req, ctx, NULL, NULL, err);
}

/* [{"s", "phi1", "phi2", "x", "y", "theta"}, ...] straight into the text, as
 * the json_t path writes it (up to GD_DISP_MAX_SAMPLES objects). */
typedef struct {
    const gd_disp_sample_t *samples;
    size_t n;
    api_error_t *err;
} samples_text_t;

static int write_samples(api_text_t *t, const void *data)
{
    const samples_text_t *st = data;
    static const char *const keys[6] = {"{\"s\":", ",\"phi1\":", ",\"phi2\":", ",\"x\":",
                                        ",\"y\":", ",\"theta\":"};
    static const size_t key_len[6] = {5, 8, 8, 5, 5, 9};
    if (api_text_reserve(t, st->n * (6 * (API_DOUBLE_TEXT_MAX + 10) + 2) + 2) != 0)
        return 0;
    char *o = t->data + t->len;
    *o++ = '[';
    for (size_t i = 0; i < st->n; i++) {
        const gd_disp_sample_t *sm = &st->samples[i];
        const double v[6] = {sm->s, sm->phi[0], sm->phi[1], sm->g[0], sm->g[1], sm->g[2]};
        if (i)
            *o++ = ',';
        for (int k = 0; k < 6; k++) {
            if (!isfinite(v[k])) {
                t->len = (size_t)(o - t->data);
                api_error_set(st->err, API_PROBLEM_INTERNAL, NULL, "non-finite sample");
                return 0;
            }
            memcpy(o, keys[k], key_len[k]);
            o += key_len[k];
            o += api_format_double(v[k], o);
        }
        *o++ = '}';
    }
    *o++ = ']';
    *o = '\0';
    t->len = (size_t)(o - t->data);
    return 1;
}

/* The same answer as run(), byte for byte, with the samples written
 * straight into one text buffer. */
static char *run_text(const void *req, const api_ctx_t *ctx, size_t *len, api_error_t *err)
{
    const disp_req_t *r = req;
    json_t *samples_at = json_object();
    if (!samples_at) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    gd_disp_sample_t *samples = NULL;
    json_t *ans = run_answer(req, ctx, samples_at, &samples, err);
    char *text = NULL;
    if (ans) {
        api_text_t t;
        api_text_init(&t);
        samples_text_t sp_data = {samples, samples ? (size_t)r->samples : 0, err};
        api_text_splice_t sp = {samples_at, write_samples, &sp_data};
        if (api_text_json_splice(&t, ans, &sp, 1))
            text = api_text_finish(&t, len);
        else
            api_text_free(&t);
        if (!text && err->status == 0)
            api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
    }
    json_decref(ans);
    json_decref(samples_at);
    free(samples);
    return text;
}

API_COMPUTE_ENDPOINT(displacement, "/v1/displacement", DISPLACEMENT_VERSION, .run_text = run_text);
