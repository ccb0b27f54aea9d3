/* test_api_continuation: the continuation job kind of POST /v1/jobs
 * ({"continuation": {...}}) through the real daemon.
 *
 * Checked: 202 and a job of kind "continuation"; its results as JSON (the
 * branches, events and points), as NDJSON (one line per accepted point and
 * per event, in the answer's order) and as CSV (one row per point); points
 * of each branch kind in Purcell's bound range equal to the answer of an
 * independent POST /v1/optimal-gait at their parameter value (bound = the
 * point's parameter, sent with 17 digits so it is the same double) to 1e-9
 * in phi1(0), or in the corner family's lambda3(0) excess; the problems of
 * bad input naming their field; a zero-level topology event over Purcell's
 * drag ratio; and a DELETE cancelling a running
 * continuation like any job (its item ends cancelled, the workers free). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "daemon.h"

static td_daemon_t daemon_;

static int setup(void **state)
{
    (void)state;
    return td_daemon_start(&daemon_, "--workers 2 --deadline-ms 600000");
}

static int teardown(void **state)
{
    (void)state;
    return td_daemon_stop(&daemon_);
}

static json_t *post_job(const char *body)
{
    td_response_t r;
    assert_int_equal(td_post_json(&daemon_, "/v1/jobs", body, &r), 0);
    if (r.status != 202)
        fprintf(stderr, "POST /v1/jobs: %ld %s\n", r.status, r.body);
    assert_int_equal(r.status, 202);
    json_t *j = td_json(&r);
    td_response_free(&r);
    assert_non_null(j);
    assert_string_equal(json_string_value(json_object_get(j, "kind")), "continuation");
    return j;
}

static json_t *get_path(const char *path, const char *accept, td_response_t *keep)
{
    char h[96];
    snprintf(h, sizeof h, "Accept: %s", accept);
    const char *headers[] = {h, NULL};
    td_response_t r;
    assert_int_equal(td_request(&daemon_, "GET", path, headers, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    json_t *j = strcmp(accept, "application/json") == 0 ? td_json(&r) : NULL;
    if (keep)
        *keep = r;
    else
        td_response_free(&r);
    return j;
}

static const char *status_of(const json_t *job)
{
    return json_string_value(json_object_get(job, "status"));
}

/* Polls until the job has finished (a safety bound, not a timing check). */
static json_t *wait_job(const char *id)
{
    char path[96];
    snprintf(path, sizeof path, "/v1/jobs/%s", id);
    for (int i = 0; i < 30000; i++) {
        json_t *j = get_path(path, "application/json", NULL);
        const char *s = status_of(j);
        if (strcmp(s, "queued") != 0 && strcmp(s, "running") != 0)
            return j;
        json_decref(j);
        usleep(20000);
    }
    fail_msg("job %s did not finish", id);
    return NULL;
}

static json_t *run_continuation(const char *body, char id[64])
{
    json_t *job = post_job(body);
    snprintf(id, 64, "%s", json_string_value(json_object_get(job, "id")));
    json_decref(job);
    json_t *fin = wait_job(id);
    assert_string_equal(status_of(fin), "succeeded");
    json_decref(fin);
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s/results", id);
    json_t *res = get_path(path, "application/json", NULL);
    assert_non_null(res);
    return res;
}

/* The direct solve's unknown of the solution of this family and direction
 * at bound b; NAN when it finds none. */
static double direct_unknown(double b, const char *family, const char *direction)
{
    char body[256];
    snprintf(body, sizeof body,
             "{\"model\": {\"preset\": \"purcell\"}, \"bound\": %.17g, \"points\": 64}", b);
    json_t *a = td_post_ok(&daemon_, "/v1/optimal-gait", body, NULL);
    double u = NAN;
    json_t *sols = json_object_get(a, "solutions");
    for (size_t i = 0; i < json_array_size(sols); i++) {
        json_t *s = json_array_get(sols, i);
        int corner = strcmp(json_string_value(json_object_get(s, "start")), "corner") == 0;
        if (corner != (strcmp(family, "corner") == 0) ||
            strcmp(json_string_value(json_object_get(s, "direction")), direction) != 0)
            continue;
        u = json_number_value(json_object_get(s, corner ? "corner_lambda3_excess" : "phi1_0"));
    }
    json_decref(a);
    return u;
}

/* Up to `per_kind` grid points of each (family, direction) compared with
 * direct solves; returns how many kinds were compared at least twice. */
static int compare_with_direct(const json_t *points, int per_kind)
{
    const char *kinds[3][2] = {{"diagonal", "cw"}, {"corner", "ccw"}, {"diagonal", "ccw"}};
    int done[3] = {0, 0, 0}, kinds_ok = 0;
    for (size_t i = 0; i < json_array_size(points); i++) {
        json_t *p = json_array_get(points, i);
        const char *fam = json_string_value(json_object_get(p, "family"));
        const char *dir = json_string_value(json_object_get(p, "direction"));
        int k = -1;
        for (int q = 0; q < 3; q++)
            if (strcmp(kinds[q][0], fam) == 0 && strcmp(kinds[q][1], dir) == 0)
                k = q;
        if (k < 0 || done[k] >= per_kind || !json_is_true(json_object_get(p, "on_grid")))
            continue;
        double b = json_number_value(json_object_get(p, "parameter"));
        double want = direct_unknown(b, fam, dir);
        assert_true(isfinite(want));
        double got = json_number_value(json_object_get(
            p, strcmp(fam, "corner") == 0 ? "corner_lambda3_excess" : "phi1_0"));
        if (!(fabs(got - want) < 1e-9))
            fprintf(stderr, "%s %s at b = %.17g: %.17g against %.17g\n", fam, dir, b, got, want);
        assert_true(fabs(got - want) < 1e-9);
        if (++done[k] == 2)
            kinds_ok++;
    }
    return kinds_ok;
}

static size_t count_lines(const char *s)
{
    size_t n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

static void test_bound_continuation(void **state)
{
    (void)state;
    char id[64];
    /* Purcell from b = 2.6: the forward gait and the corner-start reversed
     * gait (grid values 2.62, 2.64, 2.66, inside the direct corner scan) */
    json_t *res = run_continuation(
        "{\"continuation\": {\"request\": {\"model\": {\"preset\": \"purcell\"}}, "
        "\"parameter\": {\"name\": \"bound\", \"from\": 2.6, \"to\": 2.66}, \"max_step\": 0.02}}",
        id);
    json_t *items = json_object_get(res, "items");
    assert_int_equal(json_array_size(items), 1);
    json_t *ans = json_object_get(json_array_get(items, 0), "answer");
    json_t *points = json_object_get(ans, "points"), *events = json_object_get(ans, "events");
    assert_true(json_array_size(points) > 4);
    assert_int_equal(json_array_size(json_object_get(ans, "branches")), 2);
    assert_string_equal(json_string_value(json_object_get(ans, "version")), "continuation-2");
    assert_int_equal(compare_with_direct(points, 2), 2);

    /* NDJSON: every point and event, in the answer's order */
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s/results", id);
    td_response_t r;
    get_path(path, "application/x-ndjson", &r);
    assert_int_equal(count_lines(r.body),
                     json_array_size(points) + json_array_size(events));
    size_t np = 0;
    char *save = NULL;
    for (char *line = strtok_r(r.body, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        json_t *l = json_loads(line, 0, NULL);
        assert_non_null(l);
        const char *type = json_string_value(json_object_get(l, "type"));
        assert_non_null(type);
        if (strcmp(type, "point") == 0) {
            assert_true(json_equal(l, json_array_get(points, np)));
            np++;
        } else {
            assert_string_equal(type, "event");
        }
        json_decref(l);
    }
    assert_int_equal(np, json_array_size(points));
    td_response_free(&r);

    /* CSV: a header and one row per point */
    get_path(path, "text/csv", &r);
    const char *header = "branch,family,goal,parameter,phi1_0,lambda3_0,corner_lambda3_excess,"
                         "x,direction,arcs,on_grid\r\n";
    assert_true(strncmp(r.body, header, strlen(header)) == 0);
    assert_int_equal(count_lines(r.body), json_array_size(points) + 1);
    td_response_free(&r);
    json_decref(res);
}

static void test_reversed_diagonal_branch(void **state)
{
    (void)state;
    char id[64];
    /* the diagonal-start reversed gait from b = 2.8 (the direct scan
     * reaches its phi1(0) ~ 2.70-2.72 below b - 0.01) */
    json_t *res = run_continuation(
        "{\"continuation\": {\"request\": {\"model\": {\"preset\": \"purcell\"}}, "
        "\"parameter\": {\"name\": \"bound\", \"from\": 2.8, \"to\": 3.0}, \"max_step\": 0.1}}",
        id);
    json_t *ans = json_object_get(json_array_get(json_object_get(res, "items"), 0), "answer");
    assert_int_equal(compare_with_direct(json_object_get(ans, "points"), 3), 2);
    json_decref(res);
}

static void test_bad_input(void **state)
{
    (void)state;
    static const struct {
        const char *body, *field;
    } cases[] = {
        {"{\"continuation\": {\"request\": {\"model\": {\"preset\": \"perfect_fluid_eta_1_2\"}}, "
         "\"parameter\": {\"name\": \"drag_ratio\", \"from\": 1, \"to\": 2}}}",
         "/continuation/parameter/name"},
        {"{\"continuation\": {\"request\": {\"model\": {\"preset\": \"purcell\"}}, "
         "\"parameter\": {\"name\": \"length\", \"from\": 1, \"to\": 2}}}",
         "/continuation/parameter/name"},
        {"{\"continuation\": {\"request\": {\"model\": {\"preset\": \"purcell\"}}, "
         "\"parameter\": {\"name\": \"bound\", \"from\": 3, \"to\": 3}}}",
         "/continuation/parameter/to"},
        {"{\"continuation\": {\"request\": {\"model\": {\"preset\": \"purcell\"}}, "
         "\"parameter\": {\"name\": \"bound\", \"from\": 2.6, \"to\": 3}, \"max_step\": -1}}",
         "/continuation/max_step"},
        {"{\"continuation\": {\"request\": {\"model\": {\"preset\": \"purcell\"}}, "
         "\"parameter\": {\"name\": \"drag_ratio\", \"from\": 2, \"to\": 1000}}}",
         "/continuation/parameter/to"},
        {"{\"continuation\": {\"request\": {\"model\": {\"type\": \"purcell\", \"drag_ratio\": -1}}, "
         "\"parameter\": {\"name\": \"bound\", \"from\": 2.6, \"to\": 3}}}",
         "/continuation/request/model/drag_ratio"},
        {"{\"continuation\": {\"request\": {\"model\": {\"preset\": \"purcell\"}}, "
         "\"parameter\": {\"name\": \"bound\", \"from\": 2.6, \"to\": 3}, \"step\": 0.1}}",
         "/continuation/step"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        td_response_t r;
        assert_int_equal(td_post_json(&daemon_, "/v1/jobs", cases[i].body, &r), 0);
        json_t *p = td_assert_problem(&r, 422, cases[i].field);
        json_decref(p);
        td_response_free(&r);
    }
}

static void test_cancel(void **state)
{
    (void)state;
    /* 1900 rescans: minutes of work, cancelled long before its end */
    json_t *job = post_job(
        "{\"continuation\": {\"request\": {\"model\": {\"preset\": \"purcell\"}}, "
        "\"parameter\": {\"name\": \"bound\", \"from\": 2.6, \"to\": 6.4}, \"max_step\": 0.002}}");
    char path[96];
    snprintf(path, sizeof path, "/v1/jobs/%s", json_string_value(json_object_get(job, "id")));
    json_decref(job);
    td_response_t r;
    assert_int_equal(td_request(&daemon_, "DELETE", path, NULL, NULL, &r), 0);
    assert_int_equal(r.status, 200);
    json_t *j = td_json(&r);
    assert_string_equal(status_of(j), "cancelled");
    json_decref(j);
    td_response_free(&r);
    /* the running item stops at its next budget check */
    for (int i = 0; i < 30000; i++) {
        j = get_path(path, "application/json", NULL);
        json_int_t cancelled =
            json_integer_value(json_object_get(json_object_get(j, "items"), "cancelled"));
        json_decref(j);
        if (cancelled == 1)
            break;
        usleep(20000);
    }
    j = get_path(path, "application/json", NULL);
    assert_int_equal(json_integer_value(json_object_get(json_object_get(j, "items"), "cancelled")),
                     1);
    assert_string_equal(status_of(j), "cancelled");
    json_decref(j);
}


static void test_drag_ratio_zero_level(void **state)
{
    (void)state;
    char id[64];
    /* Purcell's drag ratio from 6 to 10: the forward gait all the way, and
     * the four mirror-image saddles of H_x crossing 0 once (located by the
     * core test against H_x either side) */
    json_t *res = run_continuation(
        "{\"continuation\": {\"request\": {\"model\": {\"preset\": \"purcell\"}}, "
        "\"parameter\": {\"name\": \"drag_ratio\", \"from\": 6, \"to\": 10}, "
        "\"max_step\": 0.5}}",
        id);
    json_t *ans = json_object_get(json_array_get(json_object_get(res, "items"), 0), "answer");
    assert_true(json_is_true(json_object_get(ans, "zero_level")));
    json_t *events = json_object_get(ans, "events");
    int found = 0;
    for (size_t i = 0; i < json_array_size(events); i++) {
        json_t *e = json_array_get(events, i);
        if (strcmp(json_string_value(json_object_get(e, "kind")), "zero_level") != 0)
            continue;
        found++;
        json_t *br = json_object_get(e, "bracket");
        assert_true(json_number_value(json_array_get(br, 1)) -
                        json_number_value(json_array_get(br, 0)) < 1e-6);
        assert_int_equal(json_array_size(json_object_get(e, "location")), 2);
        assert_int_equal(json_integer_value(json_object_get(e, "saddles")), 4);
        assert_int_equal(json_integer_value(json_object_get(e, "branch")), -1);
    }
    assert_int_equal(found, 1);
    json_decref(res);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_cancel),
        cmocka_unit_test(test_bound_continuation),
        cmocka_unit_test(test_reversed_diagonal_branch),
        cmocka_unit_test(test_drag_ratio_zero_level),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
