/* metrics: lock-free counters for /metrics (Prometheus text format 0.0.4):
 * requests by endpoint and status, a latency histogram per endpoint, queue
 * depth, cache hits/misses/evictions/errors. */
#ifndef SRV_METRICS_H
#define SRV_METRICS_H

#include <stddef.h>

#include "api.h"

/* Route labels beyond the api endpoints (indexes after api_endpoints[]). */
enum { SRV_ROUTE_HEALTHZ = 0, SRV_ROUTE_METRICS, SRV_ROUTE_OPENAPI, SRV_ROUTE_OTHER, SRV_ROUTE_JOBS,
       SRV_ROUTE_N_EXTRA };

typedef enum {
    SRV_CTR_CACHE_HITS = 0,      /* answers served from the cache (memory or SQLite) */
    SRV_CTR_CACHE_MISSES,
    SRV_CTR_CACHE_STORES,
    SRV_CTR_CACHE_EVICTIONS,
    SRV_CTR_CACHE_ERRORS,        /* SQLite failures survived (degraded to no cache) */
    SRV_CTR_FRONT_HITS,          /* of the hits, those from the in-memory front */
    SRV_CTR_JOBS_SUBMITTED,
    SRV_CTR_JOBS_REJECTED,       /* queue full (503) */
    SRV_CTR_JOBS_EXPIRED,        /* answered 504: by the deadline timer or a worker past it */
    SRV_CTR_JOBS_CANCELLED,      /* cancelled at shutdown */
    SRV_CTR_JOBS_LATE_DROPPED,   /* results that arrived after their 504 */
    SRV_CTR_BLOB_HITS,
    SRV_CTR_BLOB_MISSES,
    SRV_CTR_CACHE_BUSY,          /* of the errors, SQLite locks held past the busy timeout */
    SRV_CTR_CACHE_CHECKSUM_FAILURES, /* cache rows whose stored SHA-256 did not match (misses) */
    SRV_CTR_CACHE_RECOVERIES,    /* degraded cache reopened by a retry */
    SRV_CTR_TASKS_WAITED,        /* interactive computations that found every worker busy */
    SRV_CTR_JOB_ITEMS_COMPUTED,  /* items of asynchronous jobs run by a worker */
    SRV_CTR_JOB_ITEMS_CACHED,    /* items of asynchronous jobs answered from the cache */
    SRV_CTR_GZIP_COMPRESSIONS,   /* answers compressed for Content-Encoding: gzip (once each when cached) */
    SRV_CTR_COMPUTATIONS,        /* jobs a worker started computing (interactive and items) */
    SRV_CTR_REQUESTS_COALESCED,  /* requests that waited for an identical one's computation */
    SRV_CTR_N
} srv_counter_t;

typedef enum { SRV_GAUGE_QUEUE_DEPTH = 0, SRV_GAUGE_JOBS_RUNNING, SRV_GAUGE_SUSPENDED,
               SRV_GAUGE_CACHE_BYTES, SRV_GAUGE_CACHE_DEGRADED, SRV_GAUGE_N } srv_gauge_t;

void srv_metrics_init(void);
/* Route index: 0..n-1 for api_endpoints[i], n + SRV_ROUTE_* for the others. */
size_t srv_metrics_route_api(const api_endpoint_t *ep);
size_t srv_metrics_route_extra(int which);
void srv_metrics_request(size_t route, int status, double seconds);
void srv_metrics_inc(srv_counter_t c);
void srv_metrics_add_gauge(srv_gauge_t g, long delta);
void srv_metrics_set_gauge(srv_gauge_t g, long value);
long srv_metrics_gauge(srv_gauge_t g);
unsigned long srv_metrics_counter(srv_counter_t c);
/* Computations stopped before their end (or dropped from the queue), by
 * cause: gaitd_cancellations_total{cause="..."}. */
typedef enum { SRV_CANCEL_CLIENT_GONE = 0, SRV_CANCEL_SHUTDOWN, SRV_CANCEL_DEADLINE,
               SRV_CANCEL_N } srv_cancel_cause_t;
void srv_metrics_cancel(srv_cancel_cause_t cause);
unsigned long srv_metrics_cancellations(srv_cancel_cause_t cause);

/* Connections and requests the server refused for their shape, by reason:
 * gaitd_connections_closed_total{reason="..."} (the sweeper's deadlines) and
 * gaitd_requests_refused_total{reason="..."} (strict HTTP, document size). */
typedef enum { SRV_CLOSE_HEADER_DEADLINE = 0, SRV_CLOSE_BODY_RATE, SRV_CLOSE_SEND_STALLED, SRV_CLOSE_N } srv_close_reason_t;
void srv_metrics_conn_closed(srv_close_reason_t reason);
typedef enum { SRV_REFUSE_BAD_FRAMING = 0, SRV_REFUSE_NO_HOST, SRV_REFUSE_TOO_MANY_VALUES,
               SRV_REFUSE_N } srv_refuse_reason_t;
void srv_metrics_refused(srv_refuse_reason_t reason);

/* The whole text exposition (malloc'd, NUL-terminated). */
char *srv_metrics_render(size_t *len);

#endif
