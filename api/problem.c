/* problem: the one table of problem types (api/problem.h).  Titles are the
 * reason phrases of the HTTP status (RFC 9110), so a client reads the same
 * title for every problem of one status. */
#include "problem.h"

#include <stddef.h>

typedef struct {
    const char *slug;
    const char *title;
    int status;
} problem_row_t;

#define BAD_REQUEST "Bad Request"
#define UNPROCESSABLE "Unprocessable Content"
#define UNAVAILABLE "Service Unavailable"

static const problem_row_t problems[API_PROBLEM_COUNT] = {
    [API_PROBLEM_NONE] = {"error", "Error", 500},
    [API_PROBLEM_MALFORMED_JSON] = {"malformed_json", BAD_REQUEST, 400},
    [API_PROBLEM_BAD_REQUEST] = {"bad_request", BAD_REQUEST, 400},
    [API_PROBLEM_INVALID_QUERY] = {"invalid_query", BAD_REQUEST, 400},
    [API_PROBLEM_UNAUTHORIZED] = {"unauthorized", "Unauthorized", 401},
    [API_PROBLEM_NOT_FOUND] = {"not_found", "Not Found", 404},
    [API_PROBLEM_METHOD_NOT_ALLOWED] = {"method_not_allowed", "Method Not Allowed", 405},
    [API_PROBLEM_NOT_ACCEPTABLE] = {"not_acceptable", "Not Acceptable", 406},
    [API_PROBLEM_PAYLOAD_TOO_LARGE] = {"payload_too_large", "Payload Too Large", 413},
    [API_PROBLEM_GRID_TOO_LARGE] = {"grid_too_large", "Payload Too Large", 413},
    [API_PROBLEM_UNSUPPORTED_MEDIA_TYPE] = {"unsupported_media_type", "Unsupported Media Type", 415},
    [API_PROBLEM_INVALID_REQUEST] = {"invalid_request", UNPROCESSABLE, 422},
    [API_PROBLEM_INVALID_FIELD] = {"invalid_field", UNPROCESSABLE, 422},
    [API_PROBLEM_MISSING_FIELD] = {"missing_field", UNPROCESSABLE, 422},
    [API_PROBLEM_UNKNOWN_MEMBER] = {"unknown_member", UNPROCESSABLE, 422},
    [API_PROBLEM_UNKNOWN_PRESET] = {"unknown_preset", UNPROCESSABLE, 422},
    [API_PROBLEM_OUT_OF_RANGE] = {"out_of_range", UNPROCESSABLE, 422},
    [API_PROBLEM_TOO_LARGE] = {"too_large", UNPROCESSABLE, 422},
    [API_PROBLEM_TOO_MANY_SHAPES] = {"too_many_shapes", UNPROCESSABLE, 422},
    [API_PROBLEM_OUTSIDE_FRAME_REGION] = {"outside_frame_region", UNPROCESSABLE, 422},
    [API_PROBLEM_INVALID_STUDY_ITEM] = {"invalid_study_item", UNPROCESSABLE, 422},
    [API_PROBLEM_TOO_MANY_ITEMS] = {"too_many_items", UNPROCESSABLE, 422},
    [API_PROBLEM_INVALID_ARGUMENT] = {"invalid_argument", UNPROCESSABLE, 422},
    [API_PROBLEM_DID_NOT_CONVERGE] = {"did_not_converge", UNPROCESSABLE, 422},
    [API_PROBLEM_SINGULAR] = {"singular", UNPROCESSABLE, 422},
    /* 422 as core reports it; the worker, which knows the deadline, answers
     * a limit met after the deadline with deadline_exceeded */
    [API_PROBLEM_LIMIT_EXCEEDED] = {"limit_exceeded", UNPROCESSABLE, 422},
    [API_PROBLEM_INTERNAL] = {"internal", "Internal Server Error", 500},
    [API_PROBLEM_CANCELLED] = {"cancelled", UNAVAILABLE, 503},
    [API_PROBLEM_QUEUE_FULL] = {"queue_full", UNAVAILABLE, 503},
    [API_PROBLEM_SHUTTING_DOWN] = {"shutting_down", UNAVAILABLE, 503},
    [API_PROBLEM_TOO_MANY_JOBS] = {"too_many_jobs", UNAVAILABLE, 503},
    [API_PROBLEM_DEADLINE_EXCEEDED] = {"deadline_exceeded", "Gateway Timeout", 504},
};

static const problem_row_t *row(api_problem_t type)
{
    if ((int)type < 0 || type >= API_PROBLEM_COUNT || !problems[type].slug)
        type = API_PROBLEM_INTERNAL;
    return &problems[type];
}

const char *api_problem_slug(api_problem_t type)
{
    return row(type)->slug;
}

const char *api_problem_title(api_problem_t type)
{
    return row(type)->title;
}

int api_problem_status(api_problem_t type)
{
    return row(type)->status;
}

api_problem_t api_problem_from_core(gd_status_t status)
{
    switch (status) {
    case GD_EINVAL: return API_PROBLEM_INVALID_ARGUMENT;
    case GD_ENOCONV: return API_PROBLEM_DID_NOT_CONVERGE;
    case GD_ESINGULAR: return API_PROBLEM_SINGULAR;
    case GD_ELIMIT: return API_PROBLEM_LIMIT_EXCEEDED;
    case GD_ECANCELLED: return API_PROBLEM_CANCELLED;
    case GD_ENOMEM:
    case GD_OK:
        break;
    }
    return API_PROBLEM_INTERNAL;
}
