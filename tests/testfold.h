/*
 * testfold.h: helpers of the pipe tests (test_pipe.c, test_pipe_fail.c):
 * a sink that folds every call it gets (each sample's time, flags, volumes
 * and pressures, and each begin marker with its position) into an
 * order-sensitive hash, with work of its own per sample to slow the worker
 * down, and a feed of NSAMPLE synthetic samples (and a begin marker every
 * BEGIN_EVERY) with work between them to slow the producer down.
 */
#ifndef MORPHO_TESTFOLD_H
#define MORPHO_TESTFOLD_H

#include <stdint.h>
#include <string.h>

#include "engine/data.h"

static inline uint64_t mix(uint64_t h, uint64_t x) {
  h ^= x + 0x9e3779b97f4a7c15u + (h << 6) + (h >> 2);
  return h;
}

static inline uint64_t bits(double x) {
  uint64_t u;
  memcpy(&u, &x, sizeof u);
  return u;
}

static inline double burn(int n) {
  double s = 0.0;
  for (int i = 0; i < n; ++i) s += 1.0 / (i + 1.0);
  return s;
}

enum { NACT = 40, NSRC = 2, NSAMPLE = 20000, BEGIN_EVERY = 3001 };

typedef struct fold {
  uint64_t h;
  long samples, begins;
  int spin;   /* work per sample, to slow this side down */
  double junk; /* the sum of what that work computed, sample by sample */
} fold;

static inline void fold_sample(void *ctx, mo_data *d, double t, unsigned flags, const double *v, const double *ps) {
  (void)d;
  fold *f = ctx;
  f->h = mix(mix(f->h, bits(t)), flags);
  for (int a = 0; a < NACT; ++a) f->h = mix(f->h, bits(v[a]));
  for (int s = 0; s < NSRC; ++s) f->h = mix(f->h, bits(ps[s]));
  f->samples++;
  f->junk += burn(f->spin);
}

static inline void fold_begin(void *ctx, mo_data *d) {
  (void)d;
  fold *f = ctx;
  f->h = mix(f->h, 0xb0b0u + (uint64_t)f->samples);
  f->begins++;
}

/* What feed() or a fold with `spin` sums over NSAMPLE samples. */
static inline double spun(int spin) {
  double s = 0.0;
  for (int i = 0; i < NSAMPLE; ++i) s += burn(spin);
  return s;
}

/* Feed NSAMPLE samples (and a begin marker every BEGIN_EVERY) to sink, with
 * `spin` work between them. */
static inline double feed(const mo_sink *sink, int spin) {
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

#endif
