/* fidelity.c: the model-fidelity ladder (see lab/fidelity.h). */
#include "lab/fidelity.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis.h"
#include "cli/args.h"
#include "base/fsutil.h"
#include "analysis/metric.h"
#include "engine/model.h"
#include "report/output.h"
#include "run/run.h"
#include "engine/sim.h"
#include "base/strbuf.h"

static void headline(const mo_model *m, const mo_data *d, const mo_metrics *mt, mo_level_result *L) {
  L->nmetric = 0;
  const char *names[8];
  int n = 0;
  if (mt->has_cilium) names[n++] = "swept_area_m2";
  if (mt->has_array) {
    names[n++] = "phase_inflation_rad";
    names[n++] = "phase_deflation_rad";
    names[n++] = "stroke_ratio";
  }
  for (int i = 0; i < n; ++i) {
    mo_metric_ref r;
    mo_metric_parse(names[i], &r);
    snprintf(L->metric_name[L->nmetric], sizeof L->metric_name[0], "%s", names[i]);
    L->metric[L->nmetric++] = mo_metric_value(&r, m, d, mt);
  }
  if (n == 0) {
    for (int a = 0; a < m->nact && L->nmetric < MO_FID_METRICS; ++a) {
      snprintf(L->metric_name[L->nmetric], sizeof L->metric_name[0], "stroke_volume_%s", m->act[a].id);
      L->metric[L->nmetric++] = mt->act[a].stroke_volume;
    }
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
  for (int lv = 0; lv < 4; ++lv) {
    mo_level_result *L = &out->lv[lv];
    L->level = lv;
    mo_model *m = NULL;
    mo_data *d = NULL;
    mo_metrics *mt = NULL;
    mo_error e2;
    int st = mo_model_compile_level(spec, lv, &m, &e2);
    if (st == MO_OK) st = mo_data_make(m, &d, &e2);
    if (st == MO_OK) st = mo_simulate(m, d, &e2);
    if (st == MO_OK) st = mo_analyze(m, d, &mt, &e2);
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

static const char *level_names[4] = {"0 quasi-static", "1 incompressible, scene laws", "2 regime-aware restrictors",
                                     "3 compressible gas"};

static const char *fidelity_help =
    "usage: morpho fidelity SCENE.json [options]\n"
    "\n"
    "Run the model-fidelity ladder (levels 0-3, see the README) on a scene and\n"
    "report, per level, the headline metrics, their change from the level\n"
    "below, the cost and each restrictor's largest Reynolds number; then the\n"
    "cheapest level that agrees with every more detailed one within --tol.\n"
    "\n"
    "options:\n"
    "  --tol X      relative tolerance of the choice (default: the scene's\n"
    "               simulate.model_tol, else 0.01)\n"
    "  --out DIR    write fidelity.json there (default results/<scene name>/)\n"
    "  --help       this text\n";

int mo_cmd_fidelity(int argc, char **argv) {
  mo_args A;
  mo_args_init(&A, "fidelity", argc, argv);
  const char *scene = NULL, *out = NULL;
  double tol = 0.0;
  mo_error err;
  int st = MO_OK;
  while (st == MO_OK && mo_args_more(&A)) {
    if (mo_args_is(&A, "--help")) {
      fputs(fidelity_help, stdout);
      return 0;
    } else if (mo_args_is(&A, "--tol")) {
      st = mo_args_double(&A, 1, &tol, &err);
    } else if (mo_args_is(&A, "--out")) {
      st = mo_args_string(&A, &out, &err);
    } else {
      st = mo_args_positional(&A, &scene, &err);
    }
  }
  if (st == MO_OK && !scene) st = mo_args_missing(&A, "SCENE.json", &err);
  if (st != MO_OK) {
    fprintf(stderr, "%s\n", err.msg);
    return 2;
  }
  mo_curve_cache *cache = mo_curve_cache_make();
  mo_spec *spec = NULL;
  mo_jsonloc *loc = NULL;
  st = cache ? mo_spec_load(scene, cache, &spec, &loc, &err) : mo_fail(&err, MO_ENOMEM, "out of memory");
  mo_fidelity F;
  if (st == MO_OK) st = mo_fidelity_run(spec, tol > 0.0 ? tol : spec->sim.auto_tol, &F, &err);
  if (st != MO_OK) {
    fprintf(stderr, "%s\n", err.msg);
    mo_spec_free(spec);
    mo_jsonloc_free(loc);
    mo_curve_cache_free(cache);
    return mo_status_is_input(st) ? 2 : 1;
  }
  printf("%s: model-fidelity ladder\n", spec->name);
  for (int lv = 0; lv < 4; ++lv) {
    const mo_level_result *L = &F.lv[lv];
    if (!L->ok) {
      printf("  level %-30s not available: %s\n", level_names[lv], L->msg);
      continue;
    }
    printf("  level %-30s %2d cycles, %7ld steps, %8.2f ms", level_names[lv], L->cycles, L->steps, L->wall_s * 1e3);
    if (lv > 0 && F.lv[lv - 1].ok) printf(", change from level %d: %.3g", lv - 1, mo_fidelity_diff(L, &F.lv[lv - 1]));
    printf("\n");
    for (int k = 0; k < L->nmetric; ++k) printf("      %-24s %.6g\n", L->metric_name[k], L->metric[k]);
    for (int e = 0; e < L->nedge; ++e) printf("      Re_max(%s) %.4g\n", L->edge_id[e], L->re_max[e]);
  }
  printf("  chosen: level %d (%s)\n", F.chosen, F.why);
  json_t *o = json_object();
  json_object_set_new(o, "scene", json_string(spec->name));
  json_object_set_new(o, "tolerance", json_real(F.tol));
  json_object_set_new(o, "chosen_level", json_integer(F.chosen));
  json_object_set_new(o, "reason", json_string(F.why));
  json_t *ls = json_array();
  for (int lv = 0; lv < 4; ++lv) {
    const mo_level_result *L = &F.lv[lv];
    json_t *j = json_object();
    json_object_set_new(j, "level", json_integer(lv));
    json_object_set_new(j, "name", json_string(level_names[lv] + 2));
    json_object_set_new(j, "ok", json_boolean(L->ok));
    if (!L->ok) {
      json_object_set_new(j, "reason", json_string(L->msg));
    } else {
      json_object_set_new(j, "cycles", json_integer(L->cycles));
      json_object_set_new(j, "steps", json_integer(L->steps));
      json_object_set_new(j, "wall_s", json_real(L->wall_s));
      json_t *mm = json_object();
      for (int k = 0; k < L->nmetric; ++k) json_object_set_new(mm, L->metric_name[k], mo_json_num(L->metric[k]));
      json_object_set_new(j, "metrics", mm);
      if (lv > 0 && F.lv[lv - 1].ok) json_object_set_new(j, "change_from_level_below", mo_json_num(mo_fidelity_diff(L, &F.lv[lv - 1])));
      json_t *re = json_object();
      for (int e = 0; e < L->nedge; ++e) json_object_set_new(re, L->edge_id[e], mo_json_num(L->re_max[e]));
      json_object_set_new(j, "reynolds_max", re);
    }
    json_array_append_new(ls, j);
  }
  json_object_set_new(o, "levels", ls);
  char dir[4096], path[4200];
  mo_args_out_dir(out, spec->name, dir, sizeof dir);
  st = mo_mkdirs(dir, &err);
  snprintf(path, sizeof path, "%s/fidelity.json", dir);
  if (st == MO_OK) st = mo_write_json(path, o, &err);
  json_decref(o);
  if (st == MO_OK) printf("  wrote %s\n", path);
  else fprintf(stderr, "morpho fidelity: %s\n", err.msg);
  mo_spec_free(spec);
  mo_jsonloc_free(loc);
  mo_curve_cache_free(cache);
  return st == MO_OK ? 0 : 1;
}
