/* A bake scene: units and up axis, gravity, step rate, the character and
 * where it starts, static collision geometry, the script of movements, and
 * which procedural features run with which parameters.
 *
 * Plain data; config/scene.c reads it from XML (documented in
 * anim-bake-formats(5)). Lengths are in scene units unless a field says
 * otherwise; angles in degrees where the file writes them, radians inside.
 * Feature parameters left at 0 by the reader take defaults from
 * ab_scene_defaults(), which scales the reference system's values to the
 * character's standing height. */
#ifndef AB_SCENE_H
#define AB_SCENE_H

#include "core/vecmath.h"

typedef enum { AB_SHAPE_PLANE, AB_SHAPE_BOX, AB_SHAPE_MESH } ab_shape_kind;

typedef struct ab_scene_object {
    const char *name;       /* from the file, or "<kind>#<n>" */
    ab_shape_kind kind;
    ab_v3 position;
    ab_quat rotation;
    ab_v3 scale;            /* meshes; Default: 1 1 1 */
    ab_v3 half_extents;     /* boxes */
    ab_v3 normal;           /* planes: unit normal; the plane passes through position */
    const char *mesh_path;  /* meshes: resolved path */
    /* Meshes after loading: world-space triangles (scale, rotation and
     * position applied). */
    double *vertices;       /* 3 per vertex */
    int *indices;           /* 3 per triangle */
    int nvertices, ntriangles;
    double friction;        /* Default: 0.8 */
    double restitution;     /* Default: 0.2 */
    int line, col;          /* where the file defines it */
} ab_scene_object;

typedef enum {
    AB_STEP_WALK,   /* walk to a point at a speed */
    AB_STEP_RUN,    /* run to a point at a speed */
    AB_STEP_TURN,   /* turn in place to a heading */
    AB_STEP_JUMP,   /* jump (up speed) and keep the current velocity */
    AB_STEP_WAIT,   /* stand for some seconds */
    AB_STEP_PLAY,   /* play an action of the character and wait for it */
    AB_STEP_STOP,   /* come to rest */
} ab_step_kind;

typedef struct ab_script_step {
    ab_step_kind kind;
    ab_v3 target;        /* walk/run: point on the ground plane (up component ignored) */
    double speed;        /* walk/run: units per second; jump: take-off speed */
    double heading;      /* turn: radians about the up axis, 0 = +Z in Y-up scenes */
    double seconds;      /* wait */
    const char *action;  /* play */
    int line, col;
} ab_script_step;

/* Procedural features and their parameters (scene units, seconds, radians). */
typedef struct ab_bake_features {
    bool locomotion, duck, touch, feet, skirt, landing;
    /* The speeds of a Walk and a Run without speed=. */
    double walk_speed, run_speed;
    /* Seconds per step of the walk cycle and of the run cycle, each at its
     * own speed (its stride over this time; core/gait.h). */
    double step_time, step_time_run;
    /* Ducking: ray up from below the head; head kept `duck_margin` under a hit. */
    double duck_ray, duck_margin, duck_lookahead; /* lookahead in seconds of travel */
    /* Touching walls: sphere around the upper body; side test on contact normals. */
    double touch_radius, touch_height, touch_side_dot, touch_blend_time;
    /* Feet: ray from foot + foot_ray_up down foot_ray_down; target = hit + offset. */
    double foot_ray_up, foot_ray_down, foot_offset, foot_swing_lift;
    /* Skirt bodies (per dynamic bone) and their 6-DoF spring constraint. */
    double skirt_radius, skirt_half_height, skirt_mass, skirt_stiffness, skirt_damping;
    double skirt_x_min, skirt_x_max, skirt_y_min, skirt_y_max;
    /* Landing crouch: factor = fall speed * landing_scale, ignored below landing_min. */
    double landing_scale, landing_min;
    /* Smoothing time constant of every procedural weight, seconds. */
    double smooth_time;
    /* FABRIK overrides; 0 = the solver's own defaults. */
    int ik_iterations;
    double ik_tolerance;
} ab_bake_features;

typedef struct ab_scene {
    const char *path;            /* file the scene came from ("" for built-in) */
    double unit;                 /* metres per scene unit (the physics runs in metres).
                                    Default: 1 */
    int up;                      /* 1 = Y up, 2 = Z up. Default: 1 */
    ab_v3 gravity;               /* Default: 9.8 m/s^2 down, in scene units */
    long step_rate;              /* physics steps per second. Default: 60 */
    /* The character. */
    const char *character;       /* config directory, resolved; "" = embedded default */
    const char *model;           /* optional rigged model for the character */
    int character_line, character_col; /* where config= and model= are written (0: nowhere) */
    int model_line, model_col;
    double character_scale;      /* scene units per character unit. Default: 1 */
    int scale_line, scale_col;   /* where the character's size is set: its scale=, or its
                                    <Character> (0: nowhere) */
    int character_up;            /* the character's own up axis: 1 = Y, 2 = Z. Default: 1 */
    /* Set by the scene reader when the file has no sound <Character> (none,
     * more than one, or one with an error): the fields above are not the
     * file's, so a reader that failed leaves no character to check. */
    bool character_unknown;
    ab_v3 start;                 /* where the character stands at t = 0 */
    int start_line, start_col;   /* where the file says so (its <Character>, or position=) */
    double start_heading;        /* radians about the up axis */
    ab_scene_object *objects;
    int nobjects;
    ab_script_step *steps;
    int nsteps;
    ab_bake_features features;
    int features_set;            /* bit mask of features the file mentions */
} ab_scene;

/* Fills every zero feature parameter with the reference value scaled by
 * `height` (the character's standing height in scene units): the reference
 * character stands 3.3 units tall (66.7 BVH units at scale 0.05), so a value
 * v becomes v * height / 3.3. */
void ab_scene_defaults(ab_bake_features *f, double height);

#endif
