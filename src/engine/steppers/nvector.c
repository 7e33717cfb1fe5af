/*
 * engine/steppers/nvector.c: morpho's serial vector operations (see
 * engine/steppers/nvector.h).
 *
 * Every operation computes, element by element, what SUNDIALS 6.4.1's
 * serial vector (src/nvector/serial/nvector_serial.c) computes, with the
 * same special cases, the same summation order and the operands written in
 * the same order (x, y, z, w, id, c are the vectors' arrays, n their length,
 * a, b, c scalars):
 *   linear sum z = a x + b y, first match: in place y += a x when b = 1 and
 *     z is y, x += b y when a = 1 and z is x (as y + x, y - x for a = +-1);
 *     then by the coefficients: a = b = 1: x + y;  a = 1, b = -1: x - y;
 *     a = -1, b = 1: y - x;  a = 1: b y + x;  b = 1: a x + y;
 *     a = -1: b y - x;  b = -1: a x - y;  a = b: a (x + y) (one rounding
 *     fewer than a x + a y);  a = -b: a (x - y);  otherwise a x + b y.
 *   scale z = c x: in place x *= c for every c; otherwise a copy for c = 1,
 *     a negation for c = -1 (which, unlike -1 * x, flips a NaN's sign),
 *     c x for any other c.  The vector-array scale of more than one vector
 *     multiplies always.
 *   fused and vector-array operations fall back to the linear sum and scale
 *     for one or two vectors exactly where SUNDIALS does; a linear
 *     combination is c0 x0 (z *= c0 in place, nothing then for c0 = 1)
 *     followed by z += ci xi in order; "in place" is tested as SUNDIALS
 *     tests it (the vectors, or for vector arrays the array pointers).
 *   reductions sum in index order from +0: dot products, sums of (x w)^2
 *     (masked: only where id > 0), L1 norms; the WRMS norm is
 *     sqrt(sum / n) and the weighted L2 norm sqrt(sum), both 0 when their
 *     argument is <= 0 (SUNRsqrt); max norm, min and min quotient compare as
 *     SUNDIALS does (a NaN never beats the running maximum, nor the running
 *     minimum, but a NaN min quotient is replaced by the next one).
 * Element-wise loops may be vectorised (SSE2 rounds each element as scalar
 * code does); reductions keep their order (several independent sums may run
 * in one pass).  CMakeLists.txt compiles this file with -ffp-contract=off
 * (so that a x + y is never fused into one rounding, even with -march flags
 * that have FMA; x86-64 without -march has none) and with the vectoriser's
 * dynamic cost model (at -O2 GCC 12 vectorises only loops whose trip count
 * it knows); never with -ffast-math.
 * What the language does not fix: when two different NaNs meet in one
 * addition or product, which one comes out is the compiler's choice of
 * operand order (SSE returns the first); the operands are written here as
 * SUNDIALS writes them, which GCC 12 keeps the same at -O0 (Debian's build)
 * and -O2 (tests/test_nvector.c checks both builds), but no standard
 * promises it.  Signalling NaNs (nothing makes them) may come out quieted.
 * Length 0: as SUNDIALS, except that N_VMin of an empty vector (which reads
 * element 0 there) returns BIG_REAL, as a min quotient without a quotient
 * does.
 */
#include "engine/steppers/nvector.h"

#include <math.h>

#include <sundials/sundials_nvector.h>
#include <sundials/sundials_types.h>

#if !defined(SUNDIALS_DOUBLE_PRECISION)
#error "morpho's vector operations are written for SUNDIALS built with double precision"
#endif

typedef sunindextype idx;

#define DATA(v) NV_DATA_S(v)
#define LEN(v) NV_LENGTH_S(v)

/* SUNRsqrt: the square root, or 0 for arguments <= 0 (a NaN goes to sqrt) */
static double guarded_sqrt(double s) { return s <= 0.0 ? 0.0 : sqrt(s); }

/* ---- element-wise kernels (z may be x or y; no other overlap) ------------------- */

static void k_copy(idx n, const double *x, double *z) {
  for (idx i = 0; i < n; ++i) z[i] = x[i];
}

static void k_neg(idx n, const double *x, double *z) {
  for (idx i = 0; i < n; ++i) z[i] = -x[i];
}

static void k_scale(idx n, double c, const double *x, double *z) {
  for (idx i = 0; i < n; ++i) z[i] = c * x[i];
}

static void k_fill(idx n, double c, double *z) {
  for (idx i = 0; i < n; ++i) z[i] = c;
}

static void k_add(idx n, const double *x, const double *y, double *z) {
  for (idx i = 0; i < n; ++i) z[i] = x[i] + y[i];
}

static void k_sub(idx n, const double *x, const double *y, double *z) {
  for (idx i = 0; i < n; ++i) z[i] = x[i] - y[i];
}

/* y += a x in place, with SUNDIALS' axpy forms y + x and y - x for a = +-1 */
static void k_axpy_in(idx n, double a, const double *x, double *y) {
  if (a == 1.0)
    for (idx i = 0; i < n; ++i) y[i] += x[i];
  else if (a == -1.0)
    for (idx i = 0; i < n; ++i) y[i] -= x[i];
  else
    for (idx i = 0; i < n; ++i) y[i] += a * x[i];
}

/* y += a x in place for every a (the fused operations' accumulation) */
static void k_add_scaled(idx n, double a, const double *x, double *y) {
  for (idx i = 0; i < n; ++i) y[i] += a * x[i];
}

/* x *= c in place */
static void k_scale_in(idx n, double c, double *x) {
  for (idx i = 0; i < n; ++i) x[i] *= c;
}

/* z = a x + y */
static void k_axpy(idx n, double a, const double *x, const double *y, double *z) {
  for (idx i = 0; i < n; ++i) z[i] = a * x[i] + y[i];
}

/* z = a x - y */
static void k_axmy(idx n, double a, const double *x, const double *y, double *z) {
  for (idx i = 0; i < n; ++i) z[i] = a * x[i] - y[i];
}

static void k_scaled_sum(idx n, double c, const double *x, const double *y, double *z) {
  for (idx i = 0; i < n; ++i) z[i] = c * (x[i] + y[i]);
}

static void k_scaled_diff(idx n, double c, const double *x, const double *y, double *z) {
  for (idx i = 0; i < n; ++i) z[i] = c * (x[i] - y[i]);
}

static void k_lin(idx n, double a, const double *x, double b, const double *y, double *z) {
  for (idx i = 0; i < n; ++i) z[i] = a * x[i] + b * y[i];
}

/* z = a x + b y with SUNDIALS' cases (file header); z_is_x, z_is_y: z is x, y
 * as SUNDIALS tests it (the vectors, or for vector arrays the arrays) */
static void lin_sum(idx n, double a, const double *x, double b, const double *y, double *z, int z_is_x, int z_is_y) {
  if (b == 1.0 && z_is_y)
    k_axpy_in(n, a, x, z);
  else if (a == 1.0 && z_is_x)
    k_axpy_in(n, b, y, z);
  else if (a == 1.0 && b == 1.0)
    k_add(n, x, y, z);
  else if (a == 1.0 && b == -1.0)
    k_sub(n, x, y, z);
  else if (a == -1.0 && b == 1.0)
    k_sub(n, y, x, z);
  else if (a == 1.0)
    k_axpy(n, b, y, x, z);
  else if (b == 1.0)
    k_axpy(n, a, x, y, z);
  else if (a == -1.0)
    k_axmy(n, b, y, x, z);
  else if (b == -1.0)
    k_axmy(n, a, x, y, z);
  else if (a == b)
    k_scaled_sum(n, a, x, y, z);
  else if (a == -b)
    k_scaled_diff(n, a, x, y, z);
  else
    k_lin(n, a, x, b, y, z);
}

/* ---- reduction kernels (index order) ---------------------------------------------- */

static double r_dot(idx n, const double *x, const double *y) {
  double s = 0.0;
  for (idx i = 0; i < n; ++i) s += x[i] * y[i];
  return s;
}

/* sum of (x w)^2, where id > 0 if id is given */
static double r_wsqr(idx n, const double *x, const double *w, const double *id) {
  double s = 0.0;
  if (id) {
    for (idx i = 0; i < n; ++i)
      if (id[i] > 0.0) {
        double p = x[i] * w[i];
        s += p * p;
      }
  } else {
    for (idx i = 0; i < n; ++i) {
      double p = x[i] * w[i];
      s += p * p;
    }
  }
  return s;
}

/* ---- standard operations ---------------------------------------------------------- */

static void v_linear_sum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z) {
  lin_sum(LEN(x), a, DATA(x), b, DATA(y), DATA(z), z == x, z == y);
}

static void v_const(realtype c, N_Vector z) { k_fill(LEN(z), c, DATA(z)); }

static void v_prod(N_Vector x, N_Vector y, N_Vector z) {
  idx n = LEN(x);
  const double *xd = DATA(x), *yd = DATA(y);
  double *zd = DATA(z);
  for (idx i = 0; i < n; ++i) zd[i] = xd[i] * yd[i];
}

static void v_div(N_Vector x, N_Vector y, N_Vector z) {
  idx n = LEN(x);
  const double *xd = DATA(x), *yd = DATA(y);
  double *zd = DATA(z);
  for (idx i = 0; i < n; ++i) zd[i] = xd[i] / yd[i];
}

/* z = c x with SUNDIALS' cases: in place always a product */
static void scale_one(double c, N_Vector x, N_Vector z) {
  idx n = LEN(x);
  if (z == x)
    k_scale_in(n, c, DATA(x));
  else if (c == 1.0)
    k_copy(n, DATA(x), DATA(z));
  else if (c == -1.0)
    k_neg(n, DATA(x), DATA(z));
  else
    k_scale(n, c, DATA(x), DATA(z));
}

static void v_scale(realtype c, N_Vector x, N_Vector z) { scale_one(c, x, z); }

static void v_abs(N_Vector x, N_Vector z) {
  idx n = LEN(x);
  const double *xd = DATA(x);
  double *zd = DATA(z);
  for (idx i = 0; i < n; ++i) zd[i] = fabs(xd[i]);
}

static void v_inv(N_Vector x, N_Vector z) {
  idx n = LEN(x);
  const double *xd = DATA(x);
  double *zd = DATA(z);
  for (idx i = 0; i < n; ++i) zd[i] = 1.0 / xd[i];
}

static void v_add_const(N_Vector x, realtype b, N_Vector z) {
  idx n = LEN(x);
  const double *xd = DATA(x);
  double *zd = DATA(z);
  for (idx i = 0; i < n; ++i) zd[i] = xd[i] + b;
}

static realtype v_dot_prod(N_Vector x, N_Vector y) { return r_dot(LEN(x), DATA(x), DATA(y)); }

static realtype v_max_norm(N_Vector x) {
  idx n = LEN(x);
  const double *xd = DATA(x);
  double m = 0.0;
  for (idx i = 0; i < n; ++i)
    if (fabs(xd[i]) > m) m = fabs(xd[i]);
  return m;
}

static realtype v_wsqr_sum(N_Vector x, N_Vector w) { return r_wsqr(LEN(x), DATA(x), DATA(w), NULL); }

static realtype v_wsqr_sum_mask(N_Vector x, N_Vector w, N_Vector id) {
  return r_wsqr(LEN(x), DATA(x), DATA(w), DATA(id));
}

static realtype v_wrms_norm(N_Vector x, N_Vector w) { return guarded_sqrt(v_wsqr_sum(x, w) / LEN(x)); }

static realtype v_wrms_norm_mask(N_Vector x, N_Vector w, N_Vector id) {
  return guarded_sqrt(v_wsqr_sum_mask(x, w, id) / LEN(x));
}

static realtype v_min(N_Vector x) {
  idx n = LEN(x);
  const double *xd = DATA(x);
  if (n < 1) return BIG_REAL;
  double m = xd[0];
  for (idx i = 1; i < n; ++i)
    if (xd[i] < m) m = xd[i];
  return m;
}

static realtype v_wl2_norm(N_Vector x, N_Vector w) { return guarded_sqrt(v_wsqr_sum(x, w)); }

static realtype v_l1_norm(N_Vector x) {
  idx n = LEN(x);
  const double *xd = DATA(x);
  double s = 0.0;
  for (idx i = 0; i < n; ++i) s += fabs(xd[i]);
  return s;
}

static void v_compare(realtype c, N_Vector x, N_Vector z) {
  idx n = LEN(x);
  const double *xd = DATA(x);
  double *zd = DATA(z);
  for (idx i = 0; i < n; ++i) zd[i] = fabs(xd[i]) >= c ? 1.0 : 0.0;
}

/* z = 1/x where x != 0 (z keeps its value where x = 0); false if some x = 0 */
static booleantype v_inv_test(N_Vector x, N_Vector z) {
  idx n = LEN(x);
  const double *xd = DATA(x);
  double *zd = DATA(z);
  booleantype none_zero = SUNTRUE;
  for (idx i = 0; i < n; ++i) {
    if (xd[i] == 0.0)
      none_zero = SUNFALSE;
    else
      zd[i] = 1.0 / xd[i];
  }
  return none_zero;
}

/* m_i = 1 where x_i breaks constraint c_i (|c| > 1.5: x c > 0; |c| > 0.5:
 * x c >= 0; c = 0: none), else 0; true if none is broken */
static booleantype v_constr_mask(N_Vector c, N_Vector x, N_Vector m) {
  idx n = LEN(x);
  const double *cd = DATA(c), *xd = DATA(x);
  double *md = DATA(m);
  booleantype all_met = SUNTRUE;
  for (idx i = 0; i < n; ++i) {
    md[i] = 0.0;
    if (cd[i] == 0.0) continue;
    double xc = xd[i] * cd[i];
    double ac = fabs(cd[i]);
    if ((ac > 1.5 && xc <= 0.0) || (ac > 0.5 && xc < 0.0)) {
      md[i] = 1.0;
      all_met = SUNFALSE;
    }
  }
  return all_met;
}

/* the least num_i / den_i over den_i != 0 (BIG_REAL if there is none) */
static realtype v_min_quotient(N_Vector num, N_Vector den) {
  idx n = LEN(num);
  const double *nd = DATA(num), *dd = DATA(den);
  double m = BIG_REAL;
  int first = 1;
  for (idx i = 0; i < n; ++i) {
    if (dd[i] == 0.0) continue;
    double q = nd[i] / dd[i];
    if (first) {
      m = q;
      first = 0;
    } else if (!(m < q)) {
      m = q;
    }
  }
  return m;
}

/* ---- fused operations ------------------------------------------------------------- */

/* The i-th vector of a sum: flat[i], or table[i][col]. */
typedef struct terms {
  N_Vector *flat;
  N_Vector **table;
  int col;
} terms;

static N_Vector term(const terms *t, int i) { return t->table ? t->table[i][t->col] : t->flat[i]; }

/* z = sum c_i X_i over nsum >= 3 terms: c0 X0 (z *= c0 if z is X0 as
 * SUNDIALS tests it, nothing if then c0 = 1), then z += c_i X_i in order */
static void lin_comb(int nsum, const double *c, const terms *X, int first_is_z, N_Vector z) {
  idx n = LEN(z);
  double *zd = DATA(z);
  if (!first_is_z)
    k_scale(n, c[0], DATA(term(X, 0)), zd);
  else if (c[0] != 1.0)
    k_scale_in(n, c[0], zd);
  for (int i = 1; i < nsum; ++i) k_add_scaled(n, c[i], DATA(term(X, i)), zd);
}

static int v_linear_combination(int nvec, realtype *c, N_Vector *X, N_Vector z) {
  if (nvec < 1) return -1;
  if (nvec == 1)
    scale_one(c[0], X[0], z);
  else if (nvec == 2)
    v_linear_sum(c[0], X[0], c[1], X[1], z);
  else
    lin_comb(nvec, c, &(terms){X, NULL, 0}, X[0] == z, z);
  return 0;
}

static int v_scale_add_multi(int nvec, realtype *a, N_Vector x, N_Vector *Y, N_Vector *Z) {
  if (nvec < 1) return -1;
  if (nvec == 1) {
    v_linear_sum(a[0], x, 1.0, Y[0], Z[0]);
    return 0;
  }
  for (int i = 0; i < nvec; ++i)
    if (Y == Z)
      k_add_scaled(LEN(x), a[i], DATA(x), DATA(Y[i]));
    else
      k_axpy(LEN(x), a[i], DATA(x), DATA(Y[i]), DATA(Z[i]));
  return 0;
}

/* d_i = x . Y_i, four sums at a time, each in index order */
static void dots(int nvec, N_Vector x, N_Vector *Y, double *d) {
  idx n = LEN(x);
  const double *xd = DATA(x);
  int i = 0;
  for (; i + 4 <= nvec; i += 4) {
    const double *y0 = DATA(Y[i]), *y1 = DATA(Y[i + 1]), *y2 = DATA(Y[i + 2]), *y3 = DATA(Y[i + 3]);
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    for (idx j = 0; j < n; ++j) {
      s0 += xd[j] * y0[j];
      s1 += xd[j] * y1[j];
      s2 += xd[j] * y2[j];
      s3 += xd[j] * y3[j];
    }
    d[i] = s0;
    d[i + 1] = s1;
    d[i + 2] = s2;
    d[i + 3] = s3;
  }
  for (; i < nvec; ++i) d[i] = r_dot(n, xd, DATA(Y[i]));
}

static int v_dot_prod_multi(int nvec, N_Vector x, N_Vector *Y, realtype *d) {
  if (nvec < 1) return -1;
  dots(nvec, x, Y, d);
  return 0;
}

/* ---- vector array operations -------------------------------------------------------- */

static int v_linear_sum_array(int nvec, realtype a, N_Vector *X, realtype b, N_Vector *Y, N_Vector *Z) {
  if (nvec < 1) return -1;
  if (nvec == 1) {
    v_linear_sum(a, X[0], b, Y[0], Z[0]);
    return 0;
  }
  for (int i = 0; i < nvec; ++i) lin_sum(LEN(Z[i]), a, DATA(X[i]), b, DATA(Y[i]), DATA(Z[i]), Z == X, Z == Y);
  return 0;
}

/* Z_i = c_i X_i over nvec > 1 vectors: always the product (X_i *= c_i if Z is X) */
static void scale_many(int nvec, const double *c, int same_c, N_Vector *X, N_Vector *Z) {
  for (int i = 0; i < nvec; ++i)
    if (X == Z)
      k_scale_in(LEN(X[i]), c[same_c ? 0 : i], DATA(X[i]));
    else
      k_scale(LEN(Z[i]), c[same_c ? 0 : i], DATA(X[i]), DATA(Z[i]));
}

static int v_scale_array(int nvec, realtype *c, N_Vector *X, N_Vector *Z) {
  if (nvec < 1) return -1;
  if (nvec == 1)
    scale_one(c[0], X[0], Z[0]);
  else
    scale_many(nvec, c, 0, X, Z);
  return 0;
}

static int v_const_array(int nvec, realtype c, N_Vector *Z) {
  if (nvec < 1) return -1;
  for (int i = 0; i < nvec; ++i) k_fill(LEN(Z[i]), c, DATA(Z[i]));
  return 0;
}

static int v_wrms_norm_array(int nvec, N_Vector *X, N_Vector *W, realtype *nrm) {
  if (nvec < 1) return -1;
  for (int i = 0; i < nvec; ++i) nrm[i] = v_wrms_norm(X[i], W[i]);
  return 0;
}

static int v_wrms_norm_mask_array(int nvec, N_Vector *X, N_Vector *W, N_Vector id, realtype *nrm) {
  if (nvec < 1) return -1;
  for (int i = 0; i < nvec; ++i) nrm[i] = v_wrms_norm_mask(X[i], W[i], id);
  return 0;
}

/* Z[j][i] = a_j X_i + Y[j][i]; in place (Y[j][i] += a_j X_i) if Z is Y and
 * there is more than one vector (SUNDIALS passes one vector on through
 * arrays of its own, which are never the same) */
static int v_scale_add_multi_array(int nvec, int nsum, realtype *a, N_Vector *X, N_Vector **Y, N_Vector **Z) {
  if (nvec < 1 || nsum < 1) return -1;
  if (nsum == 1) return v_linear_sum_array(nvec, a[0], X, 1.0, Y[0], Z[0]);
  int in_place = nvec > 1 && Y == Z;
  for (int i = 0; i < nvec; ++i)
    for (int j = 0; j < nsum; ++j)
      if (in_place)
        k_add_scaled(LEN(X[i]), a[j], DATA(X[i]), DATA(Y[j][i]));
      else
        k_axpy(LEN(X[i]), a[j], DATA(X[i]), DATA(Y[j][i]), DATA(Z[j][i]));
  return 0;
}

/* Z_j = sum_i c_i X[i][j] */
static int v_linear_combination_array(int nvec, int nsum, realtype *c, N_Vector **X, N_Vector *Z) {
  if (nvec < 1 || nsum < 1) return -1;
  if (nvec == 1) { /* the linear combination of X[i][0] */
    if (nsum == 1)
      scale_one(c[0], X[0][0], Z[0]);
    else if (nsum == 2)
      v_linear_sum(c[0], X[0][0], c[1], X[1][0], Z[0]);
    else
      lin_comb(nsum, c, &(terms){NULL, X, 0}, X[0][0] == Z[0], Z[0]);
    return 0;
  }
  if (nsum == 1) {
    scale_many(nvec, c, 1, X[0], Z);
    return 0;
  }
  if (nsum == 2) return v_linear_sum_array(nvec, c[0], X[0], c[1], X[1], Z);
  for (int j = 0; j < nvec; ++j) lin_comb(nsum, c, &(terms){NULL, X, j}, X[0] == Z, Z[j]);
  return 0;
}

/* ---- the operations table ------------------------------------------------------------ */

static void set_fused(N_Vector_Ops o, int on) {
  o->nvlinearcombination = on ? v_linear_combination : NULL;
  o->nvscaleaddmulti = on ? v_scale_add_multi : NULL;
  o->nvdotprodmulti = on ? v_dot_prod_multi : NULL;
  o->nvlinearsumvectorarray = on ? v_linear_sum_array : NULL;
  o->nvscalevectorarray = on ? v_scale_array : NULL;
  o->nvconstvectorarray = on ? v_const_array : NULL;
  o->nvwrmsnormvectorarray = on ? v_wrms_norm_array : NULL;
  o->nvwrmsnormmaskvectorarray = on ? v_wrms_norm_mask_array : NULL;
  o->nvscaleaddmultivectorarray = on ? v_scale_add_multi_array : NULL;
  o->nvlinearcombinationvectorarray = on ? v_linear_combination_array : NULL;
  /* the single-buffer reduction goes with them, as in N_VEnableFusedOps_Serial */
  o->nvdotprodmultilocal = on ? v_dot_prod_multi : NULL;
}

/* The standard operations and local reductions N_VNew_Serial installs. */
static void set_standard(N_Vector_Ops o) {
  o->nvlinearsum = v_linear_sum;
  o->nvconst = v_const;
  o->nvprod = v_prod;
  o->nvdiv = v_div;
  o->nvscale = v_scale;
  o->nvabs = v_abs;
  o->nvinv = v_inv;
  o->nvaddconst = v_add_const;
  o->nvdotprod = v_dot_prod;
  o->nvmaxnorm = v_max_norm;
  o->nvwrmsnormmask = v_wrms_norm_mask;
  o->nvwrmsnorm = v_wrms_norm;
  o->nvmin = v_min;
  o->nvwl2norm = v_wl2_norm;
  o->nvl1norm = v_l1_norm;
  o->nvcompare = v_compare;
  o->nvinvtest = v_inv_test;
  o->nvconstrmask = v_constr_mask;
  o->nvminquotient = v_min_quotient;
  o->nvdotprodlocal = v_dot_prod;
  o->nvmaxnormlocal = v_max_norm;
  o->nvminlocal = v_min;
  o->nvl1normlocal = v_l1_norm;
  o->nvinvtestlocal = v_inv_test;
  o->nvconstrmasklocal = v_constr_mask;
  o->nvminquotientlocal = v_min_quotient;
  o->nvwsqrsumlocal = v_wsqr_sum;
  o->nvwsqrsummasklocal = v_wsqr_sum_mask;
  /* N_VNew_Serial has the single-buffer dot products on with fused operations off */
  o->nvdotprodmultilocal = v_dot_prod_multi;
}

N_Vector mo_nvector_new(sunindextype n, SUNContext ctx) {
  N_Vector v = N_VNew_Serial(n, ctx);
  if (v) set_standard(v->ops);
  return v;
}

N_Vector mo_nvector_make(int kind, sunindextype n, SUNContext ctx) {
  return kind == MO_NVECTOR_STOCK ? N_VNew_Serial(n, ctx) : mo_nvector_new(n, ctx);
}

int mo_nvector_is_morpho(N_Vector v) { return v && v->ops && v->ops->nvlinearsum == v_linear_sum; }

int mo_nvector_enable_fused(N_Vector v, int on) {
  if (!v || !v->ops) return -1;
  if (!mo_nvector_is_morpho(v)) return N_VEnableFusedOps_Serial(v, on ? SUNTRUE : SUNFALSE);
  set_fused(v->ops, on);
  return 0;
}
