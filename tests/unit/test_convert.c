/* Clip re-encoding (core/convert), up-axis rotation (core/axes), world
 * positions (core/worldpos) and position differences (core/posdiff) on
 * small clips built in memory. */
#include "tests/unit/unit.h"

#include "core/axes.h"
#include "core/bvh.h"
#include "core/convert.h"
#include "core/posdiff.h"
#include "core/worldpos.h"

enum { NJ = 6, NF = 9 };

/* Hips (6: positions + ZYX), Chest (3: ZXY), Arm (2 rotations: X Z), Hand
 * (6, positions interleaved with YZX rotations), Hand.End, and Tail without
 * channels under the root. Non-root position channels are constant unless
 * hand_pos_varies. */
static void make_clip(ab_arena *a, ab_clip *c, uint64_t seed, bool hand_pos_varies)
{
    static const struct {
        const char *name;
        int parent;
        double off[3];
        int nchan;
        uint8_t chan[6];
        int end;
    } spec[NJ] = {
        {"Hips", -1, {0.5, 1, 0}, 6, {AB_CH_XPOS, AB_CH_YPOS, AB_CH_ZPOS, AB_CH_ZROT, AB_CH_YROT, AB_CH_XROT}, 0},
        {"Chest", 0, {0, 2, 0.25}, 3, {AB_CH_ZROT, AB_CH_XROT, AB_CH_YROT}, 0},
        {"Arm", 1, {1.5, 0.5, 0}, 2, {AB_CH_XROT, AB_CH_ZROT}, 0},
        {"Hand", 2, {2, 0, 0}, 6, {AB_CH_YROT, AB_CH_XPOS, AB_CH_ZROT, AB_CH_YPOS, AB_CH_ZPOS, AB_CH_XROT}, 0},
        {"Hand.End", 3, {0.75, 0.1, 0.2}, 0, {0}, 1},
        {"Tail", 0, {0, -1, -1}, 0, {0}, 0},
    };
    memset(c, 0, sizeof *c);
    c->skel.count = NJ;
    c->skel.joints = ab_arena_array(a, NJ, sizeof(ab_joint));
    assert_non_null(c->skel.joints);
    for (int i = 0; i < NJ; i++) {
        ab_joint *j = &c->skel.joints[i];
        j->name = spec[i].name;
        j->parent = spec[i].parent;
        j->offset = ab_v3_make(spec[i].off[0], spec[i].off[1], spec[i].off[2]);
        j->rest_rot = ab_quat_identity();
        j->rest_scale = ab_v3_make(1, 1, 1);
        j->nchan = (uint8_t)spec[i].nchan;
        memcpy(j->chan, spec[i].chan, 6);
        j->end_site = (uint8_t)spec[i].end;
    }
    ab_skel_index_channels(&c->skel);
    c->frames = NF;
    c->declared_frames = NF;
    c->frame_time = 1.0 / 120.0;
    c->values = ab_arena_array(a, (size_t)NF * (size_t)c->skel.nchannels, sizeof(double));
    assert_non_null(c->values);
    uint64_t rng = seed;
    for (long f = 0; f < NF; f++) {
        double *v = ab_clip_frame(c, f);
        for (int i = 0; i < NJ; i++) {
            const ab_joint *j = &c->skel.joints[i];
            for (int k = 0; k < j->nchan; k++) {
                double *x = v + j->first_chan + k;
                if (j->chan[k] >= AB_CH_XROT)
                    *x = (double)f * 7.5 - 30 + unit_rng_uniform(&rng, -20, 20) + 40 * i;
                else if (i == 0)
                    *x = (double)f * 0.3 + unit_rng_uniform(&rng, -1, 1);
                else
                    *x = 0.25 * (k + 1) + (hand_pos_varies ? 0.01 * (double)f : 0.0);
            }
        }
    }
}

/* A clip from a conversion's output, for checks and chained conversions;
 * returns how many warnings the conversion gave. */
static int run_convert(ab_arena *a, const ab_clip *in, const ab_convert_opts *o, ab_clip *out)
{
    ab_err err;
    memset(&err, 0, sizeof err);
    ab_convert cv;
    if (!ab_convert_begin(&cv, in, o, a, &err))
        fail_msg("convert: %s", err.msg);
    memset(out, 0, sizeof *out);
    out->skel = cv.skel;
    out->frames = cv.frames;
    out->declared_frames = cv.frames;
    out->frame_time = cv.frame_time;
    out->values = ab_arena_array(a, (size_t)cv.frames * (size_t)(cv.skel.nchannels + 1),
                                 sizeof(double));
    assert_non_null(out->values);
    for (long k = 0; k < cv.frames; k++)
        if (!ab_convert_frame(&cv, ab_clip_frame(out, k), &err))
            fail_msg("convert, frame %ld: %s", k, err.msg);
    /* One frame too many is refused. */
    double spare[64];
    ab_err e2;
    memset(&e2, 0, sizeof e2);
    assert_false(ab_convert_frame(&cv, spare, &e2));
    return err.warnings;
}

/* Largest distance between frame fa of a and frame fb of b, joints by index
 * (both have the same joints, at most 8), after mapping a's positions by
 * axes and scale. */
static double frame_dist(ab_arena *ar, const ab_clip *a, long fa, const ab_clip *b, long fb,
                         ab_axes axes, double scale)
{
    ab_worldpos wa, wb;
    ab_err err;
    memset(&err, 0, sizeof err);
    assert_true(ab_worldpos_init(&wa, &a->skel, ar, &err));
    assert_true(ab_worldpos_init(&wb, &b->skel, ar, &err));
    ab_v3 pa[8], pb[8];
    assert_true(a->skel.count <= 8 && a->skel.count == b->skel.count);
    ab_worldpos_frame(&wa, ab_clip_frame(a, fa), pa);
    ab_worldpos_frame(&wb, ab_clip_frame(b, fb), pb);
    double m = 0;
    for (int i = 0; i < a->skel.count; i++) {
        ab_v3 p = ab_v3_scale(ab_axes_vec(axes, pa[i]), scale);
        double d = ab_v3_dist(p, pb[i]);
        m = d > m ? d : m;
    }
    return m;
}

/* Every frame of b puts every joint where the same frame of a does, mapped
 * by axes and scale. */
static void assert_same_motion(ab_arena *ar, const ab_clip *a, const ab_clip *b, ab_axes axes,
                               double scale)
{
    assert_int_equal(a->frames, b->frames);
    for (long f = 0; f < a->frames; f++) {
        double d = frame_dist(ar, a, f, b, f, axes, scale);
        if (!(d < 1e-9))
            fail_msg("frame %ld: a joint is %g away", f, d);
    }
}

static void test_every_order_keeps_positions(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in, out;
    make_clip(&a, &in, 77, false);
    for (int o = 0; o < AB_ORDER_COUNT; o++) {
        ab_convert_opts co = {.reorder = true, .order = (ab_order)o};
        run_convert(&a, &in, &co, &out);
        assert_int_equal(out.frames, NF);
        for (int i = 0; i < NJ; i++) {
            const ab_joint *j = &out.skel.joints[i];
            if (!ab_joint_has_rot(j))
                continue;
            /* Three rotation channels in the asked order (Arm had two). */
            int n = 0;
            for (int k = 0; k < j->nchan; k++)
                if (j->chan[k] >= AB_CH_XROT)
                    assert_int_equal(j->chan[k] - AB_CH_XROT, ab_order_axis((ab_order)o, n++));
            assert_int_equal(n, 3);
            assert_int_equal(ab_joint_order(j, AB_ORDER_XYZ), o);
        }
        assert_same_motion(&a, &in, &out, AB_AXES_KEEP, 1);
    }
    ab_arena_free(&a);
}

static void test_keep_copies_values(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in, out;
    make_clip(&a, &in, 5, true);
    ab_convert_opts co = {0};
    run_convert(&a, &in, &co, &out);
    assert_int_equal(out.skel.nchannels, in.skel.nchannels);
    for (int i = 0; i < NJ; i++) {
        assert_int_equal(out.skel.joints[i].nchan, in.skel.joints[i].nchan);
        assert_memory_equal(out.skel.joints[i].chan, in.skel.joints[i].chan, in.skel.joints[i].nchan);
    }
    assert_memory_equal(out.values, in.values, sizeof(double) * NF * (size_t)in.skel.nchannels);
    assert_true(out.frame_time == in.frame_time);
    ab_arena_free(&a);
}

static void test_axes_rotate_positions_and_round_trip(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in, up, back;
    make_clip(&a, &in, 9, true);
    /* The quaternion and the exact component map agree. */
    ab_v3 v = ab_v3_make(0.3, -1.7, 2.9);
    for (int ax = AB_AXES_Z2Y; ax <= AB_AXES_Y2Z; ax++) {
        ab_v3 q = ab_quat_rotate(ab_axes_quat((ab_axes)ax), v), e = ab_axes_vec((ab_axes)ax, v);
        assert_true(ab_v3_dist(q, e) < 1e-14);
    }
    assert_near(ab_axes_vec(AB_AXES_Z2Y, ab_v3_make(0, 0, 1)).y, 1, 0);
    ab_convert_opts z2y = {.axes = AB_AXES_Z2Y};
    run_convert(&a, &in, &z2y, &up);
    assert_same_motion(&a, &in, &up, AB_AXES_Z2Y, 1);
    /* Arm (two rotation channels) was given three; Hand keeps six. */
    assert_int_equal(up.skel.joints[2].nchan, 3);
    assert_int_equal(up.skel.joints[3].nchan, 6);
    ab_convert_opts y2z = {.axes = AB_AXES_Y2Z};
    run_convert(&a, &up, &y2z, &back);
    assert_same_motion(&a, &in, &back, AB_AXES_KEEP, 1);
    ab_arena_free(&a);
}

static void test_scale_scales_positions(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in, out;
    make_clip(&a, &in, 11, true);
    ab_convert_opts co = {.scale = 2.5, .axes = AB_AXES_Y2Z};
    run_convert(&a, &in, &co, &out);
    assert_same_motion(&a, &in, &out, AB_AXES_Y2Z, 2.5);
    ab_arena_free(&a);
}

static void test_layouts_keep_positions(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in, out;
    make_clip(&a, &in, 13, false);
    ab_convert_opts all = {.layout = AB_LAYOUT_ALL};
    assert_int_equal(run_convert(&a, &in, &all, &out), 0);
    for (int i = 0; i < NJ; i++)
        assert_int_equal(out.skel.joints[i].nchan, out.skel.joints[i].end_site ? 0 : 6);
    assert_same_motion(&a, &in, &out, AB_AXES_KEEP, 1);

    ab_convert_opts ro = {.layout = AB_LAYOUT_ROOT_ONLY, .reorder = true, .order = AB_ORDER_YZX};
    assert_int_equal(run_convert(&a, &in, &ro, &out), 0);
    assert_int_equal(out.skel.joints[0].nchan, 6);
    assert_int_equal(out.skel.joints[3].nchan, 3);
    assert_int_equal(out.skel.joints[5].nchan, 3);
    /* Hand's constant position channels became its OFFSET. */
    assert_near(out.skel.joints[3].offset.x, 0.5, 1e-12);
    assert_same_motion(&a, &in, &out, AB_AXES_KEEP, 1);

    /* Varying position channels cannot be folded: a warning says so. */
    make_clip(&a, &in, 13, true);
    ab_convert_opts ro2 = {.layout = AB_LAYOUT_ROOT_ONLY};
    assert_int_equal(run_convert(&a, &in, &ro2, &out), 1);
    assert_true(frame_dist(&a, &in, 0, &out, 0, AB_AXES_KEEP, 1) < 1e-9);
    assert_true(frame_dist(&a, &in, NF - 1, &out, NF - 1, AB_AXES_KEEP, 1) > 1e-3);
    ab_arena_free(&a);
}

static double quat_dist(ab_quat a, ab_quat b)
{
    double d = fabs(ab_quat_dot(a, b));
    return 1.0 - (d > 1.0 ? 1.0 : d);
}

static void test_resample_hits_and_slerps(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in, out;
    make_clip(&a, &in, 17, true);
    in.frame_time = 0.0083333; /* as CMU files store 1/120 */
    ab_convert_opts half = {.resample = true, .fps = {60, 1}};
    run_convert(&a, &in, &half, &out);
    assert_int_equal(out.frames, (NF - 1) / 2 + 1);
    assert_near(out.frame_time, 1.0 / 60, 1e-15);
    assert_int_equal(out.skel.joints[2].nchan, 3); /* recomputed: Arm gets three */
    for (long k = 0; k < out.frames; k++)
        assert_true(frame_dist(&a, &in, 2 * k, &out, k, AB_AXES_KEEP, 1) < 1e-9);
    /* Hips keeps its channels and copies its values on coinciding frames. */
    assert_memory_equal(ab_clip_frame(&out, 3), ab_clip_frame(&in, 6), 6 * sizeof(double));

    ab_convert_opts dbl = {.resample = true, .fps = {240, 1}};
    run_convert(&a, &in, &dbl, &out);
    assert_int_equal(out.frames, 2 * (NF - 1) + 1);
    ab_xform lo[NJ], sc[NJ], got[NJ];
    for (long k = 0; k < out.frames; k++) {
        if (k % 2 == 0)
            assert_true(frame_dist(&a, &in, k / 2, &out, k, AB_AXES_KEEP, 1) < 1e-9);
        /* Every local rotation is the slerp halfway between the frames. */
        ab_clip_sample(&in, (double)k * 0.5 * in.frame_time, lo, sc);
        ab_pose_from_channels(&out.skel, ab_clip_frame(&out, k), got);
        for (int i = 0; i < NJ; i++) {
            assert_true(quat_dist(lo[i].r, got[i].r) < 1e-12);
            assert_true(ab_v3_dist(lo[i].t, got[i].t) < 1e-12);
        }
    }
    ab_arena_free(&a);
}

static void test_trim_with_step(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in, out;
    make_clip(&a, &in, 19, false);
    long pick[3] = {2, 4, 6};
    ab_convert_opts co = {.frames = pick, .nframes = 3};
    run_convert(&a, &in, &co, &out);
    assert_int_equal(out.frames, 3);
    assert_near(out.frame_time, 2 * in.frame_time, 1e-15);
    for (long k = 0; k < 3; k++)
        assert_memory_equal(ab_clip_frame(&out, k), ab_clip_frame(&in, pick[k]),
                            sizeof(double) * (size_t)in.skel.nchannels);
    long one[1] = {8};
    ab_convert_opts co1 = {.frames = one, .nframes = 1};
    run_convert(&a, &in, &co1, &out);
    assert_int_equal(out.frames, 1);
    assert_true(frame_dist(&a, &in, 8, &out, 0, AB_AXES_KEEP, 1) == 0);
    ab_arena_free(&a);
}

static void test_validate_rejects(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in;
    ab_err err;
    make_clip(&a, &in, 23, false);
    long uneven[3] = {1, 2, 4}, back[2] = {3, 1}, outside[2] = {7, 9};
    ab_convert_opts bad[] = {
        {.frames = uneven, .nframes = 3},
        {.frames = back, .nframes = 2},
        {.frames = outside, .nframes = 2},
        {.scale = -1},
        {.scale = NAN},
        {.resample = true, .fps = {0, 1}},
        {.reorder = true, .order = AB_ORDER_COUNT},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        memset(&err, 0, sizeof err);
        assert_false(ab_convert_validate(&in, &bad[i], &err));
        assert_int_equal(err.code, AB_E_RANGE);
    }
    ab_arena_free(&a);
}

static void test_hint_keeps_angles_continuous(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in, out;
    make_clip(&a, &in, 29, false);
    /* Chest turns about Z through 180 degrees (ZXY, Z first). */
    for (long f = 0; f < NF; f++) {
        double *v = ab_clip_frame(&in, f) + in.skel.joints[1].first_chan;
        v[0] = 160 + 5.0 * (double)f;
        v[1] = 0;
        v[2] = 0;
    }
    ab_convert_opts co = {.reorder = true, .order = AB_ORDER_XYZ};
    run_convert(&a, &in, &co, &out);
    int c = out.skel.joints[1].first_chan;
    for (long f = 1; f < NF; f++) {
        double d = ab_clip_frame(&out, f)[c + 2] - ab_clip_frame(&out, f - 1)[c + 2];
        assert_near(d, 5.0, 1e-9);
    }
    ab_arena_free(&a);
}

/* Resampled frames that copy a source frame keep to the branch of the
 * recomputed ones around them. */
static void test_copied_frames_stay_continuous(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in, out;
    make_clip(&a, &in, 31, false);
    /* Chest (ZXY) written on the canonical branch, as a file has it; the
     * triple nearest to the others is (a+180, 180-b, c+180). */
    int c = in.skel.joints[1].first_chan;
    for (long f = 0; f < NF; f++) {
        double *v = ab_clip_frame(&in, f) + c;
        v[0] = 10 + (double)f;
        v[1] = 20;
        v[2] = 30 - (double)f;
    }
    /* The first frame sets the branch: the other one. */
    double *v0 = ab_clip_frame(&in, 0) + c;
    v0[0] += 180;
    v0[1] = 180 - v0[1];
    v0[2] += 180;
    in.frame_time = 0.0083333;
    ab_convert_opts co = {.resample = true, .fps = {100, 1}};
    run_convert(&a, &in, &co, &out);
    int oc = out.skel.joints[1].first_chan;
    ab_xform lo[NJ], got[NJ];
    for (long k = 1; k < out.frames; k++) {
        const double *p = ab_clip_frame(&out, k - 1) + oc, *q = ab_clip_frame(&out, k) + oc;
        for (int n = 0; n < 3; n++)
            assert_true(fabs(q[n] - p[n]) < 5);
        /* Frame 5 copies source frame 6 on the continued branch. */
        ab_pose_from_channels(&out.skel, ab_clip_frame(&out, k), got);
        if (k % 5 == 0) {
            ab_pose_from_channels(&in.skel, ab_clip_frame(&in, k / 5 * 6), lo);
            assert_true(quat_dist(lo[1].r, got[1].r) < 1e-15);
            assert_near(q[0], ab_clip_frame(&in, k / 5 * 6)[c] + 180, 1e-12);
        }
    }
    ab_arena_free(&a);
}

/* Joints with channels in their own sequences, two with only some position
 * channels, one without channels. */
static const char sequences_bvh[] =
    "HIERARCHY\n"
    "ROOT Root\n{\n\tOFFSET 1 2 3\n"
    "\tCHANNELS 6 Zrotation Xrotation Yrotation Xposition Yposition Zposition\n"
    "\tJOINT Mid\n\t{\n\t\tOFFSET 4 5 6\n"
    "\t\tCHANNELS 3 Zrotation Xrotation Yposition\n"
    "\t\tJOINT Tip\n\t\t{\n\t\t\tOFFSET 1 2 3\n"
    "\t\t\tCHANNELS 3 Zposition Xposition Yrotation\n"
    "\t\t\tJOINT Bare\n\t\t\t{\n\t\t\t\tOFFSET 0 1 0\n"
    "\t\t\t\tCHANNELS 0\n"
    "\t\t\t\tEnd Site\n\t\t\t\t{\n\t\t\t\t\tOFFSET 1 0 0\n"
    "\t\t\t\t}\n\t\t\t}\n\t\t}\n\t}\n}\n"
    "MOTION\nFrames: 3\nFrame Time: 0.0083333\n"
    "10 20 30 1 2 3 15 25 7 8 9 40\n"
    "11 21 31 1.5 2.5 3.5 16 26 8 9 10 50\n"
    "12 22 32 2 3 4 17 27 9 10 11 60\n";

/* Joint i of the converted clip has exactly the channels named in want
 * ("ZXYxyz": capitals rotations, small letters positions). */
static void assert_channels(const ab_clip *c, int i, const char *want)
{
    char got[8];
    const ab_joint *j = &c->skel.joints[i];
    for (int k = 0; k < j->nchan; k++)
        got[k] = "xyzXYZ"[j->chan[k]];
    got[j->nchan] = 0;
    assert_string_equal(got, want);
}

/* Each joint keeps its own channel sequence: channels it gains go next to
 * their kind, rotation slots take the output order's axes in turn, and a
 * partial set of position channels is always written whole (the missing
 * ones carry the OFFSET's components), since readers disagree on partial
 * sets. */
static void test_layouts_keep_each_joints_sequence(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in, out;
    ab_err err;
    memset(&err, 0, sizeof err);
    assert_true(ab_bvh_read(sequences_bvh, sizeof sequences_bvh - 1, "sequences.bvh", &a, &in, &err));
    static const struct {
        ab_convert_opts o;
        const char *root, *mid, *tip, *bare;
    } cases[] = {
        {{0}, "ZXYxyz", "ZXyxz", "zxyY", ""},
        {{.resample = true, .fps = {120, 1}}, "ZXYxyz", "ZXYyxz", "zxyYXZ", ""},
        {{.reorder = true, .order = AB_ORDER_XYZ}, "XYZxyz", "XYZyxz", "zxyXYZ", ""},
        {{.axes = AB_AXES_Z2Y}, "ZXYxyz", "ZXYyxz", "zxyYXZ", ""},
        {{.layout = AB_LAYOUT_ALL}, "ZXYxyz", "ZXYyxz", "zxyYXZ", "xyzZYX"},
        {{.layout = AB_LAYOUT_ROOT_ONLY}, "ZXYxyz", "ZXY", "YXZ", "ZYX"},
    };
    for (size_t n = 0; n < sizeof cases / sizeof cases[0]; n++) {
        run_convert(&a, &in, &cases[n].o, &out);
        assert_channels(&out, 0, cases[n].root);
        assert_channels(&out, 1, cases[n].mid);
        assert_channels(&out, 2, cases[n].tip);
        assert_channels(&out, 3, cases[n].bare);
        if (cases[n].o.axes == AB_AXES_KEEP && cases[n].o.layout != AB_LAYOUT_ROOT_ONLY)
            assert_same_motion(&a, &in, &out, AB_AXES_KEEP, 1);
    }
    /* Written whole, Tip's missing Yposition is its OFFSET's y; the values
     * that were there are copied. */
    run_convert(&a, &in, &cases[0].o, &out);
    const double *v = ab_clip_frame(&out, 1) + out.skel.joints[2].first_chan;
    assert_true(v[0] == 9 && v[1] == 10 && v[2] == 2 && v[3] == 50);
    ab_arena_free(&a);
}

static void test_extent_and_diff(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip x, y;
    ab_err err;
    memset(&err, 0, sizeof err);
    make_clip(&a, &x, 31, false);
    make_clip(&a, &y, 31, false);
    ab_posdiff d;
    assert_true(ab_posdiff_run(&x, NULL, &y, NULL, &a, &d, &err));
    assert_true(d.max == 0);
    assert_false(ab_posdiff_differs(&d, 0));
    /* Turn Hand in frame 4: only Hand.End moves. */
    ab_clip_frame(&y, 4)[y.skel.joints[3].first_chan] += 10;
    assert_true(ab_posdiff_run(&x, NULL, &y, NULL, &a, &d, &err));
    assert_int_equal(d.worst_joint, 4);
    assert_int_equal(d.worst_frame, 4);
    assert_true(d.max > 0.01);
    assert_true(ab_posdiff_differs(&d, 1e-4));
    assert_false(ab_posdiff_differs(&d, 10));
    /* A renamed joint and a shorter clip are differences in themselves. */
    y.skel.joints[5].name = "Tail2";
    y.frames = NF - 1;
    assert_true(ab_posdiff_run(&x, NULL, &y, NULL, &a, &d, &err));
    assert_int_equal(d.only_a, 1);
    assert_int_equal(d.only_b, 1);
    assert_int_equal(d.frames_compared, NF - 1);
    assert_true(ab_posdiff_differs(&d, 10));

    ab_v3 lo, hi;
    assert_true(ab_worldpos_extent(&x, NULL, &a, &lo, &hi, &err));
    ab_worldpos w;
    assert_true(ab_worldpos_init(&w, &x.skel, &a, &err));
    for (long f = 0; f < NF; f++) {
        ab_v3 p[NJ];
        ab_worldpos_frame(&w, ab_clip_frame(&x, f), p);
        for (int i = 0; i < NJ; i++) {
            assert_true(p[i].x >= lo.x && p[i].y >= lo.y && p[i].z >= lo.z);
            assert_true(p[i].x <= hi.x && p[i].y <= hi.y && p[i].z <= hi.z);
        }
    }
    /* The root at frame 0 is its translation channels. */
    ab_v3 p0[NJ];
    ab_worldpos_frame(&w, ab_clip_frame(&x, 0), p0);
    assert_true(p0[0].x == ab_clip_frame(&x, 0)[0]);
    ab_arena_free(&a);
}

/* Every allocation of a conversion (and of the world-position scratch)
 * failing in turn gives a clean NOMEM, never a crash. */
static void test_allocation_failures(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip in;
    make_clip(&a, &in, 37, false);
    long pick[2] = {1, 3};
    ab_convert_opts co = {.frames = pick, .nframes = 2, .resample = true, .fps = {240, 1},
                          .layout = AB_LAYOUT_ROOT_ONLY};
    for (long k = 0;; k++) {
        ab_arena work;
        ab_arena_init(&work);
        ab_err err;
        memset(&err, 0, sizeof err);
        ab_convert cv;
        ab_v3 lo, hi;
        ab_mem_fail_after(k);
        bool ok = ab_convert_begin(&cv, &in, &co, &work, &err) &&
                  ab_worldpos_extent(&in, NULL, &work, &lo, &hi, &err);
        long used = ab_mem_count();
        ab_mem_fail_after(-1);
        ab_arena_free(&work);
        if (ok) {
            assert_true(k >= used);
            break;
        }
        assert_int_equal(err.code, AB_E_NOMEM);
        assert_true(k < 1000);
    }
    ab_arena_free(&a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_order_keeps_positions),
        cmocka_unit_test(test_keep_copies_values),
        cmocka_unit_test(test_axes_rotate_positions_and_round_trip),
        cmocka_unit_test(test_scale_scales_positions),
        cmocka_unit_test(test_layouts_keep_positions),
        cmocka_unit_test(test_resample_hits_and_slerps),
        cmocka_unit_test(test_trim_with_step),
        cmocka_unit_test(test_validate_rejects),
        cmocka_unit_test(test_hint_keeps_angles_continuous),
        cmocka_unit_test(test_copied_frames_stay_continuous),
        cmocka_unit_test(test_layouts_keep_each_joints_sequence),
        cmocka_unit_test(test_extent_and_diff),
        cmocka_unit_test(test_allocation_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
