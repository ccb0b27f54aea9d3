/* memlru: a bounded, thread-safe, in-memory LRU map from string keys to byte
 * strings (the front of the answer cache and the memory part of the blob
 * store).  Values are copied in and out, so callers never share storage,
 * except through a view: a read-only reference to a stored value, for
 * sending a large answer without copying it. */
#ifndef SRV_MEMLRU_H
#define SRV_MEMLRU_H

#include <stddef.h>
#include <stdint.h>

typedef struct srv_memlru srv_memlru_t;
typedef struct srv_memlru_view srv_memlru_view_t;

/* cap_bytes counts keys and values; 0 makes a map that stores nothing. */
srv_memlru_t *srv_memlru_new(size_t cap_bytes);
void srv_memlru_free(srv_memlru_t *m);
/* 1 and a malloc'd copy (NUL-terminated past len) on a hit, 0 on a miss. */
int srv_memlru_get(srv_memlru_t *m, const char *key, void **data, size_t *len);
/* The same, and *stamp: the stored value's stamp, a number no other value
 * stored in this process has (any map), so that a caller holding a copy
 * can tell whether the map still holds that very value.  When the entry's
 * stamp is `known` (not 0) it returns 2 and copies nothing (the caller's
 * copy is the value; *len is not set); a hit moves the entry to the front
 * either way.  A hit of the most recently used value takes no lock. */
int srv_memlru_get_stamped(srv_memlru_t *m, const char *key, uint64_t known, void **data,
                           size_t *len, uint64_t *stamp);
/* srv_memlru_get_stamped without the copy: on a hit (1), *data
 * (NUL-terminated past *len) is the stored value itself, valid until
 * srv_memlru_view_release(*view), also after the map has evicted or
 * replaced it (a value so held is no longer counted in the map's bytes).
 * 2 (the entry's stamp is `known`) and 0 (a miss) set no view. */
int srv_memlru_get_view(srv_memlru_t *m, const char *key, uint64_t known, const char **data,
                        size_t *len, uint64_t *stamp, srv_memlru_view_t **view);
/* Any thread; NULL is ignored. */
void srv_memlru_view_release(srv_memlru_view_t *v);
/* Inserts or replaces; evicts least recently used entries to stay under the
 * cap.  A value larger than the cap is not stored.  Returns the stored
 * value's stamp, 0 when nothing was stored. */
uint64_t srv_memlru_put(srv_memlru_t *m, const char *key, const void *data, size_t len);
size_t srv_memlru_bytes(srv_memlru_t *m);
size_t srv_memlru_count(srv_memlru_t *m);

#endif
