/*
 * cli/bench/periodic.c: `morpho bench periodic`, the periodic-state methods
 * on every scene of problems/ (issue 7, item 4).
 *
 * Each scene runs whole (mo_run_exec: simulate, analyse, result) with
 * "periodic" set to cycle, shoot, anderson and auto in turn, the order
 * rotating from round to round so that drift in the machine's speed falls on
 * all four;
 * rounds repeat (up to --runs, default PERIODIC_ROUNDS) while a round takes
 * under PERIODIC_REPEAT_BELOW_S, and the minimum wall time of each method
 * is kept.  Reported per run: what was used (engine/periodic.h), cycles,
 * cycle-equivalents of work (time integrated / T, sensitivities or not),
 * wall time and its ratio to cycling's, the recorded cycle's residual and
 * convergence (and whether it was unsteady: engine/periodic.h,
 * MO_RISE_BAND), and the largest difference from cycling's result: the
 * actuators' strokes over their curve's volume range, the swept area
 * (relative), the array's phases and the carpet's row phase (rad).  The
 * goal for auto: never worse than cycling (converged where cycling is),
 * and never slower beyond noise.
 */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"
#include "base/fsutil.h"
#include "cli/bench/bench.h"
#include "engine/periodic.h"
#include "load/scene.h"
#include "run/run.h"

#define PERIODIC_ROUNDS 5          /* rounds of the methods by default */
#define PERIODIC_REPEAT_BELOW_S 2.0 /* a round that takes longer is not repeated */
#define PERIODIC_MAX_SCENES 64

/* The methods, in the order of the table: cycling is the differences' reference, auto the goal's. */
enum { M_CYCLE, M_SHOOT, M_ANDERSON, M_AUTO, NMETHOD };
static const char *const methods[NMETHOD] = {"cycle", "shoot", "anderson", "auto"};

/* What one method's runs of a scene gave. */
typedef struct pres {
  int ok;
  char msg[MO_ERROR_MAX];
  double wall_s;      /* minimum over the rounds */
  int cycles, used, converged, ndyn;
  int unsteady;       /* converged by a residual that wandered (warning periodic-unsteady) */
  double ceq, residual;
  int nact, has_cilium, has_array, has_carpet;
  double *stroke;     /* per actuator, over its volume range */
  double area, phase_inf, phase_def, row_phase;
} pres;

static void pres_free(pres *p) {
  free(p->stroke);
  p->stroke = NULL;
}

static int set_periodic(mo_scene *sc, const char *method, mo_error *err) {
  char val[32];
  snprintf(val, sizeof val, "\"%s\"", method);
  if (mo_scene_set(sc, "simulate.periodic", val, err) == MO_OK) return MO_OK;
  int st = mo_scene_set(sc, "simulate", "{}", err); /* a scene without a simulate block */
  return st == MO_OK ? mo_scene_set(sc, "simulate.periodic", val, err) : st;
}

/* Keep what the run gave (the first time) and its wall time. */
static int keep(pres *p, const mo_run *r, double wall, mo_error *err) {
  if (p->ok) {
    p->wall_s = fmin(p->wall_s, wall);
    return MO_OK;
  }
  const mo_model *m = r->model;
  const mo_data *d = r->data;
  const mo_metrics *mt = r->metrics;
  p->ok = 1;
  p->wall_s = wall;
  p->ndyn = m->ndyn;
  p->cycles = d->stats.cycles;
  p->used = d->stats.periodic_used;
  p->converged = d->stats.converged;
  p->residual = d->stats.residual;
  p->unsteady = mo_warnings_count(&mt->warn, MO_CHECK_PERIODIC_UNSTEADY) > 0;
  p->ceq = m->period > 0.0 ? d->stats.integrated_s / m->period : NAN;
  p->nact = m->nact;
  p->stroke = malloc((size_t)(m->nact > 0 ? m->nact : 1) * sizeof *p->stroke);
  if (!p->stroke) return mo_fail(err, MO_ENOMEM, "out of memory");
  for (int a = 0; a < m->nact; ++a) p->stroke[a] = mt->act[a].stroke_volume / m->act[a].vscale;
  p->has_cilium = mt->has_cilium;
  p->has_array = mt->has_array;
  p->has_carpet = mt->has_carpet;
  p->area = mt->area;
  p->phase_inf = mt->phase_inflation;
  p->phase_def = mt->phase_deflation;
  p->row_phase = mt->has_carpet ? mt->carpet.row_phase : NAN;
  return MO_OK;
}

/* One whole run of the scene with the method; a failed run is kept with its message. */
static int run_once(mo_scene *sc, const char *method, pres *p, double *wall, mo_error *err) {
  mo_error e2;
  int st = set_periodic(sc, method, &e2);
  mo_run r;
  memset(&r, 0, sizeof r);
  mo_run_opts o = mo_run_opts_default();
  if (st == MO_OK) st = mo_run_load_scene(&r, sc, &o, &e2);
  double t0 = mo_now_s();
  if (st == MO_OK) st = mo_run_exec(&r, &e2);
  *wall = mo_now_s() - t0;
  int out = MO_OK;
  if (st == MO_OK) out = keep(p, &r, *wall, err);
  else if (st == MO_ENOMEM) out = mo_fail(err, st, "%s", e2.msg);
  else if (!p->ok) snprintf(p->msg, sizeof p->msg, "%s", e2.msg);
  mo_run_free(&r);
  return out;
}

/* The rounds of one scene. */
static int measure(const char *path, int rounds, pres *p, mo_error *err) {
  mo_scene *sc = NULL;
  int st = mo_scene_load(path, &sc, err);
  for (int k = 0; st == MO_OK && k < rounds; ++k) {
    double round_s = 0.0;
    for (int j = 0; st == MO_OK && j < NMETHOD; ++j) {
      int i = (j + k) % NMETHOD;
      double wall;
      st = run_once(sc, methods[i], &p[i], &wall, err);
      round_s += wall;
    }
    if (round_s > PERIODIC_REPEAT_BELOW_S) break;
  }
  mo_scene_free(sc);
  return st;
}

/* The largest differences of x from cycling's c. */
typedef struct diff {
  double stroke, area, phase, row_phase;
} diff;

static diff differ(const pres *x, const pres *c) {
  diff d = {0.0, NAN, NAN, NAN};
  for (int a = 0; a < x->nact && a < c->nact; ++a) d.stroke = fmax(d.stroke, fabs(x->stroke[a] - c->stroke[a]));
  if (c->has_cilium) d.area = fabs(x->area - c->area) / fmax(fabs(c->area), 1e-300);
  if (c->has_array) d.phase = fmax(fabs(x->phase_inf - c->phase_inf), fabs(x->phase_def - c->phase_def));
  if (c->has_carpet) d.row_phase = fabs(x->row_phase - c->row_phase);
  return d;
}

static int cmp_name(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* The scene files of the folder, sorted (names malloc'd). */
static int scene_files(const char *dir, char **names, int cap, int *n, mo_error *err) {
  DIR *dp = opendir(dir);
  if (!dp) return mo_fail(err, MO_EIO, "%s: cannot read the folder", dir);
  *n = 0;
  struct dirent *e;
  int st = MO_OK;
  while (st == MO_OK && (e = readdir(dp)) != NULL) {
    size_t len = strlen(e->d_name);
    if (len < 6 || strcmp(e->d_name + len - 5, ".json") != 0) continue;
    if (*n >= cap) st = mo_fail(err, MO_EIO, "%s: more than %d scenes", dir, cap);
    else if (!(names[*n] = malloc(len - 4))) st = mo_fail(err, MO_ENOMEM, "out of memory");
    else snprintf(names[(*n)++], len - 4, "%.*s", (int)(len - 5), e->d_name);
  }
  closedir(dp);
  if (st == MO_OK) qsort(names, (size_t)*n, sizeof *names, cmp_name);
  return st;
}

static void num_or_dash(mo_strbuf *b, const char *fmt, double x) {
  if (isfinite(x)) mo_sb_printf(b, fmt, x);
  else mo_sb_printf(b, "–");
}

/* A scene's rows of the table and of the CSV; the worst auto / cycle ratio so far in *worst. */
static void report(bench_ctx *B, mo_strbuf *csv, const char *scene, const pres *p, double *worst, int *auto_worse) {
  const pres *c = &p[M_CYCLE];
  for (int i = 0; i < NMETHOD; ++i) {
    const pres *x = &p[i];
    if (!x->ok) {
      mo_sb_printf(&B->md, "| %s | %s | failed: %s | | | | | | |\n", scene, methods[i], x->msg);
      mo_sb_printf(csv, "%s,%s,failed,,,,,,,,,,\n", scene, methods[i]);
      continue;
    }
    diff d = c->ok ? differ(x, c) : (diff){NAN, NAN, NAN, NAN};
    double ratio = c->ok ? x->wall_s / c->wall_s : NAN;
    mo_sb_printf(&B->md, "| %s | %s | %s | %d | %.1f | %.3g s | ", scene, methods[i], mo_periodic_used_name(x->used), x->cycles,
                 x->ceq, x->wall_s);
    num_or_dash(&B->md, "%.2f", ratio);
    mo_sb_printf(&B->md, " | %s (%.1e%s) | ", x->converged ? "yes" : "NO", x->residual, x->unsteady ? ", unsteady" : "");
    if (i == 0) {
      mo_sb_printf(&B->md, "(the reference) |\n");
    } else {
      mo_sb_printf(&B->md, "%.1e", d.stroke);
      if (isfinite(d.area)) mo_sb_printf(&B->md, "; area %.1e", d.area);
      if (isfinite(d.phase)) mo_sb_printf(&B->md, "; phases %.1e rad", d.phase);
      if (isfinite(d.row_phase)) mo_sb_printf(&B->md, "; row phase %.1e rad", d.row_phase);
      mo_sb_printf(&B->md, " |\n");
    }
    mo_sb_printf(csv, "%s,%s,%s,%d,%d,%.6g,%.6g,%.6g,%d,%d,%.6g,%.6g,%.6g,%.6g\n", scene, methods[i],
                 mo_periodic_used_name(x->used), x->ndyn, x->cycles, x->ceq, x->wall_s, ratio, x->converged, x->unsteady,
                 x->residual, d.stroke, d.area, d.phase);
    if (i == M_AUTO && c->ok) {
      if (ratio > *worst) *worst = ratio;
      if (c->converged && !x->converged) (*auto_worse)++;
    }
  }
}

int mo_bench_periodic(bench_ctx *B, mo_error *err) {
  char *names[PERIODIC_MAX_SCENES];
  int n = 0, rounds = B->runs_given ? B->runs : PERIODIC_ROUNDS;
  int st = scene_files(B->problems, names, PERIODIC_MAX_SCENES, &n, err);
  mo_strbuf csv = {0};
  mo_sb_printf(&csv, "scene,periodic,used,ode_size,cycles,cycle_equivalents,wall_s,wall_over_cycle,converged,unsteady,residual,"
                     "stroke_diff,area_diff,phase_diff_rad\n");
  mo_sb_printf(&B->md, "## The periodic state: cycle, shoot, anderson and auto on every scene of %s/\n\nWhole runs (simulate, "
                       "analyse, result) at each scene's own settings, the four methods in turn, up to %d rounds while a round takes "
                       "under %.0f s (minimum wall time of each). Cycle-equivalents: time integrated / T. Differences are from "
                       "cycling's result: the largest stroke difference over the curve's volume range, the swept area "
                       "(relative), the array's phases and the carpet's row phase. \"unsteady\": converged although the "
                       "residual rose above periodic_tol within the last cycles (warning periodic-unsteady).\n\n"
                       "| scene | periodic | used | cycles | cycle-equivalents | wall | wall / cycling's | converged "
                       "(residual) | difference from cycling |\n|---|---|---|---|---|---|---|---|---|\n",
               B->problems, rounds, PERIODIC_REPEAT_BELOW_S);
  double worst = 0.0;
  int auto_worse = 0;
  for (int s = 0; st == MO_OK && s < n; ++s) {
    char path[4096];
    snprintf(path, sizeof path, "%s/%s.json", B->problems, names[s]);
    pres p[NMETHOD];
    memset(p, 0, sizeof p);
    st = measure(path, rounds, p, err);
    if (st == MO_OK) {
      report(B, &csv, names[s], p, &worst, &auto_worse);
      printf("%-32s cycle %.1f, shoot %.1f, anderson %.1f, auto %.1f cycle-equivalents; auto / cycle wall %.2f\n",
             names[s], p[M_CYCLE].ceq, p[M_SHOOT].ceq, p[M_ANDERSON].ceq, p[M_AUTO].ceq,
             p[M_CYCLE].ok && p[M_AUTO].ok ? p[M_AUTO].wall_s / p[M_CYCLE].wall_s : NAN);
      fflush(stdout);
    }
    for (int i = 0; i < NMETHOD; ++i) pres_free(&p[i]);
  }
  for (int s = 0; s < n; ++s) free(names[s]);
  if (st == MO_OK) {
    mo_sb_printf(&B->md, "\nauto against cycling: the largest wall-time ratio is %.2f; auto was unconverged where cycling "
                         "converged on %d scene%s.\n\n", worst, auto_worse, auto_worse == 1 ? "" : "s");
    char path[4096];
    snprintf(path, sizeof path, "%s/periodic.csv", B->out);
    st = mo_write_file(path, mo_sb_str(&csv), csv.n, err);
  }
  mo_sb_free(&csv);
  return st;
}
