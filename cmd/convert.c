/* anim-bake convert: re-encodes a BVH clip (rotation order, frame rate,
 * trimming, scale, up axis, channel layout, precision) through the streaming
 * BVH writer. The work itself is core/convert.c. */
#include <getopt.h>
#include <string.h>

#include "cmd/cli.h"
#include "cmd/commands.h"
#include "cmd/model_cmds.h"
#include "cmd/options.h"
#include "core/bvh.h"
#include "core/convert.h"
#include "core/worldpos.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: anim-bake convert IN.bvh -o OUT.bvh [--order keep|XYZ|XZY|YXZ|YZX|ZXY|ZYX]\n"
            "                 [--fps N] [--frames a:b] [--scale S] [--axes z2y|y2z]\n"
            "                 [--channels keep|root-only|all] [--precision N] [-q]\n"
            "       anim-bake convert MODEL --clip NAME|all -o OUT.bvh|DIR/ [--fps N]\n"
            "                 [--file-axes] [--positions FILE.json] [--precision N] [-q]\n"
            "\n"
            "Reads IN, transforms the motion and writes OUT atomically ('-' = standard\n"
            "input / output). With no option but -o the file is written back unchanged\n"
            "to the printed precision. A rigged model (FBX, glTF, Collada, ...) has its\n"
            "clips written as BVH: one, or every one into DIR/ (see anim-bake info MODEL).\n"
            "\n"
            "  -o, --output FILE    the BVH to write (required)\n"
            "  --order ORDER        re-express every rotation in ORDER (default keep:\n"
            "                       each joint's own order)\n"
            "  --fps N              resample to N frames per second (integer or\n"
            "                       rational, 30000/1001); slerp between frames\n"
            "  --frames a:b[:step]  keep source frames a..b-1 (0-based, before --fps)\n"
            "  --scale S            multiply OFFSETs and position channels by S > 0\n"
            "  --axes z2y|y2z       rotate the motion from Z-up to Y-up or back\n"
            "  --channels LAYOUT    keep (default), root-only (6 on the root, 3 rotations\n"
            "                       elsewhere), all (6 on every joint)\n"
            "  --precision N        digits after the decimal point, 0..15 (default 6)\n"
            "  --clip NAME|all      a model's clip (its name, or the part after the last\n"
            "                       '|'), or all of them\n"
            "  --file-axes          a model clip in the file's axes, not the skeleton's\n"
            "  --positions FILE     also the model's own joint positions, as JSON\n"
            "  -q, --quiet          no warnings\n"
            "  -h, --help           this help\n");
}

/* v as written with `precision` decimals (near enough for the warning). */
static double written(double v, int precision)
{
    double k = pow(10.0, precision);
    return nearbyint(v * k) / k;
}

/* An OFFSET (a bone) that the written decimals change by more than this
 * share of its length: the file's skeleton is not the one converted. */
#define OFFSET_LOSS 1e-3

/* Warns when the written precision loses bones: an OFFSET that rounds to
 * zero or far from its length (a skeleton in small units, or scaled down). */
static void warn_offset_loss(const ab_skel *s, int precision, const char *path, ab_err *err)
{
    int lossy = 0, worst = -1;
    double worst_share = 0;
    for (int j = 0; j < s->count; j++) {
        ab_v3 o = s->joints[j].offset;
        double len = ab_v3_len(o);
        if (!(len > 0))
            continue;
        ab_v3 r = {written(o.x, precision), written(o.y, precision), written(o.z, precision)};
        double share = ab_v3_dist(o, r) / len;
        if (share > OFFSET_LOSS) {
            lossy++;
            if (share > worst_share)
                worst_share = share, worst = j;
        }
    }
    if (lossy)
        ab_warn(err, path, 0, 0,
                "%d OFFSET%s change by more than %g of their length at --precision %d (joint '%s' "
                "by %.3g%%): raise --precision",
                lossy, lossy == 1 ? "" : "s", OFFSET_LOSS, precision, s->joints[worst].name,
                100.0 * worst_share);
}

static bool write_clip(ab_out *out, ab_convert *cv, int precision, const char *path, ab_arena *a,
                       ab_err *err)
{
    ab_bvh_write_opts wo = {precision, 1};
    ab_bvh_writer w;
    ab_worldpos wp;
    size_t nj = (size_t)(cv->skel.count > 0 ? cv->skel.count : 1);
    double *values = ab_arena_array(a, (size_t)(cv->skel.nchannels > 0 ? cv->skel.nchannels : 1),
                                    sizeof *values);
    ab_v3 *pos = ab_arena_array(a, nj, sizeof *pos);
    if (!values || !pos)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
    if (!ab_worldpos_init(&wp, &cv->skel, a, err))
        return false;
    warn_offset_loss(&cv->skel, precision, path, err);
    if (!ab_bvh_writer_begin(&w, out, &cv->skel, cv->frames, cv->frame_time, &wo, err))
        return false;
    for (long k = 0; k < cv->frames; k++) {
        /* every frame written must be one the readers take: joint
         * positions that add up past the largest number are refused */
        if (!ab_convert_frame(cv, values, err) ||
            !ab_worldpos_frame_checked(&wp, values, k, path, pos, err) ||
            !ab_bvh_writer_frame(&w, values, err)) {
            ab_bvh_writer_discard(&w);
            return false;
        }
    }
    return ab_bvh_writer_end(&w, err);
}

int cmd_convert(int argc, char **argv)
{
    if (ab_model_cmd_wants_convert(argc, argv)) /* clips of a rigged model */
        return ab_model_cmd_convert(argc, argv);
    enum { O_ORDER = 256, O_FPS, O_FRAMES, O_SCALE, O_AXES, O_CHANNELS, O_PRECISION };
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"order", required_argument, NULL, O_ORDER},
        {"fps", required_argument, NULL, O_FPS},
        {"frames", required_argument, NULL, O_FRAMES},
        {"scale", required_argument, NULL, O_SCALE},
        {"axes", required_argument, NULL, O_AXES},
        {"channels", required_argument, NULL, O_CHANNELS},
        {"precision", required_argument, NULL, O_PRECISION},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    ab_convert_opts co;
    memset(&co, 0, sizeof co);
    const char *outpath = NULL, *frames = NULL;
    long precision = 6;
    int opt;
    optind = 1;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":o:qh", longopts, NULL)) != -1) {
        switch (opt) {
        case 'o':
            outpath = optarg;
            break;
        case O_ORDER:
            if (strcmp(optarg, "keep") == 0)
                co.reorder = false;
            else if (ab_order_parse(optarg, &co.order))
                co.reorder = true;
            else
                return ab_cli_usage_error("convert",
                                          "--order wants keep, XYZ, XZY, YXZ, YZX, ZXY or ZYX, "
                                          "not '%s'", optarg);
            break;
        case O_FPS:
            if (!ab_rate_parse(optarg, &co.fps))
                return ab_cli_usage_error("convert",
                                          "--fps wants a positive rate (60, 30000/1001), not '%s'",
                                          optarg);
            co.resample = true;
            break;
        case O_FRAMES:
            if (!ab_frames_check_slice(optarg))
                return ab_cli_usage_error("convert",
                                          "--frames wants one slice a:b[:step] (step > 0), not '%s'",
                                          optarg);
            frames = optarg;
            break;
        case O_SCALE:
            if (!ab_cli_double(optarg, 0, HUGE_VAL, &co.scale) || !(co.scale > 0))
                return ab_cli_usage_error("convert", "--scale wants a number > 0, not '%s'",
                                          optarg);
            break;
        case O_AXES:
            if (!ab_axes_parse(optarg, &co.axes))
                return ab_cli_usage_error("convert", "--axes wants z2y, y2z or keep, not '%s'",
                                          optarg);
            break;
        case O_CHANNELS:
            if (strcmp(optarg, "keep") == 0)
                co.layout = AB_LAYOUT_KEEP;
            else if (strcmp(optarg, "root-only") == 0)
                co.layout = AB_LAYOUT_ROOT_ONLY;
            else if (strcmp(optarg, "all") == 0)
                co.layout = AB_LAYOUT_ALL;
            else
                return ab_cli_usage_error("convert",
                                          "--channels wants keep, root-only or all, not '%s'",
                                          optarg);
            break;
        case O_PRECISION:
            if (!ab_cli_long(optarg, 0, 15, &precision))
                return ab_cli_usage_error("convert", "--precision wants 0..15, not '%s'", optarg);
            break;
        case 'q':
            ab_cli_quiet = true;
            break;
        case 'h':
            usage(stdout);
            return AB_EXIT_OK;
        default:
            return ab_opt_fail("convert", opt, argv, longopts);
        }
    }
    if (argc - optind != 1)
        return ab_cli_usage_error("convert", argc - optind < 1 ? "missing IN.bvh"
                                                               : "expected one IN.bvh");
    if (!outpath)
        return ab_cli_usage_error("convert", "missing -o OUT.bvh");
    const char *inpath = argv[optind];
    co.path = inpath;

    ab_err err;
    ab_cli_err_init(&err);
    ab_arena arena;
    ab_arena_init(&arena);
    ab_clip clip;
    ab_frames fr = {NULL, 0};
    ab_convert cv;
    ab_out out;
    int rc = AB_EXIT_FAIL;
    if (!ab_bvh_read_file(inpath, &arena, &clip, &err))
        goto done;
    if (frames) {
        if (!ab_frames_resolve(frames, clip.frames, &fr, &err)) {
            if (!err.path[0])
                snprintf(err.path, sizeof err.path, "%s", inpath);
            goto done;
        }
        co.frames = fr.index;
        co.nframes = fr.count;
        co.step = ab_frames_slice_step(frames);
    }
    if (!ab_convert_begin(&cv, &clip, &co, &arena, &err)) {
        if (!err.path[0])
            snprintf(err.path, sizeof err.path, "%s", inpath);
        goto done;
    }
    if (!ab_out_open(&out, outpath, &err))
        goto done;
    if (!write_clip(&out, &cv, (int)precision, inpath, &arena, &err) ||
        !ab_out_commit(&out, &err)) {
        ab_out_abort(&out);
        /* a value the conversion made (a scale past the largest number)
         * is the input's, as converted */
        if (!err.path[0]) {
            snprintf(err.path, sizeof err.path, "%s", inpath);
            ab_err_context(&err, "converting it to %s", outpath);
        }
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
