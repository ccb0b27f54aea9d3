/* test_three_link: the kinematics every three-link model shares
 * (core/internal/three_link.h, paper eq. jacobian) and the three blocks of
 * M = sum J_i^T K_i J_i.
 *
 * - Link poses close the chain: each outer link's inner end sits on its
 *   joint of the middle link.
 * - B_i = h_i^-1 dh_i/dphi is the central difference of the pose (error
 *   O(d^2) ~ 1e-10 at d = 1e-5, plus rounding 1e-11 / d: bound 1e-8).
 * - The link body twist J_i (xi, phidot) = Ad(h_i^-1) xi + B_i phidot is the
 *   central difference of the world pose g(t) h_i(phi(t)) with g(t) =
 *   exp(t xi) (same error budget).
 * - M_bb and M_bs of gd_three_link_blocks and M_ss of
 *   gd_three_link_shape_block equal the blocks of sum J_i^T K_i J_i
 *   assembled from the Jacobians, to rounding (1e-13 relative).
 * - For Purcell's swimmer M_ss is the drag of an outer link turning about
 *   its joint: int_0^L c_n s^2 ds = c_n L^3 / 3. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "internal/three_link.h"
#include "model.h"
#include "internal/se2.h"

static const double shapes[][2] = {{0, 0}, {0.4, -0.3}, {1.2, 0.9}, {-2, 1.5}, {2.9, -2.7}};
static const double links_set[][3] = {{1, 1, 1}, {0.6, 1.3, 0.9}, {1.0 / 3, 1, 1.0 / 3}};
#define NSHAPES (sizeof shapes / sizeof shapes[0])
#define NLINKS (sizeof links_set / sizeof links_set[0])
#define FD_STEP 1e-5
#define FD_TOL 1e-8

static void test_chain_closes(void **state)
{
    (void)state;
    for (size_t l = 0; l < NLINKS; l++)
        for (size_t s = 0; s < NSHAPES; s++) {
            const double *L = links_set[l];
            gd_se2_t mid = gd_three_link_pose(L, shapes[s], GD_LINK_MIDDLE);
            assert_true(mid.x == 0 && mid.y == 0 && mid.theta == 0);
            gd_se2_t r = gd_three_link_pose(L, shapes[s], GD_LINK_REAR);
            gd_se2_t f = gd_three_link_pose(L, shapes[s], GD_LINK_FRONT);
            /* the rear link's front end and the front link's back end */
            double re[2] = {r.x + L[0] / 2 * cos(r.theta), r.y + L[0] / 2 * sin(r.theta)};
            double fe[2] = {f.x - L[2] / 2 * cos(f.theta), f.y - L[2] / 2 * sin(f.theta)};
            assert_true(fabs(re[0] + L[1] / 2) < 1e-15 && fabs(re[1]) < 1e-15);
            assert_true(fabs(fe[0] - L[1] / 2) < 1e-15 && fabs(fe[1]) < 1e-15);
            /* phi1 = theta_middle - theta_rear, phi2 = theta_front - theta_middle */
            assert_true(r.theta == -shapes[s][0] && f.theta == shapes[s][1]);
        }
}

/* body twist of a pose curve from its central difference: R^T dp, dtheta */
static void fd_twist(gd_se2_t minus, gd_se2_t mid, gd_se2_t plus, double d, double tw[3])
{
    double dx = (plus.x - minus.x) / (2 * d), dy = (plus.y - minus.y) / (2 * d);
    double c = cos(mid.theta), s = sin(mid.theta);
    tw[0] = c * dx + s * dy;
    tw[1] = -s * dx + c * dy;
    tw[2] = (plus.theta - minus.theta) / (2 * d);
}

static void test_shape_jacobian_is_pose_derivative(void **state)
{
    (void)state;
    double worst = 0;
    for (size_t l = 0; l < NLINKS; l++)
        for (size_t s = 0; s < NSHAPES; s++)
            for (int link = 0; link < 3; link++) {
                double ad[3][3], b[3][2];
                gd_three_link_jacobian(links_set[l], shapes[s], link, ad, b);
                for (int k = 0; k < 2; k++) {
                    double pm[2] = {shapes[s][0], shapes[s][1]}, pp[2] = {pm[0], pm[1]};
                    pm[k] -= FD_STEP;
                    pp[k] += FD_STEP;
                    double tw[3];
                    fd_twist(gd_three_link_pose(links_set[l], pm, link),
                             gd_three_link_pose(links_set[l], shapes[s], link),
                             gd_three_link_pose(links_set[l], pp, link), FD_STEP, tw);
                    for (int r = 0; r < 3; r++) {
                        worst = fmax(worst, fabs(tw[r] - b[r][k]));
                        assert_true(fabs(tw[r] - b[r][k]) < FD_TOL);
                    }
                }
            }
    print_message("max |B - finite difference of pose| = %.3g\n", worst);
}

static void test_link_twist_is_world_pose_derivative(void **state)
{
    (void)state;
    const double xi[3] = {0.3, -0.7, 0.45}, u[2] = {0.8, -1.1};
    double worst = 0;
    for (size_t l = 0; l < NLINKS; l++)
        for (size_t s = 0; s < NSHAPES; s++)
            for (int link = 0; link < 3; link++) {
                double ad[3][3], b[3][2];
                gd_three_link_jacobian(links_set[l], shapes[s], link, ad, b);
                gd_se2_t w[3];
                for (int j = -1; j <= 1; j++) {
                    double t = j * FD_STEP, txi[3] = {t * xi[0], t * xi[1], t * xi[2]};
                    double phi[2] = {shapes[s][0] + t * u[0], shapes[s][1] + t * u[1]};
                    w[j + 1] = gd_se2_compose(gd_se2_exp(txi),
                                              gd_three_link_pose(links_set[l], phi, link));
                }
                double tw[3];
                fd_twist(w[0], w[1], w[2], FD_STEP, tw);
                for (int r = 0; r < 3; r++) {
                    double v = ad[r][0] * xi[0] + ad[r][1] * xi[1] + ad[r][2] * xi[2] +
                               b[r][0] * u[0] + b[r][1] * u[1];
                    worst = fmax(worst, fabs(tw[r] - v));
                    assert_true(fabs(tw[r] - v) < FD_TOL);
                }
            }
    print_message("max |J (xi, u) - finite difference of world pose| = %.3g\n", worst);
}

static void test_blocks_are_sum_of_link_metrics(void **state)
{
    (void)state;
    const double k[3][3] = {{0.7, 2.1, 0.05}, {1.3, 0.4, 0.2}, {0.9, 3.3, 0.11}};
    for (size_t l = 0; l < NLINKS; l++) {
        double mss0[2][2];
        gd_three_link_shape_block(links_set[l], k, mss0);
        for (size_t s = 0; s < NSHAPES; s++) {
            /* full 5x5 M from J_i = [Ad_i | B_i] */
            double m[5][5] = {{0}};
            for (int link = 0; link < 3; link++) {
                double ad[3][3], b[3][2], j[3][5];
                gd_three_link_jacobian(links_set[l], shapes[s], link, ad, b);
                for (int r = 0; r < 3; r++) {
                    for (int c = 0; c < 3; c++)
                        j[r][c] = ad[r][c];
                    j[r][3] = b[r][0];
                    j[r][4] = b[r][1];
                }
                for (int p = 0; p < 5; p++)
                    for (int q = 0; q < 5; q++)
                        for (int r = 0; r < 3; r++)
                            m[p][q] += j[r][p] * k[link][r] * j[r][q];
            }
            double mbb[3][3], mbs[3][2];
            gd_three_link_blocks(links_set[l], k, shapes[s], mbb, mbs);
            double scale = 0;
            for (int p = 0; p < 5; p++)
                for (int q = 0; q < 5; q++)
                    scale = fmax(scale, fabs(m[p][q]));
            for (int p = 0; p < 3; p++) {
                for (int q = 0; q < 3; q++)
                    assert_true(fabs(mbb[p][q] - m[p][q]) <= 1e-13 * scale);
                for (int q = 0; q < 2; q++)
                    assert_true(fabs(mbs[p][q] - m[p][3 + q]) <= 1e-13 * scale);
            }
            /* M_ss: the same at every shape, and diagonal */
            for (int p = 0; p < 2; p++)
                for (int q = 0; q < 2; q++)
                    assert_true(fabs(mss0[p][q] - m[3 + p][3 + q]) <= 1e-13 * scale);
            assert_true(mss0[0][1] == 0 && mss0[1][0] == 0);
        }
    }
}

/* Purcell: turning the rear link about its joint at unit rate with the rest
 * held still dissipates int_0^L c_n s^2 ds = c_n L^3 / 3 (lateral drag c_n
 * per unit length at arm s from the joint). */
static void test_purcell_shape_block(void **state)
{
    (void)state;
    const gd_model_t m = {.desc = &gd_model_purcell, .links = {0.6, 1.3, 0.9},
                          .params = {1.7, 2.4}}; /* drag_coefficient, drag_ratio */
    double cn = 1.7 * 2.4, mss[2][2];
    const double phi[2] = {0.3, -1.2};
    gd_model_shape_block(&m, phi, mss);
    assert_true(fabs(mss[0][0] - cn * pow(0.6, 3) / 3) <= 1e-15 * cn);
    assert_true(fabs(mss[1][1] - cn * pow(0.9, 3) / 3) <= 1e-15 * cn);
    assert_true(mss[0][1] == 0 && mss[1][0] == 0);
}

/* A descriptor's shape_block slot adds its terms (here a joint friction
 * diag(0.5, 0.25)) to the links' M_ss; no registration is needed, as
 * computations follow model->desc. */
static void friction(const gd_model_t *m, const double phi[2], double mss[2][2])
{
    (void)m;
    (void)phi;
    mss[0][0] += 0.5;
    mss[1][1] += 0.25;
}

static void test_shape_block_slot(void **state)
{
    (void)state;
    gd_model_desc_t d = gd_model_purcell;
    d.shape_block = friction;
    gd_model_t plain = {.desc = &gd_model_purcell, .links = {1, 1, 1}, .params = {1, 2}};
    gd_model_t with = plain;
    with.desc = &d;
    const double phi[2] = {0, 0};
    double a[2][2], b[2][2];
    gd_model_shape_block(&plain, phi, a);
    gd_model_shape_block(&with, phi, b);
    assert_true(b[0][0] == a[0][0] + 0.5 && b[1][1] == a[1][1] + 0.25);
    assert_true(b[0][1] == a[0][1] && b[1][0] == a[1][0]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_chain_closes),
        cmocka_unit_test(test_shape_jacobian_is_pose_derivative),
        cmocka_unit_test(test_link_twist_is_world_pose_derivative),
        cmocka_unit_test(test_blocks_are_sum_of_link_metrics),
        cmocka_unit_test(test_purcell_shape_block),
        cmocka_unit_test(test_shape_block_slot),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
