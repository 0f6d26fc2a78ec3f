/* Joint-limit math (core/limits.h) and the best-fit rotation (core/rotfit.h)
 * that the FABRIK solver builds on. */
#include "tests/unit/unit.h"

#include "core/bvh.h"
#include "core/limits.h"
#include "core/rotfit.h"

static uint64_t rng = 0x243F6A8885A308D3ull;

static ab_v3 rand_unit(void)
{
    double z = unit_rng_uniform(&rng, -1, 1), t = unit_rng_uniform(&rng, 0, 2 * AB_PI);
    double r = sqrt(1 - z * z);
    return ab_v3_make(r * cos(t), r * sin(t), z);
}

static ab_quat rand_rot(double max_angle)
{
    return ab_quat_axis_angle(rand_unit(), unit_rng_uniform(&rng, 0, max_angle));
}

/* Angle between two rotations (q and -q are the same). */
static double rot_dist(ab_quat a, ab_quat b)
{
    return ab_quat_angle(ab_quat_mul(ab_quat_conj(a), b));
}

/* ------------------------------------------------------------- rotfit */

/* Independent reference: Horn's 4x4 matrix diagonalised by Jacobi sweeps;
 * the eigenvector of the largest eigenvalue is the best rotation. */
static ab_quat reference_fit(const ab_v3 *a, const ab_v3 *v, const double *w, int n)
{
    double S[3][3] = {{0}};
    for (int i = 0; i < n; i++) {
        double aa[3] = {a[i].x, a[i].y, a[i].z}, vv[3] = {v[i].x, v[i].y, v[i].z};
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                S[r][c] += w[i] * aa[r] * vv[c];
    }
    double N[4][4] = {
        {S[0][0] + S[1][1] + S[2][2], S[1][2] - S[2][1], S[2][0] - S[0][2], S[0][1] - S[1][0]},
        {S[1][2] - S[2][1], S[0][0] - S[1][1] - S[2][2], S[0][1] + S[1][0], S[2][0] + S[0][2]},
        {S[2][0] - S[0][2], S[0][1] + S[1][0], -S[0][0] + S[1][1] - S[2][2], S[1][2] + S[2][1]},
        {S[0][1] - S[1][0], S[2][0] + S[0][2], S[1][2] + S[2][1], -S[0][0] - S[1][1] + S[2][2]},
    };
    double V[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
    for (int sweep = 0; sweep < 60; sweep++)
        for (int p = 0; p < 4; p++)
            for (int q = p + 1; q < 4; q++) {
                if (fabs(N[p][q]) < 1e-300)
                    continue;
                double th = 0.5 * atan2(2 * N[p][q], N[q][q] - N[p][p]);
                double c = cos(th), s = sin(th);
                for (int k = 0; k < 4; k++) {
                    double x = N[k][p], y = N[k][q];
                    N[k][p] = c * x - s * y;
                    N[k][q] = s * x + c * y;
                }
                for (int k = 0; k < 4; k++) {
                    double x = N[p][k], y = N[q][k];
                    N[p][k] = c * x - s * y;
                    N[q][k] = s * x + c * y;
                }
                for (int k = 0; k < 4; k++) {
                    double x = V[k][p], y = V[k][q];
                    V[k][p] = c * x - s * y;
                    V[k][q] = s * x + c * y;
                }
            }
    int best = 0;
    for (int k = 1; k < 4; k++)
        if (N[k][k] > N[best][best])
            best = k;
    return ab_quat_norm((ab_quat){V[1][best], V[2][best], V[3][best], V[0][best]});
}

static void test_rotfit_recovers_exact_rotation(void **state)
{
    (void)state;
    for (int t = 0; t < 500; t++) {
        int n = 2 + t % 5;
        ab_v3 a[8], v[8];
        double w[8];
        ab_quat R = rand_rot(t % 3 == 0 ? AB_PI : 1.0);
        for (int i = 0; i < n; i++) {
            a[i] = ab_v3_scale(rand_unit(), unit_rng_uniform(&rng, 0.5, 10));
            v[i] = ab_quat_rotate(R, a[i]);
            w[i] = unit_rng_uniform(&rng, 0.2, 3);
        }
        ab_quat q = ab_rotfit(a, v, w, n);
        assert_true(rot_dist(q, R) < 1e-8);
        assert_near(ab_quat_dot(q, q), 1.0, 1e-12);
    }
}

static void test_rotfit_is_the_least_squares_optimum(void **state)
{
    (void)state;
    for (int t = 0; t < 500; t++) {
        int n = 2 + t % 6;
        ab_v3 a[8], v[8];
        double w[8];
        ab_quat R = rand_rot(AB_PI);
        for (int i = 0; i < n; i++) {
            a[i] = ab_v3_scale(rand_unit(), unit_rng_uniform(&rng, 0.5, 5));
            /* noisy, and some far off: the fit is a compromise */
            ab_v3 noise = ab_v3_scale(rand_unit(), unit_rng_uniform(&rng, 0, 2.5));
            v[i] = ab_v3_add(ab_quat_rotate(R, a[i]), noise);
            w[i] = unit_rng_uniform(&rng, 0.1, 2);
        }
        ab_quat q = ab_rotfit(a, v, w, n);
        ab_quat ref = reference_fit(a, v, w, n);
        double sq = ab_rotfit_score(q, a, v, w, n), sr = ab_rotfit_score(ref, a, v, w, n);
        double scale = 0;
        for (int i = 0; i < n; i++)
            scale += w[i] * ab_v3_len(a[i]) * ab_v3_len(v[i]);
        assert_true(sq >= sr - 1e-10 * scale);
        /* and no nearby rotation does better */
        for (int k = 0; k < 20; k++) {
            ab_quat nb = ab_quat_mul(ab_quat_axis_angle(rand_unit(), 1e-3), q);
            assert_true(ab_rotfit_score(nb, a, v, w, n) <= sq + 1e-12 * scale);
        }
    }
}

static void test_rotfit_degenerate_takes_minimal_rotation(void **state)
{
    (void)state;
    for (int t = 0; t < 200; t++) {
        /* One pair: every rotation taking a's direction to v's fits; the
         * minimal one is returned. */
        ab_v3 a = ab_v3_scale(rand_unit(), 3), v = ab_v3_scale(rand_unit(), 2);
        if (ab_v3_dot(ab_v3_norm_or(a, a), ab_v3_norm_or(v, v)) < -0.99)
            continue;
        double w = 1;
        ab_quat q = ab_rotfit(&a, &v, &w, 1);
        ab_quat m = ab_quat_from_to(ab_v3_scale(a, 1.0 / 3), ab_v3_scale(v, 1.0 / 2));
        assert_true(rot_dist(q, m) < 1e-6);
        /* Collinear pairs (both along one line): the same. */
        ab_v3 a2[2] = {a, ab_v3_scale(a, -0.5)}, v2[2] = {v, ab_v3_scale(v, -0.5)};
        double w2[2] = {1, 2};
        q = ab_rotfit(a2, v2, w2, 2);
        assert_true(rot_dist(q, m) < 1e-6);
    }
}

static void test_rotfit_nothing_to_fit(void **state)
{
    (void)state;
    ab_v3 z[2] = {{0, 0, 0}, {1, 0, 0}}, v[2] = {{1, 2, 3}, {0, 0, 0}};
    ab_quat q = ab_rotfit(z, v, NULL, 2);
    assert_true(rot_dist(q, ab_quat_identity()) < 1e-12);
    q = ab_rotfit(z, v, NULL, 0);
    assert_true(rot_dist(q, ab_quat_identity()) < 1e-12);
    double w0[2] = {0, 0};
    ab_v3 a[2] = {{1, 0, 0}, {0, 1, 0}};
    q = ab_rotfit(a, v, w0, 2);
    assert_true(rot_dist(q, ab_quat_identity()) < 1e-12);
}

static void test_rotfit_half_turn(void **state)
{
    (void)state;
    /* The answer is (almost) a half turn from the start: the Newton start
     * scores below zero and the eigenvector route takes over. */
    for (int t = 0; t < 100; t++) {
        ab_v3 axis = rand_unit();
        ab_quat R = ab_quat_axis_angle(axis, AB_PI - unit_rng_uniform(&rng, 0, 0.3));
        ab_v3 a[4], v[4];
        for (int i = 0; i < 4; i++) {
            a[i] = rand_unit();
            v[i] = ab_quat_rotate(R, a[i]);
        }
        assert_true(rot_dist(ab_rotfit(a, v, NULL, 4), R) < 1e-8);
    }
}

/* ------------------------------------------------------------- limits */

static void test_swing_twist_split(void **state)
{
    (void)state;
    for (int t = 0; t < 2000; t++) {
        ab_quat q = rand_rot(AB_PI);
        ab_v3 axis = rand_unit();
        ab_quat s, tw;
        ab_quat_swing_twist(q, axis, &s, &tw);
        assert_true(rot_dist(ab_quat_mul(s, tw), q) < 1e-9);
        /* twist about the axis, swing about a perpendicular one */
        ab_v3 tv = {tw.x, tw.y, tw.z}, sv = {s.x, s.y, s.z};
        assert_true(ab_v3_len(ab_v3_cross(tv, axis)) < 1e-9);
        assert_true(fabs(ab_v3_dot(sv, axis)) < 1e-9);
        assert_true(s.w >= 0 && tw.w >= 0);
    }
}

static ab_limit_frame prepare(const ab_joint_limit *l, ab_v3 bone)
{
    ab_limit_frame f;
    ab_err e;
    ab_err_clear(&e);
    if (!ab_limit_prepare(l, bone, 0, &f, &e))
        fail_msg("prepare: %s", e.msg);
    return f;
}

/* The tilt of unit direction d away from axis, as an angle toward (side, up). */
static void tilt_of(ab_v3 d, const ab_limit_frame *f, double *x, double *y)
{
    double c = ab_v3_dot(d, f->axis);
    double phi = acos(c > 1 ? 1 : c < -1 ? -1 : c);
    ab_v3 e = ab_v3_sub(d, ab_v3_scale(f->axis, c));
    double el = ab_v3_len(e);
    if (el < 1e-15) {
        *x = *y = 0;
        return;
    }
    *x = phi * ab_v3_dot(e, f->side) / el;
    *y = phi * ab_v3_dot(e, f->up) / el;
}

static void test_ball_circular_cone(void **state)
{
    (void)state;
    ab_joint_limit l = {0};
    l.type = AB_LIMIT_BALL;
    for (int k = 0; k < 4; k++)
        l.cone[k] = 0.6;
    ab_v3 bone = ab_v3_make(0, 2, 0); /* axis taken from the bone */
    ab_limit_frame f = prepare(&l, bone);
    assert_near(f.axis.y, 1, 1e-15);
    int inside = 0;
    for (int t = 0; t < 5000; t++) {
        ab_quat d = rand_rot(AB_PI);
        ab_quat c = ab_limit_clamp(&f, d);
        assert_true(ab_limit_excess(&f, c) < 1e-9);
        ab_v3 dir = ab_quat_rotate(c, f.axis);
        assert_true(acos(fmin(1, ab_v3_dot(dir, f.axis))) <= 0.6 + 1e-9);
        if (ab_limit_excess(&f, d) == 0) {
            /* inside: untouched, bit for bit */
            assert_true(memcmp(&c, &d, sizeof c) == 0);
            inside++;
        } else {
            /* outside: on the boundary, in the same tilt direction */
            double x0, y0, x1, y1;
            tilt_of(ab_quat_rotate(d, f.axis), &f, &x0, &y0);
            tilt_of(dir, &f, &x1, &y1);
            assert_near(hypot(x1, y1), 0.6, 1e-9);
            if (hypot(x0, y0) > 1e-6 && hypot(x0, y0) < AB_PI - 1e-6)
                assert_near(atan2(y1, x1), atan2(y0, x0), 1e-7);
        }
    }
    assert_true(inside > 100);
    /* A half turn sends the axis straight back, where its direction no
     * longer tells the tilt: the clamp keeps the plane of the swing. */
    for (int t = 0; t < 50; t++) {
        ab_v3 n = ab_v3_norm_or(ab_v3_cross(f.axis, rand_unit()), f.up);
        for (int k = 0; k < 2; k++) {
            double ang = k ? AB_PI : AB_PI - 1e-9;
            ab_quat c = ab_limit_clamp(&f, ab_quat_axis_angle(n, ang));
            ab_v3 want = ab_quat_rotate(ab_quat_axis_angle(n, 0.6), f.axis);
            assert_true(acos(fmin(1, ab_v3_dot(ab_quat_rotate(c, f.axis), want))) < 1e-7);
        }
    }
}

static void test_ball_elliptical_quadrants(void **state)
{
    (void)state;
    ab_joint_limit l = {0};
    l.type = AB_LIMIT_BALL;
    l.axis = ab_v3_make(0, 0, 1);
    l.up = ab_v3_make(0, 1, 0.3); /* not square to the axis: its axial part is dropped */
    l.cone[AB_CONE_UP] = 0.9;
    l.cone[AB_CONE_SIDE] = 0.4;
    l.cone[AB_CONE_DOWN] = 0.2;
    l.cone[AB_CONE_OTHER] = 1.3;
    ab_limit_frame f = prepare(&l, ab_v3_make(0, 0, 0));
    assert_near(ab_v3_dot(f.up, f.axis), 0, 1e-15);
    assert_near(f.side.x, -1, 1e-15); /* side = axis x up = z x y = -x */
    /* Pushing far along each reference direction stops at its half-angle. */
    ab_v3 dirs[4] = {f.up, f.side, ab_v3_scale(f.up, -1), ab_v3_scale(f.side, -1)};
    for (int k = 0; k < 4; k++) {
        ab_v3 n = ab_v3_cross(f.axis, dirs[k]); /* turning about n tilts the axis toward dirs[k] */
        ab_quat d = ab_quat_axis_angle(n, 2.0);
        ab_quat c = ab_limit_clamp(&f, d);
        ab_v3 dir = ab_quat_rotate(c, f.axis);
        assert_near(acos(ab_v3_dot(dir, f.axis)), l.cone[k], 1e-9);
        assert_true(ab_v3_dot(dir, dirs[k]) > 0);
        /* just inside stays */
        ab_quat in = ab_quat_axis_angle(n, l.cone[k] - 1e-6);
        assert_true(ab_limit_excess(&f, in) == 0);
        ab_quat ci = ab_limit_clamp(&f, in);
        assert_true(rot_dist(ci, in) == 0);
    }
    /* Diagonals lie on the quarter ellipse of their quadrant. */
    for (int t = 0; t < 3000; t++) {
        ab_quat d = rand_rot(AB_PI);
        ab_quat c = ab_limit_clamp(&f, d);
        double x, y;
        tilt_of(ab_quat_rotate(c, f.axis), &f, &x, &y);
        double cx = x >= 0 ? l.cone[AB_CONE_SIDE] : l.cone[AB_CONE_OTHER];
        double cy = y >= 0 ? l.cone[AB_CONE_UP] : l.cone[AB_CONE_DOWN];
        assert_true((x / cx) * (x / cx) + (y / cy) * (y / cy) <= 1 + 1e-8);
        assert_true(ab_limit_excess(&f, c) < 1e-9);
    }
}

static void test_ball_shut_side_and_twist(void **state)
{
    (void)state;
    /* A slot: no tilt toward either side, up to 1 rad up, none down; and a
     * twist range. */
    ab_joint_limit l = {0};
    l.type = AB_LIMIT_BALL;
    l.axis = ab_v3_make(1, 0, 0);
    l.up = ab_v3_make(0, 0, 1);
    l.cone[AB_CONE_UP] = 1.0;
    l.twist = 1;
    l.twist_min = -0.3;
    l.twist_max = 0.5;
    ab_limit_frame f = prepare(&l, ab_v3_make(0, 0, 0));
    for (int t = 0; t < 3000; t++) {
        ab_quat d = rand_rot(AB_PI);
        ab_quat c = ab_limit_clamp(&f, d);
        assert_true(ab_limit_excess(&f, c) < 1e-9);
        ab_v3 dir = ab_quat_rotate(c, f.axis);
        assert_true(fabs(ab_v3_dot(dir, f.side)) < 1e-9);
        assert_true(ab_v3_dot(dir, f.up) >= -1e-9);
        ab_quat s, tw;
        ab_quat_swing_twist(c, f.axis, &s, &tw);
        double ang = 2 * atan2(ab_v3_dot((ab_v3){tw.x, tw.y, tw.z}, f.axis), tw.w);
        assert_true(ang >= -0.3 - 1e-9 && ang <= 0.5 + 1e-9);
    }
    /* twist alone: clamped to the nearer end */
    ab_quat c = ab_limit_clamp(&f, ab_quat_axis_angle(f.axis, 0.9));
    assert_true(rot_dist(c, ab_quat_axis_angle(f.axis, 0.5)) < 1e-12);
    c = ab_limit_clamp(&f, ab_quat_axis_angle(f.axis, -2.0));
    assert_true(rot_dist(c, ab_quat_axis_angle(f.axis, -0.3)) < 1e-12);
    /* the nearer end is measured the short way round the circle */
    ab_limit_frame f2 = f;
    l.twist_min = 0.0;
    l.twist_max = 0.5;
    f2 = prepare(&l, ab_v3_make(0, 0, 0));
    c = ab_limit_clamp(&f2, ab_quat_axis_angle(f.axis, -2.0));
    assert_true(rot_dist(c, ab_quat_axis_angle(f.axis, 0.0)) < 1e-12);
    c = ab_limit_clamp(&f2, ab_quat_axis_angle(f.axis, -3.0));
    assert_true(rot_dist(c, ab_quat_axis_angle(f.axis, 0.5)) < 1e-12);
    assert_near(ab_limit_excess(&f2, ab_quat_axis_angle(f.axis, 0.8)), 0.3, 1e-12);
}

static void test_hinge(void **state)
{
    (void)state;
    ab_joint_limit l = {0};
    l.type = AB_LIMIT_HINGE;
    l.axis = ab_v3_make(0, 0, 2);
    l.min = -0.2;
    l.max = 2.0;
    ab_v3 bone = ab_v3_make(1, 0, 0.1); /* leans a little along the axis */
    ab_limit_frame f = prepare(&l, bone);
    for (int t = 0; t < 3000; t++) {
        ab_quat d = rand_rot(AB_PI);
        ab_quat c = ab_limit_clamp(&f, d);
        assert_true(ab_limit_excess(&f, c) < 1e-9);
        /* a rotation about the axis only */
        ab_v3 cv = {c.x, c.y, c.z};
        assert_true(ab_v3_len(ab_v3_cross(cv, f.axis)) < 1e-9);
        double ang = 2 * atan2(ab_v3_dot(cv, f.axis), c.w);
        assert_true(ang >= -0.2 - 1e-9 && ang <= 2.0 + 1e-9);
    }
    /* inside: the hinge rotation itself comes back */
    for (double a = -0.19; a < 2.0; a += 0.3) {
        ab_quat d = ab_quat_axis_angle(f.axis, a);
        assert_true(ab_limit_excess(&f, d) < 1e-12);
        assert_true(rot_dist(ab_limit_clamp(&f, d), d) < 1e-9);
    }
    /* the angle that best aims the bone: tilt a rotation off the axis and
     * the hinge keeps its bend */
    ab_quat d = ab_quat_mul(ab_quat_axis_angle(ab_v3_make(0, 1, 0), 0.2),
                            ab_quat_axis_angle(f.axis, 1.0));
    ab_quat c = ab_limit_clamp(&f, d);
    assert_near(2 * atan2(ab_v3_dot((ab_v3){c.x, c.y, c.z}, f.axis), c.w), 1.0, 0.05);
    /* beyond the ends */
    c = ab_limit_clamp(&f, ab_quat_axis_angle(f.axis, 2.5));
    assert_true(rot_dist(c, ab_quat_axis_angle(f.axis, 2.0)) < 1e-12);
    c = ab_limit_clamp(&f, ab_quat_axis_angle(f.axis, -0.5));
    assert_true(rot_dist(c, ab_quat_axis_angle(f.axis, -0.2)) < 1e-12);
    assert_near(ab_limit_excess(&f, ab_quat_axis_angle(f.axis, -0.5)), 0.3, 1e-12);
    assert_near(ab_limit_excess(&f, ab_quat_axis_angle(ab_v3_make(1, 0, 0), 0.4)), 0.4, 1e-12);
    /* a bone along the axis aims nowhere: the clamp keeps D's twist, in range */
    ab_limit_frame g = prepare(&l, ab_v3_make(0, 0, 1));
    ab_quat tilt = ab_quat_axis_angle(ab_v3_make(0, 1, 0), 0.3);
    const double twists[][2] = {{1.0, 1.0}, {2.5, 2.0}, {-0.5, -0.2}, {-3.0, 2.0}, {-1.0, -0.2}};
    for (int k = 0; k < 5; k++) {
        c = ab_limit_clamp(&g, ab_quat_mul(ab_quat_axis_angle(g.axis, twists[k][0]), tilt));
        assert_true(rot_dist(c, ab_quat_axis_angle(g.axis, twists[k][1])) < 1e-9);
    }
}

/* ------------------------------------------------- clamping a motion */

/* The angle of q's twist about unit axis, in [-pi, pi]. */
static double twist_of(ab_quat q, ab_v3 axis)
{
    double p = ab_v3_dot((ab_v3){q.x, q.y, q.z}, axis), w = q.w;
    return w < 0 ? 2 * atan2(-p, -w) : 2 * atan2(p, w);
}

/* The angle a limit's range limits: a ball's twist, a hinge's angle that
 * best aims the bone (its direction in the plane square to the axis). */
static double wanted_angle(const ab_limit_frame *f, ab_quat d)
{
    if (f->type == AB_LIMIT_BALL)
        return twist_of(d, f->axis);
    ab_v3 v = ab_quat_rotate(d, f->bone);
    return atan2(ab_v3_dot(v, f->w0), ab_v3_dot(v, f->u0));
}

/* The limits the tests of ab_limit_clamp_from share: a ball with an
 * elliptical cone and a twist range narrower than a half turn, one as
 * wide as the shoulder's (a half turn), and an elbow-like hinge. */
static ab_limit_frame follow_ball(double twist_min, double twist_max)
{
    ab_joint_limit l = {0};
    l.type = AB_LIMIT_BALL;
    l.axis = ab_v3_make(-1, 0, 0);
    l.up = ab_v3_make(0, 1, 0);
    l.cone[AB_CONE_UP] = 1.7;
    l.cone[AB_CONE_SIDE] = 1.2;
    l.cone[AB_CONE_DOWN] = 1.7;
    l.cone[AB_CONE_OTHER] = 1.9;
    l.twist = 1;
    l.twist_min = twist_min;
    l.twist_max = twist_max;
    return prepare(&l, ab_v3_make(0, 0, 0));
}

static ab_limit_frame follow_hinge(void)
{
    ab_joint_limit l = {0};
    l.type = AB_LIMIT_HINGE;
    l.axis = ab_v3_make(0, 1, 0);
    l.min = 0.0;
    l.max = 2.6;
    return prepare(&l, ab_v3_make(-0.26, 0, 0));
}

/* Within the limit D is kept; outside, the result is within it, and from
 * the nearest allowed rotation (ab_limit_clamp's) it is that rotation
 * again, but where D lies (nearly) as far from both ends of a range. */
/* ab_limit_ease: what lies on a bound turns back toward the range's
 * middle, what lies clear of every bound is left alone, and the result
 * stays within the limit. */
static void test_ease(void **state)
{
    (void)state;
    ab_joint_limit h = {0};
    h.type = AB_LIMIT_HINGE;
    h.axis = ab_v3_make(1, 0, 0);
    h.min = 0.0;
    h.max = 2.0;
    ab_limit_frame hf = prepare(&h, ab_v3_make(0, -1, 0));
    ab_quat e;
    /* at either end: a quarter of the way to the middle (1.0) */
    assert_true(ab_limit_ease(&hf, ab_quat_axis_angle(hf.axis, 2.0), 1e-3, 0.25, &e));
    assert_true(rot_dist(e, ab_quat_axis_angle(hf.axis, 1.75)) < 1e-12);
    assert_true(ab_limit_ease(&hf, ab_quat_identity(), 1e-3, 0.25, &e));
    assert_true(rot_dist(e, ab_quat_axis_angle(hf.axis, 0.25)) < 1e-12);
    assert_false(ab_limit_ease(&hf, ab_quat_axis_angle(hf.axis, 1.99), 1e-3, 0.25, &e));
    /* a cone of 60 degrees with a twist of -30..30 about its axis (+Y) */
    ab_joint_limit b = {0};
    b.type = AB_LIMIT_BALL;
    b.axis = ab_v3_make(0, 1, 0);
    for (int k = 0; k < 4; k++)
        b.cone[k] = 60 * AB_DEG2RAD;
    b.twist = 1;
    b.twist_min = -30 * AB_DEG2RAD;
    b.twist_max = 30 * AB_DEG2RAD;
    ab_limit_frame bf = prepare(&b, ab_v3_make(0, 1, 0));
    ab_quat tw = ab_quat_axis_angle(bf.axis, 10 * AB_DEG2RAD);
    ab_quat sw = ab_quat_axis_angle(ab_v3_make(0, 0, 1), 60 * AB_DEG2RAD);
    /* the swing on the cone halves, its tilt kept; the twist within range stays */
    assert_true(ab_limit_ease(&bf, ab_quat_mul(sw, tw), 1e-3, 0.5, &e));
    assert_true(rot_dist(e, ab_quat_mul(ab_quat_axis_angle(ab_v3_make(0, 0, 1), 30 * AB_DEG2RAD), tw)) <
                1e-12);
    /* the twist at its end moves, a swing inside stays */
    ab_quat sw2 = ab_quat_axis_angle(ab_v3_make(1, 0, 0), 20 * AB_DEG2RAD);
    assert_true(ab_limit_ease(&bf, ab_quat_mul(sw2, ab_quat_axis_angle(bf.axis, -30 * AB_DEG2RAD)),
                              1e-3, 0.5, &e));
    assert_true(rot_dist(e, ab_quat_mul(sw2, ab_quat_axis_angle(bf.axis, -15 * AB_DEG2RAD))) < 1e-12);
    assert_false(ab_limit_ease(&bf, ab_quat_mul(sw2, tw), 1e-3, 0.5, &e));
    /* clamped rotations, eased, stay within the limit */
    for (int t = 0; t < 2000; t++) {
        ab_quat c = ab_limit_clamp(&bf, rand_rot(AB_PI));
        if (ab_limit_ease(&bf, c, 1e-3, 0.5, &e))
            assert_true(ab_limit_excess(&bf, e) < 1e-9);
        c = ab_limit_clamp(&hf, rand_rot(AB_PI));
        if (ab_limit_ease(&hf, c, 1e-3, 0.5, &e))
            assert_true(ab_limit_excess(&hf, e) < 1e-9);
    }
}

static void test_clamp_from_agrees_with_clamp(void **state)
{
    (void)state;
    ab_limit_frame fs[3] = {follow_ball(-0.4, 0.6), follow_ball(-AB_PI / 2, AB_PI / 2),
                            follow_hinge()};
    for (int k = 0; k < 3; k++) {
        const ab_limit_frame *f = &fs[k];
        int inside = 0, outside = 0;
        for (int t = 0; t < 4000; t++) {
            /* every other D a turn about the axis alone (a hinge's own) */
            ab_quat d = t % 2 ? ab_quat_axis_angle(f->axis, unit_rng_uniform(&rng, -AB_PI, AB_PI))
                              : rand_rot(AB_PI);
            ab_quat prev = ab_limit_clamp(f, rand_rot(AB_PI));
            ab_quat c = ab_limit_clamp_from(f, d, prev);
            assert_true(ab_limit_excess(f, c) < 1e-9);
            if (f->type == AB_LIMIT_BALL ? ab_limit_excess(f, d) == 0
                                         : ab_limit_excess(f, d) < 1e-12) {
                /* a ball keeps D bit for bit, a hinge its own rotation */
                inside++;
                if (f->type == AB_LIMIT_BALL)
                    assert_true(memcmp(&c, &d, sizeof c) == 0);
                else
                    assert_true(rot_dist(c, d) < 1e-9);
                continue;
            }
            outside++;
            /* a range's ends as far from D: either is as near */
            double a = wanted_angle(f, d);
            if (fabs(fabs(remainder(a - f->tw_min, 2 * AB_PI)) -
                     fabs(remainder(a - f->tw_max, 2 * AB_PI))) < 1e-6)
                continue;
            ab_quat near = ab_limit_clamp(f, d);
            assert_true(rot_dist(ab_limit_clamp_from(f, d, near), near) < 1e-9);
        }
        assert_true(inside > 100 && outside > 100);
    }
    ab_limit_frame none = {0};
    ab_quat d = rand_rot(AB_PI);
    ab_quat c = ab_limit_clamp_from(&none, d, ab_quat_identity());
    assert_true(memcmp(&c, &d, sizeof c) == 0);
}

/* Follows angle path a(t) (radians about f's axis, on top of `tilt`) with
 * ab_limit_clamp_from, each step from the last result, and with
 * ab_limit_clamp: the largest turn of each result from one step to the
 * next. */
static void follow_path(const ab_limit_frame *f, ab_quat tilt, const double *a, int n,
                        double *from_step, double *clamp_step)
{
    ab_quat last = ab_limit_clamp(f, ab_quat_mul(tilt, ab_quat_axis_angle(f->axis, a[0])));
    ab_quat last_near = last;
    *from_step = *clamp_step = 0;
    for (int i = 1; i < n; i++) {
        ab_quat d = ab_quat_mul(tilt, ab_quat_axis_angle(f->axis, a[i]));
        ab_quat c = ab_limit_clamp_from(f, d, last), near = ab_limit_clamp(f, d);
        *from_step = fmax(*from_step, rot_dist(c, last));
        *clamp_step = fmax(*clamp_step, rot_dist(near, last_near));
        last = c;
        last_near = near;
    }
}

/* A twist or hinge angle that leaves its range by one end and wanders to
 * and fro across the middle of the angles the range leaves out before it
 * comes back by the same end: the nearest allowed rotation jumps from end
 * to end at every crossing (the width of the range in one step), the
 * followed one holds the end it left by and moves no more than D does. */
static void test_clamp_from_is_continuous(void **state)
{
    (void)state;
    enum { N = 2000 };
    static double a[N];
    const double step = 0.01;
    struct {
        ab_limit_frame f;
        double start, mid;
    } cases[3] = {
        {follow_ball(-0.4, 0.6), 0.3, 0.1 + AB_PI},       /* the twist, a narrow range */
        {follow_ball(-AB_PI / 2, AB_PI / 2), 1.0, AB_PI}, /* the twist, a half turn */
        {follow_hinge(), 1.0, 1.3 + AB_PI},               /* the hinge: 0 to 2.6 */
    };
    /* a tilt within the cones: the swing is not limited */
    ab_quat tilt = ab_quat_axis_angle(ab_v3_make(0, 0, 1), 0.5);
    for (int k = 0; k < 3; k++) {
        const ab_limit_frame *f = &cases[k].f;
        ab_quat on = f->type == AB_LIMIT_BALL ? tilt : ab_quat_identity();
        /* out by the upper end (the hinge: down, by 0), to the middle of
         * what the range leaves out, back and forth across it by 0.3
         * four times, and back by the same end */
        double dir = f->type == AB_LIMIT_BALL ? 1 : -1;
        double mid = f->type == AB_LIMIT_BALL ? cases[k].mid : cases[k].mid - 2 * AB_PI;
        int n = 0;
        double x = cases[k].start;
        while (dir * (mid - x) > 0 && n < N)
            a[n++] = x, x += dir * step;
        for (int swing = 0; swing < 4; swing++) {
            for (int i = 0; i < 30 && n < N; i++)
                a[n++] = x, x += dir * step;
            for (int i = 0; i < 60 && n < N; i++)
                a[n++] = x, x -= dir * step;
            for (int i = 0; i < 30 && n < N; i++)
                a[n++] = x, x += dir * step;
        }
        while (dir * (x - cases[k].start) > 0 && n < N)
            a[n++] = x, x -= dir * step;
        assert_true(n < N);
        double from_step, clamp_step;
        follow_path(f, on, a, n, &from_step, &clamp_step);
        assert_true(from_step <= step + 1e-9);
        double width = f->tw_max - f->tw_min;
        assert_true(clamp_step > width - 0.05);
        /* the end it left by, all the way through the excursion */
        ab_quat prev = ab_limit_clamp(f, ab_quat_mul(on, ab_quat_axis_angle(f->axis, a[0])));
        for (int i = 1; i < n; i++) {
            ab_quat d = ab_quat_mul(on, ab_quat_axis_angle(f->axis, a[i]));
            prev = ab_limit_clamp_from(f, d, prev);
            if (ab_limit_excess(f, d) > 1e-6) {
                ab_quat s, t;
                ab_quat_swing_twist(prev, f->axis, &s, &t);
                double held = twist_of(t, f->axis);
                assert_near(held, f->type == AB_LIMIT_BALL ? f->tw_max : f->tw_min, 1e-9);
            }
        }
    }
}

/* A swing that sends the axis straight back, where every tilt is as near:
 * pulled back along the tilt of the last result, or, from no tilt, along
 * the swing's own plane (as ab_limit_clamp pulls it). */
static void test_clamp_from_straight_back(void **state)
{
    (void)state;
    ab_limit_frame f = follow_ball(-0.4, 0.6);
    for (int t = 0; t < 200; t++) {
        ab_v3 n = ab_v3_norm_or(ab_v3_cross(f.axis, rand_unit()), f.up);
        ab_quat d = ab_quat_axis_angle(n, AB_PI);
        /* the last result tilts the axis toward a random direction, inside */
        double th = unit_rng_uniform(&rng, 0, 2 * AB_PI);
        ab_v3 e = ab_v3_add(ab_v3_scale(f.side, cos(th)), ab_v3_scale(f.up, sin(th)));
        ab_quat prev = ab_quat_axis_angle(ab_v3_cross(f.axis, e), 0.5);
        ab_quat c = ab_limit_clamp_from(&f, d, prev);
        assert_true(ab_limit_excess(&f, c) < 1e-9);
        double x, y;
        tilt_of(ab_quat_rotate(c, f.axis), &f, &x, &y);
        assert_near(atan2(y, x), atan2(sin(th), cos(th)), 1e-7);
        /* on the boundary of the cone in that direction */
        double cx = x >= 0 ? f.cone[AB_CONE_SIDE] : f.cone[AB_CONE_OTHER];
        double cy = y >= 0 ? f.cone[AB_CONE_UP] : f.cone[AB_CONE_DOWN];
        assert_near((x / cx) * (x / cx) + (y / cy) * (y / cy), 1.0, 1e-7);
        /* from the rest rotation: as ab_limit_clamp */
        ab_quat near = ab_limit_clamp(&f, d);
        assert_true(rot_dist(ab_limit_clamp_from(&f, d, ab_quat_identity()), near) < 1e-9);
    }
}

/* The hinge's aim and direction against a reference made with atan2: for
 * ranges of no width, under a quarter turn, under a half turn, a half turn,
 * wider, and a whole turn, the angle that best aims the bone is taken when
 * in range, else the nearer end round the circle; ab_limit_hinge_dir is the
 * bone under ab_limit_hinge_aim's rotation, and the fast forms agree. */
static void test_hinge_aim_ranges(void **state)
{
    (void)state;
    const double ranges[][2] = {{0.7, 0.7},      {-0.3, 0.9},       {-2.9, -1.6},
                                {-0.5, 2.6},     {-1.2, AB_PI - 1.2}, {-2.6, 2.9},
                                {-AB_PI, AB_PI}, {-AB_PI, -3.0}};
    for (size_t k = 0; k < sizeof ranges / sizeof ranges[0]; k++) {
        ab_joint_limit l = {0};
        l.type = AB_LIMIT_HINGE;
        l.axis = ab_v3_make(0.2, 1, 0.3);
        l.min = ranges[k][0];
        l.max = ranges[k][1];
        ab_v3 bone = ab_v3_make(1, 0.4, -0.5);
        ab_limit_frame f = prepare(&l, bone);
        ab_v3 b = ab_v3_scale(bone, 1.0 / ab_v3_len(bone));
        int in = 0;
        for (int t = 0; t < 2000; t++) {
            ab_v3 v = ab_v3_scale(rand_unit(), unit_rng_uniform(&rng, 0.01, 10));
            if (t < 8) /* straight at and straight away from the range's ends */
                v = ab_v3_add(ab_v3_scale(f.axis, 0.3),
                              ab_v3_scale(ab_v3_add(ab_v3_scale(f.u0, cos(ranges[k][t & 1])),
                                                    ab_v3_scale(f.w0, sin(ranges[k][t & 1]))),
                                          t & 2 ? -1.0 : 1.0));
            double want = atan2(ab_v3_dot(f.w0, v), ab_v3_dot(f.u0, v));
            bool inside = want >= l.min - 1e-12 && want <= l.max + 1e-12;
            if (!inside) {
                double to_min = fabs(remainder(want - l.min, 2 * AB_PI));
                double to_max = fabs(remainder(want - l.max, 2 * AB_PI));
                want = to_min <= to_max ? l.min : l.max;
            }
            in += inside;
            ab_quat q = {0, 0, 0, 1}, qf = q;
            ab_v3 dir = {0, 0, 0}, dirf = dir;
            assert_true(ab_limit_hinge_aim(&f, v, false, &q));
            assert_true(ab_limit_hinge_dir(&f, v, false, &dir));
            assert_true(ab_limit_hinge_aim(&f, v, true, &qf));
            assert_true(ab_limit_hinge_dir(&f, v, true, &dirf));
            assert_true(q.w >= 0);
            assert_near(ab_quat_dot(q, q), 1, 1e-15);
            assert_true(rot_dist(q, ab_quat_axis_angle(f.axis, want)) < 1e-9);
            assert_true(ab_v3_dist(dir, ab_quat_rotate(q, b)) < 1e-12);
            assert_true(rot_dist(qf, q) < 1e-7 && fabs(ab_quat_dot(qf, qf) - 1) < 1e-8);
            assert_true(ab_v3_dist(dirf, dir) < 1e-8);
            if (t >= 8 && fabs(ab_v3_dot(v, f.u0)) + fabs(ab_v3_dot(v, f.w0)) > 1e-6 &&
                fabs(atan2(ab_v3_dot(f.w0, v), ab_v3_dot(f.u0, v)) - want) > 1e-9)
                assert_false(ab_limit_hinge_free(&f, v));
            else if (t >= 8)
                assert_true(ab_limit_hinge_free(&f, v));
        }
        /* every range but the fixed one holds some of the directions */
        assert_true(k == 0 || in > 20);
    }
}

/* The quick direction test of a cone and the quick range test of a hinge
 * agree with the clamp: inside exactly when the clamp leaves the direction
 * alone, and the direction given is where the clamp sends the axis.
 * Directions of any length, circular, elliptical and shut cones. */
/* A ball limit about a tilted axis with these four half-angles. */
static ab_joint_limit tilted_cone(const double cone[4])
{
    ab_joint_limit l = {0};
    l.type = AB_LIMIT_BALL;
    l.axis = ab_v3_make(0.3, 1, -0.2);
    l.up = ab_v3_make(0, 0, 1);
    for (int q = 0; q < 4; q++)
        l.cone[q] = cone[q];
    return l;
}

/* ab_limit_inside never says inside for a rotation the limit does not
 * allow, and says it for every swing within the smaller half-angle of its
 * quadrant (beyond the cone's smallest one too) whose twist is in range,
 * on cones of four different half-angles with and without a twist range. */
static void test_inside_is_conservative(void **state)
{
    (void)state;
    const double cones[2][4] = {{1.2, 1.5, 0.9, 2.0}, {0.5, 0.3, 2.6, 3.1}};
    for (int k = 0; k < 4; k++) {
        ab_joint_limit l = tilted_cone(cones[k & 1]);
        l.twist = k >= 2;
        l.twist_min = -0.7;
        l.twist_max = 0.4;
        ab_limit_frame f = prepare(&l, ab_v3_make(0, 0, 0));
        double inner = fmin(fmin(l.cone[0], l.cone[1]), fmin(l.cone[2], l.cone[3]));
        int wide = 0;
        for (int t = 0; t < 20000; t++) {
            /* a swing of up to pi in a random direction, a random twist,
             * either sign of the quaternion */
            double angle = unit_rng_uniform(&rng, 0, AB_PI), twist = unit_rng_uniform(&rng, -1, 1);
            ab_quat sw = ab_quat_axis_angle(ab_v3_norm_or(ab_v3_cross(f.axis, rand_unit()), f.up),
                                            angle);
            ab_quat d = ab_quat_mul(sw, ab_quat_axis_angle(f.axis, twist));
            if (t & 1)
                d = (ab_quat){-d.x, -d.y, -d.z, -d.w};
            bool in = ab_limit_inside(&f, d);
            double ex = ab_limit_excess(&f, d);
            if (in && ex > 1e-12)
                fail_msg("cone %d: inside said for a rotation %.3g rad outside", k, ex);
            /* the quadrant the swing tilts the axis into */
            ab_v3 a = ab_quat_rotate(sw, f.axis);
            double cy = l.cone[ab_v3_dot(a, f.up) >= 0 ? AB_CONE_UP : AB_CONE_DOWN];
            double cx = l.cone[ab_v3_dot(a, f.side) >= 0 ? AB_CONE_SIDE : AB_CONE_OTHER];
            bool twist_ok = !l.twist || (twist > l.twist_min + 1e-9 && twist < l.twist_max - 1e-9);
            if (angle < fmin(cx, cy) - 1e-9 && twist_ok) {
                if (!in)
                    fail_msg("cone %d: a swing of %.4f within its quadrant's %.4f not said inside",
                             k, angle, fmin(cx, cy));
                wide += angle > inner;
            }
        }
        assert_true(wide > 300);
    }
}

static void test_fast_paths_match_clamp(void **state)
{
    (void)state;
    const double cones[3][4] = {{0.6, 0.6, 0.6, 0.6}, {1.2, 1.5, 0.9, 2.0}, {0.8, 0.0, 0.5, 0.0}};
    for (int k = 0; k < 3; k++) {
        ab_joint_limit l = tilted_cone(cones[k]);
        ab_limit_frame f = prepare(&l, ab_v3_make(0, 0, 0));
        int in = 0, out = 0;
        for (int t = 0; t < 4000; t++) {
            ab_v3 a = ab_v3_scale(rand_unit(), unit_rng_uniform(&rng, 0.01, 10));
            ab_v3 au = ab_v3_scale(a, 1.0 / ab_v3_len(a));
            /* the swing from the axis to a, clamped */
            ab_quat d = ab_quat_from_to(f.axis, au);
            ab_v3 want = ab_quat_rotate(ab_limit_clamp(&f, d), f.axis), got;
            bool inside = ab_limit_cone_dir(&f, a, &got);
            if (ab_limit_excess(&f, d) > 1e-9) {
                assert_false(inside);
                assert_true(ab_v3_dist(got, want) < 1e-9);
                assert_near(ab_v3_len(got), 1, 1e-12);
                out++;
            } else if (ab_limit_excess(&f, d) == 0 && ab_v3_dist(want, au) < 1e-12) {
                assert_true(inside);
                in++;
            }
        }
        /* a shut cone lets a plane through: random directions miss it */
        assert_true((k == 2 || in > 100) && out > 100);
    }
    ab_joint_limit h = {0};
    h.type = AB_LIMIT_HINGE;
    h.axis = ab_v3_make(1, 0, 0);
    h.min = -0.4;
    h.max = 1.9;
    ab_limit_frame f = prepare(&h, ab_v3_make(0.2, -1, 0.1));
    h.min = -AB_PI;
    h.max = AB_PI;
    ab_limit_frame full = prepare(&h, ab_v3_make(0.2, -1, 0.1));
    h.min = -0.4;
    h.max = 1.9;
    int in = 0, out = 0;
    for (int t = 0; t < 4000; t++) {
        ab_v3 v = ab_v3_scale(rand_unit(), unit_rng_uniform(&rng, 0.01, 10));
        ab_quat q, qf = {0, 0, 0, 1};
        assert_true(ab_limit_hinge_aim(&f, v, false, &q));
        /* the unclamped best angle: the hinge with a range of a full turn */
        assert_true(ab_limit_hinge_aim(&full, v, false, &qf));
        bool free_ = ab_limit_hinge_free(&f, v);
        double a = 2 * atan2(ab_v3_dot((ab_v3){qf.x, qf.y, qf.z}, f.axis), qf.w);
        if (a > h.min + 1e-9 && a < h.max - 1e-9) {
            assert_true(free_);
            assert_true(rot_dist(q, qf) < 1e-12);
            in++;
        } else if (a < h.min - 1e-9 || a > h.max + 1e-9) {
            assert_false(free_);
            out++;
        }
    }
    assert_true(in > 100 && out > 100);
}

static void test_limit_errors(void **state)
{
    (void)state;
    ab_err e;
    ab_limit_frame f;
    ab_joint_limit l = {0};
    l.type = AB_LIMIT_BALL;
    l.cone[0] = 4.0;
    ab_err_clear(&e);
    assert_false(ab_limit_check(&l, 3, &e));
    assert_int_equal(e.code, AB_E_RANGE);
    l.cone[0] = 1;
    l.axis.x = NAN;
    ab_err_clear(&e);
    assert_false(ab_limit_check(&l, 3, &e));
    assert_int_equal(e.code, AB_E_NUMBER);
    l.axis = ab_v3_make(0, 0, 0);
    ab_err_clear(&e);
    assert_true(ab_limit_check(&l, 3, &e));
    /* no axis and no bone to take it from */
    assert_false(ab_limit_prepare(&l, ab_v3_make(0, 0, 0), 3, &f, &e));
    assert_int_equal(e.code, AB_E_RANGE);
    l.twist = 1;
    l.twist_min = 1;
    l.twist_max = 0;
    ab_err_clear(&e);
    assert_false(ab_limit_check(&l, 3, &e));
    assert_int_equal(e.code, AB_E_RANGE);
    ab_joint_limit h = {0};
    h.type = AB_LIMIT_HINGE;
    ab_err_clear(&e);
    assert_false(ab_limit_check(&h, 1, &e)); /* a hinge needs its axis */
    assert_int_equal(e.code, AB_E_RANGE);
    h.axis = ab_v3_make(1, 0, 0);
    h.min = 1;
    h.max = -1;
    ab_err_clear(&e);
    assert_false(ab_limit_check(&h, 1, &e));
    h.min = -1;
    h.max = INFINITY;
    ab_err_clear(&e);
    assert_false(ab_limit_check(&h, 1, &e));
    ab_joint_limit bad = {0};
    bad.type = (ab_limit_type)7;
    ab_err_clear(&e);
    assert_false(ab_limit_check(&bad, 1, &e));
    assert_int_equal(e.code, AB_E_RANGE);
    ab_joint_limit none = {0};
    ab_err_clear(&e);
    assert_true(ab_limit_prepare(&none, ab_v3_make(0, 0, 0), 0, &f, &e));
    ab_quat q = rand_rot(3);
    ab_quat c = ab_limit_clamp(&f, q);
    assert_true(memcmp(&c, &q, sizeof q) == 0);
    assert_true(ab_limit_excess(&f, q) == 0);
}

/* Joints whose channels cannot write every rotation get what they can
 * write: none locks, one is a hinge about it, two a hinge about the first;
 * a hinge already about that axis stays, any other limit is replaced with
 * a warning, and only joints marked turned are spoken of. */
typedef struct warn_count {
    int n;
    char first[256];
} warn_count;

static void count_warning(void *user, const char *path, int line, int col, const char *msg)
{
    (void)path, (void)line, (void)col;
    warn_count *w = user;
    if (w->n++ == 0)
        snprintf(w->first, sizeof w->first, "%s", msg);
}

static void test_limits_from_channels(void **state)
{
    (void)state;
    static const char bvh[] =
        "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n"
        " CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
        " JOINT a\n {\n  OFFSET 0 1 0\n  CHANNELS 3 Xposition Yposition Zposition\n"
        "  JOINT b\n  {\n   OFFSET 0 1 0\n   CHANNELS 1 Zrotation\n"
        "   JOINT c\n   {\n    OFFSET 0 1 0\n    CHANNELS 2 Yrotation Xrotation\n"
        "    JOINT d\n    {\n     OFFSET 0 1 0\n     CHANNELS 3 Zrotation Xrotation Yrotation\n"
        "     End Site\n     {\n      OFFSET 0 1 0\n     }\n    }\n   }\n  }\n }\n}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n";
    ab_arena a;
    ab_arena_init(&a);
    ab_err e;
    ab_err_clear(&e);
    ab_clip clip;
    if (!ab_bvh_read(bvh, sizeof bvh - 1, "few.bvh", &a, &clip, &e))
        fail_msg("%s", e.msg);
    const ab_skel *s = &clip.skel;
    int ja = ab_skel_find(s, "a"), jb = ab_skel_find(s, "b"), jc = ab_skel_find(s, "c"),
        jd = ab_skel_find(s, "d"), je = ab_skel_find(s, "d.End");
    assert_true(ja > 0 && jb > 0 && jc > 0 && jd > 0 && je > 0);
    ab_joint_limit lim[8] = {{0}}, ball = {0};
    assert_true(s->count <= 8);
    ball.type = AB_LIMIT_BALL;
    ball.cone[0] = ball.cone[1] = ball.cone[2] = ball.cone[3] = 1.0;
    lim[ja] = ball;
    lim[jb].type = AB_LIMIT_HINGE;
    lim[jb].axis = ab_v3_make(0, 0, -2); /* about Z too: kept */
    lim[jb].min = -0.5;
    lim[jb].max = 1.0;
    lim[jc] = ball;
    lim[jd] = ball;
    warn_count w = {0};
    e.warn = count_warning;
    e.warn_user = &w;
    assert_int_equal(ab_limits_from_channels(s, lim, NULL, "few.bvh", &e), 3);
    /* a: no rotation channel, locked */
    assert_int_equal(lim[ja].type, AB_LIMIT_HINGE);
    assert_true(lim[ja].min == 0 && lim[ja].max == 0);
    /* b: its own hinge about Z stays */
    assert_true(lim[jb].axis.z == -2 && lim[jb].min == -0.5 && lim[jb].max == 1.0);
    /* c: a hinge about Y, its first channel, over the whole turn */
    assert_int_equal(lim[jc].type, AB_LIMIT_HINGE);
    assert_true(lim[jc].axis.x == 0 && lim[jc].axis.y == 1 && lim[jc].axis.z == 0);
    assert_true(lim[jc].min == -AB_PI && lim[jc].max == AB_PI);
    /* d (three channels) and the End Site are left alone */
    assert_int_equal(lim[jd].type, AB_LIMIT_BALL);
    assert_int_equal(lim[je].type, AB_LIMIT_NONE);
    /* one warning: c's ball is replaced (a's lock is exact, b kept its own) */
    assert_int_equal(w.n, 1);
    assert_non_null(strstr(w.first, "joint c has 2 rotation channels"));
    /* every such limit is one the solver takes */
    for (int j = 0; j < s->count; j++) {
        ab_limit_frame f;
        ab_err_clear(&e);
        assert_true(ab_limit_check(&lim[j], j, &e));
        int k = j + 1 < s->count && s->joints[j + 1].parent == j ? j + 1 : -1;
        assert_true(ab_limit_prepare(&lim[j], k >= 0 ? s->joints[k].offset : ab_v3_make(0, 0, 0), j,
                                     &f, &e));
    }
    /* none on a second pass; and with c not turned by any IK, nothing is said */
    ab_joint_limit lim2[8] = {{0}};
    lim2[jc] = ball;
    unsigned char turned[8] = {0};
    w.n = 0;
    assert_int_equal(ab_limits_from_channels(s, lim2, turned, "few.bvh", &e), 3);
    assert_int_equal(w.n, 0);
    turned[jc] = 1;
    assert_int_equal(ab_limits_from_channels(s, lim, turned, "few.bvh", &e), 3);
    assert_int_equal(w.n, 0); /* c is a hinge about Y now: kept */
    ab_arena_free(&a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rotfit_recovers_exact_rotation),
        cmocka_unit_test(test_rotfit_is_the_least_squares_optimum),
        cmocka_unit_test(test_rotfit_degenerate_takes_minimal_rotation),
        cmocka_unit_test(test_rotfit_nothing_to_fit),
        cmocka_unit_test(test_rotfit_half_turn),
        cmocka_unit_test(test_swing_twist_split),
        cmocka_unit_test(test_ball_circular_cone),
        cmocka_unit_test(test_ball_elliptical_quadrants),
        cmocka_unit_test(test_ball_shut_side_and_twist),
        cmocka_unit_test(test_hinge),
        cmocka_unit_test(test_hinge_aim_ranges),
        cmocka_unit_test(test_ease),
        cmocka_unit_test(test_clamp_from_agrees_with_clamp),
        cmocka_unit_test(test_clamp_from_is_continuous),
        cmocka_unit_test(test_clamp_from_straight_back),
        cmocka_unit_test(test_fast_paths_match_clamp),
        cmocka_unit_test(test_inside_is_conservative),
        cmocka_unit_test(test_limit_errors),
        cmocka_unit_test(test_limits_from_channels),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
