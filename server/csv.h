/* csv: the CSV form (RFC 4180, header row, CRLF line ends) of the answers
 * that are tables, made from the JSON answer text (computed or cached; the
 * server stores the CSV beside it), so both forms hold the same numbers:
 *   /v1/sweep             one row per amplitude: amplitude, then for each
 *                         method answered (exact, bvi, cbvi) <method>_x,
 *                         <method>_y, <method>_theta;
 *   /v1/height-functions  one row per grid node, phi2 rows in order and phi1
 *                         within each: phi1, phi2, then H_<c> for each
 *                         component answered;
 *   /v1/connection        one row per shape, in request order: phi1, phi2,
 *                         A_<r>_<k> (row r of x, y, theta; column k = 1, 2 for
 *                         phi1, phi2), then with derivatives dA_dphi1_<r>_<k>
 *                         and dA_dphi2_<r>_<k>, then with metric G_<i><j> and
 *                         dG_dphi1_<i><j>, dG_dphi2_<i><j>.
 * Every number is written in the shortest text that reads back to the same
 * double (api_format_double).  The shapes of /v1/connection are not in its
 * answer: they are read from the request body. */
#ifndef SRV_CSV_H
#define SRV_CSV_H

#include <stddef.h>

#define SRV_CSV_CONTENT_TYPE "text/csv; charset=utf-8; header=present"

/* The CSV of the JSON answer `json` to `request` at `path`, malloc'd into
 * *out (NUL-terminated, *out_len bytes without it).  0 on success; -1 when
 * the answer does not have the table's shape or memory ran out. */
int srv_csv_answer(const char *path, const char *request, size_t request_len, const char *json,
                   size_t json_len, char **out, size_t *out_len);

/* The ETag of the CSV form of an answer whose JSON ETag is `json_etag`
 * (quoted): another strong validator ("<64 hex>", SHA-256 of the
 * representation's name and the JSON ETag), as the two bodies differ. */
void srv_csv_etag(const char *json_etag, char out[68]);

#endif
