/* zero_level_saddles: the saddles of H_x in minimum-perturbation
 * coordinates (the paper's section "Explaining changes in optimal gaits
 * using geometric analysis": the junctions of the zero-level set of H_x are
 * where a saddle's value is 0), for the continuation's topology events
 * (core/continuation.c). */
#ifndef GD_ZERO_LEVEL_SADDLES_H
#define GD_ZERO_LEVEL_SADDLES_H

#include "budget.h"
#include "gd_error.h"
#include "model.h"

#define GD_ZL_MAX_SADDLES 32
#define GD_ZL_FRAME_GRID 41   /* the minimum-perturbation field's nodes (the API's default) */
#define GD_ZL_SCAN_GRID 61    /* H_x samples per axis to seed the saddle search */

typedef struct {
    double phi[2];
    double h;                 /* H_x there */
} gd_zl_saddle_t;

typedef struct {
    double region[2][2];      /* the model's default region [-w, w]^2 */
    gd_zl_saddle_t s[GD_ZL_MAX_SADDLES];
    int n;
} gd_zl_saddles_t;

/* Every saddle of H_x strictly inside the model's default region (the
 * frame of /v1/height-functions' default minimum_perturbation). */
gd_status_t gd_zl_saddles(const gd_model_t *model, const gd_budget_t *budget,
                          gd_zl_saddles_t *out, gd_error_t *err);
/* The saddle Newton's method reaches from phi0; *found 0 when it does not
 * converge to a saddle inside the region. */
gd_status_t gd_zl_saddle_near(const gd_model_t *model, const double phi0[2],
                              const gd_budget_t *budget, gd_zl_saddle_t *out, int *found,
                              gd_error_t *err);

#endif
