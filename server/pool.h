/* pool: worker threads fed by a bounded queue, plus the deadline timer.
 *
 * A job is shared by the HTTP side (its suspended connections) and the pool
 * (queue, worker, timer), so it is reference-counted.  Exactly one of
 * "worker finished", "deadline passed", "shutdown cancelled it" or "its last
 * waiter went away" wins (the state moves out of QUEUED/RUNNING once, under
 * the pool lock), resumes every waiter and calls job->finish; a result that
 * loses the race is dropped.
 *
 * Cancellation reaches the computation through job->cancel, the flag of the
 * budget run() gets: whoever settles a job the worker has not finished
 * (deadline, shutdown, last waiter gone) sets it, so core stops at its next
 * budget check instead of computing an answer nobody reads; a job still in
 * the queue is taken out and never runs.
 *
 * Waiters (srv_waiter_t): the clients reading a job's answer, each a
 * suspended connection.  Single flight: while an interactive job with a
 * cache key is queued or running, a submit of the same key does not make a
 * second computation; its waiter joins the job in flight
 * (SRV_SUBMIT_JOINED, counted in gaitd_requests_coalesced_total) and every
 * waiter gets the one answer, success or failure (a failure is never
 * cached, so the next request after it computes afresh).  A waiter that
 * goes away is resumed at once (its connection closes); the job is
 * cancelled only when the last of them has gone (srv_pool_waiter_gone).
 * Work nobody is connected to (no waiter from the start: the items of
 * asynchronous jobs) is cancelled only by shutdown, its deadline or its
 * owner, and is never joined. */
#ifndef SRV_POOL_H
#define SRV_POOL_H

#include <stdatomic.h>
#include <stddef.h>

#include "api.h"

typedef enum {
    SRV_JOB_QUEUED = 0,
    SRV_JOB_RUNNING,
    SRV_JOB_DONE,        /* body or err set by the worker */
    SRV_JOB_EXPIRED,     /* the deadline passed first: 504 */
    SRV_JOB_CANCELLED,   /* shutdown: 503 */
    SRV_JOB_ABANDONED    /* every waiter went away: no answer is sent */
} srv_job_state_t;

typedef struct srv_job srv_job_t;
typedef struct srv_waiter srv_waiter_t;

/* One client waiting for a job's answer, owned by the caller (HTTP: inside
 * the request's state, alive until its connection is resumed).  The pool
 * calls suspend once, outside its lock, before it can call resume; resume
 * is called exactly once, when the job is settled or this waiter went away
 * (possibly from inside suspend's caller when the job settled meanwhile). */
struct srv_waiter {
    void *conn;                          /* the caller's connection */
    void (*suspend)(srv_waiter_t *w);
    void (*resume)(srv_waiter_t *w);
    srv_job_t *job;                      /* set by the pool: the job w waits for */
    atomic_int handshake;                /* orders suspend before resume (pool.c) */
    int gone;                            /* under the pool lock: went away before the answer */
    srv_waiter_t *next;                  /* under the pool lock: the job's waiter list */
};

struct srv_job {
    int refs;                       /* under the pool lock */
    int waiters;                    /* under the pool lock: clients reading the answer */
    srv_job_state_t state;          /* under the pool lock */
    const api_endpoint_t *ep;
    void *req;                      /* freed with ep->free_req when the job is */
    char key[65];                   /* cache key ("" = do not store) */
    double deadline;                /* CLOCK_MONOTONIC seconds */
    atomic_int cancel;              /* set when nobody will read the answer */
    int background;                 /* an item of an asynchronous job (srv_pool_submit_background) */
    void *item;                     /* background: server/jobs.c's item (conn is NULL) */
    gd_budget_t budget;             /* deadline + &cancel, what run() gets */
    /* The last progress phase core reported (a static string such as
     * "exact" or "cbvi"; NULL before any), so an answer given when the
     * deadline passes can say what was running. */
    _Atomic(const char *) phase;
    /* Result, valid once state is DONE. */
    char *body;
    size_t body_len;
    api_error_t err;
    /* Called once (when set), outside the pool lock, when the state leaves
     * QUEUED/RUNNING, before the waiters are resumed. */
    void (*finish)(srv_job_t *job);
    srv_waiter_t *waiter_list;      /* under the pool lock: waiters not yet resumed */
    srv_waiter_t *settled_waiters;  /* the list taken by the settling call, resumed by it */
    int enqueued;                   /* under the pool lock: in a queue and the in-flight list */
    int shared;                     /* under the pool lock: in the single-flight table */
    srv_job_t *fnext;               /* single-flight table link */
    char log_ctx[224];              /* the request's log context, for the worker's log lines */
    srv_job_t *qnext;               /* queue link */
    srv_job_t *iprev, *inext;       /* in-flight list (deadline timer) */
};

/* The work a worker does with a job besides run(): cache lookups/stores and
 * the blob store.  `store` is what run() gets as ctx->store. */
typedef struct {
    void *store;
    int (*blob_get)(void *store, const char *key, void **data, size_t *len);
    void (*blob_put)(void *store, const char *key, const void *data, size_t len);
    void (*cache_put)(const char *key, const char *body, size_t len);
} srv_pool_hooks_t;

int srv_pool_start(int workers, int queue_cap, const srv_pool_hooks_t *hooks);
/* New job with refs = 1 (the caller's) and `waiter` as its one waiter
 * (NULL for work nobody is connected to).  finish may be NULL. */
srv_job_t *srv_job_new(const api_endpoint_t *ep, void *req, const char *key, double deadline,
                       void (*finish)(srv_job_t *), srv_waiter_t *waiter);
void srv_job_ref(srv_job_t *job);
void srv_job_unref(srv_job_t *job);
/* The method a progress phase stands for, in words ("exact" -> "exact
 * integration", "cbvi" -> "cBVI area integral", ...; other phases as
 * they are), for deadline messages; NULL stays NULL. */
const char *srv_phase_words(const char *phase);
/* The last phase the job's computation reported (NULL: none yet). */
const char *srv_job_phase(srv_job_t *job);
/* Reads the job's state under the pool lock. */
srv_job_state_t srv_job_state(srv_job_t *job);
/* 1 when w went away before its job's answer (srv_pool_waiter_gone): the
 * caller closes its connection without an answer. */
int srv_waiter_is_gone(srv_waiter_t *w);
/* Waiter w of job went away (the HTTP side saw its socket close while
 * suspended).  w is resumed (its connection must be resumed for
 * libmicrohttpd to close it) and stops counting; the job goes on for its
 * other waiters.  When it was the last waiter of a queued or running job,
 * the job is settled ABANDONED: taken out of the queue, or its cancel flag
 * set so the worker stops at the next budget check.  Counted in
 * gaitd_cancellations_total{cause="client_gone"}.  w is only compared
 * against the job's waiters, never read, unless it still is one (so a
 * stale pointer is harmless); the caller holds a reference to job. */
void srv_pool_waiter_gone(srv_job_t *job, srv_waiter_t *w);

typedef enum { SRV_SUBMIT_REFUSED = -1, SRV_SUBMIT_QUEUED = 0, SRV_SUBMIT_JOINED = 1 } srv_submit_t;
/* Enqueue a job made with a waiter (the pool takes its own reference), or,
 * when an interactive job of the same non-empty key is queued or running,
 * hand the waiter to that one instead: SRV_SUBMIT_JOINED, *joined is the
 * job in flight with a reference for the caller, and `job` stays unused
 * (the caller unrefs it).  Either way the waiter's suspend runs once,
 * without the pool lock, before the waiter can be resumed and before a
 * worker can see a new job.  joined NULL: never join, always queue.
 * SRV_SUBMIT_REFUSED when the queue is full or the pool is stopping
 * (suspend was not called). */
srv_submit_t srv_pool_submit(srv_job_t *job, srv_job_t **joined);
/* Enqueue an item of an asynchronous job (server/jobs.c) on the background
 * queue: a worker takes it only when no interactive job is queued, so an
 * interactive request never waits behind items as long as the caller keeps
 * fewer items in flight than there are workers.  No waiter, never joined
 * by a request; the queue bound does not apply (the caller bounds its
 * items).  Returns 0 (job->finish will be called exactly once) or -1 when
 * the pool is stopping. */
int srv_pool_submit_background(srv_job_t *job);
/* Worker threads. */
int srv_pool_workers(void);
size_t srv_pool_depth(void);
size_t srv_pool_capacity(void);
/* Jobs submitted and not yet finished (queued or running, not yet answered). */
size_t srv_pool_inflight(void);

/* Shutdown: wait up to grace_s for in-flight jobs to be answered, then cancel
 * the rest (their connections get 503 and their cancel flags are set, so a
 * worker in run() stops at its next budget check), then stop and join the
 * workers and the timer. */
void srv_pool_stop(double grace_s);

#endif
