/* memlru: a bounded, thread-safe, in-memory LRU map from string keys to byte
 * strings (the front of the answer cache and the memory part of the blob
 * store).  Values are copied in and out, so callers never share storage. */
#ifndef SRV_MEMLRU_H
#define SRV_MEMLRU_H

#include <stddef.h>
#include <stdint.h>

typedef struct srv_memlru srv_memlru_t;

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
/* Inserts or replaces; evicts least recently used entries to stay under the
 * cap.  A value larger than the cap is not stored.  Returns the stored
 * value's stamp, 0 when nothing was stored. */
uint64_t srv_memlru_put(srv_memlru_t *m, const char *key, const void *data, size_t len);
size_t srv_memlru_bytes(srv_memlru_t *m);
size_t srv_memlru_count(srv_memlru_t *m);

#endif
