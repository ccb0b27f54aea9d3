/* sparse: CSR matrices and Jacobi-preconditioned conjugate gradients
 * (core/sparse.h), used by core/minpert for the weak forms of its two
 * minimisation steps. */
#include "internal/sparse.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

gd_status_t gd_csr_init(gd_csr_t *m, size_t n, size_t *rowptr, size_t *col, gd_error_t *err)
{
    m->n = n;
    m->rowptr = rowptr;
    m->col = col;
    m->val = calloc(rowptr[n] ? rowptr[n] : 1, sizeof *m->val);
    if (!m->val)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for a %zu-row sparse matrix", n);
    return GD_OK;
}

void gd_csr_free(gd_csr_t *m)
{
    if (!m)
        return;
    free(m->rowptr);
    free(m->col);
    free(m->val);
    memset(m, 0, sizeof *m);
}

int gd_csr_add(gd_csr_t *m, size_t r, size_t c, double v)
{
    size_t lo = m->rowptr[r], hi = m->rowptr[r + 1];
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (m->col[mid] < c)
            lo = mid + 1;
        else
            hi = mid;
    }
    if (lo >= m->rowptr[r + 1] || m->col[lo] != c)
        return 0;
    m->val[lo] += v;
    return 1;
}

void gd_csr_mul(const gd_csr_t *m, const double *x, double *y)
{
    for (size_t r = 0; r < m->n; r++) {
        double s = 0;
        for (size_t k = m->rowptr[r]; k < m->rowptr[r + 1]; k++)
            s += m->val[k] * x[m->col[k]];
        y[r] = s;
    }
}

static double dot(const double *a, const double *b, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += a[i] * b[i];
    return s;
}

gd_status_t gd_cg_solve(const gd_csr_t *m, const double *b, double *x, const gd_cg_opts_t *opts,
                        size_t *iterations, double *rel_residual, gd_error_t *err)
{
    size_t n = m->n;
    *iterations = 0;
    *rel_residual = 0;
    double *work = malloc(4 * (n ? n : 1) * sizeof *work);
    if (!work)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for conjugate gradients");
    double *r = work, *z = work + n, *p = work + 2 * n, *q = work + 3 * n;
    gd_status_t st = GD_OK;
    /* Jacobi preconditioner: the stiffness diagonals vary with |A_theta|^2
     * and with cell shape, so scaling by them is nearly free and halves the
     * iteration count on stretched regions. */
    double *dinv = malloc((n ? n : 1) * sizeof *dinv);
    if (!dinv) {
        free(work);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for conjugate gradients");
    }
    for (size_t i = 0; i < n; i++) {
        double d = 0;
        for (size_t k = m->rowptr[i]; k < m->rowptr[i + 1]; k++)
            if (m->col[k] == i)
                d = m->val[k];
        dinv[i] = d > 0 ? 1.0 / d : 1.0;
    }
    double bnorm = sqrt(dot(b, b, n));
    gd_csr_mul(m, x, q);
    for (size_t i = 0; i < n; i++)
        r[i] = b[i] - q[i];
    if (bnorm == 0) {
        if (sqrt(dot(r, r, n)) == 0)
            goto done;
        bnorm = 1;
    }
    for (size_t i = 0; i < n; i++)
        z[i] = dinv[i] * r[i];
    memcpy(p, z, n * sizeof *p);
    double rz = dot(r, z, n);
    size_t it = 0;
    for (;;) {
        double rn = sqrt(dot(r, r, n)) / bnorm;
        *rel_residual = rn;
        if (rn <= opts->rel_tol)
            break;
        if (it >= opts->max_iter) {
            st = gd_error_set(err, GD_ENOCONV, NULL, "conjugate gradients stopped after %zu "
                              "iterations at relative residual %.3g", it, rn);
            break;
        }
        if ((it % 16) == 0 &&
            (st = gd_budget_check(opts->budget, "conjugate gradients", err)) != GD_OK)
            break;
        gd_csr_mul(m, p, q);
        double pq = dot(p, q, n);
        if (!(pq > 0) || !isfinite(pq)) {
            st = gd_error_set(err, GD_ESINGULAR, NULL, "conjugate gradients broke down "
                              "(p.Ap = %.3g): the system is not positive definite", pq);
            break;
        }
        double alpha = rz / pq;
        for (size_t i = 0; i < n; i++) {
            x[i] += alpha * p[i];
            r[i] -= alpha * q[i];
            z[i] = dinv[i] * r[i];
        }
        double rz_new = dot(r, z, n);
        double beta = rz_new / rz;
        rz = rz_new;
        for (size_t i = 0; i < n; i++)
            p[i] = z[i] + beta * p[i];
        it++;
    }
    *iterations = it;
done:
    free(dinv);
    free(work);
    return st;
}
