/*
 * morpho/cli.h: the command-line tool.
 *
 *   morpho simulate SCENE.json [--out DIR] [--samples N] [--rtol X] [--atol X]
 *                              [--method NAME] [--quiet]
 *   morpho reproduce [--problems DIR] [--results DIR] [--quick]
 *   morpho optimize | sweep | bench | fidelity ...   (see --help)
 *
 * Exit status: 0 success, 1 failure of a run, 2 bad input (scene, curve
 * file or command line), with one message on stderr that names where.
 */
#ifndef MORPHO_CLI_H
#define MORPHO_CLI_H

/** Run the tool; returns the process exit status. */
int mo_cli_main(int argc, char **argv);

#endif
