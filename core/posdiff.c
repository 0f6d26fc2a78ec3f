#include "core/posdiff.h"

#include <string.h>

#include "core/worldpos.h"

bool ab_posdiff_run(const ab_clip *a, const char *path_a, const ab_clip *b, const char *path_b,
                    ab_arena *ar, ab_posdiff *d, ab_err *err)
{
    memset(d, 0, sizeof *d);
    d->frames_a = a->frames;
    d->frames_b = b->frames;
    d->frames_compared = a->frames < b->frames ? a->frames : b->frames;
    d->worst_joint = -1;
    d->worst_frame = -1;
    int na = a->skel.count, nb = b->skel.count;
    d->match_a = ab_arena_array(ar, (size_t)(na > 0 ? na : 1), sizeof *d->match_a);
    d->match_b = ab_arena_array(ar, (size_t)(nb > 0 ? nb : 1), sizeof *d->match_b);
    d->joint_max = ab_arena_array(ar, (size_t)(na > 0 ? na : 1), sizeof *d->joint_max);
    ab_v3 *pa = ab_arena_array(ar, (size_t)(na > 0 ? na : 1), sizeof *pa);
    ab_v3 *pb = ab_arena_array(ar, (size_t)(nb > 0 ? nb : 1), sizeof *pb);
    ab_worldpos wa, wb;
    if (!d->match_a || !d->match_b || !d->joint_max || !pa || !pb)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory comparing clips");
    if (!ab_worldpos_init(&wa, &a->skel, ar, err) || !ab_worldpos_init(&wb, &b->skel, ar, err))
        return false;
    for (int j = 0; j < nb; j++)
        d->match_b[j] = -1;
    for (int i = 0; i < na; i++) {
        int k = ab_skel_find(&b->skel, a->skel.joints[i].name);
        d->match_a[i] = k;
        if (k >= 0) {
            d->match_b[k] = i;
            d->joints_compared++;
        } else {
            d->only_a++;
        }
    }
    for (int j = 0; j < nb; j++)
        d->only_b += d->match_b[j] < 0;
    for (long f = 0; f < d->frames_compared; f++) {
        /* a position past the largest number compares as nothing (NaN) */
        if (!ab_worldpos_frame_checked(&wa, ab_clip_frame(a, f), f, path_a, pa, err) ||
            !ab_worldpos_frame_checked(&wb, ab_clip_frame(b, f), f, path_b, pb, err))
            return false;
        for (int i = 0; i < na; i++) {
            int k = d->match_a[i];
            if (k < 0)
                continue;
            /* hypot: squares of differences past 1e154 overflow where
             * the distance itself does not */
            ab_v3 e = ab_v3_sub(pa[i], pb[k]);
            double dist = hypot(hypot(e.x, e.y), e.z);
            if (dist > d->joint_max[i])
                d->joint_max[i] = dist;
            /* The first pair compared is the worst until a larger one shows. */
            if (d->worst_joint < 0 || dist > d->max) {
                d->max = dist;
                d->worst_joint = i;
                d->worst_frame = f;
            }
        }
    }
    return true;
}

bool ab_posdiff_differs(const ab_posdiff *d, double tol)
{
    return d->max > tol || d->only_a > 0 || d->only_b > 0 || d->frames_a != d->frames_b;
}
