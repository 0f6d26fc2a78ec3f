/* anim-bake ik: FABRIK on every selected frame of a BVH, toward targets
 * given on the command line or per frame in a CSV, with the character's
 * joint limits and pole targets; the result streams to a BVH with the
 * input's joints and channel orders, and optionally per-frame stats. */
#include <getopt.h>
#include <limits.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cmd/cli.h"
#include "cmd/commands.h"
#include "cmd/options.h"
#include "config/config.h"
#include "config/limits.h"
#include "core/bvh.h"
#include "core/fabrik.h"
#include "core/io.h"
#include "core/jsonw.h"
#include "core/resample.h"

static void usage(FILE *f)
{
    fprintf(
        f,
        "usage: anim-bake ik IN.bvh --effector NAME[=X,Y,Z][,w=W][,chain=N][,q=QX,QY,QZ,QW]...\n"
        "                    [--config DIR] [--targets FILE.csv] [--limits FILE | --no-limits]\n"
        "                    [--pole NAME=X,Y,Z]... [--iterations N] [--tolerance T] [--plain]\n"
        "                    [--frames a:b[:step]] [--stats FILE.json] [-o OUT.bvh] [-q]\n"
        "\n"
        "Moves joints to targets with FABRIK on every selected frame and writes the\n"
        "frames as BVH with the input's joints and channel orders. Targets are in the\n"
        "space 'anim-bake positions' prints (the file's axes and units, root\n"
        "translation included) and pull the joint's origin (R_HAND moves the wrist).\n"
        "\n"
        "  -e, --effector SPEC  NAME is a bone alias (with --config) or a joint name;\n"
        "                       X,Y,Z its target on every frame; w= its weight where\n"
        "                       chains meet (default 1), chain= the bones it pulls\n"
        "                       (default 0: up to the root), q= the joint's wanted\n"
        "                       orientation (a quaternion in the same space). Without\n"
        "                       X,Y,Z the joint stays where the input frame has it\n"
        "                       unless --targets moves it. Repeatable.\n"
        "  -c, --config DIR     character folder: aliases (bones.cfg) and joint limits\n"
        "                       (limits.cfg, when the folder has one)\n"
        "  -t, --targets FILE   CSV 'frame,effector,x,y,z[,qx,qy,qz,qw]' with 0-based\n"
        "                       input frames; a row overrides that effector's target on\n"
        "                       that frame; rows for frames outside --frames are unused\n"
        "  -l, --limits FILE    joint limits (limits.cfg schema) instead of DIR/limits.cfg\n"
        "                       (needs --config: the file names bones by alias)\n"
        "      --no-limits      ignore DIR/limits.cfg\n"
        "  -p, --pole SPEC      NAME=X,Y,Z: the knee or elbow NAME bends toward X,Y,Z\n"
        "  -n, --iterations N   iteration cap per frame, 1..%d (default %d)\n"
        "      --tolerance T    distance at which a target counts as reached, in the\n"
        "                       file's units, > 0 (default %g)\n"
        "      --plain          plain FABRIK iterations, no accelerated steps: over a\n"
        "                       clip, a chain follows targets that move a little\n"
        "                       without jumping to another of its solutions; some\n"
        "                       frames may need a higher --iterations\n"
        "  -f, --frames SEL     the input frames to solve and write: one slice\n"
        "                       a:b[:step] (0-based, b excluded; default all)\n"
        "  -s, --stats FILE     per-frame iterations, error and reached flag of every\n"
        "                       effector as JSON\n"
        "  -o, --output FILE    the BVH to write ('-' = standard output, the default)\n"
        "  -q, --quiet          no notes or warnings\n"
        "  -h, --help           this help\n",
        AB_FABRIK_MAX_ITERATIONS, AB_FABRIK_DEFAULT_ITERATIONS, AB_FABRIK_DEFAULT_TOLERANCE);
}

/* ---- option values ------------------------------------------------------ */

typedef struct eff_spec {
    const char *arg;  /* the option's text */
    const char *name; /* alias or joint name (points into a copy of arg) */
    bool has_target;
    ab_v3 target;
    bool has_orient;
    ab_quat orient;
    double weight;
    int chain;
    bool nonfinite; /* a number was nan or inf: bad input, not bad usage */
} eff_spec;

typedef struct ik_opts {
    const char *in, *out, *config, *targets, *limits, *frames, *stats;
    bool no_limits, plain;
    long iterations;
    double tolerance;
    eff_spec *effs;
    int neffs;
    eff_spec *poles;
    int npoles;
} ik_opts;

/* 0: a finite number; 1: not a number at all; 2: a number that is not
 * finite (nan, inf, 1e999). */
static int parse_num(const char *s, double *out)
{
    ab_xs_status st = ab_xs_parse_number(s, out);
    if (st == AB_XS_OK)
        return 0;
    if (st == AB_XS_OUT_OF_RANGE)
        return 2;
    char *end;
    double v = strtod(s, &end);
    if (end != s && *end == '\0' && !isfinite(v))
        return 2;
    return 1;
}

/* Splits the text after '=' at commas into at most max tokens (in place). */
static int split_commas(char *s, char **tok, int max)
{
    int n = 0;
    for (;;) {
        if (n == max)
            return -1;
        tok[n++] = s;
        char *c = strchr(s, ',');
        if (!c)
            return n;
        *c = '\0';
        s = c + 1;
    }
}

#define SPEC_MAX_TOKENS 16

/* NAME[=X,Y,Z][,key=value...] for --effector (allow_keys) or NAME=X,Y,Z for
 * --pole. False: a usage error was printed, *rc holds the status. */
/* The unit quaternion of q (finite), scaled first by its largest part so
 * that a tiny one (1e-20 each) does not square to zero; false for zero. */
static bool unit_orient(ab_quat *q)
{
    double m = fmax(fmax(fabs(q->x), fabs(q->y)), fmax(fabs(q->z), fabs(q->w)));
    if (!(m > 0))
        return false;
    ab_quat a = {q->x / m, q->y / m, q->z / m, q->w / m};
    double l = sqrt(ab_quat_dot(a, a));
    *q = (ab_quat){a.x / l, a.y / l, a.z / l, a.w / l};
    return true;
}

static bool parse_spec(const char *opt, char *arg, bool allow_keys, eff_spec *e, int *rc)
{
    const char *orig = e->arg;
    e->weight = 1.0;
    /* The name ends at '=' (coordinates follow) or, for an effector, at ','
     * (options only). */
    char *eq = arg + strcspn(arg, allow_keys ? "=," : "=");
    bool opts_only = *eq == ',';
    if (!*eq)
        eq = NULL;
    else
        *eq = '\0';
    e->name = arg;
    if (!arg[0]) {
        *rc = ab_cli_usage_error("ik", "%s '%s': missing the name before '='", opt, orig);
        return false;
    }
    if (!eq) {
        if (allow_keys)
            return true;
        *rc = ab_cli_usage_error("ik", "%s '%s': expected NAME=X,Y,Z", opt, orig);
        return false;
    }
    char *tok[SPEC_MAX_TOKENS];
    int n = split_commas(eq + 1, tok, SPEC_MAX_TOKENS);
    if (n < 0) {
        *rc = ab_cli_usage_error("ik", "%s '%s': too many values", opt, orig);
        return false;
    }
    int i = 0, plain = 0;
    double v[3];
    while (i < n && !strchr(tok[i], '=')) {
        if (plain == 3) {
            *rc = ab_cli_usage_error("ik", "%s '%s': more than three coordinates", opt, orig);
            return false;
        }
        int st = parse_num(tok[i], &v[plain]);
        if (st == 1) {
            *rc = ab_cli_usage_error("ik", "%s '%s': '%s' is not a number", opt, orig, tok[i]);
            return false;
        }
        if (st == 2)
            e->nonfinite = true;
        plain++;
        i++;
    }
    if (opts_only && plain > 0) {
        *rc = ab_cli_usage_error("ik",
                                 "%s '%s': coordinates follow the name after '=' "
                                 "(NAME=X,Y,Z)",
                                 opt, orig);
        return false;
    }
    if (plain != 3 && !(plain == 0 && allow_keys)) {
        *rc = ab_cli_usage_error("ik", "%s '%s': expected three coordinates X,Y,Z", opt, orig);
        return false;
    }
    if (plain == 3) {
        e->has_target = true;
        e->target = ab_v3_make(v[0], v[1], v[2]);
    }
    if (i < n && !allow_keys) {
        *rc = ab_cli_usage_error("ik", "%s '%s': expected NAME=X,Y,Z only", opt, orig);
        return false;
    }
    bool seen_w = false, seen_chain = false;
    while (i < n) {
        char *key = tok[i], *val = strchr(tok[i], '=');
        if (!val) {
            *rc = ab_cli_usage_error("ik", "%s '%s': '%s' is not key=value (w=, chain=, q=)", opt,
                                     orig, tok[i]);
            return false;
        }
        *val++ = '\0';
        i++;
        if (strcmp(key, "w") == 0 && !seen_w) {
            seen_w = true;
            int st = parse_num(val, &e->weight);
            if (st == 2)
                e->nonfinite = true;
            else if (st == 1 || e->weight < 0) {
                *rc = ab_cli_usage_error("ik", "%s '%s': w= wants a weight >= 0, not '%s'", opt,
                                         orig, val);
                return false;
            }
        } else if (strcmp(key, "chain") == 0 && !seen_chain) {
            seen_chain = true;
            long c;
            if (!ab_cli_long(val, 0, AB_SKEL_MAX_JOINTS, &c)) {
                *rc = ab_cli_usage_error("ik", "%s '%s': chain= wants a bone count 0..%d, not '%s'",
                                         opt, orig, AB_SKEL_MAX_JOINTS, val);
                return false;
            }
            e->chain = (int)c;
        } else if (strcmp(key, "q") == 0 && !e->has_orient) {
            double q[4];
            const char *qt[4] = {val, NULL, NULL, NULL};
            for (int k = 1; k < 4; k++)
                qt[k] = i < n && !strchr(tok[i], '=') ? tok[i++] : NULL;
            for (int k = 0; k < 4; k++) {
                int st = qt[k] ? parse_num(qt[k], &q[k]) : 1;
                if (st == 2) {
                    e->nonfinite = true;
                    q[k] = 0;
                } else if (st == 1) {
                    *rc = ab_cli_usage_error("ik", "%s '%s': q= wants four numbers QX,QY,QZ,QW",
                                             opt, orig);
                    return false;
                }
            }
            e->has_orient = true;
            e->orient = (ab_quat){q[0], q[1], q[2], q[3]};
            if (!e->nonfinite && !unit_orient(&e->orient)) {
                *rc = ab_cli_usage_error("ik", "%s '%s': q= must not be the zero quaternion", opt,
                                         orig);
                return false;
            }
        } else {
            bool known = !strcmp(key, "w") || !strcmp(key, "chain") || !strcmp(key, "q");
            *rc = ab_cli_usage_error("ik", "%s '%s': %s '%s='", opt, orig,
                                     known ? "repeated" : "unknown key (w=, chain=, q=)", key);
            return false;
        }
    }
    return true;
}

/* ---- the solve ------------------------------------------------------------ */

typedef struct effector {
    const char *name; /* as the user wrote it first */
    int joint;
    const eff_spec *spec; /* the --effector, or NULL (from the CSV only) */
} effector;

/* One CSV row. */
typedef struct row {
    long frame;
    int eff;
    ab_v3 target;
    bool orient_given; /* 9 columns: the orientation is the row's (none when empty) */
    bool has_orient;
    ab_quat orient;
    int line;
    int next; /* next row of the same frame, -1 */
} row;

typedef struct ik_run {
    const ik_opts *o;
    ab_arena *a;
    ab_err *err;
    ab_clip clip;
    bool have_char;
    ab_character ch;
    effector *effs;
    int neffs, cap_effs;
    ab_fabrik_pole *poles;
    const char **pole_names;
    int npoles;
    row *rows;
    int nrows;
    int *first_row; /* per input frame */
    ab_joint_limit *limits;
    const char *limits_path;
} ik_run;

/* The joint NAME stands for: an alias of the character first, then a joint
 * name of the input. path/line/col locate NAME for the error (NULL: the
 * command line, `what` names the option). */
static int resolve(ik_run *r, const char *name, const char *what, const char *path, int line,
                   int col)
{
    const ab_skel *s = &r->clip.skel;
    int j = -1;
    if (r->have_char) {
        const char *bone = ab_character_alias_bone(&r->ch, name);
        if (bone) {
            j = ab_skel_find(s, bone);
            if (j < 0) {
                ab_err_set(r->err, AB_E_UNKNOWN, path, line, col,
                           "%s%s'%s' is bone '%s' in %s, but %s has no joint of that name",
                           what ? what : "", what ? " " : "", name, bone, r->ch.bones_path,
                           r->o->in);
                return -1;
            }
        }
    }
    if (j < 0)
        j = ab_skel_find(s, name);
    if (j < 0) {
        if (r->have_char)
            ab_err_set(r->err, AB_E_UNKNOWN, path, line, col,
                       "%s%s'%s' is neither an alias in %s nor a joint of %s", what ? what : "",
                       what ? " " : "", name, r->ch.bones_path, r->o->in);
        else
            ab_err_set(r->err, AB_E_UNKNOWN, path, line, col,
                       "%s%s'%s' is not a joint of %s (aliases need --config)", what ? what : "",
                       what ? " " : "", name, r->o->in);
        return -1;
    }
    if (s->joints[j].parent < 0) {
        ab_err_set(r->err, AB_E_RANGE, path, line, col,
                   "%s%s'%s' is the root joint '%s': IK moves joints below the root",
                   what ? what : "", what ? " " : "", name, s->joints[j].name);
        return -1;
    }
    return j;
}

static int find_effector(const ik_run *r, int joint)
{
    for (int i = 0; i < r->neffs; i++)
        if (r->effs[i].joint == joint)
            return i;
    return -1;
}

static bool add_effector(ik_run *r, const char *name, int joint, const eff_spec *spec)
{
    if (r->neffs == r->cap_effs) {
        int ncap = r->cap_effs ? r->cap_effs * 2 : 8;
        effector *n = ab_arena_array(r->a, (size_t)ncap, sizeof *n);
        if (!n)
            return ab_err_set(r->err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
        if (r->neffs)
            memcpy(n, r->effs, sizeof *n * (size_t)r->neffs);
        r->effs = n;
        r->cap_effs = ncap;
    }
    r->effs[r->neffs++] = (effector){name, joint, spec};
    return true;
}

static bool nomem(ik_run *r)
{
    return ab_err_set(r->err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
}

static bool setup_effectors(ik_run *r)
{
    const ik_opts *o = r->o;
    for (int i = 0; i < o->neffs; i++) {
        const eff_spec *e = &o->effs[i];
        if (e->nonfinite)
            return ab_err_set(r->err, AB_E_NUMBER, NULL, 0, 0,
                              "--effector %s: the target, weight and orientation must be finite",
                              e->arg);
        if (e->has_target && !ab_fabrik_coord_ok(e->target))
            return ab_err_set(r->err, AB_E_RANGE, NULL, 0, 0,
                              "--effector %s: a target coordinate is beyond %g", e->arg,
                              AB_FABRIK_MAX_COORD);
        int j = resolve(r, e->name, "--effector", NULL, 0, 0);
        if (j < 0)
            return false;
        int k = find_effector(r, j);
        if (k >= 0)
            return ab_err_set(r->err, AB_E_DUPLICATE, NULL, 0, 0,
                              "--effector %s: joint '%s' already has an effector (--effector %s)",
                              e->arg, r->clip.skel.joints[j].name, r->effs[k].spec->arg);
        if (!add_effector(r, e->name, j, e))
            return false;
    }
    r->poles = ab_arena_array(r->a, (size_t)o->npoles + 1, sizeof *r->poles);
    r->pole_names = ab_arena_array(r->a, (size_t)o->npoles + 1, sizeof *r->pole_names);
    if (!r->poles || !r->pole_names)
        return nomem(r);
    for (int i = 0; i < o->npoles; i++) {
        const eff_spec *p = &o->poles[i];
        if (p->nonfinite)
            return ab_err_set(r->err, AB_E_NUMBER, NULL, 0, 0,
                              "--pole %s: the pole position must be finite", p->arg);
        if (!ab_fabrik_coord_ok(p->target))
            return ab_err_set(r->err, AB_E_RANGE, NULL, 0, 0,
                              "--pole %s: a coordinate is beyond %g", p->arg, AB_FABRIK_MAX_COORD);
        int j = resolve(r, p->name, "--pole", NULL, 0, 0);
        if (j < 0)
            return false;
        for (int k = 0; k < r->npoles; k++)
            if (r->poles[k].joint == j)
                return ab_err_set(r->err, AB_E_DUPLICATE, NULL, 0, 0,
                                  "--pole %s: joint '%s' already has a pole (--pole %s)", p->arg,
                                  r->clip.skel.joints[j].name, o->poles[k].arg);
        r->pole_names[r->npoles] = p->name;
        r->poles[r->npoles++] = (ab_fabrik_pole){j, p->target};
    }
    return true;
}

/* ---- targets CSV ------------------------------------------------------------ */

typedef struct csv_field {
    const char *s; /* NUL-terminated, trimmed */
    int col;       /* 1-based byte column of its first byte (of the field start if empty) */
} csv_field;

#define CSV_MAX_FIELDS 9

static bool csv_blank(char c)
{
    return c == ' ' || c == '\t';
}

/* Splits one line (NUL-terminated, modified in place) into trimmed fields.
 * Returns the count, or CSV_MAX_FIELDS + 1 when there are more. */
static int csv_split(char *line, csv_field *f, int *extra_col)
{
    int n = 0;
    char *p = line;
    for (;;) {
        char *start = p;
        while (*p && *p != ',')
            p++;
        char *end = p;
        bool last = *p == '\0';
        if (n == CSV_MAX_FIELDS) {
            *extra_col = (int)(start - line) + 1;
            return CSV_MAX_FIELDS + 1;
        }
        char *s = start;
        while (s < end && csv_blank(*s))
            s++;
        char *e = end;
        while (e > s && csv_blank(e[-1]))
            e--;
        *e = '\0';
        f[n].s = s;
        f[n].col = (int)(s - line) + 1;
        n++;
        if (last)
            return n;
        p = end + 1;
    }
}

static bool csv_number(ik_run *r, const char *path, int line, const csv_field *f, const char *what,
                       double *out)
{
    int st = parse_num(f->s, out);
    if (st == 0)
        return true;
    if (!f->s[0])
        return ab_err_set(r->err, AB_E_NUMBER, path, line, f->col, "missing %s", what);
    if (st == 2)
        return ab_err_set(r->err, AB_E_NUMBER, path, line, f->col, "%s '%s' is not finite", what,
                          f->s);
    return ab_err_set(r->err, AB_E_NUMBER, path, line, f->col, "%s '%s' is not a number", what,
                      f->s);
}

static bool read_targets(ik_run *r)
{
    const char *path = r->o->targets;
    char *bytes;
    size_t len;
    if (!ab_file_read(path, AB_IO_MAX_FILE, &bytes, &len, r->err))
        return false;
    bool ok = false;
    int cap = 0;
    static const char *const want[CSV_MAX_FIELDS] = {"frame", "effector", "x",  "y", "z",
                                                     "qx",    "qy",       "qz", "qw"};
    int ncols = 0;
    r->first_row = ab_arena_array(r->a, (size_t)r->clip.frames, sizeof *r->first_row);
    if (!r->first_row) {
        nomem(r);
        goto done;
    }
    for (long f = 0; f < r->clip.frames; f++)
        r->first_row[f] = -1;
    if (memchr(bytes, '\0', len)) {
        size_t off = (size_t)((char *)memchr(bytes, '\0', len) - bytes);
        int l, c;
        ab_err_locate(bytes, len, off, &l, &c);
        ab_err_set(r->err, AB_E_SYNTAX, path, l, c, "a NUL byte in the CSV");
        goto done;
    }
    char *p = bytes;
    if (len >= 3 && (unsigned char)p[0] == 0xEF && (unsigned char)p[1] == 0xBB &&
        (unsigned char)p[2] == 0xBF)
        p += 3;
    int lineno = 0;
    int col0 = p == bytes ? 0 : 3; /* the byte order mark shifts line 1 */
    while (*p) {
        lineno++;
        /* lines end in LF, CR LF or a lone CR, as in every file read */
        char *nl = p + strcspn(p, "\r\n");
        char *next = *nl == '\r' && nl[1] == '\n' ? nl + 2 : *nl ? nl + 1 : nl;
        *nl = '\0';
        char *line = p;
        int shift = lineno == 1 ? col0 : 0;
        p = next;
        const char *t = line;
        while (csv_blank(*t))
            t++;
        if (!*t || *t == '#')
            continue;
        csv_field fl[CSV_MAX_FIELDS];
        int extra = 0;
        int linelen = (int)strlen(line);
        int n = csv_split(line, fl, &extra);
        for (int i = 0; i < n && i < CSV_MAX_FIELDS; i++)
            fl[i].col += shift;
        if (ncols == 0) {
            if (n != 5 && n != 9) {
                ab_err_set(r->err, AB_E_SYNTAX, path, lineno, 1 + shift,
                           "the header must be frame,effector,x,y,z or "
                           "frame,effector,x,y,z,qx,qy,qz,qw");
                goto done;
            }
            for (int i = 0; i < n; i++)
                if (!ab_xml_name_is(fl[i].s, want[i])) {
                    ab_err_set(r->err, AB_E_SYNTAX, path, lineno, fl[i].col,
                               "header column %d is '%s', expected '%s'", i + 1, fl[i].s, want[i]);
                    goto done;
                }
            ncols = n;
            continue;
        }
        if (n != ncols) {
            int col = n > ncols ? (n > CSV_MAX_FIELDS ? extra + shift : fl[ncols].col)
                                : linelen + 1 + shift;
            ab_err_set(r->err, AB_E_SYNTAX, path, lineno, col, "%s fields: the header has %d",
                       n > ncols ? "too many" : "too few", ncols);
            goto done;
        }
        long frame;
        if (!ab_cli_long(fl[0].s, 0, LONG_MAX, &frame)) {
            char *end;
            errno = 0;
            (void)strtol(fl[0].s, &end, 10);
            bool whole = end != fl[0].s && !*end;
            bool neg = whole && fl[0].s[0] == '-';
            bool huge = whole && !neg && errno == ERANGE;
            ab_err_set(r->err, neg || huge ? AB_E_RANGE : AB_E_NUMBER, path, lineno, fl[0].col,
                       neg    ? "frame %s is negative (frames count from 0)"
                       : huge ? "frame %s is outside every clip (too large)"
                              : "frame '%s' is not a whole number",
                       fl[0].s);
            goto done;
        }
        if (frame >= r->clip.frames) {
            ab_err_set(r->err, AB_E_RANGE, path, lineno, fl[0].col,
                       "frame %ld is outside %s (%ld frames: 0..%ld)", frame, r->o->in,
                       r->clip.frames, r->clip.frames - 1);
            goto done;
        }
        if (!fl[1].s[0]) {
            ab_err_set(r->err, AB_E_SYNTAX, path, lineno, fl[1].col, "missing effector name");
            goto done;
        }
        int j = resolve(r, fl[1].s, "effector", path, lineno, fl[1].col);
        if (j < 0)
            goto done;
        int e = find_effector(r, j);
        if (e < 0) {
            const char *name = ab_arena_strdup(r->a, fl[1].s);
            if (!name) {
                nomem(r);
                goto done;
            }
            if (!add_effector(r, name, j, NULL))
                goto done;
            e = r->neffs - 1;
        }
        row rw = {frame, e, {0, 0, 0}, false, false, {0, 0, 0, 1}, lineno, -1};
        double v[4];
        static const char *const axes[4] = {"x", "y", "z", "qx"};
        for (int k = 0; k < 3; k++)
            if (!csv_number(r, path, lineno, &fl[2 + k], axes[k], &v[k]))
                goto done;
        rw.target = ab_v3_make(v[0], v[1], v[2]);
        for (int k = 0; k < 3; k++)
            if (!(fabs(v[k]) <= AB_FABRIK_MAX_COORD)) {
                ab_err_set(r->err, AB_E_RANGE, path, lineno, fl[2 + k].col,
                           "%s %s is beyond %g", axes[k], fl[2 + k].s, AB_FABRIK_MAX_COORD);
                goto done;
            }
        if (ncols == 9) {
            rw.orient_given = true;
            int empty = 0;
            for (int k = 0; k < 4; k++)
                empty += fl[5 + k].s[0] == '\0';
            if (empty != 4) {
                static const char *const qn[4] = {"qx", "qy", "qz", "qw"};
                for (int k = 0; k < 4; k++)
                    if (!csv_number(r, path, lineno, &fl[5 + k], qn[k], &v[k]))
                        goto done;
                rw.has_orient = true;
                rw.orient = (ab_quat){v[0], v[1], v[2], v[3]};
                if (!unit_orient(&rw.orient)) {
                    ab_err_set(r->err, AB_E_RANGE, path, lineno, fl[5].col,
                               "the orientation is the zero quaternion");
                    goto done;
                }
            }
        }
        for (int k = r->first_row[frame]; k >= 0; k = r->rows[k].next)
            if (r->rows[k].eff == e) {
                ab_err_set(r->err, AB_E_DUPLICATE, path, lineno, fl[1].col,
                           "effector %s has a second target on frame %ld (first on line %d)",
                           fl[1].s, frame, r->rows[k].line);
                goto done;
            }
        if (r->nrows == cap) {
            int ncap = cap ? cap * 2 : 64;
            row *nr = ab_arena_array(r->a, (size_t)ncap, sizeof *nr);
            if (!nr) {
                nomem(r);
                goto done;
            }
            if (r->nrows)
                memcpy(nr, r->rows, sizeof *nr * (size_t)r->nrows);
            r->rows = nr;
            cap = ncap;
        }
        rw.next = r->first_row[frame];
        r->rows[r->nrows] = rw;
        r->first_row[frame] = r->nrows++;
    }
    if (ncols == 0) {
        ab_err_set(r->err, AB_E_SYNTAX, path, lineno > 0 ? lineno : 1, 1,
                   "the CSV has no header line (frame,effector,x,y,z)");
        goto done;
    }
    ok = true;
done:
    ab_mem_free(bytes);
    return ok;
}

/* ---- limits ---------------------------------------------------------------- */

static bool setup_limits(ik_run *r)
{
    const ik_opts *o = r->o;
    if (!r->have_char || (o->no_limits && !o->limits))
        return true;
    int errors = 0;
    ab_diag d = {r->err, ab_cli_print_counted, &errors, 0};
    ab_limits_cfg cfg;
    bool found;
    if (!ab_limits_load_for_character(&r->ch, o->limits, r->a, &cfg, &found, &d))
        return false;
    if (!found)
        return true;
    r->limits_path = cfg.path;
    if (cfg.count == 0)
        return true;
    r->limits = ab_arena_array(r->a, (size_t)r->clip.skel.count, sizeof *r->limits);
    if (!r->limits)
        return ab_diag_error(&d, AB_E_NOMEM, NULL, 0, 0, "out of memory");
    return ab_limits_map(&cfg, &r->ch, &r->clip.skel, r->limits, &d);
}

/* Joints with fewer than three rotation channels turn only as the output
 * can write (ab_limits_from_channels); with or without a limits file. Its
 * warnings speak of the joints on the effectors' chains. */
static bool setup_channel_limits(ik_run *r)
{
    const ab_skel *s = &r->clip.skel;
    ab_joint_limit *lim = r->limits;
    unsigned char *turned = ab_arena_array(r->a, (size_t)s->count, 1);
    if (!turned || (!lim && !(lim = ab_arena_array(r->a, (size_t)s->count, sizeof *lim))))
        return nomem(r);
    for (int i = 0; i < r->neffs; i++) {
        int chain = r->effs[i].spec ? r->effs[i].spec->chain : 0;
        int j = s->joints[r->effs[i].joint].parent;
        for (int k = 0; j >= 0 && (chain == 0 || k < chain); k++, j = s->joints[j].parent)
            turned[j] = 1;
    }
    if (ab_limits_from_channels(s, lim, turned, r->o->in, r->err) > 0)
        r->limits = lim;
    return true;
}

/* A joint with two rotation channels turns about its first only (see
 * ab_limits_from_channels), and its second keeps the value the frame gives
 * it: its rotation R_first(a) R_second(b) is a hinge about the first axis
 * from R_second(b). So the solver's skeleton `iks` (a copy of s) takes
 * R_second(b) of frame `in` as those joints' rest rotation, which the
 * limits are taken from. Returns whether s has such a joint. */
static bool two_channel_rests(const ab_skel *s, const double *in, ab_skel *iks)
{
    static const ab_v3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    bool any = false;
    for (int j = 0; j < s->count; j++) {
        const ab_joint *jt = &s->joints[j];
        int nrot = 0, second = -1;
        for (int c = 0; c < jt->nchan; c++)
            if (jt->chan[c] >= AB_CH_XROT && ++nrot == 2)
                second = c;
        if (nrot != 2)
            continue;
        any = true;
        if (iks)
            iks->joints[j].rest_rot = ab_quat_axis_angle(
                axes[jt->chan[second] - AB_CH_XROT], in[jt->first_chan + second] * AB_DEG2RAD);
    }
    return any;
}

/* ---- stats ------------------------------------------------------------------ */

static void json_v3(ab_jsonw *w, ab_v3 v)
{
    ab_jsonw_arr_begin(w);
    ab_jsonw_num(w, v.x);
    ab_jsonw_num(w, v.y);
    ab_jsonw_num(w, v.z);
    ab_jsonw_arr_end(w);
}

static void stats_header(ab_jsonw *w, const ik_run *r, int iterations, double tolerance)
{
    const ab_skel *s = &r->clip.skel;
    ab_jsonw_obj_begin(w);
    ab_jsonw_key(w, "tool");
    ab_jsonw_str(w, "anim-bake");
    ab_jsonw_key(w, "tool_version");
    ab_jsonw_str(w, AB_VERSION);
    ab_jsonw_key(w, "command");
    ab_jsonw_str(w, "ik");
    ab_jsonw_key(w, "input");
    ab_jsonw_str(w, r->o->in);
    ab_jsonw_key(w, "output");
    ab_jsonw_str(w, r->o->out);
    ab_jsonw_key(w, "limits");
    if (r->limits_path)
        ab_jsonw_str(w, r->limits_path);
    else
        ab_jsonw_null(w);
    ab_jsonw_key(w, "iterations_cap");
    ab_jsonw_int(w, iterations);
    ab_jsonw_key(w, "tolerance");
    ab_jsonw_num(w, tolerance);
    ab_jsonw_key(w, "plain");
    ab_jsonw_bool(w, r->o->plain);
    ab_jsonw_newline(w);
    ab_jsonw_key(w, "effectors");
    ab_jsonw_arr_begin(w);
    for (int i = 0; i < r->neffs; i++) {
        const effector *e = &r->effs[i];
        ab_jsonw_obj_begin(w);
        ab_jsonw_key(w, "name");
        ab_jsonw_str(w, e->name);
        ab_jsonw_key(w, "joint");
        ab_jsonw_str(w, s->joints[e->joint].name);
        ab_jsonw_key(w, "weight");
        ab_jsonw_num(w, e->spec ? e->spec->weight : 1.0);
        ab_jsonw_key(w, "chain");
        ab_jsonw_int(w, e->spec ? e->spec->chain : 0);
        ab_jsonw_obj_end(w);
    }
    ab_jsonw_arr_end(w);
    ab_jsonw_key(w, "poles");
    ab_jsonw_arr_begin(w);
    for (int i = 0; i < r->npoles; i++) {
        ab_jsonw_obj_begin(w);
        ab_jsonw_key(w, "name");
        ab_jsonw_str(w, r->pole_names[i]);
        ab_jsonw_key(w, "joint");
        ab_jsonw_str(w, s->joints[r->poles[i].joint].name);
        ab_jsonw_key(w, "target");
        json_v3(w, r->poles[i].target);
        ab_jsonw_obj_end(w);
    }
    ab_jsonw_arr_end(w);
    ab_jsonw_key(w, "frames");
    ab_jsonw_arr_begin(w);
}

/* ---- main loop ---------------------------------------------------------------- */

typedef struct totals {
    long frames, all_reached;
    double iterations;
    int max_iterations;
    double max_error;
    long max_error_frame;
    int max_error_eff;
    long *unreached; /* per effector: frames not reached */
    long *turned;    /* per effector: frames whose wanted orientation was missed */
    double *max_turn; /* per effector: the largest such miss, degrees */
    long rounded;     /* frames the solve reached that the written digits do not */
    double rounded_error; /* the largest error of those */
} totals;

/* values as the BVH writer writes them with `prec` decimals (its text is
 * "%.*f"'s), read back. */
static void as_written(const double *values, int count, int prec, double *out)
{
    char buf[400];
    for (int i = 0; i < count; i++) {
        if (fabs(values[i]) < 1e300) {
            snprintf(buf, sizeof buf, "%.*f", prec, values[i]);
            out[i] = strtod(buf, NULL);
        } else {
            out[i] = values[i];
        }
    }
}

/* An orientation the limits kept the joint from taking counts as missed
 * beyond this (degrees; the limits hold to 1e-4 rad). */
#define ORIENT_TOL_DEG 0.01

/* Degrees between the joint's model rotation and the wanted one. */
static double orient_miss(ab_quat have, ab_quat want)
{
    double d = fabs(ab_quat_dot(ab_quat_norm(have), ab_quat_norm(want)));
    return 2.0 * acos(d < 1.0 ? d : 1.0) / AB_DEG2RAD;
}

static int run(const ik_opts *o)
{
    ab_err err;
    ab_cli_err_init(&err);
    ab_arena arena;
    ab_arena_init(&arena);
    ik_run r;
    memset(&r, 0, sizeof r);
    r.o = o;
    r.a = &arena;
    r.err = &err;
    ab_frames fr = {NULL, 0};
    ab_out out, sout;
    bool out_open = false, sout_open = false, w_open = false, j_open = false;
    ab_bvh_writer w;
    ab_jsonw jw;
    int rc = AB_EXIT_FAIL;

    if (!ab_bvh_read_file(o->in, &arena, &r.clip, &err))
        goto fail;
    if (o->config) {
        int errors = 0;
        ab_char_opts co = {
            .flags = AB_CHAR_ALIASES_ONLY, .on_error = ab_cli_print_counted, .user = &errors};
        if (!ab_character_load(o->config, &co, &arena, &r.ch, &err)) {
            if (errors == 0)
                ab_cli_fail(&err);
            goto done;
        }
        r.have_char = true;
    }
    if (!setup_effectors(&r))
        goto fail;
    if (o->targets && !read_targets(&r))
        goto fail;
    if (r.neffs == 0) {
        /* located at the header, which no row follows */
        ab_err_set(&err, AB_E_SYNTAX, o->targets, 1, 1,
                   "no effector: the CSV has no rows and no --effector was given");
        goto fail;
    }
    if (!setup_limits(&r))
        goto done; /* every problem was printed */
    if (!setup_channel_limits(&r))
        goto fail;
    if (!ab_frames_resolve(o->frames ? o->frames : "all", r.clip.frames, &fr, &err)) {
        ab_err_context(&err, "reading --frames %s for %s", o->frames ? o->frames : "all", o->in);
        goto fail;
    }

    const ab_skel *s = &r.clip.skel;
    int n = s->count, nch = s->nchannels;
    long step = fr.count > 1 ? fr.index[1] - fr.index[0] : 1;
    ab_xform *pose = ab_arena_array(&arena, (size_t)n, sizeof *pose);
    ab_xform *opose = ab_arena_array(&arena, (size_t)n, sizeof *opose);
    ab_xform *model = ab_arena_array(&arena, (size_t)n, sizeof *model);
    double *values = ab_arena_array(&arena, (size_t)nch + 1, sizeof *values);
    double *hint = ab_arena_array(&arena, (size_t)nch + 1, sizeof *hint);
    double *written = ab_arena_array(&arena, (size_t)nch + 1, sizeof *written);
    ab_fabrik_effector *fe = ab_arena_array(&arena, (size_t)r.neffs, sizeof *fe);
    double *error = ab_arena_array(&arena, (size_t)r.neffs, sizeof *error);
    unsigned char *reached = ab_arena_array(&arena, (size_t)r.neffs, 1);
    const row **frow = ab_arena_array(&arena, (size_t)r.neffs, sizeof *frow);
    ab_xform *omodel = ab_arena_array(&arena, (size_t)n, sizeof *omodel);
    double *turn = ab_arena_array(&arena, (size_t)r.neffs, sizeof *turn);
    totals tot = {0, 0, 0, 0, 0, -1, -1, ab_arena_array(&arena, (size_t)r.neffs, sizeof(long)),
                  ab_arena_array(&arena, (size_t)r.neffs, sizeof(long)),
                  ab_arena_array(&arena, (size_t)r.neffs, sizeof(double)), 0, 0};
    if (!pose || !opose || !model || !omodel || !turn || !values || !hint || !written || !fe ||
        !error || !reached || !frow || !tot.unreached || !tot.turned || !tot.max_turn) {
        nomem(&r);
        goto fail;
    }
    /* w=0 pulls least: a billionth of the largest weight (the solver reads
     * 0 as its default, 1), so a sub-base follows the other effectors, and
     * effectors all of weight 0 pull alike */
    double wmax = 1.0;
    for (int i = 0; i < r.neffs; i++)
        if (r.effs[i].spec)
            wmax = fmax(wmax, r.effs[i].spec->weight);
    for (int i = 0; i < r.neffs; i++) {
        const eff_spec *sp = r.effs[i].spec;
        double pull = !sp ? 1.0 : sp->weight > 0 ? sp->weight : 1e-9 * wmax;
        fe[i] = (ab_fabrik_effector){r.effs[i].joint, {0, 0, 0}, 0, {0, 0, 0, 1}, pull,
                                     sp ? sp->chain : 0};
    }
    /* with two-channel joints, a skeleton of their rest rotations per frame
     * and a plan per frame (two_channel_rests) */
    ab_skel iks = *s;
    bool per_frame = two_channel_rests(s, NULL, NULL);
    if (per_frame) {
        ab_joint *js = ab_arena_array(&arena, (size_t)n, sizeof *js);
        if (!js) {
            nomem(&r);
            goto fail;
        }
        memcpy(js, s->joints, (size_t)n * sizeof *js);
        iks.joints = js;
    }
    ab_arena_mark plan_mark = ab_arena_save(&arena);
    ab_fabrik_stats st;
    ab_fabrik_job job = {
        .skel = &iks,
        .pose = pose,
        .effectors = fe,
        .neffectors = r.neffs,
        .limits = r.limits,
        .nlimits = r.limits ? n : 0,
        .poles = r.poles,
        .npoles = r.npoles,
        .iterations = (int)o->iterations,
        .tolerance = o->tolerance,
        .plain = o->plain,
        .out_pose = opose,
        .out_count = n,
        .out_error = error,
        .out_reached = reached,
        .out_neffectors = r.neffs,
        .out_stats = &st,
    };
    int cap = o->iterations ? (int)o->iterations : AB_FABRIK_DEFAULT_ITERATIONS;
    double tol = o->tolerance > 0 ? o->tolerance : AB_FABRIK_DEFAULT_TOLERANCE;

    ab_fabrik_plan *plan = NULL;
    bool planned = false;
    if (!ab_out_open(&out, o->out, &err))
        goto fail;
    out_open = true;
    if (o->stats) {
        if (!ab_out_open(&sout, o->stats, &err))
            goto fail;
        sout_open = true;
        if (!ab_jsonw_init(&jw, &sout, &err))
            goto fail;
        j_open = true;
        stats_header(&jw, &r, cap, tol);
    }
    ab_bvh_write_opts wo = {6, 1};
    if (!ab_bvh_writer_begin(&w, &out, s, fr.count, ab_frame_time_stepped(r.clip.frame_time, step),
                             &wo, &err))
        goto fail;
    w_open = true;

    for (long k = 0; k < fr.count; k++) {
        long f = fr.index[k];
        const double *in = ab_clip_frame(&r.clip, f);
        ab_pose_from_channels(s, in, pose);
        ab_pose_to_model(s, pose, NULL, model);
        for (int i = 0; i < r.neffs; i++)
            frow[i] = NULL;
        if (r.first_row)
            for (int q = r.first_row[f]; q >= 0; q = r.rows[q].next)
                frow[r.rows[q].eff] = &r.rows[q];
        for (int i = 0; i < r.neffs; i++) {
            const eff_spec *sp = r.effs[i].spec;
            if (frow[i]) {
                /* a row of positions alone leaves the --effector's q */
                bool own = frow[i]->orient_given || !sp;
                fe[i].target = frow[i]->target;
                fe[i].has_orient = own ? frow[i]->has_orient : sp->has_orient;
                fe[i].orient = own ? frow[i]->orient : sp->orient;
            } else if (sp && sp->has_target) {
                fe[i].target = sp->target;
                fe[i].has_orient = sp->has_orient;
                fe[i].orient = sp->orient;
            } else {
                /* No target on this frame: the joint holds its input place. */
                fe[i].target = model[fe[i].joint].t;
                fe[i].has_orient = sp && sp->has_orient;
                fe[i].orient = sp ? sp->orient : ab_quat_identity();
            }
        }
        if (per_frame) {
            two_channel_rests(s, in, &iks);
            ab_arena_restore(&arena, plan_mark);
            planned = false;
        }
        if (!planned) {
            if (!ab_fabrik_plan_build(&job, &arena, &plan, &err)) {
                ab_err_context(&err, "setting up the solve (effectors and poles are numbered "
                                     "from 0 in the order given)");
                goto fail;
            }
            planned = true;
        }
        if (!ab_fabrik_run(&job, plan, &err)) {
            ab_err_context(&err, "solving frame %ld of %s", f, o->in);
            goto fail;
        }
        ab_pose_to_channels(s, opose, k > 0 ? hint : in, values);
        /* Joints the solve left alone keep their channel values exactly. */
        for (int j = 0; j < n; j++) {
            const ab_joint *jt = &s->joints[j];
            if (jt->nchan && memcmp(&pose[j], &opose[j], sizeof pose[j]) == 0)
                memcpy(values + jt->first_chan, in + jt->first_chan,
                       sizeof *values * (size_t)jt->nchan);
        }
        if (!ab_bvh_writer_frame(&w, values, &err))
            goto fail;
        memcpy(hint, values, sizeof *values * (size_t)nch);

        /* The errors and orientations reported are the written file's:
         * its digits may not hold what the solve reached (the angles' 6
         * decimals are 2e-8 radians, 0.09 units 5e6 units out). */
        as_written(values, nch, wo.precision, written);
        ab_pose_from_channels(s, written, pose);
        ab_pose_to_model(s, pose, NULL, omodel);
        st.reached = 0;
        st.max_error = 0;
        bool solved = true;
        double worst = 0;
        for (int i = 0; i < r.neffs; i++) {
            solved = solved && reached[i];
            error[i] = ab_v3_dist(omodel[fe[i].joint].t, fe[i].target);
            reached[i] = error[i] <= tol;
            st.reached += reached[i];
            st.max_error = fmax(st.max_error, error[i]);
            if (!reached[i])
                worst = fmax(worst, error[i]);
        }
        if (solved && st.reached < r.neffs) {
            tot.rounded++;
            tot.rounded_error = fmax(tot.rounded_error, worst);
        }
        for (int i = 0; i < r.neffs; i++) {
            turn[i] = fe[i].has_orient ? orient_miss(omodel[fe[i].joint].r, fe[i].orient) : 0.0;
            if (turn[i] > ORIENT_TOL_DEG)
                tot.turned[i]++;
            if (turn[i] > tot.max_turn[i])
                tot.max_turn[i] = turn[i];
        }

        bool all = st.reached == r.neffs;
        tot.frames++;
        tot.all_reached += all;
        tot.iterations += st.iterations;
        if (st.iterations > tot.max_iterations)
            tot.max_iterations = st.iterations;
        for (int i = 0; i < r.neffs; i++) {
            if (!reached[i])
                tot.unreached[i]++;
            if (error[i] > tot.max_error || tot.max_error_eff < 0) {
                tot.max_error = error[i];
                tot.max_error_frame = f;
                tot.max_error_eff = i;
            }
        }
        if (j_open) {
            ab_jsonw_newline(&jw);
            ab_jsonw_obj_begin(&jw);
            ab_jsonw_key(&jw, "frame");
            ab_jsonw_int(&jw, f);
            ab_jsonw_key(&jw, "out_frame");
            ab_jsonw_int(&jw, k);
            ab_jsonw_key(&jw, "iterations");
            ab_jsonw_int(&jw, st.iterations);
            ab_jsonw_key(&jw, "reached");
            ab_jsonw_bool(&jw, all);
            ab_jsonw_key(&jw, "max_error");
            ab_jsonw_num(&jw, st.max_error);
            ab_jsonw_key(&jw, "effectors");
            ab_jsonw_arr_begin(&jw);
            for (int i = 0; i < r.neffs; i++) {
                ab_jsonw_obj_begin(&jw);
                ab_jsonw_key(&jw, "name");
                ab_jsonw_str(&jw, r.effs[i].name);
                ab_jsonw_key(&jw, "target");
                json_v3(&jw, fe[i].target);
                ab_jsonw_key(&jw, "error");
                ab_jsonw_num(&jw, error[i]);
                ab_jsonw_key(&jw, "reached");
                ab_jsonw_bool(&jw, reached[i] != 0);
                if (fe[i].has_orient) {
                    ab_jsonw_key(&jw, "orient_error_deg");
                    ab_jsonw_num(&jw, turn[i]);
                }
                ab_jsonw_obj_end(&jw);
            }
            ab_jsonw_arr_end(&jw);
            ab_jsonw_obj_end(&jw);
        }
    }
    w_open = false;
    if (!ab_bvh_writer_end(&w, &err))
        goto fail;
    if (j_open) {
        ab_jsonw_arr_end(&jw);
        ab_jsonw_newline(&jw);
        ab_jsonw_key(&jw, "summary");
        ab_jsonw_obj_begin(&jw);
        ab_jsonw_key(&jw, "frames");
        ab_jsonw_int(&jw, tot.frames);
        ab_jsonw_key(&jw, "frames_reached");
        ab_jsonw_int(&jw, tot.all_reached);
        ab_jsonw_key(&jw, "mean_iterations");
        ab_jsonw_num(&jw, tot.frames ? tot.iterations / (double)tot.frames : 0.0);
        ab_jsonw_key(&jw, "max_iterations");
        ab_jsonw_int(&jw, tot.max_iterations);
        ab_jsonw_key(&jw, "max_error");
        ab_jsonw_num(&jw, tot.max_error);
        ab_jsonw_obj_end(&jw);
        ab_jsonw_obj_end(&jw);
        ab_jsonw_newline(&jw);
        j_open = false;
        if (!ab_jsonw_end(&jw, &err))
            goto fail;
    }
    out_open = false;
    if (!ab_out_commit(&out, &err))
        goto fail;
    if (sout_open) {
        sout_open = false;
        if (!ab_out_commit(&sout, &err))
            goto fail;
    }
    for (int i = 0; i < r.neffs; i++) {
        if (tot.unreached[i])
            ab_warn(&err, "", 0, 0, "effector %s did not reach its target on %ld of %ld frame%s",
                    r.effs[i].name, tot.unreached[i], tot.frames, tot.frames == 1 ? "" : "s");
        if (tot.turned[i])
            ab_warn(&err, "", 0, 0,
                    "effector %s missed its orientation on %ld of %ld frame%s, by up to %.3g "
                    "degrees",
                    r.effs[i].name, tot.turned[i], tot.frames, tot.frames == 1 ? "" : "s",
                    tot.max_turn[i]);
    }
    if (tot.rounded)
        ab_warn(&err, "", 0, 0,
                "on %ld frame%s the solve reached every target but the file's %d decimals put "
                "an effector up to %.3g from its target (a skeleton this large needs more "
                "digits than the angles have)",
                tot.rounded, tot.rounded == 1 ? "" : "s", wo.precision, tot.rounded_error);
    ab_cli_note("ik: %ld frame%s, %d effector%s, %ld with every target reached; iterations "
                "mean %.2f, max %d; largest error %.3g (%s, frame %ld)",
                tot.frames, tot.frames == 1 ? "" : "s", r.neffs, r.neffs == 1 ? "" : "s",
                tot.all_reached, tot.frames ? tot.iterations / (double)tot.frames : 0.0,
                tot.max_iterations, tot.max_error, r.effs[tot.max_error_eff].name,
                tot.max_error_frame);
    rc = AB_EXIT_OK;
    goto done;
fail:
    rc = ab_cli_fail(&err);
done:
    if (w_open)
        ab_bvh_writer_discard(&w);
    if (j_open)
        ab_jsonw_discard(&jw);
    if (out_open)
        ab_out_abort(&out);
    if (sout_open)
        ab_out_abort(&sout);
    ab_frames_free(&fr);
    ab_arena_free(&arena);
    return rc;
}

/* Zeroed heap memory for n items (NULL on overflow or no memory). */
static void *zalloc(size_t n, size_t size)
{
    size_t bytes;
    if (!ab_mul_size(n, size, &bytes))
        return NULL;
    void *p = ab_mem_alloc(bytes);
    if (p)
        memset(p, 0, bytes);
    return p;
}

int cmd_ik(int argc, char **argv)
{
    enum { O_TOL = 256, O_NO_LIMITS, O_PLAIN };
    static const struct option longopts[] = {
        {"effector", required_argument, NULL, 'e'},
        {"config", required_argument, NULL, 'c'},
        {"targets", required_argument, NULL, 't'},
        {"limits", required_argument, NULL, 'l'},
        {"no-limits", no_argument, NULL, O_NO_LIMITS},
        {"pole", required_argument, NULL, 'p'},
        {"iterations", required_argument, NULL, 'n'},
        {"tolerance", required_argument, NULL, O_TOL},
        {"plain", no_argument, NULL, O_PLAIN},
        {"frames", required_argument, NULL, 'f'},
        {"stats", required_argument, NULL, 's'},
        {"output", required_argument, NULL, 'o'},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    ik_opts o;
    memset(&o, 0, sizeof o);
    o.out = "-";
    /* Every spec is one argument, so argc bounds their number. */
    o.effs = zalloc((size_t)argc + 1, sizeof *o.effs);
    o.poles = zalloc((size_t)argc + 1, sizeof *o.poles);
    char **copies = zalloc((size_t)argc + 1, sizeof *copies);
    int ncopies = 0, rc = AB_EXIT_USAGE;
    if (!o.effs || !o.poles || !copies) {
        fprintf(stderr, "anim-bake ik: out of memory\n");
        rc = AB_EXIT_FAIL;
        goto out;
    }
    int opt;
    optind = 1;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":e:c:t:l:p:n:f:s:o:qh", longopts, NULL)) != -1) {
        switch (opt) {
        case 'e':
        case 'p': {
            size_t len = strlen(optarg) + 1;
            char *copy = ab_mem_alloc(len);
            if (copy)
                memcpy(copy, optarg, len);
            if (!copy) {
                fprintf(stderr, "anim-bake ik: out of memory\n");
                rc = AB_EXIT_FAIL;
                goto out;
            }
            copies[ncopies++] = copy;
            eff_spec *e = opt == 'e' ? &o.effs[o.neffs++] : &o.poles[o.npoles++];
            e->arg = optarg;
            if (!parse_spec(opt == 'e' ? "--effector" : "--pole", copy, opt == 'e', e, &rc))
                goto out;
            break;
        }
        case 'c':
            o.config = optarg;
            break;
        case 't':
            o.targets = optarg;
            break;
        case 'l':
            o.limits = optarg;
            break;
        case O_NO_LIMITS:
            o.no_limits = true;
            break;
        case O_PLAIN:
            o.plain = true;
            break;
        case 'n':
            if (!ab_cli_long(optarg, 1, AB_FABRIK_MAX_ITERATIONS, &o.iterations)) {
                rc = ab_cli_usage_error("ik", "--iterations wants a whole number 1..%d, not '%s'",
                                        AB_FABRIK_MAX_ITERATIONS, optarg);
                goto out;
            }
            break;
        case O_TOL:
            if (!ab_cli_double(optarg, 0, 1e300, &o.tolerance) || !(o.tolerance > 0)) {
                rc = ab_cli_usage_error("ik", "--tolerance wants a distance > 0 and at most 1e300, not '%s'", optarg);
                goto out;
            }
            break;
        case 'f':
            if (!ab_frames_check_slice(optarg)) {
                rc = ab_cli_usage_error("ik",
                                        "--frames wants one slice a:b[:step] (step > 0), "
                                        "not '%s'",
                                        optarg);
                goto out;
            }
            o.frames = optarg;
            break;
        case 's':
            o.stats = optarg;
            break;
        case 'o':
            o.out = optarg;
            break;
        case 'q':
            ab_cli_quiet = true;
            break;
        case 'h':
            usage(stdout);
            rc = AB_EXIT_OK;
            goto out;
        default:
            rc = ab_opt_fail("ik", opt, argv, longopts);
            goto out;
        }
    }
    if (argc - optind != 1) {
        rc = ab_cli_usage_error("ik", argc - optind < 1 ? "missing IN.bvh" : "expected one IN.bvh");
        goto out;
    }
    o.in = argv[optind];
    if (o.neffs == 0 && !o.targets) {
        rc = ab_cli_usage_error("ik", "no effector: give --effector or --targets");
        goto out;
    }
    if (o.limits && !o.config) {
        rc = ab_cli_usage_error("ik", "--limits needs --config (limits.cfg names bones by "
                                      "alias)");
        goto out;
    }
    if (o.limits && o.no_limits) {
        rc = ab_cli_usage_error("ik", "--limits and --no-limits contradict each other");
        goto out;
    }
    {
        const char *std[3] = {o.in, o.targets, o.config};
        int nstdin = 0;
        for (int i = 0; i < 3; i++)
            nstdin += std[i] && strcmp(std[i], "-") == 0;
        if (nstdin > 1 || (o.config && strcmp(o.config, "-") == 0)) {
            rc = ab_cli_usage_error("ik", "only one of IN.bvh and --targets can be standard "
                                          "input");
            goto out;
        }
        if (o.stats && strcmp(o.stats, "-") == 0 && strcmp(o.out, "-") == 0) {
            rc = ab_cli_usage_error("ik", "--stats - needs -o FILE (the BVH goes to standard "
                                          "output)");
            goto out;
        }
    }
    rc = run(&o);
out:
    for (int i = 0; i < ncopies; i++)
        ab_mem_free(copies[i]);
    ab_mem_free(copies);
    ab_mem_free(o.effs);
    ab_mem_free(o.poles);
    return rc;
}
