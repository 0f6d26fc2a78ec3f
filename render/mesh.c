#include "render/mesh.h"

#include <string.h>

#include "core/arena.h"

void ab_mesh_free(ab_mesh *m)
{
    ab_mem_free(m->v);
    ab_mem_free(m->idx);
    memset(m, 0, sizeof *m);
}

bool ab_mesh_vertex(ab_mesh *m, const ab_vertex *v, ab_err *err)
{
    if (m->nv >= (size_t)AB_MESH_MAX_VERTICES)
        return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0, "more than %ld vertices in one mesh",
                          AB_MESH_MAX_VERTICES);
    if (m->nv == m->cap_v) {
        size_t nc = m->cap_v ? m->cap_v * 2 : 256;
        ab_vertex *nv = ab_mem_realloc(m->v, nc * sizeof *nv);
        if (!nv)
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for mesh vertices");
        m->v = nv;
        m->cap_v = nc;
    }
    m->v[m->nv++] = *v;
    return true;
}

bool ab_mesh_tri(ab_mesh *m, uint32_t a, uint32_t b, uint32_t c, ab_err *err)
{
    if (a >= m->nv || b >= m->nv || c >= m->nv)
        return ab_err_set(err, AB_E_RANGE, NULL, 0, 0, "triangle index outside the mesh");
    if (m->ni + 3 > m->cap_i) {
        size_t nc = m->cap_i ? m->cap_i * 2 : 768;
        if (nc > (size_t)0x7fffffff / sizeof(uint32_t))
            return ab_err_set(err, AB_E_LIMIT, NULL, 0, 0, "too many triangles in one mesh");
        uint32_t *ni = ab_mem_realloc(m->idx, nc * sizeof *ni);
        if (!ni)
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for mesh triangles");
        m->idx = ni;
        m->cap_i = nc;
    }
    m->idx[m->ni++] = a;
    m->idx[m->ni++] = b;
    m->idx[m->ni++] = c;
    return true;
}

int ab_mesh_joint_span(const ab_mesh *m)
{
    int span = 0;
    for (size_t i = 0; i < m->nv; i++)
        for (int k = 0; k < 4; k++)
            if (m->v[i].weight[k] > 0 && m->v[i].joint[k] + 1 > span)
                span = m->v[i].joint[k] + 1;
    return span;
}

void ab_mesh_bounds(const ab_mesh *m, ab_v3 *min, ab_v3 *max)
{
    if (m->nv == 0) {
        *min = *max = ab_v3_make(0, 0, 0);
        return;
    }
    *min = *max = ab_v3_make(m->v[0].pos[0], m->v[0].pos[1], m->v[0].pos[2]);
    for (size_t i = 1; i < m->nv; i++) {
        const float *p = m->v[i].pos;
        min->x = p[0] < min->x ? p[0] : min->x;
        min->y = p[1] < min->y ? p[1] : min->y;
        min->z = p[2] < min->z ? p[2] : min->z;
        max->x = p[0] > max->x ? p[0] : max->x;
        max->y = p[1] > max->y ? p[1] : max->y;
        max->z = p[2] > max->z ? p[2] : max->z;
    }
}

static ab_v3 m4f_point(const float *q, ab_v3 p)
{
    return ab_v3_make(q[0] * p.x + q[4] * p.y + q[8] * p.z + q[12],
                      q[1] * p.x + q[5] * p.y + q[9] * p.z + q[13],
                      q[2] * p.x + q[6] * p.y + q[10] * p.z + q[14]);
}

/* Where the renderer puts vertex v with the joint matrices mats (n). */
static ab_v3 skinned_point(const ab_vertex *v, const float *mats, int n)
{
    ab_v3 p = ab_v3_make(v->pos[0], v->pos[1], v->pos[2]), s = {0, 0, 0};
    for (int k = 0; k < 4; k++) {
        if (!(v->weight[k] > 0))
            continue;
        int j = v->joint[k];
        ab_v3 q = j > 0 && j < n ? m4f_point(mats + (size_t)j * 16, p) : p;
        s = ab_v3_add(s, ab_v3_scale(q, v->weight[k]));
    }
    return s;
}

double ab_box_exit(const ab_box *b, ab_v3 from, ab_v3 d)
{
    const double o[3] = {from.x, from.y, from.z}, v[3] = {d.x, d.y, d.z};
    const double lo[3] = {b->min.x, b->min.y, b->min.z}, hi[3] = {b->max.x, b->max.y, b->max.z};
    double enter = -INFINITY, leave = INFINITY;
    for (int a = 0; a < 3; a++) {
        if (v[a] == 0.0) {
            if (o[a] < lo[a] || o[a] > hi[a])
                return 0.0;
            continue;
        }
        double t0 = (lo[a] - o[a]) / v[a], t1 = (hi[a] - o[a]) / v[a];
        enter = fmax(enter, fmin(t0, t1));
        leave = fmin(leave, fmax(t0, t1));
    }
    return enter <= leave && leave > 0 && isfinite(leave) ? leave : 0.0;
}

bool ab_mesh_skinned_bounds(const ab_mesh *m, const float *mats, int n, ab_box *out)
{
    *out = ab_box_empty();
    for (size_t i = 0; i < m->nv; i++) {
        ab_v3 s = skinned_point(&m->v[i], mats, n);
        if (ab_v3_finite(s))
            ab_box_grow(out, s);
    }
    return !ab_box_is_empty(out);
}

bool ab_mesh_skinned(const ab_mesh *m, const float *mats, int n, ab_mesh *out, ab_err *err)
{
    if (out->cap_v < m->nv || out->cap_i < m->ni) {
        ab_vertex *v = ab_mem_realloc(out->v, (m->nv ? m->nv : 1) * sizeof *v);
        if (v) {
            out->v = v;
            out->cap_v = m->nv;
        }
        uint32_t *idx = ab_mem_realloc(out->idx, (m->ni ? m->ni : 1) * sizeof *idx);
        if (idx) {
            out->idx = idx;
            out->cap_i = m->ni;
        }
        if (!v || !idx)
            return ab_err_set(err, AB_E_NOMEM, NULL, 0, 0, "out of memory for the posed mesh");
    }
    for (size_t i = 0; i < m->nv; i++) {
        ab_v3 s = skinned_point(&m->v[i], mats, n);
        ab_vertex *v = &out->v[i];
        *v = m->v[i];
        v->pos[0] = (float)s.x;
        v->pos[1] = (float)s.y;
        v->pos[2] = (float)s.z;
        memset(v->joint, 0, sizeof v->joint);
        memset(v->weight, 0, sizeof v->weight);
        v->weight[0] = 1.0f;
    }
    memcpy(out->idx, m->idx, m->ni * sizeof *out->idx);
    out->nv = m->nv;
    out->ni = m->ni;
    return true;
}

static ab_vertex rigid_vertex(ab_v3 p, ab_v3 n, const float color[4], int joint)
{
    ab_vertex v;
    memset(&v, 0, sizeof v);
    v.pos[0] = (float)p.x;
    v.pos[1] = (float)p.y;
    v.pos[2] = (float)p.z;
    v.nrm[0] = (float)n.x;
    v.nrm[1] = (float)n.y;
    v.nrm[2] = (float)n.z;
    memcpy(v.color, color, sizeof v.color);
    v.joint[0] = (uint16_t)joint;
    v.weight[0] = 1.0f;
    return v;
}

/* A flat quad p0..p3 (counter-clockwise seen from the side n points to). */
static bool quad(ab_mesh *m, const ab_v3 p[4], ab_v3 n, const float color[4], int joint,
                 ab_err *err)
{
    uint32_t base = (uint32_t)m->nv;
    for (int i = 0; i < 4; i++) {
        ab_vertex v = rigid_vertex(p[i], n, color, joint);
        if (!ab_mesh_vertex(m, &v, err))
            return false;
    }
    return ab_mesh_tri(m, base, base + 1, base + 2, err) &&
           ab_mesh_tri(m, base, base + 2, base + 3, err);
}

bool ab_mesh_add_ground(ab_mesh *m, double cx, double cz, double y, double half,
                        const float color[4], ab_err *err)
{
    ab_v3 p[4] = {{cx - half, y, cz + half},
                  {cx + half, y, cz + half},
                  {cx + half, y, cz - half},
                  {cx - half, y, cz - half}};
    return quad(m, p, ab_v3_make(0, 1, 0), color, 0, err);
}

bool ab_mesh_add_box(ab_mesh *m, ab_v3 center, ab_v3 half, ab_quat rot, const float color[4],
                     int joint, ab_err *err)
{
    /* Face (axis, sign): tangents along the next two axes in cyclic order,
     * so U x W points along the outward normal. */
    double e[3] = {half.x, half.y, half.z};
    for (int f = 0; f < 6; f++) {
        int ax = f / 2;
        double sign = (f & 1) ? -1.0 : 1.0;
        int ua = (ax + 1) % 3, wa = (ax + 2) % 3;
        double n3[3] = {0, 0, 0}, du[3] = {0, 0, 0}, dw[3] = {0, 0, 0};
        n3[ax] = sign;
        du[ua] = e[ua];
        dw[wa] = e[wa] * sign;
        ab_v3 nl = ab_v3_make(n3[0], n3[1], n3[2]);
        ab_v3 c = ab_v3_make(n3[0] * e[0], n3[1] * e[1], n3[2] * e[2]);
        ab_v3 U = ab_v3_make(du[0], du[1], du[2]), W = ab_v3_make(dw[0], dw[1], dw[2]);
        ab_v3 p[4] = {ab_v3_sub(ab_v3_sub(c, U), W), ab_v3_sub(ab_v3_add(c, U), W),
                      ab_v3_add(ab_v3_add(c, U), W), ab_v3_add(ab_v3_sub(c, U), W)};
        for (int i = 0; i < 4; i++)
            p[i] = ab_v3_add(center, ab_quat_rotate(rot, p[i]));
        if (!quad(m, p, ab_quat_rotate(rot, nl), color, joint, err))
            return false;
    }
    return true;
}

/* Rings of a sphere split at the equator and pulled apart along the axis
 * by `len`: a capsule (len 0: a sphere). Axis +Y in local space, then
 * turned by q and moved to `base` (the centre of the lower hemisphere). */
static bool capsule_local(ab_mesh *m, ab_v3 base, ab_quat q, double len, double r, int rings,
                          const float color[4], int joint, ab_err *err)
{
    if (rings < 3)
        rings = 3;
    if (rings % 2)
        rings++;
    int segs = rings * 2;
    uint32_t first = (uint32_t)m->nv;
    /* rings + 2 latitude lines (the equator twice when len > 0). */
    int lines = rings + 2;
    for (int i = 0; i < lines; i++) {
        int k = i <= rings / 2 ? i : i - 1; /* latitude index 0..rings */
        double lat = AB_PI * ((double)k / rings) - AB_PI / 2; /* -pi/2 .. pi/2 */
        double y = sin(lat), rr = cos(lat);
        double shift = i <= rings / 2 ? 0.0 : len;
        for (int s = 0; s <= segs; s++) {
            double lon = 2 * AB_PI * (double)s / segs;
            ab_v3 n = ab_v3_make(rr * cos(lon), y, -rr * sin(lon));
            ab_v3 p = ab_v3_add(ab_v3_scale(n, r), ab_v3_make(0, shift, 0));
            ab_vertex v = rigid_vertex(ab_v3_add(base, ab_quat_rotate(q, p)), ab_quat_rotate(q, n),
                                       color, joint);
            if (!ab_mesh_vertex(m, &v, err))
                return false;
        }
    }
    for (int i = 0; i + 1 < lines; i++)
        for (int s = 0; s < segs; s++) {
            uint32_t a = first + (uint32_t)(i * (segs + 1) + s);
            uint32_t b = a + (uint32_t)(segs + 1);
            if (!ab_mesh_tri(m, a, a + 1, b + 1, err) || !ab_mesh_tri(m, a, b + 1, b, err))
                return false;
        }
    return true;
}

bool ab_mesh_add_sphere(ab_mesh *m, ab_v3 center, double radius, int rings,
                        const float color[4], int joint, ab_err *err)
{
    return capsule_local(m, center, ab_quat_identity(), 0.0, radius, rings, color, joint, err);
}

bool ab_mesh_add_capsule(ab_mesh *m, ab_v3 a, ab_v3 b, double radius, int rings,
                         const float color[4], int joint, ab_err *err)
{
    ab_v3 d = ab_v3_sub(b, a);
    double len = ab_v3_len(d);
    ab_quat q = ab_quat_from_to(ab_v3_make(0, 1, 0), ab_v3_norm_or(d, ab_v3_make(0, 1, 0)));
    return capsule_local(m, a, q, len, radius, rings, color, joint, err);
}

bool ab_mesh_add_bone(ab_mesh *m, const float color[4], int joint, ab_err *err)
{
    const double w = 0.05, h = 0.1;
    ab_v3 head = {0, 0, 0}, tail = {0, 1, 0};
    ab_v3 ring[4] = {{w, h, 0}, {0, h, -w}, {-w, h, 0}, {0, h, w}};
    for (int i = 0; i < 4; i++) {
        ab_v3 a = ring[i], b = ring[(i + 1) % 4];
        /* Two faces per ring edge: toward the head and toward the tail. */
        ab_v3 tri[2][3] = {{head, b, a}, {tail, a, b}};
        for (int t = 0; t < 2; t++) {
            ab_v3 n = ab_v3_norm_or(
                ab_v3_cross(ab_v3_sub(tri[t][1], tri[t][0]), ab_v3_sub(tri[t][2], tri[t][0])),
                ab_v3_make(0, 1, 0));
            uint32_t base = (uint32_t)m->nv;
            for (int k = 0; k < 3; k++) {
                ab_vertex v = rigid_vertex(tri[t][k], n, color, joint);
                if (!ab_mesh_vertex(m, &v, err))
                    return false;
            }
            if (!ab_mesh_tri(m, base, base + 1, base + 2, err))
                return false;
        }
    }
    return true;
}
