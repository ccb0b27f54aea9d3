/* pmp: displacement-optimal gaits by Pontryagin's maximum principle
 * (paper section "Optimal control using PMP", eqs. z_dot, dot_lambda, Hu,
 * Hu_dot, Hudd, and "Solution with bounded joint angle").
 *
 * A quarter of a symmetric gait runs on singular arcs (H_u = 0, Psi = 0,
 * dPsi/dt = A u1 + B u2 = 0) from the diagonal phi1 = phi2 to the
 * anti-diagonal phi1 = -phi2, possibly with arcs along a joint bound
 * |phi_j| = b; the unknown start phi1(0) is shot on lambda3(t_f) = 0.  The
 * derivation (including the corrected Psi) is at the top of pmp.c; the
 * search, assembly of the full gait and its checks are in pmp_solve.c.
 * Everything runs in the middle-link frame, the frame of the paper's
 * equations.  Only swimmers with equal outer links have the symmetries the
 * quarter construction needs (gd_pmp_solve checks it). */
#ifndef GD_PMP_H
#define GD_PMP_H

#include <stddef.h>

#include "connection.h"
#include "displacement.h"
#include "gait.h"
#include "gd_error.h"
#include "sweep.h"

/* Documented limits and defaults. */
#define GD_PMP_MIN_SAMPLES      2
#define GD_PMP_MAX_SAMPLES      400
#define GD_PMP_DEFAULT_SAMPLES  24
#define GD_PMP_MIN_POINTS       16
#define GD_PMP_MAX_POINTS       8000
#define GD_PMP_DEFAULT_POINTS   512
#define GD_PMP_RTOL_DEFAULT     1e-10
#define GD_PMP_ATOL_DEFAULT     1e-12
#define GD_PMP_RTOL_FLOOR       1e-13
#define GD_PMP_ATOL_FLOOR       1e-15
#define GD_PMP_TOL_MAX          1e-4
/* The scan's CVODE rtol (signs only).  Against rtol 1e-11 on the scans of
 * Purcell's swimmer (24 and 97 starts on [0.1, 3.5]; b = 3.2, both goals)
 * its residuals differ by at most 0.8 rtol (1 + |lambda3(0)|), far inside
 * the refinement's 1e3 margin (SCAN_SIGN_SURE), with every outcome the
 * same; at 1e-5 two bounded starts change outcome. */
#define GD_PMP_SCAN_RTOL        1e-6
#define GD_PMP_PHI_TOL_DEFAULT  1e-10   /* Brent on phi1(0), rad */
#define GD_PMP_PHI_TOL_FLOOR    1e-13
#define GD_PMP_DEFAULT_PHI1_0_LO 0.1    /* default search range of phi1(0), rad */
#define GD_PMP_DEFAULT_PHI1_0_HI 3.5
#define GD_PMP_MAX_ANGLE        6.5     /* allowed region |phi_i| < this when unbounded */
#define GD_PMP_MAX_LENGTH       40.0    /* path length of one quarter (|u| = 1: time) */
#define GD_PMP_MAX_ARCS         24
#define GD_PMP_MAX_STEPS        50000   /* CVODE steps per quarter (a few hundred is typical) */
#define GD_PMP_MAX_FAILURES     32
#define GD_PMP_MAX_SOLUTIONS    16
#define GD_PMP_TANGENT_RATIO    1e-4    /* sqrt(A^2+B^2) below this x its arc maximum: undefined */
#define GD_PMP_NPERTURB         8       /* local optimality check: 4 modes x 2 signs */
#define GD_PMP_CHECK_POINTS     256     /* spline loops: the check's vertices (pmp_solve.c) */
#define GD_PMP_CHECK_HARMONICS  64      /* smooth loops: the check's Fourier series */

/* How the local check represents the loops it integrates (pmp_solve.c). */
typedef enum {
    GD_PMP_CHECK_AUTO = 0,      /* request only: the cheapest that applies */
    GD_PMP_CHECK_POLYLINE,      /* the reported polyline itself */
    GD_PMP_CHECK_RESAMPLED,     /* spline polyline of check_points vertices */
    GD_PMP_CHECK_HALF_LOOP,     /* linear: the half loop closed by the diagonal chord */
    GD_PMP_CHECK_FOURIER,       /* smooth: Fourier series of the vertices (as a request:
                                 * that, else the resampled or half loop) */
    GD_PMP_CHECK_ARCS           /* the quarter's own arcs, bumped (no clipping); the loop
                                 * moves by 4 x1 (as a request: that, else as AUTO) */
} gd_pmp_check_rep_t;

/* ---- the singular-arc algebra at one state (exposed for tests) ---- */
typedef struct {
    double psi;            /* Psi(z, lambda3) */
    double a, b;           /* dPsi/dt = a u1 + b u2 */
    double curv[3];        /* D = dA + [A1, A2] (x, y, theta) in the middle frame */
    double g[2];           /* dx/dt = g . u  (world x) */
    double s[2];           /* dy/dt = s . u  (world y) = dlambda3/dt */
    double pq[2];          /* dtheta/dt = pq . u */
    double dg[2][2];       /* dg[k][i] = d g_i / d phi_k (for lambda1, lambda2) */
    double dpq[2][2];      /* dpq[k][i] = d pq_i / d phi_k */
} gd_pmp_local_t;

gd_status_t gd_pmp_local(const gd_model_t *model, const double phi[2], double theta,
                         double lambda3, gd_pmp_local_t *out, gd_error_t *err);

/* ---- one quarter ---- */
typedef enum { GD_PMP_ARC_SINGULAR = 0, GD_PMP_ARC_ON_BOUND = 1 } gd_pmp_arc_kind_t;

typedef struct {
    gd_pmp_arc_kind_t kind;
    double t_entry, t_exit;     /* path length (|u| = 1) along the quarter */
    double entry[2], exit[2];
    int joint;                  /* on_bound: 1 or 2, the joint held at the bound */
    double side;                /* on_bound: +1 (phi_j = b) or -1 (phi_j = -b) */
    double nu_min, nu_max;      /* on_bound: the bound's multiplier, sign of the goal (>= 0) */
    double tangent_min;         /* singular: min sqrt(A^2 + B^2) / its max along the arc */
    double n_min, n_max;        /* singular: min and max of sqrt(A^2 + B^2) */
    double n_min_at[2];
    double psi_max;             /* singular: max |Psi| (should stay at integration noise) */
} gd_pmp_arc_t;

/* Why a quarter did not reach the anti-diagonal as an extremal. */
typedef enum {
    GD_PMP_OK = 0,
    GD_PMP_TANGENT_UNDEFINED,   /* A^2 + B^2 -> 0: the singular direction is undefined */
    GD_PMP_LEFT_REGION,         /* |phi_i| reached the allowed region's edge (unbounded) */
    GD_PMP_RETURNED_TO_DIAGONAL,/* crossed phi1 = phi2 again before the anti-diagonal */
    GD_PMP_LENGTH_LIMIT,        /* path length limit without reaching the anti-diagonal */
    GD_PMP_INTEGRATOR,          /* CVODE failed (step size collapse near a singular point) */
    GD_PMP_START_SINGULAR,      /* D_theta = 0 or A = B = 0 at the start */
    GD_PMP_NU_NEGATIVE,         /* on a bound the multiplier would be negative at once */
    GD_PMP_EXIT_OUTWARD,        /* leaving a bound the singular direction points outward */
    GD_PMP_TOO_MANY_ARCS,       /* arcs chatter between bound and interior */
    GD_PMP_BAD_CORNER,          /* a bound met the other joint's bound off the anti-diagonal */
    GD_PMP_NO_SIGN_CHANGE,      /* search level: the residual never changes sign */
    GD_PMP_DISCONTINUITY,       /* search level: the residual jumps across zero */
    GD_PMP_NOUTCOMES
} gd_pmp_outcome_t;

/* Stable names for the API ("tangent_undefined", ...). */
const char *gd_pmp_outcome_name(gd_pmp_outcome_t o);

typedef struct {
    double t;
    double z[8];                /* phi1, phi2, theta, lambda1, lambda2, lambda3, x, y */
    double u[2];
} gd_pmp_sample_t;

typedef struct {
    double bound;               /* > 0, or 0 for none */
    double rtol, atol;
    double max_angle, max_length;
    /* +1: maximise x of the clockwise quarter; -1: minimise it (the same
     * loop run counter-clockwise maximises x).  Singular arcs are extremals
     * of both; on a bound the sign the multiplier nu must have differs. */
    double goal;
    /* bounded only: start at the corner (b, b) on the bound phi1 = b
     * instead of a singular arc at (a, a); lambda3(0) exceeds the singular
     * value by corner_excess > 0 in the direction nu >= 0 needs */
    int corner_start;
    double corner_excess;
} gd_pmp_opts_t;

typedef struct {
    gd_pmp_outcome_t outcome;
    double phi1_0, lambda3_0;
    double residual;            /* lambda3(t_f); NAN unless outcome is OK */
    double t_f;                 /* quarter path length (or where it stopped) */
    double z_f[8];              /* state at the end (or where it stopped) */
    double where[2];            /* failure location in (phi1, phi2) */
    double dtheta_0;            /* D_theta at the start: lambda3(0) = Psi(lambda3=0)/D_theta */
    double tangent_min;         /* min over singular arcs of sqrt(A^2+B^2) / its arc maximum */
    double tangent_min_at[2];   /* where (closest approach to A = B = 0) */
    int corner_end;             /* ended at a corner (b, -b) of the bounds */
    int corner_start;           /* started at the corner (b, b) (see gd_pmp_opts_t) */
    double corner_excess;
    size_t narcs;
    gd_pmp_arc_t arcs[GD_PMP_MAX_ARCS];
    /* checks (quarter level) */
    double lambda_sum_0;        /* lambda1(0) + lambda2(0) (transversality: 0) */
    double lambda_diff_f;       /* lambda1(t_f) - lambda2(t_f) (0 unless a corner) */
    double lambda3_y_dev;       /* max |lambda3 - lambda3(0) - y| (lambda3 = y - y(t_f)) */
    double costate_dev;         /* max |lambda_i integrated - lambda_i from H_u = 0| */
    double crossing_angle_f;    /* angle of the end tangent with the anti-diagonal's normal */
    long steps;
    char message[160];
    /* dense record (only when asked): every CVODE step and every event */
    gd_pmp_sample_t *samples;
    size_t nsamples, cap;
} gd_pmp_quarter_t;

/* A SUNDIALS context and integrator reused across quarters of one
 * computation (never shared between threads). */
typedef struct gd_pmp_integrator gd_pmp_integrator_t;
gd_status_t gd_pmp_integrator_new(gd_pmp_integrator_t **out, gd_error_t *err);
void gd_pmp_integrator_free(gd_pmp_integrator_t *it);

/* Integrate the quarter that starts at (a, a) going clockwise (toward
 * phi1 > phi2).  Arc failures are reported in q->outcome with GD_OK;
 * only the budget (GD_ELIMIT past its deadline, GD_ECANCELLED; checked
 * before every step), bad input or allocation failure is an error.  keep_samples: record the dense path in q->samples (free with
 * gd_pmp_quarter_free). */
gd_status_t gd_pmp_quarter(gd_pmp_integrator_t *it, const gd_model_t *model,
                           const gd_pmp_opts_t *opts, double a, int keep_samples,
                           const gd_budget_t *budget, gd_pmp_quarter_t *q, gd_error_t *err);
void gd_pmp_quarter_free(gd_pmp_quarter_t *q);

/* ---- the whole search ---- */
typedef struct {
    double bound;               /* > 0 or 0 (none) */
    double phi1_0[2];           /* search range, 0 < lo < hi (< bound) */
    int samples;
    int points;
    double rtol, atol, phi_tol;
    gd_disp_tol_t disp_tol;     /* exact re-integration */
    int local_check;            /* perturbation check */
    int check_points;           /* vertices of a resampled spline loop in the check (0: default) */
    gd_pmp_check_rep_t check_mode; /* AUTO; POLYLINE forces the reported polyline;
                                    * ARCS / FOURIER prefer that one; RESAMPLED /
                                    * HALF_LOOP: neither arcs nor Fourier series */
    int best_gaits;             /* best circle / square of the same direction */
} gd_pmp_req_t;

void gd_pmp_req_default(gd_pmp_req_t *req);

typedef struct {
    int mode;                   /* radial bump cos(2 mode (psi - pi/4)) */
    double eps;                 /* relative amplitude */
    double dx;                  /* x(perturbed) - x(gait), same discretisation */
} gd_pmp_perturb_t;

typedef struct {
    int done, passed;
    double tolerance;           /* dx allowed above 0 (integration noise) */
    gd_pmp_check_rep_t representation; /* of the checked loops */
    size_t npoints;             /* their vertices */
    int harmonics;              /* Fourier: harmonics per coordinate */
    double x_base;              /* exact x of the unperturbed loop at npoints */
    double max_dx;
    gd_pmp_perturb_t p[GD_PMP_NPERTURB];
} gd_pmp_local_check_t;

typedef struct {
    double phi1_0;              /* = bound for a corner start */
    int goal;                   /* the quarter's goal (+1 / -1, see gd_pmp_opts_t) */
    gd_direction_t direction;   /* traversal that makes x > 0 */
    double displacement[3];     /* exact re-integration along the extremal's own arcs */
    double displacement_quarter[3]; /* from the quarter: (4 x_q, 0, 0) */
    gd_pmp_quarter_t quarter;   /* arcs, checks, dense record */
    double (*points)[2];        /* the full gait in its direction, starting at (a, a) */
    size_t npoints;
    gd_interp_t interpolation;  /* spline when smooth, linear with bound arcs */
    double path_length;         /* 4 t_f */
    gd_pmp_local_check_t local;
    int best_index;             /* into gd_pmp_result_t.best by direction, -1 none */
} gd_pmp_solution_t;

typedef struct {
    gd_pmp_outcome_t kind;
    int goal;                   /* 0: unbounded (either direction), +1 cw, -1 ccw maximised */
    double phi1_0[2];           /* range of start values it applies to */
    double where[2];            /* location in (phi1, phi2), NAN when none */
    double value;               /* e.g. min sqrt(A^2+B^2) ratio, residual jump */
    double near[2];             /* closest approach to A = B = 0 on the arcs (NAN: none) */
    double near_ratio;          /* sqrt(A^2+B^2) there / its value at the arc's start */
    char message[512];
} gd_pmp_failure_t;

typedef struct {
    int valid;
    gd_direction_t direction;
    gd_best_gait_t circle, square;
    int have_circle, have_square;
} gd_pmp_best_t;

typedef struct {
    size_t nsolutions;
    gd_pmp_solution_t solutions[GD_PMP_MAX_SOLUTIONS]; /* by displacement x, largest first */
    size_t nfailures;
    gd_pmp_failure_t failures[GD_PMP_MAX_FAILURES];
    gd_pmp_best_t best[2];      /* [GD_DIR_CCW], [GD_DIR_CW] */
    /* the scan */
    int nscan;
    double *scan_phi, *scan_residual;   /* NAN where the quarter failed */
    double *scan_lambda3_0;             /* lambda3(0) = Psi/D_theta (poles where D_theta = 0) */
    int *scan_outcome;
    long quarters;              /* quarter integrations done */
} gd_pmp_result_t;

/* ---- the comparison with the best circle and square (pmp_best.c) ----
 * The best centred circle and square of a direction depend on the model,
 * gd_pmp_best_limit(req) (the amplitude limit: the bound, or the larger of
 * GD_PMP_DEFAULT_PHI1_0_HI and the search's upper end), the directions
 * asked for and req->disp_tol only, never on the shooting: a caller may
 * compute them once per such key (and GD_PMP_BEST_VERSION), keep them and
 * attach them to later results.  gd_pmp_solve with req->best_gaits does
 * compute + attach itself. */
#define GD_PMP_BEST_VERSION 1
double gd_pmp_best_limit(const gd_pmp_req_t *req);
/* need[GD_DIR_CCW], need[GD_DIR_CW]: 1 for the directions of res's solutions. */
void gd_pmp_best_needed(const gd_pmp_result_t *res, int need[2]);
/* best[d] for the directions with need[d] (valid = 1), progress in phase
 * "compare". */
gd_status_t gd_pmp_best_compute(const gd_model_t *model, const gd_pmp_req_t *req,
                                const int need[2], const gd_budget_t *budget,
                                gd_pmp_best_t best[2], gd_error_t *err);
/* res->best = best, and each solution's best_index (its direction when
 * that entry is valid, else -1). */
void gd_pmp_best_attach(gd_pmp_result_t *res, const gd_pmp_best_t best[2]);
/* Byte form (magic, GD_PMP_BEST_VERSION, host layout) and back; from_blob
 * refuses another size, version or a non-finite or out-of-range field. */
gd_status_t gd_pmp_best_to_blob(const gd_pmp_best_t best[2], void **blob, size_t *len,
                                gd_error_t *err);
gd_status_t gd_pmp_best_from_blob(const void *blob, size_t len, gd_pmp_best_t best[2],
                                  gd_error_t *err);

/* Scan, refine, assemble, re-integrate, check.  budget (NULL = none) is
 * checked before every integration step of every quarter and inside the
 * re-integrations; progress is reported in phases "scan", "bracket",
 * "refine", "reintegrate", "check" and "compare" (the best circle and
 * square). */
gd_status_t gd_pmp_solve(const gd_model_t *model, const gd_pmp_req_t *req,
                         const gd_budget_t *budget, gd_pmp_result_t *res, gd_error_t *err);
void gd_pmp_result_free(gd_pmp_result_t *res);

/* ---- for callers that find the roots themselves (core/continuation.c) ----
 * gd_pmp_shoot: the quarter of one family for its shooting unknown: the
 * diagonal start phi1(0) = unknown, or with opts->corner_start the corner
 * start (b, b) with corner_excess = unknown; the residual is q->residual
 * when q->outcome is GD_PMP_OK (no dense record).  gd_pmp_solution_at: the
 * solution gd_pmp_solve builds for a refined root (assembly,
 * re-integration, the local check when req->local_check); free with
 * gd_pmp_solution_free. */
gd_status_t gd_pmp_shoot(gd_pmp_integrator_t *it, const gd_model_t *model,
                         const gd_pmp_opts_t *opts, double unknown, const gd_budget_t *budget,
                         gd_pmp_quarter_t *q, gd_error_t *err);
gd_status_t gd_pmp_solution_at(const gd_model_t *model, const gd_pmp_req_t *req,
                               const gd_pmp_opts_t *opts, double unknown,
                               const gd_budget_t *budget, gd_pmp_solution_t *sol,
                               gd_error_t *err);
void gd_pmp_solution_free(gd_pmp_solution_t *sol);

#endif
