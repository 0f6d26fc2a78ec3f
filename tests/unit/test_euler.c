/* Euler <-> quaternion for all six orders: round trips, hints, gimbal lock. */
#include "tests/unit/unit.h"

#include "core/euler.h"

static double quat_dist(ab_quat a, ab_quat b)
{
    /* q and -q are the same rotation */
    double d = fabs(ab_quat_dot(a, b));
    return 1.0 - (d > 1.0 ? 1.0 : d);
}

static void test_round_trip_all_orders(void **state)
{
    (void)state;
    uint64_t rng = 0x9E3779B97F4A7C15ull;
    for (int o = 0; o < AB_ORDER_COUNT; o++) {
        for (int n = 0; n < 20000; n++) {
            double deg[3] = {unit_rng_uniform(&rng, -180, 180), unit_rng_uniform(&rng, -90, 90),
                             unit_rng_uniform(&rng, -180, 180)};
            ab_quat q = ab_euler_to_quat((ab_order)o, deg);
            double back[3];
            ab_quat_to_euler((ab_order)o, q, NULL, back);
            ab_quat q2 = ab_euler_to_quat((ab_order)o, back);
            assert_true(quat_dist(q, q2) < 1e-13);
            if (fabs(deg[1]) < 89.0) /* away from gimbal lock the angles come back */
                for (int k = 0; k < 3; k++)
                    assert_near(back[k], deg[k], 1e-7);
        }
    }
}

static void test_order_matches_matrix_product(void **state)
{
    (void)state;
    /* ZYX: Rz(a) * Ry(b) * Rx(c). Rotating X by Rz(90) alone gives Y. */
    double deg[3] = {90, 0, 0};
    ab_quat q = ab_euler_to_quat(AB_ORDER_ZYX, deg);
    ab_v3 v = ab_quat_rotate(q, ab_v3_make(1, 0, 0));
    assert_near(v.x, 0, 1e-12);
    assert_near(v.y, 1, 1e-12);
    /* XYZ with (0, 90, 90): Ry(90) * Rz(90) applied to X: Rz takes X to Y, Ry keeps Y. */
    double d2[3] = {0, 90, 90};
    v = ab_quat_rotate(ab_euler_to_quat(AB_ORDER_XYZ, d2), ab_v3_make(1, 0, 0));
    assert_near(v.y, 1, 1e-12);
}

static void test_hint_keeps_curves_continuous(void **state)
{
    (void)state;
    uint64_t rng = 12345;
    for (int o = 0; o < AB_ORDER_COUNT; o++) {
        for (int n = 0; n < 5000; n++) {
            /* Angles well outside the principal range, as long clips drift. */
            double deg[3] = {unit_rng_uniform(&rng, -500, 500), unit_rng_uniform(&rng, -300, 300),
                             unit_rng_uniform(&rng, -500, 500)};
            ab_quat q = ab_euler_to_quat((ab_order)o, deg);
            double hint[3] = {deg[0] + 0.5, deg[1] - 0.5, deg[2] + 0.25};
            double back[3];
            ab_quat_to_euler((ab_order)o, q, hint, back);
            assert_true(quat_dist(q, ab_euler_to_quat((ab_order)o, back)) < 1e-12);
            double cb = cos(deg[1] * AB_DEG2RAD);
            if (fabs(cb) > 0.02)
                for (int k = 0; k < 3; k++)
                    assert_near(back[k], deg[k], 1e-6);
        }
    }
}

static void test_gimbal_lock(void **state)
{
    (void)state;
    for (int o = 0; o < AB_ORDER_COUNT; o++) {
        for (int sign = -1; sign <= 1; sign += 2) {
            double deg[3] = {30, 90.0 * sign, 20};
            ab_quat q = ab_euler_to_quat((ab_order)o, deg);
            double back[3];
            ab_quat_to_euler((ab_order)o, q, NULL, back);
            assert_true(quat_dist(q, ab_euler_to_quat((ab_order)o, back)) < 1e-12);
            assert_near(back[2], 0.0, 1e-12);
            double hint[3] = {0, 90.0 * sign, 20};
            ab_quat_to_euler((ab_order)o, q, hint, back);
            assert_true(quat_dist(q, ab_euler_to_quat((ab_order)o, back)) < 1e-12);
            assert_near(back[2], 20.0, 1e-9);
        }
    }
}

static void test_nearest_equivalent(void **state)
{
    (void)state;
    /* Already nearest: the same bits back. */
    double deg[3] = {154.211, -36.9996, -111.2397}, out[3];
    double close[3] = {154.25189, -36.95883, -111.264214};
    ab_euler_nearest(deg, close, out);
    assert_memory_equal(out, deg, sizeof deg);
    /* The other branch, as a recomputed neighbour frame would have it. */
    double other[3] = {-25.832452, -142.957257, 68.786511};
    ab_euler_nearest(deg, other, out);
    assert_near(out[0], 154.211 - 180, 1e-12);
    assert_near(out[1], 180 + 36.9996 - 360, 1e-12);
    assert_near(out[2], -111.2397 + 180, 1e-12);
    /* Multiples of 360 follow the hint; the rotation never changes. */
    uint64_t rng = 77;
    for (int o = 0; o < AB_ORDER_COUNT; o++) {
        for (int n = 0; n < 2000; n++) {
            double d[3], h[3];
            for (int k = 0; k < 3; k++) {
                d[k] = unit_rng_uniform(&rng, -400, 400);
                h[k] = unit_rng_uniform(&rng, -700, 700);
            }
            ab_euler_nearest(d, h, out);
            ab_quat q = ab_euler_to_quat((ab_order)o, d);
            assert_true(quat_dist(q, ab_euler_to_quat((ab_order)o, out)) < 1e-12);
            for (int k = 0; k < 3; k++)
                assert_true(fabs(out[k] - h[k]) <= 180 + 1e-9);
        }
    }
}

static void test_order_names(void **state)
{
    (void)state;
    ab_order o;
    assert_true(ab_order_parse("zxy", &o));
    assert_int_equal(o, AB_ORDER_ZXY);
    assert_false(ab_order_parse("ZZY", &o));
    assert_false(ab_order_parse("XY", &o));
    assert_string_equal(ab_order_name(AB_ORDER_YZX), "YZX");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip_all_orders),
        cmocka_unit_test(test_order_matches_matrix_product),
        cmocka_unit_test(test_hint_keeps_curves_continuous),
        cmocka_unit_test(test_gimbal_lock),
        cmocka_unit_test(test_nearest_equivalent),
        cmocka_unit_test(test_order_names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
