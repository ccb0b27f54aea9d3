/* bench_efficiency: median wall times of the efficiency-optimal gait for
 * Purcell's swimmer (unit links, drag ratio 2), each next to its goal
 * (numbers only, no assertion):
 *  - the direct method cold (harmonic refinement from a circle);
 *  - the PMP shooting, seeded from the direct optimum;
 *  - the full default answer of POST /v1/optimal-gait {"objective":
 *    "efficiency"} (both methods, exact re-integration, best circle and
 *    square, displacement optimum, local check), in process;
 *  - the front of 8 points ("objective": "pareto", "count": 8).
 * Each row gives wall time and this process's CPU time (all single
 * threaded): on a machine shared with other jobs the wall time includes
 * their share of the cores, the CPU time does not. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "api.h"
#include "budget.h"
#include "gait_direct.h"
#include "pmp_efficiency.h"

#define REPS 5

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static const gd_model_t purcell = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                                   .params = {1, 2}};

static double cpu_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* t: wall times, c: CPU times of the REPS runs */
static void report(const char *name, double *t, double *c, double goal_ms)
{
    qsort(t, REPS, sizeof t[0], cmp);
    qsort(c, REPS, sizeof c[0], cmp);
    printf("efficiency %-36s median %8.2f ms wall, %8.2f ms cpu  (min %.2f / %.2f, %d runs)  "
           "goal < %.0f ms\n",
           name, 1e3 * t[REPS / 2], 1e3 * c[REPS / 2], 1e3 * t[0], 1e3 * c[0], REPS, goal_ms);
}

static double endpoint(const char *body_text, double *cpu)
{
    const api_endpoint_t *ep = api_find("POST", "/v1/optimal-gait", NULL);
    json_error_t jerr;
    json_t *body = json_loads(body_text, 0, &jerr);
    json_t *canonical = NULL;
    api_error_t err;
    api_error_init(&err);
    double t0 = gd_clock_now(), c0 = cpu_now();
    void *req = ep->parse(body, &canonical, &err);
    json_t *out = req ? ep->run(req, NULL, &err) : NULL;
    double t = gd_clock_now() - t0;
    *cpu = cpu_now() - c0;
    if (!out)
        printf("error: %s\n", err.detail);
    json_decref(out);
    json_decref(canonical);
    json_decref(body);
    if (req)
        ep->free_req(req);
    return t;
}

int main(void)
{
    double td[REPS], tp[REPS], tf[REPS], tr[REPS], cd[REPS], cp[REPS], cf[REPS], cr[REPS];
    gd_error_t e;
    gd_error_init(&e);
    gd_direct_result_t d;
    for (int i = 0; i < REPS; i++) {
        gd_direct_req_t q;
        gd_direct_req_default(&q);
        double t0 = gd_clock_now(), c0 = cpu_now();
        if (gd_direct_optimise(&purcell, &q, NULL, &d, &e) != GD_OK) {
            printf("error: %s\n", e.text);
            return 0;
        }
        td[i] = gd_clock_now() - t0;
        cd[i] = cpu_now() - c0;
        double phi[2], tan[2];
        gd_direct_shape(&d.rep, d.coeffs, 0, phi, tan);
        gd_pmpe_unknowns_t seed;
        gd_pmpe_result_t p;
        t0 = gd_clock_now();
        c0 = cpu_now();
        if (gd_pmpe_seed(&purcell, phi[0], tan, d.eval.y_quarter, d.efficiency, d.sign, &seed,
                         &e) != GD_OK ||
            gd_pmpe_solve(&purcell, &seed, d.sign, NULL, &p, &e) != GD_OK) {
            printf("error: %s\n", e.text);
            return 0;
        }
        tp[i] = gd_clock_now() - t0;
        cp[i] = cpu_now() - c0;
    }
    report("direct (Purcell, cold)", td, cd, 100);
    report("pmp shooting (Purcell, seeded)", tp, cp, 100);
    for (int i = 0; i < REPS; i++)
        tf[i] = endpoint("{\"model\": {\"preset\": \"purcell\"}, \"objective\": \"efficiency\"}",
                         &cf[i]);
    report("full default answer (Purcell)", tf, cf, 300);
    for (int i = 0; i < REPS; i++)
        tr[i] = endpoint("{\"model\": {\"preset\": \"purcell\"}, \"objective\": \"pareto\", "
                         "\"count\": 8}",
                         &cr[i]);
    report("front of 8 (Purcell)", tr, cr, 1000);
    return 0;
}
