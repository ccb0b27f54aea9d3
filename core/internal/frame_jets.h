/* frame_jets (core internals of core/frame.c): body-frame changes as jets, shared by
 * connection.c and anyone who needs beta and its first derivatives to the
 * same order (the public API is gd_frame_beta / gd_frame_transform in
 * connection.h). */
#ifndef GD_FRAME_JETS_H
#define GD_FRAME_JETS_H

#include "connection.h"
#include "internal/jet.h"

/* beta = (x, y, theta) and db[k] = dbeta/dphi_k, all as jets exact to
 * `order`.  Closed-form frames reach order 3; a custom frame needs its
 * beta_fn to supply order + 1 (so at most order 2). */
/* The arguments every evaluation at a shape shares (connection, frame):
 * a derivative order in 0..GD_MAX_ORDER and a finite shape.  GD_EINVAL
 * naming "order" or "phi" otherwise. */
gd_status_t gd_eval_point_check(int order, const double phi[2], gd_error_t *err);

gd_status_t gd_frame_jets(const gd_model_t *model, const gd_frame_t *frame, const double phi[2],
                          int order, gd_jet_t b[3], gd_jet_t db[2][3], gd_error_t *err);

/* A' = Ad(beta^-1) A + beta^-1 dbeta/dphi_k on jets. */
void gd_frame_apply_jets(const gd_jet_t a[3][2], const gd_jet_t b[3], const gd_jet_t db[2][3],
                         int order, gd_jet_t out[3][2]);

/* The same at order 0 on doubles: b = beta, db[k] = dbeta/dphi_k. */
void gd_frame_apply(const double a[3][2], const double b[3], const double db[2][3],
                    double out[3][2]);

/* com_mean beta and its first derivatives on doubles (fast path). */
void gd_frame_com_mean(const double links[3], const double phi[2], double b[3], double db[2][3]);

#endif
