#include "render/sweep.h"

#include <stdlib.h>
#include <string.h>

#include "core/arena.h"

/* ---- building ------------------------------------------------------------- */

typedef struct {
    ab_v3 centre;
    size_t tri; /* index into the unordered corner list */
} tri_ref;

static double axis_of(ab_v3 p, int axis)
{
    return axis == 0 ? p.x : axis == 1 ? p.y : p.z;
}

/* Orders by centre along one axis, then by index, so that the tree is the
 * same whatever the sort does with ties. */
static int cmp_axis(const tri_ref *a, const tri_ref *b, int axis)
{
    double pa = axis_of(a->centre, axis), pb = axis_of(b->centre, axis);
    if (pa != pb)
        return pa < pb ? -1 : 1;
    return a->tri < b->tri ? -1 : a->tri > b->tri;
}
static int cmp_x(const void *a, const void *b)
{
    return cmp_axis(a, b, 0);
}
static int cmp_y(const void *a, const void *b)
{
    return cmp_axis(a, b, 1);
}
static int cmp_z(const void *a, const void *b)
{
    return cmp_axis(a, b, 2);
}

typedef struct {
    ab_sweep_tree *t;
    tri_ref *refs;
    const ab_v3 *corners; /* unordered, 3 a triangle */
} builder;

/* A node over refs[first..first+count-1]: the box of their corners, split
 * at the median along the longest extent of their centres. Returns the
 * node's index. */
static int build_node(builder *bd, int first, int count)
{
    ab_sweep_tree *t = bd->t;
    int id = t->nnode++;
    ab_sweep_node *nd = &t->node[id];
    nd->box = ab_box_empty();
    ab_box centres = ab_box_empty();
    for (int i = first; i < first + count; i++) {
        const ab_v3 *c = bd->corners + bd->refs[i].tri * 3;
        for (int k = 0; k < 3; k++)
            ab_box_grow(&nd->box, c[k]);
        ab_box_grow(&centres, bd->refs[i].centre);
    }
    if (count <= AB_SWEEP_LEAF) {
        nd->first = first;
        nd->count = count;
        nd->left = nd->right = -1;
        return id;
    }
    ab_v3 ext = ab_v3_sub(centres.max, centres.min);
    int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : ext.y >= ext.z ? 1 : 2;
    int (*cmp[3])(const void *, const void *) = {cmp_x, cmp_y, cmp_z};
    qsort(bd->refs + first, (size_t)count, sizeof *bd->refs, cmp[axis]);
    int half = count / 2;
    int left = build_node(bd, first, half);
    int right = build_node(bd, first + half, count - half);
    nd->first = 0;
    nd->count = 0;
    nd->left = left;
    nd->right = right;
    return id;
}

bool ab_sweep_build(ab_sweep_tree *t, const ab_mesh *m, ab_err *err)
{
    memset(t, 0, sizeof *t);
    size_t n = m->ni / 3;
    if (n == 0)
        return true;
    if (n > (size_t)(1 << 28))
        return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0, "too many triangles for camera collision");
    ab_v3 *corners = ab_mem_alloc(n * 3 * sizeof *corners);
    tri_ref *refs = ab_mem_alloc(n * sizeof *refs);
    t->tri = ab_mem_alloc(n * 3 * sizeof *t->tri);
    t->node = ab_mem_alloc(2 * n * sizeof *t->node);
    if (!corners || !refs || !t->tri || !t->node) {
        ab_mem_free(corners);
        ab_mem_free(refs);
        ab_sweep_free(t);
        return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for camera collision");
    }
    size_t kept = 0;
    for (size_t i = 0; i < n; i++) {
        ab_v3 *c = corners + kept * 3;
        bool finite = true;
        for (int k = 0; k < 3; k++) {
            uint32_t vi = m->idx[i * 3 + (size_t)k];
            const float *p = vi < m->nv ? m->v[vi].pos : NULL;
            c[k] = p ? ab_v3_make(p[0], p[1], p[2]) : ab_v3_make(NAN, NAN, NAN);
            finite = finite && ab_v3_finite(c[k]);
        }
        if (!finite)
            continue;
        refs[kept].centre = ab_v3_scale(ab_v3_add(c[0], ab_v3_add(c[1], c[2])), 1.0 / 3.0);
        refs[kept].tri = kept;
        kept++;
    }
    if (kept > 0) {
        builder bd = {t, refs, corners};
        build_node(&bd, 0, (int)kept);
        for (size_t i = 0; i < kept; i++)
            memcpy(t->tri + i * 3, corners + refs[i].tri * 3, 3 * sizeof *t->tri);
    }
    t->ntri = kept;
    ab_mem_free(corners);
    ab_mem_free(refs);
    return true;
}

void ab_sweep_free(ab_sweep_tree *t)
{
    ab_mem_free(t->tri);
    ab_mem_free(t->node);
    memset(t, 0, sizeof *t);
}

/* ---- sweeping ------------------------------------------------------------- */

/* The ray o + s v (|v| = 1) against the sphere of radius r around p:
 * where it enters, or INFINITY; *inside when o is in it. */
static double sphere_entry(ab_v3 o, ab_v3 v, ab_v3 p, double r, bool *inside)
{
    ab_v3 m = ab_v3_sub(o, p);
    double b = ab_v3_dot(m, v), c = ab_v3_dot(m, m) - r * r;
    if (c < 0) {
        *inside = true;
        return INFINITY;
    }
    double disc = b * b - c;
    if (disc < 0)
        return INFINITY;
    double s = -b - sqrt(disc);
    return s >= 0 ? s : INFINITY;
}

/* The ray against the capsule of radius r around the segment p0..p1. */
static double capsule_entry(ab_v3 o, ab_v3 v, ab_v3 p0, ab_v3 p1, double r, bool *inside)
{
    double best = fmin(sphere_entry(o, v, p0, r, inside), sphere_entry(o, v, p1, r, inside));
    ab_v3 d = ab_v3_sub(p1, p0), m = ab_v3_sub(o, p0);
    double dd = ab_v3_dot(d, d);
    if (!(dd > 0))
        return best;
    /* Squared distance to the segment's line, times dd, along the ray:
     * a s^2 + 2 b s + c (c < 0: o is inside the infinite cylinder). */
    double md = ab_v3_dot(m, d), vd = ab_v3_dot(v, d);
    double a = dd - vd * vd;
    double b = dd * ab_v3_dot(m, v) - md * vd;
    double c = dd * (ab_v3_dot(m, m) - r * r) - md * md;
    if (c < 0 && md >= 0 && md <= dd) {
        *inside = true;
        return INFINITY;
    }
    if (!(a > 1e-12 * dd)) /* along the segment: only the end spheres count */
        return best;
    double disc = b * b - a * c;
    if (disc < 0)
        return best;
    double s = (-b - sqrt(disc)) / a;
    double along = md + s * vd;
    if (s >= 0 && along >= 0 && along <= dd)
        best = fmin(best, s);
    return best;
}

/* q on the plane of triangle p with normal n: inside or on its edges. */
static bool in_triangle(const ab_v3 p[3], ab_v3 n, ab_v3 q)
{
    for (int i = 0; i < 3; i++) {
        ab_v3 e = ab_v3_sub(p[(i + 1) % 3], p[i]);
        if (ab_v3_dot(ab_v3_cross(e, ab_v3_sub(q, p[i])), n) < 0)
            return false;
    }
    return true;
}

/* The ray against the triangle grown by r (every point within r of it):
 * the union of the slab over its face and the capsules round its edges.
 * INFINITY when the ray misses it, or starts inside it (ignored). */
static double triangle_entry(const ab_v3 p[3], ab_v3 o, ab_v3 v, double r)
{
    bool inside = false;
    double best = INFINITY;
    ab_v3 e1 = ab_v3_sub(p[1], p[0]), e2 = ab_v3_sub(p[2], p[0]);
    ab_v3 n = ab_v3_cross(e1, e2);
    double nl = ab_v3_len(n);
    if (nl > 1e-12 * (ab_v3_len2(e1) + ab_v3_len2(e2))) {
        n = ab_v3_scale(n, 1.0 / nl);
        double h = ab_v3_dot(n, ab_v3_sub(o, p[0]));
        double side = h >= 0 ? 1.0 : -1.0;
        if (fabs(h) < r) {
            if (in_triangle(p, n, ab_v3_sub(o, ab_v3_scale(n, h))))
                return INFINITY;
        } else {
            double rate = ab_v3_dot(n, v);
            if (side * rate < 0) {
                double s = (side * r - h) / rate;
                ab_v3 q = ab_v3_sub(ab_v3_add(o, ab_v3_scale(v, s)), ab_v3_scale(n, side * r));
                if (in_triangle(p, n, q))
                    best = s;
            }
        }
    }
    for (int i = 0; i < 3; i++)
        best = fmin(best, capsule_entry(o, v, p[i], p[(i + 1) % 3], r, &inside));
    return inside ? INFINITY : best;
}

/* Whether the ray, between 0 and len, passes through the box grown by r. */
static bool ray_meets_box(const ab_box *b, ab_v3 o, ab_v3 v, double r, double len)
{
    double lo = 0, hi = len;
    for (int a = 0; a < 3; a++) {
        double oa = axis_of(o, a), va = axis_of(v, a);
        double mn = axis_of(b->min, a) - r, mx = axis_of(b->max, a) + r;
        if (va == 0) {
            if (oa < mn || oa > mx)
                return false;
            continue;
        }
        double s0 = (mn - oa) / va, s1 = (mx - oa) / va;
        if (s0 > s1) {
            double k = s0;
            s0 = s1;
            s1 = k;
        }
        lo = fmax(lo, s0);
        hi = fmin(hi, s1);
        if (lo > hi)
            return false;
    }
    return true;
}

double ab_sweep_sphere(const ab_sweep_tree *t, ab_v3 from, ab_v3 dir, double len, double radius)
{
    if (!(len > 0))
        return 0;
    if (t->nnode == 0)
        return len;
    double best = len;
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const ab_sweep_node *nd = &t->node[stack[--top]];
        if (!ray_meets_box(&nd->box, from, dir, radius, best))
            continue;
        if (nd->count > 0) {
            for (int i = nd->first; i < nd->first + nd->count; i++)
                best = fmin(best, triangle_entry(t->tri + (size_t)i * 3, from, dir, radius));
            continue;
        }
        /* Median splits of at most 2^28 triangles are under 30 deep, and
         * the stack holds one node a level plus one. */
        if (top + 2 > (int)(sizeof stack / sizeof stack[0]))
            continue;
        stack[top++] = nd->right;
        stack[top++] = nd->left;
    }
    return best;
}

double ab_sweep_sphere_mesh(const ab_mesh *m, ab_v3 from, ab_v3 dir, double len, double radius)
{
    if (!(len > 0))
        return 0;
    double best = len;
    for (size_t i = 0; i + 2 < m->ni; i += 3) {
        ab_v3 c[3];
        ab_box box = ab_box_empty();
        bool finite = true;
        for (int k = 0; k < 3; k++) {
            uint32_t vi = m->idx[i + (size_t)k];
            const float *p = vi < m->nv ? m->v[vi].pos : NULL;
            c[k] = p ? ab_v3_make(p[0], p[1], p[2]) : ab_v3_make(NAN, NAN, NAN);
            finite = finite && ab_v3_finite(c[k]);
            ab_box_grow(&box, c[k]);
        }
        if (finite && ray_meets_box(&box, from, dir, radius, best))
            best = fmin(best, triangle_entry(c, from, dir, radius));
    }
    return best;
}
