/* sweep: net displacement against gait amplitude for circle and square
 * families (the paper's Fig. 2), its extrema and sign reversals refined
 * beyond the grid, and the best member of a family for the PMP comparison.
 *
 * Why extrema are roots of dx/da rather than minima of x: near an extremum
 * x changes by only x'' da^2 / 2, so an error delta in x moves the located
 * minimum by sqrt(2 delta / |x''|); dx/da from the variational equation
 * (gd_displacement_exact_da) crosses zero transversally, so its root is
 * located to delta' / |x''|, and Brent finds it to GD_SWEEP_AMPLITUDE_XTOL. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal/roots.h"
#include "sweep.h"

#define MAX_BRENT_ITER 200
/* Brent's minimiser's amplitude tolerance where dx/da disagrees with the
 * grid (the fallback of the refinements below), rad */
#define FALLBACK_MIN_XTOL 1e-7
/* Part of a sweep's progress spent on the grid (the rest: refinement). */
#define SWEEP_SHARE 0.8

gd_status_t gd_family_gait(gd_family_t family, double amplitude, const double center[2],
                           double phase, gd_direction_t dir, gd_gait_t *gait, gd_error_t *err)
{
    if (family == GD_FAMILY_CIRCLE)
        return gd_gait_circle(gait, amplitude, center, phase, dir, err);
    if (family == GD_FAMILY_SQUARE)
        return gd_gait_square(gait, amplitude, center, dir, err);
    return gd_error_set(err, GD_EINVAL, "family", "must be circle or square");
}

typedef struct {
    const gd_model_t *model;
    const gd_frame_t *frame;
    gd_family_t family;
    gd_direction_t dir;
    double center[2];
    double phase;
    gd_disp_tol_t tol;
    gd_budget_t budget;      /* quiet: the sweep itself reports progress */
    double sign;
} family_ctx_t;

static gd_status_t member_x(const family_ctx_t *fc, double a, double g[3], double dg[3],
                            gd_error_t *err)
{
    gd_gait_t gait;
    gd_status_t st = gd_family_gait(fc->family, a, fc->center, fc->phase, fc->dir, &gait, err);
    if (st != GD_OK)
        return st;
    if (dg)
        st = gd_displacement_exact_da(fc->model, fc->frame, &gait, &fc->tol, &fc->budget, g, dg,
                                      NULL, err);
    else
        st = gd_displacement_exact(fc->model, fc->frame, &gait, &fc->tol, &fc->budget, g, NULL,
                                   NULL, 0, err);
    gd_gait_free(&gait);
    return st;
}

static gd_status_t fn_x(void *data, double a, double *fx, gd_error_t *err)
{
    const family_ctx_t *fc = data;
    double g[3];
    gd_status_t st = member_x(fc, a, g, NULL, err);
    *fx = fc->sign * g[0];
    return st;
}

static gd_status_t fn_dx(void *data, double a, double *fx, gd_error_t *err)
{
    const family_ctx_t *fc = data;
    double g[3], dg[3];
    gd_status_t st = member_x(fc, a, g, dg, err);
    *fx = fc->sign * dg[0];
    return st;
}

/* Refine the extremum of x bracketed by grid points lo < mid < hi (x(mid)
 * is the grid extremum; kind +1 max, -1 min) to an amplitude. */
static gd_status_t refine_extremum(family_ctx_t *fc, int kind, double lo, double mid, double hi,
                                   double *a_out, double *x_out, gd_error_t *err)
{
    double dmid, dside;
    fc->sign = kind;            /* a maximum of kind * x: dx/da goes from + to - */
    gd_status_t st;
    if ((st = fn_dx(fc, mid, &dmid, err)) != GD_OK)
        return st;
    double a = mid;
    if (dmid != 0) {
        /* the sign change lies left of mid when kind * dx/da < 0 there */
        int left = dmid < 0;
        double side = left ? lo : hi;
        if ((st = fn_dx(fc, side, &dside, err)) != GD_OK)
            return st;
        double l = left ? lo : mid, r = left ? mid : hi;
        double fl = left ? dside : dmid, fr = left ? dmid : dside;
        if (fl > 0 && fr < 0) {
            st = gd_root_brent(fn_dx, fc, l, r, fl, fr, GD_SWEEP_AMPLITUDE_XTOL, MAX_BRENT_ITER,
                               &fc->budget, &a, NULL, err);
        } else {
            /* the derivative disagrees with the grid (two extrema between
             * neighbours): fall back to minimising -kind x on the bracket */
            double fmin;
            fc->sign = -kind;
            st = gd_minimize_brent(fn_x, fc, lo, hi, FALLBACK_MIN_XTOL, MAX_BRENT_ITER,
                                   &fc->budget, &a, &fmin, err);
        }
        if (st != GD_OK)
            return st;
    }
    double g[3];
    if ((st = member_x(fc, a, g, NULL, err)) != GD_OK)
        return st;
    *a_out = a;
    *x_out = g[0];
    return GD_OK;
}

void gd_sweep_result_free(gd_sweep_result_t *res)
{
    if (!res)
        return;
    free(res->amplitude);
    for (int k = 0; k < 3; k++) {
        free(res->exact[k]);
        free(res->bvi[k]);
        free(res->cbvi[k]);
    }
    free(res->extrema);
    free(res->zeros);
    memset(res, 0, sizeof *res);
}

static int alloc3(double *v[3], size_t n)
{
    for (int k = 0; k < 3; k++)
        if (!(v[k] = calloc(n, sizeof *v[k])))
            return -1;
    return 0;
}

gd_status_t gd_sweep_run(const gd_model_t *model, const gd_frame_t *frame,
                         const gd_sweep_req_t *req, const gd_budget_t *budget,
                         gd_sweep_result_t *res, gd_error_t *err)
{
    memset(res, 0, sizeof *res);
    if (req->family != GD_FAMILY_CIRCLE && req->family != GD_FAMILY_SQUARE)
        return gd_error_set(err, GD_EINVAL, "family", "must be circle or square");
    if (req->count < 1 || req->count > GD_SWEEP_MAX_COUNT)
        return gd_error_set(err, GD_EINVAL, "count", "must be 1..%d", GD_SWEEP_MAX_COUNT);
    if (!isfinite(req->from) || !(req->from > 0) || req->from > GD_GAIT_MAX_ABS_PHI)
        return gd_error_set(err, GD_EINVAL, "from", "must be in (0, %g]", GD_GAIT_MAX_ABS_PHI);
    if (!isfinite(req->to) || !(req->to > 0) || req->to > GD_GAIT_MAX_ABS_PHI)
        return gd_error_set(err, GD_EINVAL, "to", "must be in (0, %g]", GD_GAIT_MAX_ABS_PHI);
    if (req->count > 1 && req->from == req->to)
        return gd_error_set(err, GD_EINVAL, "to", "must differ from \"from\" when count > 1");
    size_t n = req->count;
    unsigned methods = req->methods | GD_METHOD_EXACT;
    res->count = n;
    res->amplitude = calloc(n, sizeof *res->amplitude);
    res->extrema = calloc(n, sizeof *res->extrema);
    res->zeros = calloc(n, sizeof *res->zeros);
    if (!res->amplitude || !res->extrema || !res->zeros || alloc3(res->exact, n) ||
        ((methods & GD_METHOD_BVI) && alloc3(res->bvi, n)) ||
        ((methods & GD_METHOD_CBVI) && alloc3(res->cbvi, n))) {
        gd_sweep_result_free(res);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for %zu amplitudes", n);
    }
    family_ctx_t fc = {model, frame, req->family, req->direction, {req->center[0], req->center[1]},
                       req->phase, req->tol, gd_budget_quiet(budget), 1.0};
    gd_status_t st = GD_OK;
    for (size_t i = 0; i < n && st == GD_OK; i++) {
        double a = n == 1 ? req->from : req->from + (req->to - req->from) * (double)i / (double)(n - 1);
        if (n > 1 && i == n - 1)
            a = req->to;            /* exactly, not by accumulated rounding */
        res->amplitude[i] = a;
        gd_budget_progress(budget, SWEEP_SHARE * (double)i / (double)n, "sweep");
        gd_gait_t gait;
        if ((st = gd_family_gait(req->family, a, req->center, req->phase, req->direction, &gait, err)) != GD_OK)
            break;
        double g[3];
        st = gd_displacement_exact(model, frame, &gait, &fc.tol, &fc.budget, g, NULL, NULL, 0,
                                   err);
        for (int k = 0; k < 3 && st == GD_OK; k++)
            res->exact[k][i] = g[k];
        if (st == GD_OK && (methods & GD_METHOD_BVI)) {
            st = gd_displacement_bvi(model, frame, &gait, &fc.tol, &fc.budget, g, err);
            for (int k = 0; k < 3 && st == GD_OK; k++)
                res->bvi[k][i] = g[k];
        }
        if (st == GD_OK && (methods & GD_METHOD_CBVI)) {
            st = gd_displacement_cbvi(model, frame, &gait, &fc.tol, &fc.budget, NULL, g, err);
            for (int k = 0; k < 3 && st == GD_OK; k++)
                res->cbvi[k][i] = g[k];
        }
        gd_gait_free(&gait);
    }
    /* a decreasing amplitude grid is refined in increasing order */
    const double *A = res->amplitude, *X = res->exact[0];
    for (size_t i = 1; st == GD_OK && i + 1 < n; i++) {
        gd_budget_progress(budget, SWEEP_SHARE + (1 - SWEEP_SHARE) * 0.5 * (double)i / (double)n,
                           "refine");
        int kind = 0;
        if (X[i] > X[i - 1] && X[i] >= X[i + 1])
            kind = 1;
        else if (X[i] < X[i - 1] && X[i] <= X[i + 1])
            kind = -1;
        if (!kind || (i >= 2 && X[i] == X[i - 1]))
            continue;
        double lo = fmin(A[i - 1], A[i + 1]), hi = fmax(A[i - 1], A[i + 1]);
        gd_extremum_t *e = &res->extrema[res->nextrema];
        if ((st = refine_extremum(&fc, kind, lo, A[i], hi, &e->amplitude, &e->x, err)) != GD_OK)
            break;
        e->kind = kind;
        res->nextrema++;
    }
    for (size_t i = 0; st == GD_OK && i + 1 < n; i++) {
        gd_budget_progress(budget,
                           SWEEP_SHARE + (1 - SWEEP_SHARE) * (0.5 + 0.5 * (double)i / (double)n),
                           "refine");
        double r;
        if (X[i] == 0 && i > 0) {
            if ((X[i - 1] > 0) != (X[i + 1] > 0))
                res->zeros[res->nzeros++] = A[i];
            continue;
        }
        if (!((X[i] > 0 && X[i + 1] < 0) || (X[i] < 0 && X[i + 1] > 0)))
            continue;
        fc.sign = 1.0;
        st = gd_root_brent(fn_x, &fc, A[i], A[i + 1], X[i], X[i + 1], GD_SWEEP_AMPLITUDE_XTOL,
                           MAX_BRENT_ITER, &fc.budget, &r, NULL, err);
        if (st == GD_OK)
            res->zeros[res->nzeros++] = r;
    }
    if (st == GD_OK && n > 1 && A[0] > A[n - 1]) {
        /* keep extrema and zeros in increasing amplitude */
        for (size_t i = 0; i < res->nextrema / 2; i++) {
            gd_extremum_t t = res->extrema[i];
            res->extrema[i] = res->extrema[res->nextrema - 1 - i];
            res->extrema[res->nextrema - 1 - i] = t;
        }
        for (size_t i = 0; i < res->nzeros / 2; i++) {
            double t = res->zeros[i];
            res->zeros[i] = res->zeros[res->nzeros - 1 - i];
            res->zeros[res->nzeros - 1 - i] = t;
        }
    }
    if (st != GD_OK)
        gd_sweep_result_free(res);
    else
        gd_budget_progress(budget, 1.0, "refine");
    return st;
}

/* The maximum of sign * x bracketed by lo < hi (a grid maximum between). */
static gd_status_t refine_max(family_ctx_t *fc, double lo, double hi, double *a, gd_error_t *err)
{
    double flo, fhi;
    gd_status_t st = fn_dx(fc, lo, &flo, err);
    if (st == GD_OK)
        st = fn_dx(fc, hi, &fhi, err);
    if (st != GD_OK)
        return st;
    if (flo > 0 && fhi < 0)
        return gd_root_brent(fn_dx, fc, lo, hi, flo, fhi, GD_SWEEP_AMPLITUDE_XTOL, MAX_BRENT_ITER,
                             &fc->budget, a, NULL, err);
    /* the derivative disagrees with the grid (two extrema between grid
     * points): maximise sign * x itself on the bracket */
    double fmin, sign = fc->sign;
    fc->sign = -sign;
    st = gd_minimize_brent(fn_x, fc, lo, hi, FALLBACK_MIN_XTOL, MAX_BRENT_ITER, &fc->budget, a,
                           &fmin, err);
    fc->sign = sign;
    return st;
}

/* Scan values only pick brackets; x(a) has extrema ~1 rad apart, so a
 * loose tolerance cannot swap neighbouring grid values. */
#define BEST_SCAN_RTOL 1e-7

gd_status_t gd_sweep_best_each(const gd_model_t *model, const gd_frame_t *frame,
                               gd_family_t family, const double center[2], double amp_max,
                               double sign, int grid, const int need[2], const gd_disp_tol_t *tol,
                               const gd_budget_t *budget, gd_best_gait_t best[2], int have[2],
                               gd_error_t *err)
{
    for (int d = 0; d < 2; d++) {
        memset(&best[d], 0, sizeof best[d]);
        best[d].direction = (gd_direction_t)d;
        have[d] = 0;
    }
    if (grid == 0)
        grid = 64;
    if (grid < 8 || grid > GD_SWEEP_MAX_COUNT)
        return gd_error_set(err, GD_EINVAL, "grid", "must be 8..%d", GD_SWEEP_MAX_COUNT);
    if (!isfinite(amp_max) || !(amp_max > 0) || amp_max > GD_GAIT_MAX_ABS_PHI)
        return gd_error_set(err, GD_EINVAL, "amp_max", "must be in (0, %g]", GD_GAIT_MAX_ABS_PHI);
    if (sign != 1.0 && sign != -1.0)
        return gd_error_set(err, GD_EINVAL, "sign", "must be +1 or -1");
    gd_disp_tol_t t;
    gd_disp_tol_effective(tol, &t);
    double *amp = malloc(3 * (size_t)grid * sizeof *amp);
    if (!amp)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    double *v = amp + grid;     /* [direction][grid]: sign * x of each direction */
    family_ctx_t fc = {model, frame, family, GD_DIR_CCW, {center[0], center[1]},
                       M_PI / 4, t, gd_budget_quiet(budget), sign};
    fc.tol.rtol = fmax(t.rtol, BEST_SCAN_RTOL);
    fc.tol.atol = fmax(t.atol, BEST_SCAN_RTOL * 1e-2);
    gd_status_t st = GD_OK;
    /* The clockwise member is the same curve backwards, so its displacement
     * is the inverse, x_cw = -(x cos th + y sin th) of the ccw (x, y, th)
     * (tests/test_displacement.c, reversal): one scan serves both
     * directions; the refinement and the answer integrate each direction. */
    for (int k = 0; k < grid && st == GD_OK; k++) {
        double g[3];
        amp[k] = k == grid - 1 ? amp_max : amp_max * (k + 1) / grid;
        gd_budget_progress(budget, SWEEP_SHARE * k / grid, "sweep");
        if ((st = member_x(&fc, amp[k], g, NULL, err)) != GD_OK)
            break;
        v[k] = sign * g[0];
        v[grid + k] = -sign * (g[0] * cos(g[2]) + g[1] * sin(g[2]));
    }
    fc.tol = t;
    for (int d = 0; d < 2 && st == GD_OK; d++) {
        if (need && !need[d])
            continue;
        const double *vd = v + (size_t)d * grid;
        fc.dir = (gd_direction_t)d;
        double best_x = -INFINITY, best_a = NAN, best_g[3] = {NAN, NAN, NAN};
        int at_bound = 0;
        for (int k = 0; k < grid && st == GD_OK; k++) {
            gd_budget_progress(budget, SWEEP_SHARE + (1 - SWEEP_SHARE) * (d + (double)k / grid) / 2,
                               "refine");
            double here = vd[k], left = k > 0 ? vd[k - 1] : -INFINITY,
                   right = k + 1 < grid ? vd[k + 1] : -INFINITY;
            if (!(here > left && here >= right))
                continue;
            if (k == 0 && !(here > 0))
                continue; /* sign * x falls from 0 at a = 0: no maximum there to refine */
            double a = amp[k], g[3], dg[3];
            int end = k + 1 == grid;
            if (end) {
                /* still falling at amp_max: the maximum is just inside */
                st = member_x(&fc, a, g, dg, err);
                end = st == GD_OK && sign * dg[0] >= 0;
                if (st == GD_OK && !end)
                    st = refine_max(&fc, amp[k - 1], amp[k], &a, err);
            } else {
                st = refine_max(&fc, k > 0 ? amp[k - 1] : 0.5 * amp[0], amp[k + 1], &a, err);
            }
            if (st == GD_OK && !end)
                st = member_x(&fc, a, g, NULL, err);
            if (st == GD_OK && sign * g[0] > best_x) {
                best_x = sign * g[0];
                best_a = a;
                memcpy(best_g, g, sizeof best_g);
                at_bound = end;
            }
        }
        if (st != GD_OK || !(best_x > 0))
            continue;
        memcpy(best[d].g, best_g, sizeof best_g);
        best[d].amplitude = best_a;
        best[d].at_bound = at_bound;
        have[d] = 1;
    }
    free(amp);
    if (st != GD_OK)
        have[0] = have[1] = 0;
    else
        gd_budget_progress(budget, 1.0, "refine");
    return st;
}

gd_status_t gd_sweep_best(const gd_model_t *model, const gd_frame_t *frame, gd_family_t family,
                          const double center[2], double amp_max, double sign, int grid,
                          const gd_disp_tol_t *tol, const gd_budget_t *budget,
                          gd_best_gait_t *out, gd_error_t *err)
{
    gd_best_gait_t each[2];
    int have[2];
    gd_status_t st = gd_sweep_best_each(model, frame, family, center, amp_max, sign, grid, NULL,
                                        tol, budget, each, have, err);
    if (st != GD_OK)
        return st;
    if (!have[0] && !have[1])
        return gd_error_set(err, GD_ENOCONV, NULL,
                            "no member of the family moves toward %s x", sign > 0 ? "+" : "-");
    int d = !have[GD_DIR_CCW] ||
            (have[GD_DIR_CW] && sign * each[GD_DIR_CW].g[0] > sign * each[GD_DIR_CCW].g[0]);
    *out = each[d];
    return GD_OK;
}
