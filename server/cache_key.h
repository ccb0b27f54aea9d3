/* cache_key: the cache key (and ETag) of a validated request: SHA-256 of the
 * endpoint path, its algorithm version and the sorted, compact dump of the
 * canonical JSON its parse() returned.  Shared by the server and the fuzz
 * harness (tests/fuzz/), so both key requests the same way. */
#ifndef SRV_CACHE_KEY_H
#define SRV_CACHE_KEY_H

#include <jansson.h>

#include "api.h"

/* key: 64 lowercase hex digits and NUL; "" when canonical is NULL or the
 * dump fails (then the answer is not cached). */
void srv_cache_key(const api_endpoint_t *ep, const json_t *canonical, char key[65]);

#endif
