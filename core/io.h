/* Whole-file reads and atomic writes.
 *
 * Readers take bytes; these wrappers get them from a path ("-" is standard
 * input). Writers go to a temporary file beside the target that is renamed
 * over it on commit, so a failed or killed run never leaves a partial file
 * under the final name and never touches what was there before. */
#ifndef AB_IO_H
#define AB_IO_H

#include <stdio.h>

#include "core/err.h"

/* Default: 4 GiB. Files larger than this are refused before reading. */
#define AB_IO_MAX_FILE ((size_t)4 << 30)

/* Whether byte i of s (len bytes) ends a line: every text file anim-bake
 * reads has its lines end in LF, CR LF or a lone CR (old Mac files), so
 * that its diagnostics' lines are the same whatever the line ends. */
static inline bool ab_is_line_end(const char *s, size_t len, size_t i)
{
    return s[i] == '\n' || (s[i] == '\r' && (i + 1 >= len || s[i + 1] != '\n'));
}

/* Reads a whole file into a buffer from ab_mem_alloc (free it with
 * ab_mem_free). A NUL byte is appended (not counted in len). */
bool ab_file_read(const char *path, size_t max, char **bytes, size_t *len, ab_err *err);

/* A look at the first bytes of an input as they come (at most
 * AB_IO_FIRST_LOOK of them, fewer when the input ends sooner; `ended` says
 * so): false (with err set) when they show the input is not what the
 * reader takes, so that a stream is not read to its end (an endless one,
 * /dev/zero, never ends) only to be refused at its first byte. */
typedef bool (*ab_file_look)(const char *bytes, size_t n, bool ended, const char *path,
                             ab_err *err);
#define AB_IO_FIRST_LOOK ((size_t)1 << 16)
/* ab_file_read, with `look` (may be NULL) run on the first bytes before
 * the rest is read. */
bool ab_file_read_looking(const char *path, size_t max, ab_file_look look, char **bytes,
                          size_t *len, ab_err *err);

typedef struct ab_out {
    FILE *f;
    int is_stdout;
    int direct; /* written in place: the target is no regular file (a FIFO, a device) */
    int finished; /* ab_out_finish succeeded: the data is on disk, not yet in place */
    struct ab_out *next_open; /* the outputs with temporary files (core/io.c) */
    char path[1024];
    char tmp[1060];
} ab_out;

/* Opens the temporary file ("-" writes to standard output directly). */
bool ab_out_open(ab_out *o, const char *path, ab_err *err);
/* Flushes, syncs and closes the temporary file without putting it in place
 * yet, so that several outputs can go in place together once all are
 * written (ab_out_commit then only renames; ab_out_abort drops it). The
 * ab_out must stay where it is until then. On failure the temporary file
 * is removed. */
bool ab_out_finish(ab_out *o, ab_err *err);
/* Finishes (when ab_out_finish has not) and renames into place. On failure
 * the temporary file is removed. */
bool ab_out_commit(ab_out *o, ab_err *err);
/* Removes the temporary files of every output still open: for a signal
 * handler (it only calls unlink), so that an interrupted run leaves
 * nothing behind. */
void ab_out_remove_temps(void);
/* Drops the temporary file; the target is untouched. Safe to call twice. */
void ab_out_abort(ab_out *o);
/* Writes n bytes; false (with err) on a write error. */
bool ab_out_write(ab_out *o, const void *p, size_t n, ab_err *err);

#endif
