/* cbvi_fourier: the cBVI area integral of the paper's eq. (surfint),
 * I = iint w(phi) DA(phi) dphi1 dphi2 (w the winding number of the gait),
 * from the Fourier series of DA on the torus of joint angles, so that its
 * cost does not grow with the loop.
 *
 * Why a series.  The connection is a function of cos and sin of the joint
 * angles, so DA (middle frame) is 2 pi periodic in phi1 and phi2 and
 * analytic: DA = sum_k c_k e^{i k.phi}, k in Z^2, with |c_k| decaying
 * geometrically (Purcell's swimmer, links 1 1 1, drag ratio 2: below 1e-17
 * of max |DA| beyond |k| = 24; the perfect fluid, aspect ratio 0.2: beyond
 * |k| = 26).  In the com_mean frame DA' = Ad(beta^-1) DA with beta =
 * (p(phi), beta_th), p periodic but beta_th = s.phi linear (the
 * length-weighted mean link angle, s = (-w_rear, w_front)): H_th is DA_th
 * (frame independent) and
 *     H'_x + i H'_y = e^{-i s.phi} G(phi),
 *     G = (DA_x - DA_th p_y) + i (DA_y + DA_th p_x)      (periodic),
 * a series in e^{i (k - s).phi}: the same sum with frequencies shifted off
 * the integer lattice.  (The x, y height functions of com_mean are not
 * periodic at all: their coefficients decay like 1/|k|; G's decay like the
 * middle frame's.)
 *
 * The area integral of one exponential.  For any real kappa != 0,
 *     e^{i kappa.phi} = d/dphi1 Q - d/dphi2 P,
 *     Q = kappa1 e/(i |kappa|^2),  P = -kappa2 e/(i |kappa|^2),
 * so by Green's theorem (winding numbers included)
 *     S(kappa) = iint w e^{i kappa.phi} = (1/(i |kappa|^2)) oint e^{i kappa.phi}
 *                (kappa1 dphi2 - kappa2 dphi1),
 * and S(0) = oint phi1 dphi2, the signed area.  Then
 *     I_x + i I_y = sum_k g_k S(k - s),   I_th = Re sum_k t_k S(k)
 * (g_k, t_k the coefficients of G and H_th).  Closed forms (the Fourier
 * transforms of the shapes), for centre c and sigma = +1 ccw, -1 cw:
 *   circle radius a:  S = sigma e^{i kappa.c} 2 pi a^2 J1(a |kappa|)/(a |kappa|)
 *   ellipse, phi = c + R(rot) diag(r1, r2) (cos t, sin t):  the image of the
 *     unit disc under L = R diag(r1, r2):  S = sigma e^{i kappa.c} 2 pi r1 r2
 *     J1(rho)/rho, rho = |L^T kappa|
 *   square half-width h:  S = sigma e^{i kappa.c} (2 sin(kappa1 h)/kappa1)
 *     (2 sin(kappa2 h)/kappa2)
 *   linear polyline, segments a -> b, d = b - a, m = (a + b)/2:
 *     S = (1/(i |kappa|^2)) sum_seg (kappa1 d2 - kappa2 d1) e^{i kappa.m}
 *     sin(kappa.d/2)/(kappa.d/2)
 * and for the other gaits (Fourier series, splines) the boundary integral
 * of sum_k c_k (Q, P) is adaptive Gauss-Kronrod along the curve, its pieces
 * short enough that the fastest kept exponential turns at most 4 rad over
 * one.  So the cost is N^2 curvature samples plus N^2 closed forms (or
 * points x modes for the boundary sums), whatever the amplitude.
 *
 * Coefficients and accuracy.  c_k come from DA sampled on the N x N grid
 * phi = 2 pi (i, j)/N and a 2-D FFT (the trapezoid rule, exact for
 * |k| < N/2 but for the aliases c_{k + N m}).  N = 32, 64, 128 in turn, the
 * finer grid reusing the coarser one's samples, until the outer band
 * 3N/8 <= |k|_inf < N/2 contributes below half the tolerance, bounded with
 * |S(kappa)| <= min(L^2/(4 pi), L/|kappa|) (L the gait's length: the
 * integrand of S has modulus <= L/|kappa|, and iint |w| <= iint w^2 <=
 * L^2/(4 pi), Banchoff and Pohl): with geometric decay everything beyond
 * the band (the truncation and the aliases) is smaller still.  The
 * tolerance is max(atol, rtol max_r |I_r|) like the direct quadrature's;
 * the smallest modes, whose bounds add up to at most tol/8, are left
 * out of the boundary sums.  A model whose DA is not resolved by 128 x 128 modes
 * (nearly colliding links) is GD_ENOCONV for the caller to handle.
 * Agreement with the direct Green quadrature of core/displacement.c is
 * measured in tests/test_displacement_cbvi.c. */
#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "curvature.h"
#include "internal/cbvi_fourier.h"
#include "internal/fft.h"
#include "internal/quadrature.h"

typedef gd_cplx cplx;

#define NMIN 32
#define NMAX GD_CBVI_FOURIER_MAX_N
#define TWO_PI (2 * M_PI)

int gd_cbvi_fourier_applies(const gd_frame_t *frame)
{
    return !frame || frame->kind == GD_FRAME_MIDDLE || frame->kind == GD_FRAME_COM_MEAN;
}

/* 2-D transform of the n x n samples f[j * n + i] into coefficients
 * c[(k2 + n/2) * n + (k1 + n/2)], k in [-n/2, n/2)^2, divided by n^2. */
static gd_status_t dft2(const cplx *f, int n, cplx *c, gd_error_t *err)
{
    cplx *tw = malloc((size_t)(n / 2) * sizeof *tw), *row = malloc((size_t)n * sizeof *row);
    cplx *w = malloc((size_t)n * (size_t)n * sizeof *w);
    if (!tw || !row || !w) {
        free(tw);
        free(row);
        free(w);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the cBVI Fourier grid");
    }
    gd_fft_twiddles(tw, n);
    memcpy(w, f, (size_t)n * (size_t)n * sizeof *w);
    for (int j = 0; j < n; j++)
        gd_fft(w + (size_t)j * (size_t)n, n, tw, 1);
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            row[j] = w[(size_t)j * (size_t)n + (size_t)i];
        gd_fft(row, n, tw, 1);
        for (int j = 0; j < n; j++)
            w[(size_t)j * (size_t)n + (size_t)i] = row[j];
    }
    double scale = 1.0 / ((double)n * (double)n);
    for (int m2 = 0; m2 < n; m2++)
        for (int m1 = 0; m1 < n; m1++) {
            int k1 = m1 < n / 2 ? m1 : m1 - n, k2 = m2 < n / 2 ? m2 : m2 - n;
            c[(size_t)(k2 + n / 2) * (size_t)n + (size_t)(k1 + n / 2)] =
                scale * w[(size_t)m2 * (size_t)n + (size_t)m1];
        }
    /* the Nyquist row and column are the aliases of +-n/2 together: left
     * out (they are in the band the error estimate looks at) */
    for (int k = 0; k < n; k++) {
        c[k] = 0;
        c[(size_t)k * (size_t)n] = 0;
    }
    free(tw);
    free(row);
    free(w);
    return GD_OK;
}

/* ------------------------------------------------------------- samples */

typedef struct {
    const gd_model_t *model;
    const gd_frame_t *frame;
    double shift[2];           /* s: beta_th = b0 + s.phi */
    cplx *g, *t;               /* NMAX x NMAX samples at phi = 2 pi (i, j) / NMAX */
} sampler_t;

static gd_status_t sample_at(const sampler_t *sm, const double phi[2], cplx *g, double *t,
                             gd_error_t *err)
{
    gd_curv_t cv;
    gd_status_t st = gd_curvature_eval(sm->model, sm->frame, phi, 0, &cv, err);
    if (st != GD_OK)
        return st;
    double ph = sm->shift[0] * phi[0] + sm->shift[1] * phi[1];
    *g = (cos(ph) + I * sin(ph)) * (cv.H[0] + I * cv.H[1]);
    *t = cv.H[2];
    return GD_OK;
}

/* The frame's rotation rate s, and a check that G really is periodic (a
 * frame of another form must not be summed as if it were). */
static gd_status_t sampler_init(sampler_t *sm, gd_error_t *err)
{
    memset(sm->shift, 0, sizeof sm->shift);
    if (sm->frame && sm->frame->kind == GD_FRAME_COM_MEAN) {
        gd_beta_t b;
        double zero[2] = {0, 0};
        gd_status_t st = gd_frame_beta(sm->model, sm->frame, zero, 1, &b, err);
        if (st != GD_OK)
            return st;
        sm->shift[0] = b.b[GD_D1][2];
        sm->shift[1] = b.b[GD_D2][2];
    }
    const double p[3][2] = {{0.7, 1.3}, {0.7 + TWO_PI, 1.3}, {0.7, 1.3 - TWO_PI}};
    cplx g[3];
    double t[3];
    for (int k = 0; k < 3; k++) {
        gd_status_t st = sample_at(sm, p[k], &g[k], &t[k], err);
        if (st != GD_OK)
            return st;
    }
    for (int k = 1; k < 3; k++)
        if (cabs(g[k] - g[0]) > 1e-9 * (1 + cabs(g[0])) || fabs(t[k] - t[0]) > 1e-9 * (1 + fabs(t[0])))
            return gd_error_set(err, GD_ENOCONV, NULL,
                                "cBVI: the curvature is not periodic in this frame");
    return GD_OK;
}

/* Fill the samples of the n-grid not already in the n/2-grid. */
static gd_status_t sample_level(sampler_t *sm, int n, const gd_budget_t *budget, gd_error_t *err)
{
    int stride = NMAX / n;
    for (int j = 0; j < n; j++) {
        gd_status_t st = gd_budget_check(budget, "cBVI area integral", err);
        if (st != GD_OK)
            return st;
        for (int i = 0; i < n; i++) {
            if (n > NMIN && i % 2 == 0 && j % 2 == 0)
                continue;
            size_t at = (size_t)(j * stride) * NMAX + (size_t)(i * stride);
            double phi[2] = {TWO_PI * i / n, TWO_PI * j / n}, t;
            if ((st = sample_at(sm, phi, &sm->g[at], &t, err)) != GD_OK)
                return st;
            sm->t[at] = t;
        }
    }
    return GD_OK;
}

/* ------------------------------------------------------------- shapes */

typedef struct {
    const gd_gait_t *gait;
    double length;             /* L */
    double area;               /* S(0), signed */
    int closed_form;           /* circle, ellipse, square */
} shape_t;

static double coarse_length(const gd_gait_t *gait)
{
    double v = 0;
    for (size_t seg = 0; seg < gait->nseg; seg++) {
        double s0, s1, prev[2] = {0, 0};
        gd_gait_segment_range(gait, seg, &s0, &s1);
        for (int k = 0; k <= 256; k++) {
            double ph[3][2];
            gd_gait_eval(gait, seg, s0 + (s1 - s0) * k / 256.0, 0, ph);
            if (k > 0)
                v += hypot(ph[0][0] - prev[0], ph[0][1] - prev[1]);
            prev[0] = ph[0][0];
            prev[1] = ph[0][1];
        }
    }
    return v;
}

static gd_status_t area_integrand(void *data, size_t seg, double s, double out[3], gd_error_t *err)
{
    (void)err;
    double ph[3][2];
    gd_gait_eval(data, seg, s, 1, ph);
    out[0] = ph[0][0] * ph[1][1];
    out[1] = out[2] = 0;
    return GD_OK;
}

static int is_linear_polyline(const gd_gait_t *g)
{
    return g->kind == GD_GAIT_POLYLINE && g->interpolation == GD_INTERP_LINEAR;
}

static gd_status_t shape_init(shape_t *sh, const gd_gait_t *g, const gd_budget_t *budget,
                              gd_error_t *err)
{
    double sigma = g->direction == GD_DIR_CW ? -1.0 : 1.0;
    sh->gait = g;
    sh->closed_form = 1;
    switch (g->kind) {
    case GD_GAIT_CIRCLE:
        sh->length = TWO_PI * g->amplitude;
        sh->area = sigma * M_PI * g->amplitude * g->amplitude;
        return GD_OK;
    case GD_GAIT_ELLIPSE: {
        double a = g->radii[0], b = g->radii[1], h = (a - b) * (a - b) / ((a + b) * (a + b));
        /* Ramanujan's second approximation, within 1e-4 relative: the
         * length only scales an error bound */
        sh->length = 1.0001 * M_PI * (a + b) * (1 + 3 * h / (10 + sqrt(4 - 3 * h)));
        sh->area = sigma * M_PI * a * b;
        return GD_OK;
    }
    case GD_GAIT_SQUARE:
        sh->length = 8 * g->half_width;
        sh->area = sigma * 4 * g->half_width * g->half_width;
        return GD_OK;
    default:
        break;
    }
    sh->closed_form = 0;
    if (is_linear_polyline(g)) {
        double len = 0, area = 0;
        for (size_t i = 0; i < g->npoints; i++) {
            const double *a = g->points[i], *b = g->points[(i + 1) % g->npoints];
            len += hypot(b[0] - a[0], b[1] - a[1]);
            area += 0.5 * (a[0] + b[0]) * (b[1] - a[1]);
        }
        sh->length = len;
        sh->area = area;
        return GD_OK;
    }
    sh->length = 1.01 * coarse_length(g);
    double *lo = malloc(g->nseg * sizeof *lo), *hi = malloc(g->nseg * sizeof *hi), a[3];
    if (!lo || !hi) {
        free(lo);
        free(hi);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    }
    for (size_t i = 0; i < g->nseg; i++)
        gd_gait_segment_range(g, i, &lo[i], &hi[i]);
    gd_status_t st = gd_quad_gk_pieces(area_integrand, (void *)g, g->nseg, lo, hi,
                                       g->nseg == 1 ? 8 : 1, 1e-15, 1e-14, budget, a, NULL,
                                       NULL, err);
    free(lo);
    free(hi);
    sh->area = a[0];
    return st;
}

/* J1(x)/x, 1/2 at 0 */
static double j1_over_x(double x)
{
    return fabs(x) < 1e-6 ? 0.5 - x * x / 16 : j1(x) / x;
}

/* sin(x)/x */
static double sinc(double x)
{
    if (fabs(x) < 1e-2) {
        double x2 = x * x;
        return 1 - x2 / 6 * (1 - x2 / 20 * (1 - x2 / 42));
    }
    return sin(x) / x;
}

/* S(kappa) of a circle, ellipse or square */
static cplx closed_form(const gd_gait_t *g, double k1, double k2)
{
    double sigma = g->direction == GD_DIR_CW ? -1.0 : 1.0, f;
    switch (g->kind) {
    case GD_GAIT_CIRCLE:
        f = TWO_PI * g->amplitude * g->amplitude * j1_over_x(g->amplitude * hypot(k1, k2));
        break;
    case GD_GAIT_ELLIPSE: {
        double cr = cos(g->rotation), sr = sin(g->rotation);
        double u = g->radii[0] * (cr * k1 + sr * k2), v = g->radii[1] * (-sr * k1 + cr * k2);
        f = TWO_PI * g->radii[0] * g->radii[1] * j1_over_x(hypot(u, v));
        break;
    }
    default: /* square */
        f = 4 * g->half_width * g->half_width * sinc(k1 * g->half_width) *
            sinc(k2 * g->half_width);
        break;
    }
    double ph = k1 * g->center[0] + k2 * g->center[1];
    return sigma * f * (cos(ph) + I * sin(ph));
}

/* ------------------------------------------------------------- modes */

typedef struct {
    int k1, k2;                /* lattice index, |k| < n/2 */
    double kappa[2];           /* frequency: k - s (x-y series) or k (theta) */
    cplx c;                    /* coefficient */
    int series;                /* 0: x + i y, 1: theta */
    double bound;              /* |c| times the bound of |S(kappa)| */
    double w1[2], w2[2];       /* c kappa_j / |kappa|^2 (re, im), the boundary integrand's */
} fourier_mode_t;

static int cmp_bound(const void *a, const void *b)
{
    double x = ((const fourier_mode_t *)a)->bound, y = ((const fourier_mode_t *)b)->bound;
    return (x > y) - (x < y);
}

/* A bound of |S(kappa)|: the closed forms' envelopes (|sin x / x| <=
 * min(1, 1/|x|), |J1(x)| sqrt(x) <= 0.8251 for x > 0, measured on a 1e-3 grid
 * to x = 3000 and tending to sqrt(2/pi) = 0.798), else the general one of
 * the file header. */
static double s_bound(const shape_t *sh, const double kappa[2])
{
    const gd_gait_t *g = sh->gait;
    double k = hypot(kappa[0], kappa[1]), a = sh->length * sh->length / (4 * M_PI);
    if (sh->closed_form) {
        double x, r2;
        switch (g->kind) {
        case GD_GAIT_CIRCLE:
            x = g->amplitude * k;
            r2 = g->amplitude * g->amplitude;
            return TWO_PI * r2 * fmin(0.5, x > 0 ? 0.83 / (x * sqrt(x)) : 0.5);
        case GD_GAIT_ELLIPSE: {
            double cr = cos(g->rotation), sr = sin(g->rotation);
            x = hypot(g->radii[0] * (cr * kappa[0] + sr * kappa[1]),
                      g->radii[1] * (-sr * kappa[0] + cr * kappa[1]));
            r2 = g->radii[0] * g->radii[1];
            return TWO_PI * r2 * fmin(0.5, x > 0 ? 0.83 / (x * sqrt(x)) : 0.5);
        }
        default: {
            double h = g->half_width, u = fabs(kappa[0] * h), v = fabs(kappa[1] * h);
            return 4 * h * h * (u > 1 ? 1 / u : 1) * (v > 1 ? 1 / v : 1);
        }
        }
    }
    return k > 0 ? fmin(a, sh->length / k) : a;
}

/* ------------------------------------------------------------- boundary sums */

/* e^{i (k0 + j) x}, j = 0 .. n-1, into e[] (a recurrence: error ~ n eps) */
static void exp_row(double k0, double x, int n, cplx *e)
{
    cplx step = cos(x) + I * sin(x), v = cos(k0 * x) + I * sin(k0 * x);
    for (int j = 0; j < n; j++) {
        e[j] = v;
        v *= step;
    }
}

typedef struct {
    const shape_t *sh;
    const fourier_mode_t *modes;
    size_t nmodes;
    int n;
    double shift[2];
    const size_t *piece_seg;   /* piece -> gait segment */
    cplx *ex[2][2];            /* [series][axis] rows of exponentials, n each */
    const gd_budget_t *budget;
} bsum_t;

/* Fill the exponential rows of both series at phi */
static void exp_rows(bsum_t *b, const double phi[2])
{
    for (int sr = 0; sr < 2; sr++)
        for (int ax = 0; ax < 2; ax++)
            exp_row(-b->n / 2 - (sr == 0 ? b->shift[ax] : 0), phi[ax], b->n, b->ex[sr][ax]);
}

/* sum_k c_k (Q, P) . phi', the boundary integrand, into out (x, y, theta) */
static gd_status_t boundary_integrand(void *data, size_t piece, double s, double out[3],
                                      gd_error_t *err)
{
    (void)err;
    bsum_t *b = data;
    double ph[3][2];
    gd_gait_eval(b->sh->gait, b->piece_seg[piece], s, 1, ph);
    exp_rows(b, ph[0]);
    /* acc1 = sum c kappa1/|kappa|^2 e, acc2 likewise with kappa2, in real
     * arithmetic (this loop is the whole cost) */
    double a1r[2] = {0, 0}, a1i[2] = {0, 0}, a2r[2] = {0, 0}, a2i[2] = {0, 0};
    cplx acc[2], mean[2] = {0, 0};
    int h = b->n / 2;
    for (size_t m = 0; m < b->nmodes; m++) {
        const fourier_mode_t *md = &b->modes[m];
        int sr = md->series;
        if (md->kappa[0] == 0 && md->kappa[1] == 0) {
            /* S(0) = oint phi1 dphi2 */
            mean[sr] += md->c * ph[0][0] * ph[1][1];
            continue;
        }
        const double *x = (const double *)&b->ex[sr][0][md->k1 + h];
        const double *y = (const double *)&b->ex[sr][1][md->k2 + h];
        double er = x[0] * y[0] - x[1] * y[1], ei = x[0] * y[1] + x[1] * y[0];
        a1r[sr] += er * md->w1[0] - ei * md->w1[1];
        a1i[sr] += er * md->w1[1] + ei * md->w1[0];
        a2r[sr] += er * md->w2[0] - ei * md->w2[1];
        a2i[sr] += er * md->w2[1] + ei * md->w2[0];
    }
    for (int sr = 0; sr < 2; sr++)
        acc[sr] = (a1r[sr] + I * a1i[sr]) * ph[1][1] - (a2r[sr] + I * a2i[sr]) * ph[1][0];
    /* the 1/i of S */
    acc[0] = -I * acc[0] + mean[0];
    acc[1] = -I * acc[1] + mean[1];
    out[0] = creal(acc[0]);
    out[1] = cimag(acc[0]);
    out[2] = creal(acc[1]);
    return GD_OK;
}

/* The linear polyline's closed form, segment by segment. */
static gd_status_t polyline_sum(bsum_t *b, double I_out[3], gd_error_t *err)
{
    const gd_gait_t *g = b->sh->gait;
    int n = b->n;
    cplx *acc = calloc(b->nmodes, sizeof *acc), *dx[2][2] = {{NULL, NULL}, {NULL, NULL}};
    int ok = acc != NULL;
    for (int sr = 0; sr < 2; sr++)
        for (int ax = 0; ax < 2; ax++)
            ok &= (dx[sr][ax] = malloc((size_t)n * sizeof(cplx))) != NULL;
    gd_status_t st = GD_OK;
    if (!ok) {
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
        goto done;
    }
    for (size_t i = 0; i < g->npoints; i++) {
        if (i % 64 == 0 && (st = gd_budget_check(b->budget, "cBVI area integral", err)) != GD_OK)
            goto done;
        const double *p = g->points[i], *q = g->points[(i + 1) % g->npoints];
        double m[2] = {0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])};
        double d[2] = {q[0] - p[0], q[1] - p[1]};
        exp_rows(b, m);
        for (int sr = 0; sr < 2; sr++)
            for (int ax = 0; ax < 2; ax++)
                exp_row(-n / 2 - (sr == 0 ? b->shift[ax] : 0), 0.5 * d[ax], n, dx[sr][ax]);
        for (size_t k = 0; k < b->nmodes; k++) {
            const fourier_mode_t *md = &b->modes[k];
            double k1 = md->kappa[0], k2 = md->kappa[1], x = 0.5 * (k1 * d[0] + k2 * d[1]);
            int a1 = md->k1 + n / 2, a2 = md->k2 + n / 2, sr = md->series;
            double sx;
            if (fabs(x) < 1e-2) {
                sx = sinc(x);
            } else {
                /* sin x = Im e^{i kappa.d/2} from the rows */
                sx = cimag(dx[sr][0][a1] * dx[sr][1][a2]) / x;
            }
            acc[k] += (k1 * d[1] - k2 * d[0]) * sx * (b->ex[sr][0][a1] * b->ex[sr][1][a2]);
        }
    }
    cplx sum[2] = {0, 0};
    for (size_t k = 0; k < b->nmodes; k++) {
        const fourier_mode_t *md = &b->modes[k];
        double kk = md->kappa[0] * md->kappa[0] + md->kappa[1] * md->kappa[1];
        sum[md->series] += md->c * (kk == 0 ? b->sh->area : -I * acc[k] / kk);
    }
    I_out[0] = creal(sum[0]);
    I_out[1] = cimag(sum[0]);
    I_out[2] = creal(sum[1]);
done:
    free(acc);
    for (int sr = 0; sr < 2; sr++)
        for (int ax = 0; ax < 2; ax++)
            free(dx[sr][ax]);
    return st;
}

/* Adaptive Gauss-Kronrod along a smooth (Fourier, spline) gait. */
static gd_status_t curve_sum(bsum_t *b, double kmax, double atol, double I_out[3],
                             gd_error_t *err)
{
    const gd_gait_t *g = b->sh->gait;
    /* pieces: the fastest kept exponential turns at most 4 rad over one */
    size_t np = 0, *counts = malloc(g->nseg * sizeof *counts);
    if (!counts)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    for (size_t seg = 0; seg < g->nseg; seg++) {
        double s0, s1, len = 0, prev[2] = {0, 0};
        gd_gait_segment_range(g, seg, &s0, &s1);
        for (int k = 0; k <= 64; k++) {
            double ph[3][2];
            gd_gait_eval(g, seg, s0 + (s1 - s0) * k / 64.0, 0, ph);
            if (k > 0)
                len += hypot(ph[0][0] - prev[0], ph[0][1] - prev[1]);
            prev[0] = ph[0][0];
            prev[1] = ph[0][1];
        }
        counts[seg] = 1 + (size_t)(1.01 * len * kmax / 4);
        np += counts[seg];
    }
    /* 15 nodes a piece, and as many again for the bisections */
    double work = 30.0 * (double)np * (double)b->nmodes;
    if (work > GD_CBVI_FOURIER_MAX_WORK) {
        free(counts);
        return gd_error_set(err, GD_ELIMIT, NULL,
                            "cBVI: the boundary sum of this gait would take about %.3g "
                            "evaluations of a Fourier mode (%zu modes at %.3g points; limit "
                            "%.3g): use a smaller loop or a circle, ellipse, square or linear "
                            "polyline", work, b->nmodes, work / (double)b->nmodes,
                            GD_CBVI_FOURIER_MAX_WORK);
    }
    double *lo = malloc(np * sizeof *lo), *hi = malloc(np * sizeof *hi);
    size_t *ps = malloc(np * sizeof *ps);
    gd_status_t st = GD_OK;
    if (!lo || !hi || !ps) {
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
        goto done;
    }
    size_t p = 0;
    for (size_t seg = 0; seg < g->nseg; seg++) {
        double s0, s1;
        gd_gait_segment_range(g, seg, &s0, &s1);
        for (size_t k = 0; k < counts[seg]; k++, p++) {
            lo[p] = s0 + (s1 - s0) * (double)k / (double)counts[seg];
            hi[p] = k + 1 == counts[seg] ? s1 : s0 + (s1 - s0) * (double)(k + 1) / (double)counts[seg];
            ps[p] = seg;
        }
    }
    b->piece_seg = ps;
    st = gd_quad_gk_pieces(boundary_integrand, b, np, lo, hi, 1, atol, 0, b->budget, I_out,
                           NULL, NULL, err);
done:
    free(counts);
    free(lo);
    free(hi);
    free(ps);
    return st;
}

/* ------------------------------------------------------------- the integral */

/* Sum of the closed forms over all modes of both series. */
static void closed_sum(const shape_t *sh, const cplx *gc, const cplx *tc, int n,
                       const double shift[2], double I_out[3])
{
    cplx sg = 0, st = 0;
    int shifted = shift[0] != 0 || shift[1] != 0;
    for (int k2 = -n / 2 + 1; k2 < n / 2; k2++)
        for (int k1 = -n / 2 + 1; k1 < n / 2; k1++) {
            size_t at = (size_t)(k2 + n / 2) * (size_t)n + (size_t)(k1 + n / 2);
            cplx s0 = closed_form(sh->gait, k1, k2);
            st += tc[at] * s0;
            sg += gc[at] * (shifted ? closed_form(sh->gait, k1 - shift[0], k2 - shift[1]) : s0);
        }
    I_out[0] = creal(sg);
    I_out[1] = cimag(sg);
    I_out[2] = creal(st);
}

/* The outer band's bound (see the header). */
static double band_bound(const shape_t *sh, const cplx *gc, const cplx *tc, int n,
                         const double shift[2])
{
    double e = 0;
    for (int k2 = -n / 2; k2 < n / 2; k2++)
        for (int k1 = -n / 2; k1 < n / 2; k1++) {
            if (abs(k1) < 3 * n / 8 && abs(k2) < 3 * n / 8)
                continue;
            size_t at = (size_t)(k2 + n / 2) * (size_t)n + (size_t)(k1 + n / 2);
            double kt[2] = {k1, k2}, kg[2] = {k1 - shift[0], k2 - shift[1]};
            e += cabs(tc[at]) * s_bound(sh, kt) + cabs(gc[at]) * s_bound(sh, kg);
        }
    return e;
}

/* The boundary sum of a polyline or smooth gait over all modes but the
 * smallest, whose bounds add up to at most tol / 8 (*dropped). */
static gd_status_t boundary_total(const shape_t *sh, const cplx *gc, const cplx *tc, int n,
                                  const double shift[2], double tol, const gd_budget_t *budget,
                                  double total[3], double *dropped, gd_error_t *err)
{
    const gd_gait_t *gait = sh->gait;
    size_t nm = 0, nall = 2 * (size_t)n * (size_t)n;
    double kmax = 0;
    bsum_t b;
    memset(&b, 0, sizeof b);
    fourier_mode_t *modes = malloc(nall * sizeof *modes);
    gd_status_t st = GD_OK;
    int ok = modes != NULL;
    for (int sr = 0; sr < 2; sr++)
        for (int ax = 0; ax < 2; ax++)
            ok &= (b.ex[sr][ax] = malloc((size_t)n * sizeof(cplx))) != NULL;
    if (!ok) {
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
        goto done;
    }
    /* every mode with its bound, then the smallest ones left out while
     * their bounds add up to at most tol / 8 */
    for (int sr = 0; sr < 2; sr++)
        for (int k2 = -n / 2 + 1; k2 < n / 2; k2++)
            for (int k1 = -n / 2 + 1; k1 < n / 2; k1++) {
                size_t at = (size_t)(k2 + n / 2) * (size_t)n + (size_t)(k1 + n / 2);
                fourier_mode_t md = {k1, k2, {k1, k2}, sr == 0 ? gc[at] : tc[at], sr, 0, {0, 0}, {0, 0}};
                if (sr == 0) {
                    md.kappa[0] -= shift[0];
                    md.kappa[1] -= shift[1];
                }
                md.bound = cabs(md.c) * s_bound(sh, md.kappa);
                modes[nm++] = md;
            }
    qsort(modes, nm, sizeof *modes, cmp_bound);
    size_t first = 0;
    *dropped = 0;
    while (first < nm && *dropped + modes[first].bound <= tol / 8)
        *dropped += modes[first++].bound;
    memmove(modes, modes + first, (nm - first) * sizeof *modes);
    nm -= first;
    for (size_t k = 0; k < nm; k++) {
        fourier_mode_t *md = &modes[k];
        double kk = md->kappa[0] * md->kappa[0] + md->kappa[1] * md->kappa[1];
        kmax = fmax(kmax, sqrt(kk));
        if (kk > 0) {
            cplx w1 = md->c * md->kappa[0] / kk, w2 = md->c * md->kappa[1] / kk;
            md->w1[0] = creal(w1);
            md->w1[1] = cimag(w1);
            md->w2[0] = creal(w2);
            md->w2[1] = cimag(w2);
        }
    }
    b.sh = sh;
    b.modes = modes;
    b.nmodes = nm;
    b.n = n;
    b.shift[0] = shift[0];
    b.shift[1] = shift[1];
    b.budget = budget;
    if (is_linear_polyline(gait)) {
        double work = (double)gait->npoints * (double)nm;
        if (work > GD_CBVI_FOURIER_MAX_WORK) {
            st = gd_error_set(err, GD_ELIMIT, NULL,
                              "cBVI: the boundary sum of this polyline would take %.3g "
                              "evaluations of a Fourier mode (%zu modes at %zu segments; "
                              "limit %.3g): use fewer points",
                              work, nm, gait->npoints, GD_CBVI_FOURIER_MAX_WORK);
            goto done;
        }
        st = polyline_sum(&b, total, err);
    } else {
        st = curve_sum(&b, kmax, 0.25 * tol, total, err);
    }
done:
    for (int sr = 0; sr < 2; sr++)
        for (int ax = 0; ax < 2; ax++)
            free(b.ex[sr][ax]);
    free(modes);
    return st;
}

static double max3(const double v[3])
{
    return fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
}

gd_status_t gd_cbvi_fourier_area_integral(const gd_model_t *model, const gd_frame_t *frame,
                                          const gd_gait_t *gait, const gd_disp_tol_t *tol_in,
                                          const gd_budget_t *budget, double integral[3],
                                          int *modes_per_axis, gd_error_t *err)
{
    if (!gd_cbvi_fourier_applies(frame))
        return gd_error_set(err, GD_EINVAL, "frame", "cBVI: the Fourier method needs a periodic frame");
    gd_disp_tol_t tol;
    gd_disp_tol_effective(tol_in, &tol);
    sampler_t sm = {model, frame, {0, 0}, NULL, NULL};
    shape_t sh;
    gd_status_t st = shape_init(&sh, gait, budget, err);
    if (st != GD_OK || (st = sampler_init(&sm, err)) != GD_OK)
        return st;
    sm.g = malloc((size_t)NMAX * NMAX * sizeof *sm.g);
    sm.t = malloc((size_t)NMAX * NMAX * sizeof *sm.t);
    cplx *fg = malloc((size_t)NMAX * NMAX * sizeof *fg), *ft = malloc((size_t)NMAX * NMAX * sizeof *ft);
    cplx *gc = malloc((size_t)NMAX * NMAX * sizeof *gc), *tc = malloc((size_t)NMAX * NMAX * sizeof *tc);
    if (!sm.g || !sm.t || !fg || !ft || !gc || !tc) {
        st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory for the cBVI Fourier grid");
        goto done;
    }
    double total[3] = {0, 0, 0};
    int n;
    for (n = NMIN; n <= NMAX; n *= 2) {
        if ((st = sample_level(&sm, n, budget, err)) != GD_OK)
            goto done;
        int stride = NMAX / n;
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                size_t at = (size_t)(j * stride) * NMAX + (size_t)(i * stride);
                fg[(size_t)j * (size_t)n + (size_t)i] = sm.g[at];
                ft[(size_t)j * (size_t)n + (size_t)i] = sm.t[at];
            }
        if ((st = dft2(fg, n, gc, err)) != GD_OK || (st = dft2(ft, n, tc, err)) != GD_OK)
            goto done;
        double band = band_bound(&sh, gc, tc, n, sm.shift), dropped = 0;
        if (sh.closed_form) {
            closed_sum(&sh, gc, tc, n, sm.shift, total);
        } else {
            /* |I| is not known before the boundary sum: the coarser
             * level's sum (or the zero frequencies' terms, the mean times
             * the area) stands for it in the choice of modes, and the
             * sum is checked against its own size below */
            size_t mid = (size_t)(n / 2) * (size_t)n + (size_t)(n / 2);
            double proxy = fabs(sh.area) * fmax(cabs(tc[mid]), sm.shift[0] == 0 && sm.shift[1] == 0
                                                                   ? cabs(gc[mid]) : 0);
            double tol_trunc = fmax(tol.atol, tol.rtol * fmax(proxy, max3(total)));
            if ((st = boundary_total(&sh, gc, tc, n, sm.shift, tol_trunc, budget, total, &dropped,
                                     err)) != GD_OK)
                goto done;
        }
        double tol_here = fmax(tol.atol, tol.rtol * max3(total));
        if (band <= 0.5 * tol_here && dropped <= 0.25 * tol_here)
            break;
        if (n == NMAX) {
            st = gd_error_set(err, GD_ENOCONV, NULL,
                              "cBVI: the curvature of this model is not resolved by %d x %d "
                              "Fourier modes (outer-band bound %.3g, tolerance %.3g)",
                              NMAX, NMAX, band, 0.5 * tol_here);
            goto done;
        }
    }
    memcpy(integral, total, sizeof total);
    if (modes_per_axis)
        *modes_per_axis = n;
done:
    free(sm.g);
    free(sm.t);
    free(fg);
    free(ft);
    free(gc);
    free(tc);
    return st;
}
