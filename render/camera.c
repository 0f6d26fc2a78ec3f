#include "render/camera.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

void ab_m4_identity(double m[16])
{
    memset(m, 0, 16 * sizeof m[0]);
    m[0] = m[5] = m[10] = m[15] = 1.0;
}

void ab_m4_mul(const double a[16], const double b[16], double out[16])
{
    double r[16];
    for (int c = 0; c < 4; c++)
        for (int row = 0; row < 4; row++) {
            double s = 0;
            for (int k = 0; k < 4; k++)
                s += a[k * 4 + row] * b[c * 4 + k];
            r[c * 4 + row] = s;
        }
    memcpy(out, r, sizeof r);
}

bool ab_m4_inverse(const double m[16], double out[16])
{
    /* Gauss-Jordan with partial pivoting on [m | I]. */
    double a[4][8];
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) {
            a[r][c] = m[c * 4 + r];
            a[r][c + 4] = r == c ? 1.0 : 0.0;
        }
    for (int c = 0; c < 4; c++) {
        int p = c;
        for (int r = c + 1; r < 4; r++)
            if (fabs(a[r][c]) > fabs(a[p][c]))
                p = r;
        if (!(fabs(a[p][c]) > 1e-300)) {
            ab_m4_identity(out);
            return false;
        }
        if (p != c)
            for (int k = 0; k < 8; k++) {
                double t = a[c][k];
                a[c][k] = a[p][k];
                a[p][k] = t;
            }
        double inv = 1.0 / a[c][c];
        for (int k = 0; k < 8; k++)
            a[c][k] *= inv;
        for (int r = 0; r < 4; r++) {
            if (r == c || a[r][c] == 0.0)
                continue;
            double f = a[r][c];
            for (int k = 0; k < 8; k++)
                a[r][k] -= f * a[c][k];
        }
    }
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++)
            out[c * 4 + r] = a[r][c + 4];
    return true;
}

void ab_m4_to_float(const double m[16], float out[16])
{
    for (int i = 0; i < 16; i++)
        out[i] = (float)m[i];
}

static bool parse_v3(const char *s, size_t len, ab_v3 *out)
{
    char buf[256];
    if (len == 0 || len >= sizeof buf)
        return false;
    memcpy(buf, s, len);
    buf[len] = '\0';
    double v[3];
    char *p = buf;
    for (int i = 0; i < 3; i++) {
        char *end;
        errno = 0;
        v[i] = strtod(p, &end);
        if (end == p || errno == ERANGE || !isfinite(v[i]))
            return false;
        p = end;
        if (i < 2) {
            if (*p != ',')
                return false;
            p++;
        }
    }
    if (*p)
        return false;
    *out = ab_v3_make(v[0], v[1], v[2]);
    return true;
}

bool ab_camera_parse(const char *s, ab_camera_spec *out)
{
    memset(out, 0, sizeof *out);
    out->fov_deg = AB_CAMERA_FOV_DEFAULT;
    if (strcmp(s, "follow") == 0) {
        out->mode = AB_CAM_FOLLOW;
        return true;
    }
    if (strcmp(s, "orbit") == 0) {
        out->mode = AB_CAM_ORBIT;
        return true;
    }
    if (strncmp(s, "fixed:", 6) != 0)
        return false;
    const char *a = s + 6;
    const char *colon = strchr(a, ':');
    if (!colon)
        return false;
    if (!parse_v3(a, (size_t)(colon - a), &out->eye) ||
        !parse_v3(colon + 1, strlen(colon + 1), &out->target))
        return false;
    if (!(ab_v3_dist(out->eye, out->target) > 1e-9))
        return false;
    out->mode = AB_CAM_FIXED;
    return true;
}

void ab_view_basis(ab_v3 forward, ab_v3 *right, ab_v3 *up)
{
    ab_v3 f = forward;
    ab_v3 world_up = fabs(f.y) > 0.999 ? ab_v3_make(0, 0, f.y > 0 ? 1 : -1) : ab_v3_make(0, 1, 0);
    *right = ab_v3_norm_or(ab_v3_cross(f, world_up), ab_v3_make(1, 0, 0));
    *up = ab_v3_cross(*right, f);
}

static void look_at(ab_v3 eye, ab_v3 target, double m[16], ab_v3 *fwd)
{
    ab_v3 f = ab_v3_norm_or(ab_v3_sub(target, eye), ab_v3_make(0, 0, -1));
    ab_v3 r, u;
    ab_view_basis(f, &r, &u);
    ab_m4_identity(m);
    m[0] = r.x, m[4] = r.y, m[8] = r.z;
    m[1] = u.x, m[5] = u.y, m[9] = u.z;
    m[2] = -f.x, m[6] = -f.y, m[10] = -f.z;
    m[12] = -ab_v3_dot(r, eye);
    m[13] = -ab_v3_dot(u, eye);
    m[14] = ab_v3_dot(f, eye);
    *fwd = f;
}

static void finish(ab_view *v)
{
    ab_m4_mul(v->proj, v->view, v->viewproj);
    ab_m4_inverse(v->viewproj, v->inv_viewproj);
    ab_m4_inverse(v->proj, v->inv_proj);
}

void ab_view_look(ab_v3 eye, ab_v3 target, double fov_deg, int width, int height, double znear,
                  double zfar, ab_view *out)
{
    memset(out, 0, sizeof *out);
    out->eye = eye;
    out->width = width;
    out->height = height;
    out->fov_deg = fov_deg;
    if (!(znear > 0))
        znear = 1e-3;
    if (!(zfar > znear * 1.001))
        zfar = znear * 1000;
    out->znear = znear;
    out->zfar = zfar;
    look_at(eye, target, out->view, &out->forward);
    double aspect = height > 0 ? (double)width / height : 1.0;
    double f = 1.0 / tan(fov_deg * AB_DEG2RAD * 0.5);
    double *p = out->proj;
    memset(p, 0, 16 * sizeof p[0]);
    p[0] = f / aspect;
    p[5] = f;
    p[10] = (zfar + znear) / (znear - zfar);
    p[11] = -1.0;
    p[14] = 2.0 * zfar * znear / (znear - zfar);
    finish(out);
}

/* Where follow looks from and where orbit starts: the figure's front, 30
 * degrees toward its right hand, 12 degrees up. */
static void follow_angles(ab_v3 facing, double *az, double *el)
{
    double face = 0.0;
    if (fabs(facing.x) + fabs(facing.z) > 1e-9)
        face = atan2(facing.x, facing.z);
    *az = face - 30.0 * AB_DEG2RAD;
    *el = 12.0 * AB_DEG2RAD;
}

static ab_v3 dir_of(double az, double el)
{
    return ab_v3_make(sin(az) * cos(el), sin(el), cos(az) * cos(el));
}

ab_v3 ab_camera_follow_dir(ab_v3 facing)
{
    double az, el;
    follow_angles(facing, &az, &el);
    return dir_of(az, el);
}

double ab_camera_fit_distance(const ab_box *box, ab_v3 target, ab_v3 dir, double fov_deg, int width,
                              int height, double fill, double least)
{
    double aspect = height > 0 ? (double)width / height : 1.0;
    double ky = tan(fov_deg * AB_DEG2RAD * 0.5) * fill, kx = ky * aspect;
    ab_v3 f = ab_v3_scale(dir, -1.0), r, u;
    ab_view_basis(f, &r, &u);
    /* A corner at (x, y) across the view and z beyond the target is inside
     * when |x| <= kx (d + z) and |y| <= ky (d + z). */
    double d = least;
    for (int c = 0; c < 8; c++) {
        ab_v3 p = ab_v3_make((c & 1) ? box->max.x : box->min.x, (c & 2) ? box->max.y : box->min.y,
                             (c & 4) ? box->max.z : box->min.z);
        ab_v3 q = ab_v3_sub(p, target);
        double need =
            fmax(fabs(ab_v3_dot(q, r)) / kx, fabs(ab_v3_dot(q, u)) / ky) - ab_v3_dot(q, f);
        if (isfinite(need))
            d = fmax(d, need);
    }
    return d;
}

/* Half the diagonal of the clip's bounds across the ground. */
static double clip_radius(const ab_camera_subject *s)
{
    double rx = 0.5 * (s->clip_max.x - s->clip_min.x), rz = 0.5 * (s->clip_max.z - s->clip_min.z);
    return sqrt(rx * rx + rz * rz);
}

/* Half-angle tangent of the narrower field of view. */
static double narrow_tan(double fov_deg, int width, int height)
{
    double aspect = height > 0 ? (double)width / height : 1.0;
    double tv = tan(fov_deg * AB_DEG2RAD * 0.5);
    return aspect < 1.0 ? tv * aspect : tv;
}

void ab_camera_orbit(const ab_camera_subject *s, double fov_deg, int width, int height, ab_v3 *eye,
                     ab_v3 *target)
{
    double H = s->height > 0 ? s->height : 1.0;
    double fov = fov_deg > 0 ? fov_deg : AB_CAMERA_FOV_DEFAULT;
    double az, el;
    follow_angles(s->facing, &az, &el);
    ab_v3 c = ab_v3_scale(ab_v3_add(s->clip_min, s->clip_max), 0.5);
    *target = ab_v3_make(c.x, s->ground + 0.5 * H, c.z);
    double d = (0.7 * H + clip_radius(s)) / narrow_tan(fov, width, height);
    double a = az + (s->frames > 0 ? 2.0 * AB_PI * (double)s->frame / (double)s->frames : 0.0);
    *eye = ab_v3_add(*target, ab_v3_scale(dir_of(a, el), d));
}

void ab_camera_view(const ab_camera_spec *spec, const ab_camera_subject *s, int width, int height,
                    ab_view *out)
{
    double H = s->height > 0 ? s->height : 1.0;
    double fov = spec->fov_deg > 0 ? spec->fov_deg : AB_CAMERA_FOV_DEFAULT;
    ab_v3 eye, target;
    double reach; /* how far the scene extends around the target */
    double znear = 0;
    if (spec->mode == AB_CAM_FIXED) {
        eye = spec->eye;
        target = spec->target;
        reach = ab_v3_dist(s->clip_min, s->clip_max) + H;
    } else {
        if (s->shot) {
            eye = s->shot->eye;
            target = s->shot->target;
            znear = s->shot->znear;
        } else if (spec->mode == AB_CAM_ORBIT) {
            ab_camera_orbit(s, fov, width, height, &eye, &target);
        } else {
            ab_box clip = {s->clip_min, s->clip_max};
            target = ab_v3_scale(ab_v3_add(s->clip_min, s->clip_max), 0.5);
            ab_v3 dir = ab_camera_follow_dir(s->facing);
            double d = ab_camera_fit_distance(&clip, target, dir, fov, width, height,
                                              AB_CAMERA_FOLLOW_FILL, 0.1 * H);
            eye = ab_v3_add(target, ab_v3_scale(dir, d));
        }
        reach = spec->mode == AB_CAM_ORBIT ? 2.0 * (clip_radius(s) + H) : 2.0 * H;
    }
    double dist = ab_v3_dist(eye, target);
    /* Near plane well in front of the subject (unless the shot says how
     * near it must be); far beyond the ground's end (the ground reaches 30
     * heights plus the clip around the subject). */
    if (!(znear > 0))
        znear = fmax(1e-4 * H, fmin(0.05 * H, 0.5 * fmax(dist - reach, 0.02 * H)));
    double zfar = dist + reach + 2.0 * (30.0 * H + ab_v3_dist(s->clip_min, s->clip_max));
    ab_view_look(eye, target, fov, width, height, znear, zfar, out);
}

void ab_view_sun(ab_v3 sun_dir, ab_v3 center, double radius, ab_view *out)
{
    memset(out, 0, sizeof *out);
    if (!(radius > 0))
        radius = 1.0;
    ab_v3 d = ab_v3_norm_or(sun_dir, ab_v3_make(0, 1, 0));
    ab_v3 eye = ab_v3_add(center, ab_v3_scale(d, 4.0 * radius));
    look_at(eye, center, out->view, &out->forward);
    out->eye = eye;
    out->znear = 0.0;
    out->zfar = 8.0 * radius;
    double *p = out->proj;
    memset(p, 0, 16 * sizeof p[0]);
    p[0] = 1.0 / radius;
    p[5] = 1.0 / radius;
    p[10] = -2.0 / (out->zfar - out->znear);
    p[14] = -(out->zfar + out->znear) / (out->zfar - out->znear);
    p[15] = 1.0;
    finish(out);
}

bool ab_view_project_dir(const ab_view *v, ab_v3 dir, double *x, double *y)
{
    const double *m = v->viewproj;
    double cx = m[0] * dir.x + m[4] * dir.y + m[8] * dir.z;
    double cy = m[1] * dir.x + m[5] * dir.y + m[9] * dir.z;
    double cw = m[3] * dir.x + m[7] * dir.y + m[11] * dir.z;
    if (!(cw > 1e-9)) {
        *x = *y = 0;
        return false;
    }
    *x = (cx / cw * 0.5 + 0.5) * v->width;
    *y = (0.5 - cy / cw * 0.5) * v->height;
    return true;
}
