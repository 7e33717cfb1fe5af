/* cli/cli.c: command dispatch (see cli/cli.h). */
#include "cli/cli.h"

#include <stdio.h>
#include <string.h>

#include "base/suggest.h"
#include "morpho/init.h"
#include "morpho/version.h"

/* X(name, function, summary) */
#define MO_COMMAND_LIST(X)                                                                     \
  X(simulate, mo_cmd_simulate, "simulate a scene to its periodic steady state")                \
  X(optimize, mo_cmd_optimize, "search a scene's design space (NLopt multistart over threads)") \
  X(sweep, mo_cmd_sweep, "evaluate a scene on a 1-D or 2-D grid of design values")              \
  X(bench, mo_cmd_bench, "timings: paper scenes, optimiser, work-precision charts")             \
  X(fidelity, mo_cmd_fidelity, "run the model-fidelity ladder (levels 0-3) on a scene")         \
  X(reproduce, mo_cmd_reproduce, "regenerate results/ from problems/ (the paper's figures and tables)")

typedef struct command {
  const char *name;
  int (*fn)(int argc, char **argv);
  const char *summary;
} command;

static const command commands[] = {
#define MO_COMMAND_ENTRY(name, fn, summary) {#name, fn, summary},
    MO_COMMAND_LIST(MO_COMMAND_ENTRY)
#undef MO_COMMAND_ENTRY
};

#define NCOMMANDS ((int)(sizeof commands / sizeof commands[0]))

static void usage(FILE *fp) {
  fprintf(fp, "usage: morpho COMMAND [options]   (morpho COMMAND --help for details)\n\ncommands:\n");
  for (int i = 0; i < NCOMMANDS; ++i) fprintf(fp, "  %-10s %s\n", commands[i].name, commands[i].summary);
  fprintf(fp, "\n  -h, --help  this text\n  --version   print the version\n");
}

int mo_cli_main(int argc, char **argv) {
  mo_init();
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
    usage(stdout);
    return 0;
  }
  if (!strcmp(argv[1], "--version")) {
    printf("morpho %s\n", mo_version_string());
    return 0;
  }
  for (int i = 0; i < NCOMMANDS; ++i)
    if (!strcmp(argv[1], commands[i].name)) return commands[i].fn(argc - 2, argv + 2);
  const char *names[NCOMMANDS];
  for (int i = 0; i < NCOMMANDS; ++i) names[i] = commands[i].name;
  char msg[512];
  snprintf(msg, sizeof msg, "morpho: argv[1]: unknown command '%s', expected one of", argv[1]);
  for (int i = 0; i < NCOMMANDS; ++i) {
    size_t n = strlen(msg);
    snprintf(msg + n, sizeof msg - n, " %s", names[i]);
  }
  mo_suggest_append(msg, sizeof msg, argv[1], names, NCOMMANDS);
  fprintf(stderr, "%s\n", msg);
  return 2;
}
