/* Fault injection across the readers and the bake: the k-th allocation the
 * project makes (arena blocks and ab_mem_*; see core/arena.h) fails, for
 * every k, and each must end in a clean error: false, NOMEM as the first
 * error reported, nothing half-built handed back. Nothing may leak either:
 * `make SAN=1 check` runs this binary under LeakSanitizer, which fails it
 * on any leak at exit. Arenas use small blocks so that nearly every
 * allocation is a failure point of its own.
 *
 * Readers tested here: bones.cfg, actions.cfg, limits.cfg, the scene
 * (with a mesh that loads), the model adapter on small glTF, glb and OBJ
 * files, PNG reading; the bake on a short scene. The BVH reader, the XML
 * DOM, the character loader, EXR and the model adapter on a large file
 * have their own tests (test_bvh_errors, test_xml, test_config,
 * test_image, test_model). */
#include "tests/unit/unit.h"

#include "config/bakechar.h"
#include "config/config.h"
#include "config/limits.h"
#include "config/scenefile.h"
#include "core/bake.h"
#include "core/bvh.h"
#include "core/embedded.h"
#include "core/io.h"
#include "core/model.h"
#include "render/image.h"

#define BLOCK 64

static const char *root_path(const char *rel)
{
    static char buf[4][1024];
    static int slot;
    const char *root = getenv("AB_ROOT");
    char *b = buf[slot++ & 3];
    snprintf(b, sizeof buf[0], "%s/%s", root ? root : ".", rel);
    return b;
}

static char *slurp(const char *path, size_t *len)
{
    char *b;
    ab_err e;
    memset(&e, 0, sizeof e);
    if (!ab_file_read(path, (size_t)1 << 26, &b, len, &e))
        fail_msg("%s: %s", path, e.msg);
    return b;
}

/* Errors seen through ab_diag: the first one's code and how many. */
typedef struct diag_rec {
    ab_err err;
    ab_diag d;
} diag_rec;

static void diag_init(diag_rec *r)
{
    memset(r, 0, sizeof *r);
    r->d.err = &r->err;
}

/* One reader run under the hook; `ok` says whether it succeeded and `code`
 * is its first error. */
typedef struct attempt {
    bool ok;
    ab_errcode code;
    char msg[AB_ERR_MSG_MAX];
} attempt;

typedef attempt (*run_fn)(void *ctx);

/* Learns how many allocations fn makes, then fails each in turn. Returns
 * that count. */
static long fail_each(const char *what, run_fn fn, void *ctx)
{
    ab_mem_fail_after(-1);
    attempt a = fn(ctx);
    long total = ab_mem_count();
    if (!a.ok)
        fail_msg("%s: fails without injection: %s", what, a.msg);
    if (total < 1)
        fail_msg("%s: made no allocation", what);
    for (long k = 0; k < total; k++) {
        ab_mem_fail_after(k);
        a = fn(ctx);
        ab_mem_fail_after(-1);
        if (a.ok)
            fail_msg("%s: allocation %ld of %ld failed but the run succeeded", what, k, total);
        if (a.code != AB_E_NOMEM)
            fail_msg("%s: allocation %ld of %ld: %s (%s)", what, k, total, ab_err_code_name(a.code),
                     a.msg);
    }
    printf("# %s: %ld allocations, each failed in turn\n", what, total);
    /* The count is exact: with every allocation granted it succeeds. */
    ab_mem_fail_after(total);
    a = fn(ctx);
    ab_mem_fail_after(-1);
    assert_true(a.ok);
    return total;
}

static attempt from_err(bool ok, const ab_err *e)
{
    attempt a = {ok, e->code, ""};
    snprintf(a.msg, sizeof a.msg, "%s", e->msg);
    return a;
}

/* ---- configuration readers ------------------------------------------------------------- */

typedef struct bytes_ctx {
    const char *bytes;
    size_t len;
    const char *path;
} bytes_ctx;

static attempt run_bones(void *p)
{
    bytes_ctx *c = p;
    ab_arena a;
    ab_arena_init(&a);
    a.block_size = BLOCK;
    diag_rec r;
    diag_init(&r);
    ab_bones_cfg cfg;
    bool ok = ab_bones_cfg_read(c->bytes, c->len, c->path, &a, &cfg, &r.d);
    if (!ok)
        assert_true(r.d.errors > 0);
    ab_arena_free(&a);
    return from_err(ok, &r.err);
}

static attempt run_actions(void *p)
{
    bytes_ctx *c = p;
    ab_arena a;
    ab_arena_init(&a);
    a.block_size = BLOCK;
    diag_rec r;
    diag_init(&r);
    ab_actions_cfg cfg;
    bool ok = ab_actions_cfg_read(c->bytes, c->len, c->path, &a, &cfg, &r.d);
    ab_arena_free(&a);
    return from_err(ok, &r.err);
}

static attempt run_limits(void *p)
{
    bytes_ctx *c = p;
    ab_arena a;
    ab_arena_init(&a);
    a.block_size = BLOCK;
    diag_rec r;
    diag_init(&r);
    ab_limits_cfg cfg;
    bool ok = ab_limits_cfg_read(c->bytes, c->len, c->path, NULL, &a, &cfg, &r.d);
    ab_arena_free(&a);
    return from_err(ok, &r.err);
}

static void test_config_readers(void **state)
{
    (void)state;
    size_t n;
    char *b = slurp(root_path("testdata/config/good/bones.cfg"), &n);
    bytes_ctx c = {b, n, "bones.cfg"};
    assert_true(fail_each("bones.cfg", run_bones, &c) > 5);
    ab_mem_free(b);

    b = slurp(root_path("testdata/config/good/actions.cfg"), &n);
    c = (bytes_ctx){b, n, "actions.cfg"};
    assert_true(fail_each("actions.cfg", run_actions, &c) > 5);
    ab_mem_free(b);

    const struct ab_embedded_file *lim = ab_embedded_find("config/default/limits.cfg");
    assert_non_null(lim);
    c = (bytes_ctx){(const char *)lim->data, lim->size, "limits.cfg"};
    assert_true(fail_each("limits.cfg", run_limits, &c) > 5);
}

/* ---- the scene ------------------------------------------------------------------------- */

static attempt run_scene(void *p)
{
    const char *path = p;
    ab_arena a;
    ab_arena_init(&a);
    a.block_size = BLOCK;
    diag_rec r;
    diag_init(&r);
    ab_scene s;
    bool ok = ab_scene_read_file(path, &a, &s, &r.d);
    if (ok) {
        assert_int_equal(s.nobjects, 3);
        assert_int_equal(s.objects[2].ntriangles, 4);
    }
    ab_arena_free(&a);
    return from_err(ok, &r.err);
}

static void test_scene_reader(void **state)
{
    (void)state;
    const char *path = root_path("testdata/faults/scene.xml");
    assert_true(fail_each("scene", run_scene, (void *)path) > 10);
}

/* ---- the model adapter ----------------------------------------------------------------- */

typedef struct model_ctx {
    const char *bytes;
    size_t len;
    const char *ext;
    int joints, clips;
} model_ctx;

static attempt run_model(void *p)
{
    model_ctx *c = p;
    ab_arena a;
    ab_arena_init(&a);
    a.block_size = BLOCK;
    ab_err e;
    memset(&e, 0, sizeof e);
    ab_model m;
    ab_model_opts o = {AB_MODEL_FLATTEN};
    bool ok = ab_model_load_bytes(c->bytes, c->len, c->ext, "m", &o, &a, &m, &e);
    if (!ok) {
        /* Rolled back: nothing half-built, no arena memory kept. */
        assert_int_equal(m.skel.count, 0);
        assert_int_equal(m.nmeshes, 0);
        assert_int_equal(a.allocated, 0);
    } else {
        assert_int_equal(m.skel.count, c->joints);
        assert_int_equal(m.nclips, c->clips);
        if (c->clips) {
            /* Baking the clip too, in the same run. */
            ab_clip clip;
            ok = ab_model_clip_to_clip(&m, 0, (ab_rate){30, 1}, 0, &a, &clip, &e);
            if (!ok)
                assert_null(clip.values);
        }
    }
    ab_arena_free(&a);
    return from_err(ok, &e);
}

static void test_model_adapter(void **state)
{
    (void)state;
    static const struct {
        const char *file, *ext;
        int joints, clips;
    } files[] = {
        {"testdata/fuzz/fuzz_model/skinned.glb", "glb", 2, 1},
        {"testdata/fuzz/fuzz_model/skinned.gltf", "gltf", 2, 1},
        {"testdata/fuzz/fuzz_model/quad.obj", "obj", 0, 0},
    };
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        size_t n;
        char *b = slurp(root_path(files[i].file), &n);
        model_ctx c = {b, n, files[i].ext, files[i].joints, files[i].clips};
        assert_true(fail_each(files[i].file, run_model, &c) > 10);
        ab_mem_free(b);
    }
}

/* ---- PNG ------------------------------------------------------------------------------- */

static attempt run_png(void *p)
{
    bytes_ctx *c = p;
    ab_image8 im;
    ab_err e;
    memset(&e, 0, sizeof e);
    bool ok = ab_png_read(c->bytes, c->len, c->path, &im, &e);
    if (ok)
        ab_image8_free(&im);
    else
        assert_null(im.data);
    return from_err(ok, &e);
}

static void test_png_reader(void **state)
{
    (void)state;
    ab_image8 im;
    assert_true(ab_image8_init(&im, 7, 5, 4, NULL));
    for (int i = 0; i < 7 * 5 * 4; i++)
        im.data[i] = (uint8_t)(i * 13);
    unsigned char *png;
    size_t n;
    assert_true(ab_png_encode(&im, &png, &n, NULL));
    ab_image8_free(&im);
    bytes_ctx c = {(const char *)png, n, "t.png"};
    fail_each("png", run_png, &c);
    ab_mem_free(png);
}

/* ---- the bake -------------------------------------------------------------------------- */

typedef struct bake_ctx {
    const char *scene;
    bool verify; /* read the BVH back (not under the hook) */
    long frames; /* frames the sink saw in the last run */
} bake_ctx;

/* The sink writes every frame as BVH into memory (as `anim-bake bake`
 * writes its file). */
typedef struct bake_sink {
    ab_bvh_writer w;
    const ab_skel *skel;
    double *values;
    long frames;
} bake_sink;

static bool sink_frame(void *user, const ab_bake_frame *f, ab_err *err)
{
    bake_sink *s = user;
    for (int j = 0; j < s->skel->count; j++)
        if (!ab_v3_finite(f->local[j].t))
            return ab_err_set(err, AB_E_NUMBER, NULL, 0, 0, "frame %ld: joint %d not finite",
                              f->index, j);
    ab_pose_to_channels(s->skel, f->local, NULL, s->values);
    s->frames++;
    return ab_bvh_writer_frame(&s->w, s->values, err);
}

/* Scene, character, limits, frame count, BVH writer and the bake, all
 * under the hook, as one run of the command. */
static attempt run_bake(void *p)
{
    bake_ctx *c = p;
    ab_arena a;
    ab_arena_init(&a);
    a.block_size = 1024;
    ab_err e;
    memset(&e, 0, sizeof e);
    ab_diag d = {&e, NULL, NULL, 0};
    ab_scene sc;
    ab_baked_char bc;
    memset(&bc, 0, sizeof bc);
    bake_sink s;
    memset(&s, 0, sizeof s);
    char *text = NULL;
    size_t len = 0;
    ab_out o;
    memset(&o, 0, sizeof o);
    o.f = open_memstream(&text, &len);
    assert_non_null(o.f);
    bool ok = ab_scene_read_file(c->scene, &a, &sc, &d) && ab_bake_character_load(&sc, &a, &bc, &d);
    long frames = 0;
    ab_bake_job job = {&sc, &bc.bc, {0, 0}, 60.0, sink_frame, &s, false, NULL};
    if (ok)
        ok = ab_bake_count_frames(&job, &frames, &e);
    if (ok) {
        s.skel = bc.bc.skel;
        s.values = ab_arena_array(&a, (size_t)s.skel->nchannels + 1, sizeof(double));
        ok = s.values ? true : ab_err_set(&e, AB_E_NOMEM, NULL, 0, 0, "out of memory");
    }
    ok = ok && ab_bvh_writer_begin(&s.w, &o, s.skel, frames, 1.0 / (double)sc.step_rate, NULL, &e);
    ok = ok && ab_bake_run(&job, &e) && ab_bvh_writer_end(&s.w, &e);
    if (!ok)
        ab_bvh_writer_discard(&s.w);
    fclose(o.f);
    if (ok)
        assert_int_equal(s.frames, frames);
    if (ok && c->verify) {
        /* What was written reads back as the same number of frames. */
        ab_arena b;
        ab_arena_init(&b);
        ab_clip clip;
        ab_err re;
        memset(&re, 0, sizeof re);
        if (!ab_bvh_read(text, len, "bake.bvh", &b, &clip, &re))
            fail_msg("baked BVH does not read back: %s", re.msg);
        assert_int_equal(clip.frames, frames);
        ab_arena_free(&b);
    }
    free(text);
    ab_arena_free(&a);
    c->frames = s.frames;
    return from_err(ok, &e);
}

static void test_bake(void **state)
{
    (void)state;
    bake_ctx c = {root_path("testdata/faults/bake.xml"), false, 0};
    long total = fail_each("bake", run_bake, &c);
    assert_true(total > 100);
    c.verify = true;
    assert_true(run_bake(&c).ok);
    assert_true(c.frames >= 20);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config_readers), cmocka_unit_test(test_scene_reader),
        cmocka_unit_test(test_model_adapter),  cmocka_unit_test(test_png_reader),
        cmocka_unit_test(test_bake),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
