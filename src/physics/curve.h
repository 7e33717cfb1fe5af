/*
 * physics/curve.h: tabulated actuator curves p(dv) and kappa(dv).
 *
 * An actuator is described by its pressure-volume (PV) curve p(dv) and its
 * curvature-volume (KV) curve kappa(dv), measured at increasing volume
 * change dv.  Both are interpolated with GSL's Steffen spline, which is C1
 * and monotone between knots, so every local extremum of p sits exactly at a
 * knot.  Outside the table both are extended linearly with the end slope of
 * the spline (C1 continuation); callers count such excursions as warnings.
 *
 * Units inside: dv in m^3, p in Pa, kappa in 1/m.  The CSV reader converts
 * from the units named in the header, e.g. `dv[ml],p[kPa],kappa[1/m]`.
 *
 * Branches.  A rising branch is a maximal run of knots over which p strictly
 * increases.  Between two rising branches lies an unstable region (a falling
 * or flat part of the PV curve) that a pressure-controlled actuator cannot
 * occupy: it snaps across it.  The first branch extends to dv -> -inf and the
 * last to dv -> +inf when the table begins/ends on a rising segment.
 */
#ifndef MORPHO_CURVE_H
#define MORPHO_CURVE_H

#include <stddef.h>

#include <gsl/gsl_interp.h>

#include "base/error.h"

/** One rising branch of a PV curve. */
typedef struct mo_branch {
  int k_lo, k_hi;     /**< first and last knot of the rising run */
  double v_lo, v_hi;  /**< volume range, m^3 (+-INFINITY if extrapolated) */
  double p_lo, p_hi;  /**< pressure range, Pa (+-INFINITY if extrapolated) */
} mo_branch;

/**
 * An immutable actuator curve (build once, share between threads).  It is
 * reference-counted: the curve cache and every model that uses it hold a
 * reference, so a model outlives the scene it was compiled from.
 */
typedef struct mo_curve {
  int refs;            /**< references (atomic); the curve is freed at 0 */
  char *name;          /**< type name or file name, for messages */
  char *path;          /**< file it was read from ("" if built in memory) */
  int n;               /**< number of knots (>= 3) */
  double *v;           /**< knot volumes, m^3, strictly increasing */
  double *p;           /**< knot pressures, Pa */
  double *kappa;       /**< knot curvatures, 1/m (NULL if no column) */
  gsl_interp *ip;      /**< Steffen spline of p(v) */
  gsl_interp *ik;      /**< Steffen spline of kappa(v) (NULL if no kappa) */
  double *pc;          /**< p's cubic on each knot interval: (a, b, c, d) x (n - 1), GSL's coefficients */
  double *kc;          /**< kappa's cubic likewise (NULL if no kappa) */
  double dp_lo, dp_hi; /**< dp/dv at the first and last knot, Pa/m^3 */
  double dk_lo, dk_hi; /**< dkappa/dv at the first and last knot */
  int nbranch;         /**< number of rising branches */
  mo_branch *branch;   /**< rising branches in order of volume */
} mo_curve;

/**
 * Read a curve from a CSV file.  The header names each column and its unit
 * in brackets: a volume column (`dv` or `v`; m3, l, ml, cm3, ul, mm3), a
 * pressure column (`p`; Pa, kPa, MPa, bar, mbar, psi) and optionally a
 * curvature column (`kappa` or `k`; 1/m, 1/cm, 1/mm).  Lines starting with
 * '#' and blank lines are ignored.  On error returns MO_ECURVE (or MO_EIO /
 * MO_ENOMEM) with `file:line:col: column: what is wrong, what was expected`.
 */
int mo_curve_load(const char *path, const char *name, mo_curve **out, mo_error *err);

/**
 * The same on a NUL-terminated text of len bytes (modified in place), read
 * from path (named in messages).
 */
int mo_curve_parse(char *text, size_t len, const char *path, const char *name, mo_curve **out, mo_error *err);

/**
 * Build a curve from arrays in SI units (kappa may be NULL).  Validation and
 * messages as for mo_curve_load, with `name` in place of the file name.
 */
int mo_curve_make(const char *name, int n, const double *v, const double *p,
                  const double *kappa, mo_curve **out, mo_error *err);

/** Take another reference (thread-safe); returns c. */
const mo_curve *mo_curve_retain(const mo_curve *c);

/** Drop a reference, freeing the curve with the last one; NULL is a no-op. */
void mo_curve_free(const mo_curve *c);

/* ---- evaluation: the Steffen cubics from one coefficient table (physics/curve.c) ---- */

/* GSL's bisection: the interval [i, i + 1] of lo <= i < hi with x[i] <= v < x[i + 1]. */
static inline int mo_curve_bisect_(const double *x, double v, int lo, int hi) {
  while (hi > lo + 1) {
    int mid = (lo + hi) / 2;
    if (x[mid] > v)
      hi = mid;
    else
      lo = mid;
  }
  return lo;
}

/* The knot interval of v in [x[0], x[n-1]] (n - 2 at v = x[n-1]), the
 * interval gsl_interp_accel_find returns: the cached one, a neighbour, or
 * a bisection of the side that holds v. */
static inline int mo_curve_interval_(const double *x, int n, gsl_interp_accel *acc, double v) {
  if (!acc) return mo_curve_bisect_(x, v, 0, n - 1);
  int i = (int)acc->cache;
  if (i > n - 2) i = n - 2; /* an accelerator last used on a longer table */
  if (v < x[i])
    i = (i > 0 && v >= x[i - 1]) ? i - 1 : mo_curve_bisect_(x, v, 0, i);
  else if (v >= x[i + 1])
    i = (i + 2 < n && v < x[i + 2]) ? i + 1 : mo_curve_bisect_(x, v, i, n - 1);
  acc->cache = (size_t)i;
  return i;
}

/* Value and slope of the cubic of interval i at v. */
static inline void mo_curve_cubic_(const double *k4, const double *x, int i, double v, double *y, double *dydv) {
  const double *k = k4 + 4 * i;
  double dx = v - x[i];
  if (y) *y = k[3] + dx * (k[2] + dx * (k[1] + dx * k[0]));
  if (dydv) *dydv = k[2] + dx * (2 * k[1] + dx * 3 * k[0]);
}

/* Inlined even where the compiler's heuristics would not (GCC 12 at -O2 kept
 * mo_curve_pressure out of line in the right-hand side). */
#if defined(__GNUC__)
#define MO_CURVE_INLINE static inline __attribute__((always_inline))
#else
#define MO_CURVE_INLINE static inline
#endif

/** p(v) and dp/dv (either output may be NULL).  acc may be NULL.  Inline: the
 * right-hand side calls it for every actuator. */
MO_CURVE_INLINE void mo_curve_pressure(const mo_curve *c, gsl_interp_accel *acc, double v, double *p,
                                     double *dpdv) {
  int n = c->n;
  if (v < c->v[0]) {
    if (p) *p = c->p[0] + c->dp_lo * (v - c->v[0]);
    if (dpdv) *dpdv = c->dp_lo;
  } else if (v > c->v[n - 1]) {
    if (p) *p = c->p[n - 1] + c->dp_hi * (v - c->v[n - 1]);
    if (dpdv) *dpdv = c->dp_hi;
  } else {
    mo_curve_cubic_(c->pc, c->v, mo_curve_interval_(c->v, n, acc, v), v, p, dpdv);
  }
}

/** kappa(v) and dkappa/dv (0 when the curve has no curvature column). */
static inline void mo_curve_kappa(const mo_curve *c, gsl_interp_accel *acc, double v, double *k,
                                  double *dkdv) {
  int n = c->n;
  if (!c->kappa) {
    if (k) *k = 0.0;
    if (dkdv) *dkdv = 0.0;
  } else if (v < c->v[0]) {
    if (k) *k = c->kappa[0] + c->dk_lo * (v - c->v[0]);
    if (dkdv) *dkdv = c->dk_lo;
  } else if (v > c->v[n - 1]) {
    if (k) *k = c->kappa[n - 1] + c->dk_hi * (v - c->v[n - 1]);
    if (dkdv) *dkdv = c->dk_hi;
  } else {
    mo_curve_cubic_(c->kc, c->v, mo_curve_interval_(c->v, n, acc, v), v, k, dkdv);
  }
}

/** p(v) and kappa(v) as mo_curve_pressure and mo_curve_kappa give them, with
 * one interval search (the analysis takes both at every sample). */
MO_CURVE_INLINE void mo_curve_pressure_kappa(const mo_curve *c, gsl_interp_accel *acc, double v, double *p, double *k) {
  if (!c->kappa || v < c->v[0] || v > c->v[c->n - 1]) {
    mo_curve_pressure(c, acc, v, p, NULL);
    mo_curve_kappa(c, acc, v, k, NULL);
    return;
  }
  int i = mo_curve_interval_(c->v, c->n, acc, v);
  mo_curve_cubic_(c->pc, c->v, i, v, p, NULL);
  mo_curve_cubic_(c->kc, c->v, i, v, k, NULL);
}

/** True if v lies outside the tabulated volume range. */
int mo_curve_outside(const mo_curve *c, double v);

/** Index of the rising branch containing v, or -1 in an unstable region. */
int mo_curve_branch_at(const mo_curve *c, double v);

/**
 * Lowest rising branch whose pressure range contains P (p_lo <= P <= p_hi),
 * or -1 if none does.  This is the state reached by inflating quasi-statically
 * from the lowest branch up to P.
 */
int mo_curve_branch_for_pressure(const mo_curve *c, double P);

/**
 * The branch a pressure-controlled actuator snaps to when the pressure P
 * leaves branch b: dir > 0 (P above the peak) searches b+1, b+2, ... and
 * dir < 0 (P below the valley) searches b-1, b-2, ... for the nearest branch
 * whose pressure range contains P.  Returns -1 if there is none.
 */
int mo_curve_snap_target(const mo_curve *c, int b, double P, int dir);

/**
 * Volume on branch b at which p(v) = P (P clamped to the branch's range).
 * Solved on the Steffen cubic by safeguarded Newton to machine precision.
 */
double mo_curve_volume_on_branch(const mo_curve *c, gsl_interp_accel *acc, int b, double P);

/** Tabulated volume range v[n-1] - v[0], m^3 (the curve's volume scale). */
double mo_curve_volume_range(const mo_curve *c);

#endif
