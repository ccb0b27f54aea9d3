/* roots: scalar root finding and 1-D minimisation (Brent), with a job budget.
 *
 * Used to refine sweep extrema and zero crossings beyond the amplitude grid
 * and by the PMP shooting.  Brent's methods (R. P. Brent, Algorithms for
 * Minimization without Derivatives, 1973, ch. 4 and 5): guaranteed
 * convergence of bisection with the speed of inverse quadratic / parabolic
 * interpolation when the function cooperates. */
#ifndef GD_ROOTS_H
#define GD_ROOTS_H

#include "budget.h"
#include "gd_error.h"

/* f(x) into *fx; a non-OK status (with err filled) aborts the search and is
 * returned as is.  data is the caller's. */
typedef gd_status_t (*gd_scalar_fn)(void *data, double x, double *fx, gd_error_t *err);

/* Root of f in [a, b]; f(a) and f(b) must have opposite signs (or one is 0),
 * else GD_EINVAL.  fa, fb: known values or NAN to evaluate.  Stops when the
 * bracket is below xtol (absolute, >= 4 eps |x| is enforced).  max_iter
 * exceeded -> GD_ELIMIT; the budget (NULL = none) is checked before every
 * iteration (GD_ELIMIT past its deadline, GD_ECANCELLED when cancelled);
 * it reports no progress.
 * root and froot may be NULL except root. */
gd_status_t gd_root_brent(gd_scalar_fn f, void *data, double a, double b, double fa, double fb,
                          double xtol, int max_iter, const gd_budget_t *budget,
                          double *root, double *froot, gd_error_t *err);

/* Minimum of f on [a, b] (a local minimum when f is not unimodal) to xtol
 * absolute in x.  Same limits as gd_root_brent.  To maximise, negate f. */
gd_status_t gd_minimize_brent(gd_scalar_fn f, void *data, double a, double b, double xtol,
                              int max_iter, const gd_budget_t *budget, double *xmin,
                              double *fmin, gd_error_t *err);

#endif
