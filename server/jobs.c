/* jobs: asynchronous jobs and parameter studies (see jobs.h).
 *
 * One mutex (mu) guards every job and item in memory; the store (SQLite)
 * is written under it too, so the rows always follow the memory state (a
 * write is a few hundred microseconds, an item a computation).  Lock order:
 * mu, then the pool's lock (dispatch submits to the pool under mu; the pool
 * calls an item's finish without its own lock).
 *
 * An item's progress reaches its job through the budget's progress
 * callback, on the worker thread; the job's fraction is
 * (finished items + the sum of running items' fractions) / items, never
 * lower than what it last reported. */
#define _GNU_SOURCE
#include "jobs.h"

#include <math.h>
#include <pthread.h>
#include <sqlite3.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/random.h>
#include <time.h>

#include "cache.h"
#include "cache_key.h"
#include "continuation_api.h"
#include "csv.h"
#include "json_text.h"
#include "log.h"
#include "metrics.h"
#include "pool.h"
#include "validate.h"

typedef enum { JOB_QUEUED = 0, JOB_RUNNING, JOB_SUCCEEDED, JOB_FAILED, JOB_CANCELLED } job_status_t;
static const char *const job_status_name[] = { "queued", "running", "succeeded", "failed",
                                               "cancelled" };

typedef enum { IT_PENDING = 0, IT_RUNNING, IT_SUCCEEDED, IT_FAILED, IT_CANCELLED } item_state_t;
static const char *const item_state_name[] = { "pending", "running", "succeeded", "failed",
                                               "cancelled" };

typedef struct job job_t;

typedef struct {
    job_t *job;
    size_t index;
    item_state_t state;
    json_t *values;          /* the varied values, one per pointer */
    void *req;               /* parsed request until it is handed to the pool */
    char key[65];
    int cached;
    char *answer;            /* JSON text of the answer (succeeded) */
    char *problem;           /* JSON text of the problem (failed) */
    double fraction;         /* of a running item, from its budget */
    const char *phase;
    srv_job_t *task;         /* the pool's job while running (our reference) */
} item_t;

struct srv_jobs_stream {
    job_t *job;
    size_t next;             /* next ordinal of job->order to send */
    char *buf;               /* the line being sent */
    size_t buf_len, buf_pos;
    int waiting;             /* suspended until resume */
    void (*suspend)(void *);
    void (*resume)(void *);
    void *conn;
    srv_jobs_stream_t *snext;
};

struct job {
    char id[33];
    int refs;                /* under mu: the list's and each stream's */
    int listed;              /* in the jobs list */
    long long seq;
    job_status_t status;
    int async_request;       /* made by Prefer: respond-async */
    int continuation;        /* a continuation: one item, its points and events streamed */
    char **lines;            /* continuation: the JSON lines so far (points, events) */
    char *line_types;        /* continuation: 'p' point, 'e' event, per line */
    size_t n_lines, cap_lines;
    const api_endpoint_t *ep;
    char endpoint[128];
    json_t *request;         /* the study as posted (or {endpoint, request}) */
    json_t *pointers;        /* the varied pointers, in column order */
    item_t *items;
    size_t n_items, done, next_pending, running;
    size_t n_succeeded, n_failed, n_cancelled, n_cached;
    size_t *order;           /* indexes of finished items, in the order they finished */
    size_t n_order;
    double created, started, finished;   /* wall clock (s since the epoch), 0 = not yet */
    double mono_started;
    double last_fraction;
    char reason[300];
    srv_jobs_stream_t *streams;
    job_t *next;             /* newest first */
};

static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
static job_t *jobs_head;
static long long next_seq = 1;
static size_t items_inflight;
static int share = 1;
static int stopping;
static srv_config_t cfg;
static sqlite3 *db;          /* NULL: jobs live in memory only */
static int opened;

/* ---- small helpers ---- */

static double wall_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static json_t *time_json(double t)
{
    if (t <= 0)
        return json_null();
    time_t s = (time_t)t;
    struct tm tm;
    gmtime_r(&s, &tm);
    char buf[64];
    int ms = (int)((t - (double)s) * 1000.0);
    if (ms > 999)
        ms = 999;
    snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
             tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
    return json_string(buf);
}

static int finished_status(job_status_t s)
{
    return s == JOB_SUCCEEDED || s == JOB_FAILED || s == JOB_CANCELLED;
}

static void reply_json(srv_jobs_reply_t *out, int status, json_t *j)
{
    out->status = status;
    out->content_type = "application/json";
    out->body = api_json_dump(j, NULL);
    out->len = out->body ? strlen(out->body) : 0;
    json_decref(j);
    if (!out->body)
        out->status = 500;
}

/* A problem+json answer (RFC 9457) like server/http.c's, with optional
 * extension members (extra, stolen). */
static void reply_problem(srv_jobs_reply_t *out, const api_error_t *err, const char *instance,
                          json_t *extra)
{
    int status = api_problem_status(err->type);
    json_t *j = api_problem_json(err, status);
    if (!j) {
        json_decref(extra);
        reply_json(out, 500, NULL);
        return;
    }
    if (instance) {
        json_t *in = json_string(instance);
        json_object_set_new(j, "instance", in ? in : json_string("/v1/jobs"));
    }
    if (extra)
        json_object_update(j, extra);
    json_decref(extra);
    reply_json(out, status, j);
    out->content_type = "application/problem+json";
}

static void problem(srv_jobs_reply_t *out, const char *instance, api_problem_t type,
                    const char *field, const char *fmt, ...) __attribute__((format(printf, 5, 6)));
static void problem(srv_jobs_reply_t *out, const char *instance, api_problem_t type,
                    const char *field, const char *fmt, ...)
{
    api_error_t err;
    api_error_init(&err);
    char detail[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    api_error_set(&err, type, field, "%s", detail);
    reply_problem(out, &err, instance, NULL);
}

/* The problem object of a failed item (kept as its result). */
static char *problem_text(const api_error_t *err)
{
    json_t *j = api_problem_json(err, api_problem_status(err->type));
    if (!j)
        return NULL;
    char *t = api_json_dump(j, NULL);
    json_decref(j);
    return t;
}

/* ---- JSON pointers (RFC 6901) ---- */

/* Next reference token of *p (unescaped into tok); 0 at the end, -1 when bad. */
static int next_token(const char **p, char *tok, size_t len)
{
    if (!**p)
        return 0;
    if (**p != '/')
        return -1;
    (*p)++;
    size_t n = 0;
    while (**p && **p != '/') {
        char ch = **p;
        if (ch == '~') {
            (*p)++;
            if (**p == '0')
                ch = '~';
            else if (**p == '1')
                ch = '/';
            else
                return -1;
        }
        if (n + 1 >= len)
            return -1;
        tok[n++] = ch;
        (*p)++;
    }
    tok[n] = '\0';
    return 1;
}

static int array_index(const char *tok, size_t size, size_t *out)
{
    if (!tok[0] || (tok[0] == '0' && tok[1]) || strspn(tok, "0123456789") != strlen(tok))
        return 0;
    unsigned long long v = strtoull(tok, NULL, 10);
    if (v >= size)
        return 0;
    *out = (size_t)v;
    return 1;
}

/* The value at pointer in doc (borrowed), NULL when absent. */
static json_t *pointer_get(json_t *doc, const char *pointer)
{
    char tok[256];
    const char *p = pointer;
    json_t *cur = doc;
    int r;
    while (cur && (r = next_token(&p, tok, sizeof tok)) != 0) {
        if (r < 0)
            return NULL;
        if (json_is_object(cur)) {
            cur = json_object_get(cur, tok);
        } else if (json_is_array(cur)) {
            size_t i;
            if (!array_index(tok, json_array_size(cur), &i))
                return NULL;
            cur = json_array_get(cur, i);
        } else {
            return NULL;
        }
    }
    return cur;
}

/* Set doc at pointer to v (stolen): an object member is created or
 * replaced (missing objects on the way are created), an array element must
 * exist.  Returns 0, or -1 when the pointer cannot be set in this request. */
static int pointer_set(json_t *doc, const char *pointer, json_t *v)
{
    char tok[256];
    const char *p = pointer;
    json_t *cur = doc;
    if (next_token(&p, tok, sizeof tok) != 1) {
        json_decref(v);
        return -1;
    }
    for (;;) {
        char nexttok[256];
        const char *q = p;
        int more = next_token(&q, nexttok, sizeof nexttok);
        if (more < 0) {
            json_decref(v);
            return -1;
        }
        if (!more) {
            if (json_is_object(cur))
                return json_object_set_new(cur, tok, v) == 0 ? 0 : -1;
            size_t i;
            if (json_is_array(cur) && array_index(tok, json_array_size(cur), &i))
                return json_array_set_new(cur, i, v) == 0 ? 0 : -1;
            json_decref(v);
            return -1;
        }
        json_t *child = NULL;
        if (json_is_object(cur)) {
            child = json_object_get(cur, tok);
            if (!child || json_is_null(child)) {
                child = json_object();
                json_object_set_new(cur, tok, child);
            }
        } else if (json_is_array(cur)) {
            size_t i;
            if (array_index(tok, json_array_size(cur), &i))
                child = json_array_get(cur, i);
        }
        if (!child || !(json_is_object(child) || json_is_array(child))) {
            json_decref(v);
            return -1;
        }
        cur = child;
        p = q;
        memcpy(tok, nexttok, sizeof tok);
    }
}

/* ---- the store ---- */

static const char *const schema_sql =
    "CREATE TABLE IF NOT EXISTS gaitd_jobs(id TEXT PRIMARY KEY, seq INTEGER NOT NULL,"
    " status TEXT NOT NULL, async INTEGER NOT NULL, endpoint TEXT NOT NULL, request TEXT NOT NULL,"
    " pointers TEXT NOT NULL, total INTEGER NOT NULL, created REAL NOT NULL, started REAL NOT NULL,"
    " finished REAL NOT NULL, reason TEXT NOT NULL);"
    "CREATE TABLE IF NOT EXISTS gaitd_job_items(job TEXT NOT NULL, idx INTEGER NOT NULL,"
    " vals TEXT NOT NULL, state INTEGER NOT NULL, cached INTEGER NOT NULL, ord INTEGER NOT NULL,"
    " answer TEXT, problem TEXT, PRIMARY KEY(job, idx));";

/* The store is opened for each batch of writes and closed after it (under
 * mu): an idle daemon holds no connection to the file, so another process
 * may lock it (the cache's connections behave the same way). */
static char db_path[1024];
static int db_on;            /* a file store is configured and working */
static int db_depth;         /* nesting of db_acquire */

static void db_fail(const char *what)
{
    srv_log("error", "msg=\"jobs store failed; jobs stay in memory from now on\" op=%s sqlite=\"%s\"",
            what, db ? sqlite3_errmsg(db) : "");
    db_on = 0;
}

/* A write that found the file busy past busy_timeout is skipped (logged):
 * the store stays on for the next write. */
static void db_step_failed(int rc, const char *what)
{
    int prim = rc & 0xff;
    if (prim == SQLITE_BUSY || prim == SQLITE_LOCKED)
        srv_log("warn", "msg=\"jobs store busy; one write skipped\" op=%s", what);
    else
        db_fail(what);
}

/* Under mu: 0 with db open, -1 when there is no store. */
static int db_acquire(void)
{
    if (!db_on)
        return -1;
    if (db_depth++ > 0)
        return db ? 0 : -1;
    if (sqlite3_open_v2(db_path, &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                        NULL) != SQLITE_OK) {
        db_fail("open");
        sqlite3_close_v2(db);
        db = NULL;
        db_depth--;
        return -1;
    }
    sqlite3_extended_result_codes(db, 1);
    sqlite3_busy_timeout(db, 2000);
    sqlite3_exec(db, "PRAGMA synchronous=NORMAL", NULL, NULL, NULL);
    return 0;
}

static void db_release(void)
{
    if (db_depth == 0 || --db_depth > 0)
        return;
    if (db)
        sqlite3_close_v2(db);
    db = NULL;
}

static int db_exec(const char *sql)
{
    if (!db_on || !db)
        return -1;
    int rc = sqlite3_exec(db, sql, NULL, NULL, NULL);
    if (rc != SQLITE_OK) {
        db_step_failed(rc, "exec");
        return -1;
    }
    return 0;
}

static void bind_text(sqlite3_stmt *st, int i, const char *t)
{
    if (t)
        sqlite3_bind_text(st, i, t, -1, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(st, i);
}

/* Under mu: the job's row (insert or replace). */
static void db_put_job(const job_t *j)
{
    if (db_acquire() != 0)
        return;
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(db,
                           "INSERT OR REPLACE INTO gaitd_jobs(id, seq, status, async, endpoint, request,"
                           " pointers, total, created, started, finished, reason)"
                           " VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)",
                           -1, &st, NULL) != SQLITE_OK) {
        db_fail("prepare job");
        db_release();
        return;
    }
    char *req = json_dumps(j->request, JSON_COMPACT | JSON_REAL_PRECISION(17));
    char *ptr = json_dumps(j->pointers, JSON_COMPACT);
    bind_text(st, 1, j->id);
    sqlite3_bind_int64(st, 2, j->seq);
    bind_text(st, 3, job_status_name[j->status]);
    sqlite3_bind_int(st, 4, j->async_request);
    bind_text(st, 5, j->endpoint);
    bind_text(st, 6, req ? req : "{}");
    bind_text(st, 7, ptr ? ptr : "[]");
    sqlite3_bind_int64(st, 8, (sqlite3_int64)j->n_items);
    sqlite3_bind_double(st, 9, j->created);
    sqlite3_bind_double(st, 10, j->started);
    sqlite3_bind_double(st, 11, j->finished);
    bind_text(st, 12, j->reason);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    free(req);
    free(ptr);
    if (rc != SQLITE_DONE)
        db_step_failed(rc, "put job");
    db_release();
}

/* Under mu: one item's row; ord is its place in the finishing order (-1 = not finished). */
static void db_put_item(const job_t *j, const item_t *it, long ord)
{
    if (db_acquire() != 0)
        return;
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(db,
                           "INSERT OR REPLACE INTO gaitd_job_items(job, idx, vals, state, cached, ord,"
                           " answer, problem) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                           -1, &st, NULL) != SQLITE_OK) {
        db_fail("prepare item");
        db_release();
        return;
    }
    char *vals = json_dumps(it->values, JSON_COMPACT | JSON_REAL_PRECISION(17));
    bind_text(st, 1, j->id);
    sqlite3_bind_int64(st, 2, (sqlite3_int64)it->index);
    bind_text(st, 3, vals ? vals : "[]");
    sqlite3_bind_int(st, 4, (int)it->state);
    sqlite3_bind_int(st, 5, it->cached);
    sqlite3_bind_int64(st, 6, ord);
    bind_text(st, 7, it->answer);
    bind_text(st, 8, it->problem);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    free(vals);
    if (rc != SQLITE_DONE)
        db_step_failed(rc, "put item");
    db_release();
}

static void db_delete_job(const char *id)
{
    if (db_acquire() != 0)
        return;
    sqlite3_stmt *st = NULL;
    const char *sql[2] = { "DELETE FROM gaitd_job_items WHERE job = ?1",
                           "DELETE FROM gaitd_jobs WHERE id = ?1" };
    for (int k = 0; k < 2 && db_on; k++) {
        if (sqlite3_prepare_v2(db, sql[k], -1, &st, NULL) != SQLITE_OK) {
            db_fail("prepare delete");
            break;
        }
        bind_text(st, 1, id);
        int rc = sqlite3_step(st);
        sqlite3_finalize(st);
        if (rc != SQLITE_DONE)
            db_step_failed(rc, "delete");
    }
    db_release();
}

/* ---- job objects ---- */

static void item_free_contents(item_t *it)
{
    json_decref(it->values);
    if (it->req && it->job->ep && it->job->ep->free_req)
        it->job->ep->free_req(it->req);
    free(it->answer);
    free(it->problem);
}

static void job_free(job_t *j)
{
    for (size_t i = 0; i < j->n_items; i++)
        item_free_contents(&j->items[i]);
    free(j->items);
    free(j->order);
    json_decref(j->request);
    json_decref(j->pointers);
    for (size_t i = 0; i < j->n_lines; i++)
        free(j->lines[i]);
    free(j->lines);
    free(j->line_types);
    free(j);
}

/* Under mu. */
static void job_unref(job_t *j)
{
    if (--j->refs == 0)
        job_free(j);
}

static job_t *job_alloc(size_t n_items)
{
    job_t *j = calloc(1, sizeof *j);
    if (!j)
        return NULL;
    j->items = calloc(n_items ? n_items : 1, sizeof *j->items);
    j->order = calloc(n_items ? n_items : 1, sizeof *j->order);
    if (!j->items || !j->order) {
        free(j->items);
        free(j->order);
        free(j);
        return NULL;
    }
    j->n_items = n_items;
    j->refs = 1;
    for (size_t i = 0; i < n_items; i++) {
        j->items[i].job = j;
        j->items[i].index = i;
    }
    return j;
}

static void new_id(char id[33])
{
    unsigned char r[16];
    if (getrandom(r, sizeof r, 0) != (ssize_t)sizeof r) {
        /* Never expected; the time and a counter still make ids unique here. */
        double t = wall_now();
        memcpy(r, &t, sizeof t);
        long long s = next_seq;
        memcpy(r + 8, &s, sizeof s);
    }
    static const char hex[] = "0123456789abcdef";
    for (int i = 0; i < 16; i++) {
        id[2 * i] = hex[r[i] >> 4];
        id[2 * i + 1] = hex[r[i] & 15];
    }
    id[32] = '\0';
}

/* Under mu. */
static job_t *find_job(const char *id)
{
    for (job_t *j = jobs_head; j; j = j->next)
        if (strcmp(j->id, id) == 0)
            return j;
    return NULL;
}

/* Under mu: take j out of the list (and the store); streams keep it alive. */
static void unlist(job_t *j)
{
    for (job_t **pp = &jobs_head; *pp; pp = &(*pp)->next)
        if (*pp == j) {
            *pp = j->next;
            j->next = NULL;
            break;
        }
    j->listed = 0;
    db_delete_job(j->id);
    job_unref(j);
}

/* Under mu: finished jobs past their TTL go. */
static void expire_old(void)
{
    double cutoff = wall_now() - (double)cfg.jobs_ttl_s;
    for (job_t *j = jobs_head, *nx; j; j = nx) {
        nx = j->next;
        if (finished_status(j->status) && j->finished > 0 && j->finished < cutoff)
            unlist(j);
    }
}

/* Under mu: the job's progress fraction, never decreasing. */
static double job_fraction(job_t *j)
{
    if (j->n_items == 0)
        return 1.0;
    if (j->status == JOB_SUCCEEDED)
        return j->last_fraction = 1.0;
    double f = (double)j->done;
    for (size_t i = 0; i < j->n_items; i++)
        if (j->items[i].state == IT_RUNNING)
            f += j->items[i].fraction;
    f /= (double)j->n_items;
    if (f > 1.0)
        f = 1.0;
    if (f < j->last_fraction)
        f = j->last_fraction;
    j->last_fraction = f;
    return f;
}

/* Under mu: the job object of GET /v1/jobs/{id}. */
static json_t *job_json(job_t *j)
{
    json_t *o = json_object();
    char link[96];
    json_object_set_new(o, "id", json_string(j->id));
    json_object_set_new(o, "kind", json_string(j->continuation    ? "continuation"
                                               : j->async_request ? "request"
                                                                  : "study"));
    json_object_set_new(o, "status", json_string(job_status_name[j->status]));
    json_object_set_new(o, "endpoint", json_string(j->endpoint));
    json_object_set_new(o, "request", json_incref(j->request));
    json_object_set_new(o, "varied", json_incref(j->pointers));
    json_t *p = json_object();
    double f = job_fraction(j);
    json_object_set_new(p, "done", json_integer((json_int_t)j->done));
    json_object_set_new(p, "total", json_integer((json_int_t)j->n_items));
    json_object_set_new(p, "fraction", json_real(f));
    const char *phase = NULL;
    if (j->status == JOB_RUNNING)
        for (size_t i = 0; i < j->n_items && !phase; i++)
            if (j->items[i].state == IT_RUNNING)
                phase = j->items[i].phase && j->items[i].phase[0] ? j->items[i].phase : "running";
    json_object_set_new(p, "phase", phase ? json_string(phase) : json_null());
    double eta = -1;
    if (j->status == JOB_RUNNING && f > 0 && j->mono_started > 0)
        eta = (gd_clock_now() - j->mono_started) * (1.0 - f) / f;
    json_object_set_new(p, "eta_s", eta >= 0 ? json_real(eta) : json_null());
    json_object_set_new(o, "progress", p);
    json_t *c = json_object();
    json_object_set_new(c, "succeeded", json_integer((json_int_t)j->n_succeeded));
    json_object_set_new(c, "failed", json_integer((json_int_t)j->n_failed));
    json_object_set_new(c, "cancelled", json_integer((json_int_t)j->n_cancelled));
    json_object_set_new(c, "cached", json_integer((json_int_t)j->n_cached));
    json_object_set_new(o, "items", c);
    json_object_set_new(o, "created", time_json(j->created));
    json_object_set_new(o, "started", time_json(j->started));
    json_object_set_new(o, "finished", time_json(j->finished));
    json_object_set_new(o, "expires",
                        j->finished > 0 ? time_json(j->finished + (double)cfg.jobs_ttl_s) : json_null());
    json_object_set_new(o, "reason", j->reason[0] ? json_string(j->reason) : json_null());
    snprintf(link, sizeof link, "/v1/jobs/%s", j->id);
    json_object_set_new(o, "self", json_string(link));
    snprintf(link, sizeof link, "/v1/jobs/%s/results", j->id);
    json_object_set_new(o, "results", json_string(link));
    return o;
}

/* Under mu: one item as a JSON text line (no newline), malloc'd. */
static char *item_text(job_t *j, item_t *it)
{
    json_t *o = json_object();
    json_object_set_new(o, "index", json_integer((json_int_t)it->index));
    json_t *params = json_object();
    for (size_t k = 0; k < json_array_size(j->pointers); k++)
        json_object_set(params, json_string_value(json_array_get(j->pointers, k)),
                        json_array_get(it->values, k));
    json_object_set_new(o, "params", params);
    json_object_set_new(o, "status", json_string(item_state_name[it->state]));
    json_object_set_new(o, "cached", json_boolean(it->cached));
    /* The answer is already JSON text: splice it in rather than parse it. */
    json_object_set_new(o, "answer", json_null());
    char *head = api_json_dump(o, NULL);
    json_decref(o);
    if (!head)
        return NULL;
    const char *tail = it->answer ? it->answer : "null";
    const char *prob = it->problem ? it->problem : NULL;
    size_t hl = strlen(head);
    /* head ends with "\"answer\":null}" */
    const char *suffix = "null}";
    size_t sl = strlen(suffix);
    if (hl < sl || strcmp(head + hl - sl, suffix) != 0) {
        free(head);
        return NULL;
    }
    hl -= sl;
    size_t tl = strlen(tail), pl = prob ? strlen(prob) + 12 : 0;
    char *line = malloc(hl + tl + pl + 3);   /* '}', a '\n' a stream adds, NUL */
    if (!line) {
        free(head);
        return NULL;
    }
    memcpy(line, head, hl);
    memcpy(line + hl, tail, tl);
    size_t n = hl + tl;
    if (prob) {
        memcpy(line + n, ",\"problem\":", 11);
        n += 11;
        memcpy(line + n, prob, pl - 12);
        n += pl - 12;
    }
    line[n++] = '}';
    line[n] = '\0';
    free(head);
    return line;
}

/* ---- dispatch ---- */

static void wake_streams(job_t *j);
static void item_finish(srv_job_t *task);

/* Under mu: a job whose every item has finished ends. */
static void maybe_complete(job_t *j)
{
    if (finished_status(j->status) || j->done < j->n_items)
        return;
    /* A job fails only when none of its items gave an answer (a one-item
     * request whose item failed is a failed job); otherwise the items'
     * problems are in its results. */
    j->status = j->n_items > 0 && j->n_succeeded == 0 && j->n_failed > 0 ? JOB_FAILED : JOB_SUCCEEDED;
    if (j->status == JOB_FAILED && !j->reason[0])
        snprintf(j->reason, sizeof j->reason, "every item failed; their problems are in the results");
    j->finished = wall_now();
    db_put_job(j);
    wake_streams(j);
}

/* Under mu: an item reached a final state. */
static void item_done(job_t *j, item_t *it, item_state_t st)
{
    it->state = st;
    it->fraction = 0;
    if (st == IT_SUCCEEDED)
        j->n_succeeded++;
    else if (st == IT_FAILED)
        j->n_failed++;
    else
        j->n_cancelled++;
    j->order[j->n_order++] = it->index;
    j->done++;
    db_put_item(j, it, (long)j->n_order - 1);
}

/* The budget's progress callback, on the worker.  user is the pool's task,
 * which the worker keeps alive while it computes; its link to the item is
 * cut (under mu) when the item finishes, which for an expired item can be
 * before the worker stops. */
static void item_progress(void *user, double fraction, const char *phase)
{
    srv_job_t *task = user;
    pthread_mutex_lock(&mu);
    item_t *it = task->item;
    if (it && it->state == IT_RUNNING) {
        if (fraction > it->fraction)
            it->fraction = fraction > 1.0 ? 1.0 : fraction;
        it->phase = phase;
    }
    pthread_mutex_unlock(&mu);
}

/* A continuation's sink, on the worker: the line joins its job's lines
 * (under mu; dropped once the item was cut from its task, see
 * item_progress) and wakes its NDJSON streams. */
static void continuation_line(void *user, const char *type, const char *line)
{
    srv_job_t *task = user;
    pthread_mutex_lock(&mu);
    item_t *it = task->item;
    if (it && it->state == IT_RUNNING) {
        job_t *j = it->job;
        if (j->n_lines == j->cap_lines) {
            size_t cap = j->cap_lines ? 2 * j->cap_lines : 64;
            char **nl = realloc(j->lines, cap * sizeof *nl);
            char *nt = nl ? realloc(j->line_types, cap) : NULL;
            if (nl)
                j->lines = nl;
            if (nt) {
                j->line_types = nt;
                j->cap_lines = cap;
            }
        }
        char *copy = j->n_lines < j->cap_lines ? strdup(line) : NULL;
        if (copy) {
            j->line_types[j->n_lines] = type[0];
            j->lines[j->n_lines++] = copy;
            wake_streams(j);
        }
    }
    pthread_mutex_unlock(&mu);
}

/* Under mu: hand pending items to the pool while fewer than `share` run,
 * oldest job first. */
static void pump(void)
{
    while (!stopping && items_inflight < (size_t)share) {
        job_t *pick = NULL;
        for (job_t *j = jobs_head; j; j = j->next)
            if ((j->status == JOB_QUEUED || j->status == JOB_RUNNING) && j->next_pending < j->n_items)
                pick = j;          /* the list is newest first: the last match is the oldest */
        if (!pick)
            return;
        item_t *it = &pick->items[pick->next_pending++];
        if (it->state != IT_PENDING)
            continue;
        double deadline = gd_clock_now() + (double)cfg.deadline_ms / 1000.0;
        srv_job_t *task = srv_job_new(pick->ep, it->req, it->key, deadline, item_finish, NULL);
        if (!task)
            return;
        if (pick->continuation)
            api_continuation_set_sink(it->req, continuation_line, task);
        it->req = NULL;        /* the task frees it */
        task->item = it;
        task->budget.progress = item_progress;
        task->budget.progress_user = task;
        it->task = task;
        it->state = IT_RUNNING;
        it->fraction = 0;
        it->phase = NULL;
        pick->running++;
        items_inflight++;
        if (pick->status == JOB_QUEUED) {
            pick->status = JOB_RUNNING;
            pick->started = wall_now();
            pick->mono_started = gd_clock_now();
            db_put_job(pick);
        }
        if (srv_pool_submit_background(task) != 0) {
            /* The pool is stopping: the item stays pending. */
            it->task = NULL;
            srv_job_unref(task);
            it->state = IT_PENDING;
            pick->running--;
            items_inflight--;
            return;
        }
    }
}

/* The pool finished (or expired, or cancelled at shutdown) an item's task. */
static void item_finish(srv_job_t *task)
{
    pthread_mutex_lock(&mu);
    item_t *it = task->item;
    task->item = NULL;
    job_t *j = it->job;
    srv_job_state_t ps = srv_job_state(task);
    items_inflight--;
    j->running--;
    it->task = NULL;
    if (j->status == JOB_CANCELLED || j->status == JOB_FAILED) {
        /* DELETEd or interrupted while it ran: nothing of it is kept. */
        item_done(j, it, IT_CANCELLED);
    } else if (ps == SRV_JOB_DONE && task->body) {
        it->answer = task->body;
        task->body = NULL;
        srv_metrics_inc(SRV_CTR_JOB_ITEMS_COMPUTED);
        item_done(j, it, IT_SUCCEEDED);
    } else if (ps == SRV_JOB_DONE && task->err.type == API_PROBLEM_CANCELLED) {
        item_done(j, it, IT_CANCELLED);
    } else if (ps == SRV_JOB_DONE) {
        it->problem = problem_text(&task->err);
        srv_metrics_inc(SRV_CTR_JOB_ITEMS_COMPUTED);
        item_done(j, it, IT_FAILED);
    } else if (ps == SRV_JOB_EXPIRED) {
        /* The worker may still be computing: stop it at its next check. */
        atomic_store(&task->cancel, 1);
        api_error_t err;
        api_error_init(&err);
        const char *running = srv_phase_words(it->phase);
        if (running)
            api_error_set(&err, API_PROBLEM_DEADLINE_EXCEEDED, NULL,
                          "the item did not finish within %ld ms (--deadline-ms; running: %s)",
                          cfg.deadline_ms, running);
        else
            api_error_set(&err, API_PROBLEM_DEADLINE_EXCEEDED, NULL,
                          "the item did not finish within %ld ms (--deadline-ms)", cfg.deadline_ms);
        it->problem = problem_text(&err);
        item_done(j, it, IT_FAILED);
    } else {
        item_done(j, it, IT_CANCELLED);
    }
    maybe_complete(j);
    wake_streams(j);
    pump();
    pthread_mutex_unlock(&mu);
    srv_job_unref(task);
}

/* ---- NDJSON streams ---- */

/* Under mu. */
static void wake_streams(job_t *j)
{
    for (srv_jobs_stream_t *s = j->streams; s; s = s->snext)
        if (s->waiting) {
            s->waiting = 0;
            s->resume(s->conn);
        }
}

ssize_t srv_jobs_stream_read(srv_jobs_stream_t *s, char *buf, size_t max)
{
    pthread_mutex_lock(&mu);
    job_t *j = s->job;
    if (j->continuation && s->buf_pos >= s->buf_len && s->next < j->n_lines) {
        /* a continuation streams its points and events as they come */
        free(s->buf);
        const char *l = j->lines[s->next++];
        size_t n = strlen(l);
        s->buf = malloc(n + 2);
        s->buf_len = s->buf ? n : 0;
        s->buf_pos = 0;
        if (s->buf) {
            memcpy(s->buf, l, n);
            s->buf[s->buf_len++] = '\n';
        }
    } else if (!j->continuation && s->buf_pos >= s->buf_len && s->next < j->n_order) {
        free(s->buf);
        s->buf = item_text(j, &j->items[j->order[s->next++]]);
        s->buf_len = s->buf ? strlen(s->buf) : 0;
        s->buf_pos = 0;
        if (s->buf)
            s->buf[s->buf_len++] = '\n';   /* item_text leaves room for it */
    }
    if (s->buf_pos < s->buf_len) {
        size_t n = s->buf_len - s->buf_pos;
        if (n > max)
            n = max;
        memcpy(buf, s->buf + s->buf_pos, n);
        s->buf_pos += n;
        pthread_mutex_unlock(&mu);
        return (ssize_t)n;
    }
    if (finished_status(j->status) || !j->listed || stopping) {
        pthread_mutex_unlock(&mu);
        return -1;
    }
    /* Suspend under mu: the resume (under mu too) cannot come first. */
    s->waiting = 1;
    s->suspend(s->conn);
    pthread_mutex_unlock(&mu);
    return 0;
}

void srv_jobs_stream_bind(srv_jobs_stream_t *s, void (*suspend)(void *), void (*resume)(void *),
                          void *conn)
{
    pthread_mutex_lock(&mu);
    s->suspend = suspend;
    s->resume = resume;
    s->conn = conn;
    s->snext = s->job->streams;
    s->job->streams = s;
    pthread_mutex_unlock(&mu);
}

void srv_jobs_stream_free(srv_jobs_stream_t *s)
{
    if (!s)
        return;
    pthread_mutex_lock(&mu);
    for (srv_jobs_stream_t **pp = &s->job->streams; *pp; pp = &(*pp)->snext)
        if (*pp == s) {
            *pp = s->snext;
            break;
        }
    job_unref(s->job);
    pthread_mutex_unlock(&mu);
    free(s->buf);
    free(s);
}

/* ---- CSV (api/csv.h) ---- */

/* The reply of a finished CSV table: the text handed over, or a 500 when
 * a write ran out of memory. */
static void reply_csv(srv_jobs_reply_t *out, const char *instance, api_text_t *t)
{
    size_t len = 0;
    char *body = api_text_finish(t, &len);
    if (!body) {
        problem(out, instance, API_PROBLEM_INTERNAL, NULL, "out of memory while writing the CSV");
        return;
    }
    out->status = 200;
    out->content_type = API_CSV_CONTENT_TYPE;
    out->body = body;
    out->len = len;
}

/* Under mu: a continuation's points as CSV rows (the lines while it runs,
 * the answer's points once it is finished and reloaded). */
static void continuation_csv(job_t *j, srv_jobs_reply_t *out, const char *instance)
{
    static const char *const cols[] = { "branch", "family", "goal", "parameter", "phi1_0",
                                        "lambda3_0", "corner_lambda3_excess", "x", "direction",
                                        "arcs", "on_grid", NULL };
    api_text_t b;
    api_text_init(&b);
    api_csv_t csv;
    api_csv_start(&csv, &b);
    for (size_t k = 0; cols[k]; k++)
        api_csv_text(&csv, cols[k]);
    api_csv_end_row(&csv);
    json_t *ans = NULL, *pts = NULL;
    size_t n = j->n_lines;
    if (n == 0 && j->n_items > 0 && j->items[0].answer) {
        ans = json_loads(j->items[0].answer, 0, NULL);
        pts = json_object_get(ans, "points");
        n = json_array_size(pts);
    }
    for (size_t i = 0; i < n; i++) {
        json_t *p = NULL;
        if (pts) {
            p = json_incref(json_array_get(pts, i));
        } else if (j->line_types[i] == 'p') {
            p = json_loads(j->lines[i], 0, NULL);
        }
        if (!p)
            continue;
        for (size_t k = 0; cols[k]; k++)
            api_csv_json(&csv, json_object_get(p, cols[k]));
        api_csv_end_row(&csv);
        json_decref(p);
    }
    json_decref(ans);
    reply_csv(out, instance, &b);
}

/* Under mu. */
static void results_csv(job_t *j, const char *fields, srv_jobs_reply_t *out, const char *instance)
{
    if (j->continuation) {
        continuation_csv(j, out, instance);
        return;
    }
    json_t *fl = json_array();
    if (fields && *fields) {
        const char *p = fields;
        while (1) {
            const char *e = strchr(p, ',');
            size_t n = e ? (size_t)(e - p) : strlen(p);
            char f[512];
            if (n == 0 || n >= sizeof f || p[0] != '/') {
                json_decref(fl);
                problem(out, instance, API_PROBLEM_INVALID_QUERY, NULL,
                        "?fields= is a comma-separated list of JSON pointers into each item's answer, "
                        "each starting with '/' (e.g. /solutions/0/displacement/x)");
                return;
            }
            memcpy(f, p, n);
            f[n] = '\0';
            json_array_append_new(fl, json_string(f));
            if (!e)
                break;
            p = e + 1;
        }
    }
    api_text_t b;
    api_text_init(&b);
    api_csv_t csv;
    api_csv_start(&csv, &b);
    size_t nptr = json_array_size(j->pointers), nf = json_array_size(fl);
    for (size_t k = 0; k < nptr; k++)
        api_csv_text(&csv, json_string_value(json_array_get(j->pointers, k)));
    for (size_t k = 0; k < nf; k++)
        api_csv_text(&csv, json_string_value(json_array_get(fl, k)));
    api_csv_text(&csv, "status");
    api_csv_end_row(&csv);
    for (size_t i = 0; i < j->n_items; i++) {
        item_t *it = &j->items[i];
        for (size_t k = 0; k < nptr; k++)
            api_csv_json(&csv, json_array_get(it->values, k));
        json_t *ans = it->answer ? json_loads(it->answer, 0, NULL) : NULL;
        for (size_t k = 0; k < nf; k++)
            api_csv_json(&csv, ans ? pointer_get(ans, json_string_value(json_array_get(fl, k)))
                                   : NULL);
        json_decref(ans);
        api_csv_text(&csv, item_state_name[it->state]);
        api_csv_end_row(&csv);
    }
    json_decref(fl);
    reply_csv(out, instance, &b);
}

/* Under mu. */
static void results_json(job_t *j, srv_jobs_reply_t *out)
{
    api_text_t b;
    api_text_init(&b);
    json_t *head = json_object();
    json_object_set_new(head, "id", json_string(j->id));
    json_object_set_new(head, "status", json_string(job_status_name[j->status]));
    json_object_set_new(head, "endpoint", json_string(j->endpoint));
    json_object_set_new(head, "varied", json_incref(j->pointers));
    api_text_json(&b, head);
    json_decref(head);
    if (b.len > 0)
        b.len--;                 /* drop the closing brace */
    api_text_puts(&b, ",\"items\":[");
    for (size_t i = 0; i < j->n_items; i++) {
        char *line = item_text(j, &j->items[i]);
        if (!line) {
            b.failed = 1;
            break;
        }
        if (i)
            api_text_puts(&b, ",");
        api_text_puts(&b, line);
        free(line);
    }
    api_text_puts(&b, "]}");
    size_t len = 0;
    char *text = api_text_finish(&b, &len);
    if (!text) {
        out->status = 500;
        return;
    }
    out->status = 200;
    out->content_type = "application/json";
    out->body = text;
    out->len = len;
}

/* ---- studies ---- */

static const char *const top_members[] = { "study", "continuation", NULL };
static const char *const study_members[] = { "endpoint", "request", "vary", "combine", NULL };
static const char *const vary_members[] = { "pointer", "values", "from", "to", "count", "scale", NULL };

/* The values of vary[k] (new reference) or NULL with err set. */
static json_t *vary_values(const json_t *v, size_t k, long max_items, api_error_t *err)
{
    char base[64];
    snprintf(base, sizeof base, "/study/vary/%zu", k);
    if (!json_is_object(v)) {
        api_error_set(err, API_PROBLEM_INVALID_FIELD, base, "%s must be an object", base);
        return NULL;
    }
    if (!api_check_members(v, base, vary_members, err))
        return NULL;
    const json_t *ptr = json_object_get(v, "pointer");
    char path[96];
    snprintf(path, sizeof path, "%s/pointer", base);
    if (!json_is_string(ptr) || json_string_value(ptr)[0] != '/') {
        api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                      "%s must be a JSON pointer into the request, e.g. \"/model/drag_ratio\"", path);
        return NULL;
    }
    const json_t *values = json_object_get(v, "values");
    int ranged = json_object_get(v, "from") || json_object_get(v, "to") || json_object_get(v, "count") ||
                 json_object_get(v, "scale");
    if (values && ranged) {
        api_error_set(err, API_PROBLEM_INVALID_FIELD, base,
                      "%s has both values and from/to/count: give one of them", base);
        return NULL;
    }
    if (values) {
        snprintf(path, sizeof path, "%s/values", base);
        if (!json_is_array(values) || json_array_size(values) == 0) {
            api_error_set(err, API_PROBLEM_INVALID_FIELD, path, "%s must be a non-empty array", path);
            return NULL;
        }
        if ((long)json_array_size(values) > max_items) {
            api_error_set(err, API_PROBLEM_TOO_MANY_ITEMS, path, "%s has %zu values; a job has at most %ld items",
                          path, json_array_size(values), max_items);
            return NULL;
        }
        return json_deep_copy(values);
    }
    double from, to;
    long count;
    int scale = 0;
    static const char *const scales[] = { "linear", "log", NULL };
    if (!api_get_number(v, "from", base, 1, -1e300, 1e300, &from, err) ||
        !api_get_number(v, "to", base, 1, -1e300, 1e300, &to, err) ||
        !api_get_int(v, "count", base, 1, 1, max_items, &count, err) ||
        !api_get_enum(v, "scale", base, 0, scales, &scale, err))
        return NULL;
    if (scale == 1 && (from <= 0 || to <= 0)) {
        snprintf(path, sizeof path, "%s/from", base);
        api_error_set(err, API_PROBLEM_OUT_OF_RANGE, path, "a log scale needs from > 0 and to > 0");
        return NULL;
    }
    json_t *arr = json_array();
    for (long i = 0; i < count; i++) {
        double t = count == 1 ? 0.0 : (double)i / (double)(count - 1);
        double x = scale == 1 ? from * pow(to / from, t) : from + (to - from) * t;
        if (i == count - 1 && count > 1)
            x = to;
        json_array_append_new(arr, json_real(x));
    }
    return arr;
}

/* Validated items of a study. */
typedef struct {
    const api_endpoint_t *ep;
    json_t *pointers;
    size_t n;
    item_t *items;          /* values, req, key filled */
    int continuation;       /* one item: a continuation (api/continuation.c) */
} expansion_t;

static void expansion_free(expansion_t *x)
{
    for (size_t i = 0; x->items && i < x->n; i++) {
        json_decref(x->items[i].values);
        if (x->items[i].req && x->ep->free_req)
            x->ep->free_req(x->items[i].req);
    }
    free(x->items);
    json_decref(x->pointers);
}

static const api_endpoint_t *compute_endpoint(const char *path)
{
    for (size_t i = 0; api_endpoints[i]; i++)
        if (strcmp(api_endpoints[i]->path, path) == 0 && api_endpoints[i]->compute &&
            strcmp(api_endpoints[i]->method, "POST") == 0)
            return api_endpoints[i];
    return NULL;
}

/* Expands and validates the study; on failure fills out with the problem
 * and returns -1. */
static int expand(const json_t *study, expansion_t *x, srv_jobs_reply_t *out, const char *instance)
{
    api_error_t err;
    api_error_init(&err);
    memset(x, 0, sizeof *x);
    const json_t *epj = json_object_get(study, "endpoint");
    if (!json_is_string(epj)) {
        problem(out, instance, API_PROBLEM_INVALID_FIELD, "/study/endpoint",
                "/study/endpoint must be the path of a compute endpoint, e.g. \"/v1/optimal-gait\"");
        return -1;
    }
    x->ep = compute_endpoint(json_string_value(epj));
    if (!x->ep) {
        problem(out, instance, API_PROBLEM_INVALID_FIELD, "/study/endpoint",
                "/study/endpoint: %s is not a compute endpoint (POST /v1/connection, /v1/displacement, "
                "/v1/sweep, /v1/height-functions, /v1/optimal-gait, ...)",
                json_string_value(epj));
        return -1;
    }
    const json_t *request = json_object_get(study, "request");
    if (!json_is_object(request)) {
        problem(out, instance, API_PROBLEM_INVALID_FIELD, "/study/request",
                "/study/request must be an object: the request to %s that the study varies",
                x->ep->path);
        return -1;
    }
    const json_t *vary = json_object_get(study, "vary");
    if (vary && !json_is_null(vary) && !json_is_array(vary)) {
        problem(out, instance, API_PROBLEM_INVALID_FIELD, "/study/vary", "/study/vary must be an array");
        return -1;
    }
    static const char *const combines[] = { "grid", "zip", NULL };
    int zip = 0;
    if (!api_get_enum(study, "combine", "/study", 0, combines, &zip, &err)) {
        reply_problem(out, &err, instance, NULL);
        return -1;
    }
    size_t nv = json_array_size(vary);
    json_t **lists = calloc(nv ? nv : 1, sizeof *lists);
    x->pointers = json_array();
    if (!lists)
        return problem(out, instance, API_PROBLEM_INTERNAL, NULL, "out of memory"), -1;
    int rc = -1;
    size_t n = 1;
    for (size_t k = 0; k < nv; k++) {
        lists[k] = vary_values(json_array_get(vary, k), k, cfg.jobs_max_items, &err);
        if (!lists[k]) {
            reply_problem(out, &err, instance, NULL);
            goto done;
        }
        const char *ptr = json_string_value(json_object_get(json_array_get(vary, k), "pointer"));
        for (size_t q = 0; q < k; q++)
            if (strcmp(json_string_value(json_array_get(x->pointers, q)), ptr) == 0) {
                char f[64];
                snprintf(f, sizeof f, "/study/vary/%zu/pointer", k);
                problem(out, instance, API_PROBLEM_INVALID_FIELD, f, "%s: %s is varied twice", f, ptr);
                goto done;
            }
        json_array_append_new(x->pointers, json_string(ptr));
        size_t len = json_array_size(lists[k]);
        if (zip) {
            if (k > 0 && len != n) {
                problem(out, instance, API_PROBLEM_INVALID_FIELD, "/study/combine",
                        "combine \"zip\" needs lists of one length: /study/vary/%zu has %zu values, "
                        "/study/vary/0 has %zu", k, len, n);
                goto done;
            }
            n = len;
        } else {
            if (n > (size_t)cfg.jobs_max_items / len + 1 || n * len > (size_t)cfg.jobs_max_items) {
                problem(out, instance, API_PROBLEM_TOO_MANY_ITEMS, "/study/vary",
                        "the grid of /study/vary has more than %ld combinations (--jobs-max-items)",
                        cfg.jobs_max_items);
                goto done;
            }
            n *= len;
        }
    }
    x->n = n;
    x->items = calloc(n, sizeof *x->items);
    if (!x->items) {
        problem(out, instance, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto done;
    }
    for (size_t i = 0; i < n; i++) {
        item_t *it = &x->items[i];
        it->index = i;
        it->values = json_array();
        json_t *item = json_deep_copy(request);
        /* Grid order: the first varied pointer changes slowest. */
        size_t rest = i;
        size_t *idx = calloc(nv ? nv : 1, sizeof *idx);
        for (size_t k = nv; k-- > 0;) {
            size_t len = json_array_size(lists[k]);
            idx[k] = zip ? i : rest % len;
            if (!zip)
                rest /= len;
        }
        int bad_ptr = -1;
        for (size_t k = 0; k < nv; k++) {
            json_t *val = json_array_get(lists[k], idx[k]);
            json_array_append(it->values, val);
            if (bad_ptr < 0 && pointer_set(item, json_string_value(json_array_get(x->pointers, k)),
                                           json_incref(val)) != 0)
                bad_ptr = (int)k;
        }
        free(idx);
        json_t *params = json_object();
        for (size_t k = 0; k < nv; k++)
            json_object_set(params, json_string_value(json_array_get(x->pointers, k)),
                            json_array_get(it->values, k));
        if (bad_ptr >= 0) {
            json_decref(item);
            char f[64];
            snprintf(f, sizeof f, "/study/vary/%d/pointer", bad_ptr);
            json_t *extra = json_pack("{s:I, s:o}", "item", (json_int_t)i, "params", params);
            api_error_set(&err, API_PROBLEM_INVALID_STUDY_ITEM, f,
                          "item %zu: %s does not name a place in /study/request (a missing object "
                          "member is created, an array element must exist)",
                          i, json_string_value(json_array_get(x->pointers, bad_ptr)));
            reply_problem(out, &err, instance, extra);
            goto done;
        }
        json_t *canonical = NULL;
        api_error_t ierr;
        api_error_init(&ierr);
        it->req = x->ep->parse(item, &canonical, &ierr);
        json_decref(item);
        if (!it->req) {
            json_decref(canonical);
            if (ierr.type == API_PROBLEM_NONE)
                api_error_set(&ierr, API_PROBLEM_INVALID_REQUEST, NULL, "the request was rejected");
            char *pj = json_dumps(params, JSON_COMPACT | JSON_REAL_PRECISION(17));
            api_error_set(&err, API_PROBLEM_INVALID_STUDY_ITEM, NULL, "item %zu (%s) is not a valid "
                          "request to %s: %s%s%s", i, pj ? pj : "", x->ep->path,
                          ierr.field[0] ? ierr.field : "", ierr.field[0] ? ": " : "", ierr.detail);
            free(pj);
            snprintf(err.field, sizeof err.field, "/study/request%.*s", (int)(sizeof err.field - 16), ierr.field);
            json_t *extra = json_pack("{s:I, s:o, s:s}", "item", (json_int_t)i, "params", params,
                                      "item_field", ierr.field);
            reply_problem(out, &err, instance, extra);
            goto done;
        }
        json_decref(params);
        srv_cache_key(x->ep, canonical, it->key);
        json_decref(canonical);
    }
    rc = 0;
done:
    for (size_t k = 0; k < nv; k++)
        json_decref(lists[k]);
    free(lists);
    if (rc != 0)
        expansion_free(x);
    return rc;
}

/* Under no lock: create the job of a validated expansion and answer 202. */
static void create_job(expansion_t *x, json_t *request, int async_request, srv_jobs_reply_t *out,
                       const char *instance)
{
    job_t *j = job_alloc(x->n);
    if (!j) {
        expansion_free(x);
        json_decref(request);
        problem(out, instance, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return;
    }
    j->ep = x->ep;
    snprintf(j->endpoint, sizeof j->endpoint, "%s", x->ep->path);
    j->request = request;
    j->pointers = x->pointers;
    x->pointers = NULL;
    j->async_request = async_request;
    j->continuation = x->continuation;
    for (size_t i = 0; i < x->n; i++) {
        item_t *it = &j->items[i];
        it->values = x->items[i].values;
        it->req = x->items[i].req;
        memcpy(it->key, x->items[i].key, sizeof it->key);
    }
    free(x->items);
    x->items = NULL;
    /* Items already answered cost a cache lookup, here on the HTTP thread
     * like any cached answer. */
    for (size_t i = 0; i < j->n_items; i++) {
        item_t *it = &j->items[i];
        char *body = NULL;
        size_t len = 0;
        if (it->key[0] && srv_cache_get(it->key, &body, &len)) {
            it->answer = body;
            it->cached = 1;
        }
    }
    pthread_mutex_lock(&mu);
    expire_old();
    size_t active = 0;
    for (job_t *q = jobs_head; q; q = q->next)
        if (!finished_status(q->status))
            active++;
    if (stopping || active >= (size_t)cfg.jobs_max) {
        int down = stopping;
        pthread_mutex_unlock(&mu);
        j->ep = x->ep;
        job_free(j);
        if (down) {
            problem(out, instance, API_PROBLEM_SHUTTING_DOWN, NULL, "the daemon is shutting down");
            out->retry_after = "5";
        } else {
            problem(out, instance, API_PROBLEM_TOO_MANY_JOBS, NULL,
                    "%zu jobs are queued or running, the limit (--jobs-max) is %d; retry when one "
                    "has finished", active, cfg.jobs_max);
            out->retry_after = "5";
        }
        return;
    }
    new_id(j->id);
    while (find_job(j->id))
        new_id(j->id);
    j->seq = next_seq++;
    j->created = wall_now();
    j->status = JOB_QUEUED;
    j->listed = 1;
    j->next = jobs_head;
    jobs_head = j;
    int batch = db_acquire() == 0;
    db_exec("BEGIN");
    db_put_job(j);
    for (size_t i = 0; i < j->n_items; i++) {
        item_t *it = &j->items[i];
        if (it->cached) {
            if (it->req && j->ep->free_req)
                j->ep->free_req(it->req);
            it->req = NULL;
            j->n_cached++;
            srv_metrics_inc(SRV_CTR_JOB_ITEMS_CACHED);
            item_done(j, it, IT_SUCCEEDED);
        } else {
            db_put_item(j, it, -1);
        }
    }
    if (j->done == j->n_items) {
        j->started = j->created;
        j->mono_started = gd_clock_now();
    }
    maybe_complete(j);
    db_put_job(j);
    db_exec("COMMIT");
    if (batch)
        db_release();
    pump();
    json_t *o = job_json(j);
    snprintf(out->location, sizeof out->location, "/v1/jobs/%s", j->id);
    pthread_mutex_unlock(&mu);
    reply_json(out, 202, o);
}

static json_t *load_body(const char *body, size_t len, srv_jobs_reply_t *out, const char *instance)
{
    json_error_t jerr;
    json_t *j = json_loadb(body ? body : "", len, JSON_REJECT_DUPLICATES, &jerr);
    if (!j)
        problem(out, instance, API_PROBLEM_MALFORMED_JSON, NULL,
                "the body is not valid JSON: %s (line %d, column %d)", jerr.text, jerr.line, jerr.column);
    return j;
}

/* {"continuation": {...}}: a job of one item, run by api/continuation.c,
 * whose points and events are streamed as they are accepted.  Takes doc. */
static void post_continuation(json_t *doc, srv_jobs_reply_t *out)
{
    const char *instance = "/v1/jobs";
    api_error_t err;
    api_error_init(&err);
    if (json_object_size(doc) != 1) {
        json_decref(doc);
        problem(out, instance, API_PROBLEM_INVALID_FIELD, NULL,
                "the body is either {\"study\": {...}} or {\"continuation\": {...}}");
        return;
    }
    json_t *c = json_object_get(doc, "continuation");
    void *req = api_continuation_parse(c, &err);
    if (!req) {
        json_decref(doc);
        reply_problem(out, &err, instance, NULL);
        return;
    }
    expansion_t x;
    memset(&x, 0, sizeof x);
    x.ep = &api_continuation_endpoint;
    x.pointers = json_array();
    x.n = 1;
    x.continuation = 1;
    x.items = calloc(1, sizeof *x.items);
    if (!x.items || !x.pointers) {
        api_continuation_free(req);
        expansion_free(&x);
        json_decref(doc);
        problem(out, instance, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return;
    }
    x.items[0].values = json_array();
    x.items[0].req = req;
    json_t *request = json_incref(c);
    json_decref(doc);
    create_job(&x, request, 0, out, instance);
}

static void post_study(const char *body, size_t len, srv_jobs_reply_t *out)
{
    const char *instance = "/v1/jobs";
    json_t *doc = load_body(body, len, out, instance);
    if (!doc)
        return;
    api_error_t err;
    api_error_init(&err);
    if (!json_is_object(doc)) {
        json_decref(doc);
        problem(out, instance, API_PROBLEM_INVALID_FIELD, NULL, "the body must be an object {\"study\": {...}}");
        return;
    }
    if (!api_check_members(doc, "", top_members, &err)) {
        json_decref(doc);
        reply_problem(out, &err, instance, NULL);
        return;
    }
    if (json_object_get(doc, "continuation")) {
        post_continuation(doc, out);
        return;
    }
    json_t *study = json_object_get(doc, "study");
    if (!json_is_object(study)) {
        json_decref(doc);
        problem(out, instance, API_PROBLEM_INVALID_FIELD, "/study",
                "/study is required: {\"endpoint\", \"request\", \"vary\", \"combine\"}");
        return;
    }
    if (!api_check_members(study, "/study", study_members, &err)) {
        json_decref(doc);
        reply_problem(out, &err, instance, NULL);
        return;
    }
    expansion_t x;
    if (expand(study, &x, out, instance) != 0) {
        json_decref(doc);
        return;
    }
    json_t *req = json_incref(study);
    json_decref(doc);
    create_job(&x, req, 0, out, instance);
}

void srv_jobs_submit_request(const api_endpoint_t *ep, const char *path, const char *body,
                             size_t len, srv_jobs_reply_t *out)
{
    memset(out, 0, sizeof *out);
    json_t *doc = load_body(body, len, out, path);
    if (!doc)
        return;
    /* The request is a study of one item: it is validated by the same
     * parse() and answered through the same cache. */
    json_t *study = json_pack("{s:s, s:o}", "endpoint", ep->path, "request", doc);
    expansion_t x;
    memset(&x, 0, sizeof x);
    x.ep = ep;
    x.pointers = json_array();
    x.n = 1;
    x.items = calloc(1, sizeof *x.items);
    if (!study || !x.items) {
        json_decref(study);
        expansion_free(&x);
        problem(out, path, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return;
    }
    json_t *canonical = NULL;
    api_error_t err;
    api_error_init(&err);
    x.items[0].values = json_array();
    x.items[0].req = ep->parse(doc, &canonical, &err);
    if (!x.items[0].req) {
        json_decref(canonical);
        json_decref(study);
        expansion_free(&x);
        if (err.type == API_PROBLEM_NONE)
            api_error_set(&err, API_PROBLEM_INVALID_REQUEST, NULL, "the request was rejected");
        reply_problem(out, &err, path, NULL);
        return;
    }
    srv_cache_key(ep, canonical, x.items[0].key);
    json_decref(canonical);
    create_job(&x, study, 1, out, path);
    if (out->status == 202)
        out->preference_applied = 1;
}

/* ---- routing ---- */

int srv_jobs_route(const char *path)
{
    return strcmp(path, "/v1/jobs") == 0 || strncmp(path, "/v1/jobs/", 9) == 0;
}

/* Splits /v1/jobs/{id}[/results]: returns 0 for the collection, 1 for a
 * job, 2 for its results, -1 for anything else. */
static int parse_path(const char *path, char id[33])
{
    if (strcmp(path, "/v1/jobs") == 0)
        return 0;
    if (strncmp(path, "/v1/jobs/", 9) != 0)
        return -1;
    const char *p = path + 9;
    size_t n = strcspn(p, "/");
    if (n == 0 || n > 32)
        return n == 0 ? -1 : 3;     /* 3: a job path whose id cannot exist */
    memcpy(id, p, n);
    id[n] = '\0';
    if (p[n] == '\0')
        return 1;
    if (strcmp(p + n, "/results") == 0)
        return 2;
    return -1;
}

const char *srv_jobs_allow(const char *path)
{
    char id[33];
    switch (parse_path(path, id)) {
    case 0:
        return "GET, HEAD, POST, OPTIONS";
    case 1:
    case 3:
        return "GET, HEAD, DELETE, OPTIONS";
    case 2:
        return "GET, HEAD, OPTIONS";
    default:
        return NULL;
    }
}

static int accepts(const char *accept, const char *type)
{
    if (!accept)
        return 0;
    size_t tl = strlen(type);
    for (const char *p = accept; (p = strcasestr(p, type)) != NULL; p += tl) {
        char after = p[tl];
        int start = p == accept || p[-1] == ',' || p[-1] == ' ';
        if (start && (after == '\0' || after == ',' || after == ';' || after == ' '))
            return 1;
    }
    return 0;
}

static long arg_long(srv_jobs_arg_fn arg, void *cls, const char *name, long def, long lo, long hi,
                     int *bad)
{
    const char *v = arg ? arg(cls, name) : NULL;
    if (!v)
        return def;
    char *end = NULL;
    long x = strtol(v, &end, 10);
    if (end == v || *end || x < lo || x > hi)
        *bad = 1;
    return x;
}

static void list_jobs(srv_jobs_arg_fn arg, void *cls, srv_jobs_reply_t *out)
{
    int bad = 0;
    long limit = arg_long(arg, cls, "limit", 20, 1, 100, &bad);
    long offset = arg_long(arg, cls, "offset", 0, 0, 1000000000L, &bad);
    if (bad) {
        problem(out, "/v1/jobs", API_PROBLEM_INVALID_QUERY, NULL,
                "?limit= is an integer in [1, 100] (default 20), ?offset= an integer >= 0");
        return;
    }
    json_t *arr = json_array();
    pthread_mutex_lock(&mu);
    expire_old();
    long k = 0, total = 0;
    for (job_t *j = jobs_head; j; j = j->next, total++) {
        if (k >= offset && k < offset + limit)
            json_array_append_new(arr, job_json(j));
        k++;
    }
    pthread_mutex_unlock(&mu);
    json_t *o = json_object();
    json_object_set_new(o, "jobs", arr);
    json_object_set_new(o, "total", json_integer(total));
    json_object_set_new(o, "offset", json_integer(offset));
    json_object_set_new(o, "limit", json_integer(limit));
    if (offset + limit < total) {
        char next[96];
        snprintf(next, sizeof next, "/v1/jobs?offset=%ld&limit=%ld", offset + limit, limit);
        json_object_set_new(o, "next", json_string(next));
    } else {
        json_object_set_new(o, "next", json_null());
    }
    reply_json(out, 200, o);
}

/* Under mu: DELETE of a queued or running job. */
static void cancel_job(job_t *j)
{
    j->status = JOB_CANCELLED;
    j->finished = wall_now();
    snprintf(j->reason, sizeof j->reason, "cancelled by DELETE");
    for (size_t i = 0; i < j->n_items; i++) {
        item_t *it = &j->items[i];
        if (it->state == IT_RUNNING && it->task)
            atomic_store(&it->task->cancel, 1);
        else if (it->state == IT_PENDING)
            item_done(j, it, IT_CANCELLED);
    }
    db_put_job(j);
    wake_streams(j);
}

void srv_jobs_handle(const char *method, const char *path, const char *accept,
                     srv_jobs_arg_fn arg, void *arg_cls, const char *body, size_t len,
                     srv_jobs_reply_t *out)
{
    memset(out, 0, sizeof *out);
    char id[33] = "";
    int shape = parse_path(path, id);
    int get = strcmp(method, "GET") == 0 || strcmp(method, "HEAD") == 0;
    const char *allow = srv_jobs_allow(path);
    if (shape < 0) {
        problem(out, path, API_PROBLEM_NOT_FOUND, NULL, "no resource at %s", path);
        return;
    }
    if (shape == 0) {
        if (strcmp(method, "POST") == 0)
            post_study(body, len, out);
        else if (get)
            list_jobs(arg, arg_cls, out);
        else
            goto not_allowed;
        return;
    }
    int del = strcmp(method, "DELETE") == 0;
    if (!(get || (del && shape != 2)))
        goto not_allowed;
    pthread_mutex_lock(&mu);
    expire_old();
    job_t *j = shape == 3 ? NULL : find_job(id);
    if (!j) {
        pthread_mutex_unlock(&mu);
        problem(out, path, API_PROBLEM_NOT_FOUND, NULL, "no job %s (it never existed, was deleted or expired)",
                shape == 3 ? "with that id" : id);
        return;
    }
    if (del) {
        if (finished_status(j->status)) {
            unlist(j);
            pthread_mutex_unlock(&mu);
            out->status = 204;
            return;
        }
        cancel_job(j);
        json_t *o = job_json(j);
        pthread_mutex_unlock(&mu);
        reply_json(out, 200, o);
        return;
    }
    if (shape == 1) {
        json_t *o = job_json(j);
        pthread_mutex_unlock(&mu);
        reply_json(out, 200, o);
        return;
    }
    if (accepts(accept, "application/x-ndjson")) {
        srv_jobs_stream_t *s = calloc(1, sizeof *s);
        if (!s) {
            pthread_mutex_unlock(&mu);
            problem(out, path, API_PROBLEM_INTERNAL, NULL, "out of memory");
            return;
        }
        s->job = j;
        j->refs++;
        pthread_mutex_unlock(&mu);
        out->status = 200;
        out->content_type = "application/x-ndjson";
        out->stream = s;
        return;
    }
    if (accepts(accept, "text/csv"))
        results_csv(j, arg ? arg(arg_cls, "fields") : NULL, out, path);
    else
        results_json(j, out);
    pthread_mutex_unlock(&mu);
    return;
not_allowed:
    problem(out, path, API_PROBLEM_METHOD_NOT_ALLOWED, NULL, "%s does not accept %s (allowed: %s)", path,
            method, allow);
    out->allow = allow;
}

/* ---- lifecycle ---- */

const char *srv_jobs_store_mode(void) { return db_on ? "file" : "memory"; }

/* Loads every stored job; those that were queued or running are failed. */
static void load_all(void)
{
    sqlite3_stmt *st = NULL, *it = NULL;
    if (sqlite3_prepare_v2(db,
                           "SELECT id, seq, status, async, endpoint, request, pointers, total, created,"
                           " started, finished, reason FROM gaitd_jobs ORDER BY seq",
                           -1, &st, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(db,
                           "SELECT idx, vals, state, cached, ord, answer, problem FROM gaitd_job_items"
                           " WHERE job = ?1 ORDER BY idx",
                           -1, &it, NULL) != SQLITE_OK) {
        sqlite3_finalize(st);
        db_fail("prepare load");
        return;
    }
    size_t n_loaded = 0, n_interrupted = 0;
    while (sqlite3_step(st) == SQLITE_ROW) {
        sqlite3_int64 total = sqlite3_column_int64(st, 7);
        if (total < 0 || total > 100000000)
            continue;
        job_t *j = job_alloc((size_t)total);
        if (!j)
            break;
        snprintf(j->id, sizeof j->id, "%s", (const char *)sqlite3_column_text(st, 0));
        j->seq = sqlite3_column_int64(st, 1);
        const char *status = (const char *)sqlite3_column_text(st, 2);
        for (int s = 0; s <= JOB_CANCELLED; s++)
            if (status && strcmp(status, job_status_name[s]) == 0)
                j->status = (job_status_t)s;
        j->async_request = sqlite3_column_int(st, 3);
        snprintf(j->endpoint, sizeof j->endpoint, "%s", (const char *)sqlite3_column_text(st, 4));
        j->ep = compute_endpoint(j->endpoint);
        j->request = json_loads((const char *)sqlite3_column_text(st, 5), 0, NULL);
        j->pointers = json_loads((const char *)sqlite3_column_text(st, 6), 0, NULL);
        if (!j->request)
            j->request = json_object();
        if (!j->pointers)
            j->pointers = json_array();
        /* a continuation's request has its parameter where a study has vary */
        j->continuation = json_object_get(j->request, "parameter") != NULL &&
                          json_object_get(j->request, "vary") == NULL;
        j->created = sqlite3_column_double(st, 8);
        j->started = sqlite3_column_double(st, 9);
        j->finished = sqlite3_column_double(st, 10);
        snprintf(j->reason, sizeof j->reason, "%s", (const char *)sqlite3_column_text(st, 11));
        /* Items: the finished ones in their finishing order, then the rest. */
        long *ords = calloc((size_t)total + 1, sizeof *ords);
        for (size_t i = 0; i < j->n_items; i++) {
            j->items[i].values = json_array();
            if (ords)
                ords[i] = -1;
        }
        sqlite3_bind_text(it, 1, j->id, -1, SQLITE_TRANSIENT);
        while (sqlite3_step(it) == SQLITE_ROW) {
            sqlite3_int64 idx = sqlite3_column_int64(it, 0);
            if (idx < 0 || idx >= total)
                continue;
            item_t *x = &j->items[idx];
            json_t *v = json_loads((const char *)sqlite3_column_text(it, 1), 0, NULL);
            if (v) {
                json_decref(x->values);
                x->values = v;
            }
            int state = sqlite3_column_int(it, 2);
            x->state = state >= IT_PENDING && state <= IT_CANCELLED ? (item_state_t)state : IT_PENDING;
            x->cached = sqlite3_column_int(it, 3);
            if (ords)
                ords[idx] = (long)sqlite3_column_int64(it, 4);
            if (sqlite3_column_type(it, 5) != SQLITE_NULL)
                x->answer = strdup((const char *)sqlite3_column_text(it, 5));
            if (sqlite3_column_type(it, 6) != SQLITE_NULL)
                x->problem = strdup((const char *)sqlite3_column_text(it, 6));
        }
        sqlite3_reset(it);
        sqlite3_clear_bindings(it);
        int interrupted = !finished_status(j->status);
        for (long o = 0; ords && o < total; o++)
            for (size_t i = 0; i < j->n_items; i++)
                if (ords[i] == o && j->items[i].state >= IT_SUCCEEDED)
                    j->order[j->n_order++] = i;
        for (size_t i = 0; i < j->n_items; i++) {
            item_t *x = &j->items[i];
            if (x->state == IT_PENDING || x->state == IT_RUNNING) {
                x->state = IT_CANCELLED;
                free(x->answer);
                x->answer = NULL;
                j->order[j->n_order++] = i;
                if (interrupted)
                    db_put_item(j, x, (long)j->n_order - 1);
            }
            if (x->state == IT_SUCCEEDED)
                j->n_succeeded++;
            else if (x->state == IT_FAILED)
                j->n_failed++;
            else
                j->n_cancelled++;
            if (x->cached)
                j->n_cached++;
        }
        j->done = j->n_items;
        j->next_pending = j->n_items;
        free(ords);
        if (interrupted) {
            j->status = JOB_FAILED;
            j->finished = wall_now();
            snprintf(j->reason, sizeof j->reason,
                     "interrupted: the daemon stopped while this job was %s; %zu of %zu items had "
                     "finished and are kept, the others were not run",
                     status ? status : "running", j->n_succeeded + j->n_failed, j->n_items);
            db_put_job(j);
            n_interrupted++;
        }
        j->last_fraction = j->n_items ? (double)(j->n_succeeded + j->n_failed) / (double)j->n_items : 1;
        if (j->status == JOB_SUCCEEDED)
            j->last_fraction = 1.0;
        if (j->seq >= next_seq)
            next_seq = j->seq + 1;
        j->listed = 1;
        j->next = jobs_head;
        jobs_head = j;
        n_loaded++;
        if (!db_on)
            break;
    }
    sqlite3_finalize(st);
    sqlite3_finalize(it);
    if (n_loaded)
        srv_log("info", "msg=\"jobs loaded\" jobs=%zu interrupted=%zu", n_loaded, n_interrupted);
}

void srv_jobs_open(const srv_config_t *c)
{
    cfg = *c;
    int w = srv_pool_workers() > 0 ? srv_pool_workers() : cfg.workers;
    share = cfg.jobs_workers > 0 ? cfg.jobs_workers : (w > 1 ? w - 1 : 1);
    stopping = 0;
    opened = 1;
    const char *path = cfg.jobs_db;
    if (!path[0])
        path = strcmp(srv_cache_mode(), "file") == 0 ? cfg.cache : ":memory:";
    if (strcmp(path, ":memory:") == 0) {
        srv_log("info", "msg=\"jobs in memory: they are lost at exit\" jobs_workers=%d", share);
        return;
    }
    snprintf(db_path, sizeof db_path, "%s", path);
    db_on = 1;
    pthread_mutex_lock(&mu);
    if (db_acquire() == 0) {
        sqlite3_exec(db, "PRAGMA journal_mode=WAL", NULL, NULL, NULL);
        if (db_exec(schema_sql) == 0) {
            db_exec("BEGIN");
            load_all();
            expire_old();
            db_exec("COMMIT");
        }
        db_release();
    }
    pthread_mutex_unlock(&mu);
    if (!db_on)
        return;
    srv_log("info", "msg=\"jobs store open\" path=\"%s\" jobs_workers=%d", path, share);
}

void srv_jobs_stop(void)
{
    if (!opened)
        return;
    pthread_mutex_lock(&mu);
    stopping = 1;
    for (job_t *j = jobs_head; j; j = j->next) {
        if (finished_status(j->status))
            continue;
        j->status = JOB_FAILED;
        j->finished = wall_now();
        snprintf(j->reason, sizeof j->reason,
                 "interrupted: the daemon shut down while this job ran; %zu of %zu items had finished "
                 "and are kept, the others were not run",
                 j->n_succeeded + j->n_failed, j->n_items);
        for (size_t i = 0; i < j->n_items; i++) {
            item_t *it = &j->items[i];
            if (it->state == IT_RUNNING && it->task)
                atomic_store(&it->task->cancel, 1);
            else if (it->state == IT_PENDING)
                item_done(j, it, IT_CANCELLED);
        }
        db_put_job(j);
    }
    for (job_t *j = jobs_head; j; j = j->next)
        wake_streams(j);
    pthread_mutex_unlock(&mu);
}

void srv_jobs_close(void)
{
    if (!opened)
        return;
    pthread_mutex_lock(&mu);
    while (jobs_head) {
        job_t *j = jobs_head;
        jobs_head = j->next;
        j->listed = 0;
        job_unref(j);
    }
    db_depth = 0;
    if (db)
        sqlite3_close_v2(db);
    db = NULL;
    db_on = 0;
    opened = 0;
    pthread_mutex_unlock(&mu);
}
