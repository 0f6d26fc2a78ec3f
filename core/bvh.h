/* BVH reading and writing.
 *
 * Reading: the whole file is in memory (loaders take bytes; the _file
 * wrapper reads the path, "-" for standard input). The result is an
 * ab_clip in arena `a`: the skeleton exactly as written (each joint's own
 * channel order, End Sites as joints named "<parent>.End") and every frame's
 * channel values. Numbers are read with a fast exact path and strtod as the
 * fallback, so values are exactly what strtod gives.
 *
 * Frame count: the MOTION data is read line by line. A file that holds more
 * data lines than "Frames:" declares keeps the declared count and warns (the
 * extra lines are ignored, as three.js and Assimp do); fewer frames than
 * declared is an error at the end of the file (TRUNCATED). Either way
 * clip->declared_frames keeps the header's value.
 *
 * Errors carry path:line:col (1-based, bytes). Limits: AB_SKEL_MAX_JOINTS
 * joints and nesting depth; names up to AB_BVH_MAX_NAME bytes; at most 6
 * channels per joint, no channel twice. */
#ifndef AB_BVH_H
#define AB_BVH_H

#include "core/clip.h"
#include "core/io.h"

#define AB_BVH_MAX_NAME 256

/* `path` is used in diagnostics only (may be NULL). */
bool ab_bvh_read(const char *bytes, size_t len, const char *path, ab_arena *a, ab_clip *out,
                 ab_err *err);
bool ab_bvh_read_file(const char *path, ab_arena *a, ab_clip *out, ab_err *err);

typedef struct ab_bvh_write_opts {
    int precision; /* digits after the decimal point. Default: 6 */
    int indent_tabs; /* 1: indent with tabs (default), 0: two spaces. Default: 1 */
} ab_bvh_write_opts;

/* A streaming writer: the header first (the frame count must be known),
 * then each frame's channel values in the skeleton's layout. Output goes
 * through an ab_out, so the caller commits or aborts the file. Formatting is
 * deterministic: same values, same bytes. */
typedef struct ab_bvh_writer {
    ab_out *out;
    const ab_skel *skel;
    ab_bvh_write_opts opts;
    long frames_expected, frames_written;
    char *buf;          /* formatting buffer */
    size_t cap, used;
} ab_bvh_writer;

bool ab_bvh_writer_begin(ab_bvh_writer *w, ab_out *out, const ab_skel *skel, long frames,
                         double frame_time, const ab_bvh_write_opts *opts, ab_err *err);
bool ab_bvh_writer_frame(ab_bvh_writer *w, const double *values, ab_err *err);
/* Flushes; fails if fewer or more frames were written than announced. */
bool ab_bvh_writer_end(ab_bvh_writer *w, ab_err *err);
/* Frees the buffer without flushing (after an error). */
void ab_bvh_writer_discard(ab_bvh_writer *w);

/* Convenience: a whole clip to an ab_out. */
bool ab_bvh_write_clip(ab_out *out, const ab_clip *c, const ab_bvh_write_opts *opts, ab_err *err);

#endif
