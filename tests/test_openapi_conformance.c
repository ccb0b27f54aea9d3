/* test_openapi_conformance: openapi.yaml describes what the daemon answers.
 *
 * A representative set of valid requests to every documented operation and
 * the documented error cases (400, 401, 404, 405, 406, 413, 415, 422, 304) is sent
 * to the real daemon (tests/support/daemon.h, --cache :memory:); each exchange
 * (method, path, status, content type, the headers ETag, X-Cache, Retry-After,
 * WWW-Authenticate and Allow, body, the request and its header names) is
 * written to a temporary directory and tests/support/openapi_validate.py
 * (Debian's /usr/bin/python3 with python3-yaml and python3-jsonschema) checks
 * it against the document with OpenAPI 3.0.3 semantics: the status is
 * documented for the operation, the content type for the status, the body
 * validates against the schema (closed: undocumented answer members fail;
 * nullable admits null only where the enum lists it; a discriminator selects
 * the schema its mapping names), each recorded header is documented for its
 * response and matches its schema, every request body sent as valid validates
 * against the request schema, and every example of the document validates
 * against its schema.  The statuses asserted here are the API contract as the
 * README documents it (a valid request is a 200; each error case its status).
 *
 * The validator is itself checked (a validator that accepts everything would
 * make this test unable to fail): recorded answers are mutated -- a required
 * member removed, a member given the wrong type, an undocumented member added,
 * an undocumented status or header -- and each mutation must be rejected; and
 * copies of the document with one OpenAPI mistake each (a discriminator
 * mapping to the wrong schema, a nullable enum without null, an example of the
 * wrong type, a bogus key from an unquoted comma, an undocumented ETag, a
 * keyless path documented as needing the key) must be rejected too.
 *
 * $GAITD_OPENAPI names the document (tests/run.sh sets it); the validator is
 * found next to it under tests/support/, or at $GAITD_OPENAPI_VALIDATOR. */
#include <dirent.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "daemon.h"

#define PYTHON "/usr/bin/python3"

static td_daemon_t daemon_;     /* --max-body 65536, every exchange but 401 */
static td_daemon_t keyed_;      /* --api-key, for the 401 answers */
static td_daemon_t hurried_;    /* --deadline-ms 1, for a 504 answer */
static char dir_[256];          /* recorded exchanges */
static int n_exchanges_;

static const char *openapi_path(void)
{
    const char *p = getenv("GAITD_OPENAPI");
    return p && *p ? p : "openapi.yaml";
}

static void validator_path(char *out, size_t n)
{
    const char *v = getenv("GAITD_OPENAPI_VALIDATOR");
    if (v && *v) {
        snprintf(out, n, "%s", v);
        return;
    }
    const char *doc = openapi_path();
    const char *slash = strrchr(doc, '/');
    if (slash)
        snprintf(out, n, "%.*s/tests/support/openapi_validate.py", (int)(slash - doc), doc);
    else
        snprintf(out, n, "tests/support/openapi_validate.py");
}

static int setup(void **state)
{
    (void)state;
    snprintf(dir_, sizeof dir_, "/tmp/gaitd-openapi-XXXXXX");
    if (!mkdtemp(dir_))
        return -1;
    if (td_daemon_start(&daemon_, "--workers 2 --max-body 65536 --cache :memory:") != 0)
        return -1;
    if (td_daemon_start(&keyed_, "--workers 1 --api-key conformance-key --cache :memory:") != 0)
        return -1;
    return td_daemon_start(&hurried_, "--workers 1 --deadline-ms 1 --cache :memory:");
}

static void remove_dir(const char *path)
{
    DIR *d = opendir(path);
    if (!d)
        return;
    struct dirent *e;
    char p[512];
    while ((e = readdir(d))) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        snprintf(p, sizeof p, "%s/%s", path, e->d_name);
        struct stat st;
        if (lstat(p, &st) == 0 && S_ISDIR(st.st_mode))
            remove_dir(p);
        else
            unlink(p);
    }
    closedir(d);
    rmdir(path);
}

static int teardown(void **state)
{
    (void)state;
    int a = td_daemon_stop(&daemon_);
    int b = td_daemon_stop(&keyed_);
    int c = td_daemon_stop(&hurried_);
    if (!getenv("GAITD_KEEP_EXCHANGES"))
        remove_dir(dir_);
    else
        fprintf(stderr, "exchanges kept in %s\n", dir_);
    return a == 0 && b == 0 && c == 0 ? 0 : -1;
}

/* What the validator checks of the request body. */
enum { REQ_UNCHECKED = 0, REQ_VALID = 1, REQ_INVALID = -1 };

/* Write one exchange as JSON for the validator.  check is REQ_VALID for a
 * request the daemon accepted (it must satisfy the documented request schema)
 * and REQ_INVALID for a 422 whose cause the schema expresses (it must not). */
static void record(const td_daemon_t *d, const char *name, const char *method, const char *path,
                   const char *const *req_headers, const td_response_t *r, const char *req_ct,
                   const char *req, int check)
{
    const char *ct = td_header(r, "Content-Type");
    const char *allow = td_header(r, "Allow");
    json_t *ex = json_pack("{s:s, s:s, s:s, s:I, s:s?, s:s?, s:s%, s:s?, s:s?, s:b, s:b}",
                           "name", name, "method", method, "path", path,
                           "status", (json_int_t)r->status, "content_type", ct,
                           "allow", allow, "body", r->body ? r->body : "", r->body ? r->body_len : 0,
                           "request_content_type", req_ct, "request", req,
                           "validate_request", check == REQ_VALID, "keyed", d == &keyed_);
    assert_non_null(ex);
    if (check == REQ_INVALID)
        json_object_set_new(ex, "request_invalid", json_true());
    /* The headers the document must describe where they occur (the validator
     * checks each against its response's documented headers), and the names
     * of the request headers sent (documented parameters or credentials). */
    static const char *const answer_headers[] = {"ETag", "X-Cache", "Retry-After", "X-Request-Id",
                                                 "WWW-Authenticate", "Allow", "Location",
                                                 "Preference-Applied"};
    json_t *hs = json_object();
    for (size_t i = 0; i < sizeof answer_headers / sizeof *answer_headers; i++) {
        const char *v = td_header(r, answer_headers[i]);
        if (v)
            json_object_set_new(hs, answer_headers[i], json_string(v));
    }
    json_object_set_new(ex, "headers", hs);
    json_t *rh = json_array();
    for (size_t i = 0; req_headers && req_headers[i]; i++) {
        const char *colon = strchr(req_headers[i], ':');
        assert_non_null(colon);
        json_array_append_new(rh, json_stringn(req_headers[i], (size_t)(colon - req_headers[i])));
    }
    json_object_set_new(ex, "request_headers", rh);
    char file[512];
    snprintf(file, sizeof file, "%s/%03d-%s.json", dir_, n_exchanges_++, name);
    assert_int_equal(json_dump_file(ex, file, JSON_COMPACT), 0);
    json_decref(ex);
}

/* Send, assert the contract's status, record.  req_ct NULL sends no body type. */
static void exchange_on(const td_daemon_t *d, const char *name, const char *method,
                        const char *path, const char *const *headers, const char *req_ct,
                        const char *body, long want, int check)
{
    td_response_t r;
    const char *h[8];
    size_t n = 0;
    char ctline[128];
    if (req_ct) {
        snprintf(ctline, sizeof ctline, "Content-Type: %s", req_ct);
        h[n++] = ctline;
    }
    for (size_t i = 0; headers && headers[i] && n < 7; i++)
        h[n++] = headers[i];
    h[n] = NULL;
    assert_int_equal(td_request(d, method, path, h, body, &r), 0);
    if (r.status != want)
        print_message("%s: %s %s answered %ld, want %ld: %.400s\n", name, method, path,
                      r.status, want, r.body ? r.body : "");
    assert_int_equal(r.status, want);
    record(d, name, method, path, headers, &r, req_ct, body, check);
    td_response_free(&r);
}

/* A 200 request must satisfy the request schema; a 422 must violate it
 * (post_422_semantic for a cause the schema cannot express). */
static void post(const char *name, const char *path, const char *body, long want)
{
    exchange_on(&daemon_, name, "POST", path, NULL, "application/json", body, want,
                want == 200 ? REQ_VALID : want == 422 ? REQ_INVALID : REQ_UNCHECKED);
}

static void post_422_semantic(const char *name, const char *path, const char *body)
{
    exchange_on(&daemon_, name, "POST", path, NULL, "application/json", body, 422, REQ_UNCHECKED);
}

static void test_infrastructure(void **state)
{
    (void)state;
    exchange_on(&daemon_, "healthz", "GET", "/healthz", NULL, NULL, NULL, 200, 0);
    exchange_on(&daemon_, "metrics", "GET", "/metrics", NULL, NULL, NULL, 200, 0);
    exchange_on(&daemon_, "openapi", "GET", "/openapi.yaml", NULL, NULL, NULL, 200, 0);
    exchange_on(&daemon_, "models", "GET", "/v1/models", NULL, NULL, NULL, 200, 0);

    /* 304: If-None-Match with the ETag the first answer carried. */
    td_response_t r;
    assert_int_equal(td_get(&daemon_, "/v1/models", &r), 0);
    const char *etag = td_header(&r, "ETag");
    assert_non_null(etag);
    char inm[256];
    snprintf(inm, sizeof inm, "If-None-Match: %s", etag);
    td_response_free(&r);
    const char *h[] = {inm, NULL};
    exchange_on(&daemon_, "models-304", "GET", "/v1/models", h, NULL, NULL, 304, 0);

    /* 401 from a daemon with an API key; the key itself gives a 200. */
    exchange_on(&keyed_, "models-401", "GET", "/v1/models", NULL, NULL, NULL, 401, 0);
    /* /healthz, /metrics and /openapi.yaml never need the key. */
    exchange_on(&keyed_, "healthz-no-key", "GET", "/healthz", NULL, NULL, NULL, 200, 0);
    exchange_on(&keyed_, "metrics-no-key", "GET", "/metrics", NULL, NULL, NULL, 200, 0);
    td_response_t ry;
    assert_int_equal(td_get(&keyed_, "/openapi.yaml", &ry), 0);
    record(&keyed_, "openapi-no-key", "GET", "/openapi.yaml", NULL, &ry, NULL, NULL, REQ_UNCHECKED);
    td_response_free(&ry);
    const char *key[] = {"X-API-Key: conformance-key", NULL};
    exchange_on(&keyed_, "models-key", "GET", "/v1/models", key, NULL, NULL, 200, 0);
    const char *bearer[] = {"Authorization: Bearer conformance-key", NULL};
    exchange_on(&keyed_, "connection-bearer", "POST", "/v1/connection", bearer, "application/json",
                "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0,0]]}", 200, REQ_VALID);
    static const char *const compute[] = {"/v1/connection", "/v1/displacement", "/v1/sweep",
                                          "/v1/height-functions", "/v1/optimal-gait"};
    for (size_t i = 0; i < sizeof compute / sizeof *compute; i++)
        exchange_on(&keyed_, "compute-401", "POST", compute[i], NULL, "application/json",
                    "{\"model\":{\"preset\":\"purcell\"}}", 401, 0);
}

static void test_connection(void **state)
{
    (void)state;
    post("connection-middle", "/v1/connection",
         "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0,0],[0.5,-0.5],[-1.2,2.0]]}", 200);
    post("connection-com-mean-derivatives", "/v1/connection",
         "{\"model\":{\"preset\":\"perfect_fluid_eta_1_3\"},\"frame\":\"com_mean\","
         "\"derivatives\":true,\"shapes\":[[0.1,0.2],[-0.4,0.3]]}", 200);
    post("connection-minpert", "/v1/connection",
         "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
         "\"frame_options\":{\"region\":{\"phi1\":[-2,2],\"phi2\":[-2,2]},\"grid\":21},"
         "\"derivatives\":true,\"shapes\":[[0.1,0.2]]}", 200);
    post("connection-explicit-model", "/v1/connection",
         "{\"model\":{\"type\":\"perfect_fluid\",\"links\":[0.5,1,0.7],\"aspect_ratio\":0.3,"
         "\"fluid_density\":1.5,\"body_density\":2},\"frame\":\"middle\",\"shapes\":[[0.3,-0.2]]}", 200);
    post("connection-preset-override", "/v1/connection",
         "{\"model\":{\"preset\":\"purcell\",\"type\":\"purcell\",\"drag_ratio\":3,"
         "\"drag_coefficient\":2},\"shapes\":[[0.3,-0.2]]}", 200);
    post("connection-422-shape", "/v1/connection",
         "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0,0],[1]]}", 422);
    post("connection-perfect-fluid-defaults", "/v1/connection",
         "{\"model\":{\"type\":\"perfect_fluid\"},\"shapes\":[[0,0]]}", 200);
    post("connection-422-unknown-member", "/v1/connection",
         "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0,0]],\"shape\":[0,0]}", 422);
    post("connection-422-no-model-type", "/v1/connection",
         "{\"model\":{},\"shapes\":[[0,0]]}", 422);
    post("connection-422-frame-options", "/v1/connection",
         "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
         "\"frame_options\":{\"grid\":4},\"shapes\":[[0,0]]}", 422);
    post("connection-422-links", "/v1/connection",
         "{\"model\":{\"type\":\"purcell\",\"links\":[1,-1,1]},\"shapes\":[[0,0]]}", 422);
    /* A perfect-fluid member on a Purcell preset: the schema does not tie members to the type. */
    post_422_semantic("connection-422-model", "/v1/connection",
                      "{\"model\":{\"preset\":\"purcell\",\"aspect_ratio\":0.2},\"shapes\":[[0,0]]}");
    post("connection-400", "/v1/connection", "{\"model\":", 400);
    post("connection-metric-derivatives", "/v1/connection",
         "{\"model\":{\"preset\":\"purcell\"},\"metric\":true,\"derivatives\":true,"
         "\"shapes\":[[0,0],[0.5,-0.3]]}", 200);
    post("connection-metric-minpert", "/v1/connection",
         "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"frame\":\"minimum_perturbation\","
         "\"frame_options\":{\"grid\":21},\"metric\":true,\"shapes\":[[0.1,0.2]]}", 200);
    post("connection-metric-false", "/v1/connection",
         "{\"model\":{\"preset\":\"purcell\"},\"metric\":false,\"shapes\":[[0.1,0.2]]}", 200);
    post("connection-422-metric", "/v1/connection",
         "{\"model\":{\"preset\":\"purcell\"},\"metric\":\"yes\",\"shapes\":[[0,0]]}", 422);
    exchange_on(&daemon_, "connection-415", "POST", "/v1/connection", NULL, "text/plain",
                "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0,0]]}", 415, 0);
    exchange_on(&daemon_, "connection-405", "GET", "/v1/connection", NULL, NULL, NULL, 405, 0);

    /* 413: a body over --max-body (65536). */
    size_t n = 100000;
    char *big = malloc(n + 64);
    assert_non_null(big);
    size_t k = (size_t)snprintf(big, n + 64, "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[");
    while (k < n)
        k += (size_t)snprintf(big + k, n + 64 - k, "[0.1,0.2],");
    snprintf(big + k - 1, n + 64 - (k - 1), "]}");
    exchange_on(&daemon_, "connection-413", "POST", "/v1/connection", NULL, "application/json",
                big, 413, 0);
    free(big);
}

static void test_displacement(void **state)
{
    (void)state;
    post("displacement-circle", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":1,"
         "\"phase\":0.7853981633974483}}", 200);
    post("displacement-circle-samples", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"com_mean\",\"gait\":{\"type\":\"circle\","
         "\"amplitude\":0.8,\"center\":[0.2,-0.1],\"direction\":\"cw\"},\"samples\":5,"
         "\"tolerance\":{\"rtol\":1e-10,\"atol\":1e-11}}", 200);
    post("displacement-ellipse", "/v1/displacement",
         "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"gait\":{\"type\":\"ellipse\","
         "\"radii\":[1,0.5],\"rotation\":0.3,\"phase\":0.1},\"methods\":[\"exact\",\"cbvi\"]}", 200);
    post("displacement-square", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"square\",\"half_width\":0.7}}", 200);
    post("displacement-fourier", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"fourier\","
         "\"phi1\":{\"a0\":0.1,\"cos\":[0.8,0.05],\"sin\":[0]},\"phi2\":{\"sin\":[0.8]}},"
         "\"methods\":[\"bvi\"]}", 200);
    post("displacement-polyline", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"polyline\","
         "\"points\":[[1,0],[0,1],[-1,0],[0,-1]]},\"samples\":3}", 200);
    post("displacement-polyline-spline-minpert", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
         "\"frame_options\":{\"grid\":21},\"gait\":{\"type\":\"polyline\","
         "\"points\":[[1,0],[0,1],[-1,0],[0,-1]],\"interpolation\":\"spline\"}}", 200);
    post("displacement-422-gait", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":0}}", 422);
    post("displacement-cbvi-only", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":1},"
         "\"methods\":[\"cbvi\"]}", 200);
    post("displacement-422-missing", "/v1/displacement", "{\"model\":{\"preset\":\"purcell\"}}", 422);
    post("displacement-422-rotation", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"ellipse\",\"radii\":[1,0.5],"
         "\"rotation\":5000}}", 422);
    post("displacement-422-rtol", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":1},"
         "\"tolerance\":{\"rtol\":0.002}}", 422);
    post("displacement-422-samples", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":1},"
         "\"samples\":1}", 422);
    post("displacement-422-frame-options", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
         "\"frame_options\":{\"foo\":1},\"gait\":{\"type\":\"circle\",\"amplitude\":1}}", 422);
    post("displacement-422-method", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"square\",\"half_width\":0.5},"
         "\"methods\":[\"euler\"]}", 422);
    post("displacement-422-polyline", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"polyline\",\"points\":[[0,0],[1,1]]}}", 422);
    post("displacement-400", "/v1/displacement", "[1,", 400);
    post("displacement-costs-purcell", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":1,"
         "\"phase\":0.7853981633974483},\"costs\":true,\"period\":2,\"samples\":3}", 200);
    post("displacement-costs-perfect-fluid", "/v1/displacement",
         "{\"model\":{\"preset\":\"perfect_fluid_eta_1_3\"},\"gait\":{\"type\":\"polyline\","
         "\"points\":[[1,0],[0,1],[-1,0],[0,-1]]},\"methods\":[\"bvi\"],\"costs\":true}", 200);
    post("displacement-422-period", "/v1/displacement",
         "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":1},"
         "\"costs\":true,\"period\":0}", 422);
    /* period needs costs: true, which the schema does not tie together */
    post_422_semantic("displacement-422-period-without-costs", "/v1/displacement",
                      "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\","
                      "\"amplitude\":1},\"period\":2}");
    exchange_on(&daemon_, "displacement-405", "PUT", "/v1/displacement", NULL, "application/json",
                "{}", 405, 0);
}

static void test_sweep(void **state)
{
    (void)state;
    post("sweep-circle", "/v1/sweep",
         "{\"model\":{\"preset\":\"purcell\"},\"family\":\"circle\","
         "\"amplitudes\":{\"from\":0.2,\"to\":4,\"count\":12}}", 200);
    post("sweep-square-methods", "/v1/sweep",
         "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"com_mean\",\"family\":\"square\","
         "\"direction\":\"cw\",\"center\":[0.1,0],\"amplitudes\":{\"from\":0.2,\"to\":1,\"count\":4},"
         "\"methods\":[\"exact\",\"bvi\",\"cbvi\"],\"tolerance\":{\"rtol\":1e-10}}", 200);
    post("sweep-single", "/v1/sweep",
         "{\"model\":{\"preset\":\"perfect_fluid_eta_1_3\"},\"family\":\"circle\",\"phase\":0,"
         "\"amplitudes\":{\"from\":0.5,\"to\":0.5,\"count\":1}}", 200);
    post("sweep-bvi-minpert", "/v1/sweep",
         "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
         "\"frame_options\":{\"grid\":21},\"family\":\"circle\",\"methods\":[\"bvi\"],"
         "\"amplitudes\":{\"from\":0.2,\"to\":1,\"count\":3}}", 200);
    post("sweep-422-count", "/v1/sweep",
         "{\"model\":{\"preset\":\"purcell\"},\"family\":\"circle\","
         "\"amplitudes\":{\"from\":0.2,\"to\":1,\"count\":0}}", 422);
    post("sweep-422", "/v1/sweep",
         "{\"model\":{\"preset\":\"purcell\"},\"family\":\"triangle\","
         "\"amplitudes\":{\"from\":0.2,\"to\":1,\"count\":4}}", 422);
}

static void test_height_functions(void **state)
{
    (void)state;
    post("height-zero-level", "/v1/height-functions",
         "{\"model\":{\"preset\":\"purcell\"},\"grid\":{\"phi1\":{\"from\":-2.5,\"to\":2.5,"
         "\"count\":41},\"phi2\":{\"from\":-2.5,\"to\":2.5,\"count\":41}},\"zero_level\":true}", 200);
    post("height-minpert", "/v1/height-functions",
         "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"minimum_perturbation\","
         "\"frame_options\":{\"grid\":21},\"grid\":{\"phi1\":{\"count\":31},\"phi2\":{\"count\":31}},"
         "\"components\":[\"x\"],\"zero_level\":true,\"junction_tolerance\":0.01}", 200);
    post("height-no-zero-level", "/v1/height-functions",
         "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"frame\":\"com_mean\","
         "\"components\":[\"theta\",\"y\"],\"zero_level\":false,"
         "\"grid\":{\"phi1\":{\"from\":-1,\"to\":1,\"count\":5},\"phi2\":{\"from\":-1,\"to\":2,\"count\":7}}}", 200);
    post("height-413", "/v1/height-functions",
         "{\"model\":{\"preset\":\"purcell\"},\"grid\":{\"phi1\":{\"count\":1001},"
         "\"phi2\":{\"count\":1001}}}", 413);
    post_422_semantic("height-422-frame-options", "/v1/height-functions",
                      "{\"model\":{\"preset\":\"purcell\"},\"frame\":\"middle\",\"frame_options\":{\"grid\":21}}");
    post("height-422", "/v1/height-functions",
         "{\"model\":{\"preset\":\"purcell\"},\"components\":[\"z\"]}", 422);
}

static void test_optimal_gait(void **state)
{
    (void)state;
    post("optimal-gait-purcell", "/v1/optimal-gait", "{\"model\":{\"preset\":\"purcell\"}}", 200);
    post("optimal-gait-bounded", "/v1/optimal-gait",
         "{\"model\":{\"preset\":\"purcell\"},\"bound\":1.0,\"search\":{\"samples\":8},"
         "\"points\":64}", 200);
    post("optimal-gait-compare", "/v1/optimal-gait",
         "{\"model\":{\"preset\":\"purcell\"},\"bound\":null,\"search\":{\"phi1_0\":[0.5,3.4],"
         "\"samples\":12},\"compare_zero_level\":true,\"frame\":\"com_mean\",\"points\":64}", 200);
    post("optimal-gait-perfect-fluid", "/v1/optimal-gait",
         "{\"model\":{\"preset\":\"perfect_fluid_eta_1_2\"},\"search\":{\"samples\":6},\"points\":32}", 200);
    post("optimal-gait-422-points", "/v1/optimal-gait",
         "{\"model\":{\"preset\":\"purcell\"},\"points\":8}", 422);
    /* A 1 ms deadline on a computation of about 0.1 s is a 504; whatever the
     * status, it must be one the document lists, with its documented body. */
    td_response_t r;
    const char *og = "{\"model\":{\"preset\":\"purcell\"}}";
    const char *h[] = {"Content-Type: application/json", NULL};
    assert_int_equal(td_request(&hurried_, "POST", "/v1/optimal-gait", h, og, &r), 0);
    assert_true(r.status == 504 || r.status == 200);
    record(&hurried_, "optimal-gait-deadline", "POST", "/v1/optimal-gait", NULL, &r, "application/json", og,
           REQ_VALID);
    td_response_free(&r);
    post("optimal-gait-422-rtol", "/v1/optimal-gait",
         "{\"model\":{\"preset\":\"purcell\"},\"tolerance\":{\"rtol\":1e-14}}", 422);
    post("optimal-gait-422-search", "/v1/optimal-gait",
         "{\"model\":{\"preset\":\"purcell\"},\"search\":{\"phi1_0\":[-1,1]}}", 422);
    post("optimal-gait-422", "/v1/optimal-gait",
         "{\"model\":{\"preset\":\"purcell\"},\"bound\":-1}", 422);
}

/* The CSV form of the table endpoints (Accept: text/csv) and the 406 of an
 * Accept that allows none of an operation's media types. */
static void test_representations(void **state)
{
    (void)state;
    const char *csv[] = {"Accept: text/csv", NULL};
    const char *csv_first[] = {"Accept: text/csv, application/json;q=0.5", NULL};
    exchange_on(&daemon_, "sweep-csv", "POST", "/v1/sweep", csv, "application/json",
                "{\"model\":{\"preset\":\"purcell\"},\"family\":\"circle\","
                "\"amplitudes\":{\"from\":0.5,\"to\":1,\"count\":3},\"methods\":[\"exact\",\"bvi\"]}",
                200, REQ_VALID);
    exchange_on(&daemon_, "height-functions-csv", "POST", "/v1/height-functions", csv_first,
                "application/json",
                "{\"model\":{\"preset\":\"purcell\"},\"components\":[\"x\",\"theta\"],"
                "\"grid\":{\"phi1\":{\"count\":3},\"phi2\":{\"count\":2}}}", 200, REQ_VALID);
    exchange_on(&daemon_, "connection-csv", "POST", "/v1/connection", csv, "application/json",
                "{\"model\":{\"preset\":\"purcell\"},\"derivatives\":true,\"metric\":true,"
                "\"shapes\":[[0,0],[0.5,-0.3]]}", 200, REQ_VALID);
    exchange_on(&daemon_, "displacement-406", "POST", "/v1/displacement", csv, "application/json",
                "{\"model\":{\"preset\":\"purcell\"},\"gait\":{\"type\":\"circle\",\"amplitude\":1}}",
                406, 0);
    exchange_on(&daemon_, "optimal-gait-406", "POST", "/v1/optimal-gait", csv, "application/json",
                "{\"model\":{\"preset\":\"purcell\"}}", 406, 0);
    exchange_on(&daemon_, "models-406", "GET", "/v1/models", csv, NULL, NULL, 406, 0);
    const char *none[] = {"Accept: image/png", NULL};
    exchange_on(&daemon_, "sweep-406", "POST", "/v1/sweep", none, "application/json",
                "{\"model\":{\"preset\":\"purcell\"},\"family\":\"circle\","
                "\"amplitudes\":{\"from\":0.5,\"to\":1,\"count\":3}}", 406, 0);
    const char *json_only[] = {"Accept: application/json", NULL};
    exchange_on(&daemon_, "connection-json-accept", "POST", "/v1/connection", json_only,
                "application/json", "{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0,0]]}",
                200, REQ_VALID);
}

static void test_not_found(void **state)
{
    (void)state;
    exchange_on(&daemon_, "not-found", "GET", "/v1/no-such-endpoint", NULL, NULL, NULL, 404, 0);
    exchange_on(&daemon_, "not-found-post", "POST", "/v2/connection", NULL, "application/json",
                "{}", 404, 0);
    exchange_on(&daemon_, "healthz-405", "POST", "/healthz", NULL, "application/json", "{}", 405, 0);
}

/* ---- asynchronous jobs ---- */

/* Send and record like exchange_on; returns the answer's "id" (malloc'd) or NULL. */
static char *exchange_id(const char *name, const char *method, const char *path,
                         const char *const *headers, const char *body, long want, int check)
{
    td_response_t r;
    assert_int_equal(td_request(&daemon_, method, path, headers, body, &r), 0);
    if (r.status != want)
        print_message("%s: %s %s answered %ld, want %ld: %.400s\n", name, method, path, r.status,
                      want, r.body ? r.body : "");
    assert_int_equal(r.status, want);
    const char *ct = NULL;
    const char *others[8];
    size_t n = 0;
    for (size_t i = 0; headers && headers[i]; i++) {
        if (strncmp(headers[i], "Content-Type: ", 14) == 0)
            ct = headers[i] + 14;
        else if (n < 7)
            others[n++] = headers[i];
    }
    others[n] = NULL;
    record(&daemon_, name, method, path, others, &r, ct, body, check);
    json_t *j = td_json(&r);
    char *id = j && json_is_string(json_object_get(j, "id"))
                   ? strdup(json_string_value(json_object_get(j, "id"))) : NULL;
    json_decref(j);
    td_response_free(&r);
    return id;
}

static void wait_job_finished(const char *id)
{
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s", id);
    for (int i = 0; i < 6000; i++) {
        td_response_t r;
        assert_int_equal(td_get(&daemon_, path, &r), 0);
        json_t *j = td_json(&r);
        td_response_free(&r);
        const char *st = json_string_value(json_object_get(j, "status"));
        int done = st && (strcmp(st, "succeeded") == 0 || strcmp(st, "failed") == 0 ||
                          strcmp(st, "cancelled") == 0);
        json_decref(j);
        if (done)
            return;
        usleep(20000);
    }
    fail_msg("job %s did not finish", id);
}

static void test_jobs(void **state)
{
    (void)state;
    const char *json_ct[] = { "Content-Type: application/json", NULL };
    char *id = exchange_id("jobs-post", "POST", "/v1/jobs", json_ct,
        "{\"study\": {\"endpoint\": \"/v1/connection\", \"request\": {\"model\": {\"preset\": \"purcell\"}, "
        "\"shapes\": [[0.2, 0.1]]}, \"vary\": [{\"pointer\": \"/model/drag_ratio\", \"from\": 1, \"to\": 4, "
        "\"count\": 3, \"scale\": \"log\"}, {\"pointer\": \"/shapes/0/1\", \"values\": [0.1, 0.2]}], "
        "\"combine\": \"grid\"}}", 202, REQ_VALID);
    assert_non_null(id);
    wait_job_finished(id);
    char path[192];
    snprintf(path, sizeof path, "/v1/jobs/%s", id);
    free(exchange_id("jobs-get", "GET", path, NULL, NULL, 200, 0));
    free(exchange_id("jobs-list", "GET", "/v1/jobs?limit=5", NULL, NULL, 200, 0));
    snprintf(path, sizeof path, "/v1/jobs/%s/results", id);
    free(exchange_id("jobs-results", "GET", path, NULL, NULL, 200, 0));
    const char *nd[] = { "Accept: application/x-ndjson", NULL };
    free(exchange_id("jobs-results-ndjson", "GET", path, nd, NULL, 200, 0));
    const char *csv[] = { "Accept: text/csv", NULL };
    snprintf(path, sizeof path, "/v1/jobs/%s/results?fields=/A/0/0/0", id);
    free(exchange_id("jobs-results-csv", "GET", path, csv, NULL, 200, 0));
    snprintf(path, sizeof path, "/v1/jobs/%s/results?fields=A", id);
    free(exchange_id("jobs-results-400", "GET", path, csv, NULL, 400, 0));
    free(exchange_id("jobs-list-400", "GET", "/v1/jobs?limit=1000", NULL, NULL, 400, 0));
    snprintf(path, sizeof path, "/v1/jobs/%s", id);
    free(exchange_id("jobs-delete-finished", "DELETE", path, NULL, NULL, 204, 0));
    free(exchange_id("jobs-get-404", "GET", path, NULL, NULL, 404, 0));
    free(exchange_id("jobs-results-404", "GET", "/v1/jobs/0123/results", NULL, NULL, 404, 0));
    free(exchange_id("jobs-delete-404", "DELETE", "/v1/jobs/0123", NULL, NULL, 404, 0));
    free(id);

    /* A running job: DELETE cancels it (200, the job). */
    id = exchange_id("jobs-post-slow", "POST", "/v1/jobs", json_ct,
        "{\"study\": {\"endpoint\": \"/v1/optimal-gait\", \"request\": {\"model\": {\"preset\": \"purcell\"}, "
        "\"search\": {\"samples\": 400}}, \"vary\": [{\"pointer\": \"/model/drag_ratio\", \"values\": "
        "[2.5, 3.5, 4.5, 5.5]}]}}", 202, REQ_VALID);
    assert_non_null(id);
    snprintf(path, sizeof path, "/v1/jobs/%s", id);
    free(exchange_id("jobs-delete-running", "DELETE", path, NULL, NULL, 200, 0));
    free(id);

    /* Refusals. */
    free(exchange_id("jobs-422", "POST", "/v1/jobs", json_ct,
                     "{\"study\": {\"endpoint\": \"/v1/connection\"}}", 422, REQ_INVALID));
    free(exchange_id("jobs-422-item", "POST", "/v1/jobs", json_ct,
        "{\"study\": {\"endpoint\": \"/v1/optimal-gait\", \"request\": {\"model\": {\"preset\": \"purcell\"}}, "
        "\"vary\": [{\"pointer\": \"/model/drag_ratio\", \"values\": [2, -1]}]}}", 422, REQ_UNCHECKED));
    free(exchange_id("jobs-400", "POST", "/v1/jobs", json_ct, "{\"study\":", 400, 0));
    const char *text_ct[] = { "Content-Type: text/plain", NULL };
    free(exchange_id("jobs-415", "POST", "/v1/jobs", text_ct, "{}", 415, 0));
    free(exchange_id("jobs-405", "PUT", "/v1/jobs", json_ct, "{}", 405, 0));
    free(exchange_id("jobs-item-405", "POST", "/v1/jobs/0123", json_ct, "{}", 405, 0));

    /* Prefer: respond-async on a compute endpoint. */
    const char *async[] = { "Content-Type: application/json", "Prefer: respond-async", NULL };
    id = exchange_id("connection-async", "POST", "/v1/connection", async,
                     "{\"model\": {\"preset\": \"purcell\"}, \"shapes\": [[0.3, -0.3]]}", 202, REQ_VALID);
    assert_non_null(id);
    free(id);
}

/* Run the validator on dir against doc (NULL: the document under test);
 * returns its exit status, its output in *out (malloc'd). */
static int run_validator_doc(const char *doc, const char *dir, int partial, char **out)
{
    char script[512], cmd[1400];
    validator_path(script, sizeof script);
    snprintf(cmd, sizeof cmd, "'%s' '%s' %s '%s' '%s' 2>&1", PYTHON, script,
             partial ? "--partial" : "", doc ? doc : openapi_path(), dir);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    size_t cap = 4096, len = 0;
    char *buf = malloc(cap);
    assert_non_null(buf);
    size_t got;
    while ((got = fread(buf + len, 1, cap - len - 1, p)) > 0) {
        len += got;
        if (cap - len < 2) {
            cap *= 2;
            buf = realloc(buf, cap);
            assert_non_null(buf);
        }
    }
    buf[len] = '\0';
    int st = pclose(p);
    *out = buf;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static int run_validator(const char *dir, int partial, char **out)
{
    return run_validator_doc(NULL, dir, partial, out);
}

static void test_validate(void **state)
{
    (void)state;
    char *out = NULL;
    int rc = run_validator(dir_, 0, &out);
    fputs(out, stderr);
    assert_int_equal(rc, 0);
    free(out);
}

/* A copy of recorded exchange `name` with the answer body (or status) changed. */
static void mutate(const char *neg_dir, const char *name, const char *tag,
                   void (*change)(json_t *ex, json_t *body))
{
    DIR *d = opendir(dir_);
    assert_non_null(d);
    struct dirent *e;
    char src[512] = "";
    while ((e = readdir(d))) {
        const char *dash = strchr(e->d_name, '-');
        size_t nl = strlen(name);
        if (dash && strncmp(dash + 1, name, nl) == 0 && strcmp(dash + 1 + nl, ".json") == 0) {
            snprintf(src, sizeof src, "%s/%s", dir_, e->d_name);
            break;
        }
    }
    closedir(d);
    assert_true(src[0] != '\0');
    json_error_t err;
    json_t *ex = json_load_file(src, 0, &err);
    assert_non_null(ex);
    json_t *body = json_loads(json_string_value(json_object_get(ex, "body")), 0, &err);
    assert_non_null(body);
    if (change)
        change(ex, body);
    char *text = json_dumps(body, JSON_COMPACT);
    json_object_set_new(ex, "body", json_string(text));
    json_object_set_new(ex, "name", json_string(tag));
    free(text);
    json_decref(body);
    char dst[512];
    snprintf(dst, sizeof dst, "%s/%s.json", neg_dir, tag);
    assert_int_equal(json_dump_file(ex, dst, JSON_COMPACT), 0);
    json_decref(ex);
}

static void drop_version(json_t *ex, json_t *b) { (void)ex; json_object_del(b, "version"); }
static void drop_A(json_t *ex, json_t *b) { (void)ex; json_object_del(b, "A"); }
static void string_A(json_t *ex, json_t *b)
{
    (void)ex;
    json_t *a = json_array_get(json_array_get(json_array_get(json_object_get(b, "A"), 0), 0), 0);
    assert_non_null(a);
    json_array_set_new(json_array_get(json_array_get(json_object_get(b, "A"), 0), 0), 0,
                       json_string("0.0"));
}
static void extra_member(json_t *ex, json_t *b) { (void)ex; json_object_set_new(b, "undocumented", json_true()); }
static void drop_exact_x(json_t *ex, json_t *b) { (void)ex; json_object_del(json_object_get(b, "exact"), "x"); }
static void drop_problem_status(json_t *ex, json_t *b) { (void)ex; json_object_del(b, "status"); }
static void status_418(json_t *ex, json_t *b) { (void)b; json_object_set_new(ex, "status", json_integer(418)); }
static void drop_solutions(json_t *ex, json_t *b) { (void)ex; json_object_del(b, "solutions"); }
static void null_height(json_t *ex, json_t *b) { (void)ex; json_object_set_new(b, "height", json_null()); }
static void cache_header(json_t *ex, json_t *b)
{
    (void)b;
    json_object_set_new(json_object_get(ex, "headers"), "X-Cache", json_string("HIT"));
}
static void bad_etag(json_t *ex, json_t *b)
{
    (void)b;
    json_object_set_new(json_object_get(ex, "headers"), "ETag", json_string("W/\"abc\""));
}
static void drop_progress(json_t *ex, json_t *b) { (void)ex; json_object_del(b, "progress"); }
static void bad_request(json_t *ex, json_t *b)
{
    (void)b;
    json_object_set_new(ex, "request", json_string("{\"model\":{\"preset\":\"purcell\"},\"shapes\":[[0]]}"));
}

/* Each mutation alone must make the validator fail, naming the exchange (the
 * unmutated copy passes: checked in the loop, so the failure is the mutation's). */
static void test_validator_rejects_mutations(void **state)
{
    (void)state;
    struct {
        const char *from, *tag;
        void (*change)(json_t *, json_t *);
    } cases[] = {
        {"connection-middle", "neg-drop-version", drop_version},
        {"connection-middle", "neg-drop-A", drop_A},
        {"connection-com-mean-derivatives", "neg-string-A", string_A},
        {"models", "neg-extra-member", extra_member},
        {"displacement-circle", "neg-drop-exact-x", drop_exact_x},
        {"displacement-400", "neg-problem-status", drop_problem_status},
        {"sweep-circle", "neg-status-418", status_418},
        {"optimal-gait-purcell", "neg-drop-solutions", drop_solutions},
        {"height-zero-level", "neg-null-height", null_height},
        {"healthz", "neg-undocumented-header", cache_header},
        {"models", "neg-bad-etag", bad_etag},
        {"connection-middle", "neg-bad-request", bad_request},
        {"jobs-get", "neg-drop-progress", drop_progress},
        {"jobs-list", "neg-jobs-extra-member", extra_member},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        char neg[300];
        char *out = NULL;
        snprintf(neg, sizeof neg, "%s/base-%zu", dir_, i);
        assert_int_equal(mkdir(neg, 0700), 0);
        mutate(neg, cases[i].from, cases[i].tag, NULL);
        int rc = run_validator(neg, 1, &out);
        if (rc != 0)
            fprintf(stderr, "unmutated copy for %s fails:\n%s", cases[i].tag, out);
        assert_int_equal(rc, 0);
        free(out);
        snprintf(neg, sizeof neg, "%s/neg-%zu", dir_, i);
        assert_int_equal(mkdir(neg, 0700), 0);
        mutate(neg, cases[i].from, cases[i].tag, cases[i].change);
        rc = run_validator(neg, 1, &out);
        if (rc != 1 || !strstr(out, cases[i].tag))
            fprintf(stderr, "mutation %s was not rejected (rc %d):\n%s", cases[i].tag, rc, out);
        assert_int_equal(rc, 1);
        assert_non_null(strstr(out, cases[i].tag));
        free(out);
    }
}

/* The document with `from` replaced by `to` (once; the text must be there). */
static void broken_copy(const char *from, const char *to, const char *dst)
{
    FILE *f = fopen(openapi_path(), "rb");
    assert_non_null(f);
    assert_int_equal(fseek(f, 0, SEEK_END), 0);
    long n = ftell(f);
    assert_true(n > 0);
    rewind(f);
    char *doc = malloc((size_t)n + 1);
    assert_non_null(doc);
    assert_int_equal(fread(doc, 1, (size_t)n, f), (size_t)n);
    doc[n] = '\0';
    fclose(f);
    char *at = strstr(doc, from);
    if (!at)
        print_message("openapi.yaml no longer contains %s\n", from);
    assert_non_null(at);
    FILE *o = fopen(dst, "wb");
    assert_non_null(o);
    fwrite(doc, 1, (size_t)(at - doc), o);
    fputs(to, o);
    fputs(at + strlen(from), o);
    assert_int_equal(fclose(o), 0);
    free(doc);
}

/* Each copy of the document with one OpenAPI 3.0 mistake must be rejected,
 * with the validator naming it (the exchanges are the recorded ones). */
static void test_validator_rejects_broken_documents(void **state)
{
    (void)state;
    struct {
        const char *from, *to, *expect;
    } cases[] = {
        {"circle: \"#/components/schemas/CircleGait\"", "circle: \"#/components/schemas/EllipseGait\"",
         "does not list 'circle', its mapping key"},
        {"enum: [cw, ccw, null], description: \"bounded", "enum: [cw, ccw], description: \"bounded",
         "does not list null"},
        {"\n        version: connection-2\n", "\n        version: 12\n", "12 is not of type 'string'"},
        {"description: \"ascending, opposite signs\"}", "description: ascending, opposite signs}",
         "'opposite signs' is not an OpenAPI 3.0 schema keyword"},
        {"      headers:\n        ETag: {$ref: \"#/components/headers/ETag\"}\n", "      headers:\n",
         "header ETag is not documented"},
        {"      security: []   # never needs the API key\n", "      security: [{bearerAuth: []}]\n",
         "answered without the key"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        char doc[300];
        char *out = NULL;
        snprintf(doc, sizeof doc, "%s/broken-%zu.yaml", dir_, i);
        broken_copy(cases[i].from, cases[i].to, doc);
        int rc = run_validator_doc(doc, dir_, 1, &out);
        if (rc != 1 || !strstr(out, cases[i].expect))
            fprintf(stderr, "broken document %zu (%s) was not rejected as expected (rc %d):\n%s",
                    i, cases[i].to, rc, out);
        assert_int_equal(rc, 1);
        assert_non_null(strstr(out, cases[i].expect));
        free(out);
        unlink(doc);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_infrastructure),
        cmocka_unit_test(test_connection),
        cmocka_unit_test(test_displacement),
        cmocka_unit_test(test_sweep),
        cmocka_unit_test(test_height_functions),
        cmocka_unit_test(test_optimal_gait),
        cmocka_unit_test(test_representations),
        cmocka_unit_test(test_not_found),
        cmocka_unit_test(test_jobs),
        cmocka_unit_test(test_validate),
        cmocka_unit_test(test_validator_rejects_mutations),
        cmocka_unit_test(test_validator_rejects_broken_documents),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
