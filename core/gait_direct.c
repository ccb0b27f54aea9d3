/* gait_direct: the direct method for efficiency-optimal and
 * length-constrained gaits (representation, exact objective and its
 * discrete adjoint are described in gait_direct.h), optimised with NLopt's
 * SLSQP (a well-kept sequential quadratic programming code: equality
 * constraint theta(2 pi) = 0 for the general family, inequality L <= L0 for
 * the front, joint bounds at every node).
 *
 * Harmonic refinement: K = 1 (the best circle about the origin), 2, ...,
 * each warm-started from the previous optimum, until one more harmonic
 * changes the efficiency by less than GD_DIRECT_EFF_TOL (relative) and
 * phi1(0) by less than GD_DIRECT_PHI_TOL. */
#include "gait_direct.h"

#include <math.h>
#include <nlopt.h>
#include <stdlib.h>
#include <string.h>

#include "connection.h"
#include "costs.h"
#include "gait.h"
#include "metric.h"

#define SQRT1_2 0.70710678118654752440

int gd_direct_ncoeffs(const gd_direct_rep_t *rep)
{
    return rep->family == GD_DIRECT_SYMMETRIC ? rep->harmonics : 2 * rep->harmonics + 1;
}

/* Basis value and psi-derivative of coefficient m. */
static void basis(const gd_direct_rep_t *rep, int m, double psi, double *b, double *db)
{
    if (rep->family == GD_DIRECT_SYMMETRIC) {
        *b = cos(2 * m * psi);
        *db = -2 * m * sin(2 * m * psi);
    } else if (m == 0) {
        *b = 1;
        *db = 0;
    } else {
        int k = (m + 1) / 2;
        if (m % 2 == 1) {
            *b = cos(k * psi);
            *db = -k * sin(k * psi);
        } else {
            *b = sin(k * psi);
            *db = k * cos(k * psi);
        }
    }
}

/* The same at node j of n, from the table of cos, sin (2 pi l / n):
 * cos(k psi_j) = tab[2 ((k j) mod n)] (no trigonometric call per term). */
static void basis_node(const gd_direct_rep_t *rep, int m, int j, int n, const double *tab,
                       double *b, double *db)
{
    int k = rep->family == GD_DIRECT_SYMMETRIC ? 2 * m : (m + 1) / 2;
    int at = (int)(((long)k * j) % n);
    double c = tab[2 * at], sn = tab[2 * at + 1];
    if (rep->family == GD_DIRECT_SYMMETRIC || m % 2 == 1) {
        *b = c;
        *db = -k * sn;
    } else if (m == 0) {
        *b = 1;
        *db = 0;
    } else {
        *b = sn;
        *db = k * c;
    }
}

/* c(psi) = cos psi e_u + sin psi e_v and its rotation c_perp = dc/dpsi. */
static void frame_at(double psi, double c[2], double cp[2])
{
    double cs = cos(psi), sn = sin(psi);
    c[0] = SQRT1_2 * (cs + sn);
    c[1] = SQRT1_2 * (cs - sn);
    cp[0] = SQRT1_2 * (-sn + cs);
    cp[1] = SQRT1_2 * (-sn - cs);
}

static void radius(const gd_direct_rep_t *rep, const double *coeffs, double psi, double *r,
                   double *dr)
{
    *r = 0;
    *dr = 0;
    int nc = gd_direct_ncoeffs(rep);
    for (int m = 0; m < nc; m++) {
        double b, db;
        basis(rep, m, psi, &b, &db);
        *r += coeffs[m] * b;
        *dr += coeffs[m] * db;
    }
}

void gd_direct_shape(const gd_direct_rep_t *rep, const double *coeffs, double psi, double phi[2],
                     double dphi[2])
{
    double r, dr, c[2], cp[2];
    radius(rep, coeffs, psi, &r, &dr);
    frame_at(psi, c, cp);
    for (int i = 0; i < 2; i++) {
        phi[i] = r * c[i];
        dphi[i] = dr * c[i] + r * cp[i];
    }
}

void gd_direct_points(const gd_direct_rep_t *rep, const double *coeffs, size_t n, int reverse,
                      double (*points)[2])
{
    for (size_t i = 0; i < n; i++) {
        double psi = 2 * M_PI * (double)i / (double)n, d[2];
        gd_direct_shape(rep, coeffs, reverse ? -psi : psi, points[i], d);
    }
}

/* What one node keeps for the adjoint sweep. */
typedef struct {
    double psi, c[2], cp[2], dphi[2];
    double A[3][3][2];      /* [value, d/dphi1, d/dphi2][x, y, theta][column] */
    double G[3][2][2];
    double a, b, p, q;      /* A_x.phi', A_y.phi', A_th.phi', sqrt(phi'^T G phi') */
    double theta, w, ydot;
} node_t;

gd_status_t gd_direct_eval(const gd_model_t *model, const gd_direct_rep_t *rep,
                           const double *coeffs, int grad, gd_direct_eval_t *out,
                           gd_error_t *err)
{
    int n = rep->nodes, nc = gd_direct_ncoeffs(rep);
    if (n < GD_DIRECT_NODES_MIN || n > GD_DIRECT_NODES_MAX || n % 4 != 0)
        return gd_error_set(err, GD_EINVAL, "nodes", "nodes must be a multiple of 4 in [%d, %d]",
                            GD_DIRECT_NODES_MIN, GD_DIRECT_NODES_MAX);
    if (nc < 1 || nc > GD_DIRECT_MAX_COEFFS)
        return gd_error_set(err, GD_EINVAL, "harmonics", "harmonics out of range");
    node_t *nd = malloc((size_t)n * sizeof *nd);
    double *lam = calloc((size_t)n, sizeof *lam);
    double *tab = malloc(2 * (size_t)n * sizeof *tab);   /* cos, sin of 2 pi l / n */
    double *spec = malloc(2 * (size_t)(n / 2) * sizeof *spec);
    if (!nd || !lam || !tab || !spec) {
        free(nd);
        free(lam);
        free(tab);
        free(spec);
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory");
    }
    gd_status_t st = GD_OK;
    double delta = 2 * M_PI / n;
    memset(out, 0, sizeof *out);
    for (int l = 0; l < n; l++) {
        tab[2 * l] = cos(delta * l);
        tab[2 * l + 1] = sin(delta * l);
    }
    for (int j = 0; j < n; j++) {
        node_t *v = &nd[j];
        v->psi = delta * j;
        double phi[2], r = 0, dr = 0;
        for (int m = 0; m < nc; m++) {
            double bm, dbm;
            basis_node(rep, m, j, n, tab, &bm, &dbm);
            r += coeffs[m] * bm;
            dr += coeffs[m] * dbm;
        }
        v->c[0] = SQRT1_2 * (tab[2 * j] + tab[2 * j + 1]);
        v->c[1] = SQRT1_2 * (tab[2 * j] - tab[2 * j + 1]);
        v->cp[0] = SQRT1_2 * (tab[2 * j] - tab[2 * j + 1]);
        v->cp[1] = -SQRT1_2 * (tab[2 * j] + tab[2 * j + 1]);
        for (int i = 0; i < 2; i++) {
            phi[i] = r * v->c[i];
            v->dphi[i] = dr * v->c[i] + r * v->cp[i];
        }
        gd_conn_t cn;
        gd_metric_t mt;
        st = gd_connection_eval(model, NULL, phi, grad ? 1 : 0, &cn, err);
        if (st == GD_OK)
            st = gd_metric_eval(model, NULL, phi, grad ? 1 : 0, &mt, err);
        if (st != GD_OK)
            goto done;
        for (int d = 0; d < (grad ? 3 : 1); d++) {
            memcpy(v->A[d], cn.A[d], sizeof v->A[d]);
            memcpy(v->G[d], mt.G[d], sizeof v->G[d]);
        }
        const double *u = v->dphi;
        v->a = v->A[0][0][0] * u[0] + v->A[0][0][1] * u[1];
        v->b = v->A[0][1][0] * u[0] + v->A[0][1][1] * u[1];
        v->p = v->A[0][2][0] * u[0] + v->A[0][2][1] * u[1];
        double qq = u[0] * (v->G[0][0][0] * u[0] + v->G[0][0][1] * u[1]) +
                    u[1] * (v->G[0][1][0] * u[0] + v->G[0][1][1] * u[1]);
        v->q = sqrt(fmax(qq, 0));
        v->w = delta;
    }
    /* theta = int_0^psi p, spectrally */
    double theta_q = 0;
    {
        double p0 = 0;
        for (int l = 0; l < n; l++)
            p0 += nd[l].p;
        p0 /= n;
        for (int k = 1; k < n / 2; k++) {
            double re = 0, im = 0;
            for (int l = 0; l < n; l++) {
                int at = (int)(((long)k * l) % n);
                re += nd[l].p * tab[2 * at];
                im -= nd[l].p * tab[2 * at + 1];
            }
            spec[2 * (k - 1)] = re / n;
            spec[2 * (k - 1) + 1] = im / n;
        }
        for (int j = 0; j < n; j++) {
            double th = p0 * nd[j].psi;
            for (int k = 1; k < n / 2; k++) {
                int at = (int)(((long)k * j) % n);
                th += 2.0 / k * (spec[2 * (k - 1)] * tab[2 * at + 1] -
                                 spec[2 * (k - 1) + 1] * (1 - tab[2 * at]));
            }
            nd[j].theta = th;
        }
        out->theta = p0 * 2 * M_PI;
        theta_q = nd[n / 4].theta;
    }
    double x = 0, y = 0, len = 0, yq = 0;
    for (int j = 0; j < n; j++) {
        node_t *v = &nd[j];
        double ct = cos(v->theta), s = sin(v->theta);
        v->ydot = s * v->a + ct * v->b;
        x += v->w * (ct * v->a - s * v->b);
        y += v->w * v->ydot;
        len += v->w * v->q;
    }
    /* y at psi = pi/2 (node n/4): the spectral integral of ydot there */
    {
        double y0 = y / (2 * M_PI);
        yq = y0 * M_PI / 2;
        int jq = n / 4;
        for (int k = 1; k < n / 2; k++) {
            double re = 0, im = 0;
            for (int l = 0; l < n; l++) {
                int at = (int)(((long)k * l) % n);
                re += nd[l].ydot * tab[2 * at];
                im -= nd[l].ydot * tab[2 * at + 1];
            }
            int at = (int)(((long)k * jq) % n);
            yq += 2.0 / k * (re / n * tab[2 * at + 1] - im / n * (1 - tab[2 * at]));
        }
    }
    out->x = x;
    out->y = y;
    out->length = len;
    out->y_quarter = yq;
    out->theta_quarter = theta_q;
    if (!isfinite(x) || !isfinite(y) || !isfinite(len) || !isfinite(out->theta)) {
        st = gd_error_set(err, GD_ESINGULAR, "coefficients", "the loop's integrals are not finite");
        goto done;
    }
    if (!grad)
        goto done;
    /* Lambda = C^T mu, mu_j = dx/dtheta_j = -w_j ydot_j (the discrete costate):
     * the transpose of the spectral integration above */
    {
        double msum = 0, mpsi = 0;
        for (int j = 0; j < n; j++) {
            double mu = -nd[j].w * nd[j].ydot;
            msum += mu;
            mpsi += mu * nd[j].psi;
        }
        for (int k = 1; k < n / 2; k++) {
            double sk = 0, ck = 0;
            for (int j = 0; j < n; j++) {
                int at = (int)(((long)k * j) % n);
                double mu = -nd[j].w * nd[j].ydot;
                sk += mu * tab[2 * at + 1];
                ck += mu * tab[2 * at];
            }
            spec[2 * (k - 1)] = sk;
            spec[2 * (k - 1) + 1] = msum - ck;
        }
        for (int l = 0; l < n; l++) {
            double v = mpsi;
            for (int k = 1; k < n / 2; k++) {
                int at = (int)(((long)k * l) % n);
                v += 2.0 / k * (tab[2 * at] * spec[2 * (k - 1)] +
                                tab[2 * at + 1] * spec[2 * (k - 1) + 1]);
            }
            lam[l] = v / n;
        }
    }
    for (int j = 0; j < n; j++) {
        const node_t *v = &nd[j];
        const double *u = v->dphi;
        double ct = cos(v->theta), s = sin(v->theta);
        /* dF/dphi (k) and dF/dphi' (i) for x, theta(2 pi) and L */
        double fx_p[2], fx_u[2], ft_p[2], ft_u[2], fl_p[2], fl_u[2];
        for (int i = 0; i < 2; i++) {
            fx_u[i] = v->w * (ct * v->A[0][0][i] - s * v->A[0][1][i]) + lam[j] * v->A[0][2][i];
            ft_u[i] = v->w * v->A[0][2][i];
            double gu = v->G[0][i][0] * u[0] + v->G[0][i][1] * u[1];
            fl_u[i] = v->q > 0 ? v->w * gu / v->q : 0;
        }
        for (int k = 0; k < 2; k++) {
            const double (*dA)[2] = v->A[1 + k];
            double dax = dA[0][0] * u[0] + dA[0][1] * u[1];
            double day = dA[1][0] * u[0] + dA[1][1] * u[1];
            double dat = dA[2][0] * u[0] + dA[2][1] * u[1];
            fx_p[k] = v->w * (ct * dax - s * day) + lam[j] * dat;
            ft_p[k] = v->w * dat;
            const double (*dG)[2] = v->G[1 + k];
            double udgu = u[0] * (dG[0][0] * u[0] + dG[0][1] * u[1]) +
                          u[1] * (dG[1][0] * u[0] + dG[1][1] * u[1]);
            fl_p[k] = v->q > 0 ? v->w * udgu / (2 * v->q) : 0;
        }
        /* phi = r c, phi' = r' c + r c_perp: coefficient m enters through B_m and B_m' */
        double ax = fx_p[0] * v->c[0] + fx_p[1] * v->c[1] + fx_u[0] * v->cp[0] + fx_u[1] * v->cp[1];
        double bx = fx_u[0] * v->c[0] + fx_u[1] * v->c[1];
        double at = ft_p[0] * v->c[0] + ft_p[1] * v->c[1] + ft_u[0] * v->cp[0] + ft_u[1] * v->cp[1];
        double bt = ft_u[0] * v->c[0] + ft_u[1] * v->c[1];
        double al = fl_p[0] * v->c[0] + fl_p[1] * v->c[1] + fl_u[0] * v->cp[0] + fl_u[1] * v->cp[1];
        double bl = fl_u[0] * v->c[0] + fl_u[1] * v->c[1];
        for (int m = 0; m < nc; m++) {
            double bm, dbm;
            basis_node(rep, m, j, n, tab, &bm, &dbm);
            out->dx[m] += ax * bm + bx * dbm;
            out->dtheta[m] += at * bm + bt * dbm;
            out->dlength[m] += al * bm + bl * dbm;
        }
    }
done:
    free(nd);
    free(lam);
    free(tab);
    free(spec);
    return st;
}

void gd_direct_req_default(gd_direct_req_t *req)
{
    memset(req, 0, sizeof *req);
    req->family = GD_DIRECT_SYMMETRIC;
    req->objective = GD_DIRECT_EFFICIENCY;
}

/* ---- NLopt ---- */

typedef struct {
    const gd_model_t *model;
    gd_direct_rep_t rep;
    const gd_direct_req_t *req;
    double sign;
    const gd_budget_t *budget;
    gd_status_t st;
    gd_error_t *err;
    nlopt_opt opt;
    long evals;
    /* the last evaluation, reused by the constraints at the same point */
    double last_c[GD_DIRECT_MAX_COEFFS];
    int have_last;
    gd_direct_eval_t last;
} opt_ctx_t;

static int eval_cached(opt_ctx_t *o, const double *c)
{
    int nc = gd_direct_ncoeffs(&o->rep);
    if (o->have_last && memcmp(c, o->last_c, (size_t)nc * sizeof *c) == 0)
        return 1;
    if (o->st != GD_OK)
        return 0;
    gd_status_t st = gd_budget_check(o->budget, "direct optimisation", o->err);
    if (st == GD_OK)
        st = gd_direct_eval(o->model, &o->rep, c, 1, &o->last, o->err);
    o->evals++;
    if (st != GD_OK) {
        o->st = st;
        o->have_last = 0;
        nlopt_force_stop(o->opt);
        return 0;
    }
    memcpy(o->last_c, c, (size_t)nc * sizeof *c);
    o->have_last = 1;
    return 1;
}

static double objective(unsigned n, const double *c, double *grad, void *data)
{
    opt_ctx_t *o = data;
    if (!eval_cached(o, c)) {
        if (grad)
            memset(grad, 0, n * sizeof *grad);
        return -HUGE_VAL;
    }
    const gd_direct_eval_t *e = &o->last;
    if (o->req->objective == GD_DIRECT_EFFICIENCY) {
        double f = o->sign * e->x / e->length;
        if (grad)
            for (unsigned m = 0; m < n; m++)
                grad[m] = o->sign * (e->dx[m] / e->length - e->x * e->dlength[m] /
                                                                (e->length * e->length));
        return f;
    }
    if (grad)
        for (unsigned m = 0; m < n; m++)
            grad[m] = o->sign * e->dx[m];
    return o->sign * e->x;
}

static double theta_constraint(unsigned n, const double *c, double *grad, void *data)
{
    opt_ctx_t *o = data;
    if (!eval_cached(o, c)) {
        if (grad)
            memset(grad, 0, n * sizeof *grad);
        return 0;
    }
    if (grad)
        memcpy(grad, o->last.dtheta, n * sizeof *grad);
    return o->last.theta;
}

static double length_constraint(unsigned n, const double *c, double *grad, void *data)
{
    opt_ctx_t *o = data;
    if (!eval_cached(o, c)) {
        if (grad)
            memset(grad, 0, n * sizeof *grad);
        return 0;
    }
    if (grad)
        memcpy(grad, o->last.dlength, n * sizeof *grad);
    return o->last.length - o->req->max_length;
}

/* |phi_j(psi_i)| <= b at every node: 4 n rows (+phi1, -phi1, +phi2, -phi2). */
static void bound_constraint(unsigned m, double *result, unsigned n, const double *c, double *grad,
                             void *data)
{
    opt_ctx_t *o = data;
    int nodes = (int)(m / 4);
    for (int i = 0; i < nodes; i++) {
        double psi = 2 * M_PI * i / nodes, phi[2], d[2], cc[2], cp[2];
        gd_direct_shape(&o->rep, c, psi, phi, d);
        frame_at(psi, cc, cp);
        for (int k = 0; k < 2; k++)
            for (int sgn = 0; sgn < 2; sgn++) {
                double s = sgn ? -1 : 1;
                unsigned row = (unsigned)(4 * i + 2 * k + sgn);
                result[row] = s * phi[k] - o->req->bound;
                if (grad)
                    for (unsigned q = 0; q < n; q++) {
                        double b, db;
                        basis(&o->rep, (int)q, psi, &b, &db);
                        grad[row * n + q] = s * b * cc[k];
                    }
            }
    }
}

/* One SLSQP run at a fixed representation, from (and into) coeffs. */
static gd_status_t run_once(const gd_model_t *model, const gd_direct_req_t *req,
                            const gd_direct_rep_t *rep, double sign, const gd_budget_t *budget,
                            double *coeffs, double *fval, int *code, long *evals, gd_error_t *err)
{
    int nc = gd_direct_ncoeffs(rep);
    opt_ctx_t o = {.model = model, .rep = *rep, .req = req, .sign = sign, .budget = budget,
                   .st = GD_OK, .err = err};
    o.opt = nlopt_create(NLOPT_LD_SLSQP, (unsigned)nc);
    if (!o.opt)
        return gd_error_set(err, GD_ENOMEM, NULL, "out of memory (NLopt)");
    double lb[GD_DIRECT_MAX_COEFFS], ub[GD_DIRECT_MAX_COEFFS];
    for (int m = 0; m < nc; m++) {
        lb[m] = -GD_DIRECT_MAX_ABS;
        ub[m] = GD_DIRECT_MAX_ABS;
    }
    lb[0] = 1e-3; /* a loop about the origin */
    nlopt_set_lower_bounds(o.opt, lb);
    nlopt_set_upper_bounds(o.opt, ub);
    nlopt_set_max_objective(o.opt, objective, &o);
    if (rep->family == GD_DIRECT_GENERAL)
        nlopt_add_equality_constraint(o.opt, theta_constraint, &o, 1e-13);
    if (req->objective == GD_DIRECT_MAX_X_LENGTH)
        nlopt_add_inequality_constraint(o.opt, length_constraint, &o, 1e-13);
    int nbound_nodes = rep->nodes; /* the objective's own nodes */
    if (req->bound > 0)
        nlopt_add_inequality_mconstraint(o.opt, (unsigned)(4 * nbound_nodes), bound_constraint,
                                         &o, NULL);
    nlopt_set_xtol_rel(o.opt, 1e-12);
    nlopt_set_ftol_rel(o.opt, 1e-15);
    nlopt_set_maxeval(o.opt, GD_DIRECT_MAX_EVALS);
    double f = 0;
    nlopt_result r = nlopt_optimize(o.opt, coeffs, &f);
    nlopt_destroy(o.opt);
    *evals += o.evals;
    *code = (int)r;
    *fval = f;
    if (o.st != GD_OK)
        return o.st;
    if (r < 0 && r != NLOPT_ROUNDOFF_LIMITED)
        return gd_error_set(err, GD_ENOCONV, "coefficients", "NLopt SLSQP failed (code %d)", (int)r);
    return GD_OK;
}

static void finish(const gd_model_t *model, gd_direct_result_t *res, gd_error_t *err)
{
    (void)model;
    (void)err;
    double phi[2], d[2];
    gd_direct_shape(&res->rep, res->coeffs, 0, phi, d);
    res->phi1_0 = phi[0];
    res->efficiency = fabs(res->eval.x) / res->eval.length;
    res->sign = res->eval.x >= 0 ? 1 : -1;
    res->max_abs_phi = 0;
    for (int i = 0; i < res->rep.nodes; i++) {
        gd_direct_shape(&res->rep, res->coeffs, 2 * M_PI * i / res->rep.nodes, phi, d);
        res->max_abs_phi = fmax(res->max_abs_phi, fmax(fabs(phi[0]), fabs(phi[1])));
    }
}

gd_status_t gd_direct_optimise(const gd_model_t *model, const gd_direct_req_t *req,
                               const gd_budget_t *budget, gd_direct_result_t *res,
                               gd_error_t *err)
{
    memset(res, 0, sizeof *res);
    int nodes = req->nodes > 0 ? req->nodes : GD_DIRECT_NODES_DEFAULT;
    int kmax = req->max_harmonics > 0 ? req->max_harmonics : GD_DIRECT_MAX_HARMONICS;
    if (kmax > GD_DIRECT_MAX_HARMONICS || req->harmonics > GD_DIRECT_MAX_HARMONICS ||
        req->harmonics < 0)
        return gd_error_set(err, GD_EINVAL, "harmonics", "at most %d harmonics",
                            GD_DIRECT_MAX_HARMONICS);
    if (req->objective == GD_DIRECT_MAX_X_LENGTH && !(req->max_length > 0))
        return gd_error_set(err, GD_EINVAL, "max_length", "max_length must be > 0");
    gd_direct_rep_t rep = {.family = req->family, .nodes = nodes};
    /* symmetric coefficients to start from */
    double sym[GD_DIRECT_MAX_COEFFS] = {0};
    int nsym = 1;
    sym[0] = req->start_radius > 0 ? req->start_radius : 1.0;
    if (req->bound > 0 && sym[0] > 0.9 * req->bound * M_SQRT2 && !req->start)
        sym[0] = 0.9 * req->bound;
    if (req->start && req->nstart > 0) {
        nsym = req->nstart < GD_DIRECT_MAX_HARMONICS ? req->nstart : GD_DIRECT_MAX_HARMONICS;
        memcpy(sym, req->start, (size_t)nsym * sizeof *sym);
    }
    double sign = req->sign;
    if (sign == 0) {
        gd_direct_rep_t r1 = {.family = GD_DIRECT_SYMMETRIC, .harmonics = nsym, .nodes = nodes};
        gd_direct_eval_t e;
        gd_status_t st = gd_direct_eval(model, &r1, sym, 0, &e, err);
        if (st != GD_OK)
            return st;
        sign = e.x >= 0 ? 1 : -1;
    }
    int k0 = req->harmonics > 0 ? req->harmonics : 1;
    int k1 = req->harmonics > 0 ? req->harmonics : kmax;
    if (rep.family == GD_DIRECT_SYMMETRIC && req->harmonics == 0 && req->start)
        k0 = nsym;
    double prev_f = NAN, prev_phi = NAN;
    int prev_k = 0;
    double coeffs[GD_DIRECT_MAX_COEFFS];
    /* refinement schedule: the start's count, then GD_DIRECT_FIRST_HARMONICS
     * and steps of GD_DIRECT_HARMONIC_STEP (one harmonic at a time converges
     * no better and costs a run each) */
    for (int k = k0; k <= k1;
         k = (k < GD_DIRECT_FIRST_HARMONICS ? GD_DIRECT_FIRST_HARMONICS : k + GD_DIRECT_HARMONIC_STEP)) {
        if (k > k1)
            break;
        rep.harmonics = k;
        int nc = gd_direct_ncoeffs(&rep);
        memset(coeffs, 0, sizeof coeffs);
        if (k == k0) {
            /* from the symmetric start: cos(2 m psi) is the general family's coefficient 2 (2m) - 1 */
            for (int m = 0; m < nsym; m++) {
                int at = rep.family == GD_DIRECT_SYMMETRIC ? m : (m == 0 ? 0 : 4 * m - 1);
                if (at < nc)
                    coeffs[at] = sym[m];
            }
        } else {
            memcpy(coeffs, res->coeffs, sizeof coeffs);
        }
        double f = NAN;
        int code = 0;
        gd_budget_t quiet = gd_budget_quiet(budget);
        gd_status_t st = run_once(model, req, &rep, sign, &quiet, coeffs, &f, &code,
                                  &res->evaluations, err);
        if (st != GD_OK)
            return st;
        res->rep = rep;
        memcpy(res->coeffs, coeffs, sizeof coeffs);
        res->nlopt_result = code;
        res->harmonics = k;
        res->harmonics_needed = k;
        if (res->nhistory < GD_DIRECT_MAX_HARMONICS + 1) {
            res->history_harmonics[res->nhistory] = k;
            res->history[res->nhistory++] = f;
        }
        double phi[2], d[2];
        gd_direct_shape(&rep, coeffs, 0, phi, d);
        gd_budget_progress(budget, (double)(k - k0 + 1) / (k1 - k0 + 1), "direct");
        if (k > k0 && fabs(f - prev_f) <= GD_DIRECT_EFF_TOL * fabs(f) &&
            fabs(phi[0] - prev_phi) <= GD_DIRECT_PHI_TOL) {
            res->harmonics_needed = prev_k;
            break;
        }
        prev_f = f;
        prev_phi = phi[0];
        prev_k = k;
    }
    gd_status_t st = gd_direct_eval(model, &res->rep, res->coeffs, 1, &res->eval, err);
    if (st != GD_OK)
        return st;
    finish(model, res, err);
    return GD_OK;
}

/* ---- checks and comparisons ---- */

static gd_direct_rep_t general_of(const gd_direct_result_t *opt, int k, const double *sym,
                                  double *c)
{
    gd_direct_rep_t rep = {.family = GD_DIRECT_GENERAL, .harmonics = k, .nodes = opt->rep.nodes};
    memset(c, 0, GD_DIRECT_MAX_COEFFS * sizeof *c);
    for (int m = 0; m < opt->rep.harmonics; m++) {
        int at = m == 0 ? 0 : 4 * m - 1; /* cos(2 m psi) */
        if (at < gd_direct_ncoeffs(&rep))
            c[at] = sym[m];
    }
    return rep;
}

/* max |phi_j| over 4 n points of the loop <= level (level <= 0: no bound) */
static int within_bound(const gd_direct_rep_t *rep, const double *c, double level)
{
    if (!(level > 0))
        return 1;
    int n = 4 * rep->nodes;
    for (int i = 0; i < n; i++) {
        double phi[2], d[2];
        gd_direct_shape(rep, c, 2 * M_PI * i / n, phi, d);
        if (fabs(phi[0]) > level || fabs(phi[1]) > level)
            return 0;
    }
    return 1;
}

gd_status_t gd_direct_local_check(const gd_model_t *model, const gd_direct_result_t *opt,
                                  double bound, const gd_budget_t *budget,
                                  gd_direct_check_t *out, gd_error_t *err)
{
    memset(out, 0, sizeof *out);
    /* a perturbation is feasible when it stays within the bound as well as
     * the optimum does (whose Fourier loop may exceed it between nodes) */
    double bound_level = 0;
    if (bound > 0) {
        double worst = 0;
        int n = 4 * opt->rep.nodes;
        for (int i = 0; i < n; i++) {
            double phi[2], d[2];
            gd_direct_shape(&opt->rep, opt->coeffs, 2 * M_PI * i / n, phi, d);
            worst = fmax(worst, fmax(fabs(phi[0]), fabs(phi[1])));
        }
        bound_level = fmax(bound, worst);
    }
    double e0 = opt->efficiency;
    /* rounding of x / L at the optimum, the objective being spectrally exact */
    out->tolerance = 1e-12 * (1 + e0);
    out->max_d_efficiency = -INFINITY;
    gd_direct_eval_t ev;
    gd_status_t st;
    /* symmetric */
    for (int m = 1; m <= 4; m++)
        for (int sgn = 0; sgn < 2; sgn++) {
            if ((st = gd_budget_check(budget, "local check", err)) != GD_OK)
                return st;
            gd_direct_rep_t rep = opt->rep;
            if (rep.harmonics < m + 1)
                rep.harmonics = m + 1;
            double c[GD_DIRECT_MAX_COEFFS] = {0};
            memcpy(c, opt->coeffs, (size_t)gd_direct_ncoeffs(&opt->rep) * sizeof *c);
            double eps = (sgn ? -1 : 1) * GD_DIRECT_PERTURB_EPS;
            c[m] += eps * opt->coeffs[0];
            if ((st = gd_direct_eval(model, &rep, c, 0, &ev, err)) != GD_OK)
                return st;
            gd_direct_perturb_t *p = &out->p[out->nperturb++];
            p->symmetric = 1;
            p->mode = m;
            p->eps = eps;
            p->feasible = within_bound(&rep, c, bound_level);
            p->theta = ev.theta;
            p->d_efficiency = fabs(ev.x) / ev.length - e0;
        }
    /* asymmetric, zero net rotation */
    double base[GD_DIRECT_MAX_COEFFS];
    int kgen = 2 * opt->rep.harmonics;
    if (kgen > GD_DIRECT_MAX_HARMONICS)
        kgen = GD_DIRECT_MAX_HARMONICS;
    gd_direct_rep_t grep = general_of(opt, kgen, opt->coeffs, base);
    if ((st = gd_direct_eval(model, &grep, base, 0, &ev, err)) != GD_OK)
        return st;
    double eg = fabs(ev.x) / ev.length; /* the same loop in the general family's sums */
    static const int modes[4][2] = {{1, 0}, {1, 1}, {3, 0}, {3, 1}};
    for (int i = 0; i < 4; i++) {
        if ((st = gd_budget_check(budget, "local check", err)) != GD_OK)
            return st;
        double c[GD_DIRECT_MAX_COEFFS];
        memcpy(c, base, sizeof c);
        int k = modes[i][0], sine = modes[i][1];
        int at = sine ? 2 * k : 2 * k - 1;
        c[at] += GD_DIRECT_PERTURB_EPS * base[0];
        for (int it = 0; it < 8; it++) {
            if ((st = gd_direct_eval(model, &grep, c, 1, &ev, err)) != GD_OK)
                return st;
            if (fabs(ev.theta) < 1e-15)
                break;
            /* the least change of the other coefficients that removes theta */
            double nn = 0;
            for (int m = 0; m < gd_direct_ncoeffs(&grep); m++)
                if (m != at)
                    nn += ev.dtheta[m] * ev.dtheta[m];
            if (!(nn > 0))
                break;
            for (int m = 0; m < gd_direct_ncoeffs(&grep); m++)
                if (m != at)
                    c[m] -= ev.theta * ev.dtheta[m] / nn;
        }
        if ((st = gd_direct_eval(model, &grep, c, 0, &ev, err)) != GD_OK)
            return st;
        gd_direct_perturb_t *p = &out->p[out->nperturb++];
        p->symmetric = 0;
        p->feasible = within_bound(&grep, c, bound_level);
        p->mode = k;
        p->sine = sine;
        p->eps = GD_DIRECT_PERTURB_EPS;
        p->theta = ev.theta;
        p->d_efficiency = fabs(ev.x) / ev.length - eg;
    }
    out->passed = 1;
    for (int i = 0; i < out->nperturb; i++) {
        if (!out->p[i].feasible)
            continue;
        out->nfeasible++;
        out->max_d_efficiency = fmax(out->max_d_efficiency, out->p[i].d_efficiency);
        if (out->p[i].d_efficiency > out->tolerance)
            out->passed = 0;
    }
    out->checked = out->nfeasible > 0;
    out->passed = out->passed && out->checked;
    return GD_OK;
}

gd_status_t gd_direct_asymmetric(const gd_model_t *model, const gd_direct_result_t *sym,
                                 int harmonics, const gd_budget_t *budget,
                                 gd_direct_result_t *out, gd_error_t *err)
{
    memset(out, 0, sizeof *out);
    gd_direct_req_t req;
    gd_direct_req_default(&req);
    req.family = GD_DIRECT_GENERAL;
    req.sign = sym->sign;
    double c[GD_DIRECT_MAX_COEFFS];
    gd_direct_rep_t rep = general_of(sym, harmonics, sym->coeffs, c);
    /* a small asymmetric kick, so the optimiser does not start on the symmetric subspace */
    c[2] += 1e-3 * c[0];
    int code = 0;
    double f = 0;
    gd_budget_t quiet = gd_budget_quiet(budget);
    gd_status_t st = run_once(model, &req, &rep, sym->sign, &quiet, c, &f, &code,
                              &out->evaluations, err);
    if (st != GD_OK)
        return st;
    out->rep = rep;
    memcpy(out->coeffs, c, sizeof c);
    out->harmonics = out->harmonics_needed = harmonics;
    out->nlopt_result = code;
    if ((st = gd_direct_eval(model, &rep, c, 1, &out->eval, err)) != GD_OK)
        return st;
    finish(model, out, err);
    return GD_OK;
}

static gd_status_t square_efficiency(const gd_model_t *model, double h, const gd_budget_t *budget,
                                     double *eff, gd_error_t *err)
{
    gd_gait_t g;
    memset(&g, 0, sizeof g);
    double center[2] = {0, 0};
    gd_status_t st = gd_gait_square(&g, h, center, GD_DIR_CCW, err);
    gd_costs_t c;
    if (st == GD_OK)
        st = gd_costs_of_gait(model, NULL, &g, NULL, NULL, 1.0, 0, NULL, budget, &c, err);
    gd_gait_free(&g);
    if (st == GD_OK)
        *eff = c.efficiency;
    return st;
}

gd_status_t gd_direct_best_square(const gd_model_t *model, double direction_sign,
                                  const gd_budget_t *budget, double *half_width,
                                  double *efficiency, gd_error_t *err)
{
    (void)direction_sign; /* |x| / L does not depend on the direction */
    double lo = GD_DIRECT_SQUARE_MIN, hi = GD_DIRECT_SQUARE_MAX;
    const double r = 0.61803398874989484820;
    double a = hi - r * (hi - lo), b = lo + r * (hi - lo), fa, fb;
    gd_budget_t quiet = gd_budget_quiet(budget);
    gd_status_t st = square_efficiency(model, a, &quiet, &fa, err);
    if (st == GD_OK)
        st = square_efficiency(model, b, &quiet, &fb, err);
    for (int it = 0; st == GD_OK && it < GD_DIRECT_SQUARE_ITER; it++) {
        if (fa > fb) {
            hi = b;
            b = a;
            fb = fa;
            a = hi - r * (hi - lo);
            st = square_efficiency(model, a, &quiet, &fa, err);
        } else {
            lo = a;
            a = b;
            fa = fb;
            b = lo + r * (hi - lo);
            st = square_efficiency(model, b, &quiet, &fb, err);
        }
    }
    if (st != GD_OK)
        return st;
    *half_width = fa > fb ? a : b;
    *efficiency = fmax(fa, fb);
    return GD_OK;
}
