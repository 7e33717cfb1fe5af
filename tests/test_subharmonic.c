/*
 * test_subharmonic.c: subharmonic responses (engine/periodic.h) and runs
 * over their true period (engine/trueperiod.h).
 *
 * 1. Detection on synthetic cycle-start sequences (two actuators of unit
 *    volume range, periodic_tol 1e-6): a state alternating between two
 *    values is order 2, one cycling through three is order 3, the smallest
 *    order wins (a 2-orbit is not reported as 4), and nothing is reported
 *    for a state converging to a T-periodic one (one-period residual below
 *    MO_SUBHARMONIC_GAP x tol), for a drift that repeats at no period, or
 *    before enough cycles are stored.
 * 2. Analysis over k periods: issue-config4.json simulated over 2 periods
 *    of its drive (sim.period_multiple = 2) is the same periodic state
 *    traced twice, so its swept area is twice the one-period area (within
 *    2e-4 relative: both analyses meet analysis_tol 1e-4), its net flow
 *    speed (0.5 A / (k T h)) is the same, the period is 2 T, summary.json
 *    reports "subharmonic": 2 and the drive period, and the run warns
 *    [subharmonic] that the metrics are over the true period.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "engine/periodic.h"
#include "report/summary.h"
#include "run/run.h"
#include "testutil.h"

#define NA 2

/* Feed cycle starts x[0..n] (the last is the end of cycle n - 1) and return the order seen at the end. */
static int order_of(const double (*x)[NA], int n) {
  mo_actuator act[NA];
  memset(act, 0, sizeof act);
  for (int i = 0; i < NA; ++i) act[i].vscale = 1.0;
  mo_model m;
  memset(&m, 0, sizeof m);
  m.nact = NA;
  m.act = act;
  m.set.periodic_tol = 1e-6;
  double hist[MO_SUBHARMONIC_MAX * NA], rk;
  int k = 0;
  for (int c = 0; c < n; ++c) {
    memcpy(hist + (c % MO_SUBHARMONIC_MAX) * NA, x[c], sizeof x[c]);
    double res = fmax(fabs(x[c + 1][0] - x[c][0]), fabs(x[c + 1][1] - x[c][1]));
    k = mo_subharmonic_order(&m, hist, c + 1, x[c + 1], res, &rk);
  }
  return k;
}

static void detection(void) {
  double x[20][NA];
  for (int c = 0; c < 20; ++c) { /* period 2 */
    x[c][0] = c % 2 ? 0.3 : 0.1;
    x[c][1] = c % 2 ? 0.2 : 0.25;
  }
  CHECK(order_of((const double(*)[NA])x, 12) == 2);
  CHECK(order_of((const double(*)[NA])x, 1) == 0); /* one cycle stored: nothing to compare */
  for (int c = 0; c < 20; ++c) { /* period 3 */
    x[c][0] = 0.1 * (c % 3);
    x[c][1] = 0.05;
  }
  CHECK(order_of((const double(*)[NA])x, 12) == 3);
  for (int c = 0; c < 20; ++c) { /* converging to a T-periodic state: residual 1e-5 ... */
    x[c][0] = 0.2 + 1e-4 * pow(0.5, c);
    x[c][1] = 0.1;
  }
  CHECK(order_of((const double(*)[NA])x, 12) == 0);
  for (int c = 0; c < 20; ++c) { /* a drift that repeats at no period */
    x[c][0] = 0.01 * c;
    x[c][1] = 0.1;
  }
  CHECK(order_of((const double(*)[NA])x, 12) == 0);
}

static char path[4096];

static int run_over(int k, mo_run *r, mo_metrics **mt) {
  mo_error err;
  snprintf(path, sizeof path, "%s/tests/data/issue-config4.json", getenv("MORPHO_SOURCE"));
  memset(r, 0, sizeof *r);
  *mt = NULL;
  int st = mo_run_load(r, path, NULL, &err);
  if (st == MO_OK && k > 1) {
    mo_model_free(r->model);
    mo_data_free(r->data);
    r->model = NULL;
    r->data = NULL;
    r->spec->sim.period_multiple = k;
    st = mo_model_build(r->spec, MO_LEVEL_SCENE, &r->model, &err);
    if (st == MO_OK) st = mo_data_make(r->model, &r->data, &err);
  }
  if (st == MO_OK) st = mo_simulate(r->model, r->data, &err);
  if (st == MO_OK) st = mo_metrics_compute(r->model, r->data, mt, &err);
  if (st != MO_OK) fprintf(stderr, "issue-config4 over %d periods: %s\n", k, err.msg);
  return st;
}

static void over_two_periods(void) {
  mo_run r1, r2;
  mo_metrics *m1 = NULL, *m2 = NULL;
  int ok = run_over(1, &r1, &m1) == MO_OK && run_over(2, &r2, &m2) == MO_OK;
  CHECK(ok);
  if (ok) {
    printf("one period: area %.6g mm^2, flow %.6g mm/min; two periods: area %.6g mm^2, flow %.6g mm/min\n", m1->area * 1e6,
           m1->flow_speed * 6e4, m2->area * 1e6, m2->flow_speed * 6e4);
    CHECK(r1.data->stats.converged && r2.data->stats.converged);
    CHECK_CLOSE(r2.model->period, 2.0 * r1.model->period, 1e-15, 0.0);
    CHECK_CLOSE(r2.model->drive_period, r1.model->period, 1e-15, 0.0);
    CHECK_CLOSE(m2->area, 2.0 * m1->area, 2e-4, 0.0);
    CHECK_CLOSE(m2->flow_speed, m1->flow_speed, 2e-4, 0.0);
    CHECK(mo_warnings_count(&m2->warn, MO_CHECK_SUBHARMONIC) == 1);
    CHECK(mo_warnings_count(&m1->warn, MO_CHECK_SUBHARMONIC) == 0);
    json_t *sum = mo_summary_json(r2.model, r2.data, m2);
    CHECK(sum && json_integer_value(json_object_get(sum, "subharmonic")) == 2);
    CHECK(sum && fabs(json_real_value(json_object_get(sum, "drive_period_s")) - r1.model->period) < 1e-12);
    json_decref(sum);
  }
  mo_metrics_free(m1);
  mo_metrics_free(m2);
  mo_run_free(&r1);
  mo_run_free(&r2);
}

int main(void) {
  detection();
  over_two_periods();
  TEST_MAIN_END();
}
