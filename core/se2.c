/* se2: SE(2) poses and twists (see se2.h).  The exponential is the exact
 * solution of dg/dt = g xi^ for constant xi, which the displacement and frame
 * code use to integrate body velocities (paper eq. full_connection). */
#include "internal/se2.h"

#include <math.h>

gd_se2_t gd_se2_compose(gd_se2_t g, gd_se2_t h)
{
    double c = cos(g.theta), s = sin(g.theta);
    gd_se2_t r = {g.x + c * h.x - s * h.y, g.y + s * h.x + c * h.y, g.theta + h.theta};
    return r;
}

gd_se2_t gd_se2_inverse(gd_se2_t g)
{
    double c = cos(g.theta), s = sin(g.theta);
    gd_se2_t r = {-(c * g.x + s * g.y), -(-s * g.x + c * g.y), -g.theta};
    return r;
}

void gd_se2_act(gd_se2_t g, const double p[2], double out[2])
{
    double c = cos(g.theta), s = sin(g.theta);
    double x = g.x + c * p[0] - s * p[1];
    double y = g.y + s * p[0] + c * p[1];
    out[0] = x;
    out[1] = y;
}

/* For h = g k with g fixed, the body twist of h equals that of k, while the
 * twist of k seen from g's frame (dk k^-1 ... in g coordinates) is Ad(g) xi:
 * a rotation omega about the origin of k, displaced by (x, y), moves g's
 * origin with velocity omega * (y, -x). */
void gd_se2_adjoint(gd_se2_t g, double ad[3][3])
{
    double c = cos(g.theta), s = sin(g.theta);
    ad[0][0] = c;
    ad[0][1] = -s;
    ad[0][2] = g.y;
    ad[1][0] = s;
    ad[1][1] = c;
    ad[1][2] = -g.x;
    ad[2][0] = 0;
    ad[2][1] = 0;
    ad[2][2] = 1;
}

/* exp(xi^): rotation by w, translation V(w) v with
 * V = [[sin w / w, -(1 - cos w)/w], [(1 - cos w)/w, sin w / w]]. */
gd_se2_t gd_se2_exp(const double xi[3])
{
    double w = xi[2];
    double a, b; /* sin w / w and (1 - cos w) / w */
    if (fabs(w) < 1e-4) {
        double w2 = w * w;
        a = 1 - w2 / 6 + w2 * w2 / 120;
        b = w / 2 - w * w2 / 24 + w * w2 * w2 / 720;
    } else {
        double sh = sin(w / 2);
        a = sin(w) / w;
        b = 2 * sh * sh / w; /* 1 - cos w without cancellation */
    }
    gd_se2_t g = {a * xi[0] - b * xi[1], b * xi[0] + a * xi[1], w};
    return g;
}

double gd_angle_wrap(double a)
{
    double r = remainder(a, 2 * M_PI);
    if (r <= -M_PI)
        r += 2 * M_PI;
    return r;
}

/* Inverse of V(w): (w/2) [[cot(w/2), 1], [-1, cot(w/2)]]. */
void gd_se2_log(gd_se2_t g, double xi[3])
{
    double w = gd_angle_wrap(g.theta);
    double h; /* (w/2) cot(w/2) */
    if (fabs(w) < 1e-4) {
        double w2 = w * w;
        h = 1 - w2 / 12 - w2 * w2 / 720;
    } else {
        h = (w / 2) * cos(w / 2) / sin(w / 2);
    }
    xi[0] = h * g.x + (w / 2) * g.y;
    xi[1] = -(w / 2) * g.x + h * g.y;
    xi[2] = w;
}
