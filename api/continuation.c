/* continuation: the job kind {"continuation": {...}} of POST /v1/jobs: the
 * branches of optimal-gait extremals (core/continuation.h, the PMP
 * shooting of /v1/optimal-gait) followed over one parameter.
 *
 * {"request": {...an optimal-gait request...},
 *  "parameter": {"name": "bound" | "drag_ratio" | "aspect_ratio" | "eta",
 *                "from": a, "to": b},
 *  "max_step": h, "local_check": false, "max_points": n}
 * -> {"parameter", "max_step", "branches", "events", "points", ...}; every
 * accepted point and event is also handed, as one JSON line, to the sink the
 * server attaches (api_continuation_set_sink) while it runs. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "continuation.h"
#include "continuation_api.h"
#include "encode.h"
#include "json_text.h"
#include "optimal_gait.h"
#include "validate.h"

#define CONTINUATION_VERSION "continuation-2"
#define DEFAULT_MAX_STEP_DIVISIONS 20  /* max_step default: the range / this */

extern const api_endpoint_t api_optimal_gait_endpoint;

typedef struct {
    gd_cont_req_t c;
    json_t *model_json;
    json_t *echo;              /* the parameter and options as validated */
    api_continuation_sink_t sink;
    void *sink_user;
} cont_req_t;

static const char *const members[] = {"request", "parameter", "max_step", "local_check",
                                      "zero_level", "max_points", NULL};
static const char *const param_members[] = {"name", "from", "to", NULL};
static const char *const param_names[] = {"bound", "drag_ratio", "aspect_ratio", "eta", NULL};

static void free_req(void *p)
{
    cont_req_t *r = p;
    if (!r)
        return;
    json_decref(r->model_json);
    json_decref(r->echo);
    free(r);
}

void api_continuation_free(void *req) { free_req(req); }

void api_continuation_set_sink(void *req, api_continuation_sink_t sink, void *user)
{
    cont_req_t *r = req;
    r->sink = sink;
    r->sink_user = user;
}

/* The model at a parameter value must be valid (ranges, link ratio). */
static int check_value(const cont_req_t *r, double v, const char *field, api_error_t *err)
{
    gd_model_t m = r->c.model;
    gd_pmp_req_t p = r->c.pmp;
    gd_error_t e;
    gd_error_init(&e);
    if (gd_cont_apply(r->c.param, v, &m, &p, &e) != GD_OK ||
        (r->c.param != GD_CONT_BOUND && gd_model_validate(&m, &e) != GD_OK)) {
        api_error_set(err, API_PROBLEM_OUT_OF_RANGE, field, "%s: %s = %g is not a valid %s: %s",
                      field, gd_cont_param_name(r->c.param), v,
                      r->c.param == GD_CONT_ETA ? "link ratio" : "model parameter", e.text);
        return 0;
    }
    return 1;
}

void *api_continuation_parse(const json_t *body, api_error_t *err)
{
    const char *base = "/continuation";
    if (!json_is_object(body)) {
        api_error_set(err, API_PROBLEM_INVALID_FIELD, base,
                      "/continuation must be an object {\"request\", \"parameter\", \"max_step\"}");
        return NULL;
    }
    if (!api_check_members(body, base, members, err))
        return NULL;
    cont_req_t *r = calloc(1, sizeof *r);
    if (!r) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    const json_t *pj = json_object_get(body, "parameter");
    int pi = 0;
    double from = NAN, to = NAN;
    if (!json_is_object(pj)) {
        api_error_set(err, API_PROBLEM_INVALID_FIELD, "/continuation/parameter",
                      "/continuation/parameter must be {\"name\", \"from\", \"to\"}");
        goto fail;
    }
    if (!api_check_members(pj, "/continuation/parameter", param_members, err) ||
        !api_get_enum(pj, "name", "/continuation/parameter", 1, param_names, &pi, err) ||
        !api_get_number(pj, "from", "/continuation/parameter", 1, -1e9, 1e9, &from, err) ||
        !api_get_number(pj, "to", "/continuation/parameter", 1, -1e9, 1e9, &to, err))
        goto fail;
    if (from == to) {
        api_error_set(err, API_PROBLEM_OUT_OF_RANGE, "/continuation/parameter/to",
                      "/continuation/parameter/to must differ from from (%g)", from);
        goto fail;
    }
    r->c.param = (gd_cont_param_t)pi;
    const json_t *rq = json_object_get(body, "request");
    if (!json_is_object(rq)) {
        api_error_set(err, API_PROBLEM_INVALID_FIELD, "/continuation/request",
                      "/continuation/request must be an optimal-gait request object");
        goto fail;
    }
    /* The bound as the parameter: the request is read without one (its
     * scan range then stays the default, cut to each bound as it goes). */
    json_t *inner = json_deep_copy(rq);
    if (r->c.param == GD_CONT_BOUND)
        json_object_del(inner, "bound");
    json_t *canonical = NULL;
    api_error_t ierr;
    api_error_init(&ierr);
    void *og = inner ? api_optimal_gait_endpoint.parse(inner, &canonical, &ierr) : NULL;
    json_decref(inner);
    json_decref(canonical);
    if (!og) {
        if (ierr.type == API_PROBLEM_NONE)
            api_error_set(&ierr, API_PROBLEM_INVALID_REQUEST, NULL, "the request was rejected");
        *err = ierr;
        snprintf(err->field, sizeof err->field, "/continuation/request%.*s",
                 (int)(sizeof err->field - 24), ierr.field);
        goto fail;
    }
    api_optimal_gait_problem(og, &r->c.model, &r->model_json, &r->c.pmp);
    api_optimal_gait_endpoint.free_req(og);
    r->c.from = from;
    r->c.to = to;
    if (r->c.param == GD_CONT_BOUND) {
        if (!(fmin(from, to) >= 1e-3) || !(fmax(from, to) <= GD_PMP_MAX_ANGLE)) {
            api_error_set(err, API_PROBLEM_OUT_OF_RANGE, "/continuation/parameter",
                          "a bound continuation runs within [0.001, %g]", GD_PMP_MAX_ANGLE);
            goto fail;
        }
        r->c.pmp.bound = from;
    } else if ((r->c.param == GD_CONT_DRAG_RATIO || r->c.param == GD_CONT_ASPECT_RATIO) &&
               gd_model_param_index(r->c.model.desc, gd_cont_param_name(r->c.param)) < 0) {
        api_error_set(err, API_PROBLEM_INVALID_FIELD, "/continuation/parameter/name",
                      "/continuation/parameter/name: the %s model has no parameter %s",
                      r->c.model.desc->name, gd_cont_param_name(r->c.param));
        goto fail;
    }
    if (!check_value(r, from, "/continuation/parameter/from", err) ||
        !check_value(r, to, "/continuation/parameter/to", err))
        goto fail;
    double span = fabs(to - from);
    r->c.max_step = span / DEFAULT_MAX_STEP_DIVISIONS;
    if (!api_get_number(body, "max_step", base, 0, span / (GD_CONT_MAX_GRID - 1), span,
                        &r->c.max_step, err))
        goto fail;
    long maxp = GD_CONT_MAX_POINTS;
    r->c.zero_level = 1;
    if (!api_get_bool(body, "local_check", base, 0, &r->c.local_check, err) ||
        !api_get_bool(body, "zero_level", base, 0, &r->c.zero_level, err) ||
        !api_get_int(body, "max_points", base, 0, 1, GD_CONT_MAX_POINTS, &maxp, err))
        goto fail;
    r->c.max_points = (size_t)maxp;
    /* the starting value's model, for the first rescan */
    gd_error_t e;
    gd_error_init(&e);
    gd_cont_apply(r->c.param, from, &r->c.model, &r->c.pmp, &e);
    /* the bound does not change H_x: no zero-level tracking then */
    if (r->c.param == GD_CONT_BOUND)
        r->c.zero_level = 0;
    r->echo = json_pack("{s:{s:s, s:f, s:f}, s:f, s:b, s:b, s:I}", "parameter", "name",
                        gd_cont_param_name(r->c.param), "from", from, "to", to, "max_step",
                        r->c.max_step, "local_check", r->c.local_check, "zero_level",
                        r->c.zero_level, "max_points", (json_int_t)maxp);
    if (!r->echo) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto fail;
    }
    return r;
fail:
    free_req(r);
    return NULL;
}

static const char *dir_name(gd_direction_t d) { return d == GD_DIR_CW ? "cw" : "ccw"; }

static const char *family_name(int f) { return f == GD_CONT_CORNER ? "corner" : "diagonal"; }

static json_t *point_json(const gd_cont_point_t *p)
{
    json_t *o = json_object();
    int ok = o && api_set(o, "type", json_string("point")) &&
             api_set(o, "branch", json_integer(p->branch)) &&
             api_set(o, "family", json_string(family_name(p->family))) &&
             api_set(o, "goal", json_string(p->goal > 0 ? "cw" : "ccw")) &&
             api_set(o, "parameter", api_real_or_null(p->parameter)) &&
             api_set(o, "phi1_0", api_real_or_null(p->phi1_0)) &&
             api_set(o, "lambda3_0", api_real_or_null(p->lambda3_0)) &&
             api_set(o, "corner_lambda3_excess", p->family == GD_CONT_CORNER
                                                     ? api_real_or_null(p->unknown)
                                                     : json_null()) &&
             api_set(o, "x", api_real_or_null(p->x)) &&
             api_set(o, "direction", json_string(dir_name(p->direction))) &&
             api_set(o, "arcs", json_string(p->arcs)) &&
             api_set(o, "jacobian", json_pack("{s:o, s:o}", "r_u", api_real_or_null(p->jacobian[0]),
                                              "r_p", api_real_or_null(p->jacobian[1]))) &&
             api_set(o, "tangent", api_pair_or_null(p->tangent)) &&
             api_set(o, "step", api_real_or_null(p->step)) &&
             api_set(o, "corrector_iterations", json_integer(p->iterations)) &&
             api_set(o, "on_grid", json_boolean(p->on_grid)) &&
             api_set(o, "local_optimality",
                     p->local_done ? json_pack("{s:b, s:o, s:o}", "passed", p->local_passed,
                                               "max_dx", api_real_or_null(p->local_max_dx),
                                               "tolerance", api_real_or_null(p->local_tolerance))
                                   : json_null());
    if (!ok) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static json_t *event_json(const gd_cont_event_t *e)
{
    json_t *o = json_pack("{s:s, s:s, s:i, s:o, s:o, s:o, s:s, s:s, s:s, s:s}", "type", "event",
                          "kind", gd_cont_event_name(e->kind), "branch", e->branch, "parameter",
                          api_real_or_null(e->parameter), "bracket", api_pair_or_null(e->bracket),
                          "unknown", api_real_or_null(e->unknown), "cause", e->cause, "before",
                          e->before, "after", e->after, "message", e->message);
    if (o && e->kind == GD_CONT_EV_ZERO_LEVEL &&
        (!api_set(o, "location", api_pair_or_null(e->where)) ||
         !api_set(o, "saddles", json_integer(e->images)))) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static void send_line(const cont_req_t *r, const char *type, json_t *o)
{
    if (!o || !r->sink) {
        json_decref(o);
        return;
    }
    char *t = api_json_dump(o, NULL);
    json_decref(o);
    if (t)
        r->sink(r->sink_user, type, t);
    free(t);
}

static void on_point(void *user, const gd_cont_point_t *p)
{
    send_line(user, "point", point_json(p));
}

static void on_event(void *user, const gd_cont_event_t *e)
{
    send_line(user, "event", event_json(e));
}

static json_t *run(const void *req, const api_ctx_t *ctx, api_error_t *err)
{
    const cont_req_t *r = req;
    gd_cont_req_t c = r->c;
    c.on_point = on_point;
    c.on_event = on_event;
    c.user = (void *)r;
    gd_cont_result_t *res = malloc(sizeof *res);
    if (!res) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    gd_error_t e;
    gd_error_init(&e);
    gd_status_t st = gd_continuation(&c, ctx ? ctx->budget : NULL, res, &e);
    if (st != GD_OK) {
        free(res);
        api_error_from_core(err, &e, "/continuation");
        return NULL;
    }
    json_t *pts = json_array(), *evs = json_array(), *brs = json_array();
    int ok = pts && evs && brs;
    for (size_t i = 0; ok && i < res->npoints; i++)
        ok = json_array_append_new(pts, point_json(&res->points[i])) == 0;
    for (size_t i = 0; ok && i < res->nevents; i++)
        ok = json_array_append_new(evs, event_json(&res->events[i])) == 0;
    for (size_t i = 0; ok && i < res->nbranches; i++) {
        const gd_cont_branch_t *b = &res->branches[i];
        ok = json_array_append_new(
                 brs, json_pack("{s:i, s:s, s:s, s:o, s:o, s:o, s:I, s:s, s:s}", "id", b->id,
                                "family", family_name(b->family), "goal",
                                b->goal > 0 ? "cw" : "ccw", "seed_parameter",
                                api_real_or_null(b->seed_parameter), "seed_unknown",
                                api_real_or_null(b->seed_unknown), "range",
                                api_pair_or_null(b->range), "points", (json_int_t)b->npoints,
                                "end_forward", b->end_forward, "end_backward",
                                b->end_backward)) == 0;
    }
    json_t *out = ok ? json_deep_copy(r->echo) : NULL;
    ok = out && api_set(out, "model", json_incref(r->model_json)) &&
         api_set(out, "bound", r->c.param == GD_CONT_BOUND || !(r->c.pmp.bound > 0)
                                   ? json_null()
                                   : api_real_or_null(r->c.pmp.bound)) &&
         api_set(out, "branches", brs) && api_set(out, "events", evs) &&
         api_set(out, "points", pts) && api_set(out, "rescans", json_integer(res->ngrid)) &&
         api_set(out, "quarters_integrated", json_integer(res->quarters)) &&
         api_set(out, "truncated", json_boolean(res->truncated)) &&
         api_set(out, "method",
                 json_string("pseudo-arclength continuation on (shooting unknown, parameter): "
                             "chord Newton corrector from the predictor, adaptive step <= "
                             "max_step, forward-difference Jacobian at every point; rescans of "
                             "the shooting residual at every max_step of the parameter; folds, "
                             "ends and arc-sequence changes bisected to 1e-7 in the parameter; "
                             "zero_level: saddles of H_x in minimum-perturbation coordinates at "
                             "every rescan value, a sign change bisected to 1e-7")) &&
         api_set(out, "version", json_string(CONTINUATION_VERSION));
    if (!ok) {
        if (!out) {
            json_decref(pts);
            json_decref(evs);
            json_decref(brs);
        }
        json_decref(out);
        out = NULL;
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
    }
    gd_cont_result_free(res);
    free(res);
    return out;
}

static void *parse_body(const json_t *body, json_t **canonical, api_error_t *err)
{
    *canonical = NULL;
    return api_continuation_parse(json_object_get(body, "continuation"), err);
}

/* Run by the worker pool for a continuation job; not an HTTP route (not in
 * api_endpoints): its path is the endpoint whose extremals it follows. */
const api_endpoint_t api_continuation_endpoint = {
    .method = "POST", .path = "/v1/optimal-gait", .name = "continuation",
    .version = CONTINUATION_VERSION, .compute = 1, .parse = parse_body, .run = run,
    .free_req = free_req};
