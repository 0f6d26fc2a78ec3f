/* anim-bake info: what a file holds. The reader is picked by the file's
 * extension (readers[] below); BVH is the default, so standard input and
 * unknown extensions are read as BVH. */
#include <getopt.h>
#include <string.h>

#include "cmd/cli.h"
#include "cmd/commands.h"
#include "cmd/model_cmds.h"
#include "cmd/options.h"
#include "core/bvh.h"
#include "core/jsonw.h"
#include "core/model.h"
#include "core/resample.h"
#include "core/worldpos.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: anim-bake info FILE.bvh|MODEL [--json] [-q]\n"
            "\n"
            "Prints the joint tree (name, parent, OFFSET, channels, rotation order), the\n"
            "frame count read and declared, frame time, frame rate, duration and the\n"
            "extent (bounding box of every joint's position over every frame).\n"
            "For a rigged model (FBX, glTF, Collada, ...): its units, up axis, joints and\n"
            "clips. FILE '-' reads standard input (BVH).\n"
            "\n"
            "  --json       machine-readable output\n"
            "  -q, --quiet  no warnings\n"
            "  -h, --help   this help\n");
}

static const char *const channel_names[6] = {"Xposition", "Yposition", "Zposition",
                                             "Xrotation", "Yrotation", "Zrotation"};

static int depth_of(const ab_skel *s, int i)
{
    int d = 0;
    for (int p = s->joints[i].parent; p >= 0; p = s->joints[p].parent)
        d++;
    return d;
}

static void print_text(const char *path, const ab_clip *c, ab_v3 lo, ab_v3 hi)
{
    const ab_skel *s = &c->skel;
    int joints = ab_skel_joint_count(s);
    ab_rate r;
    double duration = (double)(c->frames - 1) * c->frame_time;
    printf("file: %s\n", path);
    printf("format: BVH\n");
    printf("joints: %d (and %d End Sites), %d channels per frame\n", joints, s->count - joints,
           s->nchannels);
    printf("frames: %ld read, %ld declared\n", c->frames, c->declared_frames);
    if (ab_rate_from_frame_time(c->frame_time, &r)) {
        if (r.den == 1)
            printf("frame time: %.9g s (%ld fps)\n", c->frame_time, r.num);
        else
            printf("frame time: %.9g s (%ld/%ld = %.6g fps)\n", c->frame_time, r.num, r.den,
                   ab_rate_fps(r));
    } else {
        printf("frame time: %.9g s (%.6g fps)\n", c->frame_time, 1.0 / c->frame_time);
    }
    printf("duration: %.9g s\n", duration);
    printf("extent: min %.9g %.9g %.9g, max %.9g %.9g %.9g, size %.9g %.9g %.9g\n", lo.x, lo.y,
           lo.z, hi.x, hi.y, hi.z, hi.x - lo.x, hi.y - lo.y, hi.z - lo.z);
    printf("hierarchy (name, parent, offset, channels, rotation order):\n");
    for (int i = 0; i < s->count; i++) {
        const ab_joint *j = &s->joints[i];
        printf("  %*s%s", 2 * depth_of(s, i), "", j->name);
        if (j->parent < 0)
            printf("  root");
        else
            printf("  parent %s", s->joints[j->parent].name);
        /* + 0.0 prints a negative zero as 0 */
        printf("  offset %.9g %.9g %.9g", j->offset.x + 0.0, j->offset.y + 0.0, j->offset.z + 0.0);
        if (j->end_site) {
            printf("  End Site\n");
            continue;
        }
        printf("  channels %d", j->nchan);
        for (int k = 0; k < j->nchan; k++)
            printf(" %s", channel_names[j->chan[k]]);
        if (ab_joint_has_rot(j))
            printf("  order %s", ab_order_name(ab_joint_order(j, AB_ORDER_ZYX)));
        putchar('\n');
    }
}

static void json_v3(ab_jsonw *w, const char *key, ab_v3 v)
{
    ab_jsonw_key(w, key);
    ab_jsonw_arr_begin(w);
    ab_jsonw_num(w, v.x);
    ab_jsonw_num(w, v.y);
    ab_jsonw_num(w, v.z);
    ab_jsonw_arr_end(w);
}

static bool print_json(const char *path, const ab_clip *c, ab_v3 lo, ab_v3 hi, ab_err *err)
{
    const ab_skel *s = &c->skel;
    ab_out out;
    ab_jsonw w;
    if (!ab_out_open(&out, "-", err))
        return false;
    if (!ab_jsonw_init(&w, &out, err))
        return false;
    ab_rate r;
    bool nominal = ab_rate_from_frame_time(c->frame_time, &r);
    int joints = ab_skel_joint_count(s);
    ab_jsonw_obj_begin(&w);
    ab_jsonw_key(&w, "tool");
    ab_jsonw_str(&w, "anim-bake");
    ab_jsonw_key(&w, "file");
    ab_jsonw_str(&w, path);
    ab_jsonw_key(&w, "format");
    ab_jsonw_str(&w, "bvh");
    ab_jsonw_key(&w, "frames");
    ab_jsonw_int(&w, c->frames);
    ab_jsonw_key(&w, "frames_declared");
    ab_jsonw_int(&w, c->declared_frames);
    ab_jsonw_key(&w, "frame_time");
    ab_jsonw_num(&w, c->frame_time);
    ab_jsonw_key(&w, "fps");
    ab_jsonw_num(&w, nominal ? ab_rate_fps(r) : 1.0 / c->frame_time);
    ab_jsonw_key(&w, "rate");
    if (nominal) {
        char buf[48];
        if (r.den == 1)
            snprintf(buf, sizeof buf, "%ld", r.num);
        else
            snprintf(buf, sizeof buf, "%ld/%ld", r.num, r.den);
        ab_jsonw_str(&w, buf);
    } else {
        ab_jsonw_null(&w);
    }
    ab_jsonw_key(&w, "duration");
    ab_jsonw_num(&w, (double)(c->frames - 1) * c->frame_time);
    ab_jsonw_key(&w, "joint_count");
    ab_jsonw_int(&w, joints);
    ab_jsonw_key(&w, "end_sites");
    ab_jsonw_int(&w, s->count - joints);
    ab_jsonw_key(&w, "channels");
    ab_jsonw_int(&w, s->nchannels);
    ab_jsonw_key(&w, "extent");
    ab_jsonw_obj_begin(&w);
    json_v3(&w, "min", lo);
    json_v3(&w, "max", hi);
    json_v3(&w, "size", ab_v3_sub(hi, lo));
    ab_jsonw_obj_end(&w);
    ab_jsonw_key(&w, "joints");
    ab_jsonw_arr_begin(&w);
    for (int i = 0; i < s->count; i++) {
        const ab_joint *j = &s->joints[i];
        ab_jsonw_newline(&w);
        ab_jsonw_obj_begin(&w);
        ab_jsonw_key(&w, "name");
        ab_jsonw_str(&w, j->name);
        ab_jsonw_key(&w, "parent");
        if (j->parent < 0)
            ab_jsonw_null(&w);
        else
            ab_jsonw_str(&w, s->joints[j->parent].name);
        ab_jsonw_key(&w, "end_site");
        ab_jsonw_bool(&w, j->end_site);
        json_v3(&w, "offset", j->offset);
        ab_jsonw_key(&w, "channels");
        ab_jsonw_arr_begin(&w);
        for (int k = 0; k < j->nchan; k++)
            ab_jsonw_str(&w, channel_names[j->chan[k]]);
        ab_jsonw_arr_end(&w);
        ab_jsonw_key(&w, "order");
        if (ab_joint_has_rot(j))
            ab_jsonw_str(&w, ab_order_name(ab_joint_order(j, AB_ORDER_ZYX)));
        else
            ab_jsonw_null(&w);
        ab_jsonw_obj_end(&w);
    }
    ab_jsonw_arr_end(&w);
    ab_jsonw_obj_end(&w);
    ab_jsonw_newline(&w);
    return ab_jsonw_end(&w, err) && ab_out_commit(&out, err);
}

static int info_bvh(const char *path, bool json)
{
    ab_err err;
    ab_cli_err_init(&err);
    ab_arena arena;
    ab_arena_init(&arena);
    ab_clip clip;
    ab_v3 lo, hi;
    int rc = AB_EXIT_FAIL;
    if (ab_bvh_read_file(path, &arena, &clip, &err) &&
        ab_worldpos_extent(&clip, path, &arena, &lo, &hi, &err)) {
        if (json) {
            if (print_json(path, &clip, lo, hi, &err))
                rc = AB_EXIT_OK;
        } else {
            print_text(path, &clip, lo, hi);
            rc = fflush(stdout) == 0 ? AB_EXIT_OK : AB_EXIT_FAIL;
            if (rc != AB_EXIT_OK)
                ab_err_set(&err, AB_E_IO, "-", 0, 0, "write error");
        }
    }
    if (rc != AB_EXIT_OK)
        ab_cli_fail(&err);
    ab_arena_free(&arena);
    return rc;
}

typedef int (*info_fn)(const char *path, bool json);

/* A file whose extension Assimp imports is a model; anything else (.bvh,
 * standard input, an unknown extension) is read as BVH. */
static info_fn reader_for(const char *path)
{
    return ab_model_ext_known(path) ? ab_model_cmd_info : info_bvh;
}

int cmd_info(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"json", no_argument, NULL, 'j'},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    bool json = false;
    int opt;
    optind = 1;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":qh", longopts, NULL)) != -1) {
        switch (opt) {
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
            return ab_opt_fail("info", opt, argv, longopts);
        }
    }
    if (argc - optind != 1)
        return ab_cli_usage_error("info", argc - optind < 1 ? "missing FILE" : "expected one FILE");
    const char *path = argv[optind];
    return reader_for(path)(path, json);
}
