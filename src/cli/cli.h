/*
 * cli/cli.h: the morpho command-line tool, on top of the library.
 *
 *   morpho simulate | optimize | sweep | fidelity | bench | reproduce ...
 *
 * Each command parses its options from a table (cli/args.h), talks to the
 * user through the console hooks (cli/console.h), and calls the library.
 * Exit status: 0 success, 1 failure of a run, 2 bad input (scene, curve
 * file or command line, with one message on stderr that names where), 130
 * interrupted.
 */
#ifndef MORPHO_CLI_CLI_H
#define MORPHO_CLI_CLI_H

/** Run the tool; returns the process exit status. */
int mo_cli_main(int argc, char **argv);

/* The commands: each takes the arguments after its name. */
int mo_cmd_simulate(int argc, char **argv);
int mo_cmd_optimize(int argc, char **argv);
int mo_cmd_sweep(int argc, char **argv);
int mo_cmd_fidelity(int argc, char **argv);
int mo_cmd_bench(int argc, char **argv);
int mo_cmd_reproduce(int argc, char **argv);

#endif
