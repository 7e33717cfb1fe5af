/*
 * physics/curve.c: actuator curves: CSV reading with units, Steffen interpolation,
 * linear extrapolation, rising-branch bookkeeping and branch inversion.
 *
 * Equations: p(v) and kappa(v) are GSL Steffen cubics on [v_0, v_{n-1}];
 * outside, p(v) = p_end + p'(v_end) (v - v_end) (and likewise kappa).
 * Inversion p(v) = P on a rising branch: bisection-safeguarded Newton on the
 * knot interval that brackets P (found by binary search on knot pressures).
 *
 * Evaluation (the hot path of every right-hand side) does not go through
 * gsl_interp_eval: each interval's cubic d + x (c + x (b + x a)) is kept in
 * one array, with GSL's own coefficients (c is the spline's knot slope, read
 * back from GSL; a and b follow from it as in GSL's Steffen set-up), value
 * and slope share one interval search, and the search hunts from the
 * accelerator's cached interval to its neighbours before bisecting.  The
 * values are GSL's bit for bit (tests/test_curve.c checks it).
 */
#include "physics/curve.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/decimal.h"
#include "base/fsutil.h"
#include "base/suggest.h"
#include "physics/limits.h"
#include "morpho/scene.h" /* MO_MAX_INPUT_BYTES */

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
  free(c->pc);
  free(c->kc);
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

/* The cubic coefficients (a, b, c, d) of every knot interval of the Steffen
 * spline ip of (v, y): the knot slopes are the spline's derivative at each
 * knot (at the interval's left end GSL returns its c exactly), the last one
 * the end secant as in GSL; a and b in GSL's order of operations. */
static double *spline_coefficients(const gsl_interp *ip, const double *v, const double *y, int n) {
  double *k = malloc((size_t)4 * (size_t)(n - 1) * sizeof *k);
  if (!k) return NULL;
  double s_next = (y[n - 1] - y[n - 2]) / (v[n - 1] - v[n - 2]);
  for (int i = 0; i < n - 1; ++i) {
    double h = v[i + 1] - v[i];
    double s = (y[i + 1] - y[i]) / h;
    double yp = gsl_interp_eval_deriv(ip, v, y, v[i], NULL);
    double yp1 = i + 1 < n - 1 ? gsl_interp_eval_deriv(ip, v, y, v[i + 1], NULL) : s_next;
    k[4 * i + 0] = (yp + yp1 - 2 * s) / h / h;
    k[4 * i + 1] = (3 * s - 2 * yp - yp1) / h;
    k[4 * i + 2] = yp;
    k[4 * i + 3] = y[i];
  }
  return k;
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
  c->pc = spline_coefficients(c->ip, c->v, c->p, n);
  if (kappa) c->kc = spline_coefficients(c->ik, c->v, c->kappa, n);
  if (!c->pc || (kappa && !c->kc)) {
    mo_curve_free(c);
    return mo_fail(err, MO_ENOMEM, "%s: out of memory", name);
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

/* Largest magnitude of each column in SI units (physics/limits.h), and its unit. */
static const double col_max[COL_N] = {MO_CURVE_VOLUME_MAX, MO_PRESSURE_MAX, MO_CURVATURE_MAX};
static const char *const col_si[COL_N] = {"m^3", "Pa", "1/m"};

/* Most fields a line may have. */
#define MAX_FIELDS 16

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

/* The reader's state: the columns found in the header and the rows read. */
typedef struct csv_reader {
  const char *path;
  const char *shown;        /* path as messages show it (base/error.h) */
  mo_shown_path_buf shown_buf;
  mo_error *err;
  int colidx[COL_N];        /* field index of each column (-1: absent) */
  double factor[COL_N];     /* to SI */
  char colname[COL_N][64];  /* as written, for messages */
  int ncols;                /* fields per row */
  int n, nalloc;            /* rows */
  double *v, *p, *k;
  int *lines;               /* the line of each row */
} csv_reader;

/* The column a header field names (name[unit]), with its unit. */
static int header_field(csv_reader *R, int lineno, const csv_field *f, int i) {
  char *t = f->text;
  char *lb = strchr(t, '[');
  char *rb = lb ? strchr(lb, ']') : NULL;
  if (!lb || !rb || rb[1] != '\0')
    return mo_fail(R->err, MO_ECURVE, "%s:%d:%d: header: column '%s' has no unit, expected name[unit] such as dv[ml], p[kPa], kappa[1/m]",
                   R->shown, lineno, f->col, t);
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
    static const char *const columns[] = {"dv", "v", "p", "kappa", "k"};
    char msg[MO_ERROR_MAX];
    snprintf(msg, sizeof msg, "%s:%d:%d: header: unknown column '%.200s', expected dv, p or kappa", R->shown, lineno, f->col, nm);
    mo_suggest_append(msg, sizeof msg, nm, columns, 5);
    return mo_fail(R->err, MO_ECURVE, "%s", msg);
  }
  if (R->colidx[which] >= 0)
    return mo_fail(R->err, MO_ECURVE, "%s:%d:%d: header: column '%s' appears twice, expected it once", R->shown, lineno, f->col, nm);
  if (!find_unit(units, un, &R->factor[which])) {
    char ok[256];
    list_units(units, ok, sizeof ok);
    return mo_fail(R->err, MO_ECURVE, "%s:%d:%d: %s: unknown unit '%s', expected one of %s", R->shown, lineno, f->col, t, un, ok);
  }
  R->colidx[which] = i;
  snprintf(R->colname[which], sizeof R->colname[which], "%s", t);
  return MO_OK;
}

static int read_header(csv_reader *R, int lineno, const csv_field *f, int nf) {
  if (nf > MAX_FIELDS) return mo_fail(R->err, MO_ECURVE, "%s:%d:1: header: %d columns, expected at most %d", R->shown, lineno, nf, MAX_FIELDS);
  for (int i = 0; i < nf; ++i) {
    int st = header_field(R, lineno, &f[i], i);
    if (st != MO_OK) return st;
  }
  if (R->colidx[COL_V] < 0 || R->colidx[COL_P] < 0)
    return mo_fail(R->err, MO_ECURVE,
                   "%s:%d:1: header: missing %s column, expected a volume column (dv[unit]) and a pressure column (p[unit])",
                   R->shown, lineno, R->colidx[COL_V] < 0 ? "volume" : "pressure");
  R->ncols = nf;
  return MO_OK;
}

static int grow_rows(csv_reader *R) {
  if (R->n < R->nalloc) return MO_OK;
  int na = R->nalloc ? 2 * R->nalloc : 32;
  double *nv = realloc(R->v, (size_t)na * sizeof *R->v);
  if (nv) R->v = nv;
  double *np = realloc(R->p, (size_t)na * sizeof *R->p);
  if (np) R->p = np;
  double *nk = realloc(R->k, (size_t)na * sizeof *R->k);
  if (nk) R->k = nk;
  int *nli = realloc(R->lines, (size_t)na * sizeof *R->lines);
  if (nli) R->lines = nli;
  if (!nv || !np || !nk || !nli) return mo_fail(R->err, MO_ENOMEM, "%s: out of memory", R->shown);
  R->nalloc = na;
  return MO_OK;
}

/* Column of a row's field count error: its first field too many, or just past its last field. */
static int field_count_col(const csv_field *f, int nf, int ncols) {
  if (nf > ncols) return ncols < MAX_FIELDS ? f[ncols].col : 1;
  return f[nf - 1].col + (int)strlen(f[nf - 1].text);
}

static int read_row(csv_reader *R, int lineno, const csv_field *f, int nf) {
  if (nf != R->ncols)
    return mo_fail(R->err, MO_ECURVE, "%s:%d:%d: row has %d field%s, expected %d as in the header", R->shown, lineno,
                   field_count_col(f, nf, R->ncols), nf, nf == 1 ? "" : "s", R->ncols);
  int st = grow_rows(R);
  if (st != MO_OK) return st;
  double val[COL_N] = {0, 0, 0};
  for (int c = 0; c < COL_N; ++c) {
    if (R->colidx[c] < 0) continue;
    const csv_field *fd = &f[R->colidx[c]];
    if (!mo_is_decimal(fd->text))
      return mo_fail(R->err, MO_ECURVE, "%s:%d:%d: %s: '%.200s' is not a number, expected a decimal number", R->shown, lineno, fd->col,
                     R->colname[c], fd->text);
    double x = strtod(fd->text, NULL);
    if (!isfinite(x))
      return mo_fail(R->err, MO_ECURVE, "%s:%d:%d: %s: '%.200s' is not finite, expected a finite number", R->shown, lineno, fd->col,
                     R->colname[c], fd->text);
    val[c] = x * R->factor[c];
    if (!(fabs(val[c]) <= col_max[c]))
      return mo_fail(R->err, MO_ECURVE, "%s:%d:%d: %s: '%.200s' is %g %s, expected at most %g %s in size", R->shown, lineno,
                     fd->col, R->colname[c], fd->text, val[c], col_si[c], col_max[c], col_si[c]);
  }
  int n = R->n;
  if (n > 0 && !(val[COL_V] > R->v[n - 1])) {
    const csv_field *fv = &f[R->colidx[COL_V]];
    return mo_fail(R->err, MO_ECURVE, "%s:%d:%d: %s: volume %s %s the previous row's (line %d), expected strictly increasing volumes",
                   R->shown, lineno, fv->col, R->colname[COL_V], fv->text, val[COL_V] == R->v[n - 1] ? "duplicates" : "is below",
                   R->lines[n - 1]);
  }
  R->v[n] = val[COL_V];
  R->p[n] = val[COL_P];
  R->k[n] = val[COL_K];
  R->lines[n] = lineno;
  R->n++;
  return MO_OK;
}

/* Every line of text: comments and blank lines skipped, the header, then rows. */
static int read_lines(csv_reader *R, char *text, int *last_line) {
  csv_field f[MAX_FIELDS];
  int lineno = 0, have_header = 0;
  char *s = text;
  s += mo_bom_length(s, strnlen(s, 3));
  while (*s) {
    /* a line ends at "\n", "\r\n" or a lone "\r" (classic Mac OS files) */
    char *line = s, *eol = s + strcspn(s, "\r\n");
    s = *eol == '\0' ? eol : eol + (eol[0] == '\r' && eol[1] == '\n' ? 2 : 1);
    *eol = '\0';
    ++lineno;
    const char *q = line;
    while (isspace((unsigned char)*q)) ++q;
    if (*q == '\0' || *q == '#') continue;
    int nf = split_fields(line, f, MAX_FIELDS);
    int st = have_header ? read_row(R, lineno, f, nf) : read_header(R, lineno, f, nf);
    if (st != MO_OK) return st;
    have_header = 1;
  }
  *last_line = lineno;
  if (!have_header)
    return mo_fail(R->err, MO_ECURVE, "%s:%d:1: no header, expected a line such as dv[ml],p[kPa],kappa[1/m]", R->shown, lineno + 1);
  if (R->n < 3)
    return mo_fail(R->err, MO_ECURVE, "%s:%d:1: %d data row%s, expected at least 3 points", R->shown, lineno + 1, R->n, R->n == 1 ? "" : "s");
  return MO_OK;
}

/* The curve of the rows read, named after the file. */
static int build_curve(csv_reader *R, const char *name, mo_curve **out) {
  mo_curve *c = NULL;
  int st = mo_curve_make(name, R->n, R->v, R->p, R->colidx[COL_K] >= 0 ? R->k : NULL, &c, R->err);
  if (st == MO_ECURVE) {
    /* mo_curve_make names the curve, not the file: say where it is */
    mo_error inner = *R->err;
    return mo_fail(R->err, MO_ECURVE, "%s:%d:1: %s", R->shown, R->lines[0], inner.msg);
  }
  if (st != MO_OK) return st;
  free(c->path);
  c->path = dup_str(R->path);
  if (!c->path) {
    mo_curve_free(c);
    return mo_fail(R->err, MO_ENOMEM, "%s: out of memory", R->shown);
  }
  *out = c;
  return MO_OK;
}

int mo_curve_parse(char *text, size_t len, const char *path, const char *name, mo_curve **out, mo_error *err) {
  *out = NULL;
  const char *nul = memchr(text, '\0', len);
  if (nul) {
    int line = 1;
    const char *bol = text;
    for (const char *q = text; q < nul; ++q)
      if (*q == '\n' || (*q == '\r' && q[1] != '\n')) ++line, bol = q + 1;
    mo_shown_path_buf pb;
    return mo_fail(err, MO_ECURVE, "%s:%d:%d: contains a NUL byte, expected a text CSV file", mo_shown_path(path, &pb), line,
                   (int)(nul - bol) + 1);
  }
  csv_reader R;
  memset(&R, 0, sizeof R);
  R.path = path;
  R.shown = mo_shown_path(path, &R.shown_buf);
  R.err = err;
  for (int c = 0; c < COL_N; ++c) {
    R.colidx[c] = -1;
    R.factor[c] = 1.0;
  }
  int last = 0;
  int st = read_lines(&R, text, &last);
  if (st == MO_OK) st = build_curve(&R, name, out);
  free(R.v);
  free(R.p);
  free(R.k);
  free(R.lines);
  return st;
}

int mo_curve_load(const char *path, const char *name, mo_curve **out, mo_error *err) {
  *out = NULL;
  char *text = NULL;
  size_t len = 0;
  int st = mo_read_file(path, MO_MAX_INPUT_BYTES, "curve file", MO_ECURVE, &text, &len, err);
  if (st != MO_OK) return st;
  st = mo_curve_parse(text, len, path, name, out, err);
  free(text);
  return st;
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
