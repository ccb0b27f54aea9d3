/* test_server_hit: the cache-hit path of a compute endpoint over HTTP.
 * A repeated body is answered from the request memo (server/request_memo.h)
 * and must be indistinguishable from a parsed hit: same body, same ETag,
 * X-Cache: HIT, hits and misses counted once each; a body that differs in
 * any byte is parsed (equivalent JSON gets the same key, broken JSON or a
 * body with a NUL byte after a memoised prefix is refused, never answered
 * with the prefix's answer). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_memo_hit_same_answer),
        cmocka_unit_test(test_memo_never_answers_another_body),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
