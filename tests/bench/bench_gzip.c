/* bench_gzip: numbers only, no assertions.  What gzip costs for a large
 * answer: the POST /v1/height-functions answer of a 201 x 201 grid, three
 * components, middle frame, no zero level (some 2.6 MB of JSON), computed
 * in-process the way a worker does, then compressed with zlib (gzip
 * framing, the server's memLevel and strategy) at levels 1 (the server's),
 * 6 (zlib's default) and 9; MB/s of the plain text in, ratio plain/gzip,
 * and inflate speed.  Thread CPU time, best of BENCH_GZIP_ROUNDS (5). */
#define _GNU_SOURCE
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <zlib.h>

#include "api.h"
#include "json_text.h"

extern const api_endpoint_t api_height_functions_endpoint;

static const char request[] =
    "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"middle\","
    "\"grid\":{\"phi1\":{\"from\":-2.5,\"to\":2.5,\"count\":201},"
    "\"phi2\":{\"from\":-2.5,\"to\":2.5,\"count\":201}},"
    "\"components\":[\"x\",\"y\",\"theta\"],\"zero_level\":false}";

static double cpu_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static size_t deflate_gzip(const char *in, size_t len, unsigned char *out, size_t cap, int level)
{
    z_stream z;
    memset(&z, 0, sizeof z);
    if (deflateInit2(&z, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        return 0;
    z.next_in = (unsigned char *)in;
    z.avail_in = (uInt)len;
    z.next_out = out;
    z.avail_out = (uInt)cap;
    int rc = deflate(&z, Z_FINISH);
    size_t n = cap - z.avail_out;
    deflateEnd(&z);
    return rc == Z_STREAM_END ? n : 0;
}

static size_t inflate_gzip(const unsigned char *in, size_t len, char *out, size_t cap)
{
    z_stream z;
    memset(&z, 0, sizeof z);
    if (inflateInit2(&z, 15 + 16) != Z_OK)
        return 0;
    z.next_in = (unsigned char *)in;
    z.avail_in = (uInt)len;
    z.next_out = (unsigned char *)out;
    z.avail_out = (uInt)cap;
    int rc = inflate(&z, Z_FINISH);
    size_t n = cap - z.avail_out;
    inflateEnd(&z);
    return rc == Z_STREAM_END ? n : 0;
}

int main(void)
{
    const char *r = getenv("BENCH_GZIP_ROUNDS");
    int rounds = r && atoi(r) > 0 ? atoi(r) : 5;
    const api_endpoint_t *ep = &api_height_functions_endpoint;
    json_error_t jerr;
    json_t *body = json_loads(request, 0, &jerr);
    json_t *canonical = NULL;
    api_error_t err;
    api_error_init(&err);
    void *req = body ? ep->parse(body, &canonical, &err) : NULL;
    json_decref(body);
    json_decref(canonical);
    if (!req) {
        fprintf(stderr, "bench_gzip: request refused: %s\n", err.detail);
        return 1;
    }
    api_ctx_t ctx = { NULL, NULL, NULL, NULL };
    size_t len = 0;
    char *text = NULL;
    if (ep->run_text) {
        text = ep->run_text(req, &ctx, &len, &err);
    } else {
        json_t *answer = ep->run(req, &ctx, &err);
        text = answer ? api_json_dump(answer, &len) : NULL;
        json_decref(answer);
    }
    if (ep->free_req)
        ep->free_req(req);
    if (!text) {
        fprintf(stderr, "bench_gzip: no answer: %s\n", err.detail);
        return 1;
    }
    size_t cap = compressBound((uLong)len) + 64;
    unsigned char *gz = malloc(cap);
    char *back = malloc(len + 1);
    if (!gz || !back)
        return 1;
    printf("bench_gzip: POST /v1/height-functions 201x201, 3 components, middle frame, no zero level: "
           "%zu bytes of JSON; zlib %s, best of %d\n", len, zlibVersion(), rounds);
    const int levels[] = { 1, 6, 9 };
    for (size_t li = 0; li < sizeof levels / sizeof levels[0]; li++) {
        double best = 1e30, best_in = 1e30;
        size_t n = 0;
        for (int k = 0; k < rounds; k++) {
            double t0 = cpu_now();
            n = deflate_gzip(text, len, gz, cap, levels[li]);
            double t1 = cpu_now();
            size_t m = inflate_gzip(gz, n, back, len + 1);
            double t2 = cpu_now();
            if (!n || m != len || memcmp(back, text, len) != 0) {
                fprintf(stderr, "bench_gzip: level %d did not round-trip\n", levels[li]);
                return 1;
            }
            if (t1 - t0 < best)
                best = t1 - t0;
            if (t2 - t1 < best_in)
                best_in = t2 - t1;
        }
        printf("gzip_level_%d ms %.2f MB_per_s %.1f ratio %.2f gzip_bytes %zu inflate_MB_per_s %.0f%s\n",
               levels[li], 1e3 * best, len / best / 1e6, (double)len / (double)n, n, len / best_in / 1e6,
               levels[li] == 1 ? "  (the server's level)" : "");
    }
    free(text);
    free(gz);
    free(back);
    return 0;
}
