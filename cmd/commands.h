/* One entry point per subcommand, each in its own cmd/<name>.c. */
#ifndef AB_COMMANDS_H
#define AB_COMMANDS_H

int cmd_info(int argc, char **argv);
int cmd_positions(int argc, char **argv);
int cmd_convert(int argc, char **argv);
int cmd_diff(int argc, char **argv);
int cmd_config(int argc, char **argv);
int cmd_play(int argc, char **argv);
int cmd_ik(int argc, char **argv);
int cmd_bake(int argc, char **argv);
int cmd_render(int argc, char **argv);

#endif
