/* Model files (FBX, glTF, Collada, .X) for `info` and `convert`: list the
 * embedded clips, write clips as BVH. info.c and convert.c dispatch here by
 * the file's extension. */
#ifndef AB_MODEL_CMDS_H
#define AB_MODEL_CMDS_H

#include <stdbool.h>

/* anim-bake info MODEL [--json]: format, joints, clips (name, frames and
 * rate at the native rate, ticks, seconds). */
int ab_model_cmd_info(const char *path, bool json);
/* True when some operand of a convert command line is a model file. */
bool ab_model_cmd_wants_convert(int argc, char **argv);
/* anim-bake convert MODEL --clip NAME|all -o OUT.bvh|DIR/ [--fps RATE]
 * [--file-axes] [--positions FILE.json] [--precision N] [-q]. */
int ab_model_cmd_convert(int argc, char **argv);

#endif
