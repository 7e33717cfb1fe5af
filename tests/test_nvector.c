/*
 * test_nvector.c: morpho's vector operations (engine/steppers/nvector.h)
 * against SUNDIALS' serial vector, bit for bit.
 *
 * 1. The table: a vector of mo_nvector_new is a serial vector (its ID,
 *    array pointer and length); every slot of its operations table is
 *    empty exactly where N_VNew_Serial's is, every arithmetic slot is
 *    morpho's and every utility slot (clone, destroy, length, buffers,
 *    print, the all-reduce) SUNDIALS' own, with fused operations off and on;
 *    clones carry the table; mo_nvector_make(MO_NVECTOR_STOCK) and
 *    mo_nvector_enable_fused on a stock vector give SUNDIALS' tables.
 * 2. Every operation, called through SUNDIALS' generic N_V* functions on a
 *    pool of vectors of each kind with the same contents, at lengths 0, 1,
 *    2, 3, 5, 8, 17, 64 and 1001, on random data (magnitudes 2^-20..2^20,
 *    exact zeros) and on data with NaN, +-inf, -0, subnormals and values
 *    near overflow; coefficients 0, -0, +-1, a = b, a = -b, 1e-300, NaN and
 *    inf, every pair of them for the linear sums; outputs that alias an
 *    input (z = x, z = y, x = y; for the arrays the same array or the same
 *    vectors in another array).  After each call the whole pool and the
 *    returned values must be the same bytes (memcmp).  Fused and array
 *    operations are checked with fused operations on (morpho's against
 *    SUNDIALS') and off (SUNDIALS' generic fallbacks over either vector's
 *    standard operations).  NaNs in the data are the processor's default
 *    NaN, the one invalid operations make, so that NaNs of two encodings
 *    meet only where a negation or fabs has flipped one (the scale by -1
 *    inside the fallbacks); which one comes out there is the compiler's
 *    operand order, which nvector.c writes as SUNDIALS does (its header):
 *    CI runs this test in the optimised and in the -O0 sanitizer build.
 *    N_VMin at length 0 is skipped (SUNDIALS reads element 0 there).
 * 3. End to end: problems/fig4-metachrony.json (cvode-bdf, dense) and
 *    problems/chain-64.json (cvode-bdf, band), and the array with
 *    cvode-adams, arkode-erk, arkode-dirk and ida, simulated with morpho's
 *    vector and with the stock one (mo_data.nvector, checked on the
 *    stepper's state vector): the recorded trace, the final state, the
 *    solver's counters, every metric, the series and the summary (without
 *    its wall time) must be the same bytes.
 * Runtime: about 2 s of CPU, most of it the 64-actuator chain (twice).
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <sundials/sundials_context.h>

#include "engine/steppers/nvector.h"
#include "engine/steppers/sunglue.h"
#include "run/run.h"
#include "testutil.h"

/* ---- 1. the operations table --------------------------------------------------- */

typedef void (*any_fn)(void);
#define NSLOT ((int)(sizeof(struct _generic_N_Vector_Ops) / sizeof(any_fn)))

static any_fn slot(const struct _generic_N_Vector_Ops *o, int i) {
  any_fn f;
  memcpy(&f, (const char *)o + (size_t)i * sizeof f, sizeof f);
  return f;
}

/* the slots that are not arithmetic: SUNDIALS' own in morpho's vector */
static int utility_slot(int i) {
  static const size_t util[] = {
      offsetof(struct _generic_N_Vector_Ops, nvgetvectorid),     offsetof(struct _generic_N_Vector_Ops, nvclone),
      offsetof(struct _generic_N_Vector_Ops, nvcloneempty),      offsetof(struct _generic_N_Vector_Ops, nvdestroy),
      offsetof(struct _generic_N_Vector_Ops, nvspace),           offsetof(struct _generic_N_Vector_Ops, nvgetarraypointer),
      offsetof(struct _generic_N_Vector_Ops, nvgetdevicearraypointer),
      offsetof(struct _generic_N_Vector_Ops, nvsetarraypointer), offsetof(struct _generic_N_Vector_Ops, nvgetcommunicator),
      offsetof(struct _generic_N_Vector_Ops, nvgetlength),       offsetof(struct _generic_N_Vector_Ops, nvgetlocallength),
      offsetof(struct _generic_N_Vector_Ops, nvdotprodmultiallreduce),
      offsetof(struct _generic_N_Vector_Ops, nvbufsize),         offsetof(struct _generic_N_Vector_Ops, nvbufpack),
      offsetof(struct _generic_N_Vector_Ops, nvbufunpack),       offsetof(struct _generic_N_Vector_Ops, nvprint),
      offsetof(struct _generic_N_Vector_Ops, nvprintfile)};
  for (size_t k = 0; k < sizeof util / sizeof util[0]; ++k)
    if (util[k] == (size_t)i * sizeof(any_fn)) return 1;
  return 0;
}

/* mine against stock slot by slot; returns the number of morpho's slots */
static int compare_tables(N_Vector mine, N_Vector stock) {
  int own = 0;
  for (int i = 0; i < NSLOT; ++i) {
    any_fn m = slot(mine->ops, i), s = slot(stock->ops, i);
    CHECK((m == NULL) == (s == NULL));
    if (!m) continue;
    if (utility_slot(i)) {
      CHECK(m == s);
    } else {
      if (m == s) fprintf(stderr, "operations slot %d is still SUNDIALS' own\n", i);
      CHECK(m != s);
      ++own;
    }
  }
  return own;
}

static void test_table(SUNContext ctx) {
  const sunindextype n = 7;
  N_Vector mine = mo_nvector_new(n, ctx), stock = N_VNew_Serial(n, ctx);
  CHECK(mine && stock);
  if (!mine || !stock) return;
  CHECK(N_VGetVectorID(mine) == SUNDIALS_NVEC_SERIAL);
  CHECK(N_VGetArrayPointer(mine) == NV_DATA_S(mine) && NV_DATA_S(mine) != NULL);
  CHECK(N_VGetLength(mine) == n);
  CHECK(mo_nvector_is_morpho(mine) && !mo_nvector_is_morpho(stock));
  int own_plain = compare_tables(mine, stock);
  CHECK(own_plain == 29); /* 19 standard operations, 9 local reductions, the single-buffer dot products */
  CHECK(mo_nvector_enable_fused(mine, 1) == 0 && N_VEnableFusedOps_Serial(stock, SUNTRUE) == 0);
  CHECK(compare_tables(mine, stock) == own_plain + 10); /* 3 fused, 7 vector-array operations */
  N_Vector clone = N_VClone(mine);
  CHECK(clone && !memcmp(clone->ops, mine->ops, sizeof *mine->ops) && N_VGetLength(clone) == n);
  N_VDestroy(clone);
  CHECK(mo_nvector_enable_fused(mine, 0) == 0 && N_VEnableFusedOps_Serial(stock, SUNFALSE) == 0);
  CHECK(compare_tables(mine, stock) == own_plain - 1); /* off also clears the single-buffer dot products */
  N_Vector made = mo_nvector_make(MO_NVECTOR_STOCK, n, ctx), fresh = N_VNew_Serial(n, ctx);
  CHECK(made && fresh && !memcmp(made->ops, fresh->ops, sizeof *made->ops));
  CHECK(mo_nvector_enable_fused(made, 1) == 0 && N_VEnableFusedOps_Serial(fresh, SUNTRUE) == 0);
  CHECK(made && fresh && !memcmp(made->ops, fresh->ops, sizeof *made->ops));
  CHECK(mo_nvector_enable_fused(NULL, 1) == -1);
  N_VDestroy(made);
  N_VDestroy(fresh);
  N_VDestroy(mine);
  N_VDestroy(stock);
}

/* ---- 2. the operations, bit for bit ---------------------------------------------- */

#define POOL 24   /* vectors in each pool */
#define NOUT 16   /* returned values per call */
#define CONSTR 22 /* the pool vector holding constraint codes */
#define MASK 23   /* the pool vector holding an id mask */

static SUNContext ctx;
static N_Vector pool_stock[POOL], pool_mine[POOL];
static double master[POOL][1001];
static sunindextype len;
static long cases, mismatches;
static uint64_t rng = 0x9e3779b97f4a7c15u;

static uint64_t next_u64(void) { /* splitmix64 */
  uint64_t z = (rng += 0x9e3779b97f4a7c15u);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
  return z ^ (z >> 31);
}

static double uniform(void) { return (double)(next_u64() >> 11) / 9007199254740992.0; }

static double default_nan(void) { /* x86's default NaN: what 0/0 and inf - inf make */
  uint64_t bits = 0xfff8000000000000u;
  double d;
  memcpy(&d, &bits, sizeof d);
  return d;
}

static double special(void) {
  const double s[] = {default_nan(), INFINITY, -INFINITY, -0.0, 0.0, 4.9e-324, -2.2e-310, 1.7e308, -1.6e308, 1.0};
  return s[next_u64() % (sizeof s / sizeof s[0])];
}

static double value(int specials) {
  if (specials && next_u64() % 6 == 0) return special();
  if (next_u64() % 8 == 0) return 0.0;
  double m = 2.0 * uniform() - 1.0;
  return ldexp(m, (int)(next_u64() % 41) - 20);
}

static void fill_master(int specials) {
  const double codes[] = {0.0, 1.0, -1.0, 2.0, -2.0, 0.5, -0.7, 1.5, 1.7};
  const double ids[] = {0.0, 1.0, -1.0, 0.5, -0.0};
  for (int k = 0; k < POOL; ++k)
    for (sunindextype i = 0; i < len; ++i) {
      if (k == CONSTR)
        master[k][i] = codes[next_u64() % (sizeof codes / sizeof codes[0])];
      else if (k == MASK)
        master[k][i] = ids[next_u64() % (sizeof ids / sizeof ids[0])];
      else
        master[k][i] = value(specials);
    }
}

static void reset_pools(void) {
  for (int k = 0; k < POOL && len > 0; ++k) {
    memcpy(NV_DATA_S(pool_stock[k]), master[k], (size_t)len * sizeof(double));
    memcpy(NV_DATA_S(pool_mine[k]), master[k], (size_t)len * sizeof(double));
  }
}

/* One call's arguments: coefficients, vector indices, counts. */
typedef struct tcase {
  double a, b;
  const double *coef; /* nvec or nsum coefficients */
  int i, j, k;        /* vector indices (meaning per operation) */
  int nvec, nsum;
  int alias;          /* operation-specific aliasing pattern */
} tcase;

typedef void (*op_fn)(N_Vector *v, const tcase *c, double *out);

static void report(const char *name, const tcase *c, const char *what, int k, sunindextype i, double s, double m) {
  if (++mismatches > 25) return;
  fprintf(stderr,
          "%s: length %ld, a %a b %a i %d j %d k %d nvec %d nsum %d alias %d: %s %d element %ld: stock %a, morpho %a\n",
          name, (long)len, c->a, c->b, c->i, c->j, c->k, c->nvec, c->nsum, c->alias, what, k, (long)i, s, m);
}

/* Run op on both pools from the same contents; everything must be the same bytes. */
static void check(const char *name, op_fn op, const tcase *c) {
  double out_s[NOUT], out_m[NOUT];
  memset(out_s, 0, sizeof out_s);
  memset(out_m, 0, sizeof out_m);
  reset_pools();
  op(pool_stock, c, out_s);
  op(pool_mine, c, out_m);
  ++cases;
  int bad = 0;
  for (int k = 0; k < NOUT && !bad; ++k)
    if (memcmp(&out_s[k], &out_m[k], sizeof(double))) {
      report(name, c, "returned value", k, 0, out_s[k], out_m[k]);
      bad = 1;
    }
  for (int k = 0; k < POOL && len > 0 && !bad; ++k) {
    const double *s = NV_DATA_S(pool_stock[k]), *m = NV_DATA_S(pool_mine[k]);
    if (!memcmp(s, m, (size_t)len * sizeof(double))) continue;
    sunindextype i = 0;
    while (!memcmp(&s[i], &m[i], sizeof(double))) ++i;
    report(name, c, "vector", k, i, s[i], m[i]);
    bad = 1;
  }
  CHECK(!bad);
}

/* -NAN: the default NaN's encoding (sign set), as in the data */
static const double coefs[] = {0.0, -0.0, 1.0, -1.0, 2.5, -2.5, 0.3, 1e-300, 3.0, -NAN, INFINITY};
#define NCOEF ((int)(sizeof coefs / sizeof coefs[0]))

/* (x, y, z) index patterns of z = f(x, y): distinct, z = x, z = y, x = y, all one */
static const int alias3[][3] = {{0, 1, 2}, {0, 1, 0}, {0, 1, 1}, {0, 0, 2}, {0, 0, 0}};
#define NALIAS3 ((int)(sizeof alias3 / sizeof alias3[0]))

/* -- standard operations and local reductions -- */

static void op_linear_sum(N_Vector *v, const tcase *c, double *o) { (void)o; N_VLinearSum(c->a, v[c->i], c->b, v[c->j], v[c->k]); }
static void op_const(N_Vector *v, const tcase *c, double *o) { (void)o; N_VConst(c->a, v[c->k]); }
static void op_prod(N_Vector *v, const tcase *c, double *o) { (void)o; N_VProd(v[c->i], v[c->j], v[c->k]); }
static void op_div(N_Vector *v, const tcase *c, double *o) { (void)o; N_VDiv(v[c->i], v[c->j], v[c->k]); }
static void op_scale(N_Vector *v, const tcase *c, double *o) { (void)o; N_VScale(c->a, v[c->i], v[c->k]); }
static void op_abs(N_Vector *v, const tcase *c, double *o) { (void)o; N_VAbs(v[c->i], v[c->k]); }
static void op_inv(N_Vector *v, const tcase *c, double *o) { (void)o; N_VInv(v[c->i], v[c->k]); }
static void op_add_const(N_Vector *v, const tcase *c, double *o) { (void)o; N_VAddConst(v[c->i], c->a, v[c->k]); }
static void op_compare(N_Vector *v, const tcase *c, double *o) { (void)o; N_VCompare(c->a, v[c->i], v[c->k]); }
static void op_dot(N_Vector *v, const tcase *c, double *o) { o[0] = N_VDotProd(v[c->i], v[c->j]); o[1] = N_VDotProdLocal(v[c->i], v[c->j]); }
static void op_max_norm(N_Vector *v, const tcase *c, double *o) { o[0] = N_VMaxNorm(v[c->i]); o[1] = N_VMaxNormLocal(v[c->i]); }
static void op_min(N_Vector *v, const tcase *c, double *o) { o[0] = N_VMin(v[c->i]); o[1] = N_VMinLocal(v[c->i]); }
static void op_l1(N_Vector *v, const tcase *c, double *o) { o[0] = N_VL1Norm(v[c->i]); o[1] = N_VL1NormLocal(v[c->i]); }
static void op_wnorms(N_Vector *v, const tcase *c, double *o) {
  o[0] = N_VWrmsNorm(v[c->i], v[c->j]);
  o[1] = N_VWL2Norm(v[c->i], v[c->j]);
  o[2] = N_VWSqrSumLocal(v[c->i], v[c->j]);
  o[3] = N_VWrmsNormMask(v[c->i], v[c->j], v[c->k]);
  o[4] = N_VWSqrSumMaskLocal(v[c->i], v[c->j], v[c->k]);
}
static void op_inv_test(N_Vector *v, const tcase *c, double *o) {
  o[0] = c->alias ? N_VInvTestLocal(v[c->i], v[c->k]) : N_VInvTest(v[c->i], v[c->k]);
}
static void op_constr_mask(N_Vector *v, const tcase *c, double *o) {
  o[0] = c->alias ? N_VConstrMaskLocal(v[CONSTR], v[c->i], v[c->k]) : N_VConstrMask(v[CONSTR], v[c->i], v[c->k]);
}
static void op_min_quotient(N_Vector *v, const tcase *c, double *o) {
  o[0] = N_VMinQuotient(v[c->i], v[c->j]);
  o[1] = N_VMinQuotientLocal(v[c->i], v[c->j]);
}

static void check_standard(void) {
  for (int p = 0; p < NCOEF; ++p)
    for (int q = 0; q < NCOEF; ++q)
      for (int s = 0; s < NALIAS3; ++s)
        check("N_VLinearSum", op_linear_sum, &(tcase){coefs[p], coefs[q], NULL, alias3[s][0], alias3[s][1], alias3[s][2], 0, 0, s});
  for (int s = 0; s < NALIAS3; ++s) {
    tcase c = {0, 0, NULL, alias3[s][0], alias3[s][1], alias3[s][2], 0, 0, s};
    check("N_VProd", op_prod, &c);
    check("N_VDiv", op_div, &c);
    c.k = MASK; /* the id mask */
    check("N_VWrmsNorm and the weighted sums", op_wnorms, &c);
    c.j = 1 + s; /* other weights */
    check("N_VWrmsNorm and the weighted sums", op_wnorms, &c);
    check("N_VDotProd", op_dot, &c);
    check("N_VMinQuotient", op_min_quotient, &c);
  }
  for (int p = 0; p < NCOEF; ++p)
    for (int inplace = 0; inplace < 2; ++inplace) {
      tcase c = {coefs[p], 0, NULL, 3, 0, inplace ? 3 : 4, 0, 0, inplace};
      check("N_VConst", op_const, &c);
      check("N_VScale", op_scale, &c);
      check("N_VAddConst", op_add_const, &c);
      check("N_VCompare", op_compare, &c);
    }
  for (int inplace = 0; inplace < 2; ++inplace)
    for (int local = 0; local < 2; ++local)
      for (int x = 0; x < POOL; x += 5) {
        tcase c = {0, 0, NULL, x, (x + 1) % POOL, inplace ? x : 4, 0, 0, local};
        check("N_VAbs", op_abs, &c);
        check("N_VInv", op_inv, &c);
        check("N_VInvTest", op_inv_test, &c);
        check("N_VConstrMask", op_constr_mask, &c);
        if (!local) {
          check("N_VMaxNorm", op_max_norm, &c);
          check("N_VL1Norm", op_l1, &c);
          if (len > 0) check("N_VMin", op_min, &c);
        }
      }
}

/* -- fused and vector-array operations -- */

/* nvec coefficients from coefs, starting at s, so that every value comes first somewhere */
static const double *coef_run(int s, double *buf, int n) {
  for (int i = 0; i < n; ++i) buf[i] = coefs[(s + 3 * i) % NCOEF];
  return buf;
}

static void op_lincomb(N_Vector *v, const tcase *c, double *o) {
  N_Vector X[8];
  for (int i = 0; i < c->nvec; ++i) X[i] = v[c->i + i];
  /* alias: 0 z separate, 1 z = X[0], 2 z = X[last] */
  N_Vector z = c->alias == 0 ? v[c->k] : c->alias == 1 ? X[0] : X[c->nvec - 1];
  o[0] = N_VLinearCombination(c->nvec, (double *)c->coef, X, z);
}

static void op_scale_add_multi(N_Vector *v, const tcase *c, double *o) {
  N_Vector Y[8], Z[8];
  for (int i = 0; i < c->nvec; ++i) {
    Y[i] = v[1 + i];
    Z[i] = c->alias == 2 ? Y[i] : v[10 + i];
  }
  if (c->alias == 3) Z[0] = v[0]; /* overwrites x */
  o[0] = N_VScaleAddMulti(c->nvec, (double *)c->coef, v[0], Y, c->alias == 1 ? Y : Z);
}

static void op_dot_multi(N_Vector *v, const tcase *c, double *o) {
  N_Vector Y[12];
  for (int i = 0; i < c->nvec; ++i) Y[i] = v[(c->i + i) % 12]; /* may include x = v[0] */
  o[0] = N_VDotProdMulti(c->nvec, v[0], Y, o + 1);
  double loc[12] = {0};
  o[13] = N_VDotProdMultiLocal(c->nvec > 2 ? 2 : c->nvec, v[0], Y, loc);
  o[14] = loc[0];
  o[15] = loc[1];
}

static void op_linear_sum_array(N_Vector *v, const tcase *c, double *o) {
  N_Vector X[4], Y[4], Z[4];
  for (int i = 0; i < c->nvec; ++i) {
    X[i] = v[i];
    Y[i] = v[4 + i];
    Z[i] = c->alias == 3 ? X[i] : v[8 + i];
  }
  /* alias: 0 separate, 1 Z is the array X, 2 Z is the array Y, 3 Z holds X's vectors */
  N_Vector *ZZ = c->alias == 1 ? X : c->alias == 2 ? Y : Z;
  o[0] = N_VLinearSumVectorArray(c->nvec, c->a, X, c->b, Y, ZZ);
}

static void op_scale_array(N_Vector *v, const tcase *c, double *o) {
  N_Vector X[4], Z[4];
  for (int i = 0; i < c->nvec; ++i) {
    X[i] = v[i];
    Z[i] = c->alias == 2 ? X[i] : v[8 + i];
  }
  o[0] = N_VScaleVectorArray(c->nvec, (double *)c->coef, X, c->alias == 1 ? X : Z);
  o[1] = N_VConstVectorArray(c->nvec, c->coef[0], Z);
}

static void op_wrms_array(N_Vector *v, const tcase *c, double *o) {
  N_Vector X[4], W[4];
  for (int i = 0; i < c->nvec; ++i) {
    X[i] = v[i];
    W[i] = c->alias ? X[i] : v[4 + i];
  }
  o[0] = N_VWrmsNormVectorArray(c->nvec, X, W, o + 1);
  o[5] = N_VWrmsNormMaskVectorArray(c->nvec, X, W, v[MASK], o + 6);
}

static void op_scale_add_multi_array(N_Vector *v, const tcase *c, double *o) {
  N_Vector X[3], Yv[3][3], Zv[3][3], *Y[3], *Z[3];
  for (int i = 0; i < c->nvec; ++i) X[i] = v[i];
  for (int j = 0; j < c->nsum; ++j) {
    for (int i = 0; i < c->nvec; ++i) {
      Yv[j][i] = v[3 + 3 * j + i];
      Zv[j][i] = c->alias == 2 ? Yv[j][i] : v[12 + 3 * j + i];
    }
    Y[j] = Yv[j];
    Z[j] = Zv[j];
  }
  /* alias: 0 separate, 1 Z is the table Y, 2 Z holds Y's vectors */
  o[0] = N_VScaleAddMultiVectorArray(c->nvec, c->nsum, (double *)c->coef, X, Y, c->alias == 1 ? Y : Z);
}

static void op_lincomb_array(N_Vector *v, const tcase *c, double *o) {
  N_Vector Xv[4][3], *X[4], Z[3];
  for (int i = 0; i < c->nsum; ++i) {
    for (int j = 0; j < c->nvec; ++j) Xv[i][j] = v[3 * i + j];
    X[i] = Xv[i];
  }
  for (int j = 0; j < c->nvec; ++j) Z[j] = c->alias == 2 ? Xv[0][j] : c->alias == 3 ? Xv[c->nsum - 1][j] : v[15 + j];
  /* alias: 0 separate, 1 Z is the array X[0], 2 Z holds X[0]'s vectors, 3 Z holds the last X's */
  o[0] = N_VLinearCombinationVectorArray(c->nvec, c->nsum, (double *)c->coef, X, c->alias == 1 ? X[0] : Z);
}

static void check_fused(void) {
  double cb[12];
  const int counts[] = {1, 2, 3, 4, 6};
  for (int s = 0; s < NCOEF; ++s)
    for (size_t m = 0; m < sizeof counts / sizeof counts[0]; ++m) {
      int nv = counts[m];
      for (int al = 0; al < 4; ++al) {
        tcase c = {0, 0, coef_run(s, cb, 12), 0, 0, 20, nv, 0, al};
        if (al < 3) check("N_VLinearCombination", op_lincomb, &c);
        check("N_VScaleAddMulti", op_scale_add_multi, &c);
      }
    }
  for (int nv = 1; nv <= 11; nv += 2)
    for (int first = 0; first < 3; ++first)
      check("N_VDotProdMulti", op_dot_multi, &(tcase){0, 0, NULL, first, 0, 0, nv, 0, 0});
  for (int nv = 1; nv <= 3; ++nv) {
    for (int p = 0; p < NCOEF; ++p)
      for (int q = 0; q < NCOEF; ++q)
        for (int al = 0; al < 4; ++al)
          check("N_VLinearSumVectorArray", op_linear_sum_array, &(tcase){coefs[p], coefs[q], NULL, 0, 0, 0, nv, 0, al});
    for (int s = 0; s < NCOEF; ++s)
      for (int al = 0; al < 4; ++al) {
        tcase c = {0, 0, coef_run(s, cb, 12), 0, 0, 0, nv, 0, al};
        if (al < 3) check("N_VScaleVectorArray", op_scale_array, &c);
        if (al < 2) check("N_VWrmsNormVectorArray", op_wrms_array, &c);
        for (int ns = 1; ns <= 4; ++ns) {
          c.nsum = ns;
          check("N_VLinearCombinationVectorArray", op_lincomb_array, &c);
          if (ns <= 3 && al < 3) check("N_VScaleAddMultiVectorArray", op_scale_add_multi_array, &c);
        }
      }
  }
}

static void set_fused_all(int on) {
  for (int k = 0; k < POOL; ++k) {
    CHECK(N_VEnableFusedOps_Serial(pool_stock[k], on ? SUNTRUE : SUNFALSE) == 0);
    CHECK(mo_nvector_enable_fused(pool_mine[k], on) == 0);
  }
}

static void test_operations(void) {
  static const sunindextype lengths[] = {0, 1, 2, 3, 5, 8, 17, 64, 1001};
  for (size_t l = 0; l < sizeof lengths / sizeof lengths[0]; ++l) {
    len = lengths[l];
    for (int k = 0; k < POOL; ++k) {
      pool_stock[k] = N_VNew_Serial(len, ctx);
      pool_mine[k] = mo_nvector_new(len, ctx);
      CHECK(pool_stock[k] && pool_mine[k]);
    }
    for (int specials = 0; specials < 2; ++specials) {
      fill_master(specials);
      check_standard();
      set_fused_all(1);
      check_fused();
      set_fused_all(0);
      check_fused();
    }
    for (int k = 0; k < POOL; ++k) {
      N_VDestroy(pool_stock[k]);
      N_VDestroy(pool_mine[k]);
    }
  }
  printf("operations: %ld calls compared, %ld mismatches\n", cases, mismatches);
  CHECK(cases > 100000);
}

/* ---- 3. whole simulations ------------------------------------------------------------ */

static const char *problem(const char *name) { return test_source("problems/%s", name); }

/* summary.json without the wall time */
static char *summary_text(const mo_result *r) {
  size_t n = mo_result_summary_json(r, NULL, 0);
  char *s = malloc(n + 1);
  if (!s) return NULL;
  mo_result_summary_json(r, s, n + 1);
  char *w = strstr(s, "\"wall_s\"");
  if (w) {
    char *e = w + strlen("\"wall_s\"");
    while (*e && *e != ',' && *e != '\n' && *e != '}') ++e;
    memmove(w, e, strlen(e) + 1);
  }
  return s;
}

static int same_doubles(const double *a, const double *b, size_t n) { return n == 0 || !memcmp(a, b, n * sizeof *a); }

static void compare_runs(const char *what, const mo_run *m, const mo_run *s) {
  const mo_data *dm = m->data, *ds = s->data;
  const mo_trace *tm = &dm->trace, *ts = &ds->trace;
  int nact = dm->nact, nsrc = dm->nsrc;
  CHECK(tm->n == ts->n && tm->n > 100);
  if (tm->n != ts->n) {
    printf("  %-34s DIFFERENT: %d samples with morpho's vector, %d with the stock one\n", what, tm->n, ts->n);
    return;
  }
  size_t n = (size_t)tm->n;
  int same_trace = same_doubles(tm->t, ts->t, n) && same_doubles(tm->v, ts->v, n * (size_t)nact) &&
                   same_doubles(tm->ps, ts->ps, n * (size_t)nsrc) && !memcmp(tm->flag, ts->flag, n);
  int same_state = same_doubles(dm->y, ds->y, (size_t)dm->ndyn) && same_doubles(dm->v, ds->v, (size_t)nact);
  const mo_stats *a = &dm->stats, *b = &ds->stats;
  int same_counts = a->steps == b->steps && a->rhs_evals == b->rhs_evals && a->jac_evals == b->jac_evals &&
                    a->lin_setups == b->lin_setups && a->err_fails == b->err_fails && a->nl_iters == b->nl_iters &&
                    a->nl_fails == b->nl_fails && a->cycles == b->cycles &&
                    !memcmp(&a->residual, &b->residual, sizeof a->residual);
  int same_metrics = 1;
  for (int i = 0; i < mo_metric_count(); ++i) {
    double x = NAN, y = NAN;
    mo_error e1, e2;
    int s1 = mo_result_metric(m->result, mo_metric_name(i), &x, &e1);
    int s2 = mo_result_metric(s->result, mo_metric_name(i), &y, &e2);
    if (s1 != s2 || (s1 == MO_OK && memcmp(&x, &y, sizeof x))) same_metrics = 0;
  }
  int rows = mo_result_series_rows(m->result), cols = mo_result_series_columns(m->result);
  int same_series = rows == mo_result_series_rows(s->result) && cols == mo_result_series_columns(s->result) &&
                    same_doubles(mo_result_series_data(m->result), mo_result_series_data(s->result), (size_t)rows * (size_t)cols);
  char *jm = summary_text(m->result), *js = summary_text(s->result);
  int same_summary = jm && js && !strcmp(jm, js);
  printf("  %-34s %6d samples, %6ld steps, %d cycles: trace %s, state %s, counters %s, metrics %s, series %s, summary %s\n",
         what, tm->n, a->steps, a->cycles, same_trace ? "same" : "DIFFERENT", same_state ? "same" : "DIFFERENT",
         same_counts ? "same" : "DIFFERENT", same_metrics ? "same" : "DIFFERENT", same_series ? "same" : "DIFFERENT",
         same_summary ? "same" : "DIFFERENT");
  CHECK(same_trace);
  CHECK(same_state);
  CHECK(same_counts);
  CHECK(same_metrics);
  CHECK(same_series && rows > 0);
  CHECK(same_summary);
  free(jm);
  free(js);
}

/* the state vector of a SUNDIALS stepper (every one starts with mo_sun_stepper) */
static N_Vector stepper_state(const mo_data *d) { return d->stepper ? ((const mo_sun_stepper *)d->stepper)->y : NULL; }

static void end_to_end(const char *name, const char *method) {
  mo_run runs[2];
  mo_error err;
  int ok = 1;
  memset(runs, 0, sizeof runs);
  for (int kind = 0; kind < 2 && ok; ++kind) {
    mo_run_opts o = mo_run_opts_default();
    o.method = method;
    int st = mo_run_load(&runs[kind], problem(name), &o, &err);
    if (st == MO_OK) {
      runs[kind].data->nvector = kind ? MO_NVECTOR_STOCK : MO_NVECTOR_MORPHO;
      st = mo_run_exec(&runs[kind], &err);
    }
    CHECK_OK(st, err);
    ok = st == MO_OK;
  }
  if (ok) {
    /* the switch took: morpho's operations in one run, SUNDIALS' in the other */
    CHECK(mo_nvector_is_morpho(stepper_state(runs[0].data)));
    CHECK(stepper_state(runs[1].data) && !mo_nvector_is_morpho(stepper_state(runs[1].data)));
    char what[128];
    snprintf(what, sizeof what, "%s %s", name, method ? method : "(scene's method)");
    compare_runs(what, &runs[0], &runs[1]);
  }
  mo_run_free(&runs[0]);
  mo_run_free(&runs[1]);
}

static void test_end_to_end(void) {
  printf("simulations with morpho's vector against the stock one:\n");
  end_to_end("fig4-metachrony.json", NULL);
  end_to_end("chain-64.json", NULL);
  const char *methods[] = {"cvode-adams", "arkode-erk", "arkode-dirk", "ida"};
  for (size_t i = 0; i < sizeof methods / sizeof methods[0]; ++i) end_to_end("fig4-metachrony.json", methods[i]);
}

int main(void) {
  TEST_INIT();
  if (SUNContext_Create(NULL, &ctx) != 0) {
    fprintf(stderr, "SUNContext_Create failed\n");
    return 1;
  }
  test_table(ctx);
  test_operations();
  SUNContext_Free(&ctx);
  test_end_to_end();
  TEST_MAIN_END();
}
