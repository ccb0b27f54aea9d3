/* height: the paper's height functions H_x, H_y, H_theta (section
 * "Height Functions and Displacement-Per-Cycle Maximizing Gaits"): the
 * components of the constraint curvature DA (core/curvature.h, the integrand
 * of eq. (surfint)) sampled on a rectangular grid of shape space, in any body
 * frame.  Values come from the exact derivatives of the connection, never
 * from finite differences of grid values. */
#ifndef GD_HEIGHT_H
#define GD_HEIGHT_H

#include <stddef.h>

#include "budget.h"
#include "connection.h"
#include "gd_error.h"

#define GD_HEIGHT_MAX_COUNT 1001   /* nodes per axis */
#define GD_HEIGHT_MIN_COUNT 2

typedef struct {
    double from, to;               /* from < to */
    int count;                     /* GD_HEIGHT_MIN_COUNT..GD_HEIGHT_MAX_COUNT */
} gd_axis_t;

/* Node i of an axis: from + i (to - from) / (count - 1). */
double gd_axis_node(const gd_axis_t *axis, int i);

enum { GD_HX = 0, GD_HY = 1, GD_HTHETA = 2 };

typedef struct {
    gd_axis_t axis[2];             /* phi1, phi2 */
    double *H[3];                  /* [component][j * axis[0].count + i], NULL if not asked */
} gd_height_grid_t;

/* Fill the components whose bit (1 << GD_HX etc.) is set in `components`.
 * budget (NULL = none) is checked before every grid row, where progress is
 * reported in phase "grid". */
gd_status_t gd_height_grid(const gd_model_t *model, const gd_frame_t *frame,
                           const gd_axis_t axis[2], unsigned components,
                           const gd_budget_t *budget, gd_height_grid_t *out, gd_error_t *err);
void gd_height_grid_free(gd_height_grid_t *grid);

/* One height component at a point with gradient and Hessian (order 0..2;
 * hess = {d11, d12, d22}); the shape of core/contour.h's gd_field_fn. */
typedef struct {
    const gd_model_t *model;
    const gd_frame_t *frame;
    int component;                 /* GD_HX, GD_HY, GD_HTHETA */
} gd_height_fn_t;

gd_status_t gd_height_point(const void *height_fn, const double phi[2], int order, double *value,
                            double grad[2], double hess[3], gd_error_t *err);

#endif
