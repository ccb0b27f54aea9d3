/* contour: marching squares, stitching, junctions and loop integrals of a
 * height function's zero set (core/contour.h; the paper's zero-level curves
 * of H_x and their junctions). */
#include "contour.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal/sparse.h"

typedef struct {
    int nx, ny;
    double x0, y0, hx, hy;
    size_t nh;              /* number of horizontal edges */
} lattice_t;

static void lattice_init(lattice_t *L, const gd_axis_t axis[2])
{
    L->nx = axis[0].count;
    L->ny = axis[1].count;
    L->x0 = axis[0].from;
    L->y0 = axis[1].from;
    L->hx = (axis[0].to - axis[0].from) / (axis[0].count - 1);
    L->hy = (axis[1].to - axis[1].from) / (axis[1].count - 1);
    L->nh = (size_t)L->ny * (L->nx - 1);
}

/* Edge ids: horizontal (i,j)-(i+1,j) -> j(nx-1)+i; vertical (i,j)-(i,j+1) -> nh + j nx + i. */
static size_t edge_h(const lattice_t *L, int i, int j) { return (size_t)j * (L->nx - 1) + i; }
static size_t edge_v(const lattice_t *L, int i, int j) { return L->nh + (size_t)j * L->nx + i; }

static void edge_ends(const lattice_t *L, size_t e, int a[2], int b[2])
{
    if (e < L->nh) {
        a[0] = (int)(e % (L->nx - 1));
        a[1] = (int)(e / (L->nx - 1));
        b[0] = a[0] + 1;
        b[1] = a[1];
    } else {
        e -= L->nh;
        a[0] = (int)(e % L->nx);
        a[1] = (int)(e / L->nx);
        b[0] = a[0];
        b[1] = a[1] + 1;
    }
}

static double node_x(const lattice_t *L, int i) { return L->x0 + i * L->hx; }
static double node_y(const lattice_t *L, int j) { return L->y0 + j * L->hy; }

/* The zero on edge e: linear interpolation, refined by Illinois on the exact
 * function (the grid values bracket it by construction). */
static gd_status_t edge_point(const lattice_t *L, const double *F, size_t e, gd_field_fn fn,
                              const void *data, double p[2], gd_error_t *err)
{
    int a[2], b[2];
    edge_ends(L, e, a, b);
    double fa = F[(size_t)a[1] * L->nx + a[0]], fb = F[(size_t)b[1] * L->nx + b[0]];
    double pa[2] = {node_x(L, a[0]), node_y(L, a[1])}, pb[2] = {node_x(L, b[0]), node_y(L, b[1])};
    double t = fa == fb ? 0.5 : fa / (fa - fb);
    if (fn && fa != 0 && fb != 0) {
        double lo = 0, hi = 1, flo = fa, fhi = fb;
        int side = 0;
        for (int it = 0; it < 60 && hi - lo > 1e-13; it++) {
            double q[2] = {pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1])};
            double f;
            gd_status_t st = fn(data, q, 0, &f, NULL, NULL, err);
            if (st != GD_OK)
                return st;
            if (f == 0) {
                lo = hi = t;
                break;
            }
            if ((f < 0) == (flo < 0)) {
                lo = t;
                flo = f;
                if (side == -1)
                    fhi *= 0.5;
                side = -1;
            } else {
                hi = t;
                fhi = f;
                if (side == 1)
                    flo *= 0.5;
                side = 1;
            }
            t = flo / (flo - fhi) * (hi - lo) + lo;
            if (!(t > lo && t < hi))
                t = 0.5 * (lo + hi);
        }
    }
    p[0] = pa[0] + t * (pb[0] - pa[0]);
    p[1] = pa[1] + t * (pb[1] - pa[1]);
    /* exact node coordinates on the axis lines keep stitched curves on the grid */
    if (e < L->nh)
        p[1] = pa[1];
    else
        p[0] = pa[0];
    return GD_OK;
}

typedef struct {
    size_t e[2];
} segment_t;

static gd_status_t marching(const lattice_t *L, const double *F, segment_t **segs, size_t *nseg,
                            gd_error_t *err)
{
    size_t cap = 256, n = 0;
    segment_t *s = malloc(cap * sizeof *s);
    if (!s)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory in marching squares");
    for (int j = 0; j < L->ny - 1; j++)
        for (int i = 0; i < L->nx - 1; i++) {
            /* corners counter-clockwise from (i,j); "positive" is F >= 0 */
            double f[4] = {F[(size_t)j * L->nx + i], F[(size_t)j * L->nx + i + 1],
                           F[(size_t)(j + 1) * L->nx + i + 1], F[(size_t)(j + 1) * L->nx + i]};
            int pos[4], code = 0;
            for (int k = 0; k < 4; k++) {
                pos[k] = f[k] >= 0;
                code |= pos[k] << k;
            }
            if (code == 0 || code == 15)
                continue;
            /* edges: 0 bottom (c0-c1), 1 right (c1-c2), 2 top (c3-c2), 3 left (c0-c3) */
            size_t E[4] = {edge_h(L, i, j), edge_v(L, i + 1, j), edge_h(L, i, j + 1), edge_v(L, i, j)};
            int cut[4] = {pos[0] != pos[1], pos[1] != pos[2], pos[3] != pos[2], pos[0] != pos[3]};
            segment_t add[2];
            int nadd = 0;
            if (code == 5 || code == 10) {
                /* asymptotic decider: the bilinear interpolant's saddle value
                 * says whether the c0-c2 diagonal pair is connected */
                double den = f[0] + f[2] - f[1] - f[3];
                double saddle = den != 0 ? (f[0] * f[2] - f[1] * f[3]) / den : 0;
                int diag02_connected = (saddle >= 0) == (pos[0] != 0);
                if (diag02_connected) {
                    add[0] = (segment_t){{E[0], E[1]}}; /* cut off c1 */
                    add[1] = (segment_t){{E[2], E[3]}}; /* cut off c3 */
                } else {
                    add[0] = (segment_t){{E[3], E[0]}}; /* cut off c0 */
                    add[1] = (segment_t){{E[1], E[2]}}; /* cut off c2 */
                }
                nadd = 2;
            } else {
                int k0 = -1, k1 = -1;
                for (int k = 0; k < 4; k++)
                    if (cut[k]) {
                        if (k0 < 0)
                            k0 = k;
                        else
                            k1 = k;
                    }
                add[0] = (segment_t){{E[k0], E[k1]}};
                nadd = 1;
            }
            for (int k = 0; k < nadd; k++) {
                if (n == cap) {
                    cap *= 2;
                    segment_t *t = realloc(s, cap * sizeof *s);
                    if (!t) {
                        free(s);
                        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory in marching squares");
                    }
                    s = t;
                }
                s[n++] = add[k];
            }
        }
    *segs = s;
    *nseg = n;
    return GD_OK;
}

static gd_status_t curve_push(gd_curve_t *c, size_t *cap, const double p[2], gd_error_t *err)
{
    /* a zero exactly at a node puts the crossings of its edges on the node:
     * keep one copy */
    if (c->npoints > 0 && c->points[c->npoints - 1][0] == p[0] &&
        c->points[c->npoints - 1][1] == p[1])
        return GD_OK;
    if (c->npoints == *cap) {
        size_t nc = *cap ? 2 * *cap : 16;
        double (*t)[2] = realloc(c->points, nc * sizeof *t);
        if (!t)
            return gd_error_set(err, GD_ENOMEM, NULL, "out of memory stitching curves");
        c->points = t;
        *cap = nc;
    }
    c->points[c->npoints][0] = p[0];
    c->points[c->npoints][1] = p[1];
    c->npoints++;
    return GD_OK;
}

/* Stitch segments sharing an edge into maximal polylines. */
static gd_status_t stitch(const lattice_t *L, const double *F, const segment_t *segs, size_t nseg,
                          gd_field_fn fn, const void *data, const gd_budget_t *budget,
                          gd_zero_set_t *z, gd_error_t *err)
{
    size_t nedges = L->nh + (size_t)(L->ny - 1) * L->nx;
    size_t *adj = malloc(2 * nedges * sizeof *adj);
    unsigned char *used = calloc(nseg ? nseg : 1, 1);
    double (*pt)[2] = malloc(nedges * sizeof *pt);
    unsigned char *have = calloc(nedges, 1);
    gd_status_t st = GD_OK;
    if (!adj || !used || !pt || !have)
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory stitching curves");
    const size_t NONE = (size_t)-1;
    for (size_t e = 0; st == GD_OK && e < 2 * nedges; e++)
        adj[e] = NONE;
    for (size_t s = 0; st == GD_OK && s < nseg; s++)
        for (int k = 0; k < 2; k++) {
            size_t e = segs[s].e[k];
            if (adj[2 * e] == NONE)
                adj[2 * e] = s;
            else
                adj[2 * e + 1] = s;
        }
    size_t curve_cap = 0, refined = 0;
    /* pass 0: open curves from edges used once (on the boundary);
     * pass 1: what remains is closed loops */
    for (int pass = 0; pass < 2 && st == GD_OK; pass++) {
        for (size_t s0 = 0; s0 < nseg && st == GD_OK; s0++) {
            if (used[s0])
                continue;
            size_t start_edge;
            if (pass == 0) {
                int k;
                for (k = 0; k < 2; k++) {
                    size_t e = segs[s0].e[k];
                    if (adj[2 * e + 1] == NONE)
                        break;
                }
                if (k == 2)
                    continue;
                start_edge = segs[s0].e[k];
            } else {
                start_edge = segs[s0].e[0];
            }
            if (z->ncurves == curve_cap) {
                size_t nc = curve_cap ? 2 * curve_cap : 8;
                gd_curve_t *t = realloc(z->curves, nc * sizeof *t);
                if (!t) {
                    st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory stitching curves");
                    break;
                }
                z->curves = t;
                curve_cap = nc;
            }
            /* tracing is the first half of gd_zero_level */
            gd_budget_progress(budget, 0.25 * (pass + (double)s0 / (double)nseg), "zero_level");
            gd_curve_t *c = &z->curves[z->ncurves++];
            memset(c, 0, sizeof *c);
            size_t cap = 0, e = start_edge, s = s0;
            for (;;) {
                if (!have[e]) {
                    /* each edge costs up to 60 evaluations of fn: a large
                     * zero set takes seconds, so look at the clock here */
                    if (refined++ % 64 == 0 &&
                        (st = gd_budget_check(budget, "tracing zero-level curves", err)) != GD_OK)
                        break;
                    st = edge_point(L, F, e, fn, data, pt[e], err);
                    if (st != GD_OK)
                        break;
                    have[e] = 1;
                }
                st = curve_push(c, &cap, pt[e], err);
                if (st != GD_OK)
                    break;
                if (s == NONE)
                    break;
                used[s] = 1;
                e = segs[s].e[0] == e ? segs[s].e[1] : segs[s].e[0];
                if (pass == 1 && e == start_edge) {
                    c->closed = 1;
                    break;
                }
                size_t a = adj[2 * e], b = adj[2 * e + 1];
                s = (a != NONE && !used[a]) ? a : (b != NONE && !used[b]) ? b : NONE;
            }
            if (st != GD_OK)
                break;
            while (c->closed && c->npoints > 1 && c->points[c->npoints - 1][0] == c->points[0][0] &&
                   c->points[c->npoints - 1][1] == c->points[0][1])
                c->npoints--;
            /* what collapsed onto grid nodes (H touching zero at isolated
             * nodes) is not a curve */
            if (c->npoints < (c->closed ? 3u : 2u)) {
                free(c->points);
                z->ncurves--;
            }
        }
    }
    free(adj);
    free(used);
    free(pt);
    free(have);
    return st;
}

/* ---- junctions ----------------------------------------------------------- */

static void sym_eig(const double h[3], double e[2])
{
    double m = 0.5 * (h[0] + h[2]), d = hypot(0.5 * (h[0] - h[2]), h[1]);
    e[0] = m - d;
    e[1] = m + d;
}

static gd_status_t junctions(const lattice_t *L, const double *F, const gd_contour_opts_t *o,
                             gd_zero_set_t *z, gd_error_t *err)
{
    int nx = L->nx, ny = L->ny;
    size_t N = (size_t)nx * ny;
    gd_budget_t span = gd_budget_span(o->budget, 0.5, 0.75); /* of gd_zero_level */
    double *gx = malloc(N * sizeof *gx), *gy = malloc(N * sizeof *gy);
    if (!gx || !gy) {
        free(gx);
        free(gy);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory seeding junctions");
    }
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            int il = i > 0 ? i - 1 : i, ir = i < nx - 1 ? i + 1 : i;
            int jl = j > 0 ? j - 1 : j, jr = j < ny - 1 ? j + 1 : j;
            gx[(size_t)j * nx + i] = (F[(size_t)j * nx + ir] - F[(size_t)j * nx + il]) / ((ir - il) * L->hx);
            gy[(size_t)j * nx + i] = (F[(size_t)jr * nx + i] - F[(size_t)jl * nx + i]) / ((jr - jl) * L->hy);
        }
    gd_status_t st = GD_OK;
    size_t cap = 0;
    double xmax = node_x(L, nx - 1), ymax = node_y(L, ny - 1);
    for (int j = 0; j < ny - 1 && st == GD_OK; j++) {
        if ((st = gd_budget_check(o->budget, "locating junctions", err)) != GD_OK)
            break;
        gd_budget_progress(&span, (double)j / (ny - 1), "zero_level");
        for (int i = 0; i < nx - 1 && st == GD_OK; i++) {
            size_t k[4] = {(size_t)j * nx + i, (size_t)j * nx + i + 1, (size_t)(j + 1) * nx + i,
                           (size_t)(j + 1) * nx + i + 1};
            int px = 0, nxs = 0, py = 0, nys = 0;
            for (int c = 0; c < 4; c++) {
                px += gx[k[c]] >= 0;
                nxs += gx[k[c]] <= 0;
                py += gy[k[c]] >= 0;
                nys += gy[k[c]] <= 0;
            }
            if (!(px && nxs && py && nys))
                continue;
            double p[2] = {node_x(L, i) + 0.5 * L->hx, node_y(L, j) + 0.5 * L->hy};
            double v = 0, g[2] = {0, 0}, h[3] = {0, 0, 0};
            int converged = 0;
            for (int it = 0; it < 50; it++) {
                st = o->fn(o->data, p, 2, &v, g, h, err);
                if (st != GD_OK)
                    break;
                double det = h[0] * h[2] - h[1] * h[1];
                double scale = fabs(h[0]) + fabs(h[2]) + fabs(h[1]);
                if (!(fabs(det) > 1e-14 * scale * scale) || !isfinite(det))
                    break;
                double dx = -(h[2] * g[0] - h[1] * g[1]) / det;
                double dy = -(-h[1] * g[0] + h[0] * g[1]) / det;
                p[0] += dx;
                p[1] += dy;
                /* never evaluate outside the grid: a frame may not exist there */
                if (p[0] < L->x0 || p[0] > xmax || p[1] < L->y0 || p[1] > ymax)
                    break;
                if (hypot(dx / L->hx, dy / L->hy) < 1e-11) {
                    converged = 1;
                    break;
                }
            }
            if (st != GD_OK)
                break;
            if (!converged || p[0] < L->x0 || p[0] > xmax || p[1] < L->y0 || p[1] > ymax)
                continue;
            st = o->fn(o->data, p, 2, &v, g, h, err);
            if (st != GD_OK)
                break;
            double e[2];
            sym_eig(h, e);
            if (!(e[0] < 0 && e[1] > 0) || !(fabs(v) <= z->junction_tol))
                continue;
            int dup = 0;
            for (size_t q = 0; q < z->njunctions; q++)
                if (hypot((z->junctions[q].phi[0] - p[0]) / L->hx,
                          (z->junctions[q].phi[1] - p[1]) / L->hy) < 1e-6)
                    dup = 1;
            if (dup)
                continue;
            if (z->njunctions == cap) {
                size_t nc = cap ? 2 * cap : 4;
                gd_junction_t *t = realloc(z->junctions, nc * sizeof *t);
                if (!t) {
                    st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory listing junctions");
                    break;
                }
                z->junctions = t;
                cap = nc;
            }
            gd_junction_t *J = &z->junctions[z->njunctions++];
            J->phi[0] = p[0];
            J->phi[1] = p[1];
            J->value = v;
            J->eig[0] = e[0];
            J->eig[1] = e[1];
        }
    }
    free(gx);
    free(gy);
    return st;
}

/* ---- loop integrals ------------------------------------------------------ */

double gd_polygon_area(const double (*p)[2], size_t n)
{
    double a = 0;
    for (size_t k = 0; k < n; k++) {
        size_t l = (k + 1) % n;
        a += p[k][0] * p[l][1] - p[l][0] * p[k][1];
    }
    return 0.5 * a;
}

/* Clip polygon `in` (n vertices) to the half plane side*(coord - c) >= 0. */
static size_t clip_half(const double (*in)[2], size_t n, int axis, double c, double side,
                        double (*out)[2])
{
    size_t m = 0;
    for (size_t k = 0; k < n; k++) {
        const double *a = in[k], *b = in[(k + 1) % n];
        double da = side * (a[axis] - c), db = side * (b[axis] - c);
        if (da >= 0) {
            out[m][0] = a[0];
            out[m][1] = a[1];
            m++;
        }
        if ((da >= 0) != (db >= 0)) {
            double t = da / (da - db);
            out[m][0] = a[0] + t * (b[0] - a[0]);
            out[m][1] = a[1] + t * (b[1] - a[1]);
            out[m][axis] = c;
            m++;
        }
    }
    return m;
}

/* 7-point degree-5 triangle rule (Dunavant). */
static const double tri_w[3] = {0.225, 0.132394152788506, 0.125939180544827};
static const double tri_a[3] = {1.0 / 3, 0.059715871789770, 0.797426985353087};
static const double tri_b[3] = {1.0 / 3, 0.470142064105115, 0.101286507323456};

static gd_status_t tri_integral(const double *p0, const double *p1, const double *p2,
                                gd_field_fn fn, const void *data, double *out, gd_error_t *err)
{
    double area = 0.5 * ((p1[0] - p0[0]) * (p2[1] - p0[1]) - (p2[0] - p0[0]) * (p1[1] - p0[1]));
    *out = 0;
    if (area == 0)
        return GD_OK;
    double s = 0;
    for (int r = 0; r < 3; r++) {
        int reps = r == 0 ? 1 : 3;
        for (int k = 0; k < reps; k++) {
            double l[3] = {tri_b[r], tri_b[r], tri_b[r]};
            l[k] = tri_a[r];
            double q[2] = {l[0] * p0[0] + l[1] * p1[0] + l[2] * p2[0],
                           l[0] * p0[1] + l[1] * p1[1] + l[2] * p2[1]};
            double f;
            gd_status_t st = fn(data, q, 0, &f, NULL, NULL, err);
            if (st != GD_OK)
                return st;
            s += tri_w[r] * f;
        }
    }
    *out = area * s;
    return GD_OK;
}

static const double gl3_x[3] = {0.11270166537925831148, 0.5, 0.88729833462074168852};
static const double gl3_w[3] = {5.0 / 18, 8.0 / 18, 5.0 / 18};

/* Weights of int_0^1 of the cubic through nodes -1, 0, 1, 2. */
static const double cubic_cell_w[4] = {-1.0 / 24, 13.0 / 24, 13.0 / 24, -1.0 / 24};

gd_status_t gd_loop_integral(const double (*pts)[2], size_t n, const gd_axis_t axis[2], int subdiv,
                             const double *F, gd_field_fn fn, const void *data,
                             const gd_budget_t *budget, double *integral, gd_error_t *err)
{
    *integral = 0;
    if (n < 3)
        return GD_OK;
    if (subdiv < 1 || subdiv > 16)
        return gd_error_set(err, GD_EINVAL, "subdiv", "subdivision must be 1..16");
    int nx = (axis[0].count - 1) * subdiv, ny = (axis[1].count - 1) * subdiv; /* cells */
    double x0 = axis[0].from, y0 = axis[1].from;
    double hx = (axis[0].to - x0) / nx, hy = (axis[1].to - y0) / ny;
    double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
    for (size_t k = 0; k < n; k++) {
        xmin = fmin(xmin, pts[k][0]);
        xmax = fmax(xmax, pts[k][0]);
        ymin = fmin(ymin, pts[k][1]);
        ymax = fmax(ymax, pts[k][1]);
    }
    double sx = 1e-9 * (axis[0].to - x0), sy = 1e-9 * (axis[1].to - y0);
    if (!(xmin >= x0 - sx && xmax <= axis[0].to + sx && ymin >= y0 - sy && ymax <= axis[1].to + sy))
        return gd_error_set(err, GD_EINVAL, "points", "loop leaves the integration grid");
    /* cells the polygon's edges may cross */
    size_t ncell = (size_t)nx * ny;
    unsigned char *cut = calloc(ncell, 1);
    double *cross = malloc(n * sizeof *cross);
    int *dir = malloc(n * sizeof *dir);
    /* each clip adds at most one vertex per edge, so 4 clips stay below 16 n */
    size_t bufn = 16 * n + 64;
    double (*buf)[2] = malloc(2 * bufn * sizeof *buf);
    if (!cut || !cross || !dir || !buf) {
        free(cut);
        free(cross);
        free(dir);
        free(buf);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for a loop integral");
    }
    double (*bufb)[2] = buf + bufn;
    for (size_t k = 0; k < n; k++) {
        const double *a = pts[k], *b = pts[(k + 1) % n];
        int i0 = (int)floor((fmin(a[0], b[0]) - x0) / hx - 1e-9);
        int i1 = (int)floor((fmax(a[0], b[0]) - x0) / hx + 1e-9);
        int j0 = (int)floor((fmin(a[1], b[1]) - y0) / hy - 1e-9);
        int j1 = (int)floor((fmax(a[1], b[1]) - y0) / hy + 1e-9);
        i0 = i0 < 0 ? 0 : i0;
        j0 = j0 < 0 ? 0 : j0;
        i1 = i1 > nx - 1 ? nx - 1 : i1;
        j1 = j1 > ny - 1 ? ny - 1 : j1;
        for (int j = j0; j <= j1; j++)
            for (int i = i0; i <= i1; i++)
                cut[(size_t)j * nx + i] = 1;
    }
    gd_status_t st = GD_OK;
    double total = 0;
    for (int j = 0; j < ny && st == GD_OK; j++) {
        double yc = y0 + (j + 0.5) * hy;
        if (yc < ymin - hy || yc > ymax + hy)
            continue;
        if ((st = gd_budget_check(budget, "integrating a loop", err)) != GD_OK)
            break;
        /* winding number along the row of cell centres: signed crossings of
         * the line y = yc, counted to the right of each centre */
        size_t nc = 0;
        for (size_t k = 0; k < n; k++) {
            const double *a = pts[k], *b = pts[(k + 1) % n];
            int up = a[1] <= yc && b[1] > yc, down = b[1] <= yc && a[1] > yc;
            if (!up && !down)
                continue;
            cross[nc] = a[0] + (yc - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            dir[nc++] = up ? 1 : -1;
        }
        for (int i = 0; i < nx && st == GD_OK; i++) {
            double xc = x0 + (i + 0.5) * hx;
            double cx0 = x0 + i * hx, cy0 = y0 + j * hy;
            if (cut[(size_t)j * nx + i]) {
                size_t m = n;
                m = clip_half(pts, m, 0, cx0, 1, buf);
                m = clip_half((const double (*)[2])buf, m, 0, cx0 + hx, -1, bufb);
                m = clip_half((const double (*)[2])bufb, m, 1, cy0, 1, buf);
                m = clip_half((const double (*)[2])buf, m, 1, cy0 + hy, -1, bufb);
                for (size_t q = 1; q + 1 < m && st == GD_OK; q++) {
                    double v;
                    st = tri_integral(bufb[0], bufb[q], bufb[q + 1], fn, data, &v, err);
                    total += v;
                }
                continue;
            }
            if (xc < xmin || xc > xmax)
                continue;
            int w = 0;
            for (size_t k = 0; k < nc; k++)
                if (cross[k] > xc)
                    w += dir[k];
            if (w == 0)
                continue;
            double s = 0;
            if (F && subdiv == 1 && i >= 1 && i + 2 < axis[0].count && j >= 1 &&
                j + 2 < axis[1].count) {
                for (int b = 0; b < 4; b++)
                    for (int a = 0; a < 4; a++)
                        s += cubic_cell_w[a] * cubic_cell_w[b] *
                             F[(size_t)(j - 1 + b) * axis[0].count + (size_t)(i - 1 + a)];
                total += w * s * hx * hy;
                continue;
            }
            for (int b = 0; b < 3 && st == GD_OK; b++)
                for (int a = 0; a < 3; a++) {
                    double q[2] = {cx0 + gl3_x[a] * hx, cy0 + gl3_x[b] * hy}, f;
                    st = fn(data, q, 0, &f, NULL, NULL, err);
                    if (st != GD_OK)
                        break;
                    s += gl3_w[a] * gl3_w[b] * f;
                }
            total += w * s * hx * hy;
        }
    }
    free(cut);
    free(cross);
    free(dir);
    free(buf);
    if (st == GD_OK) {
        if (!isfinite(total))
            return gd_error_set(err, GD_ESINGULAR, NULL, "loop integral is not finite");
        *integral = total;
    }
    return st;
}

/* ---- the whole zero set --------------------------------------------------- */

void gd_zero_set_free(gd_zero_set_t *z)
{
    if (!z)
        return;
    for (size_t c = 0; c < z->ncurves; c++)
        free(z->curves[c].points);
    free(z->curves);
    free(z->junctions);
    memset(z, 0, sizeof *z);
}

gd_status_t gd_zero_level(const double *F, const gd_axis_t axis[2], const gd_contour_opts_t *o,
                          gd_zero_set_t *z, gd_error_t *err)
{
    memset(z, 0, sizeof *z);
    if (axis[0].count < 2 || axis[1].count < 2)
        return gd_error_set(err, GD_EINVAL, "grid", "a contour needs at least 2 x 2 nodes");
    lattice_t L;
    lattice_init(&L, axis);
    size_t N = (size_t)L.nx * L.ny;
    double fmax_abs = 0;
    for (size_t k = 0; k < N; k++) {
        if (!isfinite(F[k]))
            return gd_error_set(err, GD_EINVAL, "grid", "grid value %zu is not finite", k);
        fmax_abs = fmax(fmax_abs, fabs(F[k]));
    }
    z->junction_tol = o->junction_tol >= 0 ? o->junction_tol : GD_JUNCTION_TOL_REL * fmax_abs;
    segment_t *segs = NULL;
    size_t nseg = 0;
    gd_status_t st = marching(&L, F, &segs, &nseg, err);
    if (st == GD_OK)
        st = stitch(&L, F, segs, nseg, o->fn, o->data, o->budget, z, err);
    gd_budget_progress(o->budget, 0.5, "zero_level");
    free(segs);
    if (st == GD_OK && o->fn)
        st = junctions(&L, F, o, z, err);
    /* closed curves run counter-clockwise, the positive gait direction, so
     * a client can use one as a gait whose cBVI is its integral */
    for (size_t c = 0; st == GD_OK && c < z->ncurves; c++) {
        gd_curve_t *cv = &z->curves[c];
        if (!cv->closed || gd_polygon_area((const double (*)[2])cv->points, cv->npoints) >= 0)
            continue;
        for (size_t a = 0, b = cv->npoints - 1; a < b; a++, b--) {
            double t0 = cv->points[a][0], t1 = cv->points[a][1];
            cv->points[a][0] = cv->points[b][0];
            cv->points[a][1] = cv->points[b][1];
            cv->points[b][0] = t0;
            cv->points[b][1] = t1;
        }
    }
    for (size_t c = 0; st == GD_OK && o->fn && c < z->ncurves; c++) {
        gd_curve_t *cv = &z->curves[c];
        if (!cv->closed || cv->npoints < 3)
            continue;
        double v;
        gd_budget_progress(o->budget, 0.75 + 0.25 * (double)c / (double)z->ncurves, "zero_level");
        st = gd_loop_integral((const double (*)[2])cv->points, cv->npoints, axis, 1, F, o->fn,
                              o->data, o->budget, &v, err);
        if (st == GD_OK) {
            cv->has_integral = 1;
            cv->integral = v;
        }
    }
    if (st != GD_OK)
        gd_zero_set_free(z);
    else
        gd_budget_progress(o->budget, 1.0, "zero_level");
    return st;
}
