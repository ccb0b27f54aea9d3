/* test_server_units: the server's pure parts without a daemon: SHA-256
 * against the FIPS 180-4 / NIST example digests, the in-memory LRU's
 * eviction order and byte cap, api_error_* (first failure wins, core
 * statuses mapped to HTTP as api/api.h specifies, field paths joined), and
 * configuration precedence (flag over environment over default). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "cache.h"
#include "config.h"
#include "memlru.h"
#include "sha256.h"

static void sha256_vectors(void)
{
    char hex[65];
    /* FIPS 180-4 examples (NIST CSRC "SHA256.pdf") and the empty message. */
    srv_sha256_hex("abc", 3, hex);
    assert_string_equal(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    srv_sha256_hex("", 0, hex);
    assert_string_equal(hex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    const char *m448 = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    srv_sha256_hex(m448, strlen(m448), hex);
    assert_string_equal(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    /* One million 'a', fed in uneven pieces to exercise the block buffer. */
    srv_sha256_t s;
    srv_sha256_init(&s);
    char chunk[997];
    memset(chunk, 'a', sizeof chunk);
    size_t left = 1000000;
    while (left) {
        size_t n = left < sizeof chunk ? left : sizeof chunk;
        srv_sha256_update(&s, chunk, n);
        left -= n;
    }
    unsigned char d[32];
    srv_sha256_final(&s, d);
    static const char expect[] = "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0";
    for (int i = 0; i < 32; i++) {
        char b[3];
        snprintf(b, sizeof b, "%02x", d[i]);
        assert_memory_equal(b, expect + 2 * i, 2);
    }
}

/* Both ways of hashing a block: the processor's SHA instructions where it
 * has them, and the portable rounds. */
static void test_sha256_vectors(void **state)
{
    (void)state;
    srv_sha256_portable_only = 0;
    sha256_vectors();
    srv_sha256_portable_only = 1;
    sha256_vectors();
    srv_sha256_portable_only = 0;
}

static void test_memlru(void **state)
{
    (void)state;
    /* Each entry costs its key, value and bookkeeping; a cap of 3 entries'
     * worth keeps the 3 most recently used. */
    srv_memlru_t *probe = srv_memlru_new(1 << 20);
    srv_memlru_put(probe, "k0", "0123456789", 10);
    size_t one = srv_memlru_bytes(probe);
    srv_memlru_free(probe);
    assert_true(one > 10);

    srv_memlru_t *m = srv_memlru_new(3 * one + one / 2);
    assert_non_null(m);
    srv_memlru_put(m, "k1", "1111111111", 10);
    srv_memlru_put(m, "k2", "2222222222", 10);
    srv_memlru_put(m, "k3", "3333333333", 10);
    void *v;
    size_t n;
    assert_int_equal(srv_memlru_get(m, "k1", &v, &n), 1); /* k1 now most recent */
    assert_int_equal(n, 10);
    assert_memory_equal(v, "1111111111", 10);
    assert_int_equal(((char *)v)[10], '\0');
    free(v);
    srv_memlru_put(m, "k4", "4444444444", 10); /* evicts k2, the least recent */
    assert_int_equal(srv_memlru_count(m), 3);
    assert_int_equal(srv_memlru_get(m, "k2", &v, &n), 0);
    assert_int_equal(srv_memlru_get(m, "k1", &v, &n), 1);
    free(v);
    assert_int_equal(srv_memlru_get(m, "k3", &v, &n), 1);
    free(v);
    /* Replacing a key keeps one entry; a value over the cap is not stored. */
    srv_memlru_put(m, "k3", "xx", 2);
    assert_int_equal(srv_memlru_get(m, "k3", &v, &n), 1);
    assert_int_equal(n, 2);
    free(v);
    char *huge = calloc(1, 4 * one);
    srv_memlru_put(m, "huge", huge, 4 * one);
    assert_int_equal(srv_memlru_get(m, "huge", &v, &n), 0);
    free(huge);
    assert_true(srv_memlru_bytes(m) <= 3 * one + one / 2);
    /* Many keys: the table grows and every survivor is still found. */
    for (int i = 0; i < 5000; i++) {
        char k[16];
        snprintf(k, sizeof k, "n%d", i);
        srv_memlru_put(m, k, k, strlen(k));
    }
    assert_true(srv_memlru_bytes(m) <= 3 * one + one / 2);
    assert_int_equal(srv_memlru_get(m, "n4999", &v, &n), 1);
    assert_memory_equal(v, "n4999", 5);
    free(v);
    srv_memlru_free(m);
    /* A zero cap stores nothing. */
    srv_memlru_t *z = srv_memlru_new(0);
    srv_memlru_put(z, "a", "b", 1);
    assert_int_equal(srv_memlru_get(z, "a", &v, &n), 0);
    srv_memlru_free(z);
}

/* Views (srv_memlru_get_view): the stored bytes themselves, which stay
 * valid after the map replaced the value, evicted it and was freed (ASan
 * would report a read after free or a leak); the known stamp gives 2 and no
 * view. */
static void test_memlru_views(void **state)
{
    (void)state;
    srv_memlru_t *m = srv_memlru_new(1 << 10);
    uint64_t st1 = srv_memlru_put(m, "k", "first", 5);
    const char *data = NULL;
    size_t len = 0;
    uint64_t stamp = 0;
    srv_memlru_view_t *v1 = NULL, *v2 = NULL, *none = NULL;
    assert_int_equal(srv_memlru_get_view(m, "k", 0, &data, &len, &stamp, &v1), 1);
    assert_non_null(v1);
    assert_int_equal(len, 5);
    assert_string_equal(data, "first"); /* NUL-terminated past len */
    assert_true(stamp == st1);
    const char *first = data;
    assert_int_equal(srv_memlru_get_view(m, "k", st1, &data, &len, &stamp, &none), 2);
    assert_null(none);
    uint64_t st2 = srv_memlru_put(m, "k", "second!", 7); /* replaces the value */
    assert_true(st2 != st1);
    assert_int_equal(srv_memlru_get_view(m, "k", st1, &data, &len, &stamp, &v2), 1);
    assert_int_equal(len, 7);
    assert_string_equal(data, "second!");
    assert_true(stamp == st2);
    /* Fill the map: "k" is evicted; then free the map itself. */
    for (int i = 0; i < 100; i++) {
        char k[16];
        snprintf(k, sizeof k, "f%d", i);
        srv_memlru_put(m, k, "0123456789012345678901234567890123456789", 40);
    }
    assert_int_equal(srv_memlru_get_view(m, "k", 0, &data, &len, &stamp, &none), 0);
    srv_memlru_free(m);
    assert_string_equal(first, "first");
    srv_memlru_view_release(v1);
    srv_memlru_view_release(v2);
    srv_memlru_view_release(NULL);
}

/* Stamps (srv_memlru_get_stamped): a caller holding the value under its
 * stamp gets 2 and no copy while the map holds that very value (at the head
 * without the lock, elsewhere with it, moving it to the head either way);
 * a replaced value has a new stamp (a copy again), an evicted one is a miss. */
static void test_memlru_stamps(void **state)
{
    (void)state;
    srv_memlru_t *probe = srv_memlru_new(1 << 20);
    srv_memlru_put(probe, "k0", "0123456789", 10);
    size_t one = srv_memlru_bytes(probe);
    srv_memlru_free(probe);
    srv_memlru_t *m = srv_memlru_new(2 * one + one / 2); /* room for two */
    uint64_t sa = srv_memlru_put(m, "a", "aaaaaaaaaa", 10), s, sb;
    assert_true(sa != 0);
    void *v = NULL;
    size_t n = 0;
    assert_int_equal(srv_memlru_get_stamped(m, "a", 0, &v, &n, &s), 1); /* no stamp known: a copy */
    assert_true(s == sa);
    assert_int_equal(n, 10);
    free(v);
    v = NULL;
    assert_int_equal(srv_memlru_get_stamped(m, "a", sa, &v, &n, &s), 2); /* a is the head */
    assert_null(v);
    sb = srv_memlru_put(m, "b", "bbbbbbbbbb", 10);
    assert_true(sb != 0 && sb != sa);
    assert_int_equal(srv_memlru_get_stamped(m, "a", sa, &v, &n, &s), 2); /* not the head: moved there */
    assert_null(v);
    assert_int_equal(srv_memlru_get_stamped(m, "a", sb, &v, &n, &s), 1); /* another value's stamp */
    assert_true(s == sa);
    free(v);
    /* c evicts the least recent, b (a was moved to the head) */
    assert_true(srv_memlru_put(m, "c", "cccccccccc", 10) != 0);
    assert_int_equal(srv_memlru_get_stamped(m, "b", sb, &v, &n, &s), 0);
    assert_int_equal(srv_memlru_get_stamped(m, "a", sa, &v, &n, &s), 2);
    /* a replaced: a new stamp, and the old one gets a copy of the new value */
    uint64_t sa2 = srv_memlru_put(m, "a", "AAAA", 4);
    assert_true(sa2 != 0 && sa2 != sa);
    v = NULL;
    assert_int_equal(srv_memlru_get_stamped(m, "a", sa, &v, &n, &s), 1);
    assert_true(s == sa2);
    assert_int_equal(n, 4);
    assert_memory_equal(v, "AAAA", 4);
    free(v);
    /* a value over the cap is not stored: stamp 0 */
    char *huge = calloc(1, 4 * one);
    assert_true(srv_memlru_put(m, "huge", huge, 4 * one) == 0);
    free(huge);
    srv_memlru_free(m);
}

static void test_api_error(void **state)
{
    (void)state;
    api_error_t e;
    api_error_init(&e);
    assert_int_equal(e.status, 0);
    assert_int_equal(api_error_set(&e, API_PROBLEM_INVALID_FIELD, "/model/links/1", "bad %d", 7), 0);
    assert_int_equal(api_error_set(&e, API_PROBLEM_MALFORMED_JSON, "/x", "ignored"), 0);
    assert_int_equal(e.status, 422);
    assert_int_equal(e.type, API_PROBLEM_INVALID_FIELD);
    assert_string_equal(api_problem_slug(e.type), "invalid_field");
    assert_string_equal(e.field, "/model/links/1");
    assert_string_equal(e.detail, "bad 7");
    assert_string_equal(api_problem_title(e.type), "Unprocessable Content");

    /* api/api.h: invalid_argument, did_not_converge, singular -> 422;
     * nomem -> internal 500 (one type for every 500); limit_exceeded -> 422
     * here (the worker, which knows the deadline, turns it into 504);
     * cancelled -> 503. */
    const struct { gd_status_t s; int http; api_problem_t type; } map[] = {
        { GD_EINVAL, 422, API_PROBLEM_INVALID_ARGUMENT },
        { GD_ENOCONV, 422, API_PROBLEM_DID_NOT_CONVERGE },
        { GD_ESINGULAR, 422, API_PROBLEM_SINGULAR },
        { GD_ELIMIT, 422, API_PROBLEM_LIMIT_EXCEEDED },
        { GD_ENOMEM, 500, API_PROBLEM_INTERNAL },
        { GD_ECANCELLED, 503, API_PROBLEM_CANCELLED },
    };
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++) {
        gd_error_t g;
        gd_error_init(&g);
        gd_error_set(&g, map[i].s, "links/1", "reason %zu", i);
        api_error_init(&e);
        api_error_from_core(&e, &g, "/model");
        assert_int_equal(e.status, map[i].http);
        assert_int_equal(e.type, map[i].type);
        assert_string_equal(e.field, "/model/links/1");
        char want[32];
        snprintf(want, sizeof want, "reason %zu", i);
        assert_string_equal(e.detail, want);
    }
    gd_error_t g;
    gd_error_init(&g);
    gd_error_set(&g, GD_EINVAL, "/gait/points/3", "x");
    api_error_init(&e);
    api_error_from_core(&e, &g, "");
    assert_string_equal(e.field, "/gait/points/3");
    gd_error_init(&g);
    gd_error_set(&g, GD_EINVAL, NULL, "x");
    api_error_init(&e);
    api_error_from_core(&e, &g, "/model/");
    assert_string_equal(e.field, "/model");
    api_error_init(&e);
    api_error_from_core(&e, &g, NULL);
    assert_string_equal(e.field, "");
}

/* The problem table (api/problem.c): every type has its own snake_case
 * slug, a title, and an error status whose title it shares with every other
 * type of that status (the reason phrase of RFC 9110). */
static void test_problem_table(void **state)
{
    (void)state;
    for (int t = API_PROBLEM_NONE + 1; t < API_PROBLEM_COUNT; t++) {
        const char *slug = api_problem_slug((api_problem_t)t);
        assert_non_null(slug);
        assert_true(strlen(slug) > 0);
        for (const char *p = slug; *p; p++)
            assert_true((*p >= 'a' && *p <= 'z') || *p == '_');
        int status = api_problem_status((api_problem_t)t);
        assert_true(status >= 400 && status <= 599);
        for (int u = API_PROBLEM_NONE + 1; u < t; u++) {
            assert_string_not_equal(slug, api_problem_slug((api_problem_t)u));
            if (api_problem_status((api_problem_t)u) == status)
                assert_string_equal(api_problem_title((api_problem_t)t),
                                    api_problem_title((api_problem_t)u));
        }
    }
    /* out of the table reads as internal, never a NULL slug */
    assert_string_equal(api_problem_slug(API_PROBLEM_COUNT), "internal");
    assert_int_equal(api_problem_status((api_problem_t)-1), 500);
}

/* api_core_member: core's argument names become the request's members. */
static void test_core_member(void **state)
{
    (void)state;
    static const api_arg_member_t args[] = {{"region", "/frame_options/region"},
                                            {"phi1_0", "/search/phi1_0"}, {NULL, NULL}};
    char buf[API_FIELD_LEN];
    gd_error_t g;
    gd_error_init(&g);
    gd_error_set(&g, GD_EINVAL, "region/phi2", "outside");
    assert_string_equal(api_core_member(buf, &g, args, "/gait"), "/frame_options/region/phi2");
    gd_error_init(&g);
    gd_error_set(&g, GD_EINVAL, "phi1_0", "x");
    assert_string_equal(api_core_member(buf, &g, args, "/gait"), "/search/phi1_0");
    /* a name that only starts like a listed one is not that one */
    gd_error_init(&g);
    gd_error_set(&g, GD_EINVAL, "regions", "x");
    assert_string_equal(api_core_member(buf, &g, args, "/gait"), "/gait");
    gd_error_init(&g);
    gd_error_set(&g, GD_ENOCONV, NULL, "x");
    assert_string_equal(api_core_member(buf, &g, args, "/gait"), "/gait");
    api_error_t e;
    api_error_init(&e);
    gd_error_init(&g);
    gd_error_set(&g, GD_EINVAL, "region/phi1", "outside");
    api_error_from_core_at(&e, &g, args, "/shapes/3");
    assert_int_equal(e.status, 422);
    assert_int_equal(e.type, API_PROBLEM_INVALID_ARGUMENT);
    assert_string_equal(e.field, "/frame_options/region/phi1");
    assert_string_equal(e.detail, "outside");
}

static void test_config(void **state)
{
    (void)state;
    srv_config_t c;
    char err[256];
    char *argv0[] = { "gaitd", NULL };
    unsetenv("GAITD_PORT");
    unsetenv("GAITD_CACHE");
    assert_int_equal(srv_config_load(&c, 1, argv0, err, sizeof err), 0);
    assert_string_equal(c.host, "127.0.0.1");
    assert_int_equal(c.port, 8080);
    assert_string_equal(c.api_key, "");
    assert_string_equal(c.cors_origins, "");

    setenv("GAITD_PORT", "9000", 1);
    setenv("GAITD_CACHE", "off", 1);
    assert_int_equal(srv_config_load(&c, 1, argv0, err, sizeof err), 0);
    assert_int_equal(c.port, 9000);
    assert_string_equal(c.cache, "off");
    char *argv1[] = { "gaitd", "--port", "9100", "--cache=:memory:", NULL };
    assert_int_equal(srv_config_load(&c, 4, argv1, err, sizeof err), 0);
    assert_int_equal(c.port, 9100);
    assert_string_equal(c.cache, ":memory:");
    char *argv2[] = { "gaitd", "--port", "70000", NULL };
    assert_int_equal(srv_config_load(&c, 3, argv2, err, sizeof err), -1);
    assert_non_null(strstr(err, "--port"));
    char *argv3[] = { "gaitd", "--workers", NULL };
    assert_int_equal(srv_config_load(&c, 2, argv3, err, sizeof err), -1);
    char *argv4[] = { "gaitd", "--deadline-ms", "2.5", NULL };
    assert_int_equal(srv_config_load(&c, 3, argv4, err, sizeof err), -1);
    unsetenv("GAITD_PORT");
    unsetenv("GAITD_CACHE");
}

/* The blob store and answer cache without the HTTP layer: with no memory
 * part, a blob put by one call is read back from SQLite; the memory part
 * answers alone when SQLite is off. */
static void test_blob_store(void **state)
{
    (void)state;
    char err[256];
    char *argv[] = { "gaitd", "--cache", ":memory:", "--blob-mem-mb", "0", "--front-mem-mb", "0", NULL };
    srv_config_t c;
    assert_int_equal(srv_config_load(&c, 7, argv, err, sizeof err), 0);
    srv_cache_open(&c);
    assert_string_equal(srv_cache_mode(), "memory");
    assert_string_equal(srv_cache_state(), "ok");
    unsigned char blob[3000];
    for (size_t i = 0; i < sizeof blob; i++)
        blob[i] = (unsigned char)(i * 7);
    void *got = NULL;
    size_t len = 0;
    assert_int_equal(srv_blob_get(srv_blob_store(), "minpert/model=x/grid=33", &got, &len), 0);
    srv_blob_put(srv_blob_store(), "minpert/model=x/grid=33", blob, sizeof blob);
    assert_int_equal(srv_blob_get(srv_blob_store(), "minpert/model=x/grid=33", &got, &len), 1);
    assert_int_equal(len, sizeof blob);
    assert_memory_equal(got, blob, sizeof blob);
    free(got);
    assert_int_equal(srv_blob_get(srv_blob_store(), "minpert/model=y/grid=33", &got, &len), 0);

    char key[65];
    srv_sha256_hex("k", 1, key);
    char *body = NULL;
    assert_int_equal(srv_cache_get(key, &body, &len), 0);
    srv_cache_put(key, "{\"a\":1}", 7);
    assert_int_equal(srv_cache_get(key, &body, &len), 1);
    assert_int_equal(len, 7);
    assert_string_equal(body, "{\"a\":1}");
    free(body);
    srv_cache_close();

    char *argv2[] = { "gaitd", "--cache", "off", "--blob-mem-mb", "1", NULL };
    assert_int_equal(srv_config_load(&c, 5, argv2, err, sizeof err), 0);
    srv_cache_open(&c);
    assert_string_equal(srv_cache_mode(), "off");
    srv_blob_put(srv_blob_store(), "b", "xyz", 3);
    assert_int_equal(srv_blob_get(srv_blob_store(), "b", &got, &len), 1);
    assert_memory_equal(got, "xyz", 3);
    free(got);
    srv_cache_put(key, "{}", 2);
    assert_int_equal(srv_cache_get(key, &body, &len), 0);
    srv_cache_close();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sha256_vectors),
        cmocka_unit_test(test_memlru),
        cmocka_unit_test(test_memlru_stamps),
        cmocka_unit_test(test_memlru_views),
        cmocka_unit_test(test_api_error),
        cmocka_unit_test(test_problem_table),
        cmocka_unit_test(test_core_member),
        cmocka_unit_test(test_config),
        cmocka_unit_test(test_blob_store),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
