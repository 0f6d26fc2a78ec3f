/* BVH input that must be refused: each with its error code and line:col.
 * Files under testdata/bvh/bad/ carry their expectation in NAME.expect
 * ("line:col CODE"); limits, binary and huge inputs are generated here. */
#include "tests/unit/bvh_util.h"

#include <time.h>

static void expect_fail(const char *bytes, size_t len, ab_errcode code, int line, int col,
                        ab_arena *a)
{
    ab_clip c;
    ab_err e = {0};
    bool ok = ab_bvh_read(bytes, len, "gen.bvh", a, &c, &e);
    if (ok)
        fail_msg("read succeeded, expected %s at %d:%d", ab_err_code_name(code), line, col);
    if (e.code != code || e.line != line || e.col != col)
        fail_msg("got %s at %d:%d (%s), expected %s at %d:%d", ab_err_code_name(e.code), e.line,
                 e.col, e.msg, ab_err_code_name(code), line, col);
    assert_string_equal(e.path, "gen.bvh");
    /* Nothing half-read is handed back. */
    assert_int_equal(c.frames, 0);
    assert_null(c.values);
    assert_null(c.skel.joints);
}

static ab_errcode code_by_name(const char *s)
{
    for (int k = 0; k < AB_E_COUNT; k++)
        if (strcmp(ab_err_code_name((ab_errcode)k), s) == 0)
            return (ab_errcode)k;
    fail_msg("unknown error code name '%s' in an .expect file", s);
    return AB_E_COUNT;
}

static void test_bad_files(void **state)
{
    (void)state;
    const char *dir = project_path("testdata/bvh/bad");
    DIR *d = opendir(dir);
    assert_non_null(d);
    int checked = 0, expects = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        size_t n = strlen(de->d_name);
        if (n > 7 && strcmp(de->d_name + n - 7, ".expect") == 0)
            expects++;
        if (n < 5 || strcmp(de->d_name + n - 4, ".bvh") != 0)
            continue;
        char path[1400], epath[1400];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        snprintf(epath, sizeof epath, "%s/%.*s.expect", dir, (int)(n - 4), de->d_name);
        FILE *f = fopen(epath, "r");
        if (!f)
            fail_msg("%s has no .expect file", path);
        int line = 0, col = 0;
        char name[32];
        if (fscanf(f, "%d:%d %31s", &line, &col, name) != 3)
            fail_msg("%s: expected 'line:col CODE'", epath);
        fclose(f);
        ab_errcode want = code_by_name(name);

        ab_arena a;
        ab_arena_init(&a);
        ab_clip c;
        ab_err e = {0};
        bool ok = ab_bvh_read_file(path, &a, &c, &e);
        if (ok)
            fail_msg("%s: read succeeded, expected %s at %d:%d", de->d_name, name, line, col);
        if (e.code != want || e.line != line || e.col != col)
            fail_msg("%s: got %s at %d:%d (%s), expected %s at %d:%d", de->d_name,
                     ab_err_code_name(e.code), e.line, e.col, e.msg, name, line, col);
        assert_string_equal(e.path, path);
        assert_true(e.msg[0] != '\0');
        /* The formatted diagnostic starts with path:line:col: error: */
        char buf[2048], head[1500];
        ab_err_format(&e, buf, sizeof buf);
        snprintf(head, sizeof head, "%s:%d:%d: error: ", path, line, col);
        assert_memory_equal(buf, head, strlen(head));
        ab_arena_free(&a);
        checked++;
    }
    closedir(d);
    assert_int_equal(checked, expects);
    assert_true(checked >= 40);
}

/* A skeleton of `joints` joints: a chain (nested) or all under the root. */
static void gen_skeleton(sbuf *s, int joints, bool chain, int *line_of_last, int *col_of_last)
{
    int line = 1;
    sb_add(s, "HIERARCHY\n");
    line++;
    sb_add(s, "ROOT J0\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Zrotation Yrotation Xrotation\n");
    line += 4;
    for (int i = 1; i < joints; i++) {
        int depth = chain ? i : 1;
        sb_fill(s, '\t', (size_t)depth);
        *line_of_last = line;
        *col_of_last = depth + 1;
        sb_add(s, "JOINT J%d\n", i);
        sb_fill(s, '\t', (size_t)depth);
        sb_add(s, "{\n");
        sb_fill(s, '\t', (size_t)depth + 1);
        sb_add(s, "OFFSET 0 1 0\n");
        sb_fill(s, '\t', (size_t)depth + 1);
        sb_add(s, "CHANNELS 1 Xrotation\n");
        line += 4;
        if (!chain)
            sb_add(s, "\t}\n"), line++;
    }
    if (chain)
        for (int i = joints - 1; i >= 1; i--) {
            sb_fill(s, '\t', (size_t)i);
            sb_add(s, "}\n");
        }
    sb_add(s, "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0");
    for (int i = 1; i < joints; i++)
        sb_add(s, " 0");
    sb_add(s, "\n");
}

static void test_joint_limits(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    int line = 0, col = 0;
    /* Exactly the limit, flat and nested, reads. */
    for (int chain = 0; chain < 2; chain++) {
        sbuf s = {0};
        gen_skeleton(&s, AB_SKEL_MAX_JOINTS, chain, &line, &col);
        ab_clip c;
        read_bytes_ok(s.p, s.n, &a, &c);
        assert_int_equal(ab_skel_joint_count(&c.skel), AB_SKEL_MAX_JOINTS);
        free(s.p);
    }
    /* One more fails at that joint's keyword: too many, or nested too deep. */
    for (int chain = 0; chain < 2; chain++) {
        sbuf s = {0};
        gen_skeleton(&s, AB_SKEL_MAX_JOINTS + 1, chain, &line, &col);
        expect_fail(s.p, s.n, AB_E_LIMIT, line, col, &a);
        free(s.p);
    }
    /* Nesting far deeper than the limit still fails at the first joint past
     * it, without recursion. */
    sbuf s = {0};
    gen_skeleton(&s, 2000, true, &line, &col);
    ab_clip c;
    ab_err e = {0};
    assert_false(ab_bvh_read(s.p, s.n, "deep.bvh", &a, &c, &e));
    assert_int_equal(e.code, AB_E_LIMIT);
    assert_int_equal(e.col, AB_SKEL_MAX_JOINTS + 1);
    free(s.p);
    ab_arena_free(&a);
}

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static void test_binary_input(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    /* An ELF header and random bytes, NULs included. */
    unsigned char bin[4096];
    uint64_t rng = 7;
    for (size_t i = 0; i < sizeof bin; i++)
        bin[i] = (unsigned char)unit_rng_next(&rng);
    memcpy(bin,
           "\x7f"
           "ELF\x02\x01\x01\x00",
           8);
    expect_fail((const char *)bin, sizeof bin, AB_E_SYNTAX, 1, 1, &a);
    /* A NUL inside a joint name. */
    const char nul[] = "HIERARCHY\nROOT Hi\0ps\n{\n";
    expect_fail(nul, sizeof nul - 1, AB_E_SYNTAX, 2, 8, &a);
    ab_arena_free(&a);
}

/* 64 MB of garbage: refused at 1:1 at once, and reading it allocates
 * nothing in proportion to its size. */
static void test_huge_garbage_fails_fast(void **state)
{
    (void)state;
    size_t n = (size_t)64 << 20;
    char *g = malloc(n);
    assert_non_null(g);
    uint64_t rng = 99;
    for (size_t i = 0; i < n; i += 8) {
        uint64_t v = unit_rng_next(&rng);
        memcpy(g + i, &v, 8);
    }
    g[0] = 'G';
    ab_arena a;
    ab_arena_init(&a);
    double t0 = now_s();
    expect_fail(g, n, AB_E_SYNTAX, 1, 1, &a);
    double dt = now_s() - t0;
    assert_true(dt < 0.5);
    assert_true(a.allocated < (1u << 20));

    /* A valid header claiming 2^31 - 1 frames followed by the garbage:
     * refused at the first value, storage still small. */
    const char *head = "HIERARCHY\nROOT R\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition "
                       "Zposition Zrotation Yrotation Xrotation\n}\nMOTION\nFrames: 2147483647\n"
                       "Frame Time: 0.01\n";
    size_t hl = strlen(head);
    memcpy(g, head, hl);
    g[hl] = 'G';
    ab_arena_free(&a);
    t0 = now_s();
    expect_fail(g, n, AB_E_NUMBER, 10, 1, &a);
    assert_true(now_s() - t0 < 0.5);
    assert_true(a.allocated < (1u << 20));

    /* The same claim with plain, valid frames that run out: TRUNCATED at
     * the end, with storage in proportion to the frames actually there. */
    size_t len = hl;
    long frames = 0;
    while (len + 64 < (size_t)8 << 20) {
        memcpy(g + len, "1.5 2.5 3.5 10 20 30\n", 21);
        len += 21;
        frames++;
    }
    ab_arena_free(&a);
    expect_fail(g, len, AB_E_TRUNCATED, (int)(10 + frames), 1, &a);
    /* Doubling from a small start: at most about 4x the frames read. */
    assert_true(a.allocated < (size_t)frames * 6 * sizeof(double) * 4 + (1u << 20));
    ab_arena_free(&a);
    free(g);
}

/* Every allocation failure is a clean NOMEM, and one more allocation than
 * the reader needs succeeds. Run with small arena blocks so each
 * allocation is a separate failure point. */
static void fail_every_allocation(const char *bytes, size_t len, size_t block)
{
    ab_arena a;
    ab_arena_init(&a);
    a.block_size = block;
    ab_clip c;
    ab_err e = {0};
    ab_mem_fail_after(-1);
    assert_true(ab_bvh_read(bytes, len, "inj", &a, &c, &e));
    long total = ab_mem_count();
    ab_arena_free(&a);
    assert_true(total > 0);
    for (long k = 0; k < total; k++) {
        ab_arena_init(&a);
        a.block_size = block;
        ab_err_clear(&e);
        ab_mem_fail_after(k);
        bool ok = ab_bvh_read(bytes, len, "inj", &a, &c, &e);
        ab_mem_fail_after(-1);
        if (ok)
            fail_msg("allocation %ld of %ld failed but the read succeeded", k, total);
        assert_int_equal(e.code, AB_E_NOMEM);
        assert_null(c.values);
        ab_arena_free(&a);
    }
    ab_arena_init(&a);
    a.block_size = block;
    ab_err_clear(&e);
    ab_mem_fail_after(total);
    assert_true(ab_bvh_read(bytes, len, "inj", &a, &c, &e));
    ab_mem_fail_after(-1);
    ab_arena_free(&a);
}

static void test_allocation_failures(void **state)
{
    (void)state;
    size_t len;
    char *b = slurp(project_path("testdata/bvh/orders.bvh"), &len);
    fail_every_allocation(b, len, 0);
    fail_every_allocation(b, len, 64);
    free(b);

    /* Growing frame storage, many joints (the joint table grows) and a
     * number too long for the stack buffer of the strtod fallback. */
    sbuf s = {0};
    sb_add(&s, "HIERARCHY\nROOT R\n{\n\tOFFSET 0 0 0\n\tCHANNELS 2 Xposition Yposition\n");
    for (int i = 0; i < 150; i++)
        sb_add(&s, "\tJOINT J%d\n\t{\n\t\tOFFSET 0 1 0\n\t}\n", i);
    sb_add(&s, "}\nMOTION\nFrames: 3000\nFrame Time: 1\n0.");
    for (int i = 0; i < 300; i++)
        sb_add(&s, "0");
    sb_add(&s, "1 2.00000000000000000000000000000000000000000000000000000000000000000000000\n");
    for (int f = 1; f < 3000; f++)
        sb_add(&s, "%d 1\n", f % 10);
    fail_every_allocation(s.p, s.n, 0);
    fail_every_allocation(s.p, s.n, 256);
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_bytes_ok(s.p, s.n, &a, &c);
    assert_true(c.values[0] == strtod("1e-301", NULL));
    assert_int_equal(c.skel.count, 151);
    ab_arena_free(&a);
    free(s.p);
}

/* OFFSETs that each are numbers but add up past the largest: refused at
 * the OFFSET where the rest position stops being one. */
static void test_offsets_overflow(void **state)
{
    (void)state;
    const char *b = "HIERARCHY\nROOT R\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Zrotation Yrotation Xrotation\n"
                    "\tJOINT A\n\t{\n\t\tOFFSET 1e308 0 0\n\t\tCHANNELS 3 Zrotation Yrotation Xrotation\n"
                    "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 1e308 0 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 1\n"
                    "Frame Time: 0.1\n0 0 0 0 0 0\n";
    ab_arena a;
    ab_arena_init(&a);
    expect_fail(b, strlen(b), AB_E_NUMBER, 12, 4, &a);
    ab_arena_free(&a);
}

/* An error at a line's end is located at its first line-end byte, the
 * same column with CRLF as with LF. */
static void test_crlf_line_end_column(void **state)
{
    (void)state;
    const char *lf = "HIERARCHY\nROOT R\n{\n\tOFFSET 0 0\n";
    const char *crlf = "HIERARCHY\r\nROOT R\r\n{\r\n\tOFFSET 0 0\r\n";
    const char *frames_lf = "HIERARCHY\nROOT R\n{\n\tOFFSET 0 0 0\n\tCHANNELS 2 Xrotation Yrotation\n"
                            "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1.5\n";
    const char *frames_crlf = "HIERARCHY\r\nROOT R\r\n{\r\n\tOFFSET 0 0 0\r\n\tCHANNELS 2 Xrotation "
                              "Yrotation\r\n}\r\nMOTION\r\nFrames: 1\r\nFrame Time: 0.1\r\n1.5\r\n";
    ab_arena a;
    ab_arena_init(&a);
    expect_fail(lf, strlen(lf), AB_E_SYNTAX, 4, 12, &a);
    expect_fail(crlf, strlen(crlf), AB_E_SYNTAX, 4, 12, &a);
    expect_fail(frames_lf, strlen(frames_lf), AB_E_SYNTAX, 10, 4, &a);
    expect_fail(frames_crlf, strlen(frames_crlf), AB_E_SYNTAX, 10, 4, &a);
    ab_arena_free(&a);
}

/* A message that names a frame gives its 0-based index, the number a frame
 * selection takes, as every other command's messages do. */
static void expect_message(const char *bytes, const char *want)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    ab_err e = {0};
    if (ab_bvh_read(bytes, strlen(bytes), "gen.bvh", &a, &c, &e))
        fail_msg("read succeeded, expected '%s'", want);
    if (!strstr(e.msg, want))
        fail_msg("message '%s' does not say '%s'", e.msg, want);
    ab_arena_free(&a);
}

static void test_frames_named_from_zero(void **state)
{
    (void)state;
    const char *head = "HIERARCHY\nROOT R\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation "
                       "Zrotation\n\tEnd Site\n\t{\n\t\tOFFSET 0 1 0\n\t}\n}\nMOTION\n"
                       "Frames: 3\nFrame Time: 0.1\n";
    char text[512];
    snprintf(text, sizeof text, "%s1 2 3\n4 5\n7 8 9\n", head);
    expect_message(text, "frame 1 has 2 values, expected 3");
    snprintf(text, sizeof text, "%s1 2 3\n4 5 6 0\n7 8 9\n", head);
    expect_message(text, "frame 1 has more than 3 values");
    snprintf(text, sizeof text, "%s1 2 3\n4 5 6\n7 8", head);
    expect_message(text, "file ends inside frame 2: 2 of 3 values");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_offsets_overflow),
        cmocka_unit_test(test_crlf_line_end_column),
        cmocka_unit_test(test_frames_named_from_zero),
        cmocka_unit_test(test_bad_files),           cmocka_unit_test(test_joint_limits),
        cmocka_unit_test(test_binary_input),        cmocka_unit_test(test_huge_garbage_fails_fast),
        cmocka_unit_test(test_allocation_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
