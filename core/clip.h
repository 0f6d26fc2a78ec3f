/* Clips (frames x channels on a skeleton) and frame rates. */
#ifndef AB_CLIP_H
#define AB_CLIP_H

#include "core/skel.h"

/* A rational rate in frames per second: 30000/1001 is NTSC. */
typedef struct ab_rate {
    long num, den; /* den > 0 */
} ab_rate;

/* Channel values for every frame, in the skeleton's channel layout:
 * frame f starts at values + f * skel.nchannels. Rotations in degrees. */
typedef struct ab_clip {
    ab_skel skel;
    long frames;
    double frame_time;      /* seconds per frame, > 0 */
    double *values;
    long declared_frames;   /* what the file's header said (BVH "Frames:") */
} ab_clip;

static inline double *ab_clip_frame(const ab_clip *c, long f)
{
    return c->values + (size_t)f * (size_t)c->skel.nchannels;
}

/* Parses "60", "29.97" is rejected, "30000/1001"; positive, finite. */
bool ab_rate_parse(const char *s, ab_rate *out);
static inline double ab_rate_fps(ab_rate r) { return (double)r.num / (double)r.den; }

/* Local pose of the clip at time t seconds (frame f at f * frame_time),
 * clamped to the clip: translations lerp, rotations slerp between the two
 * nearest frames. */
void ab_clip_sample(const ab_clip *c, double t, ab_xform *local, ab_xform *scratch);

#endif
