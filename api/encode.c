/* encode: the shared JSON encoders of the endpoints (api/encode.h). */
#include "encode.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

const char *const api_method_names[] = {"exact", "bvi", "cbvi", NULL};

json_t *api_real(double v)
{
    return isfinite(v) ? json_real(v) : NULL;
}

json_t *api_real_array(const double *v, size_t n)
{
    json_t *a = json_array();
    if (!a)
        return NULL;
    for (size_t i = 0; i < n; i++) {
        json_t *x = api_real(v[i]);
        if (!x || json_array_append_new(a, x) != 0) {
            json_decref(a);
            return NULL;
        }
    }
    return a;
}

/* ---- exact number text -------------------------------------------------
 * 17 significant digits, correctly rounded (so the text parses back to the
 * same double), by integer arithmetic for the common magnitudes; ~4x faster
 * than snprintf("%.17g") and ~10x faster than building and dumping json_t. */

/* v > 0 normal, 1e-11 <= v < 1e17: N = round-half-even(v 10^k), k = 16 - d,
 * from v = m 2^e exactly: v 10^k = m 5^k 2^(e+k), m 5^k < 2^53 * 5^27 < 2^116. */
static int digits17(double v, int d, uint64_t *n_out)
{
    int k = 16 - d;
    if (k < 0 || k > 27)
        return 0;
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    int be = (int)((bits >> 52) & 0x7ff);
    if (be == 0 || be == 0x7ff)
        return 0;
    uint64_t m = (bits & ((1ULL << 52) - 1)) | (1ULL << 52);
    int e = be - 1075;
    static const uint64_t pow5[28] = {
        1ULL, 5ULL, 25ULL, 125ULL, 625ULL, 3125ULL, 15625ULL, 78125ULL, 390625ULL, 1953125ULL,
        9765625ULL, 48828125ULL, 244140625ULL, 1220703125ULL, 6103515625ULL, 30517578125ULL,
        152587890625ULL, 762939453125ULL, 3814697265625ULL, 19073486328125ULL,
        95367431640625ULL, 476837158203125ULL, 2384185791015625ULL, 11920928955078125ULL,
        59604644775390625ULL, 298023223876953125ULL, 1490116119384765625ULL,
        7450580596923828125ULL};
    unsigned __int128 p = (unsigned __int128)m * pow5[k];
    int s = e + k;
    unsigned __int128 n;
    if (s >= 0) {
        if (s > 10)
            return 0;
        n = p << s;
    } else {
        int sh = -s;
        if (sh >= 120)
            return 0;
        n = p >> sh;
        unsigned __int128 rem = p - (n << sh), half = (unsigned __int128)1 << (sh - 1);
        if (rem > half || (rem == half && (n & 1)))
            n++;
    }
    if (n >> 64)
        return 0;
    *n_out = (uint64_t)n;
    return 1;
}

size_t api_format_double17(double v, char *out)
{
    char *o = out;
    if (v == 0) {
        const char *z = signbit(v) ? "-0.0" : "0.0";
        size_t zl = strlen(z);
        memcpy(o, z, zl + 1);
        return zl;
    }
    double a = fabs(v);
    int d = (int)floor(log10(a));
    uint64_t n = 0;
    int ok = a >= 1e-11 && a < 1e17 && digits17(a, d, &n);
    if (ok && n >= 100000000000000000ULL)
        ok = digits17(a, ++d, &n);
    else if (ok && n < 10000000000000000ULL)
        ok = digits17(a, --d, &n);
    if (!ok || n < 10000000000000000ULL || n >= 100000000000000000ULL) {
        int len = snprintf(out, 32, "%.17g", v);
        if (!strpbrk(out, ".en"))
            memcpy(out + len, ".0", 3), len += 2;
        return (size_t)len;
    }
    char dig[17];
    for (int i = 16; i >= 0; i--) {
        dig[i] = (char)('0' + n % 10);
        n /= 10;
    }
    int last = 16;
    while (last > 0 && dig[last] == '0')
        last--;
    if (v < 0)
        *o++ = '-';
    if (d >= 0) {
        for (int i = 0; i <= d; i++)
            *o++ = dig[i];
        *o++ = '.';
        if (last <= d)
            *o++ = '0';
        for (int i = d + 1; i <= last; i++)
            *o++ = dig[i];
    } else {
        *o++ = '0';
        *o++ = '.';
        for (int i = 0; i < -d - 1; i++)
            *o++ = '0';
        for (int i = 0; i <= last; i++)
            *o++ = dig[i];
    }
    *o = '\0';
    return (size_t)(o - out);
}

json_t *api_xytheta_json(json_t *x, json_t *y, json_t *theta)
{
    if (!x || !y || !theta) {
        json_decref(x);
        json_decref(y);
        json_decref(theta);
        return NULL;
    }
    return json_pack("{s:o, s:o, s:o}", "x", x, "y", y, "theta", theta);
}

json_t *api_pose_json(const double g[3])
{
    return api_xytheta_json(api_real(g[0]), api_real(g[1]), api_real(g[2]));
}

json_t *api_real_or_null(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

json_t *api_pair_or_null(const double v[2])
{
    if (!isfinite(v[0]) || !isfinite(v[1]))
        return json_null();
    return json_pack("[f,f]", v[0], v[1]);
}

json_t *api_pose_or_null(const double g[3])
{
    return json_pack("{s:o, s:o, s:o}", "x", api_real_or_null(g[0]), "y",
                     api_real_or_null(g[1]), "theta", api_real_or_null(g[2]));
}

json_t *api_methods_json(unsigned methods)
{
    json_t *a = json_array();
    for (int k = 0; a && api_method_names[k]; k++)
        if ((methods & (1u << k)) &&
            json_array_append_new(a, json_string(api_method_names[k])) != 0) {
            json_decref(a);
            return NULL;
        }
    return a;
}

json_t *api_frame_options_json(const api_frame_req_t *frame)
{
    return json_pack("{s:{s:[f,f],s:[f,f]},s:I}", "region", "phi1", frame->region[0][0],
                     frame->region[0][1], "phi2", frame->region[1][0], frame->region[1][1],
                     "grid", (json_int_t)frame->grid);
}

int api_put(json_t *o, const char *key, json_t *v, api_error_t *err)
{
    if (!v || json_object_set_new(o, key, v) != 0)
        return api_error_set(err, API_PROBLEM_INTERNAL, NULL,
                             "cannot encode \"%s\" (non-finite value?)", key);
    return 1;
}

int api_set(json_t *o, const char *key, json_t *v)
{
    return v && json_object_set_new(o, key, v) == 0;
}
