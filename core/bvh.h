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
 * channels per joint, no channel twice.
 *
 * What the reader accepts, exactly, is in anim-bake-formats(5), section
 * BVH. In short: keywords as real files write them, any blanks, LF, CRLF or
 * CR line ends, an optional UTF-8 byte order mark, several ROOTs, channel
 * names in any letter case, a joint name being the rest of its line
 * (trimmed; ':' and inner spaces allowed), one frame per line. Numbers are
 * plain decimals with an optional exponent; nan, inf, hex and overflow are
 * errors at the value. Memory: the frame storage never exceeds what the
 * bytes left could hold, so a header that claims 2^31 frames costs nothing
 * before the file runs out (a skeleton without any channel may declare at
 * most AB_BVH_MAX_FRAMES_NO_CHANNELS). Every allocation comes from `a` and fails
 * cleanly (AB_E_NOMEM). The clip does not point into `bytes`. */
#ifndef AB_BVH_H
#define AB_BVH_H

#include "core/clip.h"
#include "core/io.h"

#define AB_BVH_MAX_NAME 256
/* Frames a skeleton without any channel may declare (its frames hold no
 * data, so nothing else bounds the count; LIMIT error at the count). */
#define AB_BVH_MAX_FRAMES_NO_CHANNELS (1L << 24)

/* `path` is used in diagnostics only (may be NULL). `bytes` need not be
 * NUL-terminated. On failure *out is zeroed and err holds the first error;
 * warnings (extra frame lines) go to err's sink. */
bool ab_bvh_read(const char *bytes, size_t len, const char *path, ab_arena *a, ab_clip *out,
                 ab_err *err);
/* Reads `path` ("-" for standard input). A regular file is mapped into
 * memory for the read (so it must not shrink meanwhile); anything else is
 * read through ab_file_read. Diagnostics name `path`. */
bool ab_bvh_read_file(const char *path, ab_arena *a, ab_clip *out, ab_err *err);

/* Pass NULL for the defaults. Both fields are taken as given (0 decimals
 * writes whole numbers), so set both. */
typedef struct ab_bvh_write_opts {
    int precision;   /* digits after the decimal point, 0..17. Default: 6 */
    int indent_tabs; /* 1: indent with tabs (default), 0: two spaces. Default: 1 */
} ab_bvh_write_opts;

/* A streaming writer: the header first (the frame count must be known),
 * then each frame's channel values in the skeleton's layout. Output goes
 * through an ab_out in 1 MiB chunks, so the caller commits or aborts the
 * file. Formatting is deterministic: same values, same bytes.
 *
 * What is written: HIERARCHY with each joint's own channel list (End Sites
 * as "End Site"; their names are not stored in BVH and read back as
 * "<parent>.End"), a CHANNELS line on every other joint (CHANNELS 0 when it
 * has none), MOTION, "Frames: N", "Frame Time: T" with the shortest decimal
 * that strtod reads back as T, then one line per frame. Offsets and values
 * are fixed-point with `precision` decimals, rounded as printf's "%.*f"
 * rounds (exact value, ties to even), except that a value that rounds to
 * zero is written without a minus sign. Joints are written depth-first,
 * children in index order; a skeleton stored depth-first (as the reader
 * makes them) keeps its order. Non-finite values are an error (NUMBER). */
typedef struct ab_bvh_writer {
    ab_out *out;
    const ab_skel *skel;
    ab_bvh_write_opts opts;
    long frames_expected, frames_written;
    char *buf; /* formatting buffer */
    size_t cap, used;
    int *order; /* write order and scratch, from ab_mem_alloc */
} ab_bvh_writer;

/* Checks the skeleton (ab_skel_validate, writable names, End Sites without
 * channels or children), frames >= 1 and a positive finite frame_time, and
 * formats the header. Nothing needs freeing after it fails. */
bool ab_bvh_writer_begin(ab_bvh_writer *w, ab_out *out, const ab_skel *skel, long frames,
                         double frame_time, const ab_bvh_write_opts *opts, ab_err *err);
/* `values` holds skel->nchannels values in the skeleton's layout. */
bool ab_bvh_writer_frame(ab_bvh_writer *w, const double *values, ab_err *err);
/* Flushes; fails (MISMATCH) if fewer frames were written than announced
 * (writing more fails at ab_bvh_writer_frame). Frees the buffer either way. */
bool ab_bvh_writer_end(ab_bvh_writer *w, ab_err *err);
/* Frees the buffer without flushing (after an error). Safe to call twice
 * and after ab_bvh_writer_end. */
void ab_bvh_writer_discard(ab_bvh_writer *w);

/* Convenience: a whole clip to an ab_out. */
bool ab_bvh_write_clip(ab_out *out, const ab_clip *c, const ab_bvh_write_opts *opts, ab_err *err);

#endif
