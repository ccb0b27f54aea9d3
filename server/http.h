/* http: the libmicrohttpd side: reading requests (size-limited), routing by
 * method and path, the API key, CORS, problem+json errors, cache lookups,
 * suspending connections while a worker computes, and answering. */
#ifndef SRV_HTTP_H
#define SRV_HTTP_H

#include "config.h"

/* The embedded openapi.yaml (generated at build time from the top-level file). */
extern const unsigned char srv_openapi_yaml[];
extern const unsigned long srv_openapi_yaml_len;

int srv_http_start(const srv_config_t *cfg);
/* Whether one If-None-Match field value (a list, or "*") matches `etag`
 * under RFC 9110's weak comparison; inm must not be NULL. */
int srv_inm_list_matches(const char *inm, const char *etag);
/* Whether any If-None-Match field line of the request matches `etag` (a
 * list may be split over several lines, RFC 9110 5.3). */
struct MHD_Connection;
int srv_inm_matches(struct MHD_Connection *c, const char *etag);
int srv_http_port(void);
/* Turn new connections away (each is closed once accepted); existing ones go on. */
void srv_http_quiesce(void);
/* Wait until no connection is suspended and no request is being answered,
 * up to timeout_s; returns 1 when idle. */
int srv_http_wait_idle(double timeout_s);
/* MHD_stop_daemon, after which no handler runs; frees the memoised answers. */
void srv_http_stop(void);

#endif
