/* test_api_fuzz: deterministic, bounded robustness test of every POST
 * endpoint in api_endpoints[] through the real daemon (tests/support/daemon.h).
 *
 * The team rule under test: bad input always gets a clear error
 * (problem+json naming the field) and never a crash, a hang, a NaN in a 200
 * answer, or a poisoned cache entry.  Starting from valid example bodies (the
 * README's and openapi.yaml's, made cheap), every member at every depth is
 * deleted or replaced by a wrong type, an extreme number, a long or deeply
 * nested array, an empty string, or joined by an unknown member; then a fixed
 * number of random multi-mutations (fixed seed) follow, and raw bodies that
 * are not JSON objects at all.  For every answer:
 *   - the daemon still answers /healthz;
 *   - the status is one of 200, 400, 413, 422, 503, 504;
 *   - an error is application/problem+json with type, title, status (equal
 *     to the HTTP status) and detail; a 422 from a mutated object body names
 *     a "field" JSON pointer starting with "/";
 *   - a 200 is JSON with "version", no bare word other than true/false/null
 *     outside strings (no NaN/Infinity tokens), no NUL byte, and every number
 *     finite;
 *   - a 4xx re-sent is still a 4xx with the same status (nothing cached from
 *     a failure; 503/504 allowed, they are timing);
 *   - a cache hit, and any answer built on a stored minimum-perturbation
 *     field, is byte for byte what a second daemon with no cache computes
 *     (no two different requests share a cache entry).
 * test_regressions pins the inputs that broke the rule before (polyline
 * sides too short for double precision, long multi-byte member names, a
 * path with invalid UTF-8).
 * The daemon runs with a small --deadline-ms so slow inputs end as 504, and
 * its exit status at the end (0) carries the sanitizer build's leak and UB
 * reports.  No number here is a physical result: the assertions are the
 * rule's invariants, which hold for every input. */
#define _GNU_SOURCE   /* memmem */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "api.h"
#include "daemon.h"

#define MAX_BODY 4000000L
#define LONG_ARRAY 100001          /* one past the largest array limit (shapes) */
#define DEEP_NEST 1500             /* below jansson's parser depth limit (2048) */
#define RANDOM_ROUNDS 60           /* random multi-mutations per seed body */

static td_daemon_t daemon_;
/* The same binary without any cache: a cache hit of daemon_ (or an answer
 * built on a stored minimum-perturbation field) must be the answer this one
 * computes, else a key misses an input and two requests share an entry. */
static td_daemon_t fresh_;
static unsigned long n_requests, n_ok, n_4xx, n_5xx, n_hits_compared;

/* ---- deterministic PRNG (xorshift64*) ---- */
static uint64_t rng_state = 0x9e3779b97f4a7c15ULL;
static uint64_t rng(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 2685821657736338717ULL;
}
static size_t rng_below(size_t n)
{
    return n ? (size_t)(rng() % n) : 0;
}

/* ---- seed bodies: valid requests of every endpoint, each computed fast ---- */
typedef struct {
    const char *path;
    const char *body;
} seed_t;

static const seed_t seeds[] = {
    {"/v1/connection", "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0,0],[0.5,-0.5]]}"},
    {"/v1/connection",
     "{\"model\":{\"type\":\"perfect_fluid\",\"links\":[0.5,1,0.5],\"aspect_ratio\":0.2,"
     "\"fluid_density\":1,\"body_density\":2},\"frame\":\"com_mean\",\"shapes\":[[0.1,0.2]],"
     "\"derivatives\":true}"},
    {"/v1/connection",
     "{\"model\":{\"preset\":\"purcell\",\"drag_ratio\":1.5,\"drag_coefficient\":2,"
     "\"links\":[1,2,1]},\"frame\":\"minimum_perturbation\",\"frame_options\":{\"region\":"
     "{\"phi1\":[-1,1],\"phi2\":[-1,1]},\"grid\":9},\"shapes\":[[0.1,0.2]],\"derivatives\":true}"},
    {"/v1/displacement",
     "{\"model\":{\"preset\":\"purcell\"},\"methods\":[\"exact\",\"cbvi\"],\"gait\":{\"type\":"
     "\"circle\",\"amplitude\":1,\"center\":[0,0],\"direction\":\"ccw\",\"phase\":0.785},"
     "\"tolerance\":{\"rtol\":1e-8,\"atol\":1e-10},\"samples\":3}"},
    {"/v1/displacement",
     "{\"model\":{\"preset\":\"perfect_fluid_eta_1_3\"},\"frame\":\"com_mean\",\"gait\":{\"type\":"
     "\"ellipse\",\"radii\":[0.5,0.3],\"rotation\":0.2,\"center\":[0.1,0],\"direction\":\"cw\","
     "\"phase\":0},\"tolerance\":{\"rtol\":1e-8,\"atol\":1e-10}}"},
    {"/v1/displacement",
     "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\",\"frame_options\":"
     "{\"region\":{\"phi1\":[-1,1],\"phi2\":[-1,1]},\"grid\":9},\"gait\":{\"type\":\"square\","
     "\"half_width\":0.5,\"center\":[0,0],\"direction\":\"ccw\"},\"methods\":[\"exact\",\"bvi\","
     "\"cbvi\"],\"tolerance\":{\"rtol\":1e-8,\"atol\":1e-10}}"},
    {"/v1/displacement",
     "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"fourier\",\"phi1\":{\"a0\":0,"
     "\"cos\":[0.5],\"sin\":[0]},\"phi2\":{\"a0\":0.1,\"cos\":[0],\"sin\":[0.5,0.1]}},"
     "\"methods\":[\"exact\",\"bvi\"],\"tolerance\":{\"rtol\":1e-8,\"atol\":1e-10}}"},
    {"/v1/displacement",
     "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"gait\":{\"type\":\"polyline\","
     "\"points\":[[0.5,0],[0,0.5],[-0.5,0],[0,-0.5]],\"interpolation\":\"spline\"},"
     "\"methods\":[\"exact\",\"bvi\",\"cbvi\"],\"tolerance\":{\"rtol\":1e-8,\"atol\":1e-10}}"},
    {"/v1/sweep",
     "{\"model\":{\"preset\":\"purcell\"},\"family\":\"circle\",\"direction\":\"ccw\","
     "\"center\":[0,0],\"phase\":0.785,\"amplitudes\":{\"from\":0.1,\"to\":2,\"count\":4},"
     "\"methods\":[\"exact\"],\"tolerance\":{\"rtol\":1e-8,\"atol\":1e-10}}"},
    {"/v1/sweep",
     "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"family\":\"square\",\"direction\":"
     "\"cw\",\"amplitudes\":{\"from\":0.5,\"to\":1,\"count\":3},\"methods\":[\"exact\",\"bvi\","
     "\"cbvi\"]}"},
    {"/v1/height-functions",
     "{\"model\":{\"preset\":\"purcell\"},\"grid\":{\"phi1\":{\"from\":-2.5,\"to\":2.5,"
     "\"count\":15},\"phi2\":{\"from\":-2.5,\"to\":2.5,\"count\":15}},\"components\":[\"x\","
     "\"y\",\"theta\"],\"zero_level\":true,\"junction_tolerance\":0.01}"},
    {"/v1/height-functions",
     "{\"model\":{\"preset\":\"perfect_fluid_eta_1_3\"},\"frame\":\"minimum_perturbation\","
     "\"frame_options\":{\"region\":{\"phi1\":[-2,2],\"phi2\":[-2,2]},\"grid\":9},\"grid\":"
     "{\"phi1\":{\"count\":11},\"phi2\":{\"count\":11}},\"components\":[\"x\"],"
     "\"zero_level\":true}"},
    {"/v1/optimal-gait",
     "{\"model\":{\"preset\":\"purcell\"},\"search\":{\"phi1_0\":[1.3,1.5],\"samples\":2},"
     "\"points\":32,\"frame\":\"middle\",\"tolerance\":{\"rtol\":1e-8,\"atol\":1e-10,"
     "\"phi1_0\":1e-6,\"displacement_rtol\":1e-8,\"displacement_atol\":1e-10}}"},
    {"/v1/optimal-gait",
     "{\"model\":{\"preset\":\"purcell\"},\"bound\":1.0,\"search\":{\"phi1_0\":[0.5,0.9],"
     "\"samples\":2},\"points\":16,\"compare_zero_level\":false,\"frame\":"
     "\"minimum_perturbation\",\"frame_options\":{\"grid\":9}}"},
};
#define N_SEEDS (sizeof seeds / sizeof seeds[0])

/* ---- checks on one answer ---- */

/* Outside strings only numbers and true/false/null may appear: a NaN or
 * Infinity token (or any bare word) is a bug.  Returns NULL or a reason. */
static const char *scan_tokens(const char *s, size_t n)
{
    int in_str = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        if (c == '\0')
            return "NUL byte in the body";
        if (in_str) {
            if (c == '\\')
                i++;
            else if (c == '"')
                in_str = 0;
            continue;
        }
        if (c == '"') {
            in_str = 1;
        } else if (c == '-' || (c >= '0' && c <= '9')) {
            while (i + 1 < n && strchr("0123456789+-.eE", s[i + 1]) && s[i + 1])
                i++;
        } else if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')) {
            size_t j = i;
            while (j < n && ((s[j] >= 'a' && s[j] <= 'z') || (s[j] >= 'A' && s[j] <= 'Z')))
                j++;
            size_t len = j - i;
            if (!((len == 4 && !memcmp(s + i, "true", 4)) ||
                  (len == 5 && !memcmp(s + i, "false", 5)) ||
                  (len == 4 && !memcmp(s + i, "null", 4))))
                return "bare word (NaN/Infinity?) outside a string";
            i = j - 1;
        }
    }
    return in_str ? "unterminated string" : NULL;
}

static int all_finite(const json_t *v)
{
    if (json_is_number(v))
        return isfinite(json_number_value(v));
    if (json_is_array(v)) {
        for (size_t i = 0; i < json_array_size(v); i++)
            if (!all_finite(json_array_get(v, i)))
                return 0;
    } else if (json_is_object(v)) {
        const char *k;
        json_t *m;
        json_object_foreach((json_t *)v, k, m) if (!all_finite(m)) return 0;
    }
    return 1;
}

static void report(const char *what, const char *path, const char *label, const char *body,
                   size_t body_len, const td_response_t *r)
{
    fprintf(stderr, "FUZZ FAILURE: %s\n  POST %s  [%s]\n  body (%zu bytes): %.1500s%s\n"
                    "  answer %ld: %.1500s\n",
            what, path, label, body_len, body ? body : "", body_len > 1500 ? "..." : "",
            r ? r->status : 0L, r && r->body ? r->body : (r ? r->error : ""));
}

#define CHECK(cond, what)                                                    \
    do {                                                                     \
        if (!(cond)) {                                                       \
            report(what, path, label, body, body_len, r);                    \
            fail_msg("%s", what);                                            \
        }                                                                    \
    } while (0)

/* The invariants of one answer (see the file comment).  `need_field`: a 422
 * must name a field (the body was a JSON object). */
static void check_answer(const char *path, const char *label, const char *body, size_t body_len,
                         const td_response_t *r, int need_field)
{
    CHECK(r->status != 0, "no HTTP answer (crash or hang)");
    long st = r->status;
    CHECK(st == 200 || st == 400 || st == 413 || st == 422 || st == 503 || st == 504,
          "status outside {200, 400, 413, 422, 503, 504}");
    const char *ct = td_header(r, "Content-Type");
    if (st == 200) {
        n_ok++;
        CHECK(ct && strncmp(ct, "application/json", 16) == 0, "200 without application/json");
        CHECK(scan_tokens(r->body, r->body_len) == NULL, "200 body has a non-JSON token");
        json_t *j = td_json(r);
        CHECK(j != NULL, "200 body is not JSON");
        int fin = all_finite(j), ver = json_is_string(json_object_get(j, "version"));
        json_decref(j);
        CHECK(fin, "200 body has a non-finite number");
        CHECK(ver, "200 body has no \"version\"");
        return;
    }
    if (st >= 500) {
        n_5xx++;
        fprintf(stderr, "fuzz: %ld for POST %s [%s]\n", st, path, label);
    }
    else
        n_4xx++;
    CHECK(ct && strncmp(ct, "application/problem+json", 24) == 0,
          "error without application/problem+json");
    json_t *j = td_json(r);
    CHECK(j != NULL, "problem body is not JSON");
    const json_t *status = json_object_get(j, "status");
    int ok_shape = json_is_string(json_object_get(j, "type")) &&
                   json_is_string(json_object_get(j, "title")) &&
                   json_is_string(json_object_get(j, "detail")) && json_is_integer(status) &&
                   json_integer_value(status) == st;
    const json_t *field = json_object_get(j, "field");
    int field_ok = field == NULL || (json_is_string(field) && json_string_value(field)[0] == '/');
    int field_named = json_is_string(field);
    json_decref(j);
    CHECK(ok_shape, "problem lacks type/title/detail or its status differs from HTTP's");
    CHECK(field_ok, "problem \"field\" is not a JSON pointer starting with '/'");
    if (st == 422 && need_field)
        CHECK(field_named, "422 without a \"field\"");
}

static void check_alive(void)
{
    td_response_t h;
    int rc = td_get(&daemon_, "/healthz", &h);
    if (rc != 0 || h.status != 200)
        fprintf(stderr, "FUZZ FAILURE: /healthz answered %ld (%s)\n", h.status, h.error);
    assert_int_equal(rc, 0);
    assert_int_equal(h.status, 200);
    td_response_free(&h);
}

static const char *const json_ct[] = {"Content-Type: application/json", NULL};

/* Send, check, re-send a 4xx and check it is the same 4xx again. */
/* A body over --max-body is answered 413 as soon as its headers are read,
 * and the daemon then closes the connection (RFC 9110 15.5.14).  A client
 * that has already started sending the body (libcurl does when the answer
 * to its Expect: 100-continue is slow, as on a loaded machine) may see its
 * send fail before it reads the 413: a property of HTTP, not of the daemon.
 * Such exchanges are repeated (up to 5 times) until an answer is read; the
 * answer must still be the 413. */
static int request_oversized(const char *path, const char *body, size_t body_len,
                             td_response_t *r)
{
    int rc = -1;
    for (int attempt = 0; attempt < 5 && rc != 0; attempt++) {
        if (attempt)
            td_response_free(r);
        rc = td_request_ex(&daemon_, "POST", path, json_ct, body, body_len, 60, r);
    }
    return rc;
}

static void probe_raw(const char *path, const char *label, const char *body, size_t body_len,
                      int need_field)
{
    td_response_t r;
    int rc = body_len > (size_t)MAX_BODY
                 ? request_oversized(path, body, body_len, &r)
                 : td_request_ex(&daemon_, "POST", path, json_ct, body, body_len, 60, &r);
    n_requests++;
    if (rc != 0)
        r.status = 0;
    check_answer(path, label, body, body_len, &r, need_field);
    const char *xc = td_header(&r, "X-Cache");
    /* Minimum-perturbation answers reuse a stored field (the blob store)
     * even on an answer-cache miss: compare those too. */
    int reuses = (xc && strcmp(xc, "HIT") == 0) ||
                 (body && memmem(body, body_len, "minimum_perturbation", 20) != NULL);
    if (r.status == 200 && reuses) {
        td_response_t f;
        rc = td_request_ex(&fresh_, "POST", path, json_ct, body, body_len, 60, &f);
        n_hits_compared++;
        /* a slow fresh computation may end as 504 there; then nothing to compare */
        if (rc == 0 && f.status == 200 &&
            (f.body_len != r.body_len || memcmp(f.body, r.body, r.body_len) != 0)) {
            report("a cache hit differs from the fresh answer (cache key misses an input?)",
                   path, label, body, body_len, &f);
            fprintf(stderr, "  cached answer: %.1500s\n", r.body);
            fail();
        }
        td_response_free(&f);
    }
    if (r.status >= 400 && r.status < 500) {
        td_response_t again;
        rc = body_len > (size_t)MAX_BODY
                 ? request_oversized(path, body, body_len, &again)
                 : td_request_ex(&daemon_, "POST", path, json_ct, body, body_len, 60, &again);
        n_requests++;
        if (rc != 0)
            again.status = 0;
        check_answer(path, label, body, body_len, &again, need_field);
        /* a slow input may hit the deadline the second time (503/504 are
         * timing); a 200 or another 4xx would have come from a cache */
        if (again.status != r.status && again.status != 503 && again.status != 504) {
            report("a 4xx re-sent got another status (cached failure?)", path, label, body,
                   body_len, &again);
            fail();
        }
        td_response_free(&again);
    }
    td_response_free(&r);
    check_alive();
}

static void probe_json(const char *path, const char *label, const json_t *body)
{
    char *text = json_dumps(body, JSON_COMPACT | JSON_REAL_PRECISION(17) | JSON_ENCODE_ANY);
    assert_non_null(text);
    probe_raw(path, label, text, strlen(text), json_is_object(body));
    free(text);
}

/* ---- mutations ---- */

typedef enum {
    M_DELETE, M_STRING, M_EMPTY_STRING, M_NULL, M_EMPTY_ARRAY, M_EMPTY_OBJECT, M_TRUE, M_FALSE,
    M_ZERO, M_NEG_ZERO, M_NEGATE, M_MINUS_ONE, M_HUGE, M_NEG_HUGE, M_TINY, M_DENORMAL,
    M_INT_2_53_PLUS_1, M_INT64_MAX, M_INT64_MIN, M_TIMES_1E6, M_PLUS_HALF, M_LONG_ARRAY,
    M_LONG_COPIES, M_DEEP_ARRAY, M_UNKNOWN_MEMBER, M_APPEND_COPY, M_DROP_LAST, M_NUMBER_PAIR,
    M_LONG_STRING, M_NEAR_PREVIOUS, M_UTF8_MEMBER_0, M_UTF8_MEMBER_1, M_UTF8_MEMBER_2, M_COUNT
} mutation_t;

static const char *const mutation_names[M_COUNT] = {
    "delete", "string", "empty string", "null", "[]", "{}", "true", "false", "0", "-0",
    "negate", "-1", "1e308", "-1e308", "1e-308", "5e-324", "2^53+1", "INT64_MAX", "INT64_MIN",
    "x1e6", "+0.5", "long array", "long copies", "deep array", "unknown member", "append copy",
    "drop last", "[0.5,0.5]", "long string", "next double after the previous element",
    "unknown 600-byte UTF-8 member", "unknown 601-byte UTF-8 member", "unknown 602-byte UTF-8 member"};

/* Whether m makes sense for a node of this type (keeps the systematic pass
 * small: number mutations only on numbers, array ones on arrays...). */
static int applies(mutation_t m, const json_t *v, int in_object)
{
    switch (m) {
    case M_DELETE:
        return 1;
    case M_NEG_ZERO: case M_NEGATE: case M_HUGE: case M_NEG_HUGE: case M_TINY: case M_DENORMAL:
    case M_INT_2_53_PLUS_1: case M_INT64_MAX: case M_INT64_MIN: case M_TIMES_1E6:
    case M_PLUS_HALF: case M_MINUS_ONE:
        return json_is_number(v);
    case M_LONG_COPIES:
        return in_object && json_is_array(v) && json_array_size(v) > 0;
    case M_APPEND_COPY: case M_DROP_LAST:
        return json_is_array(v) && json_array_size(v) > 0;
    case M_DEEP_ARRAY: case M_LONG_ARRAY:
        /* members only: the elements of a long array are not worth 100k more */
        return in_object && json_is_array(v);
    case M_UNKNOWN_MEMBER: case M_UTF8_MEMBER_0: case M_UTF8_MEMBER_1: case M_UTF8_MEMBER_2:
        return json_is_object(v);
    case M_EMPTY_STRING: case M_LONG_STRING:
        return json_is_string(v);
    case M_NUMBER_PAIR:
        return !json_is_object(v);
    default:
        return 1;
    }
}

static json_t *deep_array(int depth)
{
    json_t *v = json_real(0.5);
    for (int i = 0; i < depth; i++) {
        json_t *a = json_array();
        json_array_append_new(a, v);
        v = a;
    }
    return v;
}

/* The replacement for v under m (new reference), or NULL for "delete". */
static json_t *replacement(mutation_t m, const json_t *v)
{
    double x = json_is_number(v) ? json_number_value(v) : 1;
    switch (m) {
    case M_DELETE: return NULL;
    case M_STRING: return json_string("x");
    case M_EMPTY_STRING: return json_string("");
    case M_NULL: return json_null();
    case M_EMPTY_ARRAY: return json_array();
    case M_EMPTY_OBJECT: return json_object();
    case M_TRUE: return json_true();
    case M_FALSE: return json_false();
    case M_ZERO: return json_integer(0);
    case M_NEG_ZERO: return json_real(-0.0);
    case M_NEGATE: return json_is_integer(v) ? json_integer(-json_integer_value(v)) : json_real(-x);
    case M_MINUS_ONE: return json_integer(-1);
    case M_HUGE: return json_real(1e308);
    case M_NEG_HUGE: return json_real(-1e308);
    case M_TINY: return json_real(1e-308);
    case M_DENORMAL: return json_real(5e-324);
    case M_INT_2_53_PLUS_1: return json_integer(9007199254740993LL);
    case M_INT64_MAX: return json_integer(INT64_MAX);
    case M_INT64_MIN: return json_integer(INT64_MIN);
    case M_TIMES_1E6: return json_real(x * 1e6);
    case M_PLUS_HALF: return json_real(x + 0.5);
    case M_LONG_ARRAY: {
        json_t *a = json_array();
        for (int i = 0; i < LONG_ARRAY; i++)
            json_array_append_new(a, json_real(0.25 * (i % 7)));
        return a;
    }
    case M_LONG_COPIES: {
        json_t *a = json_array();
        for (int i = 0; i < LONG_ARRAY; i++)
            json_array_append(a, json_array_get(v, (size_t)i % json_array_size(v)));
        return a;
    }
    case M_DEEP_ARRAY: return deep_array(DEEP_NEST);
    case M_UNKNOWN_MEMBER: {
        json_t *o = json_deep_copy(v);
        json_object_set_new(o, "zz_unknown", json_integer(1));
        return o;
    }
    case M_UTF8_MEMBER_0: case M_UTF8_MEMBER_1: case M_UTF8_MEMBER_2: {
        /* 200 three-byte characters after 0..2 ASCII ones: echoed into the
         * fixed-size field and detail, which cut it at every byte offset */
        char name[700];
        size_t n = 0;
        for (int i = 0; i < (int)(m - M_UTF8_MEMBER_0); i++)
            name[n++] = 'a';
        for (int i = 0; i < 200; i++) {
            memcpy(name + n, "\xe2\x82\xac", 3);   /* U+20AC */
            n += 3;
        }
        name[n] = '\0';
        json_t *o = json_deep_copy(v);
        json_object_set_new(o, name, json_integer(1));
        return o;
    }
    case M_APPEND_COPY: {
        json_t *a = json_deep_copy(v);
        json_array_append_new(a, json_deep_copy(json_array_get(v, json_array_size(v) - 1)));
        return a;
    }
    case M_DROP_LAST: {
        json_t *a = json_deep_copy(v);
        json_array_remove(a, json_array_size(a) - 1);
        return a;
    }
    case M_NUMBER_PAIR: return json_pack("[f,f]", 0.5, 0.5);
    case M_LONG_STRING: {
        size_t n = 70000;
        char *s = malloc(n + 1);
        memset(s, 'a', n);
        s[n] = '\0';
        json_t *j = json_string(s);
        free(s);
        return j;
    }
    case M_NEAR_PREVIOUS: case M_COUNT: break;
    }
    return json_null();
}

/* Pre-order walk over every non-root node: call visit(node, parent, key or
 * index, pointer) ; stops when visit returns nonzero. */
typedef int (*visit_fn)(json_t *node, json_t *parent, const char *key, size_t index,
                        const char *pointer, void *arg);

static int walk(json_t *v, const char *pointer, visit_fn fn, void *arg)
{
    char p[1024];
    if (json_is_object(v)) {
        const char *k;
        json_t *m;
        void *tmp;
        json_object_foreach_safe(v, tmp, k, m) {
            snprintf(p, sizeof p, "%s/%s", pointer, k);
            if (fn(m, v, k, 0, p, arg) || walk(m, p, fn, arg))
                return 1;
        }
    } else if (json_is_array(v)) {
        for (size_t i = 0; i < json_array_size(v); i++) {
            json_t *m = json_array_get(v, i);
            snprintf(p, sizeof p, "%s/%zu", pointer, i);
            if (fn(m, v, NULL, i, p, arg) || walk(m, p, fn, arg))
                return 1;
        }
    }
    return 0;
}

typedef struct {
    size_t target, seen;
    mutation_t m;
    int applied;                 /* -1 not applicable, 1 applied */
    char pointer[1024];
} mut_arg_t;

static int count_visit(json_t *node, json_t *parent, const char *key, size_t index,
                       const char *pointer, void *arg)
{
    (void)node, (void)parent, (void)key, (void)index, (void)pointer;
    ((mut_arg_t *)arg)->seen++;
    return 0;
}

static int mutate_visit(json_t *node, json_t *parent, const char *key, size_t index,
                        const char *pointer, void *arg)
{
    mut_arg_t *a = arg;
    if (a->seen++ != a->target)
        return 0;
    snprintf(a->pointer, sizeof a->pointer, "%s", pointer);
    if (a->m == M_NEAR_PREVIOUS) {
        /* a vertex one rounding step away from the previous one: distinct,
         * but the side between them has no length a double can resolve */
        json_t *prev = !key && index > 0 ? json_array_get(parent, index - 1) : NULL;
        if (!json_is_array(prev) || !json_is_array(node) || json_array_size(prev) == 0) {
            a->applied = -1;
            return 1;
        }
        json_t *rep = json_array();
        for (size_t i = 0; i < json_array_size(prev); i++) {
            const json_t *x = json_array_get(prev, i);
            double y = json_is_number(x) ? json_number_value(x) : 0;
            json_array_append_new(rep, json_real(i + 1 == json_array_size(prev)
                                                     ? nextafter(y, INFINITY) : y));
        }
        json_array_set_new(parent, index, rep);
        a->applied = 1;
        return 1;
    }
    if (!applies(a->m, node, key != NULL)) {
        a->applied = -1;
        return 1;
    }
    json_t *rep = replacement(a->m, node);
    if (key) {
        if (rep)
            json_object_set_new(parent, key, rep);
        else
            json_object_del(parent, key);
    } else {
        if (rep)
            json_array_set_new(parent, index, rep);
        else
            json_array_remove(parent, index);
    }
    a->applied = 1;
    return 1;
}

static size_t count_nodes(json_t *root)
{
    mut_arg_t a = {0};
    walk(root, "", count_visit, &a);
    return a.seen;
}

/* Apply mutation m at the node-th node of root (in place).  Returns 1 when
 * applied, 0 when it does not apply there; the node's pointer goes to ptr. */
static int mutate(json_t *root, size_t node, mutation_t m, char *ptr, size_t ptr_len)
{
    mut_arg_t a = {.target = node, .m = m};
    walk(root, "", mutate_visit, &a);
    snprintf(ptr, ptr_len, "%s", a.pointer);
    return a.applied == 1;
}

static json_t *load_seed(size_t i)
{
    json_error_t e;
    json_t *j = json_loads(seeds[i].body, 0, &e);
    if (!j)
        fprintf(stderr, "seed %zu does not parse: %s\n", i, e.text);
    assert_non_null(j);
    return j;
}

/* Each seed itself is valid: a 200 (the mutations start from real answers). */
static void test_seeds_are_valid(void **state)
{
    (void)state;
    for (size_t i = 0; i < N_SEEDS; i++) {
        td_response_t r;
        assert_int_equal(td_post_json(&daemon_, seeds[i].path, seeds[i].body, &r), 0);
        if (r.status != 200)
            fprintf(stderr, "seed %zu (%s): %ld %s\n", i, seeds[i].path, r.status, r.body);
        assert_int_equal(r.status, 200);
        const char *path = seeds[i].path, *label = "seed", *body = seeds[i].body;
        size_t body_len = strlen(body);
        check_answer(path, label, body, body_len, &r, 1);
        td_response_free(&r);
    }
}

/* Every applicable single mutation at every node of every seed. */
static void systematic(const char *endpoint)
{
    for (size_t i = 0; i < N_SEEDS; i++) {
        if (strcmp(seeds[i].path, endpoint) != 0)
            continue;
        json_t *seed = load_seed(i);
        size_t n = count_nodes(seed);
        for (size_t node = 0; node < n; node++)
            for (int m = 0; m < M_COUNT; m++) {
                json_t *copy = json_deep_copy(seed);
                char ptr[1024], label[1200];
                if (mutate(copy, node, (mutation_t)m, ptr, sizeof ptr)) {
                    snprintf(label, sizeof label, "seed %zu, %s at %s", i, mutation_names[m], ptr);
                    probe_json(seeds[i].path, label, copy);
                }
                json_decref(copy);
            }
        /* an unknown member at the top level */
        json_t *copy = json_deep_copy(seed);
        json_object_set_new(copy, "zz_unknown", json_true());
        probe_json(seeds[i].path, "unknown top-level member", copy);
        json_decref(copy);
        json_decref(seed);
    }
}

/* Every POST endpoint of api_endpoints[] (not a list kept here, so a new
 * endpoint is fuzzed as soon as it is registered): it must have a seed
 * body above, and every single mutation of its seeds is probed.  Every
 * seed belongs to a registered endpoint. */
static void test_every_endpoint(void **state)
{
    (void)state;
    for (size_t i = 0; i < N_SEEDS; i++) {
        int known = 0;
        if (!api_find("POST", seeds[i].path, &known))
            fail_msg("seed %zu is for %s, which is not a registered POST endpoint", i, seeds[i].path);
    }
    size_t n_post = 0;
    for (size_t e = 0; api_endpoints[e]; e++) {
        const api_endpoint_t *ep = api_endpoints[e];
        if (strcmp(ep->method, "POST") != 0)
            continue;
        n_post++;
        size_t n_seeds = 0;
        for (size_t i = 0; i < N_SEEDS; i++)
            n_seeds += strcmp(seeds[i].path, ep->path) == 0;
        if (n_seeds == 0)
            fail_msg("POST %s has no seed body in tests/test_api_fuzz.c: add a valid, cheap request",
                     ep->path);
        fprintf(stderr, "fuzz: POST %s, %zu seeds\n", ep->path, n_seeds);
        systematic(ep->path);
    }
    assert_true(n_post > 0);
}

/* Random stacks of 2..4 mutations (fixed seed, fixed count), the expensive
 * array mutations left out so the round stays cheap. */
static void test_random_combinations(void **state)
{
    (void)state;
    static const mutation_t cheap[] = {
        M_DELETE, M_STRING, M_EMPTY_STRING, M_NULL, M_EMPTY_ARRAY, M_EMPTY_OBJECT, M_TRUE,
        M_FALSE, M_ZERO, M_NEG_ZERO, M_NEGATE, M_MINUS_ONE, M_HUGE, M_NEG_HUGE, M_TINY,
        M_DENORMAL, M_INT_2_53_PLUS_1, M_INT64_MAX, M_INT64_MIN, M_TIMES_1E6, M_PLUS_HALF,
        M_UNKNOWN_MEMBER, M_APPEND_COPY, M_DROP_LAST, M_NUMBER_PAIR, M_NEAR_PREVIOUS,
        M_UTF8_MEMBER_1};
    const size_t n_cheap = sizeof cheap / sizeof cheap[0];
    for (size_t i = 0; i < N_SEEDS; i++)
        for (int round = 0; round < RANDOM_ROUNDS; round++) {
            json_t *copy = load_seed(i);
            char label[4096] = "random:", ptr[1024];
            size_t used = strlen(label);
            int k = 2 + (int)rng_below(3), applied = 0;
            for (int t = 0; t < 20 && applied < k; t++) {
                size_t n = count_nodes(copy);
                if (n == 0)
                    break;
                mutation_t m = cheap[rng_below(n_cheap)];
                if (mutate(copy, rng_below(n), m, ptr, sizeof ptr)) {
                    applied++;
                    if (used < sizeof label)
                        used += (size_t)snprintf(label + used, sizeof label - used, " %s at %s;",
                                                 mutation_names[m], ptr);
                }
            }
            probe_json(seeds[i].path, label, copy);
            json_decref(copy);
        }
}

/* Bodies that are not a JSON object, or not JSON at all. */
static void test_raw_bodies(void **state)
{
    (void)state;
    const size_t deep_n = 100000;
    char *deep = malloc(deep_n + 1);
    memset(deep, '[', deep_n);
    deep[deep_n] = '\0';
    char *deep_obj = malloc(5 * 3000 + 2);
    size_t dl = 0;
    for (int i = 0; i < 3000; i++)
        dl += (size_t)sprintf(deep_obj + dl, "{\"a\":");
    deep_obj[dl] = '\0';
    size_t big_n = (size_t)MAX_BODY + 1000;
    char *big = malloc(big_n + 1);
    big[0] = '[';
    for (size_t i = 1; i < big_n; i += 2)
        big[i] = '0', big[i + 1] = ',';
    big[big_n - 1] = ']';
    big[big_n] = '\0';
#define RAW(label, literal) {label, literal, sizeof literal - 1}
    struct {
        const char *label;
        const char *body;
        size_t len;
    } raw[] = {
        RAW("empty", ""),
        RAW("whitespace", "  \n\t "),
        RAW("truncated object", "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0,0]"),
        RAW("truncated string", "{\"model\":{\"preset\":\"purc"),
        RAW("trailing garbage", "{\"model\":{\"preset\":\"purcell\"}} x"),
        RAW("invalid UTF-8", "{\"model\":{\"preset\":\"purc\xff\xfe\"}}"),
        RAW("overlong UTF-8", "{\"model\":{\"preset\":\"\xc0\xaf\"}}"),
        RAW("lone surrogate escape", "{\"model\":{\"preset\":\"\\ud800\"}}"),
        RAW("NUL escape in key", "{\"mo\\u0000del\":{\"preset\":\"purcell\"}}"),
        RAW("NUL byte", "{\"model\":\0{\"preset\":\"purcell\"}}"),
        RAW("array body", "[{\"model\":{\"preset\":\"purcell\"}}]"),
        RAW("number body", "42"),
        RAW("string body", "\"purcell\""),
        RAW("null body", "null"),
        RAW("true body", "true"),
        RAW("NaN literal", "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[NaN,0]]}"),
        RAW("Infinity literal", "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[Infinity,0]]}"),
        RAW("1e999 overflow", "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[1e999,0]]}"),
        RAW("huge integer", "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[123456789012345678901234567890,0]]}"),
        RAW("duplicate member", "{\"model\":{\"preset\":\"purcell\"},\"model\":{\"preset\":\"purcell\"}}"),
        {"deep '[' x 100000", deep, deep_n},
        {"deep objects x 3000", deep_obj, dl},
        {"over --max-body", big, big_n},
    };
    size_t p = 0;
    for (size_t e = 0; api_endpoints[e]; e++) {
        if (strcmp(api_endpoints[e]->method, "POST") != 0)
            continue;
        for (size_t i = 0; i < sizeof raw / sizeof raw[0]; i++) {
            /* the 4 MB body once is enough */
            if (raw[i].body == big && p > 0)
                continue;
            probe_raw(api_endpoints[e]->path, raw[i].label, raw[i].body, raw[i].len, 0);
        }
        p++;
    }
    assert_true(p > 0);
    /* the over-limit body is a 413, not a 400 */
    td_response_t r;
    assert_int_equal(request_oversized("/v1/connection", big, big_n, &r), 0);
    json_decref(td_assert_problem(&r, 413, NULL));
    td_response_free(&r);
    /* ... also when it comes chunked, without a Content-Length to check
     * first; the daemon may answer and close while the upload still runs
     * (the client then sees a reset, not the 413), so only its survival and
     * an answer, if one arrived, are checked */
    static const char *const chunked[] = {"Content-Type: application/json",
                                          "Transfer-Encoding: chunked", NULL};
    if (td_request_ex(&daemon_, "POST", "/v1/connection", chunked, big, big_n, 60, &r) == 0)
        json_decref(td_assert_problem(&r, 413, NULL));
    td_response_free(&r);
    check_alive();
    free(deep);
    free(deep_obj);
    free(big);
}

/* Inputs that once broke the rule, each with the answer it must get. */
static void expect_problem(const char *path, const char *body, long status, const char *field)
{
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, path, body, &r), 0);
    if (r.status != status || !td_header(&r, "Content-Type"))
        fprintf(stderr, "POST %s %s -> %ld %s\n", path, body, r.status, r.body);
    json_decref(td_assert_problem(&r, status, field));
    check_answer(path, "regression", body, strlen(body), &r, 1);
    td_response_free(&r);
}

static void test_regressions(void **state)
{
    (void)state;
    /* A polyline side of 1e-300 rad: distinct points, but the chord-length
     * knots coincide, so CVODE failed (422 did_not_converge without a
     * field) and the spline was "not finite"; now the point is named. */
    expect_problem("/v1/displacement",
                   "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"polyline\","
                   "\"points\":[[0.5,0],[0.5,1e-300],[0,0.5],[-0.5,0]]}}",
                   422, "/gait/points/1");
    expect_problem("/v1/displacement",
                   "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"polyline\","
                   "\"interpolation\":\"spline\",\"points\":[[0.5,0],[0,0.5],[-0.5,0],"
                   "[-0.5,1e-17]]}}",
                   422, "/gait/points/3");
    /* A path with an invalid UTF-8 byte is echoed into the detail, which
     * jansson then refused: the 404 had no "detail". */
    td_response_t r;
    assert_int_equal(td_request_ex(&daemon_, "POST", "/v1/conn%ffection", json_ct, "{}", 2, 60, &r),
                     0);
    json_decref(td_assert_problem(&r, 404, NULL));
    td_response_free(&r);
}

static int setup(void **state)
{
    (void)state;
    char flags[128];
    snprintf(flags, sizeof flags, "--workers 2 --deadline-ms 2000 --cache :memory: --max-body %ld",
             MAX_BODY);
    if (td_daemon_start(&daemon_, flags) != 0)
        return -1;
    return td_daemon_start(&fresh_, "--workers 1 --deadline-ms 5000 --cache off --front-mem-mb 0");
}

static int teardown(void **state)
{
    (void)state;
    int rc = td_daemon_stop(&daemon_), rc_fresh = td_daemon_stop(&fresh_);
    fprintf(stderr, "fuzz: %lu requests, %lu x 200, %lu x 4xx, %lu x 5xx, %lu cache hits "
                    "or stored fields compared; daemon exit %d, uncached daemon exit %d\n",
            n_requests, n_ok, n_4xx, n_5xx, n_hits_compared, rc, rc_fresh);
    if (rc_fresh != 0)
        rc = rc_fresh;
    if (rc != 0) {
        char *log = td_daemon_log(&daemon_);
        size_t n = strlen(log);
        fprintf(stderr, "daemon log tail:\n%s\n", n > 6000 ? log + n - 6000 : log);
        free(log);
    }
    return rc == 0 ? 0 : -1;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_seeds_are_valid),
        cmocka_unit_test(test_raw_bodies),
        cmocka_unit_test(test_regressions),
        cmocka_unit_test(test_every_endpoint),
        cmocka_unit_test(test_random_combinations),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
