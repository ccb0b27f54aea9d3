/* cache_key: SHA-256 over "path\nversion\n" and the canonical request dump
 * (see cache_key.h).  Keys sort members and print reals with 17 digits, so
 * equivalent requests share one key and different numbers never do. */
#include "cache_key.h"

#include <stdlib.h>
#include <string.h>

#include "sha256.h"

void srv_cache_key(const api_endpoint_t *ep, const json_t *canonical, char key[65])
{
    key[0] = '\0';
    if (!canonical)
        return;
    char *dump = json_dumps(canonical, JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17) |
                                           JSON_ENCODE_ANY);
    if (!dump)
        return;
    srv_sha256_t s;
    unsigned char d[32];
    srv_sha256_init(&s);
    srv_sha256_update(&s, ep->path, strlen(ep->path));
    srv_sha256_update(&s, "\n", 1);
    srv_sha256_update(&s, ep->version ? ep->version : "", strlen(ep->version ? ep->version : ""));
    srv_sha256_update(&s, "\n", 1);
    srv_sha256_update(&s, dump, strlen(dump));
    srv_sha256_final(&s, d);
    free(dump);
    static const char hex[] = "0123456789abcdef";
    for (int i = 0; i < 32; i++) {
        key[2 * i] = hex[d[i] >> 4];
        key[2 * i + 1] = hex[d[i] & 15];
    }
    key[64] = '\0';
}
