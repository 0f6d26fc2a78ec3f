/* A streaming JSON text writer.
 *
 * Text goes into a fixed buffer that is flushed to an ab_out whenever it
 * fills, so dumps of thousands of frames stay within bounded memory. Commas
 * between members and elements are placed automatically. Numbers are printed
 * with 17 significant digits (%.17g), which reads back to the same double;
 * a non-finite number (never expected) is written as null so the output stays
 * valid JSON. Output is compact; ab_jsonw_newline adds a line break between
 * values for readability (JSON allows whitespace there). Strings keep their
 * well-formed UTF-8; any other byte (a Latin-1 joint name) is written as
 * the character of its value (\u0080..\u00ff), so the text is always
 * valid UTF-8 JSON.
 *
 * Write errors are sticky: the calls after a failure do nothing and
 * ab_jsonw_end reports the first error. The caller commits or aborts the
 * ab_out. */
#ifndef AB_JSONW_H
#define AB_JSONW_H

#include <stdbool.h>
#include <stddef.h>

#include "core/err.h"
#include "core/io.h"

/* Nesting allowed. Default: 32 */
#define AB_JSONW_MAX_DEPTH 32
/* Flush threshold in bytes. Default: 64 KiB */
#define AB_JSONW_BUF (64 * 1024)

typedef struct ab_jsonw {
    ab_out *out;
    char *buf;
    size_t used;
    int depth;
    bool first[AB_JSONW_MAX_DEPTH]; /* no member written yet at this depth */
    bool after_key;                 /* a key was written; its value comes next */
    bool failed;
    ab_err err;                     /* the first failure */
} ab_jsonw;

/* Allocates the buffer (ab_mem_alloc). False with err on no memory. */
bool ab_jsonw_init(ab_jsonw *w, ab_out *out, ab_err *err);
void ab_jsonw_obj_begin(ab_jsonw *w);
void ab_jsonw_obj_end(ab_jsonw *w);
void ab_jsonw_arr_begin(ab_jsonw *w);
void ab_jsonw_arr_end(ab_jsonw *w);
/* A member name inside an object (escaped as a string). */
void ab_jsonw_key(ab_jsonw *w, const char *key);
void ab_jsonw_str(ab_jsonw *w, const char *s);
void ab_jsonw_num(ab_jsonw *w, double v);
void ab_jsonw_int(ab_jsonw *w, long v);
void ab_jsonw_bool(ab_jsonw *w, bool v);
void ab_jsonw_null(ab_jsonw *w);
/* A line break (whitespace only). */
void ab_jsonw_newline(ab_jsonw *w);
/* Ends a JSON Lines record: a line break after a complete top-level value,
 * so the next value starts a document of its own (no comma). */
void ab_jsonw_record_end(ab_jsonw *w);
/* Flushes the rest, checks that every object and array was closed, frees
 * the buffer. False (with err) after any failure. */
bool ab_jsonw_end(ab_jsonw *w, ab_err *err);
/* Frees the buffer without flushing. Safe after ab_jsonw_end. */
void ab_jsonw_discard(ab_jsonw *w);

#endif
