/* config: flags, environment variables and defaults, in one table so that
 * parsing, validation and --help cannot drift apart. */
#include "config.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum { OPT_STR, OPT_INT, OPT_LONG, OPT_DBL, OPT_BOOL } opt_kind_t;

typedef struct {
    const char *flag;        /* without the leading "--" */
    const char *env;
    const char *def;         /* default as text (also what --help shows) */
    opt_kind_t kind;
    size_t offset;
    size_t size;             /* for strings */
    double lo, hi;           /* numeric range */
    const char *help;
} opt_t;

#define OFF(f) offsetof(srv_config_t, f)
#define SZ(f) sizeof(((srv_config_t *)0)->f)

static const opt_t opts[] = {
    { "host", "GAITD_HOST", "127.0.0.1", OPT_STR, OFF(host), SZ(host), 0, 0,
      "address to listen on (IPv4 or IPv6 literal, or a host name)" },
    { "port", "GAITD_PORT", "8080", OPT_INT, OFF(port), 0, 0, 65535,
      "TCP port (0 picks a free one)" },
    { "http-threads", "GAITD_HTTP_THREADS", "2", OPT_INT, OFF(http_threads), 0, 1, 256,
      "libmicrohttpd threads (epoll thread pool) reading requests and answering cache hits" },
    { "workers", "GAITD_WORKERS", "2", OPT_INT, OFF(workers), 0, 1, 256,
      "worker threads that run computations" },
    { "queue", "GAITD_QUEUE", "64", OPT_INT, OFF(queue), 0, 1, 100000,
      "bounded job queue length; a full queue answers 503 with Retry-After" },
    { "cache", "GAITD_CACHE", ":memory:", OPT_STR, OFF(cache), SZ(cache), 0, 0,
      "answer cache: a SQLite file path, :memory: (one shared in-memory db) or off" },
    { "cache-max-mb", "GAITD_CACHE_MAX_MB", "256", OPT_DBL, OFF(cache_max_mb), 0, 0.01, 1e7,
      "size cap of the SQLite cache; least recently used answers are evicted" },
    { "max-body", "GAITD_MAX_BODY", "16777216", OPT_LONG, OFF(max_body), 0, 16, 1073741824.0,
      "largest accepted request body in bytes (413 above)" },
    { "deadline-ms", "GAITD_DEADLINE_MS", "30000", OPT_LONG, OFF(deadline_ms), 0, 1, 86400000.0,
      "per-job deadline from submission; an overdue job answers 504" },
    { "cors-origins", "GAITD_CORS_ORIGINS", "", OPT_STR, OFF(cors_origins), SZ(cors_origins), 0, 0,
      "comma-separated allowed browser origins, or * (default: none)" },
    { "api-key", "GAITD_API_KEY", "", OPT_STR, OFF(api_key), SZ(api_key), 0, 0,
      "when set, /v1 requests need Authorization: Bearer KEY or X-API-Key: KEY" },
    { "grace-ms", "GAITD_GRACE_MS", "10000", OPT_LONG, OFF(grace_ms), 0, 0, 3600000.0,
      "on SIGTERM/SIGINT, how long in-flight jobs may finish before they are cancelled" },
    { "blob-mem-mb", "GAITD_BLOB_MEM_MB", "64", OPT_DBL, OFF(blob_mem_mb), 0, 0, 1e6,
      "memory part of the store for shared intermediate results (then SQLite)" },
    { "front-mem-mb", "GAITD_FRONT_MEM_MB", "32", OPT_DBL, OFF(front_mem_mb), 0, 0, 1e6,
      "in-memory front of the answer cache (0 disables it)" },
    { "log-requests", "GAITD_LOG_REQUESTS", "1", OPT_BOOL, OFF(log_requests), 0, 0, 1,
      "one structured log line per request on stderr (1 or 0)" },
    { "per-ip-connections", "GAITD_PER_IP_CONNECTIONS", "256", OPT_INT, OFF(per_ip_connections), 0,
      0, 1000000, "connections one client address may hold at once (0: no limit); more are closed at accept" },
    { "max-connections", "GAITD_MAX_CONNECTIONS", "4096", OPT_INT, OFF(max_connections), 0, 16,
      1000000, "connections in all (lowered, with a warning, to fit the process's file limit)" },
    { "header-timeout-ms", "GAITD_HEADER_TIMEOUT_MS", "10000", OPT_LONG, OFF(header_timeout_ms), 0,
      100, 3600000.0, "time from connecting (or from the previous answer) to the end of the request headers; "
      "later bytes do not extend it" },
    { "send-timeout-ms", "GAITD_SEND_TIMEOUT_MS", "60000", OPT_LONG, OFF(send_timeout_ms), 0, 100,
      86400000.0, "time an answer may wait on a client that reads none of it (its socket's unsent bytes "
      "unchanged) before the connection is closed" },
    { "min-body-rate", "GAITD_MIN_BODY_RATE", "1024", OPT_DBL, OFF(min_body_rate), 0, 0, 1e12,
      "bytes per second a request body must average, judged from header-timeout-ms after its headers" },
    { "max-json-values", "GAITD_MAX_JSON_VALUES", "400000", OPT_LONG, OFF(max_json_values), 0, 16,
      1e9, "JSON values (arrays, objects, list elements) a body may hold; counted as it arrives (413 above)" },
    { "jobs-db", "GAITD_JOBS_DB", "", OPT_STR, OFF(jobs_db), SZ(jobs_db), 0, 0,
      "where asynchronous jobs (/v1/jobs) live: a SQLite file or :memory: (default: the cache "
      "file when --cache is a file, else :memory:)" },
    { "jobs-workers", "GAITD_JOBS_WORKERS", "0", OPT_INT, OFF(jobs_workers), 0, 0, 256,
      "workers the items of asynchronous jobs may use at once (0: max(1, workers - 1))" },
    { "jobs-ttl-s", "GAITD_JOBS_TTL_S", "604800", OPT_LONG, OFF(jobs_ttl_s), 0, 1, 3.1536e8,
      "seconds a finished job and its results are kept after it ends" },
    { "jobs-max", "GAITD_JOBS_MAX", "16", OPT_INT, OFF(jobs_max), 0, 1, 100000,
      "queued or running asynchronous jobs at once; one more is refused 503" },
    { "jobs-max-items", "GAITD_JOBS_MAX_ITEMS", "10000", OPT_LONG, OFF(jobs_max_items), 0, 1, 1e6,
      "items (combinations) of one job; a larger study is refused 422" },
};
#define N_OPTS (sizeof opts / sizeof opts[0])

static int set_value(srv_config_t *cfg, const opt_t *o, const char *val, const char *src,
                     char *err, size_t errlen)
{
    char *base = (char *)cfg + o->offset;
    if (o->kind == OPT_STR) {
        if (strlen(val) >= o->size) {
            snprintf(err, errlen, "%s: value too long", src);
            return -1;
        }
        memcpy(base, val, strlen(val) + 1);
        return 0;
    }
    if (o->kind == OPT_BOOL) {
        int b;
        if (!strcmp(val, "1") || !strcmp(val, "true") || !strcmp(val, "yes") || !strcmp(val, "on"))
            b = 1;
        else if (!strcmp(val, "0") || !strcmp(val, "false") || !strcmp(val, "no") || !strcmp(val, "off"))
            b = 0;
        else {
            snprintf(err, errlen, "%s: expected 1 or 0, got '%s'", src, val);
            return -1;
        }
        *(int *)base = b;
        return 0;
    }
    errno = 0;
    char *end = NULL;
    double v = strtod(val, &end);
    if (errno || end == val || *end != '\0' || v != v) {
        snprintf(err, errlen, "%s: '%s' is not a number", src, val);
        return -1;
    }
    if (v < o->lo || v > o->hi) {
        snprintf(err, errlen, "%s: %s is outside [%g, %g]", src, val, o->lo, o->hi);
        return -1;
    }
    if ((o->kind == OPT_INT || o->kind == OPT_LONG) && v != (double)(long)v) {
        snprintf(err, errlen, "%s: '%s' is not an integer", src, val);
        return -1;
    }
    if (o->kind == OPT_INT)
        *(int *)base = (int)v;
    else if (o->kind == OPT_LONG)
        *(long *)base = (long)v;
    else
        *(double *)base = v;
    return 0;
}

void srv_config_usage(FILE *out)
{
    fprintf(out,
            "usage: gaitd [--flag value | --flag=value]...\n"
            "gaitd %s: HTTP/JSON geometric gait analysis of three-link swimmers.\n"
            "Each flag has an environment variable; the flag wins over the variable.\n\n",
            SRV_VERSION);
    for (size_t i = 0; i < N_OPTS; i++) {
        char def[64];
        snprintf(def, sizeof def, "%s", opts[i].def[0] ? opts[i].def : "(none)");
        fprintf(out, "  --%-14s %-20s default %s\n      %s\n", opts[i].flag, opts[i].env, def,
                opts[i].help);
    }
    fprintf(out, "  --help                              print this and exit\n"
                 "  --version                           print the version and exit\n");
}

int srv_config_load(srv_config_t *cfg, int argc, char **argv, char *err, size_t errlen)
{
    memset(cfg, 0, sizeof *cfg);
    for (size_t i = 0; i < N_OPTS; i++)
        if (set_value(cfg, &opts[i], opts[i].def, opts[i].flag, err, errlen) != 0)
            return -1;
    for (size_t i = 0; i < N_OPTS; i++) {
        const char *v = getenv(opts[i].env);
        if (v && set_value(cfg, &opts[i], v, opts[i].env, err, errlen) != 0)
            return -1;
    }
    for (int a = 1; a < argc; a++) {
        const char *arg = argv[a];
        if (!strcmp(arg, "--help") || !strcmp(arg, "-h")) {
            srv_config_usage(stdout);
            return 1;
        }
        if (!strcmp(arg, "--version")) {
            printf("gaitd %s\n", SRV_VERSION);
            return 1;
        }
        if (strncmp(arg, "--", 2) != 0) {
            snprintf(err, errlen, "unexpected argument '%s' (see --help)", arg);
            return -1;
        }
        const char *name = arg + 2;
        const char *eq = strchr(name, '=');
        size_t nlen = eq ? (size_t)(eq - name) : strlen(name);
        const opt_t *o = NULL;
        for (size_t i = 0; i < N_OPTS; i++)
            if (strlen(opts[i].flag) == nlen && !strncmp(opts[i].flag, name, nlen))
                o = &opts[i];
        if (!o) {
            snprintf(err, errlen, "unknown flag '%s' (see --help)", arg);
            return -1;
        }
        const char *val;
        if (eq)
            val = eq + 1;
        else if (a + 1 < argc)
            val = argv[++a];
        else {
            snprintf(err, errlen, "flag --%s needs a value", o->flag);
            return -1;
        }
        char src[64];
        snprintf(src, sizeof src, "--%s", o->flag);
        if (set_value(cfg, o, val, src, err, errlen) != 0)
            return -1;
    }
    if (!cfg->cache[0]) {
        snprintf(err, errlen, "--cache: empty (use a path, :memory: or off)");
        return -1;
    }
    return 0;
}
