/* memlru: a bounded, thread-safe, in-memory LRU map from string keys to byte
 * strings (the front of the answer cache and the memory part of the blob
 * store).  Values are copied in and out, so callers never share storage. */
#ifndef SRV_MEMLRU_H
#define SRV_MEMLRU_H

#include <stddef.h>

typedef struct srv_memlru srv_memlru_t;

/* cap_bytes counts keys and values; 0 makes a map that stores nothing. */
srv_memlru_t *srv_memlru_new(size_t cap_bytes);
void srv_memlru_free(srv_memlru_t *m);
/* 1 and a malloc'd copy (NUL-terminated past len) on a hit, 0 on a miss. */
int srv_memlru_get(srv_memlru_t *m, const char *key, void **data, size_t *len);
/* Inserts or replaces; evicts least recently used entries to stay under the
 * cap.  A value larger than the cap is not stored. */
void srv_memlru_put(srv_memlru_t *m, const char *key, const void *data, size_t len);
size_t srv_memlru_bytes(srv_memlru_t *m);
size_t srv_memlru_count(srv_memlru_t *m);

#endif
