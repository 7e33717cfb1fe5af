/*
 * test_pipe_fail.c: the analysis thread's ring (analysis/pipe.h) when its
 * pthread calls fail.  This program defines pthread_cond_wait and
 * pthread_join itself, in front of the C library's (which it calls through
 * dlsym(RTLD_NEXT)), so that each can be made to fail on demand with EINVAL:
 *   - a wait that fails at once (the worker's and the producer's: a worker
 *     slower than the producer fills the ring, a faster one empties it);
 *   - a join that fails after joining, and one that fails without joining
 *     (the pipe must then wait for the worker's own finished flag before it
 *     frees the ring, or the worker would read freed memory).
 * In each case every sample still reaches the wrapped sink in order (the
 * same order-sensitive hash as the samples fed inline, testfold.h), and mo_pipe_stop
 * returns MO_EINTERNAL naming the call; without a failure it returns MO_OK.
 * Not run under TSan (.ci/run), whose own interceptors these replace.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <string.h>

#include "analysis/pipe.h"
#include "testfold.h"
#include "testutil.h"

enum { FAIL_NONE, FAIL_WAIT, FAIL_JOIN_AFTER, FAIL_JOIN_BEFORE };

static atomic_int fail_mode; /* the test's switch (FAIL_*) */

int pthread_cond_wait(pthread_cond_t *c, pthread_mutex_t *m) {
  static int (*real)(pthread_cond_t *, pthread_mutex_t *);
  if (atomic_load(&fail_mode) == FAIL_WAIT) return EINVAL;
  if (!real) *(void **)&real = dlsym(RTLD_NEXT, "pthread_cond_wait");
  return real ? real(c, m) : ENOSYS;
}

int pthread_join(pthread_t th, void **ret) {
  static int (*real)(pthread_t, void **);
  if (atomic_load(&fail_mode) == FAIL_JOIN_BEFORE) return EINVAL;
  if (!real) *(void **)&real = dlsym(RTLD_NEXT, "pthread_join");
  int rc = real ? real(th, ret) : ENOSYS;
  return atomic_load(&fail_mode) == FAIL_JOIN_AFTER ? EINVAL : rc;
}

static void case_of(const fold *want, int mode, const char *call, int producer_spin, int worker_spin) {
  fold got = {0, 0, 0, worker_spin, 0.0};
  mo_sink inner = {fold_sample, fold_begin, &got};
  mo_pipe *p = NULL;
  CHECK(mo_pipe_start(&inner, NULL, NACT, NSRC, &p) == MO_OK);
  if (!p) return;
  atomic_store(&fail_mode, mode);
  mo_sink s = mo_pipe_sink(p);
  feed(&s, producer_spin);
  mo_error err;
  mo_error_clear(&err);
  int st = mo_pipe_stop(p, &err);
  atomic_store(&fail_mode, FAIL_NONE);
  CHECK(got.samples == want->samples && got.begins == want->begins && got.h == want->h);
  if (mode == FAIL_NONE) {
    CHECK(st == MO_OK);
  } else {
    CHECK(st == MO_EINTERNAL);
    CHECK(strstr(err.msg, call) != NULL);
    printf("mode %d: %s\n", mode, err.msg);
  }
}

int main(void) {
  TEST_INIT();
  fold want = {0, 0, 0, 0, 0.0};
  mo_sink direct = {fold_sample, fold_begin, &want};
  feed(&direct, 0);
  case_of(&want, FAIL_NONE, "", 0, 500);
  case_of(&want, FAIL_WAIT, "pthread_cond_wait", 0, 500); /* the producer waits for room */
  case_of(&want, FAIL_WAIT, "pthread_cond_wait", 500, 0); /* the worker waits for samples */
  case_of(&want, FAIL_JOIN_AFTER, "pthread_join", 0, 0);
  case_of(&want, FAIL_JOIN_BEFORE, "pthread_join", 0, 200);
  TEST_MAIN_END();
}
