/* validate: shared JSON-reading helpers for the endpoint parsers (api/validate.h),
 * and the one reader of the "model" object (presets, defaults, ranges).
 *
 * Every failure is a 422 naming the member by its JSON pointer, so a client
 * can point at the exact number it got wrong.  Numbers are always emitted as
 * reals in canonical JSON so that 1 and 1.0 give the same cache key. */
#include "validate.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define UNPROCESSABLE 422
#define BAD_FIELD "invalid_field"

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

int api_check_members(const json_t *obj, const char *base, const char *const *allowed,
                      api_error_t *err)
{
    if (!json_is_object(obj))
        return api_error_set(err, UNPROCESSABLE, BAD_FIELD, base && *base ? base : "",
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
        if (!known) {
            char path[API_FIELD_LEN];
            api_path(path, sizeof path, base, key);
            return api_error_set(err, UNPROCESSABLE, "unknown_member", path,
                                 "unknown member \"%s\"", key);
        }
    }
    return 1;
}

/* Shared start of every getter: 1 and *v set when present, 0 when absent
 * (and not required), -1 on failure. */
static int member(const json_t *obj, const char *name, const char *base, int required,
                  json_t **v, char *path, size_t path_len, api_error_t *err)
{
    api_path(path, path_len, base, name);
    *v = json_is_object(obj) ? json_object_get(obj, name) : NULL;
    if (*v && !json_is_null(*v))
        return 1;
    if (required) {
        api_error_set(err, UNPROCESSABLE, "missing_field", path, "\"%s\" is required", name);
        return -1;
    }
    return 0;
}

int api_number_value(const json_t *v, const char *path, double *out, api_error_t *err)
{
    if (!json_is_number(v))
        return api_error_set(err, UNPROCESSABLE, BAD_FIELD, path, "%s must be a number", path);
    double x = json_number_value(v);
    if (!isfinite(x))
        return api_error_set(err, UNPROCESSABLE, BAD_FIELD, path, "%s must be finite", path);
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
        return api_error_set(err, UNPROCESSABLE, "out_of_range", path,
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
            return api_error_set(err, UNPROCESSABLE, "out_of_range", path,
                                 "%s = %lld is outside [%ld, %ld]", path, (long long)i, lo, hi);
        *out = (long)i;
        return 1;
    }
    if (!api_number_value(v, path, &x, err))
        return 0;
    if (x != floor(x))
        return api_error_set(err, UNPROCESSABLE, BAD_FIELD, path, "%s must be an integer", path);
    if (!(x >= (double)lo && x <= (double)hi))
        return api_error_set(err, UNPROCESSABLE, "out_of_range", path,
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
        return api_error_set(err, UNPROCESSABLE, BAD_FIELD, path, "%s must be true or false", path);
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
    return api_error_set(err, UNPROCESSABLE, BAD_FIELD, path, "%s must be one of %s", path, list);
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
        return api_error_set(err, UNPROCESSABLE, BAD_FIELD, path,
                             "%s must be an array of %zu numbers", path, n);
    double tmp[16];
    if (n > sizeof tmp / sizeof tmp[0])
        return api_error_set(err, 500, "internal", path, "vector too long");
    for (size_t i = 0; i < n; i++) {
        char ip[API_FIELD_LEN];
        api_path_index(ip, sizeof ip, path, i);
        if (!api_number_value(json_array_get(v, i), ip, &tmp[i], err))
            return 0;
    }
    memcpy(out, tmp, n * sizeof *out);
    return 1;
}

json_t *api_real(double v)
{
    return isfinite(v) ? json_real(v) : NULL;
}

json_t *api_real_array(const double *v, size_t n)
{
    json_t *a = json_array();
    if (!a)
        return NULL;
    for (size_t i = 0; i < n; i++) {
        json_t *x = api_real(v[i]);
        if (!x || json_array_append_new(a, x) != 0) {
            json_decref(a);
            return NULL;
        }
    }
    return a;
}

/* ---- exact number text -------------------------------------------------
 * 17 significant digits, correctly rounded (so the text parses back to the
 * same double), by integer arithmetic for the common magnitudes; ~4x faster
 * than snprintf("%.17g") and ~10x faster than building and dumping json_t. */

/* v > 0 normal, 1e-11 <= v < 1e17: N = round-half-even(v 10^k), k = 16 - d,
 * from v = m 2^e exactly: v 10^k = m 5^k 2^(e+k), m 5^k < 2^53 * 5^27 < 2^116. */
static int digits17(double v, int d, uint64_t *n_out)
{
    int k = 16 - d;
    if (k < 0 || k > 27)
        return 0;
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    int be = (int)((bits >> 52) & 0x7ff);
    if (be == 0 || be == 0x7ff)
        return 0;
    uint64_t m = (bits & ((1ULL << 52) - 1)) | (1ULL << 52);
    int e = be - 1075;
    static const uint64_t pow5[28] = {
        1ULL, 5ULL, 25ULL, 125ULL, 625ULL, 3125ULL, 15625ULL, 78125ULL, 390625ULL, 1953125ULL,
        9765625ULL, 48828125ULL, 244140625ULL, 1220703125ULL, 6103515625ULL, 30517578125ULL,
        152587890625ULL, 762939453125ULL, 3814697265625ULL, 19073486328125ULL,
        95367431640625ULL, 476837158203125ULL, 2384185791015625ULL, 11920928955078125ULL,
        59604644775390625ULL, 298023223876953125ULL, 1490116119384765625ULL,
        7450580596923828125ULL};
    unsigned __int128 p = (unsigned __int128)m * pow5[k];
    int s = e + k;
    unsigned __int128 n;
    if (s >= 0) {
        if (s > 10)
            return 0;
        n = p << s;
    } else {
        int sh = -s;
        if (sh >= 120)
            return 0;
        n = p >> sh;
        unsigned __int128 rem = p - (n << sh), half = (unsigned __int128)1 << (sh - 1);
        if (rem > half || (rem == half && (n & 1)))
            n++;
    }
    if (n >> 64)
        return 0;
    *n_out = (uint64_t)n;
    return 1;
}

size_t api_format_double(double v, char *out)
{
    char *o = out;
    if (v == 0) {
        const char *z = signbit(v) ? "-0.0" : "0.0";
        size_t zl = strlen(z);
        memcpy(o, z, zl + 1);
        return zl;
    }
    double a = fabs(v);
    int d = (int)floor(log10(a));
    uint64_t n = 0;
    int ok = a >= 1e-11 && a < 1e17 && digits17(a, d, &n);
    if (ok && n >= 100000000000000000ULL)
        ok = digits17(a, ++d, &n);
    else if (ok && n < 10000000000000000ULL)
        ok = digits17(a, --d, &n);
    if (!ok || n < 10000000000000000ULL || n >= 100000000000000000ULL) {
        int len = snprintf(out, 32, "%.17g", v);
        if (!strpbrk(out, ".en"))
            memcpy(out + len, ".0", 3), len += 2;
        return (size_t)len;
    }
    char dig[17];
    for (int i = 16; i >= 0; i--) {
        dig[i] = (char)('0' + n % 10);
        n /= 10;
    }
    int last = 16;
    while (last > 0 && dig[last] == '0')
        last--;
    if (v < 0)
        *o++ = '-';
    if (d >= 0) {
        for (int i = 0; i <= d; i++)
            *o++ = dig[i];
        *o++ = '.';
        if (last <= d)
            *o++ = '0';
        for (int i = d + 1; i <= last; i++)
            *o++ = dig[i];
    } else {
        *o++ = '0';
        *o++ = '.';
        for (int i = 0; i < -d - 1; i++)
            *o++ = '0';
        for (int i = 0; i <= last; i++)
            *o++ = dig[i];
    }
    *o = '\0';
    return (size_t)(o - out);
}

/* ---- models ------------------------------------------------------------- */

typedef struct {
    const char *name;
    gd_model_t model;
} preset_t;

static const preset_t presets[] = {
    {"purcell", {.kind = GD_MODEL_PURCELL, .links = {1, 1, 1},
                 .drag_coefficient = 1, .drag_ratio = 2}},
    {"perfect_fluid_eta_1_3", {.kind = GD_MODEL_PERFECT_FLUID, .links = {1.0 / 3, 1, 1.0 / 3},
                               .aspect_ratio = 0.2, .fluid_density = 1, .body_density = 1}},
    {"perfect_fluid_eta_1_2", {.kind = GD_MODEL_PERFECT_FLUID, .links = {0.5, 1, 0.5},
                               .aspect_ratio = 0.2, .fluid_density = 1, .body_density = 1}},
};

static const char *const model_types[] = {"purcell", "perfect_fluid", NULL};

static const char *const purcell_members[] = {"preset", "type", "links", "drag_coefficient",
                                              "drag_ratio", NULL};
static const char *const perfect_fluid_members[] = {"preset", "type", "links", "aspect_ratio",
                                                    "fluid_density", "body_density", NULL};

static gd_model_t model_defaults(gd_model_kind_t kind)
{
    gd_model_t m = {.kind = kind, .links = {1, 1, 1}};
    if (kind == GD_MODEL_PURCELL) {
        m.drag_coefficient = 1;
        m.drag_ratio = 2;
    } else {
        m.aspect_ratio = 0.2;
        m.fluid_density = 1;
        m.body_density = 1;
    }
    return m;
}

int api_model_preset(size_t i, const char **name, gd_model_t *model)
{
    if (i >= sizeof presets / sizeof presets[0])
        return 0;
    *name = presets[i].name;
    *model = presets[i].model;
    return 1;
}

gd_model_t api_model_defaults(gd_model_kind_t kind)
{
    return model_defaults(kind);
}

json_t *api_model_to_json(const gd_model_t *m)
{
    json_t *o = json_object();
    if (!o)
        return NULL;
    json_t *links = api_real_array(m->links, 3);
    int ok = links != NULL;
    ok = ok && json_object_set_new(o, "type", json_string(model_types[m->kind == GD_MODEL_PURCELL ? 0 : 1])) == 0;
    ok = ok && json_object_set_new(o, "links", links) == 0;
    links = NULL;
    if (m->kind == GD_MODEL_PURCELL) {
        ok = ok && json_object_set_new(o, "drag_coefficient", api_real(m->drag_coefficient)) == 0;
        ok = ok && json_object_set_new(o, "drag_ratio", api_real(m->drag_ratio)) == 0;
    } else {
        ok = ok && json_object_set_new(o, "aspect_ratio", api_real(m->aspect_ratio)) == 0;
        ok = ok && json_object_set_new(o, "fluid_density", api_real(m->fluid_density)) == 0;
        ok = ok && json_object_set_new(o, "body_density", api_real(m->body_density)) == 0;
    }
    if (!ok) {
        json_decref(links);
        json_decref(o);
        return NULL;
    }
    return o;
}

/* A preset is a starting point: explicit members override its parameters
 * (e.g. {"preset": "purcell", "drag_ratio": 1.5}); "type", if also given,
 * must agree with the preset's.  The canonical model keeps "preset" so the
 * answer says where the defaults came from. */
int api_model_parse(const json_t *body, const char *name, gd_model_t *out,
                    json_t **canonical, api_error_t *err)
{
    char base[API_FIELD_LEN];
    api_path(base, sizeof base, "", name);
    *canonical = NULL;
    const json_t *obj = json_is_object(body) ? json_object_get(body, name) : NULL;
    if (!obj || json_is_null(obj))
        return api_error_set(err, UNPROCESSABLE, "missing_field", base,
                             "\"%s\" is required: {\"preset\": \"purcell\"} or "
                             "{\"type\": \"purcell\"|\"perfect_fluid\", ...}", name);
    if (!json_is_object(obj))
        return api_error_set(err, UNPROCESSABLE, BAD_FIELD, base, "%s must be a JSON object", base);

    const preset_t *preset = NULL;
    json_t *pv = json_object_get(obj, "preset");
    if (pv && !json_is_null(pv)) {
        char ppath[API_FIELD_LEN];
        api_path(ppath, sizeof ppath, base, "preset");
        for (size_t i = 0; i < sizeof presets / sizeof presets[0]; i++)
            if (json_is_string(pv) && strcmp(json_string_value(pv), presets[i].name) == 0)
                preset = &presets[i];
        if (!preset)
            return api_error_set(err, UNPROCESSABLE, "unknown_preset", ppath,
                                 "unknown preset; known presets: \"purcell\", "
                                 "\"perfect_fluid_eta_1_3\", \"perfect_fluid_eta_1_2\"");
    }

    int type = -1;
    if (!api_get_enum(obj, "type", base, preset == NULL, model_types, &type, err))
        return 0;
    gd_model_t m;
    if (preset) {
        m = preset->model;
        if (type >= 0 && type != (int)preset->model.kind) {
            char tpath[API_FIELD_LEN];
            api_path(tpath, sizeof tpath, base, "type");
            return api_error_set(err, UNPROCESSABLE, BAD_FIELD, tpath,
                                 "type \"%s\" contradicts preset \"%s\"", model_types[type],
                                 preset->name);
        }
    } else {
        m = model_defaults((gd_model_kind_t)type);
    }

    if (!api_check_members(obj, base, m.kind == GD_MODEL_PURCELL ? purcell_members
                                                                   : perfect_fluid_members, err))
        return 0;

    double links[3];
    if (api_get_vec(obj, "links", base, 0, 3, links, err) == 0)
        return 0;
    json_t *lv = json_object_get(obj, "links");
    if (lv && !json_is_null(lv)) {
        char lpath[API_FIELD_LEN];
        api_path(lpath, sizeof lpath, base, "links");
        for (int i = 0; i < 3; i++) {
            char ip[API_FIELD_LEN];
            api_path_index(ip, sizeof ip, lpath, (size_t)i);
            if (!(links[i] >= GD_LINK_MIN && links[i] <= GD_LINK_MAX))
                return api_error_set(err, UNPROCESSABLE, "out_of_range", ip,
                                     "link length %s = %.17g is outside [%g, %g]", ip, links[i],
                                     GD_LINK_MIN, GD_LINK_MAX);
            m.links[i] = links[i];
        }
    }
    int ok;
    if (m.kind == GD_MODEL_PURCELL) {
        ok = api_get_number(obj, "drag_coefficient", base, 0, GD_DRAG_COEFFICIENT_MIN,
                            GD_DRAG_COEFFICIENT_MAX, &m.drag_coefficient, err) &&
             api_get_number(obj, "drag_ratio", base, 0, GD_DRAG_RATIO_MIN, GD_DRAG_RATIO_MAX,
                            &m.drag_ratio, err);
    } else {
        int body_given = json_object_get(obj, "body_density") &&
                         !json_is_null(json_object_get(obj, "body_density"));
        ok = api_get_number(obj, "aspect_ratio", base, 0, GD_ASPECT_RATIO_MIN, GD_ASPECT_RATIO_MAX,
                            &m.aspect_ratio, err) &&
             api_get_number(obj, "fluid_density", base, 0, GD_FLUID_DENSITY_MIN,
                            GD_FLUID_DENSITY_MAX, &m.fluid_density, err);
        /* The body density defaults to the fluid's (a neutrally buoyant swimmer),
         * also when only the fluid density is overridden. */
        if (ok && !body_given)
            m.body_density = m.fluid_density;
        ok = ok && api_get_number(obj, "body_density", base, 0, GD_BODY_DENSITY_MIN,
                                  GD_BODY_DENSITY_MAX, &m.body_density, err);
    }
    if (!ok)
        return 0;

    gd_error_t cerr;
    gd_error_init(&cerr);
    if (gd_model_validate(&m, &cerr) != GD_OK)
        return api_error_from_core(err, &cerr, base);

    json_t *c = api_model_to_json(&m);
    if (!c || (preset && json_object_set_new(c, "preset", json_string(preset->name)) != 0)) {
        json_decref(c);
        return api_error_set(err, 500, "internal", base, "out of memory");
    }
    *out = m;
    *canonical = c;
    return 1;
}
