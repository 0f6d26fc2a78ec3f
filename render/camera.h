/* Cameras: how `--camera follow|orbit|fixed:x,y,z:tx,ty,tz` and `--fov`
 * turn into view and projection matrices, and the sun's shadow camera.
 *
 * The render world is Y-up, in the figure's units, relative to the
 * figure's local origin (render/figure.h); cmd/ converts fixed
 * camera coordinates from the motion's axes (--up z) before they get here.
 * Matrices are 4x4, column-major (as GL takes them), computed in double
 * and handed to GL as float. Projection: OpenGL clip space (z in -1..1).
 *
 *   follow  the frame's shot (target, eye, near plane), which
 *           render/follow.h plans over the whole clip: it looks at the
 *           middle of the character's bounds, from where they fit the view,
 *           from in front of the figure (its facing at the clip's first
 *           frame), 30 degrees toward its right hand and 12 degrees up
 *           (ab_camera_follow_dir), unless the scene's geometry is in the
 *           way, which the eye stays out of.
 *   orbit   circles the centre of the whole clip's bounding box once over
 *           the clip (angle 2 pi frame / frames, starting where follow
 *           looks from), far enough to keep the whole motion in view
 *           (ab_camera_orbit); with a shot (render/follow.h keeps the
 *           orbit's path out of the scene's geometry, coming in toward
 *           the character where it is in the way), the frame's shot.
 *   fixed   the given eye and target.
 * The up direction is +Y (+Z when looking straight up or down). */
#ifndef AB_RENDER_CAMERA_H
#define AB_RENDER_CAMERA_H

#include <stdbool.h>

#include "core/vecmath.h"
#include "render/mesh.h"

/* --fov range in degrees (vertical field of view). Default: 50 */
#define AB_CAMERA_FOV_DEFAULT 50.0
#define AB_CAMERA_FOV_MIN 1.0
#define AB_CAMERA_FOV_MAX 170.0

/* The part of the view's half-width and half-height that the follow camera
 * lets the character's bounds fill (the rest is margin). */
#define AB_CAMERA_FOLLOW_FILL 0.9

typedef enum { AB_CAM_FOLLOW, AB_CAM_ORBIT, AB_CAM_FIXED } ab_cam_mode;

typedef struct ab_camera_spec {
    ab_cam_mode mode;
    ab_v3 eye, target; /* fixed only */
    double fov_deg;    /* vertical. Default: 50 */
} ab_camera_spec;

/* Parses "follow", "orbit" or "fixed:x,y,z:tx,ty,tz" (finite numbers, eye
 * and target apart). fov is left at the default. */
bool ab_camera_parse(const char *s, ab_camera_spec *out);

/* Where the follow or orbit camera is at one frame (render/follow.h plans
 * them). */
typedef struct ab_camera_shot {
    ab_v3 eye, target;
    double znear; /* small enough for the near plane to stay clear of walls */
} ab_camera_shot;

/* What the camera looks at, in world space. */
typedef struct ab_camera_subject {
    ab_v3 clip_min, clip_max; /* every joint over the whole clip */
    double height;        /* the figure's standing height, > 0 */
    ab_v3 facing;         /* the figure's front (horizontal unit); 0 = +Z */
    double ground;        /* height of the ground plane */
    long frame, frames;   /* source frame index and clip length */
    /* follow and orbit: this frame's shot. NULL: follow frames the whole
     * clip's bounds (clip_min..clip_max) as one still picture, orbit is
     * where ab_camera_orbit puts it, whatever the scene. */
    const ab_camera_shot *shot;
} ab_camera_subject;

typedef struct ab_view {
    double view[16], proj[16], viewproj[16], inv_viewproj[16], inv_proj[16];
    ab_v3 eye, forward; /* forward: unit view direction */
    double znear, zfar;
    double fov_deg;
    int width, height;
} ab_view;

/* 4x4 helpers (column-major: m[col * 4 + row]). */
void ab_m4_identity(double m[16]);
void ab_m4_mul(const double a[16], const double b[16], double out[16]);
/* General inverse; false (out = identity) when singular. */
bool ab_m4_inverse(const double m[16], double out[16]);
void ab_m4_to_float(const double m[16], float out[16]);

/* The right and up vectors of a camera looking along unit `forward`. */
void ab_view_basis(ab_v3 forward, ab_v3 *right, ab_v3 *up);
/* A perspective view from eye to target. */
void ab_view_look(ab_v3 eye, ab_v3 target, double fov_deg, int width, int height, double znear,
                  double zfar, ab_view *out);
/* The follow camera's direction from its target toward its eye. */
ab_v3 ab_camera_follow_dir(ab_v3 facing);
/* The distance along unit `dir` (target toward eye) at which every corner
 * of `box` lies inside `fill` (0..1] of the view's half-width and
 * half-height, seen from there looking at `target`; at least `least`. */
double ab_camera_fit_distance(const ab_box *box, ab_v3 target, ab_v3 dir, double fov_deg, int width,
                              int height, double fill, double least);
/* The orbit camera at frame s->frame of s->frames, the scene left out:
 * where its eye is and what it looks at. */
void ab_camera_orbit(const ab_camera_subject *s, double fov_deg, int width, int height, ab_v3 *eye,
                     ab_v3 *target);
/* The camera for one frame. */
void ab_camera_view(const ab_camera_spec *spec, const ab_camera_subject *s, int width, int height,
                    ab_view *out);
/* An orthographic sun camera looking along -sun_dir that holds the sphere
 * (center, radius); depth covers 4 radii each way so tall casters fit. */
void ab_view_sun(ab_v3 sun_dir, ab_v3 center, double radius, ab_view *out);
/* Pixel position (x right, y down, in pixels) of a world direction seen
 * from far away (the sun), and whether it lies in front of the camera. */
bool ab_view_project_dir(const ab_view *v, ab_v3 dir, double *x, double *y);

#endif
