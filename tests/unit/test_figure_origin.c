/* The figure's local origin (render/figure.h): a motion far from the world
 * origin is handed to the GPU relative to a point near it, so that its
 * float matrices are those of the same motion at home. */
#include "tests/unit/unit.h"

#include "core/arena.h"
#include "core/bvh.h"
#include "render/figure.h"

/* A two-bone arm whose root is at (x, 1, z), bent over two frames. */
static void arm_at(double x, double z, ab_arena *a, ab_clip *clip)
{
    char text[1024];
    snprintf(
        text, sizeof text,
        "HIERARCHY\nROOT base\n{\n\tOFFSET 0 0 0\n"
        "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
        "\tJOINT elbow\n\t{\n\t\tOFFSET 0 0.5 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
        "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 0.4 0\n\t\t}\n\t}\n}\n"
        "MOTION\nFrames: 2\nFrame Time: 0.04\n"
        "%.17g 1 %.17g 0 0 0 10 0 0\n%.17g 1 %.17g 5 0 0 40 0 0\n",
        x, z, x + 0.01, z);
    ab_err err = {0};
    assert_true(ab_bvh_read(text, strlen(text), "arm", a, clip, &err));
}

static void test_far_motion_poses_as_at_home(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip home, far;
    const double dx = 10000.08, dz = 30000.24;
    arm_at(0, 0, &a, &home);
    arm_at(dx, dz, &a, &far);
    ab_figure fh, ff;
    ab_err err = {0};
    assert_true(ab_figure_bones(&fh, &home, AB_AXES_KEEP, &a, &err));
    assert_true(ab_figure_bones(&ff, &far, AB_AXES_KEEP, &a, &err));
    /* Near the origin the origin stays (the picture does not change). */
    ab_v3 oh = ab_figure_local_origin(&fh);
    assert_true(oh.x == 0 && oh.y == 0 && oh.z == 0);
    /* Far out it is on the grid (4: the power of two at or above 4 heights
     * of 0.9), within half a step of the motion. */
    ab_v3 of = ab_figure_local_origin(&ff);
    assert_true(fabs(of.x - dx) <= 4.0 && fabs(of.z - dz) <= 4.0 && of.y == 0);
    assert_true(fmod(of.x, 4.0) == 0 && fmod(of.z, 4.0) == 0);
    ab_figure_set_origin(&ff, of);
    assert_true(fabs(ff.ground - fh.ground) < 1e-9);
    ab_v3 shift = ab_v3_sub(ab_v3_make(dx, 0, dz), of); /* home -> far, relative */
    assert_true(ab_v3_dist(ab_v3_add(fh.clip_min, shift), ff.clip_min) < 1e-9);
    assert_true(ab_v3_dist(ab_v3_add(fh.clip_max, shift), ff.clip_max) < 1e-9);
    /* A point of the motion's space (a scene's, a fixed camera's) lands at
     * the same world point, given relative to the origin. */
    ab_v3 q = ab_v3_make(dx, 2, dz);
    assert_true(ab_v3_dist(ab_figure_motion_point(&fh, q),
                           ab_v3_add(ab_figure_motion_point(&ff, q), of)) < 1e-9);
    int n = 1 + fh.nmats;
    float *mh = calloc((size_t)n * 16, sizeof *mh), *mf = calloc((size_t)n * 16, sizeof *mf);
    assert_non_null(mh);
    assert_non_null(mf);
    for (long f = 0; f < 2; f++) {
        ab_v3 rh, rf;
        ab_figure_pose(&fh, f, mh, &rh);
        ab_figure_pose(&ff, f, mf, &rf);
        assert_true(ab_v3_dist(ab_v3_add(rh, shift), rf) < 1e-9);
        /* Every matrix the same but for the shift, to float rounding of a
         * few metres (not the 2 mm steps of floats at 30 km). */
        for (int k = 1; k < n; k++)
            for (int e = 0; e < 16; e++) {
                double want = mh[k * 16 + e];
                if (e == 12)
                    want += shift.x;
                if (e == 14)
                    want += shift.z;
                assert_true(fabs(mf[k * 16 + e] - want) < 1e-5);
            }
    }
    free(mh);
    free(mf);
    ab_figure_free(&fh);
    ab_figure_free(&ff);
    ab_arena_free(&a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_far_motion_poses_as_at_home),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
