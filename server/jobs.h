/* jobs: asynchronous jobs (/v1/jobs): parameter studies over any compute
 * endpoint, and single requests sent with `Prefer: respond-async`.
 *
 * A study is expanded into items (one ordinary request to its endpoint per
 * combination of the varied values), every item is validated by the
 * endpoint's own parse() before the job exists, and items already in the
 * answer cache are answered at once.  The rest go to the worker pool's
 * background queue, at most `jobs-workers` at a time, so interactive
 * requests always find a worker.  Each item runs with its own budget (the
 * item deadline, a cancellation flag DELETE and shutdown set, and a
 * progress callback feeding the job's progress).  Jobs and their items'
 * answers or problems are kept in SQLite tables of their own (--jobs-db) or
 * in memory.
 *
 * This module knows nothing of libmicrohttpd: server/http.c routes a
 * request here and turns the reply into an HTTP answer. */
#ifndef SRV_JOBS_H
#define SRV_JOBS_H

#include <stddef.h>
#include <sys/types.h>

#include "api.h"
#include "config.h"

typedef struct srv_jobs_stream srv_jobs_stream_t;

/* What http.c sends back.  Either body (malloc'd, owned by the caller) or,
 * for NDJSON results, stream (read with srv_jobs_stream_read, freed with
 * srv_jobs_stream_free). */
typedef struct {
    int status;
    const char *content_type;        /* a static string */
    char *body;
    size_t len;
    char location[96];               /* "" = none */
    int preference_applied;          /* 1: Preference-Applied: respond-async */
    const char *retry_after;         /* NULL = none */
    const char *allow;               /* Allow header for 405 */
    srv_jobs_stream_t *stream;
} srv_jobs_reply_t;

/* Query parameter lookup (fields, limit, offset), NULL when absent. */
typedef const char *(*srv_jobs_arg_fn)(void *cls, const char *name);

/* Opens the store (cfg->jobs_db, or the default: the cache file when the
 * cache is a file, else memory), loads the jobs it holds and marks those
 * that were queued or running when the daemon stopped as failed.  Call
 * after srv_cache_open and srv_pool_start.  Never fails the daemon: a store
 * that cannot be opened leaves jobs in memory (logged). */
void srv_jobs_open(const srv_config_t *cfg);
/* Shutdown, before srv_pool_stop: no item is dispatched any more, running
 * items are cancelled through their budgets, their jobs are recorded as
 * failed (the daemon stopped), and every NDJSON stream ends. */
void srv_jobs_stop(void);
/* After the HTTP server stopped: frees everything. */
void srv_jobs_close(void);

/* "file" or "memory": where jobs live (/healthz). */
const char *srv_jobs_store_mode(void);

/* 1 when path is /v1/jobs or below it (routed here, whatever the method). */
int srv_jobs_route(const char *path);
/* The Allow list of a jobs path, NULL when no such resource shape exists. */
const char *srv_jobs_allow(const char *path);

/* One request to a jobs path (path without its query string).  `instance`
 * is the request path for problem answers.  body may be NULL. */
void srv_jobs_handle(const char *method, const char *path, const char *accept,
                     srv_jobs_arg_fn arg, void *arg_cls, const char *body, size_t len,
                     srv_jobs_reply_t *out);
/* A compute endpoint's request sent with Prefer: respond-async: a job of
 * one item (202), or the problem of the request (4xx). */
void srv_jobs_submit_request(const api_endpoint_t *ep, const char *path, const char *body,
                             size_t len, srv_jobs_reply_t *out);

/* NDJSON stream of a job's items in the order they finish.  Returns the
 * bytes copied into buf (> 0), 0 when nothing is ready yet (then `suspend`
 * was called with conn, and `resume` will be called with conn once more is
 * ready), or -1 at the end (the job finished and every line was read). */
ssize_t srv_jobs_stream_read(srv_jobs_stream_t *s, char *buf, size_t max);
void srv_jobs_stream_bind(srv_jobs_stream_t *s, void (*suspend)(void *conn),
                          void (*resume)(void *conn), void *conn);
void srv_jobs_stream_free(srv_jobs_stream_t *s);

#endif
