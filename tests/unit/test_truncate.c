/* Every file of ours that a reader takes (testdata/ and the embedded
 * default character and scene in config/default/: BVH, the XML
 * configurations and scenes, PNG images) cut at every byte offset (files up
 * to 64 KiB; 1000 evenly spread offsets in bigger ones, 200 for PNG): each
 * cut gives a clean error (an input error code, located inside what was
 * read) or a valid result. In-process, no file per cut. */
#include "tests/unit/unit.h"

#include <dirent.h>
#include <sys/stat.h>

#include "config/config.h"
#include "config/limits.h"
#include "config/scenefile.h"
#include "config/xml.h"
#include "core/bvh.h"
#include "core/io.h"
#include "render/image.h"

#define ALL_OFFSETS_UP_TO ((size_t)64 << 10)
#define SAMPLED 1000
#define SAMPLED_PNG 200

typedef enum { K_BVH, K_BONES, K_ACTIONS, K_LIMITS, K_SCENE, K_XML, K_PNG } kind;

static const char *root_dir(void)
{
    const char *r = getenv("AB_ROOT");
    return r ? r : ".";
}

static int max_line(const char *b, size_t n)
{
    int lines = 1;
    for (size_t i = 0; i < n; i++)
        if (b[i] == '\n' || b[i] == '\r')
            lines++;
    return lines;
}

static bool input_error(ab_errcode c)
{
    return c != AB_E_OK && c != AB_E_FAILED && c != AB_E_USAGE;
}

typedef struct cut_ctx {
    const char *file;
    size_t at;
    int lines;
} cut_ctx;

static void check_err(const cut_ctx *c, const ab_err *e)
{
    if (!input_error(e->code) || e->line < 0 || e->line > c->lines || e->col < 0 ||
        (size_t)e->col > c->at + 1)
        fail_msg("%s cut at %zu: %s at %d:%d (%s)", c->file, c->at, ab_err_code_name(e->code),
                 e->line, e->col, e->msg);
}

static void on_diag(void *user, const ab_err *e)
{
    check_err(user, e);
}

/* The root element's name in a whole XML file (after the declaration and
 * comments), into name. */
static void root_name(const char *b, size_t n, char *name, size_t size)
{
    name[0] = '\0';
    for (size_t i = 0; i + 1 < n; i++) {
        if (b[i] != '<')
            continue;
        if (b[i + 1] == '?' || b[i + 1] == '!')
            continue;
        size_t k = 0;
        for (size_t j = i + 1; j < n && k + 1 < size; j++) {
            char ch = b[j];
            if (ch == ' ' || ch == '>' || ch == '/' || ch == '\t' || ch == '\n' || ch == '\r')
                break;
            name[k++] = ch;
        }
        name[k] = '\0';
        return;
    }
}

static void read_cut(kind k, const char *bytes, size_t len, cut_ctx *c)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_err e;
    memset(&e, 0, sizeof e);
    ab_diag d = {&e, on_diag, c, 0};
    bool ok = false;
    switch (k) {
    case K_BVH: {
        ab_clip clip;
        ok = ab_bvh_read(bytes, len, c->file, &a, &clip, &e);
        if (ok) {
            ab_err v;
            memset(&v, 0, sizeof v);
            assert_true(ab_skel_validate(&clip.skel, &v));
            assert_true(clip.frames >= 1 && clip.frame_time > 0);
        } else {
            check_err(c, &e);
        }
        break;
    }
    case K_BONES: {
        ab_bones_cfg cfg;
        ok = ab_bones_cfg_read(bytes, len, c->file, &a, &cfg, &d);
        break;
    }
    case K_ACTIONS: {
        ab_actions_cfg cfg;
        ok = ab_actions_cfg_read(bytes, len, c->file, &a, &cfg, &d);
        if (ok)
            assert_true(cfg.nactions >= 1);
        break;
    }
    case K_LIMITS: {
        ab_limits_cfg cfg;
        ok = ab_limits_cfg_read(bytes, len, c->file, NULL, &a, &cfg, &d);
        break;
    }
    case K_SCENE: {
        ab_scene s;
        /* Meshes resolve under a folder that does not exist: IO errors. */
        ok = ab_scene_read(bytes, len, c->file, "/nonexistent/truncate", &a, &s, &d);
        if (ok)
            assert_true(s.step_rate >= 1 && s.unit > 0);
        break;
    }
    case K_XML: {
        ab_xml_doc doc;
        ok = ab_xml_parse(bytes, len, c->file, NULL, &a, &doc, &e);
        if (ok)
            assert_non_null(doc.root);
        else
            check_err(c, &e);
        break;
    }
    case K_PNG: {
        ab_image8 im;
        ok = ab_png_read(bytes, len, c->file, &im, &e);
        if (ok) {
            assert_true(im.width >= 1 && im.height >= 1 && im.channels >= 1);
            ab_image8_free(&im);
        } else {
            check_err(c, &e);
        }
        break;
    }
    }
    if (!ok && e.code == AB_E_OK)
        fail_msg("%s cut at %zu: failed without an error", c->file, c->at);
    ab_arena_free(&a);
}

static long cuts_done, files_done;

static void cut_file(const char *path, kind k)
{
    char *b;
    size_t n;
    ab_err e;
    memset(&e, 0, sizeof e);
    if (!ab_file_read(path, AB_IO_MAX_FILE, &b, &n, &e))
        fail_msg("%s: %s", path, e.msg);
    if (k == K_XML) {
        char name[64];
        root_name(b, n, name, sizeof name);
        if (ab_xml_name_is(name, "Bones"))
            k = K_BONES;
        else if (ab_xml_name_is(name, "Animation_config"))
            k = K_ACTIONS;
        else if (ab_xml_name_is(name, "Limits"))
            k = K_LIMITS;
        else if (ab_xml_name_is(name, "Scene"))
            k = K_SCENE;
    }
    const char *rel = path + strlen(root_dir()) + 1;
    size_t steps = k == K_PNG ? SAMPLED_PNG : n <= ALL_OFFSETS_UP_TO ? n + 1 : SAMPLED;
    if (steps > n + 1)
        steps = n + 1;
    /* A copy of exactly `at` bytes, so that reading past the cut is an
     * out-of-bounds read the sanitizers see. */
    for (size_t i = 0; i < steps; i++) {
        size_t at = steps == n + 1 ? i : (size_t)((double)i * (double)n / (double)(steps - 1));
        char *cut = malloc(at ? at : 1);
        assert_non_null(cut);
        memcpy(cut, b, at);
        cut_ctx c = {rel, at, max_line(b, at)};
        read_cut(k, cut, at, &c);
        free(cut);
        cuts_done++;
    }
    files_done++;
    ab_mem_free(b);
}

static bool ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcmp(s + n - m, suffix) == 0;
}

static void walk(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        fail_msg("cannot open %s", dir);
    struct dirent *de;
    while ((de = readdir(d))) {
        if (de->d_name[0] == '.')
            continue;
        char path[2048];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        struct stat st;
        if (lstat(path, &st) != 0 || S_ISLNK(st.st_mode))
            continue;
        if (S_ISDIR(st.st_mode)) {
            /* Fuzz inputs are the fuzzers' business (test_regress). */
            if (strcmp(de->d_name, "fuzz") != 0)
                walk(path);
            continue;
        }
        if (ends_with(de->d_name, ".bvh"))
            cut_file(path, K_BVH);
        else if (ends_with(de->d_name, ".cfg") || ends_with(de->d_name, ".xml"))
            cut_file(path, K_XML);
        else if (ends_with(de->d_name, ".png"))
            cut_file(path, K_PNG);
    }
    closedir(d);
}

static void test_truncated_files(void **state)
{
    (void)state;
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/testdata", root_dir());
    walk(dir);
    snprintf(dir, sizeof dir, "%s/config/default", root_dir());
    walk(dir);
    printf("# %ld files cut at %ld offsets\n", files_done, cuts_done);
    assert_true(files_done >= 100);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_truncated_files),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
