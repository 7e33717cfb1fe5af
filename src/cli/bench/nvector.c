/*
 * cli/bench/nvector.c: `morpho bench nvector`, the solver time with
 * morpho's vector operations against SUNDIALS' serial ones
 * (engine/steppers/nvector.h; Debian's SUNDIALS is built without
 * optimisation).
 *
 * Each scene is loaded twice, once per vector (mo_data.nvector).  After one
 * warm-up simulation each (which makes the steppers), the two are simulated
 * in turn --runs times, the order alternating (morpho first, then stock
 * first, ...), so that drift in the machine's speed falls on both.  Reported
 * for mo_simulate with each vector: the median CPU time of the thread (less
 * disturbed than wall time when other work shares the cores) and the median
 * wall time, and for each the speed-up as the median over the pairs of
 * stock / morpho of adjacent runs.  The two must take the same steps to the
 * same final state (the vectors give the same doubles); a difference is an
 * error.
 * Scenes: fig4-metachrony, fig3-config4, chain-64 and stiff-chain from the
 * problems folder, and a chain of LONG_CHAIN NM-low actuators made here
 * (0.8 mm x 0.1 m laminar tubes, chain-64's trapezoid, one cycle).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"
#include "base/fsutil.h"
#include "base/strbuf.h"
#include "cli/bench/bench.h"
#include "engine/steppers/method.h"
#include "engine/steppers/nvector.h"
#include "run/run.h"

/** Actuators in the generated chain. */
#define LONG_CHAIN 1024

static const char *nvector_scenes[] = {"fig4-metachrony", "fig3-config4", "chain-64", "stiff-chain"};

/* The chain of n NM-low actuators, each fed from the previous one (the first from the supply). */
static void chain_json(mo_strbuf *sb, int n) {
  mo_sb_printf(sb, "{\"name\": \"chain-%d\", \"sources\": [{\"id\": \"supply\", \"waveform\": {\"shape\": \"trapezoid\", "
                   "\"low\": 0, \"high\": 3.2e5, \"rise\": 1, \"hold\": 9, \"fall\": 4, \"rest\": 4}}],\n\"actuators\": [",
               n);
  for (int i = 1; i <= n; ++i) mo_sb_printf(sb, "%s{\"id\": \"a%d\", \"type\": \"NM-low\"}", i > 1 ? ",\n" : "", i);
  mo_sb_printf(sb, "],\n\"restrictors\": [");
  for (int i = 1; i <= n; ++i) {
    char from[32] = "supply";
    if (i > 1) snprintf(from, sizeof from, "a%d", i - 1);
    mo_sb_printf(sb, "%s{\"from\": \"%s\", \"to\": \"a%d\", \"law\": \"laminar\", \"diameter\": 8e-4, \"length\": 0.1}",
                 i > 1 ? ",\n" : "", from, i);
  }
  mo_sb_printf(sb, "],\n\"simulate\": {\"max_cycles\": 1}}\n");
}

/* run[k] with vector kind k: a scene of the problems folder, or (name NULL) the generated chain */
static int load_pair(const bench_ctx *B, const char *name, mo_run run[2], mo_scene *own[2], mo_error *err) {
  int st = MO_OK;
  mo_strbuf text = {0};
  char path[4096];
  if (name) {
    snprintf(path, sizeof path, "%s/%s.json", B->problems, name);
  } else {
    chain_json(&text, LONG_CHAIN);
    snprintf(path, sizeof path, "%s/chain-%d (generated)", B->problems, LONG_CHAIN);
  }
  mo_run_opts o = mo_run_opts_default();
  for (int k = 0; k < 2 && st == MO_OK; ++k) {
    if (name)
      st = mo_run_load(&run[k], path, &o, err);
    else if ((st = mo_scene_parse(mo_sb_str(&text), text.n, path, &own[k], err)) == MO_OK)
      st = mo_run_load_scene(&run[k], own[k], &o, err);
    if (st == MO_OK) run[k].data->nvector = k ? MO_NVECTOR_STOCK : MO_NVECTOR_MORPHO;
  }
  mo_sb_free(&text);
  return st;
}

/* The times of one way of measuring: per run and vector, and the ratios of the pairs. */
typedef struct timing {
  double *t[2]; /* t[k][i]: run i with vector k, s */
  double *ratio; /* stock / morpho of run i */
} timing;

static int simulate_timed(mo_run *r, double *wall, double *cpu, mo_error *err) {
  double w0 = mo_now_s(), c0 = mo_thread_cpu_s();
  int st = mo_simulate(r->model, r->data, err);
  *cpu = mo_thread_cpu_s() - c0;
  *wall = mo_now_s() - w0;
  return st;
}

/* runs pairs in alternating order after a warm-up each */
static int time_pair(mo_run run[2], int runs, timing *wall, timing *cpu, mo_error *err) {
  double w, c;
  int st = simulate_timed(&run[0], &w, &c, err);
  if (st == MO_OK) st = simulate_timed(&run[1], &w, &c, err);
  for (int i = 0; i < runs && st == MO_OK; ++i) {
    for (int t = 0; t < 2 && st == MO_OK; ++t) {
      int k = i % 2 ? 1 - t : t;
      st = simulate_timed(&run[k], &wall->t[k][i], &cpu->t[k][i], err);
    }
    wall->ratio[i] = wall->t[1][i] / wall->t[0][i];
    cpu->ratio[i] = cpu->t[1][i] / cpu->t[0][i];
  }
  if (st != MO_OK) return st;
  const mo_data *a = run[0].data, *b = run[1].data;
  if (a->stats.steps != b->stats.steps || memcmp(a->y, b->y, (size_t)a->ndyn * sizeof *a->y))
    return mo_fail(err, MO_EINTERNAL, "%s: morpho's and the stock vector gave different results (%ld and %ld steps)",
                   run[0].model->name, a->stats.steps, b->stats.steps);
  return MO_OK;
}

static double least(const double *x, int n, int sign) {
  double m = x[0];
  for (int i = 1; i < n; ++i)
    if (sign * x[i] < sign * m) m = x[i];
  return m;
}

/* the medians of one timing, its speed-up and the speed-up's range */
typedef struct summary {
  double stock, morpho, speedup, lo, hi;
} summary;

static summary summarise(const timing *T, int runs) {
  summary s = {mo_median(T->t[1], runs), mo_median(T->t[0], runs), mo_median(T->ratio, runs), least(T->ratio, runs, 1),
               least(T->ratio, runs, -1)};
  return s;
}

/* One scene: time it and add its rows. */
static int bench_one(bench_ctx *B, const char *name, mo_strbuf *csv, mo_error *err) {
  mo_run run[2];
  mo_scene *own[2] = {NULL, NULL};
  memset(run, 0, sizeof run);
  size_t r = (size_t)B->runs;
  double *buf = calloc(6 * r, sizeof *buf);
  timing wall = {{buf, buf + r}, buf + 2 * r}, cpu = {{buf + 3 * r, buf + 4 * r}, buf + 5 * r};
  int st = buf ? load_pair(B, name, run, own, err) : mo_fail(err, MO_ENOMEM, "out of memory");
  if (st == MO_OK) st = time_pair(run, B->runs, &wall, &cpu, err);
  if (st == MO_OK) {
    const mo_model *m = run[0].model;
    const char *meth = m->ndyn ? mo_method_name(m->set.method) : "quasi-static";
    const char *ls = mo_linsol_name(m->set.linsol);
    summary c = summarise(&cpu, B->runs), w = summarise(&wall, B->runs);
    long steps = run[0].data->stats.steps;
    printf("%-16s %5d %-10s %-5s %7ld %10.2f ms %10.2f ms %5.2f (%.2f-%.2f) %10.2f ms %10.2f ms %5.2f (%.2f-%.2f)\n",
           m->name, m->ndyn, meth, ls, steps, c.stock * 1e3, c.morpho * 1e3, c.speedup, c.lo, c.hi, w.stock * 1e3,
           w.morpho * 1e3, w.speedup, w.lo, w.hi);
    mo_sb_printf(csv, "%s,%d,%s,%s,%ld,%d,%.6g,%.6g,%.4g,%.4g,%.4g,%.6g,%.6g,%.4g,%.4g,%.4g\n", m->name, m->ndyn, meth, ls,
                 steps, B->runs, c.stock, c.morpho, c.speedup, c.lo, c.hi, w.stock, w.morpho, w.speedup, w.lo, w.hi);
    mo_sb_printf(&B->md, "| %s | %d | %s, %s | %ld | %.2f ms | %.2f ms | %.2f (%.2f-%.2f) | %.2f ms | %.2f ms | %.2f (%.2f-%.2f) |\n",
                 m->name, m->ndyn, meth, ls, steps, c.stock * 1e3, c.morpho * 1e3, c.speedup, c.lo, c.hi, w.stock * 1e3,
                 w.morpho * 1e3, w.speedup, w.lo, w.hi);
  }
  mo_run_free(&run[0]);
  mo_run_free(&run[1]);
  mo_scene_free(own[0]);
  mo_scene_free(own[1]);
  free(buf);
  return st;
}

int mo_bench_nvector(bench_ctx *B, mo_error *err) {
  mo_strbuf csv = {0};
  mo_sb_printf(&csv, "scene,ndyn,method,linear_solver,steps,runs,cpu_stock_s,cpu_morpho_s,cpu_speedup,cpu_speedup_min,"
                     "cpu_speedup_max,wall_stock_s,wall_morpho_s,wall_speedup,wall_speedup_min,wall_speedup_max\n");
  mo_sb_printf(&B->md, "## Vector operations: morpho's against SUNDIALS' serial vector\n\n"
                       "`mo_simulate` (load and output excluded) with each vector, %d runs each in alternating order "
                       "after a warm-up: medians of the thread's CPU time and of the wall time; speed-up = median "
                       "over the pairs of stock / morpho (range in brackets).  Both vectors give the same steps and "
                       "states.\n\n"
                       "| scene | states | method | steps | CPU stock | CPU morpho | speed-up | wall stock | wall morpho | "
                       "speed-up |\n|---|---|---|---|---|---|---|---|---|---|\n",
               B->runs);
  printf("%-16s %5s %-10s %-5s %7s %13s %13s %17s %13s %13s %17s\n", "scene", "ndyn", "method", "lin", "steps",
         "CPU stock", "CPU morpho", "speed-up", "wall stock", "wall morpho", "speed-up");
  int st = MO_OK;
  size_t nscene = sizeof nvector_scenes / sizeof nvector_scenes[0];
  for (size_t i = 0; i <= nscene && st == MO_OK; ++i) st = bench_one(B, i < nscene ? nvector_scenes[i] : NULL, &csv, err);
  mo_sb_printf(&B->md, "\n");
  if (st == MO_OK) {
    char path[4096];
    snprintf(path, sizeof path, "%s/nvector.csv", B->out);
    st = mo_write_file(path, mo_sb_str(&csv), csv.n, err);
  }
  mo_sb_free(&csv);
  return st;
}
