/* costs: what a gait costs under the metric G of core/metric.h.
 *
 * For a closed gait phi(s), s in [0, 1], run in time with s = s(t), 0 <= t <= T:
 *   metric length      L   = oint sqrt(phi'^T G phi') ds  (parametrisation independent)
 *   coordinate length  L_c = oint |phi'| ds               (the Euclidean length in (phi1, phi2))
 *   efficiency             = |x| / L, x the net displacement's x
 *                            (GeometricSystemPlotter's convention)
 *   least cost per cycle   = c L^2 / T over every time law s(t), reached at
 *                            constant phidot^T G phidot, where c = 1 when
 *                            phidot^T G phidot is the dissipated power (least
 *                            energy dissipated per cycle, Purcell) and c = 1/2
 *                            when it is twice the kinetic energy (least action
 *                            int (1/2) phidot^T G phidot dt, energy x time,
 *                            perfect fluid).
 * Why L^2 / T (Cauchy-Schwarz): with l(t) the metric length travelled by
 * time t, phidot^T G phidot = (dl/dt)^2 and
 *   L = int_0^T (dl/dt) dt <= (int_0^T 1 dt)^1/2 (int_0^T (dl/dt)^2 dt)^1/2 = sqrt(T E),
 * so E = int phidot^T G phidot dt >= L^2 / T, with equality exactly when
 * dl/dt is constant, L / T: the time law t(s) = T l(s) / L.
 *
 * Lengths are adaptive Gauss-Kronrod integrals (core/quadrature.h) along the
 * curve's own parametrisation, piece by piece: the curve's smooth segments
 * (so no node straddles a polyline's kink) cut further at the parameters
 * where the time law is reported, whose cumulative lengths come from the
 * same integration. */
#ifndef GD_COSTS_H
#define GD_COSTS_H

#include <stddef.h>

#include "budget.h"
#include "connection.h"
#include "displacement.h"
#include "gait.h"
#include "gd_error.h"
#include "metric.h"

/* Time-law points when the caller asks for none in particular. */
#define GD_COSTS_TIME_LAW_POINTS 65
#define GD_COSTS_TIME_LAW_MAX GD_DISP_MAX_SAMPLES
/* Accepted periods (any unit of time; the bounds keep L^2 / T finite). */
#define GD_COSTS_PERIOD_MIN 1e-9
#define GD_COSTS_PERIOD_MAX 1e9

/* A closed curve given segment by segment: knots[0] = 0 < ... < knots[nseg]
 * = 1 (knots NULL: equal segments, knot k at k / nseg); eval gives phi and dphi/ds at s on segment seg (its one-sided limits
 * at the knots). */
typedef void (*gd_curve_eval_fn)(const void *data, size_t seg, double s, double phi[2],
                                 double dphi[2]);
typedef struct {
    size_t nseg;
    const double *knots;
    gd_curve_eval_fn eval;
    const void *data;
} gd_curve_t;

/* The curve of a prepared gait (which must outlive it). */
gd_curve_t gd_curve_of_gait(const gd_gait_t *gait);

/* The metric at a shape: 2x2 symmetric positive definite. */
typedef gd_status_t (*gd_metric_fn)(const void *data, const double phi[2], double G[2][2],
                                    gd_error_t *err);
/* gd_metric_fn of a model (data: const gd_model_t *): its G, middle frame
 * (G is frame independent). */
gd_status_t gd_metric_of_model(const void *model, const double phi[2], double G[2][2],
                               gd_error_t *err);

typedef struct {
    double metric_length;
    double coordinate_length;
    double error_estimate;     /* quadrature error estimate of metric_length */
} gd_lengths_t;

/* L and L_c of a curve under `metric`, to tol's rtol (tol NULL = defaults).
 * cumulative (may be NULL): ncum >= 2 values l(s_i), s_i = i / (ncum - 1),
 * so cumulative[0] = 0 and cumulative[ncum - 1] = L. */
gd_status_t gd_costs_lengths(const gd_curve_t *curve, gd_metric_fn metric, const void *mdata,
                             const gd_disp_tol_t *tol, size_t ncum, double *cumulative,
                             const gd_budget_t *budget, gd_lengths_t *out, gd_error_t *err);

/* c L^2 / T of the header (meaning selects c). */
double gd_costs_least(gd_metric_meaning_t meaning, double metric_length, double period);

typedef struct {
    double metric_length, coordinate_length;
    double net_x;              /* x of the exact net displacement used */
    double efficiency;         /* |net_x| / metric_length */
    gd_metric_meaning_t meaning;
    double period;
    double least;              /* gd_costs_least(meaning, L, period) */
} gd_costs_t;

/* Every cost of a gait for a model.  g_exact: the exact net displacement in
 * `frame` (as gd_displacement_exact gives it) when the caller has it, else
 * NULL (then it is computed, in `frame`).  period > 0.  time_law (may be
 * NULL): ntimes >= 2 rows {t_i, s_i}, s_i = i / (ntimes - 1), t_i = T l(s_i) / L,
 * the constant-cost time law. */
gd_status_t gd_costs_of_gait(const gd_model_t *model, const gd_frame_t *frame,
                             const gd_gait_t *gait, const double g_exact[3],
                             const gd_disp_tol_t *tol, double period, size_t ntimes,
                             double (*time_law)[2], const gd_budget_t *budget, gd_costs_t *out,
                             gd_error_t *err);

#endif
