/* anim-bake positions: world-space joint positions as JSON, in the shape of
 * ../shared/tools/crosscheck (Blender, three.js and Assimp dumps). */
#include <getopt.h>
#include <string.h>

#include "cmd/cli.h"
#include "cmd/commands.h"
#include "cmd/options.h"
#include "core/bvh.h"
#include "core/jsonw.h"
#include "core/posjson.h"
#include "core/worldpos.h"

#define DEFAULT_FRAMES "0,1,mid,last"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: anim-bake positions FILE.bvh [--frames SEL] [-o OUT.json] [-q]\n"
            "\n"
            "World-space joint positions (the file's axes and units, root translation\n"
            "included) as JSON: {\"frames\": {\"<i>\": {\"<joint>\": [x,y,z]}}}, End Sites\n"
            "as \"<parent>.End\". FILE '-' reads standard input.\n"
            "\n"
            "  -f, --frames SEL   frames to print: 0,1,mid,last (default; frames past the\n"
            "                     end of a short clip are left out), all, a:b[:step],\n"
            "                     indices, comma-separated; 0-based\n"
            "  -o, --output FILE  write here ('-' = standard output, the default)\n"
            "  -q, --quiet        no warnings\n"
            "  -h, --help         this help\n");
}

/* The frames to print: the default list clipped to the clip, or the user's
 * selection (out of range is an error); duplicates are printed once. */
static bool pick_frames(const char *spec, long n, ab_frames *fr, ab_err *err)
{
    if (!spec) {
        fr->index = ab_mem_alloc(4 * sizeof *fr->index);
        if (!fr->index)
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
        long want[4] = {0, 1, n / 2, n - 1};
        fr->count = 0;
        for (int i = 0; i < 4; i++)
            if (want[i] >= 0 && want[i] < n)
                fr->index[fr->count++] = want[i];
    } else if (!ab_frames_resolve(spec, n, fr, err)) {
        return false;
    }
    /* Drop repeats, keeping the first occurrence: JSON keys must be unique. */
    unsigned char *seen = ab_mem_alloc((size_t)n + 1);
    if (!seen) {
        ab_frames_free(fr);
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
    }
    memset(seen, 0, (size_t)n + 1);
    long m = 0;
    for (long i = 0; i < fr->count; i++) {
        long f = fr->index[i];
        if (!seen[f]) {
            seen[f] = 1;
            fr->index[m++] = f;
        }
    }
    fr->count = m;
    ab_mem_free(seen);
    return true;
}

static bool write_positions(ab_out *out, const char *path, const ab_clip *c, const ab_frames *fr,
                            ab_arena *a, ab_err *err)
{
    ab_worldpos wp;
    if (!ab_worldpos_init(&wp, &c->skel, a, err))
        return false;
    ab_v3 *pos = ab_arena_array(a, (size_t)(c->skel.count > 0 ? c->skel.count : 1), sizeof *pos);
    if (!pos)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
    ab_jsonw w;
    if (!ab_jsonw_init(&w, out, err))
        return false;
    ab_posjson_head h = {.path = path,
                         .axes = "bvh",
                         .frame_time = c->frame_time,
                         .frames_declared = c->declared_frames,
                         .frames_loaded = c->frames,
                         .skel = &c->skel};
    ab_posjson_begin(&w, &h);
    for (long k = 0; k < fr->count; k++) {
        long f = fr->index[k];
        if (!ab_worldpos_frame_checked(&wp, ab_clip_frame(c, f), f, path, pos, err)) {
            ab_jsonw_discard(&w);
            return false;
        }
        ab_posjson_frame(&w, &h, f, pos);
    }
    ab_posjson_end(&w);
    return ab_jsonw_end(&w, err);
}

int cmd_positions(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"frames", required_argument, NULL, 'f'}, {"output", required_argument, NULL, 'o'},
        {"quiet", no_argument, NULL, 'q'},        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *frames = NULL, *outpath = "-";
    int opt;
    optind = 1;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":f:o:qh", longopts, NULL)) != -1) {
        switch (opt) {
        case 'f':
            if (!ab_frames_check(optarg))
                return ab_cli_usage_error("positions", "malformed frame selection '%s'", optarg);
            frames = optarg;
            break;
        case 'o':
            outpath = optarg;
            break;
        case 'q':
            ab_cli_quiet = true;
            break;
        case 'h':
            usage(stdout);
            return AB_EXIT_OK;
        default:
            return ab_opt_fail("positions", opt, argv, longopts);
        }
    }
    if (argc - optind != 1)
        return ab_cli_usage_error("positions", argc - optind < 1 ? "missing FILE.bvh"
                                                                 : "expected one FILE.bvh");
    const char *path = argv[optind];

    ab_err err;
    ab_cli_err_init(&err);
    ab_arena arena;
    ab_arena_init(&arena);
    ab_clip clip;
    ab_frames fr = {NULL, 0};
    ab_out out;
    int rc = AB_EXIT_FAIL;
    if (!ab_bvh_read_file(path, &arena, &clip, &err))
        goto done;
    if (!pick_frames(frames, clip.frames, &fr, &err)) {
        if (!err.path[0])
            snprintf(err.path, sizeof err.path, "%s", path);
        goto done;
    }
    if (!ab_out_open(&out, outpath, &err))
        goto done;
    if (!write_positions(&out, path, &clip, &fr, &arena, &err) || !ab_out_commit(&out, &err)) {
        ab_out_abort(&out);
        goto done;
    }
    rc = AB_EXIT_OK;
done:
    if (rc != AB_EXIT_OK)
        ab_cli_fail(&err);
    ab_frames_free(&fr);
    ab_arena_free(&arena);
    return rc;
}
