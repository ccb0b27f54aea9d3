/* test_pmp: the PMP singular-arc shooting of core/pmp.h.
 *
 * Where the asserted numbers come from:
 *  - d/dt H_u = (u2, -u1) Psi and dPsi/dt = A u1 + B u2 are checked against
 *    central differences (h = 1e-5, truncation ~ h^2 |f'''| ~ 1e-10, rounding
 *    ~ 1e-16 / h ~ 1e-11) of functions built from the order-0 connection only,
 *    so the corrected Psi (the paper prints lambda3 (p_phi1 - q_phi1)) and the
 *    second-derivative terms of A, B are tested independently of pmp.c.
 *  - lambda3 = y - y(t_f) (derivation at the top of pmp.c): integrated
 *    separately, they must agree to the integrator's accuracy.
 *  - Symmetry: the assembled loop moves by exactly (4 x1, 0, 0) (pmp_solve.c),
 *    so the exact re-integration's y and theta vanish to its accuracy
 *    (~1e-9, displacement.h) and x agrees with 4 x1.
 *  - Margins over the best circle and square, phi1(0) and displacement
 *    convergence: from the convergence study recorded in each test.
 *  - Cross-check: Nelder-Mead over symmetric polar Fourier loops (no shared
 *    code with the shooting).  */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "displacement.h"
#include "gait.h"
#include "pmp.h"
#include "internal/roots.h"

static gd_model_t purcell(void)
{
    gd_model_t m;
    memset(&m, 0, sizeof m);
    m.desc = &gd_model_purcell;
    m.links[0] = m.links[1] = m.links[2] = 1;
    m.params[0] = 1; /* drag_coefficient */
    m.params[1] = 2; /* drag_ratio */
    return m;
}

static gd_model_t perfect_fluid(double eta)
{
    gd_model_t m = {.desc = &gd_model_perfect_fluid, .links = {eta, 1, eta},
                    .params = {0.2, 1, 1}}; /* aspect_ratio, fluid_density, body_density */
    return m;
}

/* ---- algebra against order-0 central differences ---- */

/* H_u and H for state z = (phi1, phi2, theta), costate l, from A only. */
static void hamiltonian(const gd_model_t *m, const double z[3], const double l[3],
                        const double u[2], double hu[2], double *H)
{
    gd_conn_t c;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_connection_eval(m, NULL, z, 0, &c, &e), GD_OK);
    double ct = cos(z[2]), st = sin(z[2]);
    for (int i = 0; i < 2; i++) {
        double g = ct * c.A[0][0][i] - st * c.A[0][1][i];
        hu[i] = g + l[i] + l[2] * c.A[0][2][i];
    }
    if (H)
        *H = hu[0] * u[0] + hu[1] * u[1];
}

static void test_hu_dot_is_psi(void **state)
{
    (void)state;
    gd_model_t models[2] = {purcell(), perfect_fluid(0.5)};
    const double h = 1e-5;
    srand(7);
    for (int mi = 0; mi < 2; mi++)
        for (int trial = 0; trial < 20; trial++) {
            const gd_model_t *m = &models[mi];
            double z[3], l[3], u[2];
            for (int k = 0; k < 3; k++) {
                z[k] = 4.0 * rand() / RAND_MAX - 2;
                l[k] = 2.0 * rand() / RAND_MAX - 1;
            }
            u[0] = 2.0 * rand() / RAND_MAX - 1;
            u[1] = 2.0 * rand() / RAND_MAX - 1;
            /* zdot = (u, p u1 + q u2) */
            gd_conn_t c;
            gd_error_t e;
            gd_error_init(&e);
            assert_int_equal(gd_connection_eval(m, NULL, z, 0, &c, &e), GD_OK);
            double zdot[3] = {u[0], u[1], c.A[0][2][0] * u[0] + c.A[0][2][1] * u[1]};
            /* lambdadot = -dH/dz by central differences */
            double ldot[3];
            for (int k = 0; k < 3; k++) {
                double zp[3], zm[3], hu[2], Hp, Hm;
                memcpy(zp, z, sizeof zp);
                memcpy(zm, z, sizeof zm);
                zp[k] += h;
                zm[k] -= h;
                hamiltonian(m, zp, l, u, hu, &Hp);
                hamiltonian(m, zm, l, u, hu, &Hm);
                ldot[k] = -(Hp - Hm) / (2 * h);
            }
            double zp[3], zm[3], lp[3], lm[3], hup[2], hum[2];
            for (int k = 0; k < 3; k++) {
                zp[k] = z[k] + h * zdot[k];
                zm[k] = z[k] - h * zdot[k];
                lp[k] = l[k] + h * ldot[k];
                lm[k] = l[k] - h * ldot[k];
            }
            hamiltonian(m, zp, lp, u, hup, NULL);
            hamiltonian(m, zm, lm, u, hum, NULL);
            gd_pmp_local_t loc;
            assert_int_equal(gd_pmp_local(m, z, z[2], l[2], &loc, &e), GD_OK);
            double d0 = (hup[0] - hum[0]) / (2 * h), d1 = (hup[1] - hum[1]) / (2 * h);
            double tol = 2e-6 * (1 + fabs(loc.psi));
            assert_true(fabs(d0 - u[1] * loc.psi) < tol);
            assert_true(fabs(d1 + u[0] * loc.psi) < tol);
        }
}

static void test_psi_rate_is_a_u1_plus_b_u2(void **state)
{
    (void)state;
    gd_model_t models[2] = {purcell(), perfect_fluid(1.0 / 3)};
    const double h = 1e-5;
    srand(11);
    for (int mi = 0; mi < 2; mi++)
        for (int trial = 0; trial < 20; trial++) {
            const gd_model_t *m = &models[mi];
            double phi[2] = {4.0 * rand() / RAND_MAX - 2, 4.0 * rand() / RAND_MAX - 2};
            double th = 4.0 * rand() / RAND_MAX - 2, l3 = 2.0 * rand() / RAND_MAX - 1;
            double u[2] = {2.0 * rand() / RAND_MAX - 1, 2.0 * rand() / RAND_MAX - 1};
            gd_pmp_local_t l, lp, lm;
            gd_error_t e;
            gd_error_init(&e);
            assert_int_equal(gd_pmp_local(m, phi, th, l3, &l, &e), GD_OK);
            double thdot = l.pq[0] * u[0] + l.pq[1] * u[1];
            double l3dot = l.s[0] * u[0] + l.s[1] * u[1];
            double pp[2] = {phi[0] + h * u[0], phi[1] + h * u[1]};
            double pm[2] = {phi[0] - h * u[0], phi[1] - h * u[1]};
            assert_int_equal(gd_pmp_local(m, pp, th + h * thdot, l3 + h * l3dot, &lp, &e), GD_OK);
            assert_int_equal(gd_pmp_local(m, pm, th - h * thdot, l3 - h * l3dot, &lm, &e), GD_OK);
            double fd = (lp.psi - lm.psi) / (2 * h);
            assert_true(fabs(fd - (l.a * u[0] + l.b * u[1])) < 1e-6 * (1 + fabs(l.a) + fabs(l.b)));
        }
}

/* ---- the Purcell forward gait ---- */

static gd_pmp_result_t forward; /* shared by the tests that look at it */
static int forward_ready;

static void solve_forward(void)
{
    if (forward_ready)
        return;
    gd_model_t m = purcell();
    gd_pmp_req_t r;
    gd_pmp_req_default(&r);
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_pmp_solve(&m, &r, NULL, &forward, &e), GD_OK);
    forward_ready = 1;
}

static void test_purcell_forward(void **state)
{
    (void)state;
    solve_forward();
    /* default search [0.1, 3.5], past 3 rad: exactly one extremal */
    assert_int_equal(forward.nsolutions, 1);
    const gd_pmp_solution_t *s = &forward.solutions[0];
    const gd_pmp_quarter_t *q = &s->quarter;
    assert_int_equal(s->direction, GD_DIR_CW);
    assert_true(s->displacement[0] > 0);
    assert_int_equal(q->narcs, 1);
    assert_int_equal(q->arcs[0].kind, GD_PMP_ARC_SINGULAR);
    /* closed: the quarter ends on the anti-diagonal, and the loop's net
     * motion is the pure translation the symmetry demands */
    assert_true(fabs(q->z_f[0] + q->z_f[1]) < 1e-9);
    assert_true(fabs(s->displacement[1]) < 1e-8);
    assert_true(fabs(s->displacement[2]) < 1e-8);
    /* spline polyline of 512 points against the quarter: measured 1.5e-11,
     * 5e-11 at 128 points, 1.3e-10 at 2048 (integration noise) */
    assert_true(fabs(s->displacement[0] - s->displacement_quarter[0]) < 1e-8);
    /* checks of the necessary conditions */
    assert_true(fabs(q->residual) < 1e-9);
    assert_true(fabs(q->lambda_sum_0) < 1e-12);
    assert_true(fabs(q->lambda_diff_f) < 1e-8);
    assert_true(q->lambda3_y_dev < 1e-9);
    assert_true(q->costate_dev < 1e-7);
    assert_true(q->arcs[0].psi_max < 1e-8);
    assert_true(q->crossing_angle_f < 1e-6); /* smooth at the anti-diagonal */
    /* local optimality: every symmetric bump of 1% loses x (measured losses
     * 6e-5 .. 1.3e-4, far above the 5e-9 noise allowance) */
    assert_true(s->local.done);
    assert_true(s->local.passed);
    assert_true(s->local.max_dx < -1e-5);
    /* the paper's claim: beats the best circle and square of the same
     * direction.  Measured x = 0.3105967, circle 0.2468562, square 0.2347825;
     * each converged to 1e-9 over rtol 1e-8..1e-12 and 128..2048 points */
    const gd_pmp_best_t *b = &forward.best[GD_DIR_CW];
    assert_true(b->valid && b->have_circle && b->have_square);
    assert_true(s->displacement[0] - b->circle.g[0] > 0.05);
    assert_true(s->displacement[0] - b->square.g[0] > 0.06);
    assert_false(b->circle.at_bound);
    /* the reversed (counter-clockwise) gait is missing, with a diagnosis */
    assert_true(forward.nfailures >= 1);
    int pole_at_pi = 0;
    for (size_t i = 0; i < forward.nfailures; i++) {
        const gd_pmp_failure_t *f = &forward.failures[i];
        assert_true(f->message[0] != '\0');
        assert_true(f->phi1_0[0] > 1.9);
        /* D_theta(pi, pi) = 0 exactly: dA_theta is odd under phi -> -phi
         * (A(-phi) = diag(-1, 1, 1) A(phi)) and A is 2 pi periodic, so
         * lambda3(0) = Psi/D_theta has a pole at phi1(0) = pi */
        if (f->kind == GD_PMP_START_SINGULAR && fabs(f->where[0] - M_PI) < 1e-8)
            pole_at_pi = 1;
    }
    assert_true(pole_at_pi);
}

/* Nelder-Mead over r(psi) = c0 + sum_k c_k cos(2k (psi - pi/4)), k = 1..NF-1:
 * exactly the loops with the diagonal and anti-diagonal mirror symmetries
 * that are star-shaped about the origin (simple when r > 0). */
#ifndef NF
#define NF 6
#endif
#define NPTS 256

static double fourier_x(const double c[NF])
{
    double (*p)[2] = malloc(NPTS * sizeof *p);
    assert_non_null(p);
    for (int k = 0; k < NPTS; k++) {
        double psi = M_PI / 4 - 2 * M_PI * k / NPTS; /* clockwise from the diagonal */
        double u = psi - M_PI / 4, r = c[0];
        for (int j = 1; j < NF; j++)
            r += c[j] * cos(2 * j * u);
        if (!(r > 0.05)) {
            free(p);
            return -1; /* not a simple loop around the origin: rejected */
        }
        p[k][0] = r * cos(psi);
        p[k][1] = r * sin(psi);
    }
    gd_model_t m = purcell();
    gd_gait_t g;
    memset(&g, 0, sizeof g);
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_polyline(&g, (const double (*)[2])p, NPTS, GD_INTERP_SPLINE, &e),
                     GD_OK);
    double d[3];
    assert_int_equal(gd_displacement_exact(&m, NULL, &g, NULL, NULL, d, NULL, NULL, 0, &e), GD_OK);
    gd_gait_free(&g);
    free(p);
    return d[0];
}

static double nelder_mead(double x[NF], int iters)
{
    double s[NF + 1][NF], f[NF + 1];
    for (int i = 0; i <= NF; i++) {
        memcpy(s[i], x, sizeof s[i]);
        if (i > 0)
            s[i][i - 1] += i == 1 ? 0.2 : 0.1;
        f[i] = -fourier_x(s[i]);
    }
    for (int it = 0; it < iters; it++) {
        /* sort ascending (minimising -x) */
        for (int i = 1; i <= NF; i++)
            for (int k = i; k > 0 && f[k] < f[k - 1]; k--) {
                double t = f[k];
                f[k] = f[k - 1];
                f[k - 1] = t;
                for (int j = 0; j < NF; j++) {
                    t = s[k][j];
                    s[k][j] = s[k - 1][j];
                    s[k - 1][j] = t;
                }
            }
        if (f[NF] - f[0] < 1e-11)
            break;
        double cen[NF] = {0}, xr[NF], xe[NF], xc[NF];
        for (int i = 0; i < NF; i++)
            for (int j = 0; j < NF; j++)
                cen[j] += s[i][j] / NF;
        for (int j = 0; j < NF; j++)
            xr[j] = cen[j] + (cen[j] - s[NF][j]);
        double fr = -fourier_x(xr);
        if (fr < f[0]) {
            for (int j = 0; j < NF; j++)
                xe[j] = cen[j] + 2 * (cen[j] - s[NF][j]);
            double fe = -fourier_x(xe);
            memcpy(s[NF], fe < fr ? xe : xr, sizeof s[NF]);
            f[NF] = fe < fr ? fe : fr;
        } else if (fr < f[NF - 1]) {
            memcpy(s[NF], xr, sizeof s[NF]);
            f[NF] = fr;
        } else {
            for (int j = 0; j < NF; j++)
                xc[j] = cen[j] + 0.5 * (s[NF][j] - cen[j]);
            double fc = -fourier_x(xc);
            if (fc < f[NF]) {
                memcpy(s[NF], xc, sizeof s[NF]);
                f[NF] = fc;
            } else {
                for (int i = 1; i <= NF; i++) {
                    for (int j = 0; j < NF; j++)
                        s[i][j] = s[0][j] + 0.5 * (s[i][j] - s[0][j]);
                    f[i] = -fourier_x(s[i]);
                }
            }
        }
    }
    int best = 0;
    for (int i = 1; i <= NF; i++)
        if (f[i] < f[best])
            best = i;
    memcpy(x, s[best], sizeof s[best]);
    return -f[best];
}

static void test_fourier_cross_check(void **state)
{
    (void)state;
    solve_forward();
    const gd_pmp_solution_t *s = &forward.solutions[0];
    double c[NF] = {1.1};
    double xf = nelder_mead(c, 400);
    if (getenv("PMP_TEST_VERBOSE"))
        fprintf(stderr, "fourier optimum x = %.10f (c0 %.6f c1 %.6f), pmp x = %.10f\n", xf,
                c[0], c[1], s->displacement[0]);
    /* The PMP optimum over all symmetric loops must be at least the
     * restricted optimum (up to the exact integrator's ~1e-9) and close to
     * it.  Measured: 3 harmonics 0.3105527 (4.4e-5 below PMP's 0.3105967),
     * 5 harmonics 0.3105932 (3.5e-6 below): the truncation loss shrinks
     * toward the PMP value from below.  Allowed: 2e-5 with 5 harmonics. */
    assert_true(s->displacement[0] >= xf - 1e-8);
    assert_true(s->displacement[0] - xf < 2e-5);
    /* the shapes agree where they cross the diagonal: r(pi/4) = sum c_k */
    double r_diag = 0;
    for (int k = 0; k < NF; k++)
        r_diag += c[k];
    assert_true(fabs(r_diag - sqrt(2) * s->phi1_0) < 0.02);
}

static void test_purcell_bounded(void **state)
{
    (void)state;
    solve_forward();
    gd_model_t m = purcell();
    gd_pmp_req_t r;
    gd_pmp_req_default(&r);
    r.bound = 3.2;
    r.phi1_0[1] = 3.19;
    gd_pmp_result_t res;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_OK);
    assert_int_equal(res.nsolutions, 2);
    const gd_pmp_solution_t *rev = &res.solutions[0], *fwd = &res.solutions[1];
    /* the forward gait never reaches the bound: the same extremal */
    assert_true(fabs(fwd->phi1_0 - forward.solutions[0].phi1_0) < 1e-8);
    assert_int_equal(fwd->direction, GD_DIR_CW);
    /* the second solution: larger, the other way, with on-bound arcs */
    assert_int_equal(rev->direction, GD_DIR_CCW);
    assert_true(rev->displacement[0] > 2 * fwd->displacement[0]);
    int on_bound = 0;
    for (size_t i = 0; i < rev->quarter.narcs; i++)
        if (rev->quarter.arcs[i].kind == GD_PMP_ARC_ON_BOUND) {
            on_bound++;
            assert_true(rev->quarter.arcs[i].nu_min >= -1e-9);
            assert_true(rev->quarter.arcs[i].nu_max > 1e-3);
        }
    assert_true(on_bound >= 1);
    for (size_t i = 0; i < rev->quarter.narcs; i++)
        for (int k = 0; k < 2; k++)
            assert_true(fabs(rev->quarter.arcs[i].exit[k]) <= 3.2 + 1e-12);
    /* re-integrated along the arcs: measured agreement 6e-11
     * (test_reintegration_along_arcs) */
    assert_true(fabs(rev->displacement[0] - rev->displacement_quarter[0]) < 5e-10);
    assert_true(fabs(rev->displacement[1]) < 1e-7 && fabs(rev->displacement[2]) < 1e-7);
    assert_true(fabs(rev->quarter.residual) < 1e-9);
    assert_true(rev->quarter.lambda3_y_dev < 1e-9);
    assert_true(rev->local.done && rev->local.passed);
    /* beats the best counter-clockwise circle and square inside the bound
     * (measured 0.93675 against 0.50445 and 0.84355) */
    const gd_pmp_best_t *b = &res.best[GD_DIR_CCW];
    assert_true(b->valid && b->have_circle && b->have_square);
    assert_true(rev->displacement[0] - b->circle.g[0] > 0.3);
    assert_true(rev->displacement[0] - b->square.g[0] > 0.05);
    gd_pmp_result_free(&res);
}

/* The reported displacement re-integrates the extremal's own arcs (the
 * quarter's dense record, Chebyshev series per arc, CVODE restarted only at
 * the arc junctions: pmp_solve.c), so it agrees with the extremal's 4 x1 to
 * the two integrations' accuracy, where the 512-vertex polyline it replaced
 * was 1.0e-8 below at b = 3.2 and 8.3e-9 at b = 3.1 (its chord error, the
 * same at any tolerance).  Convergence study (Purcell, x of the bounded
 * reversed gait; PMP rtol / displacement rtol, atol 1e-2 of each):
 *   b = 3.1: 4 x1 = 0.8998187116672 at 1e-10, 0.8998187114006 at 1e-12;
 *            the re-integration 0.8998187113845 (defaults: 1e-10 / 1e-11),
 *            0.8998187113931 (1e-12 / 1e-12)
 *   b = 3.2: 4 x1 = 0.9367465961127 at 1e-10, 0.9367465962395 at 1e-12;
 *            the re-integration 0.9367465961736 (defaults),
 *            0.9367465962225 (1e-12 / 1e-12).
 * So at the defaults the gap (measured 6.1e-11 at 3.2, 2.8e-10 at 3.1) is
 * mostly the extremal's own x at rtol 1e-10 (2.7e-10 from its converged
 * value at 3.1), and it shrinks with the tolerances (7.5e-12 at 3.1,
 * 1.7e-11 at 3.2, at 1e-12), which a chord error would not.  Asserted:
 * below 5e-10 at the defaults, below 3e-11 at 1e-12; y and theta of the
 * closed loop vanish. */
static void test_reintegration_along_arcs(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    const double bounds[2] = {3.1, 3.2};
    for (int tight = 0; tight < 2; tight++)
        for (int k = 0; k < 2; k++) {
            gd_pmp_req_t r;
            gd_pmp_req_default(&r);
            r.bound = bounds[k];
            r.phi1_0[1] = bounds[k] - 0.01;
            r.local_check = 0;
            r.best_gaits = 0;
            if (tight) {
                r.rtol = 1e-12;
                r.atol = 1e-14;
                r.disp_tol.rtol = 1e-12;
                r.disp_tol.atol = 1e-14;
            }
            gd_pmp_result_t res;
            gd_error_t e;
            gd_error_init(&e);
            assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_OK);
            assert_int_equal(res.nsolutions, 2);
            int reversed = 0;
            for (size_t i = 0; i < res.nsolutions; i++) {
                const gd_pmp_solution_t *s = &res.solutions[i];
                double gap = fabs(s->displacement[0] - s->displacement_quarter[0]);
                assert_true(gap < (tight ? 3e-11 : 5e-10));
                assert_true(fabs(s->displacement[1]) < 1e-9);
                assert_true(fabs(s->displacement[2]) < 1e-9);
                reversed += s->direction == GD_DIR_CCW && s->quarter.narcs > 1;
            }
            assert_int_equal(reversed, 1); /* the arcs with bound junctions, run ccw */
            gd_pmp_result_free(&res);
        }
}

/* The comparison computed apart (gd_pmp_best_compute), kept as a blob and
 * attached to a result solved without it gives exactly what the solve
 * computes itself; damaged blobs are refused. */
static void test_best_gaits_kept(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    gd_pmp_req_t r;
    gd_pmp_req_default(&r);
    r.phi1_0[0] = 1;
    r.phi1_0[1] = 2;
    r.samples = 3;
    r.local_check = 0;
    gd_pmp_result_t whole, part;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_pmp_solve(&m, &r, NULL, &whole, &e), GD_OK);
    r.best_gaits = 0;
    assert_int_equal(gd_pmp_solve(&m, &r, NULL, &part, &e), GD_OK);
    assert_int_equal(part.nsolutions, 1);
    assert_int_equal(part.solutions[0].best_index, -1);
    int need[2];
    gd_pmp_best_needed(&part, need);
    assert_int_equal(need[GD_DIR_CW], 1);
    assert_int_equal(need[GD_DIR_CCW], 0);
    assert_true(gd_pmp_best_limit(&r) == GD_PMP_DEFAULT_PHI1_0_HI);
    gd_pmp_best_t best[2], back[2];
    assert_int_equal(gd_pmp_best_compute(&m, &r, need, NULL, best, &e), GD_OK);
    void *blob;
    size_t len;
    assert_int_equal(gd_pmp_best_to_blob(best, &blob, &len, &e), GD_OK);
    assert_int_equal(gd_pmp_best_from_blob(blob, len, back, &e), GD_OK);
    gd_pmp_best_attach(&part, back);
    assert_int_equal(part.solutions[0].best_index, whole.solutions[0].best_index);
    const gd_pmp_best_t *a = &whole.best[GD_DIR_CW], *b = &part.best[GD_DIR_CW];
    assert_true(a->valid && b->valid && b->have_circle == a->have_circle &&
                b->have_square == a->have_square);
    assert_memory_equal(&a->circle, &b->circle, sizeof a->circle);
    assert_memory_equal(&a->square, &b->square, sizeof a->square);
    assert_false(part.best[GD_DIR_CCW].valid);
    /* refused: short, another version, a non-finite number */
    unsigned char *p = blob;
    assert_int_not_equal(gd_pmp_best_from_blob(blob, len - 1, back, &e), GD_OK);
    p[4] ^= 0xff;
    assert_int_not_equal(gd_pmp_best_from_blob(blob, len, back, &e), GD_OK);
    p[4] ^= 0xff;
    double nan_ = NAN;
    memcpy(p + len - sizeof nan_, &nan_, sizeof nan_);
    assert_int_not_equal(gd_pmp_best_from_blob(blob, len, back, &e), GD_OK);
    free(blob);
    gd_pmp_result_free(&whole);
    gd_pmp_result_free(&part);
}

/* Bounds that cut the forward gait (b < 1.41): the optimum crosses the
 * diagonal at the corner (b, b) and starts along the bound. */
static void test_purcell_corner_start(void **state)
{
    (void)state;
    solve_forward();
    double bounds[2] = {1.0, 0.3};
    for (int k = 0; k < 2; k++) {
        gd_model_t m = purcell();
        gd_pmp_req_t r;
        gd_pmp_req_default(&r);
        r.bound = bounds[k];
        r.phi1_0[0] = 0.05;
        r.phi1_0[1] = bounds[k] - 0.01;
        r.samples = 12;
        gd_pmp_result_t res;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_OK);
        assert_int_equal(res.nsolutions, 1);
        const gd_pmp_solution_t *s = &res.solutions[0];
        assert_int_equal(s->direction, GD_DIR_CW);
        assert_true(s->quarter.corner_start);
        assert_true(s->phi1_0 == bounds[k]);
        assert_int_equal(s->quarter.arcs[0].kind, GD_PMP_ARC_ON_BOUND);
        assert_true(s->quarter.arcs[0].nu_min >= -1e-9);
        assert_true(fabs(s->displacement[0] - s->displacement_quarter[0]) < 1e-8);
        assert_true(s->local.done && s->local.passed);
        /* the bound only removes loops: at most the unbounded optimum, at
         * least the largest square inside the bound (an admissible loop) */
        const gd_pmp_best_t *b = &res.best[GD_DIR_CW];
        assert_true(b->valid && b->have_square);
        assert_true(s->displacement[0] <= forward.solutions[0].displacement[0]);
        assert_true(s->displacement[0] >= b->square.g[0] - 1e-9);
        if (k == 0) {
            /* measured: bound arc (1, 1) -> (1, -0.520), singular arc to
             * (0.749, -0.749); x 0.183279 against the square's 0.180563 */
            assert_int_equal(s->quarter.narcs, 2);
            assert_true(s->displacement[0] - b->square.g[0] > 1e-3);
        } else {
            /* b = 0.3: the whole quarter stays on the bound: the square */
            assert_int_equal(s->quarter.narcs, 1);
            assert_true(fabs(s->displacement[0] - b->square.g[0]) < 1e-8);
        }
        gd_pmp_result_free(&res);
    }
}

static void test_perfect_fluid_forward(void **state)
{
    (void)state;
    double etas[2] = {1.0 / 3, 0.5};
    for (int k = 0; k < 2; k++) {
        gd_model_t m = perfect_fluid(etas[k]);
        gd_pmp_req_t r;
        gd_pmp_req_default(&r);
        gd_pmp_result_t res;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_OK);
        /* the forward gait without bounds (the paper's Fig. 5); the reversed
         * gait is not found on [0.1, 3.5] (see the note: arcs leave the
         * region, the residual keeps its sign) */
        assert_true(res.nsolutions >= 1);
        const gd_pmp_solution_t *s = &res.solutions[0];
        assert_int_equal(s->direction, GD_DIR_CW);
        assert_true(s->displacement[0] > 0);
        assert_true(fabs(s->displacement[0] - s->displacement_quarter[0]) < 1e-8);
        assert_true(s->local.done && s->local.passed);
        const gd_pmp_best_t *b = &res.best[GD_DIR_CW];
        assert_true(b->valid && b->have_circle);
        /* measured margins 0.030 (eta 1/3) and 0.104 (eta 1/2) */
        assert_true(s->displacement[0] > b->circle.g[0] + 0.02);
        gd_pmp_result_free(&res);
    }
}

/* Solves with the paper's b = 3.2 (search up to 3.19) and checks what both
 * perfect-fluid reversed-gait tests assert: exactly two solutions, the
 * reversed one first, running ccw from the corner with nu >= 0 on its first
 * arc, beating the cw forward gait, its quarter construction agreeing with
 * the exact re-integration, and passing the local check.  Returns it. */
static const gd_pmp_solution_t *solve_bounded_reversed(gd_model_t m, int best_gaits,
                                                       gd_pmp_result_t *res)
{
    gd_pmp_req_t r;
    gd_pmp_req_default(&r);
    r.bound = 3.2;
    r.phi1_0[1] = 3.19;
    r.best_gaits = best_gaits;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_pmp_solve(&m, &r, NULL, res, &e), GD_OK);
    assert_int_equal(res->nsolutions, 2);
    const gd_pmp_solution_t *rev = &res->solutions[0], *fwd = &res->solutions[1];
    assert_int_equal(rev->direction, GD_DIR_CCW);
    assert_int_equal(fwd->direction, GD_DIR_CW);
    assert_true(rev->quarter.corner_start);
    assert_true(rev->quarter.arcs[0].nu_min >= -1e-9);
    assert_true(rev->displacement[0] > fwd->displacement[0]);
    assert_true(fabs(rev->displacement[0] - rev->displacement_quarter[0]) < 1e-6);
    assert_true(rev->local.done && rev->local.passed);
    return rev;
}

/* eta = 1/2 with the paper's b = 3.2: a reversed gait, through the corner
 * family (measured x = 0.34049 against the forward 0.31823; its bound arc
 * runs (3.2, 3.2) -> (3.2, 2.924)).  Asserted: it exists, runs ccw, starts
 * at the corner with nu >= 0, passes the local check, beats the forward. */
static void test_perfect_fluid_bounded_reversed(void **state)
{
    (void)state;
    gd_pmp_result_t res;
    solve_bounded_reversed(perfect_fluid(0.5), 1, &res);
    gd_pmp_result_free(&res);
}

/* eta = 1/3 with the paper's b = 3.2: the reversed gait through the corner
 * family.  It was missed (every corner start "exit_outward") because the
 * lambda3(0) excess was scanned only up to 24, while the singular value
 * Psi/D_theta at (b, b) has a pole at b = pi (here -31.0), and because the
 * root lies 0.3 inside the edge of the family beyond which the exit would
 * reverse phi2 (grid step there: 5).  Measured: excess 30.9968, lambda3(0)
 * -0.01566, bound arc (3.2, 3.2) -> (3.2, 2.5157), singular arc to
 * (1.8211, -1.8211), x = 0.110025 against the forward 0.102911; the same
 * family continues smoothly over b = 2.8 .. 3.6 (x 0.0996 .. 0.1186).
 * Asserted: it exists, runs ccw, starts at the corner with nu >= 0 on its
 * bound arc, satisfies the end condition, passes the local check and beats
 * the forward gait (as the paper reports at this bound). */
static void test_perfect_fluid_third_bounded_reversed(void **state)
{
    (void)state;
    gd_pmp_result_t res;
    const gd_pmp_solution_t *rev = solve_bounded_reversed(perfect_fluid(1.0 / 3), 0, &res);
    assert_true(rev->quarter.corner_excess > 24); /* reached by the scaled excess scan only */
    assert_int_equal(rev->quarter.arcs[0].kind, GD_PMP_ARC_ON_BOUND);
    assert_true(fabs(rev->quarter.residual) < 1e-9);
    gd_pmp_result_free(&res);
}

static void test_tolerance_convergence(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    double a[3], xq[3], x[3];
    double rtol[3] = {1e-8, 1e-10, 1e-12};
    for (int k = 0; k < 3; k++) {
        gd_pmp_req_t r;
        gd_pmp_req_default(&r);
        r.phi1_0[0] = 1;
        r.phi1_0[1] = 2;
        r.samples = 3;
        r.rtol = rtol[k];
        r.atol = rtol[k] * 1e-2;
        r.local_check = 0;
        r.best_gaits = 0;
        gd_pmp_result_t res;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_OK);
        assert_int_equal(res.nsolutions, 1);
        a[k] = res.solutions[0].phi1_0;
        xq[k] = res.solutions[0].displacement_quarter[0];
        x[k] = res.solutions[0].displacement[0];
        gd_pmp_result_free(&res);
    }
    /* measured: |a(1e-8) - a(1e-12)| = 1.1e-9, |a(1e-10) - a(1e-12)| = 1.3e-11;
     * the displacement is stationary in a, so it converges faster */
    assert_true(fabs(a[1] - a[2]) < fabs(a[0] - a[2]) + 1e-12);
    assert_true(fabs(a[1] - a[2]) < 1e-9);
    assert_true(fabs(a[0] - a[2]) < 1e-7);
    assert_true(fabs(xq[1] - xq[2]) < 1e-9);
    assert_true(fabs(x[1] - x[2]) < 1e-9);

    /* the loosest tolerances still give the root, not a "discontinuity":
     * the jump test scales with the bracket slope times phi_tol (measured
     * phi1(0) 1.4116967 at rtol 1e-4, phi_tol 1e-3) */
    {
        gd_pmp_req_t r;
        gd_pmp_req_default(&r);
        r.rtol = r.atol = 1e-4;
        r.phi_tol = 1e-3;
        r.local_check = 0;
        r.best_gaits = 0;
        gd_pmp_result_t res;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_OK);
        assert_int_equal(res.nsolutions, 1);
        assert_true(fabs(res.solutions[0].phi1_0 - a[2]) < 2e-3);
        for (size_t i = 0; i < res.nfailures; i++)
            assert_int_not_equal(res.failures[i].kind, GD_PMP_DISCONTINUITY);
        gd_pmp_result_free(&res);
    }

    /* gait discretisation: the exact re-integration of the spline polyline
     * at 128 and 2048 points agrees with the quarter's 4 x1 to within
     * 1.3e-10 (measured), i.e. the integrator's own accuracy */
    int pts[2] = {128, 2048};
    for (int k = 0; k < 2; k++) {
        gd_pmp_req_t r;
        gd_pmp_req_default(&r);
        r.phi1_0[0] = 1;
        r.phi1_0[1] = 2;
        r.samples = 3;
        r.points = pts[k];
        r.local_check = 0;
        r.best_gaits = 0;
        gd_pmp_result_t res;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_OK);
        assert_int_equal(res.nsolutions, 1);
        assert_true(res.solutions[0].npoints >= (size_t)pts[k]);
        assert_true(fabs(res.solutions[0].displacement[0] -
                         res.solutions[0].displacement_quarter[0]) < 1e-9);
        gd_pmp_result_free(&res);
    }
}

/* The local check integrates cheaper representations of the loops
 * (pmp_solve.c); each must reproduce the check on the reported polyline.
 * Convergence study (Purcell forward gait, eight dx, against the 512-vertex
 * spline check, measured): Fourier series of the 512 vertices with 32 / 48 /
 * 64 harmonics 3e-11 / 6e-11 / 7e-11 (perfect fluid eta = 1/3, 1/2 at 64:
 * 4e-11, 2e-11); spline resampled to 64 / 128 / 256 / 1024 vertices 6e-9 /
 * 3.7e-9 / 2e-10 / < 1e-12; the extremal's own arcs (the default: the
 * bumped quarter, x = 4 x1) 3.4e-10.  The check's tolerance is 5.2e-9, the
 * smallest |dx| 6.3e-5.  Asserted: the default (arcs), the Fourier and the
 * resampled check agree with the polyline check to 1e-9 in every dx, and
 * all pass. */
static void test_local_check_representations(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    enum { NMODES = 4 };
    gd_pmp_local_check_t lc[NMODES];
    size_t npts = 0;
    gd_pmp_check_rep_t modes[NMODES] = {GD_PMP_CHECK_POLYLINE, GD_PMP_CHECK_AUTO,
                                        GD_PMP_CHECK_FOURIER, GD_PMP_CHECK_RESAMPLED};
    for (int k = 0; k < NMODES; k++) {
        gd_pmp_req_t r;
        gd_pmp_req_default(&r);
        r.phi1_0[0] = 1.3;
        r.phi1_0[1] = 1.5;
        r.samples = 2;
        r.best_gaits = 0;
        r.check_mode = modes[k];
        gd_pmp_result_t res;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_OK);
        assert_int_equal(res.nsolutions, 1);
        lc[k] = res.solutions[0].local;
        npts = res.solutions[0].npoints;
        gd_pmp_result_free(&res);
    }
    assert_int_equal(lc[0].representation, GD_PMP_CHECK_POLYLINE);
    assert_true(lc[0].npoints == npts);
    assert_int_equal(lc[1].representation, GD_PMP_CHECK_ARCS);
    assert_int_equal(lc[2].representation, GD_PMP_CHECK_FOURIER);
    assert_int_equal(lc[2].harmonics, GD_PMP_CHECK_HARMONICS);
    assert_int_equal(lc[3].representation, GD_PMP_CHECK_RESAMPLED);
    assert_true(lc[3].npoints < npts);
    for (int k = 0; k < NMODES; k++)
        assert_true(lc[k].done && lc[k].passed);
    for (int k = 1; k < NMODES; k++)
        for (int i = 0; i < GD_PMP_NPERTURB; i++) {
            assert_int_equal(lc[k].p[i].mode, lc[0].p[i].mode);
            assert_true(fabs(lc[k].p[i].dx - lc[0].p[i].dx) < 1e-9);
        }
}

/* A linear loop (bound arcs) is checked on its half closed by the diagonal
 * chord, which moves by exactly x / 2 (derivation in pmp_solve.c).  Checked
 * against the whole loop on Purcell's reversed gait at b = 3.2: measured
 * agreement of the eight dx and of x: 1e-11 (the integrator's noise; the
 * check's tolerance is 7.7e-9, the smallest |dx| 4.9e-4). */
static void test_local_check_half_loop(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    gd_pmp_local_check_t lc[2];
    double x[2];
    for (int full = 0; full < 2; full++) {
        gd_pmp_req_t r;
        gd_pmp_req_default(&r);
        r.bound = 3.2;
        r.phi1_0[0] = 2.6;
        r.phi1_0[1] = 2.8;
        r.samples = 2;
        r.best_gaits = 0;
        r.check_mode = full ? GD_PMP_CHECK_POLYLINE : GD_PMP_CHECK_AUTO;
        gd_pmp_result_t res;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_OK);
        assert_int_equal(res.nsolutions, 1);
        assert_int_equal(res.solutions[0].interpolation, GD_INTERP_LINEAR);
        lc[full] = res.solutions[0].local;
        x[full] = res.solutions[0].displacement[0];
        gd_pmp_result_free(&res);
    }
    assert_int_equal(lc[0].representation, GD_PMP_CHECK_HALF_LOOP);
    assert_int_equal(lc[1].representation, GD_PMP_CHECK_POLYLINE);
    assert_true(lc[0].done && lc[0].passed && lc[1].done && lc[1].passed);
    /* both checks' x in their own (polyline) representation: within 1e-9
     * of each other; the reported x follows the arcs, the polyline's chord
     * error is 1e-8 (measured 1.03e-8) */
    assert_true(fabs(lc[0].x_base - lc[1].x_base) < 1e-9);
    assert_true(fabs(lc[1].x_base - x[1]) < 3e-8);
    assert_true(x[0] == x[1]);
    for (int i = 0; i < GD_PMP_NPERTURB; i++)
        assert_true(fabs(lc[0].p[i].dx - lc[1].p[i].dx) < 1e-9);
}

/* Clipping a bump to the bound can merge neighbouring vertices at the
 * corner (b, -b); the merged vertex must not reach the polyline builder as
 * a repeated point (it did: Purcell, b = 3.2, 1000 or 1024 points failed the
 * whole request with "repeats the previous point").  Asserted: the solve
 * succeeds at several resolutions and the check passes. */
static void test_local_check_clipped_corner(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    int pts[2] = {1000, 1024};
    for (int k = 0; k < 2; k++) {
        gd_pmp_req_t r;
        gd_pmp_req_default(&r);
        r.bound = 3.2;
        r.phi1_0[0] = 2.6;
        r.phi1_0[1] = 2.8;
        r.samples = 2;
        r.points = pts[k];
        r.best_gaits = 0;
        gd_pmp_result_t res;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_OK);
        assert_int_equal(res.nsolutions, 1);
        assert_true(res.solutions[0].quarter.corner_end);
        assert_true(res.solutions[0].local.done && res.solutions[0].local.passed);
        gd_pmp_result_free(&res);
    }
}

static void test_no_solution_diagnosis(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    gd_pmp_req_t r;
    gd_pmp_req_default(&r);
    r.phi1_0[0] = 2.0;
    r.phi1_0[1] = 3.5;
    r.samples = 12;
    gd_pmp_result_t res;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_OK);
    assert_int_equal(res.nsolutions, 0);
    int no_sign = 0, located = 0;
    for (size_t i = 0; i < res.nfailures; i++) {
        no_sign += res.failures[i].kind == GD_PMP_NO_SIGN_CHANGE;
        located += isfinite(res.failures[i].where[0]);
    }
    assert_int_equal(no_sign, 1);
    assert_true(located >= 1);
    gd_pmp_result_free(&res);
}

static void test_bad_inputs(void **state)
{
    (void)state;
    gd_model_t m = purcell();
    gd_pmp_req_t r;
    gd_pmp_result_t res;
    gd_error_t e;

    m.links[2] = 0.5;
    gd_pmp_req_default(&r);
    gd_error_init(&e);
    assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_EINVAL);
    assert_string_equal(e.field, "links");

    m = purcell();
    r.phi1_0[0] = 2;
    r.phi1_0[1] = 1;
    gd_error_init(&e);
    assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_EINVAL);
    assert_string_equal(e.field, "phi1_0");

    gd_pmp_req_default(&r);
    r.bound = 3;
    gd_error_init(&e); /* hi 3.5 outside the bound */
    assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_EINVAL);
    assert_string_equal(e.field, "phi1_0");

    gd_pmp_req_default(&r);
    r.samples = 1;
    gd_error_init(&e);
    assert_int_equal(gd_pmp_solve(&m, &r, NULL, &res, &e), GD_EINVAL);
    assert_string_equal(e.field, "samples");

    gd_pmp_req_default(&r);
    gd_error_init(&e); /* a deadline already passed */
    gd_budget_t passed = gd_budget_deadline(gd_clock_now() - 1); /* already passed */
    assert_int_equal(gd_pmp_solve(&m, &r, &passed, &res, &e), GD_ELIMIT);
}

static int teardown(void **state)
{
    (void)state;
    if (forward_ready)
        gd_pmp_result_free(&forward);
    forward_ready = 0;
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hu_dot_is_psi),
        cmocka_unit_test(test_psi_rate_is_a_u1_plus_b_u2),
        cmocka_unit_test(test_purcell_forward),
        cmocka_unit_test(test_fourier_cross_check),
        cmocka_unit_test(test_purcell_bounded),
        cmocka_unit_test(test_reintegration_along_arcs),
        cmocka_unit_test(test_best_gaits_kept),
        cmocka_unit_test(test_purcell_corner_start),
        cmocka_unit_test(test_perfect_fluid_forward),
        cmocka_unit_test(test_perfect_fluid_bounded_reversed),
        cmocka_unit_test(test_perfect_fluid_third_bounded_reversed),
        cmocka_unit_test(test_tolerance_convergence),
        cmocka_unit_test(test_local_check_representations),
        cmocka_unit_test(test_local_check_half_loop),
        cmocka_unit_test(test_local_check_clipped_corner),
        cmocka_unit_test(test_no_solution_diagnosis),
        cmocka_unit_test(test_bad_inputs),
    };
    return cmocka_run_group_tests(tests, NULL, teardown);
}
