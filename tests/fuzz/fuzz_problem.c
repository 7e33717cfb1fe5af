/*
 * fuzz_problem.c: libFuzzer harness of the design-problem loader: the
 * scene's "optimize" and "sweep" blocks (variables, objective, constraints,
 * settings, columns), each input read as both kinds, then an evaluator
 * (per-thread spec and model) made from each problem that loads.
 */
#include <stdint.h>

#include "design/problem.h"
#include "fuzz.h"

static void one(const uint8_t *data, size_t size, mo_problem_kind kind) {
  mo_error err;
  mo_problem *P = NULL;
  if (mo_problem_parse((const char *)data, size, NULL, kind, &P, &err) != MO_OK) return;
  mo_evaluator *E = NULL;
  if (mo_evaluator_make(P, &E, &err) == MO_OK) mo_evaluator_free(E);
  mo_problem_free(P);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (!fuzz_small_enough(data, size)) return 0;
  one(data, size, MO_PROBLEM_OPTIMIZE);
  one(data, size, MO_PROBLEM_SWEEP);
  return 0;
}
