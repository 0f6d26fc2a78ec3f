#include "core/jsonw.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/arena.h"

bool ab_jsonw_init(ab_jsonw *w, ab_out *out, ab_err *err)
{
    memset(w, 0, sizeof *w);
    w->out = out;
    w->first[0] = true;
    w->buf = ab_mem_alloc(AB_JSONW_BUF);
    if (!w->buf)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the JSON writer");
    return true;
}

static void flush(ab_jsonw *w)
{
    if (w->failed || w->used == 0)
        return;
    if (!ab_out_write(w->out, w->buf, w->used, &w->err))
        w->failed = true;
    w->used = 0;
}

/* Room for n more bytes (n is small: one token at most 64 bytes, longer
 * strings go through put). */
static bool reserve(ab_jsonw *w, size_t n)
{
    if (w->failed)
        return false;
    if (w->used + n > AB_JSONW_BUF)
        flush(w);
    return !w->failed;
}

static void put(ab_jsonw *w, const char *s, size_t n)
{
    while (n && !w->failed) {
        if (w->used == AB_JSONW_BUF)
            flush(w);
        size_t room = AB_JSONW_BUF - w->used;
        size_t k = n < room ? n : room;
        memcpy(w->buf + w->used, s, k);
        w->used += k;
        s += k;
        n -= k;
    }
}

static void putc_(ab_jsonw *w, char c)
{
    if (reserve(w, 1))
        w->buf[w->used++] = c;
}

/* The separator before a value: a comma unless it is the first at this
 * depth or the value of a key. */
static void before_value(ab_jsonw *w)
{
    if (w->after_key) {
        w->after_key = false;
        return;
    }
    if (!w->first[w->depth])
        putc_(w, ',');
    w->first[w->depth] = false;
}

static void open_(ab_jsonw *w, char c)
{
    before_value(w);
    putc_(w, c);
    if (w->depth + 1 >= AB_JSONW_MAX_DEPTH) {
        if (!w->failed)
            ab_err_set(&w->err, AB_E_LIMIT, NULL, 0, 0, "JSON nesting deeper than %d",
                       AB_JSONW_MAX_DEPTH);
        w->failed = true;
        return;
    }
    w->depth++;
    w->first[w->depth] = true;
}

static void close_(ab_jsonw *w, char c)
{
    if (w->depth == 0) {
        if (!w->failed)
            ab_err_set(&w->err, AB_E_FAILED, NULL, 0, 0, "JSON close without open");
        w->failed = true;
        return;
    }
    w->depth--;
    putc_(w, c);
}

void ab_jsonw_obj_begin(ab_jsonw *w) { open_(w, '{'); }
void ab_jsonw_obj_end(ab_jsonw *w) { close_(w, '}'); }
void ab_jsonw_arr_begin(ab_jsonw *w) { open_(w, '['); }
void ab_jsonw_arr_end(ab_jsonw *w) { close_(w, ']'); }

/* The length of the well-formed UTF-8 sequence at p (RFC 3629: no
 * overlong forms, no surrogates, nothing past U+10FFFF), or 0. */
static int utf8_len(const unsigned char *p)
{
    unsigned char c = p[0];
    int n = c >= 0xf0 && c <= 0xf4 ? 4 : c >= 0xe0 ? 3 : c >= 0xc2 && c < 0xe0 ? 2 : 0;
    if (c >= 0xf5 || n == 0)
        return 0;
    for (int k = 1; k < n; k++)
        if ((p[k] & 0xc0) != 0x80)
            return 0;
    if ((c == 0xe0 && p[1] < 0xa0) || (c == 0xed && p[1] >= 0xa0) || (c == 0xf0 && p[1] < 0x90) ||
        (c == 0xf4 && p[1] >= 0x90))
        return 0;
    return n;
}

static void string_(ab_jsonw *w, const char *s)
{
    static const char hex[] = "0123456789abcdef";
    putc_(w, '"');
    const char *run = s;
    for (const char *p = s; *p; p++) {
        unsigned char c = (unsigned char)*p;
        if (c >= 0x80) {
            /* JSON is UTF-8: a byte that starts no well-formed sequence
             * (a Latin-1 name, say) is written as the character of its
             * value, U+0080..U+00FF, so the text stays valid */
            int len = utf8_len((const unsigned char *)p);
            if (len) {
                p += len - 1;
                continue;
            }
        } else if (c >= 0x20 && c != '"' && c != '\\') {
            continue;
        }
        put(w, run, (size_t)(p - run));
        run = p + 1;
        char esc[6] = {'\\', 0, 0, 0, 0, 0};
        size_t n = 2;
        switch (c) {
        case '"': esc[1] = '"'; break;
        case '\\': esc[1] = '\\'; break;
        case '\n': esc[1] = 'n'; break;
        case '\r': esc[1] = 'r'; break;
        case '\t': esc[1] = 't'; break;
        default:
            esc[1] = 'u';
            esc[2] = '0';
            esc[3] = '0';
            esc[4] = hex[c >> 4];
            esc[5] = hex[c & 15];
            n = 6;
        }
        put(w, esc, n);
    }
    put(w, run, strlen(run));
    putc_(w, '"');
}

void ab_jsonw_key(ab_jsonw *w, const char *key)
{
    before_value(w);
    string_(w, key);
    putc_(w, ':');
    w->after_key = true;
}

void ab_jsonw_str(ab_jsonw *w, const char *s)
{
    before_value(w);
    string_(w, s);
}

void ab_jsonw_num(ab_jsonw *w, double v)
{
    before_value(w);
    if (!isfinite(v)) {
        put(w, "null", 4);
        return;
    }
    if (!reserve(w, 32))
        return;
    int n = snprintf(w->buf + w->used, 32, "%.17g", v);
    if (n > 0 && n < 32)
        w->used += (size_t)n;
}

void ab_jsonw_int(ab_jsonw *w, long v)
{
    before_value(w);
    if (!reserve(w, 24))
        return;
    int n = snprintf(w->buf + w->used, 24, "%ld", v);
    if (n > 0 && n < 24)
        w->used += (size_t)n;
}

void ab_jsonw_bool(ab_jsonw *w, bool v)
{
    before_value(w);
    if (v)
        put(w, "true", 4);
    else
        put(w, "false", 5);
}

void ab_jsonw_null(ab_jsonw *w)
{
    before_value(w);
    put(w, "null", 4);
}

void ab_jsonw_newline(ab_jsonw *w) { putc_(w, '\n'); }

void ab_jsonw_record_end(ab_jsonw *w)
{
    putc_(w, '\n');
    if (w->depth == 0)
        w->first[0] = true;
}

bool ab_jsonw_end(ab_jsonw *w, ab_err *err)
{
    if (!w->failed && w->depth != 0) {
        ab_err_set(&w->err, AB_E_FAILED, NULL, 0, 0, "JSON left %d values open", w->depth);
        w->failed = true;
    }
    flush(w);
    ab_jsonw_discard(w);
    if (w->failed) {
        return ab_err_set(err, w->err.code, w->err.path[0] ? w->err.path : NULL, w->err.line,
                          w->err.col, "%s", w->err.msg);
    }
    return true;
}

void ab_jsonw_discard(ab_jsonw *w)
{
    ab_mem_free(w->buf);
    w->buf = NULL;
    w->used = 0;
}
