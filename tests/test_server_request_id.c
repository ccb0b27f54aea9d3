/* test_server_request_id: tracing through the real daemon.  Every answer
 * carries X-Request-Id (the client's when it is 1 to 128 characters of
 * [A-Za-z0-9._~:-], else 32 hex digits the daemon makes), every request log
 * line carries request_id=, client= and, for 4xx/5xx, problem= with the
 * answer's problem type; 5xx lines are level=warn or error; X-Cache is
 * BYPASS with --cache off; CORS exposes X-Request-Id.  Expected values come
 * from the contract the README documents (Logs, Request ids). */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "daemon.h"

static const char *const json_ct[] = { "Content-Type: application/json", NULL };

static const char *const sweep_body =
    "{\"model\":{\"preset\":\"purcell\"},\"family\":\"circle\","
    "\"amplitudes\":{\"from\":0.1,\"to\":0.5,\"count\":3}}";

static int is_generated_id(const char *id)
{
    if (!id || strlen(id) != 32)
        return 0;
    for (const char *p = id; *p; p++)
        if (!isxdigit((unsigned char)*p) || isupper((unsigned char)*p))
            return 0;
    return 1;
}

/* The request log line carrying request_id=<id> (malloc'd copy), or NULL. */
static char *log_line_of(const char *log, const char *id)
{
    char needle[200];
    snprintf(needle, sizeof needle, " request_id=%s ", id);
    const char *hit = strstr(log, needle);
    while (hit && !strstr(hit, "\n"))
        hit = NULL;
    if (!hit)
        return NULL;
    const char *start = hit;
    while (start > log && start[-1] != '\n')
        start--;
    const char *end = strchr(hit, '\n');
    return strndup(start, (size_t)(end - start));
}

/* The daemon writes request lines in batches (every 100 ms) and removes
 * its log when stopped: poll the log for the line (up to 10 s, then NULL). */
static char *wait_log_line(const td_daemon_t *d, const char *id)
{
    for (int i = 0; i < 1000; i++) {
        char *log = td_daemon_log(d);
        char *line = log_line_of(log, id);
        free(log);
        if (line)
            return line;
        usleep(10000);
    }
    return NULL;
}

static void request_with_id(const td_daemon_t *d, const char *method, const char *path,
                            const char *id, const char *body, td_response_t *r)
{
    char h[300];
    snprintf(h, sizeof h, "X-Request-Id: %s", id);
    const char *headers[] = { h, "Content-Type: application/json", NULL };
    assert_int_equal(td_request(d, method, path, headers, body, r), 0);
}

static void test_client_id_kept(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--workers 1"), 0);
    /* One id per kind of answer: inline GET, a computation in the pool, a
     * 422, a 404, a preflight, a 405. */
    struct {
        const char *method, *path, *id, *body;
        long status;
        const char *problem;
    } cases[] = {
        { "GET", "/v1/models", "a", NULL, 200, NULL },
        { "POST", "/v1/sweep", "0af7651916cd43dd8448eb211c80319c", NULL, 200, NULL },
        { "POST", "/v1/sweep", "00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01",
          "{\"radius\":1}", 422, "unknown_member" },
        { "GET", "/no/such/thing", "req.1_x~y:z", NULL, 404, "not_found" },
        { "OPTIONS", "/v1/sweep", "Z-9", NULL, 204, NULL },
        { "DELETE", "/v1/sweep", "trace:delete", NULL, 405, "method_not_allowed" },
    };
    size_t n = sizeof cases / sizeof *cases;
    for (size_t i = 0; i < n; i++) {
        td_response_t r;
        const char *body = cases[i].body ? cases[i].body
                           : strcmp(cases[i].method, "POST") == 0 ? sweep_body : NULL;
        request_with_id(&d, cases[i].method, cases[i].path, cases[i].id, body, &r);
        assert_int_equal(r.status, cases[i].status);
        assert_non_null(td_header(&r, "X-Request-Id"));
        assert_string_equal(td_header(&r, "X-Request-Id"), cases[i].id);
        td_response_free(&r);
    }
    /* The longest accepted id: 128 characters. */
    char longest[129];
    memset(longest, 'k', 128);
    longest[128] = '\0';
    td_response_t r;
    request_with_id(&d, "GET", "/healthz", longest, NULL, &r);
    assert_string_equal(td_header(&r, "X-Request-Id"), longest);
    td_response_free(&r);

    for (size_t i = 0; i < n; i++) {
        char *line = wait_log_line(&d, cases[i].id);
        if (!line)
            fprintf(stderr, "no log line with request_id=%s\n", cases[i].id);
        assert_non_null(line);
        char status[32];
        snprintf(status, sizeof status, " status=%ld ", cases[i].status);
        assert_non_null(strstr(line, status));
        assert_non_null(strstr(line, " client=127.0.0.1:"));
        assert_non_null(strstr(line, " level=info "));
        if (cases[i].problem) {
            char want[64];
            snprintf(want, sizeof want, " problem=%s ", cases[i].problem);
            assert_non_null(strstr(line, want));
        } else {
            assert_null(strstr(line, " problem="));
        }
        free(line);
    }
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void test_invalid_ids_replaced(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--workers 1"), 0);
    char too_long[130];
    memset(too_long, 'k', 129);
    too_long[129] = '\0';
    const char *bad[] = { too_long, "has space", "quote\"d", "semi;colon", "slash/ed", "=" };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        td_response_t r;
        request_with_id(&d, "GET", "/v1/models", bad[i], NULL, &r);
        assert_int_equal(r.status, 200);
        const char *id = td_header(&r, "X-Request-Id");
        if (!is_generated_id(id))
            fprintf(stderr, "sent %s, got X-Request-Id %s\n", bad[i], id ? id : "(none)");
        assert_true(is_generated_id(id));
        td_response_free(&r);
    }
    /* Without one: a generated id on every answer, a different one each
     * time (128 random bits: a repeat among 200 has probability < 1e-34). */
    enum { N = 200 };
    static char ids[N][33];
    for (int i = 0; i < N; i++) {
        td_response_t r;
        assert_int_equal(td_get(&d, i % 2 ? "/v1/models" : "/healthz", &r), 0);
        const char *id = td_header(&r, "X-Request-Id");
        assert_true(is_generated_id(id));
        memcpy(ids[i], id, 33);
        td_response_free(&r);
    }
    for (int i = 0; i < N; i++)
        for (int j = i + 1; j < N; j++)
            assert_string_not_equal(ids[i], ids[j]);
    char *line = wait_log_line(&d, ids[N - 1]);
    assert_non_null(line);
    assert_non_null(strstr(line, "path=\"/v1/models\""));
    free(line);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* A job past its deadline is a 504: its line is level=warn with the type. */
static void test_5xx_logged_as_warning(void **state)
{
    (void)state;
    td_daemon_t d;
    /* A 1 ms deadline and a sweep of 400 amplitudes (some 0.1 s of work,
     * measured 0.2 s): the deadline passes first. */
    assert_int_equal(td_daemon_start(&d, "--workers 1 --deadline-ms 1 --cache off"), 0);
    td_response_t r;
    request_with_id(&d, "POST", "/v1/sweep", "slow-one",
                    "{\"model\":{\"preset\":\"purcell\"},\"family\":\"circle\","
                    "\"amplitudes\":{\"from\":0.01,\"to\":1.5,\"count\":400}}", &r);
    if (r.status != 504)
        fprintf(stderr, "expected 504, got %ld: %.300s\n", r.status, r.body);
    assert_int_equal(r.status, 504);
    assert_string_equal(td_header(&r, "X-Request-Id"), "slow-one");
    json_t *p = td_assert_problem(&r, 504, NULL);
    assert_string_equal(json_string_value(json_object_get(p, "type")),
                        "urn:gaitd:problem:deadline_exceeded");
    json_decref(p);
    td_response_free(&r);
    char *line = wait_log_line(&d, "slow-one");
    assert_non_null(line);
    assert_non_null(strstr(line, " level=warn "));
    assert_non_null(strstr(line, " status=504 "));
    assert_non_null(strstr(line, " problem=deadline_exceeded "));
    free(line);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void test_cache_bypass(void **state)
{
    (void)state;
    td_daemon_t off, on;
    assert_int_equal(td_daemon_start(&off, "--workers 1 --cache off"), 0);
    assert_int_equal(td_daemon_start(&on, "--workers 1"), 0);
    for (int i = 0; i < 2; i++) {
        td_response_t r;
        assert_int_equal(td_request(&off, "POST", "/v1/sweep", json_ct, sweep_body, &r), 0);
        assert_int_equal(r.status, 200);
        assert_string_equal(td_header(&r, "X-Cache"), "BYPASS");
        td_response_free(&r);
        assert_int_equal(td_get(&off, "/v1/models", &r), 0);
        assert_string_equal(td_header(&r, "X-Cache"), "BYPASS");
        td_response_free(&r);
        /* With the cache on: computed, then found. */
        assert_int_equal(td_request(&on, "POST", "/v1/sweep", json_ct, sweep_body, &r), 0);
        assert_int_equal(r.status, 200);
        assert_string_equal(td_header(&r, "X-Cache"), i == 0 ? "MISS" : "HIT");
        td_response_free(&r);
    }
    assert_int_equal(td_daemon_stop(&off), 0);
    assert_int_equal(td_daemon_stop(&on), 0);
}

static void test_cors_exposes_request_id(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--workers 1 --cors-origins https://a.example"), 0);
    static const char *const simple[] = { "Origin: https://a.example", NULL };
    td_response_t r;
    assert_int_equal(td_request(&d, "GET", "/v1/models", simple, NULL, &r), 0);
    const char *ex = td_header(&r, "Access-Control-Expose-Headers");
    assert_non_null(ex);
    assert_non_null(strcasestr(ex, "X-Request-Id"));
    td_response_free(&r);
    static const char *const pre[] = { "Origin: https://a.example",
                                       "Access-Control-Request-Method: POST",
                                       "Access-Control-Request-Headers: content-type, x-request-id",
                                       NULL };
    assert_int_equal(td_request(&d, "OPTIONS", "/v1/sweep", pre, NULL, &r), 0);
    assert_int_equal(r.status, 204);
    const char *ah = td_header(&r, "Access-Control-Allow-Headers");
    assert_non_null(ah);
    assert_non_null(strcasestr(ah, "X-Request-Id"));
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* One answer read off a keep-alive socket: the header block (into head,
 * NUL-terminated) and a body of Content-Length bytes (malloc'd into *body).
 * Returns the body length, or -1. */
static long read_answer(int fd, char *head, size_t cap, char **body)
{
    size_t n = 0;
    char *end = NULL;
    while (!end) {
        if (n + 1 >= cap)
            return -1;
        ssize_t k = read(fd, head + n, 1); /* byte by byte: nothing of the body is read early */
        if (k <= 0)
            return -1;
        n += (size_t)k;
        head[n] = '\0';
        end = strstr(head, "\r\n\r\n");
    }
    const char *cl = strcasestr(head, "\r\nContent-Length:");
    if (!cl)
        return -1;
    long len = strtol(cl + 17, NULL, 10);
    *body = malloc((size_t)len + 1);
    for (long got = 0; got < len;) {
        ssize_t k = read(fd, *body + got, (size_t)(len - got));
        if (k <= 0) {
            free(*body);
            return -1;
        }
        got += k;
    }
    (*body)[len] = '\0';
    return len;
}

/* The value of header `name` in a raw header block (static copy), or NULL. */
static const char *raw_header(const char *head, const char *name)
{
    static char v[256];
    char needle[64];
    snprintf(needle, sizeof needle, "\r\n%s: ", name);
    const char *p = strcasestr(head, needle);
    if (!p)
        return NULL;
    p += strlen(needle);
    size_t k = strcspn(p, "\r");
    snprintf(v, sizeof v, "%.*s", (int)k, p);
    return v;
}

/* The id of answer i of a run of answers on one connection, from its
 * header block `head`: there is exactly one X-Request-Id line, it is
 * client_id for answer 2 (the request that sent one) and a generated id
 * for the others, and no earlier answer of the run had it (ids[i] keeps
 * it). */
#define ID_MAX 140
static void check_run_id(const char *head, char ids[][ID_MAX], int i, const char *client_id)
{
    const char *id = raw_header(head, "X-Request-Id");
    assert_non_null(id);
    assert_null(strcasestr(strcasestr(head, "\r\nX-Request-Id:") + 2, "\r\nX-Request-Id:"));
    snprintf(ids[i], ID_MAX, "%s", id);
    if (i == 2)
        assert_string_equal(ids[i], client_id);
    else
        assert_true(is_generated_id(ids[i]));
    for (int j = 0; j < i; j++)
        assert_string_not_equal(ids[i], ids[j]);
}

/* A connection sends the memoised answer's response object again with only
 * its X-Request-Id replaced: on one keep-alive connection every answer still
 * carries its own id (the client's, or a new one), and the body, ETag,
 * Content-Encoding and X-Cache of a fresh connection's answer, whatever the
 * order of plain, gzip and client-id requests. */
static void test_ids_on_one_connection(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--workers 1"), 0);
    td_response_t plain, gz;
    assert_int_equal(td_get(&d, "/v1/models", &plain), 0); /* computes the memo */
    td_response_free(&plain);
    assert_int_equal(td_get(&d, "/v1/models", &plain), 0);
    assert_string_equal(td_header(&plain, "X-Cache"), "HIT");
    static const char *const acc[] = { "Accept-Encoding: gzip", NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/models", acc, NULL, &gz), 0);
    assert_string_equal(td_header(&gz, "Content-Encoding"), "gzip");
    int fd = td_connect_from(&d, NULL);
    assert_true(fd >= 0);
    /* plain, plain, plain with a client id, plain, gzip, gzip, plain */
    static const char *const extra[] = { "", "", "X-Request-Id: client-id-1\r\n", "",
                                         "Accept-Encoding: gzip\r\n", "Accept-Encoding: gzip\r\n",
                                         "" };
    enum { N = sizeof extra / sizeof extra[0] };
    char ids[N][ID_MAX];
    for (int i = 0; i < N; i++) {
        char req[256];
        int len = snprintf(req, sizeof req, "GET /v1/models HTTP/1.1\r\nHost: x\r\n%s\r\n", extra[i]);
        assert_int_equal(write(fd, req, (size_t)len), len);
        char head[4096];
        char *body = NULL;
        long n = read_answer(fd, head, sizeof head, &body);
        assert_true(n >= 0);
        int is_gz = strstr(extra[i], "gzip") != NULL;
        const td_response_t *want = is_gz ? &gz : &plain;
        assert_int_equal((size_t)n, want->body_len);
        assert_memory_equal(body, want->body, want->body_len);
        free(body);
        assert_string_equal(raw_header(head, "ETag"), td_header(want, "ETag"));
        assert_string_equal(raw_header(head, "X-Cache"), "HIT");
        assert_string_equal(raw_header(head, "Vary"), "Accept-Encoding");
        assert_int_equal(raw_header(head, "Content-Encoding") != NULL, is_gz);
        check_run_id(head, ids, i, "client-id-1");
    }
    close(fd);
    td_response_free(&plain);
    td_response_free(&gz);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* The same for cache hits of a compute endpoint: a connection keeps the
 * response of its last hit and sends it again with only its X-Request-Id
 * replaced while the memory front holds that very answer.  On one
 * keep-alive connection: a miss, hits (plain, with a client id, with
 * Accept-Encoding: gzip, which a 969-byte answer does not use), a miss of
 * another body in between, then the answer evicted from the front by a
 * third one (a front of room for one answer) and found in SQLite: every
 * answer has its own id and the bytes and headers of a fresh connection's,
 * and the counters say where each hit came from (gaitd_cache_front_hits_total
 * does not count the one from SQLite). */
static void test_hit_ids_on_one_connection(void **state)
{
    (void)state;
    static const char body_a[] = "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":1}}";
    static const char body_b[] = "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":0.5}}";
    static const char body_c[] = "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":0.25}}";
    td_daemon_t d;
    /* 0.0015 MiB: one answer of about 1 kB with its key and bookkeeping */
    assert_int_equal(td_daemon_start(&d, "--workers 1 --cache :memory: --front-mem-mb 0.0015"), 0);
    td_response_t want;
    assert_int_equal(td_request(&d, "POST", "/v1/displacement", json_ct, body_a, &want), 0);
    assert_int_equal(want.status, 200);
    assert_string_equal(td_header(&want, "X-Cache"), "MISS");
    int fd = td_connect_from(&d, NULL);
    assert_true(fd >= 0);
    /* which body, extra header lines, the X-Cache expected */
    static const struct { const char *body, *extra, *xcache; int front; } steps[] = {
        { body_a, "", "HIT", 1 },
        { body_a, "", "HIT", 1 },
        { body_a, "X-Request-Id: client-id-2\r\n", "HIT", 1 },
        { body_a, "Accept-Encoding: gzip\r\n", "HIT", 1 },
        { body_b, "", "MISS", 0 },          /* evicts a from the front */
        { body_a, "", "HIT", 0 },           /* from SQLite, back in the front (evicts b) */
        { body_a, "", "HIT", 1 },
        { body_c, "", "MISS", 0 },          /* evicts a */
        { body_a, "", "HIT", 0 },
        { body_a, "", "HIT", 1 },
    };
    enum { N = sizeof steps / sizeof steps[0] };
    char ids[N][ID_MAX];
    for (int i = 0; i < N; i++) {
        double hits0 = td_metric(&d, "gaitd_cache_hits_total");
        double front0 = td_metric(&d, "gaitd_cache_front_hits_total");
        char req[512];
        int len = snprintf(req, sizeof req,
                           "POST /v1/displacement HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                           "Content-Length: %zu\r\n%s\r\n%s", strlen(steps[i].body), steps[i].extra,
                           steps[i].body);
        assert_int_equal(write(fd, req, (size_t)len), len);
        char head[4096];
        char *body = NULL;
        long n = read_answer(fd, head, sizeof head, &body);
        assert_true(n >= 0);
        assert_non_null(strstr(head, " 200 "));
        assert_string_equal(raw_header(head, "X-Cache"), steps[i].xcache);
        if (steps[i].body == body_a) {
            assert_int_equal((size_t)n, want.body_len);
            assert_memory_equal(body, want.body, want.body_len);
            assert_string_equal(raw_header(head, "ETag"), td_header(&want, "ETag"));
            assert_string_equal(raw_header(head, "Content-Type"), "application/json");
            assert_null(raw_header(head, "Content-Encoding"));
            assert_null(raw_header(head, "Vary"));
            assert_true(td_metric(&d, "gaitd_cache_hits_total") == hits0 + 1);
            assert_true(td_metric(&d, "gaitd_cache_front_hits_total") == front0 + steps[i].front);
        }
        free(body);
        check_run_id(head, ids, i, "client-id-2");
    }
    close(fd);
    td_response_free(&want);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* A connection routes a repeated method and path once, but authorises
 * every request: with --api-key, on one keep-alive connection, requests
 * with the key are answered and one without it in between gets 401. */
static void test_key_checked_on_one_connection(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--api-key s3cret"), 0);
    int fd = td_connect_from(&d, NULL);
    assert_true(fd >= 0);
    static const char *const keys[] = { "X-API-Key: s3cret\r\n", "X-API-Key: s3cret\r\n", "",
                                        "X-API-Key: wrong\r\n", "X-API-Key: s3cret\r\n" };
    static const int want[] = { 200, 200, 401, 401, 200 };
    for (int i = 0; i < 5; i++) {
        char req[256];
        int len = snprintf(req, sizeof req, "GET /v1/models HTTP/1.1\r\nHost: x\r\n%s\r\n", keys[i]);
        assert_int_equal(write(fd, req, (size_t)len), len);
        char head[4096];
        char *body = NULL;
        long n = read_answer(fd, head, sizeof head, &body);
        assert_true(n >= 0);
        int status = 0;
        assert_int_equal(sscanf(head, "HTTP/1.1 %d", &status), 1);
        assert_int_equal(status, want[i]);
        free(body);
    }
    close(fd);
    assert_int_equal(td_daemon_stop(&d), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_client_id_kept),
        cmocka_unit_test(test_invalid_ids_replaced),
        cmocka_unit_test(test_5xx_logged_as_warning),
        cmocka_unit_test(test_cache_bypass),
        cmocka_unit_test(test_cors_exposes_request_id),
        cmocka_unit_test(test_ids_on_one_connection),
        cmocka_unit_test(test_hit_ids_on_one_connection),
        cmocka_unit_test(test_key_checked_on_one_connection),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
