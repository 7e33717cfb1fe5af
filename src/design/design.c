/* design.c: design variables (see design/design.h). */
#include "design/design.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/jsonpath.h"
#include "load/spec.h"
#include "physics/restrictor.h"

double mo_var_unscale(const mo_var *v, double u) {
  if (u < 0.0) u = 0.0;
  if (u > 1.0) u = 1.0;
  if (v->log) return v->lo * pow(v->hi / v->lo, u);
  return v->lo + u * (v->hi - v->lo);
}

double mo_var_scale(const mo_var *v, double x) {
  if (v->log) return log(x / v->lo) / log(v->hi / v->lo);
  return (x - v->lo) / (v->hi - v->lo);
}

void mo_var_geometry(const mo_var *v, double G, double *d, double *L) {
  double k = 128.0 * v->mu / M_PI;
  switch ((mo_cond_keep)v->keep) {
  case MO_COND_KEEP_LENGTH:
    *L = v->kept;
    *d = pow(k * *L * G, 0.25);
    break;
  case MO_COND_KEEP_DIAMETER:
    *d = v->kept;
    *L = pow(*d, 4) / (k * G);
    break;
  case MO_COND_KEEP_ASPECT:
    *d = cbrt(k * v->kept * G);
    *L = v->kept * *d;
    break;
  }
}

void mo_design_combination(const mo_design *d, int comb, int *idx) {
  /* mixed radix, first categorical variable varying slowest */
  for (int k = d->ncat - 1; k >= 0; --k) {
    int n = d->var[d->cat[k]].nval;
    idx[k] = comb % n;
    comb /= n;
  }
}

void mo_value_text(const json_t *v, char *buf, size_t len) {
  if (json_is_string(v))
    snprintf(buf, len, "%s", json_string_value(v));
  else if (json_is_number(v))
    snprintf(buf, len, "%.10g", json_number_value(v));
  else
    snprintf(buf, len, "?");
}

void mo_design_free(mo_design *d) {
  if (!d) return;
  for (int i = 0; i < d->nvar; ++i) {
    mo_var *v = &d->var[i];
    free(v->name);
    free(v->where);
    for (int k = 0; k < v->npath; ++k) free(v->paths[k]);
    free(v->paths);
    for (int k = 0; k < v->nval; ++k) json_decref(v->val[k]);
    free(v->val);
  }
  free(d->var);
  free(d->cont);
  free(d->cat);
  free(d->period_src);
  memset(d, 0, sizeof *d);
}

static int set_number(json_t *scene, const char *path, double x, char *why, size_t whylen) {
  /* keep integral values integers where the scene had integers (max_cycles ...) */
  json_t *old = mo_jsonpath_get(scene, path);
  json_t *v = (old && json_is_integer(old) && x == floor(x)) ? json_integer((json_int_t)x) : json_real(x);
  return mo_jsonpath_set(scene, path, v, why, whylen);
}

static double get_number(json_t *scene, const char *path, double dflt) {
  json_t *v = mo_jsonpath_get(scene, path);
  return (v && json_is_number(v)) ? json_number_value(v) : dflt;
}

int mo_design_apply(const mo_design *d, json_t *scene, const double *x, const int *idx, char *why,
                    size_t whylen) {
  int kc = 0, kk = 0;
  for (int i = 0; i < d->nvar; ++i) {
    const mo_var *v = &d->var[i];
    for (int p = 0; p < v->npath; ++p) {
      int r;
      if (v->categorical) {
        r = mo_jsonpath_set(scene, v->paths[p], json_deep_copy(v->val[idx[kk]]), why, whylen);
      } else if (v->conductance) {
        double dl[2];
        mo_var_geometry(v, x[kc], &dl[0], &dl[1]);
        r = set_number(scene, v->paths[p], dl[p], why, whylen);
      } else {
        r = set_number(scene, v->paths[p], x[kc], why, whylen);
      }
      if (r != 0) return -1;
    }
    if (v->categorical)
      ++kk;
    else
      ++kc;
  }
  if (d->period_on) {
    char pr[512], ph[512], pf[512], pz[512];
    snprintf(pr, sizeof pr, "%s.rise", d->period_src);
    snprintf(ph, sizeof ph, "%s.hold", d->period_src);
    snprintf(pf, sizeof pf, "%s.fall", d->period_src);
    snprintf(pz, sizeof pz, "%s.rest", d->period_src);
    double rise = get_number(scene, pr, 0.0), hold = get_number(scene, ph, 0.0), fall = get_number(scene, pf, 0.0);
    double sum = rise + hold + fall, T = d->period;
    if (sum > T) {
      double k = T / sum;
      rise *= k;
      hold *= k;
      fall *= k;
      if (set_number(scene, pr, rise, why, whylen) || set_number(scene, ph, hold, why, whylen) ||
          set_number(scene, pf, fall, why, whylen))
        return -1;
      sum = T;
    }
    double rest = T - sum;
    if (rest < 0.0) rest = 0.0;
    if (set_number(scene, pz, rest, why, whylen)) return -1;
  }
  return 0;
}

/* ---- parsing ------------------------------------------------------------------ */

typedef struct pctx {
  const char *file;
  const mo_jsonloc *L;
  mo_error *err;
} pctx;

#define PFAIL(c, path, key, ...) mo_loc_fail((c)->file, (c)->L, (c)->err, MO_ESCENE, path, key, __VA_ARGS__)

static int check_keys(pctx *c, const json_t *o, const char *where, const char *const *allowed) {
  return mo_check_keys(c->file, c->L, c->err, o, where, allowed);
}

static int parse_bounds(pctx *c, const json_t *o, const char *where, json_t *scene, int sweep, mo_var *v);

/* What a conductance variable keeps: "keep" (the scene's length or bore) or "aspect_ratio". */
static int parse_keep(pctx *c, const json_t *o, const char *where, const json_t *r, const char *rpath, mo_var *v) {
  json_t *keep = json_object_get(o, "keep"), *ar = json_object_get(o, "aspect_ratio");
  char pk[600];
  snprintf(pk, sizeof pk, "%s.keep", where);
  if ((keep != NULL) == (ar != NULL))
    return PFAIL(c, where, 0, "needs exactly one of 'keep' and 'aspect_ratio', expected \"keep\": \"length\" or \"diameter\", or \"aspect_ratio\": L/d");
  if (ar) {
    snprintf(pk, sizeof pk, "%s.aspect_ratio", where);
    if (!json_is_number(ar) || !(json_number_value(ar) > 0.0)) return PFAIL(c, pk, 0, "is not a positive number, expected length / bore");
    v->keep = MO_COND_KEEP_ASPECT;
    v->kept = json_number_value(ar);
    return MO_OK;
  }
  const char *k = json_is_string(keep) ? json_string_value(keep) : "";
  if (strcmp(k, "length") && strcmp(k, "diameter")) return PFAIL(c, pk, 0, "is not \"length\" or \"diameter\", expected one of them");
  v->keep = strcmp(k, "length") ? MO_COND_KEEP_DIAMETER : MO_COND_KEEP_LENGTH;
  json_t *val = json_object_get(r, k);
  if (!val || !json_is_number(val) || !(json_number_value(val) > 0.0))
    return PFAIL(c, pk, 0, "%s has no positive %s to keep, expected one in the scene", rpath, k);
  v->kept = json_number_value(val);
  return MO_OK;
}

/* A conductance variable: its restrictor (laminar), what it keeps, its bounds. */
static int parse_conductance(pctx *c, const json_t *o, const char *where, json_t *scene, int sweep, mo_var *v) {
  static const char *const keys[] = {"conductance", "name", "keep", "aspect_ratio", "min", "max", "scale", "n", NULL};
  int st = check_keys(c, o, where, keys);
  if (st != MO_OK) return st;
  if (!(v->where = strdup(where))) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  json_t *rp = json_object_get(o, "conductance");
  char pc[600];
  snprintf(pc, sizeof pc, "%s.conductance", where);
  const char *rpath = json_is_string(rp) ? json_string_value(rp) : "";
  json_t *r = mo_jsonpath_get(scene, rpath);
  if (!r || !json_is_object(r) || !json_object_get(r, "from"))
    return PFAIL(c, pc, 0, "'%s' is not a restrictor of the scene, expected a path such as \"restrictors[1]\"", rpath);
  json_t *law = json_object_get(r, "law");
  if (!law || !json_is_string(law) || strcmp(json_string_value(law), "laminar"))
    return PFAIL(c, pc, 0, "%s has law '%s': only the laminar law depends on the conductance alone, expected a laminar "
                 "restrictor (give Darcy and regime restrictors separate bore and length variables)",
                 rpath, law && json_is_string(law) ? json_string_value(law) : "?");
  v->conductance = 1;
  v->paths = calloc(2, sizeof *v->paths);
  if (!v->paths) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  char p[600];
  snprintf(p, sizeof p, "%s.diameter", rpath);
  if (!(v->paths[v->npath++] = strdup(p))) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  snprintf(p, sizeof p, "%s.length", rpath);
  if (!(v->paths[v->npath++] = strdup(p))) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  json_t *name = json_object_get(o, "name");
  if (!(v->name = strdup(name && json_is_string(name) ? json_string_value(name) : rpath))) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  json_t *visc = mo_jsonpath_get(scene, "fluid.viscosity");
  v->mu = visc && json_is_number(visc) ? json_number_value(visc) : mo_fluid_default().viscosity;
  if ((st = parse_keep(c, o, where, r, rpath, v)) != MO_OK) return st;
  v->log = 1;
  st = parse_bounds(c, o, where, scene, sweep, v);
  if (st == MO_OK && !(v->lo > 0.0)) {
    char pm[600];
    snprintf(pm, sizeof pm, "%s.min", where);
    return PFAIL(c, pm, 0, "is %g, expected a positive conductance in m^3/(Pa s)", v->lo);
  }
  if (st == MO_OK) {
    json_t *d = json_object_get(r, "diameter"), *L = json_object_get(r, "length");
    v->baseline = d && L && json_is_number(d) && json_is_number(L)
                      ? mo_laminar_conductance(json_number_value(d), json_number_value(L), v->mu)
                      : NAN;
  }
  return st;
}

/* "path" and "tie": the scene paths the variable sets, and its name. */
static int var_paths(pctx *c, const json_t *o, const char *where, mo_var *v) {
  json_t *path = json_object_get(o, "path");
  char pp[600];
  snprintf(pp, sizeof pp, "%s.path", where);
  if (!path) return PFAIL(c, where, 0, "missing 'path', expected the path of a scene field such as \"restrictors[1].diameter\"");
  if (!json_is_string(path)) return PFAIL(c, pp, 0, "is not a string, expected a scene path such as \"restrictors[1].diameter\"");
  json_t *tie = json_object_get(o, "tie");
  size_t ntie = 0;
  if (tie) {
    if (!json_is_array(tie)) return PFAIL(c, where, 0, "'tie' is not an array, expected a list of scene paths");
    ntie = json_array_size(tie);
  }
  v->paths = calloc(1 + ntie, sizeof *v->paths);
  if (!v->paths) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  if (!(v->paths[v->npath++] = strdup(json_string_value(path)))) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  for (size_t k = 0; k < ntie; ++k) {
    json_t *t = json_array_get(tie, k);
    char pt[600];
    snprintf(pt, sizeof pt, "%s.tie[%zu]", where, k);
    if (!json_is_string(t)) return PFAIL(c, pt, 0, "is not a string, expected a scene path");
    if (!(v->paths[v->npath++] = strdup(json_string_value(t)))) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  }
  json_t *name = json_object_get(o, "name");
  if (!(v->name = strdup(name && json_is_string(name) ? json_string_value(name) : v->paths[0]))) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  return MO_OK;
}

/* Every path must reach into the scene (its parent must exist), and name a
 * number unless the variable lists its "values". */
static int var_paths_reach(pctx *c, const json_t *o, const char *where, json_t *scene, const mo_var *v) {
  json_t *values = json_object_get(o, "values");
  for (int k = 0; k < v->npath; ++k) {
    char pk[600];
    if (k == 0)
      snprintf(pk, sizeof pk, "%s.path", where);
    else
      snprintf(pk, sizeof pk, "%s.tie[%d]", where, k - 1);
    json_t *probe = mo_jsonpath_get(scene, v->paths[k]);
    char why[256] = "";
    if (!probe) {
      /* absent: allowed if it can be created (a defaulted key); the
       * later scene check rejects keys the scene does not know */
      json_t *copy = json_deep_copy(scene);
      int r = copy ? mo_jsonpath_set(copy, v->paths[k], json_null(), why, sizeof why) : -1;
      json_decref(copy);
      if (r != 0) return PFAIL(c, pk, 0, "unknown path '%s' (%s), expected the path of a field of the scene", v->paths[k], why);
    }
    if (probe && !values && !json_is_number(probe))
      return PFAIL(c, pk, 0, "'%s' is %s, not a number: expected a numeric field (or give \"values\" for a categorical variable)",
                   v->paths[k], json_is_string(probe) ? "a string" : "not a number");
  }
  return MO_OK;
}

/* "values": a categorical variable's list of strings or numbers. */
static int var_values(pctx *c, const json_t *o, const char *where, const json_t *values, mo_var *v) {
  char pv[600];
  snprintf(pv, sizeof pv, "%s.values", where);
  if (!json_is_array(values) || json_array_size(values) == 0)
    return PFAIL(c, pv, 0, "is empty or not an array, expected a non-empty list of values");
  if (json_object_get(o, "min") || json_object_get(o, "max"))
    return PFAIL(c, where, 0, "has both 'values' and bounds, expected either a categorical list or min/max");
  v->categorical = 1;
  int nval = (int)json_array_size(values);
  v->val = calloc((size_t)nval, sizeof *v->val);
  if (!v->val) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  v->nval = nval; /* counted only once there is room: mo_design_free releases nval of them */
  for (int k = 0; k < v->nval; ++k) {
    json_t *e = json_array_get(values, (size_t)k);
    if (!json_is_string(e) && !json_is_number(e)) {
      char pe[640];
      snprintf(pe, sizeof pe, "%s[%d]", pv, k);
      v->nval = k;
      return PFAIL(c, pe, 0, "is neither a string nor a number, expected a value for %s", v->paths[0]);
    }
    for (int j = 0; j < k; ++j)
      if (json_equal(v->val[j], e)) {
        char pe[640];
        snprintf(pe, sizeof pe, "%s[%d]", pv, k);
        v->nval = k;
        return PFAIL(c, pe, 0, "repeats %s[%d], expected each value once (each is searched on its own)", pv, j);
      }
    v->val[k] = json_incref(e);
  }
  return MO_OK;
}

static int parse_var(pctx *c, const json_t *o, const char *where, json_t *scene, int sweep, mo_var *v) {
  static const char *const keys[] = {"path", "tie", "name", "min", "max", "scale", "n", "values", NULL};
  if (!json_is_object(o)) return PFAIL(c, where, 0, "is not an object, expected {\"path\": ..., \"min\": ..., \"max\": ...}");
  if (json_object_get(o, "conductance")) return parse_conductance(c, o, where, scene, sweep, v);
  int st = check_keys(c, o, where, keys);
  if (st != MO_OK) return st;
  if (!(v->where = strdup(where))) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  if ((st = var_paths(c, o, where, v)) != MO_OK) return st;
  if ((st = var_paths_reach(c, o, where, scene, v)) != MO_OK) return st;
  json_t *values = json_object_get(o, "values");
  if (values) return var_values(c, o, where, values, v);
  st = parse_bounds(c, o, where, scene, sweep, v);
  if (st != MO_OK) return st;
  json_t *base = mo_jsonpath_get(scene, v->paths[0]);
  v->baseline = base && json_is_number(base) ? json_number_value(base) : NAN;
  return MO_OK;
}

/* "min", "max", "scale" and (sweeps) "n" of a continuous variable. */
static int parse_bounds(pctx *c, const json_t *o, const char *where, json_t *scene, int sweep, mo_var *v) {
  (void)scene;
  json_t *mn = json_object_get(o, "min"), *mx = json_object_get(o, "max");
  char pmin[600], pmax[600];
  snprintf(pmin, sizeof pmin, "%s.min", where);
  snprintf(pmax, sizeof pmax, "%s.max", where);
  if (!mn || !mx) return PFAIL(c, where, 0, "missing '%s', expected bounds \"min\" and \"max\" (or \"values\")", !mn ? "min" : "max");
  if (!json_is_number(mn)) return PFAIL(c, pmin, 0, "is not a number, expected a lower bound");
  if (!json_is_number(mx)) return PFAIL(c, pmax, 0, "is not a number, expected an upper bound");
  v->lo = json_number_value(mn);
  v->hi = json_number_value(mx);
  if (!(v->lo < v->hi))
    return PFAIL(c, pmax, 0, "%s: max %g %s min %g, expected min < max", v->paths[0], v->hi, v->hi == v->lo ? "equals (an empty range)" : "is below", v->lo);
  json_t *sc = json_object_get(o, "scale");
  if (sc) {
    char ps[600];
    snprintf(ps, sizeof ps, "%s.scale", where);
    if (!json_is_string(sc) || (strcmp(json_string_value(sc), "linear") && strcmp(json_string_value(sc), "log")))
      return PFAIL(c, ps, 0, "is not \"linear\" or \"log\", expected one of them");
    v->log = !strcmp(json_string_value(sc), "log");
    if (v->log && !(v->lo > 0.0)) return PFAIL(c, pmin, 0, "is %g, expected min > 0 on a log scale", v->lo);
  }
  json_t *n = json_object_get(o, "n");
  if (sweep) {
    char pn[600];
    snprintf(pn, sizeof pn, "%s.n", where);
    if (!n) return PFAIL(c, where, 0, "missing 'n', expected the number of grid points of the sweep");
    if (!json_is_integer(n) || json_integer_value(n) < 2 || json_integer_value(n) > 100000)
      return PFAIL(c, pn, 0, "is not an integer in [2, 100000], expected the number of grid points");
    v->n = (int)json_integer_value(n);
  } else if (n) {
    char pn[600];
    snprintf(pn, sizeof pn, "%s.n", where);
    return PFAIL(c, pn, 1, "is only used by sweeps, expected no 'n' in an optimize block");
  }
  return MO_OK;
}

/* A conductance variable's restrictor must stay laminar: no variable may set its law. */
static int check_law_fixed(pctx *c, const mo_design *d) {
  for (int i = 0; i < d->nvar; ++i) {
    const mo_var *v = &d->var[i];
    if (!v->conductance) continue;
    char law[600];
    snprintf(law, sizeof law, "%.*s.law", (int)(strlen(v->paths[0]) - strlen(".diameter")), v->paths[0]);
    for (int j = 0; j < d->nvar; ++j)
      for (int p = 0; p < d->var[j].npath; ++p)
        if (!strcmp(d->var[j].paths[p], law))
          return PFAIL(c, d->var[j].where, 0, "sets %s, which conductance variable %s needs laminar, expected the law fixed "
                       "(or separate bore and length variables)", law, v->where);
  }
  return MO_OK;
}

int mo_design_parse(const json_t *vars, const json_t *period, const char *where, const char *file,
                    const mo_jsonloc *L, json_t *scene, int sweep, mo_curve_cache *cache, mo_design *out,
                    mo_error *err) {
  memset(out, 0, sizeof *out);
  pctx c = {file, L, err};
  if (!vars || !json_is_array(vars) || json_array_size(vars) == 0)
    return PFAIL(&c, where, 0, "has no variables, expected a non-empty list of variables");
  size_t n = json_array_size(vars);
  out->var = calloc(n, sizeof *out->var);
  out->cont = calloc(n, sizeof *out->cont);
  out->cat = calloc(n, sizeof *out->cat);
  if (!out->var || !out->cont || !out->cat) return mo_fail(err, MO_ENOMEM, "out of memory");
  int st = MO_OK;
  out->ncomb = 1;
  for (size_t i = 0; i < n && st == MO_OK; ++i) {
    char w[512];
    snprintf(w, sizeof w, "%s[%zu]", where, i);
    out->nvar++;
    st = parse_var(&c, json_array_get(vars, i), w, scene, sweep, &out->var[i]);
    if (st != MO_OK) break;
    if (out->var[i].categorical) {
      out->cat[out->ncat++] = (int)i;
      if (out->ncomb > 10000 / out->var[i].nval) st = PFAIL(&c, w, 0, "too many combinations of categorical values, expected at most 10^4");
      else out->ncomb *= out->var[i].nval;
    } else {
      out->cont[out->ncont++] = (int)i;
    }
    for (size_t j = 0; j < i && st == MO_OK; ++j)
      for (int a = 0; a < out->var[i].npath; ++a)
        for (int b = 0; b < out->var[j].npath; ++b)
          if (!strcmp(out->var[i].paths[a], out->var[j].paths[b]))
            st = PFAIL(&c, w, 0, "path '%s' is already variable %zu, expected each path in one variable", out->var[i].paths[a], j);
    for (size_t j = 0; j < i && st == MO_OK; ++j)
      if (!strcmp(out->var[i].name, out->var[j].name)) {
        char pn[620];
        snprintf(pn, sizeof pn, "%s.name", w);
        st = PFAIL(&c, json_object_get(json_array_get(vars, i), "name") ? pn : w, 0,
                   "'%s' also names variable %zu, expected one name per variable (it labels their columns and the design)",
                   out->var[i].name, j);
      }
  }
  if (st == MO_OK) st = check_law_fixed(&c, out);
  if (st == MO_OK && period) {
    static const char *const keys[] = {"value", "source", NULL};
    char pw[512];
    snprintf(pw, sizeof pw, "%.*s", (int)(strrchr(where, '.') ? strrchr(where, '.') - where : 0), where);
    char pp[600];
    snprintf(pp, sizeof pp, "%s%speriod", pw, pw[0] ? "." : "");
    if (!json_is_object(period)) {
      st = PFAIL(&c, pp, 0, "is not an object, expected {\"value\": T, \"source\": \"id\"}");
    } else if ((st = check_keys(&c, period, pp, keys)) == MO_OK) {
      json_t *T = json_object_get(period, "value"), *src = json_object_get(period, "source");
      json_t *sources = json_object_get(scene, "sources");
      long si = -1;
      char pv[620], ps[620]; /* the value and the source, where they are given */
      snprintf(pv, sizeof pv, "%s.value", pp);
      snprintf(ps, sizeof ps, "%s.source", pp);
      if (!T) {
        st = PFAIL(&c, pp, 0, "missing 'value', expected the fixed period in s");
      } else if (!json_is_number(T) || !(json_number_value(T) > 0.0)) {
        st = PFAIL(&c, pv, 0, "is not a positive number, expected the fixed period in s");
      } else if (src && json_is_string(src)) {
        for (size_t k = 0; k < json_array_size(sources); ++k) {
          json_t *id = json_object_get(json_array_get(sources, k), "id");
          if (id && json_is_string(id) && !strcmp(json_string_value(id), json_string_value(src))) si = (long)k;
        }
      } else if (src && json_is_integer(src)) {
        si = (long)json_integer_value(src);
      } else if (!src && json_array_size(sources) == 1) {
        si = 0;
      }
      if (st == MO_OK && (si < 0 || (size_t)si >= json_array_size(sources)))
        st = PFAIL(&c, src ? ps : pp, 0, "names no source of the scene, expected \"source\": the id of a source with a trapezoid waveform");
      if (st == MO_OK) {
        json_t *wf = json_object_get(json_array_get(sources, (size_t)si), "waveform");
        json_t *shape = wf ? json_object_get(wf, "shape") : NULL;
        if (!shape || !json_is_string(shape) || strcmp(json_string_value(shape), "trapezoid") ||
            json_object_get(wf, "rise_rate") || json_object_get(wf, "fall_rate"))
          st = PFAIL(&c, pp, 0, "source %ld has no trapezoid with rise/hold/fall durations, expected one to couple", si);
      }
      if (st == MO_OK) {
        out->period_on = 1;
        out->period = json_number_value(T);
        char buf[64];
        snprintf(buf, sizeof buf, "sources[%ld].waveform", si);
        if (!(out->period_src = strdup(buf))) st = mo_fail(c.err, MO_ENOMEM, "out of memory");
      }
    }
  }
  /* check every path against the scene loader: apply the midpoint design and
   * load it; an unknown key or a bad value names the variable */
  if (st == MO_OK) {
    double *x = calloc((size_t)(out->ncont + 1), sizeof *x);
    int *idx = calloc((size_t)(out->ncat + 1), sizeof *idx);
    for (int k = 0; x && k < out->ncont; ++k) x[k] = mo_var_unscale(&out->var[out->cont[k]], 0.5);
    for (int comb = 0; st == MO_OK && x && idx && comb < out->ncomb; ++comb) {
      mo_design_combination(out, comb, idx);
      json_t *copy = json_deep_copy(scene);
      char why[256] = "";
      if (!copy || mo_design_apply(out, copy, x, idx, why, sizeof why) != 0) {
        st = PFAIL(&c, where, 0, "cannot apply the design (%s), expected paths of scene fields", why);
      } else {
        json_object_del(copy, "optimize");
        json_object_del(copy, "sweep");
        mo_spec *spec = NULL;
        mo_error e2;
        int r = mo_spec_from_json(copy, file, NULL, cache, &spec, &e2);
        if (r != MO_OK) {
          /* name the variable whose path the loader rejected */
          const char *bad = NULL;
          for (int i = 0; i < out->nvar && !bad; ++i)
            for (int p = 0; p < out->var[i].npath && !bad; ++p) {
              const char *q = strstr(e2.msg, out->var[i].paths[p]);
              if (q) bad = out->var[i].where;
            }
          /* drop the "file:line:col: " of the loader's message */
          const char *msg = strstr(e2.msg, ": ");
          st = PFAIL(&c, bad ? bad : where, 0, "the scene does not accept this design (%s)", msg ? msg + 2 : e2.msg);
        }
        mo_spec_free(spec);
      }
      json_decref(copy);
    }
    free(x);
    free(idx);
  }
  if (st != MO_OK) mo_design_free(out);
  return st;
}
