#include "config/bakechar.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "config/limits.h"
#include "core/modeltips.h"

static bool nomem(ab_diag *d, const char *dir)
{
    return ab_diag_error(d, AB_E_NOMEM, dir, 0, 0, "out of memory loading the character");
}

static const ab_xform *pose_named(const ab_character *ch, const char *name)
{
    int i = ab_character_find_pose(ch, name);
    return i >= 0 ? ch->poses[i].pose : NULL;
}

static const ab_action *action_named(const ab_baked_char *b, const char *name)
{
    int i = ab_character_find_action(&b->ch, name);
    return i >= 0 ? &b->actions[i] : NULL;
}

/* The character loader counts its errors on its own: each goes on to the
 * bake's diagnostics as it is found, and where the scene gives the folder
 * another model, with a line naming the scene's model= (a folder's aliases
 * that do not fit the model were 36 errors in the folder's files, none at
 * the attribute that swapped the model). */
typedef struct forward_ctx {
    ab_diag *d;
    char model_at[AB_ERR_PATH_MAX + 64]; /* "" when the scene names no model */
} forward_ctx;

static void forward_to(void *user, const ab_err *e)
{
    forward_ctx *f = user;
    ab_diag_forward(f->d, e, f->model_at[0] ? f->model_at : NULL);
}

static bool load_character(const char *dir, const ab_char_opts *opts, ab_arena *a, ab_character *ch,
                           ab_diag *d)
{
    ab_err err;
    ab_diag_scratch(d, &err);
    int before = d->errors;
    if (ab_character_load(dir, opts, a, ch, &err))
        return true;
    if (d->errors == before) /* an error that did not go through on_error */
        ab_diag_forward(d, &err, NULL);
    return false;
}

/* Every <Play> of the script names an action of the character. */
static bool check_plays(const ab_scene *sc, const ab_bake_character *bc, ab_diag *d)
{
    bool ok = true;
    for (int i = 0; i < sc->nsteps; i++) {
        const ab_script_step *st = &sc->steps[i];
        if (st->kind == AB_STEP_PLAY && ab_bake_find_action(bc, st->action) < 0)
            ok = ab_diag_error(d, AB_E_UNKNOWN, sc->path, st->line, st->col,
                               "the character has no action '%s'", st->action);
    }
    return ok;
}

/* The joint limits (limits.cfg beside bones.cfg, or the embedded default's),
 * which every IK of the bake honours, and for a joint with fewer than three
 * rotation channels the turns the baked BVH can write: *out, or NULL for
 * none. limits.cfg is a file of the character's folder, and its errors are
 * reported with the others of the folder even when the character did not
 * load (`loaded` false), as far as the rest of it allows (as config check
 * reads it): its syntax and values always, its aliases when bones.cfg has
 * no error, each limit on its bone when the rest skeleton holds every bone
 * of bones.cfg. */
static bool load_limits(const ab_character *ch, bool loaded, ab_arena *a,
                        const ab_joint_limit **out, ab_diag *d)
{
    *out = NULL;
    ab_limits_cfg lim;
    bool found = false;
    if (!ab_limits_load_for_character(ch, NULL, a, &lim, &found, d))
        return false;
    if (!loaded && (!found || !ch->aliases_on_rest))
        return true;
    ab_joint_limit *limits = ab_arena_array(a, (size_t)ch->rest.count, sizeof *limits);
    if (!limits)
        return nomem(d, ch->dir);
    if (found && !ab_limits_map(&lim, ch, &ch->rest, limits, d))
        return false;
    if (!loaded)
        return true;
    ab_err warnings;
    ab_diag_scratch(d, &warnings);
    if (ab_limits_from_channels(&ch->rest, limits, NULL, ch->rest_source, &warnings) > 0 || found)
        *out = limits;
    return true;
}

/* Every bone's tip; a model's leaf bones are measured on its skin (the
 * character loader reads the skeleton only). */
static bool find_tips(const ab_character *ch, ab_arena *a, ab_bake_character *bc, ab_diag *d)
{
    ab_v3 *tip = ab_arena_array(a, (size_t)ch->rest.count, sizeof *tip);
    if (!tip)
        return nomem(d, ch->dir);
    ab_v3 *skin = NULL;
    if (ch->model_path) {
        ab_model_opts mo = {AB_MODEL_NO_CLIPS};
        ab_model full;
        skin = ab_arena_array(a, (size_t)ch->rest.count, sizeof *skin);
        if (!skin)
            return nomem(d, ch->dir);
        ab_err e;
        ab_diag_scratch(d, &e);
        if (!ab_model_load(ch->model_path, &mo, a, &full, &e) ||
            !ab_model_leaf_tips(&full, a, skin, &e))
            return ab_diag_forward(d, &e, NULL);
        if (full.skel.count != ch->rest.count)
            skin = NULL;
    }
    ab_bake_find_tips(&ch->rest, ch->nfiles > 0 ? &ch->files[0].skel : NULL, skin, tip);
    bc->tip = tip;
    return true;
}

/* The lowest point (along the character's up axis `up`, 1 = Y, 2 = Z) of
 * either ankle in a local pose, in character space. */
static double lowest_ankle(const ab_skel *s, const ab_xform *pose, const int foot[2], int up,
                           ab_xform *model)
{
    ab_pose_to_model(s, pose, NULL, model);
    double lo = INFINITY;
    for (int k = 0; k < 2; k++) {
        ab_v3 t = model[foot[k]].t;
        lo = fmin(lo, up == 2 ? t.z : t.y);
    }
    return lo;
}

/* The first root joint's translation in a local pose. */
static ab_v3 root_at(const ab_skel *s, const ab_xform *pose)
{
    for (int j = 0; j < s->count; j++)
        if (s->joints[j].parent < 0)
            return pose[j].t;
    return ab_v3_make(0, 0, 0);
}

/* A clip action (path= or clip=) stands where its data puts its root, and
 * a clip made away from the character's own origin is off where the bake
 * has the character: the reference model's kick1 starts 60 units ahead of
 * it, with both feet 14 units up (a fifth of the figure). The bake held
 * the standing foot where it stood, the body slid on over the blend in,
 * the leg stretched, let go and flipped its knee 85 degrees in a frame;
 * held on the ground, the foot pulled the hips down as far as they may
 * go. So each clip's frames move together: across the up axis by what
 * puts its first frame's root over the stand pose's, and along it by what
 * puts its lowest ankle over the whole clip where the stand pose's is.
 * What it does above that floor (a hop) stays in the pose; how far its
 * root travels across the up axis from its first frame goes to each key's
 * travel, which the bake carries the character along: kept in the pose,
 * the body went with the clip and, as the clip ended, slid back to the
 * capsule it had left, 1.6 m in 0.2 s with both feet in the air. Play
 * plays the data as it is. */
static bool place_clips(const ab_character *ch, ab_bake_character *bc, ab_action *actions,
                        ab_arena *a, ab_diag *d)
{
    const ab_skel *s = &ch->rest;
    int foot[2] = {ab_character_find_alias(ch, "L_FOOT"), ab_character_find_alias(ch, "R_FOOT")};
    if (foot[0] < 0 || foot[1] < 0 || !bc->stand || bc->stand->nkeys < 1)
        return true;
    size_t n = (size_t)s->count;
    ab_xform *model = ab_arena_array(a, n, sizeof *model);
    if (!model)
        return nomem(d, ch->dir);
    ab_v3 up = bc->up == 2 ? ab_v3_make(0, 0, 1) : ab_v3_make(0, 1, 0);
    const ab_xform *stand = bc->stand->keys[0].pose;
    double floor = lowest_ankle(s, stand, foot, bc->up, model);
    for (int i = 0; i < ch->nactions; i++) {
        ab_action *act = &actions[i];
        if ((ch->actions[i].file < 0 && ch->actions[i].model_clip < 0) || act == bc->stand ||
            act->nkeys < 1)
            continue;
        double lo = INFINITY;
        for (int k = 0; k < act->nkeys; k++)
            lo = fmin(lo, lowest_ankle(s, act->keys[k].pose, foot, bc->up, model));
        ab_v3 across = ab_v3_sub(root_at(s, stand), root_at(s, act->keys[0].pose));
        ab_v3 shift = ab_v3_add(ab_v3_sub(across, ab_v3_scale(up, ab_v3_dot(across, up))),
                                ab_v3_scale(up, floor - lo));
        if (!isfinite(ab_v3_len2(shift)))
            continue;
        ab_key *keys = ab_arena_array(a, (size_t)act->nkeys, sizeof *keys);
        ab_xform *frames = ab_arena_array(a, (size_t)act->nkeys * n, sizeof *frames);
        if (!keys || !frames)
            return nomem(d, ch->dir);
        ab_v3 first = root_at(s, act->keys[0].pose);
        for (int k = 0; k < act->nkeys; k++) {
            keys[k] = act->keys[k];
            ab_xform *f = frames + (size_t)k * n;
            memcpy(f, act->keys[k].pose, n * sizeof *f);
            /* the travel across the up axis goes to the character */
            ab_v3 go = ab_v3_sub(root_at(s, f), first);
            go = ab_v3_sub(go, ab_v3_scale(up, ab_v3_dot(go, up)));
            keys[k].travel = go;
            for (size_t j = 0; j < n; j++)
                if (s->joints[j].parent < 0)
                    f[j].t = ab_v3_sub(ab_v3_add(f[j].t, shift), go);
            keys[k].pose = f;
        }
        act->keys = keys;
    }
    return true;
}

bool ab_bake_character_load(const ab_scene *sc, ab_arena *a, ab_baked_char *b, ab_diag *d)
{
    return ab_bake_character_load_with(sc, NULL, NULL, a, b, d);
}

bool ab_bake_character_load_with(const ab_scene *sc, const char *dir, const char *model,
                                 ab_arena *a, ab_baked_char *b, ab_diag *d)
{
    ab_char_opts opts;
    memset(&opts, 0, sizeof opts);
    forward_ctx fwd = {d, ""};
    opts.on_error = forward_to;
    opts.user = &fwd;
    /* What the scene names and is missing is the scene's error, at the
     * attribute. A folder given instead brings its own model. */
    if (!dir) {
        dir = sc->character && sc->character[0] ? sc->character : NULL;
        if (sc->character_line > 0)
            opts.dir_at = (ab_char_where){sc->path, sc->character_line, sc->character_col};
        if (!model) {
            model = sc->model;
            if (sc->model_line > 0)
                opts.model_at = (ab_char_where){sc->path, sc->model_line, sc->model_col};
        }
    }
    opts.model = model;
    if (model && opts.model_at.path)
        snprintf(fwd.model_at, sizeof fwd.model_at, "loading the folder with the model named at %s:%d:%d",
                 opts.model_at.path, opts.model_at.line, opts.model_at.col);
    bool loaded = load_character(dir, &opts, a, &b->ch, d);
    const ab_joint_limit *limits = NULL;
    bool ok = load_limits(&b->ch, loaded, a, &limits, d);
    if (!loaded)
        return false;
    const ab_character *ch = &b->ch;
    b->actions = ab_arena_array(a, (size_t)ch->nactions + 1, sizeof *b->actions);
    if (!b->actions)
        return nomem(d, ch->dir);
    for (int i = 0; i < ch->nactions; i++)
        b->actions[i] = ch->actions[i].act;
    ab_bake_character *bc = &b->bc;
    memset(bc, 0, sizeof *bc);
    bc->skel = &ch->rest;
    bc->rest = ch->rest_pose;
    bc->alias = (const char *const *)ch->alias;
    bc->up = sc->character_up;
    bc->walk[0] = pose_named(ch, "walk_slowest_right");
    bc->walk[1] = pose_named(ch, "walk_slowest_left");
    bc->run[0] = pose_named(ch, "run_fastest_right");
    bc->run[1] = pose_named(ch, "run_fastest_left");
    bc->crouch_high = pose_named(ch, "fall_absorption_highest");
    bc->crouch_low = pose_named(ch, "fall_absorption_lowest");
    bc->stand = ch->default_action >= 0 ? &b->actions[ch->default_action] : NULL;
    bc->land = action_named(b, "land");
    bc->jump = action_named(b, "jump");
    bc->actions = b->actions;
    bc->nactions = ch->nactions;
    bc->limits = limits;
    /* Each of these has errors of its own. */
    ok &= check_plays(sc, bc, d);
    ok &= find_tips(ch, a, bc, d);
    ok &= place_clips(ch, bc, b->actions, a, d);
    if (ok && (!bc->walk[0] || !bc->walk[1]))
        ab_warn(d->err, ch->actions_path, 0, 0,
                "no walk_slowest_right/left standalone keyframes: the walk cycle is off");
    return ok;
}
