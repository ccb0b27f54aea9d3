/* sparse: compressed-sparse-row matrices and a Jacobi-preconditioned
 * conjugate-gradient solve, for the finite-element systems of core/minpert
 * (symmetric positive (semi)definite stiffness matrices, a few hundred to a
 * few hundred thousand unknowns; a dense inverse would not scale). */
#ifndef GD_SPARSE_H
#define GD_SPARSE_H

#include <stddef.h>

#include "budget.h"
#include "gd_error.h"

typedef struct {
    size_t n;          /* rows = columns */
    size_t *rowptr;    /* n + 1 */
    size_t *col;       /* rowptr[n], sorted within each row */
    double *val;       /* rowptr[n] */
} gd_csr_t;

/* Allocate with a given pattern: row r has cols[rowptr[r] .. rowptr[r+1]-1];
 * the arrays are taken over (freed by gd_csr_free), values zeroed. */
gd_status_t gd_csr_init(gd_csr_t *m, size_t n, size_t *rowptr, size_t *col, gd_error_t *err);
void gd_csr_free(gd_csr_t *m);
/* m[r][c] += v; returns 0 if (r, c) is not in the pattern. */
int gd_csr_add(gd_csr_t *m, size_t r, size_t c, double v);
void gd_csr_mul(const gd_csr_t *m, const double *x, double *y);

typedef struct {
    double rel_tol;    /* stop when |r| <= rel_tol |b| */
    size_t max_iter;
    const gd_budget_t *budget; /* checked every 16 iterations; NULL = none */
} gd_cg_opts_t;

/* Solve m x = b from the initial x given (SPD, or semidefinite with b in the
 * range).  *iterations and *rel_residual report the outcome.  GD_ENOCONV when
 * max_iter passes, GD_ELIMIT / GD_ECANCELLED by the budget, GD_ESINGULAR on breakdown. */
gd_status_t gd_cg_solve(const gd_csr_t *m, const double *b, double *x, const gd_cg_opts_t *opts,
                        size_t *iterations, double *rel_residual, gd_error_t *err);

#endif
