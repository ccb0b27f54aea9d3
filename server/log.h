/* log: one line per event on stderr, logfmt style (key=value), written with a
 * single write() so lines from threads and processes never interleave. */
#ifndef SRV_LOG_H
#define SRV_LOG_H

void srv_log(const char *level, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Wall-clock seconds (for log timestamps and cache access times). */
double srv_wall_time(void);
/* CLOCK_MONOTONIC seconds (deadlines, durations). */
double srv_mono_time(void);

#endif
