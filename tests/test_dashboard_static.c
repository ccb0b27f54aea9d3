/* test_dashboard_static: the embedded dashboard and API docs over HTTP
 * (server/static.c).  Every file under server/dashboard/ and server/docs/ is
 * served byte for byte at its URL from the binary, with its content type, a strong ETag (304 on If-None-Match), Cache-Control and Vary; the
 * gzip copy when the client accepts gzip, which decompresses (by gzip -dc)
 * to the same bytes; redirects for /, /dashboard and /docs; 404 and 405 as
 * problem+json, the same object (api_problem_json) as every other problem of
 * the service; If-None-Match read over all its field lines; no API key
 * needed for the page itself. */
#define _GNU_SOURCE
#include <ftw.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "api.h"
#include "daemon.h"
#include "static.h"

static td_daemon_t daemon_;
static td_daemon_t keyed_;

static int setup(void **state)
{
    (void)state;
    if (td_daemon_start(&daemon_, "--workers 1 --cache off") != 0)
        return -1;
    return td_daemon_start(&keyed_, "--workers 1 --cache off --api-key static-test-key");
}

static int teardown(void **state)
{
    (void)state;
    int a = td_daemon_stop(&daemon_), b = td_daemon_stop(&keyed_);
    return a == 0 && b == 0 ? 0 : -1;
}

/* The repository root: openapi.yaml's directory (tests/run.sh sets it). */
static void repo_file(const char *rel, char *out, size_t n)
{
    const char *doc = getenv("GAITD_OPENAPI");
    const char *slash = doc ? strrchr(doc, '/') : NULL;
    if (slash)
        snprintf(out, n, "%.*s/%s", (int)(slash - doc), doc, rel);
    else
        snprintf(out, n, "%s", rel);
}

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    fclose(f);
    if (b) {
        b[n] = '\0';
        *len = (size_t)n;
    }
    return b;
}

static void get_with(const td_daemon_t *d, const char *method, const char *path, const char *h1,
                     td_response_t *r)
{
    const char *headers[] = { h1, NULL };
    assert_int_equal(td_request(d, method, path, h1 ? headers : NULL, NULL, r), 0);
}

static void assert_header(const td_response_t *r, const char *name, const char *want)
{
    const char *v = td_header(r, name);
    if (!v || strcmp(v, want) != 0)
        fprintf(stderr, "%s: got %s, want %s\n", name, v ? v : "(none)", want);
    assert_non_null(v);
    assert_string_equal(v, want);
}

static void test_redirects(void **state)
{
    (void)state;
    static const struct {
        const char *from, *to;
        long status;
    } cases[] = {
        {"/", "/dashboard/", 302},
        {"/dashboard", "/dashboard/", 301},
        {"/docs", "/docs/", 301},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        td_response_t r;
        get_with(&daemon_, "GET", cases[i].from, NULL, &r);
        assert_int_equal(r.status, cases[i].status);
        assert_header(&r, "Location", cases[i].to);
        td_response_free(&r);
    }
}

/* ---- every embedded file, identity and gzip ---- */

typedef struct {
    int files, gzipped;
} walk_t;
static walk_t walk_;
static size_t root_len_;

static int gunzip_equals(const char *gz, size_t gz_len, const char *want, size_t want_len)
{
    char tmpl[] = "/tmp/gaitd-static-XXXXXX";
    int fd = mkstemp(tmpl);
    if (fd < 0)
        return 0;
    int ok = write(fd, gz, gz_len) == (ssize_t)gz_len;
    close(fd);
    char cmd[256];
    snprintf(cmd, sizeof cmd, "gzip -dc < %s", tmpl);
    FILE *p = ok ? popen(cmd, "r") : NULL;
    size_t got = 0, cap = want_len + 1;
    char *buf = malloc(cap);
    if (p && buf) {
        size_t n;
        while ((n = fread(buf + got, 1, cap - got, p)) > 0) {
            got += n;
            if (got == cap) {
                cap *= 2;
                char *nb = realloc(buf, cap);
                if (!nb)
                    break;
                buf = nb;
            }
        }
    }
    int st = p ? pclose(p) : -1;
    unlink(tmpl);
    ok = ok && st == 0 && buf && got == want_len && memcmp(buf, want, want_len) == 0;
    free(buf);
    return ok;
}

static int check_file(const char *fpath, const struct stat *sb, int type, struct FTW *ftw)
{
    (void)sb;
    (void)ftw;
    if (type != FTW_F)
        return 0;
    const char *rel = fpath + root_len_;          /* "dashboard/app.js" */
    char url[512];
    snprintf(url, sizeof url, "/%s", rel);
    size_t flen = 0;
    char *file = slurp(fpath, &flen);
    assert_non_null(file);

    td_response_t r;
    get_with(&daemon_, "GET", url, "Accept-Encoding: identity", &r);
    if (r.status != 200)
        fprintf(stderr, "%s: status %ld\n", url, r.status);
    assert_int_equal(r.status, 200);
    assert_int_equal(r.body_len, flen);
    assert_memory_equal(r.body, file, flen);
    assert_null(td_header(&r, "Content-Encoding"));
    assert_header(&r, "Content-Type", srv_static_content_type(url));
    assert_header(&r, "Vary", "Accept-Encoding");
    assert_header(&r, "Cache-Control", strstr(url, "/vendor/") ? "public, max-age=31536000, immutable"
                                                               : "no-cache");
    const char *etag = td_header(&r, "ETag");
    assert_non_null(etag);
    assert_true(strlen(etag) > 2 && etag[0] == '"' && etag[strlen(etag) - 1] == '"');
    char etag_id[80];
    snprintf(etag_id, sizeof etag_id, "%s", etag);
    td_response_free(&r);

    /* The same URL with the ETag: 304, no body. */
    char inm[128];
    snprintf(inm, sizeof inm, "If-None-Match: \"other\", %s", etag_id);
    get_with(&daemon_, "GET", url, inm, &r);
    assert_int_equal(r.status, 304);
    assert_int_equal(r.body_len, 0);
    assert_header(&r, "ETag", etag_id);
    td_response_free(&r);

    get_with(&daemon_, "GET", url, "Accept-Encoding: br, gzip;q=0.8", &r);
    assert_int_equal(r.status, 200);
    const char *ce = td_header(&r, "Content-Encoding");
    if (ce) {
        assert_string_equal(ce, "gzip");
        assert_true(r.body_len < flen);
        assert_true(gunzip_equals(r.body, r.body_len, file, flen));
        /* A different representation has a different ETag. */
        assert_string_not_equal(td_header(&r, "ETag"), etag_id);
        walk_.gzipped++;
    } else {
        assert_int_equal(r.body_len, flen);
    }
    td_response_free(&r);
    free(file);
    walk_.files++;
    return 0;
}

static void test_every_file_served(void **state)
{
    (void)state;
    char root[512];
    repo_file("server/", root, sizeof root);
    root_len_ = strlen(root);
    memset(&walk_, 0, sizeof walk_);
    char dir[600];
    snprintf(dir, sizeof dir, "%sdashboard", root);
    assert_int_equal(nftw(dir, check_file, 8, FTW_PHYS), 0);
    int dashboard_files = walk_.files;
    snprintf(dir, sizeof dir, "%sdocs", root);
    assert_int_equal(nftw(dir, check_file, 8, FTW_PHYS), 0);
    /* index.html, app.js, style.css, plotly, ... and the docs' files. */
    assert_true(dashboard_files >= 6);
    assert_true(walk_.files >= dashboard_files + 4);
    /* Text assets compress; the two bundles certainly do. */
    assert_true(walk_.gzipped >= 8);
}

static void test_index_and_gzip_choice(void **state)
{
    (void)state;
    td_response_t r;
    get_with(&daemon_, "GET", "/dashboard/", NULL, &r);
    assert_int_equal(r.status, 200);
    assert_header(&r, "Content-Type", "text/html; charset=utf-8");
    assert_non_null(strstr(r.body, "plotly.min.js"));
    assert_non_null(strstr(r.body, "../docs/"));
    assert_non_null(strstr(r.body, "../openapi.yaml"));
    /* Same-origin assets only: nothing from another host. */
    assert_null(strstr(r.body, "src=\"http"));
    assert_null(strstr(r.body, "href=\"http"));
    td_response_free(&r);

    get_with(&daemon_, "GET", "/docs/", NULL, &r);
    assert_int_equal(r.status, 200);
    assert_non_null(strstr(r.body, "swagger-ui-bundle.js"));
    td_response_free(&r);

    static const struct {
        const char *ae;
        int gzip;
    } cases[] = {
        {"Accept-Encoding: gzip", 1},         {"Accept-Encoding: deflate, GZIP;q=0.5", 1},
        {"Accept-Encoding: gzip;q=0", 0},     {"Accept-Encoding: *", 1},
        {"Accept-Encoding: identity", 0},     {"Accept-Encoding: gzipx, br", 0},
        {"Accept-Encoding: x-gzip", 1},       {"Accept-Encoding: *;q=0", 0},
        {"Accept-Encoding: gzip ; q=0.000", 0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        get_with(&daemon_, "GET", "/dashboard/app.js", cases[i].ae, &r);
        assert_int_equal(r.status, 200);
        const char *ce = td_header(&r, "Content-Encoding");
        if ((ce != NULL) != cases[i].gzip)
            fprintf(stderr, "%s: Content-Encoding %s\n", cases[i].ae, ce ? ce : "(none)");
        assert_int_equal(ce != NULL, cases[i].gzip);
        td_response_free(&r);
    }
    assert_int_equal(srv_static_accepts_gzip(NULL), 0);
    assert_int_equal(srv_static_accepts_gzip(""), 0);
    assert_int_equal(srv_static_accepts_gzip("br;q=1, gzip;q=0.001"), 1);

    /* HEAD: the headers of GET, no body. */
    get_with(&daemon_, "HEAD", "/dashboard/style.css", NULL, &r);
    assert_int_equal(r.status, 200);
    assert_int_equal(r.body_len, 0);
    assert_header(&r, "Content-Type", "text/css; charset=utf-8");
    td_response_free(&r);
}

static void test_errors_and_key(void **state)
{
    (void)state;
    td_response_t r;
    get_with(&daemon_, "GET", "/dashboard/no-such-file.js", NULL, &r);
    json_decref(td_assert_problem(&r, 404, NULL));
    td_response_free(&r);

    assert_int_equal(td_post_json(&daemon_, "/dashboard/", "{}", &r), 0);
    json_decref(td_assert_problem(&r, 405, NULL));
    assert_header(&r, "Allow", "GET, HEAD, OPTIONS");
    td_response_free(&r);

    get_with(&daemon_, "OPTIONS", "/docs/", NULL, &r);
    assert_int_equal(r.status, 204);
    assert_header(&r, "Allow", "GET, HEAD, OPTIONS");
    td_response_free(&r);

    /* The page loads without the key; the API it calls needs it. */
    get_with(&keyed_, "GET", "/dashboard/", NULL, &r);
    assert_int_equal(r.status, 200);
    td_response_free(&r);
    get_with(&keyed_, "GET", "/", NULL, &r);
    assert_int_equal(r.status, 302);
    td_response_free(&r);
    get_with(&keyed_, "GET", "/v1/models", NULL, &r);
    assert_int_equal(r.status, 401);
    td_response_free(&r);

    /* Other paths are routed as before. */
    get_with(&daemon_, "GET", "/dashboardx", NULL, &r);
    json_decref(td_assert_problem(&r, 404, NULL));
    td_response_free(&r);
    get_with(&daemon_, "GET", "/healthz", NULL, &r);
    assert_int_equal(r.status, 200);
    td_response_free(&r);
}

/* The problem object api_problem_json makes for (type, detail), with the
 * instance, as text: what every problem answer of the service looks like. */
static json_t *expected_problem(api_problem_t type, const char *instance, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static json_t *expected_problem(api_problem_t type, const char *instance, const char *fmt, ...)
{
    char detail[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    api_error_t e;
    api_error_init(&e);
    api_error_set(&e, type, NULL, "%s", detail);
    json_t *j = api_problem_json(&e, api_problem_status(type));
    assert_non_null(j);
    json_object_set_new(j, "instance", json_string(instance));
    return j;
}

static void assert_body_is(const td_response_t *r, json_t *want)
{
    json_t *got = td_json(r);
    char *g = got ? json_dumps(got, JSON_COMPACT) : NULL, *w = json_dumps(want, JSON_COMPACT);
    if (!got || !json_equal(got, want))
        fprintf(stderr, "problem body %s, want %s\n", g ? g : r->body, w);
    assert_non_null(got);
    assert_true(json_equal(got, want));
    /* byte for byte: the members in api_problem_json's order */
    assert_int_equal(r->body_len, strlen(w));
    assert_memory_equal(r->body, w, r->body_len);
    free(g);
    free(w);
    json_decref(got);
    json_decref(want);
}

/* 404 and 405 under /dashboard/ and /docs/ are api_problem_json's object
 * (type, title, status, detail) with the path as instance; a path that is
 * not UTF-8 keeps its ASCII and shows '?' for the rest. */
static void test_problems_are_the_services(void **state)
{
    (void)state;
    td_response_t r;
    get_with(&daemon_, "GET", "/dashboard/no-such-file.js", NULL, &r);
    json_decref(td_assert_problem(&r, 404, NULL));
    assert_body_is(&r, expected_problem(API_PROBLEM_NOT_FOUND, "/dashboard/no-such-file.js",
                                        "no resource at /dashboard/no-such-file.js"));
    td_response_free(&r);

    get_with(&daemon_, "DELETE", "/docs/", NULL, &r);
    json_decref(td_assert_problem(&r, 405, NULL));
    assert_body_is(&r, expected_problem(API_PROBLEM_METHOD_NOT_ALLOWED, "/docs/",
                                        "/docs/ does not accept DELETE (allowed: GET, HEAD, OPTIONS)"));
    td_response_free(&r);

    /* %ff decodes to a byte that is not UTF-8: still a JSON body. */
    get_with(&daemon_, "GET", "/dashboard/%ff.js", NULL, &r);
    json_decref(td_assert_problem(&r, 404, NULL));
    assert_body_is(&r, expected_problem(API_PROBLEM_NOT_FOUND, "/dashboard/?.js",
                                        "no resource at /dashboard/?.js"));
    td_response_free(&r);
}

/* If-None-Match may be split over several field lines (RFC 9110 5.3): the
 * ETag on the second line still gives a 304; no line matching gives 200. */
static void test_if_none_match_lines(void **state)
{
    (void)state;
    td_response_t r;
    get_with(&daemon_, "GET", "/dashboard/app.js", "Accept-Encoding: identity", &r);
    assert_int_equal(r.status, 200);
    char etag[80], line[128];
    snprintf(etag, sizeof etag, "%s", td_header(&r, "ETag"));
    td_response_free(&r);

    snprintf(line, sizeof line, "If-None-Match: %s", etag);
    const char *two[] = {"Accept-Encoding: identity", "If-None-Match: \"other\", W/\"more\"", line, NULL};
    assert_int_equal(td_request(&daemon_, "GET", "/dashboard/app.js", two, NULL, &r), 0);
    assert_int_equal(r.status, 304);
    assert_int_equal(r.body_len, 0);
    assert_header(&r, "ETag", etag);
    td_response_free(&r);

    const char *none[] = {"Accept-Encoding: identity", "If-None-Match: \"other\"",
                          "If-None-Match: \"more\"", NULL};
    assert_int_equal(td_request(&daemon_, "GET", "/dashboard/app.js", none, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    assert_true(r.body_len > 0);
    td_response_free(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_redirects),
        cmocka_unit_test(test_every_file_served),
        cmocka_unit_test(test_index_and_gzip_choice),
        cmocka_unit_test(test_errors_and_key),
        cmocka_unit_test(test_problems_are_the_services),
        cmocka_unit_test(test_if_none_match_lines),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
