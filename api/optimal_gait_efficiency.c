/* POST /v1/optimal-gait with "objective": "efficiency" | "pareto": the gait
 * that swims farthest per unit metric length, by the direct optimisation of
 * core/gait_direct.h and by the PMP shooting of core/pmp_efficiency.h, with
 * their agreement, the exact re-integration of the reported gait, the most
 * efficient circle and square and the displacement optimum's efficiency,
 * and a local optimality check; "pareto": the displacement-length front of
 * core/pareto.h.
 *
 * {"model", "objective", "method": "pmp" | "direct" | "both", "bound": null | b,
 *  "points": n, "count": n (pareto)} */
#include "optimal_gait_efficiency.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "costs.h"
#include "encode.h"
#include "gait.h"
#include "gait_direct.h"
#include "gait_json.h"
#include "json_text.h"
#include "optimal_gait.h"
#include "pareto.h"
#include "pmp.h"
#include "pmp_efficiency.h"
#include "validate.h"

/* Agreement the two methods must reach without a bound. */
#define AGREE_EFFICIENCY_REL 1e-6
#define AGREE_PHI1_0 1e-5
#define PARETO_COUNT_DEFAULT 8
#define PARETO_COUNT_MAX 64

const char *const api_og_efficiency_only_members[] = {"method", "count", NULL};
static const char *const members[] = {"model", "objective", "method", "bound", "points", "count",
                                      NULL};
/* members of the displacement objective that do not apply here */
static const char *const displacement_only[] = {"search", "tolerance", "compare_zero_level",
                                                "frame", "frame_options", NULL};
static const char *const methods[] = {"pmp", "direct", "both", NULL};
enum { METHOD_PMP = 0, METHOD_DIRECT, METHOD_BOTH };

typedef struct {
    int kind;               /* API_OG_KIND_EFFICIENCY (first, see the header) */
    int pareto;
    int method;
    gd_model_t model;
    json_t *model_json;
    double bound;
    int points;
    int count;
} eff_req_t;

void api_og_efficiency_free(void *p)
{
    eff_req_t *r = p;
    if (r)
        json_decref(r->model_json);
    free(r);
}

void *api_og_efficiency_parse(const json_t *body, const char *objective, json_t **canonical,
                              api_error_t *err)
{
    *canonical = NULL;
    for (size_t i = 0; displacement_only[i]; i++)
        if (json_object_get(body, displacement_only[i])) {
            char path[64];
            api_path(path, sizeof path, "", displacement_only[i]);
            api_error_set(err, API_PROBLEM_INVALID_FIELD, path,
                          "%s applies to the displacement objective only, not \"%s\"", path,
                          objective);
            return NULL;
        }
    json_t *c;
    eff_req_t *r = api_request_new(body, members, sizeof *r, &c, err);
    if (!r)
        return NULL;
    r->kind = API_OG_KIND_EFFICIENCY;
    r->pareto = strcmp(objective, "pareto") == 0;
    r->method = METHOD_BOTH;
    r->points = GD_PMP_DEFAULT_POINTS;
    r->count = PARETO_COUNT_DEFAULT;
    long points = r->points, count = r->count;
    if (!r->pareto && json_object_get(body, "count")) {
        api_error_set(err, API_PROBLEM_INVALID_FIELD, "/count",
                      "/count applies to the pareto objective only");
        goto fail;
    }
    if (!api_og_model_bound_parse(body, "the symmetric gaits need", &r->model, &r->model_json,
                                  &r->bound, err))
        goto fail;
    if (!api_get_enum(body, "method", "", 0, methods, &r->method, err) ||
        !api_get_int(body, "points", "", 0, GD_PMP_MIN_POINTS, GD_PMP_MAX_POINTS, &points, err) ||
        !api_get_int(body, "count", "", 0, 2, PARETO_COUNT_MAX, &count, err))
        goto fail;
    r->points = (int)points;
    r->count = (int)count;
    if (json_object_set(c, "model", r->model_json) != 0 ||
        json_object_set_new(c, "objective", json_string(objective)) != 0 ||
        json_object_set_new(c, "method", json_string(methods[r->method])) != 0 ||
        json_object_set_new(c, "bound", api_og_bound_json(r->bound)) != 0 ||
        json_object_set_new(c, "points", json_integer(r->points)) != 0 ||
        (r->pareto && json_object_set_new(c, "count", json_integer(r->count)) != 0)) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        goto fail;
    }
    *canonical = c;
    return r;
fail:
    json_decref(c);
    api_og_efficiency_free(r);
    return NULL;
}

/* ---- run ---- */

static const api_arg_member_t args[] = {{"links", "/model/links"}, {"type", "/model/type"},
                                        {"bound", "/bound"}, {"points", "/points"},
                                        {NULL, NULL}};

static int core_fail(api_error_t *err, const gd_error_t *ce)
{
    return api_error_from_core_at(err, ce, args, "/model");
}

/* The reported loop (direction with x > 0), its gait object and the exact
 * re-integration of that polyline (what /v1/displacement would answer). */
typedef struct {
    double (*points)[2];
    size_t n;
    gd_gait_t gait;
    gd_costs_t costs;
} loop_t;

static int make_loop(const gd_model_t *model, const gd_direct_result_t *d, int n,
                     const gd_budget_t *budget, loop_t *lp, api_error_t *err)
{
    memset(lp, 0, sizeof *lp);
    lp->n = (size_t)n;
    lp->points = malloc(lp->n * sizeof *lp->points);
    if (!lp->points)
        return api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
    gd_direct_points(&d->rep, d->coeffs, lp->n, d->sign < 0, lp->points);
    gd_error_t ce;
    gd_error_init(&ce);
    if (gd_gait_polyline(&lp->gait, (const double (*)[2])lp->points, lp->n, GD_INTERP_SPLINE,
                         &ce) != GD_OK ||
        gd_costs_of_gait(model, NULL, &lp->gait, NULL, NULL, 1.0, 0, NULL, budget, &lp->costs,
                         &ce) != GD_OK)
        return core_fail(err, &ce);
    return 1;
}

static void free_loop(loop_t *lp)
{
    free(lp->points);
    gd_gait_free(&lp->gait);
}

static json_t *history_json(const gd_direct_result_t *d)
{
    json_t *a = json_array();
    for (int i = 0; a && i < d->nhistory; i++)
        json_array_append_new(a, json_pack("{s:i, s:o}", "harmonics", d->history_harmonics[i],
                                           "objective", api_real_or_null(d->history[i])));
    return a;
}

static json_t *direct_json(const gd_direct_result_t *d)
{
    json_t *o = json_object();
    int ok = o && api_set(o, "efficiency", api_real_or_null(d->efficiency)) &&
             api_set(o, "x", api_real_or_null(d->sign * d->eval.x)) &&
             api_set(o, "length", api_real_or_null(d->eval.length)) &&
             api_set(o, "phi1_0", api_real_or_null(d->phi1_0)) &&
             api_set(o, "family", json_string(d->rep.family == GD_DIRECT_SYMMETRIC
                                                  ? "symmetric"
                                                  : "general")) &&
             api_set(o, "harmonics", json_integer(d->harmonics)) &&
             api_set(o, "harmonics_needed", json_integer(d->harmonics_needed)) &&
             api_set(o, "converged", json_boolean(d->harmonics_needed < d->harmonics)) &&
             api_set(o, "refinement", history_json(d)) &&
             api_set(o, "nodes", json_integer(d->rep.nodes)) &&
             api_set(o, "coefficients",
                     api_real_array(d->coeffs, (size_t)gd_direct_ncoeffs(&d->rep))) &&
             api_set(o, "evaluations", json_integer(d->evaluations)) &&
             api_set(o, "net_rotation", api_real_or_null(d->eval.theta)) &&
             api_set(o, "max_abs_phi", api_real_or_null(d->max_abs_phi)) &&
             api_set(o, "optimiser", json_string("NLopt SLSQP, exact adjoint gradient"));
    if (!ok) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static json_t *pmp_json(const gd_pmpe_result_t *p)
{
    const gd_pmpe_quarter_t *q = &p->quarter;
    return json_pack("{s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:{s:o, s:o, s:o, s:o}, s:o, s:o, "
                     "s:i, s:I}",
                     "efficiency", api_real_or_null(p->efficiency), "x", api_real_or_null(p->x),
                     "length", api_real_or_null(p->length), "phi1_0",
                     api_real_or_null(p->solution.a), "lambda1_0", api_real_or_null(p->solution.l),
                     "lambda3_0", api_real_or_null(p->solution.m), "quarter_end",
                     api_pair_or_null(q->z_f), "residuals", "hamiltonian_0",
                     api_real_or_null(q->residual[0]), "lambda3_tf",
                     api_real_or_null(q->residual[1]), "lambda1_minus_lambda2_tf",
                     api_real_or_null(q->residual[2]), "x_over_t_minus_rho",
                     api_real_or_null(q->residual[3]), "hamiltonian_tf",
                     api_real_or_null(q->hamiltonian_f), "max_residual",
                     api_real_or_null(p->max_residual), "newton_iterations", p->iterations,
                     "integrations", (json_int_t)p->integrations);
}

static json_t *check_json(const gd_direct_check_t *c)
{
    json_t *a = json_array();
    for (int i = 0; a && i < c->nperturb; i++) {
        const gd_direct_perturb_t *p = &c->p[i];
        json_array_append_new(
            a, json_pack("{s:s, s:i, s:o, s:o, s:o, s:o, s:b}", "kind",
                         p->symmetric ? "symmetric" : "asymmetric_zero_rotation", "mode", p->mode,
                         "basis", p->symmetric ? json_string("cos(2 m psi)")
                                               : json_string(p->sine ? "sin(k psi)" : "cos(k psi)"),
                         "eps", api_real_or_null(p->eps), "net_rotation", api_real_or_null(p->theta),
                         "d_efficiency", api_real_or_null(p->d_efficiency), "feasible",
                         p->feasible));
    }
    return json_pack("{s:b, s:b, s:i, s:o, s:o, s:o, s:s}", "checked", c->checked, "passed",
                     c->passed, "feasible",
                     c->nfeasible, "max_d_efficiency",
                     api_real_or_null(c->max_d_efficiency), "tolerance",
                     api_real_or_null(c->tolerance), "perturbations", a ? a : json_null(),
                     "method",
                     "radial bumps a_0 eps cos(2 m psi), m = 1..4, both signs, and asymmetric "
                     "a_0 eps cos/sin(k psi), k = 1, 3, corrected to zero net rotation, each "
                     "integrated exactly (spectral quadrature of the reconstruction); with an "
                     "active bound only those within it count");
}

/* The displacement optimum of today's PMP (no check, no best gaits) and
 * its metric length. */
static int displacement_optimum(const gd_model_t *model, const gd_budget_t *budget, json_t **out,
                                double *x_out, double *l_out, api_error_t *err)
{
    gd_pmp_req_t q;
    gd_pmp_req_default(&q);
    q.local_check = 0;
    q.best_gaits = 0;
    gd_pmp_result_t *res = malloc(sizeof *res);
    if (!res)
        return api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
    gd_error_t ce;
    gd_error_init(&ce);
    gd_status_t st = gd_pmp_solve(model, &q, budget, res, &ce);
    if (st != GD_OK) {
        free(res);
        return core_fail(err, &ce);
    }
    *out = json_null();
    *x_out = *l_out = NAN;
    if (res->nsolutions > 0) {
        const gd_pmp_solution_t *s = &res->solutions[0];
        gd_gait_t g;
        memset(&g, 0, sizeof g);
        gd_costs_t c;
        st = gd_gait_polyline(&g, (const double (*)[2])s->points, s->npoints, s->interpolation,
                              &ce);
        if (st == GD_OK)
            st = gd_costs_of_gait(model, NULL, &g, s->displacement, NULL, 1.0, 0, NULL, budget,
                                  &c, &ce);
        gd_gait_free(&g);
        if (st != GD_OK) {
            gd_pmp_result_free(res);
            free(res);
            return core_fail(err, &ce);
        }
        *x_out = fabs(s->displacement[0]);
        *l_out = c.metric_length;
        *out = json_pack("{s:o, s:o, s:o, s:o, s:s}", "phi1_0", api_real_or_null(s->phi1_0), "x",
                         api_real_or_null(*x_out), "length", api_real_or_null(c.metric_length),
                         "efficiency", api_real_or_null(c.efficiency), "method",
                         "PMP (objective displacement)");
    }
    gd_pmp_result_free(res);
    free(res);
    return 1;
}

typedef struct {
    gd_direct_result_t direct;
    int have_pmp;               /* unbounded PMP in pmp */
    gd_pmpe_result_t pmp;
    int have_bounded;           /* bounded PMP in bounded */
    gd_pmpe_bounded_t bounded;
    const char *pmp_note;
    char note[GD_ERROR_TEXT_LEN + 64];
} eff_solution_t;

#define BOUNDED_STEPS 4   /* continuation steps in the bound */
#define CORNER_SLACK 1e-6 /* relative: a corner extremal further below a feasible gait is no optimum */

/* The direct optimum (unbounded first: a bound it satisfies changes
 * nothing) and, when asked, the PMP: unbounded, or carried from the
 * unbounded extremal to the bound by continuation. */
static int solve_efficiency(const eff_req_t *r, const gd_budget_t *budget, eff_solution_t *s,
                            int *bound_active, api_error_t *err)
{
    memset(s, 0, sizeof *s);
    gd_error_t ce;
    gd_error_init(&ce);
    gd_direct_req_t dq;
    gd_direct_req_default(&dq);
    if (gd_direct_optimise(&r->model, &dq, budget, &s->direct, &ce) != GD_OK)
        return core_fail(err, &ce);
    *bound_active = r->bound > 0 && s->direct.max_abs_phi > r->bound;
    if (r->method != METHOD_DIRECT) {
        double phi[2], d[2];
        gd_direct_shape(&s->direct.rep, s->direct.coeffs, 0, phi, d);
        gd_pmpe_unknowns_t seed;
        if (gd_pmpe_seed(&r->model, phi[0], d, s->direct.eval.y_quarter, s->direct.efficiency,
                         s->direct.sign, &seed, &ce) != GD_OK ||
            gd_pmpe_solve(&r->model, &seed, s->direct.sign, budget, &s->pmp, &ce) != GD_OK)
            return core_fail(err, &ce);
        s->have_pmp = 1;
    }
    if (!*bound_active)
        return 1;
    double sign = s->direct.sign;
    dq.bound = r->bound;
    double radius = fmin(s->direct.coeffs[0], 0.9 * r->bound);
    dq.start = &radius;
    dq.nstart = 1;
    if (gd_direct_optimise(&r->model, &dq, budget, &s->direct, &ce) != GD_OK)
        return core_fail(err, &ce);
    if (!s->have_pmp)
        return 1;
    s->have_pmp = 0;
    /* the diagonal-start family by continuation in the bound (its start
     * moves inward as b falls); if it fails or its start reaches the bound,
     * the corner family seeded by the bounded direct optimum, served only
     * if no feasible Fourier gait beats it (else it is not the optimum) */
    gd_status_t st = gd_pmpe_solve_bounded(&r->model, &s->pmp, sign, r->bound, BOUNDED_STEPS,
                                           budget, &s->bounded, &ce);
    if ((st == GD_EINVAL || st == GD_ENOCONV || st == GD_ESINGULAR) &&
        fabs(s->pmp.solution.a) >= r->bound) {
        char first[GD_ERROR_TEXT_LEN];
        snprintf(first, sizeof first, "%s", ce.text);
        gd_error_init(&ce);
        st = gd_pmpe_solve_corner(&r->model, &s->pmp, sign, r->bound, s->direct.efficiency,
                                  s->direct.eval.y_quarter, budget, &s->bounded, &ce);
        if (st == GD_OK && !(s->bounded.efficiency >= s->direct.efficiency * (1 - CORNER_SLACK))) {
            snprintf(s->note, sizeof s->note,
                     "bounded efficiency PMP not available: %.200s; the corner-start extremal "
                     "(efficiency %.9g) is below the bounded direct optimum (%.9g), so it is "
                     "not the optimum",
                     first, s->bounded.efficiency, s->direct.efficiency);
            s->pmp_note = s->note;
            return 1;
        }
        if (st != GD_OK && st != GD_ECANCELLED && st != GD_ELIMIT) {
            char both[GD_ERROR_TEXT_LEN + 64];
            snprintf(both, sizeof both, "%.180s; corner family: %.180s", first, ce.text);
            snprintf(ce.text, sizeof ce.text, "%.383s", both);
        }
    }
    if (st == GD_OK) {
        s->have_bounded = 1;
    } else if (st == GD_EINVAL || st == GD_ENOCONV || st == GD_ESINGULAR) {
        snprintf(s->note, sizeof s->note, "bounded efficiency PMP not available: %s", ce.text);
        s->pmp_note = s->note;
    } else {
        return core_fail(err, &ce);
    }
    return 1;
}

static json_t *bounded_json(const gd_pmpe_bounded_t *p)
{
    return json_pack(
        "{s:s, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:i, s:o, s:o, s:{s:o, s:o, s:o, s:o}, s:o, "
        "s:o, s:{s:o, s:o, s:o, s:o, s:o}, s:o, s:i, s:i, s:I}",
        "start", "diagonal", "efficiency", api_real_or_null(p->efficiency), "x", api_real_or_null(p->x), "length",
        api_real_or_null(p->length), "phi1_0", api_real_or_null(p->solution.a), "lambda1_0",
        api_real_or_null(p->solution.l), "lambda3_0", api_real_or_null(p->solution.m),
        "costate_jump", api_real_or_null(p->jump), "joint", p->joint, "bound_value",
        api_real_or_null(p->side * fabs(p->entry[p->joint - 1])), "arc",
        json_pack("[o, o]", api_pair_or_null(p->entry), api_pair_or_null(p->exit)), "arc_times",
        "entry", api_real_or_null(p->t_entry), "exit", api_real_or_null(p->t_exit), "quarter",
        api_real_or_null(p->length / 4), "unbounded_max", api_real_or_null(p->touch),
        "max_residual", api_real_or_null(p->max_residual), "residual_entry",
        api_real_or_null(p->residual[4]), "residuals", "hamiltonian_0",
        api_real_or_null(p->residual[0]), "lambda3_tf", api_real_or_null(p->residual[1]),
        "lambda1_minus_lambda2_tf", api_real_or_null(p->residual[2]), "x_over_t_minus_rho",
        api_real_or_null(p->residual[3]), "phi_j_at_tangency_minus_b",
        api_real_or_null(p->residual[4]), "method",
        json_string("continuation in the bound from the unbounded extremal, Newton on "
                    "phi1(0), lambda1(0), lambda3(0), rho and the entry jump"),
        "continuation_steps", p->steps, "newton_iterations", p->iterations, "integrations",
        (json_int_t)p->integrations);
}

static json_t *corner_json(const gd_pmpe_bounded_t *p)
{
    return json_pack(
        "{s:s, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:o, s:i, s:o, s:o, s:{s:o, s:o}, s:o, s:o, "
        "s:o, s:{s:o, s:o, s:o, s:o}, s:s, s:i, s:I}",
        "start", "corner", "efficiency", api_real_or_null(p->efficiency), "x",
        api_real_or_null(p->x), "length", api_real_or_null(p->length), "phi1_0",
        api_real_or_null(p->solution.a), "lambda1_0", api_real_or_null(p->solution.l),
        "lambda2_0", api_real_or_null(p->lambda2_0), "lambda3_0",
        api_real_or_null(p->solution.m), "bound_multiplier_0", api_real_or_null(p->mu_0),
        "joint", p->joint, "bound_value", api_real_or_null(p->side * fabs(p->solution.a)),
        "arc", json_pack("[o, o]", api_pair_or_null(p->entry), api_pair_or_null(p->exit)),
        "arc_times", "entry", api_real_or_null(p->t_entry), "exit", api_real_or_null(p->t_exit),
        "quarter", api_real_or_null(p->length / 4), "unbounded_phi1_0",
        api_real_or_null(p->touch), "max_residual", api_real_or_null(p->max_residual),
        "residuals", "hamiltonian_0", api_real_or_null(p->residual[0]), "lambda3_tf",
        api_real_or_null(p->residual[1]), "lambda1_minus_lambda2_tf",
        api_real_or_null(p->residual[2]), "x_over_t_minus_rho", api_real_or_null(p->residual[3]),
        "method",
        "corner start at (b, b) on the bound arc, Newton on lambda1(0), lambda2(0), lambda3(0) "
        "and rho seeded by the bounded direct optimum",
        "newton_iterations", p->iterations, "integrations", (json_int_t)p->integrations);
}

/* The reported loop's point lists, written straight into the answer's text
 * (api/json_text.h): the "points" member and the gait's. */
typedef struct {
    api_text_splice_t sp[2];
    api_text_pairs_t pairs[2];
} eff_text_t;

static json_t *pairs_at(eff_text_t *tx, int k, const double (*p)[2], size_t n)
{
    json_t *at = json_object();
    tx->pairs[k] = (api_text_pairs_t){p, n};
    tx->sp[k] = (api_text_splice_t){at, api_text_write_pairs, &tx->pairs[k]};
    return at;
}

/* The answer without "version"; *lp (the caller frees it) and tx are what
 * its placeholders are written from. */
static json_t *run_efficiency(const eff_req_t *r, const api_ctx_t *ctx, loop_t *lpp,
                              eff_text_t *tx, api_error_t *err)
{
    const gd_budget_t *budget = ctx ? ctx->budget : NULL;
    eff_solution_t *s = malloc(sizeof *s);
    if (!s) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    int bound_active = 0;
    json_t *out = NULL, *disp = NULL, *gait_points = NULL;
    loop_t *lp = lpp;
    gd_error_t ce;
    gd_error_init(&ce);
    gd_budget_t span = gd_budget_span(budget, 0.0, 0.4);
    if (!solve_efficiency(r, &span, s, &bound_active, err))
        goto done;
    span = gd_budget_span(budget, 0.4, 0.5);
    if (!make_loop(&r->model, &s->direct, r->points, &span, lp, err))
        goto done;
    /* comparisons */
    gd_direct_req_t cq;
    gd_direct_req_default(&cq);
    cq.harmonics = 1;
    if (r->bound > 0)
        cq.bound = r->bound;
    gd_direct_result_t circle;
    double sq_h = NAN, sq_eff = NAN, dx = NAN, dl = NAN;
    gd_direct_check_t check;
    span = gd_budget_span(budget, 0.5, 0.6);
    if (gd_direct_optimise(&r->model, &cq, &span, &circle, &ce) != GD_OK ||
        gd_direct_best_square(&r->model, s->direct.sign, &span, &sq_h, &sq_eff, &ce) != GD_OK ||
        gd_direct_local_check(&r->model, &s->direct, bound_active ? r->bound : 0, &span, &check, &ce) != GD_OK) {
        core_fail(err, &ce);
        goto done;
    }
    span = gd_budget_span(budget, 0.6, 1.0);
    if (!displacement_optimum(&r->model, &span, &disp, &dx, &dl, err))
        goto done;
    const gd_direct_result_t *d = &s->direct;
    int have = s->have_pmp || s->have_bounded;
    double p_eff = s->have_bounded ? s->bounded.efficiency : s->pmp.efficiency;
    double p_a = s->have_bounded ? s->bounded.solution.a : s->pmp.solution.a;
    double p_x = s->have_bounded ? s->bounded.x : s->pmp.x;
    double p_len = s->have_bounded ? s->bounded.length : s->pmp.length;
    double eff = have ? p_eff : d->efficiency;
    double phi1_0 = have ? p_a : d->phi1_0;
    double x = have ? p_x : d->sign * d->eval.x;
    double len = have ? p_len : d->eval.length;
    out = json_object();
    int ok = out != NULL;
    ok = ok && api_set(out, "objective", json_string("efficiency")) &&
         api_set(out, "method", json_string(methods[r->method])) &&
         api_set(out, "model", json_incref(r->model_json)) &&
         api_set(out, "bound", api_og_bound_json(r->bound)) &&
         api_set(out, "bound_active", json_boolean(bound_active)) &&
         api_set(out, "displacement_frame", json_string("middle")) &&
         api_set(out, "efficiency", api_real_or_null(eff)) && api_set(out, "x", api_real_or_null(x)) &&
         api_set(out, "length", api_real_or_null(len)) &&
         api_set(out, "phi1_0", api_real_or_null(phi1_0)) &&
         api_set(out, "direction", json_string(d->sign > 0 ? "cw" : "ccw")) &&
         api_set(out, "points", pairs_at(tx, 0, (const double (*)[2])lp->points, lp->n)) &&
         (gait_points = pairs_at(tx, 1, (const double (*)[2])lp->gait.points,
                                 lp->gait.npoints)) != NULL &&
         api_set(out, "gait", api_gait_to_json_points_at(&lp->gait, gait_points)) &&
         api_set(out, "exact", json_pack("{s:o, s:o, s:o, s:s}", "x",
                                         api_real_or_null(lp->costs.net_x), "length",
                                         api_real_or_null(lp->costs.metric_length), "efficiency",
                                         api_real_or_null(lp->costs.efficiency), "method",
                                         "exact re-integration of the reported polyline gait "
                                         "(spline), as /v1/displacement computes it"));
    if (ok && (r->method != METHOD_PMP || !have))
        ok = api_set(out, "direct", direct_json(d));
    else if (ok)
        ok = api_set(out, "direct", json_null());
    if (ok && r->method == METHOD_PMP && have)
        ok = api_set(out, "seed", json_pack("{s:o, s:o, s:i, s:s}", "efficiency",
                                            api_real_or_null(d->efficiency), "phi1_0",
                                            api_real_or_null(d->phi1_0), "harmonics", d->harmonics,
                                            "method", "direct optimum"));
    if (ok)
        ok = api_set(out, "pmp", s->have_bounded ? (s->bounded.corner ? corner_json(&s->bounded)
                                                                      : bounded_json(&s->bounded))
                                 : s->have_pmp  ? pmp_json(&s->pmp)
                                                : json_null());
    if (ok && s->pmp_note)
        ok = api_set(out, "pmp_note", json_string(s->pmp_note));
    if (ok && r->method == METHOD_BOTH && have) {
        double de = fabs(p_eff - d->efficiency) / d->efficiency;
        double dp = fabs(p_a - d->phi1_0);
        ok = api_set(out, "agreement",
                     json_pack("{s:o, s:o, s:o, s:{s:f, s:f}, s:b, s:i, s:s}",
                               "efficiency_relative", api_real_or_null(de), "phi1_0",
                               api_real_or_null(dp), "x_relative",
                               api_real_or_null(fabs(p_x - d->sign * d->eval.x) /
                                                fabs(d->eval.x)),
                               "tolerance", "efficiency_relative", AGREE_EFFICIENCY_REL, "phi1_0",
                               AGREE_PHI1_0, "passed",
                               de <= AGREE_EFFICIENCY_REL && dp <= AGREE_PHI1_0, "harmonics",
                               d->harmonics, "note",
                               s->have_bounded
                                   ? "the bound cuts the optimum: Fourier gaits cannot run along "
                                     "phi_j = b and converge only algebraically, so the "
                                     "tolerance (met without a bound) is not expected here"
                                   : "unbounded: PMP certificate and direct optimum"));
    } else if (ok) {
        ok = api_set(out, "agreement", json_null());
    }
    ok = ok && api_set(out, "comparison",
                       json_pack("{s:{s:o, s:o}, s:{s:o, s:o}, s:o}", "best_circle", "amplitude",
                                 api_real_or_null(circle.coeffs[0]), "efficiency",
                                 api_real_or_null(circle.efficiency), "best_square",
                                 "half_width", api_real_or_null(sq_h), "efficiency",
                                 api_real_or_null(sq_eff), "displacement_optimum",
                                 json_incref(disp)));
    ok = ok && api_set(out, "local_optimality", check_json(&check));
    if (!ok) {
        json_decref(out);
        out = NULL;
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
    }
done:
    json_decref(disp);
    json_decref(gait_points);
    free(s);
    return out;
}

static json_t *run_pareto(const eff_req_t *r, const api_ctx_t *ctx, api_error_t *err);

char *api_og_efficiency_run_text(const void *req, const api_ctx_t *ctx, const char *version,
                                 size_t *len, api_error_t *err)
{
    const eff_req_t *r = req;
    loop_t lp;
    memset(&lp, 0, sizeof lp);
    eff_text_t tx;
    memset(&tx, 0, sizeof tx);
    json_t *out = r->pareto ? run_pareto(r, ctx, err) : run_efficiency(r, ctx, &lp, &tx, err);
    char *text = NULL;
    if (out && api_set(out, "version", json_string(version))) {
        api_text_t t;
        api_text_init(&t);
        /* pareto's answer has no placeholders: tx stays empty */
        size_t nsp = r->pareto ? 0 : 2;
        if (api_text_json_splice(&t, out, tx.sp, nsp))
            text = api_text_finish(&t, len);
        else
            api_text_free(&t);
    }
    if (out && !text)
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
    json_decref(out);
    free_loop(&lp);
    return text;
}

/* ---- pareto ---- */

static json_t *run_pareto(const eff_req_t *r, const api_ctx_t *ctx, api_error_t *err)
{
    const gd_budget_t *budget = ctx ? ctx->budget : NULL;
    gd_pareto_result_t *res = calloc(1, sizeof *res);
    if (!res) {
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "out of memory");
        return NULL;
    }
    gd_error_t ce;
    gd_error_init(&ce);
    json_t *out = NULL;
    gd_pareto_req_t q = {.count = r->count, .bound = r->bound, .pmp_checks = r->method != METHOD_DIRECT};
    if (gd_pareto_front(&r->model, &q, budget, res, &ce) != GD_OK) {
        core_fail(err, &ce);
        goto done;
    }
    json_t *pts = json_array();
    for (int i = 0; pts && i < res->count; i++) {
        const gd_pareto_point_t *p = &res->points[i];
        json_array_append_new(
            pts, json_pack("{s:o, s:o, s:o, s:o, s:o, s:i, s:o}", "max_length",
                           api_real_or_null(p->max_length), "x", api_real_or_null(p->x), "length",
                           api_real_or_null(p->length), "efficiency",
                           api_real_or_null(p->efficiency), "phi1_0", api_real_or_null(p->phi1_0),
                           "harmonics", p->harmonics, "coefficients",
                           api_real_array(p->coeffs, (size_t)p->ncoeffs)));
    }
    json_t *checks = json_array();
    for (int i = 0; checks && i < res->nchecks; i++) {
        const gd_pareto_check_t *c = &res->checks[i];
        json_array_append_new(
            checks, json_pack("{s:i, s:o, s:o, s:o, s:o, s:o}", "index", c->index, "multiplier",
                              api_real_or_null(c->multiplier), "x_pmp", api_real_or_null(c->x_pmp),
                              "length_pmp", api_real_or_null(c->length_pmp), "phi1_0_pmp",
                              api_real_or_null(c->phi1_0_pmp), "x_relative_difference",
                              api_real_or_null(c->x_rel_diff)));
    }
    out = json_object();
    int ok = out && pts && checks && api_set(out, "objective", json_string("pareto")) &&
             api_set(out, "method", json_string(methods[r->method])) &&
             api_set(out, "model", json_incref(r->model_json)) &&
             api_set(out, "bound", api_og_bound_json(r->bound)) &&
             api_set(out, "count", json_integer(r->count)) &&
             api_set(out, "front", pts) && api_set(out, "pmp_checks", checks) &&
             api_set(out, "monotone", json_boolean(res->monotone)) &&
             api_set(out, "ends",
                     json_pack("{s:{s:o, s:o}, s:{s:o, s:o, s:o}}", "efficiency_optimum",
                               "efficiency", api_real_or_null(res->efficiency_optimum),
                               "length", api_real_or_null(res->efficiency_length),
                               "displacement_optimum", "x", api_real_or_null(res->displacement_x),
                               "length", api_real_or_null(res->displacement_length), "method",
                               json_string("direct (objective x, symmetric family)")));
    pts = checks = NULL;
    if (!ok) {
        json_decref(out);
        out = NULL;
        api_error_set(err, API_PROBLEM_INTERNAL, NULL, "could not encode the answer");
    }
done:
    free(res);
    return out;
}
