/* test_golden: answers do not change unless an endpoint's version does.
 *
 * tests/golden/corpus.json lists requests covering every endpoint, model,
 * frame and gait type (and the documented 404/413/422 answers);
 * tests/golden/answers.json holds, for each, the status, content type, ETag
 * and body the daemon gave when the corpus was recorded.  The real daemon
 * (--cache :memory:) is asked each request twice: the first answer (a cache
 * miss, computed) and the second (a hit) must both equal the recorded status,
 * content type, ETag and body byte for byte.
 *
 * A change that bumps an endpoint's version (its answers change on purpose)
 * re-records that endpoint's entries in the same commit:
 *     GAITD_GOLDEN_RECORD=1 build/tests/test_golden
 * rewrites answers.json from the running build; the commit says why the
 * numbers moved (tests/tools/golden_numbers_compare.py OLD NEW checks that
 * two recordings differ only in number spelling).  Recording mode still
 * fails (so it cannot be left on by accident in CI).
 *
 * The corpus is found beside $GAITD_OPENAPI (tests/run.sh sets it) or under
 * the working directory. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "daemon.h"

static td_daemon_t daemon_;
static char root_[512];

static void repo_root(void)
{
    const char *doc = getenv("GAITD_OPENAPI");
    const char *slash = doc ? strrchr(doc, '/') : NULL;
    if (slash)
        snprintf(root_, sizeof root_, "%.*s", (int)(slash - doc), doc);
    else
        snprintf(root_, sizeof root_, ".");
}

static int setup(void **state)
{
    (void)state;
    repo_root();
    return td_daemon_start(&daemon_, "--workers 2 --max-body 65536 --cache :memory:");
}

static int teardown(void **state)
{
    (void)state;
    return td_daemon_stop(&daemon_) == 0 ? 0 : -1;
}

static json_t *load(const char *name)
{
    char path[640];
    snprintf(path, sizeof path, "%s/tests/golden/%s", root_, name);
    json_error_t e;
    json_t *j = json_load_file(path, 0, &e);
    if (!j)
        print_error("%s:%d: %s\n", path, e.line, e.text);
    return j;
}

/* One exchange of an entry: method, path and the body dumped compactly. */
static int ask(const json_t *entry, td_response_t *r)
{
    const char *method = json_string_value(json_object_get(entry, "method"));
    const char *path = json_string_value(json_object_get(entry, "path"));
    const json_t *body = json_object_get(entry, "body");
    if (!method)
        method = "POST";
    char *text = body ? json_dumps(body, JSON_COMPACT | JSON_PRESERVE_ORDER) : NULL;
    const char *h[] = {"Content-Type: application/json", NULL};
    int rc = td_request(&daemon_, method, path, text ? h : NULL, text, r);
    free(text);
    return rc;
}

static json_t *record_of(const td_response_t *r)
{
    const char *ct = td_header(r, "Content-Type");
    const char *etag = td_header(r, "ETag");
    return json_pack("{s:i, s:s, s:s?, s:s%}", "status", (int)r->status, "content_type",
                     ct ? ct : "", "etag", etag, "body", r->body ? r->body : "", r->body_len);
}

/* Where two texts first differ, for a readable failure. */
static void report_difference(const char *name, const char *what, const char *want,
                              size_t want_len, const char *got, size_t got_len)
{
    size_t i = 0;
    while (i < want_len && i < got_len && want[i] == got[i])
        i++;
    size_t from = i > 60 ? i - 60 : 0;
    print_error("%s: %s differs at byte %zu (recorded %zu bytes, now %zu)\n"
                "  recorded: ...%.*s...\n  now:      ...%.*s...\n",
                name, what, i, want_len, got_len,
                (int)((want_len - from) < 140 ? want_len - from : 140), want + from,
                (int)((got_len - from) < 140 ? got_len - from : 140), got + from);
}

static int same(const char *name, const char *pass, const json_t *want, const json_t *got)
{
    int ok = 1;
    static const char *const keys[] = {"status", "content_type", "etag", "body"};
    for (size_t k = 0; k < sizeof keys / sizeof *keys; k++) {
        const json_t *w = json_object_get(want, keys[k]);
        const json_t *g = json_object_get(got, keys[k]);
        if (json_equal(w, g))
            continue;
        ok = 0;
        char what[64];
        snprintf(what, sizeof what, "%s (%s)", keys[k], pass);
        if (json_is_string(w) && json_is_string(g))
            report_difference(name, what, json_string_value(w), json_string_length(w),
                              json_string_value(g), json_string_length(g));
        else
            print_error("%s: %s: recorded %s, now %s\n", name, what,
                        w ? (json_is_integer(w) ? "a number" : "a value") : "nothing",
                        g ? (json_is_integer(g) ? "a number" : "a value") : "nothing");
    }
    return ok;
}

static void test_corpus(void **state)
{
    (void)state;
    json_t *corpus = load("corpus.json");
    assert_non_null(corpus);
    assert_true(json_array_size(corpus) >= 50);
    int recording = getenv("GAITD_GOLDEN_RECORD") != NULL;
    json_t *answers = recording ? json_object() : load("answers.json");
    assert_non_null(answers);

    int mismatches = 0;
    size_t i;
    json_t *entry;
    json_array_foreach(corpus, i, entry) {
        const char *name = json_string_value(json_object_get(entry, "name"));
        assert_non_null(name);
        td_response_t first, second;
        assert_int_equal(ask(entry, &first), 0);
        assert_int_equal(ask(entry, &second), 0);
        json_t *a = record_of(&first);
        json_t *b = record_of(&second);
        assert_non_null(a);
        assert_non_null(b);
        if (recording) {
            /* The second answer (a hit for cacheable ones) must already agree. */
            if (!same(name, "second ask", a, b))
                mismatches++;
            json_object_set(answers, name, a);
        } else {
            const json_t *want = json_object_get(answers, name);
            if (!want) {
                print_error("%s: no recorded answer (re-record the corpus)\n", name);
                mismatches++;
            } else {
                mismatches += !same(name, "first ask", want, a);
                mismatches += !same(name, "second ask", want, b);
            }
        }
        json_decref(a);
        json_decref(b);
        td_response_free(&first);
        td_response_free(&second);
    }
    if (recording) {
        char path[640];
        snprintf(path, sizeof path, "%s/tests/golden/answers.json", root_);
        assert_int_equal(json_dump_file(answers, path, JSON_INDENT(1) | JSON_PRESERVE_ORDER), 0);
        print_error("recorded %zu answers into %s; unset GAITD_GOLDEN_RECORD to check them\n",
                    json_object_size(answers), path);
    } else {
        /* Every recorded answer belongs to an entry of the corpus. */
        assert_int_equal(json_object_size(answers), json_array_size(corpus));
    }
    json_decref(answers);
    json_decref(corpus);
    assert_int_equal(mismatches, 0);
    assert_false(recording);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_corpus),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
