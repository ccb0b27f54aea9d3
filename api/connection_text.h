/* connection_text: the fast text encoder of POST /v1/connection (api/connection.c).
 *
 * The endpoint contract (api/api.h) has run() return json_t; for 10,000
 * shapes building and dumping 60,000 json reals costs several times the
 * computation.  These produce the same answer as text directly; the
 * endpoint's run_text hook (api/api.h) is api_connection_run_text, and
 * tests/test_api_connection.c checks it equals the json_t path. */
#ifndef API_CONNECTION_TEXT_H
#define API_CONNECTION_TEXT_H

#include <stddef.h>

#include "api.h"

/* Same contract as api_connection_endpoint.run, but returns the JSON text
 * (malloc'd, NUL-terminated, *len set) instead of a json_t. */
char *api_connection_run_text(const void *req, const api_ctx_t *ctx, size_t *len, api_error_t *err);

extern const api_endpoint_t api_connection_endpoint;

#endif
