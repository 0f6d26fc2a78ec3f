#include "render/figure.h"

#include <ctype.h>
#include <string.h>
#include <strings.h>

#include "core/bvh.h"
#include "core/embedded.h"

/* ---- matrices ------------------------------------------------------------ */

/* Column-major float 4x4 of T * R * S. */
static void xform_to_m4f(ab_xform x, float *out)
{
    double m[3][3];
    ab_quat_to_mat3(x.r, m);
    const double s[3] = {x.s.x, x.s.y, x.s.z};
    for (int c = 0; c < 3; c++) {
        for (int r = 0; r < 3; r++)
            out[c * 4 + r] = (float)(m[r][c] * s[c]);
        out[c * 4 + 3] = 0.0f;
    }
    out[12] = (float)x.t.x;
    out[13] = (float)x.t.y;
    out[14] = (float)x.t.z;
    out[15] = 1.0f;
}

/* Column-major float 4x4 of m followed by a move by -origin, the move
 * done in double before anything is rounded to float. */
static void m4d_to_m4f(const ab_model_m4 *m, ab_v3 origin, float *out)
{
    for (int c = 0; c < 4; c++)
        for (int r = 0; r < 4; r++)
            out[c * 4 + r] = (float)m->m[r][c];
    out[12] = (float)(m->m[0][3] - origin.x);
    out[13] = (float)(m->m[1][3] - origin.y);
    out[14] = (float)(m->m[2][3] - origin.z);
}

/* Inverse of a rigid transform with uniform scale s (s = 0 gives 0). */
static ab_xform xform_inverse(ab_xform x)
{
    ab_xform o;
    o.r = ab_quat_conj(x.r);
    double s = x.s.x;
    double is = s != 0 ? 1.0 / s : 0.0;
    o.s = ab_v3_make(is, is, is);
    o.t = ab_v3_scale(ab_quat_rotate(o.r, x.t), -is);
    return o;
}

/* World transforms of every joint of the clip at frame f. */
static void clip_pose(ab_figure *fg, long f, ab_xform *model)
{
    const ab_clip *c = fg->clip;
    if (f < 0)
        f = 0;
    if (f >= c->frames)
        f = c->frames - 1;
    ab_pose_from_channels(&c->skel, ab_clip_frame(c, f), fg->local);
    ab_xform root = ab_xform_identity();
    root.r = fg->up;
    ab_pose_to_model(&c->skel, fg->local, &root, model);
    for (int j = 0; j < c->skel.count; j++)
        model[j].t = ab_v3_sub(model[j].t, fg->origin);
}

static void grow(ab_v3 *mn, ab_v3 *mx, ab_v3 p)
{
    mn->x = p.x < mn->x ? p.x : mn->x;
    mn->y = p.y < mn->y ? p.y : mn->y;
    mn->z = p.z < mn->z ? p.z : mn->z;
    mx->x = p.x > mx->x ? p.x : mx->x;
    mx->y = p.y > mx->y ? p.y : mx->y;
    mx->z = p.z > mx->z ? p.z : mx->z;
}

/* Standing height from rest positions: the extent along Y, or the largest
 * extent when Y is flat (a Z-up file drawn without --up z). */
static double rest_height(ab_v3 mn, ab_v3 mx)
{
    double ex = mx.x - mn.x, ey = mx.y - mn.y, ez = mx.z - mn.z;
    double big = ex > ey ? (ex > ez ? ex : ez) : (ey > ez ? ey : ez);
    double h = ey >= 0.25 * big ? ey : big;
    return h > 1e-9 && isfinite(h) ? h : 1.0;
}

/* Joint bounds over the whole clip (world). */
static void clip_bounds(ab_figure *fg, ab_v3 *mn, ab_v3 *mx)
{
    const ab_clip *c = fg->clip;
    bool first = true;
    for (long f = 0; f < c->frames; f++) {
        clip_pose(fg, f, fg->model);
        for (int j = 0; j < c->skel.count; j++) {
            if (!ab_v3_finite(fg->model[j].t))
                continue;
            if (first) {
                *mn = *mx = fg->model[j].t;
                first = false;
            }
            grow(mn, mx, fg->model[j].t);
        }
    }
    if (first)
        *mn = *mx = ab_v3_make(0, 0, 0);
}

/* ---- sides and colours --------------------------------------------------- */

static int side_of(const char *name)
{
    char low[64];
    size_t n = strlen(name);
    if (n >= sizeof low)
        n = sizeof low - 1;
    for (size_t i = 0; i < n; i++)
        low[i] = (char)tolower((unsigned char)name[i]);
    low[n] = '\0';
    if (strstr(low, "left"))
        return -1;
    if (strstr(low, "right"))
        return 1;
    if (n >= 2) {
        /* "l_arm", "lFoot", "LHip" ... */
        if ((name[0] == 'l' || name[0] == 'L') &&
            (name[1] == '_' || name[1] == '.' || isupper((unsigned char)name[1])))
            return -1;
        if ((name[0] == 'r' || name[0] == 'R') &&
            (name[1] == '_' || name[1] == '.' || isupper((unsigned char)name[1])))
            return 1;
        /* "arm.L", "arm_l" */
        if (name[n - 2] == '.' || name[n - 2] == '_') {
            if (name[n - 1] == 'l' || name[n - 1] == 'L')
                return -1;
            if (name[n - 1] == 'r' || name[n - 1] == 'R')
                return 1;
        }
    }
    return 0;
}

static const float COL_LEFT[4] = {0.22f, 0.42f, 0.85f, 0.0f};
static const float COL_RIGHT[4] = {0.85f, 0.28f, 0.22f, 0.0f};
static const float COL_MID[4] = {0.85f, 0.72f, 0.50f, 0.0f};
static const float COL_JOINT[4] = {0.95f, 0.95f, 0.90f, 0.0f};
static const float COL_BODY[4] = {0.74f, 0.64f, 0.54f, 0.0f};
static const float COL_SKIRT[4] = {0.60f, 0.18f, 0.22f, 0.0f};
static const float COL_MODEL[4] = {0.70f, 0.70f, 0.70f, 0.0f};

static const float *side_color(const ab_skel *s, int j)
{
    /* End Sites take their parent's side. */
    const ab_joint *jt = &s->joints[j];
    if (jt->end_site && jt->parent >= 0)
        jt = &s->joints[jt->parent];
    int side = side_of(jt->name);
    return side < 0 ? COL_LEFT : side > 0 ? COL_RIGHT : COL_MID;
}

/* The horizontal direction a figure faces, from the joints named as left
 * and right: forward = (left - right) x up. */
static ab_v3 facing_of(const ab_xform *x, int n, const char *(*name)(const void *, int),
                       const void *ctx)
{
    ab_v3 l = {0, 0, 0}, r = {0, 0, 0};
    int nl = 0, nr = 0;
    for (int j = 0; j < n; j++) {
        int s = side_of(name(ctx, j));
        if (s < 0) {
            l = ab_v3_add(l, x[j].t);
            nl++;
        } else if (s > 0) {
            r = ab_v3_add(r, x[j].t);
            nr++;
        }
    }
    if (!nl || !nr)
        return ab_v3_make(0, 0, 1);
    ab_v3 lat = ab_v3_sub(ab_v3_scale(l, 1.0 / nl), ab_v3_scale(r, 1.0 / nr));
    ab_v3 fwd = ab_v3_cross(lat, ab_v3_make(0, 1, 0));
    fwd.y = 0;
    return ab_v3_norm_or(fwd, ab_v3_make(0, 0, 1));
}

static const char *skel_name(const void *ctx, int j) { return ((const ab_skel *)ctx)->joints[j].name; }

/* ---- common setup ------------------------------------------------------------ */

static bool setup(ab_figure *f, const ab_clip *clip, ab_axes up, ab_arena *a, ab_err *err)
{
    memset(f, 0, sizeof *f);
    if (clip->frames < 1 || clip->skel.count < 1)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "the motion has no frames or no joints");
    f->clip = clip;
    f->up = ab_axes_quat(up);
    int n = clip->skel.count;
    f->local = ab_arena_array(a, (size_t)n, sizeof *f->local);
    f->model = ab_arena_array(a, (size_t)n, sizeof *f->model);
    f->rest_inv = ab_arena_array(a, (size_t)n, sizeof *f->rest_inv);
    if (!f->local || !f->model || !f->rest_inv)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the figure");
    return true;
}

/* Clip bounds and the facing at frame 0 (BONES and BODY). */
static void finish_bounds(ab_figure *f)
{
    clip_pose(f, 0, f->model);
    f->facing = facing_of(f->model, f->clip->skel.count, skel_name, &f->clip->skel);
    clip_bounds(f, &f->clip_min, &f->clip_max);
}

static void rest_world(ab_figure *f, ab_v3 *mn, ab_v3 *mx)
{
    const ab_skel *s = &f->clip->skel;
    ab_pose_rest(s, f->local);
    ab_xform root = ab_xform_identity();
    root.r = f->up;
    ab_pose_to_model(s, f->local, &root, f->model);
    *mn = *mx = f->model[0].t;
    for (int j = 0; j < s->count; j++)
        grow(mn, mx, f->model[j].t);
}

static void pose_any(ab_figure *f, long frame, float *out, ab_v3 *root);

/* The ground goes under the lowest vertex the figure reaches: the mesh is
 * skinned (heights only) at up to AB_FIGURE_GROUND_SAMPLES frames spread
 * evenly over the clip, first and last included. */
static bool ground_from_mesh(ab_figure *f, ab_arena *a, ab_err *err)
{
    float *m = ab_arena_array(a, (size_t)(1 + f->nmats) * 16, sizeof(float));
    if (!m)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the figure");
    long frames = f->clip->frames;
    long samples = frames < AB_FIGURE_GROUND_SAMPLES ? frames : AB_FIGURE_GROUND_SAMPLES;
    /* Posed near the clip's middle: the float matrices would round the
     * height of a motion far from the origin. */
    ab_v3 keep = f->origin;
    f->origin = ab_figure_local_origin(f);
    bool first = true;
    double low = 0;
    for (long k = 0; k < samples; k++) {
        long fr = samples > 1 ? (long)((double)k * (double)(frames - 1) / (double)(samples - 1) + 0.5) : 0;
        pose_any(f, fr, m, NULL);
        for (size_t v = 0; v < f->mesh.nv; v++) {
            const ab_vertex *vx = &f->mesh.v[v];
            double y = 0;
            for (int i = 0; i < 4; i++) {
                if (!(vx->weight[i] > 0))
                    continue;
                const float *q = m + (size_t)vx->joint[i] * 16;
                y += vx->weight[i] * ((double)q[1] * vx->pos[0] + (double)q[5] * vx->pos[1] +
                                      (double)q[9] * vx->pos[2] + (double)q[13]);
            }
            if (isfinite(y) && (first || y < low)) {
                low = y;
                first = false;
            }
        }
    }
    f->ground = first ? f->clip_min.y : low + (f->origin.y - keep.y);
    f->origin = keep;
    return true;
}

/* ---- bones ----------------------------------------------------------------- */

bool ab_figure_bones(ab_figure *f, const ab_clip *clip, ab_axes up, ab_arena *a, ab_err *err)
{
    if (!setup(f, clip, up, a, err))
        return false;
    f->kind = AB_FIGURE_BONES;
    const ab_skel *s = &clip->skel;
    ab_v3 rmin, rmax;
    rest_world(f, &rmin, &rmax);
    f->height = rest_height(rmin, rmax);
    f->sph_radius = 0.016 * f->height;
    f->seg_child = ab_arena_array(a, (size_t)s->count, sizeof(int));
    f->sph_joint = ab_arena_array(a, (size_t)s->count, sizeof(int));
    if (!f->seg_child || !f->sph_joint)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the figure");
    for (int j = 0; j < s->count; j++) {
        if (s->joints[j].parent >= 0)
            f->seg_child[f->nseg++] = j;
        if (!s->joints[j].end_site)
            f->sph_joint[f->nsph++] = j;
    }
    for (int k = 0; k < f->nseg; k++)
        if (!ab_mesh_add_bone(&f->mesh, side_color(s, f->seg_child[k]), 1 + k, err))
            goto fail;
    for (int k = 0; k < f->nsph; k++)
        if (!ab_mesh_add_sphere(&f->mesh, ab_v3_make(0, 0, 0), 1.0, 6, COL_JOINT,
                                1 + f->nseg + k, err))
            goto fail;
    f->nmats = f->nseg + f->nsph;
    finish_bounds(f);
    if (!ground_from_mesh(f, a, err))
        goto fail;
    return true;
fail:
    ab_mesh_free(&f->mesh);
    return false;
}

static void pose_bones(ab_figure *f, float *out)
{
    const ab_skel *s = &f->clip->skel;
    for (int k = 0; k < f->nseg; k++) {
        int c = f->seg_child[k], p = s->joints[c].parent;
        ab_v3 d = ab_v3_sub(f->model[c].t, f->model[p].t);
        double len = ab_v3_len(d);
        ab_xform x;
        x.t = f->model[p].t;
        /* Follow the parent's frame so the bone's twist does not flip. */
        ab_v3 dl = ab_v3_norm_or(f->local[c].t, ab_v3_make(0, 1, 0));
        x.r = ab_quat_norm(ab_quat_mul(f->model[p].r, ab_quat_from_to(ab_v3_make(0, 1, 0), dl)));
        x.s = ab_v3_make(len, len, len);
        xform_to_m4f(x, out + (size_t)(1 + k) * 16);
    }
    for (int k = 0; k < f->nsph; k++) {
        ab_xform x = ab_xform_identity();
        x.t = f->model[f->sph_joint[k]].t;
        x.s = ab_v3_make(f->sph_radius, f->sph_radius, f->sph_radius);
        xform_to_m4f(x, out + (size_t)(1 + f->nseg + k) * 16);
    }
}

/* ---- the default character's body ----------------------------------------------- */

static const ab_skel *default_skel(void)
{
    static ab_arena arena;
    static ab_clip clip;
    static int state; /* 0 not loaded, 1 loaded, -1 failed */
    if (state == 0) {
        const struct ab_embedded_file *e = ab_embedded_find("config/default/keyframes/stand.bvh");
        ab_err err;
        memset(&err, 0, sizeof err);
        ab_arena_init(&arena);
        state = e && ab_bvh_read((const char *)e->data, e->size, "default", &arena, &clip, &err)
                    ? 1
                    : -1;
    }
    return state == 1 ? &clip.skel : NULL;
}

bool ab_figure_is_default(const ab_clip *clip)
{
    const ab_skel *d = default_skel();
    if (!d)
        return false;
    const ab_skel *s = &clip->skel;
    int body = 0;
    for (int j = 0; j < s->count; j++) {
        if (s->joints[j].end_site)
            continue;
        int k = ab_skel_find(d, s->joints[j].name);
        if (k < 0)
            return false;
        int p = s->joints[j].parent, dp = d->joints[k].parent;
        if ((p < 0) != (dp < 0))
            return false;
        if (p >= 0 && strcmp(s->joints[p].name, d->joints[dp].name) != 0)
            return false;
        if (strncmp(s->joints[j].name, "skirt", 5) != 0)
            body++;
    }
    return body >= 19;
}

/* Capsule radius of the bone ending at joint `child` (default character,
 * metres for a 1.71 m figure, scaled by the figure's height). */
static double body_radius(const char *child, bool end, const char *parent)
{
    static const struct {
        const char *name;
        double r;
    } table[] = {{"spine", 0.115}, {"chest", 0.12},  {"neck", 0.125},     {"head", 0.05},
                 {"collar", 0.055}, {"upper_arm", 0.055}, {"forearm", 0.047}, {"hand", 0.04},
                 {"thigh", 0.085}, {"shin", 0.072},  {"foot", 0.055}};
    const char *key = end ? parent : child;
    if (end) {
        if (strstr(key, "hand"))
            return 0.034;
        if (strstr(key, "foot"))
            return 0.045;
        if (strncmp(key, "skirt", 5) == 0)
            return 0.035;
        return 0.03;
    }
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++)
        if (strstr(key, table[i].name))
            return table[i].r;
    return 0.04;
}

bool ab_figure_body(ab_figure *f, const ab_clip *clip, ab_axes up, ab_arena *a, ab_err *err)
{
    if (!setup(f, clip, up, a, err))
        return false;
    f->kind = AB_FIGURE_BODY;
    const ab_skel *s = &clip->skel;
    ab_v3 rmin, rmax;
    rest_world(f, &rmin, &rmax);
    f->height = rest_height(rmin, rmax);
    double k = f->height / 1.71;
    for (int j = 0; j < s->count; j++)
        f->rest_inv[j] = xform_inverse(f->model[j]);
    for (int c = 0; c < s->count; c++) {
        int p = s->joints[c].parent;
        if (p < 0)
            continue;
        const char *cn = s->joints[c].name, *pn = s->joints[p].name;
        bool end = s->joints[c].end_site;
        ab_v3 a0 = f->model[p].t, b0 = f->model[c].t;
        bool ok;
        if (strncmp(cn, "skirt", 5) == 0 && !end)
            continue; /* hips to the skirt's top: inside the pelvis */
        const float *col = strncmp(pn, "skirt", 5) == 0 ? COL_SKIRT : COL_BODY;
        if (end && strcmp(pn, "head") == 0) {
            ab_v3 centre = ab_v3_lerp(a0, b0, 0.55);
            ok = ab_mesh_add_sphere(&f->mesh, centre, 0.105 * k, 10, col, 1 + p, err);
        } else {
            ok = ab_mesh_add_capsule(&f->mesh, a0, b0, body_radius(cn, end, pn) * k, 8, col,
                                     1 + p, err);
        }
        if (!ok)
            goto fail;
    }
    /* The pelvis: a wide capsule across the hip joints. */
    int lt = ab_skel_find(s, "l_thigh"), rt = ab_skel_find(s, "r_thigh");
    if (lt >= 0 && rt >= 0 &&
        !ab_mesh_add_capsule(&f->mesh, f->model[lt].t, f->model[rt].t, 0.1 * k, 8, COL_BODY, 1,
                             err))
        goto fail;
    f->nmats = s->count;
    finish_bounds(f);
    if (!ground_from_mesh(f, a, err))
        goto fail;
    return true;
fail:
    ab_mesh_free(&f->mesh);
    return false;
}

/* ---- rigged models --------------------------------------------------------------- */

/* Name without a "namespace:" prefix, compared ignoring case. */
static const char *bare_name(const char *s)
{
    const char *c = strrchr(s, ':');
    return c ? c + 1 : s;
}

static int find_bvh_joint(const ab_skel *s, const char *name)
{
    int j = ab_skel_find(s, name);
    if (j >= 0 && !s->joints[j].end_site)
        return j;
    const char *b = bare_name(name);
    for (int k = 0; k < s->count; k++)
        if (!s->joints[k].end_site && strcasecmp(bare_name(s->joints[k].name), b) == 0)
            return k;
    /* A glTF node without a name: the model reader calls node N
     * "nodes[N]", and Blender, which wrote the motion for it, "Node_N". */
    int n, end = -1;
    if (sscanf(name, "nodes[%d]%n", &n, &end) == 1 && end > 0 && name[end] == '\0' && n >= 0) {
        char blender[32];
        snprintf(blender, sizeof blender, "Node_%d", n);
        return find_bvh_joint(s, blender);
    }
    return -1;
}

static double extent(const ab_xform *x, int n)
{
    ab_v3 mn = x[0].t, mx = x[0].t;
    for (int i = 1; i < n; i++)
        grow(&mn, &mx, x[i].t);
    double e = ab_v3_len(ab_v3_sub(mx, mn));
    return isfinite(e) ? e : 0;
}

/* Model-space pose of the model for BVH frame fr (fg->model holds the BVH
 * joints' transforms in BVH space afterwards). */
static void pose_model(ab_figure *fg, long fr)
{
    const ab_clip *c = fg->clip;
    if (fr < 0)
        fr = 0;
    if (fr >= c->frames)
        fr = c->frames - 1;
    ab_pose_from_channels(&c->skel, ab_clip_frame(c, fr), fg->local);
    ab_pose_to_model(&c->skel, fg->local, NULL, fg->model);
    const ab_skel *ms = &fg->mdl->skel;
    for (int j = 0; j < ms->count; j++) {
        int p = ms->joints[j].parent;
        ab_xform px = p >= 0 ? fg->mpose[p] : ab_xform_identity();
        ab_xform o;
        int b = fg->map[j];
        const ab_xform *bl = &fg->bind_local[j];
        o.s = ab_v3_mul(px.s, bl->s);
        o.r = b >= 0 ? ab_quat_norm(ab_quat_mul(fg->model[b].r, fg->rest_model[j].r))
                     : ab_quat_norm(ab_quat_mul(px.r, bl->r));
        if (j == fg->mdl_root && b >= 0)
            o.t = ab_v3_scale(fg->model[b].t, fg->mscale);
        else
            o.t = p >= 0 ? ab_v3_add(px.t, ab_quat_rotate(px.r, ab_v3_mul(px.s, bl->t))) : bl->t;
        fg->mpose[j] = o;
    }
}

bool ab_figure_model(ab_figure *f, const ab_clip *clip, const ab_model *m,
                     const ab_figure_alias *aliases, int naliases, ab_arena *a, ab_err *err)
{
    if (!setup(f, clip, AB_AXES_KEEP, a, err))
        return false;
    f->kind = AB_FIGURE_MODEL;
    f->mdl = m;
    const ab_skel *ms = &m->skel, *bs = &clip->skel;
    const char *mp = m->path ? m->path : "";
    int bound = 0;
    for (int i = 0; i < m->nmeshes; i++)
        if (m->meshes[i].binding != AB_MODEL_STATIC)
            bound++;
    if (ms->count == 0 || bound == 0)
        return ab_err_set(err, AB_E_MISMATCH, mp, 0, 0,
                          "model has no skin: no mesh is bound to a bone, so a motion cannot "
                          "pose it");
    int n = ms->count;
    f->map = ab_arena_array(a, (size_t)n, sizeof(int));
    f->rest_model = ab_arena_array(a, (size_t)n, sizeof(ab_xform));
    f->mpose = ab_arena_array(a, (size_t)n, sizeof(ab_xform));
    f->bind_local = ab_arena_array(a, (size_t)n, sizeof(ab_xform));
    int *inv = ab_arena_array(a, (size_t)bs->count, sizeof(int));
    ab_xform *ml = ab_arena_array(a, (size_t)n, sizeof(ab_xform));
    ab_model_m4 *skin = ab_arena_array(a, (size_t)n, sizeof(ab_model_m4));
    if (!skin || !f->map || !f->rest_model || !f->mpose || !f->bind_local || !inv || !ml)
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the figure");
    for (int b = 0; b < bs->count; b++)
        inv[b] = -1;
    for (int j = 0; j < n; j++) {
        int b = find_bvh_joint(bs, ms->joints[j].name);
        for (int k = 0; b < 0 && k < naliases; k++)
            if (aliases[k].bone && aliases[k].alias && strcmp(aliases[k].bone, ms->joints[j].name) == 0)
                b = find_bvh_joint(bs, aliases[k].alias);
        if (b >= 0 && inv[b] >= 0)
            b = -1; /* a second model joint of that name keeps its bind pose */
        f->map[j] = b;
        if (b >= 0) {
            inv[b] = j;
            f->nmatched++;
        }
    }
    if (f->nmatched == 0)
        return ab_err_set(err, AB_E_MISMATCH, mp, 0, 0,
                          "the motion does not fit the model: no joint name in common (model "
                          "root '%s', motion root '%s')",
                          ms->joints[0].name, bs->joints[0].name);
    {
        /* A few names in common (a CMU motion and a model sharing only Neck
         * and Head) pose the model by those alone, its highest match
         * following the motion's root: most likely the wrong motion. */
        int joints = 0;
        for (int b = 0; b < bs->count; b++)
            joints += !bs->joints[b].end_site;
        if (2 * f->nmatched < joints)
            ab_warn(err, mp, 0, 0,
                    "only %d of the motion's %d joints have a bone of their name in the model "
                    "(the rest do not move it): is it the model's motion?",
                    f->nmatched, joints);
    }
    /* The two hierarchies must agree on the mapped joints. */
    f->mdl_root = -1;
    for (int j = 0; j < n; j++) {
        if (f->map[j] < 0)
            continue;
        int am = ms->joints[j].parent;
        while (am >= 0 && f->map[am] < 0)
            am = ms->joints[am].parent;
        int ab = bs->joints[f->map[j]].parent;
        while (ab >= 0 && inv[ab] < 0)
            ab = bs->joints[ab].parent;
        int expect = ab >= 0 ? inv[ab] : -1;
        if (am != expect)
            return ab_err_set(err, AB_E_MISMATCH, mp, 0, 0,
                              "the motion does not fit the model: '%s' is under '%s' in the "
                              "model but under '%s' in the motion",
                              ms->joints[j].name, am >= 0 ? ms->joints[am].name : "(nothing)",
                              expect >= 0 ? ms->joints[expect].name : "(nothing)");
        if (am < 0 && f->mdl_root < 0)
            f->mdl_root = j;
    }
    /* The bind pose: joint j's model transform when the skin was bound is
     * bind_space * inverse(inv_bind[j]) of a bound mesh (bind_space, not
     * the mesh node's to_model: glTF ignores a skinned mesh's node
     * transform, and BCN_Epileptic's -90 degrees there laid it flat); the
     * node tree's rest pose where that matrix is singular. */
    ab_pose_rest(ms, ml);
    ab_pose_to_model(ms, ml, NULL, f->rest_model);
    const ab_model_mesh *bm = NULL;
    for (int i = 0; i < m->nmeshes && !bm; i++)
        if (m->meshes[i].binding != AB_MODEL_STATIC)
            bm = &m->meshes[i];
    for (int j = 0; j < n; j++) {
        ab_model_m4 ib, bj;
        if (!ab_model_m4_inverse(&bm->inv_bind[j], &ib))
            continue;
        bj = ab_model_m4_mul(&bm->bind_space, &ib);
        ab_xform x;
        ab_model_m4_decompose(&bj, &x);
        if (ab_v3_finite(x.t) && ab_v3_finite(x.s))
            f->rest_model[j] = x;
    }
    for (int j = 0; j < n; j++) {
        int p = ms->joints[j].parent;
        ab_xform x = f->rest_model[j];
        if (p >= 0) {
            const ab_xform *px = &f->rest_model[p];
            ab_quat ir = ab_quat_conj(px->r);
            ab_v3 d = ab_quat_rotate(ir, ab_v3_sub(x.t, px->t));
            x.t = ab_v3_make(px->s.x != 0 ? d.x / px->s.x : 0, px->s.y != 0 ? d.y / px->s.y : 0,
                             px->s.z != 0 ? d.z / px->s.z : 0);
            x.r = ab_quat_norm(ab_quat_mul(ir, x.r));
            x.s = ab_v3_make(px->s.x != 0 ? x.s.x / px->s.x : 1, px->s.y != 0 ? x.s.y / px->s.y : 1,
                             px->s.z != 0 ? x.s.z / px->s.z : 1);
        }
        f->bind_local[j] = x;
    }
    ab_pose_rest(bs, f->local);
    ab_pose_to_model(bs, f->local, NULL, f->model);
    double em = extent(f->rest_model, n), eb = extent(f->model, bs->count);
    f->mscale = em > 1e-12 && eb > 1e-12 ? em / eb : 1.0;
    /* World: model space -> file space -> Y up. */
    f->world = m->root_xform;
    if (m->up_axis == 2) {
        ab_xform u = ab_xform_identity();
        u.r = ab_axes_quat(m->up_sign < 0 ? AB_AXES_Y2Z : AB_AXES_Z2Y);
        f->world = ab_xform_mul(u, f->world);
    }
    /* The mesh: every instance, joint slots per bound mesh. */
    int slot = 1;
    ab_model_m4 W = ab_model_m4_from_xform(f->world);
    ab_v3 mmin = {0, 0, 0}, mmax = {0, 0, 0};
    bool first = true;
    for (int i = 0; i < m->nmeshes; i++) {
        const ab_model_mesh *mm = &m->meshes[i];
        uint32_t base = (uint32_t)f->mesh.nv;
        const float *col = mm->has_color ? mm->color : COL_MODEL;
        /* Where the vertices are at bind, as drawn: skinned with the bind
         * pose (a mesh's to_model can disagree with its own skin). */
        ab_model_m4 tw = ab_model_m4_mul(&W, &mm->to_model);
        if (mm->binding != AB_MODEL_STATIC)
            for (int j = 0; j < n; j++) {
                ab_model_m4 bj = ab_model_m4_from_xform(f->rest_model[j]);
                ab_model_m4 wj = ab_model_m4_mul(&W, &bj);
                skin[j] = ab_model_m4_mul(&wj, &mm->inv_bind[j]);
            }
        for (long v = 0; v < mm->nverts; v++) {
            ab_vertex vx;
            memset(&vx, 0, sizeof vx);
            memcpy(vx.pos, mm->pos + v * 3, sizeof vx.pos);
            if (mm->nrm)
                memcpy(vx.nrm, mm->nrm + v * 3, sizeof vx.nrm);
            else
                vx.nrm[1] = 1.0f;
            memcpy(vx.color, col, 3 * sizeof(float));
            vx.color[3] = 0.0f;
            if (mm->binding == AB_MODEL_STATIC) {
                vx.joint[0] = (uint16_t)slot;
                vx.weight[0] = 1.0f;
            } else {
                for (int k = 0; k < 4; k++) {
                    vx.joint[k] = (uint16_t)(slot + mm->joints[v * 4 + k]);
                    vx.weight[k] = mm->weights[v * 4 + k];
                }
            }
            if (!ab_mesh_vertex(&f->mesh, &vx, err))
                goto fail;
            ab_v3 pv = ab_v3_make(vx.pos[0], vx.pos[1], vx.pos[2]), wp = {0, 0, 0};
            if (mm->binding == AB_MODEL_STATIC)
                wp = ab_model_m4_point(&tw, pv);
            else
                for (int k = 0; k < 4; k++)
                    if (mm->weights[v * 4 + k] > 0)
                        wp = ab_v3_add(wp, ab_v3_scale(ab_model_m4_point(&skin[mm->joints[v * 4 + k]], pv),
                                                       mm->weights[v * 4 + k]));
            if (first) {
                mmin = mmax = wp;
                first = false;
            }
            grow(&mmin, &mmax, wp);
        }
        for (long t = 0; t < mm->ntris; t++)
            if (!ab_mesh_tri(&f->mesh, base + mm->idx[t * 3], base + mm->idx[t * 3 + 1],
                             base + mm->idx[t * 3 + 2], err))
                goto fail;
        slot += mm->binding == AB_MODEL_STATIC ? 1 : n;
        if (slot > 65535) {
            ab_err_set(err, AB_E_LIMIT, mp, 0, 0, "too many bone matrices (%d) for one model",
                       slot);
            goto fail;
        }
    }
    if (f->mesh.nv == 0 || f->mesh.ni == 0) {
        ab_err_set(err, AB_E_MISMATCH, mp, 0, 0, "model has no triangles to draw");
        goto fail;
    }
    f->nmats = slot - 1;
    /* The bind pose need not stand along +Y (files from .X lie along Z):
     * the largest extent is the height (a T-pose's span is about it). */
    ab_v3 ext = ab_v3_sub(mmax, mmin);
    f->height = fmax(ext.x, fmax(ext.y, ext.z));
    if (!(f->height > 1e-9) || !isfinite(f->height))
        f->height = 1.0;
    /* Clip bounds from the model's posed joints, in world space. */
    ab_v3 jmin = {0, 0, 0}, jmax = {0, 0, 0};
    first = true;
    for (long fr = 0; fr < clip->frames; fr++) {
        pose_model(f, fr);
        for (int j = 0; j < n; j++) {
            ab_v3 p = ab_xform_point(f->world, f->mpose[j].t);
            if (!ab_v3_finite(p))
                continue;
            if (first) {
                jmin = jmax = p;
                first = false;
            }
            grow(&jmin, &jmax, p);
        }
    }
    f->clip_min = jmin;
    f->clip_max = jmax;
    pose_model(f, 0);
    for (int j = 0; j < n; j++)
        ml[j].t = ab_xform_point(f->world, f->mpose[j].t);
    f->facing = facing_of(ml, n, skel_name, ms);
    if (!ground_from_mesh(f, a, err))
        goto fail;
    return true;
fail:
    ab_mesh_free(&f->mesh);
    return false;
}

static void pose_model_matrices(ab_figure *f, float *out)
{
    const ab_model *m = f->mdl;
    int n = m->skel.count, slot = 1;
    ab_model_m4 W = ab_model_m4_from_xform(f->world);
    for (int i = 0; i < m->nmeshes; i++) {
        const ab_model_mesh *mm = &m->meshes[i];
        if (mm->binding == AB_MODEL_STATIC) {
            ab_model_m4 t = ab_model_m4_mul(&W, &mm->to_model);
            m4d_to_m4f(&t, f->origin, out + (size_t)slot * 16);
            slot++;
            continue;
        }
        for (int j = 0; j < n; j++) {
            ab_model_m4 jm = ab_model_m4_from_xform(f->mpose[j]);
            ab_model_m4 wj = ab_model_m4_mul(&W, &jm);
            ab_model_m4 s = ab_model_m4_mul(&wj, &mm->inv_bind[j]);
            m4d_to_m4f(&s, f->origin, out + (size_t)(slot + j) * 16);
        }
        slot += n;
    }
}

/* ---- posing --------------------------------------------------------------------- */

static void pose_any(ab_figure *f, long frame, float *out, ab_v3 *root)
{
    if (f->kind == AB_FIGURE_MODEL) {
        pose_model(f, frame);
        pose_model_matrices(f, out);
        if (root) {
            int r = f->mdl_root >= 0 ? f->mdl_root : 0;
            *root = ab_v3_sub(ab_xform_point(f->world, f->mpose[r].t), f->origin);
        }
        return;
    }
    clip_pose(f, frame, f->model);
    if (root)
        *root = f->model[0].t;
    if (f->kind == AB_FIGURE_BONES) {
        pose_bones(f, out);
        return;
    }
    const ab_skel *s = &f->clip->skel;
    for (int j = 0; j < s->count; j++)
        xform_to_m4f(ab_xform_mul(f->model[j], f->rest_inv[j]), out + (size_t)(1 + j) * 16);
}

void ab_figure_pose(ab_figure *f, long frame, float *out, ab_v3 *root)
{
    pose_any(f, frame, out, root);
}

ab_v3 ab_figure_local_origin(const ab_figure *f)
{
    /* The grid: the power of two at or above AB_FIGURE_ORIGIN_GRID heights. */
    double grid = exp2(ceil(log2(AB_FIGURE_ORIGIN_GRID * f->height)));
    ab_v3 o = ab_v3_add(f->origin, ab_v3_scale(ab_v3_add(f->clip_min, f->clip_max), 0.5));
    for (int k = 0; k < 3; k++) {
        double *c = &o.x + k;
        *c = isfinite(*c) ? grid * round(*c / grid) : 0.0;
    }
    return o;
}

void ab_figure_set_origin(ab_figure *f, ab_v3 origin)
{
    ab_v3 move = ab_v3_sub(f->origin, origin);
    f->clip_min = ab_v3_add(f->clip_min, move);
    f->clip_max = ab_v3_add(f->clip_max, move);
    f->ground += move.y;
    f->origin = origin;
}

ab_v3 ab_figure_motion_point(const ab_figure *f, ab_v3 p)
{
    ab_v3 w = f->kind == AB_FIGURE_MODEL ? ab_xform_point(f->world, ab_v3_scale(p, f->mscale))
                                         : ab_quat_rotate(f->up, p);
    return ab_v3_sub(w, f->origin);
}

ab_v3 ab_figure_motion_dir(const ab_figure *f, ab_v3 d)
{
    return ab_quat_rotate(f->kind == AB_FIGURE_MODEL ? f->world.r : f->up, d);
}

void ab_figure_free(ab_figure *f) { ab_mesh_free(&f->mesh); }
