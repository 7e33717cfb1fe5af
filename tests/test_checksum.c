/*
 * test_checksum.c: the manifests' XXH64 (base/xxh64.h) and what it catches.
 *
 *  - Known answers: 16 inputs of 0 to 70 001 bytes (every branch: under 4,
 *    4-7, 8-31 bytes without stripes, whole and partial 32-byte stripes,
 *    chunks of a 64 KB read) against xxhsum -H1 0.8.1, the reference
 *    implementation (printed by it on 2026-12-23 for the bytes
 *    (131 i + 7 floor(i / 8) + 11) mod 256).
 *  - Streaming: the same inputs fed in pieces of 1 to 97 bytes give the
 *    same checksum as at once.
 *  - A committed set's manifest agrees with its files, and one changed
 *    byte (same size) makes mo_outset_check say it disagrees.
 *  - The checksum summed while writing (mo_outset_write) and the read-back
 *    one for a file also written to its stream directly: both manifests
 *    agree with their files.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/outset.h"
#include "base/xxh64.h"
#include "testutil.h"

static const struct {
  size_t n;
  unsigned long long sum;
} known[] = {{0, 0xef46db3751d8e999ULL},     {1, 0xf592c0c7639c4cb6ULL},    {3, 0xff6af2a887678c8eULL},
             {4, 0xd3c3fd52c85826ddULL},     {7, 0xbaa798997a7db723ULL},    {8, 0x3d1582ae0c7220bbULL},
             {15, 0x525b1836418acdc2ULL},    {31, 0x2928f1545666878eULL},   {32, 0xf57633c5ea583b19ULL},
             {33, 0x81271cfb24d97f50ULL},    {63, 0x986f66862e1b68beULL},   {64, 0x89398605997986adULL},
             {100, 0x39c28dfcd21400fcULL},   {1000, 0x212903eea05786e3ULL}, {65536, 0xd8d4974142312a0dULL},
             {70001, 0xce83adf4bf4ce4c5ULL}};
#define NKNOWN (sizeof known / sizeof known[0])
#define MAXN 70001

static void fill(unsigned char *b, size_t n) {
  for (size_t i = 0; i < n; ++i) b[i] = (unsigned char)((i * 131 + (i >> 3) * 7 + 11) & 0xff);
}

static void known_answers(const unsigned char *b) {
  int bad = 0;
  for (size_t k = 0; k < NKNOWN; ++k) {
    unsigned long long got = mo_xxh64(b, known[k].n);
    if (got != known[k].sum) {
      fprintf(stderr, "XXH64 of %zu bytes: %016llx, xxhsum gives %016llx\n", known[k].n, got, known[k].sum);
      bad++;
    }
  }
  printf("known answers: %zu inputs, %d wrong\n", NKNOWN, bad);
  CHECK(bad == 0);
}

static void streaming(const unsigned char *b) {
  int bad = 0;
  for (size_t k = 0; k < NKNOWN; ++k)
    for (size_t piece = 1; piece < 100; piece += 12) {
      mo_xxh64_state s;
      mo_xxh64_begin(&s);
      for (size_t at = 0; at < known[k].n; at += piece)
        mo_xxh64_add(&s, b + at, known[k].n - at < piece ? known[k].n - at : piece);
      bad += mo_xxh64_end(&s) != known[k].sum;
    }
  printf("streamed in pieces of 1-97 bytes: %d wrong\n", bad);
  CHECK(bad == 0);
}

static void tampering(const unsigned char *b) {
  static const char *const names[] = {"data.bin"};
  mo_outset o;
  mo_error err;
  CHECK_OK(mo_outset_begin(&o, "checksum-out", names, 1, NULL, &err), err);
  CHECK_OK(mo_outset_put(&o, 0, (const char *)b, 1000, 1, &err), err);
  CHECK_OK(mo_outset_commit(&o, &err), err);
  CHECK(mo_outset_check("checksum-out", &err) == 1);
  FILE *g = fopen("checksum-out/data.bin", "r+b");
  CHECK(g != NULL);
  if (!g) return;
  fseek(g, 500, SEEK_SET);
  fputc(b[500] ^ 1, g);
  fclose(g);
  int c = mo_outset_check("checksum-out", &err);
  printf("one byte changed: check %d (%s)\n", c, c == -1 ? err.msg : "");
  CHECK(c == -1);
}

/* A set of two files, one written only through mo_outset_write, one also to its stream. */
static void summed_and_read_back(const unsigned char *b) {
  static const char *const names[] = {"summed.bin", "mixed.bin"};
  mo_outset o;
  mo_error err;
  CHECK_OK(mo_outset_begin(&o, "checksum-mixed", names, 2, NULL, &err), err);
  CHECK_OK(mo_outset_put(&o, 0, (const char *)b, 70001, 1, &err), err);
  CHECK_OK(mo_outset_put(&o, 1, (const char *)b, 300, 1, &err), err);
  CHECK(fwrite(b + 300, 1, 700, o.file[1].fp) == 700);
  CHECK(mo_outset_write(&o, 1, b + 1000, 24) == 0);
  CHECK_OK(mo_outset_commit(&o, &err), err);
  int c = mo_outset_check("checksum-mixed", &err);
  printf("summed while written and read back: check %d (%s)\n", c, c == 1 ? "" : err.msg);
  CHECK(c == 1);
}

int main(void) {
  TEST_INIT();
  unsigned char *b = malloc(MAXN);
  CHECK(b != NULL);
  if (b) {
    fill(b, MAXN);
    known_answers(b);
    streaming(b);
    tampering(b);
    summed_and_read_back(b);
  }
  free(b);
  TEST_MAIN_END();
}
