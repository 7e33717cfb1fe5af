/*
 * cli/args.h: command-line option parsing with located messages.
 *
 * Options are `--name value` or `--name=value`.  Errors name the argument's
 * position and what was expected, e.g.
 *   morpho simulate: argv[3]: --samples: 'ten' is not an integer, expected an integer in [2, 10000000]
 * and carry status MO_EARG (exit status 2).
 */
#ifndef MORPHO_ARGS_H
#define MORPHO_ARGS_H

#include <stddef.h>

#include "morpho/status.h"

/** Parser state over one command's arguments. */
typedef struct mo_args {
  const char *cmd; /**< command name, for messages */
  int argc;        /**< arguments after the command name */
  char **argv;
  int i;           /**< next argument */
  int offset;      /**< index of argv[0] in the full command line */
} mo_args;

/** Start parsing argv[0..argc-1] of command cmd (argv[0] is argv[2] of main). */
void mo_args_init(mo_args *A, const char *cmd, int argc, char **argv);

/** True while arguments remain. */
int mo_args_more(const mo_args *A);

/** True if the next argument is option name (or name=value). */
int mo_args_is(const mo_args *A, const char *name);

/** Consume a flag without value (after mo_args_is). */
void mo_args_skip(mo_args *A);

/** Consume an option with a string value. */
int mo_args_string(mo_args *A, const char **out, mo_error *err);

/** Consume an option with an integer value in [min, max]. */
int mo_args_int(mo_args *A, long min, long max, int *out, mo_error *err);

/** Consume an option with a finite number > 0 (positive) or any finite number. */
int mo_args_double(mo_args *A, int positive, double *out, mo_error *err);

/** Consume an option naming an integration method. */
int mo_args_method(mo_args *A, const char **out, mo_error *err);

/** Consume a positional argument (only one allowed; options are rejected). */
int mo_args_positional(mo_args *A, const char **out, mo_error *err);

/** The output folder into buf: out if given (--out), else results/<name>. */
void mo_args_out_dir(const char *out, const char *name, char *buf, size_t size);

/** Error for a missing positional argument. */
int mo_args_missing(const mo_args *A, const char *what, mo_error *err);

#endif
