#include "cmd/cli.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "config/xmlspec.h"
#include "core/arena.h"
#include "core/model.h"

bool ab_cli_quiet;
const char *ab_cli_command;

/* "anim-bake CMD: ", where a diagnostic has no file to name. */
static void print_command_prefix(void)
{
    if (ab_cli_command)
        fprintf(stderr, "anim-bake %s: ", ab_cli_command);
}

static void print_warning(void *user, const char *path, int line, int col, const char *msg)
{
    (void)user;
    if (ab_cli_quiet)
        return;
    if (path && path[0]) {
        fprintf(stderr, "%s:", path);
        if (line > 0) {
            fprintf(stderr, "%d:", line);
            if (col > 0)
                fprintf(stderr, "%d:", col);
        }
        fputc(' ', stderr);
    } else {
        print_command_prefix();
    }
    fprintf(stderr, "warning: %s\n", msg);
}

void ab_cli_err_init(ab_err *e)
{
    memset(e, 0, sizeof *e);
    e->warn = print_warning;
}

int ab_cli_fail(const ab_err *e)
{
    char buf[AB_ERR_MSG_MAX + AB_ERR_PATH_MAX + AB_ERR_CTX_MAX * 200];
    if (!e->path[0])
        print_command_prefix();
    fputs(ab_err_format(e, buf, sizeof buf), stderr);
    return AB_EXIT_FAIL;
}

void ab_cli_print_counted(void *user, const ab_err *e)
{
    int *count = user;
    (*count)++;
    ab_cli_fail(e);
}

int ab_cli_usage_error(const char *cmd, const char *fmt, ...)
{
    fprintf(stderr, "anim-bake%s%s: ", cmd ? " " : "", cmd ? cmd : "");
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\nTry 'anim-bake %s%s--help' for more information.\n", cmd ? cmd : "",
            cmd ? " " : "");
    return AB_EXIT_USAGE;
}

void ab_cli_note(const char *fmt, ...)
{
    if (ab_cli_quiet)
        return;
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

bool ab_cli_double(const char *s, double lo, double hi, double *out)
{
    if (!s || !*s)
        return false;
    /* the decimal numbers every file format here takes (no hex, no inf) */
    double v;
    if (ab_xs_parse_number(s, &v) != AB_XS_OK || !isfinite(v) || v < lo || v > hi)
        return false;
    *out = v;
    return true;
}

bool ab_cli_long(const char *s, long lo, long hi, long *out)
{
    /* strtol skips leading blanks: a number is its digits alone, as
     * ab_cli_double and the frame selections' other parts read them */
    if (!s || !*s || isspace((unsigned char)*s))
        return false;
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (*end || errno == ERANGE || v < lo || v > hi)
        return false;
    *out = v;
    return true;
}

/* One frame selection item. Indices are resolved against n frames; a slice
 * end left out means the natural end for the step's sign. */
typedef struct {
    bool slice, has_a, has_b;
    long a, b, step;
} frame_item;

static bool parse_index(const char *s, size_t len, long *out, bool *named)
{
    *named = false;
    if (len == 3 && strncmp(s, "mid", 3) == 0) {
        *named = true;
        *out = LONG_MIN; /* placeholder for mid */
        return true;
    }
    if (len == 4 && strncmp(s, "last", 4) == 0) {
        *named = true;
        *out = LONG_MIN + 1;
        return true;
    }
    char buf[32];
    if (len == 0 || len >= sizeof buf)
        return false;
    memcpy(buf, s, len);
    buf[len] = '\0';
    return ab_cli_long(buf, -(LONG_MAX / 4), LONG_MAX / 4, out);
}

static long resolve_index(long v, long n)
{
    if (v == LONG_MIN)
        return n / 2;
    if (v == LONG_MIN + 1)
        return n - 1;
    return v < 0 ? v + n : v;
}

static bool parse_item(const char *s, size_t len, frame_item *it)
{
    memset(it, 0, sizeof *it);
    it->step = 1;
    if (len == 3 && strncmp(s, "all", 3) == 0) {
        it->slice = true;
        return true;
    }
    const char *c1 = memchr(s, ':', len);
    bool named;
    if (!c1) {
        it->has_a = true;
        return parse_index(s, len, &it->a, &named);
    }
    it->slice = true;
    size_t la = (size_t)(c1 - s);
    const char *rest = c1 + 1;
    size_t lrest = len - la - 1;
    const char *c2 = memchr(rest, ':', lrest);
    size_t lb = c2 ? (size_t)(c2 - rest) : lrest;
    if (la && !(it->has_a = parse_index(s, la, &it->a, &named)))
        return false;
    if (lb && !(it->has_b = parse_index(rest, lb, &it->b, &named)))
        return false;
    if (c2) {
        size_t ls = lrest - lb - 1;
        if (ls) {
            bool nm;
            if (!parse_index(c2 + 1, ls, &it->step, &nm) || nm || it->step == 0)
                return false;
        }
    }
    return true;
}

static bool for_each_item(const char *spec, long n, ab_frames *out, ab_err *err)
{
    const char *p = spec;
    if (!*p)
        return false;
    for (;;) {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        frame_item it;
        if (!parse_item(p, len, &it))
            return false;
        if (out) {
            long a, b, step = it.step;
            if (!it.slice) {
                a = resolve_index(it.a, n);
                if (a < 0 || a >= n)
                    return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                                      "frame %.*s is outside the clip (%ld frames: 0..%ld)",
                                      (int)len, p, n, n - 1);
                b = a + 1;
                step = 1;
            } else {
                a = it.has_a ? resolve_index(it.a, n) : (step > 0 ? 0 : n - 1);
                b = it.has_b ? resolve_index(it.b, n) : (step > 0 ? n : -1);
                if (it.has_a && (a < 0 || a >= n))
                    return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                                      "frame range %.*s starts outside the clip (%ld frames)",
                                      (int)len, p, n);
                if (step > 0 && b > n)
                    b = n;
                if (step < 0 && b < -1)
                    b = -1;
            }
            for (long f = a; step > 0 ? f < b : f > b; f += step) {
                if (out->count % 256 == 0) {
                    long *ni = ab_mem_realloc(out->index, sizeof(long) * (size_t)(out->count + 256));
                    if (!ni)
                        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
                    out->index = ni;
                }
                out->index[out->count++] = f;
            }
        }
        if (!comma)
            break;
        p = comma + 1;
    }
    return true;
}

bool ab_frames_check(const char *spec) { return for_each_item(spec, 0, NULL, NULL); }

bool ab_frames_check_slice(const char *spec)
{
    if (!ab_frames_check(spec) || strchr(spec, ','))
        return false;
    const char *c1 = strchr(spec, ':');
    const char *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
    long step;
    return !(c2 && c2[1]) || ab_cli_long(c2 + 1, 1, 1000000000L, &step);
}

long ab_frames_slice_step(const char *spec)
{
    const char *c1 = strchr(spec, ':');
    const char *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
    long step;
    if (strchr(spec, ',') || !c2 || !c2[1] || !ab_cli_long(c2 + 1, 1, LONG_MAX / 4, &step))
        return 1;
    return step;
}

bool ab_frames_resolve(const char *spec, long nframes, ab_frames *out, ab_err *err)
{
    out->index = NULL;
    out->count = 0;
    if (!for_each_item(spec, nframes, out, err)) {
        if (err->code == AB_E_OK)
            ab_err_set(err, AB_E_USAGE, NULL, 0, 0, "malformed frame selection '%s'", spec);
        ab_frames_free(out);
        return false;
    }
    if (out->count == 0) {
        ab_frames_free(out);
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "frame selection '%s' selects no frame of the clip (%ld frames)", spec, nframes);
    }
    return true;
}

void ab_frames_free(ab_frames *f)
{
    ab_mem_free(f->index);
    f->index = NULL;
    f->count = 0;
}
