/* Character directories: bone aliases (bones.cfg), actions (actions.cfg),
 * pose files (keyframes/NAME.bvh) and an optional rigged model, loaded onto ONE
 * rest skeleton.
 *
 *   hero/bones.cfg     <Bones [model=]><Bone name alias/>...</Bones>
 *   hero/actions.cfg   <Animation_config [skeleton=] [default=]>
 *                        <Keyframe path [time] [name] .../>     standalone poses
 *                        <Action name [cancelable] [interpolation_duration] ...>
 *                          <Keyframe path [time] .../>...
 *                        </Action>
 *                        <Action name path="clip.bvh"/>         every frame of a clip
 *                        <Action name clip="kick1"/>            a clip of the model
 *   hero/keyframes/NAME.bvh
 *
 * Every element and attribute, with its type, default and meaning, is in
 * the tables that ab_config_schemas returns; the readers validate against
 * exactly those tables and `anim-bake config reference` prints them.
 * Element and attribute names match case-insensitively; values are checked
 * strictly (see config/xmlspec.h). Defaults: cancelable false,
 * interpolation_duration 0.3 s, time 1.0 s, interpolation cosine,
 * spring_decay 1, spring_frequency 8; a keyframe's interpolation and spring
 * settings default to its action's.
 *
 * Paths: keyframe paths, path= and skeleton= are relative to keyframes/
 * beside actions.cfg when that folder exists, else to the character
 * folder; model= is relative to the character folder; absolute paths stay.
 *
 * The rest skeleton, in this order of precedence:
 *   1. a model (ab_char_opts.model, else model= on <Bones>): the model's
 *      joints (names and channels as ab_model_bvh_skel gives them) with
 *      identity rest rotations and, as OFFSETs, the bind pose's
 *      joint-to-joint vectors in model space, so its rest pose is the bind
 *      pose; model joints a pose lacks keep it. A model clip (clip=) maps
 *      each joint's model-space rotation relative to the bind pose, so its
 *      joint positions are the model's own, up to the clip's translations
 *      of non-root joints, which are not used (as for pose files; nor is
 *      motion of nodes above the skeleton root);
 *   2. a BVH file: ab_char_opts.skeleton, else skeleton= on the root;
 *   3. the first pose file in document order.
 * Every pose maps onto it by joint name: a pose contributes each joint's
 * rotation, and the translation of its root joints (where the character
 * stands); every other translation is the rest skeleton's OFFSET, so bone
 * lengths never change while interpolating (position channels of non-root
 * joints in pose files are not used). End Sites take no part in matching.
 * A pose whose joints differ from the rest skeleton's in names or in
 * parents is an error (AB_E_MISMATCH; with a model, a pose may lack joints
 * but not add any); poses whose OFFSETs differ from the rest skeleton's
 * are recorded per file (offset_diffs for joints, end_site_diffs for End
 * Sites, counted apart) and, with AB_CHAR_WARN_OFFSETS, reported as
 * warnings.
 *
 * The loader keeps going after an error, to report in one run every
 * problem that can be known (each through ab_char_opts.on_error). It reads
 * both bones.cfg and actions.cfg whatever either holds, then checks what
 * they define without an error; what depends on something with an error is
 * not checked, so no error is reported in another's wake:
 *   - malformed XML ends the reading of its file at the first problem, and
 *     the file defines nothing; an element with an error defines nothing (a
 *     keyframe or an action with a bad attribute is not loaded, so its pose
 *     files are not read; a root element with one leaves model=, skeleton=
 *     and default= unknown, though the elements inside it are read);
 *   - the rest skeleton needs to be known: when <Bones> has an error or
 *     bones.cfg cannot be read (unless ab_char_opts.model is given or
 *     AB_CHAR_NO_MODEL is set), or when the root of actions.cfg has an
 *     error (without a model or ab_char_opts.skeleton), or when the model
 *     or the skeleton file cannot be read, there is none: the pose files
 *     are then read for their own errors only (not matched), and neither
 *     the bones of bones.cfg nor model clips are checked;
 *   - a file is read and reported once however often it is named;
 *   - default= is checked only when actions.cfg has no error; "no pose file
 *     to take the rest skeleton from" likewise.
 *
 * Errors (each at path:line:col of the offending element or attribute):
 *   AB_E_SYNTAX     malformed XML; a missing required attribute; an empty
 *                   name or path; a bad boolean; text inside an element; an
 *                   action with no keyframes, path= or clip= (empty), or
 *                   with more than one of them
 *   AB_E_UNKNOWN    an unknown element or attribute; an interpolation not in
 *                   linear|cosine|spring; a bone not in the rest skeleton;
 *                   an unknown default= action or model clip; an unknown
 *                   alias (ab_character_mask)
 *   AB_E_NUMBER     a number that is not one ("abc")
 *   AB_E_RANGE      a number out of range ("1e999"; "-0.1" for a time); a
 *                   spring whose curve is not positive at t = 1
 *   AB_E_DUPLICATE  a repeated attribute, action name, standalone keyframe
 *                   name, bone or alias
 *   AB_E_IO         a missing or unreadable file (at the attribute naming it)
 *   AB_E_MISMATCH   a pose whose skeleton does not match (see above)
 *   AB_E_UNSUPPORTED a <!DOCTYPE>
 *   plus the BVH and model readers' own errors inside those files. */
#ifndef AB_CONFIG_H
#define AB_CONFIG_H

#include "config/xmlspec.h"
#include "core/clip.h"
#include "core/model.h"
#include "core/timeline.h"

/* ---- bones.cfg -------------------------------------------------------- */

typedef struct ab_bone_alias {
    const char *bone;   /* joint name in the rest skeleton */
    const char *alias;  /* how the rest of the tool names it (IK effectors, masks) */
    int line, col;      /* the <Bone> element */
    int bone_line, bone_col, alias_line, alias_col;
} ab_bone_alias;

typedef struct ab_bones_cfg {
    const char *path;
    const char *model;  /* model= as written, or NULL */
    int model_line, model_col;
    int nbones;
    ab_bone_alias *bones;
    bool root_read;     /* <Bones> was read without an error: model= is known */
} ab_bones_cfg;

/* Reads bones.cfg; path is for diagnostics. Duplicate bones and aliases are
 * reported here; whether the bones exist is checked by the loader. */
bool ab_bones_cfg_read(const char *bytes, size_t len, const char *path, ab_arena *a,
                       ab_bones_cfg *out, ab_diag *d);

/* ---- actions.cfg ------------------------------------------------------ */

typedef struct ab_cfg_keyframe {
    const char *path;   /* as written */
    const char *name;   /* standalone keyframes: name=, else the file name without extension */
    double time;        /* seconds: blend time to the next entry. Default: 1.0 */
    ab_ease ease;       /* Default: the action's (standalone: cosine) */
    int line, col;      /* the <Keyframe> */
    int path_line, path_col;
} ab_cfg_keyframe;

typedef struct ab_cfg_action {
    const char *name;
    bool cancelable;    /* Default: false */
    double blend_in;    /* interpolation_duration, seconds. Default: 0.3 */
    ab_ease ease;       /* interpolation (+ spring_decay, spring_frequency). Default: cosine */
    const char *path;   /* path=: a multi-frame BVH clip, or NULL */
    const char *clip;   /* clip=: a clip of the model, or NULL */
    int nkeys;
    ab_cfg_keyframe *keys;
    int line, col;      /* the <Action> */
    int path_line, path_col, clip_line, clip_col;
} ab_cfg_action;

typedef struct ab_actions_cfg {
    const char *path;
    const char *skeleton;       /* skeleton= as written, or NULL */
    int skeleton_line, skeleton_col;
    const char *default_action; /* default= as written, or NULL */
    int default_line, default_col;
    int line, col;              /* the root element */
    int nstandalone;
    ab_cfg_keyframe *standalone;
    int nactions;
    ab_cfg_action *actions;
    /* The first pose file in document order (keyframe path or path=) of an
     * element read without an error. */
    const char *first_pose;
    int first_line, first_col;
    bool root_read;     /* the root was read without an error: skeleton= and default= are known */
} ab_actions_cfg;

bool ab_actions_cfg_read(const char *bytes, size_t len, const char *path, ab_arena *a,
                         ab_actions_cfg *out, ab_diag *d);

/* The tables: [0] bones.cfg, [1] actions.cfg. */
const ab_xs_schema *const *ab_config_schemas(int *count);

/* ---- the character ---------------------------------------------------- */

/* Flags for ab_char_opts. */
#define AB_CHAR_WARN_OFFSETS 1u /* warn about OFFSET differences (config check) */
#define AB_CHAR_NO_MODEL 2u     /* ignore model= in bones.cfg */
/* bones.cfg alone (the aliases, and the folder for limits.cfg): no
 * actions.cfg, no poses, no model and no rest skeleton (ch->rest is empty;
 * ab_character_alias_bone names the bones). For ik, whose skeleton is its
 * input. */
#define AB_CHAR_ALIASES_ONLY 4u

/* Where a file names something: path NULL when nothing does. */
typedef struct ab_char_where {
    const char *path;
    int line, col;
} ab_char_where;

typedef struct ab_char_opts {
    const char *model;    /* rigged model file; overrides model=. Default: NULL */
    const char *skeleton; /* BVH whose hierarchy is the rest skeleton; overrides
                           * skeleton=. Ignored (with a warning) with a model. */
    unsigned flags;
    ab_diag_fn on_error;  /* every error as it is found (err gets the first) */
    void *user;
    /* Where the folder and `model` were named when a file named them (a
     * scene's <Character config= model=>): a missing folder or model is an
     * error there, and other errors of the model name the place. Default:
     * nowhere (the command line). */
    ab_char_where dir_at, model_at;
} ab_char_opts;

/* One pose file, read once however often it is referenced. */
typedef struct ab_char_file {
    const char *path;     /* resolved path, as opened */
    const char *name;     /* file name without folder and extension */
    ab_skel skel;         /* its own skeleton, as read */
    long nframes;
    double frame_time;    /* seconds */
    ab_xform *frames;     /* nframes x rest.count local transforms on the rest skeleton */
    int offset_diffs;     /* matched joints whose OFFSET differs from the rest skeleton's
                           * (End Sites not counted) */
    int end_site_diffs;   /* End Sites both have whose OFFSET differs */
    double max_offset_diff;       /* the largest difference of either kind */
    const char *max_offset_joint; /* the joint it is at, or whose End Site it is at */
    bool max_at_end_site;
    int line, col;        /* where actions.cfg first names it */
} ab_char_file;

typedef struct ab_char_pose {
    const char *name;
    const ab_xform *pose; /* rest.count local transforms */
    double time;          /* as written (semi-procedural blends use it as a step time) */
    ab_ease ease;
    int file;             /* index in files */
} ab_char_pose;

typedef struct ab_char_action {
    ab_action act;        /* ready for ab_timeline_play */
    int file;             /* path=: the clip file; -1 otherwise */
    int model_clip;       /* clip=: the model clip; -1 otherwise */
    int line, col;
} ab_char_action;

typedef struct ab_character {
    const char *dir;            /* as given; "config/default" for the embedded one */
    const char *bones_path;
    const char *actions_path;
    const char *keyframe_dir;   /* the folder pose paths are relative to */
    ab_skel rest;               /* the rest skeleton (BVH layout) */
    ab_xform *rest_pose;        /* its local rest pose */
    const char *rest_source;    /* the file it came from */
    const char *rest_how;       /* "model", "--skeleton", "skeleton=", "first keyframe" */
    const char **alias;         /* per rest joint: its alias, or NULL (a dynamic bone) */
    ab_bones_cfg bones;
    ab_actions_cfg cfg;
    int nfiles;
    ab_char_file *files;
    int nposes;                 /* standalone keyframes */
    ab_char_pose *poses;
    int nactions;
    ab_char_action *actions;
    int default_action;         /* the stand fallback: default=, else the first action */
    const char *model_path;     /* NULL without a model */
    ab_model *model;            /* NULL without a model */
    ab_xform *model_bind;       /* with a model: its joints' bind pose in model space */
    /* What a failed load leaves to check further (both true once it loads):
     * bones.cfg was read without an error, so its aliases are all there
     * are; and, besides, there is a rest skeleton with every bone of
     * bones.cfg among its joints, so what names a bone by its alias can be
     * put on it. */
    bool bones_complete;
    bool aliases_on_rest;
    bool embedded;              /* the default character built into the binary */
} ab_character;

/* Loads a character folder; dir NULL loads the embedded default character
 * (config/default in the source tree). opts may be NULL. Everything lives
 * in arena a. False when there was any error (the first in err; each one
 * also through opts->on_error). Warnings go to err's sink. */
bool ab_character_load(const char *dir, const ab_char_opts *opts, ab_arena *a, ab_character *ch,
                       ab_err *err);

/* A pose file's OFFSET differences in words, for messages: `what` gets
 * "the OFFSET of 1 joint differs", "the OFFSETs of 2 End Sites differ" or
 * "the OFFSETs of 2 joints and 1 End Site differ", `where` the place of the
 * largest, "joint 'spine'" or "the End Site of 'head'". */
void ab_char_file_offset_words(const ab_char_file *f, char *what, size_t what_size, char *where,
                               size_t where_size);

/* Lookups; -1 when absent. Names are case-sensitive. */
int ab_character_find_action(const ab_character *ch, const char *name);
int ab_character_find_pose(const ab_character *ch, const char *name);
/* Rest joint carrying `alias`. */
int ab_character_find_alias(const ab_character *ch, const char *alias);
/* The bone (joint name) bones.cfg gives the alias, or NULL. */
const char *ab_character_alias_bone(const ab_character *ch, const char *alias);
/* The stand fallback for ab_timeline_init. */
const ab_action *ab_character_fallback(const ab_character *ch);
/* Dynamic bones (ab_bake_dynamic: rest joints without an alias the bake's
 * physics drives): fills up to max joint indices, returns how many there
 * are. */
int ab_character_dynamic(const ab_character *ch, int *out, int max);
/* A per-joint mask from a comma-separated alias list ("R_COLLAR,R_HAND"):
 * 1 for the listed joints, 0 elsewhere (mask holds rest.count factors).
 * AB_E_UNKNOWN for an alias the character lacks, AB_E_SYNTAX for an empty
 * item. */
bool ab_character_mask(const ab_character *ch, const char *aliases, double *mask, ab_err *err);

#endif
