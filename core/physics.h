/* Collision scene, character controller, queries and dynamic bones on Bullet.
 *
 * The one module that knows Bullet (core/physics.cc, a C++ shim behind this
 * plain C header: opaque handles, no C++ type and no exception crosses it).
 * Bullet runs in single precision; values cross this boundary in double
 * (ab_v3, ab_quat) and are converted here. Every entry point validates its
 * inputs: a NaN or infinite number gives AB_E_NUMBER, a size, mass or limit
 * out of range AB_E_RANGE, an unknown handle AB_E_UNKNOWN, a handle of the
 * wrong kind AB_E_MISMATCH, a NULL world or required pointer AB_E_USAGE, a
 * failed allocation AB_E_NOMEM; nothing is changed by a call that fails. The
 * getters without an ab_err need a valid, non-NULL world.
 *
 * Determinism: one btDiscreteDynamicsWorld with the sequential impulse
 * solver, no threads, and exactly one fixed tick per ab_phys_step. The same
 * calls in the same order give bit-identical results, in one process or
 * across processes. Query results are sorted, so they do not depend on
 * Bullet's internal visiting order.
 *
 * Objects. Everything added to a world gets a handle (0, 1, 2, ... in the
 * order of creation, shared by static objects and bodies), a kind and a
 * caller-chosen integer id, and lives until the world is destroyed (there is
 * no removal). Kinds:
 *   static     boxes, infinite planes, triangle meshes: the scene;
 *   kinematic  bodies the caller moves every step (animated bones); they
 *              push dynamic bodies and are never pushed;
 *   dynamic    simulated bodies (dynamic bones such as a skirt), each hung
 *              from a parent body by a 6-DoF spring joint.
 * Characters (ab_phys_character) are not objects: they are swept capsules
 * that collide with static objects only (bodies pass through them), and
 * queries never see them.
 *
 * Collision filtering (Bullet groups and masks, fixed):
 *   static     touches dynamic bodies;
 *   kinematic  touches dynamic bodies (an AB_PHYS_SHAPE_NONE kinematic body
 *              is an anchor that touches nothing);
 *   dynamic    touches static objects and kinematic bodies, never another
 *              dynamic body and never its own parent (its joint disables
 *              that pair);
 *   queries    see the kinds their mask names.
 * So a skirt of dynamic bodies on a hip anchor collides with the scene and
 * with kinematic leg capsules, not with itself or the hip.
 *
 * Units. Lengths, positions, speeds and accelerations are the caller's
 * (scene units), times are seconds; the world's `unit` says how many metres
 * one of them is. Inside, the world runs in metres: Bullet's tolerances are
 * absolute lengths made for metre-sized things (its GJK stops within 0.001,
 * contacts break at 0.02, edges are rounded by the margin), so the same
 * scene in centimetres or in metres meets them alike. Every length is
 * converted once where it comes in and once where it goes out. Masses are
 * kg and torques N m in every unit; the limits and defaults below that are
 * lengths are metres (AB_PHYS_MAX_VALUE and AB_PHYS_MIN_SIZE as well: an
 * error message gives them in the caller's units). */
#ifndef AB_PHYSICS_H
#define AB_PHYSICS_H

#include <stdbool.h>

#include "core/err.h"
#include "core/vecmath.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest absolute coordinate, size (m) or speed (m/s) accepted (Bullet
 * computes in float, whose steps at 1e6 are already 0.06 m). */
#define AB_PHYS_MAX_VALUE 1e6
/* Smallest radius, half extent or character radius accepted, metres. */
#define AB_PHYS_MIN_SIZE 1e-4
/* Defaults: step, gravity (m/s^2), friction and restitution are the
 * reference system's values; the margin is metres. */
#define AB_PHYS_STEP_DEFAULT (1.0 / 60.0)
#define AB_PHYS_GRAVITY_DEFAULT 9.8
#define AB_PHYS_FRICTION_DEFAULT 0.8
#define AB_PHYS_RESTITUTION_DEFAULT 0.2
#define AB_PHYS_MARGIN_DEFAULT 0.01
#define AB_PHYS_ITERATIONS_DEFAULT 10

typedef struct ab_phys_world ab_phys_world;
typedef struct ab_phys_character ab_phys_character;

/* Object kinds; also bits of a query mask. */
typedef enum ab_phys_kind {
    AB_PHYS_STATIC = 1,
    AB_PHYS_KINEMATIC = 2,
    AB_PHYS_DYNAMIC = 4,
} ab_phys_kind;
/* Every kind, for query masks. A mask of 0 means AB_PHYS_STATIC. */
#define AB_PHYS_ALL 7u

/* ------------------------------------------------------------------ world */

typedef struct ab_phys_world_desc {
    /* Metres per unit of every length given to the world or read from it
     * (see Units above), in (0, 1e300]. Default (0): 1. */
    double unit;
    /* Acceleration of dynamic bodies and falling characters, units/s^2.
     * Default (the zero vector): AB_PHYS_GRAVITY_DEFAULT m/s^2 down the up
     * axis. Set `weightless` for no gravity at all. */
    ab_v3 gravity;
    bool weightless;
    /* Seconds per tick, in (0, 1]. Default: 1/60. */
    double step;
    /* Up axis: 1 = +Y, 2 = +Z. Default (0): 1. Characters stand along it. */
    int up;
    /* Sequential impulse solver iterations per tick, 1..1000. Default: 10. */
    int solver_iterations;
    /* Collision margin of static boxes and meshes, units, within 1e-6..1e3
     * m. A box keeps its size (Bullet rounds its edges by the margin,
     * capped at a quarter of its smallest half extent); a mesh surface is
     * thickened by it for contacts and sweeps (rays see the bare
     * triangles). Default: AB_PHYS_MARGIN_DEFAULT (0.01 m). */
    double margin;
} ab_phys_world_desc;

/* Creates a world; desc may be NULL for every default. *out is NULL on
 * failure. */
bool ab_phys_world_create(const ab_phys_world_desc *desc, ab_phys_world **out, ab_err *err);
/* Frees the world and everything in it (objects, characters, copies of mesh
 * data). NULL is allowed. */
void ab_phys_world_destroy(ab_phys_world *w);

/* The effective settings (defaults filled in). */
double ab_phys_world_step_length(const ab_phys_world *w); /* seconds */
ab_v3 ab_phys_world_up(const ab_phys_world *w);           /* unit up vector */
ab_v3 ab_phys_world_gravity(const ab_phys_world *w);     /* units/s^2 */
double ab_phys_world_unit(const ab_phys_world *w);       /* metres per unit */
/* Ticks taken by ab_phys_step so far. */
long ab_phys_world_ticks(const ab_phys_world *w);
/* Number of objects (static + bodies); handles run from 0 to this - 1. */
int ab_phys_object_count(const ab_phys_world *w);
/* Kind and id of object `handle`; false + AB_E_UNKNOWN for a bad handle.
 * Either output may be NULL. */
bool ab_phys_object_info(const ab_phys_world *w, int handle, ab_phys_kind *kind, int *id,
                         ab_err *err);

/* Advances the bodies by exactly one fixed tick (stepSimulation(step, 1,
 * step)): kinematic bodies reach the poses given to ab_phys_kinematic_move
 * (with the velocity that motion implies), dynamic bodies and their joints
 * are solved. Characters are not moved here (ab_phys_character_move).
 * Fails with AB_E_FAILED, and the world should be dropped, if a dynamic
 * body's transform or velocity stops being finite. */
bool ab_phys_step(ab_phys_world *w, ab_err *err);

/* ------------------------------------------------------ static geometry */

/* Surface response. A zeroed struct (set = false) means the defaults. Where
 * two surfaces meet, Bullet multiplies their frictions and their
 * restitutions. */
typedef struct ab_phys_material {
    bool set;           /* false: friction 0.8 and restitution 0.2 */
    double friction;    /* >= 0, at most 100 */
    double restitution; /* in [0, 1] */
} ab_phys_material;

/* A box: half extents along its local axes, placed by position + rotation.
 * A zero quaternion means identity; any other is normalised. */
typedef struct ab_phys_box {
    ab_v3 half_extents; /* each in [AB_PHYS_MIN_SIZE, AB_PHYS_MAX_VALUE] */
    ab_v3 position;
    ab_quat rotation;
    ab_phys_material material;
    int id;
} ab_phys_box;

/* An infinite plane: points p with dot(normal, p) = constant; the solid side
 * is behind it (-normal). normal is normalised and must not be zero. */
typedef struct ab_phys_plane {
    ab_v3 normal;
    double constant;
    ab_phys_material material;
    int id;
} ab_phys_plane;

/* A triangle mesh (a surface, no inside: both faces collide). Vertices are
 * scaled, rotated, then translated: world = position + rotation * (scale *
 * v). The data is copied (the caller's arrays may go after the call).
 * Triangles of (nearly) zero area are dropped; a mesh left with none fails
 * with AB_E_RANGE. At most 1<<24 vertices and triangles. */
typedef struct ab_phys_mesh {
    const double *vertices; /* 3 per vertex (x, y, z) */
    int nvertices;
    const int *indices;     /* 3 per triangle, each in [0, nvertices) */
    int ntriangles;
    ab_v3 position;
    ab_quat rotation;       /* zero = identity */
    ab_v3 scale;            /* Default (zero vector): 1 1 1; no component 0 */
    ab_phys_material material;
    int id;
} ab_phys_mesh;

/* Each adds one static object; *handle (may be NULL) receives its handle. */
bool ab_phys_add_box(ab_phys_world *w, const ab_phys_box *box, int *handle, ab_err *err);
bool ab_phys_add_plane(ab_phys_world *w, const ab_phys_plane *plane, int *handle, ab_err *err);
bool ab_phys_add_mesh(ab_phys_world *w, const ab_phys_mesh *mesh, int *handle, ab_err *err);
/* Triangles a mesh object kept (degenerate ones dropped); -1 for a handle
 * that is not a mesh. */
int ab_phys_mesh_triangles(const ab_phys_world *w, int handle);

/* --------------------------------------------------------------- bodies */

typedef enum ab_phys_shape_type {
    AB_PHYS_SHAPE_NONE = 0, /* kinematic anchors only: collides with nothing */
    AB_PHYS_SHAPE_SPHERE,
    AB_PHYS_SHAPE_CAPSULE,
    AB_PHYS_SHAPE_BOX,
} ab_phys_shape_type;

/* A body's collision shape, placed in the body frame by offset + rotation
 * (so the body frame can be a bone's joint frame while the shape sits along
 * the bone). A capsule's axis is its local Y: a segment from -half_height
 * to +half_height swept by `radius`, so its full length is
 * 2 * (half_height + radius). Dynamic bodies have their centre of mass at
 * the shape centre. */
typedef struct ab_phys_shape {
    ab_phys_shape_type type;
    double radius;      /* sphere, capsule: [AB_PHYS_MIN_SIZE, AB_PHYS_MAX_VALUE] */
    double half_height; /* capsule: [0, AB_PHYS_MAX_VALUE] */
    ab_v3 half_extents; /* box: each [AB_PHYS_MIN_SIZE, AB_PHYS_MAX_VALUE] */
    ab_v3 offset;       /* shape centre in the body frame. Default: origin */
    ab_quat rotation;   /* shape axes in the body frame; zero = identity */
} ab_phys_shape;

/* A kinematic body: the caller sets its pose every step. */
typedef struct ab_phys_kinematic_desc {
    ab_phys_shape shape;   /* AB_PHYS_SHAPE_NONE for an anchor */
    ab_v3 position;        /* body frame in the world */
    ab_quat rotation;      /* zero = identity */
    ab_phys_material material;
    int id;
} ab_phys_kinematic_desc;

bool ab_phys_add_kinematic(ab_phys_world *w, const ab_phys_kinematic_desc *desc, int *handle,
                           ab_err *err);
/* Where kinematic body `handle`'s frame is at the end of the next
 * ab_phys_step. It stays where it is until then; during that step it moves
 * there with the linear and angular velocity that takes it from its last
 * pose, so the dynamic bodies it meets on the way get pushed (contacts
 * between them are made from 0.1 m apart, and its bounding box covers the
 * whole move). A kinematic body not moved before a step stands still in
 * it. A zero quaternion means identity. */
bool ab_phys_kinematic_move(ab_phys_world *w, int handle, ab_v3 position, ab_quat rotation,
                            ab_err *err);
/* Puts the body there at once with zero velocity (no push): for the first
 * frame or a cut. */
bool ab_phys_kinematic_teleport(ab_phys_world *w, int handle, ab_v3 position, ab_quat rotation,
                                ab_err *err);

/* The joint that hangs a dynamic body from its parent: a
 * btGeneric6DofSpring2Constraint whose frame is the dynamic body's frame at
 * creation (fixed in both bodies from then on), rotation order XYZ. Linear
 * motion is locked. Angles are about the joint frame's X, Y, Z; a zero angle
 * on every axis is the pose at creation, which is also where the springs
 * pull back to. Springs act with the stiffness given: Bullet's stiffness
 * limiter, which would cut the reference's 50 to about 37 for a skirt
 * capsule at 60 Hz, is off (keep stiffness * step^2 / I below ~1, I the
 * body's moment of inertia about the joint, for a stable spring); its
 * damping limiter stays on. The angular limits hold after every step: the
 * solver's limit rows are no stronger than a contact, so a kinematic body
 * (or a jerked parent) can drive a body past them, and ab_phys_step then
 * turns it back to the nearest pose inside them about its joint point and
 * stops its turning further out. It may then overlap what pushed it, and
 * while it overlaps a kinematic body (by more than 2 mm) it stays at the
 * limits it was at when the step began: deep in a capsule, a contact's
 * normal no longer says where the push came from. The
 * linear lock is the solver's alone: a hard push can pull the joint point
 * off its place for a while. Angles count as Bullet counts them, against
 * the right-hand turn about their axis.
 * A zeroed struct (set = false) means the reference skirt's values:
 *   lower     = (-0.5, -0.1, 0) rad     upper  = (0.35, 0.1, 0) rad
 *   stiffness = (50, 50, 0) per rad     damping = (5, 5, 0) per rad/s
 * i.e. X in [-0.5, 0.35], Y in [-0.1, 0.1], Z locked, springs on X and Y. */
typedef struct ab_phys_joint {
    bool set;
    /* lower == upper locks an axis. X and Z within [-pi, pi], Y within
     * [-pi/2, pi/2] (Bullet's XYZ order); lower <= upper. */
    double lower[3], upper[3];
    /* N m whatever the world's unit (the moment of inertia it acts on is
     * in kg m^2), so a body swings alike in every unit. */
    double stiffness[3]; /* torque per radian, [0, 1e6]; 0 = no spring */
    double damping[3];   /* torque per radian per second, [0, 1e6] */
} ab_phys_joint;

/* The reference joint as a filled-in struct (set = true), for callers that
 * want to change one value. */
ab_phys_joint ab_phys_joint_default(void);

typedef struct ab_phys_dynamic_desc {
    int parent;            /* handle of a kinematic or dynamic body */
    ab_phys_shape shape;   /* sphere, capsule or box (not NONE) */
    double mass;           /* (0, AB_PHYS_MAX_VALUE] */
    ab_v3 position;        /* body frame = joint frame at creation */
    ab_quat rotation;      /* zero = identity */
    ab_phys_joint joint;
    ab_phys_material material;
    /* Bullet's velocity damping per second, [0, 1]. Default: 0. */
    double linear_damping, angular_damping;
    int id;
} ab_phys_dynamic_desc;

/* Adds a simulated body hung from desc->parent (see ab_phys_joint). It never
 * sleeps. */
bool ab_phys_add_dynamic(ab_phys_world *w, const ab_phys_dynamic_desc *desc, int *handle,
                         ab_err *err);

/* World pose of a body's frame (kinematic or dynamic) after the last step:
 * for a dynamic bone, its joint position and rotation. Either output may be
 * NULL. */
bool ab_phys_body_transform(const ab_phys_world *w, int handle, ab_v3 *position,
                            ab_quat *rotation, ab_err *err);
/* Linear velocity of the shape centre and angular velocity (rad/s, world
 * axes) of a body over the last step. Either output may be NULL. */
bool ab_phys_body_velocity(const ab_phys_world *w, int handle, ab_v3 *linear, ab_v3 *angular,
                           ab_err *err);
/* Joint angles (X, Y, Z, radians, as the limits see them) of dynamic body
 * `handle` relative to its parent, from the current transforms. */
bool ab_phys_body_angles(const ab_phys_world *w, int handle, double angles[3], ab_err *err);

/* -------------------------------------------------------------- queries */

/* A ray hit. found = false (and the rest zeroed, handle and id -1) when the
 * ray hit nothing. */
typedef struct ab_phys_hit {
    bool found;
    ab_v3 point;     /* where the ray meets the surface */
    ab_v3 normal;    /* unit surface normal, facing the ray's start */
    double fraction; /* in [0, 1]: point = from + fraction * (to - from) */
    double distance; /* fraction * |to - from| */
    int handle, id;
    ab_phys_kind kind;
} ab_phys_hit;

/* Closest hit of the segment from -> to among the kinds in `mask` (0 =
 * static only). Triangles are hit from either side. A ray that starts
 * inside a box, sphere or capsule does not hit that object. from == to hits
 * nothing. Ties in distance go to the lower handle. Accuracy: planes, boxes
 * and triangles to float precision; round shapes (bodies) to about 0.002
 * m (Bullet's GJK cast). Bodies are seen where the last step (or the
 * last kinematic move) put them. */
bool ab_phys_ray(const ab_phys_world *w, ab_v3 from, ab_v3 to, unsigned mask, ab_phys_hit *hit,
                 ab_err *err);

/* A contact between a query shape and an object. */
typedef struct ab_phys_contact {
    ab_v3 point;     /* closest point on the object's surface */
    ab_v3 normal;    /* unit, from the object's surface towards the query shape */
    /* Sphere queries: signed distance from the sphere's centre to the
     * surface (negative when the centre is inside a solid). Shape queries:
     * the gap between the surfaces, negative when they overlap (its
     * magnitude is the penetration depth). */
    double distance;
    int handle, id;
    ab_phys_kind kind;
} ab_phys_contact;

/* Surfaces within `radius` of `centre` (a temporary btSphereShape through
 * contactTest) among the kinds in `mask` (0 = static only): one contact per
 * box, plane or body in reach and one per mesh triangle in reach (so a flat
 * mesh wall can give several, each the closest point of its triangle; the
 * first is the closest point of the wall).
 * *count receives the number found; the first min(count, cap) of them,
 * sorted by distance, then handle, then point and normal coordinates, go to
 * out (which may be NULL when cap is 0). */
bool ab_phys_sphere_query(ab_phys_world *w, ab_v3 centre, double radius, unsigned mask,
                          ab_phys_contact *out, int cap, int *count, ab_err *err);

/* Contacts of `shape` placed at position + rotation (a body frame, as for
 * bodies) with the kinds in `mask` (0 = static only), touching or
 * overlapping (distance <= 0 only), sorted as for ab_phys_sphere_query. */
bool ab_phys_shape_contacts(ab_phys_world *w, const ab_phys_shape *shape, ab_v3 position,
                            ab_quat rotation, unsigned mask, ab_phys_contact *out, int cap,
                            int *count, ab_err *err);

/* Deepest penetration of `shape` (at position + rotation) into the kinds in
 * `mask` (0 = static only): *depth >= 0 (0 when it touches nothing);
 * *deepest (may be NULL) receives that contact (handle -1 when none). Meshes
 * are surfaces: a shape wholly inside a closed mesh touches no triangle and
 * reports 0. */
bool ab_phys_penetration(ab_phys_world *w, const ab_phys_shape *shape, ab_v3 position,
                         ab_quat rotation, unsigned mask, double *depth,
                         ab_phys_contact *deepest, ab_err *err);
/* The same for body `handle` at its current pose (an anchor reports 0). */
bool ab_phys_body_penetration(ab_phys_world *w, int handle, unsigned mask, double *depth,
                              ab_phys_contact *deepest, ab_err *err);

/* ------------------------------------------------------------ character */

/* A kinematic capsule standing along the up axis, moved by sweeps against
 * static geometry (convexSweepTest; no Bullet body, no dynamics). */
typedef struct ab_phys_character_desc {
    double radius;      /* [AB_PHYS_MIN_SIZE, AB_PHYS_MAX_VALUE] */
    double height;      /* whole capsule, caps included, >= 2 * radius */
    ab_v3 position;     /* foot point: the lowest point of the capsule */
    /* Highest ledge walked onto without a jump, and the deepest drop
     * followed down without falling (plus the slope allowance, see
     * ab_phys_character_move), units, in [0, height / 2].
     * Default (0): 0.5 * radius; pass a tiny value for none. */
    double step_height;
    /* Steepest walkable slope, radians, in [0.001, pi/2 - 0.001].
     * Default (0): 45 deg. */
    double max_slope;
    /* Gap kept to surfaces, units, in (0, radius / 2]. Default: 0.01 *
     * radius, at least 0.002 m (Bullet's sweeps stop within 0.001 m). */
    double skin;
} ab_phys_character_desc;

typedef struct ab_phys_character_state {
    ab_v3 position;        /* foot point */
    ab_v3 velocity;        /* (position - position before the last move) / step */
    double vertical_speed; /* integrated speed along up while airborne; 0 grounded */
    bool grounded;         /* standing on a walkable surface */
    bool landed;           /* came down onto the ground during the last move */
    double impact_speed;   /* when landed: speed along -up at touch-down, >= 0 */
    bool blocked;          /* the horizontal motion hit a wall in the last move */
    ab_v3 ground_normal;   /* grounded: normal of the support; else up */
    int ground_handle;     /* grounded: handle of the support; else -1 */
    int ground_id;         /* grounded: id of the support; else -1 */
    double air_time;       /* seconds airborne so far (0 grounded) */
} ab_phys_character_state;

/* Adds a character owned by the world (freed with it). It starts grounded
 * when walkable ground lies within step_height below its feet (it is not
 * moved until the first ab_phys_character_move). */
bool ab_phys_character_add(ab_phys_world *w, const ab_phys_character_desc *desc,
                           ab_phys_character **out, ab_err *err);

/* One tick of the world's step length. `velocity` is the desired velocity;
 * its up component is ignored (the controller owns vertical motion); the
 * character follows it on the ground and in the air (full air control).
 * `jump_speed` > 0 while grounded takes off with that speed along up
 * (ignored in the air; 0 = no jump). Falls use the gravity's component
 * along up. "Walkable" means a contact normal within max_slope of up.
 * Per tick:
 *   - the capsule is first pushed out of static geometry it overlaps or
 *     nearly touches, back to the skin gap (it rests `skin` above boxes and
 *     planes, skin + margin above meshes);
 *   - grounded: sweep up by step_height, sweep the horizontal motion with
 *     sliding (steep normals are flattened to horizontal, so walls are slid
 *     along and never climbed; walkable slopes are followed; in a corner it
 *     stops), then sweep down by the height gained plus step_height plus
 *     |motion| * tan(max_slope). A walkable hit keeps it grounded there,
 *     and so does a steep one, after the lift, on a corner ahead, above the
 *     feet by up to step_height, past which a short ray finds walkable
 *     ground (the round bottom on a stair's nosing): it steps onto ledges
 *     up to step_height, follows slopes, and follows
 *     drops that small without a landing. When the lifted move slid along
 *     something (or found no ground) the same move is also tried without
 *     the lift, and the one that got further on walkable ground wins. No
 *     walkable ground in reach: it stays at its height and starts falling
 *     with zero vertical speed. At a ledge the round bottom follows the
 *     edge down until the contact normal passes max_slope (r (1 - cos 45)
 *     below the top by default), and falls from there;
 *   - airborne: the horizontal motion with sliding, then the vertical
 *     motion of constant acceleration (exact for one tick: v t + g t^2 / 2);
 *     a walkable hit going down lands it, with impact_speed from
 *     v^2 = v0^2 + 2 g s over the distance s fallen in the tick, so a drop
 *     of h from rest lands at sqrt(2 g h); a steep hit slides along it
 *     (removing the speed into it), a ceiling stops the rise.
 * state (may be NULL) receives the result, as ab_phys_character_get. */
bool ab_phys_character_move(ab_phys_world *w, ab_phys_character *c, ab_v3 velocity,
                            double jump_speed, ab_phys_character_state *state, ab_err *err);
/* The state after the last move (or after creation / teleport). */
void ab_phys_character_get(const ab_phys_character *c, ab_phys_character_state *state);
/* Moves the feet to `position` at once, vertical speed 0, grounded as at
 * creation. */
bool ab_phys_character_teleport(ab_phys_world *w, ab_phys_character *c, ab_v3 position,
                                ab_err *err);

#ifdef __cplusplus
}
#endif

#endif
