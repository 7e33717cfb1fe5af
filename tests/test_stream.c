/*
 * test_stream.c: the streamed analysis, the record selection and the
 * memory a run holds.
 *
 * 1. Exactness.  The analysis of a kept trace equals the definitions
 *    evaluated directly over every sample (reference_check), bit for bit:
 *    strokes, mid-stroke crossings, the swept area and each restrictor's
 *    largest Reynolds number (the analysis takes it at the extreme pressure
 *    drops; tests/data/config4-darcy.json checks it on Darcy's law too).
 *    Streaming the recorded cycle (pass 1 while it is
 *    integrated, pass 2 while it is replayed from its saved start) at
 *    resolution 0 gives bit-identical metrics and timeseries to analysing
 *    the kept trace: the replay repeats the cycle exactly and resolution 0
 *    skips only exact repeats (analysis/stream.h).  Fig. 3 configuration 4
 *    (cilium, quasi-static base) and the Fig. 4 array (four dynamic
 *    actuators) and tests/data/rc-plateau.json (a pressure-controlled
 *    actuator that sits still until the supply ramps: its curvature
 *    repeats exactly and then jumps through mid-stroke, so the crossing must
 *    be interpolated on the last sample interval, not from the first
 *    sample of the repeats) and tests/data/rc-square.json (the same at
 *    delay 0: the supply jumps at the cycle's start, so a0 rises between
 *    the cycle's last sample and its first, at t = 0 exactly; the
 *    definition's pairs run round the cycle through that one too).  On
 *    rc-square, a0 rises once at t = 0 and falls once, and no array
 *    actuator is reported without a stroke.  Where a source jumps at a
 *    corner off the sampling grids (rc-plateau's rise at 2 s and fall at
 *    12 s, with corner stops and with global sources; rc-square's fall at
 *    10 s; a points waveform's wrap from its last value to its first at its
 *    delay, 1.3 s), a0's crossing is the jump's time to round-off: the cycle
 *    holds a sample on each side of the jump.
 * 2. Resolution.  At the default resolution (delta = periodic_tol x the
 *    curve's volume range) ranges may move by at most delta |dkappa/dv| at
 *    each end, so strokes agree within 2 delta K with K = 3 x the largest
 *    secant slope of the KV table (a Steffen spline's slope is at most 3x
 *    the neighbouring secants); crossing times within 1e-4 T (the sampling
 *    resolution of the analysis grid, T / 2048, is 5e-4 T).
 * 3. Record selection: "sources", "none", a custom list and "every" give
 *    the columns documented in analysis/record.h, with the same values as
 *    the full table; "auto" reduces a table beyond MO_RECORD_AUTO_CELLS.
 *    Every mode's kymograph equals the full table's tip-drop columns, bit
 *    for bit, whether copied from the row or evaluated again.
 * 4. Memory: a streamed 2000-actuator chain holds O(N) bytes after a run,
 *    the same after a run with four times the steps (tighter tolerance);
 *    keeping its trace would hold more than 40x that.
 * 5. The analysis thread (analysis/pipe.h): a streamed chain of 48 and a
 *    4 x 5 carpet analysed on a thread of their own give the same metrics,
 *    phases and timeseries, bit for bit, as analysed inline (both passes on
 *    the thread); so does the chain's kept cycle (its first pass on the
 *    thread while the cycle is recorded, the second from the trace).
 *    A run interrupted from another thread at any moment (0 to 200 ms in,
 *    through cycling, the recorded cycle and the replay) stops with
 *    MO_EINTERRUPTED or finishes, and never hangs.
 */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "analysis/pipe.h"
#include "analysis/stream.h"
#include "physics/kinematics.h"
#include "base/strbuf.h"
#include "engine/record.h"
#include "report/result.h"
#include "run/run.h"
#include "testutil.h"
#include "testscene.h"

static char path[4096];
static const char *problem(const char *name) {
  snprintf(path, sizeof path, "%s/problems/%s.json", getenv("MORPHO_SOURCE"), name);
  return path;
}

static char dpath[4096];
static const char *data(const char *name) {
  snprintf(dpath, sizeof dpath, "%s/tests/data/%s.json", getenv("MORPHO_SOURCE"), name);
  return dpath;
}


/* Load a scene, apply "simulate.<key>" = value settings, compile, run. */
static int run_scene(mo_run *r, const char *file, const char *const *settings, double stream_dv) {
  mo_error err;
  memset(r, 0, sizeof *r);
  mo_scene *sc = NULL;
  int st = mo_scene_load(file, &sc, &err);
  if (st == MO_OK && !test_has_simulate(sc)) st = mo_scene_set(sc, "simulate", "{}", &err);
  for (int i = 0; st == MO_OK && settings && settings[i]; i += 2) st = mo_scene_set(sc, settings[i], settings[i + 1], &err);
  if (st == MO_OK) st = mo_run_load_scene(r, sc, NULL, &err);
  r->own_scene = 1;
  if (!r->scene) r->scene = sc;
  if (st == MO_OK && stream_dv >= 0.0) r->model->set.stream_dv = stream_dv;
  if (st == MO_OK) st = mo_run_exec(r, &err);
  if (st != MO_OK) fprintf(stderr, "%s: %s\n", file, err.msg);
  return st;
}

/* A crossing at a jump lies on the jump's time to round-off in the cycle
 * start c T added and taken off again (c up to a few hundred): well below
 * the analysis grid's T / 2047, which a crossing interpolated over the
 * sample interval after the jump misses by (rc-square: 3e-4 s of 20 s). */
#define MO_JUMP_TIME_TOL 1e-12

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* The same metrics and timeseries, bit for bit. */
static void compare_bits(const mo_run *a, const mo_run *b) {
  const mo_metrics *x = a->metrics, *y = b->metrics;
  int bad = 0;
  for (int i = 0; i < x->nact; ++i) {
    const mo_act_metrics *p = &x->act[i], *q = &y->act[i];
    bad += !same_bits(p->stroke, q->stroke) + !same_bits(p->v_min, q->v_min) + !same_bits(p->p_max, q->p_max) +
           !same_bits(p->t_rise, q->t_rise) + !same_bits(p->t_fall, q->t_fall) + (p->n_rise != q->n_rise) +
           (p->nsnap != q->nsnap) + !same_bits(p->drop_max, q->drop_max);
  }
  bad += !same_bits(x->area_signed, y->area_signed) + !same_bits(x->delay_inflation, y->delay_inflation) +
         !same_bits(x->delay_deflation, y->delay_deflation);
  for (int e = 0; e < x->nedge; ++e) bad += !same_bits(x->re_max[e], y->re_max[e]);
  CHECK(bad == 0);
  const mo_series *s = &a->result->series, *t = &b->result->series;
  CHECK(s->ncol == t->ncol && s->nrow == t->nrow);
  if (s->ncol == t->ncol && s->nrow == t->nrow)
    CHECK(memcmp(s->v, t->v, (size_t)s->ncol * (size_t)s->nrow * sizeof *s->v) == 0);
}

/* The same, a from a kept trace and b streamed (with one replay). */
static void compare_exact(const mo_run *a, const mo_run *b) {
  compare_bits(a, b);
  CHECK(b->data->stats.replays == 1 && a->data->stats.replays == 0);
}

/* 3 x the largest secant slope of actuator a's KV table, 1/m per m^3. */
static double kappa_slope_bound(const mo_model *m, int a) {
  const mo_curve *c = m->act[a].curve;
  double s = 0.0;
  for (int i = 0; i + 1 < c->n; ++i) {
    double q = fabs((c->kappa[i + 1] - c->kappa[i]) / (c->v[i + 1] - c->v[i]));
    if (q > s) s = q;
  }
  return 3.0 * s;
}

static void compare_close(const mo_run *a, const mo_run *b) {
  const mo_model *m = a->model;
  double T = m->period;
  for (int i = 0; i < m->nact; ++i) {
    const mo_act_metrics *p = &a->metrics->act[i], *q = &b->metrics->act[i];
    double tol = 2.0 * m->set.periodic_tol * m->act[i].vscale * kappa_slope_bound(m, i);
    CHECK_CLOSE(q->stroke, p->stroke, 0.0, tol);
    if (isfinite(p->t_rise)) CHECK_CLOSE(q->t_rise, p->t_rise, 0.0, 1e-4 * T);
    if (isfinite(p->t_fall)) CHECK_CLOSE(q->t_fall, p->t_fall, 0.0, 1e-4 * T);
  }
  if (a->metrics->has_array) {
    CHECK_CLOSE(b->metrics->delay_inflation, a->metrics->delay_inflation, 0.0, 1e-4 * T);
    CHECK_CLOSE(b->metrics->delay_deflation, a->metrics->delay_deflation, 0.0, 1e-4 * T);
  }
  if (a->metrics->has_cilium) CHECK_CLOSE(b->metrics->area, a->metrics->area, 1e-4, 0.0);
}

/* The definitions over every sample of the kept trace, computed directly:
 * curvature ranges, first rise after the minimum and first fall after the
 * maximum (circularly, linear interpolation), and the tip-path area. */
static void reference_check(const mo_run *r) {
  const mo_model *m = r->model;
  mo_data *d = r->data;
  const mo_trace *tr = &d->trace;
  int n = tr->n;
  double *k = malloc((size_t)n * sizeof *k), *x = malloc((size_t)n * sizeof *x), *y = malloc((size_t)n * sizeof *y);
  double kbuf[8];
  int bad = 0;
  for (int a = 0; a < m->nact && k; ++a) {
    int imin = 0, imax = 0;
    for (int i = 0; i < n; ++i) {
      k[i] = mo_trace_kappa(m, d, i, a);
      if (k[i] < k[imin]) imin = i;
      if (k[i] > k[imax]) imax = i;
    }
    const mo_act_metrics *am = &r->metrics->act[a];
    bad += !same_bits(am->kappa_min, k[imin]) + !same_bits(am->kappa_max, k[imax]);
    double mid = 0.5 * (k[imin] + k[imax]), first[2] = {NAN, NAN}, T = m->period;
    for (int pass = 0; pass < 2 && k[imax] > k[imin]; ++pass)
      for (int s = 0; s < n && isnan(first[pass]); ++s) { /* the pairs round the cycle, the last to the first too */
        int i = ((pass ? imax : imin) + s) % n, j = (i + 1) % n;
        double tj = j ? tr->t[j] : tr->t[0] + T;
        int hit = pass ? (k[i] > mid && k[j] <= mid) : (k[i] < mid && k[j] >= mid);
        if (hit) first[pass] = fmod(tr->t[i] + (mid - k[i]) / (k[j] - k[i]) * (tj - tr->t[i]), T);
      }
    bad += !(same_bits(am->t_rise, first[0]) || (isnan(am->t_rise) && isnan(first[0])));
    bad += !(same_bits(am->t_fall, first[1]) || (isnan(am->t_fall) && isnan(first[1])));
  }
  if (m->cilium.nseg > 0 && m->cilium.nseg <= 8 && x && y) {
    for (int i = 0; i < n; ++i) mo_trace_tip(m, d, i, kbuf, &x[i], &y[i]);
    bad += !same_bits(r->metrics->area_signed, mo_shoelace(n, x, y, 1));
  }
  for (int e = 0; e < m->nedge; ++e) { /* the largest Reynolds number over every sample's flow */
    double re = 0.0;
    for (int i = 0; i < n; ++i) re = fmax(re, mo_flow_reynolds(&m->edge[e].law, mo_trace_flow(m, d, i, e)));
    bad += !same_bits(r->metrics->re_max[e], re);
  }
  CHECK(bad == 0);
  free(k);
  free(x);
  free(y);
}

static void exactness_and_resolution(const char *file) {
  static const char *const trace[] = {"simulate.analysis", "\"trace\"", NULL};
  static const char *const stream[] = {"simulate.analysis", "\"stream\"", NULL};
  mo_run a, b, c;
  int sa = run_scene(&a, file, trace, -1.0);
  int sb = run_scene(&b, file, stream, 0.0);
  int sc = run_scene(&c, file, stream, -1.0);
  CHECK(sa == MO_OK && sb == MO_OK && sc == MO_OK);
  if (sa == MO_OK && sb == MO_OK && sc == MO_OK) {
    CHECK(a.model->set.keep == MO_KEEP_TRACE && b.model->set.keep == MO_KEEP_STREAM);
    reference_check(&a);
    compare_exact(&a, &b);
    compare_close(&a, &c);
  }
  mo_run_free(&a);
  mo_run_free(&b);
  mo_run_free(&c);
}

/* rc-square: a0's rise lies across the cycle's wrap (see the header). */
static void square_wave_at_start(void) {
  mo_run r;
  if (run_scene(&r, data("rc-square"), NULL, -1.0) != MO_OK) {
    CHECK(0);
    mo_run_free(&r);
    return;
  }
  int a0 = 0;
  while (a0 < r.model->nact && strcmp(r.model->act[a0].id, "a0")) ++a0;
  CHECK(a0 < r.model->nact);
  if (a0 < r.model->nact) {
    const mo_act_metrics *am = &r.metrics->act[a0];
    printf("rc-square: a0 rises at %.9g s (%d), falls at %.9g s (%d); delay %.6g s\n", am->t_rise, am->n_rise, am->t_fall,
           am->n_fall, r.metrics->delay_inflation);
    CHECK(am->t_rise == 0.0 && am->n_rise == 1 && am->n_fall == 1);
    CHECK(isfinite(r.metrics->delay_inflation));
  }
  for (int i = 0; i < r.metrics->warn.n; ++i) CHECK(r.metrics->warn.w[i].check != MO_CHECK_ARRAY_FLAT);
  mo_run_free(&r);
}

/* Actuator a0's first rise and fall of scene file with settings. */
static int a0_times(const char *file, const char *const *settings, double *rise, double *fall) {
  mo_run r;
  int st = run_scene(&r, file, settings, -1.0);
  *rise = *fall = NAN;
  for (int a = 0; st == MO_OK && a < r.model->nact; ++a)
    if (!strcmp(r.model->act[a].id, "a0")) {
      *rise = r.metrics->act[a].t_rise;
      *fall = r.metrics->act[a].t_fall;
    }
  mo_run_free(&r);
  return st;
}

/* A source that jumps at a corner off the sampling grids (see the header):
 * the pressure-controlled a0's crossing lies on the jump, to round-off. */
static void crossings_at_jumps(void) {
  static const char *const global[] = {"simulate.corner_stop", "false", NULL};
  static const char *const wrap[] = {"sources[0].waveform",
                                     "{\"shape\": \"points\", \"points\": [[0, 0], [3, 0], [3.5, 100000], [20, 100000]], "
                                     "\"delay\": 1.3}",
                                     NULL};
  struct {
    const char *scene, *what;
    const char *const *settings;
    double rise, fall; /* NAN: not checked */
  } cases[] = {
      {"rc-plateau", "corner stops", NULL, 2.0, 12.0},
      {"rc-plateau", "global sources", global, 2.0, 12.0},
      {"rc-square", "corner stops", NULL, 0.0, 10.0},
      {"rc-plateau", "points wrapping at 1.3 s", wrap, NAN, 1.3},
  };
  for (size_t i = 0; i < sizeof cases / sizeof *cases; ++i) {
    double rise, fall, T = 20.0;
    CHECK(a0_times(data(cases[i].scene), cases[i].settings, &rise, &fall) == MO_OK);
    printf("%s, %s: a0 rises at %.17g s, falls at %.17g s\n", cases[i].scene, cases[i].what, rise, fall);
    if (!isnan(cases[i].rise)) CHECK_CLOSE(rise, cases[i].rise, 0.0, MO_JUMP_TIME_TOL * T);
    CHECK_CLOSE(fall, cases[i].fall, 0.0, MO_JUMP_TIME_TOL * T);
  }
}

/* ---- record selection -------------------------------------------------------------- */

static int column(const mo_series *s, const char *name) {
  for (int j = 0; j < s->ncol; ++j)
    if (!strcmp(s->name[j], name)) return j;
  return -1;
}

static void check_columns(const mo_series *s, const char *const *want, int n) {
  CHECK(s->ncol == n);
  for (int j = 0; j < n && j < s->ncol; ++j) {
    if (strcmp(s->name[j], want[j]) != 0) fprintf(stderr, "column %d: %s, expected %s\n", j, s->name[j], want[j]);
    CHECK(!strcmp(s->name[j], want[j]));
  }
}

/* Every column of `part` equals the same column of `full`, bit for bit. */
static void check_values(const mo_series *part, const mo_series *full) {
  CHECK(part->nrow == full->nrow);
  for (int j = 0; j < part->ncol; ++j) {
    int k = column(full, part->name[j]);
    CHECK(k >= 0);
    if (k < 0 || part->nrow != full->nrow) continue;
    int diff = 0;
    for (int i = 0; i < part->nrow; ++i)
      diff += !same_bits(part->v[(size_t)i * part->ncol + j], full->v[(size_t)i * full->ncol + k]);
    CHECK(diff == 0);
  }
}

static void record_modes(void) {
  const char *f = problem("fig4-metachrony");
  static const char *const all[] = {"simulate.samples", "200", NULL};
  static const char *const src[] = {"simulate.samples", "200", "simulate.record", "\"sources\"", NULL};
  static const char *const none[] = {"simulate.samples", "200", "simulate.record", "\"none\"", NULL};
  static const char *const custom[] = {"simulate.samples", "200", "simulate.record",
                                       "{\"sources\": false, \"actuators\": [\"a2\"], \"restrictors\": [\"t3\"]}", NULL};
  static const char *const every[] = {"simulate.samples", "200", "simulate.record",
                                      "{\"actuators\": \"all\", \"every\": 2, \"tip\": false}", NULL};
  mo_run r[5];
  int ok = run_scene(&r[0], f, all, -1.0) == MO_OK;
  ok &= run_scene(&r[1], f, src, -1.0) == MO_OK;
  ok &= run_scene(&r[2], f, none, -1.0) == MO_OK;
  ok &= run_scene(&r[3], f, custom, -1.0) == MO_OK;
  ok &= run_scene(&r[4], f, every, -1.0) == MO_OK;
  CHECK(ok);
  if (ok) {
    static const char *const w1[] = {"t_s", "p_supply_Pa", "q_t1_m3_s"};
    static const char *const w2[] = {"t_s"};
    static const char *const w3[] = {"t_s", "v_a2_m3", "p_a2_Pa", "kappa_a2_1_per_m", "d_a2_m", "q_t3_m3_s"};
    static const char *const w4[] = {"t_s", "p_supply_Pa", "v_a1_m3", "v_a3_m3", "p_a1_Pa", "p_a3_Pa",
                                     "kappa_a1_1_per_m", "kappa_a3_1_per_m", "d_a1_m", "d_a3_m"};
    check_columns(&r[1].result->series, w1, 3);
    check_columns(&r[2].result->series, w2, 1);
    check_columns(&r[3].result->series, w3, 6);
    check_columns(&r[4].result->series, w4, 10);
    for (int i = 1; i < 5; ++i) check_values(&r[i].result->series, &r[0].result->series);
    /* the kymograph has every array actuator whatever is recorded, and the full table's drops: copied
     * from the row when the record holds the whole array (all), evaluated again otherwise (every 2nd,
     * a custom list, none) */
    CHECK(r[2].result->kymo.ncol == 5 && r[2].result->kymo.nrow == 200);
    for (int i = 0; i < 5; ++i) check_values(&r[i].result->kymo, &r[0].result->series);
  }
  for (int i = 0; i < 5; ++i) mo_run_free(&r[i]);
}

/* A chain of n NM-low actuators as scene text (sources, tubes of the given
 * bore, an array). */
static char *chain_bore_json(int n, double bore, const char *simulate) {
  mo_strbuf b = {0};
  mo_sb_printf(&b, "{\"name\": \"chain-%d\", \"sources\": [{\"id\": \"supply\", \"waveform\": {\"shape\": \"trapezoid\", "
                   "\"low\": 0, \"high\": 320000, \"rise\": 1, \"hold\": 9, \"fall\": 4, \"rest\": 4}}],\n\"actuators\": [", n);
  for (int i = 1; i <= n; ++i) mo_sb_printf(&b, "%s{\"id\": \"a%d\", \"type\": \"NM-low\"}", i > 1 ? ", " : "", i);
  mo_sb_printf(&b, "],\n\"restrictors\": [");
  for (int i = 1; i <= n; ++i) {
    char from[32];
    snprintf(from, sizeof from, i == 1 ? "supply" : "a%d", i - 1);
    mo_sb_printf(&b, "%s{\"id\": \"t%d\", \"from\": \"%s\", \"to\": \"a%d\", \"law\": \"laminar\", \"diameter\": %g, "
                     "\"length\": 0.1}", i > 1 ? ", " : "", i, from, i, bore);
  }
  mo_sb_printf(&b, "],\n\"array\": {\"actuators\": [");
  for (int i = 1; i <= n; ++i) mo_sb_printf(&b, "%s\"a%d\"", i > 1 ? ", " : "", i);
  mo_sb_printf(&b, "]},\n\"simulate\": %s}\n", simulate);
  return b.s;
}

static char *chain_json(int n, const char *simulate) { return chain_bore_json(n, 8e-4, simulate); }

static int load_text(mo_run *r, const char *text, mo_error *err) {
  memset(r, 0, sizeof *r);
  mo_scene *sc = NULL;
  int st = mo_scene_parse(text, strlen(text), "chain.json", &sc, err);
  if (st == MO_OK) st = mo_run_load_scene(r, sc, NULL, err);
  r->own_scene = 1;
  if (!r->scene) r->scene = sc;
  return st;
}

static void record_auto(void) {
  mo_error err;
  mo_run small, big;
  char *a = chain_json(300, "{\"samples\": 2000}"), *b = chain_json(300, "{\"samples\": 4000}");
  CHECK_OK(load_text(&small, a, &err), err);
  CHECK_OK(load_text(&big, b, &err), err);
  if (small.model && big.model) {
    /* 1 + 1 + 3 x 300 + 300 + 300 = 1502 columns: 3.0e6 cells fit 2^22, 6.0e6 do not */
    CHECK(!small.model->record.reduced && small.model->record.nact == 300);
    CHECK(big.model->record.reduced && big.model->record.nact == 0 && big.model->record.nedge == 1);
    CHECK(small.model->set.keep == MO_KEEP_STREAM);
  }
  mo_run_free(&small);
  mo_run_free(&big);
  free(a);
  free(b);
}

/* ---- memory ------------------------------------------------------------------------ */

/* A 2000-actuator chain with 0.1 mm tubes: the actuators barely move, so a
 * cycle takes few steps and the test stays short; the tighter tolerance of
 * the second run takes several times the steps. */

static size_t run_bytes(const mo_run *r) { return mo_data_bytes(r->data) + (r->data->analyzer ? r->data->analyzer->bytes : 0); }

static void memory_bound(void) {
  enum { N = 2000 };
  mo_error err;
  mo_run r1, r2;
  char *a = chain_bore_json(N, 1e-4, "{\"max_cycles\": 1, \"samples\": 50, \"record\": \"sources\", \"rtol\": 1e-6}");
  char *b = chain_bore_json(N, 1e-4, "{\"max_cycles\": 1, \"samples\": 50, \"record\": \"sources\", \"rtol\": 1e-9}");
  int ok = load_text(&r1, a, &err) == MO_OK && mo_run_exec(&r1, &err) == MO_OK;
  ok = ok && load_text(&r2, b, &err) == MO_OK && mo_run_exec(&r2, &err) == MO_OK;
  if (!ok) fprintf(stderr, "%s\n", err.msg);
  CHECK(ok);
  if (ok) {
    size_t b1 = run_bytes(&r1), b2 = run_bytes(&r2);
    long s1 = r1.data->stats.steps, s2 = r2.data->stats.steps;
    /* per actuator: state and scratch (~20 doubles), accelerators, snap and
     * crossing room; 4 KB each is generous, the trace would need ~300 KB */
    size_t bound = (size_t)N * 4096 + (1u << 20);
    printf("chain of %d: %zu bytes after %ld steps, %zu after %ld steps (bound %zu)\n", N, b1, s1, b2, s2, bound);
    CHECK(b1 <= bound && b2 <= bound);
    CHECK(s2 > 2 * s1);
    CHECK(b2 == b1);
    double trace = (double)mo_trace_samples_bound(r1.model, 1.0) * N * sizeof(double);
    CHECK(trace > 40.0 * (double)b1);
  }
  mo_run_free(&r1);
  mo_run_free(&r2);
  free(a);
  free(b);
}

/* ---- the analysis thread ------------------------------------------------------------ */

static int run_text(mo_run *r, const char *text, int thread, mo_error *err) {
  int st = load_text(r, text, err);
  if (st != MO_OK) return st;
  mo_data_set_analysis_thread(r->data, thread);
  return mo_run_exec(r, err);
}

static void compare_carpets(const mo_metrics *x, const mo_metrics *y) {
  CHECK(x->has_carpet && y->has_carpet);
  if (!x->has_carpet || !y->has_carpet) return;
  int n = x->carpet.rows * x->carpet.cols, bad = 0;
  for (int i = 0; i < n; ++i)
    bad += !same_bits(x->carpet.t_rise[i], y->carpet.t_rise[i]) + !same_bits(x->carpet.area[i], y->carpet.area[i]);
  CHECK(bad == 0);
}

static void thread_same_as_inline(const char *text, int carpet, int keep) {
  mo_error err;
  mo_run a, b;
  int sa = run_text(&a, text, 0, &err);
  if (sa != MO_OK) fprintf(stderr, "%s\n", err.msg);
  int sb = run_text(&b, text, 1, &err);
  if (sb != MO_OK) fprintf(stderr, "%s\n", err.msg);
  CHECK(sa == MO_OK && sb == MO_OK);
  if (sa == MO_OK && sb == MO_OK) {
    int stream = keep == MO_KEEP_STREAM;
    CHECK(a.model->set.keep == keep && a.model->nact >= MO_PIPE_MIN_ACTUATORS);
    compare_bits(&a, &b);
    CHECK(a.data->stats.replays == stream && b.data->stats.replays == stream);
    CHECK(a.data->stats.threaded_passes == 0 && b.data->stats.threaded_passes == (stream ? 2 : 1));
    if (carpet) compare_carpets(a.metrics, b.metrics);
  }
  mo_run_free(&a);
  mo_run_free(&b);
}

/* Raise the flag after `ms` milliseconds. */
typedef struct raiser {
  mo_interrupt *flag;
  int ms;
} raiser;

static void *raise_later(void *arg) {
  const raiser *r = arg;
  struct timespec ts = {r->ms / 1000, (long)(r->ms % 1000) * 1000000L};
  nanosleep(&ts, NULL);
  mo_interrupt_raise(r->flag);
  return NULL;
}

static void interrupted_anywhere(const char *text) {
  int stopped = 0, finished = 0;
  for (int ms = 0; ms <= 200; ms += 25) {
    mo_error err;
    mo_run r;
    if (load_text(&r, text, &err) != MO_OK) {
      CHECK(0);
      return;
    }
    mo_interrupt flag = {0};
    mo_hooks h = mo_default_hooks();
    h.interrupt = &flag;
    mo_data_set_hooks(r.data, &h);
    mo_data_set_analysis_thread(r.data, 1);
    raiser rs = {&flag, ms};
    pthread_t th;
    CHECK(pthread_create(&th, NULL, raise_later, &rs) == 0);
    int st = mo_run_exec(&r, &err);
    pthread_join(th, NULL);
    CHECK(st == MO_OK || st == MO_EINTERRUPTED);
    stopped += st == MO_EINTERRUPTED;
    finished += st == MO_OK;
    mo_run_free(&r);
  }
  printf("interrupted runs: %d stopped, %d finished\n", stopped, finished);
  CHECK(stopped > 0);
}

static void analysis_thread(void) {
  const char *stream = "{\"analysis\": \"stream\", \"max_cycles\": 2, \"samples\": 200}";
  const char *whole = "{\"analysis\": \"stream\", \"max_cycles\": 2, \"samples\": 200, \"split\": false}";
  char *chain = chain_json(48, stream);
  thread_same_as_inline(chain, 0, MO_KEEP_STREAM);
  free(chain);
  chain = chain_json(48, "{\"analysis\": \"trace\", \"max_cycles\": 2, \"samples\": 200}");
  thread_same_as_inline(chain, 0, MO_KEEP_TRACE);
  free(chain);
  mo_strbuf b = {0};
  mo_sb_printf(&b, "{\"name\": \"carpet\", \"sources\": [{\"id\": \"supply\", \"waveform\": {\"shape\": \"trapezoid\", "
                   "\"low\": 0, \"high\": 320000, \"rise\": 1, \"hold\": 9, \"fall\": 4, \"rest\": 4}}],\n"
                   "\"patterns\": [{\"pattern\": \"carpet\", \"id\": \"cp\", \"from\": \"supply\", \"rows\": 4, \"cols\": 5, "
                   "\"base\": {\"type\": \"NM-low\"}, \"tip\": {\"type\": \"NM-low\"}, "
                   "\"feed\": {\"law\": \"laminar\", \"diameter\": 0.0008, \"length\": 0.1}, "
                   "\"row_tube\": {\"law\": \"laminar\", \"diameter\": 0.0008, \"length\": 0.1}, "
                   "\"needle\": {\"law\": \"laminar\", \"diameter\": 0.00017, \"length\": 0.01}, "
                   "\"bore_ratio\": 0.9, \"row_delay\": 0.3}],\n\"simulate\": %s}\n", whole);
  thread_same_as_inline(b.s, 1, MO_KEEP_STREAM); /* whole: the rows apart are run/parts.h's, tests/test_parts.c */
  interrupted_anywhere(b.s);
  mo_sb_free(&b);
}

int main(void) {
  TEST_INIT();
  analysis_thread();
  exactness_and_resolution(problem("fig3-config4"));
  exactness_and_resolution(problem("fig4-metachrony"));
  exactness_and_resolution(data("rc-plateau"));
  exactness_and_resolution(data("rc-square"));
  square_wave_at_start();
  crossings_at_jumps();
  exactness_and_resolution(data("config4-darcy"));
  record_modes();
  record_auto();
  memory_bound();
  TEST_MAIN_END();
}
