/* frame (api side): reads "frame" / "frame_options" and builds the core
 * gd_frame_t a worker computes in (api/frame.h).
 *
 * "middle" and "com_mean" are closed-form frames of core/connection.h.
 * "minimum_perturbation" is a grid-based field from core/minpert, solved once
 * per (model, region, grid, algorithm version) and kept in the process-wide
 * store, so only the first request for a model pays for the solve.  Requests
 * that need a field while another is solving it wait for that solve instead
 * of repeating it (single flight, below).  The frame is defined on its
 * region only: points outside are a 422 naming the region (core/minpert.h). */
#include "frame.h"

#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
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

/* ---- single flight of field solves ----
 *
 * A field missing from the store is solved by the first request that needs
 * it (the leader); requests needing the same field meanwhile (another
 * endpoint, another gait, the same frame options) wait for the leader's
 * blob instead of solving it again.  The flight is published only after
 * the blob went to the store and a new leader looks in the store once more,
 * so no request that arrives later solves it again either (while the store
 * keeps it).  A leader that failed on its own budget (its client went away,
 * its deadline) leaves the field to one of the waiters; any other failure
 * of the solve is every waiter's answer. */
typedef struct field_flight {
    char *key;
    int done;                  /* the leader finished */
    void *blob;                /* done and solved: the field's blob (immutable) */
    size_t len;
    gd_error_t err;            /* done and failed: the leader's error */
    int refs;                  /* leader and waiters */
    struct field_flight *next;
} field_flight_t;

static pthread_mutex_t flight_mu = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t flight_cv;
static pthread_once_t flight_once = PTHREAD_ONCE_INIT;
static field_flight_t *flights;        /* under flight_mu: solves in progress */
static atomic_ulong fields_solved, fields_shared;

/* How often a waiter looks at its own budget (its deadline, its client). */
#define FLIGHT_POLL_S 0.02

static void flight_init(void)
{
    pthread_condattr_t a;
    pthread_condattr_init(&a);
    pthread_condattr_setclock(&a, CLOCK_MONOTONIC);
    pthread_cond_init(&flight_cv, &a);
    pthread_condattr_destroy(&a);
}

unsigned long api_frame_fields_solved(void) { return atomic_load(&fields_solved); }
unsigned long api_frame_fields_shared(void) { return atomic_load(&fields_shared); }

/* Under flight_mu. */
static void flight_unref_locked(field_flight_t *f)
{
    if (--f->refs > 0)
        return;
    free(f->key);
    free(f->blob);
    free(f);
}

/* The flight solving key with one more reference for the caller, or a new
 * one with the caller as its leader (*leader = 1); NULL when out of memory. */
static field_flight_t *flight_join(const char *key, int *leader)
{
    pthread_once(&flight_once, flight_init);
    pthread_mutex_lock(&flight_mu);
    field_flight_t *f = flights;
    while (f && strcmp(f->key, key) != 0)
        f = f->next;
    *leader = !f;
    if (f) {
        f->refs++;
    } else if ((f = calloc(1, sizeof *f)) && (f->key = strdup(key))) {
        f->refs = 1;
        gd_error_init(&f->err);
        f->next = flights;
        flights = f;
    } else {
        free(f);
        f = NULL;
    }
    pthread_mutex_unlock(&flight_mu);
    return f;
}

/* The leader's end: blob (taken over, may be NULL) or the failure in ge. */
static void flight_finish(field_flight_t *f, void *blob, size_t len, const gd_error_t *ge)
{
    pthread_mutex_lock(&flight_mu);
    for (field_flight_t **pp = &flights; *pp; pp = &(*pp)->next)
        if (*pp == f) {
            *pp = f->next;
            break;
        }
    f->done = 1;
    f->blob = blob;
    f->len = len;
    if (!blob && ge)
        f->err = *ge;
    else if (!blob)
        gd_error_set(&f->err, GD_ENOMEM, NULL, "the minimum-perturbation field could not be shared");
    pthread_cond_broadcast(&flight_cv);
    flight_unref_locked(f);
    pthread_mutex_unlock(&flight_mu);
}

static int field_from_store(const api_ctx_t *ctx, const char *key, gd_minpert_field_t **field)
{
    void *blob = NULL;
    size_t len = 0;
    *field = NULL;
    if (ctx && ctx->blob_get && ctx->blob_get(ctx->store, key, &blob, &len) == 1) {
        /* a damaged or stale blob is recomputed, not an error */
        gd_error_t ge;
        gd_error_init(&ge);
        if (gd_minpert_from_blob(blob, len, field, &ge) != GD_OK)
            *field = NULL;
    }
    free(blob);
    return *field != NULL;
}

typedef enum { WAIT_SOLVED, WAIT_RETRY, WAIT_FAILED } wait_t;

/* A waiter: blocks until the leader finishes or the waiter's own budget is
 * exhausted; drops its reference.  WAIT_SOLVED: *field is the leader's;
 * WAIT_RETRY: the leader gave up for its own reasons; WAIT_FAILED: *ge is
 * the answer. */
static wait_t flight_wait(field_flight_t *f, const gd_budget_t *budget,
                          gd_minpert_field_t **field, gd_error_t *ge)
{
    pthread_mutex_lock(&flight_mu);
    while (!f->done && !gd_budget_exhausted(budget)) {
        double t = gd_clock_now() + FLIGHT_POLL_S;
        struct timespec ts = { (time_t)t, (long)((t - (double)(time_t)t) * 1e9) };
        if (ts.tv_nsec >= 1000000000L)
            ts.tv_nsec = 999999999L;
        pthread_cond_timedwait(&flight_cv, &flight_mu, &ts);
    }
    int done = f->done;
    gd_error_t leader_err = f->err;
    pthread_mutex_unlock(&flight_mu);
    wait_t w;
    if (!done) {
        gd_budget_check(budget, "minimum-perturbation field (waiting for another request's solve)", ge);
        w = WAIT_FAILED;
    } else if (f->blob) {
        /* The blob is immutable once done: read outside the lock. */
        gd_error_t be;
        gd_error_init(&be);
        w = gd_minpert_from_blob(f->blob, f->len, field, &be) == GD_OK ? WAIT_SOLVED : WAIT_RETRY;
    } else if (leader_err.status == GD_ECANCELLED || leader_err.status == GD_ELIMIT) {
        w = WAIT_RETRY;
    } else {
        *ge = leader_err;
        w = WAIT_FAILED;
    }
    pthread_mutex_lock(&flight_mu);
    flight_unref_locked(f);
    pthread_mutex_unlock(&flight_mu);
    return w;
}

/* The leader: looks in the store once more (a solve that ended between this
 * request's miss and its flight is there), else solves, stores and
 * publishes the field. */
static gd_status_t lead_solve(const api_frame_req_t *req, const gd_model_t *model,
                              const api_ctx_t *ctx, const char *key, field_flight_t *f,
                              gd_minpert_field_t **field, gd_error_t *ge)
{
    void *blob = NULL;
    size_t len = 0;
    gd_error_t be;
    gd_error_init(&be);
    if (field_from_store(ctx, key, field)) {
        if (f && gd_minpert_to_blob(*field, &blob, &len, &be) != GD_OK)
            blob = NULL;
    } else {
        /* quiet: the frame is a preliminary of the endpoint's own progress */
        gd_budget_t quiet = gd_budget_quiet(ctx ? ctx->budget : NULL);
        gd_status_t st = gd_minpert_solve(model, (const double (*)[2])req->region, (int)req->grid,
                                          &quiet, field, ge);
        if (st != GD_OK) {
            *field = NULL;
            if (f)
                flight_finish(f, NULL, 0, ge);
            return st;
        }
        atomic_fetch_add(&fields_solved, 1);
        if (gd_minpert_to_blob(*field, &blob, &len, &be) == GD_OK) {
            if (ctx && ctx->blob_put)
                ctx->blob_put(ctx->store, key, blob, len);
        } else {
            blob = NULL;
        }
    }
    if (f)
        flight_finish(f, blob, len, NULL);
    else
        free(blob);
    return GD_OK;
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
    int waited = 0;
    while (!field_from_store(ctx, key, &field)) {
        int leader = 0;
        field_flight_t *f = flight_join(key, &leader);
        if (leader || !f) {
            /* Out of memory for the flight: solve alone. */
            if (lead_solve(req, model, ctx, key, f, &field, &ge) != GD_OK) {
                free(key);
                return api_error_from_core(err, &ge, "/frame_options");
            }
            break;
        }
        if (!waited++)
            atomic_fetch_add(&fields_shared, 1);
        wait_t w = flight_wait(f, ctx ? ctx->budget : NULL, &field, &ge);
        if (w == WAIT_SOLVED)
            break;
        if (w == WAIT_FAILED) {
            free(key);
            return api_error_from_core(err, &ge, "/frame_options");
        }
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
