/*
 * tests/fuzz/fuzz.h: the one entry point every harness defines.  Built with
 * clang -fsanitize=fuzzer (MORPHO_FUZZ=ON) libFuzzer supplies main(); in the
 * normal build replay.c does, running the harness once on each file named.
 */
#ifndef MORPHO_TESTS_FUZZ_H
#define MORPHO_TESTS_FUZZ_H

#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#endif
