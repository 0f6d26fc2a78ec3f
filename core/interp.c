#include "core/interp.h"

#include <strings.h>

static const char *const ease_names[AB_EASE_COUNT] = {"linear", "cosine", "spring"};

static double spring_raw(double decay, double frequency, double u)
{
    return 1.0 - exp(-u / decay) * cos(frequency * u);
}

ab_ease ab_ease_default(void)
{
    ab_ease e = {AB_EASE_COSINE, AB_EASE_SPRING_DECAY, AB_EASE_SPRING_FREQUENCY, 1.0};
    return e;
}

bool ab_ease_make(ab_ease_kind kind, double decay, double frequency, ab_ease *out, ab_err *err)
{
    if ((unsigned)kind >= AB_EASE_COUNT)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "unknown interpolation %d", (int)kind);
    ab_ease e = {kind, decay, frequency, 1.0};
    if (kind == AB_EASE_SPRING) {
        if (!(decay > 0) || !isfinite(decay))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "spring decay must be a positive finite number (got %g)", decay);
        if (!isfinite(frequency))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "spring frequency must be finite");
        double end = spring_raw(decay, frequency, 1.0);
        if (!(end >= AB_EASE_SPRING_MIN_END))
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "spring curve 1 - e^(-t/%g) cos(%g t) is %.3g at t = 1: it must be "
                              "positive (at least %g) to end at 1",
                              decay, frequency, end, AB_EASE_SPRING_MIN_END);
        e.inv_end = 1.0 / end;
    }
    *out = e;
    return true;
}

double ab_ease_eval(const ab_ease *e, double u)
{
    if (!(u > 0.0))
        return 0.0;
    if (u >= 1.0)
        return 1.0;
    switch (e->kind) {
    case AB_EASE_LINEAR:
        return u;
    case AB_EASE_SPRING:
        return spring_raw(e->decay, e->frequency, u) * e->inv_end;
    case AB_EASE_COSINE:
    case AB_EASE_COUNT:
        break;
    }
    return 0.5 * (1.0 - cos(AB_PI * u));
}

const char *ab_ease_name(ab_ease_kind k)
{
    return (unsigned)k < AB_EASE_COUNT ? ease_names[k] : "?";
}

bool ab_ease_parse(const char *s, ab_ease_kind *out)
{
    for (int k = 0; k < AB_EASE_COUNT; k++) {
        if (strcasecmp(s, ease_names[k]) == 0) {
            *out = (ab_ease_kind)k;
            return true;
        }
    }
    return false;
}

/* Slerp in two steps: what depends on the endpoints only (done once per
 * blend by the timeline), then what depends on t. ab_interp_slerp runs both,
 * so every path gives the same bits.
 * q and -q are one rotation, reached from a along the two arcs of one
 * great circle. The shortest path takes the shorter; a given arc keeps b as
 * it is, unless b is -a (to within rounding), where no single arc is
 * defined and the shorter (no turn) is the only finite answer. */
static void rot_init_arc(ab_interp_seg *s, ab_quat a, ab_quat b, bool shortest)
{
    double d = ab_quat_dot(a, b);
    s->sign = 1.0;
    if (d < 0.0 && (shortest || !(d > -1.0 + 1e-8))) {
        d = -d;
        s->sign = -1.0;
    }
    s->d = d;
    s->lerp = !(d < 1.0 - 1e-8);
    if (s->lerp) {
        /* Under 1.4e-4 rad apart: lerp differs from slerp by ~1e-12 and
         * sin(theta) would be too small to divide by. */
        s->theta = 0.0;
        s->inv_sin = 0.0;
    } else {
        s->theta = acos(d);
        s->inv_sin = 1.0 / sqrt(1.0 - d * d); /* 1 / sin(theta) */
    }
}

static void rot_init(ab_interp_seg *s, ab_quat a, ab_quat b) { rot_init_arc(s, a, b, true); }

static ab_quat rot_eval(const ab_interp_seg *s, ab_quat a, ab_quat b, double t)
{
    double wa, wb;
    if (s->lerp) {
        wa = 1.0 - t;
        wb = t;
    } else {
        /* sin((1-t) theta) = sin(theta) cos(t theta) - cos(theta) sin(t theta) */
        double st = sin(t * s->theta), ct = cos(t * s->theta);
        wb = st * s->inv_sin;
        wa = ct - s->d * wb;
    }
    wb *= s->sign;
    return ab_quat_norm((ab_quat){wa * a.x + wb * b.x, wa * a.y + wb * b.y, wa * a.z + wb * b.z,
                                  wa * a.w + wb * b.w});
}

/* Slerp from a to b, the shorter way round or along the arc to b as given;
 * the ends exactly. */
static ab_quat slerp_way(ab_quat a, ab_quat b, double t, bool shorter)
{
    if (t == 0.0)
        return a;
    if (t == 1.0)
        return b;
    ab_interp_seg s;
    rot_init_arc(&s, a, b, shorter);
    return rot_eval(&s, a, b, t);
}

ab_quat ab_interp_slerp(ab_quat a, ab_quat b, double t) { return slerp_way(a, b, t, true); }

ab_quat ab_interp_slerp_arc(ab_quat a, ab_quat b, double t) { return slerp_way(a, b, t, false); }

static inline void xform_eval(const ab_interp_seg *s, const ab_xform *a, const ab_xform *b,
                              double f, ab_xform *out)
{
    if (f == 0.0) {
        *out = *a;
        return;
    }
    if (f == 1.0) {
        *out = *b;
        return;
    }
    ab_xform o;
    o.t = ab_v3_lerp(a->t, b->t, f);
    o.r = rot_eval(s, a->r, b->r, f);
    o.s = ab_v3_lerp(a->s, b->s, f);
    *out = o;
}

ab_xform ab_interp_xform(ab_xform a, ab_xform b, double f)
{
    ab_xform o;
    ab_interp_seg s;
    if (f != 0.0 && f != 1.0)
        rot_init(&s, a.r, b.r);
    xform_eval(&s, &a, &b, f, &o);
    return o;
}

ab_xform ab_interp_xform_arc(ab_xform a, ab_xform b, double f)
{
    ab_xform o;
    ab_interp_seg s;
    if (f != 0.0 && f != 1.0)
        rot_init_arc(&s, a.r, b.r, false);
    xform_eval(&s, &a, &b, f, &o);
    return o;
}

void ab_interp_pose(int n, const ab_xform *a, const ab_xform *b, double f, ab_xform *out)
{
    bool ends = f == 0.0 || f == 1.0;
    for (int i = 0; i < n; i++) {
        ab_interp_seg s;
        if (!ends)
            rot_init(&s, a[i].r, b[i].r);
        xform_eval(&s, &a[i], &b[i], f, &out[i]);
    }
}

void ab_interp_prepare(int n, const ab_xform *a, const ab_xform *b, ab_interp_seg *seg)
{
    for (int i = 0; i < n; i++)
        rot_init(&seg[i], a[i].r, b[i].r);
}

void ab_interp_prepared(int n, const ab_xform *a, const ab_xform *b, const ab_interp_seg *seg,
                        double f, ab_xform *out)
{
    for (int i = 0; i < n; i++)
        xform_eval(&seg[i], &a[i], &b[i], f, &out[i]);
}
