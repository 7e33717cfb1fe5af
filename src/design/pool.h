/*
 * design/pool.h: a fixed set of worker threads over numbered tasks.
 *
 * Each worker makes its own context (init), takes task numbers from a
 * shared atomic counter (the only shared mutable state besides the task
 * results the caller stores by task number) and runs them, then frees its
 * context (fini).  Results must be stored by task number, so the outcome
 * does not depend on which worker ran which task or in which order.  The
 * calling thread waits, calling progress() about every 200 ms.
 */
#ifndef MORPHO_POOL_H
#define MORPHO_POOL_H

#include "base/error.h"

/** A pool job. */
typedef struct mo_pool_job {
  int ntasks;   /**< tasks numbered 0..ntasks-1 */
  int nthreads; /**< workers (>= 1) */
  void *user;   /**< passed to every callback */
  /** Make worker w's context; returns a status (the job stops on failure). */
  int (*init)(void *user, int worker, void **ctx, mo_error *err);
  /** Run one task; a non-OK status stops the job after running tasks end. */
  int (*task)(void *user, void *ctx, int task, mo_error *err);
  /** Free a worker context (may be NULL). */
  void (*fini)(void *user, void *ctx);
  /** Called periodically by the waiting thread (may be NULL). */
  void (*progress)(void *user);
} mo_pool_job;

/**
 * Run the job.  Returns MO_OK, or the first failing status (by task number)
 * with its message in err.
 */
int mo_pool_run(mo_pool_job *job, mo_error *err);

#endif
