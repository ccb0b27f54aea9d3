/* bench_height: numbers only (make bench).  A 101 x 101 grid of all three
 * height functions in the middle frame; the minimum-perturbation field on
 * its default grid (41 x 41 on +-2.5) from cold; a cached repeat (the
 * field restored from its store blob, as api/frame.c does on a hit). */
#include <stdio.h>
#include <stdlib.h>

#include "height.h"
#include "minpert.h"
#include "roots.h"

static const gd_model_t purcell = {.kind = GD_MODEL_PURCELL, .links = {1, 1, 1},
                                   .drag_coefficient = 1, .drag_ratio = 2};

int main(void)
{
    gd_error_t err;
    gd_error_init(&err);
    gd_axis_t ax[2] = {{-2.5, 2.5, 101}, {-2.5, 2.5, 101}};
    enum { REPS = 5 };
    double best = 1e9;
    for (int r = 0; r < REPS; r++) {
        gd_height_grid_t g;
        double t0 = gd_monotonic_now();
        if (gd_height_grid(&purcell, NULL, ax, 7, 0, &g, &err) != GD_OK)
            return 1;
        double t = gd_monotonic_now() - t0;
        best = t < best ? t : best;
        gd_height_grid_free(&g);
    }
    printf("height_grid_101x101_3comp_middle_ms %.3f\n", 1e3 * best);

    double reg[2][2] = {{-2.5, 2.5}, {-2.5, 2.5}};
    gd_minpert_field_t *f = NULL;
    double t0 = gd_monotonic_now();
    if (gd_minpert_solve(&purcell, (const double (*)[2])reg, 41, 0, &f, &err) != GD_OK)
        return 1;
    printf("minpert_field_41_cold_ms %.3f\n", 1e3 * (gd_monotonic_now() - t0));
    void *blob;
    size_t len;
    if (gd_minpert_to_blob(f, &blob, &len, &err) != GD_OK)
        return 1;
    best = 1e9;
    for (int r = 0; r < REPS; r++) {
        gd_minpert_field_t *g = NULL;
        t0 = gd_monotonic_now();
        if (gd_minpert_from_blob(blob, len, &g, &err) != GD_OK)
            return 1;
        double t = gd_monotonic_now() - t0;
        best = t < best ? t : best;
        gd_minpert_free(g);
    }
    printf("minpert_field_41_cached_ms %.3f\n", 1e3 * best);
    printf("minpert_blob_bytes %zu\n", len);
    free(blob);
    gd_minpert_free(f);
    return 0;
}
