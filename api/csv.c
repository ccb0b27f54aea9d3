/* csv: RFC 4180 cells on api_text_t (see csv.h), and the server's entry to
 * an endpoint's CSV hook: the JSON answer text (computed or cached) and the
 * request body are read back with jansson (its reals are exact round trips
 * of the doubles written), so the table is made from the same doubles the
 * JSON answer holds. */
#include "csv.h"

#include <stdlib.h>
#include <string.h>

#include "api.h"

void api_csv_start(api_csv_t *csv, api_text_t *text)
{
    csv->text = text;
    csv->in_row = 0;
}

static void next_cell(api_csv_t *csv)
{
    if (csv->in_row)
        api_text_append(csv->text, ",", 1);
    csv->in_row = 1;
}

/* The field s, quoted when it holds a comma, quote or line break. */
static void field(api_text_t *t, const char *s)
{
    if (!strpbrk(s, ",\"\r\n")) {
        api_text_puts(t, s);
        return;
    }
    api_text_append(t, "\"", 1);
    for (const char *run = s;;) {
        const char *q = strchr(run, '"');
        if (!q) {
            api_text_puts(t, run);
            break;
        }
        /* the run up to and including the quote, then the quote again */
        api_text_append(t, run, (size_t)(q - run) + 1);
        api_text_append(t, "\"", 1);
        run = q + 1;
    }
    api_text_append(t, "\"", 1);
}

void api_csv_text(api_csv_t *csv, const char *s)
{
    next_cell(csv);
    field(csv->text, s);
}

void api_csv_double(api_csv_t *csv, double x)
{
    next_cell(csv);
    api_text_double(csv->text, x);
}

int api_csv_number(api_csv_t *csv, const json_t *v)
{
    if (!json_is_number(v))
        return -1;
    api_csv_double(csv, json_number_value(v));
    return 0;
}

void api_csv_json(api_csv_t *csv, const json_t *v)
{
    next_cell(csv);
    if (!v || json_is_null(v))
        return;
    if (json_is_integer(v)) {
        api_text_int(csv->text, (long long)json_integer_value(v));
    } else if (json_is_real(v)) {
        api_text_double(csv->text, json_real_value(v));
    } else if (json_is_string(v)) {
        field(csv->text, json_string_value(v));
    } else if (json_is_boolean(v)) {
        api_text_puts(csv->text, json_is_true(v) ? "true" : "false");
    } else {
        char *s = api_json_dump(v, NULL);
        if (s)
            field(csv->text, s);
        else
            csv->text->failed = 1;
        free(s);
    }
}

void api_csv_end_row(api_csv_t *csv)
{
    api_text_append(csv->text, "\r\n", 2);
    csv->in_row = 0;
}

int api_csv_answer(const api_endpoint_t *ep, const char *request, size_t request_len,
                   const char *json, size_t json_len, char **out, size_t *out_len)
{
    *out = NULL;
    *out_len = 0;
    if (!ep->csv)
        return -1;
    json_t *ans = json_loadb(json, json_len, 0, NULL);
    if (!json_is_object(ans)) {
        json_decref(ans);
        return -1;
    }
    json_t *req = request ? json_loadb(request, request_len, 0, NULL) : NULL;
    api_text_t t;
    api_text_init(&t);
    api_csv_t csv;
    api_csv_start(&csv, &t);
    int rc = ep->csv(req, ans, &csv);
    json_decref(req);
    json_decref(ans);
    char *text = api_text_finish(&t, out_len);
    if (rc != 0 || !text) {
        free(text);
        *out_len = 0;
        return -1;
    }
    *out = text;
    return 0;
}
