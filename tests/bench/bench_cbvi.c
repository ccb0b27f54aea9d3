/* bench_cbvi: cost of the cBVI area integral of a centred circle (Purcell's
 * swimmer, middle frame, default tolerances) at amplitudes 20 and 60, the
 * goal being at most 50 ms whatever the amplitude.
 *
 * Rows: POST /v1/displacement {"methods": ["cbvi"]} over HTTP with the
 * cache off, median of 7 (wall, client side); the same computation in core,
 * median of 7 wall and thread CPU time (which waiting for a shared core does
 * not inflate); and, as the figure before the Fourier method, one run of the
 * direct Green quadrature at amplitude 20 (gd_displacement_area_integral_green;
 * at 60 it takes 15 to 20 s and is not run).
 * Minimum-perturbation frame (Purcell, default field: region +-2.5, 41
 * nodes, solved once): the cell method's thread CPU time in core, median of
 * 7, for circles of amplitude 1 and 2 and the square of half-width 2, next
 * to the direct Green quadrature's (one run, the figure before), and the
 * same requests over HTTP (median of 7 after one request that solves the
 * field).  Prints numbers only. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "budget.h"
#include "daemon.h"
#include "displacement.h"
#include "minpert.h"

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static double thread_cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

enum { RUNS = 7 };

int main(void)
{
    const gd_model_t m = {.desc = &gd_model_purcell, .links = {1, 1, 1}, .params = {1, 2}};
    const double amps[2] = {20, 60};
    gd_error_t e;
    gd_error_init(&e);
    for (int k = 0; k < 2; k++) {
        gd_gait_t g;
        double c[2] = {0, 0}, tw[3], x[3], wall[RUNS], cpu[RUNS];
        if (gd_gait_circle(&g, amps[k], c, M_PI / 4, GD_DIR_CCW, &e) != GD_OK)
            return 1;
        for (int i = 0; i < RUNS; i++) {
            double t0 = gd_clock_now(), c0 = thread_cpu();
            if (gd_displacement_cbvi(&m, NULL, &g, NULL, NULL, tw, x, &e) != GD_OK) {
                fprintf(stderr, "cbvi: %s\n", e.text);
                return 1;
            }
            wall[i] = gd_clock_now() - t0;
            cpu[i] = thread_cpu() - c0;
        }
        printf("cbvi_circle_a%g_core_median_ms %.2f goal_ms 50\n", amps[k], 1e3 * median(wall, RUNS));
        printf("cbvi_circle_a%g_core_cpu_median_ms %.2f goal_ms 50\n", amps[k], 1e3 * median(cpu, RUNS));
        printf("cbvi_circle_a%g_twist_x %.12g\n", amps[k], tw[0]);
        if (k == 0) {
            double I[3], t0 = gd_clock_now();
            if (gd_displacement_area_integral_green(&m, NULL, &g, 1.0, NULL, NULL, I, &e) != GD_OK)
                return 1;
            printf("cbvi_circle_a20_direct_quadrature_ms %.1f (before; one run)\n",
                   1e3 * (gd_clock_now() - t0));
        }
        gd_gait_free(&g);
    }
    /* minimum-perturbation frame */
    double reg[2][2] = {{-2.5, 2.5}, {-2.5, 2.5}};
    gd_minpert_field_t *field = NULL;
    if (gd_minpert_solve(&m, (const double (*)[2])reg, 41, NULL, &field, &e) != GD_OK)
        return 1;
    gd_frame_t mp = gd_minpert_frame(field);
    const struct { const char *name, *type; double size; } mp_loops[3] = {
        {"circle_a1", "circle", 1}, {"circle_a2", "circle", 2}, {"square_hw2", "square", 2}};
    for (int k = 0; k < 3; k++) {
        gd_gait_t g;
        double c[2] = {0, 0}, tw[3], x[3], cpu[RUNS], I[3];
        gd_status_t st = k < 2 ? gd_gait_circle(&g, mp_loops[k].size, c, M_PI / 4, GD_DIR_CCW, &e)
                               : gd_gait_square(&g, mp_loops[k].size, c, GD_DIR_CCW, &e);
        if (st != GD_OK)
            return 1;
        for (int i = 0; i < RUNS; i++) {
            double c0 = thread_cpu();
            if (gd_displacement_cbvi(&m, &mp, &g, NULL, NULL, tw, x, &e) != GD_OK) {
                fprintf(stderr, "cbvi: %s\n", e.text);
                return 1;
            }
            cpu[i] = thread_cpu() - c0;
        }
        double c0 = thread_cpu();
        if (gd_displacement_area_integral_green(&m, &mp, &g, 1.0, NULL, NULL, I, &e) != GD_OK)
            return 1;
        double direct = thread_cpu() - c0;
        printf("cbvi_minpert_%s_core_cpu_median_ms %.2f goal_ms 50\n", mp_loops[k].name,
               1e3 * median(cpu, RUNS));
        printf("cbvi_minpert_%s_direct_quadrature_cpu_ms %.1f (before; one run)\n",
               mp_loops[k].name, 1e3 * direct);
        gd_gait_free(&g);
    }
    gd_minpert_free(field);
    td_daemon_t d;
    if (td_daemon_start(&d, "--workers 2 --cache off --log-requests 0") != 0)
        return 1;
    for (int k = 0; k < 3; k++) {
        char body[320];
        snprintf(body, sizeof body,
                 "{\"model\": {\"preset\": \"purcell\"}, \"methods\": [\"cbvi\"], "
                 "\"frame\": \"minimum_perturbation\", \"gait\": {\"type\": \"%s\", \"%s\": %g}}",
                 mp_loops[k].type, k < 2 ? "amplitude" : "half_width", mp_loops[k].size);
        double t[RUNS];
        for (int i = -1; i < RUNS; i++) {
            td_response_t r;
            double t0 = gd_clock_now();
            int rc = td_post_json(&d, "/v1/displacement", body, &r);
            if (i >= 0)
                t[i] = gd_clock_now() - t0;
            long status = r.status;
            td_response_free(&r);
            if (rc != 0 || status != 200) {
                fprintf(stderr, "POST /v1/displacement (minimum_perturbation): %ld\n", status);
                td_daemon_stop(&d);
                return 1;
            }
        }
        printf("cbvi_minpert_%s_http_median_ms %.2f goal_ms 50\n", mp_loops[k].name,
               1e3 * median(t, RUNS));
    }
    for (int k = 0; k < 2; k++) {
        char body[256];
        snprintf(body, sizeof body,
                 "{\"model\": {\"preset\": \"purcell\"}, \"methods\": [\"cbvi\"], \"gait\": "
                 "{\"type\": \"circle\", \"amplitude\": %g, \"phase\": 0.7853981633974483}}",
                 amps[k]);
        double t[RUNS];
        for (int i = 0; i < RUNS; i++) {
            td_response_t r;
            double t0 = gd_clock_now();
            int rc = td_post_json(&d, "/v1/displacement", body, &r);
            t[i] = gd_clock_now() - t0;
            long status = r.status;
            td_response_free(&r);
            if (rc != 0 || status != 200) {
                fprintf(stderr, "POST /v1/displacement: %ld\n", status);
                td_daemon_stop(&d);
                return 1;
            }
        }
        printf("cbvi_circle_a%g_http_median_ms %.2f goal_ms 50\n", amps[k], 1e3 * median(t, RUNS));
    }
    return td_daemon_stop(&d) == 0 ? 0 : 1;
}
