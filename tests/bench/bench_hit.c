/* bench_hit: numbers only, no assertions.  Where a cache hit of a compute
 * endpoint spends its time inside the daemon, phase by phase, for the small
 * request POST /v1/displacement {"model":{"preset":"purcell"},"gait":
 * {"type":"circle","amplitude":1}}: JSON parse of the body, the endpoint's
 * parse (validation and canonical request), the cache key (canonical dump
 * and SHA-256), the front memory LRU lookup, and building the response
 * object with its headers (what server/http.c does for a hit), and the
 * request memo (server/request_memo.h) that lets a body seen before skip
 * the parse, the validation and the key on its way to the LRU.  Each phase
 * is timed in thread CPU time (CLOCK_THREAD_CPUTIME_ID, which other processes
 * on the machine do not inflate) and in wall time, per call, over
 * BENCH_HIT_ITERS (20000) calls.  The key's goal: a few microseconds. */
#define _GNU_SOURCE
#include <jansson.h>
#include <microhttpd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "api.h"
#include "cache_key.h"
#include "memlru.h"
#include "request_memo.h"
#include "sha256.h"

extern const api_endpoint_t api_displacement_endpoint;

static const char body_text[] =
    "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":1}}";

static double clock_s(clockid_t id)
{
    struct timespec t;
    clock_gettime(id, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

typedef struct {
    const char *name;
    double cpu, wall;
} phase_t;

enum { PH_LOAD, PH_PARSE, PH_DUMP, PH_KEY, PH_LRU, PH_RESPONSE, PH_FREE, PH_MEMO, PH_N };
static phase_t phases[PH_N] = {
    [PH_LOAD] = { "json_parse_body", 0, 0 },
    [PH_PARSE] = { "endpoint_parse_validate", 0, 0 },
    [PH_DUMP] = { "canonical_dump_only", 0, 0 },
    [PH_KEY] = { "cache_key_dump_sha256", 0, 0 },
    [PH_LRU] = { "front_lru_get", 0, 0 },
    [PH_RESPONSE] = { "response_object_headers", 0, 0 },
    [PH_FREE] = { "free_request_canonical", 0, 0 },
    [PH_MEMO] = { "request_memo_get", 0, 0 },
};

static double t_cpu, t_wall;
static void start(void)
{
    t_cpu = clock_s(CLOCK_THREAD_CPUTIME_ID);
    t_wall = clock_s(CLOCK_MONOTONIC);
}
static void stop(int ph)
{
    phases[ph].cpu += clock_s(CLOCK_THREAD_CPUTIME_ID) - t_cpu;
    phases[ph].wall += clock_s(CLOCK_MONOTONIC) - t_wall;
}

int main(void)
{
    const char *it = getenv("BENCH_HIT_ITERS");
    int iters = it && atoi(it) > 0 ? atoi(it) : 20000;
    const api_endpoint_t *ep = &api_displacement_endpoint;
    srv_memlru_t *front = srv_memlru_new(32u << 20);
    srv_request_memo_open(4u << 20);
    /* An answer of the size the endpoint gives this request. */
    static char answer[1056];
    memset(answer, 'x', sizeof answer);
    char key[65];
    size_t canonical_len = 0;
    for (int i = -100; i < iters; i++) {
        int count = i >= 0;
        start();
        json_error_t jerr;
        json_t *body = json_loadb(body_text, sizeof body_text - 1, JSON_REJECT_DUPLICATES, &jerr);
        stop(PH_LOAD);
        if (!body) {
            fprintf(stderr, "bench_hit: body does not parse: %s\n", jerr.text);
            return 1;
        }
        json_t *canonical = NULL;
        api_error_t err;
        api_error_init(&err);
        start();
        void *req = ep->parse(body, &canonical, &err);
        json_decref(body);
        stop(PH_PARSE);
        if (!req) {
            fprintf(stderr, "bench_hit: parse failed: %s\n", err.detail);
            return 1;
        }
        start();
        char *dump = json_dumps(canonical, JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17) |
                                               JSON_ENCODE_ANY);
        stop(PH_DUMP);
        canonical_len = dump ? strlen(dump) : 0;
        free(dump);
        start();
        srv_cache_key(ep, canonical, key);
        stop(PH_KEY);
        start();
        json_decref(canonical);
        stop(PH_FREE);
        if (i == -100) {
            srv_memlru_put(front, key, answer, sizeof answer);
            srv_request_memo_put(ep, body_text, sizeof body_text - 1, key);
        }
        start();
        char memo_key[65];
        int memo_hit = srv_request_memo_get(ep, body_text, sizeof body_text - 1, memo_key);
        stop(PH_MEMO);
        if (!memo_hit || strcmp(memo_key, key) != 0) {
            fprintf(stderr, "bench_hit: request memo missed\n");
            return 1;
        }
        start();
        void *data = NULL;
        size_t len = 0;
        int hit = srv_memlru_get(front, key, &data, &len);
        stop(PH_LRU);
        if (!hit) {
            fprintf(stderr, "bench_hit: front LRU missed\n");
            return 1;
        }
        start();
        char etag[68];
        snprintf(etag, sizeof etag, "\"%s\"", key);
        struct MHD_Response *resp = MHD_create_response_from_buffer(len, data, MHD_RESPMEM_MUST_FREE);
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");
        MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, etag);
        MHD_add_response_header(resp, "X-Cache", "HIT");
        MHD_add_response_header(resp, "X-Request-Id", "0123456789abcdef0123456789abcdef");
        MHD_destroy_response(resp);
        stop(PH_RESPONSE);
        start();
        if (ep->free_req)
            ep->free_req(req);
        stop(PH_FREE);
        if (!count)
            for (int p = 0; p < PH_N; p++)
                phases[p].cpu = phases[p].wall = 0;
    }
    /* The clocks' own cost (a thread CPU clock read is a system call),
     * measured the same way and taken off every phase. */
    phase_t empty = { "empty", 0, 0 };
    for (int i = 0; i < iters; i++) {
        double c0 = clock_s(CLOCK_THREAD_CPUTIME_ID), w0 = clock_s(CLOCK_MONOTONIC);
        empty.cpu += clock_s(CLOCK_THREAD_CPUTIME_ID) - c0;
        empty.wall += clock_s(CLOCK_MONOTONIC) - w0;
    }
    for (int p = 0; p < PH_N; p++) {
        phases[p].cpu -= empty.cpu;
        phases[p].wall -= empty.wall;
    }
    printf("bench_hit: POST /v1/displacement cache hit, %d calls per phase, canonical request %zu "
           "bytes, key %.16s..., clock overhead %.3f us cpu taken off\n", iters, canonical_len, key,
           1e6 * empty.cpu / iters);
    double tot_cpu = 0, tot_wall = 0;
    for (int p = 0; p < PH_N; p++) {
        if (p == PH_DUMP || p == PH_MEMO)
            continue; /* inside PH_KEY; the memo replaces the first four */
        tot_cpu += phases[p].cpu;
        tot_wall += phases[p].wall;
    }
    for (int p = 0; p < PH_N; p++)
        printf("hit_phase %-26s cpu_us %8.3f wall_us %8.3f%s\n", phases[p].name,
               1e6 * phases[p].cpu / iters, 1e6 * phases[p].wall / iters,
               p == PH_DUMP ? "  (part of the key)" : "");
    printf("hit_total_parsed   cpu_us %.3f wall_us %.3f (a body met for the first time)\n",
           1e6 * tot_cpu / iters, 1e6 * tot_wall / iters);
    double memo_cpu = phases[PH_MEMO].cpu + phases[PH_LRU].cpu + phases[PH_RESPONSE].cpu;
    double memo_wall = phases[PH_MEMO].wall + phases[PH_LRU].wall + phases[PH_RESPONSE].wall;
    printf("hit_total_memoised cpu_us %.3f wall_us %.3f (a body seen before: memo, LRU, response)\n",
           1e6 * memo_cpu / iters, 1e6 * memo_wall / iters);
    printf("cache_key_cpu_us %.3f goal <= 5 (a few microseconds)\n", 1e6 * phases[PH_KEY].cpu / iters);
    srv_memlru_free(front);
    srv_request_memo_close();
    return 0;
}
