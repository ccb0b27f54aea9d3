/* request_memo: body text -> cache key (see request_memo.h), one memlru
 * whose keys are "path\nbody". */
#include "request_memo.h"

#include <stdlib.h>
#include <string.h>

#include "memlru.h"

static srv_memlru_t *memo;

void srv_request_memo_open(size_t cap_bytes)
{
    memo = srv_memlru_new(cap_bytes);
}

void srv_request_memo_close(void)
{
    srv_memlru_free(memo);
    memo = NULL;
}

/* "path\nbody" in buf; 0 when the body is not one the memo keeps (too
 * long, or holding a NUL byte: memlru keys are C strings, and a body cut at
 * its NUL would read as another body). */
static int memo_key(const api_endpoint_t *ep, const char *body, size_t len,
                    char buf[SRV_REQUEST_MEMO_MAX_BODY + 256])
{
    size_t pl = strlen(ep->path);
    if (!memo || !body || len == 0 || len > SRV_REQUEST_MEMO_MAX_BODY || pl > 200 ||
        memchr(body, '\0', len))
        return 0;
    memcpy(buf, ep->path, pl);
    buf[pl] = '\n';
    memcpy(buf + pl + 1, body, len);
    buf[pl + 1 + len] = '\0';
    return 1;
}

int srv_request_memo_get(const api_endpoint_t *ep, const char *body, size_t len, char key[65])
{
    char buf[SRV_REQUEST_MEMO_MAX_BODY + 256];
    if (!memo_key(ep, body, len, buf))
        return 0;
    void *v = NULL;
    size_t vl = 0;
    if (!srv_memlru_get(memo, buf, &v, &vl))
        return 0;
    int ok = vl == 64;
    if (ok) {
        memcpy(key, v, 64);
        key[64] = '\0';
    }
    free(v);
    return ok;
}

void srv_request_memo_put(const api_endpoint_t *ep, const char *body, size_t len, const char key[65])
{
    char buf[SRV_REQUEST_MEMO_MAX_BODY + 256];
    if (key[0] && memo_key(ep, body, len, buf))
        srv_memlru_put(memo, buf, key, 64);
}
