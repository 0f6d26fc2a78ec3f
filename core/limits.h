/* Joint limits: cones (circular and elliptical), hinges and twist ranges.
 *
 * A limit constrains a joint's rotation relative to its rest rotation,
 * expressed in the parent's frame (the frame in which the joint's OFFSET and
 * rest rotation are written; for BVH, whose rest rotations are identity, the
 * joint's local rotation itself):
 *
 *     D = local.r * conj(rest_rot)          (identity at rest)
 *
 * All axes below are in that frame and all angles in radians.
 *
 * BALL: D is split into swing * twist about `axis` (the cone's centre,
 * normally the bone's direction at rest). The swing tilts the axis by an
 * angle phi toward some direction e perpendicular to it; with the tilt
 * written as the angle vector (x, y) = phi * (e.side, e.up), where
 * side = axis x up, the joint is inside its cone when
 *
 *     (x / cone_x)^2 + (y / cone_y)^2 <= 1
 *
 * with cone_y = cone[AB_CONE_UP] for y >= 0 and cone[AB_CONE_DOWN] below,
 * cone_x = cone[AB_CONE_SIDE] for x >= 0 and cone[AB_CONE_OTHER] below: one
 * quarter ellipse per quadrant, as in the FABRIK paper (equal angles give a
 * circular cone; an angle of pi leaves that direction free). A half-angle of
 * 0 shuts its side: with both sides of one axis at 0 the bone moves in one
 * plane only. When `twist` is set, the twist angle about `axis` (in (-pi,
 * pi], right-hand rule) stays in [twist_min, twist_max].
 *
 * HINGE: D must be a rotation about `axis` by an angle in [min, max] (0 at
 * rest, right-hand rule); every other component of the rotation is removed.
 *
 * Clamping projects: a swing outside its cone is pulled back radially (its
 * direction kept, its angle cut to the boundary; a shut side moves the tilt
 * onto the open line), a twist or hinge angle outside its range goes to the
 * nearer end, and a hinge keeps the angle that best aims the bone. */
#ifndef AB_LIMITS_H
#define AB_LIMITS_H

#include "core/err.h"
#include "core/rsqrt.h"
#include "core/skel.h"
#include "core/vecmath.h"

/* The solver calls the limit tests below for every limited joint in every
 * pass: inline them into its loops, where their vectors stay in registers
 * (a call passes them through memory). */
#define AB_LIMIT_INLINE static inline __attribute__((always_inline))

typedef enum ab_limit_type {
    AB_LIMIT_NONE = 0, /* unconstrained */
    AB_LIMIT_BALL,     /* cone + optional twist range */
    AB_LIMIT_HINGE,    /* one axis, angle range */
} ab_limit_type;

enum { AB_CONE_UP = 0, AB_CONE_SIDE = 1, AB_CONE_DOWN = 2, AB_CONE_OTHER = 3 };

typedef struct ab_joint_limit {
    ab_limit_type type;
    /* BALL: centre of the cone; HINGE: the hinge axis. Parent's frame, any
     * length. Zero = the bone's direction at rest (rest_rot * child OFFSET,
     * taking the child the solver moves, else the first child); a HINGE
     * needs it. */
    ab_v3 axis;
    /* BALL: the direction of cone[AB_CONE_UP], perpendicular to axis (its
     * component along axis is dropped). Zero = ab_v3_any_perp(axis). */
    ab_v3 up;
    /* BALL: half-angles in [0, pi] toward +up, +side, -up, -side. */
    double cone[4];
    /* BALL: nonzero limits the twist to [twist_min, twist_max] within
     * [-pi, pi]; zero leaves the twist free. */
    int twist;
    double twist_min, twist_max;
    /* HINGE: angle range within [-pi, pi], min <= max. */
    double min, max;
} ab_joint_limit;

/* A limit made ready for use: unit axes and precomputed half-angle terms.
 * Build it with ab_limit_prepare; the fields are read-only afterwards. */
typedef struct ab_limit_frame {
    ab_limit_type type;
    ab_v3 axis, up, side; /* unit; side = axis x up */
    ab_v3 bone;           /* unit bone direction at rest, or zero */
    double cone[4];
    double cos_inner;     /* cos(smallest cone half-angle / 2): inside without trig */
    /* cos of the smaller half-angle of each quadrant of the cone, indexed
     * 2 * (tilt below up) + (tilt toward -side), and cos of its half: quick
     * inside tests on a direction and on a rotation */
    double cos_quad[4], cos_quad_half[4];
    int axis_is_bone;     /* BALL: the cone's axis is the bone's direction */
    int twist;
    double tw_min, tw_max;
    /* sin and cos of the half-angles of the twist / hinge range ends */
    double smin, cmin, smax, cmax;
    ab_quat qmin, qmax; /* HINGE: rotations at the range ends */
    ab_v3 u0;           /* HINGE: the bone's rest direction square to the axis, unit */
    ab_v3 w0;           /* HINGE: axis x u0, where u0 turns to at a quarter turn */
    double lean, reach; /* HINGE: bone = lean axis + reach u0 */
    /* HINGE: cos and sin of the range's ends (whole angles), and whether the
     * range is wider than a half turn or narrower than a quarter: the range
     * tests on (cos, sin) pairs */
    double ce_min, se_min, ce_max, se_max;
    int wide, narrow;
    int aims;           /* HINGE: u0 exists (the bone does not lie along the axis) */
} ab_limit_frame;

/* Checks a limit's values (finite, in range, known type). `index` names it
 * in the message ("limit of joint %d"). */
bool ab_limit_check(const ab_joint_limit *l, int index, ab_err *err);

/* Resolves axes: `bone` is the bone's rest direction in the parent's frame
 * (any length; zero when the joint has no child or a zero-length one). False
 * with AB_E_RANGE when the limit needs an axis that neither it nor the bone
 * gives. */
bool ab_limit_prepare(const ab_joint_limit *l, ab_v3 bone, int index, ab_limit_frame *out,
                      ab_err *err);

/* The rotation nearest to D (see the projection rules above) that the limit
 * allows. D must be a unit quaternion; the result is unit. */
ab_quat ab_limit_clamp(const ab_limit_frame *f, ab_quat d);

/* As ab_limit_clamp, for a joint that moves: `prev` is its rotation a
 * moment before (the last result), within the limit. D within the limit
 * is kept (a hinge: as ab_limit_clamp gives it); outside it, where the
 * nearest allowed rotation jumps from one side of the limit to the other
 * as D moves on, this one goes the way prev does: a twist or hinge angle
 * past its range stops at the end by which a turn from prev's angle to
 * D's, the shorter way round, leaves the range (ab_limit_clamp takes the
 * nearer end, which changes as D crosses the middle of the angles the
 * range leaves out: a jump of the range's whole width), and a swing that
 * turns the axis straight back, where every tilt is as near, is pulled
 * back along prev's tilt. So a rotation that moves a little from one
 * moment to the next moves as little limited, but where it comes back
 * into a range by the end it did not leave by. (The solver's passes
 * take ab_limit_clamp: an iterate has no past to follow.) */
ab_quat ab_limit_clamp_from(const ab_limit_frame *f, ab_quat d, ab_quat prev);

/* HINGE: the allowed rotation that best aims the bone along v (a direction
 * in the parent's frame, any length), written to *q; false when v lies
 * along the axis or the bone does, so that no angle is better than another.
 * With `fast` (see core/rsqrt.h) *q is unit to 1e-8, else exactly. */
AB_LIMIT_INLINE bool ab_limit_hinge_aim(const ab_limit_frame *f, ab_v3 v, bool fast, ab_quat *q);

/* HINGE: the unit bone direction (parent's frame) under the rotation
 * ab_limit_hinge_aim gives, without making the rotation: one reciprocal
 * square root, and none when the angle is clamped. False as there. */
AB_LIMIT_INLINE bool ab_limit_hinge_dir(const ab_limit_frame *f, ab_v3 v, bool fast, ab_v3 *dir);

/* HINGE: true when the angle that best aims the bone along v (any length)
 * lies within the range, so that ab_limit_hinge_aim gives it unclamped
 * (and the bone then reaches every direction of its cone about the axis
 * exactly), or when v gives no angle. Two dot products and two cross
 * products of plane vectors: no square root, no trig. */
AB_LIMIT_INLINE bool ab_limit_hinge_free(const ab_limit_frame *f, ab_v3 v);

/* True when D is certainly inside the limit (a quick test without trig or
 * square roots: a swing within the smaller half-angle of its quadrant of
 * the cone and a twist within range); false means "clamp to find out". Inline: the solver
 * calls it for every limited joint in every pass. */
AB_LIMIT_INLINE bool ab_limit_inside(const ab_limit_frame *f, ab_quat d)
{
    if (f->type == AB_LIMIT_NONE)
        return true;
    if (f->type != AB_LIMIT_BALL)
        return false;
    /* With the twist about the axis T = (p axis, w) / |.|, the swing
     * S = D conj(T) has S.w = sqrt(p^2 + w^2) for unit D: the swing is within
     * the inner half-angle when p^2 + w^2 >= cos_inner^2. Beyond it, the
     * swing's vector part (w v - p (v x axis) with v = D's, the part along
     * the axis aside) tilts the axis toward (p v.side - w v.up,
     * w v.side + p v.up) on (side, up), up to a positive factor: that
     * quadrant's smaller half-angle bounds the cone there. Near a half turn
     * (p^2 + w^2 about 0) that direction is rounding: clamp to find out. The
     * twist tests are homogeneous in (p, w), so T need not be normalised. */
    double p = d.x * f->axis.x + d.y * f->axis.y + d.z * f->axis.z, w = d.w;
    double h2 = p * p + w * w;
    if (h2 < f->cos_inner * f->cos_inner) {
        double vs = d.x * f->side.x + d.y * f->side.y + d.z * f->side.z;
        double vu = d.x * f->up.x + d.y * f->up.y + d.z * f->up.z;
        int quad = (w * vs + p * vu < 0) * 2 + (p * vs - w * vu < 0);
        double c = f->cos_quad_half[quad];
        if (!(h2 > 1e-12 && h2 >= c * c))
            return false;
    }
    if (w < 0)
        p = -p, w = -w;
    if (!f->twist)
        return true;
    return p * f->cmin - w * f->smin >= 0.0 && p * f->cmax - w * f->smax <= 0.0;
}

/* BALL: the cone alone, for a unit direction `a` (parent frame) taken as
 * where the joint's rotation sends the cone's axis. True when a lies inside
 * the cone; else false with *out = the direction the clamp would send the
 * axis to (the swing pulled back as ab_limit_clamp pulls it). Cheaper than
 * a clamp: no quaternions, and trig only when a is outside the quadrant's
 * smaller half-angle. */
bool ab_limit_cone_dir_slow(const ab_limit_frame *f, ab_v3 a, ab_v3 *out); /* the full test */
AB_LIMIT_INLINE bool ab_limit_cone_dir(const ab_limit_frame *f, ab_v3 a, ab_v3 *out)
{
    /* inside the quadrant's smaller half-angle: inside, whatever the tilt's
     * direction (the common case, without a call) */
    double ca = ab_v3_dot(a, f->axis), xs = ab_v3_dot(a, f->side), yu = ab_v3_dot(a, f->up);
    double c = f->cos_quad[(yu < 0) * 2 + (xs < 0)];
    if (ca >= 0 && ca * ca >= c * fabs(c) * (ca * ca + xs * xs + yu * yu))
        return true;
    return ab_limit_cone_dir_slow(f, a, out);
}

/* A BVH joint writes its rotation through its rotation channels, so one
 * with fewer than three cannot write every rotation. This puts on lim
 * (s->count entries) what such a joint can write, so that IK turns it only
 * so: a joint without rotation channels keeps its rotation (a hinge of no
 * range); one with one turns about that channel's axis (a hinge over the
 * whole turn), and one with two about the first of them, with a warning
 * (a hinge from the rest rotation: a caller that keeps the second
 * channel's value gives the joint that channel's rotation as its rest, as
 * anim-bake ik does frame by frame). A hinge limit already about that axis is
 * kept; any other limit there is replaced, with a warning. Warnings go
 * through err, name `path` (the file the skeleton came from) and speak only
 * of joints marked in `turned` (NULL: of all). End Sites, which write
 * nothing and turn nothing, are left alone. Returns how many joints it
 * constrained. */
int ab_limits_from_channels(const ab_skel *s, ab_joint_limit *lim, const unsigned char *turned,
                            const char *path, ab_err *err);

/* How far D lies outside the limit, in radians (0 inside): the largest of
 * the swing's angle beyond the cone boundary in its direction, the twist's
 * distance from its range, and for a hinge the off-axis rotation angle and
 * the angle's distance from its range. */
double ab_limit_excess(const ab_limit_frame *f, ab_quat d);

/* Eases D (unit) back into the limit where it lies on a bound: a twist or
 * hinge angle within `margin` radians of an end of its range turns the
 * fraction k of the way to the range's middle, and a swing within margin
 * of the cone's boundary shortens by the fraction k along its own tilt. A
 * hinge also drops any turn off its axis. True, with the result in *out,
 * when some part was eased; false (and *out untouched) when D lies clear
 * of every bound. A D within the limit stays within it. */
bool ab_limit_ease(const ab_limit_frame *f, ab_quat d, double margin, double k, ab_quat *out);

/* Splits unit q into swing * twist with twist about unit `axis` and swing
 * about an axis perpendicular to it. When q turns `axis` by pi the twist is
 * the identity. Both results are unit with w >= 0. */
void ab_quat_swing_twist(ab_quat q, ab_v3 axis, ab_quat *swing, ab_quat *twist);

/* ------------------------------------------------------------ hinge, inline
 * The solver asks these of every hinge in every pass: inline, so that the
 * vectors stay in registers. */

/* The hinge angle theta that best aims the bone along v, as the pair
 * (c, s) = k (cos theta, sin theta) for some k > 0 (v's part in the hinge
 * plane, on u0 and w0). False when v (nearly) lies along the axis. */
AB_LIMIT_INLINE bool ab_limit_hinge_cs(const ab_limit_frame *f, ab_v3 v, double *c, double *s)
{
    *c = ab_v3_dot(f->u0, v);
    *s = ab_v3_dot(f->w0, v);
    double d2 = *c * *c + *s * *s;
    return d2 > 1e-18 * ab_v3_len2(v) && d2 > 1e-300;
}

/* For the angle of (c, s) (any positive length): 0 within the range, else
 * -1 (nearer its low end, round the circle) or +1. A range of a half turn
 * or less holds what lies between its ends' directions (for one under a
 * quarter turn, not their opposite: the cross products vanish there too);
 * a wider one all but what lies strictly beyond them. */
AB_LIMIT_INLINE int ab_limit_hinge_side(const ab_limit_frame *f, double c, double s)
{
    double from_min = f->ce_min * s - f->se_min * c; /* >= 0: counterclockwise of min */
    double to_max = c * f->se_max - s * f->ce_max;   /* >= 0: clockwise of max */
    double near_min = c * f->ce_min + s * f->se_min, near_max = c * f->ce_max + s * f->se_max;
    bool in = f->wide ? !(from_min < 0 && to_max < 0)
                      : from_min >= 0 && to_max >= 0 && (!f->narrow || near_min > 0 || near_max > 0);
    if (in)
        return 0;
    /* the nearer end has the larger cosine of the angle to it */
    return near_min >= near_max ? -1 : 1;
}

/* The angle that best aims the bone along v, as (c, s), and its side of
 * the range; false when there is none (no u0, or v along the axis). */
AB_LIMIT_INLINE bool ab_limit_hinge_angle(const ab_limit_frame *f, ab_v3 v, double *c, double *s,
                                        int *side)
{
    if (!f->aims || !ab_limit_hinge_cs(f, v, c, s))
        return false;
    *side = ab_limit_hinge_side(f, *c, *s);
    return true;
}

/* HINGE: the rotation about the axis by the angle of (c, s), r = |(c, s)|
 * > 0: (axis s, r + c) / sqrt(2 r (r + c)); past a quarter turn the same
 * rotation as (axis sgn(s) (r - c), |s|) / sqrt(2 r (r - c)), so that
 * neither cancels: its w stays >= 0, as qmin's and qmax's do. */
AB_LIMIT_INLINE ab_quat ab_limit_hinge_rot(const ab_limit_frame *f, double c, double s, double r,
                                           bool fast)
{
    ab_v3 h = f->axis;
    if (c >= 0) {
        double k = ab_div_sqrt(1.0, 2.0 * r * (r + c), fast);
        return (ab_quat){h.x * s * k, h.y * s * k, h.z * s * k, (r + c) * k};
    }
    double k = ab_div_sqrt(1.0, 2.0 * r * (r - c), fast), x = copysign((r - c) * k, s);
    return (ab_quat){h.x * x, h.y * x, h.z * x, fabs(s) * k};
}

AB_LIMIT_INLINE bool ab_limit_hinge_aim(const ab_limit_frame *f, ab_v3 v, bool fast, ab_quat *q)
{
    double c, s;
    int side;
    if (!ab_limit_hinge_angle(f, v, &c, &s, &side))
        return false;
    if (side)
        *q = side < 0 ? f->qmin : f->qmax;
    else
        *q = ab_limit_hinge_rot(f, c, s, sqrt(c * c + s * s), fast);
    return true;
}

AB_LIMIT_INLINE bool ab_limit_hinge_dir(const ab_limit_frame *f, ab_v3 v, bool fast, ab_v3 *dir)
{
    double c, s;
    int side;
    if (!ab_limit_hinge_angle(f, v, &c, &s, &side))
        return false;
    if (side) {
        c = side < 0 ? f->ce_min : f->ce_max;
        s = side < 0 ? f->se_min : f->se_max;
    } else {
        double k = ab_div_sqrt(1.0, c * c + s * s, fast);
        c *= k;
        s *= k;
    }
    double rc = f->reach * c, rs = f->reach * s;
    *dir = (ab_v3){f->lean * f->axis.x + rc * f->u0.x + rs * f->w0.x,
                   f->lean * f->axis.y + rc * f->u0.y + rs * f->w0.y,
                   f->lean * f->axis.z + rc * f->u0.z + rs * f->w0.z};
    return true;
}

AB_LIMIT_INLINE bool ab_limit_hinge_free(const ab_limit_frame *f, ab_v3 v)
{
    double c, s;
    int side;
    return !ab_limit_hinge_angle(f, v, &c, &s, &side) || side == 0;
}

#endif
