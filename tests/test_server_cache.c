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

#include <errno.h>
#include <fcntl.h>
#include <linux/fs.h>
#include <sqlite3.h>
#include <sys/ioctl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "api.h"
#include "daemon.h"

/* Every endpoint these tests drive must exist: a missing one fails the
 * test (removing an endpoint must not pass as "skipped"). */
static void require(const char *method, const char *path)
{
    int known = 0;
    if (!api_find(method, path, &known))
        fail_msg("%s %s is not registered in api_endpoints[]", method, path);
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
    require("GET", "/v1/models");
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
    require("POST", "/v1/connection");
    check_hit_cycle(NULL);
    /* Without the memory front every hit comes from SQLite: the worker
     * stored through its connection, the HTTP thread read through its own,
     * so the ':memory:' database is really shared. */
    check_hit_cycle("--front-mem-mb 0 --http-threads 2 --workers 2");
}

static void test_failures_not_cached(void **state)
{
    (void)state;
    require("POST", "/v1/connection");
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
    require("POST", "/v1/connection");
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache off"), 0);
    char *body = connection_body(10, 3, 0);
    td_response_t a, b;
    /* Nothing is looked up or stored: both are BYPASS, computed each time. */
    post(&d, body, 200, "BYPASS", &a);
    post(&d, body, 200, "BYPASS", &b);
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
    require("POST", "/v1/connection");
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
    require("POST", "/v1/connection");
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
    /* Degraded: the two answers were not stored, and not counted as stored. */
    assert_true(td_metric(&d, "gaitd_cache_stores_total") == 0);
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
    require("POST", "/v1/connection");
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
    require("POST", "/v1/connection");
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
    require("POST", "/v1/displacement");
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
    require("POST", "/v1/connection");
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
    require("POST", "/v1/connection");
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

/* ---- the cache file failing under the daemon ---- */

static json_t *healthz_cache(const td_daemon_t *d)
{
    td_response_t r;
    assert_int_equal(td_get(d, "/healthz", &r), 0);
    assert_int_equal(r.status, 200);
    json_t *j = td_json(&r);
    td_response_free(&r);
    assert_non_null(j);
    json_t *ca = json_incref(json_object_get(j, "cache"));
    json_decref(j);
    assert_non_null(ca);
    return ca;
}

static int cache_state_is(const td_daemon_t *d, const char *state)
{
    json_t *ca = healthz_cache(d);
    int same = strcmp(json_string_value(json_object_get(ca, "state")), state) == 0;
    json_decref(ca);
    return same;
}

/* Poll /healthz (every 50 ms, up to `seconds`) until the cache is in `state`. */
static int wait_cache_state(const td_daemon_t *d, const char *state, double seconds)
{
    for (int i = 0; i < (int)(seconds * 20); i++) {
        if (cache_state_is(d, state))
            return 1;
        usleep(50000);
    }
    return cache_state_is(d, state);
}

static void sql_exec(const char *path, const char *sql)
{
    sqlite3 *db = NULL;
    assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
    char *msg = NULL;
    if (sqlite3_exec(db, sql, NULL, NULL, &msg) != SQLITE_OK)
        fail_msg("sqlite3 on %s: %s: %s", path, sql, msg ? msg : "");
    sqlite3_close(db);
}

static long sql_count(const char *path, const char *sql)
{
    sqlite3 *db = NULL;
    sqlite3_stmt *st = NULL;
    assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
    assert_int_equal(sqlite3_prepare_v2(db, sql, -1, &st, NULL), SQLITE_OK);
    assert_int_equal(sqlite3_step(st), SQLITE_ROW);
    long n = (long)sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    sqlite3_close(db);
    return n;
}

typedef struct {
    const td_daemon_t *d;
    const char *path;
    int stop;        /* atomic */
    int not_200;     /* atomic */
    int unlink_rc;
} delete_run_t;

static void delete_worker(int i, void *arg)
{
    delete_run_t *u = arg;
    if (i == 0) {
        usleep(300000);
        u->unlink_rc = unlink(u->path);
        usleep(700000);
        __atomic_store_n(&u->stop, 1, __ATOMIC_RELEASE);
        return;
    }
    for (unsigned k = 0; !__atomic_load_n(&u->stop, __ATOMIC_ACQUIRE); k++) {
        char *body = connection_body(30, 70000 + (unsigned)i * 10000 + k, 0);
        td_response_t r;
        if (td_post_json(u->d, "/v1/connection", body, &r) != 0 || r.status != 200)
            __atomic_fetch_add(&u->not_200, 1, __ATOMIC_RELAXED);
        td_response_free(&r);
        free(body);
    }
}

/* Guards stale -wal and -shm files: with only the database file deleted
 * under load (its -wal and -shm left, as `rm cache.sqlite` leaves them),
 * the reopen met the old file's wal-index and log, still in use by the
 * connections of the other threads ("file is not a database"), and the
 * cache stayed off.  Now the file is recreated and works: the HIT after it
 * comes from the new file (front off). */
static void test_deleted_db_wal_left(void **state)
{
    (void)state;
    require("POST", "/v1/connection");
    char path[256], flags[400], wal[300];
    tmp_cache_path(path, sizeof path, "walleft");
    remove_db(path);
    snprintf(wal, sizeof wal, "%s-wal", path);
    snprintf(flags, sizeof flags, "--cache %s --front-mem-mb 0 --workers 2 --http-threads 2", path);
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    td_response_t r;
    char *first = connection_body(30, 40, 0);
    post(&d, first, 200, "MISS", &r);
    td_response_free(&r);
    free(first);
    struct stat st;
    assert_int_equal(stat(wal, &st), 0);
    delete_run_t u = { &d, path, 0, 0, 0 };
    td_parallel(4, delete_worker, &u);
    assert_int_equal(u.unlink_rc, 0);
    assert_int_equal(u.not_200, 0);
    int reopened = 0;
    for (unsigned i = 0; i < 200 && !reopened; i++) {
        char *log = td_daemon_log(&d);
        reopened = strstr(log, "cache reopened") != NULL;
        free(log);
        if (!reopened)
            usleep(25000);
    }
    assert_true(reopened);
    assert_true(cache_state_is(&d, "ok"));
    char *body = connection_body(30, 999, 0);
    post(&d, body, 200, "MISS", &r);
    td_response_free(&r);
    post(&d, body, 200, "HIT", &r);
    td_response_free(&r);
    free(body);
    assert_true(td_metric(&d, "gaitd_cache_degraded") == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
    remove_db(path);
}

/* Guards the cache staying off for good after one failure: a daemon
 * started on a corrupt file is degraded, says in /healthz when it retries,
 * and once the bad file is gone the retry recreates it and caching works
 * (front off: the HIT comes from SQLite). */
static void test_recovers_after_error(void **state)
{
    (void)state;
    require("POST", "/v1/connection");
    char path[256], flags[400];
    tmp_cache_path(path, sizeof path, "retry");
    remove_db(path);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    for (int i = 0; i < 4096; i++)
        fputc("garbage!"[i % 8], f);
    fclose(f);
    snprintf(flags, sizeof flags, "--cache %s --front-mem-mb 0", path);
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    json_t *ca = healthz_cache(&d);
    assert_string_equal(json_string_value(json_object_get(ca, "state")), "degraded");
    assert_true(json_is_number(json_object_get(ca, "retry_in_s")));
    assert_true(json_number_value(json_object_get(ca, "retry_in_s")) >= 0);
    assert_true(json_is_string(json_object_get(ca, "reason")));
    json_decref(ca);
    assert_int_equal(unlink(path), 0);
    assert_true(wait_cache_state(&d, "ok", 30));
    ca = healthz_cache(&d);
    assert_null(json_object_get(ca, "retry_in_s"));
    json_decref(ca);
    assert_true(td_metric(&d, "gaitd_cache_recoveries_total") == 1);
    assert_true(td_metric(&d, "gaitd_cache_degraded") == 0);
    char *body = connection_body(20, 77, 0);
    td_response_t r;
    post(&d, body, 200, "MISS", &r);
    td_response_free(&r);
    post(&d, body, 200, "HIT", &r);
    td_response_free(&r);
    free(body);
    assert_true(td_metric(&d, "gaitd_cache_stores_total") == 1);
    assert_int_equal(td_daemon_stop(&d), 0);
    remove_db(path);
}

/* Guards tampered rows being served: bytes changed inside a stored answer
 * (a bracket and a digit; PRAGMA integrity_check still says ok) were a 200
 * HIT with invalid JSON after a restart.  Now the row fails its checksum:
 * a MISS with the original answer recomputed, counted once, and the
 * recomputed answer overwrites the row (the next request is a HIT from
 * SQLite, the front being off, with the original body). */
static void test_tampered_answer(void **state)
{
    (void)state;
    require("POST", "/v1/connection");
    char path[256], flags[400];
    tmp_cache_path(path, sizeof path, "tamper");
    remove_db(path);
    snprintf(flags, sizeof flags, "--cache %s --front-mem-mb 0", path);
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    char *body = connection_body(10, 123, 0);
    td_response_t orig, r;
    post(&d, body, 200, "MISS", &orig);
    assert_int_equal(td_daemon_stop(&d), 0);

    sql_exec(path, "UPDATE answers SET body = CAST(replace(replace(CAST(body AS TEXT),"
                   " '\"A\":[[[', '\"A\":[[{'), '1', '7') AS BLOB)");
    assert_int_equal(sql_count(path, "SELECT count(*) FROM answers WHERE instr(CAST(body AS TEXT),"
                                     " '\"A\":[[{') > 0"), 1);
    assert_int_equal(sql_count(path, "SELECT count(*) FROM pragma_integrity_check WHERE"
                                     " integrity_check = 'ok'"), 1);

    assert_int_equal(td_daemon_start(&d, flags), 0);
    post(&d, body, 200, "MISS", &r);
    assert_int_equal(r.body_len, orig.body_len);
    assert_memory_equal(r.body, orig.body, orig.body_len);
    td_response_free(&r);
    assert_true(td_metric(&d, "gaitd_cache_checksum_failures_total") == 1);
    post(&d, body, 200, "HIT", &r);
    assert_int_equal(r.body_len, orig.body_len);
    assert_memory_equal(r.body, orig.body, orig.body_len);
    td_response_free(&r);
    assert_true(td_metric(&d, "gaitd_cache_checksum_failures_total") == 1);
    assert_true(cache_state_is(&d, "ok"));
    assert_int_equal(td_daemon_stop(&d), 0);
    td_response_free(&orig);
    free(body);
    remove_db(path);
}

static void minpert_answer(const td_daemon_t *d, const char *amplitude, td_response_t *r)
{
    char body[256];
    snprintf(body, sizeof body,
             "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
             "\"gait\":{\"type\":\"circle\",\"amplitude\":%s}}", amplitude);
    assert_int_equal(td_post_json(d, "/v1/displacement", body, r), 0);
    if (r->status != 200)
        fprintf(stderr, "displacement: %ld %.300s\n", r->status, r->body);
    assert_int_equal(r->status, 200);
}

/* The same for a stored minimum-perturbation field: one byte of the blob
 * changed (a finite double stays finite, so its own format checks pass)
 * must not reach an answer: the answer built after the restart is the one
 * a daemon without any cache computes, and the failure is counted. */
static void test_tampered_blob(void **state)
{
    (void)state;
    require("POST", "/v1/displacement");
    char path[256], flags[400];
    tmp_cache_path(path, sizeof path, "tamperblob");
    remove_db(path);
    snprintf(flags, sizeof flags, "--cache %s --blob-mem-mb 0 --front-mem-mb 0", path);
    td_daemon_t d, fresh;
    td_response_t r, want;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    minpert_answer(&d, "0.5", &r);
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);
    assert_true(sql_count(path, "SELECT count(*) FROM blobs") >= 1);
    /* Add 1 to one byte in the middle of every stored field. */
    sql_exec(path, "UPDATE blobs SET data = substr(data, 1, length(data) / 2 - 1)"
                   " || CAST(char((unicode(CAST(substr(data, length(data) / 2, 1) AS TEXT)) + 1) % 128) AS BLOB)"
                   " || substr(data, length(data) / 2 + 1)");

    assert_int_equal(td_daemon_start(&fresh, "--cache off"), 0);
    minpert_answer(&fresh, "0.6", &want);
    assert_int_equal(td_daemon_stop(&fresh), 0);

    assert_int_equal(td_daemon_start(&d, flags), 0);
    minpert_answer(&d, "0.6", &r);
    assert_int_equal(r.body_len, want.body_len);
    assert_memory_equal(r.body, want.body, want.body_len);
    td_response_free(&r);
    assert_true(td_metric(&d, "gaitd_cache_checksum_failures_total") >= 1);
    assert_true(td_metric(&d, "gaitd_blob_hits_total") == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
    td_response_free(&want);
    remove_db(path);
}

/* A cache file from before the checksum column: its rows have none, so
 * they are misses (recomputed, then overwritten with a checksum), and the
 * column is added to the existing table.  The key of the planted row is
 * the request's ETag, taken from a daemon without a cache. */
static void test_old_schema_rows_are_misses(void **state)
{
    (void)state;
    require("POST", "/v1/connection");
    char path[256], flags[400], sql[1024];
    tmp_cache_path(path, sizeof path, "oldschema");
    remove_db(path);
    char *body = connection_body(10, 555, 0);
    td_daemon_t d;
    td_response_t want, r;
    assert_int_equal(td_daemon_start(&d, "--cache off"), 0);
    post(&d, body, 200, "BYPASS", &want);
    assert_int_equal(td_daemon_stop(&d), 0);
    const char *etag = td_header(&want, "ETag");
    assert_non_null(etag);
    assert_int_equal(strlen(etag), 66);
    snprintf(sql, sizeof sql,
             "CREATE TABLE answers(key TEXT PRIMARY KEY, body BLOB NOT NULL, size INTEGER NOT NULL,"
             " atime REAL NOT NULL);"
             "CREATE TABLE blobs(key TEXT PRIMARY KEY, data BLOB NOT NULL, size INTEGER NOT NULL,"
             " atime REAL NOT NULL);"
             "CREATE TABLE meta(name TEXT PRIMARY KEY, value INTEGER NOT NULL);"
             "INSERT INTO meta VALUES('bytes', 12);"
             "INSERT INTO answers VALUES('%.64s', CAST('{\"version\":1}' AS BLOB), 13, 0);", etag + 1);
    sql_exec(path, sql);

    snprintf(flags, sizeof flags, "--cache %s --front-mem-mb 0", path);
    assert_int_equal(td_daemon_start(&d, flags), 0);
    post(&d, body, 200, "MISS", &r);
    assert_int_equal(r.body_len, want.body_len);
    assert_memory_equal(r.body, want.body, want.body_len);
    td_response_free(&r);
    post(&d, body, 200, "HIT", &r);
    assert_memory_equal(r.body, want.body, want.body_len);
    td_response_free(&r);
    assert_true(td_metric(&d, "gaitd_cache_checksum_failures_total") == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
    assert_int_equal(sql_count(path, "SELECT count(*) FROM answers WHERE length(sum) = 32"), 1);
    assert_int_equal(sql_count(path, "SELECT count(*) FROM pragma_table_info('blobs') WHERE name = 'sum'"), 1);
    td_response_free(&want);
    free(body);
    remove_db(path);
}

/* ---- concurrent load on one daemon ---- */

typedef struct {
    const td_daemon_t *d;
    int per_thread;
    unsigned seed_base;
    int misses, hits, other;   /* atomic */
} load_t;

static void load_worker(int i, void *arg)
{
    load_t *l = arg;
    for (int k = 0; k < l->per_thread; k++) {
        char *body = connection_body(30, l->seed_base + (unsigned)(i * 1000 + k), 0);
        for (int rep = 0; rep < 2; rep++) {
            td_response_t r;
            int ok = td_post_json(l->d, "/v1/connection", body, &r) == 0 && r.status == 200;
            const char *x = ok ? td_header(&r, "X-Cache") : NULL;
            if (x && strcmp(x, "MISS") == 0)
                __atomic_fetch_add(&l->misses, 1, __ATOMIC_RELAXED);
            else if (x && strcmp(x, "HIT") == 0)
                __atomic_fetch_add(&l->hits, 1, __ATOMIC_RELAXED);
            else
                __atomic_fetch_add(&l->other, 1, __ATOMIC_RELAXED);
            td_response_free(&r);
        }
        free(body);
    }
}

/* Guards a single daemon locking itself out ("database is locked": access
 * time batches and stores of several workers meeting in SQLite past the
 * busy timeout, answers never stored).  8 clients each send 25 distinct
 * requests, each twice, to 4 workers and 4 HTTP threads with the front
 * off: every first answer is a MISS that is stored, every second a HIT
 * from SQLite, and the counters say exactly that: no error, no busy. */
static void test_no_store_lost_under_load(void **state)
{
    (void)state;
    require("POST", "/v1/connection");
    char path[256], flags[400];
    tmp_cache_path(path, sizeof path, "load");
    remove_db(path);
    snprintf(flags, sizeof flags, "--cache %s --front-mem-mb 0 --workers 4 --http-threads 4 --queue 256",
             path);
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    load_t l = { &d, 25, 5000, 0, 0, 0 };
    td_parallel(8, load_worker, &l);
    assert_int_equal(l.other, 0);
    assert_int_equal(l.misses, 8 * 25);
    assert_int_equal(l.hits, 8 * 25);
    assert_true(td_metric(&d, "gaitd_cache_errors_total") == 0);
    assert_true(td_metric(&d, "gaitd_cache_busy_total") == 0);
    assert_true(td_metric(&d, "gaitd_cache_stores_total") == l.misses);
    assert_true(td_metric(&d, "gaitd_cache_misses_total") == l.misses);
    assert_true(td_metric(&d, "gaitd_cache_hits_total") == l.hits);
    assert_int_equal(td_daemon_stop(&d), 0);
    assert_int_equal(sql_count(path, "SELECT count(*) FROM answers"), 8 * 25);
    remove_db(path);
}

/* ---- an unwritable cache under load ---- */

static int set_immutable(const char *path, int on, char *err, size_t errlen)
{
    int fd = open(path, O_RDONLY | O_NONBLOCK);
    if (fd < 0) {
        snprintf(err, errlen, "open %s: %s", path, strerror(errno));
        return -1;
    }
    int attr = 0;
    int rc = ioctl(fd, FS_IOC_GETFLAGS, &attr);
    if (rc == 0) {
        attr = on ? (attr | FS_IMMUTABLE_FL) : (attr & ~FS_IMMUTABLE_FL);
        rc = ioctl(fd, FS_IOC_SETFLAGS, &attr);
    }
    if (rc != 0)
        snprintf(err, errlen, "chattr %ci %s: %s", on ? '+' : '-', path, strerror(errno));
    close(fd);
    return rc;
}

static char unwritable_path[256];

static void clear_immutable(const char *path)
{
    char p[300], err[400];
    const char *suffix[] = { "", "-wal", "-shm" };
    for (int i = 0; i < 3; i++) {
        snprintf(p, sizeof p, "%s%s", path, suffix[i]);
        if (access(p, F_OK) == 0)
            set_immutable(p, 0, err, sizeof err);
    }
}

/* Runs even when the test failed half way: no immutable file is left behind. */
static int unwritable_teardown(void **state)
{
    (void)state;
    if (unwritable_path[0]) {
        clear_immutable(unwritable_path);
        remove_db(unwritable_path);
        unwritable_path[0] = '\0';
    }
    return 0;
}

typedef struct {
    load_t load;
    const char *path;
    char err[400];
    int chattr_rc;
} unwritable_run_t;

static void unwritable_worker(int i, void *arg)
{
    unwritable_run_t *u = arg;
    if (i > 0) {
        load_worker(i - 1, &u->load);
        return;
    }
    /* Once the clients are well under way (60 of their 320 answers in),
     * storing and touching: make all three files immutable. */
    for (int t = 0; t < 6000 && __atomic_load_n(&u->load.misses, __ATOMIC_RELAXED) +
                                        __atomic_load_n(&u->load.hits, __ATOMIC_RELAXED) < 60; t++)
        usleep(5000);
    char p[300];
    const char *suffix[] = { "", "-wal", "-shm" };
    for (int k = 0; k < 3 && u->chattr_rc == 0; k++) {
        snprintf(p, sizeof p, "%s%s", u->path, suffix[k]);
        u->chattr_rc = set_immutable(p, 1, u->err, sizeof u->err);
    }
}

/* Guards SIGBUS when the cache file becomes unwritable under load: with
 * chattr +i on the database, -wal and -shm while requests ran, the daemon
 * died of SIGBUS (exit 135) in sqlite3WalFrames: the -shm wal-index is a
 * shared writable mapping, and a write fault on a page of an immutable file
 * is SIGBUS.  Now every answer is a 200, the cache is degraded (and says
 * why), stores stop being counted, and after chattr -i the retry brings it
 * back; the daemon exits 0.
 *
 * Needs root (CAP_LINUX_IMMUTABLE) and a filesystem with the immutable flag
 * (ext4, as /tmp is on the machines this runs on; xfs, btrfs and tmpfs since
 * Linux 6.0 have it too).  Without them the test fails, naming the reason:
 * a test that cannot run is not a pass. */
static void test_unwritable_under_load(void **state)
{
    (void)state;
    require("POST", "/v1/connection");
    char flags[400];
    tmp_cache_path(unwritable_path, sizeof unwritable_path, "immutable");
    remove_db(unwritable_path);
    snprintf(flags, sizeof flags, "--cache %s --front-mem-mb 0 --workers 2 --queue 256", unwritable_path);
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    td_response_t r;
    char *warm = connection_body(10, 1, 0);
    post(&d, warm, 200, "MISS", &r);    /* the -wal and -shm exist from here on */
    td_response_free(&r);
    unwritable_run_t u = { { &d, 40, 9000, 0, 0, 0 }, unwritable_path, "", 0 };
    td_parallel(5, unwritable_worker, &u);
    if (u.chattr_rc != 0)
        fail_msg("cannot make the cache file immutable (%s): this test needs root and a filesystem "
                 "supporting chattr +i (ext4, xfs, btrfs)", u.err);
    assert_int_equal(u.load.other, 0);
    assert_int_equal(u.load.misses + u.load.hits, 4 * 40 * 2);
    /* Requests keep being answered, now without the cache. */
    for (int k = 0; k < 3; k++) {
        char *body = connection_body(10, 20000 + (unsigned)k, 0);
        post(&d, body, 200, "MISS", &r);
        td_response_free(&r);
        free(body);
    }
    json_t *ca = healthz_cache(&d);
    assert_string_equal(json_string_value(json_object_get(ca, "state")), "degraded");
    assert_true(json_is_string(json_object_get(ca, "reason")));
    json_decref(ca);
    assert_true(td_metric(&d, "gaitd_cache_degraded") == 1);
    assert_true(td_metric(&d, "gaitd_cache_errors_total") >= 1);
    /* Degraded: nothing is stored, nothing counted as stored. */
    double stores = td_metric(&d, "gaitd_cache_stores_total");
    for (int k = 0; k < 3; k++) {
        char *body = connection_body(10, 30000 + (unsigned)k, 0);
        post(&d, body, 200, "MISS", &r);
        td_response_free(&r);
        free(body);
    }
    assert_true(td_metric(&d, "gaitd_cache_stores_total") == stores);

    clear_immutable(unwritable_path);
    assert_true(wait_cache_state(&d, "ok", 30));
    char *body = connection_body(10, 40000, 0);
    post(&d, body, 200, "MISS", &r);
    td_response_free(&r);
    post(&d, body, 200, "HIT", &r);
    td_response_free(&r);
    free(body);
    free(warm);
    assert_true(td_metric(&d, "gaitd_cache_stores_total") == stores + 1);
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
        cmocka_unit_test(test_deleted_db_wal_left),
        cmocka_unit_test(test_recovers_after_error),
        cmocka_unit_test(test_tampered_answer),
        cmocka_unit_test(test_tampered_blob),
        cmocka_unit_test(test_old_schema_rows_are_misses),
        cmocka_unit_test(test_no_store_lost_under_load),
        cmocka_unit_test_teardown(test_unwritable_under_load, unwritable_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
