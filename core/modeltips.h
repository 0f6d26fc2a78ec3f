/* Where a rigged model's leaf bones end, from its skin.
 *
 * Models have no End Sites: a leaf joint (a head, a hand, a skirt bone) has
 * no child to say how long its bone is. Its skin does: the vertices that
 * follow it most. The tip is the mean direction from the joint to those
 * vertices, as far as the farthest of them reaches along it, in the model's
 * rest pose (model space, world-aligned: the frame of ab_model_bvh_skel). */
#ifndef AB_MODELTIPS_H
#define AB_MODELTIPS_H

#include "core/model.h"

/* Fills tip[j] for each leaf joint of m->skel that some vertex follows with
 * a weight of at least 0.5; other entries are set to zero. */
bool ab_model_leaf_tips(const ab_model *m, ab_arena *scratch, ab_v3 *tip, ab_err *err);

#endif
