/* sha256: FIPS 180-4 SHA-256, used for the cache key (the ETag) of a
 * canonical request.  Plain C so the build needs no crypto library. */
#ifndef SRV_SHA256_H
#define SRV_SHA256_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    uint32_t h[8];
    uint64_t bytes;
    unsigned char buf[64];
    size_t fill;
} srv_sha256_t;

void srv_sha256_init(srv_sha256_t *s);
void srv_sha256_update(srv_sha256_t *s, const void *data, size_t len);
void srv_sha256_final(srv_sha256_t *s, unsigned char out[32]);
/* Digest of data as 64 lowercase hex digits plus NUL. */
/* Nonzero: hash with the portable rounds even where the processor has SHA
 * instructions (the tests check both ways give the standard's digests). */
extern int srv_sha256_portable_only;
void srv_sha256_hex(const void *data, size_t len, char out[65]);

#endif
