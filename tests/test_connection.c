/* test_connection: the local connection of both models in the middle frame.
 *
 * - balance: A substituted back gives zero net force and torque (Purcell) or
 *   zero net momentum (perfect fluid), computed here link by link from each
 *   link's velocity in the world, with the link tensors written out again from
 *   the physics (not through core/three_link or the model files);
 * - symmetries derived below for equal outer links;
 * - the straight-shape Purcell connection against a closed form derived by hand;
 * - bad parameters and shapes give errors naming the field;
 * - the PMP's order-2 path (gd_connection_middle_pmp) gives the bits of
 *   gd_connection_eval for every entry it writes, and gd_connection_eval at
 *   order 1 (the same written-out path) those of the general solve. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "connection.h"
#include "internal/conn_outer.h"
#include "internal/three_link.h"

static gd_model_t purcell(double lr, double lm, double lf, double ratio, double ct)
{
    gd_model_t m = {.desc = &gd_model_purcell, .links = {lr, lm, lf}, .params = {ct, ratio}};
    return m;
}

static gd_model_t fluid(double lr, double lm, double lf, double alpha, double rf, double rb)
{
    gd_model_t m = {.desc = &gd_model_perfect_fluid, .links = {lr, lm, lf}, .params = {alpha, rf, rb}};
    return m;
}

static void eval0(const gd_model_t *m, double p1, double p2, double a[3][2])
{
    gd_conn_t c;
    gd_error_t e;
    gd_error_init(&e);
    double phi[2] = {p1, p2};
    assert_int_equal(gd_connection_eval(m, NULL, phi, 0, &c, &e), GD_OK);
    memcpy(a, c.A[0], sizeof c.A[0]);
}

/* Link geometry from the joints, in the middle frame: the rear link points
 * along (cos phi1, -sin phi1) (angle -phi1) and ends at the rear joint
 * (-L_m/2, 0); the front link starts at the front joint (L_m/2, 0) along
 * (cos phi2, sin phi2). */
typedef struct {
    double c[2], u[2];     /* centre, unit vector along the link */
    double dc[2], omega;   /* centre velocity relative to the middle frame, angular rate in world */
} link_motion_t;

static void links_motion(const double L[3], const double phi[2], const double dphi[2],
                         const double xi[3], link_motion_t lk[3])
{
    double c1 = cos(phi[0]), s1 = sin(phi[0]), c2 = cos(phi[1]), s2 = sin(phi[1]);
    lk[0].u[0] = c1;
    lk[0].u[1] = -s1;
    lk[0].c[0] = -L[1] / 2 - L[0] / 2 * c1;
    lk[0].c[1] = L[0] / 2 * s1;
    lk[0].dc[0] = L[0] / 2 * s1 * dphi[0];
    lk[0].dc[1] = L[0] / 2 * c1 * dphi[0];
    lk[0].omega = xi[2] - dphi[0];
    lk[1].u[0] = 1;
    lk[1].u[1] = 0;
    lk[1].c[0] = lk[1].c[1] = 0;
    lk[1].dc[0] = lk[1].dc[1] = 0;
    lk[1].omega = xi[2];
    lk[2].u[0] = c2;
    lk[2].u[1] = s2;
    lk[2].c[0] = L[1] / 2 + L[2] / 2 * c2;
    lk[2].c[1] = L[2] / 2 * s2;
    lk[2].dc[0] = -L[2] / 2 * s2 * dphi[1];
    lk[2].dc[1] = L[2] / 2 * c2 * dphi[1];
    lk[2].omega = xi[2] + dphi[1];
}

/* With the world frame momentarily on the middle frame, a link centre moves at
 * v = (v_x, v_y) + omega z x c + dc/dt.  Its (longitudinal, lateral, angular)
 * "load" is -K (v.u, v.n, omega_i) (drag) or +K (...) (momentum); either way
 * the balance is sum of the loads' force and moment about the origin = 0. */
static void net_load(const double L[3], const double k[3][3], const double phi[2],
                     const double dphi[2], const double xi[3], double net[3], double *scale)
{
    link_motion_t lk[3];
    links_motion(L, phi, dphi, xi, lk);
    net[0] = net[1] = net[2] = 0;
    *scale = 0;
    for (int i = 0; i < 3; i++) {
        double v[2] = {xi[0] - xi[2] * lk[i].c[1] + lk[i].dc[0],
                       xi[1] + xi[2] * lk[i].c[0] + lk[i].dc[1]};
        double n[2] = {-lk[i].u[1], lk[i].u[0]};
        double vl = v[0] * lk[i].u[0] + v[1] * lk[i].u[1];
        double vn = v[0] * n[0] + v[1] * n[1];
        double f[2] = {k[i][0] * vl * lk[i].u[0] + k[i][1] * vn * n[0],
                       k[i][0] * vl * lk[i].u[1] + k[i][1] * vn * n[1]};
        double tau = k[i][2] * lk[i].omega + lk[i].c[0] * f[1] - lk[i].c[1] * f[0];
        net[0] += f[0];
        net[1] += f[1];
        net[2] += tau;
        *scale = fmax(*scale, fmax(fabs(f[0]) + fabs(f[1]), fabs(tau)));
    }
}

/* The tensors from the physics: RFT drag per unit length c_t, c_n = ratio c_t,
 * rotational drag c_n L^3/12; ellipse (a = L/2, b = alpha a) of density rho_b
 * with added mass pi rho_f (b^2, a^2, (a^2 - b^2)^2 / 8). */
static void tensors(const gd_model_t *m, double k[3][3])
{
    for (int i = 0; i < 3; i++) {
        double l = m->links[i];
        if (m->desc == &gd_model_purcell) {
            double ct = gd_model_param(m, "drag_coefficient");
            double cn = ct * gd_model_param(m, "drag_ratio");
            k[i][0] = ct * l;
            k[i][1] = cn * l;
            k[i][2] = cn * pow(l, 3) / 12;
        } else {
            double rf = gd_model_param(m, "fluid_density");
            double a = l / 2, b = gd_model_param(m, "aspect_ratio") * a;
            double mass = gd_model_param(m, "body_density") * M_PI * a * b;
            k[i][0] = mass + M_PI * rf * b * b;
            k[i][1] = mass + M_PI * rf * a * a;
            k[i][2] = mass * (a * a + b * b) / 4 + M_PI * rf * pow(a * a - b * b, 2) / 8;
        }
    }
}

static void test_balance(void **state)
{
    (void)state;
    gd_model_t models[] = {
        purcell(1, 1, 1, 2, 1), purcell(0.7, 1.9, 1.3, 1.4, 3.0), purcell(2, 0.5, 0.3, 5, 0.2),
        fluid(1.0 / 3, 1, 1.0 / 3, 0.2, 1, 1), fluid(1.4, 0.8, 0.5, 0.6, 2.0, 0.3),
        fluid(0.5, 1, 0.5, 1.0, 1, 1),
    };
    srand(12345);
    for (size_t mi = 0; mi < sizeof models / sizeof models[0]; mi++) {
        double k[3][3];
        tensors(&models[mi], k);
        for (int trial = 0; trial < 200; trial++) {
            double phi[2], dphi[2], a[3][2], xi[3], net[3], scale;
            for (int j = 0; j < 2; j++) {
                phi[j] = 6.0 * rand() / RAND_MAX - 3.0;
                dphi[j] = 4.0 * rand() / RAND_MAX - 2.0;
            }
            eval0(&models[mi], phi[0], phi[1], a);
            for (int r = 0; r < 3; r++)
                xi[r] = a[r][0] * dphi[0] + a[r][1] * dphi[1];
            net_load(models[mi].links, k, phi, dphi, xi, net, &scale);
            for (int r = 0; r < 3; r++)
                assert_true(fabs(net[r]) <= 1e-12 * scale);
            /* not vacuous: without the body motion the loads do not cancel */
            double still[3] = {0, 0, 0};
            net_load(models[mi].links, k, phi, dphi, still, net, &scale);
            assert_true(fabs(net[0]) + fabs(net[1]) + fabs(net[2]) > 1e-6 * scale);
        }
    }
}

/* Symmetries for equal outer links.
 * Top-bottom mirror (y -> -y): every link angle changes sign, so the shape
 * phi maps to -phi and phidot to -phidot, while the body velocity maps to
 * (v_x, -v_y, -omega).  A(-phi)(-phidot) = diag(1,-1,-1) A(phi) phidot gives
 *   A_x(-phi) = -A_x(phi),  A_y(-phi) = A_y(phi),  A_theta(-phi) = A_theta(phi).
 * Front-back mirror (x -> -x with rear and front relabelled): the middle
 * frame is unchanged (still pointing from the new rear to the new front), the
 * old front link at +phi2 becomes the new rear link at angle -phi2, so
 * (phi1, phi2) -> (phi2, phi1), and (v_x, v_y, omega) -> (-v_x, v_y, -omega):
 *   A(phi2, phi1) = diag(-1, 1, -1) A(phi1, phi2) P,  P = column swap.
 * At phi = 0 both together demand A_x = 0, A_y1 = A_y2, A_theta1 = -A_theta2. */
static void test_symmetries(void **state)
{
    (void)state;
    gd_model_t models[] = {purcell(1, 1, 1, 2, 1), purcell(0.6, 1.5, 0.6, 1.3, 2),
                           fluid(1.0 / 3, 1, 1.0 / 3, 0.2, 1, 1), fluid(0.5, 1, 0.5, 0.2, 1, 1),
                           fluid(0.8, 1, 0.8, 0.5, 1.5, 0.7)};
    for (size_t mi = 0; mi < sizeof models / sizeof models[0]; mi++) {
        for (double p1 = -2.5; p1 <= 2.5; p1 += 0.5)
            for (double p2 = -2.5; p2 <= 2.5; p2 += 0.5) {
                double a[3][2], m[3][2], s[3][2];
                eval0(&models[mi], p1, p2, a);
                eval0(&models[mi], -p1, -p2, m);
                eval0(&models[mi], p2, p1, s);
                for (int c = 0; c < 2; c++) {
                    assert_true(fabs(m[0][c] + a[0][c]) < 1e-13);
                    assert_true(fabs(m[1][c] - a[1][c]) < 1e-13);
                    assert_true(fabs(m[2][c] - a[2][c]) < 1e-13);
                    assert_true(fabs(s[0][c] + a[0][1 - c]) < 1e-13);
                    assert_true(fabs(s[1][c] - a[1][1 - c]) < 1e-13);
                    assert_true(fabs(s[2][c] + a[2][1 - c]) < 1e-13);
                }
            }
        double z[3][2];
        eval0(&models[mi], 0, 0, z);
        assert_true(fabs(z[0][0]) < 1e-15 && fabs(z[0][1]) < 1e-15);
        assert_true(fabs(z[1][0] - z[1][1]) < 1e-15);
        assert_true(fabs(z[2][0] + z[2][1]) < 1e-15);
        assert_true(fabs(z[2][0]) > 1e-3); /* the structure is not all zeros */
    }
}

/* Purcell at phi = (0, 0), derived by hand.  All links lie on the x axis,
 * link centres at x_r = -(L_m + L_r)/2, 0, x_f = (L_m + L_f)/2.  A rear
 * joint rate turns the rear link (angle -phi1) about the rear joint, moving
 * its centre laterally by +L_r/2 per unit phi1dot; the front centre moves by
 * +L_f/2 per unit phi2dot.  Lateral link velocities:
 *   w_r = v_y + omega x_r + L_r phi1dot/2,  w_m = v_y,  w_f = v_y + omega x_f + L_f phi2dot/2;
 * angular: omega - phi1dot, omega, omega + phi2dot.
 * Longitudinal force: c_t v_x (L_r + L_m + L_f) = 0, so A_x = 0.  Lateral
 * force and moment about the origin (dividing by c_n, so neither c_t nor the
 * drag ratio survives):
 *   sum L_i w_i = 0,  sum (x_i L_i w_i + L_i^3/12 omega_i) = 0,
 * i.e. [[L, S1], [S1, S2]] (v_y, omega) = b with L = sum L_i,
 * S1 = L_r x_r + L_f x_f, S2 = L_r x_r^2 + L_f x_f^2 + sum L_i^3 / 12 and
 *   b(phi1dot) = (-L_r^2/2, -x_r L_r^2/2 + L_r^3/12),
 *   b(phi2dot) = (-L_f^2/2, -x_f L_f^2/2 - L_f^3/12).
 * For three unit links this is A_y = (-1/6, -1/6), A_theta = (7/27, -7/27). */
static void closed_form_straight(const double l[3], double a[3][2])
{
    double lr = l[0], lm = l[1], lf = l[2];
    double xr = -(lm + lr) / 2, xf = (lm + lf) / 2, lt = lr + lm + lf;
    double s1 = lr * xr + lf * xf;
    double s2 = lr * xr * xr + lf * xf * xf + (pow(lr, 3) + pow(lm, 3) + pow(lf, 3)) / 12;
    double b[2][2] = {{-lr * lr / 2, -xr * lr * lr / 2 + pow(lr, 3) / 12},
                      {-lf * lf / 2, -xf * lf * lf / 2 - pow(lf, 3) / 12}};
    double det = lt * s2 - s1 * s1;
    for (int c = 0; c < 2; c++) {
        a[0][c] = 0;
        a[1][c] = (s2 * b[c][0] - s1 * b[c][1]) / det;
        a[2][c] = (lt * b[c][1] - s1 * b[c][0]) / det;
    }
}

static void test_purcell_straight_closed_form(void **state)
{
    (void)state;
    const double lengths[][3] = {{1, 1, 1}, {0.5, 2, 1.5}, {3, 1, 0.2}, {1e-2, 5e-2, 3e-2}};
    const double ratios[] = {0.5, 1, 2, 7};
    for (size_t i = 0; i < sizeof lengths / sizeof lengths[0]; i++)
        for (size_t j = 0; j < sizeof ratios / sizeof ratios[0]; j++) {
            gd_model_t m = purcell(lengths[i][0], lengths[i][1], lengths[i][2], ratios[j], 0.8);
            double a[3][2], want[3][2];
            eval0(&m, 0, 0, a);
            closed_form_straight(lengths[i], want);
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 2; c++)
                    assert_true(fabs(a[r][c] - want[r][c]) <= 1e-13 * (1 + fabs(want[r][c])));
        }
    gd_model_t unit = purcell(1, 1, 1, 2, 1);
    double a[3][2];
    eval0(&unit, 0, 0, a);
    assert_true(fabs(a[1][0] + 1.0 / 6) < 1e-15 && fabs(a[2][0] - 7.0 / 27) < 1e-15);
}

/* Rescaling every length by s scales the translational rows by s and leaves
 * the rotational row alone (A maps radians to lengths and radians); scaling
 * the drag coefficient or both densities changes nothing. */
static void test_scaling(void **state)
{
    (void)state;
    const double s = 3.7;
    gd_model_t p = purcell(0.7, 1.1, 0.9, 1.6, 1), ps = purcell(0.7 * s, 1.1 * s, 0.9 * s, 1.6, 9);
    gd_model_t f = fluid(0.4, 1, 0.6, 0.3, 1, 2), fs = fluid(0.4 * s, s, 0.6 * s, 0.3, 5, 10);
    const gd_model_t *pairs[2][2] = {{&p, &ps}, {&f, &fs}};
    for (int q = 0; q < 2; q++) {
        double a[3][2], b[3][2];
        eval0(pairs[q][0], 0.4, -1.1, a);
        eval0(pairs[q][1], 0.4, -1.1, b);
        for (int c = 0; c < 2; c++) {
            assert_true(fabs(b[0][c] - s * a[0][c]) < 1e-13 * s);
            assert_true(fabs(b[1][c] - s * a[1][c]) < 1e-13 * s);
            assert_true(fabs(b[2][c] - a[2][c]) < 1e-13);
        }
    }
}

static void expect_invalid(const gd_model_t *m, const char *field)
{
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_model_validate(m, &e), GD_EINVAL);
    assert_string_equal(e.field, field);
    gd_conn_t c;
    double phi[2] = {0.1, 0.2};
    gd_error_init(&e);
    assert_int_equal(gd_connection_eval(m, NULL, phi, 0, &c, &e), GD_EINVAL);
    assert_string_equal(e.field, field);
}

static void test_bad_parameters(void **state)
{
    (void)state;
    gd_model_t m = purcell(1, 1, 1, 2, 1);
    m.links[1] = -1;
    expect_invalid(&m, "/links/1");
    m.links[1] = NAN;
    expect_invalid(&m, "/links/1");
    m.links[1] = INFINITY;
    expect_invalid(&m, "/links/1");
    m.links[1] = 0;
    expect_invalid(&m, "/links/1");
    m = purcell(1, 1, 5000, 2, 1);
    expect_invalid(&m, "/links");
    m = purcell(1, 1, 1, 0, 1);
    expect_invalid(&m, "/drag_ratio");
    m = purcell(1, 1, 1, 2, -1);
    expect_invalid(&m, "/drag_coefficient");
    gd_model_t f = fluid(1, 1, 1, 0, 1, 1);
    expect_invalid(&f, "/aspect_ratio");
    f = fluid(1, 1, 1, 1.5, 1, 1);
    expect_invalid(&f, "/aspect_ratio");
    f = fluid(1, 1, 1, 0.2, -1, 1);
    expect_invalid(&f, "/fluid_density");
    f = fluid(1, 1, 1, 0.2, 0, 1);
    expect_invalid(&f, "/fluid_density");
    f = fluid(1, 1, 1, 0.2, 1, 0);
    expect_invalid(&f, "/body_density");
    f.desc = NULL;
    expect_invalid(&f, "/type");

    gd_model_t ok = purcell(1, 1, 1, 2, 1);
    gd_conn_t c;
    gd_error_t e;
    double bad[2] = {NAN, 0}, good[2] = {0, 0};
    gd_error_init(&e);
    assert_int_equal(gd_connection_eval(&ok, NULL, bad, 0, &c, &e), GD_EINVAL);
    assert_string_equal(e.field, "phi");
    gd_error_init(&e);
    assert_int_equal(gd_connection_eval(&ok, NULL, good, 4, &c, &e), GD_EINVAL);
    gd_error_init(&e);
    assert_int_equal(gd_connection_eval(&ok, NULL, good, -1, &c, &e), GD_EINVAL);
}

/* The edges of the valid ranges still give finite answers at every order:
 * a nearly empty fluid (the body's own inertia dominates), a nearly massless
 * body, circular links, tiny and huge lengths and drag ratios. */
static void test_extreme_but_valid(void **state)
{
    (void)state;
    gd_model_t models[] = {fluid(1, 1, 1, 1.0, 1e-6, 1), fluid(1, 1, 1, 1e-3, 1, 1e-6),
                           purcell(1e-6, 1e-3, 1e-6, 0.01, 1e-9), purcell(1e6, 1e6, 1e6, 100, 1e9)};
    for (size_t i = 0; i < sizeof models / sizeof models[0]; i++)
        for (double p = -3; p <= 3; p += 0.75) {
            gd_conn_t c;
            gd_error_t e;
            gd_error_init(&e);
            double phi[2] = {p, -0.5 * p};
            assert_int_equal(gd_connection_eval(&models[i], NULL, phi, 3, &c, &e), GD_OK);
            for (int d = 0; d < GD_NDERIV; d++)
                for (int r = 0; r < 3; r++)
                    for (int k = 0; k < 2; k++)
                        assert_true(isfinite(c.A[d][r][k]));
        }
}

/* Guards the unit independence of the singularity test: M_bb's theta row
 * and column carry one more power of length than its force rows, so a
 * pivot test relative to the largest entry depended on the length unit and
 * a valid needle-like perfect-fluid swimmer (aspect ratio 1e-3, a light
 * body in a dense fluid) with links of 1e6 failed as "singular body matrix"
 * at the straight shape, while the same swimmer with unit links did not.
 * Expected: the scaling law of test_scaling (translational rows times s,
 * the rotational row unchanged) at every derivative order, a derivative of
 * order n in phi scaling like its value, to 1e-12 of the largest entry of
 * each row (measured 1.3e-14: rounding, s = 1e6 is not a power of two). */
static void test_unit_independent_singularity_test(void **state)
{
    (void)state;
    const double s = 1e6;
    gd_model_t unit = fluid(1, 1, 1, 1e-3, 1e6, 1e-6), big = fluid(s, s, s, 1e-3, 1e6, 1e-6);
    const double shapes[][2] = {{0, 0}, {0.5, -0.3}, {-2, 1.2}};
    for (size_t q = 0; q < sizeof shapes / sizeof shapes[0]; q++) {
        gd_conn_t a, b;
        gd_error_t e;
        gd_error_init(&e);
        assert_int_equal(gd_connection_eval(&unit, NULL, shapes[q], 3, &a, &e), GD_OK);
        gd_error_init(&e);
        assert_int_equal(gd_connection_eval(&big, NULL, shapes[q], 3, &b, &e), GD_OK);
        for (int r = 0; r < 3; r++) {
            double f = r < 2 ? s : 1, scale = 0;
            for (int d = 0; d < GD_NDERIV; d++)
                for (int k = 0; k < 2; k++)
                    scale = fmax(scale, fabs(a.A[d][r][k]));
            for (int d = 0; d < GD_NDERIV; d++)
                for (int k = 0; k < 2; k++)
                    assert_true(fabs(b.A[d][r][k] - f * a.A[d][r][k]) <= 1e-12 * f * scale);
        }
    }
}

/* The models and shapes of the two bit-for-bit comparisons below: both
 * models, unequal links, links outside [1, 2) (the LU's moment scale is then
 * not 1), shapes with exact zeros (sin 0 = 0: the signs of zero products)
 * and large angles.  for_each_bits_case calls check on every model (with
 * its tensors) and every pair of the angles; it returns the cases run. */
typedef void (*bits_check_fn)(const gd_model_t *m, const double k[3][3], const double phi[2],
                              void *arg);

static size_t for_each_bits_case(bits_check_fn check, void *arg)
{
    const gd_model_t models[] = {purcell(1, 1, 1, 2, 1), purcell(0.7, 1.3, 0.9, 3, 2),
                                 purcell(5, 3, 5, 0.5, 1e3), fluid(1.0 / 3, 1, 1.0 / 3, 0.2, 1, 1),
                                 fluid(1e6, 1e6, 1e6, 1e-3, 1e6, 1e-6), fluid(0.5, 1, 2, 0.3, 2, 0.5)};
    const double angles[] = {0, -0.0, 1e-300, 0.25, -0.7, 1.5707963267948966, 2.9, -3.1, 3.5, 1e-9};
    const size_t na = sizeof angles / sizeof angles[0];
    size_t cases = 0;
    for (size_t mi = 0; mi < sizeof models / sizeof models[0]; mi++) {
        double k[3][3];
        gd_model_tensors(&models[mi], k);
        for (size_t i = 0; i < na; i++)
            for (size_t j = 0; j < na; j++) {
                const double phi[2] = {angles[i], angles[j]};
                check(&models[mi], k, phi, arg);
                cases++;
            }
    }
    return cases;
}

/* The entries gd_connection_middle_pmp writes: (derivative, column). */
static const int pmp_written[][2] = {{GD_D0, 0},  {GD_D0, 1},  {GD_D1, 0},  {GD_D1, 1},
                                     {GD_D2, 0},  {GD_D2, 1},  {GD_D11, 1}, {GD_D12, 0},
                                     {GD_D12, 1}, {GD_D22, 0}};
#define PMP_WRITTEN (sizeof pmp_written / sizeof pmp_written[0])

static void check_pmp_order2(const gd_model_t *m, const double k[3][3], const double phi[2],
                             void *arg)
{
    size_t *compared = arg;
    gd_conn_t c;
    double a[GD_NDERIV][3][2];
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_connection_eval(m, NULL, phi, 2, &c, &e), GD_OK);
    assert_int_equal(gd_connection_middle_pmp(m, k, phi, a, &e), GD_OK);
    for (size_t w = 0; w < PMP_WRITTEN; w++)
        for (int r = 0; r < 3; r++) {
            int d = pmp_written[w][0], col = pmp_written[w][1];
            assert_memory_equal(&a[d][r][col], &c.A[d][r][col], sizeof(double));
            (*compared)++;
        }
}

/* gd_connection_middle_pmp is gd_connection_eval's middle frame at order 2
 * written out for the entries the PMP reads (the same operations, its
 * structural zeros skipped), so it must give the same bits on every case
 * of for_each_bits_case. */
static void test_pmp_order2_bits(void **state)
{
    (void)state;
    size_t compared = 0;
    size_t cases = for_each_bits_case(check_pmp_order2, &compared);
    assert_int_equal(cases, 6 * 10 * 10);
    assert_int_equal(compared, cases * PMP_WRITTEN * 3);
}

static void check_order1(const gd_model_t *m, const double k[3][3], const double phi[2],
                         void *arg)
{
    (void)arg;
    gd_conn_t c;
    gd_outer_jet_t rear, front;
    double a[GD_NDERIV][3][2];
    gd_error_t e;
    gd_error_init(&e);
    assert_int_equal(gd_connection_eval(m, NULL, phi, 1, &c, &e), GD_OK);
    gd_connection_outer_jet(m, k, GD_LINK_REAR, phi[0], 1, &rear);
    gd_connection_outer_jet(m, k, GD_LINK_FRONT, phi[1], 1, &front);
    assert_int_equal(gd_connection_middle_from_outer(m, k, &rear, &front, phi, 1, a, &e), GD_OK);
    assert_memory_equal(c.A, a, 3 * sizeof a[0]);
}

/* gd_connection_eval's middle frame at order 1 runs the same written-out
 * path (its degree-0 and degree-1 solves): the same bits as the outer
 * links' jets and the general solve at order 1 (core/height.c's path),
 * on the same cases. */
static void test_order1_bits(void **state)
{
    (void)state;
    assert_int_equal(for_each_bits_case(check_order1, NULL), 6 * 10 * 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_balance),
        cmocka_unit_test(test_symmetries),
        cmocka_unit_test(test_purcell_straight_closed_form),
        cmocka_unit_test(test_scaling),
        cmocka_unit_test(test_bad_parameters),
        cmocka_unit_test(test_extreme_but_valid),
        cmocka_unit_test(test_unit_independent_singularity_test),
        cmocka_unit_test(test_pmp_order2_bits),
        cmocka_unit_test(test_order1_bits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
