/* Numbers in BVH: the reader's values are bit-identical to strtod's, bad
 * tokens are errors at the token, and the writer prints what "%.*f" prints
 * (without "-0.000..."). Everything goes through the public API. */
#include "tests/unit/bvh_util.h"

#define HEAD6                                                                                      \
    "HIERARCHY\nROOT R\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition "            \
    "Zrotation Yrotation Xrotation\n}\nMOTION\nFrames: %ld\nFrame Time: 0.01\n"
#define HEAD1                                                                                      \
    "HIERARCHY\nROOT R\n{\n\tOFFSET 0 0 0\n\tCHANNELS 1 Xposition\n}\nMOTION\nFrames: 1\nFrame "   \
    "Time: 1\n"

static void rand_digits(uint64_t *rng, char *o, int n, bool nines)
{
    for (int i = 0; i < n; i++)
        o[i] = nines && unit_rng_next(rng) % 4 ? '9' : (char)('0' + unit_rng_next(rng) % 10);
}

/* A random decimal token in the grammar the reader accepts. */
static void gen_token(uint64_t *rng, char *o)
{
    char *p = o;
    uint64_t r = unit_rng_next(rng);
    if (r % 3 == 1)
        *p++ = '-';
    else if (r % 7 == 2)
        *p++ = '+';
    bool nines = r % 11 == 0;
    int lead0 = r % 5 == 0 ? (int)(unit_rng_next(rng) % 4) : 0;
    int id = (int)(unit_rng_next(rng) % 22), fd = (int)(unit_rng_next(rng) % 24);
    if (r % 13 == 3)
        id = 0; /* ".5" */
    for (int i = 0; i < lead0; i++)
        *p++ = '0';
    rand_digits(rng, p, id, nines);
    p += id;
    bool point = fd > 0 || r % 17 == 5;
    if (point) {
        *p++ = '.';
        if (r % 19 == 4) /* many leading zeros after the point */
            for (int i = 0; i < 10; i++)
                *p++ = '0';
        rand_digits(rng, p, fd, nines);
        p += fd;
    }
    if (id + fd + lead0 == 0)
        *p++ = '7';
    if (r % 4 == 0) {
        *p++ = (r >> 8) & 1 ? 'e' : 'E';
        uint64_t s = unit_rng_next(rng);
        if (s % 3 == 0)
            *p++ = '-';
        else if (s % 3 == 1)
            *p++ = '+';
        int range = s % 5 == 0 ? 330 : 30;
        p += sprintf(p, "%d", (int)(unit_rng_next(rng) % (uint64_t)range));
    }
    *p = '\0';
}

static const char *const edge_tokens[] = {
    "0",
    "-0",
    "+0",
    "0.0",
    "-0.0",
    ".0",
    "0.",
    "-0.",
    "1.",
    ".5",
    "-.5",
    "+.5",
    "00000000000000000000001.5",
    "9007199254740991",
    "9007199254740992",
    "9007199254740993",
    "9007199254740994",
    "9007199254740995",
    "18014398509481985",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999",
    "1e22",
    "1e23",
    "1e-22",
    "1e-23",
    "9007199254740993e-22",
    "9007199254740992e22",
    "123456789012345e22",
    "1.7976931348623157e308",
    "2.2250738585072014e-308",
    "2.2250738585072011e-308",
    "4.9e-324",
    "2.4703282292062327e-324",
    "2.4703282292062328e-324",
    "1e-400",
    "-1e-400",
    "0e999",
    "0.000e-999",
    "123456789012345678901234567890",
    "0.000000000000000000000000000001",
    "3.14159265358979323846264338327950288",
    "1.00000000000000011102230246251565404236316680908203125",
    "1.00000000000000011102230246251565404236316680908203124",
    "1.00000000000000011102230246251565404236316680908203126",
    "0.1",
    "0.2",
    "0.3",
    "0.7",
    "1.1",
    "-17.319799",
    "9.372200",
    ".0083333",
    "0.008333",
    "8.3333e-3",
    "1e0",
    "1E+0",
    "1e-0",
    "5e-324",
    "1e308",
    "8.98846567431158e307",
    "0.000001",
    "0.0000005",
    "999999999999999.9",
    "0.99999999999999994",
    "0.99999999999999995",
    "1.5e1",
    "1E5",
    "1e+05",
    "1e-05",
    "0.49999999999999994",
    "4503599627370496.5",
    "4503599627370497.5",
};

static void check_tokens(char **tok, long count)
{
    long frames = (count + 5) / 6;
    sbuf s = {0};
    sb_add(&s, HEAD6, frames);
    for (long i = 0; i < frames * 6; i++)
        sb_add(&s, "%s%s", i < count ? tok[i] : "0", i % 6 == 5 ? "\n" : " ");
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_bytes_ok(s.p, s.n, &a, &c);
    assert_int_equal(c.frames, frames);
    for (long i = 0; i < count; i++) {
        double want = strtod(tok[i], NULL);
        if (memcmp(&c.values[i], &want, sizeof want) != 0)
            fail_msg("'%s': read %.17g, strtod gives %.17g", tok[i], c.values[i], want);
    }
    ab_arena_free(&a);
    free(s.p);
}

static void test_edge_values_match_strtod(void **state)
{
    (void)state;
    long n = (long)(sizeof edge_tokens / sizeof edge_tokens[0]);
    check_tokens((char **)edge_tokens, n);
}

static void test_random_values_match_strtod(void **state)
{
    (void)state;
    const long n = 120000;
    char **tok = malloc(sizeof *tok * (size_t)n);
    char *store = malloc((size_t)n * 96);
    uint64_t rng = 0xC0FFEE;
    long k = 0;
    while (k < n) {
        char *t = store + k * 96;
        gen_token(&rng, t);
        if (!isfinite(strtod(t, NULL)))
            continue; /* overflow is an error, tested below */
        tok[k++] = t;
    }
    check_tokens(tok, n);
    /* And typical BVH values: fixed-point text of random doubles. */
    for (k = 0; k < n; k++) {
        double v = unit_rng_uniform(&rng, -1000, 1000);
        snprintf(store + k * 96, 96, "%.*f", (int)(unit_rng_next(&rng) % 10), v);
        tok[k] = store + k * 96;
    }
    check_tokens(tok, n);
    free(store);
    free(tok);
}

/* One token as the only value of a one-channel file (frame line 10). */
static void expect_token_error(const char *token, const char *after, ab_errcode code, int col)
{
    char text[512];
    int n = snprintf(text, sizeof text, HEAD1 "%s%s", token, after);
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    ab_err e = {0};
    if (ab_bvh_read(text, (size_t)n, "t", &a, &c, &e))
        fail_msg("'%s' was read as %.17g", token, c.values[0]);
    if (e.code != code || e.line != 10 || e.col != col)
        fail_msg("'%s%s': %s at %d:%d (%s), expected %s at 10:%d", token, after,
                 ab_err_code_name(e.code), e.line, e.col, e.msg, ab_err_code_name(code), col);
    ab_arena_free(&a);
}

static void test_bad_numbers(void **state)
{
    (void)state;
    static const char *const bad[] = {
        "nan",  "NaN", "-nan", "inf", "-inf", "+Infinity", "INF", "1.#INF", "1.#QNAN", "0x1p3",
        "0x10", "1e",  "1e+",  "1E-", "--1",  "+-1",       "-+1", "1.2.3",  ".",       "-",
        "+",    "-.",  "1,5",  "e5",  ".e5",  "1e5.5",     "5-",  "1..2",   "12a",     "\xc2\xbd",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        expect_token_error(bad[i], "\n", AB_E_NUMBER, 1);
        expect_token_error(bad[i], " \r\n", AB_E_NUMBER, 1);
    }
    static const char *const overflow[] = {"1e309", "-1e400", "1.8e308", "-1.7976931348623159e308",
                                           "1000000000000000000000000000000000000000e300"};
    for (size_t i = 0; i < sizeof overflow / sizeof overflow[0]; i++)
        expect_token_error(overflow[i], "\n", AB_E_NUMBER, 1);
    /* Cut by the end of the file inside a number: TRUNCATED at the end. */
    static const char *const cut[] = {"1e", "1e+", "-", "+", ".", "-.", "12E-"};
    for (size_t i = 0; i < sizeof cut / sizeof cut[0]; i++)
        expect_token_error(cut[i], "", AB_E_TRUNCATED, (int)strlen(cut[i]) + 1);
    /* Not a cut number: still NUMBER at the token. */
    expect_token_error("nan", "", AB_E_NUMBER, 1);
    expect_token_error("1.5x", "", AB_E_NUMBER, 1);
}

/* ---- writer formatting ---- */

/* Writes `values` (a multiple of 6) with the given precision and returns the
 * frame tokens, split. */
static char *write_values(const double *values, long n, int precision, size_t *len)
{
    ab_skel sk = {0};
    ab_joint j = {0};
    j.name = "R";
    j.parent = -1;
    j.rest_rot = ab_quat_identity();
    j.rest_scale = ab_v3_make(1, 1, 1);
    j.nchan = 6;
    for (int c = 0; c < 6; c++)
        j.chan[c] = (uint8_t)c;
    sk.count = 1;
    sk.joints = &j;
    ab_skel_index_channels(&sk);
    ab_clip c = {0};
    c.skel = sk;
    c.frames = n / 6;
    c.frame_time = 0.01;
    c.values = (double *)values;
    ab_bvh_write_opts o = {precision, 1};
    const char *path = temp_path("numbers.bvh");
    write_ok(path, &c, &o);
    char *text = slurp(path, len);
    remove(path);
    return text;
}

static void expected_fixed(double v, int prec, char *out, size_t size)
{
    snprintf(out, size, "%.*f", prec, v);
    /* The writer never prints a negative zero. */
    if (out[0] == '-' && strspn(out + 1, "0.") == strlen(out + 1))
        memmove(out, out + 1, strlen(out));
}

static void check_written(const double *v, long n, int prec)
{
    size_t len;
    char *text = write_values(v, n, prec, &len);
    char *p = strstr(text, "Frame Time: ");
    assert_non_null(p);
    p = strchr(p, '\n') + 1;
    char want[512];
    for (long i = 0; i < n; i++) {
        char *end = p + strcspn(p, " \n");
        expected_fixed(v[i], prec, want, sizeof want);
        if ((size_t)(end - p) != strlen(want) || memcmp(p, want, strlen(want)) != 0)
            fail_msg("%.17g at precision %d: wrote '%.*s', expected '%s'", v[i], prec,
                     (int)(end - p), p, want);
        /* Frames are lines of six values separated by one blank. */
        assert_int_equal(*end, i % 6 == 5 ? '\n' : ' ');
        p = end + 1;
    }
    assert_true(*p == '\0');
    free(text);
}

static void test_fixed_point_matches_printf(void **state)
{
    (void)state;
    const long n = 6 * 4000;
    double *v = malloc(sizeof *v * (size_t)n);
    uint64_t rng = 1234;
    for (int prec = 0; prec <= 17; prec++) {
        for (long i = 0; i < n; i++) {
            uint64_t r = unit_rng_next(&rng);
            double x;
            switch (r % 6) {
            case 0:
                x = unit_rng_uniform(&rng, -1000, 1000);
                break;
            case 1:
                x = unit_rng_uniform(&rng, -1, 1) * pow(10, (double)(int)(r % 40) - 20);
                break;
            case 2: /* exact binary ties at some precision: k / 2^m */
                x = (double)((int64_t)(unit_rng_next(&rng) % 200001) - 100000) /
                    (double)(1u << (unit_rng_next(&rng) % 20));
                break;
            case 3: /* halfway cases in decimal text, rarely exact in binary */
                x = ((double)(int64_t)(unit_rng_next(&rng) % 2000001) - 1000000 + 0.5) /
                    pow(10, prec);
                break;
            case 4: /* past 2^52 after scaling: the snprintf fallback (rarely: it is slow) */
                x = unit_rng_uniform(&rng, -1, 1) *
                    ((r >> 8) % 8 ? 1e16 : 1e300 * pow(10, (double)(int)((r >> 12) % 8)));
                break;
            default:
                x = (double)(int64_t)(unit_rng_next(&rng) % 100000) - 50000;
                break;
            }
            v[i] = x;
        }
        check_written(v, n, prec);
    }
    free(v);
}

static void test_no_negative_zero(void **state)
{
    (void)state;
    const double v[12] = {-0.0, -1e-9, -4e-7,   -5e-7,    -5.000000000000001e-7, -6e-7, 0.0, 4e-7,
                          5e-7, 6e-7,  -1e-300, -4.9e-324};
    size_t len;
    char *text = write_values(v, 12, 6, &len);
    char *p = strchr(strstr(text, "Frame Time: "), '\n') + 1;
    assert_string_equal(p, "0.000000 0.000000 0.000000 0.000000 -0.000001 -0.000001\n"
                           "0.000000 0.000000 0.000000 0.000001 0.000000 0.000000\n");
    assert_null(strstr(text, "-0.000000"));
    free(text);
    check_written(v, 12, 6);
    check_written(v, 12, 3);
    check_written(v, 12, 0);
}

static int cleanup(void **state)
{
    (void)state;
    rmdir(temp_dir());
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_edge_values_match_strtod),
        cmocka_unit_test(test_random_values_match_strtod),
        cmocka_unit_test(test_bad_numbers),
        cmocka_unit_test(test_fixed_point_matches_printf),
        cmocka_unit_test(test_no_negative_zero),
    };
    return cmocka_run_group_tests(tests, NULL, cleanup);
}
