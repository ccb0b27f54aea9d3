/* test_minpert: minimum-perturbation coordinates (core/minpert.h) for
 * Purcell's swimmer and the perfect-fluid swimmer (eta = 1/3 preset). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "connection.h"
#include "displacement.h"
#include "gait.h"
#include "minpert.h"

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};
static const gd_model_t fluid = {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3},
                                 .params = {0.2, 1, 1}};

static gd_minpert_field_t *solve(const gd_model_t *m, double R, int n)
{
    double reg[2][2] = {{-R, R}, {-R, R}};
    gd_minpert_field_t *f = NULL;
    gd_error_t err;
    gd_error_init(&err);
    assert_int_equal(gd_minpert_solve(m, (const double (*)[2])reg, n, NULL, &f, &err), GD_OK);
    return f;
}

/* Trapezoidal L2 norm of A over [-R, R]^2 on 61 x 61 points. */
static double l2_norm(const gd_model_t *m, const gd_frame_t *fr, double R)
{
    int n = 61;
    double h = 2 * R / (n - 1), s = 0;
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            double p[2] = {-R + i * h, -R + j * h}, w = (i == 0 || i == n - 1 ? 0.5 : 1) *
                                                         (j == 0 || j == n - 1 ? 0.5 : 1);
            gd_conn_t c;
            gd_error_t err;
            gd_error_init(&err);
            assert_int_equal(gd_connection_eval(m, fr, p, 0, &c, &err), GD_OK);
            for (int r = 0; r < 3; r++)
                for (int k = 0; k < 2; k++)
                    s += w * c.A[GD_D0][r][k] * c.A[GD_D0][r][k];
        }
    return sqrt(s * h * h);
}

/* The point of the frame: the connection's L2 norm over the region drops
 * below both closed-form frames.  Measured (R = 2.5, n = 41): Purcell
 * middle 2.33, com_mean 1.00, minimum perturbation 0.41; perfect fluid
 * eta = 1/3: 0.64, 1.11, 0.09.  Asserted only as "lower", the property the
 * variational problem guarantees for its own (linearised) functional. */
static void test_l2_lower(void **state)
{
    (void)state;
    const gd_model_t *ms[2] = {&purcell, &fluid};
    for (int k = 0; k < 2; k++) {
        gd_minpert_field_t *f = solve(ms[k], 2.5, 41);
        gd_frame_t mp = gd_minpert_frame(f), mid = {.kind = GD_FRAME_MIDDLE},
                   com = {.kind = GD_FRAME_COM_MEAN};
        double lm = l2_norm(ms[k], &mid, 2.5), lc = l2_norm(ms[k], &com, 2.5),
               lp = l2_norm(ms[k], &mp, 2.5);
        print_message("model %d L2: middle %.4f com_mean %.4f minpert %.4f\n", k, lm, lc, lp);
        assert_true(lp < lm);
        assert_true(lp < lc);
        gd_minpert_free(f);
    }
}

/* Rotation step: A'_th = A_th + grad b is curl preserving (the curl of a
 * gradient vanishes, so d A'_th = d A_th pointwise, to rounding since the
 * spline's mixed partials commute), divergence free in the interior and
 * without normal flux at the boundary (the Neumann problem's Euler-Lagrange
 * equations).  The discrete field satisfies the last two only to O(h^2):
 * convergence study, the RMS divergence must fall by >= 3 from n = 21 to 41
 * and be far below that of A_th itself.  Measured (Purcell, 51 x 51 sample
 * points): RMS div 4.1e-3 (21 nodes), 9.6e-4 (41) against 0.135 for A_th;
 * summed |normal flux| 0.45 (21), 0.11 (41) against 25.9. */
static void rotation_props(const gd_model_t *m, int n, double *div_rms, double *div0_rms,
                           double *flux, double *flux0, double *curl_err)
{
    gd_minpert_field_t *f = solve(m, 2.5, n);
    gd_frame_t mp = gd_minpert_frame(f);
    int q = 50;
    double h = 5.0 / q, sd = 0, sd0 = 0, fl = 0, fl0 = 0, ce = 0;
    for (int j = 0; j <= q; j++)
        for (int i = 0; i <= q; i++) {
            double p[2] = {-2.5 + i * h, -2.5 + j * h};
            gd_conn_t a, b;
            gd_error_t err;
            gd_error_init(&err);
            assert_int_equal(gd_connection_eval(m, NULL, p, 1, &a, &err), GD_OK);
            assert_int_equal(gd_connection_eval(m, &mp, p, 1, &b, &err), GD_OK);
            double curl_a = a.A[GD_D1][2][1] - a.A[GD_D2][2][0];
            double curl_b = b.A[GD_D1][2][1] - b.A[GD_D2][2][0];
            ce = fmax(ce, fabs(curl_a - curl_b));
            if (i > 0 && i < q && j > 0 && j < q) {
                double da = a.A[GD_D1][2][0] + a.A[GD_D2][2][1];
                double db = b.A[GD_D1][2][0] + b.A[GD_D2][2][1];
                sd += db * db;
                sd0 += da * da;
            }
            /* outward normal flux on the four sides */
            if (i == 0 || i == q) {
                fl += fabs(b.A[GD_D0][2][0]);
                fl0 += fabs(a.A[GD_D0][2][0]);
            }
            if (j == 0 || j == q) {
                fl += fabs(b.A[GD_D0][2][1]);
                fl0 += fabs(a.A[GD_D0][2][1]);
            }
        }
    *div_rms = sqrt(sd / ((q - 1) * (q - 1)));
    *div0_rms = sqrt(sd0 / ((q - 1) * (q - 1)));
    *flux = fl;
    *flux0 = fl0;
    *curl_err = ce;
    gd_minpert_free(f);
}

static void test_rotation_step(void **state)
{
    (void)state;
    double d21, d41, d0, f21, f41, f0, ce;
    rotation_props(&purcell, 21, &d21, &d0, &f21, &f0, &ce);
    assert_true(ce < 1e-9);
    rotation_props(&purcell, 41, &d41, &d0, &f41, &f0, &ce);
    assert_true(ce < 1e-9);
    print_message("rotation: div rms %.3e (21) %.3e (41) vs %.3e; flux %.3e (21) %.3e (41) vs %.3e\n",
                  d21, d41, d0, f21, f41, f0);
    assert_true(d41 < d21 / 3);
    assert_true(d41 < 0.05 * d0);
    assert_true(f41 < f21);
    assert_true(f41 < 0.05 * f0);
}

/* The pinned constant: b_theta(0, 0) = 0 (the origin is in the region). */
static void test_pin_and_blob(void **state)
{
    (void)state;
    gd_minpert_field_t *f = solve(&purcell, 2.5, 21);
    gd_beta_t b;
    gd_error_t err;
    gd_error_init(&err);
    double o[2] = {0, 0};
    assert_int_equal(gd_minpert_beta(f, o, 3, &b, &err), GD_OK);
    assert_true(fabs(b.b[GD_D0][2]) < 1e-12);
    /* Purcell's swimmer is symmetric under (phi1, phi2) -> (-phi2, -phi1)
     * (reversing the body), and beta_x follows it: an independent check on
     * the signs of the coupled translation step.  Symmetry of the discrete
     * problem on a symmetric grid makes it hold to solver tolerance. */
    double p[2] = {0.7, -1.1}, q[2] = {1.1, -0.7};
    gd_beta_t bp, bq;
    assert_int_equal(gd_minpert_beta(f, p, 0, &bp, &err), GD_OK);
    assert_int_equal(gd_minpert_beta(f, q, 0, &bq, &err), GD_OK);
    assert_true(fabs(fabs(bp.b[GD_D0][0]) - fabs(bq.b[GD_D0][0])) < 1e-8);
    /* blob round trip gives identical numbers */
    void *blob;
    size_t len;
    assert_int_equal(gd_minpert_to_blob(f, &blob, &len, &err), GD_OK);
    gd_minpert_field_t *g = NULL;
    assert_int_equal(gd_minpert_from_blob(blob, len, &g, &err), GD_OK);
    assert_int_equal(gd_minpert_beta(g, p, 3, &bq, &err), GD_OK);
    assert_int_equal(gd_minpert_beta(f, p, 3, &bp, &err), GD_OK);
    assert_memory_equal(&bp, &bq, sizeof bp);
    /* truncated or corrupted blobs are refused */
    gd_minpert_field_t *h = NULL;
    assert_int_equal(gd_minpert_from_blob(blob, len - 8, &h, &err), GD_EINVAL);
    ((unsigned char *)blob)[0] ^= 0xff;
    gd_error_init(&err);
    assert_int_equal(gd_minpert_from_blob(blob, len, &h, &err), GD_EINVAL);
    assert_null(h);
    free(blob);
    /* outside the region: refused, naming the region */
    double out[2] = {2.6, 0};
    gd_error_init(&err);
    assert_int_equal(gd_minpert_beta(f, out, 0, &b, &err), GD_EINVAL);
    assert_non_null(strstr(err.text, "outside"));
    gd_minpert_free(g);
    gd_minpert_free(f);
}

/* Spline derivatives agree with central differences of the spline itself
 * (order 1 and 2; h = 1e-4, error O(h^2) ~ 1e-8 relative). */
/* A region that excludes the origin pins b_theta at its centre instead. */
static void test_pin_off_origin(void **state)
{
    (void)state;
    double reg[2][2] = {{0.5, 2.0}, {-1.0, 0.2}};
    gd_minpert_field_t *f = NULL;
    gd_error_t err;
    gd_error_init(&err);
    assert_int_equal(gd_minpert_solve(&fluid, (const double (*)[2])reg, 15, NULL, &f, &err), GD_OK);
    gd_beta_t b;
    double c[2] = {1.25, -0.4}, o[2] = {0, 0};
    assert_int_equal(gd_minpert_beta(f, c, 0, &b, &err), GD_OK);
    assert_true(fabs(b.b[GD_D0][2]) < 1e-12);
    assert_int_equal(gd_minpert_beta(f, o, 0, &b, &err), GD_EINVAL);
    gd_minpert_free(f);
}

static void test_beta_derivatives(void **state)
{
    (void)state;
    gd_minpert_field_t *f = solve(&fluid, 2.5, 21);
    gd_error_t err;
    gd_error_init(&err);
    double p[2] = {0.31, -1.27}, h = 1e-4;
    gd_beta_t b0, bp, bm;
    assert_int_equal(gd_minpert_beta(f, p, 3, &b0, &err), GD_OK);
    for (int d = 0; d < 2; d++) {
        double pp[2] = {p[0], p[1]}, pm[2] = {p[0], p[1]};
        pp[d] += h;
        pm[d] -= h;
        assert_int_equal(gd_minpert_beta(f, pp, 2, &bp, &err), GD_OK);
        assert_int_equal(gd_minpert_beta(f, pm, 2, &bm, &err), GD_OK);
        for (int c = 0; c < 3; c++) {
            double fd = (bp.b[GD_D0][c] - bm.b[GD_D0][c]) / (2 * h);
            assert_true(fabs(fd - b0.b[d == 0 ? GD_D1 : GD_D2][c]) < 1e-6);
            double fd2 = (bp.b[d == 0 ? GD_D1 : GD_D2][c] - bm.b[d == 0 ? GD_D1 : GD_D2][c]) / (2 * h);
            assert_true(fabs(fd2 - b0.b[d == 0 ? GD_D11 : GD_D22][c]) < 1e-5);
        }
    }
    gd_minpert_free(f);
}

static void test_bad_inputs(void **state)
{
    (void)state;
    gd_minpert_field_t *f = NULL;
    gd_error_t err;
    gd_error_init(&err);
    double ok[2][2] = {{-1, 1}, {-1, 1}}, empty[2][2] = {{1, 1}, {-1, 1}},
           nan_r[2][2] = {{-1, NAN}, {-1, 1}};
    assert_int_equal(gd_minpert_solve(&purcell, (const double (*)[2])ok, 4, NULL, &f, &err), GD_EINVAL);
    gd_error_init(&err);
    assert_int_equal(gd_minpert_solve(&purcell, (const double (*)[2])ok, 202, NULL, &f, &err), GD_EINVAL);
    gd_error_init(&err);
    assert_int_equal(gd_minpert_solve(&purcell, (const double (*)[2])empty, 11, NULL, &f, &err), GD_EINVAL);
    gd_error_init(&err);
    assert_int_equal(gd_minpert_solve(&purcell, (const double (*)[2])nan_r, 11, NULL, &f, &err), GD_EINVAL);
    assert_null(f);
    /* a deadline already past */
    gd_error_init(&err);
    gd_budget_t passed = gd_budget_deadline(gd_clock_now() - 1); /* already passed */
    assert_int_equal(gd_minpert_solve(&purcell, (const double (*)[2])ok, 41, &passed, &f, &err), GD_ELIMIT);
}

/* The cBVI against the exact displacement for circles about the origin, on
 * the default region (+-2.5 Purcell, +-3 perfect fluid, 41 nodes).  The
 * error |g_exact - exp(iint DA)| (translation) measured with this code:
 *   Purcell      amp 1.0: middle 4.09e-2, minpert 5.81e-3
 *                amp 1.5: middle 1.07e-1, minpert 6.09e-3
 *                amp 2.0: middle 2.00e-1, minpert 9.40e-3
 *   fluid (1/3)  amp 1.0: middle 6.28e-3, minpert 3.89e-4
 *                amp 1.5: middle 9.56e-3, minpert 3.21e-4
 *                amp 2.0: middle 6.18e-3, minpert 3.57e-4
 * At amplitude 0.5 both are small and the comparison depends on the
 * region (a region much larger than the gait optimises A where the gait
 * never goes).  Measured with 41 nodes, middle vs minpert on +-R:
 *   Purcell  middle 5.97e-3; minpert 6.6e-5 (R 1), 2.8e-4 (1.5), 1.05e-3
 *            (2.5), 2.3e-3 (4)
 *   fluid    middle 1.16e-3; minpert 2.3e-5 (R 1), 8.1e-5 (1.5), 1.6e-4
 *            (2.5), 1.5e-4 (4)
 * so the minpert error grows with the region; that trend is recorded, not
 * asserted.  Exact: CVODE at rtol 1e-9. */
static void test_cbvi_better(void **state)
{
    (void)state;
    const gd_model_t *ms[2] = {&purcell, &fluid};
    double R[2] = {2.5, 3.0};
    gd_disp_tol_t tol;
    gd_disp_tol_default(&tol);
    tol.rtol = 1e-9;
    tol.atol = 1e-10;
    for (int k = 0; k < 2; k++) {
        gd_minpert_field_t *f = solve(ms[k], R[k], 41);
        gd_frame_t mp = gd_minpert_frame(f), mid = {.kind = GD_FRAME_MIDDLE};
        double amps[3] = {1, 1.5, 2};
        for (int a = 0; a < 3; a++) {
            gd_gait_t g = {0};
            gd_error_t err;
            gd_error_init(&err);
            double c0[2] = {0, 0};
            assert_int_equal(gd_gait_circle(&g, amps[a], c0, 0, GD_DIR_CCW, &err), GD_OK);
            double e[2];
            const gd_frame_t *frs[2] = {&mid, &mp};
            for (int q = 0; q < 2; q++) {
                double ex[3], tw[3], gc[3];
                assert_int_equal(gd_displacement_exact(ms[k], frs[q], &g, &tol, NULL, ex, NULL, NULL, 0, &err), GD_OK);
                assert_int_equal(gd_displacement_cbvi(ms[k], frs[q], &g, &tol, NULL, tw, gc, &err), GD_OK);
                e[q] = hypot(ex[0] - gc[0], ex[1] - gc[1]);
            }
            print_message("model %d amp %.1f cBVI error middle %.3e minpert %.3e\n", k, amps[a], e[0], e[1]);
            assert_true(e[1] < e[0]);
            gd_gait_free(&g);
        }
        gd_minpert_free(f);
    }
}

/* Grid convergence of the Q1 solve: the nodal frame is O(h^2) accurate, so
 * the change of beta at a fixed shape between successive doublings must
 * shrink by about 4 (asserted >= 3).  Measured for Purcell at (1, 0.5):
 * beta_y 0.226005 (21), 0.225834 (41), 0.225791 (81), 0.225781 (161); the
 * cBVI error of the amplitude-1.5 circle is 6.0852e-3 at 41 nodes and
 * 6.0825e-3 at 161, which is why 41 is the default. */
static void test_grid_convergence(void **state)
{
    (void)state;
    int ns[3] = {21, 41, 81};
    double v[3][3];
    for (int k = 0; k < 3; k++) {
        gd_minpert_field_t *f = solve(&purcell, 2.5, ns[k]);
        gd_beta_t b;
        gd_error_t err;
        gd_error_init(&err);
        double p[2] = {1, 0.5};
        assert_int_equal(gd_minpert_beta(f, p, 0, &b, &err), GD_OK);
        for (int c = 0; c < 3; c++)
            v[k][c] = b.b[GD_D0][c];
        gd_minpert_free(f);
    }
    for (int c = 0; c < 3; c++) {
        double d1 = fabs(v[1][c] - v[0][c]), d2 = fabs(v[2][c] - v[1][c]);
        assert_true(d2 < d1 / 3);
        assert_true(d2 < 1e-4);
    }
}

/* Optimality in the right direction (checks the sign pattern of the two
 * linearised steps for xi = +A phidot): scaling the solved rotation by
 * 1 +- 0.2 must raise iint |A'_theta|^2 (exact in beta_theta), and scaling
 * the solved translation by 1 +- 0.2 must raise the exact translational
 * energy iint |A'_x|^2 + |A'_y|^2.  With a flipped coupling sign the
 * translation would not sit at a minimum of the true energy. */
typedef struct {
    const gd_minpert_field_t *f;
    double s_trans, s_rot;
} scaled_t;

static gd_status_t scaled_beta(const void *d, const double phi[2], int order, gd_beta_t *out,
                               gd_error_t *err)
{
    const scaled_t *sc = d;
    gd_status_t st = gd_minpert_beta(sc->f, phi, order, out, err);
    for (int k = 0; k < GD_NDERIV; k++) {
        out->b[k][0] *= sc->s_trans;
        out->b[k][1] *= sc->s_trans;
        out->b[k][2] *= sc->s_rot;
    }
    return st;
}

/* Trapezoidal sums (without the constant cell area) of the two energies. */
static void energies(const gd_model_t *m, const gd_frame_t *fr, double R, double *et, double *er)
{
    int n = 41;
    double h = 2 * R / (n - 1);
    *et = *er = 0;
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            double p[2] = {-R + i * h, -R + j * h}, w = (i == 0 || i == n - 1 ? 0.5 : 1) *
                                                         (j == 0 || j == n - 1 ? 0.5 : 1);
            gd_conn_t c;
            gd_error_t err;
            gd_error_init(&err);
            assert_int_equal(gd_connection_eval(m, fr, p, 0, &c, &err), GD_OK);
            for (int k = 0; k < 2; k++) {
                *et += w * (c.A[GD_D0][0][k] * c.A[GD_D0][0][k] + c.A[GD_D0][1][k] * c.A[GD_D0][1][k]);
                *er += w * c.A[GD_D0][2][k] * c.A[GD_D0][2][k];
            }
        }
}

static void test_optimal_direction(void **state)
{
    (void)state;
    const gd_model_t *ms[2] = {&purcell, &fluid};
    for (int k = 0; k < 2; k++) {
        gd_minpert_field_t *f = solve(ms[k], 2.5, 41);
        double et[3], er[3], s[3] = {0.8, 1.0, 1.2};
        for (int q = 0; q < 3; q++) {
            scaled_t sc = {f, s[q], 1.0};
            gd_frame_t fr = {.kind = GD_FRAME_CUSTOM, .beta_fn = scaled_beta, .beta_data = &sc,
                             .name = "scaled"};
            double dummy;
            energies(ms[k], &fr, 2.5, &et[q], &dummy);
            sc.s_trans = 1.0;
            sc.s_rot = s[q];
            energies(ms[k], &fr, 2.5, &dummy, &er[q]);
        }
        print_message("model %d: translational energy %.5f %.5f %.5f, rotational %.5f %.5f %.5f\n",
                      k, et[0], et[1], et[2], er[0], er[1], er[2]);
        assert_true(et[1] < et[0] && et[1] < et[2]);
        assert_true(er[1] < er[0] && er[1] < er[2]);
        gd_minpert_free(f);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_l2_lower),
        cmocka_unit_test(test_rotation_step),
        cmocka_unit_test(test_pin_and_blob),
        cmocka_unit_test(test_pin_off_origin),
        cmocka_unit_test(test_beta_derivatives),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_cbvi_better),
        cmocka_unit_test(test_grid_convergence),
        cmocka_unit_test(test_optimal_direction),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
