/* csv: JSON answers of the table endpoints as CSV (see csv.h).
 *
 * The JSON text is read back with jansson (its reals are exact round trips
 * of the doubles computed) and each number re-written with
 * api_format_double, so a CSV cell and the JSON member it comes from are the
 * same double.  Column names are plain identifiers: no field needs quoting. */
#include "csv.h"

#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json_text.h"
#include "sha256.h"

static const char *const xyz[] = {"x", "y", "theta"};

static void cell_sep(api_text_t *t, int *first)
{
    if (!*first)
        api_text_append(t, ",", 1);
    *first = 0;
}

static void name_cell(api_text_t *t, int *first, const char *name)
{
    cell_sep(t, first);
    api_text_puts(t, name);
}

/* A number cell; -1 when v is not a number. */
static int number_cell(api_text_t *t, int *first, const json_t *v)
{
    if (!json_is_number(v))
        return -1;
    cell_sep(t, first);
    api_text_double(t, json_number_value(v));
    return 0;
}

static void end_row(api_text_t *t) { api_text_append(t, "\r\n", 2); }

/* ---- /v1/sweep ---- */

static int sweep_csv(const json_t *ans, api_text_t *t)
{
    static const char *const methods[] = {"exact", "bvi", "cbvi"};
    const json_t *amp = json_object_get(ans, "amplitude");
    if (!json_is_array(amp))
        return -1;
    size_t n = json_array_size(amp);
    const json_t *series[3][3];
    int have[3];
    int first = 1;
    name_cell(t, &first, "amplitude");
    for (int m = 0; m < 3; m++) {
        const json_t *o = json_object_get(ans, methods[m]);
        have[m] = json_is_object(o);
        for (int c = 0; have[m] && c < 3; c++) {
            series[m][c] = json_object_get(o, xyz[c]);
            if (json_array_size(series[m][c]) != n)
                return -1;
            char name[32];
            snprintf(name, sizeof name, "%s_%s", methods[m], xyz[c]);
            name_cell(t, &first, name);
        }
    }
    end_row(t);
    for (size_t i = 0; i < n; i++) {
        first = 1;
        if (number_cell(t, &first, json_array_get(amp, i)) != 0)
            return -1;
        for (int m = 0; m < 3; m++)
            for (int c = 0; have[m] && c < 3; c++)
                if (number_cell(t, &first, json_array_get(series[m][c], i)) != 0)
                    return -1;
        end_row(t);
    }
    return 0;
}

/* ---- /v1/height-functions ---- */

static int height_csv(const json_t *ans, api_text_t *t)
{
    const json_t *p1 = json_object_get(ans, "phi1"), *p2 = json_object_get(ans, "phi2");
    const json_t *h = json_object_get(ans, "height");
    if (!json_is_array(p1) || !json_is_array(p2) || !json_is_object(h))
        return -1;
    size_t n1 = json_array_size(p1), n2 = json_array_size(p2), nc = json_object_size(h);
    const json_t **comp = calloc(nc ? nc : 1, sizeof *comp);
    if (!comp)
        return -1;
    int first = 1, rc = 0;
    name_cell(t, &first, "phi1");
    name_cell(t, &first, "phi2");
    size_t k = 0;
    const char *key;
    json_t *v;
    /* the components in the answer's order (the request's) */
    json_object_foreach((json_t *)h, key, v) {
        if (json_array_size(v) != n2)
            rc = -1;
        comp[k++] = v;
        char name[32];
        snprintf(name, sizeof name, "H_%s", key);
        name_cell(t, &first, name);
    }
    end_row(t);
    for (size_t j = 0; rc == 0 && j < n2; j++) {
        for (size_t c = 0; c < nc; c++)
            if (json_array_size(json_array_get(comp[c], j)) != n1)
                rc = -1;
        for (size_t i = 0; rc == 0 && i < n1; i++) {
            first = 1;
            rc |= number_cell(t, &first, json_array_get(p1, i));
            rc |= number_cell(t, &first, json_array_get(p2, j));
            for (size_t c = 0; c < nc; c++)
                rc |= number_cell(t, &first, json_array_get(json_array_get(comp[c], j), i));
            end_row(t);
        }
    }
    free(comp);
    return rc;
}

/* ---- /v1/connection ---- */

typedef struct {
    const char *member;    /* answer member: one 3x2 (A) or 2x2 (G) matrix per shape */
    const char *prefix;    /* column name prefix */
    int rows;              /* 3: x, y, theta rows named; 2: G's indices 1, 2 */
} matrix_col_t;

static int connection_csv(const json_t *ans, const json_t *shapes, api_text_t *t)
{
    static const matrix_col_t cols[] = {
        {"A", "A", 3},          {"dA_dphi1", "dA_dphi1", 3}, {"dA_dphi2", "dA_dphi2", 3},
        {"G", "G", 2},          {"dG_dphi1", "dG_dphi1", 2}, {"dG_dphi2", "dG_dphi2", 2},
    };
    enum { NCOLS = sizeof cols / sizeof cols[0] };
    const json_t *m[NCOLS];
    size_t n = json_array_size(shapes);
    if (!json_is_array(shapes) || !json_is_array(json_object_get(ans, "A")))
        return -1;
    int first = 1;
    name_cell(t, &first, "phi1");
    name_cell(t, &first, "phi2");
    for (size_t k = 0; k < NCOLS; k++) {
        m[k] = json_object_get(ans, cols[k].member);
        if (!m[k])
            continue;
        if (json_array_size(m[k]) != n)
            return -1;
        for (int r = 0; r < cols[k].rows; r++)
            for (int c = 0; c < 2; c++) {
                char name[48];
                if (cols[k].rows == 3)
                    snprintf(name, sizeof name, "%s_%s_%d", cols[k].prefix, xyz[r], c + 1);
                else
                    snprintf(name, sizeof name, "%s_%d%d", cols[k].prefix, r + 1, c + 1);
                name_cell(t, &first, name);
            }
    }
    end_row(t);
    for (size_t i = 0; i < n; i++) {
        first = 1;
        const json_t *s = json_array_get(shapes, i);
        if (number_cell(t, &first, json_array_get(s, 0)) != 0 ||
            number_cell(t, &first, json_array_get(s, 1)) != 0)
            return -1;
        for (size_t k = 0; k < NCOLS; k++) {
            if (!m[k])
                continue;
            const json_t *mat = json_array_get(m[k], i);
            for (int r = 0; r < cols[k].rows; r++)
                for (int c = 0; c < 2; c++)
                    if (number_cell(t, &first, json_array_get(json_array_get(mat, (size_t)r),
                                                              (size_t)c)) != 0)
                        return -1;
        }
        end_row(t);
    }
    return 0;
}

int srv_csv_answer(const char *path, const char *request, size_t request_len, const char *json,
                   size_t json_len, char **out, size_t *out_len)
{
    *out = NULL;
    *out_len = 0;
    json_t *ans = json_loadb(json, json_len, 0, NULL);
    if (!json_is_object(ans)) {
        json_decref(ans);
        return -1;
    }
    api_text_t t;
    api_text_init(&t);
    int rc = -1;
    if (strcmp(path, "/v1/sweep") == 0) {
        rc = sweep_csv(ans, &t);
    } else if (strcmp(path, "/v1/height-functions") == 0) {
        rc = height_csv(ans, &t);
    } else if (strcmp(path, "/v1/connection") == 0) {
        json_t *req = request ? json_loadb(request, request_len, 0, NULL) : NULL;
        rc = connection_csv(ans, json_object_get(req, "shapes"), &t);
        json_decref(req);
    }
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

void srv_csv_etag(const char *json_etag, char out[68])
{
    srv_sha256_t s;
    srv_sha256_init(&s);
    static const char repr[] = "text/csv; header=present\n";
    srv_sha256_update(&s, repr, sizeof repr - 1);
    srv_sha256_update(&s, json_etag, strlen(json_etag));
    unsigned char d[32];
    srv_sha256_final(&s, d);
    out[0] = '"';
    for (int i = 0; i < 32; i++)
        snprintf(out + 1 + 2 * i, 3, "%02x", d[i]);
    out[65] = '"';
    out[66] = '\0';
}
