/* continuation_api: the continuation job kind's request (api/continuation.c)
 * as server/jobs.c sees it: parse the "continuation" member of a POST
 * /v1/jobs body, attach the sink that receives each accepted point and
 * event as a JSON line while the job runs, and the endpoint descriptor the
 * worker pool runs it with. */
#ifndef API_CONTINUATION_API_H
#define API_CONTINUATION_API_H

#include <jansson.h>

#include "api.h"

/* type is "point" or "event"; line a compact JSON object (no newline),
 * valid during the call.  Called on the computing thread. */
typedef void (*api_continuation_sink_t)(void *user, const char *type, const char *line);

/* The validated request (free with api_continuation_free), or NULL with
 * err naming the field under /continuation. */
void *api_continuation_parse(const json_t *continuation, api_error_t *err);
void api_continuation_free(void *req);
void api_continuation_set_sink(void *req, api_continuation_sink_t sink, void *user);

/* run() of a parsed request: the whole answer (branches, events, points). */
extern const api_endpoint_t api_continuation_endpoint;

#endif
