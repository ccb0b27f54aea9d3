/* test_server_shutdown: SIGTERM through the real daemon.
 *
 * - While a computation drains (long --grace-ms), a new connection is turned
 *   away without an answer, and the computation's client still gets its 200.
 * - SIGTERM in the middle of traffic on several HTTP threads exits 0.
 *   The daemon used to stop accepting with MHD_quiesce_daemon and close the
 *   listen socket it returned; with epoll and a thread pool a libmicrohttpd
 *   worker could still touch that socket, and the library aborted ("Failed
 *   to remove listen FD from epoll set", exit status 134): 2 of about 290
 *   sanitized daemon shutdowns in one full test run.  That race is too rare
 *   to reproduce on demand (150 rounds of this test against the old daemon
 *   all passed), so these rounds guard the exit status under traffic rather
 *   than prove the race gone; server/http.c's accept_policy says why the
 *   race cannot happen now (the listen socket is only closed by
 *   MHD_stop_daemon, after its workers have stopped). */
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
#include <time.h>
#include <unistd.h>

#include "daemon.h"

/* Seconds of PMP shooting (the most samples, the tightest tolerances). */
static const char *const long_gait =
    "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"bound\":1.5,"
    "\"search\":{\"samples\":400},"
    "\"tolerance\":{\"rtol\":1e-13,\"atol\":1e-15,\"phi1_0\":1e-13}}";

typedef struct {
    const td_daemon_t *d;
    td_response_t r;
} bg_post_t;

static void *bg_post_main(void *p)
{
    bg_post_t *b = p;
    td_post_json(b->d, "/v1/optimal-gait", long_gait, &b->r);
    return NULL;
}

static void test_new_connections_turned_away_while_draining(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache off --workers 1 --deadline-ms 600000 "
                                          "--grace-ms 600000"), 0);
    bg_post_t bg = { &d, { 0 } };
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, bg_post_main, &bg), 0);
    assert_true(td_wait_metric(&d, "gaitd_jobs_running", 1, 60) == 1);
    assert_int_equal(td_daemon_kill(&d, SIGTERM), 0);
    /* The signal is taken by the daemon's main thread; give it time. */
    usleep(300000);
    static const char get[] = "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n";
    td_response_t r;
    int got = td_raw_request(&d, NULL, get, sizeof get - 1, 5.0, &r);
    /* Refused or closed: either way, no status line. */
    assert_int_equal(got, -1);
    assert_int_equal(r.status, 0);
    td_response_free(&r);
    /* The computation in flight finishes and is answered. */
    pthread_join(t, NULL);
    assert_int_equal(bg.r.status, 200);
    td_response_free(&bg.r);
    assert_int_equal(td_daemon_wait(&d, 120.0), 0);
}

typedef struct {
    const td_daemon_t *d;
    volatile int stop;
    int answered;
} traffic_t;

static void traffic(int i, void *arg)
{
    traffic_t *tr = arg;
    (void)i;
    int n = 0;
    while (!__atomic_load_n(&tr->stop, __ATOMIC_ACQUIRE)) {
        td_response_t r;
        if (td_get(tr->d, "/v1/models", &r) == 0 && r.status == 200)
            n++;
        td_response_free(&r);
    }
    __atomic_add_fetch(&tr->answered, n, __ATOMIC_RELAXED);
}

typedef struct {
    td_daemon_t *d;
    traffic_t *tr;
} round_t;

/* SIGTERM while the clients are sending, then wait for the daemon to exit
 * and let the clients go. */
static void *signal_during_traffic(void *p)
{
    round_t *rd = p;
    usleep(50000);
    td_daemon_kill(rd->d, SIGTERM);
    (void)td_daemon_wait(rd->d, 60.0);
    __atomic_store_n(&rd->tr->stop, 1, __ATOMIC_RELEASE);
    return NULL;
}

static void test_sigterm_during_traffic_exits_cleanly(void **state)
{
    (void)state;
    const int rounds = 8;
    for (int k = 0; k < rounds; k++) {
        td_daemon_t d;
        assert_int_equal(td_daemon_start(&d, "--cache off --http-threads 2 --grace-ms 2000"), 0);
        traffic_t tr = { &d, 0, 0 };
        round_t rd = { &d, &tr };
        pthread_t sig;
        assert_int_equal(pthread_create(&sig, NULL, signal_during_traffic, &rd), 0);
        td_parallel(4, traffic, &tr);
        pthread_join(sig, NULL);
        if (d.exit_status != 0) {
            char *log = td_daemon_log(&d);
            fprintf(stderr, "round %d: exit status %d; log tail:\n%s\n", k, d.exit_status,
                    strlen(log) > 2000 ? log + strlen(log) - 2000 : log);
            free(log);
        }
        assert_int_equal(d.exit_status, 0);
        assert_true(tr.answered > 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_new_connections_turned_away_while_draining),
        cmocka_unit_test(test_sigterm_during_traffic_exits_cleanly),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
