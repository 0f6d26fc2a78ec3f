#include "core/blend.h"

static bool unit_interval(double x) { return x >= 0.0 && x <= 1.0; }

bool ab_blend_validate(const ab_blend_job *job, ab_err *err)
{
    if (!job || !job->out)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "blend: no output pose");
    if (job->njoints <= 0)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "blend: %d joints", job->njoints);
    if (job->nposes < 1 || job->nposes > AB_BLEND_MAX_POSES)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "blend: %d poses (1 to %d)", job->nposes,
                          AB_BLEND_MAX_POSES);
    if (!job->poses)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "blend: no poses");
    double sum = 0.0;
    for (int i = 0; i < job->nposes; i++) {
        if (!job->poses[i])
            return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "blend: pose %d is missing", i);
        double w = job->weights ? job->weights[i] : 1.0;
        if (!(w >= 0.0) || !isfinite(w))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "blend: weight %d is %g (must be finite and >= 0)", i, w);
        sum += w;
    }
    if (!(sum > 0.0) || !isfinite(sum))
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "blend: the weights sum to %g", sum);
    if (job->nlayers < 0 || (job->nlayers > 0 && !job->layers))
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "blend: bad layer list");
    for (int l = 0; l < job->nlayers; l++) {
        const ab_blend_layer *ly = &job->layers[l];
        if (!ly->pose)
            return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "blend: layer %d has no pose", l);
        if (!unit_interval(ly->weight))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "blend: layer %d weight %g is outside [0, 1]", l, ly->weight);
        if (ly->mode != AB_LAYER_OVERRIDE && ly->mode != AB_LAYER_ADDITIVE)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "blend: layer %d has mode %d", l,
                              (int)ly->mode);
        if (ly->mode == AB_LAYER_ADDITIVE && !job->rest)
            return ab_err_set(err, AB_E_USAGE, NULL, 0, 0,
                              "blend: additive layer %d needs the rest pose", l);
        if (ly->mask)
            for (int j = 0; j < job->njoints; j++)
                if (!unit_interval(ly->mask[j]))
                    return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                                      "blend: layer %d mask factor of joint %d is %g (not in "
                                      "[0, 1])",
                                      l, j, ly->mask[j]);
    }
    return true;
}

static ab_xform additive(ab_xform base, ab_xform layer, ab_xform rest, double k)
{
    ab_xform o;
    ab_quat delta = ab_quat_norm(ab_quat_mul(ab_quat_conj(rest.r), layer.r));
    o.r = ab_quat_norm(ab_quat_mul(base.r, ab_interp_slerp(ab_quat_identity(), delta, k)));
    o.t = ab_v3_add(base.t, ab_v3_scale(ab_v3_sub(layer.t, rest.t), k));
    ab_v3 ratio = {rest.s.x != 0.0 ? layer.s.x / rest.s.x : 1.0,
                   rest.s.y != 0.0 ? layer.s.y / rest.s.y : 1.0,
                   rest.s.z != 0.0 ? layer.s.z / rest.s.z : 1.0};
    o.s = ab_v3_mul(base.s, ab_v3_lerp(ab_v3_make(1, 1, 1), ratio, k));
    return o;
}

void ab_blend_apply_layer(int njoints, ab_xform *base, const ab_blend_layer *layer,
                          const ab_xform *rest)
{
    for (int j = 0; j < njoints; j++) {
        double k = layer->weight * (layer->mask ? layer->mask[j] : 1.0);
        if (k == 0.0)
            continue;
        if (layer->mode == AB_LAYER_ADDITIVE)
            base[j] = additive(base[j], layer->pose[j], rest[j], k);
        else
            base[j] = ab_interp_xform(base[j], layer->pose[j], k);
    }
}

bool ab_blend_run(const ab_blend_job *job, ab_err *err)
{
    if (!ab_blend_validate(job, err))
        return false;
    int n = job->njoints;
    /* Fold the poses in order; the first with a non-zero weight starts. */
    double acc_w = 0.0;
    for (int i = 0; i < job->nposes; i++) {
        double w = job->weights ? job->weights[i] : 1.0;
        if (w == 0.0)
            continue;
        const ab_xform *p = job->poses[i];
        if (acc_w == 0.0) {
            if (job->out != p)
                for (int j = 0; j < n; j++)
                    job->out[j] = p[j];
            acc_w = w;
            continue;
        }
        acc_w += w;
        ab_interp_pose(n, job->out, p, w / acc_w, job->out);
    }
    for (int l = 0; l < job->nlayers; l++)
        ab_blend_apply_layer(n, job->out, &job->layers[l], job->rest);
    return true;
}

double ab_blend_factor(double v, double lo, double hi)
{
    if (isnan(v))
        return 0.0;
    if (!(hi > lo))
        return v < lo ? 0.0 : 1.0;
    double f = (v - lo) / (hi - lo);
    return f < 0.0 ? 0.0 : f > 1.0 ? 1.0 : f;
}

void ab_blend_pair(int njoints, const ab_xform *a, const ab_xform *b, double factor,
                   const ab_ease *ease, ab_xform *out)
{
    double f = factor > 0.0 ? (factor < 1.0 ? factor : 1.0) : 0.0;
    if (ease)
        f = ab_ease_eval(ease, f);
    ab_interp_pose(njoints, a, b, f, out);
}
