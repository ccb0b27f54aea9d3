/* model_registry: the list of known swimmer descriptors (core/model.h).
 *
 * Why a process-wide list and not a registry object passed around: a model
 * is named in a request's JSON, and the endpoint parsers that read it have
 * no context argument (api/api.h), so the name -> descriptor lookup must be
 * reachable from anywhere.  The list is the only mutable state in core, it
 * only grows, and it holds pointers to immutable descriptors; computations
 * never read it (a gd_model_t carries its descriptor), so every numerical
 * function stays a pure function of its arguments.  Writers take a mutex;
 * readers take no lock: an entry is written before the count that exposes
 * it is stored with release order, and read after an acquire load. */
#include "model.h"

#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <string.h>

#define GD_MODEL(id) &gd_model_##id,
static const gd_model_desc_t *const builtin[] = {
#include "model_table.h"
};
#undef GD_MODEL
#define NBUILTIN (sizeof builtin / sizeof builtin[0])
_Static_assert(NBUILTIN < GD_MODEL_MAX_COUNT, "raise GD_MODEL_MAX_COUNT");

static const gd_model_desc_t *registered[GD_MODEL_MAX_COUNT - NBUILTIN];
static atomic_size_t nregistered;
static pthread_mutex_t register_lock = PTHREAD_MUTEX_INITIALIZER;

size_t gd_model_count(void)
{
    return NBUILTIN + atomic_load_explicit(&nregistered, memory_order_acquire);
}

const gd_model_desc_t *gd_model_at(size_t i)
{
    if (i < NBUILTIN)
        return builtin[i];
    i -= NBUILTIN;
    return i < atomic_load_explicit(&nregistered, memory_order_acquire) ? registered[i] : NULL;
}

const gd_model_desc_t *gd_model_find(const char *name)
{
    const gd_model_desc_t *d;
    for (size_t i = 0; name && (d = gd_model_at(i)) != NULL; i++)
        if (strcmp(d->name, name) == 0)
            return d;
    return NULL;
}

const gd_model_preset_t *gd_model_find_preset(const char *name, const gd_model_desc_t **desc)
{
    const gd_model_desc_t *d;
    for (size_t i = 0; name && (d = gd_model_at(i)) != NULL; i++)
        for (size_t j = 0; j < d->npresets; j++)
            if (strcmp(d->presets[j].name, name) == 0) {
                if (desc)
                    *desc = d;
                return &d->presets[j];
            }
    return NULL;
}

/* A default region reaches at most a full turn of each joint either way. */
#define DEFAULT_HALF_WIDTH_MAX (2 * M_PI)

static int name_ok(const char *s)
{
    return s && *s && strlen(s) < GD_MODEL_NAME_MAX;
}

static gd_status_t check_desc(const gd_model_desc_t *d, gd_error_t *err)
{
    if (!d || !name_ok(d->name) || !d->tensors)
        return gd_error_set(err, GD_EINVAL, NULL, "a model needs a name and a tensor function");
    if (gd_model_find(d->name))
        return gd_error_set(err, GD_EINVAL, NULL, "model \"%s\" is already known", d->name);
    if (d->nparams > GD_MODEL_MAX_PARAMS || (d->nparams && !d->params))
        return gd_error_set(err, GD_EINVAL, NULL, "model \"%s\": at most %d parameters", d->name,
                            GD_MODEL_MAX_PARAMS);
    if (!(d->default_half_width > 0 && d->default_half_width <= DEFAULT_HALF_WIDTH_MAX))
        return gd_error_set(err, GD_EINVAL, NULL, "model \"%s\": default_half_width outside (0, %g]",
                            d->name, DEFAULT_HALF_WIDTH_MAX);
    for (size_t i = 0; i < d->nparams; i++) {
        const gd_model_param_t *p = &d->params[i];
        int src = p->default_same_as;
        if (!name_ok(p->name) || !p->unit || !p->description || !(p->min <= p->max) ||
            !(p->default_value >= p->min && p->default_value <= p->max) || src < 0 ||
            src > (int)d->nparams || src == (int)i + 1 ||
            (src > 0 && d->params[src - 1].default_same_as != 0) ||
            !strcmp(p->name, "links") || !strcmp(p->name, "type") || !strcmp(p->name, "preset") ||
            gd_model_param_index(d, p->name) != (int)i)
            return gd_error_set(err, GD_EINVAL, NULL, "model \"%s\": parameter %zu is inconsistent",
                                d->name, i);
    }
    for (size_t j = 0; j < d->npresets; j++) {
        gd_model_t m = gd_model_of_preset(d, &d->presets[j]);
        gd_error_t perr;
        gd_error_init(&perr);
        if (!name_ok(d->presets[j].name) || gd_model_find_preset(d->presets[j].name, NULL) ||
            gd_model_validate(&m, &perr) != GD_OK)
            return gd_error_set(err, GD_EINVAL, NULL, "model \"%s\": preset %zu is invalid or taken",
                                d->name, j);
    }
    return GD_OK;
}

gd_status_t gd_model_register(const gd_model_desc_t *desc, gd_error_t *err)
{
    pthread_mutex_lock(&register_lock);
    gd_status_t st = check_desc(desc, err);
    size_t n = atomic_load_explicit(&nregistered, memory_order_relaxed);
    if (st == GD_OK && NBUILTIN + n >= GD_MODEL_MAX_COUNT)
        st = gd_error_set(err, GD_ELIMIT, NULL, "at most %d models can be known",
                          GD_MODEL_MAX_COUNT);
    if (st == GD_OK) {
        registered[n] = desc;
        atomic_store_explicit(&nregistered, n + 1, memory_order_release);
    }
    pthread_mutex_unlock(&register_lock);
    return st;
}
