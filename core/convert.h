/* Re-encoding a clip: trim, resample, rotate the up axis, scale, and write
 * the motion with another rotation order or channel layout. A job in the
 * DESIGN sense: options in, an output skeleton and frames out.
 *
 * The pipeline for output frame k: the source instant from the resampling
 * plan -> local pose (slerp/lerp between frames when the instant falls
 * between two) -> world rotation by --axes (translations A t, rotations
 * A R A^-1) -> uniform scale of every translation -> channel values of the
 * output skeleton, each rotation re-expressed exactly in the joint's output
 * order with the previous output frame's angles as the hint, so curves stay
 * continuous.
 *
 * A joint whose output rotation channels are its input ones (the same axes
 * in the same sequence) and whose rotation is not turned by --axes copies
 * its angles when the output frame falls on a source frame; positions are
 * the source values scaled either way. When every output frame falls on a
 * source frame the angles are the source's own: --order keep with no other
 * change writes back exactly the numbers it read. Otherwise (resampling
 * between source frames) a copied triple is moved to its equivalent nearest
 * to the previous output frame's, as recomputed ones are, so one curve never
 * switches between the file's Euler branch and the continued one.
 *
 * Output layout per joint (End Sites carry no channels):
 *   KEEP      each joint's own channels. A joint with one or two position
 *             channels gets all three, the missing ones carrying its OFFSET's
 *             components: readers disagree on partial sets (Blender takes 0
 *             for a missing component, Assimp ignores the set), not on whole
 *             ones, and the values are what anim-bake reads the input as.
 *             When rotations are recomputed (--order, --fps, --axes) a joint
 *             with one or two rotation channels gets all three (a recomputed
 *             rotation needs them).
 *   ROOT_ONLY roots get three positions + three rotations; other joints
 *             three rotations. A non-root joint's position channels are
 *             dropped: the first output frame's translation becomes its
 *             OFFSET, with a warning when the source values vary by more
 *             than AB_CONVERT_POS_TOL (the motion then changes).
 *   ALL       six channels on every joint.
 * Channel sequence: always the joint's own, as far as it goes. Channels it
 * keeps stay in their sequence; a position it gains goes after its last
 * position channel (X, Y, Z as missing), or all three first when it had
 * none; a rotation it gains goes after its last rotation channel, or all
 * three last when it had none. The rotation channels, in that sequence,
 * then take the axes of the output order: the joint's own (its channels,
 * the missing axes after them in XYZ sequence, as ab_joint_order completes
 * them; ZYX for a joint without rotation channels) or the one asked for.
 * "Zrotation Xposition Xrotation" with --fps gets "Zrotation Xposition
 * Yposition Zposition Xrotation Yrotation", with --order XYZ "Xrotation
 * Xposition Yposition Zposition Yrotation Zrotation". */
#ifndef AB_CONVERT_H
#define AB_CONVERT_H

#include "core/axes.h"
#include "core/clip.h"
#include "core/resample.h"

typedef enum { AB_LAYOUT_KEEP, AB_LAYOUT_ROOT_ONLY, AB_LAYOUT_ALL } ab_layout;

/* Variation (file units, after scaling) of a dropped position channel that
 * still counts as constant. Default: 1e-5 (BVH writers print 6 decimals). */
#define AB_CONVERT_POS_TOL 1e-5

typedef struct ab_convert_opts {
    /* Source frames to keep: increasing and evenly spaced (a slice). NULL
     * keeps every frame (default). A step s > 1 gives s source periods as
     * the frame time (ab_frame_time_stepped: exact for a nominal rate).
     * Applied before resampling. */
    const long *frames;
    long nframes;
    /* The selection's step where one frame is kept (the frames cannot
     * show it): 0 or 1 for none. Default: 0 */
    long step;
    bool reorder;       /* false keeps each joint's order (default) */
    ab_order order;     /* when reorder */
    bool resample;      /* false keeps the source frames (default) */
    ab_rate fps;        /* when resample */
    double scale;       /* > 0; 0 means 1 (default) */
    ab_axes axes;       /* Default: AB_AXES_KEEP */
    ab_layout layout;   /* Default: AB_LAYOUT_KEEP */
    const char *path;   /* source name for warnings (may be NULL) */
} ab_convert_opts;

typedef struct ab_convert {
    ab_convert_opts opts;
    ab_clip src;          /* the trimmed source (a view or a copy in the arena) */
    ab_resample plan;
    ab_skel skel;         /* the output skeleton */
    long frames;          /* output frames */
    double frame_time;    /* output seconds per frame */
    /* internals */
    const ab_clip *in;
    ab_xform *local, *scratch;
    double *prev;
    bool have_prev;
    long next;
    bool *copy_rot;       /* per joint: rotation values may be copied on exact frames */
    bool copies_only;     /* every output frame falls on a source frame */
} ab_convert;

/* Checks the options against the clip (frame list, scale, rate). */
bool ab_convert_validate(const ab_clip *in, const ab_convert_opts *o, ab_err *err);
/* Validates, plans, and builds the output skeleton in arena a (which must
 * outlive the job; `in` too). Warnings go to err's sink. */
bool ab_convert_begin(ab_convert *c, const ab_clip *in, const ab_convert_opts *o, ab_arena *a,
                      ab_err *err);
/* The next output frame's channel values (c->skel.nchannels of them); call
 * it c->frames times in order. */
bool ab_convert_frame(ab_convert *c, double *values, ab_err *err);

#endif
