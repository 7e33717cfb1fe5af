/*
 * cli/bench/dist.c: `morpho bench dist`, the cost of distributing tasks.
 *
 * Runs batches of empty tasks through the executor (design/tasks.h), each
 * with a record of RECORD_DOUBLES doubles (about the size of an S5 sweep
 * point's), so that the wall time per task is all overhead: the worker
 * queue, the records, and under `mpirun -n K` the requests, chunks and
 * result messages to rank 0.  Then the same with a journal in --out, whose
 * extra time per task is the journal's cost (one write per task, fsync in
 * batches).  Best of --runs (default 3) of TASKS tasks.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"
#include "base/fsutil.h"
#include "cli/bench/bench.h"
#include "design/tasks.h"

#define TASKS 20000
#define RECORD_DOUBLES 60
#define DIST_RUNS 3

typedef struct noop {
  double *slot; /* TASKS x RECORD_DOUBLES */
} noop;

static int noop_run(void *user, void *ctx, int k, mo_error *err) {
  (void)ctx;
  (void)err;
  noop *N = user;
  for (int i = 0; i < RECORD_DOUBLES; ++i) N->slot[(size_t)k * RECORD_DOUBLES + i] = 1.0 / (k + i + 1.0);
  return MO_OK;
}

static void noop_pack(void *user, int k, mo_strbuf *b) {
  noop *N = user;
  mo_rec_dbls(b, N->slot + (size_t)k * RECORD_DOUBLES, RECORD_DOUBLES);
}

static int noop_unpack(void *user, int k, const char *rec) {
  noop *N = user;
  mo_rec_in in = {rec, 0};
  mo_rec_get_dbls(&in, N->slot + (size_t)k * RECORD_DOUBLES, RECORD_DOUBLES);
  return in.bad ? -1 : 0;
}

/* Best wall time per task of runs batches, with a journal at path (NULL: none). */
static int time_batch(int threads, const char *path, int runs, double *best, double *io, mo_error *err) {
  noop N = {calloc((size_t)TASKS * RECORD_DOUBLES, sizeof(double))};
  if (!N.slot) return mo_fail(err, MO_ENOMEM, "out of memory");
  *best = 1e300;
  *io = 0.0;
  int st = MO_OK;
  for (int r = 0; st == MO_OK && r < runs; ++r) {
    mo_journal *J = NULL;
    if (path && mo_dist_rank() == 0) st = mo_journal_open(&J, path, "bench", 1, TASKS, 0, err);
    st = mo_dist_agree(st, err);
    if (st != MO_OK) break;
    mo_tasks b = {TASKS, 0, NULL, threads, 0, J, &N, NULL, noop_run, NULL, noop_pack, noop_unpack, NULL};
    double t0 = mo_now_s();
    st = mo_tasks_run(&b, err);
    double jio = mo_journal_io_s(J);
    int cs = mo_journal_close(J, err);
    double w = (mo_now_s() - t0) / TASKS;
    if (st == MO_OK) st = cs;
    if (w < *best) {
      *best = w;
      *io = jio / TASKS;
    }
  }
  free(N.slot);
  return st;
}

int mo_bench_dist(bench_ctx *B, mo_error *err) {
  int st = mo_dist_init(NULL, NULL, err);
  if (st != MO_OK) return st;
  int runs = B->runs_given ? B->runs : DIST_RUNS, ranks = mo_dist_size(), lead = mo_dist_rank() == 0;
  char path[4096];
  snprintf(path, sizeof path, "%s/bench-dist-journal.txt", B->out);
  if (lead) {
    printf("%d empty tasks (records of %d doubles) on %d rank%s, best of %d\n", TASKS, RECORD_DOUBLES, ranks,
           ranks == 1 ? "" : "s", runs);
    mo_sb_printf(&B->md, "## Distributing tasks\n\n%d empty tasks with records of %d doubles on %d rank%s (best of %d): "
                 "the wall time per task is the executor's overhead.\n\n| threads per rank | per task | with journal | "
                 "journal write+fsync per task |\n|---|---|---|---|\n", TASKS, RECORD_DOUBLES, ranks,
                 ranks == 1 ? "" : "s", runs);
  }
  for (int threads = 1; st == MO_OK && threads <= 2; ++threads) {
    double plain = 0, jour = 0, io = 0, io0 = 0;
    st = time_batch(threads, NULL, runs, &plain, &io0, err);
    if (st == MO_OK) st = time_batch(threads, path, runs, &jour, &io, err);
    if (st == MO_OK && lead) {
      printf("  %d thread%s per rank: %.2f us per task, %.2f us with the journal (its write+fsync %.2f us)\n", threads,
             threads == 1 ? " " : "s", plain * 1e6, jour * 1e6, io * 1e6);
      mo_sb_printf(&B->md, "| %d | %.2f us | %.2f us | %.2f us |\n", threads, plain * 1e6, jour * 1e6, io * 1e6);
    }
  }
  if (lead) {
    remove(path);
    mo_sb_printf(&B->md, "\n");
  }
  mo_dist_finalize();
  if (!lead) exit(st == MO_OK ? 0 : 1); /* rank 0 writes the files */
  return st;
}
