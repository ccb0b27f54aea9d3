/* test_server_cancel: cancellation reaches the work of a client that went
 * away, through the real daemon with one worker.
 *
 * - A queued job whose client hangs up leaves the queue at once and never
 *   runs (while the job ahead of it is still computing).
 * - A running job whose client hangs up stops at its next budget check: the
 *   next request gets the worker long before the first computation could
 *   have finished.  "Long before" is measured, not assumed: the same
 *   request is first timed to completion in the same daemon, and the next
 *   request must be answered within half of that.
 * - SIGTERM with no grace period stops a running computation the same way:
 *   the daemon exits well within the computation's own duration.
 * gaitd_cancellations_total{cause=...} counts each of them.  The long job
 * is a perfect-fluid optimal-gait search with the most samples and the
 * tightest tolerances the endpoint accepts (seconds of PMP shooting). */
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

#include "api.h"
#include "daemon.h"

/* Every test asserts this: a missing endpoint fails (a skip would let
 * removing it pass). */
static int have(const char *method, const char *path)
{
    int known = 0;
    return api_find(method, path, &known) != NULL;
}

static const char *const long_gait =
    "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"bound\":1.5,"
    "\"search\":{\"samples\":400},"
    "\"tolerance\":{\"rtol\":1e-13,\"atol\":1e-15,\"phi1_0\":1e-13}}";
/* The same model and frame with a coarse search: computes (and stores in
 * the blob store) the minimum-perturbation field the long request reuses,
 * so that timing the long request measures its shooting alone. */
static const char *const warm_gait =
    "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"bound\":1.5,\"search\":{\"samples\":2}}";
static const char *const small_connection =
    "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0.25,-0.5]]}";

typedef struct {
    const td_daemon_t *d;
    const char *path, *body;
    td_response_t r;
} bg_post_t;

static void *bg_post_main(void *p)
{
    bg_post_t *b = p;
    td_post_json(b->d, b->path, b->body, &b->r);
    return NULL;
}

static double time_post_ok(const td_daemon_t *d, const char *path, const char *body)
{
    double t0 = td_now();
    json_decref(td_post_ok(d, path, body, NULL));
    return td_now() - t0;
}

static void test_queued_job_dropped(void **state)
{
    (void)state;
    assert_true(have("POST", "/v1/optimal-gait"));
    assert_true(have("POST", "/v1/connection"));
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache off --workers 1 --deadline-ms 600000"), 0);
    json_decref(td_post_ok(&d, "/v1/optimal-gait", warm_gait, NULL));
    bg_post_t first = { &d, "/v1/optimal-gait", long_gait, { 0 } };
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, bg_post_main, &first), 0);
    assert_true(td_wait_metric(&d, "gaitd_jobs_running", 1, 30) == 1);
    /* A second job waits behind it; its client hangs up. */
    int fd = td_post_unread(&d, "/v1/connection", small_connection);
    assert_true(td_wait_metric(&d, "gaitd_queue_depth", 1, 30) == 1);
    close(fd);
    assert_true(td_wait_metric(&d, "gaitd_cancellations_total{cause=\"client_gone\"}", 1, 30) == 1);
    /* It left the queue while the first job still runs: it will never run. */
    assert_true(td_metric(&d, "gaitd_queue_depth") == 0);
    assert_true(td_metric(&d, "gaitd_jobs_running") == 1);
    assert_true(td_metric(&d, "gaitd_connections_suspended") <= 1);
    pthread_join(t, NULL);
    assert_int_equal(first.r.status, 200);
    td_response_free(&first.r);
    assert_true(td_metric(&d, "gaitd_requests_total{endpoint=\"connection\",status=\"200\"}") < 0);
    assert_true(td_metric(&d, "gaitd_jobs_late_results_dropped_total") == 0);
    assert_true(td_wait_metric(&d, "gaitd_connections_suspended", 0, 30) == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void test_running_job_stops(void **state)
{
    (void)state;
    assert_true(have("POST", "/v1/optimal-gait"));
    assert_true(have("POST", "/v1/connection"));
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache off --workers 1 --deadline-ms 600000"), 0);
    json_decref(td_post_ok(&d, "/v1/optimal-gait", warm_gait, NULL));
    double full = time_post_ok(&d, "/v1/optimal-gait", long_gait);

    int fd = td_post_unread(&d, "/v1/optimal-gait", long_gait);
    assert_true(td_wait_metric(&d, "gaitd_jobs_running", 1, 30) == 1);
    double t0 = td_now();
    close(fd);
    double next = time_post_ok(&d, "/v1/connection", small_connection);
    double waited = td_now() - t0;
    fprintf(stderr, "  full computation %.3f s; next request answered %.3f s after the hang-up "
                    "(its own time %.3f s)\n", full, waited, next);
    assert_true(waited < 0.5 * full);
    assert_true(td_metric(&d, "gaitd_cancellations_total{cause=\"client_gone\"}") == 1);
    /* The stopped computation was not answered (the 200s are the warm-up
     * and the timed run), nor counted as a late result. */
    assert_true(td_metric(&d, "gaitd_requests_total{endpoint=\"optimal_gait\",status=\"200\"}") == 2);
    assert_true(td_metric(&d, "gaitd_jobs_late_results_dropped_total") == 0);
    assert_true(td_wait_metric(&d, "gaitd_connections_suspended", 0, 30) == 0);

    /* Shutdown with no grace period stops a running computation too. */
    td_daemon_t s;
    assert_int_equal(td_daemon_start(&s, "--cache off --workers 1 --deadline-ms 600000 --grace-ms 0"), 0);
    json_decref(td_post_ok(&s, "/v1/optimal-gait", warm_gait, NULL));
    bg_post_t bg = { &s, "/v1/optimal-gait", long_gait, { 0 } };
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, bg_post_main, &bg), 0);
    assert_true(td_wait_metric(&s, "gaitd_jobs_running", 1, 30) == 1);
    t0 = td_now();
    assert_int_equal(td_daemon_kill(&s, SIGTERM), 0);
    assert_int_equal(td_daemon_wait(&s, 120.0), 0);
    double exit_s = td_now() - t0;
    pthread_join(t, NULL);
    fprintf(stderr, "  SIGTERM to exit with a computation running: %.3f s\n", exit_s);
    json_decref(td_assert_problem(&bg.r, 503, NULL));
    td_response_free(&bg.r);
    assert_true(exit_s < 0.5 * full);
    assert_int_equal(td_daemon_stop(&d), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_queued_job_dropped),
        cmocka_unit_test(test_running_job_stops),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
