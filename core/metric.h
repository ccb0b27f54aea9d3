/* metric: the metric on shape space, G(phi) = M_ss - M_bs^T M_bb^-1 M_bs.
 *
 * Both swimmers assemble M = sum_i J_i^T K_i J_i over (xi, phidot), with
 * J_i = [Ad(h_i^-1) | B_i] the link Jacobians (paper eq. jacobian, see
 * three_link.h) and K_i the model's link tensor.  With xi = A phidot and
 * A = -M_bb^-1 M_bs (paper eq. body_vel_connection) the quadratic form of
 * the whole body's motion is
 *     (A phidot, phidot)^T M (A phidot, phidot) = phidot^T G phidot,
 * the Schur complement of M_bb in M (2x2, symmetric positive definite when
 * M is).  For Purcell's swimmer phidot^T G phidot is the power dissipated
 * (each link's drag K_i v_i times its twist v_i); for the perfect fluid it is
 * twice the kinetic energy of the bodies and the fluid (K_i holds mass and
 * added mass).  What G means for a model is its gd_metric_meaning_t.
 *
 * G does not depend on the body frame: in a frame beta(phi) the body twist
 * is xi' = Ad(beta^-1) xi + Gamma phidot, Gamma_k = beta^-1 dbeta/dphi_k, so
 * with T = Ad(beta), V = T Gamma the link Jacobians become
 * J_i' = [Ad(h_i^-1) T | B_i - Ad(h_i^-1) V] and the blocks
 *     M'_bb = T^T M_bb T,  M'_bs = T^T (M_bs - M_bb V),
 *     M'_ss = M_ss - V^T M_bs - M_bs^T V + V^T M_bb V,
 * whose Schur complement is again G.  gd_metric_eval computes G from the
 * blocks of the requested frame (so a frame whose connection is wrong shows
 * up as a different G), and -M'_bb^-1 M'_bs is that frame's connection A'.
 *
 * Units: G carries the unit of K_i times length^2 (Purcell: c_t L^3 per
 * rad^2, a power per (rad/s)^2; perfect fluid: rho L^4, a moment of inertia). */
#ifndef GD_METRIC_H
#define GD_METRIC_H

#include "connection.h"
#include "gd_error.h"
#include "model.h"

/* What phidot^T G phidot is for a model (gd_metric_meaning_t of
 * core/model.h): its descriptor's metric_meaning. */
gd_metric_meaning_t gd_metric_meaning_of(const gd_model_t *model);

/* The blocks of M in a frame and their first partial derivatives:
 * [GD_D0 | GD_D1 | GD_D2][row][col]; order 0 fills index GD_D0 only. */
typedef struct {
    int order;
    double mbb[3][3][3];
    double mbs[3][3][2];
    double mss[3][2][2];
} gd_metric_blocks_t;

/* G and its first partial derivatives, [GD_D0 | GD_D1 | GD_D2][row][col]. */
typedef struct {
    int order;
    double G[3][2][2];
} gd_metric_t;

/* The blocks of M at phi in `frame` (NULL = middle), order 0 or 1. */
gd_status_t gd_metric_blocks(const gd_model_t *model, const gd_frame_t *frame,
                             const double phi[2], int order, gd_metric_blocks_t *out,
                             gd_error_t *err);

/* G(phi) and, at order 1, dG/dphi_k (exact: dG = dM_ss + dM_bs^T A + A^T dM_bs
 * + A^T dM_bb A with A = -M_bb^-1 M_bs, the derivative of the Schur
 * complement written so that it is symmetric and needs one solve; only a
 * descriptor's own shape-block terms, given as values, are differentiated
 * numerically).  M_ss is gd_model_shape_block's.  Fails
 * with GD_ESINGULAR when M_bb or G is not positive definite (a model whose
 * tensors are no dissipation or kinetic energy); the message names which. */
gd_status_t gd_metric_eval(const gd_model_t *model, const gd_frame_t *frame, const double phi[2],
                           int order, gd_metric_t *out, gd_error_t *err);

/* The Schur complement of given blocks (order 0 or 1), with the same
 * positive-definiteness checks; a_out (may be NULL) receives A = -M_bb^-1 M_bs. */
gd_status_t gd_metric_schur(const gd_metric_blocks_t *blocks, const double phi[2],
                            gd_metric_t *out, double a_out[3][2], gd_error_t *err);

#endif
