/* watch: the connection table, the client-gone poller, the request deadline
 * sweeper and the deferred malloc_trim, all on one thread (see watch.h). */
#define _GNU_SOURCE
#include "watch.h"

#include <malloc.h>
#include <poll.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <linux/sockios.h>
#include <time.h>
#include <unistd.h>

#include "log.h"
#include "metrics.h"

/* How often the thread wakes up without an event: the latency of noticing a
 * gone client or a passed request deadline. */
#define TICK_MS 100
/* malloc_trim walks every arena: at most this often. */
#define TRIM_INTERVAL_S 0.2

/* C_READ: the request was read and no answer is queued yet (computing
 * inline or suspended on a job); C_SEND: an answer is queued and not yet
 * done. */
typedef enum { C_FREE = 0, C_HEADERS, C_BODY, C_READ, C_SEND, C_CLOSING } conn_phase_t;

struct srv_conn {
    unsigned gen;            /* bumped on every open: tells a reused slot apart */
    int fd;
    /* Atomic, set by the connection's HTTP thread without the table lock
     * (three times a request); the sweeper moves a phase to C_CLOSING only
     * by compare-and-swap from the phase it judged, and since is stored
     * before the phase it belongs to (release), so the sweeper (acquire)
     * never judges a phase by an older clock. */
    int phase;               /* conn_phase_t */
    double since;            /* C_HEADERS: start of the header clock; C_BODY: end of the headers */
    size_t body_bytes;       /* atomic: body bytes received so far */
    srv_waiter_t *waiter;    /* suspended as this waiter of a job, or NULL */
    int gone;                /* the job was told this waiter went away */
    /* The watcher's own view of a C_SEND (no other thread uses these):
     * which answer (by its since), the socket's unsent-or-unacknowledged
     * byte count last seen, and when that count last moved. */
    double send_seen;
    int send_outq;
    double send_progress;
    srv_conn_t *next_free;
} __attribute__((aligned(64))); /* one cache line a slot: two HTTP threads
                                   setting their connections' phases do not
                                   write the same line */

static pthread_mutex_t wmu = PTHREAD_MUTEX_INITIALIZER;
static srv_conn_t *slots;
static size_t n_slots, high_water;   /* slots[0..high_water) have been used */
static srv_conn_t *free_list;
static double header_timeout, min_rate, send_timeout;
static int stopping;                 /* under wmu */
static int trim_pending;             /* atomic */
static pthread_t thread;
static int started;

static void *watch_main(void *arg);

/* The clock of the deadlines here: CLOCK_MONOTONIC_COARSE (the kernel's
 * last tick, a few milliseconds behind; reading it costs a fraction of a
 * precise read, twice a request), for deadlines of seconds. */
static double coarse_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC_COARSE, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int srv_watch_start(size_t n, double header_timeout_s, double min_body_rate, double send_timeout_s)
{
    slots = calloc(n ? n : 1, sizeof *slots);
    if (!slots)
        return -1;
    n_slots = n;
    high_water = 0;
    free_list = NULL;
    for (size_t i = n; i-- > 0;) {
        slots[i].next_free = free_list;
        free_list = &slots[i];
    }
    header_timeout = header_timeout_s;
    min_rate = min_body_rate;
    send_timeout = send_timeout_s;
    stopping = 0;
    if (pthread_create(&thread, NULL, watch_main, NULL) != 0) {
        free(slots);
        slots = NULL;
        return -1;
    }
    started = 1;
    return 0;
}

void srv_watch_stop(void)
{
    if (!started)
        return;
    pthread_mutex_lock(&wmu);
    stopping = 1;
    pthread_mutex_unlock(&wmu);
    pthread_join(thread, NULL);
    started = 0;
    free(slots);
    slots = NULL;
    n_slots = 0;
}

srv_conn_t *srv_watch_open(int fd)
{
    pthread_mutex_lock(&wmu);
    srv_conn_t *c = free_list;
    if (c) {
        free_list = c->next_free;
        c->next_free = NULL;
        c->gen++;
        c->fd = fd;
        double now = coarse_now();
        __atomic_store(&c->since, &now, __ATOMIC_RELAXED);
        __atomic_store_n(&c->phase, C_HEADERS, __ATOMIC_RELEASE);
        __atomic_store_n(&c->body_bytes, 0, __ATOMIC_RELAXED);
        c->waiter = NULL;
        c->gone = 0;
        c->send_seen = -1;
        size_t i = (size_t)(c - slots) + 1;
        if (i > high_water)
            high_water = i;
    }
    pthread_mutex_unlock(&wmu);
    return c;
}

void srv_watch_close(srv_conn_t *c)
{
    if (!c)
        return;
    pthread_mutex_lock(&wmu);
    __atomic_store_n(&c->phase, C_FREE, __ATOMIC_RELEASE);
    c->fd = -1;
    c->waiter = NULL;
    c->next_free = free_list;
    free_list = c;
    pthread_mutex_unlock(&wmu);
}

static void set_phase(srv_conn_t *c, conn_phase_t p)
{
    if (!c)
        return;
    if (p != C_READ) { /* no clock runs while a request is computed */
        double now = coarse_now();
        __atomic_store(&c->since, &now, __ATOMIC_RELAXED);
    }
    /* A connection the sweeper shut down stays CLOSING until it is closed. */
    int cur = __atomic_load_n(&c->phase, __ATOMIC_ACQUIRE);
    while (cur != C_CLOSING && cur != C_FREE &&
           !__atomic_compare_exchange_n(&c->phase, &cur, (int)p, 1, __ATOMIC_ACQ_REL, __ATOMIC_ACQUIRE))
        ;
}

void srv_watch_headers_done(srv_conn_t *c, int has_body)
{
    set_phase(c, has_body ? C_BODY : C_READ);
}

void srv_watch_body_bytes(srv_conn_t *c, size_t n)
{
    if (c)
        __atomic_fetch_add(&c->body_bytes, n, __ATOMIC_RELAXED);
}

void srv_watch_request_read(srv_conn_t *c) { set_phase(c, C_READ); }

void srv_watch_answer_queued(srv_conn_t *c) { set_phase(c, C_SEND); }

void srv_watch_request_done(srv_conn_t *c)
{
    if (c)
        __atomic_store_n(&c->body_bytes, 0, __ATOMIC_RELAXED);
    set_phase(c, C_HEADERS);
}

void srv_watch_suspend(srv_conn_t *c, srv_waiter_t *w)
{
    if (!c)
        return;
    pthread_mutex_lock(&wmu);
    c->waiter = w;
    c->gone = 0;
    pthread_mutex_unlock(&wmu);
}

void srv_watch_resume(srv_conn_t *c)
{
    if (!c)
        return;
    pthread_mutex_lock(&wmu);
    c->waiter = NULL;
    pthread_mutex_unlock(&wmu);
}

void srv_watch_trim_soon(void) { __atomic_store_n(&trim_pending, 1, __ATOMIC_RELAXED); }

/* Whether a queued answer has made no progress for send_timeout: the bytes
 * its socket holds unsent or unacknowledged (SIOCOUTQ) stayed the same, and
 * not zero, that long, so the client is not reading it (libmicrohttpd waits
 * for the socket to take more, with no deadline of its own).  Nothing
 * pending is not a stall: libmicrohttpd is producing (a job's stream
 * waiting for its next line) or about to finish. */
static int send_stalled(srv_conn_t *c, double since, double now)
{
    if (c->send_seen != since) { /* a new answer */
        c->send_seen = since;
        c->send_outq = -1;
    }
    int q = -1;
    if (ioctl(c->fd, SIOCOUTQ, &q) != 0 || q <= 0 || q != c->send_outq) {
        c->send_outq = q;
        c->send_progress = now;
        return 0;
    }
    return now - c->send_progress > send_timeout;
}

/* Under wmu: shut down the sockets of connections past their request or
 * answer deadline.  The slot is in use, so libmicrohttpd has not closed (let
 * alone reused) the descriptor yet. */
static void sweep(double now)
{
    for (size_t i = 0; i < high_water; i++) {
        srv_conn_t *c = &slots[i];
        int why = -1;
        int phase = __atomic_load_n(&c->phase, __ATOMIC_ACQUIRE);
        if (phase != C_HEADERS && phase != C_BODY && phase != C_SEND)
            continue;
        double since;
        __atomic_load(&c->since, &since, __ATOMIC_RELAXED);
        if (phase == C_HEADERS && now - since > header_timeout) {
            why = SRV_CLOSE_HEADER_DEADLINE;
        } else if (phase == C_BODY) {
            double elapsed = now - since;
            size_t got = __atomic_load_n(&c->body_bytes, __ATOMIC_RELAXED);
            if (elapsed > header_timeout && (double)got < min_rate * elapsed)
                why = SRV_CLOSE_BODY_RATE;
        } else if (phase == C_SEND && send_stalled(c, since, now)) {
            why = SRV_CLOSE_SEND_STALLED;
        }
        /* Only from the phase judged: a connection that moved on since
         * (its headers or body arrived, its answer was done) is left alone. */
        if (why < 0 ||
            !__atomic_compare_exchange_n(&c->phase, &phase, C_CLOSING, 0, __ATOMIC_ACQ_REL, __ATOMIC_ACQUIRE))
            continue;
        shutdown(c->fd, SHUT_RDWR);
        srv_metrics_conn_closed((srv_close_reason_t)why);
    }
}

static void *watch_main(void *arg)
{
    (void)arg;
    struct pollfd *pfd = calloc(n_slots ? n_slots : 1, sizeof *pfd);
    size_t *idx = calloc(n_slots ? n_slots : 1, sizeof *idx);
    unsigned *gen = calloc(n_slots ? n_slots : 1, sizeof *gen);
    srv_job_t **gone = calloc(n_slots ? n_slots : 1, sizeof *gone);
    srv_waiter_t **gone_w = calloc(n_slots ? n_slots : 1, sizeof *gone_w);
    if (!pfd || !idx || !gen || !gone || !gone_w) {
        srv_log("error", "msg=\"connection watcher: out of memory; disconnects and request "
                         "deadlines are not watched\"");
        free(pfd);
        free(idx);
        free(gen);
        free(gone);
        free(gone_w);
        return NULL;
    }
    double last_trim = 0;
    pthread_mutex_lock(&wmu);
    while (!stopping) {
        size_t n = 0;
        for (size_t i = 0; i < high_water; i++)
            if (slots[i].waiter && !slots[i].gone) {
                pfd[n].fd = slots[i].fd;
                pfd[n].events = POLLRDHUP;
                pfd[n].revents = 0;
                idx[n] = i;
                gen[n] = slots[i].gen;
                n++;
            }
        pthread_mutex_unlock(&wmu);
        if (n)
            poll(pfd, n, TICK_MS);
        else
            usleep(TICK_MS * 1000);
        pthread_mutex_lock(&wmu);
        size_t n_gone = 0;
        for (size_t k = 0; k < n; k++) {
            if (!(pfd[k].revents & (POLLRDHUP | POLLHUP | POLLERR)))
                continue;
            srv_conn_t *c = &slots[idx[k]];
            /* Same connection, still suspended on a job: the descriptor
             * polled was this connection's, and its waiter is alive (the
             * resume clears it under this lock first). */
            if (c->gen != gen[k] || !c->waiter || c->gone)
                continue;
            c->gone = 1;
            srv_job_ref(c->waiter->job);
            gone[n_gone] = c->waiter->job;
            gone_w[n_gone++] = c->waiter;
        }
        double now = coarse_now();
        sweep(now);
        pthread_mutex_unlock(&wmu);
        /* Outside the table lock: the pool resumes the waiter's connection
         * (which takes this lock in srv_watch_resume). */
        for (size_t k = 0; k < n_gone; k++) {
            srv_pool_waiter_gone(gone[k], gone_w[k]);
            srv_job_unref(gone[k]);
        }
        if (__atomic_load_n(&trim_pending, __ATOMIC_RELAXED) && now - last_trim >= TRIM_INTERVAL_S) {
            __atomic_store_n(&trim_pending, 0, __ATOMIC_RELAXED);
            malloc_trim(0);
            last_trim = now;
        }
        pthread_mutex_lock(&wmu);
    }
    pthread_mutex_unlock(&wmu);
    free(pfd);
    free(idx);
    free(gen);
    free(gone);
    free(gone_w);
    return NULL;
}
