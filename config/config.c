#include "config/config.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "core/bake.h"
#include "core/bvh.h"
#include "core/embedded.h"
#include "core/io.h"

/* ==== The tables: what the readers accept and what `config reference`
 * prints. ============================================================== */

#define DOC_SPRING_DECAY "spring decay a in 1 - e^(-t/a) cos(w t) (spring interpolation only)"
#define DOC_SPRING_FREQ                                                                  \
    "spring frequency w in radians per unit of normalised time (spring interpolation only)"
#define DOC_INTERP                                                                       \
    "easing of the blend: linear, cosine 0.5(1 - cos(pi t)), or spring 1 - e^(-t/a) cos(w t) " \
    "divided by its value at t = 1"

static const ab_xs_attr bones_root_attrs[] = {
    {.name = "model", .type = AB_XS_PATH, .def_doc = "none",
     .doc = "rigged model (FBX, glTF, ...) whose skeleton becomes the rest skeleton, relative "
            "to the character folder; --model overrides it"},
    {.name = NULL},
};
static const ab_xs_attr bone_attrs[] = {
    {.name = "name", .type = AB_XS_NAME, .required = true,
     .doc = "joint name in the rest skeleton (case-sensitive)"},
    {.name = "alias", .type = AB_XS_NAME, .required = true,
     .doc = "the name the rest of the tool uses for the bone (IK effectors, layer masks); "
            "rest-skeleton bones without an alias are dynamic (physics-driven), but for those below a hand, a foot or the head and those above a bone with an alias"},
    {.name = NULL},
};
static const ab_xs_elem bones_elems[] = {
    {"Bones", NULL, bones_root_attrs, "root element of bones.cfg"},
    {"Bone", "Bones", bone_attrs, "one bone alias"},
    {NULL, NULL, NULL, NULL},
};
static const ab_xs_schema bones_schema = {"bones.cfg", "bone aliases of a character",
                                          bones_elems};

static const ab_xs_attr actions_root_attrs[] = {
    {.name = "skeleton", .type = AB_XS_PATH, .def_doc = "the first pose file in document order",
     .doc = "BVH file whose hierarchy is the rest skeleton every pose maps onto (a model or "
            "--skeleton overrides it)"},
    {.name = "default", .type = AB_XS_NAME, .def_doc = "the first action",
     .doc = "the stand action the timeline falls back to when its queue runs out"},
    {.name = NULL},
};
static const ab_xs_attr standalone_attrs[] = {
    {.name = "path", .type = AB_XS_PATH, .required = true, .doc = "single-frame BVH pose"},
    {.name = "name", .type = AB_XS_NAME, .def_doc = "the file name without extension",
     .doc = "the pose's name (layers and semi-procedural blends refer to it)"},
    {.name = "time", .type = AB_XS_NUMBER, .def = "1.0", .lo = 0, .hi = INFINITY, .unit = "s",
     .doc = "blend time (the step time of semi-procedural blends)"},
    {.name = "interpolation", .type = AB_XS_CHOICE, .def = "cosine",
     .choices = "linear|cosine|spring", .doc = DOC_INTERP},
    {.name = "spring_decay", .type = AB_XS_NUMBER, .def = "1", .lo = 0, .lo_open = true,
     .hi = INFINITY, .doc = DOC_SPRING_DECAY},
    {.name = "spring_frequency", .type = AB_XS_NUMBER, .def = "8", .lo = 0, .hi = INFINITY,
     .unit = "rad", .doc = DOC_SPRING_FREQ},
    {.name = NULL},
};
static const ab_xs_attr action_attrs[] = {
    {.name = "name", .type = AB_XS_NAME, .required = true,
     .doc = "unique action name (scripts and layers refer to it)"},
    {.name = "cancelable", .type = AB_XS_BOOL, .def = "false",
     .doc = "true: playing another action interrupts it; false: it runs to its last keyframe "
            "first"},
    {.name = "interpolation_duration", .type = AB_XS_NUMBER, .def = "0.3", .lo = 0,
     .hi = INFINITY, .unit = "s",
     .doc = "blend time from the current pose (a snapshot) to the first keyframe"},
    {.name = "interpolation", .type = AB_XS_CHOICE, .def = "cosine",
     .choices = "linear|cosine|spring",
     .doc = DOC_INTERP "; for the blend in and, unless they set their own, the keyframes"},
    {.name = "spring_decay", .type = AB_XS_NUMBER, .def = "1", .lo = 0, .lo_open = true,
     .hi = INFINITY, .doc = DOC_SPRING_DECAY},
    {.name = "spring_frequency", .type = AB_XS_NUMBER, .def = "8", .lo = 0, .hi = INFINITY,
     .unit = "rad", .doc = DOC_SPRING_FREQ},
    {.name = "path", .type = AB_XS_PATH, .def_doc = "none",
     .doc = "multi-frame BVH clip: every frame becomes a keyframe lasting the file's frame "
            "time, blended linearly (no <Keyframe> children then)"},
    {.name = "clip", .type = AB_XS_NAME, .def_doc = "none",
     .doc = "a clip of the character's model, used like path= (needs a model); its name, or the "
            "part after the last '|' as anim-bake convert --clip takes it"},
    {.name = NULL},
};
static const ab_xs_attr key_attrs[] = {
    {.name = "path", .type = AB_XS_PATH, .required = true, .doc = "single-frame BVH pose"},
    {.name = "time", .type = AB_XS_NUMBER, .def = "1.0", .lo = 0, .hi = INFINITY, .unit = "s",
     .doc = "blend time from this keyframe to the next entry of the queue (0: passed through)"},
    {.name = "interpolation", .type = AB_XS_CHOICE, .def_doc = "the action's",
     .choices = "linear|cosine|spring", .doc = DOC_INTERP " (from this keyframe to the next)"},
    {.name = "spring_decay", .type = AB_XS_NUMBER, .def_doc = "the action's", .lo = 0,
     .lo_open = true, .hi = INFINITY, .doc = DOC_SPRING_DECAY},
    {.name = "spring_frequency", .type = AB_XS_NUMBER, .def_doc = "the action's", .lo = 0,
     .hi = INFINITY, .unit = "rad", .doc = DOC_SPRING_FREQ},
    {.name = NULL},
};
static const ab_xs_elem actions_elems[] = {
    {"Animation_config", NULL, actions_root_attrs, "root element of actions.cfg"},
    {"Keyframe", "Animation_config", standalone_attrs,
     "a standalone pose, named after its file unless name= says otherwise"},
    {"Action", "Animation_config", action_attrs,
     "an action: <Keyframe> children, or one clip (path= or clip=)"},
    {"Keyframe", "Action", key_attrs, "one keyframe of an action, in order"},
    {NULL, NULL, NULL, NULL},
};
static const ab_xs_schema actions_schema = {"actions.cfg", "actions and poses of a character",
                                            actions_elems};

static const ab_xs_schema *const all_schemas[] = {&bones_schema, &actions_schema};

const ab_xs_schema *const *ab_config_schemas(int *count)
{
    *count = (int)(sizeof all_schemas / sizeof all_schemas[0]);
    return all_schemas;
}

/* ==== bones.cfg ========================================================= */

static bool nomem(ab_diag *d, const char *path)
{
    return ab_diag_error(d, AB_E_NOMEM, path, 0, 0, "out of memory");
}

/* Checks the root element's name; reports and returns false otherwise. */
static bool check_root(const ab_xml_doc *doc, const ab_xs_schema *s, ab_diag *d)
{
    const ab_xs_elem *root = ab_xs_root(s);
    if (ab_xml_name_is(doc->root->name, root->name))
        return true;
    return ab_diag_error(d, AB_E_UNKNOWN, doc->path, doc->root->line, doc->root->col,
                         "root element is <%s>; %s needs <%s>", doc->root->name, s->file,
                         root->name);
}

bool ab_bones_cfg_read(const char *bytes, size_t len, const char *path, ab_arena *a,
                       ab_bones_cfg *out, ab_diag *d)
{
    memset(out, 0, sizeof *out);
    int before = d->errors;
    out->path = path;
    ab_xml_doc doc;
    ab_err xe;
    memset(&xe, 0, sizeof xe);
    if (!ab_xml_parse(bytes, len, path, NULL, a, &doc, &xe))
        return ab_diag_forward(d, &xe, NULL);
    if (!check_root(&doc, &bones_schema, d))
        return false;
    const ab_xs_elem *rspec = ab_xs_root(&bones_schema);
    ab_xs_value rv[AB_XS_MAX_ATTRS];
    if (ab_xs_read(&doc, doc.root, rspec, rv, d)) {
        out->root_read = true;
        const ab_xs_value *m = ab_xs_get(rspec, rv, "model");
        if (m->attr) {
            out->model = m->text;
            out->model_line = m->line;
            out->model_col = m->col;
        }
    }
    out->bones = ab_arena_array(a, (size_t)(doc.root->nchildren + 1), sizeof *out->bones);
    if (!out->bones)
        return nomem(d, path);
    for (int i = 0; i < doc.root->nchildren; i++) {
        const ab_xml_elem *e = &doc.root->children[i];
        const ab_xs_elem *spec = ab_xs_child(&bones_schema, rspec, e->name);
        if (!spec) {
            ab_xs_unknown_child(&doc, &bones_schema, rspec, e, d);
            continue;
        }
        ab_xs_value v[AB_XS_MAX_ATTRS];
        bool ok = ab_xs_read(&doc, e, spec, v, d);
        for (int c = 0; c < e->nchildren; c++)
            ok = ab_xs_unknown_child(&doc, &bones_schema, spec, &e->children[c], d);
        if (!ok)
            continue;
        const ab_xs_value *name = ab_xs_get(spec, v, "name"), *alias = ab_xs_get(spec, v, "alias");
        bool dup = false;
        for (int k = 0; k < out->nbones; k++) {
            const ab_bone_alias *b = &out->bones[k];
            if (strcmp(b->bone, name->text) == 0) {
                ab_diag_error(d, AB_E_DUPLICATE, path, name->line, name->col,
                              "bone '%s' is listed twice (first at %d:%d)", name->text,
                              b->bone_line, b->bone_col);
                dup = true;
            }
            if (strcmp(b->alias, alias->text) == 0) {
                ab_diag_error(d, AB_E_DUPLICATE, path, alias->line, alias->col,
                              "alias '%s' is used twice (first at %d:%d for bone '%s')",
                              alias->text, b->alias_line, b->alias_col, b->bone);
                dup = true;
            }
        }
        if (dup)
            continue;
        ab_bone_alias *b = &out->bones[out->nbones++];
        b->bone = name->text;
        b->alias = alias->text;
        b->line = e->line;
        b->col = e->col;
        b->bone_line = name->line;
        b->bone_col = name->col;
        b->alias_line = alias->line;
        b->alias_col = alias->col;
    }
    return d->errors == before;
}

/* ==== actions.cfg ======================================================= */

/* Where an ease's settings came from, to locate an error. */
typedef struct ease_src {
    ab_ease_kind kind;
    double decay, freq;
    int line, col; /* the attribute that decided the spring (or the element) */
    bool any_spring_attr;
} ease_src;

static void ease_from_values(const ab_xs_elem *spec, const ab_xs_value *v, const ease_src *inherit,
                             ease_src *out, int eline, int ecol)
{
    const ab_xs_value *ik = ab_xs_get(spec, v, "interpolation");
    const ab_xs_value *id = ab_xs_get(spec, v, "spring_decay");
    const ab_xs_value *iw = ab_xs_get(spec, v, "spring_frequency");
    *out = inherit ? *inherit : (ease_src){AB_EASE_COSINE, AB_EASE_SPRING_DECAY,
                                           AB_EASE_SPRING_FREQUENCY, eline, ecol, false};
    if (ik->text && (ik->attr || !inherit))
        out->kind = (ab_ease_kind)ik->choice;
    if (ik->attr) {
        out->line = ik->line;
        out->col = ik->col;
    }
    if (id->text && (id->attr || !inherit))
        out->decay = id->num;
    if (iw->text && (iw->attr || !inherit))
        out->freq = iw->num;
    /* A rejected spring is reported at its decay, else its frequency. */
    if (iw->attr) {
        out->line = iw->line;
        out->col = iw->col;
    }
    if (id->attr) {
        out->line = id->line;
        out->col = id->col;
    }
    out->any_spring_attr = id->attr || iw->attr;
}

static bool make_ease(const ease_src *s, const char *path, ab_ease *out, ab_diag *d)
{
    ab_err e;
    memset(&e, 0, sizeof e);
    if (ab_ease_make(s->kind, s->decay, s->freq, out, &e))
        return true;
    return ab_diag_error(d, e.code, path, s->line, s->col, "%s", e.msg);
}

static const char *file_stem(ab_arena *a, const char *path)
{
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    const char *dot = strrchr(base, '.');
    size_t n = dot && dot != base ? (size_t)(dot - base) : strlen(base);
    return ab_arena_strndup(a, base, n);
}

static void note_first(ab_actions_cfg *out, const char *path, int line, int col)
{
    if (out->first_pose)
        return;
    out->first_pose = path;
    out->first_line = line;
    out->first_col = col;
}

static bool read_keyframe(const ab_xml_doc *doc, const ab_xml_elem *e, const ab_xs_elem *spec,
                          const ease_src *inherit, ab_arena *a, ab_cfg_keyframe *k,
                          ab_actions_cfg *out, ab_diag *d)
{
    ab_xs_value v[AB_XS_MAX_ATTRS];
    bool ok = ab_xs_read(doc, e, spec, v, d);
    for (int c = 0; c < e->nchildren; c++)
        ok = ab_xs_unknown_child(doc, &actions_schema, spec, &e->children[c], d);
    if (!ok)
        return false;
    const ab_xs_value *path = ab_xs_get(spec, v, "path");
    memset(k, 0, sizeof *k);
    k->path = path->text;
    k->path_line = path->line;
    k->path_col = path->col;
    k->line = e->line;
    k->col = e->col;
    k->time = ab_xs_get(spec, v, "time")->num;
    const ab_xs_value *name = ab_xs_get(spec, v, "name");
    if (name) {
        k->name = name->attr ? name->text : file_stem(a, k->path);
        if (!k->name)
            return nomem(d, doc->path);
    }
    ease_src es;
    ease_from_values(spec, v, inherit, &es, e->line, e->col);
    if (!make_ease(&es, doc->path, &k->ease, d))
        return false;
    if (es.any_spring_attr && es.kind != AB_EASE_SPRING)
        ab_warn(d->err, doc->path, es.line, es.col,
                "spring settings on <%s> have no effect: its interpolation is %s", e->name,
                ab_ease_name(es.kind));
    note_first(out, k->path, k->path_line, k->path_col);
    return true;
}

static bool read_action(const ab_xml_doc *doc, const ab_xml_elem *e, const ab_xs_elem *spec,
                        ab_arena *a, ab_cfg_action *act, ab_actions_cfg *out, ab_diag *d)
{
    int before = d->errors;
    ab_xs_value v[AB_XS_MAX_ATTRS];
    memset(act, 0, sizeof *act);
    act->line = e->line;
    act->col = e->col;
    /* Bad attributes do not stop the keyframes from being checked. */
    bool attrs_ok = ab_xs_read(doc, e, spec, v, d);
    act->name = ab_xs_get(spec, v, "name")->text;
    if (!act->name)
        act->name = "?";
    act->cancelable = ab_xs_get(spec, v, "cancelable")->flag;
    act->blend_in = ab_xs_get(spec, v, "interpolation_duration")->num;
    const ab_xs_value *path = ab_xs_get(spec, v, "path"), *clip = ab_xs_get(spec, v, "clip");
    if (path->attr) {
        act->path = path->text;
        act->path_line = path->line;
        act->path_col = path->col;
    }
    if (clip->attr) {
        act->clip = clip->text;
        act->clip_line = clip->line;
        act->clip_col = clip->col;
    }
    ease_src es;
    ease_from_values(spec, v, NULL, &es, e->line, e->col);
    if (attrs_ok && !make_ease(&es, doc->path, &act->ease, d))
        attrs_ok = false;
    if (!attrs_ok) /* check the keyframes against the defaults */
        es = (ease_src){AB_EASE_COSINE, AB_EASE_SPRING_DECAY, AB_EASE_SPRING_FREQUENCY, e->line,
                        e->col, false};
    if (act->path && act->clip)
        return ab_diag_error(d, AB_E_SYNTAX, doc->path, clip->line, clip->col,
                             "action '%s' has both path= and clip=: it takes one clip",
                             act->name);
    if ((act->path || act->clip) && e->nchildren > 0)
        return ab_diag_error(d, AB_E_SYNTAX, doc->path, e->children[0].line, e->children[0].col,
                             "action '%s' takes a clip (%s=) or <Keyframe> children, not both",
                             act->name, act->path ? "path" : "clip");
    if (act->path)
        note_first(out, act->path, act->path_line, act->path_col);
    act->keys = ab_arena_array(a, (size_t)(e->nchildren + 1), sizeof *act->keys);
    if (!act->keys)
        return nomem(d, doc->path);
    bool uses_spring = es.kind == AB_EASE_SPRING;
    for (int c = 0; c < e->nchildren; c++) {
        const ab_xml_elem *ke = &e->children[c];
        const ab_xs_elem *kspec = ab_xs_child(&actions_schema, spec, ke->name);
        if (!kspec) {
            ab_xs_unknown_child(doc, &actions_schema, spec, ke, d);
            continue;
        }
        ab_cfg_keyframe *k = &act->keys[act->nkeys];
        if (read_keyframe(doc, ke, kspec, &es, a, k, out, d)) {
            act->nkeys++;
            uses_spring = uses_spring || k->ease.kind == AB_EASE_SPRING;
        }
    }
    if (d->errors != before)
        return false;
    if (!act->path && !act->clip && act->nkeys == 0)
        return ab_diag_error(d, AB_E_SYNTAX, doc->path, e->line, e->col,
                             "action '%s' is empty: it needs <Keyframe> children, path= or clip=",
                             act->name);
    if (es.any_spring_attr && !uses_spring)
        ab_warn(d->err, doc->path, es.line, es.col,
                "spring settings of action '%s' have no effect: nothing in it uses spring "
                "interpolation",
                act->name);
    return true;
}

bool ab_actions_cfg_read(const char *bytes, size_t len, const char *path, ab_arena *a,
                         ab_actions_cfg *out, ab_diag *d)
{
    memset(out, 0, sizeof *out);
    int before = d->errors;
    out->path = path;
    ab_xml_doc doc;
    ab_err xe;
    memset(&xe, 0, sizeof xe);
    if (!ab_xml_parse(bytes, len, path, NULL, a, &doc, &xe))
        return ab_diag_forward(d, &xe, NULL);
    if (!check_root(&doc, &actions_schema, d))
        return false;
    const ab_xml_elem *root = doc.root;
    out->line = root->line;
    out->col = root->col;
    const ab_xs_elem *rspec = ab_xs_root(&actions_schema);
    ab_xs_value rv[AB_XS_MAX_ATTRS];
    if (ab_xs_read(&doc, root, rspec, rv, d)) {
        out->root_read = true;
        const ab_xs_value *sk = ab_xs_get(rspec, rv, "skeleton"), *df = ab_xs_get(rspec, rv, "default");
        if (sk->attr) {
            out->skeleton = sk->text;
            out->skeleton_line = sk->line;
            out->skeleton_col = sk->col;
        }
        if (df->attr) {
            out->default_action = df->text;
            out->default_line = df->line;
            out->default_col = df->col;
        }
    }
    size_t n = (size_t)root->nchildren + 1;
    out->standalone = ab_arena_array(a, n, sizeof *out->standalone);
    out->actions = ab_arena_array(a, n, sizeof *out->actions);
    if (!out->standalone || !out->actions)
        return nomem(d, path);
    for (int i = 0; i < root->nchildren; i++) {
        const ab_xml_elem *e = &root->children[i];
        const ab_xs_elem *spec = ab_xs_child(&actions_schema, rspec, e->name);
        if (!spec) {
            ab_xs_unknown_child(&doc, &actions_schema, rspec, e, d);
            continue;
        }
        if (ab_xml_name_is(spec->name, "Keyframe")) {
            ab_cfg_keyframe *k = &out->standalone[out->nstandalone];
            if (!read_keyframe(&doc, e, spec, NULL, a, k, out, d))
                continue;
            bool dup = false;
            for (int j = 0; j < out->nstandalone && !dup; j++) {
                if (strcmp(out->standalone[j].name, k->name) == 0) {
                    ab_diag_error(d, AB_E_DUPLICATE, path, k->line, k->col,
                                  "a standalone keyframe called '%s' already exists (at %d:%d)",
                                  k->name, out->standalone[j].line, out->standalone[j].col);
                    dup = true;
                }
            }
            if (!dup)
                out->nstandalone++;
        } else {
            ab_cfg_action *act = &out->actions[out->nactions];
            if (!read_action(&doc, e, spec, a, act, out, d))
                continue;
            bool dup = false;
            for (int j = 0; j < out->nactions && !dup; j++) {
                if (strcmp(out->actions[j].name, act->name) == 0) {
                    ab_diag_error(d, AB_E_DUPLICATE, path, act->line, act->col,
                                  "action '%s' is defined twice (first at %d:%d)", act->name,
                                  out->actions[j].line, out->actions[j].col);
                    dup = true;
                }
            }
            if (!dup)
                out->nactions++;
        }
    }
    if (d->errors == before && out->nactions == 0)
        return ab_diag_error(d, AB_E_SYNTAX, path, root->line, root->col,
                             "no <Action>: a character needs at least one (the stand pose the "
                             "timeline falls back to)");
    return d->errors == before;
}

/* ==== The character loader ============================================== */

typedef struct loader {
    ab_arena *a;
    ab_diag *d;
    ab_character *ch;
    const ab_char_opts *o;
    bool embedded;
    ab_xform *scratch; /* per pose-file joint count */
    int scratch_n;
    bool actions_complete; /* actions.cfg was read without an error */
    bool have_rest;        /* there is a rest skeleton to map poses onto */
} loader;

static const char *join(ab_arena *a, const char *dir, const char *rel)
{
    if (rel[0] == '/' || !dir || !dir[0])
        return ab_arena_strdup(a, rel);
    size_t n = strlen(dir);
    while (n > 1 && dir[n - 1] == '/')
        n--;
    size_t m = strlen(rel);
    char *p = ab_arena_alloc(a, n + 1 + m + 1);
    if (!p)
        return NULL;
    memcpy(p, dir, n);
    p[n] = '/';
    memcpy(p + n + 1, rel, m + 1);
    return p;
}

static bool is_dir(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

/* Bytes of a character file: from the embedded table or the file system.
 * *owned tells whether to ab_mem_free them. */
static bool read_bytes(const loader *L, const char *path, char **bytes, size_t *len, bool *owned,
                       ab_err *e)
{
    if (L->embedded) {
        const struct ab_embedded_file *f = ab_embedded_find(path);
        if (!f)
            return ab_err_set(e, AB_E_IO, path, 0, 0, "cannot open: not an embedded file");
        *bytes = (char *)f->data;
        *len = f->size;
        *owned = false;
        return true;
    }
    *owned = true;
    return ab_file_read(path, AB_IO_MAX_FILE, bytes, len, e);
}

/* A file named by a config attribute could not be read: the error goes at
 * the attribute. */
static bool missing_file(loader *L, const ab_err *e, const char *cfg, int line, int col,
                         const char *what)
{
    return ab_diag_error(L->d, e->code, cfg, line, col, "%s %s: %s", what, e->path, e->msg);
}

static bool read_bvh(loader *L, const char *file, ab_clip *clip, const char *cfg, int line,
                     int col, const char *what)
{
    char *bytes;
    size_t len;
    bool owned;
    ab_err e;
    memset(&e, 0, sizeof e);
    e.warn = L->d->err ? L->d->err->warn : NULL;
    e.warn_user = L->d->err ? L->d->err->warn_user : NULL;
    if (!read_bytes(L, file, &bytes, &len, &owned, &e))
        return missing_file(L, &e, cfg, line, col, what);
    bool ok = ab_bvh_read(bytes, len, file, L->a, clip, &e);
    if (owned)
        ab_mem_free(bytes);
    if (L->d->err)
        L->d->err->warnings += e.warnings;
    if (!ok) {
        char ctx[AB_ERR_PATH_MAX + 64];
        snprintf(ctx, sizeof ctx, "reading the %s named at %s:%d:%d", what, cfg, line, col);
        return ab_diag_forward(L->d, &e, ctx);
    }
    return true;
}

static const char *parent_name(const ab_skel *s, int j)
{
    int p = s->joints[j].parent;
    return p < 0 ? NULL : s->joints[p].name;
}

static bool same_parent(const char *a, const char *b)
{
    if (!a || !b)
        return a == b;
    return strcmp(a, b) == 0;
}

/* Matches a pose skeleton P against the rest skeleton: map[j] is P's index
 * of rest joint j (or -1). Reports the first structural difference. */
static bool match_skeleton(loader *L, const ab_skel *P, const char *file, int *map, int line,
                           int col)
{
    const ab_character *ch = L->ch;
    const ab_skel *R = &ch->rest;
    const char *cfg = ch->actions_path;
    bool model = ch->model != NULL;
    char first[400] = "";
    int problems = 0;
    for (int j = 0; j < R->count; j++) {
        map[j] = -1;
        if (R->joints[j].end_site)
            continue;
        int p = ab_skel_find(P, R->joints[j].name);
        if (p >= 0 && P->joints[p].end_site)
            p = -1;
        if (p < 0) {
            if (!model && problems++ == 0)
                snprintf(first, sizeof first, "it has no joint '%s'", R->joints[j].name);
            continue;
        }
        map[j] = p;
        /* A root of the pose may sit anywhere in a model's tree. */
        const char *pp = parent_name(P, p), *rp = parent_name(R, j);
        if ((pp || !model) && !same_parent(pp, rp) && problems++ == 0)
            snprintf(first, sizeof first, "joint '%s' has parent '%s' here but '%s' in the rest "
                     "skeleton", R->joints[j].name, pp ? pp : "(none: a root)",
                     rp ? rp : "(none: a root)");
    }
    for (int p = 0; p < P->count; p++) {
        if (P->joints[p].end_site)
            continue;
        int j = ab_skel_find(R, P->joints[p].name);
        if ((j < 0 || R->joints[j].end_site) && problems++ == 0)
            snprintf(first, sizeof first, "joint '%s' is not in the rest skeleton",
                     P->joints[p].name);
    }
    if (problems == 0)
        return true;
    return ab_diag_error(L->d, AB_E_MISMATCH, cfg, line, col,
                         "%s does not match the rest skeleton (from %s): %s%s", file,
                         ch->rest_source, first,
                         problems > 1 ? " (and more differences)" : "");
}

/* Reads pose file `written` (as named in actions.cfg) once; returns its
 * index in ch->files or -1 after an error. */
static int load_pose_file(loader *L, const char *written, int line, int col)
{
    ab_character *ch = L->ch;
    const char *file = join(L->a, ch->keyframe_dir, written);
    if (!file) {
        nomem(L->d, ch->actions_path);
        return -1;
    }
    for (int i = 0; i < ch->nfiles; i++)
        if (strcmp(ch->files[i].path, file) == 0)
            return ch->files[i].frames ? i : -1;
    int idx = ch->nfiles++;
    ab_char_file *f = &ch->files[idx];
    memset(f, 0, sizeof *f);
    f->path = file;
    f->name = file_stem(L->a, file);
    f->line = line;
    f->col = col;
    if (!f->name) {
        nomem(L->d, ch->actions_path);
        return -1;
    }
    ab_clip clip;
    if (!read_bvh(L, file, &clip, ch->actions_path, line, col, "pose file"))
        return -1;
    if (!L->have_rest)
        return -1; /* read for its own errors: there is nothing to map it onto */
    f->skel = clip.skel;
    f->nframes = clip.frames;
    f->frame_time = clip.frame_time;
    const ab_skel *R = &ch->rest, *P = &clip.skel;
    int *map = ab_arena_array(L->a, (size_t)R->count, sizeof *map);
    ab_xform *local = ab_arena_array(L->a, (size_t)P->count, sizeof *local);
    size_t cells;
    if (!map || !local || !ab_mul_size((size_t)clip.frames, (size_t)R->count, &cells)) {
        nomem(L->d, ch->actions_path);
        return -1;
    }
    if (!match_skeleton(L, P, file, map, line, col))
        return -1;
    ab_xform *frames = ab_arena_array(L->a, cells, sizeof *frames);
    if (!frames) {
        nomem(L->d, ch->actions_path);
        return -1;
    }
    /* OFFSET differences of matched joints, End Sites included when both
     * have them; a pose's root translation is its own, so roots do not
     * count. */
    for (int j = 0; j < R->count; j++) {
        int p = map[j];
        if (p >= 0 && P->joints[p].parent < 0)
            continue;
        if (p < 0 && R->joints[j].end_site) {
            p = ab_skel_find(P, R->joints[j].name);
            if (p >= 0 && !P->joints[p].end_site)
                p = -1;
        }
        if (p < 0)
            continue;
        double dist = ab_v3_dist(P->joints[p].offset, R->joints[j].offset);
        if (dist > 1e-6) {
            bool end_site = R->joints[j].end_site;
            if (end_site)
                f->end_site_diffs++;
            else
                f->offset_diffs++;
            if (dist > f->max_offset_diff) {
                /* An End Site is named after its joint ("head.End"). */
                f->max_offset_diff = dist;
                f->max_offset_joint = end_site ? parent_name(R, j) : R->joints[j].name;
                f->max_at_end_site = end_site;
            }
        }
    }
    for (long fr = 0; fr < clip.frames; fr++) {
        ab_pose_from_channels(P, ab_clip_frame(&clip, fr), local);
        ab_xform *out = frames + (size_t)fr * (size_t)R->count;
        for (int j = 0; j < R->count; j++) {
            int p = map[j];
            out[j] = ch->rest_pose[j];
            if (p < 0)
                continue;
            out[j].r = ab_quat_norm(local[p].r);
            if (P->joints[p].parent < 0)
                out[j].t = local[p].t;
        }
    }
    f->frames = frames;
    if ((L->o->flags & AB_CHAR_WARN_OFFSETS) && f->offset_diffs + f->end_site_diffs > 0) {
        char what[64], where[AB_ERR_MSG_MAX / 2];
        ab_char_file_offset_words(f, what, sizeof what, where, sizeof where);
        ab_warn(L->d->err, ch->actions_path, line, col,
                "%s: %s from the rest skeleton's (%s), by up to %.6g (%s); the rest skeleton's "
                "are used",
                file, what, ch->rest_source, f->max_offset_diff, where);
    }
    return idx;
}

void ab_char_file_offset_words(const ab_char_file *f, char *what, size_t what_size, char *where,
                               size_t where_size)
{
    int nj = f->offset_diffs, ne = f->end_site_diffs;
    bool one = nj + ne == 1;
    char joints[32] = "", ends[32] = "";
    if (nj > 0)
        snprintf(joints, sizeof joints, "%d joint%s", nj, nj == 1 ? "" : "s");
    if (ne > 0)
        snprintf(ends, sizeof ends, "%d End Site%s", ne, ne == 1 ? "" : "s");
    snprintf(what, what_size, "the OFFSET%s of %s%s%s differ%s", one ? "" : "s", joints,
             nj > 0 && ne > 0 ? " and " : "", ends, one ? "s" : "");
    const char *name = f->max_offset_joint ? f->max_offset_joint : "?";
    if (f->max_at_end_site)
        snprintf(where, where_size, "the End Site of '%s'", name);
    else
        snprintf(where, where_size, "joint '%s'", name);
}

static bool set_rest(loader *L, const ab_skel *s, const char *source, const char *how)
{
    ab_character *ch = L->ch;
    ab_err e;
    memset(&e, 0, sizeof e);
    if (!ab_skel_copy(L->a, s, &ch->rest, &e))
        return ab_diag_forward(L->d, &e, NULL);
    ch->rest_pose = ab_arena_array(L->a, (size_t)s->count, sizeof *ch->rest_pose);
    ch->alias = ab_arena_array(L->a, (size_t)s->count, sizeof *ch->alias);
    if (!ch->rest_pose || !ch->alias)
        return nomem(L->d, ch->actions_path);
    ab_pose_rest(&ch->rest, ch->rest_pose);
    ch->rest_source = source;
    ch->rest_how = how;
    return true;
}

/* The model's own forward kinematics, by full matrix products (as Assimp
 * and the model's meshes compose transforms), each joint's model transform
 * decomposed into glob. */
static void model_fk(const ab_model *m, const ab_xform *local, ab_model_m4 *mats, ab_xform *glob)
{
    for (int j = 0; j < m->skel.count; j++) {
        int p = m->skel.joints[j].parent;
        ab_model_m4 lm = ab_model_m4_from_xform(local[j]);
        mats[j] = p < 0 ? lm : ab_model_m4_mul(&mats[p], &lm);
        ab_model_m4_decompose(&mats[j], &glob[j]);
    }
}

static bool load_model(loader *L, const char *path, int line, int col, const char *cfg)
{
    ab_character *ch = L->ch;
    ab_model *m = ab_arena_alloc(L->a, sizeof *m);
    if (!m)
        return nomem(L->d, cfg);
    ab_err e;
    memset(&e, 0, sizeof e);
    if (L->d->err) {
        e.warn = L->d->err->warn;
        e.warn_user = L->d->err->warn_user;
    }
    ab_model_opts mo = {AB_MODEL_NO_MESHES | AB_MODEL_BIND_REST};
    if (!ab_model_load(path, &mo, L->a, m, &e)) {
        if (e.code == AB_E_IO && cfg)
            return missing_file(L, &e, cfg, line, col, "model");
        if (!cfg)
            return ab_diag_forward(L->d, &e, NULL);
        char ctx[AB_ERR_PATH_MAX + 64];
        snprintf(ctx, sizeof ctx, "reading the model named at %s:%d:%d", cfg, line, col);
        return ab_diag_forward(L->d, &e, ctx);
    }
    /* The skeleton as BVH holds it (names, channels), with the bind pose
     * (the model's rest with AB_MODEL_BIND_REST) as model-space
     * joint-to-joint OFFSETs and identity rest rotations, so zero rotations
     * are the bind pose. */
    ab_skel bs;
    if (!ab_model_bvh_skel(m, 0, L->a, &bs, &e))
        return ab_diag_forward(L->d, &e, "making the model's rest skeleton");
    size_t n = (size_t)m->skel.count;
    ab_xform *local = ab_arena_array(L->a, n, sizeof *local);
    ab_model_m4 *mats = ab_arena_array(L->a, n, sizeof *mats);
    ch->model_bind = ab_arena_array(L->a, n, sizeof *ch->model_bind);
    if (!local || !mats || !ch->model_bind)
        return nomem(L->d, cfg);
    ab_pose_rest(&m->skel, local);
    model_fk(m, local, mats, ch->model_bind);
    for (size_t i = 0; i < n; i++) {
        int p = bs.joints[i].parent;
        bs.joints[i].offset =
            p < 0 ? ch->model_bind[i].t : ab_v3_sub(ch->model_bind[i].t, ch->model_bind[p].t);
    }
    ch->model = m;
    ch->model_path = path;
    return set_rest(L, &bs, path, "model");
}

static bool choose_rest(loader *L)
{
    ab_character *ch = L->ch;
    const ab_char_opts *o = L->o;
    const char *model = NULL, *mcfg = NULL;
    int mline = 0, mcol = 0;
    if (o->model) {
        model = o->model;
        mcfg = o->model_at.path; /* a scene's model=, or NULL */
        mline = o->model_at.line;
        mcol = o->model_at.col;
    } else if (ch->bones.model && !(o->flags & AB_CHAR_NO_MODEL)) {
        if (L->embedded)
            return ab_diag_error(L->d, AB_E_UNSUPPORTED, ch->bones_path, ch->bones.model_line,
                                 ch->bones.model_col,
                                 "the embedded character cannot name a model file");
        model = join(L->a, ch->dir, ch->bones.model);
        mcfg = ch->bones_path;
        mline = ch->bones.model_line;
        mcol = ch->bones.model_col;
        if (!model)
            return nomem(L->d, ch->bones_path);
    }
    if (model) {
        if (o->skeleton)
            ab_warn(L->d->err, NULL, 0, 0, "--skeleton %s is ignored: the model's skeleton is the "
                    "rest skeleton", o->skeleton);
        else if (ch->cfg.skeleton)
            ab_warn(L->d->err, ch->actions_path, ch->cfg.skeleton_line, ch->cfg.skeleton_col,
                    "skeleton= is ignored: the model's skeleton is the rest skeleton");
        return load_model(L, model, mline, mcol, mcfg);
    }
    ab_clip clip;
    if (o->skeleton) {
        bool emb = L->embedded;
        L->embedded = false;
        char *bytes;
        size_t len;
        bool owned;
        ab_err e;
        memset(&e, 0, sizeof e);
        bool ok = read_bytes(L, o->skeleton, &bytes, &len, &owned, &e);
        L->embedded = emb;
        if (ok) {
            ok = ab_bvh_read(bytes, len, o->skeleton, L->a, &clip, &e);
            if (owned)
                ab_mem_free(bytes);
        }
        if (!ok)
            return ab_diag_forward(L->d, &e, "reading the --skeleton file");
        return set_rest(L, &clip.skel, o->skeleton, "--skeleton");
    }
    const char *written = ch->cfg.skeleton ? ch->cfg.skeleton : ch->cfg.first_pose;
    int line = ch->cfg.skeleton ? ch->cfg.skeleton_line : ch->cfg.first_line;
    int col = ch->cfg.skeleton ? ch->cfg.skeleton_col : ch->cfg.first_col;
    if (!written) {
        if (!L->actions_complete)
            return false; /* a keyframe with an error may have named one */
        return ab_diag_error(L->d, AB_E_SYNTAX, ch->actions_path, ch->cfg.line, ch->cfg.col,
                             "no pose file to take the rest skeleton from (no keyframe, no "
                             "skeleton= and no model)");
    }
    const char *file = join(L->a, ch->keyframe_dir, written);
    if (!file)
        return nomem(L->d, ch->actions_path);
    if (!read_bvh(L, file, &clip, ch->actions_path, line, col,
                  ch->cfg.skeleton ? "skeleton file" : "pose file")) {
        /* Its errors are reported: a keyframe naming the same file is not
         * read again. */
        ab_char_file *f = &ch->files[ch->nfiles++];
        memset(f, 0, sizeof *f);
        f->path = file;
        f->name = "";
        return false;
    }
    return set_rest(L, &clip.skel, file, ch->cfg.skeleton ? "skeleton=" : "first keyframe");
}

/* Whether the files say which rest skeleton to use (see config.h): bones.cfg
 * may name a model, actions.cfg a skeleton=; neither is known when the
 * element that would say it has an error. */
static bool rest_is_known(const loader *L)
{
    const ab_character *ch = L->ch;
    const ab_char_opts *o = L->o;
    if (!o->model && !(o->flags & AB_CHAR_NO_MODEL) && !ch->bones.root_read)
        return false;
    bool model = o->model || (ch->bones.model && !(o->flags & AB_CHAR_NO_MODEL));
    return model || o->skeleton || ch->cfg.root_read;
}

static bool map_aliases(loader *L)
{
    ab_character *ch = L->ch;
    bool ok = true;
    for (int i = 0; i < ch->bones.nbones; i++) {
        const ab_bone_alias *b = &ch->bones.bones[i];
        int j = ab_skel_find(&ch->rest, b->bone);
        if (j < 0 || ch->rest.joints[j].end_site) {
            ok = ab_diag_error(L->d, AB_E_UNKNOWN, ch->bones_path, b->bone_line, b->bone_col,
                               "bone '%s' is not in the rest skeleton (from %s)", b->bone,
                               ch->rest_source);
            continue;
        }
        ch->alias[j] = b->alias;
    }
    return ok;
}

static const char *frame_label(ab_arena *a, const char *base, long f)
{
    char buf[64];
    snprintf(buf, sizeof buf, "#%ld", f);
    size_t n = strlen(base), m = strlen(buf);
    char *p = ab_arena_alloc(a, n + m + 1);
    if (p) {
        memcpy(p, base, n);
        memcpy(p + n, buf, m + 1);
    }
    return p;
}

/* Keys for every frame of a clip (frame time each, linear). */
static bool clip_keys(loader *L, ab_char_action *ca, const ab_xform *frames, long nframes,
                      double frame_time, const char *label)
{
    ab_key *keys = ab_arena_array(L->a, (size_t)nframes, sizeof *keys);
    if (!keys || nframes > 0x7fffffffL)
        return nomem(L->d, L->ch->actions_path);
    ab_ease lin;
    ab_ease_make(AB_EASE_LINEAR, AB_EASE_SPRING_DECAY, AB_EASE_SPRING_FREQUENCY, &lin, NULL);
    int n = L->ch->rest.count;
    for (long f = 0; f < nframes; f++) {
        keys[f].pose = frames + (size_t)f * (size_t)n;
        keys[f].time = frame_time;
        keys[f].ease = lin;
        keys[f].label = frame_label(L->a, label, f);
        if (!keys[f].label)
            return nomem(L->d, L->ch->actions_path);
    }
    /* The last frame blends into what follows over the action's
     * interpolation_duration, eased as its blend in: over its one frame
     * time a clip ended in a snap into the stand pose (a hip 10 units and
     * a foot 31 down in one frame, at the end of a kick). */
    if (nframes > 0 && ca->act.blend_in > frame_time) {
        keys[nframes - 1].time = ca->act.blend_in;
        keys[nframes - 1].ease = ca->act.blend_ease;
    }
    ca->act.keys = keys;
    ca->act.nkeys = (int)nframes;
    return true;
}

static bool model_clip_action(loader *L, const ab_cfg_action *c, ab_char_action *ca)
{
    ab_character *ch = L->ch;
    const char *cfg = ch->actions_path;
    if (!ch->model)
        return ab_diag_error(L->d, AB_E_UNKNOWN, cfg, c->clip_line, c->clip_col,
                             "clip '%s': the character has no model (use --model or model= in "
                             "bones.cfg)",
                             c->clip);
    char why[AB_ERR_MSG_MAX];
    int idx = ab_model_clip_resolve(ch->model, c->clip, why, sizeof why);
    if (idx < 0)
        return ab_diag_error(L->d, AB_E_UNKNOWN, cfg, c->clip_line, c->clip_col, "%s", why);
    /* Each frame: the model's own FK, then every joint's model-space
     * rotation relative to the bind pose (the rest skeleton's frame), so
     * joint positions are the model's exactly. */
    const ab_model *m = ch->model;
    long nframes;
    double ft;
    ab_err e;
    memset(&e, 0, sizeof e);
    if (!ab_model_clip_frames(m, idx, (ab_rate){0, 1}, &nframes, &ft, &e))
        return ab_diag_forward(L->d, &e, "reading a model clip");
    size_t n = (size_t)m->skel.count, cells;
    ab_xform *local = ab_arena_array(L->a, n, sizeof *local);
    ab_xform *glob = ab_arena_array(L->a, n, sizeof *glob);
    ab_model_m4 *mats = ab_arena_array(L->a, n, sizeof *mats);
    ab_quat *delta = ab_arena_array(L->a, n, sizeof *delta);
    if (!local || !glob || !mats || !delta || !ab_mul_size((size_t)nframes, n, &cells))
        return nomem(L->d, cfg);
    ab_xform *frames = ab_arena_array(L->a, cells, sizeof *frames);
    if (!frames)
        return nomem(L->d, cfg);
    double seconds = ab_model_clip_seconds(&m->clips[idx]);
    for (long f = 0; f < nframes; f++) {
        double t = (double)f * ft;
        ab_model_clip_sample(m, idx, t < seconds ? t : seconds, local, NULL);
        model_fk(m, local, mats, glob);
        ab_xform *out = frames + (size_t)f * n;
        for (size_t j = 0; j < n; j++) {
            int p = m->skel.joints[j].parent;
            delta[j] = ab_quat_norm(ab_quat_mul(glob[j].r, ab_quat_conj(ch->model_bind[j].r)));
            out[j] = ch->rest_pose[j];
            out[j].r = p < 0 ? delta[j] : ab_quat_norm(ab_quat_mul(ab_quat_conj(delta[p]), delta[j]));
            if (p < 0)
                out[j].t = glob[j].t;
        }
    }
    ca->model_clip = idx;
    return clip_keys(L, ca, frames, nframes, ft, c->clip);
}

static bool build_actions(loader *L)
{
    ab_character *ch = L->ch;
    const ab_actions_cfg *cfg = &ch->cfg;
    bool ok = true;
    ch->poses = ab_arena_array(L->a, (size_t)cfg->nstandalone + 1, sizeof *ch->poses);
    ch->actions = ab_arena_array(L->a, (size_t)cfg->nactions + 1, sizeof *ch->actions);
    if (!ch->poses || !ch->actions)
        return nomem(L->d, ch->actions_path);
    for (int i = 0; i < cfg->nstandalone; i++) {
        const ab_cfg_keyframe *k = &cfg->standalone[i];
        int f = load_pose_file(L, k->path, k->path_line, k->path_col);
        if (f < 0) {
            ok = false;
            continue;
        }
        if (ch->files[f].nframes > 1)
            ab_warn(L->d->err, ch->actions_path, k->path_line, k->path_col,
                    "%s has %ld frames; the keyframe uses the first", ch->files[f].path,
                    ch->files[f].nframes);
        ab_char_pose *p = &ch->poses[ch->nposes++];
        p->name = k->name;
        p->pose = ch->files[f].frames;
        p->time = k->time;
        p->ease = k->ease;
        p->file = f;
    }
    for (int i = 0; i < cfg->nactions; i++) {
        const ab_cfg_action *c = &cfg->actions[i];
        ab_char_action *ca = &ch->actions[ch->nactions];
        memset(ca, 0, sizeof *ca);
        ca->act.name = c->name;
        ca->act.cancelable = c->cancelable;
        ca->act.blend_in = c->blend_in;
        ca->act.blend_ease = c->ease;
        ca->file = -1;
        ca->model_clip = -1;
        ca->line = c->line;
        ca->col = c->col;
        bool aok = true;
        if (c->clip) {
            aok = L->have_rest && model_clip_action(L, c, ca); /* the model is the rest */
        } else if (c->path) {
            int f = load_pose_file(L, c->path, c->path_line, c->path_col);
            aok = f >= 0;
            if (aok) {
                ca->file = f;
                aok = clip_keys(L, ca, ch->files[f].frames, ch->files[f].nframes,
                                ch->files[f].frame_time, c->path);
            }
        } else {
            ab_key *keys = ab_arena_array(L->a, (size_t)c->nkeys, sizeof *keys);
            if (!keys)
                return nomem(L->d, ch->actions_path);
            for (int k = 0; k < c->nkeys; k++) {
                const ab_cfg_keyframe *kf = &c->keys[k];
                int f = load_pose_file(L, kf->path, kf->path_line, kf->path_col);
                if (f < 0) {
                    aok = false;
                    continue;
                }
                if (ch->files[f].nframes > 1)
                    ab_warn(L->d->err, ch->actions_path, kf->path_line, kf->path_col,
                            "%s has %ld frames; the keyframe uses the first", ch->files[f].path,
                            ch->files[f].nframes);
                keys[k].pose = ch->files[f].frames;
                keys[k].time = kf->time;
                keys[k].ease = kf->ease;
                keys[k].label = kf->path;
            }
            ca->act.keys = keys;
            ca->act.nkeys = c->nkeys;
        }
        if (!aok) {
            ok = false;
            continue;
        }
        ch->nactions++;
    }
    return ok;
}

bool ab_character_load(const char *dir, const ab_char_opts *opts, ab_arena *a, ab_character *ch,
                       ab_err *err)
{
    static const ab_char_opts no_opts;
    memset(ch, 0, sizeof *ch);
    ab_diag d = {err, opts ? opts->on_error : NULL, opts ? opts->user : NULL, 0};
    loader L = {a, &d, ch, opts ? opts : &no_opts, dir == NULL, NULL, 0, false, false};
    ch->dir = dir ? dir : "config/default";
    ch->embedded = L.embedded;
    ch->bones_path = join(a, ch->dir, "bones.cfg");
    ch->actions_path = join(a, ch->dir, "actions.cfg");
    const char *kdir = join(a, ch->dir, "keyframes");
    if (!ch->bones_path || !ch->actions_path || !kdir)
        return nomem(&d, ch->dir);
    if (!L.embedded && !is_dir(ch->dir)) {
        /* a file where the folder should be is not a missing folder */
        struct stat st;
        const char *why = stat(ch->dir, &st) == 0 ? "it is a file" : "no such directory";
        const ab_char_where *at = &L.o->dir_at;
        if (at->path) /* at the attribute that names the folder */
            return ab_diag_error(&d, AB_E_IO, at->path, at->line, at->col,
                                 "character folder %s: %s", ch->dir, why);
        return ab_diag_error(&d, AB_E_IO, ch->dir, 0, 0, "not a character folder (%s)", why);
    }
    ch->keyframe_dir = L.embedded || is_dir(kdir) ? kdir : ch->dir;

    const char *cfgs[2] = {ch->bones_path, ch->actions_path};
    bool have[2] = {false, false};
    bool aliases_only = L.o->flags & AB_CHAR_ALIASES_ONLY;
    for (int i = 0; i < (aliases_only ? 1 : 2); i++) {
        char *bytes;
        size_t len;
        bool owned;
        ab_err e;
        memset(&e, 0, sizeof e);
        if (!read_bytes(&L, cfgs[i], &bytes, &len, &owned, &e)) {
            ab_diag_forward(&d, &e, NULL);
            continue;
        }
        have[i] = i == 0 ? ab_bones_cfg_read(bytes, len, cfgs[i], a, &ch->bones, &d)
                         : ab_actions_cfg_read(bytes, len, cfgs[i], a, &ch->cfg, &d);
        if (owned)
            ab_mem_free(bytes);
    }
    ch->bones_complete = have[0];
    if (aliases_only)
        return have[0] && d.errors == 0;
    /* Whatever the files define without an error is checked further, so one
     * run reports as much as can be known (config.h says what is not). */
    L.actions_complete = have[1];
    size_t nfiles = (size_t)ch->cfg.nstandalone + 1;
    for (int i = 0; i < ch->cfg.nactions; i++)
        nfiles += (size_t)ch->cfg.actions[i].nkeys + 1;
    ch->files = ab_arena_array(a, nfiles, sizeof *ch->files);
    if (!ch->files)
        return nomem(&d, ch->actions_path);
    L.have_rest = rest_is_known(&L) && choose_rest(&L);
    ch->aliases_on_rest = L.have_rest && map_aliases(&L) && ch->bones_complete;
    build_actions(&L);
    /* default= names an action of actions.cfg; an action with an error may
     * be the one it names. */
    if (L.actions_complete && ch->cfg.default_action) {
        bool defined = false;
        for (int i = 0; i < ch->cfg.nactions && !defined; i++)
            defined = strcmp(ch->cfg.actions[i].name, ch->cfg.default_action) == 0;
        if (!defined)
            ab_diag_error(&d, AB_E_UNKNOWN, ch->actions_path, ch->cfg.default_line,
                          ch->cfg.default_col, "default action '%s' is not defined",
                          ch->cfg.default_action);
    }
    if (d.errors > 0)
        return false;
    ch->default_action =
        ch->cfg.default_action ? ab_character_find_action(ch, ch->cfg.default_action) : 0;
    return true;
}

int ab_character_find_action(const ab_character *ch, const char *name)
{
    for (int i = 0; i < ch->nactions; i++)
        if (strcmp(ch->actions[i].act.name, name) == 0)
            return i;
    return -1;
}

int ab_character_find_pose(const ab_character *ch, const char *name)
{
    for (int i = 0; i < ch->nposes; i++)
        if (strcmp(ch->poses[i].name, name) == 0)
            return i;
    return -1;
}

int ab_character_find_alias(const ab_character *ch, const char *alias)
{
    for (int j = 0; j < ch->rest.count; j++)
        if (ch->alias[j] && strcmp(ch->alias[j], alias) == 0)
            return j;
    return -1;
}

const char *ab_character_alias_bone(const ab_character *ch, const char *alias)
{
    for (int k = 0; k < ch->bones.nbones; k++)
        if (strcmp(ch->bones.bones[k].alias, alias) == 0)
            return ch->bones.bones[k].bone;
    return NULL;
}

const ab_action *ab_character_fallback(const ab_character *ch)
{
    if (ch->default_action < 0 || ch->default_action >= ch->nactions)
        return NULL;
    return &ch->actions[ch->default_action].act;
}

int ab_character_dynamic(const ab_character *ch, int *out, int max)
{
    int n = 0;
    for (int j = 0; j < ch->rest.count; j++) {
        if (!ab_bake_dynamic(&ch->rest, (const char *const *)ch->alias, j))
            continue;
        if (out && n < max)
            out[n] = j;
        n++;
    }
    return n;
}

bool ab_character_mask(const ab_character *ch, const char *aliases, double *mask, ab_err *err)
{
    for (int j = 0; j < ch->rest.count; j++)
        mask[j] = 0.0;
    const char *p = aliases;
    for (;;) {
        const char *comma = strchr(p, ',');
        size_t n = comma ? (size_t)(comma - p) : strlen(p);
        char name[256];
        if (n == 0)
            return ab_err_set(err, AB_E_SYNTAX, NULL, 0, 0, "empty alias in mask '%s'", aliases);
        if (n >= sizeof name)
            return ab_err_set(err, AB_E_UNKNOWN, NULL, 0, 0, "alias '%.*s...' is too long", 32,
                              p);
        memcpy(name, p, n);
        name[n] = '\0';
        int j = ab_character_find_alias(ch, name);
        if (j < 0)
            return ab_err_set(err, AB_E_UNKNOWN, NULL, 0, 0,
                              "unknown alias '%s' (%s defines the aliases)", name,
                              ch->bones_path ? ch->bones_path : "bones.cfg");
        mask[j] = 1.0;
        if (!comma)
            break;
        p = comma + 1;
    }
    return true;
}
