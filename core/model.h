/* Rigged and static models (FBX, glTF, Collada, .X, OBJ ...) through Assimp.
 *
 * model.c is the only file that knows Assimp: no Assimp type crosses this
 * header. Everything is checked before use (null pointers, counts against
 * the limits below, face and weight indices, NaN/Inf in every number,
 * hierarchy loops and depth, names) and copied into the caller's arena; the
 * Assimp scene is released on every path. A problem is an ab_err carrying
 * the file path (line 0: Assimp gives no locations); Assimp's own failures
 * carry its message (aiGetErrorString).
 *
 * Import settings: AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS = 0 (no $AssimpFbx$
 * helper nodes), post-processing Triangulate | JoinIdenticalVertices |
 * GenSmoothNormals (normals only where the file has none). LimitBoneWeights is
 * NOT used (it drops bones): weights are limited and renormalised here. The
 * file is imported without post-processing first and its structure checked
 * (Assimp's post-processing steps trust it: Triangulate aborts the process on
 * a face without vertices), then post-processed (aiApplyPostProcessing) and
 * checked in full.
 *
 * ---- Spaces ----------------------------------------------------------------
 * file space   the space of the scene's root node: the file's own axes and
 *              units (see up_axis, unit_m).
 * model space  the space of the skeleton root's parent. root_xform maps model
 *              space to file space: it is the product of every node transform
 *              above the skeleton root (e.g. Blender FBX's -90 deg X node with
 *              scale 100, glTF's axis node). Skeleton FK with root = NULL
 *              (ab_pose_to_model) gives model space; with &root_xform, file
 *              space. A caller picks model axes (the armature's own, e.g. the
 *              Z-up of the reference protagonist, like its BVH poses) or file
 *              axes.
 * mesh space   the space a mesh's vertices are stored in (its node's).
 *
 * ---- Skeleton (from the NODE TREE, not from the bone lists) -----------------
 * Bone nodes are the nodes that some mesh's bones name. When no mesh has
 * bones (skeleton-only or motion-only files, BVH through Assimp), the nodes
 * that the clips animate stand in for them. The skeleton root (armature root)
 * is the lowest common ancestor of all bone nodes (hip for the protagonist);
 * it may be a node that is not itself a bone. Joints are the root and every
 * node below it that is a bone or has a bone below it, depth-first in the
 * file's child order; nodes with neither (mesh holders, Blender's *_end
 * leaves, lights, cameras) are not joints. No End Sites are made. A model
 * with no bone nodes at all has an empty skeleton (count 0).
 * Each joint's offset / rest_rot / rest_scale is its node's local transform
 * decomposed (translation, rotation, per-axis scale; a negative determinant
 * becomes a negative scale on all three axes, as Assimp decomposes; shear
 * cannot be represented and is dropped with a warning).
 * Channel layout (so a skeleton can be written as BVH, see ab_model_bvh_skel):
 * the root has 6 channels Xposition Yposition Zposition Zrotation Yrotation
 * Xrotation (ZYX), every other joint 3: Zrotation Yrotation Xrotation. On
 * model->skel the channel values are rotations relative to rest_rot (what
 * ab_pose_from_channels / ab_pose_to_channels do); BVH has no rest rotation,
 * so write BVH through ab_model_bvh_skel / ab_model_clip_to_clip.
 * Names: joints must have unique names (DUPLICATE error otherwise); a joint
 * with an empty name is called "joint<index>". Bone and channel names resolve
 * to nodes by exact name; a bone name matching no node is an UNKNOWN error,
 * one matching several nodes a DUPLICATE error (the binding would be
 * ambiguous). A clip channel for a node that does not exist is ignored with
 * a warning; several nodes of that name: the first in depth-first order.
 *
 * ---- Meshes (one ab_model_mesh per node that instances an Assimp mesh) ------
 * Triangles only: point and line faces are dropped (counted, one warning per
 * mesh); meshes with no triangle are left out. Vertex data is float (as
 * Assimp stores it). Binding:
 *   SKINNED  the mesh has bones. Per vertex the 4 largest influences (after
 *            merging repeated joints) are kept, in descending weight, and
 *            renormalised to sum 1; weights <= 0 are dropped (negative ones
 *            with a warning). A vertex with no positive weight is bound
 *            rigidly (weight 1) to rigid_joint: the nearest joint above the
 *            mesh's node, else the skeleton root (nrigid counts them).
 *   RIGID    no bones, but the mesh's node is below a joint: every vertex
 *            has weight 1 on that nearest joint (RobotExpressive's parts).
 *   STATIC   neither: joints and weights are NULL; draw it with to_model /
 *            to_file.
 * inv_bind[j] (skel.count entries for SKINNED and RIGID meshes) maps mesh
 * space to joint j's space at bind time: aiBone.mOffsetMatrix for the mesh's
 * bones, and for every other joint the inverse of the joint's model
 * transform times bind_space (the bind pose for a SKINNED mesh, the rest pose
 * for a RIGID one), so every joint index is usable. The skinned position in
 * model space is sum_k w_k * (M_k * inv_bind[j_k]) * p with M_k the joint's
 * model-space transform (ab_model_skin_matrices, ab_model_mesh_skin): the
 * bind pose (bind_local) gives bind_space * p, the mesh as modelled; the
 * rest pose gives the same when the file's nodes sit in the bind pose.
 *
 * ---- Clips (aiAnimation) ------------------------------------------------------
 * Times are ticks. ticks_per_second 0 in the file means 25 (Assimp's
 * documented default; tps_defaulted tells); a rate within 1e-5 (relative) of
 * a whole number is taken as that number (Assimp computes a BVH's rate from
 * its frame time in float: 120.00048). glTF files come with 1000
 * ticks/s (milliseconds), so their "native" rate is 1000 fps: pass a rate.
 * Sampling lerps positions and scales and slerps (shortest path) rotations
 * between the keys around the time, holds the first / last key outside them,
 * and keeps the node's own value (its transform in the file, where the
 * file's players leave it) for anything a clip does not animate: a joint
 * without a track, a track without keys of a kind. That is the skeleton's
 * rest unless AB_MODEL_BIND_REST made the bind pose the rest (glTF clips
 * leave most joints untracked, and their nodes need not sit in the bind
 * pose). Keys must be in non-decreasing time order (RANGE error otherwise). Channels on nodes
 * above the skeleton root animate root_xform (the root chain); channels on
 * other non-joint nodes are ignored (counted in nignored). Empty clip names
 * become "clip<index>"; a name used twice gets ".<index>" appended, so
 * names are unique.
 *
 * Ownership: everything an ab_model points to lives in the arena passed to
 * the loader; free the arena to free the model. On failure *out is zeroed
 * and the arena is rolled back as far as it allows (ab_arena_restore).
 * Warnings go to err's sink (ab_warn). All allocation goes through the
 * arena (and a scratch arena that the loader frees), so ab_mem_fail_after
 * reaches every allocation model.c makes; Assimp allocates on its own. */
#ifndef AB_MODEL_H
#define AB_MODEL_H

#include <stddef.h>
#include <stdint.h>

#include "core/clip.h"

/* Limits; exceeding one is an AB_E_LIMIT error. */
#define AB_MODEL_MAX_NODES 262144          /* nodes in the hierarchy */
#define AB_MODEL_MAX_DEPTH 1024            /* nesting below the scene root */
#define AB_MODEL_MAX_MESHES 65536          /* Assimp meshes, and mesh instances */
#define AB_MODEL_MAX_VERTICES (1L << 24)   /* per mesh */
#define AB_MODEL_MAX_FACES (1L << 24)      /* per mesh */
#define AB_MODEL_MAX_INDICES (1L << 26)    /* face indices per mesh, before triangulation */
#define AB_MODEL_MAX_BONES 65536           /* bones listed per mesh */
#define AB_MODEL_MAX_INFLUENCES (1L << 26) /* bone weights per mesh */
#define AB_MODEL_MAX_TOTAL (1L << 26)      /* vertices and triangles of all instances together */
#define AB_MODEL_MAX_CLIPS 4096
#define AB_MODEL_MAX_KEYS (1L << 24)       /* keys per track */
#define AB_MODEL_MAX_TICKS 1e9             /* clip duration and key times, in ticks */
#define AB_MODEL_MAX_FRAMES (1L << 22)     /* frames ab_model_clip_to_clip makes */
/* Influences kept per vertex. */
#define AB_MODEL_WEIGHTS 4
/* Ticks per second when the file says 0 (Assimp's documented default). */
#define AB_MODEL_DEFAULT_TPS 25.0
/* A non-root joint gets position channels in ab_model_clip_to_clip when the
 * clip moves it farther than this times the rest skeleton's extent from its
 * rest offset (so baked joint positions stay within about 1e-4 of the model's
 * for crosschecks; a clip that scales a bone, like the protagonist's hip keys
 * at 0.99992 on one axis, gives the joints below it position channels). */
#define AB_MODEL_POS_REL_TOL 1e-6

/* Load flags (ab_model_opts.flags). */
#define AB_MODEL_FLATTEN 1u   /* also fill model->world (static triangles, file space) */
#define AB_MODEL_NO_MESHES 2u /* skip per-mesh data (skeleton, clips, world only) */
#define AB_MODEL_NO_CLIPS 4u  /* skip clips */
#define AB_MODEL_BIND_REST 8u /* model->skel's rest pose is the bind pose (bind_local); clips
                                 and ab_model_bvh_skel keep the file's node pose */

typedef struct ab_model_opts {
    unsigned flags; /* AB_MODEL_* load flags. Default: 0 */
} ab_model_opts;

/* An affine transform as a 4x4 matrix for column vectors, stored by rows:
 * m[r][c], translation in m[0..2][3], last row (0,0,0,1). aiMatrix4x4 has the
 * same layout (a1..a4 is row 0); cglm is column-major: transpose for it. */
typedef struct ab_model_m4 {
    double m[4][4];
} ab_model_m4;

typedef struct ab_model_node {
    const char *name;
    int parent;         /* node index, -1 for the scene root (node 0) */
    int joint;          /* skeleton joint index, or -1 */
    ab_model_m4 local;  /* rest transform in the parent's space */
    ab_model_m4 global; /* rest transform in file space */
} ab_model_node;

typedef enum { AB_MODEL_STATIC, AB_MODEL_RIGID, AB_MODEL_SKINNED } ab_model_binding;

typedef struct ab_model_mesh {
    const char *name;     /* the Assimp mesh's name */
    int node;             /* the node instancing it */
    int source;           /* index of the mesh in the file */
    long nverts, ntris;
    float *pos;           /* 3 per vertex, mesh space */
    float *nrm;           /* 3 per vertex, unit (zero where only degenerate triangles or
                             no triangle touch the vertex); NULL when there are none */
    float *uv;            /* 2 per vertex (first UV set, as Assimp gives it), or NULL */
    uint32_t *idx;        /* 3 per triangle, in the file's winding */
    ab_model_binding binding;
    uint16_t *joints;     /* 4 per vertex (joint indices; unused slots 0), NULL if STATIC */
    float *weights;       /* 4 per vertex, descending, sum 1; NULL if STATIC */
    ab_model_m4 *inv_bind; /* skel.count entries, NULL if STATIC */
    int rigid_joint;      /* joint for RIGID meshes and weightless vertices, -1 if STATIC */
    long nrigid;          /* SKINNED: vertices with no weight, bound to rigid_joint */
    long nover;           /* SKINNED: vertices that had more than 4 influences */
    float wsum_min, wsum_max; /* SKINNED: the file's weight sums (all influences, before
                                 renormalising) over vertices with any weight */
    ab_model_m4 to_model; /* mesh space -> model space (rest) */
    ab_model_m4 to_file;  /* mesh space -> file space (rest) = the node's global */
    /* Mesh space -> model space at bind time: where the bind pose puts the
     * vertices (J_bind * inv_bind[j] for every joint). to_model for RIGID
     * and STATIC meshes; for SKINNED ones global * offset of the bones when
     * the file's rest pose is its bind pose, else the format's convention
     * (glTF: identity, the inverse bind matrices taken relative to the
     * skeleton root's parent, as Blender reads them; FBX and others: the
     * mesh node's transform, to_model). */
    ab_model_m4 bind_space;
    bool has_color;
    float color[4];       /* material base color (glTF base color, else diffuse), RGBA */
    long dropped_faces;   /* point and line faces left out */
} ab_model_mesh;

typedef struct ab_model_vkey {
    double t; /* ticks */
    ab_v3 v;
} ab_model_vkey;

typedef struct ab_model_qkey {
    double t; /* ticks */
    ab_quat q; /* unit */
} ab_model_qkey;

/* One animated node. A track with no keys of a kind keeps the node's value. */
typedef struct ab_model_track {
    int node;
    long npos, nrot, nscale;
    ab_model_vkey *pos;
    ab_model_qkey *rot;
    ab_model_vkey *scale;
} ab_model_track;

typedef struct ab_model_clip {
    const char *name;        /* unique within the model */
    double duration;         /* ticks, >= 0 */
    double ticks_per_second; /* > 0 */
    bool tps_defaulted;      /* the file said 0 */
    int ntracks;
    ab_model_track *tracks;
    int *joint_track;        /* per joint: track index or -1 */
    int *chain_track;        /* per root-chain node (model->chain order): track or -1 */
    bool chain_animated;     /* some node above the skeleton root has a track */
    int nignored;            /* tracks on nodes that are neither joints nor in the chain */
} ab_model_clip;

/* Static triangles of every mesh instance with the node transforms applied
 * (file space, rest pose). */
typedef struct ab_model_tris {
    long nverts, ntris;
    float *pos;   /* 3 per vertex */
    uint32_t *idx; /* 3 per triangle */
    ab_v3 min, max; /* bounding box; zero when empty */
} ab_model_tris;

typedef struct ab_model {
    const char *path;   /* as given (diagnostics); may be "" */
    const char *format; /* Assimp's SourceAsset_Format ("glTF2 Importer", ...) or "" */
    int nnodes;
    ab_model_node *nodes; /* depth-first, node 0 the scene root */
    ab_skel skel;         /* see above; count 0 when the model has no bones */
    int *joint_node;      /* per joint: node index */
    int nchain;
    int *chain;           /* nodes above the skeleton root, scene root first */
    /* The bind pose as local transforms (skel.count; NULL when empty), from
     * the inverse bind matrices: bone j's bind model transform is
     * bind_space * offset^-1 of the first mesh instance binding it; joints
     * that no mesh binds keep their node transform relative to their parent.
     * Files often pose their nodes away from the bind pose (the reference
     * protagonist's nodes hold a frame of motion; Blender FBX exports hold
     * the pose of the current frame): bind_dev is the largest distance
     * between a joint's rest and bind model positions relative to the rest
     * skeleton's extent (0 when they agree). AB_MODEL_BIND_REST makes the
     * bind pose the skeleton's rest. */
    ab_xform *bind_local;
    double bind_dev;
    ab_xform root_xform;  /* model space -> file space (decomposed root_m4) */
    ab_model_m4 root_m4;  /* the same, exactly */
    /* File units and axes from the metadata: FBX UnitScaleFactor (cm per
     * unit) and UpAxis/UpAxisSign; glTF is meters and +Y by its spec. */
    double unit_m;        /* meters per file unit; 0 when unknown */
    double unit_scale_factor; /* FBX UnitScaleFactor; 0 when absent */
    int up_axis;          /* 0 = X, 1 = Y, 2 = Z; -1 when unknown */
    int up_sign;          /* +1 or -1; 0 when unknown */
    int nmeshes;
    ab_model_mesh *meshes;
    int nclips;
    ab_model_clip *clips;
    ab_model_tris world;  /* only with AB_MODEL_FLATTEN */
} ab_model;

/* True when the path's extension names a format Assimp imports (".obj",
 * ".fbx", ".3ds", ...), case-insensitively. ".bvh" is not a model here:
 * the project reads BVH itself (core/bvh.h). */
bool ab_model_ext_known(const char *path);

/* Loads a model file. opts may be NULL (defaults). A file that cannot be
 * opened is an IO error, an empty one TRUNCATED; a file Assimp refuses is
 * SYNTAX (UNSUPPORTED when no importer knows the format) with Assimp's
 * message. "-" is not special here: Assimp picks the importer by name and
 * may open files beside the model, so standard input goes through
 * ab_model_load_bytes with the format's extension. */
bool ab_model_load(const char *path, const ab_model_opts *opts, ab_arena *a, ab_model *out,
                   ab_err *err);
/* The same from memory (aiImportFileFromMemory; for fuzzing and tests).
 * hint_ext is the format's file extension without the dot ("glb", "obj");
 * files that refer to other files (.gltf with a .bin, .obj with a .mtl)
 * cannot find them. path is for diagnostics only (may be NULL). */
bool ab_model_load_bytes(const void *bytes, size_t len, const char *hint_ext, const char *path,
                         const ab_model_opts *opts, ab_arena *a, ab_model *out, ab_err *err);

/* Index of the clip called name, or -1. */
int ab_model_clip_find(const ab_model *m, const char *name);
/* The clip a user means by name: the clip called exactly that; else the one
 * clip whose name's part after its last '|' is name (Blender's FBX exports
 * call clips OBJECT|ACTION: "kick1" is "skeleton|kick1"). When several have
 * that part, clips that animate nothing of the skeleton (ntracks 0, as the
 * mesh object's "protagonist|kick1") are left out; if more than one is still
 * left, or none matches, the result is -1 and why (size bytes; may be NULL)
 * says so, listing the candidates or every clip. */
int ab_model_clip_resolve(const ab_model *m, const char *name, char *why, size_t size);
/* Clip length in seconds (duration / ticks_per_second). */
double ab_model_clip_seconds(const ab_model_clip *c);

/* The clip's local pose at t seconds (clamped to [0, duration]; clip must be
 * a valid index): local gets skel.count transforms, the node's own value
 * for what the clip does not animate (see Clips). root (may be NULL) gets
 * the root chain's transform at that time (root_xform when the clip does not
 * animate the chain). */
void ab_model_clip_sample(const ab_model *m, int clip, double t, ab_xform *local, ab_xform *root);

/* Frames and frame time of a clip at `rate` (num 0: the native rate, one
 * frame per tick: frames = floor(duration) + 1 at 1/ticks_per_second; else
 * frames = floor(seconds * fps) + 1 at 1/fps, as a BVH clip resamples, so no
 * frame falls past the clip's end). Frame f is at f * frame_time seconds,
 * clamped to the clip's end. LIMIT error beyond
 * AB_MODEL_MAX_FRAMES, RANGE for a bad rate or clip index. */
bool ab_model_clip_frames(const ab_model *m, int clip, ab_rate rate, long *frames,
                          double *frame_time, ab_err *err);

/* ab_model_bvh_skel / ab_model_clip_to_clip flags. */
#define AB_MODEL_FILE_AXES 1u /* file space (root_xform applied above the root), else model space */
#define AB_MODEL_BIND_SKEL 2u /* the BVH's rest (its OFFSETs, zero rotations) is the bind pose
                                 (bind_local), as a character's rest skeleton is, rather than
                                 the file's node pose */

/* The file's node pose as a BVH skeleton can hold it: same joints, names and
 * parents as model->skel (whitespace in names becomes '_'), rest_rot
 * identity, rest_scale 1, offsets = the node pose's joint-to-joint vectors in
 * the chosen space (world-aligned, scales folded in), so zero channels put
 * every joint where the file's nodes have it. That is model->skel's rest
 * pose unless AB_MODEL_BIND_REST made the bind pose the rest. Channels as
 * model->skel: root XYZ position + ZYX rotation, others ZYX. RANGE error for
 * an empty skeleton. */
bool ab_model_bvh_skel(const ab_model *m, unsigned flags, ab_arena *a, ab_skel *out, ab_err *err);

/* Bakes clip `clip` to an ab_clip (BVH channel layout, rotations in degrees)
 * at `rate` (num 0: native, see ab_model_clip_frames). The skeleton is
 * ab_model_bvh_skel's, plus Xposition Yposition Zposition (first) on any
 * non-root joint the clip moves away from its rest offset (more than
 * AB_MODEL_POS_REL_TOL of the skeleton's extent). Each frame: sample, FK by
 * full matrix products in the chosen space (an animated root chain included:
 * in model space as root_m4^-1 * chain(t)), then per joint the rotation
 * relative to its rest orientation, B = R_frame * R_rest^-1, as channels
 * (local: B_parent^-1 * B), so FK of the BVH puts every joint where the
 * model has it (mesh scaling itself is lost: BVH has no scale). Euler angles
 * via ab_pose_to_channels with the previous frame as the hint (continuous
 * curves). declared_frames = frames. */
bool ab_model_clip_to_clip(const ab_model *m, int clip, ab_rate rate, unsigned flags, ab_arena *a,
                           ab_clip *out, ab_err *err);

/* Skinning matrices of a bound mesh: out[j] = M(model_pose[j]) * inv_bind[j]
 * for every joint (model_pose: skel.count model-space transforms, e.g. from
 * ab_pose_to_model with root NULL). Does nothing for a STATIC mesh. */
void ab_model_skin_matrices(const ab_model *m, const ab_model_mesh *mesh,
                            const ab_xform *model_pose, ab_model_m4 *out);
/* Skinned vertex positions in model space (3 floats per vertex) for a pose;
 * a STATIC mesh gives to_model * p. scratch holds skel.count matrices (may be
 * NULL for a STATIC mesh). */
void ab_model_mesh_skin(const ab_model *m, const ab_model_mesh *mesh, const ab_xform *model_pose,
                        ab_model_m4 *scratch, float *out);

/* Small matrix helpers (column vectors, see ab_model_m4). */
ab_model_m4 ab_model_m4_identity(void);
ab_model_m4 ab_model_m4_mul(const ab_model_m4 *a, const ab_model_m4 *b);
ab_model_m4 ab_model_m4_from_xform(ab_xform x);
/* Inverse of an affine matrix; false (out untouched) when it is singular. */
bool ab_model_m4_inverse(const ab_model_m4 *a, ab_model_m4 *out);
ab_v3 ab_model_m4_point(const ab_model_m4 *a, ab_v3 p);
/* Translation, rotation, per-axis scale; returns the largest deviation of
 * the recomposed matrix from `a` relative to its scale (shear shows here). */
double ab_model_m4_decompose(const ab_model_m4 *a, ab_xform *out);

#endif
