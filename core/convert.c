#include "core/convert.h"

#include <string.h>

bool ab_convert_validate(const ab_clip *in, const ab_convert_opts *o, ab_err *err)
{
    if (in->frames < 1 || !(in->frame_time > 0) || !isfinite(in->frame_time))
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "the clip has no frames to convert");
    if (o->frames) {
        if (o->nframes < 1)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "the frame selection is empty");
        long step = o->nframes > 1 ? o->frames[1] - o->frames[0] : 1;
        if (step < 1)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "the frame selection must be increasing (a slice a:b or a:b:step)");
        for (long i = 0; i < o->nframes; i++) {
            if (o->frames[i] < 0 || o->frames[i] >= in->frames)
                return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                                  "frame %ld is outside the clip (%ld frames)", o->frames[i],
                                  in->frames);
            if (i > 0 && o->frames[i] - o->frames[i - 1] != step)
                return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                                  "the frame selection must be evenly spaced (a slice a:b or a:b:step)");
        }
    }
    if (o->scale != 0 && !(o->scale > 0 && isfinite(o->scale)))
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "scale must be positive and finite");
    if (o->resample && (o->fps.num <= 0 || o->fps.den <= 0))
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "the frame rate must be positive");
    if (o->reorder && (unsigned)o->order >= AB_ORDER_COUNT)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "unknown rotation order");
    if ((unsigned)o->axes > AB_AXES_Y2Z || (unsigned)o->layout > AB_LAYOUT_ALL)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "unknown axes or channel layout");
    return true;
}

/* Inserts channel ch at index at of list (n entries, room for one more). */
static void insert_channel(uint8_t *list, int *n, int at, uint8_t ch)
{
    memmove(list + at + 1, list + at, (size_t)(*n - at));
    list[at] = ch;
    (*n)++;
}

/* Index just past the last channel of list that is a position (rotation),
 * or -1 when there is none. */
static int after_last(const uint8_t *list, int n, bool rotation)
{
    int at = -1;
    for (int i = 0; i < n; i++)
        if ((list[i] >= AB_CH_XROT) == rotation)
            at = i + 1;
    return at;
}

/* The output channel list of joint j (see the header for the rules): its
 * own list in its own sequence, positions dropped or completed, rotation
 * channels added next to its own, and the rotation slots taking the output
 * order's axes in turn. */
static void out_channels(const ab_joint *j, const ab_convert_opts *o, uint8_t chan[6],
                         uint8_t *nchan)
{
    int npos = 0, nrot = 0;
    bool has[6] = {false};
    for (int c = 0; c < j->nchan; c++) {
        has[j->chan[c]] = true;
        if (j->chan[c] <= AB_CH_ZPOS)
            npos++;
        else
            nrot++;
    }
    bool recompute = o->reorder || o->resample || o->axes != AB_AXES_KEEP;
    int want_pos, want_rot;
    switch (o->layout) {
    case AB_LAYOUT_ROOT_ONLY:
        want_pos = j->parent < 0 ? 3 : 0;
        want_rot = 3;
        break;
    case AB_LAYOUT_ALL:
        want_pos = want_rot = 3;
        break;
    default:
        /* Readers disagree on a joint with one or two position channels
         * (anim-bake-formats(5)); with all three they agree. */
        want_pos = npos > 0 ? 3 : 0;
        want_rot = nrot > 0 && nrot < 3 && recompute ? 3 : nrot;
        break;
    }
    uint8_t list[6];
    int n = 0;
    for (int c = 0; c < j->nchan; c++)
        if (want_pos > 0 || j->chan[c] >= AB_CH_XROT)
            list[n++] = j->chan[c];
    if (want_pos == 3 && npos < 3) {
        int at = npos > 0 ? after_last(list, n, false) : 0;
        for (int a = 0; a < 3; a++)
            if (!has[AB_CH_XPOS + a])
                insert_channel(list, &n, at++, (uint8_t)(AB_CH_XPOS + a));
    }
    if (want_rot > nrot) {
        int at = nrot > 0 ? after_last(list, n, true) : n;
        for (int k = nrot; k < want_rot; k++)
            insert_channel(list, &n, at++, AB_CH_XROT);
    }
    if (want_rot == 3) {
        ab_order ord = o->reorder ? o->order : ab_joint_order(j, AB_ORDER_ZYX);
        int k = 0;
        for (int i = 0; i < n; i++)
            if (list[i] >= AB_CH_XROT)
                list[i] = (uint8_t)(AB_CH_XROT + ab_order_axis(ord, k++));
    }
    memcpy(chan, list, (size_t)n);
    *nchan = (uint8_t)n;
}

/* The rotation channels of a joint, in its sequence: their count, and each
 * one's index in the joint's channel list. */
static int rotation_slots(const ab_joint *j, int slot[3])
{
    int n = 0;
    for (int c = 0; c < j->nchan && n < 3; c++)
        if (j->chan[c] >= AB_CH_XROT)
            slot[n++] = c;
    return n;
}

/* Whether output joint oj writes the rotation channels of input joint j,
 * axis for axis in the same sequence, so their values may be copied. */
static bool same_rotations(const ab_joint *j, const ab_joint *oj)
{
    int a[3], b[3];
    int n = rotation_slots(j, a);
    if (rotation_slots(oj, b) != n)
        return false;
    for (int k = 0; k < n; k++)
        if (j->chan[a[k]] != oj->chan[b[k]])
            return false;
    return true;
}

/* The trimmed source: a view when the step is 1, else a copy. */
static bool trim(ab_convert *c, const ab_clip *in, const ab_convert_opts *o, ab_arena *a,
                 long *step, ab_err *err)
{
    c->src = *in;
    *step = 1;
    if (!o->frames)
        return true;
    *step = o->nframes > 1 ? o->frames[1] - o->frames[0] : o->step > 1 ? o->step : 1;
    c->src.frames = o->nframes;
    c->src.declared_frames = o->nframes;
    c->src.frame_time = ab_frame_time_stepped(in->frame_time, *step);
    if (*step == 1) {
        c->src.values = ab_clip_frame(in, o->frames[0]);
        return true;
    }
    size_t nch = (size_t)in->skel.nchannels;
    double *v = ab_arena_array(a, (size_t)o->nframes * (nch ? nch : 1), sizeof *v);
    if (!v)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory trimming the clip");
    for (long i = 0; i < o->nframes; i++)
        memcpy(v + (size_t)i * nch, ab_clip_frame(in, o->frames[i]), nch * sizeof *v);
    c->src.values = v;
    return true;
}

/* The local pose of output frame k before channel encoding. Returns whether
 * it falls exactly on source frame *f. */
static bool pose_at(ab_convert *c, long k, long *f)
{
    double u = 0;
    if (c->opts.resample)
        ab_resample_at(&c->plan, k, f, &u);
    else
        *f = k;
    if (u == 0)
        ab_pose_from_channels(&c->src.skel, ab_clip_frame(&c->src, *f), c->local);
    else
        ab_clip_sample(&c->src, ((double)*f + u) * c->src.frame_time, c->local, c->scratch);
    int n = c->src.skel.count;
    ab_axes_apply(c->opts.axes, c->local, n);
    for (int i = 0; i < n; i++)
        c->local[i].t = ab_v3_scale(c->local[i].t, c->opts.scale);
    return u == 0;
}

/* Root-only drops position channels of other joints: their first output
 * translation becomes the OFFSET; warn when the source values move. */
static void fold_positions(ab_convert *c, const char *path, ab_err *err)
{
    const ab_skel *in = &c->src.skel;
    long f0;
    pose_at(c, 0, &f0);
    for (int i = 0; i < in->count; i++) {
        const ab_joint *j = &in->joints[i];
        if (j->parent < 0 || !ab_joint_has_pos(j))
            continue;
        c->skel.joints[i].offset = c->local[i].t;
        double dev = 0;
        const double *first = ab_clip_frame(&c->src, 0) + j->first_chan;
        for (long f = 1; f < c->src.frames; f++) {
            const double *v = ab_clip_frame(&c->src, f) + j->first_chan;
            for (int ch = 0; ch < j->nchan; ch++)
                if (j->chan[ch] <= AB_CH_ZPOS && fabs(v[ch] - first[ch]) > dev)
                    dev = fabs(v[ch] - first[ch]);
        }
        dev *= c->opts.scale;
        if (dev > AB_CONVERT_POS_TOL)
            ab_warn(err, path, 0, 0,
                    "joint '%s': its position channels vary by up to %g; --channels root-only "
                    "keeps the first frame's value as its OFFSET, so the motion changes",
                    j->name, dev);
    }
}

bool ab_convert_begin(ab_convert *c, const ab_clip *in, const ab_convert_opts *o, ab_arena *a,
                      ab_err *err)
{
    memset(c, 0, sizeof *c);
    if (!ab_convert_validate(in, o, err))
        return false;
    c->opts = *o;
    if (c->opts.scale == 0)
        c->opts.scale = 1.0;
    c->in = in;
    long step;
    if (!trim(c, in, o, a, &step, err))
        return false;
    if (o->resample) {
        ab_rate src_rate;
        bool known = ab_rate_from_frame_time(in->frame_time, &src_rate);
        if (known && __builtin_mul_overflow(src_rate.den, step, &src_rate.den))
            known = false;
        if (!ab_resample_plan(&c->plan, c->src.frames, c->src.frame_time,
                              known ? &src_rate : NULL, o->fps, err))
            return false;
        c->frames = c->plan.frames;
        c->frame_time = c->plan.frame_time;
    } else {
        c->frames = c->src.frames;
        c->frame_time = c->src.frame_time;
    }

    const ab_skel *s = &in->skel;
    size_t n = (size_t)(s->count > 0 ? s->count : 1);
    if (!ab_skel_copy(a, s, &c->skel, err))
        return false;
    c->local = ab_arena_array(a, n, sizeof *c->local);
    c->scratch = ab_arena_array(a, n, sizeof *c->scratch);
    c->copy_rot = ab_arena_array(a, n, sizeof *c->copy_rot);
    if (!c->local || !c->scratch || !c->copy_rot)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory converting the clip");
    for (int i = 0; i < s->count; i++) {
        const ab_joint *j = &s->joints[i];
        ab_joint *oj = &c->skel.joints[i];
        oj->offset = ab_v3_scale(ab_axes_vec(o->axes, j->offset), c->opts.scale);
        if (j->end_site) {
            oj->nchan = 0;
            c->copy_rot[i] = false;
            continue;
        }
        out_channels(j, o, oj->chan, &oj->nchan);
        c->copy_rot[i] = o->axes == AB_AXES_KEEP && same_rotations(j, oj);
    }
    /* Copied angles keep the file's Euler branch only when every output
     * frame is a copy; among recomputed frames they must follow the
     * continuity rule too. */
    c->copies_only = !o->resample || ab_resample_on_source_frames(&c->plan);
    ab_skel_index_channels(&c->skel);
    c->prev = ab_arena_array(a, (size_t)(c->skel.nchannels > 0 ? c->skel.nchannels : 1),
                             sizeof *c->prev);
    if (!c->prev)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory converting the clip");
    if (o->layout == AB_LAYOUT_ROOT_ONLY)
        fold_positions(c, o->path, err);
    return true;
}

/* Joint i's rotation values on an output frame that falls on source frame
 * values src: the source's own, moved to the equivalent triple nearest to
 * the previous output frame's unless every frame is a copy. */
static void copy_rotations(ab_convert *c, int i, const double *src, double *values)
{
    const ab_joint *j = &c->src.skel.joints[i], *oj = &c->skel.joints[i];
    int a[3], b[3];
    int n = rotation_slots(j, a);
    if (rotation_slots(oj, b) != n) /* same_rotations said they match */
        return;
    double deg[3];
    for (int k = 0; k < n; k++)
        deg[k] = src[j->first_chan + a[k]];
    if (n == 3 && c->have_prev && !c->copies_only) {
        double prev[3];
        for (int k = 0; k < 3; k++)
            prev[k] = c->prev[oj->first_chan + b[k]];
        ab_euler_nearest(deg, prev, deg);
    }
    for (int k = 0; k < n; k++)
        values[oj->first_chan + b[k]] = deg[k];
}

bool ab_convert_frame(ab_convert *c, double *values, ab_err *err)
{
    if (c->next >= c->frames)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "all %ld output frames were already made",
                          c->frames);
    long f;
    bool exact = pose_at(c, c->next++, &f);
    ab_pose_to_channels(&c->skel, c->local, c->have_prev ? c->prev : NULL, values);
    if (exact) {
        const double *src = ab_clip_frame(&c->src, f);
        for (int i = 0; i < c->skel.count; i++)
            if (c->copy_rot[i])
                copy_rotations(c, i, src, values);
    }
    memcpy(c->prev, values, (size_t)c->skel.nchannels * sizeof *values);
    c->have_prev = true;
    return true;
}
