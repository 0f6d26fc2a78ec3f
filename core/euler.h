/* Euler angles in the six Tait-Bryan orders, as BVH uses them.
 *
 * An order names the rotation channels as they appear in the file: ZYX means
 * "Zrotation Yrotation Xrotation", the rotation R = Rz(a0) * Ry(a1) * Rx(a2)
 * applied to column vectors (so X is applied first to the point). Angles are
 * in degrees and listed in the order's own sequence (a0 about the first
 * axis). */
#ifndef AB_EULER_H
#define AB_EULER_H

#include "core/vecmath.h"

typedef enum { AB_ORDER_XYZ, AB_ORDER_XZY, AB_ORDER_YXZ, AB_ORDER_YZX, AB_ORDER_ZXY, AB_ORDER_ZYX, AB_ORDER_COUNT } ab_order;

/* Axis index (0 = X, 1 = Y, 2 = Z) of the order's k-th rotation. */
int ab_order_axis(ab_order o, int k);
/* The order whose axes are a0, a1, a2 (a permutation of 0,1,2), or -1. */
int ab_order_from_axes(int a0, int a1, int a2);
/* "XYZ" ... ; and back (case-insensitive, false if unknown). */
const char *ab_order_name(ab_order o);
bool ab_order_parse(const char *s, ab_order *out);

ab_quat ab_euler_to_quat(ab_order o, const double deg[3]);

/* The angles of unit quaternion q in order o. Every rotation has two angle
 * triples (a, b, c) and (a+180, 180-b, c+180), each up to multiples of 360;
 * with hint non-NULL the one nearest to hint is returned (keeps a clip's
 * curves continuous), else the one with the middle angle in [-90, 90] and
 * the others in (-180, 180]. At gimbal lock (middle angle +-90) the last
 * angle takes hint's value (or 0) and the first absorbs the rest. */
void ab_quat_to_euler(ab_order o, ab_quat q, const double *hint, double deg[3]);
/* The triple equivalent to deg (the same rotation in any of the six orders:
 * (a, b, c) or (a+180, 180-b, c+180), each angle up to multiples of 360)
 * that is nearest to hint. An angle that needs no change is returned as it
 * is, so a triple already nearest comes back bit for bit. out may be deg. */
void ab_euler_nearest(const double deg[3], const double hint[3], double out[3]);

#endif
