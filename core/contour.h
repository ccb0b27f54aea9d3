/* contour: zero-level curves of a height function and their junctions (the
 * paper's section "Height Functions and Displacement-Per-Cycle Maximizing
 * Gaits" and "Explaining changes in optimal gaits"): displacement-optimal
 * gaits follow the zero-level curves of H_x, and junctions -- saddles of H
 * with H ~ 0, where the zero set crosses itself -- are where PMP fails.
 *
 *  - marching squares on grid values, ambiguous (saddle) cells resolved by
 *    the asymptotic decider (the sign of the bilinear interpolant at its own
 *    saddle), so neighbouring cells always agree; segments are stitched
 *    through shared grid edges into maximal polylines, closed or ending on
 *    the grid boundary; vertices by linear interpolation, then (when the
 *    exact function is supplied) refined on their grid edge to the exact
 *    zero by a bracketing (Illinois) iteration;
 *  - junctions: Newton on grad H = 0 from every cell where both gradient
 *    components change sign (grid central differences), with the exact
 *    gradient and Hessian; saddles (eigenvalues of opposite sign) with
 *    |H| <= tolerance are kept;
 *  - loop integrals iint_inside H by cell quadrature: cells the polygon does
 *    not cross take the tensor 3-point Gauss rule (degree 5), cells it
 *    crosses are clipped to the polygon (Sutherland-Hodgman against the
 *    cell) and fan-triangulated with the 7-point degree-5 rule.  Error
 *    O(h^6) per unit area for smooth H with an exact polygon; a zero-level
 *    polygon adds O(h^4) because H vanishes on the true curve.  With the
 *    grid values at hand (zero-level loops) interior cells use a 4-point
 *    rule on them instead: O(h^4), no extra evaluations. */
#ifndef GD_CONTOUR_H
#define GD_CONTOUR_H

#include <stddef.h>

#include "budget.h"
#include "gd_error.h"
#include "height.h"

/* A scalar field with gradient and Hessian ({d11, d12, d22}), order 0..2. */
typedef gd_status_t (*gd_field_fn)(const void *data, const double phi[2], int order,
                                    double *value, double grad[2], double hess[3],
                                    gd_error_t *err);

typedef struct {
    double (*points)[2];    /* closed curves: counter-clockwise, first point not repeated */
    size_t npoints;
    int closed;
    int has_integral;       /* closed curves, when a function was given */
    double integral;        /* iint H over the enclosed region */
} gd_curve_t;

typedef struct {
    double phi[2];
    double value;           /* H at the saddle */
    double eig[2];          /* Hessian eigenvalues, ascending (eig[0] < 0 < eig[1]) */
} gd_junction_t;

typedef struct {
    gd_curve_t *curves;
    size_t ncurves;
    gd_junction_t *junctions;
    size_t njunctions;
    double junction_tol;    /* the absolute |H| tolerance used */
} gd_zero_set_t;

typedef struct {
    gd_field_fn fn;        /* exact H; NULL: linear vertices, no junctions, no integrals */
    const void *data;
    double junction_tol;    /* absolute; < 0: GD_JUNCTION_TOL_REL * max |grid value| */
    /* checked while tracing, locating junctions and integrating loops;
     * progress in phase "zero_level".  NULL = none. */
    const gd_budget_t *budget;
} gd_contour_opts_t;

#define GD_JUNCTION_TOL_REL 0.05

/* Zero set of F (grid values on axis[0] x axis[1], F[j * nx + i]). */
gd_status_t gd_zero_level(const double *F, const gd_axis_t axis[2], const gd_contour_opts_t *opts,
                          gd_zero_set_t *out, gd_error_t *err);
void gd_zero_set_free(gd_zero_set_t *z);

/* iint w(phi) f(phi) over the plane, w the winding number of the closed
 * polygon pts[0..n-1] (counter-clockwise +1), using the cells of
 * axis[0] x axis[1] each split into subdiv x subdiv (the polygon must lie
 * inside the axes' rectangle).  F: optional exact values of f at the nodes
 * (F[j * nx + i], subdiv 1 only); cells the polygon does not cross and that
 * have a full 4 x 4 node neighbourhood then use the tensor 4-point rule
 * (-1, 13, 13, -1)/24 on those values (exact for bicubics, O(h^4)) instead
 * of 9 evaluations of f. */
gd_status_t gd_loop_integral(const double (*pts)[2], size_t n, const gd_axis_t axis[2],
                             int subdiv, const double *F, gd_field_fn fn, const void *data,
                             const gd_budget_t *budget, double *integral, gd_error_t *err);

/* Signed area of a closed polygon (counter-clockwise positive). */
double gd_polygon_area(const double (*pts)[2], size_t n);

#endif
