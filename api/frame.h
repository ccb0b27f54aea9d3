/* frame (api side): parse "frame" / "frame_options" and turn them into a
 * core gd_frame_t at run time.  "middle" and "com_mean" are closed-form; the
 * "minimum_perturbation" frame is a grid-based field computed by core/minpert,
 * expensive, so it is fetched from / stored in the process-wide store
 * (api_ctx_t.blob_get/put, memory then SQLite) keyed by model, region and grid. */
#ifndef API_FRAME_H
#define API_FRAME_H

#include <jansson.h>

#include "api.h"
#include "connection.h"

typedef enum { API_FRAME_MIDDLE = 0, API_FRAME_COM_MEAN, API_FRAME_MINIMUM_PERTURBATION } api_frame_name_t;

typedef struct {
    api_frame_name_t name;
    double region[2][2];   /* [phi1|phi2][lo, hi], minimum_perturbation only (defaults filled) */
    long grid;             /* nodes per side, minimum_perturbation only (default filled) */
} api_frame_req_t;

/* Reads body members "frame" (default `default_name`) and "frame_options";
 * sets members "frame" (and "frame_options" with defaults, for
 * minimum_perturbation) on `canonical`.  Errors name "/frame" or
 * "/frame_options/...". */
int api_frame_parse(const json_t *body, const gd_model_t *model, api_frame_name_t default_name,
                    api_frame_req_t *req, json_t *canonical, api_error_t *err);

/* The frame's name as in the API ("middle", "com_mean", "minimum_perturbation"). */
const char *api_frame_name(api_frame_name_t name);

/* Built in a worker: for minimum_perturbation computes or fetches the field.
 * Release with api_frame_release (safe on a zeroed or failed one). */
typedef struct {
    gd_frame_t frame;
    void *owned;           /* field data kept alive for frame.beta_data */
} api_frame_t;

/* The core arguments a frame contributes to a computation and the request
 * members they come from, for api_arg_member_t lists (api/api.h): a shape
 * outside the minimum-perturbation field names its "region". */
#define API_FRAME_ARGS {"region", "/frame_options/region"}, {"frame", "/frame"}

int api_frame_resolve(const api_frame_req_t *req, const gd_model_t *model, const api_ctx_t *ctx,
                      api_frame_t *out, api_error_t *err);

/* Process-wide counts since start, for /metrics: minimum-perturbation fields
 * solved, and requests that waited for another request's solve of the same
 * field instead of solving it themselves. */
unsigned long api_frame_fields_solved(void);
unsigned long api_frame_fields_shared(void);
void api_frame_release(api_frame_t *f);

#endif
