/* test_server_limits: what one hostile or broken client can do to the
 * daemon, through the real daemon on loopback.
 *
 * - Slow-loris: thousands of connections from 127.0.0.1 that never finish
 *   their request headers hold at most --per-ip-connections slots, so a
 *   client connecting from 127.0.0.2 is served at once; the header deadline
 *   then closes them although bytes keep coming (it does not restart on
 *   every byte), and a body slower than --min-body-rate is closed too.
 * - Big bodies: four clients sending, for 10 s, a 16.5 MB body of 5.5
 *   million empty arrays (under --max-body) are refused 413 as the body
 *   streams in, without the document being built: /healthz stays fast (p99
 *   under 50 ms) and the daemon's RSS under a bound (both below).  The largest
 *   request the API accepts (100,000 shapes) still fits the default value
 *   limit.
 * - Strict HTTP: ambiguous framing and a missing Host are refused 400
 *   problem+json (an unknown Transfer-Encoding does not hang), and a NUL in
 *   a header value is cut there by libmicrohttpd, which lets no key through
 *   that was not sent whole.
 * - The value limit at its edge: with --max-json-values 16 a body with
 *   16 counted values ('[', '{' and ',' outside strings: the count the limit
 *   is documented by) is let through to the endpoint, one with 17 is
 *   refused 413, also when its first part arrives alone (under the limit)
 *   and the second crosses it; commas inside strings do not count.
 * - Answers nobody reads: a client that sends a request and never reads the
 *   answer is closed once the answer has made no progress for
 *   --send-timeout-ms; one that reads slowly but steadily gets all of it.
 * Times printed are for the record; the assertions are the contracts (served
 * at all within a few seconds, p99 < 50 ms, RSS bound). */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include "api.h"
#include "daemon.h"

/* 1 when the daemon closed fd (EOF or reset is readable), without blocking. */
static int peer_closed(int fd)
{
    struct pollfd p = { fd, POLLIN | POLLRDHUP, 0 };
    if (poll(&p, 1, 0) <= 0)
        return 0;
    char c;
    ssize_t n = recv(fd, &c, 1, MSG_DONTWAIT | MSG_PEEK);
    return n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
}

/* ---- slow-loris ---- */

#define N_LORIS 3000
#define PER_IP 256

static int count_open(const int *fds, int n)
{
    int open_ = 0;
    for (int i = 0; i < n; i++)
        if (fds[i] >= 0 && !peer_closed(fds[i]))
            open_++;
    return open_;
}

static void test_slow_loris(void **state)
{
    (void)state;
    /* The test holds N_LORIS sockets; the daemon inherits the raised limit. */
    struct rlimit rl;
    assert_int_equal(getrlimit(RLIMIT_NOFILE, &rl), 0);
    rlim_t need = N_LORIS + 512;
    assert_true(rl.rlim_max == RLIM_INFINITY || rl.rlim_max >= need);
    if (rl.rlim_cur < need) {
        rl.rlim_cur = need;
        assert_int_equal(setrlimit(RLIMIT_NOFILE, &rl), 0);
    }
    td_daemon_t d;
    char flags[160];
    /* --max-connections below N_LORIS: without a per-address limit the
     * slow connections alone would fill every slot. */
    snprintf(flags, sizeof flags, "--max-connections 1024 --per-ip-connections %d "
                                  "--header-timeout-ms 2000 --log-requests 0", PER_IP);
    assert_int_equal(td_daemon_start(&d, flags), 0);

    static int fds[N_LORIS];
    static const char partial[] = "GET /healthz HTTP/1.1\r\nHo";
    for (int i = 0; i < N_LORIS; i++) {
        fds[i] = td_connect_from(&d, "127.0.0.1");
        assert_true(fds[i] >= 0);
        /* One byte of the request line, as a slow-loris does. */
        (void)send(fds[i], partial, 1, MSG_NOSIGNAL);
    }
    double t0 = td_now();
    td_response_t r;
    int rc = td_raw_request(&d, "127.0.0.2", "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n", 35, 5.0, &r);
    double served = td_now() - t0;
    fprintf(stderr, "  %d slow connections from 127.0.0.1; a client from 127.0.0.2 was served in "
                    "%.3f s (status %ld)\n", N_LORIS, served, r.status);
    assert_int_equal(rc, 0);
    assert_int_equal(r.status, 200);
    td_response_free(&r);

    /* The daemon holds at most PER_IP of them; it closed the rest at accept. */
    int held = N_LORIS;
    for (int i = 0; i < 500 && held > PER_IP; i++) {
        held = count_open(fds, N_LORIS);
        if (held > PER_IP)
            usleep(10000);
    }
    fprintf(stderr, "  connections from 127.0.0.1 the daemon kept: %d\n", held);
    assert_true(held <= PER_IP);
    assert_true(held > 0);

    /* The ones it kept keep trickling bytes, and still meet the header
     * deadline: 2 s after they connected, not after their last byte. */
    double t1 = td_now();
    int still = held;
    for (int round = 0; still > 0 && td_now() - t1 < 15.0; round++) {
        for (int i = 0; i < N_LORIS; i++)
            if (fds[i] >= 0 && !peer_closed(fds[i]))
                (void)send(fds[i], partial + 1 + (round % 20), 1, MSG_NOSIGNAL);
        usleep(200000);
        still = count_open(fds, N_LORIS);
    }
    fprintf(stderr, "  the kept slow connections were all closed %.3f s later\n", td_now() - t1);
    assert_int_equal(still, 0);
    assert_true(td_metric(&d, "gaitd_connections_closed_total{reason=\"header_deadline\"}") >= held);
    for (int i = 0; i < N_LORIS; i++)
        close(fds[i]);

    /* A slow body: headers in time, then 1 byte every 200 ms (5 B/s, under
     * --min-body-rate's default 1024 B/s): closed once the header timeout
     * has passed after the headers. */
    int fd = td_connect_from(&d, "127.0.0.1");
    assert_true(fd >= 0);
    static const char head[] = "POST /v1/connection HTTP/1.1\r\nHost: x\r\n"
                               "Content-Type: application/json\r\nContent-Length: 1000\r\n\r\n";
    assert_int_equal(send(fd, head, sizeof head - 1, MSG_NOSIGNAL), (ssize_t)(sizeof head - 1));
    double t2 = td_now();
    while (!peer_closed(fd) && td_now() - t2 < 15.0) {
        (void)send(fd, " ", 1, MSG_NOSIGNAL);
        usleep(200000);
    }
    double body_closed = td_now() - t2;
    fprintf(stderr, "  a 5 B/s body was closed after %.3f s\n", body_closed);
    assert_true(peer_closed(fd));
    close(fd);
    assert_true(td_metric(&d, "gaitd_connections_closed_total{reason=\"body_rate\"}") == 1);

    /* Normal service from 127.0.0.1 again. */
    assert_int_equal(td_get(&d, "/healthz", &r), 0);
    assert_int_equal(r.status, 200);
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* ---- big bodies ---- */

#define N_SENDERS 4
#define SEND_SECONDS 10.0
#define N_EMPTY 5500000

typedef struct {
    const td_daemon_t *d;
    const char *body;
    size_t len;
    double until;
    int sent[N_SENDERS], refused[N_SENDERS];
    double worst[N_SENDERS];
} senders_t;

static void sender(int i, void *arg)
{
    senders_t *s = arg;
    static const char *const hdrs[] = { "Content-Type: application/json", NULL };
    /* The senders yield the CPU to the daemon and the /healthz poller (nice
     * 10 for this thread only): on a machine shared with other work the
     * figure then measures the daemon, not the scheduler.  They still send
     * as fast as the daemon reads, and it must read every byte. */
    (void)setpriority(PRIO_PROCESS, (id_t)syscall(SYS_gettid), 10);
    while (td_now() < s->until) {
        td_response_t r;
        td_request_ex(s->d, "POST", "/v1/connection", hdrs, s->body, s->len, 30.0, &r);
        s->sent[i]++;
        if (r.status == 413)
            s->refused[i]++;
        if (r.seconds > s->worst[i])
            s->worst[i] = r.seconds;
        td_response_free(&r);
    }
}

typedef struct {
    senders_t *s;
} bg_t;

static void *senders_main(void *p)
{
    td_parallel(N_SENDERS, sender, ((bg_t *)p)->s);
    return NULL;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static char *shapes_text(int n)
{
    size_t cap = (size_t)n * 16 + 64;
    char *b = malloc(cap);
    assert_non_null(b);
    size_t len = (size_t)snprintf(b, cap, "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[");
    for (int i = 0; i < n; i++)
        len += (size_t)snprintf(b + len, cap - len, "%s[0.%03d,-0.5]", i ? "," : "", i % 1000);
    snprintf(b + len, cap - len, "]}");
    return b;
}

/* RSS bound: an idle daemon is under 10 MB; a document of 5.5 million
 * arrays built by jansson took 0.7 GB per request (1.5 GB with four
 * senders).  With the value count the daemon holds per sender at most the
 * body read before the limit is crossed (1.2 MB of "[],") plus
 * libmicrohttpd's buffers: 100 MB leaves room for the allocator.  Under
 * AddressSanitizer freed memory sits in its quarantine (256 MB by default)
 * and every allocation has redzones and shadow, so the bound there is 640 MB
 * (still under half the unbounded figure). */
#if defined(__SANITIZE_ADDRESS__)
#define RSS_BOUND_KB (640L * 1024)
#else
#define RSS_BOUND_KB (100L * 1024)
#endif
/* The /healthz contract is p99 < 50 ms, for the daemon as built.  In the
 * sanitizer build every memory access is checked (p50 of /healthz alone is
 * five times the plain build's) and the four senders and the poller share
 * the same two cores with it, so there the bound is 250 ms: that run checks
 * the memory safety of the path, the plain run the latency. */
#if defined(__SANITIZE_ADDRESS__)
#define HEALTHZ_P99_S 0.250
#else
#define HEALTHZ_P99_S 0.050
#endif

static void test_big_bodies(void **state)
{
    (void)state;
    assert_true(api_find("POST", "/v1/connection", &(int){ 0 }) != NULL);
    /* {"model":{"preset":"purcell"},"shapes":[[],[],...]}: 16.5 MB. */
    size_t len = 0, cap = (size_t)N_EMPTY * 3 + 64;
    char *body = malloc(cap);
    assert_non_null(body);
    len = (size_t)snprintf(body, cap, "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[");
    for (int i = 0; i < N_EMPTY; i++) {
        if (i)
            body[len++] = ',';
        body[len++] = '[';
        body[len++] = ']';
    }
    body[len++] = ']';
    body[len++] = '}';
    body[len] = '\0';
    assert_true(len < 16777216); /* under the default --max-body */

    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--log-requests 0"), 0);
    /* The largest request the API takes fits the default value limit. */
    char *biggest = shapes_text(100000);
    json_decref(td_post_ok(&d, "/v1/connection", biggest, NULL));
    free(biggest);
    long rss0 = td_daemon_rss_kb(&d);

    senders_t s;
    memset(&s, 0, sizeof s);
    s.d = &d;
    s.body = body;
    s.len = len;
    s.until = td_now() + SEND_SECONDS;
    bg_t bg = { &s };
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, senders_main, &bg), 0);
    enum { MAX_SAMPLES = 4000 };
    static double lat[MAX_SAMPLES];
    int n = 0, healthz_ok = 0;
    long rss_max = rss0;
    while (td_now() < s.until && n < MAX_SAMPLES) {
        td_response_t r;
        td_get(&d, "/healthz", &r);
        lat[n++] = r.seconds;
        healthz_ok += r.status == 200;
        td_response_free(&r);
        long rss = td_daemon_rss_kb(&d);
        if (rss > rss_max)
            rss_max = rss;
        usleep(10000);
    }
    pthread_join(t, NULL);
    free(body);
    long rss_after = td_daemon_rss_kb(&d);
    qsort(lat, (size_t)n, sizeof lat[0], cmp_double);
    double p50 = lat[n / 2], p99 = lat[(n * 99) / 100], worst = 0;
    int sent = 0, refused = 0;
    for (int i = 0; i < N_SENDERS; i++) {
        sent += s.sent[i];
        refused += s.refused[i];
        if (s.worst[i] > worst)
            worst = s.worst[i];
    }
    fprintf(stderr, "  %d big bodies sent in %.0f s by %d clients, %d refused 413 (slowest answer "
                    "%.3f s); /healthz n=%d p50 %.2f ms p99 %.2f ms; RSS idle %ld kB, max %ld kB, "
                    "after %ld kB (bound %ld kB)\n", sent, SEND_SECONDS, N_SENDERS, refused, worst, n,
            p50 * 1e3, p99 * 1e3, rss0, rss_max, rss_after, RSS_BOUND_KB);
    assert_true(sent >= N_SENDERS);
    assert_int_equal(refused, sent);
    assert_int_equal(healthz_ok, n);
    assert_true(td_metric(&d, "gaitd_requests_refused_total{reason=\"too_many_values\"}") == sent);
    assert_true(p99 < HEALTHZ_P99_S);
    assert_true(rss_max < RSS_BOUND_KB);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* ---- strict HTTP ---- */

static void expect_raw(const td_daemon_t *d, const char *raw, long status)
{
    td_response_t r;
    int rc = td_raw_request(d, NULL, raw, strlen(raw), 5.0, &r);
    if (rc != 0 || r.status != status)
        fprintf(stderr, "request %.60s...: rc %d status %ld (%s) %.200s\n", raw, rc, r.status,
                r.error, r.body ? r.body : "");
    assert_int_equal(rc, 0);
    if (status == 400)
        json_decref(td_assert_problem(&r, 400, NULL));
    else
        assert_int_equal(r.status, status);
    td_response_free(&r);
}

static void test_strict_http(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--api-key s3cret"), 0);
    /* Both framings: a proxy and the daemon could read different bodies. */
    expect_raw(&d, "POST /v1/connection HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                   "Content-Length: 5\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n", 400);
    /* Two Content-Lengths that differ. */
    expect_raw(&d, "POST /v1/connection HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                   "Content-Length: 2\r\nContent-Length: 3\r\n\r\n{}", 400);
    /* An encoding other than chunked: answered, not read until the client gives up. */
    expect_raw(&d, "POST /v1/connection HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                   "Transfer-Encoding: xchunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n", 400);
    expect_raw(&d, "POST /v1/connection HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                   "Transfer-Encoding: gzip, chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n", 400);
    /* HTTP/1.1 needs exactly one Host (RFC 9112 3.2); HTTP/1.0 none. */
    expect_raw(&d, "GET /healthz HTTP/1.1\r\n\r\n", 400);
    expect_raw(&d, "GET /healthz HTTP/1.1\r\nHost: a\r\nHost: b\r\n\r\n", 400);
    expect_raw(&d, "GET /healthz HTTP/1.0\r\n\r\n", 200);
    /* What stays accepted: chunked alone, and a repeated equal Content-Length. */
    expect_raw(&d, "POST /v1/connection HTTP/1.1\r\nHost: x\r\nX-API-Key: s3cret\r\n"
                   "Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n"
                   "2\r\n{}\r\n0\r\n\r\n", 422);
    expect_raw(&d, "POST /v1/connection HTTP/1.1\r\nHost: x\r\nX-API-Key: s3cret\r\n"
                   "Content-Type: application/json\r\nContent-Length: 2\r\nContent-Length: 2\r\n\r\n{}",
               422);
    assert_true(td_metric(&d, "gaitd_requests_refused_total{reason=\"bad_framing\"}") == 4);
    assert_true(td_metric(&d, "gaitd_requests_refused_total{reason=\"no_host\"}") == 2);

    /* A NUL inside a header value: libmicrohttpd 0.9.75 ends the value
     * there.  The whole key followed by junk reads as the key (the sender
     * knew it); a prefix of the key followed by the rest after a NUL does
     * not get in. */
    static const char whole[] = "GET /v1/models HTTP/1.1\r\nHost: x\r\nX-API-Key: s3cret\0junk\r\n\r\n";
    static const char prefix[] = "GET /v1/models HTTP/1.1\r\nHost: x\r\nX-API-Key: s3\0cret\r\n\r\n";
    td_response_t r;
    assert_int_equal(td_raw_request(&d, NULL, whole, sizeof whole - 1, 5.0, &r), 0);
    assert_int_equal(r.status, 200);
    td_response_free(&r);
    assert_int_equal(td_raw_request(&d, NULL, prefix, sizeof prefix - 1, 5.0, &r), 0);
    assert_int_equal(r.status, 401);
    td_response_free(&r);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* "[1,1,...,1]" with k elements: k counted values. */
static char *ones(int k)
{
    char *b = malloc((size_t)(2 * k + 2));
    assert_non_null(b);
    char *p = b;
    *p++ = '[';
    for (int i = 0; i < k; i++) {
        if (i)
            *p++ = ',';
        *p++ = '1';
    }
    *p++ = ']';
    *p = '\0';
    return b;
}

/* POST body to /v1/displacement in two writes (split at `split` bytes, a
 * pause between them) on one connection; the answer's status. */
static long post_in_two(const td_daemon_t *d, const char *body, size_t split)
{
    int fd = td_connect_from(d, NULL);
    assert_true(fd >= 0);
    char head[256];
    size_t len = strlen(body);
    int hl = snprintf(head, sizeof head,
                      "POST /v1/displacement HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                      "Content-Length: %zu\r\nConnection: close\r\n\r\n", len);
    assert_int_equal(write(fd, head, (size_t)hl), hl);
    assert_int_equal(write(fd, body, split), (ssize_t)split);
    usleep(100000);
    assert_int_equal(write(fd, body + split, len - split), (ssize_t)(len - split));
    char buf[4096];
    size_t n = 0;
    ssize_t k;
    while (n + 1 < sizeof buf && (k = read(fd, buf + n, sizeof buf - 1 - n)) > 0)
        n += (size_t)k;
    buf[n] = '\0';
    close(fd);
    long status = 0;
    assert_int_equal(sscanf(buf, "HTTP/1.1 %ld", &status), 1);
    return status;
}

static void test_value_limit_edge(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--max-json-values 16"), 0);
    td_response_t r;
    char *at = ones(16), *over = ones(17);
    /* 16: counted, not refused (the endpoint refuses an array instead) */
    assert_int_equal(td_post_json(&d, "/v1/displacement", at, &r), 0);
    assert_true(r.status != 413);
    json_decref(td_assert_problem(&r, r.status, NULL));
    td_response_free(&r);
    assert_int_equal(td_post_json(&d, "/v1/displacement", over, &r), 0);
    json_decref(td_assert_problem(&r, 413, NULL));
    td_response_free(&r);
    /* 13 of its bytes first (7 values, under the limit), then the rest */
    assert_int_equal(post_in_two(&d, over, 13), 413);
    assert_true(post_in_two(&d, at, 13) != 413);
    /* commas inside a string are not values: 1 counted */
    const char *in_string = "{\"model\":\",,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,\"}";
    assert_int_equal(td_post_json(&d, "/v1/displacement", in_string, &r), 0);
    assert_true(r.status != 413);
    td_response_free(&r);
    assert_true(td_metric(&d, "gaitd_requests_refused_total{reason=\"too_many_values\"}") == 2);
    free(at);
    free(over);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* ---- answers nobody reads ---- */

/* The height functions of an n x n grid, three components, no zero level:
 * some 65 bytes of JSON a grid point (10.4 MB at n = 401, more than the
 * daemon's socket buffer and the client's receive buffer hold together, so
 * that libmicrohttpd is left waiting to write). */
static char *height_request(int n)
{
    char *b = malloc(400);
    assert_non_null(b);
    snprintf(b, 400,
             "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"middle\",\"grid\":{"
             "\"phi1\":{\"from\":-2.5,\"to\":2.5,\"count\":%d},"
             "\"phi2\":{\"from\":-2.5,\"to\":2.5,\"count\":%d}},"
             "\"components\":[\"x\",\"y\",\"theta\"],\"zero_level\":false}", n, n);
    return b;
}

/* Reads what fd holds until EOF or error (the daemon closed it) or until
 * `until`; returns the bytes read, *eof set when the end came. */
static size_t drain(int fd, double until, int *eof)
{
    static char buf[1 << 16];
    size_t got = 0;
    *eof = 0;
    while (td_now() < until) {
        struct pollfd p = { fd, POLLIN, 0 };
        if (poll(&p, 1, 100) <= 0)
            continue;
        ssize_t n = recv(fd, buf, sizeof buf, 0);
        if (n <= 0) {
            *eof = 1;
            break;
        }
        got += (size_t)n;
    }
    return got;
}

static void test_stalled_reader(void **state)
{
    (void)state;
    td_daemon_t d;
    /* A header deadline far away: only the answer's deadline can close the
     * connection within the test. */
    assert_int_equal(td_daemon_start(&d, "--send-timeout-ms 1000 --header-timeout-ms 600000 "
                                         "--cache off --log-requests 0"), 0);
    char *big = height_request(401);

    /* A client that sends its request and never reads: closed once its
     * answer has made no progress for 1 s. */
    double t0 = td_now();
    int fd = td_post_unread(&d, "/v1/height-functions", big);
    double closed = td_wait_metric(&d, "gaitd_connections_closed_total{reason=\"send_stalled\"}", 1,
                                   30.0);
    double t_closed = td_now() - t0;
    fprintf(stderr, "  an answer nobody read was cut off %.3f s after its request\n", t_closed);
    assert_true(closed == 1);
    assert_true(t_closed >= 1.0);
    int eof = 0;
    size_t got = drain(fd, td_now() + 10.0, &eof);
    fprintf(stderr, "  the client then found %zu bytes and the end of the connection\n", got);
    assert_true(eof);
    close(fd);

    /* A client that reads slowly but steadily (1 MiB every 0.4 s) gets its
     * whole answer: each read lets the daemon send more, and that counts
     * as progress. */
    fd = td_post_unread(&d, "/v1/height-functions", big);
    static char buf[1 << 20];
    size_t total = 0, want = 0;
    int done = 0;
    double until = td_now() + 60.0;
    while (!done && td_now() < until) {
        usleep(400000);
        size_t chunk = 0;
        while (chunk < sizeof buf) {
            ssize_t n = recv(fd, buf, sizeof buf - chunk, MSG_DONTWAIT);
            if (n == 0) {
                done = 1;
                break;
            }
            if (n < 0)
                break;
            if (!want) { /* the head: "Content-Length: N" tells the whole size */
                const char *cl = memmem(buf, (size_t)n, "Content-Length: ", 16);
                const char *end = memmem(buf, (size_t)n, "\r\n\r\n", 4);
                assert_non_null(cl);
                assert_non_null(end);
                want = (size_t)strtoull(cl + 16, NULL, 10) + (size_t)(end + 4 - buf);
            }
            chunk += (size_t)n;
            total += (size_t)n;
        }
        if (want && total >= want)
            done = 1;
    }
    fprintf(stderr, "  a slow reader got %zu of %zu bytes\n", total, want);
    assert_true(want > 4u << 20);
    assert_true(total == want);
    assert_true(td_metric(&d, "gaitd_connections_closed_total{reason=\"send_stalled\"}") == 1);
    close(fd);
    free(big);
    assert_int_equal(td_daemon_stop(&d), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_strict_http),
        cmocka_unit_test(test_value_limit_edge),
        cmocka_unit_test(test_slow_loris),
        cmocka_unit_test(test_big_bodies),
        cmocka_unit_test(test_stalled_reader),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
