/* costs: metric length, coordinate length, efficiency and the least energy
 * or action per cycle of a gait (definitions and the Cauchy-Schwarz argument
 * in costs.h; the metric G is the Schur complement of core/metric.h).
 *
 * One adaptive Gauss-Kronrod integration gives both lengths: its pieces are
 * the gait's smooth segments cut at the time-law parameters s_i, so the
 * cumulative metric length l(s_i) is a running sum of piece integrals.  The
 * metric integrand is divided by a scale sigma (sqrt of G's largest
 * eigenvalue at the start point) so that both components are angles and the
 * quadrature's error test, relative to the larger component, holds each to
 * about rtol whatever the unit of G. */
#include "costs.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal/quadrature.h"

static void gait_curve_eval(const void *data, size_t seg, double s, double phi[2],
                            double dphi[2])
{
    double d[3][2];
    gd_gait_eval(data, seg, s, 1, d);
    phi[0] = d[0][0];
    phi[1] = d[0][1];
    dphi[0] = d[1][0];
    dphi[1] = d[1][1];
}

gd_curve_t gd_curve_of_gait(const gd_gait_t *gait)
{
    gd_curve_t c = {gait->nseg, gait->knots, gait_curve_eval, gait};
    return c;
}

gd_status_t gd_metric_of_model(const void *model, const double phi[2], double G[2][2],
                               gd_error_t *err)
{
    gd_metric_t m;
    gd_status_t st = gd_metric_eval(model, NULL, phi, 0, &m, err);
    if (st == GD_OK)
        memcpy(G, m.G[0], sizeof m.G[0]);
    return st;
}

double gd_costs_least(gd_metric_meaning_t meaning, double metric_length, double period)
{
    double c = meaning == GD_METRIC_TWICE_KINETIC_ENERGY ? 0.5 : 1.0;
    return c * metric_length * metric_length / period;
}

typedef struct {
    const gd_curve_t *curve;
    gd_metric_fn metric;
    const void *mdata;
    const size_t *seg;          /* curve segment of each piece */
    double inv_sigma;
} length_data_t;

static gd_status_t length_integrand(void *data, size_t piece, double s, double out[3],
                                    gd_error_t *err)
{
    const length_data_t *q = data;
    double phi[2], d[2], g[2][2];
    q->curve->eval(q->curve->data, q->seg[piece], s, phi, d);
    gd_status_t st = q->metric(q->mdata, phi, g, err);
    if (st != GD_OK)
        return st;
    double quad = g[0][0] * d[0] * d[0] + (g[0][1] + g[1][0]) * d[0] * d[1] + g[1][1] * d[1] * d[1];
    double size = (fabs(g[0][0]) + fabs(g[1][1])) * (d[0] * d[0] + d[1] * d[1]);
    if (quad < -1e-12 * size)
        return gd_error_set(err, GD_ESINGULAR, NULL,
                            "the metric at phi = (%g, %g) is not positive definite", phi[0],
                            phi[1]);
    out[0] = sqrt(fmax(quad, 0.0)) * q->inv_sigma;
    out[1] = hypot(d[0], d[1]);
    out[2] = 0;
    if (!isfinite(out[0]) || !isfinite(out[1]))
        return gd_error_set(err, GD_EINVAL, NULL, "metric or gait velocity is not finite at "
                            "phi = (%g, %g)", phi[0], phi[1]);
    return GD_OK;
}

static double knot(const gd_curve_t *c, size_t k)
{
    if (k == c->nseg)
        return 1.0;
    return c->knots ? c->knots[k] : (double)k / (double)c->nseg;
}

/* sqrt of the larger eigenvalue of G at the curve's start. */
static gd_status_t metric_scale(const gd_curve_t *curve, gd_metric_fn metric, const void *mdata,
                                double *sigma, gd_error_t *err)
{
    double phi[2], d[2], g[2][2];
    curve->eval(curve->data, 0, 0.0, phi, d);
    gd_status_t st = metric(mdata, phi, g, err);
    if (st != GD_OK)
        return st;
    double mean = 0.5 * (g[0][0] + g[1][1]), rad = hypot(0.5 * (g[0][0] - g[1][1]), g[0][1]);
    *sigma = sqrt(mean + rad);
    if (!(*sigma > 0) || !isfinite(*sigma))
        return gd_error_set(err, GD_ESINGULAR, NULL,
                            "the metric at phi = (%g, %g) is not positive definite", phi[0],
                            phi[1]);
    return GD_OK;
}

gd_status_t gd_costs_lengths(const gd_curve_t *curve, gd_metric_fn metric, const void *mdata,
                             const gd_disp_tol_t *tol_in, size_t ncum, double *cumulative,
                             const gd_budget_t *budget, gd_lengths_t *out, gd_error_t *err)
{
    if (!curve || curve->nseg == 0 || !curve->eval)
        return gd_error_set(err, GD_EINVAL, "gait", "no curve to measure");
    if (cumulative && ncum < 2)
        return gd_error_set(err, GD_EINVAL, NULL, "cumulative lengths need at least 2 points");
    if (!cumulative)
        ncum = 0;
    gd_status_t st = gd_budget_check(budget, "metric length", err);
    if (st != GD_OK)
        return st;
    gd_disp_tol_t tol;
    gd_disp_tol_effective(tol_in, &tol);
    double sigma;
    st = metric_scale(curve, metric, mdata, &sigma, err);
    if (st != GD_OK)
        return st;

    /* breakpoints: the knots merged with s_i = i / (ncum - 1) */
    size_t nmax = curve->nseg + 1 + ncum;
    double *bp = malloc(nmax * sizeof *bp);
    size_t *bseg = malloc(nmax * sizeof *bseg), *at = malloc((ncum + 1) * sizeof *at);
    double (*piece)[3] = malloc(nmax * sizeof *piece);
    if (!bp || !bseg || !at || !piece) {
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the cost quadrature");
        goto done;
    }
    size_t nb = 0, ki = 0, si = 0, seg = 0;
    while (ki <= curve->nseg || si < ncum) {
        double sv = si < ncum ? (si + 1 == ncum ? 1.0 : (double)si / (double)(ncum - 1)) : INFINITY;
        double kv = ki <= curve->nseg ? knot(curve, ki) : INFINITY;
        double v = fmin(sv, kv);
        if (nb == 0 || v > bp[nb - 1])
            bp[nb++] = v;
        if (kv == v) {
            /* the pieces from this knot on lie in segment ki */
            if (ki < curve->nseg)
                seg = ki;
            ki++;
        }
        if (sv == v)
            at[si++] = nb - 1;
        bseg[nb - 1] = seg;
    }
    size_t npieces = nb - 1;
    length_data_t q = {curve, metric, mdata, bseg, 1 / sigma};
    double total[3], est;
    st = gd_quad_gk_pieces(length_integrand, &q, npieces, bp, bp + 1, curve->nseg == 1 ? 2 : 1,
                           tol.atol, tol.rtol, budget, total, piece, &est, err);
    if (st != GD_OK)
        goto done;
    out->metric_length = total[0] * sigma;
    out->coordinate_length = total[1];
    out->error_estimate = est * sigma;
    if (!(out->metric_length > 0) || !isfinite(out->metric_length)) {
        st = gd_error_set(err, GD_EINVAL, "gait", "the gait has no metric length");
        goto done;
    }
    gd_budget_progress(budget, 1.0, "costs");
    if (cumulative) {
        /* l at breakpoint b is the sum of the pieces before it */
        double run = 0;
        size_t b = 0;
        for (size_t i = 0; i < ncum; i++) {
            for (; b < at[i]; b++)
                run += piece[b][0];
            cumulative[i] = run * sigma;
        }
        cumulative[0] = 0;
        cumulative[ncum - 1] = out->metric_length;
    }
done:
    free(bp);
    free(bseg);
    free(at);
    free(piece);
    return st;
}

gd_status_t gd_costs_of_gait(const gd_model_t *model, const gd_frame_t *frame,
                             const gd_gait_t *gait, const double g_exact[3],
                             const gd_disp_tol_t *tol, double period, size_t ntimes,
                             double (*time_law)[2], const gd_budget_t *budget, gd_costs_t *out,
                             gd_error_t *err)
{
    if (!gait || !gait->prepared)
        return gd_error_set(err, GD_EINVAL, "gait", "gait is not prepared");
    if (!(period > 0) || !isfinite(period))
        return gd_error_set(err, GD_EINVAL, "period", "period must be a positive number");
    if (time_law && (ntimes < 2 || ntimes > GD_COSTS_TIME_LAW_MAX))
        return gd_error_set(err, GD_EINVAL, NULL, "time law needs 2..%d points",
                            GD_COSTS_TIME_LAW_MAX);
    gd_status_t st = gd_model_validate(model, err);
    if (st != GD_OK)
        return st;
    double *cum = NULL;
    if (time_law && !(cum = malloc(ntimes * sizeof *cum)))
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the time law");
    gd_curve_t curve = gd_curve_of_gait(gait);
    gd_lengths_t len;
    /* lengths, then (without g_exact) the displacement: each its span */
    gd_budget_t lb = gd_budget_span(budget, 0, g_exact ? 1.0 : 0.5);
    gd_budget_t eb = gd_budget_span(budget, 0.5, 1.0);
    st = gd_costs_lengths(&curve, gd_metric_of_model, model, tol, time_law ? ntimes : 0, cum,
                          &lb, &len, err);
    double g[3];
    if (st == GD_OK && g_exact)
        memcpy(g, g_exact, sizeof g);
    else if (st == GD_OK)
        st = gd_displacement_exact(model, frame, gait, tol, &eb, g, NULL, NULL, 0, err);
    if (st == GD_OK) {
        out->metric_length = len.metric_length;
        out->coordinate_length = len.coordinate_length;
        out->net_x = g[0];
        out->efficiency = fabs(g[0]) / len.metric_length;
        out->meaning = gd_metric_meaning_of(model);
        out->period = period;
        out->least = gd_costs_least(out->meaning, len.metric_length, period);
        for (size_t i = 0; time_law && i < ntimes; i++) {
            time_law[i][0] = period * cum[i] / len.metric_length;
            time_law[i][1] = i + 1 == ntimes ? 1.0 : (double)i / (double)(ntimes - 1);
        }
        if (time_law)
            time_law[ntimes - 1][0] = period;
    }
    free(cum);
    return st;
}
