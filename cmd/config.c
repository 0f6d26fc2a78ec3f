/* anim-bake config: check a character folder; print the configuration
 * reference (generated from the tables the readers validate against). */
#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cmd/cli.h"
#include "cmd/commands.h"
#include "cmd/options.h"
#include "config/config.h"
#include "config/limits.h"
#include "config/scenefile.h"
#include "core/bake.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: anim-bake config check [DIR] [--model FILE] [--skeleton FILE] [-q]\n"
            "       anim-bake config reference\n"
            "\n"
            "check      loads a character folder (bones.cfg, actions.cfg, keyframes/,\n"
            "           limits.cfg) and reports every problem as path:line:col; prints what\n"
            "           it found: the rest skeleton, aliases, dynamic bones, joint limits,\n"
            "           pose files, standalone keyframes and actions. Without DIR: the\n"
            "           embedded default character.\n"
            "           Exit 1 when there is an error; warnings alone (such as OFFSET\n"
            "           differences between pose files) exit 0.\n"
            "reference  every element and attribute of bones.cfg, actions.cfg, scene\n"
            "           files and limits.cfg, with its type, default and meaning\n"
            "\n"
            "  --model FILE     rigged model whose skeleton is the rest skeleton\n"
            "  --skeleton FILE  BVH whose hierarchy is the rest skeleton\n"
            "  -q, --quiet      no warnings\n"
            "  -h, --help       this help\n");
}

static void print_ease(const ab_ease *e)
{
    printf("%s", ab_ease_name(e->kind));
    if (e->kind == AB_EASE_SPRING)
        printf(" (a %g, w %g)", e->decay, e->frequency);
}

static void print_action(const ab_character *ch, int i)
{
    const ab_char_action *ca = &ch->actions[i];
    const ab_action *a = &ca->act;
    printf("  %s%s: %s, blend in %g s ", a->name, i == ch->default_action ? " (default)" : "",
           a->cancelable ? "cancelable" : "not cancelable", a->blend_in);
    print_ease(&a->blend_ease);
    if (ca->file >= 0 || ca->model_clip >= 0) {
        double total = 0;
        for (int k = 0; k < a->nkeys; k++)
            total += a->keys[k].time;
        printf(", clip %s: %d frames, %g s\n",
               ca->file >= 0 ? ch->files[ca->file].path : ch->model->clips[ca->model_clip].name,
               a->nkeys, total);
        return;
    }
    printf(", %d keyframe%s:", a->nkeys, a->nkeys == 1 ? "" : "s");
    for (int k = 0; k < a->nkeys; k++) {
        printf(" %s %g s ", a->keys[k].label, a->keys[k].time);
        print_ease(&a->keys[k].ease);
        if (k + 1 < a->nkeys)
            putchar(',');
    }
    putchar('\n');
}

/* limits.cfg as config check reads it: what it found, and how far it could
 * check it. */
typedef struct limits_check {
    ab_limits_cfg cfg;
    bool found;
    int balls, hinges; /* limits put on the rest skeleton */
} limits_check;

/* limits.cfg, checked as far as the rest of the folder allows (what depends
 * on a part with an error is not checked): its own syntax and values
 * always; its aliases when bones.cfg has no error; and, when besides there
 * is a rest skeleton holding every bone of bones.cfg, each limit put on its
 * bone there, as the bake puts it. An element with an error defines
 * nothing, but the others still go on the skeleton: one run reports every
 * problem, not a layer of them. */
static bool check_limits(const ab_character *ch, ab_arena *a, limits_check *lc, ab_diag *d)
{
    memset(lc, 0, sizeof *lc);
    bool read_ok = ab_limits_load_for_character(ch, NULL, a, &lc->cfg, &lc->found, d);
    if (!lc->found || !ch->aliases_on_rest || !lc->cfg.entries)
        return read_ok;
    ab_joint_limit *lim = ab_arena_array(a, (size_t)ch->rest.count, sizeof *lim);
    if (!lim)
        return ab_diag_error(d, AB_E_NOMEM, lc->cfg.path, 0, 0, "out of memory");
    bool ok = ab_limits_map(&lc->cfg, ch, &ch->rest, lim, d);
    for (int j = 0; j < ch->rest.count; j++) {
        lc->balls += lim[j].type == AB_LIMIT_BALL;
        lc->hinges += lim[j].type == AB_LIMIT_HINGE;
    }
    return read_ok && ok;
}

/* How far limits.cfg was checked, for the summary line. */
static const char *limits_checked(const ab_character *ch, const limits_check *lc)
{
    if (!lc->found)
        return "no limits.cfg";
    if (!ch->bones_complete)
        return "limits.cfg checked for its syntax and values only (bones.cfg has an error)";
    if (!ch->aliases_on_rest)
        return ch->rest_source ? "limits.cfg checked, not on the rest skeleton (a bone of "
                                 "bones.cfg is not in it)"
                               : "limits.cfg checked, not on the rest skeleton (there is none)";
    return "limits.cfg checked";
}

/* The stand pose's size on each axis of the character's space: the
 * tallest is the up axis a scene's <Character up=> names, and its size the
 * height that scale= brings to the scene's units (a rig 3 cm tall along
 * Z baked lying on the floor, its size and axis found by trial). */
static void print_stand_size(const ab_character *ch)
{
    const ab_skel *s = &ch->rest;
    if (ch->default_action < 0 || s->count < 1)
        return;
    const ab_action *stand = &ch->actions[ch->default_action].act;
    if (stand->nkeys < 1)
        return;
    ab_xform *model = malloc(sizeof *model * (size_t)s->count);
    if (!model)
        return;
    ab_pose_to_model(s, stand->keys[0].pose, NULL, model);
    ab_v3 lo = model[0].t, hi = model[0].t;
    for (int j = 1; j < s->count; j++) {
        ab_v3 t = model[j].t;
        lo = ab_v3_make(fmin(lo.x, t.x), fmin(lo.y, t.y), fmin(lo.z, t.z));
        hi = ab_v3_make(fmax(hi.x, t.x), fmax(hi.y, t.y), fmax(hi.z, t.z));
    }
    ab_v3 d = ab_v3_sub(hi, lo);
    printf("stand pose: %g x %g x %g (X, Y, Z: its joints' extent)", d.x, d.y, d.z);
    int head = ab_character_find_alias(ch, "HEAD"), lf = ab_character_find_alias(ch, "L_FOOT"),
        rf = ab_character_find_alias(ch, "R_FOOT");
    if (head >= 0 && lf >= 0 && rf >= 0) {
        /* the head over the feet: the up axis, whatever the arms spread */
        ab_v3 feet = ab_v3_scale(ab_v3_add(model[lf].t, model[rf].t), 0.5);
        ab_v3 v = ab_v3_sub(model[head].t, feet);
        double ax = fabs(v.x), ay = fabs(v.y), az = fabs(v.z);
        int axis = ay >= ax && ay >= az ? 1 : az >= ax ? 2 : 0;
        double c = axis == 0 ? v.x : axis == 1 ? v.y : v.z;
        double size = axis == 0 ? d.x : axis == 1 ? d.y : d.z;
        printf(", the head over the feet along %c%c: %g tall", c < 0 ? '-' : '+', "XYZ"[axis], size);
    }
    putchar('\n');
    free(model);
}

static void print_summary(const ab_character *ch, const limits_check *lc)
{
    const ab_skel *s = &ch->rest;
    int joints = ab_skel_joint_count(s);
    printf("character: %s\n", ch->dir);
    printf("rest skeleton: %s (%s): %d joints, %d End Sites, %d channels\n", ch->rest_source,
           ch->rest_how, joints, s->count - joints, s->nchannels);
    if (ch->model)
        printf("model: %s: %d clips\n", ch->model_path, ch->model->nclips);
    print_stand_size(ch);
    int naliased = 0;
    for (int j = 0; j < s->count; j++)
        naliased += ch->alias[j] != NULL;
    printf("aliases: %d\n", naliased);
    int ndyn = ab_character_dynamic(ch, NULL, 0);
    printf("dynamic bones (no alias): %d", ndyn);
    for (int j = 0; j < s->count; j++)
        if (ab_bake_dynamic(s, (const char *const *)ch->alias, j))
            printf(" %s", s->joints[j].name);
    putchar('\n');
    int nlimited = lc->balls + lc->hinges;
    if (lc->found)
        printf("limits: %s: %d joint%s (%d Ball, %d Hinge)\n", lc->cfg.path, nlimited,
               nlimited == 1 ? "" : "s", lc->balls, lc->hinges);
    else
        printf("limits: none (no %s)\n", AB_LIMITS_FILE);
    printf("pose files: %d\n", ch->nfiles);
    for (int i = 0; i < ch->nfiles; i++) {
        const ab_char_file *f = &ch->files[i];
        printf("  %s: %ld frame%s", f->path, f->nframes, f->nframes == 1 ? "" : "s");
        if (f->offset_diffs + f->end_site_diffs > 0) {
            char what[64], where[AB_ERR_MSG_MAX / 2];
            ab_char_file_offset_words(f, what, sizeof what, where, sizeof where);
            printf(", %s from the rest skeleton's (up to %.6g, %s)", what, f->max_offset_diff,
                   where);
        }
        putchar('\n');
    }
    printf("standalone keyframes: %d\n", ch->nposes);
    for (int i = 0; i < ch->nposes; i++) {
        const ab_char_pose *p = &ch->poses[i];
        printf("  %s: %s, time %g s, ", p->name, ch->files[p->file].path, p->time);
        print_ease(&p->ease);
        putchar('\n');
    }
    printf("actions: %d\n", ch->nactions);
    for (int i = 0; i < ch->nactions; i++)
        print_action(ch, i);
}

static int config_check(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"model", required_argument, NULL, 'm'},
        {"skeleton", required_argument, NULL, 's'},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    ab_char_opts o = {0};
    int opt;
    optind = 1;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":qh", longopts, NULL)) != -1) {
        switch (opt) {
        case 'm':
            o.model = optarg;
            break;
        case 's':
            o.skeleton = optarg;
            break;
        case 'q':
            ab_cli_quiet = true;
            break;
        case 'h':
            usage(stdout);
            return AB_EXIT_OK;
        default:
            return ab_opt_fail("config", opt, argv, longopts);
        }
    }
    if (argc - optind > 1)
        return ab_cli_usage_error("config", "expected at most one DIR");
    const char *dir = argc - optind == 1 ? argv[optind] : NULL;
    int errors = 0;
    o.flags = AB_CHAR_WARN_OFFSETS;
    o.on_error = ab_cli_print_counted;
    o.user = &errors;
    ab_err err;
    ab_cli_err_init(&err);
    ab_arena arena;
    ab_arena_init(&arena);
    ab_character ch;
    bool ok = ab_character_load(dir, &o, &arena, &ch, &err);
    if (!ok && errors == 0) { /* an error that did not go through the sink */
        ab_cli_fail(&err);
        errors = 1;
    }
    limits_check lc;
    ab_diag d = {&err, ab_cli_print_counted, &errors, 0};
    ok &= check_limits(&ch, &arena, &lc, &d);
    if (ok)
        print_summary(&ch, &lc);
    fflush(stdout);
    if (!ok || err.warnings)
        ab_cli_note("%s: %d error%s, %d warning%s; %s", ch.dir, errors, errors == 1 ? "" : "s",
                    err.warnings, err.warnings == 1 ? "" : "s", limits_checked(&ch, &lc));
    ab_arena_free(&arena);
    return ok ? AB_EXIT_OK : AB_EXIT_FAIL;
}

static const char *type_name(ab_xs_type t)
{
    switch (t) {
    case AB_XS_STRING:
        return "text";
    case AB_XS_NAME:
        return "name";
    case AB_XS_PATH:
        return "path";
    case AB_XS_BOOL:
        return "true|false|1|0";
    case AB_XS_NUMBER:
        return "number";
    case AB_XS_CHOICE:
        return "choice";
    }
    return "?";
}

static void print_attr(const ab_xs_attr *a)
{
    printf("    %s=", a->name);
    if (a->type == AB_XS_CHOICE)
        printf("%s", a->choices);
    else
        printf("%s", type_name(a->type));
    if (a->type == AB_XS_NUMBER) {
        bool lo = isfinite(a->lo), hi = isfinite(a->hi);
        if (lo)
            printf(" %s %g", a->lo_open ? ">" : ">=", a->lo);
        if (hi)
            printf("%s<= %g", lo ? ", " : " ", a->hi);
        if (a->unit)
            printf(" (%s)", a->unit);
    }
    if (a->required)
        printf("  required");
    else if (a->def)
        printf("  default: %s", a->def);
    else if (a->def_doc)
        printf("  default: %s", a->def_doc);
    printf("\n        %s\n", a->doc);
}

static void print_schema(const ab_xs_schema *s)
{
    printf("\n%s: %s\n", s->file, s->doc);
    for (const ab_xs_elem *e = s->elems; e->name; e++) {
        if (e->parent)
            printf("  <%s> in <%s>: %s\n", e->name, e->parent, e->doc);
        else
            printf("  <%s> (root): %s\n", e->name, e->doc);
        if (!e->attrs[0].name)
            printf("    (no attributes)\n");
        for (const ab_xs_attr *a = e->attrs; a->name; a++)
            print_attr(a);
    }
}

static int config_reference(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    int opt;
    optind = 1;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":h", longopts, NULL)) != -1) {
        if (opt == 'h') {
            usage(stdout);
            return AB_EXIT_OK;
        }
        return ab_opt_fail("config", opt, argv, longopts);
    }
    if (optind != argc)
        return ab_cli_usage_error("config", "reference takes no arguments");
    int n;
    const ab_xs_schema *const *schemas = ab_config_schemas(&n);
    printf("Element and attribute names match case-insensitively.\n");
    for (int i = 0; i < n; i++)
        print_schema(schemas[i]);
    print_schema(ab_scene_schema());
    print_schema(ab_limits_schema());
    return fflush(stdout) == 0 ? AB_EXIT_OK : AB_EXIT_FAIL;
}

int cmd_config(int argc, char **argv)
{
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        usage(stdout);
        return AB_EXIT_OK;
    }
    if (argc < 2)
        return ab_cli_usage_error("config", "missing subcommand (check or reference)");
    if (strcmp(argv[1], "check") == 0)
        return config_check(argc - 1, argv + 1);
    if (strcmp(argv[1], "reference") == 0)
        return config_reference(argc - 1, argv + 1);
    return ab_cli_usage_error("config", "unknown subcommand '%s' (check or reference)", argv[1]);
}
