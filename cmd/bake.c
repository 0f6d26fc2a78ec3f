/* anim-bake bake: a scripted walk through a collision scene, baked to BVH. */
#include <getopt.h>
#include <string.h>

#include "cmd/cli.h"
#include "cmd/commands.h"
#include "cmd/options.h"
#include "config/config.h"
#include "config/bakechar.h"
#include "config/scenefile.h"
#include "core/axes.h"
#include "core/bake.h"
#include "core/bvh.h"
#include "core/jsonw.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: anim-bake bake [SCENE.xml] [-o OUT.bvh] [--fps RATE] [--report FILE.jsonl]\n"
            "                      [--world] [--precision N] [-q]\n"
            "\n"
            "Simulates the scene's script (walking, running, ducking under obstacles,\n"
            "touching walls, planting the feet, the skirt, landing) and bakes it to BVH.\n"
            "Without SCENE, the embedded default scene and character.\n"
            "\n"
            "  -o, --output FILE   the BVH to write ('-' = standard output; default bake.bvh)\n"
            "  --fps RATE          output frame rate, integer or ratio (default: the scene's\n"
            "                      step rate); it samples the motion, which runs on the step\n"
            "  --report FILE       one JSON object per frame: position, speed, blend factors,\n"
            "                      duck, hand contacts, foot targets, skirt angles, penetration\n"
            "  --world             write the scene's axes and units instead of the character's\n"
            "  --precision N       digits after the decimal point in the BVH (default 6)\n"
            "  -q, --quiet         no warnings or progress\n"
            "  -h, --help          this help\n");
}

typedef struct sink {
    ab_bvh_writer bvh;
    const ab_skel *skel;
    double *values, *prev;
    ab_xform *world_pose;  /* --world: the pose in scene axes and units */
    ab_axes axes;
    double scale;
    bool world;
    ab_jsonw *report;
    const ab_scene *scene;
    long frames;
    /* feet the IK could not bring to their targets (limits): how far at
     * most, on how many frames, from which */
    double foot_miss[2];
    long miss_frames[2], miss_first[2];
} sink;

/* A foot that misses its target by more than this share of the height. */
#define FOOT_MISS 0.02

static void put_v3(ab_jsonw *j, const char *key, ab_v3 v)
{
    ab_jsonw_key(j, key);
    ab_jsonw_arr_begin(j);
    ab_jsonw_num(j, v.x);
    ab_jsonw_num(j, v.y);
    ab_jsonw_num(j, v.z);
    ab_jsonw_arr_end(j);
}

static void put_num(ab_jsonw *j, const char *key, double v)
{
    ab_jsonw_key(j, key);
    if (isfinite(v))
        ab_jsonw_num(j, v);
    else
        ab_jsonw_null(j);
}

static void write_report(const sink *s, const ab_bake_frame *f)
{
    ab_jsonw *j = s->report;
    static const char *const side[2] = {"left", "right"};
    ab_jsonw_obj_begin(j);
    ab_jsonw_key(j, "frame");
    ab_jsonw_int(j, f->index);
    put_num(j, "time", f->time);
    put_v3(j, "position", f->position);
    put_num(j, "speed", f->speed);
    put_num(j, "heading", f->heading);
    ab_jsonw_key(j, "grounded");
    ab_jsonw_bool(j, f->grounded);
    ab_jsonw_key(j, "script_step");
    ab_jsonw_int(j, f->script_step);
    put_num(j, "run_factor", f->run_factor);
    put_num(j, "cycle_weight", f->cycle_weight);
    put_num(j, "stride", f->stride);
    put_num(j, "step_rate", f->step_rate);
    put_num(j, "crouch", f->crouch);
    put_num(j, "landing_factor", f->landing_factor);
    put_num(j, "fall_height", f->fall_height);
    put_num(j, "height", f->height);
    put_num(j, "head_clearance", f->head_clearance);
    put_num(j, "head_gap", f->head_gap);
    put_num(j, "duck", f->duck);
    put_num(j, "hips_drop", f->hips_drop);
    put_num(j, "hips_height", f->hips_height);
    ab_jsonw_key(j, "hands");
    ab_jsonw_obj_begin(j);
    for (int k = 0; k < 2; k++) {
        ab_jsonw_key(j, side[k]);
        ab_jsonw_obj_begin(j);
        put_num(j, "weight", f->hand[k].weight);
        ab_jsonw_key(j, "contact");
        ab_jsonw_bool(j, f->hand[k].contact);
        ab_jsonw_key(j, "object");
        if (f->hand[k].object >= 0)
            ab_jsonw_str(j, s->scene->objects[f->hand[k].object].name);
        else
            ab_jsonw_null(j);
        put_v3(j, "target", f->hand[k].target);
        put_num(j, "gap", f->hand[k].gap);
        put_num(j, "ik_error", f->hand[k].ik_error);
        ab_jsonw_obj_end(j);
    }
    ab_jsonw_obj_end(j);
    ab_jsonw_key(j, "feet");
    ab_jsonw_obj_begin(j);
    for (int k = 0; k < 2; k++) {
        ab_jsonw_key(j, side[k]);
        ab_jsonw_obj_begin(j);
        ab_jsonw_key(j, "planted");
        ab_jsonw_bool(j, f->foot[k].planted);
        put_v3(j, "target", f->foot[k].target);
        put_num(j, "ground", f->foot[k].ground);
        put_num(j, "height", f->foot[k].height);
        put_num(j, "ground_gap", f->foot[k].ground_gap);
        put_num(j, "pivot", f->foot[k].pivot);
        put_v3(j, "heel", f->foot[k].heel);
        put_v3(j, "ball", f->foot[k].ball);
        put_num(j, "ik_error", f->foot[k].ik_error);
        ab_jsonw_obj_end(j);
    }
    ab_jsonw_obj_end(j);
    ab_jsonw_key(j, "ik_iterations");
    ab_jsonw_int(j, f->ik_iterations);
    ab_jsonw_key(j, "skirt");
    ab_jsonw_obj_begin(j);
    for (int i = 0; i < f->nskirt; i++) {
        ab_jsonw_key(j, s->skel->joints[f->skirt_joints[i]].name);
        ab_jsonw_arr_begin(j);
        for (int a = 0; a < 3; a++)
            ab_jsonw_num(j, f->skirt_angles[i][a]);
        ab_jsonw_arr_end(j);
    }
    ab_jsonw_obj_end(j);
    put_num(j, "skirt_leg_gap", f->nskirt ? f->skirt_leg_gap : NAN);
    put_num(j, "penetration", f->penetration);
    ab_jsonw_key(j, "penetration_part");
    if (f->penetration_part)
        ab_jsonw_str(j, f->penetration_part);
    else
        ab_jsonw_null(j);
    ab_jsonw_obj_end(j);
    ab_jsonw_record_end(j);
}

static bool on_frame(void *user, const ab_bake_frame *f, ab_err *err)
{
    sink *s = user;
    const ab_xform *pose = f->local;
    if (s->world) {
        /* Scene axes and units: rotate every joint's frame with the world
         * and scale every translation; FK then gives the scene positions. */
        memcpy(s->world_pose, f->local, sizeof(ab_xform) * (size_t)s->skel->count);
        ab_axes_apply(s->axes, s->world_pose, s->skel->count);
        for (int i = 0; i < s->skel->count; i++)
            s->world_pose[i].t = ab_v3_scale(s->world_pose[i].t, s->scale);
        pose = s->world_pose;
    }
    ab_pose_to_channels(s->skel, pose, f->index ? s->prev : NULL, s->values);
    memcpy(s->prev, s->values, sizeof(double) * (size_t)s->skel->nchannels);
    if (!ab_bvh_writer_frame(&s->bvh, s->values, err))
        return false;
    for (int k = 0; k < 2; k++) {
        double miss = f->foot[k].ik_error;
        if (!(miss > FOOT_MISS * f->height))
            continue;
        if (!s->miss_frames[k]++)
            s->miss_first[k] = f->index;
        s->foot_miss[k] = fmax(s->foot_miss[k], miss);
    }
    if (s->report)
        write_report(s, f);
    if (s->report && s->report->failed) {
        *err = s->report->err;
        return false;
    }
    s->frames++;
    return true;
}

/* The output skeleton: the character's, or (--world) in scene axes and units. */
static bool output_skeleton(const ab_bake_character *bc, const ab_scene *sc, bool world,
                            ab_arena *a, ab_skel *out, ab_axes *axes, double *scale, ab_err *err)
{
    *axes = AB_AXES_KEEP;
    *scale = 1;
    if (!world) {
        *out = *bc->skel;
        return true;
    }
    if (bc->up == 2 && sc->up != 2)
        *axes = AB_AXES_Z2Y;
    else if (bc->up != 2 && sc->up == 2)
        *axes = AB_AXES_Y2Z;
    *scale = sc->character_scale;
    if (!ab_skel_copy(a, bc->skel, out, err))
        return false;
    for (int i = 0; i < out->count; i++)
        out->joints[i].offset = ab_v3_scale(ab_axes_vec(*axes, out->joints[i].offset), *scale);
    return true;
}

int cmd_bake(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'}, {"fps", required_argument, NULL, 'f'},
        {"report", required_argument, NULL, 'r'}, {"world", no_argument, NULL, 'w'},
        {"precision", required_argument, NULL, 'p'}, {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},        {NULL, 0, NULL, 0},
    };
    const char *out_path = NULL, *report_path = NULL;
    ab_rate fps = {0, 0};
    bool world = false;
    long precision = 6;
    int opt;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":o:qh", longopts, NULL)) != -1) {
        switch (opt) {
        case 'o': out_path = optarg; break;
        case 'f':
            if (!ab_rate_parse(optarg, &fps))
                return ab_cli_usage_error("bake", "--fps needs a positive rate, not '%s'", optarg);
            break;
        case 'r': report_path = optarg; break;
        case 'w': world = true; break;
        case 'p':
            if (!ab_cli_long(optarg, 0, 15, &precision))
                return ab_cli_usage_error("bake", "--precision needs 0..15, not '%s'", optarg);
            break;
        case 'q': ab_cli_quiet = true; break;
        case 'h': usage(stdout); return AB_EXIT_OK;
        default: return ab_opt_fail("bake", opt, argv, longopts);
        }
    }
    if (argc - optind > 1)
        return ab_cli_usage_error("bake", "expected at most one scene file");
    const char *scene_path = optind < argc ? argv[optind] : NULL;
    bool says_where = out_path == NULL;
    if (!out_path)
        out_path = "bake.bvh";
    if (report_path && strcmp(report_path, out_path) == 0 && strcmp(out_path, "-") != 0)
        return ab_cli_usage_error("bake", "the report and the BVH must be different files");
    if (report_path && strcmp(report_path, "-") == 0 && strcmp(out_path, "-") == 0)
        return ab_cli_usage_error("bake", "only one of -o and --report can be standard output");

    ab_err err;
    ab_cli_err_init(&err);
    ab_arena arena;
    ab_arena_init(&arena);
    ab_scene scene;
    int errors = 0; /* each printed as it is found */
    ab_diag diag = {&err, ab_cli_print_counted, &errors, 0};
    ab_baked_char bc;
    memset(&bc, 0, sizeof bc);
    sink s;
    memset(&s, 0, sizeof s);
    ab_out bvh_out, rep_out;
    memset(&bvh_out, 0, sizeof bvh_out);
    memset(&rep_out, 0, sizeof rep_out);
    ab_jsonw rep;
    memset(&rep, 0, sizeof rep);
    /* The character is checked even when the rest of the scene has errors,
     * unless its <Character> has one: then it is not known. */
    bool ok = ab_scene_read_file(scene_path, &arena, &scene, &diag);
    if (!scene.character_unknown)
        ok = ab_bake_character_load(&scene, &arena, &bc, &diag) && ok;
    if (!ok)
        goto done;
    ab_bake_job job = {&scene, &bc.bc, fps, 3600.0, on_frame, &s, report_path == NULL, NULL};
    long frames = 0;
    ab_skel oskel;
    ok = ab_bake_count_frames(&job, &frames, &err) &&
         output_skeleton(&bc.bc, &scene, world, &arena, &oskel, &s.axes, &s.scale, &err);
    if (!ok)
        goto done;
    s.skel = &oskel;
    s.world = world;
    s.scene = &scene;
    s.values = ab_arena_array(&arena, (size_t)oskel.nchannels + 1, sizeof(double));
    s.prev = ab_arena_array(&arena, (size_t)oskel.nchannels + 1, sizeof(double));
    s.world_pose = ab_arena_array(&arena, (size_t)oskel.count, sizeof(ab_xform));
    if (!s.values || !s.prev || !s.world_pose) {
        ok = ab_err_set(&err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
        goto done;
    }
    ab_rate rate = fps.num > 0 ? fps : (ab_rate){scene.step_rate, 1};
    ab_bvh_write_opts wo = {(int)precision, 1};
    ok = ab_out_open(&bvh_out, out_path, &err) &&
         ab_bvh_writer_begin(&s.bvh, &bvh_out, &oskel, frames, (double)rate.den / (double)rate.num,
                             &wo, &err);
    if (ok && report_path) {
        ok = ab_out_open(&rep_out, report_path, &err) && ab_jsonw_init(&rep, &rep_out, &err);
        s.report = ok ? &rep : NULL;
    }
    ok = ok && ab_bake_run(&job, &err) && ab_bvh_writer_end(&s.bvh, &err);
    if (ok && report_path)
        ok = ab_jsonw_end(&rep, &err) && ab_out_commit(&rep_out, &err);
    ok = ok && ab_out_commit(&bvh_out, &err);
    for (int k = 0; ok && k < 2; k++)
        if (s.miss_frames[k])
            ab_warn(&err, scene.path, 0, 0,
                    "the %s foot misses its target by up to %.3g on %ld frame%s, from frame %ld: "
                    "the leg cannot reach it%s",
                    k == 0 ? "left" : "right", s.foot_miss[k], s.miss_frames[k],
                    s.miss_frames[k] == 1 ? "" : "s", s.miss_first[k],
                    bc.bc.limits ? " (too far, or kept by the character's joint limits)"
                              : " (too far)");
    if (ok && says_where)
        ab_cli_note("wrote %s (%ld frames)", out_path, frames);
done:
    if (!ok) {
        ab_bvh_writer_discard(&s.bvh);
        ab_jsonw_discard(&rep);
        ab_out_abort(&bvh_out);
        ab_out_abort(&rep_out);
    }
    ab_arena_free(&arena);
    if (ok)
        return AB_EXIT_OK;
    return errors > 0 ? AB_EXIT_FAIL : ab_cli_fail(&err);
}
