/* three_link (core internals): kinematics shared by every three-link model
 * (paper eq. jacobian).
 *
 * Link i's body twist v_i (velocity of its centre and angular velocity, in its
 * own frame: centre, x along the link) is J_i (xi, phidot) with
 * J_i = [Ad(h_i^-1) | B_i], h_i the link's pose in the middle-link frame.
 * A model supplies a constant diagonal tensor K_i per link in that link frame
 * (drag for Purcell, mass + added mass for the perfect fluid); the body and
 * coupling blocks are M_bb = sum Ad_i^T K_i Ad_i and M_bs = sum Ad_i^T K_i B_i,
 * the shape block M_ss = sum B_i^T K_i B_i, and A = -M_bb^-1 M_bs for every
 * model.  M = sum J_i^T K_i J_i is the kinetic-energy (perfect fluid) or
 * dissipation (Purcell) metric on (xi, phidot); the reduced shape-space
 * metric of a cost is its Schur complement M_ss - M_bs^T M_bb^-1 M_bs.  The rear link's terms depend only on
 * phi1 and the front link's only on phi2 (core/connection.c differentiates
 * them with that structure). */
#ifndef GD_THREE_LINK_H
#define GD_THREE_LINK_H

#include "se2.h"

enum { GD_LINK_REAR = 0, GD_LINK_MIDDLE = 1, GD_LINK_FRONT = 2 };

/* Pose of link `link` (centre, aligned with the link) in the middle frame:
 * rear at angle -phi1, centre (-L_m/2 - (L_r/2) cos phi1, (L_r/2) sin phi1);
 * front at angle +phi2, centre (L_m/2 + (L_f/2) cos phi2, (L_f/2) sin phi2). */
gd_se2_t gd_three_link_pose(const double links[3], const double phi[2], int link);

/* The Jacobian of link `link`: ad = Ad(h^-1) (3x3), b = h^-1 dh/dphi (3x2). */
void gd_three_link_jacobian(const double links[3], const double phi[2], int link,
                            double ad[3][3], double b[3][2]);

/* M_bb (3x3) and M_bs (3x2) for diagonal link tensors k[link][0..2]. */
void gd_three_link_blocks(const double links[3], const double k[3][3], const double phi[2],
                          double mbb[3][3], double mbs[3][2]);

/* M_ss (2x2) = sum B_i^T K_i B_i.  B_i is constant and only the rear link
 * moves with phi1, only the front one with phi2, so M_ss is constant and
 * diagonal: K_r,lat L_r^2/4 + K_r,ang and K_f,lat L_f^2/4 + K_f,ang. */
void gd_three_link_shape_block(const double links[3], const double k[3][3], double mss[2][2]);

#endif
