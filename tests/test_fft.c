/* test_fft: the radix-2 FFT and the DCT-I of core/internal/fft.h.
 *
 * - the FFT against the direct sum X_k = sum_j x_j e^{-2 pi i j k / n}
 *   (O(n^2), accurate to ~n eps of the largest term), lengths 2 .. 256,
 *   with twiddles from a longer table (tw_stride > 1);
 * - the DCT-I against its defining cosine sum;
 * - the butterfly's product, written out as (ac - bd) + (ad + bc) i, gives
 *   the bits of C's complex multiply on finite values: a reference radix-2
 *   transform with the `*` of double complex, compared bit for bit. */
#include <complex.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "internal/fft.h"

#define NMAX 1024

static double next_value(unsigned *seed)
{
    *seed = *seed * 1103515245u + 12345u;
    return ((double)((*seed >> 8) & 0xffff) - 32768) / 3001.0;
}

/* The same transform with C's complex product in the butterfly. */
static void reference_fft(gd_cplx *a, int n, const gd_cplx *tw, int tw_stride)
{
    for (int i = 1, j = 0; i < n; i++) {
        int bit = n >> 1;
        for (; j & bit; bit >>= 1)
            j ^= bit;
        j ^= bit;
        if (i < j) {
            gd_cplx t = a[i];
            a[i] = a[j];
            a[j] = t;
        }
    }
    for (int len = 2; len <= n; len <<= 1) {
        int step = (n / len) * tw_stride;
        for (int i = 0; i < n; i += len)
            for (int k = 0; k < len / 2; k++) {
                gd_cplx u = a[i + k], v = a[i + k + len / 2] * tw[k * step];
                a[i + k] = u + v;
                a[i + k + len / 2] = u - v;
            }
    }
}

static void test_fft_matches_the_direct_sum(void **state)
{
    (void)state;
    static gd_cplx tw[NMAX / 2], a[NMAX];
    gd_fft_twiddles(tw, NMAX);
    unsigned seed = 3;
    for (int n = 2; n <= 256; n *= 2) {
        gd_cplx x[256];
        double scale = 0;
        for (int j = 0; j < n; j++) {
            double re = next_value(&seed), im = next_value(&seed);
            x[j] = gd_cplx_make(re, im);
            a[j] = x[j];
            scale += cabs(x[j]);
        }
        gd_fft(a, n, tw, NMAX / n);
        for (int k = 0; k < n; k++) {
            gd_cplx s = 0;
            for (int j = 0; j < n; j++)
                s += x[j] * cexp(-2 * M_PI * I * (double)((long)j * k % n) / n);
            assert_true(cabs(a[k] - s) <= 1e-13 * scale * (1 + log2(n)));
        }
    }
}

static void test_dct1_matches_its_definition(void **state)
{
    (void)state;
    static gd_cplx tw[NMAX / 2], buf[NMAX];
    gd_fft_twiddles(tw, NMAX);
    unsigned seed = 5;
    for (int n = 2; n <= 256; n *= 2) {
        double f[2 * 257], out[257];
        double scale = 0;
        for (int j = 0; j <= n; j++) {
            f[2 * j] = next_value(&seed);
            f[2 * j + 1] = NAN; /* stride 2: never read */
            scale += fabs(f[2 * j]);
        }
        gd_dct1(f, 2, n, tw, NMAX / (2 * n), buf, out);
        for (int k = 0; k <= n; k++) {
            double s = f[0] + (k % 2 ? -f[2 * n] : f[2 * n]);
            for (int j = 1; j < n; j++)
                s += 2 * f[2 * j] * cos(M_PI * (double)((long)j * k % (2 * n)) / n);
            assert_true(fabs(out[k] - s) <= 1e-13 * scale * (1 + log2(n)));
        }
    }
}

static void test_butterfly_product_is_cs_complex_multiply(void **state)
{
    (void)state;
    static gd_cplx tw[NMAX / 2], a[NMAX], b[NMAX];
    gd_fft_twiddles(tw, NMAX);
    unsigned seed = 11;
    for (int n = 2; n <= NMAX; n *= 2)
        for (int rep = 0; rep < 4; rep++) {
            for (int j = 0; j < n; j++) {
                /* zeros of both signs too: the sign of a zero part is a bit */
                double re = rep == 3 && j % 3 == 0 ? -0.0 : next_value(&seed);
                double im = rep == 3 && j % 5 == 0 ? 0.0 : next_value(&seed) * 1e-3;
                a[j] = b[j] = gd_cplx_make(re, im);
            }
            gd_fft(a, n, tw, NMAX / n);
            reference_fft(b, n, tw, NMAX / n);
            assert_memory_equal(a, b, (size_t)n * sizeof a[0]);
        }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fft_matches_the_direct_sum),
        cmocka_unit_test(test_dct1_matches_its_definition),
        cmocka_unit_test(test_butterfly_product_is_cs_complex_multiply),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
