#include "config/bakechar.h"

#include <string.h>

#include "config/limits.h"
#include "core/modeltips.h"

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

bool ab_bake_character_load(const ab_scene *sc, ab_arena *a, ab_baked_char *b, ab_err *err)
{
    ab_char_opts opts;
    memset(&opts, 0, sizeof opts);
    opts.model = sc->model;
    /* A missing folder or model is the scene's error, at the attribute. */
    if (sc->character_line > 0)
        opts.dir_at = (ab_char_where){sc->path, sc->character_line, sc->character_col};
    if (sc->model_line > 0)
        opts.model_at = (ab_char_where){sc->path, sc->model_line, sc->model_col};
    const char *dir = sc->character && sc->character[0] ? sc->character : NULL;
    if (!ab_character_load(dir, &opts, a, &b->ch, err))
        return false;
    const ab_character *ch = &b->ch;
    b->actions = ab_arena_array(a, (size_t)ch->nactions + 1, sizeof *b->actions);
    if (!b->actions)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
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
    ab_v3 *tip = ab_arena_array(a, (size_t)ch->rest.count, sizeof *tip);
    if (!tip)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
    /* A model's leaf bones are measured on its skin (the character loader
     * reads the skeleton only). */
    ab_v3 *skin = NULL;
    if (ch->model_path) {
        ab_model_opts mo = {AB_MODEL_NO_CLIPS};
        ab_model full;
        skin = ab_arena_array(a, (size_t)ch->rest.count, sizeof *skin);
        if (!skin)
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
        if (!ab_model_load(ch->model_path, &mo, a, &full, err) ||
            !ab_model_leaf_tips(&full, a, skin, err))
            return false;
        if (full.skel.count != ch->rest.count)
            skin = NULL;
    }
    ab_bake_find_tips(&ch->rest, ch->nfiles > 0 ? &ch->files[0].skel : NULL, skin, tip);
    /* Joint limits (limits.cfg beside bones.cfg, or the embedded default's):
     * every IK of the bake honours them. */
    ab_limits_cfg lim;
    bool found = false;
    ab_diag d = {err, NULL, NULL, 0};
    if (!ab_limits_load_for_character(ch, NULL, a, &lim, &found, &d))
        return false;
    ab_joint_limit *limits = ab_arena_array(a, (size_t)ch->rest.count, sizeof *limits);
    if (!limits)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
    if (found && !ab_limits_map(&lim, ch, &ch->rest, limits, &d))
        return false;
    /* and a joint with fewer than three rotation channels turns only as the
     * baked BVH can write */
    if (ab_limits_from_channels(&ch->rest, limits, NULL, ch->rest_source, err) > 0 || found)
        bc->limits = limits;
    bc->tip = tip;
    if (!bc->walk[0] || !bc->walk[1])
        ab_warn(err, ch->actions_path, 0, 0,
                "no walk_slowest_right/left standalone keyframes: the walk cycle is off");
    return true;
}
