/*
 * analysis/pipe.c: the analysis thread's ring (method in analysis/pipe.h).
 *
 * Slots are written by the integrator's thread (the producer) and taken by
 * the worker (the consumer) in order.  head counts the slots written and
 * tail the slots taken; each side owns its counter and reads the other's.
 * A side that must wait says so in its flag, then checks its condition
 * again, then sleeps on its condition variable; the other side publishes
 * its counter, then reads the flag, then signals under the lock.  All four
 * accesses are sequentially consistent, so either the sleeper sees the new
 * counter or the waker sees the flag: no wake-up is lost.
 *
 * A pthread call that fails (a lock, a wait, the join: none can with the
 * default attributes unless memory is corrupt) is noted, the first one in
 * failed_call and failed_code, and its side goes on without it: a wait
 * becomes polling of the counters with sched_yield (they are atomic, so
 * the protocol holds), a wake-up signals without the lock, and a join that
 * fails is replaced by waiting for the worker's finished flag, its last
 * store, so that the pipe is freed only after the worker is done with it.
 * The samples still reach the wrapped sink in order, but mo_pipe_stop
 * reports the failure as MO_EINTERNAL with the call's name and error (the
 * library never aborts).
 */
#include "analysis/pipe.h"

#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

enum { SLOT_SAMPLE, SLOT_BEGIN };

struct mo_pipe {
  mo_sink inner;
  mo_data *d;
  int nact, nsrc;
  long slots;            /* ring size */
  size_t width;          /* doubles per slot: t, nact volumes, nsrc pressures */
  double *val;           /* slots x width */
  unsigned *flags;       /* per slot */
  unsigned char *kind;   /* per slot: SLOT_SAMPLE or SLOT_BEGIN */
  atomic_long head;      /* slots written (producer) */
  atomic_long tail;      /* slots taken (worker) */
  atomic_int done;       /* the producer has stopped */
  atomic_int prod_waits; /* the producer sleeps on room */
  atomic_int work_waits; /* the worker sleeps on slots */
  atomic_int finished;   /* the worker has returned from its loop (its last store) */
  atomic_int failed;     /* a pthread call failed: failed_call, failed_code (set once) */
  const char *failed_call;
  int failed_code;
  pthread_mutex_t lock;
  pthread_cond_t room, work;
  pthread_t th;
};

static long held(mo_pipe *p) { return atomic_load(&p->head) - atomic_load(&p->tail); }

/* Note a failed pthread call (rc != 0); returns whether it failed. */
static int failed(mo_pipe *p, const char *call, int rc) {
  if (rc == 0) return 0;
  int none = 0;
  if (atomic_compare_exchange_strong(&p->failed, &none, -1)) {
    p->failed_call = call;
    p->failed_code = rc;
    atomic_store(&p->failed, 1);
  }
  return 1;
}

static void wake(mo_pipe *p, pthread_cond_t *c) {
  int locked = !failed(p, "pthread_mutex_lock", pthread_mutex_lock(&p->lock));
  failed(p, "pthread_cond_signal", pthread_cond_signal(c));
  if (locked) failed(p, "pthread_mutex_unlock", pthread_mutex_unlock(&p->lock));
}

/* Sleep on c under the lock until go(p); by polling when a call fails. */
static void wait_until(mo_pipe *p, pthread_cond_t *c, atomic_int *waits, int (*go)(mo_pipe *)) {
  int locked = !failed(p, "pthread_mutex_lock", pthread_mutex_lock(&p->lock));
  atomic_store(waits, 1);
  while (!go(p)) {
    if (!locked || failed(p, "pthread_cond_wait", pthread_cond_wait(c, &p->lock))) {
      if (locked) failed(p, "pthread_mutex_unlock", pthread_mutex_unlock(&p->lock));
      locked = 0;
      sched_yield();
    }
  }
  atomic_store(waits, 0);
  if (locked) failed(p, "pthread_mutex_unlock", pthread_mutex_unlock(&p->lock));
}

/* ---- the worker ------------------------------------------------------------ */

static int worker_may_go(mo_pipe *p) { return held(p) >= p->slots / 2 || atomic_load(&p->done); }

static void worker_wait(mo_pipe *p) { wait_until(p, &p->work, &p->work_waits, worker_may_go); }

static void take_slot(mo_pipe *p, long i) {
  long s = i % p->slots;
  const double *x = p->val + (size_t)s * p->width;
  if (p->kind[s] == SLOT_BEGIN) {
    if (p->inner.begin) p->inner.begin(p->inner.ctx, p->d);
  } else {
    p->inner.sample(p->inner.ctx, p->d, x[0], p->flags[s], x + 1, x + 1 + p->nact);
  }
}

static void *worker(void *arg) {
  mo_pipe *p = arg;
  long i = atomic_load(&p->tail);
  for (;;) {
    if (i == atomic_load(&p->head)) {
      if (atomic_load(&p->done) && i == atomic_load(&p->head)) break;
      worker_wait(p);
      continue;
    }
    take_slot(p, i);
    atomic_store(&p->tail, ++i);
    if (atomic_load(&p->prod_waits) && held(p) <= p->slots / 2) wake(p, &p->room);
  }
  atomic_store(&p->finished, 1);
  return NULL;
}

/* ---- the producer ----------------------------------------------------------- */

static int producer_may_go(mo_pipe *p) { return held(p) <= p->slots / 2; }

static void producer_wait(mo_pipe *p) { wait_until(p, &p->room, &p->prod_waits, producer_may_go); }

/* The next slot to write (waiting for room), to be published by publish(). */
static long next_slot(mo_pipe *p) {
  if (held(p) >= p->slots) producer_wait(p);
  return atomic_load(&p->head) % p->slots;
}

static void publish(mo_pipe *p) {
  atomic_store(&p->head, atomic_load(&p->head) + 1);
  if (atomic_load(&p->work_waits) && held(p) >= p->slots / 2) wake(p, &p->work);
}

static void pipe_sample(void *ctx, mo_data *d, double t, unsigned flags, const double *v, const double *ps) {
  (void)d;
  mo_pipe *p = ctx;
  long s = next_slot(p);
  double *x = p->val + (size_t)s * p->width;
  x[0] = t;
  memcpy(x + 1, v, (size_t)p->nact * sizeof *v);
  if (p->nsrc > 0) memcpy(x + 1 + p->nact, ps, (size_t)p->nsrc * sizeof *ps);
  p->flags[s] = flags;
  p->kind[s] = SLOT_SAMPLE;
  publish(p);
}

static void pipe_begin(void *ctx, mo_data *d) {
  (void)d;
  mo_pipe *p = ctx;
  long s = next_slot(p);
  p->kind[s] = SLOT_BEGIN;
  publish(p);
}

mo_sink mo_pipe_sink(mo_pipe *p) {
  mo_sink s = {pipe_sample, pipe_begin, p};
  return s;
}

/* ---- start and stop ------------------------------------------------------------ */

static void pipe_free(mo_pipe *p) {
  free(p->val);
  free(p->flags);
  free(p->kind);
  free(p);
}

static long slots_for(size_t width) {
  long n = MO_PIPE_RING_BYTES / (long)(width * sizeof(double));
  return n < MO_PIPE_SLOTS_MIN ? MO_PIPE_SLOTS_MIN : n > MO_PIPE_SLOTS_MAX ? MO_PIPE_SLOTS_MAX : n;
}

int mo_pipe_start(const mo_sink *inner, mo_data *d, int nact, int nsrc, mo_pipe **out) {
  *out = NULL;
  mo_pipe *p = calloc(1, sizeof *p);
  if (!p) return MO_ENOMEM;
  p->inner = *inner;
  p->d = d;
  p->nact = nact;
  p->nsrc = nsrc;
  p->width = 1 + (size_t)nact + (size_t)nsrc;
  p->slots = slots_for(p->width);
  p->val = malloc((size_t)p->slots * p->width * sizeof *p->val);
  p->flags = malloc((size_t)p->slots * sizeof *p->flags);
  p->kind = malloc((size_t)p->slots);
  if (!p->val || !p->flags || !p->kind) {
    pipe_free(p);
    return MO_ENOMEM;
  }
  atomic_init(&p->head, 0);
  atomic_init(&p->tail, 0);
  atomic_init(&p->done, 0);
  atomic_init(&p->prod_waits, 0);
  atomic_init(&p->work_waits, 0);
  atomic_init(&p->finished, 0);
  atomic_init(&p->failed, 0);
  int bad = pthread_mutex_init(&p->lock, NULL) != 0;
  if (!bad && pthread_cond_init(&p->room, NULL) != 0) bad = 2;
  if (!bad && pthread_cond_init(&p->work, NULL) != 0) bad = 3;
  if (!bad && pthread_create(&p->th, NULL, worker, p) != 0) bad = 4;
  if (bad) {
    if (bad > 3) pthread_cond_destroy(&p->work);
    if (bad > 2) pthread_cond_destroy(&p->room);
    if (bad > 1) pthread_mutex_destroy(&p->lock);
    pipe_free(p);
    return MO_EIO;
  }
  *out = p;
  return MO_OK;
}

/* Wait for the worker to finish: its join, or its finished flag if that fails. */
static void join_worker(mo_pipe *p) {
  if (!failed(p, "pthread_join", pthread_join(p->th, NULL))) return;
  while (!atomic_load(&p->finished)) sched_yield();
}

int mo_pipe_stop(mo_pipe *p, mo_error *err) {
  if (!p) return MO_OK;
  atomic_store(&p->done, 1);
  wake(p, &p->work);
  join_worker(p);
  if (p->d) p->d->stats.threaded_passes++;
  failed(p, "pthread_cond_destroy", pthread_cond_destroy(&p->work));
  failed(p, "pthread_cond_destroy", pthread_cond_destroy(&p->room));
  failed(p, "pthread_mutex_destroy", pthread_mutex_destroy(&p->lock));
  int st = MO_OK;
  if (atomic_load(&p->failed) == 1)
    st = mo_fail(err, MO_EINTERNAL, "analysis thread: %s failed (%s)", p->failed_call, strerror(p->failed_code));
  pipe_free(p);
  return st;
}

int mo_pipe_wanted(const mo_model *m, const mo_data *d) { return d->analysis_thread && m->nact >= MO_PIPE_MIN_ACTUATORS; }

int mo_pipe_run(const mo_model *m, mo_data *d, const mo_sink *inner, mo_pipe_run_fn run, mo_error *err) {
  mo_pipe *pipe = NULL;
  if (!mo_pipe_wanted(m, d) || mo_pipe_start(inner, d, m->nact, m->nsrc, &pipe) != MO_OK) return run(m, d, inner, err);
  mo_sink sink = mo_pipe_sink(pipe);
  int st = run(m, d, &sink, err);
  mo_error stop_err;
  int sst = mo_pipe_stop(pipe, &stop_err);
  if (st == MO_OK && sst != MO_OK) st = mo_fail(err, sst, "%s", stop_err.msg);
  return st;
}
