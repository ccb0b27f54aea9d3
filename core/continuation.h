/* continuation: the branches of PMP extremals (core/pmp.h, the shooting of
 * the paper's section "Optimal control using PMP" and "Solution with
 * bounded joint angle") followed over a parameter of the problem: the joint
 * bound b, Purcell's drag ratio, the perfect fluid's aspect ratio, or the
 * outer/middle link ratio eta (both outer links together, the middle link
 * kept).
 *
 * Method.
 *  - A branch is a curve of zeros of the shooting residual R(u, p) =
 *    lambda3(t_f) in the plane of the shooting unknown u (phi1(0) of the
 *    diagonal family, the lambda3(0) excess of the corner family, see
 *    gd_pmp_opts_t) and the parameter p, for one family and one goal.
 *  - Pseudo-arclength continuation (H. B. Keller, "Numerical solution of
 *    bifurcation and nonlinear eigenvalue problems", 1977): from a point y =
 *    (u, p) with unit tangent t (orthogonal to the Jacobian J = (R_u, R_p),
 *    oriented by the previous one), the predictor y + h t is corrected by
 *    Newton's method on {R(Y) = 0, t . (Y - y) = h}, warm-started at the
 *    predictor with the Jacobian of the last accepted point (chord steps,
 *    one residual per iteration), so the curve is followed around a fold
 *    where R_u = 0.  J is recomputed by forward differences at every
 *    accepted point (reported: it is the monitored Jacobian).  The step h
 *    (in the (u, p) plane) grows by 1.5 after a corrector of at most 2
 *    iterations, shrinks after a slow one and is halved on a failure, never
 *    above max_step.
 *  - Events, each located by bisection on the arclength of the step in
 *    which it happened, corrected at every trial, until the parameter
 *    bracket is below GD_CONT_EVENT_TOL:
 *      fold: the tangent's parameter component changes sign (the branch
 *        meets the branch it turns into; both end there as functions of p);
 *      end: the corrector fails because the quarter does (it leaves the
 *        admissible region, an arc returns to the diagonal, the bound's
 *        multiplier would turn negative: the bound stops binding, ...); the
 *        quarter's outcome is the cause;
 *      arc_sequence: the sequence of singular and on-bound arcs (and a
 *        corner at the end) changes;
 *      zero_level (with zero_level, when the parameter changes the model):
 *        a saddle of H_x in minimum-perturbation coordinates (the frame of
 *        /v1/height-functions' defaults) changes sign, which is where the
 *        zero-level set of H_x changes topology (two of its branches meet
 *        at a junction there); the saddles are found at every rescan value
 *        (core/zero_level_saddles.c), matched to the previous value's by
 *        distance, and a sign change is bisected in the parameter with the
 *        saddle re-found by Newton's method at every trial.
 *  - New branches: the residual is rescanned (the coarse scan of
 *    gd_pmp_solve: req.samples diagonal starts and, bounded, as many corner
 *    excesses, per goal) at every parameter value from + k max_step; a sign
 *    change that no followed branch explains (each branch is solved exactly
 *    at every grid value it crosses) is refined by Brent's method and
 *    followed both ways.  Grid values are where the branches are recorded
 *    at exact parameter values (points with on_grid set).
 *
 * Everything a point reports is the quarter's: X = 4 |x| of the quarter
 * (the paper's quarter assembly, pmp_solve.c), the direction from its sign;
 * with local_check, the solution is built as gd_pmp_solve builds it and its
 * local optimality check run (then X is the exact re-integration). */
#ifndef GD_CONTINUATION_H
#define GD_CONTINUATION_H

#include <stddef.h>

#include "budget.h"
#include "gd_error.h"
#include "model.h"
#include "pmp.h"

#define GD_CONT_EVENT_TOL 1e-7       /* parameter bracket of a located event */
#define GD_CONT_MAX_POINTS 20000     /* accepted points of a whole continuation */
#define GD_CONT_MAX_BRANCHES 64
#define GD_CONT_MAX_EVENTS 256
#define GD_CONT_MAX_GRID 2001        /* rescan values */
#define GD_CONT_SIG_LEN 96

typedef enum {
    GD_CONT_BOUND = 0,
    GD_CONT_DRAG_RATIO,
    GD_CONT_ASPECT_RATIO,
    GD_CONT_ETA,
    GD_CONT_NPARAMS
} gd_cont_param_t;

const char *gd_cont_param_name(gd_cont_param_t p);

typedef enum { GD_CONT_DIAGONAL = 0, GD_CONT_CORNER = 1 } gd_cont_family_t;

typedef enum {
    GD_CONT_EV_FOLD = 0,
    GD_CONT_EV_END,
    GD_CONT_EV_ARC_SEQUENCE,
    GD_CONT_EV_NEW_BRANCH,   /* found by a rescan (where, not located) */
    GD_CONT_EV_ZERO_LEVEL,   /* a saddle of H_x crosses 0: the zero-level set's topology changes */
    GD_CONT_NEVENTS
} gd_cont_event_kind_t;

const char *gd_cont_event_name(gd_cont_event_kind_t k);

typedef struct {
    int branch;
    gd_cont_family_t family;
    int goal;                  /* +1 / -1 (gd_pmp_opts_t.goal) */
    double parameter;
    double unknown;            /* phi1(0) (diagonal) or the lambda3(0) excess (corner) */
    double phi1_0;             /* = bound on the corner family */
    double lambda3_0;
    double x;                  /* X: 4 |x| of the quarter, or the re-integrated x */
    gd_direction_t direction;
    char arcs[GD_CONT_SIG_LEN];/* e.g. "S", "B1+ S", "B1+ S B2-|corner" */
    double jacobian[2];        /* R_u, R_p */
    double tangent[2];         /* unit (u, p) */
    double step;               /* arclength step that reached it (0 at a start) */
    int iterations;            /* corrector iterations */
    int on_grid;               /* solved at a grid value of the parameter */
    int local_done, local_passed;
    double local_max_dx, local_tolerance;
    double s;                  /* arclength from the branch's seed (signed) */
} gd_cont_point_t;

typedef struct {
    gd_cont_event_kind_t kind;
    int branch;
    double parameter;          /* the located value */
    double bracket[2];         /* the parameter bracket it was located in */
    double unknown;            /* at the last good point (NAN for zero_level) */
    double where[2];           /* zero_level: the saddle (phi1, phi2); NAN otherwise */
    int images;                /* zero_level: saddles crossing at once (mirror images) */
    char cause[48];            /* end: the quarter's outcome; arc_sequence: "" */
    char before[GD_CONT_SIG_LEN], after[GD_CONT_SIG_LEN];
    char message[256];
} gd_cont_event_t;

typedef struct {
    int id;
    gd_cont_family_t family;
    int goal;
    double seed_parameter, seed_unknown;
    double range[2];           /* parameter values covered */
    size_t npoints;
    char end_forward[48], end_backward[48]; /* why each half ended */
} gd_cont_branch_t;

typedef struct {
    gd_model_t model;          /* the request's model (the parameter is overwritten) */
    gd_pmp_req_t pmp;          /* bound, scan range, samples, tolerances */
    gd_cont_param_t param;
    double from, to;
    double max_step;
    int local_check;
    int zero_level;            /* track the saddles of H_x (parameters of the model only) */
    size_t max_points;         /* 0: GD_CONT_MAX_POINTS */
    /* called (on the computing thread) for every accepted point and every
     * event, in order; may be NULL */
    void (*on_point)(void *user, const gd_cont_point_t *pt);
    void (*on_event)(void *user, const gd_cont_event_t *ev);
    void *user;
    /* tests: a residual R(u, p) of a known shape instead of the shooting
     * (the model is not used); returns non-zero where the "quarter" fails
     * (reported as left_region) and may write an arc sequence into sig */
    int (*synthetic)(void *user, int family, double u, double p, double *r,
                     char sig[GD_CONT_SIG_LEN]);
} gd_cont_req_t;

typedef struct {
    gd_cont_point_t *points;
    size_t npoints;
    gd_cont_event_t events[GD_CONT_MAX_EVENTS];
    size_t nevents;
    gd_cont_branch_t branches[GD_CONT_MAX_BRANCHES];
    size_t nbranches;
    int ngrid;                 /* rescans done */
    long quarters;             /* quarter integrations */
    int truncated;             /* max_points reached */
} gd_cont_result_t;

/* The model and bound of a parameter value: model->params / links / the
 * bound (pmp->bound, and its scan range inside it). */
gd_status_t gd_cont_apply(gd_cont_param_t param, double value, gd_model_t *model,
                          gd_pmp_req_t *pmp, gd_error_t *err);

/* The whole continuation; budget (NULL = none) is checked before every
 * quarter, progress is the parameter range's rescans done ("rescan",
 * "follow").  GD_ECANCELLED / GD_ELIMIT end it (the result is freed). */
gd_status_t gd_continuation(const gd_cont_req_t *req, const gd_budget_t *budget,
                            gd_cont_result_t *res, gd_error_t *err);
void gd_cont_result_free(gd_cont_result_t *res);

#endif
