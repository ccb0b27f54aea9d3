/* cbvi_cells (core internals): the area integral of eq. (surfint),
 * iint w(phi) DA'(phi) dphi1 dphi2, in the minimum-perturbation frame
 * (core/minpert.h), cell by cell of the frame's spline grid, where DA' is
 * smooth (derivation in core/cbvi_cells.c).  Used by core/displacement.c's
 * gd_displacement_area_integral; gd_displacement_area_integral_green is the
 * reference it is tested against. */
#ifndef GD_CBVI_CELLS_H
#define GD_CBVI_CELLS_H

#include "budget.h"
#include "connection.h"
#include "displacement.h"
#include "gait.h"
#include "gd_error.h"

/* 1 when the frame is a minimum-perturbation field (gd_minpert_frame) whose
 * grid step is at most max_step in both angles. */
int gd_cbvi_cells_applies(const gd_frame_t *frame, double max_step);

/* The winding-number-weighted integral of DA' (bracket +1) over the gait.
 * *applied = 0 (and GD_OK, integral untouched) when the gait leaves the
 * field's region: the caller's direct quadrature then reports the point
 * outside.  The budget is checked between rows of cells and by the
 * boundary quadrature. */
gd_status_t gd_cbvi_cells_area_integral(const gd_model_t *model, const gd_frame_t *frame,
                                        const gd_gait_t *gait, const gd_disp_tol_t *tol,
                                        const gd_budget_t *budget, double integral[3],
                                        int *applied, gd_error_t *err);

#endif
