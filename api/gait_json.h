/* gait_json: the "gait" JSON object <-> core gd_gait_t.
 *
 *   {"type": "circle", "amplitude", "center", "direction", "phase"}
 *   {"type": "ellipse", "radii", "rotation", "center", "direction", "phase"}
 *   {"type": "square", "half_width", "center", "direction"}
 *   {"type": "fourier", "phi1": {"a0", "cos", "sin"}, "phi2": {...}}
 *   {"type": "polyline", "points": [[phi1, phi2], ...], "interpolation": "linear"|"spline"}
 * Defaults: center [0, 0], direction "ccw", phase API_GAIT_DEFAULT_PHASE,
 * rotation 0, a0 0, cos/sin [], interpolation "linear". */
#ifndef API_GAIT_JSON_H
#define API_GAIT_JSON_H

#include <jansson.h>

#include "api.h"
#include "gait.h"

/* The start angle of circles and ellipses when "phase" is absent, on
 * /v1/displacement and /v1/sweep alike: pi/4, the diagonal phi1 = phi2 for a
 * centred circle, where the cycle's net y and theta vanish by the swimmer's
 * front-back symmetry (README, "Defaults"). */
#define API_GAIT_DEFAULT_PHASE 0.78539816339744831

/* Parse and validate body member `name` ("gait") into *out (prepared; free
 * with gd_gait_free).  Errors are 422 naming the field ("/gait/points/3").
 * *canonical (may be NULL) receives the gait with every default filled. */
int api_gait_parse(const json_t *body, const char *name, gd_gait_t *out, json_t **canonical,
                   api_error_t *err);
/* Parse a gait object that sits at JSON pointer `path`. */
int api_gait_parse_value(const json_t *gait, const char *path, gd_gait_t *out,
                         json_t **canonical, api_error_t *err);
/* The gait as the same JSON (NULL on a non-finite value). */
json_t *api_gait_to_json(const gd_gait_t *gait);
/* The same, but a polyline's "points" member is points_at (a placeholder
 * the caller's text encoder replaces with gait->points, api/json_text.h:
 * api_text_json_splice and api_text_pairs); other kinds as above. */
json_t *api_gait_to_json_points_at(const gd_gait_t *gait, json_t *points_at);

#endif
