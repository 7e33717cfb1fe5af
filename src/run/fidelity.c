/* run/fidelity.c: the model-fidelity ladder (see run/fidelity.h). */
#include "run/fidelity.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis.h"
#include "analysis/metric.h"
#include "engine/model.h"
#include "engine/sim.h"

static void headline(const mo_model *m, const mo_data *d, const mo_metrics *mt, mo_level_result *L) {
  int ids[4], n = 0;
  if (mt->has_cilium) ids[n++] = MO_METRIC_swept_area_m2;
  if (mt->has_array) {
    ids[n++] = MO_METRIC_phase_inflation_rad;
    ids[n++] = MO_METRIC_phase_deflation_rad;
    ids[n++] = MO_METRIC_stroke_ratio;
  }
  L->nmetric = 0;
  for (int i = 0; i < n; ++i) {
    snprintf(L->metric_name[L->nmetric], sizeof L->metric_name[0], "%s", mo_metric_name(ids[i]));
    L->metric[L->nmetric++] = mo_metric_get(ids[i], m, d, mt);
  }
  for (int a = 0; n == 0 && a < m->nact && L->nmetric < MO_FID_METRICS; ++a) {
    snprintf(L->metric_name[L->nmetric], sizeof L->metric_name[0], "stroke_volume_%s", m->act[a].id);
    L->metric[L->nmetric++] = mt->act[a].stroke_volume;
  }
}

double mo_fidelity_diff(const mo_level_result *a, const mo_level_result *b) {
  double worst = 0.0;
  for (int k = 0; k < a->nmetric && k < b->nmetric; ++k) {
    double x = a->metric[k], y = b->metric[k];
    if (!isfinite(x) || !isfinite(y)) {
      if (isfinite(x) != isfinite(y)) return INFINITY;
      continue;
    }
    double den = fmax(fabs(x), fabs(y));
    double r = den > 0.0 ? fabs(x - y) / den : 0.0;
    if (r > worst) worst = r;
  }
  return worst;
}

int mo_fidelity_run(const mo_spec *spec, double tol, mo_fidelity *out, mo_error *err) {
  memset(out, 0, sizeof *out);
  out->tol = tol;
  for (int lv = 0; lv < MO_LEVEL_COUNT; ++lv) {
    mo_level_result *L = &out->lv[lv];
    L->level = lv;
    mo_model *m = NULL;
    mo_data *d = NULL;
    mo_metrics *mt = NULL;
    mo_error e2;
    int st = mo_model_build(spec, lv, &m, &e2);
    if (st == MO_OK) st = mo_data_make(m, &d, &e2);
    if (st == MO_OK) st = mo_simulate(m, d, &e2);
    if (st == MO_OK) st = mo_metrics_compute(m, d, &mt, &e2);
    if (st == MO_ENOMEM) {
      mo_metrics_free(mt);
      mo_data_free(d);
      mo_model_free(m);
      return mo_fail(err, st, "%s", e2.msg);
    }
    if (st == MO_OK) {
      L->ok = 1;
      L->wall_s = d->stats.wall_s;
      L->steps = d->stats.steps;
      L->cycles = d->stats.cycles;
      headline(m, d, mt, L);
      L->nedge = m->nedge < 32 ? m->nedge : 32;
      for (int e = 0; e < L->nedge; ++e) {
        snprintf(L->edge_id[e], sizeof L->edge_id[0], "%s", m->edge[e].id);
        L->re_max[e] = mt->re_max[e];
      }
    } else {
      snprintf(L->msg, sizeof L->msg, "%s", e2.msg);
    }
    mo_metrics_free(mt);
    mo_data_free(d);
    mo_model_free(m);
  }
  /* the cheapest level that agrees with every more detailed one */
  out->chosen = 3;
  double d23 = out->lv[2].ok && out->lv[3].ok ? mo_fidelity_diff(&out->lv[2], &out->lv[3]) : NAN;
  snprintf(out->why, sizeof out->why,
           "level 3, the most detailed: every cheaper level differs from a more detailed one by more than %.3g "
           "(level 2 from level 3 by %.3g)",
           tol, d23);
  for (int lv = 0; lv < 3; ++lv) {
    if (!out->lv[lv].ok) continue;
    double worst = -1.0;
    int worst_k = -1, ok = 1;
    for (int k = lv + 1; k < 4; ++k) {
      if (!out->lv[k].ok) continue;
      double dd = mo_fidelity_diff(&out->lv[lv], &out->lv[k]);
      if (dd > worst) {
        worst = dd;
        worst_k = k;
      }
      if (!(dd <= tol)) ok = 0;
    }
    if (ok) {
      out->chosen = lv;
      if (worst_k >= 0)
        snprintf(out->why, sizeof out->why,
                 "level %d is the cheapest whose headline metrics agree with every more detailed level within %.3g "
                 "(largest difference %.3g, from level %d)",
                 lv, tol, worst, worst_k);
      else
        snprintf(out->why, sizeof out->why, "level %d: no more detailed level could be built", lv);
      break;
    }
  }
  return MO_OK;
}

static const char *const level_names[MO_LEVEL_COUNT] = {
#define MO_LEVEL_NAME(level, name, adds) name,
    MO_FIDELITY_LEVELS(MO_LEVEL_NAME)
#undef MO_LEVEL_NAME
};

const char *mo_fidelity_level_name(int level) { return level >= 0 && level < MO_LEVEL_COUNT ? level_names[level] : "?"; }
