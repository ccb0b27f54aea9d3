/* displacement_arcs: the exact reconstruction g' = g xi, xi = A(phi) phi'
 * (paper eqs. body_vel_connection, EOM3link) along a loop given as smooth
 * arcs with their own parametrisation, rather than as a gd_gait_t.
 *
 * A curve that comes from an integration (the PMP extremal's quarter, whose
 * only kinks are the junctions of its singular and on-bound arcs) is smooth
 * between those junctions; integrating it arc by arc restarts CVODE only
 * there, where a polyline through its points would restart at every vertex
 * and add its chord error.  The reconstruction is rate independent, so the
 * arcs' parameter (path length, say) needs no normalisation.  Same
 * integrator settings as gd_displacement_exact (core/displacement.c). */
#include <math.h>
#include <string.h>

#include "displacement.h"
#include "internal/ode.h"

typedef struct {
    const gd_model_t *model;
    const gd_frame_t *frame;
    const gd_disp_arc_t *arc;
    const gd_budget_t *budget;
    long conn_evals;
    gd_error_t *err;
    gd_status_t status;          /* first failure seen inside the RHS */
} arcs_rhs_t;

static int arcs_rhs(double t, const double *y, double *yd, void *user)
{
    arcs_rhs_t *d = user;
    if (d->status != GD_OK)
        return -1;
    if ((d->status = gd_budget_check(d->budget, "integration", d->err)) != GD_OK)
        return -1;
    double phi[2], dphi[2];
    d->arc->eval(d->arc->data, t, phi, dphi);
    gd_conn_t c;
    gd_status_t st = gd_connection_eval(d->model, d->frame, phi, 0, &c, d->err);
    d->conn_evals++;
    if (st != GD_OK) {
        d->status = st;
        return -1;
    }
    double xi[3];
    for (int r = 0; r < 3; r++)
        xi[r] = c.A[GD_D0][r][0] * dphi[0] + c.A[GD_D0][r][1] * dphi[1];
    double ct = cos(y[2]), sn = sin(y[2]);
    yd[0] = ct * xi[0] - sn * xi[1];
    yd[1] = sn * xi[0] + ct * xi[1];
    yd[2] = xi[2];
    for (int i = 0; i < 3; i++)
        if (!isfinite(yd[i])) {
            d->status = gd_error_set(d->err, GD_ESINGULAR, NULL,
                                     "body velocity is not finite at phi = (%.6g, %.6g)", phi[0],
                                     phi[1]);
            return -1;
        }
    return 0;
}

/* CVODE's fixed-point convergence factor, as in core/displacement.c (where
 * it was measured). */
#define ARCS_NONLIN_CONV_COEF 0.3

gd_status_t gd_displacement_exact_arcs(const gd_model_t *model, const gd_frame_t *frame,
                                       const gd_disp_arc_t *arcs, size_t narcs,
                                       const gd_disp_tol_t *tol_in, const gd_budget_t *budget,
                                       double g[3], gd_disp_stats_t *stats, gd_error_t *err)
{
    if (!arcs || narcs == 0)
        return gd_error_set(err, GD_EINVAL, "arcs", "no arcs to integrate");
    for (size_t k = 0; k < narcs; k++)
        if (!arcs[k].eval || !(arcs[k].t1 > arcs[k].t0) || !isfinite(arcs[k].t0) ||
            !isfinite(arcs[k].t1))
            return gd_error_set(err, GD_EINVAL, "arcs", "arc %zu needs t0 < t1 and a curve", k);
    gd_disp_tol_t tol;
    gd_disp_tol_effective(tol_in, &tol);
    /* each restart adds its own local error: sqrt(narcs) times less per arc,
     * as gd_displacement_exact asks of a gait's segments */
    double scale = narcs > 1 ? sqrt((double)narcs) : 1.0;
    double rtol = fmax(tol.rtol / scale, GD_DISP_RTOL_FLOOR);
    double atol = fmax(tol.atol / scale, GD_DISP_ATOL_FLOOR);
    arcs_rhs_t d = {model, frame, &arcs[0], budget, 0, err, GD_OK};
    const double identity[3] = {0, 0, 0};
    gd_ode_t *ode = NULL;
    gd_status_t st = gd_ode_new(&ode, 3, arcs_rhs, &d, err);
    if (st == GD_OK)
        st = gd_ode_start(ode, arcs[0].t0, identity, err);
    if (st == GD_OK)
        st = gd_ode_set_tolerances(ode, rtol, atol, err);
    if (st == GD_OK)
        st = gd_ode_set_nonlin_conv_coef(ode, ARCS_NONLIN_CONV_COEF, err);
    if (st != GD_OK)
        goto done;
    gd_ode_set_step_limit(ode, tol.max_steps);
    double *yv = gd_ode_state(ode);
    for (size_t k = 0; k < narcs; k++) {
        double t;
        gd_budget_progress(budget, (double)k / (double)narcs, "exact");
        d.arc = &arcs[k];
        if (gd_ode_steps_left(ode) == 0) {
            st = gd_error_set(err, GD_ELIMIT, NULL,
                              "integration step limit of %ld steps reached", tol.max_steps);
            goto done;
        }
        if ((k > 0 && (st = gd_ode_start(ode, arcs[k].t0, yv, err)) != GD_OK) ||
            (st = gd_ode_set_stop_time(ode, arcs[k].t1, err)) != GD_OK)
            goto done;
        if ((st = gd_ode_advance(ode, arcs[k].t1, &t, NULL, err)) != GD_OK) {
            if (d.status != GD_OK)
                st = d.status;
            goto done;
        }
    }
    gd_budget_progress(budget, 1.0, "exact");
    for (int i = 0; i < 3; i++) {
        if (!isfinite(yv[i])) {
            st = gd_error_set(err, GD_ENOCONV, NULL, "integration produced a non-finite value");
            goto done;
        }
        g[i] = yv[i];
    }
done:
    if (stats) {
        stats->steps = ode ? gd_ode_num_steps(ode) : 0;
        stats->rhs_evals = ode ? gd_ode_num_rhs_evals(ode) : 0;
        stats->connection_evals = d.conn_evals;
    }
    gd_ode_free(ode);
    return st;
}
