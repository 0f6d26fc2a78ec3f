/* limits.cfg: every reader error with its code and line:col (files under
 * testdata/limits), values and defaults in radians, mapping onto a
 * skeleton (and its errors), the embedded default character's limits (every
 * pose of the character lies inside them), the reference protagonist (its
 * joints.cfg is never read), the schema table, allocation failures. */
#include "tests/unit/unit.h"

#include "config/limits.h"
#include "core/bvh.h"
#include "core/embedded.h"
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

/* The default character's bones.cfg: the aliases the files may name. */
static void default_bones(ab_arena *a, ab_bones_cfg *bones)
{
    const struct ab_embedded_file *f = ab_embedded_find("config/default/bones.cfg");
    assert_non_null(f);
    ab_err err;
    ab_err_clear(&err);
    ab_diag d = {&err, NULL, NULL, 0};
    if (!ab_bones_cfg_read((const char *)f->data, f->size, "bones.cfg", a, bones, &d))
        fail_msg("bones.cfg: %s", err.msg);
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

static char *slurp(const char *rel, size_t *len)
{
    const char *path = root_path(rel);
    char *bytes;
    ab_err err;
    ab_err_clear(&err);
    if (!ab_file_read(path, AB_IO_MAX_FILE, &bytes, len, &err))
        fail_msg("%s: %s", path, err.msg);
    return bytes;
}

typedef struct collect {
    int n;
    ab_errcode codes[16];
    int lines[16];
} collect;

static void on_error(void *user, const ab_err *e)
{
    collect *c = user;
    if (c->n < 16) {
        c->codes[c->n] = e->code;
        c->lines[c->n] = e->line;
    }
    c->n++;
}

static void test_read_errors(void **state)
{
    (void)state;
    static const expect cases[] = {
        {"malformed.cfg", AB_E_SYNTAX, 3, 1},
        {"wrong_root.cfg", AB_E_UNKNOWN, 2, 1},
        {"unknown_element.cfg", AB_E_UNKNOWN, 3, 2},
        {"unknown_attribute.cfg", AB_E_UNKNOWN, 2, 24},
        {"number_abc.cfg", AB_E_NUMBER, 2, 24},
        {"number_nan.cfg", AB_E_NUMBER, 2, 38},
        {"cone_range.cfg", AB_E_RANGE, 2, 32},
        {"twist_range.cfg", AB_E_RANGE, 2, 24},
        {"number_huge.cfg", AB_E_RANGE, 3, 8},
        {"hinge_range.cfg", AB_E_RANGE, 2, 38},
        {"unknown_alias.cfg", AB_E_UNKNOWN, 3, 8},
        {"duplicate_alias.cfg", AB_E_DUPLICATE, 4, 22},
        {"missing_alias.cfg", AB_E_SYNTAX, 2, 2},
        {"hinge_no_axis.cfg", AB_E_SYNTAX, 2, 2},
        {"hinge_min_max.cfg", AB_E_RANGE, 2, 47},
        {"twist_order.cfg", AB_E_RANGE, 2, 39},
        {"axis_short.cfg", AB_E_SYNTAX, 2, 25},
        {"axis_word.cfg", AB_E_NUMBER, 2, 25},
        {"axis_zero.cfg", AB_E_RANGE, 2, 25},
        {"axis_long.cfg", AB_E_SYNTAX, 2, 24},
        {"up_parallel.cfg", AB_E_RANGE, 2, 37},
        {"duplicate_attribute.cfg", AB_E_DUPLICATE, 2, 32},
        {"text_inside.cfg", AB_E_SYNTAX, 3, 3},
        {"child_inside.cfg", AB_E_UNKNOWN, 3, 3},
        {"doctype.cfg", AB_E_UNSUPPORTED, 2, 1},
        {"crlf_tab_number.cfg", AB_E_NUMBER, 2, 24},
        {"many_errors.cfg", AB_E_NUMBER, 2, 24},
    };
    ab_arena a;
    ab_arena_init(&a);
    ab_bones_cfg bones;
    default_bones(&a, &bones);
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char rel[256];
        snprintf(rel, sizeof rel, "testdata/limits/%s", cases[i].file);
        size_t len;
        char *bytes = slurp(rel, &len);
        ab_err err;
        ab_err_clear(&err);
        collect c = {0, {0}, {0}};
        ab_diag d = {&err, on_error, &c, 0};
        ab_limits_cfg cfg;
        assert_false(ab_limits_cfg_read(bytes, len, rel, &bones, &a, &cfg, &d));
        check_diag(cases[i].file, &err, &cases[i]);
        assert_string_equal(err.path, rel);
        assert_int_equal(c.n, d.errors);
        if (strcmp(cases[i].file, "many_errors.cfg") == 0) {
            /* One run reports every problem, in document order. */
            assert_int_equal(d.errors, 4);
            assert_int_equal(c.codes[1], AB_E_UNKNOWN);
            assert_int_equal(c.lines[1], 3);
            assert_int_equal(c.codes[2], AB_E_SYNTAX);
            assert_int_equal(c.lines[2], 4);
            assert_int_equal(c.codes[3], AB_E_RANGE);
            assert_int_equal(c.lines[3], 5);
        } else if (strcmp(cases[i].file, "unknown_alias.cfg") == 0) {
            /* The good entry is kept. */
            assert_int_equal(d.errors, 1);
            assert_int_equal(cfg.count, 1);
            assert_string_equal(cfg.entries[0].alias, "L_U_ARM");
        }
        ab_mem_free(bytes);
    }
    ab_arena_free(&a);
}

/* Without a bones.cfg to check against, any alias is taken. */
static void test_no_alias_check(void **state)
{
    (void)state;
    size_t len;
    char *bytes = slurp("testdata/limits/unknown_alias.cfg", &len);
    ab_arena a;
    ab_arena_init(&a);
    ab_err err;
    ab_err_clear(&err);
    ab_diag d = {&err, NULL, NULL, 0};
    ab_limits_cfg cfg;
    assert_true(ab_limits_cfg_read(bytes, len, "x.cfg", NULL, &a, &cfg, &d));
    assert_int_equal(cfg.count, 2);
    assert_string_equal(cfg.entries[1].alias, "L_ARM");
    ab_mem_free(bytes);
    ab_arena_free(&a);
}

static void test_values(void **state)
{
    (void)state;
    const double d2r = AB_DEG2RAD;
    size_t len;
    char *bytes = slurp("testdata/limits/good.cfg", &len);
    ab_arena a;
    ab_arena_init(&a);
    ab_bones_cfg bones;
    default_bones(&a, &bones);
    ab_err err;
    ab_err_clear(&err);
    ab_diag d = {&err, NULL, NULL, 0};
    ab_limits_cfg cfg;
    if (!ab_limits_cfg_read(bytes, len, "good.cfg", &bones, &a, &cfg, &d))
        fail_msg("good.cfg: %d:%d: %s", err.line, err.col, err.msg);
    assert_int_equal(cfg.count, 4);

    /* Element and attribute names match case-insensitively; cone= is the
     * default of the quadrants that are not given. */
    const ab_limit_entry *e = &cfg.entries[0];
    assert_string_equal(e->alias, "L_U_ARM");
    assert_int_equal(e->line, 4);
    assert_int_equal(e->col, 2);
    assert_int_equal(e->alias_line, 4);
    assert_int_equal(e->alias_col, 8);
    assert_int_equal(e->limit.type, AB_LIMIT_BALL);
    assert_near(e->limit.cone[AB_CONE_UP], 90 * d2r, 1e-15);
    assert_near(e->limit.cone[AB_CONE_SIDE], 60 * d2r, 1e-15);
    assert_near(e->limit.cone[AB_CONE_DOWN], 60 * d2r, 1e-15);
    assert_near(e->limit.cone[AB_CONE_OTHER], 30 * d2r, 1e-15);
    assert_true(e->limit.axis.x == 0 && e->limit.axis.y == 0 && e->limit.axis.z == 0);
    assert_true(e->limit.up.x == 0 && e->limit.up.y == 1 && e->limit.up.z == 0);
    assert_int_equal(e->limit.twist, 1);
    assert_near(e->limit.twist_min, -AB_PI, 1e-15);
    assert_near(e->limit.twist_max, 45 * d2r, 1e-15);

    /* No angles: a free cone (pi); the twist range both ends. */
    e = &cfg.entries[1];
    assert_string_equal(e->alias, "R_U_ARM");
    for (int k = 0; k < 4; k++)
        assert_near(e->limit.cone[k], AB_PI, 1e-15);
    assert_true(e->limit.axis.x == -1 && e->limit.axis.y == 0 && e->limit.axis.z == 0);
    assert_int_equal(e->limit.twist, 1);
    assert_near(e->limit.twist_min, -10 * d2r, 1e-15);
    assert_near(e->limit.twist_max, 20 * d2r, 1e-15);

    e = &cfg.entries[2];
    assert_int_equal(e->limit.type, AB_LIMIT_HINGE);
    assert_true(e->limit.axis.x == 1 && e->limit.axis.y == 0 && e->limit.axis.z == 0);
    assert_near(e->limit.min, 0, 0);
    assert_near(e->limit.max, 150 * d2r, 1e-15);

    /* Hinge defaults: the whole turn; any axis length. */
    e = &cfg.entries[3];
    assert_true(e->limit.axis.x == 2 && e->limit.axis.y == 0 && e->limit.axis.z == 0);
    assert_near(e->limit.min, -AB_PI, 1e-15);
    assert_near(e->limit.max, AB_PI, 1e-15);
    for (int i = 0; i < cfg.count; i++) {
        ab_err ce;
        ab_err_clear(&ce);
        if (!ab_limit_check(&cfg.entries[i].limit, i, &ce))
            fail_msg("entry %d: %s", i, ce.msg);
    }
    ab_mem_free(bytes);
    ab_arena_free(&a);
}

static void load_default(ab_arena *a, ab_character *ch)
{
    ab_err err;
    ab_err_clear(&err);
    if (!ab_character_load(NULL, NULL, a, ch, &err))
        fail_msg("default character: %s", err.msg);
}

static void read_or_fail(const char *rel, const ab_character *ch, ab_arena *a, ab_limits_cfg *cfg)
{
    size_t len;
    char *bytes = slurp(rel, &len);
    ab_err err;
    ab_err_clear(&err);
    ab_diag d = {&err, NULL, NULL, 0};
    if (!ab_limits_cfg_read(bytes, len, rel, &ch->bones, a, cfg, &d))
        fail_msg("%s: %d:%d: %s", rel, err.line, err.col, err.msg);
    ab_mem_free(bytes);
}

static void test_map_errors(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_character ch;
    load_default(&a, &ch);
    ab_clip legs;
    ab_err err;
    ab_err_clear(&err);
    if (!ab_bvh_read_file(root_path("testdata/limits/legs.bvh"), &a, &legs, &err))
        fail_msg("legs.bvh: %s", err.msg);
    ab_joint_limit lim[64];

    static const struct {
        expect x;
        bool on_legs;
    } cases[] = {
        {{"map_up_along_bone.cfg", AB_E_RANGE, 2, 34}, false},
        {{"map_missing_bone.cfg", AB_E_UNKNOWN, 3, 8}, true},
        {{"map_no_bone.cfg", AB_E_RANGE, 2, 2}, true},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char rel[256];
        snprintf(rel, sizeof rel, "testdata/limits/%s", cases[i].x.file);
        ab_limits_cfg cfg;
        read_or_fail(rel, &ch, &a, &cfg);
        const ab_skel *s = cases[i].on_legs ? &legs.skel : &ch.rest;
        assert_true(s->count <= 64);
        ab_err_clear(&err);
        ab_diag d = {&err, NULL, NULL, 0};
        assert_false(ab_limits_map(&cfg, &ch, s, lim, &d));
        check_diag(cases[i].x.file, &err, &cases[i].x);
        assert_string_equal(err.path, rel);
        if (i == 1) {
            /* The bone that exists is still limited. */
            int thigh = ab_skel_find(s, "l_thigh");
            assert_int_equal(lim[thigh].type, AB_LIMIT_BALL);
            assert_near(lim[thigh].cone[0], 60 * AB_DEG2RAD, 1e-15);
            assert_int_equal(d.errors, 1);
        }
    }
    ab_arena_free(&a);
}

/* The embedded default character's limits: found beside its bones.cfg,
 * mapped by alias, and every pose the character ships lies inside them. */
static void test_default_character(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_character ch;
    load_default(&a, &ch);
    ab_err err;
    ab_err_clear(&err);
    ab_diag d = {&err, NULL, NULL, 0};
    ab_limits_cfg cfg;
    bool found = false;
    if (!ab_limits_load_for_character(&ch, NULL, &a, &cfg, &found, &d))
        fail_msg("%s:%d:%d: %s", err.path, err.line, err.col, err.msg);
    assert_true(found);
    assert_string_equal(cfg.path, "config/default/limits.cfg");
    const ab_skel *s = &ch.rest;
    ab_joint_limit *lim = ab_arena_array(&a, (size_t)s->count, sizeof *lim);
    assert_non_null(lim);
    if (!ab_limits_map(&cfg, &ch, s, lim, &d))
        fail_msg("%s:%d:%d: %s", err.path, err.line, err.col, err.msg);
    /* Every aliased joint but the root is limited; dynamic bones are not. */
    int limited = 0, hinges = 0;
    for (int j = 0; j < s->count; j++) {
        bool aliased = ch.alias[j] != NULL;
        if (lim[j].type != AB_LIMIT_NONE) {
            limited++;
            hinges += lim[j].type == AB_LIMIT_HINGE;
            assert_true(aliased);
        } else if (aliased) {
            assert_int_equal(s->joints[j].parent, -1);
        }
    }
    assert_int_equal(limited, cfg.count);
    assert_int_equal(limited, 18);
    assert_int_equal(hinges, 4);
    assert_int_equal(lim[ab_skel_find(s, "l_shin")].type, AB_LIMIT_HINGE);
    assert_int_equal(lim[ab_skel_find(s, "r_forearm")].type, AB_LIMIT_HINGE);
    assert_int_equal(lim[ab_skel_find(s, "l_upper_arm")].type, AB_LIMIT_BALL);

    ab_limit_frame *fr = ab_arena_array(&a, (size_t)s->count, sizeof *fr);
    assert_non_null(fr);
    for (int j = 0; j < s->count; j++) {
        int c = -1;
        for (int k = j + 1; k < s->count && c < 0; k++)
            if (s->joints[k].parent == j)
                c = k;
        ab_v3 bone = c >= 0 ? s->joints[c].offset : ab_v3_make(0, 0, 0);
        if (!ab_limit_prepare(&lim[j], bone, j, &fr[j], &err))
            fail_msg("joint %s: %s", s->joints[j].name, err.msg);
    }
    int checked = 0;
    for (int f = 0; f < ch.nfiles; f++) {
        const ab_char_file *file = &ch.files[f];
        for (long k = 0; k < file->nframes; k++) {
            const ab_xform *pose = file->frames + (size_t)k * (size_t)s->count;
            for (int j = 0; j < s->count; j++) {
                if (lim[j].type == AB_LIMIT_NONE)
                    continue;
                ab_quat dq =
                    ab_quat_norm(ab_quat_mul(pose[j].r, ab_quat_conj(s->joints[j].rest_rot)));
                double ex = ab_limit_excess(&fr[j], dq);
                if (!(ex <= 1e-9))
                    fail_msg("%s frame %ld: joint %s is %g rad outside its limit", file->path, k,
                             s->joints[j].name, ex);
                checked++;
            }
        }
    }
    assert_true(checked >= 18 * 10);

    /* The limits bite: a knee bent forward is outside its hinge. */
    int knee = ab_skel_find(s, "l_shin");
    ab_quat fwd = ab_quat_axis_angle(ab_v3_make(1, 0, 0), -30 * AB_DEG2RAD);
    assert_true(ab_limit_excess(&fr[knee], fwd) > 0.5);
    ab_arena_free(&a);
}

/* The reference protagonist ships joints.cfg in another schema: it is not
 * limits.cfg and is never read. --limits names a file explicitly. */
static void test_protagonist(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(bones, "thesis/animations/protagonist/bones.cfg");
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", bones);
    *strrchr(dir, '/') = '\0';
    ab_arena a;
    ab_arena_init(&a);
    ab_character ch;
    ab_err err;
    ab_err_clear(&err);
    ab_char_opts o = {.flags = AB_CHAR_NO_MODEL};
    if (!ab_character_load(dir, &o, &a, &ch, &err))
        fail_msg("protagonist: %s", err.msg);
    ab_diag d = {&err, NULL, NULL, 0};
    ab_limits_cfg cfg;
    bool found = true;
    assert_true(ab_limits_load_for_character(&ch, NULL, &a, &cfg, &found, &d));
    assert_false(found);
    assert_int_equal(cfg.count, 0);
    assert_int_equal(d.errors, 0);

    /* An explicit file that is missing is an error; one with the
     * protagonist's aliases is read and mapped onto its poses' skeleton. */
    assert_false(
        ab_limits_load_for_character(&ch, "/nonexistent/limits.cfg", &a, &cfg, &found, &d));
    assert_int_equal(err.code, AB_E_IO);
    ab_err_clear(&err);
    d.errors = 0;
    const char *good = root_path("testdata/limits/good.cfg");
    if (!ab_limits_load_for_character(&ch, good, &a, &cfg, &found, &d))
        fail_msg("%s:%d:%d: %s", err.path, err.line, err.col, err.msg);
    assert_true(found);
    assert_int_equal(cfg.count, 4);
    ab_joint_limit lim[64];
    assert_true(ch.rest.count <= 64);
    if (!ab_limits_map(&cfg, &ch, &ch.rest, lim, &d))
        fail_msg("%s:%d:%d: %s", err.path, err.line, err.col, err.msg);
    assert_int_equal(lim[ab_skel_find(&ch.rest, "lShldr")].type, AB_LIMIT_BALL);
    assert_int_equal(lim[ab_skel_find(&ch.rest, "rShin")].type, AB_LIMIT_HINGE);
    assert_int_equal(lim[ab_skel_find(&ch.rest, "lForeArm")].type, AB_LIMIT_NONE);
    ab_arena_free(&a);
}

/* The table documents what the reader takes: every attribute the reader
 * looks up is in it, with degrees as the unit of every angle. */
static void test_schema(void **state)
{
    (void)state;
    const ab_xs_schema *s = ab_limits_schema();
    assert_string_equal(s->file, "limits.cfg");
    const ab_xs_elem *root = ab_xs_root(s);
    assert_string_equal(root->name, "Limits");
    const ab_xs_elem *ball = ab_xs_child(s, root, "ball");
    const ab_xs_elem *hinge = ab_xs_child(s, root, "HINGE");
    assert_non_null(ball);
    assert_non_null(hinge);
    assert_null(ab_xs_child(s, root, "Joint"));
    static const char *const ball_attrs[] = {"alias", "cone", "up",     "down",      "side",
                                             "other", "axis", "up_dir", "twist_min", "twist_max"};
    int n = 0;
    for (const ab_xs_attr *at = ball->attrs; at->name; at++, n++) {
        assert_string_equal(at->name, ball_attrs[n]);
        if (at->type == AB_XS_NUMBER)
            assert_string_equal(at->unit, "deg");
        assert_non_null(at->doc);
    }
    assert_int_equal(n, 10);
    n = 0;
    for (const ab_xs_attr *at = hinge->attrs; at->name; at++)
        n++;
    assert_int_equal(n, 4);
}

/* Every allocation failing in turn: a clean false with NOMEM, never a crash. */
static void test_alloc_failures(void **state)
{
    (void)state;
    size_t len;
    char *bytes = slurp("testdata/limits/good.cfg", &len);
    ab_arena base;
    ab_arena_init(&base);
    ab_bones_cfg bones;
    default_bones(&base, &bones);
    ab_mem_fail_after(-1);
    long total = 0;
    {
        ab_arena a;
        ab_arena_init(&a);
        ab_err err;
        ab_err_clear(&err);
        ab_diag d = {&err, NULL, NULL, 0};
        ab_limits_cfg cfg;
        ab_mem_fail_after(1L << 30);
        assert_true(ab_limits_cfg_read(bytes, len, "good.cfg", &bones, &a, &cfg, &d));
        total = ab_mem_count();
        ab_mem_fail_after(-1);
        ab_arena_free(&a);
    }
    assert_true(total > 0);
    for (long k = 0; k < total; k++) {
        ab_arena a;
        ab_arena_init(&a);
        ab_err err;
        ab_err_clear(&err);
        ab_diag d = {&err, NULL, NULL, 0};
        ab_limits_cfg cfg;
        ab_mem_fail_after(k);
        bool ok = ab_limits_cfg_read(bytes, len, "good.cfg", &bones, &a, &cfg, &d);
        ab_mem_fail_after(-1);
        assert_false(ok);
        assert_int_equal(err.code, AB_E_NOMEM);
        ab_arena_free(&a);
    }
    ab_mem_free(bytes);
    ab_arena_free(&base);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_read_errors),
        cmocka_unit_test(test_no_alias_check),
        cmocka_unit_test(test_values),
        cmocka_unit_test(test_map_errors),
        cmocka_unit_test(test_default_character),
        cmocka_unit_test(test_protagonist),
        cmocka_unit_test(test_schema),
        cmocka_unit_test(test_alloc_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
