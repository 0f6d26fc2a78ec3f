#include "core/limits.h"

static const ab_v3 zero3 = {0, 0, 0};

static ab_quat quat_neg(ab_quat q) { return (ab_quat){-q.x, -q.y, -q.z, -q.w}; }

/* Angular distance between two angles, through the shorter way round. */
static double wrap_dist(double a, double b) { return fabs(remainder(a - b, 2.0 * AB_PI)); }

/* Distance of angle a from the range [lo, hi] (0 inside), on the circle. */
static double range_dist(double a, double lo, double hi)
{
    if (a >= lo && a <= hi)
        return 0.0;
    double dl = wrap_dist(a, lo), dh = wrap_dist(a, hi);
    return dl < dh ? dl : dh;
}

void ab_quat_swing_twist(ab_quat q, ab_v3 axis, ab_quat *swing, ab_quat *twist)
{
    if (q.w < 0)
        q = quat_neg(q);
    double p = q.x * axis.x + q.y * axis.y + q.z * axis.z;
    double l2 = p * p + q.w * q.w;
    ab_quat t;
    if (l2 < 1e-24) {
        t = ab_quat_identity(); /* a half turn of the axis: no twist to speak of */
    } else {
        double inv = 1.0 / sqrt(l2);
        t = (ab_quat){axis.x * p * inv, axis.y * p * inv, axis.z * p * inv, q.w * inv};
    }
    ab_quat s = ab_quat_mul(q, ab_quat_conj(t));
    if (s.w < 0)
        s = quat_neg(s);
    *swing = s;
    *twist = t;
}

bool ab_limit_check(const ab_joint_limit *l, int index, ab_err *err)
{
    const double pi = AB_PI * (1.0 + 1e-12);
    switch (l->type) {
    case AB_LIMIT_NONE:
        return true;
    case AB_LIMIT_BALL:
        if (!ab_v3_finite(l->axis) || !ab_v3_finite(l->up))
            return ab_err_set(err, AB_E_NUMBER, NULL, 0, 0,
                              "limit of joint %d: axis is not finite", index);
        for (int k = 0; k < 4; k++)
            if (!(l->cone[k] >= 0.0 && l->cone[k] <= pi))
                return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                                  "limit of joint %d: cone half-angle %d is %g, not in [0, pi]",
                                  index, k, l->cone[k]);
        if (l->twist && !(l->twist_min >= -pi && l->twist_max <= pi &&
                          l->twist_min <= l->twist_max))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "limit of joint %d: twist range [%g, %g] is not within [-pi, pi]",
                              index, l->twist_min, l->twist_max);
        return true;
    case AB_LIMIT_HINGE:
        if (!ab_v3_finite(l->axis))
            return ab_err_set(err, AB_E_NUMBER, NULL, 0, 0,
                              "limit of joint %d: axis is not finite", index);
        if (!(ab_v3_len(l->axis) > AB_EPS_LEN))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "limit of joint %d: a hinge needs an axis", index);
        if (!(l->min >= -pi && l->max <= pi && l->min <= l->max))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "limit of joint %d: hinge range [%g, %g] is not within [-pi, pi]",
                              index, l->min, l->max);
        return true;
    }
    return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "limit of joint %d: unknown type %d", index,
                      (int)l->type);
}

static void half_angle(double a, double *s, double *c)
{
    *s = sin(0.5 * a);
    *c = cos(0.5 * a);
}

bool ab_limit_prepare(const ab_joint_limit *l, ab_v3 bone, int index, ab_limit_frame *out,
                      ab_err *err)
{
    if (!ab_limit_check(l, index, err))
        return false;
    ab_limit_frame f = {0};
    f.type = l->type;
    f.bone = ab_v3_norm_or(bone, zero3);
    if (l->type == AB_LIMIT_NONE) {
        *out = f;
        return true;
    }
    f.axis = ab_v3_norm_or(l->axis, f.bone);
    if (!(ab_v3_len2(f.axis) > 0.5))
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                          "limit of joint %d: no axis given and the joint has no bone to take "
                          "it from",
                          index);
    if (l->type == AB_LIMIT_BALL) {
        ab_v3 up = ab_v3_sub(l->up, ab_v3_scale(f.axis, ab_v3_dot(l->up, f.axis)));
        f.up = ab_v3_len(up) > 1e-9 ? ab_v3_scale(up, 1.0 / ab_v3_len(up))
                                    : ab_v3_any_perp(f.axis);
        f.side = ab_v3_cross(f.axis, f.up);
        double inner = AB_PI;
        for (int k = 0; k < 4; k++) {
            f.cone[k] = l->cone[k] > AB_PI ? AB_PI : l->cone[k];
            if (f.cone[k] < inner)
                inner = f.cone[k];
        }
        for (int k = 0; k < 4; k++) {
            double cy = f.cone[k & 2 ? AB_CONE_DOWN : AB_CONE_UP];
            double cx = f.cone[k & 1 ? AB_CONE_OTHER : AB_CONE_SIDE];
            f.cos_quad[k] = cos(cx < cy ? cx : cy);
            f.cos_quad_half[k] = cos(0.5 * (cx < cy ? cx : cy));
        }
        f.cos_inner = cos(0.5 * inner);
        f.axis_is_bone = ab_v3_len2(f.bone) > 0.5 && ab_v3_dot(f.axis, f.bone) > 1.0 - 1e-15;
        f.twist = l->twist != 0;
        if (f.twist) {
            f.tw_min = l->twist_min < -AB_PI ? -AB_PI : l->twist_min;
            f.tw_max = l->twist_max > AB_PI ? AB_PI : l->twist_max;
            half_angle(f.tw_min, &f.smin, &f.cmin);
            half_angle(f.tw_max, &f.smax, &f.cmax);
        }
    } else {
        f.tw_min = l->min < -AB_PI ? -AB_PI : l->min;
        f.tw_max = l->max > AB_PI ? AB_PI : l->max;
        half_angle(f.tw_min, &f.smin, &f.cmin);
        half_angle(f.tw_max, &f.smax, &f.cmax);
        f.qmin = (ab_quat){f.axis.x * f.smin, f.axis.y * f.smin, f.axis.z * f.smin, f.cmin};
        f.qmax = (ab_quat){f.axis.x * f.smax, f.axis.y * f.smax, f.axis.z * f.smax, f.cmax};
        ab_v3 b0 = ab_v3_sub(f.bone, ab_v3_scale(f.axis, ab_v3_dot(f.bone, f.axis)));
        double b0l = ab_v3_len(b0);
        f.aims = b0l > 1e-6;
        f.u0 = f.aims ? ab_v3_scale(b0, 1.0 / b0l) : zero3;
        f.w0 = ab_v3_cross(f.axis, f.u0);
        f.lean = ab_v3_dot(f.bone, f.axis);
        f.reach = b0l;
        f.ce_min = cos(f.tw_min), f.se_min = sin(f.tw_min);
        f.ce_max = cos(f.tw_max), f.se_max = sin(f.tw_max);
        f.wide = f.tw_max - f.tw_min > AB_PI;
        f.narrow = f.tw_max - f.tw_min < 0.5 * AB_PI;
    }
    *out = f;
    return true;
}

/* For a rotation t about `axis` (t.w >= 0, any positive length): 0 when
 * its angle is in the frame's [tw_min, tw_max], else -1 (nearer the low
 * end, the shorter way round) or +1. No trig. A ball's twist range; a
 * hinge's takes ab_limit_hinge_side. */
static inline __attribute__((always_inline)) int range_side(const ab_limit_frame *f, ab_quat t)
{
    double p = t.x * f->axis.x + t.y * f->axis.y + t.z * f->axis.z;
    /* half-angle h in [-pi/2, pi/2]: h >= hmin <=> sin(h - hmin) >= 0 */
    double lo = p * f->cmin - t.w * f->smin, hi = p * f->cmax - t.w * f->smax;
    if (lo >= 0.0 && hi <= 0.0)
        return 0;
    /* the angle's distance d from an end (in [0, pi] round the circle) has
     * cos d = 1 - 2 sin^2(h - end/2): the nearer end has the smaller
     * |sin(h - end/2)|, which lo and hi are (times |t|) */
    return fabs(lo) <= fabs(hi) ? -1 : 1;
}

static ab_quat end_rotation(const ab_limit_frame *f, int side)
{
    double s = side < 0 ? f->smin : f->smax, c = side < 0 ? f->cmin : f->cmax;
    return (ab_quat){f->axis.x * s, f->axis.y * s, f->axis.z * s, c};
}

static double clampd(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

/* The swing's tilt as an angle vector (x, y) on (side, up); false when the
 * swing is (nearly) the identity. */
static bool swing_tilt(const ab_limit_frame *f, ab_quat s, double *phi, double *ex, double *ey)
{
    ab_v3 v = {s.x, s.y, s.z};
    double sl = ab_v3_len(v);
    if (!(sl > 1e-15))
        return false;
    ab_v3 e = ab_v3_scale(ab_v3_cross(v, f->axis), 1.0 / sl);
    *phi = 2.0 * atan2(sl, s.w);
    *ex = ab_v3_dot(e, f->side);
    *ey = ab_v3_dot(e, f->up);
    return true;
}

/* The largest swing angle the cone allows along tilt direction (ex, ey). */
static double cone_reach(const ab_limit_frame *f, double ex, double ey)
{
    double cx = ex >= 0 ? f->cone[AB_CONE_SIDE] : f->cone[AB_CONE_OTHER];
    double cy = ey >= 0 ? f->cone[AB_CONE_UP] : f->cone[AB_CONE_DOWN];
    const double tiny = 1e-12;
    if ((cx <= 0 && fabs(ex) > tiny) || (cy <= 0 && fabs(ey) > tiny))
        return 0.0;
    double s = 0.0;
    if (cx > 0)
        s += (ex / cx) * (ex / cx);
    if (cy > 0)
        s += (ey / cy) * (ey / cy);
    return s > 0 ? 1.0 / sqrt(s) : AB_PI;
}

/* The cone for a direction with coordinates (ca, xs, yu) on (axis, side,
 * up), any positive multiple of a unit direction: true when it lies inside;
 * else false with *out = the unit direction the swing pulled back radially
 * (a shut side: onto the open line) sends the axis to. (ex0, ey0) is the
 * tilt direction to keep when the direction points straight back. */
static bool cone_limit(const ab_limit_frame *f, double ca, double xs, double yu, double ex0,
                       double ey0, ab_v3 *out)
{
    /* (xs, yu) = |a| sin(phi) (ex, ey), ca = |a| cos(phi), with (ex, ey) the
     * swing's tilt direction */
    int quad = (yu < 0) * 2 + (xs < 0);
    double sp2 = xs * xs + yu * yu;
    /* inside the quadrant's smaller half-angle: inside, whatever e is */
    if (ca >= 0 && ca * ca >= f->cos_quad[quad] * fabs(f->cos_quad[quad]) * (ca * ca + sp2))
        return true;
    double sp = sqrt(sp2), ex, ey;
    if (sp > 1e-15 * fabs(ca) && sp > 0) {
        ex = xs / sp;
        ey = yu / sp;
    } else if (ca >= 0) {
        return true; /* on the axis */
    } else {
        ex = ex0; /* straight back */
        ey = ey0;
    }
    double reach = cone_reach(f, ex, ey), px, py;
    double cx = ex >= 0 ? f->cone[AB_CONE_SIDE] : f->cone[AB_CONE_OTHER];
    double cy = ey >= 0 ? f->cone[AB_CONE_UP] : f->cone[AB_CONE_DOWN];
    if (cx > 0 && cy > 0) {
        /* phi > reach <=> cos(phi) < cos(reach), both in [0, pi]: no atan2 */
        double cr = cos(reach), sr = sin(reach);
        if (!(ca < cr * sqrt(ca * ca + sp2)))
            return true;
        *out = ab_v3_add(ab_v3_scale(f->axis, cr),
                         ab_v3_add(ab_v3_scale(f->side, sr * ex), ab_v3_scale(f->up, sr * ey)));
        return false;
    }
    /* A shut side: the nearest allowed tilt lies on the open line. */
    double phi = atan2(sp, ca);
    if (!(phi > reach))
        return true;
    px = cx > 0 ? clampd(phi * ex, -cx, cx) : 0.0;
    py = cy > 0 ? clampd(phi * ey, -cy, cy) : 0.0;
    double np = sqrt(px * px + py * py);
    if (!(np > 0)) {
        *out = f->axis;
        return false;
    }
    double c = cos(np), sn = sin(np) / np;
    *out = ab_v3_add(ab_v3_scale(f->axis, c),
                     ab_v3_add(ab_v3_scale(f->side, sn * px), ab_v3_scale(f->up, sn * py)));
    return false;
}

/* The minimal rotation taking unit `axis` to unit b; a half turn about
 * axis x e (e square to axis) when b points straight back. */
static ab_quat swing_to(ab_v3 axis, ab_v3 b, ab_v3 e)
{
    ab_v3 x = ab_v3_cross(axis, b);
    double w = 1.0 + ab_v3_dot(axis, b);
    if (!(w > 1e-12)) {
        x = ab_v3_norm_or(ab_v3_cross(axis, e), ab_v3_any_perp(axis));
        return (ab_quat){x.x, x.y, x.z, 0.0};
    }
    return ab_quat_norm((ab_quat){x.x, x.y, x.z, w});
}

/* The end of a ball clamp: D with its swing pulled into the cone (the
 * axis's direction ca, xs, yu and the tilt's unit direction ex0, ey0, as
 * cone_limit takes them) and its twist put at range end `side` (0: kept).
 * s and t are D's swing and twist when known, else NULL. */
static ab_quat ball_limited(const ab_limit_frame *f, ab_quat d, const double dir[5], int side,
                            const ab_quat *s_known, const ab_quat *t_known)
{
    ab_v3 nb;
    bool cone_in = cone_limit(f, dir[0], dir[1], dir[2], dir[3], dir[4], &nb);
    if (cone_in && !side)
        return d;
    ab_quat s, t;
    if (s_known) {
        s = *s_known;
        t = *t_known;
    } else {
        ab_quat_swing_twist(d, f->axis, &s, &t);
    }
    if (side)
        t = end_rotation(f, side);
    if (!cone_in) {
        ab_v3 e = ab_v3_add(ab_v3_scale(f->side, dir[3]), ab_v3_scale(f->up, dir[4]));
        s = swing_to(f->axis, nb, e);
    }
    return ab_quat_norm(ab_quat_mul(s, t));
}

static ab_quat clamp_ball(const ab_limit_frame *f, ab_quat d)
{
    /* twist T = (p axis, w) / |.| with w >= 0 (the identity when D turns
     * the axis by pi), tested without normalising */
    double p = d.x * f->axis.x + d.y * f->axis.y + d.z * f->axis.z, w = d.w;
    if (w < 0)
        p = -p, w = -w;
    if (p * p + w * w < 1e-24)
        p = 0.0, w = 1.0;
    int side = f->twist ? range_side(f, (ab_quat){f->axis.x * p, f->axis.y * p, f->axis.z * p, w})
                        : 0;
    /* the swing moves the axis where D does: the cone in direction space */
    ab_v3 a = ab_quat_rotate(d, f->axis);
    double ca = ab_v3_dot(a, f->axis), xs = ab_v3_dot(a, f->side), yu = ab_v3_dot(a, f->up);
    double ex0 = 0.0, ey0 = 1.0;
    ab_quat s, t;
    bool split = false;
    double sp2 = xs * xs + yu * yu;
    if (ca < 0 && sp2 <= 1e-12 * ca * ca) {
        /* (nearly) straight back, where (xs, yu) is mostly rounding: the
         * swing's own axis gives the tilt direction */
        ab_quat_swing_twist(d, f->axis, &s, &t);
        split = true;
        double phi, ex, ey;
        if (swing_tilt(f, s, &phi, &ex, &ey) && ex * ex + ey * ey > 1e-24) {
            double k = sqrt(sp2 / (ex * ex + ey * ey));
            ex0 = ex, ey0 = ey, xs = ex * k, yu = ey * k;
        }
    }
    return ball_limited(f, d, (double[5]){ca, xs, yu, ex0, ey0}, side, split ? &s : NULL,
                        split ? &t : NULL);
}

bool ab_limit_cone_dir_slow(const ab_limit_frame *f, ab_v3 a, ab_v3 *out)
{
    return cone_limit(f, ab_v3_dot(a, f->axis), ab_v3_dot(a, f->side), ab_v3_dot(a, f->up), 0.0,
                      1.0, out);
}

static ab_quat clamp_hinge(const ab_limit_frame *f, ab_quat d)
{
    /* The hinge angle that brings the bone nearest to where D sends it;
     * with no bone to aim, D's twist about the axis. */
    ab_quat q;
    if (ab_limit_hinge_aim(f, ab_quat_rotate(d, f->bone), false, &q))
        return q;
    ab_quat s;
    ab_quat_swing_twist(d, f->axis, &s, &q);
    if (q.w < 0)
        q = quat_neg(q);
    /* the whole angle's (cos, sin) from the half angle's, for the one range
     * test every hinge path takes */
    double p = q.x * f->axis.x + q.y * f->axis.y + q.z * f->axis.z;
    int side = ab_limit_hinge_side(f, q.w * q.w - p * p, 2.0 * p * q.w);
    return side ? (side < 0 ? f->qmin : f->qmax) : q;
}

ab_quat ab_limit_clamp(const ab_limit_frame *f, ab_quat d)
{
    switch (f->type) {
    case AB_LIMIT_BALL:
        return clamp_ball(f, d);
    case AB_LIMIT_HINGE:
        return clamp_hinge(f, d);
    default:
        return d;
    }
}

/* ---------------------------------------------------- clamping a motion */

/* The angle of unit q's twist about unit `axis`, in [-pi, pi]: 0 when q
 * turns the axis by a half turn, where ab_quat_swing_twist takes the
 * identity. */
static double twist_angle(ab_v3 axis, ab_quat q)
{
    double p = q.x * axis.x + q.y * axis.y + q.z * axis.z, w = q.w;
    if (w < 0)
        p = -p, w = -w;
    if (p * p + w * w < 1e-24)
        return 0.0;
    return 2.0 * atan2(p, w);
}

/* For an angle `to` outside [lo, hi]: the end by which a turn from `from`
 * (inside) to `to`, the shorter way round, leaves the range: -1 (lo) or +1
 * (hi). From outside the range too, the nearer end. */
static int exit_side(double from, double to, double lo, double hi)
{
    double lifted = from + remainder(to - from, 2.0 * AB_PI);
    if (from >= lo && from <= hi && (lifted > hi || lifted < lo))
        return lifted > hi ? 1 : -1;
    return wrap_dist(to, lo) <= wrap_dist(to, hi) ? -1 : 1;
}

/* The hinge angle of unit q: the one that best aims the bone where q sends
 * it, or, with no bone to aim, q's twist about the axis (clamp_hinge's
 * choice). */
static double hinge_angle(const ab_limit_frame *f, ab_quat q)
{
    double c, s;
    if (f->aims && ab_limit_hinge_cs(f, ab_quat_rotate(q, f->bone), &c, &s))
        return atan2(s, c);
    return twist_angle(f->axis, q);
}

static ab_quat clamp_hinge_from(const ab_limit_frame *f, ab_quat d, ab_quat prev)
{
    double a = hinge_angle(f, d);
    double c = cos(a), s = sin(a);
    if (ab_limit_hinge_side(f, c, s) == 0)
        return ab_limit_hinge_rot(f, c, s, 1.0, false);
    return exit_side(hinge_angle(f, prev), a, f->tw_min, f->tw_max) < 0 ? f->qmin : f->qmax;
}

static ab_quat clamp_ball_from(const ab_limit_frame *f, ab_quat d, ab_quat prev)
{
    /* the twist: kept within range, else the end by which turning from
     * prev's twist leaves the range */
    double tw = twist_angle(f->axis, d);
    int side = 0;
    if (f->twist && !(tw >= f->tw_min && tw <= f->tw_max))
        side = exit_side(twist_angle(f->axis, prev), tw, f->tw_min, f->tw_max);
    /* the swing, pulled back radially as clamp_ball pulls it */
    ab_v3 a = ab_quat_rotate(d, f->axis);
    double ca = ab_v3_dot(a, f->axis), xs = ab_v3_dot(a, f->side), yu = ab_v3_dot(a, f->up);
    double ex0 = 0.0, ey0 = 1.0, sp2 = xs * xs + yu * yu;
    ab_quat s, t;
    ab_quat_swing_twist(d, f->axis, &s, &t);
    if (ca < 0 && sp2 <= 1e-12 * ca * ca) {
        /* (nearly) straight back, where every tilt direction is as near:
         * the one prev tilts the axis in, else the swing's own */
        ab_v3 b = ab_quat_rotate(prev, f->axis);
        double ex = ab_v3_dot(b, f->side), ey = ab_v3_dot(b, f->up), phi;
        if (!(ex * ex + ey * ey > 1e-24) &&
            !(swing_tilt(f, s, &phi, &ex, &ey) && ex * ex + ey * ey > 1e-24))
            ex = 0.0, ey = 1.0;
        double el = sqrt(ex * ex + ey * ey);
        ex0 = ex / el, ey0 = ey / el;
        xs = ex0 * sqrt(sp2), yu = ey0 * sqrt(sp2);
    }
    return ball_limited(f, d, (double[5]){ca, xs, yu, ex0, ey0}, side, &s, &t);
}

ab_quat ab_limit_clamp_from(const ab_limit_frame *f, ab_quat d, ab_quat prev)
{
    switch (f->type) {
    case AB_LIMIT_BALL:
        return clamp_ball_from(f, d, prev);
    case AB_LIMIT_HINGE:
        return clamp_hinge_from(f, d, prev);
    default:
        return d;
    }
}

double ab_limit_excess(const ab_limit_frame *f, ab_quat d)
{
    ab_quat s, t;
    double ex = 0.0;
    if (f->type == AB_LIMIT_BALL) {
        ab_quat_swing_twist(d, f->axis, &s, &t);
        double phi, tx, ty;
        if (swing_tilt(f, s, &phi, &tx, &ty)) {
            double over = phi - cone_reach(f, tx, ty);
            if (over > ex)
                ex = over;
        }
        if (f->twist) {
            double a = 2.0 * atan2(ab_v3_dot((ab_v3){t.x, t.y, t.z}, f->axis), t.w);
            double over = range_dist(a, f->tw_min, f->tw_max);
            if (over > ex)
                ex = over;
        }
    } else if (f->type == AB_LIMIT_HINGE) {
        ab_quat_swing_twist(d, f->axis, &s, &t);
        double off = ab_quat_angle(s);
        double a = 2.0 * atan2(ab_v3_dot((ab_v3){t.x, t.y, t.z}, f->axis), t.w);
        double over = range_dist(a, f->tw_min, f->tw_max);
        ex = off > over ? off : over;
    }
    return ex;
}

int ab_limits_from_channels(const ab_skel *s, ab_joint_limit *lim, const unsigned char *turned,
                            const char *path, ab_err *err)
{
    static const char axis_name[3] = {'X', 'Y', 'Z'};
    int count = 0;
    for (int j = 0; j < s->count; j++) {
        const ab_joint *jt = &s->joints[j];
        if (jt->end_site)
            continue;
        int nrot = 0, first = -1;
        for (int c = 0; c < jt->nchan; c++) {
            if (jt->chan[c] >= AB_CH_XROT) {
                if (first < 0)
                    first = jt->chan[c] - AB_CH_XROT;
                nrot++;
            }
        }
        if (nrot >= 3)
            continue;
        ab_joint_limit l = {0};
        l.type = AB_LIMIT_HINGE;
        l.axis = ab_v3_make(first == 0 || first < 0, first == 1, first == 2);
        l.min = nrot ? -AB_PI : 0.0;
        l.max = nrot ? AB_PI : 0.0;
        ab_joint_limit *old = &lim[j];
        bool kept = false;
        if (old->type == AB_LIMIT_HINGE && nrot > 0) {
            ab_v3 a = old->axis;
            double al = ab_v3_len(a);
            kept = al > 0 && ab_v3_len(ab_v3_cross(a, l.axis)) <= 1e-9 * al;
        }
        /* nothing to say of a joint no IK turns, nor of one that keeps its limit */
        bool speak = (!turned || turned[j]) && !kept && nrot > 0;
        if (speak && old->type != AB_LIMIT_NONE)
            ab_warn(err, path, 0, 0,
                    "joint %s has %d rotation channel%s: IK turns it about %c only, not as its "
                    "limit says",
                    jt->name, nrot, nrot == 1 ? "" : "s", axis_name[first]);
        else if (speak && nrot == 2)
            ab_warn(err, path, 0, 0,
                    "joint %s has 2 rotation channels: IK turns it about %c (its first) only",
                    jt->name, axis_name[first]);
        if (!kept)
            *old = l;
        count++;
    }
    return count;
}

/* An angle a within `margin` of an end of [lo, hi], turned the fraction k
 * of the way to the range's middle; false when it is not that near. */
static bool ease_angle(double *a, double lo, double hi, double margin, double k)
{
    if (!(fabs(*a - lo) <= margin || fabs(*a - hi) <= margin))
        return false;
    *a += k * (0.5 * (lo + hi) - *a);
    return true;
}

bool ab_limit_ease(const ab_limit_frame *f, ab_quat d, double margin, double k, ab_quat *out)
{
    if (f->type == AB_LIMIT_NONE)
        return false;
    ab_quat s, t;
    ab_quat_swing_twist(d, f->axis, &s, &t);
    double a = 2.0 * atan2(ab_v3_dot((ab_v3){t.x, t.y, t.z}, f->axis), t.w);
    bool eased = false;
    if (f->type == AB_LIMIT_HINGE || f->twist)
        eased = ease_angle(&a, f->tw_min, f->tw_max, margin, k);
    if (f->type == AB_LIMIT_BALL) {
        double phi, ex, ey;
        if (swing_tilt(f, s, &phi, &ex, &ey) && phi >= cone_reach(f, ex, ey) - margin) {
            /* the swing's own angle shortened: its tilt direction kept */
            ab_v3 v = {s.x, s.y, s.z};
            double h = 0.5 * (1.0 - k) * phi, sl = ab_v3_len(v);
            v = ab_v3_scale(v, sin(h) / sl);
            s = (ab_quat){v.x, v.y, v.z, cos(h)};
            eased = true;
        }
    } else {
        s = ab_quat_identity(); /* a hinge turns about its axis alone */
    }
    if (!eased)
        return false;
    ab_quat tw = ab_quat_axis_angle(f->axis, a);
    *out = ab_quat_mul(s, tw);
    return true;
}
