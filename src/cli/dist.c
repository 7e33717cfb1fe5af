/* cli/dist.c: the commands' MPI start, stop and SIGTERM message (see cli/dist.h). */
#include "cli/dist.h"

#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "cli/args.h"
#include "design/tasks.h"

/* Exit status after SIGTERM (128 + 15, as the shell reports it). */
#define EXIT_TERMINATED 143

static char g_term_msg[1536]; /* what the SIGTERM handler writes: composed before the run */

static void on_term(int sig) {
  (void)sig;
  ssize_t w = write(STDERR_FILENO, g_term_msg, strlen(g_term_msg));
  (void)w;
  _exit(EXIT_TERMINATED);
}

int mo_cli_dist_begin(const char *cmd) {
  mo_error err;
  if (mo_dist_init(NULL, NULL, &err) != MO_OK) {
    fprintf(stderr, "morpho %s: %s\n", cmd, err.msg);
    return 1;
  }
  return -1;
}

int mo_cli_dist_leader(void) { return mo_dist_rank() == 0; }

const char *mo_cli_dist_layout(int threads, char *buf, size_t cap) {
  int ranks = mo_dist_size();
  if (ranks > 1)
    snprintf(buf, cap, "%d ranks x %d thread%s", ranks, threads, threads == 1 ? "" : "s");
  else
    snprintf(buf, cap, "%d thread%s", threads, threads == 1 ? "" : "s");
  return buf;
}

void mo_cli_dist_on_term(const char *cmd, const char *journal) {
  if (mo_dist_size() < 2) return;
  snprintf(g_term_msg, sizeof g_term_msg,
           "morpho %s: rank %d of %d stopped by the MPI launcher (SIGTERM): another rank died or the run was "
           "cancelled; the finished tasks are kept in %s: run the same command with --resume to continue\n",
           cmd, mo_dist_rank(), mo_dist_size(), journal);
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_term;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, NULL);
}

int mo_cli_dist_end(int rc) {
  mo_dist_finalize();
  return rc;
}

/* Load the problem and name the output folder and journal (nothing printed). */
static int open_checks(mo_cli_search *s, const char *scene, mo_problem_kind kind, const char *out, mo_error *err) {
  int st = mo_problem_load(scene, kind, &s->P, err);
  if (st == MO_OK) st = mo_args_out_dir(out, mo_problem_name(s->P), s->dir, sizeof s->dir, err);
  return st;
}

int mo_cli_search_open(mo_cli_search *s, const char *cmd, const char *scene, mo_problem_kind kind, const char *out,
                       int quiet) {
  s->leader = mo_cli_dist_leader();
  s->hooks = mo_console_start(&s->con, quiet || !s->leader);
  s->P = NULL;
  mo_error err = {""};
  /* every rank checks its own files: a rank that alone fails (a node without the scene)
   * must not leave the others waiting for it in the search */
  int st = mo_dist_agree_any(open_checks(s, scene, kind, out, &err), &err);
  if (st != MO_OK) {
    if (s->leader) fprintf(stderr, "%s\n", err.msg);
    mo_problem_free(s->P);
    s->P = NULL;
    return mo_cli_exit_code(st);
  }
  snprintf(s->journal, sizeof s->journal, "%s/journal.txt", s->dir);
  mo_cli_dist_on_term(cmd, s->journal);
  return -1;
}
