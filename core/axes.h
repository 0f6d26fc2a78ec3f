/* Up-axis conversion of whole motions.
 *
 * Z-up to Y-up (and back) as a rigid rotation A of the world: world
 * positions p become A p. Applied to a local pose, every translation
 * (OFFSETs, position channels, the root translation) becomes A t and every
 * rotation R becomes A R A^-1, which rotates each joint's frame with the
 * world, so forward kinematics gives A p for every joint. Nothing is
 * relabelled: channel names and orders stay, their values change. */
#ifndef AB_AXES_H
#define AB_AXES_H

#include <stdbool.h>

#include "core/vecmath.h"

typedef enum {
    AB_AXES_KEEP, /* no change (default) */
    AB_AXES_Z2Y,  /* -90 degrees about X: +Z becomes +Y, +Y becomes -Z */
    AB_AXES_Y2Z,  /* +90 degrees about X: the inverse of Z2Y */
} ab_axes;

/* "keep", "z2y", "y2z" (case-sensitive). */
bool ab_axes_parse(const char *s, ab_axes *out);
/* The world rotation A. */
ab_quat ab_axes_quat(ab_axes a);
/* A v. Quarter turns permute and negate components, so this is exact:
 * z2y maps (x, y, z) to (x, z, -y), y2z maps it to (x, -z, y). */
ab_v3 ab_axes_vec(ab_axes a, ab_v3 v);
/* A R A^-1 for a unit quaternion: the vector part turns by A (exact). */
ab_quat ab_axes_rot(ab_axes a, ab_quat r);
/* Rotates n local transforms by A as described above. */
void ab_axes_apply(ab_axes a, ab_xform *local, int n);

#endif
