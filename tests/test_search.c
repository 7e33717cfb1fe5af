/*
 * test_search.c: the search strategy (design/race.h) and conductance
 * variables (design/design.h).
 *
 * Racing on synthetic categorical problems: each combination has basins
 * (local optima with known objectives and volumes); a start lands in a
 * basin drawn from a seeded generator, which plays the local search.
 *   - a winner far ahead of every other combination is never dropped and
 *     ends as the leader, over many seeds;
 *   - two leaders whose best basins are 0.1 % apart (within MO_RACE_CLOSE_REL)
 *     both race to the end (1000 starts in all), over many seeds.
 * Stopping rule: a unimodal combination settles after a few starts (8); one
 * with K = 12 equal basins does not settle before it has found at least
 * K - 1 of them.  On the real optimizer, the analytic RC problem (one basin)
 * stops by the rule.
 * Conductance: the laminar metrics are the same at one conductance reached
 * by two different bore/length pairs (keep length, keep diameter), within
 * the solver's tolerance; the search finds the analytic optimum G*; its
 * best-scene.json, simulated again, gives the reported objective; a Darcy
 * restrictor is refused.  Determinism: optimum.json and history.csv are the
 * same bytes with 1 and 2 threads.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "design/optimize.h"
#include "design/problem.h"
#include "design/race.h"
#include "run/run.h"
#include "testutil.h"

/* ---- synthetic problems --------------------------------------------------------- */

#define MAX_BASINS 16

typedef struct synth {
  int ncomb;
  int nb[8];                 /* basins per combination */
  double f[8][MAX_BASINS];   /* their objectives */
  double p[8][MAX_BASINS];   /* their volumes (sum 1) */
} synth;

static unsigned long lcg(unsigned long *s) {
  *s = *s * 6364136223846793005UL + 1442695040888963407UL;
  return *s >> 33;
}

static double uniform(unsigned long *s) { return (double)lcg(s) / 2147483648.0; }

/* One start of combination c: the basin it falls in. */
static double local_search(const synth *S, int c, unsigned long *rng) {
  double u = uniform(rng), acc = 0.0;
  for (int b = 0; b < S->nb[c]; ++b) {
    acc += S->p[c][b];
    if (u < acc) return S->f[c][b];
  }
  return S->f[c][S->nb[c] - 1];
}

/* Race S to the end (or max_starts in total); returns the leader. */
static int race(const synth *S, unsigned long seed, int max_starts, mo_race *r) {
  unsigned long rng = seed * 2654435761UL + 1;
  int plan[8], total = 0;
  mo_race_make(r, S->ncomb, 0);
  while (total < max_starts && mo_race_next(r, plan) > 0)
    for (int c = 0; c < S->ncomb; ++c)
      for (int k = 0; k < plan[c]; ++k, ++total) mo_race_add(r, c, local_search(S, c, &rng));
  int lead = 0;
  for (int c = 1; c < S->ncomb; ++c)
    if (r->c[c].best < r->c[lead].best) lead = c;
  return lead;
}

/* Eight combinations of 5 basins each between -5 and -1 (rugged); combination w better. */
static void rugged(synth *S, unsigned long seed) {
  unsigned long rng = seed;
  S->ncomb = 8;
  for (int c = 0; c < 8; ++c) {
    S->nb[c] = 5;
    for (int b = 0; b < 5; ++b) {
      S->f[c][b] = -1.0 - 4.0 * uniform(&rng);
      S->p[c][b] = 0.2;
    }
  }
}

static void far_ahead_winner(void) {
  int kept = 0, led = 0, dropped_others = 0;
  const int seeds = 50, w = 5;
  for (int s = 0; s < seeds; ++s) {
    synth S;
    rugged(&S, (unsigned long)s + 100);
    for (int b = 0; b < 5; ++b) S.f[w][b] = -8.0 - b; /* every basin of w beats every other combination */
    mo_race r;
    int lead = race(&S, (unsigned long)s, 400, &r);
    kept += r.c[w].state != MO_RACE_DROPPED;
    led += lead == w;
    for (int c = 0; c < 8; ++c) dropped_others += c != w && r.c[c].state == MO_RACE_DROPPED;
    mo_race_free(&r);
  }
  printf("far-ahead winner: kept in %d of %d seeds, leader in %d; %d others dropped\n", kept, seeds, led, dropped_others);
  CHECK(kept == seeds);
  CHECK(led == seeds);
  CHECK(dropped_others == 7 * seeds); /* and the race did drop the rest */
}

static void close_leaders(void) {
  int both = 0;
  const int seeds = 50;
  for (int s = 0; s < seeds; ++s) {
    synth S;
    rugged(&S, (unsigned long)s + 1000);
    /* two leaders whose best basins (half the volume) are 0.1 % apart, with
     * four lesser basins each, still ahead of every other combination */
    int lead[2] = {2, 6};
    for (int i = 0; i < 2; ++i) {
      int c = lead[i];
      S.nb[c] = 5;
      S.f[c][0] = -6.0 - 0.006 * i;
      S.p[c][0] = 0.5;
      for (int b = 1; b < 5; ++b) {
        S.f[c][b] = -5.4 - 0.1 * b;
        S.p[c][b] = 0.125;
      }
    }
    mo_race r;
    race(&S, (unsigned long)s, 1000, &r);
    both += r.c[2].state != MO_RACE_DROPPED && r.c[6].state != MO_RACE_DROPPED;
    mo_race_free(&r);
  }
  printf("close leaders: both kept to the end in %d of %d seeds\n", both, seeds);
  CHECK(both == seeds);
}

static void stopping_rule(void) {
  synth S = {1, {1}, {{-3.0}}, {{1.0}}};
  mo_race r;
  race(&S, 1, 10000, &r);
  printf("unimodal: settled after %d starts (%d basin)\n", r.c[0].starts, r.c[0].nbasin);
  CHECK(r.c[0].state == MO_RACE_SETTLED);
  CHECK(r.c[0].starts <= 8 && r.c[0].nbasin == 1);
  mo_race_free(&r);
  const int K = 12, seeds = 20;
  int early = 0, minstarts = 1 << 30;
  for (int s = 0; s < seeds; ++s) {
    synth M = {1, {K}, {{0}}, {{0}}};
    for (int b = 0; b < K; ++b) {
      M.f[0][b] = -1.0 - 0.1 * b;
      M.p[0][b] = 1.0 / K;
    }
    race(&M, (unsigned long)s + 7, 100000, &r);
    CHECK(r.c[0].state == MO_RACE_SETTLED);
    early += r.c[0].nbasin < K - 1;
    if (r.c[0].starts < minstarts) minstarts = r.c[0].starts;
    mo_race_free(&r);
  }
  printf("%d equal basins: settled early (before %d found) in %d of %d seeds; fewest starts %d\n", K, K - 1, early, seeds,
         minstarts);
  CHECK(early == 0);
  CHECK(minstarts >= 3 * K);
  CHECK(mo_race_unfound_volume(7, 1) <= MO_RACE_UNFOUND_VOLUME && mo_race_unfound_volume(6, 1) > MO_RACE_UNFOUND_VOLUME);
}

/* ---- the optimizer ------------------------------------------------------------------- */

static const char *data(const char *name) {
  static char path[4096];
  snprintf(path, sizeof path, "%s/tests/data/%s", getenv("MORPHO_SOURCE"), name);
  return path;
}

/* Read a file into a new string. */
static char *slurp(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  rewind(f);
  char *s = malloc((size_t)n + 1);
  if (s && fread(s, 1, (size_t)n, f) != (size_t)n) n = 0;
  if (s) s[n] = '\0';
  fclose(f);
  *len = (size_t)n;
  return s;
}

/* The conductance problem with "keep" replaced (text edit of the file). */
static mo_problem *conductance_problem(const char *keep, mo_error *err) {
  size_t n;
  char *s = slurp(data("opt-conductance.json"), &n);
  if (!s) return NULL;
  char *k = strstr(s, "\"keep\": \"length\"");
  mo_problem *P = NULL;
  if (k) {
    char *t = malloc(n + 64);
    snprintf(t, n + 64, "%.*s%s%s", (int)(k - s), s, keep, k + strlen("\"keep\": \"length\""));
    if (mo_problem_parse(t, strlen(t), data("opt-conductance.json"), MO_PROBLEM_OPTIMIZE, &P, err) != MO_OK) P = NULL;
    free(t);
  }
  free(s);
  return P;
}

static void ridge(void) {
  mo_error err;
  mo_problem *A = conductance_problem("\"keep\": \"length\"", &err), *B = conductance_problem("\"keep\": \"diameter\"", &err);
  CHECK(A && B);
  if (!A || !B) goto out;
  mo_evaluator *EA = NULL, *EB = NULL;
  CHECK_OK(mo_evaluator_make(A, &EA, &err), err);
  CHECK_OK(mo_evaluator_make(B, &EB, &err), err);
  double Gs[] = {3e-11, 1e-10, 4e-10};
  for (int i = 0; i < 3; ++i) {
    mo_eval a, b;
    CHECK_OK(mo_evaluate(EA, 0, &Gs[i], &a), err);
    CHECK_OK(mo_evaluate(EB, 0, &Gs[i], &b), err);
    double da, La, db, Lb;
    mo_var_geometry(&A->design.var[0], Gs[i], &da, &La);
    mo_var_geometry(&B->design.var[0], Gs[i], &db, &Lb);
    printf("G %.1e: bore %.4g mm x %.4g mm and %.4g mm x %.4g mm: phase %.9f and %.9f pi\n", Gs[i], da * 1e3, La * 1e3,
           db * 1e3, Lb * 1e3, a.metric[MO_METRIC_phase_inflation_rad] / M_PI, b.metric[MO_METRIC_phase_inflation_rad] / M_PI);
    CHECK(a.ok && b.ok);
    CHECK(fabs(La - Lb) > 1e-3 * La); /* two different points of the ridge */
    CHECK_CLOSE(M_PI * pow(da, 4) / (128.0 * 0.1 * La), Gs[i], 1e-12, 0.0);
    CHECK_CLOSE(M_PI * pow(db, 4) / (128.0 * 0.1 * Lb), Gs[i], 1e-12, 0.0);
    /* same conductance, same dynamics: equal to the solver's tolerance (rtol 1e-9 in the scene).  The phase is
     * 2 pi delay / T, and a crossing time is good to some 10 rtol of the period whatever the method (the default
     * picks an explicit one here): 2 pi x 1e-8 rad absolute */
    CHECK_CLOSE(a.metric[MO_METRIC_phase_inflation_rad], b.metric[MO_METRIC_phase_inflation_rad], 1e-6, 2.0 * M_PI * 1e-8);
    CHECK_CLOSE(a.metric[MO_METRIC_stroke_ratio], b.metric[MO_METRIC_stroke_ratio], 1e-6, 1e-12);
  }
  mo_evaluator_free(EA);
  mo_evaluator_free(EB);
out:
  mo_problem_free(A);
  mo_problem_free(B);
}

/* The search: the analytic optimum, stopped by the rule; best-scene.json reproduces it; 1 = 2 threads. */
static void conductance_search(void) {
  mo_error err;
  mo_problem *P = NULL;
  CHECK_OK(mo_problem_load(data("opt-conductance.json"), MO_PROBLEM_OPTIMIZE, &P, &err), err);
  if (!P) return;
  const char *dirs[2] = {"cond-1thread", "cond-2threads"};
  double Gstar = log(2.0) / (0.2 * 1e11), freported = NAN;
  for (int k = 0; k < 2; ++k) {
    mo_optimize_options o = mo_default_optimize_options();
    o.threads = k + 1;
    mo_opt_result *R = NULL;
    CHECK_OK(mo_optimize(P, &o, &R, &err), err);
    if (!R || R->best < 0) continue;
    const mo_task_result *T = &R->task[R->best];
    printf("conductance search, %d thread(s): G/G* - 1 = %+.2e, f = %.2e, %d starts, stop: %s\n", k + 1,
           T->x_best[0] / Gstar - 1.0, T->f_best, R->ntask, mo_stop_name(R->stop));
    CHECK(fabs(T->x_best[0] / Gstar - 1.0) < 1e-3);
    CHECK(R->stop == MO_STOP_RULE);
    CHECK(R->ntask <= 8);
    freported = T->best.metric[MO_METRIC_phase_inflation_rad];
    CHECK_OK(mo_opt_write_files(P, R, dirs[k], 0, NULL, &err), err);
    mo_opt_result_free(R);
  }
  mo_problem_free(P);
  size_t na, nb;
  char *a = slurp("cond-1thread/optimum.json", &na), *b = slurp("cond-2threads/optimum.json", &nb);
  CHECK(a && b && na == nb && !memcmp(a, b, na));
  free(a);
  free(b);
  a = slurp("cond-1thread/history.csv", &na);
  b = slurp("cond-2threads/history.csv", &nb);
  CHECK(a && b && na > 100 && na == nb && !memcmp(a, b, na));
  free(a);
  free(b);
  /* best-scene.json: a physical bore and length that give the reported phase */
  mo_run r;
  mo_run_opts ro = mo_run_opts_default();
  CHECK_OK(mo_run_load(&r, "cond-1thread/best-scene.json", &ro, &err), err);
  CHECK_OK(mo_simulate(r.model, r.data, &err), err);
  mo_metrics *mt = NULL;
  CHECK_OK(mo_metrics_compute(r.model, r.data, &mt, &err), err);
  double again = mo_metric_get(MO_METRIC_phase_inflation_rad, r.model, r.data, mt);
  printf("best-scene.json: phase %.12f pi, reported %.12f pi\n", again / M_PI, freported / M_PI);
  /* best-scene.json holds 12 significant digits of the bore: agreement to the solver's rtol 1e-9 */
  CHECK_CLOSE(again, freported, 1e-9, 0.0);
  mo_metrics_free(mt);
  mo_run_free(&r);
}

static void darcy_refused(void) {
  size_t n;
  char *s = slurp(data("opt-conductance.json"), &n);
  char *l = s ? strstr(s, "\"law\": \"laminar\"") : NULL;
  CHECK(l != NULL);
  if (!l) {
    free(s);
    return;
  }
  memcpy(l, "\"law\": \"darcy\"  ", strlen("\"law\": \"laminar\""));
  mo_problem *P = NULL;
  mo_error err;
  int st = mo_problem_parse(s, n, data("opt-conductance.json"), MO_PROBLEM_OPTIMIZE, &P, &err);
  printf("darcy: %s\n", err.msg);
  CHECK(st == MO_ESCENE && strstr(err.msg, "laminar") && strstr(err.msg, "variables[0].conductance"));
  mo_problem_free(P);
  free(s);
}

int main(void) {
  far_ahead_winner();
  close_leaders();
  stopping_rule();
  ridge();
  conductance_search();
  darcy_refused();
  TEST_MAIN_END();
}
