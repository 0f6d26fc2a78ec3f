/* Image comparison: the metrics behind `anim-bake diff a.png b.png` and the
 * golden-image tests.
 *
 * PNG images: values 0..255 per channel; a 16-bit PNG is compared at its
 * full depth, in fractions of those steps (its value / 257), so a 16-bit
 * change below one 8-bit step still differs. Images with different channel
 * layouts are compared in a common one: grey is repeated into R, G, B when
 * the other image has colour, and a missing alpha counts as 255 when the
 * other has alpha. EXR images: every channel by name, values as float
 * (half is widened exactly); the two must hold the same channel names.
 *
 *   max_abs   the largest absolute difference of any channel of any pixel
 *   psnr      10 log10(peak^2 / MSE) in dB over every channel of every
 *             pixel; peak is 255 for 8-bit, 1.0 for EXR. INFINITY when the
 *             images are identical (MSE 0).
 *   differing pixels where any channel differs at all (> 0), and percent =
 *             100 * differing / (width * height)
 *
 * Two NaN values count as equal; a NaN against a number, or infinities of
 * different sign, count as an infinite difference. Sizes that differ, or
 * channel names that differ, are a MISMATCH error (no metrics). */
#ifndef AB_RENDER_IMGDIFF_H
#define AB_RENDER_IMGDIFF_H

#include "render/image.h"

typedef struct ab_imgdiff {
    int width, height, channels; /* the compared layout */
    double max_abs;
    int max_x, max_y, max_channel; /* where max_abs was first seen (top-down rows) */
    double mse;
    double psnr;
    long differing;
    double percent;
} ab_imgdiff;

/* Compares two PNG images (8- or 16-bit). When `heatmap` is not NULL it receives an RGB
 * picture the size of the images: a dim grey copy of `a` where pixels are
 * equal, and a black-red-yellow-white ramp scaled to max_abs where they
 * differ (every differing pixel is at least dark red, so a single step of 1
 * stays visible). */
bool ab_imgdiff8(const ab_image8 *a, const ab_image8 *b, ab_imgdiff *out, ab_image8 *heatmap,
                 ab_err *err);
/* The same for float images (channels matched by name). */
bool ab_imgdiff_float(const ab_image *a, const ab_image *b, ab_imgdiff *out, ab_image8 *heatmap,
                      ab_err *err);

#endif
