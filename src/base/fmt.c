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

/* floor(log10 |x|) from the binary exponent and the table of powers (may be one too small or large near a power of ten). */
static int estimate_x(double ax, int biased) {
  int e2 = biased - 1023;
  int x = e2 >= 0 ? e2 * LOG10_2_Q18 >> 18 : -((-e2 * LOG10_2_Q18 + (1 << 18) - 1) >> 18);
  if (x + 1 >= MO_FMT_EXACT_XMIN && x + 1 <= MO_FMT_EXACT_XMAX + 1 && ax >= pow10_near[x + 1 - MO_FMT_EXACT_XMIN]) ++x;
  return x;
}

/* The ten digits R in [1e9, 1e10) and the exponent X of |x| (normal), exactly; 0 outside the exact range. */
static int exact_digits(double ax, uint64_t frac, int biased, uint64_t *R, int *X) {
  if (biased == 0) return 0; /* subnormal: far below 1e-23 */
  uint64_t m = frac | (UINT64_C(1) << 52);
  int q = biased - 1075;
  int x = estimate_x(ax, biased);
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

/* ---- the fast path: W in double-double arithmetic --------------------------- */

#define FAST_K_MIN (G10_DIGITS - 1 - MO_FMT_EXACT_XMAX) /* the powers 10^k that W = |x| 10^k takes */
#define FAST_K_MAX (G10_DIGITS - 1 - MO_FMT_EXACT_XMIN)
#define FAST_TIE_GUARD 1e-6 /* |frac(W) - 1/2| below this goes to the exact path (the error is < 1e-15) */
#define VELTKAMP_SPLIT 134217729.0 /* 2^27 + 1: splits a double into two 26-bit halves */

typedef struct dd {
  double hi, lo;
} dd;

/* 10^k = hi + lo within 2^-106 relative, k = FAST_K_MIN .. FAST_K_MAX: hi the nearest double, lo the
 * nearest to the rest, from exact rationals (Python: v = Fraction(10)**k; hi = float(v);
 * lo = float(v - Fraction(hi)); printed with float.hex; abs(v - hi - lo) / v < 2**-106 held for each).
 * test_fmt fails if an entry is off by one ulp. */
static const dd pow10_dd[FAST_K_MAX - FAST_K_MIN + 1] = {
    {0x1.3ce9a36f23c10p-90, -0x1.b788a15d9b30bp-145}, /* 1e-27 */
    {0x1.8c240c4aecb14p-87, -0x1.12b564da80fe7p-141}, /* 1e-26 */
    {0x1.ef2d0f5da7dd9p-84, -0x1.5762be11213e0p-138}, /* 1e-25 */
    {0x1.357c299a88ea7p-80, 0x1.a96249354b394p-134}, /* 1e-24 */
    {0x1.82db34012b251p-77, 0x1.13badb829e079p-131}, /* 1e-23 */
    {0x1.e392010175ee6p-74, -0x1.a7566d9cba769p-128}, /* 1e-22 */
    {0x1.2e3b40a0e9b4fp-70, 0x1.f769fb7e0b75ep-124}, /* 1e-21 */
    {0x1.79ca10c924223p-67, 0x1.75447a5d8e536p-121}, /* 1e-20 */
    {0x1.d83c94fb6d2acp-64, 0x1.a52b31e9e3d07p-119}, /* 1e-19 */
    {0x1.2725dd1d243acp-60, -0x1.7c628066e8ceep-114}, /* 1e-18 */
    {0x1.70ef54646d497p-57, -0x1.db7b2080a3029p-111}, /* 1e-17 */
    {0x1.cd2b297d889bcp-54, 0x1.5b4c2ebe68799p-109}, /* 1e-16 */
    {0x1.203af9ee75616p-50, -0x1.937831647f5a0p-104}, /* 1e-15 */
    {0x1.6849b86a12b9bp-47, 0x1.ea70909833de7p-107}, /* 1e-14 */
    {0x1.c25c268497682p-44, -0x1.ecd79a5a0df95p-99}, /* 1e-13 */
    {0x1.19799812dea11p-40, 0x1.97f27f0f6e886p-96}, /* 1e-12 */
    {0x1.5fd7fe1796495p-37, 0x1.7f7bc7b4d28aap-91}, /* 1e-11 */
    {0x1.b7cdfd9d7bdbbp-34, -0x1.20a5465df8d2cp-88}, /* 1e-10 */
    {0x1.12e0be826d695p-30, -0x1.34674bfabb83bp-84}, /* 1e-9 */
    {0x1.5798ee2308c3ap-27, -0x1.03023df2d4c94p-82}, /* 1e-8 */
    {0x1.ad7f29abcaf48p-24, 0x1.5e1e99483b023p-78}, /* 1e-7 */
    {0x1.0c6f7a0b5ed8dp-20, 0x1.b5a63f9a49c2cp-75}, /* 1e-6 */
    {0x1.4f8b588e368f1p-17, -0x1.ee78183f91e64p-71}, /* 1e-5 */
    {0x1.a36e2eb1c432dp-14, -0x1.6a161e4f765fep-68}, /* 1e-4 */
    {0x1.0624dd2f1a9fcp-10, -0x1.89374bc6a7efap-66}, /* 1e-3 */
    {0x1.47ae147ae147bp-7, -0x1.eb851eb851eb8p-63}, /* 1e-2 */
    {0x1.999999999999ap-4, -0x1.999999999999ap-58}, /* 1e-1 */
    {0x1.0000000000000p+0, 0x0.0p+0}, /* 1e0 */
    {0x1.4000000000000p+3, 0x0.0p+0}, /* 1e1 */
    {0x1.9000000000000p+6, 0x0.0p+0}, /* 1e2 */
    {0x1.f400000000000p+9, 0x0.0p+0}, /* 1e3 */
    {0x1.3880000000000p+13, 0x0.0p+0}, /* 1e4 */
    {0x1.86a0000000000p+16, 0x0.0p+0}, /* 1e5 */
    {0x1.e848000000000p+19, 0x0.0p+0}, /* 1e6 */
    {0x1.312d000000000p+23, 0x0.0p+0}, /* 1e7 */
    {0x1.7d78400000000p+26, 0x0.0p+0}, /* 1e8 */
    {0x1.dcd6500000000p+29, 0x0.0p+0}, /* 1e9 */
    {0x1.2a05f20000000p+33, 0x0.0p+0}, /* 1e10 */
    {0x1.74876e8000000p+36, 0x0.0p+0}, /* 1e11 */
    {0x1.d1a94a2000000p+39, 0x0.0p+0}, /* 1e12 */
    {0x1.2309ce5400000p+43, 0x0.0p+0}, /* 1e13 */
    {0x1.6bcc41e900000p+46, 0x0.0p+0}, /* 1e14 */
    {0x1.c6bf526340000p+49, 0x0.0p+0}, /* 1e15 */
    {0x1.1c37937e08000p+53, 0x0.0p+0}, /* 1e16 */
    {0x1.6345785d8a000p+56, 0x0.0p+0}, /* 1e17 */
    {0x1.bc16d674ec800p+59, 0x0.0p+0}, /* 1e18 */
    {0x1.158e460913d00p+63, 0x0.0p+0}, /* 1e19 */
    {0x1.5af1d78b58c40p+66, 0x0.0p+0}, /* 1e20 */
    {0x1.b1ae4d6e2ef50p+69, 0x0.0p+0}, /* 1e21 */
    {0x1.0f0cf064dd592p+73, 0x0.0p+0}, /* 1e22 */
    {0x1.52d02c7e14af6p+76, 0x1.0000000000000p+23}, /* 1e23 */
    {0x1.a784379d99db4p+79, 0x1.0000000000000p+24}, /* 1e24 */
    {0x1.08b2a2c280291p+83, -0x1.b000000000000p+29}, /* 1e25 */
    {0x1.4adf4b7320335p+86, -0x1.1c00000000000p+32}, /* 1e26 */
    {0x1.9d971e4fe8402p+89, -0x1.8c00000000000p+33}, /* 1e27 */
    {0x1.027e72f1f1281p+93, 0x1.8440000000000p+38}, /* 1e28 */
    {0x1.431e0fae6d721p+96, 0x1.f2a8000000000p+42}, /* 1e29 */
    {0x1.93e5939a08ceap+99, -0x1.215c000000000p+44}, /* 1e30 */
    {0x1.f8def8808b024p+102, 0x1.4b26800000000p+48}, /* 1e31 */
    {0x1.3b8b5b5056e17p+106, -0x1.3107f00000000p+52}, /* 1e32 */
};

/* The rounding error of p = fl(a b): a b = p + e exactly. */
static double product_error(double a, double b, double p) {
#ifdef FP_FAST_FMA
  return fma(a, b, -p);
#else /* Dekker's product of Veltkamp halves (no contraction into an FMA: there is none) */
  double ca = VELTKAMP_SPLIT * a, ah = ca - (ca - a), al = a - ah;
  double cb = VELTKAMP_SPLIT * b, bh = cb - (cb - b), bl = b - bh;
  return ((ah * bh - p) + ah * bl + al * bh) + al * bl;
#endif
}

/* R = round(W) for W = ax 10^(9-x), when W is certainly in (1e9, 1e10 - 1) and not within
 * FAST_TIE_GUARD of a tie; 0 otherwise (the exact path then decides). */
static int fast_digits(double ax, int x, uint64_t *R) {
  const dd *c = &pow10_dd[G10_DIGITS - 1 - x - FAST_K_MIN];
  double p = ax * c->hi;
  double e = product_error(ax, c->hi, p) + ax * c->lo; /* W = p + e, to ~1e-31 relative */
  if (!(p > (double)TEN9 && p < (double)TEN10)) return 0;
  uint64_t r = (uint64_t)p;
  double f = (p - (double)r) + e; /* p - r is exact */
  if (f < 0.0) {
    --r;
    f += 1.0;
  } else if (f >= 1.0) {
    ++r;
    f -= 1.0;
  }
  if (r <= TEN9 || r >= TEN10 - 1 || fabs(f - 0.5) < FAST_TIE_GUARD) return 0;
  *R = r + (f > 0.5);
  return 1;
}

static int fast_path(double ax, int biased, uint64_t *R, int *X) {
  int x = estimate_x(ax, biased);
  if (x < MO_FMT_EXACT_XMIN || x > MO_FMT_EXACT_XMAX || !fast_digits(ax, x, R)) return 0; /* subnormals too */
  *X = x;
  return 1;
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
 * MO_FMT_G10_MAX (the longest write covers the 20 bytes from p, at most one sign before it). */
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

/* The bits of x: its biased exponent and fraction. */
static uint64_t decode(double x, int *biased, uint64_t *frac) {
  uint64_t bits;
  memcpy(&bits, &x, sizeof bits);
  *biased = (int)(bits >> 52 & 0x7ff);
  *frac = bits & ((UINT64_C(1) << 52) - 1);
  return bits;
}

static int is_special(int biased, uint64_t frac) { return biased == 0x7ff || (biased == 0 && frac == 0); }

/* The sign, the specials and zero, then the digits by the paths allowed (fast: the double-double one first). */
static size_t format(char *out, double x, int fast) {
  int biased;
  uint64_t frac, bits = decode(x, &biased, &frac);
  char *p = out;
  if (bits >> 63) *p++ = '-';
  if (biased == 0x7ff) { /* glibc: inf, -inf, nan, -nan */
    memcpy(p, frac ? "nan" : "inf", 4);
    return (size_t)(p - out) + 3;
  }
  if (biased == 0 && frac == 0) { /* +-0 */
    memcpy(p, "0", 2);
    return (size_t)(p - out) + 1;
  }
  uint64_t R;
  int X;
  double ax = fabs(x);
  if (!(fast && fast_path(ax, biased, &R, &X)) && !exact_digits(ax, frac, biased, &R, &X)) libc_digits(ax, &R, &X);
  return (size_t)(p - out) + layout(p, R, X);
}

size_t mo_fmt_g10(char *out, double x) { return format(out, x, 1); }

size_t mo_fmt_g10_without_fast_path(char *out, double x) { return format(out, x, 0); }

int mo_fmt_g10_exact(double x) {
  int biased, X;
  uint64_t frac, R;
  decode(x, &biased, &frac);
  return is_special(biased, frac) || exact_digits(fabs(x), frac, biased, &R, &X);
}

int mo_fmt_g10_fast(double x) {
  int biased, X;
  uint64_t frac, R;
  decode(x, &biased, &frac);
  return !is_special(biased, frac) && fast_path(fabs(x), biased, &R, &X);
}
