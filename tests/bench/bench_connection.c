/* bench_connection: numbers only, no assertions.
 *  1. A(phi) evaluations per second on one core, each model x frame, order 0..3;
 *  2. where the time of a 10,000-shape POST /v1/connection goes, in process
 *     (JSON load, parse + canonical, cache-key dump, run, answer dump);
 *  3. POST /v1/connection over HTTP against the real daemon: requests per
 *     second and mean latency for 1 and 10,000 shapes, uncached and cached. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "api.h"
#include "connection.h"
#include "connection_text.h"
#include "daemon.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void bench_eval(void)
{
    const gd_model_t models[2] = {
        {.desc = &gd_model_purcell, .links = {1, 1, 1}, .params = {1, 2}},
        {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3}, .params = {0.2, 1, 1}}};
    const char *mnames[2] = {"purcell", "perfect_fluid"};
    const gd_frame_t frames[2] = {{.kind = GD_FRAME_MIDDLE}, {.kind = GD_FRAME_COM_MEAN}};
    const char *fnames[2] = {"middle", "com_mean"};
    printf("evals_per_second model frame order value\n");
    for (int m = 0; m < 2; m++)
        for (int f = 0; f < 2; f++)
            for (int order = 0; order <= 3; order++) {
                long n = order == 0 ? 4000000 : 400000;
                double sink = 0, t0 = now();
                for (long i = 0; i < n; i++) {
                    double phi[2] = {-2.0 + 4.0 * (double)(i % 1000) / 1000,
                                     1.5 - 3.0 * (double)(i % 777) / 777};
                    gd_conn_t c;
                    gd_error_t e;
                    gd_error_init(&e);
                    gd_connection_eval(&models[m], &frames[f], phi, order, &c, &e);
                    sink += c.A[0][2][0];
                }
                double dt = now() - t0;
                printf("evals_per_second %s %s %d %.0f\n", mnames[m], fnames[f], order,
                       (double)n / dt + 0 * sink);
            }
}

static char *shapes_body(int n, int derivatives, unsigned seed)
{
    size_t cap = 128 + (size_t)n * 48;
    char *b = malloc(cap);
    size_t len = (size_t)snprintf(b, cap, "{\"model\": {\"preset\": \"purcell\"}, \"derivatives\": %s, "
                                  "\"shapes\": [", derivatives ? "true" : "false");
    srand(seed);
    for (int i = 0; i < n; i++)
        len += (size_t)snprintf(b + len, cap - len, "%s[%.6f,%.6f]", i ? "," : "",
                                4.0 * rand() / RAND_MAX - 2, 4.0 * rand() / RAND_MAX - 2);
    snprintf(b + len, cap - len, "]}");
    return b;
}

static void bench_in_process(int derivatives)
{
    char *text = shapes_body(10000, derivatives, 7);
    double best[6] = {1e9, 1e9, 1e9, 1e9, 1e9, 1e9};
    size_t out_len = 0;
    for (int rep = 0; rep < 5; rep++) {
        double t0 = now();
        json_error_t je;
        json_t *body = json_loads(text, 0, &je);
        double t1 = now();
        json_t *canon = NULL;
        api_error_t e;
        api_error_init(&e);
        void *req = api_connection_endpoint.parse(body, &canon, &e);
        double t2 = now();
        char *key = json_dumps(canon, JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17));
        double t3 = now();
        api_ctx_t ctx = {0};
        json_t *ans = api_connection_endpoint.run(req, &ctx, &e);
        double t4 = now();
        char *out = json_dumps(ans, JSON_COMPACT | JSON_REAL_PRECISION(17));
        double t5 = now();
        size_t text_len = 0;
        char *text_out = api_connection_run_text(req, &ctx, &text_len, &e);
        double t6 = now();
        free(text_out);
        out_len = out ? strlen(out) : 0;
        double d[6] = {t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4, t6 - t5};
        for (int i = 0; i < 6; i++)
            best[i] = d[i] < best[i] ? d[i] : best[i];
        free(out);
        free(key);
        json_decref(ans);
        json_decref(canon);
        json_decref(body);
        api_connection_endpoint.free_req(req);
    }
    printf("in_process_10000_shapes derivatives=%d ms: json_load %.2f parse %.2f key_dump %.2f "
           "run %.2f answer_dump %.2f answer_bytes %zu run_text_total %.2f\n", derivatives,
           best[0] * 1e3, best[1] * 1e3, best[2] * 1e3, best[3] * 1e3, best[4] * 1e3, out_len,
           best[5] * 1e3);
    free(text);
}

static void bench_http_case(td_daemon_t *d, int n, int cached)
{
    int reps = n == 1 ? 400 : 12;
    char **bodies = malloc((size_t)reps * sizeof *bodies);
    for (int i = 0; i < reps; i++)
        bodies[i] = shapes_body(n, 0, cached ? 99u : 1000u + (unsigned)i + (unsigned)n);
    td_response_t r;
    if (cached) {
        td_post_json(d, "/v1/connection", bodies[0], &r);
        td_response_free(&r);
    }
    double t0 = now();
    long ok = 0;
    for (int i = 0; i < reps; i++) {
        if (td_post_json(d, "/v1/connection", bodies[i], &r) == 0 && r.status == 200)
            ok++;
        td_response_free(&r);
    }
    double dt = now() - t0;
    printf("http shapes=%d %s requests_per_second %.1f mean_ms %.2f ok %ld/%d\n", n,
           cached ? "cached" : "uncached", reps / dt, dt / reps * 1e3, ok, reps);
    for (int i = 0; i < reps; i++)
        free(bodies[i]);
    free(bodies);
}

static void bench_http(void)
{
    td_daemon_t d;
    if (td_daemon_start(&d, "--workers 2") != 0) {
        printf("http daemon_failed_to_start 1\n");
        return;
    }
    bench_http_case(&d, 1, 0);
    bench_http_case(&d, 1, 1);
    bench_http_case(&d, 10000, 0);
    bench_http_case(&d, 10000, 1);
    td_daemon_stop(&d);
}

int main(void)
{
    bench_eval();
    bench_in_process(0);
    bench_in_process(1);
    bench_http();
    return 0;
}
