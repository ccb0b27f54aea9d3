/* test_cache_key: the cache key (and ETag) server/cache_key.c streams into
 * SHA-256 equals the digest of jansson's own json_dumps(JSON_SORT_KEYS |
 * JSON_COMPACT | JSON_REAL_PRECISION(17) | JSON_ENCODE_ANY) text, which is
 * what keys were always made of (keys must not change with the code that
 * computes them).  The reference is computed here independently: jansson's
 * dump, then SHA-256 of "path\nversion\n" + dump.  Reals are drawn from every
 * binade the fast formatter handles and past its edges (subnormals, 1e-24,
 * 1e17, huge), from decimal literals (0.1, 1e-12, 2.5 ...), and from random
 * bit patterns; strings with escapes and UTF-8, integers at their limits,
 * nesting and member order cover the rest of the dump. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "cache_key.h"
#include "sha256.h"

static const api_endpoint_t test_ep = { .method = "POST", .path = "/v1/displacement",
                                        .name = "displacement", .version = "displacement-2" };

static void reference_key(const json_t *j, char key[65])
{
    char *dump = json_dumps(j, JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17) | JSON_ENCODE_ANY);
    assert_non_null(dump);
    size_t n = strlen(test_ep.path) + strlen(test_ep.version) + strlen(dump) + 3;
    char *text = malloc(n);
    assert_non_null(text);
    int len = snprintf(text, n, "%s\n%s\n%s", test_ep.path, test_ep.version, dump);
    srv_sha256_hex(text, (size_t)len, key);
    free(text);
    free(dump);
}

static void check_same(json_t *j)
{
    char got[65], want[65];
    srv_cache_key(&test_ep, j, got);
    reference_key(j, want);
    if (strcmp(got, want) != 0) {
        char *dump = json_dumps(j, JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17) | JSON_ENCODE_ANY);
        print_error("key differs from jansson's for %s\n", dump ? dump : "?");
        free(dump);
    }
    assert_string_equal(got, want);
}

static void check_real(double v)
{
    json_t *j = json_pack("{s:f,s:[f]}", "x", v, "list", -v);
    assert_non_null(j);
    check_same(j);
    json_decref(j);
}

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static uint64_t rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return rng_state;
}

static void test_reals_literals(void **state)
{
    (void)state;
    const double lits[] = { 0.0, -0.0, 1.0, 2.0, 0.1, 0.2, 0.3, 1e-12, 1e-13, 1e-15, 1e-24, 1e-25,
                            9.9999999999999998e-13, 2.5, 0.5, 0.25, 1.5, 3.141592653589793,
                            6.283185307179586, 1e16, 1e17, 9.999999999999999e16, 99999999999999984.0,
                            123456789.125, 1e-5, 1e-4, 0.0001, 0.00011, 1e-7, 5e-324, 2.2250738585072014e-308,
                            1.7976931348623157e308, 1e300, 1e22, 4503599627370496.0, 9007199254740992.0,
                            9007199254740993.0, 0.30000000000000004, 100.0, 1234.5678, 1e-20, 3e-22,
                            9999999999999998.0, 1e15 + 1, -123456789012345.0, -7.0, 1e16 - 2 };
    for (size_t i = 0; i < sizeof lits / sizeof lits[0]; i++)
        check_real(lits[i]);
    /* n / 10^d for small n and d: the numbers people type */
    for (int n = 1; n < 2000; n += 7)
        for (int d = 0; d < 30; d++)
            check_real((double)n / pow(10.0, d));
}

static void test_reals_every_binade(void **state)
{
    (void)state;
    /* Random mantissas in every binary exponent from 2^-90 (below the fast
     * path's 1e-24) to 2^62 (above its 1e17), plus the powers of two. */
    for (int e = -90; e <= 62; e++) {
        check_real(ldexp(1.0, e));
        for (int i = 0; i < 200; i++) {
            double m = 1.0 + (double)(rnd() >> 12) / 4503599627370496.0;
            check_real(ldexp(m, e));
        }
    }
}

static void test_reals_random_bits(void **state)
{
    (void)state;
    int checked = 0;
    while (checked < 20000) {
        uint64_t b = rnd();
        double v;
        memcpy(&v, &b, sizeof v);
        if (!isfinite(v))
            continue;
        check_real(v);
        checked++;
    }
}

static void test_structure(void **state)
{
    (void)state;
    json_error_t e;
    const char *docs[] = {
        "{}", "[]", "{\"b\":1,\"a\":2,\"ab\":3,\"B\":4,\"\":5}", "[1,-1,0,9223372036854775807,-9223372036854775808]",
        "{\"s\":\"quote \\\" backslash \\\\ slash / tab \\t nl \\n ctl \\u0001 del \\u007f\"}",
        "{\"u\":\"caf\\u00e9 \\u2713 \\ud83d\\ude00\"}", "{\"t\":true,\"f\":false,\"n\":null}",
        "{\"model\":{\"preset\":\"purcell\",\"links\":[1.0,1.0,1.0]},\"gait\":{\"type\":\"circle\","
        "\"amplitude\":1.0,\"center\":[0.0,0.0]},\"tolerance\":{\"rtol\":1e-11,\"atol\":1e-12}}",
        "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]",
        "\"top-level string\"", "3", "2.5", "null",
    };
    for (size_t i = 0; i < sizeof docs / sizeof docs[0]; i++) {
        json_t *j = json_loads(docs[i], JSON_DECODE_ANY, &e);
        if (!j)
            fail_msg("test document %zu does not parse: %s", i, e.text);
        check_same(j);
        json_decref(j);
    }
    /* An object with more members than the fast path sorts on its stack. */
    json_t *big = json_object();
    for (int i = 0; i < 100; i++) {
        char k[16];
        snprintf(k, sizeof k, "k%03d", (i * 37) % 100);
        json_object_set_new(big, k, json_real(i / 7.0));
    }
    check_same(big);
    json_decref(big);
    /* NULL canonical: no key */
    char key[65] = "x";
    srv_cache_key(&test_ep, NULL, key);
    assert_string_equal(key, "");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reals_literals),
        cmocka_unit_test(test_reals_every_binade),
        cmocka_unit_test(test_reals_random_bits),
        cmocka_unit_test(test_structure),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
