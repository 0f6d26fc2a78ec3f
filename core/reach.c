#include "core/reach.h"

#include <stdio.h>
#include <string.h>

#include "core/blend.h"
#include "core/gait.h"

static double up_of(const ab_reach *r, ab_v3 p) { return ab_v3_dot(p, r->up); }

/* A frame's rotation from two directions: `a` exactly, `b` as near as it
 * can be perpendicular to a. Columns a, b', a x b'. */
static void frame_of(ab_v3 a, ab_v3 b, double m[3][3])
{
    a = ab_v3_norm_or(a, ab_v3_make(1, 0, 0));
    b = ab_v3_sub(b, ab_v3_scale(a, ab_v3_dot(a, b)));
    b = ab_v3_norm_or(b, ab_v3_any_perp(a));
    ab_v3 c = ab_v3_cross(a, b);
    ab_v3 cols[3] = {a, b, c};
    for (int k = 0; k < 3; k++) {
        m[0][k] = cols[k].x;
        m[1][k] = cols[k].y;
        m[2][k] = cols[k].z;
    }
}

/* The rotation taking local directions (la, lb) onto (wa, wb). */
static ab_quat align(ab_v3 la, ab_v3 lb, ab_v3 wa, ab_v3 wb)
{
    double fl[3][3], fw[3][3], m[3][3];
    frame_of(la, lb, fl);
    frame_of(wa, wb, fw);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            m[i][j] = fw[i][0] * fl[j][0] + fw[i][1] * fl[j][1] + fw[i][2] * fl[j][2];
    return ab_quat_from_mat3((const double(*)[3])m);
}

static int add_effector(ab_reach *r, int slot, int joint, int chain)
{
    r->eff_slot[slot] = -1;
    if (joint < 0)
        return -1;
    ab_fabrik_effector *e = &r->eff[r->neff];
    memset(e, 0, sizeof *e);
    e->joint = joint;
    e->weight = 1;
    e->chain = chain;
    e->orient = ab_quat_identity();
    r->eff_slot[slot] = r->neff;
    return r->neff++;
}

/* Why a limb (upper, middle and end aliases of both sides, and the joints
 * they name, -1 for none) is no chain the reach can solve, in words: the
 * first alias the character lacks, or the first joint that is not the
 * child of the one above it (a rig whose feet hang from its root). */
static void limb_problem(const ab_reach *r, const char *const up[2], const char *const mid[2],
                         const char *const end[2], const int *ju, const int *jm, const int *je,
                         char *why, size_t n)
{
    const ab_skel *s = r->ch->skel;
    for (int k = 0; k < 2; k++) {
        const char *const names[3] = {up[k], mid[k], end[k]};
        const int j[3] = {ju[k], jm[k], je[k]};
        for (int i = 0; i < 3; i++)
            if (j[i] < 0) {
                snprintf(why, n, "the character has no %s alias", names[i]);
                return;
            }
        for (int i = 1; i < 3; i++)
            if (s->joints[j[i]].parent != j[i - 1]) {
                snprintf(why, n, "%s ('%s') is not a child of %s ('%s')", names[i],
                         s->joints[j[i]].name, names[i - 1], s->joints[j[i - 1]].name);
                return;
            }
    }
    snprintf(why, n, "its chains are whole");
}

/* The last joint of the chain of bones below foot f (each time its first
 * child that is not an End Site), f itself when it has none: its tip is the
 * foot's toe. A rig's foot ends at its ball (the toe joint), and its toes
 * reach 10 cm further: taken at the ball, they went 9 cm into a riser. */
static int toe_joint(const ab_skel *s, int f)
{
    if (f < 0)
        return f;
    for (int j = f;;) {
        int next = -1;
        for (int c = j + 1; c < s->count && next < 0; c++)
            if (s->joints[c].parent == j && !s->joints[c].end_site)
                next = c;
        if (next < 0)
            return j;
        j = next;
    }
}

/* Where foot k's toe is in `model`. */
static ab_v3 toe_at(const ab_reach *r, const ab_xform *model, int k)
{
    return ab_bake_tip(r->ch, model, r->toe[k]);
}

/* Joint j's limit, prepared as the solver prepares it: about its bone at
 * rest (to its first child; a foot's is its End Site). False in *limited
 * when the character gives it none. */
static bool joint_limit(const ab_reach *r, int j, ab_limit_frame *out, bool *limited, ab_err *err)
{
    const ab_skel *s = r->ch->skel;
    *limited = r->ch->limits && r->ch->limits[j].type != AB_LIMIT_NONE;
    if (!*limited)
        return true;
    ab_v3 bone = ab_v3_make(0, 0, 0);
    for (int c = j + 1; c < s->count; c++)
        if (s->joints[c].parent == j) {
            bone = ab_quat_rotate(s->joints[j].rest_rot,
                                  ab_v3_mul(s->joints[j].rest_scale, s->joints[c].offset));
            break;
        }
    if (!ab_limit_prepare(&r->ch->limits[j], bone, j, out, err))
        return ab_err_context(err, "reading the limit of joint '%s'", s->joints[j].name);
    return true;
}

/* The ankles' limits: the foot pivots rather than pass its ankle's. */
static bool ankle_limits(ab_reach *r, ab_err *err)
{
    for (int k = 0; k < 2; k++)
        if (!joint_limit(r, r->foot[k], &r->ankle_limit[k], &r->ankle_limited[k], err))
            return false;
    return true;
}

/* The joints a duck bends: those between the root and the head, the
 * nearest AB_REACH_BEND_MAX below the head, from the bottom up, then the
 * head itself, with their limits. */
static bool bend_joints(ab_reach *r, ab_err *err)
{
    const ab_skel *s = r->ch->skel;
    int below[AB_REACH_BEND_MAX], n = 0;
    for (int j = s->joints[r->head].parent; j >= 0 && j != r->root && n < AB_REACH_BEND_MAX;
         j = s->joints[j].parent)
        below[n++] = j;
    r->nbend = n;
    for (int i = 0; i < n; i++)
        r->bend_joint[i] = below[n - 1 - i];
    r->bend_joint[n] = r->head;
    for (int i = 0; i <= n; i++)
        if (!joint_limit(r, r->bend_joint[i], &r->bend_limit[i], &r->bend_limited[i], err))
            return false;
    for (int k = 0; k < 2; k++) {
        r->arm_below[k] = 0;
        if (r->shoulder[k] < 0)
            continue;
        for (int j = s->joints[r->shoulder[k]].parent; j >= 0 && !r->arm_below[k]; j = s->joints[j].parent)
            for (int i = 0; i < n; i++)
                if (r->bend_joint[i] == j)
                    r->arm_below[k] = i + 1;
        if (!joint_limit(r, r->shoulder[k], &r->arm_limit[k], &r->arm_limited[k], err))
            return false;
    }
    return true;
}

bool ab_reach_init(ab_reach *r, const ab_bake_character *ch, const ab_bake_features *f,
                   const ab_xform *scene_root, double height, ab_v3 up, ab_arena *a, ab_err *err)
{
    memset(r, 0, sizeof *r);
    const ab_skel *s = ch->skel;
    r->ch = ch;
    r->f = f;
    r->n = s->count;
    r->height = height;
    r->up = up;
    r->root = 0;
    r->hips = ab_bake_find_alias(ch, "HIP");
    r->head = ab_bake_find_alias(ch, "HEAD");
    static const char *const hands[2] = {"L_HAND", "R_HAND"}, *const elbows[2] = {"L_L_ARM", "R_L_ARM"},
                             *const shoulders[2] = {"L_U_ARM", "R_U_ARM"},
                             *const feet[2] = {"L_FOOT", "R_FOOT"}, *const knees[2] = {"L_L_LEG", "R_L_LEG"},
                             *const thighs[2] = {"L_U_LEG", "R_U_LEG"};
    for (int k = 0; k < 2; k++) {
        r->hand[k] = ab_bake_find_alias(ch, hands[k]);
        r->elbow[k] = ab_bake_find_alias(ch, elbows[k]);
        r->shoulder[k] = ab_bake_find_alias(ch, shoulders[k]);
        r->foot[k] = ab_bake_find_alias(ch, feet[k]);
        r->knee[k] = ab_bake_find_alias(ch, knees[k]);
        r->thigh[k] = ab_bake_find_alias(ch, thighs[k]);
        r->toe[k] = toe_joint(s, r->foot[k]);
    }
    r->model = ab_arena_array(a, (size_t)r->n, sizeof(ab_xform));
    r->start = ab_arena_array(a, (size_t)r->n, sizeof(ab_xform));
    if (!r->model || !r->start)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the IK stage");

    /* Limb lengths and hand frames from the rest pose, in scene space. */
    ab_pose_to_model(s, ch->rest, scene_root, r->model);
    bool arms = true, legs = true;
    for (int k = 0; k < 2; k++) {
        arms &= r->hand[k] >= 0 && r->elbow[k] >= 0 && r->shoulder[k] >= 0 &&
                s->joints[r->hand[k]].parent == r->elbow[k] &&
                s->joints[r->elbow[k]].parent == r->shoulder[k];
        legs &= r->foot[k] >= 0 && r->knee[k] >= 0 && r->thigh[k] >= 0 &&
                s->joints[r->foot[k]].parent == r->knee[k] &&
                s->joints[r->knee[k]].parent == r->thigh[k];
        if (arms)
            r->arm_len[k] = ab_v3_dist(r->model[r->shoulder[k]].t, r->model[r->elbow[k]].t) +
                            ab_v3_dist(r->model[r->elbow[k]].t, r->model[r->hand[k]].t);
        if (legs)
            r->leg_len[k] = ab_v3_dist(r->model[r->thigh[k]].t, r->model[r->knee[k]].t) +
                            ab_v3_dist(r->model[r->knee[k]].t, r->model[r->foot[k]].t);
        if (arms) {
            /* Palm: down in the rest pose (a T-pose), square to the bone:
             * an A-pose's hand slopes down 30 degrees, and its palm taken
             * straight down was laid on a wall 30 degrees off the wall's
             * face, held 12 cm off it by the fingers. */
            int h = r->hand[k];
            ab_v3 tip = ab_bake_tip(ch, r->model, h);
            ab_quat inv = ab_quat_conj(r->model[h].r);
            ab_v3 bone = ab_quat_rotate(inv, ab_v3_sub(tip, r->model[h].t));
            ab_v3 palm = ab_quat_rotate(inv, ab_v3_scale(up, -1));
            double b2 = ab_v3_len2(bone), along = ab_v3_dot(palm, bone);
            if (b2 > 0 && fabs(along) > 1e-9 * sqrt(b2))
                palm = ab_v3_norm_or(ab_v3_sub(palm, ab_v3_scale(bone, along / b2)), palm);
            r->hand_bone[k] = bone;
            r->hand_palm[k] = palm;
        }
    }
    r->hand_radius = 0.015 * height;
    r->feet_weight = r->feet_lin = 1; /* the bake starts standing on the ground */
    r->last_stance = -1;
    for (int k = 0; k < 2; k++)
        r->plant_w[k] = r->plant_lin[k] = r->ground_w[k] = r->ground_lin[k] = 1;
    /* The rest pose faces the character's forward (+Z, or -Y when Z is up),
     * carried into the scene by C. */
    r->rest_forward = ab_quat_rotate(scene_root->r, ch->up == 2 ? ab_v3_make(0, -1, 0)
                                                                : ab_v3_make(0, 0, 1));
    for (int k = 0; k < 2; k++)
        r->rest_foot_rot[k] = r->foot[k] >= 0 ? r->model[r->foot[k]].r : ab_quat_identity();
    if (legs && !ankle_limits(r, err))
        return ab_err_context(err, "setting up the IK of the bake");
    for (int k = 0; k < 2 && arms; k++)
        if (!joint_limit(r, r->hand[k], &r->wrist_limit[k], &r->wrist_limited[k], err))
            return ab_err_context(err, "setting up the IK of the bake");
    r->duck_on = f->duck && r->head > 0;
    if (r->duck_on && !bend_joints(r, err))
        return ab_err_context(err, "setting up the IK of the bake");
    r->touch_on = f->touch && arms;
    r->feet_on = f->feet && legs;
    if (f->duck && !r->duck_on)
        ab_warn(err, NULL, 0, 0, "ducking is off: the character has no HEAD alias below its root");
    char why[160];
    if (f->touch && !r->touch_on) {
        limb_problem(r, shoulders, elbows, hands, r->shoulder, r->elbow, r->hand, why, sizeof why);
        ab_warn(err, NULL, 0, 0,
                "touching walls is off: it needs L_/R_ U_ARM, L_ARM and HAND aliases on a "
                "shoulder-elbow-hand chain, and %s",
                why);
    }
    if (f->feet && !r->feet_on) {
        limb_problem(r, thighs, knees, feet, r->thigh, r->knee, r->foot, why, sizeof why);
        ab_warn(err, NULL, 0, 0,
                "feet planting is off: it needs L_/R_ U_LEG, L_LEG and FOOT aliases on a "
                "hip-knee-ankle chain, and %s",
                why);
    }

    /* One job for every tick: the structure never changes. */
    if (r->feet_on) {
        add_effector(r, AB_REACH_FOOT_L, r->foot[0], 2);
        add_effector(r, AB_REACH_FOOT_R, r->foot[1], 2);
    } else {
        r->eff_slot[AB_REACH_FOOT_L] = r->eff_slot[AB_REACH_FOOT_R] = -1;
    }
    if (r->touch_on) {
        add_effector(r, AB_REACH_HAND_L, r->hand[0], 2);
        add_effector(r, AB_REACH_HAND_R, r->hand[1], 2);
    } else {
        r->eff_slot[AB_REACH_HAND_L] = r->eff_slot[AB_REACH_HAND_R] = -1;
    }
    if (r->duck_on)
        add_effector(r, AB_REACH_HEAD, r->head, 3);
    else
        r->eff_slot[AB_REACH_HEAD] = -1;
    for (int k = 0; k < 2; k++) {
        if (r->feet_on)
            r->poles[r->npoles++] = (ab_fabrik_pole){r->knee[k], ab_v3_make(0, 0, 0)};
        if (r->touch_on)
            r->poles[r->npoles++] = (ab_fabrik_pole){r->elbow[k], ab_v3_make(0, 0, 0)};
    }
    if (r->neff == 0)
        return true;
    /* Targets at the rest positions, poles in front: valid values for the plan. */
    for (int e = 0; e < r->neff; e++)
        r->eff[e].target = r->model[r->eff[e].joint].t;
    for (int p = 0; p < r->npoles; p++)
        r->poles[p].target = ab_v3_add(r->model[r->poles[p].joint].t, ab_v3_scale(up, 0.01 * height));
    ab_fabrik_job job;
    memset(&job, 0, sizeof job);
    job.skel = s;
    job.pose = ch->rest;
    job.root = scene_root;
    job.effectors = r->eff;
    job.neffectors = r->neff;
    job.limits = ch->limits;
    job.nlimits = ch->limits ? s->count : 0;
    job.poles = r->poles;
    job.npoles = r->npoles;
    job.out_pose = r->start;
    job.out_count = r->n;
    if (!ab_fabrik_plan_build(&job, a, &r->plan, err))
        return ab_err_context(err, "setting up the IK of the bake");
    return true;
}

/* v without its part along the up axis. */
static ab_v3 flat_part(const ab_reach *r, ab_v3 v)
{
    return ab_v3_sub(v, ab_v3_scale(r->up, up_of(r, v)));
}

/* The heading of direction `dir`: its turn about the up axis from the rest
 * pose's forward, in radians. */
static double heading_of(const ab_reach *r, ab_v3 dir)
{
    ab_v3 d = flat_part(r, dir);
    return atan2(ab_v3_dot(ab_v3_cross(r->rest_forward, d), r->up), ab_v3_dot(r->rest_forward, d));
}

/* Angle a brought within (-pi, pi]. */
static double wrap_angle(double a)
{
    a = fmod(a + AB_PI, 2 * AB_PI);
    return a <= 0 ? a + AB_PI : a - AB_PI;
}

/* Ceiling above point p within the duck ray: its up coordinate, or +inf. */
static bool ceiling(const ab_reach *r, ab_phys_world *w, ab_v3 p, double *c, ab_err *err)
{
    ab_phys_hit hit;
    *c = INFINITY;
    if (!ab_phys_ray(w, p, ab_v3_add(p, ab_v3_scale(r->up, r->f->duck_ray)), 0, &hit, err))
        return false;
    if (hit.found)
        *c = up_of(r, hit.point);
    return true;
}

/* The height the ceiling rays start from: the hips' (below the neck,
 * where they started, a ceiling lower than the neck stood pose was missed:
 * a ray that starts inside an obstacle does not see it, and a slab 1.3 m up
 * went through the head and chest of a 1.8 m character). The hips are the
 * HIP joint's, else the root's: a rig's root may lie on the floor (the
 * rays started in the ground, met it as a ceiling 2 m under the head, and
 * the duck folded the character upside down under the floor). */
static double ceiling_rays_from(const ab_reach *r, const ab_xform *model)
{
    int below = r->ch->skel->joints[r->head].parent;
    double neck = up_of(r, model[below >= 0 ? below : r->head].t);
    return fmin(neck, up_of(r, model[r->hips >= 0 ? r->hips : r->root].t));
}

bool ab_reach_head_clearance(const ab_reach *r, ab_phys_world *w, const ab_xform *model,
                             double *clearance, ab_err *err)
{
    /* From the hips' height (ceiling_rays_from), under the neck, the head
     * joint and the top of the head: a ducking head leans forward, and a
     * thin beam over its top is missed by a ray from the neck alone. The
     * lowest ceiling over any of them counts. */
    int below = r->ch->skel->joints[r->head].parent;
    ab_v3 neck = model[below >= 0 ? below : r->head].t;
    ab_v3 tip = ab_bake_tip(r->ch, model, r->head);
    ab_v3 over[3] = {neck, model[r->head].t, tip};
    double lowest = INFINITY, base = ceiling_rays_from(r, model);
    for (int k = 0; k < 3; k++) {
        ab_v3 from = ab_v3_add(flat_part(r, over[k]), ab_v3_scale(r->up, base));
        double c;
        if (!ceiling(r, w, from, &c, err))
            return false;
        lowest = fmin(lowest, c);
    }
    double top = up_of(r, tip) + AB_BAKE_HEAD_RADIUS * r->height; /* the capsule's top */
    *clearance = isfinite(lowest) ? lowest - top : NAN;
    return true;
}

/* A planted foot holds where it came down while the leg can reach it;
 * beyond the leg's reach (0.98 of it, as the hips' drop reckons) the foot
 * and its lock slide toward where the animation has the ankle, just far
 * enough: the nearest point of that line within reach of the hip. Returns
 * how far they slid. */
static double keep_in_reach(ab_reach *r, int k, ab_v3 ankle, ab_v3 *target)
{
    ab_v3 d = ab_v3_sub(*target, r->model[r->thigh[k]].t);
    double reach = 0.98 * r->leg_len[k];
    double c = ab_v3_len2(d) - reach * reach;
    if (c <= 0)
        return 0;
    /* |d + s e|^2 = reach^2 for the smallest s in [0, 1] */
    ab_v3 e = flat_part(r, ab_v3_sub(ankle, *target));
    double a = ab_v3_len2(e), b = ab_v3_dot(d, e);
    if (!(a > 0))
        return 0;
    double disc = b * b - a * c;
    double s = disc >= 0 ? (-b - sqrt(disc)) / a : -b / a;
    s = fmin(1.0, fmax(0.0, s));
    *target = ab_v3_add(*target, ab_v3_scale(e, s));
    r->lock[k] = ab_v3_add(r->lock[k], ab_v3_scale(e, s));
    return s * sqrt(a);
}

/* The slope a foot stands on, from the normal of the ground found by a ray
 * down from `from`: a collision shape's edges are rounded (Bullet's
 * margin), and a ray that meets the rounding finds a normal tilted on
 * flat ground (32 degrees at the edge of testdata/scenes/skirt_swing.xml's
 * step), which tipped a foot planted there onto its toes: they held it
 * 0.08 H up. A second ray, EDGE_PROBE of the height uphill along
 * that normal, finds the face beyond the rounding: the more upright of the
 * two normals is the ground's (on a real slope both are the slope's). */
#define EDGE_PROBE 0.02
static bool slope_under(const ab_reach *r, ab_phys_world *w, ab_v3 from, ab_v3 normal, ab_v3 *slope,
                        ab_err *err)
{
    *slope = normal;
    ab_v3 flat = flat_part(r, normal);
    double tilt = ab_v3_len(flat);
    if (!(tilt > 1e-6))
        return true;
    ab_v3 at = ab_v3_sub(from, ab_v3_scale(flat, EDGE_PROBE * r->height / tilt));
    ab_phys_hit hit;
    if (!ab_phys_ray(w, at, ab_v3_sub(at, ab_v3_scale(r->up, r->f->foot_ray_down)), 0, &hit, err))
        return false;
    if (hit.found && ab_v3_dot(hit.normal, r->up) > ab_v3_dot(normal, r->up))
        *slope = hit.normal;
    return true;
}

/* How far the hips must come down for leg k to reach its ground under
 * where the animation has the ankle: the delta with |want - (thigh -
 * delta up)| = 0.98 of the leg (a knee that is nearly straight converges
 * slowly); 0 when it reaches. `ankle` gives the place (the pose's ankle,
 * or where a held foot stands); the ground, its height. */
static double leg_need(const ab_reach *r, int k, ab_v3 ankle, double ground, ab_v3 lift)
{
    ab_v3 want = ab_v3_add(ankle, ab_v3_scale(r->up, ground + r->f->foot_offset - up_of(r, ankle)));
    want = ab_v3_add(want, lift);
    ab_v3 v = ab_v3_sub(want, r->model[r->thigh[k]].t);
    double a = ab_v3_dot(v, r->up), reach = 0.98 * r->leg_len[k];
    double h2 = ab_v3_len2(v) - a * a;
    if (ab_v3_len(v) <= reach)
        return 0;
    return h2 < reach * reach ? -sqrt(reach * reach - h2) - a : -a;
}

/* How far (a fraction of the leg's length) the pose's knee must lie off
 * the line from its hip to its ankle (about 23 degrees of bend) for a
 * foot the pose moves on its own to bend its knee wholly the pose's way. */
#define POSE_BEND 0.1

/* How far (a fraction of the height) the ground around a foot may lie
 * off the ground under it for the foot to come down ahead of its stance:
 * level ground, not a stair (nor a slope steeper than about 5 degrees up
 * or 13 down, where it plants at its stance). */
#define LANDING_LEVEL 0.02

/* The part of foot_swing_lift a walking foot's swing lifts it (all of it
 * in a full run, the run's foot swinging high behind and ahead: with the
 * walk's lift a running foot's toes dragged 5 mm over the floor through
 * mid-swing). */
#define WALK_LIFT 0.2

/* How long (seconds) before a swinging foot comes down the hips start to
 * come down for it. */
#define LAND_AHEAD 0.3

/* Walking, a held foot behind the body lets go once the pose lifts its
 * toes more than this (a fraction of the height) off the ground: the keys'
 * own toe-off, once the other foot is down. Held on its ball to the end of
 * its stance, a foot of a 2 m/s walk left late and swung after the pose,
 * the knee turning 23 degrees a frame. */
#define TOE_OFF 0.01

/* How fast (H per second) the hips may come down for a held foot behind
 * the body before it takes off instead (toe-off). */
#define HIPS_RISE 0.5

/* A held foot that has to slide further than this (a fraction of the
 * height, in one tick) to stay in the leg's reach lets go instead. */
#define RELEASE_SLIDE 0.002

/* Standing, a held foot that keeps the hips lower than this (a fraction
 * of the height) below where the pose has them steps into the pose. */
#define STAND_STEP 0.002

/* Standing (no step cycle under the pose), a foot the pose itself lifts
 * more than this (a fraction of the height) over the body's own ground
 * follows the pose: a clip's kick or hop lifts the foot it stands on.
 * Held there, its leg pulled the hips down the whole 0.2 H they may go,
 * and the kicking leg, aimed from hips that low, flipped its knee 90
 * degrees in a frame. A stand pose's feet lie on that ground whatever
 * the ground under them (a step down is reached for), and a weight shift
 * lifts a heel by less. */
#define POSE_LIFT 0.02

/* A held foot keeps its heading while the body turns: standing, one the
 * body has turned more than STEP_TURN from steps into the pose (as one
 * that keeps the hips low does); walking, it keeps it until its next step,
 * but lags the body by TURN_HOLD at most (past what the hip's and the
 * ankle's twist let the leg take, it turns with the body). */
#define STEP_TURN (AB_PI / 18)
#define TURN_HOLD (AB_PI / 3)
#define KNEE_TURN 1.0

/* The duck's bend. A duck of depth d bends the spine so that the top of
 * the head comes down by d^2 / 2 (d + DUCK_BEND_ONSET H), the hips taking
 * the rest: at the first centimetres the hips take nearly all
 * of it (a head's drop from a bend grows with the square of its angle, so
 * the angle grows with the duck itself, not with its square root: where
 * the head's chain had only the neck to bend, the first 2 cm of a duck
 * took the neck to its limit in a frame), at a deep duck about half. Every
 * joint between the root and the head bends forward by the same angle, as
 * far as its limit lets it (BEND_JOINT_MAX at most), about the body's
 * left, and the head turns back by DUCK_HEAD_LEVEL of the bend below it
 * (the face tips down by half of it), as far as its limit lets it. */
#define DUCK_BEND_ONSET 0.03
#define DUCK_HEAD_LEVEL 0.5
#define BEND_JOINT_MAX (AB_PI / 3)
/* The search for a joint's room: steps of BEND_STEP, then halvings; and
 * the halvings of the search for the angle. */
#define BEND_STEP (AB_PI / 90)
#define BEND_HALVINGS 24
#define BEND_SOLVE_HALVINGS 48

typedef struct duck_bend {
    int n;                            /* the joints below the head; the head is n */
    ab_v3 left;                       /* the axis of the bend, scene space, unit */
    ab_v3 at[AB_REACH_BEND_MAX + 1];  /* each joint, unbent */
    ab_v3 axis[AB_REACH_BEND_MAX + 1]; /* the left in its parent's frame */
    double room[AB_REACH_BEND_MAX + 1]; /* the most it turns (the head: back, < 0) */
    double most;                      /* the largest room below the head */
    ab_v3 tip;                        /* the top of the head (its bone's end), unbent */
    ab_v3 forward;
    ab_v3 arm_axis[2];                /* the upper arms': the left in its parent's frame */
    double arm_room[2];               /* the most it turns back (< 0) */
} duck_bend;

/* How far joint j, at local rotation q, turns about `axis` (in its
 * parent's frame) toward `most` before it passes its limit `lim` (NULL:
 * none), |most| at most: where it would leave its limit along the way. */
static double bend_room(const ab_reach *r, int j, const ab_limit_frame *lim, ab_v3 axis, ab_quat q,
                        double most)
{
    if (!lim)
        return most;
    ab_quat d = ab_quat_mul(q, ab_quat_conj(r->ch->skel->joints[j].rest_rot));
    double slack = 1e-9; /* limit_pose leaves a joint this far past */
    if (ab_limit_excess(lim, ab_quat_norm(d)) > slack)
        return 0;
    double in = 0, step = copysign(BEND_STEP, most);
    for (;;) {
        double out = fabs(in + step) < fabs(most) ? in + step : most;
        ab_quat turned = ab_quat_norm(ab_quat_mul(ab_quat_axis_angle(axis, out), d));
        if (ab_limit_excess(lim, turned) > slack) {
            for (int h = 0; h < BEND_HALVINGS; h++) {
                double mid = 0.5 * (in + out);
                turned = ab_quat_norm(ab_quat_mul(ab_quat_axis_angle(axis, mid), d));
                if (ab_limit_excess(lim, turned) > slack)
                    out = mid;
                else
                    in = mid;
            }
            return in;
        }
        if (out == most)
            return most;
        in = out;
    }
}

/* Joint i's turn in a bend by `angle` (the head's, i == b->n, from the
 * turns below it). */
static double bend_turn(const duck_bend *b, int i, double angle, double below)
{
    if (i < b->n)
        return fmin(angle, b->room[i]);
    return fmax(-DUCK_HEAD_LEVEL * below, b->room[i]);
}

/* The top of the head in a bend by `angle`: every turn is about the same
 * axis, so each turns what lies above it about where the joint was. */
static ab_v3 bent_tip(const duck_bend *b, double angle)
{
    double turn[AB_REACH_BEND_MAX + 1], below = 0;
    for (int i = 0; i <= b->n; i++) {
        turn[i] = bend_turn(b, i, angle, below);
        below += turn[i];
    }
    ab_v3 p = b->tip;
    for (int i = b->n; i >= 0; i--)
        p = ab_v3_add(b->at[i], ab_quat_rotate(ab_quat_axis_angle(b->left, turn[i]),
                                               ab_v3_sub(p, b->at[i])));
    return p;
}

/* The bend's joints as `local` (whose model is r->model) has them, for a
 * body facing `forward`. */
static void bend_plan(const ab_reach *r, const ab_xform *local, ab_v3 forward, duck_bend *b)
{
    const ab_skel *s = r->ch->skel;
    b->n = r->nbend;
    b->forward = forward;
    b->left = ab_v3_norm_or(ab_v3_cross(r->up, forward), ab_v3_make(1, 0, 0));
    b->tip = ab_bake_tip(r->ch, r->model, r->head);
    b->most = 0;
    for (int i = 0; i <= b->n; i++) {
        int j = r->bend_joint[i];
        b->at[i] = r->model[j].t;
        b->axis[i] = ab_quat_rotate(ab_quat_conj(r->model[s->joints[j].parent].r), b->left);
        double reach = i < b->n ? BEND_JOINT_MAX : -BEND_JOINT_MAX;
        b->room[i] = bend_room(r, j, r->bend_limited[i] ? &r->bend_limit[i] : NULL, b->axis[i],
                               local[j].r, reach);
        if (i < b->n)
            b->most = fmax(b->most, b->room[i]);
    }
    for (int k = 0; k < 2; k++) {
        int j = r->shoulder[k];
        if (!r->arm_below[k])
            continue;
        b->arm_axis[k] = ab_quat_rotate(ab_quat_conj(r->model[s->joints[j].parent].r), b->left);
        b->arm_room[k] = bend_room(r, j, r->arm_limited[k] ? &r->arm_limit[k] : NULL,
                                   b->arm_axis[k], local[j].r, -AB_PI);
    }
}

/* How far a bend by `angle` brings the top of the head down. */
static double bend_drop(const ab_reach *r, const duck_bend *b, double angle)
{
    return up_of(r, b->tip) - up_of(r, bent_tip(b, angle));
}

/* The bend for a duck of depth `duck`: the bend's share of it, or as
 * much as the joints' limits allow. */
static double bend_angle(const ab_reach *r, const duck_bend *b, double duck)
{
    if (!(duck > 0))
        return 0;
    double want = 0.5 * duck * duck / (duck + DUCK_BEND_ONSET * r->height);
    double lo = 0, hi = b->most;
    if (bend_drop(r, b, hi) <= want)
        return hi;
    for (int h = 0; h < BEND_SOLVE_HALVINGS; h++) {
        double mid = 0.5 * (lo + hi);
        if (bend_drop(r, b, mid) > want)
            hi = mid;
        else
            lo = mid;
    }
    return hi;
}

/* How far ahead of where it was a bend by `angle` puts the top of the head. */
static double bend_lead(const duck_bend *b, double angle)
{
    return fmax(0, ab_v3_dot(ab_v3_sub(bent_tip(b, angle), b->tip), b->forward));
}

/* Bends the spine of `local` by `angle`; returns how far the top of the
 * head came down. */
static double bend_apply(const duck_bend *b, const ab_reach *r, double angle, ab_xform *local)
{
    double below = 0, under[AB_REACH_BEND_MAX + 1];
    for (int i = 0; i <= b->n; i++) {
        int j = r->bend_joint[i];
        double turn = bend_turn(b, i, angle, below);
        under[i] = below;
        below += turn;
        local[j].r = ab_quat_norm(ab_quat_mul(ab_quat_axis_angle(b->axis[i], turn), local[j].r));
    }
    for (int k = 0; k < 2; k++) {
        int m = r->arm_below[k], j = r->shoulder[k];
        if (!m)
            continue;
        double turn = fmax(-(under[m - 1] + bend_turn(b, m - 1, angle, under[m - 1])), b->arm_room[k]);
        local[j].r = ab_quat_norm(ab_quat_mul(ab_quat_axis_angle(b->arm_axis[k], turn), local[j].r));
    }
    return bend_drop(r, b, angle);
}

/* The duck's probes ahead: spacing as a fraction of the height, and how
 * many at most (a run's look-ahead is about 0.8 H long). */
#define DUCK_PROBE_STEP 0.05
#define DUCK_PROBES_MAX 32

/* A duck need within this share of the height of the duck is at it. */
#define DUCK_TIE 1e-6

/* How far the head must come down now (0 when it clears everything), and
 * ahead on its way. The duck's bend (bend: the pose's, unbent) puts the
 * head ahead of where the pose has it: the probes ahead look further by as
 * far as a bend for the duck each one asks for would lead the head, and
 * what lies over where the bend put the head at the last tick (duck_lead)
 * counts now. */
static bool duck_need(ab_reach *r, ab_phys_world *w, const ab_xform *model, const duck_bend *bend,
                      ab_v3 forward, double speed, double *now, double *ahead, double *clearance,
                      ab_err *err)
{
    int below = r->ch->skel->joints[r->head].parent;
    ab_v3 head = model[below >= 0 ? below : r->head].t;
    head = ab_v3_add(flat_part(r, head), ab_v3_scale(r->up, ceiling_rays_from(r, model)));
    /* the top of the head's capsule, as ab_reach_head_clearance takes it */
    double top = up_of(r, ab_bake_tip(r->ch, model, r->head)) + AB_BAKE_HEAD_RADIUS * r->height;
    double c;
    *now = *ahead = 0;
    if (!ab_reach_head_clearance(r, w, model, clearance, err))
        return false;
    if (isfinite(*clearance))
        *now = fmax(0, r->f->duck_margin - *clearance);
    /* Probes along the whole look-ahead, at least three and at most
     * DUCK_PROBE_STEP of the height apart: a beam narrower than the gap
     * between probes would slip between them, the duck would let go just
     * before it and snap back under it (a pop of the head and hips). */
    double look = speed * r->f->duck_lookahead;
    double reach = look + bend_lead(bend, bend->most);
    int probes = (int)fmin(DUCK_PROBES_MAX, fmax(3.0, ceil(reach / (DUCK_PROBE_STEP * r->height))));
    for (int k = 1; k <= probes; k++) {
        double dist = reach * k / probes;
        if (dist <= 1e-9)
            break;
        if (!ceiling(r, w, ab_v3_add(head, ab_v3_scale(forward, dist)), &c, err))
            return false;
        double need = isfinite(c) ? top + r->f->duck_margin - c : 0;
        if (!(need > 0))
            continue;
        if (dist <= look || dist <= look + bend_lead(bend, bend_angle(r, bend, need)))
            *ahead = fmax(*ahead, need);
        if (dist <= r->duck_lead)
            *now = fmax(*now, need);
    }
    *ahead = fmax(*ahead, *now);
    return true;
}

/* The ground a swinging foot looks at: from the toe, SWING_AHEAD of the
 * height ahead along the way it goes, probed every 1/SWING_PROBES of that
 * and where two probes differ (an edge: a stair's nose) split
 * SWING_SPLITS times to find it. */
#define SWING_AHEAD 0.4
#define SWING_PROBES 8
#define SWING_SPLITS 5
/* The followed ground's time constant, as a fraction of smooth_time. */
#define CLEAR_TAU 0.25

/* Ground further than this (of the height) below the body is past a ledge:
 * not for standing on, nor within the feet's reach in the air. */
#define LEDGE_DROP 0.1

/* The ground under p (its flat part) from from_up down: false in *found
 * when there is none, or it lies below `lowest` (past a ledge). */
static bool ground_under(const ab_reach *r, ab_phys_world *w, ab_v3 p, double from_up,
                         double lowest, double *g, bool *found, ab_err *err)
{
    ab_v3 from = ab_v3_add(flat_part(r, p), ab_v3_scale(r->up, from_up));
    ab_phys_hit hit;
    ab_v3 to = ab_v3_sub(from, ab_v3_scale(r->up, r->f->foot_ray_down));
    if (!ab_phys_ray(w, from, to, 0, &hit, err))
        return false;
    *found = hit.found && up_of(r, hit.point) >= lowest;
    if (*found)
        *g = up_of(r, hit.point);
    return true;
}

/* The room a toe keeps from a riser or wall ahead of it, as a fraction of
 * the height (the foot's capsule in the penetration measure and a hair). */
#define TOE_ROOM 0.005

/* How far (of the height) above a riser's top a foot coming down in front
 * of it starts to draw back from it. */
#define RISER_EASE 0.1

static double smoothstep(double x)
{
    x = fmin(1.0, fmax(0.0, x));
    return x * x * (3.0 - 2.0 * x);
}

/* The way knee k bends (unit, `toward` for a held foot): a foot that is
 * not held, as far as it is not, bends its knee where the pose bends it.
 * A kick lifts the thigh level, where the heading lies along the leg and
 * gives the bend no side: the kicking knee flipped 85 degrees in a frame.
 * A straight knee in the pose says nothing, and bends toward `toward`. */
static ab_v3 pose_knee_bend(const ab_reach *r, int k, ab_v3 toward)
{
    ab_v3 hip = r->model[r->thigh[k]].t;
    ab_v3 line = ab_v3_sub(r->model[r->foot[k]].t, hip), kv = ab_v3_sub(r->model[r->knee[k]].t, hip);
    double ll = ab_v3_len2(line);
    if (!(ll > 0))
        return toward;
    ab_v3 bend = ab_v3_sub(kv, ab_v3_scale(line, ab_v3_dot(kv, line) / ll));
    double bl = ab_v3_len(bend);
    double own = (1.0 - r->plant_w[k]) * smoothstep(bl / (POSE_BEND * r->leg_len[k]));
    if (!(own > 0))
        return toward;
    return ab_v3_norm_or(ab_v3_add(ab_v3_scale(toward, 1.0 - own), ab_v3_scale(bend, own / bl)),
                         toward);
}

/* The ground that foot k, swinging, should clear: the ground ahead of its
 * toe averaged with weights that rise from zero at the toe and fall back
 * to zero at the far end (the derivative of a smoothstep over the look
 * ahead), so that an edge coming toward the foot lifts it over the whole
 * look-ahead along a smoothstep, from rest to rest, and has it at the
 * edge's top when the toe arrives: the ground under the ankle jumps by a
 * step's height where its ray passes the edge, and the foot jumped with it
 * (or met the riser with its toe first). The ground between probes is
 * taken as the nearer probe's, up to the edge found between them, so the
 * average moves as smoothly as the foot. Ground not found (or past a
 * ledge) counts as `none`. *hard: the ground under the toe itself (else
 * none), which the foot clears whatever the average. The foot stands
 * `shift` (flat) away from where the pose has it (its lock). */
static bool swing_ground(const ab_reach *r, ab_phys_world *w, int k, ab_v3 shift, ab_v3 forward,
                         double lowest, double none, double *ahead, double *hard, bool *found,
                         ab_err *err)
{
    ab_v3 ankle = r->model[r->foot[k]].t;
    ab_v3 toe = ab_v3_add(toe_at(r, r->model, k), shift);
    double from_up = up_of(r, ankle) + r->f->foot_ray_up;
    double len = SWING_AHEAD * r->height, step = len / SWING_PROBES;
    ab_v3 dir = ab_v3_norm_or(flat_part(r, forward), ab_v3_make(0, 0, 0));
    double g[SWING_PROBES + 1];
    *found = false;
    for (int i = 0; i <= SWING_PROBES; i++) {
        bool ok;
        g[i] = none;
        if (!ground_under(r, w, ab_v3_add(toe, ab_v3_scale(dir, step * i)), from_up, lowest, &g[i],
                          &ok, err))
            return false;
        *found |= ok;
        if (!ok)
            g[i] = none;
    }
    *hard = g[0];
    double sum = 0, nearest = g[0];
    for (int i = 0; i < SWING_PROBES; i++) {
        double lo = step * i, hi = step * (i + 1);
        if (fabs(g[i + 1] - g[i]) > 1e-4 * r->height) {
            for (int n = 0; n < SWING_SPLITS; n++) {
                double mid = 0.5 * (lo + hi), gm = none;
                bool ok;
                if (!ground_under(r, w, ab_v3_add(toe, ab_v3_scale(dir, mid)), from_up, lowest, &gm,
                                  &ok, err))
                    return false;
                if (!ok)
                    gm = none;
                if (fabs(gm - g[i]) <= fabs(gm - g[i + 1]))
                    lo = mid;
                else
                    hi = mid;
            }
        }
        double edge = 0.5 * (lo + hi), at = step * i / len;
        sum += g[i] * (smoothstep(edge / len) - smoothstep(at)) +
               g[i + 1] * (smoothstep(step * (i + 1) / len) - smoothstep(edge / len));
        /* the nearest point of each stretch of ground, its rise over the
         * ground at the toe weighted as the average weighs an edge there */
        nearest = fmax(nearest, g[0] + (g[i] - g[0]) * (1.0 - smoothstep(at)));
        nearest = fmax(nearest, g[0] + (g[i + 1] - g[0]) * (1.0 - smoothstep(edge / len)));
    }
    /* Something thinner than the probes' spacing (a 10 cm bar, 5 cm deep)
     * can lie between two of them unseen: a level ray along the way, a
     * sole's height over the ground at the toe, meets its near face, and
     * the ground just past that is its top. */
    ab_v3 low = ab_v3_add(flat_part(r, toe), ab_v3_scale(r->up, g[0] + 0.5 * r->f->foot_offset));
    ab_phys_hit face;
    if (!ab_phys_ray(w, low, ab_v3_add(low, ab_v3_scale(dir, len)), 0, &face, err))
        return false;
    if (face.found && fabs(ab_v3_dot(face.normal, r->up)) <= 0.7071) {
        double d = ab_v3_dot(ab_v3_sub(face.point, low), dir), top = none;
        bool ok;
        ab_v3 past = ab_v3_add(toe, ab_v3_scale(dir, d + TOE_ROOM * r->height));
        if (!ground_under(r, w, past, from_up, lowest, &top, &ok, err))
            return false;
        if (ok)
            nearest = fmax(nearest, g[0] + (top - g[0]) * (1.0 - smoothstep(d / len)));
    }
    /* A thin bar ahead is a sliver of the average (0.5 cm of a 10 cm bar):
     * the foot clears the highest ground coming as well, weighted by how
     * near it is, which for a single step is the average itself. */
    *ahead = fmax(sum, nearest);
    return true;
}

/* How far leg k's ankle target must move so the shin and the foot, placed
 * as the current pose has them but shifted with the ankle, clear static
 * geometry: spheres along the shin (0.02 H) and the foot (0.005 H), each
 * pushed out along its contact normal, the push scaled by how far along
 * the shin the sphere sits (the knee barely moves with the ankle). Each
 * push is the sphere's depth and as much again, at most LEG_PUSH_HAIR of
 * the height more, so that it ends clear of what it met. It grows from
 * nothing with the depth: a toe resting just on the ground (its sphere
 * touching it, as a foot laid flat has it) got the whole hair for a depth
 * of 1e-9 or no push at all as rounding fell, 2 mm between the same scene
 * in metres and in centimetres. */
#define LEG_PUSH_HAIR 0.001
static bool leg_push(const ab_reach *r, ab_phys_world *w, int k, ab_v3 target, ab_v3 *push,
                     ab_err *err)
{
    *push = ab_v3_make(0, 0, 0);
    ab_v3 knee = r->model[r->knee[k]].t, ankle = r->model[r->foot[k]].t;
    ab_v3 shift = ab_v3_sub(target, ankle);
    ab_v3 toe = ab_v3_add(toe_at(r, r->model, k), shift);
    struct { ab_v3 p; double radius, lever; } probe[5] = {
        {ab_v3_lerp(knee, target, 0.5), 0.02, 0.5},
        {ab_v3_lerp(knee, target, 0.75), 0.02, 0.75},
        {target, 0.02, 1.0},
        {ab_v3_lerp(target, toe, 0.5), 0.005, 1.0},
        {toe, 0.005, 1.0},
    };
    for (int i = 0; i < 5; i++) {
        ab_phys_contact c[2];
        int n = 0;
        double rad = probe[i].radius * r->height;
        if (!ab_phys_sphere_query(w, probe[i].p, rad, 0, c, 2, &n, err))
            return false;
        if (n == 0 || c[0].distance >= rad)
            continue;
        double into = rad - c[0].distance;
        double depth = (into + fmin(into, LEG_PUSH_HAIR * r->height)) / probe[i].lever;
        if (depth > ab_v3_len(*push))
            *push = ab_v3_scale(c[0].normal, depth);
    }
    return true;
}


/* How far (flat) foot k's target must move back so that its toe, on the
 * way from where the last tick left it to where effector e puts it, stops
 * short of a riser or a wall: a ray along the toe's flat motion at its new
 * height, from where it was. A dragged or swinging foot whose ankle is
 * still over the lower step has its toe over the riser first, which the
 * ground under the ankle does not see; floors and slopes (normals within
 * 45 degrees of up) are the lift's business. toe_local: the toe in the
 * foot joint's frame. */
static bool toe_block(const ab_reach *r, ab_phys_world *w, int k, const ab_fabrik_effector *e,
                      ab_v3 toe_local, ab_v3 *back, ab_err *err)
{
    *back = ab_v3_make(0, 0, 0);
    if (!r->toe_set[k])
        return true;
    ab_quat rot = e->has_orient ? e->orient : r->model[r->foot[k]].r;
    ab_v3 toe = ab_v3_add(e->target, ab_quat_rotate(rot, toe_local));
    ab_v3 move = flat_part(r, ab_v3_sub(toe, r->toe_last[k]));
    double len = ab_v3_len(move), room = TOE_ROOM * r->height;
    if (!(len > 1e-9 * r->height))
        return true;
    ab_v3 dir = ab_v3_scale(move, 1.0 / len);
    ab_phys_hit hit;
    if (!ab_phys_ray(w, ab_v3_sub(toe, move), ab_v3_add(toe, ab_v3_scale(dir, room)), 0, &hit, err))
        return false;
    if (!hit.found || fabs(ab_v3_dot(hit.normal, r->up)) > 0.7071)
        return true;
    ab_v3 n = ab_v3_norm_or(flat_part(r, hit.normal), ab_v3_scale(dir, -1));
    double d = ab_v3_dot(ab_v3_sub(toe, hit.point), n);
    if (d < room)
        *back = ab_v3_scale(n, room - d);
    return true;
}

/* The foot short of a riser ahead of its sole, however it comes to be
 * there: a level ray at the sole's height (half the ankle's over it) from
 * the ankle along the foot to its toe, TOE_ROOM past it; a steep face met
 * there pushes the foot back along itself. toe_block sees a riser the toe
 * moves into; a foot that came down from above in front of one (its swing
 * had cleared the step, its step ended short of it) sank its toes 8 cm
 * into the step as it planted. */
static bool toe_riser(const ab_reach *r, ab_phys_world *w, const ab_fabrik_effector *e, int k,
                      ab_v3 toe_local, double sole_up, ab_v3 *back, double *top, ab_err *err)
{
    *back = ab_v3_make(0, 0, 0);
    *top = -INFINITY;
    ab_quat rot = e->has_orient ? e->orient : r->model[r->foot[k]].r;
    ab_v3 along = flat_part(r, ab_quat_rotate(rot, toe_local));
    double len = ab_v3_len(along), room = TOE_ROOM * r->height;
    if (!(len > 1e-9 * r->height))
        return true;
    ab_v3 dir = ab_v3_scale(along, 1.0 / len);
    ab_v3 from = ab_v3_add(flat_part(r, e->target), ab_v3_scale(r->up, sole_up));
    ab_phys_hit hit;
    if (!ab_phys_ray(w, from, ab_v3_add(from, ab_v3_scale(dir, len + room)), 0, &hit, err))
        return false;
    if (!hit.found || fabs(ab_v3_dot(hit.normal, r->up)) > 0.7071)
        return true;
    double need = len + room - ab_v3_dot(ab_v3_sub(hit.point, from), dir);
    if (!(need > 0))
        return true;
    *back = ab_v3_scale(dir, -need);
    /* the riser's top: the ground just past its face */
    bool found;
    double from_up = up_of(r, e->target) + r->f->foot_ray_up;
    if (!ground_under(r, w, ab_v3_add(hit.point, ab_v3_scale(dir, room)), from_up, -INFINITY, top,
                      &found, err))
        return false;
    if (!found)
        *top = up_of(r, e->target) + r->f->foot_ray_up;
    return true;
}

/* The toes keep to the near side of a riser until the foot has risen over
 * it (toe_block). A held foot stops where they meet it and lets go (it can
 * slide no further); a foot on its way anywhere else is held back, and
 * what holds it back eases off (ab_follow, smooth_time) once it is clear,
 * rather than letting it catch up with the animation in one tick. */
static bool keep_toes_back(ab_reach *r, ab_phys_world *w, int k, ab_fabrik_effector *e,
                           ab_v3 toe_local, double ground, double planting, double dt,
                           ab_err *err)
{
    if (!r->locked[k]) {
        ab_v3 *b = &r->toe_back[k], *v = &r->toe_back_rate[k];
        double tau = r->f->smooth_time;
        ab_follow(&b->x, &v->x, 0, dt, tau, r->height);
        ab_follow(&b->y, &v->y, 0, dt, tau, r->height);
        ab_follow(&b->z, &v->z, 0, dt, tau, r->height);
        e->target = ab_v3_add(e->target, *b);
    }
    /* A foot coming down in front of a riser draws back from it on its way
     * down: by how far its sole would stand short of the riser on the
     * ground, eased in (from rest) as the sole comes down to within
     * RISER_EASE of the riser's top, and as the foot plants. Found only
     * once the sole had sunk below the step's top, the whole of it came
     * at once (the ankle moved 9 cm back in a frame, 10 cm at a bar). */
    ab_v3 back, short_of, planted_short;
    double top, sole_now = up_of(r, e->target) - 0.5 * r->f->foot_offset;
    double sole_planted = ground + 0.5 * r->f->foot_offset;
    if (!toe_riser(r, w, e, k, toe_local, sole_planted, &planted_short, &top, err))
        return false;
    double near = 1.0 - smoothstep((sole_now - top) / (RISER_EASE * r->height));
    double want = ab_v3_len(planted_short) * fmax(planting, near);
    /* It lets go of it smoothly: passing over the riser, the ground under
     * the ankle becomes the step's and the riser is gone at once. */
    double *drawn = &r->riser_back[k], *rate = &r->riser_back_rate[k];
    ab_follow(drawn, rate, want, dt, r->f->smooth_time, r->height);
    if (*drawn <= want) {
        /* drawn in as the riser comes: already eased, and at rest
         * where it stops (no further, as a rate kept would carry it) */
        *drawn = want;
        *rate = 0;
    }
    ab_quat rot = e->has_orient ? e->orient : r->model[r->foot[k]].r;
    ab_v3 along = ab_v3_norm_or(flat_part(r, ab_quat_rotate(rot, toe_local)), ab_v3_make(0, 0, 0));
    e->target = ab_v3_sub(e->target, ab_v3_scale(along, *drawn));
    /* what is still short where the sole is now moves the foot at once */
    if (!toe_block(r, w, k, e, toe_local, &back, err) ||
        !toe_riser(r, w, e, k, toe_local, sole_now, &short_of, &top, err))
        return false;
    /* a foot short of a riser stands there: its lock goes with it */
    e->target = ab_v3_add(e->target, short_of);
    if (r->locked[k])
        r->lock[k] = ab_v3_add(r->lock[k], short_of);
    e->target = ab_v3_add(e->target, back);
    if (r->locked[k]) {
        r->lock[k] = ab_v3_add(r->lock[k], back);
        /* more than a slide's worth: a toe that grazes the riser's face by
         * a few micrometres (a foot landing 2 cm short of a bar) stands */
        if (ab_v3_len(back) > RELEASE_SLIDE * r->height)
            r->released[k] = true;
    } else {
        r->toe_back[k] = ab_v3_add(r->toe_back[k], back);
    }
    return true;
}

/* A hand's push off its wall (a fraction of the height) that eases in over
 * the whole of its reach's weight. */
#define PUSH_SPAN 0.15

/* On the way to its wall, hand k (its joint and its fingers, as effector e
 * places and turns it) stays on the near side of the wall's plane by the
 * hand's radius: the straight way from where the arm swings to the wall
 * can cross it, the fingers first. The plane is the goal's: its normal is
 * where the goal turns the palm from. */
static void keep_off_wall(const ab_reach *r, int k, ab_fabrik_effector *e)
{
    ab_v3 n = ab_v3_scale(ab_quat_rotate(r->hand_goal_rot[k], r->hand_palm[k]), -1);
    ab_v3 on_wall = ab_v3_sub(r->hand_goal[k], ab_v3_scale(n, r->hand_radius * 1.15));
    ab_v3 tip = ab_v3_add(e->target, ab_quat_rotate(e->orient, r->hand_bone[k]));
    ab_v3 points[3] = {e->target, ab_v3_lerp(e->target, tip, 0.5), tip};
    double need = 0;
    for (int q = 0; q < 3; q++)
        need = fmax(need, AB_BAKE_HAND_RADIUS * r->height - ab_v3_dot(ab_v3_sub(points[q], on_wall), n));
    /* eased in with the reach (all of it from a weight of 0.2, a longer
     * push over more of the reach, the whole of it for PUSH_SPAN): the
     * walking pose can swing the hand into a wall before the wall is in
     * reach, and the whole push at once moved it 10 cm and turned the
     * upper arm 57 degrees in the reach's first frame; an A-pose's arm
     * walking into a wall's end, pushed 36 cm over 0.2 of the reach, moved
     * 23 cm a frame and turned the elbow 48 degrees */
    double span = fmin(1.0, fmax(0.2, need / (PUSH_SPAN * r->height)));
    double in = smoothstep(r->hand_w[k] / span);
    e->target = ab_v3_add(e->target, ab_v3_scale(n, need * in));
}

/* The best wall contact for side k (0 left, 1 right) and the hand goal on
 * it. False in *found when nothing is in reach. */
static bool touch_goal(ab_reach *r, ab_phys_world *w, const ab_xform *model, ab_v3 feet,
                       ab_v3 forward, int k, bool *found, ab_v3 *goal, ab_quat *goal_rot,
                       int *object, ab_err *err)
{
    enum { MAXC = 64 };
    ab_phys_contact c[MAXC];
    int count = 0;
    *found = false;
    ab_v3 centre = ab_v3_add(feet, ab_v3_scale(r->up, r->f->touch_height));
    if (!ab_phys_sphere_query(w, centre, r->f->touch_radius, 0, c, MAXC, &count, err))
        return false;
    if (count > MAXC)
        count = MAXC;
    ab_v3 left = ab_v3_norm_or(ab_v3_cross(r->up, forward), ab_v3_make(1, 0, 0));
    ab_v3 side = k == 0 ? left : ab_v3_scale(left, -1);
    ab_v3 shoulder = model[r->shoulder[k]].t;
    double reach = 0.95 * r->arm_len[k];
    double best = INFINITY;
    int pick = -1;
    for (int i = 0; i < count; i++) {
        if (ab_v3_dot(ab_v3_scale(c[i].normal, -1), side) <= r->f->touch_side_dot)
            continue;
        /* In reach when the surface's plane is: the hand goes to the part of
         * it nearest the shoulder, not to the sphere's closest point. */
        double d = fabs(ab_v3_dot(ab_v3_sub(shoulder, c[i].point), c[i].normal));
        if (d < reach && d < best) {
            best = d;
            pick = i;
        }
    }
    if (pick < 0)
        return true;
    ab_v3 n = c[pick].normal;
    /* Aim a little ahead of and below the shoulder, then find the wall there. */
    ab_v3 spot = ab_v3_add(shoulder, ab_v3_add(ab_v3_scale(forward, 0.3 * r->arm_len[k]),
                                               ab_v3_scale(r->up, -0.15 * r->arm_len[k])));
    ab_v3 on_plane = ab_v3_sub(spot, ab_v3_scale(n, ab_v3_dot(ab_v3_sub(spot, c[pick].point), n)));
    ab_phys_hit hit;
    ab_v3 from = ab_v3_add(on_plane, ab_v3_scale(n, 0.2 * r->height));
    if (!ab_phys_ray(w, from, ab_v3_sub(on_plane, ab_v3_scale(n, 0.2 * r->height)), 0, &hit, err))
        return false;
    /* No wall where the hand would go (past its end): nothing to touch, so
     * the hand lets go instead of reaching back for the nearest corner. */
    if (!hit.found || hit.handle != c[pick].handle)
        return true;
    ab_v3 point = hit.point;
    n = hit.normal;
    ab_v3 target = ab_v3_add(point, ab_v3_scale(n, r->hand_radius * 1.15));
    if (ab_v3_dist(target, shoulder) >= reach)
        return true;
    /* Palm onto the wall, fingers along it, ahead and slightly up. */
    ab_v3 along = ab_v3_sub(forward, ab_v3_scale(n, ab_v3_dot(forward, n)));
    along = ab_v3_norm_or(ab_v3_add(along, ab_v3_scale(r->up, 0.4)), r->up);
    ab_quat rot = align(r->hand_bone[k], r->hand_palm[k], along, ab_v3_scale(n, -1));
    *goal = target;
    *goal_rot = rot;
    *object = c[pick].id;
    *found = true;
    return true;
}

/* How high p lies over the ground's plane through `on` of normal n, along
 * the up axis. */
static double above_ground(const ab_reach *r, ab_v3 on, ab_v3 n, ab_v3 p)
{
    return ab_v3_dot(ab_v3_sub(p, on), n) / fmax(ab_v3_dot(n, r->up), 0.1);
}

/* Heel and toe. A foot turns about the edge of its sole that stays on the
 * ground: its heel, the ground under the ankle of the foot laid flat
 * (foot_offset below it), or its ball, the ground under its toe. Both and
 * the axis across the foot are in the foot joint's frame, from the foot
 * laid flat (rotation `flat`) on ground of normal n; toe_local: the toe
 * in that frame. */
typedef struct foot_sole {
    ab_v3 heel, ball;
    ab_v3 across;  /* unit; a turn about it by a positive angle lifts the heel */
    double length; /* heel to ball */
} foot_sole;

static foot_sole sole_of(const ab_reach *r, ab_quat flat, ab_v3 n, ab_v3 toe_local)
{
    ab_v3 heel = ab_v3_scale(r->up, -r->f->foot_offset);
    ab_v3 toe = ab_quat_rotate(flat, toe_local);
    /* straight down onto the ground's plane through the heel */
    ab_v3 ball = ab_v3_sub(toe, ab_v3_scale(r->up, above_ground(r, heel, n, toe)));
    ab_v3 along = ab_v3_sub(ball, heel);
    ab_v3 across = ab_v3_norm_or(ab_v3_cross(n, along), ab_v3_any_perp(n));
    ab_quat unturn = ab_quat_conj(flat);
    return (foot_sole){ab_quat_rotate(unturn, heel), ab_quat_rotate(unturn, ball),
                       ab_quat_rotate(unturn, across), ab_v3_len(along)};
}

/* The turn by `angle` across the sole of a foot with rotation `orient`. */
static ab_quat across_turn(const foot_sole *sole, ab_quat orient, double angle)
{
    return ab_quat_axis_angle(ab_quat_rotate(orient, sole->across), angle);
}

/* The foot's rotation `orient` turned by `angle` across its sole. */
static ab_quat pivot_turn(const foot_sole *sole, ab_quat orient, double angle)
{
    return ab_quat_norm(ab_quat_mul(across_turn(sole, orient, angle), orient));
}

/* The foot at *ankle with rotation *orient turned by `angle` across its
 * sole about its ball (on_ball) or its heel, that edge staying where it
 * is. */
static void turn_about(const foot_sole *sole, double angle, bool on_ball, ab_v3 *ankle,
                       ab_quat *orient)
{
    if (angle == 0)
        return;
    ab_v3 edge = ab_v3_add(*ankle, ab_quat_rotate(*orient, on_ball ? sole->ball : sole->heel));
    ab_quat turn = across_turn(sole, *orient, angle);
    *ankle = ab_v3_add(edge, ab_quat_rotate(turn, ab_v3_sub(*ankle, edge)));
    *orient = ab_quat_norm(ab_quat_mul(turn, *orient));
}

/* The foot at *ankle with rotation *orient turned by `angle` about its
 * ball (angle > 0: the heel lifts) or its heel (< 0: the toes lift), that
 * edge staying where it is. A foot already on its ball, its heel lifted by
 * `lifted` (>= 0), turns back about its ball until it lies flat, and only
 * past that about its heel. */
static void pivot_foot(const foot_sole *sole, double angle, double lifted, ab_v3 *ankle,
                       ab_quat *orient)
{
    if (angle < 0 && lifted > 0) {
        double back = fmax(angle, -lifted);
        turn_about(sole, back, true, ankle, orient);
        angle -= back;
    }
    turn_about(sole, angle, angle > 0, ankle, orient);
}

/* How far (radians, >= 0) the pose lifts foot k's heel: the angle its
 * sole (heel to ball, of `sole`) dips below the ground's plane of unit
 * normal n toward the ball. A planted foot keeps it, turned on its ball
 * where it holds (heel-off, as the keys roll the foot behind the body onto
 * its toes): laid flat, the default character's leg behind could not
 * reach its ankle and pulled the hips down 0.11 H at every step. */
static double pose_heel_lift(const ab_reach *r, int k, const foot_sole *sole, ab_v3 n)
{
    ab_v3 along = ab_quat_rotate(r->model[r->foot[k]].r, ab_v3_sub(sole->ball, sole->heel));
    double l = ab_v3_len(along), down = l > 0 ? -ab_v3_dot(along, n) / l : 0;
    return down > 0 ? asin(fmin(down, 1.0)) : 0;
}

/* The heel lift a held foot keeps: the pose's, as far as a walk leads the
 * pose (walk_w), and the less the more the body has turned from the foot's
 * heading, none from TURN_HOLD: at a corner a foot on its ball, turned 50
 * degrees from the shin above it, lay past its ankle's limit, and the
 * clamp turned it 51 degrees in a frame. */
static double kept_lift(const ab_reach *r, int k, const foot_sole *sole, ab_v3 n, double walk_w,
                        double body_heading)
{
    double turned = r->heading_set[k] ? fabs(wrap_angle(r->held_heading[k] - body_heading)) : 0;
    return pose_heel_lift(r, k, sole, n) * walk_w * (1.0 - smoothstep(turned / TURN_HOLD));
}

/* How far turning a foot of rotation `orient` by `angle` across its sole
 * (pivot_foot) moves its ankle. */
static ab_v3 pivot_shift(const foot_sole *sole, ab_quat orient, double angle)
{
    ab_v3 ankle = ab_v3_make(0, 0, 0);
    pivot_foot(sole, angle, 0, &ankle, &orient);
    return ankle;
}

/* Foot k laid flat on ground of normal n: the rest pose's foot turned to
 * the heading it holds (else `heading`) and tilted onto the slope. */
static ab_quat flat_foot(const ab_reach *r, int k, ab_v3 n, double heading)
{
    double h = r->heading_set[k] ? r->foot_heading[k] : heading;
    return ab_quat_mul(ab_quat_from_to(r->up, n),
                       ab_quat_mul(ab_quat_axis_angle(r->up, h), r->rest_foot_rot[k]));
}

/* Foot k's toe in its own joint's frame, as the pose has it. */
static ab_v3 toe_in_foot(const ab_reach *r, int k)
{
    const ab_xform *m = &r->model[r->foot[k]];
    return ab_quat_rotate(ab_quat_conj(m->r), ab_v3_sub(toe_at(r, r->model, k), m->t));
}

/* Where foot k lies planted on ground of normal n, before it is held
 * anywhere: *flat laid flat (flat_foot), its sole (*sole), turned on its
 * ball by the heel lift it keeps (*lift, kept_lift). Returns how far that
 * turn moves the ankle. Both the hips' need and the targets take it.
 * lift may be NULL. */
static ab_v3 rest_placement(const ab_reach *r, int k, ab_v3 n, double walk_w, double body_heading,
                            ab_quat *flat, foot_sole *sole, double *lift)
{
    *flat = flat_foot(r, k, n, body_heading);
    *sole = sole_of(r, *flat, n, toe_in_foot(r, k));
    double turn = kept_lift(r, k, sole, n, walk_w, body_heading);
    if (lift)
        *lift = turn;
    return pivot_shift(sole, *flat, turn);
}

/* How far (radians) foot k with model rotation `orient` under a shin of
 * model rotation `shin` lies past its ankle's limit (0 within it). */
static double ankle_excess(const ab_reach *r, int k, ab_quat shin, ab_quat orient)
{
    ab_quat rest = r->ch->skel->joints[r->foot[k]].rest_rot;
    ab_quat d = ab_quat_mul(ab_quat_mul(ab_quat_conj(shin), orient), ab_quat_conj(rest));
    return ab_limit_excess(&r->ankle_limit[k], ab_quat_norm(d));
}

/* The pivot's search: steps of PIVOT_STEP out to PIVOT_MAX either way,
 * then halving the step where the foot comes within its limit. */
#define PIVOT_STEP (AB_PI / 90)
#define PIVOT_MAX (AB_PI / 2)
#define PIVOT_HALVINGS 24

/* The pivot nearest to none that brings foot k (rotation `orient`, laid
 * on the ground as the pose's heel lift has it, under a shin of rotation
 * `shin`) within its ankle's limit: as it lies as far as the limit lets
 * it, the rest a turn on its heel or its ball. When no pivot does (the
 * foot past the limit sideways or in twist), the one that brings it
 * nearest, and false in *fits. */
static double pivot_angle(const ab_reach *r, int k, ab_quat shin, const foot_sole *sole,
                          ab_quat orient, bool *fits)
{
    double best = 0, least = ankle_excess(r, k, shin, orient);
    *fits = true;
    if (least <= 0)
        return 0;
    for (int i = 1; i * PIVOT_STEP <= PIVOT_MAX + 1e-12; i++) {
        double found = NAN;
        for (int side = 1; side >= -1; side -= 2) {
            double in = side * i * PIVOT_STEP, out = side * (i - 1) * PIVOT_STEP;
            double ex = ankle_excess(r, k, shin, pivot_turn(sole, orient, in));
            if (ex > 0) {
                if (ex < least - 1e-9)
                    least = ex, best = in;
                continue;
            }
            for (int h = 0; h < PIVOT_HALVINGS; h++) {
                double mid = 0.5 * (in + out);
                if (ankle_excess(r, k, shin, pivot_turn(sole, orient, mid)) > 0)
                    out = mid;
                else
                    in = mid;
            }
            if (!(fabs(in) >= fabs(found)))
                found = in;
        }
        if (!isnan(found))
            return found;
    }
    *fits = false;
    return best;
}

/* How many times a tick may solve again for the feet's pivots. */
#define PIVOT_SOLVES 4

/* After a solve that put foot k's ankle where pivot `aimed` does: the
 * pivot its solved shin wants, in *next, and whether to keep it (true) or
 * solve again with it. The foot keeps the pivot it was solved for where
 * that holds the ankle within its limit and lies within `tolerance` (along
 * the foot) of what the shin wants, so its edge on the ground is exactly
 * where the solve put it; else the next solve aims a hair past what the
 * shin wants (half the tolerance), so that the ankle, solved there, is
 * within its limit. Where no pivot brings the ankle within its limit the
 * one nearest does, once the solves agree on it. */
static bool pivot_settled(const ab_reach *r, int k, const foot_sole *sole, ab_quat flat,
                          double aimed, double tolerance, double *next)
{
    ab_quat shin = r->model[r->knee[k]].r;
    bool fits;
    double want = pivot_angle(r, k, shin, sole, flat, &fits);
    double off = fabs(aimed - want) * sole->length;
    if (fits && off <= tolerance && ankle_excess(r, k, shin, pivot_turn(sole, flat, aimed)) <= 0) {
        *next = aimed;
        return true;
    }
    if (!fits && off <= tolerance) {
        *next = want;
        return true;
    }
    *next = want;
    if (fits && want != 0 && sole->length > 0)
        *next += copysign(0.5 * tolerance / sole->length, want);
    return false;
}

/* A foot's pivot turns at most PIVOT_RATE radians a second from the last
 * tick's: where its ankle's limit would turn it further (a foot on its
 * ball turned along by the body at a corner, no pivot bringing it within
 * the limit, the nearest jumped 1.2 radians in a tick and the foot dropped
 * 6 cm), the limit's clamp takes the rest. */
#define PIVOT_RATE 24.0

static double pivot_step(const ab_reach *r, int k, double want, double dt)
{
    double was = r->pivot_before[k], most = PIVOT_RATE * dt;
    return dt > 0 ? fmin(was + most, fmax(was - most, want)) : want;
}

/* Foot k's rotation after the solve: its effector's, pivoted as its solved
 * shin wants (r->pivot) from `flat` when it pivots, and within its ankle's
 * limit whatever it is. */
static void place_foot(const ab_reach *r, int k, const ab_fabrik_effector *e, const foot_sole *sole,
                       ab_quat flat, bool pivots, ab_xform *local)
{
    int j = r->foot[k];
    if (e->has_orient) {
        ab_quat orient = pivots ? pivot_turn(sole, flat, r->pivot[k]) : e->orient;
        local[j].r = ab_quat_norm(ab_quat_mul(ab_quat_conj(r->model[r->knee[k]].r), orient));
    }
    if (!r->ankle_limited[k])
        return;
    ab_quat rest = r->ch->skel->joints[j].rest_rot;
    ab_quat d = ab_quat_norm(ab_quat_mul(local[j].r, ab_quat_conj(rest)));
    if (ab_limit_excess(&r->ankle_limit[k], d) > 0)
        local[j].r = ab_quat_norm(ab_quat_mul(ab_limit_clamp(&r->ankle_limit[k], d), rest));
}

/* How fast (radians per second) a reaching hand may turn. */
#define HAND_TURN_RATE 24.0

/* The orientation hand k reaches with: `want`, as far as HAND_TURN_RATE
 * lets it turn from where the last tick left the hand, while it reaches
 * in or lets go (on its wall, it lies as the wall does). A walking hand
 * hangs palm in, and one laid on a wall on its side turns it out, most of
 * a half turn: eased in over the reach, it turned 51 degrees in a frame. */
static ab_quat hand_turn(const ab_reach *r, int k, ab_quat want, double dt)
{
    if (!r->hand_model_set[k] || r->hand_w[k] >= 1.0)
        return want;
    ab_quat last = r->hand_model[k];
    double ang = ab_quat_angle(ab_quat_mul(want, ab_quat_conj(last)));
    double most = HAND_TURN_RATE * dt;
    if (!(ang > most))
        return want;
    return ab_quat_slerp(last, want, most / ang);
}

/* Hand k's rotation after the solve: the orientation its effector asks
 * for, within the wrist's limit continuously from the last tick's (a
 * twist past its range stays at the end it left by). The solver takes the
 * nearer end, and a palm turned onto a wall that asks for a twist about a
 * half turn past the range swapped ends as the turn crossed it: the hand
 * flipped 180 degrees in a frame while it held the wall. The hand's end
 * joint turns nothing above it. */
static void place_hand(ab_reach *r, int k, const ab_fabrik_effector *e, ab_xform *local)
{
    int j = r->hand[k];
    ab_quat rest = r->ch->skel->joints[j].rest_rot;
    if (e->has_orient && r->wrist_limited[k] && r->hand_last_set[k]) {
        ab_quat parent = r->model[r->ch->skel->joints[j].parent].r;
        ab_quat d = ab_quat_norm(
            ab_quat_mul(ab_quat_mul(ab_quat_conj(parent), e->orient), ab_quat_conj(rest)));
        d = ab_limit_clamp_from(&r->wrist_limit[k], d, r->hand_last[k]);
        local[j].r = ab_quat_norm(ab_quat_mul(d, rest));
    }
    r->hand_last[k] = ab_quat_norm(ab_quat_mul(local[j].r, ab_quat_conj(rest)));
    r->hand_last_set[k] = true;
}

/* The lift's shape over foot k's swing, 0 to 1 and back: a sine over the
 * part of the swing since it began here (swing_from). A walk from standing
 * starts its cycle part way through a swing: the cycle's own progress
 * there snapped the ankle 5 cm up in a frame as the foot let go (21
 * degrees of knee). A squared sine, which would also start with zero
 * speed, rises later and steeper: 17.8 degrees of knee in a frame of the
 * flat walk where the sine gives 14.7. */
static double swing_lift_shape(ab_reach *r, int k, double swing)
{
    if (!(swing > 0)) {
        r->swing_last[k] = 0;
        return 0;
    }
    if (!(r->swing_last[k] > 0) || swing < r->swing_last[k])
        r->swing_from[k] = r->swing_last[k] > 0 ? 0 : swing; /* a swing begins */
    r->swing_last[k] = swing;
    double left = 1.0 - r->swing_from[k];
    double u = left > 1e-3 ? fmin(1.0, fmax(0.0, (swing - r->swing_from[k]) / left)) : 1.0;
    return sin(AB_PI * u);
}

/* Whether the foot other than k holds the body while k steps: it has not
 * let go and is planted more than `plant` (a standing step: more down than
 * up, 0.5: coming down from a step of its own, it lets the next foot lift,
 * a body turning in place turns on, and the foot that waited for the other
 * to be all the way down had been left that much further behind). */
static bool other_foot_holds(const ab_reach *r, int k, double plant)
{
    return !r->released[1 - k] && r->plant_w[1 - k] > plant;
}

bool ab_reach_tick(ab_reach *r, ab_phys_world *world, const ab_xform *scene_root, ab_xform *local,
                   ab_v3 forward, double speed, const ab_reach_gait *gait, bool grounded,
                   double dt, ab_bake_frame *rep, ab_err *err)
{
    int stance = gait->stance;
    /* How far a walk cycle leads the pose (none standing, none in a run
     * from a run factor of 1/3): a held foot keeps the heel lift the
     * cycle's keys give it, and one letting go keeps where it stood along
     * the way. Standing, a planted foot lies flat (a clip's supporting foot
     * rolling onto its toes turned 60 degrees in a frame as it locked), and
     * so does a running one, whose contact is short (rolled onto its ball,
     * it slid 0.024 H along the ground as it lifted off) */
    double walk_w = fmin(1.0, fmax(0.0, gait->cycle_weight)) * fmax(0.0, 1.0 - 3.0 * gait->run_factor);
    double progress = gait->progress, run_factor = gait->run_factor;
    const ab_skel *s = r->ch->skel;
    const ab_bake_features *f = r->f;
    double tau = f->smooth_time;
    double to_char = 1.0 / scene_root->s.x; /* scene lengths -> character units */
    ab_v3 up_char = ab_quat_rotate(ab_quat_conj(scene_root->r), r->up);
    ab_pose_to_model(s, local, scene_root, r->model);
    ab_v3 feet = rep->position;
    double body_heading = heading_of(r, forward);

    /* 1. How low must the hips go: ducking and reaching the ground. */
    double now = 0, ahead = 0, clearance = NAN;
    duck_bend bend;
    if (r->duck_on) {
        bend_plan(r, local, forward, &bend);
        if (!duck_need(r, world, r->model, &bend, forward, speed, &now, &ahead, &clearance, err))
            return false;
    }
    double attack = tau * 0.5, release = tau * 2.0;
    /* Attack while the need is at the duck or above: held at the ceiling's
     * need (`now`) in one tick, the duck meets the same need measured
     * again in the next, equal but for rounding, and the last bit chose the
     * attack or the slow release (the bake in centimetres ducked 8e-6 H
     * apart from the one in metres, and the feet followed). */
    bool rising = ahead > r->duck - DUCK_TIE * r->height;
    ab_follow(&r->duck, &r->duck_rate, ahead, dt, rising ? attack : release, r->height);
    if (r->duck < now) {
        /* never less than the ceiling over the head needs now */
        r->duck = now;
        r->duck_rate = fmax(r->duck_rate, 0);
    }
    rep->head_clearance = clearance;
    rep->duck = r->duck;

    double ground[2] = {0, 0}, clear[2] = {0, 0};
    ab_v3 ground_at[2]; /* where each foot's ground was found (its flat part) */
    ab_v3 gnormal[2] = {r->up, r->up};
    bool has_ground[2] = {false, false};
    double need_drop = 0;
    /* Feet let go gradually in the air and hold the ground at once on
     * landing; but not while the body, not rising, is still within a
     * ledge's height over the ground both last stood on: they keep it, a
     * held foot its hold (a capsule rolling off a 10 cm bar or a step's
     * nose leaves the ground for a few frames: the feet let go, the
     * landing snapped a foot 12 cm back onto its plant in a frame, and a
     * foot let go on a step slid back under the pose onto the step above,
     * 17 cm up). A jump rises: its feet let go as it takes off. */
    double body_up = up_of(r, feet);
    bool near_ground = r->body_up_set && body_up <= r->body_up_last;
    for (int k = 0; k < 2; k++) {
        double over = body_up - r->last_ground[k];
        near_ground &= r->ground_seen[k] && over >= 0 && over < LEDGE_DROP * r->height;
    }
    r->body_up_last = body_up;
    r->body_up_set = true;
    if (grounded)
        r->feet_lin = 1.0;
    r->feet_weight = ab_ramp(&r->feet_lin, grounded || near_ground ? 1.0 : 0.0, dt, tau);
    for (int k = 0; k < 2 && r->feet_on; k++) {
        ab_v3 ankle = r->model[r->foot[k]].t;
        /* The ground under where the foot stands: its lock while it holds,
         * else where the animation has it, as far toward the lock as it
         * still holds and for what a riser holds it back by (as the
         * target will be). */
        double held = r->locked[k] ? 1.0 : r->hold_w[k] * r->feet_weight * r->ground_w[k];
        ab_v3 at = ab_v3_add(ankle, ab_v3_scale(flat_part(r, ab_v3_sub(r->lock[k], ankle)), held));
        if (!r->locked[k])
            at = ab_v3_add(at, r->toe_back[k]);
        ground_at[k] = flat_part(r, at);
        ab_v3 from = ab_v3_add(at, ab_v3_scale(r->up, f->foot_ray_up));
        ab_phys_hit hit;
        if (!ab_phys_ray(world, from, ab_v3_sub(from, ab_v3_scale(r->up, f->foot_ray_down)), 0, &hit,
                         err))
            return false;
        /* Ground far below the feet (past a ledge) is not for standing on. */
        double lowest = up_of(r, feet) - LEDGE_DROP * r->height;
        has_ground[k] = hit.found && up_of(r, hit.point) >= lowest;
        if (has_ground[k]) {
            ground[k] = r->last_ground[k] = up_of(r, hit.point);
            if (!slope_under(r, world, from, hit.normal, &gnormal[k], err))
                return false;
            r->ground_seen[k] = true;
        } else {
            /* No ground: the foot lets go of the last it stood on, gently. */
            ground[k] = r->last_ground[k];
            if (!r->ground_seen[k])
                r->plant_lin[k] = r->ground_lin[k] = 0;
        }
        /* What the foot clears when it swings: the ground ahead of its toe,
         * followed without a jump of speed, never below the ground under
         * the foot itself. */
        double coming, hard;
        bool seen;
        ab_v3 shift = flat_part(r, ab_v3_sub(at, ankle));
        if (!swing_ground(r, world, k, shift, forward, lowest, ground[k], &coming, &hard, &seen,
                          err))
            return false;
        if (!r->clear_set[k]) {
            r->clear[k] = coming;
            r->clear_rate[k] = 0;
            r->clear_set[k] = true;
        }
        ab_follow(&r->clear[k], &r->clear_rate[k], coming, dt, CLEAR_TAU * tau, r->height);
        double under = has_ground[k] ? fmax(hard, ground[k]) : hard;
        if (r->clear[k] < under) {
            r->clear[k] = under;
            r->clear_rate[k] = fmax(r->clear_rate[k], 0);
        }
        clear[k] = r->clear[k];
        /* Level ground: what the swing clears and the ground under the toe
         * are the ground under the foot (no step's nose ahead or below). */
        double level_tol = LANDING_LEVEL * r->height;
        bool level = has_ground[k] && clear[k] <= ground[k] + level_tol &&
                     hard >= ground[k] - level_tol;
        bool any = has_ground[k] || seen;
        r->ground_w[k] = ab_ramp(&r->ground_lin[k], any ? 1.0 : 0.0, dt, tau);
        /* A foot the leg could no longer reach was let go: it lifts off
         * (as a runner's does, with the leg stretched behind) rather than
         * sliding along the ground, and plants again at the next step, or,
         * standing, once it has let go (a step back under the body). */
        if (stance != r->last_stance || (stance < 0 && r->plant_w[k] == 0))
            r->released[k] = false;
        /* How far the hips must come down for the leg to reach the ground
         * under the pose's ankle, and under where the foot stands (its
         * lock, as far as it holds). A held foot keeps the hips as low as
         * it needs, coming down no faster than HIPS_RISE, rather than slide
         * as they rise with the pose: a landing's crouch rising, the stand
         * pose taking over at a stop (a planted foot slid 0.1 H there). */
        ab_quat flat;
        foot_sole sole;
        ab_v3 lift = rest_placement(r, k, gnormal[k], walk_w, body_heading, &flat, &sole, NULL);
        double need_pose = leg_need(r, k, ankle, ground[k], lift);
        double need_at = leg_need(r, k, at, ground[k], lift);
        double rise = HIPS_RISE * r->height * dt;
        double need_held = fmax(need_pose, fmin(need_at, r->feet_drop + rise));
        double need = need_pose + (need_held - need_pose) * r->hold_w[k];
        /* Standing, a held foot that keeps the hips lower than the pose
         * would have them steps into the pose instead: it lets go, lifts,
         * and plants again where the pose has it; one foot at a time, the
         * other holding. */
        bool other_holds = other_foot_holds(r, k, 0.5);
        double turned = fabs(wrap_angle(r->held_heading[k] - body_heading));
        if (stance < 0 && r->locked[k] && r->plant_w[k] > 0.99 && other_holds &&
            (need_at > need_pose + STAND_STEP * r->height || turned > STEP_TURN))
            r->released[k] = r->stepping[k] = true;
        /* Toe-off: a held foot behind the body that the leg could reach
         * (on its ball, as far as it keeps the keys' heel lift) only with
         * the hips coming down faster than HIPS_RISE lets go. The keys lift
         * it there, the run's most: held flat on the ground to the end of
         * its step it pulled the hips down 0.024 H a frame at every step of
         * a jog. */
        bool toes_up = walk_w > 0 && other_foot_holds(r, k, 0.99) &&
                       up_of(r, toe_at(r, r->model, k)) - ground[k] > TOE_OFF * r->height;
        if (stance == k && progress > 0.5 && r->locked[k] &&
            (fmax(need_pose, need_at) > r->feet_drop + rise || turned >= TURN_HOLD || toes_up))
            r->released[k] = true;
        bool lifted = stance == -1 && up_of(r, ankle) - body_up - f->foot_offset > POSE_LIFT * r->height;
        bool planted = (stance == -1 || stance == k) && has_ground[k] && !r->released[k] && !lifted;
        /* Planting eases in and out over the smoothing time so the switch
         * from one foot to the other never pops. Over level ground a foot
         * comes down ahead of its stance, its plant starting when what is
         * left of the ramp takes as long as is left until then, so that it
         * is on the ground through the whole of its stance: eased in as the
         * stance began, a running foot was fully down only for the last
         * frame or two of its 0.15 s on the ground, and hovered over it the
         * rest. Where a step lies ahead or below, the ground under the foot
         * is not yet where it comes down: it keeps clear of the edge and
         * plants at its stance. */
        bool landing = !planted && level && !r->released[k] && !lifted &&
                       gait->until_down[k] <= (1.0 - r->plant_lin[k]) * tau + 0.5 * dt;
        r->plant_w[k] = ab_ramp(&r->plant_lin[k], planted || landing ? 1.0 : 0.0, dt, tau);
        /* It holds its ground point once it is down: at its stance, or as
         * the plant ramp arrives just ahead of it. */
        bool holds = (planted || (landing && r->plant_lin[k] >= 1.0)) && (grounded || near_ground);
        if (holds && !r->locked[k]) {
            /* It holds where it is now: where the animation put it, or on
             * the way there from where it last held. */
            r->lock[k] = r->lock_set[k] ? r->stand[k] : ankle;
            r->hold_lin[k] = 1;
            /* where a riser held it back is where it stands */
            r->toe_back[k] = r->toe_back_rate[k] = ab_v3_make(0, 0, 0);
            r->riser_back[k] = r->riser_back_rate[k] = 0;
            /* and it keeps the heading it came down with */
            r->held_heading[k] = r->heading_set[k] ? r->foot_heading[k] : body_heading;
        }
        if (holds && r->plant_w[k] < 1.0) {
            /* on its way down it turns with the body, to keep the heading
             * it has as it lands */
            r->held_heading[k] = body_heading;
        } else if (holds) {
            double lag = wrap_angle(r->held_heading[k] - body_heading);
            r->held_heading[k] = body_heading + fmax(-TURN_HOLD, fmin(TURN_HOLD, lag));
        }
        /* Letting go, the foot leaves its ground point as it rises, not
         * along the ground: the hold eases out by the square of what it
         * has let go (a running foot slid 0.07 H back to the pose with its
         * ball on the ground as its plant eased out). */
        double hold = ab_ramp(&r->hold_lin[k], holds ? 1.0 : 0.0, dt, tau);
        r->hold_w[k] = 1.0 - (1.0 - hold) * (1.0 - hold);
        /* the foot turns from the heading it holds to the body's as it lets go */
        r->foot_heading[k] =
            body_heading + wrap_angle(r->held_heading[k] - body_heading) * r->hold_w[k];
        r->heading_set[k] = true;
        if (stance >= 0 || (r->plant_w[k] >= 1.0 && !r->released[k]))
            r->stepping[k] = false;
        if (!r->lock_set[k])
            r->lock[k] = ankle;
        r->lock_set[k] = true;
        /* a foot that stops holding keeps its place along the walk from
         * here (see the slide below), until the pose's swing passes it */
        r->keeps_place[k] = holds ? false : r->keeps_place[k] || r->locked[k];
        r->locked[k] = holds;
        /* A swinging foot brings the hips down ahead of its stance, for
         * the ground under it, over the last LAND_AHEAD of its swing: with
         * the heels behind the body lifting as the keys lift them, the hips
         * stand high as the foot ahead lands, and met only as it planted,
         * the leg could not reach the ground (its toes caught a bar it came
         * down in front of). */
        bool swinging = stance != -1 && stance != k && !r->released[k];
        double landing_soon = swinging && has_ground[k] && !planted
                                  ? 1.0 - smoothstep(gait->until_down[k] / LAND_AHEAD)
                                  : 0.0;
        double counts = fmax(r->plant_w[k], landing_soon);
        if (counts > 0 && r->feet_weight > 0) {
            /* as much as the foot is planted, and its ground counts: a
             * foot coming down ahead of the body brings the hips down as
             * it plants, not all at once at the switch of stance (a 5 cm
             * drop in one frame), and one that lets go lets them up as it
             * lifts off, not at once (the leg could no longer reach the
             * foot it was still lifting: a foot behind on a lower step was
             * snatched up into the next riser); one that took off brings
             * them no further down than they may come */
            double weighted = need * counts * r->ground_w[k];
            if (!planted)
                weighted = fmin(weighted, r->feet_drop + rise);
            need_drop = fmax(need_drop, weighted);
        }
    }
    r->last_stance = stance;
    need_drop = fmin(need_drop, 0.2 * r->height) * r->feet_weight;
    r->feet_drop = fmax(ab_smooth(r->feet_drop, need_drop, dt, tau, r->height), need_drop);
    /* The duck bends the spine, the hips take what the bend does not. */
    double bent = 0;
    if (r->duck_on) {
        double angle = bend_angle(r, &bend, r->duck);
        r->duck_lead = bend_lead(&bend, angle);
        bent = bend_apply(&bend, r, angle, local);
    }
    double drop = r->duck - bent + r->feet_drop;
    rep->hips_drop = drop;
    if (drop > 0 || bent > 0) {
        local[r->root].t = ab_v3_sub(local[r->root].t, ab_v3_scale(up_char, drop * to_char));
        ab_pose_to_model(s, local, scene_root, r->model);
    }
    if (r->neff == 0)
        return true;

    /* 2. Targets. Unused effectors aim where the pose has them (no work). */
    ab_v3 left = ab_v3_norm_or(ab_v3_cross(r->up, forward), ab_v3_make(1, 0, 0));
    for (int e = 0; e < r->neff; e++) {
        r->eff[e].target = r->model[r->eff[e].joint].t;
        r->eff[e].has_orient = 0;
    }
    /* Each foot's sole, and its target before it pivots. */
    foot_sole sole[2];
    ab_v3 flat_target[2];
    ab_quat flat_orient[2];
    /* how far each placed foot lies turned on its ball: the pose's heel
     * lift, as far as the foot is planted */
    double on_ball[2] = {0, 0};
    bool pivots[2] = {false, false};
    for (int k = 0; k < 2 && r->feet_on; k++) {
        ab_fabrik_effector *e = &r->eff[r->eff_slot[AB_REACH_FOOT_L + k]];
        ab_v3 ankle = r->model[r->foot[k]].t;
        rep->foot[k].ground = has_ground[k] ? ground[k] : NAN;
        double pw = r->plant_w[k], pwg = pw * r->feet_weight;
        /* Planted: flat on the ground, the rest pose's foot turned to its
         * heading (the body's, or the one it holds) and tilted onto the
         * slope, the ankle at foot_offset, where the foot came down; then
         * turned on its ball as far as the pose lifts its heel. */
        ab_quat flat;
        double heel_lift;
        ab_v3 lifted = rest_placement(r, k, gnormal[k], walk_w, body_heading, &flat, &sole[k],
                                      &heel_lift); /* the ankle, as it lifts */
        ab_v3 toe_local = toe_in_foot(r, k);
        ab_quat rest_on = pivot_turn(&sole[k], flat, heel_lift);
        on_ball[k] = heel_lift * pwg;
        r->step_w[k] = ab_ramp(&r->step_lin[k], r->stepping[k] ? 1.0 : 0.0, dt, tau);
        if (r->ground_w[k] > 0) {
            double h = up_of(r, ankle) - ground[k];
            /* The animated height, planting blended toward the ankle at
             * foot_offset over the ground under it; but the ankle at least
             * a lift over its swing clear of the ground the swing clears
             * (the ground coming toward it, swing_ground; the ground under
             * it, as the foot plants). The lift alone brings a foot coming
             * down ahead of its stance onto the ground, so it lands from
             * above: blended down with the plant, a runner's foot skimmed
             * the floor 1-2 cm up for the last 20 cm before it landed. */
            double peak = f->foot_swing_lift * (WALK_LIFT + (1.0 - WALK_LIFT) * run_factor);
            /* a swing that the stop cuts short (the cycle handing the pose
             * over to the stand's) sets its foot down as a spring does, from
             * the speed it had, and as it plants: at once, the ankle fell
             * 4 cm in a frame */
            double shape = swing_lift_shape(r, k, gait->swing[k]), cut = 1.0;
            if (stance == -1 && shape < r->lift_shape[k]) {
                shape = fmax(shape, ab_follow(&r->lift_shape[k], &r->lift_rate[k], shape, dt,
                                              tau, 1.0));
                cut = 1.0 - pwg;
            } else {
                r->lift_rate[k] = dt > 0 ? (shape - r->lift_shape[k]) / dt : 0;
            }
            r->lift_shape[k] = shape;
            double lift = peak * shape * cut;
            /* a step standing lifts the foot as its plant lets go and sets
             * it down as it plants again (the pose has it on the ground);
             * one that begins off its plant (let go at a stop, the hips
             * risen past its reach) eases its lift in: it rose 0.03 H in a
             * frame */
            if (r->stepping[k])
                lift = f->foot_swing_lift * WALK_LIFT * fmin(1.0 - pw, r->step_w[k]);
            double posed = h + (f->foot_offset + ab_v3_dot(lifted, r->up) - h) * pwg;
            double floor = f->foot_offset + lift + (clear[k] - ground[k]) * (1 - pwg);
            double dh = fmax(posed, floor) - h;
            ab_quat orient = ab_quat_slerp(r->model[r->foot[k]].r, rest_on, pwg);
            /* Whatever the blend, the toes stay above what the swing clears
             * (the ground, once planted): where the toe lands with this
             * orientation decides the last lift. */
            double toe_h = h + dh + up_of(r, ab_quat_rotate(orient, toe_local));
            double over = (clear[k] - ground[k] + 0.005 * r->height) * (1 - pwg);
            dh += fmax(0, over - toe_h);
            /* Ground that has gone (past a ledge) fades out of the correction. */
            ab_v3 off = flat_part(r, ab_v3_sub(ab_v3_add(r->lock[k], lifted), ankle));
            double held_w = r->hold_w[k] * r->feet_weight;
            ab_v3 slide = ab_v3_scale(off, held_w);
            /* Walking, a foot letting go where the pose has it further
             * back (a slow walk's keys carry the foot back faster than the
             * body goes on) keeps where it stood along the way until the
             * pose's swing brings it past: eased back to the pose, it was
             * thrown 0.2-0.37 m back before it swung forward. Only from
             * letting go: held to a plant long gone, the swinging foot of
             * a walk that reversed was drawn ahead out of reach, and
             * snapped 21 cm back as it planted. */
            ab_v3 onward = ab_v3_norm_or(flat_part(r, forward), ab_v3_make(0, 0, 0));
            double back = ab_v3_dot(off, onward);
            if (back <= 0)
                r->keeps_place[k] = false; /* the pose is past it (or the body turned) */
            if (r->keeps_place[k])
                slide = ab_v3_add(slide, ab_v3_scale(onward, back * (r->feet_weight - held_w) * walk_w));
            ab_v3 fix = ab_v3_add(slide, ab_v3_scale(r->up, dh));
            e->target = ab_v3_add(ankle, ab_v3_scale(fix, r->ground_w[k]));
            e->has_orient = 1;
            e->orient = orient;
            /* Running has flight phases, walking does not: a running foot
             * that would slide after the body lets go and lifts off; a
             * walking one slides and keeps the ground (the walk cycles here
             * cover less ground than the body, and a walk whose feet let go
             * spends most of its steps in the air). */
            double slid = r->locked[k] ? keep_in_reach(r, k, ankle, &e->target) : 0;
            /* Standing (the walk stopped, a landing's crouch rising), a
             * foot the leg cannot keep steps instead: it lets go, the pose
             * takes it under the body and it plants again; one foot at a
             * time, the other holding. */
            bool steps = stance < 0 && other_foot_holds(r, k, 0.5) && pw > 0.99;
            if (slid > RELEASE_SLIDE * r->height && (run_factor >= 0.5 || steps)) {
                r->released[k] = true;
                r->stepping[k] = steps;
            }
        }
        double planting = has_ground[k] && r->ground_w[k] > 0 ? pwg : 0;
        if (!keep_toes_back(r, world, k, e, toe_local, ground[k], planting, dt, err))
            return false;
        /* on the ground: at its stance (coming down ahead of it, the foot
         * is fully planted a tick early with the last of its swing's lift
         * still under it) */
        bool stands = stance == -1 || stance == k;
        rep->foot[k].planted = stands && has_ground[k] && pw > 0.99 && r->feet_weight > 0.99;
        if (!rep->foot[k].planted) {
            /* Off the ground or swinging, a leg can still meet an edge. A
             * foot that lifts off starts flat on the ground, its toe
             * touching it: the push comes in as the plant lets go. */
            ab_v3 push;
            if (!leg_push(r, world, k, e->target, &push, err))
                return false;
            double keep = 1.0 - pwg;
            e->target = ab_v3_add(e->target, ab_v3_scale(push, keep));
        } else if (r->locked[k]) {
            /* A held foot whose shin or toes meet something other than the
             * ground it stands on (a stair's riser it was drawn against)
             * lets go, and the swing's push takes it clear. */
            ab_v3 push;
            if (!leg_push(r, world, k, e->target, &push, err))
                return false;
            if (ab_v3_dot(push, r->up) < 0.5 * ab_v3_len(push) &&
                ab_v3_len(push) > 0.005 * r->height)
                r->released[k] = true;
        }
        /* The foot held flat stands where it came down, turned on its
         * ball as the pose lifts its heel; where the ankle's limit lets it
         * lie only so far, it pivots on its heel or its ball. The solve
         * finds how far, starting from where the last two ticks' pivots
         * lead. */
        r->stand[k] = flat_target[k] = e->target;
        flat_orient[k] = e->orient;
        pivots[k] = r->ankle_limited[k] && e->has_orient;
        if (!pivots[k])
            r->pivot[k] = r->pivot_before[k] = 0;
        double guess = 2 * r->pivot[k] - r->pivot_before[k];
        r->pivot_before[k] = r->pivot[k];
        r->pivot[k] = pivot_step(r, k, guess, dt);
        pivot_foot(&sole[k], r->pivot[k], on_ball[k], &e->target, &e->orient);
    }
    for (int k = 0; k < 2 && r->touch_on; k++) {
        bool found = false;
        ab_v3 goal;
        ab_quat goal_rot;
        int object = -1;
        if (!touch_goal(r, world, r->model, feet, forward, k, &found, &goal, &goal_rot, &object, err))
            return false;
        if (found) {
            r->hand_goal[k] = goal;
            r->hand_goal_rot[k] = goal_rot;
            r->hand_has_goal[k] = true;
        } else if (r->hand_has_goal[k]) {
            /* Its wall has ended: the hand lets go moving on with the body,
             * not held back at the wall's last point (it braked from the
             * body's speed to a stop in one frame). */
            r->hand_goal[k] = ab_v3_add(r->hand_goal[k], ab_v3_sub(feet, r->hand_goal_feet[k]));
        }
        r->hand_goal_feet[k] = feet;
        r->hand_w[k] = ab_ramp(&r->hand_lin[k], found ? 1.0 : 0.0, dt, f->touch_blend_time);
        if (r->hand_w[k] == 0 && !found) {
            r->hand_w[k] = 0;
            r->hand_has_goal[k] = false;
        }
        rep->hand[k].weight = r->hand_w[k];
        rep->hand[k].contact = found;
        rep->hand[k].object = found ? object : -1;
        rep->hand[k].gap = -1;
        rep->hand[k].target = r->model[r->hand[k]].t;
        if (r->hand_has_goal[k] && r->hand_w[k] > 0) {
            ab_fabrik_effector *e = &r->eff[r->eff_slot[AB_REACH_HAND_L + k]];
            e->target = ab_v3_lerp(r->model[r->hand[k]].t, r->hand_goal[k], r->hand_w[k]);
            e->has_orient = 1;
            /* The palm turns flat ahead of the reach (done at 60% of it), so
             * the fingers come to the wall along it instead of poking in as
             * a half-turned hand arrives. */
            double turned = smoothstep(r->hand_w[k] / 0.6);
            e->orient = hand_turn(r, k, ab_quat_slerp(r->model[r->hand[k]].r, r->hand_goal_rot[k], turned), dt);
            if (found)
                keep_off_wall(r, k, e);
            rep->hand[k].target = e->target;
        }
    }
    if (r->duck_on) {
        ab_fabrik_effector *e = &r->eff[r->eff_slot[AB_REACH_HEAD]];
        /* The head stays where the duck's bend put it (the solve keeps
         * the bend rather than undo it), turned as it has it. */
        if (r->duck > 0) {
            e->has_orient = 1;
            e->orient = r->model[r->head].r;
        }
    }
    /* Knees bend forward (over the foot's toes: halfway to the heading it
     * holds, the hip's twist and the ankle's taking a share each), elbows
     * down and back. */
    int p = 0;
    for (int k = 0; k < 2; k++) {
        if (r->feet_on) {
            double knee = body_heading + KNEE_TURN * wrap_angle(r->foot_heading[k] - body_heading);
            ab_v3 toward = ab_quat_rotate(ab_quat_axis_angle(r->up, knee), r->rest_forward);
            toward = pose_knee_bend(r, k, toward);
            r->poles[p++].target = ab_v3_add(r->model[r->knee[k]].t, ab_v3_scale(toward, r->height));
        }
        if (r->touch_on) {
            /* out to the side, or, reaching a wall, away from it: the elbow
             * of a hand laid on a close wall was bent out through it */
            ab_v3 side = ab_v3_scale(left, k == 0 ? 0.2 : -0.2);
            if (r->hand_has_goal[k]) {
                ab_v3 n = flat_part(r, ab_quat_rotate(r->hand_goal_rot[k], r->hand_palm[k]));
                side = ab_v3_scale(ab_v3_norm_or(n, ab_v3_scale(side, -5.0)), -0.3);
            }
            ab_v3 down_back = ab_v3_add(ab_v3_scale(r->up, -0.5),
                                        ab_v3_add(ab_v3_scale(forward, -0.3), side));
            double pull = r->hand_w[k] * r->hand_w[k];
            r->poles[p++].target =
                ab_v3_add(r->model[r->elbow[k]].t, ab_v3_scale(down_back, pull * r->height));
        }
    }

    /* 3. Solve, with the feet's pivots. */
    ab_fabrik_stats stats;
    ab_fabrik_job job;
    memset(&job, 0, sizeof job);
    job.skel = s;
    job.pose = r->start;
    job.root = scene_root;
    job.effectors = r->eff;
    job.neffectors = r->neff;
    job.limits = r->ch->limits;
    job.nlimits = r->ch->limits ? s->count : 0;
    job.poles = r->poles;
    job.npoles = r->npoles;
    job.iterations = f->ik_iterations;
    /* Tick after tick the targets move a little: plain iterations keep
     * the solved pose moving with them (an accelerated solve of the head's
     * or a hand's chain could end on another of its solutions, a pop). */
    job.plain = 1;
    job.tolerance = (f->ik_tolerance > 0 ? f->ik_tolerance : AB_FABRIK_DEFAULT_TOLERANCE) *
                    scene_root->s.x;
    job.out_pose = local;
    job.out_count = r->n;
    job.out_error = r->err_out;
    job.out_reached = r->reached;
    job.out_neffectors = AB_REACH_EFFECTORS;
    job.out_stats = &stats;
    memcpy(r->start, local, (size_t)r->n * sizeof *local);
    rep->ik_iterations = 0;
    /* How far a foot pivots depends on how its shin leans, which depends on
     * where the pivot puts its ankle: the solve starts from the pivots the
     * last ticks lead to and, while the shin it gives wants another
     * (pivot_settled: one that moves the foot's far edge by more than the
     * solve's tolerance, which is as near as the solve places the ankle,
     * or one the ankle needs to keep within its limit), solves again from
     * the same pose with the ankles where that one puts them, at most
     * PIVOT_SOLVES times. */
    for (int solve = 0;; solve++) {
        if (!ab_fabrik_run(&job, r->plan, err))
            return ab_err_context(err, "solving the tick's IK");
        rep->ik_iterations += stats.iterations;
        ab_pose_to_model(s, local, scene_root, r->model);
        bool settled[2] = {true, true};
        double next[2] = {0, 0};
        for (int k = 0; k < 2 && r->feet_on; k++)
            if (pivots[k]) {
                settled[k] = pivot_settled(r, k, &sole[k], flat_orient[k], r->pivot[k],
                                           job.tolerance, &next[k]);
                double step = pivot_step(r, k, next[k], dt);
                if (step != next[k]) {
                    next[k] = step;
                    settled[k] = step == r->pivot[k];
                }
            }
        bool last = (settled[0] && settled[1]) || solve == PIVOT_SOLVES;
        for (int k = 0; k < 2; k++) {
            if (settled[k])
                continue;
            /* past the last solve, the pivot its shin wants: the ankle
             * within its limit, the edge off by what is left */
            r->pivot[k] = next[k];
            if (last)
                continue;
            ab_fabrik_effector *e = &r->eff[r->eff_slot[AB_REACH_FOOT_L + k]];
            e->target = flat_target[k];
            e->orient = flat_orient[k];
            pivot_foot(&sole[k], next[k], on_ball[k], &e->target, &e->orient);
        }
        if (last)
            break;
    }
    /* The feet take their orientations exactly, pivoted as the solved
     * shins want (the solver would turn them into the ankle's limit about
     * the ankle, tipping a planted foot's toes into the ground); what a
     * pivot cannot bring within the limit (sideways, the twist) the limit
     * takes off. The hands and the head keep the orientations the solver
     * gave them, within their limits (a palm turns toward its wall as far
     * as the wrist lets it, a ducking head tips with the neck past what it
     * can hold level). An end joint's rotation changes nothing above it,
     * so positions stay solved. */
    for (int k = 0; k < 2 && r->feet_on; k++)
        place_foot(r, k, &r->eff[r->eff_slot[AB_REACH_FOOT_L + k]], &sole[k], flat_orient[k],
                   pivots[k], local);
    for (int k = 0; k < 2 && r->touch_on; k++)
        place_hand(r, k, &r->eff[r->eff_slot[AB_REACH_HAND_L + k]], local);
    ab_pose_to_model(s, local, scene_root, r->model);
    for (int k = 0; k < 2 && r->touch_on; k++) {
        r->hand_model[k] = r->model[r->hand[k]].r;
        r->hand_model_set[k] = true;
    }
    for (int k = 0; k < 2; k++) {
        if (r->feet_on) {
            const ab_xform *m = &r->model[r->foot[k]];
            r->toe_last[k] = toe_at(r, r->model, k);
            r->toe_set[k] = true;
            rep->foot[k].target = r->eff[r->eff_slot[AB_REACH_FOOT_L + k]].target;
            rep->foot[k].ik_error = r->err_out[r->eff_slot[AB_REACH_FOOT_L + k]];
            /* how far it is turned from lying flat: the limit's pivot on
             * the heel lift the plant keeps */
            rep->foot[k].pivot = r->pivot[k] + on_ball[k];
            rep->foot[k].heel = ab_v3_add(m->t, ab_quat_rotate(m->r, sole[k].heel));
            rep->foot[k].ball = ab_v3_add(m->t, ab_quat_rotate(m->r, sole[k].ball));
            rep->foot[k].height = has_ground[k] ? up_of(r, m->t) - ground[k] : NAN;
            rep->foot[k].ground_gap = NAN;
            if (has_ground[k]) {
                ab_v3 on = ab_v3_add(ground_at[k], ab_v3_scale(r->up, ground[k]));
                rep->foot[k].ground_gap = fmin(above_ground(r, on, gnormal[k], rep->foot[k].heel),
                                               above_ground(r, on, gnormal[k], rep->foot[k].ball));
            }
        }
        if (r->touch_on)
            rep->hand[k].ik_error = r->err_out[r->eff_slot[AB_REACH_HAND_L + k]];
    }
    return true;
}
