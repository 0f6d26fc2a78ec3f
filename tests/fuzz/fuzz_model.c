/* The model adapter's checks of what Assimp returns, on OBJ and glTF from
 * memory (the format follows the bytes: "glTF" magic is a glb, a leading
 * '{' a .gltf, anything else OBJ). A model that loads must satisfy what
 * core/model.h promises: a valid skeleton, nodes parent-first, in-range face
 * and joint indices, finite vertex data, unit normals or zero, weights
 * descending and summing to 1, finite flattened triangles. A crash inside
 * Assimp itself is Assimp's (see the report), not the adapter's. */
#include <math.h>

#include "core/model.h"
#include "tests/fuzz/fuzz.h"

static const char *fuzz_model_ext(const uint8_t *d, size_t n)
{
    if (n >= 4 && memcmp(d, "glTF", 4) == 0)
        return "glb";
    for (size_t i = 0; i < n; i++) {
        if (d[i] == ' ' || d[i] == '\t' || d[i] == '\n' || d[i] == '\r')
            continue;
        return d[i] == '{' ? "gltf" : "obj";
    }
    return "obj";
}

static void fuzz_model_floats(const float *p, size_t n)
{
    for (size_t i = 0; i < n; i++)
        FUZZ_CHECK(isfinite(p[i]));
}

static void fuzz_model_check(const ab_model *m)
{
    ab_err e;
    FUZZ_ERR(e);
    FUZZ_CHECK(m->skel.count >= 0 && m->nnodes >= 1);
    if (m->skel.count > 0)
        FUZZ_CHECK(ab_skel_validate(&m->skel, &e));
    for (int i = 0; i < m->nnodes; i++) {
        const ab_model_node *nd = &m->nodes[i];
        FUZZ_CHECK(nd->parent < i && (i == 0) == (nd->parent < 0));
        FUZZ_CHECK(nd->joint >= -1 && nd->joint < m->skel.count);
        FUZZ_CHECK(nd->name != NULL && strlen(nd->name) < ((size_t)1 << 20));
    }
    for (int j = 0; j < m->skel.count; j++) {
        FUZZ_CHECK(m->joint_node[j] >= 0 && m->joint_node[j] < m->nnodes);
        FUZZ_CHECK(m->nodes[m->joint_node[j]].joint == j);
    }
    for (int k = 0; k < m->nmeshes; k++) {
        const ab_model_mesh *me = &m->meshes[k];
        FUZZ_CHECK(me->node >= 0 && me->node < m->nnodes);
        FUZZ_CHECK(me->nverts > 0 && me->ntris > 0);
        size_t nv = (size_t)me->nverts;
        fuzz_model_floats(me->pos, 3 * nv);
        if (me->uv)
            fuzz_model_floats(me->uv, 2 * nv);
        if (me->nrm) {
            fuzz_model_floats(me->nrm, 3 * nv);
            for (size_t v = 0; v < nv; v++) {
                const float *q = me->nrm + 3 * v;
                double l = sqrt((double)q[0] * q[0] + (double)q[1] * q[1] + (double)q[2] * q[2]);
                FUZZ_CHECK(l == 0 || fabs(l - 1) < 1e-3);
            }
        }
        for (size_t t = 0; t < 3 * (size_t)me->ntris; t++)
            FUZZ_CHECK(me->idx[t] < nv);
        if (me->binding == AB_MODEL_STATIC) {
            FUZZ_CHECK(me->joints == NULL && me->weights == NULL);
            continue;
        }
        FUZZ_CHECK(me->rigid_joint >= 0 && me->rigid_joint < m->skel.count);
        for (size_t v = 0; v < nv; v++) {
            const float *w = me->weights + AB_MODEL_WEIGHTS * v;
            double sum = 0;
            for (int s = 0; s < AB_MODEL_WEIGHTS; s++) {
                FUZZ_CHECK(me->joints[AB_MODEL_WEIGHTS * v + s] < m->skel.count);
                FUZZ_CHECK(w[s] >= 0 && isfinite(w[s]));
                if (s)
                    FUZZ_CHECK(w[s] <= w[s - 1]);
                sum += w[s];
            }
            FUZZ_CHECK(fabs(sum - 1) < 1e-4);
        }
    }
    const ab_model_tris *t = &m->world;
    fuzz_model_floats(t->pos, 3 * (size_t)t->nverts);
    for (size_t i = 0; i < 3 * (size_t)t->ntris; i++)
        FUZZ_CHECK(t->idx[i] < (size_t)t->nverts);
    for (int c = 0; c < m->nclips; c++) {
        const ab_model_clip *cl = &m->clips[c];
        FUZZ_CHECK(cl->duration >= 0 && isfinite(cl->duration) && cl->ticks_per_second > 0);
        FUZZ_CHECK(strlen(cl->name) > 0);
    }
}

FUZZ_TARGET(model)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    ab_err err;
    FUZZ_ERR(err);
    ab_model_opts o = {AB_MODEL_FLATTEN};
    if (ab_model_load_bytes(data, size, fuzz_model_ext(data, size), "fuzz", &o, &a, &m, &err)) {
        fuzz_model_check(&m);
        /* Clips bake to BVH-shaped clips or fail cleanly. */
        for (int c = 0; c < m.nclips && c < 2 && m.skel.count > 0; c++) {
            ab_clip clip;
            ab_err ce;
            FUZZ_ERR(ce);
            if (ab_model_clip_to_clip(&m, c, (ab_rate){30, 1}, 0, &a, &clip, &ce)) {
                size_t nv = (size_t)clip.frames * (size_t)clip.skel.nchannels;
                for (size_t k = 0; k < nv; k++)
                    FUZZ_CHECK(isfinite(clip.values[k]));
            } else {
                FUZZ_CHECK(FUZZ_INPUT_ERROR(ce.code));
            }
        }
    } else {
        FUZZ_CHECK(FUZZ_INPUT_ERROR(err.code));
        FUZZ_CHECK(m.skel.count == 0 && m.nmeshes == 0);
    }
    ab_arena_free(&a);
    return 0;
}
