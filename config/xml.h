/* A small read-only XML DOM in plain C (pugixml underneath, in xml.cc).
 *
 * ab_xml_parse turns bytes into a tree of elements copied into a
 * caller-owned arena: names, attributes with their values (entities
 * decoded), the character data directly inside each element, and the
 * 1-based line and column (bytes; a tab is one column) of every element's
 * '<', every attribute's name and value, and of the text. Comments,
 * processing instructions and the XML declaration are skipped. The tree
 * keeps names exactly as written; ab_xml_name_is compares them
 * case-insensitively (ASCII), which is how the character files are read.
 *
 * Malformed XML fails with AB_E_SYNTAX at path:line:col of the first
 * problem in the document: where pugixml stopped, or the first place where
 * the document breaks a rule of XML that pugixml does not check (a check of
 * the raw bytes, which wins over the checks of the tree below):
 *   - an entity reference other than &amp; &lt; &gt; &quot; &apos;
 *     ("&nope;"), a '&' that starts no reference, one without its ';';
 *   - a character reference that is malformed ("&#X41;", "&#;") or names a
 *     character XML does not allow ("&#0;", "&#xD800;", "&#x110000;");
 *   - a raw '<' inside an attribute value;
 *   - a control byte other than tab, LF and CR, anywhere;
 *   - "]]>" in text outside a CDATA section;
 * each located at its first byte (the '&' of a reference). ("--" inside a
 * comment, which XML forbids too, is accepted: comments are skipped, and
 * configuration files name --options in theirs.) Document type
 * declarations (<!DOCTYPE ...>, the only place entities could be declared)
 * are refused wherever they appear with AB_E_UNSUPPORTED, before pugixml
 * sees the document, so entity-expansion bombs cannot start; the limits
 * below bound everything else and fail with AB_E_LIMIT at the offending
 * node. Bytes are taken as UTF-8 without checking that they are.
 * Nothing throws: the C++ side catches everything at the boundary. */
#ifndef AB_XML_H
#define AB_XML_H

#include <stdbool.h>
#include <stddef.h>

#include "core/arena.h"
#include "core/err.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ab_xml_limits {
    size_t max_bytes;   /* input size. Default: 16 MiB */
    int max_depth;      /* element nesting, the root is depth 1. Default: 256 */
    long max_elements;  /* elements in the document. Default: 100000 */
    int max_attrs;      /* attributes on one element. Default: 256 */
    size_t max_name;    /* bytes in an element or attribute name. Default: 256 */
    size_t max_value;   /* bytes in an attribute value or an element's text. Default: 65536 */
} ab_xml_limits;

#define AB_XML_DEFAULT_MAX_BYTES ((size_t)16 << 20)
#define AB_XML_DEFAULT_MAX_DEPTH 256
#define AB_XML_DEFAULT_MAX_ELEMENTS 100000L
#define AB_XML_DEFAULT_MAX_ATTRS 256
#define AB_XML_DEFAULT_MAX_NAME 256
#define AB_XML_DEFAULT_MAX_VALUE 65536

typedef struct ab_xml_attr {
    const char *name;
    const char *value;     /* NUL-terminated, entities decoded */
    size_t value_len;
    int line, col;         /* of the name */
    int value_line, value_col; /* of the value's first byte (after the quote) */
} ab_xml_attr;

typedef struct ab_xml_elem {
    const char *name;
    int line, col;         /* of the '<' */
    int depth;             /* 1 for the root */
    const struct ab_xml_elem *parent; /* NULL for the root */
    int nattrs;
    const ab_xml_attr *attrs;          /* in document order */
    int nchildren;
    const struct ab_xml_elem *children; /* child elements, in document order */
    /* Character data directly inside the element (text and CDATA pieces
     * joined; whitespace-only pieces dropped), "" when there is none. */
    const char *text;
    size_t text_len;
    int text_line, text_col; /* of the first piece; 0 when there is none */
} ab_xml_elem;

typedef struct ab_xml_doc {
    const char *path;      /* as given, for diagnostics ("" when NULL) */
    const ab_xml_elem *root;
    long nelements;
} ab_xml_doc;

/* The defaults above. */
ab_xml_limits ab_xml_default_limits(void);

/* Parses len bytes (need not be NUL-terminated; a UTF-8 byte order mark is
 * skipped). lim NULL: the defaults; a zero field: its default. The document
 * lives in arena a. Errors carry `path` (used in diagnostics only). */
bool ab_xml_parse(const char *bytes, size_t len, const char *path, const ab_xml_limits *lim,
                  ab_arena *a, ab_xml_doc *out, ab_err *err);
/* Reads the file (path "-" is standard input) and parses it. */
bool ab_xml_parse_file(const char *path, const ab_xml_limits *lim, ab_arena *a, ab_xml_doc *out,
                       ab_err *err);

/* ASCII case-insensitive name comparison. */
bool ab_xml_name_is(const char *name, const char *want);
/* The first attribute called `name` (case-insensitive), or NULL. */
const ab_xml_attr *ab_xml_attr_find(const ab_xml_elem *e, const char *name);

#ifdef __cplusplus
}
#endif

#endif
