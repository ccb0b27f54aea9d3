/* test_api_csv: tabular answers as CSV over HTTP (server/negotiate.c, the
 * endpoints' csv hooks and api/csv.c) against the real daemon.
 *
 * With Accept: text/csv, /v1/sweep, /v1/height-functions and /v1/connection
 * answer text/csv; charset=utf-8; header=present (RFC 4180: a header row,
 * CRLF line ends), one row per amplitude, grid node or shape.  Each CSV is
 * parsed here and every cell compared, as a double, with the same request's
 * JSON answer (the shapes of /v1/connection with the request), and its text
 * must be the shortest round-trip form (api_format_double).  The CSV has its
 * own ETag, both forms carry Vary: Accept, and asking for one form never
 * changes the other's answer or ETag; a large CSV is gzip-compressed for a
 * client that accepts it.  Accept is
 * negotiated with q-values as RFC 9110 12.5.1 says (most specific range
 * first; a tie or no Accept is JSON); an Accept that allows none of an
 * endpoint's forms is a 406 problem+json, on every /v1 endpoint. */
#define _GNU_SOURCE
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include <cmocka.h>
#include <zlib.h>

#include "daemon.h"
#include "json_text.h"

#define CSV_CT "text/csv; charset=utf-8; header=present"

static td_daemon_t daemon_;

static int setup(void **state)
{
    (void)state;
    return td_daemon_start(&daemon_, "--workers 2 --cache :memory:");
}

static int teardown(void **state)
{
    (void)state;
    return td_daemon_stop(&daemon_) == 0 ? 0 : -1;
}

/* POST json with Content-Type: application/json and up to three more header lines. */
static void post_with(const char *path, const char *json, const char *h1, const char *h2,
                      td_response_t *r)
{
    const char *h[] = {"Content-Type: application/json", h1, h2, NULL};
    if (!h1)
        h[1] = NULL;
    else if (!h2)
        h[2] = NULL;
    assert_int_equal(td_request(&daemon_, "POST", path, h, json, r), 0);
}

/* ---- a strict RFC 4180 reader for what the daemon writes ---- */

typedef struct {
    char ***cells;   /* rows of cells */
    size_t *n_cells;
    size_t n_rows;
} csv_t;

/* Every line ends with CRLF, no quoted field (the columns are identifiers
 * and numbers), every row has the header's number of cells. */
static void csv_parse(const td_response_t *r, csv_t *out)
{
    memset(out, 0, sizeof *out);
    assert_true(r->body_len >= 2);
    assert_memory_equal(r->body + r->body_len - 2, "\r\n", 2);
    assert_null(memchr(r->body, '"', r->body_len));
    const char *p = r->body, *end = r->body + r->body_len;
    while (p < end) {
        const char *eol = memchr(p, '\r', (size_t)(end - p));
        assert_non_null(eol);
        assert_true(eol + 1 < end && eol[1] == '\n');
        assert_null(memchr(p, '\n', (size_t)(eol - p)));
        out->cells = realloc(out->cells, (out->n_rows + 1) * sizeof *out->cells);
        out->n_cells = realloc(out->n_cells, (out->n_rows + 1) * sizeof *out->n_cells);
        assert_non_null(out->cells);
        assert_non_null(out->n_cells);
        char **row = NULL;
        size_t n = 0;
        const char *c = p;
        for (;;) {
            const char *comma = memchr(c, ',', (size_t)(eol - c));
            const char *e = comma ? comma : eol;
            row = realloc(row, (n + 1) * sizeof *row);
            assert_non_null(row);
            row[n++] = strndup(c, (size_t)(e - c));
            if (!comma)
                break;
            c = comma + 1;
        }
        out->cells[out->n_rows] = row;
        out->n_cells[out->n_rows] = n;
        out->n_rows++;
        p = eol + 2;
    }
    assert_true(out->n_rows >= 1);
    for (size_t i = 1; i < out->n_rows; i++)
        assert_int_equal(out->n_cells[i], out->n_cells[0]);
}

static void csv_free(csv_t *c)
{
    for (size_t i = 0; i < c->n_rows; i++) {
        for (size_t k = 0; k < c->n_cells[i]; k++)
            free(c->cells[i][k]);
        free(c->cells[i]);
    }
    free(c->cells);
    free(c->n_cells);
}

static void assert_header_row(const csv_t *c, const char *const *names, size_t n)
{
    if (c->n_cells[0] != n) {
        fprintf(stderr, "header has %zu columns, want %zu:", c->n_cells[0], n);
        for (size_t k = 0; k < c->n_cells[0]; k++)
            fprintf(stderr, " %s", c->cells[0][k]);
        fprintf(stderr, "\n");
    }
    assert_int_equal(c->n_cells[0], n);
    for (size_t k = 0; k < n; k++)
        assert_string_equal(c->cells[0][k], names[k]);
}

/* The cell is the JSON number v: the same double, in its shortest round-trip text. */
static void assert_cell(const csv_t *c, size_t row, size_t col, const json_t *v)
{
    assert_true(json_is_number(v));
    const char *cell = c->cells[row][col];
    char *end = NULL;
    double x = strtod(cell, &end);
    assert_true(end && *end == '\0' && end != cell);
    double want = json_number_value(v);
    if (x != want || memcmp(&x, &want, sizeof x) != 0)
        fprintf(stderr, "row %zu column %s: %s, JSON %.17g\n", row, c->cells[0][col], cell, want);
    assert_memory_equal(&x, &want, sizeof x);
    char shortest[API_DOUBLE_TEXT_MAX + 1];
    api_format_double(want, shortest);
    assert_string_equal(cell, shortest);
}

static void assert_etag_form(const char *etag)
{
    assert_non_null(etag);
    assert_int_equal(strlen(etag), 66);
    assert_true(etag[0] == '"' && etag[65] == '"');
    for (int i = 1; i < 65; i++)
        assert_true((etag[i] >= '0' && etag[i] <= '9') || (etag[i] >= 'a' && etag[i] <= 'f'));
}

static void assert_varies_on_accept(const td_response_t *r)
{
    int found = 0;
    for (size_t i = 0; i < r->n_headers; i++)
        if (strcasecmp(r->headers[i].name, "Vary") == 0 && strstr(r->headers[i].value, "Accept"))
            found = 1;
    assert_true(found);
}

/* The JSON and the CSV answer to one request: each 200 with its own
 * content type and ETag, both Vary: Accept; a repeated CSV request is a
 * cache hit with the same bytes and ETag; the JSON asked for after the CSV
 * is the same as before. */
static void both_forms(const char *path, const char *req, json_t **json, csv_t *csv)
{
    td_response_t rj, rc, rc2, rj2;
    post_with(path, req, NULL, NULL, &rj);
    if (rj.status != 200)
        fprintf(stderr, "%s: %ld %s\n", path, rj.status, rj.body);
    assert_int_equal(rj.status, 200);
    assert_string_equal(td_header(&rj, "Content-Type"), "application/json");
    assert_varies_on_accept(&rj);
    *json = td_json(&rj);
    assert_non_null(*json);

    post_with(path, req, "Accept: text/csv", NULL, &rc);
    assert_int_equal(rc.status, 200);
    assert_string_equal(td_header(&rc, "Content-Type"), CSV_CT);
    assert_varies_on_accept(&rc);
    assert_etag_form(td_header(&rc, "ETag"));
    assert_string_not_equal(td_header(&rc, "ETag"), td_header(&rj, "ETag"));
    csv_parse(&rc, csv);

    post_with(path, req, "Accept: text/csv", NULL, &rc2);
    assert_int_equal(rc2.status, 200);
    assert_string_equal(td_header(&rc2, "X-Cache"), "HIT");
    assert_string_equal(td_header(&rc2, "ETag"), td_header(&rc, "ETag"));
    assert_int_equal(rc2.body_len, rc.body_len);
    assert_memory_equal(rc2.body, rc.body, rc.body_len);

    post_with(path, req, "Accept: application/json", NULL, &rj2);
    assert_int_equal(rj2.status, 200);
    assert_string_equal(td_header(&rj2, "Content-Type"), "application/json");
    assert_string_equal(td_header(&rj2, "ETag"), td_header(&rj, "ETag"));
    assert_int_equal(rj2.body_len, rj.body_len);
    assert_memory_equal(rj2.body, rj.body, rj.body_len);
    td_response_free(&rj);
    td_response_free(&rc);
    td_response_free(&rc2);
    td_response_free(&rj2);
}

static void test_sweep_csv(void **state)
{
    (void)state;
    const char *req = "{\"model\":{\"preset\":\"purcell\"},\"family\":\"circle\","
                      "\"amplitudes\":{\"from\":0.1,\"to\":1.3,\"count\":7},"
                      "\"methods\":[\"exact\",\"bvi\",\"cbvi\"]}";
    json_t *j;
    csv_t c;
    both_forms("/v1/sweep", req, &j, &c);
    static const char *const names[] = {"amplitude", "exact_x", "exact_y", "exact_theta",
                                        "bvi_x", "bvi_y", "bvi_theta",
                                        "cbvi_x", "cbvi_y", "cbvi_theta"};
    assert_header_row(&c, names, 10);
    const json_t *amp = json_object_get(j, "amplitude");
    assert_int_equal(json_array_size(amp), 7);
    assert_int_equal(c.n_rows, 1 + 7);
    /* 0.1 is written as 0.1, not 0.10000000000000001 */
    assert_string_equal(c.cells[1][0], "0.1");
    for (size_t i = 0; i < 7; i++) {
        assert_cell(&c, 1 + i, 0, json_array_get(amp, i));
        for (size_t k = 1; k < 10; k++) {
            char method[8], comp[8];
            const char *us = strchr(names[k], '_');
            snprintf(method, sizeof method, "%.*s", (int)(us - names[k]), names[k]);
            snprintf(comp, sizeof comp, "%s", us + 1);
            assert_cell(&c, 1 + i, k, json_array_get(json_object_get(json_object_get(j, method), comp), i));
        }
    }
    csv_free(&c);
    json_decref(j);

    /* Only the methods answered get columns. */
    td_response_t r;
    post_with("/v1/sweep", "{\"model\":{\"preset\":\"purcell\"},\"family\":\"square\","
              "\"amplitudes\":{\"from\":0.5,\"to\":1,\"count\":2}}", "Accept: text/csv", NULL, &r);
    assert_int_equal(r.status, 200);
    csv_parse(&r, &c);
    static const char *const exact_only[] = {"amplitude", "exact_x", "exact_y", "exact_theta"};
    assert_header_row(&c, exact_only, 4);
    assert_int_equal(c.n_rows, 3);
    csv_free(&c);
    td_response_free(&r);
}

static void test_height_functions_csv(void **state)
{
    (void)state;
    const char *req = "{\"model\":{\"preset\":\"purcell\"},\"components\":[\"theta\",\"x\"],"
                      "\"grid\":{\"phi1\":{\"from\":-2,\"to\":2,\"count\":5},"
                      "\"phi2\":{\"from\":-1.5,\"to\":1.5,\"count\":4}}}";
    json_t *j;
    csv_t c;
    both_forms("/v1/height-functions", req, &j, &c);
    /* the components in the order answered */
    const json_t *h = json_object_get(j, "height");
    const char *keys[2];
    size_t nk = 0;
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)h, key, v) {
        assert_true(nk < 2);
        keys[nk++] = key;
    }
    assert_int_equal(nk, 2);
    char n2[16], n3[16];
    snprintf(n2, sizeof n2, "H_%s", keys[0]);
    snprintf(n3, sizeof n3, "H_%s", keys[1]);
    const char *names[] = {"phi1", "phi2", n2, n3};
    assert_header_row(&c, names, 4);
    const json_t *p1 = json_object_get(j, "phi1"), *p2 = json_object_get(j, "phi2");
    assert_int_equal(json_array_size(p1), 5);
    assert_int_equal(json_array_size(p2), 4);
    assert_int_equal(c.n_rows, 1 + 5 * 4);
    /* phi2 rows in order, phi1 within each: height.<c>[j][i] at (phi1[i], phi2[j]) */
    size_t row = 1;
    for (size_t jj = 0; jj < 4; jj++)
        for (size_t i = 0; i < 5; i++, row++) {
            assert_cell(&c, row, 0, json_array_get(p1, i));
            assert_cell(&c, row, 1, json_array_get(p2, jj));
            for (size_t k = 0; k < 2; k++)
                assert_cell(&c, row, 2 + k,
                            json_array_get(json_array_get(json_object_get(h, keys[k]), jj), i));
        }
    csv_free(&c);
    json_decref(j);
}

static void check_connection(const char *req, const json_t *shapes, int derivatives, int metric)
{
    json_t *j;
    csv_t c;
    both_forms("/v1/connection", req, &j, &c);
    static const char *const rows[] = {"x", "y", "theta"};
    const char *names[64];
    char store[64][32];
    const char *members[6];
    int dims[6];
    size_t nm = 0, n = 0;
    names[n++] = "phi1";
    names[n++] = "phi2";
    members[nm] = "A", dims[nm++] = 3;
    if (derivatives) {
        members[nm] = "dA_dphi1", dims[nm++] = 3;
        members[nm] = "dA_dphi2", dims[nm++] = 3;
    }
    if (metric) {
        members[nm] = "G", dims[nm++] = 2;
        if (derivatives) {
            members[nm] = "dG_dphi1", dims[nm++] = 2;
            members[nm] = "dG_dphi2", dims[nm++] = 2;
        }
    }
    for (size_t m = 0; m < nm; m++)
        for (int r = 0; r < dims[m]; r++)
            for (int k = 0; k < 2; k++) {
                if (dims[m] == 3)
                    snprintf(store[n], sizeof store[n], "%s_%s_%d", members[m], rows[r], k + 1);
                else
                    snprintf(store[n], sizeof store[n], "%s_%d%d", members[m], r + 1, k + 1);
                names[n] = store[n];
                n++;
            }
    assert_header_row(&c, names, n);
    /* every matrix member of the answer has its columns, no other */
    for (size_t m = 0; m < 6; m++) {
        static const char *const all[] = {"A", "dA_dphi1", "dA_dphi2", "G", "dG_dphi1", "dG_dphi2"};
        int listed = 0;
        for (size_t q = 0; q < nm; q++)
            listed |= strcmp(members[q], all[m]) == 0;
        assert_int_equal(json_object_get(j, all[m]) != NULL, listed);
    }
    size_t ns = json_array_size(shapes);
    assert_int_equal(c.n_rows, 1 + ns);
    for (size_t i = 0; i < ns; i++) {
        assert_cell(&c, 1 + i, 0, json_array_get(json_array_get(shapes, i), 0));
        assert_cell(&c, 1 + i, 1, json_array_get(json_array_get(shapes, i), 1));
        size_t col = 2;
        for (size_t m = 0; m < nm; m++) {
            const json_t *mat = json_array_get(json_object_get(j, members[m]), i);
            for (int r = 0; r < dims[m]; r++)
                for (int k = 0; k < 2; k++)
                    assert_cell(&c, 1 + i, col++, json_array_get(json_array_get(mat, (size_t)r), (size_t)k));
        }
    }
    csv_free(&c);
    json_decref(j);
}

static void test_connection_csv(void **state)
{
    (void)state;
    const char *shapes_text = "[[0.1,0.2],[-1.25,0.5],[0,1],[2.5e-3,-0.7]]";
    json_t *shapes = json_loads(shapes_text, 0, NULL);
    assert_non_null(shapes);
    char req[512];
    snprintf(req, sizeof req, "{\"model\":{\"preset\":\"purcell\"},\"shapes\":%s}", shapes_text);
    check_connection(req, shapes, 0, 0);
    snprintf(req, sizeof req,
             "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"frame\":\"com_mean\","
             "\"derivatives\":true,\"shapes\":%s}", shapes_text);
    check_connection(req, shapes, 1, 0);
    snprintf(req, sizeof req,
             "{\"model\":{\"preset\":\"purcell\"},\"derivatives\":true,\"metric\":true,\"shapes\":%s}",
             shapes_text);
    check_connection(req, shapes, 1, 1);
    snprintf(req, sizeof req, "{\"model\":{\"preset\":\"purcell\"},\"metric\":true,\"shapes\":%s}",
             shapes_text);
    check_connection(req, shapes, 0, 1);
    json_decref(shapes);
}

/* A CSV of 2048 bytes or more is sent gzip-compressed to a client that
 * accepts gzip (server/gzip.h), with an ETag of its own, Vary naming both
 * Accept and Accept-Encoding; it inflates to the identity CSV.  Both forms
 * are stored beside the JSON answer: the repeat is a hit with the same bytes. */
static void test_csv_gzip(void **state)
{
    (void)state;
    const char *req = "{\"model\":{\"preset\":\"purcell\"},"
                      "\"grid\":{\"phi1\":{\"count\":12},\"phi2\":{\"count\":10}}}";
    td_response_t plain, gz, gz2;
    post_with("/v1/height-functions", req, "Accept: text/csv", "Accept-Encoding: identity", &plain);
    assert_int_equal(plain.status, 200);
    assert_true(plain.body_len >= 2048);
    assert_null(td_header(&plain, "Content-Encoding"));
    post_with("/v1/height-functions", req, "Accept: text/csv", "Accept-Encoding: gzip", &gz);
    assert_int_equal(gz.status, 200);
    assert_string_equal(td_header(&gz, "Content-Type"), CSV_CT);
    assert_string_equal(td_header(&gz, "Content-Encoding"), "gzip");
    assert_non_null(strstr(td_header(&gz, "Vary"), "Accept-Encoding"));
    assert_non_null(strstr(td_header(&gz, "Vary"), "Accept,"));
    assert_string_not_equal(td_header(&gz, "ETag"), td_header(&plain, "ETag"));
    char *out = malloc(plain.body_len + 16);
    assert_non_null(out);
    z_stream z;
    memset(&z, 0, sizeof z);
    assert_int_equal(inflateInit2(&z, 16 + MAX_WBITS), Z_OK);
    z.next_in = (unsigned char *)gz.body;
    z.avail_in = (unsigned)gz.body_len;
    z.next_out = (unsigned char *)out;
    z.avail_out = (unsigned)plain.body_len + 16;
    assert_int_equal(inflate(&z, Z_FINISH), Z_STREAM_END);
    size_t n = plain.body_len + 16 - z.avail_out;
    inflateEnd(&z);
    assert_int_equal(n, plain.body_len);
    assert_memory_equal(out, plain.body, n);
    free(out);
    post_with("/v1/height-functions", req, "Accept: text/csv", "Accept-Encoding: gzip", &gz2);
    assert_string_equal(td_header(&gz2, "X-Cache"), "HIT");
    assert_string_equal(td_header(&gz2, "ETag"), td_header(&gz, "ETag"));
    assert_int_equal(gz2.body_len, gz.body_len);
    assert_memory_equal(gz2.body, gz.body, gz.body_len);
    td_response_free(&plain);
    td_response_free(&gz);
    td_response_free(&gz2);
}

/* The Content-Type one Accept (or two Accept lines) gets from /v1/sweep;
 * NULL when the answer is a 406. */
static const char *sweep_type(const char *a1, const char *a2, char *buf, size_t n)
{
    const char *req = "{\"model\":{\"preset\":\"purcell\"},\"family\":\"circle\","
                      "\"amplitudes\":{\"from\":0.5,\"to\":1,\"count\":2}}";
    td_response_t r;
    post_with("/v1/sweep", req, a1, a2, &r);
    const char *ct = NULL;
    if (r.status == 406) {
        json_t *p = td_assert_problem(&r, 406, NULL);
        assert_string_equal(json_string_value(json_object_get(p, "type")),
                            "urn:gaitd:problem:not_acceptable");
        json_decref(p);
    } else {
        if (r.status != 200)
            fprintf(stderr, "Accept %s / %s: %ld %s\n", a1, a2, r.status, r.body);
        assert_int_equal(r.status, 200);
        snprintf(buf, n, "%s", td_header(&r, "Content-Type"));
        ct = buf;
    }
    td_response_free(&r);
    return ct;
}

#define JSON_CT "application/json"

static void expect_type(const char *a1, const char *a2, const char *want)
{
    char buf[128];
    const char *got = sweep_type(a1, a2, buf, sizeof buf);
    if (!want || !got || strcmp(got, want) != 0)
        if (want != got)
            fprintf(stderr, "%s%s%s: got %s, want %s\n", a1 ? a1 : "(no Accept)", a2 ? " + " : "",
                    a2 ? a2 : "", got ? got : "406", want ? want : "406");
    if (!want)
        assert_null(got);
    else {
        assert_non_null(got);
        assert_string_equal(got, want);
    }
}

/* RFC 9110 12.5.1: the quality of a form is that of the most specific
 * range matching it; the better quality wins; a tie, no Accept, or an
 * Accept with no media range in it gives the default (JSON). */
static void test_negotiation(void **state)
{
    (void)state;
    expect_type(NULL, NULL, JSON_CT);
    expect_type("Accept: */*", NULL, JSON_CT);
    expect_type("Accept: text/csv", NULL, CSV_CT);
    expect_type("Accept: TEXT/CSV", NULL, CSV_CT);
    expect_type("Accept: text/csv, application/json;q=0.5", NULL, CSV_CT);
    expect_type("Accept: application/json;q=0.5, text/csv", NULL, CSV_CT);
    expect_type("Accept: application/json, text/csv", NULL, JSON_CT);
    expect_type("Accept: text/csv;q=0.4, application/json;q=0.5", NULL, JSON_CT);
    expect_type("Accept: text/csv;q=0.9, */*;q=0.8", NULL, CSV_CT);
    expect_type("Accept: text/*", NULL, CSV_CT);
    expect_type("Accept: application/*;q=0.2, text/*;q=0.3", NULL, CSV_CT);
    expect_type("Accept: text/csv;charset=utf-8", NULL, CSV_CT);
    expect_type("Accept: text/csv; header=present; q=1.000", NULL, CSV_CT);
    /* a quoted parameter may hold a comma and a semicolon */
    expect_type("Accept: text/csv;x=\"a, b; c\";q=0.9, application/json;q=0.8", NULL, CSV_CT);
    /* the most specific range decides: text/csv;q=0 excludes CSV whatever */
    expect_type("Accept: text/csv;q=0, */*", NULL, JSON_CT);
    expect_type("Accept: */*;q=0.1, text/csv", NULL, CSV_CT);
    expect_type("Accept: */*;q=0.5, application/json;q=0.1", NULL, CSV_CT);
    /* one list split over two field lines */
    expect_type("Accept: application/json;q=0.2", "Accept: text/csv", CSV_CT);
    /* nothing acceptable: 406 */
    expect_type("Accept: text/csv;q=0", NULL, NULL);
    expect_type("Accept: image/png", NULL, NULL);
    expect_type("Accept: application/json;q=0, text/csv;q=0", NULL, NULL);
    expect_type("Accept: application/xml, text/html", NULL, NULL);
    /* no media range at all reads as no Accept; malformed elements are skipped */
    expect_type("Accept: nonsense", NULL, JSON_CT);
    expect_type("Accept: text/csv;q=2, application/json;q=0.1", NULL, JSON_CT);
    expect_type("Accept: text/csv;q=abc, text/csv;q=0.9", NULL, CSV_CT);

    /* A problem stays problem+json when CSV is asked for. */
    td_response_t r;
    post_with("/v1/sweep", "{\"model\":{\"preset\":\"purcell\"},\"family\":\"oval\"}",
              "Accept: text/csv", NULL, &r);
    json_decref(td_assert_problem(&r, 422, "/family"));
    td_response_free(&r);
}

/* Every other /v1 endpoint answers JSON only: an Accept that allows only
 * text/csv is a 406 problem+json, one that also allows JSON gets JSON. */
static void test_other_endpoints_406(void **state)
{
    (void)state;
    static const struct {
        const char *method, *path, *body;
        int compute_json;   /* also ask for JSON (optimal-gait takes seconds: refused only) */
    } eps[] = {
        {"GET", "/v1/models", NULL, 1},
        {"POST", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":0.5}}", 1},
        {"POST", "/v1/optimal-gait", "{\"model\":{\"preset\":\"purcell\"},\"bound\":1}", 0},
    };
    for (size_t i = 0; i < sizeof eps / sizeof eps[0]; i++) {
        td_response_t r;
        const char *only[] = {"Content-Type: application/json", "Accept: text/csv", NULL};
        assert_int_equal(td_request(&daemon_, eps[i].method, eps[i].path, eps[i].body ? only : only + 1,
                                    eps[i].body, &r), 0);
        json_t *p = td_assert_problem(&r, 406, NULL);
        assert_string_equal(json_string_value(json_object_get(p, "type")),
                            "urn:gaitd:problem:not_acceptable");
        assert_non_null(strstr(json_string_value(json_object_get(p, "detail")), "application/json"));
        json_decref(p);
        td_response_free(&r);
        if (!eps[i].compute_json)
            continue;

        const char *also[] = {"Content-Type: application/json", "Accept: text/csv, application/json;q=0.1",
                              NULL};
        assert_int_equal(td_request(&daemon_, eps[i].method, eps[i].path, eps[i].body ? also : also + 1,
                                    eps[i].body, &r), 0);
        if (r.status != 200)
            fprintf(stderr, "%s %s: %ld %s\n", eps[i].method, eps[i].path, r.status, r.body);
        assert_int_equal(r.status, 200);
        assert_string_equal(td_header(&r, "Content-Type"), "application/json");
        td_response_free(&r);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sweep_csv),
        cmocka_unit_test(test_height_functions_csv),
        cmocka_unit_test(test_connection_csv),
        cmocka_unit_test(test_csv_gzip),
        cmocka_unit_test(test_negotiation),
        cmocka_unit_test(test_other_endpoints_406),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
