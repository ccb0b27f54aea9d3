/* request_memo: the cache key of a request body already seen, so that a
 * repeated request (a class sending the same exercise, a dashboard polling
 * one gait) skips JSON parsing, validation and the canonical dump on its way
 * to the cache.  A request's key is a function of the endpoint (path and
 * version, fixed for the process) and the body's exact bytes, so a body met
 * again byte for byte has the key it had; a body that differs by one byte
 * (even white space) is parsed as usual.  Only bodies that parsed, were
 * valid and got a key are remembered; bounded in memory, least recently
 * used first out. */
#ifndef SRV_REQUEST_MEMO_H
#define SRV_REQUEST_MEMO_H

#include <stddef.h>

#include "api.h"

/* Bodies longer than this are always parsed (they are not the small
 * requests whose parse dominates a hit). */
#define SRV_REQUEST_MEMO_MAX_BODY 4096

void srv_request_memo_open(size_t cap_bytes);
void srv_request_memo_close(void);
/* 1 and key (64 hex digits and NUL) when this endpoint saw this body. */
int srv_request_memo_get(const api_endpoint_t *ep, const char *body, size_t len, char key[65]);
void srv_request_memo_put(const api_endpoint_t *ep, const char *body, size_t len, const char key[65]);

#endif
