#include "render/image.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include <openexr.h>

#include "core/arena.h"

/* The stb implementations are compiled in render/stb.c. */
#define STBI_NO_STDIO
#define STBI_ONLY_PNG
#define STBI_NO_LINEAR
#define STBI_NO_HDR
#include <stb_image.h>
#define STBI_WRITE_NO_STDIO
#include <stb_image_write.h>

/* ---- half floats ------------------------------------------------------ */

float ab_half_to_float(uint16_t h)
{
    uint32_t sign = (uint32_t)(h >> 15) << 31;
    uint32_t e = (h >> 10) & 0x1f;
    uint32_t m = h & 0x3ff;
    uint32_t bits;
    if (e == 0) {
        if (m == 0) {
            bits = sign;
        } else { /* subnormal: normalise */
            int shift = 0;
            while (!(m & 0x400)) {
                m <<= 1;
                shift++;
            }
            m &= 0x3ff;
            bits = sign | ((uint32_t)(127 - 15 + 1 - shift) << 23) | (m << 13);
        }
    } else if (e == 31) {
        bits = sign | 0x7f800000u | (m << 13);
    } else {
        bits = sign | ((e + 127 - 15) << 23) | (m << 13);
    }
    float f;
    memcpy(&f, &bits, sizeof f);
    return f;
}

uint16_t ab_half_from_float(float f)
{
    uint32_t x;
    memcpy(&x, &f, sizeof x);
    uint16_t sign = (uint16_t)((x >> 16) & 0x8000);
    uint32_t ax = x & 0x7fffffffu;
    if (ax >= 0x7f800000u) /* inf or NaN (NaN keeps a mantissa bit) */
        return (uint16_t)(sign | 0x7c00 | (ax > 0x7f800000u ? 0x200 : 0));
    if (ax >= 0x477ff000u) /* rounds to >= 65520: infinity */
        return (uint16_t)(sign | 0x7c00);
    if (ax < 0x38800000u) { /* below the smallest normal half: subnormal or zero */
        if (ax < 0x33000000u) /* below half the smallest subnormal */
            return sign;
        uint32_t e = ax >> 23;
        uint32_t m = (ax & 0x7fffff) | 0x800000;
        uint32_t shift = 126 - e; /* 14..24 */
        uint32_t q = m >> shift;
        uint32_t rem = m & ((1u << shift) - 1);
        uint32_t halfway = 1u << (shift - 1);
        if (rem > halfway || (rem == halfway && (q & 1)))
            q++;
        return (uint16_t)(sign | q);
    }
    uint32_t e = (ax >> 23) - 127 + 15;
    uint32_t m = ax & 0x7fffff;
    uint32_t q = (e << 10) | (m >> 13);
    uint32_t rem = m & 0x1fff;
    if (rem > 0x1000 || (rem == 0x1000 && (q & 1)))
        q++; /* may carry into the exponent, which is still right */
    return (uint16_t)(sign | q);
}

/* ---- images in memory -------------------------------------------------- */

bool ab_image_init(ab_image *im, int width, int height, ab_err *err)
{
    memset(im, 0, sizeof *im);
    if (width <= 0 || height <= 0 || width > AB_IMAGE_MAX_SIDE || height > AB_IMAGE_MAX_SIDE)
        return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0,
                          "image size %dx%d is outside 1..%d on each side", width, height,
                          AB_IMAGE_MAX_SIDE);
    im->width = width;
    im->height = height;
    return true;
}

int ab_image_find(const ab_image *im, const char *name)
{
    for (int c = 0; c < im->nchannels; c++)
        if (strcmp(im->ch[c].name, name) == 0)
            return c;
    return -1;
}

int ab_image_add(ab_image *im, const char *name, ab_pixtype type, ab_err *err)
{
    if (im->nchannels >= AB_IMAGE_MAX_CHANNELS) {
        ab_err_set(err, AB_E_LIMIT, NULL, 0, 0, "more than %d channels", AB_IMAGE_MAX_CHANNELS);
        return -1;
    }
    size_t nl = strlen(name);
    if (nl == 0 || nl > AB_IMAGE_MAX_NAME) {
        ab_err_set(err, AB_E_LIMIT, NULL, 0, 0, "channel name '%s' is empty or longer than %d bytes",
                   name, AB_IMAGE_MAX_NAME);
        return -1;
    }
    if (ab_image_find(im, name) >= 0) {
        ab_err_set(err, AB_E_DUPLICATE, NULL, 0, 0, "channel '%s' twice", name);
        return -1;
    }
    size_t n, bytes, have = 0;
    for (int c = 0; c < im->nchannels; c++)
        have += (size_t)im->width * (size_t)im->height * (im->ch[c].type == AB_PIX_HALF ? 2u : 4u);
    if (!ab_mul_size((size_t)im->width, (size_t)im->height, &n) ||
        !ab_mul_size(n, type == AB_PIX_HALF ? 2 : 4, &bytes) || bytes > AB_IMAGE_MAX_BYTES - have) {
        ab_err_set(err, AB_E_LIMIT, NULL, 0, 0,
                   "%dx%d image with channel '%s' needs more than %zu bytes of pixels", im->width,
                   im->height, name, AB_IMAGE_MAX_BYTES);
        return -1;
    }
    void *data = ab_mem_alloc(bytes);
    if (!data) {
        ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for channel '%s'", name);
        return -1;
    }
    memset(data, 0, bytes);
    ab_image_channel *ch = &im->ch[im->nchannels];
    memcpy(ch->name, name, nl + 1);
    ch->type = type;
    ch->data = data;
    return im->nchannels++;
}

float ab_image_get(const ab_image *im, int c, size_t i)
{
    const ab_image_channel *ch = &im->ch[c];
    if (ch->type == AB_PIX_HALF)
        return ab_half_to_float(((const uint16_t *)ch->data)[i]);
    return ((const float *)ch->data)[i];
}

void ab_image_free(ab_image *im)
{
    for (int c = 0; c < im->nchannels; c++)
        ab_mem_free(im->ch[c].data);
    memset(im, 0, sizeof *im);
}

bool ab_image8_init(ab_image8 *im, int width, int height, int channels, ab_err *err)
{
    memset(im, 0, sizeof *im);
    if (width <= 0 || height <= 0 || width > AB_IMAGE_MAX_SIDE || height > AB_IMAGE_MAX_SIDE ||
        channels < 1 || channels > 4)
        return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0,
                          "image size %dx%d (%d channels) is outside 1..%d on each side", width,
                          height, channels, AB_IMAGE_MAX_SIDE);
    size_t n = (size_t)width * (size_t)height * (size_t)channels;
    im->data = ab_mem_alloc(n);
    if (!im->data)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for a %dx%d image", width,
                          height);
    memset(im->data, 0, n);
    im->width = width;
    im->height = height;
    im->channels = channels;
    return true;
}

void ab_image8_free(ab_image8 *im)
{
    ab_mem_free(im->data);
    ab_mem_free(im->data16);
    memset(im, 0, sizeof *im);
}

bool ab_image_is_png(const void *bytes, size_t len)
{
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    return len >= 8 && memcmp(bytes, sig, 8) == 0;
}

bool ab_image_is_exr(const void *bytes, size_t len)
{
    static const unsigned char sig[4] = {0x76, 0x2f, 0x31, 0x01};
    return len >= 4 && memcmp(bytes, sig, 4) == 0;
}

/* ---- EXR --------------------------------------------------------------- */

/* A growable memory file for the EXR writer (it writes at offsets: the
 * chunk table is filled in last). */
typedef struct {
    unsigned char *buf;
    size_t len, cap;
    int failed;
} memfile;

static int64_t mem_write(exr_const_context_t ctxt, void *user, const void *buffer, uint64_t sz,
                         uint64_t offset, exr_stream_error_func_ptr_t error_cb)
{
    memfile *m = user;
    if (offset > SIZE_MAX / 2 || sz > SIZE_MAX / 2 - offset) {
        m->failed = 1;
        return error_cb(ctxt, EXR_ERR_WRITE_IO, "EXR too large"), -1;
    }
    size_t end = (size_t)(offset + sz);
    if (end > m->cap) {
        size_t ncap = m->cap ? m->cap : 1 << 16;
        while (ncap < end)
            ncap *= 2;
        unsigned char *nb = ab_mem_realloc(m->buf, ncap);
        if (!nb) {
            m->failed = 1;
            return error_cb(ctxt, EXR_ERR_OUT_OF_MEMORY, "out of memory"), -1;
        }
        m->buf = nb;
        m->cap = ncap;
    }
    if (offset > m->len) /* a gap: zero it so the bytes are deterministic */
        memset(m->buf + m->len, 0, (size_t)offset - m->len);
    memcpy(m->buf + offset, buffer, (size_t)sz);
    if (end > m->len)
        m->len = end;
    return (int64_t)sz;
}

typedef struct {
    const unsigned char *buf;
    size_t len;
} memread;

static int64_t mem_read(exr_const_context_t ctxt, void *user, void *buffer, uint64_t sz,
                        uint64_t offset, exr_stream_error_func_ptr_t error_cb)
{
    (void)ctxt;
    (void)error_cb;
    const memread *m = user;
    if (offset >= m->len)
        return 0;
    uint64_t n = m->len - offset < sz ? m->len - offset : sz;
    memcpy(buffer, m->buf + offset, (size_t)n);
    return (int64_t)n;
}

static int64_t mem_size(exr_const_context_t ctxt, void *user)
{
    (void)ctxt;
    return (int64_t)((const memread *)user)->len;
}

/* The library reports through a callback; keep the first message. */
typedef struct {
    char msg[256];
} exr_msg;

static _Thread_local exr_msg *exr_msg_sink;

static void exr_on_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)ctxt;
    if (exr_msg_sink && !exr_msg_sink->msg[0])
        snprintf(exr_msg_sink->msg, sizeof exr_msg_sink->msg, "%s (%s)", msg ? msg : "",
                 exr_get_error_code_as_string(code));
}

static void *exr_alloc(size_t n) { return ab_mem_alloc(n); }
static void exr_free(void *p) { ab_mem_free(p); }

static bool exr_fail(ab_err *err, const char *path, exr_result_t rv, const exr_msg *m,
                     const char *what)
{
    return ab_err_set(err, rv == EXR_ERR_OUT_OF_MEMORY ? AB_E_NOMEM : AB_E_FAILED, path, 0, 0,
                      "%s: %s", what, m->msg[0] ? m->msg : exr_get_default_error_message(rv));
}

/* Reading: a failure is bad input (a read past the end: input ends early). */
static bool exr_read_fail(ab_err *err, const char *path, exr_result_t rv, const exr_msg *m)
{
    ab_errcode code = rv == EXR_ERR_OUT_OF_MEMORY ? AB_E_NOMEM
                      : rv == EXR_ERR_READ_IO     ? AB_E_TRUNCATED
                                                  : AB_E_SYNTAX;
    return ab_err_set(err, code, path, 0, 0, "cannot read EXR: %s",
                      m->msg[0] ? m->msg : exr_get_default_error_message(rv));
}

bool ab_exr_encode(const ab_image *im, unsigned char **bytes, size_t *len, ab_err *err)
{
    *bytes = NULL;
    *len = 0;
    if (im->width <= 0 || im->height <= 0 || im->nchannels <= 0)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "EXR image has no pixels or no channels");
    memfile mf = {0};
    exr_msg msg = {{0}};
    exr_msg_sink = &msg;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = exr_on_error;
    init.alloc_fn = exr_alloc;
    init.free_fn = exr_free;
    init.user_data = &mf;
    init.write_fn = mem_write;
    exr_context_t ctx = NULL;
    exr_result_t rv = exr_start_write(&ctx, "memory.exr", EXR_WRITE_FILE_DIRECTLY, &init);
    bool ok = rv == EXR_ERR_SUCCESS;
    int part = 0;
    if (ok)
        ok = (rv = exr_add_part(ctx, "", EXR_STORAGE_SCANLINE, &part)) == EXR_ERR_SUCCESS;
    if (ok)
        ok = (rv = exr_initialize_required_attr_simple(ctx, part, im->width, im->height,
                                                       EXR_COMPRESSION_ZIP)) == EXR_ERR_SUCCESS;
    for (int c = 0; ok && c < im->nchannels; c++) {
        exr_pixel_type_t t = im->ch[c].type == AB_PIX_HALF ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT;
        ok = (rv = exr_add_channel(ctx, part, im->ch[c].name, t, EXR_PERCEPTUALLY_LOGARITHMIC, 1,
                                   1)) == EXR_ERR_SUCCESS;
    }
    if (ok)
        ok = (rv = exr_set_zip_compression_level(ctx, part, 4)) == EXR_ERR_SUCCESS;
    if (ok)
        ok = (rv = exr_write_header(ctx)) == EXR_ERR_SUCCESS;
    int32_t nchunks = 0, lines = 0;
    if (ok)
        ok = (rv = exr_get_chunk_count(ctx, part, &nchunks)) == EXR_ERR_SUCCESS &&
             (rv = exr_get_scanlines_per_chunk(ctx, part, &lines)) == EXR_ERR_SUCCESS;
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    bool enc_init = false;
    for (int32_t k = 0; ok && k < nchunks; k++) {
        int y = k * lines;
        exr_chunk_info_t ci;
        ok = (rv = exr_write_scanline_chunk_info(ctx, part, y, &ci)) == EXR_ERR_SUCCESS;
        if (!ok)
            break;
        if (!enc_init) {
            ok = (rv = exr_encoding_initialize(ctx, part, &ci, &enc)) == EXR_ERR_SUCCESS;
            enc_init = ok;
        } else {
            ok = (rv = exr_encoding_update(ctx, part, &ci, &enc)) == EXR_ERR_SUCCESS;
        }
        for (int c = 0; ok && c < enc.channel_count; c++) {
            exr_coding_channel_info_t *cc = &enc.channels[c];
            int idx = ab_image_find(im, cc->channel_name);
            if (idx < 0) {
                ok = false;
                rv = EXR_ERR_INVALID_ARGUMENT;
                break;
            }
            int bpe = im->ch[idx].type == AB_PIX_HALF ? 2 : 4;
            cc->user_bytes_per_element = (int16_t)bpe;
            cc->user_data_type = im->ch[idx].type == AB_PIX_HALF ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT;
            cc->user_pixel_stride = bpe;
            cc->user_line_stride = bpe * im->width;
            cc->encode_from_ptr =
                (const uint8_t *)im->ch[idx].data + (size_t)(ci.start_y) * (size_t)im->width * (size_t)bpe;
        }
        if (ok && k == 0)
            ok = (rv = exr_encoding_choose_default_routines(ctx, part, &enc)) == EXR_ERR_SUCCESS;
        if (ok)
            ok = (rv = exr_encoding_run(ctx, part, &enc)) == EXR_ERR_SUCCESS;
    }
    if (enc_init)
        exr_encoding_destroy(ctx, &enc);
    exr_result_t frv = ctx ? exr_finish(&ctx) : EXR_ERR_SUCCESS;
    if (ok && frv != EXR_ERR_SUCCESS) {
        ok = false;
        rv = frv;
    }
    exr_msg_sink = NULL;
    if (!ok || mf.failed) {
        ab_mem_free(mf.buf);
        if (mf.failed && rv == EXR_ERR_SUCCESS)
            rv = EXR_ERR_OUT_OF_MEMORY;
        return exr_fail(err, NULL, rv, &msg, "cannot encode EXR");
    }
    *bytes = mf.buf;
    *len = mf.len;
    return true;
}

bool ab_exr_write(ab_out *out, const ab_image *im, ab_err *err)
{
    unsigned char *b;
    size_t n;
    if (!ab_exr_encode(im, &b, &n, err))
        return false;
    bool ok = ab_out_write(out, b, n, err);
    ab_mem_free(b);
    return ok;
}

/* Binds every channel of one decoded chunk to the image (by name) at
 * pixel (x0, y0) and runs the decoder. */
static exr_result_t decode_chunk(exr_context_t ctx, exr_chunk_info_t *ci, exr_decode_pipeline_t *dec,
                                 bool *dec_init, ab_image *im, int x0, int y0)
{
    exr_result_t rv;
    if (!*dec_init) {
        rv = exr_decoding_initialize(ctx, 0, ci, dec);
        if (rv != EXR_ERR_SUCCESS)
            return rv;
        *dec_init = true;
    } else {
        rv = exr_decoding_update(ctx, 0, ci, dec);
        if (rv != EXR_ERR_SUCCESS)
            return rv;
    }
    for (int c = 0; c < dec->channel_count; c++) {
        exr_coding_channel_info_t *cc = &dec->channels[c];
        int idx = ab_image_find(im, cc->channel_name);
        if (idx < 0)
            return EXR_ERR_INVALID_ARGUMENT;
        int bpe = im->ch[idx].type == AB_PIX_HALF ? 2 : 4;
        cc->user_bytes_per_element = (int16_t)bpe;
        cc->user_data_type = im->ch[idx].type == AB_PIX_HALF ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT;
        cc->user_pixel_stride = bpe;
        cc->user_line_stride = bpe * im->width;
        cc->decode_to_ptr = (uint8_t *)im->ch[idx].data +
                            ((size_t)y0 * (size_t)im->width + (size_t)x0) * (size_t)bpe;
    }
    rv = exr_decoding_choose_default_routines(ctx, 0, dec);
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    return exr_decoding_run(ctx, 0, dec);
}

/* Reads every chunk's table entry and header (OpenEXR checks that each
 * lies inside the file) without decoding anything. */
static bool chunks_in_file(exr_context_t ctx, exr_storage_t storage, const exr_attr_box2i_t *dw,
                           exr_result_t *rv)
{
    exr_chunk_info_t ci;
    if (storage == EXR_STORAGE_SCANLINE) {
        int32_t lines = 0;
        if ((*rv = exr_get_scanlines_per_chunk(ctx, 0, &lines)) != EXR_ERR_SUCCESS || lines <= 0)
            return false;
        for (int64_t y = dw->min.y; y <= dw->max.y; y += lines)
            if ((*rv = exr_read_scanline_chunk_info(ctx, 0, (int)y, &ci)) != EXR_ERR_SUCCESS)
                return false;
        return true;
    }
    int32_t tw = 0, th = 0;
    if ((*rv = exr_get_tile_sizes(ctx, 0, 0, 0, &tw, &th)) != EXR_ERR_SUCCESS || tw <= 0 || th <= 0)
        return false;
    int64_t w = (int64_t)dw->max.x - dw->min.x + 1, h = (int64_t)dw->max.y - dw->min.y + 1;
    for (int64_t ty = 0; ty < (h + th - 1) / th; ty++)
        for (int64_t tx = 0; tx < (w + tw - 1) / tw; tx++)
            if ((*rv = exr_read_tile_chunk_info(ctx, 0, (int)tx, (int)ty, 0, 0, &ci)) !=
                EXR_ERR_SUCCESS)
                return false;
    return true;
}

bool ab_exr_read(const void *bytes, size_t len, const char *path, ab_image *im, ab_err *err)
{
    memset(im, 0, sizeof *im);
    if (!ab_image_is_exr(bytes, len))
        return ab_err_set(err, AB_E_SYNTAX, path, 0, 0, "not an OpenEXR file (bad magic number)");
    memread mr = {bytes, len};
    exr_msg msg = {{0}};
    exr_msg_sink = &msg;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = exr_on_error;
    init.alloc_fn = exr_alloc;
    init.free_fn = exr_free;
    init.user_data = &mr;
    init.read_fn = mem_read;
    init.size_fn = mem_size;
    init.max_image_width = AB_IMAGE_MAX_SIDE;
    init.max_image_height = AB_IMAGE_MAX_SIDE;
    init.flags = EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
    exr_context_t ctx = NULL;
    exr_result_t rv = exr_start_read(&ctx, path ? path : "memory.exr", &init);
    if (rv != EXR_ERR_SUCCESS) {
        exr_msg_sink = NULL;
        if (ctx)
            exr_finish(&ctx);
        return exr_read_fail(err, path, rv, &msg);
    }
    bool ok = true;
    const char *why = NULL;
    int nparts = 0;
    exr_storage_t storage = EXR_STORAGE_SCANLINE;
    exr_attr_box2i_t dw;
    const exr_attr_chlist_t *chl = NULL;
    if ((rv = exr_get_count(ctx, &nparts)) != EXR_ERR_SUCCESS ||
        (rv = exr_get_storage(ctx, 0, &storage)) != EXR_ERR_SUCCESS ||
        (rv = exr_get_data_window(ctx, 0, &dw)) != EXR_ERR_SUCCESS ||
        (rv = exr_get_channels(ctx, 0, &chl)) != EXR_ERR_SUCCESS)
        ok = false;
    if (ok && nparts != 1)
        why = "multi-part EXR files are not supported";
    else if (ok && storage != EXR_STORAGE_SCANLINE && storage != EXR_STORAGE_TILED)
        why = "deep EXR files are not supported";
    if (ok && !why) {
        int64_t w = (int64_t)dw.max.x - dw.min.x + 1, h = (int64_t)dw.max.y - dw.min.y + 1;
        size_t need = 0;
        for (int c = 0; chl && c < chl->num_channels; c++)
            need += (size_t)w * (size_t)h * (chl->entries[c].pixel_type == EXR_PIXEL_HALF ? 2u : 4u);
        if (w <= 0 || h <= 0 || w > AB_IMAGE_MAX_SIDE || h > AB_IMAGE_MAX_SIDE) {
            why = "data window size is outside the supported range";
        } else if (chl->num_channels <= AB_IMAGE_MAX_CHANNELS && need > AB_IMAGE_MAX_BYTES) {
            ok = ab_err_set(err, AB_E_LIMIT, path, 0, 0,
                            "%lldx%lld image with %d channels needs more than %zu bytes of pixels",
                            (long long)w, (long long)h, chl->num_channels, AB_IMAGE_MAX_BYTES);
        } else if (!chunks_in_file(ctx, storage, &dw, &rv)) {
            ok = false; /* before any pixel memory: a small file claiming a huge image */
        } else if (!ab_image_init(im, (int)w, (int)h, err)) {
            ok = false;
        }
    }
    for (int c = 0; ok && !why && c < chl->num_channels; c++) {
        const exr_attr_chlist_entry_t *e = &chl->entries[c];
        if (e->x_sampling != 1 || e->y_sampling != 1)
            why = "subsampled channels are not supported";
        else if (e->pixel_type != EXR_PIXEL_HALF && e->pixel_type != EXR_PIXEL_FLOAT)
            why = "UINT channels are not supported";
        else if (ab_image_add(im, e->name.str,
                              e->pixel_type == EXR_PIXEL_HALF ? AB_PIX_HALF : AB_PIX_FLOAT,
                              err) < 0)
            ok = false;
    }
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    bool dec_init = false;
    if (ok && !why && storage == EXR_STORAGE_SCANLINE) {
        int32_t lines = 0;
        ok = (rv = exr_get_scanlines_per_chunk(ctx, 0, &lines)) == EXR_ERR_SUCCESS && lines > 0;
        for (int64_t y = dw.min.y; ok && y <= dw.max.y; y += lines) {
            exr_chunk_info_t ci;
            ok = (rv = exr_read_scanline_chunk_info(ctx, 0, (int)y, &ci)) == EXR_ERR_SUCCESS;
            if (ok)
                ok = (rv = decode_chunk(ctx, &ci, &dec, &dec_init, im, 0,
                                        ci.start_y - dw.min.y)) == EXR_ERR_SUCCESS;
        }
    } else if (ok && !why) {
        int32_t tw = 0, th = 0;
        ok = (rv = exr_get_tile_sizes(ctx, 0, 0, 0, &tw, &th)) == EXR_ERR_SUCCESS && tw > 0 &&
             th > 0;
        int ntx = ok ? (im->width + tw - 1) / tw : 0, nty = ok ? (im->height + th - 1) / th : 0;
        for (int ty = 0; ok && ty < nty; ty++)
            for (int tx = 0; ok && tx < ntx; tx++) {
                exr_chunk_info_t ci;
                ok = (rv = exr_read_tile_chunk_info(ctx, 0, tx, ty, 0, 0, &ci)) == EXR_ERR_SUCCESS;
                if (ok)
                    ok = (rv = decode_chunk(ctx, &ci, &dec, &dec_init, im, tx * tw, ty * th)) ==
                         EXR_ERR_SUCCESS;
            }
    }
    if (dec_init)
        exr_decoding_destroy(ctx, &dec);
    exr_finish(&ctx);
    exr_msg_sink = NULL;
    if (why) {
        ab_image_free(im);
        return ab_err_set(err, AB_E_UNSUPPORTED, path, 0, 0, "%s", why);
    }
    if (!ok) {
        ab_image_free(im);
        if (err && err->code != AB_E_OK)
            return false;
        return exr_read_fail(err, path, rv, &msg);
    }
    return true;
}

bool ab_exr_read_file(const char *path, ab_image *im, ab_err *err)
{
    char *b;
    size_t n;
    memset(im, 0, sizeof *im);
    if (!ab_file_read(path, AB_IO_MAX_FILE, &b, &n, err))
        return false;
    bool ok = ab_exr_read(b, n, path, im, err);
    ab_mem_free(b);
    return ok;
}

/* ---- PNG --------------------------------------------------------------- */

typedef struct {
    unsigned char *buf;
    size_t len, cap;
    int failed;
} growbuf;

static void png_sink(void *ctx, void *data, int size)
{
    growbuf *g = ctx;
    if (g->failed || size <= 0)
        return;
    if (g->len + (size_t)size > g->cap) {
        size_t ncap = g->cap ? g->cap : 1 << 14;
        while (ncap < g->len + (size_t)size)
            ncap *= 2;
        unsigned char *nb = ab_mem_realloc(g->buf, ncap);
        if (!nb) {
            g->failed = 1;
            return;
        }
        g->buf = nb;
        g->cap = ncap;
    }
    memcpy(g->buf + g->len, data, (size_t)size);
    g->len += (size_t)size;
}

bool ab_png_encode(const ab_image8 *im, unsigned char **bytes, size_t *len, ab_err *err)
{
    *bytes = NULL;
    *len = 0;
    if (!im->data || im->width <= 0 || im->height <= 0 || im->channels < 1 || im->channels > 4)
        return ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "PNG image has no pixels");
    growbuf g = {0};
    /* zlib level 5: a third faster than stb's default 8, files ~5% larger. */
    stbi_write_png_compression_level = 5;
    int ok = stbi_write_png_to_func(png_sink, &g, im->width, im->height, im->channels, im->data,
                                    im->width * im->channels);
    if (!ok || g.failed) {
        ab_mem_free(g.buf);
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "cannot encode PNG (out of memory)");
    }
    *bytes = g.buf;
    *len = g.len;
    return true;
}

bool ab_png_write(ab_out *out, const ab_image8 *im, ab_err *err)
{
    unsigned char *b;
    size_t n;
    if (!ab_png_encode(im, &b, &n, err))
        return false;
    bool ok = ab_out_write(out, b, n, err);
    ab_mem_free(b);
    return ok;
}

static uint32_t be32(const unsigned char *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* Total length of the IDAT chunks of a PNG (as far as the file holds them). */
static size_t png_idat_bytes(const unsigned char *p, size_t len)
{
    size_t total = 0, at = 8;
    while (at + 8 <= len) {
        size_t n = be32(p + at);
        if (memcmp(p + at + 4, "IDAT", 4) == 0)
            total += n < len - at - 8 ? n : len - at - 8;
        if (n > len - at - 8 || len - at - 8 - n < 4)
            break;
        at += 12 + n;
    }
    return total;
}

/* The byte offset of the first IDAT chunk that claims more bytes than the
 * file has left, or 0 when there is none. stb_image grows its buffer to a
 * chunk's claimed length before it reads the chunk, so a few bytes saying
 * "IDAT, 2 GB" would allocate 2 GB only to fail. */
static size_t png_idat_overrun(const unsigned char *p, size_t len, uint32_t *claim)
{
    size_t at = 8;
    while (at + 8 <= len) {
        size_t n = be32(p + at);
        if (n > len - at - 8) {
            *claim = (uint32_t)n;
            return memcmp(p + at + 4, "IDAT", 4) == 0 ? at : 0;
        }
        at += 12 + n;
    }
    return 0;
}

bool ab_png_read(const void *bytes, size_t len, const char *path, ab_image8 *im, ab_err *err)
{
    memset(im, 0, sizeof *im);
    if (!ab_image_is_png(bytes, len))
        return ab_err_set(err, AB_E_SYNTAX, path, 0, 0, "not a PNG file (bad signature)");
    if (len > (size_t)0x7fffffff)
        return ab_err_set(err, AB_E_LIMIT, path, 0, 0, "PNG file too large");
    /* The size from IHDR first: stb_image refuses sizes beyond its own
     * limit as "unknown image type", which would hide the reason. */
    const unsigned char *hd = bytes;
    if (len >= 29 && memcmp(hd + 12, "IHDR", 4) == 0) {
        uint32_t hw = be32(hd + 16), hh = be32(hd + 20);
        if (hw == 0 || hh == 0 || hw > AB_IMAGE_MAX_SIDE || hh > AB_IMAGE_MAX_SIDE)
            return ab_err_set(err, AB_E_LIMIT, path, 0, 0, "PNG size %ux%u is outside 1..%d",
                              (unsigned)hw, (unsigned)hh, AB_IMAGE_MAX_SIDE);
        /* stb_image allocates the whole picture before it inflates the data:
         * refuse a file whose compressed data could not hold it (deflate
         * expands at most 1032:1), so a few bytes cannot claim a gigabyte. */
        static const unsigned char chans[7] = {1, 0, 3, 1, 2, 0, 4};
        unsigned depth = hd[24], type = hd[25];
        uint64_t bits = type < 7 ? (uint64_t)hw * chans[type] * depth : 0;
        uint64_t need = (bits + 7) / 8 * hh;
        if (need > (uint64_t)png_idat_bytes(hd, len) * 1032u + 4096u)
            return ab_err_set(err, AB_E_TRUNCATED, path, 0, 0,
                              "PNG data (%zu bytes) is too short for a %ux%u image",
                              png_idat_bytes(hd, len), (unsigned)hw, (unsigned)hh);
    }
    uint32_t claim = 0;
    size_t over = png_idat_overrun(hd, len, &claim);
    if (over)
        return ab_err_set(err, AB_E_TRUNCATED, path, 0, 0,
                          "PNG IDAT chunk at byte %zu claims %u bytes; the file has %zu after it",
                          over, (unsigned)claim, len - over - 8);
    int w = 0, h = 0, comp = 0;
    if (!stbi_info_from_memory(bytes, (int)len, &w, &h, &comp))
        return ab_err_set(err, AB_E_SYNTAX, path, 0, 0, "cannot read PNG: %s", stbi_failure_reason());
    if (w <= 0 || h <= 0 || w > AB_IMAGE_MAX_SIDE || h > AB_IMAGE_MAX_SIDE)
        return ab_err_set(err, AB_E_LIMIT, path, 0, 0, "PNG size %dx%d is outside 1..%d", w, h,
                          AB_IMAGE_MAX_SIDE);
    /* a 16-bit file is held twice: at full depth and rounded to 8 bits */
    bool deep = stbi_is_16_bit_from_memory(bytes, (int)len);
    size_t sample_bytes = deep ? 3 : 1;
    if ((size_t)w * (size_t)h * (size_t)(comp > 0 ? comp : 4) * sample_bytes > AB_IMAGE_MAX_BYTES)
        return ab_err_set(err, AB_E_LIMIT, path, 0, 0,
                          "PNG of %dx%d with %d channels%s needs more than %zu bytes", w, h, comp,
                          deep ? " of 16 bits" : "", AB_IMAGE_MAX_BYTES);
    void *px = deep ? (void *)stbi_load_16_from_memory(bytes, (int)len, &w, &h, &comp, 0)
                    : (void *)stbi_load_from_memory(bytes, (int)len, &w, &h, &comp, 0);
    if (px && deep) {
        size_t n = (size_t)w * (size_t)h * (size_t)comp;
        im->data16 = px;
        px = ab_mem_alloc(n);
        if (!px) {
            ab_mem_free(im->data16);
            im->data16 = NULL;
            return ab_err_set(err, AB_E_NOMEM, path, 0, 0, "cannot read PNG: out of memory");
        }
        uint8_t *d = px;
        for (size_t i = 0; i < n; i++)
            d[i] = (uint8_t)((im->data16[i] + 128u) / 257u);
    }
    if (!px) {
        /* stb_image says "outofmem" when an allocation (ab_mem_alloc) failed. */
        const char *why = stbi_failure_reason();
        bool nomem = why && strcmp(why, "outofmem") == 0;
        return ab_err_set(err, nomem ? AB_E_NOMEM : AB_E_SYNTAX, path, 0, 0, "cannot read PNG: %s",
                          nomem ? "out of memory" : why);
    }
    im->width = w;
    im->height = h;
    im->channels = comp;
    im->data = px;
    return true;
}

bool ab_png_read_file(const char *path, ab_image8 *im, ab_err *err)
{
    char *b;
    size_t n;
    memset(im, 0, sizeof *im);
    if (!ab_file_read(path, AB_IO_MAX_FILE, &b, &n, err))
        return false;
    bool ok = ab_png_read(b, n, path, im, err);
    ab_mem_free(b);
    return ok;
}
