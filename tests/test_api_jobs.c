/* test_api_jobs: asynchronous jobs and parameter studies (/v1/jobs) through
 * the real daemon.
 *
 * What is checked is the contract of the jobs API: 202 with Location and a
 * job object; progress that never decreases and ends at 1 with done =
 * total; each item's answer equal (as JSON) to the answer of the same
 * request sent directly to a daemon without cache (computations are
 * deterministic, so equal inputs give equal answers); NDJSON lines that
 * arrive while the job is still running; the CSV header and columns; a
 * study with one invalid combination refused whole (no job created);
 * cancellation (the job and its running item end cancelled, nothing of the
 * item is cached, the workers are free again); delete and 404; the
 * respond-async preference; the limits; and that interactive requests sent
 * while items run are taken by the free worker at once
 * (gaitd_tasks_waited_total counts interactive computations that found
 * every worker busy; it must stay 0).
 *
 * Item durations are what makes a job observable while it runs: an
 * optimal-gait request with 400 shooting samples and the zero-level
 * comparison takes about 1-2 s on one core (measured; more under the
 * sanitizers), so a study of several of them runs for seconds, while the
 * checks made during it take milliseconds.  No assertion is on a time. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include <curl/curl.h>

#include "daemon.h"

static td_daemon_t daemon_;      /* --workers 2, cache in memory */

static int setup(void **state)
{
    (void)state;
    return td_daemon_start(&daemon_, "--workers 2 --jobs-max 4 --jobs-max-items 50");
}

static int teardown(void **state)
{
    (void)state;
    return td_daemon_stop(&daemon_);
}

/* An optimal-gait request of about a second or two (see the comment above). */
#define SLOW_OG "{\"model\": {\"preset\": \"purcell\"}, \"search\": {\"samples\": 400}, " \
                "\"compare_zero_level\": true}"

static json_t *post_job(const td_daemon_t *d, const char *body, td_response_t *keep)
{
    td_response_t r;
    assert_int_equal(td_post_json(d, "/v1/jobs", body, &r), 0);
    if (r.status != 202)
        fprintf(stderr, "POST /v1/jobs: %ld %s\n", r.status, r.body);
    assert_int_equal(r.status, 202);
    json_t *j = td_json(&r);
    assert_non_null(j);
    const char *id = json_string_value(json_object_get(j, "id"));
    assert_non_null(id);
    char loc[96];
    snprintf(loc, sizeof loc, "/v1/jobs/%s", id);
    assert_non_null(td_header(&r, "Location"));
    assert_string_equal(td_header(&r, "Location"), loc);
    if (keep)
        *keep = r;
    else
        td_response_free(&r);
    return j;
}

static json_t *get_job(const td_daemon_t *d, const char *id)
{
    char path[160];
    snprintf(path, sizeof path, "/v1/jobs/%s", id);
    td_response_t r;
    assert_int_equal(td_get(d, path, &r), 0);
    assert_int_equal(r.status, 200);
    json_t *j = td_json(&r);
    td_response_free(&r);
    assert_non_null(j);
    return j;
}

static const char *status_of(const json_t *job)
{
    return json_string_value(json_object_get(job, "status"));
}

static int finished(const json_t *job)
{
    const char *s = status_of(job);
    return strcmp(s, "succeeded") == 0 || strcmp(s, "failed") == 0 || strcmp(s, "cancelled") == 0;
}

static double progress(const json_t *job, const char *name)
{
    return json_number_value(json_object_get(json_object_get(job, "progress"), name));
}

/* Polls until the job has finished (a safety bound of minutes, not a
 * timing check); checks on the way that the fraction never decreases. */
static json_t *wait_job(const td_daemon_t *d, const char *id)
{
    double last = 0;
    for (int i = 0; i < 6000; i++) {
        json_t *j = get_job(d, id);
        double f = progress(j, "fraction");
        assert_true(f >= last);
        assert_true(f >= 0 && f <= 1);
        last = f;
        if (finished(j))
            return j;
        json_decref(j);
        usleep(20000);
    }
    fail_msg("job %s did not finish", id);
    return NULL;
}

static json_t *get_results(const td_daemon_t *d, const char *id)
{
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s/results", id);
    td_response_t r;
    assert_int_equal(td_get(d, path, &r), 0);
    assert_int_equal(r.status, 200);
    assert_string_equal(td_header(&r, "Content-Type"), "application/json");
    json_t *j = td_json(&r);
    td_response_free(&r);
    assert_non_null(j);
    return j;
}

/* ---- lifecycle ---- */

static void test_study_lifecycle(void **state)
{
    (void)state;
    /* Without a cache the direct answers below are computed again, not
     * copied from the job's items. */
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--workers 2 --cache off"), 0);
    json_t *job = post_job(&d,
        "{\"study\": {\"endpoint\": \"/v1/optimal-gait\", \"request\": {\"model\": {\"preset\": "
        "\"purcell\"}}, \"vary\": [{\"pointer\": \"/model/drag_ratio\", \"values\": [1.5, 3, 6]}]}}",
        NULL);
    const char *st = status_of(job);
    assert_true(strcmp(st, "queued") == 0 || strcmp(st, "running") == 0);
    assert_int_equal((int)progress(job, "total"), 3);
    char id[64];
    snprintf(id, sizeof id, "%s", json_string_value(json_object_get(job, "id")));
    char results_link[128];
    snprintf(results_link, sizeof results_link, "/v1/jobs/%s/results", id);
    assert_string_equal(json_string_value(json_object_get(job, "results")), results_link);
    assert_true(json_is_object(json_object_get(job, "request")));
    assert_non_null(json_object_get(job, "created"));
    json_decref(job);

    job = wait_job(&d, id);
    assert_string_equal(status_of(job), "succeeded");
    assert_true(progress(job, "fraction") == 1.0);
    assert_int_equal((int)progress(job, "done"), 3);
    assert_true(json_is_string(json_object_get(job, "finished")));
    json_decref(job);

    json_t *res = get_results(&d, id);
    json_t *items = json_object_get(res, "items");
    assert_int_equal(json_array_size(items), 3);
    const double ratios[3] = { 1.5, 3, 6 };
    for (size_t i = 0; i < 3; i++) {
        json_t *it = json_array_get(items, i);
        assert_int_equal(json_integer_value(json_object_get(it, "index")), (json_int_t)i);
        assert_string_equal(json_string_value(json_object_get(it, "status")), "succeeded");
        json_t *p = json_object_get(json_object_get(it, "params"), "/model/drag_ratio");
        assert_true(json_number_value(p) == ratios[i]);
        char body[128];
        snprintf(body, sizeof body, "{\"model\": {\"preset\": \"purcell\", \"drag_ratio\": %g}}", ratios[i]);
        json_t *direct = td_post_ok(&d, "/v1/optimal-gait", body, NULL);
        assert_true(json_equal(direct, json_object_get(it, "answer")));
        json_decref(direct);
    }
    json_decref(res);
    assert_int_equal(td_daemon_stop(&d), 0);
}

/* A repeated study is answered from the cache: every item a hit, the job
 * finished in its 202. */
static void test_repeated_study_from_cache(void **state)
{
    (void)state;
    const char *study = "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {\"model\": "
                        "{\"preset\": \"purcell\"}, \"shapes\": [[0.1, 0.2]]}, \"vary\": [{\"pointer\": "
                        "\"/shapes/0/0\", \"from\": -1, \"to\": 1, \"count\": 5}]}}";
    json_t *a = post_job(&daemon_, study, NULL);
    char id[64];
    snprintf(id, sizeof id, "%s", json_string_value(json_object_get(a, "id")));
    json_decref(a);
    json_decref(wait_job(&daemon_, id));
    double cached0 = td_metric(&daemon_, "gaitd_job_items_cached_total");
    json_t *b = post_job(&daemon_, study, NULL);
    assert_string_equal(status_of(b), "succeeded");
    assert_int_equal(json_integer_value(json_object_get(json_object_get(b, "items"), "cached")), 5);
    assert_true(td_metric(&daemon_, "gaitd_job_items_cached_total") == cached0 + 5);
    /* The linear range: -1, -0.5, 0, 0.5, 1 (ends exact). */
    json_t *res = get_results(&daemon_, json_string_value(json_object_get(b, "id")));
    json_t *items = json_object_get(res, "items");
    assert_int_equal(json_array_size(items), 5);
    for (size_t i = 0; i < 5; i++) {
        json_t *v = json_object_get(json_object_get(json_array_get(items, i), "params"), "/shapes/0/0");
        assert_true(json_number_value(v) == -1.0 + 0.5 * (double)i);
    }
    json_decref(res);
    json_decref(b);
}

/* Grid and zip combinations, log ranges; CSV header and columns. */
static void test_grid_zip_and_csv(void **state)
{
    (void)state;
    json_t *g = post_job(&daemon_,
        "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {\"model\": {\"preset\": "
        "\"purcell\"}, \"shapes\": [[0, 0]]}, \"combine\": \"grid\", \"vary\": ["
        "{\"pointer\": \"/model/drag_ratio\", \"from\": 1, \"to\": 100, \"count\": 3, \"scale\": \"log\"},"
        "{\"pointer\": \"/shapes/0/1\", \"values\": [0.25, -0.25]}]}}", NULL);
    assert_int_equal((int)progress(g, "total"), 6);
    char id[64];
    snprintf(id, sizeof id, "%s", json_string_value(json_object_get(g, "id")));
    json_decref(g);
    json_decref(wait_job(&daemon_, id));

    char path[192];
    snprintf(path, sizeof path, "/v1/jobs/%s/results?fields=/A/0/0/0,/model/drag_ratio", id);
    const char *h[] = { "Accept: text/csv", NULL };
    td_response_t r;
    assert_int_equal(td_request(&daemon_, "GET", path, h, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    assert_non_null(strstr(td_header(&r, "Content-Type"), "text/csv"));
    /* Header: the varied pointers, then the fields, then the item status. */
    const char *want_header = "/model/drag_ratio,/shapes/0/1,/A/0/0/0,/model/drag_ratio,status\r\n";
    assert_true(strncmp(r.body, want_header, strlen(want_header)) == 0);
    /* Grid order: the first pointer changes slowest; the log range of 1 to
     * 100 in 3 is 1, 10 (1 * 100^0.5, to rounding), 100; the answer echoes
     * the varied drag ratio; A at a shape off the origin is non-zero. */
    const char *line = r.body + strlen(want_header);
    const double dr[3] = { 1, 10, 100 };
    const double s1[2] = { 0.25, -0.25 };
    int rows = 0;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 2; b++) {
            double x1, x2, a000, echo;
            char status[32];
            assert_int_equal(sscanf(line, "%lf,%lf,%lf,%lf,%31[a-z]", &x1, &x2, &a000, &echo, status), 5);
            assert_true(x1 == dr[a] || (a == 1 && x1 > 9.999999999 && x1 < 10.000000001));
            assert_true(x2 == s1[b]);
            assert_true(echo == x1);
            assert_true(a000 == a000 && a000 != 0);
            assert_string_equal(status, "succeeded");
            line = strstr(line, "\r\n");
            assert_non_null(line);
            line += 2;
            rows++;
        }
    assert_int_equal(rows, 6);
    assert_string_equal(line, "");
    td_response_free(&r);

    /* zip: lists of one length, taken together. */
    json_t *z = post_job(&daemon_,
        "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {\"model\": {\"preset\": "
        "\"purcell\"}, \"shapes\": [[0, 0]]}, \"combine\": \"zip\", \"vary\": ["
        "{\"pointer\": \"/shapes/0/0\", \"values\": [0.1, 0.2, 0.3]},"
        "{\"pointer\": \"/shapes/0/1\", \"values\": [-0.1, -0.2, -0.3]}]}}", NULL);
    assert_int_equal((int)progress(z, "total"), 3);
    json_decref(z);
    td_response_t bad;
    assert_int_equal(td_post_json(&daemon_, "/v1/jobs",
        "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {\"model\": {\"preset\": "
        "\"purcell\"}, \"shapes\": [[0, 0]]}, \"combine\": \"zip\", \"vary\": ["
        "{\"pointer\": \"/shapes/0/0\", \"values\": [0.1, 0.2, 0.3]},"
        "{\"pointer\": \"/shapes/0/1\", \"values\": [-0.1]}]}}", &bad), 0);
    json_decref(td_assert_problem(&bad, 422, "/study/combine"));
    td_response_free(&bad);
}

/* One bad combination refuses the whole study, naming the item. */
static void test_invalid_combination_refused_whole(void **state)
{
    (void)state;
    td_response_t r;
    assert_int_equal(td_get(&daemon_, "/v1/jobs", &r), 0);
    json_t *before = td_json(&r);
    td_response_free(&r);
    json_int_t n_before = json_integer_value(json_object_get(before, "total"));
    json_decref(before);

    assert_int_equal(td_post_json(&daemon_, "/v1/jobs",
        "{\"study\": {\"endpoint\": \"/v1/optimal-gait\", \"request\": {\"model\": {\"preset\": "
        "\"purcell\"}}, \"vary\": [{\"pointer\": \"/model/drag_ratio\", \"values\": [2, 3, -1, 4]}]}}",
        &r), 0);
    json_t *p = td_assert_problem(&r, 422, "/study/request/model/drag_ratio");
    assert_int_equal(json_integer_value(json_object_get(p, "item")), 2);
    assert_true(json_number_value(json_object_get(json_object_get(p, "params"), "/model/drag_ratio")) == -1);
    assert_non_null(strstr(json_string_value(json_object_get(p, "detail")), "item 2"));
    json_decref(p);
    td_response_free(&r);

    assert_int_equal(td_get(&daemon_, "/v1/jobs", &r), 0);
    json_t *after = td_json(&r);
    td_response_free(&r);
    assert_int_equal(json_integer_value(json_object_get(after, "total")), n_before);
    json_decref(after);

    /* Bad studies: each 422 names its member. */
    static const struct { const char *body, *field; } cases[] = {
        { "{\"study\": {\"endpoint\": \"/v1/models\", \"request\": {}}}", "/study/endpoint" },
        { "{\"study\": {\"endpoint\": \"/v1/connection\"}}", "/study/request" },
        { "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {}, \"vary\": [{\"pointer\": \"x\", "
          "\"values\": [1]}]}}", "/study/vary/0/pointer" },
        { "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {}, \"vary\": [{\"pointer\": \"/a\", "
          "\"values\": []}]}}", "/study/vary/0/values" },
        { "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {}, \"vary\": [{\"pointer\": \"/a\", "
          "\"from\": 1, \"to\": 2}]}}", "/study/vary/0/count" },
        { "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {}, \"vary\": [{\"pointer\": \"/a\", "
          "\"from\": 0, \"to\": 2, \"count\": 3, \"scale\": \"log\"}]}}", "/study/vary/0/from" },
        { "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {}, \"combine\": \"cross\"}}",
          "/study/combine" },
        { "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {}, \"vary\": [{\"pointer\": \"/a\", "
          "\"from\": 0, \"to\": 1, \"count\": 51}]}}", "/study/vary/0/count" },
        { "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {}, \"vary\": ["
          "{\"pointer\": \"/a\", \"from\": 0, \"to\": 1, \"count\": 10},"
          "{\"pointer\": \"/b\", \"from\": 0, \"to\": 1, \"count\": 10}]}}", "/study/vary" },
        { "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {\"shapes\": []}, \"vary\": ["
          "{\"pointer\": \"/shapes/3\", \"values\": [1]}]}}", "/study/vary/0/pointer" },
        { "{\"studdy\": {}}", "/studdy" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        assert_int_equal(td_post_json(&daemon_, "/v1/jobs", cases[i].body, &r), 0);
        if (r.status != 422)
            fprintf(stderr, "case %zu: %ld %s\n", i, r.status, r.body);
        json_decref(td_assert_problem(&r, 422, cases[i].field));
        td_response_free(&r);
    }
    assert_int_equal(td_post_json(&daemon_, "/v1/jobs", "{\"study\": ", &r), 0);
    json_decref(td_assert_problem(&r, 400, NULL));
    td_response_free(&r);
}

/* ---- NDJSON while the job runs ---- */

typedef struct {
    const td_daemon_t *d;
    char id[64];
    char *buf;
    size_t len;
    int lines;
    int first_line_while_running;   /* -1 unknown, 0/1 */
} ndjson_t;

static size_t ndjson_write(char *p, size_t size, size_t n, void *cls)
{
    ndjson_t *s = cls;
    size_t k = size * n;
    char *nb = realloc(s->buf, s->len + k + 1);
    if (!nb)
        return 0;
    s->buf = nb;
    memcpy(s->buf + s->len, p, k);
    s->len += k;
    s->buf[s->len] = '\0';
    int lines = 0;
    for (size_t i = 0; i < s->len; i++)
        lines += s->buf[i] == '\n';
    if (lines > 0 && s->lines == 0) {
        /* The first complete line is here: is the job still running? */
        json_t *j = get_job(s->d, s->id);
        s->first_line_while_running = !finished(j) && progress(j, "done") < progress(j, "total");
        json_decref(j);
    }
    s->lines = lines;
    return k;
}

static void test_ndjson_streams_while_running(void **state)
{
    (void)state;
    json_t *job = post_job(&daemon_,
        "{\"study\": {\"endpoint\": \"/v1/optimal-gait\", \"request\": " SLOW_OG ", \"vary\": "
        "[{\"pointer\": \"/model/drag_ratio\", \"values\": [1.8, 2.2, 2.6, 3.0]}]}}", NULL);
    ndjson_t s = { &daemon_, "", NULL, 0, 0, -1 };
    snprintf(s.id, sizeof s.id, "%s", json_string_value(json_object_get(job, "id")));
    json_decref(job);
    char url[256];
    snprintf(url, sizeof url, "%s/v1/jobs/%s/results", daemon_.base_url, s.id);
    CURL *c = curl_easy_init();
    struct curl_slist *h = curl_slist_append(NULL, "Accept: application/x-ndjson");
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, h);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, ndjson_write);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, &s);
    curl_easy_setopt(c, CURLOPT_TIMEOUT, 600L);
    assert_int_equal(curl_easy_perform(c), CURLE_OK);
    long code = 0;
    curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &code);
    char *ct = NULL;
    curl_easy_getinfo(c, CURLINFO_CONTENT_TYPE, &ct);
    assert_int_equal(code, 200);
    assert_string_equal(ct, "application/x-ndjson");
    curl_slist_free_all(h);
    curl_easy_cleanup(c);
    assert_int_equal(s.first_line_while_running, 1);
    /* Four lines, one item each, every index once. */
    assert_int_equal(s.lines, 4);
    int seen[4] = { 0 };
    char *save = NULL;
    for (char *line = strtok_r(s.buf, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        json_t *it = json_loads(line, 0, NULL);
        assert_non_null(it);
        json_int_t idx = json_integer_value(json_object_get(it, "index"));
        assert_true(idx >= 0 && idx < 4);
        seen[idx]++;
        assert_string_equal(json_string_value(json_object_get(it, "status")), "succeeded");
        assert_true(json_is_array(json_object_get(json_object_get(it, "answer"), "solutions")));
        json_decref(it);
    }
    for (int i = 0; i < 4; i++)
        assert_int_equal(seen[i], 1);
    free(s.buf);
    json_t *fin = get_job(&daemon_, s.id);
    assert_string_equal(status_of(fin), "succeeded");
    json_decref(fin);
}

/* ---- interactive requests during a study; cancel; workers free ---- */

static long healthz_running(const td_daemon_t *d)
{
    td_response_t r;
    assert_int_equal(td_get(d, "/healthz", &r), 0);
    json_t *j = td_json(&r);
    td_response_free(&r);
    long n = (long)json_integer_value(json_object_get(json_object_get(j, "queue"), "running"));
    json_decref(j);
    return n;
}

static void test_interactive_during_study_then_cancel(void **state)
{
    (void)state;
    json_t *job = post_job(&daemon_,
        "{\"study\": {\"endpoint\": \"/v1/optimal-gait\", \"request\": " SLOW_OG ", \"vary\": "
        "[{\"pointer\": \"/model/drag_ratio\", \"from\": 4, \"to\": 8, \"count\": 8}]}}", NULL);
    char id[64];
    snprintf(id, sizeof id, "%s", json_string_value(json_object_get(job, "id")));
    json_decref(job);
    /* Wait until an item runs (the job is running and a worker is busy). */
    for (int i = 0; i < 3000; i++) {
        json_t *j = get_job(&daemon_, id);
        int running = strcmp(status_of(j), "running") == 0;
        json_decref(j);
        if (running && healthz_running(&daemon_) >= 1)
            break;
        usleep(10000);
    }
    double waited0 = td_metric(&daemon_, "gaitd_tasks_waited_total");
    assert_true(waited0 >= 0);
    /* Interactive requests, one at a time, while items run: each finds the
     * worker the items leave free. */
    for (int i = 0; i < 10; i++) {
        char body[128];
        snprintf(body, sizeof body, "{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[%d.05, 0.3]]}",
                 i % 2);
        json_decref(td_post_ok(&daemon_, "/v1/connection", body, NULL));
    }
    json_t *mid = get_job(&daemon_, id);
    assert_string_equal(status_of(mid), "running");
    assert_true(progress(mid, "done") < progress(mid, "total"));
    json_decref(mid);
    assert_true(td_metric(&daemon_, "gaitd_tasks_waited_total") == waited0);

    /* Cancel: the job answers cancelled at once, its running item ends
     * cancelled and the worker becomes free. */
    char path[160];
    snprintf(path, sizeof path, "/v1/jobs/%s", id);
    td_response_t r;
    assert_int_equal(td_request(&daemon_, "DELETE", path, NULL, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    json_t *c = td_json(&r);
    td_response_free(&r);
    assert_string_equal(status_of(c), "cancelled");
    json_decref(c);
    int free_again = 0;
    for (int i = 0; i < 6000 && !free_again; i++) {
        free_again = healthz_running(&daemon_) == 0;
        if (!free_again)
            usleep(20000);
    }
    assert_true(free_again);
    json_t *res = get_results(&daemon_, id);
    json_t *items = json_object_get(res, "items");
    assert_int_equal(json_array_size(items), 8);
    size_t n_cancelled = 0;
    for (size_t i = 0; i < 8; i++) {
        json_t *it = json_array_get(items, i);
        const char *s = json_string_value(json_object_get(it, "status"));
        assert_true(strcmp(s, "succeeded") == 0 || strcmp(s, "cancelled") == 0);
        if (strcmp(s, "cancelled") == 0) {
            n_cancelled++;
            assert_true(json_is_null(json_object_get(it, "answer")));
        }
    }
    assert_true(n_cancelled >= 1);
    /* The last item is never reached: nothing of it is in the cache. */
    json_t *last = json_array_get(items, 7);
    assert_string_equal(json_string_value(json_object_get(last, "status")), "cancelled");
    json_decref(res);
    td_response_t direct;
    assert_int_equal(td_post_json(&daemon_, "/v1/optimal-gait",
                                  "{\"model\": {\"preset\": \"purcell\", \"drag_ratio\": 8}, "
                                  "\"search\": {\"samples\": 400}, \"compare_zero_level\": true}",
                                  &direct), 0);
    assert_int_equal(direct.status, 200);
    assert_string_equal(td_header(&direct, "X-Cache"), "MISS");
    td_response_free(&direct);

    /* A second DELETE removes the finished job; then it is gone. */
    assert_int_equal(td_request(&daemon_, "DELETE", path, NULL, NULL, &r), 0);
    assert_int_equal(r.status, 204);
    td_response_free(&r);
    assert_int_equal(td_get(&daemon_, path, &r), 0);
    json_decref(td_assert_problem(&r, 404, NULL));
    td_response_free(&r);
}

/* ---- routing: 404, 405, listing, respond-async, limits ---- */

static void test_routes_and_listing(void **state)
{
    (void)state;
    td_response_t r;
    static const char *const missing[] = { "/v1/jobs/0123456789abcdef0123456789abcdef",
                                           "/v1/jobs/nope/results", "/v1/jobs/x/y",
                                           "/v1/jobs/0123456789abcdef0123456789abcdef0" };
    for (size_t i = 0; i < 4; i++) {
        assert_int_equal(td_get(&daemon_, missing[i], &r), 0);
        json_decref(td_assert_problem(&r, 404, NULL));
        td_response_free(&r);
    }
    assert_int_equal(td_request(&daemon_, "PUT", "/v1/jobs", NULL, NULL, &r), 0);
    json_decref(td_assert_problem(&r, 405, NULL));
    assert_non_null(strstr(td_header(&r, "Allow"), "POST"));
    td_response_free(&r);
    assert_int_equal(td_request(&daemon_, "OPTIONS", "/v1/jobs/abc", NULL, NULL, &r), 0);
    assert_int_equal(r.status, 204);
    assert_non_null(strstr(td_header(&r, "Allow"), "DELETE"));
    td_response_free(&r);
    const char *text[] = { "Content-Type: text/plain", NULL };
    assert_int_equal(td_request(&daemon_, "POST", "/v1/jobs", text, "{}", &r), 0);
    json_decref(td_assert_problem(&r, 415, NULL));
    td_response_free(&r);

    /* Two new jobs are listed newest first. */
    const char *study = "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {\"model\": "
                        "{\"preset\": \"purcell\"}, \"shapes\": [[0.4, 0.4]]}}}";
    json_t *a = post_job(&daemon_, study, NULL);
    json_t *b = post_job(&daemon_, study, NULL);
    assert_int_equal(td_get(&daemon_, "/v1/jobs?limit=2", &r), 0);
    assert_int_equal(r.status, 200);
    json_t *l = td_json(&r);
    td_response_free(&r);
    json_t *jobs = json_object_get(l, "jobs");
    assert_int_equal(json_array_size(jobs), 2);
    assert_string_equal(json_string_value(json_object_get(json_array_get(jobs, 0), "id")),
                        json_string_value(json_object_get(b, "id")));
    assert_string_equal(json_string_value(json_object_get(json_array_get(jobs, 1), "id")),
                        json_string_value(json_object_get(a, "id")));
    assert_true(json_integer_value(json_object_get(l, "total")) >= 2);
    json_decref(l);
    json_decref(a);
    json_decref(b);
    assert_int_equal(td_get(&daemon_, "/v1/jobs?limit=0", &r), 0);
    json_decref(td_assert_problem(&r, 400, NULL));
    td_response_free(&r);
}

static void test_respond_async(void **state)
{
    (void)state;
    const char *body = "{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0.7, -0.2]]}";
    const char *h[] = { "Content-Type: application/json", "Prefer: respond-async", NULL };
    td_response_t r;
    assert_int_equal(td_request(&daemon_, "POST", "/v1/connection", h, body, &r), 0);
    assert_int_equal(r.status, 202);
    assert_string_equal(td_header(&r, "Preference-Applied"), "respond-async");
    json_t *job = td_json(&r);
    assert_string_equal(json_string_value(json_object_get(job, "kind")), "request");
    assert_int_equal((int)progress(job, "total"), 1);
    char id[64];
    snprintf(id, sizeof id, "%s", json_string_value(json_object_get(job, "id")));
    json_decref(job);
    td_response_free(&r);
    json_decref(wait_job(&daemon_, id));
    json_t *res = get_results(&daemon_, id);
    json_t *direct = td_post_ok(&daemon_, "/v1/connection", body, NULL);
    assert_true(json_equal(direct, json_object_get(json_array_get(json_object_get(res, "items"), 0),
                                                   "answer")));
    json_decref(direct);
    json_decref(res);
    /* A bad request is its own problem, no job. */
    assert_int_equal(td_request(&daemon_, "POST", "/v1/connection", h, "{\"model\": 1}", &r), 0);
    json_decref(td_assert_problem(&r, 422, "/model"));
    assert_null(td_header(&r, "Preference-Applied"));
    td_response_free(&r);
}

/* --jobs-max 4: a fifth queued or running job is refused 503. */
static void test_job_limit(void **state)
{
    (void)state;
    const char *slow = "{\"study\": {\"endpoint\": \"/v1/optimal-gait\", \"request\": " SLOW_OG
                       ", \"vary\": [{\"pointer\": \"/model/drag_ratio\", \"values\": [5.1, 5.2]}]}}";
    char ids[4][64];
    for (int i = 0; i < 4; i++) {
        json_t *j = post_job(&daemon_, slow, NULL);
        snprintf(ids[i], sizeof ids[i], "%s", json_string_value(json_object_get(j, "id")));
        json_decref(j);
    }
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, "/v1/jobs", slow, &r), 0);
    json_decref(td_assert_problem(&r, 503, NULL));
    assert_non_null(td_header(&r, "Retry-After"));
    td_response_free(&r);
    for (int i = 0; i < 4; i++) {
        char path[160];
        snprintf(path, sizeof path, "/v1/jobs/%.40s", ids[i]);
        assert_int_equal(td_request(&daemon_, "DELETE", path, NULL, NULL, &r), 0);
        assert_int_equal(r.status, 200);
        td_response_free(&r);
    }
}

/* The CSV of results is served whatever other endpoints do with text/csv. */
static void test_results_csv_not_refused(void **state)
{
    (void)state;
    json_t *j = post_job(&daemon_,
        "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {\"model\": {\"preset\": "
        "\"purcell\"}, \"shapes\": [[0.3, 0.3]]}}}", NULL);
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s/results", json_string_value(json_object_get(j, "id")));
    json_decref(wait_job(&daemon_, json_string_value(json_object_get(j, "id"))));
    json_decref(j);
    const char *h[] = { "Accept: text/csv", NULL };
    td_response_t r;
    assert_int_equal(td_request(&daemon_, "GET", path, h, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    assert_non_null(strstr(td_header(&r, "Content-Type"), "text/csv"));
    assert_string_equal(r.body, "status\r\nsucceeded\r\n");
    td_response_free(&r);
    const char *h2[] = { "Accept: text/csv, application/json;q=0.5", NULL };
    char bad[300];
    snprintf(bad, sizeof bad, "%s?fields=solutions", path);
    assert_int_equal(td_request(&daemon_, "GET", bad, h2, NULL, &r), 0);
    json_decref(td_assert_problem(&r, 400, NULL));
    td_response_free(&r);
}

static void test_api_key(void **state)
{
    (void)state;
    td_daemon_t d;
    assert_int_equal(td_daemon_start(&d, "--api-key sekrit"), 0);
    td_response_t r;
    assert_int_equal(td_get(&d, "/v1/jobs", &r), 0);
    assert_int_equal(r.status, 401);
    td_response_free(&r);
    const char *h[] = { "X-API-Key: sekrit", NULL };
    assert_int_equal(td_request(&d, "GET", "/v1/jobs", h, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    td_response_free(&r);
    assert_int_equal(td_get(&d, "/healthz", &r), 0);
    json_t *hz = td_json(&r);
    td_response_free(&r);
    /* --cache :memory: (the test default): jobs are not persistent. */
    assert_true(json_is_false(json_object_get(json_object_get(hz, "jobs"), "persistent")));
    json_decref(hz);
    assert_int_equal(td_daemon_stop(&d), 0);
}

int main(void)
{
    curl_global_init(CURL_GLOBAL_DEFAULT);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_study_lifecycle),
        cmocka_unit_test(test_repeated_study_from_cache),
        cmocka_unit_test(test_grid_zip_and_csv),
        cmocka_unit_test(test_invalid_combination_refused_whole),
        cmocka_unit_test(test_ndjson_streams_while_running),
        cmocka_unit_test(test_interactive_during_study_then_cancel),
        cmocka_unit_test(test_routes_and_listing),
        cmocka_unit_test(test_respond_async),
        cmocka_unit_test(test_job_limit),
        cmocka_unit_test(test_results_csv_not_refused),
        cmocka_unit_test(test_api_key),
    };
    int rc = cmocka_run_group_tests(tests, setup, teardown);
    curl_global_cleanup();
    return rc;
}
