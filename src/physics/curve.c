/*
 * curve.c: actuator curves: CSV reading with units, Steffen interpolation,
 * linear extrapolation, rising-branch bookkeeping and branch inversion.
 *
 * Equations: p(v) and kappa(v) are GSL Steffen cubics on [v_0, v_{n-1}];
 * outside, p(v) = p_end + p'(v_end) (v - v_end) (and likewise kappa).
 * Inversion p(v) = P on a rising branch: bisection-safeguarded Newton on the
 * knot interval that brackets P (found by binary search on knot pressures).
 */
#include "physics/curve.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- units ------------------------------------------------------------ */

typedef struct unit_def {
  const char *name;
  double factor; /* multiply to get SI */
} unit_def;

static const unit_def volume_units[] = {
    {"m3", 1.0},     {"m^3", 1.0},     {"l", 1e-3},      {"L", 1e-3},
    {"ml", 1e-6},    {"mL", 1e-6},     {"cm3", 1e-6},    {"cm^3", 1e-6},
    {"ul", 1e-9},    {"uL", 1e-9},     {"mm3", 1e-9},    {"mm^3", 1e-9},
    {"\xc2\xb5l", 1e-9}, {"\xc2\xb5L", 1e-9}, {NULL, 0}};
static const unit_def pressure_units[] = {
    {"Pa", 1.0},  {"kPa", 1e3},   {"MPa", 1e6}, {"bar", 1e5},
    {"mbar", 1e2}, {"psi", 6894.757293168361}, {NULL, 0}};
static const unit_def curvature_units[] = {
    {"1/m", 1.0}, {"1/cm", 1e2}, {"1/mm", 1e3}, {"rad/m", 1.0}, {NULL, 0}};

static int find_unit(const unit_def *u, const char *name, double *factor) {
  for (; u->name; ++u) {
    if (strcmp(u->name, name) == 0) {
      *factor = u->factor;
      return 1;
    }
  }
  return 0;
}

static void list_units(const unit_def *u, char *buf, size_t len) {
  buf[0] = '\0';
  size_t used = 0;
  for (; u->name && used + 1 < len; ++u) {
    if ((unsigned char)u->name[0] >= 0x80) continue; /* keep the list ASCII */
    int w = snprintf(buf + used, len - used, "%s%s", used ? ", " : "", u->name);
    if (w < 0) break;
    used += (size_t)w;
  }
}

/* ---- construction ------------------------------------------------------ */

static char *dup_str(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

const mo_curve *mo_curve_retain(const mo_curve *c) {
  if (c) __atomic_add_fetch(&((mo_curve *)c)->refs, 1, __ATOMIC_RELAXED);
  return c;
}

static void curve_destroy(mo_curve *c) {
  if (c->ip) gsl_interp_free(c->ip);
  if (c->ik) gsl_interp_free(c->ik);
  free(c->v);
  free(c->p);
  free(c->kappa);
  free(c->branch);
  free(c->name);
  free(c->path);
  free(c);
}

void mo_curve_free(const mo_curve *cc) {
  mo_curve *c = (mo_curve *)cc;
  if (c && __atomic_sub_fetch(&c->refs, 1, __ATOMIC_ACQ_REL) == 0) curve_destroy(c);
}

/* Extrapolation slope at an end: the spline's end derivative, unless it is
 * zero or has the wrong sign (the Steffen limiter can flatten it), in which
 * case the end secant keeps the extension strictly monotone. */
static double end_slope(double deriv, double secant) {
  if (secant != 0.0 && (deriv * secant <= 0.0)) return secant;
  return deriv;
}

static int build_branches(mo_curve *c) {
  int n = c->n;
  mo_branch *br = calloc((size_t)n, sizeof *br);
  if (!br) return MO_ENOMEM;
  int nb = 0;
  int k = 0;
  while (k < n - 1) {
    if (c->p[k + 1] > c->p[k]) {
      int lo = k;
      while (k < n - 1 && c->p[k + 1] > c->p[k]) ++k;
      br[nb].k_lo = lo;
      br[nb].k_hi = k;
      br[nb].v_lo = lo == 0 ? -INFINITY : c->v[lo];
      br[nb].p_lo = lo == 0 ? -INFINITY : c->p[lo];
      br[nb].v_hi = k == n - 1 ? INFINITY : c->v[k];
      br[nb].p_hi = k == n - 1 ? INFINITY : c->p[k];
      ++nb;
    } else {
      ++k;
    }
  }
  c->branch = br;
  c->nbranch = nb;
  return MO_OK;
}

int mo_curve_make(const char *name, int n, const double *v, const double *p,
                  const double *kappa, mo_curve **out, mo_error *err) {
  *out = NULL;
  if (n < 3)
    return mo_fail(err, MO_ECURVE, "%s: %d point%s, expected at least 3 (dv, p) points", name,
                   n, n == 1 ? "" : "s");
  for (int i = 0; i < n; ++i) {
    if (!isfinite(v[i]) || !isfinite(p[i]) || (kappa && !isfinite(kappa[i])))
      return mo_fail(err, MO_ECURVE, "%s: point %d is not finite, expected finite numbers",
                     name, i + 1);
    if (i > 0 && !(v[i] > v[i - 1]))
      return mo_fail(err, MO_ECURVE, "%s: point %d: volume %g m^3 %s, expected strictly increasing volumes",
                     name, i + 1, v[i], v[i] == v[i - 1] ? "is a duplicate" : "decreases");
  }
  mo_curve *c = calloc(1, sizeof *c);
  if (!c) return mo_fail(err, MO_ENOMEM, "%s: out of memory", name);
  c->refs = 1;
  c->n = n;
  c->name = dup_str(name);
  c->path = dup_str("");
  c->v = malloc((size_t)n * sizeof *c->v);
  c->p = malloc((size_t)n * sizeof *c->p);
  if (kappa) c->kappa = malloc((size_t)n * sizeof *c->kappa);
  c->ip = gsl_interp_alloc(gsl_interp_steffen, (size_t)n);
  if (kappa) c->ik = gsl_interp_alloc(gsl_interp_steffen, (size_t)n);
  if (!c->name || !c->path || !c->v || !c->p || !c->ip || (kappa && (!c->kappa || !c->ik))) {
    mo_curve_free(c);
    return mo_fail(err, MO_ENOMEM, "%s: out of memory", name);
  }
  memcpy(c->v, v, (size_t)n * sizeof *v);
  memcpy(c->p, p, (size_t)n * sizeof *p);
  if (kappa) memcpy(c->kappa, kappa, (size_t)n * sizeof *kappa);
  if (gsl_interp_init(c->ip, c->v, c->p, (size_t)n) != 0 ||
      (kappa && gsl_interp_init(c->ik, c->v, c->kappa, (size_t)n) != 0)) {
    mo_curve_free(c);
    return mo_fail(err, MO_ECURVE, "%s: GSL could not build the Steffen spline", name);
  }
  double h0 = c->v[1] - c->v[0], h1 = c->v[n - 1] - c->v[n - 2];
  c->dp_lo = end_slope(gsl_interp_eval_deriv(c->ip, c->v, c->p, c->v[0], NULL),
                       (c->p[1] - c->p[0]) / h0);
  c->dp_hi = end_slope(gsl_interp_eval_deriv(c->ip, c->v, c->p, c->v[n - 1], NULL),
                       (c->p[n - 1] - c->p[n - 2]) / h1);
  if (kappa) {
    c->dk_lo = end_slope(gsl_interp_eval_deriv(c->ik, c->v, c->kappa, c->v[0], NULL),
                         (c->kappa[1] - c->kappa[0]) / h0);
    c->dk_hi = end_slope(gsl_interp_eval_deriv(c->ik, c->v, c->kappa, c->v[n - 1], NULL),
                         (c->kappa[n - 1] - c->kappa[n - 2]) / h1);
  }
  if (build_branches(c) != MO_OK) {
    mo_curve_free(c);
    return mo_fail(err, MO_ENOMEM, "%s: out of memory", name);
  }
  if (c->nbranch == 0) {
    mo_curve_free(c);
    return mo_fail(err, MO_ECURVE, "%s: pressure never rises with volume, expected a PV curve with at least one rising part", name);
  }
  *out = c;
  return MO_OK;
}

/* ---- CSV reading -------------------------------------------------------- */

enum { COL_V, COL_P, COL_K, COL_N };

typedef struct csv_field {
  char *text; /* trimmed, NUL-terminated in place */
  int col;    /* 1-based column of the field's first character */
} csv_field;

/* Split a line on commas in place; returns the number of fields. */
static int split_fields(char *line, csv_field *f, int maxf) {
  int nf = 0;
  char *s = line;
  for (;;) {
    char *start = s;
    while (*s && *s != ',') ++s;
    char end = *s;
    *s = '\0';
    char *a = start, *b = s;
    while (a < b && isspace((unsigned char)*a)) ++a;
    while (b > a && isspace((unsigned char)b[-1])) *--b = '\0';
    if (nf < maxf) {
      f[nf].text = a;
      f[nf].col = (int)(a - line) + 1;
    }
    ++nf;
    if (!end) break;
    ++s;
  }
  return nf;
}

int mo_curve_load(const char *path, const char *name, mo_curve **out, mo_error *err) {
  *out = NULL;
  FILE *fp = fopen(path, "r");
  if (!fp)
    return mo_fail(err, MO_ECURVE, "%s: cannot open curve file (%s), expected a readable CSV file",
                   path, strerror(errno));
  int status = MO_OK;
  char *line = NULL;
  size_t cap = 0;
  ssize_t len;
  int lineno = 0, have_header = 0;
  int colidx[COL_N] = {-1, -1, -1};
  double factor[COL_N] = {1, 1, 1};
  char colname[COL_N][64] = {{0}};
  int ncols = 0;
  int n = 0, nalloc = 0;
  double *v = NULL, *p = NULL, *k = NULL;
  int *lines = NULL;
  csv_field f[16];

  while ((len = getline(&line, &cap, fp)) >= 0) {
    ++lineno;
    while (len > 0 && (line[len - 1] == '\n' || line[len - 1] == '\r')) line[--len] = '\0';
    char *s = line;
    while (isspace((unsigned char)*s)) ++s;
    if (*s == '\0' || *s == '#') continue;
    int nf = split_fields(line, f, 16);
    if (!have_header) {
      if (nf > 16) {
        status = mo_fail(err, MO_ECURVE, "%s:%d:1: header: %d columns, expected at most 16", path, lineno, nf);
        goto done;
      }
      for (int i = 0; i < nf; ++i) {
        char *t = f[i].text;
        char *lb = strchr(t, '[');
        char *rb = lb ? strchr(lb, ']') : NULL;
        if (!lb || !rb || rb[1] != '\0') {
          status = mo_fail(err, MO_ECURVE,
                           "%s:%d:%d: header: column '%s' has no unit, expected name[unit] such as dv[ml], p[kPa], kappa[1/m]",
                           path, lineno, f[i].col, t);
          goto done;
        }
        char nm[64], un[64];
        size_t nl = (size_t)(lb - t), ul = (size_t)(rb - lb - 1);
        if (nl >= sizeof nm) nl = sizeof nm - 1;
        if (ul >= sizeof un) ul = sizeof un - 1;
        memcpy(nm, t, nl);
        nm[nl] = '\0';
        while (nl > 0 && isspace((unsigned char)nm[nl - 1])) nm[--nl] = '\0';
        memcpy(un, lb + 1, ul);
        un[ul] = '\0';
        int which;
        const unit_def *units;
        if (!strcmp(nm, "dv") || !strcmp(nm, "v")) {
          which = COL_V;
          units = volume_units;
        } else if (!strcmp(nm, "p")) {
          which = COL_P;
          units = pressure_units;
        } else if (!strcmp(nm, "kappa") || !strcmp(nm, "k")) {
          which = COL_K;
          units = curvature_units;
        } else {
          status = mo_fail(err, MO_ECURVE,
                           "%s:%d:%d: header: unknown column '%s', expected dv, p or kappa", path,
                           lineno, f[i].col, nm);
          goto done;
        }
        if (colidx[which] >= 0) {
          status = mo_fail(err, MO_ECURVE, "%s:%d:%d: header: column '%s' appears twice, expected it once",
                           path, lineno, f[i].col, nm);
          goto done;
        }
        if (!find_unit(units, un, &factor[which])) {
          char ok[256];
          list_units(units, ok, sizeof ok);
          status = mo_fail(err, MO_ECURVE, "%s:%d:%d: %s: unknown unit '%s', expected one of %s",
                           path, lineno, f[i].col, t, un, ok);
          goto done;
        }
        colidx[which] = i;
        snprintf(colname[which], sizeof colname[which], "%s", t);
      }
      if (colidx[COL_V] < 0 || colidx[COL_P] < 0) {
        status = mo_fail(err, MO_ECURVE,
                         "%s:%d:1: header: missing %s column, expected a volume column (dv[unit]) and a pressure column (p[unit])",
                         path, lineno, colidx[COL_V] < 0 ? "volume" : "pressure");
        goto done;
      }
      ncols = nf;
      have_header = 1;
      continue;
    }
    if (nf != ncols) {
      status = mo_fail(err, MO_ECURVE, "%s:%d:1: row has %d field%s, expected %d as in the header",
                       path, lineno, nf, nf == 1 ? "" : "s", ncols);
      goto done;
    }
    if (n == nalloc) {
      int na = nalloc ? 2 * nalloc : 32;
      double *nv = realloc(v, (size_t)na * sizeof *v);
      if (nv) v = nv;
      double *np = realloc(p, (size_t)na * sizeof *p);
      if (np) p = np;
      double *nk = realloc(k, (size_t)na * sizeof *k);
      if (nk) k = nk;
      int *nli = realloc(lines, (size_t)na * sizeof *lines);
      if (nli) lines = nli;
      if (!nv || !np || !nk || !nli) {
        status = mo_fail(err, MO_ENOMEM, "%s: out of memory", path);
        goto done;
      }
      nalloc = na;
    }
    double val[COL_N] = {0, 0, 0};
    for (int c = 0; c < COL_N; ++c) {
      if (colidx[c] < 0) continue;
      csv_field *fd = &f[colidx[c]];
      char *end;
      errno = 0;
      double x = strtod(fd->text, &end);
      if (fd->text[0] == '\0' || *end != '\0') {
        status = mo_fail(err, MO_ECURVE, "%s:%d:%d: %s: '%s' is not a number, expected a decimal number",
                         path, lineno, fd->col, colname[c], fd->text);
        goto done;
      }
      if (!isfinite(x)) {
        status = mo_fail(err, MO_ECURVE, "%s:%d:%d: %s: '%s' is not finite, expected a finite number",
                         path, lineno, fd->col, colname[c], fd->text);
        goto done;
      }
      val[c] = x * factor[c];
    }
    if (n > 0 && !(val[COL_V] > v[n - 1])) {
      status = mo_fail(err, MO_ECURVE,
                       "%s:%d:%d: %s: volume %s %s the previous row's (line %d), expected strictly increasing volumes",
                       path, lineno, f[colidx[COL_V]].col, colname[COL_V], f[colidx[COL_V]].text,
                       val[COL_V] == v[n - 1] ? "duplicates" : "is below", lines[n - 1]);
      goto done;
    }
    v[n] = val[COL_V];
    p[n] = val[COL_P];
    k[n] = val[COL_K];
    lines[n] = lineno;
    ++n;
  }
  if (ferror(fp)) {
    status = mo_fail(err, MO_EIO, "%s: read error", path);
    goto done;
  }
  if (!have_header) {
    status = mo_fail(err, MO_ECURVE, "%s:%d:1: no header, expected a line such as dv[ml],p[kPa],kappa[1/m]",
                     path, lineno + 1);
    goto done;
  }
  if (n < 3) {
    status = mo_fail(err, MO_ECURVE, "%s:%d:1: %d data row%s, expected at least 3 points", path,
                     lineno + 1, n, n == 1 ? "" : "s");
    goto done;
  }
  {
    mo_curve *c = NULL;
    status = mo_curve_make(name, n, v, p, colidx[COL_K] >= 0 ? k : NULL, &c, err);
    if (status == MO_OK) {
      free(c->path);
      c->path = dup_str(path);
      if (!c->path) {
        mo_curve_free(c);
        status = mo_fail(err, MO_ENOMEM, "%s: out of memory", path);
      } else {
        *out = c;
      }
    } else if (status == MO_ECURVE) {
      /* mo_curve_make names the curve, not the file: say where it is. */
      mo_error inner = *err;
      mo_fail(err, MO_ECURVE, "%s:%d:1: %s", path, lines[0], inner.msg);
    }
  }
done:
  free(line);
  free(v);
  free(p);
  free(k);
  free(lines);
  fclose(fp);
  return status;
}

/* ---- evaluation ---------------------------------------------------------- */

void mo_curve_pressure(const mo_curve *c, gsl_interp_accel *acc, double v, double *p,
                       double *dpdv) {
  int n = c->n;
  if (v < c->v[0]) {
    if (p) *p = c->p[0] + c->dp_lo * (v - c->v[0]);
    if (dpdv) *dpdv = c->dp_lo;
  } else if (v > c->v[n - 1]) {
    if (p) *p = c->p[n - 1] + c->dp_hi * (v - c->v[n - 1]);
    if (dpdv) *dpdv = c->dp_hi;
  } else {
    if (p) *p = gsl_interp_eval(c->ip, c->v, c->p, v, acc);
    if (dpdv) *dpdv = gsl_interp_eval_deriv(c->ip, c->v, c->p, v, acc);
  }
}

void mo_curve_kappa(const mo_curve *c, gsl_interp_accel *acc, double v, double *k,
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
    if (k) *k = gsl_interp_eval(c->ik, c->v, c->kappa, v, acc);
    if (dkdv) *dkdv = gsl_interp_eval_deriv(c->ik, c->v, c->kappa, v, acc);
  }
}

int mo_curve_outside(const mo_curve *c, double v) { return v < c->v[0] || v > c->v[c->n - 1]; }

double mo_curve_volume_range(const mo_curve *c) { return c->v[c->n - 1] - c->v[0]; }

int mo_curve_branch_at(const mo_curve *c, double v) {
  for (int b = 0; b < c->nbranch; ++b)
    if (v >= c->branch[b].v_lo && v <= c->branch[b].v_hi) return b;
  return -1;
}

int mo_curve_branch_for_pressure(const mo_curve *c, double P) {
  for (int b = 0; b < c->nbranch; ++b)
    if (P >= c->branch[b].p_lo && P <= c->branch[b].p_hi) return b;
  return -1;
}

int mo_curve_snap_target(const mo_curve *c, int b, double P, int dir) {
  if (dir > 0) {
    for (int j = b + 1; j < c->nbranch; ++j)
      if (P >= c->branch[j].p_lo && P <= c->branch[j].p_hi) return j;
  } else {
    for (int j = b - 1; j >= 0; --j)
      if (P >= c->branch[j].p_lo && P <= c->branch[j].p_hi) return j;
  }
  return -1;
}

double mo_curve_volume_on_branch(const mo_curve *c, gsl_interp_accel *acc, int b, double P) {
  const mo_branch *br = &c->branch[b];
  int lo = br->k_lo, hi = br->k_hi;
  /* Linear extensions beyond the table invert exactly. */
  if (P < c->p[lo]) {
    if (lo == 0) return c->v[0] + (P - c->p[0]) / c->dp_lo;
    return c->v[lo];
  }
  if (P > c->p[hi]) {
    if (hi == c->n - 1) return c->v[hi] + (P - c->p[hi]) / c->dp_hi;
    return c->v[hi];
  }
  /* Knot interval [k, k+1] with p_k <= P <= p_{k+1} (p increases on the run). */
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (c->p[mid] <= P)
      lo = mid;
    else
      hi = mid;
  }
  double a = c->v[lo], z = c->v[hi];
  double fa = c->p[lo] - P, fz = c->p[hi] - P;
  if (fa == 0.0) return a;
  if (fz == 0.0) return z;
  double x = a - fa * (z - a) / (fz - fa);
  for (int it = 0; it < 100; ++it) {
    double f, d;
    mo_curve_pressure(c, acc, x, &f, &d);
    f -= P;
    if (f == 0.0) return x;
    if (f < 0.0)
      a = x;
    else
      z = x;
    double xn = (d > 0.0) ? x - f / d : 0.5 * (a + z);
    if (!(xn > a && xn < z)) xn = 0.5 * (a + z);
    if (fabs(xn - x) <= 4e-16 * fabs(x) + 1e-300 || z - a <= 4e-16 * fabs(z)) return xn;
    x = xn;
  }
  return x;
}
