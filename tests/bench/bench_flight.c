/* bench_flight: numbers only (make bench), no assertions.  Identical
 * requests computed once: 8 clients send the same uncached request at the
 * same moment to the real daemon (--cache off, --workers 2), the way a class
 * running one exercise does.  Printed next to their goals:
 *  - computations the 8 caused (gaitd_computations_total before and after;
 *    goal 1), and the requests counted as coalesced (goal 7);
 *  - the wall time until all 8 have their answer against one request alone
 *    (median of the rounds; goal: about the same, ratio ~1, since the
 *    other 7 only wait for the first's computation; what is left is
 *    sending 8 answers), and against 8 different requests of the same
 *    cost at once (8 computations on the 2 workers), for scale.
 * The request is Purcell's swimmer's efficiency-optimal gait (some 100 to
 * 300 ms on a loaded 2-core machine, a 47 kB answer: long enough that the
 * 8 clients arrive while it is computed, small enough that sending 8
 * answers costs little; cache off: each round computes).  The 8 different
 * requests change the drag ratio in its third decimal.
 * Env: BENCH_FLIGHT_ROUNDS (5). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "daemon.h"

#define CLIENTS 8

static const char *const request =
    "{\"model\":{\"preset\":\"purcell\"},\"objective\":\"efficiency\"}";
static const char *const path = "/v1/optimal-gait";

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

typedef struct {
    const td_daemon_t *d;
    int distinct;             /* each client its own request */
    int round;
    long status[CLIENTS];
} round_t;

static void client(int i, void *arg)
{
    round_t *r = arg;
    td_response_t resp;
    char body[256];
    if (r->distinct)
        /* About the same cost, a different drag ratio: its own key. */
        snprintf(body, sizeof body,
                 "{\"model\":{\"preset\":\"purcell\",\"drag_ratio\":2.0%d},"
                 "\"objective\":\"efficiency\"}", i + 1);
    td_post_json(r->d, path, r->distinct ? body : request, &resp);
    r->status[i] = resp.status;
    td_response_free(&resp);
}

int main(void)
{
    const char *e = getenv("BENCH_FLIGHT_ROUNDS");
    int rounds = e && atoi(e) > 0 ? atoi(e) : 5;
    if (rounds > 50)
        rounds = 50;
    td_daemon_t d;
    if (td_daemon_start(&d, "--cache off --workers 2 --log-requests 0") != 0) {
        fprintf(stderr, "bench_flight: cannot start the daemon\n");
        return 1;
    }
    double single[50], together[50], distinct[50];
    double computations_max = 0, coalesced_min = 1e9;
    int failed = 0;
    for (int k = 0; k < rounds; k++) {
        double t0 = now();
        td_response_t resp;
        td_post_json(&d, path, request, &resp);
        single[k] = now() - t0;
        if (resp.status != 200)
            failed++;
        td_response_free(&resp);

        double c0 = td_metric(&d, "gaitd_computations_total");
        double q0 = td_metric(&d, "gaitd_requests_coalesced_total");
        round_t r = { &d, 0, k, { 0 } };
        t0 = now();
        td_parallel(CLIENTS, client, &r);
        together[k] = now() - t0;
        double dc = td_metric(&d, "gaitd_computations_total") - c0;
        double dq = td_metric(&d, "gaitd_requests_coalesced_total") - q0;
        if (dc > computations_max)
            computations_max = dc;
        if (dq < coalesced_min)
            coalesced_min = dq;
        for (int i = 0; i < CLIENTS; i++)
            if (r.status[i] != 200)
                failed++;

        round_t rd = { &d, 1, k, { 0 } };
        t0 = now();
        td_parallel(CLIENTS, client, &rd);
        distinct[k] = now() - t0;
        for (int i = 0; i < CLIENTS; i++)
            if (rd.status[i] != 200)
                failed++;
    }
    td_daemon_stop(&d);
    qsort(single, (size_t)rounds, sizeof single[0], cmp_double);
    qsort(together, (size_t)rounds, sizeof together[0], cmp_double);
    qsort(distinct, (size_t)rounds, sizeof distinct[0], cmp_double);
    double s = single[rounds / 2], t = together[rounds / 2], u = distinct[rounds / 2];
    printf("8 identical uncached requests at once: computations %.0f (goal 1), coalesced %.0f "
           "(goal 7)  [worst of %d rounds]\n", computations_max, coalesced_min, rounds);
    printf("8 identical uncached requests at once: all answered in %.1f ms vs %.1f ms for one "
           "alone, ratio %.2f (goal ~1)  [medians of %d rounds; %s]\n", t * 1e3, s * 1e3, t / s,
           rounds, request);
    printf("8 different uncached requests of the same cost at once (8 computations): %.1f ms, "
           "ratio %.2f to one alone  [for scale]\n", u * 1e3, u / s);
    if (failed)
        printf("bench_flight: %d answers were not 200\n", failed);
    return 0;
}
