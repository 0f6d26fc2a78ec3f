/* Writes the seed inputs of fuzz_imgdiff (testdata/fuzz/fuzz_imgdiff/):
 * pairs of small PNG and EXR images in the target's input layout
 * (mode byte, 16-bit split, first image, second image). PNGs come from the
 * project's encoder; EXRs from OpenEXR's C core directly, so that tiled
 * files, other compressions, float and half channels and data windows that
 * do not start at 0 are among them. Not built by make; regenerate with
 *   make BUILD=build && cc -std=c11 -I. -D_POSIX_C_SOURCE=200809L \
 *     -isystem /usr/include/OpenEXR tests/fuzz/gen_seeds.c build/libanimbake.a \
 *     -lOpenEXRCore-3_1 -lm -o /tmp/gen_seeds && /tmp/gen_seeds testdata/fuzz/fuzz_imgdiff */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <openexr.h>

#include "core/arena.h"
#include "render/image.h"

typedef struct {
    unsigned char *p;
    size_t n, cap;
} buf;

static void put(buf *b, const void *p, size_t n)
{
    if (b->n + n > b->cap) {
        b->cap = (b->n + n) * 2;
        b->p = realloc(b->p, b->cap);
        if (!b->p)
            abort();
    }
    memcpy(b->p + b->n, p, n);
    b->n += n;
}

static int64_t wr(exr_const_context_t c, void *user, const void *p, uint64_t n, uint64_t off,
                  exr_stream_error_func_ptr_t e)
{
    (void)c;
    (void)e;
    buf *b = user;
    if (off + n > b->cap) {
        b->cap = (size_t)(off + n) * 2;
        b->p = realloc(b->p, b->cap);
        if (!b->p)
            abort();
    }
    memcpy(b->p + off, p, n);
    if (off + n > b->n)
        b->n = (size_t)(off + n);
    return (int64_t)n;
}

/* An EXR of w x h pixels at data window origin (x0, y0); channels named by
 * the letters of `names`, half where `types` has 'h', else float. */
static buf exr(int w, int h, int x0, int y0, const char *names, const char *types, int tiled,
               exr_compression_t comp, int seed)
{
    buf b = {0};
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.user_data = &b;
    init.write_fn = wr;
    exr_context_t ctx;
    if (exr_start_write(&ctx, "seed.exr", EXR_WRITE_FILE_DIRECTLY, &init))
        abort();
    int part;
    exr_add_part(ctx, "", tiled ? EXR_STORAGE_TILED : EXR_STORAGE_SCANLINE, &part);
    exr_initialize_required_attr_simple(ctx, part, w, h, comp);
    exr_attr_box2i_t dw = {.min = {.x = x0, .y = y0}, .max = {.x = x0 + w - 1, .y = y0 + h - 1}};
    exr_set_data_window(ctx, part, &dw);
    exr_set_display_window(ctx, part, &dw);
    int nc = (int)strlen(names);
    for (int c = 0; c < nc; c++) {
        char nm[2] = {names[c], 0};
        exr_add_channel(ctx, part, nm, types[c] == 'h' ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT,
                        EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    }
    if (tiled)
        exr_set_tile_descriptor(ctx, part, 2, 3, EXR_TILE_ONE_LEVEL, EXR_TILE_ROUND_DOWN);
    if (exr_write_header(ctx))
        abort();
    /* Pixel data: float planes, converted per channel. */
    float *fp = malloc(sizeof(float) * (size_t)(w * h * nc));
    uint16_t *hp = malloc(sizeof(uint16_t) * (size_t)(w * h * nc));
    for (int i = 0; i < w * h * nc; i++) {
        float v = (float)sin(i * 0.7 + seed) * 2.0f;
        if (seed == 3 && i == 1)
            v = NAN;
        if (seed == 3 && i == 2)
            v = INFINITY;
        fp[i] = v;
        hp[i] = ab_half_from_float(v);
    }
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    int started = 0;
    int tw = tiled ? 2 : w, th = tiled ? 3 : 0;
    int32_t lines = 1;
    if (!tiled)
        exr_get_scanlines_per_chunk(ctx, part, &lines);
    if (!tiled)
        th = lines;
    for (int ty = 0; ty * th < h; ty++)
        for (int tx = 0; tx * tw < w; tx++) {
            exr_chunk_info_t ci;
            if (tiled ? exr_write_tile_chunk_info(ctx, part, tx, ty, 0, 0, &ci)
                      : exr_write_scanline_chunk_info(ctx, part, y0 + ty * th, &ci))
                abort();
            if (!started ? exr_encoding_initialize(ctx, part, &ci, &enc)
                         : exr_encoding_update(ctx, part, &ci, &enc))
                abort();
            for (int c = 0; c < enc.channel_count; c++) {
                exr_coding_channel_info_t *cc = &enc.channels[c];
                int idx = (int)(strchr(names, cc->channel_name[0]) - names);
                int half = types[idx] == 'h';
                int bpe = half ? 2 : 4;
                cc->user_bytes_per_element = (int16_t)bpe;
                cc->user_data_type = half ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT;
                cc->user_pixel_stride = bpe;
                cc->user_line_stride = bpe * w;
                size_t at = (size_t)idx * (size_t)(w * h) + (size_t)(ty * th) * (size_t)w +
                            (size_t)(tx * tw);
                cc->encode_from_ptr =
                    half ? (const uint8_t *)(hp + at) : (const uint8_t *)(fp + at);
            }
            if (!started && exr_encoding_choose_default_routines(ctx, part, &enc))
                abort();
            started = 1;
            if (exr_encoding_run(ctx, part, &enc))
                abort();
        }
    if (started)
        exr_encoding_destroy(ctx, &enc);
    if (exr_finish(&ctx))
        abort();
    free(fp);
    free(hp);
    return b;
}

static buf png(int w, int h, int ch, int seed)
{
    ab_image8 im;
    if (!ab_image8_init(&im, w, h, ch, NULL))
        abort();
    for (int i = 0; i < w * h * ch; i++)
        im.data[i] = (uint8_t)(i * 37 + seed * 11);
    unsigned char *p;
    size_t n;
    if (!ab_png_encode(&im, &p, &n, NULL))
        abort();
    buf b = {0};
    put(&b, p, n);
    ab_mem_free(p);
    ab_image8_free(&im);
    return b;
}

static void pair(const char *dir, const char *name, int mode, buf a, buf b)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    if (!f)
        abort();
    unsigned char head[3] = {(unsigned char)mode, (unsigned char)(a.n & 255),
                             (unsigned char)(a.n >> 8)};
    fwrite(head, 1, 3, f);
    fwrite(a.p, 1, a.n, f);
    fwrite(b.p, 1, b.n, f);
    fclose(f);
    free(a.p);
    free(b.p);
}

int main(int argc, char **argv)
{
    const char *d = argc > 1 ? argv[1] : ".";
    pair(d, "png_rgb_rgba", 2, png(4, 3, 3, 1), png(4, 3, 4, 2));
    pair(d, "png_grey_ga", 0, png(1, 1, 1, 1), png(1, 1, 2, 1));
    pair(d, "png_same", 2, png(5, 2, 4, 7), png(5, 2, 4, 7));
    pair(d, "png_sizes", 0, png(2, 2, 3, 1), png(3, 2, 3, 1));
    pair(d, "exr_zip_half", 3, exr(5, 4, 0, 0, "RGBA", "hhhh", 0, EXR_COMPRESSION_ZIP, 1),
         exr(5, 4, 0, 0, "RGBA", "hhhh", 0, EXR_COMPRESSION_ZIP, 2));
    pair(d, "exr_none_float", 1, exr(3, 3, -2, 5, "RGB", "fff", 0, EXR_COMPRESSION_NONE, 1),
         exr(3, 3, 0, 0, "RGB", "fff", 0, EXR_COMPRESSION_RLE, 1));
    pair(d, "exr_tiled_mixed", 3, exr(5, 7, 1, 1, "YAZ", "hff", 1, EXR_COMPRESSION_PIZ, 3),
         exr(5, 7, 0, 0, "YAZ", "hff", 1, EXR_COMPRESSION_NONE, 3));
    pair(d, "exr_zips_names", 1, exr(2, 17, 0, 0, "BGRX", "hfhf", 0, EXR_COMPRESSION_ZIPS, 4),
         exr(2, 17, 0, 0, "BGRY", "hfhf", 0, EXR_COMPRESSION_PXR24, 4));
    pair(d, "exr_b44", 3, exr(4, 4, 0, 0, "RGB", "hhh", 0, EXR_COMPRESSION_B44, 5),
         exr(4, 4, 0, 0, "RGB", "hhh", 1, EXR_COMPRESSION_RLE, 5));
    return 0;
}
