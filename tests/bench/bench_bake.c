/* Benchmark of the bake: frames per second of the embedded default scene
 * with every feature on, and time per stage (walker = script + controller,
 * gait = sampling + interpolation, reach = rays + FABRIK, skirt = Bullet
 * bodies, write = channels and BVH text to /dev/null). Best of 5 runs, one core. */
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "config/bakechar.h"
#include "config/scenefile.h"
#include "core/bvh.h"

typedef struct sink {
    const ab_skel *skel;
    double *values, *prev;
    ab_bvh_writer w;
} sink;

/* Channels and BVH text of each frame, as `anim-bake bake` writes them. */
static bool on_frame(void *user, const ab_bake_frame *f, ab_err *err)
{
    sink *s = user;
    ab_pose_to_channels(s->skel, f->local, f->index ? s->prev : NULL, s->values);
    memcpy(s->prev, s->values, sizeof(double) * (size_t)s->skel->nchannels);
    return ab_bvh_writer_frame(&s->w, s->values, err);
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(void)
{
    ab_err err;
    memset(&err, 0, sizeof err);
    ab_arena a;
    ab_arena_init(&a);
    ab_scene scene;
    ab_diag d = {&err, NULL, NULL, 0};
    ab_baked_char bc;
    if (!ab_scene_read_file(NULL, &a, &scene, &d) || !ab_bake_character_load(&scene, &a, &bc, &d)) {
        char buf[1024];
        fprintf(stderr, "bench_bake: %s", ab_err_format(&err, buf, sizeof buf));
        return 1;
    }
    static double values[4096], prev[4096];
    sink s = {bc.bc.skel, values, prev, {0}};
    long frames = 0;
    ab_bake_job count = {&scene, &bc.bc, {0, 0}, 3600.0, on_frame, &s, true, NULL};
    if (!ab_bake_count_frames(&count, &frames, &err))
        return 1;
    /* The BVH goes to /dev/null through the real writer. */
    ab_out devnull;
    memset(&devnull, 0, sizeof devnull);
    devnull.f = fopen("/dev/null", "wb");
    devnull.is_stdout = 1;
    if (!devnull.f)
        return 1;
    ab_bake_stats st, best;
    double best_total = 1e30;
    memset(&best, 0, sizeof best);
    for (int run = 0; run < 5; run++) {
        ab_bake_job job = {&scene, &bc.bc, {0, 0}, 3600.0, on_frame, &s, true, &st};
        double t0 = now();
        if (!ab_bvh_writer_begin(&s.w, &devnull, s.skel, frames, 1.0 / (double)scene.step_rate, NULL,
                                 &err) ||
            !ab_bake_run(&job, &err) || !ab_bvh_writer_end(&s.w, &err)) {
            char buf[1024];
            fprintf(stderr, "bench_bake: %s", ab_err_format(&err, buf, sizeof buf));
            return 1;
        }
        double total = now() - t0;
        if (total < best_total) {
            best_total = total;
            best = st;
        }
    }
    double sim = (double)best.frames / (double)scene.step_rate;
    printf("bench_bake: default scene, %ld frames (%.1f s at %ld fps), every feature on, best of 5\n",
           best.frames, sim, scene.step_rate);
    printf("  total %.3f s: %.0f frames/s = %.0fx real time\n", best_total,
           (double)best.frames / best_total, sim / best_total);
    struct { const char *name; double t; } stage[] = {
        {"walker (script + controller sweeps)", best.walker},
        {"gait (timeline, cycle, crouch)", best.gait},
        {"reach (rays, sphere queries, FABRIK)", best.reach},
        {"skirt (Bullet bodies)", best.skirt},
        {"write (channels + BVH text)", best.sink},
    };
    for (size_t i = 0; i < sizeof stage / sizeof stage[0]; i++)
        printf("  %-40s %7.1f us/frame  %5.1f%%\n", stage[i].name,
               1e6 * stage[i].t / (double)best.frames, 100.0 * stage[i].t / best_total);
    fclose(devnull.f);
    ab_arena_free(&a);
    return 0;
}
