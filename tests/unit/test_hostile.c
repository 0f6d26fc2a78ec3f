/* Hostile inputs and the limits that stop them, with clear errors and
 * without time or memory in proportion to what a file claims:
 *   - a BVH hierarchy 10^6 deep (nesting beyond AB_SKEL_MAX_JOINTS), and a
 *     skeleton without channels claiming 2^31 frames;
 *   - XML nested 10^6 deep, more elements than the default limit, names
 *     and text longer than the default limits;
 *   - files larger than the readers' limits (sparse, so nothing is read);
 *   - EXR and PNG headers claiming huge images (a few hundred bytes that
 *     would need gigabytes).
 * Covered elsewhere, not repeated: 1024 joints and one more, 2000-deep
 * BVH, a BVH claiming 2^31 frames and 64 MB of garbage (test_bvh_errors),
 * DOCTYPE / billion laughs (test_config, testdata/config/actions/
 * doctype.cfg), XML depth 256 and the other limits set small (test_xml), a
 * model nested deeper than AB_MODEL_MAX_DEPTH and a vertex count beyond
 * AB_MODEL_MAX_VERTICES (test_model), BVH names of 257 bytes
 * (testdata/bvh/bad/name_too_long). */
#include "tests/unit/unit.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <openexr.h>

#include "config/scenefile.h"
#include "config/xml.h"
#include "core/bvh.h"
#include "render/image.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

/* Peak resident memory of the process so far, MiB. */
static long peak_mib(void)
{
    struct rusage u;
    getrusage(RUSAGE_SELF, &u);
    return u.ru_maxrss / 1024;
}

typedef struct sbuf {
    char *p;
    size_t n, cap;
} sbuf;

static void sb_put(sbuf *s, const char *t, size_t n)
{
    if (s->n + n + 1 > s->cap) {
        s->cap = (s->n + n + 1) * 2;
        s->p = realloc(s->p, s->cap);
        assert_non_null(s->p);
    }
    memcpy(s->p + s->n, t, n);
    s->n += n;
    s->p[s->n] = '\0';
}

static void sb_str(sbuf *s, const char *t)
{
    sb_put(s, t, strlen(t));
}

static void sb_rep(sbuf *s, const char *t, size_t times)
{
    size_t n = strlen(t);
    for (size_t i = 0; i < times; i++)
        sb_put(s, t, n);
}

#define DEEP 1000000

/* 10^6 nested joints: LIMIT at the first joint past the limit, long before
 * the end, with the arena holding no more than the joints it read. */
static void test_bvh_million_deep(void **state)
{
    (void)state;
    sbuf s = {0};
    sb_str(&s, "HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n");
    for (int i = 0; i < DEEP; i++) {
        char j[64];
        sb_put(&s, j, (size_t)snprintf(j, sizeof j, "JOINT J%d\n{\nOFFSET 0 1 0\n", i));
    }
    sb_rep(&s, "}\n", DEEP + 1);
    sb_str(&s, "MOTION\nFrames: 1\nFrame Time: 1\n0 0 0\n");
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    ab_err e;
    memset(&e, 0, sizeof e);
    double t0 = now_s();
    assert_false(ab_bvh_read(s.p, s.n, "deep.bvh", &a, &c, &e));
    double dt = now_s() - t0;
    assert_int_equal(e.code, AB_E_LIMIT);
    /* The joint after the root's 1023 descendants: line 6 + 3 * 1023. */
    assert_int_equal(e.line, 6 + 3 * (AB_SKEL_MAX_JOINTS - 1));
    assert_true(dt < 2.0);
    assert_true(a.allocated < ((size_t)4 << 20));
    ab_arena_free(&a);
    free(s.p);
}

/* A skeleton without channels: its frames hold no data, so the count is
 * bounded by its own limit (a writer would otherwise emit 2^31 lines). */
static void test_bvh_no_channel_frames(void **state)
{
    (void)state;
    static const struct {
        long frames;
        ab_errcode code;
    } cases[] = {
        {AB_BVH_MAX_FRAMES_NO_CHANNELS, AB_E_OK},
        {AB_BVH_MAX_FRAMES_NO_CHANNELS + 1, AB_E_LIMIT},
        {2147483648L, AB_E_LIMIT},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char text[256];
        int n = snprintf(text, sizeof text,
                         "HIERARCHY\nROOT A\n{\n\tOFFSET 0 0 0\n\tCHANNELS 0\n}\nMOTION\n"
                         "Frames: %ld\nFrame Time: 0.01\n",
                         cases[i].frames);
        ab_arena a;
        ab_arena_init(&a);
        ab_clip c;
        ab_err e;
        memset(&e, 0, sizeof e);
        bool ok = ab_bvh_read(text, (size_t)n, "empty.bvh", &a, &c, &e);
        assert_int_equal(ok ? AB_E_OK : e.code, cases[i].code);
        if (!ok) {
            assert_int_equal(e.line, 8);
            assert_int_equal(e.col, 9);
        } else {
            assert_int_equal(c.frames, cases[i].frames);
        }
        ab_arena_free(&a);
    }
}

/* 10^6 nested elements: LIMIT at the 257th level. pugixml builds its tree
 * before the depth is checked, so memory is in proportion to the input
 * (bounded by AB_XML_DEFAULT_MAX_BYTES), not to any claim. */
static void test_xml_million_deep(void **state)
{
    (void)state;
    sbuf s = {0};
    sb_rep(&s, "<e>", DEEP);
    sb_rep(&s, "</e>", DEEP);
    ab_arena a;
    ab_arena_init(&a);
    ab_xml_doc doc;
    ab_err e;
    memset(&e, 0, sizeof e);
    long before = peak_mib();
    double t0 = now_s();
    assert_false(ab_xml_parse(s.p, s.n, "deep.xml", NULL, &a, &doc, &e));
    double dt = now_s() - t0;
    assert_int_equal(e.code, AB_E_LIMIT);
    assert_int_equal(e.line, 1);
    assert_int_equal(e.col, 3 * AB_XML_DEFAULT_MAX_DEPTH + 1);
    assert_true(dt < 10.0);
    assert_true(peak_mib() - before < 512);
    assert_int_equal(a.allocated, 0);
    /* And through a reader: the scene's diagnostics carry the same. */
    ab_scene sc;
    ab_err se;
    memset(&se, 0, sizeof se);
    ab_diag d = {&se, NULL, NULL, 0};
    assert_false(ab_scene_read(s.p, s.n, "deep.xml", NULL, &a, &sc, &d));
    assert_int_equal(se.code, AB_E_LIMIT);
    ab_arena_free(&a);
    free(s.p);
}

/* Parses `open` + `count` copies of `unit` + `close` (built in s) with the
 * default limits; e is cleared first. */
static bool parse_repeated(sbuf *s, const char *open, const char *unit, size_t count,
                           const char *close, const char *name, ab_arena *a, ab_xml_doc *doc,
                           ab_err *e)
{
    s->n = 0;
    sb_str(s, open);
    sb_rep(s, unit, count);
    sb_str(s, close);
    memset(e, 0, sizeof *e);
    return ab_xml_parse(s->p, s->n, name, NULL, a, doc, e);
}

/* The default limits themselves (test_xml sets them small). */
static void test_xml_default_limits(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_xml_doc doc;
    ab_err e;
    sbuf s = {0};
    /* Elements: the root plus 100000 children is one too many. */
    const size_t maxel = (size_t)AB_XML_DEFAULT_MAX_ELEMENTS;
    assert_false(parse_repeated(&s, "<r>", "<a/>", maxel, "</r>", "many.xml", &a, &doc, &e));
    assert_int_equal(e.code, AB_E_LIMIT);
    assert_int_equal(e.col, 3 + 4 * (AB_XML_DEFAULT_MAX_ELEMENTS - 1) + 1);
    assert_true(parse_repeated(&s, "<r>", "<a/>", maxel - 1, "</r>", "many.xml", &a, &doc, &e));
    ab_arena_free(&a);

    /* An element name one byte over the limit, and text one byte over. */
    assert_false(parse_repeated(&s, "<r>\n <", "n", AB_XML_DEFAULT_MAX_NAME + 1, "/></r>",
                                "name.xml", &a, &doc, &e));
    assert_int_equal(e.code, AB_E_LIMIT);
    assert_int_equal(e.line, 2);
    assert_int_equal(e.col, 2);
    assert_false(parse_repeated(&s, "<r>", "t", AB_XML_DEFAULT_MAX_VALUE + 1, "</r>", "text.xml",
                                &a, &doc, &e));
    assert_int_equal(e.code, AB_E_LIMIT);
    assert_true(parse_repeated(&s, "<r>", "t", AB_XML_DEFAULT_MAX_VALUE, "</r>", "text.xml", &a,
                               &doc, &e));
    assert_int_equal(doc.root->text_len, AB_XML_DEFAULT_MAX_VALUE);
    ab_arena_free(&a);
    free(s.p);
}

/* A sparse file of `size` bytes (no disk space, nothing to read). */
static void sparse_file(char *tmpl, off_t size)
{
    int fd = mkstemp(tmpl);
    assert_true(fd >= 0);
    assert_int_equal(ftruncate(fd, size), 0);
    close(fd);
}

/* Files over the size limits are refused from their size alone. */
static void test_file_size_limits(void **state)
{
    (void)state;
    char xml[] = "/tmp/ab_hostile_xml_XXXXXX";
    sparse_file(xml, (off_t)AB_XML_DEFAULT_MAX_BYTES + 1);
    ab_arena a;
    ab_arena_init(&a);
    ab_xml_doc doc;
    ab_err e;
    memset(&e, 0, sizeof e);
    double t0 = now_s();
    assert_false(ab_xml_parse_file(xml, NULL, &a, &doc, &e));
    assert_int_equal(e.code, AB_E_LIMIT);
    assert_string_equal(e.path, xml);
    ab_scene sc;
    ab_err se;
    memset(&se, 0, sizeof se);
    ab_diag d = {&se, NULL, NULL, 0};
    assert_false(ab_scene_read_file(xml, &a, &sc, &d));
    assert_int_equal(se.code, AB_E_LIMIT);
    unlink(xml);

    char bvh[] = "/tmp/ab_hostile_bvh_XXXXXX";
    sparse_file(bvh, (off_t)AB_IO_MAX_FILE + 1);
    ab_clip c;
    memset(&e, 0, sizeof e);
    assert_false(ab_bvh_read_file(bvh, &a, &c, &e));
    assert_int_equal(e.code, AB_E_LIMIT);
    ab_image im;
    memset(&e, 0, sizeof e);
    assert_false(ab_exr_read_file(bvh, &im, &e));
    assert_int_equal(e.code, AB_E_LIMIT);
    ab_image8 im8;
    memset(&e, 0, sizeof e);
    assert_false(ab_png_read_file(bvh, &im8, &e));
    assert_int_equal(e.code, AB_E_LIMIT);
    unlink(bvh);
    assert_true(now_s() - t0 < 2.0);
    assert_int_equal(a.allocated, 0);
    ab_arena_free(&a);
}

/* ---- images claiming huge sizes ----------------------------------------------------------- */

typedef struct mem {
    unsigned char *p;
    size_t n, cap;
} mem;

static int64_t mem_write(exr_const_context_t c, void *user, const void *p, uint64_t n, uint64_t off,
                         exr_stream_error_func_ptr_t e)
{
    (void)c;
    (void)e;
    mem *m = user;
    if (off + n > m->cap) {
        m->cap = (size_t)(off + n) * 2;
        m->p = realloc(m->p, m->cap);
        assert_non_null(m->p);
    }
    memcpy(m->p + off, p, n);
    if (off + n > m->n)
        m->n = (size_t)(off + n);
    return (int64_t)n;
}

/* The header (and empty chunk table) of a w x h EXR with nch float
 * channels: a few hundred bytes. */
static mem exr_header(int w, int h, int nch, int tiled)
{
    mem m = {0};
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.user_data = &m;
    init.write_fn = mem_write;
    exr_context_t ctx;
    assert_int_equal(exr_start_write(&ctx, "big.exr", EXR_WRITE_FILE_DIRECTLY, &init), 0);
    int part;
    exr_add_part(ctx, "", tiled ? EXR_STORAGE_TILED : EXR_STORAGE_SCANLINE, &part);
    exr_initialize_required_attr_simple(ctx, part, w, h, EXR_COMPRESSION_ZIP);
    for (int c = 0; c < nch; c++) {
        char name[16];
        snprintf(name, sizeof name, "C%d", c);
        exr_add_channel(ctx, part, name, EXR_PIXEL_FLOAT, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    }
    if (tiled)
        exr_set_tile_descriptor(ctx, part, 64, 64, EXR_TILE_ONE_LEVEL, EXR_TILE_ROUND_DOWN);
    assert_int_equal(exr_write_header(ctx), 0);
    assert_int_equal(exr_finish(&ctx), 0);
    return m;
}

static void test_exr_claims(void **state)
{
    (void)state;
    static const struct {
        int w, h, nch, tiled;
        ab_errcode code;
    } cases[] = {
        /* 16 GiB of pixels: refused from the header. */
        {16384, 16384, 16, 0, AB_E_LIMIT},
        {16384, 16384, 5, 1, AB_E_LIMIT},
        /* Within the limit (1 GiB, 256 MiB), but the file holds no chunks:
         * refused before any pixel memory is taken. */
        {16384, 16384, 1, 0, AB_E_SYNTAX},
        {8192, 8192, 1, 1, AB_E_SYNTAX},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mem m = exr_header(cases[i].w, cases[i].h, cases[i].nch, cases[i].tiled);
        assert_true(m.n < 4096);
        ab_image im;
        ab_err e;
        memset(&e, 0, sizeof e);
        long before = peak_mib();
        double t0 = now_s();
        assert_false(ab_exr_read(m.p, m.n, "big.exr", &im, &e));
        if (e.code != cases[i].code)
            fail_msg("case %zu: %s (%s)", i, ab_err_code_name(e.code), e.msg);
        assert_int_equal(im.nchannels, 0);
        assert_true(now_s() - t0 < 1.0);
        assert_true(peak_mib() - before < 64);
        free(m.p);
    }
}

/* A PNG header (signature and IHDR) with any size. */
static size_t png_header(unsigned char *out, uint32_t w, uint32_t h, int colour_type)
{
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    memcpy(out, sig, 8);
    unsigned char ihdr[25] = {0, 0, 0, 13, 'I', 'H', 'D', 'R'};
    for (int k = 0; k < 4; k++) {
        ihdr[8 + k] = (unsigned char)(w >> (24 - 8 * k));
        ihdr[12 + k] = (unsigned char)(h >> (24 - 8 * k));
    }
    ihdr[16] = 8;
    ihdr[17] = (unsigned char)colour_type;
    /* CRC of type and data (stb_image does not check it, but keep it right). */
    uint32_t crc = 0xffffffffu;
    for (int i = 4; i < 21; i++) {
        crc ^= ihdr[i];
        for (int b = 0; b < 8; b++)
            crc = crc & 1 ? (crc >> 1) ^ 0xedb88320u : crc >> 1;
    }
    crc ^= 0xffffffffu;
    for (int k = 0; k < 4; k++)
        ihdr[21 + k] = (unsigned char)(crc >> (24 - 8 * k));
    memcpy(out + 8, ihdr, 25);
    /* An IDAT with a few bytes of zlib and IEND. */
    static const unsigned char tail[] = {0,    0,   0,   2,   'I',  'D',  'A',  'T', 0x78,
                                         0x9c, 0,   0,   0,   0,    0,    0,    0,   0,
                                         'I',  'E', 'N', 'D', 0xae, 0x42, 0x60, 0x82};
    memcpy(out + 33, tail, sizeof tail);
    return 33 + sizeof tail;
}

static void test_png_claims(void **state)
{
    (void)state;
    static const struct {
        uint32_t w, h;
        int colour;
        ab_errcode code;
    } cases[] = {
        {16385, 16, 2, AB_E_LIMIT},        /* wider than AB_IMAGE_MAX_SIDE */
        {16, 1u << 30, 0, AB_E_LIMIT},     /* taller */
        {16384, 16384, 6, AB_E_TRUNCATED}, /* 1 GiB RGBA claimed, 2 bytes of data */
        {4000, 4000, 2, AB_E_TRUNCATED},   /* 48 MB claimed */
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        unsigned char b[128];
        size_t n = png_header(b, cases[i].w, cases[i].h, cases[i].colour);
        ab_image8 im;
        ab_err e;
        memset(&e, 0, sizeof e);
        long before = peak_mib();
        double t0 = now_s();
        assert_false(ab_png_read(b, n, "big.png", &im, &e));
        if (e.code != cases[i].code)
            fail_msg("case %zu: %s (%s)", i, ab_err_code_name(e.code), e.msg);
        assert_null(im.data);
        assert_true(now_s() - t0 < 1.0);
        assert_true(peak_mib() - before < 64);
    }
    /* A small picture whose IDAT chunk claims 2 GB: refused at the chunk
     * (stb_image would grow its buffer to the claim before reading). */
    unsigned char b[128];
    size_t n = png_header(b, 2, 2, 2);
    b[33] = 0x7f, b[34] = 0xff, b[35] = 0xff, b[36] = 0x00;
    ab_image8 im;
    ab_err e;
    memset(&e, 0, sizeof e);
    long before = peak_mib();
    assert_false(ab_png_read(b, n, "idat.png", &im, &e));
    assert_int_equal(e.code, AB_E_TRUNCATED);
    assert_non_null(strstr(e.msg, "IDAT chunk at byte 33 claims"));
    assert_null(im.data);
    assert_true(peak_mib() - before < 64);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bvh_million_deep), cmocka_unit_test(test_bvh_no_channel_frames),
        cmocka_unit_test(test_xml_million_deep), cmocka_unit_test(test_xml_default_limits),
        cmocka_unit_test(test_file_size_limits), cmocka_unit_test(test_exr_claims),
        cmocka_unit_test(test_png_claims),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
