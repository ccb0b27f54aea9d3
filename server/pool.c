/* pool: bounded job queue, worker threads, deadline timer, cancellation,
 * single flight of identical requests (see pool.h). */
#include "pool.h"

#include <errno.h>
#include <stdio.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "json_text.h"
#include "log.h"
#include "metrics.h"

static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t work_cv;     /* queue not empty, or stopping */
static pthread_cond_t timer_cv;    /* in-flight list changed, or stopping */
static pthread_cond_t idle_cv;     /* an in-flight job finished */
static srv_job_t *q_head, *q_tail;
static srv_job_t *bg_head, *bg_tail; /* background queue: items of asynchronous jobs */
static int n_busy;                 /* workers between taking a job and settling it */
static size_t q_len, q_cap, q_reserved;
static srv_job_t *inflight;        /* jobs whose finish has not been called */
static size_t n_inflight;
static int stopping, accepting;
static pthread_t *threads;
static int n_threads;
static pthread_t timer_thread;
static int timer_started;
static srv_pool_hooks_t hooks;

/* Single flight: the interactive jobs with a key that are queued or
 * running, by key (chained through fnext).  A job enters when its submit
 * reserves a queue slot and leaves when it is settled, both under mu, so a
 * job found here is live and a waiter added to it gets its answer. */
#define FLIGHT_BUCKETS 256
static srv_job_t *flight[FLIGHT_BUCKETS];

static unsigned flight_bucket(const char *key)
{
    unsigned h = 2166136261u;
    for (const unsigned char *p = (const unsigned char *)key; *p; p++)
        h = (h ^ *p) * 16777619u;
    return h % FLIGHT_BUCKETS;
}

/* Under mu. */
static srv_job_t *flight_find(const char *key)
{
    for (srv_job_t *j = flight[flight_bucket(key)]; j; j = j->fnext)
        if (strcmp(j->key, key) == 0)
            return j;
    return NULL;
}

/* Under mu. */
static void flight_add(srv_job_t *j)
{
    unsigned b = flight_bucket(j->key);
    j->fnext = flight[b];
    flight[b] = j;
    j->shared = 1;
}

/* Under mu. */
static void flight_remove(srv_job_t *j)
{
    for (srv_job_t **pp = &flight[flight_bucket(j->key)]; *pp; pp = &(*pp)->fnext)
        if (*pp == j) {
            *pp = j->fnext;
            break;
        }
    j->fnext = NULL;
    j->shared = 0;
}

/* A waiter's suspend and its resume may race (the job can settle on a
 * worker while the HTTP thread is still suspending the connection); the
 * handshake makes whichever side comes second call resume, so it always
 * follows the suspend and happens once. */
enum { W_SUSPENDING = 0, W_SUSPENDED, W_WOKEN };

static void waiter_wake(srv_waiter_t *w)
{
    if (atomic_exchange(&w->handshake, W_WOKEN) == W_SUSPENDED)
        w->resume(w);
}

static void waiter_suspend(srv_waiter_t *w)
{
    w->suspend(w);
    if (atomic_exchange(&w->handshake, W_SUSPENDED) == W_WOKEN)
        w->resume(w);
}

static void cond_init_mono(pthread_cond_t *cv)
{
    pthread_condattr_t a;
    pthread_condattr_init(&a);
    pthread_condattr_setclock(&a, CLOCK_MONOTONIC);
    pthread_cond_init(cv, &a);
    pthread_condattr_destroy(&a);
}

static struct timespec mono_ts(double t)
{
    struct timespec ts;
    ts.tv_sec = (time_t)t;
    ts.tv_nsec = (long)((t - (double)ts.tv_sec) * 1e9);
    if (ts.tv_nsec >= 1000000000L) {
        ts.tv_sec++;
        ts.tv_nsec -= 1000000000L;
    }
    return ts;
}

/* The budget's progress callback of a job nobody else watches: the phase
 * only (background items install their own, server/jobs.c). */
static void record_phase(void *user, double fraction, const char *phase)
{
    (void)fraction;
    srv_job_t *j = user;
    if (phase)
        atomic_store_explicit(&j->phase, phase, memory_order_relaxed);
}

const char *srv_job_phase(srv_job_t *job)
{
    return atomic_load_explicit(&job->phase, memory_order_relaxed);
}

const char *srv_phase_words(const char *phase)
{
    static const char *const words[][2] = {
        {"exact", "exact integration"}, {"bvi", "BVI quadrature"}, {"cbvi", "cBVI area integral"},
    };
    for (size_t i = 0; phase && i < sizeof words / sizeof words[0]; i++)
        if (strcmp(phase, words[i][0]) == 0)
            return words[i][1];
    return phase;
}

srv_job_t *srv_job_new(const api_endpoint_t *ep, void *req, const char *key, double deadline,
                       void (*finish)(srv_job_t *), srv_waiter_t *waiter)
{
    srv_job_t *j = calloc(1, sizeof *j);
    if (!j)
        return NULL;
    j->refs = 1;
    if (waiter) {
        waiter->job = j;
        waiter->next = NULL;
        waiter->gone = 0;
        atomic_init(&waiter->handshake, W_SUSPENDING);
        j->waiter_list = waiter;
        j->waiters = 1;
    }
    j->state = SRV_JOB_QUEUED;
    j->ep = ep;
    j->req = req;
    if (key)
        snprintf(j->key, sizeof j->key, "%s", key);
    j->deadline = deadline;
    atomic_init(&j->cancel, 0);
    j->budget = gd_budget_deadline(deadline);
    j->budget.cancel = &j->cancel;
    atomic_init(&j->phase, NULL);
    j->budget.progress = record_phase;
    j->budget.progress_user = j;
    j->finish = finish;
    api_error_init(&j->err);
    return j;
}

void srv_job_ref(srv_job_t *job)
{
    pthread_mutex_lock(&mu);
    job->refs++;
    pthread_mutex_unlock(&mu);
}

void srv_job_unref(srv_job_t *job)
{
    if (!job)
        return;
    pthread_mutex_lock(&mu);
    int left = --job->refs;
    pthread_mutex_unlock(&mu);
    if (left > 0)
        return;
    if (job->req && job->ep && job->ep->free_req)
        job->ep->free_req(job->req);
    free(job->body);
    free(job);
}

srv_job_state_t srv_job_state(srv_job_t *job)
{
    pthread_mutex_lock(&mu);
    srv_job_state_t s = job->state;
    pthread_mutex_unlock(&mu);
    return s;
}

/* Under mu. */
static void inflight_remove(srv_job_t *j)
{
    if (j->iprev)
        j->iprev->inext = j->inext;
    else if (inflight == j)
        inflight = j->inext;
    if (j->inext)
        j->inext->iprev = j->iprev;
    j->iprev = j->inext = NULL;
    j->enqueued = 0;
    n_inflight--;
    pthread_cond_broadcast(&idle_cv);
}

/* Under mu. */
static void inflight_add(srv_job_t *j)
{
    j->iprev = NULL;
    j->inext = inflight;
    if (inflight)
        inflight->iprev = j;
    inflight = j;
    j->enqueued = 1;
    n_inflight++;
}

/* Under mu: move a live job to a final state; returns 1 when this call won,
 * and then the caller must call deliver(j) once, without the lock.  Any
 * final state but DONE means nobody will read what the worker is
 * computing: the flag tells core to stop at its next budget check.  The job
 * leaves the single-flight table (a later identical request computes
 * afresh, or finds the cached answer) and its waiters are taken for
 * deliver. */
static int settle(srv_job_t *j, srv_job_state_t final)
{
    if (j->state != SRV_JOB_QUEUED && j->state != SRV_JOB_RUNNING)
        return 0;
    if (j->state == SRV_JOB_RUNNING)
        srv_metrics_add_gauge(SRV_GAUGE_JOBS_RUNNING, -1);
    j->state = final;
    if (final != SRV_JOB_DONE)
        atomic_store_explicit(&j->cancel, 1, memory_order_relaxed);
    if (j->shared)
        flight_remove(j);
    j->settled_waiters = j->waiter_list;
    j->waiter_list = NULL;
    /* A job settled between its submit's reservation and its enqueue (its
     * only waiter went away) was never listed. */
    if (j->enqueued)
        inflight_remove(j);
    return 1;
}

/* The settling call's work outside the lock: the owner's finish, then
 * every waiter resumed to read the same state and answer. */
static void deliver(srv_job_t *j)
{
    if (j->finish)
        j->finish(j);
    srv_waiter_t *w = j->settled_waiters;
    j->settled_waiters = NULL;
    while (w) {
        srv_waiter_t *nx = w->next;
        w->next = NULL;
        waiter_wake(w); /* w may be freed from here on */
        w = nx;
    }
}

static void run_job(srv_job_t *j)
{
    api_ctx_t ctx = { hooks.store, hooks.blob_get, hooks.blob_put, &j->budget };
    srv_log_context(j->log_ctx);
    api_error_t err;
    api_error_init(&err);
    char *body = NULL;
    size_t body_len = 0; /* known from the encoder: a 2.5 MB answer is not strlen'd again */
    if (j->ep->run_text) {
        body = j->ep->run_text(j->req, &ctx, &body_len, &err);
    } else {
        json_t *answer = j->ep->run(j->req, &ctx, &err);
        if (answer) {
            body = api_json_dump(answer, &body_len);
            json_decref(answer);
            if (!body)
                api_error_set(&err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
        }
    }
    if (!body && err.status == 0)
        api_error_set(&err, API_PROBLEM_INTERNAL, NULL, "the endpoint returned no answer and no error");
    /* A computation that failed once its deadline had passed failed because
     * of it (core reports a passed deadline as limit_exceeded, and only the
     * worker sees the clock's relation to the deadline): the answer is the
     * 504 the timer would have given, and it is counted like the timer's. */
    int expired = !body && j->deadline > 0 && srv_mono_time() >= j->deadline;
    if (expired) {
        char detail[sizeof err.detail];
        snprintf(detail, sizeof detail, "%s", err.detail);
        api_error_init(&err);
        api_error_set(&err, API_PROBLEM_DEADLINE_EXCEEDED, NULL,
                      "the computation passed its deadline: %s", detail);
    }

    pthread_mutex_lock(&mu);
    n_busy--;
    int won = settle(j, SRV_JOB_DONE);
    srv_job_state_t st = j->state;
    if (won) {
        j->body = body;
        j->body_len = body ? body_len : 0;
        j->err = err;
    }
    pthread_mutex_unlock(&mu);
    if (won) {
        if (expired) {
            srv_metrics_inc(SRV_CTR_JOBS_EXPIRED);
            srv_metrics_cancel(SRV_CANCEL_DEADLINE);
        }
        /* A cancelled computation's answer is not kept (a job item
         * DELETEd while it ran). */
        if (body && j->key[0] && hooks.cache_put && !atomic_load(&j->cancel))
            hooks.cache_put(j->key, body, j->body_len);
        deliver(j);
    } else {
        /* Only a result that arrives after its 504 is "late"; a cancelled
         * or abandoned job's was counted as a cancellation. */
        if (st == SRV_JOB_EXPIRED)
            srv_metrics_inc(SRV_CTR_JOBS_LATE_DROPPED);
        free(body);
    }
    srv_log_context(NULL);
}

static void *worker_main(void *arg)
{
    (void)arg;
    for (;;) {
        pthread_mutex_lock(&mu);
        while (!q_head && !bg_head && !stopping)
            pthread_cond_wait(&work_cv, &mu);
        if (!q_head && !bg_head) {
            pthread_mutex_unlock(&mu);
            return NULL;
        }
        srv_job_t *j;
        if (q_head) {
            /* Interactive jobs first: the background queue waits. */
            j = q_head;
            q_head = j->qnext;
            if (!q_head)
                q_tail = NULL;
            q_len--;
            srv_metrics_set_gauge(SRV_GAUGE_QUEUE_DEPTH, (long)q_len);
        } else {
            j = bg_head;
            bg_head = j->qnext;
            if (!bg_head)
                bg_tail = NULL;
        }
        j->qnext = NULL;
        int live = j->state == SRV_JOB_QUEUED;
        if (live) {
            j->state = SRV_JOB_RUNNING;
            srv_metrics_add_gauge(SRV_GAUGE_JOBS_RUNNING, 1);
            srv_metrics_inc(SRV_CTR_COMPUTATIONS);
            n_busy++;
        }
        pthread_mutex_unlock(&mu);
        if (live)
            run_job(j);
        srv_job_unref(j);
    }
}

/* Under mu: take a job that expired while queued out of the queue and drop
 * the queue's reference (the connection's and the caller's remain, so this
 * never frees it).  Left in the queue it held its slot until a worker got to
 * it: new requests were refused 503 queue_full behind answered jobs while
 * the worker was still finishing an overdue one. */
static void queue_remove(srv_job_t *j)
{
    srv_job_t **head = j->background ? &bg_head : &q_head;
    srv_job_t **tail = j->background ? &bg_tail : &q_tail;
    srv_job_t *prev = NULL;
    for (srv_job_t *q = *head; q; prev = q, q = q->qnext) {
        if (q != j)
            continue;
        if (prev)
            prev->qnext = j->qnext;
        else
            *head = j->qnext;
        if (*tail == j)
            *tail = prev;
        j->qnext = NULL;
        j->refs--;
        if (!j->background) {
            q_len--;
            srv_metrics_set_gauge(SRV_GAUGE_QUEUE_DEPTH, (long)q_len);
        }
        return;
    }
}

int srv_waiter_is_gone(srv_waiter_t *w)
{
    pthread_mutex_lock(&mu);
    int gone = w->gone;
    pthread_mutex_unlock(&mu);
    return gone;
}

void srv_pool_waiter_gone(srv_job_t *job, srv_waiter_t *w)
{
    pthread_mutex_lock(&mu);
    srv_waiter_t **pp = &job->waiter_list;
    while (*pp && *pp != w)
        pp = &(*pp)->next;
    if (!*pp) {
        /* Already resumed (the job was settled): nothing to take back. */
        pthread_mutex_unlock(&mu);
        return;
    }
    *pp = w->next;
    w->next = NULL;
    w->gone = 1;
    int won = 0;
    if (--job->waiters == 0) {
        if (job->state == SRV_JOB_QUEUED)
            queue_remove(job);
        won = settle(job, SRV_JOB_ABANDONED);
    }
    if (won)
        job->refs++;
    pthread_mutex_unlock(&mu);
    waiter_wake(w);
    if (!won)
        return;
    srv_metrics_cancel(SRV_CANCEL_CLIENT_GONE);
    deliver(job);
    srv_job_unref(job);
}

/* Answers overdue jobs with 504: waits until the earliest deadline among the
 * in-flight jobs (or a change to the list), then settles what is overdue. */
static void *timer_main(void *arg)
{
    (void)arg;
    pthread_mutex_lock(&mu);
    while (!stopping || n_inflight > 0) {
        double now = srv_mono_time(), next = now + 1.0;
        srv_job_t *due = NULL;
        for (srv_job_t *j = inflight, *nx; j; j = nx) {
            nx = j->inext;
            if (j->deadline > 0 && j->deadline <= now) {
                if (j->state == SRV_JOB_QUEUED)
                    queue_remove(j);
                settle(j, SRV_JOB_EXPIRED);
                j->refs++;
                /* Reuse iprev as the due-list link: the job left the
                 * in-flight list. */
                j->iprev = due;
                due = j;
            } else if (j->deadline > 0 && j->deadline < next) {
                next = j->deadline;
            }
        }
        if (due) {
            pthread_mutex_unlock(&mu);
            while (due) {
                srv_job_t *j = due;
                due = j->iprev;
                j->iprev = NULL;
                srv_metrics_inc(SRV_CTR_JOBS_EXPIRED);
                srv_metrics_cancel(SRV_CANCEL_DEADLINE);
                deliver(j);
                srv_job_unref(j);
            }
            pthread_mutex_lock(&mu);
            continue;
        }
        if (stopping && n_inflight == 0)
            break;
        struct timespec ts = mono_ts(next);
        pthread_cond_timedwait(&timer_cv, &mu, &ts);
    }
    pthread_mutex_unlock(&mu);
    return NULL;
}

int srv_pool_start(int workers, int queue_cap, const srv_pool_hooks_t *h)
{
    cond_init_mono(&work_cv);
    cond_init_mono(&timer_cv);
    cond_init_mono(&idle_cv);
    hooks = *h;
    q_cap = (size_t)queue_cap;
    stopping = 0;
    accepting = 1;
    threads = calloc((size_t)workers, sizeof *threads);
    if (!threads)
        return -1;
    for (int i = 0; i < workers; i++) {
        if (pthread_create(&threads[i], NULL, worker_main, NULL) != 0) {
            srv_log("error", "msg=\"cannot start worker thread\"");
            break;
        }
        n_threads++;
    }
    if (pthread_create(&timer_thread, NULL, timer_main, NULL) == 0)
        timer_started = 1;
    return n_threads == workers && timer_started ? 0 : -1;
}

srv_submit_t srv_pool_submit(srv_job_t *job, srv_job_t **joined)
{
    srv_waiter_t *w = job->waiter_list;
    if (joined)
        *joined = NULL;
    pthread_mutex_lock(&mu);
    if (accepting && w && job->key[0] && joined) {
        srv_job_t *f = flight_find(job->key);
        if (f) {
            /* The same computation is in flight: wait for its answer. */
            job->waiter_list = NULL;
            job->waiters = 0;
            w->job = f;
            w->next = f->waiter_list;
            f->waiter_list = w;
            f->waiters++;
            f->refs++;
            pthread_mutex_unlock(&mu);
            srv_metrics_inc(SRV_CTR_REQUESTS_COALESCED);
            waiter_suspend(w);
            *joined = f;
            return SRV_SUBMIT_JOINED;
        }
    }
    if (!accepting || q_len + q_reserved >= q_cap) {
        pthread_mutex_unlock(&mu);
        srv_metrics_inc(SRV_CTR_JOBS_REJECTED);
        return SRV_SUBMIT_REFUSED;
    }
    /* Reserve the slot, then suspend without holding the pool lock (the
     * suspend takes libmicrohttpd's own locks).  Identical requests from
     * now on join this job. */
    q_reserved++;
    if (w && job->key[0])
        flight_add(job);
    pthread_mutex_unlock(&mu);
    if (w)
        waiter_suspend(w);
    pthread_mutex_lock(&mu);
    q_reserved--;
    if (job->state != SRV_JOB_QUEUED) {
        /* Its waiters all went away meanwhile: settled (and resumed)
         * already, nothing to run. */
        pthread_mutex_unlock(&mu);
        return SRV_SUBMIT_QUEUED;
    }
    if (!accepting) {
        /* Shutdown began in between: the connections are suspended, so
         * they must be answered (503) rather than refused. */
        settle(job, SRV_JOB_CANCELLED);
        pthread_mutex_unlock(&mu);
        srv_metrics_inc(SRV_CTR_JOBS_CANCELLED);
        srv_metrics_cancel(SRV_CANCEL_SHUTDOWN);
        deliver(job);
        return SRV_SUBMIT_QUEUED;
    }
    job->refs++;
    /* Every worker busy: this interactive job waits in the queue (counted,
     * so a test can tell it never waited behind background items). */
    if (n_busy >= n_threads)
        srv_metrics_inc(SRV_CTR_TASKS_WAITED);
    job->qnext = NULL;
    if (q_tail)
        q_tail->qnext = job;
    else
        q_head = job;
    q_tail = job;
    q_len++;
    inflight_add(job);
    srv_metrics_set_gauge(SRV_GAUGE_QUEUE_DEPTH, (long)q_len);
    srv_metrics_inc(SRV_CTR_JOBS_SUBMITTED);
    pthread_cond_signal(&work_cv);
    pthread_cond_signal(&timer_cv);
    pthread_mutex_unlock(&mu);
    return SRV_SUBMIT_QUEUED;
}

int srv_pool_submit_background(srv_job_t *job)
{
    pthread_mutex_lock(&mu);
    if (!accepting) {
        pthread_mutex_unlock(&mu);
        return -1;
    }
    job->background = 1;
    job->refs++;
    job->qnext = NULL;
    if (bg_tail)
        bg_tail->qnext = job;
    else
        bg_head = job;
    bg_tail = job;
    inflight_add(job);
    pthread_cond_signal(&work_cv);
    pthread_cond_signal(&timer_cv);
    pthread_mutex_unlock(&mu);
    return 0;
}

int srv_pool_workers(void) { return n_threads; }

size_t srv_pool_depth(void)
{
    pthread_mutex_lock(&mu);
    size_t n = q_len;
    pthread_mutex_unlock(&mu);
    return n;
}

size_t srv_pool_capacity(void) { return q_cap; }

size_t srv_pool_inflight(void)
{
    pthread_mutex_lock(&mu);
    size_t n = n_inflight;
    pthread_mutex_unlock(&mu);
    return n;
}

void srv_pool_stop(double grace_s)
{
    pthread_mutex_lock(&mu);
    accepting = 0;
    struct timespec until = mono_ts(srv_mono_time() + grace_s);
    while (n_inflight > 0) {
        if (pthread_cond_timedwait(&idle_cv, &mu, &until) == ETIMEDOUT)
            break;
    }
    /* Cancel what is left: its connections are answered 503 now; a worker
     * still computing one stops at its next budget check (settle sets the
     * flag) and its result is dropped; queued ones never run. */
    srv_job_t *cancelled = NULL;
    while (inflight) {
        srv_job_t *j = inflight;
        if (j->state == SRV_JOB_QUEUED)
            queue_remove(j);
        settle(j, SRV_JOB_CANCELLED);
        j->refs++;
        j->iprev = cancelled;
        cancelled = j;
    }
    stopping = 1;
    pthread_cond_broadcast(&work_cv);
    pthread_cond_broadcast(&timer_cv);
    pthread_mutex_unlock(&mu);
    while (cancelled) {
        srv_job_t *j = cancelled;
        cancelled = j->iprev;
        j->iprev = NULL;
        srv_metrics_inc(SRV_CTR_JOBS_CANCELLED);
        srv_metrics_cancel(SRV_CANCEL_SHUTDOWN);
        deliver(j);
        srv_job_unref(j);
    }
    for (int i = 0; i < n_threads; i++)
        pthread_join(threads[i], NULL);
    if (timer_started)
        pthread_join(timer_thread, NULL);
    free(threads);
    threads = NULL;
    n_threads = 0;
    timer_started = 0;
}
