/*
 * load/pattern.c: the scene's "patterns" expanded into actuators,
 * restrictors and sources (see load/pattern.h for the ids they generate).
 *
 * Each pattern is read in named phases: its common keys (kind, id, the node
 * it is fed from), its size (checked against MO_PATTERN_MAX_ELEMENTS before
 * anything is allocated), its templates, then the generated elements, whose
 * template fields go through the same readers as hand-written ones
 * (load/spec.c), one list entry per element where a field is a list.
 */
#include "load/pattern.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/idmap.h"
#include "base/suggest.h"

/* ---- the expansion of one pattern ----------------------------------------------- */

/* A node in the id map: source i is 2i, actuator i is 2i + 1. */
#define NODE_SRC(i) (2 * (i))
#define NODE_ACT(i) (2 * (i) + 1)

typedef struct gen {
  mo_spec_reader *r;
  mo_spec *s;
  mo_idmap *nodes;   /* every source and actuator id so far */
  const json_t *o;   /* the pattern object */
  int index;         /* its place in "patterns" */
  char path[48];     /* "patterns[i]" */
  const char *ipath; /* the same, kept by the spec */
  char *id;          /* the pattern's id (owned by the pattern record) */
  const char *from;  /* the node it is fed from (its id, owned by the spec) */
  int from_node;     /* NODE_SRC / NODE_ACT of it */
  long budget;       /* actuators the scene's patterns may still generate */
} gen;

/* A template: an object of the pattern, read for each generated element. */
typedef struct tmpl {
  const json_t *o;
  char path[96];      /* "patterns[i].tube" */
  mo_spec_origin at;  /* the origin of the elements made from it */
  int count;          /* elements made from it */
  const char *what;   /* "tube of the chain": names the elements in messages */
  int has_lists;      /* some field is a list (read again for every element) */
  int made;           /* elements made so far */
  mo_spec_actuator a; /* actuator templates: the first element, copied for the others */
  mo_spec_restrictor res;
} tmpl;

static int nomem(gen *g) { return mo_fail(g->r->err, MO_ENOMEM, "out of memory"); }

/* A new id made from a format, or NULL. */
static char *make_id(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static char *make_id(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(NULL, 0, fmt, ap);
  va_end(ap);
  char *id = n >= 0 ? malloc((size_t)n + 1) : NULL;
  if (!id) return NULL;
  va_start(ap, fmt);
  vsnprintf(id, (size_t)n + 1, fmt, ap);
  va_end(ap);
  return id;
}

static const char *node_name(const mo_spec *s, int node) {
  return node % 2 == 0 ? s->src[node / 2].id : s->act[node / 2].id;
}

/* Where an existing node was written or generated, for a message about a duplicate. */
static const mo_spec_origin *node_origin(const mo_spec *s, int node) {
  return node % 2 == 0 ? &s->src[node / 2].at : &s->act[node / 2].at;
}

/* Register a generated node; an id that is already a node is rejected with both places. */
static int add_node(gen *g, const char *id, int node) {
  int old = mo_idmap_put(g->nodes, id, node);
  if (old == MO_IDMAP_NOMEM) return nomem(g);
  if (old < 0) return MO_OK;
  const mo_spec_origin *o = node_origin(g->s, old);
  char p[96];
  snprintf(p, sizeof p, "%s.id", g->path);
  return mo_read_fail(g->r, p, 0, "generates '%s', which %s (line %d, column %d) already %s, expected ids unique among sources and actuators",
                      id, o->path, o->loc.line, o->loc.col, o->pattern >= 0 ? "generates" : "has");
}

/* Room for more actuators, restrictors and sources at the end of the spec's lists (zeroed). */
static int grow(gen *g, int nact, int nres, int nsrc) {
  mo_spec *s = g->s;
  mo_spec_actuator *a = realloc(s->act, (size_t)(s->nact + nact) * sizeof *a);
  if (a) s->act = a;
  mo_spec_restrictor *r = realloc(s->res, (size_t)(s->nres + nres > 0 ? s->nres + nres : 1) * sizeof *r);
  if (r) s->res = r;
  mo_spec_source *src = realloc(s->src, (size_t)(s->nsrc + nsrc) * sizeof *src);
  if (src) s->src = src;
  if (!a || !r || !src) return nomem(g);
  memset(s->act + s->nact, 0, (size_t)nact * sizeof *a);
  memset(s->res + s->nres, 0, (size_t)nres * sizeof *r);
  memset(s->src + s->nsrc, 0, (size_t)nsrc * sizeof *src);
  return MO_OK;
}

/* The pattern may generate nact more actuators. */
static int spend(gen *g, long nact) {
  if (nact <= g->budget) {
    g->budget -= nact;
    return MO_OK;
  }
  return mo_read_fail(g->r, g->path, 0, "makes %ld actuators, which brings the scene's generated actuators past %d, expected at most %d in all",
                      nact, MO_PATTERN_MAX_ELEMENTS, MO_PATTERN_MAX_ELEMENTS);
}

/* ---- templates ------------------------------------------------------------------------ */

/* keys minus the ones the pattern sets; out holds at most 16 */
static void keys_without(const char *const *keys, const char *const *set, const char **out) {
  int n = 0;
  for (; *keys && n < 15; ++keys) {
    int skip = 0;
    for (const char *const *q = set; *q; ++q) skip |= !strcmp(*q, *keys);
    if (!skip) out[n++] = *keys;
  }
  out[n] = NULL;
}

/* g->o[key] as a template of count elements; set: the keys the pattern sets itself; example: for the message. */
static int get_template(gen *g, const char *key, int count, const char *what, const char *const *keys,
                        const char *const *set, const char *example, tmpl *t) {
  memset(t, 0, sizeof *t);
  json_t *o;
  int st = mo_read_object(g->r, g->o, g->path, key, 0, &o);
  if (st != MO_OK) return st;
  if (!o) return mo_read_fail(g->r, g->path, 0, "missing '%s', expected a template of the %s, such as %s", key, what, example);
  snprintf(t->path, sizeof t->path, "%s.%s", g->path, key);
  for (const char *const *q = set; *q; ++q)
    if (json_object_get(o, *q)) {
      char p[128];
      snprintf(p, sizeof p, "%s.%s", t->path, *q);
      return mo_read_fail(g->r, p, 1, "is set by the pattern (see the generated ids), expected no '%s' in a template", *q);
    }
  const char *allowed[16];
  keys_without(keys, set, allowed);
  if ((st = mo_read_keys(g->r, o, t->path, allowed)) != MO_OK) return st;
  t->o = o;
  t->count = count;
  t->what = what;
  t->at.path = mo_spec_intern(g->s, t->path);
  t->at.loc = mo_jsonloc_value(g->s->locator, t->path);
  t->at.pattern = g->index;
  const char *k;
  json_t *v;
  json_object_foreach(o, k, v) t->has_lists |= json_is_array(v);
  return t->at.path ? MO_OK : nomem(g);
}

static int get_actuator_template(gen *g, const char *key, int count, const char *what, tmpl *t) {
  static const char *const set[] = {"id", NULL};
  return get_template(g, key, count, what, mo_actuator_keys, set, "{\"type\": \"NM-low\"}", t);
}

static int get_restrictor_template(gen *g, const char *key, int count, const char *what, tmpl *t) {
  static const char *const set[] = {"id", "from", "to", NULL};
  return get_template(g, key, count, what, mo_restrictor_keys, set,
                      "{\"law\": \"laminar\", \"diameter\": 8e-4, \"length\": 0.1}", t);
}

static void free_template(tmpl *t) {
  free(t->a.type);
  free(t->a.curve_file);
}

/* Let the spec's readers take entry k of t's list fields (t NULL: no template). */
static void read_entry(gen *g, const tmpl *t, int k) {
  g->r->nelem = t ? t->count : 0;
  g->r->elem = k;
  g->r->elem_what = t ? t->what : NULL;
}

/* The next actuator, id (taken over), made from template t as entry k. */
static int add_actuator(gen *g, tmpl *t, int k, char *id) {
  mo_spec *s = g->s;
  if (!id) return nomem(g);
  int i = s->nact++;
  mo_spec_actuator *a = &s->act[i];
  a->id = id;
  a->at = t->at;
  int st = MO_OK;
  read_entry(g, t, k);
  if (t->made == 0)
    st = mo_read_actuator_body(g->r, t->o, t->path, &t->a);
  else if (t->has_lists)
    st = mo_read_actuator_numbers(g->r, t->o, t->path, &t->a);
  read_entry(g, NULL, 0);
  if (st != MO_OK) return st;
  t->made++;
  a->curve = t->a.curve;
  a->has_initial = t->a.has_initial;
  a->initial_volume = t->a.initial_volume;
  a->gas_volume = t->a.gas_volume;
  if ((t->a.type && !(a->type = strdup(t->a.type))) || (t->a.curve_file && !(a->curve_file = strdup(t->a.curve_file))))
    return nomem(g);
  return add_node(g, id, NODE_ACT(i));
}

/* The next restrictor, id (taken over), from -> to, made from template t as entry k. */
static int add_restrictor(gen *g, tmpl *t, int k, char *id, const char *from, const char *to) {
  mo_spec *s = g->s;
  if (!id) return nomem(g);
  mo_spec_restrictor *r = &s->res[s->nres++];
  r->id = id;
  r->at = t->at;
  if (t->made == 0 || t->has_lists) {
    read_entry(g, t, k);
    int st = mo_read_restrictor_body(g->r, t->o, t->path, &t->res);
    read_entry(g, NULL, 0);
    if (st != MO_OK) return st;
  }
  t->made++;
  r->law = t->res.law;
  r->diameter = t->res.diameter;
  r->length = t->res.length;
  r->dp0 = t->res.dp0;
  r->from = strdup(from);
  r->to = strdup(to);
  return r->from && r->to ? MO_OK : nomem(g);
}

/* ---- bore ratios ------------------------------------------------------------------- */

/* Read "bore_ratio" (default 1); a ratio is only for tubes that have a bore. */
static int get_bore_ratio(gen *g, const tmpl *tube, double *ratio) {
  *ratio = 1.0;
  int st = mo_read_number(g->r, g->o, g->path, "bore_ratio", MO_READ_POSITIVE, 0, ratio);
  if (st != MO_OK || !json_object_get(g->o, "bore_ratio")) return st;
  json_t *law = json_object_get(tube->o, "law");
  if (law && json_is_string(law) && !strcmp(json_string_value(law), "none")) {
    char p[96];
    snprintf(p, sizeof p, "%s.bore_ratio", g->path);
    return mo_read_fail(g->r, p, 1, "scales tubes of law \"none\", which have no bore, expected a tube template with a diameter (%s)", tube->path);
  }
  return MO_OK;
}

/* Scale the last restrictor's bore by factor and check it stays a tube. */
static int scale_bore(gen *g, double factor, const char *into, const char *where) {
  mo_spec_restrictor *r = &g->s->res[g->s->nres - 1];
  if (factor == 1.0 || r->law == MO_LAW_NONE) return MO_OK;
  r->diameter *= factor;
  if (mo_read_in_range(MO_READ_TUBE_BORE, r->diameter)) return MO_OK; /* the bore any tube may have */
  char p[96];
  snprintf(p, sizeof p, "%s.bore_ratio", g->path);
  return mo_read_fail(g->r, p, 0, "makes tube %s (into %s, %s) %g m wide, expected a ratio that keeps every tube between %g and %g m wide",
                      r->id, into, where, r->diameter, MO_TUBE_BORE_MIN, MO_TUBE_BORE_MAX);
}

/* ---- the patterns -------------------------------------------------------------------- */

/* Keys every pattern has. */
#define COMMON_KEYS "pattern", "id", "from"

/* A chain: P-1 .. P-n, each fed from the previous one (P-1 from the pattern's node). */
static int expand_chain(gen *g) {
  static const char *const keys[] = {COMMON_KEYS, "n", "actuator", "tube", NULL};
  int st = mo_read_keys(g->r, g->o, g->path, keys);
  long n = 0;
  if (st == MO_OK) st = mo_read_int(g->r, g->o, g->path, "n", 1, MO_PATTERN_MAX_ELEMENTS, 1, &n);
  if (st == MO_OK) st = spend(g, n);
  tmpl act, tube;
  memset(&act, 0, sizeof act);
  if (st == MO_OK) st = get_actuator_template(g, "actuator", (int)n, "actuator of the chain", &act);
  if (st == MO_OK) st = get_restrictor_template(g, "tube", (int)n, "tube of the chain", &tube);
  if (st == MO_OK) st = grow(g, (int)n, (int)n, 0);
  for (long i = 1; st == MO_OK && i <= n; ++i) {
    const char *up = i == 1 ? g->from : g->s->act[g->s->nact - 1].id;
    st = add_actuator(g, &act, (int)(i - 1), make_id("%s-%ld", g->id, i));
    if (st == MO_OK)
      st = add_restrictor(g, &tube, (int)(i - 1), make_id("%s-t%ld", g->id, i), up, g->s->act[g->s->nact - 1].id);
  }
  free_template(&act);
  return st;
}

/* The size of a tree: "n", or "depth" levels of arity k (at most MO_PATTERN_MAX_ELEMENTS). */
static int tree_size(gen *g, long k, long *n) {
  int has_n = json_object_get(g->o, "n") != NULL, has_d = json_object_get(g->o, "depth") != NULL;
  char p[96];
  snprintf(p, sizeof p, "%s.depth", g->path);
  if (has_n && has_d) return mo_read_fail(g->r, p, 1, "given together with 'n', expected one of n and depth");
  if (!has_n && !has_d) return mo_read_fail(g->r, g->path, 0, "has neither 'n' nor 'depth', expected the number of actuators or of levels");
  if (has_n) return mo_read_int(g->r, g->o, g->path, "n", 1, MO_PATTERN_MAX_ELEMENTS, 1, n);
  long depth = 0;
  int st = mo_read_int(g->r, g->o, g->path, "depth", 1, MO_PATTERN_MAX_ELEMENTS, 1, &depth);
  if (st != MO_OK) return st;
  long total = 0, level = 1;
  for (long d = 1; d <= depth; ++d) {
    total += level;
    if (total > MO_PATTERN_MAX_ELEMENTS || (d < depth && level > MO_PATTERN_MAX_ELEMENTS / k))
      return mo_read_fail(g->r, p, 0, "makes more than %d actuators with arity %ld, expected at most %d", MO_PATTERN_MAX_ELEMENTS, k,
                          MO_PATTERN_MAX_ELEMENTS);
    level *= k;
  }
  *n = total;
  return MO_OK;
}

/* A k-ary tree in heap order: P-i (i > 1) fed from P-(floor((i-2)/k)+1), P-1 from the pattern's node. */
static int expand_tree(gen *g) {
  static const char *const keys[] = {COMMON_KEYS, "arity", "depth", "n", "actuator", "tube", "bore_ratio", NULL};
  int st = mo_read_keys(g->r, g->o, g->path, keys);
  long k = 0, n = 0;
  double ratio = 1.0;
  if (st == MO_OK) st = mo_read_int(g->r, g->o, g->path, "arity", 2, MO_PATTERN_MAX_ELEMENTS, 1, &k);
  if (st == MO_OK) st = tree_size(g, k, &n);
  if (st == MO_OK) st = spend(g, n);
  tmpl act, tube;
  memset(&act, 0, sizeof act);
  if (st == MO_OK) st = get_actuator_template(g, "actuator", (int)n, "actuator of the tree", &act);
  if (st == MO_OK) st = get_restrictor_template(g, "tube", (int)n, "tube of the tree", &tube);
  if (st == MO_OK) st = get_bore_ratio(g, &tube, &ratio);
  if (st == MO_OK) st = grow(g, (int)n, (int)n, 0);
  int act0 = g->s->nact;
  long level = 1, level_end = 1, width = 1; /* level of node i: nodes up to level_end */
  for (long i = 1; st == MO_OK && i <= n; ++i) {
    if (i > level_end) {
      ++level;
      width *= k;
      level_end += width;
    }
    const char *up = i == 1 ? g->from : g->s->act[act0 + (i - 2) / k].id;
    st = add_actuator(g, &act, (int)(i - 1), make_id("%s-%ld", g->id, i));
    if (st != MO_OK) break;
    const char *self = g->s->act[g->s->nact - 1].id;
    st = add_restrictor(g, &tube, (int)(i - 1), make_id("%s-t%ld", g->id, i), up, self);
    if (st == MO_OK && ratio != 1.0) {
      char where[48];
      snprintf(where, sizeof where, "level %ld", level);
      st = scale_bore(g, pow(ratio, (double)(level - 1)), self, where);
    }
  }
  free_template(&act);
  return st;
}

/* The source of carpet row r (1-based): the pattern's source delayed by (r - 1) d. */
static int add_row_source(gen *g, int r, double d, const mo_spec_origin *at) {
  mo_spec *s = g->s;
  int i = s->nsrc++;
  mo_spec_source *src = &s->src[i];
  mo_spec_source *feed = &s->src[g->from_node / 2];
  feed->copied = 1;
  src->wf = feed->wf;
  src->wf.pt = src->wf.pp = NULL;
  src->at = *at;
  if (!(src->id = make_id("%s-s%d", g->id, r))) return nomem(g);
  if (feed->wf.npoints > 0) {
    src->wf.pt = malloc((size_t)feed->wf.npoints * sizeof *src->wf.pt);
    src->wf.pp = malloc((size_t)feed->wf.npoints * sizeof *src->wf.pp);
    if (!src->wf.pt || !src->wf.pp) return nomem(g);
    memcpy(src->wf.pt, feed->wf.pt, (size_t)feed->wf.npoints * sizeof *src->wf.pt);
    memcpy(src->wf.pp, feed->wf.pp, (size_t)feed->wf.npoints * sizeof *src->wf.pp);
  }
  src->wf.delay += (r - 1) * d;
  src->wf.trap.delay += (r - 1) * d;
  return add_node(g, src->id, NODE_SRC(i));
}

/* The carpet's templates. */
typedef struct carpet_parts {
  tmpl base, tip, feed, row_tube, needle;
} carpet_parts;

static int carpet_templates(gen *g, int rows, int cols, carpet_parts *t) {
  int ncil = rows * cols;
  int st = get_actuator_template(g, "base", ncil, "cilium", &t->base);
  if (st == MO_OK) st = get_actuator_template(g, "tip", ncil, "cilium", &t->tip);
  if (st == MO_OK) st = get_restrictor_template(g, "feed", rows, "row", &t->feed);
  if (st == MO_OK) st = get_restrictor_template(g, "row_tube", rows * (cols - 1), "row tube, rows x (cols - 1) row by row", &t->row_tube);
  if (st == MO_OK) st = get_restrictor_template(g, "needle", ncil, "cilium", &t->needle);
  return st;
}

/* Options of a carpet: bore gradient along the rows, delay across them. */
static int carpet_options(gen *g, const carpet_parts *t, double *ratio, double *delay, mo_spec_origin *delay_at) {
  int st = get_bore_ratio(g, &t->row_tube, ratio);
  *delay = 0.0;
  if (st == MO_OK) st = mo_read_number(g->r, g->o, g->path, "row_delay", MO_READ_ANY, 0, delay);
  if (st != MO_OK || *delay == 0.0) return st;
  char p[96];
  snprintf(p, sizeof p, "%s.row_delay", g->path);
  delay_at->path = mo_spec_intern(g->s, p);
  delay_at->loc = mo_jsonloc_value(g->s->locator, p);
  delay_at->pattern = g->index;
  if (!delay_at->path) return nomem(g);
  if (g->from_node % 2 != 0) {
    char pf[96];
    snprintf(pf, sizeof pf, "%s.from", g->path);
    return mo_read_fail(g->r, pf, 0, "'%s' is an actuator, expected a source: row_delay gives each row a delayed copy of the source's waveform",
                        g->from);
  }
  return MO_OK;
}

/* Cilium (r, c) of the carpet (1-based): its base, tip, feed and needle. */
static int add_cilium(gen *g, carpet_parts *t, int r, int c, int cols, const char *manifold, double ratio) {
  mo_spec *s = g->s;
  int k = (r - 1) * cols + (c - 1);
  const char *left = c > 1 ? s->act[s->nact - 2].id : manifold; /* the previous cilium's base */
  int st = add_actuator(g, &t->base, k, make_id("%s-%d-%d-base", g->id, r, c));
  if (st != MO_OK) return st;
  const char *base = s->act[s->nact - 1].id;
  if ((st = add_actuator(g, &t->tip, k, make_id("%s-%d-%d-tip", g->id, r, c))) != MO_OK) return st;
  const char *tip = s->act[s->nact - 1].id;
  char *feed = make_id("%s-%d-%d-feed", g->id, r, c);
  if (c == 1) {
    st = add_restrictor(g, &t->feed, r - 1, feed, left, base);
  } else {
    st = add_restrictor(g, &t->row_tube, (r - 1) * (cols - 1) + (c - 2), feed, left, base);
    char where[48];
    snprintf(where, sizeof where, "column %d", c);
    if (st == MO_OK) st = scale_bore(g, pow(ratio, (double)(c - 2)), base, where);
  }
  if (st == MO_OK) st = add_restrictor(g, &t->needle, k, make_id("%s-%d-%d-needle", g->id, r, c), base, tip);
  return st;
}

/* The carpet block of the spec: the grid this pattern made. */
static int record_carpet(gen *g, mo_spec_carpet *cp, int act0) {
  int n = cp->rows * cp->cols;
  cp->base = calloc((size_t)n, sizeof *cp->base);
  cp->tip = calloc((size_t)n, sizeof *cp->tip);
  if (!cp->base || !cp->tip) return nomem(g);
  for (int i = 0; i < n; ++i) {
    cp->base[i] = strdup(g->s->act[act0 + 2 * i].id);
    cp->tip[i] = strdup(g->s->act[act0 + 2 * i + 1].id);
    if (!cp->base[i] || !cp->tip[i]) return nomem(g);
  }
  cp->at.path = g->ipath;
  cp->at.loc = mo_jsonloc_value(g->s->locator, g->path);
  cp->at.pattern = g->index;
  cp->present = 1;
  return MO_OK;
}

/* A carpet: rows of cilia, each row a chain of bases fed from the manifold (or its row's source). */
static int expand_carpet(gen *g) {
  static const char *const keys[] = {COMMON_KEYS, "rows", "cols", "base", "tip", "feed", "row_tube", "needle",
                                     "bore_ratio", "row_delay", "spacing", "row_spacing", "segment_length", "gap",
                                     "channel_height", NULL};
  mo_spec *s = g->s;
  if (s->carpet.present)
    return mo_read_fail(g->r, g->path, 0, "is a second carpet (%s makes one), expected at most one carpet in a scene", s->carpet.at.path);
  int st = mo_read_keys(g->r, g->o, g->path, keys);
  mo_spec_carpet cp;
  memset(&cp, 0, sizeof cp);
  if (st == MO_OK) st = mo_read_carpet_size(g->r, g->o, g->path, &cp);
  if (st == MO_OK && cp.cols < 2) {
    char p[96];
    snprintf(p, sizeof p, "%s.cols", g->path);
    st = mo_read_fail(g->r, p, 0, "is %d, expected at least 2 cilia per row (each row is a metachronal chain)", cp.cols);
  }
  if (st == MO_OK) st = spend(g, 2L * cp.rows * cp.cols);
  if (st == MO_OK) st = mo_read_carpet_geometry(g->r, g->o, g->path, &cp);
  carpet_parts t;
  memset(&t, 0, sizeof t);
  double ratio = 1.0, delay = 0.0;
  mo_spec_origin delay_at = {NULL, {0, 0}, -1};
  if (st == MO_OK) st = carpet_templates(g, cp.rows, cp.cols, &t);
  if (st == MO_OK) st = carpet_options(g, &t, &ratio, &delay, &delay_at);
  int ncil = cp.rows * cp.cols, act0 = s->nact;
  if (st == MO_OK) st = grow(g, 2 * ncil, 2 * ncil, delay != 0.0 ? cp.rows : 0);
  for (int r = 1; st == MO_OK && r <= cp.rows; ++r) {
    if (delay != 0.0) st = add_row_source(g, r, delay, &delay_at);
    const char *manifold = delay != 0.0 ? s->src[s->nsrc - 1].id : g->from;
    for (int c = 1; st == MO_OK && c <= cp.cols; ++c) st = add_cilium(g, &t, r, c, cp.cols, manifold, ratio);
  }
  if (st == MO_OK) st = record_carpet(g, &cp, act0);
  if (st == MO_OK) s->carpet = cp;
  else if (cp.base || cp.tip) {
    for (int i = 0; i < ncil; ++i) {
      free(cp.base ? cp.base[i] : NULL);
      free(cp.tip ? cp.tip[i] : NULL);
    }
    free(cp.base);
    free(cp.tip);
  }
  free_template(&t.base);
  free_template(&t.tip);
  return st;
}

/* ---- the registry ------------------------------------------------------------------ */

typedef int (*expand_fn)(gen *g);

static const struct {
  const char *name;
  expand_fn expand;
} kinds[MO_PATTERN_COUNT] = {
#define MO_PATTERN_ROW(name, text, fn) {text, fn},
    MO_PATTERN_LIST(MO_PATTERN_ROW)
#undef MO_PATTERN_ROW
};

const char *mo_pattern_name(int kind) { return kind >= 0 && kind < MO_PATTERN_COUNT ? kinds[kind].name : "?"; }

int mo_pattern_find(const mo_spec *s, const char *id) {
  for (int i = 0; i < s->npat; ++i)
    if (s->pat[i].id && !strcmp(s->pat[i].id, id)) return i;
  return -1;
}

/* ---- the common keys and the whole list ------------------------------------------------ */

static int get_kind(gen *g, int *kind) {
  char p[96];
  snprintf(p, sizeof p, "%s.pattern", g->path);
  json_t *v = json_object_get(g->o, "pattern");
  char names[128] = "";
  const char *list[MO_PATTERN_COUNT];
  for (int k = 0; k < MO_PATTERN_COUNT; ++k) {
    list[k] = kinds[k].name;
    snprintf(names + strlen(names), sizeof names - strlen(names), "%s\"%s\"", k ? ", " : "", kinds[k].name);
  }
  if (!v) return mo_read_fail(g->r, g->path, 0, "missing 'pattern', expected one of %s", names);
  if (!json_is_string(v)) return mo_read_fail(g->r, p, 0, "is not a string, expected one of %s", names);
  for (int k = 0; k < MO_PATTERN_COUNT; ++k)
    if (!strcmp(json_string_value(v), kinds[k].name)) {
      *kind = k;
      return MO_OK;
    }
  char msg[MO_ERROR_MAX];
  snprintf(msg, sizeof msg, "unknown pattern '%.100s', expected one of %s", json_string_value(v), names);
  mo_suggest_append(msg, sizeof msg, json_string_value(v), list, MO_PATTERN_COUNT);
  return mo_read_fail(g->r, p, 0, "%s", msg);
}

/* "from": a source or actuator written by hand or generated by an earlier pattern. */
static int get_from(gen *g) {
  char *from = NULL;
  int st = mo_read_id(g->r, g->o, g->path, "from", 1, &from);
  if (st != MO_OK) return st;
  g->from_node = mo_idmap_get(g->nodes, from);
  if (g->from_node >= 0) {
    g->from = node_name(g->s, g->from_node);
    free(from);
    return MO_OK;
  }
  char msg[MO_ERROR_MAX];
  snprintf(msg, sizeof msg, "unknown node '%.200s', expected a source, an actuator or an actuator of an earlier pattern", from);
  int n = g->s->nsrc + g->s->nact;
  const char **ids = malloc((size_t)n * sizeof *ids);
  for (int i = 0; ids && i < g->s->nsrc; ++i) ids[i] = g->s->src[i].id;
  for (int i = 0; ids && i < g->s->nact; ++i) ids[g->s->nsrc + i] = g->s->act[i].id;
  if (ids) mo_suggest_append(msg, sizeof msg, from, ids, n);
  free(ids);
  free(from);
  char p[96];
  snprintf(p, sizeof p, "%s.from", g->path);
  return mo_read_fail(g->r, p, 0, "%s", msg);
}

/* Pattern i: its kind, id and node, then its own expansion. */
static int expand_one(gen *g, const json_t *o, int i) {
  mo_spec *s = g->s;
  g->o = o;
  g->index = i;
  snprintf(g->path, sizeof g->path, "patterns[%d]", i);
  if (!(g->ipath = mo_spec_intern(s, g->path))) return nomem(g);
  if (!json_is_object(o)) return mo_read_fail(g->r, g->path, 0, "is not an object, expected {\"pattern\": ..., \"id\": ..., \"from\": ...}");
  mo_spec_pattern *pt = &s->pat[i];
  s->npat = i + 1; /* the record owns its id */
  int kind = 0, st = get_kind(g, &kind);
  if (st == MO_OK) st = mo_read_id(g->r, o, g->path, "id", 1, &pt->id);
  if (st != MO_OK) return st;
  g->id = pt->id;
  int twin = mo_pattern_find(s, pt->id);
  if (twin < i) {
    char p[96];
    snprintf(p, sizeof p, "%s.id", g->path);
    return mo_read_fail(g->r, p, 0, "'%s' is also the id of patterns[%d], expected unique pattern ids", pt->id, twin);
  }
  if ((st = get_from(g)) != MO_OK) return st;
  pt->kind = kind;
  pt->at.path = g->ipath;
  pt->at.loc = mo_jsonloc_value(s->locator, g->path);
  pt->at.pattern = i;
  pt->act0 = s->nact;
  pt->res0 = s->nres;
  pt->src0 = s->nsrc;
  st = kinds[kind].expand(g);
  pt->nact = s->nact - pt->act0;
  pt->nres = s->nres - pt->res0;
  pt->nsrc = s->nsrc - pt->src0;
  return st;
}

/* The ids of the hand-written sources and actuators (the first of a duplicate wins: the compiler reports it). */
static int index_nodes(gen *g) {
  mo_spec *s = g->s;
  if (!(g->nodes = mo_idmap_make(s->nsrc + s->nact))) return nomem(g);
  for (int i = 0; i < s->nsrc; ++i)
    if (mo_idmap_put(g->nodes, s->src[i].id, NODE_SRC(i)) == MO_IDMAP_NOMEM) return nomem(g);
  for (int i = 0; i < s->nact; ++i)
    if (mo_idmap_put(g->nodes, s->act[i].id, NODE_ACT(i)) == MO_IDMAP_NOMEM) return nomem(g);
  return MO_OK;
}

int mo_pattern_expand(mo_spec_reader *r, const json_t *root) {
  json_t *arr = json_object_get(root, "patterns");
  if (!arr) return MO_OK;
  if (!json_is_array(arr)) return mo_read_fail(r, "patterns", 0, "is not an array, expected a list of patterns");
  size_t n = json_array_size(arr);
  if (n == 0) return MO_OK;
  gen g;
  memset(&g, 0, sizeof g);
  g.r = r;
  g.s = r->spec;
  g.budget = MO_PATTERN_MAX_ELEMENTS;
  if (!(g.s->pat = calloc(n, sizeof *g.s->pat))) return nomem(&g);
  int st = index_nodes(&g);
  for (size_t i = 0; st == MO_OK && i < n; ++i) st = expand_one(&g, json_array_get(arr, i), (int)i);
  mo_idmap_free(g.nodes);
  return st;
}
