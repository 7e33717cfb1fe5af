/*
 * cli/bench/search.c: `morpho bench search`, search strategies compared at
 * one budget of evaluations.
 *
 * Problems: opt-waveform-area, opt-waveform-flow and opt-metachrony-phase
 * (problems/).  Strategies (SEARCH_STRATEGIES): the default (the problem's
 * block: the race strategy), today's fixed 4 starts per combination, and
 * NLopt's global GN_MLSL_LDS (with LN_BOBYQA), GN_CRS2_LM and GN_ISRES, each
 * run once per combination with budget / combinations evaluations.  Every
 * strategy gets the problem's max_total_evals as its budget, on 2 threads,
 * for seeds 1..S (--seeds, default 3; --quick: 2), the strategies taken in
 * turn for each seed so that drift of the machine's speed falls on all.
 * For each run: best-so-far (feasible) against evaluations in task order
 * (the order the rounds spend them), on BENCH_CHECKPOINTS points; the
 * charts show the median over seeds and the band from the worst to the best
 * seed.  The best known value comes from a long reference search (the race
 * strategy with REF_BUDGET_FACTOR times the budget, seed 1; --quick:
 * REF_BUDGET_FACTOR_QUICK), cached in
 * OUT/search-reference.json (delete it to run it again); a bench run that
 * beats it is reported as the new best known.
 * Output: OUT/search-<problem>.csv, .png, .md (its table) and .json (its
 * evaluations to reach the best known), and OUT/search.md: every problem's
 * table found in OUT and the fastest strategy over them (results/
 * OPTIMISATION.md includes it).  --problem NAME runs one problem and keeps
 * the others' last tables.
 */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/fsutil.h"
#include "base/jsonpath.h"
#include "base/strbuf.h"
#include "cli/bench/bench.h"
#include "design/optimize.h"
#include "report/plot.h"
#include "report/summary.h"

/* X(label, strategy, algorithm, fixed starts, global: one run per combination with the whole share) */
#define SEARCH_STRATEGIES(X)                                 \
  X("default (race)", NULL, NULL, 0, 0)                      \
  X("fixed, 4 starts", "fixed", NULL, 4, 0)                  \
  X("GN_MLSL_LDS + LN_BOBYQA", "fixed", "GN_MLSL_LDS", 1, 1) \
  X("GN_CRS2_LM", "fixed", "GN_CRS2_LM", 1, 1)               \
  X("GN_ISRES", "fixed", "GN_ISRES", 1, 1)

typedef struct strat {
  const char *label, *strategy, *algorithm;
  int starts, global;
} strat;

static const strat strats[] = {
#define SEARCH_STRAT(label, s, a, n, g) {label, s, a, n, g},
    SEARCH_STRATEGIES(SEARCH_STRAT)
#undef SEARCH_STRAT
};
#define NSTRAT ((int)(sizeof strats / sizeof strats[0]))

static const char *const search_problems[] = {"opt-waveform-area", "opt-waveform-flow", "opt-metachrony-phase"};
#define NPROB 3

/** Points of the convergence profiles. */
#define BENCH_CHECKPOINTS 100
/** The reference search's budget, in budgets of the compared strategies (--quick: REF_BUDGET_FACTOR_QUICK). */
#define REF_BUDGET_FACTOR 4
#define REF_BUDGET_FACTOR_QUICK 2
/** "Reached the best known": within this fraction of it (maximised objectives; the 0.5 %). */
#define REACH_REL 0.005
/** ... or, for least squares, within this of it in f (phases about 0.007 pi rms from the reference's). */
#define REACH_LSQ 1e-4
#define MAX_SEEDS 16

/* One run's outcome. */
typedef struct run_out {
  int ok;                           /* ran (0: the strategy does not apply) */
  double prof[BENCH_CHECKPOINTS];   /* best-so-far display at the checkpoints (NaN: none feasible yet) */
  double best;                      /* final best display */
  double *trace;                    /* best-so-far display after each evaluation */
  long evals, reach;                /* evaluations; to reach the best known (-1: never) */
  double wall;
  char comb[256];
} run_out;

static int lsq(const mo_problem *P) { return mo_objective_least_squares(&P->obj); }

/* Is display value a better than b (maximised, or least squares minimised)? */
static int dbetter(const mo_problem *P, double a, double b) { return lsq(P) ? a < b : a > b; }

static int reached(const mo_problem *P, double v, double ref) {
  return lsq(P) ? v <= ref + REACH_LSQ : v >= ref * (1.0 - REACH_REL);
}

/* Best-so-far over the evaluations in task order (the order the rounds spend them), and at the checkpoints. */
static int profile(const mo_problem *P, const mo_opt_result *R, long budget, run_out *o) {
  double fb = INFINITY, d = NAN;
  long e = 0;
  int k = 0;
  o->trace = malloc((size_t)(R->evals > 0 ? R->evals : 1) * sizeof *o->trace);
  if (!o->trace) return MO_ENOMEM;
  for (int t = 0; t < R->ntask; ++t)
    for (int i = 0; i < R->task[t].nhist; ++i) {
      if (R->task[t].hv[i] <= MO_FEASIBILITY_TOL && R->task[t].hf[i] < fb) fb = R->task[t].hf[i];
      d = isfinite(fb) ? mo_objective_display(&P->obj, fb) : NAN;
      if (e < R->evals) o->trace[e] = d;
      ++e;
      while (k < BENCH_CHECKPOINTS && e >= (long)((k + 1) * (double)budget / BENCH_CHECKPOINTS)) o->prof[k++] = d;
    }
  while (k < BENCH_CHECKPOINTS) o->prof[k++] = d;
  o->best = d;
  o->evals = e < R->evals ? e : R->evals;
  return MO_OK;
}

/* Evaluations until the run came within reach of ref (-1: never). */
static long reach_of(const mo_problem *P, const run_out *o, double ref) {
  for (long e = 0; e < o->evals; ++e)
    if (isfinite(o->trace[e]) && reached(P, o->trace[e], ref)) return e + 1;
  return -1;
}

static int run_one(const mo_problem *P, const strat *s, long budget, unsigned seed, mo_opt_result **R, mo_error *err) {
  mo_optimize_options o = mo_default_optimize_options();
  o.threads = 2;
  o.seed_set = 1;
  o.seed = seed;
  o.max_total_evals = budget;
  o.strategy = s->strategy;
  o.algorithm = s->algorithm;
  o.starts = s->starts;
  if (s->global) o.max_evals = (int)(budget / P->design.ncomb);
  return mo_optimize(P, &o, R, err);
}

/* The reference value of problem p: cached, else the long search (written to the cache). */
static int reference(const bench_ctx *B, const char *name, const mo_problem *P, long budget, json_t *cache, double *ref,
                     mo_error *err) {
  long since = mo_json_failures();
  json_t *e = json_object_get(cache, name);
  if (e && json_is_number(json_object_get(e, "value"))) {
    *ref = json_number_value(json_object_get(e, "value"));
    return MO_OK;
  }
  long factor = B->quick ? REF_BUDGET_FACTOR_QUICK : REF_BUDGET_FACTOR;
  printf("%s: the reference search (race strategy, %ld evaluations, seed 1) ...\n", name, factor * budget);
  fflush(stdout);
  mo_optimize_options o = mo_default_optimize_options();
  o.max_total_evals = factor * budget;
  o.seed_set = 1;
  o.seed = 1;
  mo_opt_result *R = NULL;
  int st = mo_optimize(P, &o, &R, err);
  if (st != MO_OK) return st;
  const mo_task_result *T = &R->task[R->best];
  char lab[256], how[256];
  mo_opt_comb_label(P, T->comb, lab, sizeof lab);
  snprintf(how, sizeof how, "race strategy, max_total_evals %ld, seed 1, %d starts", o.max_total_evals, R->ntask);
  *ref = mo_objective_display(&P->obj, T->f_best);
  e = json_object();
  mo_json_put(e, "value", json_real(*ref));
  mo_json_put(e, "combination", json_string(lab));
  mo_json_put(e, "evaluations", json_integer(R->evals));
  mo_json_put(e, "search", json_string(how));
  json_object_set(cache, name, e);
  mo_opt_result_free(R);
  /* merge into the file as it is now (another bench run may have added a problem meanwhile) */
  char path[4096];
  snprintf(path, sizeof path, "%s/search-reference.json", B->out);
  json_t *now = json_load_file(path, 0, NULL);
  if (!now || !json_is_object(now)) {
    json_decref(now);
    now = json_object();
  }
  mo_json_put(now, name, e);
  st = mo_write_json(path, now, since, err);
  json_decref(now);
  return st;
}

static int cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Median, lowest and highest of the finite values among n (NaN if none). */
static void spread(const double *v, int n, double *med, double *lo, double *hi) {
  double c[MAX_SEEDS];
  int m = 0;
  for (int i = 0; i < n; ++i)
    if (isfinite(v[i])) c[m++] = v[i];
  if (!m) {
    *med = *lo = *hi = NAN;
    return;
  }
  qsort(c, (size_t)m, sizeof *c, cmp_d);
  *med = m % 2 ? c[m / 2] : 0.5 * (c[m / 2 - 1] + c[m / 2]);
  *lo = c[0];
  *hi = c[m - 1];
}

/* search-<problem>.csv and .png: the profiles' median and band per strategy. */
static int write_profiles(const bench_ctx *B, const char *name, const mo_problem *P, long budget, run_out (*o)[MAX_SEEDS],
                          int seeds, double ref, mo_error *err) {
  mo_strbuf csv = {0}, gp = {0};
  mo_sb_printf(&csv, "evaluations");
  for (int s = 0; s < NSTRAT; ++s) mo_sb_printf(&csv, ",%s median,%s low,%s high", strats[s].label, strats[s].label, strats[s].label);
  mo_sb_printf(&csv, "\n");
  for (int k = 0; k < BENCH_CHECKPOINTS; ++k) {
    mo_sb_printf(&csv, "%ld", (long)((k + 1) * (double)budget / BENCH_CHECKPOINTS));
    for (int s = 0; s < NSTRAT; ++s) {
      double v[MAX_SEEDS], med, lo, hi;
      for (int i = 0; i < seeds; ++i) v[i] = o[s][i].ok ? o[s][i].prof[k] : NAN;
      spread(v, seeds, &med, &lo, &hi);
      mo_sb_printf(&csv, isfinite(med) ? ",%.8g,%.8g,%.8g" : ",,,", med, lo, hi);
    }
    mo_sb_printf(&csv, "\n");
  }
  char path[4096];
  snprintf(path, sizeof path, "%s/search-%s.csv", B->out, name);
  int st = csv.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_write_file(path, csv.s, csv.n, err);
  mo_sb_free(&csv);
  if (st != MO_OK || !mo_plot_available()) return st;
  static const char *const colours[] = {"#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  mo_sb_printf(&gp,
               "set datafile separator ','\nset datafile missing ''\nset grid\nset key %s\n"
               "set title '%s: best so far, median of %d seeds (band: worst to best seed)' noenhanced\n"
               "set xlabel 'evaluations'\nset ylabel '%s' noenhanced\n%s"
               "plot ",
               lsq(P) ? "top right" : "bottom right", name, seeds, mo_objective_label(&P->obj), lsq(P) ? "set logscale y\n" : "");
  /* the bands first, then the medians: the default wide and under the others, the fixed
   * multistart dashed, since the race's first round is the fixed strategy's whole run (same
   * starts, same evaluations) and their lines coincide until it ends */
  for (int s = 0; s < NSTRAT; ++s)
    mo_sb_printf(&gp, "'search-%s.csv' skip 1 u 1:%d:%d w filledcurves fs transparent solid 0.15 noborder lc rgb '%s' notitle, ",
                 name, 3 * s + 3, 3 * s + 4, colours[s]);
  for (int s = 0; s < NSTRAT; ++s)
    mo_sb_printf(&gp, "'search-%s.csv' skip 1 u 1:%d w l lw %s %s lc rgb '%s' t '%s' noenhanced, ", name, 3 * s + 2,
                 s == 0 ? "4" : "2", strats[s].starts > 1 && strats[s].strategy ? "dt (8,4)" : "", colours[s], strats[s].label);
  mo_sb_printf(&gp, "%.10g w l dt 2 lc rgb 'black' t 'best known'\n", ref);
  snprintf(path, sizeof path, "%s/search-%s.png", B->out, name);
  st = gp.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_plot(path, 1000, 560, gp.s, NULL, err);
  mo_sb_free(&gp);
  return st;
}

/* One problem's rows of the table. */
static void table(mo_strbuf *sec, const char *name, const mo_problem *P, long budget, run_out (*o)[MAX_SEEDS], int seeds,
                  double ref, const char *refcomb, const char *refhow, long *reach_median, long *reach_mean) {
  int cat = P->design.ncat > 0;
  mo_sb_printf(sec,
               "### %s\n\nBudget %ld evaluations, %d seeds, 2 threads. Best known: %.6g %s%s%s (reference search: %s).\n\n"
               "| strategy | best (median) | worst seed | gap to best known (median / worst) |%s evaluations to reach it "
               "(median; mean; seeds) | evaluations used | wall (median) |\n|---|---|---|---|%s---|---|---|\n",
               name, budget, seeds, ref, mo_objective_label(&P->obj), refcomb[0] ? ", " : "", refcomb, refhow, cat ? " right pairing |" : "",
               cat ? "---|" : "");
  for (int s = 0; s < NSTRAT; ++s) {
    if (!o[s][0].ok) {
      mo_sb_printf(sec, "| %s | n/a (does not take this problem's constraints) |||%s|||\n", strats[s].label, cat ? "|" : "");
      reach_median[s] += 2 * budget;
      reach_mean[s] += 2 * budget;
      continue;
    }
    double v[MAX_SEEDS], g[MAX_SEEDS], r[MAX_SEEDS], ev[MAX_SEEDS], w[MAX_SEEDS], med, lo, hi, gm, gl, gh, rm, x, y, em, wm;
    double rmean = 0.0;
    int nreach = 0, right = 0;
    for (int i = 0; i < seeds; ++i) {
      const run_out *u = &o[s][i];
      v[i] = u->best;
      g[i] = lsq(P) ? u->best - ref : 100.0 * (ref - u->best) / ref;
      r[i] = u->reach >= 0 ? (double)u->reach : 2.0 * budget;
      rmean += r[i] / seeds;
      nreach += u->reach >= 0;
      right += !strcmp(u->comb, refcomb);
      ev[i] = (double)u->evals;
      w[i] = u->wall;
    }
    spread(v, seeds, &med, &lo, &hi);
    spread(g, seeds, &gm, &gl, &gh);
    spread(r, seeds, &rm, &x, &y);
    spread(ev, seeds, &em, &x, &y);
    spread(w, seeds, &wm, &x, &y);
    reach_median[s] += (long)rm;
    reach_mean[s] += lround(rmean);
    char rtext[64];
    if (nreach * 2 > seeds) snprintf(rtext, sizeof rtext, "%.0f; %.0f; %d of %d", rm, rmean, nreach, seeds);
    else snprintf(rtext, sizeof rtext, "not reached; %.0f; %d of %d", rmean, nreach, seeds);
    mo_sb_printf(sec, "| %s | %.6g | %.6g | %s%.3g%s / %.3g%s |", strats[s].label, med, dbetter(P, lo, hi) ? hi : lo,
                 lsq(P) ? "f − f* = " : "", gm, lsq(P) ? "" : " %", gh, lsq(P) ? "" : " %");
    if (cat) mo_sb_printf(sec, " %d of %d |", right, seeds);
    mo_sb_printf(sec, " %s | %.0f | %.1f s |\n", rtext, em, wm);
  }
  mo_sb_printf(sec, "\n![%s](bench/search-%s.png)\n\n", name, name);
}

/* OUT/search-<name>.md (the problem's section) and .json (its evaluations to reach, per strategy:
 * median and mean over the seeds, a seed that never reached counting twice the budget). */
static int write_section(const bench_ctx *B, const char *name, const mo_strbuf *sec, const long *reach,
                         const long *reach_mean, mo_error *err) {
  char path[4096];
  snprintf(path, sizeof path, "%s/search-%s.md", B->out, name);
  int st = sec->oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_write_file(path, sec->s, sec->n, err);
  long since = mo_json_failures();
  json_t *j = json_object(), *a = json_array(), *b = json_array();
  for (int s = 0; s < NSTRAT; ++s) mo_json_push(a, json_integer(reach[s]));
  for (int s = 0; s < NSTRAT; ++s) mo_json_push(b, json_integer(reach_mean[s]));
  mo_json_put(j, "reach_median_evaluations", a);
  mo_json_put(j, "reach_mean_evaluations", b);
  snprintf(path, sizeof path, "%s/search-%s.json", B->out, name);
  if (st == MO_OK) st = mo_write_json(path, j, since, err);
  json_decref(j);
  return st;
}

static int bench_problem(bench_ctx *B, int p, json_t *cache, mo_error *err) {
  const char *name = search_problems[p];
  char path[4096];
  snprintf(path, sizeof path, "%s/%s.json", B->problems, name);
  mo_problem *P = NULL;
  int st = mo_problem_load(path, MO_PROBLEM_OPTIMIZE, &P, err);
  if (st != MO_OK) return st;
  long budget = P->set.max_total_evals > 0 ? P->set.max_total_evals : 8L * P->design.ncomb * P->set.max_evals;
  double ref = NAN;
  st = reference(B, name, P, budget, cache, &ref, err);
  json_t *rc = json_object_get(json_object_get(cache, name), "combination");
  char refcomb[256];
  snprintf(refcomb, sizeof refcomb, "%s", rc && json_is_string(rc) && P->design.ncat ? json_string_value(rc) : "");
  int seeds = B->seeds;
  run_out (*o)[MAX_SEEDS] = calloc(NSTRAT, sizeof *o);
  if (!o && st == MO_OK) st = mo_fail(err, MO_ENOMEM, "out of memory");
  for (int i = 0; st == MO_OK && i < seeds; ++i)
    for (int s = 0; st == MO_OK && s < NSTRAT; ++s) {
      mo_opt_result *R = NULL;
      mo_error e2;
      int rs = run_one(P, &strats[s], budget, (unsigned)(i + 1), &R, &e2);
      if (rs == MO_EARG) continue; /* the strategy does not apply (e.g. MLSL with constraints) */
      if (rs != MO_OK) {
        st = rs;
        *err = e2;
        break;
      }
      run_out *u = &o[s][i];
      u->ok = 1;
      u->wall = R->wall_s;
      if (profile(P, R, budget, u) != MO_OK) st = mo_fail(err, MO_ENOMEM, "out of memory");
      if (R->best >= 0) mo_opt_comb_label(P, R->task[R->best].comb, u->comb, sizeof u->comb);
      printf("%-22s %-26s seed %d: best %.6g (%s), %ld evaluations, %.1f s\n", name, strats[s].label, i + 1, u->best, u->comb,
             u->evals, u->wall);
      fflush(stdout);
      mo_opt_result_free(R);
    }
  /* a run better than the reference is the new best known */
  int beaten = 0;
  for (int s = 0; st == MO_OK && s < NSTRAT; ++s)
    for (int i = 0; i < seeds; ++i)
      if (o[s][i].ok && isfinite(o[s][i].best) && dbetter(P, o[s][i].best, ref)) {
        beaten = 1;
        ref = o[s][i].best;
        snprintf(refcomb, sizeof refcomb, "%s", P->design.ncat ? o[s][i].comb : "");
      }
  for (int s = 0; st == MO_OK && s < NSTRAT; ++s)
    for (int i = 0; i < seeds; ++i)
      if (o[s][i].ok) o[s][i].reach = reach_of(P, &o[s][i], ref);
  json_t *how = json_object_get(json_object_get(cache, name), "search");
  char refhow[300];
  snprintf(refhow, sizeof refhow, "%s%s", how && json_is_string(how) ? json_string_value(how) : "?", beaten ? "; beaten by a run here" : "");
  long reach[NSTRAT] = {0}, reach_mean[NSTRAT] = {0};
  mo_strbuf sec = {0};
  if (st == MO_OK) table(&sec, name, P, budget, o, seeds, ref, refcomb, refhow, reach, reach_mean);
  if (st == MO_OK) st = write_profiles(B, name, P, budget, o, seeds, ref, err);
  if (st == MO_OK) st = write_section(B, name, &sec, reach, reach_mean, err);
  mo_sb_free(&sec);
  for (int s = 0; o && s < NSTRAT; ++s)
    for (int i = 0; i < seeds; ++i) free(o[s][i].trace);
  free(o);
  mo_problem_free(P);
  return st;
}

/* search.md: the sections of every problem benchmarked so far (this run or an earlier one), and the winner over them. */
static int assemble(bench_ctx *B, mo_error *err) {
  long reach_sum[NSTRAT] = {0}, mean_sum[NSTRAT] = {0};
  int nin = 0;
  char in[512] = "";
  mo_sb_printf(&B->md, "## Search strategies at one budget (`morpho bench search`)\n\n"
                       "Best so far against evaluations, in the order each search spends them; the best known value is "
                       "the best of a long reference search (the race strategy with several times the budget, cached in "
                       "`results/bench/search-reference.json`) and of every run here. \"Reach\" means within %.1f %% of "
                       "it (least squares: f within %g of it).\n\n",
               100.0 * REACH_REL, REACH_LSQ);
  for (int p = 0; p < NPROB; ++p) {
    char path[4096];
    snprintf(path, sizeof path, "%s/search-%s.json", B->out, search_problems[p]);
    json_t *j = json_load_file(path, 0, NULL);
    snprintf(path, sizeof path, "%s/search-%s.md", B->out, search_problems[p]);
    FILE *f = fopen(path, "rb");
    json_t *a = json_object_get(j, "reach_median_evaluations"), *b = json_object_get(j, "reach_mean_evaluations");
    if (f && json_array_size(a) == NSTRAT && json_array_size(b) == NSTRAT) {
      char buf[4096];
      size_t n;
      while ((n = fread(buf, 1, sizeof buf, f)) > 0) mo_sb_printf(&B->md, "%.*s", (int)n, buf);
      for (int s = 0; s < NSTRAT; ++s) reach_sum[s] += (long)json_integer_value(json_array_get(a, (size_t)s));
      for (int s = 0; s < NSTRAT; ++s) mean_sum[s] += (long)json_integer_value(json_array_get(b, (size_t)s));
      snprintf(in + strlen(in), sizeof in - strlen(in), "%s%s", nin++ ? ", " : "", search_problems[p]);
    }
    if (f) fclose(f);
    json_decref(j);
  }
  mo_sb_printf(&B->md, "The seed rotates the Sobol starts of the multistart strategies (race, fixed) and seeds the "
                       "stochastic algorithms (GN_CRS2_LM, GN_ISRES). MLSL's low-discrepancy points do not depend on it "
                       "(NLopt draws them itself), so for MLSL the seeds repeat one run and its band is empty.\n\n");
  if (nin) {
    int win = 0;
    for (int s = 1; s < NSTRAT; ++s)
      if (mean_sum[s] < mean_sum[win] || (mean_sum[s] == mean_sum[win] && reach_sum[s] < reach_sum[win])) win = s;
    mo_sb_printf(&B->md, "Fastest to the best known over %s: the evaluations a strategy needs to come within reach of it, "
                         "a seed that never does counting twice the budget (as does a problem the strategy does not "
                         "apply to), averaged over the seeds and summed over the problems, so that a strategy that "
                         "misses on one seed pays for it (the median over seeds, summed, in brackets):", in);
    for (int s = 0; s < NSTRAT; ++s)
      mo_sb_printf(&B->md, "%s %s %ld (%ld)", s ? "," : "", strats[s].label, mean_sum[s], reach_sum[s]);
    mo_sb_printf(&B->md, ". Winner: **%s**.\n\n", strats[win].label);
  }
  char path[4096];
  snprintf(path, sizeof path, "%s/search.md", B->out);
  return B->md.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_write_file(path, B->md.s, B->md.n, err);
}

int mo_bench_search(bench_ctx *B, mo_error *err) {
  if (B->seeds <= 0) B->seeds = B->quick ? 2 : 3;
  if (B->seeds > MAX_SEEDS) B->seeds = MAX_SEEDS;
  char path[4096];
  snprintf(path, sizeof path, "%s/search-reference.json", B->out);
  json_t *cache = json_load_file(path, 0, NULL);
  if (!cache || !json_is_object(cache)) {
    json_decref(cache);
    cache = json_object();
  }
  int st = MO_OK, found = B->assemble_only;
  for (int p = 0; st == MO_OK && !B->assemble_only && p < NPROB; ++p) {
    if (B->only && strcmp(B->only, search_problems[p])) continue;
    found = 1;
    st = bench_problem(B, p, cache, err);
  }
  json_decref(cache);
  if (st == MO_OK && !found)
    st = mo_fail(err, MO_EARG, "--problem %s: not one of opt-waveform-area, opt-waveform-flow, opt-metachrony-phase", B->only);
  return st == MO_OK ? assemble(B, err) : st;
}
