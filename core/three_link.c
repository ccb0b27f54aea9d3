/* three_link: link poses, Jacobians and the M_bb, M_bs, M_ss blocks (paper
 * eqs. jacobian, Fb0 and T_M_blocks) on plain doubles (core/connection.c
 * differentiates them using the structure noted in three_link.h).
 *
 * With the rear link at angle -phi1 hinged at the rear joint (-L_m/2, 0), the
 * middle centre seen from the rear link's centre is (L_r/2 + (L_m/2) cos phi1,
 * (L_m/2) sin phi1); for the front link it is (-L_f/2 - (L_m/2) cos phi2,
 * (L_m/2) sin phi2).  A unit joint rate turns the outer link about its joint,
 * so its centre moves laterally at half its length: B_rear = (0, L_r/2, -1)
 * in the phi1 column, B_front = (0, L_f/2, +1) in the phi2 column, constant. */
#include "internal/three_link.h"

#include <math.h>
#include <string.h>

gd_se2_t gd_three_link_pose(const double links[3], const double phi[2], int link)
{
    double lr = links[0], lm = links[1], lf = links[2];
    gd_se2_t g = {0, 0, 0};
    if (link == GD_LINK_REAR) {
        g.x = -lm / 2 - lr / 2 * cos(phi[0]);
        g.y = lr / 2 * sin(phi[0]);
        g.theta = -phi[0];
    } else if (link == GD_LINK_FRONT) {
        g.x = lm / 2 + lf / 2 * cos(phi[1]);
        g.y = lf / 2 * sin(phi[1]);
        g.theta = phi[1];
    }
    return g;
}

void gd_three_link_jacobian(const double links[3], const double phi[2], int link,
                            double ad[3][3], double b[3][2])
{
    gd_se2_t h = gd_three_link_pose(links, phi, link);
    gd_se2_adjoint(gd_se2_inverse(h), ad);
    memset(b, 0, 6 * sizeof(double));
    if (link == GD_LINK_REAR) {
        b[1][0] = links[0] / 2;
        b[2][0] = -1;
    } else if (link == GD_LINK_FRONT) {
        b[1][1] = links[2] / 2;
        b[2][1] = 1;
    }
}

/* Ad(h^-1) of an outer link: [[c, -s*sg, y'], [s*sg, c, -x'], [0, 0, 1]],
 * written out so the fast path needs one sin/cos pair per joint. */
static void outer_block(double c, double s, double xp, double yp, const double k[3],
                        double bl, double bw, double mbb[3][3], double col[3])
{
    double ad[3][3] = {{c, -s, yp}, {s, c, -xp}, {0, 0, 1}};
    double kb[3] = {0, k[1] * bl, k[2] * bw};
    for (int i = 0; i < 3; i++) {
        for (int j = i; j < 3; j++) {
            double v = k[0] * ad[0][i] * ad[0][j] + k[1] * ad[1][i] * ad[1][j] +
                       k[2] * ad[2][i] * ad[2][j];
            mbb[i][j] += v;
            if (j != i)
                mbb[j][i] += v;
        }
        col[i] = ad[1][i] * kb[1] + ad[2][i] * kb[2];
    }
}

void gd_three_link_blocks(const double links[3], const double k[3][3], const double phi[2],
                          double mbb[3][3], double mbs[3][2])
{
    double lr = links[0], lm = links[1], lf = links[2];
    memset(mbb, 0, 9 * sizeof(double));
    for (int i = 0; i < 3; i++)
        mbb[i][i] = k[GD_LINK_MIDDLE][i];
    double c1 = cos(phi[0]), s1 = sin(phi[0]);
    double c2 = cos(phi[1]), s2 = sin(phi[1]);
    double col[3];
    /* rear: h^-1 has angle +phi1 */
    outer_block(c1, s1, lr / 2 + lm / 2 * c1, lm / 2 * s1, k[GD_LINK_REAR], lr / 2, -1, mbb, col);
    for (int i = 0; i < 3; i++)
        mbs[i][0] = col[i];
    /* front: h^-1 has angle -phi2 */
    outer_block(c2, -s2, -lf / 2 - lm / 2 * c2, lm / 2 * s2, k[GD_LINK_FRONT], lf / 2, 1, mbb, col);
    for (int i = 0; i < 3; i++)
        mbs[i][1] = col[i];
}

void gd_three_link_shape_block(const double links[3], const double k[3][3], double mss[2][2])
{
    /* B_rear = (0, L_r/2, -1) in the phi1 column, B_front = (0, L_f/2, 1) in
     * the phi2 column: no link has both columns, so no cross term */
    double hr = links[GD_LINK_REAR] / 2, hf = links[GD_LINK_FRONT] / 2;
    mss[0][0] = k[GD_LINK_REAR][1] * hr * hr + k[GD_LINK_REAR][2];
    mss[1][1] = k[GD_LINK_FRONT][1] * hf * hf + k[GD_LINK_FRONT][2];
    mss[0][1] = mss[1][0] = 0;
}
