/* cbvi_cells: the area integral of the paper's eq. (surfint),
 * I = iint w(phi) DA'(phi) dphi1 dphi2 (w the gait's winding number), in
 * the minimum-perturbation frame (core/minpert.h), cell by cell.
 *
 * The frame's beta is a tensor cubic B-spline on an n x n grid, so
 * DA' = Ad(beta^-1) DA (curvature.h; only beta's value enters) is analytic
 * inside every grid cell and only C2 across the grid lines.  The grid is
 * refined to cells at most CELL_MAX_WIDTH wide (every grid line a cell
 * line) and the loop is cut into pieces, one per cell it passes through
 * (the cut cells K).  Then
 *   I = sum over cells outside K of w_c iint_c DA'
 *     + oint Q_K dphi2,   Q_K(phi1, phi2) = int_{-inf}^{phi1} chi_K DA' dt,
 * chi_K the indicator of K.  The second term is Green's theorem for
 * iint w chi_K DA': for every horizontal line phi2 = y, w(., y) is a step
 * function jumping by the crossing's sign sigma_c at the loop's crossings
 * x_c, so sum_c sigma_c Q_K(x_c, y) = int w(x, y) dQ_K/dx dx (Q_K is
 * absolutely continuous in x; no smoothness in y is needed, so chi_K may
 * jump at the cell rows), and oint Q_K dphi2 is the integral of that sum
 * over y.
 *  - Outside K w is constant on a cell: the signed crossings of the
 *    cell's centre line to its right (ray casting; the loop meets that line
 *    only in K cells of the same row, pieces whose ends are on either side
 *    count +-1).  iint_c DA' is tensor Gauss-Legendre, GL_NODES^2 points.
 *  - On a cell of K, DA' is replaced by its tensor interpolant on
 *    CHEB_NODES^2 Chebyshev points; its integral in phi1 from the cell's
 *    left line is a Chebyshev series in closed form, and Q_K at a point of
 *    the loop is the sum of the full-width integrals of the K cells to its
 *    left in its row plus the partial one of its own cell, interpolated in
 *    phi2 (barycentric).  The boundary integral then costs no evaluation of
 *    DA': adaptive Gauss-Kronrod per piece on the polynomials.
 * DA' is evaluated on the tensor nodes through the connection's outer-link
 * parts (internal/conn_outer.h), tabulated once per node of each axis.
 * The cell rules are fixed: their error, at most 4e-13 relative over the
 * convergence study in tests/test_cbvi_cells.c (against the direct Green
 * quadrature at rtol 1e-13, atol 1e-15), is below the default tolerances;
 * the boundary quadrature takes the requested ones.  Cost: about
 * GL_NODES^2 evaluations of DA' a cell inside the loop and CHEB_NODES^2 a
 * cell on it (2 to 16 ms for loops within the default fields' regions),
 * where the direct quadrature took about 75 a cell of the bounding box, each
 * dearer. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal/cbvi_cells.h"
#include "internal/conn_outer.h"
#include "internal/curvature_parts.h"
#include "internal/quadrature.h"
#include "internal/three_link.h"
#include "minpert.h"

/* The rules chosen by the convergence study recorded in
 * tests/test_cbvi_cells.c (overridable with -D to repeat it). */
#ifndef CELL_MAX_WIDTH
#define CELL_MAX_WIDTH 0.16
#endif
#ifndef GL_NODES
#define GL_NODES 5
#endif
#ifndef CHEB_NODES
#define CHEB_NODES 8
#endif
#define PIECE_SAMPLES 256

typedef struct {
    const gd_model_t *model;
    const gd_minpert_field_t *field;
    double k[3][3];
    double lo[2], h[2];        /* cell lines lo + i h */
    long ncell[2];             /* cells over the region, per axis */
    double region[2][2];
} grid_t;

typedef struct {
    double s0, s1;
    size_t seg;
    long cell[2];              /* over the whole region */
} piece_t;

typedef struct {
    piece_t *p;
    size_t n, cap;
} pieces_t;

/* the Chebyshev series of int_{-1}^{u} DA'(x(t), y_b) dt per node y_b, and
 * the full-width integrals of the K cells left of this one in its row */
typedef struct {
    double B[CHEB_NODES][CHEB_NODES + 1][3];
    double left[CHEB_NODES][3];
} kcell_t;

typedef struct {
    const grid_t *g;
    const gd_gait_t *gait;
    const pieces_t *pcs;
    const kcell_t *kc;
    const long *kindex;        /* window cell -> kc index */
    long i0, j0, ni;
    double cheb_u[CHEB_NODES], cheb_bw[CHEB_NODES];
    const gd_budget_t *budget;
} outer_t;

static const double gl_x5[5] = {-0.9061798459386639928, -0.5384693101056830910, 0.0,
                                0.5384693101056830910, 0.9061798459386639928};
static const double gl_w5[5] = {0.2369268850561890875, 0.4786286704993664680,
                                0.5688888888888888889, 0.4786286704993664680,
                                0.2369268850561890875};

static void gl_rule(int n, double *x, double *w)
{
    if (n == 5) {
        memcpy(x, gl_x5, sizeof gl_x5);
        memcpy(w, gl_w5, sizeof gl_w5);
        return;
    }
    /* Newton on the Legendre polynomial (any other n) */
    for (int i = 0; i < n; i++) {
        double z = cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 1;
        for (int it = 0; it < 100; it++) {
            double p0 = 1, p1 = z;
            for (int k = 2; k <= n; k++) {
                double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (z * p1 - p0) / (z * z - 1);
            double dz = p1 / dp;
            z -= dz;
            if (fabs(dz) < 1e-16)
                break;
        }
        x[n - 1 - i] = z;
        w[n - 1 - i] = 2 / ((1 - z * z) * dp * dp);
    }
}

int gd_cbvi_cells_applies(const gd_frame_t *frame, double max_step)
{
    if (!frame || frame->kind != GD_FRAME_CUSTOM || frame->beta_fn != gd_minpert_beta ||
        !frame->beta_data)
        return 0;
    const gd_minpert_field_t *f = frame->beta_data;
    for (int k = 0; k < 2; k++)
        if (!((f->region[k][1] - f->region[k][0]) / (f->n - 1) <= max_step))
            return 0;
    return 1;
}

static long cell_of(const grid_t *g, int k, double v)
{
    long c = (long)floor((v - g->lo[k]) / g->h[k]);
    return c < 0 ? 0 : c >= g->ncell[k] ? g->ncell[k] - 1 : c;
}

static int inside_region(const grid_t *g, const double phi[2])
{
    for (int k = 0; k < 2; k++) {
        double slack = 1e-9 * (g->region[k][1] - g->region[k][0]);
        if (!(phi[k] >= g->region[k][0] - slack && phi[k] <= g->region[k][1] + slack))
            return 0;
    }
    return 1;
}

static int push_cut(double **cuts, size_t *n, size_t *cap, double s)
{
    if (*n == *cap) {
        size_t c = *cap ? 2 * *cap : 64;
        double *grown = realloc(*cuts, c * sizeof *grown);
        if (!grown)
            return 0;
        *cuts = grown;
        *cap = c;
    }
    (*cuts)[(*n)++] = s;
    return 1;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Where phi_k(s) passes cell line `line` on [a, b] (phi_k monotone there,
 * its cell below the line at one end and at or above it at the other):
 * bisection to rounding on the cell index itself, so a point on the line
 * counts on the side cell_of puts it (a line's value rounded from the
 * loop's own evaluation, a square's edge on a grid line). */
static double bisect_line(const grid_t *g, const gd_gait_t *gait, size_t seg, int k, long line,
                          double a, double b)
{
    double ph[3][2];
    gd_gait_eval(gait, seg, a, 0, ph);
    int sa = cell_of(g, k, ph[0][k]) >= line;
    for (int it = 0; it < 80 && b - a > 1e-16; it++) {
        double m = 0.5 * (a + b);
        gd_gait_eval(gait, seg, m, 0, ph);
        if ((cell_of(g, k, ph[0][k]) >= line) == sa)
            a = m;
        else
            b = m;
    }
    return 0.5 * (a + b);
}

/* the extremum of phi_k between a and b where phi_k' changes sign */
static double bisect_extremum(const gd_gait_t *gait, size_t seg, int k, double a, double b)
{
    double ph[3][2];
    gd_gait_eval(gait, seg, a, 1, ph);
    int sa = ph[1][k] > 0;
    for (int it = 0; it < 80 && b - a > 1e-16; it++) {
        double m = 0.5 * (a + b);
        gd_gait_eval(gait, seg, m, 1, ph);
        if ((ph[1][k] > 0) == sa)
            a = m;
        else
            b = m;
    }
    return 0.5 * (a + b);
}

/* Cut every segment where phi1 or phi2 crosses a cell line: on
 * PIECE_SAMPLES samples a segment, each sample interval first split at the
 * extrema of either angle (sign changes of phi_k'), so each part is
 * monotone in both and every line it spans is crossed once (found by
 * bisection); a loop grazing a line between two samples is not missed
 * unless both its angles turn twice between them (see pieces_verified).
 * *inside = 0 when a sample or an extremum lies outside the region. */
static gd_status_t find_pieces(const grid_t *g, const gd_gait_t *gait, int per_segment,
                               pieces_t *out, int *inside, gd_error_t *err)
{
    double *cuts = NULL;
    size_t ncut = 0, cut_cap = 0;
    *inside = 1;
    for (size_t seg = 0; seg < gait->nseg && *inside; seg++) {
        double s0, s1, pa[3][2], pb[3][2];
        gd_gait_segment_range(gait, seg, &s0, &s1);
        /* a straight segment is monotone in both angles (and inside the
         * region when its ends are): one interval */
        int linear = gait->kind == GD_GAIT_SQUARE ||
                     (gait->kind == GD_GAIT_POLYLINE && gait->interpolation == GD_INTERP_LINEAR);
        int samples = linear ? 1 : per_segment;
        ncut = 0;
        gd_gait_eval(gait, seg, s0, 1, pa);
        if (!inside_region(g, pa[0])) {
            *inside = 0;
            break;
        }
        for (int j = 1; j <= samples; j++) {
            double sa = s0 + (s1 - s0) * (j - 1) / samples;
            double sb = j == samples ? s1 : s0 + (s1 - s0) * j / samples;
            gd_gait_eval(gait, seg, sb, 1, pb);
            if (!inside_region(g, pb[0])) {
                *inside = 0;
                break;
            }
            double part[4] = {sa, 0, 0, 0};
            int np = 1;
            for (int k = 0; k < 2; k++)
                if (pa[1][k] * pb[1][k] < 0) {
                    double e = bisect_extremum(gait, seg, k, sa, sb), pe[3][2];
                    gd_gait_eval(gait, seg, e, 0, pe);
                    if (!inside_region(g, pe[0]))
                        *inside = 0;
                    part[np++] = e;
                }
            if (!*inside)
                break;
            if (np == 3 && part[2] < part[1]) {
                double t = part[1];
                part[1] = part[2];
                part[2] = t;
            }
            part[np++] = sb;
            for (int q = 0; q + 1 < np; q++) {
                double u = part[q], v = part[q + 1], pu[3][2], pv[3][2];
                if (!(v > u))
                    continue;
                gd_gait_eval(gait, seg, u, 0, pu);
                gd_gait_eval(gait, seg, v, 0, pv);
                for (int k = 0; k < 2; k++) {
                    long cu = cell_of(g, k, pu[0][k]), cv = cell_of(g, k, pv[0][k]);
                    long a = cu < cv ? cu : cv, b = cu < cv ? cv : cu;
                    for (long line = a + 1; line <= b; line++) {
                        if (!push_cut(&cuts, &ncut, &cut_cap, bisect_line(g, gait, seg, k, line, u, v)))
                            goto oom;
                    }
                }
            }
            memcpy(pa, pb, sizeof pa);
        }
        if (!*inside)
            break;
        if (ncut > 1)
            qsort(cuts, ncut, sizeof *cuts, cmp_double);
        double start = s0;
        for (size_t c = 0; c <= ncut; c++) {
            double end = c < ncut ? cuts[c] : s1;
            if (c < ncut && !(end - start > 1e-14 * (s1 - s0)))
                continue;
            if (out->n == out->cap) {
                size_t cap = out->cap ? 2 * out->cap : 256;
                piece_t *grown = realloc(out->p, cap * sizeof *grown);
                if (!grown)
                    goto oom;
                out->p = grown;
                out->cap = cap;
            }
            piece_t *p = &out->p[out->n++];
            double pm[3][2];
            gd_gait_eval(gait, seg, 0.5 * (start + end), 0, pm);
            p->s0 = start;
            p->s1 = end;
            p->seg = seg;
            for (int k = 0; k < 2; k++)
                p->cell[k] = cell_of(g, k, pm[0][k]);
            start = end;
        }
    }
    free(cuts);
    return GD_OK;
oom:
    free(cuts);
    return gd_error_set(err, GD_ENOMEM, NULL, "out of memory cutting the gait at the cell lines");
}

/* 1 when PIECE_CHECKS points inside every piece lie in its cell (up to a
 * rounding margin at the lines): the check that no sample interval hid two
 * turns of an angle (a Fourier gait of many harmonics), after which the
 * pieces are cut again on more samples. */
#define PIECE_CHECKS 8
static int pieces_verified(const grid_t *g, const gd_gait_t *gait, const pieces_t *pcs)
{
    for (size_t i = 0; i < pcs->n; i++) {
        const piece_t *p = &pcs->p[i];
        for (int q = 1; q <= PIECE_CHECKS; q++) {
            double ph[3][2];
            gd_gait_eval(gait, p->seg, p->s0 + (p->s1 - p->s0) * q / (PIECE_CHECKS + 1), 0, ph);
            for (int k = 0; k < 2; k++) {
                double lo = g->lo[k] + (double)p->cell[k] * g->h[k], margin = 1e-9 * g->h[k];
                if (ph[0][k] < lo - margin || ph[0][k] > lo + g->h[k] + margin)
                    return 0;
            }
        }
    }
    return 1;
}

/* DA' at phi from the outer-link parts at phi1 and phi2 */
static gd_status_t da_prime(const grid_t *g, const gd_outer_jet_t *rear,
                            const gd_outer_jet_t *front, const double phi[2], double H[3],
                            gd_error_t *err)
{
    double a[GD_NDERIV][3][2], da[3];
    gd_status_t st = gd_connection_middle_curl(g->model, g->k, rear, front, phi, a, err);
    if (st != GD_OK)
        return st;
    gd_curvature_da_value(a, 1.0, da);
    gd_beta_t beta;
    if ((st = gd_minpert_beta(g->field, phi, 0, &beta, err)) != GD_OK)
        return st;
    gd_curvature_ad_value(da, beta.b[GD_D0], H);
    for (int r = 0; r < 3; r++)
        if (!isfinite(H[r]))
            return gd_error_set(err, GD_ESINGULAR, NULL, "curvature is not finite at (%.6g, %.6g)",
                                phi[0], phi[1]);
    return GD_OK;
}

/* Q_K at phi on piece p: the row's K cells left of p's, plus p's own from
 * its left line, interpolated in phi2 */
static void potential(const outer_t *o, const piece_t *p, const double phi[2], double Q[3])
{
    const grid_t *g = o->g;
    const kcell_t *c = &o->kc[o->kindex[(p->cell[1] - o->j0) * o->ni + (p->cell[0] - o->i0)]];
    double xl = g->lo[0] + (double)p->cell[0] * g->h[0], yl = g->lo[1] + (double)p->cell[1] * g->h[1];
    double ux = 2 * (phi[0] - xl) / g->h[0] - 1, uy = 2 * (phi[1] - yl) / g->h[1] - 1;
    double T[CHEB_NODES + 1];
    T[0] = 1;
    T[1] = ux;
    for (int j = 2; j <= CHEB_NODES; j++)
        T[j] = 2 * ux * T[j - 1] - T[j - 2];
    double num[3] = {0, 0, 0}, den = 0;
    for (int b = 0; b < CHEB_NODES; b++) {
        double G[3];
        for (int r = 0; r < 3; r++) {
            double F = 0;
            for (int j = 0; j <= CHEB_NODES; j++)
                F += c->B[b][j][r] * T[j];
            G[r] = c->left[b][r] + 0.5 * g->h[0] * F;
        }
        double d = uy - o->cheb_u[b];
        if (d == 0) {
            memcpy(Q, G, sizeof G);
            return;
        }
        double w = o->cheb_bw[b] / d;
        for (int r = 0; r < 3; r++)
            num[r] += w * G[r];
        den += w;
    }
    for (int r = 0; r < 3; r++)
        Q[r] = num[r] / den;
}

static gd_status_t outer_integrand(void *data, size_t piece, double s, double out[3],
                                   gd_error_t *err)
{
    const outer_t *o = data;
    const piece_t *p = &o->pcs->p[piece];
    double ph[3][2];
    gd_gait_eval(o->gait, p->seg, s, 1, ph);
    memset(out, 0, 3 * sizeof *out);
    if (ph[1][1] == 0)
        return GD_OK;
    double Q[3];
    potential(o, p, ph[0], Q);
    for (int r = 0; r < 3; r++)
        out[r] = Q[r] * ph[1][1];
    return GD_OK;
}

gd_status_t gd_cbvi_cells_area_integral(const gd_model_t *model, const gd_frame_t *frame,
                                        const gd_gait_t *gait, const gd_disp_tol_t *tol_in,
                                        const gd_budget_t *budget, double integral[3],
                                        int *applied, gd_error_t *err)
{
    *applied = 0;
    if (!gait || !gait->prepared)
        return gd_error_set(err, GD_EINVAL, "gait", "gait is not prepared");
    if (!gd_cbvi_cells_applies(frame, INFINITY))
        return gd_error_set(err, GD_EINVAL, NULL, "the cell method needs a grid frame");
    gd_status_t st = gd_model_validate(model, err);
    if (st != GD_OK)
        return st;
    gd_disp_tol_t tol;
    gd_disp_tol_effective(tol_in, &tol);
    grid_t g = {.model = model, .field = frame->beta_data};
    gd_model_tensors(model, g.k);
    memcpy(g.region, g.field->region, sizeof g.region);
    for (int k = 0; k < 2; k++) {
        double step = (g.region[k][1] - g.region[k][0]) / (g.field->n - 1);
        long f = (long)ceil(step / CELL_MAX_WIDTH - 1e-12);
        if (f < 1)
            f = 1;
        g.lo[k] = g.region[k][0];
        g.h[k] = step / (double)f;
        g.ncell[k] = (long)(g.field->n - 1) * f;
    }
    pieces_t pcs = {NULL, 0, 0};
    int inside = 0, verified = 0;
    for (int samples = PIECE_SAMPLES; samples <= 16 * PIECE_SAMPLES && !verified; samples *= 4) {
        pcs.n = 0;
        if ((st = find_pieces(&g, gait, samples, &pcs, &inside, err)) != GD_OK || !inside)
            break;
        verified = pieces_verified(&g, gait, &pcs);
    }
    if (st != GD_OK || !inside || !verified) {
        /* outside the region (or pieces that would not settle): the
         * caller's direct quadrature */
        free(pcs.p);
        return st;
    }
    *applied = 1;
    memset(integral, 0, 3 * sizeof *integral);
    if (pcs.n == 0) {
        free(pcs.p);
        return GD_OK;
    }
    /* the window of cells the loop spans */
    long lo[2] = {pcs.p[0].cell[0], pcs.p[0].cell[1]}, hi[2] = {lo[0], lo[1]};
    for (size_t i = 0; i < pcs.n; i++)
        for (int k = 0; k < 2; k++) {
            lo[k] = pcs.p[i].cell[k] < lo[k] ? pcs.p[i].cell[k] : lo[k];
            hi[k] = pcs.p[i].cell[k] > hi[k] ? pcs.p[i].cell[k] : hi[k];
        }
    long ni = hi[0] - lo[0] + 1, nj = hi[1] - lo[1] + 1;
    size_t ncw = (size_t)ni * (size_t)nj;
    int *cross = calloc(ncw, sizeof *cross);
    long *kindex = malloc(ncw * sizeof *kindex);
    gd_outer_jet_t *rear = malloc((size_t)ni * (GL_NODES + CHEB_NODES) * sizeof *rear);
    gd_outer_jet_t *front = malloc((size_t)nj * (GL_NODES + CHEB_NODES) * sizeof *front);
    kcell_t *kc = NULL;
    double glx[GL_NODES], glw[GL_NODES];
    outer_t o = {.g = &g, .gait = gait, .pcs = &pcs, .i0 = lo[0], .j0 = lo[1], .ni = ni,
                 .budget = budget};
    int *wrow = malloc((size_t)ni * sizeof *wrow);
    if (!cross || !kindex || !rear || !front || !wrow) {
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the cells of the loop");
        goto done;
    }
    gl_rule(GL_NODES, glx, glw);
    for (int b = 0; b < CHEB_NODES; b++) {
        double t = (2 * b + 1) * M_PI / (2 * CHEB_NODES);
        o.cheb_u[b] = cos(t);
        o.cheb_bw[b] = (b % 2 ? -1 : 1) * sin(t);
    }
    /* cut cells, and the crossings of each row's centre line */
    for (size_t i = 0; i < ncw; i++)
        kindex[i] = -1;
    long nk = 0;
    for (size_t i = 0; i < pcs.n; i++) {
        const piece_t *p = &pcs.p[i];
        size_t w = (size_t)(p->cell[1] - lo[1]) * (size_t)ni + (size_t)(p->cell[0] - lo[0]);
        if (kindex[w] < 0)
            kindex[w] = nk++;
        double yc = g.lo[1] + ((double)p->cell[1] + 0.5) * g.h[1], a[3][2], b[3][2];
        gd_gait_eval(gait, p->seg, p->s0, 0, a);
        gd_gait_eval(gait, p->seg, p->s1, 0, b);
        cross[w] += (b[0][1] >= yc) - (a[0][1] >= yc);
    }
    if (!(kc = malloc((size_t)nk * sizeof *kc))) {
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the cells of the loop");
        goto done;
    }
    /* the outer-link parts at every node of each axis: the rear link's
     * along phi1, the front link's along phi2 */
    for (int d = 0; d < 2; d++) {
        long nd = d == 0 ? ni : nj;
        gd_outer_jet_t *jets = d == 0 ? rear : front;
        for (long i = 0; i < nd; i++)
            for (int a = 0; a < GL_NODES + CHEB_NODES; a++) {
                double u = a < GL_NODES ? glx[a] : o.cheb_u[a - GL_NODES];
                double v = g.lo[d] + ((double)(lo[d] + i) + 0.5 * (1 + u)) * g.h[d];
                gd_connection_outer_jet(model, g.k, d == 0 ? GD_LINK_REAR : GD_LINK_FRONT, v, 1,
                                        &jets[(size_t)i * (GL_NODES + CHEB_NODES) + a]);
            }
    }
    /* Chebyshev coefficient matrix cos(j theta_a) */
    double ccos[CHEB_NODES][CHEB_NODES];
    for (int j = 0; j < CHEB_NODES; j++)
        for (int a = 0; a < CHEB_NODES; a++)
            ccos[j][a] = cos(j * (2 * a + 1) * M_PI / (2 * CHEB_NODES));
    double inner[3] = {0, 0, 0};
    for (long j = 0; j < nj && st == GD_OK; j++) {
        if ((st = gd_budget_check(budget, "cBVI area integral", err)) != GD_OK)
            break;
        gd_budget_progress(budget, 0.9 * (double)j / (double)nj, "cbvi");
        const gd_outer_jet_t *fr = &front[(size_t)j * (GL_NODES + CHEB_NODES)];
        double yl = g.lo[1] + (double)(lo[1] + j) * g.h[1];
        int wind = 0;
        double left[CHEB_NODES][3];
        memset(left, 0, sizeof left);
        /* winding numbers from the right (the crossings to a cell's right) */
        for (long i = ni - 1; i >= 0; i--) {
            wrow[i] = wind;
            wind += cross[(size_t)j * (size_t)ni + (size_t)i];
        }
        for (long i = 0; i < ni && st == GD_OK; i++) {
            const gd_outer_jet_t *re = &rear[(size_t)i * (GL_NODES + CHEB_NODES)];
            double xl = g.lo[0] + (double)(lo[0] + i) * g.h[0];
            long q = kindex[(size_t)j * (size_t)ni + (size_t)i];
            if (q < 0) {
                if (wrow[i] == 0)
                    continue;
                double cs[3] = {0, 0, 0};
                for (int b = 0; b < GL_NODES && st == GD_OK; b++) {
                    double phi[2] = {0, yl + 0.5 * (1 + glx[b]) * g.h[1]}, rs[3] = {0, 0, 0};
                    for (int a = 0; a < GL_NODES; a++) {
                        double H[3];
                        phi[0] = xl + 0.5 * (1 + glx[a]) * g.h[0];
                        if ((st = da_prime(&g, &re[a], &fr[b], phi, H, err)) != GD_OK)
                            break;
                        for (int r = 0; r < 3; r++)
                            rs[r] += glw[a] * H[r];
                    }
                    for (int r = 0; r < 3; r++)
                        cs[r] += glw[b] * rs[r];
                }
                for (int r = 0; r < 3; r++)
                    inner[r] += wrow[i] * cs[r];
                continue;
            }
            kcell_t *c = &kc[q];
            memcpy(c->left, left, sizeof left);
            for (int b = 0; b < CHEB_NODES && st == GD_OK; b++) {
                double phi[2] = {0, yl + 0.5 * (1 + o.cheb_u[b]) * g.h[1]};
                double f[CHEB_NODES][3], ac[CHEB_NODES + 2][3];
                for (int a = 0; a < CHEB_NODES; a++) {
                    phi[0] = xl + 0.5 * (1 + o.cheb_u[a]) * g.h[0];
                    if ((st = da_prime(&g, &re[GL_NODES + a], &fr[GL_NODES + b], phi, f[a], err)) !=
                        GD_OK)
                        break;
                }
                if (st != GD_OK)
                    break;
                /* p(u) = ac_0 / 2 + sum ac_j T_j(u); F(u) = int_{-1}^u p */
                memset(ac, 0, sizeof ac);
                for (int jj = 0; jj < CHEB_NODES; jj++)
                    for (int a = 0; a < CHEB_NODES; a++)
                        for (int r = 0; r < 3; r++)
                            ac[jj][r] += 2.0 / CHEB_NODES * ccos[jj][a] * f[a][r];
                for (int r = 0; r < 3; r++) {
                    double b0 = 0, full = 0;
                    for (int jj = 1; jj <= CHEB_NODES; jj++) {
                        double bj = (ac[jj - 1][r] - ac[jj + 1][r]) / (2 * jj);
                        c->B[b][jj][r] = bj;
                        b0 -= (jj % 2 ? -1 : 1) * bj;
                        full += bj;
                    }
                    c->B[b][0][r] = b0;
                    left[b][r] += 0.5 * g.h[0] * (b0 + full);
                }
            }
        }
    }
    if (st == GD_OK) {
        o.kc = kc;
        o.kindex = kindex;
        double *plo = malloc(pcs.n * sizeof *plo), *phi = malloc(pcs.n * sizeof *phi);
        if (!plo || !phi) {
            st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the cells of the loop");
        } else {
            for (size_t i = 0; i < pcs.n; i++) {
                plo[i] = pcs.p[i].s0;
                phi[i] = pcs.p[i].s1;
            }
            double boundary[3];
            st = gd_quad_gk_pieces(outer_integrand, &o, pcs.n, plo, phi, 1, tol.atol / 2,
                                   tol.rtol / 2, budget, boundary, NULL, NULL, err);
            if (st == GD_OK)
                for (int r = 0; r < 3; r++)
                    integral[r] = 0.25 * g.h[0] * g.h[1] * inner[r] + boundary[r];
        }
        free(plo);
        free(phi);
    }
done:
    free(wrow);
    free(cross);
    free(kindex);
    free(rear);
    free(front);
    free(kc);
    free(pcs.p);
    return st;
}
