/* validate: shared JSON-reading helpers for the endpoint parsers (api/validate.h),
 * and the one reader of the "model" object (presets, defaults, ranges).
 *
 * Every failure is a 422 naming the member by its JSON pointer, so a client
 * can point at the exact number it got wrong.  Numbers are always emitted as
 * reals in canonical JSON so that 1 and 1.0 give the same cache key. */
#include "validate.h"

#include <ctype.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "encode.h"


void api_path(char *buf, size_t len, const char *base, const char *name)
{
    size_t n = (size_t)snprintf(buf, len, "%s/", base ? base : "");
    if (n >= len)
        return;
    for (const char *p = name; *p && n + 3 < len; p++) {
        if (*p == '~') {
            buf[n++] = '~';
            buf[n++] = '0';
        } else if (*p == '/') {
            buf[n++] = '~';
            buf[n++] = '1';
        } else {
            buf[n++] = *p;
        }
    }
    buf[n] = '\0';
}

void api_path_index(char *buf, size_t len, const char *base, size_t index)
{
    /* leave room for the index so a long base is cut, not the index */
    int keep = len > 24 ? (int)(len - 24) : 0;
    snprintf(buf, len, "%.*s/%zu", keep, base ? base : "", index);
}

/* ---- unknown members: the nearest valid name ----------------------------
 * A member a client misspelt or named from habit gets a suggestion: a name
 * people naturally send for a member (a circle's "radius" is its
 * "amplitude"), else the valid member at the smallest edit distance when
 * that distance is small for the name's length, else the list of the valid
 * members at that place. */

/* Names clients send for a member that has another name here: suggested
 * only where the target is a valid member. */
static const char *const synonyms[][2] = {
    {"radius", "amplitude"}, {"r", "amplitude"},        {"size", "amplitude"},
    {"half_side", "half_width"}, {"side", "half_width"}, {"start", "from"},
    {"begin", "from"},       {"end", "to"},             {"stop", "to"},
    {"n", "count"},          {"num", "count"},          {"steps", "count"},
    {"cnt", "count"},
    {"number", "count"},     {"model_type", "type"},    {"kind", "type"},
    {"shape", "type"},       {"alpha", "aspect_ratio"}, {"rho", "fluid_density"},
};

/* Levenshtein distance, ASCII case folded; names longer than 63 count as far. */
static size_t edit_distance(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    if (la > 63 || lb > 63)
        return SIZE_MAX;
    size_t row[64];
    for (size_t j = 0; j <= lb; j++)
        row[j] = j;
    for (size_t i = 1; i <= la; i++) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= lb; j++) {
            size_t up = row[j];
            int same = tolower((unsigned char)a[i - 1]) == tolower((unsigned char)b[j - 1]);
            size_t best = diag + (same ? 0 : 1);
            if (up + 1 < best)
                best = up + 1;
            if (row[j - 1] + 1 < best)
                best = row[j - 1] + 1;
            diag = up;
            row[j] = best;
        }
    }
    return row[lb];
}

const char *api_nearest_member(const char *key, const char *const *allowed)
{
    for (size_t s = 0; s < sizeof synonyms / sizeof *synonyms; s++)
        if (strcasecmp(key, synonyms[s][0]) == 0)
            for (size_t i = 0; allowed && allowed[i]; i++)
                if (strcmp(allowed[i], synonyms[s][1]) == 0)
                    return allowed[i];
    size_t len = strlen(key);
    /* one edit in a short name, two up to 6 characters, three beyond */
    size_t limit = len <= 3 ? 1 : len <= 6 ? 2 : 3;
    const char *best = NULL;
    size_t best_d = SIZE_MAX;
    for (size_t i = 0; allowed && allowed[i]; i++) {
        size_t d = edit_distance(key, allowed[i]);
        if (d < best_d) {
            best_d = d;
            best = allowed[i];
        }
    }
    return best && best_d <= limit ? best : NULL;
}

int api_unknown_member(const char *key, const char *base, const char *const *allowed,
                       api_error_t *err)
{
    char path[API_FIELD_LEN];
    api_path(path, sizeof path, base, key);
    const char *near = api_nearest_member(key, allowed);
    if (near)
        return api_error_set(err, API_PROBLEM_UNKNOWN_MEMBER, path,
                             "unknown member \"%s\"; did you mean %s?", key, near);
    char list[384];
    size_t used = 0;
    list[0] = '\0';
    for (size_t i = 0; allowed && allowed[i] && used < sizeof list; i++)
        used += (size_t)snprintf(list + used, sizeof list - used, "%s%s", i ? ", " : "", allowed[i]);
    return api_error_set(err, API_PROBLEM_UNKNOWN_MEMBER, path,
                         "unknown member \"%s\"; the members here are %s", key, list);
}

int api_check_members(const json_t *obj, const char *base, const char *const *allowed,
                      api_error_t *err)
{
    if (!json_is_object(obj))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, base && *base ? base : "",
                             "%s must be a JSON object", base && *base ? base : "the body");
    const char *key;
    json_t *value;
    json_object_foreach((json_t *)obj, key, value) {
        int known = 0;
        for (size_t i = 0; allowed && allowed[i]; i++)
            if (strcmp(allowed[i], key) == 0) {
                known = 1;
                break;
            }
        if (!known)
            return api_unknown_member(key, base, allowed, err);
    }
    return 1;
}

/* Shared start of every getter: 1 and *v set when present, 0 when absent
 * (and not required), -1 on failure. */
void *api_request_new(const json_t *body, const char *const *members, size_t size,
                      json_t **canonical, api_error_t *err)
{
    *canonical = NULL;
    if (!api_check_members(body, "", members, err))
        return NULL;
    void *r = calloc(1, size);
    json_t *c = json_object();
    if (!r || !c) {
        free(r);
        json_decref(c);
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    *canonical = c;
    return r;
}

static int member(const json_t *obj, const char *name, const char *base, int required,
                  json_t **v, char *path, size_t path_len, api_error_t *err)
{
    api_path(path, path_len, base, name);
    *v = json_is_object(obj) ? json_object_get(obj, name) : NULL;
    if (*v && !json_is_null(*v))
        return 1;
    if (required) {
        api_error_set(err, API_PROBLEM_MISSING_FIELD, path, "\"%s\" is required", name);
        return -1;
    }
    return 0;
}

int api_number_value(const json_t *v, const char *path, double *out, api_error_t *err)
{
    if (!json_is_number(v))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path, "%s must be a number", path);
    double x = json_number_value(v);
    if (!isfinite(x))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path, "%s must be finite", path);
    *out = x;
    return 1;
}

int api_get_number(const json_t *obj, const char *name, const char *base, int required,
                   double lo, double hi, double *out, api_error_t *err)
{
    char path[API_FIELD_LEN];
    json_t *v;
    int r = member(obj, name, base, required, &v, path, sizeof path, err);
    if (r <= 0)
        return r == 0;
    double x;
    if (!api_number_value(v, path, &x, err))
        return 0;
    if (!(x >= lo && x <= hi))
        return api_error_set(err, API_PROBLEM_OUT_OF_RANGE, path,
                             "%s = %.17g is outside [%.17g, %.17g]", path, x, lo, hi);
    *out = x;
    return 1;
}

int api_get_int(const json_t *obj, const char *name, const char *base, int required,
                long lo, long hi, long *out, api_error_t *err)
{
    char path[API_FIELD_LEN];
    json_t *v;
    int r = member(obj, name, base, required, &v, path, sizeof path, err);
    if (r <= 0)
        return r == 0;
    double x;
    if (json_is_integer(v)) {
        json_int_t i = json_integer_value(v);
        if (i < lo || i > hi)
            return api_error_set(err, API_PROBLEM_OUT_OF_RANGE, path,
                                 "%s = %lld is outside [%ld, %ld]", path, (long long)i, lo, hi);
        *out = (long)i;
        return 1;
    }
    if (!api_number_value(v, path, &x, err))
        return 0;
    if (x != floor(x))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path, "%s must be an integer", path);
    if (!(x >= (double)lo && x <= (double)hi))
        return api_error_set(err, API_PROBLEM_OUT_OF_RANGE, path,
                             "%s = %.17g is outside [%ld, %ld]", path, x, lo, hi);
    *out = (long)x;
    return 1;
}

int api_get_bool(const json_t *obj, const char *name, const char *base, int required,
                 int *out, api_error_t *err)
{
    char path[API_FIELD_LEN];
    json_t *v;
    int r = member(obj, name, base, required, &v, path, sizeof path, err);
    if (r <= 0)
        return r == 0;
    if (!json_is_boolean(v))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path, "%s must be true or false", path);
    *out = json_is_true(v);
    return 1;
}

int api_get_enum(const json_t *obj, const char *name, const char *base, int required,
                 const char *const *choices, int *out, api_error_t *err)
{
    char path[API_FIELD_LEN];
    json_t *v;
    int r = member(obj, name, base, required, &v, path, sizeof path, err);
    if (r <= 0)
        return r == 0;
    char list[256] = "";
    size_t used = 0;
    for (size_t i = 0; choices[i]; i++) {
        if (json_is_string(v) && strcmp(json_string_value(v), choices[i]) == 0) {
            *out = (int)i;
            return 1;
        }
        if (used < sizeof list)
            used += (size_t)snprintf(list + used, sizeof list - used, "%s\"%s\"", i ? ", " : "",
                                     choices[i]);
    }
    return api_error_set(err, API_PROBLEM_INVALID_FIELD, path, "%s must be one of %s", path, list);
}

int api_get_vec(const json_t *obj, const char *name, const char *base, int required,
                size_t n, double *out, api_error_t *err)
{
    char path[API_FIELD_LEN];
    json_t *v;
    int r = member(obj, name, base, required, &v, path, sizeof path, err);
    if (r <= 0)
        return r == 0;
    if (!json_is_array(v) || json_array_size(v) != n)
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                             "%s must be an array of %zu numbers", path, n);
    double tmp[16];
    if (n > sizeof tmp / sizeof tmp[0])
        return api_error_set(err, API_PROBLEM_INTERNAL, path, "vector too long");
    for (size_t i = 0; i < n; i++) {
        char ip[API_FIELD_LEN];
        api_path_index(ip, sizeof ip, path, i);
        if (!api_number_value(json_array_get(v, i), ip, &tmp[i], err))
            return 0;
    }
    memcpy(out, tmp, n * sizeof *out);
    return 1;
}

/* ---- models ------------------------------------------------------------- */

/* Everything below reads the model descriptors (core/model.h): the type
 * names, the parameters with their ranges, the presets.  No physics is
 * named here, so a registered model parses like a built-in one. */

/* "<q>a<q><sep><q>b<q>..." of the known type names or preset names. */
static void join_names(char *buf, size_t len, int presets, const char *sep)
{
    size_t used = 0;
    int first = 1;
    buf[0] = '\0';
    const gd_model_desc_t *d;
    for (size_t i = 0; (d = gd_model_at(i)) != NULL; i++)
        for (size_t j = 0; j < (presets ? d->npresets : 1); j++) {
            if (used < len)
                used += (size_t)snprintf(buf + used, len - used, "%s\"%s\"", first ? "" : sep,
                                         presets ? d->presets[j].name : d->name);
            first = 0;
        }
}

int api_model_preset(size_t i, const char **name, gd_model_t *model)
{
    const gd_model_desc_t *d;
    for (size_t t = 0; (d = gd_model_at(t)) != NULL; t++) {
        if (i < d->npresets) {
            *name = d->presets[i].name;
            *model = gd_model_of_preset(d, &d->presets[i]);
            return 1;
        }
        i -= d->npresets;
    }
    return 0;
}

json_t *api_model_to_json(const gd_model_t *m)
{
    json_t *o = json_object();
    if (!o)
        return NULL;
    json_t *links = api_real_array(m->links, 3);
    int ok = links != NULL;
    ok = ok && json_object_set_new(o, "type", json_string(m->desc->name)) == 0;
    ok = ok && json_object_set_new(o, "links", links) == 0;
    links = NULL;
    for (size_t i = 0; ok && i < m->desc->nparams; i++)
        ok = json_object_set_new(o, m->desc->params[i].name, api_real(m->params[i])) == 0;
    if (!ok) {
        json_decref(links);
        json_decref(o);
        return NULL;
    }
    return o;
}

static int given(const json_t *obj, const char *name)
{
    const json_t *v = json_object_get(obj, name);
    return v && !json_is_null(v);
}

/* The members a model object of this type may have. */
static int check_model_members(const json_t *obj, const char *base, const gd_model_desc_t *d,
                               api_error_t *err)
{
    const char *allowed[GD_MODEL_MAX_PARAMS + 4] = {"preset", "type", "links"};
    for (size_t i = 0; i < d->nparams; i++)
        allowed[3 + i] = d->params[i].name;
    /* A parameter of another model type (aspect_ratio on a Purcell model)
     * says whose it is, from the descriptors' parameter tables. */
    const char *key;
    json_t *value;
    json_object_foreach((json_t *)obj, key, value) {
        int known = 0;
        for (size_t i = 0; allowed[i]; i++)
            known |= strcmp(allowed[i], key) == 0;
        if (known)
            continue;
        const gd_model_desc_t *o;
        for (size_t t = 0; (o = gd_model_at(t)) != NULL; t++)
            for (size_t i = 0; o != d && i < o->nparams; i++)
                if (strcmp(o->params[i].name, key) == 0) {
                    char path[API_FIELD_LEN];
                    api_path(path, sizeof path, base, key);
                    return api_error_set(err, API_PROBLEM_UNKNOWN_MEMBER, path,
                                         "unknown member \"%s\": %s belongs to %s, and this "
                                         "model is %s", key, key, o->name, d->name);
                }
    }
    return api_check_members(obj, base, allowed, err);
}

/* The type named by "type" (or NULL when absent and not required). */
static int parse_model_type(const json_t *obj, const char *base, int required,
                            const gd_model_desc_t **out, api_error_t *err)
{
    const char *names[GD_MODEL_MAX_COUNT + 1];
    size_t n = 0;
    for (const gd_model_desc_t *d; n < GD_MODEL_MAX_COUNT && (d = gd_model_at(n)) != NULL; n++)
        names[n] = d->name;
    names[n] = NULL;
    int type = -1;
    if (!api_get_enum(obj, "type", base, required, names, &type, err))
        return 0;
    *out = type >= 0 ? gd_model_at((size_t)type) : NULL;
    return 1;
}

/* A preset is a starting point: explicit members override its parameters
 * (e.g. {"preset": "purcell", "drag_ratio": 1.5}); "type", if also given,
 * must agree with the preset's.  The canonical model keeps "preset" so the
 * answer says where the defaults came from. */
int api_model_parse(const json_t *body, const char *name, gd_model_t *out,
                    json_t **canonical, api_error_t *err)
{
    char base[API_FIELD_LEN];
    char list[512];
    api_path(base, sizeof base, "", name);
    *canonical = NULL;
    const json_t *obj = json_is_object(body) ? json_object_get(body, name) : NULL;
    if (!obj || json_is_null(obj)) {
        const gd_model_desc_t *first = gd_model_at(0);
        join_names(list, sizeof list, 0, "|");
        return api_error_set(err, API_PROBLEM_MISSING_FIELD, base,
                             "\"%s\" is required: {\"preset\": \"%s\"} or "
                             "{\"type\": %s, ...}", name,
                             first && first->npresets ? first->presets[0].name : "", list);
    }
    if (!json_is_object(obj))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, base, "%s must be a JSON object", base);

    const gd_model_desc_t *preset_desc = NULL;
    const gd_model_preset_t *preset = NULL;
    json_t *pv = json_object_get(obj, "preset");
    if (pv && !json_is_null(pv)) {
        char ppath[API_FIELD_LEN];
        api_path(ppath, sizeof ppath, base, "preset");
        if (json_is_string(pv))
            preset = gd_model_find_preset(json_string_value(pv), &preset_desc);
        if (!preset) {
            join_names(list, sizeof list, 1, ", ");
            return api_error_set(err, API_PROBLEM_UNKNOWN_PRESET, ppath,
                                 "unknown preset; known presets: %s", list);
        }
    }

    const gd_model_desc_t *type = NULL;
    if (!parse_model_type(obj, base, preset == NULL, &type, err))
        return 0;
    gd_model_t m;
    if (preset) {
        m = gd_model_of_preset(preset_desc, preset);
        if (type && type != preset_desc) {
            char tpath[API_FIELD_LEN];
            api_path(tpath, sizeof tpath, base, "type");
            return api_error_set(err, API_PROBLEM_INVALID_FIELD, tpath,
                                 "type \"%s\" contradicts preset \"%s\"", type->name,
                                 preset->name);
        }
    } else {
        m = gd_model_defaults(type);
    }
    const gd_model_desc_t *d = m.desc;

    if (!check_model_members(obj, base, d, err))
        return 0;

    double links[3];
    if (api_get_vec(obj, "links", base, 0, 3, links, err) == 0)
        return 0;
    if (given(obj, "links")) {
        char lpath[API_FIELD_LEN];
        api_path(lpath, sizeof lpath, base, "links");
        for (int i = 0; i < 3; i++) {
            char ip[API_FIELD_LEN];
            api_path_index(ip, sizeof ip, lpath, (size_t)i);
            if (!(links[i] >= GD_LINK_MIN && links[i] <= GD_LINK_MAX))
                return api_error_set(err, API_PROBLEM_OUT_OF_RANGE, ip,
                                     "link length %s = %.17g is outside [%g, %g]", ip, links[i],
                                     GD_LINK_MIN, GD_LINK_MAX);
            m.links[i] = links[i];
        }
    }
    for (size_t i = 0; i < d->nparams; i++) {
        const gd_model_param_t *p = &d->params[i];
        if (!api_get_number(obj, p->name, base, 0, p->min, p->max, &m.params[i], err))
            return 0;
    }
    /* a parameter absent from the request that follows another takes its
     * value as read (after every given one is in place) */
    for (size_t i = 0; i < d->nparams; i++) {
        int src = d->params[i].default_same_as;
        if (src > 0 && !given(obj, d->params[i].name))
            m.params[i] = m.params[src - 1];
    }

    gd_error_t cerr;
    gd_error_init(&cerr);
    if (gd_model_validate(&m, &cerr) != GD_OK)
        return api_error_from_core(err, &cerr, base);

    json_t *c = api_model_to_json(&m);
    if (!c || (preset && json_object_set_new(c, "preset", json_string(preset->name)) != 0)) {
        json_decref(c);
        return api_error_set(err, API_PROBLEM_INTERNAL, base, "out of memory");
    }
    *out = m;
    *canonical = c;
    return 1;
}
