/*
 * test_pipe.c: the analysis thread's ring (analysis/pipe.h) on synthetic
 * samples.  A sink folds every call it gets (each sample's time, flags,
 * volumes and pressures, and each begin marker with its position) into an
 * order-sensitive hash.  Fed through a pipe, it must end with the hash and
 * the counts of the same calls made inline, in three regimes: a worker
 * slower than the producer (the ring fills: the producer sleeps), a
 * producer slower than the worker (the ring empties: the worker sleeps),
 * and both at full speed.  Run under TSan in CI (.ci/run).
 */
#include <stdint.h>
#include <string.h>

#include "analysis/pipe.h"
#include "testfold.h"
#include "testutil.h"

static void through_pipe(const fold *want, int producer_spin, int worker_spin) {
  fold got = {0, 0, 0, worker_spin, 0.0};
  mo_sink inner = {fold_sample, fold_begin, &got};
  mo_pipe *p = NULL;
  CHECK(mo_pipe_start(&inner, NULL, NACT, NSRC, &p) == MO_OK);
  if (!p) return;
  mo_sink s = mo_pipe_sink(p);
  double junk = feed(&s, producer_spin);
  mo_error err;
  CHECK(mo_pipe_stop(p, &err) == MO_OK);
  /* each side did its work once per sample, in order (the same sums, bit for bit) */
  CHECK(junk == spun(producer_spin) && got.junk == spun(worker_spin));
  CHECK(got.samples == want->samples && got.begins == want->begins);
  CHECK(got.h == want->h);
}

int main(void) {
  TEST_INIT();
  fold want = {0, 0, 0, 0, 0.0};
  mo_sink direct = {fold_sample, fold_begin, &want};
  feed(&direct, 0);
  CHECK(want.samples == NSAMPLE && want.begins == (NSAMPLE + BEGIN_EVERY - 1) / BEGIN_EVERY);
  through_pipe(&want, 0, 2000); /* the worker is the slower side */
  through_pipe(&want, 2000, 0); /* the producer is */
  through_pipe(&want, 0, 0);
  TEST_MAIN_END();
}
