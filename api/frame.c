/* frame (api side): reads "frame" / "frame_options" and builds the core
 * gd_frame_t a worker computes in (api/frame.h).
 *
 * "middle" and "com_mean" are closed-form frames of core/connection.h.
 * "minimum_perturbation" is a grid-based field from core/minpert, solved once
 * per (model, region, grid, algorithm version) and kept in the process-wide
 * store, so only the first request for a model pays for the solve.  The
 * frame is defined on its region only: points outside are a 422 naming the
 * region (core/minpert.h). */
#include "frame.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "minpert.h"
#include "encode.h"
#include "validate.h"


static const char *const frame_names[] = {"middle", "com_mean", "minimum_perturbation", NULL};

const char *api_frame_name(api_frame_name_t name)
{
    if ((int)name < 0 || (int)name > API_FRAME_MINIMUM_PERTURBATION)
        return "unknown";
    return frame_names[name];
}

/* Default regions: the model's (gd_model_desc_t.default_half_width, e.g.
 * +-2.5 rad for Purcell's swimmer, +-3 rad for the perfect fluid).  41 nodes per side: a field solves in
 * about 20 ms, beta is within ~5e-6 of its grid limit and the cBVI error of
 * a circle within ~3e-6 of the 161-node value (tests/test_minpert.c). */
#define DEFAULT_GRID 41
#define REGION_ABS_MAX 12.6 /* 4 pi, a little more than two full turns per joint */
/* Narrower regions make the Poisson solves ill-conditioned (CG breaks down
 * below ~1e-5) and the frame's derivatives noise (already at 1e-4). */
#define REGION_MIN_WIDTH 0.01

static int parse_interval(const json_t *region, const char *name, const char *base, double out[2],
                          api_error_t *err)
{
    char path[API_FIELD_LEN];
    api_path(path, sizeof path, base, name);
    if (!api_get_vec(region, name, base, 0, 2, out, err))
        return 0;
    if (!(out[0] < out[1]))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                             "%s must be [lo, hi] with lo < hi (an empty region has no frame)", path);
    if (!(out[1] - out[0] >= REGION_MIN_WIDTH))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                             "%s must be at least %g rad wide (got %g)", path, REGION_MIN_WIDTH,
                             out[1] - out[0]);
    if (fabs(out[0]) > REGION_ABS_MAX || fabs(out[1]) > REGION_ABS_MAX)
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                             "%s must lie within [-%g, %g] rad", path, REGION_ABS_MAX, REGION_ABS_MAX);
    return 1;
}

int api_frame_parse(const json_t *body, const gd_model_t *model, api_frame_name_t default_name,
                    api_frame_req_t *req, json_t *canonical, api_error_t *err)
{
    memset(req, 0, sizeof *req);
    int name = (int)default_name;
    if (!api_get_enum(body, "frame", "", 0, frame_names, &name, err))
        return 0;
    req->name = (api_frame_name_t)name;
    const json_t *opts = json_is_object(body) ? json_object_get(body, "frame_options") : NULL;
    if (opts && json_is_null(opts))
        opts = NULL;
    if (opts && req->name != API_FRAME_MINIMUM_PERTURBATION)
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, "/frame_options",
                             "frame_options apply only to frame \"minimum_perturbation\"");
    if (canonical && json_object_set_new(canonical, "frame", json_string(frame_names[name])) != 0)
        return api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
    if (req->name != API_FRAME_MINIMUM_PERTURBATION)
        return 1;

    double hw = model->desc->default_half_width;
    req->region[0][0] = req->region[1][0] = -hw;
    req->region[0][1] = req->region[1][1] = hw;
    req->grid = DEFAULT_GRID;
    if (opts) {
        static const char *const opt_members[] = {"region", "grid", NULL};
        static const char *const region_members[] = {"phi1", "phi2", NULL};
        if (!api_check_members(opts, "/frame_options", opt_members, err))
            return 0;
        const json_t *region = json_object_get(opts, "region");
        if (region && !json_is_null(region)) {
            if (!api_check_members(region, "/frame_options/region", region_members, err) ||
                !parse_interval(region, "phi1", "/frame_options/region", req->region[0], err) ||
                !parse_interval(region, "phi2", "/frame_options/region", req->region[1], err))
                return 0;
        }
        if (!api_get_int(opts, "grid", "/frame_options", 0, GD_MINPERT_GRID_MIN,
                         GD_MINPERT_GRID_MAX, &req->grid, err))
            return 0;
    }
    if (canonical) {
        /* The field's algorithm version goes into the cache key too, so an
         * answer cached by an older minimum-perturbation solver is never
         * served after an upgrade (endpoint versions do not carry it). */
        json_t *o = api_frame_options_json(req);
        if (!o || json_object_set_new(canonical, "frame_options", o) != 0 ||
            json_object_set_new(canonical, "frame_algorithm",
                                json_integer(GD_MINPERT_VERSION)) != 0)
            return api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
    }
    return 1;
}

/* Store key: everything the field's numbers depend on. */
static char *field_key(const api_frame_req_t *req, const gd_model_t *model)
{
    json_t *m = api_model_to_json(model);
    char *mj = m ? json_dumps(m, JSON_COMPACT | JSON_SORT_KEYS) : NULL;
    json_decref(m);
    if (!mj)
        return NULL;
    size_t len = strlen(mj) + 256;
    char *key = malloc(len);
    if (key)
        snprintf(key, len, "minpert/v%d|%s|%.17g,%.17g,%.17g,%.17g|%ld", GD_MINPERT_VERSION, mj,
                 req->region[0][0], req->region[0][1], req->region[1][0], req->region[1][1],
                 req->grid);
    free(mj);
    return key;
}

static int resolve_minpert(const api_frame_req_t *req, const gd_model_t *model,
                           const api_ctx_t *ctx, api_frame_t *out, api_error_t *err)
{
    char *key = field_key(req, model);
    if (!key)
        return api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
    gd_minpert_field_t *field = NULL;
    gd_error_t ge;
    gd_error_init(&ge);
    void *blob = NULL;
    size_t len = 0;
    if (ctx && ctx->blob_get && ctx->blob_get(ctx->store, key, &blob, &len) == 1) {
        /* a damaged or stale blob is recomputed, not an error */
        if (gd_minpert_from_blob(blob, len, &field, &ge) != GD_OK)
            field = NULL;
        gd_error_init(&ge);
    }
    free(blob);
    blob = NULL;
    if (!field) {
        /* quiet: the frame is a preliminary of the endpoint's own progress */
        gd_budget_t quiet = gd_budget_quiet(ctx ? ctx->budget : NULL);
        gd_status_t st = gd_minpert_solve(model, (const double (*)[2])req->region, (int)req->grid,
                                          &quiet, &field, &ge);
        if (st != GD_OK) {
            free(key);
            return api_error_from_core(err, &ge, "/frame_options");
        }
        if (ctx && ctx->blob_put && gd_minpert_to_blob(field, &blob, &len, &ge) == GD_OK)
            ctx->blob_put(ctx->store, key, blob, len);
        free(blob);
    }
    free(key);
    out->owned = field;
    out->frame = gd_minpert_frame(field);
    return 1;
}

int api_frame_resolve(const api_frame_req_t *req, const gd_model_t *model, const api_ctx_t *ctx,
                      api_frame_t *out, api_error_t *err)
{
    memset(out, 0, sizeof *out);
    switch (req->name) {
    case API_FRAME_MIDDLE:
        out->frame.kind = GD_FRAME_MIDDLE;
        out->frame.name = "middle";
        return 1;
    case API_FRAME_COM_MEAN:
        out->frame.kind = GD_FRAME_COM_MEAN;
        out->frame.name = "com_mean";
        return 1;
    case API_FRAME_MINIMUM_PERTURBATION:
        return resolve_minpert(req, model, ctx, out, err);
    }
    return api_error_set(err, API_PROBLEM_INVALID_FIELD, "/frame", "unknown frame");
}

void api_frame_release(api_frame_t *f)
{
    if (!f)
        return;
    gd_minpert_free(f->owned);
    f->owned = NULL;
    memset(&f->frame, 0, sizeof f->frame);
}
