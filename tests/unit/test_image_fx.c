/* The renderer's effects, each against the same frame without it: it
 * changes what it should and nothing else. The scene is the built-in
 * default character (no shared data needed) on its ground, 96x96. */
#include "tests/unit/unit.h"

#include "core/arena.h"
#include "core/bvh.h"
#include "core/embedded.h"
#include "render/deferred.h"
#include "render/figure.h"

#define W 96
#define H 96

typedef struct {
    ab_arena arena;
    ab_clip stand, walk;
    ab_figure fig, fig_walk;
    ab_mesh ground;
    float *m_stand, *m_walk;
    int nm;
} scene;

static scene S;

static void load_clip(const char *name, ab_clip *c)
{
    const struct ab_embedded_file *e = ab_embedded_find(name);
    assert_non_null(e);
    ab_err err = {0};
    assert_true(ab_bvh_read((const char *)e->data, e->size, name, &S.arena, c, &err));
}

static int setup(void **state)
{
    (void)state;
    setenv("GALLIUM_DRIVER", "llvmpipe", 0);
    ab_arena_init(&S.arena);
    load_clip("config/default/keyframes/stand.bvh", &S.stand);
    load_clip("config/default/keyframes/walk_slowest_left.bvh", &S.walk);
    ab_err err = {0};
    assert_true(ab_figure_is_default(&S.stand));
    assert_true(ab_figure_body(&S.fig, &S.stand, AB_AXES_KEEP, &S.arena, &err));
    assert_true(ab_figure_body(&S.fig_walk, &S.walk, AB_AXES_KEEP, &S.arena, &err));
    S.nm = 1 + S.fig.nmats;
    S.m_stand = ab_arena_array(&S.arena, (size_t)S.nm * 16, sizeof(float));
    S.m_walk = ab_arena_array(&S.arena, (size_t)S.nm * 16, sizeof(float));
    ab_figure_pose(&S.fig, 0, S.m_stand, NULL);
    ab_figure_pose(&S.fig_walk, 0, S.m_walk, NULL);
    const float col[4] = {0.42f, 0.42f, 0.40f, 1.0f};
    assert_true(ab_mesh_add_ground(&S.ground, 0, 0, S.fig.ground, 50, col, &err));
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    ab_mesh_free(&S.ground);
    ab_figure_free(&S.fig);
    ab_figure_free(&S.fig_walk);
    ab_arena_free(&S.arena);
    return 0;
}

typedef enum { CAM_FOLLOW, CAM_SUN, CAM_AWAY } cam_kind;

/* Renders one frame: posed by `cur`, with `prev` as the previous frame's
 * pose (NULL: no motion); returns the LDR and HDR (+ velocity AOV). */
static void render(unsigned fx, cam_kind cam, const float *cur, const float *prev, ab_image8 *ldr,
                   ab_image *hdr)
{
    ab_render_settings rs = {W, H, fx, 1.0f, 0, false};
    ab_err err = {0};
    ab_renderer *r = ab_renderer_create(&rs, &err);
    if (!r)
        fail_msg("renderer: %s", err.msg);
    int gm = ab_renderer_add_mesh(r, &S.ground, &err);
    int fm = ab_renderer_add_mesh(r, &S.fig.mesh, &err);
    assert_true(gm >= 0 && fm >= 0);
    ab_draw draws[2] = {{gm, 0, false}, {fm, 0, true}};
    ab_frame f;
    memset(&f, 0, sizeof f);
    f.matrices = cur;
    f.prev_matrices = prev;
    f.nmatrices = S.nm;
    f.draws = draws;
    f.ndraws = 2;
    f.light = ab_lighting_default();
    ab_v3 head = ab_v3_make(0, 1.6, 0);
    if (cam == CAM_FOLLOW) {
        ab_camera_spec spec;
        ab_camera_parse("follow", &spec);
        ab_camera_subject sub = {S.fig.clip_min, S.fig.clip_max, S.fig.height, S.fig.facing,
                                 S.fig.ground,   0,              1,            NULL};
        ab_camera_view(&spec, &sub, W, H, &f.view);
    } else if (cam == CAM_SUN) {
        /* Looking up past the figure into the sun. */
        ab_v3 eye = ab_v3_make(-1.5, 0.8, -2.5);
        ab_view_look(eye, ab_v3_add(head, ab_v3_scale(f.light.sun_dir, 2.0)), 50, W, H, 0.05, 200,
                     &f.view);
    } else {
        /* The sun behind the camera. */
        ab_v3 eye = ab_v3_add(head, ab_v3_scale(f.light.sun_dir, 3.0));
        ab_view_look(eye, head, 50, W, H, 0.05, 200, &f.view);
    }
    f.prev_view = f.view;
    f.shadow_center = ab_v3_make(0, 0.9, 0);
    f.shadow_radius = 1.2 * S.fig.height;
    f.scale = S.fig.height;
    f.checker_size = 0.5 * S.fig.height;
    assert_true(ab_renderer_draw(r, &f, &err));
    assert_true(ab_renderer_read_ldr(r, ldr, &err));
    assert_true(ab_renderer_read_hdr(r, AB_AOV_DEPTH | AB_AOV_NORMAL | AB_AOV_VELOCITY, hdr, &err));
    ab_renderer_destroy(r);
}

static double lum(const ab_image *im, size_t i)
{
    int r = ab_image_find(im, "R"), g = ab_image_find(im, "G"), b = ab_image_find(im, "B");
    return 0.2126 * ab_image_get(im, r, i) + 0.7152 * ab_image_get(im, g, i) +
           0.0722 * ab_image_get(im, b, i);
}

static bool is_sky(const ab_image *im, size_t i)
{
    return ab_image_get(im, ab_image_find(im, "Z"), i) >= 1e9f;
}

/* Compares HDR colour channel by channel: counts pixels where `b` is
 * above / below `a`, and checks that sky pixels are identical when asked. */
static void compare(const ab_image *a, const ab_image *b, long *brighter, long *darker,
                    bool sky_same)
{
    *brighter = *darker = 0;
    const char *names[3] = {"R", "G", "B"};
    for (size_t i = 0; i < (size_t)W * H; i++) {
        bool up = false, down = false;
        for (int c = 0; c < 3; c++) {
            float x = ab_image_get(a, ab_image_find(a, names[c]), i);
            float y = ab_image_get(b, ab_image_find(b, names[c]), i);
            up |= y > x;
            down |= y < x;
        }
        if (sky_same && is_sky(a, i) && (up || down))
            fail_msg("sky pixel %zu changed", i);
        *brighter += up;
        *darker += down;
    }
}

static void same_images(const ab_image8 *la, const ab_image8 *lb, const ab_image *ha,
                        const ab_image *hb)
{
    assert_memory_equal(la->data, lb->data, (size_t)W * H * 3);
    for (int c = 0; c < 4; c++)
        assert_memory_equal(ha->ch[c].data, hb->ch[c].data, (size_t)W * H * 2);
}

static void test_deterministic_and_aovs(void **state)
{
    (void)state;
    ab_image8 l1, l2;
    ab_image h1, h2;
    render(AB_FX_ALL, CAM_FOLLOW, S.m_stand, NULL, &l1, &h1);
    render(AB_FX_ALL, CAM_FOLLOW, S.m_stand, NULL, &l2, &h2);
    same_images(&l1, &l2, &h1, &h2);
    /* AOVs: depth positive on geometry and 1e10 on the sky; unit normals on
     * geometry, the ground's pointing up; no velocity in a still frame. */
    int z = ab_image_find(&h1, "Z"), nx = ab_image_find(&h1, "normal.X"),
        ny = ab_image_find(&h1, "normal.Y"), nz = ab_image_find(&h1, "normal.Z"),
        vx = ab_image_find(&h1, "velocity.X"), vy = ab_image_find(&h1, "velocity.Y");
    assert_true(z >= 0 && nx >= 0 && ny >= 0 && nz >= 0 && vx >= 0 && vy >= 0);
    assert_int_equal(h1.ch[z].type, AB_PIX_FLOAT);
    long sky = 0, geo = 0, up = 0;
    for (size_t i = 0; i < (size_t)W * H; i++) {
        float d = ab_image_get(&h1, z, i);
        double n[3] = {ab_image_get(&h1, nx, i), ab_image_get(&h1, ny, i), ab_image_get(&h1, nz, i)};
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        assert_true(ab_image_get(&h1, vx, i) == 0 && ab_image_get(&h1, vy, i) == 0);
        if (d >= 1e9f) {
            sky++;
            assert_true(len == 0);
            continue;
        }
        geo++;
        assert_true(d > 0 && isfinite(d));
        assert_near(len, 1.0, 2e-3);
        up += n[1] > 0.999;
    }
    /* The top row is sky, the bottom row ground. */
    assert_true(is_sky(&h1, 0) && !is_sky(&h1, (size_t)W * (H - 1)));
    assert_true(sky > W && geo > W && up > W);
    ab_image8_free(&l1);
    ab_image8_free(&l2);
    ab_image_free(&h1);
    ab_image_free(&h2);
}

/* Shadows and SSAO multiply light by a factor <= 1: nothing gets brighter,
 * the sky is untouched, and something gets darker. */
static void darkening(unsigned fx)
{
    ab_image8 l0, l1;
    ab_image h0, h1;
    render(0, CAM_FOLLOW, S.m_stand, NULL, &l0, &h0);
    render(fx, CAM_FOLLOW, S.m_stand, NULL, &l1, &h1);
    long brighter, darker;
    compare(&h0, &h1, &brighter, &darker, true);
    assert_int_equal(brighter, 0);
    assert_true(darker > 20);
    ab_image8_free(&l0);
    ab_image8_free(&l1);
    ab_image_free(&h0);
    ab_image_free(&h1);
}

static void test_shadows_only_darken(void **state)
{
    (void)state;
    darkening(AB_FX_SHADOWS);
}

static void test_ssao_only_darkens(void **state)
{
    (void)state;
    darkening(AB_FX_SSAO);
}

/* Bloom adds light, and only within AB_BLOOM_REACH_PX of a pixel above the
 * threshold (the sun here). */
static void test_bloom_stays_near_bright_pixels(void **state)
{
    (void)state;
    ab_image8 l0, l1;
    ab_image h0, h1;
    render(0, CAM_SUN, S.m_stand, NULL, &l0, &h0);
    render(AB_FX_BLOOM, CAM_SUN, S.m_stand, NULL, &l1, &h1);
    /* Sources: luminance above the threshold (a hair lower, so pixels at
     * the edge that the GPU's rounding counts in are in the set too). */
    static bool src[W * H], reach[W * H];
    long nsrc = 0;
    for (size_t i = 0; i < (size_t)W * H; i++)
        nsrc += src[i] = lum(&h0, i) > AB_BLOOM_THRESHOLD * 0.999;
    assert_true(nsrc > 0);
    int R = AB_BLOOM_REACH_PX;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            bool near = false;
            for (int dy = -R; dy <= R && !near; dy++)
                for (int dx = -R; dx <= R && !near; dx++) {
                    int xx = x + dx, yy = y + dy;
                    near = xx >= 0 && yy >= 0 && xx < W && yy < H && src[yy * W + xx];
                }
            reach[y * W + x] = near;
        }
    long brighter = 0, outside_changed = 0, far = 0;
    const char *names[3] = {"R", "G", "B"};
    for (size_t i = 0; i < (size_t)W * H; i++) {
        far += !reach[i];
        for (int c = 0; c < 3; c++) {
            float a = ab_image_get(&h0, ab_image_find(&h0, names[c]), i);
            float b = ab_image_get(&h1, ab_image_find(&h1, names[c]), i);
            assert_true(b >= a);
            if (!reach[i] && b != a)
                outside_changed++;
            if (reach[i] && b > a) {
                brighter++;
                break;
            }
        }
    }
    assert_int_equal(outside_changed, 0);
    assert_true(far > 0); /* the test means something: some pixels are out of reach */
    assert_true(brighter > 50);
    ab_image8_free(&l0);
    ab_image8_free(&l1);
    ab_image_free(&h0);
    ab_image_free(&h1);
}

/* God rays only add light, and add none while the sun is behind the camera. */
static void test_god_rays(void **state)
{
    (void)state;
    ab_image8 l0, l1;
    ab_image h0, h1;
    long brighter, darker;
    render(0, CAM_SUN, S.m_stand, NULL, &l0, &h0);
    render(AB_FX_GOD_RAYS, CAM_SUN, S.m_stand, NULL, &l1, &h1);
    compare(&h0, &h1, &brighter, &darker, false);
    assert_int_equal(darker, 0);
    assert_true(brighter > W * H / 10);
    ab_image8_free(&l0);
    ab_image8_free(&l1);
    ab_image_free(&h0);
    ab_image_free(&h1);
    render(0, CAM_AWAY, S.m_stand, NULL, &l0, &h0);
    render(AB_FX_GOD_RAYS, CAM_AWAY, S.m_stand, NULL, &l1, &h1);
    same_images(&l0, &l1, &h0, &h1);
    ab_image8_free(&l0);
    ab_image8_free(&l1);
    ab_image_free(&h0);
    ab_image_free(&h1);
}

/* Motion blur: a still frame is exactly the frame without it; with the
 * figure moving (and the camera still), only pixels that move change. */
static void test_motion_blur(void **state)
{
    (void)state;
    ab_image8 l0, l1;
    ab_image h0, h1;
    render(0, CAM_FOLLOW, S.m_walk, S.m_walk, &l0, &h0);
    render(AB_FX_MOTION_BLUR, CAM_FOLLOW, S.m_walk, S.m_walk, &l1, &h1);
    same_images(&l0, &l1, &h0, &h1);
    ab_image8_free(&l1);
    ab_image_free(&h1);
    /* Moving: the previous frame is the standing pose. */
    ab_image8 l2, l3;
    ab_image h2, h3;
    render(0, CAM_FOLLOW, S.m_walk, S.m_stand, &l2, &h2);
    render(AB_FX_MOTION_BLUR, CAM_FOLLOW, S.m_walk, S.m_stand, &l3, &h3);
    /* Without the effect, motion changes nothing but the velocity AOV. */
    same_images(&l0, &l2, &h0, &h2);
    int vx = ab_image_find(&h3, "velocity.X"), vy = ab_image_find(&h3, "velocity.Y");
    long moving = 0, changed = 0;
    for (size_t i = 0; i < (size_t)W * H; i++) {
        bool still = ab_image_get(&h3, vx, i) == 0 && ab_image_get(&h3, vy, i) == 0;
        bool diff = memcmp(l2.data + i * 3, l3.data + i * 3, 3) != 0;
        moving += !still;
        changed += diff;
        if (still && diff)
            fail_msg("pixel %zu has no velocity but changed", i);
    }
    assert_true(moving > 20);
    assert_true(changed > 10);
    ab_image8_free(&l0);
    ab_image_free(&h0);
    ab_image8_free(&l2);
    ab_image_free(&h2);
    ab_image8_free(&l3);
    ab_image_free(&h3);
}

/* Exposure scales the picture, not the HDR image. */
static void test_exposure(void **state)
{
    (void)state;
    ab_render_settings rs = {W, H, 0, 2.0f, 0, false};
    ab_err err = {0};
    ab_image8 l0, l1;
    ab_image h0, h1;
    render(0, CAM_FOLLOW, S.m_stand, NULL, &l0, &h0);
    ab_renderer *r = ab_renderer_create(&rs, &err);
    assert_non_null(r);
    int gm = ab_renderer_add_mesh(r, &S.ground, &err);
    int fm = ab_renderer_add_mesh(r, &S.fig.mesh, &err);
    ab_draw draws[2] = {{gm, 0, false}, {fm, 0, true}};
    ab_frame f;
    memset(&f, 0, sizeof f);
    f.matrices = S.m_stand;
    f.nmatrices = S.nm;
    f.draws = draws;
    f.ndraws = 2;
    f.light = ab_lighting_default();
    ab_camera_spec spec;
    ab_camera_parse("follow", &spec);
    ab_camera_subject sub = {S.fig.clip_min, S.fig.clip_max, S.fig.height, S.fig.facing,
                             S.fig.ground,   0,              1,            NULL};
    ab_camera_view(&spec, &sub, W, H, &f.view);
    f.prev_view = f.view;
    f.shadow_center = ab_v3_make(0, 0.9, 0);
    f.shadow_radius = 1.2 * S.fig.height;
    f.scale = S.fig.height;
    f.checker_size = 0.5 * S.fig.height;
    assert_true(ab_renderer_draw(r, &f, &err));
    assert_true(ab_renderer_read_ldr(r, &l1, &err));
    assert_true(ab_renderer_read_hdr(r, AB_AOV_DEPTH, &h1, &err));
    ab_renderer_destroy(r);
    for (int c = 0; c < 4; c++)
        assert_memory_equal(h0.ch[c].data, h1.ch[c].data, (size_t)W * H * 2);
    long brighter = 0;
    for (size_t i = 0; i < (size_t)W * H * 3; i++) {
        assert_true(l1.data[i] >= l0.data[i]);
        brighter += l1.data[i] > l0.data[i];
    }
    assert_true(brighter > W * H);
    ab_image8_free(&l0);
    ab_image8_free(&l1);
    ab_image_free(&h0);
    ab_image_free(&h1);
}

static void test_options(void **state)
{
    (void)state;
    unsigned fx;
    char bad[32];
    assert_true(ab_fx_parse("all", &fx, bad, sizeof bad) && fx == AB_FX_ALL);
    assert_true(ab_fx_parse("none", &fx, bad, sizeof bad) && fx == 0);
    assert_true(ab_fx_parse("ssao,god-rays", &fx, bad, sizeof bad) &&
                fx == (AB_FX_SSAO | AB_FX_GOD_RAYS));
    assert_false(ab_fx_parse("ssao,glow", &fx, bad, sizeof bad));
    assert_string_equal(bad, "glow");
    assert_false(ab_fx_parse("", &fx, bad, sizeof bad));
    assert_false(ab_fx_parse("ssao,", &fx, bad, sizeof bad));
    unsigned aov;
    assert_true(ab_aov_parse("depth,velocity", &aov, bad, sizeof bad) &&
                aov == (AB_AOV_DEPTH | AB_AOV_VELOCITY));
    assert_false(ab_aov_parse("albedo", &aov, bad, sizeof bad));
    ab_camera_spec c;
    assert_true(ab_camera_parse("fixed:1,2,3:0,1e-1,-4", &c) && c.mode == AB_CAM_FIXED);
    assert_near(c.eye.z, 3, 0);
    assert_near(c.target.y, 0.1, 0);
    assert_false(ab_camera_parse("fixed:1,2,3:1,2,3", &c)); /* eye on the target */
    assert_false(ab_camera_parse("fixed:1,2:0,0,0", &c));
    assert_false(ab_camera_parse("fixed:1,2,3:0,0,0,", &c));
    assert_false(ab_camera_parse("fixed:nan,2,3:0,0,0", &c));
    assert_false(ab_camera_parse("top", &c));
    /* A fixed camera's view maps its target to the centre of the screen. */
    ab_view v;
    ab_view_look(ab_v3_make(3, 2, 5), ab_v3_make(0, 1, 0), 50, 200, 100, 0.1, 100, &v);
    const double *m = v.viewproj;
    double cx = m[0] * 0 + m[4] * 1 + m[8] * 0 + m[12], cy = m[1] * 0 + m[5] * 1 + m[9] * 0 + m[13],
           cw = m[3] * 0 + m[7] * 1 + m[11] * 0 + m[15];
    assert_near(cx / cw, 0, 1e-12);
    assert_near(cy / cw, 0, 1e-12);
    double prod[16];
    ab_m4_mul(v.viewproj, v.inv_viewproj, prod);
    for (int i = 0; i < 16; i++)
        assert_near(prod[i], i % 5 == 0 ? 1 : 0, 1e-9);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_options),
        cmocka_unit_test(test_deterministic_and_aovs),
        cmocka_unit_test(test_shadows_only_darken),
        cmocka_unit_test(test_ssao_only_darkens),
        cmocka_unit_test(test_bloom_stays_near_bright_pixels),
        cmocka_unit_test(test_god_rays),
        cmocka_unit_test(test_motion_blur),
        cmocka_unit_test(test_exposure),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
