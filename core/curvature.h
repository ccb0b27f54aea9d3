/* curvature: the constraint curvature DA of the local connection (the
 * integrand of the paper's eq. (surfint), whose components are the height
 * functions H_x, H_y, H_theta) at a shape, in any body frame, with its first
 * and second partial derivatives.
 *
 * Sign: with xi = +A(phi) phidot and g' = g xi, the Magnus expansion of a
 * small counter-clockwise loop gives the net displacement exponent
 *     Omega = iint (dA + [A1, A2]) dphi1 dphi2 + higher order,
 * dA = dA2/dphi1 - dA1/dphi2 (row-wise curl), A1, A2 the columns of A and
 * [a, b] = (a_y b_th - a_th b_y, a_th b_x - a_x b_th, 0) the se(2) matrix
 * commutator (the bracket the paper prints).  The paper's DA = dA - [A1, A2]
 * is this for the opposite sign of A: with A_p = -A (xi = -A_p phidot),
 * dA_p - [A1_p, A2_p] = -(dA + [A1, A2]), the overall minus being the one
 * in xi = -A_p phidot.
 * In a frame beta(phi): DA' = Ad(beta^-1) DA_middle (no beta derivative
 * enters), so the theta component is frame independent. */
#ifndef GD_CURVATURE_H
#define GD_CURVATURE_H

#include "connection.h"
#include "gd_error.h"

/* Highest derivative order of DA offered (needs A to order 3, beta to 2). */
#define GD_CURV_MAX_ORDER 2

typedef struct {
    int order;               /* highest derivative order filled, 0..2 */
    double H[3];             /* DA = (H_x, H_y, H_theta) */
    double grad[3][2];       /* [component][d/dphi1, d/dphi2] */
    double hess[3][3];       /* [component][d11, d12, d22] */
} gd_curv_t;

/* DA and its derivatives up to `order` at phi in `frame` (NULL = middle). */
gd_status_t gd_curvature_eval(const gd_model_t *model, const gd_frame_t *frame,
                              const double phi[2], int order, gd_curv_t *out, gd_error_t *err);

/* The same with the bracket scaled by bracket_sign: +1 is DA (above), 0 is
 * the exterior derivative dA' alone, -1 the paper's printed form applied to
 * our A (wrong for xi = +A phidot; offered so tests can measure the
 * difference).  Only +1 is covariant; other weights are computed from the
 * frame's own connection A' (needs A' to order+1 <= 3).  gd_curvature_eval(...) == gd_curvature_eval_signed(..., +1, ...). */
gd_status_t gd_curvature_eval_signed(const gd_model_t *model, const gd_frame_t *frame,
                                     const double phi[2], int order, double bracket_sign,
                                     gd_curv_t *out, gd_error_t *err);

/* se(2) bracket [a, b] as above. */
void gd_se2_bracket(const double a[3], const double b[3], double out[3]);

#endif
