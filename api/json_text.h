/* json_text: how answers are written as JSON text.
 *
 * Every double is printed in the shortest form that reads back to the same
 * double (Ryu, third_party/ryu): 0.1, not 0.10000000000000001.  The layout
 * follows jansson's own dump so that answers read the same whichever path
 * wrote them: a real always carries a '.' or an exponent (2.0, not 2, so
 * it decodes as a real), exponents have no '+' and no leading zeros (1e-7,
 * 1e21), and fixed notation is used for decimal exponents -4 .. 16 as
 * "%.17g" does.  Non-finite values have no JSON form; they are written as
 * null (answers never contain them: endpoints reject them before).
 *
 * The cache key's canonical form keeps its own exact rule (server/http.c);
 * this is only the answers' rule. */
#ifndef API_JSON_TEXT_H
#define API_JSON_TEXT_H

#include <jansson.h>
#include <stddef.h>

/* Longest text api_format_double writes, without the NUL. */
#define API_DOUBLE_TEXT_MAX 25

/* Writes x into out (at least API_DOUBLE_TEXT_MAX + 1 bytes), NUL-terminated;
 * returns the length. */
size_t api_format_double(double x, char *out);

/* A growable text buffer.  On allocation failure `failed` is set and later
 * appends do nothing, so encoders check once at the end. */
typedef struct {
    char *data;
    size_t len, cap;
    int failed;
} api_text_t;

void api_text_init(api_text_t *t);
void api_text_free(api_text_t *t);
/* Make room for `extra` more bytes; 0 on success. */
int api_text_reserve(api_text_t *t, size_t extra);
void api_text_append(api_text_t *t, const char *s, size_t n);
void api_text_puts(api_text_t *t, const char *s);
void api_text_double(api_text_t *t, double x);
void api_text_int(api_text_t *t, long long v);
/* A JSON string literal with jansson's escapes. */
void api_text_string(api_text_t *t, const char *s, size_t n);
/* Appends json compactly, members in their stored order. */
void api_text_json(api_text_t *t, const json_t *json);
/* [[a, b], ...] of n pairs, as jansson would write an array of two-real
 * arrays; 0, and nothing written, when a value is not finite (a point list
 * has no null form: the answer is a 500 instead). */
int api_text_pairs(api_text_t *t, const double (*p)[2], size_t n);
/* A value written by a function instead of from json_t: large arrays
 * (grids, samples, point lists) go straight into the text, never through
 * json_t.  `at` is a placeholder value in the document, matched by
 * identity (a fresh json_object() is unique); write appends the value's
 * JSON text and returns 1, or 0 to stop (it records why itself). */
typedef struct {
    const json_t *at;
    int (*write)(api_text_t *t, const void *data);
    const void *data;
} api_text_splice_t;
/* api_text_json with the n placeholders written by their functions; 0 when
 * one of them returned 0. */
int api_text_json_splice(api_text_t *t, const json_t *json, const api_text_splice_t *splices,
                         size_t n);
/* A point list written in a splice's place: {at, api_text_write_pairs,
 * &pairs} with pairs an api_text_pairs_t (0 on a non-finite value). */
typedef struct {
    const double (*p)[2];
    size_t n;
} api_text_pairs_t;
int api_text_write_pairs(api_text_t *t, const void *pairs);
/* Hands over the NUL-terminated text (caller frees) and its length; NULL
 * (and the buffer freed) when an allocation failed. */
char *api_text_finish(api_text_t *t, size_t *len);

/* json as compact text (members in stored order, reals shortest), malloc'd
 * and NUL-terminated; NULL on allocation failure. */
char *api_json_dump(const json_t *json, size_t *len);

#endif
