/* model: the one function type every swimmer physics implements.
 *
 * Both swimmers in the paper (section "Mathematical models of three-link
 * kinematic swimmers") reduce to A = -M_bb^-1 M_bs with M = sum J_i^T K_i J_i,
 * where only K_i, a constant diagonal tensor in link i's own frame acting on
 * (longitudinal, lateral, angular) velocity of its centre, depends on the
 * physics.  A model is therefore a function filling K for the three links
 * [rear, middle, front]; a new physics is a new file with one such function. */
#ifndef GD_MODEL_H
#define GD_MODEL_H

#include "connection.h"

/* Fill k[link][0..2] from the (validated) parameters. */
typedef void (*gd_model_tensor_fn)(const gd_model_t *model, double k[3][3]);

/* Resistive force theory: diag(c_t L, c_n L, c_n L^3 / 12). */
void gd_model_purcell_tensors(const gd_model_t *model, double k[3][3]);
/* Ellipse mass plus potential-flow added mass. */
void gd_model_perfect_fluid_tensors(const gd_model_t *model, double k[3][3]);

/* The tensor function of a model kind (NULL for an unknown kind). */
gd_model_tensor_fn gd_model_tensor_fn_of(gd_model_kind_t kind);

#endif
