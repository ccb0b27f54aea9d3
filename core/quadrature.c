/* quadrature: adaptive Gauss-Kronrod 7/15 over pieces (see quadrature.h).
 * Nodes and weights are QUADPACK's QK15; the error estimate is QK15's
 * |K15 - G7| scaled by (200 |K15 - G7| / resasc)^1.5 with resasc the
 * integral of |f - mean| (Piessens et al. 1983, sec. 3.3), taken as the
 * largest over the three components. */
#include "internal/quadrature.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const double gk_x[8] = {
    0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
    0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
    0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
    0.207784955007898467600689403773245, 0.0};
static const double gk_wk[8] = {
    0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
    0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
    0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
    0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
static const double gk_wg[4] = {   /* Gauss 7 on gk_x[1], [3], [5], [7] */
    0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
    0.381830050505118944950369775488975, 0.417959183673469387755102040816327};

typedef struct {
    double a, b;
    size_t piece;
    double val[3];
    double errv;
} gk_interval_t;

static gd_status_t gk15(gd_quad_fn f, void *data, size_t piece, double a, double b,
                        double val[3], double *errv, gd_error_t *err)
{
    double c = 0.5 * (a + b), h = 0.5 * (b - a);
    double k[3] = {0, 0, 0}, g[3] = {0, 0, 0}, fv[15][3];
    gd_status_t st;
    for (int i = 0; i < 8; i++) {
        if ((st = f(data, piece, c - h * gk_x[i], fv[i], err)) != GD_OK)
            return st;
        if (i < 7 && (st = f(data, piece, c + h * gk_x[i], fv[14 - i], err)) != GD_OK)
            return st;
    }
    for (int i = 0; i < 8; i++)
        for (int r = 0; r < 3; r++) {
            double sum = i < 7 ? fv[i][r] + fv[14 - i][r] : fv[7][r];
            k[r] += gk_wk[i] * sum;
            if (i % 2 == 1)
                g[r] += gk_wg[i / 2] * sum;
        }
    *errv = 0;
    for (int r = 0; r < 3; r++) {
        val[r] = h * k[r];
        double mean = 0.5 * k[r], resasc = 0;
        for (int i = 0; i < 8; i++)
            resasc += gk_wk[i] * (fabs(fv[i][r] - mean) + (i < 7 ? fabs(fv[14 - i][r] - mean) : 0));
        resasc *= fabs(h);
        double e = fabs(h * (k[r] - g[r]));
        if (resasc > 0 && e > 0)
            e = resasc * fmin(1.0, pow(200 * e / resasc, 1.5));
        if (e > *errv)
            *errv = e;
    }
    return GD_OK;
}

static void finish(const gk_interval_t *iv, size_t n, size_t npieces, const double sum[3],
                   double etot, double total[3], double (*per_piece)[3], double *err_est)
{
    memcpy(total, sum, 3 * sizeof *sum);
    if (err_est)
        *err_est = etot;
    if (!per_piece)
        return;
    memset(per_piece, 0, npieces * sizeof *per_piece);
    for (size_t i = 0; i < n; i++)
        for (int r = 0; r < 3; r++)
            per_piece[iv[i].piece][r] += iv[i].val[r];
}

gd_status_t gd_quad_gk_pieces(gd_quad_fn f, void *data, size_t npieces, const double *lo,
                              const double *hi, int split, double atol, double rtol,
                              const gd_budget_t *budget, double total[3], double (*per_piece)[3],
                              double *err_est, gd_error_t *err)
{
    if (split < 1)
        split = 1;
    /* start small (most integrals converge in a few intervals) and grow */
    size_t cap = npieces * (size_t)split + 16;
    size_t limit = npieces * (size_t)split + GD_QUAD_MAX_INTERVALS;
    gk_interval_t *iv = malloc(cap * sizeof *iv);
    if (!iv)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory for quadrature");
    size_t n = 0;
    gd_status_t st = GD_OK;
    for (size_t p = 0; p < npieces; p++) {
        if (hi[p] <= lo[p])
            continue;
        for (int k = 0; k < split; k++) {
            gk_interval_t *it = &iv[n++];
            it->a = lo[p] + (hi[p] - lo[p]) * k / split;
            it->b = k + 1 == split ? hi[p] : lo[p] + (hi[p] - lo[p]) * (k + 1) / split;
            it->piece = p;
            if ((st = gk15(f, data, p, it->a, it->b, it->val, &it->errv, err)) != GD_OK)
                goto done;
        }
    }
    for (;;) {
        double sum[3] = {0, 0, 0}, etot = 0, emax = -1;
        size_t worst = 0;
        for (size_t i = 0; i < n; i++) {
            for (int r = 0; r < 3; r++)
                sum[r] += iv[i].val[r];
            etot += iv[i].errv;
            if (iv[i].errv > emax) {
                emax = iv[i].errv;
                worst = i;
            }
        }
        double mag = fmax(fabs(sum[0]), fmax(fabs(sum[1]), fabs(sum[2])));
        if (etot <= fmax(atol, rtol * mag) || n == 0) {
            finish(iv, n, npieces, sum, etot, total, per_piece, err_est);
            break;
        }
        if (n + 1 > limit) {
            st = gd_error_set(err, GD_ENOCONV, NULL,
                              "quadrature did not reach the tolerance in %zu intervals "
                              "(estimated error %.3g)", n, etot);
            break;
        }
        if ((st = gd_budget_check(budget, "quadrature", err)) != GD_OK)
            break;
        if (n + 1 > cap) {
            size_t ncap = 2 * cap < limit ? 2 * cap : limit;
            gk_interval_t *grown = realloc(iv, ncap * sizeof *iv);
            if (!grown) {
                st = gd_error_set(err, GD_ENOMEM, NULL, "out of memory for quadrature");
                break;
            }
            iv = grown;
            cap = ncap;
        }
        gk_interval_t w = iv[worst];
        double mid = 0.5 * (w.a + w.b);
        if (!(mid > w.a && mid < w.b)) {
            st = gd_error_set(err, GD_ENOCONV, NULL, "quadrature interval cannot be split further");
            break;
        }
        gk_interval_t l = w, r = w;
        l.b = mid;
        r.a = mid;
        if ((st = gk15(f, data, w.piece, l.a, l.b, l.val, &l.errv, err)) != GD_OK ||
            (st = gk15(f, data, w.piece, r.a, r.b, r.val, &r.errv, err)) != GD_OK)
            break;
        iv[worst] = l;
        iv[n++] = r;
    }
done:
    free(iv);
    return st;
}
