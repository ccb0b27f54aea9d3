/* gzip: deflate with gzip framing (RFC 1952) through zlib (see gzip.h). */
#include "gzip.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "static.h"

char *srv_gzip(const char *in, size_t len, size_t *out_len)
{
    z_stream z;
    memset(&z, 0, sizeof z);
    /* windowBits 15 + 16: gzip header and trailer; memLevel 8 is zlib's default. */
    if (deflateInit2(&z, SRV_GZIP_LEVEL, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        return NULL;
    size_t cap = deflateBound(&z, (uLong)len);
    unsigned char *out = malloc(cap ? cap : 1);
    if (!out) {
        deflateEnd(&z);
        return NULL;
    }
    z.next_in = (unsigned char *)in;
    z.next_out = out;
    z.avail_out = (uInt)cap;
    int rc = Z_OK;
    /* avail_in is 32 bits: feed a body of any size in pieces. */
    size_t left = len;
    while (rc == Z_OK) {
        if (z.avail_in == 0 && left) {
            uInt take = left > (1u << 30) ? (1u << 30) : (uInt)left;
            z.avail_in = take;
            left -= take;
        }
        rc = deflate(&z, left ? Z_NO_FLUSH : Z_FINISH);
    }
    *out_len = cap - z.avail_out;
    deflateEnd(&z);
    if (rc != Z_STREAM_END) {
        free(out);
        return NULL;
    }
    return (char *)out;
}

int srv_gzip_accepted(const char *accept_encoding)
{
    return srv_static_accepts_gzip(accept_encoding);
}

void srv_gzip_etag(const char *etag, char *out, size_t out_len)
{
    size_t n = strlen(etag);
    if (n >= 2 && etag[n - 1] == '"')
        snprintf(out, out_len, "%.*s-gz\"", (int)(n - 1), etag);
    else
        snprintf(out, out_len, "%s-gz", etag);
}
