/* bench_height: numbers only (make bench).  A 101 x 101 grid of all three
 * height functions in the middle frame; the minimum-perturbation field on
 * its default grid (41 x 41 on +-2.5) from cold; a cached repeat (the
 * field restored from its store blob, as api/frame.c does on a hit), and
 * api_frame_resolve itself, cold and cached, over a one-slot store. */
#include <stdio.h>
#include <stdlib.h>

#include <string.h>

#include "frame.h"
#include "height.h"
#include "minpert.h"
#include "budget.h"

/* A one-slot in-process store standing in for the daemon's (memory first). */
typedef struct {
    char key[4096];
    void *data;
    size_t len;
} slot_t;

static int slot_get(void *store, const char *key, void **data, size_t *len)
{
    slot_t *s = store;
    if (!s->data || strcmp(s->key, key) != 0)
        return 0;
    *data = malloc(s->len);
    if (!*data)
        return 0;
    memcpy(*data, s->data, s->len);
    *len = s->len;
    return 1;
}

static void slot_put(void *store, const char *key, const void *data, size_t len)
{
    slot_t *s = store;
    free(s->data);
    s->data = malloc(len);
    if (!s->data)
        return;
    memcpy(s->data, data, len);
    s->len = len;
    snprintf(s->key, sizeof s->key, "%s", key);
}

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};

int main(void)
{
    gd_error_t err;
    gd_error_init(&err);
    gd_axis_t ax[2] = {{-2.5, 2.5, 101}, {-2.5, 2.5, 101}};
    enum { REPS = 5 };
    double best = 1e9;
    for (int r = 0; r < REPS; r++) {
        gd_height_grid_t g;
        double t0 = gd_clock_now();
        if (gd_height_grid(&purcell, NULL, ax, 7, NULL, &g, &err) != GD_OK)
            return 1;
        double t = gd_clock_now() - t0;
        best = t < best ? t : best;
        gd_height_grid_free(&g);
    }
    printf("height_grid_101x101_3comp_middle_ms %.3f\n", 1e3 * best);

    double reg[2][2] = {{-2.5, 2.5}, {-2.5, 2.5}};
    gd_minpert_field_t *f = NULL;
    double t0 = gd_clock_now();
    if (gd_minpert_solve(&purcell, (const double (*)[2])reg, 41, NULL, &f, &err) != GD_OK)
        return 1;
    printf("minpert_field_41_cold_ms %.3f\n", 1e3 * (gd_clock_now() - t0));
    void *blob;
    size_t len;
    if (gd_minpert_to_blob(f, &blob, &len, &err) != GD_OK)
        return 1;
    best = 1e9;
    for (int r = 0; r < REPS; r++) {
        gd_minpert_field_t *g = NULL;
        t0 = gd_clock_now();
        if (gd_minpert_from_blob(blob, len, &g, &err) != GD_OK)
            return 1;
        double t = gd_clock_now() - t0;
        best = t < best ? t : best;
        gd_minpert_free(g);
    }
    printf("minpert_field_41_cached_ms %.3f\n", 1e3 * best);
    printf("minpert_blob_bytes %zu\n", len);

    /* the api path: api_frame_resolve from cold (solve + store) and warm */
    slot_t slot = {{0}, NULL, 0};
    api_ctx_t ctx = {.store = &slot, .blob_get = slot_get, .blob_put = slot_put};
    api_frame_req_t req = {.name = API_FRAME_MINIMUM_PERTURBATION,
                           .region = {{-2.5, 2.5}, {-2.5, 2.5}}, .grid = 41};
    api_error_t aerr;
    api_error_init(&aerr);
    for (int r = 0; r < 2; r++) {
        api_frame_t fr;
        t0 = gd_clock_now();
        if (!api_frame_resolve(&req, &purcell, &ctx, &fr, &aerr))
            return 1;
        printf("api_frame_resolve_minpert_%s_ms %.3f\n", r == 0 ? "cold" : "cached",
               1e3 * (gd_clock_now() - t0));
        api_frame_release(&fr);
    }
    free(slot.data);
    free(blob);
    gd_minpert_free(f);
    return 0;
}
