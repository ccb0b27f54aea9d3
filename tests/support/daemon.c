/* daemon (test support): runs the real gaitd and speaks HTTP to it (see daemon.h). */
#define _GNU_SOURCE
#include "daemon.h"

#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <curl/curl.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <arpa/inet.h>
#include <time.h>
#include <unistd.h>

static pthread_once_t curl_once = PTHREAD_ONCE_INIT;

/* Daemons still running when the test process exits (a failed cmocka
 * assertion jumps past td_daemon_stop) are killed, never left behind. */
#define MAX_LIVE 64
static pid_t live[MAX_LIVE];
static pthread_mutex_t live_mu = PTHREAD_MUTEX_INITIALIZER;

static void kill_leftovers(void)
{
    pthread_mutex_lock(&live_mu);
    for (int i = 0; i < MAX_LIVE; i++)
        if (live[i] > 0) {
            kill(live[i], SIGKILL);
            waitpid(live[i], NULL, 0);
            live[i] = 0;
        }
    pthread_mutex_unlock(&live_mu);
}

static void live_add(pid_t pid)
{
    pthread_mutex_lock(&live_mu);
    for (int i = 0; i < MAX_LIVE; i++)
        if (live[i] == 0) {
            live[i] = pid;
            break;
        }
    pthread_mutex_unlock(&live_mu);
}

static void live_remove(pid_t pid)
{
    pthread_mutex_lock(&live_mu);
    for (int i = 0; i < MAX_LIVE; i++)
        if (live[i] == pid)
            live[i] = 0;
    pthread_mutex_unlock(&live_mu);
}

static void curl_init_once(void)
{
    curl_global_init(CURL_GLOBAL_DEFAULT);
    atexit(kill_leftovers);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void sleep_s(double s)
{
    struct timespec ts = { (time_t)s, (long)((s - (time_t)s) * 1e9) };
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {}
}

int td_free_port(void)
{
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0)
        return -1;
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    socklen_t len = sizeof a;
    int port = -1;
    if (bind(fd, (struct sockaddr *)&a, sizeof a) == 0 &&
        getsockname(fd, (struct sockaddr *)&a, &len) == 0)
        port = ntohs(a.sin_port);
    close(fd);
    return port;
}

static const char *gaitd_path(void)
{
    const char *p = getenv("GAITD_BIN");
    return p && *p ? p : "bin/gaitd";
}

static int status_of(int wstatus)
{
    if (WIFEXITED(wstatus))
        return WEXITSTATUS(wstatus);
    if (WIFSIGNALED(wstatus))
        return 128 + WTERMSIG(wstatus);
    return -1;
}

/* One attempt on one port: fork+exec, then poll /healthz. */
static int start_once(td_daemon_t *d, const char *const *args, const char *const *env)
{
    int port = td_free_port();
    if (port <= 0)
        return -1;
    d->port = port;
    snprintf(d->host, sizeof d->host, "127.0.0.1");
    snprintf(d->base_url, sizeof d->base_url, "http://127.0.0.1:%d", port);

    int inherit = getenv("GAITD_TEST_LOG") && strcmp(getenv("GAITD_TEST_LOG"), "1") == 0;
    d->log_path[0] = '\0';
    int logfd = -1;
    if (!inherit) {
        char tmpl[] = "/tmp/gaitd-test-log-XXXXXX";
        logfd = mkstemp(tmpl);
        if (logfd >= 0)
            snprintf(d->log_path, sizeof d->log_path, "%s", tmpl);
    }

    int has_cache = 0;
    size_t n = 0;
    for (; args && args[n]; n++)
        if (strcmp(args[n], "--cache") == 0 || strncmp(args[n], "--cache=", 8) == 0)
            has_cache = 1;
    const char **argv = calloc(n + 8, sizeof *argv);
    if (!argv)
        return -1;
    char portbuf[16];
    snprintf(portbuf, sizeof portbuf, "%d", port);
    size_t k = 0;
    argv[k++] = gaitd_path();
    argv[k++] = "--host";
    argv[k++] = "127.0.0.1";
    argv[k++] = "--port";
    argv[k++] = portbuf;
    if (!has_cache) {
        argv[k++] = "--cache";
        argv[k++] = ":memory:";
    }
    for (size_t i = 0; i < n; i++)
        argv[k++] = args[i];
    argv[k] = NULL;

    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    if (pid < 0) {
        free(argv);
        if (logfd >= 0)
            close(logfd);
        return -1;
    }
    if (pid == 0) {
        if (logfd >= 0) {
            dup2(logfd, 2);
            close(logfd);
        }
        int devnull = open("/dev/null", O_RDWR);
        if (devnull >= 0) {
            dup2(devnull, 0);
            dup2(devnull, 1);
            close(devnull);
        }
        for (size_t i = 0; env && env[i]; i++)
            putenv((char *)env[i]);
        execv(argv[0], (char *const *)argv);
        fprintf(stderr, "td_daemon: cannot exec %s: %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    free(argv);
    if (logfd >= 0)
        close(logfd);
    d->pid = pid;
    d->exit_status = -1;
    live_add(pid);

    /* Sanitizer builds start slowly; give them time. */
    double until = now_s() + 30.0;
    while (now_s() < until) {
        int ws;
        pid_t w = waitpid(pid, &ws, WNOHANG);
        if (w == pid) {
            live_remove(pid);
            d->pid = 0;
            d->exit_status = status_of(ws);
            return 1; /* exited: maybe the port was taken; caller may retry */
        }
        td_response_t r;
        if (td_request_ex(d, "GET", "/healthz", NULL, NULL, 0, 2.0, &r) == 0 && r.status == 200) {
            td_response_free(&r);
            return 0;
        }
        td_response_free(&r);
        sleep_s(0.02);
    }
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
    live_remove(pid);
    d->pid = 0;
    return -1;
}

int td_daemon_start_argv(td_daemon_t *d, const char *const *args, const char *const *env)
{
    pthread_once(&curl_once, curl_init_once);
    memset(d, 0, sizeof *d);
    d->exit_status = -1;
    for (int attempt = 0; attempt < 5; attempt++) {
        int rc = start_once(d, args, env);
        if (rc == 0)
            return 0;
        char *log = td_daemon_log(d);
        if (rc < 0 || attempt == 4) {
            fprintf(stderr, "td_daemon: %s did not become healthy (exit %d); its log:\n%s\n",
                    gaitd_path(), d->exit_status, log ? log : "");
            free(log);
            if (d->log_path[0])
                unlink(d->log_path);
            return -1;
        }
        free(log);
        if (d->log_path[0])
            unlink(d->log_path);
    }
    return -1;
}

int td_daemon_start(td_daemon_t *d, const char *flags)
{
    char *copy = strdup(flags ? flags : "");
    if (!copy)
        return -1;
    size_t cap = strlen(copy) / 2 + 2, n = 0;
    const char **args = calloc(cap, sizeof *args);
    if (!args) {
        free(copy);
        return -1;
    }
    char *save = NULL;
    for (char *t = strtok_r(copy, " \t\n", &save); t; t = strtok_r(NULL, " \t\n", &save))
        args[n++] = t;
    args[n] = NULL;
    int rc = td_daemon_start_argv(d, args, NULL);
    free(args);
    free(copy);
    return rc;
}

int td_daemon_kill(td_daemon_t *d, int sig)
{
    if (!d->pid)
        return -1;
    return kill(d->pid, sig);
}

int td_daemon_wait(td_daemon_t *d, double timeout_s)
{
    if (!d->pid)
        return d->exit_status;
    double until = now_s() + timeout_s;
    int ws = 0;
    for (;;) {
        pid_t w = waitpid(d->pid, &ws, WNOHANG);
        if (w == d->pid) {
            d->exit_status = status_of(ws);
            break;
        }
        if (w < 0 && errno != EINTR) {
            d->exit_status = -1;
            break;
        }
        if (now_s() > until) {
            fprintf(stderr, "td_daemon: pid %d did not exit in %.0f s; killing it\n",
                    (int)d->pid, timeout_s);
            kill(d->pid, SIGKILL);
            waitpid(d->pid, &ws, 0);
            d->exit_status = 128 + SIGKILL;
            break;
        }
        sleep_s(0.01);
    }
    live_remove(d->pid);
    d->pid = 0;
    if (d->exit_status != 0 || getenv("GAITD_TEST_KEEP_LOG")) {
        char *log = td_daemon_log(d);
        if (log && *log && d->exit_status != 0)
            fprintf(stderr, "td_daemon: exit status %d; tail of its log:\n%s\n", d->exit_status,
                    strlen(log) > 4000 ? log + strlen(log) - 4000 : log);
        free(log);
    } else if (d->log_path[0]) {
        unlink(d->log_path);
        d->log_path[0] = '\0';
    }
    return d->exit_status;
}

int td_daemon_stop(td_daemon_t *d)
{
    if (!d->pid)
        return d->exit_status;
    kill(d->pid, SIGTERM);
    return td_daemon_wait(d, 60.0);
}

char *td_daemon_log(const td_daemon_t *d)
{
    if (!d->log_path[0])
        return strdup("");
    FILE *f = fopen(d->log_path, "rb");
    if (!f)
        return strdup("");
    size_t cap = 4096, len = 0;
    char *buf = malloc(cap);
    size_t got;
    while (buf && (got = fread(buf + len, 1, cap - len - 1, f)) > 0) {
        len += got;
        if (cap - len < 2) {
            char *nb = realloc(buf, cap * 2);
            if (!nb) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = nb;
            cap *= 2;
        }
    }
    fclose(f);
    if (buf)
        buf[len] = '\0';
    return buf;
}

/* ---- HTTP ---- */

typedef struct {
    char *data;
    size_t len, cap;
} growbuf_t;

static int grow_append(growbuf_t *b, const char *p, size_t n)
{
    if (b->len + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 1024;
        while (cap < b->len + n + 1)
            cap *= 2;
        char *nd = realloc(b->data, cap);
        if (!nd)
            return -1;
        b->data = nd;
        b->cap = cap;
    }
    memcpy(b->data + b->len, p, n);
    b->len += n;
    b->data[b->len] = '\0';
    return 0;
}

static size_t on_body(char *p, size_t size, size_t nmemb, void *ud)
{
    return grow_append(ud, p, size * nmemb) == 0 ? size * nmemb : 0;
}

static size_t on_header(char *p, size_t size, size_t nmemb, void *ud)
{
    td_response_t *r = ud;
    size_t n = size * nmemb;
    /* A new status line (e.g. after "100 Continue") starts a new header set. */
    if (n >= 5 && strncmp(p, "HTTP/", 5) == 0) {
        for (size_t i = 0; i < r->n_headers; i++) {
            free(r->headers[i].name);
            free(r->headers[i].value);
        }
        r->n_headers = 0;
        return n;
    }
    const char *colon = memchr(p, ':', n);
    if (!colon)
        return n;
    size_t nlen = (size_t)(colon - p);
    const char *v = colon + 1;
    const char *end = p + n;
    while (v < end && (*v == ' ' || *v == '\t'))
        v++;
    while (end > v && (end[-1] == '\r' || end[-1] == '\n' || end[-1] == ' '))
        end--;
    td_header_t *nh = realloc(r->headers, (r->n_headers + 1) * sizeof *nh);
    if (!nh)
        return 0;
    r->headers = nh;
    nh[r->n_headers].name = strndup(p, nlen);
    nh[r->n_headers].value = strndup(v, (size_t)(end - v));
    r->n_headers++;
    return n;
}

int td_request_ex(const td_daemon_t *d, const char *method, const char *path,
                  const char *const *headers, const char *body, size_t body_len,
                  double timeout_s, td_response_t *out)
{
    pthread_once(&curl_once, curl_init_once);
    memset(out, 0, sizeof *out);
    CURL *c = curl_easy_init();
    if (!c) {
        snprintf(out->error, sizeof out->error, "curl_easy_init failed");
        out->body = strdup("");
        return -1;
    }
    char url[1024];
    snprintf(url, sizeof url, "%s%s", d->base_url, path);
    growbuf_t b = { 0 };
    grow_append(&b, "", 0);
    struct curl_slist *hl = NULL;
    for (size_t i = 0; headers && headers[i]; i++)
        hl = curl_slist_append(hl, headers[i]);
    /* libcurl would otherwise add "Expect: 100-continue" to big bodies. */
    hl = curl_slist_append(hl, "Expect:");
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(c, CURLOPT_NOPROXY, "*");
    curl_easy_setopt(c, CURLOPT_TIMEOUT_MS, (long)((timeout_s > 0 ? timeout_s : 60.0) * 1000));
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, on_body);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, &b);
    curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, on_header);
    curl_easy_setopt(c, CURLOPT_HEADERDATA, out);
    /* Bodies over 1 MB go with "Expect: 100-continue".  libcurl's default
     * wait for the answer is 1 s; on a loaded machine the daemon's early 413
     * can come later, and a body sent meanwhile meets a closed connection
     * (no answer at all).  Waiting as long as the request may take keeps the
     * exchange what the test meant it to be. */
    curl_easy_setopt(c, CURLOPT_EXPECT_100_TIMEOUT_MS,
                     (long)((timeout_s > 0 ? timeout_s : 60.0) * 1000));
    if (strcmp(method, "HEAD") == 0)
        curl_easy_setopt(c, CURLOPT_NOBODY, 1L);
    else if (strcmp(method, "GET") != 0)
        curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method);
    if (body) {
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
        curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)body_len);
        if (strcmp(method, "POST") == 0)
            curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, NULL);
        else
            curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method);
        /* Without an explicit Content-Type libcurl would add a form type;
         * "Content-Type:" (empty) suppresses it unless the caller set one. */
        int has_ct = 0;
        for (size_t i = 0; headers && headers[i]; i++)
            if (strncasecmp(headers[i], "Content-Type:", 13) == 0)
                has_ct = 1;
        if (!has_ct)
            hl = curl_slist_append(hl, "Content-Type:");
    }
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, hl);
    double t0 = now_s();
    CURLcode rc = curl_easy_perform(c);
    out->seconds = now_s() - t0;
    if (rc == CURLE_OK) {
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &out->status);
    } else {
        snprintf(out->error, sizeof out->error, "%s", curl_easy_strerror(rc));
        out->status = 0;
    }
    curl_slist_free_all(hl);
    curl_easy_cleanup(c);
    out->body = b.data ? b.data : strdup("");
    out->body_len = b.len;
    return rc == CURLE_OK ? 0 : -1;
}

int td_request(const td_daemon_t *d, const char *method, const char *path,
               const char *const *headers, const char *body, td_response_t *out)
{
    return td_request_ex(d, method, path, headers, body, body ? strlen(body) : 0, 0, out);
}

int td_get(const td_daemon_t *d, const char *path, td_response_t *out)
{
    return td_request(d, "GET", path, NULL, NULL, out);
}

int td_post_json(const td_daemon_t *d, const char *path, const char *json_text,
                 td_response_t *out)
{
    static const char *const h[] = { "Content-Type: application/json", NULL };
    return td_request(d, "POST", path, h, json_text ? json_text : "", out);
}

void td_response_free(td_response_t *r)
{
    if (!r)
        return;
    free(r->body);
    for (size_t i = 0; i < r->n_headers; i++) {
        free(r->headers[i].name);
        free(r->headers[i].value);
    }
    free(r->headers);
    memset(r, 0, sizeof *r);
}

const char *td_header(const td_response_t *r, const char *name)
{
    for (size_t i = 0; i < r->n_headers; i++)
        if (strcasecmp(r->headers[i].name, name) == 0)
            return r->headers[i].value;
    return NULL;
}

json_t *td_json(const td_response_t *r)
{
    if (!r->body)
        return NULL;
    json_error_t e;
    return json_loadb(r->body, r->body_len, 0, &e);
}

json_t *td_assert_problem(const td_response_t *r, long status, const char *field)
{
    if (r->status != status)
        fprintf(stderr, "td_assert_problem: expected %ld, got %ld: %s\n", status, r->status,
                r->body ? r->body : "");
    assert_int_equal(r->status, status);
    const char *ct = td_header(r, "Content-Type");
    assert_non_null(ct);
    assert_true(strncmp(ct, "application/problem+json", 24) == 0);
    json_t *j = td_json(r);
    assert_non_null(j);
    assert_true(json_is_object(j));
    assert_true(json_is_string(json_object_get(j, "type")));
    assert_true(strncmp(json_string_value(json_object_get(j, "type")), "urn:gaitd:problem:", 18) == 0);
    assert_true(json_is_string(json_object_get(j, "title")));
    assert_true(json_is_string(json_object_get(j, "detail")));
    assert_int_equal(json_integer_value(json_object_get(j, "status")), status);
    if (field) {
        json_t *f = json_object_get(j, "field");
        if (!json_is_string(f) || strcmp(json_string_value(f), field) != 0)
            fprintf(stderr, "td_assert_problem: expected field %s in %s\n", field, r->body);
        assert_true(json_is_string(f));
        assert_string_equal(json_string_value(f), field);
    }
    return j;
}

json_t *td_post_ok(const td_daemon_t *d, const char *path, const char *json_text,
                   td_response_t *keep)
{
    td_response_t local, *r = keep ? keep : &local;
    assert_int_equal(td_post_json(d, path, json_text, r), 0);
    if (r->status != 200)
        fprintf(stderr, "td_post_ok %s: unexpected %ld: %s\n", path, r->status,
                r->body ? r->body : "");
    assert_int_equal(r->status, 200);
    json_t *j = td_json(r);
    assert_non_null(j);
    if (!keep)
        td_response_free(&local);
    return j;
}

double td_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double td_wait_metric(const td_daemon_t *d, const char *series, double value, double timeout_s)
{
    double until = td_now() + timeout_s, v = -1;
    while ((v = td_metric(d, series)) != value && td_now() < until)
        usleep(10000);
    return v;
}

double td_metric(const td_daemon_t *d, const char *series)
{
    td_response_t r;
    double v = -1;
    if (td_get(d, "/metrics", &r) == 0 && r.status == 200) {
        size_t n = strlen(series);
        for (const char *line = r.body; line && *line;) {
            const char *eol = strchr(line, '\n');
            if (strncmp(line, series, n) == 0 && line[n] == ' ') {
                v = strtod(line + n + 1, NULL);
                break;
            }
            line = eol ? eol + 1 : NULL;
        }
    }
    td_response_free(&r);
    return v;
}

typedef struct {
    int i;
    void (*fn)(int, void *);
    void *arg;
} par_t;

static void *par_main(void *p)
{
    par_t *a = p;
    a->fn(a->i, a->arg);
    return NULL;
}

void td_parallel(int n, void (*fn)(int i, void *arg), void *arg)
{
    pthread_t *t = calloc((size_t)n, sizeof *t);
    par_t *a = calloc((size_t)n, sizeof *a);
    if (!t || !a) {
        free(t);
        free(a);
        for (int i = 0; i < n; i++)
            fn(i, arg);
        return;
    }
    for (int i = 0; i < n; i++) {
        a[i].i = i;
        a[i].fn = fn;
        a[i].arg = arg;
        if (pthread_create(&t[i], NULL, par_main, &a[i]) != 0) {
            t[i] = 0;
            fn(i, arg);
        }
    }
    for (int i = 0; i < n; i++)
        if (t[i])
            pthread_join(t[i], NULL);
    free(t);
    free(a);
}

/* ---- raw sockets ---- */

int td_connect_from(const td_daemon_t *d, const char *source_ip)
{
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) {
        fprintf(stderr, "td_connect_from: socket: %s\n", strerror(errno));
        return -1;
    }
    if (source_ip) {
        struct sockaddr_in src;
        memset(&src, 0, sizeof src);
        src.sin_family = AF_INET;
        if (inet_pton(AF_INET, source_ip, &src.sin_addr) != 1 ||
            bind(fd, (struct sockaddr *)&src, sizeof src) != 0) {
            fprintf(stderr, "td_connect_from: bind %s: %s\n", source_ip, strerror(errno));
            close(fd);
            return -1;
        }
    }
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)d->port);
    inet_pton(AF_INET, d->host[0] ? d->host : "127.0.0.1", &a.sin_addr);
    if (connect(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        fprintf(stderr, "td_connect_from: connect: %s\n", strerror(errno));
        close(fd);
        return -1;
    }
    return fd;
}

int td_post_unread(const td_daemon_t *d, const char *path, const char *body)
{
    int fd = td_connect_from(d, NULL);
    assert_true(fd >= 0);
    char head[256];
    int hl = snprintf(head, sizeof head,
                      "POST %s HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                      "Content-Length: %zu\r\n\r\n", path, strlen(body));
    assert_int_equal(write(fd, head, (size_t)hl), hl);
    assert_int_equal(write(fd, body, strlen(body)), (ssize_t)strlen(body));
    return fd;
}


/* Parse "HTTP/1.1 400 Reason\r\nName: value\r\n...\r\n\r\n" at buf; returns
 * the header block's length, or 0 while it is incomplete. */
static size_t parse_raw_head(const char *buf, size_t len, td_response_t *out)
{
    const char *end = NULL;
    for (size_t i = 0; i + 3 < len; i++)
        if (memcmp(buf + i, "\r\n\r\n", 4) == 0) {
            end = buf + i;
            break;
        }
    if (!end)
        return 0;
    const char *line = buf;
    const char *eol = memchr(line, '\r', (size_t)(end - line) + 1);
    if (eol && eol - line > 12 && strncmp(line, "HTTP/", 5) == 0) {
        const char *sp = memchr(line, ' ', (size_t)(eol - line));
        out->status = sp ? strtol(sp + 1, NULL, 10) : 0;
    }
    while (eol && eol < end) {
        line = eol + 2;
        eol = memchr(line, '\r', (size_t)(end - line) + 1);
        if (!eol)
            break;
        on_header((char *)line, 1, (size_t)(eol - line), out);
    }
    return (size_t)(end - buf) + 4;
}

int td_raw_request(const td_daemon_t *d, const char *source_ip, const char *raw, size_t len,
                   double timeout_s, td_response_t *out)
{
    memset(out, 0, sizeof *out);
    double t0 = now_s();
    int fd = td_connect_from(d, source_ip);
    if (fd < 0) {
        snprintf(out->error, sizeof out->error, "connect failed");
        return -1;
    }
    size_t sent = 0;
    while (sent < len) {
        ssize_t n = send(fd, raw + sent, len - sent, MSG_NOSIGNAL);
        if (n <= 0)
            break; /* the daemon may answer and close before taking it all */
        sent += (size_t)n;
    }
    growbuf_t b = { NULL, 0, 0 };
    size_t head = 0;
    long want = -1;
    int rc = -1;
    for (;;) {
        double left = t0 + timeout_s - now_s();
        if (left <= 0) {
            snprintf(out->error, sizeof out->error, "timeout");
            break;
        }
        struct pollfd p = { fd, POLLIN, 0 };
        if (poll(&p, 1, (int)(left * 1000) + 1) <= 0)
            continue;
        char chunk[16384];
        ssize_t n = recv(fd, chunk, sizeof chunk, 0);
        if (n > 0 && grow_append(&b, chunk, (size_t)n) != 0)
            break;
        if (!head && b.len && (head = parse_raw_head(b.data, b.len, out)) > 0) {
            const char *cl = td_header(out, "Content-Length");
            want = cl ? atol(cl) : -1;
        }
        if (head && want >= 0 && b.len - head >= (size_t)want) {
            rc = 0;
            break;
        }
        if (n <= 0) {
            rc = head ? 0 : -1;
            if (!head)
                snprintf(out->error, sizeof out->error, "closed without an answer");
            break;
        }
    }
    close(fd);
    if (head) {
        size_t blen = b.len - head;
        if (want >= 0 && blen > (size_t)want)
            blen = (size_t)want;
        out->body = malloc(blen + 1);
        if (out->body) {
            memcpy(out->body, b.data + head, blen);
            out->body[blen] = '\0';
            out->body_len = blen;
        }
    }
    free(b.data);
    out->seconds = now_s() - t0;
    return rc;
}

long td_daemon_rss_kb(const td_daemon_t *d)
{
    char path[64];
    snprintf(path, sizeof path, "/proc/%d/status", (int)d->pid);
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    char line[256];
    long kb = -1;
    while (fgets(line, sizeof line, f))
        if (strncmp(line, "VmRSS:", 6) == 0) {
            kb = strtol(line + 6, NULL, 10);
            break;
        }
    fclose(f);
    return kb;
}
