/* static: serving the embedded dashboard and API docs (see static.h).
 *
 * Responses point into the embedded .rodata (MHD_RESPMEM_PERSISTENT): no
 * copy per request.  A fresh response object is made per request because
 * the caller adds per-request headers (CORS, Connection: close). */
#define _GNU_SOURCE
#include "static.h"
#include "http.h"
#include "api.h"
#include "json_text.h"

#include <jansson.h>
#include <microhttpd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* Directory forms that redirect to their slash form (and "/" to the
 * dashboard); a path ending in "/" serves that directory's index.html. */
static const struct {
    const char *from, *to;
} redirects[] = {
    {"/", "/dashboard/"},
    {"/dashboard", "/dashboard/"},
    {"/docs", "/docs/"},
};

static int is_static_prefix(const char *path)
{
    return strncmp(path, "/dashboard/", 11) == 0 || strncmp(path, "/docs/", 6) == 0;
}

const srv_asset_t *srv_static_find(const char *path)
{
    char buf[300];
    size_t n = strlen(path);
    if (n && path[n - 1] == '/') {
        if (n + sizeof "index.html" > sizeof buf)
            return NULL;
        memcpy(buf, path, n);
        memcpy(buf + n, "index.html", sizeof "index.html");
        path = buf;
    }
    for (const srv_asset_t *a = srv_assets; a->path; a++)
        if (strcmp(a->path, path) == 0)
            return a;
    return NULL;
}

const char *srv_static_content_type(const char *path)
{
    static const struct {
        const char *ext, *type;
    } types[] = {
        {".html", "text/html; charset=utf-8"},
        {".js", "text/javascript; charset=utf-8"},
        {".css", "text/css; charset=utf-8"},
        {".json", "application/json"},
        {".svg", "image/svg+xml"},
        {".png", "image/png"},
        {".ico", "image/x-icon"},
        {".txt", "text/plain; charset=utf-8"},
    };
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    const char *dot = strrchr(base, '.');
    if (dot)
        for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
            if (strcasecmp(dot, types[i].ext) == 0)
                return types[i].type;
    /* LICENSE, NOTICE and other extensionless files are text. */
    return "text/plain; charset=utf-8";
}

int srv_static_accepts_gzip(const char *ae)
{
    if (!ae)
        return 0;
    const char *p = ae;
    while (*p) {
        while (*p == ' ' || *p == '\t' || *p == ',')
            p++;
        const char *tok = p;
        while (*p && *p != ',' && *p != ';' && *p != ' ' && *p != '\t')
            p++;
        size_t tl = (size_t)(p - tok);
        int named = (tl == 4 && strncasecmp(tok, "gzip", 4) == 0) ||
                    (tl == 6 && strncasecmp(tok, "x-gzip", 6) == 0) || (tl == 1 && *tok == '*');
        double q = 1;
        /* Parameters up to the next comma; only q matters. */
        while (*p && *p != ',') {
            if (*p == ';') {
                p++;
                while (*p == ' ' || *p == '\t')
                    p++;
                if ((*p == 'q' || *p == 'Q') && p[1] == '=')
                    q = strtod(p + 2, NULL);
                continue;
            }
            p++;
        }
        if (named && q > 0)
            return 1;
    }
    return 0;
}

/* s with every byte outside ASCII replaced by '?' (a path that is not valid
 * UTF-8, e.g. "%ff", would not make a JSON string). */
static void ascii_copy(char *out, size_t n, const char *s)
{
    size_t i = 0;
    for (; s[i] && i + 1 < n; i++)
        out[i] = (unsigned char)s[i] < 0x80 ? s[i] : '?';
    out[i] = '\0';
}

/* The problem+json answer (RFC 9457) for a path under the dashboard's or the
 * docs' prefix: the same object as every other problem of the service
 * (api_problem_json), with the request path as its instance. */
static struct MHD_Response *problem_response(const char *path, api_problem_t type,
                                             const char *detail)
{
    char safe_path[320], safe_detail[sizeof ((api_error_t *)0)->detail];
    ascii_copy(safe_path, sizeof safe_path, path);
    ascii_copy(safe_detail, sizeof safe_detail, detail);
    api_error_t err;
    api_error_init(&err);
    api_error_set(&err, type, NULL, "%s", safe_detail);
    json_t *j = api_problem_json(&err, api_problem_status(type));
    if (j)
        json_object_set_new(j, "instance", json_string(safe_path));
    char *body = j ? api_json_dump(j, NULL) : NULL;
    json_decref(j);
    if (!body)
        return NULL;
    struct MHD_Response *r = MHD_create_response_from_buffer(strlen(body), body, MHD_RESPMEM_MUST_FREE);
    if (!r) {
        free(body);
        return NULL;
    }
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, "application/problem+json");
    return r;
}

int srv_static_answer(struct MHD_Connection *c, const char *method, const char *path,
                      struct MHD_Response **resp)
{
    *resp = NULL;
    const char *location = NULL;
    for (size_t i = 0; i < sizeof redirects / sizeof redirects[0]; i++)
        if (strcmp(path, redirects[i].from) == 0)
            location = redirects[i].to;
    const srv_asset_t *a = location ? NULL : srv_static_find(path);
    if (!location && !a && !is_static_prefix(path))
        return 0;
    int get = strcmp(method, "GET") == 0 || strcmp(method, "HEAD") == 0;
    if (strcmp(method, "OPTIONS") == 0 && (location || a)) {
        *resp = MHD_create_response_from_buffer(0, "", MHD_RESPMEM_PERSISTENT);
        if (*resp)
            MHD_add_response_header(*resp, MHD_HTTP_HEADER_ALLOW, "GET, HEAD, OPTIONS");
        return 204;
    }
    if (!location && !a) {
        char detail[400];
        snprintf(detail, sizeof detail, "no resource at %.300s", path);
        *resp = problem_response(path, API_PROBLEM_NOT_FOUND, detail);
        return 404;
    }
    if (!get) {
        char detail[400];
        snprintf(detail, sizeof detail, "%.300s does not accept %.16s (allowed: GET, HEAD, OPTIONS)",
                 path, method);
        *resp = problem_response(path, API_PROBLEM_METHOD_NOT_ALLOWED, detail);
        if (*resp)
            MHD_add_response_header(*resp, MHD_HTTP_HEADER_ALLOW, "GET, HEAD, OPTIONS");
        return 405;
    }
    if (location) {
        /* 302 for "/" (the start page may move), 301 for the slash forms. */
        *resp = MHD_create_response_from_buffer(0, "", MHD_RESPMEM_PERSISTENT);
        if (*resp) {
            MHD_add_response_header(*resp, MHD_HTTP_HEADER_LOCATION, location);
            MHD_add_response_header(*resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
        }
        return strcmp(path, "/") == 0 ? 302 : 301;
    }

    const char *ae = MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_ACCEPT_ENCODING);
    /* Already compressed formats gain nothing; send gzip only when it saves. */
    int gz = srv_static_accepts_gzip(ae) && *a->gz_len < *a->len - *a->len / 16;
    const char *etag = gz ? a->gz_etag : a->etag;
    const char *cache_control = strstr(a->path, "/vendor/")
                                    ? "public, max-age=31536000, immutable"
                                    : "no-cache";
    int status = 200;
    /* If-None-Match may be split over several field lines: any may match. */
    if (srv_inm_matches(c, etag)) {
        *resp = MHD_create_response_from_buffer(0, "", MHD_RESPMEM_PERSISTENT);
        status = 304;
    } else {
        *resp = MHD_create_response_from_buffer(gz ? *a->gz_len : *a->len,
                                                (void *)(gz ? a->gz : a->data),
                                                MHD_RESPMEM_PERSISTENT);
        if (*resp) {
            MHD_add_response_header(*resp, MHD_HTTP_HEADER_CONTENT_TYPE,
                                    srv_static_content_type(a->path));
            if (gz)
                MHD_add_response_header(*resp, MHD_HTTP_HEADER_CONTENT_ENCODING, "gzip");
            MHD_add_response_header(*resp, "X-Content-Type-Options", "nosniff");
        }
    }
    if (*resp) {
        MHD_add_response_header(*resp, MHD_HTTP_HEADER_ETAG, etag);
        MHD_add_response_header(*resp, MHD_HTTP_HEADER_CACHE_CONTROL, cache_control);
        MHD_add_response_header(*resp, MHD_HTTP_HEADER_VARY, "Accept-Encoding");
    }
    return status;
}
