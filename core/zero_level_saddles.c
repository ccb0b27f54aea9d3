/* zero_level_saddles: saddles of H_x in minimum-perturbation coordinates
 * (internal/zero_level_saddles.h).  The zero-level set of H_x (the paper's
 * loops whose enclosed H_x is extremal) changes topology exactly where a
 * saddle of H_x has the value 0: two branches of the level set meet at a
 * junction there and reconnect the other way.  So the continuation tracks
 * the saddles' values, not the level set.
 *
 * A saddle is found by Newton's method on grad H_x = 0 with the exact
 * Hessian (core/height.h, derivatives of the connection, not of grid
 * values), seeded at the nodes of a GD_ZL_SCAN_GRID grid whose neighbour
 * ring changes sign around them at least four times (a discrete saddle),
 * and kept when det(Hessian) < 0 inside the region. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "height.h"
#include "minpert.h"
#include "internal/zero_level_saddles.h"

#define NEWTON_MAX_ITER 30
#define GRAD_TOL 1e-10          /* |grad H_x|: converged */
#define SAME_SADDLE 1e-6        /* rad */
#define MARGIN_CELLS 1.0        /* saddles this many scan cells from the edge are dropped */

typedef struct {
    gd_minpert_field_t *field;
    gd_frame_t frame;
    gd_height_fn_t fn;
    gd_model_t model;
    double region[2][2];
} zl_frame_t;

static gd_status_t frame_open(const gd_model_t *model, const gd_budget_t *budget, zl_frame_t *f,
                              gd_error_t *err)
{
    memset(f, 0, sizeof *f);
    f->model = *model;
    double w = model->desc->default_half_width;
    f->region[0][0] = f->region[1][0] = -w;
    f->region[0][1] = f->region[1][1] = w;
    gd_status_t st = gd_minpert_solve(&f->model, (const double (*)[2])f->region,
                                      GD_ZL_FRAME_GRID, budget, &f->field, err);
    if (st != GD_OK)
        return st;
    f->frame = gd_minpert_frame(f->field);
    f->fn.model = &f->model;
    f->fn.frame = &f->frame;
    f->fn.component = GD_HX;
    return GD_OK;
}

static void frame_close(zl_frame_t *f) { gd_minpert_free(f->field); }

static int inside(const zl_frame_t *f, const double p[2])
{
    double cell = (f->region[0][1] - f->region[0][0]) / (GD_ZL_SCAN_GRID - 1);
    for (int k = 0; k < 2; k++)
        if (!(p[k] > f->region[k][0] + MARGIN_CELLS * cell &&
              p[k] < f->region[k][1] - MARGIN_CELLS * cell))
            return 0;
    return 1;
}

/* Newton on grad H = 0 from p0; *found when it ends at a saddle inside. */
static gd_status_t newton(const zl_frame_t *f, const double p0[2], gd_zl_saddle_t *out,
                          int *found, gd_error_t *err)
{
    double p[2] = {p0[0], p0[1]};
    *found = 0;
    for (int it = 0; it < NEWTON_MAX_ITER; it++) {
        double h, g[2], H[3];
        gd_error_t e;
        gd_error_init(&e);
        if (!inside(f, p))
            return GD_OK;
        gd_status_t st = gd_height_point(&f->fn, p, 2, &h, g, H, &e);
        if (st == GD_ENOMEM) {
            *err = e;
            return st;
        }
        if (st != GD_OK)
            return GD_OK;
        double det = H[0] * H[2] - H[1] * H[1];
        if (hypot(g[0], g[1]) < GRAD_TOL) {
            if (det < 0) {
                out->phi[0] = p[0];
                out->phi[1] = p[1];
                out->h = h;
                *found = 1;
            }
            return GD_OK;
        }
        if (!(fabs(det) > 0))
            return GD_OK;
        double d0 = (H[2] * g[0] - H[1] * g[1]) / det, d1 = (H[0] * g[1] - H[1] * g[0]) / det;
        /* a step longer than a few scan cells left the saddle's basin */
        double cell = (f->region[0][1] - f->region[0][0]) / (GD_ZL_SCAN_GRID - 1);
        double n = hypot(d0, d1);
        if (n > 4 * cell) {
            d0 *= 4 * cell / n;
            d1 *= 4 * cell / n;
        }
        p[0] -= d0;
        p[1] -= d1;
    }
    return GD_OK;
}

gd_status_t gd_zl_saddles(const gd_model_t *model, const gd_budget_t *budget,
                          gd_zl_saddles_t *out, gd_error_t *err)
{
    memset(out, 0, sizeof *out);
    zl_frame_t f;
    gd_status_t st = frame_open(model, budget, &f, err);
    if (st != GD_OK)
        return st;
    memcpy(out->region, f.region, sizeof out->region);
    gd_axis_t axis[2] = {{f.region[0][0], f.region[0][1], GD_ZL_SCAN_GRID},
                         {f.region[1][0], f.region[1][1], GD_ZL_SCAN_GRID}};
    gd_height_grid_t grid;
    st = gd_height_grid(&f.model, &f.frame, axis, 1u << GD_HX, budget, &grid, err);
    if (st != GD_OK) {
        frame_close(&f);
        return st;
    }
    const int n = GD_ZL_SCAN_GRID;
    const double *H = grid.H[GD_HX];
    static const int ring[8][2] = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
    for (int j = 1; j + 1 < n && st == GD_OK; j++)
        for (int i = 1; i + 1 < n && st == GD_OK; i++) {
            double c = H[j * n + i];
            int changes = 0;
            for (int k = 0; k < 8; k++) {
                double a = H[(j + ring[k][1]) * n + i + ring[k][0]] - c;
                double b = H[(j + ring[(k + 1) % 8][1]) * n + i + ring[(k + 1) % 8][0]] - c;
                changes += (a > 0) != (b > 0);
            }
            if (changes < 4)
                continue;
            double p0[2] = {gd_axis_node(&axis[0], i), gd_axis_node(&axis[1], j)};
            gd_zl_saddle_t s;
            int found;
            st = newton(&f, p0, &s, &found, err);
            if (st != GD_OK || !found)
                continue;
            int dup = 0;
            for (int q = 0; q < out->n; q++)
                dup |= hypot(out->s[q].phi[0] - s.phi[0], out->s[q].phi[1] - s.phi[1]) <
                       SAME_SADDLE;
            if (!dup && out->n < GD_ZL_MAX_SADDLES)
                out->s[out->n++] = s;
        }
    gd_height_grid_free(&grid);
    frame_close(&f);
    return st;
}

gd_status_t gd_zl_saddle_near(const gd_model_t *model, const double phi0[2],
                              const gd_budget_t *budget, gd_zl_saddle_t *out, int *found,
                              gd_error_t *err)
{
    zl_frame_t f;
    *found = 0;
    gd_status_t st = frame_open(model, budget, &f, err);
    if (st != GD_OK)
        return st;
    st = newton(&f, phi0, out, found, err);
    frame_close(&f);
    return st;
}
