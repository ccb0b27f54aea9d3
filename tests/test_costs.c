/* test_costs: metric length, coordinate length, least energy/action and
 * efficiency of gaits (core/costs.h).
 *
 * - With a constant metric G the metric length of a circle of radius a is
 *   the perimeter of the ellipse with semi-axes a sqrt(lambda_1),
 *   a sqrt(lambda_2) (lambda the eigenvalues of G): 4 A E(e), computed here
 *   independently by the arithmetic-geometric mean; squares and polylines
 *   sum the G-lengths of their sides exactly (the kinks are segment ends).
 * - The cumulative length behind the time law against composite Simpson.
 * - Energy: the returned time law, interpolated linearly, costs L^2 / T in
 *   the limit (from above, at second order), and running the gait at
 *   uniform speed in s costs more.
 * - Invariances: metric length under reparametrisations keeping the start
 *   point; efficiency under reversal of a gait with zero net rotation (the
 *   reversed gait moves by g^-1, whose x is -(cos theta x + sin theta y));
 *   scaling of L with link length and drag or density as the units say.
 * - Bad periods and time-law sizes; a cancelled budget. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "budget.h"
#include "costs.h"
#include "displacement.h"
#include "gait.h"
#include "metric.h"

static const double PI = 3.14159265358979323846;

/* the presets purcell, perfect_fluid_eta_1_3 and perfect_fluid_eta_1_2
 * (parameters in descriptor order: c_t, c_n/c_t; aspect ratio, fluid and
 * body density) */
static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};
static const gd_model_t fluid_1_3 = {.desc = &gd_model_perfect_fluid,
                                     .links = {1.0 / 3, 1, 1.0 / 3}, .params = {0.2, 1, 1}};
static const gd_model_t fluid_1_2 = {.desc = &gd_model_perfect_fluid, .links = {0.5, 1, 0.5},
                                     .params = {0.2, 1, 1}};

static void scale_param(gd_model_t *m, const char *name, double factor)
{
    int i = gd_model_param_index(m->desc, name);
    assert_true(i >= 0);
    m->params[i] *= factor;
}

static gd_status_t constant_metric(const void *data, const double phi[2], double G[2][2],
                                   gd_error_t *err)
{
    (void)phi;
    (void)err;
    memcpy(G, data, 4 * sizeof(double));
    return GD_OK;
}

/* Complete elliptic integral of the second kind E(e) (modulus e) by the
 * arithmetic-geometric mean: with a_0 = 1, b_0 = sqrt(1 - e^2), c_0 = e,
 * a_{n+1} = (a_n + b_n)/2, b_{n+1} = sqrt(a_n b_n), c_{n+1} = (a_n - b_n)/2,
 *   E = pi / (2 AGM) (1 - sum_n 2^(n-1) c_n^2)   (Abramowitz & Stegun 17.6). */
static double elliptic_e(double e)
{
    double a = 1, b = sqrt(1 - e * e), c = e, sum = 0.5 * c * c, pow2 = 0.5;
    for (int n = 0; n < 60 && fabs(c) > 1e-300; n++) {
        double an = 0.5 * (a + b), bn = sqrt(a * b);
        c = 0.5 * (a - b);
        a = an;
        b = bn;
        pow2 *= 2;
        sum += pow2 * c * c;
    }
    return PI / (2 * a) * (1 - sum);
}

static void lengths(const gd_gait_t *g, gd_metric_fn f, const void *d, size_t ncum, double *cum,
                    gd_lengths_t *out)
{
    gd_curve_t c = gd_curve_of_gait(g);
    gd_error_t e;
    gd_error_init(&e);
    gd_status_t st = gd_costs_lengths(&c, f, d, NULL, ncum, cum, NULL, out, &e);
    if (st != GD_OK)
        fail_msg("gd_costs_lengths: %s", e.text);
}

static void circle(gd_gait_t *g, double a, double cx, double cy, double phase, gd_direction_t dir)
{
    gd_error_t e;
    gd_error_init(&e);
    double c[2] = {cx, cy};
    assert_int_equal(gd_gait_circle(g, a, c, phase, dir, &e), GD_OK);
}

static void test_circle_under_constant_metric(void **state)
{
    (void)state;
    const double metrics[][2][2] = {
        {{1, 0}, {0, 1}}, {{4, 0}, {0, 1}}, {{2, 0.5}, {0.5, 1}}, {{1e4, 0}, {0, 1}},
        {{0.3, -0.2}, {-0.2, 0.9}}, {{7e-9, 1e-9}, {1e-9, 3e-9}},
    };
    for (size_t i = 0; i < sizeof metrics / sizeof metrics[0]; i++) {
        const double (*G)[2] = metrics[i];
        double mean = 0.5 * (G[0][0] + G[1][1]), rad = hypot(0.5 * (G[0][0] - G[1][1]), G[0][1]);
        double l1 = mean + rad, l2 = mean - rad;
        for (int k = 0; k < 3; k++) {
            double a = k == 0 ? 1 : (k == 1 ? 0.37 : 2.2);
            gd_gait_t g;
            circle(&g, a, 0.3 * k, -0.5, 0.7 * k, k == 2 ? GD_DIR_CW : GD_DIR_CCW);
            gd_lengths_t len;
            lengths(&g, constant_metric, G, 0, NULL, &len);
            double major = a * sqrt(l1), e = sqrt(1 - l2 / l1);
            double ref = 4 * major * elliptic_e(e);
            if (!(fabs(len.metric_length - ref) <= 1e-10 * ref))
                fail_msg("metric %zu, a %g: L = %.17g, 4 a E(e) = %.17g", i, a, len.metric_length,
                         ref);
            assert_true(fabs(len.coordinate_length - 2 * PI * a) <= 1e-12 * 2 * PI * a);
            gd_gait_free(&g);
        }
    }
    /* the AGM itself: E(0) = pi/2 and E(1/sqrt 2) = 1.35064388104767550
     * (Abramowitz & Stegun table 17.1, modular angle 45 degrees) */
    assert_true(fabs(elliptic_e(0) - PI / 2) < 1e-15);
    assert_true(fabs(elliptic_e(sqrt(0.5)) - 1.35064388104767550) < 2e-14);
}

static void test_polygons_are_exact(void **state)
{
    (void)state;
    const double G[2][2] = {{4, 0}, {0, 9}};
    gd_gait_t sq;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_square(&sq, 0.75, (double[2]){0.1, 0.2}, GD_DIR_CCW, &e), GD_OK);
    gd_lengths_t len;
    lengths(&sq, constant_metric, G, 0, NULL, &len);
    /* four sides of 1.5: two along phi1 (length 2 * 1.5 each), two along phi2 (3 * 1.5) */
    assert_true(fabs(len.metric_length - (2 * 3.0 + 2 * 4.5)) < 1e-13);
    assert_true(fabs(len.coordinate_length - 6.0) < 1e-13);
    gd_gait_free(&sq);

    const double G2[2][2] = {{2, 0.7}, {0.7, 1}};
    const double pts[5][2] = {{0, 0}, {1, 0.2}, {0.5, 1.3}, {-0.4, 0.9}, {-0.2, 0.1}};
    gd_gait_t pl;
    assert_int_equal(gd_gait_polyline(&pl, pts, 5, GD_INTERP_LINEAR, &e), GD_OK);
    double ref = 0, refc = 0;
    for (int i = 0; i < 5; i++) {
        double d[2] = {pts[(i + 1) % 5][0] - pts[i][0], pts[(i + 1) % 5][1] - pts[i][1]};
        ref += sqrt(G2[0][0] * d[0] * d[0] + 2 * G2[0][1] * d[0] * d[1] + G2[1][1] * d[1] * d[1]);
        refc += hypot(d[0], d[1]);
    }
    double cum[7];
    lengths(&pl, constant_metric, G2, 7, cum, &len);
    assert_true(fabs(len.metric_length - ref) < 1e-13 * ref);
    assert_true(fabs(len.coordinate_length - refc) < 1e-13 * refc);
    /* cumulative lengths are non-decreasing from 0 to L */
    assert_true(cum[0] == 0 && cum[6] == len.metric_length);
    for (int i = 0; i < 6; i++)
        assert_true(cum[i + 1] > cum[i]);
    gd_gait_free(&pl);
}

/* P(s) = phi'^T G phi' of a gait under the model's metric. */
static double power_at(const gd_model_t *m, const gd_gait_t *g, double s)
{
    double d[3][2], G[2][2];
    gd_gait_eval(g, (size_t)-1, s, 1, d);
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_metric_of_model(m, d[0], G, &e), GD_OK);
    return G[0][0] * d[1][0] * d[1][0] + 2 * G[0][1] * d[1][0] * d[1][1] +
           G[1][1] * d[1][1] * d[1][1];
}

/* Composite Simpson of f over [a, b] with n (even) intervals. */
static double simpson_sqrt_power(const gd_model_t *m, const gd_gait_t *g, double a, double b,
                                 int n, int take_sqrt)
{
    double h = (b - a) / n, sum = 0;
    for (int i = 0; i <= n; i++) {
        double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
        double p = power_at(m, g, a + i * h);
        sum += w * (take_sqrt ? sqrt(p) : p);
    }
    return sum * h / 3;
}

static void test_cumulative_length_against_simpson(void **state)
{
    (void)state;
    gd_gait_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_gait_ellipse(&g, (double[2]){1.2, 0.5}, 0.4, (double[2]){0.2, -0.1}, 0.3,
                                     GD_DIR_CCW, &e), GD_OK);
    double cum[9];
    gd_lengths_t len;
    lengths(&g, gd_metric_of_model, &purcell, 9, cum, &len);
    /* Simpson with 4000 intervals per eighth: error ~ h^4 f'''' ~ 1e-15 */
    for (int i = 1; i < 9; i++) {
        double ref = simpson_sqrt_power(&purcell, &g, 0, i / 8.0, 4000 * i, 1);
        if (!(fabs(cum[i] - ref) <= 1e-11 * len.metric_length))
            fail_msg("l(%d/8) = %.15g, Simpson %.15g", i, cum[i], ref);
    }
    gd_gait_free(&g);
}

/* Energy of the time law given as a table [t_i, s_i], s linear in t between
 * the rows: on each row interval s' = ds/dt is constant, so the energy there
 * is int phidot^T G phidot dt = s' int_{s_i}^{s_i+1} P(s) ds (Simpson). */
static double energy_of_table(const gd_model_t *m, const gd_gait_t *g, const double (*law)[2],
                              size_t n)
{
    double e = 0;
    for (size_t i = 0; i + 1 < n; i++) {
        double dt = law[i + 1][0] - law[i][0], ds = law[i + 1][1] - law[i][1];
        e += ds / dt * simpson_sqrt_power(m, g, law[i][1], law[i + 1][1], 40, 0);
    }
    return e;
}

static void costs_of(const gd_model_t *m, const gd_gait_t *g, double period, size_t n,
                     double (*law)[2], gd_costs_t *c)
{
    gd_error_t e;
    gd_error_init(&e);
    gd_status_t st = gd_costs_of_gait(m, NULL, g, NULL, NULL, period, n, law, NULL, c, &e);
    if (st != GD_OK)
        fail_msg("gd_costs_of_gait: %s", e.text);
}

static void test_least_energy_and_time_law(void **state)
{
    (void)state;
    const gd_model_t *models[2] = {&purcell, &fluid_1_3};
    for (int k = 0; k < 2; k++) {
        gd_gait_t g;
        circle(&g, 1, 0, 0, PI / 4, GD_DIR_CCW);
        double T = 2.5;
        double (*law65)[2] = malloc(65 * sizeof *law65), (*law257)[2] = malloc(257 * sizeof *law257);
        gd_costs_t c, c2;
        costs_of(models[k], &g, T, 65, law65, &c);
        costs_of(models[k], &g, T, 257, law257, &c2);
        double L = c.metric_length, least = L * L / T;
        assert_true(fabs(c2.metric_length - L) < 1e-12 * L);
        if (k == 0) {
            assert_int_equal(c.meaning, GD_METRIC_DISSIPATION_POWER);
            assert_true(c.least == least);
        } else {
            /* the action int (1/2) phidot^T G phidot dt */
            assert_int_equal(c.meaning, GD_METRIC_TWICE_KINETIC_ENERGY);
            assert_true(c.least == 0.5 * least);
        }
        /* the law runs from (0, 0) to (T, 1), increasing */
        assert_true(law65[0][0] == 0 && law65[0][1] == 0 && law65[64][0] == T && law65[64][1] == 1);
        for (int i = 0; i < 64; i++)
            assert_true(law65[i + 1][0] > law65[i][0] && law65[i + 1][1] > law65[i][1]);
        /* piecewise-linear versions of the optimal law cost at least L^2/T
         * (Cauchy-Schwarz on each interval) and approach it at second
         * order in the spacing: 4x the points, about 16x closer (measured
         * for Purcell: 1.83e-4 above at 65 points, 1.15e-5 at 257) */
        double e65 = energy_of_table(models[k], &g, (const double (*)[2])law65, 65);
        double e257 = energy_of_table(models[k], &g, (const double (*)[2])law257, 257);
        assert_true(e65 >= least * (1 - 1e-12) && e257 >= least * (1 - 1e-12));
        assert_true(e257 - least < (e65 - least) / 8 + 1e-12 * least);
        print_message("excess over L^2/T: %.3e (65 points), %.3e (257)\n", e65 / least - 1,
                      e257 / least - 1);
        assert_true(e257 - least < 3e-5 * least);
        /* uniform speed in s, s = t / T, costs (1/T) int P ds: strictly more */
        double uniform = simpson_sqrt_power(models[k], &g, 0, 1, 4000, 0) / T;
        assert_true(uniform > least * (1 + 1e-4));
        print_message("model %d: L = %.12g, L^2/T = %.12g, uniform law %.12g, table(65) %.12g\n",
                      k, L, least, uniform, e65);
        free(law65);
        free(law257);
        gd_gait_free(&g);
    }
}

/* phi(sigma(s)) with sigma(s) = s + eps sin(2 pi s) / (2 pi): sigma(0) = 0,
 * sigma(1) = 1, sigma' = 1 + eps cos(2 pi s) > 0 for |eps| < 1. */
typedef struct {
    const gd_gait_t *gait;
    double eps;
} reparam_t;

static void reparam_eval(const void *data, size_t seg, double s, double phi[2], double dphi[2])
{
    const reparam_t *r = data;
    double sig = s + r->eps * sin(2 * PI * s) / (2 * PI), dsig = 1 + r->eps * cos(2 * PI * s);
    double d[3][2];
    gd_gait_eval(r->gait, seg, sig, 1, d);
    phi[0] = d[0][0];
    phi[1] = d[0][1];
    dphi[0] = d[1][0] * dsig;
    dphi[1] = d[1][1] * dsig;
}

static void test_invariant_under_reparametrisation(void **state)
{
    (void)state;
    const gd_model_t *models[3] = {&purcell, &fluid_1_3, &fluid_1_2};
    for (int k = 0; k < 3; k++) {
        gd_gait_t g;
        circle(&g, 1, 0, 0, PI / 4, GD_DIR_CCW);
        gd_lengths_t ref;
        lengths(&g, gd_metric_of_model, models[k], 0, NULL, &ref);
        const double eps[3] = {0.5, -0.8, 0.95};
        for (int i = 0; i < 3; i++) {
            reparam_t r = {&g, eps[i]};
            const double knots[2] = {0, 1};
            gd_curve_t c = {1, knots, reparam_eval, &r};
            gd_lengths_t len;
            gd_error_t e;
            gd_error_init(&e);
            assert_int_equal(gd_costs_lengths(&c, gd_metric_of_model, models[k], NULL, 0, NULL,
                                              NULL, &len, &e), GD_OK);
            assert_true(fabs(len.metric_length - ref.metric_length) < 1e-10 * ref.metric_length);
            assert_true(fabs(len.coordinate_length - ref.coordinate_length) <
                        1e-10 * ref.coordinate_length);
        }
        /* the same curve and start described as an ellipse with equal radii,
         * rotated: same efficiency */
        gd_gait_t el;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_gait_ellipse(&el, (double[2]){1, 1}, 0.9, (double[2]){0, 0},
                                         PI / 4 - 0.9, GD_DIR_CCW, &e), GD_OK);
        gd_costs_t a, b;
        costs_of(models[k], &g, 1, 0, NULL, &a);
        costs_of(models[k], &el, 1, 0, NULL, &b);
        assert_true(fabs(a.efficiency - b.efficiency) < 1e-9 * a.efficiency);
        gd_gait_free(&el);
        gd_gait_free(&g);
    }
}

static void test_reversal(void **state)
{
    (void)state;
    const gd_model_t *models[3] = {&purcell, &fluid_1_3, &fluid_1_2};
    const char *names[3] = {"purcell", "perfect_fluid_eta_1_3", "perfect_fluid_eta_1_2"};
    for (int k = 0; k < 3; k++) {
        /* centred circle started on the diagonal: zero net rotation */
        gd_gait_t f, r;
        circle(&f, 1, 0, 0, PI / 4, GD_DIR_CCW);
        circle(&r, 1, 0, 0, PI / 4, GD_DIR_CW);
        gd_costs_t a, b;
        costs_of(models[k], &f, 1, 0, NULL, &a);
        costs_of(models[k], &r, 1, 0, NULL, &b);
        assert_true(fabs(a.metric_length - b.metric_length) < 1e-12 * a.metric_length);
        assert_true(fabs(a.net_x + b.net_x) < 1e-9 * fabs(a.net_x));
        assert_true(fabs(a.efficiency - b.efficiency) < 1e-9 * a.efficiency);
        assert_true(a.efficiency > 0);
        print_message("%s: centred circle a = 1, phase pi/4: L = %.12g, L_c = %.12g, x = %.12g, "
                      "efficiency = %.12g\n", names[k], a.metric_length, a.coordinate_length,
                      a.net_x, a.efficiency);
        gd_gait_free(&f);
        gd_gait_free(&r);

        /* off centre: the net rotation is not zero, and the reversed gait's
         * x is -(cos theta x + sin theta y) */
        circle(&f, 0.8, 0.4, -0.2, 0.3, GD_DIR_CCW);
        circle(&r, 0.8, 0.4, -0.2, 0.3, GD_DIR_CW);
        double gf[3], gr[3];
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_displacement_exact(models[k], NULL, &f, NULL, NULL, gf, NULL, NULL, 0, &e),
                         GD_OK);
        assert_int_equal(gd_displacement_exact(models[k], NULL, &r, NULL, NULL, gr, NULL, NULL, 0, &e),
                         GD_OK);
        assert_true(fabs(gf[2]) > 1e-3);
        double xr = -(cos(gf[2]) * gf[0] + sin(gf[2]) * gf[1]);
        assert_true(fabs(gr[0] - xr) < 1e-8 * (fabs(gf[0]) + fabs(gf[1])));
        costs_of(models[k], &r, 1, 0, NULL, &b);
        assert_true(fabs(b.net_x - gr[0]) < 1e-12 * fabs(gr[0]) + 1e-15);
        gd_gait_free(&f);
        gd_gait_free(&r);
    }
}

/* Purcell's G goes with c_t L^3, so L with sqrt(c_t) lambda^(3/2); the
 * perfect fluid's with rho L^4, so L with sqrt(rho) lambda^2.  Efficiency
 * is |x| / L with x ~ lambda. */
static void test_scaling_with_units(void **state)
{
    (void)state;
    const gd_model_t *models[2] = {&purcell, &fluid_1_2};
    for (int k = 0; k < 2; k++) {
        gd_model_t s = *models[k];
        double lambda = 3.7, mu = 0.2, factor;
        for (int i = 0; i < 3; i++)
            s.links[i] *= lambda;
        if (k == 0) {
            scale_param(&s, "drag_coefficient", mu);
            factor = sqrt(mu) * pow(lambda, 1.5);
        } else {
            scale_param(&s, "fluid_density", mu);
            scale_param(&s, "body_density", mu);
            factor = sqrt(mu) * lambda * lambda;
        }
        gd_gait_t g;
        circle(&g, 0.9, 0.1, 0.2, 0.5, GD_DIR_CCW);
        gd_costs_t a, b;
        costs_of(models[k], &g, 1, 0, NULL, &a);
        costs_of(&s, &g, 1, 0, NULL, &b);
        assert_true(fabs(b.metric_length - factor * a.metric_length) < 1e-10 * b.metric_length);
        assert_true(b.coordinate_length == a.coordinate_length);
        assert_true(fabs(b.efficiency - a.efficiency * lambda / factor) < 1e-8 * b.efficiency);
        gd_gait_free(&g);
    }
}

static void test_bad_input(void **state)
{
    (void)state;
    gd_gait_t g;
    circle(&g, 1, 0, 0, 0, GD_DIR_CCW);
    gd_costs_t c;
    double law[4][2];
    const double bad_periods[4] = {0, -1, NAN, INFINITY};
    for (int i = 0; i < 4; i++) {
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_costs_of_gait(&purcell, NULL, &g, NULL, NULL, bad_periods[i], 0, NULL,
                                          NULL, &c, &e), GD_EINVAL);
        assert_string_equal(e.field, "period");
    }
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_costs_of_gait(&purcell, NULL, &g, NULL, NULL, 1, 1, law, NULL, &c, &e),
                     GD_EINVAL);
    /* indefinite and negative constant metrics */
    const double G[2][2][2] = {{{1, 2}, {2, 1}}, {{-1, 0}, {0, -2}}};
    gd_curve_t cv = gd_curve_of_gait(&g);
    gd_lengths_t len;
    for (int i = 0; i < 2; i++) {
        gd_error_init(&e);
        assert_int_equal(gd_costs_lengths(&cv, constant_metric, G[i], NULL, 0, NULL, NULL, &len,
                                          &e), GD_ESINGULAR);
        assert_non_null(strstr(e.text, "not positive definite"));
    }
    gd_gait_free(&g);
}

static void test_cancelled_budget(void **state)
{
    (void)state;
    gd_gait_t g;
    circle(&g, 1, 0, 0, 0, GD_DIR_CCW);
    atomic_int flag = 1;
    gd_budget_t b = gd_budget_deadline(0);
    b.cancel = &flag;
    gd_costs_t c;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_costs_of_gait(&purcell, NULL, &g, NULL, NULL, 1, 0, NULL, &b, &c, &e),
                     GD_ECANCELLED);
    gd_gait_free(&g);
}

typedef struct {
    int n, monotone, saw_costs;
    double last;
} progress_t;

static void on_progress(void *user, double fraction, const char *phase)
{
    progress_t *p = user;
    if (fraction < p->last)
        p->monotone = 0;
    p->last = fraction;
    p->n++;
    if (strcmp(phase, "costs") == 0)
        p->saw_costs = 1;
}

/* Lengths take the first half of the budget's span, the displacement the
 * second: progress never goes back and ends at 1. */
static void test_progress(void **state)
{
    (void)state;
    gd_gait_t g;
    circle(&g, 1, 0.2, 0, 0.3, GD_DIR_CCW);
    progress_t p = {0, 1, 0, 0};
    gd_budget_t b = gd_budget_deadline(0);
    b.progress = on_progress;
    b.progress_user = &p;
    gd_costs_t c;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_costs_of_gait(&purcell, NULL, &g, NULL, NULL, 1, 0, NULL, &b, &c, &e),
                     GD_OK);
    assert_true(p.n >= 2 && p.monotone && p.saw_costs);
    assert_true(p.last == 1.0);
    gd_gait_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_circle_under_constant_metric),
        cmocka_unit_test(test_polygons_are_exact),
        cmocka_unit_test(test_cumulative_length_against_simpson),
        cmocka_unit_test(test_least_energy_and_time_law),
        cmocka_unit_test(test_invariant_under_reparametrisation),
        cmocka_unit_test(test_reversal),
        cmocka_unit_test(test_scaling_with_units),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_cancelled_budget),
        cmocka_unit_test(test_progress),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
