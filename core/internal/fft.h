/* fft (core internals): the radix-2 complex FFT behind the spectral parts of
 * core (the cBVI's Fourier series of DA in core/cbvi_fourier.c, the
 * Chebyshev quadrature of the exact reconstruction in
 * core/displacement_arcs.c), and the DCT-I that Chebyshev-Lobatto
 * interpolation needs.  Plain arithmetic on caller-owned arrays: no
 * allocation, thread-safe. */
#ifndef GD_FFT_H
#define GD_FFT_H

#include <complex.h>
#include <stddef.h>

typedef double complex gd_cplx;

/* re + im i with both parts exactly as given (C11 lays a complex out as an
 * array of its two parts).  Not re + im * I, which turns a real part of -0
 * into +0; and CMPLX is defined by glibc for GCC only, not for clang. */
static inline gd_cplx gd_cplx_make(double re, double im)
{
    union {
        double part[2];
        gd_cplx z;
    } u = { { re, im } };
    return u.z;
}

/* tw[j] = e^{-2 pi i j / n}, j < n / 2 (n a power of 2). */
void gd_fft_twiddles(gd_cplx *tw, int n);

/* In place, length n (a power of 2), forward sign e^{-2 pi i j k / n},
 * unscaled; tw: the twiddles of a length n * tw_stride table (so one table
 * of the largest length serves every smaller power of 2). */
void gd_fft(gd_cplx *a, int n, const gd_cplx *tw, int tw_stride);

/* out[k] = f_0 + (-1)^k f_n + 2 sum_{j=1}^{n-1} f_j cos(pi j k / n),
 * k = 0..n, for f_j = f[j * stride] (n a power of 2): the DCT-I, by one
 * complex FFT of length 2n of the even extension.  buf: 2n entries of
 * scratch; tw: twiddles of a length 2n * tw_stride table. */
void gd_dct1(const double *f, size_t stride, int n, const gd_cplx *tw, int tw_stride,
             gd_cplx *buf, double *out);

#endif
