/* model: what a swimmer physics is, as one descriptor.
 *
 * Both swimmers in the paper (section "Mathematical models of three-link
 * kinematic swimmers") reduce to A = -M_bb^-1 M_bs with M = sum J_i^T K_i J_i,
 * where only K_i, a constant diagonal tensor in link i's own frame acting on
 * (longitudinal, lateral, angular) velocity of its centre, depends on the
 * physics.  A model is therefore a descriptor (gd_model_desc_t): its name,
 * its parameters (name, unit, default, valid range, meaning: the table from
 * which the API validates a request, lists GET /v1/models and writes the
 * canonical request), the function filling K for the three links [rear,
 * middle, front], an optional cross-parameter check, whether the front-back
 * mirror symmetry holds, the default shape region, and its presets.
 *
 * A new physics is one file core/model_<name>.c defining
 *   const gd_model_desc_t gd_model_<name> = {...};
 * plus one line GD_MODEL(<name>) in core/model_table.h; or, for a physics
 * that lives outside core (a test, a plug-in), a descriptor passed to
 * gd_model_register at run time. */
#ifndef GD_MODEL_H
#define GD_MODEL_H

#include <stddef.h>

#include "gd_error.h"

/* The link lengths are the chain's, common to every model: ranges (closed
 * intervals) in the caller's unit; the ratio bound keeps M_bb well
 * conditioned. */
#define GD_LINK_MIN 1e-6
#define GD_LINK_MAX 1e6
#define GD_LINK_RATIO_MAX 1e3         /* longest / shortest link */
#define GD_LINK_DEFAULT 1.0           /* each link, when a request gives none */

#define GD_MODEL_MAX_PARAMS 8         /* physical parameters per model */
#define GD_MODEL_NAME_MAX 64

typedef struct gd_model_desc gd_model_desc_t;

/* What phidot^T G phidot of the shape-space metric G = M_ss - M_bs^T M_bb^-1
 * M_bs (core/metric.h) is for a physics: the power it dissipates (its least
 * cost per cycle is an energy, L^2 / T) or twice its kinetic energy (the
 * least cost is an action, L^2 / (2 T)); see core/costs.h. */
typedef enum {
    GD_METRIC_DISSIPATION_POWER = 0,
    GD_METRIC_TWICE_KINETIC_ENERGY = 1
} gd_metric_meaning_t;

/* A model instance: the physics and its parameter values.  Plain data,
 * copied by value; `desc` points at a descriptor that outlives it (the
 * built-in ones are static, registered ones must stay alive). */
typedef struct {
    const gd_model_desc_t *desc;
    double links[3];                    /* rear, middle, front lengths, > 0 */
    double params[GD_MODEL_MAX_PARAMS]; /* in desc->params order; the rest 0 */
} gd_model_t;

typedef struct {
    const char *name;          /* JSON member name in a request's "model" */
    const char *unit;          /* for GET /v1/models */
    double default_value;
    double min, max;           /* valid closed interval */
    const char *description;
    /* When a request does not give this parameter: 0 means it keeps its
     * default (default_value, or the preset's value); i + 1 means it takes
     * parameter i's value as read (the perfect fluid's body density follows
     * its fluid density: a neutrally buoyant swimmer). */
    int default_same_as;
} gd_model_param_t;

typedef struct {
    const char *name;          /* e.g. "perfect_fluid_eta_1_3" */
    double links[3];
    double params[GD_MODEL_MAX_PARAMS];
} gd_model_preset_t;

struct gd_model_desc {
    const char *name;          /* the request's "type" ("purcell") */
    const char *description;   /* for GET /v1/models */
    size_t nparams;
    const gd_model_param_t *params;
    /* Fill k[link][0..2] (diagonal of K_i) from validated parameters. */
    void (*tensors)(const gd_model_t *model, double k[3][3]);
    /* Checks beyond each parameter's range (NULL: none); the error names
     * the field as "/<param>". */
    gd_status_t (*check)(const gd_model_t *model, gd_error_t *err);
    /* Whether mirroring front and back (phi1 <-> phi2) maps the swimmer to
     * itself, i.e. K_rear = K_front as functions of the link length and
     * links[0] == links[2] (core/displacement.c's quarter-cycle assembly). */
    int (*mirror_symmetric)(const gd_model_t *model);
    /* Default shape region [-w, w]^2 (rad) for grids and frame regions. */
    double default_half_width;
    size_t npresets;
    const gd_model_preset_t *presets;
    /* Shape block of M for a cost metric: M_ss = sum B_i^T K_i B_i comes
     * from the link tensors (gd_model_shape_block); a physics whose cost
     * has more than the links' kinetic energy or dissipation (e.g. joint
     * friction) adds its terms to mss here.  NULL: nothing to add. */
    void (*shape_block)(const gd_model_t *model, const double phi[2], double mss[2][2]);
    /* What the metric built from these tensors measures (above). */
    gd_metric_meaning_t metric_meaning;
};

/* The built-in descriptors, from core/model_table.h. */
#define GD_MODEL(id) extern const gd_model_desc_t gd_model_##id;
#include "model_table.h"
#undef GD_MODEL

/* Check the parameters (finite lengths and values in range, the link ratio,
 * desc->check); the error names the offending field ("/links/1",
 * "/aspect_ratio", ...). */
gd_status_t gd_model_validate(const gd_model_t *model, gd_error_t *err);

/* The model with every default: links GD_LINK_DEFAULT, each parameter its
 * default_value (default_same_as applied). */
gd_model_t gd_model_defaults(const gd_model_desc_t *desc);
/* The model of a preset. */
gd_model_t gd_model_of_preset(const gd_model_desc_t *desc, const gd_model_preset_t *preset);

/* Index of parameter `name` in desc->params, -1 when it has none. */
int gd_model_param_index(const gd_model_desc_t *desc, const char *name);
/* Value of parameter `name` (NaN when the model has no such parameter). */
double gd_model_param(const gd_model_t *model, const char *name);

/* K of the three links (desc->tensors). */
void gd_model_tensors(const gd_model_t *model, double k[3][3]);
/* M_ss at phi: sum B_i^T K_i B_i plus desc->shape_block's terms. */
void gd_model_shape_block(const gd_model_t *model, const double phi[2], double mss[2][2]);
/* desc->mirror_symmetric (0 for a NULL model or function). */
int gd_model_mirror_symmetric(const gd_model_t *model);

/* ---- registry ------------------------------------------------------------
 * The list of known descriptors, for finding a model by name (the API) and
 * listing them.  Computations never consult it: they follow model->desc.
 * The built-ins come first, in model_table.h order; registered ones follow
 * in registration order.
 *
 * Contract of gd_model_register: thread-safe (a mutex orders writers, a
 * release-store of the count publishes an entry to lock-free readers); the
 * descriptor and everything it points to must stay alive and unchanged for
 * the rest of the process (there is no unregistration, so a reader never
 * sees a dangling entry); register before the first request that names the
 * model.  It fails (GD_EINVAL) on an inconsistent descriptor (no name or
 * tensors, too many parameters, a default or preset outside its range) or a
 * name or preset name already known, and GD_ELIMIT past GD_MODEL_MAX_COUNT
 * known models. */
#define GD_MODEL_MAX_COUNT 32         /* built-in plus registered */

gd_status_t gd_model_register(const gd_model_desc_t *desc, gd_error_t *err);
/* Number of known descriptors, and descriptor i (NULL past the end). */
size_t gd_model_count(void);
const gd_model_desc_t *gd_model_at(size_t i);
/* By type name; NULL when unknown. */
const gd_model_desc_t *gd_model_find(const char *name);
/* The descriptor and preset of a preset name; NULL when unknown. */
const gd_model_preset_t *gd_model_find_preset(const char *name, const gd_model_desc_t **desc);

#endif
