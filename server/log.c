/* log: structured stderr lines (see log.h). */
#include "log.h"

#include <errno.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "budget.h"

#define BUF_CAP 65536
static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;    /* the filling buffer */
static pthread_mutex_t out_mu = PTHREAD_MUTEX_INITIALIZER; /* stderr itself, for order */
static pthread_cond_t cv = PTHREAD_COND_INITIALIZER;
static char bufs[2][BUF_CAP];
static char *buf = bufs[0];     /* filling, under mu */
static size_t buf_len;
static int running, stopping;
static pthread_t flusher;
static __thread const char *log_ctx;

void srv_log_context(const char *ctx)
{
    log_ctx = ctx && ctx[0] ? ctx : NULL;
}

double srv_wall_time(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

double srv_mono_time(void)
{
    return gd_clock_now();
}

static void write_all(const char *p, size_t n)
{
    while (n > 0) {
        ssize_t w = write(2, p, n);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return;
        p += w;
        n -= (size_t)w;
    }
}

/* Called with mu held; returns with mu held.  The full buffer is swapped
 * out and written without mu, so HTTP threads keep appending meanwhile;
 * out_mu keeps the writes in order. */
static void flush_locked(void)
{
    if (!buf_len)
        return;
    pthread_mutex_lock(&out_mu);
    char *full = buf;
    size_t n = buf_len;
    buf = full == bufs[0] ? bufs[1] : bufs[0];
    buf_len = 0;
    pthread_mutex_unlock(&mu);
    write_all(full, n);
    pthread_mutex_unlock(&out_mu);
    pthread_mutex_lock(&mu);
}

/* "ts=... level=... " into out; the date part is formatted once a second per thread. */
static int prefix(char *out, size_t len, const char *level)
{
    static __thread time_t last_sec = -1;
    static __thread char last[64];
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    if (ts.tv_sec != last_sec) {
        struct tm tm;
        gmtime_r(&ts.tv_sec, &tm);
        snprintf(last, sizeof last, "%04d-%02d-%02dT%02d:%02d:%02d", tm.tm_year + 1900,
                 tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec);
        last_sec = ts.tv_sec;
    }
    return snprintf(out, len, "ts=%s.%03ldZ level=%s ", last, ts.tv_nsec / 1000000, level);
}

static size_t format_line(char *line, size_t cap, const char *level, const char *fmt, va_list ap)
{
    int n = prefix(line, cap, level);
    int m = vsnprintf(line + n, cap - (size_t)n - 1, fmt, ap);
    size_t len = (size_t)n + (m < 0 ? 0 : (size_t)m);
    if (len > cap - 2)
        len = cap - 2;
    line[len++] = '\n';
    return len;
}

void srv_log(const char *level, const char *fmt, ...)
{
    char line[2048];
    va_list ap;
    va_start(ap, fmt);
    size_t len = format_line(line, sizeof line, level, fmt, ap);
    va_end(ap);
    if (log_ctx) {
        /* " <context>" goes before the newline, cut to fit the line */
        len--;
        int m = snprintf(line + len, sizeof line - len - 1, " %s", log_ctx);
        len += m < 0 ? 0 : (size_t)m > sizeof line - len - 2 ? sizeof line - len - 2 : (size_t)m;
        line[len++] = '\n';
    }
    pthread_mutex_lock(&mu);
    flush_locked();
    pthread_mutex_lock(&out_mu);
    pthread_mutex_unlock(&mu);
    write_all(line, len);
    pthread_mutex_unlock(&out_mu);
}

void srv_log_request(const char *level, const char *fmt, ...)
{
    char line[1024];
    va_list ap;
    va_start(ap, fmt);
    size_t len = format_line(line, sizeof line, level, fmt, ap);
    va_end(ap);
    pthread_mutex_lock(&mu);
    if (!running || buf_len + len > BUF_CAP)
        flush_locked();
    if (!running) {
        pthread_mutex_lock(&out_mu);
        pthread_mutex_unlock(&mu);
        write_all(line, len);
        pthread_mutex_unlock(&out_mu);
        return;
    }
    memcpy(buf + buf_len, line, len);
    buf_len += len;
    pthread_mutex_unlock(&mu);
}

static void *flush_main(void *arg)
{
    (void)arg;
    pthread_mutex_lock(&mu);
    while (!stopping) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        ts.tv_nsec += 100 * 1000000L;
        if (ts.tv_nsec >= 1000000000L) {
            ts.tv_sec++;
            ts.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&cv, &mu, &ts);
        flush_locked();
    }
    flush_locked();
    pthread_mutex_unlock(&mu);
    return NULL;
}

void srv_log_start(void)
{
    pthread_mutex_lock(&mu);
    stopping = 0;
    pthread_mutex_unlock(&mu);
    if (pthread_create(&flusher, NULL, flush_main, NULL) == 0) {
        pthread_mutex_lock(&mu);
        running = 1;
        pthread_mutex_unlock(&mu);
    }
}

void srv_log_stop(void)
{
    pthread_mutex_lock(&mu);
    int was = running;
    running = 0;
    stopping = 1;
    pthread_cond_signal(&cv);
    pthread_mutex_unlock(&mu);
    if (was)
        pthread_join(flusher, NULL);
}
