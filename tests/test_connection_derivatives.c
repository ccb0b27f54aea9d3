/* test_connection_derivatives: the exact (jet) partial derivatives of A up to
 * order 3 against Richardson-extrapolated central differences of A's values.
 *
 * Reference: every partial d^(i+j) A / dphi1^i dphi2^j is the tensor product
 * of 1-D central stencils (first: [-1, 0, 1]/2h; second: [1, -2, 1]/h^2;
 * third: [-1, 2, 0, -2, 1]/2h^3), each with error O(h^2); combining h and h/2
 * as (4 D(h/2) - D(h)) / 3 cancels it, leaving O(h^4).  With the step sizes
 * below the truncation error is ~1e-11 (first), ~1e-8 (second), ~1e-7
 * (third) and rounding ~1e-13, ~1e-12, ~1e-11, so the required accuracies
 * (first 1e-9, second 1e-6, third 1e-5, relative to the largest entry of
 * that derivative at that shape, floored at 1) are meaningful tests. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "connection.h"

static void value(const gd_model_t *m, const gd_frame_t *f, double p1, double p2, double a[3][2])
{
    gd_conn_t c;
    gd_error_t e;
    gd_error_init(&e);
    double phi[2] = {p1, p2};
    assert_int_equal(gd_connection_eval(m, f, phi, 0, &c, &e), GD_OK);
    memcpy(a, c.A[0], sizeof c.A[0]);
}

typedef struct {
    int n;
    int off[5];
    double w[5];
} stencil_t;

static stencil_t stencil(int order, double h)
{
    stencil_t s;
    switch (order) {
    case 0: s = (stencil_t){1, {0}, {1}}; break;
    case 1: s = (stencil_t){2, {-1, 1}, {-0.5 / h, 0.5 / h}}; break;
    case 2: s = (stencil_t){3, {-1, 0, 1}, {1 / (h * h), -2 / (h * h), 1 / (h * h)}}; break;
    default: {
        double c = 0.5 / (h * h * h);
        s = (stencil_t){4, {-2, -1, 1, 2}, {-c, 2 * c, -2 * c, c}};
    }
    }
    return s;
}

static void fd_partial(const gd_model_t *m, const gd_frame_t *f, const double phi[2], int i, int j,
                       double h, double out[3][2])
{
    stencil_t s1 = stencil(i, h), s2 = stencil(j, h);
    memset(out, 0, 6 * sizeof(double));
    for (int a = 0; a < s1.n; a++)
        for (int b = 0; b < s2.n; b++) {
            double v[3][2];
            value(m, f, phi[0] + s1.off[a] * h, phi[1] + s2.off[b] * h, v);
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 2; c++)
                    out[r][c] += s1.w[a] * s2.w[b] * v[r][c];
        }
}

static const int pow1[GD_NDERIV] = {0, 1, 0, 2, 1, 0, 3, 2, 1, 0};
static const int pow2[GD_NDERIV] = {0, 0, 1, 0, 1, 2, 0, 1, 2, 3};

static void check_model_frame(const gd_model_t *m, const gd_frame_t *f, double *worst)
{
    const double grid[] = {-2.0, -1.1, -0.3, 0.0, 0.5, 1.4, 2.3};
    const double steps[4] = {0, 2e-3, 1e-2, 2e-2};
    const double tol[4] = {0, 1e-9, 1e-6, 1e-5};
    for (size_t gi = 0; gi < 7; gi++)
        for (size_t gj = 0; gj < 7; gj++) {
            double phi[2] = {grid[gi], grid[gj]};
            gd_conn_t c, c0;
            gd_error_t e;
            gd_error_init(&e);
            assert_int_equal(gd_connection_eval(m, f, phi, 3, &c, &e), GD_OK);
            assert_int_equal(c.order, 3);
            assert_int_equal(gd_connection_eval(m, f, phi, 0, &c0, &e), GD_OK);
            for (int r = 0; r < 3; r++)
                for (int k = 0; k < 2; k++)
                    assert_true(fabs(c.A[0][r][k] - c0.A[0][r][k]) < 1e-14);
            for (int d = 1; d < GD_NDERIV; d++) {
                int ord = pow1[d] + pow2[d];
                double ref[3][2], refh[3][2], scale = 1;
                fd_partial(m, f, phi, pow1[d], pow2[d], steps[ord], refh);
                fd_partial(m, f, phi, pow1[d], pow2[d], steps[ord] / 2, ref);
                for (int r = 0; r < 3; r++)
                    for (int k = 0; k < 2; k++) {
                        ref[r][k] = (4 * ref[r][k] - refh[r][k]) / 3;
                        scale = fmax(scale, fabs(ref[r][k]));
                    }
                for (int r = 0; r < 3; r++)
                    for (int k = 0; k < 2; k++) {
                        double err = fabs(c.A[d][r][k] - ref[r][k]) / scale;
                        worst[ord] = fmax(worst[ord], err);
                        if (err > tol[ord])
                            fail_msg("derivative %d row %d col %d at (%g, %g): %.17g vs %.17g",
                                     d, r, k, phi[0], phi[1], c.A[d][r][k], ref[r][k]);
                    }
            }
            /* lower orders are the same numbers as the order-3 evaluation */
            for (int o = 1; o < 3; o++) {
                gd_conn_t co;
                assert_int_equal(gd_connection_eval(m, f, phi, o, &co, &e), GD_OK);
                for (int d = 0; d < GD_NDERIV_OF_ORDER(o); d++)
                    for (int r = 0; r < 3; r++)
                        for (int k = 0; k < 2; k++)
                            assert_true(fabs(co.A[d][r][k] - c.A[d][r][k]) <=
                                        1e-13 * (1 + fabs(c.A[d][r][k])));
            }
        }
}

static void run_models(gd_frame_kind_t kind)
{
    gd_model_t models[] = {
        {.desc = &gd_model_purcell, .links = {1, 1, 1}, .params = {1, 2}},
        {.desc = &gd_model_purcell, .links = {0.6, 1.3, 0.9}, .params = {2, 1.4}},
        {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3}, .params = {0.2, 1, 1}},
        {.desc = &gd_model_perfect_fluid, .links = {0.8, 1, 0.4}, .params = {0.5, 1.2, 0.7}},
    };
    gd_frame_t frame = {.kind = kind};
    double worst[4] = {0};
    for (size_t i = 0; i < sizeof models / sizeof models[0]; i++)
        check_model_frame(&models[i], &frame, worst);
    print_message("frame %d: worst relative error first %.2e second %.2e third %.2e\n", (int)kind,
                  worst[1], worst[2], worst[3]);
}

static void test_middle_frame(void **state)
{
    (void)state;
    run_models(GD_FRAME_MIDDLE);
}

static void test_com_mean_frame(void **state)
{
    (void)state;
    run_models(GD_FRAME_COM_MEAN);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_middle_frame),
        cmocka_unit_test(test_com_mean_frame),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
