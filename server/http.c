/* http: request handling on libmicrohttpd threads (see http.h).
 *
 * The access handler is called once when the headers are in, then once per
 * body chunk, then once with no data; a suspended connection is called again
 * after its resume.  Per request state lives in req_t (MHD's con_cls); per
 * connection state (deadlines, the client-gone watch) in the srv_conn_t of
 * server/watch.c (MHD's socket context). */
#define _GNU_SOURCE
#include "http.h"

#include <arpa/inet.h>
#include <ctype.h>
#include <microhttpd.h>
#include <netdb.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/resource.h>
#include <sys/random.h>
#include <sys/socket.h>
#include <unistd.h>

#include "api.h"
#include "cache.h"
#include "cache_key.h"
#include "gzip.h"
#include "json_text.h"
#include "jobs.h"
#include "log.h"
#include "metrics.h"
#include "negotiate.h"
#include "pool.h"
#include "request_memo.h"
#include "static.h"
#include "watch.h"

/* A request or answer this large makes the allocator give memory back to the
 * system once it is done (malloc_trim on the watcher thread). */
#define TRIM_AFTER_BYTES (1u << 20)

/* Request bodies remembered with their cache keys (server/request_memo.h):
 * 4 MiB holds some 20000 small requests. */
#define REQUEST_MEMO_BYTES (4u << 20)

/* X-Request-Id: a client's id is kept when it has 1 to REQUEST_ID_MAX
 * characters of [A-Za-z0-9._~:-] (a UUID, a W3C traceparent, a proxy's
 * hex id all qualify; it goes into log lines and headers unquoted, so
 * nothing else is accepted); otherwise the daemon makes one. */
#define REQUEST_ID_MAX 128
_Static_assert(REQUEST_ID_MAX + 64 + 32 <= sizeof ((srv_job_t *)0)->log_ctx,
               "a job's log context holds the request's");

/* PH_DEFER: a request without a declared JSON body is answered on the
 * second call: libmicrohttpd 0.9.75 closes the connection after a response
 * queued on the first call, which would defeat keep-alive. */
typedef enum { PH_NEW = 0, PH_DEFER, PH_BODY, PH_WAIT, PH_ANSWERED } phase_t;

typedef struct {
    double t0;
    char method[12];
    char path[256];
    int status;
    const char *cache;        /* "HIT", "MISS", "COALESCED", "BYPASS" or "-" */
    size_t route;
    phase_t phase;
    const api_endpoint_t *ep;
    char *body;
    size_t len, cap;
    int too_large;
    int too_many_values;      /* the body holds more than --max-json-values */
    size_t n_values;          /* JSON value count of the body so far (see count_values) */
    int in_string, escaped;   /* the counter's state between chunks */
    srv_conn_t *conn;         /* the connection's watch slot (NULL when untracked) */
    srv_job_t *job;           /* the connection's reference */
    srv_waiter_t waiter;      /* this connection as one of the job's waiters */
    int suspended;            /* counted in n_suspended, not yet resumed and answered */
    const char *problem;      /* the problem type's slug of a 4xx/5xx answer, or NULL */
    char request_id[REQUEST_ID_MAX + 1]; /* X-Request-Id: the client's if valid, else generated */
    char client[64];          /* peer address and port */
    char log_ctx[224];        /* "request_id=... client=..." for srv_log_context */
    int jobs;                 /* a /v1/jobs route (server/jobs.c) */
    srv_repr_t repr;          /* the answer's representation (Accept; server/negotiate.c) */
    int has_body;             /* the framing announced a body */
    int coalesced;            /* joined an identical request's job (single flight) */
    /* From the one walk over the header fields (framing_line): whether an
     * Accept / Prefer field is there, and the first X-Request-Id,
     * Content-Type and the Content-Length (each NULL / 0 when absent). */
    int has_accept, has_prefer, has_inm;
    const char *h_request_id, *h_content_type, *h_accept_encoding;
    int has_length;
    unsigned long long length;
    int body_is_conn;         /* body is the connection's buffer (conn_ctx_t), not malloc'd */
    int is_conn;              /* this is the connection's own req_t (conn_ctx_t.req), not malloc'd */
    int counted;              /* count_values has seen the body so far */
} req_t;
_Static_assert(sizeof "request_id=" - 1 + REQUEST_ID_MAX + sizeof " client=" - 1 +
                   sizeof ((req_t *)0)->client <= sizeof ((req_t *)0)->log_ctx,
               "the log context holds the request id and the client");

/* An inline GET endpoint's answer, computed once and then served from a
 * persistent buffer (the hot path).  Each answer gets its own response
 * object over that buffer, since it carries its own X-Request-Id. */
typedef struct {
    pthread_mutex_t mu;
    int ready;
    char *body;
    size_t len;
    char etag[68];
    int gz_ready;              /* atomic: gz, gz_len and gz_etag are set */
    char *gz;                  /* the gzip form, made on the first request that accepts it */
    size_t gz_len;
    char gz_etag[80];
} memo_t;

static srv_config_t cfg;
static struct MHD_Daemon *mhd;
static int shutting_down;          /* atomic */
static long n_suspended;           /* atomic */
/* Requests between first call and completion, counted per thread (each
 * adds and takes off its own, on lines of their own) and summed by
 * srv_http_wait_idle: no line both HTTP threads write twice a request. */
#define ACTIVE_SHARDS 16
static struct {
    long n;                            /* atomic */
} __attribute__((aligned(64))) n_active[ACTIVE_SHARDS];
static unsigned active_threads;        /* atomic */

static long *my_active(void)
{
    static __thread long *mine;
    if (!mine)
        mine = &n_active[__atomic_fetch_add(&active_threads, 1, __ATOMIC_RELAXED) % ACTIVE_SHARDS].n;
    return mine;
}

static long active_total(void)
{
    long sum = 0;
    for (int i = 0; i < ACTIVE_SHARDS; i++)
        sum += __atomic_load_n(&n_active[i].n, __ATOMIC_ACQUIRE);
    return sum;
}
static memo_t *memos;
static size_t n_endpoints;

static const char *const cors_allow_headers =
    "Authorization, X-API-Key, Content-Type, If-None-Match, X-Request-Id, Prefer";
static const char *const cors_expose_headers =
    "ETag, X-Cache, Retry-After, X-Request-Id, Location, Preference-Applied";

/* ---- small helpers ---- */

/* s equals the literal lit (str_is_ci: ignoring ASCII case).  Inline
 * loops for the few fixed words a request is checked against: a cache hit
 * takes a few microseconds, and each libc string routine it calls is one
 * more stretch of code to bring into the instruction cache (libmicrohttpd
 * zeroes 32 KiB of connection memory per request, which evicts the data
 * caches anyway). */
static inline int str_is(const char *s, const char *lit)
{
    while (*lit && *s == *lit)
        s++, lit++;
    return *s == *lit;
}

static inline char ascii_lower(char ch) { return ch >= 'A' && ch <= 'Z' ? (char)(ch + 32) : ch; }

static inline int str_is_ci(const char *s, const char *lit)
{
    while (*lit && ascii_lower(*s) == ascii_lower(*lit))
        s++, lit++;
    return !*lit && !*s;
}

static const char *hdr(struct MHD_Connection *c, const char *name)
{
    return MHD_lookup_connection_value(c, MHD_HEADER_KIND, name);
}

/* Length of a header value without its trailing whitespace: RFC 9110 5.5
 * excludes it from the value, and libmicrohttpd 0.9.75 keeps it. */
static size_t value_len(const char *v)
{
    size_t n = strlen(v);
    while (n > 0 && (v[n - 1] == ' ' || v[n - 1] == '\t'))
        n--;
    return n;
}

static int valid_request_id(const char *v)
{
    size_t n = value_len(v);
    if (n == 0 || n > REQUEST_ID_MAX)
        return 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char ch = (unsigned char)v[i];
        if (!((ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') ||
              ch == '.' || ch == '_' || ch == '~' || ch == ':' || ch == '-'))
            return 0;
    }
    return 1;
}

/* 16 hex digits of r, eight at a time: each nibble spread into a byte of
 * its own, then moved to '0'..'9' or 'a'..'f' (bytes 10..15 carry into
 * bit 4 when 6 is added).  Which digit lands where does not matter: the
 * ids need to be unique, not to spell r. */
static void put_hex64(char *out, uint64_t r)
{
    for (int half = 0; half < 2; half++, r >>= 32) {
        uint64_t x = r & 0xffffffffu;
        x = (x | x << 16) & 0x0000ffff0000ffffull;
        x = (x | x << 8) & 0x00ff00ff00ff00ffull;
        x = (x | x << 4) & 0x0f0f0f0f0f0f0f0full;
        uint64_t letters = ((x + 0x0606060606060606ull) >> 4) & 0x0101010101010101ull;
        x += 0x3030303030303030ull + letters * ('a' - '0' - 10);
        memcpy(out + 8 * half, &x, 8);
    }
}

/* 128 random bits in hex.  Each thread keeps a xorshift128+ generator
 * seeded from getrandom(): ids need to be unique, not secret, and this
 * spares a system call per request. */
static void new_request_id(char out[33])
{
    static __thread uint64_t s0, s1;
    if (!s0 && !s1) {
        uint64_t seed[2] = {0, 0};
        if (getrandom(seed, sizeof seed, GRND_NONBLOCK) != (ssize_t)sizeof seed) {
            seed[0] = (uint64_t)(srv_wall_time() * 1e9) ^ (uint64_t)(uintptr_t)&s0;
            seed[1] = (uint64_t)pthread_self() * 0x9e3779b97f4a7c15ull;
        }
        s0 = seed[0] | 1;
        s1 = seed[1];
    }
    for (int half = 0; half < 2; half++) {
        uint64_t x = s0, y = s1;
        s0 = y;
        x ^= x << 23;
        s1 = x ^ y ^ (x >> 17) ^ (y >> 26);
        put_hex64(out + 16 * half, s1 + y);
    }
    out[32] = '\0';
}

/* Decimal text of v at p; returns the end (a cache hit formats a request's
 * trace fields without printf). */
static char *put_uint(char *p, unsigned v)
{
    char tmp[10];
    int n = 0;
    do {
        tmp[n++] = (char)('0' + v % 10);
        v /= 10;
    } while (v);
    while (n)
        *p++ = tmp[--n];
    return p;
}

/* The peer as "a.b.c.d:port" or "[v6]:port" ("-" when unknown). */
static void client_address(struct MHD_Connection *c, char *out, size_t len)
{
    const union MHD_ConnectionInfo *i = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    char host[INET6_ADDRSTRLEN] = "";
    const struct sockaddr *sa = i ? i->client_addr : NULL;
    if (sa && sa->sa_family == AF_INET && len >= sizeof "255.255.255.255:65535") {
        const struct sockaddr_in *a = (const struct sockaddr_in *)sa;
        const unsigned char *b = (const unsigned char *)&a->sin_addr;
        char *p = out;
        for (int i = 0; i < 4; i++) {
            p = put_uint(p, b[i]);
            *p++ = i < 3 ? '.' : ':';
        }
        p = put_uint(p, (unsigned)ntohs(a->sin_port));
        *p = '\0';
    } else if (sa && sa->sa_family == AF_INET6) {
        const struct sockaddr_in6 *a = (const struct sockaddr_in6 *)sa;
        inet_ntop(AF_INET6, &a->sin6_addr, host, sizeof host);
        snprintf(out, len, "[%s]:%u", host, (unsigned)ntohs(a->sin6_port));
    } else {
        snprintf(out, len, "-");
    }
}

/* The first la bytes of a equal b, in time independent of where they differ. */
static int ct_equal(const char *a, size_t la, const char *b)
{
    size_t lb = strlen(b);
    size_t n = la > lb ? la : lb;
    unsigned char diff = (unsigned char)(la != lb);
    for (size_t i = 0; i < n; i++) {
        unsigned char x = i < la ? (unsigned char)a[i] : 0;
        unsigned char y = i < lb ? (unsigned char)b[i] : 0;
        diff |= (unsigned char)(x ^ y);
    }
    return diff == 0;
}

static int authorized(struct MHD_Connection *c)
{
    if (!cfg.api_key[0])
        return 1;
    const char *auth = hdr(c, "Authorization");
    int ok = 0;
    if (auth && strncasecmp(auth, "Bearer ", 7) == 0) {
        const char *k = auth + 7;
        while (*k == ' ')
            k++;
        ok |= ct_equal(k, value_len(k), cfg.api_key);
    }
    const char *x = hdr(c, "X-API-Key");
    if (x)
        ok |= ct_equal(x, value_len(x), cfg.api_key);
    return ok;
}

/* The Access-Control-Allow-Origin value for this request, or NULL. */
static const char *cors_origin(struct MHD_Connection *c)
{
    if (!cfg.cors_origins[0])
        return NULL;
    const char *origin = hdr(c, "Origin");
    if (!origin)
        return NULL;
    if (strcmp(cfg.cors_origins, "*") == 0)
        return "*";
    /* The matched list entry is returned (the header value may carry
     * trailing whitespace); one per thread, used before the next request. */
    static __thread char matched[sizeof cfg.cors_origins];
    size_t ol = value_len(origin);
    const char *p = cfg.cors_origins;
    while (*p) {
        while (*p == ' ' || *p == ',')
            p++;
        const char *e = p;
        while (*e && *e != ',')
            e++;
        const char *t = e;
        while (t > p && t[-1] == ' ')
            t--;
        if ((size_t)(t - p) == ol && strncmp(p, origin, ol) == 0) {
            memcpy(matched, p, ol);
            matched[ol] = '\0';
            return matched;
        }
        p = e;
    }
    return NULL;
}

static int is_v1(const char *path)
{
    return path[0] == '/' && path[1] == 'v' && path[2] == '1' && (path[3] == '\0' || path[3] == '/');
}

typedef enum { INFRA_NONE = -1, INFRA_HEALTHZ = 0, INFRA_METRICS, INFRA_OPENAPI } infra_t;

static infra_t infra_route(const char *path)
{
    if (strcmp(path, "/healthz") == 0)
        return INFRA_HEALTHZ;
    if (strcmp(path, "/metrics") == 0)
        return INFRA_METRICS;
    if (strcmp(path, "/openapi.yaml") == 0)
        return INFRA_OPENAPI;
    return INFRA_NONE;
}

/* "GET, HEAD, POST, OPTIONS" style list of the methods a known path has. */
static void allow_list(const char *path, char *buf, size_t len)
{
    int get = infra_route(path) != INFRA_NONE, post = 0;
    for (size_t i = 0; api_endpoints[i]; i++)
        if (strcmp(api_endpoints[i]->path, path) == 0) {
            if (strcmp(api_endpoints[i]->method, "GET") == 0)
                get = 1;
            else if (strcmp(api_endpoints[i]->method, "POST") == 0)
                post = 1;
        }
    snprintf(buf, len, "%s%sOPTIONS", get ? "GET, HEAD, " : "", post ? "POST, " : "");
}

static size_t endpoint_index(const api_endpoint_t *ep)
{
    for (size_t i = 0; i < n_endpoints; i++)
        if (api_endpoints[i] == ep)
            return i;
    return n_endpoints;
}

/* Queue `resp` with the per-request headers (CORS, Connection: close while
 * shutting down); `resp` stays owned by the caller. */
static enum MHD_Result queue_ex(struct MHD_Connection *c, req_t *rq, int status,
                                struct MHD_Response *resp, int add_id)
{
    rq->status = status;
    rq->phase = PH_ANSWERED;
    if (add_id)
        MHD_add_response_header(resp, "X-Request-Id", rq->request_id);
    /* Counted before the answer can reach the client, so a client that
     * reads /metrics right after its answer sees it counted. */
    srv_metrics_request(rq->route, status, srv_mono_time() - rq->t0);
    srv_watch_answer_queued(rq->conn);
    return MHD_queue_response(c, (unsigned)status, resp);
}

static enum MHD_Result queue(struct MHD_Connection *c, req_t *rq, int status,
                             struct MHD_Response *resp)
{
    return queue_ex(c, rq, status, resp, 1);
}

/* A kept response (conn_ctx_t) about to be sent again: its X-Request-Id
 * `old` ("" when it has none yet) becomes `id`.  An id of the same length
 * (the daemon's own are all 32 hex digits) is written over the old one in
 * place: the value libmicrohttpd returns is its own copy of the header's
 * bytes, which it writes into the header block each time the response is
 * sent, and the connection sent the previous answer's header block before
 * it read this request.  Otherwise the field is deleted (queue adds the new
 * one).  1: in place; 0: to be added; -1: the response is not usable. */
static int kept_request_id(struct MHD_Response *resp, char **val, const char *old, const char *id)
{
    if (!old[0])
        return 0;
    size_t n = strlen(id);
    if (*val && strlen(*val) == n) {
        memcpy(*val, id, n);
        return 1;
    }
    *val = NULL;
    return MHD_del_response_header(resp, "X-Request-Id", old) == MHD_YES ? 0 : -1;
}

/* After queue_ex added the id to a kept response: where its value lives
 * (*val, for kept_request_id). */
static void note_request_id(struct MHD_Response *resp, char **val)
{
    *val = (char *)MHD_get_response_header(resp, "X-Request-Id");
}

/* With a list of origins every answer depends on Origin, also one to a
 * request without it or from an unlisted origin: without Vary a shared cache
 * could hand that answer (no Access-Control-Allow-Origin) to a browser on a
 * listed origin. */
static int cors_varies(void)
{
    return cfg.cors_origins[0] && strcmp(cfg.cors_origins, "*") != 0;
}

static void add_cors(struct MHD_Connection *c, struct MHD_Response *resp)
{
    if (cors_varies()) {
        /* One Vary field: an answer that varies by encoding or Accept too lists all. */
        const char *v = MHD_get_response_header(resp, MHD_HTTP_HEADER_VARY);
        if (v) {
            char all[96];
            snprintf(all, sizeof all, "%s, Origin", v);
            MHD_del_response_header(resp, MHD_HTTP_HEADER_VARY, v);
            MHD_add_response_header(resp, MHD_HTTP_HEADER_VARY, all);
        } else {
            MHD_add_response_header(resp, MHD_HTTP_HEADER_VARY, "Origin");
        }
    }
    const char *o = cors_origin(c);
    if (!o)
        return;
    MHD_add_response_header(resp, "Access-Control-Allow-Origin", o);
    MHD_add_response_header(resp, "Access-Control-Expose-Headers", cors_expose_headers);
}

static void add_common(struct MHD_Connection *c, struct MHD_Response *resp)
{
    add_cors(c, resp);
    if (__atomic_load_n(&shutting_down, __ATOMIC_ACQUIRE))
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONNECTION, "close");
}

static enum MHD_Result problem(struct MHD_Connection *c, req_t *rq, api_problem_t type,
                               const char *h1, const char *v1, const char *fmt, ...)
    __attribute__((format(printf, 6, 7), cold));

/* Who lets go of an answer's bytes once libmicrohttpd is done with them:
 * release(cls), or nobody (release NULL: memory that outlives the
 * response).  A cache hit's body may be the memory front's own bytes (a
 * view), a malloc'd copy, or a job's. */
typedef struct {
    MHD_ContentReaderFreeCallback release;
    void *cls;
} owner_t;

static owner_t owner_of(enum MHD_ResponseMemoryMode mm, const void *body)
{
    return mm == MHD_RESPMEM_MUST_FREE ? (owner_t){ free, (void *)body } : (owner_t){ NULL, NULL };
}

static void release_view(void *view) { srv_cache_view_release(view); }

/* A cache lookup's bytes: the memory front's own (view) or a malloc'd copy. */
static owner_t owner_of_lookup(srv_cache_view_t *view, const void *copy)
{
    return view ? (owner_t){ release_view, view } : owner_of(MHD_RESPMEM_MUST_FREE, copy);
}

static void let_go(owner_t own)
{
    if (own.release)
        own.release(own.cls);
}

/* Send a body, never copied (own lets go of it after the send), with a content type;
 * encoding names its Content-Encoding (NULL: identity), vary_encoding adds
 * Vary: Accept-Encoding (an answer sent compressed to some clients). */
static enum MHD_Result send_buf_owned(struct MHD_Connection *c, req_t *rq, int status,
                                      const char *ctype, const char *body, size_t len, owner_t own,
                                      const char *etag, const char *xcache, const char *encoding,
                                      int vary_encoding)
{
    struct MHD_Response *resp =
        own.release ? MHD_create_response_from_buffer_with_free_callback_cls(len, (void *)body,
                                                                             own.release, own.cls)
                    : MHD_create_response_from_buffer(len, (void *)body, MHD_RESPMEM_PERSISTENT);
    if (!resp) {
        let_go(own);
        return MHD_NO;
    }
    if (ctype)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, ctype);
    if (encoding)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_ENCODING, encoding);
    /* One Vary field: the table endpoints' answers depend on Accept (JSON
     * or CSV, server/negotiate.h), large answers on Accept-Encoding. */
    int vary_accept = srv_negotiate_has_csv(rq->ep);
    if (vary_accept || vary_encoding)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_VARY,
                                vary_accept && vary_encoding ? "Accept, Accept-Encoding"
                                : vary_accept                ? "Accept"
                                                             : MHD_HTTP_HEADER_ACCEPT_ENCODING);
    if (etag)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, etag);
    if (xcache) {
        /* --cache off: nothing is looked up or stored (an answer shared
         * with an identical request's computation still says so) */
        if (strcmp(srv_cache_mode(), "off") == 0 && strcmp(xcache, "COALESCED") != 0)
            xcache = "BYPASS";
        MHD_add_response_header(resp, "X-Cache", xcache);
        rq->cache = xcache;
    }
    add_common(c, resp);
    enum MHD_Result r = queue(c, rq, status, resp);
    MHD_destroy_response(resp);
    return r;
}

static enum MHD_Result send_buf_ex(struct MHD_Connection *c, req_t *rq, int status, const char *ctype,
                                   const char *body, size_t len, enum MHD_ResponseMemoryMode mm,
                                   const char *etag, const char *xcache, const char *encoding,
                                   int vary_encoding)
{
    return send_buf_owned(c, rq, status, ctype, body, len, owner_of(mm, body), etag, xcache,
                          encoding, vary_encoding);
}

static enum MHD_Result send_buf(struct MHD_Connection *c, req_t *rq, int status, const char *ctype,
                                const char *body, size_t len, enum MHD_ResponseMemoryMode mm,
                                const char *etag, const char *xcache)
{
    return send_buf_ex(c, rq, status, ctype, body, len, mm, etag, xcache, NULL, 0);
}

/* The problem+json answer for err (RFC 9457), with optional extra headers. */
__attribute__((cold)) static enum MHD_Result send_problem(struct MHD_Connection *c, req_t *rq,
                                                          const api_error_t *err,
                                    const char *h1, const char *v1)
{
    int status = err->status ? err->status : 500;
    json_t *j = api_problem_json(err, status);
    if (!j)
        return MHD_NO;
    json_t *instance = json_string(rq->path);
    if (!instance) {
        /* not valid UTF-8 (e.g. "%ff" in the path): keep the ASCII, mark the rest */
        char safe[sizeof rq->path];
        size_t i = 0;
        for (; rq->path[i] && i + 1 < sizeof safe; i++)
            safe[i] = (unsigned char)rq->path[i] < 0x80 ? rq->path[i] : '?';
        safe[i] = '\0';
        instance = json_string(safe);
    }
    json_object_set_new(j, "instance", instance);
    char *body = api_json_dump(j, NULL);
    json_decref(j);
    if (!body)
        return MHD_NO;
    struct MHD_Response *resp = MHD_create_response_from_buffer(strlen(body), body, MHD_RESPMEM_MUST_FREE);
    if (!resp) {
        free(body);
        return MHD_NO;
    }
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, "application/problem+json");
    if (h1 && v1)
        MHD_add_response_header(resp, h1, v1);
    rq->problem = api_problem_slug(err->type);
    add_common(c, resp);
    enum MHD_Result r = queue(c, rq, status, resp);
    MHD_destroy_response(resp);
    return r;
}

static enum MHD_Result problem(struct MHD_Connection *c, req_t *rq, api_problem_t type,
                               const char *h1, const char *v1, const char *fmt, ...)
    __attribute__((format(printf, 6, 7), cold));
static enum MHD_Result problem(struct MHD_Connection *c, req_t *rq, api_problem_t type,
                               const char *h1, const char *v1, const char *fmt, ...)
{
    api_error_t err;
    api_error_init(&err);
    char detail[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    api_error_set(&err, type, NULL, "%s", detail);
    return send_problem(c, rq, &err, h1, v1);
}

/* One If-None-Match field value (a list) matches the ETag (RFC 9110
 * 13.1.2, weak comparison). */
int srv_inm_list_matches(const char *inm, const char *etag)
{
    size_t el = strlen(etag);
    const char *p = inm;
    while (*p) {
        while (*p == ' ' || *p == ',' || *p == '\t')
            p++;
        if (*p == '*')
            return 1;
        if (strncmp(p, "W/", 2) == 0)
            p += 2;
        const char *e = p;
        while (*e && *e != ',')
            e++;
        const char *t = e;
        while (t > p && (t[-1] == ' ' || t[-1] == '\t'))
            t--;
        if ((size_t)(t - p) == el && strncmp(p, etag, el) == 0)
            return 1;
        p = e;
    }
    return 0;
}

typedef struct {
    const char *etag;
    int match;
} inm_t;

static enum MHD_Result inm_line(void *cls, enum MHD_ValueKind kind, const char *key,
                                const char *value)
{
    (void)kind;
    inm_t *m = cls;
    if (key && value && strcasecmp(key, MHD_HTTP_HEADER_IF_NONE_MATCH) == 0 &&
        srv_inm_list_matches(value, m->etag))
        m->match = 1;
    return MHD_YES;
}

/* Any If-None-Match line matches: a list may be split over several field
 * lines (RFC 9110 5.3), and MHD_lookup_connection_value returns the first. */
int srv_inm_matches(struct MHD_Connection *c, const char *etag)
{
    inm_t m = { etag, 0 };
    MHD_get_connection_values(c, MHD_HEADER_KIND, inm_line, &m);
    return m.match;
}

static enum MHD_Result send_not_modified(struct MHD_Connection *c, req_t *rq, const char *etag,
                                         const char *xcache)
{
    return send_buf(c, rq, 304, NULL, "", 0, MHD_RESPMEM_PERSISTENT, etag, xcache);
}

/* ---- infrastructure routes ---- */

static enum MHD_Result serve_healthz(struct MHD_Connection *c, req_t *rq)
{
    int down = __atomic_load_n(&shutting_down, __ATOMIC_ACQUIRE);
    json_t *j = json_object();
    json_object_set_new(j, "status", json_string(down ? "shutting_down" : "ok"));
    json_object_set_new(j, "live", json_true());
    json_object_set_new(j, "ready", json_boolean(!down));
    json_object_set_new(j, "version", json_string(SRV_VERSION));
    json_t *q = json_object();
    json_object_set_new(q, "depth", json_integer((json_int_t)srv_pool_depth()));
    json_object_set_new(q, "capacity", json_integer((json_int_t)srv_pool_capacity()));
    json_object_set_new(q, "workers", json_integer(cfg.workers));
    json_object_set_new(q, "running", json_integer(srv_metrics_gauge(SRV_GAUGE_JOBS_RUNNING)));
    json_object_set_new(j, "queue", q);
    json_t *ca = json_object();
    json_object_set_new(ca, "mode", json_string(srv_cache_mode()));
    json_object_set_new(ca, "state", json_string(srv_cache_state()));
    char cache_reason[160];
    double retry_in = srv_cache_retry_in(cache_reason, sizeof cache_reason);
    if (retry_in >= 0) {
        json_object_set_new(ca, "retry_in_s", json_real(retry_in));
        json_object_set_new(ca, "reason", json_string(cache_reason));
    }
    json_object_set_new(j, "cache", ca);
    json_t *jb = json_object();
    json_object_set_new(jb, "store", json_string(srv_jobs_store_mode()));
    json_object_set_new(jb, "persistent", json_boolean(strcmp(srv_jobs_store_mode(), "file") == 0));
    json_object_set_new(j, "jobs", jb);
    char *body = api_json_dump(j, NULL);
    json_decref(j);
    if (!body)
        return MHD_NO;
    return send_buf(c, rq, down ? 503 : 200, "application/json", body, strlen(body),
                    MHD_RESPMEM_MUST_FREE, NULL, NULL);
}

static enum MHD_Result serve_metrics(struct MHD_Connection *c, req_t *rq)
{
    size_t len = 0;
    char *text = srv_metrics_render(&len);
    if (!text)
        return MHD_NO;
    return send_buf(c, rq, 200, "text/plain; version=0.0.4; charset=utf-8", text, len,
                    MHD_RESPMEM_MUST_FREE, NULL, NULL);
}

static enum MHD_Result serve_openapi(struct MHD_Connection *c, req_t *rq)
{
    return send_buf(c, rq, 200, "application/yaml", (const char *)srv_openapi_yaml,
                    (size_t)srv_openapi_yaml_len, MHD_RESPMEM_PERSISTENT, NULL, NULL);
}

/* ---- endpoints ---- */

static void quote_etag(const char *key, char out[68])
{
    size_t n = strnlen(key, 65);
    out[0] = '"';
    memcpy(out + 1, key, n);
    out[n + 1] = '"';
    out[n + 2] = '\0';
}

/* Request bodies up to this size are remembered per connection (conn_ctx_t),
 * cached answers up to HIT_KEEP_MAX kept in the connection's response. */
#define CONN_BODY_MEMO_MAX 512
#define HIT_KEEP_MAX 16384
/* The connection's request body buffer (conn_ctx_t.rbuf); a larger body
 * gets its own. */
#define CONN_BODY_BUF 4096

/* A connection's own state: its watch slot, and the response object of the
 * memoised answer it was last sent.  Headers belong to a response, and each
 * answer carries its own X-Request-Id; but a connection answers one request
 * at a time, and by the time libmicrohttpd hands it the next request it has
 * written the previous answer's header block, so the connection can send
 * the same response object again with only that header replaced.  This
 * spares the hot path of a memoised GET the creation of a response and of
 * its five headers (and their mallocs and checks). */
typedef struct {
    srv_conn_t *watch;
    struct MHD_Response *memo_resp; /* our reference, or NULL */
    const char *memo_body;          /* the buffer (plain or gzip form) it sends */
    char memo_id[REQUEST_ID_MAX + 1]; /* its X-Request-Id */
    char *memo_id_val;              /* libmicrohttpd's copy of that value in memo_resp, or NULL */
    /* The same for the last cache hit of a compute endpoint: the response
     * over a copy of the cached answer under hit_key, kept while the
     * memory front holds that very answer (its stamp, server/memlru.h). */
    struct MHD_Response *hit_resp;
    char hit_key[65];
    uint64_t hit_stamp;
    size_t hit_len;
    char hit_id[REQUEST_ID_MAX + 1];
    char *hit_id_val;
    /* The last request body whose key the request memo gave
     * (server/request_memo.h): a client repeating its request finds the
     * key here without the memo's shared lock. */
    const api_endpoint_t *body_ep;
    size_t body_len;
    char body_key[65];
    char body[CONN_BODY_MEMO_MAX];
    char client[64];                /* the peer (client_address), "" until known */
    /* A request body buffer the connection's requests use in turn (one
     * request at a time), so that a small POST allocates nothing. */
    char *rbuf;
    size_t rcap;
    /* The same for the request state itself. */
    req_t req;
    int req_busy;
    /* The endpoint the connection's last request was routed to, by its
     * method and path (a client repeating itself is routed once). */
    const api_endpoint_t *route_ep;
    size_t route;
    char route_method[12];
    char route_path[256];
} conn_ctx_t;

static conn_ctx_t *conn_ctx(struct MHD_Connection *c)
{
    const union MHD_ConnectionInfo *i = MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
    return i ? (conn_ctx_t *)i->socket_context : NULL;
}

static srv_conn_t *conn_watch(struct MHD_Connection *c)
{
    conn_ctx_t *x = conn_ctx(c);
    return x ? x->watch : NULL;
}

static void conn_drop_memo(conn_ctx_t *x)
{
    if (x->memo_resp)
        MHD_destroy_response(x->memo_resp);
    x->memo_resp = NULL;
    x->memo_body = NULL;
    x->memo_id_val = NULL;
}

static void conn_drop_hit(conn_ctx_t *x)
{
    if (x->hit_resp)
        MHD_destroy_response(x->hit_resp);
    x->hit_resp = NULL;
    x->hit_key[0] = '\0';
    x->hit_stamp = 0;
    x->hit_id_val = NULL;
}

/* The cache key of a request body: the connection's last one when this is
 * the same body to the same endpoint, else the request memo's (then
 * remembered on the connection).  1 and key when known. */
static int body_key(conn_ctx_t *x, const api_endpoint_t *ep, const char *body, size_t len,
                    char key[65])
{
    if (x && x->body_ep == ep && x->body_len == len && len && memcmp(x->body, body, len) == 0) {
        memcpy(key, x->body_key, 65);
        return 1;
    }
    if (!srv_request_memo_get(ep, body, len, key))
        return 0;
    if (x && len <= CONN_BODY_MEMO_MAX) {
        x->body_ep = ep;
        x->body_len = len;
        memcpy(x->body, body, len);
        memcpy(x->body_key, key, 65);
    }
    return 1;
}

/* The watcher polls a suspended connection's socket, since libmicrohttpd
 * does not notice a client that hangs up while its connection is suspended;
 * it stops before the resume, after which libmicrohttpd may close the
 * socket (and the descriptor be reused). */
static void on_waiter_suspend(srv_waiter_t *w)
{
    __atomic_fetch_add(&n_suspended, 1, __ATOMIC_ACQ_REL);
    srv_metrics_add_gauge(SRV_GAUGE_SUSPENDED, 1);
    srv_watch_suspend(conn_watch(w->conn), w);
    MHD_suspend_connection(w->conn);
}

static void on_waiter_resume(srv_waiter_t *w)
{
    struct MHD_Connection *c = w->conn;
    srv_watch_resume(conn_watch(c));
    MHD_resume_connection(c); /* the request (and w) may be gone from here on */
}

/* Uncount a connection on_waiter_suspend counted: once, when its answer is
 * made after the resume, or when it closes without one (a client that hung
 * up while its job was in the pool is closed on the resume, and the handler
 * is not called again). */
static void leave_suspended(req_t *rq)
{
    if (!rq->suspended)
        return;
    rq->suspended = 0;
    __atomic_fetch_sub(&n_suspended, 1, __ATOMIC_ACQ_REL);
    srv_metrics_add_gauge(SRV_GAUGE_SUSPENDED, -1);
}

/* A computed answer (JSON, ETag from its key) in the form the client
 * accepts (server/gzip.h): from SRV_GZIP_MIN_BYTES up, gzip when
 * Accept-Encoding allows it -- the stored gzip form, else compressed now and
 * stored beside the plain answer -- with Vary: Accept-Encoding either way. */
static enum MHD_Result send_answer(struct MHD_Connection *c, req_t *rq, const char *body, size_t len,
                                   owner_t own, const char *key, const char *xcache)
{
    char etag[68];
    quote_etag(key, etag);
    const char *ctype = "application/json", *gz_variant = "gzip";
    if (rq->repr == SRV_REPR_CSV) {
        /* A table endpoint's answer as CSV (its csv hook, api/csv.h): written
         * from the JSON once, stored beside it ("csv"), with an ETag of its own. */
        const char *csv = NULL;
        size_t csv_len = 0;
        srv_cache_view_t *view = NULL;
        if (!key[0] || !srv_cache_get_variant(key, "csv", &csv, &csv_len, &view)) {
            char *made = NULL;
            if (api_csv_answer(rq->ep, rq->body, rq->len, body, len, &made, &csv_len) != 0) {
                let_go(own);
                return problem(c, rq, API_PROBLEM_INTERNAL, NULL, NULL,
                               "the answer could not be written as CSV");
            }
            csv = made;
            if (key[0])
                srv_cache_put_variant(key, "csv", csv, csv_len);
        }
        let_go(own);
        body = csv;
        len = csv_len;
        own = owner_of_lookup(view, csv);
        ctype = API_CSV_CONTENT_TYPE;
        gz_variant = "csv-gzip";
        char json_etag[68];
        memcpy(json_etag, etag, sizeof etag);
        srv_negotiate_csv_etag(json_etag, etag);
    }
    const char *tag = key[0] ? etag : NULL;
    if (len < SRV_GZIP_MIN_BYTES)
        return send_buf_owned(c, rq, 200, ctype, body, len, own, tag, xcache, NULL, 0);
    if (!srv_gzip_accepted(rq->h_accept_encoding))
        return send_buf_owned(c, rq, 200, ctype, body, len, own, tag, xcache, NULL, 1);
    const char *gz = NULL;
    size_t gz_len = 0;
    srv_cache_view_t *gz_view = NULL;
    if (!key[0] || !srv_cache_get_variant(key, gz_variant, &gz, &gz_len, &gz_view)) {
        gz = srv_gzip(body, len, &gz_len);
        if (gz) {
            srv_metrics_inc(SRV_CTR_GZIP_COMPRESSIONS);
            if (key[0])
                srv_cache_put_variant(key, gz_variant, gz, gz_len);
        }
    }
    if (!gz) /* out of memory: the plain form is as good an answer */
        return send_buf_owned(c, rq, 200, ctype, body, len, own, tag, xcache, NULL, 1);
    let_go(own);
    char gz_etag[80];
    srv_gzip_etag(etag, gz_etag, sizeof gz_etag);
    return send_buf_owned(c, rq, 200, ctype, gz, gz_len, owner_of_lookup(gz_view, gz),
                          key[0] ? gz_etag : NULL, xcache, "gzip", 1);
}

/* The kept response of connection context x, with this request's id. */
static enum MHD_Result queue_kept_hit(struct MHD_Connection *c, req_t *rq, conn_ctx_t *x)
{
    struct MHD_Response *resp = x->hit_resp;
    int in_place = kept_request_id(resp, &x->hit_id_val, x->hit_id, rq->request_id);
    if (in_place < 0) {
        conn_drop_hit(x);
        return MHD_NO;
    }
    memcpy(x->hit_id, rq->request_id, strlen(rq->request_id) + 1);
    rq->cache = "HIT";
    enum MHD_Result r = queue_ex(c, rq, 200, resp, !in_place);
    if (!in_place)
        note_request_id(resp, &x->hit_id_val);
    return r;
}

/* A cache lookup of a compute endpoint's answer under key, answered when it
 * hits: 1 and *r, or 0 on a miss (counted; nothing sent).  A hit in the
 * plain JSON form with no per-request header but the id (no CORS, not
 * shutting down, not gzip) is sent with a response object the connection
 * keeps (see conn_ctx_t), which the next hit of the same answer on that
 * connection sends again while the memory front still holds that answer;
 * the headers are those send_answer writes. */
static int serve_hit(struct MHD_Connection *c, req_t *rq, conn_ctx_t *x, const char *key,
                     enum MHD_Result *r)
{
    if (x && (rq->repr != SRV_REPR_JSON || cors_varies() || cors_origin(c) ||
              __atomic_load_n(&shutting_down, __ATOMIC_ACQUIRE)))
        x = NULL;
    int gz_ok = -1; /* srv_gzip_accepted, looked up when needed */
    uint64_t known = 0;
    if (x && x->hit_resp && strcmp(x->hit_key, key) == 0) {
        if (x->hit_len >= SRV_GZIP_MIN_BYTES)
            gz_ok = srv_gzip_accepted(rq->h_accept_encoding);
        if (gz_ok != 1)
            known = x->hit_stamp;
    }
    const char *body = NULL;
    size_t len = 0;
    uint64_t stamp = 0;
    srv_cache_view_t *view = NULL;
    int got = srv_cache_get_shared(key, known, &body, &len, &stamp, &view);
    if (!got)
        return 0;
    if (got == 2) {
        *r = queue_kept_hit(c, rq, x);
        return 1;
    }
    /* The front's own bytes when it has them: a large answer is not copied. */
    owner_t own = owner_of_lookup(view, body);
    if (x && len >= SRV_GZIP_MIN_BYTES && gz_ok < 0)
        gz_ok = srv_gzip_accepted(rq->h_accept_encoding);
    if (!x || !stamp || len > HIT_KEEP_MAX || (len >= SRV_GZIP_MIN_BYTES && gz_ok == 1)) {
        *r = send_answer(c, rq, body, len, own, key, "HIT");
        return 1;
    }
    conn_drop_hit(x);
    struct MHD_Response *resp =
        MHD_create_response_from_buffer_with_free_callback_cls(len, (void *)body, own.release, own.cls);
    if (!resp) {
        let_go(own);
        *r = MHD_NO;
        return 1;
    }
    int vary_accept = srv_negotiate_has_csv(rq->ep), vary_encoding = len >= SRV_GZIP_MIN_BYTES;
    char etag[68];
    quote_etag(key, etag);
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");
    if (vary_accept || vary_encoding)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_VARY,
                                vary_accept && vary_encoding ? "Accept, Accept-Encoding"
                                : vary_accept                ? "Accept"
                                                             : MHD_HTTP_HEADER_ACCEPT_ENCODING);
    MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, etag);
    MHD_add_response_header(resp, "X-Cache", "HIT");
    x->hit_resp = resp;
    memcpy(x->hit_key, key, 65);
    x->hit_stamp = stamp;
    x->hit_len = len;
    x->hit_id[0] = '\0';
    *r = queue_kept_hit(c, rq, x);
    return 1;
}

/* The memoised answer's 200 on connection context x: the response object
 * x keeps for this body with its X-Request-Id replaced, else a new one that
 * x keeps.  The headers are those send_buf_ex writes for it. */
static enum MHD_Result send_memo_reused(struct MHD_Connection *c, req_t *rq, conn_ctx_t *x,
                                        const memo_t *m, int gz, const char *etag, int vary)
{
    const char *body = gz ? m->gz : m->body;
    const char *xcache = str_is(srv_cache_mode(), "off") ? "BYPASS" : "HIT";
    if (x->memo_resp && x->memo_body != body)
        conn_drop_memo(x);
    struct MHD_Response *resp = x->memo_resp;
    int in_place = 0;
    if (resp) {
        in_place = kept_request_id(resp, &x->memo_id_val, x->memo_id, rq->request_id);
        if (in_place < 0) {
            conn_drop_memo(x);
            resp = NULL;
            in_place = 0;
        }
    }
    if (!resp) {
        resp = MHD_create_response_from_buffer(gz ? m->gz_len : m->len, (void *)body,
                                               MHD_RESPMEM_PERSISTENT);
        if (!resp)
            return MHD_NO;
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");
        if (gz)
            MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_ENCODING, "gzip");
        if (vary)
            MHD_add_response_header(resp, MHD_HTTP_HEADER_VARY, MHD_HTTP_HEADER_ACCEPT_ENCODING);
        MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, etag);
        MHD_add_response_header(resp, "X-Cache", xcache);
        x->memo_resp = resp;
        x->memo_body = body;
    }
    memcpy(x->memo_id, rq->request_id, strlen(rq->request_id) + 1);
    rq->cache = xcache;
    enum MHD_Result r = queue_ex(c, rq, 200, resp, !in_place);
    if (!in_place)
        note_request_id(resp, &x->memo_id_val);
    return r;
}

/* A memoised GET answer (or 304), gzip-negotiated like send_answer; the
 * gzip form is made once, by the first request that accepts it. */
static enum MHD_Result serve_memo(struct MHD_Connection *c, req_t *rq, memo_t *m, const char *xcache)
{
    int vary = m->len >= SRV_GZIP_MIN_BYTES;
    int gz = vary && srv_gzip_accepted(rq->h_accept_encoding);
    if (gz && !__atomic_load_n(&m->gz_ready, __ATOMIC_ACQUIRE)) {
        pthread_mutex_lock(&m->mu);
        if (!m->gz_ready) {
            m->gz = srv_gzip(m->body, m->len, &m->gz_len);
            if (m->gz) {
                srv_metrics_inc(SRV_CTR_GZIP_COMPRESSIONS);
                srv_gzip_etag(m->etag, m->gz_etag, sizeof m->gz_etag);
                __atomic_store_n(&m->gz_ready, 1, __ATOMIC_RELEASE);
            }
        }
        pthread_mutex_unlock(&m->mu);
        gz = __atomic_load_n(&m->gz_ready, __ATOMIC_ACQUIRE);
    }
    const char *etag = gz ? m->gz_etag : m->etag;
    if (rq->has_inm && srv_inm_matches(c, etag))
        return send_buf_ex(c, rq, 304, NULL, "", 0, MHD_RESPMEM_PERSISTENT, etag, xcache, NULL, vary);
    /* A hit with no per-request header but the id (no CORS, not shutting
     * down, no Accept negotiation) reuses the connection's response object
     * (see conn_ctx_t). */
    conn_ctx_t *x = str_is(xcache, "HIT") && !cors_varies() && !cors_origin(c) &&
                            !srv_negotiate_has_csv(rq->ep) &&
                            !__atomic_load_n(&shutting_down, __ATOMIC_ACQUIRE)
                        ? conn_ctx(c)
                        : NULL;
    if (x)
        return send_memo_reused(c, rq, x, m, gz, etag, vary);
    return send_buf_ex(c, rq, 200, "application/json", gz ? m->gz : m->body, gz ? m->gz_len : m->len,
                       MHD_RESPMEM_PERSISTENT, etag, xcache, gz ? "gzip" : NULL, vary);
}

/* The answer of a finished (or expired/cancelled) job, after the resume. */
static enum MHD_Result answer_job(struct MHD_Connection *c, req_t *rq)
{
    leave_suspended(rq);
    srv_job_t *j = rq->job;
    /* Resumed because this client went away (an identical request's
     * computation goes on for the others): close without an answer. */
    if (srv_waiter_is_gone(&rq->waiter))
        return MHD_NO;
    srv_job_state_t st = srv_job_state(j);
    /* MISS for the request whose job computed the answer, COALESCED for
     * those that joined it (single flight). */
    const char *xcache = rq->coalesced ? "COALESCED" : "MISS";
    rq->cache = xcache;
    if (st == SRV_JOB_EXPIRED) {
        const char *running = srv_phase_words(srv_job_phase(j));
        if (running)
            return problem(c, rq, API_PROBLEM_DEADLINE_EXCEEDED, NULL, NULL,
                           "the computation did not finish within %ld ms (running: %s)",
                           cfg.deadline_ms, running);
        return problem(c, rq, API_PROBLEM_DEADLINE_EXCEEDED, NULL, NULL,
                       "the computation did not finish within %ld ms", cfg.deadline_ms);
    }
    if (st == SRV_JOB_CANCELLED)
        return problem(c, rq, API_PROBLEM_SHUTTING_DOWN, "Retry-After", "5",
                       "the daemon is shutting down; the computation was cancelled");
    if (st == SRV_JOB_ABANDONED)
        return MHD_NO; /* the client went away: close without an answer */
    if (st != SRV_JOB_DONE)
        return problem(c, rq, API_PROBLEM_INTERNAL, NULL, NULL, "job resumed in state %d", (int)st);
    if (!j->body)
        return send_problem(c, rq, &j->err, NULL, NULL);
    /* The job keeps its body until the connection drops its reference. */
    return send_answer(c, rq, j->body, j->body_len, owner_of(MHD_RESPMEM_PERSISTENT, NULL), j->key,
                       xcache);
}

static enum MHD_Result run_inline(struct MHD_Connection *c, req_t *rq, const api_endpoint_t *ep,
                                  void *req, const char *key, int is_get)
{
    gd_budget_t budget = gd_budget_deadline(srv_mono_time() + cfg.deadline_ms / 1000.0);
    api_ctx_t ctx = { srv_blob_store(), srv_blob_get, srv_blob_put, &budget };
    api_error_t err;
    api_error_init(&err);
    json_t *answer = ep->run(req, &ctx, &err);
    if (ep->free_req)
        ep->free_req(req);
    if (!answer) {
        if (!err.status)
            api_error_set(&err, API_PROBLEM_INTERNAL, NULL, "the endpoint returned no answer");
        return send_problem(c, rq, &err, NULL, NULL);
    }
    char *body = api_json_dump(answer, NULL);
    json_decref(answer);
    if (!body)
        return problem(c, rq, API_PROBLEM_INTERNAL, NULL, NULL, "could not encode the answer");
    char etag[68];
    quote_etag(key, etag);
    size_t len = strlen(body);
    size_t idx = endpoint_index(ep);
    if (is_get && key[0] && idx < n_endpoints) {
        memo_t *m = &memos[idx];
        pthread_mutex_lock(&m->mu);
        if (!m->ready) {
            m->body = body;
            m->len = len;
            snprintf(m->etag, sizeof m->etag, "%s", etag);
            __atomic_store_n(&m->ready, 1, __ATOMIC_RELEASE);
            pthread_mutex_unlock(&m->mu);
            return serve_memo(c, rq, m, "MISS");
        }
        pthread_mutex_unlock(&m->mu);
    }
    return send_answer(c, rq, body, len, owner_of(MHD_RESPMEM_MUST_FREE, body), key, "MISS");
}

static int json_content_type(const char *ct);

/* ---- asynchronous jobs (server/jobs.c) ---- */

static enum MHD_Result prefer_line(void *cls, enum MHD_ValueKind kind, const char *key,
                                   const char *value)
{
    (void)kind;
    int *found = cls;
    if (!key || !value || strcasecmp(key, "Prefer") != 0)
        return MHD_YES;
    /* A list of preferences, each token[=value][; parameters] (RFC 7240). */
    for (const char *p = value; *p;) {
        while (*p == ' ' || *p == '\t' || *p == ',')
            p++;
        size_t n = strcspn(p, " \t,;=");
        if (n == 13 && strncasecmp(p, "respond-async", 13) == 0)
            *found = 1;
        p += strcspn(p, ",");
    }
    return MHD_YES;
}

static int prefers_respond_async(struct MHD_Connection *c)
{
    int found = 0;
    MHD_get_connection_values(c, MHD_HEADER_KIND, prefer_line, &found);
    return found;
}

static const char *query_arg(void *cls, const char *name)
{
    return MHD_lookup_connection_value(cls, MHD_GET_ARGUMENT_KIND, name);
}

static void stream_suspend(void *conn) { MHD_suspend_connection(conn); }
static void stream_resume(void *conn) { MHD_resume_connection(conn); }

static ssize_t stream_reader(void *cls, uint64_t pos, char *buf, size_t max)
{
    (void)pos;
    ssize_t n = srv_jobs_stream_read(cls, buf, max);
    return n < 0 ? (ssize_t)MHD_CONTENT_READER_END_OF_STREAM : n;
}

static void stream_free(void *cls) { srv_jobs_stream_free(cls); }

static enum MHD_Result send_jobs_reply(struct MHD_Connection *c, req_t *rq, srv_jobs_reply_t *out)
{
    struct MHD_Response *resp;
    if (out->stream) {
        /* NDJSON results: lines are read as items finish; the reader
         * suspends the connection while nothing is ready. */
        srv_jobs_stream_bind(out->stream, stream_suspend, stream_resume, c);
        resp = MHD_create_response_from_callback(MHD_SIZE_UNKNOWN, 16384, stream_reader, out->stream,
                                                 stream_free);
        if (!resp) {
            srv_jobs_stream_free(out->stream);
            return MHD_NO;
        }
    } else if (out->status == 204) {
        resp = MHD_create_response_from_buffer(0, "", MHD_RESPMEM_PERSISTENT);
    } else if (!out->body) {
        return problem(c, rq, API_PROBLEM_INTERNAL, NULL, NULL, "could not encode the answer");
    } else {
        resp = MHD_create_response_from_buffer(out->len, out->body, MHD_RESPMEM_MUST_FREE);
        if (!resp)
            free(out->body);
    }
    if (!resp)
        return MHD_NO;
    if (out->content_type && out->status != 204)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, out->content_type);
    if (out->location[0])
        MHD_add_response_header(resp, MHD_HTTP_HEADER_LOCATION, out->location);
    if (out->preference_applied)
        MHD_add_response_header(resp, "Preference-Applied", "respond-async");
    if (out->retry_after)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_RETRY_AFTER, out->retry_after);
    if (out->allow)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_ALLOW, out->allow);
    add_common(c, resp);
    enum MHD_Result r = queue(c, rq, out->status, resp);
    MHD_destroy_response(resp);
    return r;
}

static enum MHD_Result serve_jobs(struct MHD_Connection *c, req_t *rq)
{
    srv_jobs_reply_t out;
    srv_jobs_handle(rq->method, rq->path, hdr(c, MHD_HTTP_HEADER_ACCEPT), query_arg, c, rq->body,
                    rq->len, &out);
    return send_jobs_reply(c, rq, &out);
}

/* A compute request with Prefer: respond-async becomes a one-item job. */
static enum MHD_Result serve_async_request(struct MHD_Connection *c, req_t *rq)
{
    srv_jobs_reply_t out;
    srv_jobs_submit_request(rq->ep, rq->path, rq->body, rq->len, &out);
    return send_jobs_reply(c, rq, &out);
}

/* The answer to OPTIONS on a known resource: 204 with Allow and, for an
 * allowed origin, the CORS preflight headers. */
static enum MHD_Result send_preflight(struct MHD_Connection *c, req_t *rq, const char *allow)
{
    struct MHD_Response *resp = MHD_create_response_from_buffer(0, "", MHD_RESPMEM_PERSISTENT);
    if (!resp)
        return MHD_NO;
    MHD_add_response_header(resp, MHD_HTTP_HEADER_ALLOW, allow);
    if (cors_origin(c)) {
        MHD_add_response_header(resp, "Access-Control-Allow-Methods", allow);
        MHD_add_response_header(resp, "Access-Control-Allow-Headers", cors_allow_headers);
        MHD_add_response_header(resp, "Access-Control-Max-Age", "600");
    }
    add_common(c, resp);
    enum MHD_Result r = queue(c, rq, 204, resp);
    MHD_destroy_response(resp);
    return r;
}

/* First call of a /v1/jobs route: the same OPTIONS, API key, size and
 * content-type rules as every /v1 route. */
static enum MHD_Result jobs_first_call(struct MHD_Connection *c, req_t *rq)
{
    rq->jobs = 1;
    rq->route = srv_metrics_route_extra(SRV_ROUTE_JOBS);
    const char *allow = srv_jobs_allow(rq->path);
    if (strcmp(rq->method, "OPTIONS") == 0) {
        if (!allow)
            return problem(c, rq, API_PROBLEM_NOT_FOUND, NULL, NULL, "no resource at %s", rq->path);
        return send_preflight(c, rq, allow);
    }
    if (!authorized(c))
        return problem(c, rq, API_PROBLEM_UNAUTHORIZED, "WWW-Authenticate", "Bearer realm=\"gaitd\"",
                       "this server needs an API key: send Authorization: Bearer <key> or X-API-Key: <key>");
    if (strcmp(rq->method, "POST") != 0 || !allow)
        return serve_jobs(c, rq);
    const char *cl = hdr(c, MHD_HTTP_HEADER_CONTENT_LENGTH);
    if (cl) {
        char *end = NULL;
        unsigned long long n = strtoull(cl, &end, 10);
        if (end != cl && n > (unsigned long long)cfg.max_body)
            return problem(c, rq, API_PROBLEM_PAYLOAD_TOO_LARGE, NULL, NULL,
                           "the body has %llu bytes; the limit is %ld", n, cfg.max_body);
    }
    if (strcmp(allow, "GET, HEAD, POST, OPTIONS") == 0 &&
        !json_content_type(hdr(c, MHD_HTTP_HEADER_CONTENT_TYPE)))
        return problem(c, rq, API_PROBLEM_UNSUPPORTED_MEDIA_TYPE, "Accept-Post", "application/json",
                       "the body must be application/json (got %s)",
                       hdr(c, MHD_HTTP_HEADER_CONTENT_TYPE) ? hdr(c, MHD_HTTP_HEADER_CONTENT_TYPE)
                                                            : "no Content-Type");
    rq->phase = PH_BODY;
    return MHD_YES;
}

/* Parse, key, look up, then answer, run inline, or hand to the pool. */
static enum MHD_Result serve_endpoint(struct MHD_Connection *c, req_t *rq)
{
    const api_endpoint_t *ep = rq->ep;
    int is_get = str_is(ep->method, "GET");
    if (ep->compute && !is_get && rq->has_prefer && prefers_respond_async(c))
        return serve_async_request(c, rq);
    /* no Accept: JSON (server/negotiate.h) */
    rq->repr = rq->has_accept ? srv_negotiate(c, ep) : SRV_REPR_JSON;
    if (rq->repr == SRV_REPR_NONE)
        return problem(c, rq, API_PROBLEM_NOT_ACCEPTABLE, NULL, NULL,
                       "%s answers only %s, which the request's Accept does not allow", ep->path,
                       srv_negotiate_offered(ep));

    /* Hot path: an inline GET answer already computed. */
    if (is_get && !ep->compute) {
        size_t idx = endpoint_index(ep);
        if (idx < n_endpoints && __atomic_load_n(&memos[idx].ready, __ATOMIC_ACQUIRE)) {
            return serve_memo(c, rq, &memos[idx], "HIT");
        }
    }

    /* Hot path of a compute endpoint: a body seen before has its key
     * (server/request_memo.h), so a hit skips parse and validation. */
    char key[65];
    int looked_up = 0;
    if (ep->compute && !is_get) {
        conn_ctx_t *x = conn_ctx(c);
        if (body_key(x, ep, rq->body, rq->len, key)) {
            enum MHD_Result r;
            if (serve_hit(c, rq, x, key, &r))
                return r;
            looked_up = 1; /* a miss, counted once: computed below */
        }
    }

    json_t *body = NULL;
    if (!is_get) {
        json_error_t jerr;
        body = json_loadb(rq->body ? rq->body : "", rq->len, JSON_REJECT_DUPLICATES, &jerr);
        if (!body)
            return problem(c, rq, API_PROBLEM_MALFORMED_JSON, NULL, NULL,
                           "the body is not valid JSON: %s (line %d, column %d)", jerr.text,
                           jerr.line, jerr.column);
    }
    json_t *canonical = NULL;
    api_error_t err;
    api_error_init(&err);
    void *req = ep->parse(body, &canonical, &err);
    json_decref(body);
    if (!req) {
        json_decref(canonical);
        if (!err.status)
            api_error_set(&err, API_PROBLEM_INVALID_REQUEST, NULL, "the request was rejected");
        return send_problem(c, rq, &err, NULL, NULL);
    }
    srv_cache_key(ep, canonical, key);
    json_decref(canonical);
    if (ep->compute && !is_get && !looked_up)
        srv_request_memo_put(ep, rq->body, rq->len, key);

    if (!ep->compute)
        return run_inline(c, rq, ep, req, key, is_get);

    char etag[68];
    quote_etag(key, etag);
    int conditional = (is_get || str_is(rq->method, "HEAD")) && key[0];
    if (conditional && rq->has_inm && srv_inm_matches(c, etag)) {
        if (ep->free_req)
            ep->free_req(req);
        return send_not_modified(c, rq, etag, "HIT");
    }
    const char *cached = NULL;
    size_t clen = 0;
    uint64_t cstamp;
    srv_cache_view_t *view = NULL;
    if (key[0] && !looked_up && srv_cache_get_shared(key, 0, &cached, &clen, &cstamp, &view)) {
        if (ep->free_req)
            ep->free_req(req);
        return send_answer(c, rq, cached, clen, owner_of_lookup(view, cached), key, "HIT");
    }
    rq->cache = "MISS";
    /* Single flight (server/pool.h): an identical request already queued or
     * running takes this connection as one more waiter instead; the key is
     * made with the cache off too. */
    double deadline = srv_mono_time() + cfg.deadline_ms / 1000.0;
    rq->waiter.conn = c;
    rq->waiter.suspend = on_waiter_suspend;
    rq->waiter.resume = on_waiter_resume;
    srv_job_t *job = srv_job_new(ep, req, key, deadline, NULL, &rq->waiter);
    if (!job) {
        if (ep->free_req)
            ep->free_req(req);
        return problem(c, rq, API_PROBLEM_INTERNAL, NULL, NULL, "out of memory");
    }
    snprintf(job->log_ctx, sizeof job->log_ctx, "%s", rq->log_ctx);
    srv_job_t *joined = NULL;
    srv_submit_t sub = srv_pool_submit(job, &joined);
    if (sub == SRV_SUBMIT_JOINED) {
        srv_job_unref(job);
        job = joined;
        rq->coalesced = 1;
    }
    if (sub == SRV_SUBMIT_REFUSED) {
        srv_job_unref(job);
        if (__atomic_load_n(&shutting_down, __ATOMIC_ACQUIRE))
            return problem(c, rq, API_PROBLEM_SHUTTING_DOWN, "Retry-After", "5",
                           "the daemon is shutting down");
        return problem(c, rq, API_PROBLEM_QUEUE_FULL, "Retry-After", "1",
                       "all %d workers are busy and the queue of %d is full; retry later",
                       cfg.workers, cfg.queue);
    }
    rq->job = job;
    rq->suspended = 1;
    rq->phase = PH_WAIT;
    return MHD_YES;
}

static int json_content_type(const char *ct)
{
    if (!ct)
        return 0;
    while (*ct == ' ')
        ct++;
    if (strncasecmp(ct, "application/json", 16) != 0)
        return 0;
    const char *p = ct + 16;
    while (*p == ' ' || *p == '\t')
        p++;
    return *p == '\0' || *p == ';';
}

/* ---- strict framing ----
 *
 * Behind a proxy, a request whose length two parties can read differently
 * (request smuggling) must be refused, not guessed: libmicrohttpd 0.9.75
 * takes Transfer-Encoding over Content-Length, the first of two
 * Content-Lengths, and reads a body of unknown length until the client
 * closes for any Transfer-Encoding but chunked.  Every header is visible on
 * the first handler call, so the checks are made there.  The missing Host
 * of HTTP/1.1 is checked here too (rather than by MHD_OPTION_STRICT_FOR_CLIENT,
 * whose 400 is an HTML page) so that every refusal is problem+json.
 * libmicrohttpd cuts a header value at a NUL byte before gaitd sees it:
 * "X-API-Key: k\0junk" reads as "k", which grants nothing the sender did
 * not already send in full. */

typedef struct {
    int n_length, n_encoding, n_host;
    int length_bad;           /* not a plain decimal, or two that differ */
    unsigned long long length;
    const char *encoding;
    /* Seen on the same walk, so that a request without them is spared
     * the walks of Accept negotiation and of Prefer, and the lookups of the
     * others. */
    int has_accept, has_prefer, has_inm;
    const char *request_id, *content_type, *accept_encoding;
} framing_t;

static int trimmed_equal_ci(const char *v, const char *word)
{
    while (*v == ' ' || *v == '\t')
        v++;
    size_t n = value_len(v), wl = strlen(word);
    return n == wl && strncasecmp(v, word, wl) == 0;
}

static enum MHD_Result framing_line(void *cls, enum MHD_ValueKind kind, const char *key,
                                    const char *value)
{
    (void)kind;
    framing_t *f = cls;
    if (!key)
        return MHD_YES;
    if (!value)
        value = "";
    /* The first letter sorts out the fields of no interest at once. */
    switch (key[0] | 0x20) {
    case 'a':
        if (str_is_ci(key, MHD_HTTP_HEADER_ACCEPT))
            f->has_accept = 1;
        else if (!f->accept_encoding && str_is_ci(key, MHD_HTTP_HEADER_ACCEPT_ENCODING))
            f->accept_encoding = value;
        return MHD_YES;
    case 'i':
        f->has_inm |= str_is_ci(key, MHD_HTTP_HEADER_IF_NONE_MATCH);
        return MHD_YES;
    case 'p':
        f->has_prefer |= str_is_ci(key, "Prefer");
        return MHD_YES;
    case 'x':
        if (!f->request_id && str_is_ci(key, "X-Request-Id"))
            f->request_id = value;
        return MHD_YES;
    case 'c':
    case 't':
    case 'h':
        break;
    default:
        return MHD_YES;
    }
    if (!f->content_type && str_is_ci(key, MHD_HTTP_HEADER_CONTENT_TYPE)) {
        f->content_type = value;
    } else if (str_is_ci(key, MHD_HTTP_HEADER_CONTENT_LENGTH)) {
        const char *p = value;
        while (*p == ' ' || *p == '\t')
            p++;
        size_t n = value_len(p);
        unsigned long long v = 0;
        int ok = n > 0 && n <= 19;
        for (size_t i = 0; ok && i < n; i++) {
            if (!isdigit((unsigned char)p[i]))
                ok = 0;
            else
                v = v * 10 + (unsigned)(p[i] - '0');
        }
        if (!ok || (f->n_length > 0 && v != f->length))
            f->length_bad = 1;
        f->length = v;
        f->n_length++;
    } else if (str_is_ci(key, MHD_HTTP_HEADER_TRANSFER_ENCODING)) {
        f->encoding = value;
        f->n_encoding++;
    } else if (str_is_ci(key, MHD_HTTP_HEADER_HOST)) {
        f->n_host++;
    }
    return MHD_YES;
}

/* 0 when the framing is unambiguous (rq->has_body says whether a body
 * follows), else the refusal's reason with its text in why. */
static int framing_problem(struct MHD_Connection *c, const char *version, req_t *rq,
                           char *why, size_t len)
{
    framing_t f;
    memset(&f, 0, sizeof f);
    MHD_get_connection_values(c, MHD_HEADER_KIND, framing_line, &f);
    rq->has_body = f.n_encoding > 0 || (f.n_length > 0 && f.length > 0);
    rq->has_accept = f.has_accept;
    rq->has_prefer = f.has_prefer;
    rq->h_request_id = f.request_id;
    rq->h_content_type = f.content_type;
    rq->h_accept_encoding = f.accept_encoding;
    rq->has_inm = f.has_inm;
    rq->has_length = f.n_length > 0;
    rq->length = f.length;
    if (f.n_length > 0 && f.n_encoding > 0) {
        snprintf(why, len, "the request has both Content-Length and Transfer-Encoding");
        return 1 + SRV_REFUSE_BAD_FRAMING;
    }
    if (f.length_bad) {
        snprintf(why, len, f.n_length > 1 ? "the request has Content-Length headers that differ"
                                          : "Content-Length is not a decimal number of bytes");
        return 1 + SRV_REFUSE_BAD_FRAMING;
    }
    if (f.n_encoding > 1 || (f.n_encoding == 1 && !trimmed_equal_ci(f.encoding, "chunked"))) {
        snprintf(why, len, "the only Transfer-Encoding accepted is chunked, once");
        return 1 + SRV_REFUSE_BAD_FRAMING;
    }
    if (f.n_host > 1) {
        snprintf(why, len, "the request has more than one Host header");
        return 1 + SRV_REFUSE_NO_HOST;
    }
    if (f.n_host == 0 && version && strcmp(version, MHD_HTTP_VERSION_1_1) == 0) {
        snprintf(why, len, "an HTTP/1.1 request needs a Host header");
        return 1 + SRV_REFUSE_NO_HOST;
    }
    return 0;
}

/* Counts the JSON values of a body as it arrives, so that a document too
 * big to build is refused before jansson builds it (a body of a few million
 * "[]," takes some 130 bytes of tree per 3 bytes of text).  Outside strings
 * every '[', '{' and ',' counts one: that is at least half the values of the
 * document (each container's first element is the only one not preceded by
 * a comma), so the tree is bounded by twice the count. */
static void count_values(req_t *rq, const char *p, size_t n)
{
    size_t count = rq->n_values;
    int in_string = rq->in_string, escaped = rq->escaped;
    for (size_t i = 0; i < n; i++) {
        char ch = p[i];
        if (in_string) {
            if (escaped)
                escaped = 0;
            else if (ch == '\\')
                escaped = 1;
            else if (ch == '"')
                in_string = 0;
        } else if (ch == '"') {
            in_string = 1;
        } else if (ch == '[' || ch == '{' || ch == ',') {
            count++;
        }
    }
    rq->n_values = count;
    rq->in_string = in_string;
    rq->escaped = escaped;
}

/* The first call of a request routed to endpoint ep (authorised already
 * unless check_auth): the body's type and announced size; GET requests are
 * answered right away. */
static enum MHD_Result endpoint_call(struct MHD_Connection *c, req_t *rq, const api_endpoint_t *ep,
                                     int check_auth)
{
    if (check_auth && is_v1(rq->path) && !authorized(c))
        return problem(c, rq, API_PROBLEM_UNAUTHORIZED, "WWW-Authenticate", "Bearer realm=\"gaitd\"",
                       "this server needs an API key: send Authorization: Bearer <key> or X-API-Key: <key>");
    rq->ep = ep;

    /* (the framing checked that the Content-Length fields agree) */
    if (rq->has_length && rq->length > (unsigned long long)cfg.max_body)
        return problem(c, rq, API_PROBLEM_PAYLOAD_TOO_LARGE, NULL, NULL,
                       "the body has %llu bytes; the limit is %ld", rq->length, cfg.max_body);
    if (str_is(ep->method, "POST")) {
        if (!json_content_type(rq->h_content_type))
            return problem(c, rq, API_PROBLEM_UNSUPPORTED_MEDIA_TYPE, "Accept-Post", "application/json",
                           "the body must be application/json (got %s)",
                           rq->h_content_type ? rq->h_content_type : "no Content-Type");
        rq->phase = PH_BODY;
        return MHD_YES;
    }
    return serve_endpoint(c, rq);
}

/* First call: headers are in.  Route, authorise, check the body's type and
 * announced size; GET requests are answered right away. */
static enum MHD_Result first_call(struct MHD_Connection *c, req_t *rq)
{
    const char *path = rq->path;
    const char *method = rq->method;
    conn_ctx_t *x = conn_ctx(c);
    if (x && x->route_ep && str_is(path, x->route_path) && str_is(method, x->route_method)) {
        rq->route = x->route;
        return endpoint_call(c, rq, x->route_ep, 1);
    }
    if (srv_jobs_route(path))
        return jobs_first_call(c, rq);
    infra_t infra = infra_route(path);
    int known = 0;
    const char *lookup = strcmp(method, "HEAD") == 0 ? "GET" : method;
    const api_endpoint_t *ep = NULL;
    if (infra == INFRA_NONE)
        ep = api_find(lookup, path, &known);
    else
        known = 1;
    if (ep) {
        rq->route = srv_metrics_route_api(ep);
        if (x) {
            x->route_ep = ep;
            x->route = rq->route;
            snprintf(x->route_method, sizeof x->route_method, "%s", method);
            snprintf(x->route_path, sizeof x->route_path, "%s", path);
        }
    } else if (infra != INFRA_NONE)
        rq->route = srv_metrics_route_extra(infra == INFRA_HEALTHZ ? SRV_ROUTE_HEALTHZ
                                            : infra == INFRA_METRICS ? SRV_ROUTE_METRICS
                                                                     : SRV_ROUTE_OPENAPI);
    else {
        int k2 = 0;
        for (size_t i = 0; api_endpoints[i]; i++)
            if (strcmp(api_endpoints[i]->path, path) == 0) {
                rq->route = srv_metrics_route_api(api_endpoints[i]);
                k2 = 1;
                break;
            }
        if (!k2)
            rq->route = srv_metrics_route_extra(SRV_ROUTE_OTHER);
    }

    /* The embedded dashboard and docs (server/static.c). */
    struct MHD_Response *sresp = NULL;
    int sstatus = known ? 0 : srv_static_answer(c, method, path, &sresp);
    if (sstatus) {
        if (!sresp)
            return MHD_NO;
        add_common(c, sresp);
        enum MHD_Result r = queue(c, rq, sstatus, sresp);
        MHD_destroy_response(sresp);
        return r;
    }
    if (strcmp(method, "OPTIONS") == 0) {
        if (!known)
            return problem(c, rq, API_PROBLEM_NOT_FOUND, NULL, NULL, "no resource at %s", path);
        char allow[64];
        allow_list(path, allow, sizeof allow);
        return send_preflight(c, rq, allow);
    }
    if (is_v1(path) && !authorized(c))
        return problem(c, rq, API_PROBLEM_UNAUTHORIZED, "WWW-Authenticate", "Bearer realm=\"gaitd\"",
                       "this server needs an API key: send Authorization: Bearer <key> or X-API-Key: <key>");
    if (!known)
        return problem(c, rq, API_PROBLEM_NOT_FOUND, NULL, NULL, "no resource at %s", path);
    if (infra != INFRA_NONE && strcmp(lookup, "GET") != 0) {
        char allow[64];
        allow_list(path, allow, sizeof allow);
        return problem(c, rq, API_PROBLEM_METHOD_NOT_ALLOWED, "Allow", allow,
                       "%s does not accept %s (allowed: %s)", path, method, allow);
    }
    if (infra == INFRA_HEALTHZ)
        return serve_healthz(c, rq);
    if (infra == INFRA_METRICS)
        return serve_metrics(c, rq);
    if (infra == INFRA_OPENAPI)
        return serve_openapi(c, rq);
    if (!ep) {
        char allow[64];
        allow_list(path, allow, sizeof allow);
        return problem(c, rq, API_PROBLEM_METHOD_NOT_ALLOWED, "Allow", allow,
                       "%s does not accept %s (allowed: %s)", path, method, allow);
    }
    return endpoint_call(c, rq, ep, 0);
}

/* The request's id and client, for its headers and every log line. */
static void start_trace(struct MHD_Connection *c, conn_ctx_t *x, req_t *rq)
{
    const char *id = rq->h_request_id;
    if (id && valid_request_id(id)) {
        size_t n = value_len(id);
        memcpy(rq->request_id, id, n);
        rq->request_id[n] = '\0';
    } else {
        new_request_id(rq->request_id);
    }
    /* The peer of a connection does not change: formatted once. */
    if (x && !x->client[0])
        client_address(c, x->client, sizeof x->client);
    if (x)
        memcpy(rq->client, x->client, sizeof rq->client);
    else
        client_address(c, rq->client, sizeof rq->client);
    /* "request_id=%s client=%s": both fit (see the _Static_assert after req_t) */
    char *p = rq->log_ctx;
    size_t il = strlen(rq->request_id), cl = strlen(rq->client);
    memcpy(p, "request_id=", 11);
    memcpy(p + 11, rq->request_id, il);
    memcpy(p + 11 + il, " client=", 8);
    memcpy(p + 19 + il, rq->client, cl + 1);
    srv_log_context(rq->log_ctx);
}

static enum MHD_Result handler(void *cls, struct MHD_Connection *c, const char *url,
                               const char *method, const char *version, const char *upload_data,
                               size_t *upload_data_size, void **con_cls)
{
    (void)cls;
    req_t *rq = *con_cls;
    if (!rq) {
        conn_ctx_t *x = conn_ctx(c);
        if (x && !x->req_busy) {
            rq = &x->req;
            memset(rq, 0, sizeof *rq);
            rq->is_conn = 1;
            x->req_busy = 1;
        } else if (!(rq = calloc(1, sizeof *rq))) {
            return MHD_NO;
        }
        *con_cls = rq;
        __atomic_fetch_add(my_active(), 1, __ATOMIC_ACQ_REL);
        rq->t0 = srv_mono_time();
        rq->cache = "-";
        size_t ml = strnlen(method, sizeof rq->method - 1), ul = strnlen(url, sizeof rq->path - 1);
        memcpy(rq->method, method, ml);
        memcpy(rq->path, url, ul);
        /* The decoded path goes into a quoted log field: keep it one token. */
        for (char *p = rq->path; *p; p++)
            if (*p == '"' || (unsigned char)*p < 0x20 || *p == 0x7f)
                *p = '?';
        rq->conn = x ? x->watch : NULL;
        char why[128];
        int bad = framing_problem(c, version, rq, why, sizeof why);
        start_trace(c, x, rq);
        /* The request line and headers are in: the header deadline is met. */
        srv_watch_headers_done(rq->conn, rq->has_body && !bad);
        if (bad) {
            srv_metrics_refused((srv_refuse_reason_t)(bad - 1));
            rq->route = srv_metrics_route_extra(SRV_ROUTE_OTHER);
            return problem(c, rq, API_PROBLEM_BAD_REQUEST, NULL, NULL, "%s", why);
        }
        if (str_is(method, "POST"))
            return first_call(c, rq);
        rq->phase = PH_DEFER;
        return MHD_YES;
    }
    switch (rq->phase) {
    case PH_DEFER:
        /* A body on a GET is read and ignored, but still size-limited. */
        if (*upload_data_size) {
            srv_watch_body_bytes(rq->conn, *upload_data_size);
            rq->len += *upload_data_size;
            *upload_data_size = 0;
            if (rq->len > (size_t)cfg.max_body)
                rq->too_large = 1;
            return MHD_YES;
        }
        if (rq->has_body) /* else srv_watch_headers_done has set the phase */
            srv_watch_request_read(rq->conn);
        if (rq->too_large)
            return problem(c, rq, API_PROBLEM_PAYLOAD_TOO_LARGE, NULL, NULL,
                           "the body is larger than the limit of %ld bytes", cfg.max_body);
        rq->len = 0;
        return first_call(c, rq);
    case PH_BODY:
        if (*upload_data_size) {
            size_t n = *upload_data_size;
            *upload_data_size = 0;
            srv_watch_body_bytes(rq->conn, n);
            if (rq->too_large || rq->too_many_values)
                return MHD_YES;
            /* Each value counted is a byte ('[', '{' or ','): a body no
             * longer than the limit cannot exceed it, and is counted only
             * once it is longer, from its first byte (all of it is still
             * in rq->body then). */
            if (rq->len + n > (size_t)cfg.max_json_values) {
                if (!rq->counted)
                    count_values(rq, rq->body, rq->len);
                rq->counted = 1;
                count_values(rq, upload_data, n);
                if (rq->n_values > (size_t)cfg.max_json_values)
                    rq->too_many_values = 1;
            }
            if (rq->len + n > (size_t)cfg.max_body)
                rq->too_large = 1;
            if (rq->too_large || rq->too_many_values) {
                /* The rest is read and dropped, then refused (libmicrohttpd
                 * 0.9.75 cannot answer before the body is read). */
                if (!rq->body_is_conn)
                    free(rq->body);
                rq->body = NULL;
                rq->body_is_conn = 0;
                rq->len = rq->cap = 0;
                return MHD_YES;
            }
            if (!rq->body) {
                conn_ctx_t *x = conn_ctx(c);
                if (x && !x->rbuf && (x->rbuf = malloc(CONN_BODY_BUF)) != NULL)
                    x->rcap = CONN_BODY_BUF;
                if (x && x->rbuf) {
                    rq->body = x->rbuf;
                    rq->cap = x->rcap;
                    rq->body_is_conn = 1;
                }
            }
            if (rq->len + n + 1 > rq->cap) {
                size_t cap = rq->cap ? rq->cap : 4096;
                while (cap < rq->len + n + 1)
                    cap *= 2;
                char *nb = rq->body_is_conn ? malloc(cap) : realloc(rq->body, cap);
                if (!nb)
                    return MHD_NO;
                if (rq->body_is_conn)
                    memcpy(nb, rq->body, rq->len);
                rq->body = nb;
                rq->cap = cap;
                rq->body_is_conn = 0;
            }
            memcpy(rq->body + rq->len, upload_data, n);
            rq->len += n;
            rq->body[rq->len] = '\0';
            return MHD_YES;
        }
        srv_watch_request_read(rq->conn);
        if (rq->too_large)
            return problem(c, rq, API_PROBLEM_PAYLOAD_TOO_LARGE, NULL, NULL,
                           "the body is larger than the limit of %ld bytes", cfg.max_body);
        if (rq->too_many_values) {
            srv_metrics_refused(SRV_REFUSE_TOO_MANY_VALUES);
            return problem(c, rq, API_PROBLEM_PAYLOAD_TOO_LARGE, NULL, NULL,
                           "the body holds more than %ld JSON values (arrays, objects and list "
                           "elements); that is the limit", cfg.max_json_values);
        }
        return rq->jobs ? serve_jobs(c, rq) : serve_endpoint(c, rq);
    case PH_WAIT:
        return answer_job(c, rq);
    case PH_NEW:
    case PH_ANSWERED:
        break;
    }
    if (*upload_data_size)
        *upload_data_size = 0;
    return MHD_YES;
}

/* The handler with the request's log context set for what it logs (a new
 * request's is set once its id is known). */
static enum MHD_Result traced_handler(void *cls, struct MHD_Connection *c, const char *url,
                                      const char *method, const char *version,
                                      const char *upload_data, size_t *upload_data_size,
                                      void **con_cls)
{
    const req_t *rq = *con_cls;
    srv_log_context(rq ? rq->log_ctx : NULL);
    enum MHD_Result r = handler(cls, c, url, method, version, upload_data, upload_data_size, con_cls);
    srv_log_context(NULL);
    return r;
}

/* Answers at info, 5xx at warn (the service was busy, stopping or slow) or
 * error (500: a fault of the daemon). */
static const char *answer_level(int status)
{
    return status == 500 ? "error" : status >= 500 ? "warn" : "info";
}

static void completed(void *cls, struct MHD_Connection *c, void **con_cls,
                      enum MHD_RequestTerminationCode toe)
{
    (void)cls;
    req_t *rq = *con_cls;
    if (!rq)
        return;
    *con_cls = NULL;
    if (cfg.log_requests) {
        double dt = srv_mono_time() - rq->t0;
        long us = (long)(dt * 1e6 + 0.5);
        /* A 4xx/5xx made without send_problem (the embedded files' 404
         * and 405) still names its type. */
        const char *problem = rq->problem;
        if (!problem && rq->status >= 400)
            problem = api_problem_slug(rq->status == 404   ? API_PROBLEM_NOT_FOUND
                                       : rq->status == 405 ? API_PROBLEM_METHOD_NOT_ALLOWED
                                                           : API_PROBLEM_INTERNAL);
        srv_log_request(answer_level(rq->status),
                        "method=%s path=\"%s\" status=%d dur_ms=%ld.%03ld cache=%s%s%s request_id=%s "
                        "client=%s%s", rq->method, rq->path, rq->status, us / 1000, us % 1000,
                        rq->cache, problem ? " problem=" : "", problem ? problem : "",
                        rq->request_id, rq->client,
                        toe == MHD_REQUEST_TERMINATED_COMPLETED_OK ? "" : " aborted=1");
    }
    leave_suspended(rq);
    if (rq->cap >= TRIM_AFTER_BYTES || rq->len >= TRIM_AFTER_BYTES || rq->too_large ||
        rq->too_many_values || (rq->job && rq->job->body_len >= TRIM_AFTER_BYTES))
        srv_watch_trim_soon();
    if (rq->job)
        srv_job_unref(rq->job);
    if (!rq->body_is_conn)
        free(rq->body);
    if (rq->is_conn)
        conn_ctx(c)->req_busy = 0;
    else
        free(rq);
    /* Answered (or given up): the next request's header clock starts. */
    srv_watch_request_done(conn_watch(c));
    __atomic_fetch_sub(my_active(), 1, __ATOMIC_ACQ_REL);
}

/* A connection's start and end: its slot in the watcher's table. */
/* Once shutdown has begun a new connection is closed as soon as it is
 * accepted.  This replaces MHD_quiesce_daemon plus closing the socket it
 * returns: with MHD_USE_EPOLL and a thread pool, libmicrohttpd 0.9.75's
 * worker threads may still take the listen socket out of their epoll sets
 * after quiesce has returned, and a removal that fails (the socket already
 * closed, or already removed by the other side of the race) is fatal to the
 * library: "Failed to remove listen FD from epoll set", abort.  Here the
 * listen socket is closed only by MHD_stop_daemon, after its workers have
 * stopped. */
static enum MHD_Result accept_policy(void *cls, const struct sockaddr *addr, socklen_t addrlen)
{
    (void)cls;
    (void)addr;
    (void)addrlen;
    return __atomic_load_n(&shutting_down, __ATOMIC_ACQUIRE) ? MHD_NO : MHD_YES;
}

static void notify_connection(void *cls, struct MHD_Connection *c, void **socket_context,
                              enum MHD_ConnectionNotificationCode code)
{
    (void)cls;
    if (code == MHD_CONNECTION_NOTIFY_STARTED) {
        const union MHD_ConnectionInfo *i = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
        conn_ctx_t *x = calloc(1, sizeof *x);
        if (x)
            x->watch = i ? srv_watch_open((int)i->connect_fd) : NULL;
        /* A connection the watcher does not track (out of memory) gets
         * libmicrohttpd's inactivity timeout instead of its deadlines. */
        if (!x || !x->watch)
            MHD_set_connection_option(c, MHD_CONNECTION_OPTION_TIMEOUT,
                                      (unsigned)((cfg.send_timeout_ms + 999) / 1000));
        *socket_context = x;
    } else if (code == MHD_CONNECTION_NOTIFY_CLOSED) {
        conn_ctx_t *x = *socket_context;
        if (x) {
            srv_watch_close(x->watch);
            conn_drop_memo(x);
            conn_drop_hit(x);
            free(x->rbuf);
            free(x);
        }
        *socket_context = NULL;
    }
}

/* Descriptors kept free of connections: listening sockets, epoll and
 * inter-thread pipes, the cache's SQLite files, logs. */
static long fd_reserve(const srv_config_t *c)
{
    return 64 + 4L * (c->http_threads + c->workers);
}

/* The connection limit: --max-connections, lowered to fit the file limit
 * (raised toward its hard limit first), so that accept never fails for
 * want of a descriptor while the daemon itself needs one. */
static unsigned connection_limit(const srv_config_t *c)
{
    long want = (long)c->max_connections + fd_reserve(c);
    struct rlimit rl;
    if (getrlimit(RLIMIT_NOFILE, &rl) != 0)
        return (unsigned)c->max_connections;
    if (rl.rlim_cur != RLIM_INFINITY && rl.rlim_cur < (rlim_t)want) {
        struct rlimit up = rl;
        up.rlim_cur = rl.rlim_max == RLIM_INFINITY || rl.rlim_max > (rlim_t)want ? (rlim_t)want
                                                                                 : rl.rlim_max;
        if (setrlimit(RLIMIT_NOFILE, &up) == 0)
            rl = up;
    }
    long limit = c->max_connections;
    if (rl.rlim_cur != RLIM_INFINITY && (long)rl.rlim_cur - fd_reserve(c) < limit) {
        limit = (long)rl.rlim_cur - fd_reserve(c);
        if (limit < 16)
            limit = 16;
        srv_log("warn", "msg=\"--max-connections lowered to fit the file limit\" max_connections=%d "
                "nofile=%ld effective=%ld", c->max_connections, (long)rl.rlim_cur, limit);
    }
    return (unsigned)limit;
}

static void mhd_log(void *cls, const char *fmt, va_list ap)
{
    (void)cls;
    char msg[512];
    vsnprintf(msg, sizeof msg, fmt, ap);
    size_t n = strlen(msg);
    while (n && (msg[n - 1] == '\n' || msg[n - 1] == '\r'))
        msg[--n] = '\0';
    for (char *p = msg; *p; p++)
        if (*p == '"')
            *p = '\'';
    srv_log("warn", "msg=\"libmicrohttpd: %s\"", msg);
}

int srv_http_start(const srv_config_t *c)
{
    cfg = *c;
    n_endpoints = 0;
    while (api_endpoints[n_endpoints])
        n_endpoints++;
    memos = calloc(n_endpoints + 1, sizeof *memos);
    if (!memos)
        return -1;
    for (size_t i = 0; i < n_endpoints; i++)
        pthread_mutex_init(&memos[i].mu, NULL);
    srv_request_memo_open(strcmp(cfg.cache, "off") == 0 ? 0 : REQUEST_MEMO_BYTES);

    struct addrinfo hints, *ai = NULL;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
    char port[16];
    snprintf(port, sizeof port, "%d", cfg.port);
    int gai = getaddrinfo(cfg.host, port, &hints, &ai);
    if (gai != 0 || !ai) {
        srv_log("error", "msg=\"cannot resolve --host\" host=\"%s\" error=\"%s\"", cfg.host,
                gai_strerror(gai));
        return -1;
    }
    unsigned max_conns = connection_limit(&cfg);
    if (srv_watch_start(max_conns + 16, cfg.header_timeout_ms / 1000.0, cfg.min_body_rate,
                        cfg.send_timeout_ms / 1000.0) != 0) {
        srv_log("error", "msg=\"cannot start the connection watcher\"");
        freeaddrinfo(ai);
        return -1;
    }
    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_EPOLL | MHD_ALLOW_SUSPEND_RESUME |
                     MHD_USE_ITC | MHD_USE_ERROR_LOG | MHD_USE_TURBO;
    if (ai->ai_family == AF_INET6)
        flags |= MHD_USE_IPv6;
    mhd = MHD_start_daemon(flags, (uint16_t)cfg.port, accept_policy, NULL, traced_handler, NULL,
                           MHD_OPTION_EXTERNAL_LOGGER, mhd_log, NULL,
                           MHD_OPTION_SOCK_ADDR, ai->ai_addr,
                           MHD_OPTION_THREAD_POOL_SIZE, (unsigned)cfg.http_threads,
                           MHD_OPTION_NOTIFY_COMPLETED, completed, NULL,
                           MHD_OPTION_NOTIFY_CONNECTION, notify_connection, NULL,
                           MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)0, /* see watch.h */
                           MHD_OPTION_CONNECTION_LIMIT, max_conns,
                           MHD_OPTION_PER_IP_CONNECTION_LIMIT, (unsigned)cfg.per_ip_connections,
                           MHD_OPTION_LISTEN_BACKLOG_SIZE, (unsigned)1024,
                           MHD_OPTION_END);
    freeaddrinfo(ai);
    if (!mhd) {
        srv_log("error", "msg=\"cannot start the HTTP server\" host=\"%s\" port=%d", cfg.host, cfg.port);
        return -1;
    }
    return 0;
}

int srv_http_port(void)
{
    const union MHD_DaemonInfo *i = mhd ? MHD_get_daemon_info(mhd, MHD_DAEMON_INFO_BIND_PORT) : NULL;
    return i ? (int)i->port : cfg.port;
}

void srv_http_quiesce(void)
{
    /* From here accept_policy turns every new connection away. */
    __atomic_store_n(&shutting_down, 1, __ATOMIC_RELEASE);
}

int srv_http_wait_idle(double timeout_s)
{
    double until = srv_mono_time() + timeout_s;
    while (__atomic_load_n(&n_suspended, __ATOMIC_ACQUIRE) > 0 ||
           active_total() > 0) {
        if (srv_mono_time() > until)
            return 0;
        usleep(5000);
    }
    return 1;
}

void srv_http_stop(void)
{
    if (mhd)
        MHD_stop_daemon(mhd);
    mhd = NULL;
    /* After MHD_stop_daemon: no connection is open, none will be. */
    srv_watch_stop();
    for (size_t i = 0; memos && i < n_endpoints; i++) {
        free(memos[i].body);
        free(memos[i].gz);
        pthread_mutex_destroy(&memos[i].mu);
    }
    free(memos);
    memos = NULL;
    srv_request_memo_close();
}
