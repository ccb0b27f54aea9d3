/* gd_error: first-failure-wins error reporting for core (see gd_error.h). */
#include "gd_error.h"

#include <stdio.h>
#include <string.h>

void gd_error_init(gd_error_t *err)
{
    if (!err)
        return;
    err->status = GD_OK;
    err->field[0] = '\0';
    err->text[0] = '\0';
}

gd_status_t gd_error_set(gd_error_t *err, gd_status_t status, const char *field,
                         const char *fmt, ...)
{
    if (!err || err->status != GD_OK)
        return status;
    err->status = status;
    snprintf(err->field, sizeof err->field, "%s", field ? field : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->text, sizeof err->text, fmt, ap);
    va_end(ap);
    return status;
}

const char *gd_status_name(gd_status_t status)
{
    switch (status) {
    case GD_OK: return "ok";
    case GD_EINVAL: return "invalid_argument";
    case GD_ENOCONV: return "did_not_converge";
    case GD_ESINGULAR: return "singular";
    case GD_ELIMIT: return "limit_exceeded";
    case GD_ENOMEM: return "out_of_memory";
    case GD_ECANCELLED: return "cancelled";
    }
    return "unknown";
}
