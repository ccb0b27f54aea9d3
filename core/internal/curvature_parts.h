/* curvature_parts: DA from a middle-frame connection the caller has already
 * evaluated (core/curvature.c), for grids that evaluate the connection
 * themselves (core/height.c, through internal/conn_outer.h). */
#ifndef GD_INTERNAL_CURVATURE_PARTS_H
#define GD_INTERNAL_CURVATURE_PARTS_H

#include <math.h>

#include "curvature.h"

/* DA at order 0 from the middle-frame A (index GD_D0) and the curl's two
 * partials, dA2/dphi1 (GD_D1, column 1) and dA1/dphi2 (GD_D2, column 0),
 * the bracket weighted by bracket_sign: the value parts of curvature.c's
 * jet arithmetic, operation for operation (pj_add's a + sb b, pj_mul's
 * a b, the bracket's zero theta row).  curvature.c computes DA at order 0
 * with this, and so does a grid that evaluates the connection itself
 * (core/height.c), so both give the same bits. */
static inline void gd_curvature_da_value(const double a[GD_NDERIV][3][2], double bracket_sign,
                                         double da[3])
{
    const double (*A)[2] = a[GD_D0];
    double br[3] = {A[1][0] * A[2][1] + -1.0 * (A[2][0] * A[1][1]),
                    A[2][0] * A[0][1] + -1.0 * (A[0][0] * A[2][1]), 0};
    #pragma GCC unroll 3
    for (int r = 0; r < 3; r++) {
        /* row-wise curl: dA2/dphi1 - dA1/dphi2 */
        double curl = a[GD_D1][r][1] + -1.0 * a[GD_D2][r][0];
        da[r] = curl + bracket_sign * br[r];
    }
}

/* DA' = Ad(beta^-1) DA at order 0 from the middle frame's DA and beta's
 * value (x, y, theta): R(theta)^T (DA_xy - DA_th (beta_y, -beta_x)), DA_th
 * (the gauge covariance of the curvature, see curvature.c), the value
 * parts of curvature.c's jet arithmetic operation for operation. */
static inline void gd_curvature_ad_value(const double da[3], const double beta0[3], double H[3])
{
    double px = beta0[0], py = beta0[1], th = beta0[2];
    double c = cos(th), s = sin(th);
    double wx = da[0] + -1.0 * (da[2] * py);
    double wy = da[1] + 1.0 * (da[2] * px);
    H[0] = c * wx + 1.0 * (s * wy);
    H[1] = c * wy + -1.0 * (s * wx);
    H[2] = da[2];
}

/* gd_curvature_eval(model, frame, phi, order, ...) given middle = the
 * middle-frame connection at phi to order + 1: the same operations, so the
 * same bits. */
gd_status_t gd_curvature_from_middle(const gd_model_t *model, const gd_frame_t *frame,
                                     const double phi[2], int order, const gd_conn_t *middle,
                                     gd_curv_t *out, gd_error_t *err);

#endif
