#include "config/limits.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "core/embedded.h"
#include "core/io.h"

/* ==== The table ========================================================= */

#define VEC " (three numbers, the parent's frame)"
/* One attribute per entry reads better than one field per line. */
/* clang-format off */
#define CONE_ANGLE(n, toward)                                                                      \
    {.name = n, .type = AB_XS_NUMBER, .def_doc = "the value of cone", .lo = 0, .hi = 180,         \
     .unit = "deg", .doc = "cone half-angle toward " toward}

static const ab_xs_attr none_attrs[] = {{.name = NULL}};
static const ab_xs_attr ball_attrs[] = {
    {.name = "alias", .type = AB_XS_NAME, .required = true,
     .doc = "the bone, by its alias in bones.cfg"},
    {.name = "cone", .type = AB_XS_NUMBER, .def = "180", .lo = 0, .hi = 180, .unit = "deg",
     .doc = "half-angle of a circular cone: the default of up, down, side and other (180 "
            "leaves the swing free)"},
    CONE_ANGLE("up", "up_dir"),
    CONE_ANGLE("down", "-up_dir"),
    CONE_ANGLE("side", "axis x up_dir"),
    CONE_ANGLE("other", "-(axis x up_dir)"),
    {.name = "axis", .type = AB_XS_STRING, .def_doc = "the bone's rest direction",
     .doc = "centre of the cone, the axis the twist turns about" VEC},
    {.name = "up_dir", .type = AB_XS_STRING, .def_doc = "a direction perpendicular to axis",
     .doc = "the direction of the up half-angle; not parallel to axis" VEC},
    {.name = "twist_min", .type = AB_XS_NUMBER,
     .def_doc = "twist free; -180 when only twist_max is given", .lo = -180, .hi = 180,
     .unit = "deg",
     .doc = "lowest twist about axis (right-hand rule); giving it limits the twist"},
    {.name = "twist_max", .type = AB_XS_NUMBER,
     .def_doc = "twist free; 180 when only twist_min is given", .lo = -180, .hi = 180,
     .unit = "deg",
     .doc = "highest twist about axis; at least twist_min; giving it limits the twist"},
    {.name = NULL},
};
static const ab_xs_attr hinge_attrs[] = {
    {.name = "alias", .type = AB_XS_NAME, .required = true,
     .doc = "the bone, by its alias in bones.cfg"},
    {.name = "axis", .type = AB_XS_STRING, .required = true,
     .doc = "the hinge axis; every rotation about other axes is removed" VEC},
    {.name = "min", .type = AB_XS_NUMBER, .def = "-180", .lo = -180, .hi = 180, .unit = "deg",
     .doc = "lowest angle about axis (right-hand rule, 0 at rest)"},
    {.name = "max", .type = AB_XS_NUMBER, .def = "180", .lo = -180, .hi = 180, .unit = "deg",
     .doc = "highest angle about axis; at least min"},
    {.name = NULL},
};
static const ab_xs_elem limits_elems[] = {
    {"Limits", NULL, none_attrs,
     "root element of limits.cfg; bones it does not name are free"},
    {"Ball", "Limits", ball_attrs,
     "a ball joint: an elliptical cone (one half-angle per quadrant) and an optional twist "
     "range, relative to the rest pose"},
    {"Hinge", "Limits", hinge_attrs, "a hinge: one axis and an angle range"},
    {NULL, NULL, NULL, NULL},
};
static const ab_xs_schema limits_schema = {
    AB_LIMITS_FILE, "joint limits of a character, by bone alias (angles in degrees)",
    limits_elems};

/* clang-format on */

const ab_xs_schema *ab_limits_schema(void)
{
    return &limits_schema;
}

/* ==== Reading =========================================================== */

typedef struct reader {
    const ab_xml_doc *doc;
    ab_diag *d;
} reader;

static bool is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

/* Three numbers separated by white space or commas. */
static bool parse_vec(reader *r, const char *what, const ab_xs_value *v, ab_v3 *out)
{
    double c[3];
    const char *p = v->text;
    for (int i = 0; i < 3; i++) {
        while (is_blank(*p))
            p++;
        if (i > 0 && *p == ',') {
            p++;
            while (is_blank(*p))
                p++;
        }
        char tok[64];
        size_t n = 0;
        while (*p && !is_blank(*p) && *p != ',') {
            if (n + 1 < sizeof tok)
                tok[n] = *p;
            n++;
            p++;
        }
        if (n == 0)
            return ab_diag_error(r->d, AB_E_SYNTAX, r->doc->path, v->line, v->col,
                                 "%s '%s' is not three numbers", what, v->text);
        if (n >= sizeof tok)
            return ab_diag_error(r->d, AB_E_NUMBER, r->doc->path, v->line, v->col,
                                 "%s '%s': a component is too long for a number", what, v->text);
        tok[n] = '\0';
        ab_xs_status st = ab_xs_parse_number(tok, &c[i]);
        if (st != AB_XS_OK)
            return ab_diag_error(r->d, st == AB_XS_OUT_OF_RANGE ? AB_E_RANGE : AB_E_NUMBER,
                                 r->doc->path, v->line, v->col, "%s '%s': '%s' is not a number",
                                 what, v->text, tok);
    }
    while (is_blank(*p))
        p++;
    if (*p)
        return ab_diag_error(r->d, AB_E_SYNTAX, r->doc->path, v->line, v->col,
                             "%s '%s' has more than three numbers", what, v->text);
    *out = ab_v3_make(c[0], c[1], c[2]);
    if (!(ab_v3_len(*out) > AB_EPS_LEN))
        return ab_diag_error(r->d, AB_E_RANGE, r->doc->path, v->line, v->col,
                             "%s must not be the zero vector", what);
    return true;
}

static bool read_ball(reader *r, const ab_xs_elem *spec, const ab_xs_value *v, ab_joint_limit *l,
                      ab_limit_entry *en)
{
    bool ok = true;
    const double d = AB_DEG2RAD;
    l->type = AB_LIMIT_BALL;
    double cone = ab_xs_get(spec, v, "cone")->num;
    static const char *const quad[4] = {"up", "side", "down", "other"}; /* AB_CONE_* order */
    for (int k = 0; k < 4; k++) {
        const ab_xs_value *q = ab_xs_get(spec, v, quad[k]);
        l->cone[k] = (q->attr ? q->num : cone) * d;
    }
    const ab_xs_value *axis = ab_xs_get(spec, v, "axis"), *up = ab_xs_get(spec, v, "up_dir");
    if (axis->attr)
        ok &= parse_vec(r, "axis", axis, &l->axis);
    en->up_line = up->line;
    en->up_col = up->col;
    if (up->attr && parse_vec(r, "up_dir", up, &l->up)) {
        if (axis->attr && ok) {
            ab_v3 a = ab_v3_norm_or(l->axis, ab_v3_make(0, 0, 0));
            ab_v3 u = ab_v3_norm_or(l->up, ab_v3_make(0, 0, 0));
            if (ab_v3_len(ab_v3_cross(a, u)) < 1e-9)
                ok = ab_diag_error(r->d, AB_E_RANGE, r->doc->path, up->line, up->col,
                                   "up_dir is parallel to axis: it needs a part perpendicular "
                                   "to it");
        }
    } else if (up->attr) {
        ok = false;
    }
    const ab_xs_value *tmin = ab_xs_get(spec, v, "twist_min"),
                      *tmax = ab_xs_get(spec, v, "twist_max");
    if (tmin->attr || tmax->attr) {
        l->twist = 1;
        l->twist_min = (tmin->attr ? tmin->num : -180.0) * d;
        l->twist_max = (tmax->attr ? tmax->num : 180.0) * d;
        if (tmin->attr && tmax->attr && tmin->num > tmax->num)
            ok = ab_diag_error(r->d, AB_E_RANGE, r->doc->path, tmax->line, tmax->col,
                               "twist_max %g is below twist_min %g", tmax->num, tmin->num);
    }
    return ok;
}

static bool read_hinge(reader *r, const ab_xs_elem *spec, const ab_xs_value *v, ab_joint_limit *l)
{
    bool ok = true;
    l->type = AB_LIMIT_HINGE;
    ok &= parse_vec(r, "axis", ab_xs_get(spec, v, "axis"), &l->axis);
    const ab_xs_value *mn = ab_xs_get(spec, v, "min"), *mx = ab_xs_get(spec, v, "max");
    l->min = mn->num * AB_DEG2RAD;
    l->max = mx->num * AB_DEG2RAD;
    if (mn->num > mx->num)
        ok =
            ab_diag_error(r->d, AB_E_RANGE, r->doc->path, mx->attr ? mx->line : mn->line,
                          mx->attr ? mx->col : mn->col, "max %g is below min %g", mx->num, mn->num);
    return ok;
}

static bool alias_known(const ab_bones_cfg *bones, const char *alias)
{
    for (int i = 0; i < bones->nbones; i++)
        if (strcmp(bones->bones[i].alias, alias) == 0)
            return true;
    return false;
}

bool ab_limits_cfg_read(const char *bytes, size_t len, const char *path, const ab_bones_cfg *bones,
                        ab_arena *a, ab_limits_cfg *out, ab_diag *d)
{
    memset(out, 0, sizeof *out);
    out->path = path;
    int before = d->errors;
    ab_xml_doc doc;
    ab_err xe;
    ab_err_clear(&xe);
    if (!ab_xml_parse(bytes, len, path, NULL, a, &doc, &xe))
        return ab_diag_forward(d, &xe, NULL);
    reader r = {&doc, d};
    const ab_xs_elem *rspec = ab_xs_root(&limits_schema);
    if (!ab_xml_name_is(doc.root->name, rspec->name))
        return ab_diag_error(d, AB_E_UNKNOWN, doc.path, doc.root->line, doc.root->col,
                             "root element is <%s>; %s needs <%s>", doc.root->name, AB_LIMITS_FILE,
                             rspec->name);
    ab_xs_value rv[AB_XS_MAX_ATTRS];
    ab_xs_read(&doc, doc.root, rspec, rv, d);
    out->entries = ab_arena_array(a, (size_t)doc.root->nchildren + 1, sizeof *out->entries);
    if (!out->entries)
        return ab_diag_error(d, AB_E_NOMEM, path, 0, 0, "out of memory");
    for (int i = 0; i < doc.root->nchildren; i++) {
        const ab_xml_elem *e = &doc.root->children[i];
        const ab_xs_elem *spec = ab_xs_child(&limits_schema, rspec, e->name);
        if (!spec) {
            ab_xs_unknown_child(&doc, &limits_schema, rspec, e, d);
            continue;
        }
        ab_xs_value v[AB_XS_MAX_ATTRS];
        bool ok = ab_xs_read(&doc, e, spec, v, d);
        for (int c = 0; c < e->nchildren; c++)
            ok = ab_xs_unknown_child(&doc, &limits_schema, spec, &e->children[c], d);
        if (!ok)
            continue;
        ab_limit_entry en;
        memset(&en, 0, sizeof en);
        const ab_xs_value *alias = ab_xs_get(spec, v, "alias");
        en.alias = alias->text;
        en.line = e->line;
        en.col = e->col;
        en.alias_line = alias->line;
        en.alias_col = alias->col;
        en.up_line = e->line;
        en.up_col = e->col;
        if (bones && !alias_known(bones, alias->text)) {
            ab_diag_error(d, AB_E_UNKNOWN, path, alias->line, alias->col,
                          "unknown alias '%s' (%s defines the aliases)", alias->text,
                          bones->path ? bones->path : "bones.cfg");
            ok = false;
        }
        for (int k = 0; k < out->count; k++) {
            const ab_limit_entry *o = &out->entries[k];
            if (strcmp(o->alias, alias->text) == 0) {
                ab_diag_error(d, AB_E_DUPLICATE, path, alias->line, alias->col,
                              "alias '%s' is limited twice (first at %d:%d)", alias->text,
                              o->alias_line, o->alias_col);
                ok = false;
                break;
            }
        }
        if (ab_xml_name_is(spec->name, "Ball"))
            ok &= read_ball(&r, spec, v, &en.limit, &en);
        else
            ok &= read_hinge(&r, spec, v, &en.limit);
        if (ok)
            out->entries[out->count++] = en;
    }
    return d->errors == before;
}

/* ==== The character's file ============================================== */

static bool is_file(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && !S_ISDIR(st.st_mode);
}

bool ab_limits_load_for_character(const ab_character *ch, const char *path, ab_arena *a,
                                  ab_limits_cfg *out, bool *found, ab_diag *d)
{
    memset(out, 0, sizeof *out);
    *found = false;
    const char *file = path;
    const struct ab_embedded_file *emb = NULL;
    if (!file) {
        size_t n = strlen(ch->dir);
        while (n > 1 && ch->dir[n - 1] == '/')
            n--;
        size_t m = n + 1 + sizeof AB_LIMITS_FILE;
        char *p = ab_arena_alloc(a, m);
        if (!p)
            return ab_diag_error(d, AB_E_NOMEM, ch->dir, 0, 0, "out of memory");
        snprintf(p, m, "%.*s/%s", (int)n, ch->dir, AB_LIMITS_FILE);
        file = p;
        /* The embedded character's file is the binary's, even where a
         * folder of its name is on disk (the source tree's). */
        if (ch->embedded) {
            emb = ab_embedded_find(file);
            if (!emb)
                return true;
        } else if (!is_file(file)) {
            return true;
        }
    }
    out->path = file;
    char *bytes;
    size_t len;
    if (emb) {
        bytes = (char *)emb->data;
        len = emb->size;
    } else {
        ab_err e;
        ab_err_clear(&e);
        if (!ab_file_read(file, AB_IO_MAX_FILE, &bytes, &len, &e))
            return ab_diag_forward(d, &e, NULL);
    }
    *found = true;
    /* An alias bones.cfg would define but for an error there is not
     * unknown: with such a bones.cfg the aliases are not checked. */
    const ab_bones_cfg *bones = ch->bones_complete ? &ch->bones : NULL;
    bool ok = ab_limits_cfg_read(bytes, len, file, bones, a, out, d);
    if (!emb)
        ab_mem_free(bytes);
    return ok;
}

/* ==== Onto a skeleton ==================================================== */

static int first_child(const ab_skel *s, int j)
{
    for (int c = j + 1; c < s->count; c++)
        if (s->joints[c].parent == j)
            return c;
    return -1;
}

bool ab_limits_map(const ab_limits_cfg *cfg, const ab_character *ch, const ab_skel *s,
                   ab_joint_limit *out, ab_diag *d)
{
    int before = d->errors;
    for (int j = 0; j < s->count; j++)
        memset(&out[j], 0, sizeof out[j]);
    for (int i = 0; i < cfg->count; i++) {
        const ab_limit_entry *en = &cfg->entries[i];
        const char *bone = ab_character_alias_bone(ch, en->alias);
        int j = bone ? ab_skel_find(s, bone) : -1;
        if (j < 0) {
            if (bone)
                ab_diag_error(d, AB_E_UNKNOWN, cfg->path, en->alias_line, en->alias_col,
                              "alias '%s' is bone '%s', which the skeleton does not have",
                              en->alias, bone);
            else
                ab_diag_error(d, AB_E_UNKNOWN, cfg->path, en->alias_line, en->alias_col,
                              "unknown alias '%s' (%s defines the aliases)", en->alias,
                              ch->bones_path ? ch->bones_path : "bones.cfg");
            continue;
        }
        const ab_joint *jt = &s->joints[j];
        int c = first_child(s, j);
        ab_v3 dir =
            c >= 0 ? ab_quat_rotate(jt->rest_rot, s->joints[c].offset) : ab_v3_make(0, 0, 0);
        ab_limit_frame f;
        ab_err e;
        ab_err_clear(&e);
        if (!ab_limit_prepare(&en->limit, dir, j, &f, &e)) {
            if (ab_v3_len(en->limit.axis) > 0)
                ab_diag_error(d, e.code, cfg->path, en->line, en->col, "alias '%s': %s", en->alias,
                              e.msg);
            else
                ab_diag_error(d, e.code, cfg->path, en->line, en->col,
                              "alias '%s': joint '%s' has no bone to centre the cone on: give "
                              "axis=",
                              en->alias, bone);
            continue;
        }
        if (en->limit.type == AB_LIMIT_BALL && ab_v3_len(en->limit.up) > 0 &&
            ab_v3_len(ab_v3_cross(f.axis, ab_v3_norm_or(en->limit.up, f.axis))) < 1e-9) {
            ab_diag_error(d, AB_E_RANGE, cfg->path, en->up_line, en->up_col,
                          "up_dir is parallel to the bone '%s' (the cone's axis): it needs a "
                          "part perpendicular to it",
                          bone);
            continue;
        }
        out[j] = en->limit;
    }
    return d->errors == before;
}
