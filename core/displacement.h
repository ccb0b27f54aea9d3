/* displacement: net SE(2) displacement of a closed gait, three ways.
 *
 * exact  - the reconstruction g' = g xi, xi = A(phi(s)) phi'(s) (paper eqs.
 *          body_vel_connection, EOM3link, line_int), integrated from the
 *          identity at s = 0 to s = 1 with CVODE (Adams), segment by segment.
 * bvi    - the raw body velocity integral, the line integral of A dphi along
 *          the gait, as a plain vector (no exponential).
 * cbvi   - the corrected BVI of eq. (surfint): exp of the area integral of
 *          DA = dA + [A1, A2] (our sign, see curvature.h) over the enclosed
 *          region weighted by winding number.
 * For a front-back symmetric swimmer and a centred gait started on the
 * diagonal, exact integrates a quarter cycle and assembles the rest by
 * symmetry (gd_displacement_uses_quarter).
 * All three work in any frame: xi and DA are those of the frame (A' and
 * DA' = Ad(beta^-1) DA), and the exact result in frame F is
 * beta(phi0)^-1 g_middle beta(phi0).
 * Poses and twists are double[3] = {x, y, theta}.  budget (NULL = none) is
 * checked at every right-hand side and quadrature refinement: GD_ELIMIT past
 * its deadline, GD_ECANCELLED when cancelled; progress is reported in phase
 * "exact" (segment by segment), "bvi" and "cbvi". */
#ifndef GD_DISPLACEMENT_H
#define GD_DISPLACEMENT_H

#include <stddef.h>

#include "budget.h"
#include "connection.h"
#include "gait.h"
#include "gd_error.h"

/* Defaults give an exact error below 1e-9 (1 + |g|) (convergence study in
 * tests/test_displacement.c); requests below the floors are raised to them. */
#define GD_DISP_RTOL_DEFAULT   1e-11
#define GD_DISP_ATOL_DEFAULT   1e-12
#define GD_DISP_RTOL_FLOOR     1e-13
#define GD_DISP_ATOL_FLOOR     1e-15
#define GD_DISP_RTOL_MAX       1e-3
#define GD_DISP_ATOL_MAX       1e-3
#define GD_DISP_MAX_STEPS      500000L  /* CVODE steps per computation */
#define GD_DISP_MAX_SAMPLES    10000

typedef struct {
    double rtol;        /* relative, for CVODE and the quadratures */
    double atol;        /* absolute */
    long max_steps;     /* total CVODE step budget (<= 0: GD_DISP_MAX_STEPS) */
} gd_disp_tol_t;

/* Defaults as above. */
void gd_disp_tol_default(gd_disp_tol_t *tol);
/* Clamp to the floors/maxima (what a computation actually uses). */
void gd_disp_tol_effective(const gd_disp_tol_t *in, gd_disp_tol_t *out);

typedef struct {
    long steps;         /* CVODE internal steps, all segments */
    long rhs_evals;
    long connection_evals;
} gd_disp_stats_t;

typedef struct {
    double s;
    double phi[2];
    double g[3];
} gd_disp_sample_t;

/* Exact net displacement g(1).  tol NULL = defaults.  stats may be NULL.
 * samples: NULL/0 for none, else nsamples >= 2 points at s = i/(nsamples-1)
 * (the last is the end of the cycle, g(1)). */
gd_status_t gd_displacement_exact(const gd_model_t *model, const gd_frame_t *frame,
                                  const gd_gait_t *gait, const gd_disp_tol_t *tol,
                                  const gd_budget_t *budget, double g[3], gd_disp_stats_t *stats,
                                  gd_disp_sample_t *samples, size_t nsamples, gd_error_t *err);

/* The same by integrating the whole cycle, never the quarter assembly that
 * gd_displacement_exact uses for symmetric swimmers and gaits (see
 * gd_displacement_uses_quarter); the reference the assembly is tested
 * against. */
gd_status_t gd_displacement_exact_full(const gd_model_t *model, const gd_frame_t *frame,
                                       const gd_gait_t *gait, const gd_disp_tol_t *tol,
                                       const gd_budget_t *budget, double g[3],
                                       gd_disp_stats_t *stats, gd_error_t *err);

/* A smooth arc of a loop in its own parameter t in [t0, t1] (t0 < t1; any
 * parametrisation, the reconstruction is rate independent): eval writes
 * phi(t) and dphi/dt.  smooth != 0: phi is analytic on [t0, t1] (a
 * polynomial, a Chebyshev series), so the arc can be integrated by
 * spectral quadrature; 0: only piecewise smooth (CVODE). */
typedef void (*gd_disp_curve_fn)(const void *data, double t, double phi[2], double dphi[2]);
typedef struct {
    double t0, t1;
    gd_disp_curve_fn eval;
    const void *data;
    int smooth;
} gd_disp_arc_t;

/* Exact g at the end of the arcs taken in order (each starting where the
 * last ended; a closed loop when the last ends at the first's start), from
 * the identity, arc by arc: a smooth arc by nested Clenshaw-Curtis
 * quadrature to the tolerances, any other (or a smooth one that does not
 * settle) by CVODE restarted only at the junctions
 * (core/displacement_arcs.c); tolerances, budget and stats as
 * gd_displacement_exact. */
gd_status_t gd_displacement_exact_arcs(const gd_model_t *model, const gd_frame_t *frame,
                                       const gd_disp_arc_t *arcs, size_t narcs,
                                       const gd_disp_tol_t *tol, const gd_budget_t *budget,
                                       double g[3], gd_disp_stats_t *stats, gd_error_t *err);

/* 1 when exact (and exact_da) integrate a quarter of the cycle and assemble
 * g(1) = (4 x1, 0, 0) by the swimmer's symmetries: middle frame, equal rear
 * and front links, a circle centred at the origin starting on the diagonal
 * (phase pi/4 mod pi) or the centred square, either direction
 * (derivation in displacement.c). */
int gd_displacement_uses_quarter(const gd_model_t *model, const gd_frame_t *frame,
                                 const gd_gait_t *gait);

/* Exact g(1) and its derivative with respect to the amplitude (circle radius
 * or square half-width, at fixed centre, phase and direction) by integrating
 * the variational equation alongside; other gait kinds: GD_EINVAL. */
gd_status_t gd_displacement_exact_da(const gd_model_t *model, const gd_frame_t *frame,
                                     const gd_gait_t *gait, const gd_disp_tol_t *tol,
                                     const gd_budget_t *budget, double g[3], double dg_da[3],
                                     gd_disp_stats_t *stats, gd_error_t *err);

/* BVI = oint A dphi (adaptive Gauss-Kronrod per segment to rtol/atol). */
gd_status_t gd_displacement_bvi(const gd_model_t *model, const gd_frame_t *frame,
                                const gd_gait_t *gait, const gd_disp_tol_t *tol,
                                const gd_budget_t *budget, double bvi[3], gd_error_t *err);

/* Winding-number-weighted area integral of dA + bracket_sign [A1, A2]
 * (bracket_sign +1: DA; 0: dA, which Stokes equates to the BVI), error
 * below about atol + rtol |result|.  Loops wider than 2.5 rad in the middle
 * and com_mean frames take the Fourier series of DA (core/cbvi_fourier.c,
 * cost independent of the loop's size); in the minimum-perturbation frame
 * (grid step <= 0.5 rad, the loop inside the field's region) the cell
 * method of core/cbvi_cells.c; the rest, the direct Green quadrature below,
 * up to 2 pi rad wide: wider ones are GD_ELIMIT at once, naming the method
 * (see displacement.c). */
gd_status_t gd_displacement_area_integral(const gd_model_t *model, const gd_frame_t *frame,
                                          const gd_gait_t *gait, double bracket_sign,
                                          const gd_disp_tol_t *tol, const gd_budget_t *budget,
                                          double integral[3], gd_error_t *err);

/* The direct Green quadrature at any size (oint P dphi2 with P the inner
 * Gauss-Kronrod integral of DA from the reference line): the reference the
 * Fourier method is tested against.  Its cost grows with the square of the
 * loop's size. */
gd_status_t gd_displacement_area_integral_green(const gd_model_t *model, const gd_frame_t *frame,
                                                const gd_gait_t *gait, double bracket_sign,
                                                const gd_disp_tol_t *tol,
                                                const gd_budget_t *budget, double integral[3],
                                                gd_error_t *err);

/* cBVI: twist = iint DA (may be NULL), g = exp(twist) in SE(2). */
gd_status_t gd_displacement_cbvi(const gd_model_t *model, const gd_frame_t *frame,
                                 const gd_gait_t *gait, const gd_disp_tol_t *tol,
                                 const gd_budget_t *budget, double twist[3], double g[3],
                                 gd_error_t *err);

/* SE(2) helpers on {x, y, theta}. */
void gd_disp_se2_exp(const double twist[3], double g[3]);
void gd_disp_se2_compose(const double a[3], const double b[3], double out[3]);
void gd_disp_se2_inverse(const double a[3], double out[3]);

#endif
