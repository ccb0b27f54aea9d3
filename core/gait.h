/* gait: closed curves phi(s), s in [0, 1), in the (phi1, phi2) shape plane.
 *
 * A gait is the loop whose net displacement the paper's eq. (line_int) and
 * eq. (surfint) measure; since the reconstruction is rate independent the
 * parametrisation speed does not matter, only the curve and its direction.
 * Every gait is split into segments on which phi is smooth (C-infinity for
 * circle/ellipse/Fourier, linear pieces for squares and linear polylines,
 * cubic pieces for periodic splines), so integrators never step across a
 * corner.  Counter-clockwise in the (phi1, phi2) plane is the positive
 * direction; "cw" traverses the same curve from the same start point
 * backwards: phi_cw(s) = phi_ccw(1 - s). */
#ifndef GD_GAIT_H
#define GD_GAIT_H

#include <stddef.h>

#include "gd_error.h"

/* Documented limits (validated by gd_gait_prepare). */
#define GD_GAIT_MAX_POINTS     10000  /* polyline vertices */
#define GD_GAIT_MAX_HARMONICS  64     /* Fourier harmonics per coordinate */
#define GD_GAIT_MAX_ABS_PHI    100.0  /* every coordinate, radius, centre: |.| <= this (rad) */

typedef enum {
    GD_GAIT_CIRCLE = 0, GD_GAIT_ELLIPSE, GD_GAIT_SQUARE, GD_GAIT_FOURIER, GD_GAIT_POLYLINE
} gd_gait_kind_t;

typedef enum { GD_DIR_CCW = 0, GD_DIR_CW = 1 } gd_direction_t;
typedef enum { GD_INTERP_LINEAR = 0, GD_INTERP_SPLINE = 1 } gd_interp_t;

typedef struct {
    double a0;
    int n;                                   /* harmonics used, 0..GD_GAIT_MAX_HARMONICS */
    double cos_k[GD_GAIT_MAX_HARMONICS];     /* cos_k[k-1] multiplies cos(2 pi k s) */
    double sin_k[GD_GAIT_MAX_HARMONICS];
} gd_fourier_series_t;

/* Fill the description fields, then call gd_gait_prepare (the constructors
 * below do both).  Free with gd_gait_free (safe on a zeroed struct). */
typedef struct {
    gd_gait_kind_t kind;
    gd_direction_t direction;     /* circle, ellipse, square; Fourier and polyline: as given */
    double center[2];             /* circle, ellipse, square */
    double amplitude;             /* circle radius, > 0 */
    double radii[2];              /* ellipse semi-axes before rotation, > 0 */
    double rotation;              /* ellipse: angle of its first axis from phi1 */
    double phase;                 /* circle, ellipse: start angle (rad) */
    double half_width;            /* square, > 0 */
    gd_fourier_series_t fourier[2];
    size_t npoints;               /* polyline; closed automatically */
    double (*points)[2];          /* malloc'd by gd_gait_polyline, owned by the gait */
    gd_interp_t interpolation;
    /* derived by gd_gait_prepare */
    size_t nseg;                  /* number of smooth segments */
    double *knots;                /* nseg+1 values of s, knots[0]=0, knots[nseg]=1 (owned) */
    double (*spline)[2][4];       /* per segment, per coordinate, cubic coefficients (owned) */
    int prepared;
} gd_gait_t;

/* Validate (error field is a JSON-pointer-like path inside the gait, e.g.
 * "amplitude", "points/3", "phi1/cos/2") and build the segment structure. */
gd_status_t gd_gait_prepare(gd_gait_t *gait, gd_error_t *err);
void gd_gait_free(gd_gait_t *gait);
/* Deep copy (dst must not own memory). */
gd_status_t gd_gait_copy(gd_gait_t *dst, const gd_gait_t *src, gd_error_t *err);

gd_status_t gd_gait_circle(gd_gait_t *gait, double amplitude, const double center[2],
                           double phase, gd_direction_t dir, gd_error_t *err);
gd_status_t gd_gait_ellipse(gd_gait_t *gait, const double radii[2], double rotation,
                            const double center[2], double phase, gd_direction_t dir,
                            gd_error_t *err);
gd_status_t gd_gait_square(gd_gait_t *gait, double half_width, const double center[2],
                           gd_direction_t dir, gd_error_t *err);
/* Copies the n vertices; a last vertex equal to the first is taken as the
 * explicit closure and dropped.  Consecutive vertices must differ.  s is
 * proportional to cumulative chord length (linear and spline). */
gd_status_t gd_gait_polyline(gd_gait_t *gait, const double (*points)[2], size_t n,
                             gd_interp_t interp, gd_error_t *err);
gd_status_t gd_gait_fourier(gd_gait_t *gait, const gd_fourier_series_t *phi1,
                            const gd_fourier_series_t *phi2, gd_error_t *err);

/* phi(s) and its s-derivatives: d[0] = phi, d[1] = phi', d[2] = phi''
 * (order 0..2).  `seg` selects the segment (its one-sided limits at the
 * knots); pass (size_t)-1 to choose the segment containing s. */
void gd_gait_eval(const gd_gait_t *gait, size_t seg, double s, int order, double d[3][2]);
/* Parameter range [s0, s1] of segment seg (0 <= seg < nseg). */
void gd_gait_segment_range(const gd_gait_t *gait, size_t seg, double *s0, double *s1);
/* Start point phi(0). */
void gd_gait_start(const gd_gait_t *gait, double phi0[2]);
/* Centroid of the vertices / centre, used as an interior reference point. */
void gd_gait_reference_point(const gd_gait_t *gait, double ref[2]);

#endif
