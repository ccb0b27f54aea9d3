/* quadrature (core internals): globally adaptive Gauss-Kronrod (7/15) integration of a
 * 3-vector function over a list of pieces (QUADPACK's QAG strategy,
 * Piessens et al. 1983): every piece starts with its own interval(s), and
 * the interval with the largest error estimate is bisected until the summed
 * estimate is below max(atol, rtol * max_r |integral_r|).
 *
 * Pieces let a caller integrate a closed gait segment by segment (so no
 * Kronrod node ever straddles a kink) and read the integral over each piece
 * separately (cumulative arc lengths at chosen parameters).  The integrand
 * receives the piece index, which it maps to whatever it needs (a gait
 * segment for one-sided evaluation at knots). */
#ifndef GD_QUADRATURE_H
#define GD_QUADRATURE_H

#include <stddef.h>

#include "budget.h"
#include "gd_error.h"

/* Most intervals the bisection may add beyond the initial ones. */
#define GD_QUAD_MAX_INTERVALS 4000

typedef gd_status_t (*gd_quad_fn)(void *data, size_t piece, double s, double out[3],
                                  gd_error_t *err);

/* Integrate f over pieces [lo[p], hi[p]] (empty pieces are skipped), each
 * first split into `split` equal parts.  total: the sum; per_piece (may be
 * NULL): npieces integrals, per_piece[p] over piece p; err_est (may be
 * NULL): the final summed error estimate.  The budget is checked before
 * every bisection (GD_ELIMIT / GD_ECANCELLED); GD_ENOCONV when the interval
 * limit is reached first. */
gd_status_t gd_quad_gk_pieces(gd_quad_fn f, void *data, size_t npieces, const double *lo,
                              const double *hi, int split, double atol, double rtol,
                              const gd_budget_t *budget, double total[3], double (*per_piece)[3],
                              double *err_est, gd_error_t *err);

#endif
