/* POST /v1/optimal-gait: displacement-optimal symmetric gaits by the PMP
 * shooting of core/pmp.h (the paper's section "Optimal control using PMP"),
 * with their exact re-integration, the best circle and square of the same
 * direction, a local optimality check and, on request, the distance to the
 * nearest zero-level loop of H_x in `frame` (the paper's central comparison,
 * section "Explaining changes in optimal gaits using geometric analysis").
 *
 * {"model", "bound": null | b, "search": {"phi1_0": [lo, hi], "samples": n},
 *  "tolerance": {"rtol", "atol", "phi1_0", "displacement_rtol",
 *  "displacement_atol"}, "points": n, "compare_zero_level": false,
 *  "frame": "minimum_perturbation", "frame_options": {...}}
 * -> {"solutions": [...], "failures": [...], "scan": [...], "model", "frame",
 *     "displacement_frame": "middle", "bound", "search", "tolerance",
 *     "points", "compare_zero_level", "version"} */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "contour.h"
#include "frame.h"
#include "gait_json.h"
#include "height.h"
#include "json_text.h"
#include "optimal_gait_efficiency.h"
#include "pmp.h"
#include "optimal_gait.h"
#include "encode.h"
#include "validate.h"

#define OPTIMAL_GAIT_VERSION "optimal-gait-7"
#define ZERO_LEVEL_GRID 161   /* nodes per axis of the H_x grid for the comparison */
#define SOLVE_SHARE 0.9       /* of the progress when the zero-level comparison follows */
#define SEARCH_SHARE 0.9      /* of the solve's progress before the best circle and square */
/* a constant's value as text, for the method descriptions */
#define STRINGIFY_(x) #x
#define STRINGIFY(x) STRINGIFY_(x)

static const char *const members[] = {"model", "objective", "bound", "search", "tolerance",
                                      "points", "compare_zero_level", "frame", "frame_options",
                                      NULL};
/* "objective": displacement (this file, the default: its canonical request
 * and answer do not mention the member) | efficiency | pareto
 * (api/optimal_gait_efficiency.c) */
static const char *const objectives[] = {"displacement", "efficiency", "pareto", NULL};
static const char *const search_members[] = {"phi1_0", "samples", NULL};
static const char *const tolerance_members[] = {"rtol", "atol", "phi1_0", "displacement_rtol",
                                                "displacement_atol", NULL};

typedef struct {
    int kind;               /* API_OG_KIND_DISPLACEMENT (calloc'd: 0) */
    gd_model_t model;
    json_t *model_json;
    gd_pmp_req_t pmp;
    int compare;
    api_frame_req_t frame;
} og_req_t;

static void free_req(void *p)
{
    if (p && *(const int *)p == API_OG_KIND_EFFICIENCY) {
        api_og_efficiency_free(p);
        return;
    }
    og_req_t *r = p;
    if (r)
        json_decref(r->model_json);
    free(r);
}

int api_og_model_bound_parse(const json_t *body, const char *needs, gd_model_t *model,
                             json_t **model_json, double *bound, api_error_t *err)
{
    if (!api_model_parse(body, "model", model, model_json, err))
        return 0;
    double l0 = model->links[0], l2 = model->links[2];
    if (fabs(l0 - l2) > 1e-12 * (l0 + l2))
        return api_error_set(err, API_PROBLEM_INVALID_FIELD, "/model/links",
                             "%s equal outer links (links[0] = links[2]); got %g and %g",
                             needs, l0, l2);
    const json_t *b = json_object_get(body, "bound");
    return !b || json_is_null(b) ||
           api_get_number(body, "bound", "", 0, 1e-3, GD_PMP_MAX_ANGLE, bound, err);
}

json_t *api_og_bound_json(double bound)
{
    return bound > 0 ? json_real(bound) : json_null();
}

static int parse_tolerance(const json_t *body, gd_pmp_req_t *q, api_error_t *err)
{
    const json_t *o = json_object_get(body, "tolerance");
    if (o && !json_is_null(o)) {
        if (!api_check_members(o, "/tolerance", tolerance_members, err) ||
            !api_get_number(o, "rtol", "/tolerance", 0, GD_PMP_RTOL_FLOOR, GD_PMP_TOL_MAX,
                            &q->rtol, err) ||
            !api_get_number(o, "atol", "/tolerance", 0, GD_PMP_ATOL_FLOOR, GD_PMP_TOL_MAX,
                            &q->atol, err) ||
            !api_get_number(o, "phi1_0", "/tolerance", 0, GD_PMP_PHI_TOL_FLOOR, 1e-3,
                            &q->phi_tol, err) ||
            !api_get_number(o, "displacement_rtol", "/tolerance", 0, GD_DISP_RTOL_FLOOR,
                            GD_DISP_RTOL_MAX, &q->disp_tol.rtol, err) ||
            !api_get_number(o, "displacement_atol", "/tolerance", 0, GD_DISP_ATOL_FLOOR,
                            GD_DISP_ATOL_MAX, &q->disp_tol.atol, err))
            return 0;
    }
    gd_disp_tol_t eff;
    gd_disp_tol_effective(&q->disp_tol, &eff);
    q->disp_tol = eff;
    return 1;
}

static json_t *tolerance_json(const gd_pmp_req_t *q)
{
    return json_pack("{s:f, s:f, s:f, s:f, s:f, s:f, s:f, s:f}", "rtol", q->rtol, "atol", q->atol,
                     "phi1_0", q->phi_tol, "displacement_rtol", q->disp_tol.rtol,
                     "displacement_atol", q->disp_tol.atol, "scan_rtol",
                     fmax(q->rtol, GD_PMP_SCAN_RTOL), "tangent_ratio", GD_PMP_TANGENT_RATIO,
                     "max_angle", GD_PMP_MAX_ANGLE);
}

static void *parse(const json_t *body, json_t **canonical, api_error_t *err)
{
    *canonical = NULL;
    int objective = 0;
    if (json_is_object(body) && !api_get_enum(body, "objective", "", 0, objectives, &objective, err))
        return NULL;
    if (objective != 0)
        return api_og_efficiency_parse(body, objectives[objective], canonical, err);
    for (size_t i = 0; json_is_object(body) && api_og_efficiency_only_members[i]; i++)
        if (json_object_get(body, api_og_efficiency_only_members[i])) {
            char path[64];
            api_path(path, sizeof path, "", api_og_efficiency_only_members[i]);
            api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                          "%s applies to the efficiency and pareto objectives only, not "
                          "\"displacement\"", path);
            return NULL;
        }
    json_t *c;
    og_req_t *r = api_request_new(body, members, sizeof *r, &c, err);
    if (!r)
        return NULL;
    gd_pmp_req_default(&r->pmp);
    if (!api_og_model_bound_parse(body, "the symmetric quarter-gait construction needs", &r->model,
                                  &r->model_json, &r->pmp.bound, err))
        goto fail;
    if (r->pmp.bound > 0) {
        /* the default range stays inside the bound, even for the smallest
         * bounds allowed (a 0.01 margin alone would empty it below 0.01) */
        r->pmp.phi1_0[1] = fmin(r->pmp.phi1_0[1], r->pmp.bound - fmin(0.01, 0.1 * r->pmp.bound));
        if (!(r->pmp.phi1_0[1] > r->pmp.phi1_0[0]))
            r->pmp.phi1_0[0] = 0.5 * r->pmp.phi1_0[1];
    }
    const json_t *s = json_object_get(body, "search");
    if (s && !json_is_null(s)) {
        long samples = r->pmp.samples;
        if (!api_check_members(s, "/search", search_members, err) ||
            !api_get_vec(s, "phi1_0", "/search", 0, 2, r->pmp.phi1_0, err) ||
            !api_get_int(s, "samples", "/search", 0, GD_PMP_MIN_SAMPLES, GD_PMP_MAX_SAMPLES,
                         &samples, err))
            goto fail;
        r->pmp.samples = (int)samples;
    }
    if (!(r->pmp.phi1_0[0] > 0) || !(r->pmp.phi1_0[1] > r->pmp.phi1_0[0]) ||
        r->pmp.phi1_0[1] > GD_PMP_MAX_ANGLE) {
        api_error_set(err, API_PROBLEM_OUT_OF_RANGE, "/search/phi1_0",
                      "/search/phi1_0 must be [lo, hi] with 0 < lo < hi <= %g", GD_PMP_MAX_ANGLE);
        goto fail;
    }
    if (r->pmp.bound > 0 && r->pmp.phi1_0[1] > r->pmp.bound) {
        api_error_set(err, API_PROBLEM_OUT_OF_RANGE, "/search/phi1_0",
                      "/search/phi1_0 must lie within the bound: hi %g > bound %g",
                      r->pmp.phi1_0[1], r->pmp.bound);
        goto fail;
    }
    if (r->pmp.bound > 0 && r->pmp.phi1_0[1] == r->pmp.bound) {
        /* "Up to the bound": the start on the bound itself is the corner
         * family, searched whenever there is a bound; the scan of interior
         * starts ends the default's margin inside it (the canonical request,
         * hence the answer's echo and the cache key, shows that range). */
        r->pmp.phi1_0[1] = r->pmp.bound - fmin(0.01, 0.1 * r->pmp.bound);
        if (!(r->pmp.phi1_0[1] > r->pmp.phi1_0[0])) {
            api_error_set(err, API_PROBLEM_OUT_OF_RANGE, "/search/phi1_0",
                          "/search/phi1_0 = [%g, bound]: the scan of interior starts ends at "
                          "%g, so lo must be below that", r->pmp.phi1_0[0], r->pmp.phi1_0[1]);
            goto fail;
        }
    }
    long points = r->pmp.points;
    if (!parse_tolerance(body, &r->pmp, err) ||
        !api_get_int(body, "points", "", 0, GD_PMP_MIN_POINTS, GD_PMP_MAX_POINTS, &points, err) ||
        !api_get_bool(body, "compare_zero_level", "", 0, &r->compare, err) ||
        !api_frame_parse(body, &r->model, API_FRAME_MINIMUM_PERTURBATION, &r->frame, c, err))
        goto fail;
    r->pmp.points = (int)points;
    if (json_object_set(c, "model", r->model_json) != 0 ||
        json_object_set_new(c, "bound", api_og_bound_json(r->pmp.bound)) != 0 ||
        json_object_set_new(c, "search",
                            json_pack("{s:[f,f], s:i}", "phi1_0", r->pmp.phi1_0[0],
                                      r->pmp.phi1_0[1], "samples", r->pmp.samples)) != 0 ||
        json_object_set_new(c, "tolerance", tolerance_json(&r->pmp)) != 0 ||
        json_object_set_new(c, "points", json_integer(r->pmp.points)) != 0 ||
        json_object_set_new(c, "compare_zero_level", json_boolean(r->compare)) != 0) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto fail;
    }
    *canonical = c;
    return r;
fail:
    json_decref(c);
    free_req(r);
    return NULL;
}

/* ---- encode: null where a value does not exist (api/encode.h) ---- */

static const char *dir_name(gd_direction_t d)
{
    return d == GD_DIR_CW ? "cw" : "ccw";
}

static json_t *arcs_json(const gd_pmp_quarter_t *q, double bound)
{
    json_t *a = json_array();
    for (size_t i = 0; a && i < q->narcs; i++) {
        const gd_pmp_arc_t *arc = &q->arcs[i];
        json_t *o = json_pack("{s:s, s:o, s:o, s:o, s:o}", "kind",
                              arc->kind == GD_PMP_ARC_SINGULAR ? "singular" : "on_bound",
                              "t_entry", api_real_or_null(arc->t_entry), "t_exit", api_real_or_null(arc->t_exit), "entry",
                              api_pair_or_null(arc->entry), "exit", api_pair_or_null(arc->exit));
        int ok = o != NULL;
        if (ok && arc->kind == GD_PMP_ARC_ON_BOUND)
            ok = api_set(o, "joint", json_integer(arc->joint)) &&
                 api_set(o, "bound_value", api_real_or_null(arc->side * bound)) &&
                 api_set(o, "nu_min", api_real_or_null(arc->nu_min)) && api_set(o, "nu_max", api_real_or_null(arc->nu_max)) &&
                 api_set(o, "nu_nonnegative", json_boolean(arc->nu_min >= -1e-9));
        else if (ok)
            ok = api_set(o, "tangent_min", api_real_or_null(arc->tangent_min)) &&
                 api_set(o, "psi_max", api_real_or_null(arc->psi_max));
        if (!ok || json_array_append_new(a, o) != 0) {
            json_decref(o);
            json_decref(a);
            return NULL;
        }
    }
    return a;
}

static json_t *best_json(const gd_best_gait_t *b, int have, double x)
{
    if (!have)
        return json_null();
    json_t *o = json_pack("{s:o, s:s, s:o, s:b, s:o}", "amplitude", api_real_or_null(b->amplitude),
                          "direction", dir_name(b->direction), "displacement", api_pose_or_null(b->g),
                          "at_amplitude_limit", b->at_bound, "pmp_margin", api_real_or_null(x - b->g[0]));
    return o;
}

static json_t *checks_json(const gd_pmp_solution_t *s)
{
    const gd_pmp_quarter_t *q = &s->quarter;
    double nu_min = INFINITY;
    for (size_t i = 0; i < q->narcs; i++)
        if (q->arcs[i].kind == GD_PMP_ARC_ON_BOUND && q->arcs[i].nu_min < nu_min)
            nu_min = q->arcs[i].nu_min;
    json_t *o = json_object();
    int ok = o && api_set(o, "residual_lambda3_tf", api_real_or_null(q->residual)) &&
             api_set(o, "lambda3_0", api_real_or_null(q->lambda3_0)) &&
             api_set(o, "lambda1_plus_lambda2_at_start", api_real_or_null(q->lambda_sum_0)) &&
             api_set(o, "lambda1_minus_lambda2_at_end", api_real_or_null(q->lambda_diff_f)) &&
             api_set(o, "end_at_corner", json_boolean(q->corner_end)) &&
             api_set(o, "lambda3_minus_y_deviation", api_real_or_null(q->lambda3_y_dev)) &&
             api_set(o, "costate_consistency", api_real_or_null(q->costate_dev)) &&
             api_set(o, "end_crossing_angle", api_real_or_null(q->crossing_angle_f)) &&
             api_set(o, "nu_min", api_real_or_null(nu_min)) &&
             api_set(o, "displacement_agreement",
                 api_real_or_null(fabs(s->displacement[0] - s->displacement_quarter[0])));
    if (!ok) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static json_t *local_json(const gd_pmp_local_check_t *lc)
{
    json_t *p = json_array();
    for (int i = 0; p && lc->done && i < GD_PMP_NPERTURB; i++)
        if (json_array_append_new(p, json_pack("{s:i, s:o, s:o}", "mode", lc->p[i].mode, "eps",
                                               api_real_or_null(lc->p[i].eps), "dx", api_real_or_null(lc->p[i].dx))) != 0) {
            json_decref(p);
            return NULL;
        }
    if (!p)
        return NULL;
    static const char *const reps[] = {"auto", "polyline", "resampled_spline", "half_loop",
                                       "fourier", "arcs"};
    const char *rep = lc->representation >= GD_PMP_CHECK_AUTO &&
                              lc->representation <= GD_PMP_CHECK_ARCS
                          ? reps[lc->representation]
                          : "polyline";
    return json_pack("{s:b, s:b, s:o, s:o, s:o, s:s, s:I, s:i, s:o, s:s}", "checked", lc->done,
                     "passed", lc->done && lc->passed, "max_dx", api_real_or_null(lc->max_dx), "tolerance",
                     api_real_or_null(lc->tolerance), "perturbations", p, "representation", rep, "points",
                     (json_int_t)lc->npoints, "harmonics", lc->harmonics, "x_unperturbed",
                     api_real_or_null(lc->x_base), "method",
                     "symmetric radial bumps phi (1 + eps cos(2 mode (psi - pi/4))), clipped to "
                     "the bound, exact re-integration against the unperturbed loop in the same "
                     "representation (arcs: the extremal's own arcs bumped, the quarter "
                     "integrated and the loop's x = 4 x1 by the symmetry, gaits the bumps do not "
                     "clip; fourier: the series of the gait's vertices, smooth gaits; "
                     "resampled_spline: " STRINGIFY(GD_PMP_CHECK_POINTS) " vertices; half_loop: "
                     "linear gaits, the half closed by "
                     "the diagonal chord, which moves by exactly x/2); passed when no dx exceeds "
                     "tolerance");
}

/* ---- zero-level comparison ---- */

static double seg_dist(const double p[2], const double a[2], const double b[2])
{
    double dx = b[0] - a[0], dy = b[1] - a[1];
    double l2 = dx * dx + dy * dy;
    double t = l2 > 0 ? ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2 : 0;
    t = fmax(0, fmin(1, t));
    return hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
}

static double one_way(const double (*p)[2], size_t np, const double (*q)[2], size_t nq, int qclosed)
{
    double worst = 0;
    for (size_t i = 0; i < np; i++) {
        double best = INFINITY;
        size_t nseg = qclosed ? nq : nq - 1;
        for (size_t k = 0; k < nseg; k++) {
            double d = seg_dist(p[i], q[k], q[(k + 1) % nq]);
            if (d < best)
                best = d;
        }
        if (nq == 1)
            best = hypot(p[i][0] - q[0][0], p[i][1] - q[0][1]);
        if (best > worst)
            worst = best;
    }
    return worst;
}

static double hausdorff(const double (*p)[2], size_t np, const double (*q)[2], size_t nq,
                        int qclosed)
{
    return fmax(one_way(p, np, q, nq, qclosed), one_way(q, nq, p, np, 1));
}

/* The arguments of gd_pmp_solve and of the zero-level comparison, and the
 * members they come from. */
static const api_arg_member_t solve_args[] = {
    {"links", "/model/links"}, {"type", "/model/type"}, {"phi1_0", "/search/phi1_0"},
    {"samples", "/search/samples"}, {"points", "/points"}, {NULL, NULL}};
static const api_arg_member_t zero_level_args[] = {API_FRAME_ARGS, {NULL, NULL}};

/* ---- the best circle and square, kept in the blob store ----
 *
 * They depend on the model, the amplitude limit, the directions of the
 * solutions and the displacement tolerances only (core/pmp.h), so they are
 * computed once per such key and kept in the process-wide store, as the
 * minimum-perturbation field is (api/frame.c): a later request with the
 * same key pays only for the shooting.  A damaged or stale blob is
 * recomputed, not an error. */

static char *best_key(const og_req_t *r, const int need[2])
{
    json_t *m = api_model_to_json(&r->model);
    char *mj = m ? json_dumps(m, JSON_COMPACT | JSON_SORT_KEYS) : NULL;
    json_decref(m);
    if (!mj)
        return NULL;
    size_t len = strlen(mj) + 256;
    char *key = malloc(len);
    if (key)
        snprintf(key, len, "pmp-best/v%d|%s|limit %.17g|ccw %d cw %d|rtol %.17g atol %.17g|%ld",
                 GD_PMP_BEST_VERSION, mj, gd_pmp_best_limit(&r->pmp), need[GD_DIR_CCW],
                 need[GD_DIR_CW], r->pmp.disp_tol.rtol, r->pmp.disp_tol.atol,
                 r->pmp.disp_tol.max_steps);
    free(mj);
    return key;
}

static int attach_best_gaits(const og_req_t *r, const api_ctx_t *ctx, gd_pmp_result_t *res,
                             const gd_budget_t *budget, api_error_t *err)
{
    int need[2];
    gd_pmp_best_needed(res, need);
    char *key = best_key(r, need);
    gd_pmp_best_t best[2];
    gd_error_t ge;
    gd_error_init(&ge);
    int have = 0;
    void *blob = NULL;
    size_t len = 0;
    if (key && ctx && ctx->blob_get && ctx->blob_get(ctx->store, key, &blob, &len) == 1)
        have = gd_pmp_best_from_blob(blob, len, best, &ge) == GD_OK;
    free(blob);
    blob = NULL;
    gd_error_init(&ge);
    if (!have) {
        gd_status_t st = gd_pmp_best_compute(&r->model, &r->pmp, need, budget, best, &ge);
        if (st != GD_OK) {
            free(key);
            return api_error_from_core_at(err, &ge, solve_args, "/search");
        }
        if (key && ctx && ctx->blob_put && gd_pmp_best_to_blob(best, &blob, &len, &ge) == GD_OK)
            ctx->blob_put(ctx->store, key, blob, len);
        free(blob);
    }
    free(key);
    gd_pmp_best_attach(res, best);
    gd_budget_progress(budget, 1.0, "compare");
    return 1;
}

typedef struct {
    gd_zero_set_t z;
    int have;
    gd_axis_t axis[2];
} zl_t;

static int zero_level(const og_req_t *r, const api_frame_t *fr, const gd_pmp_result_t *res,
                      const gd_budget_t *budget, zl_t *zl, api_error_t *err)
{
    double hw = 0;
    if (r->frame.name == API_FRAME_MINIMUM_PERTURBATION) {
        for (int k = 0; k < 2; k++) {
            zl->axis[k].from = r->frame.region[k][0];
            zl->axis[k].to = r->frame.region[k][1];
        }
    } else {
        for (size_t i = 0; i < res->nsolutions; i++)
            for (size_t k = 0; k < res->solutions[i].npoints; k++)
                hw = fmax(hw, fmax(fabs(res->solutions[i].points[k][0]),
                                   fabs(res->solutions[i].points[k][1])));
        hw = fmax(1.2 * hw, 1.2 * r->pmp.phi1_0[1]);
        for (int k = 0; k < 2; k++) {
            zl->axis[k].from = -hw;
            zl->axis[k].to = hw;
        }
    }
    zl->axis[0].count = zl->axis[1].count = ZERO_LEVEL_GRID;
    gd_height_grid_t grid;
    gd_error_t ge;
    gd_error_init(&ge);
    gd_budget_t span = gd_budget_span(budget, 0.0, 0.5);
    gd_status_t st = gd_height_grid(&r->model, &fr->frame, zl->axis, 1u << GD_HX, &span, &grid,
                                    &ge);
    if (st != GD_OK)
        return api_error_from_core_at(err, &ge, zero_level_args, "/compare_zero_level");
    gd_height_fn_t hfn = {.model = &r->model, .frame = &fr->frame, .component = GD_HX};
    span = gd_budget_span(budget, 0.5, 1.0);
    gd_contour_opts_t o = {.fn = gd_height_point, .data = &hfn, .junction_tol = -1,
                           .budget = &span};
    st = gd_zero_level(grid.H[GD_HX], zl->axis, &o, &zl->z, &ge);
    gd_height_grid_free(&grid);
    if (st != GD_OK)
        return api_error_from_core_at(err, &ge, zero_level_args, "/compare_zero_level");
    zl->have = 1;
    return 1;
}

static json_t *solution_zero_level(const gd_pmp_solution_t *s, const zl_t *zl)
{
    double best = INFINITY;
    long best_i = -1;
    int best_closed = 0;
    /* closed loops first: the paper compares with a loop of the zero set */
    for (int pass = 0; pass < 2 && best_i < 0; pass++)
        for (size_t i = 0; i < zl->z.ncurves; i++) {
            const gd_curve_t *c = &zl->z.curves[i];
            if (c->npoints < 2 || c->closed != (pass == 0))
                continue;
            double d = hausdorff((const double (*)[2])s->points, s->npoints,
                                 (const double (*)[2])c->points, c->npoints, c->closed);
            if (d < best) {
                best = d;
                best_i = (long)i;
                best_closed = c->closed;
            }
        }
    if (best_i < 0)
        return json_pack("{s:n, s:n, s:n, s:s}", "hausdorff", "curve_index", "closed", "note",
                         "no zero-level curve of H_x in the region");
    const gd_curve_t *c = &zl->z.curves[best_i];
    return json_pack("{s:o, s:I, s:b, s:o}", "hausdorff", api_real_or_null(best), "curve_index",
                     (json_int_t)best_i, "closed", best_closed, "loop_integral",
                     c->has_integral ? api_real_or_null(c->integral) : json_null());
}

static json_t *nearest_junction(const double where[2], const zl_t *zl)
{
    if (!isfinite(where[0]) || !isfinite(where[1]) || zl->z.njunctions == 0)
        return json_null();
    size_t bi = 0;
    double bd = INFINITY;
    for (size_t i = 0; i < zl->z.njunctions; i++) {
        double d = hypot(zl->z.junctions[i].phi[0] - where[0], zl->z.junctions[i].phi[1] - where[1]);
        if (d < bd) {
            bd = d;
            bi = i;
        }
    }
    const gd_junction_t *j = &zl->z.junctions[bi];
    return json_pack("{s:o, s:o, s:o}", "phi", api_pair_or_null(j->phi), "value", api_real_or_null(j->value), "distance",
                     api_real_or_null(bd));
}

static json_t *zero_set_summary(const zl_t *zl, const api_frame_req_t *fr)
{
    json_t *j = json_array(), *c = json_array();
    for (size_t i = 0; j && i < zl->z.njunctions; i++)
        json_array_append_new(j, json_pack("{s:o, s:o}", "phi", api_pair_or_null(zl->z.junctions[i].phi),
                                           "value", api_real_or_null(zl->z.junctions[i].value)));
    for (size_t i = 0; c && i < zl->z.ncurves; i++)
        json_array_append_new(c, json_pack("{s:I, s:b, s:o}", "points",
                                           (json_int_t)zl->z.curves[i].npoints, "closed",
                                           zl->z.curves[i].closed, "integral",
                                           zl->z.curves[i].has_integral
                                               ? api_real_or_null(zl->z.curves[i].integral)
                                               : json_null()));
    return json_pack("{s:s, s:s, s:{s:[f,f], s:[f,f]}, s:i, s:o, s:o}", "component", "x", "frame",
                     api_frame_name(fr->name), "region", "phi1", zl->axis[0].from,
                     zl->axis[0].to, "phi2", zl->axis[1].from, zl->axis[1].to, "grid",
                     ZERO_LEVEL_GRID, "curves", c, "junctions", j);
}

/* ---- the answer's text ----
 *
 * The point lists (each solution's "points" and its gait's: a thousand
 * numbers each at the default 512 points) and the scan are written straight
 * into the answer's text (api/json_text.h); the rest is built as json_t
 * with a placeholder in each of their places. */

typedef struct {
    const gd_pmp_result_t *res;
    int ngoals;
} scan_text_t;

#define MAX_SPLICES (2 * GD_PMP_MAX_SOLUTIONS + 1)

typedef struct {
    api_text_splice_t sp[MAX_SPLICES];
    size_t nsp;
    api_text_pairs_t pairs[2 * GD_PMP_MAX_SOLUTIONS];
    size_t npairs;
    gd_gait_t gaits[GD_PMP_MAX_SOLUTIONS]; /* the solutions' polyline gaits */
    size_t ngaits;
    scan_text_t scan;
} og_text_t;

/* A new placeholder (a fresh object: unique by identity) that `write`
 * replaces in the text; NULL when out of memory or out of room. */
static json_t *placeholder(og_text_t *tx, int (*write)(api_text_t *, const void *),
                           const void *data)
{
    json_t *at = tx->nsp < MAX_SPLICES ? json_object() : NULL;
    if (at)
        tx->sp[tx->nsp++] = (api_text_splice_t){at, write, data};
    return at;
}

/* [[phi1, phi2], ...]; a non-finite vertex is a 500, not a 200 with null */
static json_t *pairs_at(og_text_t *tx, const double (*p)[2], size_t n)
{
    if (tx->npairs >= sizeof tx->pairs / sizeof tx->pairs[0])
        return NULL;
    api_text_pairs_t *pp = &tx->pairs[tx->npairs++];
    pp->p = p;
    pp->n = n;
    return placeholder(tx, api_text_write_pairs, pp);
}

/* The solution's gait object, as /v1/displacement takes it. */
static json_t *gait_json(const gd_pmp_solution_t *s, og_text_t *tx)
{
    if (tx->ngaits >= GD_PMP_MAX_SOLUTIONS)
        return NULL;
    gd_gait_t *g = &tx->gaits[tx->ngaits];
    gd_error_t e;
    gd_error_init(&e);
    memset(g, 0, sizeof *g);
    if (gd_gait_polyline(g, (const double (*)[2])s->points, s->npoints, s->interpolation, &e) !=
        GD_OK)
        return NULL;
    tx->ngaits++;
    json_t *at = pairs_at(tx, (const double (*)[2])g->points, g->npoints);
    json_t *j = at ? api_gait_to_json_points_at(g, at) : NULL;
    json_decref(at);
    return j;
}

/* [{"phi1_0", "lambda3_0", "residual", "outcome", "direction"}, ...]: every
 * start of the scan for each goal, a real null where it does not exist,
 * the direction null without a bound (one goal) */
static int write_scan(api_text_t *t, const void *data)
{
    const scan_text_t *sc = data;
    const gd_pmp_result_t *res = sc->res;
    api_text_append(t, "[", 1);
    for (int g = 0; g < sc->ngoals; g++)
        for (int i = 0; i < res->nscan; i++) {
            int k = g * res->nscan + i;
            const char *outcome = gd_pmp_outcome_name(res->scan_outcome[k]);
            if (g || i)
                api_text_append(t, ",", 1);
            api_text_puts(t, "{\"phi1_0\":");
            api_text_double(t, res->scan_phi[i]);
            api_text_puts(t, ",\"lambda3_0\":");
            api_text_double(t, res->scan_lambda3_0[i]);
            api_text_puts(t, ",\"residual\":");
            api_text_double(t, res->scan_residual[k]);
            api_text_puts(t, ",\"outcome\":");
            api_text_string(t, outcome, strlen(outcome));
            api_text_puts(t, ",\"direction\":");
            api_text_puts(t, sc->ngoals == 1 ? "null" : g == 0 ? "\"cw\"" : "\"ccw\"");
            api_text_append(t, "}", 1);
        }
    api_text_append(t, "]", 1);
    return 1;
}

/* The answer as text: the solve, then (when asked) the zero-level
 * comparison, then the encoding. */
static char *answer_text(const og_req_t *r, const api_ctx_t *ctx, size_t *len, api_error_t *err)
{
    /* the solve, then (when asked) the zero-level comparison */
    const gd_budget_t *budget = ctx ? ctx->budget : NULL;
    gd_budget_t solve_span = gd_budget_span(budget, 0.0, r->compare ? SOLVE_SHARE : 1.0);
    gd_budget_t compare_span = gd_budget_span(budget, SOLVE_SHARE, 1.0);
    /* about 83 KB: on the heap, not a worker thread's stack */
    gd_pmp_result_t *res = malloc(sizeof *res);
    if (!res) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    char *text = NULL;
    gd_error_t ce;
    gd_error_init(&ce);
    /* the shooting, then the best circle and square (kept, see above) */
    gd_pmp_req_t shoot = r->pmp;
    shoot.best_gaits = 0;
    gd_budget_t search_span = gd_budget_span(&solve_span, 0.0, SEARCH_SHARE);
    gd_budget_t best_span = gd_budget_span(&solve_span, SEARCH_SHARE, 1.0);
    gd_status_t st = gd_pmp_solve(&r->model, &shoot, &search_span, res, &ce);
    if (st != GD_OK) {
        free(res);
        api_error_from_core_at(err, &ce, solve_args, "/search");
        return NULL;
    }
    api_frame_t fr;
    memset(&fr, 0, sizeof fr);
    zl_t zl;
    memset(&zl, 0, sizeof zl);
    json_t *out = NULL;
    og_text_t *tx = calloc(1, sizeof *tx);
    if (!tx) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto done;
    }
    if (r->pmp.best_gaits && res->nsolutions > 0 &&
        !attach_best_gaits(r, ctx, res, &best_span, err))
        goto done;
    if (r->compare) {
        if (!api_frame_resolve(&r->frame, &r->model, ctx, &fr, err) ||
            !zero_level(r, &fr, res, &compare_span, &zl, err))
            goto done;
    }
    json_t *sols = json_array(), *fails = json_array();
    out = json_object();
    int ok = sols && fails && out;
    for (size_t i = 0; ok && i < res->nsolutions; i++) {
        const gd_pmp_solution_t *s = &res->solutions[i];
        const gd_pmp_best_t *b = s->best_index >= 0 ? &res->best[s->best_index] : NULL;
        json_t *o = json_object();
        ok = o && api_set(o, "phi1_0", api_real_or_null(s->phi1_0)) &&
             api_set(o, "start", json_string(s->quarter.corner_start ? "corner" : "diagonal")) &&
             api_set(o, "corner_lambda3_excess",
                 s->quarter.corner_start ? api_real_or_null(s->quarter.corner_excess) : json_null()) &&
             api_set(o, "direction", json_string(dir_name(s->direction))) &&
             api_set(o, "displacement", api_pose_or_null(s->displacement)) &&
             api_set(o, "displacement_quarter", api_pose_or_null(s->displacement_quarter)) &&
             api_set(o, "quarter", json_pack("{s:o, s:o, s:o, s:o, s:o}", "path_length",
                                         api_real_or_null(s->quarter.t_f), "end",
                                         api_pair_or_null(s->quarter.z_f), "x", api_real_or_null(s->quarter.z_f[6]),
                                         "y", api_real_or_null(s->quarter.z_f[7]), "theta",
                                         api_real_or_null(s->quarter.z_f[2]))) &&
             api_set(o, "arcs", arcs_json(&s->quarter, r->pmp.bound)) &&
             api_set(o, "points", pairs_at(tx, (const double (*)[2])s->points, s->npoints)) &&
             api_set(o, "gait", gait_json(s, tx)) && api_set(o, "path_length", api_real_or_null(s->path_length)) &&
             api_set(o, "best_circle", b ? best_json(&b->circle, b->have_circle, s->displacement[0])
                                     : json_null()) &&
             api_set(o, "best_square", b ? best_json(&b->square, b->have_square, s->displacement[0])
                                     : json_null()) &&
             api_set(o, "checks", checks_json(s)) && api_set(o, "local_optimality", local_json(&s->local));
        if (ok && r->compare)
            ok = api_set(o, "zero_level", solution_zero_level(s, &zl));
        ok = ok && json_array_append_new(sols, o) == 0;
        if (!ok)
            json_decref(o);
    }
    for (size_t i = 0; ok && i < res->nfailures; i++) {
        const gd_pmp_failure_t *f = &res->failures[i];
        json_t *o = json_pack("{s:s, s:o, s:o, s:o, s:o, s:s}", "kind",
                              gd_pmp_outcome_name(f->kind), "direction",
                              f->goal == 0 ? json_null()
                                           : json_string(f->goal > 0 ? "cw" : "ccw"),
                              "phi1_0", api_pair_or_null(f->phi1_0), "location", api_pair_or_null(f->where), "value",
                              api_real_or_null(f->value), "message", f->message);
        ok = o != NULL;
        if (ok)
            ok = api_set(o, "closest_approach",
                     isfinite(f->near[0]) ? json_pack("{s:o, s:o}", "phi", api_pair_or_null(f->near),
                                                      "tangent_ratio", api_real_or_null(f->near_ratio))
                                          : json_null());
        /* the paper's explanation: junctions of the zero-level curve sit where
         * the singular direction is undefined, so match the arcs' closest
         * approach to A = B = 0 (else where they stopped) */
        if (ok && r->compare)
            ok = api_set(o, "nearest_junction",
                     nearest_junction(isfinite(f->near[0]) ? f->near : f->where, &zl));
        ok = ok && json_array_append_new(fails, o) == 0;
        if (!ok)
            json_decref(o);
    }
    tx->scan.res = res;
    tx->scan.ngoals = r->pmp.bound > 0 ? 2 : 1;
    json_t *scan = ok ? placeholder(tx, write_scan, &tx->scan) : NULL;
    ok = ok && scan;
    if (ok) {
        ok = api_set(out, "solutions", sols) && api_set(out, "failures", fails) && api_set(out, "scan", scan);
        sols = fails = scan = NULL;
    }
    ok = ok && api_set(out, "model", json_incref(r->model_json)) &&
         api_set(out, "frame", json_string(api_frame_name(r->frame.name))) &&
         api_set(out, "displacement_frame", json_string("middle")) &&
         api_set(out, "bound", api_og_bound_json(r->pmp.bound)) &&
         api_set(out, "search", json_pack("{s:[f,f], s:i}", "phi1_0", r->pmp.phi1_0[0],
                                      r->pmp.phi1_0[1], "samples", r->pmp.samples)) &&
         api_set(out, "tolerance", tolerance_json(&r->pmp)) &&
         api_set(out, "points", json_integer(r->pmp.points)) &&
         api_set(out, "compare_zero_level", json_boolean(r->compare)) &&
         api_set(out, "quarters_integrated", json_integer(res->quarters)) &&
         api_set(out, "version", json_string(OPTIMAL_GAIT_VERSION));
    if (ok && r->compare)
        ok = api_set(out, "zero_level", zero_set_summary(&zl, &r->frame));
    if (ok) {
        api_text_t t;
        api_text_init(&t);
        /* the point lists are most of it: some 40 bytes a point */
        size_t npts = 0;
        for (size_t i = 0; i < res->nsolutions; i++)
            npts += 2 * res->solutions[i].npoints;
        api_text_reserve(&t, 40 * npts + 16384);
        if (api_text_json_splice(&t, out, tx->sp, tx->nsp))
            text = api_text_finish(&t, len);
        else
            api_text_free(&t);
        ok = text != NULL;
    }
    if (!ok) {
        json_decref(sols);
        json_decref(fails);
        json_decref(scan);
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
    }
done:
    json_decref(out);
    if (tx)
        for (size_t i = 0; i < tx->ngaits; i++)
            gd_gait_free(&tx->gaits[i]);
    free(tx);
    if (zl.have)
        gd_zero_set_free(&zl.z);
    api_frame_release(&fr);
    gd_pmp_result_free(res);
    free(res);
    return text;
}

static char *run_text(const void *req, const api_ctx_t *ctx, size_t *len, api_error_t *err)
{
    if (*(const int *)req == API_OG_KIND_EFFICIENCY)
        return api_og_efficiency_run_text(req, ctx, OPTIMAL_GAIT_VERSION, len, err);
    return answer_text(req, ctx, len, err);
}

/* One encoder: the text the server sends (run_text), read back. */
static json_t *run(const void *req, const api_ctx_t *ctx, api_error_t *err)
{
    size_t len = 0;
    char *text = run_text(req, ctx, &len, err);
    if (!text)
        return NULL;
    json_error_t je;
    json_t *out = json_loadb(text, len, 0, &je);
    free(text);
    if (!out)
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
    return out;
}

API_COMPUTE_ENDPOINT(optimal_gait, "/v1/optimal-gait", OPTIMAL_GAIT_VERSION, .run_text = run_text);

void api_optimal_gait_problem(const void *req, gd_model_t *model, json_t **model_json,
                              gd_pmp_req_t *pmp)
{
    const og_req_t *r = req;
    *model = r->model;
    *model_json = json_incref(r->model_json);
    *pmp = r->pmp;
}
