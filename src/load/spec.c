/*
 * spec.c: scene JSON -> spec, with located error messages.
 *
 * Every object's keys are checked against the keys it may have, every value
 * against its type and range; semantic checks that need the whole scene
 * (ids, topology, periods) are the compiler's (model.c).
 */
#include "load/spec.h"
#include "base/fsutil.h"
#include "base/idmap.h"
#include "base/jsonpath.h"
#include "base/suggest.h"
#include "load/pattern.h"


#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* ---- messages --------------------------------------------------------------- */

/* "file:line:col: path: " and the message (no position when loc is unknown). */
static void vfail_at(const char *file, mo_loc loc, const char *path, mo_error *err, const char *fmt, va_list ap) {
  const char *where = path[0] ? path : "(scene)";
  const char *cut = strlen(where) > MO_SHOWN_PATH_MAX ? "..." : "";
  mo_shown_path_buf fb;
  file = mo_shown_path(file, &fb);
  /* a scene built in memory (or an element added to one) has no position */
  int w = loc.line > 0 ? snprintf(err->msg, sizeof err->msg, "%s:%d:%d: %.*s%s: ", file, loc.line, loc.col, MO_SHOWN_PATH_MAX, where, cut)
                       : snprintf(err->msg, sizeof err->msg, "%s: %.*s%s: ", file, MO_SHOWN_PATH_MAX, where, cut);
  if (w < 0) w = 0;
  if ((size_t)w < sizeof err->msg) vsnprintf(err->msg + w, sizeof err->msg - (size_t)w, fmt, ap);
  mo_error_printable(err->msg);
}

static int vloc_fail(const char *file, const mo_jsonloc *L, mo_error *err, int status,
                     const char *path, int key, const char *fmt, va_list ap) {
  if (!err) return status;
  mo_loc loc = key ? mo_jsonloc_key(L, path) : mo_jsonloc_value(L, path);
  vfail_at(file, loc, path, err, fmt, ap);
  return status;
}

int mo_loc_fail(const char *file, const mo_jsonloc *L, mo_error *err, int status,
                const char *path, int key, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vloc_fail(file, L, err, status, path, key, fmt, ap);
  va_end(ap);
  return status;
}

int(mo_spec_fail)(const mo_spec *spec, mo_error *err, int status, const char *path, int key,
                 const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vloc_fail(spec->file, spec->locator, err, status, path, key, fmt, ap);
  va_end(ap);
  return status;
}

int(mo_spec_elem_fail)(const mo_spec *spec, mo_error *err, const mo_spec_origin *at, const char *field,
                      const char *fmt, ...) {
  if (!err) return MO_ESCENE;
  va_list ap;
  va_start(ap, fmt);
  char p[512];
  mo_loc loc = at->loc;
  if (at->pattern < 0 && field) {
    /* a hand-written element's field; a defaulted one (no such key) at its object */
    snprintf(p, sizeof p, "%s.%s", at->path, field);
    mo_loc lf = mo_jsonloc_value(spec->locator, p);
    if (lf.line > 0) loc = lf;
  } else {
    /* the object itself, or the template a generated element was made from */
    snprintf(p, sizeof p, "%s", at->path);
  }
  vfail_at(spec->file, loc, p, err, fmt, ap);
  va_end(ap);
  return MO_ESCENE;
}

const char *mo_spec_intern(mo_spec *s, const char *str) {
  if (s->npool == s->cappool) {
    int cap = s->cappool ? 2 * s->cappool : 16;
    char **np = realloc(s->pool, (size_t)cap * sizeof *np);
    if (!np) return NULL;
    s->pool = np;
    s->cappool = cap;
  }
  char *copy = strdup(str);
  if (copy) s->pool[s->npool++] = copy;
  return copy;
}

/* ---- typed access --------------------------------------------------------- */

typedef mo_spec_reader ctx;

#define FAIL(c, path, key, ...) mo_spec_fail((c)->spec, (c)->err, MO_ESCENE, path, key, __VA_ARGS__)

static const char *json_kind(const json_t *v) {
  switch (json_typeof(v)) {
  case JSON_OBJECT: return "an object";
  case JSON_ARRAY: return "an array";
  case JSON_STRING: return "a string";
  case JSON_INTEGER:
  case JSON_REAL: return "a number";
  case JSON_TRUE:
  case JSON_FALSE: return "a boolean";
  case JSON_NULL: return "null";
  }
  return "a value";
}

static void join(char *out, size_t len, const char *base, const char *key) {
  if (base[0])
    snprintf(out, len, "%s.%s", base, key);
  else
    snprintf(out, len, "%s", key);
}

static int fail_at(const char *file, mo_loc loc, const char *path, mo_error *err, int status, const char *fmt, ...)
    __attribute__((format(printf, 6, 7)));
static int fail_at(const char *file, mo_loc loc, const char *path, mo_error *err, int status, const char *fmt, ...) {
  if (!err) return status;
  va_list ap;
  va_start(ap, fmt);
  vfail_at(file, loc, path, err, fmt, ap);
  va_end(ap);
  return status;
}

/* A key of where that allowed does not list, at the key: found by its whole
 * member path (a long key, or one with '.' or '[' in it, must still be located). */
static int fail_unknown_key(const char *file, const mo_jsonloc *L, mo_error *err, const char *where, const char *key,
                            const char *const *allowed) {
  char one[1];
  size_t n = mo_jsonloc_member(one, sizeof one, where, key) + 1;
  char *member = malloc(n), *shown = malloc(n);
  if (!member || !shown) {
    free(member);
    free(shown);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  mo_jsonloc_member(member, n, where, key);
  join(shown, n, where, key);
  char list[600];
  size_t used = 0;
  list[0] = '\0';
  for (const char *const *a = allowed; *a && used + 1 < sizeof list; ++a) {
    int w = snprintf(list + used, sizeof list - used, "%s%s", used ? ", " : "", *a);
    if (w < 0) break;
    used += (size_t)w;
  }
  int nallowed = 0;
  while (allowed[nallowed]) ++nallowed;
  char msg[MO_ERROR_MAX];
  snprintf(msg, sizeof msg, "unknown key '%.*s%s', expected one of: %s", MO_SHOWN_PATH_MAX, key,
           strlen(key) > MO_SHOWN_PATH_MAX ? "..." : "", list);
  mo_suggest_append(msg, sizeof msg, key, allowed, nallowed);
  int st = fail_at(file, mo_jsonloc_key(L, member), shown, err, MO_ESCENE, "%s", msg);
  free(member);
  free(shown);
  return st;
}

int mo_check_keys(const char *file, const mo_jsonloc *L, mo_error *err, const json_t *obj, const char *where,
                  const char *const *allowed) {
  const char *key;
  json_t *val;
  json_object_foreach((json_t *)obj, key, val) {
    int ok = 0;
    for (const char *const *a = allowed; *a; ++a) ok |= strcmp(*a, key) == 0;
    if (!ok) return fail_unknown_key(file, L, err, where, key, allowed);
  }
  (void)val;
  return MO_OK;
}

static int check_keys(ctx *c, const json_t *obj, const char *path, const char *const *allowed) {
  return mo_check_keys(c->spec->file, c->spec->locator, c->err, obj, path, allowed);
}

/* Range classes for numbers (spec.h). */
enum { ANY = MO_READ_ANY, POSITIVE = MO_READ_POSITIVE, NONNEG = MO_READ_NONNEG };

typedef struct read_range {
  double lo;
  int lo_in;
  double hi;
  const char *what, *unit, *why;
} read_range;

static const read_range read_ranges[MO_READ_RANGE_COUNT] = {
#define RANGE_ROW(name, lo, lo_in, hi, what, unit, why) {lo, lo_in, hi, what, unit, why},
    MO_READ_RANGE_LIST(RANGE_ROW)
#undef RANGE_ROW
};

int mo_read_in_range(mo_read_range r, double x) {
  const read_range *g = &read_ranges[r];
  return (g->lo_in ? x >= g->lo : x > g->lo) && x <= g->hi;
}

/* "is X, expected ..." for a number outside range class r. */
static int fail_range(ctx *c, const char *p, mo_read_range r, double x) {
  const read_range *g = &read_ranges[r];
  if (!isfinite(g->hi)) return FAIL(c, p, 0, "is %g, expected %s", x, g->what);
  return FAIL(c, p, 0, "is %g, expected %s from %g to %g %s (%s)", x, g->what, g->lo, g->hi, g->unit, g->why);
}

static int get_number(ctx *c, const json_t *obj, const char *path, const char *key, int range,
                      int required, double *out) {
  json_t *v = json_object_get(obj, key);
  char p[512];
  join(p, sizeof p, path, key);
  if (!v) {
    if (required) return FAIL(c, path, 0, "missing '%s', expected a number", key);
    return MO_OK;
  }
  if (json_is_array(v) && c->nelem > 0) {
    /* a template's field: one number per generated element */
    if (json_array_size(v) != (size_t)c->nelem)
      return FAIL(c, p, 0, "has %zu value%s, expected one number or a list of %d, one per %s", json_array_size(v),
                  json_array_size(v) == 1 ? "" : "s", c->nelem, c->elem_what ? c->elem_what : "generated element");
    size_t len = strlen(p);
    snprintf(p + len, sizeof p - len, "[%d]", c->elem);
    v = json_array_get(v, (size_t)c->elem);
  }
  if (!json_is_number(v)) return FAIL(c, p, 0, "is %s, expected a number", json_kind(v));
  double x = json_number_value(v);
  if (!isfinite(x)) return FAIL(c, p, 0, "is not finite, expected a finite number");
  if (!mo_read_in_range(range, x)) return fail_range(c, p, range, x);
  *out = x;
  return MO_OK;
}

static int get_long(ctx *c, const json_t *obj, const char *path, const char *key, long min, long max,
                    int required, long *out) {
  json_t *v = json_object_get(obj, key);
  char p[512];
  join(p, sizeof p, path, key);
  if (!v) return required ? FAIL(c, path, 0, "missing '%s', expected an integer in [%ld, %ld]", key, min, max) : MO_OK;
  if (json_is_real(v)) return FAIL(c, p, 0, "is %g, expected an integer in [%ld, %ld]", json_real_value(v), min, max);
  if (!json_is_integer(v)) return FAIL(c, p, 0, "is %s, expected an integer", json_kind(v));
  json_int_t x = json_integer_value(v);
  if (x < min || x > max) return FAIL(c, p, 0, "is %lld, expected an integer in [%ld, %ld]", (long long)x, min, max);
  *out = (long)x;
  return MO_OK;
}

static int get_int(ctx *c, const json_t *obj, const char *path, const char *key, int min,
                   int max, int *out) {
  long x = *out;
  int st = get_long(c, obj, path, key, min, max, 0, &x);
  *out = (int)x;
  return st;
}

static int get_bool(ctx *c, const json_t *obj, const char *path, const char *key, int *out) {
  json_t *v = json_object_get(obj, key);
  char p[512];
  join(p, sizeof p, path, key);
  if (!v) return MO_OK;
  if (!json_is_boolean(v)) return FAIL(c, p, 0, "is %s, expected true or false", json_kind(v));
  *out = json_is_true(v);
  return MO_OK;
}

/* A string (required or not); *out is a new copy or stays NULL. */
static int get_string(ctx *c, const json_t *obj, const char *path, const char *key, int required,
                      char **out) {
  json_t *v = json_object_get(obj, key);
  char p[512];
  join(p, sizeof p, path, key);
  if (!v) {
    if (required) return FAIL(c, path, 0, "missing '%s', expected a string", key);
    return MO_OK;
  }
  if (!json_is_string(v)) return FAIL(c, p, 0, "is %s, expected a string", json_kind(v));
  char *s = strdup(json_string_value(v));
  if (!s) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  *out = s;
  return MO_OK;
}

/* "unknown WHAT 'value', expected "a", "b" or "c"EXTRA" and a "did you mean"
 * (names NULL-terminated; extra e.g. " or an object", may be ""). */
static int fail_choice(ctx *c, const char *path, const char *what, const char *value, const char *const *names,
                       const char *extra) {
  char list[512] = "", msg[MO_ERROR_MAX];
  int n = 0;
  while (names[n]) ++n;
  size_t used = 0;
  for (int i = 0; i < n && used < sizeof list; ++i) {
    int w = snprintf(list + used, sizeof list - used, "%s\"%s\"", i == 0 ? "" : i + 1 == n && !extra[0] ? " or " : ", ",
                     names[i]);
    if (w > 0) used += (size_t)w;
  }
  snprintf(msg, sizeof msg, "unknown %s '%.200s', expected %s%s", what, value, list, extra);
  mo_suggest_append(msg, sizeof msg, value, names, n);
  return FAIL(c, path, 0, "%s", msg);
}

static int valid_id(const char *s) {
  if (!s[0]) return 0;
  for (const char *q = s; *q; ++q) {
    char ch = *q;
    if (!((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
          ch == '_' || ch == '-'))
      return 0;
  }
  return 1;
}

static int get_id(ctx *c, const json_t *obj, const char *path, const char *key, int required,
                  char **out) {
  int st = get_string(c, obj, path, key, required, out);
  if (st != MO_OK || !*out) return st;
  if (!valid_id(*out)) {
    char p[512];
    join(p, sizeof p, path, key);
    int r = FAIL(c, p, 0, "'%s' is not a valid id, expected letters, digits, '_' or '-'", *out);
    free(*out); /* the caller owns nothing on failure */
    *out = NULL;
    return r;
  }
  return MO_OK;
}

static int get_object(ctx *c, const json_t *parent, const char *path, const char *key,
                      json_t **out) {
  json_t *v = json_object_get(parent, key);
  *out = NULL;
  if (!v) return MO_OK;
  if (!json_is_object(v)) {
    char p[512];
    join(p, sizeof p, path, key);
    return FAIL(c, p, 0, "is %s, expected an object", json_kind(v));
  }
  *out = v;
  return MO_OK;
}

static int get_array(ctx *c, const json_t *parent, const char *path, const char *key,
                     int required, json_t **out) {
  json_t *v = json_object_get(parent, key);
  *out = NULL;
  char p[512];
  join(p, sizeof p, path, key);
  if (!v) {
    if (required) return FAIL(c, path, 0, "missing '%s', expected an array", key);
    return MO_OK;
  }
  if (!json_is_array(v)) return FAIL(c, p, 0, "is %s, expected an array", json_kind(v));
  *out = v;
  return MO_OK;
}

/* The typed access above, for the pattern expander (load/spec.h). */
int(mo_read_fail)(ctx *c, const char *path, int key, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vloc_fail(c->spec->file, c->spec->locator, c->err, MO_ESCENE, path, key, fmt, ap);
  va_end(ap);
  return MO_ESCENE;
}

int mo_read_keys(ctx *c, const json_t *obj, const char *path, const char *const *allowed) {
  return check_keys(c, obj, path, allowed);
}

int mo_read_number(ctx *c, const json_t *obj, const char *path, const char *key, mo_read_range range, int required,
                   double *out) {
  return get_number(c, obj, path, key, (int)range, required, out);
}

int mo_read_int(ctx *c, const json_t *obj, const char *path, const char *key, long min, long max, int required,
                long *out) {
  return get_long(c, obj, path, key, min, max, required, out);
}

int mo_read_id(ctx *c, const json_t *obj, const char *path, const char *key, int required, char **out) {
  *out = NULL;
  return get_id(c, obj, path, key, required, out);
}

int mo_read_object(ctx *c, const json_t *obj, const char *path, const char *key, int required, json_t **out) {
  int st = get_object(c, obj, path, key, out);
  if (st == MO_OK && !*out && required) return FAIL(c, path, 0, "missing '%s', expected an object", key);
  return st;
}

/* ---- elements ----------------------------------------------------------- */

/* The origin of a hand-written element: its path (kept by the spec) and position. */
static int origin_here(ctx *c, const char *path, mo_spec_origin *at) {
  at->path = mo_spec_intern(c->spec, path);
  at->loc = mo_jsonloc_value(c->spec->locator, path);
  at->pattern = -1;
  return at->path ? MO_OK : mo_fail(c->err, MO_ENOMEM, "out of memory");
}

/* A ramp given as a duration ("rise") or as a rate ("rise_rate", Pa/s over high - low), not both. */
static int parse_ramp(ctx *c, const json_t *wf, const char *path, const char *name, const char *rate_name,
                      const mo_trapezoid_def *d, double *dur) {
  int has_d = json_object_get(wf, name) != NULL, has_r = json_object_get(wf, rate_name) != NULL;
  char pr[512];
  join(pr, sizeof pr, path, rate_name);
  if (has_d && has_r) return FAIL(c, pr, 1, "given together with '%s', expected one of %s and %s", name, name, rate_name);
  if (has_d) return get_number(c, wf, path, name, NONNEG, 0, dur);
  if (!has_r) return MO_OK;
  double rate = 0.0;
  int st = get_number(c, wf, path, rate_name, POSITIVE, 0, &rate);
  if (st == MO_OK) *dur = fabs(d->high - d->low) / rate;
  return st;
}

static int parse_trapezoid(ctx *c, const json_t *wf, const char *path, mo_spec_waveform *out) {
  static const char *const keys[] = {"shape", "low", "high", "rise", "hold", "fall",
                                     "rest", "delay", "rise_rate", "fall_rate", NULL};
  out->shape = MO_SHAPE_TRAPEZOID;
  int st = check_keys(c, wf, path, keys);
  if (st != MO_OK) return st;
  mo_trapezoid_def *d = &out->trap;
  *d = mo_trapezoid_default();
  if ((st = get_number(c, wf, path, "low", ANY, 0, &d->low)) != MO_OK) return st;
  if ((st = get_number(c, wf, path, "high", ANY, 1, &d->high)) != MO_OK) return st;
  if ((st = get_number(c, wf, path, "hold", NONNEG, 0, &d->hold)) != MO_OK) return st;
  if ((st = get_number(c, wf, path, "rest", NONNEG, 0, &d->rest)) != MO_OK) return st;
  if ((st = get_number(c, wf, path, "delay", ANY, 0, &d->delay)) != MO_OK) return st;
  if ((st = parse_ramp(c, wf, path, "rise", "rise_rate", d, &d->rise)) != MO_OK) return st;
  if ((st = parse_ramp(c, wf, path, "fall", "fall_rate", d, &d->fall)) != MO_OK) return st;
  if (!(d->rise + d->hold + d->fall + d->rest > 0.0))
    return FAIL(c, path, 0, "period rise + hold + fall + rest is 0, expected a positive period");
  out->delay = d->delay;
  return MO_OK;
}

static int parse_points(ctx *c, const json_t *wf, const char *path, mo_spec_waveform *out) {
  static const char *const keys[] = {"shape", "points", "delay", NULL};
  out->shape = MO_SHAPE_POINTS;
  int st = check_keys(c, wf, path, keys);
  if (st != MO_OK) return st;
  json_t *pts;
  if ((st = get_array(c, wf, path, "points", 1, &pts)) != MO_OK) return st;
  char pp[512];
  join(pp, sizeof pp, path, "points");
  size_t n = json_array_size(pts);
  if (n < 2) return FAIL(c, pp, 0, "has %zu point%s, expected at least 2 [t, p] pairs", n, n == 1 ? "" : "s");
  out->pt = malloc(n * sizeof *out->pt);
  out->pp = malloc(n * sizeof *out->pp);
  if (!out->pt || !out->pp) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  out->npoints = (int)n;
  for (size_t i = 0; i < n; ++i) {
    json_t *e = json_array_get(pts, i);
    char pe[600];
    snprintf(pe, sizeof pe, "%s[%zu]", pp, i);
    if (!json_is_array(e) || json_array_size(e) != 2 || !json_is_number(json_array_get(e, 0)) ||
        !json_is_number(json_array_get(e, 1)))
      return FAIL(c, pe, 0, "is not a pair of numbers, expected [t, p] in s and Pa");
    out->pt[i] = json_number_value(json_array_get(e, 0));
    out->pp[i] = json_number_value(json_array_get(e, 1));
    if (i > 0 && !(out->pt[i] > out->pt[i - 1]))
      return FAIL(c, pe, 0, "time %g s is not after the previous point's %g s, expected strictly increasing times",
                  out->pt[i], out->pt[i - 1]);
  }
  out->delay = 0.0;
  return get_number(c, wf, path, "delay", ANY, 0, &out->delay);
}

static int parse_waveform(ctx *c, const json_t *wf, const char *path, mo_spec_waveform *out) {
  out->loc = mo_jsonloc_value(c->spec->locator, path);
  char *shape = NULL;
  int st = get_string(c, wf, path, "shape", 1, &shape);
  if (st != MO_OK) return st;
  if (strcmp(shape, "trapezoid") == 0) st = parse_trapezoid(c, wf, path, out);
  else if (strcmp(shape, "points") == 0) st = parse_points(c, wf, path, out);
  else {
    static const char *const shapes[] = {"trapezoid", "points", NULL};
    char p[512];
    join(p, sizeof p, path, "shape");
    st = fail_choice(c, p, "shape", shape, shapes, "");
  }
  free(shape);
  return st;
}

static int parse_sources(ctx *c, const json_t *root) {
  static const char *const keys[] = {"id", "waveform", NULL};
  json_t *arr;
  int st;
  if ((st = get_array(c, root, "", "sources", 1, &arr)) != MO_OK) return st;
  size_t n = json_array_size(arr);
  if (n == 0) return FAIL(c, "sources", 0, "is empty, expected at least one pressure source");
  c->spec->src = calloc(n, sizeof *c->spec->src);
  if (!c->spec->src) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  c->spec->nsrc = (int)n;
  for (size_t i = 0; i < n; ++i) {
    json_t *o = json_array_get(arr, i);
    mo_spec_source *s = &c->spec->src[i];
    char path[64];
    snprintf(path, sizeof path, "sources[%zu]", i);
    if ((st = origin_here(c, path, &s->at)) != MO_OK) return st;
    if (!json_is_object(o)) return FAIL(c, path, 0, "is %s, expected an object", json_kind(o));
    if ((st = check_keys(c, o, path, keys)) != MO_OK) return st;
    if ((st = get_id(c, o, path, "id", 1, &s->id)) != MO_OK) return st;
    json_t *wf;
    if ((st = get_object(c, o, path, "waveform", &wf)) != MO_OK) return st;
    if (!wf) return FAIL(c, path, 0, "missing 'waveform', expected an object");
    char wp[128];
    join(wp, sizeof wp, path, "waveform");
    if ((st = parse_waveform(c, wf, wp, &s->wf)) != MO_OK) return st;
  }
  return MO_OK;
}

const char *const mo_actuator_keys[] = {"id", "type", "curve", "initial_volume", "unpressurised_volume", NULL};
const char *const mo_restrictor_keys[] = {"id", "from", "to", "law", "diameter", "length", "regularization_dp", NULL};

/* Whether msg starts with "file:LINE:". */
static int located_in(const char *msg, const char *file) {
  mo_shown_path_buf fb;
  file = mo_shown_path(file, &fb); /* as the reader shows it */
  size_t n = strlen(file);
  return !strncmp(msg, file, n) && msg[n] == ':' && msg[n + 1] >= '0' && msg[n + 1] <= '9';
}

/* An actuator's curve: a shipped type or a curve file, resolved through the cache. */
static int parse_actuator_curve(ctx *c, const json_t *o, const char *path, mo_spec_actuator *a) {
  int st;
  if ((st = get_string(c, o, path, "type", 0, &a->type)) != MO_OK) return st;
  if ((st = get_string(c, o, path, "curve", 0, &a->curve_file)) != MO_OK) return st;
  if (a->type && a->curve_file) {
    char p[512];
    join(p, sizeof p, path, "curve");
    return FAIL(c, p, 1, "given together with 'type', expected either a shipped type or a curve file");
  }
  if (!a->type && !a->curve_file)
    return FAIL(c, path, 0, "has neither 'type' nor 'curve', expected a shipped type (M, NM-low, NM-high) or a curve file");
  char file[MO_PATH_BUF];
  char field[512];
  mo_shown_path_buf fb;
  if (a->type) {
    join(field, sizeof field, path, "type");
    if (!valid_id(a->type))
      return FAIL(c, field, 0, "'%s' is not a type name, expected a name such as M, NM-low or NM-high", a->type);
    mo_error e2;
    if (mo_find_type_curve(c->spec->dir, a->type, file, sizeof file, &e2) != MO_OK) {
      static const char *const shipped[] = {"M", "NM-low", "NM-high"};
      char msg[MO_ERROR_MAX];
      snprintf(msg, sizeof msg, "unknown actuator type '%.100s' (%.600s), expected a shipped type (M, NM-low, NM-high) or \"curve\": \"file.csv\"",
               a->type, e2.msg);
      mo_suggest_append(msg, sizeof msg, a->type, shipped, 3);
      return FAIL(c, field, 0, "%s", msg);
    }
  } else {
    join(field, sizeof field, path, "curve");
    if (a->curve_file[0] == '/')
      snprintf(file, sizeof file, "%s", a->curve_file);
    else
      snprintf(file, sizeof file, "%s/%s", c->spec->dir, a->curve_file);
    struct stat sb;
    if (stat(file, &sb) != 0)
      return FAIL(c, field, 0, "curve file '%s' not found, expected a CSV file (paths are relative to the scene file)",
                  mo_shown_path(file, &fb));
    if (!S_ISREG(sb.st_mode)) return FAIL(c, field, 0, "'%s' is not a regular file, expected a CSV file", mo_shown_path(file, &fb));
  }
  const char *base = strrchr(file, '/');
  char name[MO_PATH_BUF];
  snprintf(name, sizeof name, "%s", a->type ? a->type : (base ? base + 1 : file));
  int st2 = mo_curve_cache_get(c->cache, file, name, &a->curve, c->err);
  if (st2 != MO_ECURVE || located_in(c->err->msg, file)) return st2; /* the reader's message names the file, line and column */
  mo_error inner = *c->err; /* the file as a whole (unreadable, too large): say which key names it */
  return FAIL(c, field, 0, "%s", inner.msg);
}

/* An actuator's numbers: initial and unpressurised volumes. */
static int parse_actuator_numbers(ctx *c, const json_t *o, const char *path, mo_spec_actuator *a) {
  int st;
  a->has_initial = 0;
  a->initial_volume = 0.0;
  a->gas_volume = 0.0;
  if (json_object_get(o, "initial_volume")) {
    if ((st = get_number(c, o, path, "initial_volume", ANY, 0, &a->initial_volume)) != MO_OK) return st;
    a->has_initial = 1;
  }
  return get_number(c, o, path, "unpressurised_volume", POSITIVE, 0, &a->gas_volume);
}

int mo_read_actuator_body(ctx *c, const json_t *o, const char *path, mo_spec_actuator *a) {
  int st = parse_actuator_curve(c, o, path, a);
  return st == MO_OK ? parse_actuator_numbers(c, o, path, a) : st;
}

int mo_read_actuator_numbers(ctx *c, const json_t *o, const char *path, mo_spec_actuator *a) {
  return parse_actuator_numbers(c, o, path, a);
}

static int parse_actuators(ctx *c, const json_t *root) {
  json_t *arr;
  int st;
  /* a scene whose actuators all come from patterns may leave the list out */
  if ((st = get_array(c, root, "", "actuators", !json_object_get(root, "patterns"), &arr)) != MO_OK) return st;
  size_t n = arr ? json_array_size(arr) : 0;
  if (n == 0 && arr && !json_object_get(root, "patterns"))
    return FAIL(c, "actuators", 0, "is empty, expected at least one actuator");
  if (n == 0) return MO_OK;
  c->spec->act = calloc(n, sizeof *c->spec->act);
  if (!c->spec->act) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  c->spec->nact = (int)n;
  for (size_t i = 0; i < n; ++i) {
    json_t *o = json_array_get(arr, i);
    mo_spec_actuator *a = &c->spec->act[i];
    char path[64];
    snprintf(path, sizeof path, "actuators[%zu]", i);
    if ((st = origin_here(c, path, &a->at)) != MO_OK) return st;
    if (!json_is_object(o)) return FAIL(c, path, 0, "is %s, expected an object", json_kind(o));
    if ((st = check_keys(c, o, path, mo_actuator_keys)) != MO_OK) return st;
    if ((st = get_id(c, o, path, "id", 1, &a->id)) != MO_OK) return st;
    if ((st = mo_read_actuator_body(c, o, path, a)) != MO_OK) return st;
  }
  return MO_OK;
}

/* A tube's laminar conductance G = pi d^4 / (128 mu L) and friction
 * coefficient K = 8 rho f L / (pi^2 d^5) (physics/restrictor.c) must be
 * finite and nonzero: a bore of 1e300 m or a length of 1e-320 m overflows
 * them, and the solver failed at t = 0. */
static int check_flow_coefficients(ctx *c, const char *path, const mo_spec_restrictor *r) {
  mo_flow_law f = mo_flow_law_make(r->law, r->diameter, r->length, &c->spec->fluid, r->dp0);
  if (isfinite(f.G) && f.G > 0.0 && isfinite(f.K) && f.K > 0.0) return MO_OK;
  const mo_fluid *fl = &c->spec->fluid;
  return FAIL(c, path, 0,
              "the conductance G = pi d^4 / (128 mu L) = %g m^3/(s Pa) and the friction coefficient K = 8 rho f L / (pi^2 d^5) = "
              "%g Pa s^2/m^6 of d = %g m, L = %g m (fluid mu = %g Pa s, rho = %g kg/m^3, f = %g), expected a bore, length and "
              "fluid that make both finite and nonzero",
              f.G, f.K, r->diameter, r->length, fl->viscosity, fl->density, fl->friction_factor);
}

int mo_read_restrictor_body(ctx *c, const json_t *o, const char *path, mo_spec_restrictor *r) {
  char *law = NULL;
  int st;
  if ((st = get_string(c, o, path, "law", 1, &law)) != MO_OK) return st;
  int bad = mo_law_parse(law, &r->law);
  char pl[512];
  join(pl, sizeof pl, path, "law");
  if (bad) {
    char msg[MO_ERROR_MAX];
    snprintf(msg, sizeof msg, "unknown law '%.200s', expected one of %s", law, mo_law_names());
    mo_suggest_append(msg, sizeof msg, law, mo_law_name_list(), MO_LAW_COUNT);
    free(law);
    return FAIL(c, pl, 0, "%s", msg);
  }
  free(law);
  r->dp0 = MO_DARCY_DP0_DEFAULT;
  r->diameter = r->length = 0.0;
  if (r->law == MO_LAW_NONE) {
    const char *unused[] = {"diameter", "length", "regularization_dp"};
    for (int k = 0; k < 3; ++k) {
      if (json_object_get(o, unused[k])) {
        char pu[512];
        join(pu, sizeof pu, path, unused[k]);
        return FAIL(c, pu, 1, "has no effect on a rigid link (law \"none\"), expected no '%s'", unused[k]);
      }
    }
    return MO_OK;
  }
  if ((st = get_number(c, o, path, "diameter", MO_READ_TUBE_BORE, 1, &r->diameter)) != MO_OK) return st;
  if ((st = get_number(c, o, path, "length", MO_READ_TUBE_LENGTH, 1, &r->length)) != MO_OK) return st;
  if ((st = get_number(c, o, path, "regularization_dp", POSITIVE, 0, &r->dp0)) != MO_OK) return st;
  if (!mo_law_has_core(r->law) && json_object_get(o, "regularization_dp")) {
    char pu[512];
    join(pu, sizeof pu, path, "regularization_dp");
    return FAIL(c, pu, 1, "only used by laws with a laminar core (darcy), expected no 'regularization_dp' for law \"%s\"",
                mo_law_name(r->law));
  }
  return check_flow_coefficients(c, path, r);
}

static int parse_restrictors(ctx *c, const json_t *root) {
  json_t *arr;
  int st;
  if ((st = get_array(c, root, "", "restrictors", 0, &arr)) != MO_OK) return st;
  size_t n = arr ? json_array_size(arr) : 0;
  if (n == 0) return MO_OK;
  c->spec->res = calloc(n, sizeof *c->spec->res);
  if (!c->spec->res) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  c->spec->nres = (int)n;
  for (size_t i = 0; i < n; ++i) {
    json_t *o = json_array_get(arr, i);
    mo_spec_restrictor *r = &c->spec->res[i];
    char path[64];
    snprintf(path, sizeof path, "restrictors[%zu]", i);
    if ((st = origin_here(c, path, &r->at)) != MO_OK) return st;
    if (!json_is_object(o)) return FAIL(c, path, 0, "is %s, expected an object", json_kind(o));
    if ((st = check_keys(c, o, path, mo_restrictor_keys)) != MO_OK) return st;
    if ((st = get_id(c, o, path, "id", 0, &r->id)) != MO_OK) return st;
    if (!r->id) {
      char buf[32];
      snprintf(buf, sizeof buf, "r%zu", i);
      r->id = strdup(buf);
      if (!r->id) return mo_fail(c->err, MO_ENOMEM, "out of memory");
    }
    if ((st = get_id(c, o, path, "from", 1, &r->from)) != MO_OK) return st;
    if ((st = get_id(c, o, path, "to", 1, &r->to)) != MO_OK) return st;
    char pf[128], pt[128];
    join(pf, sizeof pf, path, "from");
    join(pt, sizeof pt, path, "to");
    r->from_loc = mo_jsonloc_value(c->spec->locator, pf);
    r->to_loc = mo_jsonloc_value(c->spec->locator, pt);
    if ((st = mo_read_restrictor_body(c, o, path, r)) != MO_OK) return st;
  }
  return MO_OK;
}

/* A list of actuator ids (at least min of them). */
static int parse_id_list(ctx *c, const json_t *arr, const char *path, int min, int *n_out,
                         char ***ids, mo_loc **locs) {
  size_t n = json_array_size(arr);
  if ((int)n < min) return FAIL(c, path, 0, "has %zu entr%s, expected at least %d actuator ids", n, n == 1 ? "y" : "ies", min);
  *ids = calloc(n ? n : 1, sizeof **ids);
  *locs = calloc(n ? n : 1, sizeof **locs);
  if (!*ids || !*locs) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  *n_out = (int)n;
  for (size_t i = 0; i < n; ++i) {
    json_t *e = json_array_get(arr, i);
    char pe[128];
    snprintf(pe, sizeof pe, "%s[%zu]", path, i);
    (*locs)[i] = mo_jsonloc_value(c->spec->locator, pe);
    if (!json_is_string(e)) return FAIL(c, pe, 0, "is %s, expected an actuator id", json_kind(e));
    (*ids)[i] = strdup(json_string_value(e));
    if (!(*ids)[i]) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  }
  return MO_OK;
}

/* "segment_length": one number for all n segments, or one per segment (default MO_SEGMENT_LENGTH_DEFAULT). */
static int get_segment_lengths(ctx *c, const json_t *o, const char *path, int n, double *len) {
  for (int i = 0; i < n; ++i) len[i] = MO_SEGMENT_LENGTH_DEFAULT;
  json_t *sl = json_object_get(o, "segment_length");
  char p[512];
  join(p, sizeof p, path, "segment_length");
  if (sl && json_is_array(sl)) {
    if ((int)json_array_size(sl) != n)
      return FAIL(c, p, 0, "has %zu lengths, expected one per segment (%d)", json_array_size(sl), n);
    for (int i = 0; i < n; ++i) {
      json_t *e = json_array_get(sl, (size_t)i);
      char pe[600];
      snprintf(pe, sizeof pe, "%s[%d]", p, i);
      if (!json_is_number(e) || !(json_number_value(e) > 0.0))
        return FAIL(c, pe, 0, "is not a positive number, expected a segment length in m");
      len[i] = json_number_value(e);
    }
  } else if (sl) {
    double L = 0.0;
    int st = get_number(c, o, path, "segment_length", POSITIVE, 0, &L);
    if (st != MO_OK) return st;
    for (int i = 0; i < n; ++i) len[i] = L;
  }
  return MO_OK;
}

static int parse_cilium(ctx *c, const json_t *root) {
  static const char *const keys[] = {"segments", "segment_length", "gap", "channel_height", NULL};
  json_t *o;
  int st;
  if ((st = get_object(c, root, "", "cilium", &o)) != MO_OK || !o) return st;
  mo_spec_cilium *ci = &c->spec->cilium;
  ci->present = 1;
  ci->loc = mo_jsonloc_value(c->spec->locator, "cilium");
  if ((st = check_keys(c, o, "cilium", keys)) != MO_OK) return st;
  json_t *segs;
  if ((st = get_array(c, o, "cilium", "segments", 1, &segs)) != MO_OK) return st;
  if ((st = parse_id_list(c, segs, "cilium.segments", 1, &ci->nseg, &ci->segments, &ci->seg_loc)) != MO_OK)
    return st;
  ci->seg_length = malloc((size_t)ci->nseg * sizeof *ci->seg_length);
  if (!ci->seg_length) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  if ((st = get_segment_lengths(c, o, "cilium", ci->nseg, ci->seg_length)) != MO_OK) return st;
  ci->gap = 0.0;
  if ((st = get_number(c, o, "cilium", "gap", NONNEG, 0, &ci->gap)) != MO_OK) return st;
  ci->channel_height = MO_CHANNEL_HEIGHT_DEFAULT;
  if ((st = get_number(c, o, "cilium", "channel_height", POSITIVE, 0, &ci->channel_height)) != MO_OK) return st;
  return MO_OK;
}

/* "actuators": "<pattern id>": the actuators of a chain or tree pattern, in generation order. */
static int array_from_pattern(ctx *c, const char *id, mo_spec_array *ar) {
  const char *P = "array.actuators";
  mo_spec *s = c->spec;
  int k = mo_pattern_find(s, id);
  if (k < 0) {
    char msg[MO_ERROR_MAX];
    snprintf(msg, sizeof msg, "names no pattern '%.200s', expected a list of actuator ids or the id of a chain or tree pattern", id);
    const char **ids = malloc((size_t)(s->npat > 0 ? s->npat : 1) * sizeof *ids);
    for (int i = 0; ids && i < s->npat; ++i) ids[i] = s->pat[i].id;
    if (ids) mo_suggest_append(msg, sizeof msg, id, ids, s->npat);
    free(ids);
    return FAIL(c, P, 0, "%s", msg);
  }
  const mo_spec_pattern *pt = &s->pat[k];
  if (pt->kind == MO_PATTERN_CARPET)
    return FAIL(c, P, 0,
                "names the carpet pattern '%s' (%s), whose cilia have two segments each, expected a chain or tree pattern "
                "(the carpet's grid is kept for its own analysis; for an array along one row, list its bases: [\"%s-1-1-base\", \"%s-1-2-base\", ...])",
                id, pt->at.path, id, id);
  if (pt->nact < 2)
    return FAIL(c, P, 0, "names pattern '%s', which makes %d actuator, expected at least 2 for an array", id, pt->nact);
  ar->actuators = calloc((size_t)pt->nact, sizeof *ar->actuators);
  ar->act_loc = calloc((size_t)pt->nact, sizeof *ar->act_loc);
  if (!ar->actuators || !ar->act_loc) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  ar->by_pattern = 1;
  mo_loc here = mo_jsonloc_value(s->locator, P);
  for (int i = 0; i < pt->nact; ++i) {
    if (!(ar->actuators[i] = strdup(s->act[pt->act0 + i].id))) return mo_fail(c->err, MO_ENOMEM, "out of memory");
    ar->act_loc[i] = here;
    ar->n = i + 1;
  }
  return MO_OK;
}

static int parse_array(ctx *c, const json_t *root) {
  static const char *const keys[] = {"actuators", "spacing", "segment_length", NULL};
  json_t *o;
  int st;
  if ((st = get_object(c, root, "", "array", &o)) != MO_OK || !o) return st;
  mo_spec_array *ar = &c->spec->array;
  ar->present = 1;
  ar->loc = mo_jsonloc_value(c->spec->locator, "array");
  if ((st = check_keys(c, o, "array", keys)) != MO_OK) return st;
  json_t *ids = json_object_get(o, "actuators");
  if (ids && json_is_string(ids)) {
    if ((st = array_from_pattern(c, json_string_value(ids), ar)) != MO_OK) return st;
  } else {
    if ((st = get_array(c, o, "array", "actuators", 1, &ids)) != MO_OK) return st;
    if ((st = parse_id_list(c, ids, "array.actuators", 2, &ar->n, &ar->actuators, &ar->act_loc)) != MO_OK)
      return st;
  }
  ar->spacing = MO_SEGMENT_LENGTH_DEFAULT;
  ar->segment_length = MO_SEGMENT_LENGTH_DEFAULT;
  if ((st = get_number(c, o, "array", "spacing", POSITIVE, 0, &ar->spacing)) != MO_OK) return st;
  if ((st = get_number(c, o, "array", "segment_length", POSITIVE, 0, &ar->segment_length)) != MO_OK)
    return st;
  return MO_OK;
}

int mo_read_carpet_geometry(ctx *c, const json_t *o, const char *path, mo_spec_carpet *cp) {
  int st;
  cp->spacing = MO_SEGMENT_LENGTH_DEFAULT;
  if ((st = get_number(c, o, path, "spacing", POSITIVE, 0, &cp->spacing)) != MO_OK) return st;
  cp->row_spacing = cp->spacing;
  if ((st = get_number(c, o, path, "row_spacing", POSITIVE, 0, &cp->row_spacing)) != MO_OK) return st;
  if ((st = get_segment_lengths(c, o, path, 2, cp->seg_length)) != MO_OK) return st;
  cp->gap = 0.0;
  if ((st = get_number(c, o, path, "gap", NONNEG, 0, &cp->gap)) != MO_OK) return st;
  cp->channel_height = MO_CHANNEL_HEIGHT_DEFAULT;
  return get_number(c, o, path, "channel_height", POSITIVE, 0, &cp->channel_height);
}

/* The grid size of a carpet: rows and cols, at most MO_PATTERN_MAX_ELEMENTS actuators in all. */
static int get_carpet_size(ctx *c, const json_t *o, const char *path, mo_spec_carpet *cp) {
  long rows = 0, cols = 0;
  int st;
  if ((st = get_long(c, o, path, "rows", 1, MO_PATTERN_MAX_ELEMENTS, 1, &rows)) != MO_OK) return st;
  if ((st = get_long(c, o, path, "cols", 1, MO_PATTERN_MAX_ELEMENTS, 1, &cols)) != MO_OK) return st;
  if (2 * rows * cols > MO_PATTERN_MAX_ELEMENTS)
    return FAIL(c, path, 0, "has %ld x %ld cilia (%ld actuators), expected at most %d actuators", rows, cols, 2 * rows * cols,
                MO_PATTERN_MAX_ELEMENTS);
  cp->rows = (int)rows;
  cp->cols = (int)cols;
  return MO_OK;
}

int mo_read_carpet_size(ctx *c, const json_t *o, const char *path, mo_spec_carpet *cp) {
  return get_carpet_size(c, o, path, cp);
}

/* The hand-written "carpet" block: rows, cols, the cilia as [base, tip] pairs (row-major), geometry. */
static int parse_carpet(ctx *c, const json_t *root) {
  static const char *const keys[] = {"rows", "cols", "cilia", "spacing", "row_spacing", "segment_length", "gap",
                                     "channel_height", NULL};
  json_t *o, *cilia;
  int st;
  if ((st = get_object(c, root, "", "carpet", &o)) != MO_OK || !o) return st;
  mo_spec_carpet *cp = &c->spec->carpet;
  if (cp->present)
    return FAIL(c, "carpet", 1, "is a second carpet (%s makes one), expected at most one carpet in a scene", cp->at.path);
  if ((st = origin_here(c, "carpet", &cp->at)) != MO_OK) return st;
  cp->present = 1;
  if ((st = check_keys(c, o, "carpet", keys)) != MO_OK) return st;
  if ((st = get_carpet_size(c, o, "carpet", cp)) != MO_OK) return st;
  if ((st = get_array(c, o, "carpet", "cilia", 1, &cilia)) != MO_OK) return st;
  size_t n = (size_t)cp->rows * (size_t)cp->cols;
  if (json_array_size(cilia) != n)
    return FAIL(c, "carpet.cilia", 0, "has %zu cilia, expected rows x cols = %zu [base, tip] pairs, row by row",
                json_array_size(cilia), n);
  cp->base = calloc(n, sizeof *cp->base);
  cp->tip = calloc(n, sizeof *cp->tip);
  if (!cp->base || !cp->tip) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  for (size_t i = 0; i < n; ++i) {
    json_t *e = json_array_get(cilia, i);
    char pe[64];
    snprintf(pe, sizeof pe, "carpet.cilia[%zu]", i);
    if (!json_is_array(e) || json_array_size(e) != 2 || !json_is_string(json_array_get(e, 0)) ||
        !json_is_string(json_array_get(e, 1)))
      return FAIL(c, pe, 0, "is not a pair of ids, expected [base, tip] actuator ids");
    cp->base[i] = strdup(json_string_value(json_array_get(e, 0)));
    cp->tip[i] = strdup(json_string_value(json_array_get(e, 1)));
    if (!cp->base[i] || !cp->tip[i]) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  }
  return mo_read_carpet_geometry(c, o, "carpet", cp);
}

mo_spec_simulate mo_spec_simulate_default(void) {
  mo_spec_simulate s;
  memset(&s, 0, sizeof s);
  s.max_cycles = 50;
  s.periodic_tol = 1e-6;
  s.rtol = 0.0; /* method default */
  s.atol = 0.0;
  s.samples = 2000;
  s.analysis_samples = 2048;
  s.analysis_substeps = 4;
  s.analysis_fine = 32768;
  s.sample_dv = 1e-3;
  s.analysis_tol = 1e-4;
  snprintf(s.method, sizeof s.method, "auto"); /* engine/steppers/choose.h */
  snprintf(s.linear_solver, sizeof s.linear_solver, "auto");
  s.corner_reinit = 1;
  s.corner_stop = 1;
  s.periodic_tighten = 1;
  s.snap_path_points = 0;
  s.fixed_step = 0.0;
  s.max_steps = 5000000;
  s.model_level = 1;
  s.auto_tol = 0.01;
  s.keep = -1;
  s.periodic = MO_PERIODIC_AUTO;
  s.shoot_start = MO_SHOOT_START_AUTO;
  s.record.mode = 0;
  s.record.every = 1;
  s.period_multiple = 1;
  s.split = 1;
  return s;
}

static const char *const linsol_names[] = {
#define MO_LINSOL_NAME(id, name) name,
    MO_LINSOL_LIST(MO_LINSOL_NAME)
#undef MO_LINSOL_NAME
};

/* The index of name in the first n of names (an X-macro list's names); -1 if absent. */
static int name_index(const char *const *names, int n, const char *name) {
  for (int i = 0; i < n; ++i)
    if (!strcmp(name, names[i])) return i;
  return -1;
}

int mo_linsol_parse(const char *name) { return name_index(linsol_names, MO_LINSOL_COUNT, name); }

const char *mo_linsol_name(int id) { return id >= 0 && id < MO_LINSOL_COUNT ? linsol_names[id] : "?"; }

/* Each id of a record list once (a restrictor listed twice would be recorded twice). */
static int check_listed_once(ctx *c, const char *path, int n, char **ids) {
  mo_idmap *seen = mo_idmap_make(n);
  if (!seen) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  int st = MO_OK;
  for (int i = 0; i < n && st == MO_OK; ++i) {
    int first = mo_idmap_put(seen, ids[i], i);
    if (first == MO_IDMAP_NOMEM) st = mo_fail(c->err, MO_ENOMEM, "out of memory");
    else if (first >= 0) {
      char pe[160];
      snprintf(pe, sizeof pe, "%s[%d]", path, i);
      st = FAIL(c, pe, 0, "'%s' is listed again (entry %d), expected each id once", ids[i], first);
    }
  }
  mo_idmap_free(seen);
  return st;
}

/* "record": "all" | "sources" | "none" | "auto", or
 * {"sources": bool, "tip": bool, "actuators": "all" | "none" | [ids],
 *  "every": k, "restrictors": "all" | "none" | [ids]}. */
static int parse_record_list(ctx *c, const json_t *o, const char *key, int *all, int *n, char ***ids, mo_loc **locs) {
  json_t *v = json_object_get(o, key);
  char p[128];
  snprintf(p, sizeof p, "simulate.record.%s", key);
  if (!v) return MO_OK;
  if (json_is_string(v) && (!strcmp(json_string_value(v), "all") || !strcmp(json_string_value(v), "none"))) {
    *all = !strcmp(json_string_value(v), "all");
    return MO_OK;
  }
  if (!json_is_array(v)) return FAIL(c, p, 0, "is %s, expected \"all\", \"none\" or a list of ids", json_kind(v));
  int st = parse_id_list(c, v, p, 0, n, ids, locs);
  return st == MO_OK ? check_listed_once(c, p, *n, *ids) : st;
}

static int parse_record(ctx *c, const json_t *sim) {
  static const char *const keys[] = {"sources", "tip", "actuators", "every", "restrictors", NULL};
  static const char *const modes[] = {"auto", "all", "sources", "none", NULL};
  mo_spec_record *r = &c->spec->sim.record;
  json_t *v = json_object_get(sim, "record");
  if (!v) return MO_OK;
  r->loc = mo_jsonloc_value(c->spec->locator, "simulate.record");
  if (json_is_string(v)) {
    for (int i = 0; modes[i]; ++i)
      if (!strcmp(json_string_value(v), modes[i])) {
        r->mode = i;
        return MO_OK;
      }
    return fail_choice(c, "simulate.record", "record setting", json_string_value(v), modes, " or an object");
  }
  if (!json_is_object(v))
    return FAIL(c, "simulate.record", 0, "is %s, expected \"auto\", \"all\", \"sources\", \"none\" or an object", json_kind(v));
  int st;
  if ((st = check_keys(c, v, "simulate.record", keys)) != MO_OK) return st;
  r->mode = MO_RECORD_CUSTOM;
  r->sources = r->tip = 1;
  if ((st = get_bool(c, v, "simulate.record", "sources", &r->sources)) != MO_OK) return st;
  if ((st = get_bool(c, v, "simulate.record", "tip", &r->tip)) != MO_OK) return st;
  if ((st = get_int(c, v, "simulate.record", "every", 1, INT_MAX, &r->every)) != MO_OK) return st;
  if ((st = parse_record_list(c, v, "actuators", &r->act_all, &r->nact, &r->act, &r->act_loc)) != MO_OK) return st;
  return parse_record_list(c, v, "restrictors", &r->res_all, &r->nres, &r->res, &r->res_loc);
}

static const char *const periodic_names[] = {
#define MO_PERIODIC_NAME(id, name) name,
    MO_PERIODIC_LIST(MO_PERIODIC_NAME)
#undef MO_PERIODIC_NAME
    NULL};

const char *mo_periodic_name(int p) { return p >= 0 && p < MO_PERIODIC_COUNT ? periodic_names[p] : "?"; }

int mo_periodic_parse(const char *name) { return name_index(periodic_names, MO_PERIODIC_COUNT, name); }

static const char *const shoot_start_names[] = {
#define MO_SHOOT_START_NAME(id, name) name,
    MO_SHOOT_START_LIST(MO_SHOOT_START_NAME)
#undef MO_SHOOT_START_NAME
    NULL};

const char *mo_shoot_start_name(int s) { return s >= 0 && s < MO_SHOOT_START_COUNT ? shoot_start_names[s] : "?"; }

static int parse_periodic(ctx *c, const json_t *sim) {
  char *str = NULL;
  int st = get_string(c, sim, "simulate", "periodic", 0, &str);
  if (st != MO_OK || !str) return st;
  int k = mo_periodic_parse(str);
  if (k >= 0) c->spec->sim.periodic = k;
  else st = fail_choice(c, "simulate.periodic", "periodic method", str, periodic_names, "");
  free(str);
  str = NULL;
  if (st != MO_OK || (st = get_string(c, sim, "simulate", "shoot_start", 0, &str)) != MO_OK || !str) return st;
  k = name_index(shoot_start_names, MO_SHOOT_START_COUNT, str);
  if (k >= 0) c->spec->sim.shoot_start = k;
  else st = fail_choice(c, "simulate.shoot_start", "shooting start", str, shoot_start_names, "");
  free(str);
  return st;
}

static int parse_keep(ctx *c, const json_t *sim) {
  char *str = NULL;
  int st = get_string(c, sim, "simulate", "analysis", 0, &str);
  if (st != MO_OK || !str) return st;
  mo_spec_simulate *s = &c->spec->sim;
  if (!strcmp(str, "auto")) s->keep = -1;
  else if (!strcmp(str, "trace")) s->keep = 0;
  else if (!strcmp(str, "stream")) s->keep = 1;
  else {
    static const char *const modes[] = {"auto", "trace", "stream", NULL};
    st = fail_choice(c, "simulate.analysis", "analysis mode", str, modes, "");
  }
  free(str);
  return st;
}

/* The plain settings of "simulate", in the order they are read:
 * X(key, field, kind, a, b) with kind INT (a <= value <= b), NUM (a: the
 * number's range class) or BOOL.  The keys "simulate" accepts are these and
 * MO_SIM_OTHER_KEYS, whose own parsers follow. */
#define MO_SIM_PLAIN_LIST(X)                                             \
  X("max_cycles", max_cycles, INT, 1, 100000)                            \
  X("periodic_tol", periodic_tol, NUM, POSITIVE, 0)                      \
  X("rtol", rtol, NUM, POSITIVE, 0)                                      \
  X("atol", atol, NUM, POSITIVE, 0)                                      \
  X("samples", samples, INT, 2, 10000000)                                \
  X("analysis_samples", analysis_samples, INT, 2, 10000000)              \
  X("analysis_substeps", analysis_substeps, INT, 1, 64)                  \
  X("analysis_fine", analysis_fine, INT, 2, 10000000)                    \
  X("sample_dv", sample_dv, NUM, NONNEG, 0)                              \
  X("analysis_tol", analysis_tol, NUM, POSITIVE, 0)                      \
  X("snap_path_points", snap_path_points, INT, 0, 100000)                \
  X("max_steps", max_steps, INT, 1, INT_MAX)                             \
  X("corner_reinit", corner_reinit, BOOL, 0, 0)                          \
  X("periodic_tighten", periodic_tighten, BOOL, 0, 0)                    \
  X("corner_stop", corner_stop, BOOL, 0, 0)                              \
  X("mass_balance", mass_balance, BOOL, 0, 0)                            \
  X("strict", strict, BOOL, 0, 0)                                        \
  X("allow_unconverged", allow_unconverged, BOOL, 0, 0)                  \
  X("split", split, BOOL, 0, 0)                                          \
  X("fixed_step", fixed_step, NUM, POSITIVE, 0)                          \
  X("model_tol", auto_tol, NUM, POSITIVE, 0)                             \
  X("max_step", max_step, NUM, POSITIVE, 0)
#define MO_SIM_OTHER_KEYS "record", "analysis", "periodic", "shoot_start", "method", "linear_solver"

#define SIM_GET_INT(key, field, a, b) get_int(c, o, P, key, a, b, &s->field)
#define SIM_GET_NUM(key, field, a, b) get_number(c, o, P, key, a, 0, &s->field)
#define SIM_GET_BOOL(key, field, a, b) get_bool(c, o, P, key, &s->field)

static int parse_sim_plain(ctx *c, const json_t *o, mo_spec_simulate *s) {
  const char *P = "simulate";
  int st = MO_OK;
#define MO_SIM_READ(key, field, kind, a, b) \
  if ((st = SIM_GET_##kind(key, field, a, b)) != MO_OK) return st;
  MO_SIM_PLAIN_LIST(MO_SIM_READ)
#undef MO_SIM_READ
  if (json_object_get(o, "rtol") && (s->rtol >= MO_RTOL_MAX || s->rtol < MO_RTOL_MIN))
    return FAIL(c, "simulate.rtol", 0, "is %g, which cannot give an answer, expected %g <= rtol < %g", s->rtol, MO_RTOL_MIN,
                MO_RTOL_MAX);
  return st;
}

/* "method" (checked when the model is built) and "linear_solver". */
static int parse_sim_solver(ctx *c, const json_t *o, mo_spec_simulate *s) {
  const char *P = "simulate";
  char *str = NULL;
  int st = get_string(c, o, P, "method", 0, &str);
  if (st != MO_OK) return st;
  if (str) {
    snprintf(s->method, sizeof s->method, "%s", str);
    free(str);
    str = NULL;
  }
  if ((st = get_string(c, o, P, "linear_solver", 0, &str)) != MO_OK || !str) return st;
  if (strcmp(str, "auto") && mo_linsol_parse(str) < 0) {
    const char *solvers[MO_LINSOL_COUNT + 2] = {"auto"};
    for (int i = 0; i < MO_LINSOL_COUNT; ++i) solvers[i + 1] = linsol_names[i];
    solvers[MO_LINSOL_COUNT + 1] = NULL;
    st = fail_choice(c, "simulate.linear_solver", "linear solver", str, solvers, "");
  } else {
    snprintf(s->linear_solver, sizeof s->linear_solver, "%s", str);
  }
  free(str);
  return st;
}

static int parse_simulate(ctx *c, const json_t *root) {
#define MO_SIM_KEY(key, field, kind, a, b) key,
  static const char *const keys[] = {MO_SIM_PLAIN_LIST(MO_SIM_KEY) MO_SIM_OTHER_KEYS, NULL};
#undef MO_SIM_KEY
  mo_spec_simulate *s = &c->spec->sim;
  *s = mo_spec_simulate_default();
  json_t *o;
  int st;
  if ((st = get_object(c, root, "", "simulate", &o)) != MO_OK || !o) return st;
  if ((st = check_keys(c, o, "simulate", keys)) != MO_OK) return st;
  if ((st = parse_sim_plain(c, o, s)) != MO_OK) return st;
  if ((st = parse_record(c, o)) != MO_OK) return st;
  if ((st = parse_keep(c, o)) != MO_OK) return st;
  if ((st = parse_periodic(c, o)) != MO_OK) return st;
  return parse_sim_solver(c, o, s);
}

static int parse_model_level(ctx *c, const json_t *root) {
  json_t *v = json_object_get(root, "model");
  mo_spec_simulate *s = &c->spec->sim;
  if (!v) return MO_OK;
  if (json_is_string(v) && strcmp(json_string_value(v), "auto") == 0) {
    s->model_level = -1;
    return MO_OK;
  }
  if (json_is_integer(v) && json_integer_value(v) >= 0 && json_integer_value(v) <= 3) {
    s->model_level = (int)json_integer_value(v);
    return MO_OK;
  }
  return FAIL(c, "model", 0, "is not a fidelity level, expected 0, 1, 2, 3 or \"auto\"");
}

static int parse_fluid(ctx *c, const json_t *root) {
  static const char *const keys[] = {"viscosity", "density", "friction_factor", NULL};
  c->spec->fluid = mo_fluid_default();
  json_t *o;
  int st;
  if ((st = get_object(c, root, "", "fluid", &o)) != MO_OK || !o) return st;
  if ((st = check_keys(c, o, "fluid", keys)) != MO_OK) return st;
  mo_fluid *f = &c->spec->fluid;
  if ((st = get_number(c, o, "fluid", "viscosity", POSITIVE, 0, &f->viscosity)) != MO_OK) return st;
  if ((st = get_number(c, o, "fluid", "density", POSITIVE, 0, &f->density)) != MO_OK) return st;
  if ((st = get_number(c, o, "fluid", "friction_factor", POSITIVE, 0, &f->friction_factor)) != MO_OK)
    return st;
  return MO_OK;
}

/* ---- whole scene --------------------------------------------------------- */

void mo_spec_free(mo_spec *s) {
  if (!s) return;
  for (int i = 0; i < s->nsrc; ++i) {
    free(s->src[i].id);
    free(s->src[i].wf.pt);
    free(s->src[i].wf.pp);
  }
  free(s->src);
  for (int i = 0; i < s->nact; ++i) {
    free(s->act[i].id);
    free(s->act[i].type);
    free(s->act[i].curve_file);
  }
  free(s->act);
  for (int i = 0; i < s->nres; ++i) {
    free(s->res[i].id);
    free(s->res[i].from);
    free(s->res[i].to);
  }
  free(s->res);
  for (int i = 0; i < s->cilium.nseg; ++i) free(s->cilium.segments ? s->cilium.segments[i] : NULL);
  free(s->cilium.segments);
  free(s->cilium.seg_loc);
  free(s->cilium.seg_length);
  for (int i = 0; i < s->array.n; ++i) free(s->array.actuators ? s->array.actuators[i] : NULL);
  free(s->array.actuators);
  free(s->array.act_loc);
  for (int i = 0; i < s->sim.record.nact; ++i) free(s->sim.record.act[i]);
  free(s->sim.record.act);
  free(s->sim.record.act_loc);
  for (int i = 0; i < s->sim.record.nres; ++i) free(s->sim.record.res[i]);
  free(s->sim.record.res);
  free(s->sim.record.res_loc);
  size_t ncil = (size_t)s->carpet.rows * (size_t)s->carpet.cols;
  for (size_t i = 0; i < ncil; ++i) {
    free(s->carpet.base ? s->carpet.base[i] : NULL);
    free(s->carpet.tip ? s->carpet.tip[i] : NULL);
  }
  free(s->carpet.base);
  free(s->carpet.tip);
  for (int i = 0; i < s->npat; ++i) free(s->pat[i].id);
  free(s->pat);
  for (int i = 0; i < s->npool; ++i) free(s->pool[i]);
  free(s->pool);
  free(s->file);
  free(s->dir);
  free(s->name);
  free(s->description);
  if (s->root) json_decref(s->root);
  free(s);
}

int mo_spec_from_json(json_t *root, const char *file, const mo_jsonloc *locator, mo_curve_cache *cache, mo_spec **out,
                      mo_error *err) {
  return mo_spec_from_tree(root, file, NULL, locator, cache, out, err);
}

int mo_spec_from_tree(json_t *root, const char *file, const char *dir, const mo_jsonloc *locator, mo_curve_cache *cache,
                      mo_spec **out, mo_error *err) {
  static const char *const keys[] = {"name", "description", "fluid", "sources", "actuators",
                                     "restrictors", "patterns", "cilium", "array", "carpet", "simulate",
                                     "model", "optimize", "sweep", "unpressurised_volume", NULL};
  *out = NULL;
  if (!cache) return mo_fail(err, MO_EARG, "mo_spec_from_json: no curve cache given, expected one from mo_curve_cache_make");
  mo_spec *s = calloc(1, sizeof *s);
  if (!s) return mo_fail(err, MO_ENOMEM, "out of memory");
  s->file = strdup(file);
  const char *slash = strrchr(file, '/');
  if (dir)
    s->dir = strdup(dir);
  else if (slash == file)
    s->dir = strdup("/");
  else
    s->dir = slash ? strndup(file, (size_t)(slash - file)) : strdup(".");
  s->locator = locator;
  s->root = json_incref(root);
  s->sim = mo_spec_simulate_default();
  if (!s->file || !s->dir) {
    mo_spec_free(s);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  ctx c = {s, err, cache, 0, 0, NULL};
  int st = MO_OK;
  if (!json_is_object(root)) {
    st = FAIL(&c, "", 0, "is %s, expected a scene object", json_kind(root));
    goto fail;
  }
  if ((st = check_keys(&c, root, "", keys)) != MO_OK) goto fail;
  if ((st = get_string(&c, root, "", "name", 1, &s->name)) != MO_OK) goto fail;
  if (!valid_id(s->name)) {
    st = FAIL(&c, "name", 0, "'%.200s' is not a valid scene name, expected letters, digits, '_' or '-' (it names the output folder)", s->name);
    goto fail;
  }
  if (strlen(s->name) > MO_SCENE_NAME_MAX) {
    st = FAIL(&c, "name", 0, "'%.40s...' has %zu characters, expected at most %d (it names the output folder results/<name>/)",
              s->name, strlen(s->name), MO_SCENE_NAME_MAX);
    goto fail;
  }
  if ((st = get_string(&c, root, "", "description", 0, &s->description)) != MO_OK) goto fail;
  if (!s->description && !(s->description = strdup(""))) {
    st = mo_fail(err, MO_ENOMEM, "out of memory");
    goto fail;
  }
  s->unpressurised_volume = MO_UNPRESSURISED_VOLUME_DEFAULT;
  if ((st = get_number(&c, root, "", "unpressurised_volume", POSITIVE, 0, &s->unpressurised_volume)) != MO_OK)
    goto fail;
  if ((st = parse_fluid(&c, root)) != MO_OK) goto fail;
  if ((st = parse_sources(&c, root)) != MO_OK) goto fail;
  if ((st = parse_actuators(&c, root)) != MO_OK) goto fail;
  if ((st = parse_restrictors(&c, root)) != MO_OK) goto fail;
  if ((st = mo_pattern_expand(&c, root)) != MO_OK) goto fail;
  if (s->nact == 0) {
    st = FAIL(&c, "", 0, "has no actuators, expected at least one in \"actuators\" or made by \"patterns\"");
    goto fail;
  }
  if ((st = parse_cilium(&c, root)) != MO_OK) goto fail;
  if ((st = parse_array(&c, root)) != MO_OK) goto fail;
  if ((st = parse_carpet(&c, root)) != MO_OK) goto fail;
  if ((st = parse_simulate(&c, root)) != MO_OK) goto fail;
  if ((st = parse_model_level(&c, root)) != MO_OK) goto fail;
  {
    json_t *o;
    if ((st = get_object(&c, root, "", "optimize", &o)) != MO_OK) goto fail;
    if ((st = get_object(&c, root, "", "sweep", &o)) != MO_OK) goto fail;
  }
  *out = s;
  return MO_OK;
fail:
  mo_spec_free(s);
  return st;
}

int mo_spec_load(const char *path, mo_curve_cache *cache, mo_spec **out, mo_jsonloc **locator_out, mo_error *err) {
  *out = NULL;
  *locator_out = NULL;
  if (!cache) return mo_fail(err, MO_EARG, "mo_spec_load: no curve cache given, expected one from mo_curve_cache_make");
  json_t *root = NULL;
  mo_jsonloc *L = NULL;
  int st = mo_json_load_file(path, &root, &L, err);
  if (st != MO_OK) return st;
  st = mo_spec_from_json(root, path, L, cache, out, err);
  json_decref(root);
  if (st != MO_OK) {
    mo_jsonloc_free(L);
    return st;
  }
  *locator_out = L;
  return MO_OK;
}

/* Where a syntax error's token starts.  jansson places the error after the
 * token it could not use (on its last character) and quotes the token, when
 * it is short, as "near 'TOKEN'"; the token then starts that many bytes
 * before je->position.  Otherwise its place stands (column 0 at a line's
 * start reads as 1). */
static mo_loc syntax_error_at(const char *text, size_t len, const json_error_t *je) {
  mo_loc at = {je->line > 0 ? je->line : 1, je->column > 0 ? je->column : 1};
  const char *near = strstr(je->text, " near '");
  size_t n = near ? strlen(near + 7) : 0;
  if (n < 2 || near[7 + n - 1] != '\'' || je->position < 0) return at;
  size_t tok = n - 1, pos = (size_t)je->position;
  if (tok > pos || pos > len || memcmp(text + pos - tok, near + 7, tok) != 0) return at;
  return mo_jsonloc_at_offset(text, pos - tok);
}

int mo_json_parse_text(const char *text, size_t len, const char *origin, json_t **root, mo_jsonloc **loc, mo_error *err) {
  *root = NULL;
  *loc = NULL;
  json_error_t je;
  size_t bom = mo_bom_length(text, len);
  text += bom;
  len -= bom;
  long failures = mo_json_failures();
  json_t *r = json_loadb(text, len, JSON_REJECT_DUPLICATES, &je);
  mo_shown_path_buf ob;
  if (mo_json_failures() != failures) { /* a parse that ran out of memory, or read on with a loss */
    json_decref(r); /* a tree read while an allocation failed may have lost characters (base/jsonpath.h) */
    return mo_fail(err, MO_ENOMEM, "%s: out of memory reading it", mo_shown_path(origin, &ob));
  }
  if (!r) {
    mo_loc at = syntax_error_at(text, len, &je);
    return mo_fail(err, MO_ESCENE, "%s:%d:%d: (scene): %s, expected valid JSON", mo_shown_path(origin, &ob), at.line,
                   at.col, je.text);
  }
  mo_jsonloc *L = mo_jsonloc_make(text, len);
  if (!L) {
    json_decref(r);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  *root = r;
  *loc = L;
  return MO_OK;
}

int mo_json_load_file(const char *path, json_t **root, mo_jsonloc **loc, mo_error *err) {
  char *text = NULL;
  size_t len = 0;
  int st = mo_read_file(path, MO_MAX_INPUT_BYTES, "scene file", MO_ESCENE, &text, &len, err);
  if (st != MO_OK) return st;
  st = mo_json_parse_text(text, len, path, root, loc, err);
  free(text);
  return st;
}
