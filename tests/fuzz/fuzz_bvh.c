/* BVH reader: any bytes give a clean error or a clip; a clip that was read
 * is written back (ab_bvh_write_clip into memory) and read again, and must
 * come back with the same joints (names, parents, End Sites, channel
 * lists), the same frame count and frame time, and every offset and value
 * within the written precision. */
#include <math.h>

#include "core/bvh.h"
#include "tests/fuzz/fuzz.h"

/* Writes the clip into a memory stream through an ab_out (the writer only
 * calls ab_out_write; the stream is closed here instead of committed).
 * Returns the bytes (free them) or NULL when the writer refused the clip. */
static char *fuzz_bvh_write(const ab_clip *c, int precision, size_t *len, ab_err *err)
{
    char *buf = NULL;
    size_t n = 0;
    ab_out o;
    memset(&o, 0, sizeof o);
    o.f = open_memstream(&buf, &n);
    if (!o.f)
        abort();
    ab_bvh_write_opts opts = {precision, precision & 1};
    bool ok = ab_bvh_write_clip(&o, c, &opts, err);
    fclose(o.f);
    if (!ok) {
        free(buf);
        return NULL;
    }
    *len = n;
    return buf;
}

/* The writer rounds to `precision` decimals, the reader rounds the decimal
 * to the nearest double. */
static int fuzz_bvh_close(double a, double b, int precision)
{
    double tol = 0.5 * pow(10.0, -precision) * (1 + 1e-9) + 4e-16 * fabs(a);
    return fabs(a - b) <= tol;
}

static void fuzz_bvh_compare(const ab_clip *a, const ab_clip *b, int precision)
{
    FUZZ_CHECK(a->skel.count == b->skel.count);
    FUZZ_CHECK(a->skel.nchannels == b->skel.nchannels);
    FUZZ_CHECK(a->frames == b->frames);
    FUZZ_CHECK(b->declared_frames == a->frames);
    FUZZ_CHECK(a->frame_time == b->frame_time);
    for (int i = 0; i < a->skel.count; i++) {
        const ab_joint *x = &a->skel.joints[i], *y = &b->skel.joints[i];
        FUZZ_CHECK(strcmp(x->name, y->name) == 0);
        FUZZ_CHECK(x->parent == y->parent);
        FUZZ_CHECK(x->end_site == y->end_site);
        FUZZ_CHECK(x->nchan == y->nchan);
        FUZZ_CHECK(x->first_chan == y->first_chan);
        FUZZ_CHECK(memcmp(x->chan, y->chan, x->nchan) == 0);
        FUZZ_CHECK(fuzz_bvh_close(x->offset.x, y->offset.x, precision));
        FUZZ_CHECK(fuzz_bvh_close(x->offset.y, y->offset.y, precision));
        FUZZ_CHECK(fuzz_bvh_close(x->offset.z, y->offset.z, precision));
    }
    size_t nv = (size_t)a->frames * (size_t)a->skel.nchannels;
    for (size_t k = 0; k < nv; k++)
        FUZZ_CHECK(fuzz_bvh_close(a->values[k], b->values[k], precision));
}

FUZZ_TARGET(bvh)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    ab_err err;
    FUZZ_ERR(err);
    if (!ab_bvh_read((const char *)data, size, "fuzz.bvh", &a, &c, &err)) {
        FUZZ_CHECK(FUZZ_INPUT_ERROR(err.code));
        FUZZ_CHECK(c.values == NULL && c.skel.count == 0);
        ab_arena_free(&a);
        return 0;
    }
    /* What the reader promises about a clip it returns. */
    ab_err verr;
    FUZZ_ERR(verr);
    FUZZ_CHECK(ab_skel_validate(&c.skel, &verr));
    FUZZ_CHECK(c.frames >= 1 && c.frames <= c.declared_frames);
    FUZZ_CHECK(c.frame_time > 0 && isfinite(c.frame_time));
    FUZZ_CHECK(ab_skel_joint_count(&c.skel) <= AB_SKEL_MAX_JOINTS);
    size_t nv = (size_t)c.frames * (size_t)c.skel.nchannels;
    for (size_t k = 0; k < nv; k++)
        FUZZ_CHECK(isfinite(c.values[k]));

    /* A few bytes can declare millions of frames of a skeleton without
     * channels (the reader allows 2^24); writing those back and reading
     * them again takes seconds an input and starves the campaign, while
     * the lines are all empty. The checks above still ran on such a clip;
     * the round trip runs on every clip with at most 2^16 frames. */
    if (c.skel.nchannels == 0 && c.frames > (1L << 16)) {
        ab_arena_free(&a);
        return 0;
    }

    /* Precision from the last byte, so the writer's digit paths get their
     * share; 6 (the default) most of the time. */
    int precision = size && data[size - 1] % 4 == 0 ? (data[size - 1] / 4) % 18 : 6;
    size_t len = 0;
    ab_err werr;
    FUZZ_ERR(werr);
    char *text = fuzz_bvh_write(&c, precision, &len, &werr);
    FUZZ_CHECK(text != NULL);
    ab_clip back;
    ab_err rerr;
    FUZZ_ERR(rerr);
    if (!ab_bvh_read(text, len, "back.bvh", &a, &back, &rerr)) {
        fprintf(stderr, "re-read failed: %d:%d: %s\n", rerr.line, rerr.col, rerr.msg);
        FUZZ_CHECK(!"the written BVH reads back");
    }
    fuzz_bvh_compare(&c, &back, precision);
    free(text);
    ab_arena_free(&a);
    return 0;
}
