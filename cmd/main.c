/* anim-bake: the command table, global flags and exit codes. */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "cmd/cli.h"
#include "cmd/commands.h"
#include "cmd/crash.h"

static const ab_command commands[] = {
    /* name        entry            one-line summary */
    {"info",      cmd_info,        "joints, channels, frames, frame rate and extent of a file"},
    {"positions", cmd_positions,   "world-space joint positions as JSON"},
    {"convert",   cmd_convert,     "re-encode a BVH: rotation order, fps, trim, scale, axes, channels"},
    {"diff",      cmd_diff,        "compare world positions of two BVH files (exit as cmp)"},
    {"config",    cmd_config,      "check a character folder, or list every configuration element"},
    {"play",      cmd_play,        "play a script of actions through the timeline into a BVH"},
    {"bake",      cmd_bake,        "bake a scripted walk through a collision scene to BVH"},
    {"render",    cmd_render,      "draw a posed character offscreen to PNG and EXR frames"},
    {"ik",        cmd_ik,          "move joints to targets with FABRIK (limits, poles) into a BVH"},
    {NULL, NULL, NULL},
};

static void usage(FILE *f)
{
    fprintf(f, "usage: anim-bake [--version] [--help] COMMAND [ARGS]\n\n"
               "Pose baking and retargeting for skeletal animation.\n\n"
               "Commands:\n");
    for (const ab_command *c = commands; c->name; c++)
        fprintf(f, "  %-10s %s\n", c->name, c->summary);
    fprintf(f, "\nRun 'anim-bake COMMAND --help' for a command's options, "
               "'man anim-bake' for the whole manual.\n");
}

int main(int argc, char **argv)
{
    ab_crash_handler_install();
    if (argc < 2) {
        usage(stderr);
        return AB_EXIT_USAGE;
    }
    const char *name = argv[1];
    if (strcmp(name, "--version") == 0 || strcmp(name, "-V") == 0) {
        printf("anim-bake %s\n", AB_VERSION);
        return AB_EXIT_OK;
    }
    if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0 || strcmp(name, "help") == 0) {
        usage(stdout);
        return AB_EXIT_OK;
    }
    for (const ab_command *c = commands; c->name; c++) {
        if (strcmp(c->name, name) != 0)
            continue;
        ab_cli_command = c->name;
        int rc = c->run(argc - 1, argv + 1);
        /* what a command printed to standard output must have got there
         * (a full disk, /dev/full, a closed pipe) */
        if (fflush(stdout) != 0 || ferror(stdout)) {
            if (rc == AB_EXIT_OK || rc == AB_EXIT_USAGE)
                fprintf(stderr, "-: error: write error on standard output: %s\n", strerror(errno));
            return rc == AB_EXIT_OK ? AB_EXIT_FAIL : rc;
        }
        return rc;
    }
    return ab_cli_usage_error(NULL, "unknown command '%s'", name);
}
