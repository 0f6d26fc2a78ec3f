/* getopt_long error reporting for the subcommands: call getopt_long with
 * opterr = 0 and an option string that starts with ':', and hand the '?' or
 * ':' it returns to ab_opt_fail, which names the option in a usage error. */
#ifndef AB_OPTIONS_H
#define AB_OPTIONS_H

struct option;

/* Prints "anim-bake CMD: unknown option '--x'" (c == '?'), "option '--x'
 * needs a value" (c == ':') or "option '--x' takes no value" (a known flag
 * given "=value"), and returns the usage exit status. longopts is the table
 * given to getopt_long. */
int ab_opt_fail(const char *cmd, int c, char **argv, const struct option *longopts);

#endif
