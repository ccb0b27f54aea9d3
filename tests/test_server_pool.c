/* test_server_pool: the worker pool through the real daemon: 32 concurrent
 * clients all get the answer a lone client gets, a full queue answers 503
 * with Retry-After, an overdue job answers 504 (and its late result is
 * dropped, not cached), and SIGTERM with requests in flight loses none of
 * the answered ones and exits 0 (in the sanitizer build, exit 0 also means
 * LeakSanitizer found no leak).  The slow job is POST /v1/connection with
 * many shapes; answers are compared with each other only. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include "api.h"
#include "daemon.h"

/* Every test asserts this: a missing endpoint fails the test (a skip would
 * let removing the endpoint pass). */
static int have_connection(void)
{
    int known = 0;
    return api_find("POST", "/v1/connection", &known) != NULL;
}

/* Exact decimal text for v in [-1, 1] with 3 decimals (no "-0.xxx" pitfalls). */
/* `extra` is spliced into the body (members with a trailing comma, or ""). */
static char *shapes_body_ex(int n, unsigned seed, const char *extra)
{
    size_t cap = (size_t)n * 24 + 128 + strlen(extra);
    char *b = malloc(cap);
    size_t len = (size_t)snprintf(b, cap, "{%s\"model\":{\"preset\":\"purcell\"},\"shapes\":[",
                                  extra);
    for (int i = 0; i < n; i++) {
        seed = seed * 1103515245u + 12345u;
        double a = ((seed >> 8) % 2001) / 1000.0 - 1.0;
        seed = seed * 1103515245u + 12345u;
        double c = ((seed >> 8) % 2001) / 1000.0 - 1.0;
        len += (size_t)snprintf(b + len, cap - len, "%s[%.3f,%.3f]", i ? "," : "", a, c);
    }
    snprintf(b + len, cap - len, "]}");
    return b;
}

static char *shapes_body(int n, unsigned seed)
{
    return shapes_body_ex(n, seed, "");
}

/* ---- 32 concurrent clients ---- */

#define N_CLIENTS 32
typedef struct {
    td_daemon_t *d;
    char *bodies[N_CLIENTS];
    td_response_t reference[N_CLIENTS];
    td_response_t got[N_CLIENTS];
    td_response_t models[N_CLIENTS];
} conc_t;

static void conc_client(int i, void *arg)
{
    conc_t *c = arg;
    td_post_json(c->d, "/v1/connection", c->bodies[i], &c->got[i]);
    td_get(c->d, "/v1/models", &c->models[i]);
}

static void test_concurrent_clients(void **state)
{
    (void)state;
    assert_true(have_connection());
    conc_t c;
    memset(&c, 0, sizeof c);
    td_daemon_t d;
    /* No cache, so every request goes through the pool. */
    assert_int_equal(td_daemon_start(&d, "--cache off --workers 2 --http-threads 2 --queue 64"), 0);
    c.d = &d;
    /* The reference: each request alone, one after the other.  Two
     * clients share each body, so equal requests run concurrently too. */
    for (int i = 0; i < N_CLIENTS; i++) {
        c.bodies[i] = shapes_body(200 + 10 * (i / 2), 1000u + (unsigned)(i / 2));
        if (i % 2 == 0) {
            assert_int_equal(td_post_json(&d, "/v1/connection", c.bodies[i], &c.reference[i]), 0);
            assert_int_equal(c.reference[i].status, 200);
        }
    }
    td_response_t models;
    assert_int_equal(td_get(&d, "/v1/models", &models), 0);
    td_parallel(N_CLIENTS, conc_client, &c);
    for (int i = 0; i < N_CLIENTS; i++) {
        const td_response_t *ref = &c.reference[i - i % 2];
        if (c.got[i].status != 200)
            fprintf(stderr, "client %d: %ld %s %.200s\n", i, c.got[i].status, c.got[i].error, c.got[i].body);
        assert_int_equal(c.got[i].status, 200);
        assert_int_equal(c.got[i].body_len, ref->body_len);
        assert_memory_equal(c.got[i].body, ref->body, ref->body_len);
        assert_int_equal(c.models[i].status, 200);
        assert_int_equal(c.models[i].body_len, models.body_len);
        assert_memory_equal(c.models[i].body, models.body, models.body_len);
    }
    for (int i = 0; i < N_CLIENTS; i++) {
        free(c.bodies[i]);
        td_response_free(&c.reference[i]);
        td_response_free(&c.got[i]);
        td_response_free(&c.models[i]);
    }
    td_response_free(&models);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* ---- queue full ---- */

#define N_SLOW 6
typedef struct {
    td_daemon_t *d;
    char *bodies[N_SLOW];
    td_response_t r[N_SLOW];
} slow_t;

static void slow_client(int i, void *arg)
{
    slow_t *s = arg;
    td_post_json(s->d, "/v1/connection", s->bodies[i], &s->r[i]);
}

static void test_queue_full(void **state)
{
    (void)state;
    assert_true(have_connection());
    td_daemon_t d;
    /* One worker, a queue of one: with six slow jobs at once at most two
     * can be accepted while the first computes; the others must get 503. */
    assert_int_equal(td_daemon_start(&d, "--cache off --workers 1 --queue 1 --http-threads 4"), 0);
    slow_t s;
    memset(&s, 0, sizeof s);
    s.d = &d;
    /* com_mean with derivatives goes through Taylor jets: a few hundred ms
     * per job (the middle frame alone answers 40000 shapes in a few ms, faster
     * than six clients can line up). */
    for (int i = 0; i < N_SLOW; i++)
        s.bodies[i] = shapes_body_ex(40000, 77u + (unsigned)i,
                                     "\"frame\":\"com_mean\",\"derivatives\":true,");
    td_parallel(N_SLOW, slow_client, &s);
    int ok = 0, busy = 0;
    for (int i = 0; i < N_SLOW; i++) {
        if (s.r[i].status == 200) {
            json_t *j = td_json(&s.r[i]);
            assert_non_null(j);
            assert_int_equal(json_array_size(json_object_get(j, "A")), 40000);
            json_decref(j);
            ok++;
        } else {
            json_decref(td_assert_problem(&s.r[i], 503, NULL));
            assert_non_null(td_header(&s.r[i], "Retry-After"));
            assert_true(atoi(td_header(&s.r[i], "Retry-After")) >= 1);
            busy++;
        }
    }
    assert_true(ok >= 1);
    assert_true(busy >= 1);
    assert_true(td_metric(&d, "gaitd_jobs_rejected_total") == busy);
    for (int i = 0; i < N_SLOW; i++) {
        free(s.bodies[i]);
        td_response_free(&s.r[i]);
    }
    /* Once idle it accepts work again. */
    char *small = shapes_body(5, 1);
    td_response_t r;
    assert_int_equal(td_post_json(&d, "/v1/connection", small, &r), 0);
    assert_int_equal(r.status, 200);
    td_response_free(&r);
    free(small);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* ---- deadline ---- */

static void test_deadline(void **state)
{
    (void)state;
    assert_true(have_connection());
    td_daemon_t d;
    /* 1 ms cannot fit 50,000 evaluations plus encoding 300,000 numbers. */
    assert_int_equal(td_daemon_start(&d, "--deadline-ms 1 --workers 1"), 0);
    char *body = shapes_body(50000, 4242);
    td_response_t r;
    assert_int_equal(td_post_json(&d, "/v1/connection", body, &r), 0);
    json_decref(td_assert_problem(&r, 504, NULL));
    td_response_free(&r);
    /* The late result is not cached: the same request is 504 again, not a HIT. */
    assert_int_equal(td_post_json(&d, "/v1/connection", body, &r), 0);
    json_decref(td_assert_problem(&r, 504, NULL));
    td_response_free(&r);
    /* Either the timer answered or core noticed the deadline first and the
     * worker turned limit_exceeded into 504; gaitd_jobs_expired_total counts
     * both (it missed the worker's). */
    assert_true(td_metric(&d, "gaitd_requests_total{endpoint=\"connection\",status=\"504\"}") == 2);
    assert_true(td_metric(&d, "gaitd_jobs_expired_total") == 2);
    assert_true(td_metric(&d, "gaitd_cancellations_total{cause=\"deadline\"}") == 2);
    assert_true(td_metric(&d, "gaitd_cache_stores_total") == 0);
    /* The daemon still serves. */
    assert_int_equal(td_get(&d, "/healthz", &r), 0);
    assert_int_equal(r.status, 200);
    td_response_free(&r);
    free(body);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* ---- jobs that expire while queued ---- */

#define N_QUEUED 12
typedef struct {
    td_daemon_t *d;
    char *bodies[N_QUEUED];
    td_response_t r[N_QUEUED];
} queued_t;

static void queued_client(int i, void *arg)
{
    queued_t *q = arg;
    td_post_json(q->d, "/v1/connection", q->bodies[i], &q->r[i]);
}

static long healthz_queue(const td_daemon_t *d, const char *member)
{
    td_response_t r;
    long v = -1;
    if (td_get(d, "/healthz", &r) == 0 && r.status == 200) {
        json_t *j = td_json(&r);
        json_t *x = json_object_get(json_object_get(j, "queue"), member);
        v = json_is_integer(x) ? (long)json_integer_value(x) : -1;
        json_decref(j);
    }
    td_response_free(&r);
    return v;
}

/* Guards the queue links of a job the deadline timer expires while it is
 * still queued: the timer cleared that job's queue link, which cut every job
 * behind it out of the queue.  They were never run (504 at their deadline
 * instead of a chance to compute), their queue slots were never given back
 * (an idle daemon reported a queue depth of 18 after three bursts; a few more
 * and every request got 503 queue_full) and the sanitizer build leaked them.
 * Also guards the slot of a job expired in the queue: it stayed counted until
 * the worker reached it, so a burst after answered 504s could be refused 503
 * queue_full while the worker was still finishing an overdue solve (seen in
 * the sanitizer build); now the queue is empty once every answer is in.
 * One worker, twelve jobs at once, each a minimum-perturbation field of 201
 * nodes per side (about a second; the 100 ms deadline stops it): the first
 * runs, the others expire in the queue.  Once every answer is in, the queue
 * must drain to 0 and a small request must be computed. */
static void test_expired_in_queue(void **state)
{
    (void)state;
    assert_true(have_connection());
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache off --workers 1 --queue 16 --deadline-ms 100 "
                                         "--http-threads 4"), 0);
    queued_t q;
    memset(&q, 0, sizeof q);
    q.d = &d;
    int n504 = 0;
    for (int round = 0; round < 3; round++) {
        for (int i = 0; i < N_QUEUED; i++)
            q.bodies[i] = shapes_body_ex(1, 900u + (unsigned)i,
                                         "\"frame\":\"minimum_perturbation\","
                                         "\"frame_options\":{\"grid\":201},");
        td_parallel(N_QUEUED, queued_client, &q);
        for (int i = 0; i < N_QUEUED; i++) {
            if (q.r[i].status != 200) {
                json_decref(td_assert_problem(&q.r[i], 504, NULL));
                n504++;
            }
            free(q.bodies[i]);
            td_response_free(&q.r[i]);
        }
        /* Every job left the queue before its answer was made (run by the
         * worker, or taken out by the timer when it expired there), so the
         * queue is empty now, whatever the worker is still finishing. */
        assert_int_equal(healthz_queue(&d, "depth"), 0);
    }
    /* Every 504 a client saw is counted, whether the timer or the worker
     * found the deadline passed. */
    assert_true(n504 > 0);
    assert_true(td_metric(&d, "gaitd_jobs_expired_total") == n504);
    char *small = shapes_body(5, 1);
    td_response_t r;
    assert_int_equal(td_post_json(&d, "/v1/connection", small, &r), 0);
    assert_int_equal(r.status, 200);
    td_response_free(&r);
    free(small);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* ---- a client that hangs up while its job is in the pool ---- */

/* Sends `body` as a POST to /v1/connection on a raw socket, waits until the
 * job is in the pool (the daemon's n-th submission), and closes without
 * reading the answer. */
static void post_and_hang_up(const td_daemon_t *d, const char *body, int nth)
{
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    assert_true(fd >= 0);
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)d->port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    assert_int_equal(connect(fd, (struct sockaddr *)&a, sizeof a), 0);
    char head[256];
    int hl = snprintf(head, sizeof head, "POST /v1/connection HTTP/1.1\r\nHost: x\r\n"
                      "Content-Type: application/json\r\nContent-Length: %zu\r\n\r\n", strlen(body));
    assert_int_equal(write(fd, head, (size_t)hl), hl);
    assert_int_equal(write(fd, body, strlen(body)), (ssize_t)strlen(body));
    int in_pool = 0;
    for (int i = 0; i < 2000 && !in_pool; i++) {
        in_pool = td_metric(d, "gaitd_jobs_submitted_total") >= nth;
        if (!in_pool)
            usleep(5000);
    }
    assert_true(in_pool);
    close(fd);
}

#define N_GONE 8
/* Guards the count of suspended connections: it was decremented only when
 * the answer was made after the resume, but a client that hung up while its
 * job was in the pool may be closed on the resume without another handler
 * call, so gaitd_connections_suspended stayed above 0 for good (1 or 2 of 6
 * such clients in every run) and every later shutdown waited the full 5 s
 * for those connections (and logged that requests were still being
 * answered).  Eight clients hang up with their 81-node field solves queued
 * behind one worker; once the jobs are over the gauge must come back to 0. */
static void test_client_gone_while_queued(void **state)
{
    (void)state;
    assert_true(have_connection());
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache off --workers 1"), 0);
    for (int i = 0; i < N_GONE; i++) {
        char *body = shapes_body_ex(1, 7u + (unsigned)i, "\"frame\":\"minimum_perturbation\","
                                                        "\"frame_options\":{\"grid\":81},");
        post_and_hang_up(&d, body, i + 1);
        free(body);
    }
    double suspended = -1;
    for (int i = 0; i < 1200 && suspended != 0; i++) {
        suspended = td_metric(&d, "gaitd_connections_suspended");
        if (suspended != 0)
            usleep(50000);
    }
    assert_true(suspended == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* ---- shutdown with requests in flight ---- */

#define N_FLIGHT 4
static void *run_clients(void *arg)
{
    td_parallel(N_FLIGHT, slow_client, arg);
    return NULL;
}

/* SIGTERM once every client's job is in the pool; then every answer that
 * arrived is whole: a 200 with all shapes, or (cancelled) a 503 problem. */
static void shutdown_with(const char *flags, int expect_all_ok)
{
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    slow_t s;
    memset(&s, 0, sizeof s);
    s.d = &d;
    for (int i = 0; i < N_FLIGHT; i++)
        s.bodies[i] = shapes_body(20000, 500u + (unsigned)i);
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, run_clients, &s), 0);
    int submitted = 0;
    for (int i = 0; i < 2000 && !submitted; i++) {
        submitted = td_metric(&d, "gaitd_jobs_submitted_total") >= N_FLIGHT;
        if (!submitted)
            usleep(5000);
    }
    assert_true(submitted);
    assert_int_equal(td_daemon_kill(&d, SIGTERM), 0);
    pthread_join(t, NULL);
    assert_int_equal(td_daemon_wait(&d, 120.0), 0);
    int ok = 0;
    for (int i = 0; i < N_FLIGHT; i++) {
        if (s.r[i].status == 200) {
            json_t *j = td_json(&s.r[i]);
            assert_non_null(j);
            assert_int_equal(json_array_size(json_object_get(j, "A")), 20000);
            json_decref(j);
            ok++;
        } else {
            json_decref(td_assert_problem(&s.r[i], 503, NULL));
        }
        free(s.bodies[i]);
        td_response_free(&s.r[i]);
    }
    if (expect_all_ok)
        assert_int_equal(ok, N_FLIGHT);
}

static void test_shutdown_in_flight(void **state)
{
    (void)state;
    assert_true(have_connection());
    /* A grace period long enough for all four: every one is answered 200. */
    shutdown_with("--cache off --workers 1 --queue 8 --grace-ms 60000", 1);
    /* No grace: the running job may finish, queued ones are cancelled (503). */
    shutdown_with("--cache off --workers 1 --queue 8 --grace-ms 0", 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_concurrent_clients),
        cmocka_unit_test(test_queue_full),
        cmocka_unit_test(test_deadline),
        cmocka_unit_test(test_expired_in_queue),
        cmocka_unit_test(test_client_gone_while_queued),
        cmocka_unit_test(test_shutdown_in_flight),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
