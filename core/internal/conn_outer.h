/* conn_outer: the middle-frame connection split along its structure, for
 * callers that evaluate it on a tensor grid (core/height.c).
 *
 * M_bb = K_m + M_r(phi1) + M_f(phi2) and the columns of M_bs are b_r(phi1)
 * and b_f(phi2) (core/connection.c), so the outer links' parts and their
 * derivatives depend on one joint angle each: a grid computes them once per
 * node of each axis instead of once per node of the plane, and only the 3x3
 * solve runs per shape.  gd_connection_eval's middle frame is these two
 * steps, so both give the same bits. */
#ifndef GD_INTERNAL_CONN_OUTER_H
#define GD_INTERNAL_CONN_OUTER_H

#include "connection.h"

typedef struct {
    int order;
    double m[GD_MAX_ORDER + 1][3][3];   /* d^n/dangle^n of the link's part of M_bb */
    double b[GD_MAX_ORDER + 1][3];      /* d^n/dangle^n of its column of M_bs */
    double scale;                       /* the model's moment scale of M_bb's LU (connection.c) */
} gd_outer_jet_t;

/* link GD_LINK_REAR (angle phi1) or GD_LINK_FRONT (angle phi2); k are the
 * model's tensors (gd_model_tensors); order 0..GD_MAX_ORDER. */
void gd_connection_outer_jet(const gd_model_t *model, const double k[3][3], int link,
                             double angle, int order, gd_outer_jet_t *out);

/* Middle-frame A and its partials up to `order` (<= both parts' order) at
 * phi from the parts at phi1 and phi2.  The model must be valid
 * (gd_model_validate); phi only names the shape in an error. */
gd_status_t gd_connection_middle_from_outer(const gd_model_t *model, const double k[3][3],
                                            const gd_outer_jet_t *rear,
                                            const gd_outer_jet_t *front, const double phi[2],
                                            int order, double a[GD_NDERIV][3][2],
                                            gd_error_t *err);

/* What DA at order 0 needs of order 1 (core/curvature.c): A (index 0, both
 * columns), dA2/dphi1 (index 1, column 1) and dA1/dphi2 (index 2, column
 * 0), bit for bit as above; the other two first partials are not written.
 * Four 3x3 solves instead of six. */
gd_status_t gd_connection_middle_curl(const gd_model_t *model, const double k[3][3],
                                      const gd_outer_jet_t *rear, const gd_outer_jet_t *front,
                                      const double phi[2], double a[GD_NDERIV][3][2],
                                      gd_error_t *err);

/* gd_connection_middle_curl at two shapes sharing phi2 (rear[0], rear[1] at
 * two phi1; one front), the same operations for each, run phase by phase
 * for both (the LUs, then the solves for A, then the partials) so that the
 * two shapes' chains of dependent divisions overlap: a grid row's nodes in
 * pairs cost less than one by one.  Returns 0, or a bit mask of the shapes
 * whose body matrix was singular (bit s for rear[s]; then nothing is
 * written and gd_connection_middle_curl on each shape gives its error). */
unsigned gd_connection_middle_curl2(const double k[3][3], const gd_outer_jet_t *const rear[2],
                                    const gd_outer_jet_t *front, double a[2][GD_NDERIV][3][2]);

/* What the PMP's singular-arc terms need of order 2 (core/pmp.c): A,
 * both first partials, d11 A column 1, d12 A and d22 A column 0 (the
 * partials of the curl), bit for bit as gd_connection_eval's middle frame
 * at order 2; d11 A column 0, d22 A column 1 and the third order are not
 * written.  Ten 3x3 solves instead of twelve, and the outer links' parts
 * without their structural zeros.  The model must be valid
 * (gd_model_validate), k its tensors (gd_model_tensors), phi finite. */
gd_status_t gd_connection_middle_pmp(const gd_model_t *model, const double k[3][3],
                                     const double phi[2], double a[GD_NDERIV][3][2],
                                     gd_error_t *err);

#endif
