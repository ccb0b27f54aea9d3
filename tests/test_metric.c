/* test_metric: the shape-space metric G = M_ss - M_bs^T M_bb^-1 M_bs
 * (core/metric.h) of both swimmers.
 *
 * - Purcell: phidot^T G phidot is the power dissipated by the whole body,
 *   summed link by link as v_i^T K_i v_i with each link's twist
 *   v_i = Ad(h_i^-1) xi + B_i phidot from the link Jacobians
 *   (core/three_link.h) and xi = A phidot from core/connection.c; the
 *   perfect fluid: (1/2) phidot^T G phidot is the kinetic energy of bodies
 *   plus fluid, (1/2) sum v_i^T K_i v_i.  Random shapes, random parameters.
 * - The Schur complement is the minimum of that power over body velocities
 *   (the body is free, so it moves the cheapest way): any xi other than
 *   A phidot dissipates more.  This and the identity above both fail if the
 *   sign in front of M_bs^T M_bb^-1 M_bs is flipped (then G exceeds the
 *   power by 2 M_bs^T M_bb^-1 M_bs).
 * - dG/dphi_k against Richardson-extrapolated central differences of G.
 * - Frame independence: middle, com_mean and minimum_perturbation give the
 *   same G and dG, and the transformed blocks reproduce each frame's
 *   connection, A' = -M'_bb^-1 M'_bs.
 * - Positive-definiteness checks on hand-made blocks, and bad arguments. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "connection.h"
#include "metric.h"
#include "minpert.h"
#include "model.h"
#include "internal/three_link.h"

/* A small deterministic generator (splitmix64) so failures reproduce. */
static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static double uniform(double lo, double hi)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return lo + (hi - lo) * (double)(z >> 11) / 9007199254740992.0;
}

static const gd_model_desc_t *const descs[2] = {&gd_model_purcell, &gd_model_perfect_fluid};

static void set_param(gd_model_t *m, const char *name, double v)
{
    int i = gd_model_param_index(m->desc, name);
    assert_true(i >= 0);
    m->params[i] = v;
}

/* kind 0: Purcell, 1: perfect fluid. */
static gd_model_t random_model(int kind)
{
    gd_model_t m = gd_model_defaults(descs[kind]);
    double unit = exp(uniform(log(0.1), log(10)));   /* any length unit */
    for (int i = 0; i < 3; i++)
        m.links[i] = unit * uniform(0.3, 2);
    if (kind == 0) {
        set_param(&m, "drag_coefficient", exp(uniform(log(0.01), log(100))));
        set_param(&m, "drag_ratio", uniform(0.5, 5));
    } else {
        set_param(&m, "aspect_ratio", uniform(0.05, 0.9));
        set_param(&m, "fluid_density", uniform(0.2, 5));
        set_param(&m, "body_density", uniform(0.2, 5));
    }
    return m;
}

static void metric(const gd_model_t *m, const gd_frame_t *f, const double phi[2], int order,
                   gd_metric_t *g)
{
    gd_error_t e;
    gd_error_init(&e);
    gd_status_t st = gd_metric_eval(m, f, phi, order, g, &e);
    if (st != GD_OK)
        fail_msg("gd_metric_eval: %s", e.text);
}

static double quad_form(const double g[2][2], const double v[2])
{
    return g[0][0] * v[0] * v[0] + (g[0][1] + g[1][0]) * v[0] * v[1] + g[1][1] * v[1] * v[1];
}

/* sum_i v_i^T K_i v_i for body twist xi and shape velocity phidot. */
static double link_power(const gd_model_t *m, const double phi[2], const double xi[3],
                         const double phidot[2])
{
    double k[3][3];
    gd_model_tensors(m, k);
    double p = 0;
    for (int link = 0; link < 3; link++) {
        double ad[3][3], b[3][2];
        gd_three_link_jacobian(m->links, phi, link, ad, b);
        for (int r = 0; r < 3; r++) {
            double v = b[r][0] * phidot[0] + b[r][1] * phidot[1];
            for (int c = 0; c < 3; c++)
                v += ad[r][c] * xi[c];
            p += k[link][r] * v * v;
        }
    }
    return p;
}

static void body_twist(const gd_model_t *m, const double phi[2], const double phidot[2],
                       double xi[3])
{
    gd_conn_t c;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_connection_eval(m, NULL, phi, 0, &c, &e), GD_OK);
    for (int r = 0; r < 3; r++)
        xi[r] = c.A[0][r][0] * phidot[0] + c.A[0][r][1] * phidot[1];
}

static void check_energy_identity(int kind)
{
    for (int trial = 0; trial < 200; trial++) {
        gd_model_t m = random_model(kind);
        double phi[2] = {uniform(-2.5, 2.5), uniform(-2.5, 2.5)};
        double phidot[2] = {uniform(-1, 1), uniform(-1, 1)};
        gd_metric_t g;
        metric(&m, NULL, phi, 0, &g);
        double xi[3];
        body_twist(&m, phi, phidot, xi);
        double p = link_power(&m, phi, xi, phidot);
        double q = quad_form(g.G[0], phidot);
        if (kind == 0) {
            /* dissipated power: phidot^T G phidot = sum v^T K v */
            assert_true(fabs(q - p) <= 1e-11 * p);
        } else {
            /* kinetic energy of bodies + fluid: (1/2) phidot^T G phidot = (1/2) sum v^T K v */
            assert_true(fabs(0.5 * q - 0.5 * p) <= 1e-11 * 0.5 * p);
        }
        /* symmetric positive definite */
        assert_true(g.G[0][0][1] == g.G[0][1][0]);
        double det = g.G[0][0][0] * g.G[0][1][1] - g.G[0][0][1] * g.G[0][1][0];
        assert_true(g.G[0][0][0] > 0 && det > 0);
    }
}

static void test_purcell_power_is_link_sum(void **state)
{
    (void)state;
    check_energy_identity(0);
}

static void test_fluid_kinetic_energy_is_link_sum(void **state)
{
    (void)state;
    check_energy_identity(1);
}

/* The free body moves with the cheapest xi: any other xi costs more, by
 * exactly delta^T M_bb delta, so P(A phidot + delta) - P(A phidot) is a
 * positive quadratic in delta. */
static void test_schur_is_minimum_over_body_velocity(void **state)
{
    (void)state;
    for (int kind = 0; kind < 2; kind++)
        for (int trial = 0; trial < 50; trial++) {
            gd_model_t m = random_model(kind);
            double phi[2] = {uniform(-2, 2), uniform(-2, 2)};
            double phidot[2] = {uniform(-1, 1), uniform(-1, 1)};
            gd_metric_t g;
            metric(&m, NULL, phi, 0, &g);
            double xi[3];
            body_twist(&m, phi, phidot, xi);
            double q = quad_form(g.G[0], phidot);
            for (int d = 0; d < 6; d++) {
                double x2[3] = {xi[0], xi[1], xi[2]};
                double scale = d % 3 == 2 ? 1.0 / m.links[1] : 1.0;
                x2[d % 3] += (d < 3 ? 0.1 : -0.1) * scale * (fabs(phidot[0]) + fabs(phidot[1]));
                assert_true(link_power(&m, phi, x2, phidot) > q * (1 + 1e-6));
            }
        }
}

static void test_purcell_preset_values(void **state)
{
    (void)state;
    /* At the straight shape the x motion decouples and the chain is
     * symmetric: G is diagonal with equal entries, and positive. */
    const gd_model_t p = {.desc = &gd_model_purcell, .links = {1, 1, 1}, .params = {1, 2}};
    gd_metric_t g;
    metric(&p, NULL, (double[2]){0, 0}, 1, &g);
    assert_true(fabs(g.G[0][0][0] - g.G[0][1][1]) < 1e-14);
    assert_true(g.G[0][0][0] > 0 && g.G[0][0][1] < g.G[0][0][0]);
    /* mirror symmetry phi -> (-phi2, -phi1) with equal outer links swaps
     * the joints: G(phi1, phi2) = P G(-phi2, -phi1) P, P the swap */
    double phi[2] = {0.5, -0.3}, mir[2] = {0.3, -0.5};
    gd_metric_t a, b;
    metric(&p, NULL, phi, 0, &a);
    metric(&p, NULL, mir, 0, &b);
    assert_true(fabs(a.G[0][0][0] - b.G[0][1][1]) < 1e-13);
    assert_true(fabs(a.G[0][1][1] - b.G[0][0][0]) < 1e-13);
    assert_true(fabs(a.G[0][0][1] - b.G[0][1][0]) < 1e-13);
    print_message("purcell G(0, 0) = [[%.17g, %.17g], [%.17g, %.17g]]\n", g.G[0][0][0],
                  g.G[0][0][1], g.G[0][1][0], g.G[0][1][1]);
    print_message("purcell G(0.5, -0.3) = [[%.17g, %.17g], [%.17g, %.17g]]\n", a.G[0][0][0],
                  a.G[0][0][1], a.G[0][1][0], a.G[0][1][1]);
}

/* Central differences with steps h and h/2, Richardson-combined: error
 * O(h^4) ~ 1e-10 relative at h = 1e-2, far below the tolerance and far
 * above the rounding of the exact derivative. */
static void check_derivatives(const gd_model_t *m, const gd_frame_t *f, const double phi[2])
{
    gd_metric_t g;
    metric(m, f, phi, 1, &g);
    double scale = fabs(g.G[0][0][0]) + fabs(g.G[0][1][1]);
    for (int k = 0; k < 2; k++) {
        double est[2][2][2];
        for (int s = 0; s < 2; s++) {
            double h = s == 0 ? 1e-2 : 5e-3;
            double pp[2] = {phi[0], phi[1]}, pm[2] = {phi[0], phi[1]};
            pp[k] += h;
            pm[k] -= h;
            gd_metric_t gp, gm;
            metric(m, f, pp, 0, &gp);
            metric(m, f, pm, 0, &gm);
            for (int i = 0; i < 2; i++)
                for (int j = 0; j < 2; j++)
                    est[s][i][j] = (gp.G[0][i][j] - gm.G[0][i][j]) / (2 * h);
        }
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++) {
                double ref = (4 * est[1][i][j] - est[0][i][j]) / 3;
                if (!(fabs(g.G[1 + k][i][j] - ref) <= 1e-7 * scale))
                    fail_msg("dG/dphi%d[%d][%d] = %.12g, differences %.12g", k + 1, i, j,
                             g.G[1 + k][i][j], ref);
            }
    }
}

static void test_derivatives_match_differences(void **state)
{
    (void)state;
    const gd_frame_t com_mean = {.kind = GD_FRAME_COM_MEAN, .name = "com_mean"};
    for (int kind = 0; kind < 2; kind++)
        for (int trial = 0; trial < 20; trial++) {
            gd_model_t m = random_model(kind);
            double phi[2] = {uniform(-2, 2), uniform(-2, 2)};
            check_derivatives(&m, NULL, phi);
            check_derivatives(&m, &com_mean, phi);
        }
}

static void check_same_metric(const gd_model_t *m, const gd_frame_t *f, const double phi[2])
{
    gd_metric_t a, b;
    metric(m, NULL, phi, 1, &a);
    metric(m, f, phi, 1, &b);
    double scale = fabs(a.G[0][0][0]) + fabs(a.G[0][1][1]);
    for (int d = 0; d < 3; d++)
        assert_true(b.G[d][0][1] == b.G[d][1][0]);
    for (int d = 0; d < 3; d++)
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                if (!(fabs(a.G[d][i][j] - b.G[d][i][j]) <= 1e-10 * scale))
                    fail_msg("frame %s: G[%d][%d][%d] = %.15g, middle %.15g", f->name, d, i, j,
                             b.G[d][i][j], a.G[d][i][j]);
    /* the transformed blocks are that frame's connection */
    gd_metric_blocks_t bl;
    gd_metric_t g;
    double ap[3][2];
    gd_conn_t c;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_metric_blocks(m, f, phi, 0, &bl, &e), GD_OK);
    assert_int_equal(gd_metric_schur(&bl, phi, &g, ap, &e), GD_OK);
    assert_int_equal(gd_connection_eval(m, f, phi, 0, &c, &e), GD_OK);
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 2; k++)
            assert_true(fabs(ap[r][k] - c.A[0][r][k]) <= 1e-10 * (1 + fabs(c.A[0][r][k])));
    /* and the frame changed something (otherwise this proves nothing) */
    gd_metric_blocks_t mid;
    assert_int_equal(gd_metric_blocks(m, NULL, phi, 0, &mid, &e), GD_OK);
    assert_true(fabs(mid.mss[0][0][0] - bl.mss[0][0][0]) > 1e-6 * scale);
}

static void test_frame_independence(void **state)
{
    (void)state;
    const gd_frame_t com_mean = {.kind = GD_FRAME_COM_MEAN, .name = "com_mean"};
    const gd_model_t models[2] = {
        {.desc = &gd_model_purcell, .links = {1, 1, 1}, .params = {1, 2}},
        {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3}, .params = {0.2, 1, 1}},
    };
    for (int i = 0; i < 2; i++) {
        double reg[2][2] = {{-2, 2}, {-2, 2}};
        gd_minpert_field_t *field = NULL;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_minpert_solve(&models[i], (const double (*)[2])reg, 21, NULL, &field, &e),
                         GD_OK);
        gd_frame_t mp = gd_minpert_frame(field);
        for (int t = 0; t < 10; t++) {
            double phi[2] = {uniform(-1.8, 1.8), uniform(-1.8, 1.8)};
            check_same_metric(&models[i], &com_mean, phi);
            check_same_metric(&models[i], &mp, phi);
        }
        gd_minpert_free(field);
    }
}

static void test_not_positive_definite(void **state)
{
    (void)state;
    gd_metric_blocks_t bl;
    memset(&bl, 0, sizeof bl);
    double phi[2] = {0.1, 0.2};
    for (int i = 0; i < 3; i++)
        bl.mbb[0][i][i] = 1;
    bl.mss[0][0][0] = bl.mss[0][1][1] = 1;
    gd_metric_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_metric_schur(&bl, phi, &g, NULL, &e), GD_OK);
    assert_true(g.G[0][0][0] == 1 && g.G[0][1][1] == 1);

    /* M_bb indefinite */
    bl.mbb[0][2][2] = -1;
    gd_error_init(&e);
    assert_int_equal(gd_metric_schur(&bl, phi, &g, NULL, &e), GD_ESINGULAR);
    assert_non_null(strstr(e.text, "M_bb"));
    assert_non_null(strstr(e.text, "not positive definite"));

    /* M_bb fine, but the coupling exceeds the shape block: G = 1 - 4 < 0 */
    bl.mbb[0][2][2] = 1;
    bl.mbs[0][0][0] = 2;
    gd_error_init(&e);
    assert_int_equal(gd_metric_schur(&bl, phi, &g, NULL, &e), GD_ESINGULAR);
    assert_non_null(strstr(e.text, "metric G"));
    assert_non_null(strstr(e.text, "not positive definite"));

    /* positive semi-definite only (a free direction) is refused too */
    bl.mbs[0][0][0] = 1;
    gd_error_init(&e);
    assert_int_equal(gd_metric_schur(&bl, phi, &g, NULL, &e), GD_ESINGULAR);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    const gd_model_t p = {.desc = &gd_model_purcell, .links = {1, 1, 1}, .params = {1, 2}};
    gd_metric_t g;
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_metric_eval(&p, NULL, (double[2]){0, 0}, 2, &g, &e), GD_EINVAL);
    gd_error_init(&e);
    assert_int_equal(gd_metric_eval(&p, NULL, (double[2]){NAN, 0}, 0, &g, &e), GD_EINVAL);
    gd_model_t bad = p;
    bad.links[1] = -1;
    gd_error_init(&e);
    assert_int_equal(gd_metric_eval(&bad, NULL, (double[2]){0, 0}, 0, &g, &e), GD_EINVAL);
    assert_string_equal(e.field, "/links/1");
}

/* G carries the units of the tensors times length^2: links x lambda and
 * drag x mu multiply Purcell's G by mu lambda^3; densities x mu multiply the
 * perfect fluid's by mu lambda^4. */
static void test_units(void **state)
{
    (void)state;
    for (int kind = 0; kind < 2; kind++) {
        gd_model_t m = random_model(kind), s = m;
        double lambda = 2.5, mu = 3;
        for (int i = 0; i < 3; i++)
            s.links[i] *= lambda;
        double factor;
        if (kind == 0) {
            set_param(&s, "drag_coefficient", mu * gd_model_param(&m, "drag_coefficient"));
            factor = mu * pow(lambda, 3);
        } else {
            set_param(&s, "fluid_density", mu * gd_model_param(&m, "fluid_density"));
            set_param(&s, "body_density", mu * gd_model_param(&m, "body_density"));
            factor = mu * pow(lambda, 4);
        }
        double phi[2] = {0.7, -1.1};
        gd_metric_t a, b;
        metric(&m, NULL, phi, 1, &a);
        metric(&s, NULL, phi, 1, &b);
        for (int d = 0; d < 3; d++)
            for (int i = 0; i < 2; i++)
                for (int j = 0; j < 2; j++)
                    assert_true(fabs(b.G[d][i][j] - factor * a.G[d][i][j]) <=
                                1e-12 * factor * (fabs(a.G[0][0][0]) + fabs(a.G[0][1][1])));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_purcell_power_is_link_sum),
        cmocka_unit_test(test_fluid_kinetic_energy_is_link_sum),
        cmocka_unit_test(test_schur_is_minimum_over_body_velocity),
        cmocka_unit_test(test_purcell_preset_values),
        cmocka_unit_test(test_derivatives_match_differences),
        cmocka_unit_test(test_frame_independence),
        cmocka_unit_test(test_not_positive_definite),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_units),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
