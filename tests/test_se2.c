/* test_se2: the SE(2) group operations of core/se2.
 *
 * Every expectation is a group identity (inverse, associativity, Ad is a
 * homomorphism), the defining differential equation of exp checked by a
 * Richardson-extrapolated finite difference, or the point-velocity argument
 * that defines Ad (a frame rigidly attached at g). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "internal/se2.h"

static const gd_se2_t samples[] = {
    {0, 0, 0}, {1.5, -0.3, 0.7}, {-2, 4, -2.9}, {0.1, 0.2, 3.1}, {3, -1, 1e-6},
};
#define NS (sizeof samples / sizeof samples[0])

static void assert_pose_near(gd_se2_t a, gd_se2_t b, double tol)
{
    assert_true(fabs(a.x - b.x) <= tol);
    assert_true(fabs(a.y - b.y) <= tol);
    assert_true(fabs(gd_angle_wrap(a.theta - b.theta)) <= tol);
}

static void test_inverse_and_compose(void **state)
{
    (void)state;
    gd_se2_t id = {0, 0, 0};
    for (size_t i = 0; i < NS; i++) {
        assert_pose_near(gd_se2_compose(samples[i], gd_se2_inverse(samples[i])), id, 1e-14);
        assert_pose_near(gd_se2_compose(gd_se2_inverse(samples[i]), samples[i]), id, 1e-14);
        for (size_t j = 0; j < NS; j++)
            for (size_t k = 0; k < NS; k++) {
                gd_se2_t a = gd_se2_compose(gd_se2_compose(samples[i], samples[j]), samples[k]);
                gd_se2_t b = gd_se2_compose(samples[i], gd_se2_compose(samples[j], samples[k]));
                assert_pose_near(a, b, 1e-13);
            }
    }
}

/* g h applied to p is g applied to (h applied to p). */
static void test_act(void **state)
{
    (void)state;
    double p[2] = {0.4, -1.3};
    for (size_t i = 0; i < NS; i++)
        for (size_t j = 0; j < NS; j++) {
            double a[2], b[2], t[2];
            gd_se2_act(gd_se2_compose(samples[i], samples[j]), p, a);
            gd_se2_act(samples[j], p, t);
            gd_se2_act(samples[i], t, b);
            assert_true(fabs(a[0] - b[0]) < 1e-13 && fabs(a[1] - b[1]) < 1e-13);
        }
    /* rotation by +pi/2 maps the x axis onto the y axis (counter-clockwise) */
    gd_se2_t r = {0, 0, M_PI / 2};
    double e[2] = {1, 0}, out[2];
    gd_se2_act(r, e, out);
    assert_true(fabs(out[0]) < 1e-15 && fabs(out[1] - 1) < 1e-15);
}

static void matmul3(const double a[3][3], const double b[3][3], double c[3][3])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            c[i][j] = 0;
            for (int k = 0; k < 3; k++)
                c[i][j] += a[i][k] * b[k][j];
        }
}

static void test_adjoint_homomorphism(void **state)
{
    (void)state;
    for (size_t i = 0; i < NS; i++)
        for (size_t j = 0; j < NS; j++) {
            double ag[3][3], ah[3][3], agh[3][3], prod[3][3];
            gd_se2_adjoint(samples[i], ag);
            gd_se2_adjoint(samples[j], ah);
            gd_se2_adjoint(gd_se2_compose(samples[i], samples[j]), agh);
            matmul3(ag, ah, prod);
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++)
                    assert_true(fabs(prod[r][c] - agh[r][c]) < 1e-13);
        }
}

/* Body twist of a path by a Richardson-extrapolated central difference of
 * log(p(t0)^-1 p(t0 + dt)) / dt. */
typedef gd_se2_t (*path_fn)(double t, const void *data);
static void body_twist_fd(path_fn p, const void *data, double t0, double xi[3])
{
    double d[2][3];
    for (int s = 0; s < 2; s++) {
        double h = s == 0 ? 1e-3 : 5e-4;
        gd_se2_t g0inv = gd_se2_inverse(p(t0, data));
        double lp[3], lm[3];
        gd_se2_log(gd_se2_compose(g0inv, p(t0 + h, data)), lp);
        gd_se2_log(gd_se2_compose(g0inv, p(t0 - h, data)), lm);
        for (int i = 0; i < 3; i++)
            d[s][i] = (lp[i] - lm[i]) / (2 * h);
    }
    for (int i = 0; i < 3; i++)
        xi[i] = (4 * d[1][i] - d[0][i]) / 3;
}

typedef struct {
    double xi[3];
    gd_se2_t g;
} attached_t;

/* f(t) = exp(t xi), h(t) = f(t) g: the attached frame h's body twist. */
static gd_se2_t attached_path(double t, const void *data)
{
    const attached_t *a = data;
    double txi[3] = {t * a->xi[0], t * a->xi[1], t * a->xi[2]};
    return gd_se2_compose(gd_se2_exp(txi), a->g);
}

/* xi_h = Ad(g^-1) xi_f (the definition in se2.h), and exp(t xi) has body
 * twist xi at every t (the defining ODE dg/dt = g xi^). */
static void test_adjoint_and_exp_by_motion(void **state)
{
    (void)state;
    attached_t a = {{0.7, -0.4, 1.3}, {1.2, -0.8, 0.6}};
    double fd[3], ad[3][3];
    body_twist_fd(attached_path, &a, 0.0, fd);
    gd_se2_adjoint(gd_se2_inverse(a.g), ad);
    for (int i = 0; i < 3; i++) {
        double want = ad[i][0] * a.xi[0] + ad[i][1] * a.xi[1] + ad[i][2] * a.xi[2];
        assert_true(fabs(fd[i] - want) < 1e-9);
    }
    attached_t e = {{0.7, -0.4, 1.3}, {0, 0, 0}};
    for (double t = 0; t < 3; t += 0.7) {
        body_twist_fd(attached_path, &e, t, fd);
        for (int i = 0; i < 3; i++)
            assert_true(fabs(fd[i] - e.xi[i]) < 1e-9);
    }
}

/* Straight motion: exp of a pure translation is that translation; a half turn
 * at unit speed along x with omega = pi ends at (0, 2/pi) (a semicircle of
 * radius 1/pi turning left). */
static void test_exp_closed_forms(void **state)
{
    (void)state;
    double tr[3] = {2, -3, 0};
    gd_se2_t g = gd_se2_exp(tr);
    assert_pose_near(g, (gd_se2_t){2, -3, 0}, 1e-15);
    double half[3] = {1, 0, M_PI};
    g = gd_se2_exp(half);
    assert_pose_near(g, (gd_se2_t){0, 2 / M_PI, M_PI}, 1e-14);
}

/* The small-angle series and the closed form agree across the switch at
 * |omega| = 1e-4 (their difference is the truncated series term, ~w^6). */
static void test_exp_log_roundtrip(void **state)
{
    (void)state;
    const double ws[] = {0, 1e-9, 9.999e-5, 1.0001e-4, 1e-2, 0.5, -2.5, 3.0};
    for (size_t i = 0; i < sizeof ws / sizeof ws[0]; i++) {
        double xi[3] = {0.3, -1.1, ws[i]}, back[3];
        gd_se2_log(gd_se2_exp(xi), back);
        for (int k = 0; k < 3; k++)
            assert_true(fabs(back[k] - xi[k]) < 1e-13);
    }
    for (size_t i = 0; i < NS; i++) {
        double xi[3];
        gd_se2_log(samples[i], xi);
        assert_pose_near(gd_se2_exp(xi), samples[i], 1e-13);
    }
    double a[3] = {1, 1, 0.99999e-4}, b[3] = {1, 1, 1.00001e-4};
    gd_se2_t ga = gd_se2_exp(a), gb = gd_se2_exp(b);
    /* d(exp)/domega is O(1), so a 2e-9 step moves the pose by ~1e-9 at most */
    assert_true(fabs(ga.x - gb.x) < 1e-8 && fabs(ga.y - gb.y) < 1e-8);
}

static void test_angle_wrap(void **state)
{
    (void)state;
    assert_true(fabs(gd_angle_wrap(3 * M_PI) - M_PI) < 1e-12);
    assert_true(fabs(gd_angle_wrap(-M_PI) - M_PI) < 1e-12);
    assert_true(fabs(gd_angle_wrap(7.0) - (7.0 - 2 * M_PI)) < 1e-12);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_inverse_and_compose),
        cmocka_unit_test(test_act),
        cmocka_unit_test(test_adjoint_homomorphism),
        cmocka_unit_test(test_adjoint_and_exp_by_motion),
        cmocka_unit_test(test_exp_closed_forms),
        cmocka_unit_test(test_exp_log_roundtrip),
        cmocka_unit_test(test_angle_wrap),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
