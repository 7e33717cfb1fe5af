/*
 * tests/fuzz/fuzz.h: the one entry point every harness defines.  Built with
 * clang -fsanitize=fuzzer (MORPHO_FUZZ=ON) libFuzzer supplies main(); in the
 * normal build replay.c does, running the harness once on each file named.
 * fuzz_small_enough lets the scene harnesses skip inputs that would generate
 * very many elements (see FUZZ_MAX_ELEMENTS).
 */
#ifndef MORPHO_TESTS_FUZZ_H
#define MORPHO_TESTS_FUZZ_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include <jansson.h>

#include "load/scene.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Most elements a fuzzed scene's patterns and carpet may generate: the loaders
 * are linear in the size (3.5 s for 3.5e5 elements without sanitizers), so
 * large scenes only slow the search for new shapes; their speed is `morpho
 * bench`'s business, their limit (load/pattern.h) the loader's. */
#define FUZZ_MAX_ELEMENTS 4096.0

static inline double fuzz_num(const json_t *o, const char *key, double dflt) {
  const json_t *v = json_object_get(o, key);
  return json_is_number(v) ? fabs(json_number_value(v)) : dflt;
}

/* The elements a pattern or carpet object asks for, roughly (an upper bound's order). */
static inline double fuzz_elements(const json_t *p) {
  double n = fuzz_num(p, "n", 1.0), k = fuzz_num(p, "arity", 2.0), d = fuzz_num(p, "depth", 0.0);
  double grid = fuzz_num(p, "rows", 1.0) * fuzz_num(p, "cols", 1.0) * 4.0;
  double tree = d > 0.0 ? pow(k > 1.0 ? k : 2.0, d > 64.0 ? 64.0 : d) : 0.0;
  return n + grid + tree;
}

/* True if the input (parsed as JSON) generates at most FUZZ_MAX_ELEMENTS; inputs that do not parse pass. */
static inline int fuzz_small_enough(const uint8_t *data, size_t size) {
  json_t *root = json_loadb((const char *)data, size, 0, NULL);
  if (!root) return 1;
  double total = 0.0;
  const json_t *pats = json_object_get(root, "patterns");
  for (size_t i = 0; i < json_array_size(pats); ++i) total += fuzz_elements(json_array_get(pats, i));
  const json_t *carpet = json_object_get(root, "carpet");
  if (json_is_object(carpet)) total += fuzz_elements(carpet);
  json_decref(root);
  return total <= FUZZ_MAX_ELEMENTS;
}

/* Parse a scene input and hand its spec to use (inputs that do not parse, or
 * that would generate very many elements, are skipped). */
static inline void fuzz_with_spec(const uint8_t *data, size_t size, void (*use)(mo_spec *spec)) {
  if (!fuzz_small_enough(data, size)) return;
  mo_error err;
  mo_scene *scene = NULL;
  if (mo_scene_parse((const char *)data, size, NULL, &scene, &err) != MO_OK) return;
  mo_spec *spec = NULL;
  if (mo_scene_spec(scene, &spec, &err) == MO_OK) use(spec);
  mo_scene_free(scene);
}

#endif
