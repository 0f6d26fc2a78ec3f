/* The Assimp adapter: import, check everything, copy into the arena.
 *
 * Nothing from Assimp is trusted: every pointer is checked before it is
 * followed, every count against a limit before it sizes anything, every
 * number for NaN/Inf before it is stored. The scene is released on every
 * path (build() never returns without the caller releasing it). */
#include "core/model.h"
#include "core/guard.h"

#include <assimp/cimport.h>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#define PP_FLAGS (aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals)
/* A recomposed transform farther than this (relative to its scale) from the
 * original has shear that ab_xform cannot hold. */
#define SHEAR_TOL 1e-4
#define MAX_META 4096

/* ---- matrices ------------------------------------------------------------ */

ab_model_m4 ab_model_m4_identity(void)
{
    ab_model_m4 r;
    memset(&r, 0, sizeof r);
    for (int i = 0; i < 4; i++)
        r.m[i][i] = 1.0;
    return r;
}

ab_model_m4 ab_model_m4_mul(const ab_model_m4 *a, const ab_model_m4 *b)
{
    ab_model_m4 r;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double s = 0.0;
            for (int k = 0; k < 4; k++)
                s += a->m[i][k] * b->m[k][j];
            r.m[i][j] = s;
        }
    return r;
}

ab_model_m4 ab_model_m4_from_xform(ab_xform x)
{
    double rm[3][3];
    ab_quat_to_mat3(x.r, rm);
    const double s[3] = {x.s.x, x.s.y, x.s.z};
    ab_model_m4 r = ab_model_m4_identity();
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r.m[i][j] = rm[i][j] * s[j];
    r.m[0][3] = x.t.x;
    r.m[1][3] = x.t.y;
    r.m[2][3] = x.t.z;
    return r;
}

bool ab_model_m4_inverse(const ab_model_m4 *a, ab_model_m4 *out)
{
    const double(*m)[4] = a->m;
    double c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    double c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    double c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    if (!isfinite(det) || !(fabs(det) > 1e-300))
        return false;
    double id = 1.0 / det;
    ab_model_m4 r = ab_model_m4_identity();
    r.m[0][0] = c00 * id;
    r.m[1][0] = c01 * id;
    r.m[2][0] = c02 * id;
    r.m[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * id;
    r.m[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * id;
    r.m[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * id;
    r.m[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * id;
    r.m[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * id;
    r.m[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * id;
    for (int i = 0; i < 3; i++)
        r.m[i][3] = -(r.m[i][0] * m[0][3] + r.m[i][1] * m[1][3] + r.m[i][2] * m[2][3]);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 4; j++)
            if (!isfinite(r.m[i][j]))
                return false;
    *out = r;
    return true;
}

ab_v3 ab_model_m4_point(const ab_model_m4 *a, ab_v3 p)
{
    const double(*m)[4] = a->m;
    return ab_v3_make(m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z + m[0][3],
                      m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z + m[1][3],
                      m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z + m[2][3]);
}

double ab_model_m4_decompose(const ab_model_m4 *a, ab_xform *out)
{
    const double(*m)[4] = a->m;
    ab_v3 c0 = {m[0][0], m[1][0], m[2][0]};
    ab_v3 c1 = {m[0][1], m[1][1], m[2][1]};
    ab_v3 c2 = {m[0][2], m[1][2], m[2][2]};
    double sx = ab_v3_len(c0), sy = ab_v3_len(c1), sz = ab_v3_len(c2);
    /* A mirror becomes a negative scale on every axis (as Assimp decomposes):
     * the rotation left over is then proper. */
    double sign = ab_v3_dot(c0, ab_v3_cross(c1, c2)) < 0 ? -1.0 : 1.0;
    ab_v3 x = ab_v3_norm_or(ab_v3_scale(c0, sign), ab_v3_make(1, 0, 0));
    ab_v3 y = ab_v3_scale(c1, sign);
    y = ab_v3_norm_or(ab_v3_sub(y, ab_v3_scale(x, ab_v3_dot(x, y))), ab_v3_any_perp(x));
    ab_v3 z = ab_v3_cross(x, y);
    double rm[3][3] = {{x.x, y.x, z.x}, {x.y, y.y, z.y}, {x.z, y.z, z.z}};
    ab_xform r;
    r.t = ab_v3_make(m[0][3], m[1][3], m[2][3]);
    r.r = ab_quat_from_mat3((const double(*)[3])rm);
    r.s = ab_v3_make(sign * sx, sign * sy, sign * sz);
    *out = r;
    ab_model_m4 back = ab_model_m4_from_xform(r);
    double scale = fmax(fmax(sx, sy), sz), dev = 0.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            dev = fmax(dev, fabs(back.m[i][j] - m[i][j]));
    return scale > 0 ? dev / scale : dev;
}

static bool m4_finite(const ab_model_m4 *a)
{
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            if (!isfinite(a->m[i][j]))
                return false;
    return true;
}

/* The last row is taken as (0,0,0,1): node transforms are affine. */
static ab_model_m4 m4_from_ai(const struct aiMatrix4x4 *t)
{
    ab_model_m4 r = {{{t->a1, t->a2, t->a3, t->a4},
                      {t->b1, t->b2, t->b3, t->b4},
                      {t->c1, t->c2, t->c3, t->c4},
                      {0, 0, 0, 1}}};
    return r;
}

static bool ai_m4_finite(const struct aiMatrix4x4 *t)
{
    const ai_real v[12] = {t->a1, t->a2, t->a3, t->a4, t->b1, t->b2,
                           t->b3, t->b4, t->c1, t->c2, t->c3, t->c4};
    for (int i = 0; i < 12; i++)
        if (!isfinite(v[i]))
            return false;
    return true;
}

/* ---- loading context ------------------------------------------------------ */

typedef struct mesh_info {
    long ntris;         /* triangle faces */
    long dropped;       /* other faces */
    int *bone_node;     /* per bone: node index */
} mesh_info;

typedef struct ctx {
    const struct aiScene *sc;
    const char *path;
    unsigned flags;
    ab_arena *a;   /* results */
    ab_arena tmp;  /* scratch, freed when loading ends */
    ab_err *err;
    ab_model *m;
    const struct aiNode **anode; /* per node: the Assimp node */
    int *depth;
    int *htab;   /* name hash: node index + 1, 0 = empty */
    size_t hmask;
    uint8_t *dup; /* per node: another node has the same name */
    uint8_t *is_bone;
    int *node_joint;
    mesh_info *mi;
    ab_xform *rest_model; /* per joint, model space */
    ab_xform *bind_model; /* per joint, model space */
    bool root_inv_ok;
    ab_model_m4 root_inv;
} ctx;

static bool fail(ctx *c, ab_errcode code, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static bool fail(ctx *c, ab_errcode code, const char *fmt, ...)
{
    char msg[AB_ERR_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return ab_err_set(c->err, code, c->path, 0, 0, "%s", msg);
}

static void warn(ctx *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void warn(ctx *c, const char *fmt, ...)
{
    char msg[AB_ERR_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    ab_warn(c->err, c->path, 0, 0, "%s", msg);
}

static bool nomem(ctx *c) { return fail(c, AB_E_NOMEM, "out of memory loading the model"); }

/* count x size bytes from arena a, zeroed; NULL (and the error set) on
 * overflow or no memory. */
static void *alloc(ctx *c, ab_arena *a, size_t count, size_t size)
{
    void *p = ab_arena_array(a, count ? count : 1, size);
    if (!p)
        nomem(c);
    return p;
}

/* Length of an aiString, never past its buffer. */
static size_t ai_len(const struct aiString *s)
{
    size_t z = strnlen(s->data, MAXLEN - 1);
    return (size_t)s->length < z ? (size_t)s->length : z;
}

/* A NUL-terminated copy in buf (MAXLEN bytes). */
static const char *ai_cstr(const struct aiString *s, char *buf)
{
    size_t n = ai_len(s);
    memcpy(buf, s->data, n);
    buf[n] = '\0';
    return buf;
}

static char *ai_dup(ctx *c, const struct aiString *s)
{
    char *p = ab_arena_strndup(c->a, s->data, ai_len(s));
    if (!p)
        nomem(c);
    return p;
}

static uint32_t hash_str(const char *s)
{
    uint32_t h = 2166136261u;
    for (; *s; s++)
        h = (h ^ (uint8_t)*s) * 16777619u;
    return h;
}

/* The first node called name (depth-first), or -1; *dup tells whether
 * another node has that name too. */
static int find_node(const ctx *c, const char *name, bool *dup)
{
    for (size_t i = hash_str(name) & c->hmask;; i = (i + 1) & c->hmask) {
        int k = c->htab[i];
        if (k == 0)
            return -1;
        if (strcmp(c->m->nodes[k - 1].name, name) == 0) {
            if (dup)
                *dup = c->dup[k - 1] != 0;
            return k - 1;
        }
    }
}

/* ---- node tree ------------------------------------------------------------ */

typedef struct walk_frame {
    const struct aiNode *n;
    unsigned next;
    int index;
} walk_frame;

static bool node_children_ok(ctx *c, const struct aiNode *n)
{
    if (n->mNumChildren > 0 && !n->mChildren)
        return fail(c, AB_E_RANGE, "node has %u children but no child list", n->mNumChildren);
    return true;
}

static bool read_nodes(ctx *c)
{
    const struct aiNode *root = c->sc->mRootNode;
    if (!root)
        return fail(c, AB_E_RANGE, "the scene has no root node");
    walk_frame *st = alloc(c, &c->tmp, AB_MODEL_MAX_DEPTH + 1, sizeof *st);
    if (!st)
        return false;
    /* Pass 1 counts, bounded by the depth and node limits, so a loop or a
     * shared subtree cannot make it run away. */
    long count = 1;
    int sp = 0;
    st[0] = (walk_frame){root, 0, 0};
    while (sp >= 0) {
        walk_frame *f = &st[sp];
        if (!node_children_ok(c, f->n))
            return false;
        if (f->next >= f->n->mNumChildren) {
            sp--;
            continue;
        }
        const struct aiNode *ch = f->n->mChildren[f->next++];
        if (!ch)
            return fail(c, AB_E_RANGE, "node has a null child");
        if (sp + 1 > AB_MODEL_MAX_DEPTH)
            return fail(c, AB_E_LIMIT, "node hierarchy deeper than %d levels (or a loop)",
                        AB_MODEL_MAX_DEPTH);
        if (++count > AB_MODEL_MAX_NODES)
            return fail(c, AB_E_LIMIT, "more than %d nodes (or a loop)", AB_MODEL_MAX_NODES);
        st[++sp] = (walk_frame){ch, 0, 0};
    }
    int n = (int)count;
    ab_model *m = c->m;
    m->nodes = alloc(c, c->a, (size_t)n, sizeof *m->nodes);
    c->anode = alloc(c, &c->tmp, (size_t)n, sizeof *c->anode);
    c->depth = alloc(c, &c->tmp, (size_t)n, sizeof *c->depth);
    c->dup = alloc(c, &c->tmp, (size_t)n, 1);
    size_t cap = 16;
    while (cap < (size_t)n * 2)
        cap *= 2;
    c->hmask = cap - 1;
    c->htab = alloc(c, &c->tmp, cap, sizeof *c->htab);
    size_t pcap = cap;
    const struct aiNode **ptab = alloc(c, &c->tmp, pcap, sizeof *ptab);
    if (!m->nodes || !c->anode || !c->depth || !c->dup || !c->htab || !ptab)
        return false;
    /* Pass 2 numbers the nodes depth-first and refuses a node met twice. */
    int k = 0;
    sp = 0;
    st[0] = (walk_frame){root, 0, 0};
    bool pushed = true;
    char buf[MAXLEN];
    while (sp >= 0) {
        walk_frame *f = &st[sp];
        if (pushed) {
            pushed = false;
            int i = k++;
            f->index = i;
            size_t h = ((uintptr_t)f->n >> 4) * 2654435761u;
            for (h &= pcap - 1; ptab[h]; h = (h + 1) & (pcap - 1))
                if (ptab[h] == f->n)
                    return fail(c, AB_E_RANGE, "node '%s' appears twice in the hierarchy",
                                ai_cstr(&f->n->mName, buf));
            ptab[h] = f->n;
            ab_model_node *nd = &m->nodes[i];
            c->anode[i] = f->n;
            nd->name = ai_dup(c, &f->n->mName);
            if (!nd->name)
                return false;
            nd->parent = sp > 0 ? st[sp - 1].index : -1;
            nd->joint = -1;
            c->depth[i] = sp;
            if (!ai_m4_finite(&f->n->mTransformation))
                return fail(c, AB_E_NUMBER, "node '%s' has a non-finite transform", nd->name);
            nd->local = m4_from_ai(&f->n->mTransformation);
            nd->global =
                nd->parent >= 0 ? ab_model_m4_mul(&m->nodes[nd->parent].global, &nd->local) : nd->local;
            if (!m4_finite(&nd->global))
                return fail(c, AB_E_NUMBER, "node '%s' has a transform that overflows", nd->name);
            if (f->n->mNumMeshes > 0) {
                if (!f->n->mMeshes)
                    return fail(c, AB_E_RANGE, "node '%s' has %u meshes but no mesh list",
                                nd->name, f->n->mNumMeshes);
                for (unsigned j = 0; j < f->n->mNumMeshes; j++)
                    if (f->n->mMeshes[j] >= c->sc->mNumMeshes)
                        return fail(c, AB_E_RANGE, "node '%s' refers to mesh %u of %u", nd->name,
                                    f->n->mMeshes[j], c->sc->mNumMeshes);
            }
            size_t hh = hash_str(nd->name) & c->hmask;
            for (;; hh = (hh + 1) & c->hmask) {
                int e = c->htab[hh];
                if (e == 0) {
                    c->htab[hh] = i + 1;
                    break;
                }
                if (strcmp(m->nodes[e - 1].name, nd->name) == 0) {
                    c->dup[e - 1] = c->dup[i] = 1;
                    break;
                }
            }
        }
        if (f->next >= f->n->mNumChildren) {
            sp--;
            continue;
        }
        if (k >= n)
            return fail(c, AB_E_RANGE, "node hierarchy changed while reading it");
        st[sp + 1] = (walk_frame){f->n->mChildren[f->next++], 0, 0};
        sp++;
        pushed = true;
    }
    m->nnodes = k;
    return true;
}

/* ---- meshes: validation ----------------------------------------------------- */

static bool check_mesh(ctx *c, unsigned mi)
{
    const struct aiMesh *me = c->sc->mMeshes[mi];
    char buf[MAXLEN];
    if (!me)
        return fail(c, AB_E_RANGE, "mesh %u is null", mi);
    const char *name = ai_cstr(&me->mName, buf);
    unsigned nv = me->mNumVertices, nf = me->mNumFaces;
    if (nv > AB_MODEL_MAX_VERTICES)
        return fail(c, AB_E_LIMIT, "mesh '%s' has %u vertices (at most %ld)", name, nv,
                    AB_MODEL_MAX_VERTICES);
    if (nf > AB_MODEL_MAX_FACES)
        return fail(c, AB_E_LIMIT, "mesh '%s' has %u faces (at most %ld)", name, nf,
                    AB_MODEL_MAX_FACES);
    if (nv > 0 && !me->mVertices)
        return fail(c, AB_E_RANGE, "mesh '%s' has no vertex positions", name);
    if (nf > 0 && !me->mFaces)
        return fail(c, AB_E_RANGE, "mesh '%s' has %u faces but no face list", name, nf);
    for (unsigned v = 0; v < nv; v++) {
        const struct aiVector3D *p = &me->mVertices[v];
        if (!isfinite(p->x) || !isfinite(p->y) || !isfinite(p->z))
            return fail(c, AB_E_NUMBER, "mesh '%s' vertex %u has a non-finite position", name, v);
    }
    uint8_t *used = alloc(c, &c->tmp, nv, 1);
    if (!used)
        return false;
    long tris = 0, dropped = 0;
    for (unsigned f = 0; f < nf; f++) {
        const struct aiFace *fa = &me->mFaces[f];
        if (fa->mNumIndices > 0 && !fa->mIndices)
            return fail(c, AB_E_RANGE, "mesh '%s' face %u has no index list", name, f);
        for (unsigned i = 0; i < fa->mNumIndices; i++)
            if (fa->mIndices[i] >= nv)
                return fail(c, AB_E_RANGE, "mesh '%s' face %u uses vertex %u of %u", name, f,
                            fa->mIndices[i], nv);
        if (fa->mNumIndices == 3) {
            tris++;
            for (int i = 0; i < 3; i++)
                used[fa->mIndices[i]] = 1;
        } else {
            dropped++;
        }
    }
    /* Assimp itself leaves NaN normals on vertices that only points or lines
     * use; those vertices are never drawn, so only used ones must be finite. */
    if (me->mNormals)
        for (unsigned v = 0; v < nv; v++) {
            const struct aiVector3D *p = &me->mNormals[v];
            if (used[v] && (!isfinite(p->x) || !isfinite(p->y) || !isfinite(p->z)))
                return fail(c, AB_E_NUMBER, "mesh '%s' vertex %u has a non-finite normal", name,
                            v);
        }
    if (me->mTextureCoords[0])
        for (unsigned v = 0; v < nv; v++) {
            const struct aiVector3D *p = &me->mTextureCoords[0][v];
            if (!isfinite(p->x) || !isfinite(p->y))
                return fail(c, AB_E_NUMBER, "mesh '%s' vertex %u has a non-finite UV", name, v);
        }
    if (me->mMaterialIndex >= c->sc->mNumMaterials && c->sc->mNumMaterials > 0)
        return fail(c, AB_E_RANGE, "mesh '%s' uses material %u of %u", name, me->mMaterialIndex,
                    c->sc->mNumMaterials);
    if (me->mNumBones > AB_MODEL_MAX_BONES)
        return fail(c, AB_E_LIMIT, "mesh '%s' has %u bones (at most %d)", name, me->mNumBones,
                    AB_MODEL_MAX_BONES);
    if (me->mNumBones > 0 && !me->mBones)
        return fail(c, AB_E_RANGE, "mesh '%s' has %u bones but no bone list", name, me->mNumBones);
    long total = 0;
    mesh_info *inf = &c->mi[mi];
    inf->ntris = tris;
    inf->dropped = dropped;
    inf->bone_node = alloc(c, &c->tmp, me->mNumBones, sizeof *inf->bone_node);
    if (!inf->bone_node)
        return false;
    for (unsigned b = 0; b < me->mNumBones; b++) {
        const struct aiBone *bo = me->mBones[b];
        char bbuf[MAXLEN];
        if (!bo)
            return fail(c, AB_E_RANGE, "mesh '%s' bone %u is null", name, b);
        const char *bname = ai_cstr(&bo->mName, bbuf);
        if (bo->mNumWeights > 0 && !bo->mWeights)
            return fail(c, AB_E_RANGE, "mesh '%s' bone '%s' has no weight list", name, bname);
        total += (long)bo->mNumWeights;
        if (total > AB_MODEL_MAX_INFLUENCES)
            return fail(c, AB_E_LIMIT, "mesh '%s' has more than %ld bone weights", name,
                        AB_MODEL_MAX_INFLUENCES);
        for (unsigned w = 0; w < bo->mNumWeights; w++) {
            if (bo->mWeights[w].mVertexId >= nv)
                return fail(c, AB_E_RANGE, "mesh '%s' bone '%s' weights vertex %u of %u", name,
                            bname, bo->mWeights[w].mVertexId, nv);
            if (!isfinite(bo->mWeights[w].mWeight))
                return fail(c, AB_E_NUMBER, "mesh '%s' bone '%s' has a non-finite weight", name,
                            bname);
        }
        if (!ai_m4_finite(&bo->mOffsetMatrix))
            return fail(c, AB_E_NUMBER, "mesh '%s' bone '%s' has a non-finite offset matrix",
                        name, bname);
        bool dup = false;
        int node = find_node(c, bname, &dup);
        if (node < 0) {
            /* an exporter that left a bone's node out (a Maya .x export
             * lists a joint3 it has no frame for): its weights go, and
             * vertices with no other stay with the mesh */
            warn(c, "mesh '%s' bone '%s' matches no node: its weights are left out", name, bname);
            inf->bone_node[b] = -1;
            continue;
        }
        if (dup)
            return fail(c, AB_E_DUPLICATE, "mesh '%s' bone '%s' matches more than one node", name,
                        bname);
        inf->bone_node[b] = node;
        c->is_bone[node] = 1;
    }
    return true;
}

static bool check_meshes(ctx *c)
{
    const struct aiScene *sc = c->sc;
    if (sc->mNumMeshes > AB_MODEL_MAX_MESHES)
        return fail(c, AB_E_LIMIT, "%u meshes (at most %d)", sc->mNumMeshes, AB_MODEL_MAX_MESHES);
    if (sc->mNumMeshes > 0 && !sc->mMeshes)
        return fail(c, AB_E_RANGE, "the scene has %u meshes but no mesh list", sc->mNumMeshes);
    if (sc->mNumMaterials > 0 && !sc->mMaterials)
        return fail(c, AB_E_RANGE, "the scene has %u materials but no material list",
                    sc->mNumMaterials);
    c->mi = alloc(c, &c->tmp, sc->mNumMeshes, sizeof *c->mi);
    if (!c->mi)
        return false;
    for (unsigned i = 0; i < sc->mNumMeshes; i++)
        if (!check_mesh(c, i))
            return false;
    return true;
}

/* ---- skeleton ------------------------------------------------------------------ */

/* With no skinned mesh, the nodes the clips animate are the bones. */
static void bones_from_clips(ctx *c)
{
    const struct aiScene *sc = c->sc;
    if (sc->mNumAnimations == 0 || !sc->mAnimations || sc->mNumAnimations > AB_MODEL_MAX_CLIPS)
        return;
    char buf[MAXLEN];
    for (unsigned i = 0; i < sc->mNumAnimations; i++) {
        const struct aiAnimation *an = sc->mAnimations[i];
        if (!an || !an->mChannels || an->mNumChannels > AB_MODEL_MAX_NODES)
            continue;
        for (unsigned k = 0; k < an->mNumChannels; k++) {
            if (!an->mChannels[k])
                continue;
            int node = find_node(c, ai_cstr(&an->mChannels[k]->mNodeName, buf), NULL);
            if (node >= 0)
                c->is_bone[node] = 1;
        }
    }
}

static int lca(const ctx *c, int a, int b)
{
    const ab_model_node *nd = c->m->nodes;
    while (c->depth[a] > c->depth[b])
        a = nd[a].parent;
    while (c->depth[b] > c->depth[a])
        b = nd[b].parent;
    while (a != b) {
        a = nd[a].parent;
        b = nd[b].parent;
    }
    return a;
}

static bool build_skeleton(ctx *c)
{
    ab_model *m = c->m;
    int n = m->nnodes;
    int root = -1;
    for (int i = 0; i < n; i++)
        if (c->is_bone[i])
            root = root < 0 ? i : lca(c, root, i);
    m->root_m4 = ab_model_m4_identity();
    m->root_xform = ab_xform_identity();
    c->root_inv = ab_model_m4_identity();
    c->root_inv_ok = true;
    c->node_joint = alloc(c, &c->tmp, (size_t)n, sizeof *c->node_joint);
    if (!c->node_joint)
        return false;
    for (int i = 0; i < n; i++)
        c->node_joint[i] = -1;
    if (root < 0)
        return true;
    /* has[i]: node i is a bone or has a bone below it. */
    uint8_t *has = alloc(c, &c->tmp, (size_t)n, 1);
    if (!has)
        return false;
    for (int i = n - 1; i >= 0; i--) {
        has[i] |= c->is_bone[i];
        if (has[i] && m->nodes[i].parent >= 0)
            has[m->nodes[i].parent] = 1;
    }
    int end = root + 1;
    while (end < n && c->depth[end] > c->depth[root])
        end++;
    int count = 0;
    for (int i = root; i < end; i++)
        if (i == root || has[i])
            count++;
    if (count > AB_SKEL_MAX_JOINTS)
        return fail(c, AB_E_LIMIT, "the skeleton has %d joints (at most %d)", count,
                    AB_SKEL_MAX_JOINTS);
    ab_joint *j = alloc(c, c->a, (size_t)count, sizeof *j);
    m->joint_node = alloc(c, c->a, (size_t)count, sizeof *m->joint_node);
    if (!j || !m->joint_node)
        return false;
    int k = 0;
    for (int i = root; i < end; i++) {
        if (i != root && !has[i])
            continue;
        ab_model_node *nd = &m->nodes[i];
        ab_joint *jt = &j[k];
        c->node_joint[i] = k;
        nd->joint = k;
        m->joint_node[k] = i;
        if (nd->name[0] == '\0') {
            char nb[32];
            snprintf(nb, sizeof nb, "joint%d", k);
            jt->name = ab_arena_strdup(c->a, nb);
            if (!jt->name)
                return nomem(c);
        } else {
            jt->name = nd->name;
        }
        jt->parent = i == root ? -1 : c->node_joint[nd->parent];
        ab_xform x;
        if (ab_model_m4_decompose(&nd->local, &x) > SHEAR_TOL)
            warn(c, "node '%s' has shear; its rest transform is approximated", nd->name);
        jt->offset = x.t;
        jt->rest_rot = x.r;
        jt->rest_scale = x.s;
        static const uint8_t root_ch[6] = {AB_CH_XPOS, AB_CH_YPOS, AB_CH_ZPOS,
                                           AB_CH_ZROT, AB_CH_YROT, AB_CH_XROT};
        if (i == root) {
            jt->nchan = 6;
            memcpy(jt->chan, root_ch, 6);
        } else {
            jt->nchan = 3;
            memcpy(jt->chan, root_ch + 3, 3);
        }
        k++;
    }
    for (int a = 0; a < count; a++)
        for (int b = 0; b < a; b++)
            if (strcmp(j[a].name, j[b].name) == 0)
                return fail(c, AB_E_DUPLICATE, "two skeleton joints are called '%s'", j[a].name);
    m->skel.count = count;
    m->skel.joints = j;
    ab_skel_index_channels(&m->skel);
    /* The chain above the root: every ancestor, scene root first. */
    int nchain = c->depth[root];
    m->chain = alloc(c, c->a, (size_t)nchain, sizeof *m->chain);
    if (!m->chain)
        return false;
    for (int p = m->nodes[root].parent, q = nchain - 1; p >= 0; p = m->nodes[p].parent, q--)
        m->chain[q] = p;
    m->nchain = nchain;
    if (nchain > 0) {
        m->root_m4 = m->nodes[m->nodes[root].parent].global;
        if (ab_model_m4_decompose(&m->root_m4, &m->root_xform) > SHEAR_TOL)
            warn(c, "the transform above the skeleton root has shear; root_xform approximates it");
        c->root_inv_ok = ab_model_m4_inverse(&m->root_m4, &c->root_inv);
    }
    c->rest_model = alloc(c, &c->tmp, (size_t)count, sizeof *c->rest_model);
    ab_xform *rest = alloc(c, &c->tmp, (size_t)count, sizeof *rest);
    if (!c->rest_model || !rest)
        return false;
    ab_pose_rest(&m->skel, rest);
    ab_pose_to_model(&m->skel, rest, NULL, c->rest_model);
    for (int i = 0; i < count; i++)
        if (!ab_v3_finite(c->rest_model[i].t))
            return fail(c, AB_E_NUMBER, "joint '%s' has a rest position that overflows",
                        j[i].name);
    return true;
}

/* ---- bind pose ------------------------------------------------------------------- */

/* Where a skinned mesh's vertices sit at bind time, in file space: the
 * matrix B with bone global (bind) = B * offset^-1. When the rest pose is the
 * bind pose, every bone gives the same B = global * offset and that is it.
 * Otherwise the format's convention decides. glTF: Assimp passes the inverse
 * bind matrices through and the skinned mesh's node is ignored; the matrices
 * are taken relative to the skeleton root's parent (B = root_m4), which is
 * how Blender reads them (RobotExpressive's bind pose then matches Blender's
 * FBX export of it). FBX, Collada and the rest bind in the mesh node's space. */
static ab_model_m4 bind_space_file(const ctx *c, int node, unsigned src)
{
    const ab_model *m = c->m;
    const struct aiMesh *me = c->sc->mMeshes[src];
    const mesh_info *inf = &c->mi[src];
    unsigned first = 0;
    while (first < me->mNumBones && inf->bone_node[first] < 0)
        first++;
    if (first == me->mNumBones)
        return m->nodes[node].global;
    ab_model_m4 b0, off = m4_from_ai(&me->mBones[first]->mOffsetMatrix);
    b0 = ab_model_m4_mul(&m->nodes[inf->bone_node[first]].global, &off);
    double scale = 0, dev = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 4; j++)
            scale = fmax(scale, fabs(b0.m[i][j]));
    for (unsigned b = first + 1; b < me->mNumBones && dev <= 1e-4 * scale; b++) {
        if (inf->bone_node[b] < 0)
            continue;
        off = m4_from_ai(&me->mBones[b]->mOffsetMatrix);
        ab_model_m4 bb = ab_model_m4_mul(&m->nodes[inf->bone_node[b]].global, &off);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 4; j++)
                dev = fmax(dev, fabs(bb.m[i][j] - b0.m[i][j]));
    }
    if (isfinite(dev) && dev <= 1e-4 * scale)
        return b0;
    if (strstr(m->format, "glTF"))
        return m->root_m4;
    return m->nodes[node].global;
}

/* The bind pose from the inverse bind matrices: a bone's model transform at
 * bind time is bind_space * offset^-1 (the first mesh instance that binds it
 * wins); joints no mesh binds keep their node transform relative to their
 * parent. */
static bool build_bind(ctx *c)
{
    ab_model *m = c->m;
    int n = m->skel.count;
    if (n == 0)
        return true;
    ab_model_m4 *g = alloc(c, &c->tmp, (size_t)n, sizeof *g);
    uint8_t *have = alloc(c, &c->tmp, (size_t)n, 1);
    m->bind_local = alloc(c, c->a, (size_t)n, sizeof *m->bind_local);
    c->bind_model = alloc(c, &c->tmp, (size_t)n, sizeof *c->bind_model);
    if (!g || !have || !m->bind_local || !c->bind_model)
        return false;
    for (int i = 0; c->root_inv_ok && i < m->nnodes; i++) {
        const struct aiNode *an = c->anode[i];
        for (unsigned k = 0; k < an->mNumMeshes; k++) {
            const struct aiMesh *me = c->sc->mMeshes[an->mMeshes[k]];
            const mesh_info *inf = &c->mi[an->mMeshes[k]];
            if (me->mNumBones == 0)
                continue;
            ab_model_m4 bf = bind_space_file(c, i, an->mMeshes[k]);
            ab_model_m4 space = ab_model_m4_mul(&c->root_inv, &bf);
            for (unsigned b = 0; b < me->mNumBones; b++) {
                if (inf->bone_node[b] < 0)
                    continue;
                int j = c->node_joint[inf->bone_node[b]];
                ab_model_m4 off = m4_from_ai(&me->mBones[b]->mOffsetMatrix), inv;
                if (have[j] || !ab_model_m4_inverse(&off, &inv))
                    continue;
                g[j] = ab_model_m4_mul(&space, &inv);
                have[j] = m4_finite(&g[j]);
            }
        }
    }
    for (int j = 0; j < n; j++) {
        int p = m->skel.joints[j].parent;
        const ab_model_m4 *local = &m->nodes[m->joint_node[j]].local;
        ab_model_m4 pinv;
        if (!have[j])
            g[j] = p >= 0 ? ab_model_m4_mul(&g[p], local) : *local;
        if (p < 0) {
            ab_model_m4_decompose(&g[j], &m->bind_local[j]);
        } else if (ab_model_m4_inverse(&g[p], &pinv)) {
            ab_model_m4 l = ab_model_m4_mul(&pinv, &g[j]);
            ab_model_m4_decompose(&l, &m->bind_local[j]);
        } else {
            ab_model_m4_decompose(local, &m->bind_local[j]);
        }
        if (!ab_v3_finite(m->bind_local[j].t))
            return fail(c, AB_E_NUMBER, "joint '%s' has a bind pose that overflows",
                        m->skel.joints[j].name);
    }
    if (c->flags & AB_MODEL_BIND_REST) {
        for (int j = 0; j < n; j++) {
            ab_joint *jt = &m->skel.joints[j];
            jt->offset = m->bind_local[j].t;
            jt->rest_rot = m->bind_local[j].r;
            jt->rest_scale = m->bind_local[j].s;
        }
        ab_pose_to_model(&m->skel, m->bind_local, NULL, c->rest_model);
    }
    ab_pose_to_model(&m->skel, m->bind_local, NULL, c->bind_model);
    double extent = 0, dev = 0;
    for (int j = 0; j < n; j++) {
        extent = fmax(extent, ab_v3_dist(c->rest_model[j].t, c->rest_model[0].t));
        dev = fmax(dev, ab_v3_dist(c->rest_model[j].t, c->bind_model[j].t));
    }
    m->bind_dev = extent > 0 ? dev / extent : dev;
    return true;
}

/* ---- meshes: instances ------------------------------------------------------------ */

typedef struct infl {
    int joint;
    double w;
} infl;

static int cmp_joint(const void *a, const void *b)
{
    const infl *x = a, *y = b;
    return (x->joint > y->joint) - (x->joint < y->joint);
}

static int cmp_weight(const void *a, const void *b)
{
    const infl *x = a, *y = b;
    if (x->w != y->w)
        return x->w < y->w ? 1 : -1;
    return (x->joint > y->joint) - (x->joint < y->joint);
}

static bool skin_weights(ctx *c, const struct aiMesh *me, const mesh_info *inf, ab_model_mesh *out)
{
    long nv = out->nverts;
    ab_arena_mark mark = ab_arena_save(&c->tmp);
    long *start = alloc(c, &c->tmp, (size_t)nv + 1, sizeof *start);
    if (!start)
        return false;
    long total = 0;
    for (unsigned b = 0; b < me->mNumBones; b++)
        for (unsigned w = 0; inf->bone_node[b] >= 0 && w < me->mBones[b]->mNumWeights; w++)
            start[me->mBones[b]->mWeights[w].mVertexId + 1]++;
    for (long v = 0; v < nv; v++)
        start[v + 1] += start[v];
    total = start[nv];
    infl *list = alloc(c, &c->tmp, (size_t)total, sizeof *list);
    long *fill = alloc(c, &c->tmp, (size_t)nv, sizeof *fill);
    if (!list || !fill)
        return false;
    bool negative = false;
    for (unsigned b = 0; b < me->mNumBones; b++) {
        const struct aiBone *bo = me->mBones[b];
        if (inf->bone_node[b] < 0)
            continue;
        int joint = c->node_joint[inf->bone_node[b]];
        for (unsigned w = 0; w < bo->mNumWeights; w++) {
            unsigned v = bo->mWeights[w].mVertexId;
            list[start[v] + fill[v]++] = (infl){joint, bo->mWeights[w].mWeight};
        }
    }
    for (long v = 0; v < nv; v++) {
        infl *l = list + start[v];
        long n = start[v + 1] - start[v], k = 0;
        for (long i = 0; i < n; i++) {
            if (l[i].w > 0)
                l[k++] = l[i];
            else if (l[i].w < 0)
                negative = true;
        }
        n = k;
        if (n > 1) {
            qsort(l, (size_t)n, sizeof *l, cmp_joint);
            k = 0;
            for (long i = 0; i < n; i++) {
                if (k > 0 && l[k - 1].joint == l[i].joint)
                    l[k - 1].w += l[i].w;
                else
                    l[k++] = l[i];
            }
            n = k;
            qsort(l, (size_t)n, sizeof *l, cmp_weight);
        }
        if (n > 0) {
            double raw = 0.0;
            for (long i = 0; i < n; i++)
                raw += l[i].w;
            if (out->wsum_max == 0 || raw < out->wsum_min)
                out->wsum_min = (float)raw;
            if (raw > out->wsum_max)
                out->wsum_max = (float)raw;
        }
        if (n > AB_MODEL_WEIGHTS) {
            out->nover++;
            n = AB_MODEL_WEIGHTS;
        }
        double sum = 0.0;
        for (long i = 0; i < n; i++)
            sum += l[i].w;
        uint16_t *jo = out->joints + v * AB_MODEL_WEIGHTS;
        float *wo = out->weights + v * AB_MODEL_WEIGHTS;
        if (!(sum > 0.0) || !isfinite(sum)) {
            jo[0] = (uint16_t)out->rigid_joint;
            wo[0] = 1.0f;
            out->nrigid++;
            continue;
        }
        for (long i = 0; i < n; i++) {
            jo[i] = (uint16_t)l[i].joint;
            wo[i] = (float)(l[i].w / sum);
        }
    }
    if (negative)
        warn(c, "mesh '%s' has negative bone weights; they are ignored", out->name);
    ab_arena_restore(&c->tmp, mark);
    return true;
}

static bool mesh_color(ctx *c, const struct aiMesh *me, ab_model_mesh *out)
{
    if (c->sc->mNumMaterials == 0 || me->mMaterialIndex >= c->sc->mNumMaterials)
        return true;
    const struct aiMaterial *mat = c->sc->mMaterials[me->mMaterialIndex];
    if (!mat)
        return fail(c, AB_E_RANGE, "material %u is null", me->mMaterialIndex);
    struct aiColor4D col;
    if (aiGetMaterialColor(mat, AI_MATKEY_BASE_COLOR, &col) != aiReturn_SUCCESS &&
        aiGetMaterialColor(mat, AI_MATKEY_COLOR_DIFFUSE, &col) != aiReturn_SUCCESS)
        return true;
    if (!isfinite(col.r) || !isfinite(col.g) || !isfinite(col.b) || !isfinite(col.a))
        return fail(c, AB_E_NUMBER, "mesh '%s' has a non-finite material color", out->name);
    out->has_color = true;
    out->color[0] = col.r;
    out->color[1] = col.g;
    out->color[2] = col.b;
    out->color[3] = col.a;
    return true;
}

static bool build_instance(ctx *c, int node, unsigned src, ab_model_mesh *out)
{
    const struct aiMesh *me = c->sc->mMeshes[src];
    const mesh_info *inf = &c->mi[src];
    ab_model *m = c->m;
    long nv = me->mNumVertices;
    out->name = ai_dup(c, &me->mName);
    if (!out->name)
        return false;
    out->node = node;
    out->source = (int)src;
    out->nverts = nv;
    out->ntris = inf->ntris;
    out->dropped_faces = inf->dropped;
    out->to_file = m->nodes[node].global;
    out->to_model = ab_model_m4_mul(&c->root_inv, &out->to_file);
    ab_model_m4 bf = bind_space_file(c, node, src);
    out->bind_space = ab_model_m4_mul(&c->root_inv, &bf);
    out->pos = alloc(c, c->a, (size_t)nv * 3, sizeof(float));
    out->idx = alloc(c, c->a, (size_t)inf->ntris * 3, sizeof(uint32_t));
    if (!out->pos || !out->idx)
        return false;
    for (long v = 0; v < nv; v++) {
        out->pos[v * 3] = me->mVertices[v].x;
        out->pos[v * 3 + 1] = me->mVertices[v].y;
        out->pos[v * 3 + 2] = me->mVertices[v].z;
    }
    if (me->mNormals) {
        out->nrm = alloc(c, c->a, (size_t)nv * 3, sizeof(float));
        if (!out->nrm)
            return false;
        for (long v = 0; v < nv; v++) {
            /* Files need not store unit normals (OBJ's vn, for one); the
             * model promises unit length or zero, so normalise in double,
             * where no float's square overflows or vanishes. */
            const struct aiVector3D *p = &me->mNormals[v];
            double x = p->x, y = p->y, z = p->z, len = sqrt(x * x + y * y + z * z);
            if (!(len > 0) || !isfinite(len))
                continue; /* an unused vertex (see check_mesh): left zero */
            out->nrm[v * 3] = (float)(x / len);
            out->nrm[v * 3 + 1] = (float)(y / len);
            out->nrm[v * 3 + 2] = (float)(z / len);
        }
    }
    if (me->mTextureCoords[0]) {
        out->uv = alloc(c, c->a, (size_t)nv * 2, sizeof(float));
        if (!out->uv)
            return false;
        for (long v = 0; v < nv; v++) {
            out->uv[v * 2] = me->mTextureCoords[0][v].x;
            out->uv[v * 2 + 1] = me->mNumUVComponents[0] >= 2 ? me->mTextureCoords[0][v].y : 0.0f;
        }
    }
    long t = 0;
    for (unsigned f = 0; f < me->mNumFaces; f++) {
        const struct aiFace *fa = &me->mFaces[f];
        if (fa->mNumIndices != 3)
            continue;
        for (int i = 0; i < 3; i++)
            out->idx[t * 3 + i] = fa->mIndices[i];
        t++;
    }
    if (inf->dropped > 0)
        warn(c, "mesh '%s': %ld point or line faces left out", out->name, inf->dropped);
    if (!mesh_color(c, me, out))
        return false;
    out->rigid_joint = -1;
    for (int p = node; p >= 0 && out->rigid_joint < 0; p = m->nodes[p].parent)
        out->rigid_joint = c->node_joint[p];
    if (me->mNumBones > 0) {
        out->binding = AB_MODEL_SKINNED;
        if (out->rigid_joint < 0)
            out->rigid_joint = 0;
    } else {
        out->binding = out->rigid_joint >= 0 ? AB_MODEL_RIGID : AB_MODEL_STATIC;
    }
    if (out->binding == AB_MODEL_STATIC)
        return true;
    int nj = m->skel.count;
    out->joints = alloc(c, c->a, (size_t)nv * AB_MODEL_WEIGHTS, sizeof(uint16_t));
    out->weights = alloc(c, c->a, (size_t)nv * AB_MODEL_WEIGHTS, sizeof(float));
    out->inv_bind = alloc(c, c->a, (size_t)nj, sizeof *out->inv_bind);
    if (!out->joints || !out->weights || !out->inv_bind)
        return false;
    /* A rigid part follows its joint from the rest pose it was placed in; a
     * skinned mesh's other joints sit where its bind pose has them. */
    const ab_xform *pose = out->binding == AB_MODEL_RIGID ? c->rest_model : c->bind_model;
    for (int j = 0; j < nj; j++) {
        ab_model_m4 jm = ab_model_m4_from_xform(pose[j]), ji;
        /* A joint with zero rest scale has no inverse: treat it as identity. */
        out->inv_bind[j] = ab_model_m4_inverse(&jm, &ji) ? ab_model_m4_mul(&ji, &out->bind_space)
                                                          : out->bind_space;
    }
    if (out->binding == AB_MODEL_RIGID) {
        for (long v = 0; v < nv; v++) {
            out->joints[v * AB_MODEL_WEIGHTS] = (uint16_t)out->rigid_joint;
            out->weights[v * AB_MODEL_WEIGHTS] = 1.0f;
        }
        return true;
    }
    uint8_t *seen = alloc(c, &c->tmp, (size_t)nj, 1);
    if (!seen)
        return false;
    for (unsigned b = 0; b < me->mNumBones; b++) {
        if (inf->bone_node[b] < 0)
            continue;
        int j = c->node_joint[inf->bone_node[b]];
        if (!seen[j]) {
            seen[j] = 1;
            out->inv_bind[j] = m4_from_ai(&me->mBones[b]->mOffsetMatrix);
        }
    }
    return skin_weights(c, me, inf, out);
}

static bool build_meshes(ctx *c)
{
    ab_model *m = c->m;
    long count = 0, verts = 0, tris = 0;
    for (int i = 0; i < m->nnodes; i++) {
        const struct aiNode *an = c->anode[i];
        for (unsigned k = 0; k < an->mNumMeshes; k++) {
            unsigned s = an->mMeshes[k];
            if (c->mi[s].ntris == 0)
                continue;
            if (++count > AB_MODEL_MAX_MESHES)
                return fail(c, AB_E_LIMIT, "more than %d mesh instances", AB_MODEL_MAX_MESHES);
            verts += c->sc->mMeshes[s]->mNumVertices;
            tris += c->mi[s].ntris;
            if (verts > AB_MODEL_MAX_TOTAL || tris > AB_MODEL_MAX_TOTAL)
                return fail(c, AB_E_LIMIT, "mesh instances hold more than %ld vertices or triangles",
                            AB_MODEL_MAX_TOTAL);
        }
    }
    if (count > 0 && !c->root_inv_ok)
        return fail(c, AB_E_RANGE, "the transform above the skeleton root is singular");
    m->meshes = alloc(c, c->a, (size_t)count, sizeof *m->meshes);
    if (!m->meshes)
        return false;
    int k = 0;
    for (int i = 0; i < m->nnodes; i++) {
        const struct aiNode *an = c->anode[i];
        for (unsigned j = 0; j < an->mNumMeshes; j++) {
            unsigned s = an->mMeshes[j];
            if (c->mi[s].ntris == 0)
                continue;
            ab_arena_mark mark = ab_arena_save(&c->tmp);
            if (!build_instance(c, i, s, &m->meshes[k++]))
                return false;
            ab_arena_restore(&c->tmp, mark);
        }
    }
    m->nmeshes = k;
    return true;
}

static bool build_world(ctx *c)
{
    ab_model *m = c->m;
    long verts = 0, tris = 0;
    for (int i = 0; i < m->nnodes; i++)
        for (unsigned k = 0; k < c->anode[i]->mNumMeshes; k++) {
            unsigned s = c->anode[i]->mMeshes[k];
            if (c->mi[s].ntris == 0)
                continue;
            verts += c->sc->mMeshes[s]->mNumVertices;
            tris += c->mi[s].ntris;
            if (verts > AB_MODEL_MAX_TOTAL || tris > AB_MODEL_MAX_TOTAL)
                return fail(c, AB_E_LIMIT, "the scene holds more than %ld vertices or triangles",
                            AB_MODEL_MAX_TOTAL);
        }
    ab_model_tris *w = &m->world;
    w->pos = alloc(c, c->a, (size_t)verts * 3, sizeof(float));
    w->idx = alloc(c, c->a, (size_t)tris * 3, sizeof(uint32_t));
    if (!w->pos || !w->idx)
        return false;
    long v0 = 0, t = 0;
    bool first = true;
    for (int i = 0; i < m->nnodes; i++) {
        const ab_model_m4 *g = &m->nodes[i].global;
        for (unsigned k = 0; k < c->anode[i]->mNumMeshes; k++) {
            unsigned s = c->anode[i]->mMeshes[k];
            const struct aiMesh *me = c->sc->mMeshes[s];
            if (c->mi[s].ntris == 0)
                continue;
            for (unsigned v = 0; v < me->mNumVertices; v++) {
                const struct aiVector3D *p = &me->mVertices[v];
                ab_v3 q = ab_model_m4_point(g, ab_v3_make(p->x, p->y, p->z));
                float *o = w->pos + (v0 + v) * 3;
                o[0] = (float)q.x;
                o[1] = (float)q.y;
                o[2] = (float)q.z;
                if (!isfinite(o[0]) || !isfinite(o[1]) || !isfinite(o[2]))
                    return fail(c, AB_E_NUMBER, "node '%s': a vertex overflows in file space",
                                m->nodes[i].name);
                ab_v3 f = ab_v3_make(o[0], o[1], o[2]);
                if (first) {
                    w->min = w->max = f;
                    first = false;
                }
                w->min = ab_v3_make(fmin(w->min.x, f.x), fmin(w->min.y, f.y), fmin(w->min.z, f.z));
                w->max = ab_v3_make(fmax(w->max.x, f.x), fmax(w->max.y, f.y), fmax(w->max.z, f.z));
            }
            for (unsigned f = 0; f < me->mNumFaces; f++) {
                const struct aiFace *fa = &me->mFaces[f];
                if (fa->mNumIndices != 3)
                    continue;
                for (int j = 0; j < 3; j++)
                    w->idx[t * 3 + j] = (uint32_t)(v0 + fa->mIndices[j]);
                t++;
            }
            v0 += me->mNumVertices;
        }
    }
    w->nverts = v0;
    w->ntris = t;
    return true;
}

/* ---- clips -------------------------------------------------------------------- */

static bool check_time(ctx *c, const char *clip, const char *node, double t, double prev, long i)
{
    if (!isfinite(t) || fabs(t) > AB_MODEL_MAX_TICKS)
        return fail(c, AB_E_NUMBER, "clip '%s' node '%s': key %ld has a bad time", clip, node, i);
    if (i > 0 && t < prev)
        return fail(c, AB_E_RANGE, "clip '%s' node '%s': key %ld goes back in time", clip, node, i);
    return true;
}

static bool read_vkeys(ctx *c, const char *clip, const char *node, const struct aiVectorKey *k,
                       unsigned n, long *count, ab_model_vkey **out)
{
    if (n > AB_MODEL_MAX_KEYS)
        return fail(c, AB_E_LIMIT, "clip '%s' node '%s': %u keys (at most %ld)", clip, node, n,
                    AB_MODEL_MAX_KEYS);
    if (n > 0 && !k)
        return fail(c, AB_E_RANGE, "clip '%s' node '%s': %u keys but no key list", clip, node, n);
    ab_model_vkey *o = alloc(c, c->a, n, sizeof *o);
    if (!o)
        return false;
    for (unsigned i = 0; i < n; i++) {
        if (!check_time(c, clip, node, k[i].mTime, i ? k[i - 1].mTime : 0, (long)i))
            return false;
        const struct aiVector3D *v = &k[i].mValue;
        if (!isfinite(v->x) || !isfinite(v->y) || !isfinite(v->z))
            return fail(c, AB_E_NUMBER, "clip '%s' node '%s': key %u has a non-finite value", clip,
                        node, i);
        o[i] = (ab_model_vkey){k[i].mTime, {v->x, v->y, v->z}};
    }
    *count = n;
    *out = o;
    return true;
}

static bool read_qkeys(ctx *c, const char *clip, const char *node, const struct aiQuatKey *k,
                       unsigned n, long *count, ab_model_qkey **out)
{
    if (n > AB_MODEL_MAX_KEYS)
        return fail(c, AB_E_LIMIT, "clip '%s' node '%s': %u keys (at most %ld)", clip, node, n,
                    AB_MODEL_MAX_KEYS);
    if (n > 0 && !k)
        return fail(c, AB_E_RANGE, "clip '%s' node '%s': %u keys but no key list", clip, node, n);
    ab_model_qkey *o = alloc(c, c->a, n, sizeof *o);
    if (!o)
        return false;
    for (unsigned i = 0; i < n; i++) {
        if (!check_time(c, clip, node, k[i].mTime, i ? k[i - 1].mTime : 0, (long)i))
            return false;
        const struct aiQuaternion *q = &k[i].mValue;
        ab_quat r = {q->x, q->y, q->z, q->w};
        double len = sqrt(ab_quat_dot(r, r));
        if (!isfinite(len) || !(len > 1e-6))
            return fail(c, AB_E_NUMBER, "clip '%s' node '%s': rotation key %u is not a rotation",
                        clip, node, i);
        o[i] = (ab_model_qkey){k[i].mTime, ab_quat_norm(r)};
    }
    *count = n;
    *out = o;
    return true;
}

static bool clip_name_taken(const ab_model *m, int upto, const char *name)
{
    for (int i = 0; i < upto; i++)
        if (strcmp(m->clips[i].name, name) == 0)
            return true;
    return false;
}

static bool unique_clip_name(ctx *c, int i, const char *base)
{
    ab_model *m = c->m;
    char buf[MAXLEN + 64];
    if (base[0] == '\0') {
        snprintf(buf, sizeof buf, "clip%d", i);
        base = buf;
    }
    if (!clip_name_taken(m, i, base)) {
        m->clips[i].name = base == buf ? ab_arena_strdup(c->a, buf) : base;
        return m->clips[i].name ? true : nomem(c);
    }
    char cand[MAXLEN + 96];
    for (int k = 0;; k++) {
        if (k == 0)
            snprintf(cand, sizeof cand, "%s.%d", base, i);
        else
            snprintf(cand, sizeof cand, "%s.%d.%d", base, i, k);
        if (!clip_name_taken(m, i, cand))
            break;
    }
    m->clips[i].name = ab_arena_strdup(c->a, cand);
    return m->clips[i].name ? true : nomem(c);
}

static bool build_clip(ctx *c, int ci, const int *chain_pos)
{
    ab_model *m = c->m;
    const struct aiAnimation *an = c->sc->mAnimations[ci];
    ab_model_clip *cl = &m->clips[ci];
    if (!an)
        return fail(c, AB_E_RANGE, "clip %d is null", ci);
    char *raw = ai_dup(c, &an->mName);
    if (!raw || !unique_clip_name(c, ci, raw))
        return false;
    const char *name = cl->name;
    if (!isfinite(an->mDuration) || an->mDuration < 0 || an->mDuration > AB_MODEL_MAX_TICKS)
        return fail(c, AB_E_RANGE, "clip '%s' has a bad duration (%g ticks)", name, an->mDuration);
    if (!isfinite(an->mTicksPerSecond) || an->mTicksPerSecond < 0 || an->mTicksPerSecond > 1e9)
        return fail(c, AB_E_RANGE, "clip '%s' has a bad rate (%g ticks per second)", name,
                    an->mTicksPerSecond);
    cl->duration = an->mDuration;
    cl->tps_defaulted = !(an->mTicksPerSecond > 0);
    cl->ticks_per_second = cl->tps_defaulted ? AB_MODEL_DEFAULT_TPS : an->mTicksPerSecond;
    /* Assimp derives a BVH's rate from its frame time in float (120.00048);
     * a rate that close to a whole number is that number. */
    double whole = round(cl->ticks_per_second);
    if (whole > 0 && fabs(cl->ticks_per_second - whole) <= 1e-5 * whole)
        cl->ticks_per_second = whole;
    if (an->mNumChannels > AB_MODEL_MAX_NODES)
        return fail(c, AB_E_LIMIT, "clip '%s' has %u channels (at most %d)", name,
                    an->mNumChannels, AB_MODEL_MAX_NODES);
    if (an->mNumChannels > 0 && !an->mChannels)
        return fail(c, AB_E_RANGE, "clip '%s' has %u channels but no channel list", name,
                    an->mNumChannels);
    cl->joint_track = alloc(c, c->a, (size_t)m->skel.count, sizeof *cl->joint_track);
    cl->chain_track = alloc(c, c->a, (size_t)m->nchain, sizeof *cl->chain_track);
    cl->tracks = alloc(c, c->a, an->mNumChannels, sizeof *cl->tracks);
    if (!cl->joint_track || !cl->chain_track || !cl->tracks)
        return false;
    for (int j = 0; j < m->skel.count; j++)
        cl->joint_track[j] = -1;
    for (int j = 0; j < m->nchain; j++)
        cl->chain_track[j] = -1;
    char buf[MAXLEN];
    int unknown = 0, repeated = 0;
    for (unsigned k = 0; k < an->mNumChannels; k++) {
        const struct aiNodeAnim *ch = an->mChannels[k];
        if (!ch)
            return fail(c, AB_E_RANGE, "clip '%s' channel %u is null", name, k);
        const char *nn = ai_cstr(&ch->mNodeName, buf);
        int node = find_node(c, nn, NULL);
        if (node < 0) {
            unknown++;
            continue;
        }
        int joint = c->node_joint[node], cp = chain_pos[node];
        if (joint < 0 && cp < 0) {
            cl->nignored++;
            continue;
        }
        int *slot = joint >= 0 ? &cl->joint_track[joint] : &cl->chain_track[cp];
        if (*slot >= 0) {
            repeated++;
            continue;
        }
        ab_model_track *tr = &cl->tracks[cl->ntracks];
        tr->node = node;
        if (!read_vkeys(c, name, nn, ch->mPositionKeys, ch->mNumPositionKeys, &tr->npos, &tr->pos) ||
            !read_qkeys(c, name, nn, ch->mRotationKeys, ch->mNumRotationKeys, &tr->nrot, &tr->rot) ||
            !read_vkeys(c, name, nn, ch->mScalingKeys, ch->mNumScalingKeys, &tr->nscale,
                        &tr->scale))
            return false;
        *slot = cl->ntracks++;
        if (joint < 0)
            cl->chain_animated = true;
    }
    if (unknown > 0)
        warn(c, "clip '%s': %d channels name no node; ignored", name, unknown);
    if (repeated > 0)
        warn(c, "clip '%s': %d nodes have more than one channel; the first is used", name,
             repeated);
    return true;
}

static bool build_clips(ctx *c)
{
    const struct aiScene *sc = c->sc;
    ab_model *m = c->m;
    if (sc->mNumAnimations > AB_MODEL_MAX_CLIPS)
        return fail(c, AB_E_LIMIT, "%u clips (at most %d)", sc->mNumAnimations, AB_MODEL_MAX_CLIPS);
    if (sc->mNumAnimations > 0 && !sc->mAnimations)
        return fail(c, AB_E_RANGE, "the scene has %u clips but no clip list", sc->mNumAnimations);
    int *chain_pos = alloc(c, &c->tmp, (size_t)m->nnodes, sizeof *chain_pos);
    m->clips = alloc(c, c->a, sc->mNumAnimations, sizeof *m->clips);
    if (!chain_pos || !m->clips)
        return false;
    for (int i = 0; i < m->nnodes; i++)
        chain_pos[i] = -1;
    for (int i = 0; i < m->nchain; i++)
        chain_pos[m->chain[i]] = i;
    for (unsigned i = 0; i < sc->mNumAnimations; i++) {
        if (!build_clip(c, (int)i, chain_pos))
            return false;
        m->nclips = (int)i + 1;
    }
    return true;
}

/* ---- metadata ------------------------------------------------------------------ */

static bool meta_number(const struct aiMetadataEntry *e, double *out)
{
    switch (e->mType) {
    case AI_INT32: *out = *(const int32_t *)e->mData; return true;
    case AI_UINT64: *out = (double)*(const uint64_t *)e->mData; return true;
    case AI_FLOAT: *out = *(const float *)e->mData; return true;
    case AI_DOUBLE: *out = *(const double *)e->mData; return true;
    default: return false;
    }
}

static bool read_meta(ctx *c)
{
    ab_model *m = c->m;
    const struct aiMetadata *md = c->sc->mMetaData;
    m->format = "";
    m->up_axis = -1;
    if (md && md->mNumProperties > 0) {
        if (md->mNumProperties > MAX_META)
            return fail(c, AB_E_LIMIT, "%u metadata entries (at most %d)", md->mNumProperties,
                        MAX_META);
        if (!md->mKeys || !md->mValues)
            return fail(c, AB_E_RANGE, "metadata without keys or values");
        char buf[MAXLEN];
        for (unsigned i = 0; i < md->mNumProperties; i++) {
            const char *key = ai_cstr(&md->mKeys[i], buf);
            const struct aiMetadataEntry *e = &md->mValues[i];
            double v;
            if (!e->mData)
                continue;
            if (strcmp(key, "UnitScaleFactor") == 0 && meta_number(e, &v) && isfinite(v) && v > 0)
                m->unit_scale_factor = v;
            else if (strcmp(key, "UpAxis") == 0 && meta_number(e, &v) && v >= 0 && v <= 2)
                m->up_axis = (int)v;
            else if (strcmp(key, "UpAxisSign") == 0 && meta_number(e, &v) && (v == 1 || v == -1))
                m->up_sign = (int)v;
            else if (strcmp(key, "SourceAsset_Format") == 0 && e->mType == AI_AISTRING) {
                m->format = ai_dup(c, (const struct aiString *)e->mData);
                if (!m->format)
                    return false;
            }
        }
    }
    if (m->up_axis < 0)
        m->up_sign = 0;
    else if (m->up_sign == 0)
        m->up_sign = 1;
    if (m->unit_scale_factor > 0)
        m->unit_m = m->unit_scale_factor / 100.0;
    if (strstr(m->format, "glTF")) {
        /* The glTF spec fixes meters and +Y up. */
        if (m->unit_m == 0)
            m->unit_m = 1.0;
        if (m->up_axis < 0) {
            m->up_axis = 1;
            m->up_sign = 1;
        }
    }
    return true;
}

/* ---- before post-processing ------------------------------------------------------ */

/* Assimp's own post-processing trusts the importer's output (Triangulate
 * asserts and aborts on a face without indices, JoinIdenticalVertices follows
 * every index), so the raw scene's structure is checked first: node tree
 * bounds, mesh references, counts, pointers, face and weight indices. */
static bool precheck(const struct aiScene *sc, const char *path, ab_err *err)
{
#define PRE_FAIL(code, ...) (ab_err_set(err, code, path, 0, 0, __VA_ARGS__), ok = false)
    bool ok = true;
    ab_arena tmp;
    ab_arena_init(&tmp);
    if (sc->mNumMeshes > AB_MODEL_MAX_MESHES)
        PRE_FAIL(AB_E_LIMIT, "%u meshes (at most %d)", sc->mNumMeshes, AB_MODEL_MAX_MESHES);
    else if (sc->mNumMeshes > 0 && !sc->mMeshes)
        PRE_FAIL(AB_E_RANGE, "the scene has %u meshes but no mesh list", sc->mNumMeshes);
    for (unsigned i = 0; ok && i < sc->mNumMeshes; i++) {
        const struct aiMesh *me = sc->mMeshes[i];
        if (!me) {
            PRE_FAIL(AB_E_RANGE, "mesh %u is null", i);
            break;
        }
        unsigned nv = me->mNumVertices;
        if (nv > AB_MODEL_MAX_VERTICES)
            PRE_FAIL(AB_E_LIMIT, "mesh %u has %u vertices (at most %ld)", i, nv,
                     AB_MODEL_MAX_VERTICES);
        else if (me->mNumFaces > AB_MODEL_MAX_FACES)
            PRE_FAIL(AB_E_LIMIT, "mesh %u has %u faces (at most %ld)", i, me->mNumFaces,
                     AB_MODEL_MAX_FACES);
        else if (nv > 0 && !me->mVertices)
            PRE_FAIL(AB_E_RANGE, "mesh %u has no vertex positions", i);
        else if (me->mNumFaces > 0 && !me->mFaces)
            PRE_FAIL(AB_E_RANGE, "mesh %u has %u faces but no face list", i, me->mNumFaces);
        else if (me->mNumBones > AB_MODEL_MAX_BONES)
            PRE_FAIL(AB_E_LIMIT, "mesh %u has %u bones (at most %d)", i, me->mNumBones,
                     AB_MODEL_MAX_BONES);
        else if (me->mNumBones > 0 && !me->mBones)
            PRE_FAIL(AB_E_RANGE, "mesh %u has %u bones but no bone list", i, me->mNumBones);
        /* JoinIdenticalVertices would merge a NaN vertex away unseen. */
        for (unsigned v = 0; ok && v < nv; v++) {
            const struct aiVector3D *q = &me->mVertices[v];
            if (!isfinite(q->x) || !isfinite(q->y) || !isfinite(q->z))
                PRE_FAIL(AB_E_NUMBER, "mesh %u vertex %u has a non-finite position", i, v);
        }
        long indices = 0;
        for (unsigned f = 0; ok && f < me->mNumFaces; f++) {
            const struct aiFace *fa = &me->mFaces[f];
            indices += fa->mNumIndices;
            if (fa->mNumIndices == 0 || !fa->mIndices)
                PRE_FAIL(AB_E_RANGE, "mesh %u face %u has no vertices", i, f);
            else if (indices > AB_MODEL_MAX_INDICES)
                PRE_FAIL(AB_E_LIMIT, "mesh %u has more than %ld face indices", i,
                         AB_MODEL_MAX_INDICES);
            for (unsigned k = 0; ok && k < fa->mNumIndices; k++)
                if (fa->mIndices[k] >= nv)
                    PRE_FAIL(AB_E_RANGE, "mesh %u face %u uses vertex %u of %u", i, f,
                             fa->mIndices[k], nv);
        }
        long weights = 0;
        for (unsigned b = 0; ok && b < me->mNumBones; b++) {
            const struct aiBone *bo = me->mBones[b];
            if (!bo) {
                PRE_FAIL(AB_E_RANGE, "mesh %u bone %u is null", i, b);
                break;
            }
            weights += bo->mNumWeights;
            if (weights > AB_MODEL_MAX_INFLUENCES)
                PRE_FAIL(AB_E_LIMIT, "mesh %u has more than %ld bone weights", i,
                         AB_MODEL_MAX_INFLUENCES);
            else if (bo->mNumWeights > 0 && !bo->mWeights)
                PRE_FAIL(AB_E_RANGE, "mesh %u bone %u has no weight list", i, b);
            for (unsigned w = 0; ok && w < bo->mNumWeights; w++)
                if (bo->mWeights[w].mVertexId >= nv)
                    PRE_FAIL(AB_E_RANGE, "mesh %u bone %u weights vertex %u of %u", i, b,
                             bo->mWeights[w].mVertexId, nv);
                else if (!isfinite(bo->mWeights[w].mWeight))
                    PRE_FAIL(AB_E_NUMBER, "mesh %u bone %u has a non-finite weight", i, b);
        }
    }
    /* The node tree, bounded the same way read_nodes bounds it. */
    walk_frame *st = ok ? ab_arena_array(&tmp, AB_MODEL_MAX_DEPTH + 1, sizeof *st) : NULL;
    if (ok && !st)
        PRE_FAIL(AB_E_NOMEM, "out of memory checking the model");
    if (ok && !sc->mRootNode)
        PRE_FAIL(AB_E_RANGE, "the scene has no root node");
    long count = 1;
    int sp = 0;
    if (ok)
        st[0] = (walk_frame){sc->mRootNode, 0, 0};
    while (ok && sp >= 0) {
        walk_frame *f = &st[sp];
        const struct aiNode *nd = f->n;
        if (f->next == 0) {
            if (nd->mNumChildren > 0 && !nd->mChildren)
                PRE_FAIL(AB_E_RANGE, "node has %u children but no child list", nd->mNumChildren);
            else if (nd->mNumMeshes > 0 && !nd->mMeshes)
                PRE_FAIL(AB_E_RANGE, "node has %u meshes but no mesh list", nd->mNumMeshes);
            for (unsigned k = 0; ok && k < nd->mNumMeshes; k++)
                if (nd->mMeshes[k] >= sc->mNumMeshes)
                    PRE_FAIL(AB_E_RANGE, "node refers to mesh %u of %u", nd->mMeshes[k],
                             sc->mNumMeshes);
            if (!ok)
                break;
        }
        if (f->next >= nd->mNumChildren) {
            sp--;
            continue;
        }
        const struct aiNode *ch = nd->mChildren[f->next++];
        if (!ch)
            PRE_FAIL(AB_E_RANGE, "node has a null child");
        else if (sp + 1 > AB_MODEL_MAX_DEPTH)
            PRE_FAIL(AB_E_LIMIT, "node hierarchy deeper than %d levels (or a loop)",
                     AB_MODEL_MAX_DEPTH);
        else if (++count > AB_MODEL_MAX_NODES)
            PRE_FAIL(AB_E_LIMIT, "more than %d nodes (or a loop)", AB_MODEL_MAX_NODES);
        else
            st[++sp] = (walk_frame){ch, 0, 0};
    }
    ab_arena_free(&tmp);
    return ok;
#undef PRE_FAIL
}

/* ---- import ------------------------------------------------------------------ */

static bool build(ctx *c)
{
    if (!read_meta(c) || !read_nodes(c))
        return false;
    c->is_bone = alloc(c, &c->tmp, (size_t)c->m->nnodes, 1);
    if (!c->is_bone || !check_meshes(c))
        return false;
    bool any = false;
    for (int i = 0; i < c->m->nnodes; i++)
        any |= c->is_bone[i] != 0;
    if (!any)
        bones_from_clips(c);
    if (!build_skeleton(c) || !build_bind(c))
        return false;
    if (!(c->flags & AB_MODEL_NO_MESHES) && !build_meshes(c))
        return false;
    if ((c->flags & AB_MODEL_FLATTEN) && !build_world(c))
        return false;
    if (!(c->flags & AB_MODEL_NO_CLIPS) && !build_clips(c))
        return false;
    return true;
}

static bool assimp_error(ab_err *err, const char *path)
{
    const char *msg = aiGetErrorString();
    char buf[AB_ERR_MSG_MAX];
    snprintf(buf, sizeof buf, "%s", msg && msg[0] ? msg : "Assimp could not read the file");
    size_t n = strlen(buf);
    while (n > 0 && (buf[n - 1] == '\n' || buf[n - 1] == '\r' || buf[n - 1] == ' '))
        buf[--n] = '\0';
    ab_errcode code = strstr(buf, "No suitable reader") ? AB_E_UNSUPPORTED : AB_E_SYNTAX;
    /* A reader that says where ("(TOK_KEY, line 3, col 6)": the FBX
     * parser) gives the diagnostic its line; not its column, which Assimp
     * counts from 0 with a tab as four. */
    int line = 0;
    const char *at = strstr(buf, "line ");
    if (at && at[5] >= '1' && at[5] <= '9') {
        long v = strtol(at + 5, NULL, 10);
        line = v > 0 && v < 1000000000 ? (int)v : 0;
    }
    return ab_err_set(err, code, path, line, 0, "cannot import: %s", buf);
}

/* Takes the raw import (NULL when Assimp failed): checks its structure,
 * post-processes it, and builds the model; releases the scene on every path. */
static bool finish(const struct aiScene *sc, const char *path, const ab_model_opts *opts,
                   ab_arena *a, ab_model *out, ab_err *err, ab_arena_mark mark)
{
    if (!sc)
        return assimp_error(err, path);
    if (!precheck(sc, path, err)) {
        aiReleaseImport(sc);
        return false;
    }
    /* On failure aiApplyPostProcessing has released the scene already. */
    ab_guard_enter("Assimp", path);
    sc = aiApplyPostProcessing(sc, PP_FLAGS);
    ab_guard_leave();
    if (!sc)
        return assimp_error(err, path);
    ctx c;
    memset(&c, 0, sizeof c);
    c.sc = sc;
    c.path = path;
    c.flags = opts ? opts->flags : 0;
    c.a = a;
    c.err = err;
    c.m = out;
    ab_arena_init(&c.tmp);
    out->path = ab_arena_strdup(a, path ? path : "");
    bool ok = out->path ? build(&c) : nomem(&c);
    ab_arena_free(&c.tmp);
    aiReleaseImport(sc);
    if (!ok) {
        memset(out, 0, sizeof *out);
        ab_arena_restore(a, mark);
    }
    return ok;
}

bool ab_model_ext_known(const char *path)
{
    const char *dot = path ? strrchr(path, '.') : NULL;
    if (!dot || dot[1] == '\0' || strchr(dot, '/') || strcasecmp(dot, ".bvh") == 0)
        return false;
    return aiIsExtensionSupported(dot) == AI_TRUE;
}

static struct aiPropertyStore *import_props(void)
{
    struct aiPropertyStore *p = aiCreatePropertyStore();
    if (p)
        aiSetImportPropertyInteger(p, AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, 0);
    return p;
}

bool ab_model_load(const char *path, const ab_model_opts *opts, ab_arena *a, ab_model *out,
                   ab_err *err)
{
    memset(out, 0, sizeof *out);
    if (!path)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "no model path");
    struct stat st;
    if (stat(path, &st) != 0)
        return ab_err_set(err, AB_E_IO, path, 0, 0, "cannot open: %s", strerror(errno));
    if (!S_ISREG(st.st_mode))
        return ab_err_set(err, AB_E_IO, path, 0, 0, "not a regular file");
    if (st.st_size == 0)
        return ab_err_set(err, AB_E_TRUNCATED, path, 0, 0, "the file is empty");
    ab_arena_mark mark = ab_arena_save(a);
    struct aiPropertyStore *props = import_props();
    if (!props)
        return ab_err_set(err, AB_E_NOMEM, path, 0, 0, "out of memory creating import settings");
    ab_guard_enter("Assimp", path);
    const struct aiScene *sc = aiImportFileExWithProperties(path, 0, NULL, props);
    ab_guard_leave();
    aiReleasePropertyStore(props);
    return finish(sc, path, opts, a, out, err, mark);
}

bool ab_model_load_bytes(const void *bytes, size_t len, const char *hint_ext, const char *path,
                         const ab_model_opts *opts, ab_arena *a, ab_model *out, ab_err *err)
{
    memset(out, 0, sizeof *out);
    if (len == 0 || !bytes)
        return ab_err_set(err, AB_E_TRUNCATED, path, 0, 0, "the input is empty");
    if (len > UINT_MAX)
        return ab_err_set(err, AB_E_LIMIT, path, 0, 0, "the input is larger than %u bytes",
                          UINT_MAX);
    ab_arena_mark mark = ab_arena_save(a);
    struct aiPropertyStore *props = import_props();
    if (!props)
        return ab_err_set(err, AB_E_NOMEM, path, 0, 0, "out of memory creating import settings");
    ab_guard_enter("Assimp", path);
    const struct aiScene *sc = aiImportFileFromMemoryWithProperties(
        bytes, (unsigned)len, 0, hint_ext ? hint_ext : "", props);
    ab_guard_leave();
    aiReleasePropertyStore(props);
    return finish(sc, path, opts, a, out, err, mark);
}

/* ---- sampling ------------------------------------------------------------------- */

int ab_model_clip_find(const ab_model *m, const char *name)
{
    for (int i = 0; i < m->nclips; i++)
        if (strcmp(m->clips[i].name, name) == 0)
            return i;
    return -1;
}

/* The part of a clip name after its last '|': Blender's FBX exports call a
 * clip OBJECT|ACTION ("skeleton|kick1"). */
static const char *clip_short_name(const char *name)
{
    const char *bar = strrchr(name, '|');
    return bar ? bar + 1 : name;
}

/* Appends name to the list that starts at buf[start] (", " between names)
 * while the list fits in size bytes with room for ", ..." after it, which
 * ends it once a name does not fit. */
static void list_append(char *buf, size_t size, size_t start, size_t *used, const char *name)
{
    const size_t ellipsis = sizeof ", ...";
    if (*used + ellipsis > size)
        return;
    const char *sep = *used > start ? ", " : "";
    if (strlen(sep) + strlen(name) <= size - *used - ellipsis) {
        *used += (size_t)snprintf(buf + *used, size - *used, "%s%s", sep, name);
    } else {
        snprintf(buf + *used, size - *used, "%s...", sep);
        *used = size; /* full */
    }
}

/* The message for a name that resolves to no clip or to several: every clip,
 * or the candidates (the animated ones when there are any). */
static void clip_resolve_why(const ab_model *m, const char *name, int nmatch, int nmoving,
                             char *why, size_t size)
{
    const char *tail = nmatch == 0 ? ")" : "): give the full name";
    int n = snprintf(why, size,
                     nmatch == 0 ? "no clip '%s' (the clips: " : "clip '%s' is ambiguous (", name);
    size_t start = n > 0 ? (size_t)n : 0, used = start, tlen = strlen(tail);
    if (start + tlen + 1 >= size)
        return; /* truncated already */
    for (int i = 0; i < m->nclips; i++) {
        const ab_model_clip *c = &m->clips[i];
        if (nmatch == 0 ||
            (strcmp(clip_short_name(c->name), name) == 0 && (nmoving == 0 || c->ntracks > 0)))
            list_append(why, size - tlen, start, &used, c->name);
    }
    if (used == start)
        used += (size_t)snprintf(why + used, size - used, "none");
    snprintf(why + strlen(why), size - strlen(why), "%s", tail);
}

int ab_model_clip_resolve(const ab_model *m, const char *name, char *why, size_t size)
{
    int exact = ab_model_clip_find(m, name);
    if (exact >= 0)
        return exact;
    /* A clip that animates nothing of the skeleton (Blender's OBJECT|ACTION
     * for the mesh object) bakes to a still figure: it is the one meant only
     * when no other clip has that short name. */
    int nmatch = 0, nmoving = 0, match = -1, moving = -1;
    for (int i = 0; i < m->nclips; i++) {
        if (strcmp(clip_short_name(m->clips[i].name), name) != 0)
            continue;
        nmatch++;
        match = i;
        if (m->clips[i].ntracks > 0) {
            nmoving++;
            moving = i;
        }
    }
    if (nmatch == 1)
        return match;
    if (nmoving == 1)
        return moving;
    if (why && size > 0)
        clip_resolve_why(m, name, nmatch, nmoving, why, size);
    return -1;
}

double ab_model_clip_seconds(const ab_model_clip *c) { return c->duration / c->ticks_per_second; }

/* Index of the last key at or before T, for T strictly inside the keys. */
#define KEY_SEARCH(keys, n, T, lo)                                                                 \
    do {                                                                                           \
        long hi_ = (n) - 1;                                                                        \
        lo = 0;                                                                                    \
        while (hi_ - lo > 1) {                                                                     \
            long mid_ = lo + (hi_ - lo) / 2;                                                       \
            if ((keys)[mid_].t <= (T))                                                             \
                lo = mid_;                                                                         \
            else                                                                                   \
                hi_ = mid_;                                                                        \
        }                                                                                          \
    } while (0)

static ab_v3 sample_v(const ab_model_vkey *k, long n, double T, ab_v3 rest)
{
    if (n <= 0)
        return rest;
    if (!(T > k[0].t))
        return k[0].v;
    if (T >= k[n - 1].t)
        return k[n - 1].v;
    long lo;
    KEY_SEARCH(k, n, T, lo);
    double dt = k[lo + 1].t - k[lo].t;
    return ab_v3_lerp(k[lo].v, k[lo + 1].v, dt > 0 ? (T - k[lo].t) / dt : 0.0);
}

static ab_quat sample_q(const ab_model_qkey *k, long n, double T, ab_quat rest)
{
    if (n <= 0)
        return rest;
    if (!(T > k[0].t))
        return k[0].q;
    if (T >= k[n - 1].t)
        return k[n - 1].q;
    long lo;
    KEY_SEARCH(k, n, T, lo);
    double dt = k[lo + 1].t - k[lo].t;
    return ab_quat_slerp(k[lo].q, k[lo + 1].q, dt > 0 ? (T - k[lo].t) / dt : 0.0);
}

static ab_xform sample_track(const ab_model_track *tr, double T, ab_xform rest)
{
    ab_xform x;
    x.t = sample_v(tr->pos, tr->npos, T, rest.t);
    x.r = sample_q(tr->rot, tr->nrot, T, rest.r);
    x.s = sample_v(tr->scale, tr->nscale, T, rest.s);
    return x;
}

static double clip_ticks(const ab_model_clip *c, double t)
{
    double T = t * c->ticks_per_second;
    if (!(T > 0))
        return 0.0;
    return T > c->duration ? c->duration : T;
}

/* The root chain's transform at tick T (composed from the chain nodes' local
 * transforms, animated where the clip has tracks). */
static ab_xform chain_at(const ab_model *m, const ab_model_clip *c, double T)
{
    if (!c->chain_animated)
        return m->root_xform;
    ab_xform x = ab_xform_identity();
    for (int i = 0; i < m->nchain; i++) {
        ab_xform l;
        ab_model_m4_decompose(&m->nodes[m->chain[i]].local, &l);
        if (c->chain_track[i] >= 0)
            l = sample_track(&c->tracks[c->chain_track[i]], T, l);
        x = ab_xform_mul(x, l);
    }
    return x;
}

/* What a clip leaves joint j at where it does not animate it: its node's own
 * transform, as the file's players have it. That is the skeleton's rest
 * unless AB_MODEL_BIND_REST made the bind pose the rest. */
static ab_xform joint_node_xform(const ab_model *m, int j)
{
    ab_xform x;
    ab_model_m4_decompose(&m->nodes[m->joint_node[j]].local, &x);
    return x;
}

void ab_model_clip_sample(const ab_model *m, int clip, double t, ab_xform *local, ab_xform *root)
{
    const ab_model_clip *c = &m->clips[clip];
    double T = clip_ticks(c, t);
    for (int j = 0; j < m->skel.count; j++) {
        ab_xform base = joint_node_xform(m, j);
        int tr = c->joint_track[j];
        local[j] = tr >= 0 ? sample_track(&c->tracks[tr], T, base) : base;
    }
    if (root)
        *root = chain_at(m, c, T);
}

bool ab_model_clip_frames(const ab_model *m, int clip, ab_rate rate, long *frames,
                          double *frame_time, ab_err *err)
{
    if (clip < 0 || clip >= m->nclips)
        return ab_err_set(err, AB_E_RANGE, m->path, 0, 0, "no clip %d (the model has %d)", clip,
                          m->nclips);
    const ab_model_clip *c = &m->clips[clip];
    /* the frames whose times are within the clip; a duration a rounding
     * short of a whole number of frames (276.9999999987 ticks) still ends
     * on that frame */
    double n, ft;
    if (rate.num == 0) {
        n = floor(c->duration + 1e-9 * fmax(1.0, c->duration)) + 1;
        ft = 1.0 / c->ticks_per_second;
    } else {
        if (rate.num < 0 || rate.den <= 0)
            return ab_err_set(err, AB_E_RANGE, m->path, 0, 0, "bad frame rate %ld/%ld", rate.num,
                              rate.den);
        /* as a BVH clip resamples (core/resample.c): frame k at k / fps
         * for every k whose time is within the clip, none past its end */
        double fps = ab_rate_fps(rate), x = ab_model_clip_seconds(c) * fps;
        n = floor(x + 1e-9 * fmax(1.0, x)) + 1;
        ft = (double)rate.den / (double)rate.num;
    }
    if (!(n <= (double)AB_MODEL_MAX_FRAMES) || !(ft > 0) || !isfinite(ft))
        return ab_err_set(err, AB_E_LIMIT, m->path, 0, 0,
                          "clip '%s' would have more than %ld frames", c->name, AB_MODEL_MAX_FRAMES);
    *frames = (long)n;
    *frame_time = ft;
    return true;
}

/* ---- BVH skeletons and baking ------------------------------------------------------ */

/* BVH local transforms for a pose given as model transforms. BVH has no rest
 * rotation: zero channels must be the rest pose, so OFFSETs are the rest
 * pose's joint-to-joint vectors in world-aligned frames and each joint turns
 * by B = R_pose * R_rest^-1 (its model rotation relative to its rest one).
 * Then every bone vector is B_parent * OFFSET, so FK puts each joint where
 * the model has it. With pose == rest this gives the OFFSETs and identity. */
static void bvh_pose(const ab_skel *s, const ab_xform *rest, const ab_xform *model, ab_xform *out)
{
    for (int i = 0; i < s->count; i++) {
        int p = s->joints[i].parent;
        ab_quat b = ab_quat_norm(ab_quat_mul(model[i].r, ab_quat_conj(rest[i].r)));
        if (p < 0) {
            out[i].t = model[i].t;
            out[i].r = b;
        } else {
            ab_quat bp = ab_quat_norm(ab_quat_mul(model[p].r, ab_quat_conj(rest[p].r)));
            ab_quat inv = ab_quat_conj(bp);
            out[i].t = ab_quat_rotate(inv, ab_v3_sub(model[i].t, model[p].t));
            out[i].r = ab_quat_norm(ab_quat_mul(inv, b));
        }
        out[i].s = ab_v3_make(1, 1, 1);
    }
}

static bool bvh_name(ab_arena *a, const char *name, const char **out)
{
    size_t n = strlen(name);
    char *p = ab_arena_strndup(a, name, n);
    if (!p)
        return false;
    for (size_t i = 0; i < n; i++)
        if (p[i] == ' ' || p[i] == '\t' || p[i] == '\n' || p[i] == '\r' || p[i] == '\v' ||
            p[i] == '\f')
            p[i] = '_';
    *out = p;
    return true;
}

/* Shared by ab_model_bvh_skel and ab_model_clip_to_clip: the skeleton with
 * the rest offsets of `rest_model` (stripped). */
static bool make_bvh_skel(const ab_model *m, const ab_xform *stripped, ab_arena *a, ab_skel *out,
                          ab_err *err)
{
    const ab_skel *s = &m->skel;
    ab_joint *j = ab_arena_array(a, (size_t)s->count, sizeof *j);
    if (!j)
        return ab_err_set(err, AB_E_NOMEM, m->path, 0, 0, "out of memory making a skeleton");
    for (int i = 0; i < s->count; i++) {
        j[i] = s->joints[i];
        if (!bvh_name(a, s->joints[i].name, &j[i].name))
            return ab_err_set(err, AB_E_NOMEM, m->path, 0, 0, "out of memory making a skeleton");
        j[i].offset = stripped[i].t;
        j[i].rest_rot = ab_quat_identity();
        j[i].rest_scale = ab_v3_make(1, 1, 1);
    }
    for (int x = 0; x < s->count; x++)
        for (int y = 0; y < x; y++)
            if (strcmp(j[x].name, j[y].name) == 0)
                return ab_err_set(err, AB_E_DUPLICATE, m->path, 0, 0,
                                  "two joints are called '%s' once spaces become '_'", j[x].name);
    out->count = s->count;
    out->joints = j;
    ab_skel_index_channels(out);
    return true;
}

/* FK by full 4x4 products (as Assimp and Blender compose nodes, so a
 * non-uniform scale above rotated children stays exact), then each joint's
 * position and rotation. top maps the root's parent space to the chosen one. */
static void fk_matrices(const ab_model *m, const ab_model_m4 *top, const ab_model_m4 *local,
                        ab_model_m4 *g, ab_xform *model)
{
    for (int j = 0; j < m->skel.count; j++) {
        int p = m->skel.joints[j].parent;
        g[j] = ab_model_m4_mul(p >= 0 ? &g[p] : top, &local[j]);
        ab_model_m4_decompose(&g[j], &model[j]);
    }
}

/* The root chain as one matrix at tick T (root_m4 when not animated). */
static ab_model_m4 chain_m4(const ab_model *m, const ab_model_clip *c, double T)
{
    if (!c || !c->chain_animated)
        return m->root_m4;
    ab_model_m4 x = ab_model_m4_identity();
    for (int i = 0; i < m->nchain; i++) {
        const ab_model_m4 *nl = &m->nodes[m->chain[i]].local;
        ab_model_m4 l = *nl;
        if (c->chain_track[i] >= 0) {
            ab_xform r;
            ab_model_m4_decompose(nl, &r);
            l = ab_model_m4_from_xform(sample_track(&c->tracks[c->chain_track[i]], T, r));
        }
        x = ab_model_m4_mul(&x, &l);
    }
    return x;
}

/* Model transforms in the chosen space of clip `clip` at t seconds, or of
 * the file's node pose when clip < 0. Tracked joints compose T * R * S
 * (Assimp's order) from their keys and their node's values for what the keys
 * leave out; the others keep their node's exact matrix. */
static void pose_model(const ab_model *m, int clip, double t, unsigned flags,
                       const ab_model_m4 *root_inv, ab_model_m4 *local, ab_model_m4 *g,
                       ab_xform *model)
{
    const ab_model_clip *c = clip >= 0 ? &m->clips[clip] : NULL;
    double T = c ? clip_ticks(c, t) : 0;
    for (int j = 0; j < m->skel.count; j++) {
        int tr = c ? c->joint_track[j] : -1;
        if (!c && (flags & AB_MODEL_BIND_SKEL)) {
            local[j] = ab_model_m4_from_xform(m->bind_local[j]);
        } else if (tr < 0) {
            local[j] = m->nodes[m->joint_node[j]].local;
        } else {
            ab_xform base = joint_node_xform(m, j);
            local[j] = ab_model_m4_from_xform(sample_track(&c->tracks[tr], T, base));
        }
    }
    ab_model_m4 top = ab_model_m4_identity();
    if (flags & AB_MODEL_FILE_AXES) {
        top = chain_m4(m, c, T);
    } else if (c && c->chain_animated && root_inv) {
        ab_model_m4 ch = chain_m4(m, c, T);
        top = ab_model_m4_mul(root_inv, &ch);
    }
    fk_matrices(m, &top, local, g, model);
}

bool ab_model_bvh_skel(const ab_model *m, unsigned flags, ab_arena *a, ab_skel *out, ab_err *err)
{
    memset(out, 0, sizeof *out);
    if (m->skel.count <= 0)
        return ab_err_set(err, AB_E_RANGE, m->path, 0, 0, "the model has no skeleton");
    ab_arena tmp;
    ab_arena_init(&tmp);
    size_t n = (size_t)m->skel.count;
    ab_model_m4 *local = ab_arena_array(&tmp, n, sizeof *local);
    ab_model_m4 *g = ab_arena_array(&tmp, n, sizeof *g);
    ab_xform *model = ab_arena_array(&tmp, n, sizeof *model);
    ab_xform *st = ab_arena_array(&tmp, n, sizeof *st);
    bool ok = local && g && model && st;
    if (!ok)
        ab_err_set(err, AB_E_NOMEM, m->path, 0, 0, "out of memory making a skeleton");
    if (ok) {
        pose_model(m, -1, 0, flags, NULL, local, g, model);
        bvh_pose(&m->skel, model, model, st);
        ab_arena_mark mark = ab_arena_save(a);
        ok = make_bvh_skel(m, st, a, out, err);
        if (!ok) {
            memset(out, 0, sizeof *out);
            ab_arena_restore(a, mark);
        }
    }
    ab_arena_free(&tmp);
    return ok;
}

bool ab_model_clip_to_clip(const ab_model *m, int clip, ab_rate rate, unsigned flags, ab_arena *a,
                           ab_clip *out, ab_err *err)
{
    memset(out, 0, sizeof *out);
    long frames;
    double ft;
    if (!ab_model_clip_frames(m, clip, rate, &frames, &ft, err))
        return false;
    if (m->skel.count <= 0)
        return ab_err_set(err, AB_E_RANGE, m->path, 0, 0, "the model has no skeleton");
    const ab_model_clip *c = &m->clips[clip];
    ab_model_m4 root_inv;
    bool have_inv = ab_model_m4_inverse(&m->root_m4, &root_inv);
    ab_arena tmp;
    ab_arena_init(&tmp);
    ab_arena_mark mark = ab_arena_save(a);
    size_t n = (size_t)m->skel.count;
    ab_model_m4 *local = ab_arena_array(&tmp, n, sizeof *local);
    ab_model_m4 *g = ab_arena_array(&tmp, n, sizeof *g);
    ab_xform *model = ab_arena_array(&tmp, n, sizeof *model);
    ab_xform *rest = ab_arena_array(&tmp, n, sizeof *rest);
    ab_xform *st = ab_arena_array(&tmp, n, sizeof *st);
    uint8_t *need = ab_arena_array(&tmp, n, 1);
    bool ok = local && g && model && rest && st && need;
    if (!ok)
        ab_err_set(err, AB_E_NOMEM, m->path, 0, 0, "out of memory baking clip '%s'", c->name);
    if (ok) {
        pose_model(m, -1, 0, flags, NULL, local, g, rest);
        bvh_pose(&m->skel, rest, rest, st);
        ok = make_bvh_skel(m, st, a, &out->skel, err);
    }
    if (ok) {
        double extent = 0;
        for (size_t i = 0; i < n; i++)
            extent = fmax(extent, ab_v3_dist(rest[i].t, rest[0].t));
        double tol = AB_MODEL_POS_REL_TOL * extent, end = ab_model_clip_seconds(c);
        /* Pass 1: which joints the clip moves off their rest offsets. */
        for (long f = 0; f < frames; f++) {
            pose_model(m, clip, fmin(f * ft, end), flags, have_inv ? &root_inv : NULL, local, g,
                       model);
            bvh_pose(&m->skel, rest, model, st);
            for (size_t i = 1; i < n; i++)
                if (!need[i] && ab_v3_dist(st[i].t, out->skel.joints[i].offset) > tol)
                    need[i] = 1;
        }
        static const uint8_t six[6] = {AB_CH_XPOS, AB_CH_YPOS, AB_CH_ZPOS,
                                       AB_CH_ZROT, AB_CH_YROT, AB_CH_XROT};
        for (size_t i = 1; i < n; i++)
            if (need[i]) {
                out->skel.joints[i].nchan = 6;
                memcpy(out->skel.joints[i].chan, six, 6);
            }
        ab_skel_index_channels(&out->skel);
        size_t nch = (size_t)out->skel.nchannels;
        out->values = ab_arena_array(a, (size_t)frames, nch * sizeof(double));
        if (!out->values)
            ok = ab_err_set(err, AB_E_NOMEM, m->path, 0, 0, "out of memory baking clip '%s'",
                            c->name);
        /* Pass 2: the channel values, each frame hinted by the one before. */
        for (long f = 0; ok && f < frames; f++) {
            pose_model(m, clip, fmin(f * ft, end), flags, have_inv ? &root_inv : NULL, local, g,
                       model);
            bvh_pose(&m->skel, rest, model, st);
            double *v = out->values + (size_t)f * nch;
            ab_pose_to_channels(&out->skel, st, f > 0 ? v - nch : NULL, v);
            for (size_t k = 0; k < nch; k++)
                if (!isfinite(v[k]))
                    ok = ab_err_set(err, AB_E_NUMBER, m->path, 0, 0,
                                    "clip '%s' frame %ld has a non-finite value", c->name, f);
        }
    }
    ab_arena_free(&tmp);
    if (!ok) {
        memset(out, 0, sizeof *out);
        ab_arena_restore(a, mark);
        return false;
    }
    out->frames = frames;
    out->declared_frames = frames;
    out->frame_time = ft;
    return true;
}

/* ---- skinning ---------------------------------------------------------------------- */

void ab_model_skin_matrices(const ab_model *m, const ab_model_mesh *mesh,
                            const ab_xform *model_pose, ab_model_m4 *out)
{
    if (mesh->binding == AB_MODEL_STATIC)
        return;
    for (int j = 0; j < m->skel.count; j++) {
        ab_model_m4 jm = ab_model_m4_from_xform(model_pose[j]);
        out[j] = ab_model_m4_mul(&jm, &mesh->inv_bind[j]);
    }
}

void ab_model_mesh_skin(const ab_model *m, const ab_model_mesh *mesh, const ab_xform *model_pose,
                        ab_model_m4 *scratch, float *out)
{
    if (mesh->binding == AB_MODEL_STATIC) {
        for (long v = 0; v < mesh->nverts; v++) {
            const float *p = mesh->pos + v * 3;
            ab_v3 q = ab_model_m4_point(&mesh->to_model, ab_v3_make(p[0], p[1], p[2]));
            out[v * 3] = (float)q.x;
            out[v * 3 + 1] = (float)q.y;
            out[v * 3 + 2] = (float)q.z;
        }
        return;
    }
    ab_model_skin_matrices(m, mesh, model_pose, scratch);
    for (long v = 0; v < mesh->nverts; v++) {
        const float *p = mesh->pos + v * 3;
        ab_v3 pv = ab_v3_make(p[0], p[1], p[2]), acc = {0, 0, 0};
        for (int k = 0; k < AB_MODEL_WEIGHTS; k++) {
            float w = mesh->weights[v * AB_MODEL_WEIGHTS + k];
            if (w == 0.0f)
                continue;
            ab_v3 q = ab_model_m4_point(&scratch[mesh->joints[v * AB_MODEL_WEIGHTS + k]], pv);
            acc = ab_v3_add(acc, ab_v3_scale(q, w));
        }
        out[v * 3] = (float)acc.x;
        out[v * 3 + 1] = (float)acc.y;
        out[v * 3 + 2] = (float)acc.z;
    }
}
