/* sweep: net displacement against amplitude for circle and square gait
 * families (the paper's Fig. 2), with the extrema and zero crossings of the
 * exact x refined beyond the amplitude grid, and the best member of a family
 * (used by PMP to compare its optimum with the best circle/square of each
 * direction).
 *
 * Family members: phi(s) = c + a u(s) (circle of radius a starting at angle
 * `phase`; square of half-width a starting at its first corner).  Extrema
 * are roots of dx/da (variational equation, gd_displacement_exact_da) found
 * by Brent to 1e-9 in amplitude (well within the 1e-6 asked), which avoids
 * the sqrt(2 delta / |x''|) ill-conditioning of minimising x itself; zero
 * crossings are roots of x by Brent to 1e-9. */
#ifndef GD_SWEEP_H
#define GD_SWEEP_H

#include <stddef.h>

#include "connection.h"
#include "displacement.h"
#include "gait.h"
#include "gd_error.h"

#define GD_SWEEP_MAX_COUNT      2000   /* amplitudes per sweep */
#define GD_SWEEP_AMPLITUDE_XTOL 1e-9   /* refinement tolerance in amplitude */

typedef enum { GD_FAMILY_CIRCLE = 0, GD_FAMILY_SQUARE = 1 } gd_family_t;

enum { GD_METHOD_EXACT = 1u, GD_METHOD_BVI = 2u, GD_METHOD_CBVI = 4u };

typedef struct {
    gd_family_t family;
    gd_direction_t direction;
    double center[2];
    double phase;            /* circles only (default pi/4 in the API) */
    double from, to;         /* amplitudes, 0 < from, to; from != to unless count == 1 */
    size_t count;            /* 1..GD_SWEEP_MAX_COUNT, evenly spaced, both ends included */
    unsigned methods;        /* GD_METHOD_* bits; extrema/zeros need exact (added if absent) */
    gd_disp_tol_t tol;
} gd_sweep_req_t;

typedef struct {
    double amplitude;
    double x;
    int kind;                /* -1 minimum, +1 maximum */
} gd_extremum_t;

typedef struct {
    size_t count;
    double *amplitude;       /* count */
    double *exact[3];        /* [x|y|theta][count], NULL when not asked */
    double *bvi[3];
    double *cbvi[3];
    size_t nextrema;
    gd_extremum_t *extrema;  /* in increasing amplitude */
    size_t nzeros;
    double *zeros;           /* amplitudes where exact x changes sign */
} gd_sweep_result_t;

/* Build member `amplitude` of a family. */
gd_status_t gd_family_gait(gd_family_t family, double amplitude, const double center[2],
                           double phase, gd_direction_t dir, gd_gait_t *gait, gd_error_t *err);

gd_status_t gd_sweep_run(const gd_model_t *model, const gd_frame_t *frame,
                         const gd_sweep_req_t *req, const gd_budget_t *budget,
                         gd_sweep_result_t *res, gd_error_t *err);
void gd_sweep_result_free(gd_sweep_result_t *res);

typedef struct {
    double amplitude;
    gd_direction_t direction;
    double g[3];             /* exact displacement of the best gait */
    int at_bound;            /* 1 when the best is at amp_max (no interior optimum) */
} gd_best_gait_t;

/* For each direction d (best[GD_DIR_CCW], best[GD_DIR_CW]; only those with
 * need[d] != 0, both when need is NULL): the centred (center given),
 * diagonal-start (circle phase pi/4; square first corner) member of `family`
 * with amplitude in (0, amp_max] that maximises sign * exact x (sign = +1 or
 * -1).  have[d] = 1 when one moves toward sign x at all, else 0 and best[d]
 * holds only its direction.  One scan of `grid` amplitudes (8..
 * GD_SWEEP_MAX_COUNT; 0 = 64) at a loose tolerance serves both directions;
 * every grid maximum is refined in its own direction by Brent on dx/da at
 * the requested tolerance, and every reported number is an exact
 * integration at that tolerance.  at_bound = 1 when sign * x still rises at
 * amp_max. */
gd_status_t gd_sweep_best_each(const gd_model_t *model, const gd_frame_t *frame,
                               gd_family_t family, const double center[2], double amp_max,
                               double sign, int grid, const int need[2], const gd_disp_tol_t *tol,
                               const gd_budget_t *budget, gd_best_gait_t best[2], int have[2],
                               gd_error_t *err);

/* The better of gd_sweep_best_each's two directions (GD_ENOCONV when no
 * member of either moves toward sign x). */
gd_status_t gd_sweep_best(const gd_model_t *model, const gd_frame_t *frame, gd_family_t family,
                          const double center[2], double amp_max, double sign, int grid,
                          const gd_disp_tol_t *tol, const gd_budget_t *budget,
                          gd_best_gait_t *out, gd_error_t *err);

#endif
