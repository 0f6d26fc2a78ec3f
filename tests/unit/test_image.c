/* Image IO: half floats, EXR and PNG round trips, and the diff metrics on
 * tiny images whose answers are worked out by hand. */
#include "tests/unit/unit.h"

#include "core/arena.h"
#include "render/image.h"
#include "render/imgdiff.h"

static void test_half_conversions(void **state)
{
    (void)state;
    /* Known encodings. */
    assert_int_equal(ab_half_from_float(0.0f), 0x0000);
    assert_int_equal(ab_half_from_float(-0.0f), 0x8000);
    assert_int_equal(ab_half_from_float(1.0f), 0x3c00);
    assert_int_equal(ab_half_from_float(-2.0f), 0xc000);
    assert_int_equal(ab_half_from_float(65504.0f), 0x7bff);
    assert_int_equal(ab_half_from_float(65520.0f), 0x7c00);      /* rounds up to infinity */
    assert_int_equal(ab_half_from_float(65519.0f), 0x7bff);      /* rounds down */
    assert_int_equal(ab_half_from_float(5.9604645e-8f), 0x0001); /* smallest subnormal */
    assert_int_equal(ab_half_from_float(2.9802322e-8f), 0x0000); /* exactly half of it: even */
    assert_int_equal(ab_half_from_float(1.0f / 3.0f), 0x3555);
    assert_int_equal(ab_half_from_float(INFINITY), 0x7c00);
    assert_true((ab_half_from_float(NAN) & 0x7c00) == 0x7c00 && (ab_half_from_float(NAN) & 0x3ff));
    /* Ties go to even: 1 + 2^-11 lies halfway between 1 and 1 + 2^-10. */
    assert_int_equal(ab_half_from_float(1.0f + 1.0f / 2048), 0x3c00);
    assert_int_equal(ab_half_from_float(1.0f + 3.0f / 2048), 0x3c02);
    /* Every finite half widens exactly and comes back to the same bits. */
    for (uint32_t h = 0; h < 0x10000; h++) {
        if ((h & 0x7c00) == 0x7c00)
            continue;
        float f = ab_half_to_float((uint16_t)h);
        assert_true(isfinite(f));
        assert_int_equal(ab_half_from_float(f), h);
    }
    assert_true(isinf(ab_half_to_float(0xfc00)) && ab_half_to_float(0xfc00) < 0);
    assert_near(ab_half_to_float(0x0001), 5.9604644775390625e-8, 0);
}

/* A 37x21 image (odd sizes: a partial last chunk) with half RGBA and a float
 * Z plus half AOVs, filled with varied values. */
static void make_hdr(ab_image *im)
{
    ab_err err = {0};
    assert_true(ab_image_init(im, 37, 21, &err));
    const char *names[] = {"R", "G", "B", "A", "normal.X", "velocity.Y"};
    for (int c = 0; c < 6; c++)
        assert_true(ab_image_add(im, names[c], AB_PIX_HALF, &err) == c);
    assert_int_equal(ab_image_add(im, "Z", AB_PIX_FLOAT, &err), 6);
    assert_int_equal(ab_image_add(im, "R", AB_PIX_HALF, &err), -1);
    assert_int_equal(err.code, AB_E_DUPLICATE);
    uint64_t rng = 77;
    size_t n = 37 * 21;
    for (int c = 0; c < 6; c++)
        for (size_t i = 0; i < n; i++)
            ((uint16_t *)im->ch[c].data)[i] =
                ab_half_from_float((float)unit_rng_uniform(&rng, -100, 3000));
    for (size_t i = 0; i < n; i++)
        ((float *)im->ch[6].data)[i] = (float)unit_rng_uniform(&rng, 0.01, 1e6);
}

static void test_exr_round_trip_is_bit_exact(void **state)
{
    (void)state;
    ab_image im;
    make_hdr(&im);
    unsigned char *bytes;
    size_t len;
    ab_err err = {0};
    assert_true(ab_exr_encode(&im, &bytes, &len, &err));
    assert_true(ab_image_is_exr(bytes, len));
    assert_false(ab_image_is_png(bytes, len));
    /* Deterministic: the same image gives the same bytes. */
    unsigned char *again;
    size_t len2;
    assert_true(ab_exr_encode(&im, &again, &len2, &err));
    assert_int_equal(len, len2);
    assert_memory_equal(bytes, again, len);
    ab_mem_free(again);

    ab_image back;
    assert_true(ab_exr_read(bytes, len, "t.exr", &back, &err));
    assert_int_equal(back.width, 37);
    assert_int_equal(back.height, 21);
    assert_int_equal(back.nchannels, 7);
    /* Stored sorted by name. */
    assert_string_equal(back.ch[0].name, "A");
    assert_string_equal(back.ch[1].name, "B");
    assert_string_equal(back.ch[2].name, "G");
    assert_string_equal(back.ch[3].name, "R");
    for (int c = 0; c < im.nchannels; c++) {
        int k = ab_image_find(&back, im.ch[c].name);
        assert_true(k >= 0);
        assert_int_equal(back.ch[k].type, im.ch[c].type);
        size_t bytes_per = im.ch[c].type == AB_PIX_HALF ? 2 : 4;
        assert_memory_equal(back.ch[k].data, im.ch[c].data, 37 * 21 * bytes_per);
    }
    ab_imgdiff d;
    assert_true(ab_imgdiff_float(&im, &back, &d, NULL, &err));
    assert_true(d.max_abs == 0 && d.differing == 0 && isinf(d.psnr));
    ab_image_free(&back);

    /* A truncated file is an error, never a crash. */
    assert_false(ab_exr_read(bytes, len / 2, "t.exr", &back, &err));
    assert_true(err.code != AB_E_OK);
    ab_err_clear(&err);
    assert_false(ab_exr_read(bytes, 3, "t.exr", &back, &err));
    assert_int_equal(err.code, AB_E_SYNTAX);
    ab_mem_free(bytes);
    ab_image_free(&im);
}

static void test_exr_allocation_failures_are_clean(void **state)
{
    (void)state;
    ab_image im;
    make_hdr(&im);
    unsigned char *bytes;
    size_t len;
    ab_err err = {0};
    assert_true(ab_exr_encode(&im, &bytes, &len, &err));
    long k;
    for (k = 0; k < 400; k++) {
        unsigned char *b2 = NULL;
        size_t l2 = 0;
        ab_err e2 = {0};
        ab_mem_fail_after(k);
        bool ok = ab_exr_encode(&im, &b2, &l2, &e2);
        ab_mem_fail_after(-1);
        if (ok) {
            assert_int_equal(l2, len);
            ab_mem_free(b2);
            break;
        }
        assert_null(b2);
        assert_true(e2.code != AB_E_OK);
    }
    assert_true(k < 400);
    for (k = 0; k < 400; k++) {
        ab_image back;
        ab_err e2 = {0};
        ab_mem_fail_after(k);
        bool ok = ab_exr_read(bytes, len, "t.exr", &back, &e2);
        ab_mem_fail_after(-1);
        if (ok) {
            ab_image_free(&back);
            break;
        }
        assert_true(e2.code != AB_E_OK);
    }
    assert_true(k < 400);
    ab_mem_free(bytes);
    ab_image_free(&im);
}

static void test_png_round_trip(void **state)
{
    (void)state;
    ab_err err = {0};
    for (int ch = 1; ch <= 4; ch++) {
        ab_image8 im;
        assert_true(ab_image8_init(&im, 13, 7, ch, &err));
        for (int i = 0; i < 13 * 7 * ch; i++)
            im.data[i] = (uint8_t)(i * 37 + ch);
        unsigned char *bytes;
        size_t len;
        assert_true(ab_png_encode(&im, &bytes, &len, &err));
        assert_true(ab_image_is_png(bytes, len));
        /* IHDR: width, height, bit depth 8, colour type grey/grey-alpha/RGB/RGBA. */
        static const int colour_type[] = {0, 0, 4, 2, 6};
        assert_int_equal(bytes[16 + 3], 13);
        assert_int_equal(bytes[20 + 3], 7);
        assert_int_equal(bytes[24], 8);
        assert_int_equal(bytes[25], colour_type[ch]);
        ab_image8 back;
        assert_true(ab_png_read(bytes, len, "t.png", &back, &err));
        assert_int_equal(back.width, 13);
        assert_int_equal(back.height, 7);
        assert_int_equal(back.channels, ch);
        assert_memory_equal(back.data, im.data, (size_t)(13 * 7 * ch));
        ab_image8_free(&back);
        assert_false(ab_png_read(bytes, 20, "t.png", &back, &err));
        assert_int_equal(err.code, AB_E_SYNTAX);
        ab_err_clear(&err);
        ab_mem_free(bytes);
        ab_image8_free(&im);
    }
}

/* Hand-computed: a = 2x2 RGB, b differs in pixel (1,0) channel G by 3 and
 * pixel (0,1) channel B by 1. MSE = (9 + 1) / 12; PSNR = 10 log10(255^2 * 1.2);
 * 2 of 4 pixels differ: 50 %. */
static void test_diff8_hand_computed(void **state)
{
    (void)state;
    ab_err err = {0};
    ab_image8 a, b, hm;
    assert_true(ab_image8_init(&a, 2, 2, 3, &err));
    assert_true(ab_image8_init(&b, 2, 2, 3, &err));
    for (int i = 0; i < 12; i++)
        a.data[i] = b.data[i] = (uint8_t)(10 * i);
    b.data[1 * 3 + 1] += 3;
    b.data[2 * 3 + 2] -= 1;
    ab_imgdiff d;
    assert_true(ab_imgdiff8(&a, &b, &d, &hm, &err));
    assert_int_equal(d.channels, 3);
    assert_near(d.max_abs, 3, 0);
    assert_int_equal(d.max_x, 1);
    assert_int_equal(d.max_y, 0);
    assert_int_equal(d.max_channel, 1);
    assert_near(d.mse, 10.0 / 12.0, 1e-15);
    assert_near(d.psnr, 10.0 * log10(255.0 * 255.0 * 1.2), 1e-12);
    assert_int_equal(d.differing, 2);
    assert_near(d.percent, 50.0, 1e-12);
    /* Heatmap: equal pixels grey, the largest difference bright, the small
     * one still visible (red channel well above the grey). */
    assert_int_equal(hm.channels, 3);
    assert_int_equal(hm.data[0], hm.data[1]);
    assert_int_equal(hm.data[1 * 3 + 0], 255); /* the largest: white */
    assert_int_equal(hm.data[1 * 3 + 1], 255);
    assert_int_equal(hm.data[1 * 3 + 2], 255);
    /* a third of the largest: t = 0.25 + 0.75 / 3 = 0.5, orange */
    assert_int_equal(hm.data[2 * 3 + 0], 255);
    assert_int_equal(hm.data[2 * 3 + 1], 128);
    assert_int_equal(hm.data[2 * 3 + 2], 0);
    ab_image8_free(&hm);

    /* Identical: infinite PSNR, nothing differs. */
    assert_true(ab_imgdiff8(&a, &a, &d, NULL, &err));
    assert_true(isinf(d.psnr) && d.psnr > 0);
    assert_int_equal(d.differing, 0);

    /* RGB against RGBA with alpha 255 and the same colours: identical; with
     * alpha 200 one channel of each pixel differs by 55. */
    ab_image8 c;
    assert_true(ab_image8_init(&c, 2, 2, 4, &err));
    for (int p = 0; p < 4; p++) {
        memcpy(c.data + p * 4, a.data + p * 3, 3);
        c.data[p * 4 + 3] = 255;
    }
    assert_true(ab_imgdiff8(&a, &c, &d, NULL, &err));
    assert_int_equal(d.channels, 4);
    assert_int_equal(d.differing, 0);
    for (int p = 0; p < 4; p++)
        c.data[p * 4 + 3] = 200;
    assert_true(ab_imgdiff8(&c, &a, &d, NULL, &err));
    assert_near(d.max_abs, 55, 0);
    assert_int_equal(d.max_channel, 3);
    assert_near(d.mse, 55.0 * 55.0 / 4.0, 1e-9);
    assert_near(d.percent, 100, 0);

    /* Grey against RGB: the grey value is compared with each of R, G, B. */
    ab_image8 g;
    assert_true(ab_image8_init(&g, 2, 2, 1, &err));
    for (int p = 0; p < 4; p++)
        g.data[p] = a.data[p * 3];
    assert_true(ab_imgdiff8(&g, &a, &d, NULL, &err));
    /* pixel p: R equal; G = R + 10, B = R + 20 -> squares 100 + 400 per pixel */
    assert_near(d.max_abs, 20, 0);
    assert_near(d.mse, 4 * 500.0 / 12.0, 1e-9);

    /* Different sizes are a mismatch. */
    ab_image8 small;
    assert_true(ab_image8_init(&small, 1, 2, 3, &err));
    assert_false(ab_imgdiff8(&a, &small, &d, NULL, &err));
    assert_int_equal(err.code, AB_E_MISMATCH);
    ab_image8_free(&small);
    ab_image8_free(&g);
    ab_image8_free(&c);
    ab_image8_free(&a);
    ab_image8_free(&b);
}

static void test_diff_float_hand_computed(void **state)
{
    (void)state;
    ab_err err = {0};
    ab_image a, b;
    assert_true(ab_image_init(&a, 3, 1, &err));
    assert_true(ab_image_init(&b, 3, 1, &err));
    assert_int_equal(ab_image_add(&a, "Y", AB_PIX_FLOAT, &err), 0);
    assert_int_equal(ab_image_add(&a, "Z", AB_PIX_HALF, &err), 1);
    /* b holds them in the other order: matched by name. */
    assert_int_equal(ab_image_add(&b, "Z", AB_PIX_HALF, &err), 0);
    assert_int_equal(ab_image_add(&b, "Y", AB_PIX_FLOAT, &err), 1);
    float ya[3] = {0.5f, 1.0f, 2.0f}, yb[3] = {0.5f, 1.25f, 2.0f};
    memcpy(a.ch[0].data, ya, sizeof ya);
    memcpy(b.ch[1].data, yb, sizeof yb);
    uint16_t za[3] = {0x3c00, 0x4000, 0x3800}, zb[3] = {0x3c00, 0x4000, 0x3c00};
    memcpy(a.ch[1].data, za, sizeof za);
    memcpy(b.ch[0].data, zb, sizeof zb);
    /* differences: Y pixel 1 by 0.25; Z pixel 2 by 0.5 (0.5 against 1.0) */
    ab_imgdiff d;
    assert_true(ab_imgdiff_float(&a, &b, &d, NULL, &err));
    assert_near(d.max_abs, 0.5, 0);
    assert_int_equal(d.max_x, 2);
    assert_int_equal(d.max_channel, 1);
    assert_near(d.mse, (0.0625 + 0.25) / 6.0, 1e-15);
    assert_near(d.psnr, 10.0 * log10(6.0 / 0.3125), 1e-12);
    assert_int_equal(d.differing, 2);
    assert_near(d.percent, 200.0 / 3.0, 1e-12);

    /* NaN against NaN is equal, against a number an infinite difference. */
    ((float *)a.ch[0].data)[0] = NAN;
    ((float *)b.ch[1].data)[0] = NAN;
    assert_true(ab_imgdiff_float(&a, &b, &d, NULL, &err));
    assert_near(d.max_abs, 0.5, 0);
    ((float *)b.ch[1].data)[0] = 1.0f;
    assert_true(ab_imgdiff_float(&a, &b, &d, NULL, &err));
    assert_true(isinf(d.max_abs));
    assert_false(isnan(d.psnr));

    /* A channel only one image has is a mismatch. */
    ab_image c;
    assert_true(ab_image_init(&c, 3, 1, &err));
    assert_int_equal(ab_image_add(&c, "Y", AB_PIX_FLOAT, &err), 0);
    assert_false(ab_imgdiff_float(&a, &c, &d, NULL, &err));
    assert_int_equal(err.code, AB_E_MISMATCH);
    ab_image_free(&c);
    ab_image_free(&a);
    ab_image_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_half_conversions),
        cmocka_unit_test(test_exr_round_trip_is_bit_exact),
        cmocka_unit_test(test_exr_allocation_failures_are_clean),
        cmocka_unit_test(test_png_round_trip),
        cmocka_unit_test(test_diff8_hand_computed),
        cmocka_unit_test(test_diff_float_hand_computed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
