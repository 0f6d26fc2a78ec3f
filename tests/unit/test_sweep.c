/* What the follow camera stands on: sphere sweeps against static triangles
 * (render/sweep.h) and the bounds of a skinned mesh (render/mesh.h). */
#include "tests/unit/unit.h"

#include "core/arena.h"
#include "render/sweep.h"

/* A deterministic generator for the random cases. */
static double rnd(unsigned *s)
{
    *s = *s * 1103515245u + 12345u;
    return (double)((*s >> 8) & 0xffffff) / (double)0x1000000;
}

static void add_triangle(ab_mesh *m, ab_v3 a, ab_v3 b, ab_v3 c)
{
    ab_err err = {0};
    ab_v3 p[3] = {a, b, c};
    uint32_t base = (uint32_t)m->nv;
    for (int k = 0; k < 3; k++) {
        ab_vertex v;
        memset(&v, 0, sizeof v);
        v.pos[0] = (float)p[k].x;
        v.pos[1] = (float)p[k].y;
        v.pos[2] = (float)p[k].z;
        v.weight[0] = 1.0f;
        assert_true(ab_mesh_vertex(m, &v, &err));
    }
    assert_true(ab_mesh_tri(m, base, base + 1, base + 2, &err));
}

static double sweep_mesh(const ab_mesh *m, ab_v3 from, ab_v3 dir, double len, double r)
{
    ab_sweep_tree t;
    ab_err err = {0};
    assert_true(ab_sweep_build(&t, m, &err));
    double d = ab_sweep_sphere(&t, from, dir, len, r);
    ab_sweep_free(&t);
    return d;
}

static void test_sweep_one_triangle(void **state)
{
    (void)state;
    ab_mesh m;
    memset(&m, 0, sizeof m);
    add_triangle(&m, ab_v3_make(0, 0, 0), ab_v3_make(4, 0, 0), ab_v3_make(0, 4, 0));
    ab_v3 down = ab_v3_make(0, 0, -1);
    /* Onto the face: the sphere's surface reaches the plane. */
    assert_float_equal(sweep_mesh(&m, ab_v3_make(1, 1, 5), down, 10, 0.5), 4.5, 1e-12);
    /* Away from it, or beside it: nothing in the way. */
    assert_float_equal(sweep_mesh(&m, ab_v3_make(1, 1, 5), ab_v3_make(0, 0, 1), 10, 0.5), 10, 0);
    assert_float_equal(sweep_mesh(&m, ab_v3_make(5, 5, 5), down, 10, 0.5), 10, 0);
    /* Short of the face: the whole length. */
    assert_float_equal(sweep_mesh(&m, ab_v3_make(1, 1, 5), down, 3, 0.5), 3, 0);
    /* Along the plane onto an edge (y = 0) and past a corner. */
    assert_float_equal(sweep_mesh(&m, ab_v3_make(1, -3, 0), ab_v3_make(0, 1, 0), 10, 0.5), 2.5,
                       1e-12);
    ab_v3 diag = ab_v3_norm_or(ab_v3_make(1, 1, 0), ab_v3_make(1, 0, 0));
    assert_float_equal(sweep_mesh(&m, ab_v3_make(-3, -3, 0), diag, 10, 0.5), sqrt(18.0) - 0.5,
                       1e-12);
    /* Grazing the edge's capsule from above it. */
    double d = sweep_mesh(&m, ab_v3_make(2, -3, 0.3), ab_v3_make(0, 1, 0), 10, 0.5);
    assert_float_equal(d, 3.0 - sqrt(0.25 - 0.09), 1e-12);
    /* A sphere that already touches the triangle ignores it. */
    assert_float_equal(sweep_mesh(&m, ab_v3_make(1, 1, 0.2), down, 10, 0.5), 10, 0);
    ab_mesh_free(&m);
}

/* The tree, and a sweep over the whole mesh without one, find what every
 * triangle on its own finds. */
static void test_sweep_tree_is_exhaustive(void **state)
{
    (void)state;
    unsigned seed = 7;
    ab_mesh soup;
    memset(&soup, 0, sizeof soup);
    ab_mesh single[300];
    for (int i = 0; i < 300; i++) {
        ab_v3 c = ab_v3_make(20 * rnd(&seed) - 10, 20 * rnd(&seed) - 10, 20 * rnd(&seed) - 10);
        ab_v3 p[3];
        for (int k = 0; k < 3; k++)
            p[k] = ab_v3_add(
                c, ab_v3_make(2 * rnd(&seed) - 1, 2 * rnd(&seed) - 1, 2 * rnd(&seed) - 1));
        add_triangle(&soup, p[0], p[1], p[2]);
        memset(&single[i], 0, sizeof single[i]);
        add_triangle(&single[i], p[0], p[1], p[2]);
    }
    ab_sweep_tree t;
    ab_err err = {0};
    assert_true(ab_sweep_build(&t, &soup, &err));
    int hits = 0;
    for (int r = 0; r < 200; r++) {
        ab_v3 from = ab_v3_make(24 * rnd(&seed) - 12, 24 * rnd(&seed) - 12, 24 * rnd(&seed) - 12);
        ab_v3 dir =
            ab_v3_norm_or(ab_v3_make(2 * rnd(&seed) - 1, 2 * rnd(&seed) - 1, 2 * rnd(&seed) - 1),
                          ab_v3_make(1, 0, 0));
        double radius = 0.05 + 0.5 * rnd(&seed), len = 30;
        double brute = len;
        for (int i = 0; i < 300; i++)
            brute = fmin(brute, sweep_mesh(&single[i], from, dir, len, radius));
        double fast = ab_sweep_sphere(&t, from, dir, len, radius);
        assert_float_equal(fast, brute, 0);
        assert_float_equal(ab_sweep_sphere_mesh(&soup, from, dir, len, radius), brute, 0);
        hits += brute < len;
    }
    assert_true(hits > 50); /* the case tests something */
    ab_sweep_free(&t);
    for (int i = 0; i < 300; i++)
        ab_mesh_free(&single[i]);
    ab_mesh_free(&soup);
}

/* Bounds of the vertices as the renderer skins them: weighted means of
 * their joints' matrices (joint 0 the identity); and the mesh posed so, as
 * static geometry (every vertex on joint 0). */
static void test_skinned_bounds(void **state)
{
    (void)state;
    float mats[32];
    memset(mats, 0, sizeof mats);
    for (int j = 0; j < 2; j++)
        mats[j * 16 + 0] = mats[j * 16 + 5] = mats[j * 16 + 10] = mats[j * 16 + 15] = 1.0f;
    mats[16 + 13] = 2.0f; /* joint 1: up by 2 */
    ab_err err = {0};
    ab_mesh m;
    memset(&m, 0, sizeof m);
    ab_vertex v;
    memset(&v, 0, sizeof v);
    v.pos[0] = 1.0f;
    v.pos[1] = 1.0f;
    v.joint[1] = 1;
    v.weight[0] = v.weight[1] = 0.5f; /* half joint 0, half joint 1 */
    assert_true(ab_mesh_vertex(&m, &v, &err));
    ab_box b;
    assert_true(ab_mesh_skinned_bounds(&m, mats, 2, &b));
    assert_float_equal(b.min.y, 2.0, 0);
    assert_float_equal(b.max.y, 2.0, 0);
    memset(&v, 0, sizeof v);
    v.weight[0] = 1.0f; /* the origin, on joint 0 */
    assert_true(ab_mesh_vertex(&m, &v, &err));
    v.pos[1] = 1.0f;
    v.joint[0] = 1; /* (0, 1, 0) on joint 1 */
    assert_true(ab_mesh_vertex(&m, &v, &err));
    assert_true(ab_mesh_skinned_bounds(&m, mats, 2, &b));
    assert_float_equal(b.min.x, 0.0, 0);
    assert_float_equal(b.min.y, 0.0, 0);
    assert_float_equal(b.max.x, 1.0, 0);
    assert_float_equal(b.max.y, 3.0, 0);
    assert_true(ab_mesh_tri(&m, 0, 1, 2, &err));
    ab_mesh posed;
    memset(&posed, 0, sizeof posed);
    assert_true(ab_mesh_skinned(&m, mats, 2, &posed, &err));
    assert_int_equal(posed.nv, 3);
    assert_int_equal(posed.ni, 3);
    ab_v3 lo, hi;
    ab_mesh_bounds(&posed, &lo, &hi);
    assert_float_equal(lo.y, 0.0, 0);
    assert_float_equal(hi.y, 3.0, 0);
    assert_float_equal(hi.x, 1.0, 0);
    for (size_t i = 0; i < posed.nv; i++) {
        assert_int_equal(posed.v[i].joint[0], 0);
        assert_float_equal(posed.v[i].weight[0], 1.0, 0);
        assert_float_equal(posed.v[i].weight[1], 0.0, 0);
    }
    /* A joint beyond the matrices counts as joint 0. */
    assert_true(ab_mesh_skinned_bounds(&m, mats, 1, &b));
    assert_float_equal(b.max.y, 1.0, 0);
    assert_true(ab_mesh_skinned(&m, mats, 1, &posed, &err)); /* the arrays reused */
    ab_mesh_bounds(&posed, &lo, &hi);
    assert_float_equal(hi.y, 1.0, 0);
    ab_mesh_free(&posed);
    ab_mesh_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sweep_one_triangle),
        cmocka_unit_test(test_sweep_tree_is_exhaustive),
        cmocka_unit_test(test_skinned_bounds),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
