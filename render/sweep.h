/* Sphere sweeps against a static triangle mesh: how far a sphere can move
 * along a ray before it touches a triangle. The follow camera uses it to
 * stay out of the scene's walls (render/follow.h).
 *
 * The triangles are the mesh's vertex positions as stored (static geometry
 * is already in world space: joint 0). A bounding volume hierarchy over
 * them (median splits, at most AB_SWEEP_LEAF triangles a leaf) keeps one
 * sweep to a few boxes and triangles, whatever the size of the scene.
 * Everything is double and visited in a fixed order: the same input gives
 * the same distance. */
#ifndef AB_RENDER_SWEEP_H
#define AB_RENDER_SWEEP_H

#include <stdbool.h>
#include <stddef.h>

#include "core/err.h"
#include "core/vecmath.h"
#include "render/mesh.h"

#define AB_SWEEP_LEAF 4

typedef struct ab_sweep_node {
    ab_box box;
    int first, count; /* leaf: triangles first..first+count-1 of the order */
    int left, right;  /* inner node (count 0): children */
} ab_sweep_node;

typedef struct ab_sweep_tree {
    ab_v3 *tri; /* 3 corners a triangle, in tree order */
    size_t ntri;
    ab_sweep_node *node;
    int nnode;
} ab_sweep_tree;

/* Builds the tree over m's triangles (triangles with a corner that is not
 * finite are left out). An empty mesh gives an empty tree. */
bool ab_sweep_build(ab_sweep_tree *t, const ab_mesh *m, ab_err *err);
void ab_sweep_free(ab_sweep_tree *t);

/* How far a sphere of `radius` > 0 centred at `from` travels along the unit
 * direction `dir` before it touches a triangle: a value in 0..len, len when
 * nothing is in the way. Triangles the sphere already touches at `from`
 * are ignored (nothing can be done about them; the caller starts from a
 * point it knows to be free, such as the middle of the character). */
double ab_sweep_sphere(const ab_sweep_tree *t, ab_v3 from, ab_v3 dir, double len, double radius);
/* The same against m's triangles as stored, without a tree: for geometry
 * swept once, such as a figure posed for one frame. */
double ab_sweep_sphere_mesh(const ab_mesh *m, ab_v3 from, ab_v3 dir, double len, double radius);

#endif
