#include "core/axes.h"

#include <string.h>

bool ab_axes_parse(const char *s, ab_axes *out)
{
    if (strcmp(s, "keep") == 0)
        *out = AB_AXES_KEEP;
    else if (strcmp(s, "z2y") == 0)
        *out = AB_AXES_Z2Y;
    else if (strcmp(s, "y2z") == 0)
        *out = AB_AXES_Y2Z;
    else
        return false;
    return true;
}

ab_quat ab_axes_quat(ab_axes a)
{
    /* Exact halves of a quarter turn: sqrt(1/2) in both parts. */
    const double h = 0.70710678118654752440;
    switch (a) {
    case AB_AXES_Z2Y:
        return (ab_quat){-h, 0, 0, h};
    case AB_AXES_Y2Z:
        return (ab_quat){h, 0, 0, h};
    default:
        return ab_quat_identity();
    }
}

ab_v3 ab_axes_vec(ab_axes a, ab_v3 v)
{
    switch (a) {
    case AB_AXES_Z2Y:
        return ab_v3_make(v.x, v.z, -v.y);
    case AB_AXES_Y2Z:
        return ab_v3_make(v.x, -v.z, v.y);
    default:
        return v;
    }
}

ab_quat ab_axes_rot(ab_axes a, ab_quat r)
{
    ab_v3 v = ab_axes_vec(a, ab_v3_make(r.x, r.y, r.z));
    return (ab_quat){v.x, v.y, v.z, r.w};
}

void ab_axes_apply(ab_axes a, ab_xform *local, int n)
{
    if (a == AB_AXES_KEEP)
        return;
    for (int i = 0; i < n; i++) {
        local[i].t = ab_axes_vec(a, local[i].t);
        local[i].r = ab_axes_rot(a, local[i].r);
    }
}
