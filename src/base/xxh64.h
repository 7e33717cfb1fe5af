/*
 * base/xxh64.h: the XXH64 checksum (Yann Collet's xxHash, 64-bit variant,
 * seed 0), streamed, written from the published specification
 * (xxhash_spec.md: four 64-bit lanes over 32-byte stripes, then the tail
 * in 8-, 4- and 1-byte steps, then the avalanche).  Its four independent
 * lanes take 8 bytes per multiply; FNV-1a, which the manifests used
 * first, waits a multiply's latency for every byte.
 */
#ifndef MORPHO_BASE_XXH64_H
#define MORPHO_BASE_XXH64_H

#include <stddef.h>
#include <stdint.h>

/** The state of a checksum being streamed (fields private). */
typedef struct mo_xxh64_state {
  uint64_t v[4];
  uint64_t total;
  unsigned char buf[32];
  size_t nbuf;
} mo_xxh64_state;

void mo_xxh64_begin(mo_xxh64_state *s);
void mo_xxh64_add(mo_xxh64_state *s, const void *data, size_t n);
uint64_t mo_xxh64_end(const mo_xxh64_state *s);

/** The checksum of n bytes at once. */
uint64_t mo_xxh64(const void *data, size_t n);

#endif
