/*
 * cli.c: command dispatch, option parsing and the simulate command.
 * Other commands live in their own modules and are registered here.
 */
#include "cli/cli.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>

#include "cli/args.h"
#include "engine/steppers/method.h"
#include "run/run.h"

static int exit_for(int status) {
  if (status == MO_OK) return 0;
  if (mo_status_is_input(status)) return 2;
  if (status == MO_EINTERRUPTED) return 130;
  return 1;
}

/* ---- simulate ------------------------------------------------------------- */

static const char *simulate_help =
    "usage: morpho simulate SCENE.json [options]\n"
    "\n"
    "Simulate a scene to its periodic steady state and write summary.json and\n"
    "timeseries.csv (the converged cycle) into DIR.\n"
    "\n"
    "options:\n"
    "  --out DIR        output folder (default results/<scene name>/)\n"
    "  --samples N      timeseries grid points over one period (default 2000)\n"
    "  --rtol X         relative tolerance (default 1e-7)\n"
    "  --atol X         absolute tolerance in m^3 (default rtol x smallest curve volume range)\n"
    "  --method NAME    integration method: cvode-bdf (default), cvode-bdf-dq,\n"
    "                   cvode-adams, arkode-erk, arkode-dirk, ida, gsl-rkf45,\n"
    "                   gsl-rk8pd, gsl-msbdf, gsl-bsimp, euler, rk4, beuler\n"
    "  --step H         step of fixed-step methods, s\n"
    "  --quiet          print nothing on success\n"
    "  --help           this text\n";

static volatile sig_atomic_t *g_flag;
static void on_sigint(int sig) {
  (void)sig;
  if (g_flag) *g_flag = 1;
}

/* The tool's own interrupt flag (a process-wide signal needs one place to
 * land; the library only reads the pointer it is given). */
static volatile sig_atomic_t *install_sigint(void) {
  static volatile sig_atomic_t flag;
  flag = 0;
  g_flag = &flag;
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_sigint;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  return &flag;
}

volatile sig_atomic_t *mo_cli_interrupt_flag(void) { return install_sigint(); }

static int cmd_simulate(int argc, char **argv) {
  mo_args A;
  mo_args_init(&A, "simulate", argc, argv);
  mo_run_opts o = mo_run_opts_default();
  const char *scene = NULL, *out = NULL;
  int quiet = 0;
  mo_error err;
  int st = MO_OK;
  while (st == MO_OK && mo_args_more(&A)) {
    if (mo_args_is(&A, "--help")) {
      fputs(simulate_help, stdout);
      return 0;
    } else if (mo_args_is(&A, "--quiet")) {
      mo_args_skip(&A);
      quiet = 1;
    } else if (mo_args_is(&A, "--out")) {
      st = mo_args_string(&A, &out, &err);
    } else if (mo_args_is(&A, "--samples")) {
      st = mo_args_int(&A, 2, 10000000, &o.samples, &err);
    } else if (mo_args_is(&A, "--rtol")) {
      st = mo_args_double(&A, 1, &o.rtol, &err);
    } else if (mo_args_is(&A, "--atol")) {
      st = mo_args_double(&A, 1, &o.atol, &err);
    } else if (mo_args_is(&A, "--step")) {
      st = mo_args_double(&A, 1, &o.fixed_step, &err);
    } else if (mo_args_is(&A, "--method")) {
      st = mo_args_method(&A, &o.method, &err);
    } else {
      st = mo_args_positional(&A, &scene, &err);
    }
  }
  if (st == MO_OK && !scene) st = mo_args_missing(&A, "SCENE.json", &err);
  if (st != MO_OK) {
    fprintf(stderr, "%s\n", err.msg);
    return exit_for(st);
  }
  mo_run r;
  st = mo_run_load(&r, scene, &o, NULL, &err);
  if (st == MO_OK) {
    r.data->interrupt = install_sigint();
    st = mo_run_exec(&r, &err);
  }
  char dir[4096];
  if (st == MO_OK) {
    mo_args_out_dir(out, r.model->name, dir, sizeof dir);
    st = mo_run_write(&r, dir, &err);
  }
  if (st != MO_OK) {
    fprintf(stderr, "%s\n", err.msg);
    mo_run_free(&r);
    return exit_for(st);
  }
  if (!quiet) {
    const mo_metrics *mt = r.metrics;
    printf("%s: period %g s, %d cycle%s (residual %.2e%s), %ld steps, %.3f s\n", r.model->name,
           r.model->period, r.data->stats.cycles, r.data->stats.cycles == 1 ? "" : "s",
           r.data->stats.residual, r.data->stats.converged ? "" : ", NOT converged",
           r.data->stats.steps, r.data->stats.wall_s);
    if (r.model_note[0]) printf("  %s\n", r.model_note);
    if (mt->has_cilium) printf("  swept area %.4g mm^2\n", mt->area * 1e6);
    if (mt->has_array)
      printf("  wave speed %.4g mm/s inflation, %.4g mm/s deflation; phase %.4g pi / %.4g pi rad\n",
             mt->speed_inflation * 1e3, mt->speed_deflation * 1e3, mt->phase_inflation / M_PI,
             mt->phase_deflation / M_PI);
    for (int i = 0; i < mt->nwarn; ++i) printf("  warning: %s\n", mt->warn[i]);
    printf("  wrote %s/summary.json, %s/timeseries.csv\n", dir, dir);
  }
  mo_run_free(&r);
  return 0;
}

/* ---- dispatch ----------------------------------------------------------- */

typedef struct command {
  const char *name;
  int (*fn)(int argc, char **argv);
  const char *summary;
} command;

#include "cli/bench.h"
#include "lab/fidelity.h"
#include "design/optimize.h"
#include "cli/reproduce/reproduce.h"
#include "design/sweep.h"

static const command commands[] = {
    {"simulate", cmd_simulate, "simulate a scene to its periodic steady state"},
    {"optimize", mo_cmd_optimize, "search a scene's design space (NLopt multistart over threads)"},
    {"sweep", mo_cmd_sweep, "evaluate a scene on a 1-D or 2-D grid of design values"},
    {"bench", mo_cmd_bench, "timings: paper scenes, optimiser, work-precision charts"},
    {"fidelity", mo_cmd_fidelity, "run the model-fidelity ladder (levels 0-3) on a scene"},
    {"reproduce", mo_cmd_reproduce, "regenerate results/ from problems/ (the paper's figures and tables)"},
};

static void usage(FILE *fp) {
  fprintf(fp, "usage: morpho COMMAND [options]   (morpho COMMAND --help for details)\n\ncommands:\n");
  for (size_t i = 0; i < sizeof commands / sizeof commands[0]; ++i)
    fprintf(fp, "  %-10s %s\n", commands[i].name, commands[i].summary);
  fprintf(fp, "\n  --help     this text\n  --version  print the version\n");
}

int mo_cli_main(int argc, char **argv) {
  /* GSL's default handler aborts; morpho checks GSL's return values. */
  gsl_set_error_handler_off();
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
    usage(stdout);
    return 0;
  }
  if (!strcmp(argv[1], "--version")) {
    printf("morpho %s\n", MORPHO_VERSION);
    return 0;
  }
  for (size_t i = 0; i < sizeof commands / sizeof commands[0]; ++i)
    if (!strcmp(argv[1], commands[i].name)) return commands[i].fn(argc - 2, argv + 2);
  fprintf(stderr, "morpho: argv[1]: unknown command '%s', expected one of:", argv[1]);
  for (size_t i = 0; i < sizeof commands / sizeof commands[0]; ++i)
    fprintf(stderr, " %s", commands[i].name);
  fprintf(stderr, "\n");
  return 2;
}
