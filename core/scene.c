#include "core/scene.h"

/* The reference system's values, in its world units, for a character
 * REF_HEIGHT units tall. */
#define REF_HEIGHT 3.3

static void scaled(double *v, double ref, double k)
{
    if (*v == 0)
        *v = ref * k;
}

static void plain(double *v, double ref)
{
    if (*v == 0)
        *v = ref;
}

void ab_scene_defaults(ab_bake_features *f, double height)
{
    double k = height > 0 ? height / REF_HEIGHT : 1.0;
    scaled(&f->walk_speed, 7.5, k);
    scaled(&f->run_speed, 7.5 * 2.75, k);
    plain(&f->step_time, 0.4);
    plain(&f->step_time_run, 0.4 / (1.0 + 0.6 * 1.75));
    scaled(&f->duck_ray, 3.0, k);
    scaled(&f->duck_margin, 0.2, k);
    plain(&f->duck_lookahead, 0.4);
    scaled(&f->touch_radius, 1.75, k);
    scaled(&f->touch_height, 2.0, k);
    plain(&f->touch_side_dot, 0.8);
    plain(&f->touch_blend_time, 0.25);
    scaled(&f->foot_ray_up, 1.5, k);
    scaled(&f->foot_ray_down, 3.0, k);
    scaled(&f->foot_offset, 0.1, k);
    scaled(&f->foot_swing_lift, 0.5, k);
    scaled(&f->skirt_radius, 0.15, k);
    scaled(&f->skirt_half_height, 0.3, k);
    plain(&f->skirt_mass, 1.0);
    plain(&f->skirt_stiffness, 50.0);
    plain(&f->skirt_damping, 5.0);
    plain(&f->skirt_x_min, -0.5);
    plain(&f->skirt_x_max, 0.35);
    plain(&f->skirt_y_min, -0.1);
    plain(&f->skirt_y_max, 0.1);
    /* factor = fall speed / 75 reference units per second */
    if (f->landing_scale == 0)
        f->landing_scale = 1.0 / (75.0 * k);
    plain(&f->landing_min, 0.2);
    plain(&f->smooth_time, 0.12);
}
