/* test_server_hit: the cache-hit path of a compute endpoint over HTTP.
 * A repeated body is answered from the request memo (server/request_memo.h)
 * and must be indistinguishable from a parsed hit: same body, same ETag,
 * X-Cache: HIT, hits and misses counted once each; a body that differs in
 * any byte is parsed (equivalent JSON gets the same key, broken JSON or a
 * body with a NUL byte after a memoised prefix is refused, never answered
 * with the prefix's answer).
 *
 * Content-Encoding: gzip (server/gzip.h): an answer of at least 2048 bytes
 * sent to a client that accepts gzip is the gzip member of exactly the
 * plain answer's bytes (inflated here with zlib and compared byte for byte),
 * with an ETag of its own; both forms say Vary: Accept-Encoding; a smaller
 * answer is never compressed and says no Vary; without Accept-Encoding (or
 * with gzip;q=0) the answer is identity; the gzip form of a cached answer is
 * made once (gaitd_gzip_compressions_total) whether its first request was a
 * miss or a hit; If-None-Match gives 304 for each form's own ETag. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <zlib.h>

#include "daemon.h"

static const char body_a[] = "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":1}}";
static const char body_a_spaced[] =
    "{ \"gait\": {\"amplitude\": 1.0, \"type\": \"circle\"}, \"model\": {\"preset\": \"purcell\"} }";
static const char *const json_ct[] = { "Content-Type: application/json", NULL };

static void post(const td_daemon_t *d, const char *body, size_t len, td_response_t *r)
{
    assert_int_equal(td_request_ex(d, "POST", "/v1/displacement", json_ct, body, len, 60, r), 0);
}

static void test_memo_hit_same_answer(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache :memory:"), 0);
    td_response_t r1, r2, r3;
    post(&d, body_a, strlen(body_a), &r1);
    assert_int_equal(r1.status, 200);
    assert_string_equal(td_header(&r1, "X-Cache"), "MISS");
    post(&d, body_a, strlen(body_a), &r2);
    assert_int_equal(r2.status, 200);
    assert_string_equal(td_header(&r2, "X-Cache"), "HIT");
    assert_string_equal(td_header(&r2, "ETag"), td_header(&r1, "ETag"));
    assert_int_equal(r2.body_len, r1.body_len);
    assert_memory_equal(r2.body, r1.body, r1.body_len);
    /* Equivalent JSON, other bytes: parsed, same key. */
    post(&d, body_a_spaced, strlen(body_a_spaced), &r3);
    assert_int_equal(r3.status, 200);
    assert_string_equal(td_header(&r3, "X-Cache"), "HIT");
    assert_string_equal(td_header(&r3, "ETag"), td_header(&r1, "ETag"));
    assert_memory_equal(r3.body, r1.body, r1.body_len);
    /* One miss (the first), two hits, one store. */
    assert_true(td_metric(&d, "gaitd_cache_misses_total") == 1);
    assert_true(td_metric(&d, "gaitd_cache_hits_total") == 2);
    assert_true(td_metric(&d, "gaitd_cache_stores_total") == 1);
    td_response_free(&r1);
    td_response_free(&r2);
    td_response_free(&r3);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void test_memo_never_answers_another_body(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache :memory:"), 0);
    td_response_t r;
    post(&d, body_a, strlen(body_a), &r);
    assert_int_equal(r.status, 200);
    td_response_free(&r);
    post(&d, body_a, strlen(body_a), &r);
    assert_string_equal(td_header(&r, "X-Cache"), "HIT");
    td_response_free(&r);
    /* The memoised body followed by junk: not JSON. */
    char junk[sizeof body_a + 8];
    snprintf(junk, sizeof junk, "%sx", body_a);
    post(&d, junk, strlen(junk), &r);
    json_decref(td_assert_problem(&r, 400, NULL));
    td_response_free(&r);
    /* The memoised body, a NUL byte, more bytes: refused, not the prefix's answer. */
    char nul[sizeof body_a + 8];
    memcpy(nul, body_a, strlen(body_a));
    nul[strlen(body_a)] = '\0';
    memcpy(nul + strlen(body_a) + 1, "{}", 2);
    post(&d, nul, strlen(body_a) + 3, &r);
    json_decref(td_assert_problem(&r, 400, NULL));
    td_response_free(&r);
    /* An invalid request is refused every time (only valid bodies are kept). */
    const char *bad = "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":-1}}";
    for (int i = 0; i < 2; i++) {
        post(&d, bad, strlen(bad), &r);
        json_decref(td_assert_problem(&r, 422, NULL));
        td_response_free(&r);
    }
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* A height-function answer of some 100 kB (41 x 41 grid, 3 components). */
static const char height_body[] =
    "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"middle\","
    "\"grid\":{\"phi1\":{\"from\":-2.5,\"to\":2.5,\"count\":41},"
    "\"phi2\":{\"from\":-2.5,\"to\":2.5,\"count\":41}},"
    "\"components\":[\"x\",\"y\",\"theta\"],\"zero_level\":false}";
static const char *const gzip_ct[] = { "Content-Type: application/json", "Accept-Encoding: gzip", NULL };

static void post_h(const td_daemon_t *d, const char *path, const char *body, const char *const *h,
                   td_response_t *r)
{
    assert_int_equal(td_request_ex(d, "POST", path, h, body, strlen(body), 60, r), 0);
    assert_int_equal(r->status, 200);
}

/* The gzip member r carries, inflated, equals plain byte for byte. */
static void assert_gzip_of(const td_response_t *r, const td_response_t *plain)
{
    assert_non_null(td_header(r, "Content-Encoding"));
    assert_string_equal(td_header(r, "Content-Encoding"), "gzip");
    assert_true(r->body_len < plain->body_len);
    unsigned char *out = malloc(plain->body_len + 16);
    assert_non_null(out);
    z_stream z;
    memset(&z, 0, sizeof z);
    assert_int_equal(inflateInit2(&z, 15 + 16), Z_OK); /* gzip framing only */
    z.next_in = (unsigned char *)r->body;
    z.avail_in = (uInt)r->body_len;
    z.next_out = out;
    z.avail_out = (uInt)(plain->body_len + 16);
    assert_int_equal(inflate(&z, Z_FINISH), Z_STREAM_END);
    assert_int_equal(z.avail_in, 0);     /* nothing after the member */
    size_t n = plain->body_len + 16 - z.avail_out;
    inflateEnd(&z);
    assert_int_equal(n, plain->body_len);
    assert_memory_equal(out, plain->body, n);
    free(out);
}

static void assert_vary_encoding(const td_response_t *r)
{
    const char *v = td_header(r, "Vary");
    assert_non_null(v);
    assert_non_null(strstr(v, "Accept-Encoding"));
}

static void gzip_etag_of(const char *etag, char *out, size_t n)
{
    size_t l = strlen(etag);
    assert_true(l > 2 && etag[l - 1] == '"');
    snprintf(out, n, "%.*s-gz\"", (int)(l - 1), etag);
}

static void test_gzip_large_answer(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache :memory:"), 0);
    /* First request accepts gzip: computed (a miss), then compressed. */
    td_response_t g1, p, g2, q0;
    post_h(&d, "/v1/height-functions", height_body, gzip_ct, &g1);
    assert_string_equal(td_header(&g1, "X-Cache"), "MISS");
    post_h(&d, "/v1/height-functions", height_body, json_ct, &p);
    assert_string_equal(td_header(&p, "X-Cache"), "HIT");
    assert_null(td_header(&p, "Content-Encoding"));
    assert_true(p.body_len >= 2048);
    assert_vary_encoding(&p);
    assert_vary_encoding(&g1);
    assert_gzip_of(&g1, &p);
    /* Its own ETag: the plain one with -gz. */
    char want[96];
    gzip_etag_of(td_header(&p, "ETag"), want, sizeof want);
    assert_string_equal(td_header(&g1, "ETag"), want);
    assert_string_not_equal(td_header(&g1, "ETag"), td_header(&p, "ETag"));
    /* A gzip hit: the stored gzip form, not compressed again. */
    post_h(&d, "/v1/height-functions", height_body, gzip_ct, &g2);
    assert_string_equal(td_header(&g2, "X-Cache"), "HIT");
    assert_int_equal(g2.body_len, g1.body_len);
    assert_memory_equal(g2.body, g1.body, g1.body_len);
    assert_true(td_metric(&d, "gaitd_gzip_compressions_total") == 1);
    /* gzip refused by its q-value: identity. */
    const char *const q0_h[] = { "Content-Type: application/json", "Accept-Encoding: gzip;q=0, br", NULL };
    post_h(&d, "/v1/height-functions", height_body, q0_h, &q0);
    assert_null(td_header(&q0, "Content-Encoding"));
    assert_int_equal(q0.body_len, p.body_len);
    assert_memory_equal(q0.body, p.body, p.body_len);
    td_response_free(&g1);
    td_response_free(&p);
    td_response_free(&g2);
    td_response_free(&q0);
    /* A hit whose gzip form does not exist yet is compressed once too. */
    const char *other = "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"middle\","
                        "\"grid\":{\"phi1\":{\"from\":-2,\"to\":2,\"count\":31},"
                        "\"phi2\":{\"from\":-2,\"to\":2,\"count\":31}},\"components\":[\"x\"]}";
    td_response_t a, b, c2;
    post_h(&d, "/v1/height-functions", other, json_ct, &a);
    assert_null(td_header(&a, "Content-Encoding"));
    post_h(&d, "/v1/height-functions", other, gzip_ct, &b);
    post_h(&d, "/v1/height-functions", other, gzip_ct, &c2);
    assert_string_equal(td_header(&b, "X-Cache"), "HIT");
    assert_gzip_of(&b, &a);
    assert_gzip_of(&c2, &a);
    assert_true(td_metric(&d, "gaitd_gzip_compressions_total") == 2);
    td_response_free(&a);
    td_response_free(&b);
    td_response_free(&c2);
    assert_int_equal(td_daemon_stop(&d), 0);
}

static void test_gzip_small_answer_identity(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache :memory:"), 0);
    td_response_t r;
    for (int i = 0; i < 2; i++) { /* the miss, then the hit */
        post_h(&d, "/v1/displacement", body_a, gzip_ct, &r);
        assert_true(r.body_len < 2048);
        assert_null(td_header(&r, "Content-Encoding"));
        assert_null(td_header(&r, "Vary"));
        json_t *j = td_json(&r);
        assert_non_null(j);
        json_decref(j);
        td_response_free(&r);
    }
    assert_true(td_metric(&d, "gaitd_gzip_compressions_total") == 0);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* GET /v1/models (memoised, some 4 kB): 304 for each form's own ETag. */
static void test_gzip_conditional_get(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--cache :memory:"), 0);
    const char *const ae[] = { "Accept-Encoding: gzip", NULL };
    td_response_t p, g, r;
    assert_int_equal(td_request(&d, "GET", "/v1/models", NULL, NULL, &p), 0);
    assert_int_equal(p.status, 200);
    assert_true(p.body_len >= 2048);
    assert_null(td_header(&p, "Content-Encoding"));
    assert_vary_encoding(&p);
    assert_int_equal(td_request(&d, "GET", "/v1/models", ae, NULL, &g), 0);
    assert_int_equal(g.status, 200);
    assert_vary_encoding(&g);
    assert_gzip_of(&g, &p);
    assert_string_not_equal(td_header(&g, "ETag"), td_header(&p, "ETag"));
    char inm[160];
    /* the gzip ETag, gzip accepted: 304 */
    snprintf(inm, sizeof inm, "If-None-Match: %s", td_header(&g, "ETag"));
    const char *const gz_inm[] = { "Accept-Encoding: gzip", inm, NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/models", gz_inm, NULL, &r), 0);
    assert_int_equal(r.status, 304);
    assert_string_equal(td_header(&r, "ETag"), td_header(&g, "ETag"));
    assert_vary_encoding(&r);
    td_response_free(&r);
    /* the gzip ETag without Accept-Encoding: the identity form, 200 */
    const char *const gz_inm_plain[] = { inm, NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/models", gz_inm_plain, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    assert_null(td_header(&r, "Content-Encoding"));
    td_response_free(&r);
    /* the plain ETag without Accept-Encoding: 304 */
    char inm2[160];
    snprintf(inm2, sizeof inm2, "If-None-Match: %s", td_header(&p, "ETag"));
    const char *const plain_inm[] = { inm2, NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/models", plain_inm, NULL, &r), 0);
    assert_int_equal(r.status, 304);
    assert_string_equal(td_header(&r, "ETag"), td_header(&p, "ETag"));
    td_response_free(&r);
    /* the plain ETag with gzip accepted: the gzip form is another representation, 200 */
    const char *const plain_inm_gz[] = { "Accept-Encoding: gzip", inm2, NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/models", plain_inm_gz, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    assert_gzip_of(&r, &p);
    td_response_free(&r);
    td_response_free(&p);
    td_response_free(&g);
    assert_true(td_metric(&d, "gaitd_gzip_compressions_total") == 1);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* A file cache keeps the gzip form across a restart: no recompression. */
static void test_gzip_form_in_file_cache(void **state)
{
    (void)state;
    char dir[] = "/tmp/gaitd-test-gzip-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char flags[128];
    snprintf(flags, sizeof flags, "--cache %s/cache.sqlite", dir);
    td_daemon_t d;
    td_response_t g1, g2, p;
    assert_int_equal(td_daemon_start(&d, flags), 0);
    post_h(&d, "/v1/height-functions", height_body, gzip_ct, &g1);
    assert_int_equal(td_daemon_stop(&d), 0);
    assert_int_equal(td_daemon_start(&d, flags), 0);
    post_h(&d, "/v1/height-functions", height_body, gzip_ct, &g2);
    assert_string_equal(td_header(&g2, "X-Cache"), "HIT");
    assert_true(td_metric(&d, "gaitd_gzip_compressions_total") == 0);
    assert_int_equal(g2.body_len, g1.body_len);
    assert_memory_equal(g2.body, g1.body, g1.body_len);
    post_h(&d, "/v1/height-functions", height_body, json_ct, &p);
    assert_gzip_of(&g2, &p);
    assert_int_equal(td_daemon_stop(&d), 0);
    td_response_free(&g1);
    td_response_free(&g2);
    td_response_free(&p);
    char cmd[200];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    assert_int_equal(system(cmd), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_memo_hit_same_answer),
        cmocka_unit_test(test_memo_never_answers_another_body),
        cmocka_unit_test(test_gzip_large_answer),
        cmocka_unit_test(test_gzip_small_answer_identity),
        cmocka_unit_test(test_gzip_conditional_get),
        cmocka_unit_test(test_gzip_form_in_file_cache),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
