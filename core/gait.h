/* The gait: the base pose of every physics tick before procedural corrections.
 *
 *   timeline pose   the character's actions (stand when idle, Play, jump,
 *                   land), through the action timeline;
 *   cycle pose      the walk/run cycle: two keys (right foot forward, left
 *                   foot forward), each the walk pose blended toward the run
 *                   pose by the run factor, cosine-eased from one key to the
 *                   other; the phase advances by one key per step;
 *   landing crouch  on touch-down at fall speed v, factor = v * landing_scale
 *                   (at most 1); below landing_min nothing happens, else the
 *                   crouch pose (crouch_high blended toward crouch_low by the
 *                   factor) comes in over 0.06 s and eases out over
 *                   0.25 + 0.35 factor seconds, and the land action plays.
 * base = lerp(timeline, cycle, cycle weight), then lerp(base, crouch, crouch
 * weight). The cycle weight follows the speed (full from 0.15 H/s), the run
 * factor is smoothed; every weight moves smoothly (no pops).
 *
 * The cycle follows the ground speed, so that a planted foot stays where it
 * came down instead of sliding (or being let go) because the animation
 * covers less ground than the body. The stride of a pair of keys is how
 * far a foot moves back under the body in one step: its ankle, along the
 * facing direction, from the key with it forward to the other (both feet's
 * mean). The walk and the run each cover their own speed, stride over step
 * time (step_time, step_time_run); the run factor is clamp((v - walk's) /
 * (run's - walk's)), and a step lasts the stride of the keys as blended
 * over the speed v, so that one stride is what the body travels while the
 * foot is down. The legs keep to sensible rates: no slower than RATE_MIN
 * and no faster than RATE_MAX times the blend's own rate (1 / its step
 * time, step_time toward step_time_run by the run factor), and at rest they
 * stop where the body does. Slower (a start or a stop) the planted foot
 * holds through a shorter step; faster than
 * the run's own speed allows, the stride lengthens instead: the planted
 * foot holds while the leg reaches it, and lets go when it cannot
 * (core/reach.h). A character without usable strides (keys that do not
 * step) blends by walk_speed and run_speed and keeps its step times.
 *
 * Walking a foot is on the ground through its whole step; running, only
 * through the middle RUN_CONTACT of it (toward it as the run factor grows),
 * with a flight between the steps. A walk starts in the middle of the
 * right foot's step, both feet under the body as they stand (starting at
 * its key, the right foot was a step behind where the cycle put it, and
 * the leg lost it at once). */
#ifndef AB_GAIT_H
#define AB_GAIT_H

#include "core/bake.h"

/* The cycle's rate against the blend's own (1 / its step time): the legs
 * go no slower than RATE_MIN and no faster than RATE_MAX times it. */
#define AB_GAIT_RATE_MIN 0.5
#define AB_GAIT_RATE_MAX 1.4
/* The part of a step the stance foot is on the ground when running (all
 * of it walking, in between as the run factor). */
#define AB_GAIT_RUN_CONTACT 0.6
/* ab_gait_stance in a run's flight: neither foot on the ground. */
#define AB_GAIT_FLIGHT (-2)

typedef struct ab_gait {
    const ab_bake_character *ch;
    const ab_bake_features *f;
    int n;
    double height;
    ab_timeline tl;
    double phase;          /* [0, 2): 0..1 right foot planted, 1..2 left */
    double run_factor;     /* smoothed */
    double cycle_weight;   /* smoothed */
    double crouch;         /* current crouch weight */
    double crouch_factor;  /* of the running crouch */
    double crouch_t;       /* seconds since the landing; < 0 when none runs */
    double landing_factor; /* of the last landing */
    double fall_height;
    /* The cycle's strides and speeds (scene units; see above). */
    int foot[2];              /* L_FOOT, R_FOOT; -1 when missing */
    double scale;             /* scene units per character unit */
    double walk_stride, run_stride;
    double walk_natural, run_natural; /* the speeds each covers at its own step time */
    double stride;            /* of the keys as blended at the last update */
    double step_rate;         /* steps per second at the last update */
    ab_xform *key[2], *cycle, *crouch_pose, *tl_pose, *fk[2];
    /* The land action as a landing plays it: blending in over at least the
     * smoothing time (the reference's blends in over 0 s, a snap of the hips
     * into its first key as the feet touch down) */
    ab_action land;
} ab_gait;

/* scene_root: C, character space -> scene space (ab_bake_scene_root); its
 * scale brings the cycle's strides into scene units. */
bool ab_gait_init(ab_gait *g, const ab_bake_character *ch, const ab_bake_features *f,
                  const ab_xform *scene_root, double height, ab_arena *a, ab_err *err);
void ab_gait_free(ab_gait *g);
/* Starts an action by name (Play), or the jump / land actions. */
bool ab_gait_play(ab_gait *g, const ab_action *act, ab_err *err);
/* Where the clip playing has travelled (ab_key.travel: between its keys
 * as the timeline blends them, its last key's while it blends out) and
 * which action it is; false when no clip plays (a blend in, keyframe
 * actions). */
bool ab_gait_travel(const ab_gait *g, ab_v3 *travel, const ab_action **act);
/* A touch-down at `impact_speed` after a fall of `fall_height`. */
bool ab_gait_landed(ab_gait *g, double impact_speed, double fall_height, ab_err *err);
/* Advances by dt at horizontal speed `speed` and writes the base pose. The
 * bake passes one physics tick: the smoothing is exact only for a target
 * that holds over dt, and the phase, the crouch's clock and the timeline
 * must see the walker's speed and events when they happen, so a longer dt
 * (an output frame's) would make the motion depend on the output rate. */
void ab_gait_update(ab_gait *g, double speed, double dt, ab_xform *out);
/* Which foot carries the weight: AB_BAKE_LEFT / AB_BAKE_RIGHT while the
 * cycle leads (weight over one half), -1 for both (standing), and
 * AB_GAIT_FLIGHT for neither (between a run's steps). */
int ab_gait_stance(const ab_gait *g);
/* Progress of the current step, 0..1 (the swing foot's progress). */
double ab_gait_step_progress(const ab_gait *g);
/* The part of its step a foot is on the ground: 1 walking, RUN_CONTACT in
 * a full run, in between as the run factor. */
double ab_gait_contact(const ab_gait *g);
/* Seconds until foot `side` (AB_BAKE_LEFT / AB_BAKE_RIGHT) comes down at
 * the current step rate: 0 while it is on the ground (ab_gait_stance is it
 * or both), INFINITY when the legs stand still. */
double ab_gait_until_down(const ab_gait *g, int side);
/* How far foot `side` is through its swing, 0..1, from where it lifted off
 * to where it comes down (walking, the other foot's step; running, 1.4
 * steps, from the end of its own step's contact to the start of the next
 * one's); 0 on the ground. */
double ab_gait_swing(const ab_gait *g, int side);

/* Within this (relative to the target, at least 1) a smoothed value has
 * arrived and takes the target exactly. */
#define AB_GAIT_ARRIVED 1e-12

/* Exponential approach of x to target with time constant tau (tau <= 0:
 * jump). Every procedural weight moves this way. `size` is what x is
 * measured against: 1 for a weight, the character's height for a length
 * (so that a length arrives alike in every scene unit). */
static inline double ab_smooth(double x, double target, double dt, double tau, double size)
{
    if (!(tau > 0))
        return target;
    x += (target - x) * (1.0 - exp(-dt / tau));
    /* it arrives: an exponential never would, and went on into subnormals */
    return fabs(target - x) <= AB_GAIT_ARRIVED * fmax(size, fabs(target)) ? target : x;
}

/* x follows target as a critically damped spring (*v its rate): it sets
 * off with the speed it had, not with a jump of speed as ab_smooth does, so
 * what it drives does not jerk when the target leaps. Exact over dt for a
 * target that holds; about as quick as ab_smooth with the same tau (95% of
 * a step in 3 tau). tau <= 0: jump. size: as for ab_smooth. */
static inline double ab_follow(double *x, double *v, double target, double dt, double tau,
                               double size)
{
    if (!(tau > 0)) {
        *v = 0;
        return *x = target;
    }
    double w = 1.58 / tau, e = *x - target, k = *v + w * e, decay = exp(-w * dt);
    *x = target + (e + k * dt) * decay;
    *v = (*v - w * k * dt) * decay;
    double near = AB_GAIT_ARRIVED * fmax(size, fabs(target));
    if (fabs(*x - target) <= near && fabs(*v) * tau <= near) {
        *x = target; /* arrived (see ab_smooth) */
        *v = 0;
    }
    return *x;
}

/* A weight that moves toward `target` (0 or 1) at 1/duration per second
 * along a linear ramp (*lin holds its place), eased by smoothstep so that
 * it leaves and arrives with zero speed: what it blends starts and stops
 * moving gently, where an exponential approach would take its largest
 * step first (a pop when it blends a large offset). duration <= 0: jump. */
static inline double ab_ramp(double *lin, double target, double dt, double duration)
{
    double step = duration > 0 ? dt / duration : 1.0;
    *lin = target > *lin ? fmin(target, *lin + step) : fmax(target, *lin - step);
    double x = *lin;
    return x * x * (3.0 - 2.0 * x);
}

#endif
