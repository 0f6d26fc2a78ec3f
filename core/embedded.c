#include "core/embedded.h"

#include <string.h>

extern const struct ab_embedded_file ab_embedded_files[];

const struct ab_embedded_file *ab_embedded_find(const char *name)
{
    for (const struct ab_embedded_file *f = ab_embedded_files; f->name; f++)
        if (strcmp(f->name, name) == 0)
            return f;
    return NULL;
}
