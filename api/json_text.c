/* json_text: shortest round-trip numbers and compact JSON text for answers
 * (see json_text.h).  Ryu's d2d gives the shortest decimal mantissa and
 * exponent; the JSON text is written from them directly.  d2d is static in
 * the vendored d2s.c, so this file includes d2s.c (unmodified) rather than
 * linking it: going through its "d.dddE[-]x" text and rewriting it cost
 * about twice the conversion itself. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json_text.h"
#include "ryu/d2s.c"

/* Decimal exponents written in fixed notation, as "%.17g" chooses. */
#define FIXED_EXP_MIN (-4)
#define FIXED_EXP_MAX 16

/* Writes e (|e| < 1000) in decimal; returns the length. */
static size_t put_exponent(char *o, int e)
{
    size_t n = 0;
    if (e < 0) {
        o[n++] = '-';
        e = -e;
    }
    if (e >= 100)
        o[n++] = (char)('0' + e / 100);
    if (e >= 10)
        o[n++] = (char)('0' + e / 10 % 10);
    o[n++] = (char)('0' + e % 10);
    return n;
}

/* The eight decimal digits of v < 10^8 (leading zeros included) as eight
 * ASCII bytes, the first digit in the lowest byte (the first in memory on a
 * little-endian machine): v = 10^4 hi + lo split once, then every lane
 * divided by 100 and by 10 at once with multiply-shift steps exact below
 * 10^4 and 10^2 (SWAR).  Unlike a loop of q /= 100 there is no chain of
 * eight dependent 64-bit multiplications, and the digits are stored as
 * one word instead of read back from a byte buffer of two-byte stores (a
 * load spanning several stores stalls store-to-load forwarding). */
static inline uint64_t digits8(uint32_t v)
{
    uint64_t hi = v / 10000, lo = v % 10000;
    uint64_t merged = hi | (lo << 32);
    uint64_t top = ((merged * 10486u) >> 20) & ((0x7Full << 32) | 0x7Full);
    uint64_t bot = merged - 100u * top;
    uint64_t hundreds = (bot << 16) + top;
    uint64_t tens = ((hundreds * 103u) >> 10) & ((0xFull << 48) | (0xFull << 32) | (0xFull << 16) | 0xFull);
    tens += (hundreds - 10u * tens) << 8;
    return tens + 0x3030303030303030ull;
}

static inline void store8(char *o, uint64_t w)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    w = __builtin_bswap64(w); /* the first digit at the lowest address */
#endif
    memcpy(o, &w, 8);
}

/* The nd = decimalLength17(m) digits of m at o..o+nd-1; bytes up to o+7 may
 * be written beyond them (callers write what follows afterwards). */
static inline __attribute__((always_inline)) void put_digits(char *o, uint64_t m, int nd)
{
    if (nd <= 8) {
        store8(o, digits8((uint32_t)m) >> (8 * (8 - nd)));
        return;
    }
    uint64_t hi = m / 100000000u;
    uint32_t lo = (uint32_t)(m - 100000000u * hi);
    if (nd == 17) {
        uint32_t h1 = (uint32_t)(hi / 100000000u);
        o[0] = (char)('0' + h1);
        store8(o + 1, digits8((uint32_t)(hi - 100000000u * h1)));
    } else {
        store8(o, digits8((uint32_t)hi) >> (8 * (16 - nd)));
    }
    store8(o + nd - 8, digits8(lo));
}

size_t api_format_double(double x, char *out)
{
    if (!isfinite(x)) {
        memcpy(out, "null", 5);
        return 4;
    }
    /* Ryu's own first steps (d2s_buffered_n), stopping at the decimal
     * mantissa and exponent instead of its "D.DDDE-X" text */
    const uint64_t bits = double_to_bits(x);
    const uint64_t ieee_mantissa = bits & ((1ull << DOUBLE_MANTISSA_BITS) - 1);
    const uint32_t ieee_exponent =
        (uint32_t)((bits >> DOUBLE_MANTISSA_BITS) & ((1u << DOUBLE_EXPONENT_BITS) - 1));
    char *o = out;
    if (bits >> 63)
        *o++ = '-';
    if (ieee_exponent == 0 && ieee_mantissa == 0) {
        memcpy(o, "0.0", 4);
        return (size_t)(o + 3 - out);
    }
    floating_decimal_64 v;
    if (d2d_small_int(ieee_mantissa, ieee_exponent, &v)) {
        for (;;) {
            const uint64_t q = div10(v.mantissa);
            if ((uint32_t)v.mantissa - 10 * (uint32_t)q != 0)
                break;
            v.mantissa = q;
            ++v.exponent;
        }
    } else {
        v = d2d(ieee_mantissa, ieee_exponent);
    }
    /* The digits go straight to their place in out (at most sign, "0.000"
     * and 17 digits, so put_digits' spare bytes stay inside the
     * API_DOUBLE_TEXT_MAX + 1 the caller provides); where a '.' follows
     * the first exp10 + 1 digits they are written one byte to the right
     * and those digits moved back over the gap. */
    const int nd = (int)decimalLength17(v.mantissa);
    const int exp10 = v.exponent + nd - 1;
    if (exp10 < FIXED_EXP_MIN || exp10 > FIXED_EXP_MAX) {
        /* D.DDDeX, or DeX for one digit */
        put_digits(o + 1, v.mantissa, nd);
        o[0] = o[1];
        if (nd > 1) {
            o[1] = '.';
            o += nd + 1;
        } else {
            o += 1;
        }
        *o++ = 'e';
        o += put_exponent(o, exp10);
    } else if (exp10 < 0) {
        /* 0.000DDD: at most three zeros after the point */
        memcpy(o, "0.000", 5);
        o += 1 - exp10;
        put_digits(o, v.mantissa, nd);
        o += nd;
    } else if (exp10 < nd - 1) {
        /* D DDD . DDD */
        put_digits(o + 1, v.mantissa, nd);
        for (int i = 0; i <= exp10; i++)
            o[i] = o[i + 1];
        o[exp10 + 1] = '.';
        o += nd + 1;
    } else {
        /* all digits before the point, zeros to fill, ".0" */
        put_digits(o, v.mantissa, nd);
        o += nd;
        for (int z = nd - 1; z < exp10; z++)
            *o++ = '0';
        *o++ = '.';
        *o++ = '0';
    }
    *o = '\0';
    return (size_t)(o - out);
}

void api_text_init(api_text_t *t)
{
    t->data = NULL;
    t->len = t->cap = 0;
    t->failed = 0;
}

void api_text_free(api_text_t *t)
{
    free(t->data);
    api_text_init(t);
}

int api_text_reserve(api_text_t *t, size_t extra)
{
    if (t->failed)
        return -1;
    if (t->len + extra + 1 <= t->cap)
        return 0;
    size_t cap = t->cap ? t->cap : 256;
    while (cap < t->len + extra + 1)
        cap *= 2;
    char *d = realloc(t->data, cap);
    if (!d) {
        t->failed = 1;
        return -1;
    }
    t->data = d;
    t->cap = cap;
    return 0;
}

void api_text_append(api_text_t *t, const char *s, size_t n)
{
    if (api_text_reserve(t, n) != 0)
        return;
    memcpy(t->data + t->len, s, n);
    t->len += n;
    t->data[t->len] = '\0';
}

void api_text_puts(api_text_t *t, const char *s)
{
    api_text_append(t, s, strlen(s));
}

void api_text_double(api_text_t *t, double x)
{
    if (api_text_reserve(t, API_DOUBLE_TEXT_MAX) != 0)
        return;
    t->len += api_format_double(x, t->data + t->len);
}

void api_text_int(api_text_t *t, long long v)
{
    if (api_text_reserve(t, 24) != 0)
        return;
    t->len += (size_t)sprintf(t->data + t->len, "%lld", v);
}

int api_text_pairs(api_text_t *t, const double (*p)[2], size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(p[i][0]) || !isfinite(p[i][1]))
            return 0;
    /* "[a,b]," a pair, and the brackets around the list */
    if (api_text_reserve(t, n * (2 * API_DOUBLE_TEXT_MAX + 4) + 2) != 0)
        return 1; /* `failed` is set: the finish reports it */
    char *o = t->data + t->len;
    *o++ = '[';
    for (size_t i = 0; i < n; i++) {
        if (i)
            *o++ = ',';
        *o++ = '[';
        o += api_format_double(p[i][0], o);
        *o++ = ',';
        o += api_format_double(p[i][1], o);
        *o++ = ']';
    }
    *o++ = ']';
    *o = '\0';
    t->len = (size_t)(o - t->data);
    return 1;
}

int api_text_write_pairs(api_text_t *t, const void *pairs)
{
    const api_text_pairs_t *pp = pairs;
    return api_text_pairs(t, pp->p, pp->n);
}

void api_text_string(api_text_t *t, const char *s, size_t n)
{
    api_text_append(t, "\"", 1);
    size_t run = 0; /* start of the pending unescaped run */
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        if (c >= 0x20 && c != '"' && c != '\\')
            continue;
        api_text_append(t, s + run, i - run);
        run = i + 1;
        char esc[8];
        switch (c) {
        case '"': api_text_append(t, "\\\"", 2); break;
        case '\\': api_text_append(t, "\\\\", 2); break;
        case '\b': api_text_append(t, "\\b", 2); break;
        case '\f': api_text_append(t, "\\f", 2); break;
        case '\n': api_text_append(t, "\\n", 2); break;
        case '\r': api_text_append(t, "\\r", 2); break;
        case '\t': api_text_append(t, "\\t", 2); break;
        default:
            snprintf(esc, sizeof esc, "\\u%04X", c);
            api_text_append(t, esc, 6);
        }
    }
    api_text_append(t, s + run, n - run);
    api_text_append(t, "\"", 1);
}

static int text_json(api_text_t *t, const json_t *json, const api_text_splice_t *sp, size_t nsp)
{
    for (size_t k = 0; k < nsp; k++)
        if (json == sp[k].at)
            return sp[k].write(t, sp[k].data);
    switch (json_typeof(json)) {
    case JSON_OBJECT: {
        api_text_append(t, "{", 1);
        const char *key;
        size_t klen;
        json_t *v;
        int first = 1;
        json_object_keylen_foreach((json_t *)json, key, klen, v) {
            if (!first)
                api_text_append(t, ",", 1);
            first = 0;
            api_text_string(t, key, klen);
            api_text_append(t, ":", 1);
            if (!text_json(t, v, sp, nsp))
                return 0;
        }
        api_text_append(t, "}", 1);
        break;
    }
    case JSON_ARRAY: {
        api_text_append(t, "[", 1);
        size_t n = json_array_size(json);
        for (size_t i = 0; i < n; i++) {
            if (i)
                api_text_append(t, ",", 1);
            if (!text_json(t, json_array_get(json, i), sp, nsp))
                return 0;
        }
        api_text_append(t, "]", 1);
        break;
    }
    case JSON_STRING:
        api_text_string(t, json_string_value(json), json_string_length(json));
        break;
    case JSON_INTEGER:
        api_text_int(t, (long long)json_integer_value(json));
        break;
    case JSON_REAL:
        api_text_double(t, json_real_value(json));
        break;
    case JSON_TRUE:
        api_text_append(t, "true", 4);
        break;
    case JSON_FALSE:
        api_text_append(t, "false", 5);
        break;
    case JSON_NULL:
        api_text_append(t, "null", 4);
        break;
    }
    return 1;
}

void api_text_json(api_text_t *t, const json_t *json)
{
    text_json(t, json, NULL, 0);
}

int api_text_json_splice(api_text_t *t, const json_t *json, const api_text_splice_t *splices,
                         size_t n)
{
    return text_json(t, json, splices, n);
}

char *api_text_finish(api_text_t *t, size_t *len)
{
    if (t->failed || api_text_reserve(t, 0) != 0) {
        api_text_free(t);
        return NULL;
    }
    char *d = t->data;
    if (len)
        *len = t->len;
    api_text_init(t);
    return d;
}

char *api_json_dump(const json_t *json, size_t *len)
{
    api_text_t t;
    api_text_init(&t);
    api_text_json(&t, json);
    return api_text_finish(&t, len);
}
