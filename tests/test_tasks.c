/*
 * test_tasks.c: the batch executor (design/tasks.h) on synthetic tasks:
 * results by index whatever the threads (and, run under `mpirun -n 2` as
 * test_tasks_mpi, the ranks: every rank gets every result when share is
 * set), the journal written once per finished task and read back instead
 * of running, a task cut short kept but not journaled, and an internal
 * failure reported with its message on every rank, without a hang.
 */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "design/tasks.h"
#include "testutil.h"

#define NTASK 600

typedef struct job {
  double slot[NTASK];
  int ran[NTASK];
  int fail_from;      /* tasks >= this fail (internal error); NTASK: none */
  int cut_odd;        /* odd tasks end MO_EINTERRUPTED (cut short) */
  int refuse_run;     /* running any task is a test failure (all journaled) */
  int runs;           /* tasks run here (rank-local, under no lock: checked single-threaded only) */
} job;

static double value(int k) { /* uneven costs: a few tasks are 30x the others */
  double s = 0.0;
  int n = k % 17 == 0 ? 30000 : 1000;
  for (int i = 1; i <= n; ++i) s += 1.0 / ((double)i * i + k);
  return s;
}

static int t_run(void *user, void *ctx, int k, mo_error *err) {
  (void)ctx;
  job *J = user;
  if (J->refuse_run) return mo_fail(err, MO_EINTERNAL, "task %d ran although it was journaled", k);
  if (k >= J->fail_from) return mo_fail(err, MO_EINTERNAL, "task %d broke on purpose", k);
  J->slot[k] = value(k);
  J->ran[k] = 1;
  return J->cut_odd && k % 2 ? MO_EINTERRUPTED : MO_OK;
}

static void t_pack(void *user, int k, mo_strbuf *b) {
  job *J = user;
  mo_rec_int(b, J->ran[k]);
  mo_rec_dbl(b, J->slot[k]);
}

static int t_unpack(void *user, int k, const char *rec) {
  job *J = user;
  mo_rec_in in = {rec, 0};
  J->ran[k] = (int)mo_rec_get_int(&in);
  J->slot[k] = mo_rec_get_dbl(&in);
  return in.bad ? -1 : 0;
}

static int run_job(job *J, int threads, mo_journal *jn, mo_error *err) {
  mo_tasks b = {NTASK, 1000, NULL, threads, 1, jn, J, NULL, t_run, NULL, t_pack, t_unpack, NULL};
  return mo_tasks_run(&b, err);
}

static int all_right(const job *J) {
  for (int k = 0; k < NTASK; ++k)
    if (!J->ran[k] || J->slot[k] != value(k)) return 0;
  return 1;
}

static long journal_lines(const char *path) {
  FILE *fp = fopen(path, "r");
  long n = 0;
  for (int c; fp && (c = fgetc(fp)) != EOF;) n += c == '\n';
  if (fp) fclose(fp);
  return n - 1; /* the header */
}

int main(void) {
  mo_error err;
  CHECK_OK(mo_dist_init(NULL, NULL, &err), err);
  int rank = mo_dist_rank();
  char path[64]; /* test_tasks and test_tasks_mpi may run at once */
  snprintf(path, sizeof path, "test-tasks-journal-%d.txt", mo_dist_size());
  static job J;
  for (int threads = 1; threads <= 3; ++threads) { /* the same results on any threads (and ranks) */
    memset(&J, 0, sizeof J);
    J.fail_from = NTASK;
    CHECK_OK(run_job(&J, threads, NULL, &err), err);
    CHECK(all_right(&J));
  }
  /* journaled: every task once; then read back instead of run */
  mo_journal *jn = NULL;
  memset(&J, 0, sizeof J);
  J.fail_from = NTASK;
  if (rank == 0) CHECK_OK(mo_journal_open(&jn, path, "test", 7, NTASK, 0, &err), err); /* rank 0's, as in the library */
  CHECK_OK(run_job(&J, 2, jn, &err), err);
  CHECK_OK(mo_journal_close(jn, &err), err);
  if (rank == 0) CHECK(journal_lines(path) == NTASK);
  memset(&J, 0, sizeof J);
  J.fail_from = NTASK;
  J.refuse_run = 1;
  jn = NULL;
  if (rank == 0) CHECK_OK(mo_journal_open(&jn, path, "test", 7, NTASK, 1, &err), err);
  CHECK_OK(run_job(&J, 2, jn, &err), err);
  mo_journal_close(jn, &err);
  CHECK(all_right(&J));
  /* tasks cut short: kept, not journaled */
  memset(&J, 0, sizeof J);
  J.fail_from = NTASK;
  J.cut_odd = 1;
  jn = NULL;
  if (rank == 0) CHECK_OK(mo_journal_open(&jn, path, "test", 7, NTASK, 0, &err), err);
  CHECK_OK(run_job(&J, 2, jn, &err), err);
  mo_journal_close(jn, &err);
  CHECK(all_right(&J));
  if (rank == 0) CHECK(journal_lines(path) == NTASK / 2);
  /* an internal failure: the batch stops, every rank reports it */
  memset(&J, 0, sizeof J);
  J.fail_from = NTASK / 2;
  int st = run_job(&J, 2, NULL, &err);
  CHECK(st == MO_EINTERNAL && strstr(err.msg, "broke on purpose"));
  if (rank == 0) unlink(path);
  mo_dist_finalize();
  TEST_MAIN_END();
}
