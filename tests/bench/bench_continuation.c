/* bench_continuation: wall time and points per second of the continuation
 * of Purcell's bounded reversed family over the bound b in [2.6, 4.0]
 * (core/continuation.h; numbers only, no assertion).  The run follows
 * every branch the rescans find (the forward gait, the corner-start and the
 * diagonal-start reversed gaits) at the default max_step of the API, a
 * twentieth of the range (0.07), and with max_step 0.02. */
#include <stdio.h>
#include <string.h>

#include "budget.h"
#include "continuation.h"

/* goals: the whole family in a minute of one core; at least 5 points/s */
#define GOAL_WALL_S 60.0
#define GOAL_POINTS_PER_S 5.0

static void run(double max_step)
{
    gd_cont_req_t r;
    memset(&r, 0, sizeof r);
    r.model.desc = &gd_model_purcell;
    r.model.links[0] = r.model.links[1] = r.model.links[2] = 1;
    r.model.params[0] = 1; /* drag_coefficient */
    r.model.params[1] = 2; /* drag_ratio */
    gd_pmp_req_default(&r.pmp);
    r.param = GD_CONT_BOUND;
    r.from = 2.6;
    r.to = 4.0;
    r.pmp.bound = 2.6;
    r.max_step = max_step;
    gd_cont_result_t res;
    gd_error_t e;
    gd_error_init(&e);
    double t0 = gd_clock_now();
    gd_status_t st = gd_continuation(&r, NULL, &res, &e);
    double wall = gd_clock_now() - t0;
    if (st != GD_OK) {
        printf("continuation failed: %s\n", e.text);
        return;
    }
    size_t reversed = 0;
    for (size_t i = 0; i < res.npoints; i++)
        reversed += res.points[i].direction == GD_DIR_CCW;
    printf("purcell bound 2.6 -> 4.0, max_step %.2f: %.2f s wall (goal < %.0f s), %zu points "
           "(%zu reversed) in %zu branches, %.1f points/s (goal >= %.0f), %ld quarters, %zu "
           "events\n",
           max_step, wall, GOAL_WALL_S, res.npoints, reversed, res.nbranches,
           (double)res.npoints / wall, GOAL_POINTS_PER_S, res.quarters, res.nevents);
    for (size_t i = 0; i < res.nevents; i++)
        printf("  %s branch %d at b = %.9f: %s\n", gd_cont_event_name(res.events[i].kind),
               res.events[i].branch, res.events[i].parameter, res.events[i].message);
    gd_cont_result_free(&res);
}

int main(void)
{
    run(0.07);
    run(0.02);
    return 0;
}
