/* fuzz_api: libFuzzer harness over the request path of every endpoint, the
 * way the server drives it (server/http.c and server/pool.c): the body is
 * parsed as JSON (duplicates rejected), the endpoint's parse() validates it
 * and returns the canonical request, the cache key is built from that
 * (server/cache_key.c), run_text() or run() computes the answer under a
 * 50 ms budget, and the answer is encoded as the server sends it.
 *
 * Input: the first byte picks the endpoint, api_endpoints[byte % n] (so a
 * newly registered endpoint is fuzzed without a change here); the rest is
 * the request body (ignored for GET).  Built with
 * -fsanitize=fuzzer,address,undefined; every finding is a crash, a leak, UB,
 * or one of the invariants below (abort):
 *   - an answer or a problem, never neither;
 *   - a problem has a type, and the 4xx/5xx status of that type; a 422
 *     names a field that is "" or a JSON pointer ("/...");
 *   - an answer is valid JSON (parsed back), has no NaN/Infinity (jansson
 *     refuses to encode them, the parse back refuses them in text) and a
 *     request that parsed has a 64-hex-digit cache key.
 * The blob store is off (ctx.store NULL), so every input runs the same way
 * whatever ran before it: replaying the corpus is deterministic apart from
 * which inputs reach the 50 ms budget.
 *
 * `make fuzz` explores (FUZZ_SECONDS), `make test` replays tests/fuzz/corpus
 * once.  FUZZ_LIST_ENDPOINTS=1 prints the endpoint of each first byte (used
 * by tests/fuzz/extract_seeds.py) and exits. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "api.h"
#include "budget.h"
#include "cache_key.h"
#include "problem.h"

#define BUDGET_SECONDS 0.05

static size_t n_endpoints;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    while (api_endpoints[n_endpoints])
        n_endpoints++;
    if (getenv("FUZZ_LIST_ENDPOINTS")) {
        for (size_t i = 0; i < n_endpoints; i++)
            printf("%zu %s %s\n", i, api_endpoints[i]->method, api_endpoints[i]->path);
        exit(0);
    }
    return 0;
}

static void check_problem(const api_error_t *err)
{
    if (err->type == API_PROBLEM_NONE || err->type >= API_PROBLEM_COUNT || err->status < 400 ||
        err->status > 599 || err->status != api_problem_status(err->type)) {
        fprintf(stderr, "bad problem: type %d (%s) with status %d\n", (int)err->type,
                api_problem_slug(err->type), err->status);
        abort();
    }
    if (err->status == 422 && err->field[0] && err->field[0] != '/') {
        fprintf(stderr, "422 field is not a JSON pointer: '%s'\n", err->field);
        abort();
    }
}

static void check_answer(const char *text, size_t len)
{
    json_error_t jerr;
    json_t *back = json_loadb(text, len, 0, &jerr);
    if (!back || !json_is_object(back)) {
        fprintf(stderr, "answer is not a JSON object (%s): %.300s\n", jerr.text, text);
        abort();
    }
    json_decref(back);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || n_endpoints == 0)
        return 0;
    const api_endpoint_t *ep = api_endpoints[data[0] % n_endpoints];
    int is_get = strcmp(ep->method, "GET") == 0;
    json_t *body = NULL;
    if (!is_get) {
        json_error_t jerr;
        body = json_loadb((const char *)data + 1, size - 1, JSON_REJECT_DUPLICATES, &jerr);
        if (!body)
            return 0; /* the server's 400 malformed_json */
    }
    json_t *canonical = NULL;
    api_error_t err;
    api_error_init(&err);
    void *req = ep->parse(body, &canonical, &err);
    json_decref(body);
    if (!req) {
        json_decref(canonical);
        check_problem(&err);
        return 0;
    }
    char key[65];
    srv_cache_key(ep, canonical, key);
    json_decref(canonical);
    if (strlen(key) != 64) {
        fprintf(stderr, "no cache key for a valid %s request\n", ep->path);
        abort();
    }

    gd_budget_t budget = gd_budget_deadline(gd_clock_now() + BUDGET_SECONDS);
    api_ctx_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.budget = &budget;
    char *text = NULL;
    size_t len = 0;
    if (ep->run_text) {
        text = ep->run_text(req, &ctx, &len, &err);
    } else {
        json_t *answer = ep->run(req, &ctx, &err);
        if (answer) {
            text = json_dumps(answer, JSON_COMPACT | JSON_REAL_PRECISION(17));
            json_decref(answer);
            if (!text) {
                fprintf(stderr, "%s: answer could not be encoded (NaN or Infinity?)\n", ep->path);
                abort();
            }
            len = strlen(text);
        }
    }
    if (ep->free_req)
        ep->free_req(req);
    if (text) {
        check_answer(text, len);
        free(text);
    } else {
        check_problem(&err);
    }
    return 0;
}
