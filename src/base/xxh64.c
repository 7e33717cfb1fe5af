/* base/xxh64.c: XXH64 (see base/xxh64.h).  Bytes are read as little-endian words whatever the host:
 * one unaligned load on a little-endian host, byte by byte elsewhere. */
#include "base/xxh64.h"

#include <string.h>

#define P1 UINT64_C(0x9E3779B185EBCA87)
#define P2 UINT64_C(0xC2B2AE3D27D4EB4F)
#define P3 UINT64_C(0x165667B19E3779F9)
#define P4 UINT64_C(0x85EBCA77C2B2AE63)
#define P5 UINT64_C(0x27D4EB2F165667C5)

static uint64_t rotl(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
static uint64_t le64(const unsigned char *p) {
  uint64_t v;
  memcpy(&v, p, sizeof v);
  return v;
}

static uint64_t le32(const unsigned char *p) {
  uint32_t v;
  memcpy(&v, p, sizeof v);
  return v;
}
#else
static uint64_t le64(const unsigned char *p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

static uint64_t le32(const unsigned char *p) {
  return (uint64_t)p[0] | (uint64_t)p[1] << 8 | (uint64_t)p[2] << 16 | (uint64_t)p[3] << 24;
}
#endif

static uint64_t lane_round(uint64_t acc, uint64_t lane) { return rotl(acc + lane * P2, 31) * P1; }

static uint64_t merge(uint64_t acc, uint64_t v) { return (acc ^ lane_round(0, v)) * P1 + P4; }

static void stripe(mo_xxh64_state *s, const unsigned char *p) {
  for (int i = 0; i < 4; ++i) s->v[i] = lane_round(s->v[i], le64(p + 8 * i));
}

void mo_xxh64_begin(mo_xxh64_state *s) {
  memset(s, 0, sizeof *s);
  s->v[0] = P1 + P2;
  s->v[1] = P2;
  s->v[2] = 0;
  s->v[3] = (uint64_t)0 - P1;
}

void mo_xxh64_add(mo_xxh64_state *s, const void *data, size_t n) {
  const unsigned char *p = data;
  s->total += n;
  if (s->nbuf > 0) {
    size_t take = 32 - s->nbuf < n ? 32 - s->nbuf : n;
    memcpy(s->buf + s->nbuf, p, take);
    s->nbuf += take;
    p += take;
    n -= take;
    if (s->nbuf < 32) return;
    stripe(s, s->buf);
    s->nbuf = 0;
  }
  for (; n >= 32; p += 32, n -= 32) stripe(s, p);
  memcpy(s->buf, p, n);
  s->nbuf = n;
}

static uint64_t converge(const mo_xxh64_state *s) {
  if (s->total < 32) return P5;
  uint64_t acc = rotl(s->v[0], 1) + rotl(s->v[1], 7) + rotl(s->v[2], 12) + rotl(s->v[3], 18);
  for (int i = 0; i < 4; ++i) acc = merge(acc, s->v[i]);
  return acc;
}

static uint64_t tail(uint64_t acc, const unsigned char *p, size_t n) {
  for (; n >= 8; p += 8, n -= 8) acc = rotl(acc ^ lane_round(0, le64(p)), 27) * P1 + P4;
  if (n >= 4) {
    acc = rotl(acc ^ le32(p) * P1, 23) * P2 + P3;
    p += 4;
    n -= 4;
  }
  for (; n > 0; ++p, --n) acc = rotl(acc ^ *p * P5, 11) * P1;
  return acc;
}

static uint64_t avalanche(uint64_t h) {
  h = (h ^ (h >> 33)) * P2;
  h = (h ^ (h >> 29)) * P3;
  return h ^ (h >> 32);
}

uint64_t mo_xxh64_end(const mo_xxh64_state *s) {
  uint64_t acc = converge(s) + s->total;
  return avalanche(tail(acc, s->buf, s->nbuf));
}

uint64_t mo_xxh64(const void *data, size_t n) {
  mo_xxh64_state s;
  mo_xxh64_begin(&s);
  mo_xxh64_add(&s, data, n);
  return mo_xxh64_end(&s);
}
