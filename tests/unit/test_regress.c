/* Replays every fuzz input kept in the tree through the fuzz targets' own
 * entry code (tests/fuzz/fuzz_*.c, built here without libFuzzer): the
 * regression files in testdata/fuzz/regress/NAME/ (inputs that once made a
 * target fail) and the seed corpora in testdata/fuzz/NAME/. Any check a
 * target states (FUZZ_CHECK) fails the test; under `make SAN=1 check` the
 * sanitizers watch the same code paths as the fuzzers do. */
#include "tests/unit/unit.h"

#include <dirent.h>

#define FUZZ_REPLAY
#include "tests/fuzz/fuzz.h"

static const char *current_input;

void fuzz_failed(const char *file, int line, const char *what)
{
    fail_msg("%s: %s:%d: %s", current_input ? current_input : "?", file, line, what);
}

#include "tests/fuzz/fuzz_bvh.c"
#include "tests/fuzz/fuzz_fabrik.c"
#include "tests/fuzz/fuzz_imgdiff.c"
#include "tests/fuzz/fuzz_limits.c"
#include "tests/fuzz/fuzz_model.c"
#include "tests/fuzz/fuzz_scene.c"
#include "tests/fuzz/fuzz_xml_actions.c"
#include "tests/fuzz/fuzz_xml_bones.c"

typedef int (*entry_fn)(const uint8_t *, size_t);

typedef struct target {
    const char *name;
    entry_fn one;
} target;

static const target targets[] = {
    {"fuzz_bvh", fuzz_bvh_one},
    {"fuzz_fabrik", fuzz_fabrik_one},
    {"fuzz_imgdiff", fuzz_imgdiff_one},
    {"fuzz_limits", fuzz_limits_one},
    {"fuzz_model", fuzz_model_one},
    {"fuzz_scene", fuzz_scene_one},
    {"fuzz_xml_actions", fuzz_xml_actions_one},
    {"fuzz_xml_bones", fuzz_xml_bones_one},
};

static const char *root_dir(void)
{
    const char *r = getenv("AB_ROOT");
    return r ? r : ".";
}

static uint8_t *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        fail_msg("cannot open %s", path);
    size_t cap = 1 << 16, n = 0;
    uint8_t *b = malloc(cap);
    assert_non_null(b);
    for (;;) {
        if (n == cap) {
            cap *= 2;
            b = realloc(b, cap);
            assert_non_null(b);
        }
        size_t got = fread(b + n, 1, cap - n, f);
        if (got == 0)
            break;
        n += got;
    }
    fclose(f);
    *len = n;
    return b;
}

/* Runs every regular file in dir through t; returns how many. */
static int replay_dir(const target *t, const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return 0;
    int count = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        if (de->d_name[0] == '.')
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        size_t len;
        uint8_t *b = slurp(path, &len);
        current_input = path;
        t->one(b, len);
        current_input = NULL;
        free(b);
        count++;
    }
    closedir(d);
    return count;
}

/* Each target has seeds; the regression folders hold what was found. */
static void test_replay(void **state)
{
    (void)state;
    int total = 0;
    for (size_t i = 0; i < sizeof targets / sizeof targets[0]; i++) {
        char dir[1024];
        snprintf(dir, sizeof dir, "%s/testdata/fuzz/%s", root_dir(), targets[i].name);
        int seeds = replay_dir(&targets[i], dir);
        if (seeds == 0)
            fail_msg("no seeds in %s", dir);
        snprintf(dir, sizeof dir, "%s/testdata/fuzz/regress/%s", root_dir(), targets[i].name);
        total += seeds + replay_dir(&targets[i], dir);
    }
    assert_true(total > 0);
}

/* Every regression folder belongs to a target (a typo would skip it). */
static void test_regress_folders_known(void **state)
{
    (void)state;
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/testdata/fuzz/regress", root_dir());
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *de;
    while ((de = readdir(d))) {
        if (de->d_name[0] == '.')
            continue;
        bool known = false;
        for (size_t i = 0; i < sizeof targets / sizeof targets[0]; i++)
            known = known || strcmp(targets[i].name, de->d_name) == 0;
        if (!known)
            fail_msg("testdata/fuzz/regress/%s matches no fuzz target", de->d_name);
    }
    closedir(d);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_replay),
        cmocka_unit_test(test_regress_folders_known),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
