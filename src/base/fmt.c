/* base/fmt.c: the bytes of C's "%.10g" conversion, without the C library's formatter (see base/fmt.h for the method and its bounds). */
#include "base/fmt.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

__extension__ typedef unsigned __int128 u128;

#define G10_DIGITS 10 /* the precision P of %.10g */
#define TEN9 UINT64_C(1000000000) /* 10^(P-1): the smallest P-digit R */
#define TEN10 UINT64_C(10000000000) /* 10^P */
#define LOG10_2_Q18 78913 /* log10(2) 2^18, rounded: the first estimate of X */
#define POW5_64_MAX 27 /* the largest k with 5^k < 2^64 */
#define X_TRIES 3 /* the estimate, then at most two corrections */

/* 5^k, k = 0 .. POW5_64_MAX */
static const uint64_t pow5_64[POW5_64_MAX + 1] = {
    1u, 5u, 25u, 125u, 625u, 3125u, 15625u, 78125u, 390625u, 1953125u, 9765625u, 48828125u, 244140625u,
    1220703125u, 6103515625u, 30517578125u, 152587890625u, 762939453125u, 3814697265625u, 19073486328125u,
    95367431640625u, 476837158203125u, 2384185791015625u, 11920928955078125u, 59604644775390625u,
    298023223876953125u, 1490116119384765625u, 7450580596923828125u};

/* 5^k for 0 <= k <= 9 - MO_FMT_EXACT_XMIN (= 32 < 2^74.4) */
static u128 pow5(int k) {
  return k <= POW5_64_MAX ? pow5_64[k] : (u128)pow5_64[POW5_64_MAX] * pow5_64[k - POW5_64_MAX];
}

/* 10^k rounded to double, k = MO_FMT_EXACT_XMIN .. MO_FMT_EXACT_XMAX + 1: to refine the estimate of X */
static const double pow10_near[MO_FMT_EXACT_XMAX - MO_FMT_EXACT_XMIN + 2] = {
    1e-23, 1e-22, 1e-21, 1e-20, 1e-19, 1e-18, 1e-17, 1e-16, 1e-15, 1e-14, 1e-13, 1e-12, 1e-11, 1e-10, 1e-9,
    1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10,
    1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22, 1e23, 1e24, 1e25, 1e26, 1e27,
    1e28, 1e29, 1e30, 1e31, 1e32, 1e33, 1e34, 1e35, 1e36, 1e37};

/* floor(W) saturated to 64 bits, and whether W rounds up (half to even). */
typedef struct scaled {
  uint64_t floor_w;
  int up;
} scaled;

static uint64_t sat64(u128 v) { return v >> 64 ? UINT64_MAX : (uint64_t)v; }

/* Round n / 2^sh (sh >= 1) half to even. */
static scaled shift_round(u128 n, int sh) {
  scaled r = {0, 0};
  if (sh >= 128) return r; /* W < 1: X was estimated too large */
  u128 q = n >> sh, rem = n - (q << sh), half = (u128)1 << (sh - 1);
  r.floor_w = sat64(q);
  r.up = rem > half || (rem == half && (q & 1));
  return r;
}

/* Round a / b half to even. */
static scaled div_round(u128 a, u128 b) {
  u128 q = a / b, rem = a - q * b;
  scaled r = {sat64(q), 2 * rem > b || (2 * rem == b && (q & 1))};
  return r;
}

/* W = m 2^q 10^(9-X) for MO_FMT_EXACT_XMIN <= X <= MO_FMT_EXACT_XMAX, m in [2^52, 2^53). */
static scaled scale10(uint64_t m, int q, int X) {
  scaled big = {UINT64_MAX, 0}, zero = {0, 0};
  if (X <= G10_DIGITS - 1) { /* W = m 5^t 2^(q+t), m 5^t < 2^127.4 */
    int t = G10_DIGITS - 1 - X;
    u128 n = pow5(t) * m;
    int k = q + t;
    if (k < 0) return shift_round(n, -k);
    if (n >> 64 || k >= 64) return big; /* W >= 2^64: X was estimated too small */
    scaled r = {sat64(n << k), 0};
    return r;
  }
  int s = X - (G10_DIGITS - 1); /* W = m 2^(q-s) / 5^s, numerator < 2^100 when X is right */
  if (q >= s) return q - s > 74 ? big : div_round((u128)m << (q - s), pow5_64[s]);
  return s - q >= 65 ? zero : div_round(m, (u128)pow5_64[s] << (s - q));
}

/* The ten digits R in [1e9, 1e10) and the exponent X of |x| (normal), exactly; 0 outside the exact range. */
static int exact_digits(double ax, uint64_t frac, int biased, uint64_t *R, int *X) {
  if (biased == 0) return 0; /* subnormal: far below 1e-23 */
  uint64_t m = frac | (UINT64_C(1) << 52);
  int q = biased - 1075, e2 = biased - 1023; /* |x| in [2^e2, 2^(e2+1)) */
  int x = e2 >= 0 ? e2 * LOG10_2_Q18 >> 18 : -((-e2 * LOG10_2_Q18 + (1 << 18) - 1) >> 18); /* floor(e2 log10 2) */
  if (x + 1 >= MO_FMT_EXACT_XMIN && x + 1 <= MO_FMT_EXACT_XMAX + 1 && ax >= pow10_near[x + 1 - MO_FMT_EXACT_XMIN]) ++x;
  for (int k = 0; k < X_TRIES; ++k) {
    if (x < MO_FMT_EXACT_XMIN || x > MO_FMT_EXACT_XMAX) return 0;
    scaled w = scale10(m, q, x);
    if (w.floor_w < TEN9) {
      --x;
      continue;
    }
    if (w.floor_w >= TEN10) {
      ++x;
      continue;
    }
    *R = w.floor_w + (uint64_t)w.up;
    *X = x;
    if (*R == TEN10) { /* 9999999999.5.. rounds to 1e10: carry into the exponent */
      *R = TEN9;
      ++*X;
    }
    return 1;
  }
  return 0;
}

/* The same from the C library's exactly rounded "%.9e" (digits and exponent only, so no locale). */
static void libc_digits(double ax, uint64_t *R, int *X) {
  char buf[64];
  snprintf(buf, sizeof buf, "%.9e", ax);
  uint64_t r = 0;
  int n = 0;
  const char *c = buf;
  for (; *c && n < G10_DIGITS; ++c)
    if (*c >= '0' && *c <= '9') {
      r = 10 * r + (uint64_t)(*c - '0');
      ++n;
    }
  const char *e = strchr(c, 'e');
  *R = r;
  *X = e ? (int)strtol(e + 1, NULL, 10) : 0;
}

static char *put_exponent(char *o, int X) {
  *o++ = 'e';
  *o++ = X < 0 ? '-' : '+';
  int a = X < 0 ? -X : X;
  if (a >= 100) *o++ = (char)('0' + a / 100);
  *o++ = (char)('0' + a / 10 % 10);
  *o++ = (char)('0' + a % 10);
  return o;
}

static const char digit_pairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

static void put_pair(char *d, uint32_t two) { memcpy(d, digit_pairs + 2 * two, 2); }

/* The P = 10 digits of R < 1e10, in five pairs (each written as it is found: no array between). */
static void ten_digits(char *d, uint64_t R) {
  uint32_t hi = (uint32_t)(R / 100000000u), lo = (uint32_t)(R % 100000000u);
  put_pair(d, hi);
  put_pair(d + 2, lo / 1000000u);
  put_pair(d + 4, lo / 10000u % 100u);
  put_pair(d + 6, lo / 100u % 100u);
  put_pair(d + 8, lo % 100u);
}

/* C's %g layout of R (P digits) times 10^(X-9): style f for -4 <= X < P, else style e; no trailing zeros.
 * Every copy has a constant length, so none is a call: the digits are copied whole (LAYOUT_COPY bytes)
 * and the end pointer placed after the ones kept; the bytes past the NUL are scratch, within
 * MO_FMT_G10_MAX (the longest write ends 21 bytes after p, at most one sign before it). */
#define LAYOUT_COPY 9 /* the digits after the first, at most */
static size_t layout(char *p, uint64_t R, int X) {
  char d[G10_DIGITS + LAYOUT_COPY + 1];
  memset(d, '0', sizeof d);
  ten_digits(d, R);
  int nd = G10_DIGITS;
  while (nd > 1 && d[nd - 1] == '0') --nd;
  char *o = p;
  if (X >= 0 && X < G10_DIGITS) {
    memcpy(o, d, G10_DIGITS);
    o += X + 1;
    if (nd > X + 1) {
      *o = '.';
      memcpy(o + 1, d + X + 1, LAYOUT_COPY);
      o += nd - X;
    }
  } else if (X >= -4 && X < 0) {
    memcpy(o, "0.000", 5);
    o += 1 - X;
    memcpy(o, d, G10_DIGITS);
    o += nd;
  } else {
    o[0] = d[0];
    o[1] = '.';
    memcpy(o + 2, d + 1, LAYOUT_COPY);
    o += nd > 1 ? nd + 1 : 1;
    o = put_exponent(o, X);
  }
  *o = '\0';
  return (size_t)(o - p);
}

size_t mo_fmt_g10(char *out, double x) {
  uint64_t bits;
  memcpy(&bits, &x, sizeof bits);
  int biased = (int)(bits >> 52 & 0x7ff);
  uint64_t frac = bits & ((UINT64_C(1) << 52) - 1);
  char *p = out;
  if (bits >> 63) *p++ = '-';
  if (biased == 0x7ff) { /* glibc: inf, -inf, nan, -nan */
    memcpy(p, frac ? "nan" : "inf", 4);
    return (size_t)(p - out) + 3;
  }
  if (biased == 0 && frac == 0) {
    memcpy(p, "0", 2);
    return (size_t)(p - out) + 1;
  }
  uint64_t R;
  int X;
  double ax = fabs(x);
  if (!exact_digits(ax, frac, biased, &R, &X)) libc_digits(ax, &R, &X);
  return (size_t)(p - out) + layout(p, R, X);
}

int mo_fmt_g10_exact(double x) {
  uint64_t bits, R;
  int X;
  memcpy(&bits, &x, sizeof bits);
  int biased = (int)(bits >> 52 & 0x7ff);
  uint64_t frac = bits & ((UINT64_C(1) << 52) - 1);
  if (biased == 0x7ff || (biased == 0 && frac == 0)) return 1;
  return exact_digits(fabs(x), frac, biased, &R, &X);
}
