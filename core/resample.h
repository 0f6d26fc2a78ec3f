/* Frame-rate conversion plans: which source instant each output frame
 * samples.
 *
 * Output frame k sits at t = k / fps for k = 0 .. floor(duration * fps),
 * with duration = (frames - 1) * source frame time, so the output never
 * runs past the last source frame. BVH stores the frame time rounded
 * (".0083333" for 120 fps, "0.033333" for 30); when the stored value is
 * within rounding of a nominal rate (an integer rate up to 100000, or
 * N*1000/1001 for N in 24, 30, 48, 60, 120, 240) the source is taken at that
 * exact rate and the mapping is done in integers, so output frames whose time
 * coincides with a source frame hit it exactly (fraction 0), however long the
 * clip. Otherwise the stored frame time is used as it is. */
#ifndef AB_RESAMPLE_H
#define AB_RESAMPLE_H

#include "core/clip.h"

/* Accepted distance between a stored frame time and a nominal rate's:
 * half a unit in the 6th decimal, and at most this relative error. */
#define AB_RESAMPLE_SNAP_ABS 5e-7
#define AB_RESAMPLE_SNAP_REL 1e-4

/* The nominal rate that frame_time (seconds) is a rounding of, if any. */
bool ab_rate_from_frame_time(double frame_time, ab_rate *out);

/* The frame time of every step-th frame (step >= 1) of a clip stored at
 * frame_time: step periods of the nominal rate when frame_time is a rounding
 * of one (0.008333 taken 2 at a time is exactly 1/60 s, not 0.016666), else
 * step * frame_time rounded to 15 significant digits, the decimal a double
 * holds exactly (0.1 taken 3 at a time is 0.3, not 0.30000000000000004).
 * Step 1 gives frame_time itself. */
double ab_frame_time_stepped(double frame_time, long step);

typedef struct ab_resample {
    bool exact;          /* source rate known exactly (src), integer mapping */
    ab_rate src;         /* when exact */
    double src_frame_time;
    long src_frames;
    ab_rate dst;
    long frames;         /* output frames, >= 1 */
    double frame_time;   /* output seconds per frame: dst.den / dst.num */
} ab_resample;

/* Plans the conversion of src_frames frames (>= 1) stored at src_frame_time
 * (> 0; src_rate, when non-NULL, is the exact source rate and wins over the
 * frame time) to rate dst. Fails with LIMIT when the output would hold more
 * than AB_RESAMPLE_MAX_FRAMES frames. */
#define AB_RESAMPLE_MAX_FRAMES 100000000L
bool ab_resample_plan(ab_resample *r, long src_frames, double src_frame_time,
                      const ab_rate *src_rate, ab_rate dst, ab_err *err);
/* Output frame k (0 <= k < frames) samples source frame f blended towards
 * f + 1 by u in [0, 1); u is exactly 0 when the times coincide. */
void ab_resample_at(const ab_resample *r, long k, long *f, double *u);
/* True when every output frame falls exactly on a source frame (u == 0 for
 * every k): 120 to 60 fps, or to 120 fps itself, but not 120 to 100. */
bool ab_resample_on_source_frames(const ab_resample *r);

#endif
