/* Easing curves and pose interpolation.
 *
 * A transition between two poses runs a normalised time u in [0, 1]; the
 * easing curve turns u into the blend factor f. Every curve starts at
 * exactly 0 and ends at exactly 1 (f(0) = 0, f(1) = 1 bit for bit), so a
 * timeline arrives exactly on its keyframes:
 *   linear   f = u
 *   cosine   f = 0.5 (1 - cos(pi u))                         (the default)
 *   spring   f = s(u) / s(1),  s(u) = 1 - e^(-u/a) cos(w u)
 * with a the decay (> 0) and w the frequency in radians per unit of
 * normalised time. The reference engine used s(u) without the division and
 * so ended at s(1) = 1.054 (a = 1, w = 8) and jumped; the division fixes
 * the end. A spring may overshoot 1 (and dip below 0 for some parameters)
 * between the ends: the pose then extrapolates past the target, finitely.
 *
 * Pose interpolation per joint: translation and scale lerp, rotation
 * shortest-path slerp, normalised. f = 0 and f = 1 give the endpoints
 * exactly (the same bits, not -q). */
#ifndef AB_INTERP_H
#define AB_INTERP_H

#include <stdbool.h>

#include "core/err.h"
#include "core/vecmath.h"

typedef enum { AB_EASE_LINEAR, AB_EASE_COSINE, AB_EASE_SPRING, AB_EASE_COUNT } ab_ease_kind;

/* The reference engine's spring constants. */
#define AB_EASE_SPRING_DECAY 1.0     /* a. Default: 1 */
#define AB_EASE_SPRING_FREQUENCY 8.0 /* w. Default: 8 */
/* A spring must satisfy s(1) >= this: a smaller s(1) would scale the curve
 * by more than 1000 and swing the pose far past its target. */
#define AB_EASE_SPRING_MIN_END 1e-3

typedef struct ab_ease {
    ab_ease_kind kind; /* Default: AB_EASE_COSINE */
    double decay;      /* spring a, > 0 */
    double frequency;  /* spring w, finite */
    double inv_end;    /* 1 / s(1), set by ab_ease_make */
} ab_ease;

/* The default curve: cosine. */
ab_ease ab_ease_default(void);
/* A checked curve. decay and frequency are used by the spring only (pass
 * the defaults above for the others). A spring with decay <= 0 or not
 * finite, a non-finite frequency, or s(1) < AB_EASE_SPRING_MIN_END fails
 * with AB_E_RANGE (no location: the caller adds it). */
bool ab_ease_make(ab_ease_kind kind, double decay, double frequency, ab_ease *out, ab_err *err);
/* f(u); u is clamped to [0, 1] (NaN counts as 0). */
double ab_ease_eval(const ab_ease *e, double u);

/* "linear", "cosine", "spring"; parse is case-insensitive. */
const char *ab_ease_name(ab_ease_kind k);
bool ab_ease_parse(const char *s, ab_ease_kind *out);

/* Shortest-path slerp, normalised; t = 0 gives a and t = 1 gives b exactly.
 * t outside [0, 1] extrapolates along the same great circle. */
ab_quat ab_interp_slerp(ab_quat a, ab_quat b, double t);
/* One joint: lerp t and s, slerp r. */
ab_xform ab_interp_xform(ab_xform a, ab_xform b, double f);
/* The same along the arc from a to b as given rather than the shorter one:
 * with dot(a, b) < 0 the turn is more than half a turn (b and -b are one
 * rotation reached the two ways round). Where b is the shorter arc's end
 * the bits are those of the shortest-path functions, so passing -b when
 * dot(a, b) < 0 gives exactly their result. b = -a (within 1e-8 of the
 * dot) defines no arc and gives the shorter one, a. t = 0 gives a and t = 1
 * gives b exactly, as given. */
ab_quat ab_interp_slerp_arc(ab_quat a, ab_quat b, double t);
ab_xform ab_interp_xform_arc(ab_xform a, ab_xform b, double f);
/* n joints: out[i] = interp(a[i], b[i], f). out may alias a or b. */
void ab_interp_pose(int n, const ab_xform *a, const ab_xform *b, double f, ab_xform *out);

/* The same in two steps for a blend sampled many times (the timeline's):
 * ab_interp_prepare does what depends on the endpoints only (one acos per
 * joint), ab_interp_prepared the rest for each f. The results are the
 * bits ab_interp_pose gives. seg holds n entries; a and b must not change
 * between the two calls. */
typedef struct ab_interp_seg {
    double d;        /* |cos| of the angle between the rotations */
    double theta;    /* that angle */
    double inv_sin;  /* 1 / sin(theta) */
    double sign;     /* -1 when b is on the other hemisphere */
    int lerp;        /* too close for slerp: lerp, then normalise */
} ab_interp_seg;
void ab_interp_prepare(int n, const ab_xform *a, const ab_xform *b, ab_interp_seg *seg);
void ab_interp_prepared(int n, const ab_xform *a, const ab_xform *b, const ab_interp_seg *seg,
                        double f, ab_xform *out);

#endif
