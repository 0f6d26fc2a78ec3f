/* Helpers shared by the BVH unit tests: project paths, reading, forward
 * kinematics per frame, temporary files. */
#ifndef AB_TEST_BVH_UTIL_H
#define AB_TEST_BVH_UTIL_H

#include "tests/unit/unit.h"

#include <dirent.h>
#include <unistd.h>

#include "core/bvh.h"

/* A file the project itself ships (testdata/...), from the project root. */
static inline const char *project_path(const char *rel)
{
    static char buf[4][1024];
    static int slot;
    const char *root = getenv("AB_ROOT");
    char *b = buf[slot++ & 3];
    snprintf(b, sizeof buf[0], "%s/%s", root ? root : ".", rel);
    return b;
}

/* A fresh temporary folder under the build folder (or /tmp). */
static inline const char *temp_dir(void)
{
    static char dir[1024];
    if (dir[0])
        return dir;
    const char *build = getenv("AB_BUILD");
    snprintf(dir, sizeof dir, "%s/bvh-test.XXXXXX", build ? build : "/tmp");
    if (!mkdtemp(dir))
        fail_msg("cannot make a temporary folder %s", dir);
    return dir;
}

static inline const char *temp_path(const char *name)
{
    static char buf[4][1100];
    static int slot;
    char *b = buf[slot++ & 3];
    snprintf(b, sizeof buf[0], "%s/%s", temp_dir(), name);
    return b;
}

typedef struct warnlog {
    int count;
    int line, col; /* of the first warning */
    char msg[256];
} warnlog;

static inline void warnlog_sink(void *user, const char *path, int line, int col, const char *msg)
{
    (void)path;
    warnlog *w = user;
    if (w->count++ == 0) {
        w->line = line;
        w->col = col;
        snprintf(w->msg, sizeof w->msg, "%s", msg);
    }
}

/* Reads a BVH file or fails the test with the formatted error. */
static inline void read_ok(const char *path, ab_arena *a, ab_clip *c, warnlog *wl)
{
    ab_err e = {0};
    if (wl) {
        memset(wl, 0, sizeof *wl);
        e.warn = warnlog_sink;
        e.warn_user = wl;
    }
    if (!ab_bvh_read_file(path, a, c, &e)) {
        char buf[2048];
        fail_msg("%s", ab_err_format(&e, buf, sizeof buf));
    }
}

static inline void read_bytes_ok(const char *bytes, size_t len, ab_arena *a, ab_clip *c)
{
    ab_err e = {0};
    if (!ab_bvh_read(bytes, len, "mem", a, c, &e)) {
        char buf[2048];
        fail_msg("%s", ab_err_format(&e, buf, sizeof buf));
    }
}

/* World positions of every joint of frame f (count entries). */
static inline void frame_positions(const ab_clip *c, long f, ab_v3 *pos)
{
    int n = c->skel.count;
    ab_xform *local = malloc(sizeof *local * (size_t)n);
    ab_xform *model = malloc(sizeof *model * (size_t)n);
    assert_non_null(local);
    assert_non_null(model);
    ab_pose_from_channels(&c->skel, ab_clip_frame(c, f), local);
    ab_pose_to_model(&c->skel, local, NULL, model);
    for (int i = 0; i < n; i++)
        pos[i] = model[i].t;
    free(local);
    free(model);
}

/* Whole file into a malloc'd NUL-terminated buffer. */
static inline char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        fail_msg("cannot open %s", path);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    char *b = malloc((size_t)n + 1);
    assert_non_null(b);
    assert_int_equal(fread(b, 1, (size_t)n, f), (size_t)n);
    b[n] = '\0';
    fclose(f);
    *len = (size_t)n;
    return b;
}

/* Writes a clip to a file through ab_out, failing the test on error. */
static inline void write_ok(const char *path, const ab_clip *c, const ab_bvh_write_opts *o)
{
    ab_out out;
    ab_err e = {0};
    char buf[2048];
    if (!ab_out_open(&out, path, &e))
        fail_msg("%s", ab_err_format(&e, buf, sizeof buf));
    if (!ab_bvh_write_clip(&out, c, o, &e)) {
        ab_out_abort(&out);
        fail_msg("%s", ab_err_format(&e, buf, sizeof buf));
    }
    if (!ab_out_commit(&out, &e))
        fail_msg("%s", ab_err_format(&e, buf, sizeof buf));
}

/* Growable text for generated inputs. */
typedef struct sbuf {
    char *p;
    size_t n, cap;
} sbuf;

static inline void sb_add(sbuf *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static inline void sb_add(sbuf *s, const char *fmt, ...)
{
    va_list ap;
    for (;;) {
        va_start(ap, fmt);
        int w = vsnprintf(s->p ? s->p + s->n : NULL, s->p ? s->cap - s->n : 0, fmt, ap);
        va_end(ap);
        if (w >= 0 && s->p && (size_t)w < s->cap - s->n) {
            s->n += (size_t)w;
            return;
        }
        size_t ncap = s->cap ? s->cap * 2 : 4096;
        while (ncap < s->n + (size_t)w + 1)
            ncap *= 2;
        s->p = realloc(s->p, ncap);
        assert_non_null(s->p);
        s->cap = ncap;
    }
}

/* n copies of byte c. */
static inline void sb_fill(sbuf *s, char c, size_t n)
{
    if (s->cap - s->n < n + 1 || !s->p) {
        size_t ncap = s->cap ? s->cap : 4096;
        while (ncap < s->n + n + 1)
            ncap *= 2;
        s->p = realloc(s->p, ncap);
        assert_non_null(s->p);
        s->cap = ncap;
    }
    memset(s->p + s->n, c, n);
    s->n += n;
    s->p[s->n] = '\0';
}

#endif
