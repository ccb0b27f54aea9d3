/* config: the daemon's settings from flags and environment variables (a flag
 * wins over its variable, a variable over the default).  `gaitd --help`
 * prints the same table. */
#ifndef SRV_CONFIG_H
#define SRV_CONFIG_H

#include <stddef.h>
#include <stdio.h>

#define SRV_VERSION "0.1.0"

typedef struct {
    char host[256];
    int port;
    int http_threads;
    int workers;
    int queue;
    char cache[1024];        /* file path, ":memory:" or "off" */
    double cache_max_mb;
    long max_body;           /* bytes */
    long deadline_ms;
    char cors_origins[1024]; /* comma list, "*" or "" (none) */
    char api_key[256];       /* "" = no key */
    long grace_ms;           /* shutdown grace period for in-flight jobs */
    double blob_mem_mb;      /* memory part of the blob store */
    double front_mem_mb;     /* in-memory front of the answer cache */
    int log_requests;        /* one line per request on stderr */
    int per_ip_connections;  /* connections one client address may hold (0 = no limit) */
    int max_connections;     /* connections in all (lowered to fit the file limit) */
    long header_timeout_ms;  /* from connect (or the previous answer) to the end of the headers */
    long send_timeout_ms;    /* an answer the client reads none of, this long: the connection is closed */
    double min_body_rate;    /* bytes/s a body must average once header_timeout_ms has passed */
    long max_json_values;    /* arrays, objects and list elements a body may hold */
    char jobs_db[1024];      /* asynchronous jobs: SQLite file, ":memory:", "" = default */
    int jobs_workers;        /* workers job items may use; 0 = max(1, workers - 1) */
    long jobs_ttl_s;         /* finished jobs are deleted this long after they end */
    int jobs_max;            /* queued or running jobs at once (503 beyond) */
    long jobs_max_items;     /* items of one job (422 beyond) */
} srv_config_t;

/* Returns 0 when the daemon should run, 1 when --help/--version was printed
 * (exit 0), -1 on a bad flag or value (message in err, exit 2). */
int srv_config_load(srv_config_t *cfg, int argc, char **argv, char *err, size_t errlen);
void srv_config_usage(FILE *out);

#endif
