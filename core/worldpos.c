#include "core/worldpos.h"

bool ab_worldpos_init(ab_worldpos *w, const ab_skel *s, ab_arena *a, ab_err *err)
{
    size_t n = (size_t)(s->count > 0 ? s->count : 1);
    w->skel = s;
    w->local = ab_arena_array(a, n, sizeof *w->local);
    w->model = ab_arena_array(a, n, sizeof *w->model);
    if (!w->local || !w->model)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for joint transforms");
    return true;
}

void ab_worldpos_frame(ab_worldpos *w, const double *values, ab_v3 *pos)
{
    ab_pose_from_channels(w->skel, values, w->local);
    ab_pose_to_model(w->skel, w->local, NULL, w->model);
    for (int i = 0; i < w->skel->count; i++)
        pos[i] = w->model[i].t;
}

bool ab_worldpos_frame_checked(ab_worldpos *w, const double *values, long frame, const char *path,
                               ab_v3 *pos, ab_err *err)
{
    ab_worldpos_frame(w, values, pos);
    for (int i = 0; i < w->skel->count; i++)
        if (!ab_v3_finite(pos[i]))
            return ab_err_set(err, AB_E_RANGE, path, 0, 0,
                              "frame %ld: the position of '%s' is past the largest number (its "
                              "OFFSETs and position channels add up too far)",
                              frame, w->skel->joints[i].name);
    return true;
}

bool ab_worldpos_extent(const ab_clip *c, const char *path, ab_arena *a, ab_v3 *lo, ab_v3 *hi,
                        ab_err *err)
{
    ab_worldpos w;
    ab_arena_mark m = ab_arena_save(a);
    if (!ab_worldpos_init(&w, &c->skel, a, err))
        return false;
    ab_v3 *pos = ab_arena_array(a, (size_t)(c->skel.count > 0 ? c->skel.count : 1), sizeof *pos);
    if (!pos) {
        ab_arena_restore(a, m);
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for joint positions");
    }
    *lo = ab_v3_make(HUGE_VAL, HUGE_VAL, HUGE_VAL);
    *hi = ab_v3_make(-HUGE_VAL, -HUGE_VAL, -HUGE_VAL);
    for (long f = 0; f < c->frames; f++) {
        if (!ab_worldpos_frame_checked(&w, ab_clip_frame(c, f), f, path, pos, err)) {
            ab_arena_restore(a, m);
            return false;
        }
        for (int i = 0; i < c->skel.count; i++) {
            ab_v3 p = pos[i];
            lo->x = fmin(lo->x, p.x);
            lo->y = fmin(lo->y, p.y);
            lo->z = fmin(lo->z, p.z);
            hi->x = fmax(hi->x, p.x);
            hi->y = fmax(hi->y, p.y);
            hi->z = fmax(hi->z, p.z);
        }
    }
    if (c->frames <= 0 || c->skel.count <= 0)
        *lo = *hi = ab_v3_make(0, 0, 0);
    ab_arena_restore(a, m);
    return true;
}
