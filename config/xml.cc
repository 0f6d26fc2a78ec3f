// The only file that knows pugixml: parses in place, then copies the tree
// into plain C structs in an ab_arena. Byte offsets come from pugixml's
// in-place pointers (each name and value starts where it starts in the
// input) and become line:col through a table of newline offsets.
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include <new>

#include <pugixml.hpp>

// The core headers are plain C without extern "C" guards of their own.
extern "C" {
#include "core/arena.h"
#include "core/err.h"
#include "core/io.h"
}

#include "config/xml.h"

namespace {

bool is_ws(char ch) { return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n'; }


void *xml_alloc(size_t n) { return ab_mem_alloc(n); }
void xml_free(void *p) { ab_mem_free(p); }

struct Ctx {
    const char *orig;  // the caller's bytes
    size_t len;
    size_t base;       // bytes skipped before buf (a UTF-8 BOM)
    char *buf;         // mutable copy that pugixml parses in place
    size_t buflen;
    size_t *nl;        // offsets of '\n' in orig
    size_t nnl;
    ab_xml_limits lim;
    ab_arena *a;
    const char *path;
    ab_err *err;
    long nelem;
};

void locate_offset(const Ctx &c, size_t off, int *line, int *col)
{
    if (off > c.len)
        off = c.len;
    // First newline at or after off: lines before it are complete.
    size_t lo = 0, hi = c.nnl;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (c.nl[mid] < off)
            lo = mid + 1;
        else
            hi = mid;
    }
    size_t line_start = lo == 0 ? 0 : c.nl[lo - 1] + 1;
    *line = (int)(lo + 1);
    *col = (int)(off - line_start) + 1;
}

// Offset in orig of a pointer into buf, or false when it points elsewhere.
bool offset_of(const Ctx &c, const char *p, size_t *off)
{
    if (!p || p < c.buf || p > c.buf + c.buflen)
        return false;
    *off = (size_t)(p - c.buf) + c.base;
    return true;
}

void locate_ptr(const Ctx &c, const char *p, long adjust, int *line, int *col)
{
    size_t off;
    if (!offset_of(c, p, &off)) {
        *line = *col = 0;
        return;
    }
    if (adjust < 0 && off >= (size_t)-adjust)
        off -= (size_t)-adjust;
    locate_offset(c, off, line, col);
}

bool fail_at(Ctx &c, ab_errcode code, const char *p, long adjust, const char *what, size_t n,
             size_t limit)
{
    int line, col;
    locate_ptr(c, p, adjust, &line, &col);
    return ab_err_set(c.err, code, c.path, line, col, "%s is %zu bytes (the limit is %zu)", what, n,
                      limit);
}

// The first byte of a text piece that is not white space, read from the
// untouched input (the parsed copy may have been compacted).
void locate_text(const Ctx &c, const char *p, int *line, int *col)
{
    size_t off;
    if (!offset_of(c, p, &off)) {
        *line = *col = 0;
        return;
    }
    while (off < c.len && is_ws(c.orig[off]))
        off++;
    locate_offset(c, off, line, col);
}

bool all_ws(const char *s)
{
    for (; *s; s++)
        if (!is_ws(*s))
            return false;
    return true;
}

bool copy_elem(Ctx &c, pugi::xml_node n, ab_xml_elem *out, const ab_xml_elem *parent, int depth)
{
    const char *name = n.name();
    int line, col;
    locate_ptr(c, name, -1, &line, &col);
    if (depth > c.lim.max_depth)
        return ab_err_set(c.err, AB_E_LIMIT, c.path, line, col,
                          "elements nest deeper than %d levels", c.lim.max_depth);
    if (++c.nelem > c.lim.max_elements)
        return ab_err_set(c.err, AB_E_LIMIT, c.path, line, col,
                          "more than %ld elements in the document", c.lim.max_elements);
    size_t name_len = strlen(name);
    if (name_len > c.lim.max_name)
        return fail_at(c, AB_E_LIMIT, name, -1, "element name", name_len, c.lim.max_name);
    out->name = ab_arena_strndup(c.a, name, name_len);
    out->line = line;
    out->col = col;
    out->depth = depth;
    out->parent = parent;
    out->text = "";
    if (!out->name)
        return ab_err_set(c.err, AB_E_NOMEM, c.path, 0, 0, "out of memory reading XML");

    int nattrs = 0;
    for (pugi::xml_attribute at = n.first_attribute(); at; at = at.next_attribute()) {
        if (++nattrs > c.lim.max_attrs) {
            locate_ptr(c, at.name(), 0, &line, &col);
            return ab_err_set(c.err, AB_E_LIMIT, c.path, line, col,
                              "more than %d attributes on <%s>", c.lim.max_attrs, name);
        }
    }
    if (nattrs > 0) {
        ab_xml_attr *attrs = (ab_xml_attr *)ab_arena_array(c.a, (size_t)nattrs, sizeof *attrs);
        if (!attrs)
            return ab_err_set(c.err, AB_E_NOMEM, c.path, 0, 0, "out of memory reading XML");
        int i = 0;
        for (pugi::xml_attribute at = n.first_attribute(); at; at = at.next_attribute(), i++) {
            ab_xml_attr *d = &attrs[i];
            size_t nl = strlen(at.name()), vl = strlen(at.value());
            if (nl > c.lim.max_name)
                return fail_at(c, AB_E_LIMIT, at.name(), 0, "attribute name", nl, c.lim.max_name);
            if (vl > c.lim.max_value)
                return fail_at(c, AB_E_LIMIT, at.name(), 0, "attribute value", vl,
                               c.lim.max_value);
            d->name = ab_arena_strndup(c.a, at.name(), nl);
            d->value = ab_arena_strndup(c.a, at.value(), vl);
            if (!d->name || !d->value)
                return ab_err_set(c.err, AB_E_NOMEM, c.path, 0, 0, "out of memory reading XML");
            d->value_len = vl;
            locate_ptr(c, at.name(), 0, &d->line, &d->col);
            locate_ptr(c, at.value(), 0, &d->value_line, &d->value_col);
            if (d->value_line == 0) { // an empty value may live outside the buffer
                d->value_line = d->line;
                d->value_col = d->col;
            }
        }
        out->attrs = attrs;
        out->nattrs = nattrs;
    }

    int nchildren = 0;
    size_t text_len = 0;
    const char *first_text = NULL;
    for (pugi::xml_node ch = n.first_child(); ch; ch = ch.next_sibling()) {
        if (ch.type() == pugi::node_element) {
            nchildren++;
        } else if (ch.type() == pugi::node_pcdata || ch.type() == pugi::node_cdata) {
            if (ch.type() == pugi::node_pcdata && all_ws(ch.value()))
                continue;
            size_t l = strlen(ch.value());
            if (l > c.lim.max_value || text_len + l > c.lim.max_value)
                return fail_at(c, AB_E_LIMIT, ch.value(), 0, "element text", text_len + l,
                               c.lim.max_value);
            text_len += l;
            if (!first_text)
                first_text = ch.value();
        }
    }
    if (first_text) {
        char *text = (char *)ab_arena_alloc(c.a, text_len + 1);
        if (!text)
            return ab_err_set(c.err, AB_E_NOMEM, c.path, 0, 0, "out of memory reading XML");
        size_t at = 0;
        for (pugi::xml_node ch = n.first_child(); ch; ch = ch.next_sibling()) {
            if (ch.type() == pugi::node_cdata ||
                (ch.type() == pugi::node_pcdata && !all_ws(ch.value()))) {
                size_t l = strlen(ch.value());
                memcpy(text + at, ch.value(), l);
                at += l;
            }
        }
        text[at] = '\0';
        out->text = text;
        out->text_len = text_len;
        locate_text(c, first_text, &out->text_line, &out->text_col);
    }
    if (nchildren > 0) {
        ab_xml_elem *kids = (ab_xml_elem *)ab_arena_array(c.a, (size_t)nchildren, sizeof *kids);
        if (!kids)
            return ab_err_set(c.err, AB_E_NOMEM, c.path, 0, 0, "out of memory reading XML");
        out->children = kids;
        out->nchildren = nchildren;
        int i = 0;
        for (pugi::xml_node ch = n.first_child(); ch; ch = ch.next_sibling())
            if (ch.type() == pugi::node_element)
                if (!copy_elem(c, ch, &kids[i++], out, depth + 1))
                    return false;
    }
    return true;
}

const char *status_text(pugi::xml_parse_status s)
{
    switch (s) {
    case pugi::status_unrecognized_tag:
        return "unrecognised tag";
    case pugi::status_bad_pi:
        return "malformed declaration or processing instruction";
    case pugi::status_bad_comment:
        return "malformed comment";
    case pugi::status_bad_cdata:
        return "malformed CDATA section";
    case pugi::status_bad_doctype:
        return "malformed document type declaration";
    case pugi::status_bad_pcdata:
        return "malformed character data";
    case pugi::status_bad_start_element:
        return "malformed start tag";
    case pugi::status_bad_attribute:
        return "malformed attribute (expected name=\"value\")";
    case pugi::status_bad_end_element:
        return "malformed end tag";
    case pugi::status_end_element_mismatch:
        return "end tag does not match the open element (or an element is not closed)";
    case pugi::status_no_document_element:
        return "no root element";
    default:
        return "malformed XML";
    }
}

bool starts(const char *p, const char *end, const char *lit)
{
    size_t n = strlen(lit);
    return (size_t)(end - p) >= n && memcmp(p, lit, n) == 0;
}

// ---- Well-formedness pugixml does not check ----
// pugixml keeps an undefined entity reference ("&nope;") as written, takes a
// raw '<' or '&' inside an attribute value, decodes a character reference to
// a character XML forbids ("&#0;") and lets control bytes and "]]>" in text
// through. One pass over the raw bytes finds the first such place so that it
// is reported at its own line:col; the rest of the grammar is pugixml's.
// ("--" inside a comment is let through as well: comments are skipped, and
// the project's own files name --options in theirs.) The pass tokenises as pugixml does: comments,
// CDATA sections and processing instructions are skipped to their ends, and
// inside a tag only quoted attribute values are looked into. It also refuses
// a document type declaration wherever it appears (the only place entities
// could be declared), before pugixml sees it.

struct Flaw {
    bool found;
    size_t off; // in orig
    ab_errcode code;
    char msg[200];
};

bool flaw_at(Flaw *f, size_t off, ab_errcode code, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

bool flaw_at(Flaw *f, size_t off, ab_errcode code, const char *fmt, ...)
{
    f->found = true;
    f->off = off;
    f->code = code;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(f->msg, sizeof f->msg, fmt, ap);
    va_end(ap);
    return false;
}

// Bytes XML 1.0 allows nowhere in a document: the C0 controls but tab, LF, CR.
bool is_forbidden_byte(unsigned char b) { return b < 0x20 && b != '\t' && b != '\n' && b != '\r'; }

bool is_name_start(unsigned char b)
{
    return (b >= 'a' && b <= 'z') || (b >= 'A' && b <= 'Z') || b == '_' || b == ':' || b >= 0x80;
}

bool is_name_char(unsigned char b)
{
    return is_name_start(b) || (b >= '0' && b <= '9') || b == '-' || b == '.';
}

// The Char production of XML 1.0.
bool is_xml_char(unsigned long cp)
{
    return cp == 0x9 || cp == 0xA || cp == 0xD || (cp >= 0x20 && cp <= 0xD7FF) ||
           (cp >= 0xE000 && cp <= 0xFFFD) || (cp >= 0x10000 && cp <= 0x10FFFF);
}

int digit_value(unsigned char b, int base)
{
    if (b >= '0' && b <= '9')
        return b - '0';
    if (base == 16 && b >= 'a' && b <= 'f')
        return b - 'a' + 10;
    if (base == 16 && b >= 'A' && b <= 'F')
        return b - 'A' + 10;
    return -1;
}

// How much of a reference the messages quote.
int quoted_len(size_t n) { return n > 40 ? 40 : (int)n; }

// Checks the reference starting at the '&' at orig[at]; *len gets its length.
bool check_reference(const Ctx &c, size_t at, size_t *len, Flaw *f)
{
    const char *s = c.orig;
    size_t i = at + 1;
    if (i < c.len && s[i] == '#') {
        i++;
        int base = i < c.len && s[i] == 'x' ? 16 : 10; // XML has no "&#X"
        if (base == 16)
            i++;
        size_t digits = i;
        unsigned long cp = 0;
        for (int d; i < c.len && (d = digit_value((unsigned char)s[i], base)) >= 0; i++)
            if (cp <= 0x10FFFF) // past it the value only grows: stop counting
                cp = cp * (unsigned long)base + (unsigned long)d;
        if (i == digits || i >= c.len || s[i] != ';') {
            while (i < c.len && is_name_char((unsigned char)s[i])) // quote all of "&#X41;"
                i++;
            size_t n = i - at + (i < c.len && s[i] == ';');
            return flaw_at(f, at, AB_E_SYNTAX,
                           "malformed character reference '%.*s' (expected &#DIGITS; or &#xHEX;)",
                           quoted_len(n), s + at);
        }
        if (!is_xml_char(cp))
            return flaw_at(f, at, AB_E_SYNTAX,
                           "character reference '%.*s' names a character XML does not allow",
                           quoted_len(i + 1 - at), s + at);
        *len = i + 1 - at;
        return true;
    }
    if (i >= c.len || !is_name_start((unsigned char)s[i]))
        return flaw_at(f, at, AB_E_SYNTAX,
                       "'&' does not start a reference (write &amp; for a literal '&')");
    while (i < c.len && is_name_char((unsigned char)s[i]))
        i++;
    size_t name_len = i - (at + 1);
    if (i >= c.len || s[i] != ';')
        return flaw_at(f, at, AB_E_SYNTAX,
                       "entity reference '%.*s' does not end with ';' (write &amp; for a "
                       "literal '&')",
                       quoted_len(i - at), s + at);
    static const char *const predefined[] = {"amp", "lt", "gt", "quot", "apos"};
    for (const char *name : predefined)
        if (strlen(name) == name_len && memcmp(name, s + at + 1, name_len) == 0) {
            *len = i + 1 - at;
            return true;
        }
    return flaw_at(f, at, AB_E_SYNTAX,
                   "undefined entity '%.*s' (XML defines only &amp; &lt; &gt; &quot; &apos; "
                   "and character references)",
                   quoted_len(i + 1 - at), s + at);
}

// Finds the first flaw (see above) in orig; false when there is one.
bool check_well_formed(const Ctx &c, Flaw *f)
{
    enum { TEXT, TAG, VALUE, COMMENT, CDATA, PI } mode = TEXT;
    char quote = 0;
    const char *s = c.orig, *end = c.orig + c.len;
    for (size_t i = c.base; i < c.len;) {
        unsigned char b = (unsigned char)s[i];
        const char *p = s + i;
        if (is_forbidden_byte(b))
            return flaw_at(f, i, AB_E_SYNTAX, "control character 0x%02X is not allowed in XML",
                           b);
        size_t step = 1;
        switch (mode) {
        case TEXT:
            if (starts(p, end, "<!--")) {
                mode = COMMENT;
                step = 4;
            } else if (starts(p, end, "<![CDATA[")) {
                mode = CDATA;
                step = 9;
            } else if (starts(p, end, "<!DOCTYPE")) {
                return flaw_at(f, i, AB_E_UNSUPPORTED,
                               "document type declarations (<!DOCTYPE>) are not supported");
            } else if (starts(p, end, "<!")) {
                return true; // not XML markup: pugixml reports it
            } else if (starts(p, end, "<?")) {
                mode = PI;
                step = 2;
            } else if (b == '<') {
                mode = TAG;
            } else if (b == '&') {
                if (!check_reference(c, i, &step, f))
                    return false;
            } else if (starts(p, end, "]]>")) {
                return flaw_at(f, i, AB_E_SYNTAX,
                               "']]>' outside a CDATA section (write ]]&gt; in text)");
            }
            break;
        case TAG:
            if (b == '"' || b == '\'') {
                quote = (char)b;
                mode = VALUE;
            } else if (b == '>') {
                mode = TEXT;
            }
            break;
        case VALUE:
            if (b == (unsigned char)quote)
                mode = TAG;
            else if (b == '<')
                return flaw_at(f, i, AB_E_SYNTAX,
                               "'<' inside an attribute value (write &lt; for a literal '<')");
            else if (b == '&' && !check_reference(c, i, &step, f))
                return false;
            break;
        case COMMENT:
            if (starts(p, end, "-->")) {
                mode = TEXT;
                step = 3;
            }
            break;
        case CDATA:
            if (starts(p, end, "]]>")) {
                mode = TEXT;
                step = 3;
            }
            break;
        case PI:
            if (starts(p, end, "?>")) {
                mode = TEXT;
                step = 2;
            }
            break;
        }
        i += step;
    }
    return true;
}

bool report_flaw(Ctx &c, const Flaw &f)
{
    int line, col;
    locate_offset(c, f.off, &line, &col);
    return ab_err_set(c.err, f.code, c.path, line, col, "%s", f.msg);
}

bool parse_impl(Ctx &c, ab_xml_doc *out)
{
    if (c.len > c.lim.max_bytes)
        return ab_err_set(c.err, AB_E_LIMIT, c.path, 0, 0,
                          "XML input is %zu bytes (the limit is %zu)", c.len, c.lim.max_bytes);
    if (c.len >= 3 && (unsigned char)c.orig[0] == 0xEF && (unsigned char)c.orig[1] == 0xBB &&
        (unsigned char)c.orig[2] == 0xBF)
        c.base = 3;
    // Lines end in LF, CR LF or a lone CR (as XML 1.0 reads them, and as
    // the BVH reader counts them).
    size_t nnl = 0;
    for (size_t i = 0; i < c.len; i++)
        nnl += ab_is_line_end(c.orig, c.len, i);
    c.nl = (size_t *)ab_mem_alloc(sizeof(size_t) * (nnl ? nnl : 1));
    if (!c.nl)
        return ab_err_set(c.err, AB_E_NOMEM, c.path, 0, 0, "out of memory reading XML");
    for (size_t i = 0; i < c.len; i++)
        if (ab_is_line_end(c.orig, c.len, i))
            c.nl[c.nnl++] = i;
    Flaw flaw;
    memset(&flaw, 0, sizeof flaw);
    check_well_formed(c, &flaw);
    if (flaw.found && flaw.code == AB_E_UNSUPPORTED)
        return report_flaw(c, flaw); // a <!DOCTYPE>: pugixml never sees it
    c.buflen = c.len - c.base;
    c.buf = (char *)ab_mem_alloc(c.buflen + 1);
    if (!c.buf)
        return ab_err_set(c.err, AB_E_NOMEM, c.path, 0, 0, "out of memory reading XML");
    memcpy(c.buf, c.orig + c.base, c.buflen);
    c.buf[c.buflen] = '\0';

    pugi::xml_document doc;
    pugi::xml_parse_result r =
        doc.load_buffer_inplace(c.buf, c.buflen, pugi::parse_default | pugi::parse_fragment,
                              pugi::encoding_utf8);
    if (r.status == pugi::status_out_of_memory)
        return ab_err_set(c.err, AB_E_NOMEM, c.path, 0, 0, "out of memory parsing XML");
    if (r.status == pugi::status_no_document_element && !flaw.found)
        return ab_err_set(c.err, AB_E_SYNTAX, c.path, 1, 1, "no root element");
    if (r.status != pugi::status_ok && r.status != pugi::status_no_document_element) {
        int line, col;
        size_t off = (r.offset > 0 ? (size_t)r.offset : 0) + c.base;
        if (flaw.found && flaw.off < off)
            return report_flaw(c, flaw); // the first problem in the document
        locate_offset(c, off, &line, &col);
        return ab_err_set(c.err, AB_E_SYNTAX, c.path, line, col, "%s", status_text(r.status));
    }
    if (flaw.found) // before the checks of the tree: it is not XML at all
        return report_flaw(c, flaw);
    pugi::xml_node root;
    for (pugi::xml_node n = doc.first_child(); n; n = n.next_sibling()) {
        int line, col;
        if (n.type() == pugi::node_element) {
            if (root) {
                locate_ptr(c, n.name(), -1, &line, &col);
                return ab_err_set(c.err, AB_E_SYNTAX, c.path, line, col,
                                  "a second root element <%s> (the document has <%s>)", n.name(),
                                  root.name());
            }
            root = n;
        } else if ((n.type() == pugi::node_pcdata && !all_ws(n.value())) ||
                   n.type() == pugi::node_cdata) {
            locate_text(c, n.value(), &line, &col);
            return ab_err_set(c.err, AB_E_SYNTAX, c.path, line, col,
                              "text outside the root element");
        }
    }
    if (!root)
        return ab_err_set(c.err, AB_E_SYNTAX, c.path, 1, 1, "no root element");
    ab_xml_elem *r0 = (ab_xml_elem *)ab_arena_alloc(c.a, sizeof *r0);
    if (!r0)
        return ab_err_set(c.err, AB_E_NOMEM, c.path, 0, 0, "out of memory reading XML");
    if (!copy_elem(c, root, r0, NULL, 1))
        return false;
    out->root = r0;
    out->nelements = c.nelem;
    return true;
}

} // namespace

extern "C" {

ab_xml_limits ab_xml_default_limits(void)
{
    ab_xml_limits l;
    l.max_bytes = AB_XML_DEFAULT_MAX_BYTES;
    l.max_depth = AB_XML_DEFAULT_MAX_DEPTH;
    l.max_elements = AB_XML_DEFAULT_MAX_ELEMENTS;
    l.max_attrs = AB_XML_DEFAULT_MAX_ATTRS;
    l.max_name = AB_XML_DEFAULT_MAX_NAME;
    l.max_value = AB_XML_DEFAULT_MAX_VALUE;
    return l;
}

bool ab_xml_parse(const char *bytes, size_t len, const char *path, const ab_xml_limits *lim,
                  ab_arena *a, ab_xml_doc *out, ab_err *err)
{
    memset(out, 0, sizeof *out);
    Ctx c;
    memset(&c, 0, sizeof c);
    c.orig = bytes ? bytes : "";
    c.len = bytes ? len : 0;
    c.lim = ab_xml_default_limits();
    if (lim) {
        if (lim->max_bytes)
            c.lim.max_bytes = lim->max_bytes;
        if (lim->max_depth > 0)
            c.lim.max_depth = lim->max_depth;
        if (lim->max_elements > 0)
            c.lim.max_elements = lim->max_elements;
        if (lim->max_attrs > 0)
            c.lim.max_attrs = lim->max_attrs;
        if (lim->max_name)
            c.lim.max_name = lim->max_name;
        if (lim->max_value)
            c.lim.max_value = lim->max_value;
    }
    c.a = a;
    c.path = path ? path : "";
    c.err = err;
    bool ok;
    ab_arena_mark mark = ab_arena_save(a);
    try {
        pugi::set_memory_management_functions(xml_alloc, xml_free);
        ok = parse_impl(c, out);
    } catch (const std::bad_alloc &) {
        ok = ab_err_set(err, AB_E_NOMEM, c.path, 0, 0, "out of memory parsing XML");
    } catch (...) {
        ok = ab_err_set(err, AB_E_FAILED, c.path, 0, 0, "the XML parser failed");
    }
    ab_mem_free(c.buf);
    ab_mem_free(c.nl);
    if (!ok) {
        ab_arena_restore(a, mark);
        memset(out, 0, sizeof *out);
        return false;
    }
    out->path = ab_arena_strdup(a, c.path);
    if (!out->path) {
        ab_arena_restore(a, mark);
        memset(out, 0, sizeof *out);
        return ab_err_set(err, AB_E_NOMEM, c.path, 0, 0, "out of memory reading XML");
    }
    return true;
}

bool ab_xml_parse_file(const char *path, const ab_xml_limits *lim, ab_arena *a, ab_xml_doc *out,
                       ab_err *err)
{
    size_t max = lim && lim->max_bytes ? lim->max_bytes : AB_XML_DEFAULT_MAX_BYTES;
    char *bytes;
    size_t len;
    memset(out, 0, sizeof *out);
    if (!ab_file_read(path, max, &bytes, &len, err))
        return false;
    bool ok = ab_xml_parse(bytes, len, path, lim, a, out, err);
    ab_mem_free(bytes);
    return ok;
}

bool ab_xml_name_is(const char *name, const char *want)
{
    for (;; name++, want++) {
        unsigned char x = (unsigned char)*name, y = (unsigned char)*want;
        if (x >= 'A' && x <= 'Z')
            x = (unsigned char)(x - 'A' + 'a');
        if (y >= 'A' && y <= 'Z')
            y = (unsigned char)(y - 'A' + 'a');
        if (x != y)
            return false;
        if (!x)
            return true;
    }
}

const ab_xml_attr *ab_xml_attr_find(const ab_xml_elem *e, const char *name)
{
    for (int i = 0; i < e->nattrs; i++)
        if (ab_xml_name_is(e->attrs[i].name, name))
            return &e->attrs[i];
    return NULL;
}

} // extern "C"
