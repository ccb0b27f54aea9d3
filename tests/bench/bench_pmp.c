/* bench_pmp: median wall time of the PMP solves (numbers only, no assertion).
 *
 *  - unbounded Purcell, default request (search [0.1, 3.5], 24 samples):
 *    shooting only (scan, refinement and the exact re-integration of the
 *    reported gait), shooting + local check, shooting + best circle/square,
 *    and the full answer;
 *  - unbounded Purcell on a bracket around the forward root ([1, 2], 3
 *    samples): the cost of the shooting itself;
 *  - bounded (b = 3.2) Purcell, both directions, shooting only and full;
 *  - bounded (b = 3.2) perfect fluid eta = 1/3 (reversed gait through the
 *    corner family), full answer. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pmp.h"
#include "budget.h"

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static gd_model_t purcell(void)
{
    gd_model_t m;
    memset(&m, 0, sizeof m);
    m.desc = &gd_model_purcell;
    m.links[0] = m.links[1] = m.links[2] = 1;
    m.params[0] = 1; /* drag_coefficient */
    m.params[1] = 2; /* drag_ratio */
    return m;
}

static void run(const char *name, const gd_model_t *m, const gd_pmp_req_t *req, int reps)
{
    double t[64];
    long quarters = 0;
    size_t nsol = 0;
    for (int i = 0; i < reps; i++) {
        gd_pmp_result_t res;
        gd_error_t e;
        gd_error_init(&e);
        double t0 = gd_clock_now();
        if (gd_pmp_solve(m, req, NULL, &res, &e) != GD_OK) {
            printf("%s: error %s\n", name, e.text);
            return;
        }
        t[i] = gd_clock_now() - t0;
        quarters = res.quarters;
        nsol = res.nsolutions;
        gd_pmp_result_free(&res);
    }
    qsort(t, (size_t)reps, sizeof t[0], cmp);
    printf("pmp %-44s median %8.2f ms  (min %.2f, %d runs, %ld quarters, %zu solutions)\n", name,
           1e3 * t[reps / 2], 1e3 * t[0], reps, quarters, nsol);
}

int main(void)
{
    gd_model_t m = purcell();
    gd_pmp_req_t r;
    gd_pmp_req_default(&r);
    r.local_check = r.best_gaits = 0;
    run("unbounded default, shooting only", &m, &r, 9);
    r.local_check = 1;
    run("unbounded default, shooting + local check", &m, &r, 9);
    r.local_check = 0;
    r.best_gaits = 1;
    run("unbounded default, shooting + best gaits", &m, &r, 9);
    r.local_check = r.best_gaits = 1;
    run("unbounded default, full answer", &m, &r, 9);
    gd_pmp_req_default(&r);
    r.phi1_0[0] = 1;
    r.phi1_0[1] = 2;
    r.samples = 3;
    r.local_check = r.best_gaits = 0;
    run("unbounded [1, 2] x 3, shooting only", &m, &r, 15);
    gd_pmp_req_default(&r);
    r.bound = 3.2;
    r.phi1_0[1] = 3.19;
    r.local_check = r.best_gaits = 0;
    run("bounded b=3.2 default, shooting only", &m, &r, 7);
    r.local_check = r.best_gaits = 1;
    run("bounded b=3.2 default, full answer", &m, &r, 7);
    gd_model_t pf = {.desc = &gd_model_perfect_fluid, .links = {1.0 / 3, 1, 1.0 / 3},
                     .params = {0.2, 1, 1}}; /* aspect_ratio, fluid_density, body_density */
    run("perfect fluid eta=1/3 b=3.2, full answer", &pf, &r, 5);
    return 0;
}
