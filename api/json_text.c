/* json_text: shortest round-trip numbers and compact JSON text for answers
 * (see json_text.h).  Ryu gives the shortest decimal digits as
 * "d.dddE[-]x"; rewriting that into JSON costs a few dozen nanoseconds and
 * keeps the vendored code untouched. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json_text.h"
#include "ryu/ryu.h"

/* Decimal exponents written in fixed notation, as "%.17g" chooses. */
#define FIXED_EXP_MIN (-4)
#define FIXED_EXP_MAX 16

size_t api_format_double(double x, char *out)
{
    if (!isfinite(x)) {
        memcpy(out, "null", 5);
        return 4;
    }
    char sci[32];
    int n = d2s_buffered_n(x, sci);
    sci[n] = '\0';
    /* sci: [-]D[.DDD]E[-]X */
    const char *p = sci;
    size_t o = 0;
    if (*p == '-') {
        out[o++] = '-';
        p++;
    }
    char digits[20];
    int nd = 0;
    for (; *p && *p != 'E'; p++)
        if (*p != '.')
            digits[nd++] = *p;
    int exp10 = *p == 'E' ? atoi(p + 1) : 0;
    /* Ryu writes zero as 0E0; so does this path ("0.0"). */
    if (exp10 < FIXED_EXP_MIN || exp10 > FIXED_EXP_MAX) {
        out[o++] = digits[0];
        if (nd > 1) {
            out[o++] = '.';
            memcpy(out + o, digits + 1, (size_t)(nd - 1));
            o += (size_t)(nd - 1);
        }
        o += (size_t)sprintf(out + o, "e%d", exp10);
        return o;
    }
    if (exp10 < 0) {
        out[o++] = '0';
        out[o++] = '.';
        for (int z = -1; z > exp10; z--)
            out[o++] = '0';
        memcpy(out + o, digits, (size_t)nd);
        o += (size_t)nd;
    } else {
        int before = exp10 + 1; /* digits before the point */
        for (int i = 0; i < before; i++)
            out[o++] = i < nd ? digits[i] : '0';
        out[o++] = '.';
        if (nd > before) {
            memcpy(out + o, digits + before, (size_t)(nd - before));
            o += (size_t)(nd - before);
        } else {
            out[o++] = '0';
        }
    }
    out[o] = '\0';
    return o;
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

void api_text_json(api_text_t *t, const json_t *json)
{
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
            api_text_json(t, v);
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
            api_text_json(t, json_array_get(json, i));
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
