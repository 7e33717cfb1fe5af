/*
 * design/mpi.c: the batch executor over MPI ranks (design/tasks.h), built
 * only with MORPHO_MPI.  All of morpho's MPI calls are here.
 *
 * Work distribution: a dynamic queue served by rank 0, with guided
 * chunks.  Task costs differ by 10x and more (a bore that settles in 2
 * cycles next to one that needs 10, a start that converges in 40
 * evaluations next to one that runs to max_evals), so no static split of
 * the index range keeps every rank busy; rank 0 therefore hands out task
 * indices on request.  A rank asks for work whenever fewer than
 * 2 x threads of its tasks are queued or running (one task per thread
 * running and one waiting, so no thread waits for a round trip), and gets
 * a chunk of ceil(remaining / (CHUNK_SPREAD x all threads)) tasks, at most
 * what it asked for: large chunks while much is left (few messages), single
 * tasks near the end (the ranks finish together).  Work stealing would
 * spare rank 0 the requests, but at one short message per task and
 * per-task costs of 10 ms and up, rank 0 serves far more ranks than a
 * design search uses before its queue limits (results/DISTRIBUTED.md),
 * and the central queue keeps the journal and the failure bookkeeping in
 * one place.
 *
 * Messages (tags): REQUEST (rank -> 0: how many tasks it can take), CHUNK
 * (0 -> rank: task indices; none = no work left), RESULT (rank -> 0:
 * "k status record" per task; rank 0 unpacks it into slot k and journals
 * the record as it came).  A task's payload is never sent: every rank
 * builds the same batch.  At the end every rank takes rank 0's status
 * (mo_dist_agree) and, with share set, every result (a broadcast of the
 * records in index order).  Only each rank's main thread calls MPI
 * (MPI_THREAD_FUNNELED); it polls with MPI_Iprobe between short waits on
 * its workers, so no blocking call spins while the workers compute.
 *
 * A rank that dies takes the job down: mpirun then stops every other rank
 * with SIGTERM, and the tool's handler says so before it exits (cli/console.c);
 * the journal keeps the finished tasks for --resume.
 */
#include "design/tasks.h"

#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"

#define TAG_REQUEST 1
#define TAG_CHUNK 2
#define TAG_RESULT 3
/* Chunk = remaining / (CHUNK_SPREAD x threads of all ranks): guided
 * self-scheduling (Polychronopoulos & Kuck 1987) uses 1; 2 halves the
 * largest chunk so the 10x cost spread cannot leave one rank with a
 * tail of expensive tasks. */
#define CHUNK_SPREAD 2
/* A rank keeps PREFETCH_PER_THREAD x threads of tasks queued or running. */
#define PREFETCH_PER_THREAD 2
/* Rank 0 waits on its own workers between two polls of MPI: POLL_MIN_S
 * after a message or a finished task, doubling to POLL_MAX_S while nothing
 * happens (a fixed 0.5 ms poll cost 2-4 % of a core per rank on an
 * oversubscribed machine).  A rank's requests leave it PREFETCH_PER_THREAD
 * x threads - 1 tasks in hand, at least one task (> 1 ms) of slack, so
 * POLL_MAX_S never starves it.  Other ranks wake when one of their tasks
 * finishes, and poll for rank 0's answer at POLL_MIN_S while one is due
 * and a thread is idle, at POLL_MAX_S while all are busy (polling at
 * POLL_MIN_S regardless cost about 0.3 ms CPU per task, results/DISTRIBUTED.md). */
#define POLL_MIN_S 1e-4
#define POLL_MAX_S 2e-3
#define CLIENT_IDLE_S 0.05
#define PROGRESS_S 0.2
/* Largest piece of one broadcast. */
#define BCAST_PIECE (1L << 30)

static int launched_by_mpirun(void) {
  static const char *const vars[] = {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "SLURM_STEP_ID"};
  for (size_t i = 0; i < sizeof vars / sizeof vars[0]; ++i)
    if (getenv(vars[i])) return 1;
  return 0;
}

static int active(void) {
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  if (init) MPI_Finalized(&fin);
  return init && !fin;
}

int mo_dist_init(int *argc, char ***argv, mo_error *err) {
  if (!launched_by_mpirun() || active()) return MO_OK;
  int provided = 0;
  if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
    return mo_fail(err, MO_EINTERNAL, "MPI_Init_thread failed");
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    return mo_fail(err, MO_EINTERNAL, "the MPI library offers no thread support (MPI_THREAD_FUNNELED needed)");
  }
  return MO_OK;
}

int mo_dist_rank(void) {
  int r = 0;
  if (active()) MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int mo_dist_size(void) {
  int n = 1;
  if (active()) MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

int mo_dist_agree(int status, mo_error *err) {
  if (mo_dist_size() < 2) return status;
  MPI_Bcast(&status, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (status != MO_OK) {
    mo_error e;
    if (mo_dist_rank() == 0) e = err ? *err : (mo_error){"failed on rank 0"};
    MPI_Bcast(e.msg, MO_ERROR_MAX, MPI_CHAR, 0, MPI_COMM_WORLD);
    e.msg[MO_ERROR_MAX - 1] = '\0';
    if (err) *err = e;
  }
  return status;
}

void mo_dist_finalize(void) {
  if (active()) MPI_Finalize();
}

void mo_dist_abort(int code) {
  if (active()) MPI_Abort(MPI_COMM_WORLD, code);
}

/* ---- rank 0: the queue --------------------------------------------------------------- */

typedef struct server {
  const mo_tasks *b;
  const int *pending;
  int npending, next;
  int threads_all;  /* worker threads of every rank */
  int open_ranks;   /* ranks not yet told that no work is left */
  int outstanding;  /* tasks handed out and not yet back */
  int stop;
  int status, fail_k;
  mo_error ferr;
  mo_feed *f;
  int local_closed;
  mo_strbuf sb;
  char *msg;
  int msgcap;
} server;

static void server_fail(server *S, int k, int status, const char *msg) {
  if (S->status == MO_OK || k < S->fail_k) {
    S->status = status;
    S->fail_k = k;
    snprintf(S->ferr.msg, sizeof S->ferr.msg, "%s", msg);
  }
  S->stop = 1;
  mo_feed_halt(S->f);
}

static int chunk(server *S, int want) {
  int left = S->npending - S->next;
  if (S->stop || left <= 0 || want <= 0) return 0;
  int c = (left + CHUNK_SPREAD * S->threads_all - 1) / (CHUNK_SPREAD * S->threads_all);
  if (c > want) c = want;
  if (c < 1) c = 1;
  return c;
}

static void journal_record(server *S, int k, const char *rec, size_t len) {
  if (!S->b->journal || S->status != MO_OK) return;
  mo_error e;
  if (mo_journal_append(S->b->journal, mo_tasks_id(S->b, k), rec, len, &e) != MO_OK) server_fail(S, -1, MO_EIO, e.msg);
}

static void serve_local(server *S) {
  int T = S->f ? S->b->nthreads : 0;
  if (!S->local_closed) {
    int c = chunk(S, PREFETCH_PER_THREAD * T - mo_feed_busy(S->f));
    if (c > 0) {
      mo_feed_push(S->f, S->pending + S->next, c);
      S->next += c;
      S->outstanding += c;
    } else if (S->stop || S->next >= S->npending) {
      mo_feed_close(S->f);
      S->local_closed = 1;
    }
  }
}

static int take_local(server *S, double wait_s) {
  mo_feed_done d[64];
  int n = mo_feed_take(S->f, d, 64, wait_s);
  for (int i = 0; i < n; ++i) {
    S->outstanding--;
    if (d[i].status != MO_OK || !S->b->journal) continue;
    S->sb.n = 0;
    if (S->sb.s) S->sb.s[0] = '\0';
    S->b->pack(S->b->user, d[i].k, &S->sb);
    journal_record(S, d[i].k, mo_sb_str(&S->sb), S->sb.n);
  }
  int fk = 0;
  mo_error e;
  int fs = mo_feed_failure(S->f, &fk, &e);
  if (fs != MO_OK) server_fail(S, fk, fs, e.msg);
  return n;
}

static void on_request(server *S, int src) {
  int want = 0;
  MPI_Recv(&want, 1, MPI_INT, src, TAG_REQUEST, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  int c = chunk(S, want);
  MPI_Send(S->pending + S->next, c, MPI_INT, src, TAG_CHUNK, MPI_COMM_WORLD);
  S->next += c;
  S->outstanding += c;
  if (c == 0) S->open_ranks--;
}

static void on_result(server *S, MPI_Status *ms) {
  int len = 0;
  MPI_Get_count(ms, MPI_CHAR, &len);
  if (len + 1 > S->msgcap) {
    char *m = realloc(S->msg, (size_t)len + 1);
    if (!m) {
      MPI_Recv(NULL, 0, MPI_CHAR, ms->MPI_SOURCE, TAG_RESULT, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      server_fail(S, -1, MO_ENOMEM, "out of memory");
      return;
    }
    S->msg = m;
    S->msgcap = len + 1;
  }
  MPI_Recv(S->msg, len, MPI_CHAR, ms->MPI_SOURCE, TAG_RESULT, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  S->msg[len] = '\0';
  int k = 0, status = 0, used = 0;
  if (sscanf(S->msg, "%d %d %n", &k, &status, &used) < 2 || k < -1 || k >= S->b->ntask) {
    server_fail(S, -1, MO_EINTERNAL, "a rank sent a malformed message");
    return;
  }
  const char *rec = S->msg + used;
  if (k >= 0) S->outstanding--;
  if (status == MO_OK || status == MO_EINTERRUPTED) {
    if (S->b->unpack(S->b->user, k, rec) != 0) {
      char m[128];
      snprintf(m, sizeof m, "rank %d sent a malformed record of task %d", ms->MPI_SOURCE, k);
      server_fail(S, k, MO_EINTERNAL, m);
    } else if (status == MO_OK) {
      journal_record(S, k, rec, strlen(rec));
    }
  } else if (status != MO_FEED_SKIPPED) {
    server_fail(S, k, status, rec);
  }
}

static int serve_messages(server *S) {
  int handled = 0;
  for (;;) {
    int flag = 0;
    MPI_Status ms;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &ms);
    if (!flag) return handled;
    handled = 1;
    if (ms.MPI_TAG == TAG_REQUEST) on_request(S, ms.MPI_SOURCE);
    else on_result(S, &ms);
  }
}

static int serve(const mo_tasks *b, const int *pending, int npending, int size, mo_error *err) {
  server S;
  memset(&S, 0, sizeof S);
  S.b = b;
  S.pending = pending;
  S.npending = npending;
  S.threads_all = size * (b->nthreads < 1 ? 1 : b->nthreads);
  S.open_ranks = size - 1;
  int st = mo_feed_start(&S.f, b, err);
  if (st != MO_OK) { /* the other ranks still need to be told */
    S.stop = 1;
    S.status = st;
    S.ferr = *err;
    S.local_closed = 1;
  }
  double last = mo_now_s(), wait = POLL_MIN_S;
  for (;;) {
    if (S.f) serve_local(&S);
    int handled = serve_messages(&S);
    int took = S.f ? take_local(&S, handled ? 0.0 : wait) : 0;
    wait = handled || took ? POLL_MIN_S : (2 * wait < POLL_MAX_S ? 2 * wait : POLL_MAX_S);
    if (S.local_closed && S.open_ranks == 0 && S.outstanding == 0 && (S.stop || S.next >= S.npending)) break;
    if (b->progress && mo_now_s() - last >= PROGRESS_S) {
      b->progress(b->user);
      last = mo_now_s();
    }
  }
  if (S.f) mo_feed_end(S.f);
  if (b->progress) b->progress(b->user);
  mo_sb_free(&S.sb);
  free(S.msg);
  if (S.status != MO_OK && err) *err = S.ferr;
  return S.status;
}

/* ---- the other ranks ---------------------------------------------------------------- */

typedef struct client {
  const mo_tasks *b;
  mo_feed *f;
  int asked, nomore, init_reported;
  mo_strbuf sb;
} client;

static void send_result(client *C, int k, int status) {
  C->sb.n = 0;
  if (C->sb.s) C->sb.s[0] = '\0';
  mo_sb_printf(&C->sb, "%d %d ", k, status);
  if (status == MO_OK || status == MO_EINTERRUPTED) {
    C->b->pack(C->b->user, k, &C->sb);
  } else if (status != MO_FEED_SKIPPED) {
    int fk = 0;
    mo_error e;
    if (mo_feed_failure(C->f, &fk, &e) != MO_OK && fk == k) mo_sb_printf(&C->sb, "%s", e.msg);
    else mo_sb_printf(&C->sb, "task %d: %s", k, mo_strerror(status));
  }
  if (C->sb.oom) {
    C->sb.n = 0;
    mo_sb_printf(&C->sb, "%d %d out of memory", k, MO_ENOMEM);
  }
  MPI_Send(mo_sb_str(&C->sb), (int)C->sb.n, MPI_CHAR, 0, TAG_RESULT, MPI_COMM_WORLD);
}

static int client_poll_chunk(client *C) {
  int flag = 0;
  MPI_Status ms;
  MPI_Iprobe(0, TAG_CHUNK, MPI_COMM_WORLD, &flag, &ms);
  if (!flag) return 0;
  int n = 0;
  MPI_Get_count(&ms, MPI_INT, &n);
  int *k = malloc((size_t)(n > 0 ? n : 1) * sizeof *k);
  MPI_Recv(k, n, MPI_INT, 0, TAG_CHUNK, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  C->asked = 0;
  if (n == 0) {
    C->nomore = 1;
    mo_feed_close(C->f);
  } else {
    mo_feed_push(C->f, k, n);
  }
  free(k);
  return 1;
}

static void client_report_init(client *C) {
  int fk = 0;
  mo_error e;
  int fs = mo_feed_failure(C->f, &fk, &e);
  if (fs == MO_OK || fk >= 0 || C->init_reported) return;
  C->init_reported = 1;
  C->sb.n = 0;
  mo_sb_printf(&C->sb, "-1 %d rank %d: %s", fs, mo_dist_rank(), e.msg);
  MPI_Send(mo_sb_str(&C->sb), (int)C->sb.n, MPI_CHAR, 0, TAG_RESULT, MPI_COMM_WORLD);
}

static int work(const mo_tasks *b, mo_error *err) {
  client C;
  memset(&C, 0, sizeof C);
  C.b = b;
  int T = b->nthreads < 1 ? 1 : b->nthreads;
  int st = mo_feed_start(&C.f, b, err);
  if (st != MO_OK) { /* take no work: ask once, and say no more */
    C.nomore = 1;
  }
  mo_feed_done d[64];
  for (;;) {
    int busy = C.f ? mo_feed_busy(C.f) : 0;
    if (!C.nomore && !C.asked && busy < PREFETCH_PER_THREAD * T) {
      int want = PREFETCH_PER_THREAD * T - busy;
      MPI_Send(&want, 1, MPI_INT, 0, TAG_REQUEST, MPI_COMM_WORLD);
      C.asked = 1;
    }
    if (!C.f) { /* drain the answer so rank 0 counts this rank as done */
      int want = 0;
      MPI_Send(&want, 1, MPI_INT, 0, TAG_REQUEST, MPI_COMM_WORLD);
      int none = 0;
      MPI_Recv(&none, 0, MPI_INT, 0, TAG_CHUNK, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      break;
    }
    int got = client_poll_chunk(&C);
    /* an answer is due: poll for it quickly only while a thread has nothing to do */
    double wait = got ? 0.0 : !C.asked ? CLIENT_IDLE_S : mo_feed_busy(C.f) < T ? POLL_MIN_S : POLL_MAX_S;
    int n = mo_feed_take(C.f, d, 64, wait);
    for (int i = 0; i < n; ++i) send_result(&C, d[i].k, d[i].status);
    client_report_init(&C);
    if (C.nomore && mo_feed_idle(C.f)) break;
  }
  if (C.f) mo_feed_end(C.f);
  mo_sb_free(&C.sb);
  return MO_OK;
}

/* ---- every rank ---------------------------------------------------------------------- */

/* Rank 0's records of every task, in index order, to every rank. */
static int share_results(const mo_tasks *b, mo_error *err) {
  int rank = mo_dist_rank();
  mo_strbuf sb = {0};
  long n = 0;
  if (rank == 0) {
    for (int k = 0; k < b->ntask; ++k) {
      b->pack(b->user, k, &sb);
      mo_sb_printf(&sb, "\n");
    }
    n = sb.oom ? -1 : (long)sb.n;
  }
  MPI_Bcast(&n, 1, MPI_LONG, 0, MPI_COMM_WORLD);
  if (n < 0) {
    mo_sb_free(&sb);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  char *text = rank == 0 ? sb.s : malloc((size_t)n + 1);
  int bad = text == NULL && n > 0;
  for (long off = 0; off < n; off += BCAST_PIECE) {
    long piece = n - off < BCAST_PIECE ? n - off : BCAST_PIECE;
    MPI_Bcast(text ? text + off : NULL, text ? (int)piece : 0, MPI_CHAR, 0, MPI_COMM_WORLD);
  }
  if (rank != 0 && text) {
    text[n] = '\0';
    char *p = text;
    for (int k = 0; k < b->ntask && !bad; ++k) {
      char *nl = strchr(p, '\n');
      if (!nl) {
        bad = 1;
        break;
      }
      *nl = '\0';
      /* every record restarts the line: a record never holds a newline */
      bad = b->unpack(b->user, k, p) != 0;
      p = nl + 1;
    }
    free(text);
  }
  mo_sb_free(&sb);
  int any = 0;
  MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return any ? mo_fail(err, MO_EINTERNAL, "the results could not be shared between the ranks") : MO_OK;
}

int mo_dist_run(const mo_tasks *b, const int *pending, int npending, mo_error *err) {
  int size = mo_dist_size();
  int st = mo_dist_rank() == 0 ? serve(b, pending, npending, size, err) : work(b, err);
  st = mo_dist_agree(st, err);
  if (st == MO_OK && b->share) st = share_results(b, err);
  return st;
}
