/* test_json_text: answers' numbers are the shortest text that reads back to
 * the same double, laid out as jansson lays out reals.
 *
 * Independent references: strtod (the C library's correctly rounded reader)
 * for the round trip; "%.*g" for the digit count (the shortest precision p
 * whose "%.{p}g" reads back is the number of significant digits a shortest
 * form has, so Ryu's digit count must equal it); jansson's own dump for the
 * layout, on doubles that need all 17 digits (where "%.17g" is already
 * shortest, both writers must agree byte for byte). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "json_text.h"

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;

/* splitmix64: a fixed sequence, so a failure reproduces. */
static uint64_t next_u64(void)
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double random_finite_double(void)
{
    for (;;) {
        uint64_t bits = next_u64();
        double x;
        memcpy(&x, &bits, sizeof x);
        if (isfinite(x))
            return x;
    }
}

static int significant_digits(const char *s)
{
    int n = 0, leading = 1;
    for (; *s && *s != 'e'; s++) {
        if (*s < '0' || *s > '9')
            continue;
        if (leading && *s == '0')
            continue;
        leading = 0;
        n++;
    }
    return n;
}

/* Significant digits of s with trailing zeros of the mantissa removed. */
static int shortest_digits_text(const char *s)
{
    char mant[64];
    size_t i = 0;
    for (; s[i] && s[i] != 'e' && i < sizeof mant - 1; i++)
        mant[i] = s[i];
    mant[i] = '\0';
    if (strchr(mant, '.')) {
        size_t k = strlen(mant);
        while (k > 0 && (mant[k - 1] == '0' || mant[k - 1] == '.')) {
            int dot = mant[k - 1] == '.';
            mant[--k] = '\0';
            if (dot)
                break;
        }
    }
    int n = significant_digits(mant);
    if (n == 0)
        return 1;
    /* integral texts: trailing zeros before the point are not significant */
    if (!strchr(mant, '.')) {
        size_t k = strlen(mant);
        while (k > 1 && mant[k - 1] == '0') {
            k--;
            n--;
        }
    }
    return n;
}

static int printf_shortest_precision(double x)
{
    char buf[64];
    for (int p = 1; p <= 17; p++) {
        snprintf(buf, sizeof buf, "%.*g", p, x);
        if (strtod(buf, NULL) == x)
            return p;
    }
    return 17;
}

static void check_one(double x)
{
    char out[API_DOUBLE_TEXT_MAX + 1];
    size_t n = api_format_double(x, out);
    assert_int_equal(n, strlen(out));
    assert_true(n <= API_DOUBLE_TEXT_MAX);
    double back = strtod(out, NULL);
    if (memcmp(&back, &x, sizeof x) != 0)
        fail_msg("%.17g -> \"%s\" reads back as %.17g", x, out, back);
    /* a real always looks like a real */
    assert_true(strchr(out, '.') != NULL || strchr(out, 'e') != NULL);
    assert_null(strchr(out, '+'));
    if (x != 0) {
        int want = printf_shortest_precision(x);
        int got = shortest_digits_text(out);
        if (want != got)
            fail_msg("%.17g -> \"%s\": %d significant digits, shortest is %d", x, out, got, want);
    }
}

static void test_edge_cases(void **state)
{
    (void)state;
    const double cases[] = {0.0, -0.0, 0.1, -0.1, 1.0, 2.0, 100.0, 1e-4, 1e-5, 1.5e-5, 0.001234,
                            1e16, 1e17, 123456789012345678.0, 9007199254740993.0, 5e-324,
                            2.2250738585072014e-308, 1.7976931348623157e308, M_PI, -M_E,
                            0.30000000000000004, 1.0 / 3.0, 299792458.0, 6.02214076e23};
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++)
        check_one(cases[i]);
    char out[API_DOUBLE_TEXT_MAX + 1];
    struct { double x; const char *text; } exact[] = {
        {0.1, "0.1"}, {-0.0, "-0.0"}, {0.0, "0.0"}, {2.0, "2.0"}, {100.0, "100.0"},
        {1e-4, "0.0001"}, {1e-5, "1e-5"}, {1.5e16, "15000000000000000.0"}, {1e17, "1e17"},
        {-2.5e-7, "-2.5e-7"}, {1.7976931348623157e308, "1.7976931348623157e308"},
        {5e-324, "5e-324"}, {0.30000000000000004, "0.30000000000000004"}, {12.5, "12.5"},
    };
    for (size_t i = 0; i < sizeof exact / sizeof *exact; i++) {
        api_format_double(exact[i].x, out);
        assert_string_equal(out, exact[i].text);
    }
    api_format_double(NAN, out);
    assert_string_equal(out, "null");
    api_format_double(-INFINITY, out);
    assert_string_equal(out, "null");
}

/* The header's layout rule written out on strings: D the shortest digits,
 * e the decimal exponent of the first. */
static void expected_layout(const char *D, int e, int negative, char *out)
{
    int nd = (int)strlen(D);
    char *o = out;
    if (negative)
        *o++ = '-';
    if (e < -4 || e > 16)
        o += sprintf(o, "%c%s%s" "e%d", D[0], nd > 1 ? "." : "", D + 1, e);
    else if (e < 0)
        o += sprintf(o, "0.%.*s%s", -e - 1, "0000", D);
    else if (e < nd - 1)
        o += sprintf(o, "%.*s.%s", e + 1, D, D + e + 1);
    else
        o += sprintf(o, "%s%.*s.0", D, e - nd + 1, "0000000000000000");
}

/* Every digit count 1..17 at every decimal exponent -7..19, both signs:
 * the text is the layout rule applied to the digits, and nothing is
 * written past API_DOUBLE_TEXT_MAX + 1 bytes.  Up to 15 digits any decimal
 * is the shortest form of the double nearest it; 16 and 17 digits come
 * from doubles whose shortest form has that many ("%.*e" gives them). */
static void test_layout_every_digit_count(void **state)
{
    (void)state;
    const char *pattern = "98765432123456789";
    for (int nd = 1; nd <= 17; nd++)
        for (int e = -7; e <= 19; e++)
            for (int neg = 0; neg < 2; neg++) {
                char D[32], text[64], want[64];
                double x;
                if (nd <= 15) {
                    snprintf(D, sizeof D, "%.*s", nd, pattern);
                    snprintf(text, sizeof text, "%s%c.%se%d", neg ? "-" : "", D[0], D + 1, e);
                    x = strtod(text, NULL);
                } else {
                    /* a double just above 1.2e(e) (where the spacing of doubles is
                     * finest within the decade) whose shortest form has nd digits */
                    x = 1.23456789 * pow(10.0, e);
                    if (neg)
                        x = -x;
                    for (int k = 0; printf_shortest_precision(x) != nd; k++) {
                        assert_true(k < 1000);
                        x = nextafter(x, INFINITY);
                    }
                    snprintf(text, sizeof text, "%.*e", nd - 1, fabs(x));
                    int ex = atoi(strchr(text, 'e') + 1);
                    if (ex != e)
                        continue;
                    D[0] = text[0];
                    memcpy(D + 1, text + 2, (size_t)nd - 1);
                    D[nd] = '\0';
                }
                expected_layout(D, e, neg, want);
                char out[API_DOUBLE_TEXT_MAX + 1 + 16];
                memset(out, '#', sizeof out);
                size_t n = api_format_double(x, out);
                for (size_t k = API_DOUBLE_TEXT_MAX + 1; k < sizeof out; k++)
                    assert_int_equal(out[k], '#');
                if (strcmp(out, want) != 0)
                    fail_msg("%d digits, exponent %d: \"%s\", want \"%s\"", nd, e, out, want);
                assert_int_equal(n, strlen(want));
            }
}

static void test_random_round_trip(void **state)
{
    (void)state;
    for (int i = 0; i < 40000; i++)
        check_one(random_finite_double());
    /* doubles of the size answers carry (uniform in [-10, 10]) */
    for (int i = 0; i < 40000; i++)
        check_one(((double)(next_u64() >> 11) * 0x1.0p-53 - 0.5) * 20.0);
}

/* Where "%.17g" is already the shortest form, jansson's dump and ours agree. */
static void test_layout_matches_jansson(void **state)
{
    (void)state;
    int compared = 0;
    for (int i = 0; i < 100000 && compared < 5000; i++) {
        double x = random_finite_double();
        if (i % 2)
            x = ((double)(next_u64() >> 11) * 0x1.0p-53 - 0.5) * 20.0;
        if (printf_shortest_precision(x) != 17)
            continue;
        json_t *a = json_pack("[f]", x);
        char *theirs = json_dumps(a, JSON_COMPACT | JSON_REAL_PRECISION(17));
        size_t len;
        char *ours = api_json_dump(a, &len);
        assert_non_null(theirs);
        assert_non_null(ours);
        if (strcmp(theirs, ours) != 0)
            fail_msg("%.17g: jansson %s, ours %s", x, theirs, ours);
        assert_int_equal(len, strlen(ours));
        free(theirs);
        free(ours);
        json_decref(a);
        compared++;
    }
    assert_true(compared >= 2000);
}

/* Whole documents: the same text as jansson's compact dump when every real
 * needs 17 digits (strings with every escape, integers, nesting, order). */
static void test_document_matches_jansson(void **state)
{
    (void)state;
    json_t *doc = json_pack("{s:s, s:[i, I, f, b, b, n], s:{s:s#, s:f}, s:[], s:{}}",
                            "z", "quote \" back \\ nl \n tab \t cr \r bs \b ff \f ctl \x01 \x1f del \x7f utf8 \xc3\xa9 /",
                            "a", -42, (json_int_t)9007199254740993LL, 0.30000000000000004, 1, 0,
                            "m", "k", "nul\0inside", (size_t)10, "q", -1.2345678901234567e-20,
                            "empty_array", "empty_object");
    assert_non_null(doc);
    char *theirs = json_dumps(doc, JSON_COMPACT | JSON_REAL_PRECISION(17));
    size_t len;
    char *ours = api_json_dump(doc, &len);
    assert_non_null(theirs);
    assert_non_null(ours);
    assert_string_equal(ours, theirs);
    free(theirs);
    free(ours);
    /* and a real that jansson prints with 17 digits comes out shortest */
    json_t *tenth = json_pack("{s:f}", "x", 0.1);
    ours = api_json_dump(tenth, &len);
    assert_string_equal(ours, "{\"x\":0.1}");
    free(ours);
    json_decref(tenth);
    json_decref(doc);
}

/* api_text_pairs writes what api_json_dump writes for the same list built
 * as json_t arrays of two reals (random doubles of every magnitude, signs
 * and zeros), and refuses a list with a non-finite value. */
static void test_pairs_match_json_dump(void **state)
{
    (void)state;
    enum { N = 300 };
    double p[N][2];
    json_t *arr = json_array();
    assert_non_null(arr);
    for (int i = 0; i < N; i++) {
        for (int k = 0; k < 2; k++) {
            p[i][k] = i == 7 ? (k ? -0.0 : 0.0) : random_finite_double();
        }
        assert_int_equal(json_array_append_new(arr, json_pack("[f,f]", p[i][0], p[i][1])), 0);
    }
    size_t len;
    char *want = api_json_dump(arr, &len);
    assert_non_null(want);
    api_text_t t;
    api_text_init(&t);
    api_text_puts(&t, "x");
    assert_int_equal(api_text_pairs(&t, (const double (*)[2])p, N), 1);
    char *got = api_text_finish(&t, &len);
    assert_non_null(got);
    assert_int_equal(len, strlen(got));
    assert_string_equal(got + 1, want);
    free(got);
    free(want);
    json_decref(arr);
    /* the empty list, and a NaN or an infinity anywhere */
    api_text_init(&t);
    assert_int_equal(api_text_pairs(&t, (const double (*)[2])p, 0), 1);
    got = api_text_finish(&t, &len);
    assert_string_equal(got, "[]");
    free(got);
    double bad[2][2] = {{1, 2}, {3, NAN}};
    api_text_init(&t);
    assert_int_equal(api_text_pairs(&t, (const double (*)[2])bad, 2), 0);
    bad[1][1] = 4;
    bad[0][0] = -INFINITY;
    assert_int_equal(api_text_pairs(&t, (const double (*)[2])bad, 2), 0);
    assert_int_equal(t.len, 0);
    api_text_free(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_edge_cases),
        cmocka_unit_test(test_layout_every_digit_count),
        cmocka_unit_test(test_random_round_trip),
        cmocka_unit_test(test_layout_matches_jansson),
        cmocka_unit_test(test_document_matches_jansson),
        cmocka_unit_test(test_pairs_match_json_dump),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
