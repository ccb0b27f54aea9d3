/* metrics: fixed-size tables of atomic counters; rendering walks them.  The
 * hot path is a few relaxed atomic adds, no lock. */
#include "metrics.h"

#include "frame.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_ROUTES 64
static const int status_codes[] = { 200, 202, 204, 304, 400, 401, 404, 405, 413, 415, 422,
                                    431, 500, 503, 504, 0 /* other */ };
#define N_STATUS (sizeof status_codes / sizeof status_codes[0])
static const double buckets[] = { 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
                                  0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30 };
#define N_BUCKETS (sizeof buckets / sizeof buckets[0])

static size_t n_api;
/* The counters of the request path in shards: each thread adds to its own
 * (threads take shards in turn), so that HTTP threads counting at once do
 * not pass the same cache lines back and forth; a reading sums them. */
#define N_SHARDS 16
typedef struct {
    unsigned long req_count[MAX_ROUTES][N_STATUS];
    unsigned long hist[MAX_ROUTES][N_BUCKETS + 1];
    unsigned long hist_sum_us[MAX_ROUTES];
    unsigned long counters[SRV_CTR_N];
} __attribute__((aligned(64))) shard_t;
static shard_t shards[N_SHARDS];
static unsigned n_threads_seen;        /* atomic */

static shard_t *my_shard(void)
{
    static __thread shard_t *mine;
    if (!mine)
        mine = &shards[__atomic_fetch_add(&n_threads_seen, 1, __ATOMIC_RELAXED) % N_SHARDS];
    return mine;
}

#define SUM_SHARDS(field)                                                                          \
    ({                                                                                             \
        unsigned long sum_ = 0;                                                                    \
        for (int k_ = 0; k_ < N_SHARDS; k_++)                                                      \
            sum_ += __atomic_load_n(&shards[k_].field, __ATOMIC_RELAXED);                          \
        sum_;                                                                                      \
    })
static long gauges[SRV_GAUGE_N];

static const char *const counter_names[SRV_CTR_N][2] = {
    { "gaitd_cache_hits_total", "answers served from the cache (memory front or SQLite)" },
    { "gaitd_cache_misses_total", "cache lookups that found nothing (or cache off/degraded)" },
    { "gaitd_cache_stores_total", "answers committed to the SQLite cache" },
    { "gaitd_cache_evictions_total", "answers evicted from the SQLite cache by the size cap" },
    { "gaitd_cache_errors_total", "SQLite cache failures survived by computing without cache" },
    { "gaitd_cache_front_hits_total", "cache hits answered from the in-memory front" },
    { "gaitd_jobs_submitted_total", "jobs handed to the worker pool" },
    { "gaitd_jobs_rejected_total", "jobs refused because the queue was full (503)" },
    { "gaitd_jobs_expired_total", "jobs answered 504 because their deadline passed (timer or worker)" },
    { "gaitd_jobs_cancelled_total", "jobs cancelled at shutdown (503)" },
    { "gaitd_jobs_late_results_dropped_total", "results that arrived after their job's 504" },
    { "gaitd_blob_hits_total", "shared intermediate results found in the blob store" },
    { "gaitd_blob_misses_total", "shared intermediate results not found in the blob store" },
    { "gaitd_cache_busy_total", "cache operations skipped because another process held the SQLite lock past the busy timeout (also in gaitd_cache_errors_total)" },
    { "gaitd_cache_checksum_failures_total", "cache rows (answers or blobs) whose stored SHA-256 did not match; served as misses and recomputed" },
    { "gaitd_cache_recoveries_total", "times a degraded cache was reopened by its retry" },
    { "gaitd_tasks_waited_total", "interactive computations queued because every worker was busy" },
    { "gaitd_job_items_computed_total", "items of asynchronous jobs (/v1/jobs) computed by a worker" },
    { "gaitd_job_items_cached_total", "items of asynchronous jobs (/v1/jobs) answered from the cache" },
    { "gaitd_gzip_compressions_total", "answers compressed for Content-Encoding: gzip (a cached answer's gzip form is made once and stored)" },
    { "gaitd_computations_total", "computations a worker started (interactive requests and items of asynchronous jobs)" },
    { "gaitd_requests_coalesced_total", "requests answered by an identical request's computation already queued or running (single flight) instead of their own" },
};
static const char *const gauge_names[SRV_GAUGE_N][2] = {
    { "gaitd_queue_depth", "jobs waiting in the queue" },
    { "gaitd_jobs_running", "jobs a worker is computing" },
    { "gaitd_connections_suspended", "connections waiting for a worker" },
    { "gaitd_cache_bytes", "bytes of answers in the SQLite cache (last known)" },
    { "gaitd_cache_degraded", "1 when the SQLite cache failed and the daemon runs without it" },
};

static unsigned long cancellations[SRV_CANCEL_N];
static const char *const cancel_causes[SRV_CANCEL_N] = { "client_gone", "shutdown", "deadline" };
static unsigned long conns_closed[SRV_CLOSE_N];
static const char *const close_reasons[SRV_CLOSE_N] = { "header_deadline", "body_rate",
                                                          "send_stalled" };
static unsigned long refused[SRV_REFUSE_N];
static const char *const refuse_reasons[SRV_REFUSE_N] = { "bad_framing", "no_host",
                                                          "too_many_values" };

void srv_metrics_cancel(srv_cancel_cause_t c) { __atomic_fetch_add(&cancellations[c], 1, __ATOMIC_RELAXED); }
unsigned long srv_metrics_cancellations(srv_cancel_cause_t c)
{
    return __atomic_load_n(&cancellations[c], __ATOMIC_RELAXED);
}
void srv_metrics_conn_closed(srv_close_reason_t r) { __atomic_fetch_add(&conns_closed[r], 1, __ATOMIC_RELAXED); }
void srv_metrics_refused(srv_refuse_reason_t r) { __atomic_fetch_add(&refused[r], 1, __ATOMIC_RELAXED); }

void srv_metrics_init(void)
{
    n_api = 0;
    while (api_endpoints[n_api])
        n_api++;
    if (n_api + SRV_ROUTE_N_EXTRA > MAX_ROUTES)
        n_api = MAX_ROUTES - SRV_ROUTE_N_EXTRA;
}

size_t srv_metrics_route_api(const api_endpoint_t *ep)
{
    for (size_t i = 0; i < n_api; i++)
        if (api_endpoints[i] == ep)
            return i;
    return n_api + SRV_ROUTE_OTHER;
}

size_t srv_metrics_route_extra(int which) { return n_api + (size_t)which; }

static const char *route_name(size_t r)
{
    static const char *const extra[SRV_ROUTE_N_EXTRA] = { "healthz", "metrics", "openapi", "other",
                                                                     "jobs" };
    if (r < n_api)
        return api_endpoints[r]->name;
    return extra[r - n_api];
}

void srv_metrics_request(size_t route, int status, double seconds)
{
    if (route >= n_api + SRV_ROUTE_N_EXTRA)
        route = n_api + SRV_ROUTE_OTHER;
    size_t s = N_STATUS - 1;
    for (size_t i = 0; i + 1 < N_STATUS; i++)
        if (status_codes[i] == status)
            s = i;
    shard_t *sh = my_shard();
    __atomic_fetch_add(&sh->req_count[route][s], 1, __ATOMIC_RELAXED);
    size_t b = 0;
    while (b < N_BUCKETS && seconds > buckets[b])
        b++;
    __atomic_fetch_add(&sh->hist[route][b], 1, __ATOMIC_RELAXED);
    __atomic_fetch_add(&sh->hist_sum_us[route], (unsigned long)(seconds * 1e6 + 0.5), __ATOMIC_RELAXED);
}

void srv_metrics_inc(srv_counter_t c) { __atomic_fetch_add(&my_shard()->counters[c], 1, __ATOMIC_RELAXED); }
void srv_metrics_add_gauge(srv_gauge_t g, long d) { __atomic_fetch_add(&gauges[g], d, __ATOMIC_RELAXED); }
void srv_metrics_set_gauge(srv_gauge_t g, long v) { __atomic_store_n(&gauges[g], v, __ATOMIC_RELAXED); }
long srv_metrics_gauge(srv_gauge_t g) { return __atomic_load_n(&gauges[g], __ATOMIC_RELAXED); }
unsigned long srv_metrics_counter(srv_counter_t c) { return SUM_SHARDS(counters[c]); }

typedef struct {
    char *p;
    size_t len, cap;
    int oom;
} sbuf_t;

static void sb_printf(sbuf_t *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void sb_printf(sbuf_t *b, const char *fmt, ...)
{
    if (b->oom)
        return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(b->p + b->len, b->cap - b->len, fmt, ap);
        va_end(ap);
        if (n >= 0 && (size_t)n < b->cap - b->len) {
            b->len += (size_t)n;
            return;
        }
        size_t cap = b->cap * 2 + (size_t)(n > 0 ? n : 0);
        char *np = realloc(b->p, cap);
        if (!np) {
            b->oom = 1;
            return;
        }
        b->p = np;
        b->cap = cap;
    }
}

char *srv_metrics_render(size_t *len)
{
    sbuf_t b = { malloc(8192), 0, 8192, 0 };
    if (!b.p)
        return NULL;
    b.p[0] = '\0';
    size_t nr = n_api + SRV_ROUTE_N_EXTRA;
    sb_printf(&b, "# HELP gaitd_requests_total HTTP requests answered, by endpoint and status.\n"
                  "# TYPE gaitd_requests_total counter\n");
    for (size_t r = 0; r < nr; r++)
        for (size_t s = 0; s < N_STATUS; s++) {
            unsigned long v = SUM_SHARDS(req_count[r][s]);
            if (!v)
                continue;
            if (status_codes[s])
                sb_printf(&b, "gaitd_requests_total{endpoint=\"%s\",status=\"%d\"} %lu\n",
                          route_name(r), status_codes[s], v);
            else
                sb_printf(&b, "gaitd_requests_total{endpoint=\"%s\",status=\"other\"} %lu\n",
                          route_name(r), v);
        }
    sb_printf(&b, "# HELP gaitd_request_duration_seconds Time from request headers to answer queued.\n"
                  "# TYPE gaitd_request_duration_seconds histogram\n");
    for (size_t r = 0; r < nr; r++) {
        unsigned long cum = 0;
        for (size_t k = 0; k <= N_BUCKETS; k++)
            cum += SUM_SHARDS(hist[r][k]);
        if (!cum)
            continue;
        unsigned long run = 0;
        for (size_t k = 0; k < N_BUCKETS; k++) {
            run += SUM_SHARDS(hist[r][k]);
            sb_printf(&b, "gaitd_request_duration_seconds_bucket{endpoint=\"%s\",le=\"%g\"} %lu\n",
                      route_name(r), buckets[k], run);
        }
        sb_printf(&b, "gaitd_request_duration_seconds_bucket{endpoint=\"%s\",le=\"+Inf\"} %lu\n",
                  route_name(r), cum);
        sb_printf(&b, "gaitd_request_duration_seconds_sum{endpoint=\"%s\"} %.6f\n", route_name(r),
                  SUM_SHARDS(hist_sum_us[r]) * 1e-6);
        sb_printf(&b, "gaitd_request_duration_seconds_count{endpoint=\"%s\"} %lu\n", route_name(r), cum);
    }
    for (int c = 0; c < SRV_CTR_N; c++)
        sb_printf(&b, "# HELP %s %s.\n# TYPE %s counter\n%s %lu\n", counter_names[c][0],
                  counter_names[c][1], counter_names[c][0], counter_names[c][0],
                  srv_metrics_counter((srv_counter_t)c));
    sb_printf(&b, "# HELP gaitd_minpert_fields_solved_total Minimum-perturbation fields solved (not found in the blob store).\n"
                  "# TYPE gaitd_minpert_fields_solved_total counter\ngaitd_minpert_fields_solved_total %lu\n"
                  "# HELP gaitd_minpert_fields_shared_total Requests that waited for another request's solve of the same minimum-perturbation field instead of solving it.\n"
                  "# TYPE gaitd_minpert_fields_shared_total counter\ngaitd_minpert_fields_shared_total %lu\n",
              api_frame_fields_solved(), api_frame_fields_shared());
    for (int g = 0; g < SRV_GAUGE_N; g++)
        sb_printf(&b, "# HELP %s %s.\n# TYPE %s gauge\n%s %ld\n", gauge_names[g][0],
                  gauge_names[g][1], gauge_names[g][0], gauge_names[g][0],
                  srv_metrics_gauge((srv_gauge_t)g));
    sb_printf(&b, "# HELP gaitd_cancellations_total Computations stopped or dropped before their end, by cause.\n"
                  "# TYPE gaitd_cancellations_total counter\n");
    for (int c = 0; c < SRV_CANCEL_N; c++)
        sb_printf(&b, "gaitd_cancellations_total{cause=\"%s\"} %lu\n", cancel_causes[c],
                  srv_metrics_cancellations((srv_cancel_cause_t)c));
    sb_printf(&b, "# HELP gaitd_connections_closed_total Connections shut down for not sending their request in time, by reason.\n"
                  "# TYPE gaitd_connections_closed_total counter\n");
    for (int r = 0; r < SRV_CLOSE_N; r++)
        sb_printf(&b, "gaitd_connections_closed_total{reason=\"%s\"} %lu\n", close_reasons[r],
                  __atomic_load_n(&conns_closed[r], __ATOMIC_RELAXED));
    sb_printf(&b, "# HELP gaitd_requests_refused_total Requests refused for their framing or size before parsing, by reason.\n"
                  "# TYPE gaitd_requests_refused_total counter\n");
    for (int r = 0; r < SRV_REFUSE_N; r++)
        sb_printf(&b, "gaitd_requests_refused_total{reason=\"%s\"} %lu\n", refuse_reasons[r],
                  __atomic_load_n(&refused[r], __ATOMIC_RELAXED));
    if (b.oom) {
        free(b.p);
        return NULL;
    }
    *len = b.len;
    return b.p;
}
