#include "core/bake.h"

#include <stdio.h>
#include <string.h>
#include <time.h>

#include "core/axes.h"
#include "core/gait.h"
#include "core/interp.h"
#include "core/reach.h"
#include "core/skirt.h"
#include "core/walker.h"

/* Everything one bake holds. */
typedef struct bake {
    const ab_bake_job *job;
    const ab_scene *scene;
    const ab_bake_character *ch;
    ab_arena arena;
    ab_phys_world *world;
    ab_walker walker;
    ab_gait gait;
    ab_reach reach;
    ab_skirt skirt;
    /* The character's joint limits that limit_pose applies, prepared (type
     * NONE for a joint without one, or whose limit the reach applies its
     * own way; NULL when the character has none), and each limited joint's
     * rotation from rest within its limit at the last tick. */
    ab_limit_frame *limit;
    ab_quat *limited;
    ab_bake_features f;      /* the scene's features, defaults filled in */
    ab_xform root;           /* C: character space -> scene space */
    ab_v3 stand_at;          /* every pose's move onto the character's origin (stand_feet) */
    /* A clip's travel (carry_clip): this tick's, not yet the walker's, and
     * where it stood at the last tick in which clip. */
    ab_v3 pending, travel_last;
    const ab_action *travel_of;
    double height;
    /* The drawn body follows the controller over a step (follow_steps):
     * how far it is above (below: < 0) the controller's feet point, its
     * rate, and the controller's height and contact at the last tick. */
    double step_offset, step_rate;
    double last_up;
    bool last_grounded;
    long ticks;              /* physics ticks taken */
    long done_tick;          /* ticks taken when the bake may end (settled); -1 before */
    long script_end_tick;    /* ticks taken when the script's last step finished; -1 before */
    const ab_action **play;  /* per script step */
    ab_rate fps;
    /* The state at the last tick: its pose (local and scene-space model)
     * and its report (walker, gait, reach; the skirt's angles are
     * skirt.angles). */
    ab_xform *local, *model;
    ab_bake_frame now;
    /* The tick before, for output frames that fall between the two. */
    ab_xform *prev_local;
    ab_bake_frame prev;
    double prev_angles[AB_SKIRT_MAX][3];
    /* Such a frame's blended pose. */
    ab_xform *mid_local, *mid_model;
    double mid_angles[AB_SKIRT_MAX][3];
} bake;

static bool setup(bake *b, const ab_bake_job *job, ab_err *err);
static void teardown(bake *b);
static bool tick(bake *b, bool step, ab_bake_stats *st, struct timespec *t0, ab_err *err);
static void sample(bake *b, long long rem, ab_bake_frame *fr);
static void carry_clip(bake *b, double dt);
static void place_root(bake *b, const ab_xform *base_root, ab_xform *out);
static void follow_steps(bake *b, double dt);
static bool limits_init(bake *b, ab_err *err);
static void limit_pose(bake *b);
static ab_v3 scene_up(const ab_scene *sc);
static ab_v3 forward_of(const bake *b);
static bool measure(bake *b, ab_bake_frame *fr, ab_err *err);

/* A value the physics does not hold, met on the way (a jump that rises
 * past its range, gravity that never brings it down): the error is the
 * scene's, at the script step that was running, and says when. Returns
 * false. */
static bool at_script_step(const bake *b, ab_err *err)
{
    if (err->code != AB_E_RANGE || err->path[0])
        return false;
    int st = b->walker.step;
    const ab_script_step *sp = st < b->scene->nsteps ? &b->scene->steps[st] : NULL;
    snprintf(err->path, sizeof err->path, "%s", b->scene->path);
    err->line = sp ? sp->line : 0;
    err->col = sp ? sp->col : 0;
    return ab_err_context(err, "baking step %d of %d of the script, %.3g s in: the character went "
                          "past what the physics holds", st + 1, b->scene->nsteps,
                          (double)b->ticks / b->scene->step_rate);
}

/* Adds the time since *t0 to *acc (when timing) and restarts the clock. */
static void lap(const ab_bake_job *job, double *acc, struct timespec *t0)
{
    if (!job->stats)
        return;
    struct timespec t1;
    clock_gettime(CLOCK_MONOTONIC, &t1);
    *acc += (double)(t1.tv_sec - t0->tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0->tv_nsec);
    *t0 = t1;
}

/* The bake. Every physics tick runs the stages (walker -> gait -> reach +
 * FABRIK -> skirt); every output frame samples them at its own time and
 * goes to the sink. The motion is the ticks': the output rate changes
 * only where it is sampled. */
bool ab_bake_run(const ab_bake_job *job, ab_err *err)
{
    bake b;
    if (!setup(&b, job, err))
        return false;
    double dt = (double)b.fps.den / (double)b.fps.num;
    ab_bake_stats none = {0}, *st_t = job->stats ? job->stats : &none;
    struct timespec t0 = {0, 0};
    if (job->stats) {
        memset(job->stats, 0, sizeof *job->stats);
        clock_gettime(CLOCK_MONOTONIC, &t0);
    }
    bool ok = tick(&b, false, st_t, &t0, err); /* the state at time 0 */
    for (long k = 0; ok; k++) {
        /* Frame k's time in ticks: whole + rem / fps.num. */
        long long at = (long long)k * b.scene->step_rate * b.fps.den;
        long whole = (long)(at / b.fps.num);
        long long rem = at % b.fps.num;
        while (ok && b.ticks < whole + (rem > 0))
            ok = tick(&b, true, st_t, &t0, err) || at_script_step(&b, err);
        if (!ok)
            break;
        ab_bake_frame fr;
        sample(&b, rem, &fr); /* at tick `whole`, or between */
        fr.index = k;
        fr.time = (double)k * dt;
        fr.height = b.height;
        ok = job->no_measure || measure(&b, &fr, err);
        lap(job, &st_t->measure, &t0);
        ok = ok && job->sink(job->user, &fr, err);
        lap(job, &st_t->sink, &t0);
        st_t->frames++;
        if (b.done_tick >= 0 && at >= (long long)b.done_tick * b.fps.num)
            break; /* the first frame at or after the script's end is the last */
        if ((double)k * dt > b.job->max_seconds) {
            /* at the step that does not end (a jump that never lands) */
            int st = b.walker.step;
            const ab_script_step *sp = st < b.scene->nsteps ? &b.scene->steps[st] : NULL;
            ok = ab_err_set(err, AB_E_LIMIT, b.scene->path, sp ? sp->line : 0, sp ? sp->col : 0,
                            "the script is still running after %g seconds (step %d of %d)",
                            b.job->max_seconds, st + 1, b.scene->nsteps);
        }
    }
    teardown(&b);
    return ok;
}

static bool count_frame(void *user, const ab_bake_frame *fr, ab_err *err)
{
    (void)fr, (void)err;
    (*(long *)user)++;
    return true;
}

/* The whole bake, each frame counted and dropped: the walker alone would
 * not do, as the dynamic bodies of the procedural stages (the skirt) take
 * part in the physics world it moves through (a walk blocked by a wall
 * gave up a few frames apart). */
bool ab_bake_count_frames(const ab_bake_job *job, long *frames, ab_err *err)
{
    ab_bake_job j = *job;
    j.sink = count_frame;
    j.user = frames;
    j.no_measure = true;
    j.stats = NULL;
    *frames = 0;
    /* the same run again writes the frames: its warnings are said once, there */
    ab_err quiet = *err;
    quiet.warn = NULL;
    if (ab_bake_run(&j, &quiet))
        return true;
    quiet.warn = err->warn;
    quiet.warn_user = err->warn_user;
    quiet.warnings = err->warnings;
    *err = quiet;
    return false;
}

/* ---------------------------------------------------------------- stages */

/* Seconds a script that ends at rest waits at most for its feet. */
#define SETTLE_SECONDS 1.0

/* Whether the bake may end on this tick, its script over: at once when the
 * character is moving or in the air (the clip ends where the script does),
 * but at rest on the ground once both feet are down, or SETTLE_SECONDS
 * after the script's end: a script ending in <Stop/> ended mid-step, a foot
 * in the air. */
static bool settled(const bake *b, const ab_bake_frame *fr)
{
    if (b->walker.speed > 0 || !b->walker.st.grounded || !b->reach.feet_on)
        return true;
    if (fr->foot[0].planted && fr->foot[1].planted)
        return true;
    return (double)(b->ticks - b->script_end_tick) >= SETTLE_SECONDS * b->scene->step_rate;
}

/* One physics tick of every stage (step = false: the state at time 0,
 * before any tick). The last tick's state moves to b->prev first. */
static bool tick(bake *b, bool step, ab_bake_stats *st_t, struct timespec *t0, ab_err *err)
{
    const ab_bake_job *job = b->job;
    double dt = step ? 1.0 / (double)b->scene->step_rate : 0;
    int n = b->ch->skel->count;
    if (step) {
        memcpy(b->prev_local, b->local, sizeof(ab_xform) * (size_t)n);
        memcpy(b->prev_angles, b->skirt.angles, sizeof b->prev_angles);
        b->prev = b->now;
        ab_walker_events ev; /* script + controller */
        bool ok = ab_walker_tick(&b->walker, b->world, &ev, err);
        b->ticks++;
        follow_steps(b, dt);
        lap(job, &st_t->walker, t0);
        /* The walker's events go to the gait before it moves on. */
        ok = ok && (!ev.play || ab_gait_play(&b->gait, ev.play, err)) &&
             (!ev.jumped || ab_gait_play(&b->gait, b->ch->jump, err)) &&
             (!ev.landed || ab_gait_landed(&b->gait, ev.impact_speed, ev.fall_height, err));
        if (!ok)
            return false;
    }
    if (b->script_end_tick < 0 && ab_walker_done(&b->walker))
        b->script_end_tick = b->ticks;
    ab_bake_frame *fr = &b->now;
    const ab_phys_character_state *st = &b->walker.st;
    memset(fr, 0, sizeof *fr);
    fr->position = st->position;
    fr->velocity = st->velocity;
    fr->speed = b->walker.speed;
    fr->heading = b->walker.heading;
    fr->grounded = st->grounded;
    fr->script_step = ab_walker_done(&b->walker) ? -1 : b->walker.step;

    ab_gait_update(&b->gait, b->walker.speed, dt, b->local); /* base pose */
    carry_clip(b, dt);
    place_root(b, &b->local[0], &b->local[0]);
    limit_pose(b);
    lap(job, &st_t->gait, t0);
    fr->run_factor = b->gait.run_factor;
    fr->cycle_weight = b->gait.cycle_weight;
    fr->stride = b->gait.stride;
    fr->step_rate = b->gait.step_rate;
    fr->crouch = b->gait.crouch;
    fr->landing_factor = b->gait.landing_factor;
    fr->fall_height = b->gait.fall_height;

    /* Procedural IK. */
    ab_reach_gait cycle = {b->gait.run_factor, ab_gait_stance(&b->gait),
                           ab_gait_step_progress(&b->gait),
                           {ab_gait_until_down(&b->gait, AB_BAKE_LEFT),
                            ab_gait_until_down(&b->gait, AB_BAKE_RIGHT)},
                           {ab_gait_swing(&b->gait, AB_BAKE_LEFT),
                            ab_gait_swing(&b->gait, AB_BAKE_RIGHT)},
                           b->gait.cycle_weight};
    if (!ab_reach_tick(&b->reach, b->world, &b->root, b->local, forward_of(b), b->walker.speed,
                       &cycle, st->grounded, dt, fr, err))
        return false;
    lap(job, &st_t->reach, t0);
    /* The bodies (the skirt) step once the tick's kinematic targets are known. */
    ab_pose_to_model(b->ch->skel, b->local, &b->root, b->model);
    if (!ab_skirt_tick(&b->skirt, b->world, b->model, step, b->local, err))
        return false;
    ab_pose_to_model(b->ch->skel, b->local, &b->root, b->model);
    lap(job, &st_t->skirt, t0);
    if (b->done_tick < 0 && b->script_end_tick >= 0 && settled(b, fr))
        b->done_tick = b->ticks;
    return true;
}

/* a + (b - a) u; a value that is not finite (NaN: none) is not blended,
 * the nearer tick's stands. */
static double mix(double a, double b, double u)
{
    if (!isfinite(a) || !isfinite(b))
        return u > 0.5 ? b : a;
    return a + (b - a) * u;
}

static ab_v3 mix_v3(ab_v3 a, ab_v3 b, double u)
{
    return ab_v3_make(mix(a.x, b.x, u), mix(a.y, b.y, u), mix(a.z, b.z, u));
}

/* The report `u` of the way from tick a to tick b: continuous values
 * lerped (the heading the short way round), flags, events and counts the
 * nearer tick's (the earlier on a tie), but a foot is planted only where it
 * is at both ticks: the blend of a planted and a lifting foot is off the
 * ground. */
static void blend_reports(const ab_bake_frame *a, const ab_bake_frame *b, double u,
                          ab_bake_frame *out)
{
    *out = u > 0.5 ? *b : *a;
    out->position = mix_v3(a->position, b->position, u);
    out->velocity = mix_v3(a->velocity, b->velocity, u);
    out->speed = mix(a->speed, b->speed, u);
    double turn = remainder(b->heading - a->heading, 2 * AB_PI);
    out->heading = remainder(a->heading + turn * u, 2 * AB_PI);
    out->run_factor = mix(a->run_factor, b->run_factor, u);
    out->cycle_weight = mix(a->cycle_weight, b->cycle_weight, u);
    out->stride = mix(a->stride, b->stride, u);
    out->step_rate = mix(a->step_rate, b->step_rate, u);
    out->crouch = mix(a->crouch, b->crouch, u);
    out->head_clearance = mix(a->head_clearance, b->head_clearance, u);
    out->duck = mix(a->duck, b->duck, u);
    out->hips_drop = mix(a->hips_drop, b->hips_drop, u);
    for (int k = 0; k < 2; k++) {
        out->hand[k].weight = mix(a->hand[k].weight, b->hand[k].weight, u);
        out->hand[k].target = mix_v3(a->hand[k].target, b->hand[k].target, u);
        out->hand[k].ik_error = mix(a->hand[k].ik_error, b->hand[k].ik_error, u);
        out->foot[k].planted = a->foot[k].planted && b->foot[k].planted;
        out->foot[k].target = mix_v3(a->foot[k].target, b->foot[k].target, u);
        out->foot[k].ground = mix(a->foot[k].ground, b->foot[k].ground, u);
        out->foot[k].height = mix(a->foot[k].height, b->foot[k].height, u);
        out->foot[k].ground_gap = mix(a->foot[k].ground_gap, b->foot[k].ground_gap, u);
        out->foot[k].pivot = mix(a->foot[k].pivot, b->foot[k].pivot, u);
        out->foot[k].heel = mix_v3(a->foot[k].heel, b->foot[k].heel, u);
        out->foot[k].ball = mix_v3(a->foot[k].ball, b->foot[k].ball, u);
        out->foot[k].ik_error = mix(a->foot[k].ik_error, b->foot[k].ik_error, u);
    }
}

/* The frame rem / fps.num of the way from the tick before the last to the
 * last (rem = 0: the last tick itself). Between two ticks the pose is
 * theirs blended (rotations slerped, translations lerped: the root's path
 * included), and so are the report and the skirt's angles; the bodies
 * themselves exist only at ticks. */
static void sample(bake *b, long long rem, ab_bake_frame *fr)
{
    if (rem == 0) {
        *fr = b->now;
        fr->local = b->local;
        fr->model = b->model;
        fr->skirt_angles = (const double(*)[3])b->skirt.angles;
    } else {
        double u = (double)rem / (double)b->fps.num;
        blend_reports(&b->prev, &b->now, u, fr);
        ab_interp_pose(b->ch->skel->count, b->prev_local, b->local, u, b->mid_local);
        ab_pose_to_model(b->ch->skel, b->mid_local, &b->root, b->mid_model);
        for (int i = 0; i < b->skirt.n; i++)
            for (int a = 0; a < 3; a++)
                b->mid_angles[i][a] = mix(b->prev_angles[i][a], b->skirt.angles[i][a], u);
        fr->local = b->mid_local;
        fr->model = b->mid_model;
        fr->skirt_angles = (const double(*)[3])b->mid_angles;
    }
    fr->nskirt = b->skirt.n;
    fr->skirt_joints = b->skirt.joint;
}

static ab_v3 scene_up(const ab_scene *sc)
{
    return sc->up == 2 ? ab_v3_make(0, 0, 1) : ab_v3_make(0, 1, 0);
}

/* The facing direction: +Z turned by the heading about +Y, or -Y about +Z. */
static ab_v3 forward_of(const bake *b)
{
    double h = b->walker.heading;
    return b->scene->up == 2 ? ab_v3_make(sin(h), -cos(h), 0) : ab_v3_make(sin(h), 0, cos(h));
}

/* The controller steps up (and down) a stair in a tick or two, a step's
 * height at once: the body drawn on it would jump with it, and the hips
 * dropped by as much in that tick to keep the foot behind on the lower
 * step. While it stays on the ground, each tick's change of the
 * controller's height goes into the offset of the drawn body from it, and
 * the offset follows back to nothing (ab_follow, smooth_time), so the body
 * rises over a step and stops rising without a jerk. All of the change:
 * the round bottom rolling over a stair's nose leans the support's normal
 * as a slope would, so the two are not told apart, and on a slope the body
 * is drawn as far behind its climb as the follow lags (0.15 s of it). Off
 * the ground (a fall, a jump, the landing) the body moves with the
 * controller. */
static void follow_steps(bake *b, double dt)
{
    const ab_phys_character_state *st = &b->walker.st;
    double up = ab_v3_dot(st->position, scene_up(b->scene));
    if (st->grounded && b->last_grounded)
        b->step_offset -= up - b->last_up;
    b->last_up = up;
    b->last_grounded = st->grounded;
    ab_follow(&b->step_offset, &b->step_rate, 0, dt, b->f.smooth_time, b->height);
}

/* A clip's travel goes to the character (ab_key.travel): this tick's share
 * of it is drawn on top of the pose at once (b->pending) and the walker
 * moves by it over the next tick, so walls and steps meet the capsule
 * where the body is. */
static void carry_clip(bake *b, double dt)
{
    ab_v3 at;
    const ab_action *act;
    b->pending = ab_v3_make(0, 0, 0);
    if (!ab_gait_travel(&b->gait, &at, &act)) {
        b->travel_of = NULL;
    } else {
        if (act != b->travel_of)
            b->travel_last = act->keys[0].travel;
        b->pending = ab_v3_sub(at, b->travel_last);
        b->travel_last = at;
        b->travel_of = act;
    }
    ab_quat heading = ab_quat_axis_angle(scene_up(b->scene), b->walker.heading);
    ab_v3 go = ab_quat_rotate(ab_quat_mul(heading, b->root.r), b->pending);
    b->walker.carry = dt > 0 ? ab_v3_scale(go, b->root.s.x / dt) : ab_v3_make(0, 0, 0);
}

/* The root joint in character space: the walker's position and heading
 * (in scene space) brought back through C, above the pose's own root moved
 * onto the character's origin (stand_at), and the drawn body's offset over
 * a step. */
static void place_root(bake *b, const ab_xform *base_root, ab_xform *out)
{
    ab_quat heading = ab_quat_axis_angle(scene_up(b->scene), b->walker.heading);
    ab_quat inv = ab_quat_conj(b->root.r);
    ab_v3 at = ab_v3_add(b->walker.st.position, ab_v3_scale(scene_up(b->scene), b->step_offset));
    ab_xform m;
    m.t = ab_v3_scale(ab_quat_rotate(inv, at), 1.0 / b->root.s.x);
    m.r = ab_quat_mul(ab_quat_mul(inv, heading), b->root.r);
    m.s = ab_v3_make(1, 1, 1);
    ab_xform base = *base_root;
    base.t = ab_v3_add(base.t, ab_v3_add(b->stand_at, b->pending));
    *out = ab_xform_mul(m, base);
}

/* ---------------------------------------------------------------- limits */

/* Joint j's rotation from rest (the frame its limit is written in). */
static ab_quat from_rest(const bake *b, int j)
{
    return ab_quat_mul(b->local[j].r, ab_quat_conj(b->ch->skel->joints[j].rest_rot));
}

/* The limits prepared about each joint's bone at rest, to its first child
 * (as limits.cfg is read), and each limited joint's starting rotation:
 * the first base pose's, or the nearest within the limit. */
static bool limits_init(bake *b, ab_err *err)
{
    const ab_skel *s = b->ch->skel;
    if (!b->ch->limits)
        return true;
    b->limit = ab_arena_array(&b->arena, (size_t)s->count, sizeof *b->limit);
    b->limited = ab_arena_array(&b->arena, (size_t)s->count, sizeof *b->limited);
    if (!b->limit || !b->limited)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory setting up the bake");
    for (int j = 0; j < s->count; j++) {
        const ab_joint *jt = &s->joints[j];
        ab_v3 bone = ab_v3_make(0, 0, 0);
        for (int c = j + 1; c < s->count; c++)
            if (s->joints[c].parent == j) {
                bone = ab_quat_rotate(jt->rest_rot, ab_v3_mul(jt->rest_scale, s->joints[c].offset));
                break;
            }
        if (!ab_limit_prepare(&b->ch->limits[j], bone, j, &b->limit[j], err))
            return ab_err_context(err, "reading the limit of joint '%s'", jt->name);
        b->limited[j] = ab_limit_clamp(&b->limit[j], from_rest(b, j));
    }
    /* Where a planted foot's animated orientation would pass its ankle's
     * limit, the foot pivots on its heel or its ball instead (bake(1)):
     * the reach needs that orientation as animated. */
    for (int k = 0; k < 2 && b->reach.feet_on; k++)
        b->limit[b->reach.foot[k]].type = AB_LIMIT_NONE;
    return true;
}

/* The base pose within the joint limits. The solver keeps the joints it
 * turns within theirs, but from the pose it is given: one past a limit
 * (an action whose spring ease overshoots it) it brings back however its
 * targets pull, and an elbow bent a degree the wrong way came back with
 * the arm turned a quarter turn about itself in one tick, while the other
 * joints were left past their limits. Each joint past its limit comes
 * back here, following its rotation of the last tick
 * (ab_limit_clamp_from), so that the limited pose moves as smoothly as
 * the pose; the targets and poles of the solve are then taken from it. A
 * root's rotation (the walk's heading) is not a joint's. */
static void limit_pose(bake *b)
{
    if (!b->limit)
        return;
    const ab_skel *s = b->ch->skel;
    for (int j = 0; j < s->count; j++) {
        const ab_limit_frame *f = &b->limit[j];
        if (f->type == AB_LIMIT_NONE || s->joints[j].parent < 0)
            continue;
        ab_quat d = ab_quat_norm(from_rest(b, j));
        /* within rounding of the limit: the pose as it is, bit for bit */
        if (!ab_limit_inside(f, d) && ab_limit_excess(f, d) > 1e-9) {
            d = ab_limit_clamp_from(f, d, b->limited[j]);
            b->local[j].r = ab_quat_norm(ab_quat_mul(d, s->joints[j].rest_rot));
        }
        b->limited[j] = d;
    }
}

/* ------------------------------------------------------------ measuring */

/* Radius of the capsule standing for joint j's bone, as a fraction of the
 * height: thin feet (the sole meets the ground), the head, the torso, limbs. */
static double part_radius(const bake *b, int j)
{
    static const struct { const char *alias; double r; } parts[] = {
        {"L_FOOT", 0.004}, {"R_FOOT", 0.004}, {"HEAD", AB_BAKE_HEAD_RADIUS},   {"L_HAND", AB_BAKE_HAND_RADIUS},
        {"R_HAND", AB_BAKE_HAND_RADIUS}, {"CHEST", 0.05},   {"NECK", 0.03},   {"ABDOMEN", 0.05},
    };
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; i++)
        if (strcmp(b->ch->alias[j], parts[i].alias) == 0)
            return parts[i].r;
    return 0.02;
}

/* Deepest penetration of any body part (bone capsules of aliased joints)
 * into static geometry, and each touching hand's gap to its surface, in
 * the frame's pose; the skirt's gap to the legs as the bodies are, at the
 * tick at or after the frame (bodies exist only at ticks). */
static bool measure(bake *b, ab_bake_frame *fr, ab_err *err)
{
    const ab_skel *s = b->ch->skel;
    const ab_xform *model = fr->model;
    fr->height = b->height;
    ab_v3 up = scene_up(b->scene);
    fr->hips_height = ab_v3_dot(ab_v3_sub(model[0].t, fr->position), up);
    fr->head_gap = NAN;
    if (b->reach.duck_on && !ab_reach_head_clearance(&b->reach, b->world, model, &fr->head_gap, err))
        return false;
    fr->penetration = 0;
    fr->penetration_part = NULL;
    for (int j = 1; j < s->count; j++) {
        /* Each aliased joint's bone, from it to its tip (bones from the hips
         * sit inside the pelvis; dynamic bones are the skirt's). */
        if (!b->ch->alias[j] || s->joints[j].end_site)
            continue;
        ab_v3 a = model[j].t, c = ab_bake_tip(b->ch, model, j);
        double r = part_radius(b, j) * b->height;
        /* Spheres along the bone: their signed distances are exact where a
         * thin capsule's contact query can pick a wrong face. */
        for (int q = 0; q <= 4; q++) {
            ab_phys_contact hit[4];
            int n = 0;
            if (!ab_phys_sphere_query(b->world, ab_v3_lerp(a, c, q / 4.0), r, 0, hit, 4, &n, err))
                return false;
            if (n > 0 && r - hit[0].distance > fr->penetration) {
                fr->penetration = r - hit[0].distance;
                fr->penetration_part = s->joints[j].name;
            }
        }
    }
    for (int k = 0; k < 2; k++) {
        int h = b->reach.hand[k];
        if (!b->reach.touch_on || fr->hand[k].object < 0 || h < 0)
            continue;
        /* Gap between the palm (the hand joint's sphere) and the surface,
         * as far as the touched wall may be (within the character's
         * height: it came within 0.05 H only late in the reach, and the
         * report said -1, none, for a wall it was reaching for). */
        enum { MAXC = 32 };
        ab_phys_contact c[MAXC];
        int n = 0;
        double r = b->reach.hand_radius;
        if (!ab_phys_sphere_query(b->world, model[h].t, r + b->height, 0, c, MAXC, &n, err))
            return false;
        for (int i = 0; i < n && i < MAXC; i++)
            if (c[i].id == fr->hand[k].object) {
                fr->hand[k].gap = c[i].distance - r;
                break;
            }
    }
    fr->skirt_leg_gap = 1e9;
    return b->skirt.n == 0 || ab_skirt_leg_gap(&b->skirt, b->world, &fr->skirt_leg_gap, err);
}

/* ---------------------------------------------------------------- setup */

void ab_bake_find_tips(const ab_skel *s, const ab_skel *poses, const ab_v3 *skin, ab_v3 *tip)
{
    for (int j = 0; j < s->count; j++) {
        tip[j] = ab_v3_make(0, 0, 0);
        int child = -1;
        for (int i = j + 1; i < s->count && child < 0; i++)
            if (s->joints[i].parent == j)
                child = i;
        if (child >= 0) {
            tip[j] = s->joints[child].offset;
            continue;
        }
        int pj = poses ? ab_skel_find(poses, s->joints[j].name) : -1;
        for (int i = pj + 1; pj >= 0 && i < poses->count; i++)
            if (poses->joints[i].parent == pj && poses->joints[i].end_site) {
                tip[j] = poses->joints[i].offset;
                break;
            }
        if (ab_v3_len(tip[j]) == 0 && skin)
            tip[j] = skin[j];
        if (ab_v3_len(tip[j]) == 0)
            tip[j] = ab_v3_scale(s->joints[j].offset, 0.5);
    }
}

ab_xform ab_bake_scene_root(const ab_scene *scene, const ab_bake_character *ch)
{
    ab_axes axes = AB_AXES_KEEP;
    if (ch->up == 2 && scene->up != 2)
        axes = AB_AXES_Z2Y;
    else if (ch->up != 2 && scene->up == 2)
        axes = AB_AXES_Y2Z;
    double s = scene->character_scale > 0 ? scene->character_scale : 1.0;
    ab_xform c = {{0, 0, 0}, ab_axes_quat(axes), {s, s, s}};
    return c;
}

double ab_bake_height(const ab_scene *scene, const ab_bake_character *ch)
{
    const ab_skel *s = ch->skel;
    ab_xform root = ab_bake_scene_root(scene, ch);
    ab_v3 up = scene_up(scene);
    const ab_xform *pose = ch->stand && ch->stand->nkeys ? ch->stand->keys[0].pose : ch->rest;
    double lo = INFINITY, hi = -INFINITY;
    ab_xform *model = ab_mem_alloc(sizeof(ab_xform) * (size_t)s->count);
    if (!model)
        return NAN; /* out of memory, told apart from "no height" */
    ab_pose_to_model(s, pose, &root, model);
    for (int i = 0; i < s->count; i++) {
        double h = ab_v3_dot(model[i].t, up);
        double t = ch->tip ? ab_v3_dot(ab_bake_tip(ch, model, i), up) : h;
        lo = fmin(lo, fmin(h, t));
        hi = fmax(hi, fmax(h, t));
    }
    ab_mem_free(model);
    return hi > lo ? hi - lo : 0;
}

int ab_bake_find_action(const ab_bake_character *ch, const char *name)
{
    for (int a = 0; a < ch->nactions; a++)
        if (strcmp(ch->actions[a].name, name) == 0)
            return a;
    return -1;
}

int ab_bake_find_alias(const ab_bake_character *ch, const char *alias)
{
    for (int i = 0; i < ch->skel->count; i++)
        if (ch->alias[i] && strcmp(ch->alias[i], alias) == 0)
            return i;
    return -1;
}

static bool is_end(const char *alias)
{
    static const char *const ends[] = {"L_HAND", "R_HAND", "L_FOOT", "R_FOOT", "HEAD"};
    for (size_t i = 0; alias && i < sizeof ends / sizeof ends[0]; i++)
        if (strcmp(alias, ends[i]) == 0)
            return true;
    return false;
}

bool ab_bake_dynamic(const ab_skel *s, const char *const *alias, int j)
{
    if (alias[j] || s->joints[j].end_site || s->joints[j].parent < 0)
        return false;
    for (int a = s->joints[j].parent; a >= 0; a = s->joints[a].parent)
        if (is_end(alias[a]))
            return false;
    for (int c = j + 1; c < s->count; c++)
        if (alias[c] && ab_skel_below(s, c, j))
            return false;
    return true;
}

bool ab_bake_validate(const ab_bake_job *job, ab_err *err)
{
    const ab_scene *sc = job->scene;
    const ab_bake_character *ch = job->ch;
    if (!sc || !ch || !ch->skel || !ch->rest || !ch->alias || !ch->tip || !job->sink)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "bake job without a scene, character or sink");
    if (!ch->stand || ch->stand->nkeys < 1)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "the character has no stand action");
    if ((job->fps.num != 0 || job->fps.den != 0) && (job->fps.num <= 0 || job->fps.den <= 0))
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "the output rate must be positive");
    if (sc->step_rate <= 0)
        return ab_err_set(err, AB_E_RANGE, sc->path, 0, 0, "the step rate must be positive");
    double height = ab_bake_height(sc, ch);
    if (isnan(height))
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory measuring the character");
    if (!(height > 0))
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                          "the character's stand pose has no height along the up axis");
    double unit = sc->unit > 0 ? sc->unit : 1.0; /* 0: the default */
    double metres = height * unit;
    if (!(metres >= AB_BAKE_MIN_HEIGHT && metres <= AB_BAKE_MAX_HEIGHT))
        return ab_err_set(err, AB_E_RANGE, sc->path, sc->scale_line, sc->scale_col,
                          "the character stands %g m tall (%g scene units at scale %g, unit "
                          "%g m): the bake takes %g m to %g m",
                          metres, height, sc->character_scale, unit, AB_BAKE_MIN_HEIGHT,
                          AB_BAKE_MAX_HEIGHT);
    /* A rig in centimetres in a scene in metres is a 100-fold giant: it
     * bakes (the physics holds it), but seldom on purpose. */
    if (metres < AB_BAKE_PERSON_MIN || metres > AB_BAKE_PERSON_MAX)
        ab_warn(err, sc->path, sc->scale_line, sc->scale_col,
                "the character stands %g m tall (%g scene units at scale %g, unit %g m), "
                "outside a person's %g m to %g m: the Character's scale= gives scene units per "
                "unit of the character",
                metres, height, sc->character_scale, unit, AB_BAKE_PERSON_MIN, AB_BAKE_PERSON_MAX);
    for (int i = 0; i < sc->nsteps; i++) {
        const ab_script_step *st = &sc->steps[i];
        if (st->kind == AB_STEP_PLAY && ab_bake_find_action(ch, st->action) < 0)
            return ab_err_set(err, AB_E_UNKNOWN, sc->path, st->line, st->col,
                              "the character has no action '%s'", st->action);
    }
    return true;
}

static bool add_statics(bake *b, ab_err *err)
{
    const ab_scene *sc = b->scene;
    for (int i = 0; i < sc->nobjects; i++) {
        const ab_scene_object *o = &sc->objects[i];
        ab_phys_material mat = {true, o->friction, o->restitution};
        bool ok;
        if (o->kind == AB_SHAPE_PLANE) {
            ab_phys_plane p = {o->normal, ab_v3_dot(o->normal, o->position), mat, i};
            ok = ab_phys_add_plane(b->world, &p, NULL, err);
        } else if (o->kind == AB_SHAPE_BOX) {
            ab_phys_box bx = {o->half_extents, o->position, o->rotation, mat, i};
            ok = ab_phys_add_box(b->world, &bx, NULL, err);
        } else {
            ab_phys_mesh m;
            memset(&m, 0, sizeof m);
            m.vertices = o->vertices;
            m.nvertices = o->nvertices;
            m.indices = o->indices;
            m.ntriangles = o->ntriangles;
            m.rotation = ab_quat_identity();
            m.scale = ab_v3_make(1, 1, 1);
            m.material = mat;
            m.id = i;
            ok = ab_phys_add_mesh(b->world, &m, NULL, err);
        }
        if (!ok) {
            ab_err_context(err, "adding scene object '%s' (%s:%d:%d)", o->name, sc->path, o->line,
                           o->col);
            return false;
        }
    }
    return true;
}

/* Where the stand pose stands, in character space, found once: its floor,
 * the higher of its feet's lowest points (of the joints and bone tips
 * below each foot, its toes: the reference's stand pose holds one toe
 * 2.3 units under the other's); *ankle, how high it holds its lower ankle
 * over that floor (scene units; 0 unless between 0 and a fifth of the
 * height); and *at, the move that puts its root over the character's
 * origin and the floor on the origin's (the whole pose's lowest point
 * without feet).
 *
 * A planted foot's ankle stands no lower over its ground than *ankle
 * (<Feet offset> left out: the reference's share of the height, 3%, where
 * that is more): the share alone put a rig's ankle 10.5 cm over its toe
 * joint at 5.4 cm, its toes in the floor, and a character standing in its
 * own rest pose bent its knees and dropped 5.6 cm. Every pose moves by
 * *at (place_root): a skeleton whose origin is not under its feet (a
 * model's at its pelvis, a mocap clip's root a metre off its origin)
 * stood waist-deep in the floor, or a metre beside its capsule. */
static bool stand_feet(const bake *b, double *ankle, ab_v3 *at)
{
    const ab_skel *s = b->ch->skel;
    const ab_xform *pose = b->ch->stand->keys[0].pose;
    ab_v3 up = b->ch->up == 2 ? ab_v3_make(0, 0, 1) : ab_v3_make(0, 1, 0);
    ab_xform *model = ab_mem_alloc(sizeof(ab_xform) * (size_t)s->count);
    if (!model)
        return false;
    ab_pose_to_model(s, pose, NULL, model);
    const char *const feet[2] = {"L_FOOT", "R_FOOT"};
    double floor = -INFINITY, lowest_ankle = INFINITY;
    for (int k = 0; k < 2; k++) {
        int f = ab_bake_find_alias(b->ch, feet[k]);
        if (f < 0)
            continue;
        double low = INFINITY;
        for (int j = f; j < s->count; j++) {
            if (!ab_skel_below(s, j, f))
                continue;
            /* an End Site is a tip itself (its own tip lies beyond it) */
            low = fmin(low, ab_v3_dot(model[j].t, up));
            if (!s->joints[j].end_site)
                low = fmin(low, ab_v3_dot(ab_bake_tip(b->ch, model, j), up));
        }
        floor = fmax(floor, low);
        lowest_ankle = fmin(lowest_ankle, ab_v3_dot(model[f].t, up));
    }
    if (!isfinite(floor)) {
        floor = INFINITY;
        for (int j = 0; j < s->count; j++)
            floor = fmin(floor, ab_v3_dot(model[j].t, up));
    }
    double h = (lowest_ankle - floor) * b->root.s.x;
    *ankle = h > 0 && h < 0.2 * b->height ? h : 0;
    ab_v3 root = model[0].t;
    *at = ab_v3_sub(ab_v3_scale(up, ab_v3_dot(root, up) - floor), root);
    ab_mem_free(model);
    return true;
}

static bool setup(bake *b, const ab_bake_job *job, ab_err *err)
{
    memset(b, 0, sizeof *b);
    if (!ab_bake_validate(job, err))
        return false;
    b->job = job;
    b->scene = job->scene;
    b->ch = job->ch;
    b->fps = job->fps.num > 0 ? job->fps : (ab_rate){job->scene->step_rate, 1};
    b->done_tick = -1;
    b->script_end_tick = -1;
    b->root = ab_bake_scene_root(b->scene, b->ch);
    b->height = ab_bake_height(b->scene, b->ch);
    if (isnan(b->height))
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory measuring the character");
    b->f = b->scene->features;
    bool own_offset = b->f.foot_offset != 0;
    ab_scene_defaults(&b->f, b->height);
    double ankle;
    if (!stand_feet(b, &ankle, &b->stand_at))
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory measuring the character");
    if (!own_offset)
        b->f.foot_offset = fmax(b->f.foot_offset, ankle);
    ab_arena_init(&b->arena);
    int n = b->ch->skel->count;
    b->local = ab_arena_array(&b->arena, (size_t)n, sizeof(ab_xform));
    b->model = ab_arena_array(&b->arena, (size_t)n, sizeof(ab_xform));
    b->prev_local = ab_arena_array(&b->arena, (size_t)n, sizeof(ab_xform));
    b->mid_local = ab_arena_array(&b->arena, (size_t)n, sizeof(ab_xform));
    b->mid_model = ab_arena_array(&b->arena, (size_t)n, sizeof(ab_xform));
    b->play = ab_arena_array(&b->arena, (size_t)b->scene->nsteps + 1, sizeof *b->play);
    if (!b->local || !b->model || !b->prev_local || !b->mid_local || !b->mid_model || !b->play) {
        ab_arena_free(&b->arena);
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory setting up the bake");
    }
    /* ab_bake_validate found every action a <Play> names */
    for (int i = 0; i < b->scene->nsteps; i++) {
        const ab_script_step *st = &b->scene->steps[i];
        if (st->kind == AB_STEP_PLAY)
            b->play[i] = &b->ch->actions[ab_bake_find_action(b->ch, st->action)];
    }
    ab_phys_world_desc wd;
    memset(&wd, 0, sizeof wd);
    wd.unit = b->scene->unit; /* the physics runs in metres */
    wd.gravity = b->scene->gravity;
    wd.weightless = ab_v3_len(b->scene->gravity) == 0;
    wd.step = 1.0 / (double)b->scene->step_rate;
    wd.up = b->scene->up;
    ab_v3 up = scene_up(b->scene);
    bool ok = ab_phys_world_create(&wd, &b->world, err) && add_statics(b, err) &&
              ab_walker_init(&b->walker, b->scene, b->world, b->height,
                             (const ab_action *const *)b->play, err);
    if (ok) {
        b->last_up = ab_v3_dot(b->walker.st.position, up);
        b->last_grounded = b->walker.st.grounded;
        ok = ab_gait_init(&b->gait, b->ch, &b->f, &b->root, b->height, &b->arena, err) &&
             ab_reach_init(&b->reach, b->ch, &b->f, &b->root, b->height, up, &b->arena, err);
        if (ok) {
            /* A <Walk> or <Run> without speed= moves at its cycle's own
             * speed where the scene gives none: the reference's speeds
             * scaled to the character (4.15 and 11.4 m/s for the embedded
             * one) made a walk a fast run and a run a sprint the legs
             * could not keep up with. */
            if (!(b->scene->features.walk_speed > 0))
                b->walker.walk_speed = b->gait.walk_natural;
            if (!(b->scene->features.run_speed > 0))
                b->walker.run_speed = b->gait.run_natural;
            /* The skirt starts from the first frame's base pose (a gait
             * update of zero time changes no state). */
            ab_gait_update(&b->gait, 0, 0, b->local);
            place_root(b, &b->local[0], &b->local[0]);
            ok = limits_init(b, err);
            if (ok)
                limit_pose(b);
            ab_pose_to_model(b->ch->skel, b->local, &b->root, b->model);
            ab_v3 left = ab_v3_norm_or(ab_v3_cross(up, forward_of(b)), ab_v3_make(1, 0, 0));
            ok = ok && ab_skirt_init(&b->skirt, b->ch, &b->f, b->world, b->model, left,
                                     b->height, err);
        }
    }
    if (!ok)
        teardown(b);
    return ok;
}

static void teardown(bake *b)
{
    if (b->gait.ch)
        ab_gait_free(&b->gait);
    ab_phys_world_destroy(b->world);
    b->world = NULL;
    ab_arena_free(&b->arena);
}
