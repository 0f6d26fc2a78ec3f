#include "core/resample.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static bool near_rate(double ft, long num, long den, double *dist)
{
    double nominal = (double)den / (double)num;
    double d = fabs(ft - nominal);
    *dist = d;
    return d <= AB_RESAMPLE_SNAP_ABS && d <= AB_RESAMPLE_SNAP_REL * nominal;
}

bool ab_rate_from_frame_time(double frame_time, ab_rate *out)
{
    static const long ntsc[] = {24, 30, 48, 60, 120, 240};
    if (!(frame_time > 0) || !isfinite(frame_time))
        return false;
    bool found = false;
    double best = 0, d;
    double inv = 1.0 / frame_time;
    if (inv >= 0.5 && inv <= 100000.5) {
        long n = lround(inv);
        if (n >= 1 && near_rate(frame_time, n, 1, &d)) {
            *out = (ab_rate){n, 1};
            best = d;
            found = true;
        }
    }
    for (size_t i = 0; i < sizeof ntsc / sizeof ntsc[0]; i++) {
        if (near_rate(frame_time, ntsc[i] * 1000, 1001, &d) && (!found || d < best)) {
            *out = (ab_rate){ntsc[i] * 1000, 1001};
            best = d;
            found = true;
        }
    }
    return found;
}

double ab_frame_time_stepped(double frame_time, long step)
{
    if (step <= 1)
        return frame_time;
    ab_rate r;
    long den;
    if (ab_rate_from_frame_time(frame_time, &r) && !__builtin_mul_overflow(r.den, step, &den))
        return (double)den / (double)r.num;
    /* The product's binary noise is below the 15th digit: print and read
     * back to drop it. */
    char text[32];
    snprintf(text, sizeof text, "%.15g", frame_time * (double)step);
    return strtod(text, NULL);
}

/* a * b, false on overflow (operands are non-negative). */
static bool mul(long long a, long long b, long long *out) { return !__builtin_mul_overflow(a, b, out); }

bool ab_resample_plan(ab_resample *r, long src_frames, double src_frame_time,
                      const ab_rate *src_rate, ab_rate dst, ab_err *err)
{
    if (src_frames < 1 || !(src_frame_time > 0) || !isfinite(src_frame_time) || dst.num <= 0 ||
        dst.den <= 0)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "cannot resample %ld frames at %g s to %ld/%ld fps",
                          src_frames, src_frame_time, dst.num, dst.den);
    r->src_frames = src_frames;
    r->src_frame_time = src_frame_time;
    r->dst = dst;
    r->frame_time = (double)dst.den / (double)dst.num;
    r->exact = false;
    if (src_rate && src_rate->num > 0 && src_rate->den > 0) {
        r->src = *src_rate;
        r->exact = true;
    } else {
        r->exact = ab_rate_from_frame_time(src_frame_time, &r->src);
    }
    double count;
    if (r->exact) {
        /* frames - 1 = floor((F-1) * src.den * dst.num / (src.num * dst.den)) */
        long long n, d, kmax_num, idx_num, idx_den;
        if (mul((long long)(src_frames - 1), r->src.den, &n) &&
            mul(n, dst.num, &n) && mul(r->src.num, dst.den, &d) && d > 0) {
            long long kmax = n / d;
            /* The mapping k * dst.den * src.num must fit too. */
            if (kmax < AB_RESAMPLE_MAX_FRAMES && mul(kmax, dst.den, &kmax_num) &&
                mul(kmax_num, r->src.num, &idx_num) && mul(dst.num, r->src.den, &idx_den)) {
                r->frames = (long)kmax + 1;
                return true;
            }
        }
        r->exact = false; /* too large for the integer path */
    }
    count = floor((double)(src_frames - 1) * src_frame_time * ab_rate_fps(dst) + 1e-9) + 1.0;
    if (!(count <= (double)AB_RESAMPLE_MAX_FRAMES))
        return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0,
                          "resampling to %ld/%ld fps would give more than %ld frames", dst.num,
                          dst.den, AB_RESAMPLE_MAX_FRAMES);
    r->frames = (long)count;
    return true;
}

void ab_resample_at(const ab_resample *r, long k, long *f, double *u)
{
    long last = r->src_frames - 1;
    if (r->exact) {
        /* source index = k * dst.den * src.num / (dst.num * src.den); fits,
         * checked by the plan for the largest k. */
        long long num = (long long)k * r->dst.den * r->src.num;
        long long den = (long long)r->dst.num * r->src.den;
        long long q = num / den, rem = num % den;
        if (q >= last) {
            *f = last;
            *u = 0;
            return;
        }
        *f = (long)q;
        *u = (double)rem / (double)den;
        return;
    }
    double pos = (double)k * r->frame_time / r->src_frame_time;
    double fl = floor(pos + 1e-9);
    if (fl >= (double)last) {
        *f = last;
        *u = 0;
        return;
    }
    *f = (long)fl;
    double frac = pos - fl;
    *u = frac > 1e-9 ? frac : 0.0;
}

bool ab_resample_on_source_frames(const ab_resample *r)
{
    /* The source index grows with k by the rate ratio: when that is below
     * one, frame 1 already falls between source frames, so the walk stops
     * early unless every frame hits, and then there are no more output
     * frames than source frames. */
    for (long k = 0; k < r->frames; k++) {
        long f;
        double u;
        ab_resample_at(r, k, &f, &u);
        if (u != 0)
            return false;
    }
    return true;
}
