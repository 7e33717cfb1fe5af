/*
 * fuzz_curve.c: libFuzzer harness of the pressure-volume curve CSV reader
 * (physics/curve.h: header with units, rows, branches of the curve).
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "physics/curve.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  char *text = malloc(size + 1);
  if (!text) return 0;
  memcpy(text, data, size);
  text[size] = '\0';
  mo_error err;
  mo_curve *c = NULL;
  if (mo_curve_parse(text, size, "fuzz.csv", "fuzz", &c, &err) == MO_OK) mo_curve_free(c);
  free(text);
  return 0;
}
