#include "core/bake.h"

#include <string.h>
#include <time.h>

#include "core/axes.h"
#include "core/gait.h"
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
    ab_bake_features f;      /* the scene's features, defaults filled in */
    ab_xform root;           /* C: character space -> scene space */
    double height;
    ab_xform *local, *model;
    long ticks;              /* physics ticks taken */
    const ab_action **play;  /* per script step */
    ab_rate fps;
} bake;

static bool setup(bake *b, const ab_bake_job *job, ab_err *err);
static void teardown(bake *b);
static long ticks_until(const bake *b, long frame);
static bool walk_ticks(bake *b, long frame, int *ticks, ab_err *err);
static void place_root(bake *b, const ab_xform *base_root, ab_xform *out);
static ab_v3 scene_up(const ab_scene *sc);
static ab_v3 forward_of(const bake *b);
static bool measure(bake *b, ab_bake_frame *fr, ab_err *err);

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

/* The bake, one frame at a time: walker -> gait -> reach + FABRIK -> skirt
 * -> sink. */
bool ab_bake_run(const ab_bake_job *job, ab_err *err)
{
    bake b;
    if (!setup(&b, job, err))
        return false;
    bool ok = true;
    double dt = (double)b.fps.den / (double)b.fps.num;
    ab_bake_stats none = {0}, *st_t = job->stats ? job->stats : &none;
    struct timespec t0;
    if (job->stats) {
        memset(job->stats, 0, sizeof *job->stats);
        clock_gettime(CLOCK_MONOTONIC, &t0);
    }
    for (long k = 0; ok; k++) {
        ab_bake_frame fr;
        memset(&fr, 0, sizeof fr);
        int ticks = 0;
        ok = walk_ticks(&b, k, &ticks, err);               /* script + controller */
        lap(job, &st_t->walker, &t0);
        if (!ok)
            break;
        const ab_phys_character_state *st = &b.walker.st;
        fr.index = k;
        fr.time = (double)k * dt;
        fr.position = st->position;
        fr.velocity = st->velocity;
        fr.speed = b.walker.speed;
        fr.heading = b.walker.heading;
        fr.grounded = st->grounded;
        fr.script_step = ab_walker_done(&b.walker) ? -1 : b.walker.step;

        ab_gait_update(&b.gait, b.walker.speed, k ? dt : 0, b.local);   /* base pose */
        place_root(&b, &b.local[0], &b.local[0]);
        lap(job, &st_t->gait, &t0);
        fr.run_factor = b.gait.run_factor;
        fr.cycle_weight = b.gait.cycle_weight;
        fr.crouch = b.gait.crouch;
        fr.landing_factor = b.gait.landing_factor;
        fr.fall_height = b.gait.fall_height;

        ok = ab_reach_frame(&b.reach, b.world, &b.root, b.local, forward_of(&b), b.walker.speed,
                            ab_gait_stance(&b.gait), ab_gait_step_progress(&b.gait),
                            st->grounded, k ? dt : 0, &fr, err);  /* procedural IK */
        lap(job, &st_t->reach, &t0);
        if (!ok)
            break;
        ab_pose_to_model(b.ch->skel, b.local, &b.root, b.model);
        ok = ab_skirt_frame(&b.skirt, b.world, b.model, ticks, b.local, err);
        if (!ok)
            break;
        ab_pose_to_model(b.ch->skel, b.local, &b.root, b.model);
        lap(job, &st_t->skirt, &t0);
        fr.local = b.local;
        fr.model = b.model;
        fr.nskirt = b.skirt.n;
        fr.skirt_joints = b.skirt.joint;
        fr.skirt_angles = (const double(*)[3])b.skirt.angles;
        ok = job->no_measure || measure(&b, &fr, err);
        lap(job, &st_t->measure, &t0);
        ok = ok && job->sink(job->user, &fr, err);
        lap(job, &st_t->sink, &t0);
        st_t->frames++;
        if (ab_walker_done(&b.walker))
            break;
        if ((double)k * dt > b.job->max_seconds) {
            ok = ab_err_set(err, AB_E_LIMIT, b.scene->path, 0, 0,
                            "the script is still running after %g seconds (step %d of %d)",
                            b.job->max_seconds, b.walker.step + 1, b.scene->nsteps);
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
    return ab_bake_run(&j, err);
}

/* ---------------------------------------------------------------- stages */

/* Physics ticks (on the scene's step) up to output frame `frame`'s time;
 * the walker's events go to the gait. */
static bool walk_ticks(bake *b, long frame, int *ticks, ab_err *err)
{
    long target = ticks_until(b, frame);
    *ticks = 0;
    while (b->ticks < target) {
        ab_walker_events ev;
        if (!ab_walker_tick(&b->walker, b->world, &ev, err))
            return false;
        (*ticks)++;
        b->ticks++;
        if (!b->gait.ch)
            continue; /* counting frames: no poses */
        if (ev.play && !ab_gait_play(&b->gait, ev.play, err))
            return false;
        if (ev.jumped && !ab_gait_play(&b->gait, b->ch->jump, err))
            return false;
        if (ev.landed && !ab_gait_landed(&b->gait, ev.impact_speed, ev.fall_height, err))
            return false;
    }
    /* The bodies (the skirt) step in the skirt stage, once the frame's
     * kinematic targets are known. */
    return true;
}

/* Ticks of the scene's step rate by output frame k: round(k * rate / fps). */
static long ticks_until(const bake *b, long frame)
{
    long long num = (long long)frame * b->scene->step_rate * b->fps.den;
    return (long)((num + b->fps.num / 2) / b->fps.num);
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

/* The root joint in character space: the walker's position and heading
 * (in scene space) brought back through C, above the pose's own root. */
static void place_root(bake *b, const ab_xform *base_root, ab_xform *out)
{
    ab_quat heading = ab_quat_axis_angle(scene_up(b->scene), b->walker.heading);
    ab_quat inv = ab_quat_conj(b->root.r);
    ab_xform m;
    m.t = ab_v3_scale(ab_quat_rotate(inv, b->walker.st.position), 1.0 / b->root.s.x);
    m.r = ab_quat_mul(ab_quat_mul(inv, heading), b->root.r);
    m.s = ab_v3_make(1, 1, 1);
    *out = ab_xform_mul(m, *base_root);
}

/* ------------------------------------------------------------ measuring */

/* Radius of the capsule standing for joint j's bone, as a fraction of the
 * height: thin feet (the sole meets the ground), the head, the torso, limbs. */
static double part_radius(const bake *b, int j)
{
    static const struct { const char *alias; double r; } parts[] = {
        {"L_FOOT", 0.004}, {"R_FOOT", 0.004}, {"HEAD", 0.05},   {"L_HAND", 0.012},
        {"R_HAND", 0.012}, {"CHEST", 0.05},   {"NECK", 0.03},   {"ABDOMEN", 0.05},
    };
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; i++)
        if (strcmp(b->ch->alias[j], parts[i].alias) == 0)
            return parts[i].r;
    return 0.02;
}

/* Deepest penetration of any body part (bone capsules of aliased joints)
 * into static geometry, and each touching hand's gap to its surface. */
static bool measure(bake *b, ab_bake_frame *fr, ab_err *err)
{
    const ab_skel *s = b->ch->skel;
    fr->height = b->height;
    ab_v3 up = scene_up(b->scene);
    fr->hips_height = ab_v3_dot(ab_v3_sub(b->model[0].t, fr->position), up);
    fr->head_gap = NAN;
    if (b->reach.duck_on && !ab_reach_head_clearance(&b->reach, b->world, b->model, &fr->head_gap, err))
        return false;
    fr->penetration = 0;
    fr->penetration_part = NULL;
    for (int j = 1; j < s->count; j++) {
        /* Each aliased joint's bone, from it to its tip (bones from the hips
         * sit inside the pelvis; dynamic bones are the skirt's). */
        if (!b->ch->alias[j] || s->joints[j].end_site)
            continue;
        ab_v3 a = b->model[j].t, c = ab_bake_tip(b->ch, b->model, j);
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
        /* Gap between the palm (the hand joint's sphere) and the surface. */
        ab_phys_contact c[8];
        int n = 0;
        double r = b->reach.hand_radius;
        if (!ab_phys_sphere_query(b->world, b->model[h].t, r + 0.05 * b->height, 0, c, 8, &n, err))
            return false;
        for (int i = 0; i < n && i < 8; i++)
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

static bool setup(bake *b, const ab_bake_job *job, ab_err *err)
{
    memset(b, 0, sizeof *b);
    if (!ab_bake_validate(job, err))
        return false;
    b->job = job;
    b->scene = job->scene;
    b->ch = job->ch;
    b->fps = job->fps.num > 0 ? job->fps : (ab_rate){job->scene->step_rate, 1};
    b->root = ab_bake_scene_root(b->scene, b->ch);
    b->height = ab_bake_height(b->scene, b->ch);
    if (isnan(b->height))
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory measuring the character");
    b->f = b->scene->features;
    ab_scene_defaults(&b->f, b->height);
    ab_arena_init(&b->arena);
    int n = b->ch->skel->count;
    b->local = ab_arena_array(&b->arena, (size_t)n, sizeof(ab_xform));
    b->model = ab_arena_array(&b->arena, (size_t)n, sizeof(ab_xform));
    b->play = ab_arena_array(&b->arena, (size_t)b->scene->nsteps + 1, sizeof *b->play);
    if (!b->local || !b->model || !b->play) {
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
    wd.gravity = b->scene->gravity;
    wd.weightless = ab_v3_len(b->scene->gravity) == 0;
    wd.step = 1.0 / (double)b->scene->step_rate;
    wd.up = b->scene->up;
    ab_v3 up = scene_up(b->scene);
    bool ok = ab_phys_world_create(&wd, &b->world, err) && add_statics(b, err) &&
              ab_walker_init(&b->walker, b->scene, b->world, b->height,
                             (const ab_action *const *)b->play, err);
    if (ok) {
        ok = ab_gait_init(&b->gait, b->ch, &b->f, b->height, &b->arena, err) &&
             ab_reach_init(&b->reach, b->ch, &b->f, &b->root, b->height, up, &b->arena, err);
        if (ok) {
            /* The skirt starts from the first frame's base pose (a gait
             * update of zero time changes no state). */
            ab_gait_update(&b->gait, 0, 0, b->local);
            place_root(b, &b->local[0], &b->local[0]);
            ab_pose_to_model(b->ch->skel, b->local, &b->root, b->model);
            ab_v3 left = ab_v3_norm_or(ab_v3_cross(up, forward_of(b)), ab_v3_make(1, 0, 0));
            ok = ab_skirt_init(&b->skirt, b->ch, &b->f, b->world, b->model, left, b->height,
                                     err);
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
