#include "core/timeline.h"

#include <string.h>

#include "core/arena.h"

bool ab_action_validate(const ab_action *act, ab_err *err)
{
    if (!act)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "no action");
    const char *name = act->name ? act->name : "?";
    if (act->nkeys < 1 || !act->keys)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "action '%s' has no keyframes", name);
    if (!(act->blend_in >= 0.0) || !isfinite(act->blend_in))
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "action '%s': blend-in time %g", name,
                          act->blend_in);
    for (int k = 0; k < act->nkeys; k++) {
        if (!act->keys[k].pose)
            return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "action '%s': key %d has no pose",
                              name, k);
        if (!(act->keys[k].time >= 0.0) || !isfinite(act->keys[k].time))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "action '%s': key %d has time %g",
                              name, k, act->keys[k].time);
    }
    return true;
}

static void push_keys(ab_timeline *tl, const ab_action *act);

bool ab_timeline_init(ab_timeline *tl, int njoints, const ab_action *fallback, ab_err *err)
{
    memset(tl, 0, sizeof *tl);
    if (njoints <= 0)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "timeline: %d joints", njoints);
    if (fallback && !ab_action_validate(fallback, err))
        return false;
    tl->njoints = njoints;
    tl->fallback = fallback;
    tl->seg = ab_mem_alloc(sizeof *tl->seg * (size_t)njoints);
    for (int i = 0; i < 2; i++) {
        tl->snap[i] = ab_mem_alloc(sizeof(ab_xform) * (size_t)njoints);
        if (!tl->snap[i] || !tl->seg) {
            ab_timeline_free(tl);
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the timeline");
        }
    }
    /* Room for the fallback and its successor up front, so that advancing
     * (which appends the fallback when the queue runs out) never allocates. */
    tl->cap = 16;
    if (fallback && (size_t)fallback->nkeys + 2 > tl->cap)
        tl->cap = (size_t)fallback->nkeys + 2;
    if (tl->cap > AB_TIMELINE_MAX_ENTRIES) {
        ab_timeline_free(tl);
        return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0, "timeline: fallback has too many keys");
    }
    tl->q = ab_mem_alloc(sizeof *tl->q * tl->cap);
    if (!tl->q) {
        ab_timeline_free(tl);
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the timeline");
    }
    if (fallback)
        push_keys(tl, fallback);
    ab_timeline_advance(tl, 0.0);
    return true;
}

void ab_timeline_free(ab_timeline *tl)
{
    ab_mem_free(tl->q);
    ab_mem_free(tl->snap[0]);
    ab_mem_free(tl->snap[1]);
    ab_mem_free(tl->seg);
    memset(tl, 0, sizeof *tl);
}

/* Room for `extra` more entries at the end; compacts before growing. */
static bool reserve(ab_timeline *tl, size_t extra, ab_err *err)
{
    if (tl->count + extra > AB_TIMELINE_MAX_ENTRIES)
        return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0,
                          "timeline: more than %zu entries queued at once",
                          (size_t)AB_TIMELINE_MAX_ENTRIES);
    if (tl->head + tl->count + extra <= tl->cap)
        return true;
    if (tl->head > 0) {
        memmove(tl->q, tl->q + tl->head, sizeof *tl->q * tl->count);
        tl->head = 0;
    }
    if (tl->count + extra <= tl->cap)
        return true;
    size_t ncap = tl->cap ? tl->cap : 16;
    while (ncap < tl->count + extra)
        ncap *= 2;
    ab_tl_entry *nq = ab_mem_realloc(tl->q, sizeof *nq * ncap);
    if (!nq)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the timeline queue");
    tl->q = nq;
    tl->cap = ncap;
    return true;
}

static ab_tl_entry *entry(const ab_timeline *tl, size_t i) { return &tl->q[tl->head + i]; }

static void push_keys(ab_timeline *tl, const ab_action *act)
{
    for (int k = 0; k < act->nkeys; k++) {
        const ab_key *key = &act->keys[k];
        tl->q[tl->head + tl->count++] =
            (ab_tl_entry){key->pose, key->time, key->ease, act->cancelable, act, k};
    }
}

static double fallback_cycle(const ab_action *fb)
{
    double sum = 0.0;
    for (int k = 0; k < fb->nkeys; k++)
        sum += fb->keys[k].time;
    return sum;
}

/* True when the held entry should stay: appending the fallback would only
 * repeat it. */
static bool holds(const ab_timeline *tl, const ab_tl_entry *e)
{
    const ab_action *fb = tl->fallback;
    if (!fb)
        return true;
    if (e->action != fb || e->key != fb->nkeys - 1)
        return false;
    return fb->nkeys == 1 || fallback_cycle(fb) < AB_TIMELINE_MIN_CYCLE;
}

/* Prepares the interpolation of the current blend once, for every sample
 * until the next arrival or play. */
static void prepare_blend(ab_timeline *tl)
{
    if (tl->count < 2)
        return;
    const ab_xform *from = entry(tl, 0)->pose, *to = entry(tl, 1)->pose;
    if (tl->seg_ok && tl->seg_from == from && tl->seg_to == to)
        return;
    ab_interp_prepare(tl->njoints, from, to, tl->seg);
    tl->seg_from = from;
    tl->seg_to = to;
    tl->seg_ok = true;
}

static void settle_queue(ab_timeline *tl);

/* Pops every entry whose blend is complete; appends the fallback when the
 * queue runs out. */
static void settle(ab_timeline *tl)
{
    settle_queue(tl);
    prepare_blend(tl);
}

static void settle_queue(ab_timeline *tl)
{
    for (;;) {
        if (tl->count == 0)
            return; /* only without a fallback, before anything was played */
        ab_tl_entry *from = entry(tl, 0);
        if (tl->count == 1) {
            if (holds(tl, from) || !reserve(tl, (size_t)tl->fallback->nkeys, NULL)) {
                tl->elapsed = 0.0;
                return;
            }
            push_keys(tl, tl->fallback);
            continue;
        }
        if (from->time >= AB_TIMELINE_EPS && tl->elapsed < from->time - AB_TIMELINE_EPS)
            return;
        tl->elapsed -= from->time;
        if (!(tl->elapsed > 0.0))
            tl->elapsed = 0.0;
        tl->head++;
        tl->count--;
        if (tl->count == 0)
            tl->head = 0;
    }
}

void ab_timeline_advance(ab_timeline *tl, double dt)
{
    if (dt > 0.0 && isfinite(dt))
        tl->elapsed += dt;
    settle(tl);
}

static double blend_factor(const ab_timeline *tl, double *u_out)
{
    const ab_tl_entry *from = entry(tl, 0);
    double u = from->time > 0.0 ? tl->elapsed / from->time : 1.0;
    if (u > 1.0)
        u = 1.0;
    if (!(u > 0.0))
        u = 0.0;
    if (u_out)
        *u_out = u;
    return ab_ease_eval(&from->ease, u);
}

void ab_timeline_sample(const ab_timeline *tl, ab_xform *local)
{
    int n = tl->njoints;
    if (tl->count == 0) {
        for (int i = 0; i < n; i++)
            local[i] = ab_xform_identity();
        return;
    }
    const ab_tl_entry *from = entry(tl, 0);
    if (tl->count == 1 || tl->elapsed == 0.0) {
        if (local != from->pose)
            memcpy(local, from->pose, sizeof *local * (size_t)n);
        return;
    }
    const ab_xform *to = entry(tl, 1)->pose;
    double f = blend_factor(tl, NULL);
    if (tl->seg_ok && tl->seg_from == from->pose && tl->seg_to == to)
        ab_interp_prepared(n, from->pose, to, tl->seg, f, local);
    else
        ab_interp_pose(n, from->pose, to, f, local);
}

void ab_timeline_status(const ab_timeline *tl, ab_tl_status *st)
{
    memset(st, 0, sizeof *st);
    st->queued = tl->count;
    if (tl->count == 0)
        return;
    st->from = entry(tl, 0);
    if (tl->count > 1) {
        st->to = entry(tl, 1);
        st->f = blend_factor(tl, &st->u);
    }
}

bool ab_timeline_play(ab_timeline *tl, const ab_action *act, ab_err *err)
{
    if (!ab_action_validate(act, err))
        return false;
    /* The last upcoming entry that may not be interrupted. */
    size_t keep = 0;
    for (size_t i = tl->count; i-- > 1;) {
        if (!entry(tl, i)->cancelable) {
            keep = i;
            break;
        }
    }
    if (keep > 0) {
        size_t dropped = tl->count - (keep + 1);
        tl->count -= dropped;
        if (!reserve(tl, (size_t)act->nkeys, err)) {
            tl->count += dropped; /* nothing was overwritten yet */
            return false;
        }
        push_keys(tl, act);
    } else if (tl->count == 0) {
        /* Nothing to snapshot (no fallback and nothing played yet). */
        if (!reserve(tl, (size_t)act->nkeys, err))
            return false;
        push_keys(tl, act);
        tl->elapsed = 0.0;
    } else {
        if ((size_t)act->nkeys + 1 > AB_TIMELINE_MAX_ENTRIES)
            return reserve(tl, (size_t)act->nkeys + 1 + tl->count, err);
        /* Snapshot into the buffer the queue does not use. */
        ab_xform *snap = tl->snap[tl->snap_next];
        ab_timeline_sample(tl, snap);
        size_t saved_head = tl->head, saved_count = tl->count;
        tl->head = 0;
        tl->count = 0;
        if (!reserve(tl, (size_t)act->nkeys + 1, err)) {
            tl->head = saved_head;
            tl->count = saved_count;
            return false;
        }
        tl->snap_next ^= 1;
        tl->q[tl->count++] =
            (ab_tl_entry){snap, act->blend_in, act->blend_ease, act->cancelable, act, -1};
        push_keys(tl, act);
        tl->elapsed = 0.0;
    }
    tl->plays++;
    tl->seg_ok = false; /* a snapshot buffer may have new contents */
    settle(tl);
    return true;
}
