/* Checks shared by the XML reader targets: every error a reader reports has
 * an input-error code and a location inside the input; strings in a result
 * are readable to their end (ASan checks that). */
#ifndef AB_FUZZ_XML_H
#define AB_FUZZ_XML_H

#include "config/xmlspec.h"
#include "tests/fuzz/fuzz.h"

typedef struct fuzz_xml_ctx {
    const uint8_t *data;
    size_t size;
    int max_line; /* line ends in the input + 1 */
    int errors;
} fuzz_xml_ctx;

static void fuzz_xml_on_error(void *user, const ab_err *e)
{
    fuzz_xml_ctx *c = user;
    c->errors++;
    FUZZ_CHECK(FUZZ_INPUT_ERROR(e->code));
    FUZZ_CHECK(e->msg[0] != '\0');
    FUZZ_CHECK(e->line >= 0 && e->col >= 0);
    /* Errors inside the file carry a location in it (line 0: none). */
    FUZZ_CHECK(e->line <= c->max_line);
    FUZZ_CHECK((size_t)e->col <= c->size + 1);
    FUZZ_CHECK(e->line == 0 || e->col >= 1);
}

static void fuzz_xml_init(fuzz_xml_ctx *c, const uint8_t *data, size_t size, ab_err *err,
                          ab_diag *d)
{
    c->data = data;
    c->size = size;
    c->max_line = 1;
    c->errors = 0;
    for (size_t i = 0; i < size; i++)
        if (data[i] == '\n' || data[i] == '\r')
            c->max_line++;
    memset(err, 0, sizeof *err);
    memset(d, 0, sizeof *d);
    d->err = err;
    d->on_error = fuzz_xml_on_error;
    d->user = c;
}

/* After a read: the result agrees with the errors reported. */
static void fuzz_xml_done(const fuzz_xml_ctx *c, const ab_diag *d, bool ok)
{
    FUZZ_CHECK(d->errors == c->errors);
    FUZZ_CHECK(ok == (d->errors == 0));
    FUZZ_CHECK(ok == (d->err->code == AB_E_OK));
}

/* Touches every byte of s (NULL allowed); returns its length. */
static size_t fuzz_str(const char *s)
{
    return s ? strlen(s) : 0;
}

#endif
