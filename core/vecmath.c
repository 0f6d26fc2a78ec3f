#include "core/vecmath.h"

#include "core/rsqrt.h"

bool ab_rsqrt_fast_available(void)
{
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    /* the compiler's check reads what its start-up code found once (and
     * asks whether the OS saves AVX-512 state): cheap, and no cache of
     * our own for threads to race on */
    return __builtin_cpu_supports("avx512f") != 0;
#else
    return false;
#endif
}

ab_quat ab_quat_slerp(ab_quat a, ab_quat b, double t)
{
    if (ab_quat_dot(a, b) < 0.0) /* the other hemisphere is the shorter way round */
        b = (ab_quat){-b.x, -b.y, -b.z, -b.w};
    /* The angle between them as 4-vectors, from |a - b| and |a + b|: exact
     * for small angles too, where acos(d) loses half its digits (a lerp
     * there was off by 5e-5 degrees at a 3.5 degree step). */
    ab_quat df = {a.x - b.x, a.y - b.y, a.z - b.z, a.w - b.w};
    ab_quat sm = {a.x + b.x, a.y + b.y, a.z + b.z, a.w + b.w};
    double theta = 2.0 * atan2(sqrt(ab_quat_dot(df, df)), sqrt(ab_quat_dot(sm, sm)));
    double wa, wb;
    if (theta < 1e-9) {
        /* lerp differs from slerp by theta^3 here: nothing */
        wa = 1.0 - t;
        wb = t;
    } else {
        double s = sin(theta);
        wa = sin((1.0 - t) * theta) / s;
        wb = sin(t * theta) / s;
    }
    return ab_quat_norm(
        (ab_quat){wa * a.x + wb * b.x, wa * a.y + wb * b.y, wa * a.z + wb * b.z, wa * a.w + wb * b.w});
}

void ab_quat_to_mat3(ab_quat q, double m[3][3])
{
    double xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
    double xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
    double wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
    m[0][0] = 1 - 2 * (yy + zz);
    m[0][1] = 2 * (xy - wz);
    m[0][2] = 2 * (xz + wy);
    m[1][0] = 2 * (xy + wz);
    m[1][1] = 1 - 2 * (xx + zz);
    m[1][2] = 2 * (yz - wx);
    m[2][0] = 2 * (xz - wy);
    m[2][1] = 2 * (yz + wx);
    m[2][2] = 1 - 2 * (xx + yy);
}

ab_quat ab_quat_from_mat3(const double m[3][3])
{
    /* Shepperd's method: branch on the largest diagonal term for accuracy. */
    double tr = m[0][0] + m[1][1] + m[2][2];
    ab_quat q;
    if (tr > 0) {
        double s = sqrt(tr + 1.0) * 2;
        q = (ab_quat){(m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s,
                      0.25 * s};
    } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
        double s = sqrt(1.0 + m[0][0] - m[1][1] - m[2][2]) * 2;
        q = (ab_quat){0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s,
                      (m[2][1] - m[1][2]) / s};
    } else if (m[1][1] > m[2][2]) {
        double s = sqrt(1.0 + m[1][1] - m[0][0] - m[2][2]) * 2;
        q = (ab_quat){(m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s,
                      (m[0][2] - m[2][0]) / s};
    } else {
        double s = sqrt(1.0 + m[2][2] - m[0][0] - m[1][1]) * 2;
        q = (ab_quat){(m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s,
                      (m[1][0] - m[0][1]) / s};
    }
    return ab_quat_norm(q);
}
