/* Schemas for the XML configuration files: one table per file format that
 * both validates what a reader reads and documents it (`anim-bake config
 * reference` prints the same table), so the two cannot drift apart.
 *
 * A schema is a list of element specs; each names its parent element
 * (NULL for the root) and lists its attributes with a type, whether it is
 * required, its default and its documentation. Element and attribute names
 * match case-insensitively; values are checked strictly:
 *   number  optional sign, digits with an optional fraction, optional
 *           exponent (no hex, inf or nan); white space around is allowed;
 *           "abc" is AB_E_NUMBER, a value outside double range ("1e999")
 *           or outside the attribute's range ("-0.1" for a time) is
 *           AB_E_RANGE.
 *   bool    true, false, 1 or 0 (case-insensitive), else AB_E_SYNTAX.
 *   choice  one of the listed words (case-insensitive), else AB_E_UNKNOWN.
 *   string, name, path: any text; name and path must not be empty
 *           (AB_E_SYNTAX).
 * An unknown attribute is AB_E_UNKNOWN, a repeated one AB_E_DUPLICATE, a
 * missing required one AB_E_SYNTAX, and non-blank text inside an element
 * AB_E_SYNTAX. Each error is located at the attribute's name (or the
 * element's '<' when the attribute is missing).
 *
 * Diagnostics: a reader keeps going after an error so that one run reports
 * every problem. Each error goes to ab_diag's on_error callback as it is
 * found; the first one is also kept in diag->err. */
#ifndef AB_XMLSPEC_H
#define AB_XMLSPEC_H

#include "config/xml.h"

typedef enum {
    AB_XS_STRING, /* any text */
    AB_XS_NAME,   /* a non-empty name */
    AB_XS_PATH,   /* a non-empty file path */
    AB_XS_BOOL,
    AB_XS_NUMBER,
    AB_XS_CHOICE,
} ab_xs_type;

typedef struct ab_xs_attr {
    const char *name;
    ab_xs_type type;
    bool required;
    const char *def;      /* default as written (a valid value), or NULL */
    const char *def_doc;  /* the default in words when it is not a literal, or NULL */
    double lo, hi;        /* AB_XS_NUMBER: allowed range */
    bool lo_open;         /* AB_XS_NUMBER: lo itself is excluded */
    const char *choices;  /* AB_XS_CHOICE: "linear|cosine|spring" */
    const char *unit;     /* for documentation ("s"), or NULL */
    const char *doc;
} ab_xs_attr;

typedef struct ab_xs_elem {
    const char *name;
    const char *parent;       /* parent element's name; NULL for the root */
    const ab_xs_attr *attrs;  /* terminated by an entry whose name is NULL */
    const char *doc;
} ab_xs_elem;

typedef struct ab_xs_schema {
    const char *file;         /* the file it describes, "actions.cfg" */
    const char *doc;
    const ab_xs_elem *elems;  /* the root first; terminated by name NULL */
} ab_xs_schema;

/* One attribute's value after checking, in the order of the spec's list. */
typedef struct ab_xs_value {
    const ab_xml_attr *attr; /* NULL when absent */
    const char *text;        /* the written text, else the literal default, else NULL */
    double num;              /* AB_XS_NUMBER */
    bool flag;               /* AB_XS_BOOL */
    int choice;              /* AB_XS_CHOICE: index in the choices list */
    int line, col;           /* the attribute's location (the element's when absent) */
} ab_xs_value;

/* Most attributes one element spec may list. */
#define AB_XS_MAX_ATTRS 32

typedef void (*ab_diag_fn)(void *user, const ab_err *e);

typedef struct ab_diag {
    ab_err *err;          /* the first error; its warning sink receives warnings */
    ab_diag_fn on_error;  /* every error as it is found; may be NULL */
    void *user;
    int errors;           /* errors so far */
} ab_diag;

/* Records an error (see above). Always returns false. */
bool ab_diag_error(ab_diag *d, ab_errcode code, const char *path, int line, int col,
                   const char *fmt, ...) __attribute__((format(printf, 6, 7)));
/* Records an error that another module put in `e` (e.g. the BVH reader's),
 * adding a context line when ctx is non-NULL. Returns false. */
bool ab_diag_forward(ab_diag *d, const ab_err *e, const char *ctx);
/* Clears `e` for a module that reports into one ab_err (then forwarded
 * through d): its warnings go to d's warning sink. */
void ab_diag_scratch(const ab_diag *d, ab_err *e);

const ab_xs_elem *ab_xs_root(const ab_xs_schema *s);
/* The spec of a child called `name` under `parent`, or NULL. */
const ab_xs_elem *ab_xs_child(const ab_xs_schema *s, const ab_xs_elem *parent, const char *name);
/* Checks the element's attributes and text against spec, filling
 * vals[0 .. n-1] (n = the spec's attribute count). False when anything was
 * wrong (each problem reported through d). */
bool ab_xs_read(const ab_xml_doc *doc, const ab_xml_elem *e, const ab_xs_elem *spec,
                ab_xs_value *vals, ab_diag *d);
/* The value of attribute `name` in vals (filled for spec), or NULL when the
 * spec has no such attribute. */
const ab_xs_value *ab_xs_get(const ab_xs_elem *spec, const ab_xs_value *vals, const char *name);
/* Reports an unknown child element. Returns false. */
bool ab_xs_unknown_child(const ab_xml_doc *doc, const ab_xs_schema *s, const ab_xs_elem *parent,
                         const ab_xml_elem *child, ab_diag *d);

/* The value parsers (also for command-line and other text). */
typedef enum { AB_XS_OK, AB_XS_BAD_SYNTAX, AB_XS_OUT_OF_RANGE } ab_xs_status;
ab_xs_status ab_xs_parse_number(const char *s, double *out);
bool ab_xs_parse_bool(const char *s, bool *out);
/* Index of s in a "a|b|c" list (case-insensitive), or -1. */
int ab_xs_choice_index(const char *choices, const char *s);

#endif
