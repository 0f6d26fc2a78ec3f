/* core/model: Assimp adapter. Real files from ../shared/testdata and Debian's
 * assimp-testmodels, plus small .X / .obj texts written here whose right
 * answers follow from the file by hand. */
#include "core/model.h"

#include "unit.h"

#include <unistd.h>

#define TESTMODELS "/usr/share/assimp/models"

/* Assimp 5.2.5's FBX importer leaks 12,768 bytes (378 allocations) reading
 * RobotExpressive_blender.fbx, with nothing but aiImportFile(path, 0) and
 * aiReleaseImport. Under LeakSanitizer that one import runs with leak
 * detection paused, so the rest of the run is still checked. */
#if defined(__SANITIZE_ADDRESS__)
#define UNIT_LSAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define UNIT_LSAN 1
#endif
#endif
#ifdef UNIT_LSAN
#include <sanitizer/lsan_interface.h>
#endif
#ifdef UNIT_LSAN
static bool assimp_leaks(const char *path)
{
    return strstr(path, "RobotExpressive_blender.fbx") != NULL;
}
#endif
static void lsan_pause(const char *path)
{
#ifdef UNIT_LSAN
    if (assimp_leaks(path))
        __lsan_disable();
#else
    (void)path;
#endif
}
static void lsan_resume(const char *path)
{
#ifdef UNIT_LSAN
    if (assimp_leaks(path))
        __lsan_enable();
#else
    (void)path;
#endif
}

static int count_warnings;
static void on_warn(void *user, const char *path, int line, int col, const char *msg)
{
    (void)user, (void)path, (void)line, (void)col, (void)msg;
    count_warnings++;
}

static void err_init(ab_err *e)
{
    memset(e, 0, sizeof *e);
    e->warn = on_warn;
}

/* Loads or fails the test with the formatted error. */
static void load_ok(const char *path, unsigned flags, ab_arena *a, ab_model *m)
{
    ab_err e;
    err_init(&e);
    ab_model_opts o = {flags};
    lsan_pause(path);
    bool ok = ab_model_load(path, &o, a, m, &e);
    lsan_resume(path);
    if (!ok) {
        char buf[2048];
        fail_msg("%s", ab_err_format(&e, buf, sizeof buf));
    }
}

static ab_errcode load_code(const char *path, ab_arena *a, ab_model *m, ab_err *e)
{
    err_init(e);
    if (ab_model_load(path, NULL, a, m, e))
        return AB_E_OK;
    assert_int_not_equal(e->code, AB_E_OK);
    assert_true(e->msg[0] != '\0');
    return e->code;
}

static ab_errcode bytes_code(const char *text, size_t len, const char *ext, ab_arena *a,
                             ab_model *m, ab_err *e)
{
    err_init(e);
    if (ab_model_load_bytes(text, len, ext, "fixture", NULL, a, m, e))
        return AB_E_OK;
    assert_int_not_equal(e->code, AB_E_OK);
    assert_string_equal(e->path, "fixture");
    return e->code;
}

static char *read_all(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    assert_non_null(b);
    assert_int_equal(fread(b, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    *len = (size_t)n;
    return b;
}

static void rest_model(const ab_model *m, const ab_xform *root, ab_xform *model)
{
    ab_xform *local = malloc(sizeof *local * (size_t)m->skel.count);
    ab_pose_rest(&m->skel, local);
    ab_pose_to_model(&m->skel, local, root, model);
    free(local);
}

static double extent_of(const ab_xform *model, int n)
{
    double e = 0;
    for (int i = 0; i < n; i++)
        e = fmax(e, ab_v3_dist(model[i].t, model[0].t));
    return e;
}

/* Largest entry difference over the 3x4 part. */
static double m4_dev(const ab_model_m4 *a, const ab_model_m4 *b)
{
    double d = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 4; j++)
            d = fmax(d, fabs(a->m[i][j] - b->m[i][j]));
    return d;
}

static double m4_scale(const ab_model_m4 *a)
{
    double s = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 4; j++)
            s = fmax(s, fabs(a->m[i][j]));
    return s;
}

/* Every vertex: weights non-negative, descending, unused slots zero, sum 1;
 * joint indices in range. */
static void check_weights(const ab_model *m, const ab_model_mesh *me)
{
    for (long v = 0; v < me->nverts; v++) {
        const float *w = me->weights + v * AB_MODEL_WEIGHTS;
        const uint16_t *j = me->joints + v * AB_MODEL_WEIGHTS;
        double sum = 0;
        for (int k = 0; k < AB_MODEL_WEIGHTS; k++) {
            assert_true(w[k] >= 0.0f);
            if (k > 0)
                assert_true(w[k] <= w[k - 1]);
            if (w[k] == 0.0f)
                assert_int_equal(j[k], 0);
            assert_true(j[k] < m->skel.count);
            sum += w[k];
        }
        assert_near(sum, 1.0, 1e-6);
    }
}

/* ---- the reference protagonist ------------------------------------------------ */

static const char *const skirt[8] = {"lSkirt", "rSkirt", "rfSkirt", "fSkirt",
                                     "lfSkirt", "lbSkirt", "bSkirt", "rbSkirt"};

static void test_protagonist(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "thesis/models/protagonist.fbx");
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    load_ok(path, 0, &a, &m);
    assert_int_equal(m.skel.count, 27);
    assert_string_equal(m.skel.joints[0].name, "hip");
    assert_int_equal(m.skel.joints[0].parent, -1);
    assert_true(ab_skel_validate(&m.skel, NULL));
    int hip = ab_skel_find(&m.skel, "hip");
    for (int i = 0; i < 8; i++) {
        int j = ab_skel_find(&m.skel, skirt[i]);
        assert_true(j > 0);
        assert_int_equal(m.skel.joints[j].parent, hip);
    }
    /* Channels: root XYZ position + ZYX rotation, the rest ZYX. */
    assert_int_equal(m.skel.joints[0].nchan, 6);
    assert_int_equal(m.skel.joints[0].chan[0], AB_CH_XPOS);
    assert_int_equal(m.skel.joints[0].chan[3], AB_CH_ZROT);
    assert_int_equal(m.skel.joints[0].chan[5], AB_CH_XROT);
    for (int j = 1; j < m.skel.count; j++) {
        assert_int_equal(m.skel.joints[j].nchan, 3);
        assert_int_equal(ab_joint_order(&m.skel.joints[j], AB_ORDER_XYZ), AB_ORDER_ZYX);
    }
    assert_int_equal(m.skel.nchannels, 6 + 26 * 3);
    /* Z-up under a -90 deg X node: model +Z is file +Y. */
    ab_v3 up = ab_xform_point(m.root_xform, ab_v3_make(0, 0, 1));
    assert_near(up.x, 0, 1e-6);
    assert_near(up.y, 1, 1e-6);
    assert_near(up.z, 0, 1e-6);
    assert_near(m.unit_scale_factor, 100, 1e-4); /* stored as float */
    assert_near(m.unit_m, 1, 1e-6);
    assert_int_equal(m.up_axis, 1);
    assert_int_equal(m.up_sign, 1);
    /* One mesh of 14,595 triangles, skinned, weights renormalised. */
    assert_int_equal(m.nmeshes, 1);
    const ab_model_mesh *me = &m.meshes[0];
    assert_int_equal(me->ntris, 14595);
    assert_int_equal(me->binding, AB_MODEL_SKINNED);
    assert_non_null(me->nrm);
    assert_true(me->has_color);
    for (long t = 0; t < me->ntris * 3; t++)
        assert_true(me->idx[t] < (uint32_t)me->nverts);
    check_weights(&m, me);
    assert_true(me->nover > 0); /* NOTES.md: 2,509 of the unmerged vertices */
    assert_true(me->wsum_min < 0.001f && me->wsum_min > 0);
    assert_true(me->wsum_max > 2.0f && me->wsum_max < 2.1f);
    /* Ten clips at 60 ticks/s, unique names. */
    assert_int_equal(m.nclips, 10);
    const char *want[] = {"boxing1", "kick1", "KnightWalk1", "walktoedge", "Walktostop"};
    for (size_t w = 0; w < sizeof want / sizeof *want; w++) {
        bool found = false;
        for (int c = 0; c < m.nclips; c++)
            found |= strstr(m.clips[c].name, want[w]) != NULL;
        assert_true(found);
    }
    for (int c = 0; c < m.nclips; c++) {
        assert_near(m.clips[c].ticks_per_second, 60, 0);
        assert_false(m.clips[c].tps_defaulted);
        for (int d = 0; d < c; d++)
            assert_string_not_equal(m.clips[c].name, m.clips[d].name);
    }
    assert_true(ab_model_clip_find(&m, "skeleton|kick1") >= 0);
    assert_int_equal(ab_model_clip_find(&m, "nope"), -1);
    ab_arena_free(&a);
}

/* The protagonist's nodes hold a frame of motion, not the bind pose. What
 * must hold anyway: the bind pose (from the inverse bind matrices) has the
 * same bone lengths as the node pose; FK of the bind pose times each inverse
 * bind matrix is the mesh's bind space for every joint; skinning with the
 * bind pose gives the mesh as modelled (bind_space * p). */
static void test_protagonist_bind(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "thesis/models/protagonist.fbx");
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    load_ok(path, 0, &a, &m);
    int n = m.skel.count;
    ab_xform *rest = calloc((size_t)n, sizeof *rest), *bind = calloc((size_t)n, sizeof *bind);
    rest_model(&m, NULL, rest);
    ab_pose_to_model(&m.skel, m.bind_local, NULL, bind);
    double ext = extent_of(rest, n);
    assert_true(m.bind_dev > 0.1); /* posed away from the bind pose */
    for (int j = 1; j < n; j++) {
        int p = m.skel.joints[j].parent;
        double lr = ab_v3_dist(rest[j].t, rest[p].t), lb = ab_v3_dist(bind[j].t, bind[p].t);
        assert_near(lb, lr, 1e-3 * ext);
    }
    const ab_model_mesh *me = &m.meshes[0];
    ab_model_m4 *sk = calloc((size_t)n, sizeof *sk);
    ab_model_skin_matrices(&m, me, bind, sk);
    double sc = m4_scale(&me->bind_space) + ext;
    for (int j = 0; j < n; j++)
        assert_true(m4_dev(&sk[j], &me->bind_space) < 1e-4 * sc);
    /* FBX binds in the mesh node's space. */
    assert_true(m4_dev(&me->bind_space, &me->to_model) < 1e-9 * sc);
    /* The file's bind matrices scale the hip by 0.99992 along one axis;
     * ab_xform FK carries per-axis scale only approximately through rotated
     * children, so vertices land within a few 1e-4 of the extent. */
    float *out = malloc(sizeof(float) * 3 * (size_t)me->nverts);
    ab_model_mesh_skin(&m, me, bind, sk, out);
    for (long v = 0; v < me->nverts; v++) {
        const float *p = me->pos + v * 3;
        ab_v3 q = ab_model_m4_point(&me->bind_space, ab_v3_make(p[0], p[1], p[2]));
        assert_near(out[v * 3], q.x, 5e-4 * ext);
        assert_near(out[v * 3 + 1], q.y, 5e-4 * ext);
        assert_near(out[v * 3 + 2], q.z, 5e-4 * ext);
    }
    /* AB_MODEL_BIND_REST makes that pose the rest. */
    ab_model b;
    load_ok(path, AB_MODEL_BIND_REST, &a, &b);
    ab_xform *brest = calloc((size_t)n, sizeof *brest);
    rest_model(&b, NULL, brest);
    for (int j = 0; j < n; j++)
        assert_true(ab_v3_dist(brest[j].t, bind[j].t) < 1e-9 * ext);
    free(rest), free(bind), free(sk), free(out), free(brest);
    ab_arena_free(&a);
}

/* ---- rigged models: counts, bind pose, glTF vs Blender FBX ----------------------- */

typedef struct pair {
    const char *gltf, *fbx;
    int joints;
} pair;

static const pair pairs[] = {
    {"rigged/RiggedFigure/RiggedFigure.gltf", "rigged/derived/RiggedFigure_blender.fbx", 19},
    {"rigged/derived/BCN_Epileptic.glb", "rigged/derived/BCN_Epileptic_blender.fbx", 54},
    {"rigged/RobotExpressive.glb", "rigged/derived/RobotExpressive_blender.fbx", 43},
};

static void test_joint_counts(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof pairs / sizeof *pairs; i++) {
        const char *files[2] = {pairs[i].gltf, pairs[i].fbx};
        for (int k = 0; k < 2; k++) {
            UNIT_SHARED_OR_SKIP(path, files[k]);
            ab_arena a;
            ab_arena_init(&a);
            ab_model m;
            load_ok(path, AB_MODEL_NO_CLIPS, &a, &m);
            assert_int_equal(m.skel.count, pairs[i].joints);
            assert_true(ab_skel_validate(&m.skel, NULL));
            int skinned = 0;
            for (int s = 0; s < m.nmeshes; s++)
                if (m.meshes[s].binding == AB_MODEL_SKINNED) {
                    skinned++;
                    check_weights(&m, &m.meshes[s]);
                }
            assert_true(skinned > 0);
            ab_arena_free(&a);
        }
    }
}

/* Where the file's nodes are in the bind pose, FK of the rest pose times the
 * inverse bind matrices gives the mesh's bind space for every bone. */
static void test_rest_is_bind(void **state)
{
    (void)state;
    const char *files[] = {"rigged/RiggedFigure/RiggedFigure.gltf",
                           "rigged/derived/RiggedFigure_blender.fbx",
                           "rigged/derived/BCN_Epileptic.glb"};
    for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
        UNIT_SHARED_OR_SKIP(path, files[i]);
        ab_arena a;
        ab_arena_init(&a);
        ab_model m;
        load_ok(path, AB_MODEL_NO_CLIPS, &a, &m);
        int n = m.skel.count;
        ab_xform *rest = calloc((size_t)n, sizeof *rest);
        ab_model_m4 *sk = calloc((size_t)n, sizeof *sk);
        rest_model(&m, NULL, rest);
        double ext = extent_of(rest, n);
        assert_true(m.bind_dev < 1e-4);
        for (int s = 0; s < m.nmeshes; s++) {
            const ab_model_mesh *me = &m.meshes[s];
            ab_model_skin_matrices(&m, me, rest, sk);
            for (int j = 0; j < n; j++)
                assert_true(m4_dev(&sk[j], &me->bind_space) <
                            1e-4 * (m4_scale(&me->bind_space) + ext));
        }
        free(rest), free(sk);
        ab_arena_free(&a);
    }
}

/* Joint positions of the bind pose in file space, in meters. */
static void bind_positions_m(const ab_model *m, ab_v3 *out)
{
    ab_xform *model = calloc((size_t)m->skel.count, sizeof *model);
    ab_pose_to_model(&m->skel, m->bind_local, &m->root_xform, model);
    for (int j = 0; j < m->skel.count; j++)
        out[j] = ab_v3_scale(model[j].t, m->unit_m);
    free(model);
}

/* The glTF and its Blender FBX export (different node axes, a scale 100 node,
 * UnitScaleFactor in the metadata) put every joint at the same place once
 * both are in file space and meters. Blender's rest pose is the glTF's bind
 * pose, so bind poses are compared (RiggedFigure's rest poses too). */
static void test_gltf_vs_fbx(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof pairs / sizeof *pairs; i++) {
        UNIT_SHARED_OR_SKIP(pg, pairs[i].gltf);
        UNIT_SHARED_OR_SKIP(pf, pairs[i].fbx);
        ab_arena a;
        ab_arena_init(&a);
        ab_model g, f;
        load_ok(pg, AB_MODEL_NO_CLIPS | AB_MODEL_NO_MESHES, &a, &g);
        load_ok(pf, AB_MODEL_NO_CLIPS | AB_MODEL_NO_MESHES, &a, &f);
        assert_near(g.unit_m, 1.0, 0);
        assert_near(f.unit_m, 0.01, 1e-12); /* UnitScaleFactor 1: centimeters */
        assert_int_equal(g.skel.count, f.skel.count);
        int n = g.skel.count;
        ab_v3 *pgv = calloc((size_t)n, sizeof *pgv), *pfv = calloc((size_t)n, sizeof *pfv);
        bind_positions_m(&g, pgv);
        bind_positions_m(&f, pfv);
        double ext = 0;
        for (int j = 0; j < n; j++) {
            /* Same joint in the same depth-first place: names agree, or glTF
             * "nodes[K]" became Blender's "Node_K". */
            const char *a1 = g.skel.joints[j].name, *b1 = f.skel.joints[j].name;
            int k1, k2;
            if (sscanf(a1, "nodes[%d]", &k1) == 1 && sscanf(b1, "Node_%d", &k2) == 1)
                assert_int_equal(k1, k2);
            else
                assert_string_equal(a1, b1);
            assert_int_equal(g.skel.joints[j].parent, f.skel.joints[j].parent);
            ext = fmax(ext, ab_v3_dist(pgv[j], pgv[0]));
        }
        assert_true(ext > 0.5 && ext < 5); /* a humanoid in meters */
        for (int j = 0; j < n; j++)
            assert_true(ab_v3_dist(pgv[j], pfv[j]) < 1e-4);
        if (i == 0) {
            ab_xform *rg = calloc((size_t)n, sizeof *rg), *rf = calloc((size_t)n, sizeof *rf);
            rest_model(&g, &g.root_xform, rg);
            rest_model(&f, &f.root_xform, rf);
            for (int j = 0; j < n; j++)
                assert_true(ab_v3_dist(ab_v3_scale(rg[j].t, g.unit_m),
                                       ab_v3_scale(rf[j].t, f.unit_m)) < 1e-4);
            free(rg), free(rf);
        }
        free(pgv), free(pfv);
        ab_arena_free(&a);
    }
}

/* RobotExpressive: 4 skinned hand meshes, every other part rigid under a
 * bone; a rigid part skinned with the rest pose lands where its node puts it. */
static void test_rigid_parts(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "rigged/RobotExpressive.glb");
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    load_ok(path, AB_MODEL_NO_CLIPS, &a, &m);
    int n = m.skel.count, skinned = 0, rigid = 0;
    ab_xform *rest = calloc((size_t)n, sizeof *rest);
    ab_model_m4 *sk = calloc((size_t)n, sizeof *sk);
    rest_model(&m, NULL, rest);
    for (int s = 0; s < m.nmeshes; s++) {
        const ab_model_mesh *me = &m.meshes[s];
        if (me->binding == AB_MODEL_SKINNED) {
            skinned++;
            continue;
        }
        assert_int_equal(me->binding, AB_MODEL_RIGID);
        rigid++;
        assert_true(me->rigid_joint >= 0 && me->rigid_joint < n);
        /* The nearest joint above the mesh's node. */
        int p = me->node;
        while (m.nodes[p].joint < 0)
            p = m.nodes[p].parent;
        assert_int_equal(m.nodes[p].joint, me->rigid_joint);
        float *out = malloc(sizeof(float) * 3 * (size_t)me->nverts);
        ab_model_mesh_skin(&m, me, rest, sk, out);
        for (long v = 0; v < me->nverts; v++) {
            assert_int_equal(me->joints[v * 4], me->rigid_joint);
            assert_near(me->weights[v * 4], 1.0, 0);
            const float *q = me->pos + v * 3;
            ab_v3 w = ab_model_m4_point(&me->to_model, ab_v3_make(q[0], q[1], q[2]));
            double tol = 1e-5 * (fabs(w.x) + fabs(w.y) + fabs(w.z) + 1e-3);
            assert_near(out[v * 3], w.x, tol);
            assert_near(out[v * 3 + 1], w.y, tol);
            assert_near(out[v * 3 + 2], w.z, tol);
        }
        free(out);
    }
    assert_int_equal(skinned, 4);
    assert_int_equal(rigid + skinned, m.nmeshes);
    free(rest), free(sk);
    ab_arena_free(&a);
}

/* ---- clips ------------------------------------------------------------------------------ */

static bool quat_near(ab_quat a, ab_quat b, double tol)
{
    return fabs(fabs(ab_quat_dot(a, b)) - 1.0) <= tol;
}

/* At a key's time the sampled pose is that key; half-way between two keys it
 * is their lerp / slerp; joints a clip does not animate keep their rest. */
static void test_clip_sample_keys(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "thesis/models/protagonist.fbx");
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    load_ok(path, AB_MODEL_NO_MESHES, &a, &m);
    int ci = ab_model_clip_find(&m, "skeleton|kick1");
    assert_true(ci >= 0);
    const ab_model_clip *c = &m.clips[ci];
    ab_xform *local = calloc((size_t)m.skel.count, sizeof *local);
    int checked = 0;
    for (int j = 0; j < m.skel.count; j++) {
        int ti = c->joint_track[j];
        if (ti < 0)
            continue;
        const ab_model_track *tr = &c->tracks[ti];
        assert_int_equal(m.nodes[tr->node].joint, j);
        for (long k = 0; k < tr->nrot; k += 7) {
            ab_model_clip_sample(&m, ci, tr->rot[k].t / c->ticks_per_second, local, NULL);
            assert_true(quat_near(local[j].r, tr->rot[k].q, 1e-12));
            checked++;
        }
        for (long k = 0; k + 1 < tr->npos; k += 11) {
            double t0 = tr->pos[k].t, t1 = tr->pos[k + 1].t;
            ab_model_clip_sample(&m, ci, t0 / c->ticks_per_second, local, NULL);
            assert_true(ab_v3_dist(local[j].t, tr->pos[k].v) < 1e-9);
            ab_model_clip_sample(&m, ci, 0.5 * (t0 + t1) / c->ticks_per_second, local, NULL);
            ab_v3 mid = ab_v3_lerp(tr->pos[k].v, tr->pos[k + 1].v, 0.5);
            assert_true(ab_v3_dist(local[j].t, mid) < 1e-9);
        }
        for (long k = 0; k + 1 < tr->nrot; k += 13) {
            double t0 = tr->rot[k].t, t1 = tr->rot[k + 1].t;
            ab_model_clip_sample(&m, ci, 0.5 * (t0 + t1) / c->ticks_per_second, local, NULL);
            ab_quat mid = ab_quat_slerp(tr->rot[k].q, tr->rot[k + 1].q, 0.5);
            assert_true(quat_near(local[j].r, mid, 1e-12));
        }
    }
    assert_true(checked > 100);
    /* Beyond the end: the last keys. */
    ab_model_clip_sample(&m, ci, 1e6, local, NULL);
    const ab_model_track *t0 = &c->tracks[0];
    if (m.nodes[t0->node].joint >= 0 && t0->nrot > 0)
        assert_true(quat_near(local[m.nodes[t0->node].joint].r, t0->rot[t0->nrot - 1].q, 1e-12));
    free(local);
    ab_arena_free(&a);
}

static void test_clip_untracked_rest(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "rigged/RiggedFigure/RiggedFigure.gltf");
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    load_ok(path, AB_MODEL_NO_MESHES, &a, &m);
    assert_int_equal(m.nclips, 19); /* one per joint (COLLADA2GLTF) */
    ab_xform *local = calloc((size_t)m.skel.count, sizeof *local);
    for (int ci = 0; ci < m.nclips; ci++) {
        const ab_model_clip *c = &m.clips[ci];
        char want[32];
        snprintf(want, sizeof want, "clip%d", ci); /* the file names none */
        assert_string_equal(c->name, want);
        assert_near(c->ticks_per_second, 1000, 0); /* Assimp's glTF milliseconds */
        ab_model_clip_sample(&m, ci, 0.37, local, NULL);
        int tracked = 0;
        for (int j = 0; j < m.skel.count; j++) {
            if (c->joint_track[j] >= 0) {
                tracked++;
                continue;
            }
            const ab_joint *jt = &m.skel.joints[j];
            assert_memory_equal(&local[j].t, &jt->offset, sizeof jt->offset);
            assert_memory_equal(&local[j].r, &jt->rest_rot, sizeof jt->rest_rot);
            assert_memory_equal(&local[j].s, &jt->rest_scale, sizeof jt->rest_scale);
        }
        assert_int_equal(tracked, 1);
    }
    /* Native rate for glTF is 1000 fps: frames = round(duration) + 1. */
    long frames;
    double ft;
    assert_true(ab_model_clip_frames(&m, 0, (ab_rate){0, 1}, &frames, &ft, NULL));
    assert_int_equal(frames, (long)round(m.clips[0].duration) + 1);
    assert_near(ft, 0.001, 1e-15);
    free(local);
    ab_arena_free(&a);
}

/* Clip names as users give them: exact, else the part after the last '|',
 * preferring clips that animate something when several have that part. */
static void test_clip_resolve(void **state)
{
    (void)state;
    ab_model_clip clips[] = {
        {.name = "skeleton|kick1", .ntracks = 27},
        {.name = "boxing1", .ntracks = 27},
        {.name = "skeleton|boxing1", .ntracks = 27},
        {.name = "protagonist|kick1", .ntracks = 0},
        {.name = "a|b|walk", .ntracks = 1},
        {.name = "x|walk", .ntracks = 1},
        {.name = "m|still", .ntracks = 0},
        {.name = "n|still", .ntracks = 0},
        {.name = "plain", .ntracks = 0},
    };
    ab_model m;
    memset(&m, 0, sizeof m);
    m.clips = clips;
    m.nclips = (int)(sizeof clips / sizeof *clips);
    char why[AB_ERR_MSG_MAX];
    assert_int_equal(ab_model_clip_resolve(&m, "skeleton|kick1", why, sizeof why), 0);
    assert_int_equal(ab_model_clip_resolve(&m, "protagonist|kick1", why, sizeof why), 3);
    assert_int_equal(ab_model_clip_resolve(&m, "kick1", why, sizeof why), 0);
    assert_int_equal(ab_model_clip_resolve(&m, "boxing1", why, sizeof why), 1);
    assert_int_equal(ab_model_clip_resolve(&m, "plain", NULL, 0), 8);
    assert_int_equal(ab_model_clip_resolve(&m, "b|walk", NULL, 0), -1); /* not a part */
    assert_int_equal(ab_model_clip_resolve(&m, "walk", why, sizeof why), -1);
    assert_string_equal(why, "clip 'walk' is ambiguous (a|b|walk, x|walk): give the full name");
    assert_int_equal(ab_model_clip_resolve(&m, "still", why, sizeof why), -1);
    assert_string_equal(why, "clip 'still' is ambiguous (m|still, n|still): give the full name");
    assert_int_equal(ab_model_clip_resolve(&m, "Kick1", why, sizeof why), -1);
    assert_non_null(strstr(why, "no clip 'Kick1' (the clips: skeleton|kick1, boxing1, "));
    assert_non_null(strstr(why, ", plain)"));
    /* A list too long for a message ends in "..." */
    static ab_model_clip many[200];
    static char names[200][40];
    for (int i = 0; i < 200; i++) {
        snprintf(names[i], sizeof names[i], "armature|a_clip_with_a_long_name_%d", i);
        many[i].name = names[i];
    }
    m.clips = many;
    m.nclips = 200;
    assert_int_equal(ab_model_clip_resolve(&m, "nope", why, sizeof why), -1);
    size_t n = strlen(why);
    assert_true(n < sizeof why);
    assert_string_equal(why + n - 6, ", ...)");
    assert_non_null(strstr(why, "armature|a_clip_with_a_long_name_0, "));
    m.nclips = 0;
    assert_int_equal(ab_model_clip_resolve(&m, "nope", why, sizeof why), -1);
    assert_string_equal(why, "no clip 'nope' (the clips: none)");
}

/* Joint positions of a baked clip's frame (BVH semantics) against the model
 * FK'd with matrices straight from the sampled transforms. */
static void check_baked_frame(const ab_model *m, int ci, const ab_clip *bc, long f, bool file_axes,
                              double tol)
{
    int n = m->skel.count;
    ab_xform *local = calloc((size_t)n, sizeof *local), *bl = calloc((size_t)n, sizeof *bl);
    ab_xform *bm = calloc((size_t)n, sizeof *bm), chain;
    ab_model_m4 *g = calloc((size_t)n, sizeof *g), rinv;
    double t = fmin(f * bc->frame_time, ab_model_clip_seconds(&m->clips[ci]));
    ab_model_clip_sample(m, ci, t, local, &chain);
    ab_model_m4 top = ab_model_m4_from_xform(chain);
    if (!file_axes) {
        assert_true(ab_model_m4_inverse(&m->root_m4, &rinv));
        top = ab_model_m4_mul(&rinv, &top);
    }
    for (int j = 0; j < n; j++) {
        ab_model_m4 l = ab_model_m4_from_xform(local[j]);
        int p = m->skel.joints[j].parent;
        g[j] = ab_model_m4_mul(p >= 0 ? &g[p] : &top, &l);
    }
    ab_pose_from_channels(&bc->skel, ab_clip_frame(bc, f), bl);
    ab_pose_to_model(&bc->skel, bl, NULL, bm);
    for (int j = 0; j < n; j++) {
        ab_v3 want = {g[j].m[0][3], g[j].m[1][3], g[j].m[2][3]};
        if (!(ab_v3_dist(bm[j].t, want) < tol))
            fail_msg("frame %ld joint %s: %g %g %g vs %g %g %g", f, bc->skel.joints[j].name,
                     bm[j].t.x, bm[j].t.y, bm[j].t.z, want.x, want.y, want.z);
    }
    free(local), free(bl), free(bm), free(g);
}

static void test_clip_to_clip(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "thesis/models/protagonist.fbx");
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    load_ok(path, AB_MODEL_NO_MESHES, &a, &m);
    int ci = ab_model_clip_find(&m, "skeleton|kick1");
    const ab_model_clip *c = &m.clips[ci];
    ab_err e;
    err_init(&e);
    ab_clip bc;
    assert_true(ab_model_clip_to_clip(&m, ci, (ab_rate){0, 1}, 0, &a, &bc, &e));
    assert_int_equal(bc.frames, (long)round(c->duration) + 1);
    assert_int_equal(bc.declared_frames, bc.frames);
    assert_near(bc.frame_time, 1.0 / c->ticks_per_second, 1e-15);
    assert_true(ab_skel_validate(&bc.skel, NULL));
    assert_int_equal(bc.skel.count, m.skel.count);
    assert_int_equal(bc.skel.joints[0].nchan, 6);
    for (int j = 0; j < bc.skel.count; j++) {
        assert_string_equal(bc.skel.joints[j].name, m.skel.joints[j].name);
        assert_true(quat_near(bc.skel.joints[j].rest_rot, ab_quat_identity(), 0));
        assert_true(bc.skel.joints[j].nchan == 3 || bc.skel.joints[j].nchan == 6);
    }
    for (size_t k = 0; k < (size_t)bc.frames * (size_t)bc.skel.nchannels; k++)
        assert_true(isfinite(bc.values[k]));
    /* A joint without position channels may sit up to AB_MODEL_POS_REL_TOL
     * of the extent off its parent-relative place (the hip's 0.99992 scale
     * keys move its children by less); that adds up along a chain. */
    ab_xform *rest = calloc((size_t)m.skel.count, sizeof *rest);
    rest_model(&m, NULL, rest);
    int depth = 0;
    for (int j = 0; j < m.skel.count; j++) {
        int d = 0;
        for (int p = j; p >= 0; p = m.skel.joints[p].parent)
            d++;
        depth = d > depth ? d : depth;
    }
    double tol = (depth + 1) * AB_MODEL_POS_REL_TOL * extent_of(rest, m.skel.count);
    for (long f = 0; f < bc.frames; f += 8)
        check_baked_frame(&m, ci, &bc, f, false, tol);
    check_baked_frame(&m, ci, &bc, bc.frames - 1, false, tol);
    /* Euler curves continuous: the hint keeps steps between frames small. */
    for (long f = 1; f < bc.frames; f++)
        for (int k = 0; k < bc.skel.nchannels; k++) {
            const ab_joint *jt = NULL;
            for (int j = 0; j < bc.skel.count; j++)
                if (k >= bc.skel.joints[j].first_chan &&
                    k < bc.skel.joints[j].first_chan + bc.skel.joints[j].nchan)
                    jt = &bc.skel.joints[j];
            if (jt->chan[k - jt->first_chan] >= AB_CH_XROT)
                assert_true(fabs(ab_clip_frame(&bc, f)[k] - ab_clip_frame(&bc, f - 1)[k]) < 90);
        }
    /* File axes and another rate: frames = floor(seconds * fps) + 1, none
     * past the clip's end (as a BVH clip resamples). */
    ab_clip fc;
    assert_true(ab_model_clip_to_clip(&m, ci, (ab_rate){30, 1}, AB_MODEL_FILE_AXES, &a, &fc, &e));
    assert_int_equal(fc.frames, (long)floor(ab_model_clip_seconds(c) * 30 + 1e-9) + 1);
    assert_near(fc.frame_time, 1.0 / 30, 1e-15);
    for (long f = 0; f < fc.frames; f += 5)
        check_baked_frame(&m, ci, &fc, f, true, tol);
    /* A rational rate. */
    ab_clip nc;
    assert_true(ab_model_clip_to_clip(&m, ci, (ab_rate){30000, 1001}, 0, &a, &nc, &e));
    assert_near(nc.frame_time, 1001.0 / 30000, 1e-15);
    assert_int_equal(nc.frames, (long)floor(ab_model_clip_seconds(c) * 30000 / 1001) + 1);
    assert_true((double)(nc.frames - 1) * nc.frame_time <= ab_model_clip_seconds(c));
    /* Bad arguments. */
    assert_false(ab_model_clip_to_clip(&m, m.nclips, (ab_rate){0, 1}, 0, &a, &nc, &e));
    assert_int_equal(e.code, AB_E_RANGE);
    err_init(&e);
    assert_false(ab_model_clip_to_clip(&m, ci, (ab_rate){-5, 1}, 0, &a, &nc, &e));
    assert_int_equal(e.code, AB_E_RANGE);
    err_init(&e);
    assert_false(ab_model_clip_frames(&m, ci, (ab_rate){1000000000, 1}, &nc.frames,
                                      &nc.frame_time, &e));
    assert_int_equal(e.code, AB_E_LIMIT);
    free(rest);
    ab_arena_free(&a);
}

/* One joint position from the crosscheck oracle JSON ({"frames":{"F":{"NAME":
 * [x,y,z],...},...}}); false when absent. */
static bool oracle_pos(const char *json, long frame, const char *name, ab_v3 *out)
{
    const char *fr = strstr(json, "\"frames\":{");
    char key[320];
    snprintf(key, sizeof key, "\"%ld\":{", frame);
    const char *p = fr ? strstr(fr, key) : NULL;
    const char *end = p ? strchr(p, '}') : NULL;
    snprintf(key, sizeof key, "\"%s\":[", name);
    const char *q = p ? strstr(p, key) : NULL;
    if (!q || q > end)
        return false;
    return sscanf(q + strlen(key), "%lf,%lf,%lf", &out->x, &out->y, &out->z) == 3;
}

/* A BVH read through Assimp (no skin: its skeleton mesh's bones), baked at
 * its native rate, against the crosscheck's Assimp oracle: joint positions
 * the Python evaluator computed from Assimp's own scene. */
static void test_bvh_through_assimp(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "cmu/01_01_first240.bvh");
    UNIT_SHARED_OR_SKIP(opath, "cmu/01_01_first240.assimp.json");
    size_t jlen;
    char *json = read_all(opath, &jlen);
    json[jlen] = '\0';
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    load_ok(path, 0, &a, &m);
    assert_string_equal(m.skel.joints[0].name, "Hips");
    assert_int_equal(m.nclips, 1);
    assert_near(m.clips[0].ticks_per_second, 120, 1e-9);
    ab_clip bc;
    ab_err e;
    err_init(&e);
    assert_true(ab_model_clip_to_clip(&m, 0, (ab_rate){0, 1}, AB_MODEL_FILE_AXES, &a, &bc, &e));
    assert_int_equal(bc.frames, 240);
    int n = bc.skel.count;
    ab_xform *local = calloc((size_t)n, sizeof *local), *model = calloc((size_t)n, sizeof *model);
    long frames[] = {0, 1, 77, 120, 239};
    int compared = 0;
    for (size_t i = 0; i < sizeof frames / sizeof *frames; i++) {
        ab_pose_from_channels(&bc.skel, ab_clip_frame(&bc, frames[i]), local);
        ab_pose_to_model(&bc.skel, local, NULL, model);
        for (int j = 0; j < n; j++) {
            char name[300];
            const char *jn = bc.skel.joints[j].name;
            if (strncmp(jn, "EndSite_", 8) == 0)
                snprintf(name, sizeof name, "%s.End", jn + 8);
            else
                snprintf(name, sizeof name, "%s", jn);
            ab_v3 want;
            assert_true(oracle_pos(json, frames[i], name, &want));
            if (!(ab_v3_dist(model[j].t, want) < 1e-4))
                fail_msg("frame %ld %s: %g %g %g vs %g %g %g", frames[i], name, model[j].t.x,
                         model[j].t.y, model[j].t.z, want.x, want.y, want.z);
            compared++;
        }
    }
    assert_int_equal(compared, 5 * 38);
    free(local), free(model), free(json);
    ab_arena_free(&a);
}

/* The BVH rest skeleton: identity rest rotations, FK to the joints' node
 * positions (the exact matrix products), in model and in file space. */
static void test_bvh_skel(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "rigged/derived/BCN_Epileptic_blender.fbx");
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    load_ok(path, AB_MODEL_NO_MESHES | AB_MODEL_NO_CLIPS, &a, &m);
    int n = m.skel.count;
    ab_xform *want = calloc((size_t)n, sizeof *want), *got = calloc((size_t)n, sizeof *got);
    ab_xform *loc = calloc((size_t)n, sizeof *loc);
    for (int axes = 0; axes < 2; axes++) {
        ab_skel s;
        assert_true(ab_model_bvh_skel(&m, axes ? AB_MODEL_FILE_AXES : 0, &a, &s, NULL));
        assert_true(ab_skel_validate(&s, NULL));
        ab_model_m4 rinv;
        assert_true(ab_model_m4_inverse(&m.root_m4, &rinv));
        for (int j = 0; j < n; j++) {
            ab_model_m4 gl = m.nodes[m.joint_node[j]].global;
            if (!axes)
                gl = ab_model_m4_mul(&rinv, &gl);
            want[j].t = ab_v3_make(gl.m[0][3], gl.m[1][3], gl.m[2][3]);
        }
        ab_pose_rest(&s, loc);
        ab_pose_to_model(&s, loc, NULL, got);
        double ext = extent_of(want, n);
        for (int j = 0; j < n; j++) {
            assert_true(quat_near(s.joints[j].rest_rot, ab_quat_identity(), 0));
            assert_true(ab_v3_dist(s.joints[j].rest_scale, ab_v3_make(1, 1, 1)) == 0);
            assert_true(ab_v3_dist(got[j].t, want[j].t) < 1e-9 * ext);
        }
    }
    free(want), free(got), free(loc);
    ab_arena_free(&a);
}

/* ---- scene meshes ---------------------------------------------------------------------- */

static void test_scene_flatten(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "thesis/models/testRoomLedge.obj");
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    load_ok(path, AB_MODEL_FLATTEN, &a, &m);
    assert_int_equal(m.skel.count, 0);
    const ab_model_tris *w = &m.world;
    assert_true(w->ntris > 0);
    long tris = 0;
    int objects = 0;
    for (int s = 0; s < m.nmeshes; s++) {
        assert_int_equal(m.meshes[s].binding, AB_MODEL_STATIC);
        tris += m.meshes[s].ntris;
        if (s == 0 || m.meshes[s].node != m.meshes[s - 1].node)
            objects++;
    }
    assert_int_equal(objects, 25);
    assert_int_equal(w->ntris, tris);
    for (long v = 0; v < w->nverts * 3; v++)
        assert_true(isfinite(w->pos[v]));
    for (long t = 0; t < w->ntris * 3; t++)
        assert_true(w->idx[t] < (uint32_t)w->nverts);
    ab_v3 size = ab_v3_sub(w->max, w->min);
    assert_true(size.x > 1 && size.y > 1 && size.z > 1);
    assert_true(size.x < 1e4 && size.y < 1e4 && size.z < 1e4);
    for (long v = 0; v < w->nverts; v++) {
        assert_true(w->pos[v * 3] >= w->min.x && w->pos[v * 3] <= w->max.x);
        assert_true(w->pos[v * 3 + 1] >= w->min.y && w->pos[v * 3 + 1] <= w->max.y);
    }
    ab_arena_free(&a);
}

/* FBX and glTF flatten with their node transforms: the world triangles are
 * each instance's vertices through to_file. */
static void test_scene_flatten_transforms(void **state)
{
    (void)state;
    const char *files[] = {"thesis/models/protagonist.fbx", "rigged/RobotExpressive.glb"};
    for (size_t i = 0; i < 2; i++) {
        UNIT_SHARED_OR_SKIP(path, files[i]);
        ab_arena a;
        ab_arena_init(&a);
        ab_model m;
        load_ok(path, AB_MODEL_FLATTEN | AB_MODEL_NO_CLIPS, &a, &m);
        long v0 = 0, t0 = 0;
        for (int s = 0; s < m.nmeshes; s++) {
            const ab_model_mesh *me = &m.meshes[s];
            for (long v = 0; v < me->nverts; v++) {
                const float *p = me->pos + v * 3;
                ab_v3 q = ab_model_m4_point(&me->to_file, ab_v3_make(p[0], p[1], p[2]));
                const float *o = m.world.pos + (v0 + v) * 3;
                double tol = 1e-5 * (fabs(q.x) + fabs(q.y) + fabs(q.z) + 1e-3);
                assert_near(o[0], q.x, tol);
                assert_near(o[1], q.y, tol);
                assert_near(o[2], q.z, tol);
            }
            for (long t = 0; t < me->ntris * 3; t++)
                assert_int_equal(m.world.idx[t0 * 3 + t], me->idx[t] + (uint32_t)v0);
            v0 += me->nverts;
            t0 += me->ntris;
        }
        assert_int_equal(m.world.nverts, v0);
        assert_int_equal(m.world.ntris, t0);
        ab_arena_free(&a);
    }
}

/* ---- hand-written fixtures ------------------------------------------------------------ */

/* A DirectX .X text: Root > J0 > J1 > J2 > J3 > J4 (each 1 up in Y), and a
 * mesh of 4 vertices beside them. Weights (per vertex, by position):
 *   (0,0,0): J0 .1 J1 .2 J2 .3 J3 .4 J4 .5  -> J4 J3 J2 J1, /1.4
 *   (1,0,0): J1 .25 J0 .25                  -> J0 .5 J1 .5
 *   (0,1,0): J0 3                           -> J0 1
 *   (1,1,0): none                           -> rigid on J0 (the root)
 * A clip on J0: translation (0,1,0) -> (0,2,0) and rotation 0 -> 90 deg
 * about X over 10 ticks. */
typedef struct xfix {
    const char *bone0; /* name in J0's SkinWeights. Default: "J0" */
    const char *j2;    /* name of the J2 frame. Default: "J2" */
    int tps;           /* AnimTicksPerSecond, 0 = none */
    bool backwards;    /* keys written in falling time */
} xfix;

static const char *xmat(char *buf, double ty)
{
    snprintf(buf, 256,
             "1.000000,0.000000,0.000000,0.000000,0.000000,1.000000,0.000000,0.000000,"
             "0.000000,0.000000,1.000000,0.000000,0.000000,%f,0.000000,1.000000;;",
             ty);
    return buf;
}

static size_t make_x(char *out, size_t cap, const xfix *fx)
{
    char m0[256], m1[256];
    size_t n = 0;
#define PUT(...) n += (size_t)snprintf(out + n, cap - n, __VA_ARGS__)
    PUT("xof 0303txt 0032\n");
    if (fx->tps)
        PUT("AnimTicksPerSecond {\n %d;\n}\n", fx->tps);
    PUT("Frame Root {\n FrameTransformMatrix {\n %s\n }\n", xmat(m0, 0));
    const char *names[5] = {"J0", "J1", fx->j2 ? fx->j2 : "J2", "J3", "J4"};
    for (int k = 0; k < 5; k++)
        PUT("Frame %s {\n FrameTransformMatrix {\n %s\n }\n", names[k], xmat(m0, 1));
    for (int k = 0; k < 5; k++)
        PUT("}\n");
    PUT("Frame MeshNode {\n FrameTransformMatrix {\n %s\n }\n", xmat(m0, 0));
    PUT("Mesh m {\n 4;\n 0.000000;0.000000;0.000000;,\n 1.000000;0.000000;0.000000;,\n"
        " 0.000000;1.000000;0.000000;,\n 1.000000;1.000000;0.000000;;\n"
        " 2;\n 3;0,1,2;,\n 3;1,3,2;;\n");
    struct {
        const char *bone;
        int n, v[3];
        double w[3];
    } sw[5] = {{fx->bone0 ? fx->bone0 : "J0", 3, {0, 1, 2}, {0.1, 0.25, 3.0}},
               {"J1", 2, {0, 1, 0}, {0.2, 0.25, 0}},
               {"J2", 1, {0, 0, 0}, {0.3, 0, 0}},
               {"J3", 1, {0, 0, 0}, {0.4, 0, 0}},
               {"J4", 1, {0, 0, 0}, {0.5, 0, 0}}};
    for (int b = 0; b < 5; b++) {
        PUT(" SkinWeights {\n  \"%s\";\n  %d;\n  ", sw[b].bone, sw[b].n);
        for (int i = 0; i < sw[b].n; i++)
            PUT("%d%s", sw[b].v[i], i + 1 < sw[b].n ? "," : ";\n  ");
        for (int i = 0; i < sw[b].n; i++)
            PUT("%f%s", sw[b].w[i], i + 1 < sw[b].n ? "," : ";\n  ");
        PUT("%s\n }\n", xmat(m1, -(b + 1)));
    }
    PUT("}\n}\n}\n");
    int t0 = fx->backwards ? 10 : 0, t1 = fx->backwards ? 0 : 10;
    double s = sqrt(0.5);
    PUT("AnimationSet clip {\n Animation {\n  { J0 }\n  AnimationKey {\n   0;\n   2;\n"
        "   %d;4;%f,%f,0.000000,0.000000;;,\n   %d;4;%f,%f,0.000000,0.000000;;;\n  }\n",
        t0, fx->backwards ? s : 1.0, fx->backwards ? s : 0.0, t1, fx->backwards ? 1.0 : s,
        fx->backwards ? 0.0 : s);
    PUT("  AnimationKey {\n   2;\n   2;\n   %d;3;0.000000,%f,0.000000;;,\n"
        "   %d;3;0.000000,%f,0.000000;;;\n  }\n }\n}\n",
        t0, fx->backwards ? 2.0 : 1.0, t1, fx->backwards ? 1.0 : 2.0);
#undef PUT
    assert_true(n < cap);
    return n;
}

static long vertex_at(const ab_model_mesh *me, double x, double y)
{
    for (long v = 0; v < me->nverts; v++)
        if (fabs(me->pos[v * 3] - x) < 1e-6 && fabs(me->pos[v * 3 + 1] - y) < 1e-6)
            return v;
    fail_msg("no vertex at %g %g", x, y);
    return -1;
}

static void test_x_fixture_weights(void **state)
{
    (void)state;
    static char buf[16384];
    xfix fx = {0};
    size_t len = make_x(buf, sizeof buf, &fx);
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    ab_err e;
    assert_int_equal(bytes_code(buf, len, "x", &a, &m, &e), AB_E_OK);
    assert_int_equal(m.skel.count, 5);
    assert_string_equal(m.skel.joints[0].name, "J0");
    assert_int_equal(m.nchain, 1); /* Root */
    assert_int_equal(m.nmeshes, 1);
    const ab_model_mesh *me = &m.meshes[0];
    assert_int_equal(me->binding, AB_MODEL_SKINNED);
    check_weights(&m, me);
    long v = vertex_at(me, 0, 0);
    const uint16_t *j = me->joints + v * 4;
    const float *w = me->weights + v * 4;
    static const char *const order[4] = {"J4", "J3", "J2", "J1"};
    for (int k = 0; k < 4; k++) {
        assert_string_equal(m.skel.joints[j[k]].name, order[k]);
        assert_near(w[k], (0.5 - 0.1 * k) / 1.4, 1e-7);
    }
    v = vertex_at(me, 1, 0);
    assert_int_equal(me->joints[v * 4], 0);
    assert_int_equal(me->joints[v * 4 + 1], 1);
    assert_near(me->weights[v * 4], 0.5, 1e-7);
    assert_near(me->weights[v * 4 + 1], 0.5, 1e-7);
    v = vertex_at(me, 0, 1);
    assert_int_equal(me->joints[v * 4], 0);
    assert_near(me->weights[v * 4], 1, 0);
    v = vertex_at(me, 1, 1);
    assert_int_equal(me->joints[v * 4], me->rigid_joint);
    assert_int_equal(me->rigid_joint, 0);
    assert_near(me->weights[v * 4], 1, 0);
    assert_int_equal(me->nrigid, 1);
    assert_int_equal(me->nover, 1);
    assert_near(me->wsum_min, 0.5, 1e-6);
    assert_near(me->wsum_max, 3.0, 1e-6);
    /* Skinned at rest = bind (the offsets are the joints' inverses). */
    ab_xform rest[5];
    rest_model(&m, NULL, rest);
    assert_true(m.bind_dev < 1e-9);
    float out[12];
    ab_model_m4 sk[5];
    ab_model_mesh_skin(&m, me, rest, sk, out);
    for (int k = 0; k < 12; k++)
        assert_near(out[k], me->pos[k], 1e-6);
    ab_arena_free(&a);
}

static void test_x_fixture_clip(void **state)
{
    (void)state;
    static char buf[16384];
    for (int tps = 0; tps <= 30; tps += 30) {
        xfix fx = {.tps = tps};
        size_t len = make_x(buf, sizeof buf, &fx);
        ab_arena a;
        ab_arena_init(&a);
        ab_model m;
        ab_err e;
        assert_int_equal(bytes_code(buf, len, "x", &a, &m, &e), AB_E_OK);
        assert_int_equal(m.nclips, 1);
        const ab_model_clip *c = &m.clips[0];
        assert_string_equal(c->name, "clip");
        /* 0 ticks per second means 25, never a division by zero. */
        assert_near(c->ticks_per_second, tps ? tps : AB_MODEL_DEFAULT_TPS, 0);
        assert_int_equal(c->tps_defaulted, tps == 0);
        assert_near(c->duration, 10, 0);
        ab_xform local[5], root;
        ab_model_clip_sample(&m, 0, 5.0 / c->ticks_per_second, local, &root);
        assert_near(local[0].t.y, 1.5, 1e-9);
        /* The file writes sqrt(1/2) with 6 decimals. */
        assert_near(ab_quat_angle(local[0].r) * AB_RAD2DEG, 45, 1e-3);
        assert_near(fabs(local[0].r.x), sin(22.5 * AB_DEG2RAD), 1e-5);
        for (int k = 1; k < 5; k++)
            assert_near(local[k].t.y, 1, 1e-12);
        ab_model_clip_sample(&m, 0, -3, local, NULL); /* clamped to the start */
        assert_near(local[0].t.y, 1, 1e-12);
        long frames;
        double ft;
        assert_true(ab_model_clip_frames(&m, 0, (ab_rate){0, 1}, &frames, &ft, NULL));
        assert_int_equal(frames, 11);
        assert_near(ft, 1.0 / c->ticks_per_second, 1e-15);
        ab_clip bc;
        assert_true(ab_model_clip_to_clip(&m, 0, (ab_rate){0, 1}, 0, &a, &bc, &e));
        assert_int_equal(bc.frames, 11);
        /* The root's Y position channel follows the keys: 1 -> 2. */
        assert_near(ab_clip_frame(&bc, 0)[1], 1, 1e-9);
        assert_near(ab_clip_frame(&bc, 10)[1], 2, 1e-9);
        assert_near(ab_clip_frame(&bc, 5)[1], 1.5, 1e-9);
        ab_arena_free(&a);
    }
}

static void test_x_fixture_errors(void **state)
{
    (void)state;
    static char buf[16384];
    struct {
        xfix fx;
        ab_errcode code;
        const char *needle;
    } cases[] = {
        {{.j2 = "J1"}, AB_E_DUPLICATE, "J1"},
        {{.backwards = true}, AB_E_RANGE, "back in time"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        size_t len = make_x(buf, sizeof buf, &cases[i].fx);
        ab_arena a;
        ab_arena_init(&a);
        ab_model m;
        ab_err e;
        assert_int_equal(bytes_code(buf, len, "x", &a, &m, &e), cases[i].code);
        assert_non_null(strstr(e.msg, cases[i].needle));
        assert_int_equal(m.skel.count, 0);
        assert_null(m.meshes);
        assert_int_equal(a.allocated, 0); /* rolled back */
        ab_arena_free(&a);
    }
}

/* A skin bone no node carries (an exporter that left a joint's frame
 * out): the model loads, with a warning, its weights left out (the whole
 * file was refused); the other bones keep theirs. */
static void test_x_fixture_nodeless_bone(void **state)
{
    (void)state;
    static char buf[16384];
    xfix fx = {.bone0 = "nosuch"};
    size_t len = make_x(buf, sizeof buf, &fx);
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    ab_err e;
    int before = count_warnings;
    assert_int_equal(bytes_code(buf, len, "x", &a, &m, &e), AB_E_OK);
    assert_int_equal(count_warnings, before + 1);
    assert_int_equal(m.nmeshes, 1);
    const ab_model_mesh *me = &m.meshes[0];
    check_weights(&m, me);
    for (long v = 0; v < me->nverts; v++)
        for (int k = 0; k < 4; k++)
            if (me->weights[v * 4 + k] > 0)
                assert_true(me->joints[v * 4 + k] < m.skel.count);
    ab_arena_free(&a);
}

/* A hierarchy deeper than AB_MODEL_MAX_DEPTH fails fast and cleanly. */
static void test_deep_hierarchy(void **state)
{
    (void)state;
    size_t cap = 1 << 20;
    char *buf = malloc(cap), m0[256];
    size_t n = (size_t)snprintf(buf, cap, "xof 0303txt 0032\n");
    int depth = AB_MODEL_MAX_DEPTH + 50;
    for (int k = 0; k < depth; k++)
        n += (size_t)snprintf(buf + n, cap - n, "Frame F%d {\nFrameTransformMatrix {\n%s\n}\n", k,
                              xmat(m0, 1));
    for (int k = 0; k < depth; k++)
        n += (size_t)snprintf(buf + n, cap - n, "}\n");
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    ab_err e;
    assert_int_equal(bytes_code(buf, n, "x", &a, &m, &e), AB_E_LIMIT);
    assert_non_null(strstr(e.msg, "deeper"));
    free(buf);
    ab_arena_free(&a);
}

static void test_obj_numbers(void **state)
{
    (void)state;
    const char *texts[] = {"o a\nv 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n",
                           "o a\nv 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n"};
    for (size_t i = 0; i < 2; i++) {
        ab_arena a;
        ab_arena_init(&a);
        ab_model m;
        ab_err e;
        assert_int_equal(bytes_code(texts[i], strlen(texts[i]), "obj", &a, &m, &e), AB_E_NUMBER);
        ab_arena_free(&a);
    }
    /* Lines and points are left out with a warning; triangles stay. */
    const char *lines = "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\nl 3 4\np 4\n";
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    ab_err e;
    count_warnings = 0;
    assert_int_equal(bytes_code(lines, strlen(lines), "obj", &a, &m, &e), AB_E_OK);
    assert_int_equal(m.nmeshes, 1);
    assert_int_equal(m.meshes[0].ntris, 1);
    assert_true(m.meshes[0].dropped_faces > 0);
    assert_true(count_warnings > 0);
    ab_arena_free(&a);
}

/* ---- bad input ------------------------------------------------------------------------- */

static void test_missing_and_empty(void **state)
{
    (void)state;
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    ab_err e;
    assert_int_equal(load_code("/nonexistent/dir/model.fbx", &a, &m, &e), AB_E_IO);
    assert_string_equal(e.path, "/nonexistent/dir/model.fbx");
    char tmpl[] = "/tmp/ab_model_empty_XXXXXX";
    int fd = mkstemp(tmpl);
    assert_true(fd >= 0);
    close(fd);
    assert_int_equal(load_code(tmpl, &a, &m, &e), AB_E_TRUNCATED);
    assert_string_equal(e.path, tmpl);
    unlink(tmpl);
    assert_int_equal(load_code("/tmp", &a, &m, &e), AB_E_IO);
    assert_int_equal(bytes_code("", 0, "obj", &a, &m, &e), AB_E_TRUNCATED);
    assert_int_equal(a.allocated, 0);
    ab_arena_free(&a);
}

/* A glb cut short, from memory and from a file: a clean error or (where the
 * cut spares everything Assimp reads) a valid model. */
static void test_truncated_glb(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "rigged/derived/BCN_Epileptic.glb");
    size_t len;
    char *bytes = read_all(path, &len);
    size_t cuts[] = {1, 4, 12, 20, 64, 1000, len / 3, len / 2, len - 1000, len - 1};
    char tmpl[] = "/tmp/ab_model_cut_XXXXXX";
    int fd = mkstemp(tmpl);
    assert_true(fd >= 0);
    close(fd);
    for (size_t i = 0; i < sizeof cuts / sizeof *cuts; i++) {
        ab_arena a;
        ab_arena_init(&a);
        ab_model m;
        ab_err e;
        ab_errcode c1 = bytes_code(bytes, cuts[i], "glb", &a, &m, &e);
        if (c1 == AB_E_OK)
            assert_int_equal(m.skel.count, 54);
        FILE *f = fopen(tmpl, "wb");
        assert_non_null(f);
        assert_int_equal(fwrite(bytes, 1, cuts[i], f), cuts[i]);
        fclose(f);
        ab_errcode c2 = load_code(tmpl, &a, &m, &e);
        if (c2 == AB_E_OK)
            assert_int_equal(m.skel.count, 54);
        else
            assert_string_equal(e.path, tmpl);
        assert_int_equal(c1 == AB_E_OK, c2 == AB_E_OK);
        ab_arena_free(&a);
    }
    unlink(tmpl);
    /* And whole, from memory: the same model as from the file. */
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    ab_err e;
    assert_int_equal(bytes_code(bytes, len, "glb", &a, &m, &e), AB_E_OK);
    assert_int_equal(m.skel.count, 54);
    assert_int_equal(m.nmeshes, 3);
    free(bytes);
    ab_arena_free(&a);
}

static void test_invalid_models(void **state)
{
    (void)state;
    struct {
        const char *file;
        ab_errcode code; /* AB_E_OK: any clean outcome */
    } cases[] = {
        /* OutOfMemory.off is left out: Assimp's OFF reader alone spends
         * minutes and gigabytes on its vertex count before anything can be
         * checked (its failure mode is test_vertex_count_limit's). */
        {"empty.3ds", AB_E_TRUNCATED},   {"empty.obj", AB_E_TRUNCATED},
        {"empty.x", AB_E_TRUNCATED},     {"malformed.obj", AB_E_SYNTAX},
        {"malformed2.obj", AB_E_OK},     {"emptyIrrMesh.xml", AB_E_SYNTAX},
        {"readme.txt", AB_E_UNSUPPORTED},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        char path[512];
        snprintf(path, sizeof path, "%s/invalid/%s", TESTMODELS, cases[i].file);
        if (access(path, R_OK) != 0)
            skip();
        ab_arena a;
        ab_arena_init(&a);
        ab_model m;
        ab_err e;
        ab_errcode c = load_code(path, &a, &m, &e);
        if (cases[i].code != AB_E_OK)
            assert_int_equal(c, cases[i].code);
        if (c != AB_E_OK)
            assert_string_equal(e.path, path);
        ab_arena_free(&a);
    }
}

/* An OFF file claiming more vertices than it holds (as the test models'
 * OutOfMemory.off does): the count is refused before Assimp's
 * post-processing runs (its Triangulate aborts the process on the faces such
 * a file produces). */
static void test_vertex_count_limit(void **state)
{
    (void)state;
    char text[128];
    snprintf(text, sizeof text, "OFF\n%ld 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
             AB_MODEL_MAX_VERTICES + 1);
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    ab_err e;
    assert_int_equal(bytes_code(text, strlen(text), "off", &a, &m, &e), AB_E_LIMIT);
    assert_non_null(strstr(e.msg, "vertices"));
    ab_arena_free(&a);
}

/* A .gltf from memory cannot reach its .bin: a clean error. */
static void test_gltf_bytes_without_bin(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "rigged/RiggedFigure/RiggedFigure.gltf");
    size_t len;
    char *bytes = read_all(path, &len);
    ab_arena a;
    ab_arena_init(&a);
    ab_model m;
    ab_err e;
    assert_int_not_equal(bytes_code(bytes, len, "gltf", &a, &m, &e), AB_E_OK);
    free(bytes);
    ab_arena_free(&a);
}

/* ---- failure injection ---------------------------------------------------------------- */

/* Small arena blocks so that nearly every allocation the loader makes asks
 * for memory: each one then fails in turn. */
#define FI_BLOCK 64

static void test_fail_every_allocation(void **state)
{
    (void)state;
    UNIT_SHARED_OR_SKIP(path, "rigged/RiggedFigure/RiggedFigure.gltf");
    ab_model_opts o = {AB_MODEL_FLATTEN};
    ab_arena a;
    ab_arena_init(&a);
    a.block_size = FI_BLOCK;
    ab_model m;
    ab_err e;
    ab_mem_fail_after(-1);
    err_init(&e);
    assert_true(ab_model_load(path, &o, &a, &m, &e));
    long total = ab_mem_count();
    assert_true(total > 20);
    ab_arena_free(&a);
    for (long k = 0; k < total; k++) {
        ab_arena_init(&a);
        a.block_size = FI_BLOCK;
        err_init(&e);
        ab_mem_fail_after(k);
        bool ok = ab_model_load(path, &o, &a, &m, &e);
        ab_mem_fail_after(-1);
        if (ok)
            fail_msg("allocation %ld of %ld failed but the load succeeded", k, total);
        assert_int_equal(e.code, AB_E_NOMEM);
        assert_string_equal(e.path, path);
        assert_int_equal(m.skel.count, 0);
        assert_int_equal(a.allocated, 0);
        ab_arena_free(&a);
    }
    /* Baking a clip, too (into an arena of its own, fresh each time, so every
     * attempt makes the same allocations). */
    ab_arena_init(&a);
    assert_true(ab_model_load(path, NULL, &a, &m, NULL));
    ab_clip c;
    ab_arena b;
    ab_arena_init(&b);
    b.block_size = FI_BLOCK;
    ab_mem_fail_after(-1);
    assert_true(ab_model_clip_to_clip(&m, 0, (ab_rate){30, 1}, 0, &b, &c, NULL));
    long bake = ab_mem_count();
    assert_true(bake > 2);
    ab_arena_free(&b);
    for (long k = 0; k < bake; k++) {
        ab_arena_init(&b);
        b.block_size = FI_BLOCK;
        err_init(&e);
        ab_mem_fail_after(k);
        bool ok = ab_model_clip_to_clip(&m, 0, (ab_rate){30, 1}, 0, &b, &c, &e);
        ab_mem_fail_after(-1);
        assert_false(ok);
        assert_int_equal(e.code, AB_E_NOMEM);
        assert_null(c.values);
        assert_int_equal(b.allocated, 0);
        ab_arena_free(&b);
    }
    ab_mem_fail_after(-1);
    ab_arena_free(&a);
}

/* An optional argument runs only the tests whose names match it (cmocka's
 * filter syntax, e.g. "test_clip*"). */
/* A clip's frames are those whose times lie within it, at the native rate
 * and at another: none past its end, and a duration a rounding short of a
 * whole number of frames still ends on that frame. */
static void test_clip_frames_within_clip(void **state)
{
    (void)state;
    ab_model_clip c;
    memset(&c, 0, sizeof c);
    c.name = "c";
    c.ticks_per_second = 1000;
    ab_model m;
    memset(&m, 0, sizeof m);
    m.path = "m";
    m.nclips = 1;
    m.clips = &c;
    long frames;
    double ft;
    c.duration = 11966.6672; /* frames 0..11966 */
    assert_true(ab_model_clip_frames(&m, 0, (ab_rate){0, 1}, &frames, &ft, NULL));
    assert_int_equal(frames, 11967);
    c.duration = 276.9999999987; /* frames 0..277 */
    assert_true(ab_model_clip_frames(&m, 0, (ab_rate){0, 1}, &frames, &ft, NULL));
    assert_int_equal(frames, 278);
    c.ticks_per_second = 60;
    c.duration = 64; /* 1.0667 s: at 30000/1001, frames 0..31 */
    assert_true(ab_model_clip_frames(&m, 0, (ab_rate){30000, 1001}, &frames, &ft, NULL));
    assert_int_equal(frames, 32);
    assert_true((double)(frames - 1) * ft <= ab_model_clip_seconds(&c));
    assert_true(ab_model_clip_frames(&m, 0, (ab_rate){30, 1}, &frames, &ft, NULL));
    assert_int_equal(frames, 33); /* exactly 32 frame times long */
}

int main(int argc, char **argv)
{
    if (argc > 1)
        cmocka_set_test_filter(argv[1]);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_protagonist),
        cmocka_unit_test(test_protagonist_bind),
        cmocka_unit_test(test_joint_counts),
        cmocka_unit_test(test_rest_is_bind),
        cmocka_unit_test(test_gltf_vs_fbx),
        cmocka_unit_test(test_rigid_parts),
        cmocka_unit_test(test_clip_sample_keys),
        cmocka_unit_test(test_clip_untracked_rest),
        cmocka_unit_test(test_clip_resolve),
        cmocka_unit_test(test_clip_to_clip),
        cmocka_unit_test(test_clip_frames_within_clip),
        cmocka_unit_test(test_bvh_skel),
        cmocka_unit_test(test_bvh_through_assimp),
        cmocka_unit_test(test_scene_flatten),
        cmocka_unit_test(test_scene_flatten_transforms),
        cmocka_unit_test(test_x_fixture_weights),
        cmocka_unit_test(test_x_fixture_clip),
        cmocka_unit_test(test_x_fixture_errors),
        cmocka_unit_test(test_x_fixture_nodeless_bone),
        cmocka_unit_test(test_deep_hierarchy),
        cmocka_unit_test(test_obj_numbers),
        cmocka_unit_test(test_missing_and_empty),
        cmocka_unit_test(test_truncated_glb),
        cmocka_unit_test(test_invalid_models),
        cmocka_unit_test(test_vertex_count_limit),
        cmocka_unit_test(test_gltf_bytes_without_bin),
        cmocka_unit_test(test_fail_every_allocation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
