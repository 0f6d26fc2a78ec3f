/* The fatal-signal handler (see cmd/crash.c): a crash inside a third-party
 * parser named by core/guard.h ends with a located error and status 1. */
#ifndef AB_CRASH_H
#define AB_CRASH_H

/* Installs the handler for SIGSEGV, SIGBUS, SIGFPE, SIGILL and SIGABRT,
 * keeping the previous handlers to pass unguarded signals on to. */
void ab_crash_handler_install(void);

#endif
