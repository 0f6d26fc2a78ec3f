/* The character as the renderer draws it, posed frame by frame by a clip.
 *
 *   BONES  any BVH: an octahedral bone from every joint to each child (End
 *          Sites included), a sphere on every joint; left-side joints blue,
 *          right-side red (by name: "left", "l_", "lFoot", ".L", ...).
 *   BODY   a BVH of the embedded default character (its joints and parents,
 *          config/default): the project's own mannequin mesh, a capsule per
 *          bone bound rigidly to it, round head, skirt strips.
 *   MODEL  a rigged model (Assimp) posed by the BVH, see ab_figure_model.
 *
 * World space is Y-up. A bare BVH is turned by `up` (AB_AXES_Z2Y for a
 * Z-up file); a model brings its own axes (its file space, turned Z-up to
 * Y-up when the file says Z is up).
 *
 * Each figure has one mesh whose joint slot k (1..nmats) takes matrix k of
 * the frame's set; slot 0 is the renderer's identity. The ground is not
 * part of the figure: `ground` says where it goes (under the lowest vertex
 * the figure reaches in the clip, see AB_FIGURE_GROUND_SAMPLES). */
#ifndef AB_RENDER_FIGURE_H
#define AB_RENDER_FIGURE_H

#include "core/axes.h"
#include "core/clip.h"
#include "core/model.h"
#include "render/mesh.h"

/* Frames the ground height is measured at (evenly spread). */
#define AB_FIGURE_GROUND_SAMPLES 256

typedef enum { AB_FIGURE_BONES, AB_FIGURE_BODY, AB_FIGURE_MODEL } ab_figure_kind;

typedef struct ab_figure {
    ab_figure_kind kind;
    const ab_clip *clip;
    ab_quat up;        /* motion space -> world */
    ab_mesh mesh;
    int nmats;         /* joint slots used: 1..nmats */
    double height;     /* standing height (rest pose extent along world Y), > 0 */
    double ground;     /* world Y of the ground plane */
    ab_v3 clip_min, clip_max; /* joint positions over the whole clip, world */
    ab_v3 origin;      /* the world point every position the figure gives is
                          relative to (bounds, ground, matrices, root, motion
                          points); 0 when built, see ab_figure_set_origin */
    ab_v3 facing;      /* horizontal unit vector the figure faces at frame 0:
                          from its right-side joints to its left-side ones (by
                          name) turned about +Y; +Z when names tell no side */
    /* Working memory (arena). */
    ab_xform *local, *model, *rest_inv;
    int nseg;          /* BONES: segments (joint index of each segment's child) */
    int *seg_child;
    int nsph;          /* BONES: joints with a sphere */
    int *sph_joint;
    double sph_radius;
    /* MODEL */
    const ab_model *mdl;
    int *map;          /* per model joint: BVH joint or -1 */
    int mdl_root;      /* model joint that takes the BVH root's translation, or -1 */
    double mscale;     /* model units per BVH unit for the root translation */
    ab_xform world;    /* model space -> world */
    ab_xform *rest_model; /* model joints' bind transforms in model space */
    ab_xform *bind_local; /* the same relative to the parent joint */
    ab_xform *mpose;   /* model joints posed, model space */
    int nmatched;
} ab_figure;

/* True when every joint of the clip is a joint of the embedded default
 * character with the same parent, and the body (19 joints) is all there. */
bool ab_figure_is_default(const ab_clip *clip);

bool ab_figure_bones(ab_figure *f, const ab_clip *clip, ab_axes up, ab_arena *a, ab_err *err);
bool ab_figure_body(ab_figure *f, const ab_clip *clip, ab_axes up, ab_arena *a, ab_err *err);
/* Poses model `m` with the clip. Model joints map to BVH joints by name
 * (exactly, else ignoring case and a "prefix:" namespace); a model joint
 * without a BVH joint keeps its bind pose relative to its parent. The bind
 * pose is the one the skin was bound in (the first bound mesh's inverse
 * bind matrices), not the node tree's rest transforms, which files often
 * leave at some animation frame. For a
 * mapped joint the BVH's rotation from its rest pose (world axes) is put on
 * top of the bone's rest orientation (model space = the BVH's space, as
 * Blender writes BVH), bone lengths stay the model's, and the highest mapped
 * joint follows the BVH root's position scaled by the ratio of the two
 * skeletons' rest heights. Errors (MISMATCH, with names): no skinned or
 * rigid mesh ("model has no skin"), no joint name in common, or a mapped
 * joint whose nearest mapped ancestor differs between the two hierarchies. */
typedef struct ab_figure_alias {
    const char *bone, *alias; /* a model joint and another name the motion may use for it */
} ab_figure_alias;
/* aliases (may be NULL, n 0): a model joint with no motion joint of its own
 * name takes the motion joint named like its alias (a character's
 * bones.cfg). */
bool ab_figure_model(ab_figure *f, const ab_clip *clip, const ab_model *m,
                     const ab_figure_alias *aliases, int naliases, ab_arena *a, ab_err *err);

/* Where a point / direction of the motion's space is drawn: turned by `up`
 * for BONES and BODY; for MODEL scaled like the root translation and taken
 * through the model's world transform. */
ab_v3 ab_figure_motion_point(const ab_figure *f, ab_v3 p);
ab_v3 ab_figure_motion_dir(const ab_figure *f, ab_v3 d);

/* Matrices for frame `frame` (clamped to the clip): out gets (1 + nmats)
 * column-major 4x4 floats (slot 0 is left alone); root gets the world
 * position of the root joint (may be NULL). */
void ab_figure_pose(ab_figure *f, long frame, float *out, ab_v3 *root);

/* The GPU draws in 32-bit floats, whose steps are a millimetre at 10 km:
 * drawn in world coordinates, a motion far from the origin comes out with
 * a wobbling mesh and speckled shadows. The renderer is given everything
 * relative to a local origin instead, subtracted in double.
 *
 * ab_figure_local_origin: the middle of the clip's bounds (world), on a
 * grid of the power of two at or above AB_FIGURE_ORIGIN_GRID figure heights
 * (a motion within half a grid step of the world origin keeps it and draws
 * exactly as it did; coordinates relative to it stay within half a step
 * plus the clip's half extent). ab_figure_set_origin makes the figure's
 * positions relative to `origin` (world), moving its bounds and ground. */
#define AB_FIGURE_ORIGIN_GRID 4.0
ab_v3 ab_figure_local_origin(const ab_figure *f);
void ab_figure_set_origin(ab_figure *f, ab_v3 origin);
void ab_figure_free(ab_figure *f);

#endif
