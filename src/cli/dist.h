/*
 * cli/dist.h: `morpho sweep|optimize` under mpirun (design/tasks.h).
 *
 * Launched by mpirun (or srun), the command starts MPI and runs as one
 * rank of the search; rank 0 alone prints and writes the results.  When a
 * rank dies, mpirun stops the others with SIGTERM: each then says so, names
 * the journal that keeps the finished tasks, and exits with status 143
 * (a stand-alone run keeps SIGTERM as a clean interrupt, cli/console.h).
 */
#ifndef MORPHO_CLI_DIST_H
#define MORPHO_CLI_DIST_H

#include "cli/console.h"
#include "morpho/search.h"

/** Start MPI if launched by mpirun; returns -1 to go on, else an exit status. */
int mo_cli_dist_begin(const char *cmd);

/** This process prints and writes (rank 0, or no MPI). */
int mo_cli_dist_leader(void);

/** What ran the tasks, for the summary line: "2 threads", or under MPI "2 ranks x 2 threads". */
const char *mo_cli_dist_layout(int threads, char *buf, size_t cap);

/** Under MPI: on SIGTERM, print that the run was stopped and where its journal is (call after mo_console_start). */
void mo_cli_dist_on_term(const char *cmd, const char *journal);

/** What sweep and optimize set up alike. */
typedef struct mo_cli_search {
  int leader;           /**< this process prints and writes */
  mo_console con;
  mo_hooks hooks;
  mo_problem *P;
  char dir[4096];       /**< output folder */
  char journal[4200];   /**< its journal.txt */
} mo_cli_search;

/**
 * Start the console (quiet on ranks other than 0), load the problem, name
 * the output folder and journal and arm the SIGTERM message.  Returns -1 to
 * go on, else the exit status (the message printed by rank 0).
 */
int mo_cli_search_open(mo_cli_search *s, const char *cmd, const char *scene, mo_problem_kind kind, const char *out,
                       int quiet);

/** Finish MPI; returns rc. */
int mo_cli_dist_end(int rc);

#endif
