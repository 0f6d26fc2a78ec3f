/* The image branch of `anim-bake diff` (PNG and EXR), entered from
 * cmd/diff.c when an operand has a .png or .exr extension. Parses its own
 * options; exit status as cmp(1): 0 within tolerance, 1 differ, 2 trouble. */
#ifndef AB_CMD_DIFF_IMAGE_H
#define AB_CMD_DIFF_IMAGE_H

int ab_cmd_diff_images(int argc, char **argv);

#endif
