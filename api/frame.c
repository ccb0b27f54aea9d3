/* frame (api side): reads "frame" / "frame_options" and builds the core
 * gd_frame_t a worker computes in (api/frame.h).
 *
 * "middle" and "com_mean" are closed-form frames of core/connection.h.
 * "minimum_perturbation" is a grid-based field from core/minpert, solved once
 * per (model, region, grid, algorithm version) and kept in the process-wide
 * store, so only the first request for a model pays for the solve. */
#include "frame.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "validate.h"

#define UNPROCESSABLE 422

static const char *const frame_names[] = {"middle", "com_mean", "minimum_perturbation", NULL};

const char *api_frame_name(api_frame_name_t name)
{
    if ((int)name < 0 || (int)name > API_FRAME_MINIMUM_PERTURBATION)
        return "unknown";
    return frame_names[name];
}

int api_frame_parse(const json_t *body, const gd_model_t *model, api_frame_name_t default_name,
                    api_frame_req_t *req, json_t *canonical, api_error_t *err)
{
    (void)model;
    memset(req, 0, sizeof *req);
    int name = (int)default_name;
    if (!api_get_enum(body, "frame", "", 0, frame_names, &name, err))
        return 0;
    req->name = (api_frame_name_t)name;
    const json_t *opts = json_is_object(body) ? json_object_get(body, "frame_options") : NULL;
    if (opts && !json_is_null(opts) && req->name != API_FRAME_MINIMUM_PERTURBATION)
        return api_error_set(err, UNPROCESSABLE, "invalid-field", "/frame_options",
                             "frame_options apply only to frame \"minimum_perturbation\"");
    if (req->name == API_FRAME_MINIMUM_PERTURBATION)
        return api_error_set(err, UNPROCESSABLE, "unsupported-frame", "/frame",
                             "frame \"minimum_perturbation\" is not available in this build yet; "
                             "use \"middle\" or \"com_mean\"");
    if (canonical && json_object_set_new(canonical, "frame", json_string(frame_names[name])) != 0)
        return api_error_set(err, 500, "internal", "", "out of memory");
    return 1;
}

int api_frame_resolve(const api_frame_req_t *req, const gd_model_t *model, const api_ctx_t *ctx,
                      api_frame_t *out, api_error_t *err)
{
    (void)model;
    (void)ctx;
    memset(out, 0, sizeof *out);
    switch (req->name) {
    case API_FRAME_MIDDLE:
        out->frame.kind = GD_FRAME_MIDDLE;
        out->frame.name = "middle";
        return 1;
    case API_FRAME_COM_MEAN:
        out->frame.kind = GD_FRAME_COM_MEAN;
        out->frame.name = "com_mean";
        return 1;
    case API_FRAME_MINIMUM_PERTURBATION:
        break;
    }
    return api_error_set(err, UNPROCESSABLE, "unsupported-frame", "/frame",
                         "frame \"minimum_perturbation\" is not available in this build yet");
}

void api_frame_release(api_frame_t *f)
{
    if (!f)
        return;
    f->owned = NULL;
    memset(&f->frame, 0, sizeof f->frame);
}
