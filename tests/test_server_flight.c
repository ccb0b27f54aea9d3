/* test_server_flight: identical requests computed once (single flight),
 * through the real daemon on loopback.
 *
 * - 8 identical uncached requests at once make one computation
 *   (gaitd_computations_total before and after), and all 8 get the same
 *   bytes and ETag as a lone client; the other 7 are counted in
 *   gaitd_requests_coalesced_total and say X-Cache: COALESCED, the one
 *   whose job computed it MISS (BYPASS with --cache off); the same request
 *   afterwards is a HIT.
 * - A failure (a 422 found while computing, a 504 deadline) reaches every
 *   waiter, and is not cached: the same request afterwards computes again.
 * - One waiter hanging up does not cancel the computation the others wait
 *   for (not even the first one's, which made it); all of them hanging up
 *   cancels it, which frees the worker long before the computation would
 *   have ended ("long before" measured against the same request's full
 *   time in the same daemon, as in test_server_cancel).
 * - Two different requests that need the same minimum-perturbation field
 *   at once solve it once (gaitd_minpert_fields_solved_total), also when
 *   the request solving it goes away and the other takes over.
 *
 * Requests are made to queue deterministically: a daemon with one worker
 * is first kept busy by a long computation (a perfect-fluid optimal-gait
 * search with the tightest tolerances, seconds of shooting), the identical
 * requests queue behind it and join one job (the test waits until
 * /metrics counts them), then the long computation's client hangs up and
 * the worker takes the shared job. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "api.h"
#include "daemon.h"

static int have(const char *method, const char *path)
{
    int known = 0;
    return api_find(method, path, &known) != NULL;
}

static const char *const long_gait =
    "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"bound\":1.5,"
    "\"search\":{\"samples\":400},"
    "\"tolerance\":{\"rtol\":1e-13,\"atol\":1e-15,\"phi1_0\":1e-13}}";
/* Another long search (a different cache key, the same field). */
static const char *const long_gait_2 =
    "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"bound\":1.5,"
    "\"search\":{\"samples\":399},"
    "\"tolerance\":{\"rtol\":1e-13,\"atol\":1e-15,\"phi1_0\":1e-13}}";
/* Stores the minimum-perturbation field the long searches use, so that
 * they time their shooting alone. */
static const char *const warm_gait =
    "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"bound\":1.5,\"search\":{\"samples\":2}}";
static const char *const shared_request =
    "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0.25,-0.5],[0.5,0.125],[-1,0.75]]}";
/* Valid, but fails while computing: the shape lies outside the frame's region. */
static const char *const failing_request =
    "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[2.0,-0.5]],\"frame\":\"minimum_perturbation\","
    "\"frame_options\":{\"region\":{\"phi1\":[-1,1],\"phi2\":[-1,1]}}}";
static const char *const small_connection =
    "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0.25,-0.5]]}";

/* Busies the only worker with the long search; returns its socket (close
 * it to cancel the search). */
static int occupy_worker(const td_daemon_t *d)
{
    json_decref(td_post_ok(d, "/v1/optimal-gait", warm_gait, NULL));
    int fd = td_post_unread(d, "/v1/optimal-gait", long_gait);
    assert_true(td_wait_metric(d, "gaitd_jobs_running", 1, 60) == 1);
    return fd;
}

#define MAX_CLIENTS 8
typedef struct {
    const td_daemon_t *d;
    const char *path, *body;
    pthread_t t[MAX_CLIENTS];
    td_response_t r[MAX_CLIENTS];
    int n;
} clients_t;

typedef struct {
    clients_t *c;
    int i;
} client_arg_t;

static client_arg_t client_args[MAX_CLIENTS];

static void *client_main(void *p)
{
    client_arg_t *a = p;
    td_request_ex(a->c->d, "POST", a->c->path, (const char *const[]){"Content-Type: application/json",
                                                                      NULL},
                  a->c->body, strlen(a->c->body), 600, &a->c->r[a->i]);
    return NULL;
}

static void clients_start(clients_t *c, const td_daemon_t *d, const char *path, const char *body,
                          int n)
{
    memset(c, 0, sizeof *c);
    c->d = d;
    c->path = path;
    c->body = body;
    c->n = n;
    for (int i = 0; i < n; i++) {
        client_args[i].c = c;
        client_args[i].i = i;
        assert_int_equal(pthread_create(&c->t[i], NULL, client_main, &client_args[i]), 0);
    }
}

static void clients_join(clients_t *c)
{
    for (int i = 0; i < c->n; i++)
        pthread_join(c->t[i], NULL);
}

static void clients_free(clients_t *c)
{
    for (int i = 0; i < c->n; i++)
        td_response_free(&c->r[i]);
}

/* How many of the answers say X-Cache: value. */
static int count_xcache(const clients_t *c, const char *value)
{
    int n = 0;
    for (int i = 0; i < c->n; i++) {
        const char *x = td_header(&c->r[i], "X-Cache");
        n += x && strcmp(x, value) == 0;
    }
    return n;
}

/* Every answer has `status` and the same body (and ETag) as r[0]. */
static void assert_same_answers(const clients_t *c, long status)
{
    for (int i = 0; i < c->n; i++) {
        if (c->r[i].status != status)
            fprintf(stderr, "client %d: %ld %s %s\n", i, c->r[i].status, c->r[i].error,
                    c->r[i].body ? c->r[i].body : "");
        assert_int_equal(c->r[i].status, status);
        assert_int_equal(c->r[i].body_len, c->r[0].body_len);
        assert_memory_equal(c->r[i].body, c->r[0].body, c->r[0].body_len);
        const char *e0 = td_header(&c->r[0], "ETag"), *ei = td_header(&c->r[i], "ETag");
        assert_true((e0 == NULL) == (ei == NULL));
        if (e0)
            assert_string_equal(ei, e0);
    }
}

static void test_identical_requests_computed_once(void **state)
{
    (void)state;
    assert_true(have("POST", "/v1/optimal-gait"));
    assert_true(have("POST", "/v1/connection"));
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache off --workers 1 --deadline-ms 600000"), 0);
    int blocker = occupy_worker(&d);
    double computed0 = td_metric(&d, "gaitd_computations_total");
    double coalesced0 = td_metric(&d, "gaitd_requests_coalesced_total");
    assert_true(computed0 == 2); /* the warm-up and the long search */
    assert_true(coalesced0 == 0);

    clients_t c;
    clients_start(&c, &d, "/v1/connection", shared_request, 8);
    /* All 8 wait: one job in the queue, the other 7 joined it. */
    assert_true(td_wait_metric(&d, "gaitd_requests_coalesced_total", 7, 60) == 7);
    assert_true(td_wait_metric(&d, "gaitd_connections_suspended", 9, 60) == 9);
    assert_true(td_metric(&d, "gaitd_queue_depth") == 1);
    close(blocker);
    clients_join(&c);
    assert_same_answers(&c, 200);
    assert_non_null(td_header(&c.r[0], "ETag"));
    /* The one whose job computed it (nothing looked up or stored) and the
     * 7 that joined it. */
    assert_int_equal(count_xcache(&c, "BYPASS"), 1);
    assert_int_equal(count_xcache(&c, "COALESCED"), 7);
    /* One computation for the 8 (the long search was cancelled, not run
     * again). */
    assert_true(td_metric(&d, "gaitd_computations_total") == computed0 + 1);
    assert_true(td_metric(&d, "gaitd_requests_coalesced_total") == 7);
    assert_true(td_metric(&d, "gaitd_requests_total{endpoint=\"connection\",status=\"200\"}") == 8);

    /* The shared answer is the one a lone client gets. */
    td_response_t lone;
    json_decref(td_post_ok(&d, "/v1/connection", shared_request, &lone));
    assert_int_equal(lone.body_len, c.r[0].body_len);
    assert_memory_equal(lone.body, c.r[0].body, lone.body_len);
    assert_string_equal(td_header(&lone, "ETag"), td_header(&c.r[0], "ETag"));
    td_response_free(&lone);
    assert_true(td_metric(&d, "gaitd_computations_total") == computed0 + 2);
    clients_free(&c);
    assert_true(td_wait_metric(&d, "gaitd_connections_suspended", 0, 30) == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* With the cache on: one MISS (the request whose job computed the answer),
 * the others COALESCED, all with the same bytes and ETag; then the answer
 * is stored, and the same request is a HIT. */
static void test_coalesced_answers_say_so(void **state)
{
    (void)state;
    assert_true(have("POST", "/v1/optimal-gait"));
    assert_true(have("POST", "/v1/connection"));
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--workers 1 --deadline-ms 600000"), 0);
    int blocker = occupy_worker(&d);
    clients_t c;
    clients_start(&c, &d, "/v1/connection", shared_request, 3);
    assert_true(td_wait_metric(&d, "gaitd_requests_coalesced_total", 2, 60) == 2);
    close(blocker);
    clients_join(&c);
    assert_same_answers(&c, 200);
    assert_int_equal(count_xcache(&c, "MISS"), 1);
    assert_int_equal(count_xcache(&c, "COALESCED"), 2);
    td_response_t again;
    json_decref(td_post_ok(&d, "/v1/connection", shared_request, &again));
    assert_string_equal(td_header(&again, "X-Cache"), "HIT");
    assert_string_equal(td_header(&again, "ETag"), td_header(&c.r[0], "ETag"));
    assert_int_equal(again.body_len, c.r[0].body_len);
    assert_memory_equal(again.body, c.r[0].body, again.body_len);
    td_response_free(&again);
    clients_free(&c);
    assert_true(td_metric(&d, "gaitd_requests_coalesced_total") == 2);
    assert_true(td_wait_metric(&d, "gaitd_connections_suspended", 0, 30) == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static double time_post_ok(const td_daemon_t *d, const char *path, const char *body)
{
    double t0 = td_now();
    json_decref(td_post_ok(d, path, body, NULL));
    return td_now() - t0;
}

static void test_failure_reaches_every_waiter(void **state)
{
    (void)state;
    assert_true(have("POST", "/v1/optimal-gait"));
    assert_true(have("POST", "/v1/connection"));
    /* A 422 found by the computation, with the cache on: shared, not stored. */
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--workers 1 --deadline-ms 600000"), 0);
    json_decref(td_post_ok(&d, "/v1/optimal-gait", warm_gait, NULL));
    double full = time_post_ok(&d, "/v1/optimal-gait", long_gait_2);
    int blocker = occupy_worker(&d);
    double computed0 = td_metric(&d, "gaitd_computations_total");
    clients_t c;
    clients_start(&c, &d, "/v1/connection", failing_request, 3);
    assert_true(td_wait_metric(&d, "gaitd_requests_coalesced_total", 2, 60) == 2);
    close(blocker);
    clients_join(&c);
    assert_same_answers(&c, 422);
    json_decref(td_assert_problem(&c.r[0], 422, "/frame_options/region/phi1"));
    assert_true(td_metric(&d, "gaitd_computations_total") == computed0 + 1);
    clients_free(&c);
    /* Not cached: the next identical request computes it again. */
    td_response_t again;
    assert_int_equal(td_post_json(&d, "/v1/connection", failing_request, &again), 0);
    json_decref(td_assert_problem(&again, 422, "/frame_options/region/phi1"));
    td_response_free(&again);
    assert_true(td_metric(&d, "gaitd_computations_total") == computed0 + 2);
    assert_int_equal(td_daemon_stop(&d), 0);

    /* A 504: with a deadline of a quarter of a long search's measured
     * time, the long search holds the worker until its deadline, the shared
     * job of three identical long searches then runs only for the
     * milliseconds by which its own deadline is later, and all three get
     * the 504. */
    td_daemon_t e;
    char flags[128];
    snprintf(flags, sizeof flags, "--cache off --workers 1 --deadline-ms %ld",
             (long)(full * 1000 / 4) + 1);
    assert_int_equal(td_daemon_start(&e, flags), 0);
    int busy = occupy_worker(&e);
    double expired0 = td_metric(&e, "gaitd_jobs_expired_total");
    clients_start(&c, &e, "/v1/optimal-gait", long_gait_2, 3);
    assert_true(td_wait_metric(&e, "gaitd_requests_coalesced_total", 2, 60) == 2);
    clients_join(&c);
    close(busy);
    assert_same_answers(&c, 504);
    json_decref(td_assert_problem(&c.r[0], 504, NULL));
    /* The long search and the shared job: two 504s for four clients. */
    assert_true(td_metric(&e, "gaitd_jobs_expired_total") == expired0 + 2);
    clients_free(&c);
    assert_int_equal(td_daemon_stop(&e), 0);
}

static void test_waiters_going_away(void **state)
{
    (void)state;
    assert_true(have("POST", "/v1/optimal-gait"));
    assert_true(have("POST", "/v1/connection"));
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache off --workers 1 --deadline-ms 600000"), 0);
    json_decref(td_post_ok(&d, "/v1/optimal-gait", warm_gait, NULL));
    double full = time_post_ok(&d, "/v1/optimal-gait", long_gait);
    double computed0 = td_metric(&d, "gaitd_computations_total");

    /* The client whose request made the job hangs up; the two that joined
     * it still get the answer of the one computation. */
    int first = td_post_unread(&d, "/v1/optimal-gait", long_gait);
    assert_true(td_wait_metric(&d, "gaitd_jobs_running", 1, 60) == 1);
    clients_t c;
    clients_start(&c, &d, "/v1/optimal-gait", long_gait, 2);
    assert_true(td_wait_metric(&d, "gaitd_requests_coalesced_total", 2, 60) == 2);
    assert_true(td_wait_metric(&d, "gaitd_connections_suspended", 3, 60) == 3);
    close(first);
    /* Its connection is let go at once (the others stay suspended). */
    assert_true(td_wait_metric(&d, "gaitd_connections_suspended", 2, 60) == 2);
    assert_true(td_metric(&d, "gaitd_cancellations_total{cause=\"client_gone\"}") == 0);
    assert_true(td_metric(&d, "gaitd_jobs_running") == 1);
    clients_join(&c);
    assert_same_answers(&c, 200);
    clients_free(&c);
    assert_true(td_metric(&d, "gaitd_computations_total") == computed0 + 1);
    assert_true(td_metric(&d, "gaitd_cancellations_total{cause=\"client_gone\"}") == 0);

    /* All three hang up: the computation is cancelled and the worker free. */
    int fds[3];
    fds[0] = td_post_unread(&d, "/v1/optimal-gait", long_gait);
    assert_true(td_wait_metric(&d, "gaitd_jobs_running", 1, 60) == 1);
    fds[1] = td_post_unread(&d, "/v1/optimal-gait", long_gait);
    fds[2] = td_post_unread(&d, "/v1/optimal-gait", long_gait);
    assert_true(td_wait_metric(&d, "gaitd_requests_coalesced_total", 4, 60) == 4);
    double t0 = td_now();
    for (int i = 0; i < 3; i++)
        close(fds[i]);
    assert_true(td_wait_metric(&d, "gaitd_cancellations_total{cause=\"client_gone\"}", 1, 60) == 1);
    double next = time_post_ok(&d, "/v1/connection", small_connection);
    double waited = td_now() - t0;
    fprintf(stderr, "  full computation %.3f s; next request answered %.3f s after the last "
                    "waiter hung up (its own time %.3f s)\n", full, waited, next);
    assert_true(waited < 0.5 * full);
    assert_true(td_metric(&d, "gaitd_computations_total") == computed0 + 3);
    /* The answered searches: the timed one and the two shared. */
    assert_true(td_metric(&d, "gaitd_requests_total{endpoint=\"optimal_gait\",status=\"200\"}") == 4);
    assert_true(td_metric(&d, "gaitd_jobs_late_results_dropped_total") == 0);
    assert_true(td_wait_metric(&d, "gaitd_connections_suspended", 0, 30) == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* Two /v1/connection requests at different shapes (different answers and
 * cache keys) in the same minimum-perturbation frame, on a grid whose solve
 * takes seconds. */
static const char *const field_a =
    "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0.25,-0.5]],\"frame\":\"minimum_perturbation\","
    "\"frame_options\":{\"grid\":121}}";
static const char *const field_b =
    "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0.5,0.125]],\"frame\":\"minimum_perturbation\","
    "\"frame_options\":{\"grid\":121}}";

typedef struct {
    const td_daemon_t *d;
    const char *body;
    td_response_t r;
} one_post_t;

static void *one_post_main(void *p)
{
    one_post_t *o = p;
    td_post_json(o->d, "/v1/connection", o->body, &o->r);
    return NULL;
}

static void test_minpert_field_solved_once(void **state)
{
    (void)state;
    assert_true(have("POST", "/v1/connection"));
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache off --workers 2 --deadline-ms 600000"), 0);
    assert_true(td_metric(&d, "gaitd_minpert_fields_solved_total") == 0);
    one_post_t a = { &d, field_a, { 0 } }, b = { &d, field_b, { 0 } };
    pthread_t ta, tb;
    assert_int_equal(pthread_create(&ta, NULL, one_post_main, &a), 0);
    assert_int_equal(pthread_create(&tb, NULL, one_post_main, &b), 0);
    pthread_join(ta, NULL);
    pthread_join(tb, NULL);
    assert_int_equal(a.r.status, 200);
    assert_int_equal(b.r.status, 200);
    assert_true(td_metric(&d, "gaitd_minpert_fields_solved_total") == 1);
    /* Different requests: both computed. */
    assert_true(td_metric(&d, "gaitd_computations_total") == 2);
    td_response_free(&a.r);
    assert_int_equal(td_daemon_stop(&d), 0);

    /* The request solving the field goes away: the one waiting for it
     * solves it instead, once. */
    td_daemon_t e;
    assert_int_equal(td_daemon_start(&e, "--cache off --workers 2 --deadline-ms 600000"), 0);
    int fd = td_post_unread(&e, "/v1/connection", field_a);
    assert_true(td_wait_metric(&e, "gaitd_jobs_running", 1, 60) == 1);
    one_post_t w = { &e, field_b, { 0 } };
    pthread_t tw;
    assert_int_equal(pthread_create(&tw, NULL, one_post_main, &w), 0);
    assert_true(td_wait_metric(&e, "gaitd_minpert_fields_shared_total", 1, 60) == 1);
    close(fd);
    pthread_join(tw, NULL);
    assert_int_equal(w.r.status, 200);
    assert_true(td_metric(&e, "gaitd_cancellations_total{cause=\"client_gone\"}") == 1);
    assert_true(td_metric(&e, "gaitd_minpert_fields_solved_total") == 1);
    /* The same answer as daemon d's, whose field was solved alone. */
    assert_int_equal(w.r.body_len, b.r.body_len);
    assert_memory_equal(w.r.body, b.r.body, b.r.body_len);
    td_response_free(&w.r);
    td_response_free(&b.r);
    assert_int_equal(td_daemon_stop(&e), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identical_requests_computed_once),
        cmocka_unit_test(test_coalesced_answers_say_so),
        cmocka_unit_test(test_failure_reaches_every_waiter),
        cmocka_unit_test(test_waiters_going_away),
        cmocka_unit_test(test_minpert_field_solved_once),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
