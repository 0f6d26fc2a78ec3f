/* Reach: the procedural IK targets of a physics tick, and the FABRIK solve.
 *
 * Ducking. Rays go up (duck_ray long) from the neck's height under the
 * neck, the head joint and the head's top, and more from points ahead on
 * the path, evenly along duck_lookahead seconds of travel
 * (at least three, at most 0.05 of the height apart, 32 at most), so the
 * duck starts before the obstacle and holds until it is past. Where a
 * ceiling lies less than duck_margin above the top of the head (of its
 * capsule, AB_BAKE_HEAD_RADIUS above the top joint), the head
 * must come down by the difference, the duck d. The duck bends the spine:
 * every joint between the root and the head turns forward about the
 * body's left by the same angle (as far as its limit lets it, 60 degrees
 * at most), the head back by half of the bend below it and the upper arms
 * back by the bend they hang from (the arms hang as the pose has them),
 * by as much as brings the top of the head down by d^2 / 2 (d + 0.03 H);
 * the hips drop by the rest. At the first centimetres of a duck the hips
 * take nearly all of it and the bend's angle grows in proportion to the
 * duck (a head's drop from a bend grows with the square of the angle);
 * at a deep duck the bend takes about half. The head effector aims where
 * the bend puts the head, turned as it has it, so the solve keeps the
 * bend. The bend leads the head forward of the pose's: the probes ahead
 * reach further by the lead of the bend for the duck each one asks for,
 * and a ceiling over where the last tick's bend put the head counts as
 * over the head now. The amount follows as a critically damped spring
 * (ab_follow: it starts and settles without a jerk), but never falls
 * below what the ceiling over the head needs right now.
 *
 * Touching walls. A sphere (touch_radius, centred touch_height above the
 * feet) collects static surfaces. Per side, a contact counts when the
 * direction from the character to it, against its normal, points that way
 * (dot with the side vector > touch_side_dot) and it is within 0.95 of the
 * arm's length from that shoulder; the nearest one wins. The hand target is
 * the wall point nearest to a spot a little ahead of and below the shoulder,
 * refined by a ray, pushed out by the hand's capsule radius; the palm lies
 * flat on the wall (the rest pose's palm, which faces down in a T-pose,
 * turned onto the wall, fingers along the wall ahead). Only that side's hand
 * reaches, never the other; its weight eases in and out over
 * touch_blend_time (the whole of it, by ab_ramp), its palm turning flat
 * ahead of the reach (done at 60% of it); on the way the hand and its
 * fingers keep to the near side of the wall's plane while the wall is
 * there. A hand that loses its wall glides back from where it was, moving
 * on with the body (past the wall's end, its plane no longer holds the
 * hand back). The elbow is drawn down and back by the square of the
 * hand's weight: an arm swung back has its hand near the line from the
 * shoulder to that pole, and drawn there at once the elbow went round the
 * line in a frame.
 *
 * Feet. A ray per foot from foot_ray_up above the ankle, foot_ray_down
 * long, finds the ground (and, where its normal leans, a second ray a
 * little uphill: the more upright normal is the slope, the other a
 * shape's rounded edge). The planted foot's ankle goes to the ground +
 * foot_offset (its foot turned onto the ground's slope) and holds where it
 * came down while the leg can reach it, so it does not slide with the
 * animation (the gait matches its cycle to the speed, so the leg reaches
 * it through the step): the hips come down as far as a held foot needs
 * (a landing's crouch rising, the stand pose taking over at a stop), no
 * faster than HIPS_RISE (0.5 H/s), and for a swinging foot, over the last
 * LAND_AHEAD (0.3 s) before it comes down, as far as the ground under it
 * will need; a held foot behind the body that the leg could reach only
 * with the hips coming down faster takes off (toe-off), and so, walking,
 * does one whose toes the pose lifts off the ground (TOE_OFF) once the
 * other foot is down; it brings them no further down as it lifts, and,
 * walking, keeps where it stood along the way until the pose's swing
 * brings it past (a slow walk's keys carry the foot back faster than the
 * body goes on); standing, a
 * held foot that keeps them more than STAND_STEP lower than the pose
 * would, or that the body has turned more than STEP_TURN (10 degrees)
 * from, steps into the pose (it lets go, lifts by the walk's swing lift as
 * its plant lets go and comes down as it plants again), while the other
 * holds (not let go, its plant more than half in), so one foot at a time.
 * A held foot keeps the heading it landed with (a foot on its way down
 * turns with the body until it is down), its knee's pole turned over its
 * toes so that the hip's twist takes the turn rather than the ankle's
 * limit (which tipped the toes into the floor); walking, the body turning
 * past TURN_HOLD (60 degrees) from it turns it along, and in the second
 * half of its stance lets it go; letting go, it turns to the body's
 * heading as its hold eases out. What the hips do not make up,
 * past 0.98 of the leg, the foot slides after the body, just far enough,
 * when walking, and when running (run factor 0.5 or more) or standing
 * with the other foot holding lets go and lifts off, planting again at
 * the next step (a held foot whose shin or toes meet something beside
 * its ground, a stair's riser, lets go too); in a run's flight no foot is
 * planted. Over level ground (what the swing clears and the ground under
 * the toe within LANDING_LEVEL of the ground under the foot) a foot comes
 * down ahead of its stance: its plant eases in to end as the stance begins
 * (the gait's ab_gait_until_down), so that it is on the ground through all
 * of it, and it holds from the tick it is down; elsewhere (a step's nose
 * ahead or below) it plants as its stance begins. Letting go, the hold
 * eases out by the square of what it has let go, so the foot leaves its
 * ground point as it rises, not along the ground;
 * the swinging foot keeps its animated height, blended toward the ground
 * as it plants, but at least foot_offset + a lift above the ground it
 * clears: a sine over its swing since it lifted off here
 * (ab_gait_swing from swing_from, 0 where it lifted off and
 * where it comes down), foot_swing_lift at its peak in a full run and 0.2
 * of it walking (0.03 H over the ground walking, 0.15 H running), the ground
 * ahead of its toe (0.4 of the height), averaged with weights that rise
 * from the toe and fall to the far end, so that it rises over a step's
 * nose before it gets there, along a smoothstep, and its toes clear that
 * ground as well. Whatever the foot does, its toes keep to the near side
 * of a riser or wall in their way (a ray along the toe's motion) until
 * they have risen over it: a held foot drawn against one stops and lets
 * go, any other is held back, easing off once clear. When a planted foot
 * cannot reach the ground with the hips where they are, the hips come down
 * too, as much as it is planted (easing in as it plants and out as it
 * lifts off). Feet let go while airborne, and ground that vanishes under a
 * foot (past a ledge) fades out of its correction. Planting, holding,
 * letting go and the hands' reach ease in and out over their times by
 * ab_ramp (gait.h): they start and stop moving with zero speed, so no
 * joint pops from one tick to the next.
 *
 * Heel and toe. Walking, a planted foot keeps the heel lift its pose has
 * (the angle its sole dips toward its ball, as far as a walk cycle leads
 * the pose: none standing, none from a run factor of 1/3): it lies turned
 * on its ball by that much, the ball where it came down, and so it blends
 * from the pose and back as it plants and lets go; the hips' drop counts
 * the ankle that lift raises (a walk's keys roll the foot behind the body
 * onto its toes). Where the character's limits give an
 * ankle a limit, its foot lies so (or as the blend above turns it) only as
 * far as the limit lets it under the solved shin; the rest is a pivot
 * across the foot about the edge of its sole that stays on the ground: the
 * ball (the ground under the toe of the foot laid flat) when the shin
 * leans forward, the heel lifting (heel-off, toe-off, a deep duck), or the
 * heel (the ground under the ankle) when it leans back, the toes up (a
 * foot on its ball turns back about its ball until it lies flat first).
 * The pivot is the smallest that brings the ankle within its limit (a
 * search in 2 degree steps out to 90 either way, then halving); what no
 * pivot brings within
 * it (sideways, the twist) the limit's own clamp takes off. The ankle's
 * target turns with the pivot, so the leg is solved for where the pivot
 * puts the ankle, and since the shin's lean depends on that, the job is
 * solved again (at most four times, from the same pose) until the pivot
 * the solved shin wants is, to the solver's tolerance along the foot, the
 * one the ankle was placed for, which the foot then keeps: the edge it
 * turns on stays where the foot came down. The first solve of a tick
 * takes the pivot the last two ticks lead to.
 *
 * All of it is one FABRIK job built once (feet, hands and head effectors;
 * knee and elbow poles, the character's joint limits), solved with plain
 * iterations (job.plain) so that the pose follows its targets from tick
 * to tick without jumping between solutions; an effector whose
 * target is where the pose already has it costs nothing. The feet then
 * take their orientations exactly, pivoted as above and within their
 * ankles' limits; the hands and the head take theirs as far as their own
 * limits let them. */
#ifndef AB_REACH_H
#define AB_REACH_H

#include "core/bake.h"
#include "core/fabrik.h"
#include "core/physics.h"

/* The most spine joints a duck bends. */
#define AB_REACH_BEND_MAX 8

enum { AB_REACH_FOOT_L, AB_REACH_FOOT_R, AB_REACH_HAND_L, AB_REACH_HAND_R, AB_REACH_HEAD,
       AB_REACH_EFFECTORS };

typedef struct ab_reach {
    const ab_bake_character *ch;
    const ab_bake_features *f;
    int n;
    double height;
    ab_v3 up;
    /* Joints (-1 when the character lacks them). */
    int root, head;
    int hips;                   /* the HIP joint, or -1 */
    int hand[2], elbow[2], shoulder[2];
    int foot[2], knee[2], thigh[2];
    int toe[2];                 /* the joint whose tip is each foot's toe (toe_joint) */
    ab_v3 rest_forward;         /* the rest pose's facing direction, scene space */
    ab_quat rest_foot_rot[2];   /* the feet's model rotations at rest (flat) */
    /* Each ankle's limit, ready for use, when the character's limits give
     * it one: the foot pivots on its heel or its ball rather than pass it. */
    ab_limit_frame ankle_limit[2];
    bool ankle_limited[2];
    /* Each wrist's limit, ready, when it has one, and the hand's rotation
     * from rest of the last tick (see place_hand). */
    ab_limit_frame wrist_limit[2];
    bool wrist_limited[2];
    ab_quat hand_last[2];
    bool hand_last_set[2];
    /* Each hand's model rotation as the last tick left it (hand_turn). */
    ab_quat hand_model[2];
    bool hand_model_set[2];
    /* The duck's bend (duck_bend): the joints between the root and the
     * head, from the bottom up (the nearest AB_REACH_BEND_MAX below the
     * head), then the head; each one's limit, ready, when it has one. */
    int bend_joint[AB_REACH_BEND_MAX + 1];
    ab_limit_frame bend_limit[AB_REACH_BEND_MAX + 1];
    bool bend_limited[AB_REACH_BEND_MAX + 1];
    int nbend; /* the joints below the head */
    /* The arms hang as the pose has them whatever the bend: each upper
     * arm turns back by the bend of the first arm_below[k] of them (those
     * it hangs from), as far as its limit lets it. */
    int arm_below[2];
    ab_limit_frame arm_limit[2];
    bool arm_limited[2];
    double arm_len[2], leg_len[2];
    bool duck_on, touch_on, feet_on;
    /* Hand frames in the hand joint's local space at rest: bone and palm. */
    ab_v3 hand_bone[2], hand_palm[2];
    double hand_radius;
    /* State. */
    double duck, duck_rate, feet_drop, feet_weight;
    double duck_lead; /* how far ahead the duck's bend puts the head (the probes look further) */
    double plant_w[2];          /* how planted each foot is, 0..1 (eased) */
    double plant_lin[2];        /* its ramp (ab_ramp) */
    double feet_lin;            /* feet_weight's ramp */
    /* Where each planted foot stands (scene space; its ankle): set when
     * the foot comes down, kept while it stays planted, so it does not
     * slide with the animation. */
    ab_v3 lock[2];
    bool locked[2], lock_set[2];
    bool released[2];              /* let go past the leg's reach, until the next step */
    int last_stance;               /* the gait's stance at the last tick */
    double hold_w[2], hold_lin[2]; /* how much the lock counts (eased), its ramp */
    ab_v3 stand[2];                /* each foot's target at the last tick */
    /* Each foot's heading (radians about the up axis from rest_forward):
     * the one a held foot keeps, and the one its flat foot had at the last
     * tick (the body's, turned toward the held one as far as it holds). */
    double held_heading[2], foot_heading[2];
    bool heading_set[2];
    bool stepping[2]; /* standing, let go to step into the pose: it lifts */
    bool keeps_place[2]; /* let go walking: keeps where it stood along the walk */
    /* how far such a step's lift has come in (0..1, eased by ab_ramp from
     * when the step begins, so a foot already off its plant rises smoothly) */
    double step_w[2], step_lin[2];
    double last_ground[2];      /* the ground under each foot when last seen */
    bool ground_seen[2];
    double ground_w[2], ground_lin[2]; /* how much the ground under each foot counts (eased) */
    /* The ground a swinging foot clears (followed, its rate), from the
     * ground ahead of its toe (swing_ground); set once seen. */
    double clear[2], clear_rate[2];
    bool clear_set[2];
    /* The cycle's swing progress (ab_reach_gait.swing) where each foot's
     * swing began here, and at the last tick: a walk from standing starts
     * its cycle part way through a swing, and the lift starts from there. */
    double swing_from[2], swing_last[2];
    /* the swing's lift shape at the last tick and its rate (a swing the
     * stop cuts short eases down from it) */
    double lift_shape[2], lift_rate[2];
    /* Each toe where the last tick left it (scene space), and how far a
     * riser in its way holds an unheld foot back (flat; followed back to
     * nothing, its rate): see toe_block. */
    ab_v3 toe_last[2], toe_back[2], toe_back_rate[2];
    /* how far a foot coming down in front of a riser stands drawn back from
     * it (along the foot), followed with its rate */
    double riser_back[2], riser_back_rate[2];
    /* the body's height (along up) at the last tick */
    double body_up_last;
    bool body_up_set;
    bool toe_set[2];
    /* Each foot's pivot at the last tick (radians): > 0 its heel lifted,
     * turning on its ball; < 0 its toes lifted, turning on its heel. */
    double pivot[2], pivot_before[2]; /* and the tick before */
    double hand_w[2], hand_lin[2]; /* each hand's reach for its wall (eased), its ramp */
    ab_v3 hand_goal[2];
    ab_v3 hand_goal_feet[2];       /* where the body was at the last tick */
    ab_quat hand_goal_rot[2];
    bool hand_has_goal[2];
    /* The solver. */
    ab_fabrik_effector eff[AB_REACH_EFFECTORS];
    int eff_slot[AB_REACH_EFFECTORS]; /* index in eff[], -1 when not used */
    int neff;
    ab_fabrik_pole poles[4];
    int npoles;
    ab_fabrik_plan *plan;
    double err_out[AB_REACH_EFFECTORS];
    unsigned char reached[AB_REACH_EFFECTORS];
    ab_xform *model;
    ab_xform *start; /* the pose a tick's solves start from (each pivot's re-solve too) */
} ab_reach;

/* Finds the joints by alias (HEAD, L_HAND, ... ) and turns off, with a
 * warning, each feature whose joints the character lacks. */
bool ab_reach_init(ab_reach *r, const ab_bake_character *ch, const ab_bake_features *f,
                   const ab_xform *scene_root, double height, ab_v3 up, ab_arena *a, ab_err *err);

/* What a tick of the reach takes from the gait (core/gait.h). */
typedef struct ab_reach_gait {
    double run_factor;
    int stance;           /* ab_gait_stance */
    double progress;      /* ab_gait_step_progress */
    double until_down[2]; /* ab_gait_until_down, per foot (AB_BAKE_LEFT, AB_BAKE_RIGHT) */
    double swing[2];      /* ab_gait_swing, per foot */
    double cycle_weight;  /* ab_gait.cycle_weight: how far the step cycle leads the pose */
} ab_reach_gait;

/* One physics tick of dt seconds (0 for the state at time 0). local: the
 * base pose with the root placed (in/out: the hips drop and the IK result
 * are written back). forward: the facing direction and speed along it;
 * gait: the cycle's state; grounded from the walker. Fills the reach
 * part of the report. The eased weights, the locks and the duck move on
 * with the tick: run on the physics step, they are the same whatever the
 * output rate. */
bool ab_reach_tick(ab_reach *r, ab_phys_world *world, const ab_xform *scene_root, ab_xform *local,
                   ab_v3 forward, double speed, const ab_reach_gait *gait, bool grounded,
                   double dt, ab_bake_frame *report, ab_err *err);

/* The ceiling's height above the top of the head in pose `model` (a ray up
 * from the head's parent joint); NaN when there is none within duck_ray. */
bool ab_reach_head_clearance(const ab_reach *r, ab_phys_world *w, const ab_xform *model,
                             double *clearance, ab_err *err);

#endif
