/* Easing curves and pose interpolation: exact endpoints, cosine symmetry,
 * the normalised spring, rejected springs, slerp norm and shortest path. */
#include "tests/unit/unit.h"

#include "core/interp.h"

static ab_quat random_quat(uint64_t *rng)
{
    ab_quat q = {unit_rng_uniform(rng, -1, 1), unit_rng_uniform(rng, -1, 1),
                 unit_rng_uniform(rng, -1, 1), unit_rng_uniform(rng, -1, 1)};
    return ab_quat_norm(q);
}

static bool same_bits(ab_quat a, ab_quat b) { return memcmp(&a, &b, sizeof a) == 0; }

static void test_endpoints_exact(void **state)
{
    (void)state;
    for (int k = 0; k < AB_EASE_COUNT; k++) {
        ab_ease e;
        assert_true(ab_ease_make((ab_ease_kind)k, 0.7, 11.0, &e, NULL));
        assert_true(ab_ease_eval(&e, 0.0) == 0.0);
        assert_true(ab_ease_eval(&e, 1.0) == 1.0);
        /* Clamped outside [0, 1]; NaN counts as 0. */
        assert_true(ab_ease_eval(&e, -3.0) == 0.0);
        assert_true(ab_ease_eval(&e, 7.0) == 1.0);
        assert_true(ab_ease_eval(&e, NAN) == 0.0);
    }
}

static void test_cosine_symmetric(void **state)
{
    (void)state;
    ab_ease e = ab_ease_default();
    assert_int_equal(e.kind, AB_EASE_COSINE);
    assert_near(ab_ease_eval(&e, 0.5), 0.5, 1e-15);
    for (int i = 0; i <= 1000; i++) {
        double u = i / 1000.0;
        double f = ab_ease_eval(&e, u), g = ab_ease_eval(&e, 1.0 - u);
        assert_near(f + g, 1.0, 2e-15);
        assert_near(f, 0.5 * (1.0 - cos(AB_PI * u)), 1e-15);
        if (i > 0) /* monotonic */
            assert_true(f >= ab_ease_eval(&e, (i - 1) / 1000.0));
    }
}

static void test_linear(void **state)
{
    (void)state;
    ab_ease e;
    assert_true(ab_ease_make(AB_EASE_LINEAR, 1, 8, &e, NULL));
    for (int i = 0; i <= 100; i++)
        assert_true(ab_ease_eval(&e, i / 100.0) == i / 100.0);
}

static void test_spring_normalised(void **state)
{
    (void)state;
    ab_ease e;
    assert_true(ab_ease_make(AB_EASE_SPRING, AB_EASE_SPRING_DECAY, AB_EASE_SPRING_FREQUENCY, &e,
                             NULL));
    /* The reference's curve ended at 1.054 at t = 1; ours divides by that. */
    double end = 1.0 - exp(-1.0) * cos(8.0);
    assert_near(end, 1.0535, 1e-4);
    for (int i = 1; i < 100; i++) {
        double u = i / 100.0;
        assert_near(ab_ease_eval(&e, u), (1.0 - exp(-u) * cos(8.0 * u)) / end, 1e-14);
    }
    /* It starts at 0 and ends at 1 continuously, not with a jump. */
    assert_near(ab_ease_eval(&e, 1e-9), 0.0, 1e-8);
    assert_near(ab_ease_eval(&e, 1.0 - 1e-9), 1.0, 1e-7);
    /* It overshoots in between, as a spring does. */
    assert_true(ab_ease_eval(&e, 0.39) > 1.2);
}

static void test_spring_rejected(void **state)
{
    (void)state;
    ab_ease e = ab_ease_default();
    ab_err err;
    struct {
        double a, w;
    } bad[] = {
        {0.0, 8.0},            /* decay must be > 0 */
        {-1.0, 8.0},
        {NAN, 8.0},
        {INFINITY, 8.0},
        {1.0, NAN},
        {1e300, 0.0},          /* e^(-1/a) rounds to 1: the curve is 0 at t = 1 */
        {1e6, 2.0 * AB_PI},    /* 1e-6 at t = 1: below the floor */
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        memset(&err, 0, sizeof err);
        assert_false(ab_ease_make(AB_EASE_SPRING, bad[i].a, bad[i].w, &e, &err));
        assert_int_equal(err.code, AB_E_RANGE);
    }
    /* The same numbers do not matter to the other curves. */
    assert_true(ab_ease_make(AB_EASE_COSINE, 0.0, NAN, &e, NULL));
    /* A spring whose curve is comfortably positive at 1 is fine. */
    assert_true(ab_ease_make(AB_EASE_SPRING, 0.25, 3.0, &e, NULL));
    assert_true(ab_ease_eval(&e, 1.0) == 1.0);
}

/* ab_quat_slerp turns at a constant rate for small steps too: a quarter of
 * a 3.5 degree turn is 0.875 degrees to 1e-12 (a lerp below 3.6 degrees
 * was off by 5e-5 degrees), and the other hemisphere takes the short way. */
static void test_slerp_small_and_flipped(void **state)
{
    (void)state;
    ab_v3 z = ab_v3_make(0, 0, 1);
    for (int k = 0; k < 4; k++) {
        double step = (k == 0 ? 3.5 : k == 1 ? 0.01 : k == 2 ? 1e-7 : 120.0) * AB_DEG2RAD;
        ab_quat a = ab_quat_axis_angle(z, 0.3), b = ab_quat_axis_angle(z, 0.3 + step);
        for (int flip = 0; flip < 2; flip++) {
            ab_quat bb = flip ? (ab_quat){-b.x, -b.y, -b.z, -b.w} : b;
            for (double t = 0; t <= 1.0; t += 0.25) {
                ab_quat q = ab_quat_slerp(a, bb, t), want = ab_quat_axis_angle(z, 0.3 + t * step);
                double d = fabs(ab_quat_dot(q, want));
                assert_true(fabs(1.0 - d) < 1e-15);
                assert_true(fabs(q.z * want.w - q.w * want.z) < 1e-13);
            }
        }
    }
}

static void test_names(void **state)
{
    (void)state;
    ab_ease_kind k;
    assert_true(ab_ease_parse("Spring", &k));
    assert_int_equal(k, AB_EASE_SPRING);
    assert_true(ab_ease_parse("LINEAR", &k));
    assert_int_equal(k, AB_EASE_LINEAR);
    assert_false(ab_ease_parse("bouncy", &k));
    assert_string_equal(ab_ease_name(AB_EASE_COSINE), "cosine");
}

static void test_slerp_endpoints_and_norm(void **state)
{
    (void)state;
    uint64_t rng = 0x1234567;
    for (int n = 0; n < 20000; n++) {
        ab_quat a = random_quat(&rng), b = random_quat(&rng);
        /* Exactly the inputs at the ends, even when b is in the other
         * hemisphere. */
        assert_true(same_bits(ab_interp_slerp(a, b, 0.0), a));
        assert_true(same_bits(ab_interp_slerp(a, b, 1.0), b));
        double t = unit_rng_uniform(&rng, 0, 1);
        ab_quat q = ab_interp_slerp(a, b, t);
        assert_near(sqrt(ab_quat_dot(q, q)), 1.0, 1e-14);
    }
}

static void test_slerp_shortest_path(void **state)
{
    (void)state;
    uint64_t rng = 99;
    for (int n = 0; n < 20000; n++) {
        ab_quat a = random_quat(&rng), b = random_quat(&rng);
        double t = unit_rng_uniform(&rng, 0, 1);
        ab_quat q = ab_interp_slerp(a, b, t);
        /* The rotation between a and b, the short way round. */
        double total = ab_quat_angle(ab_quat_mul(ab_quat_conj(a), b));
        double part = ab_quat_angle(ab_quat_mul(ab_quat_conj(a), q));
        double rest = ab_quat_angle(ab_quat_mul(ab_quat_conj(q), b));
        assert_true(total <= AB_PI + 1e-12);
        assert_near(part, t * total, 1e-9);
        assert_near(rest, (1.0 - t) * total, 1e-9);
        /* -b is the same rotation: the same path. */
        ab_quat nb = {-b.x, -b.y, -b.z, -b.w};
        ab_quat q2 = ab_interp_slerp(a, nb, t);
        assert_near(fabs(ab_quat_dot(q, q2)), 1.0, 1e-12);
    }
}

/* The arc as given: the shortest path's bits whenever the given arc is the
 * shorter one (b itself, or -b for the other hemisphere), the long way
 * round otherwise, and a for b = -a, where no arc is defined. */
static void test_slerp_arc(void **state)
{
    (void)state;
    uint64_t rng = 4242;
    for (int n = 0; n < 20000; n++) {
        ab_quat a = random_quat(&rng), b = random_quat(&rng);
        double t = unit_rng_uniform(&rng, -0.5, 1.5);
        ab_quat nb = {-b.x, -b.y, -b.z, -b.w};
        bool flipped = ab_quat_dot(a, b) < 0.0;
        ab_quat shorter = flipped ? nb : b, longer = flipped ? b : nb;
        assert_true(same_bits(ab_interp_slerp_arc(a, shorter, t), ab_interp_slerp(a, b, t)));
        assert_true(same_bits(ab_interp_slerp_arc(a, longer, 0.0), a));
        assert_true(same_bits(ab_interp_slerp_arc(a, longer, 1.0), longer));
        ab_quat q = ab_interp_slerp_arc(a, longer, t);
        assert_near(sqrt(ab_quat_dot(q, q)), 1.0, 1e-14);
        /* On the great circle through a and b, t of the long angle from a. */
        double theta = acos(ab_quat_dot(a, longer));
        assert_near(ab_quat_dot(a, q), cos(t * theta), 1e-12);
        assert_near(ab_quat_dot(longer, q), cos((1.0 - t) * theta), 1e-12);
    }
    /* About one axis: 0.8 of a 300 degree turn is 240 degrees, not 0.8 of
     * the -60 degrees the shortest path takes. */
    ab_v3 z = ab_v3_make(0, 0, 1);
    ab_quat a = ab_quat_identity(), b = ab_quat_axis_angle(z, 300 * AB_DEG2RAD);
    assert_near(fabs(ab_quat_dot(ab_interp_slerp_arc(a, b, 0.8),
                                 ab_quat_axis_angle(z, 240 * AB_DEG2RAD))),
                1.0, 1e-14);
    assert_near(fabs(ab_quat_dot(ab_interp_slerp(a, b, 0.8),
                                 ab_quat_axis_angle(z, -48 * AB_DEG2RAD))),
                1.0, 1e-14);
    ab_quat na = {-a.x, -a.y, -a.z, -a.w};
    assert_true(same_bits(ab_interp_slerp_arc(a, na, 0.5), a));
    /* The transform form lerps t and s as ab_interp_xform does. */
    ab_xform xa = {{1, 2, 3}, a, {1, 1, 1}}, xb = {{3, 2, 1}, b, {2, 2, 2}};
    ab_xform xo = ab_interp_xform_arc(xa, xb, 0.25), xs = ab_interp_xform(xa, xb, 0.25);
    assert_memory_equal(&xo.t, &xs.t, sizeof xo.t);
    assert_memory_equal(&xo.s, &xs.s, sizeof xo.s);
    assert_true(same_bits(xo.r, ab_interp_slerp_arc(a, b, 0.25)));
}

static void test_slerp_nearly_equal(void **state)
{
    (void)state;
    ab_v3 axis = {0, 0, 1};
    ab_quat a = ab_quat_axis_angle(axis, 0.3);
    ab_quat b = ab_quat_axis_angle(axis, 0.3 + 1e-6);
    ab_quat q = ab_interp_slerp(a, b, 0.5);
    assert_near(sqrt(ab_quat_dot(q, q)), 1.0, 1e-15);
    assert_near(ab_quat_angle(q), 0.3 + 0.5e-6, 1e-12);
    /* Identical inputs give that rotation at every t. */
    for (int i = 0; i <= 10; i++)
        assert_near(ab_quat_dot(ab_interp_slerp(a, a, i / 10.0), a), 1.0, 1e-15);
}

static void test_pose_interp(void **state)
{
    (void)state;
    ab_xform a[2] = {ab_xform_identity(), ab_xform_identity()};
    ab_xform b[2] = {ab_xform_identity(), ab_xform_identity()};
    a[0].t = ab_v3_make(1, 2, 3);
    b[0].t = ab_v3_make(3, 2, -1);
    b[0].s = ab_v3_make(2, 2, 2);
    b[1].r = ab_quat_axis_angle(ab_v3_make(1, 0, 0), AB_PI / 2);
    ab_xform out[2];
    ab_interp_pose(2, a, b, 0.25, out);
    assert_near(out[0].t.x, 1.5, 1e-15);
    assert_near(out[0].t.z, 2.0, 1e-15);
    assert_near(out[0].s.x, 1.25, 1e-15);
    assert_near(ab_quat_angle(out[1].r), AB_PI / 8, 1e-14);
    ab_interp_pose(2, a, b, 1.0, out);
    assert_memory_equal(out, b, sizeof b);
    ab_interp_pose(2, a, b, 0.0, out);
    assert_memory_equal(out, a, sizeof a);
    /* In place. */
    ab_interp_pose(2, a, b, 0.5, a);
    assert_near(a[0].t.x, 2.0, 1e-15);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_endpoints_exact),
        cmocka_unit_test(test_cosine_symmetric),
        cmocka_unit_test(test_linear),
        cmocka_unit_test(test_slerp_small_and_flipped),
        cmocka_unit_test(test_spring_normalised),
        cmocka_unit_test(test_spring_rejected),
        cmocka_unit_test(test_names),
        cmocka_unit_test(test_slerp_endpoints_and_norm),
        cmocka_unit_test(test_slerp_shortest_path),
        cmocka_unit_test(test_slerp_arc),
        cmocka_unit_test(test_slerp_nearly_equal),
        cmocka_unit_test(test_pose_interp),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
