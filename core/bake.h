/* The bake: a character walks a scripted path through a collision scene,
 * simulated with Bullet on a fixed step, and every frame's procedural pose
 * (walk/run blend, landing crouch, ducking, touching walls, planted feet,
 * physics-driven dynamic bones, all IK through FABRIK) goes to a sink.
 *
 * Spaces. The character has its own axes and units (those of its poses):
 * `up` says which axis is up, and it faces +Z when Y is up or -Y when Z is
 * up (as Blender exports). The scene has its own; C = (rotation A from the
 * character's up axis to the scene's, uniform scale scene->character_scale)
 * maps character space into scene space. Output poses are local poses of
 * the character's rest skeleton in character space, the root joint carrying
 * the walk's path and heading (the controller's feet point, but where the
 * controller steps up or down a step in a tick the body follows its height
 * over smooth_time): FK of an output pose with C above the root gives
 * scene positions (ab_bake_scene_root). Every length in a report is in
 * scene units.
 *
 * Stages, each its own module: the walker (script + character controller,
 * core/walker.h), the gait (base pose: timeline, walk/run cycle, landing
 * crouch, core/gait.h), reach (procedural IK targets: duck, touch, feet,
 * core/reach.h), FABRIK (core/fabrik.h) and the skirt (dynamic bones,
 * core/skirt.h). core/bake.c runs them in that order on every physics tick
 * (the scene's fixed step), so that every eased weight, event, lock and
 * body moves on the same clock whatever the output rate.
 *
 * Sampling: output frame k is at time k / fps. At a tick (every frame when
 * the step rate is a multiple of the output rate) it is that tick's state
 * bit for bit; between two ticks it is the two ticks' poses blended by where
 * the frame falls (rotations slerped, translations lerped), and so are the
 * report's continuous values, while its flags and events (grounded,
 * contact, the script step, the last landing) are the nearer tick's and a
 * foot is planted where it is at both. The last frame is the first at or
 * after the tick that ends the script.
 *
 * Determinism: physics runs single-threaded on the scene's fixed step; the
 * same job gives the same frames bit for bit. Memory does not grow with
 * the length of the script: frames go to the sink as they are made. */
#ifndef AB_BAKE_H
#define AB_BAKE_H

#include "core/clip.h"
#include "core/limits.h"
#include "core/scene.h"
#include "core/timeline.h"

/* What the bake needs of a character, in core types (cmd/ fills it from a
 * loaded character directory). */
typedef struct ab_bake_character {
    const ab_skel *skel;          /* rest skeleton; its root has position channels */
    const ab_xform *rest;         /* local rest pose */
    const char *const *alias;     /* per joint: alias, or NULL for a dynamic bone */
    int up;                       /* 1 = Y up, 2 = Z up */
    /* Standalone poses (skel->count local transforms); NULL = not available:
     * walk[0]/run[0] have the right foot forward, [1] the left. */
    const ab_xform *walk[2], *run[2];
    const ab_xform *crouch_high, *crouch_low; /* landing: small and big falls */
    const ab_action *stand;       /* the timeline's fallback (required) */
    const ab_action *land;        /* played on landing; may be NULL */
    const ab_action *jump;        /* played on take-off; may be NULL */
    const ab_action *actions;     /* everything <Play> may name */
    int nactions;
    const ab_joint_limit *limits; /* NULL, or skel->count entries */
    /* Per joint: where its bone ends, in its own frame (the End Site's or the
     * first child's OFFSET); see ab_bake_find_tips. */
    const ab_v3 *tip;
} ab_bake_character;

/* Fills tip[j] for every joint of s: the first child's OFFSET (an End Site's
 * included); for a leaf joint (models have no End Sites) the End Site under
 * the joint of the same name in `poses` (a pose file's skeleton, may be
 * NULL), else skin[j] when it is not zero (from the model's skin,
 * ab_model_leaf_tips; skin may be NULL), else the joint's own OFFSET
 * direction at half its length. */
void ab_bake_find_tips(const ab_skel *s, const ab_skel *poses, const ab_v3 *skin, ab_v3 *tip);

/* Where joint j's bone ends, in the space of `model`. */
static inline ab_v3 ab_bake_tip(const ab_bake_character *ch, const ab_xform *model, int j)
{
    return ab_xform_point(model[j], ch->tip[j]);
}

/* Aliases the bake looks up. */
enum { AB_BAKE_LEFT = 0, AB_BAKE_RIGHT = 1 };

/* Radii of the head's and the hands' capsules as fractions of the
 * character's height: what the penetration measure takes around their
 * bones, the room the duck keeps above the head's top joint, and the room
 * a reaching hand keeps from its wall. */
#define AB_BAKE_HEAD_RADIUS 0.05
#define AB_BAKE_HAND_RADIUS 0.012

/* The character's standing height the bake takes, in metres (the physics
 * runs in metres, core/physics.h): its smallest query, around a foot (0.004
 * H), must stay within what the physics holds (0.1 mm), and a giant's
 * reach within its 1e6 m. */
#define AB_BAKE_MIN_HEIGHT 0.025
#define AB_BAKE_MAX_HEIGHT 1e5
/* A person's standing height (metres): a character outside it bakes with a
 * warning naming scale= (a rig in centimetres in a scene in metres). */
#define AB_BAKE_PERSON_MIN 0.3
#define AB_BAKE_PERSON_MAX 5.0

/* One output frame and its report (see Sampling above). */
typedef struct ab_bake_frame {
    long index;
    double time;                /* seconds */
    const ab_xform *local;      /* output pose (character space) */
    const ab_xform *model;      /* scene-space model transforms of every joint */
    /* Walker. */
    ab_v3 position, velocity;   /* feet point, scene space */
    double speed;               /* horizontal */
    double heading;             /* radians */
    bool grounded;
    int script_step;            /* index of the running script step, -1 when done */
    /* Gait. */
    double run_factor;          /* walk/run blend */
    double cycle_weight;        /* weight of the walk/run cycle over the timeline pose */
    double stride;              /* of the cycle's keys as blended (core/gait.h) */
    double step_rate;           /* the cycle's steps per second */
    double crouch;              /* landing crouch weight */
    double landing_factor;      /* of the last landing (0 until one) */
    double fall_height;         /* of the last landing: highest point of the fall - landing */
    /* Reach. */
    double height;              /* the character's standing height H */
    double head_clearance;      /* ceiling above the head's top (its capsule) before ducking;
                                   NaN = none */
    double head_gap;            /* the same after ducking (the final pose); NaN = none */
    double duck;                /* how far the head is lowered */
    double hips_drop;
    double hips_height;         /* the root joint above the feet point, final pose (over a
                                   step, the body's offset from the controller included) */
    struct {
        double weight;          /* 0..1 */
        bool contact;           /* a surface in reach on this side */
        ab_v3 target;
        double gap;             /* hand capsule to the touched surface; -1 without contact */
        double ik_error;
        int object;             /* index of the touched scene object, or -1 */
    } hand[2];
    struct {
        bool planted;
        ab_v3 target;
        double ground;          /* ground height under the foot (up component) */
        double height;          /* the ankle's height above the ground after IK */
        double ground_gap;      /* the lower of heel and ball over the ground: 0 for a foot
                                   exactly planted, flat or pivoting */
        double pivot;           /* radians: > 0 the heel lifted (on the ball), < 0 the toes
                                   (on the heel) */
        ab_v3 heel, ball;       /* the sole's edges (scene space): the ground under the ankle
                                   and under the toe of the foot laid flat */
        double ik_error;
    } foot[2];
    int ik_iterations;
    /* Skirt: joint angles about the joint frame's X, Y, Z (radians). */
    int nskirt;
    const int *skirt_joints;
    const double (*skirt_angles)[3];
    double skirt_leg_gap;       /* smallest gap between a skirt body and a leg, at the tick
                                 * at or after the frame; 1e9 none */
    /* Deepest penetration of a body part into static geometry. */
    double penetration;
    const char *penetration_part;
} ab_bake_frame;

typedef bool (*ab_bake_sink)(void *user, const ab_bake_frame *frame, ab_err *err);

/* Seconds spent per stage over a run (for benchmarks). */
typedef struct ab_bake_stats {
    double walker;   /* script + character controller (physics sweeps) */
    double gait;     /* timeline, walk/run cycle, crouch: sampling and interpolation */
    double reach;    /* rays, sphere queries and the FABRIK solve */
    double skirt;    /* dynamic bodies: kinematic moves and Bullet steps */
    double measure;  /* the report's penetration and gap queries */
    double sink;     /* writing (BVH and report) */
    long frames;
} ab_bake_stats;

typedef struct ab_bake_job {
    const ab_scene *scene;
    const ab_bake_character *ch;
    ab_rate fps;               /* output (sampling) rate. Default (0/0): the scene's step rate */
    double max_seconds;        /* a script still running after this fails. Default: 3600 */
    ab_bake_sink sink;         /* receives every frame in order */
    void *user;
    bool no_measure;           /* skip the report-only queries (penetration, gaps) */
    ab_bake_stats *stats;      /* NULL, or filled with time per stage */
} ab_bake_job;

/* Index in ch->actions of the action called `name` (what a <Play> names),
 * or -1. */
int ab_bake_find_action(const ab_bake_character *ch, const char *name);
/* The joint that carries `alias`, or -1. */
int ab_bake_find_alias(const ab_bake_character *ch, const char *alias);
/* Whether joint j of skeleton s (alias: per joint, its alias or NULL) is a
 * dynamic bone, one the bake's physics drives: a joint without an alias,
 * not an End Site nor the root, that neither hangs from a hand, a foot or
 * the head (L_HAND, R_HAND, L_FOOT, R_FOOT, HEAD: a rig's fingers, toes and
 * eyes ride with them) nor carries a joint with an alias below it (a spine
 * joint between two with aliases turns with the pose). */
bool ab_bake_dynamic(const ab_skel *s, const char *const *alias, int j);

bool ab_bake_validate(const ab_bake_job *job, ab_err *err);
/* How many frames the job produces (runs the whole bake without its sink
 * and report queries: every stage takes part in the physics the walker
 * moves through). */
bool ab_bake_count_frames(const ab_bake_job *job, long *frames, ab_err *err);
/* Runs the whole bake, calling the sink once per frame. */
bool ab_bake_run(const ab_bake_job *job, ab_err *err);

/* The transform C above the root (character space -> scene space). */
ab_xform ab_bake_scene_root(const ab_scene *scene, const ab_bake_character *ch);
/* Standing height of the character in scene units (FK of its stand pose);
 * NaN when out of memory. */
double ab_bake_height(const ab_scene *scene, const ab_bake_character *ch);

#endif
