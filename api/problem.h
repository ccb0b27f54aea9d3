/* problem: every problem type the service answers with (RFC 9457
 * application/problem+json).  One table (api/problem.c) gives each its slug
 * (the answer's "type" is "urn:gaitd:problem:<slug>"), its title and its
 * HTTP status, and maps every core status (core/gd_error.h) to one of them,
 * so server/ and api/ decide on these enums, never on strings. */
#ifndef API_PROBLEM_H
#define API_PROBLEM_H

#include "gd_error.h"

typedef enum {
    API_PROBLEM_NONE = 0,             /* no failure recorded */
    /* the HTTP request itself */
    API_PROBLEM_MALFORMED_JSON,       /* 400 */
    API_PROBLEM_BAD_REQUEST,          /* 400: ambiguous framing, no Host */
    API_PROBLEM_INVALID_QUERY,        /* 400: a query parameter (/v1/jobs ?limit=, ?fields=) */
    API_PROBLEM_UNAUTHORIZED,         /* 401 */
    API_PROBLEM_NOT_FOUND,            /* 404 */
    API_PROBLEM_METHOD_NOT_ALLOWED,   /* 405 */
    API_PROBLEM_NOT_ACCEPTABLE,       /* 406: Accept allows none of the endpoint's media types */
    API_PROBLEM_PAYLOAD_TOO_LARGE,    /* 413: the body */
    API_PROBLEM_GRID_TOO_LARGE,       /* 413: the answer a grid would give */
    API_PROBLEM_UNSUPPORTED_MEDIA_TYPE, /* 415 */
    /* a member of the request (422, "field" names it) */
    API_PROBLEM_INVALID_REQUEST,
    API_PROBLEM_INVALID_FIELD,
    API_PROBLEM_MISSING_FIELD,
    API_PROBLEM_UNKNOWN_MEMBER,
    API_PROBLEM_UNKNOWN_PRESET,
    API_PROBLEM_OUT_OF_RANGE,
    API_PROBLEM_TOO_LARGE,
    API_PROBLEM_TOO_MANY_SHAPES,
    API_PROBLEM_OUTSIDE_FRAME_REGION,
    API_PROBLEM_INVALID_STUDY_ITEM,   /* POST /v1/jobs: one combination is not a valid request */
    API_PROBLEM_TOO_MANY_ITEMS,       /* POST /v1/jobs: more items than --jobs-max-items */
    /* what core reports (422) */
    API_PROBLEM_INVALID_ARGUMENT,
    API_PROBLEM_DID_NOT_CONVERGE,
    API_PROBLEM_SINGULAR,
    API_PROBLEM_LIMIT_EXCEEDED,
    /* the service */
    API_PROBLEM_INTERNAL,             /* 500, out of memory included */
    API_PROBLEM_CANCELLED,            /* 503 */
    API_PROBLEM_QUEUE_FULL,           /* 503 */
    API_PROBLEM_SHUTTING_DOWN,        /* 503 */
    API_PROBLEM_TOO_MANY_JOBS,        /* 503: --jobs-max jobs queued or running */
    API_PROBLEM_DEADLINE_EXCEEDED,    /* 504 */
    API_PROBLEM_COUNT
} api_problem_t;

/* The slug ("invalid_field"), title ("Unprocessable Content") and HTTP
 * status (422) of a problem type; an unknown value reads as
 * API_PROBLEM_INTERNAL. */
const char *api_problem_slug(api_problem_t type);
const char *api_problem_title(api_problem_t type);
int api_problem_status(api_problem_t type);

/* The problem type a core status is answered with (GD_OK, which is no
 * failure, reads as API_PROBLEM_INTERNAL). */
api_problem_t api_problem_from_core(gd_status_t status);

#endif
