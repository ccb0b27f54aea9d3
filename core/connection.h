/* connection: the public face of the swimmer physics.
 *
 * The local connection A(phi) maps shape velocity to body velocity,
 * xi = (v_x, v_y, omega) = +A(phi) phidot  (paper eq. body_vel_connection,
 * with NO minus sign; GeometricSystemPlotter's A carries the opposite sign).
 * Rows of A: x, y, theta.  Columns: phi1, phi2.
 * Conventions: phi1 = theta_middle - theta_rear, phi2 = theta_front - theta_middle;
 * the middle link's x axis points from the rear joint to the front joint.
 *
 * Everything here is a truncated 2-variable Taylor jet in (phi1, phi2): index
 * GD_D0 is the value and the other GD_D* indices are partial derivatives
 * (not Taylor coefficients: d2A/dphi1^2 is stored as is, without the 1/2). */
#ifndef GD_CONNECTION_H
#define GD_CONNECTION_H

#include "gd_error.h"
#include "model.h" /* gd_model_t, gd_model_validate */

/* Multi-index of partial derivatives, up to total order 3. */
enum {
    GD_D0 = 0,
    GD_D1, GD_D2,                 /* d/dphi1, d/dphi2 */
    GD_D11, GD_D12, GD_D22,       /* second */
    GD_D111, GD_D112, GD_D122, GD_D222, /* third */
    GD_NDERIV                     /* = 10 */
};
#define GD_MAX_ORDER 3
/* Number of multi-indices of total order <= order: 1, 3, 6, 10. */
#define GD_NDERIV_OF_ORDER(order) (((order) + 1) * ((order) + 2) / 2)

/* A frame is a shape-dependent SE(2) element beta(phi): the pose of the new
 * body frame in the middle-link frame (new pose h = g beta).  Closed-form
 * frames are built in; grid-based frames (minimum perturbation) supply a
 * function that returns beta and its partial derivatives. */
typedef enum { GD_FRAME_MIDDLE = 0, GD_FRAME_COM_MEAN = 1, GD_FRAME_CUSTOM = 2 } gd_frame_kind_t;

typedef struct {
    int order;                  /* highest derivative order filled */
    double b[GD_NDERIV][3];     /* [derivative index][x, y, theta] */
} gd_beta_t;

typedef gd_status_t (*gd_beta_fn)(const void *data, const double phi[2], int order,
                                  gd_beta_t *out, gd_error_t *err);

typedef struct {
    gd_frame_kind_t kind;
    gd_beta_fn beta_fn;         /* GD_FRAME_CUSTOM only */
    const void *beta_data;      /* GD_FRAME_CUSTOM only; owned by the caller */
    const char *name;           /* for messages, e.g. "minimum_perturbation" */
} gd_frame_t;

/* A(phi) and its partial derivatives up to `order`. */
typedef struct {
    int order;
    double A[GD_NDERIV][3][2];  /* [derivative index][row x,y,theta][col phi1,phi2] */
} gd_conn_t;

/* A and its derivatives up to `order` (0..GD_MAX_ORDER) at shape phi in frame
 * `frame` (NULL means middle).  Thread-safe, no allocation. */
gd_status_t gd_connection_eval(const gd_model_t *model, const gd_frame_t *frame,
                               const double phi[2], int order, gd_conn_t *out,
                               gd_error_t *err);

/* beta(phi) of a frame with derivatives up to `order` (middle: identity). */
gd_status_t gd_frame_beta(const gd_model_t *model, const gd_frame_t *frame,
                          const double phi[2], int order, gd_beta_t *out,
                          gd_error_t *err);

/* The generic frame change (h = g beta, xi = +A phidot):
 *   A' = Ad(beta^-1) A + (beta^-1 dbeta/dphi_k as a twist),
 * with derivatives up to `order`; beta must carry order + 1 (the second term
 * differentiates it once).  `a` is the middle-frame connection. */
gd_status_t gd_frame_transform(const gd_conn_t *a, const gd_beta_t *beta, int order,
                               gd_conn_t *out, gd_error_t *err);

#endif
