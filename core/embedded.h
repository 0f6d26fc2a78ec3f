/* Files built into the binary (the default character and scene, shaders).
 * Names are the source paths, e.g. "config/default/scene.xml". */
#ifndef AB_EMBEDDED_H
#define AB_EMBEDDED_H

#include <stddef.h>

struct ab_embedded_file {
    const char *name;
    const unsigned char *data; /* NUL-terminated; size excludes the NUL */
    size_t size;
};

/* The file called `name`, or NULL. */
const struct ab_embedded_file *ab_embedded_find(const char *name);

#endif
