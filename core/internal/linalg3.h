/* linalg3 (core internals): a 3x3 LU solver with partial pivoting, for the
 * body block M_bb of the connection (core/connection.c).  Small enough to
 * stay on the stack and inline-free; no allocation. */
#ifndef GD_LINALG3_H
#define GD_LINALG3_H

/* LU of a plain 3x3 matrix with partial pivoting, and a solve with it;
 * gd_lu3_factor returns 0 when a pivot is below GD_LU3_PIVOT_REL times the
 * largest entry (or the matrix is zero or not finite). */
#define GD_LU3_PIVOT_REL 1e-14

typedef struct {
    double lu[3][3];
    int perm[3];
} gd_lu3_t;

int gd_lu3_factor(const double m[3][3], gd_lu3_t *lu);
void gd_lu3_solve(const gd_lu3_t *lu, const double b[3], double x[3]);
/* Two independent solves with the same factors, interleaved so that their
 * divisions overlap; each is gd_lu3_solve's operations exactly. */
void gd_lu3_solve2(const gd_lu3_t *lu, const double b0[3], const double b1[3], double x0[3],
                   double x1[3]);

#endif
