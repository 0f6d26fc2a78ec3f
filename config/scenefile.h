/* Reading bake scenes (XML) into an ab_scene (core/scene.h).
 *
 *   <Scene unit up gravity step_rate>
 *     <Character config model scale position heading/>
 *     <Static> <Plane/> <Box/> <Mesh/> ... </Static>
 *     <Script> <Walk/> <Run/> <Turn/> <Jump/> <Wait/> <Play/> <Stop/> ... </Script>
 *     <Features> <Locomotion/> <Duck/> <Touch/> <Feet/> <Skirt/> <Landing/>
 *                <Smoothing/> <IK/> </Features>
 *   </Scene>
 *
 * Every element and attribute with its default is in the table that
 * ab_scene_schema returns (`anim-bake config reference` prints it).
 * Vectors are three numbers separated by white space or commas. Paths
 * (config=, model=, Mesh path=) are relative to the scene file's folder.
 * Meshes are loaded through the model adapter and flattened to world-space
 * triangles. The reader reports every problem it finds (see ab_diag) at the
 * offending attribute's path:line:col; after a failed read, the scene's
 * character_unknown says whether its <Character> was read without an error,
 * so that the character it names can still be checked. */
#ifndef AB_SCENEFILE_H
#define AB_SCENEFILE_H

#include "config/xmlspec.h"
#include "core/scene.h"

const ab_xs_schema *ab_scene_schema(void);

/* path is used for diagnostics and to resolve relative paths (NULL or ""
 * for a scene that is not a file: paths resolve against `base_dir`, which
 * may then be NULL for the current folder). */
bool ab_scene_read(const char *bytes, size_t len, const char *path, const char *base_dir,
                   ab_arena *a, ab_scene *out, ab_diag *d);
/* Reads the file; NULL loads the embedded default scene. */
bool ab_scene_read_file(const char *path, ab_arena *a, ab_scene *out, ab_diag *d);

#endif
