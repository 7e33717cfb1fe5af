/*
 * cli/bench/fidelity.c: `morpho bench fidelity`, the cost of "model":
 * "auto" against simulating the level it chooses.
 *
 * For each scene of MO_FID_COST_SCENES: the full ladder once (its choice is
 * the reference), the indicator choice once (indicators, levels run), then
 * --runs pairs of whole runs (mo_run_exec: simulate, analyse, result) in
 * turn, auto and the ladder's level at the scene's settings, the order
 * alternating so that drift in the machine's speed falls on both.  The
 * ratio is the median over pairs of auto / fixed.  The goal (issue 10,
 * item 4): the same level as the ladder at no more than 1.5x the cost.
 * The 64-actuator chain, the 1000-actuator chain, the 1023-actuator tree and
 * the 16 x 16 carpet are left out: their ladder alone takes minutes (level 3
 * of chain-64 alone about 100 s on this machine).
 * `morpho reproduce` writes the same table into FIDELITY.md.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "base/clock.h"
#include "base/fsutil.h"
#include "cli/bench/bench.h"
#include "load/scene.h"
#include "run/fidelity.h"
#include "run/run.h"

const char *const mo_fid_cost_scenes[] = {
#define MO_FID_COST_NAME(name) #name,
    MO_FID_COST_SCENES(MO_FID_COST_NAME)
#undef MO_FID_COST_NAME
};
const int mo_fid_cost_scene_count = (int)(sizeof mo_fid_cost_scenes / sizeof mo_fid_cost_scenes[0]);

/* One whole run of the loaded scene at level (-1: auto); its wall time and level. */
static int timed_exec(mo_scene *sc, int level, double *wall, int *chosen, mo_error *err) {
  mo_run r;
  mo_run_opts o = mo_run_opts_default();
  o.level = level;
  int st = mo_run_load_scene(&r, sc, &o, err);
  double t0 = mo_now_s();
  if (st == MO_OK) st = mo_run_exec(&r, err);
  *wall = mo_now_s() - t0;
  if (st == MO_OK) *chosen = mo_model_level(r.model);
  mo_run_free(&r);
  return st;
}

static int timed_pairs(mo_scene *sc, mo_fid_cost *c, mo_error *err) {
  double ta[64], tf[64], q[64];
  int n = c->runs < 64 ? c->runs : 64, st = MO_OK, lv = -1;
  for (int i = 0; st == MO_OK && i < n; ++i) {
    int auto_first = i % 2 == 0;
    for (int k = 0; st == MO_OK && k < 2; ++k) {
      int is_auto = (k == 0) == auto_first;
      st = timed_exec(sc, is_auto ? -1 : c->ladder, is_auto ? &ta[i] : &tf[i], &lv, err);
      if (st == MO_OK && is_auto) c->auto_level = lv;
    }
    q[i] = ta[i] / tf[i];
  }
  if (st != MO_OK) return st;
  c->t_auto = mo_median(ta, n);
  c->t_fixed = mo_median(tf, n);
  c->ratio = mo_median(q, n);
  return MO_OK;
}

int mo_fid_cost_measure(const char *problems, const char *scene, int runs, mo_fid_cost *c, mo_error *err) {
  memset(c, 0, sizeof *c);
  snprintf(c->scene, sizeof c->scene, "%s", scene);
  c->runs = runs;
  char path[4096];
  snprintf(path, sizeof path, "%s/%s.json", problems, scene);
  mo_scene *sc = NULL;
  mo_spec *spec = NULL;
  int st = mo_scene_load(path, &sc, err);
  if (st == MO_OK) st = mo_scene_spec(sc, &spec, err);
  mo_fidelity F;
  if (st == MO_OK) st = mo_fidelity_run(spec, spec->sim.auto_tol, &F, err);
  if (st == MO_OK) {
    c->ladder = F.chosen;
    for (int lv = 0; lv < MO_LEVEL_COUNT; ++lv) c->ladder_wall_s += F.lv[lv].ok ? F.lv[lv].wall_s : 0.0;
    st = mo_fidelity_auto(spec, NULL, spec->sim.auto_tol, NULL, &c->a, NULL, err);
  }
  if (st == MO_OK) st = timed_pairs(sc, c, err);
  mo_scene_free(sc);
  return st;
}

void mo_fid_cost_table(const mo_fid_cost *c, int n, mo_strbuf *md) {
  mo_sb_printf(md, "| scene | ladder's level | auto's level | indicators fired | levels auto ran (s: screening, f: full) | "
                   "auto | the level alone | auto / level (median of pairs) |\n|---|---|---|---|---|---|---|---|\n");
  for (int i = 0; i < n; ++i) {
    const mo_fid_cost *x = &c[i];
    mo_sb_printf(md, "| %s | %d | %d%s | ", x->scene, x->ladder, x->auto_level, x->auto_level == x->ladder ? "" : " (differs)");
    int any = 0;
    for (int k = 0; k < 3; ++k)
      if (x->a.fires[k]) mo_sb_printf(md, "%s%s %.2g", any++ ? ", " : "", mo_fid_indicator_name(k), x->a.predicted[k]);
    if (!any) mo_sb_printf(md, x->a.ndyn ? "none" : "none (no dynamic actuator)");
    mo_sb_printf(md, " | ");
    for (int lv = 0; lv < MO_LEVEL_COUNT; ++lv)
      if (x->a.accuracy[lv]) mo_sb_printf(md, "%d%s ", lv, x->a.accuracy[lv] == 2 ? "f" : "s");
    mo_sb_printf(md, "| %.2f ms | %.2f ms | %.2f |\n", x->t_auto * 1e3, x->t_fixed * 1e3, x->ratio);
  }
}

int mo_bench_fidelity(bench_ctx *B, mo_error *err) {
  mo_fid_cost c[MO_FID_COST_MAX];
  mo_strbuf csv = {0};
  mo_sb_printf(&csv, "scene,ladder_level,auto_level,auto_s,level_s,ratio,runs\n");
  int n = 0, st = MO_OK;
  for (int i = 0; st == MO_OK && i < mo_fid_cost_scene_count && n < MO_FID_COST_MAX; ++i) {
    st = mo_fid_cost_measure(B->problems, mo_fid_cost_scenes[i], B->runs, &c[n], err);
    if (st != MO_OK) break;
    printf("%-32s ladder %d, auto %d: auto %.2f ms, the level %.2f ms, ratio %.2f\n", c[n].scene, c[n].ladder,
           c[n].auto_level, c[n].t_auto * 1e3, c[n].t_fixed * 1e3, c[n].ratio);
    fflush(stdout);
    mo_sb_printf(&csv, "%s,%d,%d,%.6g,%.6g,%.4g,%d\n", c[n].scene, c[n].ladder, c[n].auto_level, c[n].t_auto, c[n].t_fixed,
                 c[n].ratio, c[n].runs);
    n++;
  }
  if (st == MO_OK) {
    mo_sb_printf(&B->md, "## model \"auto\" against the level it chooses\n\nWhole runs (simulate, analyse, result), %d pairs "
                         "in turn per scene.\n\n", B->runs);
    mo_fid_cost_table(c, n, &B->md);
    mo_sb_printf(&B->md, "\n");
    char path[4096];
    snprintf(path, sizeof path, "%s/fidelity.csv", B->out);
    st = mo_write_file(path, mo_sb_str(&csv), csv.n, err);
  }
  mo_sb_free(&csv);
  return st;
}
