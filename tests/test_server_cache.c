/* test_server_cache: the answer cache through the real daemon: X-Cache
 * MISS then HIT with the identical body and ETag, If-None-Match -> 304 on
 * GET only (RFC 9110 15.4.5), equivalent requests (reordered members) share
 * a key, failed requests are never cached, ':memory:' is one database shared
 * by every thread, two daemons share one cache file, eviction under the size
 * cap, and a corrupt or deleted cache file degrades to computing without a
 * cache instead of failing requests.  The compute endpoint used is
 * POST /v1/connection; its answers are compared only with
 * themselves, so no physics number is asserted here. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <fcntl.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "api.h"
#include "daemon.h"

static int have(const char *method, const char *path)
{
    int known = 0;
    return api_find(method, path, &known) != NULL;
}

/* A connection request for n shapes from a seed (distinct seeds give
 * distinct requests, hence distinct cache keys). */
static char *connection_body(int n, unsigned seed, int reorder)
{
    size_t cap = (size_t)n * 48 + 128;
    char *b = malloc(cap);
    size_t len = 0;
    if (!reorder)
        len += (size_t)snprintf(b + len, cap - len, "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[");
    else
        len += (size_t)snprintf(b + len, cap - len, "{\"shapes\":[");
    for (int i = 0; i < n; i++) {
        seed = seed * 1103515245u + 12345u;
        double a = ((seed >> 8) % 2001) / 1000.0 - 1.0;
        seed = seed * 1103515245u + 12345u;
        double c = ((seed >> 8) % 2001) / 1000.0 - 1.0;
        len += (size_t)snprintf(b + len, cap - len, "%s[%.3f,%.3f]", i ? "," : "", a, c);
    }
    if (!reorder)
        snprintf(b + len, cap - len, "]}");
    else
        snprintf(b + len, cap - len, "],  \"model\" : {\"preset\":\"purcell\"}}");
    return b;
}

static void post(const td_daemon_t *d, const char *body, long status, const char *xcache,
                 td_response_t *r)
{
    assert_int_equal(td_post_json(d, "/v1/connection", body, r), 0);
    if (r->status != status)
        fprintf(stderr, "expected %ld got %ld: %.300s\n", status, r->status, r->body);
    assert_int_equal(r->status, status);
    if (xcache) {
        assert_non_null(td_header(r, "X-Cache"));
        assert_string_equal(td_header(r, "X-Cache"), xcache);
    }
}

static void test_models_memoised(void **state)
{
    (void)state;
    if (!have("GET", "/v1/models")) {
        skip();
        return;
    }
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, NULL), 0);
    td_response_t a, b, c;
    assert_int_equal(td_get(&d, "/v1/models", &a), 0);
    assert_int_equal(a.status, 200);
    assert_string_equal(td_header(&a, "X-Cache"), "MISS");
    assert_non_null(td_header(&a, "ETag"));
    assert_int_equal(td_get(&d, "/v1/models", &b), 0);
    assert_int_equal(b.status, 200);
    assert_string_equal(td_header(&b, "X-Cache"), "HIT");
    assert_string_equal(td_header(&a, "ETag"), td_header(&b, "ETag"));
    assert_int_equal(a.body_len, b.body_len);
    assert_memory_equal(a.body, b.body, a.body_len);
    json_t *j = td_json(&b);
    assert_non_null(j);
    json_decref(j);

    char inm[160];
    snprintf(inm, sizeof inm, "If-None-Match: %s", td_header(&a, "ETag"));
    const char *h[] = { inm, NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/models", h, NULL, &c), 0);
    assert_int_equal(c.status, 304);
    assert_int_equal(c.body_len, 0);
    assert_string_equal(td_header(&c, "ETag"), td_header(&a, "ETag"));
    td_response_free(&c);
    /* A list with another tag and the weak form of ours still matches. */
    snprintf(inm, sizeof inm, "If-None-Match: \"nope\", W/%s", td_header(&a, "ETag"));
    assert_int_equal(td_request(&d, "GET", "/v1/models", h, NULL, &c), 0);
    assert_int_equal(c.status, 304);
    td_response_free(&c);
    static const char *const other[] = { "If-None-Match: \"0000\"", NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/models", other, NULL, &c), 0);
    assert_int_equal(c.status, 200);
    td_response_free(&c);
    td_response_free(&a);
    td_response_free(&b);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void check_hit_cycle(const char *flags)
{
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    char *body = connection_body(50, 7, 0);
    char *same = connection_body(50, 7, 1);
    td_response_t a, b, c;
    post(&d, body, 200, "MISS", &a);
    post(&d, body, 200, "HIT", &b);
    assert_int_equal(a.body_len, b.body_len);
    assert_memory_equal(a.body, b.body, a.body_len);
    assert_non_null(td_header(&a, "ETag"));
    assert_string_equal(td_header(&a, "ETag"), td_header(&b, "ETag"));
    /* Members in another order and other whitespace: the same canonical request. */
    post(&d, same, 200, "HIT", &c);
    assert_string_equal(td_header(&c, "ETag"), td_header(&a, "ETag"));
    assert_memory_equal(c.body, a.body, a.body_len);
    td_response_free(&c);

    /* If-None-Match on a POST is not a conditional GET: a full 200. */
    char inm[160];
    snprintf(inm, sizeof inm, "If-None-Match: %s", td_header(&a, "ETag"));
    const char *h[] = { "Content-Type: application/json", inm, NULL };
    assert_int_equal(td_request(&d, "POST", "/v1/connection", h, body, &c), 0);
    assert_int_equal(c.status, 200);
    assert_int_equal(c.body_len, a.body_len);
    td_response_free(&c);
    assert_true(td_metric(&d, "gaitd_cache_hits_total") >= 3);
    td_response_free(&a);
    td_response_free(&b);
    free(body);
    free(same);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void test_compute_hit(void **state)
{
    (void)state;
    if (!have("POST", "/v1/connection")) {
        skip();
        return;
    }
    check_hit_cycle(NULL);
    /* Without the memory front every hit comes from SQLite: the worker
     * stored through its connection, the HTTP thread read through its own,
     * so the ':memory:' database is really shared. */
    check_hit_cycle("--front-mem-mb 0 --http-threads 2 --workers 2");
}

static void test_failures_not_cached(void **state)
{
    (void)state;
    if (!have("POST", "/v1/connection")) {
        skip();
        return;
    }
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, NULL), 0);
    const char *bad = "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0,0],[1,\"x\"]]}";
    td_response_t r;
    for (int i = 0; i < 2; i++) {
        assert_int_equal(td_post_json(&d, "/v1/connection", bad, &r), 0);
        json_decref(td_assert_problem(&r, 422, "/shapes/1/1"));
        assert_true(td_header(&r, "X-Cache") == NULL || strcmp(td_header(&r, "X-Cache"), "HIT") != 0);
        assert_null(td_header(&r, "ETag"));
        td_response_free(&r);
    }
    assert_true(td_metric(&d, "gaitd_cache_stores_total") == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void test_cache_off(void **state)
{
    (void)state;
    if (!have("POST", "/v1/connection")) {
        skip();
        return;
    }
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache off"), 0);
    char *body = connection_body(10, 3, 0);
    td_response_t a, b;
    post(&d, body, 200, "MISS", &a);
    post(&d, body, 200, "MISS", &b);
    assert_memory_equal(a.body, b.body, a.body_len);
    td_response_free(&a);
    td_response_free(&b);
    free(body);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void tmp_cache_path(char *buf, size_t len, const char *tag)
{
    snprintf(buf, len, "/tmp/gaitd-test-%s-%d-%ld.sqlite", tag, (int)getpid(), (long)time(NULL));
}

static void remove_db(const char *path)
{
    char p[512];
    unlink(path);
    snprintf(p, sizeof p, "%s-wal", path);
    unlink(p);
    snprintf(p, sizeof p, "%s-shm", path);
    unlink(p);
}

static void test_two_daemons_one_file(void **state)
{
    (void)state;
    if (!have("POST", "/v1/connection")) {
        skip();
        return;
    }
    char path[256], flags[400];
    tmp_cache_path(path, sizeof path, "shared");
    remove_db(path);
    snprintf(flags, sizeof flags, "--cache %s", path);
    td_daemon_t a, b;
    assert_int_equal(td_daemon_start(&a, flags), 0);
    assert_int_equal(td_daemon_start(&b, flags), 0);
    char *body1 = connection_body(40, 11, 0);
    char *body2 = connection_body(40, 12, 0);
    td_response_t r1, r2, r3, r4;
    /* A computes and stores; B finds it in the file (its memory front is empty). */
    post(&a, body1, 200, "MISS", &r1);
    post(&b, body1, 200, "HIT", &r2);
    assert_int_equal(r1.body_len, r2.body_len);
    assert_memory_equal(r1.body, r2.body, r1.body_len);
    /* And the other way round, while both keep writing. */
    post(&b, body2, 200, "MISS", &r3);
    post(&a, body2, 200, "HIT", &r4);
    assert_memory_equal(r3.body, r4.body, r3.body_len);
    td_response_free(&r1);
    td_response_free(&r2);
    td_response_free(&r3);
    td_response_free(&r4);
    assert_true(td_metric(&a, "gaitd_cache_errors_total") == 0);
    assert_true(td_metric(&b, "gaitd_cache_errors_total") == 0);
    assert_int_equal(td_daemon_stop(&a), 0);
    assert_int_equal(td_daemon_stop(&b), 0);

    /* The file persists across restarts. */
    assert_int_equal(td_daemon_start(&a, flags), 0);
    post(&a, body1, 200, "HIT", &r1);
    td_response_free(&r1);
    assert_int_equal(td_daemon_stop(&a), 0);
    free(body1);
    free(body2);
    remove_db(path);
}

static void test_corrupt_file(void **state)
{
    (void)state;
    if (!have("POST", "/v1/connection")) {
        skip();
        return;
    }
    char path[256], flags[400];
    tmp_cache_path(path, sizeof path, "corrupt");
    remove_db(path);
    int fd = open(path, O_CREAT | O_TRUNC | O_WRONLY, 0600);
    assert_true(fd >= 0);
    unsigned char junk[8192];
    unsigned s = 99;
    for (size_t i = 0; i < sizeof junk; i++) {
        s = s * 1103515245u + 12345u;
        junk[i] = (unsigned char)(s >> 16);
    }
    assert_int_equal(write(fd, junk, sizeof junk), (ssize_t)sizeof junk);
    close(fd);
    snprintf(flags, sizeof flags, "--cache %s", path);
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    td_response_t r;
    assert_int_equal(td_get(&d, "/healthz", &r), 0);
    assert_int_equal(r.status, 200);
    json_t *j = td_json(&r);
    assert_string_equal(json_string_value(json_object_get(json_object_get(j, "cache"), "state")), "degraded");
    json_decref(j);
    td_response_free(&r);
    char *body = connection_body(20, 5, 0);
    td_response_t a, b;
    post(&d, body, 200, NULL, &a);
    post(&d, body, 200, NULL, &b);
    assert_memory_equal(a.body, b.body, a.body_len);
    td_response_free(&a);
    td_response_free(&b);
    assert_true(td_metric(&d, "gaitd_cache_errors_total") >= 1);
    assert_true(td_metric(&d, "gaitd_cache_degraded") == 1);
    char *log = td_daemon_log(&d);
    assert_non_null(strstr(log, "cache disabled"));
    free(log);
    assert_int_equal(td_daemon_stop(&d), 0);
    free(body);
    remove_db(path);
}

static void test_deleted_file(void **state)
{
    (void)state;
    if (!have("POST", "/v1/connection")) {
        skip();
        return;
    }
    char path[256], flags[400];
    tmp_cache_path(path, sizeof path, "deleted");
    remove_db(path);
    snprintf(flags, sizeof flags, "--cache %s --front-mem-mb 0", path);
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    char *body = connection_body(20, 21, 0);
    td_response_t r;
    post(&d, body, 200, "MISS", &r);
    td_response_free(&r);
    remove_db(path);
    /* Requests keep working while the daemon notices and reopens; poll
     * its log until it says it reopened the file. */
    int reopened = 0;
    for (int i = 0; i < 400 && !reopened; i++) {
        post(&d, body, 200, NULL, &r);
        td_response_free(&r);
        char *log = td_daemon_log(&d);
        reopened = strstr(log, "cache reopened") != NULL;
        free(log);
        if (!reopened)
            usleep(25000);
    }
    if (!reopened) {
        char *log = td_daemon_log(&d);
        fprintf(stderr, "daemon log:\n%s\n", log);
        free(log);
    }
    assert_true(reopened);
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    char *body2 = connection_body(20, 22, 0);
    post(&d, body2, 200, "MISS", &r);
    td_response_free(&r);
    post(&d, body2, 200, "HIT", &r);
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);
    free(body);
    free(body2);
    remove_db(path);
}

/* Another process holding an exclusive lock on the cache file: requests
 * are computed and answered as if there were no cache (errors counted),
 * and once the lock is gone the cache works again. */
static void test_locked_file(void **state)
{
    (void)state;
    if (!have("POST", "/v1/connection")) {
        skip();
        return;
    }
    char path[256], flags[400];
    tmp_cache_path(path, sizeof path, "locked");
    remove_db(path);
    snprintf(flags, sizeof flags, "--cache %s --front-mem-mb 0", path);
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    sqlite3 *db = NULL;
    assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
    assert_int_equal(sqlite3_exec(db, "PRAGMA locking_mode=EXCLUSIVE; BEGIN EXCLUSIVE;"
                                      " INSERT INTO meta(name, value) VALUES('lock-test', 1);",
                                  NULL, NULL, NULL), SQLITE_OK);
    char *body = connection_body(20, 31, 0);
    td_response_t a, b;
    post(&d, body, 200, "MISS", &a);
    post(&d, body, 200, "MISS", &b);
    assert_memory_equal(a.body, b.body, a.body_len);
    td_response_free(&a);
    td_response_free(&b);
    assert_true(td_metric(&d, "gaitd_cache_errors_total") >= 1);
    assert_int_equal(sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(db);
    char *body2 = connection_body(20, 32, 0);
    post(&d, body2, 200, "MISS", &a);
    td_response_free(&a);
    post(&d, body2, 200, "HIT", &a);
    td_response_free(&a);
    assert_int_equal(td_daemon_stop(&d), 0);
    free(body);
    free(body2);
    remove_db(path);
}

/* api_ctx_t.blob_get/put reach the store: the minimum-perturbation frame
 * (api/frame.h) keeps its field there, so a second gait in that frame finds
 * it, and with no memory part and a cache file it survives a restart. */
static void displacement_minpert(const td_daemon_t *d, const char *amplitude)
{
    char body[256];
    snprintf(body, sizeof body,
             "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
             "\"gait\":{\"type\":\"circle\",\"amplitude\":%s}}", amplitude);
    td_response_t r;
    assert_int_equal(td_post_json(d, "/v1/displacement", body, &r), 0);
    if (r.status != 200)
        fprintf(stderr, "displacement: %ld %.300s\n", r.status, r.body);
    assert_int_equal(r.status, 200);
    td_response_free(&r);
}

static void test_blob_store_api(void **state)
{
    (void)state;
    if (!have("POST", "/v1/displacement")) {
        skip();
        return;
    }
    char path[256], flags[400];
    tmp_cache_path(path, sizeof path, "blobs");
    remove_db(path);
    snprintf(flags, sizeof flags, "--cache %s --blob-mem-mb 0", path);
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    displacement_minpert(&d, "0.5");
    assert_true(td_metric(&d, "gaitd_blob_misses_total") >= 1);
    assert_true(td_metric(&d, "gaitd_blob_hits_total") == 0);
    displacement_minpert(&d, "0.6");
    assert_true(td_metric(&d, "gaitd_blob_hits_total") >= 1);
    assert_int_equal(td_daemon_stop(&d), 0);
    assert_int_equal(td_daemon_start(&d, flags), 0);
    displacement_minpert(&d, "0.7");
    assert_true(td_metric(&d, "gaitd_blob_hits_total") >= 1);
    assert_true(td_metric(&d, "gaitd_blob_misses_total") == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
    remove_db(path);
}

static void test_eviction(void **state)
{
    (void)state;
    if (!have("POST", "/v1/connection")) {
        skip();
        return;
    }
    /* 20 KiB cap; each answer for 40 shapes is a few KiB. */
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache-max-mb 0.02 --front-mem-mb 0"), 0);
    td_response_t r;
    size_t one = 0;
    for (unsigned i = 0; i < 30; i++) {
        char *body = connection_body(40, 100 + i, 0);
        post(&d, body, 200, "MISS", &r);
        one = r.body_len;
        td_response_free(&r);
        free(body);
    }
    assert_true(one > 1000);
    assert_true(td_metric(&d, "gaitd_cache_evictions_total") > 0);
    double bytes = td_metric(&d, "gaitd_cache_bytes");
    assert_true(bytes > 0 && bytes <= 0.02 * 1024 * 1024);
    /* The most recent answer survived eviction; the first did not. */
    char *last = connection_body(40, 129, 0);
    char *first = connection_body(40, 100, 0);
    post(&d, last, 200, "HIT", &r);
    td_response_free(&r);
    post(&d, first, 200, "MISS", &r);
    td_response_free(&r);
    free(last);
    free(first);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* Guards eviction by the size cap: it deleted its whole batch of the 32
 * least recently used rows without checking the size again, so with fewer
 * than 32 rows one answer over the cap emptied the cache, the answer just
 * stored included (a 0.05 MB cache of 27 answers kept 1 after the next
 * store; a blob that fits the cap was evicted by its own store).  Here the
 * front is off, so a HIT comes from SQLite: after every store both the new
 * answer and the one before it (a few KiB each, well inside 20 KiB) must be
 * HITs, before and after evictions began. */
static void test_eviction_keeps_what_fits(void **state)
{
    (void)state;
    if (!have("POST", "/v1/connection")) {
        skip();
        return;
    }
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache-max-mb 0.02 --front-mem-mb 0"), 0);
    td_response_t r;
    char *prev = NULL;
    for (unsigned i = 0; i < 16; i++) {
        char *body = connection_body(40, 300 + i, 0);
        post(&d, body, 200, "MISS", &r);
        td_response_free(&r);
        post(&d, body, 200, "HIT", &r);
        td_response_free(&r);
        if (prev) {
            post(&d, prev, 200, "HIT", &r);
            td_response_free(&r);
        }
        free(prev);
        prev = body;
    }
    free(prev);
    assert_true(td_metric(&d, "gaitd_cache_evictions_total") > 0);
    double bytes = td_metric(&d, "gaitd_cache_bytes");
    assert_true(bytes > 0 && bytes <= 0.02 * 1024 * 1024);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* Guards If-None-Match split over several field lines (RFC 9110 5.3: a
 * list field may be sent as several lines, the same as one comma-joined
 * line): only the first line was read, so '"nope"' then the ETag on a
 * second line was a full 200 instead of 304.  A second line that does not
 * match either is still a 200. */
static void test_if_none_match_lines(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, NULL), 0);
    td_response_t a, r;
    assert_int_equal(td_get(&d, "/v1/models", &a), 0);
    assert_int_equal(a.status, 200);
    assert_non_null(td_header(&a, "ETag"));
    char second[128];
    snprintf(second, sizeof second, "If-None-Match: W/%s", td_header(&a, "ETag"));
    const char *const split[] = { "If-None-Match: \"nope\"", second, NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/models", split, NULL, &r), 0);
    assert_int_equal(r.status, 304);
    td_response_free(&r);
    static const char *const neither[] = { "If-None-Match: \"nope\"", "If-None-Match: \"0000\"", NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/models", neither, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    td_response_free(&r);
    td_response_free(&a);
    assert_int_equal(td_daemon_stop(&d), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_models_memoised),
        cmocka_unit_test(test_compute_hit),
        cmocka_unit_test(test_failures_not_cached),
        cmocka_unit_test(test_cache_off),
        cmocka_unit_test(test_two_daemons_one_file),
        cmocka_unit_test(test_corrupt_file),
        cmocka_unit_test(test_deleted_file),
        cmocka_unit_test(test_locked_file),
        cmocka_unit_test(test_blob_store_api),
        cmocka_unit_test(test_eviction),
        cmocka_unit_test(test_eviction_keeps_what_fits),
        cmocka_unit_test(test_if_none_match_lines),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
