#include "config/xmlspec.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

bool ab_diag_error(ab_diag *d, ab_errcode code, const char *path, int line, int col,
                   const char *fmt, ...)
{
    ab_err e;
    memset(&e, 0, sizeof e);
    e.code = code;
    e.line = line;
    e.col = col;
    snprintf(e.path, sizeof e.path, "%s", path ? path : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e.msg, sizeof e.msg, fmt, ap);
    va_end(ap);
    return ab_diag_forward(d, &e, NULL);
}

bool ab_diag_forward(ab_diag *d, const ab_err *src, const char *ctx)
{
    ab_err e = *src;
    if (ctx)
        ab_err_context(&e, "%s", ctx);
    d->errors++;
    if (d->err && d->err->code == AB_E_OK) {
        ab_warn_fn warn = d->err->warn;
        void *user = d->err->warn_user;
        int warnings = d->err->warnings;
        *d->err = e;
        d->err->warn = warn;
        d->err->warn_user = user;
        d->err->warnings = warnings;
    }
    if (d->on_error)
        d->on_error(d->user, &e);
    return false;
}

void ab_diag_scratch(const ab_diag *d, ab_err *e)
{
    memset(e, 0, sizeof *e);
    if (d->err) {
        e->warn = d->err->warn;
        e->warn_user = d->err->warn_user;
    }
}

static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
static bool is_digit(char c) { return c >= '0' && c <= '9'; }

ab_xs_status ab_xs_parse_number(const char *s, double *out)
{
    const char *p = s;
    while (is_space(*p))
        p++;
    const char *start = p;
    if (*p == '+' || *p == '-')
        p++;
    int digits = 0;
    while (is_digit(*p)) {
        p++;
        digits++;
    }
    if (*p == '.') {
        p++;
        while (is_digit(*p)) {
            p++;
            digits++;
        }
    }
    if (digits == 0)
        return AB_XS_BAD_SYNTAX;
    if (*p == 'e' || *p == 'E') {
        p++;
        if (*p == '+' || *p == '-')
            p++;
        if (!is_digit(*p))
            return AB_XS_BAD_SYNTAX;
        while (is_digit(*p))
            p++;
    }
    const char *end = p;
    while (is_space(*p))
        p++;
    if (*p)
        return AB_XS_BAD_SYNTAX;
    /* The text from start to end is decimal syntax, which strtod reads
     * exactly that far. */
    errno = 0;
    char *stop;
    double v = strtod(start, &stop);
    if (stop != end)
        return AB_XS_BAD_SYNTAX;
    if (!isfinite(v))
        return AB_XS_OUT_OF_RANGE;
    *out = v;
    return AB_XS_OK;
}

static bool word_is(const char *s, size_t n, const char *w)
{
    return strlen(w) == n && strncasecmp(s, w, n) == 0;
}

/* The text with surrounding white space removed, as pointer and length. */
static const char *trimmed(const char *s, size_t *n)
{
    while (is_space(*s))
        s++;
    size_t l = strlen(s);
    while (l > 0 && is_space(s[l - 1]))
        l--;
    *n = l;
    return s;
}

bool ab_xs_parse_bool(const char *s, bool *out)
{
    size_t n;
    const char *t = trimmed(s, &n);
    if (word_is(t, n, "true") || word_is(t, n, "1")) {
        *out = true;
        return true;
    }
    if (word_is(t, n, "false") || word_is(t, n, "0")) {
        *out = false;
        return true;
    }
    return false;
}

int ab_xs_choice_index(const char *choices, const char *s)
{
    size_t n;
    const char *t = trimmed(s, &n);
    int idx = 0;
    for (const char *p = choices; *p; idx++) {
        const char *bar = strchr(p, '|');
        size_t l = bar ? (size_t)(bar - p) : strlen(p);
        if (l == n && strncasecmp(p, t, n) == 0)
            return idx;
        if (!bar)
            break;
        p = bar + 1;
    }
    return -1;
}

const ab_xs_elem *ab_xs_root(const ab_xs_schema *s) { return &s->elems[0]; }

const ab_xs_elem *ab_xs_child(const ab_xs_schema *s, const ab_xs_elem *parent, const char *name)
{
    for (const ab_xs_elem *e = s->elems; e->name; e++)
        if (e->parent && ab_xml_name_is(e->parent, parent->name) && ab_xml_name_is(e->name, name))
            return e;
    return NULL;
}

static int attr_count(const ab_xs_elem *spec)
{
    int n = 0;
    while (spec->attrs && spec->attrs[n].name)
        n++;
    return n;
}

const ab_xs_value *ab_xs_get(const ab_xs_elem *spec, const ab_xs_value *vals, const char *name)
{
    int n = attr_count(spec);
    for (int i = 0; i < n; i++)
        if (ab_xml_name_is(spec->attrs[i].name, name))
            return &vals[i];
    return NULL;
}

static void range_text(const ab_xs_attr *a, char *buf, size_t size)
{
    bool has_lo = isfinite(a->lo), has_hi = isfinite(a->hi);
    if (has_lo && has_hi)
        snprintf(buf, size, "%s %g and <= %g", a->lo_open ? ">" : ">=", a->lo, a->hi);
    else if (has_lo)
        snprintf(buf, size, "%s %g", a->lo_open ? ">" : ">=", a->lo);
    else if (has_hi)
        snprintf(buf, size, "<= %g", a->hi);
    else
        snprintf(buf, size, "finite");
}

/* Converts text for attribute spec a into v. Reports through d when the
 * text came from the document (report true). */
static bool convert(const ab_xml_doc *doc, const ab_xml_elem *e, const ab_xs_attr *a,
                    const char *text, ab_xs_value *v, ab_diag *d)
{
    const char *path = doc->path;
    switch (a->type) {
    case AB_XS_STRING:
        return true;
    case AB_XS_NAME:
    case AB_XS_PATH: {
        size_t n;
        trimmed(text, &n);
        if (n == 0)
            return ab_diag_error(d, AB_E_SYNTAX, path, v->line, v->col,
                                 "<%s> attribute '%s' must not be empty", e->name, a->name);
        return true;
    }
    case AB_XS_BOOL:
        if (!ab_xs_parse_bool(text, &v->flag))
            return ab_diag_error(d, AB_E_SYNTAX, path, v->line, v->col,
                                 "<%s> attribute '%s' is '%s': expected true or false", e->name,
                                 a->name, text);
        return true;
    case AB_XS_NUMBER: {
        char range[96];
        range_text(a, range, sizeof range);
        ab_xs_status st = ab_xs_parse_number(text, &v->num);
        if (st == AB_XS_BAD_SYNTAX)
            return ab_diag_error(d, AB_E_NUMBER, path, v->line, v->col,
                                 "<%s> attribute '%s' is '%s': not a number", e->name, a->name,
                                 text);
        if (st == AB_XS_OUT_OF_RANGE)
            return ab_diag_error(d, AB_E_RANGE, path, v->line, v->col,
                                 "<%s> attribute '%s' is '%s': too large for a number (must be "
                                 "%s)",
                                 e->name, a->name, text, range);
        bool low = a->lo_open ? !(v->num > a->lo) : !(v->num >= a->lo);
        if ((isfinite(a->lo) && low) || (isfinite(a->hi) && v->num > a->hi))
            return ab_diag_error(d, AB_E_RANGE, path, v->line, v->col,
                                 "<%s> attribute '%s' is %s: it must be %s", e->name, a->name,
                                 text, range);
        return true;
    }
    case AB_XS_CHOICE: {
        v->choice = ab_xs_choice_index(a->choices, text);
        if (v->choice < 0) {
            char list[160];
            snprintf(list, sizeof list, "%s", a->choices);
            for (char *p = list; *p; p++)
                if (*p == '|')
                    *p = ',';
            return ab_diag_error(d, AB_E_UNKNOWN, path, v->line, v->col,
                                 "<%s> attribute '%s' is '%s': expected one of %s", e->name,
                                 a->name, text, list);
        }
        return true;
    }
    }
    return true;
}

bool ab_xs_read(const ab_xml_doc *doc, const ab_xml_elem *e, const ab_xs_elem *spec,
                ab_xs_value *vals, ab_diag *d)
{
    int n = attr_count(spec);
    bool ok = true;
    for (int i = 0; i < n; i++) {
        memset(&vals[i], 0, sizeof vals[i]);
        vals[i].line = e->line;
        vals[i].col = e->col;
    }
    for (int k = 0; k < e->nattrs; k++) {
        const ab_xml_attr *at = &e->attrs[k];
        int idx = -1;
        for (int i = 0; i < n; i++)
            if (ab_xml_name_is(spec->attrs[i].name, at->name))
                idx = i;
        if (idx < 0) {
            char list[512];
            size_t used = 0;
            list[0] = '\0';
            for (int i = 0; i < n && used + 1 < sizeof list; i++) {
                int w = snprintf(list + used, sizeof list - used, "%s%s", i ? ", " : "",
                                 spec->attrs[i].name);
                if (w > 0)
                    used += (size_t)w < sizeof list - used ? (size_t)w : sizeof list - used - 1;
            }
            ok = ab_diag_error(d, AB_E_UNKNOWN, doc->path, at->line, at->col,
                               "unknown attribute '%s' on <%s> (%s%s)", at->name, e->name,
                               n ? "known: " : "it takes none", list);
            continue;
        }
        if (vals[idx].attr) {
            ok = ab_diag_error(d, AB_E_DUPLICATE, doc->path, at->line, at->col,
                               "attribute '%s' given twice on <%s> (first at %d:%d)", at->name,
                               e->name, vals[idx].attr->line, vals[idx].attr->col);
            continue;
        }
        vals[idx].attr = at;
        vals[idx].text = at->value;
        vals[idx].line = at->line;
        vals[idx].col = at->col;
    }
    for (int i = 0; i < n; i++) {
        const ab_xs_attr *a = &spec->attrs[i];
        ab_xs_value *v = &vals[i];
        if (!v->attr) {
            if (a->required) {
                ok = ab_diag_error(d, AB_E_SYNTAX, doc->path, e->line, e->col,
                                   "<%s> needs a '%s' attribute", e->name, a->name);
                continue;
            }
            if (!a->def)
                continue;
            v->text = a->def;
            /* Defaults are valid by construction; convert fills the value. */
            ab_diag quiet = {NULL, NULL, NULL, 0};
            convert(doc, e, a, a->def, v, &quiet);
            continue;
        }
        if (!convert(doc, e, a, v->text, v, d))
            ok = false;
    }
    if (e->text_len > 0)
        ok = ab_diag_error(d, AB_E_SYNTAX, doc->path, e->text_line, e->text_col,
                           "unexpected text inside <%s>", e->name);
    return ok;
}

bool ab_xs_unknown_child(const ab_xml_doc *doc, const ab_xs_schema *s, const ab_xs_elem *parent,
                         const ab_xml_elem *child, ab_diag *d)
{
    char list[512];
    size_t used = 0;
    list[0] = '\0';
    for (const ab_xs_elem *e = s->elems; e->name && used + 1 < sizeof list; e++) {
        if (!e->parent || !ab_xml_name_is(e->parent, parent->name))
            continue;
        int w = snprintf(list + used, sizeof list - used, "%s<%s>", used ? ", " : "", e->name);
        if (w > 0)
            used += (size_t)w < sizeof list - used ? (size_t)w : sizeof list - used - 1;
    }
    return ab_diag_error(d, AB_E_UNKNOWN, doc->path, child->line, child->col,
                         "unknown element <%s> inside <%s> (%s%s)", child->name, parent->name,
                         used ? "expected " : "it takes no elements", list);
}
