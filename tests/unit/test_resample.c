/* Frame-rate plans (core/resample): nominal rates from stored frame times,
 * output frame counts and the exact source instants. */
#include "tests/unit/unit.h"

#include <limits.h>

#include "core/resample.h"

static void test_rate_from_frame_time(void **state)
{
    (void)state;
    ab_rate r;
    assert_true(ab_rate_from_frame_time(0.0083333, &r)); /* CMU files */
    assert_int_equal(r.num, 120);
    assert_int_equal(r.den, 1);
    assert_true(ab_rate_from_frame_time(0.008333, &r)); /* Blender's export */
    assert_int_equal(r.num, 120);
    assert_true(ab_rate_from_frame_time(0.033333, &r));
    assert_int_equal(r.num, 30);
    assert_true(ab_rate_from_frame_time(1.0 / 60.0, &r));
    assert_int_equal(r.num, 60);
    assert_true(ab_rate_from_frame_time(0.0333667, &r));
    assert_int_equal(r.num, 30000);
    assert_int_equal(r.den, 1001);
    assert_true(ab_rate_from_frame_time(1001.0 / 24000.0, &r));
    assert_int_equal(r.num, 24000);
    assert_true(ab_rate_from_frame_time(1.0, &r));
    assert_int_equal(r.num, 1);
    /* Not a rounding of any nominal rate. */
    assert_false(ab_rate_from_frame_time(0.01237, &r));
    assert_false(ab_rate_from_frame_time(0.0334, &r));
    assert_false(ab_rate_from_frame_time(3.0, &r));
    assert_false(ab_rate_from_frame_time(0, &r));
    assert_false(ab_rate_from_frame_time(-0.01, &r));
    assert_false(ab_rate_from_frame_time(NAN, &r));
}

static void test_plan_counts_and_hits(void **state)
{
    (void)state;
    ab_resample p;
    ab_err err;
    memset(&err, 0, sizeof err);
    long f;
    double u;
    /* 240 frames at 120 fps last 239/120 s. */
    assert_true(ab_resample_plan(&p, 240, 0.0083333, NULL, (ab_rate){60, 1}, &err));
    assert_true(p.exact);
    assert_int_equal(p.frames, 120);
    assert_near(p.frame_time, 1.0 / 60, 1e-18);
    for (long k = 0; k < p.frames; k++) {
        ab_resample_at(&p, k, &f, &u);
        assert_int_equal(f, 2 * k);
        assert_true(u == 0);
    }
    assert_true(ab_resample_plan(&p, 240, 0.0083333, NULL, (ab_rate){240, 1}, &err));
    assert_int_equal(p.frames, 479);
    ab_resample_at(&p, 7, &f, &u);
    assert_int_equal(f, 3);
    assert_true(u == 0.5);
    ab_resample_at(&p, 478, &f, &u);
    assert_int_equal(f, 239);
    assert_true(u == 0);
    /* NTSC from 120: t = k * 1001 / 30000, source index k * 4.004. */
    assert_true(ab_resample_plan(&p, 240, 0.0083333, NULL, (ab_rate){30000, 1001}, &err));
    assert_int_equal(p.frames, 60);
    ab_resample_at(&p, 10, &f, &u);
    assert_int_equal(f, 40);
    assert_near(u, 0.04, 1e-12);
    /* A long clip still hits exactly (integers, no drift). */
    assert_true(ab_resample_plan(&p, 1000001, 0.0083333, NULL, (ab_rate){60, 1}, &err));
    assert_int_equal(p.frames, 500001);
    ab_resample_at(&p, 499999, &f, &u);
    assert_int_equal(f, 999998);
    assert_true(u == 0);
    /* One frame gives one frame. */
    assert_true(ab_resample_plan(&p, 1, 0.0083333, NULL, (ab_rate){24, 1}, &err));
    assert_int_equal(p.frames, 1);
    /* An explicit source rate wins over the frame time (trim with a step). */
    ab_rate src = {60, 1};
    assert_true(ab_resample_plan(&p, 11, 1.0 / 60, &src, (ab_rate){30, 1}, &err));
    assert_int_equal(p.frames, 6);
    ab_resample_at(&p, 5, &f, &u);
    assert_int_equal(f, 10);
}

static void test_plan_without_nominal_rate(void **state)
{
    (void)state;
    ab_resample p;
    ab_err err;
    memset(&err, 0, sizeof err);
    long f;
    double u;
    /* 0.0123 s per frame: 100 frames last 1.2177 s; at 50 fps 61 frames. */
    assert_true(ab_resample_plan(&p, 100, 0.0123, NULL, (ab_rate){50, 1}, &err));
    assert_false(p.exact);
    assert_int_equal(p.frames, 61);
    ab_resample_at(&p, 60, &f, &u);
    assert_int_equal(f, 97);
    assert_near(u, 60 * 0.02 / 0.0123 - 97, 1e-9);
    /* A time on a source frame (within rounding) gives u = 0. */
    assert_true(ab_resample_plan(&p, 100, 0.0123, NULL, (ab_rate){10000, 123}, &err));
    ab_resample_at(&p, 42, &f, &u);
    assert_int_equal(f, 42);
    assert_true(u == 0);
}

static void test_on_source_frames(void **state)
{
    (void)state;
    ab_resample p;
    ab_err err;
    memset(&err, 0, sizeof err);
    const struct {
        long num, den;
        bool hits;
    } cases[] = {{60, 1, true},   {120, 1, true},  {40, 1, true},
                 {100, 1, false}, {240, 1, false}, {30000, 1001, false}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        assert_true(ab_resample_plan(&p, 240, 0.0083333, NULL,
                                     (ab_rate){cases[i].num, cases[i].den}, &err));
        assert_int_equal(ab_resample_on_source_frames(&p), cases[i].hits);
    }
    /* Without a nominal rate: a third of the rate hits, 50 fps does not. */
    assert_true(ab_resample_plan(&p, 100, 0.0123, NULL, (ab_rate){10000, 369}, &err));
    assert_false(p.exact);
    assert_true(ab_resample_on_source_frames(&p));
    assert_true(ab_resample_plan(&p, 100, 0.0123, NULL, (ab_rate){50, 1}, &err));
    assert_false(ab_resample_on_source_frames(&p));
}

static void test_frame_time_stepped(void **state)
{
    (void)state;
    /* Periods of the nominal rate the stored time rounds. */
    assert_true(ab_frame_time_stepped(0.008333, 2) == 2.0 / 120.0);
    assert_true(ab_frame_time_stepped(0.0083333, 3) == 3.0 / 120.0);
    assert_true(ab_frame_time_stepped(0.0333667, 2) == 2002.0 / 30000.0);
    /* Step 1 keeps the stored value, rounded or not. */
    assert_true(ab_frame_time_stepped(0.008333, 1) == 0.008333);
    /* Other times: the decimal product, not the binary one. */
    assert_true(0.0113 * 5 != 0.0565); /* 0.056499999999999995 */
    assert_true(ab_frame_time_stepped(0.0113, 5) == 0.0565);
    assert_true(ab_frame_time_stepped(0.0159, 3) == 0.0477);
    assert_true(ab_frame_time_stepped(0.01237, 7) == 0.08659);
    /* A step too large for the rate's integers falls back to the product. */
    assert_near(ab_frame_time_stepped(1.0 / 60, LONG_MAX / 2), (double)(LONG_MAX / 2) / 60, 1e3);
}

static void test_plan_rejects(void **state)
{
    (void)state;
    ab_resample p;
    ab_err err;
    memset(&err, 0, sizeof err);
    assert_false(ab_resample_plan(&p, 0, 0.01, NULL, (ab_rate){60, 1}, &err));
    memset(&err, 0, sizeof err);
    assert_false(ab_resample_plan(&p, 10, 0, NULL, (ab_rate){60, 1}, &err));
    memset(&err, 0, sizeof err);
    assert_false(ab_resample_plan(&p, 10, 0.01, NULL, (ab_rate){0, 1}, &err));
    /* Far too many output frames. */
    memset(&err, 0, sizeof err);
    assert_false(ab_resample_plan(&p, 1000000, 1.0, NULL, (ab_rate){1000000, 1}, &err));
    assert_int_equal(err.code, AB_E_LIMIT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rate_from_frame_time),
        cmocka_unit_test(test_plan_counts_and_hits),
        cmocka_unit_test(test_plan_without_nominal_rate),
        cmocka_unit_test(test_on_source_frames),
        cmocka_unit_test(test_frame_time_stepped),
        cmocka_unit_test(test_plan_rejects),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
