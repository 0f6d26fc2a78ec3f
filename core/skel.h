/* Skeletons, local poses, forward kinematics.
 *
 * Joints are stored depth-first: a parent always comes before its children,
 * so one forward loop computes model transforms. BVH End Sites are joints
 * too (flag end_site, no channels, named "<parent>.End") so that their
 * positions, bone directions and IK work like any other joint's. */
#ifndef AB_SKEL_H
#define AB_SKEL_H

#include <stdint.h>

#include "core/arena.h"
#include "core/err.h"
#include "core/euler.h"
#include "core/vecmath.h"

/* Joints a skeleton may hold, End Sites not counted; also the deepest
 * nesting allowed. */
#define AB_SKEL_MAX_JOINTS 1024

typedef enum {
    AB_CH_XPOS, AB_CH_YPOS, AB_CH_ZPOS,
    AB_CH_XROT, AB_CH_YROT, AB_CH_ZROT,
} ab_channel;

typedef struct ab_joint {
    const char *name;   /* unique within the skeleton */
    int parent;         /* index of the parent, -1 for a root */
    ab_v3 offset;       /* rest translation in the parent's space */
    ab_quat rest_rot;   /* rest rotation (identity for BVH; bind pose of a model) */
    ab_v3 rest_scale;   /* (1,1,1) for BVH */
    uint8_t nchan;      /* 0..6 */
    uint8_t chan[6];    /* ab_channel, in file order */
    uint8_t end_site;   /* 1 for a BVH End Site */
    int first_chan;     /* index of this joint's first channel in a frame */
} ab_joint;

typedef struct ab_skel {
    int count;          /* joints including End Sites */
    int nchannels;      /* channels per frame */
    ab_joint *joints;
} ab_skel;

/* Index of the joint called `name`, or -1. */
int ab_skel_find(const ab_skel *s, const char *name);
/* Whether joint j is joint a or lies below it (a descendant). Joints come
 * after their parents, so only a's successors are looked at. */
bool ab_skel_below(const ab_skel *s, int j, int a);
/* The joint's rotation order from its rotation channels; a joint with fewer
 * than three completes the order with the missing axes in XYZ sequence, and
 * one with none reports `fallback`. */
ab_order ab_joint_order(const ab_joint *j, ab_order fallback);
/* True when the joint has any rotation / position channel. */
bool ab_joint_has_rot(const ab_joint *j);
bool ab_joint_has_pos(const ab_joint *j);
/* Number of real joints (End Sites excluded). */
int ab_skel_joint_count(const ab_skel *s);
/* Recomputes first_chan and nchannels from the joints' channel lists. */
void ab_skel_index_channels(ab_skel *s);
/* Deep copy into arena a. */
bool ab_skel_copy(ab_arena *a, const ab_skel *src, ab_skel *dst, ab_err *err);
/* Checks the invariants: parents before children, unique names, channel
 * counts, finite offsets. */
bool ab_skel_validate(const ab_skel *s, ab_err *err);

/* A local pose: one transform per joint, relative to the parent. */
void ab_pose_rest(const ab_skel *s, ab_xform *local);
/* Forward kinematics: model-space transforms from local ones. `root` is
 * applied above every root joint (pass NULL for identity). */
void ab_pose_to_model(const ab_skel *s, const ab_xform *local, const ab_xform *root,
                      ab_xform *model);
/* Inverse of ab_pose_to_model for rigid transforms (scale is kept local). */
void ab_pose_from_model(const ab_skel *s, const ab_xform *model, ab_xform *local);

/* Turns one frame of channel values into a local pose. Position channels
 * REPLACE the matching OFFSET components (as Blender and Assimp read a whole
 * set) and a component without a channel keeps the OFFSET's (readers
 * disagree there: anim-bake-formats(5)); rotation channels compose in file
 * order. Joints without channels keep
 * their rest transform. */
void ab_pose_from_channels(const ab_skel *s, const double *values, ab_xform *local);
/* The reverse: channel values that reproduce `local`. `hint` (the previous
 * frame's values, or NULL) picks the Euler solution nearest to it so curves
 * stay continuous. Position channels take the local translation. */
void ab_pose_to_channels(const ab_skel *s, const ab_xform *local, const double *hint,
                         double *values);

#endif
