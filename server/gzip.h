/* gzip: Content-Encoding: gzip for large answers (zlib, gzip framing).
 *
 * An answer of at least SRV_GZIP_MIN_BYTES is compressible: it carries
 * Vary: Accept-Encoding, and a client that accepts gzip gets the compressed
 * form with an ETag of its own (the plain ETag with "-gz" before the closing
 * quote).  Smaller answers fit in a TCP segment or two, where compression
 * saves no round trip, and are always sent as they are.  Level 1: on a
 * 2.5 MB height-function answer it deflates at 68 MB/s to 1/2.17 of the size,
 * level 6 at 13 MB/s to 1/2.41 (tests/bench/bench_gzip.c), so the faster
 * level keeps nearly all of the gain.  The compressed form is made once and
 * stored in the cache beside the plain one. */
#ifndef SRV_GZIP_H
#define SRV_GZIP_H

#include <stddef.h>

#define SRV_GZIP_MIN_BYTES 2048
#define SRV_GZIP_LEVEL 1

/* The gzip member of in[0..len) (malloc'd, *out_len set); NULL when out of
 * memory. */
char *srv_gzip(const char *in, size_t len, size_t *out_len);

/* Whether an Accept-Encoding value allows gzip (RFC 9110 12.5.3: "gzip",
 * "x-gzip" or "*" with a q-value other than 0). */
int srv_gzip_accepted(const char *accept_encoding);

/* The gzip form's ETag from the plain one ("\"k\"" -> "\"k-gz\""): out holds
 * at least strlen(etag) + 4 bytes. */
void srv_gzip_etag(const char *etag, char *out, size_t out_len);

#endif
