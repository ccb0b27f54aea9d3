/* api: the contract between server/ (HTTP, pool, cache) and one file per
 * endpoint.  An endpoint parses and validates JSON into a plain C request,
 * runs core on it, and encodes the result; it never touches sockets or files.
 *
 * Flow (the README's "How a request flows"): server reads the body, finds the
 * endpoint by method+path, calls parse() on the HTTP thread (bad input ->
 * problem+json right away), builds the cache key from the endpoint path, its
 * version and the canonical JSON parse() returned, looks it up, and on a miss
 * hands run() to a worker thread. */
#ifndef API_H
#define API_H

#include <jansson.h>
#include <stddef.h>

#include "budget.h"
#include "csv.h"
#include "gd_error.h"
#include "problem.h"

#define API_FIELD_LEN 256

/* Filled by the first failure, left alone by later ones (like json_error_t).
 * The type decides everything else: slug, title and HTTP status come from
 * the one table of api/problem.h. */
typedef struct {
    api_problem_t type;          /* API_PROBLEM_NONE until a failure is recorded */
    int status;                  /* api_problem_status(type): 400, 413, 422, 500, 503, 504 ... */
    char detail[512];
    char field[API_FIELD_LEN];   /* JSON pointer of the offending member ("/model/links/1"), "" if none */
} api_error_t;

void api_error_init(api_error_t *err);
/* The RFC 9457 problem object of err with HTTP status `status`: type
 * ("urn:gaitd:problem:<slug>"), title, status, detail and, when err names
 * one, field.  The caller adds "instance" (and anything else) itself.
 * New reference; NULL when out of memory. */
json_t *api_problem_json(const api_error_t *err, int status);
/* Returns 0 so parsers can `return api_error_set(...)` where they return int.
 * field is the request member's JSON pointer, or NULL when no member is to
 * blame. */
int api_error_set(api_error_t *err, api_problem_t type, const char *field, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* Map a core failure to its problem type (api_problem_from_core):
 * invalid_argument, did_not_converge, singular, limit_exceeded -> 422 (the
 * worker answers a limit met after the budget's deadline with 504),
 * cancelled -> 503, out of memory -> internal 500.  Core names only its own
 * arguments ("links/1", "phi"); `field` is the JSON pointer of the request
 * member that was passed as that argument ("/model"), and the core name is
 * appended to it ("/model/links/1").  NULL: no member is to blame. */
int api_error_from_core(api_error_t *err, const gd_error_t *core, const char *field);

/* One argument of a core call and the request member it was passed as:
 * {"phi1_0", "/search/phi1_0"}.  Lists end with {NULL, NULL}. */
typedef struct {
    const char *arg;
    const char *member;
} api_arg_member_t;
/* The request member a core failure is to blame on: the member of the
 * argument that core names (the first segment of its name; the rest is
 * appended: "region/phi1" with {"region", "/frame_options/region"} is
 * "/frame_options/region/phi1"), else `blame`, the member the call
 * computes for.  Writes into buf (API_FIELD_LEN) and returns it. */
const char *api_core_member(char *buf, const gd_error_t *core, const api_arg_member_t *args,
                            const char *blame);
/* api_error_from_core naming api_core_member(core, args, blame). */
int api_error_from_core_at(api_error_t *err, const gd_error_t *core,
                           const api_arg_member_t *args, const char *blame);

/* What a worker gives run(). */
typedef struct api_ctx {
    /* Process-wide store for expensive intermediate products that several
     * requests share (e.g. minimum-perturbation fields), memory first then
     * SQLite.  Either function may be NULL (no store).  get returns 1 and a
     * malloc'd copy on a hit (caller frees), 0 on a miss. */
    void *store;
    int (*blob_get)(void *store, const char *key, void **data, size_t *len);
    void (*blob_put)(void *store, const char *key, const void *data, size_t len);
    /* Deadline, cancellation flag and progress of this computation; what
     * run() hands to every long core call (NULL = unlimited; never NULL
     * from the pool).  A run() of several long steps hands each a span
     * (gd_budget_span) so the progress of the whole never goes back. */
    const gd_budget_t *budget;
} api_ctx_t;

typedef struct api_endpoint {
    const char *method;          /* "GET" or "POST" */
    const char *path;            /* "/v1/connection" */
    const char *name;            /* metrics label, e.g. "connection" */
    const char *version;         /* algorithm version, part of the cache key */
    int compute;                 /* 1: run() in the worker pool, result cached; 0: run() inline */
    /* body is NULL for GET.  On success returns the request (non-NULL) and sets
     * *canonical to a JSON object built from the validated request with every
     * default filled in (sorted-key dump = cache key material; equivalent inputs
     * must give identical canonical JSON).  On failure returns NULL and fills err. */
    void *(*parse)(const json_t *body, json_t **canonical, api_error_t *err);
    /* Returns the answer object (new reference) or NULL with err filled.  Must
     * pass ctx->budget to long computations (core checks it and reports
     * progress on it). */
    json_t *(*run)(const void *req, const api_ctx_t *ctx, api_error_t *err);
    void (*free_req)(void *req);
    /* Optional: the same answer as run(), already encoded as compact JSON text
     * (malloc'd, NUL-terminated, *len set).  Answers of tens of thousands of
     * numbers cost several times their computation to build as json_t and
     * dump; when this is set the server calls it instead of run(). */
    char *(*run_text)(const void *req, const api_ctx_t *ctx, size_t *len, api_error_t *err);
    /* Optional: the answer as a CSV table (api/csv.h), for endpoints whose
     * answers are tables; the server offers text/csv (Accept) exactly when
     * it is set.  Writes the header row and one row per record of `answer`
     * (the JSON answer as run() or run_text() gave it, read back) into out;
     * `request` is the request body as sent (NULL if it did not parse), for
     * a column the answer does not hold.  0 on success; -1 when the answer
     * does not have the table's shape. */
    int (*csv)(const json_t *request, const json_t *answer, api_csv_t *out);
} api_endpoint_t;

/* The descriptor of a POST endpoint computed in the worker pool, in an
 * endpoint file whose static functions are parse, run and free_req: defines
 * api_<name>_endpoint with the metrics label "<name>".  Further members
 * (.run_text = ...) may follow the version. */
#define API_COMPUTE_ENDPOINT(name_, path_, version_, ...)                                      \
    const api_endpoint_t api_##name_##_endpoint = {                                             \
        .method = "POST", .path = path_, .name = #name_, .version = version_, .compute = 1,     \
        .parse = parse, .run = run, .free_req = free_req, __VA_ARGS__}

/* NULL-terminated list of every endpoint (api/registry.c). */
extern const api_endpoint_t *const api_endpoints[];

/* Find by method and path; returns NULL and sets *path_known when the path
 * exists with another method (-> 405 with Allow). */
const api_endpoint_t *api_find(const char *method, const char *path, int *path_known);

#endif
