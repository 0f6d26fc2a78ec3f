/* The action timeline: a queue of poses blended one into the next.
 *
 * Each queued entry holds a pose, the time to blend from it to the next
 * entry and the easing of that blend. The timeline interpolates between its
 * first entry (the one reached last, "from") and the second ("to"):
 *   u = elapsed / from.time,  f = ease(u),  pose = interp(from, to, f).
 * Rules (the reference engine's, minus its bugs):
 *   - Playing an action when every upcoming entry (all but "from") is
 *     cancelable clears the queue, pushes a snapshot of the current
 *     interpolated pose whose time is the action's blend_in
 *     (interpolation_duration) eased by its blend_ease, then the action's
 *     keys.
 *   - If an upcoming entry is not cancelable, only the cancelable entries
 *     after the last non-cancelable one are dropped and the keys are
 *     appended: an action that may not be interrupted runs to its last key,
 *     then blends into the new one with that key's time.
 *   - When the last entry is reached and nothing follows (the queue runs
 *     empty), the fallback action (the character's stand pose) is appended
 *     after it, so the character blends into standing with that entry's
 *     time. A fallback that has reached its own last key and would only
 *     repeat it (one key, or keys whose times sum to under
 *     AB_TIMELINE_MIN_CYCLE) holds it; a fallback with more keys loops. A
 *     new timeline starts on the fallback's first key. Without a fallback
 *     the last entry is held.
 *   - Entries whose time is zero (under AB_TIMELINE_EPS) are passed
 *     through in the same step, so a zero blend_in jumps straight to the
 *     first key.
 *   - Time advances only through ab_timeline_advance (fixed steps chosen by
 *     the caller; no clock), time left over after an arrival carries into
 *     the next blend, and an arrival within AB_TIMELINE_EPS of the entry's
 *     time counts as exact: the sample is then the key's pose bit for bit.
 * Same calls, same results: the timeline is deterministic. Memory: the
 * queue grows only when play appends (its capacity is the most entries
 * ever queued at once); advancing and sampling never allocate. */
#ifndef AB_TIMELINE_H
#define AB_TIMELINE_H

#include <stddef.h>

#include "core/err.h"
#include "core/interp.h"

/* Seconds: arrivals this close count as exact; shorter times count as 0. */
#define AB_TIMELINE_EPS 1e-9
/* Seconds: a fallback loop shorter than this holds instead of looping. */
#define AB_TIMELINE_MIN_CYCLE 1e-6
/* Most entries queued at once. Default: 1 << 22 */
#define AB_TIMELINE_MAX_ENTRIES ((size_t)1 << 22)

/* One key of an action. */
typedef struct ab_key {
    const ab_xform *pose; /* njoints local transforms; must outlive the timeline */
    double time;          /* seconds to blend from this key to the next entry, >= 0 */
    ab_ease ease;         /* easing of that blend */
    const char *label;    /* for traces (the pose file's name); may be NULL */
    /* A clip's root travel at this key across the up axis since its first
     * frame, character space (the pose keeps the first frame's place): the
     * bake carries the character along it. Zero elsewhere; the timeline
     * does not read it. */
    ab_v3 travel;
} ab_key;

typedef struct ab_action {
    const char *name;
    bool cancelable;      /* Default: false */
    double blend_in;      /* seconds from the snapshot to the first key. Default: 0.3 */
    ab_ease blend_ease;   /* easing of the blend in. Default: cosine */
    int nkeys;            /* >= 1 */
    const ab_key *keys;
} ab_action;

typedef struct ab_tl_entry {
    const ab_xform *pose;
    double time;
    ab_ease ease;
    bool cancelable;
    const ab_action *action; /* the action it came from */
    int key;                 /* key index in the action, -1 for a snapshot */
} ab_tl_entry;

typedef struct ab_timeline {
    int njoints;
    const ab_action *fallback;
    ab_tl_entry *q;          /* entries q[head .. head+count-1] */
    size_t head, count, cap;
    double elapsed;          /* seconds since "from" was reached */
    ab_xform *snap[2];       /* snapshot buffers: the queue refers to at most one */
    int snap_next;
    ab_interp_seg *seg;      /* the current blend, prepared (njoints) */
    const ab_xform *seg_from, *seg_to;
    bool seg_ok;
    long plays;              /* actions played so far */
} ab_timeline;

/* What the timeline is doing, for traces. */
typedef struct ab_tl_status {
    const ab_tl_entry *from; /* never NULL after init */
    const ab_tl_entry *to;   /* NULL while holding */
    double u;                /* normalised time in the current blend */
    double f;                /* eased factor */
    size_t queued;           /* entries in the queue, from included */
} ab_tl_status;

/* fallback may be NULL. AB_E_RANGE for njoints <= 0, AB_E_NOMEM. */
bool ab_timeline_init(ab_timeline *tl, int njoints, const ab_action *fallback, ab_err *err);
void ab_timeline_free(ab_timeline *tl);
/* Checks an action: at least one key, poses present, finite times >= 0. */
bool ab_action_validate(const ab_action *act, ab_err *err);
/* Queues an action by the rules above. Fails (and changes nothing) on an
 * invalid action, AB_E_LIMIT past AB_TIMELINE_MAX_ENTRIES, or AB_E_NOMEM. */
bool ab_timeline_play(ab_timeline *tl, const ab_action *act, ab_err *err);
/* Moves time on by dt seconds (dt < 0 or NaN counts as 0). */
void ab_timeline_advance(ab_timeline *tl, double dt);
/* The current local pose (njoints transforms). */
void ab_timeline_sample(const ab_timeline *tl, ab_xform *local);
void ab_timeline_status(const ab_timeline *tl, ab_tl_status *st);

#endif
