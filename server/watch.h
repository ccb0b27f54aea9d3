/* watch: one thread that looks after the sockets of every connection, for
 * what libmicrohttpd does not do itself.
 *
 * - Client gone: while a connection is suspended (its job in the pool),
 *   libmicrohttpd does not notice that the client closed it.  The watcher
 *   polls the descriptors of suspended connections for POLLRDHUP/POLLHUP
 *   and tells the pool the job lost a waiter (srv_pool_waiter_gone), which
 *   resumes that connection and cancels the job when that was its last
 *   waiter (identical requests share one job).  A client that only half-closes
 *   (shutdown(SHUT_WR)) after its request looks the same and is treated as
 *   gone.
 * - Slow clients: libmicrohttpd has only an inactivity timeout, which every
 *   byte restarts.  Here a connection has `header_timeout` seconds from its
 *   start (or from its previous answer, on a kept-alive connection) to
 *   finish its request headers, and a body must then arrive at
 *   `min_body_rate` bytes per second on average (judged from
 *   `header_timeout` seconds after the headers on).  A connection past
 *   either deadline is shutdown(2), which makes libmicrohttpd close it.  A
 *   connection whose request was read and is computing or suspended is
 *   never touched.
 * - Stalled answers: once an answer is queued, a client that reads none of
 *   it for `send_timeout` seconds (the bytes its socket holds unsent or
 *   unacknowledged, SIOCOUTQ, unchanged and not zero, checked once a tick)
 *   has its connection shut down too.  This is the only inactivity timeout:
 *   libmicrohttpd's own (MHD_OPTION_CONNECTION_TIMEOUT) is off, since the
 *   deadlines above cover every other state, and it would cost each request
 *   three clock reads and three lock round trips on the HTTP threads.
 * - Memory: after a large request the allocator's free memory is given back
 *   to the system (malloc_trim) here, off the HTTP threads.
 *
 * Connections live in a fixed table of slots (one per allowed connection);
 * the watcher only ever acts on a slot whose generation it saw, under the
 * table lock, and libmicrohttpd closes a socket only after telling us
 * (MHD_CONNECTION_NOTIFY_CLOSED), so it never touches a reused descriptor. */
#ifndef SRV_WATCH_H
#define SRV_WATCH_H

#include <stddef.h>

#include "pool.h"

typedef struct srv_conn srv_conn_t;

/* slots: connections tracked (more are served but not watched). */
int srv_watch_start(size_t slots, double header_timeout_s, double min_body_rate,
                    double send_timeout_s);
void srv_watch_stop(void);

/* A connection was accepted (fd is its socket); NULL when the table is full. */
srv_conn_t *srv_watch_open(int fd);
/* libmicrohttpd is about to close it. */
void srv_watch_close(srv_conn_t *c);
/* The request headers are in; has_body: a body follows. */
void srv_watch_headers_done(srv_conn_t *c, int has_body);
void srv_watch_body_bytes(srv_conn_t *c, size_t n);
/* The whole request was read: the connection is not swept until its answer
 * is done. */
void srv_watch_request_read(srv_conn_t *c);
/* An answer is queued: from now on it must make progress (see Slow
 * clients) until srv_watch_request_done. */
void srv_watch_answer_queued(srv_conn_t *c);
/* The answer was sent: the next request's header clock starts now. */
void srv_watch_request_done(srv_conn_t *c);
/* The connection is suspended as waiter w of w->job: watch its socket.
 * srv_watch_resume must be called before it is resumed. */
void srv_watch_suspend(srv_conn_t *c, srv_waiter_t *w);
void srv_watch_resume(srv_conn_t *c);
/* Ask for a malloc_trim soon (after a large request). */
void srv_watch_trim_soon(void);

#endif
