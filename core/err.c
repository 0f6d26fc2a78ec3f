#define AB_ERR_IMPL /* the definitions below, not the analyzer macros */
#include "core/err.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static const char *const code_names[] = {
#define AB_ERR_NAME(name, text) #name,
    AB_ERR_CODES(AB_ERR_NAME)
#undef AB_ERR_NAME
};
static const char *const code_texts[] = {
#define AB_ERR_TEXT(name, text) text,
    AB_ERR_CODES(AB_ERR_TEXT)
#undef AB_ERR_TEXT
};

void ab_err_clear(ab_err *e)
{
    ab_warn_fn warn = e->warn;
    void *user = e->warn_user;
    int warnings = e->warnings;
    memset(e, 0, sizeof *e);
    e->warn = warn;
    e->warn_user = user;
    e->warnings = warnings;
}

bool ab_err_set(ab_err *e, ab_errcode code, const char *path, int line, int col, const char *fmt,
                ...)
{
    if (!e || e->code != AB_E_OK)
        return false;
    e->code = code;
    e->line = line;
    e->col = col;
    snprintf(e->path, sizeof e->path, "%s", path ? path : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->msg, sizeof e->msg, fmt, ap);
    va_end(ap);
    return false;
}

bool ab_err_context(ab_err *e, const char *fmt, ...)
{
    if (!e || e->nctx >= AB_ERR_CTX_MAX)
        return false;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->ctx[e->nctx++], sizeof e->ctx[0], fmt, ap);
    va_end(ap);
    return false;
}

void ab_warn(ab_err *e, const char *path, int line, int col, const char *fmt, ...)
{
    if (!e)
        return;
    e->warnings++;
    if (!e->warn)
        return;
    char msg[AB_ERR_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    e->warn(e->warn_user, path ? path : "", line, col, msg);
}

const char *ab_err_code_name(ab_errcode code)
{
    return (unsigned)code < AB_E_COUNT ? code_names[code] : "?";
}

const char *ab_err_code_text(ab_errcode code)
{
    return (unsigned)code < AB_E_COUNT ? code_texts[code] : "?";
}

/* Appends to buf at *n, never past size; keeps buf NUL-terminated. */
static void append(char *buf, size_t size, size_t *n, const char *fmt, ...)
{
    if (*n + 1 >= size)
        return;
    va_list ap;
    va_start(ap, fmt);
    int w = vsnprintf(buf + *n, size - *n, fmt, ap);
    va_end(ap);
    if (w > 0)
        *n += (size_t)w < size - *n ? (size_t)w : size - *n - 1;
}

bool ab_err_hint(ab_err *e, const char *fmt, ...)
{
    if (!e)
        return false;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->hint, sizeof e->hint, fmt, ap);
    va_end(ap);
    return false;
}

char *ab_err_format(const ab_err *e, char *buf, size_t size)
{
    size_t n = 0;
    if (size == 0)
        return buf;
    buf[0] = '\0';
    if (e->path[0]) {
        append(buf, size, &n, "%s:", e->path);
        if (e->line > 0)
            append(buf, size, &n, "%d:", e->line);
        if (e->line > 0 && e->col > 0)
            append(buf, size, &n, "%d:", e->col);
        append(buf, size, &n, " ");
    }
    append(buf, size, &n, "error: %s\n", e->msg[0] ? e->msg : ab_err_code_text(e->code));
    for (int i = 0; i < e->nctx; i++)
        append(buf, size, &n, "  while %s\n", e->ctx[i]);
    if (e->hint[0])
        append(buf, size, &n, "  %s\n", e->hint);
    return buf;
}

void ab_err_locate(const char *text, size_t len, size_t offset, int *line, int *col)
{
    if (offset > len)
        offset = len;
    int l = 1;
    size_t line_start = 0;
    for (size_t i = 0; i < offset; i++) {
        if (text[i] == '\n') {
            l++;
            line_start = i + 1;
        }
    }
    *line = l;
    *col = (int)(offset - line_start) + 1;
}
