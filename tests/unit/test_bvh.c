/* BVH reading: real files from other tools (positions against Blender's),
 * and the small files the project authors for what those lack. */
#include "tests/unit/bvh_util.h"

#include <ctype.h>

/* ---- a tiny JSON reader for the cross-check position files ---- */

typedef struct jp {
    const char *p, *e;
} jp;

static void jws(jp *j)
{
    while (j->p < j->e && isspace((unsigned char)*j->p))
        j->p++;
}

static bool jlit(jp *j, char c)
{
    jws(j);
    if (j->p < j->e && *j->p == c) {
        j->p++;
        return true;
    }
    return false;
}

static void jstr(jp *j, char *out, size_t cap)
{
    jws(j);
    assert_true(j->p < j->e && *j->p == '"');
    j->p++;
    size_t n = 0;
    while (j->p < j->e && *j->p != '"') {
        if (*j->p == '\\')
            j->p++;
        if (n + 1 < cap)
            out[n++] = *j->p;
        j->p++;
    }
    assert_true(j->p < j->e);
    j->p++;
    out[n] = '\0';
}

static double jnum(jp *j)
{
    jws(j);
    char *end;
    double v = strtod(j->p, &end);
    assert_true(end != j->p);
    j->p = end;
    return v;
}

static void jskip(jp *j)
{
    char tmp[512];
    jws(j);
    assert_true(j->p < j->e);
    if (*j->p == '{') {
        j->p++;
        if (jlit(j, '}'))
            return;
        do {
            jstr(j, tmp, sizeof tmp);
            assert_true(jlit(j, ':'));
            jskip(j);
        } while (jlit(j, ','));
        assert_true(jlit(j, '}'));
    } else if (*j->p == '[') {
        j->p++;
        if (jlit(j, ']'))
            return;
        do
            jskip(j);
        while (jlit(j, ','));
        assert_true(jlit(j, ']'));
    } else if (*j->p == '"') {
        jstr(j, tmp, sizeof tmp);
    } else {
        while (j->p < j->e && (isalnum((unsigned char)*j->p) || strchr("+-.", *j->p)))
            j->p++;
    }
}

/* Calls fn for every {"frames": {"<f>": {"<joint>": [x, y, z]}}} entry. */
typedef void (*pos_fn)(void *user, long frame, const char *joint, ab_v3 p);

static void json_positions(const char *path, pos_fn fn, void *user)
{
    size_t len;
    char *text = slurp(path, &len);
    jp j = {text, text + len};
    char key[512];
    assert_true(jlit(&j, '{'));
    do {
        jstr(&j, key, sizeof key);
        assert_true(jlit(&j, ':'));
        if (strcmp(key, "frames") != 0) {
            jskip(&j);
            continue;
        }
        assert_true(jlit(&j, '{'));
        do {
            jstr(&j, key, sizeof key);
            long f = strtol(key, NULL, 10);
            assert_true(jlit(&j, ':'));
            assert_true(jlit(&j, '{'));
            do {
                char name[512];
                jstr(&j, name, sizeof name);
                assert_true(jlit(&j, ':'));
                assert_true(jlit(&j, '['));
                ab_v3 p;
                p.x = jnum(&j);
                assert_true(jlit(&j, ','));
                p.y = jnum(&j);
                assert_true(jlit(&j, ','));
                p.z = jnum(&j);
                assert_true(jlit(&j, ']'));
                fn(user, f, name, p);
            } while (jlit(&j, ','));
            assert_true(jlit(&j, '}'));
        } while (jlit(&j, ','));
        assert_true(jlit(&j, '}'));
    } while (jlit(&j, ','));
    free(text);
}

typedef struct oracle {
    const ab_clip *clip;
    ab_v3 *pos; /* frames x joints, ours */
    long matched;
    double worst;
} oracle;

static void compare_one(void *user, long f, const char *joint, ab_v3 p)
{
    oracle *o = user;
    assert_true(f >= 0 && f < o->clip->frames);
    int i = ab_skel_find(&o->clip->skel, joint);
    if (i < 0)
        fail_msg("joint '%s' of the oracle is not in the clip", joint);
    double d = ab_v3_dist(o->pos[(size_t)f * (size_t)o->clip->skel.count + (size_t)i], p);
    if (d > o->worst)
        o->worst = d;
    if (!(d <= 1e-4))
        fail_msg("frame %ld joint %s: distance %g from the oracle", f, joint, d);
    o->matched++;
}

static ab_v3 *all_positions(const ab_clip *c)
{
    ab_v3 *pos = malloc(sizeof *pos * (size_t)c->frames * (size_t)c->skel.count);
    assert_non_null(pos);
    for (long f = 0; f < c->frames; f++)
        frame_positions(c, f, pos + (size_t)f * (size_t)c->skel.count);
    return pos;
}

static void test_cmu_matches_blender(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(bvh, "cmu/01_01_first240.bvh");
    UNIT_SHARED_OR_SKIP(json, "cmu/01_01_first240.blender.json");
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    warnlog wl;
    read_ok(bvh, &a, &c, &wl);
    assert_int_equal(wl.count, 0);
    assert_int_equal(c.frames, 240);
    assert_int_equal(c.declared_frames, 240);
    assert_true(c.frame_time == 0.0083333);
    assert_int_equal(ab_skel_joint_count(&c.skel), 31);
    assert_true(ab_skel_validate(&c.skel, &(ab_err){0}));
    oracle o = {&c, all_positions(&c), 0, 0};
    json_positions(json, compare_one, &o);
    /* Every joint of every frame, End Sites included, was compared. */
    assert_int_equal(o.matched, c.frames * c.skel.count);
    free(o.pos);
    ab_arena_free(&a);
}

static void test_blender_exported_match_source(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(src, "cmu/01_01_first240.bvh");
    static const char *const files[][2] = {
        {"blender-exported/01_01_first240_blender_NATIVE.bvh", "ZYX"},
        {"blender-exported/01_01_first240_blender_XYZ.bvh", "XYZ"},
        {"blender-exported/01_01_first240_blender_YXZ.bvh", "YXZ"},
    };
    ab_arena a;
    ab_arena_init(&a);
    ab_clip ref;
    read_ok(src, &a, &ref, NULL);
    ab_v3 *rp = all_positions(&ref);
    for (size_t k = 0; k < sizeof files / sizeof files[0]; k++) {
        UNIT_SHARED_OR_SKIP(path, files[k][0]);
        ab_clip c;
        read_ok(path, &a, &c, NULL);
        assert_int_equal(c.frames, ref.frames);
        ab_order want;
        assert_true(ab_order_parse(files[k][1], &want));
        int pos_joints = 0;
        for (int i = 0; i < c.skel.count; i++) {
            const ab_joint *j = &c.skel.joints[i];
            if (ab_joint_has_rot(j))
                assert_int_equal(ab_joint_order(j, AB_ORDER_XYZ), want);
            pos_joints += j->parent >= 0 && ab_joint_has_pos(j);
        }
        /* These files are here for position channels on non-root joints. */
        assert_true(pos_joints > 0);
        ab_v3 *cp = all_positions(&c);
        int common = 0;
        for (int i = 0; i < ref.skel.count; i++) {
            int m = ab_skel_find(&c.skel, ref.skel.joints[i].name);
            if (m < 0)
                continue;
            common++;
            for (long f = 0; f < c.frames; f++) {
                double d = ab_v3_dist(rp[(size_t)f * (size_t)ref.skel.count + (size_t)i],
                                      cp[(size_t)f * (size_t)c.skel.count + (size_t)m]);
                if (!(d <= 1e-4))
                    fail_msg("%s frame %ld joint %s: %g from the source", files[k][0], f,
                             ref.skel.joints[i].name, d);
            }
        }
        assert_int_equal(common, ref.skel.count);
        free(cp);
    }
    free(rp);
    ab_arena_free(&a);
}

/* Debian's assimp-testmodels is installed by scripts/deps.sh, not shared. */
static const char *assimp_model(const char *name)
{
    static char buf[512];
    snprintf(buf, sizeof buf, "/usr/share/assimp/models/BVH/%s", name);
    FILE *f = fopen(buf, "rb");
    if (!f)
        return NULL;
    fclose(f);
    return buf;
}

/* Numbers after "Frames:" and the count of data lines after "Frame Time:". */
static void count_frames_in_text(const char *path, long *declared, long *lines, long *total_lines)
{
    size_t len;
    char *t = slurp(path, &len);
    const char *fr = strstr(t, "Frames:");
    assert_non_null(fr);
    *declared = strtol(fr + 7, NULL, 10);
    const char *ft = strstr(fr, "Frame Time:");
    assert_non_null(ft);
    const char *p = strchr(ft, '\n') + 1;
    *lines = 0;
    for (; *p; p++)
        *lines += *p == '\n';
    *total_lines = 0;
    for (p = t; *p; p++)
        *total_lines += *p == '\n';
    free(t);
}

static void test_assimp_models(void **state)
{
    (void)state;
    const char *p1 = assimp_model("01_01.bvh");
    if (!p1)
        skip();
    ab_arena a;
    ab_arena_init(&a);
    ab_clip full, first;
    warnlog wl;
    read_ok(p1, &a, &full, &wl);
    assert_int_equal(wl.count, 0);
    long declared, lines, total;
    count_frames_in_text(p1, &declared, &lines, &total);
    assert_int_equal(full.frames, declared);
    assert_int_equal(lines, declared);
    /* The shared first-240 file is these frames: same skeleton, same values. */
    const char *p240 = unit_shared("cmu/01_01_first240.bvh");
    if (p240) {
        read_ok(p240, &a, &first, NULL);
        assert_int_equal(first.skel.count, full.skel.count);
        assert_int_equal(first.skel.nchannels, full.skel.nchannels);
        assert_memory_equal(full.values, first.values,
                            sizeof(double) * 240 * (size_t)full.skel.nchannels);
    }

    const char *p3 = assimp_model("01_03.bvh");
    assert_non_null(p3);
    ab_clip c3;
    read_ok(p3, &a, &c3, &wl);
    assert_int_equal(wl.count, 0);
    count_frames_in_text(p3, &declared, &lines, &total);
    assert_int_equal(c3.frames, declared);

    /* Boxing_Toes declares one frame fewer than it holds: the declared count
     * is kept and the extra line draws one warning, on the last line. */
    const char *pb = assimp_model("Boxing_Toes.bvh");
    assert_non_null(pb);
    ab_clip box;
    read_ok(pb, &a, &box, &wl);
    count_frames_in_text(pb, &declared, &lines, &total);
    assert_int_equal(lines, declared + 1);
    assert_int_equal(box.frames, declared);
    assert_int_equal(box.declared_frames, declared);
    assert_int_equal(wl.count, 1);
    assert_int_equal(wl.line, total);
    assert_int_equal(wl.col, 1);
    for (int i = 0; i < box.skel.count; i++)
        if (ab_joint_has_rot(&box.skel.joints[i]))
            assert_int_equal(ab_joint_order(&box.skel.joints[i], AB_ORDER_XYZ), AB_ORDER_ZXY);
    /* The last kept frame holds the values of the last declared line. */
    size_t len;
    char *t = slurp(pb, &len);
    char *line = t;
    for (long k = 1; k < total - 1; k++)
        line = strchr(line, '\n') + 1;
    const double *v = ab_clip_frame(&box, box.frames - 1);
    char *q = line;
    for (int ch = 0; ch < box.skel.nchannels; ch++) {
        double want = strtod(q, &q);
        assert_true(v[ch] == want);
    }
    free(t);
    ab_arena_free(&a);
}

static void test_thesis_keyframes(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(dir, "thesis/animations/protagonist/keyframes/stand.bvh");
    char folder[1024];
    snprintf(folder, sizeof folder, "%s", dir);
    *strrchr(folder, '/') = '\0';
    DIR *d = opendir(folder);
    assert_non_null(d);
    int files = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        size_t n = strlen(de->d_name);
        if (n < 4 || strcmp(de->d_name + n - 4, ".bvh") != 0)
            continue;
        char path[1400];
        snprintf(path, sizeof path, "%s/%s", folder, de->d_name);
        ab_arena a;
        ab_arena_init(&a);
        ab_clip c;
        warnlog wl;
        read_ok(path, &a, &c, &wl);
        assert_int_equal(wl.count, 0);
        assert_int_equal(c.frames, 1);
        /* thesis/NOTES.md: root hip, 19 joints, 84 channels, 9 joints with 6
         * channels and 10 with 3. */
        assert_string_equal(c.skel.joints[0].name, "hip");
        assert_int_equal(ab_skel_joint_count(&c.skel), 19);
        assert_int_equal(c.skel.nchannels, 84);
        int six = 0, three = 0;
        for (int i = 0; i < c.skel.count; i++) {
            six += c.skel.joints[i].nchan == 6;
            three += c.skel.joints[i].nchan == 3;
        }
        assert_int_equal(six, 9);
        assert_int_equal(three, 10);
        ab_v3 *pos = all_positions(&c);
        for (int i = 0; i < c.skel.count; i++)
            assert_true(ab_v3_finite(pos[i]));
        free(pos);
        ab_arena_free(&a);
        files++;
    }
    closedir(d);
    assert_int_equal(files, 12);
}

/* ---- authored files ---- */

typedef struct m3 {
    double m[3][3];
} m3;

static m3 m3_axis(int axis, double deg)
{
    double c = cos(deg * AB_DEG2RAD), s = sin(deg * AB_DEG2RAD);
    m3 r = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
    int a = (axis + 1) % 3, b = (axis + 2) % 3;
    r.m[a][a] = c;
    r.m[a][b] = -s;
    r.m[b][a] = s;
    r.m[b][b] = c;
    return r;
}

static m3 m3_mul(m3 x, m3 y)
{
    m3 r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r.m[i][j] = x.m[i][0] * y.m[0][j] + x.m[i][1] * y.m[1][j] + x.m[i][2] * y.m[2][j];
    return r;
}

static ab_v3 m3_apply(m3 x, ab_v3 v)
{
    return ab_v3_make(x.m[0][0] * v.x + x.m[0][1] * v.y + x.m[0][2] * v.z,
                      x.m[1][0] * v.x + x.m[1][1] * v.y + x.m[1][2] * v.z,
                      x.m[2][0] * v.x + x.m[2][1] * v.y + x.m[2][2] * v.z);
}

/* Reference forward kinematics with rotation matrices, straight from the
 * BVH definition: position channels replace the offset, rotations multiply
 * in the order listed. Independent of the quaternion code in skel.c. */
static void reference_positions(const ab_clip *c, long f, ab_v3 *pos)
{
    int n = c->skel.count;
    m3 *world = malloc(sizeof *world * (size_t)n);
    const double *v = ab_clip_frame(c, f);
    for (int i = 0; i < n; i++) {
        const ab_joint *j = &c->skel.joints[i];
        ab_v3 t = j->offset;
        m3 r = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
        for (int k = 0; k < j->nchan; k++) {
            double x = v[j->first_chan + k];
            switch (j->chan[k]) {
            case AB_CH_XPOS:
                t.x = x;
                break;
            case AB_CH_YPOS:
                t.y = x;
                break;
            case AB_CH_ZPOS:
                t.z = x;
                break;
            default:
                r = m3_mul(r, m3_axis(j->chan[k] - AB_CH_XROT, x));
                break;
            }
        }
        if (j->parent < 0) {
            world[i] = r;
            pos[i] = t;
        } else {
            world[i] = m3_mul(world[j->parent], r);
            pos[i] = ab_v3_add(pos[j->parent], m3_apply(world[j->parent], t));
        }
    }
    free(world);
}

static void test_rotation_order_per_joint(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_ok(project_path("testdata/bvh/orders.bvh"), &a, &c, NULL);
    assert_int_equal(c.frames, 3);
    /* Each joint is named after its channel order. */
    int named = 0;
    for (int i = 0; i < c.skel.count; i++) {
        ab_order o;
        if (ab_order_parse(c.skel.joints[i].name, &o)) {
            assert_int_equal(ab_joint_order(&c.skel.joints[i], AB_ORDER_XYZ), o);
            named++;
        }
    }
    assert_int_equal(named, AB_ORDER_COUNT);
    assert_int_equal(ab_joint_order(&c.skel.joints[0], AB_ORDER_XYZ), AB_ORDER_ZXY);
    ab_v3 *got = malloc(sizeof *got * (size_t)c.skel.count);
    ab_v3 *want = malloc(sizeof *want * (size_t)c.skel.count);
    for (long f = 0; f < c.frames; f++) {
        frame_positions(&c, f, got);
        reference_positions(&c, f, want);
        for (int i = 0; i < c.skel.count; i++)
            assert_true(ab_v3_dist(got[i], want[i]) < 1e-9);
    }
    /* The rotations are not trivial: the chain tip moves between frames. */
    frame_positions(&c, 0, got);
    frame_positions(&c, 2, want);
    assert_true(ab_v3_dist(got[c.skel.count - 1], want[c.skel.count - 1]) > 1.0);
    free(got);
    free(want);
    ab_arena_free(&a);
}

static void test_zero_length_end_sites(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_ok(project_path("testdata/bvh/zero_end.bvh"), &a, &c, NULL);
    const char *ends[] = {"Spine.End", "Leg.End"};
    ab_v3 *pos = malloc(sizeof *pos * (size_t)c.skel.count);
    for (int k = 0; k < 2; k++) {
        int i = ab_skel_find(&c.skel, ends[k]);
        assert_true(i > 0);
        const ab_joint *j = &c.skel.joints[i];
        assert_int_equal(j->end_site, 1);
        assert_int_equal(j->nchan, 0);
        assert_true(j->rest_rot.w == 1 && j->rest_scale.x == 1);
        for (long f = 0; f < c.frames; f++) {
            frame_positions(&c, f, pos);
            assert_true(ab_v3_dist(pos[i], pos[j->parent]) == 0);
        }
    }
    assert_int_equal(ab_skel_joint_count(&c.skel), 3);
    free(pos);
    ab_arena_free(&a);
}

static void test_names_with_colons_and_spaces(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_ok(project_path("testdata/bvh/names.bvh"), &a, &c, NULL);
    int hips = ab_skel_find(&c.skel, "mixamorig:Hips");
    int arm = ab_skel_find(&c.skel, "mixamorig:Left Arm");
    int arm_end = ab_skel_find(&c.skel, "mixamorig:Left Arm.End");
    int leg = ab_skel_find(&c.skel, "Right  Leg"); /* inner blanks kept, outer trimmed */
    int leaf = ab_skel_find(&c.skel, "Schulter_\xc3\xbc (links)");
    assert_int_equal(hips, 0);
    assert_true(arm > 0 && arm_end > 0 && leg > 0 && leaf > 0);
    assert_int_equal(c.skel.joints[arm].parent, hips);
    assert_int_equal(c.skel.joints[arm_end].parent, arm);
    assert_int_equal(c.skel.joints[leaf].parent, leg);
    assert_int_equal(c.skel.count, 5);
    /* Frame 1: root at (1,2,3) turned 90 degrees about Z: the arm's (1,0,0)
     * offset points along +Y. */
    ab_v3 pos[5];
    frame_positions(&c, 1, pos);
    assert_true(ab_v3_dist(pos[arm], ab_v3_make(1, 3, 3)) < 1e-12);
    ab_arena_free(&a);
}

static void test_position_channels_replace_offset(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_ok(project_path("testdata/bvh/six_all.bvh"), &a, &c, NULL);
    for (int i = 0; i < c.skel.count; i++)
        assert_int_equal(c.skel.joints[i].nchan, c.skel.joints[i].end_site ? 0 : 6);
    int root = ab_skel_find(&c.skel, "Root"), child = ab_skel_find(&c.skel, "Child");
    int grand = ab_skel_find(&c.skel, "Grandchild"), end = ab_skel_find(&c.skel, "Grandchild.End");
    ab_v3 pos[4];
    /* Frame 0: the root's (1,2,3) replaces its OFFSET (100,100,100), the
     * child's (0,5,0) replaces (10,0,0), the grandchild's zero position
     * replaces (0,0,10). */
    frame_positions(&c, 0, pos);
    assert_true(ab_v3_dist(pos[root], ab_v3_make(1, 2, 3)) < 1e-12);
    assert_true(ab_v3_dist(pos[child], ab_v3_make(1, 7, 3)) < 1e-12);
    assert_true(ab_v3_dist(pos[grand], ab_v3_make(1, 7, 3)) < 1e-12);
    assert_true(ab_v3_dist(pos[end], ab_v3_make(1, 10, 3)) < 1e-12);
    /* Frame 1: root Z 90; the grandchild lists rotations before positions
     * (Z Y X then Z X Y positions = 1 2 4): translation (2,4,1) and X 90. */
    frame_positions(&c, 1, pos);
    assert_true(ab_v3_dist(pos[child], ab_v3_make(-4, 2, 3)) < 1e-12);
    assert_true(ab_v3_dist(pos[grand], ab_v3_make(-8, 4, 4)) < 1e-12);
    assert_true(ab_v3_dist(pos[end], ab_v3_make(-8, 4, 7)) < 1e-12);
    ab_arena_free(&a);
}

static void test_scientific_notation(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_ok(project_path("testdata/bvh/scientific.bvh"), &a, &c, NULL);
    assert_true(c.frame_time == 0.0083333);
    const ab_joint *j = &c.skel.joints[0];
    assert_true(j->offset.x == 1 && j->offset.y == -0.25 && j->offset.z == 30);
    assert_true(c.skel.joints[1].offset.y == 10 && c.skel.joints[1].offset.z == 5);
    const double want0[6] = {15, -0.25, 100, 0.5, -2.5, 3};
    const double want1[6] = {0.7, 0.123, 12.34567890123456789, -0.0, 6.02214076E23, 1e-300};
    for (int k = 0; k < 6; k++) {
        assert_true(ab_clip_frame(&c, 0)[k] == want0[k]);
        assert_true(ab_clip_frame(&c, 1)[k] == want1[k]);
    }
    assert_true(signbit(ab_clip_frame(&c, 1)[3]));
    ab_arena_free(&a);
}

static void test_multiple_roots(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_ok(project_path("testdata/bvh/multi_root.bvh"), &a, &c, NULL);
    int actor = ab_skel_find(&c.skel, "Actor"), prop = ab_skel_find(&c.skel, "Prop");
    assert_int_equal(c.skel.joints[actor].parent, -1);
    assert_int_equal(c.skel.joints[prop].parent, -1);
    assert_int_equal(c.skel.joints[prop].first_chan, 9);
    assert_int_equal(c.skel.nchannels, 12);
    ab_v3 pos[5];
    frame_positions(&c, 0, pos);
    assert_true(ab_v3_dist(pos[prop], ab_v3_make(10, 20, 30)) < 1e-12);
    assert_true(ab_v3_dist(pos[ab_skel_find(&c.skel, "Prop.End")], ab_v3_make(11, 20, 30)) < 1e-12);
    ab_arena_free(&a);
}

static void test_single_frame_bom_no_final_newline(void **state)
{
    (void)state;
    size_t len;
    char *raw = slurp(project_path("testdata/bvh/single_frame.bvh"), &len);
    assert_memory_equal(raw, "\xef\xbb\xbf", 3);
    assert_true(raw[len - 1] != '\n');
    free(raw);
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_ok(project_path("testdata/bvh/single_frame.bvh"), &a, &c, NULL);
    assert_int_equal(c.frames, 1);
    assert_true(c.frame_time == 0.05);
    const ab_joint *j = &c.skel.joints[0];
    assert_string_equal(j->name, "Lone");
    assert_int_equal(j->nchan, 3);
    assert_int_equal(j->chan[0], AB_CH_XPOS);
    assert_int_equal(j->chan[1], AB_CH_YPOS);
    assert_int_equal(j->chan[2], AB_CH_ZPOS);
    assert_true(j->offset.x == 0.5 && j->offset.y == 1.5 && j->offset.z == 2.5);
    assert_true(c.values[0] == 7.25 && c.values[1] == -8.5 && c.values[2] == 9);
    ab_arena_free(&a);
}

static void test_blank_lines_and_spacing(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    warnlog wl;
    read_ok(project_path("testdata/bvh/layout.bvh"), &a, &c, &wl);
    assert_int_equal(wl.count, 0);
    assert_int_equal(c.frames, 3);
    assert_int_equal(c.skel.nchannels, 3);
    for (int f = 0; f < 3; f++)
        assert_true(ab_clip_frame(&c, f)[0] == 10.0 * (f + 1));
    ab_arena_free(&a);
}

static void assert_same_clip(const ab_clip *x, const ab_clip *y)
{
    assert_int_equal(x->skel.count, y->skel.count);
    assert_int_equal(x->skel.nchannels, y->skel.nchannels);
    assert_int_equal(x->frames, y->frames);
    assert_true(x->frame_time == y->frame_time);
    for (int i = 0; i < x->skel.count; i++) {
        const ab_joint *a = &x->skel.joints[i], *b = &y->skel.joints[i];
        assert_string_equal(a->name, b->name);
        assert_int_equal(a->parent, b->parent);
        assert_int_equal(a->nchan, b->nchan);
        assert_memory_equal(a->chan, b->chan, a->nchan);
        assert_memory_equal(&a->offset, &b->offset, sizeof a->offset);
    }
    assert_memory_equal(x->values, y->values,
                        sizeof(double) * (size_t)x->frames * (size_t)x->skel.nchannels);
}

static void test_line_endings(void **state)
{
    (void)state;
    size_t lf_len, crlf_len;
    char *lf = slurp(project_path("testdata/bvh/zero_end.bvh"), &lf_len);
    char *crlf = slurp(project_path("testdata/bvh/crlf.bvh"), &crlf_len);
    /* crlf.bvh is zero_end.bvh with CRLF line ends (and nothing else). */
    assert_non_null(strstr(crlf, "\r\n"));
    size_t n = 0;
    char *stripped = malloc(crlf_len + 1);
    for (size_t i = 0; i < crlf_len; i++)
        if (crlf[i] != '\r')
            stripped[n++] = crlf[i];
    assert_int_equal(n, lf_len);
    assert_memory_equal(stripped, lf, n);
    /* Old Mac files end lines with a lone CR. */
    char *cr = malloc(lf_len + 1);
    for (size_t i = 0; i < lf_len; i++)
        cr[i] = lf[i] == '\n' ? '\r' : lf[i];
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c_lf, c_crlf, c_cr;
    read_bytes_ok(lf, lf_len, &a, &c_lf);
    read_bytes_ok(crlf, crlf_len, &a, &c_crlf);
    read_bytes_ok(cr, lf_len, &a, &c_cr);
    assert_same_clip(&c_lf, &c_crlf);
    assert_same_clip(&c_lf, &c_cr);
    /* Lines are still counted with lone CRs: the first frame line is 28. */
    char *bad = malloc(lf_len + 8);
    memcpy(bad, cr, lf_len);
    char *frame0 = strstr(bad, "Frame Time: 0.04\r") + strlen("Frame Time: 0.04\r");
    frame0[0] = 'x';
    ab_err e = {0};
    assert_false(ab_bvh_read(bad, lf_len, "cr", &a, &c_cr, &e));
    assert_int_equal(e.code, AB_E_NUMBER);
    assert_int_equal(e.line, 28);
    assert_int_equal(e.col, 1);
    free(bad);
    free(cr);
    free(stripped);
    free(lf);
    free(crlf);
    ab_arena_free(&a);
}

/* Many frames, generated: values come back exactly as strtod reads them. */
static void test_many_frames(void **state)
{
    (void)state;
    const long frames = 100000;
    sbuf s = {0};
    sb_add(&s,
           "HIERARCHY\nROOT R\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition "
           "Zposition Zrotation Yrotation Xrotation\n\tJOINT C\n\t{\n\t\tOFFSET 0 1 0\n"
           "\t\tCHANNELS 3 Zrotation Yrotation Xrotation\n\t}\n}\nMOTION\nFrames: %ld\n"
           "Frame Time: 0.008333\n",
           frames);
    double *want = malloc(sizeof *want * (size_t)frames * 9);
    uint64_t rng = 42;
    for (long f = 0; f < frames; f++) {
        for (int k = 0; k < 9; k++) {
            char num[64];
            snprintf(num, sizeof num, "%.6f", unit_rng_uniform(&rng, -400, 400));
            want[f * 9 + k] = strtod(num, NULL);
            sb_add(&s, k ? " %s" : "%s", num);
        }
        sb_add(&s, "\n");
    }
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_bytes_ok(s.p, s.n, &a, &c);
    assert_int_equal(c.frames, frames);
    assert_memory_equal(c.values, want, sizeof *want * (size_t)frames * 9);
    /* Honest header: the frame storage was allocated once, about the size of
     * the values (the arena holds little else). */
    assert_true(a.allocated < sizeof *want * (size_t)frames * 9 + (1u << 20));
    ab_arena_free(&a);
    free(want);
    free(s.p);
}

/* A first line much longer than the rest makes the first guess at the
 * frame count too small: storage grows and every frame still arrives. */
static void test_storage_grows(void **state)
{
    (void)state;
    const long frames = 5000;
    sbuf s = {0};
    sb_add(&s,
           "HIERARCHY\nROOT R\n{\n\tOFFSET 0 0 0\n\tCHANNELS 2 Xposition Yposition\n"
           "\tEnd Site\n\t{\n\t\tOFFSET 0 1 0\n\t}\n}\nMOTION\nFrames: %ld\n"
           "Frame Time: 1\n",
           frames);
    sb_add(&s, "1.000000000000000000000000000000000000000000000000000000000000000000000000 "
               "2.000000000000000000000000000000000000000000000000000000000000000000000000\n");
    for (long f = 1; f < frames; f++)
        sb_add(&s, "%ld %ld\n", f % 10, (f * 7) % 10);
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_bytes_ok(s.p, s.n, &a, &c);
    assert_int_equal(c.frames, frames);
    assert_true(c.values[0] == 1 && c.values[1] == 2);
    for (long f = 1; f < frames; f++) {
        assert_true(ab_clip_frame(&c, f)[0] == (double)(f % 10));
        assert_true(ab_clip_frame(&c, f)[1] == (double)((f * 7) % 10));
    }
    ab_arena_free(&a);
    free(s.p);
}

/* Joints without End Sites, CHANNELS 0, and a nchannels-0 skeleton. */
static void test_no_channel_skeleton(void **state)
{
    (void)state;
    const char *txt = "HIERARCHY\nROOT R\n{\n\tOFFSET 1 2 3\n\tCHANNELS 0\n}\nMOTION\n"
                      "Frames: 4\nFrame Time: 0.5\n";
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    read_bytes_ok(txt, strlen(txt), &a, &c);
    assert_int_equal(c.frames, 4);
    assert_int_equal(c.skel.nchannels, 0);
    ab_arena_free(&a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cmu_matches_blender),
        cmocka_unit_test(test_blender_exported_match_source),
        cmocka_unit_test(test_assimp_models),
        cmocka_unit_test(test_thesis_keyframes),
        cmocka_unit_test(test_rotation_order_per_joint),
        cmocka_unit_test(test_zero_length_end_sites),
        cmocka_unit_test(test_names_with_colons_and_spaces),
        cmocka_unit_test(test_position_channels_replace_offset),
        cmocka_unit_test(test_scientific_notation),
        cmocka_unit_test(test_multiple_roots),
        cmocka_unit_test(test_single_frame_bom_no_final_newline),
        cmocka_unit_test(test_blank_lines_and_spacing),
        cmocka_unit_test(test_line_endings),
        cmocka_unit_test(test_many_frames),
        cmocka_unit_test(test_storage_grows),
        cmocka_unit_test(test_no_channel_skeleton),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
