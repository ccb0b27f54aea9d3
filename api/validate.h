/* validate: shared JSON-reading helpers for the endpoint parsers.
 *
 * Every getter takes the enclosing object, the member name and the JSON
 * pointer of the enclosing object ("" for the body, "/model", "/gait/points/3")
 * and on failure fills api_error_t with status 422 and the member's full
 * pointer ("/model/links/1").  They return 1 on success and 0 on failure, so
 * parsers chain them with && and stop at the first failure (which is the one
 * reported, as api_error_t keeps the first).  "Optional" getters leave *out
 * untouched when the member is absent or null. */
#ifndef API_VALIDATE_H
#define API_VALIDATE_H

#include <jansson.h>

#include "api.h"
#include "connection.h"

/* Build "<base>/<name>" (or "<base>/<index>") into buf (JSON pointer, with
 * '~' and '/' escaped in names). */
void api_path(char *buf, size_t len, const char *base, const char *name);
void api_path_index(char *buf, size_t len, const char *base, size_t index);

/* The 422 for an unknown member `key` of the object at `base`: a suggestion
 * (api_nearest_member) when there is one, else the list of the members
 * allowed there.  Returns 0. */
int api_unknown_member(const char *key, const char *base, const char *const *allowed,
                       api_error_t *err);
/* The allowed member a client most likely meant by `key` (a name people
 * send for it, or the nearest by edit distance when that is close), or NULL. */
const char *api_nearest_member(const char *key, const char *const *allowed);
/* The body must be a JSON object whose members are all in `allowed`
 * (NULL-terminated); an unknown member is a 422 naming it (catches typos,
 * with a suggestion: api_unknown_member). */
int api_check_members(const json_t *obj, const char *base, const char *const *allowed,
                      api_error_t *err);

/* The start of every POST endpoint's parse: the body must be an object of
 * only `members`; returns a zeroed request of `size` bytes (free() it) and
 * an empty canonical object in *canonical, or NULL with err filled. */
void *api_request_new(const json_t *body, const char *const *members, size_t size,
                      json_t **canonical, api_error_t *err);

/* Finite number (integer or real) within [lo, hi]. */
int api_get_number(const json_t *obj, const char *name, const char *base, int required,
                   double lo, double hi, double *out, api_error_t *err);
/* Integer within [lo, hi] (a real with an integral value is accepted). */
int api_get_int(const json_t *obj, const char *name, const char *base, int required,
                long lo, long hi, long *out, api_error_t *err);
int api_get_bool(const json_t *obj, const char *name, const char *base, int required,
                 int *out, api_error_t *err);
/* One of `choices` (NULL-terminated); *out is its index. */
int api_get_enum(const json_t *obj, const char *name, const char *base, int required,
                 const char *const *choices, int *out, api_error_t *err);
/* Array of exactly n finite numbers. */
int api_get_vec(const json_t *obj, const char *name, const char *base, int required,
                size_t n, double *out, api_error_t *err);
/* A JSON value that must be a finite number; `path` is its own pointer. */
int api_number_value(const json_t *v, const char *path, double *out, api_error_t *err);

/* The "model" member: {"preset": "..."} or {"type": "<model>", ...}, any
 * model of core/model.h's registry (built-in or registered), its members
 * and ranges from the model's descriptor.  Fills every default, validates
 * with gd_model_validate, and returns in *canonical (new reference) the
 * full model object (type, every parameter, and "preset" when one was
 * named) for the answer and the cache key. */
int api_model_parse(const json_t *body, const char *name, gd_model_t *out,
                    json_t **canonical, api_error_t *err);
/* The presets of every known model, in registry order (`purcell`,
 * `perfect_fluid_eta_1_3`, `perfect_fluid_eta_1_2`, then registered ones);
 * returns 0 past the last.  A preset in a request may be combined with
 * explicit parameters, which override the preset's. */
int api_model_preset(size_t i, const char **name, gd_model_t *model);
/* The same model as JSON (type, links, every parameter in table order). */
json_t *api_model_to_json(const gd_model_t *model);

#endif
