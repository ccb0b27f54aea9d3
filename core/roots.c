/* roots: Brent's zero finder and Brent's minimiser (Brent 1973, ch. 4, 5),
 * with an iteration cap and a job budget.  The sweep refines extrema
 * and reversal amplitudes with them; PMP uses them for shooting. */
#include <float.h>
#include <math.h>
#include <stddef.h>

#include "internal/roots.h"

static gd_status_t eval_checked(gd_scalar_fn f, void *data, double x, double *fx, gd_error_t *err)
{
    gd_status_t st = f(data, x, fx, err);
    if (st != GD_OK)
        return st;
    if (!isfinite(*fx))
        return gd_error_set(err, GD_ENOCONV, NULL, "function value is not finite at %.17g", x);
    return GD_OK;
}

gd_status_t gd_root_brent(gd_scalar_fn f, void *data, double a, double b, double fa, double fb,
                          double xtol, int max_iter, const gd_budget_t *budget,
                          double *root, double *froot, gd_error_t *err)
{
    gd_status_t st;
    if (!isfinite(a) || !isfinite(b) || !(xtol > 0) || max_iter < 1)
        return gd_error_set(err, GD_EINVAL, NULL, "root: bad bracket or tolerance");
    if (isnan(fa) && (st = eval_checked(f, data, a, &fa, err)) != GD_OK)
        return st;
    if (isnan(fb) && (st = eval_checked(f, data, b, &fb, err)) != GD_OK)
        return st;
    if (fa == 0) {
        *root = a;
        if (froot) *froot = fa;
        return GD_OK;
    }
    if (fb == 0) {
        *root = b;
        if (froot) *froot = fb;
        return GD_OK;
    }
    if ((fa > 0) == (fb > 0))
        return gd_error_set(err, GD_EINVAL, NULL,
                            "root: f(%.17g) = %.3g and f(%.17g) = %.3g do not bracket a root",
                            a, fa, b, fb);
    double c = a, fc = fa, d = b - a, e = d;
    for (int iter = 0; iter < max_iter; iter++) {
        if ((fb > 0) == (fc > 0)) {
            c = a;
            fc = fa;
            d = e = b - a;
        }
        if (fabs(fc) < fabs(fb)) {
            a = b; b = c; c = a;
            fa = fb; fb = fc; fc = fa;
        }
        double tol = 2 * DBL_EPSILON * fabs(b) + 0.5 * xtol;
        double m = 0.5 * (c - b);
        if (fabs(m) <= tol || fb == 0) {
            *root = b;
            if (froot) *froot = fb;
            return GD_OK;
        }
        if ((st = gd_budget_check(budget, "root finding", err)) != GD_OK)
            return st;
        if (fabs(e) < tol || fabs(fa) <= fabs(fb)) {
            d = e = m;                                   /* bisection */
        } else {
            double s = fb / fa, p, q;
            if (a == c) {                                /* secant */
                p = 2 * m * s;
                q = 1 - s;
            } else {                                     /* inverse quadratic */
                double qq = fa / fc, r = fb / fc;
                p = s * (2 * m * qq * (qq - r) - (b - a) * (r - 1));
                q = (qq - 1) * (r - 1) * (s - 1);
            }
            if (p > 0) q = -q; else p = -p;
            if (2 * p < 3 * m * q - fabs(tol * q) && p < fabs(0.5 * e * q)) {
                e = d;
                d = p / q;
            } else {
                d = e = m;
            }
        }
        a = b;
        fa = fb;
        b += fabs(d) > tol ? d : (m > 0 ? tol : -tol);
        if ((st = eval_checked(f, data, b, &fb, err)) != GD_OK)
            return st;
    }
    return gd_error_set(err, GD_ELIMIT, NULL, "root: no convergence in %d iterations", max_iter);
}

gd_status_t gd_minimize_brent(gd_scalar_fn f, void *data, double a, double b, double xtol,
                              int max_iter, const gd_budget_t *budget, double *xmin,
                              double *fmin, gd_error_t *err)
{
    const double golden = 0.3819660112501051;   /* (3 - sqrt 5) / 2 */
    gd_status_t st;
    if (!isfinite(a) || !isfinite(b) || !(xtol > 0) || max_iter < 1 || a == b)
        return gd_error_set(err, GD_EINVAL, NULL, "minimize: bad interval or tolerance");
    if (a > b) {
        double t = a; a = b; b = t;
    }
    double x = a + golden * (b - a), w = x, v = x, fx;
    if ((st = eval_checked(f, data, x, &fx, err)) != GD_OK)
        return st;
    double fw = fx, fv = fx, d = 0, e = 0;
    for (int iter = 0; iter < max_iter; iter++) {
        double xm = 0.5 * (a + b);
        double tol1 = sqrt(DBL_EPSILON) * fabs(x) * 1e-3 + xtol / 3;
        double tol2 = 2 * tol1;
        if (fabs(x - xm) <= tol2 - 0.5 * (b - a)) {
            *xmin = x;
            if (fmin) *fmin = fx;
            return GD_OK;
        }
        if ((st = gd_budget_check(budget, "minimisation", err)) != GD_OK)
            return st;
        int golden_step = 1;
        if (fabs(e) > tol1) {                            /* try a parabola */
            double r = (x - w) * (fx - fv);
            double q = (x - v) * (fx - fw);
            double p = (x - v) * q - (x - w) * r;
            q = 2 * (q - r);
            if (q > 0) p = -p; else q = -q;
            double etemp = e;
            e = d;
            if (fabs(p) < fabs(0.5 * q * etemp) && p > q * (a - x) && p < q * (b - x)) {
                d = p / q;
                double u = x + d;
                if (u - a < tol2 || b - u < tol2)
                    d = xm >= x ? tol1 : -tol1;
                golden_step = 0;
            }
        }
        if (golden_step) {
            e = (x >= xm ? a : b) - x;
            d = golden * e;
        }
        double u = fabs(d) >= tol1 ? x + d : x + (d > 0 ? tol1 : -tol1), fu;
        if ((st = eval_checked(f, data, u, &fu, err)) != GD_OK)
            return st;
        if (fu <= fx) {
            if (u >= x) a = x; else b = x;
            v = w; fv = fw;
            w = x; fw = fx;
            x = u; fx = fu;
        } else {
            if (u < x) a = u; else b = u;
            if (fu <= fw || w == x) {
                v = w; fv = fw;
                w = u; fw = fu;
            } else if (fu <= fv || v == x || v == w) {
                v = u; fv = fu;
            }
        }
    }
    return gd_error_set(err, GD_ELIMIT, NULL, "minimize: no convergence in %d iterations",
                        max_iter);
}
