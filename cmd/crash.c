/* Fatal signals. While core code is inside a third-party parser (core/guard.h)
 * a crash there is the input's fault as far as the user can act on it, so it
 * ends like any bad input: "FILE: error: ..." and status 1. Anywhere else
 * the signal goes on to whatever handled it before (the default action, or
 * a sanitizer's report), so a crash of our own stays loud.
 *
 * Only async-signal-safe calls: write and _exit. The handler runs on its own
 * stack so that a stack overflow inside the parser is caught as well. */
/* sigaltstack and SA_ONSTACK are XSI. */
#define _XOPEN_SOURCE 700
#include "cmd/crash.h"

#include <signal.h>
#include <string.h>
#include <unistd.h>

#include "core/guard.h"
#include "core/io.h"

static const int fatal_signals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
#define NFATAL (sizeof fatal_signals / sizeof fatal_signals[0])
static struct sigaction previous[NFATAL];

static const char *signal_name(int sig)
{
    switch (sig) {
    case SIGSEGV: return "SIGSEGV";
    case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
    default: return "SIGABRT";
    }
}

static void put(const char *s)
{
    size_t n = strlen(s);
    while (n > 0) {
        ssize_t w = write(STDERR_FILENO, s, n);
        if (w <= 0)
            return;
        s += w;
        n -= (size_t)w;
    }
}

static void on_fatal(int sig, siginfo_t *info, void *uctx)
{
    const char *lib = ab_guard_library();
    if (lib) {
        put(ab_guard_path());
        put(": error: ");
        put(lib);
        put(" crashed reading this file (");
        put(signal_name(sig));
        put("): the file is malformed or uses something ");
        put(lib);
        put(" cannot read\n");
        _exit(1);
    }
    for (size_t i = 0; i < NFATAL; i++) {
        if (fatal_signals[i] != sig)
            continue;
        const struct sigaction *p = &previous[i];
        if ((p->sa_flags & SA_SIGINFO) && p->sa_sigaction) {
            p->sa_sigaction(sig, info, uctx);
            return;
        }
        if (p->sa_handler != SIG_DFL && p->sa_handler != SIG_IGN && p->sa_handler) {
            p->sa_handler(sig);
            return;
        }
    }
    /* The default action: restore it; returning re-runs the faulting
     * instruction (or raise for a signal that was sent). */
    signal(sig, SIG_DFL);
    if (sig == SIGABRT || (info && info->si_code <= 0))
        raise(sig);
}

/* Signals that stop a run (^C, kill, a closed pipe): the temporary files
 * of the outputs being written go first, then the signal does what it
 * would have done. */
static const int stop_signals[] = {SIGINT, SIGTERM, SIGHUP, SIGPIPE};

static void on_stop(int sig)
{
    ab_out_remove_temps();
    signal(sig, SIG_DFL);
    raise(sig);
}

void ab_crash_handler_install(void)
{
    for (size_t i = 0; i < sizeof stop_signals / sizeof stop_signals[0]; i++) {
        struct sigaction old;
        /* a signal the caller ignores (nohup) stays ignored */
        if (sigaction(stop_signals[i], NULL, &old) == 0 && old.sa_handler != SIG_IGN)
            signal(stop_signals[i], on_stop);
    }
    static char altstack[1 << 16];
    stack_t ss;
    memset(&ss, 0, sizeof ss);
    ss.ss_sp = altstack;
    ss.ss_size = sizeof altstack;
    sigaltstack(&ss, NULL);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_sigaction = on_fatal;
    sa.sa_flags = SA_SIGINFO | SA_ONSTACK;
    sigemptyset(&sa.sa_mask);
    for (size_t i = 0; i < NFATAL; i++)
        sigaction(fatal_signals[i], &sa, &previous[i]);
}
