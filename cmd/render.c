/* anim-bake render: draw a character posed by a BVH, offscreen, to PNG and
 * EXR frames. Everything that can be checked is checked before the first
 * file is written; a failure later removes the frames this run wrote. */
#include <errno.h>
#include <getopt.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cmd/cli.h"
#include "cmd/commands.h"
#include "config/bakechar.h"
#include "config/config.h"
#include "config/scenefile.h"
#include "core/bvh.h"
#include "core/model.h"
#include "render/camera.h"
#include "render/deferred.h"
#include "render/figure.h"
#include "render/follow.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: anim-bake render MOTION.bvh [--model FILE] [--config DIR] [--scene FILE] [--bones]\n"
            "         [--frames SEL] [--size WxH] [--camera follow|orbit|fixed:X,Y,Z:TX,TY,TZ]\n"
            "         [--fov DEG] [--effects all|none|LIST] [--exposure E]\n"
            "         [--png PATTERN] [--exr PATTERN] [--aov LIST] [--up y|z] [-q]\n"
            "\n"
            "Renders the motion offscreen (OSMesa, deferred shading) to 8-bit sRGB PNG\n"
            "and/or half-float HDR EXR frames. PATTERN holds one %%d (e.g. out/%%04d.png),\n"
            "replaced by the source frame index; '-' writes a single frame to standard\n"
            "output. At least one of --png and --exr is needed.\n"
            "\n"
            "  --model FILE    a rigged model (FBX, glTF, Collada, .X) posed by the motion\n"
            "  --config DIR    a character folder: its model and bone aliases\n"
            "  --scene FILE    a bake scene: its planes, boxes and meshes, and its character\n"
            "  --bones         draw the skeleton even for the default character\n"
            "  --frames SEL    frames to render, e.g. 0:300:10, mid, last (default all)\n"
            "  --size WxH      image size, 1..%d each (default 640x480)\n"
            "  --camera MODE   follow (default), orbit, or fixed:eye:target in the\n"
            "                  motion's own axes and units\n"
            "  --fov DEG       vertical field of view, %g..%g (default %g)\n"
            "  --effects LIST  all (default), none, or shadows,ssao,bloom,motion-blur,god-rays\n"
            "  --exposure E    linear exposure before tonemapping, 1e-6..1e6 (default 1)\n"
            "  --aov LIST      extra EXR channels: depth,normal,velocity\n"
            "  --up y|z        the bare motion's up axis (default y)\n"
            "  -q, --quiet     no warnings or progress\n"
            "  -h, --help      this help\n",
            AB_RENDER_MAX_SIDE, AB_CAMERA_FOV_MIN, AB_CAMERA_FOV_MAX, AB_CAMERA_FOV_DEFAULT);
}

#define CMD "render"

/* An output name pattern: text with at most one %d conversion (flags 0,
 * width up to 3 digits) and %% for a percent sign. */
typedef struct {
    const char *pat;
    bool has_d;
} pattern;

static bool pattern_check(const char *s, pattern *p)
{
    p->pat = s;
    p->has_d = false;
    if (!*s)
        return false;
    for (const char *c = s; *c; c++) {
        if (*c != '%')
            continue;
        c++;
        if (*c == '%')
            continue;
        while (*c == '0')
            c++;
        int digits = 0;
        while (*c >= '0' && *c <= '9') {
            c++;
            digits++;
        }
        if (digits > 3 || *c != 'd' || p->has_d)
            return false;
        p->has_d = true;
    }
    return true;
}

/* Longest output name a pattern may give, bytes (a width of 999 digits
 * fits with room for the folders). */
#define NAME_MAX_BYTES 4096

/* The name of frame `frame`; false (LIMIT) past `size` bytes. */
static bool pattern_format(const pattern *p, long frame, char *out, size_t size, ab_err *err)
{
    size_t n = 0;
    for (const char *c = p->pat; *c; c++) {
        char piece[1024]; /* a number of up to 999 digits */
        int len;
        if (*c != '%') {
            piece[0] = *c;
            len = 1;
        } else if (c[1] == '%') {
            piece[0] = '%';
            len = 1;
            c++;
        } else {
            const char *start = c;
            c++;
            while (*c != 'd')
                c++;
            char spec[16];
            snprintf(spec, sizeof spec, "%.*sld", (int)(c - start), start);
            len = snprintf(piece, sizeof piece, spec, frame);
        }
        if (len < 0 || (size_t)len >= sizeof piece || n + (size_t)len >= size)
            return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0,
                              "the output name '%s' gives more than %zu bytes", p->pat, size - 1);
        memcpy(out + n, piece, (size_t)len);
        n += (size_t)len;
    }
    out[n] = '\0';
    return true;
}

/* Whether two patterns name the same files (each frame's PNG would be
 * overwritten by its EXR): the same name for frame 0, as the names of a
 * pattern differ only in the number. */
static bool same_names(const pattern *a, const pattern *b)
{
    char na[NAME_MAX_BYTES], nb[NAME_MAX_BYTES];
    ab_err e;
    ab_err_clear(&e);
    return strcmp(a->pat, "-") != 0 && pattern_format(a, 0, na, sizeof na, &e) &&
           pattern_format(b, 0, nb, sizeof nb, &e) && strcmp(na, nb) == 0;
}

/* Creates the folders above `path` that do not exist yet. */
static bool make_parents(const char *path, ab_err *err)
{
    char buf[NAME_MAX_BYTES];
    if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf)
        return ab_err_set(err, AB_E_LIMIT, path, 0, 0, "output path too long");
    char *slash = strrchr(buf, '/');
    if (!slash || slash == buf)
        return true;
    *slash = '\0';
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST)
            return ab_err_set(err, AB_E_IO, buf, 0, 0, "cannot create folder: %s", strerror(errno));
        *p = '/';
    }
    if (mkdir(buf, 0777) != 0 && errno != EEXIST)
        return ab_err_set(err, AB_E_IO, buf, 0, 0, "cannot create folder: %s", strerror(errno));
    return true;
}

/* The run's files, written and synced under temporary names; they go in
 * place together once every frame is written, so that a failed run
 * changes no file at all (written_drop). */
typedef struct {
    ab_out **out;
    long n, cap;
    long placed; /* when putting them in place failed: how many went before */
} written;

/* A new output for path, kept in w. */
static ab_out *written_open(written *w, const char *path, ab_err *err)
{
    if (w->n == w->cap) {
        long nc = w->cap ? w->cap * 2 : 64;
        ab_out **np = ab_mem_realloc(w->out, (size_t)nc * sizeof *np);
        if (!np) {
            ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
            return NULL;
        }
        w->out = np;
        w->cap = nc;
    }
    ab_out *o = ab_mem_alloc(sizeof *o);
    if (!o) {
        ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
        return NULL;
    }
    if (!ab_out_open(o, path, err)) {
        ab_mem_free(o);
        return NULL;
    }
    w->out[w->n++] = o;
    return o;
}

static bool written_place(written *w, ab_err *err)
{
    for (long i = 0; i < w->n; i++) {
        if (!ab_out_commit(w->out[i], err)) {
            w->placed = i;
            return false;
        }
    }
    return true;
}

/* Drops what was not put in place, and frees the list. */
static void written_drop(written *w)
{
    for (long i = 0; i < w->n; i++) {
        ab_out_abort(w->out[i]);
        ab_mem_free(w->out[i]);
    }
    ab_mem_free(w->out);
    w->out = NULL;
    w->n = w->cap = 0;
}

static bool write_png(const char *path, const ab_image8 *im, written *w, ab_err *err)
{
    ab_out *o = written_open(w, path, err);
    return o && ab_png_write(o, im, err) && ab_out_finish(o, err);
}

static bool write_exr(const char *path, const ab_image *im, written *w, ab_err *err)
{
    ab_out *o = written_open(w, path, err);
    return o && ab_exr_write(o, im, err) && ab_out_finish(o, err);
}

static bool parse_size(const char *s, int *w, int *h)
{
    const char *x = strchr(s, 'x');
    if (!x)
        return false;
    char a[32];
    size_t la = (size_t)(x - s);
    if (la == 0 || la >= sizeof a)
        return false;
    memcpy(a, s, la);
    a[la] = '\0';
    long lw, lh;
    if (!ab_cli_long(a, 1, 1L << 30, &lw) || !ab_cli_long(x + 1, 1, 1L << 30, &lh))
        return false;
    *w = (int)lw;
    *h = (int)lh;
    return true;
}

typedef struct {
    const char *motion, *model;
    const char *frames;
    int width, height;
    ab_camera_spec cam;
    ab_render_settings rs;
    unsigned aovs;
    pattern png, exr;
    bool want_png, want_exr, bones, up_given;
    ab_axes up;
    const char *config, *scene;
} options;

static const float COL_BOX[4] = {0.62f, 0.56f, 0.48f, 0.0f};
static const float COL_SCENE_MESH[4] = {0.58f, 0.58f, 0.60f, 0.0f};
static const float COL_GROUND[4] = {0.42f, 0.42f, 0.40f, 1.0f};

/* Scene space -> the motion's space (the character's axes and units, as
 * `anim-bake bake` writes by default) -> the figure's world. */
typedef struct {
    const ab_scene *sc;
    const ab_figure *fig;
    ab_axes to_char;
    double inv_scale;
} scene_map;

static ab_v3 scene_point(const scene_map *m, ab_v3 q)
{
    ab_v3 p = ab_v3_scale(ab_axes_vec(m->to_char, q), m->inv_scale);
    return ab_figure_motion_point(m->fig, p);
}

static ab_v3 scene_dir(const scene_map *m, ab_v3 d)
{
    return ab_v3_norm_or(ab_figure_motion_dir(m->fig, ab_axes_vec(m->to_char, d)),
                         ab_v3_make(0, 1, 0));
}

/* A flat triangle of scene geometry, already in world space. */
static bool flat_tri(ab_mesh *g, ab_v3 a, ab_v3 b, ab_v3 c, const float col[4], ab_err *err)
{
    ab_v3 n = ab_v3_norm_or(ab_v3_cross(ab_v3_sub(b, a), ab_v3_sub(c, a)), ab_v3_make(0, 1, 0));
    ab_v3 p[3] = {a, b, c};
    uint32_t base = (uint32_t)g->nv;
    for (int k = 0; k < 3; k++) {
        ab_vertex v;
        memset(&v, 0, sizeof v);
        v.pos[0] = (float)p[k].x;
        v.pos[1] = (float)p[k].y;
        v.pos[2] = (float)p[k].z;
        v.nrm[0] = (float)n.x;
        v.nrm[1] = (float)n.y;
        v.nrm[2] = (float)n.z;
        memcpy(v.color, col, sizeof v.color);
        v.weight[0] = 1.0f;
        if (!ab_mesh_vertex(g, &v, err))
            return false;
    }
    return ab_mesh_tri(g, base, base + 1, base + 2, err);
}

/* The scene's planes, boxes and meshes as one static mesh (world space).
 * Planes become squares `half` across around the point of the plane
 * nearest the middle of the motion. Returns the number of planes. */
static bool scene_geometry(const scene_map *m, ab_v3 mid, double half, ab_mesh *g, int *planes,
                           ab_err *err)
{
    *planes = 0;
    for (int i = 0; i < m->sc->nobjects; i++) {
        const ab_scene_object *o = &m->sc->objects[i];
        if (o->kind == AB_SHAPE_PLANE) {
            ab_v3 n = scene_dir(m, o->normal), c = scene_point(m, o->position);
            ab_v3 q = ab_v3_sub(mid, ab_v3_scale(n, ab_v3_dot(ab_v3_sub(mid, c), n)));
            ab_v3 u = ab_v3_any_perp(n), w = ab_v3_cross(n, u);
            ab_v3 k[4];
            for (int s = 0; s < 4; s++)
                k[s] = ab_v3_add(q, ab_v3_add(ab_v3_scale(u, (s == 1 || s == 2) ? half : -half),
                                              ab_v3_scale(w, s >= 2 ? half : -half)));
            if (!flat_tri(g, k[0], k[1], k[2], COL_GROUND, err) ||
                !flat_tri(g, k[0], k[2], k[3], COL_GROUND, err))
                return false;
            ++*planes;
        } else if (o->kind == AB_SHAPE_BOX) {
            /* Eight corners through the mapping, six faces of two triangles. */
            ab_v3 cn[8];
            for (int c = 0; c < 8; c++) {
                ab_v3 l = ab_v3_make((c & 1) ? o->half_extents.x : -o->half_extents.x,
                                     (c & 2) ? o->half_extents.y : -o->half_extents.y,
                                     (c & 4) ? o->half_extents.z : -o->half_extents.z);
                cn[c] = scene_point(m, ab_v3_add(o->position, ab_quat_rotate(o->rotation, l)));
            }
            static const int face[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
            for (int f = 0; f < 6; f++)
                if (!flat_tri(g, cn[face[f][0]], cn[face[f][1]], cn[face[f][2]], COL_BOX, err) ||
                    !flat_tri(g, cn[face[f][0]], cn[face[f][2]], cn[face[f][3]], COL_BOX, err))
                    return false;
        } else {
            for (int t = 0; t < o->ntriangles; t++) {
                ab_v3 v[3];
                for (int k = 0; k < 3; k++) {
                    int vi = o->indices[t * 3 + k];
                    if (vi < 0 || vi >= o->nvertices)
                        return ab_err_set(err, AB_E_RANGE, o->mesh_path, 0, 0,
                                          "scene mesh '%s' has a bad triangle", o->name);
                    const double *q = o->vertices + (size_t)vi * 3;
                    v[k] = scene_point(m, ab_v3_make(q[0], q[1], q[2]));
                }
                if (!flat_tri(g, v[0], v[1], v[2], COL_SCENE_MESH, err))
                    return false;
            }
        }
    }
    return true;
}

/* Everything between reading the inputs and the last frame. */
/* A model the scene names that cannot be opened is the scene's error, at the
 * attribute, as the character loader reports one. */
static void at_scene_attribute(ab_err *err, const ab_char_where *at)
{
    if (!at->path || err->code != AB_E_IO)
        return;
    char msg[AB_ERR_MSG_MAX];
    snprintf(msg, sizeof msg, "model %.200s: %.300s", err->path, err->msg);
    snprintf(err->path, sizeof err->path, "%s", at->path);
    err->line = at->line;
    err->col = at->col;
    memcpy(err->msg, msg, sizeof msg);
}

static int render(const options *op, ab_err *err)
{
    ab_arena arena;
    ab_arena_init(&arena);
    ab_clip clip;
    ab_model model;
    ab_figure fig;
    memset(&fig, 0, sizeof fig);
    ab_frames frames = {NULL, 0};
    ab_renderer *r = NULL;
    ab_mesh ground;
    memset(&ground, 0, sizeof ground);
    float *mats = NULL, *prev = NULL;
    ab_camera_shot *shots = NULL; /* the follow or orbit camera's path */
    written w = {NULL, 0, 0, 0};
    ab_image8 ldr;
    ab_image hdr;
    memset(&ldr, 0, sizeof ldr);
    memset(&hdr, 0, sizeof hdr);
    int rc = AB_EXIT_FAIL;
    int printed = 0; /* errors of the motion, scene and character, printed as found */

    /* A bad motion (or frame selection) is reported, and the scene and the
     * character are still read, so one run reports the errors of all. */
    bool motion_ok = ab_bvh_read_file(op->motion, &arena, &clip, err);
    if (motion_ok && !ab_frames_resolve(op->frames, clip.frames, &frames, err)) {
        /* a selection outside the motion is the motion file's error, as
         * convert and ik report it */
        if (!err->path[0])
            snprintf(err->path, sizeof err->path, "%s", op->motion);
        motion_ok = false;
    }
    if (!motion_ok) {
        ab_cli_print_counted(&printed, err);
    } else if (frames.count > 1 &&
               ((op->want_png && !op->png.has_d) || (op->want_exr && !op->exr.has_d))) {
        rc = ab_cli_usage_error(CMD, "%ld frames selected: the output name needs a %%d",
                                frames.count);
        goto done;
    }
    /* The scene, then the character (the scene may name one), then the
     * figure: a model (--model, the character's, the scene's), else the
     * default character's body, else the bones. Every error of the scene
     * and the character is printed as it is found; the character is checked
     * even when the rest of the scene has errors, unless it is not known. */
    ab_scene scene;
    ab_diag diag = {err, ab_cli_print_counted, &printed, 0};
    bool scene_ok = !op->scene || ab_scene_read_file(op->scene, &arena, &scene, &diag);
    bool scene_names = op->scene && !scene.character_unknown;
    ab_axes up = op->up;
    if (op->scene) {
        if (op->up_given)
            ab_warn(err, NULL, 0, 0, "--up is ignored with --scene: the character's up axis is "
                                     "the scene's <Character up>");
        up = scene.character_up == 2 ? AB_AXES_Z2Y : AB_AXES_KEEP;
    }
    const char *model_path = op->model;
    const char *char_dir = op->config;
    /* What the scene names is located there when it is missing. */
    ab_char_where model_at = {NULL, 0, 0}, dir_at = {NULL, 0, 0};
    if (scene_names && !model_path && !char_dir && scene.model && scene.model[0]) {
        model_path = scene.model;
        model_at = (ab_char_where){scene.path, scene.model_line, scene.model_col};
    }
    if (scene_names && !char_dir && scene.character && scene.character[0]) {
        char_dir = scene.character;
        dir_at = (ab_char_where){scene.path, scene.character_line, scene.character_col};
    }
    ab_character ch;
    memset(&ch, 0, sizeof ch);
    ab_figure_alias *aliases = NULL;
    int naliases = 0;
    if (op->scene && (scene_names || op->config)) {
        /* The checks of a bake, through its own loader: the character (the
         * embedded default when the scene names none), an action for every
         * <Play>, the limits, the model. --model goes with a character
         * folder; without one it is only drawn. */
        ab_baked_char baked;
        const char *char_model = char_dir ? op->model : NULL;
        if (!ab_bake_character_load_with(&scene, op->config, char_model, &arena, &baked, &diag))
            goto done;
        ch = baked.ch;
    } else if (char_dir) {
        ab_char_opts co;
        memset(&co, 0, sizeof co);
        co.model = model_path;
        co.dir_at = dir_at;
        co.model_at = model_at;
        co.on_error = ab_cli_print_counted;
        co.user = &printed;
        if (!ab_character_load(char_dir, &co, &arena, &ch, err))
            goto done;
    }
    if (char_dir) {
        naliases = ch.bones.nbones;
        aliases = ab_arena_array(&arena, (size_t)naliases + 1, sizeof *aliases);
        if (!aliases) {
            ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory");
            goto done;
        }
        for (int i = 0; i < naliases; i++) {
            aliases[i].bone = ch.bones.bones[i].bone;
            aliases[i].alias = ch.bones.bones[i].alias;
        }
    }
    if (!scene_ok || !motion_ok)
        goto done;
    /* The character loader reads its model for the skeleton only: load the
     * meshes here. */
    if (!model_path && char_dir && ch.model_path)
        model_path = ch.model_path;
    const ab_model *mdl = NULL;
    if (model_path) {
        if (!ab_model_load(model_path, NULL, &arena, &model, err)) {
            at_scene_attribute(err, &model_at);
            goto done;
        }
        mdl = &model;
    }
    bool ok;
    if (mdl) {
        if (op->up_given && !op->scene)
            ab_warn(err, NULL, 0, 0, "--up is ignored with a model: the model brings its axes");
        ok = ab_figure_model(&fig, &clip, mdl, aliases, naliases, &arena, err);
        if (!ok)
            ab_err_context(err, "fitting %s to the model", op->motion);
    } else if (!op->bones && ab_figure_is_default(&clip)) {
        ok = ab_figure_body(&fig, &clip, up, &arena, err);
    } else {
        ok = ab_figure_bones(&fig, &clip, up, &arena, err);
    }
    if (!ok)
        goto done;
    /* Past this a motion's doubles are too coarse to draw, and one scaled
     * this large squares lengths (lighting, normals) past the GPU's 32-bit
     * floats: the picture would come out empty or black. */
    double reach = 0;
    for (int k = 0; k < 3; k++)
        reach = fmax(reach, fmax(fabs((&fig.clip_min.x)[k]), fabs((&fig.clip_max.x)[k])));
    if (!(reach <= AB_RENDER_MAX_COORD)) {
        ab_err_set(err, AB_E_RANGE, op->motion, 0, 0,
                   "the motion reaches %g units from the origin, past the %g that 32-bit "
                   "rendering holds (scale it down: anim-bake convert --scale)",
                   reach, AB_RENDER_MAX_COORD);
        goto done;
    }

    /* From here on every position is relative to a local origin near the
     * motion (the scene's too, through ab_figure_motion_point), so that the
     * GPU's floats draw a motion kilometres out as they draw it at home. */
    ab_figure_set_origin(&fig, ab_figure_local_origin(&fig));

    /* Ground: 30 figure heights around the whole motion, unless the scene
     * has planes of its own. */
    double H = fig.height;
    ab_v3 cmid = ab_v3_scale(ab_v3_add(fig.clip_min, fig.clip_max), 0.5);
    double half = 30.0 * H + 0.5 * ab_v3_dist(fig.clip_min, fig.clip_max);
    int planes = 0;
    if (op->scene) {
        ab_axes to_char = AB_AXES_KEEP;
        if (scene.up == 2 && scene.character_up != 2)
            to_char = AB_AXES_Z2Y;
        else if (scene.up != 2 && scene.character_up == 2)
            to_char = AB_AXES_Y2Z;
        double cs = scene.character_scale > 0 ? scene.character_scale : 1.0;
        scene_map sm = {&scene, &fig, to_char, 1.0 / cs};
        if (!scene_geometry(&sm, cmid, half, &ground, &planes, err)) {
            ab_err_context(err, "building the scene %s", op->scene);
            goto done;
        }
    }
    if (!planes && !ab_mesh_add_ground(&ground, cmid.x, cmid.z, fig.ground, half, COL_GROUND, err))
        goto done;

    r = ab_renderer_create(&op->rs, err);
    if (!r)
        goto done;
    int gmesh = ab_renderer_add_mesh(r, &ground, err);
    int fmesh = gmesh >= 0 ? ab_renderer_add_mesh(r, &fig.mesh, err) : -1;
    if (fmesh < 0)
        goto done;
    size_t nm = (size_t)(1 + fig.nmats);
    mats = ab_mem_alloc(nm * 16 * sizeof(float));
    prev = ab_mem_alloc(nm * 16 * sizeof(float));
    if (!mats || !prev) {
        ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for joint matrices");
        goto done;
    }
    memset(mats, 0, 16 * sizeof(float));
    memset(prev, 0, 16 * sizeof(float));
    /* Scene objects cast shadows; the plain ground does not need to. */
    ab_draw draws[2] = {{gmesh, 0, op->scene != NULL}, {fmesh, 0, true}};
    ab_camera_spec cam = op->cam;
    if (cam.mode == AB_CAM_FIXED) { /* given in the motion's own space */
        cam.eye = ab_figure_motion_point(&fig, cam.eye);
        cam.target = ab_figure_motion_point(&fig, cam.target);
    }
    /* The follow and orbit cameras are planned over the whole clip, against
     * the scene. */
    if (!ab_camera_plan(&fig, &ground, &cam, op->width, op->height, &shots, err))
        goto done;

    /* The sun keeps its place relative to the figure's front. */
    ab_lighting light = ab_lighting_default();
    double face = atan2(fig.facing.x, fig.facing.z);
    light.sun_dir = ab_quat_rotate(ab_quat_axis_angle(ab_v3_make(0, 1, 0), face), light.sun_dir);

    /* Output folders, once everything has been checked. */
    char path[NAME_MAX_BYTES];
    for (int k = 0; k < 2; k++) {
        bool want = k == 0 ? op->want_png : op->want_exr;
        const pattern *pt = k == 0 ? &op->png : &op->exr;
        if (want && strcmp(pt->pat, "-") != 0 &&
            (!pattern_format(pt, frames.index[0], path, sizeof path, err) ||
             !make_parents(path, err)))
            goto fail;
    }

    for (long i = 0; i < frames.count; i++) {
        long f = frames.index[i];
        ab_v3 root;
        ab_figure_pose(&fig, f > 0 ? f - 1 : 0, prev, NULL);
        ab_figure_pose(&fig, f, mats, &root);
        ab_camera_subject sub = {fig.clip_min, fig.clip_max, H, fig.facing, fig.ground, f,
                                 clip.frames,  shots ? &shots[f] : NULL};
        ab_camera_subject psub = sub;
        psub.frame = f > 0 ? f - 1 : 0;
        psub.shot = shots ? &shots[psub.frame] : NULL;
        ab_frame fr;
        memset(&fr, 0, sizeof fr);
        fr.origin = fig.origin;
        fr.matrices = mats;
        fr.prev_matrices = prev;
        fr.nmatrices = (int)nm;
        fr.draws = draws;
        fr.ndraws = 2;
        ab_camera_view(&cam, &sub, op->width, op->height, &fr.view);
        ab_camera_view(&cam, &psub, op->width, op->height, &fr.prev_view);
        fr.light = light;
        fr.shadow_center = root;
        fr.shadow_radius = 1.2 * H;
        fr.scale = H;
        fr.checker_size = 0.5 * H;
        if (!ab_renderer_draw(r, &fr, err))
            goto fail;
        if (op->want_png) {
            if (!ab_renderer_read_ldr(r, &ldr, err) ||
                !pattern_format(&op->png, f, path, sizeof path, err) ||
                !write_png(path, &ldr, &w, err))
                goto fail;
            ab_image8_free(&ldr);
            ab_cli_note("frame %ld -> %s", f, path);
        }
        if (op->want_exr) {
            if (!ab_renderer_read_hdr(r, op->aovs, &hdr, err) ||
                !pattern_format(&op->exr, f, path, sizeof path, err) ||
                !write_exr(path, &hdr, &w, err))
                goto fail;
            ab_image_free(&hdr);
            ab_cli_note("frame %ld -> %s", f, path);
        }
    }
    if (!written_place(&w, err))
        goto fail;
    ab_cli_note("rendered %ld frame%s at %dx%d on %s, OpenGL %s", frames.count,
                frames.count == 1 ? "" : "s", op->width, op->height, ab_renderer_name(r),
                ab_renderer_version(r));
    rc = AB_EXIT_OK;
    goto done;
fail:
    if (err->code == AB_E_OK)
        ab_err_set(err, AB_E_FAILED, NULL, 0, 0, "cannot format an output name");
    if (w.placed > 0)
        ab_err_context(err, "putting the frames in place; the first %ld went before it",
                       w.placed);
    else if (w.n > 0)
        ab_err_context(err, "rendering; no file was changed");
done:
    if (rc == AB_EXIT_FAIL && err->code != AB_E_OK && printed == 0)
        ab_cli_fail(err);
    ab_image8_free(&ldr);
    ab_image_free(&hdr);
    written_drop(&w);
    ab_mem_free(mats);
    ab_mem_free(prev);
    ab_mem_free(shots);
    ab_renderer_destroy(r);
    ab_mesh_free(&ground);
    ab_figure_free(&fig);
    ab_frames_free(&frames);
    ab_arena_free(&arena);
    return rc;
}

int cmd_render(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"model", required_argument, NULL, 'm'},   {"bones", no_argument, NULL, 'B'},
        {"config", required_argument, NULL, 'C'},  {"scene", required_argument, NULL, 'S'},
        {"frames", required_argument, NULL, 'f'},  {"size", required_argument, NULL, 's'},
        {"camera", required_argument, NULL, 'c'},  {"fov", required_argument, NULL, 'v'},
        {"effects", required_argument, NULL, 'e'}, {"exposure", required_argument, NULL, 'x'},
        {"png", required_argument, NULL, 'p'},     {"exr", required_argument, NULL, 'r'},
        {"aov", required_argument, NULL, 'a'},     {"up", required_argument, NULL, 'u'},
        {"quiet", no_argument, NULL, 'q'},         {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0}};
    options op;
    memset(&op, 0, sizeof op);
    op.frames = "all";
    op.width = 640;
    op.height = 480;
    ab_camera_parse("follow", &op.cam);
    op.rs.effects = AB_FX_ALL;
    op.rs.exposure = 1.0f;
    op.up = AB_AXES_KEEP;
    double fov = AB_CAMERA_FOV_DEFAULT;
    char bad[64];
    int c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":qh", longopts, NULL)) != -1) {
        switch (c) {
        case 'm':
            op.model = optarg;
            break;
        case 'B':
            op.bones = true;
            break;
        case 'C':
            op.config = optarg;
            break;
        case 'S':
            op.scene = optarg;
            break;
        case 'f':
            if (!ab_frames_check(optarg))
                return ab_cli_usage_error(CMD, "malformed frame selection '%s'", optarg);
            op.frames = optarg;
            break;
        case 's':
            if (!parse_size(optarg, &op.width, &op.height))
                return ab_cli_usage_error(CMD, "malformed --size '%s' (WIDTHxHEIGHT, both >= 1)",
                                          optarg);
            if (op.width > AB_RENDER_MAX_SIDE || op.height > AB_RENDER_MAX_SIDE)
                return ab_cli_usage_error(CMD, "--size %s is too large (at most %d on each side)",
                                          optarg, AB_RENDER_MAX_SIDE);
            break;
        case 'c': {
            double keep = op.cam.fov_deg;
            if (!ab_camera_parse(optarg, &op.cam))
                return ab_cli_usage_error(
                    CMD, "malformed --camera '%s' (follow, orbit or fixed:X,Y,Z:TX,TY,TZ, the eye "
                         "apart from the target)",
                    optarg);
            op.cam.fov_deg = keep;
            break;
        }
        case 'v':
            if (!ab_cli_double(optarg, AB_CAMERA_FOV_MIN, AB_CAMERA_FOV_MAX, &fov))
                return ab_cli_usage_error(CMD, "--fov must be a number of degrees in %g..%g",
                                          AB_CAMERA_FOV_MIN, AB_CAMERA_FOV_MAX);
            break;
        case 'e':
            if (!ab_fx_parse(optarg, &op.rs.effects, bad, sizeof bad))
                return strcmp(bad, "all") == 0 || strcmp(bad, "none") == 0
                           ? ab_cli_usage_error(CMD, "--effects %s stands alone, not in a list",
                                                bad)
                           : ab_cli_usage_error(CMD,
                                                "unknown effect '%s' (all, none, shadows, ssao, "
                                                "bloom, motion-blur, god-rays)",
                                                bad);
            break;
        case 'x': {
            double e;
            if (!ab_cli_double(optarg, 1e-6, 1e6, &e))
                return ab_cli_usage_error(CMD, "--exposure must be a number in 1e-6..1e6");
            op.rs.exposure = (float)e;
            break;
        }
        case 'p':
            if (!pattern_check(optarg, &op.png))
                return ab_cli_usage_error(CMD, "malformed --png name '%s' (one %%d at most)",
                                          optarg);
            op.want_png = true;
            break;
        case 'r':
            if (!pattern_check(optarg, &op.exr))
                return ab_cli_usage_error(CMD, "malformed --exr name '%s' (one %%d at most)",
                                          optarg);
            op.want_exr = true;
            break;
        case 'a':
            if (!ab_aov_parse(optarg, &op.aovs, bad, sizeof bad))
                return ab_cli_usage_error(CMD, "unknown AOV '%s' (depth, normal, velocity)", bad);
            break;
        case 'u':
            if (strcmp(optarg, "y") == 0 || strcmp(optarg, "Y") == 0)
                op.up = AB_AXES_KEEP;
            else if (strcmp(optarg, "z") == 0 || strcmp(optarg, "Z") == 0)
                op.up = AB_AXES_Z2Y;
            else
                return ab_cli_usage_error(CMD, "--up must be y or z");
            op.up_given = true;
            break;
        case 'q':
            ab_cli_quiet = true;
            break;
        case 'h':
            usage(stdout);
            return AB_EXIT_OK;
        case ':':
            return ab_cli_usage_error(CMD, "option '%s' needs a value", argv[optind - 1]);
        default:
            return ab_cli_usage_error(CMD, "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (optind != argc - 1)
        return ab_cli_usage_error(CMD, optind >= argc ? "a MOTION.bvh is needed"
                                                      : "one MOTION.bvh only");
    op.motion = argv[optind];
    if (!op.want_png && !op.want_exr)
        return ab_cli_usage_error(CMD, "nothing to write: give --png and/or --exr");
    if (op.want_png && op.want_exr && strcmp(op.png.pat, "-") == 0 &&
        strcmp(op.exr.pat, "-") == 0)
        return ab_cli_usage_error(CMD, "--png and --exr cannot both write to standard output");
    if (op.want_png && op.want_exr && same_names(&op.png, &op.exr))
        return ab_cli_usage_error(CMD, "--png and --exr name the same files ('%s', '%s')",
                                  op.png.pat, op.exr.pat);
    if (op.aovs && !op.want_exr)
        return ab_cli_usage_error(CMD, "--aov needs --exr (AOVs are EXR channels)");
    op.cam.fov_deg = fov;
    op.rs.width = op.width;
    op.rs.height = op.height;
    ab_err err;
    ab_cli_err_init(&err);
    return render(&op, &err);
}
