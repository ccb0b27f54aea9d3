/* pmp_efficiency: efficiency-optimal gaits (largest x per metric length) by
 * Pontryagin's maximum principle, the certificate for the direct optimum of
 * core/gait_direct.h (paper section "Optimal control using PMP", with the
 * metric G of core/metric.h as the cost).  The derivation is at the top of
 * pmp_efficiency.c; everything runs in the middle-link frame. */
#ifndef GD_PMP_EFFICIENCY_H
#define GD_PMP_EFFICIENCY_H

#include "budget.h"
#include "gd_error.h"
#include "model.h"

#define GD_PMPE_MAX_ITER     30
#define GD_PMPE_RESIDUAL_TOL 1e-11   /* max |residual| accepted */
#define GD_PMPE_RTOL         1e-12   /* CVODE */
#define GD_PMPE_ATOL         1e-14
#define GD_PMPE_MAX_TIME     40.0    /* metric length of one quarter */

/* z = (phi1, phi2, theta, lambda1, lambda2, lambda3, x, y) */
enum { GD_PMPE_NZ = 8 };

/* The maximiser u on the metric ellipse, the Hamiltonian's value
 * sqrt(w^T G^-1 w) - rho and the state-costate derivative at z.  goal = +1
 * maximises x, -1 maximises -x (the loop run the other way). */
typedef struct {
    double u[2];
    double w[2];          /* goal g + lambda_phi + lambda3 pq */
    double norm;          /* sqrt(w^T G^-1 w) */
    double hamiltonian;   /* norm - rho (0 along an extremal) */
    double zdot[GD_PMPE_NZ];
} gd_pmpe_local_t;

gd_status_t gd_pmpe_local(const gd_model_t *model, const double z[GD_PMPE_NZ], double rho,
                          double goal, gd_pmpe_local_t *out, gd_error_t *err);

/* H(z, u) = goal g.u + lambda_phi.u + lambda3 pq.u - rho sqrt(u^T G u) at a
 * given u (for finite-difference checks of the costate equations). */
gd_status_t gd_pmpe_hamiltonian_at(const gd_model_t *model, const double z[GD_PMPE_NZ],
                                   const double u[2], double rho, double goal, double *h,
                                   gd_error_t *err);

/* Unknowns of the shooting: phi1(0) = a (start (a, a)), lambda1(0) =
 * -lambda2(0) = l, lambda3(0) = m, rho. */
typedef struct {
    double a, l, m, rho;
} gd_pmpe_unknowns_t;

typedef struct {
    double residual[4];   /* H(0), lambda3(T), lambda1(T) - lambda2(T), goal x(T)/T - rho
                           * (fixed length: T - length/4) */
    double t_f;           /* quarter's metric length */
    double z_f[GD_PMPE_NZ];
    double hamiltonian_f; /* H(T): constant along the extremal */
    long steps;
    int reached;          /* 1: ended on the anti-diagonal */
} gd_pmpe_quarter_t;

gd_status_t gd_pmpe_quarter(const gd_model_t *model, const gd_pmpe_unknowns_t *q, double goal,
                            const gd_budget_t *budget, gd_pmpe_quarter_t *out, gd_error_t *err);

typedef struct {
    gd_pmpe_unknowns_t solution;
    gd_pmpe_quarter_t quarter;
    double efficiency;        /* rho */
    double x, length;         /* full gait: 4 x_q, 4 T */
    double max_residual;
    int iterations;
    long integrations;
    /* dense quarter for the full gait: npoints samples equally spaced in t */
} gd_pmpe_result_t;

/* The seed from a loop through (a, a) with tangent `tangent` there (the
 * direction of travel), quarter y-displacement y_quarter and efficiency
 * rho (see the derivation in pmp_efficiency.c). */
gd_status_t gd_pmpe_seed(const gd_model_t *model, double a, const double tangent[2],
                         double y_quarter, double rho, double goal, gd_pmpe_unknowns_t *seed,
                         gd_error_t *err);

/* Newton on the four unknowns from `seed` (the direct optimum's values). */
gd_status_t gd_pmpe_solve(const gd_model_t *model, const gd_pmpe_unknowns_t *seed, double goal,
                          const gd_budget_t *budget, gd_pmpe_result_t *res, gd_error_t *err);

/* The same with the metric length fixed at `length` (> 0) instead of the
 * efficiency's x / T = rho: rho plays the multiplier eta of L <= length
 * and the last residual is T - length / 4. */
gd_status_t gd_pmpe_solve_length(const gd_model_t *model, const gd_pmpe_unknowns_t *seed,
                                 double goal, double length, const gd_budget_t *budget,
                                 gd_pmpe_result_t *res, gd_error_t *err);

/* ---- with a joint bound that cuts the optimum (pmp_efficiency_bounded.c) ---- */

typedef struct {
    gd_pmpe_unknowns_t solution;
    double jump;                /* k = mu(t1+), the costate jump at the bound's entry */
    int joint;                  /* 1 or 2: the joint held at the bound */
    double side;                /* +1: phi_j = b, -1: phi_j = -b */
    double touch;               /* the unbounded quarter's largest |phi_j| (continuation start) */
    double efficiency, x, length;
    double residual[5];         /* H(0), lambda3(T), lambda1 - lambda2 (T), x/T - rho, s phi_j(t1) - b */
    double max_residual;
    double entry[2], exit[2];   /* where the bound arc starts and ends */
    double t_entry, t_exit;
    int steps, iterations;
    long integrations;
    int corner;                 /* 1: the corner family (start at (s b, s b), jump unused) */
    double lambda2_0;           /* lambda2(0) (= -lambda1(0) unless corner) */
    double mu_0;                /* corner: the bound's multiplier at the start */
} gd_pmpe_bounded_t;

/* From the unbounded extremal `unbounded` (gd_pmpe_solve), continuation in
 * the bound from its largest |phi_j| down to `bound` in `steps` Newton
 * solves on (a, l, m, rho, k) (a failed step is retried at half length).
 * GD_EINVAL when the bound does not cut the quarter or the start reaches
 * the bound (then the corner family, gd_pmpe_solve_corner, applies). */
gd_status_t gd_pmpe_solve_bounded(const gd_model_t *model, const gd_pmpe_result_t *unbounded,
                                  double goal, double bound, int steps,
                                  const gd_budget_t *budget, gd_pmpe_bounded_t *res,
                                  gd_error_t *err);

/* The corner family: the quarter starts at (s b, s b) on the bound arc of
 * the joint the unbounded extremal pushes outward at its start; Newton on
 * (lambda1(0), lambda2(0), lambda3(0), rho) seeded by the bounded direct
 * optimum's efficiency `rho` and quarter y-displacement `y_quarter`.
 * GD_EINVAL when the bound does not cut the unbounded diagonal crossing
 * (its a < bound). */
gd_status_t gd_pmpe_solve_corner(const gd_model_t *model, const gd_pmpe_result_t *unbounded,
                                 double goal, double bound, double rho, double y_quarter,
                                 const gd_budget_t *budget, gd_pmpe_bounded_t *res,
                                 gd_error_t *err);

/* One corner-family quarter from the unknowns x = (lambda1(0), lambda2(0),
 * lambda3(0), rho) on joint `joint` (1, 2) and side `side` (the residuals
 * for finite-difference checks; reached = 0 when the quarter does not leave
 * the bound and end on the anti-diagonal). */
gd_status_t gd_pmpe_corner_residuals(const gd_model_t *model, const double x[4], double goal,
                                     int joint, double side, double bound, double residual[4],
                                     int *reached, gd_error_t *err);

/* The quarter's points at n + 1 equal steps of t from (a, a) to the
 * anti-diagonal (points[n + 1][2]). */
gd_status_t gd_pmpe_quarter_points(const gd_model_t *model, const gd_pmpe_result_t *res,
                                   double goal, size_t n, double (*points)[2], gd_error_t *err);

#endif
