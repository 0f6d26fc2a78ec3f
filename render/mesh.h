/* Triangle meshes on the CPU side, ready for upload, and the procedural
 * shapes the renderer draws: ground plane, boxes, spheres, capsules and
 * octahedral bones.
 *
 * Every vertex carries up to 4 joint influences (indices into the matrix
 * set of its draw, weights summing to 1). Procedural shapes are bound
 * rigidly (weight 1) to the joint passed in; joint 0 of every draw is the
 * identity, so static geometry uses joint 0. Colours are linear albedo;
 * color[3] is the amount of ground checker pattern (0 = none).
 * Arrays grow through ab_mem_realloc; free with ab_mesh_free. Triangles
 * are counter-clockwise seen from outside (the renderer does not cull, it
 * flips the normal of back faces, so inconsistent files still shade). */
#ifndef AB_RENDER_MESH_H
#define AB_RENDER_MESH_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/vecmath.h"

/* Vertices per mesh (32-bit indices, and a limit on what one draw costs). */
#define AB_MESH_MAX_VERTICES (1L << 24)

typedef struct ab_vertex {
    float pos[3];
    float nrm[3];
    float color[4];
    uint16_t joint[4];
    float weight[4];
} ab_vertex;

typedef struct ab_mesh {
    ab_vertex *v;
    uint32_t *idx;
    size_t nv, ni;         /* vertices; indices (3 per triangle) */
    size_t cap_v, cap_i;
} ab_mesh;

void ab_mesh_free(ab_mesh *m);
/* Appends one vertex / one triangle (indices relative to the whole mesh). */
bool ab_mesh_vertex(ab_mesh *m, const ab_vertex *v, ab_err *err);
bool ab_mesh_tri(ab_mesh *m, uint32_t a, uint32_t b, uint32_t c, ab_err *err);
/* Largest joint index used plus one (0 for an empty mesh). */
int ab_mesh_joint_span(const ab_mesh *m);
/* Bounding box of the vertex positions (zero for an empty mesh). */
void ab_mesh_bounds(const ab_mesh *m, ab_v3 *min, ab_v3 *max);

/* An axis-aligned box; empty (min above max) when nothing is in it. */
typedef struct ab_box {
    ab_v3 min, max;
} ab_box;

static inline ab_box ab_box_empty(void)
{
    return (ab_box){ab_v3_make(INFINITY, INFINITY, INFINITY),
                    ab_v3_make(-INFINITY, -INFINITY, -INFINITY)};
}
static inline bool ab_box_is_empty(const ab_box *b)
{
    return !(b->min.x <= b->max.x);
}
static inline void ab_box_grow(ab_box *b, ab_v3 p)
{
    b->min = ab_v3_make(fmin(b->min.x, p.x), fmin(b->min.y, p.y), fmin(b->min.z, p.z));
    b->max = ab_v3_make(fmax(b->max.x, p.x), fmax(b->max.y, p.y), fmax(b->max.z, p.z));
}

/* Where the ray from `from` along d leaves box b for good (0 when it
 * misses the box or leaves it behind `from`). */
double ab_box_exit(const ab_box *b, ab_v3 from, ab_v3 d);

/* Bounds of the mesh as the renderer skins it with `mats` (n column-major
 * float 4x4, one per joint; joint 0 is the identity whatever mats holds
 * there, and a joint at or above n counts as joint 0). False (out empty)
 * when no vertex lands on a finite point. */
bool ab_mesh_skinned_bounds(const ab_mesh *m, const float *mats, int n, ab_box *out);
/* out = m posed as the renderer skins it with `mats` (as above): the same
 * triangles, each vertex's position where it is drawn (its normal as it
 * was), bound to joint 0 as static geometry is. out's arrays are reused,
 * grown when too small. */
bool ab_mesh_skinned(const ab_mesh *m, const float *mats, int n, ab_mesh *out, ab_err *err);

/* A horizontal square (normal +Y) at height y, centred on (cx, cz). */
bool ab_mesh_add_ground(ab_mesh *m, double cx, double cz, double y, double half,
                        const float color[4], ab_err *err);
/* A box with half extents `half`, turned by `rot`, around `center`. */
bool ab_mesh_add_box(ab_mesh *m, ab_v3 center, ab_v3 half, ab_quat rot, const float color[4],
                     int joint, ab_err *err);
/* A smooth sphere (UV sphere, `rings` >= 3 rings of 2*rings segments). */
bool ab_mesh_add_sphere(ab_mesh *m, ab_v3 center, double radius, int rings, const float color[4],
                        int joint, ab_err *err);
/* A smooth capsule from a to b of the given radius (a sphere when a == b). */
bool ab_mesh_add_capsule(ab_mesh *m, ab_v3 a, ab_v3 b, double radius, int rings,
                         const float color[4], int joint, ab_err *err);
/* A flat-shaded octahedral bone in its own unit space: from the origin to
 * (0, 1, 0), widest (0.1 across) at y = 0.1, as animation tools draw
 * bones; a joint matrix that scales uniformly by the bone length and turns
 * +Y onto the bone places it. */
bool ab_mesh_add_bone(ab_mesh *m, const float color[4], int joint, ab_err *err);

#endif
