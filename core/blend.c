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

/* The sign (+1 or -1) of the arc a joint's turn takes this frame. `turn`
 * is the layer's rotation relative to what it turns (any sign: it follows
 * the inputs' signs); `shorter_w` is the scalar that the shortest path
 * judges by, negative when -turn is the shorter arc. With a track, the
 * sign that keeps the turn on the last frame's side of the 4D sphere wins
 * unless it makes the turn longer than AB_BLEND_TRACK_MAX_TURN. The
 * track's zero quaternion (no last frame), a turn exactly at right angles
 * to the last frame's and a non-finite one take the shorter arc. */
static double arc_sign(ab_quat turn, double shorter_w, ab_quat *track)
{
    double shorter = shorter_w < 0.0 ? -1.0 : 1.0;
    if (!track)
        return shorter;
    double side = ab_quat_dot(turn, *track);
    double sign = side > 0.0 ? 1.0 : side < 0.0 ? -1.0 : shorter; /* NaN: shorter */
    /* cos(half the turn) below cos(MAX / 2): the kept arc is too long */
    if (sign * shorter_w < cos(0.5 * AB_BLEND_TRACK_MAX_TURN))
        sign = shorter;
    *track = (ab_quat){sign * turn.x, sign * turn.y, sign * turn.z, sign * turn.w};
    return sign;
}

static ab_quat quat_signed(ab_quat q, double sign)
{
    return sign < 0.0 ? (ab_quat){-q.x, -q.y, -q.z, -q.w} : q;
}

static ab_xform additive(ab_xform base, ab_xform layer, ab_xform rest, double k, ab_quat *track)
{
    ab_xform o;
    ab_quat delta = ab_quat_norm(ab_quat_mul(ab_quat_conj(rest.r), layer.r));
    /* dot(identity, delta) is delta.w: the shortest path's test */
    double sign = arc_sign(delta, delta.w, track);
    if (k == 1.0)
        sign = 1.0; /* both arcs end on delta */
    ab_quat part = ab_interp_slerp_arc(ab_quat_identity(), quat_signed(delta, sign), k);
    o.r = ab_quat_norm(ab_quat_mul(base.r, part));
    o.t = ab_v3_add(base.t, ab_v3_scale(ab_v3_sub(layer.t, rest.t), k));
    ab_v3 ratio = {rest.s.x != 0.0 ? layer.s.x / rest.s.x : 1.0,
                   rest.s.y != 0.0 ? layer.s.y / rest.s.y : 1.0,
                   rest.s.z != 0.0 ? layer.s.z / rest.s.z : 1.0};
    o.s = ab_v3_mul(base.s, ab_v3_lerp(ab_v3_make(1, 1, 1), ratio, k));
    return o;
}

static ab_xform override(ab_xform base, ab_xform layer, double k, ab_quat *track)
{
    /* The track compares the turn base^-1 layer, not the layer: a pose
     * that comes as -q (a timeline arriving on a key) negates the turn
     * too, the side test then negates the layer to match, and only a real
     * change of arc changes the blend. */
    ab_quat turn = ab_quat_mul(ab_quat_conj(base.r), layer.r);
    double sign = arc_sign(turn, ab_quat_dot(base.r, layer.r), track);
    if (k == 1.0)
        sign = 1.0; /* both arcs end on the layer's pose */
    layer.r = quat_signed(layer.r, sign);
    return ab_interp_xform_arc(base, layer, k);
}

void ab_blend_apply_layer(int njoints, ab_xform *base, const ab_blend_layer *layer,
                          const ab_xform *rest, ab_quat *track)
{
    for (int j = 0; j < njoints; j++) {
        double k = layer->weight * (layer->mask ? layer->mask[j] : 1.0);
        if (k == 0.0)
            continue;
        ab_quat *arc = track ? &track[j] : NULL;
        if (layer->mode == AB_LAYER_ADDITIVE)
            base[j] = additive(base[j], layer->pose[j], rest[j], k, arc);
        else
            base[j] = override(base[j], layer->pose[j], k, arc);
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
        ab_blend_apply_layer(n, job->out, &job->layers[l], job->rest, NULL);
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
