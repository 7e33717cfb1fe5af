/*
 * load/scene.c: scenes loaded, parsed, built and edited (morpho/scene.h).
 *
 * Every way of making a scene ends in the same JSON tree and goes through
 * the same checks (load/spec.c): a definition is written into the tree as
 * the keys a scene file would have, so a built scene and a loaded one
 * cannot differ in what they accept.
 */
#include "load/scene.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/error.h"
#include "base/jsonpath.h"
#include "base/strbuf.h"
#include "morpho/init.h"

/* ---- life cycle ----------------------------------------------------------- */

static char *dir_of(const char *file) {
  const char *slash = strrchr(file, '/');
  if (!slash) return strdup(".");
  if (slash == file) return strdup("/");
  return strndup(file, (size_t)(slash - file));
}

static mo_scene *scene_alloc(const char *origin, const char *dir) {
  mo_init();
  mo_scene *s = calloc(1, sizeof *s);
  if (!s) return NULL;
  s->origin = strdup(origin);
  s->dir = dir ? strdup(dir) : dir_of(origin);
  s->cache = mo_curve_cache_make();
  if (!s->origin || !s->dir || !s->cache) {
    mo_scene_free(s);
    return NULL;
  }
  return s;
}

void mo_scene_free(mo_scene *s) {
  if (!s) return;
  mo_spec_free(s->spec);
  mo_jsonloc_free(s->loc);
  if (s->root) json_decref(s->root);
  mo_curve_cache_free(s->cache);
  free(s->origin);
  free(s->dir);
  free(s);
}

/* Drop the checked spec after a change of the tree. */
static void invalidate(mo_scene *s) {
  mo_spec_free(s->spec);
  s->spec = NULL;
}

int mo_scene_spec(mo_scene *s, mo_spec **out, mo_error *err) {
  if (!s->spec) {
    int st = mo_spec_from_tree(s->root, s->origin, s->dir, s->loc, s->cache, &s->spec, err);
    if (st != MO_OK) return st;
    s->valid = 1;
  }
  *out = s->spec;
  return MO_OK;
}

int mo_scene_from_tree(json_t *root, mo_jsonloc *loc, const char *origin, const char *dir, mo_scene **out, mo_error *err) {
  *out = NULL;
  mo_scene *s = scene_alloc(origin, dir);
  if (!s) {
    mo_jsonloc_free(loc);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  s->root = json_incref(root);
  s->loc = loc;
  mo_spec *spec;
  int st = mo_scene_spec(s, &spec, err);
  if (st != MO_OK) {
    mo_scene_free(s);
    return st;
  }
  *out = s;
  return MO_OK;
}

int mo_scene_load(const char *path, mo_scene **out, mo_error *err) {
  if (!out) return mo_fail(err, MO_EARG, "mo_scene_load: no place for the scene (out is NULL)");
  *out = NULL;
  if (!path) return mo_fail(err, MO_EARG, "mo_scene_load: no path given");
  json_t *root = NULL;
  mo_jsonloc *loc = NULL;
  int st = mo_json_load_file(path, &root, &loc, err);
  if (st != MO_OK) return st;
  st = mo_scene_from_tree(root, loc, path, NULL, out, err);
  json_decref(root);
  return st;
}

int mo_scene_parse(const char *json, size_t len, const char *origin, mo_scene **out, mo_error *err) {
  if (!out) return mo_fail(err, MO_EARG, "mo_scene_parse: no place for the scene (out is NULL)");
  *out = NULL;
  if (!json) return mo_fail(err, MO_EARG, "mo_scene_parse: no text given");
  if (len > (size_t)MO_MAX_INPUT_BYTES)
    return mo_fail(err, MO_ESCENE, "%s: scene text of %zu bytes, expected at most %ld", origin ? origin : "<string>", len,
                   MO_MAX_INPUT_BYTES);
  const char *name = origin ? origin : "<string>";
  json_t *root = NULL;
  mo_jsonloc *loc = NULL;
  int st = mo_json_parse_text(json, len, name, &root, &loc, err);
  if (st != MO_OK) return st;
  st = mo_scene_from_tree(root, loc, name, origin ? NULL : ".", out, err);
  json_decref(root);
  return st;
}

const char *mo_scene_name(const mo_scene *s) {
  json_t *n = s ? json_object_get(s->root, "name") : NULL;
  return n && json_is_string(n) ? json_string_value(n) : "";
}

size_t mo_scene_json(const mo_scene *s, char *buf, size_t cap) {
  char *text = s ? mo_json_dump(s->root, JSON_INDENT(2) | JSON_REAL_PRECISION(17), 0) : NULL;
  size_t n = mo_text_out(text, buf, cap);
  free(text);
  return n;
}

/* ---- editing ---------------------------------------------------------------- */

/* Replace the tree by next (taking the reference) if the result checks, or
 * keep the old one.  A scene not yet valid (being built) is checked later. */
static int commit_tree(mo_scene *s, json_t *next, mo_error *err) {
  if (!s->valid) {
    json_decref(s->root);
    s->root = next;
    invalidate(s);
    return MO_OK;
  }
  mo_spec *spec = NULL;
  int st = mo_spec_from_tree(next, s->origin, s->dir, s->loc, s->cache, &spec, err);
  if (st != MO_OK) {
    json_decref(next);
    return st;
  }
  json_decref(s->root);
  s->root = next;
  mo_spec_free(s->spec);
  s->spec = spec;
  return MO_OK;
}

/* The check's message names the place of the value the file had there: say
 * which value was set, so that the file's own value is not taken for it. */
static void note_set(mo_error *err, const char *path, const json_t *value) {
  if (!err) return;
  char *text = mo_json_dump(value, JSON_ENCODE_ANY | JSON_COMPACT | JSON_REAL_PRECISION(10), 0);
  size_t n = strlen(err->msg);
  if (text && n < sizeof err->msg)
    snprintf(err->msg + n, sizeof err->msg - n, " (after setting %s to %.200s)", path, text);
  free(text);
}

static int set_value(mo_scene *s, const char *path, json_t *value, mo_error *err) {
  json_t *next = json_deep_copy(s->root);
  if (!next) {
    json_decref(value);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  json_t *keep = json_incref(value); /* for the message; mo_jsonpath_set takes the other reference */
  char why[256] = "";
  if (mo_jsonpath_set(next, path, value, why, sizeof why) != 0) {
    json_decref(next);
    json_decref(keep);
    return mo_fail(err, MO_EARG, "%s: %s: %s, expected the path of a scene field", s->origin, path, why);
  }
  int st = commit_tree(s, next, err);
  if (st != MO_OK && mo_status_is_input(st)) note_set(err, path, keep);
  json_decref(keep);
  return st;
}

int mo_scene_set(mo_scene *s, const char *path, const char *value, mo_error *err) {
  if (!s || !path || !value) return mo_fail(err, MO_EARG, "mo_scene_set: NULL argument");
  json_error_t je;
  long failures = mo_json_failures();
  json_t *v = json_loads(value, JSON_DECODE_ANY, &je);
  if (mo_json_failures() != failures) {
    json_decref(v);
    return mo_fail(err, MO_ENOMEM, "%s: %s: out of memory reading the value", s->origin, path);
  }
  if (!v) return mo_fail(err, MO_EARG, "%s: %s: '%s' is not a JSON value (%s), expected e.g. 1.2e-4 or \"NM-low\"", s->origin, path, value, je.text);
  return set_value(s, path, v, err);
}

int mo_scene_set_number(mo_scene *s, const char *path, double value, mo_error *err) {
  if (!s || !path) return mo_fail(err, MO_EARG, "mo_scene_set_number: NULL argument");
  if (!isfinite(value)) return mo_fail(err, MO_EARG, "%s: %s: %g is not finite, expected a finite number", s->origin, path, value);
  return set_value(s, path, json_real(value), err);
}

/* ---- building ---------------------------------------------------------------- */

mo_scene_def mo_default_scene_def(void) {
  mo_scene_def d;
  memset(&d, 0, sizeof d);
  mo_fluid f = mo_fluid_default();
  d.viscosity = f.viscosity;
  d.density = f.density;
  d.friction_factor = f.friction_factor;
  d.unpressurised_volume = MO_UNPRESSURISED_VOLUME_DEFAULT;
  return d;
}


/* obj[key] = a list of strings (NULL entries are left out for the check to find). */
static json_t *string_list(int n, const char *const *items) {
  json_t *a = json_array();
  for (int i = 0; a && items && i < n; ++i)
    mo_json_push(a, items[i] ? json_string(items[i]) : json_null());
  return a;
}

/* Whether a block built since the failure count was since lost a member (base/jsonpath.h). */
static int lost_member(json_t *item, long since) {
  if (mo_json_failures() == since) return 0;
  json_decref(item);
  return 1;
}

int mo_scene_create(const mo_scene_def *def, mo_scene **out, mo_error *err) {
  if (!out) return mo_fail(err, MO_EARG, "mo_scene_create: no place for the scene (out is NULL)");
  *out = NULL;
  if (!def) return mo_fail(err, MO_EARG, "mo_scene_create: no definition given, expected one from mo_default_scene_def");
  char origin[512];
  snprintf(origin, sizeof origin, "<scene %s>", def->name ? def->name : "(unnamed)");
  long since = mo_json_failures();
  mo_scene *s = scene_alloc(origin, def->base_dir ? def->base_dir : ".");
  json_t *root = json_object(), *fluid = json_object();
  if (!s || !root || !fluid) {
    mo_scene_free(s);
    json_decref(root);
    json_decref(fluid);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  mo_json_set_str(root, "name", def->name);
  mo_json_set_str(root, "description", def->description);
  mo_json_set_num(fluid, "viscosity", def->viscosity);
  mo_json_set_num(fluid, "density", def->density);
  mo_json_set_num(fluid, "friction_factor", def->friction_factor);
  mo_json_put(root, "fluid", fluid);
  mo_json_set_num(root, "unpressurised_volume", def->unpressurised_volume);
  mo_json_put(root, "sources", json_array());
  mo_json_put(root, "actuators", json_array());
  mo_json_put(root, "restrictors", json_array());
  if (lost_member(root, since)) {
    mo_scene_free(s);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  s->root = root;
  *out = s;
  return MO_OK;
}

/* Append item, built since the failure count was since, to the scene's array key. */
static int append(mo_scene *s, const char *key, json_t *item, long since, mo_error *err) {
  if (!item || lost_member(item, since)) return mo_fail(err, MO_ENOMEM, "out of memory");
  json_t *next = json_deep_copy(s->root);
  json_t *arr = next ? json_object_get(next, key) : NULL;
  if (arr && !json_is_array(arr)) {
    json_decref(next);
    json_decref(item);
    return mo_fail(err, MO_EARG, "%s: %s is not an array (it was set so), expected an array to append to", s->origin, key);
  }
  if (next && !arr) {
    arr = json_array();
    if (mo_json_put(next, key, arr) != 0) arr = NULL;
  }
  if (!arr) json_decref(item);
  if (!arr || mo_json_push(arr, item) != 0) { /* the push frees item even when it fails */
    json_decref(next);
    return mo_fail(err, MO_ENOMEM, "%s: out of memory appending to '%s'", s->origin, key);
  }
  return commit_tree(s, next, err);
}

/* Set the scene's object key to item, built since the failure count was since. */
static int put_block(mo_scene *s, const char *key, json_t *item, long since, mo_error *err) {
  if (!item || lost_member(item, since)) return mo_fail(err, MO_ENOMEM, "out of memory");
  json_t *next = json_deep_copy(s->root);
  if (!next) json_decref(item);
  if (!next || mo_json_put(next, key, item) != 0) {
    json_decref(next);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  return commit_tree(s, next, err);
}

mo_source_def mo_default_source_def(void) {
  mo_source_def d;
  memset(&d, 0, sizeof d);
  d.shape = MO_WAVE_TRAPEZOID;
  return d;
}

static json_t *waveform_json(const mo_source_def *d) {
  json_t *w = json_object();
  if (!w) return NULL;
  if (d->shape == MO_WAVE_POINTS) {
    mo_json_set_str(w, "shape", "points");
    json_t *pts = json_array();
    for (int i = 0; pts && d->t && d->p && i < d->npoints; ++i) {
      json_t *pair = json_array();
      mo_json_push(pair, json_real(d->t[i]));
      mo_json_push(pair, json_real(d->p[i]));
      mo_json_push(pts, pair);
    }
    mo_json_put(w, "points", pts);
    mo_json_set_num(w, "delay", d->delay);
  } else {
    const mo_trapezoid_def *t = &d->trapezoid;
    mo_json_set_str(w, "shape", "trapezoid");
    mo_json_set_num(w, "low", t->low);
    mo_json_set_num(w, "high", t->high);
    mo_json_set_num(w, "rise", t->rise);
    mo_json_set_num(w, "hold", t->hold);
    mo_json_set_num(w, "fall", t->fall);
    mo_json_set_num(w, "rest", t->rest);
    mo_json_set_num(w, "delay", t->delay);
  }
  return w;
}

int mo_scene_add_source(mo_scene *s, const mo_source_def *d, mo_error *err) {
  if (!s || !d) return mo_fail(err, MO_EARG, "mo_scene_add_source: NULL argument");
  long since = mo_json_failures();
  json_t *o = json_object();
  if (o) {
    mo_json_set_str(o, "id", d->id);
    mo_json_put(o, "waveform", waveform_json(d));
  }
  return append(s, "sources", o, since, err);
}

mo_actuator_def mo_default_actuator_def(void) {
  mo_actuator_def d;
  memset(&d, 0, sizeof d);
  return d;
}

int mo_scene_add_actuator(mo_scene *s, const mo_actuator_def *d, mo_error *err) {
  if (!s || !d) return mo_fail(err, MO_EARG, "mo_scene_add_actuator: NULL argument");
  long since = mo_json_failures();
  json_t *o = json_object();
  if (o) {
    mo_json_set_str(o, "id", d->id);
    mo_json_set_str(o, "type", d->type);
    mo_json_set_str(o, "curve", d->curve);
    if (d->has_initial_volume) mo_json_set_num(o, "initial_volume", d->initial_volume);
    if (d->unpressurised_volume > 0.0) mo_json_set_num(o, "unpressurised_volume", d->unpressurised_volume);
  }
  return append(s, "actuators", o, since, err);
}

mo_restrictor_def mo_default_restrictor_def(void) {
  mo_restrictor_def d;
  memset(&d, 0, sizeof d);
  d.law = "laminar";
  d.diameter = 2e-4;
  d.length = 0.010;
  return d;
}

int mo_scene_add_restrictor(mo_scene *s, const mo_restrictor_def *d, mo_error *err) {
  if (!s || !d) return mo_fail(err, MO_EARG, "mo_scene_add_restrictor: NULL argument");
  long since = mo_json_failures();
  json_t *o = json_object();
  if (o) {
    mo_json_set_str(o, "id", d->id);
    mo_json_set_str(o, "from", d->from);
    mo_json_set_str(o, "to", d->to);
    const char *law = d->law ? d->law : "laminar";
    mo_json_set_str(o, "law", law);
    if (strcmp(law, "none") != 0) {
      mo_json_set_num(o, "diameter", d->diameter);
      mo_json_set_num(o, "length", d->length);
      if (d->regularization_dp > 0.0) mo_json_set_num(o, "regularization_dp", d->regularization_dp);
    }
  }
  return append(s, "restrictors", o, since, err);
}

mo_cilium_def mo_default_cilium_def(void) {
  mo_cilium_def d;
  memset(&d, 0, sizeof d);
  d.segment_length = MO_SEGMENT_LENGTH_DEFAULT;
  d.channel_height = MO_CHANNEL_HEIGHT_DEFAULT;
  return d;
}

int mo_scene_set_cilium(mo_scene *s, const mo_cilium_def *d, mo_error *err) {
  if (!s || !d) return mo_fail(err, MO_EARG, "mo_scene_set_cilium: NULL argument");
  long since = mo_json_failures();
  json_t *o = json_object();
  if (o) {
    mo_json_put(o, "segments", string_list(d->nseg, d->segments));
    if (d->segment_lengths) {
      json_t *l = json_array();
      for (int i = 0; l && i < d->nseg; ++i) mo_json_push(l, json_real(d->segment_lengths[i]));
      mo_json_put(o, "segment_length", l);
    } else {
      mo_json_set_num(o, "segment_length", d->segment_length);
    }
    mo_json_set_num(o, "gap", d->gap);
    mo_json_set_num(o, "channel_height", d->channel_height);
  }
  return put_block(s, "cilium", o, since, err);
}

mo_array_def mo_default_array_def(void) {
  mo_array_def d;
  memset(&d, 0, sizeof d);
  d.spacing = MO_SEGMENT_LENGTH_DEFAULT;
  d.segment_length = MO_SEGMENT_LENGTH_DEFAULT;
  return d;
}

int mo_scene_set_array(mo_scene *s, const mo_array_def *d, mo_error *err) {
  if (!s || !d) return mo_fail(err, MO_EARG, "mo_scene_set_array: NULL argument");
  long since = mo_json_failures();
  json_t *o = json_object();
  if (o) {
    mo_json_put(o, "actuators", string_list(d->n, d->actuators));
    mo_json_set_num(o, "spacing", d->spacing);
    mo_json_set_num(o, "segment_length", d->segment_length);
  }
  return put_block(s, "array", o, since, err);
}

mo_simulate_def mo_default_simulate_def(void) {
  mo_spec_simulate sp = mo_spec_simulate_default();
  mo_simulate_def d;
  memset(&d, 0, sizeof d);
  d.max_cycles = sp.max_cycles;
  d.periodic_tol = sp.periodic_tol;
  d.rtol = sp.rtol;
  d.atol = sp.atol;
  d.method = NULL;        /* the default method */
  d.linear_solver = NULL; /* "auto" */
  d.samples = sp.samples;
  d.model_level = sp.model_level;
  return d;
}

int mo_scene_set_simulate(mo_scene *s, const mo_simulate_def *d, mo_error *err) {
  if (!s || !d) return mo_fail(err, MO_EARG, "mo_scene_set_simulate: NULL argument");
  long since = mo_json_failures();
  json_t *o = json_object();
  if (!o) return mo_fail(err, MO_ENOMEM, "out of memory");
  mo_json_put(o, "max_cycles", json_integer(d->max_cycles));
  mo_json_set_num(o, "periodic_tol", d->periodic_tol);
  if (d->rtol > 0.0) mo_json_set_num(o, "rtol", d->rtol);
  if (d->atol > 0.0) mo_json_set_num(o, "atol", d->atol);
  mo_json_set_str(o, "method", d->method);
  mo_json_set_str(o, "linear_solver", d->linear_solver);
  mo_json_put(o, "samples", json_integer(d->samples));
  int st = put_block(s, "simulate", o, since, err);
  if (st != MO_OK) return st;
  json_t *level = d->model_level < 0 ? json_string("auto") : json_integer(d->model_level);
  return put_block(s, "model", level, since, err);
}
