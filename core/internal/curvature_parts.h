/* curvature_parts: DA from a middle-frame connection the caller has already
 * evaluated (core/curvature.c), for grids that evaluate the connection
 * themselves (core/height.c, through internal/conn_outer.h). */
#ifndef GD_INTERNAL_CURVATURE_PARTS_H
#define GD_INTERNAL_CURVATURE_PARTS_H

#include "curvature.h"

/* gd_curvature_eval(model, frame, phi, order, ...) given middle = the
 * middle-frame connection at phi to order + 1: the same operations, so the
 * same bits. */
gd_status_t gd_curvature_from_middle(const gd_model_t *model, const gd_frame_t *frame,
                                     const double phi[2], int order, const gd_conn_t *middle,
                                     gd_curv_t *out, gd_error_t *err);

#endif
