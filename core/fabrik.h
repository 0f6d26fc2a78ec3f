/* FABRIK inverse kinematics (Forward And Backward Reaching IK, Aristidou and
 * Lasenby 2011) on a skeleton, with several end effectors, joint limits and
 * pole targets.
 *
 * A job names the inputs (skeleton, local pose, effectors, limits, poles,
 * options) and the outputs (local pose, per-effector error and reached
 * flag, stats). ab_fabrik_plan_build turns the job's structure (which joints
 * carry effectors, their chain lengths, the limits, which joints carry
 * poles) into a plan: the chains, sub-bases and a workspace sized once.
 * ab_fabrik_run then solves one pose with it and never allocates, so a bake
 * builds one plan and runs it every frame, changing the pose, targets,
 * orientations, weights and pole positions in between. ab_fabrik_solve does
 * both at once in a scratch arena.
 *
 * Space: targets, orientations and poles are in model space: the space
 * ab_pose_to_model computes with `root` applied (the positions `anim-bake
 * positions` prints: the BVH's own axes and units, root translation
 * included). A target is where the effector joint's ORIGIN goes (R_HAND's
 * target moves the wrist). Units are the skeleton's.
 *
 * Chains and sub-bases. Effector e pulls the bones from its joint up
 * `chain` bones (0: up to the root); the bones pulled by any effector are
 * "on a chain" and their joints are the solver's. The top joint of a set of
 * connected chains is its anchor: its position stays where the pose (and
 * any chain solved above it) puts it, its rotation is solved. A joint with
 * chains in two or more child subtrees is a sub-base; sub-bases nest (both
 * hands, both feet and the head give sub-bases at chest and hip). Joints
 * off every chain (side branches) keep their local transforms, so they move
 * rigidly with their parent. Groups of chains that do not touch are solved
 * one after another, parents first.
 *
 * One iteration = a forward pass (from the effectors to the anchor: each
 * chain is pulled to its target, every joint drawn toward where it was at
 * its bone's length from its child; a sub-base goes to the weighted
 * centroid of the positions its child chains propose, each child chain's
 * weight being the sum of its effectors' weights) and a backward pass (from
 * the anchor out: every bone is laid back at its length). A sub-base and its
 * children are one rigid body: its proposal from each child chain keeps the
 * body's rotation, and in the backward pass its rotation is the
 * least-squares best fit to where its child chains want their first joints
 * (core/rotfit.h; Newton steps from its rotation of the last pass, stopped
 * once a step is below 0.2 rad: what is left is of the order of that
 * step's square, and the steps shrink as the solve converges), so the
 * offsets between its children never change (no chest->neck or
 * chest->collar collapse).
 *
 * Acceleration. Plain FABRIK converges linearly, slowly for nearly straight
 * chains and where sub-bases average. Each group keeps a Broyden (secant)
 * estimate of how its effector joints answer the points the forward pass
 * aims them at, and from the second iteration on aims at the point that
 * estimate says lands them on their targets; the aim never strays more
 * than 31 times the remaining error from the joint. A single chain with
 * no limits or poles, whose answer to a first pull falls short of it,
 * aims its first pass 1.5 times the error past the joint (an accelerated
 * step: without progress the solve goes on plain). A group with no
 * poles whose anchor is a sub-base (the hip of hands and feet)
 * starts its estimate at 1.16 times the identity rather than the identity
 * (the anchor's rotation is a compromise of its chains, so each effector
 * answers a pull with less than the pull), until a step without
 * progress restarts it as the identity. The solved pose is
 * still a FABRIK pose (every pass keeps lengths, limits and rigid bodies);
 * only the number of iterations changes, and, where a chain has many
 * solutions, which of them it ends on: job.plain turns acceleration off
 * for solves that must vary continuously with their targets.
 *
 * Stopping. A group's summed error is the sum of its effectors' distances
 * to their targets, each weighted by its weight over the group's largest
 * (the plain sum when the weights are equal). The loop stops when every
 * effector is within tolerance (reached), at the iteration cap, or on no
 * progress: a plain iteration whose summed error is not below the best so
 * far (the input's or an earlier iterate's) by at least tolerance/100
 * (conflicting or unreachable targets); after an accelerated iteration
 * that does so the solve goes on plain, with a shorter allowed aim. A
 * group with limits whose best iterate, at such a plain stall, has joints
 * on a bound of their limits (limits can park a chain there, each pass
 * pulling the joints against the bounds they sit on) goes on from that
 * iterate with those joints turned most of the way back into their ranges
 * (ab_limit_ease), at most twice a solve (not with job.plain); an
 * iterate after such a step that does not beat the best ends the solve. Iterates need not improve (limits can make them
 * oscillate): unless the last one reached every target, the group ends on
 * its best iterate (the lowest summed error met; the input pose when none
 * beat it, unless the input is outside a limit of a joint the solver turns:
 * then any iterate beats it, so the result is within the limits), so a higher cap never gives a higher summed error (unless it
 * reaches every target). Stats count the iterations run. A group whose
 * effectors are all within tolerance at the start, with the joints the
 * solver turns within their limits, is not iterated: 0
 * iterations, and its joints' local transforms are bit-for-bit the input,
 * except that an effector joint with no chain below it whose effector
 * gives an orientation takes it (its model rotation becomes the
 * orientation, limited by the joint's limit, as below; the joints under it
 * turn with it). A group made of a single chain whose
 * target lies at or beyond the chain's full reach from the anchor is
 * stretched straight toward it in one pass (as far as limits allow) and
 * stops there (1 iteration).
 *
 * Rotations. A solved joint with one child on a chain takes the minimal
 * rotation from its input bone direction to its solved one, applied on top
 * of its input model rotation, so twist about the bone survives; a sub-base
 * takes its best-fit rotation. An effector joint with no chain below it
 * keeps its local rotation (it turns with its parent), unless the effector
 * gives an orientation: then its model rotation becomes that orientation
 * (limited by the joint's limit, if any). Only rotations change: local
 * translations and scales stay as the input has them, so bone lengths are
 * exact, and forward kinematics of the output reproduces the solved joint
 * positions (to rounding; out_positions gives the solver's, whose bone
 * lengths are good to 1e-8 relative on the fast square root path of
 * core/rsqrt.h, and to rounding with exact_math).
 *
 * Limits (core/limits.h) apply to the solved joints (those the solver
 * rotates) in both passes, as in the FABRIK paper: the forward pass turns
 * each bone into its joint's limit in the frame its parent had after the
 * last backward pass (hinges everywhere; a cone about the bone only under
 * the group's anchor or a sub-base, where that frame is still the one the
 * backward pass will use), and the backward pass clamps every rotation it
 * sets, so the result satisfies them; limits of other joints are not
 * looked at.
 * A hinge bends only in its plane, which turns with the joint above it, so
 * the parent of a hinged joint takes the twist about its own bone that puts
 * the hinge's plane through where the hinged bone wants to go (within the
 * parent's own limit). Where the hinged joint has one child on the chain
 * and no effector of its own (a knee over the foot, an elbow over the
 * hand), the backward pass solves the two bones together: the hinge angle
 * is one that puts the child at its forward position's distance from the
 * upper joint (the triangle of the two bones; of two such angles, one
 * within range, the nearer the last pass's, and on a tie the positive
 * one), and the upper joint takes the minimal turn from its rotation of
 * the last pass that aims the limb there, so the child lands on its
 * forward position; with a pole on the hinged joint, the upper joint
 * also turns about the limb's line as far as puts the hinged joint in the
 * pole's half-plane; when the upper joint's limit moves it, the hinged
 * bone aims from where it is. Elsewhere, a pole on joint B (a knee or elbow: B on a chain
 * with exactly one child C on it and its parent A on it too) places B, in
 * every backward pass, where the triangle of its two bones over the
 * distance from A to C puts it in the half-plane of the pole: A, B, C and
 * the pole lie in one plane with B on the pole's side.
 *
 * A single chain without limits or poles that lies straight, its target
 * on its line (within a thousandth of its reach) and nearer than its
 * reach, starts its passes bent a little toward the target's side (each
 * bone a tenth of a radian more than the one above it): along the line no
 * pull would bend it.
 *
 * Degenerate input gives finite output, never NaN: a joint whose only bone
 * on a chain has zero length keeps its local rotation, unless the joint
 * below it is a limb's hinge, whose plane it turns toward the target (a
 * sub-base whose bones are all zero keeps its model rotation); a target on a joint or on
 * the anchor, or effectors that share a target, are solved like any other;
 * normalising a zero vector falls back to the bone's previous direction.
 * Effectors on one joint pull toward the weighted mean of their targets.
 * NaN or Inf in the inputs is rejected by validation (AB_E_NUMBER):
 * targets, orientations, weights, poles, the root transform and the pose
 * (ab_fabrik_run checks the pose entries it reads: the solved joints and
 * their ancestors; other entries are copied through). */
#ifndef AB_FABRIK_H
#define AB_FABRIK_H

#include "core/limits.h"
#include "core/skel.h"

#define AB_FABRIK_DEFAULT_ITERATIONS 16
#define AB_FABRIK_DEFAULT_TOLERANCE 1e-3
/* Largest target or pole coordinate accepted (in absolute value): the
 * solver squares distances, and beyond this they would overflow. */
#define AB_FABRIK_MAX_COORD 1e150
/* Largest iteration cap accepted. */
#define AB_FABRIK_MAX_ITERATIONS 100000

typedef struct ab_fabrik_effector {
    int joint;        /* skeleton index of the joint whose origin is pulled; not a root */
    ab_v3 target;     /* model space */
    int has_orient;   /* nonzero: `orient` is the joint's model rotation wanted */
    ab_quat orient;   /* model space, any nonzero length (normalised) */
    double weight;    /* pull in a sub-base's centroid and share of the summed
                         error, >= 0 (0 counts as 1). Default: 1 */
    int chain;        /* bones pulled from the joint upward, >= 0; 0 or more than
                         the joint's depth = up to the root. Default: 0 */
} ab_fabrik_effector;

typedef struct ab_fabrik_pole {
    int joint;        /* the middle joint (knee, elbow) */
    ab_v3 target;     /* model space */
} ab_fabrik_pole;

typedef struct ab_fabrik_stats {
    int iterations;   /* iterations of the busiest group; 0 when no group iterated
                         (every target within tolerance at the start) */
    int reached;      /* effectors within tolerance at the end */
    double max_error; /* largest effector distance from its target at the end */
} ab_fabrik_stats;

typedef struct ab_fabrik_job {
    /* Inputs (read only; the caller owns them). */
    const ab_skel *skel;
    const ab_xform *pose;        /* input local pose, skel->count entries */
    const ab_xform *root;        /* transform above every root joint; NULL = identity */
    const ab_fabrik_effector *effectors;
    int neffectors;              /* 0 is allowed: the output is the input */
    const ab_joint_limit *limits; /* NULL or nlimits == skel->count entries */
    int nlimits;
    const ab_fabrik_pole *poles;
    int npoles;
    int iterations;              /* cap, 0..AB_FABRIK_MAX_ITERATIONS. Default: 16 */
    double tolerance;            /* reach distance in skeleton units, >= 0. Default: 1e-3 */
    int exact_math;              /* nonzero: the passes take every bone length by sqrt
                                    and division, also on CPUs with AVX-512 (see
                                    core/rsqrt.h). Default: 0 */
    int plain;                   /* nonzero: plain FABRIK iterations only, no effector
                                    acceleration. An accelerated solve of a redundant
                                    chain (more joints than the target fixes) may land
                                    on another of its many solutions when the target
                                    moves a little; plain iterations from the same
                                    input land near each other, so poses solved frame
                                    by frame do not jump (animation). It needs more
                                    iterations. Default: 0 */

    /* Outputs (caller-owned storage). */
    ab_xform *out_pose;          /* out_count >= skel->count entries; may be `pose` itself */
    int out_count;
    ab_v3 *out_positions;        /* NULL or out_count entries: model-space joint positions
                                    after the solve (the solver's own for the joints it
                                    solves, forward kinematics of out_pose for the rest) */
    double *out_error;           /* NULL or out_neffectors >= neffectors: distance per effector */
    unsigned char *out_reached;  /* NULL or out_neffectors >= neffectors: 1 within tolerance */
    int out_neffectors;
    ab_fabrik_stats *out_stats;  /* NULL or filled */
} ab_fabrik_job;

/* The solver's precomputed chains and its workspace (opaque). */
typedef struct ab_fabrik_plan ab_fabrik_plan;

/* Checks the job: counts, indices, finite values (targets, orientations,
 * weights, poles, pose), option ranges and limit values. AB_E_NUMBER for
 * NaN/Inf, AB_E_RANGE for values out of range, AB_E_USAGE for missing
 * arrays. The message names the effector, pole or joint by index. */
bool ab_fabrik_validate(const ab_fabrik_job *job, ab_err *err);

/* Whether every coordinate of v is within AB_FABRIK_MAX_COORD. */
bool ab_fabrik_coord_ok(ab_v3 v);

/* Validates the job and builds the plan for its structure in arena a (the
 * plan lives as long as the arena). A pole on a joint that is not the middle
 * of two bones on one chain, or a limit with no axis to use, fails here
 * (AB_E_RANGE). */
bool ab_fabrik_plan_build(const ab_fabrik_job *job, ab_arena *a, ab_fabrik_plan **out,
                          ab_err *err);

/* Validates the job, checks that its structure matches the plan's (same
 * skeleton, effector joints and chains, limits array, pole joints: else
 * AB_E_MISMATCH) and solves. No allocation. On failure the outputs are not
 * written. The plan keeps its own copy of the limits: after changing the
 * values in the limits array, build a new plan. A plan serves one run at a
 * time (its workspace is shared). */
bool ab_fabrik_run(const ab_fabrik_job *job, ab_fabrik_plan *plan, ab_err *err);

/* Builds a plan in `scratch`, runs it, and gives the memory back to the
 * arena (ab_arena_restore to where it was). One-off solves; a caller that
 * solves every frame builds a plan once and calls ab_fabrik_run, which
 * does not allocate. */
bool ab_fabrik_solve(const ab_fabrik_job *job, ab_arena *scratch, ab_err *err);

/* Plan facts for tests and diagnostics. */
int ab_fabrik_plan_groups(const ab_fabrik_plan *p);     /* separately solved groups */
/* Writes up to max skeleton indices of the sub-bases (joints with chains in
 * two or more child subtrees), ascending; returns how many there are. */
int ab_fabrik_plan_subbases(const ab_fabrik_plan *p, int *joints, int max);

#endif
