/* BVH throughput: parse and write a ~200 MB clip made of CMU 01_01 frames
 * repeated, with peak memory, and Assimp's BVH import (C API, no
 * post-processing) of the same kind of file side by side.
 *
 * Environment: AB_BENCH_MB (default 200) sizes the big file,
 * AB_BENCH_ASSIMP_MB (default 20) the file of the comparison row (Assimp
 * reads about 10 MB/s here, so 200 MB would take minutes over three runs);
 * both readers read that same file. Temporary files go to TMPDIR (/tmp). */
#define _DEFAULT_SOURCE 1 /* wait4 */

#include <assimp/cimport.h>
#include <assimp/scene.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "core/bvh.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static double peak_rss_mb(int who)
{
    struct rusage r;
    getrusage(who, &r);
    return (double)r.ru_maxrss / 1024.0; /* KiB on Linux */
}

static const char *source_clip(void)
{
    static char buf[1024];
    const char *cands[] = {"/usr/share/assimp/models/BVH/01_01.bvh", NULL};
    for (int i = 0; cands[i]; i++)
        if (access(cands[i], R_OK) == 0)
            return cands[i];
    const char *shared = getenv("AB_SHARED");
    snprintf(buf, sizeof buf, "%s/testdata/cmu/01_01_first240.bvh", shared ? shared : "../shared");
    return access(buf, R_OK) == 0 ? buf : NULL;
}

/* The source's header with "Frames:" set to the new count, then its frame
 * lines repeated until the text reaches `mb` megabytes. */
static char *build_clip(const char *src, size_t src_len, double mb, size_t *len, long *frames)
{
    const char *fr = strstr(src, "Frames:");
    const char *ft = fr ? strstr(fr, "Frame Time:") : NULL;
    if (!ft)
        return NULL;
    const char *data = strchr(ft, '\n') + 1;
    size_t dlen = (size_t)(src + src_len - data);
    long per = 0;
    for (const char *p = data; p < src + src_len; p++)
        per += *p == '\n';
    size_t reps = (size_t)(mb * 1e6 / (double)dlen) + 1;
    *frames = per * (long)reps;
    size_t cap = (size_t)(fr - src) + 64 + (size_t)(src + src_len - ft) + reps * dlen;
    char *b = malloc(cap);
    if (!b)
        return NULL;
    size_t n = (size_t)(fr - src);
    memcpy(b, src, n);
    n += (size_t)sprintf(b + n, "Frames: %ld\n", *frames);
    size_t ftlen = (size_t)(data - ft);
    memcpy(b + n, ft, ftlen);
    n += ftlen;
    for (size_t r = 0; r < reps; r++) {
        memcpy(b + n, data, dlen);
        n += dlen;
    }
    *len = n;
    return b;
}

static bool save(const char *path, const char *b, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return false;
    bool ok = fwrite(b, 1, n, f) == n;
    return fclose(f) == 0 && ok;
}

static void die(const ab_err *e)
{
    char buf[2048];
    fputs(ab_err_format(e, buf, sizeof buf), stderr);
    exit(1);
}

/* Best of `runs` parses of the bytes in memory; the clip of the last run is
 * kept in *c (arena a). Cold: a fresh arena every run, so the clip's memory
 * is touched for the first time (page faults included), as in a one-shot
 * command. Warm: one arena whose first block holds everything, reset
 * between runs, so the memory is already mapped: the parser's own speed. */
static double time_parse(const char *b, size_t n, int runs, bool warm, ab_arena *a, ab_clip *c)
{
    double best = 1e30;
    ab_arena_init(a);
    if (warm)
        a->block_size = n * 2 + ((size_t)64 << 20);
    for (int r = 0; r < runs + warm; r++) {
        if (warm)
            ab_arena_reset(a);
        else
            ab_arena_free(a);
        ab_err e = {0};
        double t0 = now_s();
        if (!ab_bvh_read(b, n, "bench.bvh", a, c, &e))
            die(&e);
        double dt = now_s() - t0;
        if (dt < best && !(warm && r == 0)) /* warm: the first run maps the memory */
            best = dt;
    }
    return best;
}

static double time_write(const ab_clip *c, const char *path, int runs, bool keep)
{
    double best = 1e30;
    for (int r = 0; r < runs; r++) {
        ab_out o;
        ab_err e = {0};
        if (strcmp(path, "/dev/null") == 0) {
            /* ab_out's temporary-file dance cannot happen in /dev: write
             * straight to the device through the same ab_out_write path. */
            memset(&o, 0, sizeof o);
            o.f = fopen(path, "wb");
            if (!o.f)
                return -1;
        } else if (!ab_out_open(&o, path, &e)) {
            die(&e);
        }
        double t0 = now_s();
        if (!ab_bvh_write_clip(&o, c, NULL, &e))
            die(&e);
        fflush(o.f);
        double dt = now_s() - t0;
        if (dt < best)
            best = dt;
        if (strcmp(path, "/dev/null") == 0)
            fclose(o.f);
        else if (keep && r == runs - 1) {
            if (!ab_out_commit(&o, &e))
                die(&e);
        } else {
            ab_out_abort(&o);
        }
    }
    return best;
}

/* One import in a fresh child process, so each reader starts cold (as a
 * command-line run does) and its memory is measured on its own. */
typedef bool (*import_fn)(const char *path);

static bool import_animbake(const char *path)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_clip c;
    ab_err e = {0};
    bool ok = ab_bvh_read_file(path, &a, &c, &e) && c.frames > 0;
    ab_arena_free(&a);
    return ok;
}

static bool import_assimp(const char *path)
{
    const struct aiScene *s = aiImportFile(path, 0);
    if (!s)
        fprintf(stderr, "assimp: %s\n", aiGetErrorString());
    bool ok = s && s->mNumAnimations > 0;
    aiReleaseImport(s);
    return ok;
}

static bool run_child(import_fn fn, const char *path, double *secs, double *rss_mb)
{
    int fd[2];
    if (pipe(fd) != 0)
        return false;
    pid_t pid = fork();
    if (pid == 0) {
        close(fd[0]);
        double t0 = now_s();
        bool ok = fn(path);
        double msg[2] = {ok ? 1.0 : 0.0, now_s() - t0};
        ssize_t w = write(fd[1], msg, sizeof msg);
        _exit(w == (ssize_t)sizeof msg ? 0 : 1);
    }
    close(fd[1]);
    double msg[2] = {0, 0};
    ssize_t got = pid > 0 ? read(fd[0], msg, sizeof msg) : -1;
    close(fd[0]);
    int status;
    struct rusage ru;
    if (pid < 0 || wait4(pid, &status, 0, &ru) < 0)
        return false;
    *secs = msg[1];
    *rss_mb = (double)ru.ru_maxrss / 1024.0;
    return got == (ssize_t)sizeof msg && msg[0] == 1.0 && WIFEXITED(status) &&
           WEXITSTATUS(status) == 0;
}

/* Best of `runs` child runs. */
static bool best_child(import_fn fn, const char *path, int runs, double *secs, double *rss_mb)
{
    *secs = 1e30;
    *rss_mb = 0;
    for (int r = 0; r < runs; r++) {
        double t, m;
        if (!run_child(fn, path, &t, &m))
            return false;
        if (t < *secs)
            *secs = t;
        if (m > *rss_mb)
            *rss_mb = m;
    }
    return true;
}

int main(void)
{
    const char *env = getenv("AB_BENCH_MB");
    double mb = env ? atof(env) : 200;
    env = getenv("AB_BENCH_ASSIMP_MB");
    double amb = env ? atof(env) : 20;
    const char *tmp = getenv("TMPDIR");
    if (!tmp)
        tmp = "/tmp";
    const char *src = source_clip();
    if (!src) {
        printf("bench_bvh: no source clip (assimp-testmodels or ../shared); skipped\n");
        return 0;
    }
    char *srcb;
    size_t srcn;
    ab_err e = {0};
    if (!ab_file_read(src, AB_IO_MAX_FILE, &srcb, &srcn, &e))
        die(&e);

    size_t n;
    long frames;
    char *big = build_clip(srcb, srcn, mb, &n, &frames);
    if (!big) {
        fprintf(stderr, "bench_bvh: cannot build the clip\n");
        return 1;
    }
    char path[1024], out[1024], small_path[1024];
    snprintf(path, sizeof path, "%s/ab-bench-%d.bvh", tmp, (int)getpid());
    snprintf(out, sizeof out, "%s/ab-bench-%d-out.bvh", tmp, (int)getpid());
    snprintf(small_path, sizeof small_path, "%s/ab-bench-%d-small.bvh", tmp, (int)getpid());
    if (!save(path, big, n)) {
        fprintf(stderr, "bench_bvh: cannot write %s\n", path);
        return 1;
    }
    double in_mb = (double)n / 1e6;
    printf("bench_bvh: %s frames repeated: %.1f MB, %ld frames\n", src, in_mb, frames);
    double rss_before = peak_rss_mb(RUSAGE_SELF);

    ab_arena a;
    ab_clip c;
    double t_warm = time_parse(big, n, 3, true, &a, &c);
    ab_arena_free(&a);
    double tp = time_parse(big, n, 3, false, &a, &c);
    double values_mb = (double)c.frames * c.skel.nchannels * sizeof(double) / 1e6;
    double rss_parse = peak_rss_mb(RUSAGE_SELF);
    printf("  parse (ab_bvh_read, bytes in memory, best of 3):\n");
    printf("    warm (arena memory reused):               %8.1f MB/s  (%.3f s)\n", in_mb / t_warm,
           t_warm);
    printf("    cold (fresh arena: first touch of %.0f MB): %8.1f MB/s  (%.3f s)\n", values_mb,
           in_mb / tp, tp);
    printf("  memory: input %.1f MB + clip values %.1f MB (arena %.1f MB); peak RSS %.1f MB "
           "(%.1f MB before parsing)\n",
           in_mb, values_mb, (double)a.allocated / 1e6, rss_parse, rss_before);
    free(big);

    double tw = time_write(&c, out, 1, true);
    struct stat st;
    double out_mb = stat(out, &st) == 0 ? (double)st.st_size / 1e6 : 0;
    double tn = time_write(&c, "/dev/null", 3, false);
    double tf = time_write(&c, out, 3, false);
    remove(out);
    printf("  write (ab_bvh_write_clip, precision 6, best of 3): %8.1f MB/s to /dev/null, "
           "%.1f MB/s to a file (page cache, no fsync)  (%.1f MB)\n",
           out_mb / tn, out_mb / (tf < tw ? tf : tw), out_mb);
    printf("  peak RSS after writing: %.1f MB\n", peak_rss_mb(RUSAGE_SELF));
    ab_arena_free(&a);

    /* Comparison row: both readers on the same smaller file, from disk
     * (page cache), including the file read. */
    size_t sn;
    long sframes;
    char *small = build_clip(srcb, srcn, amb, &sn, &sframes);
    ab_mem_free(srcb);
    if (!small || !save(small_path, small, sn)) {
        fprintf(stderr, "bench_bvh: cannot write %s\n", small_path);
        return 1;
    }
    free(small);
    double smb = (double)sn / 1e6;
    double ours, ours_rss, theirs, theirs_rss;
    if (!best_child(import_animbake, small_path, 3, &ours, &ours_rss) ||
        !best_child(import_assimp, small_path, 3, &theirs, &theirs_rss)) {
        printf("  comparison: an import of %s failed\n", small_path);
        remove(small_path);
        remove(path);
        return 1;
    }
    printf("  comparison on a %.1f MB file (%ld frames; Assimp is too slow for %.0f MB), each "
           "import in a fresh process, best of 3:\n",
           smb, sframes, mb);
    printf("    anim-bake ab_bvh_read_file:    %8.1f MB/s, peak RSS %.1f MB\n", smb / ours,
           ours_rss);
    printf("    Assimp aiImportFile(path, 0):  %8.1f MB/s, peak RSS %.1f MB\n", smb / theirs,
           theirs_rss);
    printf("    ratio anim-bake / Assimp: %.1fx\n", theirs / ours);
    remove(small_path);
    remove(path);
    return 0;
}
