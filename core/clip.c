#include "core/clip.h"

#include <errno.h>
#include <limits.h>
#include <stdlib.h>

static bool parse_positive_long(const char *s, const char *end, long *out)
{
    if (s == end)
        return false;
    long v = 0;
    for (const char *p = s; p < end; p++) {
        if (*p < '0' || *p > '9')
            return false;
        if (v > (LONG_MAX - (*p - '0')) / 10)
            return false;
        v = v * 10 + (*p - '0');
    }
    *out = v;
    return v > 0;
}

bool ab_rate_parse(const char *s, ab_rate *out)
{
    const char *slash = s;
    while (*slash && *slash != '/')
        slash++;
    const char *end = slash;
    while (*end)
        end++;
    long num, den = 1;
    if (!parse_positive_long(s, slash, &num))
        return false;
    if (*slash == '/' && !parse_positive_long(slash + 1, end, &den))
        return false;
    out->num = num;
    out->den = den;
    return true;
}

void ab_clip_sample(const ab_clip *c, double t, ab_xform *local, ab_xform *scratch)
{
    double ft = t / c->frame_time;
    if (!(ft > 0))
        ft = 0;
    double last = (double)(c->frames - 1);
    if (ft > last)
        ft = last;
    long f0 = (long)floor(ft);
    double u = ft - (double)f0;
    ab_pose_from_channels(&c->skel, ab_clip_frame(c, f0), local);
    if (u <= 0 || f0 + 1 >= c->frames)
        return;
    ab_pose_from_channels(&c->skel, ab_clip_frame(c, f0 + 1), scratch);
    for (int i = 0; i < c->skel.count; i++) {
        local[i].t = ab_v3_lerp(local[i].t, scratch[i].t, u);
        local[i].r = ab_quat_slerp(local[i].r, scratch[i].r, u);
        local[i].s = ab_v3_lerp(local[i].s, scratch[i].s, u);
    }
}
