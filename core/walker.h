/* The walker: follows a scene's script with the character controller.
 *
 * Each tick it picks the desired horizontal velocity and heading from the
 * running script step, eases speed (acceleration limit) and heading (turn
 * rate limit) toward them, and moves the physics capsule one fixed step.
 * Walk and Run head for their point and hand over to the next step on
 * arrival without stopping when that step moves too; otherwise they brake
 * so as to stop on the point. Stop brakes to rest, Wait stands, Turn turns
 * in place, Jump takes off and waits for the landing, Play waits for the
 * action's whole length (blend in plus every key's time).
 *
 * It depends only on the script, the scene and the controller, never on
 * the pose, so running it alone counts the frames of a bake exactly. */
#ifndef AB_WALKER_H
#define AB_WALKER_H

#include "core/physics.h"
#include "core/scene.h"
#include "core/timeline.h"

/* Events of one tick, for the gait. */
typedef struct ab_walker_events {
    const ab_action *play;  /* an action to start now, or NULL */
    bool jumped;            /* took off this tick */
    bool landed;            /* touched down this tick */
    double impact_speed;    /* when landed */
    double fall_height;     /* when landed: top of the fall minus the landing height */
} ab_walker_events;

typedef struct ab_walker {
    const ab_scene *scene;
    ab_phys_character *ctl;
    ab_phys_character_state st;
    ab_v3 up;
    double height;          /* character height, scene units */
    double accel;           /* speed change limit, units/s^2 */
    double turn_rate;       /* rad/s */
    double dt;
    int step;               /* running step; nsteps when done */
    double step_elapsed;
    double heading, speed;
    double top;             /* highest up coordinate of the current fall */
    double stall_time;      /* seconds without progress toward the point */
    double best_dist;
    const ab_action *const *play_actions; /* per step: the action Play names */
    bool airborne_seen;
    int stalled_steps;      /* steps given up because the way was blocked */
    double walk_speed, run_speed; /* for steps without speed= */
    ab_v3 carry;            /* a velocity added to the step's (a clip's travel), scene space */
} ab_walker;

/* The controller capsule for a character of `height`. */
ab_phys_character_desc ab_walker_capsule(const ab_scene *scene, double height);

/* play_actions: per script step, the action a Play step names (others
 * NULL); the caller resolved the names. */
bool ab_walker_init(ab_walker *w, const ab_scene *scene, ab_phys_world *world, double height,
                    const ab_action *const *play_actions, ab_err *err);
/* True once every step has finished. */
static inline bool ab_walker_done(const ab_walker *w) { return w->step >= w->scene->nsteps; }
bool ab_walker_tick(ab_walker *w, ab_phys_world *world, ab_walker_events *ev, ab_err *err);
/* Seconds an action takes from play until it has blended out. */
double ab_walker_action_seconds(const ab_action *a);

#endif
