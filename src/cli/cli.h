/*
 * cli/cli.h: the command-line tool.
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

#include <signal.h>

/** Run the tool; returns the process exit status. */
int mo_cli_main(int argc, char **argv);

/**
 * Install SIGINT/SIGTERM handlers that set a flag and return it.  A process
 * signal needs one place to land: this is the tool's only mutable static;
 * the library only reads the pointer it is handed.
 */
volatile sig_atomic_t *mo_cli_interrupt_flag(void);

#endif
