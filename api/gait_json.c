/* gait_json: the "gait" object of /v1/displacement (and the polylines PMP
 * answers with) <-> core gd_gait_t.  Shape checks happen here (types, array
 * lengths, limits before allocating); value checks (positive amplitude,
 * repeated points, limits) are core's gd_gait_prepare, whose relative field
 * ("points/3") is joined to the gait's pointer ("/gait/points/3"). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_json.h"
#include "encode.h"
#include "validate.h"


static const char *const gait_types[] = {"circle", "ellipse", "square", "fourier", "polyline", NULL};
static const char *const directions[] = {"ccw", "cw", NULL};
static const char *const interpolations[] = {"linear", "spline", NULL};

static const char *const circle_members[] = {"type", "amplitude", "center", "direction", "phase", NULL};
static const char *const ellipse_members[] = {"type", "radii", "rotation", "center", "direction", "phase", NULL};
static const char *const square_members[] = {"type", "half_width", "center", "direction", NULL};
static const char *const fourier_members[] = {"type", "phi1", "phi2", NULL};
static const char *const series_members[] = {"a0", "cos", "sin", NULL};
static const char *const polyline_members[] = {"type", "points", "interpolation", NULL};

static int parse_coeffs(const json_t *series, const char *name, const char *base, double *out,
                        int *n, api_error_t *err)
{
    char path[API_FIELD_LEN];
    api_path(path, sizeof path, base, name);
    const json_t *a = json_object_get(series, name);
    if (!a || json_is_null(a))
        return 1;
    if (!json_is_array(a))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                             "%s must be an array of numbers", path);
    if (json_array_size(a) > GD_GAIT_MAX_HARMONICS)
        return api_error_set(err, API_PROBLEM_TOO_LARGE, path,
                             "%s has %zu harmonics; at most %d", path, json_array_size(a),
                             GD_GAIT_MAX_HARMONICS);
    for (size_t k = 0; k < json_array_size(a); k++) {
        char ip[API_FIELD_LEN];
        api_path_index(ip, sizeof ip, path, k);
        if (!api_number_value(json_array_get(a, k), ip, &out[k], err))
            return 0;
    }
    if ((int)json_array_size(a) > *n)
        *n = (int)json_array_size(a);
    return 1;
}

static int parse_series(const json_t *gait, const char *name, const char *base,
                        gd_fourier_series_t *fs, api_error_t *err)
{
    char path[API_FIELD_LEN];
    api_path(path, sizeof path, base, name);
    const json_t *s = json_object_get(gait, name);
    if (!s || json_is_null(s))
        return api_error_set(err, API_PROBLEM_MISSING_FIELD, path, "\"%s\" is required", name);
    memset(fs, 0, sizeof *fs);
    return api_check_members(s, path, series_members, err) &&
           api_get_number(s, "a0", path, 0, -INFINITY, INFINITY, &fs->a0, err) &&
           parse_coeffs(s, "cos", path, fs->cos_k, &fs->n, err) &&
           parse_coeffs(s, "sin", path, fs->sin_k, &fs->n, err);
}

static int parse_points(const json_t *gait, const char *base, gd_gait_t *g, api_error_t *err)
{
    char path[API_FIELD_LEN];
    api_path(path, sizeof path, base, "points");
    const json_t *a = json_object_get(gait, "points");
    if (!a || json_is_null(a))
        return api_error_set(err, API_PROBLEM_MISSING_FIELD, path, "\"points\" is required");
    if (!json_is_array(a))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                             "%s must be an array of [phi1, phi2] pairs", path);
    size_t n = json_array_size(a);
    if (n < 3)
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                             "%s needs at least 3 points, got %zu", path, n);
    if (n > GD_GAIT_MAX_POINTS + 1)
        return api_error_set(err, API_PROBLEM_TOO_LARGE, path,
                             "%s has %zu points; at most %d", path, n, GD_GAIT_MAX_POINTS);
    g->points = malloc(n * sizeof *g->points);
    if (!g->points)
        return api_error_set(err, API_PROBLEM_INTERNAL, path, "out of memory");
    g->npoints = n;
    for (size_t i = 0; i < n; i++) {
        char ip[API_FIELD_LEN];
        api_path_index(ip, sizeof ip, path, i);
        const json_t *p = json_array_get(a, i);
        if (!json_is_array(p) || json_array_size(p) != 2)
            return api_error_set(err, API_PROBLEM_INVALID_FIELD, ip,
                                 "%s must be a [phi1, phi2] pair", ip);
        for (size_t k = 0; k < 2; k++) {
            char kp[API_FIELD_LEN];
            api_path_index(kp, sizeof kp, ip, k);
            if (!api_number_value(json_array_get(p, k), kp, &g->points[i][k], err))
                return 0;
        }
    }
    return 1;
}

int api_gait_parse_value(const json_t *gj, const char *path, gd_gait_t *g, json_t **canonical,
                         api_error_t *err)
{
    memset(g, 0, sizeof *g);
    if (canonical)
        *canonical = NULL;
    if (!json_is_object(gj))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                             "%s must be a gait object with a \"type\"", path);
    int type = -1, dir = 0, interp = 0;
    if (!api_get_enum(gj, "type", path, 1, gait_types, &type, err))
        return 0;
    g->kind = (gd_gait_kind_t)type;
    if (g->kind == GD_GAIT_CIRCLE || g->kind == GD_GAIT_ELLIPSE)
        g->phase = API_GAIT_DEFAULT_PHASE;
    int ok = 1;
    switch (g->kind) {
    case GD_GAIT_CIRCLE:
        ok = api_check_members(gj, path, circle_members, err) &&
             api_get_number(gj, "amplitude", path, 1, -INFINITY, INFINITY, &g->amplitude, err) &&
             api_get_vec(gj, "center", path, 0, 2, g->center, err) &&
             api_get_enum(gj, "direction", path, 0, directions, &dir, err) &&
             api_get_number(gj, "phase", path, 0, -INFINITY, INFINITY, &g->phase, err);
        break;
    case GD_GAIT_ELLIPSE:
        ok = api_check_members(gj, path, ellipse_members, err) &&
             api_get_vec(gj, "radii", path, 1, 2, g->radii, err) &&
             api_get_number(gj, "rotation", path, 0, -INFINITY, INFINITY, &g->rotation, err) &&
             api_get_vec(gj, "center", path, 0, 2, g->center, err) &&
             api_get_enum(gj, "direction", path, 0, directions, &dir, err) &&
             api_get_number(gj, "phase", path, 0, -INFINITY, INFINITY, &g->phase, err);
        break;
    case GD_GAIT_SQUARE:
        ok = api_check_members(gj, path, square_members, err) &&
             api_get_number(gj, "half_width", path, 1, -INFINITY, INFINITY, &g->half_width, err) &&
             api_get_vec(gj, "center", path, 0, 2, g->center, err) &&
             api_get_enum(gj, "direction", path, 0, directions, &dir, err);
        break;
    case GD_GAIT_FOURIER:
        ok = api_check_members(gj, path, fourier_members, err) &&
             parse_series(gj, "phi1", path, &g->fourier[0], err) &&
             parse_series(gj, "phi2", path, &g->fourier[1], err);
        break;
    case GD_GAIT_POLYLINE:
        ok = api_check_members(gj, path, polyline_members, err) &&
             api_get_enum(gj, "interpolation", path, 0, interpolations, &interp, err) &&
             parse_points(gj, path, g, err);
        break;
    }
    if (!ok) {
        gd_gait_free(g);
        return 0;
    }
    g->direction = (gd_direction_t)dir;
    g->interpolation = (gd_interp_t)interp;
    gd_error_t ce;
    gd_error_init(&ce);
    if (gd_gait_prepare(g, &ce) != GD_OK) {
        gd_gait_free(g);
        return api_error_from_core(err, &ce, path);
    }
    if (canonical && !(*canonical = api_gait_to_json(g))) {
        gd_gait_free(g);
        return api_error_set(err, API_PROBLEM_INTERNAL, path, "cannot encode the gait");
    }
    return 1;
}

int api_gait_parse(const json_t *body, const char *name, gd_gait_t *out, json_t **canonical,
                   api_error_t *err)
{
    char path[API_FIELD_LEN];
    api_path(path, sizeof path, "", name);
    const json_t *gj = json_is_object(body) ? json_object_get(body, name) : NULL;
    if (!gj || json_is_null(gj)) {
        memset(out, 0, sizeof *out);
        return api_error_set(err, API_PROBLEM_MISSING_FIELD, path, "\"%s\" is required", name);
    }
    return api_gait_parse_value(gj, path, out, canonical, err);
}

static int set_real(json_t *o, const char *key, double v)
{
    json_t *x = api_real(v);
    return x && json_object_set_new(o, key, x) == 0;
}

static int set_array(json_t *o, const char *key, const double *v, size_t n)
{
    json_t *x = api_real_array(v, n);
    return x && json_object_set_new(o, key, x) == 0;
}

static json_t *series_json(const gd_fourier_series_t *fs)
{
    /* trailing zero harmonics are dropped so [1] and [1, 0] encode alike */
    size_t nc = (size_t)fs->n, ns = (size_t)fs->n;
    while (nc > 0 && fs->cos_k[nc - 1] == 0)
        nc--;
    while (ns > 0 && fs->sin_k[ns - 1] == 0)
        ns--;
    json_t *o = json_object();
    if (!o || !set_real(o, "a0", fs->a0) || !set_array(o, "cos", fs->cos_k, nc) ||
        !set_array(o, "sin", fs->sin_k, ns)) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static json_t *gait_to_json(const gd_gait_t *g, json_t *points_at)
{
    json_t *o = json_object();
    if (!o)
        return NULL;
    int ok = json_object_set_new(o, "type", json_string(gait_types[g->kind])) == 0;
    const char *dir = g->direction == GD_DIR_CW ? "cw" : "ccw";
    switch (g->kind) {
    case GD_GAIT_CIRCLE:
        ok = ok && set_real(o, "amplitude", g->amplitude) && set_array(o, "center", g->center, 2) &&
             json_object_set_new(o, "direction", json_string(dir)) == 0 &&
             set_real(o, "phase", g->phase);
        break;
    case GD_GAIT_ELLIPSE:
        ok = ok && set_array(o, "radii", g->radii, 2) && set_real(o, "rotation", g->rotation) &&
             set_array(o, "center", g->center, 2) &&
             json_object_set_new(o, "direction", json_string(dir)) == 0 &&
             set_real(o, "phase", g->phase);
        break;
    case GD_GAIT_SQUARE:
        ok = ok && set_real(o, "half_width", g->half_width) && set_array(o, "center", g->center, 2) &&
             json_object_set_new(o, "direction", json_string(dir)) == 0;
        break;
    case GD_GAIT_FOURIER: {
        json_t *a = series_json(&g->fourier[0]);
        ok = ok && a && json_object_set_new(o, "phi1", a) == 0;
        json_t *b = ok ? series_json(&g->fourier[1]) : NULL;
        ok = ok && b && json_object_set_new(o, "phi2", b) == 0;
        break;
    }
    case GD_GAIT_POLYLINE: {
        if (points_at) {
            ok = ok && json_object_set(o, "points", points_at) == 0;
        } else {
            json_t *pts = json_array();
            ok = ok && pts && json_object_set_new(o, "points", pts) == 0;
            for (size_t i = 0; ok && i < g->npoints; i++)
                ok = json_array_append_new(pts, api_real_array(g->points[i], 2)) == 0;
        }
        ok = ok && json_object_set_new(o, "interpolation",
                                       json_string(interpolations[g->interpolation])) == 0;
        break;
    }
    }
    if (!ok) {
        json_decref(o);
        return NULL;
    }
    return o;
}

json_t *api_gait_to_json(const gd_gait_t *g)
{
    return gait_to_json(g, NULL);
}

json_t *api_gait_to_json_points_at(const gd_gait_t *g, json_t *points_at)
{
    return gait_to_json(g, points_at);
}
