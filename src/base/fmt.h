/*
 * base/fmt.h: a fast, locale-free double formatter that writes exactly the
 * bytes of C's "%.10g" conversion (glibc, default rounding mode) for every
 * double, for the tables the library writes (report/series.c).
 *
 * Fast path (most values).  W = |x| 10^(9-X) (below) is computed in
 * double-double arithmetic: 10^(9-X) as hi + lo from a table (within
 * 2^-106 relative; generated from exact rationals, hi the nearest double
 * and lo the nearest to the rest), the product's rounding error exactly
 * by an FMA or Dekker's product.  So W is known to about 1e-31 relative,
 * some 1e-21 absolute, and floor(W) with the fraction f to 1e-15.  When
 * floor(W) lies strictly inside (1e9, 1e10 - 1) and |f - 1/2| >= 1e-6,
 * R = floor(W) + (f > 1/2) is certain; every other value (ties and
 * near-ties, W next to the ends of the range, an estimate of X one off)
 * takes the exact path.
 *
 * Exact path (no error bound to respect).  A finite x != 0 is
 * |x| = m 2^q with integer m < 2^53.  With X = floor(log10 |x|) the ten
 * significant digits are R = round(W), W = |x| 10^(9-X) in [1e9, 1e10),
 * rounded half to even as glibc does (in decimal: the last kept digit even).
 * W is computed exactly in 128-bit integers:
 *   X <= 9, t = 9 - X:  W = m 5^t 2^(q+t); N = m 5^t < 2^53 5^32 < 2^127.4
 *                       for t <= 32, then a shift by -(q+t) bits whose
 *                       remainder decides the rounding exactly;
 *   X > 9,  s = X - 9:  W = m 2^(q-s) / 5^s or m / (5^s 2^(s-q)); the
 *                       numerator is W 5^s < 1e11 5^27 < 2^100 for s <= 27,
 *                       and the division's remainder decides the rounding.
 * X is first estimated from the binary exponent and a table of the powers
 * of ten as doubles, then corrected by one (at most twice) until floor(W)
 * lies in [1e9, 1e10), so the estimate need not be exact; a rounding up to
 * 1e10 carries into X.  So within MO_FMT_EXACT_XMIN <= X <= MO_FMT_EXACT_XMAX
 * (|x| from 1e-23 to just under 1e37) every intermediate fits in 128 bits by
 * the bounds above and the digits are exact.  Outside it (subnormals,
 * extremes) the digits and exponent come from snprintf("%.9e"), which glibc
 * rounds exactly and identically to "%.10g" (both round at 10^(X-9)); only
 * its digits and exponent are read, so the decimal point never depends on
 * the locale.  The layout is C's %g rule: style f when -4 <= X < 10 (after
 * the rounding's carry), style e (exponent of at least two digits)
 * otherwise, trailing zeros and a bare point removed; "-0", "inf", "-inf",
 * "nan" and "-nan" as glibc prints them.
 */
#ifndef MORPHO_BASE_FMT_H
#define MORPHO_BASE_FMT_H

#include <stddef.h>

/** Bytes a formatted number can take, with its NUL ("-1.234567891e-308" is 17). */
#define MO_FMT_G10_MAX 24

/** Decimal exponents X whose digits the 128-bit path computes exactly (see above). */
#define MO_FMT_EXACT_XMIN (-23)
#define MO_FMT_EXACT_XMAX 36

/**
 * Write x as the "%.10g" conversion would, NUL-terminated, into out (at least
 * MO_FMT_G10_MAX bytes); returns the length without the NUL.  The bytes
 * after the NUL, up to MO_FMT_G10_MAX, may be overwritten (scratch).
 */
size_t mo_fmt_g10(char *out, double x);

/** 1 if the exact path formats x without the snprintf fall-back (for the tests). */
int mo_fmt_g10_exact(double x);

/** 1 if the fast path decides x (for the tests). */
int mo_fmt_g10_fast(double x);

/** mo_fmt_g10 by the exact path and the fall-back alone (for the tests: the fast path takes most values). */
size_t mo_fmt_g10_without_fast_path(char *out, double x);

#endif
