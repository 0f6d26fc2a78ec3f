#include "cmd/options.h"

#include <getopt.h>
#include <string.h>

#include "cmd/cli.h"

int ab_opt_fail(const char *cmd, int c, char **argv, const struct option *longopts)
{
    /* A long option leaves itself in argv[optind - 1]; a short one is in
     * optopt (it may sit inside a cluster such as -qx). */
    char shortopt[3] = {'-', (char)optopt, '\0'};
    const char *prev = optind > 0 ? argv[optind - 1] : NULL;
    const char *name = prev && strncmp(prev, "--", 2) == 0 ? prev : shortopt;
    if (name == shortopt && (optopt <= 0 || optopt > 127))
        name = prev ? prev : "?";
    char buf[160];
    snprintf(buf, sizeof buf, "%s", name);
    char *eq = strchr(buf, '=');
    if (eq && strncmp(buf, "--", 2) == 0) {
        *eq = '\0';
        for (const struct option *o = longopts; o && o->name; o++)
            if (strcmp(o->name, buf + 2) == 0 && o->has_arg == no_argument)
                return ab_cli_usage_error(cmd, "option '%s' takes no value", buf);
    }
    if (c == ':')
        return ab_cli_usage_error(cmd, "option '%s' needs a value", buf);
    return ab_cli_usage_error(cmd, "unknown option '%s'", buf);
}
