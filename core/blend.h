/* Pose blending: N-way weighted blends, layers with per-joint masks, and the
 * two-pose blend by a factor that semi-procedural motion uses (walk/run by
 * speed, the landing crouch by fall speed).
 *
 * Poses are local (one ab_xform per joint, relative to the parent) on one
 * skeleton, as the character loader and the timeline produce them.
 *
 * The N-way blend folds the poses in order: acc = p0, then for each pose i
 * with weight w_i > 0, acc = interp(acc, p_i, w_i / (w_0 + ... + w_i)), a
 * slerp for rotations. Translations and scales come out as the exact
 * weighted mean; rotations as the weighted slerp chain (for two poses, the
 * slerp by the second weight). Weights are normalised by their sum; a pose
 * with weight 0 has no effect; a single non-zero weight returns that pose's
 * bits unchanged.
 *
 * Layers then apply in order over the base:
 *   override  out = interp(base, layer, weight * mask[j])
 *   additive  the layer's difference from the rest pose, scaled by
 *             weight * mask[j], is applied on top of the base:
 *             r = base.r * slerp(1, rest.r^-1 * layer.r, k),
 *             t = base.t + k (layer.t - rest.t),
 *             s = base.s * lerp(1, layer.s / rest.s, k) (a zero rest scale
 *             contributes 1).
 * A mask holds one factor in [0, 1] per joint (NULL: 1 everywhere); joints
 * with factor 0 keep the base exactly.
 *
 * Both layer modes turn the base by a rotation, the layer's turn (from the
 * base to the layer for override, from the rest pose to the layer for
 * additive), scaled by k: the slerp goes k of the way along one of the two
 * arcs of that turn (q and -q are one rotation). The shortest path takes
 * the shorter arc, so when the turn passes half a turn the blend swaps arcs
 * and the joint jumps by k x 360 degrees (mod 360) in one frame: a layer
 * of weight 0.8 over a base that swings past the opposite of the layer's
 * pose (a spring overshoot) throws the hand across the body. Given a
 * track, a layer applied to a run of frames in order keeps its arc from
 * frame to frame instead: the sign of the turn continues the last frame's,
 * the blend stays continuous through half a turn and back, and gives the
 * shortest-path bits wherever the kept arc is the shorter one. Past three
 * quarters of a turn (AB_BLEND_TRACK_MAX_TURN) the kept arc nears the full
 * turn, where its axis is undefined and the joint would spin; the track
 * then takes the shorter arc again. For k = 1 both arcs end on the layer's
 * pose: the result is the same with or without a track. */
#ifndef AB_BLEND_H
#define AB_BLEND_H

#include "core/err.h"
#include "core/interp.h"

/* Most poses one N-way blend takes. */
#define AB_BLEND_MAX_POSES 64

typedef enum { AB_LAYER_OVERRIDE, AB_LAYER_ADDITIVE } ab_layer_mode;

typedef struct ab_blend_layer {
    const ab_xform *pose;  /* njoints transforms */
    double weight;         /* in [0, 1] */
    ab_layer_mode mode;    /* Default: AB_LAYER_OVERRIDE */
    const double *mask;    /* njoints factors in [0, 1], or NULL for every joint */
} ab_blend_layer;

typedef struct ab_blend_job {
    int njoints;
    /* The base: nposes >= 1 poses with weights >= 0 whose sum is > 0. */
    int nposes;
    const ab_xform *const *poses;
    const double *weights;     /* NULL: equal weights */
    /* Layers over the base, applied in order; may be 0. */
    int nlayers;
    const ab_blend_layer *layers;
    const ab_xform *rest;      /* the rest pose: required when a layer is additive */
    ab_xform *out;             /* njoints transforms; may alias poses[0] */
} ab_blend_job;

/* AB_E_RANGE for counts, negative or non-finite weights, a zero weight sum,
 * layer weights or mask factors outside [0, 1]; AB_E_USAGE for missing
 * arrays. */
bool ab_blend_validate(const ab_blend_job *job, ab_err *err);
bool ab_blend_run(const ab_blend_job *job, ab_err *err);

/* Radians: the longest turn a track keeps on its arc (see above). */
#define AB_BLEND_TRACK_MAX_TURN (1.5 * AB_PI)

/* One layer over `base` in place (no validation: the job does that).
 * track: NULL for one pose on its own (shortest path), or njoints
 * quaternions that carry each joint's arc from one call to the next, for a
 * layer applied to consecutive frames: all zero before the first frame (the
 * shortest path), then updated by each call. One track per layer, used on
 * the frames in order; the same frames give the same results. */
void ab_blend_apply_layer(int njoints, ab_xform *base, const ab_blend_layer *layer,
                          const ab_xform *rest, ab_quat *track);

/* Two poses by a factor, eased (ease NULL: linear): out = interp(a, b,
 * ease(clamp(factor, 0, 1))). out may alias a or b. */
void ab_blend_pair(int njoints, const ab_xform *a, const ab_xform *b, double factor,
                   const ab_ease *ease, ab_xform *out);

/* clamp((v - lo) / (hi - lo), 0, 1): the walk/run factor from a speed, the
 * landing factor from a fall speed. hi <= lo gives 0 below lo and 1 from lo
 * on; NaN gives 0. */
double ab_blend_factor(double v, double lo, double hi);

#endif
