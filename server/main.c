/* gaitd: HTTP/JSON geometric gait analysis of three-link swimmers.
 *
 * main wires the parts together and owns the lifecycle: configuration,
 * cache, worker pool, HTTP server, then a wait for SIGTERM/SIGINT and an
 * orderly shutdown (stop accepting, let in-flight jobs finish within the
 * grace period or cancel them, resume every suspended connection, stop the
 * HTTP server, close the database, exit 0). */
#include <malloc.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cache.h"
#include "config.h"
#include "http.h"
#include "jobs.h"
#include "log.h"
#include "metrics.h"
#include "pool.h"

int main(int argc, char **argv)
{
    srv_config_t cfg;
    char err[512];
    int rc = srv_config_load(&cfg, argc, argv, err, sizeof err);
    if (rc > 0)
        return 0;
    if (rc < 0) {
        fprintf(stderr, "gaitd: %s\n", err);
        return 2;
    }

    /* Every thread inherits this mask, so only sigwait below sees the signals. */
    sigset_t sigs;
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGTERM);
    sigaddset(&sigs, SIGINT);
    pthread_sigmask(SIG_BLOCK, &sigs, NULL);
    signal(SIGPIPE, SIG_IGN);

    /* A fixed mmap threshold: every block from 1 MiB up (request bodies,
     * big answers) is its own mapping, given back to the system when freed.
     * glibc's default threshold grows to the largest block freed, after
     * which 16 MB bodies came from the heap and kept it large for good. */
    mallopt(M_MMAP_THRESHOLD, 1 << 20);

    srv_log_start();
    srv_metrics_init();
    srv_cache_open(&cfg);
    srv_pool_hooks_t hooks = { srv_blob_store(), srv_blob_get, srv_blob_put, srv_cache_put };
    if (srv_pool_start(cfg.workers, cfg.queue, &hooks) != 0) {
        srv_log("error", "msg=\"cannot start the worker pool\"");
        srv_pool_stop(0);
        srv_cache_close();
        srv_log_stop();
        return 1;
    }
    srv_jobs_open(&cfg);
    if (srv_http_start(&cfg) != 0) {
        srv_jobs_stop();
        srv_pool_stop(0);
        srv_jobs_close();
        srv_http_stop();
        srv_cache_close();
        srv_log_stop();
        return 1;
    }
    size_t n_ep = 0;
    while (api_endpoints[n_ep])
        n_ep++;
    srv_log("info", "msg=\"listening\" host=%s port=%d http_threads=%d workers=%d queue=%d cache=\"%s\" "
            "endpoints=%zu api_key=%s version=%s",
            cfg.host, srv_http_port(), cfg.http_threads, cfg.workers, cfg.queue, cfg.cache, n_ep,
            cfg.api_key[0] ? "on" : "off", SRV_VERSION);

    int sig = 0;
    while (sigwait(&sigs, &sig) != 0) {}
    srv_log("info", "msg=\"shutting down\" signal=%d in_flight=%zu grace_ms=%ld", sig,
            srv_pool_inflight(), cfg.grace_ms);

    srv_http_quiesce();
    /* Asynchronous jobs are not waited for: their running items are
     * cancelled and the jobs recorded as interrupted. */
    srv_jobs_stop();
    srv_pool_stop(cfg.grace_ms / 1000.0);
    /* Every job is answered or cancelled and its connection resumed; let
     * those answers go out before the server stops. */
    if (!srv_http_wait_idle(5.0))
        srv_log("warn", "msg=\"some requests were still being answered at shutdown\"");
    srv_http_stop();
    srv_jobs_close();
    srv_cache_close();
    srv_log("info", "msg=\"stopped\"");
    srv_log_stop();
    return 0;
}
