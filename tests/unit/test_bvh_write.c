/* BVH writing: round trips to the printed precision, same bytes every time,
 * the streaming API's checks, and clean allocation failures. */
#include "tests/unit/bvh_util.h"

#include <sys/stat.h>

/* x re-read from its own output: same skeleton and channel orders, values
 * and offsets within half a unit of the last printed decimal. */
static void assert_round_trip(const ab_clip *x, const ab_clip *y, int prec)
{
    double tol = 0.5 * pow(10, -prec);
    assert_int_equal(x->skel.count, y->skel.count);
    assert_int_equal(x->skel.nchannels, y->skel.nchannels);
    assert_int_equal(x->frames, y->frames);
    assert_true(x->frame_time == y->frame_time);
    for (int i = 0; i < x->skel.count; i++) {
        const ab_joint *a = &x->skel.joints[i], *b = &y->skel.joints[i];
        assert_string_equal(a->name, b->name);
        assert_int_equal(a->parent, b->parent);
        assert_int_equal(a->end_site, b->end_site);
        assert_int_equal(a->nchan, b->nchan);
        assert_memory_equal(a->chan, b->chan, a->nchan);
        assert_int_equal(a->first_chan, b->first_chan);
        assert_near(a->offset.x, b->offset.x, tol * (1 + 1e-9) + 1e-12 * fabs(a->offset.x));
        assert_near(a->offset.y, b->offset.y, tol * (1 + 1e-9) + 1e-12 * fabs(a->offset.y));
        assert_near(a->offset.z, b->offset.z, tol * (1 + 1e-9) + 1e-12 * fabs(a->offset.z));
    }
    size_t n = (size_t)x->frames * (size_t)x->skel.nchannels;
    for (size_t k = 0; k < n; k++)
        if (!(fabs(x->values[k] - y->values[k]) <= tol * (1 + 1e-9) + 1e-12 * fabs(x->values[k])))
            fail_msg("value %zu: %.17g became %.17g (precision %d)", k, x->values[k], y->values[k],
                     prec);
}

static bool same_file(const char *a, const char *b)
{
    size_t la, lb;
    char *x = slurp(a, &la), *y = slurp(b, &lb);
    bool same = la == lb && memcmp(x, y, la) == 0;
    free(x);
    free(y);
    return same;
}

static void round_trip_file(const char *src, int prec)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c, back, again;
    read_ok(src, &a, &c, NULL);
    /* prec < 0: NULL options, the defaults (6 decimals, tabs). */
    ab_bvh_write_opts o = {prec, 1};
    const ab_bvh_write_opts *op = prec < 0 ? NULL : &o;
    if (prec < 0)
        prec = 6;
    const char *p1 = temp_path("rt1.bvh"), *p2 = temp_path("rt2.bvh"), *p3 = temp_path("rt3.bvh");
    write_ok(p1, &c, op);
    write_ok(p2, &c, op);
    /* Deterministic: the same clip gives the same bytes. */
    assert_true(same_file(p1, p2));
    read_ok(p1, &a, &back, NULL);
    assert_round_trip(&c, &back, prec);
    /* Writing what was read back reproduces the file exactly. */
    write_ok(p3, &back, op);
    assert_true(same_file(p1, p3));
    read_ok(p3, &a, &again, NULL);
    /* Positions (what the round trip is for) agree closely too. */
    ab_v3 *pa = malloc(sizeof *pa * (size_t)c.skel.count);
    ab_v3 *pb = malloc(sizeof *pb * (size_t)c.skel.count);
    for (long f = 0; f < c.frames; f++) {
        frame_positions(&c, f, pa);
        frame_positions(&again, f, pb);
        for (int i = 0; i < c.skel.count; i++)
            assert_true(ab_v3_dist(pa[i], pb[i]) < (prec >= 6 ? 1e-4 : prec >= 2 ? 0.1 : 3));
    }
    free(pa);
    free(pb);
    remove(p1);
    remove(p2);
    remove(p3);
    ab_arena_free(&a);
}

static void test_round_trip_cmu(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(src, "cmu/01_01_first240.bvh");
    round_trip_file(src, -1); /* defaults */
    round_trip_file(src, 6);
    round_trip_file(src, 3);
    round_trip_file(src, 0);
    round_trip_file(src, 10);
    UNIT_SHARED_OR_SKIP(yxz, "blender-exported/01_01_first240_blender_YXZ.bvh");
    round_trip_file(yxz, 6);
}

static void test_round_trip_authored(void **state)
{
    (void)state;
    const char *dir = project_path("testdata/bvh");
    DIR *d = opendir(dir);
    assert_non_null(d);
    int files = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        size_t n = strlen(de->d_name);
        if (n < 5 || strcmp(de->d_name + n - 4, ".bvh") != 0)
            continue;
        char path[1400];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        round_trip_file(path, 6);
        round_trip_file(path, 2);
        files++;
    }
    closedir(d);
    assert_true(files >= 9);
}

static void test_header_text(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_ok(project_path("testdata/bvh/names.bvh"), &a, &c, NULL);
    c.frame_time = 1.0 / 120;
    const char *path = temp_path("head.bvh");
    write_ok(path, &c, NULL);
    size_t len;
    char *t = slurp(path, &len);
    /* Shortest text that reads back as the frame time. */
    assert_non_null(strstr(t, "\nFrame Time: 0.008333333333333333\n"));
    assert_non_null(strstr(t, "\nFrames: 2\n"));
    assert_non_null(strstr(t, "\n\tJOINT mixamorig:Left Arm\n\t{\n\t\tOFFSET 1.000000 0.000000 "
                              "0.000000\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"));
    assert_non_null(strstr(t, "\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 1.000000 0.000000 0.000000\n"
                              "\t\t}\n"));
    const char *top = "HIERARCHY\nROOT mixamorig:Hips\n{\n";
    assert_memory_equal(t, top, strlen(top));
    free(t);
    /* Two-space indentation on request, frame time 0.04 stays "0.04";
     * precision 0 writes whole numbers. */
    c.frame_time = 0.04;
    ab_bvh_write_opts o = {0, 0};
    write_ok(path, &c, &o);
    t = slurp(path, &len);
    assert_null(strchr(t, '\t'));
    assert_non_null(strstr(t, "\n  JOINT mixamorig:Left Arm\n  {\n    OFFSET 1 0 0\n"));
    assert_non_null(strstr(t, "\n1 2 3 90 0 0 0 0 0 0 0 0 0 0 0\n"));
    assert_non_null(strstr(t, "\nFrame Time: 0.04\n"));
    free(t);
    remove(path);
    ab_arena_free(&a);
}

/* Writer checks through the streaming API. */
static ab_err writer_error(const ab_skel *s, long frames, double ft, const ab_bvh_write_opts *o)
{
    ab_out out;
    ab_err e = {0};
    assert_true(ab_out_open(&out, temp_path("err.bvh"), &e));
    ab_bvh_writer w;
    assert_false(ab_bvh_writer_begin(&w, &out, s, frames, ft, o, &e));
    ab_bvh_writer_discard(&w);
    ab_out_abort(&out);
    return e;
}

static void test_frame_count_mismatch(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_ok(project_path("testdata/bvh/zero_end.bvh"), &a, &c, NULL);
    const char *path = temp_path("mismatch.bvh");
    ab_out out;
    ab_err e = {0};
    ab_bvh_writer w;
    /* Fewer frames than announced: end fails, the file is not committed. */
    assert_true(ab_out_open(&out, path, &e));
    assert_true(ab_bvh_writer_begin(&w, &out, &c.skel, 3, c.frame_time, NULL, &e));
    assert_true(ab_bvh_writer_frame(&w, ab_clip_frame(&c, 0), &e));
    assert_true(ab_bvh_writer_frame(&w, ab_clip_frame(&c, 1), &e));
    assert_false(ab_bvh_writer_end(&w, &e));
    assert_int_equal(e.code, AB_E_MISMATCH);
    ab_bvh_writer_discard(&w); /* harmless after end */
    ab_out_abort(&out);
    assert_true(access(path, F_OK) != 0);
    /* More frames than announced: the extra frame is refused. */
    ab_err_clear(&e);
    assert_true(ab_out_open(&out, path, &e));
    assert_true(ab_bvh_writer_begin(&w, &out, &c.skel, 1, c.frame_time, NULL, &e));
    assert_true(ab_bvh_writer_frame(&w, ab_clip_frame(&c, 0), &e));
    assert_false(ab_bvh_writer_frame(&w, ab_clip_frame(&c, 1), &e));
    assert_int_equal(e.code, AB_E_MISMATCH);
    ab_bvh_writer_discard(&w);
    ab_out_abort(&out);
    /* A non-finite value is refused, never written. */
    ab_err_clear(&e);
    assert_true(ab_out_open(&out, path, &e));
    assert_true(ab_bvh_writer_begin(&w, &out, &c.skel, 1, c.frame_time, NULL, &e));
    double *v = ab_clip_frame(&c, 0);
    v[4] = NAN;
    assert_false(ab_bvh_writer_frame(&w, v, &e));
    assert_int_equal(e.code, AB_E_NUMBER);
    ab_bvh_writer_discard(&w);
    ab_out_abort(&out);
    ab_arena_free(&a);
}

/* An output over an existing file keeps that file's mode; a folder is
 * refused at open, before any work, and left as it was. */
static void test_output_over_existing(void **state)
{
    (void)state;
    const char *path = temp_path("mode.bvh");
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("old\n", f);
    fclose(f);
    assert_int_equal(chmod(path, 0640), 0);
    ab_out out;
    ab_err e = {0};
    assert_true(ab_out_open(&out, path, &e));
    assert_true(ab_out_write(&out, "new\n", 4, &e));
    assert_true(ab_out_commit(&out, &e));
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    assert_int_equal(st.st_mode & 07777, 0640);
    assert_int_equal(st.st_size, 4);
    remove(path);
    const char *dir = temp_path("a_folder.bvh");
    assert_int_equal(mkdir(dir, 0755), 0);
    ab_err_clear(&e);
    assert_false(ab_out_open(&out, dir, &e));
    assert_int_equal(e.code, AB_E_IO);
    assert_non_null(strstr(e.msg, "directory"));
    assert_int_equal(stat(dir, &st), 0);
    assert_true(S_ISDIR(st.st_mode));
    rmdir(dir);
}

static void test_bad_writer_input(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_ok(project_path("testdata/bvh/zero_end.bvh"), &a, &c, NULL);
    assert_int_equal(writer_error(&c.skel, 0, 0.1, NULL).code, AB_E_RANGE);
    assert_int_equal(writer_error(&c.skel, 2, 0, NULL).code, AB_E_RANGE);
    assert_int_equal(writer_error(&c.skel, 2, -1, NULL).code, AB_E_RANGE);
    assert_int_equal(writer_error(&c.skel, 2, NAN, NULL).code, AB_E_RANGE);
    assert_int_equal(writer_error(&c.skel, 2, INFINITY, NULL).code, AB_E_RANGE);
    ab_bvh_write_opts o = {18, 1};
    assert_int_equal(writer_error(&c.skel, 2, 0.1, &o).code, AB_E_RANGE);
    o.precision = -1;
    assert_int_equal(writer_error(&c.skel, 2, 0.1, &o).code, AB_E_RANGE);

    ab_skel s;
    assert_true(ab_skel_copy(&a, &c.skel, &s, &(ab_err){0}));
    /* Names the reader would not give back. */
    static const char *const bad_names[] = {"",       " Lead",     "Trail\t",
                                            "Br{ace", "New\nline", "Ctl\x01"};
    const char *spine = s.joints[1].name;
    for (size_t k = 0; k < sizeof bad_names / sizeof bad_names[0]; k++) {
        s.joints[1].name = bad_names[k];
        assert_int_equal(writer_error(&s, 2, 0.1, NULL).code, AB_E_UNSUPPORTED);
    }
    s.joints[1].name = spine;
    /* Duplicate names (ab_skel_validate). */
    s.joints[3].name = spine;
    assert_int_equal(writer_error(&s, 2, 0.1, NULL).code, AB_E_DUPLICATE);
    s.joints[3].name = c.skel.joints[3].name;
    /* An End Site with channels, or with a child. */
    int end = ab_skel_find(&s, "Spine.End");
    s.joints[end].nchan = 1;
    assert_int_equal(writer_error(&s, 2, 0.1, NULL).code, AB_E_UNSUPPORTED);
    s.joints[end].nchan = 0;
    s.joints[end + 1].parent = end;
    assert_int_equal(writer_error(&s, 2, 0.1, NULL).code, AB_E_UNSUPPORTED);
    ab_arena_free(&a);
}

/* A skeleton that is not stored depth-first is written depth-first; read
 * back, every joint is where it was. */
static void test_any_joint_order(void **state)
{
    (void)state;
    ab_joint j[5];
    memset(j, 0, sizeof j);
    const char *names[5] = {"Root", "A", "B", "A1", "B.End"};
    const int parents[5] = {-1, 0, 0, 1, 2};
    const ab_v3 off[5] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 2, 0}};
    for (int i = 0; i < 5; i++) {
        j[i].name = names[i];
        j[i].parent = parents[i];
        j[i].offset = off[i];
        j[i].rest_rot = ab_quat_identity();
        j[i].rest_scale = ab_v3_make(1, 1, 1);
        if (i < 4) {
            j[i].nchan = 3;
            j[i].chan[0] = AB_CH_ZROT;
            j[i].chan[1] = AB_CH_XROT;
            j[i].chan[2] = AB_CH_YROT;
        }
    }
    j[4].end_site = 1;
    j[0].nchan = 6;
    memcpy(j[0].chan,
           (uint8_t[]){AB_CH_XPOS, AB_CH_YPOS, AB_CH_ZPOS, AB_CH_YROT, AB_CH_XROT, AB_CH_ZROT}, 6);
    ab_clip c = {0};
    c.skel.count = 5;
    c.skel.joints = j;
    ab_skel_index_channels(&c.skel);
    double values[2][15] = {{1, 2, 3, 10, 20, 30, 40, 50, 60, -70, 80, -90, 5, 15, 25},
                            {-1, 0, 2, 90, 0, 0, 0, 90, 0, 0, 0, 90, 33, 44, 55}};
    c.values = &values[0][0];
    c.frames = 2;
    c.frame_time = 0.1;
    const char *path = temp_path("order.bvh");
    write_ok(path, &c, NULL);
    ab_arena a;
    ab_arena_init(&a);
    ab_clip back;
    read_ok(path, &a, &back, NULL);
    /* Written depth-first: Root, A, A1, B, B.End. */
    assert_string_equal(back.skel.joints[2].name, "A1");
    assert_string_equal(back.skel.joints[3].name, "B");
    ab_v3 pa[5], pb[5];
    for (long f = 0; f < 2; f++) {
        frame_positions(&c, f, pa);
        frame_positions(&back, f, pb);
        for (int i = 0; i < 5; i++) {
            int m = ab_skel_find(&back.skel, names[i]);
            assert_true(m >= 0);
            assert_true(ab_v3_dist(pa[i], pb[m]) < 1e-5);
        }
    }
    remove(path);
    ab_arena_free(&a);
}

static void test_writer_allocation_failures(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_ok(project_path("testdata/bvh/orders.bvh"), &a, &c, NULL);
    const char *path = temp_path("inj.bvh");
    long k = 0;
    for (;; k++) {
        ab_out out;
        ab_err e = {0};
        assert_true(ab_out_open(&out, path, &e));
        ab_mem_fail_after(k);
        bool ok = ab_bvh_write_clip(&out, &c, NULL, &e);
        ab_mem_fail_after(-1);
        if (ok) {
            assert_true(ab_out_commit(&out, &e));
            break;
        }
        assert_int_equal(e.code, AB_E_NOMEM);
        ab_out_abort(&out);
        assert_true(access(path, F_OK) != 0);
        assert_true(k < 100);
    }
    /* The writer allocates: failure points were exercised. */
    assert_true(k > 0);
    ab_clip back;
    read_ok(path, &a, &back, NULL);
    assert_round_trip(&c, &back, 6);
    remove(path);
    ab_arena_free(&a);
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
        cmocka_unit_test(test_round_trip_cmu),
        cmocka_unit_test(test_round_trip_authored),
        cmocka_unit_test(test_header_text),
        cmocka_unit_test(test_frame_count_mismatch),
        cmocka_unit_test(test_bad_writer_input),
        cmocka_unit_test(test_output_over_existing),
        cmocka_unit_test(test_any_joint_order),
        cmocka_unit_test(test_writer_allocation_failures),
    };
    return cmocka_run_group_tests(tests, NULL, cleanup);
}
