/* daemon (test support): start the real bin/gaitd on a free loopback port,
 * talk HTTP to it with libcurl, stop it with SIGTERM and report its exit
 * status.  Shared by every API test; the API only grows (add, never rename).
 *
 *   td_daemon_t d;
 *   assert_int_equal(td_daemon_start(&d, "--workers 2"), 0);
 *   td_response_t r;
 *   assert_int_equal(td_get(&d, "/v1/models", &r), 0);
 *   assert_int_equal(r.status, 200);
 *   json_t *j = td_json(&r);            // parsed body, new reference
 *   ...
 *   json_decref(j);
 *   td_response_free(&r);
 *   assert_int_equal(td_daemon_stop(&d), 0);   // SIGTERM, exit 0, no leaks
 *
 * The binary is $GAITD_BIN (tests/run.sh sets it), else bin/gaitd.  Unless
 * the flags name --cache, the daemon runs with --cache :memory:.  The daemon's
 * stderr (its request log) goes to d.log_path; set GAITD_TEST_LOG=1 to let it
 * through to the test's stderr instead. */
#ifndef TD_DAEMON_H
#define TD_DAEMON_H

#include <jansson.h>
#include <stddef.h>
#include <sys/types.h>

typedef struct {
    pid_t pid;                 /* 0 when not running */
    int port;
    char host[32];             /* "127.0.0.1" */
    char base_url[64];         /* "http://127.0.0.1:PORT" */
    char log_path[128];        /* the daemon's stderr, "" when inherited */
    int exit_status;           /* after stop: exit code, or 128+signal */
} td_daemon_t;

/* `flags` is split on whitespace (no quoting); NULL or "" for none.
 * Returns 0 once GET /healthz answers 200, -1 on failure (message on stderr). */
int td_daemon_start(td_daemon_t *d, const char *flags);
/* Same with an argv-style NULL-terminated list of extra arguments, and
 * "NAME=value" environment entries (NULL-terminated, may be NULL) set in the
 * daemon's environment only. */
int td_daemon_start_argv(td_daemon_t *d, const char *const *args, const char *const *env);
/* SIGTERM, wait (up to 60 s, then SIGKILL) and return the exit code: 0 is a
 * clean shutdown; a sanitizer build's leak report makes it non-zero; death by a
 * signal gives 128+signal.  Safe on a stopped daemon (returns the last status). */
int td_daemon_stop(td_daemon_t *d);
/* Send a signal without waiting (e.g. SIGTERM while requests are in flight);
 * then call td_daemon_wait. */
int td_daemon_kill(td_daemon_t *d, int sig);
/* Wait for the daemon to exit (up to timeout_s, then SIGKILL); exit code as above. */
int td_daemon_wait(td_daemon_t *d, double timeout_s);
/* Whole stderr log of the daemon so far (malloc'd, NUL-terminated; "" if none). */
char *td_daemon_log(const td_daemon_t *d);

/* A free TCP port on 127.0.0.1 (bound and released; small race accepted). */
int td_free_port(void);

typedef struct {
    char *name;
    char *value;
} td_header_t;

typedef struct {
    long status;               /* HTTP status, 0 when the transfer failed */
    char *body;                /* NUL-terminated (may contain NULs before body_len) */
    size_t body_len;
    td_header_t *headers;      /* response headers in order, names as sent */
    size_t n_headers;
    double seconds;            /* total transfer time */
    char error[256];           /* libcurl's message when status == 0 */
} td_response_t;

/* A request to d.  `headers` is a NULL-terminated list of "Name: value" lines
 * (may be NULL); body may be NULL (then body_len is ignored); a body is sent
 * as is, with exactly the given headers (no Content-Type is added).
 * Returns 0 when an HTTP answer arrived (whatever its status), -1 otherwise.
 * timeout_s <= 0 means 60 s.  Always initialises *out; free with td_response_free. */
int td_request_ex(const td_daemon_t *d, const char *method, const char *path,
                  const char *const *headers, const char *body, size_t body_len,
                  double timeout_s, td_response_t *out);
int td_request(const td_daemon_t *d, const char *method, const char *path,
               const char *const *headers, const char *body, td_response_t *out);
int td_get(const td_daemon_t *d, const char *path, td_response_t *out);
/* POST with Content-Type: application/json. */
int td_post_json(const td_daemon_t *d, const char *path, const char *json_text,
                 td_response_t *out);
void td_response_free(td_response_t *r);

/* Value of a response header by case-insensitive name (first one), or NULL.
 * The pointer lives as long as the response. */
const char *td_header(const td_response_t *r, const char *name);
/* The body parsed as JSON (new reference), NULL when it is not JSON. */
json_t *td_json(const td_response_t *r);

/* Checks (cmocka assertions inside) that r is an application/problem+json
 * answer with HTTP status `status`, whose body has "type", "title", "status"
 * equal to `status` and "detail"; when `field` is non-NULL, "field" must equal
 * it.  Returns the parsed body (new reference) for further checks. */
json_t *td_assert_problem(const td_response_t *r, long status, const char *field);

/* POSTs json_text to path and checks (cmocka assertions inside) that the
 * answer is 200 with a JSON body, printing the body otherwise.  Returns the
 * parsed body (new reference).  With keep non-NULL the response is left
 * there for further checks (caller frees it); otherwise it is freed. */
json_t *td_post_ok(const td_daemon_t *d, const char *path, const char *json_text,
                   td_response_t *keep);

/* The value of one Prometheus series from GET /metrics, e.g.
 * "gaitd_cache_hits_total" or
 * "gaitd_requests_total{endpoint=\"models\",status=\"200\"}" (exact text
 * before the value); -1 when the series is absent or /metrics fails. */
double td_metric(const td_daemon_t *d, const char *series);
/* Polls td_metric every 10 ms until series equals value or timeout_s has
 * passed; returns the last value read (-1 when the series is absent). */
double td_wait_metric(const td_daemon_t *d, const char *series, double value, double timeout_s);
/* CLOCK_MONOTONIC in seconds. */
double td_now(void);

/* ---- raw sockets (for what libcurl will not send) ---- */

/* A TCP connection to d from the local address source_ip (e.g. "127.0.0.2",
 * any address of 127/8 works on Linux loopback; NULL for the default).
 * Returns the socket, or -1 (message on stderr). */
int td_connect_from(const td_daemon_t *d, const char *source_ip);
/* Sends a whole POST of the JSON body to path on a new connection and
 * returns the socket without reading the answer (a request left in flight,
 * for tests of cancellation and sharing); asserts that every byte went. */
int td_post_unread(const td_daemon_t *d, const char *path, const char *body);
/* Sends raw (len bytes, as is) on a new connection from source_ip and reads
 * one answer: status line, headers, and a body of Content-Length bytes (or
 * up to the daemon's close), for at most timeout_s.  Returns 0 when a
 * status line and the whole header block arrived, -1 otherwise (out->error
 * says why: "timeout" when the daemon kept the connection open without
 * answering).  Always initialises *out; free with td_response_free. */
int td_raw_request(const td_daemon_t *d, const char *source_ip, const char *raw, size_t len,
                   double timeout_s, td_response_t *out);
/* The daemon's resident set size (VmRSS of /proc/PID/status) in kB; -1
 * when unknown. */
long td_daemon_rss_kb(const td_daemon_t *d);

/* Run n copies of fn(i, arg) on n threads at once and join them. */
void td_parallel(int n, void (*fn)(int i, void *arg), void *arg);

#endif
