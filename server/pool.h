/* pool: worker threads fed by a bounded queue, plus the deadline timer.
 *
 * A job is shared by the HTTP side (its suspended connection) and the pool
 * (queue, worker, timer), so it is reference-counted.  Exactly one of
 * "worker finished", "deadline passed", "shutdown cancelled it" or "its last
 * waiter went away" wins (the state moves out of QUEUED/RUNNING once, under
 * the pool lock) and calls job->finish, which resumes the connection; a
 * result that loses the race is dropped.
 *
 * Cancellation reaches the computation through job->cancel, the flag of the
 * budget run() gets: whoever settles a job the worker has not finished
 * (deadline, shutdown, last waiter gone) sets it, so core stops at its next
 * budget check instead of computing an answer nobody reads; a job still in
 * the queue is taken out and never runs.
 *
 * Waiters: the clients reading a job's answer.  A job made for a connection
 * starts with one; several clients may share one computation
 * (srv_job_add_waiter), and it is cancelled only when the last of them has
 * gone (srv_pool_waiter_gone).  Work nobody is connected to (waiters 0 from
 * the start) is cancelled only by shutdown, its deadline or its owner. */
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
    /* Called once, outside the pool lock, when the state leaves QUEUED/RUNNING. */
    void (*finish)(srv_job_t *job);
    void *conn;                     /* the suspended MHD connection */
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
/* New job with refs = 1 (the caller's) and one waiter when conn is set
 * (none for work nobody is connected to). */
srv_job_t *srv_job_new(const api_endpoint_t *ep, void *req, const char *key, double deadline,
                       void (*finish)(srv_job_t *), void *conn);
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
/* One more client reads this job's answer; 0 when the job is already
 * settled (the caller then needs its own answer). */
int srv_job_add_waiter(srv_job_t *job);
/* A client of the job went away (the HTTP side saw its socket close while
 * suspended).  When it was the last waiter of a queued or running job, the
 * job is settled ABANDONED: taken out of the queue, or its cancel flag set so
 * the worker stops at the next budget check; job->finish is called (the
 * connection must be resumed for libmicrohttpd to close it).  Counted in
 * gaitd_cancellations_total{cause="client_gone"}. */
void srv_pool_waiter_gone(srv_job_t *job);

/* Enqueue (the pool takes its own reference).  `before_enqueue` runs once a
 * queue slot is reserved, before a worker can see the job (the HTTP side
 * suspends the connection there, so the resume can never come first); it
 * runs without the pool lock.  Returns 0 (job->finish will be called exactly
 * once), or -1 when the queue is full or the pool is stopping (then
 * before_enqueue was not called). */
int srv_pool_submit(srv_job_t *job, void (*before_enqueue)(srv_job_t *));
/* Enqueue an item of an asynchronous job (server/jobs.c) on the background
 * queue: a worker takes it only when no interactive job is queued, so an
 * interactive request never waits behind items as long as the caller keeps
 * fewer items in flight than there are workers.  No connection, no
 * before_enqueue; the queue bound does not apply (the caller bounds its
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
