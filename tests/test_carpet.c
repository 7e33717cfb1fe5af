/*
 * test_carpet.c: the carpet's wave and phase map (analysis/carpet.h).
 *
 * A 3 x 4 carpet of configuration-4 cilia (the shipped carpet-16x16.json's
 * pattern, smaller), kept trace:
 *  - each cilium's swept area agrees with the shoelace of its tip path over
 *    every sample of the trace, computed here directly, within 2e-6
 *    relative: the analysis puts a vertex only where the tip may have moved
 *    MO_CARPET_VERTEX_DX (1e-4) of the cilium's length (analysis/stream.h),
 *    and the chords' area error is O(DX^2): measured 2.1e-7 here (2.4e-5 at
 *    DX 1e-3, where this fails) and 2e-6 on a 4 x 16 carpet, whose narrow
 *    row tubes bend the paths more sharply; the analysis takes fewer than
 *    half the vertices;
 *  - each phase is 2 pi ((t_rise - t_rise of cilium (1, 1)) / T mod 1) of
 *    the bases' own mid-stroke rises, and the row and across delays are the
 *    means of the neighbours' wrapped delays, recomputed here;
 *  - analytic: the rows are the same network fed by sources delayed by
 *    row_delay = 0.3 s, so in the periodic state every base of row r + 1
 *    rises exactly 0.3 s after the one of row r: the across delay equals
 *    0.3 s to the integrator's accuracy (1e-6 T);
 *  - analytic, without a run: on a 2 x 2 grid whose rise times wrap around
 *    the period (T = 2 s; t_rise 1.5, 1.9 / 0.3, 0.7 s, so two bases rise
 *    before base (0, 0) within the cycle) the phases are 2 pi x 0, 0.2,
 *    0.4, 0.6, each in [0, 2 pi), the row delay 0.4 s and the across delay
 *    0.8 s (-1.2 s wrapped into (-T/2, T/2]); the run above has no such
 *    wrap (its bases rise in order after base (0, 0)).  Round-off only:
 *    within 1e-12;
 *  - the carpet metrics are in the registry and NaN without a carpet.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/metric.h"
#include "analysis/stream.h"
#include "physics/kinematics.h"
#include "run/run.h"
#include "testutil.h"

static const char *problem(const char *name) { return test_source("problems/%s.json", name); }

static int run_small_carpet(mo_run *r) {
  mo_error err;
  memset(r, 0, sizeof *r);
  mo_scene *sc = NULL;
  int st = mo_scene_load(problem("carpet-16x16"), &sc, &err);
  if (st == MO_OK) st = mo_scene_set(sc, "patterns[0].rows", "3", &err);
  if (st == MO_OK) st = mo_scene_set(sc, "patterns[0].cols", "4", &err);
  if (st == MO_OK) st = mo_scene_set(sc, "simulate.analysis", "\"trace\"", &err);
  if (st == MO_OK) st = mo_run_load_scene(r, sc, NULL, &err);
  r->own_scene = 1;
  if (!r->scene) r->scene = sc;
  if (st == MO_OK) st = mo_run_exec(r, &err);
  if (st != MO_OK) fprintf(stderr, "carpet: %s\n", err.msg);
  return st;
}

/* The areas' tolerance against every sample's polygon (see the header). */
#define AREA_TOL 2e-6

static void areas_against_the_trace(const mo_run *r) {
  const mo_model *m = r->model;
  mo_data *d = r->data;
  const mo_trace *tr = &d->trace;
  int ncil = m->carpet.rows * m->carpet.cols;
  double *x = malloc((size_t)tr->n * sizeof *x), *y = malloc((size_t)tr->n * sizeof *y);
  int bad = 0;
  double worst = 0.0;
  long vertices = 0;
  for (int i = 0; x && y && i < ncil; ++i) {
    for (int k = 0; k < tr->n; ++k) {
      double kap[2] = {mo_trace_kappa(m, d, k, m->carpet.base[i]), mo_trace_kappa(m, d, k, m->carpet.tip[i])};
      mo_chain_tip(2, kap, m->carpet.seg_length, m->carpet.gap, &x[k], &y[k]);
    }
    double all = fabs(mo_shoelace(tr->n, x, y, 1)), rel = fabs(r->metrics->carpet.area[i] - all) / all;
    if (rel > worst) worst = rel;
    bad += !(rel <= AREA_TOL);
    vertices += d->analyzer->ctip[i].n;
  }
  printf("carpet areas against every sample's polygon: worst %.2g relative (tolerance %.0e); %ld vertices of %ld samples\n",
         worst, AREA_TOL, vertices, (long)tr->n * ncil);
  CHECK(bad == 0);
  CHECK(vertices < (long)tr->n * ncil / 2);
  free(x);
  free(y);
}

static void phases_and_delays(const mo_run *r) {
  const mo_model *m = r->model;
  const mo_carpet_metrics *k = &r->metrics->carpet;
  double T = m->period, t0 = r->metrics->act[m->carpet.base[0]].t_rise;
  int bad = 0;
  double srow = 0.0, sacross = 0.0;
  int nrow = 0, nacross = 0;
  for (int rr = 0; rr < k->rows; ++rr)
    for (int c = 0; c < k->cols; ++c) {
      int i = rr * k->cols + c;
      double t = r->metrics->act[m->carpet.base[i]].t_rise;
      double ph = fmod((t - t0) / T, 1.0);
      if (ph < 0.0) ph += 1.0;
      bad += fabs(k->phase[i] - 2.0 * M_PI * ph) > 1e-12;
      if (c + 1 < k->cols) {
        srow += mo_wrap_delay(r->metrics->act[m->carpet.base[i + 1]].t_rise - t, T);
        nrow++;
      }
      if (rr + 1 < k->rows) {
        sacross += mo_wrap_delay(r->metrics->act[m->carpet.base[i + k->cols]].t_rise - t, T);
        nacross++;
      }
    }
  CHECK(bad == 0 && k->nflat == 0);
  CHECK_CLOSE(k->row_delay, srow / nrow, 1e-12, 0.0);
  CHECK_CLOSE(k->across_delay, sacross / nacross, 1e-12, 0.0);
  CHECK_CLOSE(k->row_phase, 2.0 * M_PI * k->row_delay / T, 1e-12, 0.0);
  CHECK_CLOSE(k->row_speed, m->carpet.spacing / k->row_delay, 1e-12, 0.0);
  /* analytic: the rows differ only by their sources' delay */
  printf("carpet 3 x 4: row delay %.6g s, across delay %.9g s (row_delay 0.3 s)\n", k->row_delay, k->across_delay);
  CHECK_CLOSE(k->across_delay, 0.3, 0.0, 1e-6 * T);
  CHECK(k->row_delay > 0.0);
}

/* The wrap of the phases and delays, on rise times set by hand (see the header). */
static void phases_wrap_analytic(void) {
  mo_model m;
  memset(&m, 0, sizeof m);
  m.period = 2.0;
  m.carpet.rows = 2;
  m.carpet.cols = 2;
  m.carpet.spacing = 0.01;
  mo_carpet_metrics c;
  mo_tip_acc tips[4];
  for (int i = 0; i < 4; ++i) mo_tip_reset(&tips[i]);
  if (mo_carpet_metrics_make(&m, &c) != MO_OK) {
    CHECK(0);
    return;
  }
  const double t_rise[4] = {1.5, 1.9, 0.3, 0.7}, phase[4] = {0.0, 0.2, 0.4, 0.6};
  memcpy(c.t_rise, t_rise, sizeof t_rise);
  mo_carpet_finish(&m, tips, &c);
  for (int i = 0; i < 4; ++i) {
    CHECK_CLOSE(c.phase[i], 2.0 * M_PI * phase[i], 0.0, 1e-12);
    CHECK(c.phase[i] >= 0.0 && c.phase[i] < 2.0 * M_PI);
  }
  CHECK_CLOSE(c.row_delay, 0.4, 0.0, 1e-12);
  CHECK_CLOSE(c.across_delay, 0.8, 0.0, 1e-12);
  CHECK_CLOSE(c.row_phase, 2.0 * M_PI * 0.4 / 2.0, 0.0, 1e-12);
  CHECK_CLOSE(c.row_speed, 0.01 / 0.4, 1e-12, 0.0);
  CHECK(c.nflat == 0 && c.area_mean == 0.0);
  mo_carpet_metrics_free(&c);
}

static void registry(const mo_run *r) {
  mo_metric_ref ref;
  CHECK(mo_metric_parse("carpet_row_delay_s", &ref) == 0);
  CHECK_CLOSE(mo_metric_value(&ref, r->model, r->data, r->metrics), r->metrics->carpet.row_delay, 0.0, 0.0);
  mo_run plain;
  mo_error err;
  memset(&plain, 0, sizeof plain);
  if (mo_run_load(&plain, problem("fig4-metachrony"), NULL, &err) == MO_OK && mo_run_exec(&plain, &err) == MO_OK)
    CHECK(isnan(mo_metric_value(&ref, plain.model, plain.data, plain.metrics)));
  else
    CHECK(0);
  mo_run_free(&plain);
}

int main(void) {
  TEST_INIT();
  phases_wrap_analytic();
  mo_run r;
  if (run_small_carpet(&r) == MO_OK) {
    CHECK(r.metrics->has_carpet && r.metrics->carpet.rows == 3 && r.metrics->carpet.cols == 4);
    CHECK(r.model->set.keep == MO_KEEP_TRACE && r.data->stats.converged);
    areas_against_the_trace(&r);
    phases_and_delays(&r);
    registry(&r);
  } else {
    CHECK(0);
  }
  mo_run_free(&r);
  TEST_MAIN_END();
}
