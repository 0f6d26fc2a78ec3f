/* The character configuration: every error with its code and line:col
 * (files under testdata/config), the readers' values and defaults, pose
 * mapping onto one rest skeleton, the reference protagonist, the embedded
 * default character, masks, allocation failures; which character a scene
 * with errors still names. */
#include "tests/unit/unit.h"

#include <limits.h>
#include <unistd.h>

#include "config/config.h"
#include "config/scenefile.h"
#include "core/io.h"

static const char *root_path(const char *rel)
{
    static char buf[4][1024];
    static int slot;
    const char *root = getenv("AB_ROOT");
    char *b = buf[slot++ & 3];
    snprintf(b, sizeof buf[0], "%s/%s", root ? root : ".", rel);
    return b;
}

typedef struct expect {
    const char *file;
    ab_errcode code;
    int line, col;
} expect;

static void check_diag(const char *what, const ab_err *err, const expect *x)
{
    if (err->code != x->code || err->line != x->line || err->col != x->col)
        fail_msg("%s: got %s at %d:%d (%s), expected %s at %d:%d", what,
                 ab_err_code_name(err->code), err->line, err->col, err->msg,
                 ab_err_code_name(x->code), x->line, x->col);
}

typedef struct seen_errors {
    int n;
    char where[8][AB_ERR_PATH_MAX + 32];
} seen_errors;

static void collect_error(void *user, const ab_err *e)
{
    seen_errors *s = user;
    if (s->n < 8) {
        const char *base = strrchr(e->path, '/');
        snprintf(s->where[s->n], sizeof s->where[0], "%s:%d:%d", base ? base + 1 : e->path, e->line,
                 e->col);
    }
    s->n++;
}

/* Loads a character that must load (dir NULL: the embedded one) into a
 * fresh arena, which the caller frees; err may carry a warning sink. */
static void must_load(const char *dir, const ab_char_opts *o, ab_arena *a, ab_character *ch,
                      ab_err *err)
{
    ab_arena_init(a);
    if (!ab_character_load(dir, o, a, ch, err))
        fail_msg("%s:%d:%d: %s", err->path, err->line, err->col, err->msg);
}

/* Loads a character that must not load: err gets the first error, the
 * result every one (through o's on_error). */
static seen_errors must_fail(const char *dir, ab_char_opts o, ab_err *err)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_character ch;
    memset(err, 0, sizeof *err);
    seen_errors seen = {0};
    o.on_error = collect_error;
    o.user = &seen;
    assert_false(ab_character_load(dir, &o, &a, &ch, err));
    ab_arena_free(&a);
    return seen;
}

static void test_actions_errors(void **state)
{
    (void)state;
    static const expect cases[] = {
        {"malformed.cfg", AB_E_SYNTAX, 4, 2},
        {"unknown_element.cfg", AB_E_UNKNOWN, 5, 2},
        {"unknown_attribute.cfg", AB_E_UNKNOWN, 2, 19},
        {"number_abc.cfg", AB_E_NUMBER, 3, 29},
        {"number_huge.cfg", AB_E_RANGE, 2, 19},
        {"time_negative.cfg", AB_E_RANGE, 2, 29},
        {"duplicate_action.cfg", AB_E_DUPLICATE, 8, 3},
        {"empty_action.cfg", AB_E_SYNTAX, 5, 2},
        {"bad_bool.cfg", AB_E_SYNTAX, 2, 19},
        {"bad_interpolation.cfg", AB_E_UNKNOWN, 3, 29},
        {"bad_spring.cfg", AB_E_RANGE, 4, 29},
        {"missing_path.cfg", AB_E_SYNTAX, 3, 3},
        {"duplicate_attribute.cfg", AB_E_DUPLICATE, 3, 40},
        {"wrong_root.cfg", AB_E_UNKNOWN, 2, 1},
        {"text_inside.cfg", AB_E_SYNTAX, 4, 3},
        {"doctype.cfg", AB_E_UNSUPPORTED, 2, 1},
        {"clip_and_keys.cfg", AB_E_SYNTAX, 3, 3},
        {"no_actions.cfg", AB_E_SYNTAX, 1, 1},
        {"duplicate_standalone.cfg", AB_E_DUPLICATE, 3, 2},
        {"empty_path.cfg", AB_E_SYNTAX, 3, 13},
        {"nested_keyframe.cfg", AB_E_UNKNOWN, 3, 29},
        {"crlf_number.cfg", AB_E_NUMBER, 3, 29},
        {"bom_range.cfg", AB_E_RANGE, 2, 20},
        {"many_errors.cfg", AB_E_SYNTAX, 2, 19},
        {"raw_lt.cfg", AB_E_SYNTAX, 5, 17},
        {"bad_char_ref.cfg", AB_E_SYNTAX, 3, 35},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char rel[256];
        snprintf(rel, sizeof rel, "testdata/config/actions/%s", cases[i].file);
        const char *path = root_path(rel);
        char *bytes;
        size_t len;
        ab_err err;
        memset(&err, 0, sizeof err);
        if (!ab_file_read(path, AB_IO_MAX_FILE, &bytes, &len, &err))
            fail_msg("%s: %s", path, err.msg);
        ab_arena a;
        ab_arena_init(&a);
        ab_actions_cfg cfg;
        ab_diag d = {&err, NULL, NULL, 0};
        assert_false(ab_actions_cfg_read(bytes, len, path, &a, &cfg, &d));
        check_diag(cases[i].file, &err, &cases[i]);
        assert_string_equal(err.path, path);
        if (strcmp(cases[i].file, "many_errors.cfg") == 0)
            assert_int_equal(d.errors, 3); /* every problem, not just the first */
        else
            assert_int_equal(d.errors, 1);
        ab_mem_free(bytes);
        ab_arena_free(&a);
    }
}

static void test_bones_errors(void **state)
{
    (void)state;
    static const expect cases[] = {
        {"duplicate_bone.cfg", AB_E_DUPLICATE, 4, 8},
        {"duplicate_alias.cfg", AB_E_DUPLICATE, 3, 23},
        {"missing_alias.cfg", AB_E_SYNTAX, 3, 2},
        {"unknown_element.cfg", AB_E_UNKNOWN, 3, 2},
        {"undefined_entity.cfg", AB_E_SYNTAX, 3, 33},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char rel[256];
        snprintf(rel, sizeof rel, "testdata/config/bones/%s", cases[i].file);
        const char *path = root_path(rel);
        char *bytes;
        size_t len;
        ab_err err;
        memset(&err, 0, sizeof err);
        assert_true(ab_file_read(path, AB_IO_MAX_FILE, &bytes, &len, &err));
        ab_arena a;
        ab_arena_init(&a);
        ab_bones_cfg cfg;
        ab_diag d = {&err, NULL, NULL, 0};
        assert_false(ab_bones_cfg_read(bytes, len, path, &a, &cfg, &d));
        check_diag(cases[i].file, &err, &cases[i]);
        ab_mem_free(bytes);
        ab_arena_free(&a);
    }
}

/* Loader errors: each folder under testdata/config/chars. The path the
 * error names ends with `file`. */
static void test_character_errors(void **state)
{
    (void)state;
    static const struct {
        const char *dir, *file;
        ab_errcode code;
        int line, col;
    } cases[] = {
        {"missing_file", "actions.cfg", AB_E_IO, 4, 13},
        {"missing_skeleton", "actions.cfg", AB_E_IO, 1, 19},
        {"mismatch_names", "actions.cfg", AB_E_MISMATCH, 6, 24},
        {"mismatch_structure", "actions.cfg", AB_E_MISMATCH, 3, 12},
        {"unknown_bone", "bones.cfg", AB_E_UNKNOWN, 3, 8},
        {"unknown_default", "actions.cfg", AB_E_UNKNOWN, 1, 19},
        {"clip_without_model", "actions.cfg", AB_E_UNKNOWN, 5, 22},
        {"no_bones", "bones.cfg", AB_E_IO, 0, 0},
        /* An error inside a pose file is located in that file. */
        {"broken_pose", "broken.bvh", AB_E_NUMBER, 12, 20},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char rel[256];
        snprintf(rel, sizeof rel, "testdata/config/chars/%s", cases[i].dir);
        ab_err err;
        must_fail(root_path(rel), (ab_char_opts){0}, &err);
        expect x = {cases[i].dir, cases[i].code, cases[i].line, cases[i].col};
        check_diag(cases[i].dir, &err, &x);
        size_t pl = strlen(err.path), fl = strlen(cases[i].file);
        if (pl < fl || strcmp(err.path + pl - fl, cases[i].file) != 0)
            fail_msg("%s: error names %s, expected ...%s", cases[i].dir, err.path, cases[i].file);
    }
}

/* An error in each of four files (bones.cfg, actions.cfg, a pose file, a
 * pose that does not match): every one is reported, in the order the
 * loader meets them. */
static void test_errors_in_every_file(void **state)
{
    (void)state;
    ab_err err;
    seen_errors seen =
        must_fail(root_path("testdata/config/chars/many_files"), (ab_char_opts){0}, &err);
    static const char *const want[] = {
        "bones.cfg:2:32",   /* an unknown attribute */
        "actions.cfg:3:23", /* a bad boolean */
        "bones.cfg:3:8",    /* a bone the rest skeleton lacks */
        "broken.bvh:12:20", /* inside a pose file */
        "actions.cfg:8:13", /* a pose that does not match */
    };
    assert_int_equal(seen.n, 5);
    for (int i = 0; i < 5; i++)
        assert_string_equal(seen.where[i], want[i]);
    /* err keeps the first */
    assert_int_equal(err.line, 2);
    assert_int_equal(err.col, 32);
}

/* Writes text to the file dir/name. */
static void write_in(const char *dir, const char *name, const char *text)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* What depends on an element with an error is not checked, so nothing is
 * reported twice or in its wake. */
static void test_no_errors_in_the_wake(void **state)
{
    (void)state;
    static const struct {
        const char *bones, *actions;
        int errors;
    } cases[] = {
        /* the skeleton file is broken: it is reported once although a
         * keyframe names it too; the bone is not checked without a rest
         * skeleton, the other keyframe is read for its own errors */
        {"<Bones><Bone name='nope' alias='X'/></Bones>",
         "<Animation_config skeleton='broken.bvh'><Action name='a'>"
         "<Keyframe path='broken.bvh'/><Keyframe path='rest.bvh'/></Action></Animation_config>",
         1},
        /* <Bones> has an error: whether it names a model is unknown, so no
         * pose is matched against a rest skeleton (renamed.bvh would not) */
        {"<Bones modle='x.fbx'/>",
         "<Animation_config><Action name='a'><Keyframe path='rest.bvh'/>"
         "<Keyframe path='renamed.bvh'/></Action></Animation_config>",
         1},
        /* likewise skeleton= when the root of actions.cfg has an error */
        {"<Bones/>",
         "<Animation_config skeleton='rest.bvh' bogus='1'><Action name='a'>"
         "<Keyframe path='renamed.bvh'/><Keyframe path='rest.bvh'/></Action>"
         "</Animation_config>",
         1},
        /* the action default= names has an error: default= is not checked */
        {"<Bones/>",
         "<Animation_config default='b'><Action name='a'><Keyframe path='rest.bvh'/></Action>"
         "<Action name='b' cancelable='maybe'><Keyframe path='rest.bvh'/></Action>"
         "</Animation_config>",
         1},
        /* ... but it is when only a pose file has one */
        {"<Bones/>",
         "<Animation_config default='c'><Action name='a'><Keyframe path='rest.bvh'/></Action>"
         "<Action name='b'><Keyframe path='broken.bvh'/></Action></Animation_config>",
         2},
        /* the only keyframe has an error: no "no pose file" error follows */
        {"<Bones/>",
         "<Animation_config><Action name='a'><Keyframe path='rest.bvh' time='x'/></Action>"
         "</Animation_config>",
         1},
    };
    /* A folder whose keyframes/ is good's (pose paths are relative to it). */
    char dir[] = "/tmp/ab-test-config.XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256], src[2 * PATH_MAX + 2], cwd[PATH_MAX];
    const char *good = root_path("testdata/config/good/keyframes");
    assert_non_null(getcwd(cwd, sizeof cwd));
    snprintf(src, sizeof src, "%s%s%s", good[0] == '/' ? "" : cwd, good[0] == '/' ? "" : "/",
             good);
    snprintf(path, sizeof path, "%s/keyframes", dir);
    assert_int_equal(symlink(src, path), 0);
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        write_in(dir, "bones.cfg", cases[i].bones);
        write_in(dir, "actions.cfg", cases[i].actions);
        ab_err err;
        seen_errors seen = must_fail(dir, (ab_char_opts){0}, &err);
        if (seen.n != cases[i].errors)
            fail_msg("case %zu: %d errors, expected %d (first %s: %s)", i, seen.n, cases[i].errors,
                     seen.where[0], err.msg);
    }
    static const char *const made[] = {"keyframes", "bones.cfg", "actions.cfg"};
    for (size_t i = 0; i < sizeof made / sizeof made[0]; i++) {
        snprintf(path, sizeof path, "%s/%s", dir, made[i]);
        unlink(path);
    }
    rmdir(dir);
}

static void count_warning(void *user, const char *path, int line, int col, const char *msg)
{
    (void)msg;
    int *n = user;
    n[0]++;
    n[1] = line;
    n[2] = col;
    assert_non_null(strstr(path, "actions.cfg"));
}

static void test_good_character(void **state)
{
    (void)state;
    ab_arena a;
    ab_character ch;
    int warned[3] = {0, 0, 0};
    ab_err err = {.warn = count_warning, .warn_user = warned};
    ab_char_opts o = {.flags = AB_CHAR_WARN_OFFSETS};
    must_load(root_path("testdata/config/good"), &o, &a, &ch, &err);
    /* skeleton= picks the rest skeleton; names matched case-insensitively. */
    assert_string_equal(ch.rest_how, "skeleton=");
    assert_non_null(strstr(ch.rest_source, "rest.bvh"));
    assert_int_equal(ch.rest.count, 6);
    /* The one OFFSET difference (offsets.bvh, spine 0.5 -> 0.6) warns at the
     * keyframe naming it. */
    assert_int_equal(warned[0], 1);
    assert_int_equal(warned[1], 15);
    assert_int_equal(warned[2], 13);
    /* Aliases; head has none: dynamic. */
    int hips = ab_skel_find(&ch.rest, "hips"), spine = ab_skel_find(&ch.rest, "spine");
    int head = ab_skel_find(&ch.rest, "head"), arm = ab_skel_find(&ch.rest, "arm");
    assert_int_equal(ab_character_find_alias(&ch, "HIP"), hips);
    assert_int_equal(ab_character_find_alias(&ch, "R_HAND"), arm);
    assert_int_equal(ab_character_find_alias(&ch, "hip"), -1);
    int dyn[8];
    assert_int_equal(ab_character_dynamic(&ch, dyn, 8), 1);
    assert_int_equal(dyn[0], head);
    /* Standalone keyframes: named after the file unless name= is given. */
    assert_int_equal(ch.nposes, 2);
    int bend = ab_character_find_pose(&ch, "bend");
    assert_int_equal(ab_character_find_pose(&ch, "neutral"), 1);
    assert_int_equal(bend, 0);
    assert_near(ch.poses[bend].time, 0.5, 0);
    assert_int_equal(ch.poses[bend].ease.kind, AB_EASE_COSINE);
    assert_near(ch.poses[1].time, 1.0, 0); /* default time */
    assert_int_equal(ch.poses[1].ease.kind, AB_EASE_LINEAR);
    /* The mapped bend pose: the root's translation from the file, every
     * other translation from the rest skeleton, rotations from the file
     * (ZXY channels: Z 0, X 0, Y 90 on the hips). */
    const ab_xform *p = ch.poses[bend].pose;
    assert_near(p[hips].t.x, 0.5, 1e-15);
    assert_near(p[hips].t.y, 0.9, 1e-15);
    assert_near(p[hips].t.z, 0.1, 1e-15);
    ab_quat ry = ab_quat_axis_angle(ab_v3_make(0, 1, 0), AB_PI / 2);
    assert_near(fabs(ab_quat_dot(p[hips].r, ry)), 1.0, 1e-14);
    ab_quat rz = ab_quat_axis_angle(ab_v3_make(0, 0, 1), 10 * AB_DEG2RAD);
    assert_near(fabs(ab_quat_dot(p[spine].r, rz)), 1.0, 1e-14);
    assert_near(p[spine].t.y, 0.5, 0);
    /* offsets.bvh's spine OFFSET (0.6) is replaced by the rest's (0.5). */
    int lean = ab_character_find_action(&ch, "lean");
    assert_true(lean >= 0);
    assert_near(ch.actions[lean].act.keys[0].pose[spine].t.y, 0.5, 0);
    /* Actions and defaults. */
    assert_int_equal(ch.nactions, 4);
    const ab_action *ab = &ch.actions[ab_character_find_action(&ch, "bend")].act;
    assert_true(ab->cancelable);
    assert_near(ab->blend_in, 0.25, 0);
    assert_int_equal(ab->blend_ease.kind, AB_EASE_SPRING);
    assert_near(ab->blend_ease.decay, 0.5, 0);
    assert_near(ab->blend_ease.frequency, 6, 0);
    assert_int_equal(ab->nkeys, 2);
    assert_int_equal(ab->keys[0].ease.kind, AB_EASE_SPRING); /* inherited */
    assert_near(ab->keys[0].ease.decay, 0.5, 0);
    assert_int_equal(ab->keys[1].ease.kind, AB_EASE_LINEAR);
    assert_near(ab->keys[1].time, 0.0, 0);
    const ab_action *idle = ab_character_fallback(&ch);
    assert_string_equal(idle->name, "idle"); /* default= */
    assert_false(idle->cancelable);          /* cancelable defaults to false */
    assert_near(idle->blend_in, 0.3, 0);     /* interpolation_duration 0.3 */
    assert_near(idle->keys[0].time, 1.0, 0); /* time 1.0 */
    assert_int_equal(idle->blend_ease.kind, AB_EASE_COSINE);
    /* path=: every frame of the clip, at its frame time, linearly; the
     * last blends into what follows over the interpolation_duration, eased
     * as the blend in (over its frame time it snapped). */
    const ab_char_action *swing = &ch.actions[ab_character_find_action(&ch, "swing")];
    assert_int_equal(swing->act.nkeys, 3);
    assert_true(swing->file >= 0);
    for (int k = 0; k < 2; k++) {
        assert_near(swing->act.keys[k].time, 0.1, 1e-15);
        assert_int_equal(swing->act.keys[k].ease.kind, AB_EASE_LINEAR);
    }
    assert_near(swing->act.keys[2].time, 0.3, 1e-15);
    assert_int_equal(swing->act.keys[2].ease.kind, AB_EASE_COSINE);
    ab_quat rz45 = ab_quat_axis_angle(ab_v3_make(0, 0, 1), 45 * AB_DEG2RAD);
    assert_near(fabs(ab_quat_dot(swing->act.keys[1].pose[spine].r, rz45)), 1.0, 1e-14);
    /* Every pose file once, however often it is named. */
    assert_int_equal(ch.nfiles, 4);

    /* Masks by alias. */
    double mask[6];
    assert_true(ab_character_mask(&ch, "HIP,R_HAND", mask, &err));
    for (int j = 0; j < ch.rest.count; j++)
        assert_true(mask[j] == (j == hips || j == arm ? 1.0 : 0.0));
    ab_err e2;
    memset(&e2, 0, sizeof e2);
    assert_false(ab_character_mask(&ch, "HIP,NOPE", mask, &e2));
    assert_int_equal(e2.code, AB_E_UNKNOWN);
    memset(&e2, 0, sizeof e2);
    assert_false(ab_character_mask(&ch, "HIP,,R_HAND", mask, &e2));
    assert_int_equal(e2.code, AB_E_SYNTAX);
    ab_arena_free(&a);
}

/* err is an input/output error at path:line:col whose message has `says`. */
static void check_io_at(const ab_err *err, const char *path, int line, int col, const char *says)
{
    if (err->code != AB_E_IO || strcmp(err->path, path) != 0 || err->line != line ||
        err->col != col || !strstr(err->msg, says))
        fail_msg("got %s at %s:%d:%d (%s), expected IO at %s:%d:%d saying %s",
                 ab_err_code_name(err->code), err->path, err->line, err->col, err->msg, path, line,
                 col, says);
}

/* A folder or model that a file names (a scene) and that is missing is an
 * error at that file's attribute. */
static void test_missing_named_at(void **state)
{
    (void)state;
    ab_err err;
    ab_char_opts o = {.dir_at = {"scene.xml", 3, 13}};
    must_fail("/nonexistent/hero", o, &err);
    check_io_at(&err, "scene.xml", 3, 13, "/nonexistent/hero");
    o.model = "/nonexistent/hero.fbx";
    o.model_at = (ab_char_where){"scene.xml", 3, 40};
    must_fail(root_path("testdata/config/good"), o, &err);
    check_io_at(&err, "scene.xml", 3, 40, "/nonexistent/hero.fbx");
    /* named nowhere (the command line): the folder itself is the path */
    must_fail("/nonexistent/hero", (ab_char_opts){0}, &err);
    check_io_at(&err, "/nonexistent/hero", 0, 0, "no such directory");
}

/* After a scene read, character_unknown says whether <Character> was read
 * without an error, so the character can be checked beside the scene's other
 * errors; one with an error, or none, or two, name no character. */
static void test_scene_character_known(void **state)
{
    (void)state;
    static const struct {
        const char *xml;
        int errors;
        bool unknown;
    } cases[] = {
        {"<Scene><Character config='hero'/></Scene>", 0, false},
        {"<Scene><Character config='hero'/><Static><Box position='0 0 0' size='1 1'/></Static>"
         "<Script><Wait seconds='-1'/></Script></Scene>",
         2, false},
        {"<Scene><Character config='hero' heading='north'/></Scene>", 1, true},
        {"<Scene><Character config='hero' position='1 2'/></Scene>", 1, true},
        {"<Scene><Character config='hero'><Box/></Character></Scene>", 1, true},
        {"<Scene><Character/><Character config='hero'/></Scene>", 1, true},
        {"<Scene><Static/></Scene>", 1, true},
        {"<Scene><Character config='hero'/>", 1, true},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        ab_arena a;
        ab_arena_init(&a);
        ab_err err;
        memset(&err, 0, sizeof err);
        ab_diag d = {&err, NULL, NULL, 0};
        ab_scene sc;
        bool ok = ab_scene_read(cases[i].xml, strlen(cases[i].xml), "scene.xml", NULL, &a, &sc, &d);
        if (ok != (cases[i].errors == 0) || d.errors != cases[i].errors ||
            sc.character_unknown != cases[i].unknown)
            fail_msg("%s: %d errors (%s), character %s", cases[i].xml, d.errors, err.msg,
                     sc.character_unknown ? "unknown" : "known");
        if (!sc.character_unknown)
            assert_string_equal(sc.character, "hero");
        ab_arena_free(&a);
    }
}

/* The OFFSET differences a pose file has: joints, End Sites, the largest
 * and where it is. */
static void check_offset_diffs(const ab_char_file *f, int joints, int end_sites, double largest,
                               const char *at, bool at_end_site)
{
    if (f->offset_diffs != joints || f->end_site_diffs != end_sites ||
        !(fabs(f->max_offset_diff - largest) <= 1e-12) || strcmp(f->max_offset_joint, at) != 0 ||
        f->max_at_end_site != at_end_site)
        fail_msg("%s: %d joints, %d End Sites, largest %.15g at %s%s", f->path, f->offset_diffs,
                 f->end_site_diffs, f->max_offset_diff, f->max_offset_joint,
                 f->max_at_end_site ? "'s End Site" : "");
}

/* OFFSET differences at End Sites are counted apart from the joints'. */
static void test_end_site_offsets(void **state)
{
    (void)state;
    ab_arena a;
    ab_character ch;
    ab_err err = {0};
    must_load(root_path("testdata/config/end_sites"), NULL, &a, &ch, &err);
    assert_int_equal(ch.nfiles, 3);
    const ab_char_file *end_only = &ch.files[0], *both = &ch.files[1], *rest = &ch.files[2];
    /* head's End Site, 0.2 -> 0.25: no joint differs */
    check_offset_diffs(end_only, 0, 1, 0.05, "head", true);
    /* spine 0.5 -> 0.6 and arm's End Site 0.4 -> 0.7, the larger */
    check_offset_diffs(both, 1, 1, 0.3, "arm", true);
    assert_int_equal(rest->offset_diffs + rest->end_site_diffs, 0);
    char what[64], where[128];
    ab_char_file_offset_words(end_only, what, sizeof what, where, sizeof where);
    assert_string_equal(what, "the OFFSET of 1 End Site differs");
    assert_string_equal(where, "the End Site of 'head'");
    ab_char_file_offset_words(both, what, sizeof what, where, sizeof where);
    assert_string_equal(what, "the OFFSETs of 1 joint and 1 End Site differ");
    ab_arena_free(&a);
}

static void test_skeleton_option_overrides(void **state)
{
    (void)state;
    ab_arena a;
    ab_character ch;
    ab_err err = {0};
    ab_char_opts o = {.skeleton = root_path("testdata/config/good/keyframes/offsets.bvh")};
    must_load(root_path("testdata/config/good"), &o, &a, &ch, &err);
    assert_string_equal(ch.rest_how, "--skeleton");
    int spine = ab_skel_find(&ch.rest, "spine");
    /* Now every pose uses offsets.bvh's spine OFFSET. */
    assert_near(ch.poses[0].pose[spine].t.y, 0.6, 0);
    ab_arena_free(&a);
}

static void test_errors_reported_as_found(void **state)
{
    (void)state;
    /* The sink sees each error; err keeps the first. */
    const char *text = "<Animation_config>\n"
                       "  <Action name=\"a\" cancelable=\"maybe\"><Keyframe path=\"x\" time=\"q\"/>"
                       "</Action>\n"
                       "  <Oops/>\n"
                       "</Animation_config>\n";
    ab_arena a;
    ab_arena_init(&a);
    ab_actions_cfg cfg;
    ab_err err;
    memset(&err, 0, sizeof err);
    ab_diag d = {&err, NULL, NULL, 0};
    assert_false(ab_actions_cfg_read(text, strlen(text), "mem.cfg", &a, &cfg, &d));
    assert_int_equal(d.errors, 3);
    assert_int_equal(err.code, AB_E_SYNTAX);
    assert_int_equal(err.line, 2);
    assert_int_equal(err.col, 20);
    ab_arena_free(&a);
}

static void test_protagonist(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(dir, "thesis/animations/protagonist/actions.cfg");
    char path[1024];
    snprintf(path, sizeof path, "%s", dir);
    *strrchr(path, '/') = '\0';
    ab_arena a;
    ab_character ch;
    ab_err err = {0};
    ab_char_opts o = {.flags = AB_CHAR_WARN_OFFSETS};
    must_load(path, &o, &a, &ch, &err);
    assert_string_equal(ch.rest_how, "first keyframe");
    assert_non_null(strstr(ch.rest_source, "walk_slowest_right.bvh"));
    assert_int_equal(ab_skel_joint_count(&ch.rest), 19);
    /* 19 aliases, no dynamic bone without the model. */
    assert_int_equal(ab_character_dynamic(&ch, NULL, 0), 0);
    assert_true(ab_character_find_alias(&ch, "R_HAND") >= 0);
    /* The six standalone keyframes, named after their files. */
    static const char *const standalone[] = {"walk_slowest_right", "walk_slowest_left",
                                             "run_fastest_right", "run_fastest_left",
                                             "fall_absorption_lowest",
                                             "fall_absorption_highest"};
    assert_int_equal(ch.nposes, 6);
    for (int i = 0; i < 6; i++)
        assert_string_equal(ch.poses[i].name, standalone[i]);
    /* Actions with the reference's settings. */
    assert_int_equal(ch.nactions, 6);
    const ab_action *jump = &ch.actions[ab_character_find_action(&ch, "jump")].act;
    assert_false(jump->cancelable);
    assert_near(jump->blend_in, 0.05, 0);
    assert_int_equal(jump->nkeys, 2);
    const ab_action *stand = ab_character_fallback(&ch);
    assert_string_equal(stand->name, "stand"); /* the first action */
    assert_near(stand->blend_in, 0.3, 0);      /* the default */
    /* OFFSET differences: walk_right and walk_left only, one warning each. */
    int diffs = 0;
    for (int i = 0; i < ch.nfiles; i++) {
        const char *base = strrchr(ch.files[i].path, '/') + 1;
        bool walk = strcmp(base, "walk_right.bvh") == 0 || strcmp(base, "walk_left.bvh") == 0;
        assert_true(walk == (ch.files[i].offset_diffs > 0));
        diffs += ch.files[i].offset_diffs > 0;
    }
    assert_int_equal(diffs, 2);
    assert_int_equal(err.warnings, 2);
    /* The stand pose's hip stands where stand.bvh puts it. */
    int hip = ab_skel_find(&ch.rest, "hip");
    const ab_xform *sp = stand->keys[0].pose;
    assert_near(sp[hip].t.x, -0.864981, 1e-12);
    assert_near(sp[hip].t.y, 4.043977, 1e-12);
    assert_near(sp[hip].t.z, 28.938713, 1e-12);
    /* Crouch and fall_absorption_lowest are the same file content. */
    int low = ab_character_find_pose(&ch, "fall_absorption_lowest");
    const ab_action *crouch = &ch.actions[ab_character_find_action(&ch, "crouch")].act;
    assert_memory_equal(ch.poses[low].pose, crouch->keys[0].pose,
                        sizeof(ab_xform) * (size_t)ch.rest.count);
    ab_arena_free(&a);
}

static void test_protagonist_with_model(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(cfg, "thesis/animations/protagonist/actions.cfg");
    UNIT_SHARED_OR_SKIP(model, "thesis/models/protagonist.fbx");
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", cfg);
    *strrchr(dir, '/') = '\0';
    ab_arena a;
    ab_character ch;
    ab_err err = {0};
    ab_char_opts o = {.model = model};
    must_load(dir, &o, &a, &ch, &err);
    assert_string_equal(ch.rest_how, "model");
    assert_int_equal(ab_skel_joint_count(&ch.rest), 27);
    /* The 8 skirt bones have no alias: dynamic. */
    int dyn[32];
    int n = ab_character_dynamic(&ch, dyn, 32);
    assert_int_equal(n, 8);
    for (int i = 0; i < n; i++)
        assert_non_null(strstr(ch.rest.joints[dyn[i]].name, "Skirt"));
    /* Model joints the poses lack keep the bind pose. */
    const ab_action *stand = ab_character_fallback(&ch);
    for (int i = 0; i < n; i++)
        assert_memory_equal(&stand->keys[0].pose[dyn[i]], &ch.rest_pose[dyn[i]],
                            sizeof(ab_xform));
    ab_arena_free(&a);
}

static void test_model_clips(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(model, "thesis/models/protagonist.fbx");
    ab_arena a;
    ab_character ch;
    ab_err err = {0};
    ab_char_opts o = {.model = model};
    must_load(root_path("testdata/config/model_clips"), &o, &a, &ch, &err);
    const ab_char_action *kick = &ch.actions[ab_character_find_action(&ch, "kick")];
    const ab_model *m = ch.model;
    /* clip="kick1": the part after '|' of skeleton|kick1 (protagonist|kick1
     * has the same part but animates no joint). */
    int idx = ab_model_clip_find(m, "skeleton|kick1");
    assert_true(idx >= 0);
    assert_int_equal(kick->model_clip, idx);
    /* 64 ticks at 60 ticks/s: 65 frames of 1/60 s. */
    assert_int_equal(kick->act.nkeys, 65);
    assert_near(kick->act.keys[0].time, 1.0 / 60.0, 1e-15);
    assert_int_equal(kick->act.keys[3].ease.kind, AB_EASE_LINEAR);
    /* Every frame puts the joints where the model's own (matrix) FK does,
     * up to what keeps bone lengths the bind pose's: the clip's translations
     * of non-root joints and its slight scaling of the hip (0.99992) are not
     * used. Within 1e-4 of the skeleton's extent. */
    int n = ch.rest.count;
    double extent = 0;
    for (int j = 0; j < n; j++)
        extent = fmax(extent, ab_v3_dist(ch.model_bind[j].t, ch.model_bind[0].t));
    ab_xform *local = ab_arena_array(&a, (size_t)n, sizeof *local);
    ab_xform *mine = ab_arena_array(&a, (size_t)n, sizeof *mine);
    ab_model_m4 *mats = ab_arena_array(&a, (size_t)n, sizeof *mats);
    double worst = 0;
    for (int f = 0; f < kick->act.nkeys; f += 8) {
        ab_pose_to_model(&ch.rest, kick->act.keys[f].pose, NULL, mine);
        ab_model_clip_sample(m, idx, f / 60.0, local, NULL);
        for (int j = 0; j < n; j++) { /* the model's matrix FK */
            int p = m->skel.joints[j].parent;
            ab_model_m4 lm = ab_model_m4_from_xform(local[j]);
            mats[j] = p < 0 ? lm : ab_model_m4_mul(&mats[p], &lm);
        }
        for (int j = 0; j < n; j++) {
            ab_v3 theirs = {mats[j].m[0][3], mats[j].m[1][3], mats[j].m[2][3]};
            double d = ab_v3_dist(mine[j].t, theirs);
            worst = d > worst ? d : worst;
        }
    }
    assert_true(extent > 30 && extent < 100);
    assert_true(worst < 1e-4 * extent);
    for (int j = 1; j < n; j++) {
        int p = ch.rest.joints[j].parent;
        ab_pose_to_model(&ch.rest, kick->act.keys[40].pose, NULL, mine);
        assert_near(ab_v3_dist(mine[j].t, mine[p].t), ab_v3_len(ch.rest.joints[j].offset), 1e-9);
    }
    /* The rest pose is the bind pose. */
    ab_pose_to_model(&ch.rest, ch.rest_pose, NULL, mine);
    for (int j = 0; j < n; j++)
        assert_true(ab_v3_dist(mine[j].t, ch.model_bind[j].t) < 1e-9);
    ab_arena_free(&a);

    /* An unknown clip names the clips there are. */
    must_fail(root_path("testdata/config/chars/unknown_clip"), o, &err);
    expect x = {"unknown_clip", AB_E_UNKNOWN, 3, 22};
    check_diag("unknown_clip", &err, &x);
    assert_non_null(strstr(err.msg, "skeleton|Push"));
}

static void test_embedded_default(void **state)
{
    (void)state;
    ab_arena a;
    ab_character ch;
    ab_err err = {0};
    must_load(NULL, NULL, &a, &ch, &err);
    assert_string_equal(ab_character_fallback(&ch)->name, "stand");
    assert_int_equal(ab_character_dynamic(&ch, NULL, 0), 8);
    assert_true(ab_character_find_action(&ch, "wave") >= 0);
    assert_true(ab_character_find_pose(&ch, "wave") >= 0);
    ab_arena_free(&a);
}

static void test_allocation_failures(void **state)
{
    (void)state;
    const char *dir = root_path("testdata/config/good");
    ab_mem_fail_after(-1);
    ab_arena a;
    ab_arena_init(&a);
    ab_character ch;
    ab_err err;
    memset(&err, 0, sizeof err);
    assert_true(ab_character_load(dir, NULL, &a, &ch, &err));
    long total = ab_mem_count();
    ab_arena_free(&a);
    assert_true(total > 10);
    for (long k = 0; k < total; k++) {
        ab_arena_init(&a);
        memset(&err, 0, sizeof err);
        ab_mem_fail_after(k);
        bool ok = ab_character_load(dir, NULL, &a, &ch, &err);
        ab_mem_fail_after(-1);
        if (ok)
            fail_msg("allocation %ld of %ld failed but the load succeeded", k, total);
        if (err.code != AB_E_NOMEM)
            fail_msg("allocation %ld: %s (%s)", k, ab_err_code_name(err.code), err.msg);
        ab_arena_free(&a);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_actions_errors),
        cmocka_unit_test(test_bones_errors),
        cmocka_unit_test(test_character_errors),
        cmocka_unit_test(test_good_character),
        cmocka_unit_test(test_end_site_offsets),
        cmocka_unit_test(test_missing_named_at),
        cmocka_unit_test(test_scene_character_known),
        cmocka_unit_test(test_skeleton_option_overrides),
        cmocka_unit_test(test_errors_reported_as_found),
        cmocka_unit_test(test_errors_in_every_file),
        cmocka_unit_test(test_no_errors_in_the_wake),
        cmocka_unit_test(test_protagonist),
        cmocka_unit_test(test_protagonist_with_model),
        cmocka_unit_test(test_model_clips),
        cmocka_unit_test(test_embedded_default),
        cmocka_unit_test(test_allocation_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
