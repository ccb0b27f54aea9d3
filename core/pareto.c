/* pareto: the displacement-length front (see pareto.h).  The ends are the
 * two objectives' own optima of the symmetric family (efficiency: max x/L;
 * displacement: max x), the interior points the length-constrained maxima,
 * each warm-started from its neighbour toward longer loops, all with the
 * harmonic count of the longer end's converged optimum.  The fixed-length
 * PMP is seeded from the direct point with eta = (grad x . grad L) /
 * |grad L|^2, the KKT multiplier of the active constraint. */
#include "pareto.h"

#include <math.h>
#include <string.h>

#include "pmp_efficiency.h"

static void fill_point(const gd_direct_result_t *d, double max_length, gd_pareto_point_t *p)
{
    memset(p, 0, sizeof *p);
    p->max_length = max_length;
    p->x = fabs(d->eval.x);
    p->length = d->eval.length;
    p->efficiency = d->efficiency;
    p->phi1_0 = d->phi1_0;
    p->harmonics = d->harmonics;
    p->ncoeffs = gd_direct_ncoeffs(&d->rep);
    memcpy(p->coeffs, d->coeffs, sizeof p->coeffs);
    int nc = p->ncoeffs;
    double gl = 0, xl = 0;
    for (int m = 0; m < nc; m++) {
        gl += d->eval.dlength[m] * d->eval.dlength[m];
        xl += d->sign * d->eval.dx[m] * d->eval.dlength[m];
    }
    p->multiplier = gl > 0 ? xl / gl : NAN;
}

gd_status_t gd_pareto_front(const gd_model_t *model, const gd_pareto_req_t *req,
                            const gd_budget_t *budget, gd_pareto_result_t *res, gd_error_t *err)
{
    memset(res, 0, sizeof *res);
    if (req->count < 2 || req->count > GD_PARETO_MAX_COUNT)
        return gd_error_set(err, GD_EINVAL, "count", "count must be in [2, %d]",
                            GD_PARETO_MAX_COUNT);
    gd_budget_t quiet = gd_budget_quiet(budget);
    gd_direct_req_t q;
    gd_direct_req_default(&q);
    q.bound = req->bound;
    static gd_direct_result_t zero;
    gd_direct_result_t eff = zero, disp = zero, cur = zero;
    gd_status_t st = gd_direct_optimise(model, &q, &quiet, &eff, err);
    if (st != GD_OK)
        return st;
    gd_direct_req_t qd = q;
    qd.objective = GD_DIRECT_MAX_X;
    qd.sign = eff.sign;
    qd.start = eff.coeffs;
    qd.nstart = eff.harmonics;
    st = gd_direct_optimise(model, &qd, &quiet, &disp, err);
    if (st != GD_OK)
        return st;
    gd_budget_progress(budget, 0.3, "pareto");
    res->count = req->count;
    res->efficiency_optimum = eff.efficiency;
    res->efficiency_length = eff.eval.length;
    res->displacement_x = fabs(disp.eval.x);
    res->displacement_length = disp.eval.length;
    double l0 = eff.eval.length, l1 = disp.eval.length;
    int k = eff.harmonics > disp.harmonics ? eff.harmonics : disp.harmonics;
    cur = eff;
    fill_point(&eff, l0, &res->points[0]);
    fill_point(&disp, l1, &res->points[req->count - 1]);
    for (int i = 1; i < req->count - 1; i++) {
        double lmax = l0 + (l1 - l0) * i / (req->count - 1);
        gd_direct_req_t ql = q;
        ql.objective = GD_DIRECT_MAX_X_LENGTH;
        ql.max_length = lmax;
        ql.sign = eff.sign;
        ql.harmonics = k;
        ql.start = cur.coeffs;
        ql.nstart = cur.harmonics;
        gd_direct_result_t next = zero;
        st = gd_direct_optimise(model, &ql, &quiet, &next, err);
        if (st != GD_OK)
            return st;
        fill_point(&next, lmax, &res->points[i]);
        cur = next;
        gd_budget_progress(budget, 0.3 + 0.5 * i / (req->count - 1), "pareto");
    }
    res->monotone = 1;
    for (int i = 1; i < req->count; i++)
        if (!(res->points[i].x > res->points[i - 1].x) ||
            !(res->points[i].length > res->points[i - 1].length))
            res->monotone = 0;
    if (req->pmp_checks && req->count >= 4 && !(req->bound > 0 && disp.max_abs_phi >= req->bound)) {
        int idx[GD_PARETO_PMP_CHECKS] = {req->count / 3, (2 * req->count) / 3};
        if (idx[1] == idx[0])
            idx[1] = idx[0] + 1;
        for (int c = 0; c < GD_PARETO_PMP_CHECKS; c++) {
            const gd_pareto_point_t *p = &res->points[idx[c]];
            gd_direct_rep_t rep = {.family = GD_DIRECT_SYMMETRIC, .harmonics = p->harmonics,
                                   .nodes = GD_DIRECT_NODES_DEFAULT};
            gd_direct_eval_t ev;
            st = gd_direct_eval(model, &rep, p->coeffs, 0, &ev, err);
            if (st != GD_OK)
                return st;
            double phi[2], d[2];
            gd_direct_shape(&rep, p->coeffs, 0, phi, d);
            gd_pmpe_unknowns_t seed;
            gd_pmpe_result_t pr;
            st = gd_pmpe_seed(model, phi[0], d, ev.y_quarter, p->multiplier, eff.sign, &seed, err);
            if (st == GD_OK)
                st = gd_pmpe_solve_length(model, &seed, eff.sign, p->length, &quiet, &pr, err);
            if (st != GD_OK)
                return st;
            gd_pareto_check_t *ck = &res->checks[res->nchecks++];
            ck->index = idx[c];
            ck->multiplier = pr.solution.rho;
            ck->x_pmp = pr.x;
            ck->length_pmp = pr.length;
            ck->phi1_0_pmp = pr.solution.a;
            ck->x_rel_diff = fabs(pr.x - p->x) / p->x;
        }
    }
    gd_budget_progress(budget, 1.0, "pareto");
    return GD_OK;
}
