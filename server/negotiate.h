/* negotiate: which representation of a /v1 answer a request asks for.
 *
 * Every /v1 endpoint answers JSON; /v1/sweep, /v1/height-functions and
 * /v1/connection can also answer their table as CSV (server/csv.h).  The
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

/* Whether the endpoint at `path` has a CSV form (its answers then vary
 * with Accept). */
int srv_negotiate_has_csv(const char *path);

struct MHD_Connection;
/* The same over every Accept field line of the request (a list may be split
 * over several lines), for the endpoint at `path`. */
srv_repr_t srv_negotiate(struct MHD_Connection *c, const char *path);

/* The detail of the 406 answer for `path` (what it can answer). */
const char *srv_negotiate_offered(const char *path);

#endif
