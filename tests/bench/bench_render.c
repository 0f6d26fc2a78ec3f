/* Renderer benchmark: milliseconds per frame, median of 20, per pass and
 * in total, at 640x480 and 1280x720 with every effect (glFinish after each
 * pass for the per-pass figures, and a separate run without it for the
 * total), then frames per second over a 300-frame render (draw + PNG
 * readback, no file writing), and the cost of PNG and EXR encoding.
 *
 * The figure is the reference protagonist (14,595 skinned triangles) from
 * $AB_SHARED/testdata/thesis, posed by its stand pose with an orbiting
 * camera (every frame a different view); without the shared data, the
 * built-in default character's mannequin.
 *
 *   bench_render [--frames N] [--sizes WxH,...]   (defaults 300, 640x480,1280x720) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/bvh.h"
#include "core/embedded.h"
#include "core/model.h"
#include "render/deferred.h"
#include "render/figure.h"

#define RUNS 20

static double now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec * 1e-6;
}

static double cpu_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec * 1e-6;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

typedef struct {
    ab_figure fig;
    ab_mesh ground;
    float *mats;
    long frames;
} scene;

static bool scene_load(scene *s, ab_arena *a, ab_clip *clip, ab_model *model, ab_err *err)
{
    memset(s, 0, sizeof *s);
    const char *root = getenv("AB_SHARED");
    char bvh[1024], fbx[1024];
    snprintf(bvh, sizeof bvh, "%s/testdata/thesis/animations/protagonist/keyframes/stand.bvh",
             root ? root : "../shared");
    snprintf(fbx, sizeof fbx, "%s/testdata/thesis/models/protagonist.fbx", root ? root : "../shared");
    FILE *f = fopen(fbx, "rb");
    bool ok;
    if (f) {
        fclose(f);
        ok = ab_bvh_read_file(bvh, a, clip, err) && ab_model_load(fbx, NULL, a, model, err) &&
             ab_figure_model(&s->fig, clip, model, NULL, 0, a, err);
        printf("figure: protagonist.fbx posed by stand.bvh\n");
    } else {
        const struct ab_embedded_file *e = ab_embedded_find("config/default/keyframes/stand.bvh");
        ok = e && ab_bvh_read((const char *)e->data, e->size, "stand.bvh", a, clip, err) &&
             ab_figure_body(&s->fig, clip, AB_AXES_KEEP, a, err);
        printf("figure: default mannequin (shared test data not found)\n");
    }
    if (!ok)
        return false;
    printf("triangles: %zu figure + 2 ground\n", s->fig.mesh.ni / 3);
    const float col[4] = {0.42f, 0.42f, 0.40f, 1.0f};
    ab_v3 c = ab_v3_scale(ab_v3_add(s->fig.clip_min, s->fig.clip_max), 0.5);
    if (!ab_mesh_add_ground(&s->ground, c.x, c.z, s->fig.ground, 30 * s->fig.height, col, err))
        return false;
    s->mats = ab_mem_alloc((size_t)(1 + s->fig.nmats) * 16 * sizeof(float));
    memset(s->mats, 0, 16 * sizeof(float));
    return s->mats != NULL;
}

static void frame_for(scene *s, long i, long n, int w, int h, const ab_draw *draws, ab_frame *fr)
{
    ab_v3 root;
    ab_figure_pose(&s->fig, 0, s->mats, &root);
    memset(fr, 0, sizeof *fr);
    fr->matrices = s->mats;
    fr->nmatrices = 1 + s->fig.nmats;
    fr->draws = draws;
    fr->ndraws = 2;
    ab_camera_spec cam;
    ab_camera_parse("orbit", &cam);
    ab_camera_subject sub = {s->fig.clip_min, s->fig.clip_max, s->fig.height, s->fig.facing,
                             s->fig.ground,   i,               n,             NULL};
    ab_camera_view(&cam, &sub, w, h, &fr->view);
    sub.frame = i > 0 ? i - 1 : 0;
    ab_camera_view(&cam, &sub, w, h, &fr->prev_view);
    fr->light = ab_lighting_default();
    fr->shadow_center = root;
    fr->shadow_radius = 1.2 * s->fig.height;
    fr->scale = s->fig.height;
    fr->checker_size = 0.5 * s->fig.height;
}

static bool bench_size(scene *s, int w, int h, long frames, ab_err *err)
{
    ab_render_settings rs = {w, h, AB_FX_ALL, 1.0f, 0, true};
    double t0 = now_ms();
    ab_renderer *r = ab_renderer_create(&rs, err);
    if (!r)
        return false;
    double t_setup = now_ms() - t0;
    int gm = ab_renderer_add_mesh(r, &s->ground, err);
    int fm = ab_renderer_add_mesh(r, &s->fig.mesh, err);
    if (gm < 0 || fm < 0) {
        ab_renderer_destroy(r);
        return false;
    }
    ab_draw draws[2] = {{gm, 0, false}, {fm, 0, true}};
    double pass[AB_PASS_COUNT][RUNS], pcpu[AB_PASS_COUNT][RUNS], total[RUNS], cpu[RUNS];
    ab_frame fr;
    ab_image8 ldr;
    ab_image hdr;
    /* Per pass, with glFinish between passes. */
    for (int k = 0; k < RUNS + 2; k++) {
        frame_for(s, k, 120, w, h, draws, &fr);
        if (!ab_renderer_draw(r, &fr, err) || !ab_renderer_read_ldr(r, &ldr, err))
            goto fail;
        ab_image8_free(&ldr);
        if (k >= 2) /* the first frames warm caches up */
            for (int p = 0; p < AB_PASS_COUNT; p++) {
                pass[p][k - 2] = ab_renderer_timings(r)[p];
                pcpu[p][k - 2] = ab_renderer_cpu_timings(r)[p];
            }
    }
    printf("\n%dx%d, all effects (renderer setup incl. shader compilation %.0f ms)\n", w, h,
           t_setup);
    printf("  %-12s %10s %10s   (medians of %d frames)\n", "pass", "wall ms", "CPU ms", RUNS);
    double sum = 0, csum = 0;
    for (int p = 0; p < AB_PASS_COUNT; p++) {
        double m = median(pass[p], RUNS), c = median(pcpu[p], RUNS);
        sum += m;
        csum += c;
        printf("  %-12s %10.2f %10.2f\n", ab_pass_name(p), m, c);
    }
    printf("  %-12s %10.2f %10.2f   (sums)\n", "total", sum, csum);
    ab_renderer_destroy(r);
    /* Total per frame without the per-pass glFinish. */
    rs.timing = false;
    r = ab_renderer_create(&rs, err);
    if (!r)
        return false;
    gm = ab_renderer_add_mesh(r, &s->ground, err);
    fm = ab_renderer_add_mesh(r, &s->fig.mesh, err);
    draws[0].mesh = gm;
    draws[1].mesh = fm;
    for (int k = 0; k < RUNS + 2; k++) {
        frame_for(s, k, 120, w, h, draws, &fr);
        double a = now_ms(), ca = cpu_ms();
        if (!ab_renderer_draw(r, &fr, err) || !ab_renderer_read_ldr(r, &ldr, err))
            goto fail;
        double b = now_ms(), cb = cpu_ms();
        ab_image8_free(&ldr);
        if (k >= 2) {
            total[k - 2] = b - a;
            cpu[k - 2] = cb - ca;
        }
    }
    printf("  frame (draw + readback, no per-pass glFinish): median %.2f ms wall, %.2f ms CPU "
           "(all threads)\n",
           median(total, RUNS), median(cpu, RUNS));
    /* Encoding costs (median of 5). */
    double tp[5], te[5];
    for (int k = 0; k < 5; k++) {
        unsigned char *bytes;
        size_t len;
        if (!ab_renderer_read_ldr(r, &ldr, err) ||
            !ab_renderer_read_hdr(r, AB_AOV_DEPTH | AB_AOV_NORMAL | AB_AOV_VELOCITY, &hdr, err))
            goto fail;
        double a = now_ms();
        if (!ab_png_encode(&ldr, &bytes, &len, err))
            goto fail;
        ab_mem_free(bytes);
        double b = now_ms();
        if (!ab_exr_encode(&hdr, &bytes, &len, err))
            goto fail;
        ab_mem_free(bytes);
        double c = now_ms();
        tp[k] = b - a;
        te[k] = c - b;
        ab_image8_free(&ldr);
        ab_image_free(&hdr);
    }
    printf("  encode: PNG %.1f ms, EXR (RGBA + Z + normal + velocity) %.1f ms\n", median(tp, 5),
           median(te, 5));
    /* Frames per second over a whole render. */
    double a = now_ms();
    for (long i = 0; i < frames; i++) {
        frame_for(s, i, frames, w, h, draws, &fr);
        if (!ab_renderer_draw(r, &fr, err) || !ab_renderer_read_ldr(r, &ldr, err))
            goto fail;
        ab_image8_free(&ldr);
    }
    double secs = (now_ms() - a) / 1e3;
    printf("  %ld-frame render (draw + readback): %.2f s, %.1f fps\n", frames, secs,
           (double)frames / secs);
    ab_renderer_destroy(r);
    return true;
fail:
    ab_renderer_destroy(r);
    return false;
}

int main(int argc, char **argv)
{
    long frames = 300;
    const char *sizes = "640x480,1280x720";
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--frames") == 0 && i + 1 < argc)
            frames = atol(argv[++i]);
        else if (strcmp(argv[i], "--sizes") == 0 && i + 1 < argc)
            sizes = argv[++i];
        else {
            fprintf(stderr, "usage: bench_render [--frames N] [--sizes WxH,...]\n");
            return 2;
        }
    }
    ab_arena a;
    ab_arena_init(&a);
    ab_err err;
    memset(&err, 0, sizeof err);
    ab_clip clip;
    ab_model model;
    scene s;
    int rc = 0;
    if (!scene_load(&s, &a, &clip, &model, &err)) {
        fprintf(stderr, "bench_render: %s\n", err.msg);
        rc = 1;
    }
    for (const char *p = sizes; rc == 0 && *p;) {
        int w = 0, h = 0;
        if (sscanf(p, "%dx%d", &w, &h) != 2 || w < 1 || h < 1) {
            fprintf(stderr, "bench_render: bad size in '%s'\n", sizes);
            rc = 2;
            break;
        }
        if (!bench_size(&s, w, h, frames, &err)) {
            fprintf(stderr, "bench_render: %s\n", err.msg);
            rc = 1;
        }
        const char *c = strchr(p, ',');
        p = c ? c + 1 : p + strlen(p);
    }
    ab_mem_free(s.mats);
    ab_mesh_free(&s.ground);
    ab_figure_free(&s.fig);
    ab_arena_free(&a);
    return rc;
}
