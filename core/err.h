/* Errors and warnings with input locations.
 *
 * Every fallible function returns bool and fills a caller-owned ab_err. The
 * code comes from one list so tests can assert it; the location is 1-based
 * line and column counted in bytes (a tab is one column); line 0 means the
 * location is unknown. Printing is left to the caller (only cmd/ prints). */
#ifndef AB_ERR_H
#define AB_ERR_H

#include <stdbool.h>
#include <stddef.h>

#define AB_ERR_CODES(X)                                        \
    X(OK, "ok")                                                \
    X(IO, "input/output error")                                \
    X(NOMEM, "out of memory")                                  \
    X(SYNTAX, "syntax error")                                  \
    X(NUMBER, "bad number")                                    \
    X(RANGE, "value out of range")                             \
    X(LIMIT, "limit exceeded")                                 \
    X(TRUNCATED, "input ends early")                           \
    X(DUPLICATE, "duplicate name")                             \
    X(UNKNOWN, "unknown name")                                 \
    X(MISMATCH, "inputs do not match")                         \
    X(UNSUPPORTED, "unsupported input")                        \
    X(USAGE, "usage error")                                    \
    X(FAILED, "operation failed")

typedef enum {
#define AB_ERR_ENUM(name, text) AB_E_##name,
    AB_ERR_CODES(AB_ERR_ENUM)
#undef AB_ERR_ENUM
        AB_E_COUNT
} ab_errcode;

#define AB_ERR_PATH_MAX 512
#define AB_ERR_MSG_MAX 512
#define AB_ERR_CTX_MAX 4

/* Receives warnings as they happen; path may be "" and line/col 0. */
typedef void (*ab_warn_fn)(void *user, const char *path, int line, int col, const char *msg);

typedef struct ab_err {
    ab_errcode code;
    int line, col;
    char path[AB_ERR_PATH_MAX];
    char msg[AB_ERR_MSG_MAX];
    int nctx;
    char ctx[AB_ERR_CTX_MAX][160];
    /* What to do about it, a line after the context ("" for none): set by
     * the code that knows, e.g. the BVH reader given a model file. */
    char hint[2 * AB_ERR_PATH_MAX + 160];
    /* Optional warning sink; NULL drops warnings. Survives ab_err_clear. */
    ab_warn_fn warn;
    void *warn_user;
    int warnings; /* number of warnings reported through this object */
} ab_err;

void ab_err_clear(ab_err *e);

/* Records an error (the first one wins: a later call does not overwrite an
 * earlier error, so the innermost cause is kept). Always returns false so
 * callers can write `return ab_err_set(...)`. path may be NULL. */
bool ab_err_set(ab_err *e, ab_errcode code, const char *path, int line, int col, const char *fmt,
                ...) __attribute__((format(printf, 6, 7)));

/* Adds a "while ..." line, outermost last. Returns false. */
bool ab_err_context(ab_err *e, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Sets the error's hint (the last call wins). Returns false. */
bool ab_err_hint(ab_err *e, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* For static analysis (clang-tidy, scan-build) only: the analyzer sees one
 * file at a time and cannot know that these always return false, so every
 * `return ab_err_set(...)` would look like a path that may succeed. */
#if defined(__clang_analyzer__) && !defined(AB_ERR_IMPL)
#define ab_err_set(...) (ab_err_set(__VA_ARGS__), false)
#define ab_err_context(...) (ab_err_context(__VA_ARGS__), false)
#define ab_err_hint(...) (ab_err_hint(__VA_ARGS__), false)
#endif

/* Sends a warning to the sink (and counts it). */
void ab_warn(ab_err *e, const char *path, int line, int col, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

const char *ab_err_code_name(ab_errcode code); /* "SYNTAX" */
const char *ab_err_code_text(ab_errcode code); /* "syntax error" */

/* "path:line:col: error: msg" followed by "  while ..." lines, each ending in
 * '\n'. Location parts that are unknown are left out. Returns buf. */
char *ab_err_format(const ab_err *e, char *buf, size_t size);

/* Turns a byte offset into a 1-based line and column (bytes; offsets past the
 * end report the end). */
void ab_err_locate(const char *text, size_t len, size_t offset, int *line, int *col);

#endif
