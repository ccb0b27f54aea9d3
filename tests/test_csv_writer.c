/* test_csv_writer: the one RFC 4180 writer (api/csv.h) that the table
 * endpoints' csv hooks and the job results' CSV use.
 *
 * The expected texts follow RFC 4180 section 2: cells separated by commas,
 * rows ended by CRLF (rule 1), a field holding a comma, a double quote or a
 * line break enclosed in double quotes (rule 6), a double quote inside one
 * doubled (rule 7), other fields written as they are.  Numbers are the
 * shortest round-trip text of api_format_double (test_json_text checks that
 * form against strtod and "%.*g"); api_csv_answer runs an endpoint's hook on
 * the JSON answer text and the request body as the server hands them over. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "api.h"
#include "csv.h"

/* The text written so far (the buffer stays owned by t). */
static const char *text_of(const api_text_t *t) { return t->data ? t->data : ""; }

static void test_text_cells_quoted_as_rfc4180(void **state)
{
    (void)state;
    api_text_t t;
    api_text_init(&t);
    api_csv_t csv;
    api_csv_start(&csv, &t);
    api_csv_text(&csv, "plain");
    api_csv_text(&csv, "a,b");
    api_csv_text(&csv, "say \"hi\"");
    api_csv_text(&csv, "two\nlines");
    api_csv_text(&csv, "cr\r");
    api_csv_text(&csv, "");
    api_csv_text(&csv, "\"");
    api_csv_end_row(&csv);
    api_csv_text(&csv, "next");
    api_csv_end_row(&csv);
    assert_false(t.failed);
    assert_string_equal(text_of(&t), "plain,\"a,b\",\"say \"\"hi\"\"\",\"two\nlines\",\"cr\r\",,\"\"\"\"\r\n"
                                     "next\r\n");
    api_text_free(&t);
}

static void test_number_cells_shortest(void **state)
{
    (void)state;
    api_text_t t;
    api_text_init(&t);
    api_csv_t csv;
    api_csv_start(&csv, &t);
    api_csv_double(&csv, 0.1);
    api_csv_double(&csv, 2.0);
    api_csv_double(&csv, -1e-7);
    json_t *i = json_integer(3), *r = json_real(0.5), *s = json_string("1");
    /* an integer JSON number is written as the double it is */
    assert_int_equal(api_csv_number(&csv, i), 0);
    assert_int_equal(api_csv_number(&csv, r), 0);
    /* not a number: nothing written, -1 */
    assert_int_equal(api_csv_number(&csv, s), -1);
    assert_int_equal(api_csv_number(&csv, NULL), -1);
    api_csv_end_row(&csv);
    assert_string_equal(text_of(&t), "0.1,2.0,-1e-7,3.0,0.5\r\n");
    json_decref(i);
    json_decref(r);
    json_decref(s);
    api_text_free(&t);
}

static void test_json_cells(void **state)
{
    (void)state;
    api_text_t t;
    api_text_init(&t);
    api_csv_t csv;
    api_csv_start(&csv, &t);
    json_t *row = json_pack("[n, i, f, s, s, b, b, [i, s], {s: f}]", 42, 0.25, "middle", "x,y", 1,
                            0, 1, "a", "k", 1.0);
    api_csv_json(&csv, NULL); /* a member the answer does not have */
    for (size_t k = 0; k < json_array_size(row); k++)
        api_csv_json(&csv, json_array_get(row, k));
    api_csv_end_row(&csv);
    assert_string_equal(text_of(&t),
                        ",,42,0.25,middle,\"x,y\",true,false,\"[1,\"\"a\"\"]\",\"{\"\"k\"\":1.0}\"\r\n");
    json_decref(row);
    api_text_free(&t);
}

/* A hook like the endpoints': one column from the request, one from the answer. */
static int two_columns(const json_t *request, const json_t *answer, api_csv_t *csv)
{
    const json_t *in = json_object_get(request, "in"), *out = json_object_get(answer, "out");
    if (json_array_size(in) != json_array_size(out))
        return -1;
    api_csv_text(csv, "in");
    api_csv_text(csv, "out");
    api_csv_end_row(csv);
    for (size_t i = 0; i < json_array_size(in); i++) {
        if (api_csv_number(csv, json_array_get(in, i)) != 0 ||
            api_csv_number(csv, json_array_get(out, i)) != 0)
            return -1;
        api_csv_end_row(csv);
    }
    return 0;
}

static void test_answer_through_hook(void **state)
{
    (void)state;
    api_endpoint_t ep = {.method = "POST", .path = "/v1/test", .csv = two_columns};
    static const char req[] = "{\"in\": [1, 0.5]}", ans[] = "{\"out\":[0.1,1e21]}";
    char *out = NULL;
    size_t len = 0;
    assert_int_equal(api_csv_answer(&ep, req, strlen(req), ans, strlen(ans), &out, &len), 0);
    assert_string_equal(out, "in,out\r\n1.0,0.1\r\n0.5,1e21\r\n");
    assert_int_equal(len, strlen(out));
    free(out);
    /* the answer does not have the table's shape */
    static const char short_ans[] = "{\"out\":[0.1]}";
    assert_int_equal(api_csv_answer(&ep, req, strlen(req), short_ans, strlen(short_ans), &out, &len), -1);
    assert_null(out);
    assert_int_equal(len, 0);
    /* not JSON, or no request */
    assert_int_equal(api_csv_answer(&ep, req, strlen(req), "nope", 4, &out, &len), -1);
    assert_int_equal(api_csv_answer(&ep, NULL, 0, ans, strlen(ans), &out, &len), -1);
    /* an endpoint without a CSV form */
    ep.csv = NULL;
    assert_int_equal(api_csv_answer(&ep, req, strlen(req), ans, strlen(ans), &out, &len), -1);
    assert_null(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_text_cells_quoted_as_rfc4180),
        cmocka_unit_test(test_number_cells_shortest),
        cmocka_unit_test(test_json_cells),
        cmocka_unit_test(test_answer_through_hook),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
