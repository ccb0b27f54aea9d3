/* se2: the planar rigid-motion group SE(2), poses and twists.
 *
 * A pose g = (x, y, theta) is a frame's position and orientation in a parent
 * frame; composing g h puts h in g's frame (paper eq. full_connection uses
 * R(theta), the rotation part).  A twist is a body velocity (v_x, v_y, omega)
 * expressed in the moving frame, the vector form of g^-1 dg/dt.
 * Ad(g) maps twists expressed in frame h to frame g h's parent convention:
 * for h = g k,  k^-1 dk ... see se2.c; the matrix is [[R, (y, -x)^T], [0, 0, 1]]. */
#ifndef GD_SE2_H
#define GD_SE2_H

typedef struct {
    double x, y, theta;
} gd_se2_t;

/* g h: h expressed in g's frame, mapped to g's parent. */
gd_se2_t gd_se2_compose(gd_se2_t g, gd_se2_t h);
gd_se2_t gd_se2_inverse(gd_se2_t g);
/* g acting on a point p (rotate, then translate). */
void gd_se2_act(gd_se2_t g, const double p[2], double out[2]);
/* Ad(g) on twists (v_x, v_y, omega): if a frame h is rigidly attached at pose
 * g in a moving frame f (h = f g), their body twists are xi_f = Ad(g) xi_h,
 * i.e. xi_h = Ad(g^-1) xi_f.  Ad(g) = [[cos, -sin, y], [sin, cos, -x], [0, 0, 1]]. */
void gd_se2_adjoint(gd_se2_t g, double ad[3][3]);
/* exp of a twist: the pose reached after unit time at constant body twist xi
 * (exact; small-angle series for |omega| < 1e-4). */
gd_se2_t gd_se2_exp(const double xi[3]);
/* log: the twist whose exp is g, for theta wrapped into (-pi, pi]. */
void gd_se2_log(gd_se2_t g, double xi[3]);
/* Wrap an angle into (-pi, pi]. */
double gd_angle_wrap(double a);

#endif
