/* log: one line per event on stderr, logfmt style (key=value).
 *
 * Events (srv_log) are written at once.  Per-request lines
 * (srv_log_request) go through a buffer that a background thread flushes
 * every 100 ms (and when it fills), so the hot path costs a memcpy under a
 * lock instead of a write() system call; lines stay whole and in order.
 *
 * A thread answering a request sets its context (srv_log_context:
 * "request_id=... client=..."), which every srv_log line the thread writes
 * meanwhile ends with, so a cache event during a request is traced to it. */
#ifndef SRV_LOG_H
#define SRV_LOG_H

void srv_log(const char *level, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* level: "info" for answers, "warn" / "error" for 5xx. */
void srv_log_request(const char *level, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* The calling thread's request context (a logfmt fragment, NULL for none);
 * the string must stay valid until it is replaced or cleared. */
void srv_log_context(const char *ctx);
/* Start / stop the flushing thread (stop flushes what is left). */
void srv_log_start(void);
void srv_log_stop(void);
/* Wall-clock seconds (for log timestamps and cache access times). */
double srv_wall_time(void);
/* CLOCK_MONOTONIC seconds (deadlines, durations). */
double srv_mono_time(void);

#endif
