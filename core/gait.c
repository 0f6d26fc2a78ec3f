#include "core/gait.h"

#include <string.h>

#include "core/blend.h"
#include "core/interp.h"

/* The stride of a pair of keys (right foot forward, left foot forward), in
 * scene units: how far each foot's ankle moves back along the facing
 * direction from the key with it forward to the other, both feet's mean.
 * Zero when the character has no feet. */
static double keys_stride(ab_gait *g, const ab_xform *right_ahead, const ab_xform *left_ahead)
{
    if (g->foot[0] < 0 || g->foot[1] < 0)
        return 0;
    ab_pose_to_model(g->ch->skel, right_ahead, NULL, g->fk[0]);
    ab_pose_to_model(g->ch->skel, left_ahead, NULL, g->fk[1]);
    /* the character faces +Z, or -Y when Z is up */
    ab_v3 forward = g->ch->up == 2 ? ab_v3_make(0, -1, 0) : ab_v3_make(0, 0, 1);
    int l = g->foot[AB_BAKE_LEFT], r = g->foot[AB_BAKE_RIGHT];
    double right = ab_v3_dot(ab_v3_sub(g->fk[0][r].t, g->fk[1][r].t), forward);
    double left = ab_v3_dot(ab_v3_sub(g->fk[1][l].t, g->fk[0][l].t), forward);
    return 0.5 * (right + left) * g->scale;
}

/* Keys that barely step (or step backward) say nothing of the speed they
 * cover: the cycle keeps its own step time there. */
static bool stride_usable(const ab_gait *g, double stride) { return stride > 0.02 * g->height; }

bool ab_gait_init(ab_gait *g, const ab_bake_character *ch, const ab_bake_features *f,
                  const ab_xform *scene_root, double height, ab_arena *a, ab_err *err)
{
    memset(g, 0, sizeof *g);
    g->ch = ch;
    g->f = f;
    g->n = ch->skel->count;
    g->height = height;
    g->crouch_t = -1;
    g->phase = 0.5; /* the first walk starts mid-step on the right foot */
    g->scale = scene_root->s.x;
    ab_xform **bufs[] = {&g->key[0],    &g->key[1], &g->cycle, &g->crouch_pose,
                         &g->tl_pose,   &g->fk[0],  &g->fk[1]};
    for (size_t i = 0; i < sizeof bufs / sizeof bufs[0]; i++) {
        *bufs[i] = ab_arena_array(a, (size_t)g->n, sizeof(ab_xform));
        if (!*bufs[i])
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the gait");
    }
    if (ch->land) {
        g->land = *ch->land;
        g->land.blend_in = fmax(g->land.blend_in, f->smooth_time);
    }
    g->foot[AB_BAKE_LEFT] = ab_bake_find_alias(ch, "L_FOOT");
    g->foot[AB_BAKE_RIGHT] = ab_bake_find_alias(ch, "R_FOOT");
    /* Each cycle's own speed: its stride over its step time; the scene's
     * speeds stand in for a stride that is not usable. */
    g->walk_natural = f->walk_speed;
    g->run_natural = f->run_speed;
    if (ch->walk[0] && ch->walk[1]) {
        g->walk_stride = keys_stride(g, ch->walk[0], ch->walk[1]);
        if (stride_usable(g, g->walk_stride))
            g->walk_natural = g->walk_stride / f->step_time;
    }
    if (ch->run[0] && ch->run[1]) {
        g->run_stride = keys_stride(g, ch->run[0], ch->run[1]);
        if (stride_usable(g, g->run_stride))
            g->run_natural = g->run_stride / f->step_time_run;
    }
    g->stride = g->walk_stride;
    g->step_rate = 1.0 / f->step_time;
    return ab_timeline_init(&g->tl, g->n, ch->stand, err);
}

void ab_gait_free(ab_gait *g) { ab_timeline_free(&g->tl); }

bool ab_gait_travel(const ab_gait *g, ab_v3 *travel, const ab_action **act)
{
    ab_tl_status st;
    ab_timeline_status(&g->tl, &st);
    const ab_tl_entry *from = st.from, *to = st.to;
    if (!from || !from->action || from->key < 0)
        return false;
    ab_v3 at = from->action->keys[from->key].travel;
    if (to && to->action == from->action && to->key >= 0)
        at = ab_v3_lerp(at, to->action->keys[to->key].travel, st.f);
    *travel = at;
    *act = from->action;
    return true;
}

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
    return ab_gait_play(g, &g->land, err);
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

/* Steps per second at `speed` with the keys as blended: a step covers the
 * body's travel (stride / speed), within RATE_MIN..RATE_MAX times the
 * blend's own rate, and none at rest. The legs stop where the body does:
 * cycling on at the least rate while the cycle faded out, they were left
 * anywhere in a step, and a walk that set off again from there (after a
 * turn in place) had its planted foot a step behind where the cycle put
 * it, and slid it after the body at 0.9 H/s. */
static double step_rate(const ab_gait *g, double speed)
{
    const ab_bake_features *f = g->f;
    double own = 1.0 / (f->step_time + (f->step_time_run - f->step_time) * g->run_factor);
    if (!stride_usable(g, g->stride))
        return own;
    if (!(speed > 0))
        return 0;
    return fmin(AB_GAIT_RATE_MAX * own, fmax(AB_GAIT_RATE_MIN * own, speed / g->stride));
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
    g->cycle_weight = ab_smooth(g->cycle_weight, want_cycle, dt, tau, 1.0);
    bool can_run = ch->run[0] && ch->run[1];
    double want_run = can_run ? ab_blend_factor(speed, g->walk_natural, g->run_natural) : 0;
    g->run_factor = ab_smooth(g->run_factor, want_run, dt, tau, 1.0);

    if (cycle_ok) {
        for (int k = 0; k < 2; k++) {
            if (can_run)
                ab_blend_pair(g->n, ch->walk[k], ch->run[k], g->run_factor, NULL, g->key[k]);
            else
                memcpy(g->key[k], ch->walk[k], sizeof(ab_xform) * (size_t)g->n);
        }
        g->stride = can_run ? keys_stride(g, g->key[0], g->key[1]) : g->walk_stride;
        g->step_rate = step_rate(g, speed);
        if (speed > 0 || g->cycle_weight > 1e-3)
            g->phase = fmod(g->phase + dt * g->step_rate, 2.0);
        if (g->cycle_weight < 1e-4 && want_cycle == 0)
            g->phase = 0.5; /* the next walk starts mid-step on the right foot */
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
    if (fabs(ab_gait_step_progress(g) - 0.5) > 0.5 * ab_gait_contact(g))
        return AB_GAIT_FLIGHT;
    return g->phase < 1 ? AB_BAKE_RIGHT : AB_BAKE_LEFT;
}

double ab_gait_step_progress(const ab_gait *g) { return g->phase < 1 ? g->phase : g->phase - 1; }

double ab_gait_contact(const ab_gait *g)
{
    return 1.0 - (1.0 - AB_GAIT_RUN_CONTACT) * g->run_factor;
}

/* Steps (of phase) until foot `side` comes down: its step is phase 0..1
 * (the right foot's) or 1..2, and it comes down where the middle `contact`
 * of that step begins. */
static double steps_until_down(const ab_gait *g, int side)
{
    double down = (side == AB_BAKE_RIGHT ? 0.0 : 1.0) + 0.5 * (1.0 - ab_gait_contact(g));
    return fmod(down - g->phase + 2.0, 2.0);
}

static bool on_ground(const ab_gait *g, int side)
{
    int stance = ab_gait_stance(g);
    return stance == -1 || stance == side;
}

double ab_gait_until_down(const ab_gait *g, int side)
{
    if (on_ground(g, side))
        return 0;
    if (!(g->step_rate > 0))
        return INFINITY;
    return steps_until_down(g, side) / g->step_rate;
}

double ab_gait_swing(const ab_gait *g, int side)
{
    if (on_ground(g, side))
        return 0;
    double air = 2.0 - ab_gait_contact(g); /* steps from lifting off to coming down */
    return fmin(1.0, fmax(0.0, 1.0 - steps_until_down(g, side) / air));
}
