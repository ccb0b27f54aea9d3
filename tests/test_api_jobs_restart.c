/* test_api_jobs_restart: asynchronous jobs survive a daemon restart when
 * they live in a SQLite file (--jobs-db, or by default the cache file).
 *
 * A finished job keeps its status and results byte for byte; a job that
 * was running when the daemon stopped is marked failed with a reason that
 * says it was interrupted, keeps the items that had finished, and is not
 * resumed.  Both ways of stopping are checked: a crash (SIGKILL: the job
 * is still "running" in the file and is marked at the next start) and an
 * orderly SIGTERM (the job is marked at shutdown, and the daemon exits 0
 * without waiting for the rest of the study).  A job store in :memory:
 * loses the jobs at exit and /healthz says so.  Items are the slow
 * optimal-gait requests of test_api_jobs.c (about 1-2 s each), so a study
 * of several is still running when the daemon is stopped. */
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "daemon.h"

#define SLOW_STUDY                                                                                  \
    "{\"study\": {\"endpoint\": \"/v1/optimal-gait\", \"request\": {\"model\": {\"preset\": "      \
    "\"purcell\"}, \"search\": {\"samples\": 400}, \"compare_zero_level\": true}, \"vary\": "      \
    "[{\"pointer\": \"/model/drag_ratio\", \"from\": 2, \"to\": 9, \"count\": 12}]}}"
#define FAST_STUDY                                                                                  \
    "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {\"model\": {\"preset\": "        \
    "\"purcell\"}, \"shapes\": [[0.2, 0.1]]}, \"vary\": [{\"pointer\": \"/model/drag_ratio\", "    \
    "\"values\": [1.5, 2.5, 3.5]}]}}"

static char dir_[128];

static int setup(void **state)
{
    (void)state;
    snprintf(dir_, sizeof dir_, "/tmp/gaitd-jobs-restart-XXXXXX");
    return mkdtemp(dir_) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir_);
    return system(cmd) == 0 ? 0 : -1;
}

static void start(td_daemon_t *d, const char *db)
{
    char flags[512];
    snprintf(flags, sizeof flags, "--workers 2 --cache %s/cache.sqlite%s%s", dir_, db ? " --jobs-db " : "",
             db ? db : "");
    assert_int_equal(td_daemon_start(d, flags), 0);
}

static char *post_job(const td_daemon_t *d, const char *body)
{
    td_response_t r;
    assert_int_equal(td_post_json(d, "/v1/jobs", body, &r), 0);
    assert_int_equal(r.status, 202);
    json_t *j = td_json(&r);
    char *id = strdup(json_string_value(json_object_get(j, "id")));
    json_decref(j);
    td_response_free(&r);
    return id;
}

static json_t *get_json(const td_daemon_t *d, const char *path, long want)
{
    td_response_t r;
    assert_int_equal(td_get(d, path, &r), 0);
    assert_int_equal(r.status, want);
    json_t *j = td_json(&r);
    td_response_free(&r);
    assert_non_null(j);
    return j;
}

static json_t *get_job(const td_daemon_t *d, const char *id)
{
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s", id);
    return get_json(d, path, 200);
}

static char *results_text(const td_daemon_t *d, const char *id)
{
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s/results", id);
    td_response_t r;
    assert_int_equal(td_get(d, path, &r), 0);
    assert_int_equal(r.status, 200);
    char *t = strdup(r.body);
    td_response_free(&r);
    return t;
}

static const char *status_of(const json_t *j) { return json_string_value(json_object_get(j, "status")); }

static void wait_finished(const td_daemon_t *d, const char *id)
{
    for (int i = 0; i < 6000; i++) {
        json_t *j = get_job(d, id);
        int done = strcmp(status_of(j), "succeeded") == 0;
        json_decref(j);
        if (done)
            return;
        usleep(20000);
    }
    fail_msg("job %s did not finish", id);
}

/* Until the first item of the slow study has finished (so the interrupted
 * job has something to keep). */
static void wait_one_done(const td_daemon_t *d, const char *id)
{
    for (int i = 0; i < 6000; i++) {
        json_t *j = get_job(d, id);
        json_int_t done = json_integer_value(json_object_get(json_object_get(j, "progress"), "done"));
        json_decref(j);
        if (done >= 1)
            return;
        usleep(20000);
    }
    fail_msg("job %s made no progress", id);
}

static void check_interrupted(const td_daemon_t *d, const char *id)
{
    json_t *j = get_job(d, id);
    assert_string_equal(status_of(j), "failed");
    const char *reason = json_string_value(json_object_get(j, "reason"));
    assert_non_null(reason);
    assert_non_null(strstr(reason, "interrupted"));
    json_t *counts = json_object_get(j, "items");
    json_int_t ok = json_integer_value(json_object_get(counts, "succeeded"));
    json_int_t cancelled = json_integer_value(json_object_get(counts, "cancelled"));
    assert_true(ok >= 1 && ok < 12);
    assert_int_equal(ok + cancelled + json_integer_value(json_object_get(counts, "failed")), 12);
    json_decref(j);
    /* Not resumed: nothing runs after the restart. */
    json_t *hz = get_json(d, "/healthz", 200);
    assert_int_equal(json_integer_value(json_object_get(json_object_get(hz, "queue"), "running")), 0);
    assert_true(json_is_true(json_object_get(json_object_get(hz, "jobs"), "persistent")));
    json_decref(hz);
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s/results", id);
    json_t *res = get_json(d, path, 200);
    json_t *items = json_object_get(res, "items");
    assert_int_equal(json_array_size(items), 12);
    json_int_t with_answer = 0;
    for (size_t i = 0; i < 12; i++) {
        json_t *it = json_array_get(items, i);
        if (strcmp(json_string_value(json_object_get(it, "status")), "succeeded") == 0) {
            assert_true(json_is_array(json_object_get(json_object_get(it, "answer"), "solutions")));
            with_answer++;
        }
    }
    assert_int_equal(with_answer, ok);
    json_decref(res);
}

static void test_restart_after_crash(void **state)
{
    (void)state;
    td_daemon_t d;
    start(&d, NULL);    /* the default store: the cache file */
    char *fin = post_job(&d, FAST_STUDY);
    wait_finished(&d, fin);
    char *fin_results = results_text(&d, fin);
    char *run = post_job(&d, SLOW_STUDY);
    wait_one_done(&d, run);
    json_t *before = get_job(&d, run);
    assert_string_equal(status_of(before), "running");
    json_decref(before);
    assert_int_equal(td_daemon_kill(&d, SIGKILL), 0);
    td_daemon_wait(&d, 30);

    start(&d, NULL);
    json_t *f = get_job(&d, fin);
    assert_string_equal(status_of(f), "succeeded");
    json_decref(f);
    char *again = results_text(&d, fin);
    assert_string_equal(again, fin_results);
    free(again);
    check_interrupted(&d, run);
    /* Both listed, newest first. */
    json_t *l = get_json(&d, "/v1/jobs", 200);
    json_t *jobs = json_object_get(l, "jobs");
    assert_int_equal(json_array_size(jobs), 2);
    assert_string_equal(json_string_value(json_object_get(json_array_get(jobs, 0), "id")), run);
    json_decref(l);
    /* A deleted job stays deleted across a restart. */
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s", fin);
    td_response_t r;
    assert_int_equal(td_request(&d, "DELETE", path, NULL, NULL, &r), 0);
    assert_int_equal(r.status, 204);
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);
    start(&d, NULL);
    json_decref(get_json(&d, path, 404));
    check_interrupted(&d, run);
    assert_int_equal(td_daemon_stop(&d), 0);
    free(fin);
    free(fin_results);
    free(run);
}

static void test_restart_after_sigterm(void **state)
{
    (void)state;
    char db[256];
    snprintf(db, sizeof db, "%s/jobs.sqlite", dir_);
    td_daemon_t d;
    start(&d, db);
    char *run = post_job(&d, SLOW_STUDY);
    wait_one_done(&d, run);
    /* An orderly stop does not wait for the study: exit 0. */
    assert_int_equal(td_daemon_stop(&d), 0);
    start(&d, db);
    check_interrupted(&d, run);
    assert_int_equal(td_daemon_stop(&d), 0);
    free(run);
}

static void test_memory_store_is_not_kept(void **state)
{
    (void)state;
    td_daemon_t d;
    start(&d, ":memory:");
    char *id = post_job(&d, FAST_STUDY);
    wait_finished(&d, id);
    json_t *hz = get_json(&d, "/healthz", 200);
    assert_true(json_is_false(json_object_get(json_object_get(hz, "jobs"), "persistent")));
    assert_string_equal(json_string_value(json_object_get(json_object_get(hz, "jobs"), "store")), "memory");
    json_decref(hz);
    assert_int_equal(td_daemon_stop(&d), 0);
    start(&d, ":memory:");
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s", id);
    json_decref(get_json(&d, path, 404));
    assert_int_equal(td_daemon_stop(&d), 0);
    free(id);
}

/* The jobs' tables are not the cache's: a cache size cap far below the
 * results' size evicts answers, never jobs. */
static void test_jobs_not_evicted_by_cache_cap(void **state)
{
    (void)state;
    char flags[512];
    snprintf(flags, sizeof flags, "--workers 2 --cache %s/capped.sqlite --cache-max-mb 0.01", dir_);
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    char *id = post_job(&d,
        "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {\"model\": {\"preset\": "
        "\"purcell\"}, \"shapes\": [[0.2, 0.1], [0.3, 0.3], [0.5, 0.1], [0.6, 0.6]]}, \"vary\": "
        "[{\"pointer\": \"/model/drag_ratio\", \"from\": 1, \"to\": 5, \"count\": 40}]}}");
    wait_finished(&d, id);
    char *before = results_text(&d, id);
    assert_true(strlen(before) > 20000);
    assert_int_equal(td_daemon_stop(&d), 0);
    assert_int_equal(td_daemon_start(&d, flags), 0);
    char *after = results_text(&d, id);
    assert_string_equal(after, before);
    assert_int_equal(td_daemon_stop(&d), 0);
    free(before);
    free(after);
    free(id);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_restart_after_crash),
        cmocka_unit_test(test_restart_after_sigterm),
        cmocka_unit_test(test_memory_store_is_not_kept),
        cmocka_unit_test(test_jobs_not_evicted_by_cache_cap),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
