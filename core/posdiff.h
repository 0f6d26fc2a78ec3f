/* World-position difference between two clips.
 *
 * Joints are matched by name (End Sites as "<parent>.End"); frames by index
 * over the frames both clips hold. The distance is Euclidean, in the files'
 * units. A joint present in only one clip, or different frame counts, is a
 * difference in itself (ab_posdiff_differs), reported through the counts
 * below; the distances cover what both clips share. */
#ifndef AB_POSDIFF_H
#define AB_POSDIFF_H

#include "core/clip.h"

typedef struct ab_posdiff {
    long frames_a, frames_b;
    long frames_compared;     /* min(frames_a, frames_b) */
    int joints_compared;      /* joints found in both */
    int *match_a;             /* per joint of a: its index in b, or -1 */
    int *match_b;             /* per joint of b: its index in a, or -1 */
    int only_a, only_b;       /* joints found in one clip only */
    double *joint_max;        /* per joint of a: largest distance (0 when unmatched) */
    double max;               /* largest distance over every joint and frame */
    int worst_joint;          /* index in a, -1 when nothing was compared */
    long worst_frame;         /* -1 when nothing was compared */
} ab_posdiff;

/* Compares every frame both clips hold (paths name them in the error when a
 * position overflows). Results and scratch in arena ar. */
bool ab_posdiff_run(const ab_clip *a, const char *path_a, const ab_clip *b, const char *path_b,
                    ab_arena *ar, ab_posdiff *d, ab_err *err);
/* True when the clips differ: a distance above tol (absolute, in the files'
 * units), a joint in one clip only, or different frame counts. */
bool ab_posdiff_differs(const ab_posdiff *d, double tol);

#endif
