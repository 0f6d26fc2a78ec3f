#include "core/walker.h"

#include <string.h>

ab_phys_character_desc ab_walker_capsule(const ab_scene *scene, double height)
{
    /* The capsule covers the legs and hips only: the upper body is posed
     * around obstacles (ducking) rather than blocked by them. */
    ab_phys_character_desc d;
    memset(&d, 0, sizeof d);
    d.radius = 0.12 * height;
    d.height = 0.55 * height;
    d.position = scene->start;
    d.step_height = 0.12 * height; /* a kerb or a stair, not a table */
    return d;
}

double ab_walker_action_seconds(const ab_action *a)
{
    double t = a->blend_in;
    for (int k = 0; k < a->nkeys; k++)
        t += a->keys[k].time;
    return t;
}

bool ab_walker_init(ab_walker *w, const ab_scene *scene, ab_phys_world *world, double height,
                    const ab_action *const *play_actions, ab_err *err)
{
    memset(w, 0, sizeof *w);
    w->scene = scene;
    w->up = ab_phys_world_up(world);
    w->height = height;
    w->accel = 1.5 * height;
    w->turn_rate = 1.5 * AB_PI;
    w->dt = ab_phys_world_step_length(world);
    w->heading = scene->start_heading;
    w->play_actions = play_actions;
    w->best_dist = 1e300;
    /* the speeds a Walk or Run without speed= takes: the scene's, or the
     * reference's scaled to the character (as the bake's features), until
     * the bake sets the cycles' own (setup in core/bake.c) */
    ab_bake_features f = scene->features;
    ab_scene_defaults(&f, height);
    w->walk_speed = f.walk_speed;
    w->run_speed = f.run_speed;
    ab_phys_character_desc d = ab_walker_capsule(scene, height);
    if (!ab_phys_character_add(world, &d, &w->ctl, err))
        return ab_err_context(err, "placing the character at the scene's start");
    ab_phys_character_get(w->ctl, &w->st);
    if (w->st.grounded) {
        /* Ground within a step below the start: the first tick would drop
         * the character onto it at once (a pop of up to a step between the
         * first two frames). It starts there instead, at rest. */
        ab_phys_character_state settled;
        if (!ab_phys_character_move(world, w->ctl, ab_v3_make(0, 0, 0), 0, &settled, err) ||
            !ab_phys_character_teleport(world, w->ctl, settled.position, err))
            return ab_err_context(err, "placing the character at the scene's start");
        ab_phys_character_get(w->ctl, &w->st);
    }
    /* A character that starts inside an object walks inside it until the
     * controller pushes it out, a pop of up to a metre in one frame: a
     * scene error at its start. Spheres along the capsule, as deep as a
     * quarter of its radius. */
    double worst = 0;
    for (int k = 0; k < 3; k++) {
        double along = d.radius + (d.height - 2 * d.radius) * 0.5 * k;
        ab_phys_shape ball = {AB_PHYS_SHAPE_SPHERE, 0.9 * d.radius, 0, {0, 0, 0}, {0, 0, 0}, {0, 0, 0, 1}};
        double depth = 0;
        if (!ab_phys_penetration(world, &ball, ab_v3_add(w->st.position, ab_v3_scale(w->up, along)),
                                 ab_quat_identity(), 0, &depth, NULL, err))
            return false;
        worst = fmax(worst, depth);
    }
    if (worst > 0.25 * d.radius)
        return ab_err_set(err, AB_E_RANGE, scene->path, scene->start_line, scene->start_col,
                          "the character starts inside a scene object (%.3g into it): start it "
                          "clear of them",
                          worst);
    w->top = ab_v3_dot(w->st.position, w->up);
    return true;
}

/* Horizontal part of v. */
static ab_v3 flat(const ab_walker *w, ab_v3 v)
{
    return ab_v3_sub(v, ab_v3_scale(w->up, ab_v3_dot(v, w->up)));
}

/* Unit forward vector for a heading: +Z rotated about +Y (Y up), or -Y
 * rotated about +Z (Z up), matching a character that faces +Z / -Y. */
static ab_v3 heading_dir(const ab_walker *w, double h)
{
    if (w->up.z > 0.5)
        return ab_v3_make(sin(h), -cos(h), 0);
    return ab_v3_make(sin(h), 0, cos(h));
}

static double heading_of(const ab_walker *w, ab_v3 d)
{
    if (w->up.z > 0.5)
        return atan2(d.x, -d.y);
    return atan2(d.x, d.z);
}

static double wrap_angle(double a)
{
    a = fmod(a + AB_PI, 2 * AB_PI);
    if (a < 0)
        a += 2 * AB_PI;
    return a - AB_PI;
}

static bool is_move(const ab_script_step *s)
{
    return s->kind == AB_STEP_WALK || s->kind == AB_STEP_RUN;
}

static double step_speed(const ab_walker *w, const ab_script_step *s)
{
    if (s->speed > 0)
        return s->speed;
    return s->kind == AB_STEP_RUN ? w->run_speed : w->walk_speed;
}

static void next_step(ab_walker *w)
{
    w->step++;
    w->step_elapsed = 0;
    w->stall_time = 0;
    w->best_dist = 1e300;
    w->airborne_seen = false;
}

/* Whether step s (the current one) is over in the walker's present state;
 * a Move step's stall is decided where its speed is (ab_walker_tick). */
static bool step_done(ab_walker *w, const ab_script_step *s)
{
    switch (s->kind) {
    case AB_STEP_WALK:
    case AB_STEP_RUN: {
        double dist = ab_v3_len(flat(w, ab_v3_sub(s->target, w->st.position)));
        return dist <= fmax(0.01 * w->height, w->speed * w->dt * 1.01);
    }
    case AB_STEP_STOP:
        return w->speed <= 1e-6 * w->height && w->st.grounded;
    case AB_STEP_WAIT:
        return w->step_elapsed >= s->seconds - 1e-9;
    case AB_STEP_TURN:
        return fabs(wrap_angle(s->heading - w->heading)) < 1e-6;
    case AB_STEP_JUMP:
        if (!w->st.grounded)
            w->airborne_seen = true;
        return w->airborne_seen && w->st.grounded;
    case AB_STEP_PLAY: {
        const ab_action *a = w->play_actions ? w->play_actions[w->step] : NULL;
        return !a || w->step_elapsed >= ab_walker_action_seconds(a) - 1e-9;
    }
    }
    return true;
}

bool ab_walker_tick(ab_walker *w, ab_phys_world *world, ab_walker_events *ev, ab_err *err)
{
    memset(ev, 0, sizeof *ev);
    const ab_scene *sc = w->scene;
    double want_speed = 0, want_heading = w->heading, jump = 0;
    ab_v3 pos = w->st.position;

    /* Steps that finish without moving hand over in the same tick. */
    for (int guard = 0; guard < 4 && !ab_walker_done(w); guard++) {
        const ab_script_step *s = &sc->steps[w->step];
        bool finished = step_done(w, s);
        if (!finished && is_move(s)) {
            ab_v3 to = flat(w, ab_v3_sub(s->target, pos));
            double dist = ab_v3_len(to);
            double v = step_speed(w, s);
            bool keep_going = w->step + 1 < sc->nsteps && is_move(&sc->steps[w->step + 1]);
            want_heading = heading_of(w, to);
            /* Brake so as to stop on the point when nothing follows. */
            if (!keep_going)
                v = fmin(v, sqrt(2.0 * w->accel * dist));
            want_speed = fmin(v, dist / w->dt);
            /* Turning sharply slows the walk. */
            double turn = fabs(wrap_angle(want_heading - w->heading));
            want_speed *= fmax(0.2, cos(fmin(turn, AB_PI / 2)));
            if (dist < w->best_dist - 0.005 * w->height) {
                w->best_dist = dist;
                w->stall_time = 0;
            } else if ((w->stall_time += w->dt) > 2.0) {
                /* Blocked: give the step up rather than walk into a wall
                 * forever, and say so (a bake in CI could not tell the
                 * character never got there) */
                w->stalled_steps++;
                finished = true;
                ab_warn(err, sc->path, s->line, s->col,
                        "this step gave up %.3g short of its point after 2 s without "
                        "progress: something blocks the way",
                        dist);
            }
        } else if (!finished && s->kind == AB_STEP_TURN) {
            want_heading = s->heading;
        } else if (s->kind == AB_STEP_JUMP) {
            want_speed = w->speed;
            if (w->step_elapsed == 0 && w->st.grounded) {
                jump = s->speed > 0 ? s->speed
                                    : sqrt(2.0 * ab_v3_len(sc->gravity) * 0.25 * w->height);
                ev->jumped = true;
            }
        } else if (s->kind == AB_STEP_PLAY) {
            const ab_action *a = w->play_actions ? w->play_actions[w->step] : NULL;
            if (w->step_elapsed == 0 && a)
                ev->play = a;
        }
        if (!finished)
            break;
        next_step(w);
    }

    /* Ease speed and heading toward what the step wants. */
    double dv = want_speed - w->speed, lim = w->accel * w->dt;
    w->speed += dv > lim ? lim : dv < -lim ? -lim : dv;
    if (w->speed < 1e-9 * w->height) /* at rest, in any unit */
        w->speed = 0;
    double dh = wrap_angle(want_heading - w->heading), hl = w->turn_rate * w->dt;
    w->heading = wrap_angle(w->heading + (dh > hl ? hl : dh < -hl ? -hl : dh));

    ab_v3 vel = ab_v3_add(ab_v3_scale(heading_dir(w, w->heading), w->speed), flat(w, w->carry));
    if (!ab_phys_character_move(world, w->ctl, vel, jump, &w->st, err))
        return false;
    double h = ab_v3_dot(w->st.position, w->up);
    if (w->st.grounded && !w->st.landed)
        w->top = h;
    else if (h > w->top)
        w->top = h;
    if (w->st.landed) {
        ev->landed = true;
        ev->impact_speed = w->st.impact_speed;
        ev->fall_height = w->top - h;
        w->top = h;
    }
    /* Walls stop the body: keep the speed honest so the cycle slows too. */
    double real = ab_v3_len(flat(w, w->st.velocity));
    if (w->st.grounded && real < w->speed)
        w->speed = real;
    w->step_elapsed += w->dt;
    /* A step this tick finished hands over now, not at the next tick's
     * start: the frame where one step ends is the first of the next (its
     * report names that step, and a script ends on the frame it finishes).
     * The next step starts at the next tick, so its events still fire. */
    if (!ab_walker_done(w) && step_done(w, &sc->steps[w->step]))
        next_step(w);
    return true;
}
