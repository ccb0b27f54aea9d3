/* test_server_http: the daemon's HTTP contract against the real binary on
 * loopback: routing (404, 405 + Allow, HEAD, OPTIONS), every error status as
 * problem+json (400, 401, 404, 405, 413, 415, 422), the API key, CORS,
 * /healthz, /metrics, /openapi.yaml served byte for byte and listing every
 * route the daemon serves, flags vs environment, and inputs that must not
 * crash or hang it.  Expected values come from the API contract as the README
 * documents it (status codes, header names) and RFC 9110 / RFC 9457, not from
 * the implementation. */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/wait.h>

#include "api.h"
#include "daemon.h"

static const char *const json_ct[] = { "Content-Type: application/json", NULL };

/* The first registered endpoint with this method, or NULL. */
static const api_endpoint_t *first_endpoint(const char *method)
{
    for (size_t i = 0; api_endpoints[i]; i++)
        if (strcmp(api_endpoints[i]->method, method) == 0)
            return api_endpoints[i];
    return NULL;
}

static void expect_status(const td_daemon_t *d, const char *method, const char *path,
                          const char *const *headers, const char *body, long status)
{
    td_response_t r;
    assert_int_equal(td_request(d, method, path, headers, body, &r), 0);
    if (r.status != status)
        fprintf(stderr, "%s %s: expected %ld got %ld: %s\n", method, path, status, r.status, r.body);
    assert_int_equal(r.status, status);
    td_response_free(&r);
}

static void test_healthz(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, NULL), 0);
    td_response_t r;
    assert_int_equal(td_get(&d, "/healthz", &r), 0);
    assert_int_equal(r.status, 200);
    assert_non_null(td_header(&r, "Content-Type"));
    assert_true(strncmp(td_header(&r, "Content-Type"), "application/json", 16) == 0);
    json_t *j = td_json(&r);
    assert_non_null(j);
    assert_true(json_is_true(json_object_get(j, "live")));
    assert_true(json_is_true(json_object_get(j, "ready")));
    assert_string_equal(json_string_value(json_object_get(json_object_get(j, "cache"), "mode")), "memory");
    json_decref(j);
    td_response_free(&r);

    /* HEAD: same status and headers, no body (RFC 9110 9.3.2). */
    assert_int_equal(td_request(&d, "HEAD", "/healthz", NULL, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    assert_int_equal(r.body_len, 0);
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void test_not_found_and_method(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, NULL), 0);
    td_response_t r;
    assert_int_equal(td_get(&d, "/no/such/thing", &r), 0);
    json_decref(td_assert_problem(&r, 404, NULL));
    td_response_free(&r);
    assert_int_equal(td_get(&d, "/v1/nothing-here", &r), 0);
    json_decref(td_assert_problem(&r, 404, NULL));
    td_response_free(&r);

    /* 405 carries Allow with the methods the path has (RFC 9110 15.5.6). */
    assert_int_equal(td_request(&d, "POST", "/healthz", json_ct, "{}", &r), 0);
    json_decref(td_assert_problem(&r, 405, NULL));
    assert_non_null(td_header(&r, "Allow"));
    assert_non_null(strstr(td_header(&r, "Allow"), "GET"));
    assert_null(strstr(td_header(&r, "Allow"), "POST"));
    td_response_free(&r);
    assert_int_equal(td_request(&d, "DELETE", "/metrics", NULL, NULL, &r), 0);
    json_decref(td_assert_problem(&r, 405, NULL));
    td_response_free(&r);

    const api_endpoint_t *post = first_endpoint("POST");
    if (post) {
        assert_int_equal(td_get(&d, post->path, &r), 0);
        json_decref(td_assert_problem(&r, 405, NULL));
        assert_non_null(td_header(&r, "Allow"));
        assert_non_null(strstr(td_header(&r, "Allow"), "POST"));
        assert_null(strstr(td_header(&r, "Allow"), "GET"));
        td_response_free(&r);
    }
    const api_endpoint_t *get = first_endpoint("GET");
    if (get) {
        assert_int_equal(td_request(&d, "POST", get->path, json_ct, "{}", &r), 0);
        json_decref(td_assert_problem(&r, 405, NULL));
        assert_non_null(strstr(td_header(&r, "Allow"), "GET"));
        td_response_free(&r);
    }
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void test_body_errors(void **state)
{
    (void)state;
    const api_endpoint_t *post = first_endpoint("POST");
    if (!post) {
        skip();
        return;
    }
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--max-body 1000"), 0);
    td_response_t r;
    json_t *p;

    /* 415: not JSON, or no Content-Type at all. */
    static const char *const text_ct[] = { "Content-Type: text/plain", NULL };
    assert_int_equal(td_request(&d, "POST", post->path, text_ct, "{}", &r), 0);
    json_decref(td_assert_problem(&r, 415, NULL));
    td_response_free(&r);
    assert_int_equal(td_request(&d, "POST", post->path, NULL, "{}", &r), 0);
    json_decref(td_assert_problem(&r, 415, NULL));
    td_response_free(&r);
    /* application/json with a charset parameter is JSON. */
    static const char *const charset_ct[] = { "Content-Type: application/json; charset=utf-8", NULL };
    assert_int_equal(td_request(&d, "POST", post->path, charset_ct, "{", &r), 0);
    json_decref(td_assert_problem(&r, 400, NULL));
    td_response_free(&r);

    /* 400: malformed JSON, with jansson's position in the detail. */
    assert_int_equal(td_post_json(&d, post->path, "{\"model\": [1, 2,,]}", &r), 0);
    p = td_assert_problem(&r, 400, NULL);
    assert_non_null(strstr(json_string_value(json_object_get(p, "detail")), "line 1"));
    json_decref(p);
    td_response_free(&r);
    assert_int_equal(td_post_json(&d, post->path, "", &r), 0);
    json_decref(td_assert_problem(&r, 400, NULL));
    td_response_free(&r);
    /* Duplicate member names are ambiguous: rejected as malformed. */
    assert_int_equal(td_post_json(&d, post->path, "{\"a\":1,\"a\":2}", &r), 0);
    json_decref(td_assert_problem(&r, 400, NULL));
    td_response_free(&r);

    /* 413 from the announced Content-Length ... */
    char big[2001];
    memset(big, ' ', 2000);
    big[0] = '{';
    big[1999] = '}';
    big[2000] = '\0';
    assert_int_equal(td_post_json(&d, post->path, big, &r), 0);
    json_decref(td_assert_problem(&r, 413, NULL));
    td_response_free(&r);
    /* ... and while reading a chunked body that announces nothing. */
    static const char *const chunked[] = { "Content-Type: application/json",
                                           "Transfer-Encoding: chunked", NULL };
    assert_int_equal(td_request(&d, "POST", post->path, chunked, big, &r), 0);
    json_decref(td_assert_problem(&r, 413, NULL));
    td_response_free(&r);

    /* 422: valid JSON, unknown member (every endpoint rejects unknown
     * members through api_check_members and names the member). */
    assert_int_equal(td_post_json(&d, post->path, "{\"no_such_member\": 1}", &r), 0);
    p = td_assert_problem(&r, 422, NULL);
    assert_true(json_is_string(json_object_get(p, "field")));
    json_decref(p);
    td_response_free(&r);
    /* A JSON array where an object belongs is a 422 too, not a crash. */
    assert_int_equal(td_post_json(&d, post->path, "[1,2,3]", &r), 0);
    json_decref(td_assert_problem(&r, 422, NULL));
    td_response_free(&r);

    expect_status(&d, "GET", "/healthz", NULL, NULL, 200);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void test_api_key(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--api-key s3cret-key"), 0);
    const char *path = api_endpoints[0] ? api_endpoints[0]->path : "/v1/anything";
    const char *method = api_endpoints[0] ? api_endpoints[0]->method : "GET";
    const char *body = strcmp(method, "POST") == 0 ? "{}" : NULL;
    td_response_t r;

    assert_int_equal(td_request(&d, method, path, json_ct, body, &r), 0);
    json_decref(td_assert_problem(&r, 401, NULL));
    assert_non_null(td_header(&r, "WWW-Authenticate"));
    td_response_free(&r);
    /* Unknown /v1 paths need the key too (no probing without it). */
    assert_int_equal(td_get(&d, "/v1/does-not-exist", &r), 0);
    json_decref(td_assert_problem(&r, 401, NULL));
    td_response_free(&r);

    static const char *const wrong[] = { "Authorization: Bearer s3cret-kez", "Content-Type: application/json", NULL };
    static const char *const prefix[] = { "X-API-Key: s3cret-ke", "Content-Type: application/json", NULL };
    static const char *const longer[] = { "X-API-Key: s3cret-key-and-more", "Content-Type: application/json", NULL };
    static const char *const bearer[] = { "Authorization: Bearer s3cret-key", "Content-Type: application/json", NULL };
    static const char *const xkey[] = { "X-API-Key: s3cret-key", "Content-Type: application/json", NULL };
    expect_status(&d, method, path, wrong, body, 401);
    expect_status(&d, method, path, prefix, body, 401);
    expect_status(&d, method, path, longer, body, 401);
    assert_int_equal(td_request(&d, method, path, bearer, body, &r), 0);
    assert_int_not_equal(r.status, 401);
    td_response_free(&r);
    assert_int_equal(td_request(&d, method, path, xkey, body, &r), 0);
    assert_int_not_equal(r.status, 401);
    td_response_free(&r);
    /* With the key, an unknown /v1 path is a plain 404. */
    static const char *const xkey_only[] = { "X-API-Key: s3cret-key", NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/does-not-exist", xkey_only, NULL, &r), 0);
    json_decref(td_assert_problem(&r, 404, NULL));
    td_response_free(&r);

    /* /healthz and /metrics stay open; a preflight needs no key. */
    expect_status(&d, "GET", "/healthz", NULL, NULL, 200);
    expect_status(&d, "GET", "/metrics", NULL, NULL, 200);
    expect_status(&d, "OPTIONS", path, NULL, NULL, 204);
    assert_int_equal(td_daemon_stop(&d), 0);

    /* The key may come from the environment instead of the flag. */
    static const char *const env[] = { "GAITD_API_KEY=from-env", NULL };
    assert_int_equal(td_daemon_start_argv(&d, NULL, env), 0);
    static const char *const envkey[] = { "X-API-Key: from-env", "Content-Type: application/json", NULL };
    expect_status(&d, "GET", "/v1/does-not-exist", NULL, NULL, 401);
    expect_status(&d, "GET", "/v1/does-not-exist", envkey, NULL, 404);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* Guards Vary: Origin with a list of allowed origins: it was sent only with
 * a matching Origin, so the answer to a request without Origin (or from an
 * unlisted one) said nothing about depending on it, and a shared cache could
 * serve that answer, which has no Access-Control-Allow-Origin, to a browser
 * on a listed origin.  Checked on /healthz, on /v1/models both when it is
 * computed and when the stored answer is served, on a 304 and on an error. */
static void test_cors_vary(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cors-origins https://a.example,https://b.example"), 0);
    static const char *const unlisted[] = { "Origin: https://evil.example", NULL };
    const char *paths[] = { "/healthz", "/v1/models", "/v1/models", "/v1/does-not-exist" };
    td_response_t r;
    for (size_t i = 0; i < sizeof paths / sizeof paths[0]; i++) {
        for (int o = 0; o < 2; o++) {
            assert_int_equal(td_request(&d, "GET", paths[i], o ? unlisted : NULL, NULL, &r), 0);
            assert_null(td_header(&r, "Access-Control-Allow-Origin"));
            if (!td_header(&r, "Vary"))
                fprintf(stderr, "GET %s (%s Origin): no Vary\n", paths[i], o ? "unlisted" : "no");
            assert_non_null(td_header(&r, "Vary"));
            assert_non_null(strcasestr(td_header(&r, "Vary"), "Origin"));
            td_response_free(&r);
        }
    }
    assert_int_equal(td_get(&d, "/v1/models", &r), 0);
    assert_non_null(td_header(&r, "ETag"));
    char inm[128];
    snprintf(inm, sizeof inm, "If-None-Match: %s", td_header(&r, "ETag"));
    td_response_free(&r);
    const char *const cond[] = { inm, NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/models", cond, NULL, &r), 0);
    assert_int_equal(r.status, 304);
    assert_non_null(td_header(&r, "Vary"));
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* Guards the trailing whitespace of header values: RFC 9110 5.5 leaves it
 * out of the value, libmicrohttpd 0.9.75 keeps it, and the daemon compared
 * the raw value, so "X-API-Key: KEY " (or a tab, or "Bearer KEY ") was a 401
 * and "Origin: https://a.example " got no Access-Control-Allow-Origin.
 * libcurl sends custom header lines verbatim.  Trailing whitespace only:
 * a longer or different key is still refused. */
static void test_header_trailing_whitespace(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cors-origins https://a.example,https://b.example "
                                         "--api-key s3cret-key"), 0);
    static const char *const xkey_sp[] = { "X-API-Key: s3cret-key ", NULL };
    static const char *const xkey_tab[] = { "X-API-Key: s3cret-key\t", NULL };
    static const char *const bearer_sp[] = { "Authorization: Bearer s3cret-key  ", NULL };
    static const char *const xkey_more[] = { "X-API-Key: s3cret-key x", NULL };
    expect_status(&d, "GET", "/v1/does-not-exist", xkey_sp, NULL, 404);
    expect_status(&d, "GET", "/v1/does-not-exist", xkey_tab, NULL, 404);
    expect_status(&d, "GET", "/v1/does-not-exist", bearer_sp, NULL, 404);
    expect_status(&d, "GET", "/v1/does-not-exist", xkey_more, NULL, 401);

    static const char *const origin_sp[] = { "Origin: https://b.example ", NULL };
    td_response_t r;
    assert_int_equal(td_request(&d, "GET", "/healthz", origin_sp, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    assert_non_null(td_header(&r, "Access-Control-Allow-Origin"));
    assert_string_equal(td_header(&r, "Access-Control-Allow-Origin"), "https://b.example");
    td_response_free(&r);
    static const char *const origin_other[] = { "Origin: https://b.example.evil ", NULL };
    assert_int_equal(td_request(&d, "GET", "/healthz", origin_other, NULL, &r), 0);
    assert_null(td_header(&r, "Access-Control-Allow-Origin"));
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void test_cors(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cors-origins https://a.example,https://b.example --api-key k"), 0);
    const char *path = api_endpoints[0] ? api_endpoints[0]->path : "/healthz";
    td_response_t r;

    static const char *const pre_a[] = { "Origin: https://b.example",
                                         "Access-Control-Request-Method: POST",
                                         "Access-Control-Request-Headers: content-type, x-api-key", NULL };
    assert_int_equal(td_request(&d, "OPTIONS", path, pre_a, NULL, &r), 0);
    assert_int_equal(r.status, 204);
    assert_non_null(td_header(&r, "Access-Control-Allow-Origin"));
    assert_string_equal(td_header(&r, "Access-Control-Allow-Origin"), "https://b.example");
    const char *ah = td_header(&r, "Access-Control-Allow-Headers");
    assert_non_null(ah);
    assert_non_null(strcasestr(ah, "Authorization"));
    assert_non_null(strcasestr(ah, "X-API-Key"));
    assert_non_null(strcasestr(ah, "Content-Type"));
    assert_non_null(td_header(&r, "Access-Control-Allow-Methods"));
    td_response_free(&r);

    static const char *const evil[] = { "Origin: https://evil.example",
                                        "Access-Control-Request-Method: POST", NULL };
    assert_int_equal(td_request(&d, "OPTIONS", path, evil, NULL, &r), 0);
    assert_null(td_header(&r, "Access-Control-Allow-Origin"));
    td_response_free(&r);

    static const char *const simple[] = { "Origin: https://a.example", NULL };
    assert_int_equal(td_request(&d, "GET", "/healthz", simple, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    assert_string_equal(td_header(&r, "Access-Control-Allow-Origin"), "https://a.example");
    assert_non_null(td_header(&r, "Vary"));
    td_response_free(&r);
    /* Errors carry CORS headers too, or a browser could not read them. */
    assert_int_equal(td_request(&d, "GET", "/v1/x", simple, NULL, &r), 0);
    json_decref(td_assert_problem(&r, 401, NULL));
    assert_string_equal(td_header(&r, "Access-Control-Allow-Origin"), "https://a.example");
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);

    assert_int_equal(td_daemon_start(&d, "--cors-origins *"), 0);
    static const char *const any[] = { "Origin: http://localhost:3000", NULL };
    assert_int_equal(td_request(&d, "GET", "/healthz", any, NULL, &r), 0);
    assert_string_equal(td_header(&r, "Access-Control-Allow-Origin"), "*");
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);

    /* Default: no origin is allowed. */
    assert_int_equal(td_daemon_start(&d, NULL), 0);
    assert_int_equal(td_request(&d, "GET", "/healthz", any, NULL, &r), 0);
    assert_null(td_header(&r, "Access-Control-Allow-Origin"));
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    fclose(f);
    if (b) {
        b[n] = '\0';
        *len = (size_t)n;
    }
    return b;
}

static const char *openapi_path(void)
{
    const char *p = getenv("GAITD_OPENAPI");
    return p && *p ? p : "openapi.yaml";
}

/* Whether openapi.yaml has `path` under "paths:" with operation `method`
 * (lower case).  Paths sit at two spaces of indentation, operations at four. */
static int openapi_has(const char *doc, const char *path, const char *method)
{
    char want[300];
    snprintf(want, sizeof want, "\n  %s:", path);
    const char *paths = strstr(doc, "\npaths:");
    if (!paths)
        return 0;
    const char *end = strstr(paths, "\ncomponents:");
    const char *p = strstr(paths, want);
    if (!p || (end && p > end))
        return 0;
    p += strlen(want);
    char op[32];
    snprintf(op, sizeof op, "\n    %s:", method);
    const char *next = strstr(p, "\n  /");
    const char *o = strstr(p, op);
    return o && (!next || o < next) && (!end || o < end);
}

static void test_openapi(void **state)
{
    (void)state;
    size_t flen = 0;
    char *file = read_file(openapi_path(), &flen);
    assert_non_null(file);
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, NULL), 0);
    td_response_t r;
    assert_int_equal(td_get(&d, "/openapi.yaml", &r), 0);
    assert_int_equal(r.status, 200);
    assert_non_null(strstr(td_header(&r, "Content-Type"), "yaml"));
    /* Served as is: the same bytes as the top-level file (the build
     * embeds it, so a stale binary after editing openapi.yaml fails here). */
    int same = r.body_len == flen && memcmp(r.body, file, flen) == 0;
    td_response_free(&r);
    if (!same)
        free(file);
    assert_true(same);
    assert_int_equal(td_daemon_stop(&d), 0);

    /* Every route the daemon serves is documented with its method. */
    int missing = 0;
    missing += !openapi_has(file, "/healthz", "get");
    missing += !openapi_has(file, "/metrics", "get");
    missing += !openapi_has(file, "/openapi.yaml", "get");
    for (size_t i = 0; api_endpoints[i]; i++) {
        char m[8];
        snprintf(m, sizeof m, "%s", api_endpoints[i]->method);
        for (char *c = m; *c; c++)
            *c = (char)(*c - 'A' + 'a');
        if (!openapi_has(file, api_endpoints[i]->path, m)) {
            fprintf(stderr, "openapi.yaml lacks %s %s\n", api_endpoints[i]->method, api_endpoints[i]->path);
            missing++;
        }
    }
    /* The shared error components other sections $ref. */
    const char *names[] = { "Problem:", "BadRequest:", "Unauthorized:", "NotFound:",
                            "MethodNotAllowed:", "PayloadTooLarge:", "UnsupportedMediaType:",
                            "UnprocessableEntity:", "ServiceUnavailable:", "GatewayTimeout:", NULL };
    for (int i = 0; names[i]; i++)
        missing += strstr(file, names[i]) == NULL;
    free(file);
    assert_int_equal(missing, 0);
}

static void test_metrics(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, NULL), 0);
    /* td_daemon_start polled /healthz: count from here on. */
    const char *h200 = "gaitd_requests_total{endpoint=\"healthz\",status=\"200\"}";
    const char *hcount = "gaitd_request_duration_seconds_count{endpoint=\"healthz\"}";
    double h0 = td_metric(&d, h200), c0 = td_metric(&d, hcount);
    assert_true(h0 >= 1);
    assert_true(td_metric(&d, "gaitd_requests_total{endpoint=\"other\",status=\"404\"}") == -1);
    expect_status(&d, "GET", "/healthz", NULL, NULL, 200);
    expect_status(&d, "GET", "/healthz", NULL, NULL, 200);
    expect_status(&d, "GET", "/nowhere", NULL, NULL, 404);
    td_response_t r;
    assert_int_equal(td_get(&d, "/metrics", &r), 0);
    assert_int_equal(r.status, 200);
    assert_true(strncmp(td_header(&r, "Content-Type"), "text/plain", 10) == 0);
    const char *names[] = { "gaitd_request_duration_seconds_bucket", "gaitd_queue_depth",
                            "gaitd_cache_hits_total", "gaitd_cache_misses_total",
                            "gaitd_cache_evictions_total", "gaitd_cache_errors_total",
                            "# TYPE gaitd_requests_total counter",
                            "# TYPE gaitd_request_duration_seconds histogram", NULL };
    for (int i = 0; names[i]; i++)
        assert_non_null(strstr(r.body, names[i]));
    td_response_free(&r);
    /* Counted exactly: two 200s and one 404 were answered before. */
    assert_true(td_metric(&d, h200) == h0 + 2);
    assert_true(td_metric(&d, "gaitd_requests_total{endpoint=\"other\",status=\"404\"}") == 1);
    assert_true(td_metric(&d, hcount) == c0 + 2);
    assert_true(td_metric(&d, "gaitd_queue_depth") == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static int run_gaitd(const char *args, char *out, size_t outlen, const char *env)
{
    const char *bin = getenv("GAITD_BIN") ? getenv("GAITD_BIN") : "bin/gaitd";
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s %s %s 2>&1", env ? env : "", bin, args);
    FILE *p = popen(cmd, "r");
    if (!p)
        return -1;
    size_t n = fread(out, 1, outlen - 1, p);
    out[n] = '\0';
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void test_help_and_flags(void **state)
{
    (void)state;
    static char out[16384];
    assert_int_equal(run_gaitd("--help", out, sizeof out, NULL), 0);
    const char *flags[][2] = { { "--host", "GAITD_HOST" }, { "--port", "GAITD_PORT" },
                               { "--http-threads", "GAITD_HTTP_THREADS" }, { "--workers", "GAITD_WORKERS" },
                               { "--queue", "GAITD_QUEUE" }, { "--cache", "GAITD_CACHE" },
                               { "--cache-max-mb", "GAITD_CACHE_MAX_MB" }, { "--max-body", "GAITD_MAX_BODY" },
                               { "--deadline-ms", "GAITD_DEADLINE_MS" }, { "--cors-origins", "GAITD_CORS_ORIGINS" },
                               { "--api-key", "GAITD_API_KEY" } };
    for (size_t i = 0; i < sizeof flags / sizeof flags[0]; i++) {
        assert_non_null(strstr(out, flags[i][0]));
        assert_non_null(strstr(out, flags[i][1]));
    }
    assert_non_null(strstr(out, "127.0.0.1"));
    assert_non_null(strstr(out, "8080"));
    /* Bad flags and values exit 2 with a message, never start. */
    assert_int_equal(run_gaitd("--no-such-flag", out, sizeof out, NULL), 2);
    assert_int_equal(run_gaitd("--workers 0", out, sizeof out, NULL), 2);
    assert_int_equal(run_gaitd("--port banana", out, sizeof out, NULL), 2);
    assert_int_equal(run_gaitd("--help", out, sizeof out, "GAITD_WORKERS=zero"), 2);

    /* The flag wins over the environment variable. */
    td_daemon_t d;
    const api_endpoint_t *post = first_endpoint("POST");
    static const char *const env[] = { "GAITD_MAX_BODY=100", NULL };
    static const char *const args[] = { "--max-body", "100000", NULL };
    char body[400];
    memset(body, ' ', sizeof body - 1);
    body[0] = '{';
    body[sizeof body - 2] = '}';
    body[sizeof body - 1] = '\0';
    if (post) {
        assert_int_equal(td_daemon_start_argv(&d, NULL, env), 0);
        td_response_t r;
        assert_int_equal(td_post_json(&d, post->path, body, &r), 0);
        assert_int_equal(r.status, 413);
        td_response_free(&r);
        assert_int_equal(td_daemon_stop(&d), 0);
        assert_int_equal(td_daemon_start_argv(&d, args, env), 0);
        assert_int_equal(td_post_json(&d, post->path, body, &r), 0);
        assert_int_not_equal(r.status, 413);
        td_response_free(&r);
        assert_int_equal(td_daemon_stop(&d), 0);
    }
}

/* Hostile input: nothing crashes, hangs, or leaks (the sanitizer build's
 * exit status checks the last). */
static void test_hostile_input(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, NULL), 0);
    td_response_t r;
    for (size_t i = 0; api_endpoints[i]; i++) {
        const api_endpoint_t *ep = api_endpoints[i];
        if (strcmp(ep->method, "POST") != 0)
            continue;
        /* Deep nesting: jansson stops at its depth limit (400). */
        size_t depth = 100000;
        char *deep = malloc(2 * depth + 1);
        assert_non_null(deep);
        memset(deep, '[', depth);
        memset(deep + depth, ']', depth);
        deep[2 * depth] = '\0';
        assert_int_equal(td_post_json(&d, ep->path, deep, &r), 0);
        json_decref(td_assert_problem(&r, 400, NULL));
        td_response_free(&r);
        free(deep);
        /* Bytes that are not UTF-8, an embedded NUL, and binary noise. */
        const char bad_utf8[] = "{\"model\": \"\xff\xfe\"}";
        assert_int_equal(td_post_json(&d, ep->path, bad_utf8, &r), 0);
        json_decref(td_assert_problem(&r, 400, NULL));
        td_response_free(&r);
        static const char *const h[] = { "Content-Type: application/json", NULL };
        const char nul[] = "{\"a\":\"x\0y\"}";
        assert_int_equal(td_request_ex(&d, "POST", ep->path, h, nul, sizeof nul - 1, 0, &r), 0);
        json_decref(td_assert_problem(&r, 400, NULL));
        td_response_free(&r);
        unsigned char noise[4096];
        unsigned s = 12345;
        for (size_t k = 0; k < sizeof noise; k++) {
            s = s * 1103515245u + 12345u;
            noise[k] = (unsigned char)(s >> 16);
        }
        assert_int_equal(td_request_ex(&d, "POST", ep->path, h, (const char *)noise, sizeof noise, 0, &r), 0);
        json_decref(td_assert_problem(&r, 400, NULL));
        td_response_free(&r);
        /* Wrong types everywhere: 422, never 500 or a crash. */
        const char *shapes[] = { "{\"model\": 1}", "{\"model\": {\"preset\": 7}}",
                                 "{\"model\": {\"preset\": \"nope\"}}", "{\"model\": null}",
                                 "{\"model\": {\"type\": \"purcell\", \"links\": [1e308, -1, \"x\"]}}",
                                 "{}", "null", "\"str\"", "123", NULL };
        for (int k = 0; shapes[k]; k++) {
            assert_int_equal(td_post_json(&d, ep->path, shapes[k], &r), 0);
            if (r.status != 400 && r.status != 422)
                fprintf(stderr, "%s %s -> %ld %s\n", ep->path, shapes[k], r.status, r.body);
            assert_true(r.status == 400 || r.status == 422);
            json_decref(td_assert_problem(&r, r.status, NULL));
            td_response_free(&r);
        }
    }
    expect_status(&d, "GET", "/healthz", NULL, NULL, 200);
    assert_int_equal(td_daemon_stop(&d), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_healthz),
        cmocka_unit_test(test_not_found_and_method),
        cmocka_unit_test(test_body_errors),
        cmocka_unit_test(test_api_key),
        cmocka_unit_test(test_cors),
        cmocka_unit_test(test_header_trailing_whitespace),
        cmocka_unit_test(test_cors_vary),
        cmocka_unit_test(test_openapi),
        cmocka_unit_test(test_metrics),
        cmocka_unit_test(test_help_and_flags),
        cmocka_unit_test(test_hostile_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
