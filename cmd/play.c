/* anim-bake play: a script of actions through the timeline, with optional
 * layers, streamed to BVH one frame at a time (memory does not grow with
 * the duration). */
#include <getopt.h>
#include <math.h>
#include <string.h>

#include "cmd/cli.h"
#include "cmd/commands.h"
#include "cmd/options.h"
#include "config/config.h"
#include "core/blend.h"
#include "core/bvh.h"
#include "core/io.h"

/* Most frames one run writes. */
#define PLAY_MAX_FRAMES (1L << 31)

static void usage(FILE *f)
{
    fprintf(f,
            "usage: anim-bake play [DIR] (--script TEXT | --script-file FILE) --duration SECONDS\n"
            "                      [--fps RATE] [-o OUT.bvh] [--layer SPEC]... [--trace]\n"
            "                      [--model FILE] [--skeleton FILE] [-q]\n"
            "\n"
            "Plays actions of the character in DIR (default: the embedded character)\n"
            "through the timeline and writes a BVH of the whole rest skeleton with frames\n"
            "at t = k/fps for k = 0 .. round(duration * fps), both ends included.\n"
            "\n"
            "  --script TEXT       ACTION@SECONDS items separated by spaces, in time order:\n"
            "                      \"walk@0 jump@1.2 walk@1.6 stand@3\"\n"
            "  --script-file FILE  the same, one or more items per line; '#' starts a comment\n"
            "  --duration SECONDS  length of the output (required)\n"
            "  --fps RATE          frame rate, an integer or a ratio like 30000/1001 (default 60)\n"
            "  -o, --output FILE   the BVH to write ('-' = standard output, the default)\n"
            "  --layer SPEC        NAME:WEIGHT[:additive][:mask=ALIAS,...]: blend an action\n"
            "                      (looping on its own timeline) or a standalone keyframe over\n"
            "                      the result; override by default, additive relative to the\n"
            "                      rest pose; the mask limits it to the listed bone aliases.\n"
            "                      Layers apply in the order given. Repeatable.\n"
            "  --trace             print per frame which entries blend and the factor (stderr)\n"
            "  --model FILE        rigged model whose skeleton is the rest skeleton\n"
            "  --skeleton FILE     BVH whose hierarchy is the rest skeleton\n"
            "  -q, --quiet         no warnings\n"
            "  -h, --help          this help\n");
}

typedef struct event {
    double time;
    int action;
    int line, col;
} event;

typedef struct events {
    event *ev;
    size_t n, cap;
} events;

static bool push_event(events *e, event ev)
{
    if (e->n == e->cap) {
        size_t ncap = e->cap ? e->cap * 2 : 16;
        event *p = ab_mem_realloc(e->ev, sizeof *p * ncap);
        if (!p)
            return false;
        e->ev = p;
        e->cap = ncap;
    }
    e->ev[e->n++] = ev;
    return true;
}

static bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

/* Parses script text. src names it in diagnostics ("--script" or the file).
 * Malformed items are AB_E_SYNTAX / AB_E_NUMBER / AB_E_RANGE, an unknown
 * action AB_E_UNKNOWN; each at src:line:col. */
static bool parse_script(const ab_character *ch, const char *text, const char *src, events *out,
                         ab_err *err)
{
    int line = 1;
    const char *line_start = text;
    size_t len = strlen(text);
    double last = 0.0;
    for (const char *p = text; *p;) {
        if (ab_is_line_end(text, len, (size_t)(p - text))) {
            line++;
            line_start = ++p;
            continue;
        }
        if (is_blank(*p)) {
            p++;
            continue;
        }
        if (*p == '#') {
            while (*p && *p != '\n' && *p != '\r')
                p++;
            continue;
        }
        const char *start = p;
        while (*p && !is_blank(*p) && *p != '#')
            p++;
        size_t n = (size_t)(p - start);
        int col = (int)(start - line_start) + 1;
        const char *at = memchr(start, '@', n);
        char name[256], num[64];
        if (!at || at == start || at == start + n - 1)
            return ab_err_set(err, AB_E_SYNTAX, src, line, col,
                              "'%.*s' is not ACTION@SECONDS", (int)(n < 64 ? n : 64), start);
        size_t ln = (size_t)(at - start), lt = n - ln - 1;
        if (ln >= sizeof name || lt >= sizeof num)
            return ab_err_set(err, AB_E_SYNTAX, src, line, col, "script item is too long");
        memcpy(name, start, ln);
        name[ln] = '\0';
        memcpy(num, at + 1, lt);
        num[lt] = '\0';
        double t;
        int tcol = col + (int)ln + 1;
        ab_xs_status st = ab_xs_parse_number(num, &t);
        if (st == AB_XS_BAD_SYNTAX)
            return ab_err_set(err, AB_E_NUMBER, src, line, tcol, "'%s' is not a time in seconds",
                              num);
        if (st == AB_XS_OUT_OF_RANGE || !(t >= 0.0))
            return ab_err_set(err, AB_E_RANGE, src, line, tcol,
                              "time %s is out of range (must be finite and >= 0)", num);
        if (t < last)
            return ab_err_set(err, AB_E_RANGE, src, line, tcol,
                              "time %s comes before the previous item's %g: items go in time "
                              "order",
                              num, last);
        last = t;
        int a = ab_character_find_action(ch, name);
        if (a < 0) {
            char list[400] = "";
            size_t used = 0;
            for (int i = 0; i < ch->nactions && used + 1 < sizeof list; i++) {
                int w = snprintf(list + used, sizeof list - used, "%s%s", i ? ", " : "",
                                 ch->actions[i].act.name);
                if (w > 0)
                    used += (size_t)w < sizeof list - used ? (size_t)w : sizeof list - used - 1;
            }
            return ab_err_set(err, AB_E_UNKNOWN, src, line, col,
                              "unknown action '%s' (the character has: %s)", name, list);
        }
        if (!push_event(out, (event){t, a, line, col}))
            return ab_err_set(err, AB_E_NOMEM, src, 0, 0, "out of memory");
    }
    return true;
}

typedef struct layer {
    const char *spec;
    char name[256];
    double weight;
    bool additive;
    const char *mask_list; /* inside spec, or NULL */
    int action, pose;      /* one of them >= 0 */
    ab_timeline tl;
    bool has_tl;
    double *mask;
    ab_xform *buf;
    ab_quat *track; /* the blend's arc per joint, carried from frame to frame */
} layer;

/* Syntax of one --layer (usage errors); names are resolved later. */
static bool parse_layer_syntax(const char *spec, layer *l)
{
    memset(l, 0, sizeof *l);
    l->spec = spec;
    l->action = l->pose = -1;
    const char *c1 = strchr(spec, ':');
    if (!c1 || c1 == spec || (size_t)(c1 - spec) >= sizeof l->name)
        return false;
    memcpy(l->name, spec, (size_t)(c1 - spec));
    l->name[c1 - spec] = '\0';
    const char *w = c1 + 1;
    const char *c2 = strchr(w, ':');
    char num[64];
    size_t lw = c2 ? (size_t)(c2 - w) : strlen(w);
    if (lw == 0 || lw >= sizeof num)
        return false;
    memcpy(num, w, lw);
    num[lw] = '\0';
    if (!ab_cli_double(num, 0.0, 1.0, &l->weight))
        return false;
    const char *p = c2 ? c2 + 1 : NULL;
    while (p) {
        if (strncmp(p, "mask=", 5) == 0) {
            if (l->mask_list || !p[5])
                return false;
            l->mask_list = p + 5; /* the rest of the spec: aliases hold no ':' */
            break;
        }
        const char *next = strchr(p, ':');
        size_t n = next ? (size_t)(next - p) : strlen(p);
        if (n == 8 && strncmp(p, "additive", 8) == 0 && !l->additive)
            l->additive = true;
        else
            return false;
        p = next ? next + 1 : NULL;
    }
    return true;
}

static void trace_entry(const ab_tl_entry *e)
{
    if (e->key < 0)
        fprintf(stderr, "snapshot");
    else
        fprintf(stderr, "%s", e->action->keys[e->key].label ? e->action->keys[e->key].label
                                                            : "?");
}

static void trace_timeline(const char *who, const ab_timeline *tl)
{
    ab_tl_status st;
    ab_timeline_status(tl, &st);
    fprintf(stderr, " %s %s: ", who, st.from->action ? st.from->action->name : "?");
    trace_entry(st.from);
    if (st.to) {
        fprintf(stderr, " -> ");
        if (st.to->action != st.from->action)
            fprintf(stderr, "%s: ", st.to->action->name);
        trace_entry(st.to);
        fprintf(stderr, " u %.6f f %.6f %s", st.u, st.f, ab_ease_name(st.from->ease.kind));
    } else {
        fprintf(stderr, " (holding)");
    }
    fprintf(stderr, " [%zu queued]", st.queued);
}

typedef struct play_opts {
    const char *dir, *script, *script_file, *out, *model, *skeleton;
    double duration;
    bool has_duration, trace;
    ab_rate fps;
    layer *layers;
    int nlayers;
} play_opts;

static int run(play_opts *po)
{
    ab_err err;
    ab_cli_err_init(&err);
    ab_arena arena;
    ab_arena_init(&arena);
    ab_character ch;
    int char_errors = 0; /* each printed as the loader finds it */
    ab_char_opts co = {.model = po->model,
                       .skeleton = po->skeleton,
                       .on_error = ab_cli_print_counted,
                       .user = &char_errors};
    events ev = {NULL, 0, 0};
    char *script_bytes = NULL;
    ab_timeline tl;
    bool tl_ok = false;
    ab_out out;
    bool out_open = false;
    ab_bvh_writer w;
    bool w_open = false;
    int rc = AB_EXIT_FAIL;
    ab_xform *pose = NULL, *scratch = NULL;
    double *values = NULL, *hint = NULL;

    if (!ab_character_load(po->dir, &co, &arena, &ch, &err)) {
        if (char_errors == 0)
            goto fail;
        goto done;
    }
    if (po->script) {
        if (!parse_script(&ch, po->script, "--script", &ev, &err)) {
            if (err.code != AB_E_UNKNOWN && err.code != AB_E_NOMEM) {
                rc = ab_cli_usage_error("play", "--script column %d: %s", err.col, err.msg);
                goto done;
            }
            goto fail;
        }
    } else {
        size_t len;
        if (!ab_file_read(po->script_file, AB_IO_MAX_FILE, &script_bytes, &len, &err))
            goto fail;
        size_t nul = strlen(script_bytes);
        if (nul != len) {
            int line = 1, col = 1;
            for (size_t i = 0; i < nul; i++, col++)
                if (ab_is_line_end(script_bytes, nul, i))
                    line++, col = 0;
            ab_err_set(&err, AB_E_SYNTAX, po->script_file, line, col, "a NUL byte in the script");
            goto fail;
        }
        /* a UTF-8 byte order mark is no part of the first action's name */
        const char *text = script_bytes;
        if (len >= 3 && memcmp(text, "\xEF\xBB\xBF", 3) == 0)
            text += 3;
        if (!parse_script(&ch, text, po->script_file, &ev, &err))
            goto fail;
    }
    int n = ch.rest.count;
    pose = ab_arena_array(&arena, (size_t)n, sizeof *pose);
    scratch = ab_arena_array(&arena, (size_t)n, sizeof *scratch);
    values = ab_arena_array(&arena, (size_t)ch.rest.nchannels + 1, sizeof *values);
    hint = ab_arena_array(&arena, (size_t)ch.rest.nchannels + 1, sizeof *hint);
    if (!pose || !scratch || !values || !hint) {
        ab_err_set(&err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
        goto fail;
    }
    for (int l = 0; l < po->nlayers; l++) {
        layer *ly = &po->layers[l];
        ly->action = ab_character_find_action(&ch, ly->name);
        if (ly->action < 0)
            ly->pose = ab_character_find_pose(&ch, ly->name);
        if (ly->action < 0 && ly->pose < 0) {
            ab_err_set(&err, AB_E_UNKNOWN, NULL, 0, 0,
                       "--layer %s: no action or standalone keyframe called '%s'", ly->spec,
                       ly->name);
            goto fail;
        }
        ly->buf = ab_arena_array(&arena, (size_t)n, sizeof *ly->buf);
        ly->track = ab_arena_array(&arena, (size_t)n, sizeof *ly->track); /* zero: no frame yet */
        if (!ly->buf || !ly->track) {
            ab_err_set(&err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
            goto fail;
        }
        if (ly->mask_list) {
            ly->mask = ab_arena_array(&arena, (size_t)n, sizeof *ly->mask);
            if (!ly->mask) {
                ab_err_set(&err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
                goto fail;
            }
            if (!ab_character_mask(&ch, ly->mask_list, ly->mask, &err)) {
                ab_err_context(&err, "reading --layer %s", ly->spec);
                goto fail;
            }
        }
        if (ly->action >= 0) {
            /* The layer's action is its own fallback: it loops. */
            if (!ab_timeline_init(&ly->tl, n, &ch.actions[ly->action].act, &err))
                goto fail;
            ly->has_tl = true;
        } else {
            memcpy(ly->buf, ch.poses[ly->pose].pose, sizeof *ly->buf * (size_t)n);
        }
    }
    if (!ab_timeline_init(&tl, n, ab_character_fallback(&ch), &err))
        goto fail;
    tl_ok = true;

    double fps = ab_rate_fps(po->fps);
    double nf = floor(po->duration * fps + 0.5);
    if (!(nf < (double)PLAY_MAX_FRAMES)) {
        rc = ab_cli_usage_error("play", "--duration %g at %g fps makes more than %ld frames",
                                po->duration, fps, PLAY_MAX_FRAMES);
        goto done;
    }
    long frames = (long)nf + 1;
    double frame_time = (double)po->fps.den / (double)po->fps.num;
    for (size_t i = 0; i < ev.n; i++)
        if (ev.ev[i].time > po->duration + AB_TIMELINE_EPS)
            ab_warn(&err, po->script ? "--script" : po->script_file, ev.ev[i].line, ev.ev[i].col,
                    "'%s' at %g s comes after the end (%g s) and is ignored",
                    ch.actions[ev.ev[i].action].act.name, ev.ev[i].time, po->duration);

    if (!ab_out_open(&out, po->out, &err))
        goto fail;
    out_open = true;
    if (!ab_bvh_writer_begin(&w, &out, &ch.rest, frames, frame_time, NULL, &err))
        goto fail;
    w_open = true;

    size_t next = 0;
    double now = 0.0;
    const ab_xform *rest = ch.rest_pose;
    for (long k = 0; k < frames; k++) {
        double t = (double)k * (double)po->fps.den / (double)po->fps.num;
        while (next < ev.n && ev.ev[next].time <= t + AB_TIMELINE_EPS) {
            const event *e = &ev.ev[next++];
            if (e->time > now) {
                ab_timeline_advance(&tl, e->time - now);
                now = e->time;
            }
            if (!ab_timeline_play(&tl, &ch.actions[e->action].act, &err))
                goto fail;
            if (po->trace)
                fprintf(stderr, "play %s at %.6f s\n", ch.actions[e->action].act.name, e->time);
        }
        if (t > now) {
            ab_timeline_advance(&tl, t - now);
            now = t;
        }
        ab_timeline_sample(&tl, pose);
        if (po->trace) {
            fprintf(stderr, "frame %ld t %.6f:", k, t);
            trace_timeline("base", &tl);
        }
        for (int l = 0; l < po->nlayers; l++) {
            layer *ly = &po->layers[l];
            if (ly->has_tl) {
                if (k > 0)
                    ab_timeline_advance(&ly->tl, frame_time);
                ab_timeline_sample(&ly->tl, ly->buf);
                if (po->trace)
                    trace_timeline("layer", &ly->tl);
            } else if (po->trace) {
                fprintf(stderr, " layer pose %s", ly->name);
            }
            ab_blend_layer bl = {ly->buf, ly->weight,
                                 ly->additive ? AB_LAYER_ADDITIVE : AB_LAYER_OVERRIDE, ly->mask};
            ab_blend_apply_layer(n, pose, &bl, rest, ly->track);
        }
        if (po->trace)
            fputc('\n', stderr);
        ab_pose_to_channels(&ch.rest, pose, k > 0 ? hint : NULL, values);
        if (!ab_bvh_writer_frame(&w, values, &err))
            goto fail;
        memcpy(hint, values, sizeof *values * (size_t)ch.rest.nchannels);
    }
    w_open = false;
    if (!ab_bvh_writer_end(&w, &err))
        goto fail;
    out_open = false;
    if (!ab_out_commit(&out, &err))
        goto fail;
    rc = AB_EXIT_OK;
    goto done;
fail:
    rc = ab_cli_fail(&err);
done:
    if (w_open)
        ab_bvh_writer_discard(&w);
    if (out_open)
        ab_out_abort(&out);
    if (tl_ok)
        ab_timeline_free(&tl);
    for (int l = 0; l < po->nlayers; l++)
        if (po->layers[l].has_tl)
            ab_timeline_free(&po->layers[l].tl);
    ab_mem_free(ev.ev);
    ab_mem_free(script_bytes);
    ab_arena_free(&arena);
    return rc;
}

int cmd_play(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"script", required_argument, NULL, 'S'},
        {"script-file", required_argument, NULL, 'F'},
        {"duration", required_argument, NULL, 'd'},
        {"fps", required_argument, NULL, 'r'},
        {"output", required_argument, NULL, 'o'},
        {"layer", required_argument, NULL, 'L'},
        {"trace", no_argument, NULL, 't'},
        {"model", required_argument, NULL, 'm'},
        {"skeleton", required_argument, NULL, 's'},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    play_opts po;
    memset(&po, 0, sizeof po);
    po.out = "-";
    po.fps = (ab_rate){60, 1};
    /* At most one layer per argument: argc bounds them. */
    layer *layers = ab_mem_alloc(sizeof *layers * (size_t)(argc > 0 ? argc : 1));
    if (!layers) {
        fprintf(stderr, "anim-bake play: out of memory\n");
        return AB_EXIT_FAIL;
    }
    po.layers = layers;
    int rc = -1, opt;
    optind = 1;
    opterr = 0;
    while (rc < 0 && (opt = getopt_long(argc, argv, ":o:qh", longopts, NULL)) != -1) {
        switch (opt) {
        case 'S':
            po.script = optarg;
            break;
        case 'F':
            po.script_file = optarg;
            break;
        case 'd':
            if (!ab_cli_double(optarg, 0.0, 1e9, &po.duration))
                rc = ab_cli_usage_error("play", "--duration '%s' is not a number of seconds "
                                        "in 0..1e9", optarg);
            po.has_duration = true;
            break;
        case 'r':
            if (!ab_rate_parse(optarg, &po.fps))
                rc = ab_cli_usage_error("play", "--fps '%s' is not a rate: a whole number or a "
                                        "ratio of whole numbers (60, 30000/1001)", optarg);
            break;
        case 'o':
            po.out = optarg;
            break;
        case 'L':
            if (!parse_layer_syntax(optarg, &layers[po.nlayers]))
                rc = ab_cli_usage_error("play", "--layer '%s' is not "
                                        "NAME:WEIGHT[:additive][:mask=ALIAS,...] with WEIGHT in "
                                        "[0, 1]", optarg);
            else
                po.nlayers++;
            break;
        case 't':
            po.trace = true;
            break;
        case 'm':
            po.model = optarg;
            break;
        case 's':
            po.skeleton = optarg;
            break;
        case 'q':
            ab_cli_quiet = true;
            break;
        case 'h':
            usage(stdout);
            rc = AB_EXIT_OK;
            break;
        default:
            rc = ab_opt_fail("play", opt, argv, longopts);
            break;
        }
    }
    if (rc < 0) {
        if (argc - optind > 1)
            rc = ab_cli_usage_error("play", "expected at most one DIR");
        else if (!po.script == !po.script_file)
            rc = ab_cli_usage_error("play", "give one of --script and --script-file");
        else if (!po.has_duration)
            rc = ab_cli_usage_error("play", "missing --duration");
    }
    if (rc < 0) {
        po.dir = argc - optind == 1 ? argv[optind] : NULL;
        rc = run(&po);
    }
    ab_mem_free(layers);
    return rc;
}
