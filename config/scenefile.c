#include "config/scenefile.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/embedded.h"
#include "core/euler.h"
#include "core/io.h"
#include "core/model.h"
#include "core/physics.h"

#define DEFAULT_SCENE "config/default/scene.xml"

#define VEC_DOC " (three numbers)"
#define FRICTION_ATTRS                                                                      \
    {.name = "friction", .type = AB_XS_NUMBER, .def = "0.8", .lo = 0, .hi = 1e6,            \
     .doc = "Coulomb friction of the surface"},                                             \
    {.name = "restitution", .type = AB_XS_NUMBER, .def = "0.2", .lo = 0, .hi = 1,           \
     .doc = "bounciness of the surface"}
#define ENABLED_ATTR                                                                        \
    {.name = "enabled", .type = AB_XS_BOOL, .def = "true", .doc = "whether the feature runs"}
/* A length whose default is a reference value scaled to the character. */
#define SCALED(n, ref, what)                                                                \
    {.name = n, .type = AB_XS_NUMBER, .lo = 0, .lo_open = true, .hi = 1e9,                  \
     .def_doc = "reference " #ref " x H/3.3", .unit = SCENE_UNITS, .doc = what}
/* The unit of a length the physics is given (a radius, a ray, a lift):
 * lengths_in_range checks what it holds. */
#define SCENE_UNITS "scene units"

static const ab_xs_attr scene_attrs[] = {
    {.name = "unit", .type = AB_XS_NUMBER, .def = "1", .lo = 0, .lo_open = true, .hi = 1e9,
     .unit = "m", .doc = "metres per scene unit"},
    {.name = "up", .type = AB_XS_CHOICE, .def = "y", .choices = "y|z", .doc = "the up axis"},
    {.name = "gravity", .type = AB_XS_STRING, .def_doc = "9.8 m/s^2 against the up axis",
     .doc = "gravity vector in scene units per second squared" VEC_DOC},
    {.name = "step_rate", .type = AB_XS_NUMBER, .def = "60", .lo = 1, .hi = 10000, .unit = "Hz",
     .doc = "fixed physics steps per second (an integer)"},
    {.name = NULL},
};
static const ab_xs_attr character_attrs[] = {
    {.name = "config", .type = AB_XS_STRING, .def_doc = "the embedded default character",
     .doc = "character folder (bones.cfg, actions.cfg, keyframes/), relative to the scene"},
    {.name = "model", .type = AB_XS_PATH, .def_doc = "model= of bones.cfg, if any",
     .doc = "rigged model whose skeleton is the rest skeleton"},
    {.name = "scale", .type = AB_XS_NUMBER, .def = "1", .lo = 0, .lo_open = true, .hi = 1e9,
     .doc = "scene units per character unit"},
    {.name = "up", .type = AB_XS_CHOICE, .def = "y", .choices = "y|z",
     .doc = "the character's own up axis (a Z-up character faces -Y, a Y-up one +Z)"},
    {.name = "position", .type = AB_XS_STRING, .def = "0 0 0",
     .doc = "where the character's feet stand at the start" VEC_DOC},
    {.name = "heading", .type = AB_XS_NUMBER, .def = "0", .lo = -1e6, .hi = 1e6, .unit = "deg",
     .doc = "initial heading about the up axis; 0 faces +Z (Y up) or -Y (Z up)"},
    {.name = NULL},
};
static const ab_xs_attr none_attrs[] = {{.name = NULL}};
static const ab_xs_attr plane_attrs[] = {
    {.name = "name", .type = AB_XS_NAME, .def_doc = "plane#N", .doc = "name in reports"},
    {.name = "position", .type = AB_XS_STRING, .def = "0 0 0", .doc = "a point on the plane" VEC_DOC},
    {.name = "normal", .type = AB_XS_STRING, .def_doc = "the up axis",
     .doc = "the side facing the character" VEC_DOC},
    FRICTION_ATTRS,
    {.name = NULL},
};
static const ab_xs_attr box_attrs[] = {
    {.name = "name", .type = AB_XS_NAME, .def_doc = "box#N", .doc = "name in reports"},
    {.name = "position", .type = AB_XS_STRING, .required = true, .doc = "centre" VEC_DOC},
    {.name = "size", .type = AB_XS_STRING, .required = true,
     .doc = "full extents along the box's own axes" VEC_DOC},
    {.name = "rotation", .type = AB_XS_STRING, .def = "0 0 0",
     .doc = "degrees about X, then Y, then Z" VEC_DOC},
    FRICTION_ATTRS,
    {.name = NULL},
};
static const ab_xs_attr mesh_attrs[] = {
    {.name = "name", .type = AB_XS_NAME, .def_doc = "the file name", .doc = "name in reports"},
    {.name = "path", .type = AB_XS_PATH, .required = true,
     .doc = "triangle mesh (OBJ, FBX, glTF, ...) relative to the scene file"},
    {.name = "position", .type = AB_XS_STRING, .def = "0 0 0", .doc = "translation" VEC_DOC},
    {.name = "rotation", .type = AB_XS_STRING, .def = "0 0 0",
     .doc = "degrees about X, then Y, then Z" VEC_DOC},
    {.name = "scale", .type = AB_XS_STRING, .def = "1 1 1",
     .doc = "scale: one number, or three" },
    FRICTION_ATTRS,
    {.name = NULL},
};
static const ab_xs_attr move_attrs[] = {
    {.name = "to", .type = AB_XS_STRING, .required = true,
     .doc = "point to reach; its up component is ignored" VEC_DOC},
    {.name = "speed", .type = AB_XS_NUMBER, .def_doc = "Locomotion walk_speed (Run: run_speed)",
     .lo = 0, .lo_open = true, .hi = INFINITY, .unit = "units/s",
     .doc = "horizontal speed, at most 1e6 m/s"},
    {.name = NULL},
};
static const ab_xs_attr turn_attrs[] = {
    {.name = "heading", .type = AB_XS_NUMBER, .required = true, .lo = -1e6, .hi = 1e6,
     .unit = "deg", .doc = "heading to turn to in place"},
    {.name = NULL},
};
static const ab_xs_attr jump_attrs[] = {
    {.name = "speed", .type = AB_XS_NUMBER, .def_doc = "enough to rise 0.25 H", .lo = 0,
     .lo_open = true, .hi = INFINITY, .unit = "units/s", .doc = "take-off speed, at most 1e6 m/s"},
    {.name = NULL},
};
static const ab_xs_attr wait_attrs[] = {
    {.name = "seconds", .type = AB_XS_NUMBER, .required = true, .lo = 0, .hi = 1e7, .unit = "s",
     .doc = "time to stand"},
    {.name = NULL},
};
static const ab_xs_attr play_attrs[] = {
    {.name = "action", .type = AB_XS_NAME, .required = true, .doc = "action of the character"},
    {.name = NULL},
};
static const ab_xs_attr loco_attrs[] = {
    ENABLED_ATTR,
    {.name = "walk_speed", .type = AB_XS_NUMBER, .lo = 0, .lo_open = true, .hi = 1e9,
     .def_doc = "the walk cycle's own speed (its stride over step_time), else reference 7.5 x H/3.3",
     .doc = "speed of a <Walk> without speed= (units/s)"},
    {.name = "run_speed", .type = AB_XS_NUMBER, .lo = 0, .lo_open = true, .hi = 1e9,
     .def_doc = "the run cycle's own speed (its stride over step_time_run), else reference 20.6 x H/3.3",
     .doc = "speed of a <Run> without speed= (units/s)"},
    {.name = "step_time", .type = AB_XS_NUMBER, .def = "0.4", .lo = 0, .lo_open = true,
     .hi = 100, .unit = "s", .doc = "seconds per step of the walk cycle at its own speed (its stride over this time)"},
    {.name = "step_time_run", .type = AB_XS_NUMBER, .def = "0.195", .lo = 0, .lo_open = true,
     .hi = 100, .unit = "s", .doc = "seconds per step of the run cycle at its own speed (0.4 / (1 + 0.6 x 1.75))"},
    {.name = NULL},
};
static const ab_xs_attr duck_attrs[] = {
    ENABLED_ATTR,
    SCALED("ray", 3.0, "length of the ray cast up from just below the head"),
    SCALED("margin", 0.2, "clearance kept between the top of the head and a ceiling"),
    {.name = "lookahead", .type = AB_XS_NUMBER, .def = "0.4", .lo = 0, .hi = 100, .unit = "s",
     .doc = "also probe this far ahead along the path, so the duck starts before the obstacle"},
    {.name = NULL},
};
static const ab_xs_attr touch_attrs[] = {
    ENABLED_ATTR,
    SCALED("radius", 1.75, "radius of the sphere that finds surfaces in reach"),
    SCALED("height", 2.0, "height of the sphere's centre above the feet"),
    {.name = "side_dot", .type = AB_XS_NUMBER, .def = "0.8", .lo = -1, .hi = 1,
     .doc = "a contact counts for a side when its normal points against that side this much"},
    {.name = "blend_time", .type = AB_XS_NUMBER, .def = "0.25", .lo = 0, .hi = 100, .unit = "s",
     .doc = "time to reach for a wall and to let go"},
    {.name = NULL},
};
static const ab_xs_attr feet_attrs[] = {
    ENABLED_ATTR,
    SCALED("ray_up", 1.5, "the foot ray starts this far above the foot"),
    SCALED("ray_down", 3.0, "and is this long"),
    SCALED("offset", 0.1, "height of the ankle above the ground hit"),
    SCALED("swing_lift", 0.5, "extra clearance of the swinging foot at mid-swing"),
    {.name = NULL},
};
static const ab_xs_attr skirt_attrs[] = {
    ENABLED_ATTR,
    SCALED("radius", 0.15, "capsule radius of each dynamic bone"),
    SCALED("half_height", 0.3, "half the capsule's cylinder length"),
    {.name = "mass", .type = AB_XS_NUMBER, .def = "1", .lo = 0, .lo_open = true, .hi = 1e6,
     .unit = "kg", .doc = "mass of each body"},
    {.name = "stiffness", .type = AB_XS_NUMBER, .def = "50", .lo = 0, .hi = 1e6, .unit = "N m/rad",
     .doc = "angular spring stiffness on X and Y"},
    {.name = "damping", .type = AB_XS_NUMBER, .def = "5", .lo = 0, .hi = 1e6,
     .doc = "angular spring damping on X and Y"},
    {.name = "x_min", .type = AB_XS_NUMBER, .def = "-0.5", .lo = -3.14159, .hi = 0, .unit = "rad",
     .doc = "swing limit about the bone's X axis"},
    {.name = "x_max", .type = AB_XS_NUMBER, .def = "0.35", .lo = 0, .hi = 3.14159, .unit = "rad",
     .doc = "swing limit about the bone's X axis"},
    {.name = "y_min", .type = AB_XS_NUMBER, .def = "-0.1", .lo = -3.14159, .hi = 0, .unit = "rad",
     .doc = "swing limit about the bone's Y axis"},
    {.name = "y_max", .type = AB_XS_NUMBER, .def = "0.1", .lo = 0, .hi = 3.14159, .unit = "rad",
     .doc = "swing limit about the bone's Y axis"},
    {.name = NULL},
};
static const ab_xs_attr landing_attrs[] = {
    ENABLED_ATTR,
    {.name = "scale", .type = AB_XS_NUMBER, .lo = 0, .lo_open = true, .hi = 1e6,
     .def_doc = "1/75 per reference unit/s, scaled", .doc = "crouch factor per unit/s of fall speed"},
    {.name = "min", .type = AB_XS_NUMBER, .def = "0.2", .lo = 0, .hi = 1,
     .doc = "factors below this give no crouch"},
    {.name = NULL},
};
static const ab_xs_attr smoothing_attrs[] = {
    {.name = "time", .type = AB_XS_NUMBER, .def = "0.12", .lo = 0, .hi = 100, .unit = "s",
     .doc = "time constant of every procedural weight"},
    {.name = NULL},
};
static const ab_xs_attr ik_attrs[] = {
    {.name = "iterations", .type = AB_XS_NUMBER, .def_doc = "the solver's (16)", .lo = 1,
     .hi = 1000, .doc = "FABRIK iteration cap"},
    {.name = "tolerance", .type = AB_XS_NUMBER, .def_doc = "the solver's (1e-3 units)", .lo = 0,
     .lo_open = true, .hi = 1e6, .doc = "FABRIK tolerance in character units"},
    {.name = NULL},
};

static const ab_xs_elem scene_elems[] = {
    {"Scene", NULL, scene_attrs, "root element of a scene file"},
    {"Character", "Scene", character_attrs, "the character and where it starts (required)"},
    {"Static", "Scene", none_attrs, "static collision geometry"},
    {"Plane", "Static", plane_attrs, "an infinite plane"},
    {"Box", "Static", box_attrs, "a box"},
    {"Mesh", "Static", mesh_attrs, "a triangle mesh loaded from a file"},
    {"Script", "Scene", none_attrs, "the movements, run in order"},
    {"Walk", "Script", move_attrs, "walk to a point"},
    {"Run", "Script", move_attrs, "run to a point"},
    {"Turn", "Script", turn_attrs, "turn in place"},
    {"Jump", "Script", jump_attrs, "jump, keeping the horizontal velocity"},
    {"Wait", "Script", wait_attrs, "stand still"},
    {"Play", "Script", play_attrs, "play an action and wait until it ends"},
    {"Stop", "Script", none_attrs, "come to rest"},
    {"Features", "Scene", none_attrs, "procedural features; each is on unless enabled=\"false\""},
    {"Locomotion", "Features", loco_attrs, "walk/run blending by speed"},
    {"Duck", "Features", duck_attrs, "ducking under low ceilings"},
    {"Touch", "Features", touch_attrs, "touching nearby walls with the hands"},
    {"Feet", "Features", feet_attrs, "planting the feet on the ground"},
    {"Skirt", "Features", skirt_attrs, "physics-driven dynamic bones"},
    {"Landing", "Features", landing_attrs, "a crouch on landing whose depth follows the fall"},
    {"Smoothing", "Features", smoothing_attrs, "smoothing of procedural weights"},
    {"IK", "Features", ik_attrs, "FABRIK settings"},
    {NULL, NULL, NULL, NULL},
};
static const ab_xs_schema scene_schema = {"scene.xml", "a bake scene", scene_elems};

const ab_xs_schema *ab_scene_schema(void) { return &scene_schema; }

typedef struct reader {
    const ab_xml_doc *doc;
    ab_arena *a;
    ab_diag *d;
    const char *base;  /* folder relative paths resolve against; NULL = current */
    ab_scene *s;
    /* the feature elements read so far (each may be given once) */
    const ab_xml_elem *feature[16];
    int nfeatures;
} reader;

static bool nomem(reader *r)
{
    return ab_diag_error(r->d, AB_E_NOMEM, r->doc->path, 0, 0, "out of memory reading the scene");
}

/* A position the physics holds: each coordinate within AB_PHYS_MAX_VALUE
 * metres (the physics runs in metres; the message gives it in scene
 * units), else an error at v. */
static bool position_in_range(reader *r, const ab_xs_value *v, ab_v3 p)
{
    double m = AB_PHYS_MAX_VALUE / r->s->unit;
    if (fabs(p.x) <= m && fabs(p.y) <= m && fabs(p.z) <= m)
        return true;
    return ab_diag_error(r->d, AB_E_RANGE, r->doc->path, v->line, v->col,
                         "a position must be within %g of the origin on every axis (%g m, the "
                         "physics' range)",
                         m, AB_PHYS_MAX_VALUE);
}

/* A speed (or the gravity's size) the physics holds: at most
 * AB_PHYS_MAX_VALUE metres per second (squared), else an error at v. */
static bool speed_in_range(reader *r, const ab_xs_value *v, double speed, const char *what,
                           const char *per)
{
    double m = AB_PHYS_MAX_VALUE / r->s->unit;
    if (fabs(speed) <= m)
        return true;
    return ab_diag_error(r->d, AB_E_RANGE, r->doc->path, v->line, v->col,
                         "%s must be at most %g (%g m/%s, the physics' range)", what, m,
                         AB_PHYS_MAX_VALUE, per);
}

/* A feature's lengths (its attributes in SCENE_UNITS) as written: what
 * the physics holds, at most AB_PHYS_MAX_VALUE metres, and a radius at
 * least AB_PHYS_MIN_SIZE (the physics runs in metres; the message gives
 * both in scene units), else an error at the attribute. A skirt's or the
 * touch sphere's radius past them failed as the physics' own error, with
 * no place in the scene. */
static bool lengths_in_range(reader *r, const ab_xs_elem *spec, const ab_xs_value *v)
{
    bool ok = true;
    for (int i = 0; spec->attrs[i].name; i++) {
        const ab_xs_attr *a = &spec->attrs[i];
        if (!a->unit || strcmp(a->unit, SCENE_UNITS) != 0 || !v[i].attr)
            continue;
        bool radius = strcmp(a->name, "radius") == 0;
        double lo = radius ? AB_PHYS_MIN_SIZE / r->s->unit : 0, hi = AB_PHYS_MAX_VALUE / r->s->unit;
        if (v[i].num >= lo && v[i].num <= hi)
            continue;
        if (radius)
            ok = ab_diag_error(r->d, AB_E_RANGE, r->doc->path, v[i].line, v[i].col,
                               "a radius must be within %g..%g (%g..%g m, what the physics "
                               "holds)",
                               lo, hi, AB_PHYS_MIN_SIZE, AB_PHYS_MAX_VALUE);
        else
            ok = ab_diag_error(r->d, AB_E_RANGE, r->doc->path, v[i].line, v[i].col,
                               "%s must be at most %g (%g m, the physics' range)", a->name, hi,
                               AB_PHYS_MAX_VALUE);
    }
    return ok;
}

/* Three numbers separated by white space or commas. */
static bool parse_vec(reader *r, const ab_xs_value *v, ab_v3 *out)
{
    if (!v->text)
        return true;
    double c[3];
    const char *p = v->text;
    for (int i = 0; i < 3; i++) {
        while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r' || (i > 0 && *p == ','))
            p++;
        char tok[64];
        size_t n = 0;
        while (*p && *p != ' ' && *p != '\t' && *p != '\n' && *p != '\r' && *p != ',' &&
               n + 1 < sizeof tok)
            tok[n++] = *p++;
        tok[n] = '\0';
        ab_xs_status st = n ? ab_xs_parse_number(tok, &c[i]) : AB_XS_BAD_SYNTAX;
        if (st != AB_XS_OK)
            return ab_diag_error(r->d, st == AB_XS_OUT_OF_RANGE ? AB_E_RANGE : AB_E_NUMBER,
                                 r->doc->path, v->line, v->col,
                                 "'%s' is not a vector of three numbers", v->text);
    }
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
        p++;
    if (*p)
        return ab_diag_error(r->d, AB_E_SYNTAX, r->doc->path, v->line, v->col,
                             "'%s' has more than three numbers", v->text);
    *out = ab_v3_make(c[0], c[1], c[2]);
    return true;
}

/* Degrees about X, then Y, then Z: R = Rz Ry Rx. */
static ab_quat rotation_xyz(ab_v3 deg)
{
    double a[3] = {deg.z, deg.y, deg.x};
    return ab_euler_to_quat(AB_ORDER_ZYX, a);
}

static const char *resolve(reader *r, const char *rel)
{
    if (!rel || rel[0] == '/' || !r->base || !r->base[0])
        return rel ? ab_arena_strdup(r->a, rel) : NULL;
    size_t n = strlen(r->base) + strlen(rel) + 2;
    char *p = ab_arena_alloc(r->a, n);
    if (p)
        snprintf(p, n, "%s/%s", r->base, rel);
    return p;
}

static const ab_xs_value *get(const ab_xs_elem *spec, const ab_xs_value *v, const char *name)
{
    return ab_xs_get(spec, v, name);
}

static double num_or(const ab_xs_elem *spec, const ab_xs_value *v, const char *name, double def)
{
    const ab_xs_value *x = get(spec, v, name);
    return x && x->text ? x->num : def;
}

static bool read_object(reader *r, const ab_xml_elem *e, const ab_xs_elem *spec,
                        const ab_xs_value *v, ab_scene_object *o, int index)
{
    bool ok = true;
    memset(o, 0, sizeof *o);
    o->line = e->line;
    o->col = e->col;
    o->rotation = ab_quat_identity();
    o->scale = ab_v3_make(1, 1, 1);
    o->friction = num_or(spec, v, "friction", 0.8);
    o->restitution = num_or(spec, v, "restitution", 0.2);
    const ab_xs_value *posv = get(spec, v, "position");
    ok &= parse_vec(r, posv, &o->position) && position_in_range(r, posv, o->position);
    const ab_xs_value *rot = get(spec, v, "rotation");
    if (rot) {
        ab_v3 deg = {0, 0, 0};
        ok &= parse_vec(r, rot, &deg);
        o->rotation = rotation_xyz(deg);
    }
    char label[32];
    if (ab_xml_name_is(e->name, "Plane")) {
        o->kind = AB_SHAPE_PLANE;
        o->normal = r->s->up == 2 ? ab_v3_make(0, 0, 1) : ab_v3_make(0, 1, 0);
        const ab_xs_value *nv = get(spec, v, "normal");
        if (nv->text) {
            ok &= parse_vec(r, nv, &o->normal);
            if (ab_v3_len(o->normal) < 1e-9)
                ok = ab_diag_error(r->d, AB_E_RANGE, r->doc->path, nv->line, nv->col,
                                   "a plane's normal must not be zero");
            o->normal = ab_v3_norm_or(o->normal, ab_v3_make(0, 1, 0));
        }
        snprintf(label, sizeof label, "plane#%d", index);
    } else if (ab_xml_name_is(e->name, "Box")) {
        o->kind = AB_SHAPE_BOX;
        ab_v3 size = {0, 0, 0};
        const ab_xs_value *sv = get(spec, v, "size");
        ok &= parse_vec(r, sv, &size);
        double lo = 2 * AB_PHYS_MIN_SIZE / r->s->unit, hi = 2 * AB_PHYS_MAX_VALUE / r->s->unit;
        if (ok && !(size.x > 0 && size.y > 0 && size.z > 0))
            ok = ab_diag_error(r->d, AB_E_RANGE, r->doc->path, sv->line, sv->col,
                               "a box's size must be positive on every axis");
        else if (ok && !(size.x >= lo && size.y >= lo && size.z >= lo && size.x <= hi &&
                         size.y <= hi && size.z <= hi))
            ok = ab_diag_error(r->d, AB_E_RANGE, r->doc->path, sv->line, sv->col,
                               "a box's size must be within %g..%g on every axis (%g..%g m, "
                               "what the physics holds)",
                               lo, hi, 2 * AB_PHYS_MIN_SIZE, 2 * AB_PHYS_MAX_VALUE);
        o->half_extents = ab_v3_scale(size, 0.5);
        snprintf(label, sizeof label, "box#%d", index);
    } else {
        o->kind = AB_SHAPE_MESH;
        const ab_xs_value *sc = get(spec, v, "scale");
        double one;
        if (sc->attr && ab_xs_parse_number(sc->text, &one) == AB_XS_OK)
            o->scale = ab_v3_make(one, one, one);
        else
            ok &= parse_vec(r, sc, &o->scale);
        if (ok && !(o->scale.x > 0 && o->scale.y > 0 && o->scale.z > 0))
            ok = ab_diag_error(r->d, AB_E_RANGE, r->doc->path, sc->line, sc->col,
                               "a mesh's scale must be positive");
        const ab_xs_value *pv = get(spec, v, "path");
        o->mesh_path = resolve(r, pv->text);
        if (!o->mesh_path)
            return nomem(r);
        const char *slash = strrchr(pv->text, '/');
        snprintf(label, sizeof label, "%s", slash ? slash + 1 : pv->text);
        if (ok) {
            ab_err merr;
            ab_diag_scratch(r->d, &merr);
            ab_model_opts mo = {AB_MODEL_FLATTEN | AB_MODEL_NO_CLIPS};
            ab_model m;
            if (!ab_model_load(o->mesh_path, &mo, r->a, &m, &merr)) {
                if (merr.code == AB_E_IO)
                    return ab_diag_error(r->d, AB_E_IO, r->doc->path, pv->line, pv->col,
                                         "cannot read mesh '%s': %s", o->mesh_path, merr.msg);
                char ctx[96];
                snprintf(ctx, sizeof ctx, "loading the mesh named at %s:%d:%d", r->doc->path,
                         pv->line, pv->col);
                return ab_diag_forward(r->d, &merr, ctx);
            }
            if (m.world.ntris <= 0)
                return ab_diag_error(r->d, AB_E_UNSUPPORTED, r->doc->path, pv->line, pv->col,
                                     "'%s' holds no triangles", pv->text);
            o->nvertices = (int)m.world.nverts;
            o->ntriangles = (int)m.world.ntris;
            o->vertices = ab_arena_array(r->a, (size_t)o->nvertices * 3, sizeof(double));
            o->indices = ab_arena_array(r->a, (size_t)o->ntriangles * 3, sizeof(int));
            if (!o->vertices || !o->indices)
                return nomem(r);
            ab_xform x = {o->position, o->rotation, o->scale};
            for (int i = 0; i < o->nvertices; i++) {
                const float *p = m.world.pos + 3 * (size_t)i;
                ab_v3 w = ab_xform_point(x, ab_v3_make(p[0], p[1], p[2]));
                o->vertices[3 * i] = w.x;
                o->vertices[3 * i + 1] = w.y;
                o->vertices[3 * i + 2] = w.z;
            }
            for (long i = 0; i < 3L * o->ntriangles; i++)
                o->indices[i] = (int)m.world.idx[i];
        }
    }
    const ab_xs_value *nm = get(spec, v, "name");
    o->name = ab_arena_strdup(r->a, nm && nm->text ? nm->text : label);
    if (!o->name)
        return nomem(r);
    return ok;
}

static bool read_step(reader *r, const ab_xml_elem *e, const ab_xs_elem *spec,
                      const ab_xs_value *v, ab_script_step *st)
{
    memset(st, 0, sizeof *st);
    st->line = e->line;
    st->col = e->col;
    bool ok = true;
    if (ab_xml_name_is(e->name, "Walk") || ab_xml_name_is(e->name, "Run")) {
        st->kind = ab_xml_name_is(e->name, "Walk") ? AB_STEP_WALK : AB_STEP_RUN;
        ok &= parse_vec(r, get(spec, v, "to"), &st->target);
        st->speed = num_or(spec, v, "speed", 0);
        ok &= speed_in_range(r, get(spec, v, "speed"), st->speed, "a speed", "s");
    } else if (ab_xml_name_is(e->name, "Turn")) {
        st->kind = AB_STEP_TURN;
        st->heading = num_or(spec, v, "heading", 0) * AB_DEG2RAD;
    } else if (ab_xml_name_is(e->name, "Jump")) {
        st->kind = AB_STEP_JUMP;
        st->speed = num_or(spec, v, "speed", 0);
        ok &= speed_in_range(r, get(spec, v, "speed"), st->speed, "a take-off speed", "s");
    } else if (ab_xml_name_is(e->name, "Wait")) {
        st->kind = AB_STEP_WAIT;
        st->seconds = num_or(spec, v, "seconds", 0);
    } else if (ab_xml_name_is(e->name, "Play")) {
        st->kind = AB_STEP_PLAY;
        st->action = ab_arena_strdup(r->a, get(spec, v, "action")->text);
        if (!st->action)
            return nomem(r);
    } else {
        st->kind = AB_STEP_STOP;
    }
    return ok;
}

/* Feature bits in ab_scene.features_set. */
enum { F_LOCO = 1, F_DUCK = 2, F_TOUCH = 4, F_FEET = 8, F_SKIRT = 16, F_LANDING = 32 };

static void read_feature(const ab_xml_elem *e, const ab_xs_elem *spec, const ab_xs_value *v,
                         ab_scene *s)
{
    ab_bake_features *f = &s->features;
    const ab_xs_value *en = ab_xs_get(spec, v, "enabled");
    bool on = !en || en->flag;
#define NUM(field, attr) f->field = num_or(spec, v, attr, 0)
    if (ab_xml_name_is(e->name, "Locomotion")) {
        s->features_set |= F_LOCO;
        f->locomotion = on;
        NUM(walk_speed, "walk_speed");
        NUM(run_speed, "run_speed");
        NUM(step_time, "step_time");
        NUM(step_time_run, "step_time_run");
    } else if (ab_xml_name_is(e->name, "Duck")) {
        s->features_set |= F_DUCK;
        f->duck = on;
        NUM(duck_ray, "ray");
        NUM(duck_margin, "margin");
        NUM(duck_lookahead, "lookahead");
    } else if (ab_xml_name_is(e->name, "Touch")) {
        s->features_set |= F_TOUCH;
        f->touch = on;
        NUM(touch_radius, "radius");
        NUM(touch_height, "height");
        NUM(touch_side_dot, "side_dot");
        NUM(touch_blend_time, "blend_time");
    } else if (ab_xml_name_is(e->name, "Feet")) {
        s->features_set |= F_FEET;
        f->feet = on;
        NUM(foot_ray_up, "ray_up");
        NUM(foot_ray_down, "ray_down");
        NUM(foot_offset, "offset");
        NUM(foot_swing_lift, "swing_lift");
    } else if (ab_xml_name_is(e->name, "Skirt")) {
        s->features_set |= F_SKIRT;
        f->skirt = on;
        NUM(skirt_radius, "radius");
        NUM(skirt_half_height, "half_height");
        NUM(skirt_mass, "mass");
        NUM(skirt_stiffness, "stiffness");
        NUM(skirt_damping, "damping");
        NUM(skirt_x_min, "x_min");
        NUM(skirt_x_max, "x_max");
        NUM(skirt_y_min, "y_min");
        NUM(skirt_y_max, "y_max");
    } else if (ab_xml_name_is(e->name, "Landing")) {
        s->features_set |= F_LANDING;
        f->landing = on;
        NUM(landing_scale, "scale");
        NUM(landing_min, "min");
    } else if (ab_xml_name_is(e->name, "Smoothing")) {
        NUM(smooth_time, "time");
    } else if (ab_xml_name_is(e->name, "IK")) {
        f->ik_iterations = (int)num_or(spec, v, "iterations", 0);
        NUM(ik_tolerance, "tolerance");
    }
#undef NUM
}

/* Reads the children of a container element (Static, Script, Features). */
static bool read_children(reader *r, const ab_xml_elem *parent, const ab_xs_elem *pspec)
{
    bool ok = true;
    ab_scene *s = r->s;
    for (int i = 0; i < parent->nchildren; i++) {
        const ab_xml_elem *e = &parent->children[i];
        const ab_xs_elem *spec = ab_xs_child(&scene_schema, pspec, e->name);
        if (!spec) {
            ok = ab_xs_unknown_child(r->doc, &scene_schema, pspec, e, r->d);
            continue;
        }
        ab_xs_value v[AB_XS_MAX_ATTRS];
        if (!ab_xs_read(r->doc, e, spec, v, r->d)) {
            ok = false;
            continue;
        }
        if (e->nchildren > 0) {
            ok = ab_xs_unknown_child(r->doc, &scene_schema, spec, &e->children[0], r->d);
            continue;
        }
        if (ab_xml_name_is(pspec->name, "Static")) {
            ok &= read_object(r, e, spec, v, &s->objects[s->nobjects], s->nobjects), s->nobjects++;
        } else if (ab_xml_name_is(pspec->name, "Script")) {
            ok &= read_step(r, e, spec, v, &s->steps[s->nsteps]), s->nsteps++;
        } else {
            /* a feature given twice is a slip, not a setting the last wins */
            const ab_xml_elem *first = NULL;
            for (int k = 0; k < r->nfeatures && !first; k++)
                if (ab_xml_name_is(r->feature[k]->name, e->name))
                    first = r->feature[k];
            if (first) {
                ok = ab_diag_error(r->d, AB_E_DUPLICATE, r->doc->path, e->line, e->col,
                                   "<%s> is given twice (first at %d:%d)", e->name, first->line,
                                   first->col);
                continue;
            }
            if (r->nfeatures < (int)(sizeof r->feature / sizeof r->feature[0]))
                r->feature[r->nfeatures++] = e;
            read_feature(e, spec, v, s);
            ok &= lengths_in_range(r, spec, v);
        }
    }
    return ok;
}

static bool read_root(reader *r)
{
    const ab_xml_elem *root = r->doc->root;
    const ab_xs_elem *rspec = ab_xs_root(&scene_schema);
    ab_scene *s = r->s;
    if (!ab_xml_name_is(root->name, rspec->name))
        return ab_diag_error(r->d, AB_E_UNKNOWN, r->doc->path, root->line, root->col,
                             "expected <%s> as the root element, found <%s>", rspec->name,
                             root->name);
    ab_xs_value v[AB_XS_MAX_ATTRS];
    bool ok = ab_xs_read(r->doc, root, rspec, v, r->d);
    s->unit = num_or(rspec, v, "unit", 1);
    /* ab_xs_read reported a unit out of its range; the lengths that follow
     * are checked in metres, so they take 1 rather than an error each */
    if (!(s->unit > 0 && s->unit <= 1e9))
        s->unit = 1;
    const ab_xs_value *up = get(rspec, v, "up");
    s->up = up && up->text && up->choice == 1 ? 2 : 1;
    double g = 9.8 / s->unit;
    s->gravity = s->up == 2 ? ab_v3_make(0, 0, -g) : ab_v3_make(0, -g, 0);
    const ab_xs_value *gv = get(rspec, v, "gravity");
    ok &= parse_vec(r, gv, &s->gravity) &&
          speed_in_range(r, gv, ab_v3_len(s->gravity), "the gravity's size", "s^2");
    const ab_xs_value *rate = get(rspec, v, "step_rate");
    s->step_rate = 60;
    /* Out of range is reported by ab_xs_read (and must not reach the cast). */
    if (rate->attr && rate->num >= 1 && rate->num <= 10000) {
        if (rate->num != floor(rate->num))
            ok = ab_diag_error(r->d, AB_E_RANGE, r->doc->path, rate->line, rate->col,
                               "step_rate must be a whole number of steps per second");
        s->step_rate = (long)rate->num;
    }
    s->character = "";
    s->character_scale = 1;
    s->character_up = 1;

    /* Count first so the arrays are allocated once. */
    int nobj = 0, nsteps = 0, ncharacter = 0, nscripts = 0;
    for (int i = 0; i < root->nchildren; i++) {
        const ab_xml_elem *c = &root->children[i];
        if (ab_xml_name_is(c->name, "Static"))
            nobj += c->nchildren;
        else if (ab_xml_name_is(c->name, "Script"))
            nsteps += c->nchildren;
    }
    s->objects = ab_arena_array(r->a, (size_t)nobj + 1, sizeof *s->objects);
    s->steps = ab_arena_array(r->a, (size_t)nsteps + 1, sizeof *s->steps);
    if (!s->objects || !s->steps)
        return nomem(r);

    for (int i = 0; i < root->nchildren; i++) {
        const ab_xml_elem *e = &root->children[i];
        const ab_xs_elem *spec = ab_xs_child(&scene_schema, rspec, e->name);
        if (!spec) {
            ok = ab_xs_unknown_child(r->doc, &scene_schema, rspec, e, r->d);
            continue;
        }
        /* counted whatever its attributes, so that one with an error is
         * not reported missing */
        bool is_character = ab_xml_name_is(e->name, "Character");
        if (is_character && ncharacter++)
            ok = ab_diag_error(r->d, AB_E_DUPLICATE, r->doc->path, e->line, e->col,
                               "a scene has one <Character>");
        if (ab_xml_name_is(e->name, "Script") && nscripts++)
            ok = ab_diag_error(r->d, AB_E_DUPLICATE, r->doc->path, e->line, e->col,
                               "a scene has one <Script> (its steps run in order)");
        int errors_before = r->d->errors;
        ab_xs_value cv[AB_XS_MAX_ATTRS];
        if (!ab_xs_read(r->doc, e, spec, cv, r->d)) {
            ok = false;
            continue;
        }
        if (is_character) {
            const ab_xs_value *cfg = get(spec, cv, "config");
            s->character = cfg->text && cfg->text[0] ? resolve(r, cfg->text) : "";
            const ab_xs_value *mdl = get(spec, cv, "model");
            s->model = mdl->text ? resolve(r, mdl->text) : NULL;
            if (cfg->attr) {
                s->character_line = cfg->line;
                s->character_col = cfg->col;
            }
            if (mdl->attr) {
                s->model_line = mdl->line;
                s->model_col = mdl->col;
            }
            if (!s->character || (mdl->text && !s->model))
                return nomem(r);
            s->character_scale = num_or(spec, cv, "scale", 1);
            const ab_xs_value *scv = get(spec, cv, "scale");
            s->scale_line = scv->attr ? scv->line : e->line;
            s->scale_col = scv->attr ? scv->col : e->col;
            const ab_xs_value *cup = get(spec, cv, "up");
            s->character_up = cup->text && cup->choice == 1 ? 2 : 1;
            const ab_xs_value *spos = get(spec, cv, "position");
            ok &= parse_vec(r, spos, &s->start) && position_in_range(r, spos, s->start);
            s->start_line = spos->attr ? spos->line : e->line;
            s->start_col = spos->attr ? spos->col : e->col;
            s->start_heading = num_or(spec, cv, "heading", 0) * AB_DEG2RAD;
            if (e->nchildren > 0)
                ok = ab_xs_unknown_child(r->doc, &scene_schema, spec, &e->children[0], r->d);
            /* one with an error defines nothing, as in the character files */
            s->character_unknown = r->d->errors != errors_before;
        } else {
            ok &= read_children(r, e, spec);
        }
    }
    if (ncharacter == 0)
        ok = ab_diag_error(r->d, AB_E_SYNTAX, r->doc->path, root->line, root->col,
                           "the scene has no <Character>");
    /* with several, the scene names no one character */
    if (ncharacter != 1)
        s->character_unknown = true;
    /* Features the file does not mention are on, with their defaults. */
    ab_bake_features *f = &s->features;
    if (!(s->features_set & F_LOCO))
        f->locomotion = true;
    if (!(s->features_set & F_DUCK))
        f->duck = true;
    if (!(s->features_set & F_TOUCH))
        f->touch = true;
    if (!(s->features_set & F_FEET))
        f->feet = true;
    if (!(s->features_set & F_SKIRT))
        f->skirt = true;
    if (!(s->features_set & F_LANDING))
        f->landing = true;
    return ok;
}

/* Before anything is read, the scene names no character. */
static void scene_clear(ab_scene *s)
{
    memset(s, 0, sizeof *s);
    s->character_unknown = true;
}

bool ab_scene_read(const char *bytes, size_t len, const char *path, const char *base_dir,
                   ab_arena *a, ab_scene *out, ab_diag *d)
{
    scene_clear(out);
    ab_xml_doc doc;
    ab_err xerr;
    memset(&xerr, 0, sizeof xerr);
    if (!ab_xml_parse(bytes, len, path, NULL, a, &doc, &xerr))
        return ab_diag_forward(d, &xerr, NULL);
    out->path = ab_arena_strdup(a, path ? path : "");
    if (!out->path)
        return ab_diag_error(d, AB_E_NOMEM, path, 0, 0, "out of memory reading the scene");
    reader r = {&doc, a, d, base_dir, out, {NULL}, 0};
    int before = d->errors;
    bool ok = read_root(&r);
    return ok && d->errors == before;
}

bool ab_scene_read_file(const char *path, ab_arena *a, ab_scene *out, ab_diag *d)
{
    scene_clear(out);
    if (!path) {
        const struct ab_embedded_file *f = ab_embedded_find(DEFAULT_SCENE);
        if (!f)
            return ab_diag_error(d, AB_E_IO, DEFAULT_SCENE, 0, 0,
                                 "the default scene is not built into this binary");
        return ab_scene_read((const char *)f->data, f->size, DEFAULT_SCENE, NULL, a, out, d);
    }
    char *bytes;
    size_t len;
    ab_err ferr;
    memset(&ferr, 0, sizeof ferr);
    if (!ab_file_read(path, AB_XML_DEFAULT_MAX_BYTES, &bytes, &len, &ferr))
        return ab_diag_forward(d, &ferr, NULL);
    /* Relative paths in the file are relative to its folder. */
    char base[1024] = "";
    const char *slash = strrchr(path, '/');
    if (slash && (size_t)(slash - path) < sizeof base) {
        memcpy(base, path, (size_t)(slash - path));
        base[slash - path] = '\0';
        if (!base[0])
            strcpy(base, "/");
    }
    bool ok = ab_scene_read(bytes, len, path, base[0] ? base : NULL, a, out, d);
    ab_mem_free(bytes);
    return ok;
}
