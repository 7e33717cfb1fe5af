/*
 * design/mpi.c: the batch executor over MPI ranks (design/tasks.h), built
 * only with MORPHO_MPI.  All of morpho's MPI calls are here; they go
 * through the table of the MPI module (design/mpi_api.h), which
 * mo_dist_init opens when the process was started by mpirun, so that no
 * other process loads the MPI libraries.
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
 * its workers and sends with MPI_Isend, so no blocking call spins while
 * the workers compute.
 *
 * A rank that dies takes the job down: mpirun then stops every other rank
 * with SIGTERM, and the tool's handler says so before it exits (cli/console.c);
 * the journal keeps the finished tasks for --resume.
 */
#define _GNU_SOURCE /* dladdr */
#include "design/tasks.h"

#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"
#include "base/datadir.h"
#include "base/fsutil.h"
#include "design/mpi_api.h"

#define TAG_REQUEST 1
#define TAG_CHUNK 2
#define TAG_RESULT 3
/* Chunk = remaining / (CHUNK_SPREAD x threads of all ranks): guided
 * self-scheduling (Polychronopoulos & Kuck 1987) uses 1; 2 halves the
 * largest chunk so the 10x cost spread cannot leave one rank with a
 * tail of expensive tasks. */
#define CHUNK_SPREAD 2
/* A rank keeps PREFETCH_PER_THREAD x threads of tasks queued or running,
 * and asks for more as soon as it holds fewer: every thread then has one
 * task running and two waiting, so an answer that takes up to a task's
 * time (rank 0's poll, then this rank's) leaves no thread idle.  With 2
 * per thread, rank 1 of a 2 x 1 S5 sweep waited 0.12-0.14 s for work in
 * 1.1 s (0.4 ms per task, results/DISTRIBUTED.md). */
#define PREFETCH_PER_THREAD 3
/* Rank 0 waits on its own workers between two polls of MPI for
 * POLL_TASK_FRACTION of its mean task time so far (time since the start x
 * threads / tasks finished), within [POLL_MIN_S, POLL_MAX_S]: requests
 * come while the asking rank still holds a task per thread and one more,
 * so the answer is due only after about a task, and polling faster only
 * wakes rank 0's main thread, each wake taking a core from a worker.  At
 * the start, with nothing finished, the interval grows with the time since
 * the start.  Other ranks wake when one of their tasks finishes, and poll
 * for rank 0's answer at POLL_MIN_S while a thread is idle, at the same
 * task fraction while every thread runs and none waits, and not at all
 * while tasks wait (the next finish wakes them). */
#define POLL_TASK_FRACTION 0.5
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

/* The MPI module's table once mo_dist_init has opened it (NULL: one process, no MPI).
 * Set once, by the main thread, before any worker exists; read-only after. */
static const mo_mpi_api *mpi;

static int active(void) { return mpi && mpi->active(); }

/* dlopen path; NULL with err saying why. */
static void *open_at(const char *path, mo_error *err) {
  void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  if (!h) mo_fail(err, MO_EINTERNAL, "the MPI module %s: %s", path, dlerror());
  return h;
}

/* The module: $MORPHO_MPI_MODULE, else lib/morpho/ beside or above the
 * code's own file (the build tree, bin/ or lib/ of an install), else the
 * install prefix's.  NULL with err saying why (or listing what was tried). */
static void *open_module(mo_error *err) {
  const char *env = getenv("MORPHO_MPI_MODULE");
  if (env && *env) return open_at(env, err);
  char dir[4096] = "(the code's folder, unknown)", cand[4400], tried[2048];
  static const char *const rel[] = {"lib/morpho/" MO_MPI_MODULE, "../lib/morpho/" MO_MPI_MODULE, "morpho/" MO_MPI_MODULE};
  if (mo_module_dir((const void *)&mo_dist_init, dir, sizeof dir) == 0)
    for (size_t i = 0; i < sizeof rel / sizeof rel[0]; ++i)
      if (mo_path_join(cand, sizeof cand, dir, rel[i]) == 0 && mo_is_file(cand)) return open_at(cand, err);
  snprintf(tried, sizeof tried, "%.1900s/{lib/morpho,../lib/morpho,morpho}", dir);
#ifdef MORPHO_INSTALL_LIBDIR
  snprintf(cand, sizeof cand, "%s/morpho/%s", MORPHO_INSTALL_LIBDIR, MO_MPI_MODULE);
  if (mo_is_file(cand)) return open_at(cand, err);
  snprintf(tried + strlen(tried), sizeof tried - strlen(tried), ", %s/morpho", MORPHO_INSTALL_LIBDIR);
#endif
  mo_fail(err, MO_EINTERNAL, "started by mpirun, but the MPI module %s is in none of %s (or set MORPHO_MPI_MODULE)",
          MO_MPI_MODULE, tried);
  return NULL;
}

static int load_api(mo_error *err) {
  void *h = open_module(err);
  if (!h) return MO_EINTERNAL;
  mo_mpi_api_fn get = (mo_mpi_api_fn)dlsym(h, MO_MPI_API_SYMBOL);
  const mo_mpi_api *api = get ? get() : NULL;
  if (!api || api->version != MO_MPI_API_VERSION) {
    dlclose(h);
    return mo_fail(err, MO_EINTERNAL, "the MPI module %s is of another morpho (table version %d, expected %d)", MO_MPI_MODULE,
                   api ? api->version : -1, MO_MPI_API_VERSION);
  }
  mpi = api; /* the module stays loaded for the process's life */
  return MO_OK;
}

int mo_dist_init(int *argc, char ***argv, mo_error *err) {
  if (!launched_by_mpirun() || active()) return MO_OK;
  int st = mpi ? MO_OK : load_api(err);
  if (st != MO_OK) return st;
  int r = mpi->init(argc, argv);
  if (r != 0) {
    mpi = NULL;
    return mo_fail(err, MO_EINTERNAL, r < 0 ? "MPI_Init_thread failed"
                                            : "the MPI library offers no thread support (MPI_THREAD_FUNNELED needed)");
  }
  return MO_OK;
}

int mo_dist_rank(void) { return active() ? mpi->rank() : 0; }

int mo_dist_size(void) { return active() ? mpi->size() : 1; }

/* Every rank takes root's status, and its message when it failed. */
static int take_from(int root, int status, mo_error *err) {
  mpi->bcast(&status, 1, MO_MPI_INT, root);
  if (status != MO_OK) {
    mo_error e;
    if (mo_dist_rank() == root) e = err ? *err : (mo_error){"failed on another rank"};
    mpi->bcast(e.msg, MO_ERROR_MAX, MO_MPI_CHAR, root);
    e.msg[MO_ERROR_MAX - 1] = '\0';
    if (err) *err = e;
  }
  return status;
}

int mo_dist_agree(int status, mo_error *err) { return mo_dist_size() < 2 ? status : take_from(0, status, err); }

/* The lowest failing rank r is found as the largest size - r (0: none failed). */
int mo_dist_agree_any(int status, mo_error *err) {
  int size = mo_dist_size();
  if (size < 2) return status;
  int key = status != MO_OK ? size - mo_dist_rank() : 0, top = 0;
  mpi->allreduce_max(&key, &top);
  return top == 0 ? MO_OK : take_from(size - top, status, err);
}

void mo_dist_finalize(void) {
  if (active()) mpi->finalize();
}

void mo_dist_abort(int code) {
  if (active()) mpi->abort(code);
}

/* POLL_TASK_FRACTION of the mean task time of T threads that finished done
 * tasks since t0, within [POLL_MIN_S, POLL_MAX_S]. */
static double poll_interval(double t0, long done, int T) {
  double mean = (mo_now_s() - t0) * (T < 1 ? 1 : T) / (double)(done > 0 ? done : 1);
  double w = POLL_TASK_FRACTION * mean;
  return w < POLL_MIN_S ? POLL_MIN_S : w > POLL_MAX_S ? POLL_MAX_S : w;
}

/* ---- sends that never wait ------------------------------------------------------------ */

/* A blocking MPI_Send waits until the receiver takes the message: Open
 * MPI's shared-memory transport hands a fragment over in place and the
 * send completes when the peer's progress returns it.  So a rank's main
 * thread spun in MPI_Send until the other rank polled (7.6 % of rank 1's
 * samples on a 2 x 1 S5 sweep, taking the core from its worker).  Every
 * message is therefore posted with MPI_Isend from a copy, the copies are
 * freed as tests find their sends complete, and only the end of a run
 * waits for the last of them. */
typedef struct sent {
  void *req;
  char *buf;
} sent;

typedef struct outbox {
  sent *p;
  int n, cap;
} outbox;

static size_t type_size(int type) { return type == MO_MPI_INT ? sizeof(int) : type == MO_MPI_LONG ? sizeof(long) : 1; }

static int outbox_room(outbox *o) {
  if (o->n < o->cap) return 1;
  int cap = o->cap ? 2 * o->cap : 16;
  sent *p = realloc(o->p, (size_t)cap * sizeof *p);
  if (!p) return 0;
  o->p = p;
  o->cap = cap;
  return 1;
}

/* Post a send of a copy of buf; out of memory, a send that waits. */
static void post(outbox *o, const void *buf, int count, int type, int dest, int tag) {
  size_t bytes = (size_t)count * type_size(type);
  char *copy = outbox_room(o) ? malloc(bytes ? bytes : 1) : NULL;
  void *req = NULL;
  if (copy) {
    if (bytes) memcpy(copy, buf, bytes);
    req = mpi->isend(copy, count, type, dest, tag);
  }
  if (!req) {
    free(copy);
    mpi->send(buf, count, type, dest, tag);
    return;
  }
  o->p[o->n++] = (sent){req, copy};
}

static void flush_sends(outbox *o) {
  int k = 0;
  for (int i = 0; i < o->n; ++i) {
    if (mpi->test(o->p[i].req)) free(o->p[i].buf);
    else o->p[k++] = o->p[i];
  }
  o->n = k;
}

/* Wait for every posted send (the receivers are still polling) and free the box. */
static void drain_sends(outbox *o) {
  while (o->n > 0) flush_sends(o);
  free(o->p);
  *o = (outbox){0};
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
  double t0;       /* start of serving */
  long local_done; /* tasks rank 0's own workers finished */
  mo_strbuf sb;
  char *msg;
  int msgcap;
  outbox out;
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
  S->local_done += n;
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
  mpi->recv(&want, 1, MO_MPI_INT, src, TAG_REQUEST);
  int c = chunk(S, want);
  post(&S->out, S->pending + S->next, c, MO_MPI_INT, src, TAG_CHUNK);
  S->next += c;
  S->outstanding += c;
  if (c == 0) S->open_ranks--;
}

static void on_result(server *S, int src, int len) {
  if (len + 1 > S->msgcap) {
    char *m = realloc(S->msg, (size_t)len + 1);
    if (!m) {
      mpi->recv(NULL, 0, MO_MPI_CHAR, src, TAG_RESULT);
      server_fail(S, -1, MO_ENOMEM, "out of memory");
      return;
    }
    S->msg = m;
    S->msgcap = len + 1;
  }
  mpi->recv(S->msg, len, MO_MPI_CHAR, src, TAG_RESULT);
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
      snprintf(m, sizeof m, "rank %d sent a malformed record of task %d", src, k);
      server_fail(S, k, MO_EINTERNAL, m);
    } else if (status == MO_OK) {
      journal_record(S, k, rec, strlen(rec));
    }
  } else if (status != MO_FEED_SKIPPED) {
    server_fail(S, k, status, rec);
  }
}

/* Handles every message waiting; returns how many were requests. */
static int serve_messages(server *S) {
  int requests = 0;
  for (;;) {
    int src = 0, tag = 0, bytes = 0;
    if (!mpi->iprobe(MO_MPI_ANY, MO_MPI_ANY, &src, &tag, &bytes)) return requests;
    if (tag == TAG_REQUEST) {
      on_request(S, src);
      ++requests;
    } else {
      on_result(S, src, bytes);
    }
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
  double last = mo_now_s();
  S.t0 = last;
  for (;;) {
    if (S.f) serve_local(&S);
    int requests = serve_messages(&S);
    flush_sends(&S.out);
    if (S.f) take_local(&S, requests ? 0.0 : poll_interval(S.t0, S.local_done, b->nthreads));
    if (S.local_closed && S.open_ranks == 0 && S.outstanding == 0 && (S.stop || S.next >= S.npending)) break;
    if (b->progress && mo_now_s() - last >= PROGRESS_S) {
      b->progress(b->user);
      last = mo_now_s();
    }
  }
  drain_sends(&S.out);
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
  double t0;
  long done;
  mo_strbuf sb;
  outbox out;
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
  post(&C->out, mo_sb_str(&C->sb), (int)C->sb.n, MO_MPI_CHAR, 0, TAG_RESULT);
}

static int client_poll_chunk(client *C) {
  int src = 0, tag = 0, bytes = 0;
  if (!mpi->iprobe(0, TAG_CHUNK, &src, &tag, &bytes)) return 0;
  int n = bytes / (int)sizeof(int);
  int *k = malloc((size_t)(n > 0 ? n : 1) * sizeof *k);
  mpi->recv(k, n, MO_MPI_INT, 0, TAG_CHUNK);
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
  post(&C->out, mo_sb_str(&C->sb), (int)C->sb.n, MO_MPI_CHAR, 0, TAG_RESULT);
}

static int work(const mo_tasks *b, mo_error *err) {
  client C;
  memset(&C, 0, sizeof C);
  C.b = b;
  C.t0 = mo_now_s();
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
      post(&C.out, &want, 1, MO_MPI_INT, 0, TAG_REQUEST);
      C.asked = 1;
    }
    if (!C.f) { /* drain the answer so rank 0 counts this rank as done */
      int want = 0;
      mpi->send(&want, 1, MO_MPI_INT, 0, TAG_REQUEST);
      int none = 0;
      mpi->recv(&none, 0, MO_MPI_INT, 0, TAG_CHUNK);
      break;
    }
    int got = client_poll_chunk(&C);
    flush_sends(&C.out);
    /* an answer is due: poll for it quickly only while a thread has nothing to do */
    int held = mo_feed_busy(C.f);
    double wait = got                      ? 0.0
                  : !C.asked || held > T ? CLIENT_IDLE_S
                  : held < T             ? POLL_MIN_S
                                         : poll_interval(C.t0, C.done, T);
    int n = mo_feed_take(C.f, d, 64, wait);
    C.done += n;
    for (int i = 0; i < n; ++i) send_result(&C, d[i].k, d[i].status);
    client_report_init(&C);
    if (C.nomore && mo_feed_idle(C.f)) break;
  }
  drain_sends(&C.out);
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
  mpi->bcast(&n, 1, MO_MPI_LONG, 0);
  if (n < 0) {
    mo_sb_free(&sb);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  char *text = rank == 0 ? sb.s : malloc((size_t)n + 1);
  int bad = text == NULL && n > 0;
  for (long off = 0; off < n; off += BCAST_PIECE) {
    long piece = n - off < BCAST_PIECE ? n - off : BCAST_PIECE;
    mpi->bcast(text ? text + off : NULL, text ? (int)piece : 0, MO_MPI_CHAR, 0);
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
  mpi->allreduce_max(&bad, &any);
  return any ? mo_fail(err, MO_EINTERNAL, "the results could not be shared between the ranks") : MO_OK;
}

int mo_dist_run(const mo_tasks *b, const int *pending, int npending, mo_error *err) {
  int size = mo_dist_size();
  int st = mo_dist_rank() == 0 ? serve(b, pending, npending, size, err) : work(b, err);
  st = mo_dist_agree(st, err);
  if (st == MO_OK && b->share) st = share_results(b, err);
  return st;
}
