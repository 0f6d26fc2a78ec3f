/* The streaming JSON writer (core/jsonw): commas, escapes, numbers that
 * read back exactly, large outputs through the flush, misuse. */
#include "tests/unit/unit.h"

#include <unistd.h>

#include "core/arena.h"
#include "core/jsonw.h"

static char path[64];

/* Writes through fn into a temporary file and returns its text (free it). */
static char *render(void (*fn)(ab_jsonw *), bool *ok)
{
    snprintf(path, sizeof path, "/tmp/ab-jsonw-%ld.json", (long)getpid());
    ab_out out;
    ab_err err;
    memset(&err, 0, sizeof err);
    assert_true(ab_out_open(&out, path, &err));
    ab_jsonw w;
    assert_true(ab_jsonw_init(&w, &out, &err));
    fn(&w);
    *ok = ab_jsonw_end(&w, &err);
    assert_true(ab_out_commit(&out, &err));
    char *text;
    size_t len;
    assert_true(ab_file_read(path, 1 << 28, &text, &len, &err));
    unlink(path);
    return text;
}

static void small_doc(ab_jsonw *w)
{
    ab_jsonw_obj_begin(w);
    ab_jsonw_key(w, "name");
    ab_jsonw_str(w, "a \"b\"\\c\n\t\x01:");
    ab_jsonw_key(w, "list");
    ab_jsonw_arr_begin(w);
    ab_jsonw_int(w, -3);
    ab_jsonw_num(w, 0.5);
    ab_jsonw_bool(w, true);
    ab_jsonw_bool(w, false);
    ab_jsonw_null(w);
    ab_jsonw_arr_begin(w);
    ab_jsonw_arr_end(w);
    ab_jsonw_obj_begin(w);
    ab_jsonw_obj_end(w);
    ab_jsonw_num(w, NAN);
    ab_jsonw_arr_end(w);
    ab_jsonw_newline(w);
    ab_jsonw_key(w, "x");
    ab_jsonw_num(w, 1e22);
    ab_jsonw_obj_end(w);
}

static void test_commas_and_escapes(void **state)
{
    (void)state;
    bool ok;
    char *t = render(small_doc, &ok);
    assert_true(ok);
    assert_string_equal(t, "{\"name\":\"a \\\"b\\\"\\\\c\\n\\t\\u0001:\","
                           "\"list\":[-3,0.5,true,false,null,[],{},null]\n,\"x\":1e+22}");
    ab_mem_free(t);
}

/* Strings keep well-formed UTF-8 (2, 3 and 4 bytes); every other byte
 * (Latin-1, a lone continuation, an overlong form, a surrogate, a cut
 * sequence) becomes the character of its value. */
static void utf8_doc(ab_jsonw *w)
{
    ab_jsonw_arr_begin(w);
    ab_jsonw_str(w, "H\xc3\xbc" "fte \xe6\xbc\xa2 \xf0\x9f\x98\x80");
    ab_jsonw_str(w, "H\xfc" "fte");
    ab_jsonw_str(w, "\x80\xc0\xaf\xed\xa0\x80\xe6\xbc");
    ab_jsonw_arr_end(w);
}

static void test_utf8_stays_valid(void **state)
{
    (void)state;
    bool ok;
    char *t = render(utf8_doc, &ok);
    assert_true(ok);
    assert_string_equal(t, "[\"H\xc3\xbc" "fte \xe6\xbc\xa2 \xf0\x9f\x98\x80\",\"H\\u00fcfte\","
                           "\"\\u0080\\u00c0\\u00af\\u00ed\\u00a0\\u0080\\u00e6\\u00bc\"]");
    ab_mem_free(t);
}

static double values[5] = {0.1, -1.0 / 3.0, 123456.789012345678, 5e-324, -0.0};

static void numbers_doc(ab_jsonw *w)
{
    ab_jsonw_arr_begin(w);
    for (int i = 0; i < 5; i++)
        ab_jsonw_num(w, values[i]);
    ab_jsonw_arr_end(w);
}

static void test_numbers_read_back(void **state)
{
    (void)state;
    bool ok;
    char *t = render(numbers_doc, &ok);
    assert_true(ok);
    char *p = t + 1;
    for (int i = 0; i < 5; i++) {
        char *end;
        double v = strtod(p, &end);
        assert_true(end > p);
        assert_memory_equal(&v, &values[i], sizeof v);
        p = end + 1;
    }
    ab_mem_free(t);
}

static void big_doc(ab_jsonw *w)
{
    ab_jsonw_arr_begin(w);
    for (int i = 0; i < 100000; i++)
        ab_jsonw_int(w, i);
    ab_jsonw_arr_end(w);
}

static void test_large_output_flushes(void **state)
{
    (void)state;
    bool ok;
    char *t = render(big_doc, &ok);
    assert_true(ok);
    size_t n = strlen(t);
    assert_true(n > 2 * AB_JSONW_BUF);
    assert_int_equal(t[0], '[');
    assert_int_equal(t[n - 1], ']');
    /* Every number is there once, in order. */
    char *p = t + 1;
    for (long i = 0; i < 100000; i++) {
        char *end;
        assert_int_equal(strtol(p, &end, 10), i);
        p = end + 1;
    }
    ab_mem_free(t);
}

static void unclosed_doc(ab_jsonw *w)
{
    ab_jsonw_obj_begin(w);
    ab_jsonw_key(w, "a");
    ab_jsonw_arr_begin(w);
}

static void overclosed_doc(ab_jsonw *w)
{
    ab_jsonw_arr_begin(w);
    ab_jsonw_arr_end(w);
    ab_jsonw_arr_end(w);
}

static void deep_doc(ab_jsonw *w)
{
    for (int i = 0; i < AB_JSONW_MAX_DEPTH + 2; i++)
        ab_jsonw_arr_begin(w);
}

static void test_misuse_fails(void **state)
{
    (void)state;
    void (*docs[])(ab_jsonw *) = {unclosed_doc, overclosed_doc, deep_doc};
    for (size_t i = 0; i < sizeof docs / sizeof docs[0]; i++) {
        bool ok = true;
        char *t = render(docs[i], &ok);
        assert_false(ok);
        ab_mem_free(t);
    }
}

static void test_no_memory(void **state)
{
    (void)state;
    ab_out out;
    ab_err err;
    memset(&err, 0, sizeof err);
    assert_true(ab_out_open(&out, "-", &err));
    ab_jsonw w;
    ab_mem_fail_after(0);
    bool ok = ab_jsonw_init(&w, &out, &err);
    ab_mem_fail_after(-1);
    assert_false(ok);
    assert_int_equal(err.code, AB_E_NOMEM);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_commas_and_escapes),
        cmocka_unit_test(test_utf8_stays_valid),
        cmocka_unit_test(test_numbers_read_back),
        cmocka_unit_test(test_large_output_flushes),
        cmocka_unit_test(test_misuse_fails),
        cmocka_unit_test(test_no_memory),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
