/* model: the operations every swimmer descriptor shares (core/model.h):
 * validation against the descriptor's parameter table, defaults, presets,
 * parameter lookup by name.  Nothing here knows a particular physics. */
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "internal/three_link.h"

static int in_range(double v, double lo, double hi)
{
    return isfinite(v) && v >= lo && v <= hi;
}

gd_status_t gd_model_validate(const gd_model_t *m, gd_error_t *err)
{
    if (!m)
        return gd_error_set(err, GD_EINVAL, NULL, "no model");
    const gd_model_desc_t *d = m->desc;
    if (!d || !d->tensors || d->nparams > GD_MODEL_MAX_PARAMS)
        return gd_error_set(err, GD_EINVAL, "/type", "unknown model");
    double lmin = INFINITY, lmax = 0;
    for (int i = 0; i < 3; i++) {
        if (!in_range(m->links[i], GD_LINK_MIN, GD_LINK_MAX)) {
            char field[32];
            snprintf(field, sizeof field, "/links/%d", i);
            return gd_error_set(err, GD_EINVAL, field, "link length %.17g is outside [%g, %g]",
                                m->links[i], GD_LINK_MIN, GD_LINK_MAX);
        }
        lmin = fmin(lmin, m->links[i]);
        lmax = fmax(lmax, m->links[i]);
    }
    if (lmax > GD_LINK_RATIO_MAX * lmin)
        return gd_error_set(err, GD_EINVAL, "/links",
                            "longest link is more than %g times the shortest", GD_LINK_RATIO_MAX);
    for (size_t i = 0; i < d->nparams; i++) {
        const gd_model_param_t *p = &d->params[i];
        if (!in_range(m->params[i], p->min, p->max)) {
            char field[GD_MODEL_NAME_MAX + 2];
            snprintf(field, sizeof field, "/%s", p->name);
            return gd_error_set(err, GD_EINVAL, field, "%s %.17g is outside [%g, %g]", p->name,
                                m->params[i], p->min, p->max);
        }
    }
    return d->check ? d->check(m, err) : GD_OK;
}

/* default_same_as points at an earlier or later parameter; applying the
 * links in index order after every default_value is set gives the same
 * value either way (a parameter never follows one that follows another:
 * gd_model_register refuses chains). */
static void apply_same_as(gd_model_t *m)
{
    for (size_t i = 0; i < m->desc->nparams; i++) {
        int src = m->desc->params[i].default_same_as;
        if (src > 0)
            m->params[i] = m->params[src - 1];
    }
}

gd_model_t gd_model_defaults(const gd_model_desc_t *desc)
{
    gd_model_t m = {.desc = desc, .links = {GD_LINK_DEFAULT, GD_LINK_DEFAULT, GD_LINK_DEFAULT}};
    for (size_t i = 0; desc && i < desc->nparams && i < GD_MODEL_MAX_PARAMS; i++)
        m.params[i] = desc->params[i].default_value;
    if (desc)
        apply_same_as(&m);
    return m;
}

gd_model_t gd_model_of_preset(const gd_model_desc_t *desc, const gd_model_preset_t *preset)
{
    gd_model_t m = {.desc = desc};
    memcpy(m.links, preset->links, sizeof m.links);
    memcpy(m.params, preset->params, sizeof m.params);
    return m;
}

int gd_model_param_index(const gd_model_desc_t *desc, const char *name)
{
    for (size_t i = 0; desc && name && i < desc->nparams; i++)
        if (strcmp(desc->params[i].name, name) == 0)
            return (int)i;
    return -1;
}

double gd_model_param(const gd_model_t *model, const char *name)
{
    int i = model ? gd_model_param_index(model->desc, name) : -1;
    return i < 0 ? NAN : model->params[i];
}

void gd_model_tensors(const gd_model_t *model, double k[3][3])
{
    model->desc->tensors(model, k);
}

void gd_model_shape_block(const gd_model_t *model, const double phi[2], double mss[2][2])
{
    double k[3][3];
    gd_model_tensors(model, k);
    gd_three_link_shape_block(model->links, k, mss);
    if (model->desc->shape_block)
        model->desc->shape_block(model, phi, mss);
}

int gd_model_mirror_symmetric(const gd_model_t *model)
{
    return model && model->desc && model->desc->mirror_symmetric &&
           model->desc->mirror_symmetric(model);
}
