/* bench_displacement: wall time of the displacement methods (numbers only).
 *
 * exact circle (Purcell, amplitude 1, centred, phase pi/4, default
 * tolerances): median of 200 runs and CVODE steps, by the quarter assembly
 * (gd_displacement_exact) and by the full-cycle integration
 * (gd_displacement_exact_full, what exact did before); cBVI of the same
 * gait: median of 20; a 200-amplitude circle sweep (0.05 ... 5, exact only,
 * with extrema and zero-crossing refinement) and the same for squares:
 * median of 5; the sweep's 200 grid integrations alone, quarter and full,
 * side by side in the same run: median of 5.  Goals: exact under 1 ms,
 * sweep under 100 ms on one core.  The sweeps and grids also print the
 * process CPU time (_cpu_), which time spent waiting for a shared core
 * does not inflate. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "displacement.h"
#include "budget.h"
#include "sweep.h"

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Five runs of one 200-amplitude sweep with refinement: median wall and CPU
 * time, and what it found. */
static int bench_sweep(const gd_model_t *m, const gd_sweep_req_t *r, const char *family)
{
    gd_error_t e;
    gd_error_init(&e);
    double t[5], cpu[5];
    size_t nex = 0, nz = 0;
    for (int i = 0; i < 5; i++) {
        gd_sweep_result_t res;
        double t0 = gd_clock_now(), c0 = cpu_now();
        if (gd_sweep_run(m, NULL, r, NULL, &res, &e) != GD_OK)
            return 1;
        t[i] = gd_clock_now() - t0;
        cpu[i] = cpu_now() - c0;
        nex = res.nextrema;
        nz = res.nzeros;
        gd_sweep_result_free(&res);
    }
    printf("sweep_%s_200_median_ms %.3f\n", family, 1e3 * median(t, 5));
    printf("sweep_%s_200_cpu_median_ms %.3f\n", family, 1e3 * median(cpu, 5));
    printf("sweep_%s_200_extrema %zu\n", family, nex);
    printf("sweep_%s_200_zero_crossings %zu\n", family, nz);
    return 0;
}

int main(void)
{
    const gd_model_t m = {.desc = &gd_model_purcell, .links = {1, 1, 1},
                          .params = {1, 2}};
    gd_error_t e;
    gd_error_init(&e);
    gd_gait_t g;
    double c[2] = {0, 0}, x[3], tw[3], t[200];
    if (gd_gait_circle(&g, 1.0, c, M_PI / 4, GD_DIR_CCW, &e) != GD_OK)
        return 1;
    gd_disp_stats_t st = {0, 0, 0};
    for (int i = 0; i < 200; i++) {
        double t0 = gd_clock_now();
        if (gd_displacement_exact(&m, NULL, &g, NULL, NULL, x, &st, NULL, 0, &e) != GD_OK)
            return 1;
        t[i] = gd_clock_now() - t0;
    }
    printf("exact_circle_a1_median_ms %.4f\n", 1e3 * median(t, 200));
    printf("exact_circle_a1_cvode_steps %ld\n", st.steps);
    printf("exact_circle_a1_rhs_evals %ld\n", st.rhs_evals);
    printf("exact_circle_a1_x %.12f\n", x[0]);
    for (int i = 0; i < 200; i++) {
        double t0 = gd_clock_now();
        if (gd_displacement_exact_full(&m, NULL, &g, NULL, NULL, x, &st, &e) != GD_OK)
            return 1;
        t[i] = gd_clock_now() - t0;
    }
    printf("exact_full_circle_a1_median_ms %.4f\n", 1e3 * median(t, 200));
    printf("exact_full_circle_a1_cvode_steps %ld\n", st.steps);
    printf("exact_full_circle_a1_x %.12f\n", x[0]);
    for (int i = 0; i < 20; i++) {
        double t0 = gd_clock_now();
        if (gd_displacement_cbvi(&m, NULL, &g, NULL, NULL, tw, x, &e) != GD_OK)
            return 1;
        t[i] = gd_clock_now() - t0;
    }
    printf("cbvi_circle_a1_median_ms %.4f\n", 1e3 * median(t, 20));
    printf("cbvi_circle_a1_x %.12f\n", x[0]);
    for (int i = 0; i < 20; i++) {
        double t0 = gd_clock_now();
        if (gd_displacement_bvi(&m, NULL, &g, NULL, NULL, x, &e) != GD_OK)
            return 1;
        t[i] = gd_clock_now() - t0;
    }
    printf("bvi_circle_a1_median_ms %.4f\n", 1e3 * median(t, 20));
    gd_gait_free(&g);
    gd_sweep_req_t r = {.family = GD_FAMILY_CIRCLE, .direction = GD_DIR_CCW, .center = {0, 0},
                        .phase = M_PI / 4, .from = 0.05, .to = 5.0, .count = 200,
                        .methods = GD_METHOD_EXACT};
    gd_disp_tol_default(&r.tol);
    if (bench_sweep(&m, &r, "circle") != 0)
        return 1;
    r.family = GD_FAMILY_SQUARE;
    if (bench_sweep(&m, &r, "square") != 0)
        return 1;
    /* the grid alone, alternating quarter and full runs so both see the
     * same machine load */
    double tq[5], tf[5], cq[5], cf[5];
    long steps_q = 0, steps_f = 0;
    for (int i = 0; i < 5; i++)
        for (int full = 0; full < 2; full++) {
            long steps = 0;
            double t0 = gd_clock_now(), c0 = cpu_now();
            for (int k = 0; k < 200; k++) {
                double a = 0.05 + (5.0 - 0.05) * k / 199.0;
                if (gd_gait_circle(&g, a, c, M_PI / 4, GD_DIR_CCW, &e) != GD_OK)
                    return 1;
                gd_status_t s2 = full ? gd_displacement_exact_full(&m, NULL, &g, NULL, NULL, x, &st, &e)
                                      : gd_displacement_exact(&m, NULL, &g, NULL, NULL, x, &st, NULL, 0, &e);
                gd_gait_free(&g);
                if (s2 != GD_OK)
                    return 1;
                steps += st.steps;
            }
            (full ? tf : tq)[i] = gd_clock_now() - t0;
            (full ? cf : cq)[i] = cpu_now() - c0;
            *(full ? &steps_f : &steps_q) = steps;
        }
    printf("grid_circle_200_quarter_median_ms %.3f\n", 1e3 * median(tq, 5));
    printf("grid_circle_200_quarter_cpu_median_ms %.3f\n", 1e3 * median(cq, 5));
    printf("grid_circle_200_quarter_cvode_steps %ld\n", steps_q);
    printf("grid_circle_200_full_median_ms %.3f\n", 1e3 * median(tf, 5));
    printf("grid_circle_200_full_cpu_median_ms %.3f\n", 1e3 * median(cf, 5));
    printf("grid_circle_200_full_cvode_steps %ld\n", steps_f);
    return 0;
}
