/* bench_jobs: numbers only, no assertions.  A 100-item drag-ratio study of
 * POST /v1/optimal-gait (Purcell's swimmer, drag ratio 1.1 to 10, log
 * scale) through /v1/jobs against the real daemon (--workers 2, so items
 * get max(1, 2 - 1) = 1 worker):
 *  1. cold: POST to succeeded, next to the items' summed single-request
 *     times (the same 100 requests sent one at a time to a daemon without
 *     cache) divided by the job share of workers; goal within 1.2x;
 *  2. repeated: the same study again, every item a cache hit; goal < 50 ms
 *     from POST to succeeded;
 *  3. interactive POST /v1/connection (one shape, one client at a time,
 *     cache off) p99 latency idle and while a study runs; goal: during
 *     within idle + 5 ms.
 * Env: BENCH_JOB_ITEMS (100), BENCH_INTERACTIVE (200 requests per phase). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "daemon.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int env_int(const char *name, int def)
{
    const char *v = getenv(name);
    return v && atoi(v) > 0 ? atoi(v) : def;
}

static char *study_body(int n)
{
    char *b = malloc(512);
    snprintf(b, 512,
             "{\"study\": {\"endpoint\": \"/v1/optimal-gait\", \"request\": {\"model\": {\"preset\": "
             "\"purcell\"}}, \"vary\": [{\"pointer\": \"/model/drag_ratio\", \"from\": 1.1, \"to\": 10, "
             "\"count\": %d, \"scale\": \"log\"}]}}", n);
    return b;
}

/* POST the study; returns its id (malloc'd) and whether the 202 already
 * said succeeded. */
static char *post_study(const td_daemon_t *d, const char *body, int *done)
{
    td_response_t r;
    if (td_post_json(d, "/v1/jobs", body, &r) != 0 || r.status != 202) {
        fprintf(stderr, "bench_jobs: POST /v1/jobs: %ld %s\n", r.status, r.body ? r.body : "");
        td_response_free(&r);
        return NULL;
    }
    json_t *j = td_json(&r);
    td_response_free(&r);
    char *id = strdup(json_string_value(json_object_get(j, "id")));
    *done = strcmp(json_string_value(json_object_get(j, "status")), "succeeded") == 0;
    json_decref(j);
    return id;
}

static int job_done(const td_daemon_t *d, const char *id)
{
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s", id);
    td_response_t r;
    int done = -1;
    if (td_get(d, path, &r) == 0 && r.status == 200) {
        json_t *j = td_json(&r);
        const char *st = json_string_value(json_object_get(j, "status"));
        done = st && strcmp(st, "running") != 0 && strcmp(st, "queued") != 0;
        json_decref(j);
    }
    td_response_free(&r);
    return done;
}

/* Seconds from POST to a finished job (polled every 5 ms). */
static double run_study(const td_daemon_t *d, const char *body, char **id_out)
{
    double t0 = now();
    int done = 0;
    char *id = post_study(d, body, &done);
    if (!id)
        return -1;
    while (!done) {
        int s = job_done(d, id);
        if (s < 0) {
            free(id);
            return -1;
        }
        done = s;
        if (!done)
            usleep(5000);
    }
    double dt = now() - t0;
    if (id_out)
        *id_out = id;
    else
        free(id);
    return dt;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* p99 of n sequential POST /v1/connection requests (distinct shapes, so
 * with the cache off each is computed). */
static double interactive_p99(const td_daemon_t *d, int n, unsigned seed, double *median)
{
    double *lat = malloc((size_t)n * sizeof *lat);
    for (int i = 0; i < n; i++) {
        char body[160];
        seed = seed * 1103515245u + 12345u;
        snprintf(body, sizeof body, "{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[%.4f, %.4f]]}",
                 (double)(seed % 2000) / 1000.0 - 1.0, (double)((seed >> 11) % 2000) / 1000.0 - 1.0);
        td_response_t r;
        double t0 = now();
        td_post_json(d, "/v1/connection", body, &r);
        lat[i] = now() - t0;
        if (r.status != 200)
            fprintf(stderr, "bench_jobs: interactive request answered %ld\n", r.status);
        td_response_free(&r);
    }
    qsort(lat, (size_t)n, sizeof *lat, cmp_double);
    double p99 = lat[(size_t)ceil(0.99 * n) - 1];
    *median = lat[n / 2];
    free(lat);
    return p99;
}

int main(void)
{
    int n = env_int("BENCH_JOB_ITEMS", 100);
    int n_int = env_int("BENCH_INTERACTIVE", 200);
    int workers = 2, share = workers > 1 ? workers - 1 : 1;
    char *body = study_body(n);

    /* The items one at a time, no cache: their summed single-request time. */
    td_daemon_t plain;
    if (td_daemon_start(&plain, "--workers 2 --cache off --log-requests 0") != 0)
        return 1;
    double sum = 0;
    for (int i = 0; i < n; i++) {
        double t = n == 1 ? 0.0 : (double)i / (double)(n - 1);
        double dr = i == n - 1 ? 10.0 : 1.1 * pow(10.0 / 1.1, t);
        char req[160];
        snprintf(req, sizeof req, "{\"model\": {\"preset\": \"purcell\", \"drag_ratio\": %.17g}}", dr);
        td_response_t r;
        double t0 = now();
        td_post_json(&plain, "/v1/optimal-gait", req, &r);
        sum += now() - t0;
        if (r.status != 200)
            fprintf(stderr, "bench_jobs: item %d answered %ld\n", i, r.status);
        td_response_free(&r);
    }

    /* Interactive p99, idle and during a study (cache off). */
    double med_idle, med_busy;
    double p99_idle = interactive_p99(&plain, n_int, 7u, &med_idle);
    int done = 0;
    char *busy_id = post_study(&plain, body, &done);
    usleep(200000);
    double p99_busy = interactive_p99(&plain, n_int, 11u, &med_busy);
    int still_running = busy_id ? job_done(&plain, busy_id) == 0 : 0;
    if (busy_id) {
        char path[128];
        snprintf(path, sizeof path, "/v1/jobs/%s", busy_id);
        td_response_t r;
        td_request(&plain, "DELETE", path, NULL, NULL, &r);
        td_response_free(&r);
        free(busy_id);
    }
    double waited = td_metric(&plain, "gaitd_tasks_waited_total");
    td_daemon_stop(&plain);

    /* Cold and repeated study, cache on. */
    td_daemon_t d;
    if (td_daemon_start(&d, "--workers 2 --log-requests 0") != 0)
        return 1;
    double cold = run_study(&d, body, NULL);
    double rep = run_study(&d, body, NULL);
    double hits = td_metric(&d, "gaitd_job_items_cached_total");
    td_daemon_stop(&d);

    double ideal = sum / share;
    printf("jobs_study items=%d workers=%d job_share=%d\n", n, workers, share);
    printf("jobs_single_requests_sum_s %.3f (mean %.1f ms per item)\n", sum, 1e3 * sum / n);
    printf("jobs_study_cold_s %.3f  ratio to sum/share %.3f  goal <= 1.2\n", cold, cold / ideal);
    printf("jobs_study_repeated_ms %.2f  items from cache %.0f of %d  goal < 50 ms\n", 1e3 * rep, hits, n);
    printf("jobs_interactive_connection_p99_ms idle %.2f  during study %.2f  (medians %.2f, %.2f; "
           "study still running after: %s; interactive waits for a worker: %.0f)  goal during <= idle + 5 ms"
           " = %.2f\n",
           1e3 * p99_idle, 1e3 * p99_busy, 1e3 * med_idle, 1e3 * med_busy, still_running ? "yes" : "no",
           waited, 1e3 * p99_idle + 5);
    free(body);
    return 0;
}
