/* negotiate: which representation of a /v1 answer a request asks for.
 *
 * Every /v1 endpoint answers JSON; an endpoint with a CSV hook
 * (api_endpoint_t.csv: /v1/sweep, /v1/height-functions, /v1/connection) can
 * also answer its table as CSV (api/csv.h).  The
 * choice follows the request's Accept field (RFC 9110 12.5.1): each
 * representation gets the quality of the most specific media range that
 * matches it (type/subtype over a subtype wildcard over the full
 * wildcard), the higher quality wins, a
 * tie or a missing Accept gives JSON, and when neither is acceptable the
 * answer is 406.  Problem answers stay application/problem+json whatever the
 * Accept. */
#ifndef SRV_NEGOTIATE_H
#define SRV_NEGOTIATE_H

#include <stddef.h>

typedef enum {
    SRV_REPR_JSON = 0,         /* application/json: the default */
    SRV_REPR_CSV,              /* text/csv; charset=utf-8; header=present */
    SRV_REPR_NONE              /* nothing the endpoint has is acceptable: 406 */
} srv_repr_t;

/* The representation one Accept value asks for (NULL: no Accept), with or
 * without a CSV form on offer.  A value in which no element is a media range
 * (type/subtype) counts as no Accept. */
srv_repr_t srv_negotiate_accept(const char *accept, int csv_offered);

struct api_endpoint;
/* Whether endpoint ep (NULL: none) has a CSV form (its answers then vary
 * with Accept). */
int srv_negotiate_has_csv(const struct api_endpoint *ep);

struct MHD_Connection;
/* The same over every Accept field line of the request (a list may be split
 * over several lines), for endpoint ep. */
srv_repr_t srv_negotiate(struct MHD_Connection *c, const struct api_endpoint *ep);

/* The detail of the 406 answer for ep (what it can answer). */
const char *srv_negotiate_offered(const struct api_endpoint *ep);

/* The ETag of the CSV form of an answer whose JSON ETag is `json_etag`
 * (quoted): another strong validator ("<64 hex>", SHA-256 of the
 * representation's name and the JSON ETag), as the two bodies differ. */
void srv_negotiate_csv_etag(const char *json_etag, char out[68]);

#endif
