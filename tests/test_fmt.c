/*
 * test_fmt.c: mo_fmt_g10 against the C library's snprintf("%.10g"), byte
 * for byte, on some 4.5 million doubles:
 *   - random bit patterns (every exponent, subnormals, nan and inf included);
 *   - random values of the magnitudes the scenes write (1e-24 .. 1e12, both signs);
 *   - every power of ten 1e-330 .. 1e310 and 50 neighbours on each side;
 *   - the numbers that round up into the next decade (9.9999999995e k) and neighbours;
 *   - exact ties of the tenth digit, (10 J + 5) 10^(q-1) for 10-digit J (they are
 *     doubles only for -14 <= q <= 8), J = 9999999999 (a tie that carries) among
 *     them, and their neighbours up to 3 ulps away (near-ties);
 *   - subnormals, +-0, the extremes, nan, -nan, inf, -inf.
 * Every value is formatted twice, by mo_fmt_g10 (the double-double fast path
 * first) and without the fast path, and both must match.  The exact 128-bit
 * path must take every x with 1e-23 <= |x| < 1e37 (its stated range), so
 * that the comparison tests it and not the snprintf fall-back; the fast path
 * must decide at least FAST_SHARE_MIN of the scene magnitudes (else it is
 * not the fast path) and no exact tie (those need the exact path).  A
 * formatted number may use bytes past its NUL as scratch, but none at or
 * past MO_FMT_G10_MAX.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "base/fmt.h"
#include "testutil.h"

#define REPORT_MAX 20 /* mismatches printed before the rest are only counted */
#define NEIGHBOURS_POW10 50
#define NEIGHBOURS_TIE 3
#define FAST_SHARE_MIN 0.99 /* of random values: it refuses only within 1e-6 of a tie or the range's ends */

static long compared, mismatched, exact_path, fast_path;

static uint64_t rng_state = 0x9E3779B97F4A7C15u;
static uint64_t rng(void) { /* xorshift64* */
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return rng_state * 2685821657736338717u;
}

static double from_bits(uint64_t u) {
  double x;
  memcpy(&x, &u, sizeof x);
  return x;
}

static void compare(double x) {
  char got[64], want[64];
  memset(got, 'Z', sizeof got);
  size_t n = mo_fmt_g10(got, x);
  int wn = snprintf(want, sizeof want, "%.10g", x);
  int tail_ok = 1;
  for (size_t i = MO_FMT_G10_MAX; i < sizeof got; ++i) tail_ok &= got[i] == 'Z'; /* scratch below it */
  ++compared;
  exact_path += mo_fmt_g10_exact(x);
  fast_path += mo_fmt_g10_fast(x);
  char slow[64];
  memset(slow, 'Z', sizeof slow);
  size_t ns = mo_fmt_g10_without_fast_path(slow, x);
  for (size_t i = MO_FMT_G10_MAX; i < sizeof slow; ++i) tail_ok &= slow[i] == 'Z';
  if (ns != n || strcmp(slow, got)) {
    if (mismatched++ < REPORT_MAX) fprintf(stderr, "%a: the fast path gave '%s', the exact path '%s'\n", x, got, slow);
    return;
  }
  if (n == (size_t)wn && n < MO_FMT_G10_MAX && got[n] == '\0' && !strcmp(got, want) && tail_ok) return;
  if (mismatched++ < REPORT_MAX)
    fprintf(stderr, "mismatch for %a: got '%.*s' (%zu bytes), snprintf '%s'%s\n", x, (int)(n < 63 ? n : 63), got, n, want,
            tail_ok ? "" : " (wrote past MO_FMT_G10_MAX)");
}

static void compare_near(double x, int k) {
  double lo = x, hi = x;
  compare(x);
  for (int i = 0; i < k; ++i) {
    lo = nextafter(lo, -INFINITY);
    hi = nextafter(hi, INFINITY);
    compare(lo);
    compare(hi);
  }
}

static void random_bits(long n) {
  for (long i = 0; i < n; ++i) compare(from_bits(rng()));
}

static void scene_magnitudes(long n) {
  long fast_before = fast_path, in_range = 0;
  for (long i = 0; i < n; ++i) {
    uint64_t u = rng();
    double mant = 1.0 + (double)(u >> 11) * 0x1p-53 * 9.0; /* [1, 10) */
    int k = (int)(u % 37) - 24;                            /* 1e-24 .. 1e12 */
    double x = mant * pow(10.0, k);
    compare(u & 1024 ? -x : x);
    in_range += x >= 1e-23;
  }
  double share = (double)(fast_path - fast_before) / (double)in_range;
  printf("the fast path decided %.6f of the scene magnitudes from 1e-23\n", share);
  CHECK(share >= FAST_SHARE_MIN);
}

static void powers_of_ten(void) {
  for (int k = -330; k <= 310; ++k) {
    char s[32];
    snprintf(s, sizeof s, "1e%d", k);
    compare_near(strtod(s, NULL), NEIGHBOURS_POW10);
    snprintf(s, sizeof s, "9.9999999995e%d", k);
    compare_near(strtod(s, NULL), NEIGHBOURS_TIE);
  }
}

/* (10 J + 5) 10^(q-1) = (2J + 1) 5^q 2^(q-1); for q < 0 it is a double when 5^-q divides 2J + 1. */
static double tie(uint64_t J, int q) {
  uint64_t odd = 2 * J + 1;
  if (q >= 0) {
    uint64_t p = 1;
    for (int i = 0; i < q; ++i) p *= 5;
    return ldexp((double)(odd * p), q - 1);
  }
  uint64_t p = 1;
  for (int i = 0; i < -q; ++i) p *= 5;
  return ldexp((double)(odd / p), q - 1); /* odd is a multiple of p here */
}

static void ties(long per_q) {
  const uint64_t lo = 1000000000u, hi = 9999999999u;
  long not_tie = 0, fast_tie = 0;
  for (int q = -14; q <= 8; ++q) {
    uint64_t p = 1;
    for (int i = 0; i < (q < 0 ? -q : 0); ++i) p *= 5;
    for (long i = 0; i < per_q; ++i) {
      uint64_t J;
      if (i == 0)
        J = hi; /* rounds to even upwards: carries into 1e10 */
      else if (i == 1)
        J = lo;
      else
        J = lo + rng() % (hi - lo + 1);
      if (q < 0) { /* the nearest 2J + 1 that is an odd multiple of 5^-q */
        uint64_t w = (2 * J + 1) / p;
        if (w % 2 == 0) ++w;
        if (w * p < 2 * lo + 1 || w * p > 2 * hi + 1) continue;
        J = (w * p - 1) / 2;
      }
      double t = tie(J, q);
      char s[64]; /* the tie is exact: d.dddddddddd5000...e+XX, 11 significant digits, the last a 5 */
      snprintf(s, sizeof s, "%.30e", t);
      not_tie += !(s[11] == '5' && strspn(s + 12, "0") == 20 && s[32] == 'e');
      fast_tie += mo_fmt_g10_fast(t);
      compare_near(t, NEIGHBOURS_TIE);
      compare_near(-t, 1);
    }
  }
  if (not_tie) fprintf(stderr, "%ld generated ties are not ties\n", not_tie);
  if (fast_tie) fprintf(stderr, "the fast path decided %ld exact ties\n", fast_tie);
  CHECK(not_tie == 0 && fast_tie == 0);
}

static void subnormals_and_specials(long n) {
  for (long i = 0; i < n; ++i) compare(from_bits(rng() & 0x800FFFFFFFFFFFFFu));
  const double special[] = {0.0, -0.0, DBL_MIN, -DBL_MIN, DBL_MAX, -DBL_MAX, DBL_TRUE_MIN, -DBL_TRUE_MIN,
                            INFINITY, -INFINITY, NAN, -NAN, 1.0, -1.0, 0.5, 1e-5, 1e-4, 1e9, 1e10};
  for (size_t i = 0; i < sizeof special / sizeof special[0]; ++i) compare_near(special[i], 2);
  compare(from_bits(0x7FF0000000000001u)); /* a signalling nan */
  compare(from_bits(0xFFF8000000000123u)); /* a negative nan with a payload */
}

/* The exact path covers its stated range: 1e-23 <= |x| < 1e37. */
static void exact_range(long n) {
  long outside = 0;
  for (long i = 0; i < n; ++i) {
    double lx = -23.0 + 60.0 * (double)(rng() >> 11) * 0x1p-53;
    double x = pow(10.0, lx);
    if (x < 1.0000001e-23 || x > 0.999999e37) continue;
    int miss = !mo_fmt_g10_exact(x) + !mo_fmt_g10_exact(-x);
    if (miss && outside < REPORT_MAX) fprintf(stderr, "%a (%.17g) took the fall-back\n", x, x);
    outside += miss;
  }
  if (outside) fprintf(stderr, "%ld values in [1e-23, 1e37) took the snprintf fall-back\n", outside);
  CHECK(outside == 0);
  CHECK(!mo_fmt_g10_exact(1e-30) && !mo_fmt_g10_exact(1e40) && !mo_fmt_g10_exact(DBL_TRUE_MIN));
}

int main(void) {
  random_bits(1000000);
  scene_magnitudes(2000000);
  powers_of_ten();
  ties(8000);
  subnormals_and_specials(200000);
  exact_range(200000);
  printf("%ld values compared with snprintf(\"%%.10g\"), %ld within the exact path's range, %ld by the fast path, %ld mismatches\n",
         compared, exact_path, fast_path, mismatched);
  CHECK(mismatched == 0);
  CHECK(compared > 4000000);
  TEST_MAIN_END();
}
