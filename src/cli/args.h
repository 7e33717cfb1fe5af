/*
 * cli/args.h: one option parser for every command, driven by a table.
 *
 * A command lists its options once, with their kind, target, range and
 * help line; the same table parses argv, checks values and prints --help.
 * Options are `--name value` or `--name=value`; -h and --help are always
 * there.  Errors name the argument's position and what was expected, e.g.
 *   morpho simulate: argv[3]: --samples: 'ten' is not an integer, expected an integer in [2, 10000000]
 * and carry status MO_EARG (exit status 2).  Unknown options and choice
 * values get a "did you mean" from the table.
 */
#ifndef MORPHO_CLI_ARGS_H
#define MORPHO_CLI_ARGS_H

#include <stdio.h>

#include "base/error.h"

/** Kinds of option value. */
typedef enum mo_opt_kind {
  MO_OPT_FLAG,     /**< no value: *(int *)target = 1 */
  MO_OPT_INT,      /**< *(int *)target, an integer in [min, max] */
  MO_OPT_LONG,     /**< *(long *)target, an integer in [min, max] */
  MO_OPT_NUMBER,   /**< *(double *)target, a finite number */
  MO_OPT_POSITIVE, /**< *(double *)target, a number > 0 */
  MO_OPT_STRING,   /**< *(const char **)target, non-empty */
  MO_OPT_CHOICE,   /**< *(const char **)target, one of choices */
  MO_OPT_LIST      /**< repeatable choice: ((const char **)target)[(*count)++], at most max */
} mo_opt_kind;

/** One option of a command. */
typedef struct mo_opt {
  const char *name;            /**< "--samples" */
  mo_opt_kind kind;
  void *target;                /**< where the value goes (see the kinds) */
  const char *metavar;         /**< "N", "DIR", "NAME" (NULL for flags) */
  const char *help;            /**< one line, with the default */
  long min, max;               /**< range of an INT; capacity of a LIST (max) */
  const char *const *choices;  /**< CHOICE and LIST: NULL-terminated names */
  int *count;                  /**< LIST: entries stored */
} mo_opt;

/** A command's syntax. */
typedef struct mo_command {
  const char *name;          /**< "simulate", or "bench precision" */
  const char *positional;    /**< name of the one positional argument ("SCENE.json"), or NULL */
  int positional_required;   /**< it must be given */
  const char **pos_target;   /**< where it goes */
  const char *about;         /**< what the command does (a paragraph, newlines allowed) */
  const mo_opt *opts;
  int nopt;
  int offset;                /**< index in the full command line of the command's first argument */
} mo_command;

/** Parse argv; *help is set (and nothing else is checked) when -h or --help is given. */
int mo_args_parse(const mo_command *c, int argc, char **argv, int *help, mo_error *err);

/**
 * Parse argv and deal with what ends the command at once: -h/--help (the
 * help goes to stdout) and bad arguments (the message goes to stderr).
 * Returns -1 to go on, else the exit status to return (0 or 2).
 */
int mo_args_take(const mo_command *c, int argc, char **argv);

/**
 * The position in the full command line (argv[0] the program) of the last
 * use of option name ("--rtol", "--rtol=X" alike), the one in force; 0 if
 * it is not given.  For a value's error found after parsing.
 */
int mo_args_position(const mo_command *c, int argc, char **argv, const char *name);

/** Print the command's usage, about text and option table. */
void mo_args_help(const mo_command *c, FILE *fp);

/**
 * The output folder into buf: out if given (--out), else results/<name>,
 * checked before the run (base/fsutil.h mo_check_out_dir): MO_EARG if it
 * cannot take the outputs (a regular file, a path too long, not writable).
 */
int mo_args_out_dir(const char *out, const char *name, char *buf, size_t size, mo_error *err);

#endif
