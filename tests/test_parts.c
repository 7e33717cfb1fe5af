/*
 * test_parts.c: a network's independent parts integrated apart (run/parts.h).
 *
 * 1. The rule: a carpet whose rows are fed from delayed copies of the supply
 *    (4 x 8 cilia, 64 actuators) is made in its 4 rows, as is the same carpet
 *    without the delay (section 9); the staggered carpet with "split":
 *    false runs whole, as do one of 2 x 4 (16 actuators, below
 *    MO_PARTS_MIN_ACTUATORS) and a chain (one part).  Each says why.
 * 2. Accuracy against a reference: the staggered carpet apart and whole at
 *    rtol 1e-7, against the whole at rtol 1e-9.  Apart, each row's error is
 *    controlled by its own norm (not diluted by the other rows'), so no
 *    error may exceed the whole run's by more than MAX_ERROR_RATIO, above a
 *    floor of the periodic tolerance (1e-6 relative, below which the
 *    recorded cycle is not determined): the actuators' mid-stroke rise
 *    times (in T), the strokes, the swept areas (relative) and the
 *    timeseries' volumes at every row (in volume ranges).  The swept areas
 *    caught the parts' models sampling a snap by time only (their scenes have
 *    no carpet block to find the tip-path actuators by): 1 % off on
 *    problems/carpet-16x16, against 2e-5 whole.
 * 3. Apart, the summary's "parts" block says so (4 parts, their cycles, none
 *    unconverged), the timeseries has the whole run's columns in its order,
 *    and a second run gives the same metrics and rows bit for bit.
 * 4. The analysis thread: a 2 x 16 staggered carpet (parts of 32 actuators,
 *    enough for the thread) gives the same result bit for bit with the
 *    passes on the thread, which says it ran them there.
 * 5. "split" that is not a boolean is a located scene error.
 * 6. A part's first analysis pass is taken live while the part is
 *    integrated, and a later recorded cycle of its run (a recording ahead
 *    that did not converge) replaces the one it took: fed one cycle's
 *    samples, begun again and fed another's, the pass holds exactly what a
 *    pass fed only the second holds (ranges, sample counts, tip paths), and
 *    the other parts' accumulators are untouched.  (A 6 x 16 carpet-16x16 at
 *    periodic_tol 1e-7 records a row's cycle four times.)
 * 7. An interrupt raised before the run stops it in its first part with
 *    MO_EINTERRUPTED, and the message says which part.
 * 8. The optimiser's evaluations run apart too: an evaluation of the
 *    staggered carpet says it ran in 4 parts, its metrics are bit for bit
 *    those of the design's scene simulated (mo_run_exec), and its eval
 *    record says "parts": 4; with "split": false it runs whole (parts 0),
 *    and the two agree within EVAL_AGREE (relative, on the mean and the
 *    smallest swept area and the row delay): section 2 measures each
 *    within 3e-5 of the rtol 1e-9 reference, while a row left out or
 *    analysed twice moves the mean area by a quarter.
 * 9. Twins: the uniform carpet's 4 rows (every one fed by the supply, alike
 *    but for their ids) are integrated once for all four.  Its result is
 *    bit for bit that of the same run integrating and analysing every row
 *    (the metrics, the snaps, the samples analysed and the timeseries: the
 *    analysis copies the one row's state to the others'), with a quarter of
 *    its steps, and its mean swept area agrees with the whole run's within
 *    EVAL_AGREE.  A
 *    2 x 16 carpet (rows of 32, enough for the analysis thread) with its
 *    passes on the thread gives bit for bit the result of every row
 *    integrated inline: the copy follows the thread's last sample.  A
 *    hand-written 2 x 16 carpet whose block lists row 2's cilia from the
 *    last column to the first has no twins (copying cilium j to cilium j
 *    would swap the tip paths), and its result is that of every row
 *    integrated; listed in order, its rows are twins.  The
 *    rule (section 1): the uniform carpet is made in 4 parts, 1 distinct;
 *    two chains from the supply with different tubes (fed alike, no twins)
 *    in 2 parts, both integrated; with the same tubes, in 2 parts, 1 distinct.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "analysis/metric.h"
#include "analysis/stream.h"
#include "design/problem.h"
#include "base/jsonpath.h"
#include "base/strbuf.h"
#include "report/result.h"
#include "run/parts.h"
#include "run/run.h"

#define MAX_ERROR_RATIO 2.0 /* apart against whole, each error above the floor */
#define ERROR_FLOOR 1e-6    /* the periodic tolerance, relative */
#define EVAL_AGREE 1e-3     /* an evaluation apart against one whole, relative (section 8) */

/* A carpet scene: rows x cols cilia, rows fed delay s apart (0: all from the supply), "split" as given. */
static char *carpet_text(int rows, int cols, double delay, int split, double rtol) {
  mo_strbuf b = {0};
  mo_sb_printf(&b, "{\"name\": \"carpet\", \"sources\": [{\"id\": \"supply\", \"waveform\": {\"shape\": \"trapezoid\", "
                   "\"low\": 0, \"high\": 320000, \"rise\": 1, \"hold\": 9, \"fall\": 4, \"rest\": 4}}],\n"
                   "\"patterns\": [{\"pattern\": \"carpet\", \"id\": \"cp\", \"from\": \"supply\", \"rows\": %d, \"cols\": %d, "
                   "\"base\": {\"type\": \"NM-low\"}, \"tip\": {\"type\": \"NM-low\"}, "
                   "\"feed\": {\"law\": \"laminar\", \"diameter\": 0.0008, \"length\": 0.1}, "
                   "\"row_tube\": {\"law\": \"laminar\", \"diameter\": 0.0008, \"length\": 0.1}, "
                   "\"needle\": {\"law\": \"laminar\", \"diameter\": 0.00017, \"length\": 0.01}, \"bore_ratio\": 0.9",
               rows, cols);
  if (delay > 0.0) mo_sb_printf(&b, ", \"row_delay\": %.17g", delay);
  mo_sb_printf(&b, "}],\n\"simulate\": {\"samples\": 200, \"rtol\": %.17g, \"split\": %s}}\n", rtol, split ? "true" : "false");
  return b.oom ? NULL : b.s;
}

static char *chain_text(int n) {
  mo_strbuf b = {0};
  mo_sb_printf(&b, "{\"name\": \"chain\", \"sources\": [{\"id\": \"supply\", \"waveform\": {\"shape\": \"trapezoid\", \"low\": 0, "
                   "\"high\": 320000, \"rise\": 1, \"hold\": 9, \"fall\": 4, \"rest\": 4}}],\n"
                   "\"patterns\": [{\"pattern\": \"chain\", \"id\": \"c\", \"from\": \"supply\", \"n\": %d, "
                   "\"actuator\": {\"type\": \"NM-low\"}, \"tube\": {\"law\": \"laminar\", \"diameter\": 0.0008, "
                   "\"length\": 0.1}}],\n\"simulate\": {\"max_cycles\": 2, \"samples\": 200}}\n",
               n);
  return b.oom ? NULL : b.s;
}

/* Two chains of n from the supply, their tubes of bores d1 and d2. */
static char *chains_text(int n, double d1, double d2) {
  mo_strbuf b = {0};
  mo_sb_printf(&b, "{\"name\": \"chains\", \"sources\": [{\"id\": \"supply\", \"waveform\": {\"shape\": \"trapezoid\", "
                   "\"low\": 0, \"high\": 320000, \"rise\": 1, \"hold\": 9, \"fall\": 4, \"rest\": 4}}],\n\"patterns\": [");
  for (int k = 0; k < 2; ++k)
    mo_sb_printf(&b, "%s{\"pattern\": \"chain\", \"id\": \"c%d\", \"from\": \"supply\", \"n\": %d, "
                     "\"actuator\": {\"type\": \"NM-low\"}, \"tube\": {\"law\": \"laminar\", \"diameter\": %.17g, "
                     "\"length\": 0.1}}",
                 k ? ", " : "", k + 1, n, k ? d2 : d1);
  mo_sb_printf(&b, "],\n\"simulate\": {\"max_cycles\": 2, \"samples\": 200}}\n");
  return b.oom ? NULL : b.s;
}

static int load_text(mo_run *r, const char *text, mo_error *err) {
  memset(r, 0, sizeof *r);
  if (!text) return mo_fail(err, MO_ENOMEM, "out of memory");
  mo_scene *sc = NULL;
  int st = mo_scene_parse(text, strlen(text), "carpet.json", &sc, err);
  if (st == MO_OK) st = mo_run_load_scene(r, sc, NULL, err);
  r->own_scene = 1;
  if (!r->scene) r->scene = sc;
  return st;
}

static int run_text(mo_run *r, char *text, int thread, mo_error *err) {
  int st = load_text(r, text, err);
  free(text);
  if (st == MO_OK) mo_data_set_analysis_thread(r->data, thread);
  if (st == MO_OK) st = mo_run_exec(r, err);
  if (st != MO_OK) fprintf(stderr, "run: %s\n", err->msg);
  return st;
}

/* ---- 1 ------------------------------------------------------------------------------ */

static void expect_count(char *text, int count, const char *why_part) {
  mo_run r;
  mo_error err;
  int st = load_text(&r, text, &err);
  free(text);
  CHECK_OK(st, err);
  if (st == MO_OK) {
    char why[240];
    int n = mo_parts_count(&r, why, sizeof why);
    printf("parts: %d (%s)\n", n, why);
    CHECK(n == count);
    CHECK(strstr(why, why_part) != NULL);
  }
  mo_run_free(&r);
}

static void the_rule(void) {
  expect_count(carpet_text(4, 8, 0.3, 1, 1e-7), 4, "4 parts, integrated apart");
  expect_count(carpet_text(4, 8, 0.0, 1, 1e-7), 4, "4 parts, 1 distinct");
  expect_count(chains_text(16, 8e-4, 7e-4), 2, "2 parts, integrated apart");
  expect_count(chains_text(16, 8e-4, 8e-4), 2, "2 parts, 1 distinct");
  expect_count(carpet_text(4, 8, 0.3, 0, 1e-7), 1, "\"split\" is false");
  expect_count(carpet_text(2, 4, 0.3, 1, 1e-7), 1, "fewer actuators");
  expect_count(chain_text(48), 1, "");
}

/* ---- 2 ------------------------------------------------------------------------------ */

/* The errors of run x against the reference: rise times (in T), strokes and areas (relative), the timeseries'
 * volumes (in volume ranges). */
typedef struct errors {
  double rise, stroke, area, volume;
} errors;

static errors errors_of(const mo_run *x, const mo_run *ref) {
  errors e = {0};
  const mo_metrics *a = x->metrics, *b = ref->metrics;
  const mo_model *m = ref->model;
  for (int i = 0; i < m->nact; ++i) {
    const mo_act_metrics *p = &a->act[i], *q = &b->act[i];
    e.rise = fmax(e.rise, fabs(p->t_rise - q->t_rise) / m->period);
    e.stroke = fmax(e.stroke, fabs(p->stroke - q->stroke) / q->stroke);
  }
  for (int i = 0; i < b->carpet.rows * b->carpet.cols; ++i)
    e.area = fmax(e.area, fabs(a->carpet.area[i] - b->carpet.area[i]) / fabs(b->carpet.area[i]));
  const mo_series *s = &x->result->series, *t = &ref->result->series;
  for (int j = 0; j < s->ncol && s->nrow > 0 && t->nrow > 0; ++j) {
    int a_id = -1;
    for (int k = 0; k < m->nact; ++k) {
      char name[96];
      snprintf(name, sizeof name, "v_%s_m3", m->act[k].id);
      if (strcmp(s->name[j], name) == 0) a_id = k;
    }
    for (int i = 0; a_id >= 0 && i < s->nrow && i < t->nrow; ++i) {
      size_t k = (size_t)i * (size_t)s->ncol + (size_t)j;
      e.volume = fmax(e.volume, fabs(s->v[k] - t->v[k]) / m->act[a_id].vscale);
    }
  }
  return e;
}

static void print_errors(const char *what, errors e) {
  printf("%s: rise %.3g T, stroke %.3g, area %.3g, volume %.3g of a range\n", what, e.rise, e.stroke, e.area,
         e.volume);
}

static int no_worse(double apart, double whole) { return apart <= MAX_ERROR_RATIO * fmax(whole, ERROR_FLOOR); }

static void accuracy(void) {
  mo_run apart, whole, ref;
  mo_error err;
  int ok = run_text(&apart, carpet_text(4, 8, 0.3, 1, 1e-7), 0, &err) == MO_OK;
  ok &= run_text(&whole, carpet_text(4, 8, 0.3, 0, 1e-7), 0, &err) == MO_OK;
  ok &= run_text(&ref, carpet_text(4, 8, 0.3, 0, 1e-9), 0, &err) == MO_OK;
  CHECK(ok);
  if (ok) {
    errors a = errors_of(&apart, &ref), w = errors_of(&whole, &ref);
    print_errors("apart at rtol 1e-7", a);
    print_errors("whole at rtol 1e-7", w);
    CHECK(no_worse(a.rise, w.rise));
    CHECK(no_worse(a.stroke, w.stroke));
    CHECK(no_worse(a.area, w.area));
    CHECK(no_worse(a.volume, w.volume));
    CHECK(apart.result->series.ncol == whole.result->series.ncol && apart.result->series.nrow == whole.result->series.nrow);
    int same_names = apart.result->series.ncol == whole.result->series.ncol;
    for (int j = 0; same_names && j < apart.result->series.ncol; ++j)
      same_names = strcmp(apart.result->series.name[j], whole.result->series.name[j]) == 0;
    CHECK(same_names);
  }
  mo_run_free(&apart);
  mo_run_free(&whole);
  mo_run_free(&ref);
}

/* ---- 3 ------------------------------------------------------------------------------ */

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

static int same_results(const mo_run *a, const mo_run *b) {
  const mo_metrics *x = a->metrics, *y = b->metrics;
  int bad = 0;
  for (int i = 0; i < x->nact; ++i)
    bad += !same_bits(x->act[i].stroke, y->act[i].stroke) + !same_bits(x->act[i].t_rise, y->act[i].t_rise) +
           !same_bits(x->act[i].t_fall, y->act[i].t_fall) + (x->act[i].nsnap != y->act[i].nsnap);
  for (int i = 0; i < x->carpet.rows * x->carpet.cols; ++i) bad += !same_bits(x->carpet.area[i], y->carpet.area[i]);
  const mo_series *s = &a->result->series, *t = &b->result->series;
  if (s->ncol != t->ncol || s->nrow != t->nrow) return 0;
  return bad == 0 && memcmp(s->v, t->v, (size_t)s->ncol * (size_t)s->nrow * sizeof *s->v) == 0;
}

static void summary_and_repeat(void) {
  mo_run a, b;
  mo_error err;
  int ok = run_text(&a, carpet_text(4, 8, 0.3, 1, 1e-7), 0, &err) == MO_OK;
  ok &= run_text(&b, carpet_text(4, 8, 0.3, 1, 1e-7), 0, &err) == MO_OK;
  CHECK(ok);
  if (ok) {
    json_t *sum = json_loads(a.result->summary, 0, NULL);
    const json_t *p = json_object_get(sum, "parts");
    CHECK(p != NULL);
    printf("parts block: count %lld, cycles %lld to %lld, %lld unconverged; run: %d cycles, %ld steps\n",
           (long long)json_integer_value(json_object_get(p, "count")),
           (long long)json_integer_value(json_object_get(p, "cycles_min")),
           (long long)json_integer_value(json_object_get(p, "cycles_max")),
           (long long)json_integer_value(json_object_get(p, "unconverged")), a.data->stats.cycles, a.data->stats.steps);
    CHECK(json_integer_value(json_object_get(p, "count")) == 4);
    CHECK(json_is_true(json_object_get(p, "apart")));
    CHECK(json_integer_value(json_object_get(p, "cycles_max")) == a.data->stats.cycles);
    CHECK(json_integer_value(json_object_get(p, "unconverged")) == 0 && a.data->stats.converged);
    CHECK(same_results(&a, &b));
    json_decref(sum);
  }
  mo_run_free(&a);
  mo_run_free(&b);
}

/* ---- 4 ------------------------------------------------------------------------------ */

static void analysis_thread(void) {
  mo_run a, b;
  mo_error err;
  int ok = run_text(&a, carpet_text(2, 16, 0.3, 1, 1e-7), 0, &err) == MO_OK;
  ok &= run_text(&b, carpet_text(2, 16, 0.3, 1, 1e-7), 1, &err) == MO_OK;
  CHECK(ok);
  if (ok) {
    printf("2 x 16 apart: threaded passes %d inline, %d with the thread\n", a.data->stats.threaded_passes,
           b.data->stats.threaded_passes);
    json_t *sum = json_loads(a.result->summary, 0, NULL);
    CHECK(json_is_true(json_object_get(json_object_get(sum, "parts"), "apart")));
    json_decref(sum);
    CHECK(a.data->stats.threaded_passes == 0 && b.data->stats.threaded_passes >= 1);
    CHECK(same_results(&a, &b));
  }
  mo_run_free(&a);
  mo_run_free(&b);
}

/* ---- 5 ------------------------------------------------------------------------------ */

static void bad_split(void) {
  const char *text = "{\"name\": \"bad\", \"sources\": [{\"id\": \"s\", \"waveform\": {\"shape\": \"trapezoid\", \"high\": 1e5, \"rise\": 1, \"hold\": 1, \"fall\": 1, \"rest\": 1}}],\n"
                     "\"actuators\": [{\"id\": \"a\", \"type\": \"NM-low\"}],\n"
                     "\"restrictors\": [{\"from\": \"s\", \"to\": \"a\", \"law\": \"laminar\", \"diameter\": 0.001, "
                     "\"length\": 0.1}],\n\"simulate\": {\"split\": 1}}\n";
  mo_scene *sc = NULL;
  mo_error err;
  int st = mo_scene_parse(text, strlen(text), "bad.json", &sc, &err);
  printf("bad split: %s\n", st == MO_OK ? "(accepted)" : err.msg);
  CHECK(st == MO_ESCENE && strstr(err.msg, "bad.json:4:") == err.msg && strstr(err.msg, "simulate.split") != NULL);
  mo_scene_free(sc);
}

/* ---- 6 ------------------------------------------------------------------------------ */

/* Row 1 of a carpet model as a part: its actuators ("cp-1-..."), their restrictors and sources, its cilia. */
typedef struct row_part {
  int act[64], edge[128], src[4], cil[32];
  mo_part_view v;
} row_part;

static void first_row(const mo_model *m, row_part *p) {
  memset(p, 0, sizeof *p);
  for (int a = 0; a < m->nact && p->v.nact < 64; ++a)
    if (strncmp(m->act[a].id, "cp-1-", 5) == 0) p->act[p->v.nact++] = a;
  for (int e = 0; e < m->nedge && p->v.nedge < 128; ++e) {
    int a = m->edge[e].act_a >= 0 ? m->edge[e].act_a : m->edge[e].act_b;
    if (strncmp(m->act[a].id, "cp-1-", 5) != 0) continue;
    p->edge[p->v.nedge++] = e;
    int s = m->edge[e].a.src >= 0 ? m->edge[e].a.src : m->edge[e].b.src;
    if (s >= 0 && p->v.nsrc == 0) p->src[p->v.nsrc++] = s;
  }
  for (int i = 0; i < m->carpet.cols && i < 32; ++i) p->cil[p->v.ncil++] = i;
  p->v.act = p->act;
  p->v.edge = p->edge;
  p->v.src = p->src;
  p->v.cil = p->cil;
}

/* One cycle of made-up samples of the part (phase shifts the volumes' oscillation). */
static void feed_cycle(const mo_model *m, const row_part *p, mo_sink *s, mo_data *d, double phase) {
  double v[64], ps[4] = {1e5, 1e5, 1e5, 1e5};
  int n = 400;
  for (int k = 0; k <= n; ++k) {
    double t = m->period * k / n;
    for (int j = 0; j < p->v.nact; ++j) {
      const mo_curve *c = m->act[p->act[j]].curve;
      double lo = c->v[0], hi = c->v[c->n - 1];
      v[j] = lo + (hi - lo) * (0.5 + 0.45 * sin(2 * M_PI * t / m->period + phase + 0.1 * j));
    }
    unsigned flags = MO_SAMPLE_ANALYSIS | (k == 0 ? MO_SAMPLE_FIRST : 0) | (k == n ? MO_SAMPLE_LAST : 0);
    s->sample(s->ctx, d, t, flags, v, ps);
  }
}

/* Pass 1 of the part fed the cycles of the given phases, each begun anew; its metrics (taken). */
static mo_metrics *pass1_of(const mo_run *r, const row_part *p, const double *phase, int n, double *tip_sum) {
  mo_error err;
  if (mo_metrics_parts_begin(r->model, r->data, &err) != MO_OK) return NULL;
  const mo_part_view *view = &p->v;
  mo_part_group g = {1, &view};
  mo_sink s = mo_metrics_group_sink(r->data, &g);
  for (int k = 0; k < n; ++k) {
    s.begin(s.ctx, r->data);
    feed_cycle(r->model, p, &s, r->data, phase[k]);
  }
  mo_analyzer *an = r->data->analyzer;
  *tip_sum = an->ctip[0].sum + an->ctip[p->v.ncil - 1].sum;
  mo_analyzer_end(an, r->data);
  return mo_analyzer_take(an);
}

static void restart(void) {
  mo_run r;
  mo_error err;
  char *text = carpet_text(2, 16, 0.3, 1, 1e-7);
  int st = load_text(&r, text, &err);
  free(text);
  CHECK_OK(st, err);
  if (st == MO_OK) {
    row_part p;
    first_row(r.model, &p);
    const double twice[] = {1.0, 0.0}, once[] = {0.0};
    double tip2 = 0, tip1 = 0;
    mo_metrics *a = pass1_of(&r, &p, twice, 2, &tip2), *b = pass1_of(&r, &p, once, 1, &tip1);
    CHECK(a && b && p.v.nact == 32 && p.v.ncil == 16);
    if (a && b) {
      int bad = 0, other = 0;
      for (int j = 0; j < p.v.nact; ++j) {
        const mo_act_metrics *x = &a->act[p.act[j]], *y = &b->act[p.act[j]];
        bad += memcmp(x, y, sizeof *x) != 0;
      }
      for (int k = 0; k < r.model->nact; ++k) /* the second row, never fed: as the pass began */
        if (strncmp(r.model->act[k].id, "cp-2-", 5) == 0)
          other += !(a->act[k].v_min == INFINITY && a->act[k].v_max == -INFINITY);
      printf("restart: %d of %d actuators differ, samples %ld against %ld, tip sums %.17g against %.17g\n", bad, p.v.nact,
             a->nsamples, b->nsamples, tip2, tip1);
      CHECK(bad == 0 && a->nsamples == b->nsamples && tip2 == tip1 && other == 0);
    }
    mo_metrics_free(a);
    mo_metrics_free(b);
  }
  mo_run_free(&r);
}

/* ---- 7 ------------------------------------------------------------------------------ */

static void interrupted(void) {
  mo_run r;
  mo_error err;
  char *text = carpet_text(4, 8, 0.3, 1, 1e-7);
  int st = load_text(&r, text, &err);
  free(text);
  CHECK_OK(st, err);
  if (st == MO_OK) {
    mo_interrupt flag = {0};
    mo_interrupt_raise(&flag);
    mo_hooks h = mo_default_hooks();
    h.interrupt = &flag;
    mo_data_set_hooks(r.data, &h);
    st = mo_run_exec(&r, &err);
    printf("interrupted: %s\n", st == MO_OK ? "(finished)" : err.msg);
    CHECK(st == MO_EINTERRUPTED && strstr(err.msg, "part 1 of 4") != NULL);
  }
  mo_run_free(&r);
}

/* ---- 8 ------------------------------------------------------------------------------ */

/* The staggered carpet as an optimisation problem over its needles' bore. */
static mo_problem *carpet_problem(int split) {
  char *scene = carpet_text(4, 8, 0.3, split, 1e-7);
  if (!scene) return NULL;
  size_t n = strlen(scene);
  while (n > 0 && scene[n - 1] != '}') --n; /* the scene's closing brace */
  mo_strbuf b = {0};
  mo_sb_printf(&b, "%.*s, \"optimize\": {\"objective\": \"carpet_area\", \"variables\": [{\"name\": \"needle\", "
                   "\"path\": \"patterns[0].needle.diameter\", \"min\": 1.2e-4, \"max\": 2.4e-4}], "
                   "\"starts\": 1, \"max_evals\": 2}}\n",
               (int)(n - 1), scene);
  free(scene);
  mo_problem *P = NULL;
  mo_error err;
  int st = b.oom ? MO_ENOMEM : mo_problem_parse(b.s, strlen(b.s), "opt-carpet.json", MO_PROBLEM_OPTIMIZE, &P, &err);
  free(b.s);
  CHECK_OK(st, err);
  return st == MO_OK ? P : NULL;
}

static int evaluate(const mo_problem *P, double bore, mo_eval *e) {
  mo_evaluator *E = NULL;
  mo_error err;
  int st = mo_evaluator_make(P, &E, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) st = mo_evaluate(E, 0, &bore, e);
  if (st == MO_OK && !e->ok) fprintf(stderr, "evaluation: %s\n", e->msg);
  mo_evaluator_free(E);
  return st == MO_OK && e->ok ? MO_OK : MO_ESOLVER;
}

/* The design's scene simulated as `morpho simulate` runs it. */
static int simulate_design(const mo_problem *P, double bore, mo_run *r) {
  json_t *scene = mo_problem_scene_of(P, 0, &bore);
  char *text = scene ? mo_json_dump(scene, JSON_COMPACT, 1) : NULL;
  json_decref(scene);
  mo_error err;
  return run_text(r, text, 0, &err);
}

static int same_metrics(const mo_run *r, const mo_eval *e) {
  int same = 1;
  for (int k = 0; k < MO_METRIC_COUNT; ++k) {
    double v = mo_metric_get(k, r->model, r->data, r->metrics);
    if (!(isnan(v) && isnan(e->metric[k])) && !same_bits(v, e->metric[k])) {
      fprintf(stderr, "%s: %.17g simulated, %.17g evaluated\n", mo_metric_name(k), v, e->metric[k]);
      same = 0;
    }
  }
  return same;
}

static int agree(const mo_eval *a, const mo_eval *b, int k) {
  double x = a->metric[k], y = b->metric[k], rel = fabs(x - y) / fmax(fabs(x), fabs(y));
  printf("evaluation apart against whole, %s: %.9g against %.9g (relative %.2g)\n", mo_metric_name(k), x, y, rel);
  return rel <= EVAL_AGREE;
}

static void evaluations(void) {
  const double bore = 1.7e-4;
  mo_problem *P = carpet_problem(1), *W = carpet_problem(0);
  mo_eval e, w;
  if (P && W && evaluate(P, bore, &e) == MO_OK && evaluate(W, bore, &w) == MO_OK) {
    printf("evaluation: %d parts apart, %d with \"split\": false\n", e.parts, w.parts);
    CHECK(e.parts == 4 && w.parts == 0);
    json_t *rec = mo_eval_json(P, &e);
    CHECK(json_integer_value(json_object_get(rec, "parts")) == 4);
    json_decref(rec);
    mo_run r;
    if (simulate_design(P, bore, &r) == MO_OK) CHECK(same_metrics(&r, &e));
    mo_run_free(&r);
    CHECK(agree(&e, &w, MO_METRIC_carpet_area_mean_m2));
    CHECK(agree(&e, &w, MO_METRIC_carpet_area_min_m2));
    CHECK(agree(&e, &w, MO_METRIC_carpet_row_delay_s));
  } else {
    CHECK(0);
  }
  mo_problem_free(P);
  mo_problem_free(W);
}

/* ---- 9 ------------------------------------------------------------------------------ */

static long parts_int(const mo_run *r, const char *key) {
  json_t *sum = json_loads(r->result->summary, 0, NULL);
  long v = (long)json_integer_value(json_object_get(json_object_get(sum, "parts"), key));
  json_decref(sum);
  return v;
}

/* The uniform carpet's mean swept area, relative difference between two runs. */
static double area_difference(const mo_run *a, const mo_run *b) {
  double x = mo_metric_get(MO_METRIC_carpet_area_mean_m2, a->model, a->data, a->metrics);
  double y = mo_metric_get(MO_METRIC_carpet_area_mean_m2, b->model, b->data, b->metrics);
  return fabs(x - y) / fmax(fabs(x), fabs(y));
}

static int run_twins(mo_run *r, int rows, int cols, int integrate_twins, int split, int thread) {
  mo_error err;
  char *text = carpet_text(rows, cols, 0.0, split, 1e-7);
  int st = load_text(r, text, &err);
  free(text);
  r->integrate_twins = integrate_twins;
  if (st == MO_OK) mo_data_set_analysis_thread(r->data, thread);
  if (st == MO_OK) st = mo_run_exec(r, &err);
  if (st != MO_OK) fprintf(stderr, "run: %s\n", err.msg);
  return st;
}

/* A uniform carpet of 2 rows x cols written by hand, every row a chain of bases from the supply, its actuators
 * listed row by row; the carpet block lists row 2's cilia from the last column to the first when reversed. */
static char *hand_carpet_text(int cols, int reversed) {
  mo_strbuf b = {0};
  mo_sb_printf(&b, "{\"name\": \"hand\", \"sources\": [{\"id\": \"supply\", \"waveform\": {\"shape\": \"trapezoid\", "
                   "\"low\": 0, \"high\": 320000, \"rise\": 1, \"hold\": 9, \"fall\": 4, \"rest\": 4}}],\n\"actuators\": [");
  for (int r = 1; r <= 2; ++r)
    for (int c = 1; c <= cols; ++c)
      mo_sb_printf(&b, "%s{\"id\": \"b%d-%d\", \"type\": \"NM-low\"}, {\"id\": \"t%d-%d\", \"type\": \"NM-low\"}",
                   r + c > 2 ? ", " : "", r, c, r, c);
  mo_sb_printf(&b, "],\n\"restrictors\": [");
  for (int r = 1; r <= 2; ++r)
    for (int c = 1; c <= cols; ++c) {
      if (c == 1) mo_sb_printf(&b, "%s{\"from\": \"supply\", \"to\": \"b%d-1\"", r > 1 ? ", " : "", r);
      else mo_sb_printf(&b, ", {\"from\": \"b%d-%d\", \"to\": \"b%d-%d\"", r, c - 1, r, c);
      mo_sb_printf(&b, ", \"law\": \"laminar\", \"diameter\": 0.0008, \"length\": 0.1}, {\"from\": \"b%d-%d\", "
                       "\"to\": \"t%d-%d\", \"law\": \"laminar\", \"diameter\": 0.00017, \"length\": 0.01}", r, c, r, c);
    }
  mo_sb_printf(&b, "],\n\"carpet\": {\"rows\": 2, \"cols\": %d, \"cilia\": [", cols);
  for (int r = 1; r <= 2; ++r)
    for (int k = 1; k <= cols; ++k) {
      int c = reversed && r == 2 ? cols + 1 - k : k;
      mo_sb_printf(&b, "%s[\"b%d-%d\", \"t%d-%d\"]", r + k > 2 ? ", " : "", r, c, r, c);
    }
  mo_sb_printf(&b, "]},\n\"simulate\": {\"samples\": 200, \"max_cycles\": 2}}\n");
  return b.oom ? NULL : b.s;
}

/* Twins are also alike in the order of their carpet cilia: with row 2's listed reversed, the rows are distinct. */
static void twins_cilia_order(void) {
  mo_run a, b;
  mo_error err;
  char *reversed = hand_carpet_text(16, 1), *in_order = hand_carpet_text(16, 0);
  int ok = load_text(&a, reversed, &err) == MO_OK, okb = 0;
  CHECK_OK(ok ? MO_OK : MO_ESCENE, err);
  if (ok) {
    char why[240];
    int n = mo_parts_count(&a, why, sizeof why);
    printf("hand-written carpet, row 2's cilia reversed: %d parts (%s)\n", n, why);
    CHECK(n == 2 && strstr(why, "integrated apart") != NULL);
    okb = mo_run_exec(&a, &err) == MO_OK;
  }
  int st = load_text(&b, reversed, &err);
  b.integrate_twins = 1;
  if (st == MO_OK) st = mo_run_exec(&b, &err);
  CHECK(okb && st == MO_OK);
  if (okb && st == MO_OK) CHECK(same_results(&a, &b));
  mo_run_free(&a);
  mo_run_free(&b);
  ok = load_text(&a, in_order, &err) == MO_OK;
  if (ok) {
    char why[240];
    int n = mo_parts_count(&a, why, sizeof why);
    printf("hand-written carpet, in order: %d parts (%s)\n", n, why);
    CHECK(n == 2 && strstr(why, "2 parts, 1 distinct") != NULL);
  }
  mo_run_free(&a);
  free(reversed);
  free(in_order);
}

/* The copy after a pass taken on the analysis thread: 2 x 16 (rows of 32 actuators, enough for the thread). */
static void twins_on_the_thread(void) {
  mo_run a, b;
  int ok = run_twins(&a, 2, 16, 0, 1, 1) == MO_OK;
  ok &= run_twins(&b, 2, 16, 1, 1, 0) == MO_OK;
  CHECK(ok);
  if (ok) {
    printf("twins on the analysis thread: %ld integrated, %d threaded passes; every part integrated inline: %ld\n",
           parts_int(&a, "integrated"), a.data->stats.threaded_passes, parts_int(&b, "integrated"));
    CHECK(parts_int(&a, "integrated") == 1 && parts_int(&b, "integrated") == 2);
    CHECK(a.data->stats.threaded_passes >= 1 && b.data->stats.threaded_passes == 0);
    CHECK(same_results(&a, &b) && a.metrics->nsamples == b.metrics->nsamples);
  }
  mo_run_free(&a);
  mo_run_free(&b);
}

static void twins(void) {
  mo_run a, b, w;
  int ok = run_twins(&a, 4, 8, 0, 1, 0) == MO_OK;
  ok &= run_twins(&b, 4, 8, 1, 1, 0) == MO_OK;
  ok &= run_twins(&w, 4, 8, 0, 0, 0) == MO_OK;
  CHECK(ok);
  if (ok) {
    printf("twins: %ld parts, %ld integrated, %ld steps; every part integrated: %ld, %ld steps; whole: %ld steps\n",
           parts_int(&a, "count"), parts_int(&a, "integrated"), a.data->stats.steps, parts_int(&b, "integrated"),
           b.data->stats.steps, w.data->stats.steps);
    CHECK(parts_int(&a, "count") == 4 && parts_int(&a, "integrated") == 1 && parts_int(&b, "integrated") == 4);
    CHECK(4 * a.data->stats.steps == b.data->stats.steps);
    CHECK(a.data->nsnap == b.data->nsnap && a.data->nsnap > 0);
    CHECK(same_results(&a, &b));
    CHECK(a.metrics->nsamples == b.metrics->nsamples);
    double rel = area_difference(&a, &w);
    printf("twins against whole: mean swept area differs by %.2g relative\n", rel);
    CHECK(rel <= EVAL_AGREE);
  }
  mo_run_free(&a);
  mo_run_free(&b);
  mo_run_free(&w);
}

int main(void) {
  TEST_INIT();
  the_rule();
  accuracy();
  summary_and_repeat();
  analysis_thread();
  bad_split();
  restart();
  interrupted();
  evaluations();
  twins();
  twins_on_the_thread();
  twins_cilia_order();
  TEST_MAIN_END();
}
