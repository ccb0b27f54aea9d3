/* error: api_error_t, the endpoint-side error that the server turns into an
 * RFC 9457 application/problem+json answer (see api.h).  First failure wins,
 * like gd_error_t and jansson's json_error_t, so a client reads the root cause. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "api.h"

/* Length of the valid UTF-8 sequence at u (as jansson checks it: no
 * overlong forms, surrogates or code points past U+10FFFF), 0 if invalid. */
static size_t utf8_len(const unsigned char *u)
{
    unsigned c = u[0];
    if (c < 0x80)
        return 1;
    size_t n = c >= 0xc2 && c <= 0xdf ? 2 : c >= 0xe0 && c <= 0xef ? 3 : c >= 0xf0 && c <= 0xf4 ? 4 : 0;
    for (size_t k = 1; k < n; k++)
        if ((u[k] & 0xc0) != 0x80)
            return 0;
    if ((c == 0xe0 && u[1] < 0xa0) || (c == 0xed && u[1] > 0x9f) || (c == 0xf0 && u[1] < 0x90) ||
        (c == 0xf4 && u[1] > 0x8f))
        return 0;
    return n;
}

/* Make s valid UTF-8 in place: an invalid byte becomes '?'.  Member names
 * and request paths are copied into field and detail, a long multi-byte name
 * cut by the buffer ends mid-character, and jansson refuses such a string:
 * the problem answer would silently lose its "detail" or "field". */
static void make_utf8(char *s)
{
    unsigned char *u = (unsigned char *)s;
    for (size_t i = 0; u[i];) {
        size_t n = utf8_len(u + i);
        if (n) {
            i += n;
        } else {
            u[i++] = '?';
        }
    }
}

void api_error_init(api_error_t *err)
{
    if (!err)
        return;
    err->type = API_PROBLEM_NONE;
    err->status = 0;
    err->detail[0] = '\0';
    err->field[0] = '\0';
}

int api_error_set(api_error_t *err, api_problem_t type, const char *field, const char *fmt, ...)
{
    if (!err || err->status != 0)
        return 0;
    err->type = type == API_PROBLEM_NONE ? API_PROBLEM_INTERNAL : type;
    err->status = api_problem_status(err->type);
    snprintf(err->field, sizeof err->field, "%s", field ? field : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->detail, sizeof err->detail, fmt, ap);
    va_end(ap);
    make_utf8(err->field);
    make_utf8(err->detail);
    return 0;
}

int api_error_from_core(api_error_t *err, const gd_error_t *core, const char *field)
{
    if (!err || err->status != 0)
        return 0;
    if (!core || core->status == GD_OK)
        return api_error_set(err, API_PROBLEM_INTERNAL, NULL, "computation failed without a reason");

    /* Core names are relative ("links/1" or "/links/1"); join them to the
     * member's pointer with exactly one '/'. */
    char path[API_FIELD_LEN] = "";
    const char *prefix = field ? field : "";
    const char *rel = core->field;
    if (*rel || *prefix) {
        size_t plen = strlen(prefix);
        while (plen > 0 && prefix[plen - 1] == '/')
            plen--;
        while (*rel == '/')
            rel++;
        if (*rel)
            snprintf(path, sizeof path, "%.*s/%s", (int)plen, prefix, rel);
        else
            snprintf(path, sizeof path, "%.*s", (int)plen, prefix);
    }
    const char *text = core->text[0] ? core->text : gd_status_name(core->status);
    return api_error_set(err, api_problem_from_core(core->status), path[0] ? path : NULL, "%s",
                         text);
}

const char *api_core_member(char *buf, const gd_error_t *core, const api_arg_member_t *args,
                            const char *blame)
{
    const char *name = core ? core->field : "";
    while (*name == '/')
        name++;
    size_t seg = strcspn(name, "/");
    for (size_t i = 0; seg > 0 && args && args[i].arg; i++)
        if (strlen(args[i].arg) == seg && strncmp(args[i].arg, name, seg) == 0) {
            snprintf(buf, API_FIELD_LEN, "%s%s", args[i].member, name + seg);
            return buf;
        }
    snprintf(buf, API_FIELD_LEN, "%s", blame ? blame : "");
    return buf;
}

int api_error_from_core_at(api_error_t *err, const gd_error_t *core,
                           const api_arg_member_t *args, const char *blame)
{
    if (!err || err->status != 0)
        return 0;
    char member[API_FIELD_LEN];
    api_core_member(member, core, args, blame);
    /* the member is complete: core's own name is not appended again */
    gd_error_t named = core ? *core : (gd_error_t){0};
    named.field[0] = '\0';
    return api_error_from_core(err, core ? &named : NULL, member[0] ? member : NULL);
}

json_t *api_problem_json(const api_error_t *err, int status)
{
    json_t *j = json_object();
    if (!j)
        return NULL;
    char type[128];
    snprintf(type, sizeof type, "urn:gaitd:problem:%s", api_problem_slug(err->type));
    json_object_set_new(j, "type", json_string(type));
    json_object_set_new(j, "title", json_string(api_problem_title(err->type)));
    json_object_set_new(j, "status", json_integer(status));
    json_object_set_new(j, "detail", json_string(err->detail));
    if (err->field[0])
        json_object_set_new(j, "field", json_string(err->field));
    return j;
}
