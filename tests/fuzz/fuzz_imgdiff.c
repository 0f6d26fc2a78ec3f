/* Image readers and the image comparison. The input is
 *   byte 0      bit 0: the two images are EXR (else PNG); bit 1: heatmaps
 *   bytes 1-2   where the first image ends (little-endian, modulo the rest)
 *   then        the first image's bytes, then the second's
 * Each image is read (a clean error, or an image within the size limits);
 * an image compared with itself differs nowhere (NaN equals NaN); two images
 * compare with finite, consistent metrics or MISMATCH. */
#include <math.h>

#include "render/imgdiff.h"
#include "tests/fuzz/fuzz.h"

static void fuzz_imgdiff_metrics(const ab_imgdiff *d, double peak)
{
    long px = (long)d->width * d->height;
    FUZZ_CHECK(d->max_abs >= 0 && d->mse >= 0 && !isnan(d->mse));
    FUZZ_CHECK(d->differing >= 0 && d->differing <= px);
    FUZZ_CHECK(d->percent >= 0 && d->percent <= 100);
    FUZZ_CHECK((d->differing == 0) == (d->max_abs == 0));
    if (d->max_abs == 0)
        FUZZ_CHECK(d->mse == 0 && d->psnr == INFINITY);
    else
        FUZZ_CHECK(d->max_x >= 0 && d->max_x < d->width && d->max_y >= 0 && d->max_y < d->height &&
                   d->max_channel >= 0 && d->max_channel < d->channels);
    if (peak == 255.0)
        FUZZ_CHECK(d->max_abs <= 255 && isfinite(d->psnr) == (d->max_abs > 0));
}

static void fuzz_imgdiff_heat(const ab_image8 *h, const ab_imgdiff *d)
{
    FUZZ_CHECK(h->width == d->width && h->height == d->height && h->channels == 3);
    unsigned sum = 0;
    size_t n = (size_t)h->width * (size_t)h->height * 3;
    for (size_t i = 0; i < n; i++)
        sum += h->data[i];
    (void)sum;
}

static void fuzz_imgdiff_png(const uint8_t *a, size_t na, const uint8_t *b, size_t nb, bool heat)
{
    ab_image8 x = {0}, y = {0}, h = {0};
    ab_err err;
    FUZZ_ERR(err);
    if (!ab_png_read(a, na, "a.png", &x, &err)) {
        FUZZ_CHECK_ERR(FUZZ_INPUT_ERROR(err.code), err);
        FUZZ_CHECK(x.data == NULL);
        return;
    }
    FUZZ_CHECK(x.width >= 1 && x.width <= AB_IMAGE_MAX_SIDE && x.height >= 1 &&
               x.height <= AB_IMAGE_MAX_SIDE && x.channels >= 1 && x.channels <= 4);
    ab_imgdiff d;
    FUZZ_CHECK(ab_imgdiff8(&x, &x, &d, heat ? &h : NULL, &err));
    fuzz_imgdiff_metrics(&d, 255.0);
    FUZZ_CHECK(d.max_abs == 0);
    if (heat) {
        fuzz_imgdiff_heat(&h, &d);
        ab_image8_free(&h);
    }
    FUZZ_ERR(err);
    if (nb && ab_png_read(b, nb, "b.png", &y, &err)) {
        if (ab_imgdiff8(&x, &y, &d, heat ? &h : NULL, &err)) {
            fuzz_imgdiff_metrics(&d, 255.0);
            if (heat)
                fuzz_imgdiff_heat(&h, &d);
        } else {
            FUZZ_CHECK(err.code == AB_E_MISMATCH);
        }
        ab_image8_free(&h);
        ab_image8_free(&y);
    }
    ab_image8_free(&x);
}

static void fuzz_imgdiff_exr(const uint8_t *a, size_t na, const uint8_t *b, size_t nb, bool heat)
{
    ab_image x, y;
    ab_image8 h = {0};
    ab_err err;
    FUZZ_ERR(err);
    if (!ab_exr_read(a, na, "a.exr", &x, &err)) {
        FUZZ_CHECK_ERR(FUZZ_INPUT_ERROR(err.code), err);
        FUZZ_CHECK(x.nchannels == 0);
        return;
    }
    FUZZ_CHECK(x.width >= 1 && x.width <= AB_IMAGE_MAX_SIDE && x.height >= 1 &&
               x.height <= AB_IMAGE_MAX_SIDE && x.nchannels >= 0 &&
               x.nchannels <= AB_IMAGE_MAX_CHANNELS);
    ab_imgdiff d;
    FUZZ_CHECK(ab_imgdiff_float(&x, &x, &d, heat ? &h : NULL, &err));
    fuzz_imgdiff_metrics(&d, 1.0);
    FUZZ_CHECK(d.max_abs == 0);
    if (heat) {
        fuzz_imgdiff_heat(&h, &d);
        ab_image8_free(&h);
    }
    FUZZ_ERR(err);
    if (nb && ab_exr_read(b, nb, "b.exr", &y, &err)) {
        if (ab_imgdiff_float(&x, &y, &d, heat ? &h : NULL, &err)) {
            fuzz_imgdiff_metrics(&d, 1.0);
            if (heat)
                fuzz_imgdiff_heat(&h, &d);
        } else {
            FUZZ_CHECK(err.code == AB_E_MISMATCH);
        }
        ab_image8_free(&h);
        ab_image_free(&y);
    }
    ab_image_free(&x);
}

FUZZ_TARGET(imgdiff)
{
    if (size < 3)
        return 0;
    unsigned mode = data[0];
    size_t rest = size - 3;
    size_t split = rest ? ((size_t)data[1] | (size_t)data[2] << 8) % (rest + 1) : 0;
    const uint8_t *a = data + 3, *b = a + split;
    size_t na = split, nb = rest - split;
    if (mode & 1)
        fuzz_imgdiff_exr(a, na, b, nb, mode & 2);
    else
        fuzz_imgdiff_png(a, na, b, nb, mode & 2);
    return 0;
}
