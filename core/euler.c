#include "core/euler.h"

#include <ctype.h>

static const int order_axes[AB_ORDER_COUNT][3] = {
    {0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0},
};
static const char *const order_names[AB_ORDER_COUNT] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};

int ab_order_axis(ab_order o, int k) { return order_axes[o][k]; }

int ab_order_from_axes(int a0, int a1, int a2)
{
    for (int o = 0; o < AB_ORDER_COUNT; o++)
        if (order_axes[o][0] == a0 && order_axes[o][1] == a1 && order_axes[o][2] == a2)
            return o;
    return -1;
}

const char *ab_order_name(ab_order o) { return (unsigned)o < AB_ORDER_COUNT ? order_names[o] : "?"; }

bool ab_order_parse(const char *s, ab_order *out)
{
    for (int o = 0; o < AB_ORDER_COUNT; o++) {
        const char *n = order_names[o];
        int i = 0;
        while (n[i] && s[i] && toupper((unsigned char)s[i]) == n[i])
            i++;
        if (!n[i] && !s[i]) {
            *out = (ab_order)o;
            return true;
        }
    }
    return false;
}

static ab_quat axis_quat(int axis, double deg)
{
    double h = deg * AB_DEG2RAD * 0.5;
    double s = sin(h);
    ab_quat q = {0, 0, 0, cos(h)};
    if (axis == 0)
        q.x = s;
    else if (axis == 1)
        q.y = s;
    else
        q.z = s;
    return q;
}

ab_quat ab_euler_to_quat(ab_order o, const double deg[3])
{
    const int *ax = order_axes[o];
    ab_quat q = ab_quat_mul(axis_quat(ax[0], deg[0]), axis_quat(ax[1], deg[1]));
    return ab_quat_mul(q, axis_quat(ax[2], deg[2]));
}

/* The representative of angle a (degrees) nearest to ref: a itself, bit
 * for bit, when it already is. */
static double wrap_near(double a, double ref)
{
    return a - 360.0 * floor((a - ref) / 360.0 + 0.5);
}

void ab_quat_to_euler(ab_order o, ab_quat q, const double *hint, double deg[3])
{
    const int i = order_axes[o][0], j = order_axes[o][1], k = order_axes[o][2];
    /* Cyclic orders (XYZ, YZX, ZXY) have sign +1, the others -1. */
    const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
    double m[3][3];
    ab_quat_to_mat3(ab_quat_norm(q), m);

    double sb = s * m[i][k];
    if (sb > 1.0)
        sb = 1.0;
    if (sb < -1.0)
        sb = -1.0;
    double b = asin(sb);
    double cb = sqrt(m[i][i] * m[i][i] + m[i][j] * m[i][j]);
    double a, c;
    if (cb > 1e-9) {
        a = atan2(-s * m[j][k], m[k][k]);
        c = atan2(-s * m[i][j], m[i][i]);
    } else {
        /* Gimbal lock: only a combination of a and c is determined. Keep c
         * from the hint so a curve through the singularity does not jump,
         * then read a from R * Rk(-c) = Ri(a) Rj(b): it maps axis j to
         * cos(a) e_j + s sin(a) e_k. */
        c = hint ? hint[2] * AB_DEG2RAD : 0.0;
        double r[3][3];
        ab_quat_to_mat3(ab_quat_mul(ab_quat_norm(q), axis_quat(k, -c * AB_RAD2DEG)), r);
        a = atan2(s * r[k][j], r[j][j]);
    }
    double d0 = a * AB_RAD2DEG, d1 = b * AB_RAD2DEG, d2 = c * AB_RAD2DEG;
    if (!hint) {
        deg[0] = d0;
        deg[1] = d1;
        deg[2] = d2;
        return;
    }
    ab_euler_nearest((const double[3]){d0, d1, d2}, hint, deg);
}

void ab_euler_nearest(const double deg[3], const double hint[3], double out[3])
{
    /* Two families of solutions; pick the one nearest to the hint. */
    double c1[3] = {wrap_near(deg[0], hint[0]), wrap_near(deg[1], hint[1]),
                    wrap_near(deg[2], hint[2])};
    double c2[3] = {wrap_near(deg[0] + 180.0, hint[0]), wrap_near(180.0 - deg[1], hint[1]),
                    wrap_near(deg[2] + 180.0, hint[2])};
    double e1 = 0, e2 = 0;
    for (int n = 0; n < 3; n++) {
        e1 += (c1[n] - hint[n]) * (c1[n] - hint[n]);
        e2 += (c2[n] - hint[n]) * (c2[n] - hint[n]);
    }
    const double *best = e2 < e1 ? c2 : c1;
    out[0] = best[0];
    out[1] = best[1];
    out[2] = best[2];
}
