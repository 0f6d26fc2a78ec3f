/* Model files for info and convert: the clips a rigged model carries, and
 * each one as BVH (core/model.c bakes it; this file picks, names and writes
 * the clips). */
#include "cmd/model_cmds.h"

#include <errno.h>
#include <math.h>
#include <getopt.h>
#include <string.h>
#include <sys/stat.h>

#include "cmd/cli.h"
#include "cmd/options.h"
#include "core/bvh.h"
#include "core/jsonw.h"
#include "core/model.h"
#include "core/posjson.h"

static bool load(const char *path, ab_arena *a, ab_model *m, ab_err *err)
{
    /* The clips are baked onto the file's node pose (core/model.h), so the
     * bind pose is not needed as the skeleton's rest. */
    ab_model_opts o = {AB_MODEL_NO_MESHES};
    return ab_model_load(path, &o, a, m, err);
}

static void rate_text(double fps, char *buf, size_t size)
{
    double r = floor(fps + 0.5);
    if (fabs(fps - r) < 1e-9)
        snprintf(buf, size, "%.0f", r);
    else
        snprintf(buf, size, "%.9g", fps);
}

/* The skeleton root, units and up axis the text output prints, each null
 * where the file does not say (no joints, no unit or up-axis metadata). */
static void json_model_frame(ab_jsonw *w, const ab_model *m)
{
    ab_jsonw_key(w, "skeleton_root");
    if (m->skel.count > 0)
        ab_jsonw_str(w, m->skel.joints[0].name);
    else
        ab_jsonw_null(w);
    ab_jsonw_key(w, "meters_per_unit");
    if (m->unit_m > 0)
        ab_jsonw_num(w, m->unit_m);
    else
        ab_jsonw_null(w);
    ab_jsonw_key(w, "up_axis");
    if (m->up_axis >= 0) {
        char up[3] = {m->up_sign < 0 ? '-' : '+', "XYZ"[m->up_axis], '\0'};
        ab_jsonw_str(w, up);
    } else {
        ab_jsonw_null(w);
    }
}

int ab_model_cmd_info(const char *path, bool json)
{
    ab_err err;
    ab_cli_err_init(&err);
    ab_arena arena;
    ab_arena_init(&arena);
    ab_model m;
    int rc = AB_EXIT_FAIL;
    if (!load(path, &arena, &m, &err)) {
        ab_cli_fail(&err);
        goto done;
    }
    const ab_skel *s = &m.skel;
    if (!json) {
        printf("file: %s\n", path);
        printf("format: %s\n", m.format && m.format[0] ? m.format : "model");
        printf("joints: %d", s->count);
        if (s->count > 0)
            printf(", skeleton root %s", s->joints[0].name);
        putchar('\n');
        if (m.unit_m > 0)
            printf("units: %.9g m per unit\n", m.unit_m);
        if (m.up_axis >= 0)
            printf("up axis: %c%c\n", m.up_sign < 0 ? '-' : '+', "XYZ"[m.up_axis]);
        printf("clips: %d\n", m.nclips);
    }
    ab_out out;
    ab_jsonw w;
    if (json) {
        if (!ab_out_open(&out, "-", &err) || !ab_jsonw_init(&w, &out, &err)) {
            ab_cli_fail(&err);
            goto done;
        }
        ab_jsonw_obj_begin(&w);
        ab_jsonw_key(&w, "tool");
        ab_jsonw_str(&w, "anim-bake");
        ab_jsonw_key(&w, "file");
        ab_jsonw_str(&w, path);
        ab_jsonw_key(&w, "format");
        ab_jsonw_str(&w, m.format ? m.format : "");
        ab_jsonw_key(&w, "joint_count");
        ab_jsonw_int(&w, s->count);
        json_model_frame(&w, &m);
        ab_jsonw_key(&w, "joints");
        ab_jsonw_arr_begin(&w);
        for (int j = 0; j < s->count; j++)
            ab_jsonw_str(&w, s->joints[j].name);
        ab_jsonw_arr_end(&w);
        ab_jsonw_key(&w, "clips");
        ab_jsonw_arr_begin(&w);
    }
    for (int c = 0; c < m.nclips; c++) {
        const ab_model_clip *mc = &m.clips[c];
        long frames;
        double ft;
        if (!ab_model_clip_frames(&m, c, (ab_rate){0, 1}, &frames, &ft, &err)) {
            if (json)
                ab_jsonw_discard(&w);
            ab_cli_fail(&err);
            goto done;
        }
        double fps = 1.0 / ft;
        if (json) {
            ab_jsonw_obj_begin(&w);
            ab_jsonw_key(&w, "name");
            ab_jsonw_str(&w, mc->name);
            ab_jsonw_key(&w, "frames");
            ab_jsonw_int(&w, frames);
            ab_jsonw_key(&w, "fps");
            ab_jsonw_num(&w, fps);
            ab_jsonw_key(&w, "ticks");
            ab_jsonw_num(&w, mc->duration);
            ab_jsonw_key(&w, "ticks_per_second");
            ab_jsonw_num(&w, mc->ticks_per_second);
            ab_jsonw_key(&w, "ticks_per_second_defaulted");
            ab_jsonw_bool(&w, mc->tps_defaulted);
            ab_jsonw_key(&w, "duration");
            ab_jsonw_num(&w, ab_model_clip_seconds(mc));
            ab_jsonw_obj_end(&w);
        } else {
            char r[32];
            rate_text(fps, r, sizeof r);
            printf("  %s: %ld frames at %s fps (%.9g ticks at %.9g ticks/s%s, %.9g s)\n", mc->name,
                   frames, r, mc->duration, mc->ticks_per_second,
                   mc->tps_defaulted ? ", the file said 0" : "", ab_model_clip_seconds(mc));
        }
    }
    if (json) {
        ab_jsonw_arr_end(&w);
        ab_jsonw_obj_end(&w);
        ab_jsonw_newline(&w);
        if (!ab_jsonw_end(&w, &err) || !ab_out_commit(&out, &err)) {
            ab_cli_fail(&err);
            goto done;
        }
    }
    rc = fflush(stdout) == 0 ? AB_EXIT_OK : AB_EXIT_FAIL;
done:
    ab_arena_free(&arena);
    return rc;
}

static bool takes_value(const char *opt)
{
    static const char *const with_value[] = {"-o",      "--output", "--order", "--fps",
                                             "--frames", "--scale",  "--axes",  "--channels",
                                             "--precision", "--clip", "--positions"};
    for (size_t i = 0; i < sizeof with_value / sizeof with_value[0]; i++)
        if (strcmp(opt, with_value[i]) == 0)
            return true;
    return false;
}

bool ab_model_cmd_wants_convert(int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--") == 0)
            return i + 1 < argc && ab_model_ext_known(argv[i + 1]);
        if (argv[i][0] == '-' && argv[i][1]) {
            if (takes_value(argv[i]))
                i++;
            continue;
        }
        return ab_model_ext_known(argv[i]);
    }
    return false;
}

static void convert_usage(FILE *f)
{
    fprintf(f,
            "usage: anim-bake convert MODEL --clip NAME -o OUT.bvh [--fps RATE] [--file-axes]\n"
            "                 [--positions FILE.json] [--precision N] [-q]\n"
            "       anim-bake convert MODEL --clip all -o DIR/ [--fps RATE] [--file-axes] [-q]\n"
            "\n"
            "Writes a clip of a rigged model (FBX, glTF, Collada, .X) as BVH: the model's\n"
            "skeleton with root position and ZYX rotations, joint positions equal to the\n"
            "model's. 'anim-bake info MODEL' lists the clips. To re-encode further, pipe\n"
            "the result through 'anim-bake convert - ...'.\n"
            "\n"
            "  --clip NAME|all      the clip to write: its name as info lists it, or the part\n"
            "                       after the last '|' when that picks one clip (kick1 for\n"
            "                       skeleton|kick1, see convert(1)); all: every clip, one\n"
            "                       file each in DIR, named after the clip (characters other\n"
            "                       than letters, digits, '.', '-' and '_' become '_')\n"
            "  -o, --output PATH    the BVH to write ('-' = standard output), or DIR/\n"
            "  --fps RATE           sample at RATE (integer or ratio); default the native\n"
            "                       rate, one frame per tick\n"
            "  --file-axes          the file's axes (every node above the skeleton root\n"
            "                       applied); default the skeleton's own (model) space\n"
            "  --positions FILE     also write the joint positions the model itself gives\n"
            "                       for each frame, in the JSON of 'anim-bake positions'\n"
            "                       (one clip only)\n"
            "  --precision N        digits after the decimal point, 0..15 (default 6)\n"
            "  -q, --quiet          no warnings\n"
            "  -h, --help           this help\n");
}

/* A file name from a clip name; unique among the names given so far. */
static void clip_file_name(const char *clip, char names[][256], int nnames, char *out,
                           size_t size)
{
    char base[200];
    size_t n = 0;
    for (const char *p = clip; *p && n + 1 < sizeof base; p++) {
        char c = *p;
        bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                  c == '.' || c == '-' || c == '_';
        base[n++] = ok ? c : '_';
    }
    base[n] = '\0';
    if (n == 0 || strcmp(base, ".") == 0 || strcmp(base, "..") == 0)
        snprintf(base, sizeof base, "clip");
    snprintf(out, size, "%s", base);
    for (int k = 2;; k++) {
        bool taken = false;
        for (int i = 0; i < nnames && !taken; i++)
            taken = strcmp(names[i], out) == 0;
        if (!taken)
            return;
        snprintf(out, size, "%s.%d", base, k);
    }
}

/* The outputs of one convert run: each written and finished into its
 * temporary file, all put in place together once the last is written, so
 * that a failure part-way (a clip that cannot be converted, a target that
 * cannot be written) leaves no file and touches no existing one. */
typedef struct outputs {
    ab_out *out; /* stays where it is until committed (core/io.h) */
    int n, cap;
} outputs;

/* The next output, opened on path; NULL (err set) when it cannot be. */
static ab_out *outputs_open(outputs *o, const char *path, ab_err *err)
{
    if (o->n == o->cap) {
        ab_err_set(err, AB_E_LIMIT, path, 0, 0, "too many outputs");
        return NULL;
    }
    ab_out *out = &o->out[o->n];
    if (!ab_out_open(out, path, err))
        return NULL;
    o->n++;
    return out;
}

static bool outputs_commit(outputs *o, ab_err *err)
{
    for (int k = 0; k < o->n; k++)
        if (!ab_out_commit(&o->out[k], err))
            return false;
    o->n = 0;
    return true;
}

static void outputs_abort(outputs *o)
{
    for (int k = 0; k < o->n; k++)
        ab_out_abort(&o->out[k]);
    o->n = 0;
}

static bool write_bvh(outputs *outs, const char *path, const ab_clip *clip, int precision,
                      ab_err *err)
{
    ab_bvh_write_opts wo = {precision, 1};
    ab_out *out = outputs_open(outs, path, err);
    return out && ab_bvh_write_clip(out, clip, &wo, err) && ab_out_finish(out, err);
}

/* The positions the model's own sampling and FK give at each frame, under
 * the joint names of the BVH written (bvh->skel: the model's skeleton,
 * white space in names turned to '_'). */
static bool write_positions(outputs *outs, const char *path, const ab_model *m, int clip,
                            const ab_clip *bvh, bool file_axes, const char *model_path,
                            ab_arena *a, ab_err *err)
{
    const ab_skel *s = &m->skel;
    ab_xform *local = ab_arena_array(a, (size_t)s->count, sizeof *local);
    ab_model_m4 *mats = ab_arena_array(a, (size_t)s->count, sizeof *mats);
    ab_v3 *pos = ab_arena_array(a, (size_t)s->count, sizeof *pos);
    if (!local || !mats || !pos)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
    ab_model_m4 root_inv;
    bool have_inv = ab_model_m4_inverse(&m->root_m4, &root_inv);
    ab_jsonw w;
    ab_out *out = outputs_open(outs, path, err);
    if (!out || !ab_jsonw_init(&w, out, err))
        return false;
    ab_posjson_head h = {.path = model_path,
                         .clip = m->clips[clip].name,
                         .axes = file_axes ? "file" : "model",
                         .frame_time = bvh->frame_time,
                         .frames_declared = bvh->declared_frames,
                         .frames_loaded = bvh->frames,
                         .skel = &bvh->skel};
    ab_posjson_begin(&w, &h);
    double seconds = ab_model_clip_seconds(&m->clips[clip]);
    for (long f = 0; f < bvh->frames; f++) {
        double t = (double)f * bvh->frame_time;
        ab_xform chain, rel;
        ab_model_clip_sample(m, clip, t < seconds ? t : seconds, local, &chain);
        const ab_xform *root = NULL;
        if (file_axes) {
            root = &chain;
        } else if (m->clips[clip].chain_animated && have_inv) {
            ab_model_m4 cm = ab_model_m4_from_xform(chain);
            ab_model_m4 d = ab_model_m4_mul(&root_inv, &cm);
            ab_model_m4_decompose(&d, &rel);
            root = &rel;
        }
        /* The model's own FK: full matrix products, as its meshes compose. */
        ab_model_m4 rm = ab_model_m4_from_xform(root ? *root : ab_xform_identity());
        for (int j = 0; j < s->count; j++) {
            int p = s->joints[j].parent;
            ab_model_m4 lm = ab_model_m4_from_xform(local[j]);
            mats[j] = ab_model_m4_mul(p < 0 ? &rm : &mats[p], &lm);
            pos[j] = ab_v3_make(mats[j].m[0][3], mats[j].m[1][3], mats[j].m[2][3]);
        }
        ab_posjson_frame(&w, &h, f, pos);
    }
    ab_posjson_end(&w);
    return ab_jsonw_end(&w, err) && ab_out_finish(out, err);
}

int ab_model_cmd_convert(int argc, char **argv)
{
    enum { O_CLIP = 256, O_FPS, O_FILE_AXES, O_POSITIONS, O_PRECISION };
    static const struct option longopts[] = {
        {"clip", required_argument, NULL, O_CLIP},
        {"output", required_argument, NULL, 'o'},
        {"fps", required_argument, NULL, O_FPS},
        {"file-axes", no_argument, NULL, O_FILE_AXES},
        {"positions", required_argument, NULL, O_POSITIONS},
        {"precision", required_argument, NULL, O_PRECISION},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *clip_name = NULL, *outpath = NULL, *positions = NULL;
    ab_rate rate = {0, 1};
    /* the BVH's rest is the model's bind pose, as the rest skeleton of a
     * character with this model is, so the clip written plays on it */
    unsigned flags = AB_MODEL_BIND_SKEL;
    long precision = 6;
    int opt;
    optind = 1;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":o:qh", longopts, NULL)) != -1) {
        switch (opt) {
        case O_CLIP:
            clip_name = optarg;
            break;
        case 'o':
            outpath = optarg;
            break;
        case O_FPS:
            if (!ab_rate_parse(optarg, &rate))
                return ab_cli_usage_error("convert",
                                          "--fps wants a positive rate (60, 30000/1001), not '%s'",
                                          optarg);
            break;
        case O_FILE_AXES:
            flags |= AB_MODEL_FILE_AXES;
            break;
        case O_POSITIONS:
            positions = optarg;
            break;
        case O_PRECISION:
            if (!ab_cli_long(optarg, 0, 15, &precision))
                return ab_cli_usage_error("convert", "--precision wants 0..15, not '%s'", optarg);
            break;
        case 'q':
            ab_cli_quiet = true;
            break;
        case 'h':
            convert_usage(stdout);
            return AB_EXIT_OK;
        default:
            if (opt == '?' && optind > 0 && argv[optind - 1][0] == '-' &&
                argv[optind - 1][1] == '-' && !strchr(argv[optind - 1], '='))
                return ab_cli_usage_error("convert",
                                          "option '%s' is not available for model files: "
                                          "convert the clip to BVH, then pipe it through "
                                          "'anim-bake convert - ...'",
                                          argv[optind - 1]);
            return ab_opt_fail("convert", opt, argv, longopts);
        }
    }
    if (argc - optind != 1)
        return ab_cli_usage_error("convert", argc - optind < 1 ? "missing MODEL"
                                                               : "expected one MODEL");
    if (!clip_name)
        return ab_cli_usage_error("convert", "a model file needs --clip NAME (or all); "
                                  "'anim-bake info %s' lists the clips", argv[optind]);
    if (!outpath)
        return ab_cli_usage_error("convert", "missing -o OUT.bvh");
    bool all = strcmp(clip_name, "all") == 0;
    if (all && positions)
        return ab_cli_usage_error("convert", "--positions takes one clip, not all");
    const char *inpath = argv[optind];

    ab_err err;
    ab_cli_err_init(&err);
    ab_arena arena;
    ab_arena_init(&arena);
    ab_model m;
    int rc = AB_EXIT_FAIL;
    char (*names)[256] = NULL;
    long *names_frames = NULL; /* --clip all: each clip's frames, for the notes */
    outputs outs = {NULL, 0, 0};
    if (!load(inpath, &arena, &m, &err))
        goto fail;
    int first = 0, last = m.nclips;
    if (!all) {
        char why[AB_ERR_MSG_MAX];
        first = ab_model_clip_resolve(&m, clip_name, why, sizeof why);
        if (first < 0) {
            ab_err_set(&err, AB_E_UNKNOWN, inpath, 0, 0, "%s", why);
            goto fail;
        }
        last = first + 1;
    } else {
        size_t n = strlen(outpath);
        struct stat st;
        bool is_dir = stat(outpath, &st) == 0 && S_ISDIR(st.st_mode);
        if (!is_dir && (n == 0 || outpath[n - 1] != '/')) {
            rc = ab_cli_usage_error("convert", "--clip all writes one file per clip: -o DIR/");
            goto done;
        }
        if (!is_dir && mkdir(outpath, 0777) != 0) {
            ab_err_set(&err, AB_E_IO, outpath, 0, 0, "cannot make the folder: %s",
                       strerror(errno));
            goto fail;
        }
        if (m.nclips == 0) {
            ab_err_set(&err, AB_E_RANGE, inpath, 0, 0, "the model has no clips");
            goto fail;
        }
        names = ab_mem_alloc(sizeof *names * (size_t)m.nclips);
        names_frames = ab_mem_alloc(sizeof *names_frames * (size_t)m.nclips);
        if (!names || !names_frames) {
            ab_err_set(&err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
            goto fail;
        }
    }
    /* a BVH per clip, and the positions */
    outs.cap = last - first + 1;
    outs.out = ab_mem_alloc(sizeof *outs.out * (size_t)outs.cap);
    if (!outs.out) {
        ab_err_set(&err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
        goto fail;
    }
    for (int c = first; c < last; c++) {
        ab_arena_mark mark = ab_arena_save(&arena);
        ab_clip clip;
        if (!ab_model_clip_to_clip(&m, c, rate, flags, &arena, &clip, &err)) {
            ab_err_context(&err, "converting clip '%s'", m.clips[c].name);
            goto fail;
        }
        char path[1400];
        if (all) {
            clip_file_name(m.clips[c].name, names, c, names[c], sizeof names[c]);
            size_t n = strlen(outpath);
            snprintf(path, sizeof path, "%s%s%s.bvh", outpath, outpath[n - 1] == '/' ? "" : "/",
                     names[c]);
        } else {
            snprintf(path, sizeof path, "%s", outpath);
        }
        if (!write_bvh(&outs, path, &clip, (int)precision, &err))
            goto fail;
        if (positions && !write_positions(&outs, positions, &m, c, &clip,
                                          (flags & AB_MODEL_FILE_AXES) != 0, inpath, &arena, &err))
            goto fail;
        if (all)
            names_frames[c] = clip.frames;
        ab_arena_restore(&arena, mark);
    }
    if (!outputs_commit(&outs, &err))
        goto fail;
    for (int c = first; all && c < last; c++) /* a BVH a clip, in order */
        ab_cli_note("%s: %s, %ld frames", outs.out[c - first].path, m.clips[c].name,
                    names_frames[c]);
    rc = AB_EXIT_OK;
    goto done;
fail:
    outputs_abort(&outs);
    rc = ab_cli_fail(&err);
done:
    ab_mem_free(outs.out);
    ab_mem_free(names_frames);
    ab_mem_free(names);
    ab_arena_free(&arena);
    return rc;
}
