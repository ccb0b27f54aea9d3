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
    static const char *const names[] = {
        [GD_OK] = "ok",
        [GD_EINVAL] = "invalid argument",
        [GD_ENOCONV] = "did not converge",
        [GD_ESINGULAR] = "singular",
        [GD_ELIMIT] = "limit exceeded",
        [GD_ENOMEM] = "out of memory",
        [GD_ECANCELLED] = "cancelled",
    };
    if ((int)status < 0 || (size_t)status >= sizeof names / sizeof names[0] || !names[status])
        return "unknown";
    return names[status];
}
