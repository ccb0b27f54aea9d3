/* pareto: the displacement-length front of symmetric gaits, max x under
 * L <= L0 for L0 from the efficiency optimum's metric length to the
 * displacement optimum's, by the direct method of core/gait_direct.h with
 * the length constraint, checked at interior points by the fixed-length PMP
 * of core/pmp_efficiency.h (eta, the multiplier of L <= L0, = dx/dL). */
#ifndef GD_PARETO_H
#define GD_PARETO_H

#include "budget.h"
#include "gait_direct.h"
#include "gd_error.h"
#include "model.h"

#define GD_PARETO_MAX_COUNT 64
#define GD_PARETO_PMP_CHECKS 2

typedef struct {
    int count;          /* >= 2 */
    double bound;       /* > 0: |phi_j| <= bound (direct only) */
    int pmp_checks;     /* check two interior points by the fixed-length PMP */
} gd_pareto_req_t;

typedef struct {
    double max_length, x, length, efficiency, phi1_0;
    double multiplier;  /* dx/dL at the point (the constraint's multiplier) */
    int harmonics, ncoeffs;
    double coeffs[GD_DIRECT_MAX_COEFFS];
} gd_pareto_point_t;

typedef struct {
    int index;
    double multiplier;  /* the PMP's eta */
    double x_pmp, length_pmp, phi1_0_pmp;
    double x_rel_diff;  /* |x_pmp - x_direct| / x_direct */
} gd_pareto_check_t;

typedef struct {
    int count;
    gd_pareto_point_t points[GD_PARETO_MAX_COUNT];
    int nchecks;
    gd_pareto_check_t checks[GD_PARETO_PMP_CHECKS];
    int monotone;       /* x and L strictly increase along the front */
    double efficiency_optimum, efficiency_length;
    double displacement_x, displacement_length;
} gd_pareto_result_t;

gd_status_t gd_pareto_front(const gd_model_t *model, const gd_pareto_req_t *req,
                            const gd_budget_t *budget, gd_pareto_result_t *res, gd_error_t *err);

#endif
