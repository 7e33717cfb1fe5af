/*
 * test_pattern.c: the scene's "patterns" (load/pattern.h).
 *
 * 1. What each pattern generates: ids, counts, which node feeds which, the
 *    origins (paths) of the generated elements, per-element lists, the bore
 *    ratio of trees and carpets, the row sources of a carpet's row_delay,
 *    and the carpet block of the spec and of the compiled model.
 * 2. Patterns with hand-written elements: a hand-written restrictor to a
 *    generated actuator, a pattern fed from an earlier pattern's actuator,
 *    "array": "<pattern id>", a hand-written carpet block, an edit by path
 *    into a per-element list (as optimize and sweep make them).
 * 3. Bad input inside a pattern: one MO_ESCENE message at the right
 *    file:line:col and path (computed from the scene text), for the cases
 *    of the issue and the limits.
 * 4. The shipped pattern scenes (problems/) load and compile with the
 *    documented sizes.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/model.h"
#include "load/pattern.h"
#include "load/scene.h"
#include "load/spec.h"
#include "morpho/search.h"
#include "testutil.h"

/* ---- scenes from text ------------------------------------------------------- */

#define SOURCE                                                                                       \
  "{\"name\": \"t\",\n"                                                                              \
  " \"sources\": [{\"id\": \"supply\", \"waveform\": {\"shape\": \"trapezoid\", \"low\": 0, \"high\": 3.2e5,\n" \
  "   \"rise\": 1, \"hold\": 9, \"fall\": 4, \"rest\": 4}}],\n"

#define ACT "{\"type\": \"NM-low\"}"
#define TUBE "{\"law\": \"laminar\", \"diameter\": 2e-4, \"length\": 0.5}"

typedef struct loaded {
  mo_curve_cache *cache;
  mo_jsonloc *L;
  json_t *root;
  mo_spec *spec;
  mo_model *model;
  mo_error err;
  int st;
} loaded;

/* Parse text as "t.json" into a spec and, if that works, a model. */
static int load(const char *text, loaded *o) {
  memset(o, 0, sizeof *o);
  o->cache = mo_curve_cache_make();
  o->st = mo_json_parse_text(text, strlen(text), "t.json", &o->root, &o->L, &o->err);
  if (o->st == MO_OK) o->st = mo_spec_from_json(o->root, "t.json", o->L, o->cache, &o->spec, &o->err);
  if (o->st == MO_OK) o->st = mo_model_build(o->spec, MO_LEVEL_SCENE, &o->model, &o->err);
  return o->st;
}

static void unload(loaded *o) {
  mo_model_free(o->model);
  mo_spec_free(o->spec);
  if (o->root) json_decref(o->root);
  mo_jsonloc_free(o->L);
  mo_curve_cache_free(o->cache);
}

/* The element with this id, or (counted as a failure) an empty one. */
static const mo_spec_actuator *act(const mo_spec *s, const char *id) {
  static const mo_spec_actuator none = {.type = "", .at = {"", {0, 0}, -2}};
  for (int i = 0; i < s->nact; ++i)
    if (!strcmp(s->act[i].id, id)) return &s->act[i];
  fprintf(stderr, "no actuator '%s'\n", id);
  test_failures++;
  return &none;
}

static const mo_spec_restrictor *res(const mo_spec *s, const char *id) {
  static const mo_spec_restrictor none = {.at = {"", {0, 0}, -2}};
  for (int i = 0; i < s->nres; ++i)
    if (!strcmp(s->res[i].id, id)) return &s->res[i];
  fprintf(stderr, "no restrictor '%s'\n", id);
  test_failures++;
  return &none;
}

/* Restrictor id joins from -> to. */
static int joins(const mo_spec *s, const char *id, const char *from, const char *to) {
  const mo_spec_restrictor *r = res(s, id);
  if (!r->from) return 0;
  if (strcmp(r->from, from) || strcmp(r->to, to))
    fprintf(stderr, "restrictor '%s' joins %s -> %s, expected %s -> %s\n", id, r->from, r->to, from, to);
  return !strcmp(r->from, from) && !strcmp(r->to, to);
}

/* ---- 1. what each pattern generates ------------------------------------------ */

static void test_chain(void) {
  loaded o;
  const char *text = SOURCE
      " \"patterns\": [{\"pattern\": \"chain\", \"id\": \"c\", \"from\": \"supply\", \"n\": 5,\n"
      "   \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n";
  CHECK_OK(load(text, &o), o.err);
  if (o.st == MO_OK) {
    const mo_spec *s = o.spec;
    CHECK(s->nact == 5 && s->nres == 5 && s->nsrc == 1 && s->npat == 1);
    char id[16], up[16], tid[16];
    for (int i = 1; i <= 5 && s->nact == 5; ++i) {
      snprintf(id, sizeof id, "c-%d", i);
      snprintf(tid, sizeof tid, "c-t%d", i);
      snprintf(up, sizeof up, i == 1 ? "supply" : "c-%d", i - 1);
      CHECK(!strcmp(s->act[i - 1].id, id));
      CHECK(joins(s, tid, up, id));
    }
    CHECK(!strcmp(s->act[2].at.path, "patterns[0].actuator") && s->act[2].at.pattern == 0 && s->act[2].at.loc.line == 5);
    CHECK(!strcmp(s->res[2].at.path, "patterns[0].tube") && s->res[2].at.pattern == 0);
    CHECK(!strcmp(s->src[0].at.path, "sources[0]") && s->src[0].at.pattern == -1);
    CHECK(s->pat[0].kind == MO_PATTERN_CHAIN && s->pat[0].act0 == 0 && s->pat[0].nact == 5 && s->pat[0].nres == 5);
    CHECK(s->act[4].curve != NULL && s->act[4].curve == s->act[0].curve);
    CHECK(res(s, "c-t4")->law == MO_LAW_LAMINAR && res(s, "c-t4")->diameter == 2e-4 && res(s, "c-t4")->length == 0.5);
    CHECK(o.model->ndyn == 5 && o.model->nedge == 5);
  }
  unload(&o);
}

static void test_tree_depth(void) {
  loaded o;
  /* arity 3, depth 3: 1 + 3 + 9 = 13 actuators; bore halves per level */
  const char *text = SOURCE
      " \"patterns\": [{\"pattern\": \"tree\", \"id\": \"f\", \"from\": \"supply\", \"arity\": 3, \"depth\": 3,\n"
      "   \"bore_ratio\": 0.5, \"actuator\": " ACT ", \"tube\": {\"law\": \"laminar\", \"diameter\": 8e-4, \"length\": 0.1}}]}\n";
  CHECK_OK(load(text, &o), o.err);
  if (o.st == MO_OK) {
    const mo_spec *s = o.spec;
    CHECK(s->nact == 13 && s->nres == 13);
    CHECK(joins(s, "f-t1", "supply", "f-1"));
    char id[16], up[16], tid[16];
    for (int i = 2; i <= 13 && s->nact == 13; ++i) {
      snprintf(id, sizeof id, "f-%d", i);
      snprintf(tid, sizeof tid, "f-t%d", i);
      snprintf(up, sizeof up, "f-%d", (i - 2) / 3 + 1);
      CHECK(!strcmp(s->act[i - 1].id, id));
      CHECK(joins(s, tid, up, id));
    }
    CHECK(joins(s, "f-t5", "f-2", "f-5") && joins(s, "f-t13", "f-4", "f-13"));
    CHECK(res(s, "f-t1")->diameter == 8e-4);
    CHECK(res(s, "f-t2")->diameter == 4e-4 && res(s, "f-t4")->diameter == 4e-4);
    CHECK(res(s, "f-t5")->diameter == 2e-4 && res(s, "f-t13")->diameter == 2e-4);
    CHECK(o.model->ndyn == 13);
  }
  unload(&o);
}

static void test_tree_n(void) {
  loaded o;
  /* binary, n = 6: the last level is partial */
  const char *text = SOURCE
      " \"patterns\": [{\"pattern\": \"tree\", \"id\": \"f\", \"from\": \"supply\", \"arity\": 2, \"n\": 6,\n"
      "   \"actuator\": " ACT ", \"tube\": " TUBE "}],\n"
      " \"array\": {\"actuators\": \"f\"}}\n";
  CHECK_OK(load(text, &o), o.err);
  if (o.st == MO_OK) {
    const mo_spec *s = o.spec;
    CHECK(s->nact == 6 && s->nres == 6);
    CHECK(joins(s, "f-t2", "f-1", "f-2") && joins(s, "f-t3", "f-1", "f-3") && joins(s, "f-t4", "f-2", "f-4") &&
          joins(s, "f-t5", "f-2", "f-5") && joins(s, "f-t6", "f-3", "f-6"));
    /* the array over a tree: heap order */
    CHECK(s->array.n == 6 && s->array.by_pattern);
    for (int i = 0; s->array.n == 6 && i < 6; ++i) CHECK(!strcmp(s->array.actuators[i], s->act[i].id));
    CHECK(o.model->array.n == 6 && o.model->array.act[5] == mo_model_actuator(o.model, "f-6"));
  }
  unload(&o);
}

static void test_carpet_plain(void) {
  loaded o;
  const char *text = SOURCE
      " \"patterns\": [{\"pattern\": \"carpet\", \"id\": \"cp\", \"from\": \"supply\", \"rows\": 2, \"cols\": 3,\n"
      "   \"base\": " ACT ", \"tip\": {\"type\": \"M\"}, \"feed\": {\"law\": \"none\"}, \"row_tube\": " TUBE ",\n"
      "   \"needle\": {\"law\": \"laminar\", \"diameter\": 1.7e-4, \"length\": 0.01}}]}\n";
  CHECK_OK(load(text, &o), o.err);
  if (o.st == MO_OK) {
    const mo_spec *s = o.spec;
    CHECK(s->nact == 12 && s->nres == 12 && s->nsrc == 1);
    CHECK(joins(s, "cp-1-1-feed", "supply", "cp-1-1-base") && joins(s, "cp-2-1-feed", "supply", "cp-2-1-base"));
    CHECK(joins(s, "cp-1-2-feed", "cp-1-1-base", "cp-1-2-base") && joins(s, "cp-2-3-feed", "cp-2-2-base", "cp-2-3-base"));
    CHECK(joins(s, "cp-1-1-needle", "cp-1-1-base", "cp-1-1-tip") && joins(s, "cp-2-3-needle", "cp-2-3-base", "cp-2-3-tip"));
    CHECK(res(s, "cp-1-1-feed")->law == MO_LAW_NONE && res(s, "cp-2-2-feed")->diameter == 2e-4);
    CHECK(!strcmp(act(s, "cp-2-2-tip")->type, "M") && !strcmp(act(s, "cp-2-2-tip")->at.path, "patterns[0].tip"));
    CHECK(!strcmp(res(s, "cp-1-2-feed")->at.path, "patterns[0].row_tube") && !strcmp(res(s, "cp-1-1-feed")->at.path, "patterns[0].feed"));
    const mo_spec_carpet *cp = &s->carpet;
    CHECK(cp->present && cp->rows == 2 && cp->cols == 3 && cp->at.pattern == 0);
    CHECK(cp->spacing == MO_SEGMENT_LENGTH_DEFAULT && cp->row_spacing == cp->spacing && cp->gap == 0.0);
    CHECK(cp->seg_length[0] == MO_SEGMENT_LENGTH_DEFAULT && cp->seg_length[1] == MO_SEGMENT_LENGTH_DEFAULT);
    CHECK(!strcmp(cp->base[4], "cp-2-2-base") && !strcmp(cp->tip[5], "cp-2-3-tip"));
    const mo_model_carpet *mc = &o.model->carpet;
    CHECK(mc->rows == 2 && mc->cols == 3 && mc->channel_height == MO_CHANNEL_HEIGHT_DEFAULT);
    CHECK(mc->base[3] == mo_model_actuator(o.model, "cp-2-1-base") && mc->tip[2] == mo_model_actuator(o.model, "cp-1-3-tip"));
    /* the first bases are pressure-controlled (law "none" from the supply), the rest dynamic */
    CHECK(o.model->npc == 2 && o.model->ndyn == 10);
  }
  unload(&o);
}

static void test_carpet_gradients(void) {
  loaded o;
  const char *text = SOURCE
      " \"patterns\": [{\"pattern\": \"carpet\", \"id\": \"cp\", \"from\": \"supply\", \"rows\": 3, \"cols\": 4,\n"
      "   \"base\": " ACT ", \"tip\": " ACT ", \"feed\": " TUBE ", \"row_tube\": {\"law\": \"laminar\", \"diameter\": 8e-4, \"length\": 0.1},\n"
      "   \"needle\": {\"law\": \"laminar\", \"diameter\": 1.7e-4, \"length\": 0.01},\n"
      "   \"bore_ratio\": 0.5, \"row_delay\": 0.25, \"spacing\": 0.03, \"row_spacing\": 0.05, \"segment_length\": [0.04, 0.02],\n"
      "   \"gap\": 0.002, \"channel_height\": 0.05}]}\n";
  CHECK_OK(load(text, &o), o.err);
  if (o.st == MO_OK) {
    const mo_spec *s = o.spec;
    CHECK(s->nsrc == 4 && s->nact == 24 && s->nres == 24);
    CHECK(s->nsrc == 4 && !strcmp(s->src[1].id, "cp-s1") && !strcmp(s->src[3].id, "cp-s3"));
    if (s->nsrc == 4) {
      CHECK(s->src[1].wf.trap.delay == 0.0 && s->src[2].wf.trap.delay == 0.25 && s->src[3].wf.trap.delay == 0.5);
      CHECK(s->src[3].wf.trap.high == 3.2e5 && s->src[3].wf.trap.rise == 1.0 && s->src[3].wf.trap.rest == 4.0);
      CHECK(!strcmp(s->src[2].at.path, "patterns[0].row_delay") && s->src[2].at.loc.line == 7);
    }
    CHECK(joins(s, "cp-1-1-feed", "cp-s1", "cp-1-1-base") && joins(s, "cp-3-1-feed", "cp-s3", "cp-3-1-base"));
    CHECK(res(s, "cp-2-2-feed")->diameter == 8e-4 && res(s, "cp-2-3-feed")->diameter == 4e-4 && res(s, "cp-2-4-feed")->diameter == 2e-4);
    CHECK(res(s, "cp-2-1-feed")->diameter == 2e-4); /* the feed template: no ratio */
    const mo_model_carpet *mc = &o.model->carpet;
    CHECK(mc->spacing == 0.03 && mc->row_spacing == 0.05 && mc->seg_length[0] == 0.04 && mc->seg_length[1] == 0.02);
    CHECK(mc->gap == 0.002 && mc->channel_height == 0.05);
    CHECK(o.model->nsrc == 4 && o.model->period == 18.0);
    /* the supply drives the rows through its copies: not "connected to nothing" */
    CHECK(s->src[0].copied && !s->src[1].copied);
    for (int k = 0; k < o.model->warn.n; ++k) CHECK(o.model->warn.w[k].check != MO_CHECK_SOURCE_UNCONNECTED);
  }
  unload(&o);
}

static void test_lists(void) {
  loaded o;
  const char *text = SOURCE
      " \"patterns\": [{\"pattern\": \"chain\", \"id\": \"c\", \"from\": \"supply\", \"n\": 3,\n"
      "   \"actuator\": {\"type\": \"NM-low\", \"initial_volume\": [0, 1e-8, 2e-8]},\n"
      "   \"tube\": {\"law\": \"darcy\", \"diameter\": [1e-4, 2e-4, 3e-4], \"length\": 0.5, \"regularization_dp\": [1, 2, 3]}}]}\n";
  CHECK_OK(load(text, &o), o.err);
  if (o.st == MO_OK) {
    const mo_spec *s = o.spec;
    CHECK(res(s, "c-t1")->diameter == 1e-4 && res(s, "c-t2")->diameter == 2e-4 && res(s, "c-t3")->diameter == 3e-4);
    CHECK(res(s, "c-t1")->dp0 == 1 && res(s, "c-t3")->dp0 == 3 && res(s, "c-t2")->length == 0.5);
    CHECK(act(s, "c-1")->has_initial && act(s, "c-2")->initial_volume == 1e-8 && act(s, "c-3")->initial_volume == 2e-8);
    CHECK(!strcmp(act(s, "c-3")->type, "NM-low"));
  }
  unload(&o);
  /* an edit by path into the list (what optimize and sweep variables do) names one generated tube */
  const char *scene = SOURCE
      " \"patterns\": [{\"pattern\": \"chain\", \"id\": \"c\", \"from\": \"supply\", \"n\": 3,\n"
      "   \"actuator\": " ACT ", \"tube\": {\"law\": \"laminar\", \"diameter\": [2e-4, 2e-4, 2e-4], \"length\": 0.5}}]}\n";
  mo_scene *sc = NULL;
  mo_spec *sp = NULL;
  mo_error err;
  CHECK_OK(mo_scene_parse(scene, strlen(scene), "t.json", &sc, &err), err);
  if (sc) {
    CHECK_OK(mo_scene_set(sc, "patterns[0].tube.diameter[1]", "3.5e-4", &err), err);
    CHECK_OK(mo_scene_spec(sc, &sp, &err), err);
    if (sp) CHECK(res(sp, "c-t2")->diameter == 3.5e-4 && res(sp, "c-t1")->diameter == 2e-4 && res(sp, "c-t3")->diameter == 2e-4);
    CHECK(mo_scene_set(sc, "patterns[0].tube.diameter[1]", "-1", &err) == MO_ESCENE);
    CHECK(strstr(err.msg, "patterns[0].tube.diameter[1]: is -1, expected a bore from 1e-06 to 1 m") != NULL);
    CHECK(mo_scene_set(sc, "patterns[0].tube.diameter[3]", "1e-4", &err) == MO_EARG);
  }
  mo_scene_free(sc);
  /* a problem whose variable is a list entry */
  char problem[2048];
  snprintf(problem, sizeof problem, "%.*s,\n \"sweep\": {\"variables\": [{\"path\": \"patterns[0].tube.diameter[2]\", \"min\": 1e-4, \"max\": 4e-4, \"n\": 3}]}}\n",
           (int)(strrchr(scene, '}') - scene), scene);
  mo_problem *pb = NULL;
  CHECK_OK(mo_problem_parse(problem, strlen(problem), "t.json", MO_PROBLEM_SWEEP, &pb, &err), err);
  mo_problem_free(pb);
}

/* ---- 2. with hand-written elements ---------------------------------------------- */

static void test_combined(void) {
  loaded o;
  const char *text = SOURCE
      " \"actuators\": [{\"id\": \"h\", \"type\": \"NM-low\"}],\n"
      " \"restrictors\": [{\"id\": \"hand\", \"from\": \"c-3\", \"to\": \"h\", \"law\": \"laminar\", \"diameter\": 2e-4, \"length\": 0.5}],\n"
      " \"patterns\": [{\"pattern\": \"chain\", \"id\": \"c\", \"from\": \"supply\", \"n\": 3, \"actuator\": " ACT ", \"tube\": " TUBE "},\n"
      "   {\"pattern\": \"chain\", \"id\": \"d\", \"from\": \"c-2\", \"n\": 2, \"actuator\": " ACT ", \"tube\": " TUBE "},\n"
      "   {\"pattern\": \"tree\", \"id\": \"e\", \"from\": \"h\", \"arity\": 2, \"n\": 3, \"actuator\": " ACT ", \"tube\": " TUBE "}],\n"
      " \"cilium\": {\"segments\": [\"c-3\", \"h\"]},\n"
      " \"array\": {\"actuators\": [\"c-1\", \"d-1\", \"e-3\"]}}\n";
  CHECK_OK(load(text, &o), o.err);
  if (o.st == MO_OK) {
    const mo_spec *s = o.spec;
    CHECK(s->nact == 1 + 3 + 2 + 3 && s->nres == 1 + 3 + 2 + 3 && s->npat == 3);
    CHECK(!strcmp(s->act[0].id, "h") && !strcmp(s->act[0].at.path, "actuators[0]"));
    CHECK(joins(s, "hand", "c-3", "h") && joins(s, "d-t1", "c-2", "d-1") && joins(s, "e-t1", "h", "e-1"));
    CHECK(s->pat[1].act0 == 4 && s->pat[1].nact == 2 && s->pat[1].res0 == 4);
    const mo_model *m = o.model;
    CHECK(m->ndyn == 9 && m->nedge == 9);
    int hand = -1;
    for (int e = 0; e < m->nedge; ++e)
      if (!strcmp(m->edge[e].id, "hand")) hand = e;
    CHECK(hand >= 0 && m->edge[hand].act_a == mo_model_actuator(m, "c-3") && m->edge[hand].act_b == mo_model_actuator(m, "h"));
    CHECK(m->cilium.nseg == 2 && m->array.n == 3 && m->array.act[2] == mo_model_actuator(m, "e-3"));
  }
  unload(&o);
}

static void test_carpet_block(void) {
  loaded o;
  const char *text = SOURCE
      " \"patterns\": [{\"pattern\": \"chain\", \"id\": \"c\", \"from\": \"supply\", \"n\": 4, \"actuator\": " ACT ", \"tube\": " TUBE "}],\n"
      " \"carpet\": {\"rows\": 1, \"cols\": 2, \"cilia\": [[\"c-1\", \"c-2\"], [\"c-3\", \"c-4\"]], \"spacing\": 0.05}}\n";
  CHECK_OK(load(text, &o), o.err);
  if (o.st == MO_OK) {
    const mo_model_carpet *mc = &o.model->carpet;
    CHECK(mc->rows == 1 && mc->cols == 2 && mc->spacing == 0.05 && mc->row_spacing == 0.05);
    CHECK(mc->base[1] == mo_model_actuator(o.model, "c-3") && mc->tip[1] == mo_model_actuator(o.model, "c-4"));
    CHECK(!strcmp(o.spec->carpet.at.path, "carpet") && o.spec->carpet.at.pattern == -1);
  }
  unload(&o);
}

/* ---- 3. bad input ---------------------------------------------------------------- */

/* line and column (1-based) of the n-th (0-based) occurrence of needle in text */
static void position(const char *text, const char *needle, int nth, int *line, int *col) {
  const char *p = strstr(text, needle);
  while (p && nth-- > 0) p = strstr(p + 1, needle);
  *line = *col = 0;
  if (!p) return;
  *line = 1;
  const char *bol = text;
  for (const char *q = text; q < p; ++q)
    if (*q == '\n') {
      ++*line;
      bol = q + 1;
    }
  *col = (int)(p - bol) + 1;
}

/*
 * The scene must fail with MO_ESCENE and the message
 *   t.json:L:C: path: ... , expected ...
 * where L:C is where needle (its nth occurrence) starts, and contain what.
 */
static void expect_bad(const char *name, const char *text, const char *path, const char *needle, int nth, const char *what) {
  loaded o;
  int st = load(text, &o);
  int line, col;
  position(text, needle, nth, &line, &col);
  char head[256];
  snprintf(head, sizeof head, "t.json:%d:%d: %s: ", line, col, path);
  int ok = st == MO_ESCENE && line > 0 && strncmp(o.err.msg, head, strlen(head)) == 0 && strstr(o.err.msg, ", expected ") &&
           (!what || strstr(o.err.msg, what));
  if (!ok) {
    fprintf(stderr, "[%s] status %d, message:\n  %s\nexpected it to start with\n  %s\nand contain '%s'\n", name, st, o.err.msg, head,
            what ? what : "");
    test_failures++;
  } else {
    printf("[%s] %s\n", name, o.err.msg);
  }
  unload(&o);
}

#define CHAIN_HEAD " \"patterns\": [{\"pattern\": \"chain\", \"id\": \"c\", \"from\": \"supply\",\n"

static void test_errors(void) {
  expect_bad("template type", SOURCE CHAIN_HEAD "   \"n\": 3,\n   \"actuator\": {\"type\": \"NM-lo\"}, \"tube\": " TUBE "}]}\n",
             "patterns[0].actuator.type", "\"NM-lo\"", 0, "unknown actuator type 'NM-lo'");
  expect_bad("template key", SOURCE CHAIN_HEAD "   \"n\": 3, \"actuator\": " ACT ",\n   \"tube\": {\"law\": \"laminar\", \"diamter\": 2e-4, \"length\": 0.5}}]}\n",
             "patterns[0].tube.diamter", "\"diamter\"", 0, "did you mean 'diameter'?");
  expect_bad("pattern key", SOURCE CHAIN_HEAD "   \"count\": 3, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[0].count", "\"count\"", 0, "unknown key 'count'");
  expect_bad("negative n", SOURCE CHAIN_HEAD "   \"n\": -3, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[0].n", "-3", 0, "is -3, expected an integer in [1, 1000000]");
  expect_bad("n too large", SOURCE CHAIN_HEAD "   \"n\": 1000001, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[0].n", "1000001", 0, "[1, 1000000]");
  expect_bad("n not integer", SOURCE CHAIN_HEAD "   \"n\": 2.5, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[0].n", "2.5", 0, "is 2.5, expected an integer in [1, 1000000]");
  expect_bad("list length", SOURCE CHAIN_HEAD "   \"n\": 3, \"actuator\": " ACT ",\n   \"tube\": {\"law\": \"laminar\", \"diameter\": [2e-4, 3e-4], \"length\": 0.5}}]}\n",
             "patterns[0].tube.diameter", "[2e-4, 3e-4]", 0, "has 2 values, expected one number or a list of 3, one per tube of the chain");
  expect_bad("list entry", SOURCE CHAIN_HEAD "   \"n\": 3, \"actuator\": " ACT ",\n   \"tube\": {\"law\": \"laminar\", \"diameter\": [2e-4, 3e-4, -4e-4], \"length\": 0.5}}]}\n",
             "patterns[0].tube.diameter[2]", "-4e-4", 0, "is -0.0004, expected a bore from 1e-06 to 1 m");
  expect_bad("list entry type", SOURCE CHAIN_HEAD "   \"n\": 2, \"actuator\": {\"type\": \"NM-low\", \"initial_volume\": [0, \"x\"]},\n   \"tube\": " TUBE "}]}\n",
             "patterns[0].actuator.initial_volume[1]", "\"x\"", 0, "is a string, expected a number");
  expect_bad("unknown from", SOURCE " \"patterns\": [{\"pattern\": \"chain\", \"id\": \"c\", \"from\": \"suppy\",\n   \"n\": 3, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[0].from", "\"suppy\"", 0, "did you mean 'supply'?");
  expect_bad("later from", SOURCE CHAIN_HEAD "   \"n\": 3, \"actuator\": " ACT ", \"tube\": " TUBE "},\n"
             "  {\"pattern\": \"chain\", \"id\": \"d\", \"from\": \"e-1\", \"n\": 1, \"actuator\": " ACT ", \"tube\": " TUBE "},\n"
             "  {\"pattern\": \"chain\", \"id\": \"e\", \"from\": \"c-1\", \"n\": 1, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[1].from", "\"e-1\"", 0, "an actuator of an earlier pattern");
  expect_bad("duplicate with hand-written", SOURCE " \"actuators\": [{\"id\": \"c-2\", \"type\": \"NM-low\"}],\n" CHAIN_HEAD
             "   \"n\": 3, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[0].id", "\"c\"", 0, "generates 'c-2', which actuators[0] (line 4, column 16) already has");
  expect_bad("duplicate restrictor", SOURCE " \"actuators\": [{\"id\": \"h\", \"type\": \"NM-low\"}],\n"
             " \"restrictors\": [{\"id\": \"c-t2\", \"from\": \"supply\", \"to\": \"h\", \"law\": \"none\"}],\n" CHAIN_HEAD
             "   \"n\": 3, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[0].id", "\"c\"", 0, "generates restrictor id 'c-t2', which restrictors[0] (line 5, column 18) has too");
  expect_bad("duplicate pattern id", SOURCE CHAIN_HEAD "   \"n\": 3, \"actuator\": " ACT ", \"tube\": " TUBE "},\n"
             "  {\"pattern\": \"tree\", \"id\": \"c\", \"from\": \"c-1\", \"arity\": 2, \"n\": 3, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[1].id", "\"c\"", 1, "also the id of patterns[0]");
  expect_bad("template sets id", SOURCE CHAIN_HEAD "   \"n\": 3, \"actuator\": " ACT ",\n   \"tube\": {\"from\": \"supply\", \"law\": \"none\"}}]}\n",
             "patterns[0].tube.from", "\"from\": \"supply\", \"law\"", 0, "set by the pattern");
  expect_bad("missing template", SOURCE CHAIN_HEAD "   \"n\": 3, \"actuator\": " ACT "}]}\n", "patterns[0]", "{\"pattern\"", 0, "missing 'tube', expected a template of the tube of the chain");
  expect_bad("unknown kind", SOURCE " \"patterns\": [{\"pattern\": \"chan\", \"id\": \"c\", \"from\": \"supply\"}]}\n",
             "patterns[0].pattern", "\"chan\"", 0, "did you mean 'chain'?");
  expect_bad("tree n and depth", SOURCE " \"patterns\": [{\"pattern\": \"tree\", \"id\": \"f\", \"from\": \"supply\", \"arity\": 2,\n"
             "   \"n\": 5, \"depth\": 3, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[0].depth", "\"depth\"", 0, "one of n and depth");
  expect_bad("tree too deep", SOURCE " \"patterns\": [{\"pattern\": \"tree\", \"id\": \"f\", \"from\": \"supply\", \"arity\": 2,\n"
             "   \"depth\": 21, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[0].depth", "21", 0, "more than 1000000 actuators");
  expect_bad("bore ratio", SOURCE " \"patterns\": [{\"pattern\": \"tree\", \"id\": \"fan\", \"from\": \"supply\", \"arity\": 2,\n"
             "   \"depth\": 10, \"bore_ratio\": 0.3, \"actuator\": " ACT ", \"tube\": " TUBE "}]}\n",
             "patterns[0].bore_ratio", "0.3", 0, "makes tube fan-t32 (into fan-32, level 6) 4.86e-07 m wide");
  expect_bad("row_delay from actuator", SOURCE CHAIN_HEAD "   \"n\": 1, \"actuator\": " ACT ", \"tube\": " TUBE "},\n"
             "  {\"pattern\": \"carpet\", \"id\": \"cp\", \"from\": \"c-1\", \"rows\": 2, \"cols\": 2, \"row_delay\": 1,\n"
             "   \"base\": " ACT ", \"tip\": " ACT ", \"feed\": " TUBE ", \"row_tube\": " TUBE ", \"needle\": " TUBE "}]}\n",
             "patterns[1].from", "\"c-1\"", 0, "expected a source");
  expect_bad("two carpets", SOURCE " \"patterns\": [{\"pattern\": \"carpet\", \"id\": \"cp\", \"from\": \"supply\", \"rows\": 1, \"cols\": 2,\n"
             "   \"base\": " ACT ", \"tip\": " ACT ", \"feed\": " TUBE ", \"row_tube\": " TUBE ", \"needle\": " TUBE "}],\n"
             " \"carpet\": {\"rows\": 1, \"cols\": 1, \"cilia\": [[\"cp-1-1-base\", \"cp-1-1-tip\"]]}}\n",
             "carpet", "\"carpet\"", 1, "at most one carpet");
  expect_bad("two carpet patterns", SOURCE " \"patterns\": [{\"pattern\": \"carpet\", \"id\": \"cp\", \"from\": \"supply\", \"rows\": 1, \"cols\": 2,\n"
             "   \"base\": " ACT ", \"tip\": " ACT ", \"feed\": " TUBE ", \"row_tube\": " TUBE ", \"needle\": " TUBE "},\n"
             "  {\"pattern\": \"carpet\", \"id\": \"cq\", \"from\": \"supply\", \"rows\": 1, \"cols\": 2,\n"
             "   \"base\": " ACT ", \"tip\": " ACT ", \"feed\": " TUBE ", \"row_tube\": " TUBE ", \"needle\": " TUBE "}]}\n",
             "patterns[1]", "{\"pattern\": \"carpet\"", 1, "second carpet (patterns[0] makes one)");
  expect_bad("carpet cilia count", SOURCE CHAIN_HEAD "   \"n\": 4, \"actuator\": " ACT ", \"tube\": " TUBE "}],\n"
             " \"carpet\": {\"rows\": 2, \"cols\": 2, \"cilia\": [[\"c-1\", \"c-2\"], [\"c-3\", \"c-4\"]]}}\n",
             "carpet.cilia", "[[", 0, "has 2 cilia, expected rows x cols = 4");
  expect_bad("carpet unknown id", SOURCE CHAIN_HEAD "   \"n\": 4, \"actuator\": " ACT ", \"tube\": " TUBE "}],\n"
             " \"carpet\": {\"rows\": 1, \"cols\": 2, \"cilia\": [[\"c-1\", \"c-2\"], [\"c-3\", \"c-5\"]]}}\n",
             "carpet.cilia[1][1]", "\"c-5\"", 0, "unknown actuator 'c-5'");
  expect_bad("carpet twice the same", SOURCE CHAIN_HEAD "   \"n\": 4, \"actuator\": " ACT ", \"tube\": " TUBE "}],\n"
             " \"carpet\": {\"rows\": 1, \"cols\": 2, \"cilia\": [[\"c-1\", \"c-2\"], [\"c-3\", \"c-1\"]]}}\n",
             "carpet.cilia[1][1]", "\"c-1\"", 1, "already the base of cilium 0");
  expect_bad("array of a carpet", SOURCE " \"patterns\": [{\"pattern\": \"carpet\", \"id\": \"cp\", \"from\": \"supply\", \"rows\": 1, \"cols\": 2,\n"
             "   \"base\": " ACT ", \"tip\": " ACT ", \"feed\": " TUBE ", \"row_tube\": " TUBE ", \"needle\": " TUBE "}],\n"
             " \"array\": {\"actuators\": \"cp\"}}\n",
             "array.actuators", "\"cp\"}", 0, "list its bases");
  expect_bad("array of no pattern", SOURCE CHAIN_HEAD "   \"n\": 3, \"actuator\": " ACT ", \"tube\": " TUBE "}],\n"
             " \"array\": {\"actuators\": \"cc\"}}\n",
             "array.actuators", "\"cc\"", 0, "did you mean 'c'?");
  /* a compiler (model.c) error about a generated element names its template */
  expect_bad("rigid group", SOURCE " \"patterns\": [{\"pattern\": \"carpet\", \"id\": \"cp\", \"from\": \"supply\", \"rows\": 1, \"cols\": 2,\n"
             "   \"base\": {\"type\": \"NM-low\"}, \"tip\": " ACT ", \"feed\": " TUBE ", \"row_tube\": " TUBE ", \"needle\": {\"law\": \"none\"}}]}\n",
             "patterns[0].base", "{\"type\": \"NM-low\"}", 0, "'cp-1-1-base' is joined rigidly");
  expect_bad("patterns not a list", SOURCE " \"patterns\": {\"pattern\": \"chain\"}}\n", "patterns", "{\"pattern\"", 0, "expected a list of patterns");
}

/* ---- 4. the shipped scenes ------------------------------------------------------ */

static void test_problems(void) {
  static const struct {
    const char *name;
    int nact, nres, nsrc, ndyn;
  } scenes[] = {
      {"chain-1000", 1000, 1000, 1, 1000},
      {"tree-1023", 1023, 1023, 1, 1023},
      {"carpet-16x16", 512, 512, 17, 512},
  };
  for (size_t i = 0; i < sizeof scenes / sizeof *scenes; ++i) {
    char path[4096];
    snprintf(path, sizeof path, "%s/problems/%s.json", getenv("MORPHO_SOURCE"), scenes[i].name);
    mo_curve_cache *c = mo_curve_cache_make();
    mo_spec *s = NULL;
    mo_jsonloc *L = NULL;
    mo_model *m = NULL;
    mo_error err;
    int st = mo_spec_load(path, c, &s, &L, &err);
    CHECK_OK(st, err);
    if (st == MO_OK) CHECK_OK(st = mo_model_build(s, MO_LEVEL_SCENE, &m, &err), err);
    if (st == MO_OK) {
      CHECK(s->nact == scenes[i].nact && s->nres == scenes[i].nres && s->nsrc == scenes[i].nsrc);
      CHECK(m->ndyn == scenes[i].ndyn && m->nedge == scenes[i].nres);
      printf("%s: %d actuators, %d restrictors, %d sources\n", scenes[i].name, s->nact, s->nres, s->nsrc);
    }
    if (st == MO_OK && i == 0) CHECK(m->array.n == 1000);
    if (st == MO_OK && i == 2) CHECK(m->carpet.rows == 16 && m->carpet.cols == 16);
    mo_model_free(m);
    mo_spec_free(s);
    mo_jsonloc_free(L);
    mo_curve_cache_free(c);
  }
}

int main(void) {
  TEST_INIT();
  test_chain();
  test_tree_depth();
  test_tree_n();
  test_carpet_plain();
  test_carpet_gradients();
  test_lists();
  test_combined();
  test_carpet_block();
  test_errors();
  test_problems();
  TEST_MAIN_END();
}
