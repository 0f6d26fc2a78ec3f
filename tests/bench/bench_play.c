/* play throughput: a 60-joint character through a scripted timeline at 60
 * fps, for 1 and 10 minutes of motion (3,600 and 36,000 frames).
 *
 *   sample  timeline advance + play + sample (interpolation) + forward
 *           kinematics, per frame: the part with a 200,000 frames/s target
 *   stream  the same plus Euler conversion and BVH output through the
 *           streaming writer (to /dev/null)
 *
 * Each run is its own child process so its peak RSS is its own: the stream
 * rows show memory that does not grow with the duration. The character is
 * synthetic (deterministic random rotations on a humanoid-like tree of 60
 * joints), so the benchmark needs no data files. */
#define _DEFAULT_SOURCE 1 /* wait4 */

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "core/bvh.h"
#include "core/timeline.h"

#define NJOINTS 60
#define NPOSES 8
#define FPS 60

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double rnd(double lo, double hi)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return lo + (hi - lo) * ((double)(rng_state >> 11) / 9007199254740992.0);
}

static ab_joint joints[NJOINTS];
static char names[NJOINTS][16];
static ab_skel skel;
static ab_xform poses[NPOSES][NJOINTS];
static ab_key keys[8];
static ab_action stand, walk, jump, wave;

static void build_character(void)
{
    /* A spine of 8, two arms and two legs of 10, head of 4, fingers
     * hanging off the hands for the rest: parents always come first. */
    for (int j = 0; j < NJOINTS; j++) {
        int parent;
        if (j == 0)
            parent = -1;
        else if (j < 8)
            parent = j - 1;
        else if (j == 8 || j == 18)
            parent = 6; /* arms off the chest */
        else if (j == 28 || j == 38)
            parent = 0; /* legs off the hips */
        else if (j == 48)
            parent = 7; /* head */
        else if (j < 52)
            parent = j - 1;
        else
            parent = j < 56 ? 17 : 27; /* fingers off the hands */
        snprintf(names[j], sizeof names[j], "j%02d", j);
        ab_joint *jt = &joints[j];
        memset(jt, 0, sizeof *jt);
        jt->name = names[j];
        jt->parent = parent;
        jt->offset = ab_v3_make(rnd(-0.1, 0.1), rnd(0.05, 0.3), rnd(-0.05, 0.05));
        jt->rest_rot = ab_quat_identity();
        jt->rest_scale = ab_v3_make(1, 1, 1);
        int c = 0;
        if (j == 0) {
            jt->chan[c++] = AB_CH_XPOS;
            jt->chan[c++] = AB_CH_YPOS;
            jt->chan[c++] = AB_CH_ZPOS;
        }
        jt->chan[c++] = AB_CH_ZROT;
        jt->chan[c++] = AB_CH_XROT;
        jt->chan[c++] = AB_CH_YROT;
        jt->nchan = (uint8_t)c;
    }
    skel.count = NJOINTS;
    skel.joints = joints;
    ab_skel_index_channels(&skel);
    for (int p = 0; p < NPOSES; p++)
        for (int j = 0; j < NJOINTS; j++) {
            ab_v3 axis = ab_v3_norm_or(ab_v3_make(rnd(-1, 1), rnd(-1, 1), rnd(-1, 1)),
                                       ab_v3_make(0, 0, 1));
            poses[p][j].t = j == 0 ? ab_v3_make(rnd(-1, 1), 1.0, rnd(-1, 1)) : joints[j].offset;
            poses[p][j].r = ab_quat_axis_angle(axis, rnd(-1.2, 1.2));
            poses[p][j].s = ab_v3_make(1, 1, 1);
        }
    ab_ease cosine = ab_ease_default(), spring;
    ab_ease_make(AB_EASE_SPRING, 1, 8, &spring, NULL);
    for (int k = 0; k < 8; k++) {
        keys[k].pose = poses[k];
        keys[k].time = 0.2 + 0.05 * k;
        keys[k].ease = k % 3 == 2 ? spring : cosine;
    }
    stand = (ab_action){"stand", true, 0.3, cosine, 1, &keys[0]};
    walk = (ab_action){"walk", true, 0.2, cosine, 2, &keys[1]};
    jump = (ab_action){"jump", false, 0.05, cosine, 2, &keys[3]};
    wave = (ab_action){"wave", true, 0.3, spring, 3, &keys[5]};
}

/* One run of `frames` frames; with stream, BVH to /dev/null. Prints the
 * figures; returns 0 on success. */
static int run(long frames, bool stream)
{
    const ab_action *script[] = {&walk, &jump, &walk, &wave, &stand, &walk, &jump};
    ab_timeline tl;
    ab_err err;
    memset(&err, 0, sizeof err);
    if (!ab_timeline_init(&tl, NJOINTS, &stand, &err))
        return 1;
    static ab_xform local[NJOINTS], model[NJOINTS];
    static double values[NJOINTS * 3 + 3], hint[NJOINTS * 3 + 3];
    ab_out out;
    ab_bvh_writer w;
    memset(&out, 0, sizeof out);
    if (stream) {
        out.f = fopen("/dev/null", "wb");
        out.is_stdout = 1; /* nothing to rename */
        snprintf(out.path, sizeof out.path, "/dev/null");
        if (!out.f || !ab_bvh_writer_begin(&w, &out, &skel, frames, 1.0 / FPS, NULL, &err)) {
            fprintf(stderr, "bench_play: %s\n", err.msg);
            return 1;
        }
    }
    double checksum = 0.0;
    long next_event = 0;
    double t0 = now_s();
    for (long k = 0; k < frames; k++) {
        /* An action every 1.5 s (90 frames), cycling through the script. */
        if (k == next_event) {
            if (!ab_timeline_play(&tl, script[(k / 90) % 7], &err))
                return 1;
            next_event += 90;
        }
        if (k > 0)
            ab_timeline_advance(&tl, 1.0 / FPS);
        ab_timeline_sample(&tl, local);
        ab_pose_to_model(&skel, local, NULL, model);
        checksum += model[NJOINTS - 1].t.y;
        if (stream) {
            ab_pose_to_channels(&skel, local, k > 0 ? hint : NULL, values);
            if (!ab_bvh_writer_frame(&w, values, &err)) {
                fprintf(stderr, "bench_play: %s\n", err.msg);
                return 1;
            }
            memcpy(hint, values, sizeof values);
        }
    }
    if (stream && !ab_bvh_writer_end(&w, &err)) {
        fprintf(stderr, "bench_play: %s\n", err.msg);
        return 1;
    }
    double dt = now_s() - t0;
    if (stream)
        fclose(out.f);
    ab_timeline_free(&tl);
    printf("%-6s %5.1f min %7ld frames  %9.0f frames/s  %7.3f s  (checksum %.6g)", stream ? "stream" : "sample",
           (double)frames / FPS / 60.0, frames, (double)frames / dt, dt, checksum);
    fflush(stdout);
    return 0;
}

int main(void)
{
    build_character();
    printf("play: %d joints (%d channels), %d fps; an action every 1.5 s\n", NJOINTS,
           skel.nchannels, FPS);
    printf("sample = timeline + interpolation + FK (target >= 200000 frames/s); "
           "stream = sample + Euler + BVH to /dev/null\n");
    int status = 0;
    for (int s = 0; s < 2; s++) {
        for (int m = 0; m < 2; m++) {
            long frames = (m == 0 ? 1L : 10L) * 60 * FPS;
            fflush(stdout);
            pid_t pid = fork();
            if (pid < 0) {
                perror("fork");
                return 1;
            }
            if (pid == 0)
                _exit(run(frames, s == 1));
            int st;
            struct rusage ru;
            if (wait4(pid, &st, 0, &ru) < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
                printf("\nbench_play: run failed\n");
                status = 1;
                continue;
            }
            printf("  peak RSS %.1f MB\n", (double)ru.ru_maxrss / 1024.0);
        }
    }
    return status;
}
