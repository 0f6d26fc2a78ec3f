/* The XML DOM: locations of elements, attributes and text; entities, CDATA,
 * CRLF, byte order marks; malformed input; limits; allocation failures. */
#include "tests/unit/unit.h"

#include "config/xml.h"
#include "config/xmlspec.h"

static bool parse(const char *text, const ab_xml_limits *lim, ab_arena *a, ab_xml_doc *doc,
                  ab_err *err)
{
    memset(err, 0, sizeof *err);
    return ab_xml_parse(text, strlen(text), "t.xml", lim, a, doc, err);
}

static void test_tree_and_locations(void **state)
{
    (void)state;
    const char *text = "<?xml version=\"1.0\"?>\n"
                       "<!-- comment -->\n"
                       "<Root a=\"1\"  B='two'>\n"
                       "\t<Child x=\"&lt;&amp;&#65;\"/>\n"
                       "  <Child>text <![CDATA[<raw>]]> more</Child>\n"
                       "</Root>\n";
    ab_arena a;
    ab_arena_init(&a);
    ab_xml_doc doc;
    ab_err err;
    assert_true(parse(text, NULL, &a, &doc, &err));
    const ab_xml_elem *r = doc.root;
    assert_string_equal(r->name, "Root");
    assert_int_equal(r->line, 3);
    assert_int_equal(r->col, 1);
    assert_int_equal(r->depth, 1);
    assert_int_equal(r->nattrs, 2);
    assert_string_equal(r->attrs[1].name, "B");
    assert_string_equal(r->attrs[1].value, "two");
    assert_int_equal(r->attrs[1].line, 3);
    assert_int_equal(r->attrs[1].col, 14);
    assert_int_equal(r->attrs[1].value_col, 17);
    assert_int_equal(r->nchildren, 2);
    assert_int_equal(doc.nelements, 3);
    const ab_xml_elem *c0 = &r->children[0], *c1 = &r->children[1];
    assert_ptr_equal(c0->parent, r);
    assert_int_equal(c0->line, 4);
    assert_int_equal(c0->col, 2); /* a tab is one column */
    assert_string_equal(c0->attrs[0].value, "<&A");
    assert_int_equal(c0->attrs[0].col, 9);
    assert_int_equal(c0->depth, 2);
    /* Text and CDATA pieces joined; located at the first non-blank byte. */
    assert_string_equal(c1->text, "text <raw> more");
    assert_int_equal(c1->text_line, 5);
    assert_int_equal(c1->text_col, 10);
    /* Whitespace-only text is dropped. */
    assert_string_equal(r->text, "");
    assert_int_equal(r->text_line, 0);
    /* Case-insensitive lookups. */
    assert_true(ab_xml_name_is("KeyFrame", "keyframe"));
    assert_false(ab_xml_name_is("Keyframes", "keyframe"));
    assert_ptr_equal(ab_xml_attr_find(r, "b"), &r->attrs[1]);
    assert_null(ab_xml_attr_find(r, "c"));
    ab_arena_free(&a);
}

static void test_crlf_and_bom(void **state)
{
    (void)state;
    const char *text = "\xEF\xBB\xBF<R>\r\n\r\n  <E k=\"v\"/>\r\n</R>\r\n";
    ab_arena a;
    ab_arena_init(&a);
    ab_xml_doc doc;
    ab_err err;
    assert_true(parse(text, NULL, &a, &doc, &err));
    assert_int_equal(doc.root->col, 4); /* the BOM's 3 bytes count as columns */
    assert_int_equal(doc.root->children[0].line, 3);
    assert_int_equal(doc.root->children[0].col, 3);
    assert_int_equal(doc.root->children[0].attrs[0].col, 6);
    ab_arena_free(&a);
}

/* A document that must not parse, and the error it gives. */
typedef struct bad_doc {
    const char *text;
    ab_errcode code;
    int line, col;
} bad_doc;

/* Each document fails with its error at its place, and leaves no tree. */
static void expect_bad_docs(const bad_doc *cases, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        ab_arena a;
        ab_arena_init(&a);
        ab_xml_doc doc;
        ab_err err;
        assert_false(parse(cases[i].text, NULL, &a, &doc, &err));
        if (err.code != cases[i].code || err.line != cases[i].line || err.col != cases[i].col)
            fail_msg("case %zu: %s at %d:%d (%s)", i, ab_err_code_name(err.code), err.line,
                     err.col, err.msg);
        assert_string_equal(err.path, "t.xml");
        assert_null(doc.root);
        ab_arena_free(&a);
    }
}

static void test_malformed(void **state)
{
    (void)state;
    static const bad_doc cases[] = {
        {"<a>\n  <b>\n</a>\n", AB_E_SYNTAX, 3, 3},         /* mismatched end tag */
        {"<a x=1/>", AB_E_SYNTAX, 1, 6},                   /* unquoted value */
        {"", AB_E_SYNTAX, 1, 1},                           /* no root element */
        {"  \n <!-- only -->\n", AB_E_SYNTAX, 1, 1},
        {"<a/>\n<b/>\n", AB_E_SYNTAX, 2, 1},               /* two roots */
        {"<a/>\ntrailing", AB_E_SYNTAX, 2, 1},             /* text outside */
        {"<!DOCTYPE a [<!ENTITY x \"y\">]><a>&x;</a>", AB_E_UNSUPPORTED, 1, 1},
        {"<?xml version=\"1.0\"?>\n<!-- c -->\n  <!DOCTYPE a>\n<a/>", AB_E_UNSUPPORTED, 3, 3},
    };
    expect_bad_docs(cases, sizeof cases / sizeof cases[0]);
}

static void test_limits(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_xml_doc doc;
    ab_err err;
    /* Depth: 300 nested elements against the default 256. */
    char deep[300 * 7 + 16];
    size_t n = 0;
    for (int i = 0; i < 300; i++)
        n += (size_t)sprintf(deep + n, "<e>");
    for (int i = 0; i < 300; i++)
        n += (size_t)sprintf(deep + n, "</e>");
    assert_false(parse(deep, NULL, &a, &doc, &err));
    assert_int_equal(err.code, AB_E_LIMIT);
    assert_int_equal(err.line, 1);
    assert_int_equal(err.col, 256 * 3 + 1); /* the 257th <e> */
    ab_xml_limits lim = {0};
    lim.max_depth = 400;
    assert_true(parse(deep, &lim, &a, &doc, &err));
    /* Element count. */
    lim = (ab_xml_limits){0};
    lim.max_elements = 10;
    assert_false(parse("<r><a/><a/><a/><a/><a/><a/><a/><a/><a/><a/></r>", &lim, &a, &doc, &err));
    assert_int_equal(err.code, AB_E_LIMIT);
    assert_int_equal(err.col, 3 + 9 * 4 + 1); /* the 11th element */
    /* Attribute value length and input size. */
    lim = (ab_xml_limits){0};
    lim.max_value = 8;
    assert_false(parse("<r>\n <a v=\"123456789\"/></r>", &lim, &a, &doc, &err));
    assert_int_equal(err.code, AB_E_LIMIT);
    assert_int_equal(err.line, 2);
    assert_int_equal(err.col, 5);
    assert_true(parse("<r><a v=\"12345678\"/></r>", &lim, &a, &doc, &err));
    lim = (ab_xml_limits){0};
    lim.max_bytes = 10;
    assert_false(parse("<root>1234567</root>", &lim, &a, &doc, &err));
    assert_int_equal(err.code, AB_E_LIMIT);
    lim = (ab_xml_limits){0};
    lim.max_attrs = 2;
    assert_false(parse("<r a=\"1\" b=\"2\" c=\"3\"/>", &lim, &a, &doc, &err));
    assert_int_equal(err.code, AB_E_LIMIT);
    assert_int_equal(err.col, 16);
    ab_arena_free(&a);
}

/* What pugixml lets through but XML does not: each is an error at its first
 * byte, and the first one in the document wins over pugixml's own. */
static void test_well_formedness(void **state)
{
    (void)state;
    static const bad_doc cases[] = {
        {"<r v=\"&lol9;\"/>", AB_E_SYNTAX, 1, 7},          /* undeclared entity */
        {"<r>\n  <a v='x &nope; y'/></r>", AB_E_SYNTAX, 2, 11},
        {"<r>&nope;</r>", AB_E_SYNTAX, 1, 4},               /* ... in text */
        {"<r v=\"a<b\"/>", AB_E_SYNTAX, 1, 8},            /* raw '<' in a value */
        {"<r v='a&b'/>", AB_E_SYNTAX, 1, 8},                /* '&' without ';' */
        {"<r v='a & b'/>", AB_E_SYNTAX, 1, 9},              /* '&' before a space */
        {"<r>fish & chips</r>", AB_E_SYNTAX, 1, 9},
        {"<r v='&amp'/>", AB_E_SYNTAX, 1, 7},
        {"<r v='&#0;'/>", AB_E_SYNTAX, 1, 7},               /* not an XML character */
        {"<r v='&#x1F;'/>", AB_E_SYNTAX, 1, 7},
        {"<r v='&#xD800;'/>", AB_E_SYNTAX, 1, 7},           /* a surrogate */
        {"<r v='&#xFFFE;'/>", AB_E_SYNTAX, 1, 7},
        {"<r v='&#x110000;'/>", AB_E_SYNTAX, 1, 7},         /* past Unicode */
        {"<r v='&#99999999999999999999999999;'/>", AB_E_SYNTAX, 1, 7},
        {"<r v='&#X41;'/>", AB_E_SYNTAX, 1, 7},             /* XML's x is lower case */
        {"<r v='&#;'/>", AB_E_SYNTAX, 1, 7},
        {"<r v='&#x;'/>", AB_E_SYNTAX, 1, 7},
        {"<r v='&#12a;'/>", AB_E_SYNTAX, 1, 7},
        {"<r>\x01</r>", AB_E_SYNTAX, 1, 4},                /* a control byte */
        {"<r v='\x1b[31m'/>", AB_E_SYNTAX, 1, 7},
        {"<r>a ]]> b</r>", AB_E_SYNTAX, 1, 6},              /* "]]>" in text */
        {"<r/>\n<!DOCTYPE r>", AB_E_UNSUPPORTED, 2, 1},    /* after the root too */
        {"<r>\n<!DOCTYPE r></r>", AB_E_UNSUPPORTED, 2, 1},
        {"\xEF\xBB\xBF<r v='&x;'/>", AB_E_SYNTAX, 1, 10}, /* the BOM counts */
        {"<r a='1'>\r\n  <e v=\"&bad;\"/>\r\n</r>", AB_E_SYNTAX, 2, 9},
        {"&nope;", AB_E_SYNTAX, 1, 1},                      /* before "no root element" */
        {"<r>&nope;<r>", AB_E_SYNTAX, 1, 4},                /* before pugixml's error */
        {"<r><a></r>&nope;", AB_E_SYNTAX, 1, 9},            /* after it: pugixml's */
        {"<r/><r/>&nope;", AB_E_SYNTAX, 1, 9},              /* before the tree checks */
    };
    expect_bad_docs(cases, sizeof cases / sizeof cases[0]);
    /* What XML allows is decoded: the five entities and every character
     * reference to an XML character, in values and in text; markup-like
     * bytes inside comments, CDATA and processing instructions are left
     * alone, and the other quote is plain text in a value. */
    const char *good = "<?pi a & b < c?>\n"
                       "<r v=\"&amp;&lt;&gt;&quot;&apos;&#65;&#x42;&#x9;&#xE9;&#x10FFFF;&#0065;\""
                       " w='say \"hi\" &gt; 2'>"
                       "<!-- & < ]]> --model --><![CDATA[&nope; <]]>t&#x20AC;&amp;</r>";
    ab_arena a;
    ab_arena_init(&a);
    ab_xml_doc doc;
    ab_err err;
    if (!parse(good, NULL, &a, &doc, &err))
        fail_msg("%d:%d: %s", err.line, err.col, err.msg);
    assert_string_equal(doc.root->attrs[0].value,
                        "&<>\"'AB\t\xC3\xA9\xF4\x8F\xBF\xBF" "A");
    assert_string_equal(doc.root->attrs[1].value, "say \"hi\" > 2");
    assert_string_equal(doc.root->text, "&nope; <t\xE2\x82\xAC&");
    ab_arena_free(&a);
}

static void test_values(void **state)
{
    (void)state;
    double v;
    assert_int_equal(ab_xs_parse_number(" 0.35 ", &v), AB_XS_OK);
    assert_near(v, 0.35, 0);
    assert_int_equal(ab_xs_parse_number("-2.5e-3", &v), AB_XS_OK);
    assert_near(v, -2.5e-3, 0);
    assert_int_equal(ab_xs_parse_number(".5", &v), AB_XS_OK);
    assert_int_equal(ab_xs_parse_number("5.", &v), AB_XS_OK);
    static const char *const bad[] = {"abc", "", " ", "1.0x", "nan", "inf", "0x10", "1e", "1 2",
                                      "+", "--1", "1e+"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        assert_int_equal(ab_xs_parse_number(bad[i], &v), AB_XS_BAD_SYNTAX);
    assert_int_equal(ab_xs_parse_number("1e999", &v), AB_XS_OUT_OF_RANGE);
    assert_int_equal(ab_xs_parse_number("-1e999", &v), AB_XS_OUT_OF_RANGE);
    bool b;
    assert_true(ab_xs_parse_bool("TRUE", &b) && b);
    assert_true(ab_xs_parse_bool(" 0 ", &b) && !b);
    assert_false(ab_xs_parse_bool("yes", &b));
    assert_false(ab_xs_parse_bool("t", &b));
    assert_int_equal(ab_xs_choice_index("linear|cosine|spring", "Cosine"), 1);
    assert_int_equal(ab_xs_choice_index("linear|cosine|spring", "cos"), -1);
}

static void test_allocation_failures(void **state)
{
    (void)state;
    const char *text = "<Root a=\"1\"><C x=\"y\">text</C><C/><D><E/></D></Root>";
    ab_arena a;
    ab_xml_doc doc;
    ab_err err;
    ab_mem_fail_after(-1);
    ab_arena_init(&a);
    assert_true(parse(text, NULL, &a, &doc, &err));
    long total = ab_mem_count();
    ab_arena_free(&a);
    assert_true(total > 2);
    for (long k = 0; k < total; k++) {
        ab_arena_init(&a);
        ab_mem_fail_after(k);
        bool ok = parse(text, NULL, &a, &doc, &err);
        ab_mem_fail_after(-1);
        assert_false(ok);
        assert_int_equal(err.code, AB_E_NOMEM);
        ab_arena_free(&a);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tree_and_locations),
        cmocka_unit_test(test_crlf_and_bom),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_limits),
        cmocka_unit_test(test_well_formedness),
        cmocka_unit_test(test_values),
        cmocka_unit_test(test_allocation_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
