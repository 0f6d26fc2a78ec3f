/* FABRIK benchmark (issue protocol).
 *
 * Targets: every joint of the rest pose is bent by a random rotation of up
 * to 60 degrees (axis uniform on the sphere, angle uniform in [0, 60]; in the
 * limited runs clamped by the joint's limit), and the effector joints'
 * positions in that pose are the target set, so every set is reachable at
 * once. Limited runs limit every joint that has a bone: elliptical cones
 * (70/85/50/90 degrees) with a twist range of -40..45 degrees, and hinges of
 * +-150 degrees at the humanoid's knees and elbows. 1000 sets, tolerance 1e-3 units, the pose reset to
 * rest before each solve, 200,000 timed solves per case. Cases: a 4-bone
 * and a 10-bone chain (unit bones) and the reference humanoid
 * (thesis stand.bvh) with 2, 3, 4 and 5 effectors, each without and with
 * joint limits. Prints microseconds per solve and mean / p95 / max
 * iterations, then what the limits cost (each case's time with limits over
 * its time without). Time is CPU time of the solving thread (the wall-clock time
 * is printed beside it).
 *
 *   bench_fabrik [--solves N] [--sets N] [--bvh PATH] [--only TEXT] [--free|--limits] [--exact]
 * --only runs the cases whose name contains TEXT (for profiling); --exact
 * sets exact_math (sqrt and division, as on a CPU without AVX-512: see
 * core/rsqrt.h).
 * The humanoid comes from $AB_SHARED/testdata/thesis/... (AB_SHARED
 * defaults to ../shared); without it those cases are skipped. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/bvh.h"
#include "core/fabrik.h"
#include "core/rsqrt.h"

static uint64_t rng_state = 0x2545F4914F6CDD1Dull;
static double urand(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

static ab_quat random_bend(double max_angle)
{
    /* uniform axis on the sphere, angle uniform in [0, max] */
    double z = 2.0 * urand() - 1.0, t = 2.0 * AB_PI * urand(), r = sqrt(1.0 - z * z);
    ab_v3 axis = {r * cos(t), r * sin(t), z};
    return ab_quat_axis_angle(axis, max_angle * urand());
}

/* The machine is shared: time is this thread's CPU time (a solve that is
 * descheduled does not count the wait), wall time is printed beside it. */
static double now_sec(clockid_t clk)
{
    struct timespec ts;
    clock_gettime(clk, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static ab_skel make_chain(ab_arena *a, int bones)
{
    ab_skel s = {0};
    s.count = bones + 1;
    s.joints = ab_arena_array(a, (size_t)s.count, sizeof *s.joints);
    for (int i = 0; i < s.count; i++) {
        char *name = ab_arena_alloc(a, 16);
        snprintf(name, 16, "j%d", i);
        s.joints[i].name = name;
        s.joints[i].parent = i - 1;
        s.joints[i].offset = i ? ab_v3_make(0, 1, 0) : ab_v3_make(0, 0, 0);
        s.joints[i].rest_rot = ab_quat_identity();
        s.joints[i].rest_scale = ab_v3_make(1, 1, 1);
    }
    return s;
}

static int first_child(const ab_skel *s, int j)
{
    for (int c = j + 1; c < s->count; c++)
        if (s->joints[c].parent == j)
            return c;
    return -1;
}

/* Limits for every joint with a child: elliptical cones with a twist range;
 * the humanoid's knees and elbows are hinges. */
static void make_limits(const ab_skel *s, ab_joint_limit *lim, ab_limit_frame *fr)
{
    const double d = AB_DEG2RAD;
    for (int j = 0; j < s->count; j++) {
        ab_joint_limit l = {0};
        int c = first_child(s, j);
        const char *n = s->joints[j].name;
        if (c >= 0 && ab_v3_len(s->joints[c].offset) > 0) {
            ab_v3 bone = s->joints[c].offset;
            if (!strcmp(n, "rShin") || !strcmp(n, "lShin")) {
                l.type = AB_LIMIT_HINGE;
                l.axis = ab_v3_make(1, 0, 0);
                l.min = -150 * d;
                l.max = 150 * d;
            } else if (!strcmp(n, "rForeArm") || !strcmp(n, "lForeArm")) {
                l.type = AB_LIMIT_HINGE;
                l.axis = ab_v3_make(0, 0, 1);
                l.min = -150 * d;
                l.max = 150 * d;
            } else {
                l.type = AB_LIMIT_BALL;
                l.axis = bone;
                l.cone[AB_CONE_UP] = 70 * d;
                l.cone[AB_CONE_SIDE] = 85 * d;
                l.cone[AB_CONE_DOWN] = 50 * d;
                l.cone[AB_CONE_OTHER] = 90 * d;
                l.twist = 1;
                l.twist_min = -40 * d;
                l.twist_max = 45 * d;
            }
        }
        lim[j] = l;
        ab_err e;
        ab_err_clear(&e);
        ab_v3 bone = c >= 0 ? s->joints[c].offset : ab_v3_make(0, 0, 0);
        if (!ab_limit_prepare(&l, bone, j, &fr[j], &e)) {
            fprintf(stderr, "bench_fabrik: limit of %s: %s\n", n, e.msg);
            exit(1);
        }
    }
}

typedef struct bench_case {
    const char *name;
    const ab_skel *skel;
    int neff;
    int eff[5];
    int limited;
} bench_case;

static int cmp_int(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

static const char *only;
static int want_free = 1, want_limits = 1, exact_math = 0;

/* Runs one case and prints its line; returns microseconds per solve, or 0
 * when --only, --free or --limits leave it out. */
static double run_case(const bench_case *bc, int nsets, long nsolves)
{
    if ((only && !strstr(bc->name, only)) || (bc->limited ? !want_limits : !want_free))
        return 0.0;
    const ab_skel *s = bc->skel;
    int n = s->count;
    ab_arena a;
    ab_arena_init(&a);
    ab_xform *rest = ab_arena_array(&a, (size_t)n, sizeof *rest);
    ab_xform *work = ab_arena_array(&a, (size_t)n, sizeof *work);
    ab_xform *model = ab_arena_array(&a, (size_t)n, sizeof *model);
    ab_joint_limit *lim = ab_arena_array(&a, (size_t)n, sizeof *lim);
    ab_limit_frame *fr = ab_arena_array(&a, (size_t)n, sizeof *fr);
    ab_v3 *targets = ab_arena_array(&a, (size_t)nsets * 5, sizeof *targets);
    int *iters = malloc((size_t)nsolves * sizeof *iters);
    if (!iters) {
        fprintf(stderr, "bench_fabrik: out of memory\n");
        exit(1);
    }
    ab_pose_rest(s, rest);
    make_limits(s, lim, fr);
    for (int k = 0; k < nsets; k++) {
        for (int j = 0; j < n; j++) {
            ab_quat b = random_bend(60 * AB_DEG2RAD);
            if (bc->limited)
                b = ab_limit_clamp(&fr[j], b);
            work[j] = rest[j];
            work[j].r = ab_quat_mul(b, s->joints[j].rest_rot);
        }
        ab_pose_to_model(s, work, NULL, model);
        for (int e = 0; e < bc->neff; e++)
            targets[k * 5 + e] = model[bc->eff[e]].t;
    }
    ab_fabrik_effector eff[5];
    memset(eff, 0, sizeof eff);
    for (int e = 0; e < bc->neff; e++)
        eff[e].joint = bc->eff[e];
    ab_fabrik_stats st;
    ab_fabrik_job job = {0};
    job.skel = s;
    job.pose = work;
    job.effectors = eff;
    job.neffectors = bc->neff;
    job.limits = bc->limited ? lim : NULL;
    job.nlimits = bc->limited ? n : 0;
    job.tolerance = 1e-3;
    job.exact_math = exact_math;
    job.out_pose = work;
    job.out_count = n;
    job.out_stats = &st;
    ab_fabrik_plan *plan;
    ab_err err;
    ab_err_clear(&err);
    if (!ab_fabrik_plan_build(&job, &a, &plan, &err)) {
        fprintf(stderr, "bench_fabrik: %s: %s\n", bc->name, err.msg);
        exit(1);
    }
    long reached = 0;
    double t0 = now_sec(CLOCK_THREAD_CPUTIME_ID), w0 = now_sec(CLOCK_MONOTONIC);
    for (long i = 0; i < nsolves; i++) {
        int k = (int)(i % nsets);
        for (int e = 0; e < bc->neff; e++)
            eff[e].target = targets[k * 5 + e];
        memcpy(work, rest, (size_t)n * sizeof *work);
        if (!ab_fabrik_run(&job, plan, &err)) {
            fprintf(stderr, "bench_fabrik: %s: %s\n", bc->name, err.msg);
            exit(1);
        }
        iters[i] = st.iterations;
        reached += st.reached == bc->neff;
    }
    double dt = now_sec(CLOCK_THREAD_CPUTIME_ID) - t0, dw = now_sec(CLOCK_MONOTONIC) - w0;
    double mean = 0;
    for (long i = 0; i < nsolves; i++)
        mean += iters[i];
    mean /= (double)nsolves;
    qsort(iters, (size_t)nsolves, sizeof *iters, cmp_int);
    int p95 = iters[(long)(0.95 * (double)(nsolves - 1))];
    int mx = iters[nsolves - 1];
    printf("%-24s %-6s %7.3f us (wall %7.3f)  iterations mean %5.2f  p95 %3d  max %3d  "
           "reached %5.1f%%\n",
           bc->name, bc->limited ? "limits" : "free", dt * 1e6 / (double)nsolves,
           dw * 1e6 / (double)nsolves, mean, p95, mx, 100.0 * (double)reached / (double)nsolves);
    fflush(stdout);
    free(iters);
    ab_arena_free(&a);
    return dt * 1e6 / (double)nsolves;
}

/* What the limits cost: each case's time with limits over its time
 * without (both run). */
static void print_costs(const char *const *names, double us[2][4], int n)
{
    for (int k = 0; k < n; k++)
        if (us[0][k] > 0 && us[1][k] > 0)
            printf("%-24s limits cost %.2fx the free solve\n", names[k], us[1][k] / us[0][k]);
    fflush(stdout);
}

int main(int argc, char **argv)
{
    long nsolves = 200000;
    int nsets = 1000;
    const char *bvh = NULL;
    char pathbuf[1024];
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--solves") && i + 1 < argc)
            nsolves = atol(argv[++i]);
        else if (!strcmp(argv[i], "--sets") && i + 1 < argc)
            nsets = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--bvh") && i + 1 < argc)
            bvh = argv[++i];
        else if (!strcmp(argv[i], "--only") && i + 1 < argc)
            only = argv[++i];
        else if (!strcmp(argv[i], "--free"))
            want_limits = 0;
        else if (!strcmp(argv[i], "--limits"))
            want_free = 0;
        else if (!strcmp(argv[i], "--exact"))
            exact_math = 1;
        else {
            fprintf(stderr, "usage: bench_fabrik [--solves N] [--sets N] [--bvh PATH] [--only TEXT] "
                            "[--free|--limits] [--exact]\n");
            return 2;
        }
    }
    if (nsolves < 1 || nsets < 1) {
        fprintf(stderr, "bench_fabrik: --solves and --sets must be positive\n");
        return 2;
    }
    if (!bvh) {
        const char *root = getenv("AB_SHARED");
        snprintf(pathbuf, sizeof pathbuf,
                 "%s/testdata/thesis/animations/protagonist/keyframes/stand.bvh",
                 root ? root : "../shared");
        bvh = pathbuf;
    }
    ab_arena a;
    ab_arena_init(&a);
    ab_skel c4 = make_chain(&a, 4), c10 = make_chain(&a, 10);
    printf("fabrik: %d target sets, %ld solves per case, tolerance 1e-3, %s square roots\n", nsets,
           nsolves,
           exact_math ? "exact" : ab_rsqrt_fast_available() ? "fast (AVX-512)" : "exact (no AVX-512)");
    const char *chains[2] = {"chain 4 bones", "chain 10 bones"};
    double us[2][4] = {{0}};
    for (int lim = 0; lim < 2; lim++) {
        bench_case b4 = {chains[0], &c4, 1, {4}, lim};
        bench_case b10 = {chains[1], &c10, 1, {10}, lim};
        us[lim][0] = run_case(&b4, nsets, nsolves);
        us[lim][1] = run_case(&b10, nsets, nsolves);
    }
    print_costs(chains, us, 2);
    ab_clip clip;
    ab_err err;
    ab_err_clear(&err);
    if (!ab_bvh_read_file(bvh, &a, &clip, &err)) {
        printf("humanoid cases skipped: %s: %s\n", bvh, err.msg);
        ab_arena_free(&a);
        return 0;
    }
    const ab_skel *h = &clip.skel;
    int rh = ab_skel_find(h, "rHand"), lh = ab_skel_find(h, "lHand");
    int rf = ab_skel_find(h, "rFoot"), lf = ab_skel_find(h, "lFoot"), hd = ab_skel_find(h, "head");
    if (rh < 0 || lh < 0 || rf < 0 || lf < 0 || hd < 0) {
        fprintf(stderr, "bench_fabrik: %s is not the reference humanoid\n", bvh);
        return 1;
    }
    const char *humans[4] = {"humanoid 2 (hands)", "humanoid 3 (+head)", "humanoid 4 (hands+feet)",
                             "humanoid 5 (all)"};
    for (int lim = 0; lim < 2; lim++) {
        bench_case hc[4] = {
            {humans[0], h, 2, {rh, lh}, lim},
            {humans[1], h, 3, {rh, lh, hd}, lim},
            {humans[2], h, 4, {rh, lh, rf, lf}, lim},
            {humans[3], h, 5, {rh, lh, rf, lf, hd}, lim},
        };
        for (int k = 0; k < 4; k++)
            us[lim][k] = run_case(&hc[k], nsets, nsolves);
    }
    print_costs(humans, us, 4);
    ab_arena_free(&a);
    return 0;
}
