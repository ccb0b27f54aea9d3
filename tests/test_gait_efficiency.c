/* test_gait_efficiency: efficiency-optimal gaits by the direct method
 * (core/gait_direct.h), the PMP shooting (core/pmp_efficiency.h) and the
 * displacement-length front (core/pareto.h).
 *
 * Independent checks:
 * - the adjoint gradient of x, theta(2 pi) and L against central
 *   differences of the same objective (step 1e-6: truncation ~1e-12,
 *   rounding ~1e-10 of values of order 1, so 1e-7 relative is safe);
 * - the spectral objective against core/displacement.h's exact CVODE
 *   reconstruction and core/costs.h's adaptive length of the same loop as a
 *   4000-vertex spline polyline (spline error h^4 ~ 6e-12 relative);
 * - the PMP costate equations against central differences of the
 *   Hamiltonian H(z, u) at fixed u (lambda_k dot = -dH/dphi_k,
 *   lambda3 dot = -dH/dtheta, phi dot = dH/dlambda_phi);
 * - PMP and direct agree to 1e-6 in efficiency and 1e-5 in phi1(0)
 *   (the agreement the README documents; measured: 6e-11 and 1.2e-8 for Purcell);
 * - the optimum beats the best circle (the K = 1 family) and the
 *   displacement optimum of the family, symmetric and asymmetric
 *   zero-rotation perturbations lower it, and the general family's optimum
 *   under theta(2 pi) = 0 does not beat it;
 * - with a bound that cuts the optimum, the bounded PMP (continuation in
 *   the bound) and the bounded direct optimum agree as far as the latter's
 *   algebraic convergence allows;
 * - the front is monotone and its ends are the two objectives' optima. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "costs.h"
#include "displacement.h"
#include "gait.h"
#include "gait_direct.h"
#include "metric.h"
#include "model.h"
#include "pareto.h"
#include "pmp_efficiency.h"

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};
static const gd_model_t fluid_1_3 = {.desc = &gd_model_perfect_fluid,
                                     .links = {1.0 / 3, 1, 1.0 / 3}, .params = {0.2, 1, 1}};
static const gd_model_t fluid_1_2 = {.desc = &gd_model_perfect_fluid, .links = {0.5, 1, 0.5},
                                     .params = {0.2, 1, 1}};
static const gd_model_t *const models[3] = {&purcell, &fluid_1_3, &fluid_1_2};

static void test_adjoint_gradient_matches_differences(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    /* an asymmetric loop with net rotation, and a symmetric one */
    const double cg[7] = {1.0, 0.1, 0.05, 0.2, -0.03, 0.02, 0.01};
    const double cs[4] = {0.9, 0.12, -0.03, 0.01};
    gd_direct_rep_t reps[2] = {{GD_DIRECT_GENERAL, 3, 128}, {GD_DIRECT_SYMMETRIC, 4, 128}};
    const double *cc[2] = {cg, cs};
    for (int mi = 0; mi < 3; mi++)
        for (int r = 0; r < 2; r++) {
            int nc = gd_direct_ncoeffs(&reps[r]);
            gd_direct_eval_t ev, ep, em;
            assert_int_equal(gd_direct_eval(models[mi], &reps[r], cc[r], 1, &ev, &e), GD_OK);
            for (int m = 0; m < nc; m++) {
                double c[8];
                memcpy(c, cc[r], (size_t)nc * sizeof *c);
                double h = 1e-6;
                c[m] += h;
                assert_int_equal(gd_direct_eval(models[mi], &reps[r], c, 0, &ep, &e), GD_OK);
                c[m] -= 2 * h;
                assert_int_equal(gd_direct_eval(models[mi], &reps[r], c, 0, &em, &e), GD_OK);
                double fx = (ep.x - em.x) / (2 * h), ft = (ep.theta - em.theta) / (2 * h),
                       fl = (ep.length - em.length) / (2 * h);
                assert_true(fabs(ev.dx[m] - fx) <= 1e-7 * (fabs(fx) + 1e-2 * fabs(ev.x) + 1e-9));
                assert_true(fabs(ev.dtheta[m] - ft) <= 1e-7 * (fabs(ft) + 1e-2) );
                assert_true(fabs(ev.dlength[m] - fl) <= 1e-7 * (fabs(fl) + 1e-2 * ev.length));
            }
        }
}

static void test_objective_is_the_exact_reconstruction(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    const double cs[4] = {1.1, 0.15, -0.04, 0.003};
    gd_direct_rep_t rep = {GD_DIRECT_SYMMETRIC, 4, 128};
    enum { N = 4000 };
    double (*pts)[2] = malloc(N * sizeof *pts);
    assert_non_null(pts);
    gd_direct_points(&rep, cs, N, 0, pts);
    for (int mi = 0; mi < 3; mi++) {
        gd_direct_eval_t ev;
        assert_int_equal(gd_direct_eval(models[mi], &rep, cs, 0, &ev, &e), GD_OK);
        gd_gait_t g;
        memset(&g, 0, sizeof g);
        assert_int_equal(gd_gait_polyline(&g, (const double (*)[2])pts, N, GD_INTERP_SPLINE, &e),
                         GD_OK);
        gd_costs_t c;
        assert_int_equal(gd_costs_of_gait(models[mi], NULL, &g, NULL, NULL, 1.0, 0, NULL, NULL,
                                          &c, &e),
                         GD_OK);
        assert_true(fabs(c.net_x - ev.x) <= 1e-8 * fabs(ev.x));
        assert_true(fabs(c.metric_length - ev.length) <= 1e-8 * ev.length);
        gd_gait_free(&g);
        /* the spectral sums are converged: 64 nodes give the same to 1e-12 */
        gd_direct_rep_t coarse = {GD_DIRECT_SYMMETRIC, 4, 64};
        gd_direct_eval_t e64;
        assert_int_equal(gd_direct_eval(models[mi], &coarse, cs, 0, &e64, &e), GD_OK);
        assert_true(fabs(e64.x - ev.x) <= 1e-12 * fabs(ev.x));
    }
    free(pts);
}

static void test_costate_equations_match_hamiltonian_differences(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    const double z[GD_PMPE_NZ] = {0.7, -0.3, 0.2, 0.15, -0.05, -0.2, 0.1, 0.05};
    double rho = 0.07;
    for (int mi = 0; mi < 3; mi++)
        for (int goal = -1; goal <= 1; goal += 2) {
            gd_pmpe_local_t l;
            assert_int_equal(gd_pmpe_local(models[mi], z, rho, goal, &l, &e), GD_OK);
            /* dH/dz at fixed u */
            double dh[GD_PMPE_NZ];
            for (int i = 0; i < GD_PMPE_NZ; i++) {
                double zp[GD_PMPE_NZ], zm[GD_PMPE_NZ], hp, hm, h = 1e-6;
                memcpy(zp, z, sizeof zp);
                memcpy(zm, z, sizeof zm);
                zp[i] += h;
                zm[i] -= h;
                assert_int_equal(gd_pmpe_hamiltonian_at(models[mi], zp, l.u, rho, goal, &hp, &e),
                                 GD_OK);
                assert_int_equal(gd_pmpe_hamiltonian_at(models[mi], zm, l.u, rho, goal, &hm, &e),
                                 GD_OK);
                dh[i] = (hp - hm) / (2 * h);
            }
            /* phi dot = dH/dlambda_phi; lambda dot = -dH/d(phi, theta) */
            assert_true(fabs(l.zdot[0] - dh[3]) < 1e-8);
            assert_true(fabs(l.zdot[1] - dh[4]) < 1e-8);
            assert_true(fabs(l.zdot[3] + dh[0]) < 1e-7);
            assert_true(fabs(l.zdot[4] + dh[1]) < 1e-7);
            assert_true(fabs(l.zdot[5] + dh[2]) < 1e-7);
            /* u maximises H on the ellipse u^T G u = 1: H there = norm - rho */
            double hu;
            assert_int_equal(gd_pmpe_hamiltonian_at(models[mi], z, l.u, rho, goal, &hu, &e), GD_OK);
            assert_true(fabs(hu - l.hamiltonian) < 1e-12);
            for (int k = 0; k < 16; k++) {
                double a = 2 * M_PI * k / 16, v[2] = {cos(a), sin(a)}, hv;
                /* any other direction at the same metric speed does no better */
                assert_int_equal(gd_pmpe_hamiltonian_at(models[mi], z, v, rho, goal, &hv, &e),
                                 GD_OK);
                /* rescale v to unit metric speed: H(v/|v|_G) = (w.v)/|v|_G - rho */
                double hv1;
                assert_int_equal(gd_pmpe_hamiltonian_at(models[mi], z, v, 0, goal, &hv1, &e), GD_OK);
                double vg = (hv1 - hv) / rho; /* |v|_G */
                assert_true(hv1 / vg - rho <= l.hamiltonian + 1e-12);
            }
        }
}

static void test_pmp_and_direct_agree(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    for (int mi = 0; mi < 3; mi++) {
        gd_direct_req_t q;
        gd_direct_req_default(&q);
        gd_direct_result_t d;
        assert_int_equal(gd_direct_optimise(models[mi], &q, NULL, &d, &e), GD_OK);
        assert_true(d.harmonics_needed >= 4 && d.harmonics_needed < d.harmonics);
        double phi[2], t[2];
        gd_direct_shape(&d.rep, d.coeffs, 0, phi, t);
        gd_pmpe_unknowns_t seed;
        gd_pmpe_result_t p;
        assert_int_equal(gd_pmpe_seed(models[mi], phi[0], t, d.eval.y_quarter, d.efficiency,
                                      d.sign, &seed, &e),
                         GD_OK);
        assert_int_equal(gd_pmpe_solve(models[mi], &seed, d.sign, NULL, &p, &e), GD_OK);
        assert_true(p.max_residual <= 1e-9);
        assert_true(fabs(p.quarter.hamiltonian_f) <= 1e-8);
        assert_true(fabs(p.efficiency - d.efficiency) <= 1e-6 * d.efficiency);
        assert_true(fabs(p.solution.a - d.phi1_0) <= 1e-5);
        /* Dinkelbach: rho = x / L of the extremal */
        assert_true(fabs(p.x / p.length - p.efficiency) <= 1e-9 * p.efficiency);

        /* beats the best circle and the family's displacement optimum */
        gd_direct_req_t qc;
        gd_direct_req_default(&qc);
        qc.harmonics = 1;
        gd_direct_result_t c;
        assert_int_equal(gd_direct_optimise(models[mi], &qc, NULL, &c, &e), GD_OK);
        assert_true(d.efficiency > c.efficiency);
        gd_direct_req_t qx = q;
        qx.objective = GD_DIRECT_MAX_X;
        qx.sign = d.sign;
        qx.start = d.coeffs;
        qx.nstart = d.harmonics;
        gd_direct_result_t x;
        assert_int_equal(gd_direct_optimise(models[mi], &qx, NULL, &x, &e), GD_OK);
        assert_true(fabs(x.eval.x) > fabs(d.eval.x));
        assert_true(d.efficiency > x.efficiency);

        /* perturbations do not raise it */
        gd_direct_check_t ck;
        assert_int_equal(gd_direct_local_check(models[mi], &d, 0, NULL, &ck, &e), GD_OK);
        assert_true(ck.passed);
        assert_int_equal(ck.nperturb, GD_DIRECT_NPERTURB);
        for (int i = 0; i < ck.nperturb; i++) {
            assert_true(ck.p[i].d_efficiency < 0);
            assert_true(fabs(ck.p[i].theta) < 1e-12);
        }
    }
}

static void test_no_asymmetric_gait_beats_the_symmetric_optimum(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    for (int mi = 1; mi < 3; mi++) {
        gd_direct_req_t q;
        gd_direct_req_default(&q);
        gd_direct_result_t d, a;
        assert_int_equal(gd_direct_optimise(models[mi], &q, NULL, &d, &e), GD_OK);
        /* 12 general harmonics carry the symmetric content up to cos(12 psi) (m = 6):
         * the symmetric optimum truncated there is within 1e-8 of the full one */
        assert_int_equal(gd_direct_asymmetric(models[mi], &d, 12, NULL, &a, &e), GD_OK);
        assert_true(fabs(a.eval.theta) < 1e-10);
        assert_true(a.efficiency <= d.efficiency * (1 + 1e-9));
        assert_true(a.efficiency >= d.efficiency * (1 - 1e-6));
        /* and it is symmetric: the odd and sine coefficients vanish */
        for (int m = 1; m < gd_direct_ncoeffs(&a.rep); m++) {
            int k = (m + 1) / 2, sine = m % 2 == 0;
            if (sine || k % 2 == 1)
                assert_true(fabs(a.coeffs[m]) < 1e-5 * a.coeffs[0]);
        }
    }
}

/* A bound that cuts the optimum (each model's quarter reaches |phi1| =
 * 1.438, 1.125, 1.199 unbounded): the bounded PMP by continuation in the
 * bound converges (residual 1e-10), its one bound arc lies on phi1 = b,
 * and the direct optimum with the bound at its nodes, converging only
 * algebraically, agrees to what 24 harmonics reach (measured: 2.1e-6,
 * 1.2e-7, 1.5e-6 relative efficiency; phi1(0) 3.9e-4, 2.9e-4, 9e-7). */
static void test_bounded_pmp_and_direct(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    const double bounds[3] = {1.2, 0.9, 1.1};
    for (int mi = 0; mi < 3; mi++) {
        gd_direct_req_t q;
        gd_direct_req_default(&q);
        gd_direct_result_t d, db;
        assert_int_equal(gd_direct_optimise(models[mi], &q, NULL, &d, &e), GD_OK);
        double phi[2], t[2];
        gd_direct_shape(&d.rep, d.coeffs, 0, phi, t);
        gd_pmpe_unknowns_t seed;
        gd_pmpe_result_t p;
        assert_int_equal(gd_pmpe_seed(models[mi], phi[0], t, d.eval.y_quarter, d.efficiency,
                                      d.sign, &seed, &e),
                         GD_OK);
        assert_int_equal(gd_pmpe_solve(models[mi], &seed, d.sign, NULL, &p, &e), GD_OK);
        gd_pmpe_bounded_t b;
        assert_int_equal(gd_pmpe_solve_bounded(models[mi], &p, d.sign, bounds[mi], 4, NULL, &b, &e),
                         GD_OK);
        assert_true(b.max_residual <= 1e-10);
        assert_int_equal(b.joint, 1);
        assert_true(fabs(b.entry[0] - bounds[mi]) < 1e-9 && fabs(b.exit[0] - bounds[mi]) < 1e-9);
        assert_true(b.jump > 0);
        assert_true(b.efficiency < p.efficiency);
        q.bound = bounds[mi];
        double radius = 0.9 * bounds[mi];
        q.start = &radius;
        q.nstart = 1;
        assert_int_equal(gd_direct_optimise(models[mi], &q, NULL, &db, &e), GD_OK);
        assert_true(fabs(b.efficiency - db.efficiency) <= 1e-5 * db.efficiency);
        assert_true(fabs(b.solution.a - db.phi1_0) <= 1e-3);
    }
    /* a bound that does not cut */
    gd_direct_req_t q;
    gd_direct_req_default(&q);
    gd_direct_result_t d;
    assert_int_equal(gd_direct_optimise(&purcell, &q, NULL, &d, &e), GD_OK);
    double phi[2], t[2];
    gd_direct_shape(&d.rep, d.coeffs, 0, phi, t);
    gd_pmpe_unknowns_t seed;
    gd_pmpe_result_t p;
    assert_int_equal(gd_pmpe_seed(&purcell, phi[0], t, d.eval.y_quarter, d.efficiency, d.sign,
                                  &seed, &e),
                     GD_OK);
    assert_int_equal(gd_pmpe_solve(&purcell, &seed, d.sign, NULL, &p, &e), GD_OK);
    gd_pmpe_bounded_t b;
    assert_int_equal(gd_pmpe_solve_bounded(&purcell, &p, d.sign, 1.5, 4, NULL, &b, &e), GD_EINVAL);
}

/* A bound below the unbounded diagonal crossing: Purcell's b = 1.0 cuts
 * phi1(0) = 1.044, yet the bounded optimum crosses the diagonal inside the
 * bound, its start moving inward with b.  The diagonal-start bounded PMP
 * (continuation from the unbounded extremal) converges at a = 0.7363, and
 * the bounded direct optimum agrees as far as 24 harmonics reach
 * (measured: 3.0e-5 relative efficiency, 1.6e-4 in phi1(0), the b = 1.2
 * figures' order).  The corner family (start at (b, b) on the bound arc
 * phi1 = b, leaving it where the multiplier reaches zero) also has an
 * extremal there: Newton from the bounded direct optimum converges
 * (residual 7e-14) with its start exactly the corner, mu(0) > 0 and the
 * exit on phi1 = b; but its efficiency (0.05134) is 12% below the direct
 * optimum's feasible gait (0.05829), so it is not the optimum and the
 * served PMP is the diagonal one.  The corner residuals by central
 * differences (step 1e-6): the H(0) row matches the on-bound Hamiltonian
 * H(0) = |w_2| / sqrt(G_22) - rho in closed form (dH/drho = -1,
 * dH/dlambda1(0) = 0 since u_1 = 0 on the arc, |dH/dlambda2(0)| =
 * 1 / sqrt(G_22)), and the Jacobian is non-singular (Newton converges in 4
 * iterations; its determinant is 5.86). */
static void test_bound_below_the_diagonal_crossing(void **state)
{
    (void)state;

    gd_error_t e;
    gd_error_init(&e);
    gd_direct_req_t q;
    gd_direct_req_default(&q);
    gd_direct_result_t d, db;
    assert_int_equal(gd_direct_optimise(&purcell, &q, NULL, &d, &e), GD_OK);
    double phi[2], t[2];
    gd_direct_shape(&d.rep, d.coeffs, 0, phi, t);
    gd_pmpe_unknowns_t seed;
    gd_pmpe_result_t p;
    assert_int_equal(gd_pmpe_seed(&purcell, phi[0], t, d.eval.y_quarter, d.efficiency, d.sign,
                                  &seed, &e),
                     GD_OK);
    assert_int_equal(gd_pmpe_solve(&purcell, &seed, d.sign, NULL, &p, &e), GD_OK);
    const double b = 1.0;
    assert_true(p.solution.a > b);
    q.bound = b;
    double radius = fmin(d.coeffs[0], 0.9 * b);
    q.start = &radius;
    q.nstart = 1;
    assert_int_equal(gd_direct_optimise(&purcell, &q, NULL, &db, &e), GD_OK);
    gd_pmpe_bounded_t c;
    gd_pmpe_bounded_t dg;
    assert_int_equal(gd_pmpe_solve_bounded(&purcell, &p, d.sign, b, 4, NULL, &dg, &e), GD_OK);
    assert_true(dg.max_residual <= 1e-10);
    assert_true(!dg.corner && dg.solution.a < b && dg.solution.a < db.phi1_0 + 1e-3);
    assert_true(fabs(dg.entry[0] - b) < 1e-9 && fabs(dg.exit[0] - b) < 1e-9);
    assert_true(fabs(dg.efficiency - db.efficiency) <= 1e-4 * db.efficiency);
    assert_true(fabs(dg.solution.a - db.phi1_0) <= 1e-3);
    gd_status_t st = gd_pmpe_solve_corner(&purcell, &p, d.sign, b, db.efficiency,
                                          db.eval.y_quarter, NULL, &c, &e);
    assert_int_equal(st, GD_OK);
    assert_true(c.corner);
    assert_true(c.max_residual <= 1e-10);
    assert_true(c.solution.a == b && c.entry[0] == b && c.entry[1] == b);
    assert_int_equal(c.joint, 1);
    assert_true(fabs(c.exit[0] - b) < 1e-9 && c.exit[1] < b);
    assert_true(c.t_exit > 0 && c.t_exit < c.length / 4);
    assert_true(c.mu_0 > 0);
    assert_true(c.efficiency < dg.efficiency && c.efficiency < db.efficiency);
    /* the residuals by finite differences */
    double x0[4] = {c.solution.l, c.lambda2_0, c.solution.m, c.solution.rho}, r0[4];
    int reached = 0;
    assert_int_equal(gd_pmpe_corner_residuals(&purcell, x0, d.sign, 1, c.side, b, r0, &reached, &e),
                     GD_OK);
    assert_true(reached);
    for (int i = 0; i < 4; i++)
        assert_true(fabs(r0[i]) <= 1e-10);
    double J[4][4];
    for (int j = 0; j < 4; j++) {
        double xp[4], xm[4], rp[4], rm[4];
        memcpy(xp, x0, sizeof xp);
        memcpy(xm, x0, sizeof xm);
        const double h = 1e-6;
        xp[j] += h;
        xm[j] -= h;
        assert_int_equal(gd_pmpe_corner_residuals(&purcell, xp, d.sign, 1, c.side, b, rp,
                                                  &reached, &e), GD_OK);
        assert_true(reached);
        assert_int_equal(gd_pmpe_corner_residuals(&purcell, xm, d.sign, 1, c.side, b, rm,
                                                  &reached, &e), GD_OK);
        assert_true(reached);
        for (int i = 0; i < 4; i++)
            J[i][j] = (rp[i] - rm[i]) / (2 * h);
    }
    assert_true(fabs(J[0][3] + 1) <= 1e-6);
    assert_true(fabs(J[0][0]) <= 1e-6);
    gd_metric_t mt;
    const double corner[2] = {b, b};
    assert_int_equal(gd_metric_eval(&purcell, NULL, corner, 1, &mt, &e), GD_OK);
    assert_true(fabs(fabs(J[0][1]) - 1 / sqrt(mt.G[0][1][1])) <= 1e-6);
    /* the Jacobian is non-singular (Newton's quadratic convergence) */
    double det = 0;
    {
        double M[4][4];
        memcpy(M, J, sizeof M);
        det = 1;
        for (int k = 0; k < 4; k++) {
            int piv = k;
            for (int i = k + 1; i < 4; i++)
                if (fabs(M[i][k]) > fabs(M[piv][k]))
                    piv = i;
            if (piv != k)
                for (int j = 0; j < 4; j++) {
                    double tmp = M[k][j];
                    M[k][j] = M[piv][j];
                    M[piv][j] = tmp;
                }
            det *= M[k][k];
            for (int i = k + 1; i < 4; i++)
                for (int j = k + 1; j < 4; j++)
                    M[i][j] -= M[i][k] / M[k][k] * M[k][j];
        }
    }
    assert_true(fabs(det) > 1); /* measured 5.86 */
    /* not the corner family: a bound above the diagonal crossing */
    assert_int_equal(gd_pmpe_solve_corner(&purcell, &p, d.sign, 1.2, db.efficiency,
                                          db.eval.y_quarter, NULL, &c, &e),
                     GD_EINVAL);
}

static void test_front_is_monotone_and_ends_match(void **state)
{
    (void)state;
    gd_error_t e;
    gd_error_init(&e);
    gd_pareto_req_t q = {.count = 6, .pmp_checks = 1};
    gd_pareto_result_t *r = malloc(sizeof *r);
    assert_non_null(r);
    assert_int_equal(gd_pareto_front(&fluid_1_3, &q, NULL, r, &e), GD_OK);
    assert_true(r->monotone);
    assert_int_equal(r->count, 6);
    gd_direct_req_t qe;
    gd_direct_req_default(&qe);
    gd_direct_result_t d;
    assert_int_equal(gd_direct_optimise(&fluid_1_3, &qe, NULL, &d, &e), GD_OK);
    assert_true(fabs(r->points[0].efficiency - d.efficiency) <= 1e-12 * d.efficiency);
    for (int i = 1; i < r->count; i++) {
        assert_true(r->points[i].efficiency < r->points[0].efficiency);
        assert_true(r->points[i].length <= r->points[i].max_length * (1 + 1e-9));
    }
    assert_true(fabs(r->points[r->count - 1].x - r->displacement_x) <= 1e-12 * r->displacement_x);
    assert_int_equal(r->nchecks, 2);
    for (int i = 0; i < r->nchecks; i++) {
        assert_true(r->checks[i].x_rel_diff <= 1e-6);
        const gd_pareto_point_t *p = &r->points[r->checks[i].index];
        /* measured: 1e-11 and 3e-8 relative (the shooting stops at residual 1e-8) */
        assert_true(fabs(r->checks[i].length_pmp - p->length) <= 1e-7 * p->length);
        assert_true(fabs(r->checks[i].multiplier - p->multiplier) <= 1e-4 * p->multiplier);
    }
    free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_adjoint_gradient_matches_differences),
        cmocka_unit_test(test_objective_is_the_exact_reconstruction),
        cmocka_unit_test(test_costate_equations_match_hamiltonian_differences),
        cmocka_unit_test(test_pmp_and_direct_agree),
        cmocka_unit_test(test_no_asymmetric_gait_beats_the_symmetric_optimum),
        cmocka_unit_test(test_bounded_pmp_and_direct),
        cmocka_unit_test(test_bound_below_the_diagonal_crossing),
        cmocka_unit_test(test_front_is_monotone_and_ends_match),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
