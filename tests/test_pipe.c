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
#include "testutil.h"

enum { NACT = 40, NSRC = 2, NSAMPLE = 20000, BEGIN_EVERY = 3001 };

typedef struct fold {
  uint64_t h;
  long samples, begins;
  int spin;   /* work per sample, to slow this side down */
  double junk; /* the sum of what that work computed, sample by sample */
} fold;

static uint64_t mix(uint64_t h, uint64_t x) {
  h ^= x + 0x9e3779b97f4a7c15u + (h << 6) + (h >> 2);
  return h;
}

static uint64_t bits(double x) {
  uint64_t u;
  memcpy(&u, &x, sizeof u);
  return u;
}

static double burn(int n) {
  double s = 0.0;
  for (int i = 0; i < n; ++i) s += 1.0 / (i + 1.0);
  return s;
}

static void fold_sample(void *ctx, mo_data *d, double t, unsigned flags, const double *v, const double *ps) {
  (void)d;
  fold *f = ctx;
  f->h = mix(mix(f->h, bits(t)), flags);
  for (int a = 0; a < NACT; ++a) f->h = mix(f->h, bits(v[a]));
  for (int s = 0; s < NSRC; ++s) f->h = mix(f->h, bits(ps[s]));
  f->samples++;
  f->junk += burn(f->spin);
}

static void fold_begin(void *ctx, mo_data *d) {
  (void)d;
  fold *f = ctx;
  f->h = mix(f->h, 0xb0b0u + (uint64_t)f->samples);
  f->begins++;
}

/* What feed() or a fold with `spin` sums over NSAMPLE samples. */
static double spun(int spin) {
  double s = 0.0;
  for (int i = 0; i < NSAMPLE; ++i) s += burn(spin);
  return s;
}

/* Feed NSAMPLE samples (and a begin marker every BEGIN_EVERY) to sink, with
 * `spin` work between them. */
static double feed(const mo_sink *sink, int spin) {
  double v[NACT], ps[NSRC], junk = 0.0;
  for (int i = 0; i < NSAMPLE; ++i) {
    if (i % BEGIN_EVERY == 0) sink->begin(sink->ctx, NULL);
    for (int a = 0; a < NACT; ++a) v[a] = 1e-7 * (i + 1) + 1e-9 * a;
    for (int s = 0; s < NSRC; ++s) ps[s] = 1e3 * i - s;
    sink->sample(sink->ctx, NULL, 0.001 * i, (unsigned)(i % 7), v, ps);
    junk += burn(spin);
  }
  return junk;
}

static void through_pipe(const fold *want, int producer_spin, int worker_spin) {
  fold got = {0, 0, 0, worker_spin, 0.0};
  mo_sink inner = {fold_sample, fold_begin, &got};
  mo_pipe *p = NULL;
  CHECK(mo_pipe_start(&inner, NULL, NACT, NSRC, &p) == MO_OK);
  if (!p) return;
  mo_sink s = mo_pipe_sink(p);
  double junk = feed(&s, producer_spin);
  mo_pipe_stop(p);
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
