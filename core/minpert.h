/* minpert: minimum-perturbation body coordinates (the paper's section
 * "Minimum Perturbation Body Frames", after Hatton & Choset 2011/2015 and
 * GeometricSystemPlotter).
 *
 * A frame beta(phi) = (beta_x, beta_y, beta_theta) (the new frame's pose in
 * the middle-link frame, h = g beta) is chosen to minimise the L2 norm of the
 * new connection A' = Ad(beta^-1) A + beta^-1 dbeta over a rectangle of shape
 * space, in two linearised steps:
 *   1. rotation:    min  iint |A_th + grad b_th|^2      (Poisson, Neumann BC)
 *   2. translation: min  iint |Ar_x + grad b_x - b_y Ar_th|^2
 *                           + |Ar_y + grad b_y + b_x Ar_th|^2
 *      with Ar the connection after step 1 (a coupled 2N x 2N SPD system),
 * both by bilinear finite elements on the region's n x n node grid and a
 * Jacobi-preconditioned conjugate-gradient solve (core/sparse.h).  The nodal
 * frame is then interpolated by tensor-product cubic splines (C2, derivatives
 * to order 3) so integrators see a smooth field.
 *
 * beta is defined on the closed region only: gd_minpert_beta fails with
 * GD_EINVAL outside it (a caller widens the region rather than trusting an
 * extrapolated frame). */
#ifndef GD_MINPERT_H
#define GD_MINPERT_H

#include <stddef.h>

#include "budget.h"
#include "connection.h"
#include "gd_error.h"

/* Bumped whenever the numbers a field holds would change (cache keys). */
#define GD_MINPERT_VERSION 2
#define GD_MINPERT_GRID_MIN 5
#define GD_MINPERT_GRID_MAX 201

typedef struct {
    double region[2][2];   /* [phi1|phi2][lo, hi] */
    int n;                 /* nodes per side */
    /* nodal frame, [component x,y,theta][j * n + i] at (phi1_i, phi2_j) */
    double *node[3];
    /* cubic B-spline coefficients, [component][(b) * (n + 2) + a] */
    double *coef[3];
    /* d^(p+q)/dphi1^p dphi2^q of a spline in cell units, times deriv_scale[p][q]
     * = 1 / (h1^p h2^q): the derivative in phi (set with region and n) */
    double deriv_scale[4][4];
    /* diagnostics of the solve */
    int cg_iterations[2];  /* rotation, translation */
    double cg_residual[2]; /* final relative residuals */
} gd_minpert_field_t;

/* Solve on `region` with n x n nodes.  budget (NULL = none) is checked
 * between rows of the connection samples and inside both conjugate-gradient
 * solves; progress is reported in phase "solve".  *out is malloc'd;
 * release with gd_minpert_free. */
gd_status_t gd_minpert_solve(const gd_model_t *model, const double (*region)[2], int n,
                             const gd_budget_t *budget, gd_minpert_field_t **out,
                             gd_error_t *err);
void gd_minpert_free(gd_minpert_field_t *field);

/* gd_beta_fn over a gd_minpert_field_t: beta and its partial derivatives up
 * to `order` (0..3) at phi inside the region. */
gd_status_t gd_minpert_beta(const void *field, const double phi[2], int order,
                            gd_beta_t *out, gd_error_t *err);

/* A GD_FRAME_CUSTOM frame reading `field` (which must outlive it). */
gd_frame_t gd_minpert_frame(const gd_minpert_field_t *field);

/* Byte blob of a field (little-endian host layout, with a magic header and
 * GD_MINPERT_VERSION) and back; from_blob validates sizes and finiteness. */
gd_status_t gd_minpert_to_blob(const gd_minpert_field_t *field, void **blob, size_t *len,
                               gd_error_t *err);
gd_status_t gd_minpert_from_blob(const void *blob, size_t len, gd_minpert_field_t **out,
                                 gd_error_t *err);

#endif
