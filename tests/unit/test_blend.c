/* Pose blending: weighted means, normalised weights, masks, override and
 * additive layers, tracks that keep a layer's arc from frame to frame,
 * validation, the factor helpers. */
#include "tests/unit/unit.h"

#include "core/blend.h"

#define NJ 4

static void make_pose(ab_xform *p, double k)
{
    for (int j = 0; j < NJ; j++) {
        p[j].t = ab_v3_make(k + j, 2.0 * k, -k);
        p[j].r = ab_quat_axis_angle(ab_v3_make(0, 0, 1), (k + j) * 0.1);
        p[j].s = ab_v3_make(1.0 + 0.1 * k, 1, 1);
    }
}

static void test_weighted_mean(void **state)
{
    (void)state;
    ab_xform a[NJ], b[NJ], c[NJ], out[NJ];
    make_pose(a, 0);
    make_pose(b, 3);
    make_pose(c, 6);
    const ab_xform *poses[3] = {a, b, c};
    double w[3] = {1, 2, 1};
    ab_blend_job job = {NJ, 3, poses, w, 0, NULL, NULL, out};
    ab_err err = {0};
    assert_true(ab_blend_run(&job, &err));
    for (int j = 0; j < NJ; j++) {
        /* (0 + 2*3 + 6) / 4 = 3 on the k axis */
        assert_near(out[j].t.x, 3.0 + j, 1e-13);
        assert_near(out[j].t.y, 6.0, 1e-13);
        assert_near(out[j].s.x, 1.3, 1e-13);
        /* Rotations about one axis: the weighted mean angle. */
        assert_near(ab_quat_angle(out[j].r), (3.0 + j) * 0.1, 1e-12);
        assert_near(sqrt(ab_quat_dot(out[j].r, out[j].r)), 1.0, 1e-15);
    }
    /* Weights are normalised: any common scale gives the same pose. */
    ab_xform out2[NJ];
    double w2[3] = {0.25, 0.5, 0.25};
    ab_blend_job job2 = {NJ, 3, poses, w2, 0, NULL, NULL, out2};
    assert_true(ab_blend_run(&job2, &err));
    for (int j = 0; j < NJ; j++) {
        assert_near(out2[j].t.x, out[j].t.x, 1e-14);
        assert_near(ab_quat_dot(out2[j].r, out[j].r), 1.0, 1e-14);
    }
    /* NULL weights: equal weights. */
    ab_blend_job job3 = {NJ, 3, poses, NULL, 0, NULL, NULL, out2};
    assert_true(ab_blend_run(&job3, &err));
    assert_near(out2[0].t.x, 3.0, 1e-13);
}

static void test_two_poses_is_slerp(void **state)
{
    (void)state;
    ab_xform a[NJ], b[NJ], out[NJ], ref[NJ];
    make_pose(a, 1);
    make_pose(b, 5);
    for (int j = 0; j < NJ; j++) /* a non-coaxial rotation */
        b[j].r = ab_quat_norm(ab_quat_mul(b[j].r, ab_quat_axis_angle(ab_v3_make(1, 0, 0), 1.0)));
    const ab_xform *poses[2] = {a, b};
    double w[2] = {0.7, 0.3};
    ab_blend_job job = {NJ, 2, poses, w, 0, NULL, NULL, out};
    assert_true(ab_blend_run(&job, NULL));
    ab_interp_pose(NJ, a, b, 0.3, ref);
    for (int j = 0; j < NJ; j++) {
        assert_near(out[j].t.x, ref[j].t.x, 1e-14);
        assert_near(ab_quat_dot(out[j].r, ref[j].r), 1.0, 1e-14);
    }
    /* One non-zero weight: that pose, bit for bit. */
    double only[2] = {0, 5};
    ab_blend_job job2 = {NJ, 2, poses, only, 0, NULL, NULL, out};
    assert_true(ab_blend_run(&job2, NULL));
    assert_memory_equal(out, b, sizeof b);
}

static void test_override_layer_mask(void **state)
{
    (void)state;
    ab_xform base[NJ], wave[NJ], out[NJ];
    make_pose(base, 1);
    make_pose(wave, 4);
    double mask[NJ] = {0, 1, 0, 1};
    const ab_xform *poses[1] = {base};
    ab_blend_layer layer = {wave, 1.0, AB_LAYER_OVERRIDE, mask};
    ab_blend_job job = {NJ, 1, poses, NULL, 1, &layer, NULL, out};
    assert_true(ab_blend_run(&job, NULL));
    /* Masked joints take the layer, the others keep the base exactly. */
    assert_memory_equal(&out[0], &base[0], sizeof out[0]);
    assert_memory_equal(&out[1], &wave[1], sizeof out[1]);
    assert_memory_equal(&out[2], &base[2], sizeof out[2]);
    assert_memory_equal(&out[3], &wave[3], sizeof out[3]);
    /* Half weight: half way, on masked joints only. */
    layer.weight = 0.5;
    assert_true(ab_blend_run(&job, NULL));
    assert_near(out[1].t.x, (base[1].t.x + wave[1].t.x) / 2, 1e-14);
    assert_memory_equal(&out[2], &base[2], sizeof out[2]);
    /* Fractional mask factors scale the weight. */
    double soft[NJ] = {0.5, 0.5, 0.5, 0.5};
    layer.weight = 1.0;
    layer.mask = soft;
    assert_true(ab_blend_run(&job, NULL));
    assert_near(out[0].t.x, (base[0].t.x + wave[0].t.x) / 2, 1e-14);
}

static void test_additive_layer(void **state)
{
    (void)state;
    ab_xform rest[NJ], base[NJ], layer_pose[NJ], out[NJ];
    for (int j = 0; j < NJ; j++) {
        rest[j] = ab_xform_identity();
        rest[j].t = ab_v3_make(0, 1, 0);
        rest[j].r = ab_quat_axis_angle(ab_v3_make(0, 1, 0), 0.4);
    }
    make_pose(base, 2);
    /* The layer = rest with an extra 30 deg about X (in the joint's frame)
     * and a translation of +0.5 in x. */
    ab_quat extra = ab_quat_axis_angle(ab_v3_make(1, 0, 0), AB_PI / 6);
    for (int j = 0; j < NJ; j++) {
        layer_pose[j] = rest[j];
        layer_pose[j].r = ab_quat_mul(rest[j].r, extra);
        layer_pose[j].t.x += 0.5;
    }
    double mask[NJ] = {1, 1, 0, 1};
    const ab_xform *poses[1] = {base};
    ab_blend_layer layer = {layer_pose, 1.0, AB_LAYER_ADDITIVE, mask};
    ab_blend_job job = {NJ, 1, poses, NULL, 1, &layer, rest, out};
    assert_true(ab_blend_run(&job, NULL));
    for (int j = 0; j < NJ; j++) {
        if (mask[j] == 0) {
            assert_memory_equal(&out[j], &base[j], sizeof out[j]);
            continue;
        }
        ab_quat want = ab_quat_mul(base[j].r, extra);
        assert_near(fabs(ab_quat_dot(out[j].r, want)), 1.0, 1e-14);
        assert_near(out[j].t.x, base[j].t.x + 0.5, 1e-14);
        assert_near(out[j].t.y, base[j].t.y, 1e-14);
    }
    /* Weight 0.5: half the difference. */
    layer.weight = 0.5;
    assert_true(ab_blend_run(&job, NULL));
    ab_quat half = ab_quat_mul(base[0].r, ab_quat_axis_angle(ab_v3_make(1, 0, 0), AB_PI / 12));
    assert_near(fabs(ab_quat_dot(out[0].r, half)), 1.0, 1e-14);
    /* A layer equal to the rest pose adds nothing. */
    layer.weight = 1.0;
    layer.pose = rest;
    assert_true(ab_blend_run(&job, NULL));
    for (int j = 0; j < NJ; j++) {
        assert_near(fabs(ab_quat_dot(out[j].r, base[j].r)), 1.0, 1e-15);
        assert_near(out[j].t.x, base[j].t.x, 1e-15);
    }
}

static bool same_rotation(ab_quat a, ab_quat b, double tol)
{
    return fabs(1.0 - fabs(ab_quat_dot(a, b))) <= tol;
}

/* A base joint turning about Z by phi(step): 0 to 250 degrees and back in
 * 1 degree steps, so it passes the opposite of a layer at identity twice. */
#define SWING_STEPS 501
static double swing_deg(int step) { return step <= 250 ? step : 500 - step; }

/* A layer of weight k over that base, frame after frame. With a track the
 * blend keeps its arc: rot((1 - k) phi) all the way, continuous through 180
 * degrees; the shortest path swaps to rot(phi + k (360 - phi)) past 180 (a
 * 72 degree jump for k = 0.8). Where the arc kept is the shorter, the bits
 * are the shortest path's. */
static void test_override_track_continuous(void **state)
{
    (void)state;
    ab_v3 z = ab_v3_make(0, 0, 1);
    ab_xform layer_pose = ab_xform_identity();
    layer_pose.t = ab_v3_make(1, 0, 0);
    const double k = 0.8;
    ab_blend_layer layer = {&layer_pose, k, AB_LAYER_OVERRIDE, NULL};
    ab_quat track = {0, 0, 0, 0}, last = ab_quat_identity();
    int jumps = 0;
    for (int step = 0; step < SWING_STEPS; step++) {
        double phi = swing_deg(step) * AB_DEG2RAD;
        ab_xform tracked = ab_xform_identity();
        tracked.r = ab_quat_axis_angle(z, phi);
        /* The timeline hands a pose over as q or -q: the track must see
         * through the sign. */
        if (step % 3 == 1)
            tracked.r = (ab_quat){-tracked.r.x, -tracked.r.y, -tracked.r.z, -tracked.r.w};
        ab_xform plain = tracked, shortest = ab_interp_xform(tracked, layer_pose, k);
        ab_blend_apply_layer(1, &tracked, &layer, NULL, &track);
        ab_blend_apply_layer(1, &plain, &layer, NULL, NULL);
        assert_memory_equal(&plain, &shortest, sizeof plain);
        if (!same_rotation(tracked.r, ab_quat_axis_angle(z, (1.0 - k) * phi), 1e-13))
            fail_msg("step %d (phi %g deg): the tracked blend left its arc", step, swing_deg(step));
        assert_near(tracked.t.x, k, 1e-15);
        if (swing_deg(step) < 180.0) {
            assert_memory_equal(&tracked, &plain, sizeof tracked);
        } else if (swing_deg(step) > 180.0) {
            double want = phi + k * (2.0 * AB_PI - phi);
            assert_true(same_rotation(plain.r, ab_quat_axis_angle(z, want), 1e-13));
        }
        if (step > 0 && !same_rotation(plain.r, last, 1e-2))
            jumps++;
        last = plain.r;
    }
    /* Without a track: one jump on the way out and one on the way back. */
    assert_int_equal(jumps, 2);
}

/* Past AB_BLEND_TRACK_MAX_TURN the kept arc would near a full turn (and
 * spin about an undefined axis at 360): a base turning steadily away takes
 * the shorter arc from there on, the shortest path's bits again. */
static void test_override_track_limit(void **state)
{
    (void)state;
    ab_v3 z = ab_v3_make(0, 0, 1);
    ab_xform layer_pose = ab_xform_identity();
    ab_blend_layer layer = {&layer_pose, 0.5, AB_LAYER_OVERRIDE, NULL};
    ab_quat track = {0, 0, 0, 0};
    double limit_deg = AB_BLEND_TRACK_MAX_TURN / AB_DEG2RAD;
    for (int deg = 0; deg < 360; deg++) {
        ab_xform tracked = ab_xform_identity();
        tracked.r = ab_quat_axis_angle(z, deg * AB_DEG2RAD);
        ab_xform plain = tracked;
        ab_blend_apply_layer(1, &tracked, &layer, NULL, &track);
        ab_blend_apply_layer(1, &plain, &layer, NULL, NULL);
        if (deg < 180 || deg > limit_deg)
            assert_memory_equal(&tracked, &plain, sizeof tracked);
        else if (deg > 180)
            assert_true(same_rotation(tracked.r, ab_quat_axis_angle(z, 0.5 * deg * AB_DEG2RAD),
                                      1e-13));
    }
}

/* An additive layer's turn is from the rest pose to the layer: a layer
 * swinging past the opposite of the rest pose keeps its arc too, and a
 * weight of 1 gives the same bits with or without a track. */
static void test_additive_track(void **state)
{
    (void)state;
    ab_v3 x = ab_v3_make(1, 0, 0);
    ab_xform rest = ab_xform_identity();
    ab_xform base_pose = ab_xform_identity();
    base_pose.r = ab_quat_axis_angle(ab_v3_make(0, 1, 0), 0.3);
    const double k = 0.6;
    ab_quat track = {0, 0, 0, 0}, track1 = {0, 0, 0, 0};
    for (int step = 0; step < SWING_STEPS; step++) {
        double psi = swing_deg(step) * AB_DEG2RAD;
        ab_xform layer_pose = ab_xform_identity();
        layer_pose.r = ab_quat_axis_angle(x, psi);
        ab_blend_layer layer = {&layer_pose, k, AB_LAYER_ADDITIVE, NULL};
        ab_xform tracked = base_pose, plain = base_pose;
        ab_blend_apply_layer(1, &tracked, &layer, &rest, &track);
        ab_blend_apply_layer(1, &plain, &layer, &rest, NULL);
        ab_quat delta = ab_quat_norm(ab_quat_mul(ab_quat_conj(rest.r), layer_pose.r));
        ab_quat shortest = ab_interp_slerp(ab_quat_identity(), delta, k);
        shortest = ab_quat_norm(ab_quat_mul(base_pose.r, shortest));
        assert_memory_equal(&plain.r, &shortest, sizeof shortest);
        ab_quat want = ab_quat_mul(base_pose.r, ab_quat_axis_angle(x, k * psi));
        if (!same_rotation(tracked.r, want, 1e-13))
            fail_msg("step %d (psi %g deg): the tracked blend left its arc", step, swing_deg(step));
        if (swing_deg(step) < 180.0)
            assert_memory_equal(&tracked, &plain, sizeof tracked);
        else if (swing_deg(step) > 180.0)
            assert_false(same_rotation(plain.r, want, 1e-3));
        layer.weight = 1.0;
        tracked = plain = base_pose;
        ab_blend_apply_layer(1, &tracked, &layer, &rest, &track1);
        ab_blend_apply_layer(1, &plain, &layer, &rest, NULL);
        assert_memory_equal(&tracked, &plain, sizeof tracked);
    }
}

static void test_validation(void **state)
{
    (void)state;
    ab_xform a[NJ], out[NJ];
    make_pose(a, 1);
    const ab_xform *poses[2] = {a, a};
    ab_err err;
    struct {
        double w0, w1;
    } bad_w[] = {{-1, 2}, {0, 0}, {NAN, 1}, {INFINITY, 1}};
    for (size_t i = 0; i < sizeof bad_w / sizeof bad_w[0]; i++) {
        double w[2] = {bad_w[i].w0, bad_w[i].w1};
        ab_blend_job job = {NJ, 2, poses, w, 0, NULL, NULL, out};
        memset(&err, 0, sizeof err);
        assert_false(ab_blend_run(&job, &err));
        assert_int_equal(err.code, AB_E_RANGE);
    }
    ab_blend_job none = {NJ, 0, poses, NULL, 0, NULL, NULL, out};
    memset(&err, 0, sizeof err);
    assert_false(ab_blend_validate(&none, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    double mask[NJ] = {0, 2, 0, 0};
    ab_blend_layer ly = {a, 0.5, AB_LAYER_OVERRIDE, mask};
    ab_blend_job job = {NJ, 1, poses, NULL, 1, &ly, NULL, out};
    memset(&err, 0, sizeof err);
    assert_false(ab_blend_validate(&job, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ly.mask = NULL;
    ly.weight = 1.5;
    memset(&err, 0, sizeof err);
    assert_false(ab_blend_validate(&job, &err));
    assert_int_equal(err.code, AB_E_RANGE);
    ly.weight = 1.0;
    ly.mode = AB_LAYER_ADDITIVE; /* needs the rest pose */
    memset(&err, 0, sizeof err);
    assert_false(ab_blend_validate(&job, &err));
    assert_int_equal(err.code, AB_E_USAGE);
    job.rest = a;
    assert_true(ab_blend_validate(&job, NULL));
}

static void test_factor_and_pair(void **state)
{
    (void)state;
    /* The walk/run blend of the reference: 7.5 to 7.5 * 2.75 units/s. */
    double lo = 7.5, hi = 7.5 * 2.75;
    assert_true(ab_blend_factor(3.0, lo, hi) == 0.0);
    assert_true(ab_blend_factor(lo, lo, hi) == 0.0);
    assert_true(ab_blend_factor(hi, lo, hi) == 1.0);
    assert_true(ab_blend_factor(100.0, lo, hi) == 1.0);
    assert_near(ab_blend_factor((lo + hi) / 2, lo, hi), 0.5, 1e-15);
    assert_true(ab_blend_factor(NAN, lo, hi) == 0.0);
    /* A degenerate range is a step at lo, never a division by zero. */
    assert_true(ab_blend_factor(1.0, 2.0, 2.0) == 0.0);
    assert_true(ab_blend_factor(2.0, 2.0, 2.0) == 1.0);

    ab_xform a[NJ], b[NJ], out[NJ];
    make_pose(a, 0);
    make_pose(b, 4);
    ab_ease cos_e = ab_ease_default();
    ab_blend_pair(NJ, a, b, 0.25, &cos_e, out);
    double f = 0.5 * (1 - cos(AB_PI * 0.25));
    assert_near(out[0].t.x, 4 * f, 1e-14);
    ab_blend_pair(NJ, a, b, 0.25, NULL, out);
    assert_near(out[0].t.x, 1.0, 1e-14);
    ab_blend_pair(NJ, a, b, 7.0, NULL, out); /* clamped */
    assert_memory_equal(out, b, sizeof b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_weighted_mean),
        cmocka_unit_test(test_two_poses_is_slerp),
        cmocka_unit_test(test_override_layer_mask),
        cmocka_unit_test(test_additive_layer),
        cmocka_unit_test(test_override_track_continuous),
        cmocka_unit_test(test_override_track_limit),
        cmocka_unit_test(test_additive_track),
        cmocka_unit_test(test_validation),
        cmocka_unit_test(test_factor_and_pair),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
