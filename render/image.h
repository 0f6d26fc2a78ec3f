/* Images in memory and their files: 8-bit PNG (stb_image_write / stb_image)
 * and scanline OpenEXR with half or float channels (OpenEXR C core).
 *
 * Rows are stored top-down (row 0 is the top of the picture), as both file
 * formats store them; the renderer flips GL readbacks (which come bottom-up)
 * before filling an image. Pixel data comes from ab_mem_alloc, so the
 * allocation-failure hook reaches it; free with ab_image_free /
 * ab_image8_free (safe on a zeroed or half-built image).
 *
 * EXR files are written with ZIP compression (16 scanlines per chunk, level 4),
 * increasing line order, no extra attributes: same image, same bytes.
 * OpenEXR stores channels sorted by name (A, B, G, R, ...); reading binds
 * them by name, so channel order in memory is the file's sorted order. */
#ifndef AB_RENDER_IMAGE_H
#define AB_RENDER_IMAGE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/io.h"

/* Channels per EXR image (RGBA plus the AOVs need 10). */
#define AB_IMAGE_MAX_CHANNELS 16
/* Longest channel name, bytes, NUL excluded. */
#define AB_IMAGE_MAX_NAME 31
/* Largest width or height read or written. Default: 16384 */
#define AB_IMAGE_MAX_SIDE 16384
/* Most pixel memory one image may take, all channels together (an EXR's
 * channels, or a PNG's width x height x channels bytes); a larger image is a
 * LIMIT error before anything is allocated. Default: 1 GiB */
#define AB_IMAGE_MAX_BYTES ((size_t)1 << 30)

typedef enum { AB_PIX_HALF = 1, AB_PIX_FLOAT = 2 } ab_pixtype;

typedef struct ab_image_channel {
    char name[AB_IMAGE_MAX_NAME + 1];
    ab_pixtype type;
    void *data; /* width*height values: uint16_t half bits or float */
} ab_image_channel;

typedef struct ab_image {
    int width, height;
    int nchannels;
    ab_image_channel ch[AB_IMAGE_MAX_CHANNELS];
} ab_image;

/* 8-bit interleaved pixels, 1..4 channels (grey, grey+alpha, RGB, RGBA).
 * A 16-bit PNG read by ab_png_read also keeps its samples at full depth in
 * data16 (data holds them rounded to 8 bits), so that comparisons see a
 * change below 1/255. */
typedef struct ab_image8 {
    int width, height, channels;
    uint8_t *data;    /* width*height*channels bytes */
    uint16_t *data16; /* width*height*channels samples of a 16-bit PNG, else NULL */
} ab_image8;

/* IEEE 754 binary16 conversions: to_float is exact; from_float rounds to
 * nearest even, overflows to infinity, keeps NaN a NaN. */
float ab_half_to_float(uint16_t h);
uint16_t ab_half_from_float(float f);

/* Sets the size; channels are added afterwards. Fails (LIMIT) beyond
 * AB_IMAGE_MAX_SIDE or for a zero size. */
bool ab_image_init(ab_image *im, int width, int height, ab_err *err);
/* Adds a zeroed channel; returns its index or -1 (err set: DUPLICATE name,
 * LIMIT, NOMEM). */
int ab_image_add(ab_image *im, const char *name, ab_pixtype type, ab_err *err);
/* Index of the channel called `name`, or -1. */
int ab_image_find(const ab_image *im, const char *name);
/* Value of pixel i (row-major, top-down) of channel c as float. */
float ab_image_get(const ab_image *im, int c, size_t i);
void ab_image_free(ab_image *im);

bool ab_image8_init(ab_image8 *im, int width, int height, int channels, ab_err *err);
void ab_image8_free(ab_image8 *im);

/* EXR in memory: *bytes from ab_mem_alloc. */
bool ab_exr_encode(const ab_image *im, unsigned char **bytes, size_t *len, ab_err *err);
/* Encodes and writes to an open output (the caller commits it). */
bool ab_exr_write(ab_out *out, const ab_image *im, ab_err *err);
/* Reads a single-part scanline or tiled EXR whose channels are half or
 * float and not subsampled (UNSUPPORTED otherwise). `path` names the file
 * in messages (may be NULL). Every chunk's place in the file is checked
 * before pixel memory is allocated, so a small file that claims a large
 * image fails at once (a bad or short chunk table: SYNTAX or TRUNCATED). */
bool ab_exr_read(const void *bytes, size_t len, const char *path, ab_image *im, ab_err *err);
bool ab_exr_read_file(const char *path, ab_image *im, ab_err *err);

/* PNG: 8 bits per channel, zlib level 5. */
bool ab_png_encode(const ab_image8 *im, unsigned char **bytes, size_t *len, ab_err *err);
bool ab_png_write(ab_out *out, const ab_image8 *im, ab_err *err);
/* Reads any PNG stb_image reads (a 16-bit file comes back rounded to 8
 * bits in data and at full depth in data16). */
bool ab_png_read(const void *bytes, size_t len, const char *path, ab_image8 *im, ab_err *err);
bool ab_png_read_file(const char *path, ab_image8 *im, ab_err *err);

/* True when the bytes start with the PNG / EXR signature. */
bool ab_image_is_png(const void *bytes, size_t len);
bool ab_image_is_exr(const void *bytes, size_t len);

#endif
