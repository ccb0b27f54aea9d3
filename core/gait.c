/* gait: closed shape-space curves phi(s) and their s-derivatives.
 *
 * The loops over which the paper's eq. (line_int) is integrated: circles
 * and squares (the paper's Fig. 2 families), ellipses, Fourier loops and
 * polylines (what PMP emits).  Piecewise curves keep their segment
 * structure so that integrators restart at every corner and knot. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait.h"

#define TWO_PI (2 * M_PI)
#define MAX_ABS_PHASE 1000.0
/* Shortest polyline side, as a fraction of the loop's length: PMP's loops
 * keep vertices >= 1e-9 apart, and below ~1e-15 the chord-length knots
 * coincide in double precision. */
#define GD_GAIT_MIN_SIDE_FRACTION 1e-13

static int finite_within(double v, double lim)
{
    return isfinite(v) && fabs(v) <= lim;
}

static gd_status_t check_center(const gd_gait_t *g, gd_error_t *err)
{
    for (int i = 0; i < 2; i++)
        if (!finite_within(g->center[i], GD_GAIT_MAX_ABS_PHI)) {
            char f[32];
            snprintf(f, sizeof f, "center/%d", i);
            return gd_error_set(err, GD_EINVAL, f, "must be finite with |value| <= %g",
                                GD_GAIT_MAX_ABS_PHI);
        }
    return GD_OK;
}

static gd_status_t check_positive(double v, const char *field, gd_error_t *err)
{
    if (!isfinite(v) || !(v > 0) || v > GD_GAIT_MAX_ABS_PHI)
        return gd_error_set(err, GD_EINVAL, field, "must be a finite number in (0, %g]",
                            GD_GAIT_MAX_ABS_PHI);
    return GD_OK;
}

static gd_status_t check_angle(double v, const char *field, gd_error_t *err)
{
    if (!finite_within(v, MAX_ABS_PHASE))
        return gd_error_set(err, GD_EINVAL, field, "must be finite with |value| <= %g",
                            MAX_ABS_PHASE);
    return GD_OK;
}

/* Periodic cubic spline through y[0..n-1] at knots t[0..n] (t[n] closes the
 * loop): solves the cyclic tridiagonal system for the knot second
 * derivatives M (Sherman-Morrison on the Thomas algorithm). */
static int periodic_second_derivatives(size_t n, const double *t, const double *y, double *M,
                                       double *work)
{
    double *a = work, *b = work + n, *c = work + 2 * n, *r = work + 3 * n;
    double *z = work + 4 * n, *u = work + 5 * n, *gam = work + 6 * n;
    for (size_t i = 0; i < n; i++) {
        size_t im = (i + n - 1) % n, ip = (i + 1) % n;
        double hm = t[i == 0 ? n : i] - t[i == 0 ? n - 1 : i - 1];
        double hp = t[i + 1] - t[i];
        a[i] = hm;
        b[i] = 2 * (hm + hp);
        c[i] = hp;
        r[i] = 6 * ((y[ip] - y[i]) / hp - (y[i] - y[im]) / hm);
    }
    /* corners: row 0 has a[0] at column n-1, row n-1 has c[n-1] at column 0 */
    double alpha = c[n - 1], beta = a[0];
    double gamma = -b[0];
    double bb0 = b[0] - gamma, bbn = b[n - 1] - alpha * beta / gamma;
    /* solve T x = r and T z = u with the modified diagonal */
    for (int pass = 0; pass < 2; pass++) {
        double *rhs = pass == 0 ? r : u, *x = pass == 0 ? M : z;
        if (pass == 1) {
            memset(u, 0, n * sizeof *u);
            u[0] = gamma;
            u[n - 1] = alpha;
        }
        double bet = bb0;
        if (bet == 0)
            return -1;
        x[0] = rhs[0] / bet;
        for (size_t j = 1; j < n; j++) {
            double bj = j == n - 1 ? bbn : b[j];
            gam[j] = c[j - 1] / bet;
            bet = bj - a[j] * gam[j];
            if (bet == 0)
                return -1;
            x[j] = (rhs[j] - a[j] * x[j - 1]) / bet;
        }
        for (size_t j = n - 1; j-- > 0;)
            x[j] -= gam[j + 1] * x[j + 1];
    }
    double fact = (M[0] + beta * M[n - 1] / gamma) / (1 + z[0] + beta * z[n - 1] / gamma);
    for (size_t i = 0; i < n; i++)
        M[i] -= fact * z[i];
    return 0;
}

static gd_status_t prepare_polyline(gd_gait_t *g, gd_error_t *err)
{
    size_t n = g->npoints;
    char f[48];
    if (!g->points || n < 3)
        return gd_error_set(err, GD_EINVAL, "points", "needs at least 3 points");
    if (n > GD_GAIT_MAX_POINTS + 1)
        return gd_error_set(err, GD_EINVAL, "points", "at most %d points", GD_GAIT_MAX_POINTS);
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 2; k++)
            if (!finite_within(g->points[i][k], GD_GAIT_MAX_ABS_PHI)) {
                snprintf(f, sizeof f, "points/%zu/%d", i, k);
                return gd_error_set(err, GD_EINVAL, f, "must be finite with |value| <= %g",
                                    GD_GAIT_MAX_ABS_PHI);
            }
    if (g->points[n - 1][0] == g->points[0][0] && g->points[n - 1][1] == g->points[0][1])
        n--;                                        /* explicit closure */
    if (n < 3)
        return gd_error_set(err, GD_EINVAL, "points", "needs at least 3 distinct points");
    if (n > GD_GAIT_MAX_POINTS)
        return gd_error_set(err, GD_EINVAL, "points", "at most %d points", GD_GAIT_MAX_POINTS);
    for (size_t i = 1; i < n; i++)
        if (g->points[i][0] == g->points[i - 1][0] && g->points[i][1] == g->points[i - 1][1]) {
            snprintf(f, sizeof f, "points/%zu", i);
            return gd_error_set(err, GD_EINVAL, f, "repeats the previous point");
        }
    if (g->interpolation != GD_INTERP_LINEAR && g->interpolation != GD_INTERP_SPLINE)
        return gd_error_set(err, GD_EINVAL, "interpolation", "must be linear or spline");
    g->npoints = n;
    g->nseg = n;
    g->knots = malloc((n + 1) * sizeof *g->knots);
    g->spline = malloc(n * sizeof *g->spline);
    double *work = malloc(10 * n * sizeof *work);
    if (!g->knots || !g->spline || !work) {
        free(work);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for %zu points", n);
    }
    /* chord-length parametrisation: equal speed along every side */
    g->knots[0] = 0;
    for (size_t i = 0; i < n; i++) {
        const double *p = g->points[i], *q = g->points[(i + 1) % n];
        g->knots[i + 1] = g->knots[i] + hypot(q[0] - p[0], q[1] - p[1]);
    }
    double total = g->knots[n];
    /* A side far shorter than the loop has a parameter interval that rounds
     * to (almost) nothing: the spline through it blows up and the
     * integrators cannot step across it, so it is an input error, named. */
    for (size_t i = 0; i < n; i++)
        if (!(g->knots[i + 1] - g->knots[i] >= GD_GAIT_MIN_SIDE_FRACTION * total)) {
            free(work);
            snprintf(f, sizeof f, "points/%zu", (i + 1) % n);
            return gd_error_set(err, GD_EINVAL, f,
                                "is closer than %g of the loop's length to the previous point; "
                                "merge the two points", GD_GAIT_MIN_SIDE_FRACTION);
        }
    for (size_t i = 1; i < n; i++)
        g->knots[i] /= total;
    g->knots[n] = 1;
    double *y = work + 7 * n, *M = work + 8 * n;
    for (int k = 0; k < 2; k++) {
        for (size_t i = 0; i < n; i++)
            y[i] = g->points[i][k];
        if (g->interpolation == GD_INTERP_SPLINE) {
            if (periodic_second_derivatives(n, g->knots, y, M, work) != 0) {
                free(work);
                return gd_error_set(err, GD_ESINGULAR, "points", "spline system is singular");
            }
        } else {
            memset(M, 0, n * sizeof *M);
        }
        for (size_t i = 0; i < n; i++) {
            size_t ip = (i + 1) % n;
            double h = g->knots[i + 1] - g->knots[i];
            double slope = (y[ip] - y[i]) / h - h * (2 * M[i] + M[ip]) / 6;
            g->spline[i][k][0] = y[i];
            g->spline[i][k][1] = slope * h;
            g->spline[i][k][2] = M[i] * h * h / 2;
            g->spline[i][k][3] = (M[ip] - M[i]) * h * h / 6;
        }
    }
    free(work);
    return GD_OK;
}

static gd_status_t check_fourier(const gd_gait_t *g, gd_error_t *err)
{
    int nonzero = 0;
    char f[48];
    for (int c = 0; c < 2; c++) {
        const gd_fourier_series_t *fs = &g->fourier[c];
        const char *name = c == 0 ? "phi1" : "phi2";
        if (fs->n < 0 || fs->n > GD_GAIT_MAX_HARMONICS) {
            snprintf(f, sizeof f, "%s/cos", name);
            return gd_error_set(err, GD_EINVAL, f, "at most %d harmonics", GD_GAIT_MAX_HARMONICS);
        }
        if (!finite_within(fs->a0, GD_GAIT_MAX_ABS_PHI)) {
            snprintf(f, sizeof f, "%s/a0", name);
            return gd_error_set(err, GD_EINVAL, f, "must be finite with |value| <= %g",
                                GD_GAIT_MAX_ABS_PHI);
        }
        for (int k = 0; k < fs->n; k++) {
            if (!finite_within(fs->cos_k[k], GD_GAIT_MAX_ABS_PHI)) {
                snprintf(f, sizeof f, "%s/cos/%d", name, k);
                return gd_error_set(err, GD_EINVAL, f, "must be finite with |value| <= %g",
                                    GD_GAIT_MAX_ABS_PHI);
            }
            if (!finite_within(fs->sin_k[k], GD_GAIT_MAX_ABS_PHI)) {
                snprintf(f, sizeof f, "%s/sin/%d", name, k);
                return gd_error_set(err, GD_EINVAL, f, "must be finite with |value| <= %g",
                                    GD_GAIT_MAX_ABS_PHI);
            }
            nonzero |= fs->cos_k[k] != 0 || fs->sin_k[k] != 0;
        }
    }
    if (!nonzero)
        return gd_error_set(err, GD_EINVAL, "phi1", "the loop has no nonzero harmonic (zero amplitude)");
    return GD_OK;
}

gd_status_t gd_gait_prepare(gd_gait_t *g, gd_error_t *err)
{
    gd_status_t st = GD_OK;
    free(g->knots);
    free(g->spline);
    g->knots = NULL;
    g->spline = NULL;
    g->prepared = 0;
    g->nseg = 1;
    if (g->kind == GD_GAIT_CIRCLE || g->kind == GD_GAIT_ELLIPSE || g->kind == GD_GAIT_SQUARE) {
        if (g->direction != GD_DIR_CCW && g->direction != GD_DIR_CW)
            return gd_error_set(err, GD_EINVAL, "direction", "must be ccw or cw");
        if ((st = check_center(g, err)) != GD_OK)
            return st;
    }
    switch (g->kind) {
    case GD_GAIT_CIRCLE:
        if ((st = check_positive(g->amplitude, "amplitude", err)) != GD_OK ||
            (st = check_angle(g->phase, "phase", err)) != GD_OK)
            return st;
        break;
    case GD_GAIT_ELLIPSE:
        if ((st = check_positive(g->radii[0], "radii/0", err)) != GD_OK ||
            (st = check_positive(g->radii[1], "radii/1", err)) != GD_OK ||
            (st = check_angle(g->rotation, "rotation", err)) != GD_OK ||
            (st = check_angle(g->phase, "phase", err)) != GD_OK)
            return st;
        break;
    case GD_GAIT_SQUARE:
        if ((st = check_positive(g->half_width, "half_width", err)) != GD_OK)
            return st;
        g->nseg = 4;
        break;
    case GD_GAIT_FOURIER:
        if ((st = check_fourier(g, err)) != GD_OK)
            return st;
        break;
    case GD_GAIT_POLYLINE:
        if ((st = prepare_polyline(g, err)) != GD_OK) {
            free(g->knots);
            free(g->spline);
            g->knots = NULL;
            g->spline = NULL;
            return st;
        }
        break;
    default:
        return gd_error_set(err, GD_EINVAL, "type", "unknown gait type");
    }
    g->prepared = 1;
    return GD_OK;
}

void gd_gait_free(gd_gait_t *g)
{
    if (!g)
        return;
    free(g->points);
    free(g->knots);
    free(g->spline);
    g->points = NULL;
    g->knots = NULL;
    g->spline = NULL;
    g->npoints = 0;
    g->prepared = 0;
}

gd_status_t gd_gait_copy(gd_gait_t *dst, const gd_gait_t *src, gd_error_t *err)
{
    *dst = *src;
    dst->points = NULL;
    dst->knots = NULL;
    dst->spline = NULL;
    if (src->points) {
        dst->points = malloc(src->npoints * sizeof *dst->points);
        if (!dst->points)
            return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
        memcpy(dst->points, src->points, src->npoints * sizeof *dst->points);
    }
    if (src->knots) {
        dst->knots = malloc((src->nseg + 1) * sizeof *dst->knots);
        dst->spline = malloc(src->nseg * sizeof *dst->spline);
        if (!dst->knots || !dst->spline) {
            gd_gait_free(dst);
            return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
        }
        memcpy(dst->knots, src->knots, (src->nseg + 1) * sizeof *dst->knots);
        memcpy(dst->spline, src->spline, src->nseg * sizeof *dst->spline);
    }
    return GD_OK;
}

static void base_init(gd_gait_t *g, gd_gait_kind_t kind)
{
    memset(g, 0, sizeof *g);
    g->kind = kind;
}

gd_status_t gd_gait_circle(gd_gait_t *g, double amplitude, const double center[2], double phase,
                           gd_direction_t dir, gd_error_t *err)
{
    base_init(g, GD_GAIT_CIRCLE);
    g->amplitude = amplitude;
    g->center[0] = center ? center[0] : 0;
    g->center[1] = center ? center[1] : 0;
    g->phase = phase;
    g->direction = dir;
    return gd_gait_prepare(g, err);
}

gd_status_t gd_gait_ellipse(gd_gait_t *g, const double radii[2], double rotation,
                            const double center[2], double phase, gd_direction_t dir,
                            gd_error_t *err)
{
    base_init(g, GD_GAIT_ELLIPSE);
    g->radii[0] = radii[0];
    g->radii[1] = radii[1];
    g->rotation = rotation;
    g->center[0] = center ? center[0] : 0;
    g->center[1] = center ? center[1] : 0;
    g->phase = phase;
    g->direction = dir;
    return gd_gait_prepare(g, err);
}

gd_status_t gd_gait_square(gd_gait_t *g, double half_width, const double center[2],
                           gd_direction_t dir, gd_error_t *err)
{
    base_init(g, GD_GAIT_SQUARE);
    g->half_width = half_width;
    g->center[0] = center ? center[0] : 0;
    g->center[1] = center ? center[1] : 0;
    g->direction = dir;
    return gd_gait_prepare(g, err);
}

gd_status_t gd_gait_polyline(gd_gait_t *g, const double (*points)[2], size_t n, gd_interp_t interp,
                             gd_error_t *err)
{
    base_init(g, GD_GAIT_POLYLINE);
    g->interpolation = interp;
    if (n > GD_GAIT_MAX_POINTS + 1)
        return gd_error_set(err, GD_EINVAL, "points", "at most %d points", GD_GAIT_MAX_POINTS);
    if (n > 0) {
        g->points = malloc(n * sizeof *g->points);
        if (!g->points)
            return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
        memcpy(g->points, points, n * sizeof *g->points);
    }
    g->npoints = n;
    gd_status_t st = gd_gait_prepare(g, err);
    if (st != GD_OK)
        gd_gait_free(g);
    return st;
}

gd_status_t gd_gait_fourier(gd_gait_t *g, const gd_fourier_series_t *phi1,
                            const gd_fourier_series_t *phi2, gd_error_t *err)
{
    base_init(g, GD_GAIT_FOURIER);
    g->fourier[0] = *phi1;
    g->fourier[1] = *phi2;
    return gd_gait_prepare(g, err);
}

void gd_gait_segment_range(const gd_gait_t *g, size_t seg, double *s0, double *s1)
{
    if (g->kind == GD_GAIT_SQUARE) {
        *s0 = 0.25 * (double)seg;
        *s1 = seg == 3 ? 1.0 : 0.25 * (double)(seg + 1);
    } else if (g->knots) {
        *s0 = g->knots[seg];
        *s1 = g->knots[seg + 1];
    } else {
        *s0 = 0;
        *s1 = 1;
    }
}

static size_t find_segment(const gd_gait_t *g, double s)
{
    if (g->kind == GD_GAIT_SQUARE) {
        long k = (long)floor(4 * s);
        return (size_t)(k < 0 ? 0 : k > 3 ? 3 : k);
    }
    if (!g->knots)
        return 0;
    size_t lo = 0, hi = g->nseg;           /* knots[lo] <= s < knots[hi] */
    if (s <= 0)
        return 0;
    if (s >= 1)
        return g->nseg - 1;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (g->knots[mid] <= s) lo = mid; else hi = mid;
    }
    return lo;
}

static void eval_trig(double center0, double center1, const double m[2][2], double t,
                      double sigma, int order, double d[3][2])
{
    /* phi = c + M (cos t, sin t), t = phase + sigma 2 pi s */
    double ct = cos(t), st = sin(t), w = sigma * TWO_PI;
    d[0][0] = center0 + m[0][0] * ct + m[0][1] * st;
    d[0][1] = center1 + m[1][0] * ct + m[1][1] * st;
    if (order >= 1) {
        d[1][0] = w * (-m[0][0] * st + m[0][1] * ct);
        d[1][1] = w * (-m[1][0] * st + m[1][1] * ct);
    }
    if (order >= 2) {
        d[2][0] = -w * w * (m[0][0] * ct + m[0][1] * st);
        d[2][1] = -w * w * (m[1][0] * ct + m[1][1] * st);
    }
}

void gd_gait_eval(const gd_gait_t *g, size_t seg, double s, int order, double d[3][2])
{
    memset(d, 0, 3 * sizeof d[0]);
    double sigma = g->direction == GD_DIR_CW ? -1.0 : 1.0;
    switch (g->kind) {
    case GD_GAIT_CIRCLE: {
        double m[2][2] = {{g->amplitude, 0}, {0, g->amplitude}};
        eval_trig(g->center[0], g->center[1], m, g->phase + sigma * TWO_PI * s, sigma, order, d);
        return;
    }
    case GD_GAIT_ELLIPSE: {
        double cr = cos(g->rotation), sr = sin(g->rotation);
        double m[2][2] = {{cr * g->radii[0], -sr * g->radii[1]},
                          {sr * g->radii[0], cr * g->radii[1]}};
        eval_trig(g->center[0], g->center[1], m, g->phase + sigma * TWO_PI * s, sigma, order, d);
        return;
    }
    case GD_GAIT_FOURIER: {
        /* One sincos per evaluation, then the angle-addition recurrence
         * (cos, sin)((k+1) x) = rotation of (cos, sin)(k x) by x: a libm
         * call per harmonic was a quarter of a default PMP answer.  Each
         * step rounds a rotation, so the error grows like k ulp (< 1e-14
         * relative at GD_GAIT_MAX_HARMONICS, tests/test_gait.c), no worse
         * than rounding the argument 2 pi k s of a direct cos. */
        double x = TWO_PI * s, c1 = cos(x), s1 = sin(x), ck = c1, sk = s1;
        int n = g->fourier[0].n > g->fourier[1].n ? g->fourier[0].n : g->fourier[1].n;
        d[0][0] = g->fourier[0].a0;
        d[0][1] = g->fourier[1].a0;
        for (int k = 1; k <= n; k++) {
            double w = TWO_PI * k;
            for (int c = 0; c < 2; c++) {
                const gd_fourier_series_t *fs = &g->fourier[c];
                if (k > fs->n)
                    continue;
                double a = fs->cos_k[k - 1], b = fs->sin_k[k - 1];
                d[0][c] += a * ck + b * sk;
                if (order >= 1)
                    d[1][c] += w * (-a * sk + b * ck);
                if (order >= 2)
                    d[2][c] += -w * w * (a * ck + b * sk);
            }
            double cn = ck * c1 - sk * s1;
            sk = sk * c1 + ck * s1;
            ck = cn;
        }
        return;
    }
    case GD_GAIT_SQUARE: {
        /* ccw corners (+,+), (-,+), (-,-), (+,-); cw visits them backwards */
        static const double ccw[4][2] = {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}};
        static const double cw[4][2] = {{1, 1}, {1, -1}, {-1, -1}, {-1, 1}};
        const double (*c)[2] = g->direction == GD_DIR_CW ? cw : ccw;
        size_t k = seg < 4 ? seg : find_segment(g, s);
        double u = 4 * s - (double)k, a = g->half_width;
        for (int i = 0; i < 2; i++) {
            double p = c[k][i], q = c[(k + 1) % 4][i];
            d[0][i] = g->center[i] + a * (p + (q - p) * u);
            if (order >= 1)
                d[1][i] = 4 * a * (q - p);
        }
        return;
    }
    case GD_GAIT_POLYLINE: {
        size_t k = seg < g->nseg ? seg : find_segment(g, s);
        double h = g->knots[k + 1] - g->knots[k], u = (s - g->knots[k]) / h;
        for (int i = 0; i < 2; i++) {
            const double *c = g->spline[k][i];
            d[0][i] = c[0] + u * (c[1] + u * (c[2] + u * c[3]));
            if (order >= 1)
                d[1][i] = (c[1] + u * (2 * c[2] + 3 * u * c[3])) / h;
            if (order >= 2)
                d[2][i] = (2 * c[2] + 6 * u * c[3]) / (h * h);
        }
        return;
    }
    }
}

void gd_gait_start(const gd_gait_t *g, double phi0[2])
{
    double d[3][2];
    gd_gait_eval(g, 0, 0.0, 0, d);
    phi0[0] = d[0][0];
    phi0[1] = d[0][1];
}

void gd_gait_reference_point(const gd_gait_t *g, double ref[2])
{
    switch (g->kind) {
    case GD_GAIT_FOURIER:
        ref[0] = g->fourier[0].a0;
        ref[1] = g->fourier[1].a0;
        return;
    case GD_GAIT_POLYLINE:
        ref[0] = ref[1] = 0;
        for (size_t i = 0; i < g->npoints; i++) {
            ref[0] += g->points[i][0];
            ref[1] += g->points[i][1];
        }
        ref[0] /= (double)g->npoints;
        ref[1] /= (double)g->npoints;
        return;
    default:
        ref[0] = g->center[0];
        ref[1] = g->center[1];
        return;
    }
}
