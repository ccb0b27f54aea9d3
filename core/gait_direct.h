/* gait_direct: efficiency-optimal and length-constrained gaits by direct
 * optimisation over closed Fourier loops, with exact adjoint gradients
 * (the direct method of the paper's section "Optimal control using PMP",
 * set against the PMP certificate of core/pmp_efficiency.h).
 *
 * A loop is polar about the origin in the diagonal frame
 * e_u = (1, 1)/sqrt 2, e_v = (1, -1)/sqrt 2:
 *     phi(psi) = r(psi) (cos psi e_u + sin psi e_v),  psi in [0, 2 pi],
 * psi = 0 on the diagonal phi1 = phi2 (so phi1(0) = r(0)/sqrt 2) and
 * increasing psi clockwise in the (phi1, phi2) plane.
 *   symmetric family: r = sum_{m<K} a_m cos(2 m psi) -- mirror symmetric in
 *     both diagonals, the symmetry of the displacement-optimal gaits;
 *   general family:   r = a_0 + sum_{k=1..K} (a_k cos k psi + b_k sin k psi),
 *     any star-shaped loop, used with the constraint theta(2 pi) = 0.
 * The objective is the exact x of the reconstruction, the cascade of
 * quadratures theta(psi) = int A_th . phi' and
 *     x = int (cos theta A_x - sin theta A_y) . phi' dpsi
 * (xi = +A u in the middle frame, world frame = the start's body frame), and
 * the metric length L = int sqrt(phi'^T G phi') dpsi, on n equally spaced
 * nodes: the periodic integrands by the trapezoidal rule and theta(psi_j)
 * as the integral of p's trigonometric interpolant (P_0 psi + sum over
 * |k| < n/2 of P_k (e^{i k psi} - 1)/(i k)), both spectrally accurate for
 * these smooth loops (64 nodes already give x to 1e-15 for the Purcell
 * optimum).  The gradient is the discrete adjoint of exactly these sums: the
 * sensitivity of x to theta at node j, mu_j = -w_j ydot_j, carried back
 * through the (linear) integration, Lambda = C^T mu, is the discrete costate
 * lambda3 = y(psi) - y(2 pi) of core/pmp.c, so the gradient is exact for the
 * discretised objective (to rounding).  Because the integrands are
 * periodic only when theta(2 pi) = 0, the general family is accurate where
 * its constraint holds. */
#ifndef GD_GAIT_DIRECT_H
#define GD_GAIT_DIRECT_H

#include <stddef.h>

#include "budget.h"
#include "gd_error.h"
#include "model.h"

#define GD_DIRECT_MAX_HARMONICS 24
#define GD_DIRECT_MAX_COEFFS    (2 * GD_DIRECT_MAX_HARMONICS + 1)
#define GD_DIRECT_NODES_DEFAULT 128
#define GD_DIRECT_NODES_MIN     16
#define GD_DIRECT_NODES_MAX     16384
/* Harmonic refinement: stop when one more harmonic changes the optimum's
 * efficiency by less than this (relative) and phi1(0) by less than
 * GD_DIRECT_PHI_TOL. */
#define GD_DIRECT_EFF_TOL       1e-10
#define GD_DIRECT_PHI_TOL       1e-7
#define GD_DIRECT_FIRST_HARMONICS 8
#define GD_DIRECT_HARMONIC_STEP 4
#define GD_DIRECT_MAX_EVALS     4000
#define GD_DIRECT_MAX_ABS       6.5     /* |coefficient| limit (rad) */

typedef enum { GD_DIRECT_SYMMETRIC = 0, GD_DIRECT_GENERAL = 1 } gd_direct_family_t;

typedef struct {
    gd_direct_family_t family;
    int harmonics;      /* symmetric: K coefficients a_0..a_{K-1}; general: K (2K + 1 coefficients) */
    int nodes;          /* equally spaced nodes over the loop, a multiple of 4 */
} gd_direct_rep_t;

int gd_direct_ncoeffs(const gd_direct_rep_t *rep);

/* The loop at psi: phi and dphi/dpsi. */
void gd_direct_shape(const gd_direct_rep_t *rep, const double *coeffs, double psi, double phi[2],
                     double dphi[2]);

typedef struct {
    double x, y, theta;     /* net displacement of the loop run with increasing psi */
    double length;          /* metric length L */
    double y_quarter;       /* y at psi = pi/2 (symmetric family: the quarter's end) */
    double theta_quarter;
    /* d/d coefficient (when asked) */
    double dx[GD_DIRECT_MAX_COEFFS], dtheta[GD_DIRECT_MAX_COEFFS], dlength[GD_DIRECT_MAX_COEFFS];
} gd_direct_eval_t;

/* x, y, theta, L and (grad != 0) their gradients for the loop `coeffs`.
 * Fails with GD_EINVAL when r(psi) <= 0 somewhere (not a loop about the
 * origin) and with the connection's or metric's error elsewhere. */
gd_status_t gd_direct_eval(const gd_model_t *model, const gd_direct_rep_t *rep,
                           const double *coeffs, int grad, gd_direct_eval_t *out,
                           gd_error_t *err);

typedef enum {
    GD_DIRECT_EFFICIENCY = 0,   /* maximise |x| / L */
    GD_DIRECT_MAX_X_LENGTH,     /* maximise sign x under L <= max_length */
    GD_DIRECT_MAX_X             /* maximise sign x (the displacement optimum of the family) */
} gd_direct_objective_t;

typedef struct {
    gd_direct_family_t family;
    gd_direct_objective_t objective;
    double max_length;          /* GD_DIRECT_MAX_X_LENGTH */
    double sign;                /* +1 / -1: the sign of x maximised (0: efficiency picks it) */
    int nodes;                  /* 0: default */
    int harmonics;              /* > 0: exactly this many; 0: refine until converged */
    int max_harmonics;          /* refinement cap (0: GD_DIRECT_MAX_HARMONICS) */
    double bound;               /* > 0: |phi_j| <= bound at every node */
    const double *start;        /* symmetric coefficients to start from (NULL: a circle) */
    int nstart;
    double start_radius;        /* circle radius when start is NULL (0: 1 rad) */
} gd_direct_req_t;

typedef struct {
    gd_direct_rep_t rep;
    double coeffs[GD_DIRECT_MAX_COEFFS];
    gd_direct_eval_t eval;
    double efficiency;          /* |x| / L */
    double sign;                /* sign of x of the increasing-psi loop */
    double phi1_0;              /* r(0)/sqrt 2: where the loop crosses the diagonal */
    int harmonics;              /* of the reported optimum */
    int harmonics_needed;       /* refining: the count one more harmonic no longer changes */
    int nhistory;               /* the refinement: objective per harmonic count run */
    int history_harmonics[GD_DIRECT_MAX_HARMONICS + 1];
    double history[GD_DIRECT_MAX_HARMONICS + 1];
    long evaluations;           /* objective and gradient evaluations, all counts */
    int nlopt_result;           /* NLopt's return code of the last run */
    double max_abs_phi;         /* max |phi_j| over the nodes (bounds) */
} gd_direct_result_t;

void gd_direct_req_default(gd_direct_req_t *req);

gd_status_t gd_direct_optimise(const gd_model_t *model, const gd_direct_req_t *req,
                               const gd_budget_t *budget, gd_direct_result_t *res,
                               gd_error_t *err);

/* n points of the loop at psi_i = 2 pi i / n (the first on the diagonal);
 * reverse != 0 lists them at -psi_i (the loop run the other way). */
void gd_direct_points(const gd_direct_rep_t *rep, const double *coeffs, size_t n, int reverse,
                      double (*points)[2]);


/* ---- checks and comparisons of an optimum (gait_direct.c) ---- */

#define GD_DIRECT_NPERTURB 12    /* 4 symmetric modes x 2 signs + 4 asymmetric */
#define GD_DIRECT_PERTURB_EPS 1e-3
/* best square: golden section of the half-width over [MIN, MAX] rad */
#define GD_DIRECT_SQUARE_MIN 0.05
#define GD_DIRECT_SQUARE_MAX 2.5
#define GD_DIRECT_SQUARE_ITER 30

typedef struct {
    int symmetric;           /* 1: cos(2 m psi) bump; 0: asymmetric with theta(2 pi) = 0 */
    int mode;                /* symmetric: m; asymmetric: k of cos/sin(k psi) */
    int sine;                /* asymmetric: sin(k psi) (1) or cos(k psi) (0) */
    double eps;              /* bump amplitude relative to a_0 */
    double theta;            /* net rotation of the perturbed loop (asymmetric: ~0) */
    double d_efficiency;     /* efficiency(perturbed) - efficiency(optimum) */
    int feasible;            /* within the bound (always without one) */
} gd_direct_perturb_t;

typedef struct {
    int checked;             /* some perturbation was feasible */
    int passed;              /* checked, and no feasible one raised the efficiency */
    double tolerance;        /* d_efficiency allowed above 0 */
    double max_d_efficiency;
    int nperturb, nfeasible;
    gd_direct_perturb_t p[GD_DIRECT_NPERTURB];
} gd_direct_check_t;

/* Symmetric radial bumps a_0 eps cos(2 m psi), m = 1..4, both signs, and
 * asymmetric ones a_0 eps cos(k psi) / sin(k psi), k = 1, 3, corrected to
 * zero net rotation by Newton along the gradient of theta(2 pi), each
 * evaluated by the exact objective of gd_direct_eval (general family).
 * bound > 0: perturbations leaving |phi_j| <= bound (or the optimum's own
 * maximum, if larger) are marked infeasible and do not count. */
gd_status_t gd_direct_local_check(const gd_model_t *model, const gd_direct_result_t *opt,
                                  double bound, const gd_budget_t *budget,
                                  gd_direct_check_t *out, gd_error_t *err);

/* The general family's optimum (zero net rotation) with `harmonics`,
 * started from the symmetric optimum `sym`. */
gd_status_t gd_direct_asymmetric(const gd_model_t *model, const gd_direct_result_t *sym,
                                 int harmonics, const gd_budget_t *budget,
                                 gd_direct_result_t *out, gd_error_t *err);

/* The most efficient centred square (half-width by golden section on the
 * exact x of core/displacement.h over L of core/costs.h). */
gd_status_t gd_direct_best_square(const gd_model_t *model, double direction_sign,
                                  const gd_budget_t *budget, double *half_width,
                                  double *efficiency, gd_error_t *err);

#endif
