/* What every subcommand shares: exit codes, diagnostics, option helpers,
 * frame selections. Only cmd/ prints to the terminal or picks an exit code. */
#ifndef AB_CLI_H
#define AB_CLI_H

#include <stdbool.h>
#include <stdio.h>

#include "core/err.h"

enum { AB_EXIT_OK = 0, AB_EXIT_FAIL = 1, AB_EXIT_USAGE = 2 };

typedef int (*ab_cmd_fn)(int argc, char **argv);

typedef struct ab_command {
    const char *name;
    ab_cmd_fn run;
    const char *summary;
} ab_command;

/* Set by -q on any command: silences warnings and progress. */
extern bool ab_cli_quiet;
/* The command running ("bake", "ik", ...; main sets it): a diagnostic
 * that names no file names it instead, "anim-bake ik: warning: ...". */
extern const char *ab_cli_command;

/* An ab_err whose warnings print as "path:line:col: warning: msg". */
void ab_cli_err_init(ab_err *e);
/* Prints the error GCC-style to stderr and returns AB_EXIT_FAIL. */
int ab_cli_fail(const ab_err *e);
/* For readers that report every error as they find it (an ab_diag_fn, as
 * ab_char_opts.on_error): prints each like ab_cli_fail and counts it in
 * *(int *)user. */
void ab_cli_print_counted(void *user, const ab_err *e);
/* "anim-bake CMD: message" on stderr plus a hint to --help; returns 2. */
int ab_cli_usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Progress or notes on stderr, unless -q. */
void ab_cli_note(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* Strict number parsing for option values: the whole string must be a
 * finite number (and within [lo, hi]). */
bool ab_cli_double(const char *s, double lo, double hi, double *out);
bool ab_cli_long(const char *s, long lo, long hi, long *out);

/* Frame selections, 0-based, like Python slices: items separated by commas,
 * each an index, `mid` (count/2), `last` (count-1), `all`, or a:b[:step]
 * with b excluded and either end optional. Negative indices count from the
 * end. ab_frames_check validates the syntax only (usage errors); resolve
 * expands against the frames actually read, in the order written, and fails
 * (exit 1) when an index falls outside the clip. */
typedef struct ab_frames {
    long *index;
    long count;
} ab_frames;
bool ab_frames_check(const char *spec);
/* One slice or one index with a positive step (trims, ik's --frames). */
bool ab_frames_check_slice(const char *spec);
bool ab_frames_resolve(const char *spec, long nframes, ab_frames *out, ab_err *err);
/* The step of a selection that is one slice (a:b:step), else 1. */
long ab_frames_slice_step(const char *spec);
void ab_frames_free(ab_frames *f);

#endif
