/* cache: the answer cache (in-memory front, then SQLite) and the blob store
 * for shared intermediate results (memory LRU, then a second SQLite table).
 *
 * SQLite is used with one connection per thread that touches it (HTTP
 * threads look up, workers store), each keeping its prepared statements;
 * WAL mode for files, busy_timeout, BEGIN IMMEDIATE for writes, a size cap
 * with least-recently-used eviction.  A hit never writes: the keys it read
 * are queued and a maintenance thread updates their access times in batches.
 * Any SQLite failure degrades to "no cache" (logged, counted in /metrics,
 * retried with backoff); the client never sees it.  Every row carries the
 * SHA-256 of its key and body, checked on every read. */
#ifndef SRV_CACHE_H
#define SRV_CACHE_H

#include <stddef.h>
#include <stdint.h>

#include "config.h"

/* mode from cfg->cache: path, ":memory:" or "off".  Never fails the daemon:
 * a cache that cannot be opened leaves it running without one. */
void srv_cache_open(const srv_config_t *cfg);
void srv_cache_close(void);

/* 1 and a malloc'd NUL-terminated copy on a hit; 0 on a miss. */
int srv_cache_get(const char *key, char **body, size_t *len);
/* A hit without copying an answer the memory front holds: then *view is
 * set and *body is the front's own bytes, valid until
 * srv_cache_view_release(*view) (a large hit is sent straight from there);
 * otherwise *view is NULL and a 1 gives a malloc'd copy (from SQLite).
 * *stamp: the front's stamp of the answer (server/memlru.h), 0 when it is
 * not in the front.  A caller that kept the answer under stamp `known`
 * gets 2 and no bytes when the front still holds that very answer: a hit,
 * counted and touched like any. */
typedef struct srv_memlru_view srv_cache_view_t;
int srv_cache_get_shared(const char *key, uint64_t known, const char **body, size_t *len,
                         uint64_t *stamp, srv_cache_view_t **view);
/* Any thread; NULL is ignored. */
void srv_cache_view_release(srv_cache_view_t *v);
void srv_cache_put(const char *key, const char *body, size_t len);
/* Another representation of the answer under key (variant "gzip": its
 * compressed form), stored beside it and evicted like any answer; not
 * counted as a hit, miss or store of its own.  A lookup returns it as
 * srv_cache_get_shared does: from the memory front *view is set and *body
 * is the front's bytes, else *view is NULL and *body a malloc'd copy. */
int srv_cache_get_variant(const char *key, const char *variant, const char **body, size_t *len,
                          srv_cache_view_t **view);
void srv_cache_put_variant(const char *key, const char *variant, const char *body, size_t len);

/* "file", "memory" or "off" */
const char *srv_cache_mode(void);
/* "ok", "degraded" or "off" */
const char *srv_cache_state(void);
/* Degraded: seconds until the next reopen attempt (>= 0) and why it failed
 * (copied into reason); -1 when not degraded. */
double srv_cache_retry_in(char *reason, size_t reason_len);

/* api_ctx_t.blob_get / blob_put (store = the value of srv_blob_store()). */
void *srv_blob_store(void);
int srv_blob_get(void *store, const char *key, void **data, size_t *len);
void srv_blob_put(void *store, const char *key, const void *data, size_t len);

#endif
