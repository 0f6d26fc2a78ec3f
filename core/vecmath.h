/* Double-precision vectors, quaternions and rigid transforms for the core.
 *
 * The core works in double: BVH files are compared with other readers to
 * 1e-4 over clips tens of units across, and FABRIK keeps bone lengths to
 * 1e-5 relative; float would eat that margin. The renderer converts to the
 * float cglm types at its boundary. Quaternions are (x, y, z, w), unit when
 * they stand for a rotation. Every normalise is guarded: a zero vector gives
 * the documented fallback instead of NaN. */
#ifndef AB_VECMATH_H
#define AB_VECMATH_H

#include <math.h>
#include <stdbool.h>

#define AB_PI 3.14159265358979323846
#define AB_DEG2RAD (AB_PI / 180.0)
#define AB_RAD2DEG (180.0 / AB_PI)
/* Lengths below this are treated as zero when normalising. */
#define AB_EPS_LEN 1e-12

typedef struct ab_v3 {
    double x, y, z;
} ab_v3;

typedef struct ab_quat {
    double x, y, z, w;
} ab_quat;

/* Translation, rotation, per-axis scale; applied scale, then rotate, then
 * translate. */
typedef struct ab_xform {
    ab_v3 t;
    ab_quat r;
    ab_v3 s;
} ab_xform;

static inline ab_v3 ab_v3_make(double x, double y, double z) { return (ab_v3){x, y, z}; }
static inline ab_v3 ab_v3_add(ab_v3 a, ab_v3 b) { return (ab_v3){a.x + b.x, a.y + b.y, a.z + b.z}; }
static inline ab_v3 ab_v3_sub(ab_v3 a, ab_v3 b) { return (ab_v3){a.x - b.x, a.y - b.y, a.z - b.z}; }
static inline ab_v3 ab_v3_scale(ab_v3 a, double s) { return (ab_v3){a.x * s, a.y * s, a.z * s}; }
static inline ab_v3 ab_v3_mul(ab_v3 a, ab_v3 b) { return (ab_v3){a.x * b.x, a.y * b.y, a.z * b.z}; }
static inline double ab_v3_dot(ab_v3 a, ab_v3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline ab_v3 ab_v3_cross(ab_v3 a, ab_v3 b)
{
    return (ab_v3){a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
static inline double ab_v3_len2(ab_v3 a) { return ab_v3_dot(a, a); }
static inline double ab_v3_len(ab_v3 a) { return sqrt(ab_v3_dot(a, a)); }
static inline double ab_v3_dist(ab_v3 a, ab_v3 b) { return ab_v3_len(ab_v3_sub(a, b)); }
static inline ab_v3 ab_v3_lerp(ab_v3 a, ab_v3 b, double t)
{
    return (ab_v3){a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t, a.z + (b.z - a.z) * t};
}
/* Unit vector along a, or `fallback` when a is (nearly) zero. */
static inline ab_v3 ab_v3_norm_or(ab_v3 a, ab_v3 fallback)
{
    double l = ab_v3_len(a);
    return l > AB_EPS_LEN ? ab_v3_scale(a, 1.0 / l) : fallback;
}
static inline bool ab_v3_finite(ab_v3 a) { return isfinite(a.x) && isfinite(a.y) && isfinite(a.z); }
/* Some unit vector perpendicular to unit vector a. */
static inline ab_v3 ab_v3_any_perp(ab_v3 a)
{
    ab_v3 other = fabs(a.x) < 0.9 ? ab_v3_make(1, 0, 0) : ab_v3_make(0, 1, 0);
    return ab_v3_norm_or(ab_v3_cross(a, other), ab_v3_make(0, 0, 1));
}

static inline ab_quat ab_quat_identity(void) { return (ab_quat){0, 0, 0, 1}; }
static inline ab_quat ab_quat_mul(ab_quat a, ab_quat b)
{
    return (ab_quat){a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                     a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
                     a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
                     a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z};
}
static inline ab_quat ab_quat_conj(ab_quat q) { return (ab_quat){-q.x, -q.y, -q.z, q.w}; }
static inline double ab_quat_dot(ab_quat a, ab_quat b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
}
/* Unit quaternion along q; identity when q is (nearly) zero or not finite. */
static inline ab_quat ab_quat_norm(ab_quat q)
{
    double l = sqrt(ab_quat_dot(q, q));
    if (!(l > AB_EPS_LEN) || !isfinite(l))
        return ab_quat_identity();
    double inv = 1.0 / l;
    return (ab_quat){q.x * inv, q.y * inv, q.z * inv, q.w * inv};
}
/* Rotation by `angle` radians about unit `axis`. */
static inline ab_quat ab_quat_axis_angle(ab_v3 axis, double angle)
{
    double s = sin(angle * 0.5);
    return (ab_quat){axis.x * s, axis.y * s, axis.z * s, cos(angle * 0.5)};
}
static inline ab_v3 ab_quat_rotate(ab_quat q, ab_v3 v)
{
    /* v + 2w(u x v) + 2 u x (u x v), with u the vector part */
    ab_v3 u = {q.x, q.y, q.z};
    ab_v3 t = ab_v3_scale(ab_v3_cross(u, v), 2.0);
    return ab_v3_add(ab_v3_add(v, ab_v3_scale(t, q.w)), ab_v3_cross(u, t));
}
/* The minimal rotation taking unit vector a onto unit vector b. Opposite
 * vectors turn by pi about some axis perpendicular to a. */
static inline ab_quat ab_quat_from_to(ab_v3 a, ab_v3 b)
{
    double d = ab_v3_dot(a, b);
    if (d < -1.0 + 1e-12) {
        ab_v3 axis = ab_v3_any_perp(a);
        return (ab_quat){axis.x, axis.y, axis.z, 0.0};
    }
    ab_v3 c = ab_v3_cross(a, b);
    return ab_quat_norm((ab_quat){c.x, c.y, c.z, 1.0 + d});
}
/* Shortest-path spherical interpolation; the result is normalised. */
ab_quat ab_quat_slerp(ab_quat a, ab_quat b, double t);
/* Angle of the rotation in [0, pi]. */
static inline double ab_quat_angle(ab_quat q)
{
    double w = fabs(q.w);
    double v = sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
    return 2.0 * atan2(v, w);
}
/* Row-major 3x3 rotation matrix. */
void ab_quat_to_mat3(ab_quat q, double m[3][3]);
ab_quat ab_quat_from_mat3(const double m[3][3]);

static inline ab_xform ab_xform_identity(void)
{
    return (ab_xform){{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}};
}
/* parent * child: the child's frame expressed in the parent's space. */
static inline ab_xform ab_xform_mul(ab_xform p, ab_xform c)
{
    ab_xform o;
    o.t = ab_v3_add(p.t, ab_quat_rotate(p.r, ab_v3_mul(p.s, c.t)));
    o.r = ab_quat_mul(p.r, c.r);
    o.s = ab_v3_mul(p.s, c.s);
    return o;
}
static inline ab_v3 ab_xform_point(ab_xform x, ab_v3 p)
{
    return ab_v3_add(x.t, ab_quat_rotate(x.r, ab_v3_mul(x.s, p)));
}

#endif
