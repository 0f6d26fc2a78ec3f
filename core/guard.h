/* What the process is reading through a third-party parser right now, for
 * the fatal-signal handler that cmd/ installs (cmd/crash.c). Assimp can
 * crash on a malformed file (testdata/fuzz/assimp/); with the guard set, the
 * handler ends the process with "FILE: error: Assimp crashed reading this
 * file" and status 1 instead of a bare "Segmentation fault". Core only
 * records what it is doing; it never handles signals or prints.
 *
 * One guard at a time (the tool is single-threaded where it calls parsers).
 * The strings must outlive the guard: they are read from a signal handler,
 * so they are not copied. */
#ifndef AB_GUARD_H
#define AB_GUARD_H

/* library: the parser's name ("Assimp"); path: the file (or input name). */
void ab_guard_enter(const char *library, const char *path);
void ab_guard_leave(void);

/* The guard's strings, NULL when no guard is set. Async-signal-safe. */
const char *ab_guard_library(void);
const char *ab_guard_path(void);

#endif
