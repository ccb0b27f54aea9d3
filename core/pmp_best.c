/* pmp_best: the comparison of a PMP optimal gait (paper section
 * "Maximum-displacement gaits for three-link swimmers") with the best
 * centred circle and the best centred square of the same direction, and
 * their byte form for a caller that keeps them.
 *
 * The best members depend on the model, the amplitude limit (the bound, or
 * the larger of the default search end and the search's upper end), the
 * directions asked for and the displacement tolerances, never on the
 * shooting: computed once per such key they can be handed back to later
 * requests (gd_pmp_best_attach), so those pay only for the shooting.
 *
 * A centred circle started at phase pi/4 and a centred square started at
 * its corner (a, a) are symmetric loops in the sense of the assembly in
 * pmp_solve.c, so each moves by a pure translation (x, 0, 0) and the
 * clockwise member, the same curve backwards, by its inverse (measured:
 * x_cw + x_ccw ~ 5e-11, the integrator's noise): one scan brackets the best
 * member of both directions (gd_sweep_best_each, core/sweep.h). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "pmp.h"

#define BEST_GRID 16          /* x(a) extrema are ~1 rad apart: >= 4 points between */

double gd_pmp_best_limit(const gd_pmp_req_t *req)
{
    /* the families are searched over the default range at least */
    return req->bound > 0 ? req->bound : fmax(GD_PMP_DEFAULT_PHI1_0_HI, req->phi1_0[1]);
}

void gd_pmp_best_needed(const gd_pmp_result_t *res, int need[2])
{
    need[0] = need[1] = 0;
    for (size_t i = 0; i < res->nsolutions; i++)
        need[res->solutions[i].direction] = 1;
}

gd_status_t gd_pmp_best_compute(const gd_model_t *model, const gd_pmp_req_t *req,
                                const int need[2], const gd_budget_t *budget,
                                gd_pmp_best_t best[2], gd_error_t *err)
{
    memset(best, 0, 2 * sizeof *best);
    double amp_max = gd_pmp_best_limit(req);
    const double center[2] = {0, 0};
    gd_budget_t quiet = gd_budget_quiet(budget);
    gd_status_t st = GD_OK;
    for (int f = 0; f < 2 && st == GD_OK; f++) {
        gd_family_t fam = f ? GD_FAMILY_SQUARE : GD_FAMILY_CIRCLE;
        gd_best_gait_t b[2];
        int have[2] = {0, 0};
        gd_budget_progress(budget, 0.5 * f, "compare");
        st = gd_sweep_best_each(model, NULL, fam, center, amp_max, 1.0, BEST_GRID, need,
                                &req->disp_tol, &quiet, b, have, err);
        for (int d = 0; d < 2 && st == GD_OK; d++) {
            if (!need[d])
                continue;
            *(f ? &best[d].square : &best[d].circle) = b[d];
            *(f ? &best[d].have_square : &best[d].have_circle) = have[d];
        }
    }
    for (int d = 0; d < 2; d++) {
        best[d].direction = (gd_direction_t)d;
        best[d].valid = need[d] && st == GD_OK;
    }
    gd_budget_progress(budget, 1.0, "compare");
    return st;
}

void gd_pmp_best_attach(gd_pmp_result_t *res, const gd_pmp_best_t best[2])
{
    for (int d = 0; d < 2; d++)
        res->best[d] = best[d];
    for (size_t i = 0; i < res->nsolutions; i++) {
        int d = (int)res->solutions[i].direction;
        res->solutions[i].best_index = best[d].valid ? d : -1;
    }
}

/* ---- byte form: a magic, the version, then per direction 15 doubles
 * (valid, have_circle, have_square, and amplitude, direction, g[3],
 * at_bound of the circle and of the square), host layout ---- */

#define BEST_MAGIC 0x42504447u /* "GDPB" */
#define BEST_DOUBLES 15

typedef struct {
    uint32_t magic, version;
} best_header_t;

static void put_gait(double *v, const gd_best_gait_t *b)
{
    v[0] = b->amplitude;
    v[1] = (double)b->direction;
    v[2] = b->g[0];
    v[3] = b->g[1];
    v[4] = b->g[2];
    v[5] = b->at_bound;
}

static int get_flag(double v, int *out)
{
    if (v != 0 && v != 1)
        return 0;
    *out = (int)v;
    return 1;
}

static int get_gait(const double *v, gd_best_gait_t *b)
{
    int dir;
    for (int i = 0; i < 6; i++)
        if (!isfinite(v[i]))
            return 0;
    if (!get_flag(v[1], &dir) || !get_flag(v[5], &b->at_bound))
        return 0;
    b->amplitude = v[0];
    b->direction = (gd_direction_t)dir;
    memcpy(b->g, v + 2, sizeof b->g);
    return 1;
}

gd_status_t gd_pmp_best_to_blob(const gd_pmp_best_t best[2], void **blob, size_t *len,
                                gd_error_t *err)
{
    size_t L = sizeof(best_header_t) + 2 * BEST_DOUBLES * sizeof(double);
    unsigned char *p = malloc(L);
    *blob = NULL;
    *len = 0;
    if (!p)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    best_header_t h = {BEST_MAGIC, GD_PMP_BEST_VERSION};
    double v[2 * BEST_DOUBLES];
    for (int d = 0; d < 2; d++) {
        double *w = v + d * BEST_DOUBLES;
        w[0] = best[d].valid;
        w[1] = best[d].have_circle;
        w[2] = best[d].have_square;
        put_gait(w + 3, &best[d].circle);
        put_gait(w + 9, &best[d].square);
    }
    memcpy(p, &h, sizeof h);
    memcpy(p + sizeof h, v, sizeof v);
    *blob = p;
    *len = L;
    return GD_OK;
}

gd_status_t gd_pmp_best_from_blob(const void *blob, size_t len, gd_pmp_best_t best[2],
                                  gd_error_t *err)
{
    best_header_t h;
    double v[2 * BEST_DOUBLES];
    if (!blob || len != sizeof h + sizeof v)
        return gd_error_set(err, GD_EINVAL, "blob", "not a best-gaits blob (size %zu)", len);
    memcpy(&h, blob, sizeof h);
    if (h.magic != BEST_MAGIC || h.version != GD_PMP_BEST_VERSION)
        return gd_error_set(err, GD_EINVAL, "blob", "best-gaits blob of another version");
    memcpy(v, (const unsigned char *)blob + sizeof h, sizeof v);
    gd_pmp_best_t b[2];
    memset(b, 0, sizeof b);
    for (int d = 0; d < 2; d++) {
        const double *w = v + d * BEST_DOUBLES;
        if (!get_flag(w[0], &b[d].valid) || !get_flag(w[1], &b[d].have_circle) ||
            !get_flag(w[2], &b[d].have_square) || !get_gait(w + 3, &b[d].circle) ||
            !get_gait(w + 9, &b[d].square))
            return gd_error_set(err, GD_EINVAL, "blob", "damaged best-gaits blob");
        b[d].direction = (gd_direction_t)d;
    }
    memcpy(best, b, sizeof b);
    return GD_OK;
}
