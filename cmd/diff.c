/* anim-bake diff: compares two files, exit status as cmp(1): 0 same within
 * tolerance, 1 different, 2 trouble. The comparison is picked by the files'
 * type (kinds[] below, matched on any operand's extension); BVH, the
 * default, compares world-space joint positions. */
#include <getopt.h>
#include <string.h>
#include <strings.h>

#include "cmd/cli.h"
#include "cmd/commands.h"
#include "cmd/diff_image.h"
#include "cmd/options.h"
#include "core/bvh.h"
#include "core/jsonw.h"
#include "core/posdiff.h"

/* Exit status for trouble (cmp's 2; the same number as a usage error). */
#define DIFF_TROUBLE 2
/* Default: 1e-4 (file units) */
#define DIFF_DEFAULT_TOL 1e-4

static void usage(FILE *f)
{
    fprintf(f,
            "usage: anim-bake diff A.bvh B.bvh [--tol T] [--json] [-q]\n"
            "\n"
            "Compares the world-space positions of every joint in every frame, joints\n"
            "matched by name. Exit 0 when every distance is within T, 1 when the files\n"
            "differ (a distance above T, a joint in one file only, or different frame\n"
            "counts), 2 on trouble (unreadable or malformed file, usage error).\n"
            "One of the files may be '-' (standard input).\n"
            "\n"
            "  --tol T      absolute tolerance in the files' units (default 1e-4)\n"
            "  --json       print the result as JSON\n"
            "  -q, --quiet  no warnings\n"
            "  -h, --help   this help\n");
}

static int trouble(const ab_err *e)
{
    ab_cli_fail(e);
    return DIFF_TROUBLE;
}

static void print_text(const char *pa, const char *pb, const ab_clip *a, const ab_clip *b,
                       const ab_posdiff *d, double tol, bool differ)
{
    if (d->frames_a != d->frames_b)
        printf("frame counts differ: %s has %ld, %s has %ld (compared the first %ld)\n", pa,
               d->frames_a, pb, d->frames_b, d->frames_compared);
    for (int i = 0; i < a->skel.count; i++)
        if (d->match_a[i] < 0)
            printf("joint '%s' is only in %s\n", a->skel.joints[i].name, pa);
    for (int i = 0; i < b->skel.count; i++)
        if (d->match_b[i] < 0)
            printf("joint '%s' is only in %s\n", b->skel.joints[i].name, pb);
    if (d->worst_joint >= 0) {
        /* enough digits that a distance past the tolerance does not read
         * as equal to it */
        int digits = 9;
        char m[40], t[40];
        for (;; digits++) {
            snprintf(m, sizeof m, "%.*g", digits, d->max);
            snprintf(t, sizeof t, "%.*g", digits, tol);
            if (digits >= 17 || d->max == tol || strcmp(m, t) != 0)
                break;
        }
        printf("%s %s %s: max distance %s at joint '%s' frame %ld (tolerance %s)\n", pa, pb,
               differ ? "differ" : "agree", m, a->skel.joints[d->worst_joint].name,
               d->worst_frame, t);
    } else
        printf("%s %s %s: no joint in common (tolerance %g)\n", pa, pb,
               differ ? "differ" : "agree", tol);
}

static bool print_json(const char *pa, const char *pb, const ab_clip *a, const ab_clip *b,
                       const ab_posdiff *d, double tol, bool differ, ab_err *err)
{
    ab_out out;
    ab_jsonw w;
    if (!ab_out_open(&out, "-", err) || !ab_jsonw_init(&w, &out, err))
        return false;
    ab_jsonw_obj_begin(&w);
    ab_jsonw_key(&w, "tool");
    ab_jsonw_str(&w, "anim-bake");
    ab_jsonw_key(&w, "a");
    ab_jsonw_str(&w, pa);
    ab_jsonw_key(&w, "b");
    ab_jsonw_str(&w, pb);
    ab_jsonw_key(&w, "tol");
    ab_jsonw_num(&w, tol);
    ab_jsonw_key(&w, "differ");
    ab_jsonw_bool(&w, differ);
    ab_jsonw_key(&w, "frames");
    ab_jsonw_arr_begin(&w);
    ab_jsonw_int(&w, d->frames_a);
    ab_jsonw_int(&w, d->frames_b);
    ab_jsonw_arr_end(&w);
    ab_jsonw_key(&w, "frames_compared");
    ab_jsonw_int(&w, d->frames_compared);
    ab_jsonw_key(&w, "joints_compared");
    ab_jsonw_int(&w, d->joints_compared);
    ab_jsonw_key(&w, "max");
    ab_jsonw_num(&w, d->max);
    ab_jsonw_key(&w, "worst_joint");
    if (d->worst_joint >= 0)
        ab_jsonw_str(&w, a->skel.joints[d->worst_joint].name);
    else
        ab_jsonw_null(&w);
    ab_jsonw_key(&w, "worst_frame");
    if (d->worst_frame >= 0)
        ab_jsonw_int(&w, d->worst_frame);
    else
        ab_jsonw_null(&w);
    ab_jsonw_key(&w, "only_in_a");
    ab_jsonw_arr_begin(&w);
    for (int i = 0; i < a->skel.count; i++)
        if (d->match_a[i] < 0)
            ab_jsonw_str(&w, a->skel.joints[i].name);
    ab_jsonw_arr_end(&w);
    ab_jsonw_key(&w, "only_in_b");
    ab_jsonw_arr_begin(&w);
    for (int i = 0; i < b->skel.count; i++)
        if (d->match_b[i] < 0)
            ab_jsonw_str(&w, b->skel.joints[i].name);
    ab_jsonw_arr_end(&w);
    ab_jsonw_key(&w, "joints");
    ab_jsonw_obj_begin(&w);
    for (int i = 0; i < a->skel.count; i++) {
        if (d->match_a[i] < 0)
            continue;
        ab_jsonw_key(&w, a->skel.joints[i].name);
        ab_jsonw_num(&w, d->joint_max[i]);
    }
    ab_jsonw_obj_end(&w);
    ab_jsonw_obj_end(&w);
    ab_jsonw_newline(&w);
    return ab_jsonw_end(&w, err) && ab_out_commit(&out, err);
}

static int diff_bvh(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"tol", required_argument, NULL, 't'},
        {"json", no_argument, NULL, 'j'},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    double tol = DIFF_DEFAULT_TOL;
    bool json = false;
    int opt;
    optind = 1;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":qh", longopts, NULL)) != -1) {
        switch (opt) {
        case 't':
            if (!ab_cli_double(optarg, 0, HUGE_VAL, &tol))
                return ab_cli_usage_error("diff", "--tol wants a number >= 0, not '%s'", optarg);
            break;
        case 'j':
            json = true;
            break;
        case 'q':
            ab_cli_quiet = true;
            break;
        case 'h':
            usage(stdout);
            return AB_EXIT_OK;
        default:
            return ab_opt_fail("diff", opt, argv, longopts);
        }
    }
    if (argc - optind != 2)
        return ab_cli_usage_error("diff", "expected two files, A.bvh and B.bvh");
    const char *pa = argv[optind], *pb = argv[optind + 1];
    if (strcmp(pa, "-") == 0 && strcmp(pb, "-") == 0)
        return ab_cli_usage_error("diff", "only one of the files can be standard input");

    ab_err err;
    ab_cli_err_init(&err);
    ab_arena arena;
    ab_arena_init(&arena);
    ab_clip a, b;
    ab_posdiff d;
    int rc;
    if (!ab_bvh_read_file(pa, &arena, &a, &err) || !ab_bvh_read_file(pb, &arena, &b, &err) ||
        !ab_posdiff_run(&a, pa, &b, pb, &arena, &d, &err)) {
        rc = trouble(&err);
    } else {
        bool differ = ab_posdiff_differs(&d, tol);
        rc = differ ? AB_EXIT_FAIL : AB_EXIT_OK;
        if (json) {
            if (!print_json(pa, pb, &a, &b, &d, tol, differ, &err))
                rc = trouble(&err);
        } else {
            print_text(pa, pb, &a, &b, &d, tol, differ);
            if (fflush(stdout) != 0) {
                ab_err_set(&err, AB_E_IO, "-", 0, 0, "write error");
                rc = trouble(&err);
            }
        }
    }
    ab_arena_free(&arena);
    return rc;
}

/* File kinds by extension of either operand; the first entry is the
 * default. Another kind (images) adds an entry with its own entry point,
 * which parses its own options. */
static const struct {
    const char *ext;
    int (*run)(int argc, char **argv);
} kinds[] = {
    {".bvh", diff_bvh},
    {".png", ab_cmd_diff_images},
    {".exr", ab_cmd_diff_images},
};

static bool has_ext(const char *s, const char *ext)
{
    size_t n = strlen(s), e = strlen(ext);
    return n > e && strcasecmp(s + n - e, ext) == 0;
}

int cmd_diff(int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        if (argv[i][0] == '-' && argv[i][1] != '\0')
            continue; /* an option, not a file */
        for (size_t k = 0; k < sizeof kinds / sizeof kinds[0]; k++)
            if (has_ext(argv[i], kinds[k].ext))
                return kinds[k].run(argc, argv);
    }
    return kinds[0].run(argc, argv);
}
