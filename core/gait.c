#include "core/gait.h"

#include <string.h>

#include "core/blend.h"
#include "core/interp.h"

bool ab_gait_init(ab_gait *g, const ab_bake_character *ch, const ab_bake_features *f,
                  double height, ab_arena *a, ab_err *err)
{
    memset(g, 0, sizeof *g);
    g->ch = ch;
    g->f = f;
    g->n = ch->skel->count;
    g->height = height;
    g->crouch_t = -1;
    ab_xform **bufs[] = {&g->key[0], &g->key[1], &g->cycle, &g->crouch_pose, &g->tl_pose};
    for (size_t i = 0; i < sizeof bufs / sizeof bufs[0]; i++) {
        *bufs[i] = ab_arena_array(a, (size_t)g->n, sizeof(ab_xform));
        if (!*bufs[i])
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the gait");
    }
    return ab_timeline_init(&g->tl, g->n, ch->stand, err);
}

void ab_gait_free(ab_gait *g) { ab_timeline_free(&g->tl); }

bool ab_gait_play(ab_gait *g, const ab_action *act, ab_err *err)
{
    return !act || ab_timeline_play(&g->tl, act, err);
}

bool ab_gait_landed(ab_gait *g, double impact_speed, double fall_height, ab_err *err)
{
    double factor = fmin(1.0, impact_speed * g->f->landing_scale);
    g->landing_factor = factor;
    g->fall_height = fall_height;
    if (!g->f->landing || factor < g->f->landing_min || !g->ch->crouch_high || !g->ch->crouch_low)
        return true;
    g->crouch_factor = factor;
    g->crouch_t = 0;
    return ab_gait_play(g, g->ch->land, err);
}

/* The crouch envelope: quick in, hold, eased out; longer for harder falls. */
static double crouch_envelope(double t, double factor)
{
    const double in = 0.12, hold = 0.05;
    double out = 0.25 + 0.35 * factor;
    if (t < 0)
        return 0;
    if (t < in)
        return 0.5 * (1 - cos(AB_PI * t / in));
    if (t < in + hold)
        return 1;
    if (t < in + hold + out)
        return 0.5 * (1 + cos(AB_PI * (t - in - hold) / out));
    return 0;
}

void ab_gait_update(ab_gait *g, double speed, double dt, ab_xform *out)
{
    const ab_bake_features *f = g->f;
    const ab_bake_character *ch = g->ch;
    double tau = f->smooth_time;

    ab_timeline_advance(&g->tl, dt);
    ab_timeline_sample(&g->tl, g->tl_pose);

    bool cycle_ok = f->locomotion && ch->walk[0] && ch->walk[1];
    double want_cycle = cycle_ok ? ab_blend_factor(speed, 0, 0.15 * g->height) : 0;
    g->cycle_weight = ab_smooth(g->cycle_weight, want_cycle, dt, tau);
    bool can_run = ch->run[0] && ch->run[1];
    double want_run = can_run ? ab_blend_factor(speed, f->walk_speed, f->run_speed) : 0;
    g->run_factor = ab_smooth(g->run_factor, want_run, dt, tau);

    if (cycle_ok) {
        double step = f->step_time + (f->step_time_run - f->step_time) * g->run_factor;
        if (speed > 0 || g->cycle_weight > 1e-3)
            g->phase = fmod(g->phase + dt / step, 2.0);
        if (g->cycle_weight < 1e-4 && want_cycle == 0)
            g->phase = 0; /* the next walk starts on the right foot */
        for (int k = 0; k < 2; k++) {
            if (can_run)
                ab_blend_pair(g->n, ch->walk[k], ch->run[k], g->run_factor, NULL, g->key[k]);
            else
                memcpy(g->key[k], ch->walk[k], sizeof(ab_xform) * (size_t)g->n);
        }
        int from = g->phase < 1 ? 0 : 1;
        double u = g->phase - from;
        ab_ease cos_ease = ab_ease_default();
        ab_interp_pose(g->n, g->key[from], g->key[1 - from], ab_ease_eval(&cos_ease, u), g->cycle);
        ab_interp_pose(g->n, g->tl_pose, g->cycle, g->cycle_weight, out);
    } else {
        memcpy(out, g->tl_pose, sizeof(ab_xform) * (size_t)g->n);
    }

    if (g->crouch_t >= 0) {
        g->crouch = crouch_envelope(g->crouch_t, g->crouch_factor);
        ab_blend_pair(g->n, ch->crouch_high, ch->crouch_low, g->crouch_factor, NULL, g->crouch_pose);
        ab_interp_pose(g->n, out, g->crouch_pose, g->crouch, out);
        g->crouch_t += dt;
        if (g->crouch == 0 && g->crouch_t > 0.1)
            g->crouch_t = -1;
    } else {
        g->crouch = 0;
    }
}

int ab_gait_stance(const ab_gait *g)
{
    if (g->cycle_weight < 0.5)
        return -1;
    return g->phase < 1 ? AB_BAKE_RIGHT : AB_BAKE_LEFT;
}

double ab_gait_step_progress(const ab_gait *g) { return g->phase < 1 ? g->phase : g->phase - 1; }
