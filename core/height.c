/* height: grids of the height functions H = DA (core/height.h; the paper's
 * eq. (surfint) integrand), all components from one curvature evaluation per
 * node so a three-component grid costs the same as one. */
#include "height.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "curvature.h"
#include "internal/conn_outer.h"
#include "internal/curvature_parts.h"
#include "internal/sparse.h"
#include "internal/three_link.h"

double gd_axis_node(const gd_axis_t *a, int i)
{
    if (i == a->count - 1)
        return a->to;
    return a->from + (a->to - a->from) * (double)i / (double)(a->count - 1);
}

static gd_status_t check_axis(const gd_axis_t *a, const char *field, gd_error_t *err)
{
    if (!isfinite(a->from) || !isfinite(a->to) || !(a->to > a->from))
        return gd_error_set(err, GD_EINVAL, field, "axis must satisfy from < to (finite)");
    if (a->count < GD_HEIGHT_MIN_COUNT || a->count > GD_HEIGHT_MAX_COUNT)
        return gd_error_set(err, GD_EINVAL, field, "count must be %d..%d", GD_HEIGHT_MIN_COUNT,
                            GD_HEIGHT_MAX_COUNT);
    return GD_OK;
}

void gd_height_grid_free(gd_height_grid_t *g)
{
    if (!g)
        return;
    for (int c = 0; c < 3; c++) {
        free(g->H[c]);
        g->H[c] = NULL;
    }
}

/* gd_curvature_from_middle's finiteness check of DA at phi */
static gd_status_t da_finite(const double H[3], const double phi[2], gd_error_t *err)
{
    for (int c = 0; c < 3; c++)
        if (!isfinite(H[c]))
            return gd_error_set(err, GD_ESINGULAR, NULL, "curvature is not finite at (%.6g, %.6g)",
                                phi[0], phi[1]);
    return GD_OK;
}

/* DA at one node from the outer links' parts at its phi1 and phi2: the
 * connection's curl solve, then DA (in the middle frame gd_curvature_from_middle's
 * arithmetic inline, in any other through it and its frame change). */
static gd_status_t height_node(const gd_model_t *model, const gd_frame_t *frame, int middle,
                               const double k[3][3], const gd_outer_jet_t *rear,
                               const gd_outer_jet_t *front, const double phi[2], double H[3],
                               gd_error_t *err)
{
    gd_conn_t conn;
    conn.order = 1;
    gd_status_t st = gd_connection_middle_curl(model, k, rear, front, phi, conn.A, err);
    if (st != GD_OK)
        return st;
    if (middle) {
        gd_curvature_da_value(conn.A, 1.0, H);
        return da_finite(H, phi, err);
    }
    gd_curv_t cv;
    st = gd_curvature_from_middle(model, frame, phi, 0, &conn, &cv, err);
    memcpy(H, cv.H, 3 * sizeof *H);
    return st;
}

gd_status_t gd_height_grid(const gd_model_t *model, const gd_frame_t *frame,
                           const gd_axis_t axis[2], unsigned components,
                           const gd_budget_t *budget, gd_height_grid_t *out, gd_error_t *err)
{
    memset(out, 0, sizeof *out);
    gd_status_t st = check_axis(&axis[0], "axis/phi1", err);
    if (st == GD_OK)
        st = check_axis(&axis[1], "axis/phi2", err);
    if (st == GD_OK && (components & 7u) == 0)
        st = gd_error_set(err, GD_EINVAL, "components", "no height component requested");
    if (st != GD_OK)
        return st;
    out->axis[0] = axis[0];
    out->axis[1] = axis[1];
    size_t nx = (size_t)axis[0].count, ny = (size_t)axis[1].count;
    for (int c = 0; c < 3; c++)
        if (components & (1u << c)) {
            out->H[c] = malloc(nx * ny * sizeof(double));
            if (!out->H[c]) {
                gd_height_grid_free(out);
                return gd_error_set(err, GD_ENOMEM, "grid", "out of memory for a %zu x %zu grid",
                                    nx, ny);
            }
        }
    /* The connection's outer-link parts depend on one joint angle each
     * (internal/conn_outer.h): tabulated once per axis node, so a node of
     * the plane costs one LU and the four solves of A and the two partials
     * DA needs (the curl's), then DA. */
    if ((st = gd_model_validate(model, err)) != GD_OK) {
        gd_height_grid_free(out);
        return st;
    }
    double k[3][3];
    gd_model_tensors(model, k);
    gd_outer_jet_t *rear = malloc(nx * sizeof *rear), *front = malloc(ny * sizeof *front);
    double *phi1 = malloc(nx * sizeof *phi1);
    if (!rear || !front || !phi1) {
        free(rear);
        free(front);
        free(phi1);
        gd_height_grid_free(out);
        return gd_error_set(err, GD_ENOMEM, "grid", "out of memory for a %zu x %zu grid", nx, ny);
    }
    for (size_t i = 0; i < nx; i++) {
        phi1[i] = gd_axis_node(&axis[0], (int)i);
        gd_connection_outer_jet(model, k, GD_LINK_REAR, phi1[i], 1, &rear[i]);
    }
    for (size_t j = 0; j < ny; j++)
        gd_connection_outer_jet(model, k, GD_LINK_FRONT, gd_axis_node(&axis[1], (int)j), 1,
                                &front[j]);
    /* DA in the middle frame needs no frame change (gd_curvature_from_middle);
     * its nodes go in pairs (gd_connection_middle_curl2), the last of an
     * odd row and any pair with a singular node one by one */
    const int middle = !frame || frame->kind == GD_FRAME_MIDDLE;
    for (size_t j = 0; j < ny && st == GD_OK; j++) {
        if ((st = gd_budget_check(budget, "computing height functions", err)) != GD_OK)
            break;
        gd_budget_progress(budget, (double)j / (double)ny, "grid");
        const double phi2 = gd_axis_node(&axis[1], (int)j);
        for (size_t i = 0; i < nx && st == GD_OK;) {
            double H[2][3];
            size_t n = 1;
            if (middle && i + 1 < nx) {
                const gd_outer_jet_t *const pair[2] = {&rear[i], &rear[i + 1]};
                double a[2][GD_NDERIV][3][2];
                if (gd_connection_middle_curl2(k, pair, &front[j], a) == 0) {
                    gd_curvature_da_value(a[0], 1.0, H[0]);
                    gd_curvature_da_value(a[1], 1.0, H[1]);
                    n = 2;
                }
            }
            for (size_t s = 0; s < n && st == GD_OK; s++) {
                const double phi[2] = {phi1[i + s], phi2};
                if (n == 1)
                    st = height_node(model, frame, middle, k, &rear[i], &front[j], phi, H[0], err);
                else
                    st = da_finite(H[s], phi, err);
                if (st == GD_OK)
                    for (int c = 0; c < 3; c++)
                        if (out->H[c])
                            out->H[c][j * nx + i + s] = H[s][c];
            }
            i += n;
        }
    }
    free(rear);
    free(front);
    free(phi1);
    if (st != GD_OK)
        gd_height_grid_free(out);
    else
        gd_budget_progress(budget, 1.0, "grid");
    return st;
}

gd_status_t gd_height_point(const void *data, const double phi[2], int order, double *value,
                            double grad[2], double hess[3], gd_error_t *err)
{
    const gd_height_fn_t *h = data;
    if (order < 0 || order > 2 || h->component < 0 || h->component > 2)
        return gd_error_set(err, GD_EINVAL, NULL, "height point: bad order or component");
    gd_curv_t cv;
    gd_status_t st = gd_curvature_eval(h->model, h->frame, phi, order, &cv, err);
    if (st != GD_OK)
        return st;
    int c = h->component;
    *value = cv.H[c];
    if (order >= 1 && grad) {
        grad[0] = cv.grad[c][0];
        grad[1] = cv.grad[c][1];
    }
    if (order >= 2 && hess)
        for (int k = 0; k < 3; k++)
            hess[k] = cv.hess[c][k];
    return GD_OK;
}
