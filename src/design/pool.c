/* pool.c: worker threads over numbered tasks (see design/pool.h). */
#include "design/pool.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct shared {
  mo_pool_job *job;
  atomic_int next;      /* next task number */
  atomic_int stop;      /* a task or an init failed */
  int alive;            /* workers still running (under lock) */
  pthread_mutex_t lock; /* guards alive, for the waiting thread's wake-up */
  pthread_cond_t done;
} shared;

typedef struct worker {
  shared *sh;
  int id;
  int status;       /* first failure of this worker */
  int fail_task;    /* its task number (INT_MAX for init) */
  mo_error err;
  pthread_t th;
} worker;

static void *worker_main(void *arg) {
  worker *w = arg;
  mo_pool_job *job = w->sh->job;
  void *ctx = NULL;
  w->status = job->init ? job->init(job->user, w->id, &ctx, &w->err) : MO_OK;
  w->fail_task = -1;
  if (w->status != MO_OK) {
    atomic_store(&w->sh->stop, 1);
  } else {
    while (!atomic_load(&w->sh->stop)) {
      int t = atomic_fetch_add(&w->sh->next, 1);
      if (t >= job->ntasks) break;
      int st = job->task(job->user, ctx, t, &w->err);
      if (st != MO_OK) {
        w->status = st;
        w->fail_task = t;
        atomic_store(&w->sh->stop, 1);
        break;
      }
    }
  }
  if (job->fini) job->fini(job->user, ctx);
  pthread_mutex_lock(&w->sh->lock);
  w->sh->alive--;
  pthread_cond_signal(&w->sh->done);
  pthread_mutex_unlock(&w->sh->lock);
  return NULL;
}

int mo_pool_run(mo_pool_job *job, mo_error *err) {
  int n = job->nthreads < 1 ? 1 : job->nthreads;
  if (n > job->ntasks && job->ntasks > 0) n = job->ntasks;
  shared sh;
  sh.job = job;
  atomic_init(&sh.next, 0);
  atomic_init(&sh.stop, 0);
  sh.alive = n;
  pthread_mutex_init(&sh.lock, NULL);
  pthread_cond_init(&sh.done, NULL);
  worker *w = calloc((size_t)n, sizeof *w);
  if (!w) {
    pthread_mutex_destroy(&sh.lock);
    pthread_cond_destroy(&sh.done);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  int started = 0;
  for (int i = 0; i < n; ++i) {
    w[i].sh = &sh;
    w[i].id = i;
    if (pthread_create(&w[i].th, NULL, worker_main, &w[i]) != 0) {
      atomic_store(&sh.stop, 1);
      pthread_mutex_lock(&sh.lock);
      sh.alive -= n - i;
      pthread_mutex_unlock(&sh.lock);
      break;
    }
    ++started;
  }
  pthread_mutex_lock(&sh.lock);
  while (sh.alive > 0) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    ts.tv_nsec += 200000000L;
    if (ts.tv_nsec >= 1000000000L) {
      ts.tv_sec += 1;
      ts.tv_nsec -= 1000000000L;
    }
    pthread_cond_timedwait(&sh.done, &sh.lock, &ts);
    if (sh.alive > 0 && job->progress) {
      pthread_mutex_unlock(&sh.lock);
      job->progress(job->user);
      pthread_mutex_lock(&sh.lock);
    }
  }
  pthread_mutex_unlock(&sh.lock);
  for (int i = 0; i < started; ++i) pthread_join(w[i].th, NULL);
  if (job->progress) job->progress(job->user);
  /* report the failure with the lowest task number (init failures first) */
  int st = started < n ? MO_EINTERNAL : MO_OK;
  if (started < n) mo_fail(err, MO_EINTERNAL, "could not start %d worker threads", n);
  int best = -2;
  for (int i = 0; i < started; ++i) {
    if (w[i].status == MO_OK) continue;
    if (best == -2 || w[i].fail_task < w[best].fail_task) best = i;
  }
  if (best >= 0) {
    st = w[best].status;
    if (err) *err = w[best].err;
  }
  free(w);
  pthread_mutex_destroy(&sh.lock);
  pthread_cond_destroy(&sh.done);
  return st;
}
