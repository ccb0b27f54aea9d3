/* gd_error: the status-plus-message every core entry point returns.
 *
 * Shaped like jansson's json_error_t: the caller owns a gd_error_t, the first
 * failure fills it and later ones leave it alone, so the message a client sees
 * names the root cause, not a consequence.  `field` optionally names the
 * argument of the failing function that is to blame, in that function's own
 * terms ("links/1" of a model, "phi" of a shape), never a request member:
 * api/ maps it to the request's JSON pointer. */
#ifndef GD_ERROR_H
#define GD_ERROR_H

#include <stdarg.h>

typedef enum {
    GD_OK = 0,
    GD_EINVAL,      /* invalid argument (client error, 422) */
    GD_ENOCONV,     /* iteration or integrator did not converge */
    GD_ESINGULAR,   /* singular matrix or configuration */
    GD_ELIMIT,      /* deadline, step budget or size limit exceeded */
    GD_ENOMEM,      /* allocation failed */
    GD_ECANCELLED   /* the caller's budget was cancelled (nobody will read the answer) */
} gd_status_t;

#define GD_ERROR_FIELD_LEN 128
#define GD_ERROR_TEXT_LEN 384

typedef struct {
    gd_status_t status;
    char field[GD_ERROR_FIELD_LEN];
    char text[GD_ERROR_TEXT_LEN];
} gd_error_t;

/* Reset to "no error". */
void gd_error_init(gd_error_t *err);

/* Record a failure unless one is already recorded; returns `status` so callers
 * can write `return gd_error_set(err, GD_EINVAL, "links", "...")`.
 * err may be NULL; field may be NULL or "". */
gd_status_t gd_error_set(gd_error_t *err, gd_status_t status, const char *field,
                         const char *fmt, ...) __attribute__((format(printf, 4, 5)));

/* The status in words ("ok", "invalid argument", ...), for a message that
 * has no text of its own.  Problem types and their HTTP statuses are api's
 * (api/problem.h), not core's. */
const char *gd_status_name(gd_status_t status);

#endif
