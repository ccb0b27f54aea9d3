/* csv: the one RFC 4180 writer of gaitd, on api_text_t.  It writes the CSV
 * form of the answers that are tables (an endpoint's optional `csv` hook,
 * api/api.h, next to its JSON encoder) and the job results' CSV tables
 * (server/jobs.c).
 *
 * Cells are separated by commas and rows end in CRLF; a text cell is quoted
 * when it holds a comma, a quote or a line break, with its quotes doubled.
 * Every number is written in the shortest text that reads back to the same
 * double (api_format_double), so a cell and the JSON member it comes from
 * are the same double. */
#ifndef API_CSV_H
#define API_CSV_H

#include <jansson.h>
#include <stddef.h>

#include "json_text.h"

/* The media type of every CSV gaitd answers (always with a header row). */
#define API_CSV_CONTENT_TYPE "text/csv; charset=utf-8; header=present"

/* A CSV table being written into `text` (which owns the memory; its
 * `failed` flag says whether memory ran out). */
typedef struct {
    api_text_t *text;
    int in_row;            /* a cell was written on the current row */
} api_csv_t;

void api_csv_start(api_csv_t *csv, api_text_t *text);
/* A text cell, quoted as RFC 4180 needs. */
void api_csv_text(api_csv_t *csv, const char *s);
/* A number cell. */
void api_csv_double(api_csv_t *csv, double x);
/* A number cell from a JSON number (an integer is written as the double it
 * is); -1 (nothing written) when v is not a number. */
int api_csv_number(api_csv_t *csv, const json_t *v);
/* A cell holding a JSON value as it is: NULL or null an empty cell,
 * integers in decimal, reals as api_csv_double, strings as text cells,
 * true/false, arrays and objects as their compact JSON text (quoted). */
void api_csv_json(api_csv_t *csv, const json_t *v);
void api_csv_end_row(api_csv_t *csv);

struct api_endpoint;
/* The CSV form of endpoint ep's JSON answer text `json` (computed or
 * cached) to the request body `request` as sent (NULL: none), made by
 * ep->csv: malloc'd into *out (NUL-terminated, *out_len bytes without it).
 * 0 on success; -1 when ep has no CSV form, the answer does not have the
 * table's shape or memory ran out. */
int api_csv_answer(const struct api_endpoint *ep, const char *request, size_t request_len,
                   const char *json, size_t json_len, char **out, size_t *out_len);

#endif
