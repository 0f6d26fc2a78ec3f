/* A scene's character, loaded and handed to the bake in core types.
 *
 * Loads the character directory the scene names (the embedded default when
 * it names none) with the scene's model, and fills an ab_bake_character:
 * the rest skeleton and pose, aliases, the character's up axis (from the
 * scene), the semi-procedural poses by their reference names
 * (walk_slowest_right/left, run_fastest_right/left,
 * fall_absorption_highest/lowest), the stand (default=), land and jump
 * actions, every bone's tip (End Sites, the pose files' End Sites, the
 * model's skin), and the joint limits of its limits.cfg when it has one. */
#ifndef AB_BAKECHAR_H
#define AB_BAKECHAR_H

#include "config/config.h"
#include "core/bake.h"

typedef struct ab_baked_char {
    ab_character ch;
    ab_bake_character bc;
    ab_action *actions;
} ab_baked_char;

/* Reports every error it finds through d, as the character loader does
 * (ab_char_opts.on_error), limits.cfg's with the folder's (also when the
 * character does not load, as far as the rest of the folder allows), and
 * checks that every <Play> of the scene's script names one of the
 * character's actions. Call it only for a scene
 * whose <Character> is known (!sc->character_unknown): it loads what
 * that element names. */
bool ab_bake_character_load(const ab_scene *sc, ab_arena *a, ab_baked_char *b, ab_diag *d);
/* The same with the character folder `dir` and the model `model` in place
 * of the scene's, each NULL for the scene's own (a folder given without a
 * model brings its own): the checks a bake makes, for a scene drawn with
 * another character (anim-bake render --scene with --config or --model). */
bool ab_bake_character_load_with(const ab_scene *sc, const char *dir, const char *model,
                                 ab_arena *a, ab_baked_char *b, ab_diag *d);

#endif
