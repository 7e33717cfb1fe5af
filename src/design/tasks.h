/*
 * design/tasks.h: run a batch of independent tasks on every rank x thread,
 * journal each, and return the results by task index.
 *
 * A batch is tasks 0..ntask-1; task k has the global id base + k (or
 * id[k]), the number under which the journal (design/journal.h) records
 * it.  Every rank of an MPI run calls mo_tasks_run with the same batch
 * (the caller builds it the same way from the same scene and settings, so
 * a task's payload, e.g. a grid point or a start point, is known everywhere
 * by its index and never sent).  A task's result lives in the caller's own
 * slot k; pack() writes it as a record (text, see below) and unpack() reads
 * one back into slot k.  The same record goes into the journal and into
 * the messages between ranks, so a resumed or distributed result is the
 * very bits of the one computed here.
 *
 * What runs where: tasks already in the journal are read back, not run;
 * the others are run on nthreads worker threads of every rank (with MPI,
 * design/mpi.c; without, or on one rank, here).  Whatever the layout, each
 * result ends up in its own slot and the caller reduces them in index
 * order, so the outcome does not depend on the number of ranks or threads
 * or on the order in which tasks finish.
 *
 * run() returns MO_OK for a finished task (journaled), MO_EINTERRUPTED for
 * one cut short by the interrupt flag or a time limit (its partial result
 * is kept but not journaled, so a resume runs it again), or another status
 * for an internal failure: the batch then stops handing out tasks and
 * returns the failure of the lowest task index with its message.  (A
 * simulation that fails is not an internal failure: the task finishes with
 * a failed evaluation in its result, counted by the caller.)
 *
 * Records: space-separated tokens, integers in decimal, doubles in C99
 * hex-float notation (%a, exact) or nan:<bits>, strings percent-encoded.
 */
#ifndef MORPHO_DESIGN_TASKS_H
#define MORPHO_DESIGN_TASKS_H

#include <stdint.h>

#include "base/error.h"
#include "base/strbuf.h"
#include "design/journal.h"

/** A batch of independent tasks. */
typedef struct mo_tasks {
  int ntask;           /**< tasks 0..ntask-1 */
  long base;           /**< global id of task k: base + k ... */
  const long *id;      /**< ... or id[k] if not NULL */
  int nthreads;        /**< worker threads per rank (>= 1) */
  int share;           /**< with MPI: every rank gets every result (else rank 0 only) */
  mo_journal *journal; /**< rank 0's journal (NULL: none; ignored on other ranks) */
  void *user;          /**< passed to every callback */
  /** Make worker w's context (in that worker's thread). */
  int (*init)(void *user, int worker, void **ctx, mo_error *err);
  /** Run task k into slot k (see above for the status). */
  int (*run)(void *user, void *ctx, int k, mo_error *err);
  /** Free a worker context (may be NULL). */
  void (*fini)(void *user, void *ctx);
  /** Write slot k as a record. */
  void (*pack)(void *user, int k, mo_strbuf *out);
  /** Read a record into slot k; 0, or -1 if it is malformed. */
  int (*unpack)(void *user, int k, const char *rec);
  /** Called about every 200 ms by rank 0's waiting thread (may be NULL). */
  void (*progress)(void *user);
} mo_tasks;

/** Run the batch (see above).  Every rank returns the same status. */
int mo_tasks_run(const mo_tasks *b, mo_error *err);

/** Global id of task k. */
long mo_tasks_id(const mo_tasks *b, int k);

struct mo_problem;

/**
 * Open the journal at path for a run of kind over P (rank 0 only; NULL
 * path: none), its checksum taken over the scene, the search block and
 * settings (text naming whatever else defines the tasks: seed, starts...).
 * Every rank returns rank 0's status.
 */
int mo_tasks_journal_open(const struct mo_problem *P, const char *kind, const char *settings, const char *path,
                          int resume, mo_journal **out, mo_error *err);

/* ---- records ------------------------------------------------------------------ */

/** Reading a record: a cursor; bad is set by the first malformed token. */
typedef struct mo_rec_in {
  const char *p;
  int bad;
} mo_rec_in;

void mo_rec_int(mo_strbuf *b, long v);
void mo_rec_dbl(mo_strbuf *b, double v);
void mo_rec_dbls(mo_strbuf *b, const double *v, int n);
void mo_rec_str(mo_strbuf *b, const char *s);
long mo_rec_get_int(mo_rec_in *in);
double mo_rec_get_dbl(mo_rec_in *in);
void mo_rec_get_dbls(mo_rec_in *in, double *v, int n);
void mo_rec_get_str(mo_rec_in *in, char *buf, size_t cap);

struct mo_eval;
/** An evaluation (design/problem.h) as record tokens, and back. */
void mo_rec_eval(mo_strbuf *b, const struct mo_eval *e);
void mo_rec_get_eval(mo_rec_in *in, struct mo_eval *e);

/* ---- ranks (design/mpi.c with MORPHO_MPI, else one rank) ------------------------- */

/** Start MPI if the process was launched by mpirun/srun (argc/argv may be changed); else nothing. */
int mo_dist_init(int *argc, char ***argv, mo_error *err);
/** This process's rank and the number of ranks (0 and 1 without MPI). */
int mo_dist_rank(void);
int mo_dist_size(void);
/** Every rank takes rank 0's status and message (collective; a no-op on one rank). */
int mo_dist_agree(int status, mo_error *err);
/** Every rank takes the status and message of the lowest rank that failed, so that a failure
 *  seen by one rank only (a file another node lacks) stops them all alike (collective; a no-op
 *  on one rank).  MO_OK when none failed. */
int mo_dist_agree_any(int status, mo_error *err);
/** Finish MPI (collective), or abort every rank with code after a failure that left them out of step. */
void mo_dist_finalize(void);
void mo_dist_abort(int code);
/** The tasks of b listed in pending (npending of them) on every rank; rank 0 journals. */
int mo_dist_run(const mo_tasks *b, const int *pending, int npending, mo_error *err);

/* ---- the worker threads of one rank (used by mo_tasks_run and design/mpi.c) ------ */

/** Worker threads fed with task indices by the calling thread. */
typedef struct mo_feed mo_feed;

/** A task the workers are done with. */
typedef struct mo_feed_done {
  int k;      /**< task */
  int status; /**< MO_OK, MO_EINTERRUPTED, MO_FEED_SKIPPED or a failure */
} mo_feed_done;

/** Status of a task a worker never ran (the batch stopped after a failure). */
#define MO_FEED_SKIPPED (-1)

int mo_feed_start(mo_feed **out, const mo_tasks *b, mo_error *err);
/** Queue tasks. */
void mo_feed_push(mo_feed *f, const int *k, int n);
/** No more tasks: the workers end when the queue is empty. */
void mo_feed_close(mo_feed *f);
/** Tasks queued or running. */
int mo_feed_busy(mo_feed *f);
/** Stop: queued tasks are reported as skipped, running ones finish. */
void mo_feed_halt(mo_feed *f);
/** Nothing queued, running or waiting to be taken. */
int mo_feed_idle(mo_feed *f);
/** Take up to max finished tasks, waiting at most wait_s for the first; returns how many. */
int mo_feed_take(mo_feed *f, mo_feed_done *out, int max, double wait_s);
/** The first failure of a task (lowest index) or of a worker's start, with its message; MO_OK if none. */
int mo_feed_failure(mo_feed *f, int *k, mo_error *err);
/** Close, join the workers and free. */
void mo_feed_end(mo_feed *f);

#endif
