/* The guard is two pointers; volatile so that the signal handler sees the
 * stores the code made before the call that crashed. */
#include "core/guard.h"

#include <stddef.h>

static const char *volatile guard_library;
static const char *volatile guard_path;

void ab_guard_enter(const char *library, const char *path)
{
    guard_path = path ? path : "";
    guard_library = library;
}

void ab_guard_leave(void)
{
    guard_library = NULL;
    guard_path = NULL;
}

const char *ab_guard_library(void)
{
    return guard_library;
}

const char *ab_guard_path(void)
{
    return guard_library ? guard_path : NULL;
}
