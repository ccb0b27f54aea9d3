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
    int nd = (int)decimalLength17(v.mantissa);
    char dig[18];
    uint64_t q = v.mantissa;
    int i = nd;
    for (; q >= 100; q /= 100) {
        /* two digits at a time, from Ryu's table of "00".."99" */
        i -= 2;
        memcpy(dig + i, DIGIT_TABLE + 2 * (q % 100), 2);
    }
    if (q >= 10) {
        i -= 2;
        memcpy(dig + i, DIGIT_TABLE + 2 * q, 2);
    } else {
        dig[--i] = (char)('0' + q);
    }
    const char *rest = dig + 1; /* the digits after the first */
    size_t nrest = (size_t)(nd - 1);
    int exp10 = v.exponent + nd - 1;
    if (exp10 < FIXED_EXP_MIN || exp10 > FIXED_EXP_MAX) {
        *o++ = dig[0];
        if (nrest) {
            *o++ = '.';
            memcpy(o, rest, nrest);
            o += nrest;
        }
        *o++ = 'e';
        o += put_exponent(o, exp10);
    } else if (exp10 < 0) {
        /* 0.000DDD: at most three zeros after the point */
        memcpy(o, "0.000", 5);
        o += 1 - exp10;
        *o++ = dig[0];
        memcpy(o, rest, nrest);
        o += nrest;
    } else if ((size_t)exp10 < nrest) {
        /* D DDD . DDD */
        *o++ = dig[0];
        memcpy(o, rest, (size_t)exp10);
        o += exp10;
        *o++ = '.';
        memcpy(o, rest + exp10, nrest - (size_t)exp10);
        o += nrest - (size_t)exp10;
    } else {
        /* all digits before the point, zeros to fill, ".0" */
        *o++ = dig[0];
        memcpy(o, rest, nrest);
        o += nrest;
        for (size_t z = nrest; z < (size_t)exp10; z++)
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
