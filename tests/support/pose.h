/* pose: comparisons of SE(2) poses {x, y, theta} in the core tests (include
 * after <cmocka.h>): the size |x| + |y| + |theta| that relative tolerances
 * scale with, and a component-wise check that prints both poses when it
 * fails. */
#ifndef TD_POSE_H
#define TD_POSE_H

#include <math.h>

static inline double td_pose_norm(const double g[3])
{
    return fabs(g[0]) + fabs(g[1]) + fabs(g[2]);
}

static inline void td_assert_pose_near(const double a[3], const double b[3], double tol)
{
    for (int i = 0; i < 3; i++)
        if (!(fabs(a[i] - b[i]) <= tol)) {
            print_error("component %d: %.17g vs %.17g (tol %.3g)\n", i, a[i], b[i], tol);
            fail();
        }
}

#endif
