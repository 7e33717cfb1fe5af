/*
 * cli/console.h: the tool's side of the library's hooks (morpho/hooks.h).
 *
 * Log lines go to stderr: warnings and errors always (prefixed
 * "warning: "), information unless --quiet.  Progress goes to stderr
 * unless --quiet: on a terminal one line redrawn in place about twice a
 * second, otherwise a plain line every 10 s, with the task, the share done,
 * the elapsed time and an estimate of the time to go.  SIGINT and SIGTERM
 * raise the tool's interrupt flag (the process's one signal needs one place
 * to land; the library only reads the flag it is handed).
 */
#ifndef MORPHO_CLI_CONSOLE_H
#define MORPHO_CLI_CONSOLE_H

#include "base/hooks.h"
#include "morpho/hooks.h"

/** Console state of one command. */
typedef struct mo_console {
  int quiet;     /**< hide progress and information (never warnings) */
  int tty;       /**< stderr is a terminal */
  int line_open; /**< a progress line is being redrawn */
} mo_console;

/** Set up the console; returns hooks that print to it, with the interrupt flag installed. */
mo_hooks mo_console_start(mo_console *c, int quiet);

/** The same without the interrupt flag: SIGINT keeps its default (for commands that never check the flag). */
mo_hooks mo_console_print(mo_console *c, int quiet);

/**
 * A command of several parts (reproduce, bench) starts part i of n, named
 * part: a progress line "COMMAND: i/n (share), elapsed, ETA; part NAME"
 * (unless quiet), the estimate from the parts done so far (ticker started
 * with the command).
 */
void mo_console_part(const mo_hooks *hooks, mo_ticker *t, const char *command, int i, int n, const char *part);

/** End a redrawn progress line (before printing anything else). */
void mo_console_end_line(mo_console *c);

/** The tool's interrupt flag, with SIGINT and SIGTERM handlers installed. */
mo_interrupt *mo_cli_interrupt(void);

struct mo_warnings;

/** Log each warning (engine/check.h) as "warning: message [code]; hint: ..."; returns their number. */
int mo_console_warnings(const mo_hooks *hooks, const struct mo_warnings *L);

/** Exit status of a library status: 0, 2 bad input, 130 interrupted, else 1. */
int mo_cli_exit_code(int status);

/**
 * Print a failure of `morpho CMD` on stderr: bad input as its message alone,
 * which starts with its place (file:line:col), anything else after
 * "morpho CMD: ".
 */
void mo_cli_print_failure(const char *cmd, int status, const char *msg);

/** Whether a single run may use a second core (for its analysis thread): the machine has two or more online. */
int mo_cli_spare_core(void);

#endif
