/* The timeline's rules one by one: the stand fallback, cancel with a
 * snapshot, append after a non-cancelable action, replaying an action, zero
 * durations, exact arrival, determinism, bounded memory over 10^6 steps. */
#include "tests/unit/unit.h"

#include "core/arena.h"
#include "core/timeline.h"

#define NJ 3

/* Pose k: joint translations (k, j, 0), rotations k * 10 deg about Z. */
static ab_xform poses[8][NJ];
static ab_key stand_keys[1], walk_keys[2], jump_keys[2], zero_keys[2], loop_keys[2];
static ab_action stand, walk, jump, zero, loop;

enum { P_STAND, P_A, P_B, P_C, P_D, P_E, P_F, P_G };

static void make_poses(void)
{
    for (int k = 0; k < 8; k++)
        for (int j = 0; j < NJ; j++) {
            poses[k][j].t = ab_v3_make(k, j, 0);
            poses[k][j].r = ab_quat_axis_angle(ab_v3_make(0, 0, 1), k * 10.0 * AB_DEG2RAD);
            poses[k][j].s = ab_v3_make(1, 1, 1);
        }
}

static ab_key key(int pose, double time, ab_ease_kind kind)
{
    ab_key k;
    memset(&k, 0, sizeof k);
    k.pose = poses[pose];
    k.time = time;
    ab_ease_make(kind, AB_EASE_SPRING_DECAY, AB_EASE_SPRING_FREQUENCY, &k.ease, NULL);
    return k;
}

static ab_action action(const char *name, bool cancelable, double blend_in, ab_key *keys, int n)
{
    ab_action a;
    memset(&a, 0, sizeof a);
    a.name = name;
    a.cancelable = cancelable;
    a.blend_in = blend_in;
    ab_ease_make(AB_EASE_LINEAR, 1, 8, &a.blend_ease, NULL);
    a.keys = keys;
    a.nkeys = n;
    return a;
}

static int setup(void **state)
{
    (void)state;
    make_poses();
    stand_keys[0] = key(P_STAND, 0.2, AB_EASE_LINEAR);
    stand = action("stand", true, 0.3, stand_keys, 1);
    walk_keys[0] = key(P_A, 0.35, AB_EASE_LINEAR);
    walk_keys[1] = key(P_B, 0.35, AB_EASE_LINEAR);
    walk = action("walk", true, 0.2, walk_keys, 2);
    jump_keys[0] = key(P_C, 0.1, AB_EASE_LINEAR);
    jump_keys[1] = key(P_D, 0.1, AB_EASE_LINEAR);
    jump = action("jump", false, 0.05, jump_keys, 2);
    zero_keys[0] = key(P_E, 0.0, AB_EASE_LINEAR);
    zero_keys[1] = key(P_F, 0.5, AB_EASE_LINEAR);
    zero = action("zero", true, 0.0, zero_keys, 2);
    loop_keys[0] = key(P_F, 0.25, AB_EASE_COSINE);
    loop_keys[1] = key(P_G, 0.25, AB_EASE_COSINE);
    loop = action("loop", true, 0.1, loop_keys, 2);
    return 0;
}

static bool is_pose(const ab_timeline *tl, int pose)
{
    ab_xform out[NJ];
    ab_timeline_sample(tl, out);
    return memcmp(out, poses[pose], sizeof out) == 0;
}

static double sample_x(const ab_timeline *tl)
{
    ab_xform out[NJ];
    ab_timeline_sample(tl, out);
    return out[0].t.x;
}

static void test_starts_on_fallback(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, &stand, NULL));
    assert_true(is_pose(&tl, P_STAND));
    ab_tl_status st;
    ab_timeline_status(&tl, &st);
    assert_null(st.to); /* holding: a one-key stand only repeats itself */
    assert_ptr_equal(st.from->action, &stand);
    ab_timeline_advance(&tl, 10.0);
    assert_true(is_pose(&tl, P_STAND));
    ab_timeline_free(&tl);
}

static void test_no_fallback(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, NULL, NULL));
    ab_xform out[NJ];
    ab_timeline_sample(&tl, out);
    assert_true(out[1].t.x == 0.0 && out[1].r.w == 1.0); /* identity */
    /* Nothing to snapshot: the first key comes straight in. */
    assert_true(ab_timeline_play(&tl, &walk, NULL));
    assert_true(is_pose(&tl, P_A));
    ab_timeline_advance(&tl, 0.35);
    assert_true(is_pose(&tl, P_B));
    /* The last entry holds without a fallback. */
    ab_timeline_advance(&tl, 5.0);
    assert_true(is_pose(&tl, P_B));
    ab_timeline_free(&tl);
}

static void test_cancel_snapshots_current_pose(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, &stand, NULL));
    assert_true(ab_timeline_play(&tl, &walk, NULL));
    /* snapshot (stand, x 0) -> A (x 1) over 0.2 s, linear */
    ab_timeline_advance(&tl, 0.1);
    assert_near(sample_x(&tl), 0.5, 1e-12);
    ab_timeline_advance(&tl, 0.1);
    assert_true(is_pose(&tl, P_A));
    ab_timeline_advance(&tl, 0.175); /* half way A -> B */
    ab_xform before[NJ], after[NJ];
    ab_timeline_sample(&tl, before);
    assert_near(before[0].t.x, 1.5, 1e-12);
    /* Everything queued is cancelable: a snapshot of this pose, then stand. */
    assert_true(ab_timeline_play(&tl, &stand, NULL));
    ab_timeline_sample(&tl, after);
    assert_memory_equal(before, after, sizeof before);
    ab_tl_status st;
    ab_timeline_status(&tl, &st);
    assert_int_equal(st.from->key, -1);
    assert_ptr_equal(st.to->pose, poses[P_STAND]);
    assert_int_equal(st.queued, 2);
    ab_timeline_advance(&tl, 0.15); /* stand's blend in is 0.3 s */
    assert_near(sample_x(&tl), 0.75, 1e-12);
    ab_timeline_advance(&tl, 0.15);
    assert_true(is_pose(&tl, P_STAND));
    ab_timeline_free(&tl);
}

static void test_append_after_non_cancelable(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, &stand, NULL));
    assert_true(ab_timeline_play(&tl, &jump, NULL));
    ab_timeline_advance(&tl, 0.05);
    assert_true(is_pose(&tl, P_C));
    ab_timeline_advance(&tl, 0.05); /* half way C -> D */
    assert_near(sample_x(&tl), 3.5, 1e-12);
    /* D (not cancelable) is still to come: walk goes after it, no snapshot. */
    assert_true(ab_timeline_play(&tl, &walk, NULL));
    assert_near(sample_x(&tl), 3.5, 1e-12);
    ab_tl_status st;
    ab_timeline_status(&tl, &st);
    assert_int_equal(st.queued, 4); /* C D A B */
    assert_ptr_equal(st.from->pose, poses[P_C]);
    ab_timeline_advance(&tl, 0.05);
    assert_true(is_pose(&tl, P_D));
    /* D blends into A with D's own time (0.1 s). */
    ab_timeline_advance(&tl, 0.05);
    assert_near(sample_x(&tl), 2.5, 1e-12);
    ab_timeline_advance(&tl, 0.05);
    assert_true(is_pose(&tl, P_A));
    ab_timeline_advance(&tl, 0.35);
    assert_true(is_pose(&tl, P_B));
    ab_timeline_free(&tl);
}

static void test_play_drops_cancelables_after_last_non_cancelable(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, &stand, NULL));
    assert_true(ab_timeline_play(&tl, &jump, NULL));
    assert_true(ab_timeline_play(&tl, &walk, NULL)); /* snap C D A B */
    assert_true(ab_timeline_play(&tl, &stand, NULL)); /* A B dropped: snap C D S */
    ab_tl_status st;
    ab_timeline_status(&tl, &st);
    assert_int_equal(st.queued, 4);
    ab_timeline_advance(&tl, 0.05 + 0.1 + 0.1);
    assert_true(is_pose(&tl, P_STAND));
    ab_timeline_free(&tl);
}

static void test_non_cancelable_over_when_last_key_reached(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, &stand, NULL));
    assert_true(ab_timeline_play(&tl, &jump, NULL));
    ab_timeline_advance(&tl, 0.15); /* D reached; blending D -> stand */
    assert_true(is_pose(&tl, P_D));
    ab_timeline_advance(&tl, 0.05);
    ab_xform before[NJ], after[NJ];
    ab_timeline_sample(&tl, before);
    assert_near(before[0].t.x, 2.0, 1e-12); /* half way D (4) -> stand (0) */
    /* Only cancelable entries are upcoming: walk cancels with a snapshot. */
    assert_true(ab_timeline_play(&tl, &walk, NULL));
    ab_timeline_sample(&tl, after);
    assert_memory_equal(before, after, sizeof before);
    ab_timeline_advance(&tl, 0.2);
    assert_true(is_pose(&tl, P_A));
    ab_timeline_free(&tl);
}

static void test_replay_same_action(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, &stand, NULL));
    assert_true(ab_timeline_play(&tl, &walk, NULL));
    ab_timeline_advance(&tl, 0.3);
    double x = sample_x(&tl);
    assert_true(ab_timeline_play(&tl, &walk, NULL));
    assert_near(sample_x(&tl), x, 0.0);
    ab_tl_status st;
    ab_timeline_status(&tl, &st);
    assert_int_equal(st.queued, 3); /* snapshot A B: walk starts over */
    ab_timeline_advance(&tl, 0.2);
    assert_true(is_pose(&tl, P_A));
    /* Replaying many times keeps the queue at one action. */
    for (int i = 0; i < 100; i++) {
        assert_true(ab_timeline_play(&tl, &walk, NULL));
        ab_timeline_advance(&tl, 0.01);
    }
    ab_timeline_status(&tl, &st);
    assert_int_equal(st.queued, 3);
    assert_true(tl.cap <= 16);
    ab_timeline_free(&tl);
}

static void test_zero_durations_pass_through(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, &stand, NULL));
    /* blend_in 0 and a first key of time 0: both passed in the same step. */
    assert_true(ab_timeline_play(&tl, &zero, NULL));
    assert_true(is_pose(&tl, P_F));
    ab_tl_status st;
    ab_timeline_status(&tl, &st);
    assert_ptr_equal(st.from->pose, poses[P_F]);
    assert_ptr_equal(st.to->pose, poses[P_STAND]); /* then the fallback */
    ab_timeline_advance(&tl, 0.25);
    assert_near(sample_x(&tl), 3.0, 1e-12);
    /* Keys of zero time inside an advance are crossed too. */
    ab_key z[3] = {key(P_A, 0.0, AB_EASE_LINEAR), key(P_B, 0.0, AB_EASE_LINEAR),
                   key(P_C, 0.1, AB_EASE_LINEAR)};
    ab_action zz = action("zz", true, 0.1, z, 3);
    assert_true(ab_timeline_play(&tl, &zz, NULL));
    ab_timeline_advance(&tl, 0.1);
    assert_true(is_pose(&tl, P_C));
    ab_timeline_free(&tl);
}

static void test_exact_arrival_on_fixed_steps(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, &stand, NULL));
    assert_true(ab_timeline_play(&tl, &walk, NULL));
    /* 60 fps steps accumulate rounding: 0.2 s = 12 steps, A; 0.55 s = 33,
     * B; 0.9 s = 54, stand; held after. */
    for (int k = 1; k <= 120; k++) {
        ab_timeline_advance(&tl, 1.0 / 60.0);
        if (k == 12)
            assert_true(is_pose(&tl, P_A));
        else if (k == 33)
            assert_true(is_pose(&tl, P_B));
        else if (k >= 54)
            assert_true(is_pose(&tl, P_STAND));
        else
            assert_false(is_pose(&tl, P_A) || is_pose(&tl, P_B));
    }
    /* A spring arrives exactly too (its curve is 1 at the end). */
    ab_key sk[1] = {key(P_G, 0.3, AB_EASE_SPRING)};
    ab_action spring = action("spring", true, 0.3, sk, 1);
    ab_ease_make(AB_EASE_SPRING, 1, 8, &spring.blend_ease, NULL);
    assert_true(ab_timeline_play(&tl, &spring, NULL));
    for (int k = 1; k <= 18; k++)
        ab_timeline_advance(&tl, 1.0 / 60.0);
    assert_true(is_pose(&tl, P_G));
    ab_timeline_free(&tl);
}

static void test_fallback_loops_when_it_moves(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, &loop, NULL));
    assert_true(is_pose(&tl, P_F));
    ab_timeline_advance(&tl, 0.25);
    assert_true(is_pose(&tl, P_G));
    ab_timeline_advance(&tl, 0.25); /* G -> F again: it loops */
    assert_true(is_pose(&tl, P_F));
    ab_timeline_advance(&tl, 0.125);
    assert_near(sample_x(&tl), 6.5, 1e-12);
    ab_timeline_free(&tl);
}

static void test_deterministic(void **state)
{
    (void)state;
    ab_timeline a, b;
    assert_true(ab_timeline_init(&a, NJ, &stand, NULL));
    assert_true(ab_timeline_init(&b, NJ, &stand, NULL));
    const ab_action *script[] = {&walk, &jump, &walk, &zero, &stand, &jump, &jump};
    for (int k = 0; k < 600; k++) {
        if (k % 37 == 0) {
            const ab_action *act = script[(k / 37) % 7];
            assert_true(ab_timeline_play(&a, act, NULL));
            assert_true(ab_timeline_play(&b, act, NULL));
        }
        ab_timeline_advance(&a, 1.0 / 60.0);
        ab_timeline_advance(&b, 1.0 / 60.0);
        ab_xform pa[NJ], pb[NJ];
        ab_timeline_sample(&a, pa);
        ab_timeline_sample(&b, pb);
        assert_memory_equal(pa, pb, sizeof pa);
        for (int j = 0; j < NJ; j++)
            assert_true(ab_v3_finite(pa[j].t) && isfinite(pa[j].r.w));
    }
    ab_timeline_free(&a);
    ab_timeline_free(&b);
}

static void test_million_steps_bounded_memory(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, &loop, NULL));
    size_t cap = tl.cap;
    ab_mem_fail_after(-1); /* resets the allocation count */
    ab_xform out[NJ];
    double sum = 0;
    for (long k = 0; k < 1000000; k++) {
        if (k % 1000 == 0)
            assert_true(ab_timeline_play(&tl, k % 3000 == 0 ? &jump : &walk, NULL));
        ab_timeline_advance(&tl, 1.0 / 60.0);
        ab_timeline_sample(&tl, out);
        sum += out[0].t.x;
    }
    assert_int_equal(ab_mem_count(), 0); /* no allocation in 10^6 steps */
    assert_int_equal(tl.cap, cap);
    assert_true(tl.count <= 4);
    assert_true(isfinite(sum));
    ab_timeline_free(&tl);
}

static void test_failures_leave_timeline_usable(void **state)
{
    (void)state;
    ab_timeline tl;
    ab_err err;
    memset(&err, 0, sizeof err);
    ab_mem_fail_after(0);
    assert_false(ab_timeline_init(&tl, NJ, &stand, &err));
    ab_mem_fail_after(-1);
    assert_int_equal(err.code, AB_E_NOMEM);
    assert_true(ab_timeline_init(&tl, NJ, &stand, NULL));
    assert_true(ab_timeline_play(&tl, &walk, NULL));
    ab_timeline_advance(&tl, 0.1);
    ab_xform before[NJ], after[NJ];
    ab_timeline_sample(&tl, before);
    /* An action too long for the queue's capacity needs memory. */
    ab_key many[40];
    for (int i = 0; i < 40; i++)
        many[i] = key(i % 8, 0.1, AB_EASE_LINEAR);
    ab_action big = action("big", true, 0.1, many, 40);
    memset(&err, 0, sizeof err);
    ab_mem_fail_after(0);
    assert_false(ab_timeline_play(&tl, &big, &err));
    ab_mem_fail_after(-1);
    assert_int_equal(err.code, AB_E_NOMEM);
    ab_timeline_sample(&tl, after);
    assert_memory_equal(before, after, sizeof before);
    ab_timeline_advance(&tl, 0.1);
    assert_true(is_pose(&tl, P_A));
    assert_true(ab_timeline_play(&tl, &big, NULL));
    ab_timeline_free(&tl);
}

static void test_invalid_actions(void **state)
{
    (void)state;
    ab_timeline tl;
    assert_true(ab_timeline_init(&tl, NJ, &stand, NULL));
    ab_err err;
    ab_action empty = action("empty", true, 0.1, walk_keys, 0);
    memset(&err, 0, sizeof err);
    assert_false(ab_timeline_play(&tl, &empty, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_key neg[1] = {key(P_A, -0.1, AB_EASE_LINEAR)};
    ab_action bad = action("bad", true, 0.1, neg, 1);
    memset(&err, 0, sizeof err);
    assert_false(ab_timeline_play(&tl, &bad, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ab_action nan_in = action("nan", true, NAN, walk_keys, 2);
    memset(&err, 0, sizeof err);
    assert_false(ab_timeline_play(&tl, &nan_in, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    /* Nothing changed. */
    assert_true(is_pose(&tl, P_STAND));
    ab_timeline_free(&tl);
    memset(&err, 0, sizeof err);
    assert_false(ab_timeline_init(&tl, 0, NULL, &err));
    assert_int_equal(err.code, AB_E_RANGE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_starts_on_fallback),
        cmocka_unit_test(test_no_fallback),
        cmocka_unit_test(test_cancel_snapshots_current_pose),
        cmocka_unit_test(test_append_after_non_cancelable),
        cmocka_unit_test(test_play_drops_cancelables_after_last_non_cancelable),
        cmocka_unit_test(test_non_cancelable_over_when_last_key_reached),
        cmocka_unit_test(test_replay_same_action),
        cmocka_unit_test(test_zero_durations_pass_through),
        cmocka_unit_test(test_exact_arrival_on_fixed_steps),
        cmocka_unit_test(test_fallback_loops_when_it_moves),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_million_steps_bounded_memory),
        cmocka_unit_test(test_failures_leave_timeline_usable),
        cmocka_unit_test(test_invalid_actions),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
