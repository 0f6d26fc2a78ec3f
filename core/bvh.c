/* BVH reader and writer. See core/bvh.h for the contract and
 * man/anim-bake-formats.5 (section BVH) for what the reader accepts.
 *
 * The reader is a hand-written scanner over the bytes: no recursion (an
 * explicit stack bounded by AB_SKEL_MAX_JOINTS), no copy of the input, every
 * diagnostic at a 1-based line:col. The frame data loop is the hot path: it
 * reads numbers with Clinger's fast path and falls back to strtod, so a value
 * is always exactly what strtod would give. */
/* MAP_POPULATE is a Linux extension; it is only a hint here. */
#define _DEFAULT_SOURCE 1

#include "core/bvh.h"
#include "core/model.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

/* ------------------------------------------------------------------ */
/* Numbers                                                             */

/* Powers of ten that are exact in double (10^22 is the last one). */
static const double pow10_exact[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                       1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                       1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

typedef enum { NUM_OK, NUM_BAD, NUM_NONFINITE, NUM_NOMEM } numres;

static inline bool is_space(unsigned char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

static inline bool is_digit(unsigned char c)
{
    return (unsigned)(c - '0') < 10u;
}

/* strtod on [s, e), which the caller has checked is a plain decimal number.
 * A token too long for the stack buffer is copied into scratch space of
 * arena a (given back right after). */
static numres slow_number(ab_arena *a, const char *s, const char *e, double *out)
{
    char small[128];
    size_t n = (size_t)(e - s);
    char *buf = small;
    ab_arena_mark mark = ab_arena_save(a);
    if (n >= sizeof small) {
        buf = ab_arena_alloc(a, n + 1);
        if (!buf)
            return NUM_NOMEM;
    }
    memcpy(buf, s, n);
    buf[n] = '\0';
    char *endp;
    double v = strtod(buf, &endp);
    bool whole = (size_t)(endp - buf) == n;
    if (buf != small)
        ab_arena_restore(a, mark);
    if (!whole)
        return NUM_BAD;
    if (!isfinite(v))
        return NUM_NONFINITE;
    *out = v;
    return NUM_OK;
}

/* Reads one number starting at p: [+-] digits [. digits] [(e|E) [+-] digits]
 * (or a leading '.'), which must end at whitespace or at e. Sets *endp to the
 * end of the token (also on failure, to the first byte that does not fit).
 * No "nan", "inf", hex or locale forms: those are NUM_BAD. */
static inline numres parse_number(ab_arena *a, const char *p, const char *e, double *out,
                                  const char **endp)
{
    const char *s = p;
    bool neg = false;
    if (p < e && (*p == '-' || *p == '+')) {
        neg = *p == '-';
        p++;
    }
    /* Every digit goes into m; more than 19 of them (leading zeros
     * included) may wrap m, and such tokens go to strtod anyway. */
    uint64_t m = 0;
    const char *ds = p;
    while (p < e && is_digit((unsigned char)*p))
        m = m * 10 + (unsigned)(*p++ - '0');
    size_t nint = (size_t)(p - ds), nfrac = 0;
    if (p < e && *p == '.') {
        const char *fs = ++p;
        while (p < e && is_digit((unsigned char)*p))
            m = m * 10 + (unsigned)(*p++ - '0');
        nfrac = (size_t)(p - fs);
    }
    if (nint + nfrac == 0) {
        *endp = p;
        return NUM_BAD;
    }
    long exp10 = nfrac > 100000000 ? -100000000 : -(long)nfrac;
    if (p < e && (*p == 'e' || *p == 'E')) {
        p++;
        bool eneg = false;
        if (p < e && (*p == '-' || *p == '+')) {
            eneg = *p == '-';
            p++;
        }
        if (p >= e || !is_digit((unsigned char)*p)) {
            *endp = p;
            return NUM_BAD;
        }
        long ev = 0;
        while (p < e && is_digit((unsigned char)*p)) {
            if (ev < 100000000)
                ev = ev * 10 + (*p - '0');
            p++;
        }
        exp10 += eneg ? -ev : ev;
    }
    *endp = p;
    if (p < e && !is_space((unsigned char)*p))
        return NUM_BAD;
    if (nint + nfrac > 19)
        return slow_number(a, s, p, out);
    if (m == 0) {
        /* Every digit was zero: strtod gives a signed zero whatever the
         * exponent says. */
        *out = neg ? -0.0 : 0.0;
        return NUM_OK;
    }
    if (m <= ((uint64_t)1 << 53) && exp10 >= -22 && exp10 <= 22) {
        /* Clinger: both operands are exact doubles, so one IEEE operation
         * gives the correctly rounded result, the same as strtod. */
        double v = (double)m;
        v = exp10 >= 0 ? v * pow10_exact[exp10] : v / pow10_exact[-exp10];
        *out = neg ? -v : v;
        return NUM_OK;
    }
    return slow_number(a, s, p, out);
}

/* ------------------------------------------------------------------ */
/* Scanner state and diagnostics                                       */

typedef struct rd {
    const char *base, *p, *end;
    const char *line_start;
    long line;
    const char *path;
    ab_err *err;
    ab_arena *a;
} rd;

static int clamp_int(long v)
{
    return v > INT_MAX ? INT_MAX : (int)v;
}

static void locate(const rd *r, const char *at, int *line, int *col)
{
    if (at >= r->line_start) {
        *line = clamp_int(r->line);
        size_t c = (size_t)(at - r->line_start) + 1;
        *col = c > INT_MAX ? INT_MAX : (int)c;
    } else {
        ab_err_locate(r->base, (size_t)(r->end - r->base), (size_t)(at - r->base), line, col);
    }
}

static bool rfail(rd *r, const char *at, ab_errcode code, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static bool rfail(rd *r, const char *at, ab_errcode code, const char *fmt, ...)
{
    char msg[AB_ERR_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* a CRLF line's end is its CR, as an LF line's is its LF (skip_blank
     * steps over the CR to the LF) */
    if (at > r->base && at < r->end && *at == '\n' && at[-1] == '\r')
        at--;
    int line, col;
    locate(r, at, &line, &col);
    return ab_err_set(r->err, code, r->path, line, col, "%s", msg);
}

static bool nomem(rd *r)
{
    return ab_err_set(r->err, AB_E_NOMEM, r->path, 0, 0, "out of memory reading BVH");
}

/* A short, printable rendering of the token at p for messages. */
static const char *show(const rd *r, const char *p, char *buf, size_t size)
{
    size_t n = 0;
    if (p >= r->end)
        return "end of file";
    buf[n++] = '\'';
    for (int k = 0; k < 24 && p < r->end && !is_space((unsigned char)*p); k++, p++) {
        unsigned char c = (unsigned char)*p;
        if (n + 6 >= size)
            break;
        if (c < 0x20 || c >= 0x7f)
            n += (size_t)snprintf(buf + n, size - n, "\\x%02x", c);
        else
            buf[n++] = (char)c;
    }
    if (p < r->end && !is_space((unsigned char)*p) && n + 4 < size) {
        memcpy(buf + n, "...", 3);
        n += 3;
    }
    buf[n++] = '\'';
    buf[n] = '\0';
    return buf;
}

/* Whitespace including line ends; counts lines ("\r\n", "\n" and a lone
 * "\r" each end one). */
static void skip_ws(rd *r)
{
    const char *p = r->p, *e = r->end;
    while (p < e) {
        char c = *p;
        if (c == '\n') {
            r->line++;
            r->line_start = ++p;
        } else if (c == '\r') {
            p++;
            if (p < e && *p == '\n')
                continue;
            r->line++;
            r->line_start = p;
        } else if (c == ' ' || c == '\t' || c == '\v' || c == '\f') {
            p++;
        } else {
            break;
        }
    }
    r->p = p;
}

/* Whitespace within the line; a "\r" directly before "\n" counts as blank. */
static inline const char *skip_blank(const char *p, const char *e)
{
    while (p < e) {
        char c = *p;
        if (c == ' ' || c == '\t' || c == '\v' || c == '\f' ||
            (c == '\r' && p + 1 < e && p[1] == '\n'))
            p++;
        else
            break;
    }
    return p;
}

static inline bool at_eol(const char *p, const char *e)
{
    return p >= e || *p == '\n' || *p == '\r';
}

/* Steps over the line end at r->p (which skip_blank left there). */
static inline void eat_eol(rd *r)
{
    const char *p = r->p;
    if (p >= r->end)
        return;
    if (*p == '\r') {
        p++;
        if (p < r->end && *p == '\n')
            p++;
    } else if (*p == '\n') {
        p++;
    } else {
        return;
    }
    r->line++;
    r->line_start = p;
    r->p = p;
}

/* True when the bytes at p spell w followed by whitespace or the end. */
static bool at_word(const rd *r, const char *p, const char *w)
{
    size_t n = strlen(w);
    if ((size_t)(r->end - p) < n || memcmp(p, w, n) != 0)
        return false;
    return p + n == r->end || is_space((unsigned char)p[n]);
}

/* The rest of the line must be blank; then it is consumed. */
static bool end_of_line(rd *r, const char *after)
{
    r->p = skip_blank(r->p, r->end);
    if (!at_eol(r->p, r->end)) {
        char b[128];
        return rfail(r, r->p, AB_E_SYNTAX, "unexpected %s after %s", show(r, r->p, b, sizeof b),
                     after);
    }
    eat_eol(r);
    return true;
}

/* True when the token at p runs up to the end of the file and is a proper
 * prefix of one of `words` (case-insensitive with nocase): the file was cut
 * inside it, which is reported as TRUNCATED at the end, not as a bad token. */
static bool cut_inside(const rd *r, const char *p, const char *const *words, bool nocase)
{
    size_t len = (size_t)(r->end - p);
    if (len == 0)
        return false;
    for (const char *q = p; q < r->end; q++)
        if (is_space((unsigned char)*q))
            return false;
    for (; *words; words++) {
        const char *w = *words;
        if (strlen(w) <= len)
            continue;
        size_t k = 0;
        while (k < len && (nocase ? (p[k] | 0x20) == (w[k] | 0x20) : p[k] == w[k]))
            k++;
        if (k == len)
            return true;
    }
    return false;
}

static bool cut_fail(rd *r, const char *p)
{
    char b[128];
    return rfail(r, r->end, AB_E_TRUNCATED, "file ends inside %s", show(r, p, b, sizeof b));
}

/* Fails for a missing item at p (a line end or the end of the file). */
static bool missing(rd *r, const char *p, const char *what)
{
    if (p >= r->end)
        return rfail(r, p, AB_E_TRUNCATED, "file ends early: expected %s", what);
    return rfail(r, p, AB_E_SYNTAX, "expected %s before the end of the line", what);
}

/* One number on the current line. */
static bool line_number(rd *r, const char *what, double *out)
{
    const char *p = skip_blank(r->p, r->end);
    if (at_eol(p, r->end))
        return missing(r, p, what);
    const char *endp;
    numres res = parse_number(r->a, p, r->end, out, &endp);
    if (res == NUM_NOMEM)
        return nomem(r);
    if (res == NUM_BAD && endp >= r->end)
        return cut_fail(r, p);
    if (res != NUM_OK) {
        char b[128];
        return rfail(r, p, AB_E_NUMBER,
                     res == NUM_NONFINITE ? "%s %s is not a finite number" : "bad number %s for %s",
                     show(r, p, b, sizeof b), what);
    }
    r->p = endp;
    return true;
}

/* ------------------------------------------------------------------ */
/* Hierarchy                                                           */

#define NAME_SLOTS 4096 /* > 2 * (joints + End Sites), a power of two */

typedef struct jtab {
    ab_joint *joints;
    int count, cap, real; /* real: joints that are not End Sites */
    int *slots;           /* open addressing: joint index + 1, 0 = empty */
} jtab;

static uint32_t name_hash(const char *s, size_t n)
{
    uint32_t h = 2166136261u;
    for (size_t i = 0; i < n; i++)
        h = (h ^ (unsigned char)s[i]) * 16777619u;
    return h;
}

/* Adds a joint named s[0..n) (checked for duplicates); its index in *idx. */
static bool add_joint(rd *r, jtab *t, const char *at, const char *s, size_t n, int parent,
                      bool end_site, int *idx)
{
    uint32_t h = name_hash(s, n) & (NAME_SLOTS - 1);
    while (t->slots[h]) {
        const char *other = t->joints[t->slots[h] - 1].name;
        if (strncmp(other, s, n) == 0 && other[n] == '\0') {
            if (end_site)
                return rfail(r, at, AB_E_DUPLICATE,
                             "End Site would be named '%s', a name already taken", other);
            return rfail(r, at, AB_E_DUPLICATE, "duplicate joint name '%s'", other);
        }
        h = (h + 1) & (NAME_SLOTS - 1);
    }
    if (t->count == t->cap) {
        int ncap = t->cap ? t->cap * 2 : 64;
        ab_joint *nj = ab_arena_array(r->a, (size_t)ncap, sizeof *nj);
        if (!nj)
            return nomem(r);
        if (t->count)
            memcpy(nj, t->joints, (size_t)t->count * sizeof *nj);
        t->joints = nj;
        t->cap = ncap;
    }
    char *name = ab_arena_strndup(r->a, s, n);
    if (!name)
        return nomem(r);
    ab_joint *j = &t->joints[t->count];
    memset(j, 0, sizeof *j);
    j->name = name;
    j->parent = parent;
    j->offset = ab_v3_make(0, 0, 0);
    j->rest_rot = ab_quat_identity();
    j->rest_scale = ab_v3_make(1, 1, 1);
    j->end_site = end_site ? 1 : 0;
    t->slots[h] = t->count + 1;
    *idx = t->count++;
    if (!end_site)
        t->real++;
    return true;
}

/* A joint name: the rest of the line, blanks trimmed. */
static bool read_name(rd *r, const char **s, size_t *n)
{
    const char *p = skip_blank(r->p, r->end), *e = r->end;
    const char *start = p, *last = p;
    while (p < e && *p != '\n' && *p != '\r') {
        unsigned char c = (unsigned char)*p;
        if (c == ' ' || c == '\t') {
            p++;
            continue;
        }
        if (c < 0x20 || c == 0x7f)
            return rfail(r, p, AB_E_SYNTAX, "control character \\x%02x in a joint name", c);
        if (c == '{' || c == '}')
            return rfail(r, p, AB_E_SYNTAX, "'%c' in a joint name (the brace goes on its own line)",
                         c);
        last = ++p;
        if ((size_t)(last - start) > AB_BVH_MAX_NAME)
            return rfail(r, start, AB_E_LIMIT, "joint name longer than %d bytes", AB_BVH_MAX_NAME);
    }
    if (last == start)
        return missing(r, p, "a joint name");
    *s = start;
    *n = (size_t)(last - start);
    r->p = p;
    return true;
}

static bool expect_open(rd *r)
{
    skip_ws(r);
    if (r->p >= r->end)
        return rfail(r, r->p, AB_E_TRUNCATED, "file ends early: expected '{'");
    if (*r->p != '{') {
        char b[128];
        return rfail(r, r->p, AB_E_SYNTAX, "expected '{', found %s", show(r, r->p, b, sizeof b));
    }
    r->p++;
    return true;
}

static bool read_offset(rd *r, ab_joint *j)
{
    double v[3];
    for (int k = 0; k < 3; k++)
        if (!line_number(r, "an OFFSET value", &v[k]))
            return false;
    j->offset = ab_v3_make(v[0], v[1], v[2]);
    return end_of_line(r, "the three OFFSET values");
}

static int channel_from(const char *s, size_t n)
{
    static const char *const names[6] = {"xposition", "yposition", "zposition",
                                         "xrotation", "yrotation", "zrotation"};
    if (n != 9)
        return -1;
    for (int c = 0; c < 6; c++) {
        size_t k = 0;
        while (k < 9 && (s[k] | 0x20) == names[c][k])
            k++;
        if (k == 9)
            return c;
    }
    return -1;
}

static bool read_channels(rd *r, ab_joint *j)
{
    const char *p = skip_blank(r->p, r->end), *e = r->end;
    char b[128];
    if (at_eol(p, e))
        return missing(r, p, "the channel count");
    long count = 0;
    const char *q = p;
    while (q < e && is_digit((unsigned char)*q) && count < 1000)
        count = count * 10 + (*q++ - '0');
    if (q == p || (q < e && !is_space((unsigned char)*q))) {
        double dummy;
        const char *endp;
        if (parse_number(r->a, p, e, &dummy, &endp) == NUM_OK)
            return rfail(r, p, AB_E_RANGE, "channel count %s is not 0 to 6",
                         show(r, p, b, sizeof b));
        return rfail(r, p, AB_E_NUMBER, "bad channel count %s", show(r, p, b, sizeof b));
    }
    if (count > 6)
        return rfail(r, p, AB_E_RANGE, "channel count %s is not 0 to 6", show(r, p, b, sizeof b));
    bool seen[6] = {false};
    for (int k = 0; k < (int)count; k++) {
        q = skip_blank(q, e);
        if (at_eol(q, e)) {
            if (q >= e)
                return rfail(r, q, AB_E_TRUNCATED, "file ends early: CHANNELS %ld lists %d names",
                             count, k);
            return rfail(r, q, AB_E_SYNTAX, "CHANNELS %ld lists only %d channel names", count, k);
        }
        const char *w = q;
        while (q < e && !is_space((unsigned char)*q))
            q++;
        int c = channel_from(w, (size_t)(q - w));
        static const char *const chan_words[] = {"xposition", "yposition", "zposition", "xrotation",
                                                 "yrotation", "zrotation", NULL};
        if (c < 0 && cut_inside(r, w, chan_words, true))
            return cut_fail(r, w);
        if (c < 0)
            return rfail(r, w, AB_E_UNKNOWN, "unknown channel %s", show(r, w, b, sizeof b));
        if (seen[c])
            return rfail(r, w, AB_E_DUPLICATE, "channel %s listed twice", show(r, w, b, sizeof b));
        seen[c] = true;
        j->chan[k] = (uint8_t)c;
    }
    j->nchan = (uint8_t)count;
    q = skip_blank(q, e);
    if (!at_eol(q, e))
        return rfail(r, q, AB_E_SYNTAX, "CHANNELS %ld lists more than %ld channel names", count,
                     count);
    r->p = q;
    eat_eol(r);
    return true;
}

enum { LV_OFFSET = 1, LV_CHANNELS = 2, LV_CHILD = 4, LV_END = 8 };
typedef struct level {
    int joint;
    int flags;
} level;

static bool parse_hierarchy(rd *r, jtab *t)
{
    char b[128];
    skip_ws(r);
    if (r->p >= r->end)
        return rfail(r, r->p, AB_E_TRUNCATED, "file ends early: expected HIERARCHY");
    static const char *const w_hier[] = {"HIERARCHY", NULL};
    static const char *const w_top[] = {"ROOT", "MOTION", NULL};
    static const char *const w_body[] = {"OFFSET", "CHANNELS", "JOINT", "End", NULL};
    static const char *const w_site[] = {"Site", NULL};
    static const char *const w_end[] = {"OFFSET", NULL};
    if (!at_word(r, r->p, "HIERARCHY") && cut_inside(r, r->p, w_hier, false))
        return cut_fail(r, r->p);
    if (!at_word(r, r->p, "HIERARCHY")) {
        rfail(r, r->p, AB_E_SYNTAX, "expected HIERARCHY, found %s", show(r, r->p, b, sizeof b));
        /* a model given where a BVH is read: say what reads it */
        if (r->path && ab_model_ext_known(r->path))
            ab_err_hint(r->err,
                        "%s is a model file: 'anim-bake convert %s --clip NAME -o OUT.bvh' writes "
                        "a clip of it as BVH (anim-bake info lists its clips)",
                        r->path, r->path);
        return false;
    }
    r->p += 9;
    /* One level per open joint; an End Site may sit one below the deepest. */
    static const int max_depth = AB_SKEL_MAX_JOINTS;
    level st[AB_SKEL_MAX_JOINTS + 1];
    int depth = 0, roots = 0;
    for (;;) {
        skip_ws(r);
        const char *at = r->p;
        if (depth == 0) {
            if (at >= r->end)
                return rfail(r, at, AB_E_TRUNCATED, "file ends early: expected %s",
                             roots ? "ROOT or MOTION" : "ROOT");
            if (roots && at_word(r, at, "MOTION")) {
                r->p += 6;
                return true;
            }
            if (!at_word(r, at, "ROOT") && cut_inside(r, at, w_top, false))
                return cut_fail(r, at);
            if (!at_word(r, at, "ROOT"))
                return rfail(r, at, AB_E_SYNTAX, "expected %s, found %s",
                             roots ? "ROOT or MOTION" : "ROOT", show(r, at, b, sizeof b));
            if (t->real >= AB_SKEL_MAX_JOINTS)
                return rfail(r, at, AB_E_LIMIT, "more than %d joints", AB_SKEL_MAX_JOINTS);
            r->p += 4;
            const char *name;
            size_t n;
            int idx;
            if (!read_name(r, &name, &n) || !add_joint(r, t, name, name, n, -1, false, &idx) ||
                !expect_open(r))
                return false;
            st[depth++] = (level){idx, 0};
            roots++;
            continue;
        }
        level *lv = &st[depth - 1];
        ab_joint *j = &t->joints[lv->joint];
        bool end_site = lv->flags & LV_END;
        if (at >= r->end)
            return rfail(r, at, AB_E_TRUNCATED, "file ends inside %s '%s': expected '}'",
                         end_site ? "End Site" : "joint", j->name);
        if (*at == '}') {
            if (!(lv->flags & LV_OFFSET))
                return rfail(r, at, AB_E_SYNTAX, "%s '%s' has no OFFSET",
                             end_site ? "End Site" : "joint", j->name);
            r->p++;
            depth--;
            continue;
        }
        if (at_word(r, at, "OFFSET")) {
            if (lv->flags & LV_OFFSET)
                return rfail(r, at, AB_E_SYNTAX, "second OFFSET in '%s'", j->name);
            if (lv->flags & LV_CHILD)
                return rfail(r, at, AB_E_SYNTAX, "OFFSET of '%s' after its children", j->name);
            r->p += 6;
            if (!read_offset(r, j))
                return false;
            /* every joint's rest position (the OFFSETs down to it) must be
             * a number: 1e308 twice is none */
            ab_v3 sum = j->offset;
            for (int q = j->parent; q >= 0; q = t->joints[q].parent)
                sum = ab_v3_add(sum, t->joints[q].offset);
            if (!(isfinite(sum.x) && isfinite(sum.y) && isfinite(sum.z)))
                return rfail(r, at, AB_E_NUMBER,
                             "the OFFSETs down to '%s' add up past the largest number", j->name);
            lv->flags |= LV_OFFSET;
        } else if (!end_site && at_word(r, at, "CHANNELS")) {
            if (lv->flags & LV_CHANNELS)
                return rfail(r, at, AB_E_SYNTAX, "second CHANNELS in '%s'", j->name);
            if (lv->flags & LV_CHILD)
                return rfail(r, at, AB_E_SYNTAX, "CHANNELS of '%s' after its children", j->name);
            r->p += 8;
            if (!read_channels(r, j))
                return false;
            lv->flags |= LV_CHANNELS;
        } else if (!end_site && at_word(r, at, "JOINT")) {
            if (!(lv->flags & LV_OFFSET))
                return rfail(r, at, AB_E_SYNTAX, "expected OFFSET of '%s' before its children",
                             j->name);
            if (depth >= max_depth)
                return rfail(r, at, AB_E_LIMIT, "joints nested deeper than %d", max_depth);
            if (t->real >= AB_SKEL_MAX_JOINTS)
                return rfail(r, at, AB_E_LIMIT, "more than %d joints", AB_SKEL_MAX_JOINTS);
            r->p += 5;
            const char *name;
            size_t n;
            int idx;
            int parent = lv->joint;
            if (!read_name(r, &name, &n) || !add_joint(r, t, name, name, n, parent, false, &idx) ||
                !expect_open(r))
                return false;
            st[depth - 1].flags |= LV_CHILD;
            st[depth++] = (level){idx, 0};
        } else if (!end_site && at_word(r, at, "End")) {
            if (!(lv->flags & LV_OFFSET))
                return rfail(r, at, AB_E_SYNTAX, "expected OFFSET of '%s' before its End Site",
                             j->name);
            const char *q = skip_blank(at + 3, r->end);
            if (q >= r->end)
                return rfail(r, q, AB_E_TRUNCATED, "file ends early: expected 'Site' after 'End'");
            if (!at_word(r, q, "Site") && cut_inside(r, q, w_site, false))
                return cut_fail(r, q);
            if (!at_word(r, q, "Site"))
                return rfail(r, q, AB_E_SYNTAX, "expected 'Site' after 'End', found %s",
                             show(r, q, b, sizeof b));
            r->p = q + 4;
            if (!end_of_line(r, "End Site"))
                return false;
            /* The name is the parent's plus ".End", as Blender and the
             * cross-check tools name End Sites. */
            char name[AB_BVH_MAX_NAME + 8];
            int n = snprintf(name, sizeof name, "%s.End", j->name);
            int idx;
            int parent = lv->joint;
            if (!add_joint(r, t, at, name, (size_t)n, parent, true, &idx) || !expect_open(r))
                return false;
            st[depth - 1].flags |= LV_CHILD;
            st[depth++] = (level){idx, LV_END};
        } else {
            if (cut_inside(r, at, end_site ? w_end : w_body, false))
                return cut_fail(r, at);
            return rfail(r, at, AB_E_SYNTAX, "expected %s, found %s",
                         end_site ? "OFFSET or '}' in an End Site"
                                  : "OFFSET, CHANNELS, JOINT, End Site or '}'",
                         show(r, at, b, sizeof b));
        }
    }
}

/* ------------------------------------------------------------------ */
/* Motion                                                              */

/* "Word" [blanks] ":" at r->p; leaves r->p after the colon. */
static bool expect_label(rd *r, const char *word, const char *shown)
{
    char b[128];
    skip_ws(r);
    const char *at = r->p, *e = r->end;
    if (at >= e)
        return rfail(r, at, AB_E_TRUNCATED, "file ends early: expected '%s'", shown);
    const char *p = at;
    /* "Frame Time": the words may be separated by any blanks. */
    for (const char *w = word; *w;) {
        if (*w == ' ') {
            if (p >= e || (*p != ' ' && *p != '\t'))
                goto bad;
            p = skip_blank(p, e);
            w++;
            continue;
        }
        if (p >= e || *p != *w)
            goto bad;
        p++;
        w++;
    }
    p = skip_blank(p, e);
    if (p >= e || *p != ':')
        goto bad;
    r->p = p + 1;
    return true;
bad:
    if (p >= e) /* the label matched as far as the file goes */
        return cut_fail(r, at);
    return rfail(r, at, AB_E_SYNTAX, "expected '%s', found %s", shown, show(r, at, b, sizeof b));
}

static bool read_frame_count(rd *r, long *out)
{
    char b[128];
    const char *p = skip_blank(r->p, r->end), *e = r->end;
    if (at_eol(p, e))
        return missing(r, p, "the frame count");
    const char *q = p;
    bool neg = false;
    if (*q == '-' || *q == '+') {
        neg = *q == '-';
        q++;
    }
    const char *digits = q;
    long n = 0;
    bool big = false;
    while (q < e && is_digit((unsigned char)*q)) {
        if (n > (LONG_MAX - 9) / 10)
            big = true;
        else
            n = n * 10 + (*q - '0');
        q++;
    }
    if (q == digits && q >= e)
        return cut_fail(r, p);
    if (q == digits || (q < e && !is_space((unsigned char)*q)))
        return rfail(r, p, AB_E_NUMBER, "frame count %s is not a whole number",
                     show(r, p, b, sizeof b));
    if (neg || n < 1)
        return rfail(r, p, AB_E_RANGE, "frame count %s must be at least 1",
                     show(r, p, b, sizeof b));
    if (big)
        return rfail(r, p, AB_E_RANGE, "frame count %s is too large", show(r, p, b, sizeof b));
    r->p = q;
    *out = n;
    return true;
}

static bool grow_values(rd *r, double **values, long *cap, long need_max, int nch)
{
    long ncap = *cap > need_max / 2 ? need_max : *cap * 2;
    double *nv = ab_arena_array(r->a, (size_t)ncap, (size_t)nch * sizeof(double));
    if (!nv)
        return nomem(r);
    memcpy(nv, *values, (size_t)*cap * (size_t)nch * sizeof(double));
    *values = nv;
    *cap = ncap;
    return true;
}

/* Counts the lines from p on that hold anything but blanks. */
static long count_nonblank_lines(const char *p, const char *e)
{
    long n = 0;
    bool content = false;
    for (; p < e; p++) {
        char c = *p;
        if (c == '\n' || c == '\r') {
            n += content;
            content = false;
        } else if (!is_space((unsigned char)c)) {
            content = true;
        }
    }
    return n + content;
}

static bool parse_motion(rd *r, const ab_skel *skel, ab_clip *out)
{
    char b[128];
    long frames = 0;
    double ft = 0;
    if (!expect_label(r, "Frames", "Frames:"))
        return false;
    const char *count_at = skip_blank(r->p, r->end);
    if (!read_frame_count(r, &frames) || !end_of_line(r, "the frame count"))
        return false;
    if (!expect_label(r, "Frame Time", "Frame Time:"))
        return false;
    const char *at = skip_blank(r->p, r->end);
    if (!line_number(r, "the frame time", &ft))
        return false;
    if (!(ft > 0))
        return rfail(r, at, AB_E_RANGE, "frame time %s must be greater than 0",
                     show(r, at, b, sizeof b));
    if (!isfinite(1.0 / ft)) /* a subnormal: its rate overflows */
        return rfail(r, at, AB_E_RANGE, "frame time %s is too small: its rate is past the largest number",
                     show(r, at, b, sizeof b));
    if (!end_of_line(r, "the frame time"))
        return false;

    const int nch = skel->nchannels;
    const char *e = r->end;
    out->frames = frames;
    out->declared_frames = frames;
    out->frame_time = ft;
    if (nch == 0) {
        /* Nothing to read per frame, so no data bounds the count: a limit
         * does (else a short file could make writers emit 2^63 lines). */
        if (frames > AB_BVH_MAX_FRAMES_NO_CHANNELS)
            return rfail(r, count_at, AB_E_LIMIT,
                         "%ld frames of a skeleton without channels: more than the limit of %ld",
                         frames, (long)AB_BVH_MAX_FRAMES_NO_CHANNELS);
        /* Any text left is values for channels that do not exist. */
        skip_ws(r);
        if (r->p < e)
            return rfail(r, r->p, AB_E_SYNTAX, "the skeleton has no channels, but %s follows",
                         show(r, r->p, b, sizeof b));
        out->values = ab_arena_alloc(r->a, sizeof(double));
        return out->values ? true : nomem(r);
    }

    /* Storage. A frame of nch values takes at least 2 * nch - 1 bytes, so
     * no more frames than the bytes left could hold are ever stored (one
     * more is allowed for, to fail inside it). When the header's count is
     * about what the first data line's length suggests, it is allocated at
     * once; otherwise storage starts small and doubles as frames arrive, so
     * a header that lies costs memory only in proportion to the data. */
    size_t left = (size_t)(e - r->p);
    size_t fit = ((left + 1) / 2) / (size_t)nch + 1;
    long maxf = (size_t)frames < fit ? frames : (long)fit;
    const char *nl = memchr(r->p, '\n', left);
    size_t first = nl ? (size_t)(nl - r->p) + 1 : left;
    if (first < (size_t)nch * 2)
        first = (size_t)nch * 2;
    size_t est = left / first;
    est += est / 4 + 64;
    long cap = (size_t)maxf <= est ? maxf : (maxf < 1024 ? maxf : 1024);
    double *values = ab_arena_array(r->a, (size_t)cap, (size_t)nch * sizeof(double));
    if (!values)
        return nomem(r);

    const char *p = r->p;
    for (long f = 0; f < frames; f++) {
        /* Blank lines between frames are skipped. */
        for (;;) {
            p = skip_blank(p, e);
            if (p >= e) {
                r->p = p;
                return rfail(r, p, AB_E_TRUNCATED, "file ends after %ld of %ld frames", f, frames);
            }
            if (*p != '\n' && *p != '\r')
                break;
            r->p = p;
            eat_eol(r);
            p = r->p;
        }
        if (f == cap && !grow_values(r, &values, &cap, maxf, nch))
            return false;
        double *dst = values + (size_t)f * (size_t)nch;
        for (int c = 0; c < nch; c++) {
            if (c > 0) {
                p = skip_blank(p, e);
                if (at_eol(p, e)) {
                    r->p = p;
                    if (p >= e)
                        return rfail(r, p, AB_E_TRUNCATED,
                                     "file ends inside frame %ld: %d of %d values", f, c, nch);
                    return rfail(r, p, AB_E_SYNTAX, "frame %ld has %d values, expected %d", f, c,
                                 nch);
                }
            }
            const char *endp;
            numres res = parse_number(r->a, p, e, &dst[c], &endp);
            if (res != NUM_OK) {
                r->p = p;
                if (res == NUM_NOMEM)
                    return nomem(r);
                if (res == NUM_BAD && endp >= e)
                    return cut_fail(r, p);
                return rfail(r, p, AB_E_NUMBER,
                             res == NUM_NONFINITE ? "value %s is not a finite number"
                                                  : "bad number %s",
                             show(r, p, b, sizeof b));
            }
            p = endp;
        }
        p = skip_blank(p, e);
        r->p = p;
        if (!at_eol(p, e))
            return rfail(r, p, AB_E_SYNTAX, "frame %ld has more than %d values", f, nch);
        eat_eol(r);
        p = r->p;
    }
    r->p = p;
    skip_ws(r);
    if (r->p < e) {
        long extra = count_nonblank_lines(r->p, e);
        int line, col;
        locate(r, r->p, &line, &col);
        ab_warn(r->err, r->path, line, col,
                "%ld more frame line%s than 'Frames: %ld' declares; %s ignored", extra,
                extra == 1 ? "" : "s", frames, extra == 1 ? "it is" : "they are");
    }
    out->values = values;
    return true;
}

bool ab_bvh_read(const char *bytes, size_t len, const char *path, ab_arena *a, ab_clip *out,
                 ab_err *err)
{
    memset(out, 0, sizeof *out);
    rd r = {bytes, bytes, bytes + len, bytes, 1, path, err, a};
    if (!bytes && len)
        return ab_err_set(err, AB_E_IO, path, 0, 0, "no input");
    if (!bytes)
        r.base = r.p = r.end = r.line_start = "";
    /* A UTF-8 byte order mark, as Windows editors write it. */
    if (len >= 3 && memcmp(bytes, "\xEF\xBB\xBF", 3) == 0)
        r.p = r.line_start = bytes + 3;
    jtab t = {0};
    t.slots = ab_arena_array(a, NAME_SLOTS, sizeof *t.slots);
    if (!t.slots)
        return nomem(&r);
    if (!parse_hierarchy(&r, &t))
        return false;
    ab_clip c = {0};
    c.skel.joints = t.joints;
    c.skel.count = t.count;
    ab_skel_index_channels(&c.skel);
    if (!parse_motion(&r, &c.skel, &c))
        return false;
    *out = c;
    return true;
}

/* The first bytes of a BVH stream (ab_file_look): a stream whose first
 * word is not HIERARCHY fails there, with the error the reader gives
 * there, before the rest of it is read. */
static bool bvh_look(const char *bytes, size_t n, bool ended, const char *path, ab_err *err)
{
    if (ended)
        return true; /* all of it is read anyway */
    size_t i = n >= 3 && memcmp(bytes, "\xef\xbb\xbf", 3) == 0 ? 3 : 0;
    while (i < n && bytes[i] && strchr(" \t\r\n\v\f", bytes[i]))
        i++;
    if (i + 9 > n || memcmp(bytes + i, "HIERARCHY", 9) == 0)
        return true; /* too few words yet to tell, or a BVH */
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    bool ok = ab_bvh_read(bytes, n, path, &a, &c, err);
    ab_arena_free(&a);
    return ok;
}

bool ab_bvh_read_file(const char *path, ab_arena *a, ab_clip *out, ab_err *err)
{
    memset(out, 0, sizeof *out);
    /* A regular file is mapped rather than copied: no second copy of a
     * large clip in memory, and (with MAP_POPULATE) no page fault per 4 KiB
     * of it. Standard input, pipes and devices are read into memory. */
    int fd = strcmp(path, "-") == 0 ? -1 : open(path, O_RDONLY);
    struct stat st;
    if (fd >= 0 && fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) {
        if ((unsigned long long)st.st_size > AB_IO_MAX_FILE) {
            close(fd);
            return ab_err_set(err, AB_E_LIMIT, path, 0, 0,
                              "file is %lld bytes, larger than the limit of %zu",
                              (long long)st.st_size, AB_IO_MAX_FILE);
        }
        size_t len = (size_t)st.st_size;
        if (len == 0) {
            close(fd);
            return ab_bvh_read("", 0, path, a, out, err);
        }
        int flags = MAP_PRIVATE;
#ifdef MAP_POPULATE
        flags |= MAP_POPULATE;
#endif
        void *m = mmap(NULL, len, PROT_READ, flags, fd, 0);
        close(fd);
        if (m != MAP_FAILED) {
            bool ok = ab_bvh_read(m, len, path, a, out, err);
            munmap(m, len);
            return ok;
        }
    } else if (fd >= 0) {
        close(fd);
    }
    char *bytes;
    size_t len;
    if (!ab_file_read_looking(path, AB_IO_MAX_FILE, bvh_look, &bytes, &len, err))
        return false;
    bool ok = ab_bvh_read(bytes, len, path, a, out, err);
    ab_mem_free(bytes);
    return ok;
}

/* ------------------------------------------------------------------ */
/* Writer                                                              */

#define WBUF_CAP ((size_t)1 << 20)
/* Room one formatted value may need: "%.*f" of 1e308 is 309 digits. */
#define WSLACK 512
#define WMAX_PRECISION 17

static const uint64_t pow10_u64[20] = {1ull,
                                       10ull,
                                       100ull,
                                       1000ull,
                                       10000ull,
                                       100000ull,
                                       1000000ull,
                                       10000000ull,
                                       100000000ull,
                                       1000000000ull,
                                       10000000000ull,
                                       100000000000ull,
                                       1000000000000ull,
                                       10000000000000ull,
                                       100000000000000ull,
                                       1000000000000000ull,
                                       10000000000000000ull,
                                       100000000000000000ull,
                                       1000000000000000000ull,
                                       10000000000000000000ull};

static const char digit_pairs[201] = "00010203040506070809"
                                     "10111213141516171819"
                                     "20212223242526272829"
                                     "30313233343536373839"
                                     "40414243444546474849"
                                     "50515253545556575859"
                                     "60616263646566676869"
                                     "70717273747576777879"
                                     "80818283848586878889"
                                     "90919293949596979899";

/* Fixed-point text of finite v with `prec` decimals, as "%.*f" prints it
 * (exact value, ties to even) except that a value that rounds to zero is
 * never printed with a minus sign. Returns the length (no NUL). */
static size_t fmt_fixed(double v, int prec, char *o)
{
    double s = pow10_exact[prec];
    double hi = v * s;
    if (fabs(hi) < 4503599627370496.0) { /* 2^52: integers and halves are exact */
        /* hi + lo is the exact product; rounding hi to an integer (ties to
         * even, the 2^52 trick) and correcting by lo when hi sits exactly
         * on a half gives the correctly rounded v * 10^prec. */
        double lo = fma(v, s, -hi);
        double rr = hi >= 0 ? (hi + 4503599627370496.0) - 4503599627370496.0
                            : (hi - 4503599627370496.0) + 4503599627370496.0;
        double f = hi - rr;
        if (f == 0.5 && lo > 0)
            rr += 1;
        else if (f == -0.5 && lo < 0)
            rr -= 1;
        int64_t q = (int64_t)rr;
        uint64_t u = q < 0 ? (uint64_t)(-q) : (uint64_t)q;
        uint64_t ip = u / pow10_u64[prec], fp = u % pow10_u64[prec];
        int ni = 1;
        while (ni < 20 && ip >= pow10_u64[ni])
            ni++;
        size_t len = (size_t)(q < 0) + (size_t)ni + (prec > 0 ? 1 + (size_t)prec : 0);
        /* Digits from the right, two at a time, straight into o. */
        char *w = o + len;
        int k = prec;
        for (; k >= 2; k -= 2) {
            w -= 2;
            memcpy(w, digit_pairs + (fp % 100) * 2, 2);
            fp /= 100;
        }
        if (k == 1)
            *--w = (char)('0' + fp);
        if (prec > 0)
            *--w = '.';
        while (ip >= 100) {
            w -= 2;
            memcpy(w, digit_pairs + (ip % 100) * 2, 2);
            ip /= 100;
        }
        if (ip >= 10) {
            w -= 2;
            memcpy(w, digit_pairs + ip * 2, 2);
        } else {
            *--w = (char)('0' + ip);
        }
        if (q < 0)
            *--w = '-';
        return len;
    }
    /* |v| * 10^prec >= 2^52: never rounds to zero, so no sign to drop. */
    int n = snprintf(o, WSLACK, "%.*f", prec, v);
    if (n < 0)
        n = 0;
    if ((size_t)n >= WSLACK)
        n = WSLACK - 1;
    return (size_t)n;
}

/* The shortest "%.*g" text that strtod reads back as v. */
static void fmt_shortest(double v, char *o, size_t size)
{
    for (int p = 1; p <= 17; p++) {
        snprintf(o, size, "%.*g", p, v);
        if (strtod(o, NULL) == v)
            return;
    }
}

static bool wflush(ab_bvh_writer *w, ab_err *err)
{
    if (w->used == 0)
        return true;
    size_t n = w->used;
    w->used = 0;
    return ab_out_write(w->out, w->buf, n, err);
}

static bool wput(ab_bvh_writer *w, const char *s, size_t n, ab_err *err)
{
    if (n > w->cap - w->used) {
        if (!wflush(w, err))
            return false;
        if (n > w->cap)
            return ab_out_write(w->out, s, n, err);
    }
    memcpy(w->buf + w->used, s, n);
    w->used += n;
    return true;
}

static bool wputs(ab_bvh_writer *w, const char *s, ab_err *err)
{
    return wput(w, s, strlen(s), err);
}

static bool windent(ab_bvh_writer *w, int depth, ab_err *err)
{
    const char *unit = w->opts.indent_tabs ? "\t" : "  ";
    for (int k = 0; k < depth; k++)
        if (!wputs(w, unit, err))
            return false;
    return true;
}

/* Appends one value, after a blank unless it is the first on the line. */
static inline bool wvalue(ab_bvh_writer *w, double v, bool sep, ab_err *err)
{
    if (w->cap - w->used < WSLACK + 2 && !wflush(w, err))
        return false;
    if (sep)
        w->buf[w->used++] = ' ';
    w->used += fmt_fixed(v, w->opts.precision, w->buf + w->used);
    return true;
}

static const char *const chan_names[6] = {"Xposition", "Yposition", "Zposition",
                                          "Xrotation", "Yrotation", "Zrotation"};

/* A name the reader gives back unchanged. */
static bool writable_name(const char *s)
{
    size_t n = strlen(s);
    if (n == 0 || n > AB_BVH_MAX_NAME || s[0] == ' ' || s[0] == '\t' || s[n - 1] == ' ' ||
        s[n - 1] == '\t')
        return false;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        if ((c < 0x20 && c != '\t') || c == 0x7f || c == '{' || c == '}' || c == '\v' || c == '\f')
            return false;
    }
    return true;
}

static bool write_failed(ab_bvh_writer *w)
{
    ab_bvh_writer_discard(w);
    return false;
}

/* Checks that the skeleton can be written as BVH that reads back the same,
 * and fills w->order (joints depth-first, children in index order) and the
 * depth of each joint (w->order + count). A skeleton already stored
 * depth-first gives the identity order. */
static bool writer_plan(ab_bvh_writer *w, const ab_skel *s, ab_err *err)
{
    if (!ab_skel_validate(s, err))
        return false;
    int n = s->count;
    int *order = w->order, *depth = order + n, *next = depth + n, *head = next + n;
    int *stack = head + n;
    for (int i = 0; i < n; i++)
        head[i] = next[i] = -1;
    int roots = -1;
    /* Child lists in index order: walk backwards, push to the front. */
    for (int i = n - 1; i >= 0; i--) {
        int p = s->joints[i].parent;
        int *h = p < 0 ? &roots : &head[p];
        next[i] = *h;
        *h = i;
    }
    for (int i = 0; i < n; i++) {
        const ab_joint *j = &s->joints[i];
        if (j->end_site && (j->nchan != 0 || head[i] >= 0 || j->parent < 0))
            return ab_err_set(err, AB_E_UNSUPPORTED, NULL, 0, 0,
                              "End Site '%s' has %s: BVH cannot write that", j->name,
                              j->nchan       ? "channels"
                              : head[i] >= 0 ? "children"
                                             : "no parent");
        if (!j->end_site && !writable_name(j->name))
            return ab_err_set(err, AB_E_UNSUPPORTED, NULL, 0, 0,
                              "joint name '%.64s' cannot be written to BVH (empty, longer than "
                              "%d bytes, blanks at an end, braces or control characters)",
                              j->name, AB_BVH_MAX_NAME);
        bool seen[6] = {false};
        for (int c = 0; c < j->nchan; c++) {
            if (j->chan[c] > AB_CH_ZROT || seen[j->chan[c]])
                return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "joint '%s' has a bad channel list",
                                  j->name);
            seen[j->chan[c]] = true;
        }
        if (j->first_chan < 0 || j->first_chan + j->nchan > s->nchannels)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                              "joint '%s' has channels outside the frame layout", j->name);
    }
    /* Pre-order walk with an explicit stack (at most n entries). With at
     * most AB_SKEL_MAX_JOINTS real joints (checked above) no chain can nest
     * deeper than the reader allows. */
    int k = 0, sp = 0;
    for (int rt = roots; rt >= 0; rt = next[rt]) {
        depth[rt] = 0;
        stack[sp++] = rt;
        while (sp > 0) {
            int i = stack[--sp];
            order[k++] = i;
            int cnt = 0;
            for (int c = head[i]; c >= 0; c = next[c])
                cnt++;
            /* The first child goes on top so it comes out first. */
            int slot = sp + cnt - 1;
            for (int c = head[i]; c >= 0; c = next[c]) {
                depth[c] = depth[i] + 1;
                stack[slot--] = c;
            }
            sp += cnt;
        }
    }
    return true;
}

static bool write_hierarchy(ab_bvh_writer *w, ab_err *err)
{
    const ab_skel *s = w->skel;
    int n = s->count;
    const int *order = w->order, *depth = order + n;
    char num[3][WSLACK];
    if (!wputs(w, "HIERARCHY\n", err))
        return false;
    int open = 0; /* braces open */
    for (int k = 0; k < n; k++) {
        int i = order[k];
        const ab_joint *j = &s->joints[i];
        while (open > depth[i]) {
            open--;
            if (!windent(w, open, err) || !wputs(w, "}\n", err))
                return false;
        }
        if (!windent(w, depth[i], err))
            return false;
        if (j->end_site) {
            if (!wputs(w, "End Site\n", err))
                return false;
        } else if (!wputs(w, j->parent < 0 ? "ROOT " : "JOINT ", err) || !wputs(w, j->name, err) ||
                   !wputs(w, "\n", err)) {
            return false;
        }
        if (!windent(w, depth[i], err) || !wputs(w, "{\n", err))
            return false;
        open++;
        size_t l0 = fmt_fixed(j->offset.x, w->opts.precision, num[0]);
        size_t l1 = fmt_fixed(j->offset.y, w->opts.precision, num[1]);
        size_t l2 = fmt_fixed(j->offset.z, w->opts.precision, num[2]);
        if (!windent(w, depth[i] + 1, err) || !wputs(w, "OFFSET ", err) ||
            !wput(w, num[0], l0, err) || !wputs(w, " ", err) || !wput(w, num[1], l1, err) ||
            !wputs(w, " ", err) || !wput(w, num[2], l2, err) || !wputs(w, "\n", err))
            return false;
        if (!j->end_site) {
            char line[96];
            int len = snprintf(line, sizeof line, "CHANNELS %d", j->nchan);
            for (int c = 0; c < j->nchan; c++)
                len +=
                    snprintf(line + len, sizeof line - (size_t)len, " %s", chan_names[j->chan[c]]);
            if (!windent(w, depth[i] + 1, err) || !wput(w, line, (size_t)len, err) ||
                !wputs(w, "\n", err))
                return false;
        }
    }
    while (open > 0) {
        open--;
        if (!windent(w, open, err) || !wputs(w, "}\n", err))
            return false;
    }
    return true;
}

bool ab_bvh_writer_begin(ab_bvh_writer *w, ab_out *out, const ab_skel *skel, long frames,
                         double frame_time, const ab_bvh_write_opts *opts, ab_err *err)
{
    memset(w, 0, sizeof *w);
    w->out = out;
    w->skel = skel;
    w->opts.precision = 6;
    w->opts.indent_tabs = 1;
    if (opts) {
        if (opts->precision < 0 || opts->precision > WMAX_PRECISION)
            return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "precision %d is not 0 to %d",
                              opts->precision, WMAX_PRECISION);
        w->opts.precision = opts->precision;
        w->opts.indent_tabs = opts->indent_tabs != 0;
    }
    if (!skel || skel->count <= 0)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "skeleton has no joints");
    if (frames < 1)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "a BVH file holds at least 1 frame, not %ld",
                          frames);
    if (!(frame_time > 0) || !isfinite(frame_time) || !isfinite(1.0 / frame_time))
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0,
                          "frame time %g is not positive and finite, with a finite rate", frame_time);
    w->frames_expected = frames;
    size_t nint;
    if (!ab_mul_size((size_t)skel->count, 5 * sizeof(int), &nint))
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory writing BVH");
    w->order = ab_mem_alloc(nint);
    w->buf = ab_mem_alloc(WBUF_CAP);
    if (!w->order || !w->buf) {
        ab_bvh_writer_discard(w);
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory writing BVH");
    }
    w->cap = WBUF_CAP;
    if (!writer_plan(w, skel, err) || !write_hierarchy(w, err))
        return write_failed(w);
    char head[96];
    char ft[40];
    fmt_shortest(frame_time, ft, sizeof ft);
    int n = snprintf(head, sizeof head, "MOTION\nFrames: %ld\nFrame Time: %s\n", frames, ft);
    if (!wput(w, head, (size_t)n, err))
        return write_failed(w);
    return true;
}

bool ab_bvh_writer_frame(ab_bvh_writer *w, const double *values, ab_err *err)
{
    if (!w->buf)
        return ab_err_set(err, AB_E_FAILED, NULL, 0, 0, "BVH writer is not open");
    if (w->frames_written >= w->frames_expected)
        return ab_err_set(err, AB_E_MISMATCH, NULL, 0, 0,
                          "more frames written than the %ld announced", w->frames_expected);
    const ab_skel *s = w->skel;
    bool sep = false;
    for (int k = 0; k < s->count; k++) {
        const ab_joint *j = &s->joints[w->order[k]];
        const double *v = values + j->first_chan;
        for (int c = 0; c < j->nchan; c++) {
            if (!isfinite(v[c]))
                return ab_err_set(err, AB_E_NUMBER, NULL, 0, 0,
                                  "frame %ld: channel %s of joint '%s' is not finite",
                                  w->frames_written, chan_names[j->chan[c]], j->name);
            if (!wvalue(w, v[c], sep, err))
                return false;
            sep = true;
        }
    }
    if (w->used == w->cap && !wflush(w, err))
        return false;
    w->buf[w->used++] = '\n';
    w->frames_written++;
    return true;
}

bool ab_bvh_writer_end(ab_bvh_writer *w, ab_err *err)
{
    bool ok;
    if (w->frames_written != w->frames_expected)
        ok = ab_err_set(err, AB_E_MISMATCH, NULL, 0, 0, "%ld frames written, %ld announced",
                        w->frames_written, w->frames_expected);
    else
        ok = wflush(w, err);
    ab_bvh_writer_discard(w);
    return ok;
}

void ab_bvh_writer_discard(ab_bvh_writer *w)
{
    ab_mem_free(w->buf);
    ab_mem_free(w->order);
    w->buf = NULL;
    w->order = NULL;
    w->cap = w->used = 0;
}

bool ab_bvh_write_clip(ab_out *out, const ab_clip *c, const ab_bvh_write_opts *opts, ab_err *err)
{
    ab_bvh_writer w;
    if (!ab_bvh_writer_begin(&w, out, &c->skel, c->frames, c->frame_time, opts, err))
        return false;
    for (long f = 0; f < c->frames; f++) {
        if (!ab_bvh_writer_frame(&w, ab_clip_frame(c, f), err)) {
            ab_bvh_writer_discard(&w);
            return false;
        }
    }
    return ab_bvh_writer_end(&w, err);
}
