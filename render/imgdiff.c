#include "render/imgdiff.h"

#include "core/arena.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* One channel value of a PNG image in the common layout `C` (1 grey, 2
 * grey+alpha, 3 RGB, 4 RGBA), on the 16-bit scale (0..65535: an 8-bit
 * value v is v * 257, as a 16-bit PNG writes it), so that 8- and 16-bit
 * images compare alike. */
static int value16(const ab_image8 *im, size_t px, int C, int c)
{
    size_t at = px * (size_t)im->channels;
    int n = im->channels, k = c;
    bool has_alpha_target = C == 2 || C == 4;
    if (has_alpha_target && c == C - 1) { /* alpha */
        if (n != 2 && n != 4)
            return 65535;
        k = n - 1;
    } else if (n <= 2) { /* grey source: same value in every colour channel */
        k = 0;
    }
    return im->data16 ? im->data16[at + (size_t)k] : im->data[at + (size_t)k] * 257;
}

/* Dark red through red and yellow to white, t in [0, 1]. */
static void ramp(double t, uint8_t rgb[3])
{
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double r = t < 1.0 / 3 ? 0.35 + 0.65 * 3 * t : 1.0;
    double g = t < 1.0 / 3 ? 0.0 : t < 2.0 / 3 ? (t - 1.0 / 3) * 3 : 1.0;
    double b = t < 2.0 / 3 ? 0.0 : (t - 2.0 / 3) * 3;
    rgb[0] = (uint8_t)lround(r * 255);
    rgb[1] = (uint8_t)lround(g * 255);
    rgb[2] = (uint8_t)lround(b * 255);
}

static void finish(ab_imgdiff *out, double sq_sum, double peak)
{
    size_t n = (size_t)out->width * (size_t)out->height;
    double count = (double)n * (double)out->channels;
    out->mse = count > 0 ? sq_sum / count : 0;
    if (!isfinite(out->mse))
        out->psnr = -INFINITY;
    else if (out->mse <= 0)
        out->psnr = INFINITY;
    else
        out->psnr = 10.0 * log10(peak * peak / out->mse);
    out->percent = n ? 100.0 * (double)out->differing / (double)n : 0;
}

/* Paints pixel px of the heatmap: grey `bg` (0..1) when d == 0, else the
 * ramp at d / max. */
static void paint(ab_image8 *hm, size_t px, double bg, double d, double max)
{
    uint8_t *p = hm->data + px * 3;
    if (d == 0) {
        uint8_t g = (uint8_t)lround(bg * 0.3 * 255);
        p[0] = p[1] = p[2] = g;
        return;
    }
    double t = max > 0 && isfinite(max) ? d / max : 1.0;
    ramp(0.25 + 0.75 * (isfinite(t) ? t : 1.0), p);
}

bool ab_imgdiff8(const ab_image8 *a, const ab_image8 *b, ab_imgdiff *out, ab_image8 *heatmap,
                 ab_err *err)
{
    memset(out, 0, sizeof *out);
    if (heatmap)
        memset(heatmap, 0, sizeof *heatmap);
    if (a->width != b->width || a->height != b->height)
        return ab_err_set(err, AB_E_MISMATCH, NULL, 0, 0, "sizes differ: %dx%d and %dx%d",
                          a->width, a->height, b->width, b->height);
    bool alpha = a->channels % 2 == 0 || b->channels % 2 == 0;
    bool colour = a->channels >= 3 || b->channels >= 3;
    int C = (colour ? 3 : 1) + (alpha ? 1 : 0);
    out->width = a->width;
    out->height = a->height;
    out->channels = C;
    size_t n = (size_t)a->width * (size_t)a->height;
    /* Per-pixel largest difference, for the heatmap's second pass. */
    uint8_t *pd = NULL;
    if (heatmap) {
        if (!ab_image8_init(heatmap, a->width, a->height, 3, err))
            return false;
        pd = ab_mem_alloc(n);
        if (!pd) {
            ab_image8_free(heatmap);
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the heatmap");
        }
    }
    /* differences on the 16-bit scale, reported on the 8-bit one */
    double sq = 0;
    int maxd = 0;
    for (size_t i = 0; i < n; i++) {
        int pmax = 0;
        for (int c = 0; c < C; c++) {
            int d = abs(value16(a, i, C, c) - value16(b, i, C, c));
            sq += (double)d * d;
            if (d > pmax)
                pmax = d;
            if (d > maxd) {
                maxd = d;
                out->max_x = (int)(i % (size_t)a->width);
                out->max_y = (int)(i / (size_t)a->width);
                out->max_channel = c;
            }
        }
        if (pmax)
            out->differing++;
        if (pd) /* in 8-bit steps, rounded up: the least difference stays visible */
            pd[i] = (uint8_t)((pmax + 256) / 257);
    }
    out->max_abs = maxd / 257.0;
    finish(out, sq / (257.0 * 257.0), 255.0);
    if (heatmap) {
        for (size_t i = 0; i < n; i++) {
            double bg;
            if (C >= 3)
                bg = (0.2126 * value16(a, i, C, 0) + 0.7152 * value16(a, i, C, 1) +
                      0.0722 * value16(a, i, C, 2)) / 65535.0;
            else
                bg = value16(a, i, C, 0) / 65535.0;
            paint(heatmap, i, bg, pd[i], (maxd + 256) / 257);
        }
        ab_mem_free(pd);
    }
    return true;
}

/* |x - y| with the NaN and infinity rules from the header. */
static double fdiff(double x, double y)
{
    if (isnan(x) || isnan(y))
        return isnan(x) && isnan(y) ? 0 : INFINITY;
    if (x == y) /* also equal infinities */
        return 0;
    return fabs(x - y);
}

bool ab_imgdiff_float(const ab_image *a, const ab_image *b, ab_imgdiff *out, ab_image8 *heatmap,
                      ab_err *err)
{
    memset(out, 0, sizeof *out);
    if (heatmap)
        memset(heatmap, 0, sizeof *heatmap);
    if (a->width != b->width || a->height != b->height)
        return ab_err_set(err, AB_E_MISMATCH, NULL, 0, 0, "sizes differ: %dx%d and %dx%d",
                          a->width, a->height, b->width, b->height);
    int map[AB_IMAGE_MAX_CHANNELS];
    for (int c = 0; c < a->nchannels; c++) {
        map[c] = ab_image_find(b, a->ch[c].name);
        if (map[c] < 0)
            return ab_err_set(err, AB_E_MISMATCH, NULL, 0, 0,
                              "channel '%s' is only in the first image", a->ch[c].name);
    }
    for (int c = 0; c < b->nchannels; c++)
        if (ab_image_find(a, b->ch[c].name) < 0)
            return ab_err_set(err, AB_E_MISMATCH, NULL, 0, 0,
                              "channel '%s' is only in the second image", b->ch[c].name);
    out->width = a->width;
    out->height = a->height;
    out->channels = a->nchannels;
    size_t n = (size_t)a->width * (size_t)a->height;
    double *pd = NULL;
    if (heatmap) {
        if (!ab_image8_init(heatmap, a->width, a->height, 3, err))
            return false;
        pd = ab_mem_alloc(n * sizeof *pd);
        if (!pd) {
            ab_image8_free(heatmap);
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the heatmap");
        }
    }
    double sq = 0, maxd = 0;
    bool first = true;
    for (size_t i = 0; i < n; i++) {
        double pmax = 0;
        for (int c = 0; c < a->nchannels; c++) {
            double d = fdiff(ab_image_get(a, c, i), ab_image_get(b, map[c], i));
            sq += d * d;
            if (d > pmax)
                pmax = d;
            if (d > maxd || (first && d > 0)) {
                maxd = d;
                first = false;
                out->max_x = (int)(i % (size_t)a->width);
                out->max_y = (int)(i / (size_t)a->width);
                out->max_channel = c;
            }
        }
        if (pmax > 0)
            out->differing++;
        if (pd)
            pd[i] = pmax;
    }
    out->max_abs = maxd;
    finish(out, sq, 1.0);
    if (heatmap) {
        int r = ab_image_find(a, "R"), g = ab_image_find(a, "G"), bl = ab_image_find(a, "B");
        int y = ab_image_find(a, "Y");
        for (size_t i = 0; i < n; i++) {
            double l = 0;
            if (r >= 0 && g >= 0 && bl >= 0)
                l = 0.2126 * ab_image_get(a, r, i) + 0.7152 * ab_image_get(a, g, i) +
                    0.0722 * ab_image_get(a, bl, i);
            else if (y >= 0)
                l = ab_image_get(a, y, i);
            else if (a->nchannels > 0)
                l = ab_image_get(a, 0, i);
            l = isfinite(l) && l > 0 ? l / (1.0 + l) : 0; /* squeeze HDR into 0..1 */
            paint(heatmap, i, l, pd[i], maxd);
        }
        ab_mem_free(pd);
    }
    return true;
}
