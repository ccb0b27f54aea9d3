/* test_server_phase: a job that passes its deadline knows what it was
 * computing.  A stand-in endpoint reports the progress phase core's cBVI
 * reports ("cbvi") and then runs until its budget stops it; the pool's
 * timer settles it EXPIRED (or the worker settles it with the same 504),
 * and the phase it recorded (what the 504's
 * detail names, server/http.c) is "cbvi", in words "cBVI area integral".
 * The words of the three displacement methods and of an unknown phase are
 * checked too. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "api.h"
#include "log.h"
#include "pool.h"

static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t cv = PTHREAD_COND_INITIALIZER;
static int finished;

static void *parse_nothing(const json_t *body, json_t **canonical, api_error_t *err)
{
    (void)body;
    (void)canonical;
    (void)err;
    return NULL;
}

/* Reports "cbvi", then works until the deadline or cancellation stops it. */
static json_t *run_until_stopped(const void *req, const api_ctx_t *ctx, api_error_t *err)
{
    (void)req;
    gd_budget_progress(ctx->budget, 0.0, "cbvi");
    gd_error_t e;
    gd_error_init(&e);
    while (gd_budget_check(ctx->budget, "test", &e) == GD_OK)
        usleep(1000);
    api_error_set(err, API_PROBLEM_LIMIT_EXCEEDED, NULL, "%s", e.text);
    return NULL;
}

static const api_endpoint_t slow = {
    .method = "POST", .path = "/test", .name = "test", .version = "test-1", .compute = 1,
    .parse = parse_nothing, .run = run_until_stopped, .free_req = free, .run_text = NULL,
};

static void finish(srv_job_t *job)
{
    (void)job;
    pthread_mutex_lock(&mu);
    finished = 1;
    pthread_cond_broadcast(&cv);
    pthread_mutex_unlock(&mu);
}

static void test_expired_job_names_its_phase(void **state)
{
    (void)state;
    srv_pool_hooks_t hooks = {NULL, NULL, NULL, NULL};
    assert_int_equal(srv_pool_start(1, 4, &hooks), 0);
    /* The deadline must leave the worker time to start the job: a job still
     * queued at its deadline expires without running and records no phase
     * (with 0.05 s that happened on a loaded machine).  2 s is far beyond
     * any start delay seen; the test then waits those 2 s. */
    srv_job_t *job = srv_job_new(&slow, malloc(1), "", srv_mono_time() + 2.0, finish, NULL);
    assert_non_null(job);
    assert_null(srv_job_phase(job));
    assert_int_equal(srv_pool_submit(job, NULL), 0);
    pthread_mutex_lock(&mu);
    while (!finished)
        pthread_cond_wait(&cv, &mu);
    pthread_mutex_unlock(&mu);
    /* Two threads see the deadline pass: the pool's timer settles the job
     * EXPIRED, or the worker, whose budget check stopped the run, settles it
     * DONE with the same 504 (server/pool.c's `expired`).  Either may win;
     * both answers must be the 504, and the phase is recorded in both. */
    srv_job_state_t st = srv_job_state(job);
    assert_true(st == SRV_JOB_EXPIRED || st == SRV_JOB_DONE);
    if (st == SRV_JOB_DONE) {
        assert_null(job->body);
        assert_int_equal(job->err.type, API_PROBLEM_DEADLINE_EXCEEDED);
        assert_int_equal(job->err.status, 504);
    }
    assert_non_null(srv_job_phase(job));
    assert_string_equal(srv_job_phase(job), "cbvi");
    assert_string_equal(srv_phase_words(srv_job_phase(job)), "cBVI area integral");
    srv_pool_stop(5.0);
    srv_job_unref(job);
}

static void test_phase_words(void **state)
{
    (void)state;
    assert_string_equal(srv_phase_words("exact"), "exact integration");
    assert_string_equal(srv_phase_words("bvi"), "BVI quadrature");
    assert_string_equal(srv_phase_words("cbvi"), "cBVI area integral");
    assert_string_equal(srv_phase_words("sweep"), "sweep");
    assert_null(srv_phase_words(NULL));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_phase_words),
        cmocka_unit_test(test_expired_job_names_its_phase),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
