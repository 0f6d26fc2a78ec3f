/* World-space joint positions of a clip.
 *
 * Positions are in the file's own axes and units with the root translation
 * included: frame values -> local pose (position channels replace OFFSETs)
 * -> forward kinematics -> the origin of every joint, End Sites included
 * (skeleton order). The scratch transforms live in the caller's arena. */
#ifndef AB_WORLDPOS_H
#define AB_WORLDPOS_H

#include "core/clip.h"

typedef struct ab_worldpos {
    const ab_skel *skel;
    ab_xform *local, *model; /* skel->count each */
} ab_worldpos;

/* Scratch for skeleton s in arena a. False (NOMEM) when out of memory. */
bool ab_worldpos_init(ab_worldpos *w, const ab_skel *s, ab_arena *a, ab_err *err);
/* Positions of every joint (s->count of them) for one frame of channel
 * values in the skeleton's layout. */
void ab_worldpos_frame(ab_worldpos *w, const double *values, ab_v3 *pos);

/* ab_worldpos_frame for frame `frame` of the file at `path` (for the
 * message), false (AB_E_RANGE) when a position is not finite: OFFSETs and
 * position channels, each finite, can add up past the largest number. */
bool ab_worldpos_frame_checked(ab_worldpos *w, const double *values, long frame, const char *path,
                               ab_v3 *pos, ab_err *err);

/* Bounding box of every joint's position over every frame (End Sites
 * included), false as ab_worldpos_frame_checked. Scratch comes from arena a. */
bool ab_worldpos_extent(const ab_clip *c, const char *path, ab_arena *a, ab_v3 *lo, ab_v3 *hi,
                        ab_err *err);

#endif
