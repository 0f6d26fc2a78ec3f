/* The skirt: dynamic bones (rest joints without an alias) driven by Bullet.
 *
 * Each dynamic bone gets a capsule body (skirt_radius, skirt_half_height,
 * skirt_mass) along the bone, ending at its tip, hung from a kinematic anchor that follows its
 * parent joint, by a 6-DoF spring joint: linear motion locked, rotation
 * about the joint frame's X in [skirt_x_min, skirt_x_max] and Y in
 * [skirt_y_min, skirt_y_max], Z locked, springs (skirt_stiffness,
 * skirt_damping) on X and Y pulling back to the animated pose. The joint
 * frame's Z runs up the bone (from its tip to its joint), X is the
 * character's left, Y completes it: X swings the bone forward and back, Y
 * sideways, as the reference system set its skirt up. The thighs and shins
 * are kinematic capsules (0.02 H) the skirt collides with, as it does with
 * the scene; where one pushes a bone against its limits the limits win
 * (ab_phys_step holds them, and keeps a bone a leg overlaps at them), so the
 * written rotations and the angles stay inside them. A body whose end next
 * to its joint lies inside a leg at rest is shortened there until it is
 * clear, so the skirt does not start in the legs. Only the bodies'
 * rotations drive the bones: their positions stay where the skeleton puts
 * them, so the skirt never stretches. */
#ifndef AB_SKIRT_H
#define AB_SKIRT_H

#include "core/bake.h"
#include "core/physics.h"

#define AB_SKIRT_MAX 64

typedef struct ab_skirt {
    int n;                          /* dynamic bones */
    int joint[AB_SKIRT_MAX], parent[AB_SKIRT_MAX];
    int body[AB_SKIRT_MAX];         /* physics handles */
    int anchor[AB_SKIRT_MAX];       /* kinematic anchor per distinct parent */
    ab_quat offset[AB_SKIRT_MAX];   /* joint model rotation -> body rotation */
    double angles[AB_SKIRT_MAX][3];
    int nlegs;
    int leg_joint[4], leg_body[4];
    double leg_radius;
    bool started;
} ab_skirt;

/* Creates the bodies from the first frame's scene-space model pose. */
bool ab_skirt_init(ab_skirt *k, const ab_bake_character *ch, const ab_bake_features *f,
                   ab_phys_world *w, const ab_xform *model, ab_v3 left, double height, ab_err *err);
/* One physics tick: moves the anchors and legs to `model` (the tick's pose
 * after IK), steps the world once (step = false: not at all, for the state
 * at time 0), and writes the dynamic bones' local rotations into `local`.
 * One move per step: a kinematic body reaches its pose over the next step
 * and stands still in the steps after, so moving once for several steps
 * would jerk the legs and the anchors the skirt hangs from. */
bool ab_skirt_tick(ab_skirt *k, ab_phys_world *w, const ab_xform *model, bool step, ab_xform *local,
                   ab_err *err);
/* Smallest gap between a skirt body and a leg capsule (negative = overlap). */
bool ab_skirt_leg_gap(ab_skirt *k, ab_phys_world *w, double *gap, ab_err *err);

#endif
