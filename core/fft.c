/* fft: radix-2 complex FFT (iterative Cooley-Tukey, bit-reversed input
 * order) and the DCT-I as the FFT of an even extension; see
 * core/internal/fft.h for who uses them. */
#include <math.h>

#include "internal/fft.h"

void gd_fft_twiddles(gd_cplx *tw, int n)
{
    for (int j = 0; j < n / 2; j++)
        tw[j] = cos(2 * M_PI * j / n) - I * sin(2 * M_PI * j / n);
}

void gd_fft(gd_cplx *a, int n, const gd_cplx *tw, int tw_stride)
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
                /* the product written out: C's complex multiply computes the
                 * same (ac - bd) + (ad + bc) i and then tests both parts for
                 * NaN (Annex G's recovery of infinities), a second copy of
                 * the product on every butterfly; the values here are
                 * finite, and a non-finite one makes the whole transform
                 * non-finite either way */
                gd_cplx x = a[i + k + len / 2], t = tw[k * step];
                double xr = creal(x), xi = cimag(x), tr = creal(t), ti = cimag(t);
                gd_cplx u = a[i + k], v = gd_cplx_make(xr * tr - xi * ti, xr * ti + xi * tr);
                a[i + k] = u + v;
                a[i + k + len / 2] = u - v;
            }
    }
}

/* The even extension y_j = f_j (j <= n), y_{2n-j} = f_j (0 < j < n) has
 * Y_k = f_0 + (-1)^k f_n + 2 sum_{0<j<n} f_j cos(pi j k / n), real. */
void gd_dct1(const double *f, size_t stride, int n, const gd_cplx *tw, int tw_stride,
             gd_cplx *buf, double *out)
{
    for (int j = 0; j <= n; j++)
        buf[j] = f[(size_t)j * stride];
    for (int j = 1; j < n; j++)
        buf[2 * n - j] = buf[j];
    gd_fft(buf, 2 * n, tw, tw_stride);
    for (int k = 0; k <= n; k++)
        out[k] = creal(buf[k]);
}
