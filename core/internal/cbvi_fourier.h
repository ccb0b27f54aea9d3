/* cbvi_fourier (core internals): the area integral of eq. (surfint),
 * iint w(phi) DA(phi) dphi1 dphi2, from the Fourier series of the constraint
 * curvature on the torus of joint angles, at a cost that does not grow with
 * the loop's size (derivation in core/cbvi_fourier.c).  Used by
 * core/displacement.c's gd_displacement_area_integral in the frames where
 * DA has that form (middle, com_mean); every other case is the caller's. */
#ifndef GD_CBVI_FOURIER_H
#define GD_CBVI_FOURIER_H

#include "budget.h"
#include "connection.h"
#include "displacement.h"
#include "gait.h"
#include "gd_error.h"

/* Largest Fourier grid per joint angle (the samples cost about 1.2 us
 * (middle) to 1.7 us (com_mean) each: 128 x 128 is 20 to 28 ms). */
#define GD_CBVI_FOURIER_MAX_N 128

/* Most (point x mode) products a smooth gait's boundary sum (or a
 * polyline's segment x mode terms) may take: measured about 25 ms of CPU at
 * this limit, a spline heptagon of amplitude 1; amplitude 3 is over it. */
#define GD_CBVI_FOURIER_MAX_WORK 8e6

/* 1 when the frame's DA is 2 pi periodic up to a rotation linear in phi
 * (the middle and com_mean frames), so the method applies. */
int gd_cbvi_fourier_applies(const gd_frame_t *frame);

/* The winding-number-weighted integral of DA (bracket +1 only) over the
 * gait, error below about max(atol, rtol max_r |I_r|).  GD_OK: integral
 * set.  GD_ENOCONV: the model's DA is not resolved by
 * GD_CBVI_FOURIER_MAX_N^2 modes to that tolerance (err says so; the caller
 * may try another method).  GD_ELIMIT: the gait's boundary sum would
 * exceed GD_CBVI_FOURIER_MAX_WORK (or the budget's deadline passed).
 * The budget is checked between sample rows and boundary pieces. */
gd_status_t gd_cbvi_fourier_area_integral(const gd_model_t *model, const gd_frame_t *frame,
                                          const gd_gait_t *gait, const gd_disp_tol_t *tol,
                                          const gd_budget_t *budget, double integral[3],
                                          int *modes_per_axis, gd_error_t *err);

#endif
