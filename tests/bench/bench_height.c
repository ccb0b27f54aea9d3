/* bench_height: numbers only (make bench).  A 101 x 101 grid of all three
 * height functions in the middle frame; the minimum-perturbation field on
 * its default grid (41 x 41 on +-2.5) from cold; a cached repeat (the
 * field restored from its store blob, as api/frame.c does on a hit), and
 * api_frame_resolve itself, cold and cached, over a one-slot store.
 * Then POST /v1/height-functions 201 x 201, three components, middle frame,
 * no zero level (a 2.5 MB answer): in process, thread CPU time of the grid
 * and of the whole answer text; over HTTP against the real daemon, the
 * median wall time cold (--cache off; with the daemon's CPU time per cold
 * request, summed over its threads) and as a cache hit, next to the goals
 * (20 ms and 5 ms). */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>

#include <string.h>
#include <time.h>

#include "api.h"
#include "daemon.h"

#include "frame.h"
#include "height.h"
#include "minpert.h"
#include "budget.h"

/* A one-slot in-process store standing in for the daemon's (memory first). */
typedef struct {
    char key[4096];
    void *data;
    size_t len;
} slot_t;

static int slot_get(void *store, const char *key, void **data, size_t *len)
{
    slot_t *s = store;
    if (!s->data || strcmp(s->key, key) != 0)
        return 0;
    *data = malloc(s->len);
    if (!*data)
        return 0;
    memcpy(*data, s->data, s->len);
    *len = s->len;
    return 1;
}

static void slot_put(void *store, const char *key, const void *data, size_t len)
{
    slot_t *s = store;
    free(s->data);
    s->data = malloc(len);
    if (!s->data)
        return;
    memcpy(s->data, data, len);
    s->len = len;
    snprintf(s->key, sizeof s->key, "%s", key);
}

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};

static const char *const big_body =
    "{\"model\":{\"preset\":\"purcell\"},\"grid\":{\"phi1\":{\"from\":-2.5,\"to\":2.5,"
    "\"count\":201},\"phi2\":{\"from\":-2.5,\"to\":2.5,\"count\":201}},"
    "\"components\":[\"x\",\"y\",\"theta\"],\"zero_level\":false}";
extern const api_endpoint_t api_height_functions_endpoint;

static double thread_cpu(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Thread CPU time of the grid alone and of run_text (grid + answer text). */
static void bench_big_in_process(void)
{
    const api_endpoint_t *ep = &api_height_functions_endpoint;
    json_error_t je;
    json_t *body = json_loads(big_body, 0, &je), *canon = NULL;
    api_error_t e;
    api_error_init(&e);
    void *req = body ? ep->parse(body, &canon, &e) : NULL;
    if (!req) {
        printf("height_functions_201 in_process: parse failed\n");
        json_decref(body);
        return;
    }
    gd_axis_t ax[2] = {{-2.5, 2.5, 201}, {-2.5, 2.5, 201}};
    gd_error_t err;
    gd_error_init(&err);
    enum { REPS = 7 };
    double grid[REPS], total[REPS];
    size_t len = 0;
    for (int r = 0; r < REPS; r++) {
        gd_height_grid_t g;
        double t0 = thread_cpu();
        if (gd_height_grid(&purcell, NULL, ax, 7, NULL, &g, &err) != GD_OK)
            return;
        grid[r] = thread_cpu() - t0;
        gd_height_grid_free(&g);
        api_ctx_t ctx = {0};
        t0 = thread_cpu();
        char *text = ep->run_text(req, &ctx, &len, &e);
        total[r] = thread_cpu() - t0;
        free(text);
    }
    double mg = median(grid, REPS), mt = median(total, REPS);
    printf("height_functions_201x201x3_middle in_process_cpu_ms grid %.2f encode %.2f "
           "run_text_total %.2f answer_bytes %zu\n", 1e3 * mg, 1e3 * (mt - mg), 1e3 * mt, len);
    json_decref(canon);
    json_decref(body);
    ep->free_req(req);
}

/* Median wall time of n POSTs of the big request; *bytes the answer size. */
static double http_median(td_daemon_t *d, int n, size_t *bytes, int *ok)
{
    double t[16];
    *ok = 0;
    for (int i = 0; i < n && i < 16; i++) {
        td_response_t r;
        struct timespec a, b;
        clock_gettime(CLOCK_MONOTONIC, &a);
        int rc = td_post_json(d, "/v1/height-functions", big_body, &r);
        clock_gettime(CLOCK_MONOTONIC, &b);
        t[i] = (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
        if (rc == 0 && r.status == 200) {
            (*ok)++;
            *bytes = r.body_len;
        }
        td_response_free(&r);
    }
    return median(t, n < 16 ? n : 16);
}

/* CPU seconds the daemon's threads have run (the first field of each
 * thread's /proc schedstat, in ns): its cost per request, which other load
 * on the machine inflates far less than wall time. */
static double daemon_cpu(const td_daemon_t *d)
{
    char dir[64];
    snprintf(dir, sizeof dir, "/proc/%d/task", (int)d->pid);
    DIR *dp = opendir(dir);
    double ns = 0;
    struct dirent *e;
    while (dp && (e = readdir(dp)) != NULL) {
        if (e->d_name[0] == '.')
            continue;
        char path[sizeof dir + sizeof e->d_name + 16];
        snprintf(path, sizeof path, "%s/%s/schedstat", dir, e->d_name);
        FILE *f = fopen(path, "r");
        unsigned long long run = 0;
        if (f && fscanf(f, "%llu", &run) == 1)
            ns += (double)run;
        if (f)
            fclose(f);
    }
    if (dp)
        closedir(dp);
    return 1e-9 * ns;
}

static void bench_big_http(void)
{
    td_daemon_t d;
    size_t bytes = 0;
    int ok = 0;
    if (td_daemon_start(&d, "--workers 2 --cache off --log-requests 0") == 0) {
        double c0 = daemon_cpu(&d);
        double cold = http_median(&d, 9, &bytes, &ok);
        double cpu = (daemon_cpu(&d) - c0) / 9;
        printf("height_functions_201x201x3_middle http cold_ms %.1f goal_ms 20 daemon_cpu_ms %.1f "
               "bytes %zu ok %d/9\n", 1e3 * cold, 1e3 * cpu, bytes, ok);
        td_daemon_stop(&d);
    }
    if (td_daemon_start(&d, "--workers 2 --cache :memory: --log-requests 0") == 0) {
        http_median(&d, 1, &bytes, &ok); /* computes and stores */
        double hit = http_median(&d, 9, &bytes, &ok);
        printf("height_functions_201x201x3_middle http hit_ms %.1f goal_ms 5 bytes %zu ok %d/9\n",
               1e3 * hit, bytes, ok);
        td_daemon_stop(&d);
    }
}

int main(void)
{
    gd_error_t err;
    gd_error_init(&err);
    gd_axis_t ax[2] = {{-2.5, 2.5, 101}, {-2.5, 2.5, 101}};
    enum { REPS = 5 };
    double best = 1e9;
    for (int r = 0; r < REPS; r++) {
        gd_height_grid_t g;
        double t0 = gd_clock_now();
        if (gd_height_grid(&purcell, NULL, ax, 7, NULL, &g, &err) != GD_OK)
            return 1;
        double t = gd_clock_now() - t0;
        best = t < best ? t : best;
        gd_height_grid_free(&g);
    }
    printf("height_grid_101x101_3comp_middle_ms %.3f\n", 1e3 * best);

    double reg[2][2] = {{-2.5, 2.5}, {-2.5, 2.5}};
    gd_minpert_field_t *f = NULL;
    double t0 = gd_clock_now();
    if (gd_minpert_solve(&purcell, (const double (*)[2])reg, 41, NULL, &f, &err) != GD_OK)
        return 1;
    printf("minpert_field_41_cold_ms %.3f\n", 1e3 * (gd_clock_now() - t0));
    void *blob;
    size_t len;
    if (gd_minpert_to_blob(f, &blob, &len, &err) != GD_OK)
        return 1;
    best = 1e9;
    for (int r = 0; r < REPS; r++) {
        gd_minpert_field_t *g = NULL;
        t0 = gd_clock_now();
        if (gd_minpert_from_blob(blob, len, &g, &err) != GD_OK)
            return 1;
        double t = gd_clock_now() - t0;
        best = t < best ? t : best;
        gd_minpert_free(g);
    }
    printf("minpert_field_41_cached_ms %.3f\n", 1e3 * best);
    printf("minpert_blob_bytes %zu\n", len);

    /* the api path: api_frame_resolve from cold (solve + store) and warm */
    slot_t slot = {{0}, NULL, 0};
    api_ctx_t ctx = {.store = &slot, .blob_get = slot_get, .blob_put = slot_put};
    api_frame_req_t req = {.name = API_FRAME_MINIMUM_PERTURBATION,
                           .region = {{-2.5, 2.5}, {-2.5, 2.5}}, .grid = 41};
    api_error_t aerr;
    api_error_init(&aerr);
    for (int r = 0; r < 2; r++) {
        api_frame_t fr;
        t0 = gd_clock_now();
        if (!api_frame_resolve(&req, &purcell, &ctx, &fr, &aerr))
            return 1;
        printf("api_frame_resolve_minpert_%s_ms %.3f\n", r == 0 ? "cold" : "cached",
               1e3 * (gd_clock_now() - t0));
        api_frame_release(&fr);
    }
    free(slot.data);
    free(blob);
    gd_minpert_free(f);
    bench_big_in_process();
    bench_big_http();
    return 0;
}
