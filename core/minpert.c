/* minpert: minimum-perturbation body coordinates (core/minpert.h; the
 * paper's "Minimum Perturbation Body Frames", Hatton & Choset's variational
 * choice of body frame as implemented in GeometricSystemPlotter).
 *
 * Linearising A' = Ad(beta^-1) A + beta^-1 dbeta (our xi = +A phidot) about
 * beta = identity:
 *   pure rotation b:        A'_th = A_th + grad b,  A'_xy = R(-b) A_xy
 *   pure translation (u,v): A'_x = A_x + grad u - v A_th,
 *                           A'_y = A_y + grad v + u A_th
 * (Ad(beta^-1) xi = (v + omega (-beta_y, beta_x), omega) for a translation).
 * Step 1 minimises iint |A_th + grad b|^2: weak form
 *   iint grad b . grad w = - iint A_th . grad w   for all w,
 * which is Poisson with the natural boundary condition (A_th + grad b).n = 0.
 * Step 2 minimises the translational energy with Ar = connection after step
 * 1; its Euler-Lagrange weak form (tests w for u, z for v; c = Ar_th)
 *   iint grad u.grad w + |c|^2 u w + (w c.grad v - v c.grad w)
 *      = - iint Ar_x.grad w + (Ar_y.c) w
 *   iint grad v.grad z + |c|^2 v z + (u c.grad z - z c.grad u)
 *      = - iint Ar_y.grad z - (Ar_x.c) z
 * is symmetric positive definite.  The frame is beta = (0,0,b)(u,v,0) =
 * (R(b)(u,v), b).  Q1 elements with 2x2 Gauss points: O(h^2) nodal accuracy. */
#include "minpert.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "internal/sparse.h"

#define GAUSS_PER_CELL 4

static const double gauss_pt[2] = {0.21132486540518711775, 0.78867513459481288225};

typedef struct {
    int n;
    double lo[2], h[2];
    size_t ncell, nq;
    /* middle-frame A at every quadrature point, cell-major, GAUSS_PER_CELL per cell */
    double (*A)[3][2];
} mesh_t;

/* Q1 basis on the unit square at (s, t): values and gradients in phi units. */
static void q1_basis(double s, double t, const double h[2], double N[4], double dN[4][2])
{
    N[0] = (1 - s) * (1 - t);
    N[1] = s * (1 - t);
    N[2] = (1 - s) * t;
    N[3] = s * t;
    dN[0][0] = -(1 - t) / h[0];
    dN[0][1] = -(1 - s) / h[1];
    dN[1][0] = (1 - t) / h[0];
    dN[1][1] = -s / h[1];
    dN[2][0] = -t / h[0];
    dN[2][1] = (1 - s) / h[1];
    dN[3][0] = t / h[0];
    dN[3][1] = s / h[1];
}

static void cell_nodes(int n, int ci, int cj, size_t k[4])
{
    k[0] = (size_t)cj * n + ci;
    k[1] = k[0] + 1;
    k[2] = k[0] + (size_t)n;
    k[3] = k[2] + 1;
}

/* Pattern of an n x n Q1 mesh with `blocks` unknowns per node (nodes couple
 * to their 3x3 neighbourhood, blocks couple fully). */
static gd_status_t q1_pattern(gd_csr_t *m, int n, int blocks, gd_error_t *err)
{
    size_t N = (size_t)n * n, rows = N * blocks;
    size_t *rowptr = malloc((rows + 1) * sizeof *rowptr);
    size_t *col = malloc(rows * 9 * blocks * sizeof *col);
    if (!rowptr || !col) {
        free(rowptr);
        free(col);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the finite-element pattern");
    }
    size_t nz = 0;
    for (int b = 0; b < blocks; b++)
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                rowptr[(size_t)b * N + (size_t)j * n + i] = nz;
                for (int bb = 0; bb < blocks; bb++)
                    for (int dj = -1; dj <= 1; dj++)
                        for (int di = -1; di <= 1; di++) {
                            int ii = i + di, jj = j + dj;
                            if (ii < 0 || jj < 0 || ii >= n || jj >= n)
                                continue;
                            col[nz++] = (size_t)bb * N + (size_t)jj * n + ii;
                        }
            }
    rowptr[rows] = nz;
    return gd_csr_init(m, rows, rowptr, col, err);
}

/* ---- cubic spline interpolation ----------------------------------------- */

/* Fit uniform cubic B-spline coefficients c[-1..n] (stored c[0..n+1], stride
 * cs) to data f[0..n-1] (stride fs).  End conditions: S'' at each end equals
 * the one-sided 4-point estimate of f'' (exact for cubics), so the
 * interpolant reproduces cubics and is O(h^4). */
static void spline_fit_1d(const double *f, size_t fs, int n, double *c, size_t cs, double *work)
{
    double s0 = 2 * f[0] - 5 * f[fs] + 4 * f[2 * fs] - f[3 * fs];
    double sN = 2 * f[(n - 1) * fs] - 5 * f[(n - 2) * fs] + 4 * f[(n - 3) * fs] - f[(n - 4) * fs];
    double c0 = f[0] - s0 / 6, cN = f[(n - 1) * fs] - sN / 6;
    /* interior: c[k-1] + 4 c[k] + c[k+1] = 6 f[k], k = 1..n-2; Thomas. */
    int m = n - 2;
    double *cp = work, *dp = work + m;
    for (int k = 0; k < m; k++) {
        double rhs = 6 * f[(k + 1) * fs];
        if (k == 0)
            rhs -= c0;
        if (k == m - 1)
            rhs -= cN;
        double denom = 4 - (k > 0 ? cp[k - 1] : 0);
        cp[k] = 1 / denom;
        dp[k] = (rhs - (k > 0 ? dp[k - 1] : 0)) / denom;
    }
    for (int k = m - 2; k >= 0; k--)
        dp[k] -= cp[k] * dp[k + 1];
    /* c index a (-1..n) is stored at a+1 */
    c[1 * cs] = c0;
    c[(size_t)n * cs] = cN;
    for (int k = 0; k < m; k++)
        c[(size_t)(k + 2) * cs] = dp[k];
    c[0] = 2 * c0 - c[2 * cs] + s0;
    c[(size_t)(n + 1) * cs] = 2 * cN - c[(size_t)(n - 1) * cs] + sN;
}

/* Tensor-product fit of nodal values F[j*n+i] into C[(b)*(n+2)+a]. */
static gd_status_t spline_fit_2d(const double *F, int n, double *C, gd_error_t *err)
{
    size_t w = (size_t)n + 2;
    double *tmp = malloc((size_t)n * w * sizeof *tmp);
    double *work = malloc(2 * (size_t)n * sizeof *work);
    if (!tmp || !work) {
        free(tmp);
        free(work);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for spline coefficients");
    }
    for (int j = 0; j < n; j++)
        spline_fit_1d(F + (size_t)j * n, 1, n, tmp + (size_t)j * w, 1, work);
    for (size_t a = 0; a < w; a++)
        spline_fit_1d(tmp + a, w, n, C + a, w, work);
    free(tmp);
    free(work);
    return GD_OK;
}

/* Uniform cubic B-spline weights and their s-derivatives up to 3. */
static void bspline_weights(double s, double B[4][4])
{
    double u = 1 - s;
    B[0][0] = u * u * u / 6;
    B[0][1] = (3 * s * s * s - 6 * s * s + 4) / 6;
    B[0][2] = (-3 * s * s * s + 3 * s * s + 3 * s + 1) / 6;
    B[0][3] = s * s * s / 6;
    B[1][0] = -u * u / 2;
    B[1][1] = (3 * s * s - 4 * s) / 2;
    B[1][2] = (-3 * s * s + 2 * s + 1) / 2;
    B[1][3] = s * s / 2;
    B[2][0] = u;
    B[2][1] = 3 * s - 2;
    B[2][2] = -3 * s + 1;
    B[2][3] = s;
    B[3][0] = -1;
    B[3][1] = 3;
    B[3][2] = -3;
    B[3][3] = 1;
}

/* Multi-index table of connection.h: derivative orders (p in phi1, q in phi2). */
static const int deriv_pq[GD_NDERIV][2] = {
    {0, 0}, {1, 0}, {0, 1}, {2, 0}, {1, 1}, {0, 2}, {3, 0}, {2, 1}, {1, 2}, {0, 3}};

static gd_status_t locate(const gd_minpert_field_t *f, const double phi[2], int cell[2],
                          double s[2], gd_error_t *err)
{
    for (int d = 0; d < 2; d++) {
        double lo = f->region[d][0], hi = f->region[d][1];
        double slack = 1e-9 * (hi - lo);
        if (!isfinite(phi[d]) || phi[d] < lo - slack || phi[d] > hi + slack)
            return gd_error_set(err, GD_EINVAL, d == 0 ? "region/phi1" : "region/phi2",
                                "shape (%.6g, %.6g) is outside the minimum-perturbation region "
                                "[%.6g, %.6g] x [%.6g, %.6g]; widen the field's region",
                                phi[0], phi[1], f->region[0][0], f->region[0][1],
                                f->region[1][0], f->region[1][1]);
        double h = (hi - lo) / (f->n - 1);
        double t = (phi[d] - lo) / h;
        int c = (int)floor(t);
        if (c < 0)
            c = 0;
        if (c > f->n - 2)
            c = f->n - 2;
        cell[d] = c;
        s[d] = t - c;
        if (s[d] < 0)
            s[d] = 0;
        if (s[d] > 1)
            s[d] = 1;
    }
    return GD_OK;
}

static void spline_eval(const double *C, int n, const int cell[2], const double Bx[4][4],
                        const double By[4][4], const double scale[4][4], int order, double *out)
{
    size_t w = (size_t)n + 2;
    int nd = GD_NDERIV_OF_ORDER(order);
    for (int d = 0; d < nd; d++) {
        int p = deriv_pq[d][0], q = deriv_pq[d][1];
        double sum = 0;
        for (int b = 0; b < 4; b++) {
            const double *row = C + (size_t)(cell[1] + b) * w + cell[0];
            double rs = 0;
            for (int a = 0; a < 4; a++)
                rs += row[a] * Bx[p][a];
            sum += rs * By[q][b];
        }
        out[d] = sum * scale[p][q];
    }
}

/* The derivative scales of a field whose region and n are set: once per
 * field, not per evaluation (they were 32 calls of pow a point, a third of
 * a minimum-perturbation cBVI's time). */
static void field_set_scales(gd_minpert_field_t *f)
{
    double h1 = (f->region[0][1] - f->region[0][0]) / (f->n - 1);
    double h2 = (f->region[1][1] - f->region[1][0]) / (f->n - 1);
    for (int p = 0; p < 4; p++)
        for (int q = 0; q < 4; q++)
            f->deriv_scale[p][q] = 1 / (pow(h1, p) * pow(h2, q));
}

gd_status_t gd_minpert_beta(const void *data, const double phi[2], int order, gd_beta_t *out,
                            gd_error_t *err)
{
    const gd_minpert_field_t *f = data;
    if (!f || !out || !phi)
        return gd_error_set(err, GD_EINVAL, NULL, "minimum-perturbation field missing");
    if (order < 0 || order > 3)
        return gd_error_set(err, GD_EINVAL, "order", "beta derivative order %d not in 0..3", order);
    int cell[2];
    double s[2];
    gd_status_t st = locate(f, phi, cell, s, err);
    if (st != GD_OK)
        return st;
    double Bx[4][4], By[4][4];
    bspline_weights(s[0], Bx);
    bspline_weights(s[1], By);
    memset(out, 0, sizeof *out);
    out->order = order;
    for (int c = 0; c < 3; c++) {
        double v[GD_NDERIV];
        spline_eval(f->coef[c], f->n, cell, Bx, By, f->deriv_scale, order, v);
        for (int d = 0; d < GD_NDERIV_OF_ORDER(order); d++)
            out->b[d][c] = v[d];
    }
    return GD_OK;
}

gd_frame_t gd_minpert_frame(const gd_minpert_field_t *field)
{
    gd_frame_t fr = {.kind = GD_FRAME_CUSTOM, .beta_fn = gd_minpert_beta, .beta_data = field,
                     .name = "minimum_perturbation"};
    return fr;
}

/* ---- field lifetime ------------------------------------------------------ */

static gd_minpert_field_t *field_alloc(int n)
{
    gd_minpert_field_t *f = calloc(1, sizeof *f);
    if (!f)
        return NULL;
    f->n = n;
    size_t nn = (size_t)n * n, cc = (size_t)(n + 2) * (n + 2);
    for (int c = 0; c < 3; c++) {
        f->node[c] = calloc(nn, sizeof(double));
        f->coef[c] = calloc(cc, sizeof(double));
        if (!f->node[c] || !f->coef[c]) {
            gd_minpert_free(f);
            return NULL;
        }
    }
    return f;
}

void gd_minpert_free(gd_minpert_field_t *f)
{
    if (!f)
        return;
    for (int c = 0; c < 3; c++) {
        free(f->node[c]);
        free(f->coef[c]);
    }
    free(f);
}

/* ---- the solve ----------------------------------------------------------- */

static gd_status_t check_budget(const gd_budget_t *budget, gd_error_t *err)
{
    return gd_budget_check(budget, "computing the minimum-perturbation frame", err);
}

/* phi of quadrature point g of cell (ci, cj) and its local (s, t). */
static void quad_point(const mesh_t *m, int ci, int cj, int g, double phi[2], double st[2])
{
    st[0] = gauss_pt[g & 1];
    st[1] = gauss_pt[g >> 1];
    phi[0] = m->lo[0] + (ci + st[0]) * m->h[0];
    phi[1] = m->lo[1] + (cj + st[1]) * m->h[1];
}

static gd_status_t solve_rotation(const mesh_t *m, double *b, const gd_budget_t *budget,
                                  int *iters, double *resid, gd_error_t *err)
{
    int n = m->n;
    size_t N = (size_t)n * n;
    gd_csr_t K = {0};
    gd_status_t st = q1_pattern(&K, n, 1, err);
    double *rhs = calloc(N, sizeof *rhs);
    if (st == GD_OK && !rhs)
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the rotation system");
    double wq = 0.25 * m->h[0] * m->h[1];
    for (int cj = 0; st == GD_OK && cj < n - 1; cj++)
        for (int ci = 0; ci < n - 1; ci++) {
            size_t k[4];
            cell_nodes(n, ci, cj, k);
            for (int g = 0; g < GAUSS_PER_CELL; g++) {
                double phi[2], s[2], N4[4], dN[4][2];
                quad_point(m, ci, cj, g, phi, s);
                q1_basis(s[0], s[1], m->h, N4, dN);
                const double (*A)[2] = m->A[((size_t)cj * (n - 1) + ci) * GAUSS_PER_CELL + g];
                for (int a = 0; a < 4; a++) {
                    rhs[k[a]] -= wq * (A[2][0] * dN[a][0] + A[2][1] * dN[a][1]);
                    for (int c = 0; c < 4; c++)
                        gd_csr_add(&K, k[a], k[c], wq * (dN[a][0] * dN[c][0] + dN[a][1] * dN[c][1]));
                }
            }
        }
    if (st == GD_OK) {
        /* The Neumann system is singular (constants); its right side sums to
         * zero exactly, so remove the rounding residue and CG stays in range. */
        double mean = 0;
        for (size_t i = 0; i < N; i++)
            mean += rhs[i];
        mean /= (double)N;
        for (size_t i = 0; i < N; i++)
            rhs[i] -= mean;
        gd_cg_opts_t o = {.rel_tol = 1e-11, .max_iter = 20 * N + 100, .budget = budget};
        size_t it = 0;
        memset(b, 0, N * sizeof *b);
        st = gd_cg_solve(&K, rhs, b, &o, &it, resid, err);
        *iters = (int)it;
    }
    free(rhs);
    gd_csr_free(&K);
    return st;
}

static gd_status_t solve_translation(const mesh_t *m, const double *b, double *uv,
                                     const gd_budget_t *budget, int *iters, double *resid,
                                     gd_error_t *err)
{
    int n = m->n;
    size_t N = (size_t)n * n;
    gd_csr_t K = {0};
    gd_status_t st = q1_pattern(&K, n, 2, err);
    double *rhs = calloc(2 * N, sizeof *rhs);
    if (st == GD_OK && !rhs)
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the translation system");
    double wq = 0.25 * m->h[0] * m->h[1];
    for (int cj = 0; st == GD_OK && cj < n - 1; cj++)
        for (int ci = 0; ci < n - 1; ci++) {
            size_t k[4];
            cell_nodes(n, ci, cj, k);
            for (int g = 0; g < GAUSS_PER_CELL; g++) {
                double phi[2], s[2], N4[4], dN[4][2];
                quad_point(m, ci, cj, g, phi, s);
                q1_basis(s[0], s[1], m->h, N4, dN);
                const double (*A)[2] = m->A[((size_t)cj * (n - 1) + ci) * GAUSS_PER_CELL + g];
                /* Ar after the rotation step at this point */
                double bq = 0, gb[2] = {0, 0};
                for (int a = 0; a < 4; a++) {
                    bq += N4[a] * b[k[a]];
                    gb[0] += dN[a][0] * b[k[a]];
                    gb[1] += dN[a][1] * b[k[a]];
                }
                double cb = cos(bq), sb = sin(bq);
                double ax[2], ay[2], c[2];
                for (int col = 0; col < 2; col++) {
                    ax[col] = cb * A[0][col] + sb * A[1][col];
                    ay[col] = -sb * A[0][col] + cb * A[1][col];
                    c[col] = A[2][col] + gb[col];
                }
                double cc = c[0] * c[0] + c[1] * c[1];
                double ac = ax[0] * c[0] + ax[1] * c[1], dc = ay[0] * c[0] + ay[1] * c[1];
                for (int a = 0; a < 4; a++) {
                    double cgrad_a = c[0] * dN[a][0] + c[1] * dN[a][1];
                    rhs[k[a]] -= wq * (ax[0] * dN[a][0] + ax[1] * dN[a][1] + dc * N4[a]);
                    rhs[N + k[a]] -= wq * (ay[0] * dN[a][0] + ay[1] * dN[a][1] - ac * N4[a]);
                    for (int e = 0; e < 4; e++) {
                        double cgrad_e = c[0] * dN[e][0] + c[1] * dN[e][1];
                        double diag = dN[a][0] * dN[e][0] + dN[a][1] * dN[e][1] + cc * N4[a] * N4[e];
                        /* K_uv[a][e] = iint N_a c.grad N_e - N_e c.grad N_a */
                        double uv_ae = N4[a] * cgrad_e - N4[e] * cgrad_a;
                        gd_csr_add(&K, k[a], k[e], wq * diag);
                        gd_csr_add(&K, N + k[a], N + k[e], wq * diag);
                        gd_csr_add(&K, k[a], N + k[e], wq * uv_ae);
                        gd_csr_add(&K, N + k[a], k[e], -wq * uv_ae);
                    }
                }
            }
        }
    if (st == GD_OK) {
        gd_cg_opts_t o = {.rel_tol = 1e-11, .max_iter = 40 * N + 100, .budget = budget};
        size_t it = 0;
        memset(uv, 0, 2 * N * sizeof *uv);
        st = gd_cg_solve(&K, rhs, uv, &o, &it, resid, err);
        *iters = (int)it;
    }
    free(rhs);
    gd_csr_free(&K);
    return st;
}

gd_status_t gd_minpert_solve(const gd_model_t *model, const double (*region)[2], int n,
                             const gd_budget_t *budget, gd_minpert_field_t **out,
                             gd_error_t *err)
{
    *out = NULL;
    if (n < GD_MINPERT_GRID_MIN || n > GD_MINPERT_GRID_MAX)
        return gd_error_set(err, GD_EINVAL, "grid", "grid must have %d..%d nodes per side, got %d",
                            GD_MINPERT_GRID_MIN, GD_MINPERT_GRID_MAX, n);
    for (int d = 0; d < 2; d++)
        if (!isfinite(region[d][0]) || !isfinite(region[d][1]) || !(region[d][1] > region[d][0]))
            return gd_error_set(err, GD_EINVAL, d == 0 ? "region/phi1" : "region/phi2",
                                "region must be a finite interval [lo, hi] with lo < hi");
    gd_status_t st = gd_model_validate(model, err);
    if (st != GD_OK)
        return st;

    mesh_t m = {.n = n};
    for (int d = 0; d < 2; d++) {
        m.lo[d] = region[d][0];
        m.h[d] = (region[d][1] - region[d][0]) / (n - 1);
    }
    m.ncell = (size_t)(n - 1) * (n - 1);
    m.nq = m.ncell * GAUSS_PER_CELL;
    size_t N = (size_t)n * n;
    m.A = malloc(m.nq * sizeof *m.A);
    double *b = malloc(N * sizeof *b), *uv = malloc(2 * N * sizeof *uv);
    gd_minpert_field_t *f = field_alloc(n);
    if (!m.A || !b || !uv || !f)
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory for a %d x %d minimum-perturbation grid", n, n);

    for (int cj = 0; st == GD_OK && cj < n - 1; cj++) {
        st = check_budget(budget, err);
        gd_budget_progress(budget, 0.2 * cj / (n - 1), "solve");
        for (int ci = 0; st == GD_OK && ci < n - 1; ci++)
            for (int g = 0; st == GD_OK && g < GAUSS_PER_CELL; g++) {
                double phi[2], s[2];
                quad_point(&m, ci, cj, g, phi, s);
                gd_conn_t c;
                st = gd_connection_eval(model, NULL, phi, 0, &c, err);
                if (st == GD_OK)
                    memcpy(m.A[((size_t)cj * (n - 1) + ci) * GAUSS_PER_CELL + g], c.A[GD_D0],
                           sizeof c.A[GD_D0]);
            }
    }
    gd_budget_progress(budget, 0.2, "solve");
    if (st == GD_OK)
        st = solve_rotation(&m, b, budget, &f->cg_iterations[0], &f->cg_residual[0], err);
    if (st == GD_OK) {
        memcpy(f->region, region, sizeof f->region);
        field_set_scales(f);
        /* pin the rotation's free constant: b = 0 at the origin, or at the
         * region's centre when the origin is outside */
        int has_origin = region[0][0] <= 0 && 0 <= region[0][1] && region[1][0] <= 0 &&
                         0 <= region[1][1];
        double pin[2];
        for (int d = 0; d < 2; d++)
            pin[d] = has_origin ? 0 : 0.5 * (region[d][0] + region[d][1]);
        memcpy(f->node[2], b, N * sizeof *b);
        st = spline_fit_2d(f->node[2], n, f->coef[2], err);
        if (st == GD_OK) {
            gd_beta_t bt;
            st = gd_minpert_beta(f, pin, 0, &bt, err);
            if (st == GD_OK)
                for (size_t i = 0; i < N; i++)
                    b[i] -= bt.b[GD_D0][2];
        }
    }
    if (st == GD_OK)
        st = check_budget(budget, err);
    gd_budget_progress(budget, 0.5, "solve");
    if (st == GD_OK)
        st = solve_translation(&m, b, uv, budget, &f->cg_iterations[1], &f->cg_residual[1], err);
    if (st == GD_OK) {
        for (size_t i = 0; i < N; i++) {
            double cb = cos(b[i]), sb = sin(b[i]);
            f->node[0][i] = cb * uv[i] - sb * uv[N + i];
            f->node[1][i] = sb * uv[i] + cb * uv[N + i];
            f->node[2][i] = b[i];
            if (!isfinite(f->node[0][i]) || !isfinite(f->node[1][i]) || !isfinite(b[i])) {
                st = gd_error_set(err, GD_ENOCONV, NULL, "minimum-perturbation solve produced a "
                                  "non-finite frame");
                break;
            }
        }
    }
    for (int c = 0; st == GD_OK && c < 3; c++)
        st = spline_fit_2d(f->node[c], n, f->coef[c], err);
    free(m.A);
    free(b);
    free(uv);
    if (st != GD_OK) {
        gd_minpert_free(f);
        return st;
    }
    gd_budget_progress(budget, 1.0, "solve");
    *out = f;
    return GD_OK;
}

/* ---- blob ---------------------------------------------------------------- */

#define BLOB_MAGIC 0x504d4447u /* "GDMP" */

typedef struct {
    uint32_t magic, version;
    int32_t n, pad;
    double region[2][2];
    int32_t cg_iterations[2];
    double cg_residual[2];
} blob_header_t;

static size_t blob_len(int n)
{
    return sizeof(blob_header_t) + 3 * ((size_t)n * n + (size_t)(n + 2) * (n + 2)) * sizeof(double);
}

gd_status_t gd_minpert_to_blob(const gd_minpert_field_t *f, void **blob, size_t *len,
                               gd_error_t *err)
{
    *blob = NULL;
    *len = 0;
    size_t L = blob_len(f->n);
    unsigned char *p = malloc(L);
    if (!p)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory serialising a frame field");
    blob_header_t h = {.magic = BLOB_MAGIC, .version = GD_MINPERT_VERSION, .n = f->n};
    memcpy(h.region, f->region, sizeof h.region);
    for (int i = 0; i < 2; i++) {
        h.cg_iterations[i] = f->cg_iterations[i];
        h.cg_residual[i] = f->cg_residual[i];
    }
    memcpy(p, &h, sizeof h);
    size_t off = sizeof h, nn = (size_t)f->n * f->n, cc = (size_t)(f->n + 2) * (f->n + 2);
    for (int c = 0; c < 3; c++) {
        memcpy(p + off, f->node[c], nn * sizeof(double));
        off += nn * sizeof(double);
        memcpy(p + off, f->coef[c], cc * sizeof(double));
        off += cc * sizeof(double);
    }
    *blob = p;
    *len = L;
    return GD_OK;
}

gd_status_t gd_minpert_from_blob(const void *blob, size_t len, gd_minpert_field_t **out,
                                 gd_error_t *err)
{
    *out = NULL;
    blob_header_t h;
    if (!blob || len < sizeof h)
        return gd_error_set(err, GD_EINVAL, NULL, "frame blob too short");
    memcpy(&h, blob, sizeof h);
    if (h.magic != BLOB_MAGIC || h.version != GD_MINPERT_VERSION)
        return gd_error_set(err, GD_EINVAL, NULL, "frame blob has the wrong magic or version");
    if (h.n < GD_MINPERT_GRID_MIN || h.n > GD_MINPERT_GRID_MAX || len != blob_len(h.n))
        return gd_error_set(err, GD_EINVAL, NULL, "frame blob has an inconsistent size");
    gd_minpert_field_t *f = field_alloc(h.n);
    if (!f)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory reading a frame blob");
    memcpy(f->region, h.region, sizeof f->region);
    field_set_scales(f);
    for (int i = 0; i < 2; i++) {
        f->cg_iterations[i] = h.cg_iterations[i];
        f->cg_residual[i] = h.cg_residual[i];
    }
    const unsigned char *p = blob;
    size_t off = sizeof h, nn = (size_t)h.n * h.n, cc = (size_t)(h.n + 2) * (h.n + 2);
    int ok = 1;
    for (int c = 0; c < 3; c++) {
        memcpy(f->node[c], p + off, nn * sizeof(double));
        off += nn * sizeof(double);
        memcpy(f->coef[c], p + off, cc * sizeof(double));
        off += cc * sizeof(double);
        for (size_t i = 0; i < nn; i++)
            ok &= isfinite(f->node[c][i]) != 0;
        for (size_t i = 0; i < cc; i++)
            ok &= isfinite(f->coef[c][i]) != 0;
    }
    for (int d = 0; d < 2; d++)
        ok &= isfinite(f->region[d][0]) && isfinite(f->region[d][1]) && f->region[d][1] > f->region[d][0];
    if (!ok) {
        gd_minpert_free(f);
        return gd_error_set(err, GD_EINVAL, NULL, "frame blob holds non-finite values");
    }
    *out = f;
    return GD_OK;
}
