/* cache_key: SHA-256 over "path\nversion\n" and the canonical request dump
 * (see cache_key.h).  Keys sort members and print reals with 17 significant
 * digits, so equivalent requests share one key and different numbers never
 * do.
 *
 * The dump is the exact text of jansson's json_dumps(JSON_SORT_KEYS |
 * JSON_COMPACT | JSON_REAL_PRECISION(17) | JSON_ENCODE_ANY) -- keys (and
 * ETags) must not change with the code that makes them -- but is streamed
 * straight into the hash, without jansson's allocations, and its reals are
 * formatted without printf: a real's 17 digits are N = round(|v| 10^(16-k)),
 * k = floor(log10 |v|), computed exactly in 256-bit integer arithmetic
 * (v = m 2^q, so N is (m 10^(16-k)) >> -q rounded to nearest).  Anything
 * outside that fast path (a real below 1e-24 or from 1e17 up, a string with
 * bytes outside printable ASCII, deep nesting) makes the whole key fall back
 * to jansson's own dump, so both always agree (tests/test_cache_key.c
 * compares them). */
#include "cache_key.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sha256.h"

/* ---- the text sink: a small buffer flushed into the hash ---- */

typedef struct {
    srv_sha256_t sha;
    char buf[512];
    size_t fill;
    int fallback;             /* something the fast path does not do: use jansson */
} sink_t;

static void sink_flush(sink_t *s)
{
    srv_sha256_update(&s->sha, s->buf, s->fill);
    s->fill = 0;
}

static void put(sink_t *s, const char *p, size_t n)
{
    if (s->fill + n > sizeof s->buf) {
        sink_flush(s);
        if (n > sizeof s->buf) {
            srv_sha256_update(&s->sha, p, n);
            return;
        }
    }
    memcpy(s->buf + s->fill, p, n);
    s->fill += n;
}

static void put_ch(sink_t *s, char ch)
{
    if (s->fill == sizeof s->buf)
        sink_flush(s);
    s->buf[s->fill++] = ch;
}

/* Decimal digits of u, most significant first; returns the count. */
static int u64_digits(uint64_t u, char *out)
{
    char tmp[20];
    int n = 0;
    do {
        tmp[n++] = (char)('0' + u % 10);
        u /= 10;
    } while (u);
    for (int i = 0; i < n; i++)
        out[i] = tmp[n - 1 - i];
    return n;
}

/* ---- reals: printf("%.17g") then jansson's touches, without printf ---- */

/* 17 significant digits of |v| (finite, nonzero) as N in [1e16, 1e17) and
 * the decimal exponent k (|v| ~ N 10^(k-16)); 0 when outside the fast path. */
static int digits17(double v, uint64_t *n_out, int *k_out)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    int be = (int)((bits >> 52) & 0x7ff);
    uint64_t m = bits & ((1ull << 52) - 1);
    if (be == 0 || be == 0x7ff)
        return 0;                   /* subnormal, inf, nan: printf does it */
    m |= 1ull << 52;
    int q = be - 1075;              /* |v| = m 2^q */
    double a = fabs(v);
    if (!(a >= 1e-24 && a < 1e17))
        return 0;
    int k = (int)floor(log10(a));
    for (int attempt = 0; attempt < 3; attempt++) {
        int s = 16 - k;             /* 0 <= s <= 40 in the fast range */
        if (s < 0 || s > 41)
            return 0;
        /* X = m 10^s in four 64-bit limbs, least significant first. */
        uint64_t x[4] = { m, 0, 0, 0 };
        int left = s;
        while (left > 0) {
            int step = left > 19 ? 19 : left;
            uint64_t p10 = 1;
            for (int i = 0; i < step; i++)
                p10 *= 10;
            unsigned __int128 carry = 0;
            for (int i = 0; i < 4; i++) {
                unsigned __int128 t = (unsigned __int128)x[i] * p10 + carry;
                x[i] = (uint64_t)t;
                carry = t >> 64;
            }
            left -= step;
        }
        uint64_t n;
        int round_up = 0;
        if (q >= 0) {
            /* an integer below 1e17: N = v 10^s exactly */
            if (q > 10 || x[1] || x[0] > (UINT64_MAX >> q))
                return 0;
            n = x[0] << q;
        } else {
            int p = -q;             /* N = X >> p, rounded to nearest */
            if (p >= 192)
                return 0;
            int li = p / 64, bi = p % 64;
            /* the quotient must fit in 64 bits */
            for (int i = li + 2; i < 4; i++)
                if (x[i])
                    return 0;
            unsigned __int128 hi = (unsigned __int128)(li + 1 < 4 ? x[li + 1] : 0) << 64 | x[li];
            if (bi)
                hi >>= bi;
            if (hi >> 64)
                return 0;
            n = (uint64_t)hi;
            /* the bit just below the quotient, and whether any below it is set */
            int hb = p - 1;
            int half = (int)((x[hb / 64] >> (hb % 64)) & 1);
            int rest = 0;
            for (int i = 0; i < hb / 64; i++)
                rest |= x[i] != 0;
            if (hb % 64)
                rest |= (x[hb / 64] & ((1ull << (hb % 64)) - 1)) != 0;
            round_up = half && (rest || (n & 1));
        }
        if (n >= 100000000000000000ull) {
            k++;
            continue;
        }
        if (n < 10000000000000000ull) {
            k--;
            continue;
        }
        if (round_up)
            n++;
        if (n == 100000000000000000ull) {
            n = 10000000000000000ull;
            k++;
        }
        *n_out = n;
        *k_out = k;
        return 1;
    }
    return 0;
}

/* jansson's real text (jsonp_dtostr with precision 17): "%.17g", ".0"
 * appended when neither '.' nor 'e' appears, the exponent without '+' and
 * leading zeros.  Returns the length, 0 when the fast path does not apply. */
static int real_text(double v, char out[40])
{
    int len = 0;
    if (signbit(v))
        out[len++] = '-';
    if (v == 0) {
        memcpy(out + len, "0.0", 3);
        return len + 3;
    }
    /* An integer below 1e16 (most reals of a request: counts, unit
     * lengths, amplitudes) has at most 16 digits, which "%.17g" prints
     * exactly and without an exponent; jansson then adds ".0". */
    double a = fabs(v);
    if (a < 1e16 && a == (double)(uint64_t)a) {
        len += u64_digits((uint64_t)a, out + len);
        memcpy(out + len, ".0", 2);
        return len + 2;
    }
    uint64_t n;
    int k;
    if (!digits17(v, &n, &k))
        return 0;
    char d[17];
    u64_digits(n, d);
    int nd = 17;
    while (nd > 1 && d[nd - 1] == '0')
        nd--;                       /* %g drops trailing zeros */
    if (k < -4 || k >= 17) {
        out[len++] = d[0];
        if (nd > 1) {
            out[len++] = '.';
            memcpy(out + len, d + 1, (size_t)nd - 1);
            len += nd - 1;
        }
        out[len++] = 'e';
        if (k < 0)
            out[len++] = '-';
        len += u64_digits((uint64_t)(k < 0 ? -k : k), out + len);
    } else if (k >= 0) {
        memcpy(out + len, d, (size_t)k + 1);
        len += k + 1;
        out[len++] = '.';
        if (nd > k + 1) {
            memcpy(out + len, d + k + 1, (size_t)(nd - k - 1));
            len += nd - k - 1;
        } else {
            out[len++] = '0';       /* jansson's ".0" */
        }
    } else {
        out[len++] = '0';
        out[len++] = '.';
        for (int i = 0; i < -k - 1; i++)
            out[len++] = '0';
        memcpy(out + len, d, (size_t)nd);
        len += nd;
    }
    return len;
}

/* ---- values ---- */

static void dump_string(sink_t *s, const char *str, size_t len)
{
    put_ch(s, '"');
    for (size_t i = 0; i < len; i++) {
        unsigned char ch = (unsigned char)str[i];
        if (ch < 0x20 || ch >= 0x80) {
            s->fallback = 1;        /* escapes and UTF-8 checks: jansson's */
            return;
        }
        if (ch == '"' || ch == '\\')
            put_ch(s, '\\');
        put_ch(s, (char)ch);
    }
    put_ch(s, '"');
}

typedef struct {
    const char *key;
    size_t len;
    json_t *value;
} member_t;

/* jansson's order for JSON_SORT_KEYS: bytes, then the shorter first. */
static int member_before(const member_t *a, const member_t *b)
{
    size_t n = a->len < b->len ? a->len : b->len;
    int c = memcmp(a->key, b->key, n);
    return c ? c < 0 : a->len < b->len;
}

#define MAX_DEPTH 32
#define MAX_MEMBERS 64

static void dump_value(sink_t *s, const json_t *j, int depth)
{
    if (s->fallback)
        return;
    if (depth > MAX_DEPTH) {
        s->fallback = 1;
        return;
    }
    char num[40];
    switch (json_typeof(j)) {
    case JSON_OBJECT: {
        size_t n = json_object_size(j);
        if (n > MAX_MEMBERS) {
            s->fallback = 1;
            return;
        }
        member_t m[MAX_MEMBERS];
        size_t i = 0;
        const char *key;
        json_t *value;
        void *it = json_object_iter((json_t *)j);
        for (; it && i < n; it = json_object_iter_next((json_t *)j, it), i++) {
            key = json_object_iter_key(it);
            value = json_object_iter_value(it);
            m[i].key = key;
            m[i].len = json_object_iter_key_len(it);
            m[i].value = value;
            /* insertion sort: objects here have a handful of members */
            size_t at = i;
            while (at > 0 && member_before(&m[i], &m[at - 1]))
                at--;
            if (at != i) {
                member_t t = m[i];
                memmove(&m[at + 1], &m[at], (i - at) * sizeof m[0]);
                m[at] = t;
            }
        }
        put_ch(s, '{');
        for (size_t k = 0; k < i && !s->fallback; k++) {
            if (k)
                put_ch(s, ',');
            dump_string(s, m[k].key, m[k].len);
            put_ch(s, ':');
            dump_value(s, m[k].value, depth + 1);
        }
        put_ch(s, '}');
        return;
    }
    case JSON_ARRAY: {
        put_ch(s, '[');
        size_t n = json_array_size(j);
        for (size_t i = 0; i < n && !s->fallback; i++) {
            if (i)
                put_ch(s, ',');
            dump_value(s, json_array_get(j, i), depth + 1);
        }
        put_ch(s, ']');
        return;
    }
    case JSON_STRING:
        dump_string(s, json_string_value(j), json_string_length(j));
        return;
    case JSON_INTEGER: {
        json_int_t v = json_integer_value(j);
        int len = 0;
        if (v < 0)
            num[len++] = '-';
        uint64_t u = v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v;
        len += u64_digits(u, num + len);
        put(s, num, (size_t)len);
        return;
    }
    case JSON_REAL: {
        int len = real_text(json_real_value(j), num);
        if (!len)
            s->fallback = 1;
        else
            put(s, num, (size_t)len);
        return;
    }
    case JSON_TRUE:
        put(s, "true", 4);
        return;
    case JSON_FALSE:
        put(s, "false", 5);
        return;
    case JSON_NULL:
        put(s, "null", 4);
        return;
    }
    s->fallback = 1;
}

static void key_prefix(srv_sha256_t *sha, const api_endpoint_t *ep)
{
    const char *version = ep->version ? ep->version : "";
    srv_sha256_init(sha);
    srv_sha256_update(sha, ep->path, strlen(ep->path));
    srv_sha256_update(sha, "\n", 1);
    srv_sha256_update(sha, version, strlen(version));
    srv_sha256_update(sha, "\n", 1);
}

static void hex_key(const unsigned char d[32], char key[65])
{
    static const char hex[] = "0123456789abcdef";
    for (int i = 0; i < 32; i++) {
        key[2 * i] = hex[d[i] >> 4];
        key[2 * i + 1] = hex[d[i] & 15];
    }
    key[64] = '\0';
}

void srv_cache_key(const api_endpoint_t *ep, const json_t *canonical, char key[65])
{
    key[0] = '\0';
    if (!canonical)
        return;
    unsigned char d[32];
    sink_t s;
    s.fill = 0;
    s.fallback = 0;
    key_prefix(&s.sha, ep);
    dump_value(&s, canonical, 0);
    if (!s.fallback) {
        sink_flush(&s);
        srv_sha256_final(&s.sha, d);
        hex_key(d, key);
        return;
    }
    char *dump = json_dumps(canonical, JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17) |
                                           JSON_ENCODE_ANY);
    if (!dump)
        return;
    key_prefix(&s.sha, ep);
    srv_sha256_update(&s.sha, dump, strlen(dump));
    srv_sha256_final(&s.sha, d);
    free(dump);
    hex_key(d, key);
}
