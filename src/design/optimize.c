/*
 * design/optimize.c: NLopt multistart over worker threads (method in
 * design/optimize.h) and its files.
 */
#include "design/optimize.h"

#include <gsl/gsl_qrng.h>
#include <limits.h>
#include <math.h>
#include <nlopt.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "base/clock.h"
#include "base/fsutil.h"
#include "base/jsonpath.h"
#include "base/outset.h"
#include "base/hooks.h"
#include "base/strbuf.h"
#include "design/algorithm.h"
#include "design/tasks.h"
#include "report/plot.h"
#include "report/summary.h"

mo_optimize_options mo_default_optimize_options(void) {
  mo_optimize_options o;
  memset(&o, 0, sizeof o);
  o.threads = 2;
  o.hooks = mo_default_hooks();
  return o;
}

void mo_opt_result_free(mo_opt_result *r) {
  if (!r) return;
  for (int i = 0; i < r->ntask; ++i) {
    free(r->task[i].u0);
    free(r->task[i].x_best);
    free(r->task[i].hf);
    free(r->task[i].hx);
    free(r->task[i].hv);
  }
  free(r->task);
  mo_race_free(&r->race);
  free(r);
}

static const char *const strategy_names[MO_STRATEGY_COUNT + 1] = {
#define MO_STRATEGY_NAME(id, name) name,
    MO_STRATEGY_LIST(MO_STRATEGY_NAME) NULL
#undef MO_STRATEGY_NAME
};

int mo_strategy_parse(const char *name) {
  for (int i = 0; name && i < MO_STRATEGY_COUNT; ++i)
    if (!strcmp(name, strategy_names[i])) return i;
  return -1;
}

const char *mo_strategy_name(int s) { return s >= 0 && s < MO_STRATEGY_COUNT ? strategy_names[s] : "?"; }

const char *const *mo_strategy_name_list(void) { return strategy_names; }

const char *mo_stop_name(mo_stop_reason s) {
  static const char *const names[] = {
#define MO_STOP_NAME(id, name, what) name,
      MO_STOP_LIST(MO_STOP_NAME)
#undef MO_STOP_NAME
  };
  return names[s];
}

static const char *stop_text(mo_stop_reason s) {
  static const char *const texts[] = {
#define MO_STOP_TEXT(id, name, what) what,
      MO_STOP_LIST(MO_STOP_TEXT)
#undef MO_STOP_TEXT
  };
  return texts[s];
}

/* ---- the search --------------------------------------------------------------- */

#define MAX_WORKERS 64
/* GSL's Sobol generator supports at most 40 dimensions (gsl_qrng_sobol). */
#define MAX_SOBOL_DIM 40

typedef struct search {
  const mo_problem *P;
  const mo_optimize_options *o;
  mo_opt_result *R;
  int alg, local, auglag;  /* design/algorithm.h ids; auglag: wrap in NLopt's AUGLAG */
  int max_evals;           /* per start */
  gsl_qrng *sobol;         /* start points, drawn as rounds need them */
  double *pts;             /* start k's scaled point at pts + k n */
  int npts;
  double shift[MAX_SOBOL_DIM]; /* the seed's Cranley-Patterson shift of the Sobol points */
  double deadline;         /* monotonic time, or INFINITY */
  double t0;
  atomic_long evals[MAX_WORKERS];
  atomic_int tasks_done;
  _Atomic double best[MAX_WORKERS];
  atomic_long evals_in;    /* evaluations and best feasible objective of the tasks */
  _Atomic double best_in;  /* read back on rank 0 (see count_unpacked) */
  atomic_int timed_out;
  mo_ticker ticker;        /* paces progress calls */
  int batch_first;         /* task number of the batch's first task */
  mo_journal *journal;     /* the search's task journal (NULL: none) */
} search;

typedef struct worker {
  search *S;
  int id;
  mo_evaluator *E;
  nlopt_opt opt;
  mo_task_result *cur; /* task being run */
  double *x;           /* physical point scratch */
  double *ulast;       /* memo: last evaluated scaled point */
  int memo;
  mo_eval last;
  struct cctx {
    struct worker *w;
    int k;
  } cc[MO_MAX_CONS];
  int stop_status;     /* MO_EINTERRUPTED / internal error seen in a callback */
} worker;

static double violation(const mo_problem *P, const mo_eval *e) { return mo_eval_violation(P, e); }

/* Is a better than b: feasible beats infeasible, then lower f (lower violation if both infeasible). */
static int better(double fa, double va, double fb, double vb) {
  int fa_ok = va <= MO_FEASIBILITY_TOL, fb_ok = vb <= MO_FEASIBILITY_TOL;
  if (fa_ok != fb_ok) return fa_ok;
  if (!fa_ok) return va < vb;
  return fa < fb;
}

static int evaluate_u(worker *w, const double *u) {
  search *S = w->S;
  const mo_problem *P = S->P;
  int n = P->design.ncont;
  if (w->memo && (n == 0 || !memcmp(u, w->ulast, (size_t)n * sizeof *u))) return MO_OK;
  for (int k = 0; k < n; ++k) w->x[k] = mo_var_unscale(&P->design.var[P->design.cont[k]], u[k]);
  int st = mo_evaluate(w->E, w->cur->comb, w->x, &w->last);
  if (st != MO_OK) return st;
  if (n > 0) memcpy(w->ulast, u, (size_t)n * sizeof *u);
  w->memo = 1;
  mo_task_result *t = w->cur;
  t->evals++;
  if (!w->last.ok) t->failures++;
  atomic_fetch_add_explicit(&S->evals[w->id], 1, memory_order_relaxed);
  if (t->nhist == t->hcap) {
    int nc = t->hcap ? 2 * t->hcap : 64;
    double *nf = realloc(t->hf, (size_t)nc * sizeof *nf);
    if (nf) t->hf = nf;
    double *nx = realloc(t->hx, (size_t)nc * (size_t)(n > 0 ? n : 1) * sizeof *nx);
    if (nx) t->hx = nx;
    double *nv = realloc(t->hv, (size_t)nc * sizeof *nv);
    if (nv) t->hv = nv;
    if (!nf || !nx || !nv) return MO_ENOMEM;
    t->hcap = nc;
  }
  double v = violation(P, &w->last);
  t->hf[t->nhist] = w->last.f;
  t->hv[t->nhist] = v;
  if (n > 0) memcpy(t->hx + (size_t)t->nhist * n, w->x, (size_t)n * sizeof *w->x);
  t->nhist++;
  if (t->evals == 1 || better(w->last.f, v, t->f_best, t->viol_best)) {
    t->f_best = w->last.f;
    t->viol_best = v;
    t->best = w->last;
    if (n > 0) memcpy(t->x_best, w->x, (size_t)n * sizeof *w->x);
    double cur = atomic_load_explicit(&S->best[w->id], memory_order_relaxed);
    if (v <= MO_FEASIBILITY_TOL && w->last.f < cur) atomic_store_explicit(&S->best[w->id], w->last.f, memory_order_relaxed);
  }
  return MO_OK;
}

static int must_stop(worker *w) {
  search *S = w->S;
  if (mo_stop_requested(&S->o->hooks)) {
    w->stop_status = MO_EINTERRUPTED;
    return 1;
  }
  if (mo_now_s() > S->deadline) {
    atomic_store(&S->timed_out, 1);
    return 1;
  }
  return w->cur->evals >= w->cur->cap || w->stop_status != MO_OK;
}

static double nl_obj(unsigned n, const double *u, double *grad, void *data) {
  (void)n;
  (void)grad;
  worker *w = data;
  if (must_stop(w)) {
    nlopt_force_stop(w->opt);
    return MO_PENALTY;
  }
  int st = evaluate_u(w, u);
  if (st != MO_OK) {
    if (w->stop_status == MO_OK) w->stop_status = st;
    nlopt_force_stop(w->opt);
    return MO_PENALTY;
  }
  return w->last.f;
}

static double nl_con(unsigned n, const double *u, double *grad, void *data) {
  (void)n;
  (void)grad;
  struct cctx *c = data;
  worker *w = c->w;
  if (w->stop_status != MO_OK) return MO_PENALTY;
  int st = evaluate_u(w, u);
  if (st != MO_OK) {
    if (w->stop_status == MO_OK) w->stop_status = st;
    nlopt_force_stop(w->opt);
    return MO_PENALTY;
  }
  return w->last.c[c->k];
}

static int make_opt(worker *w, mo_error *err) {
  search *S = w->S;
  const mo_problem *P = S->P;
  unsigned n = (unsigned)P->design.ncont;
  if (n == 0) return MO_OK;
  const mo_opt_settings *s = &P->set;
  const mo_algorithm *alg = mo_algorithm_get(S->alg);
  int mlsl = S->alg == MO_ALG_GN_MLSL_LDS;
  w->opt = nlopt_create(S->auglag ? NLOPT_AUGLAG : alg->nlopt, n);
  if (!w->opt) return mo_fail(err, MO_ENOMEM, "nlopt_create failed");
  if (S->auglag || mlsl) {
    /* AUGLAG runs the chosen algorithm inside; MLSL runs the local one */
    nlopt_opt inner = nlopt_create(mo_algorithm_get(S->auglag ? S->alg : S->local)->nlopt, n);
    if (!inner) return mo_fail(err, MO_ENOMEM, "nlopt_create failed");
    int bad = nlopt_set_xtol_rel(inner, s->xtol_rel) < 0 || nlopt_set_ftol_rel(inner, s->ftol_rel) < 0 ||
              nlopt_set_initial_step1(inner, s->initial_step) < 0;
    if (mlsl && nlopt_set_maxeval(inner, S->max_evals / 4 > 10 ? S->max_evals / 4 : 10) < 0) bad = 1;
    if (bad || nlopt_set_local_optimizer(w->opt, inner) < 0) {
      nlopt_destroy(inner);
      return mo_fail(err, MO_EINTERNAL, "NLopt rejected the local optimizer settings");
    }
    nlopt_destroy(inner); /* NLopt keeps its own copy */
  }
  int bad = nlopt_set_lower_bounds1(w->opt, 0.0) < 0 || nlopt_set_upper_bounds1(w->opt, 1.0) < 0 ||
            nlopt_set_min_objective(w->opt, nl_obj, w) < 0 || nlopt_set_maxeval(w->opt, S->max_evals) < 0 ||
            nlopt_set_xtol_rel(w->opt, s->xtol_rel) < 0 || nlopt_set_ftol_rel(w->opt, s->ftol_rel) < 0;
  if (!bad && (S->auglag || !alg->global)) bad = nlopt_set_initial_step1(w->opt, s->initial_step) < 0;
  for (int k = 0; !bad && k < P->obj.ncons; ++k) {
    w->cc[k].w = w;
    w->cc[k].k = k;
    bad = nlopt_add_inequality_constraint(w->opt, nl_con, &w->cc[k], 1e-8) < 0;
  }
  if (bad) return mo_fail(err, MO_EINTERNAL, "NLopt rejected the settings: %s", nlopt_get_errmsg(w->opt) ? nlopt_get_errmsg(w->opt) : "?");
  return MO_OK;
}

static int w_init(void *user, int id, void **ctx, mo_error *err) {
  search *S = user;
  worker *w = calloc(1, sizeof *w);
  if (!w) return mo_fail(err, MO_ENOMEM, "out of memory");
  *ctx = w;
  w->S = S;
  w->id = id;
  int n = S->P->design.ncont;
  w->x = calloc((size_t)(n + 1), sizeof *w->x);
  w->ulast = calloc((size_t)(n + 1), sizeof *w->ulast);
  if (!w->x || !w->ulast) return mo_fail(err, MO_ENOMEM, "out of memory");
  int st = mo_evaluator_make(S->P, &w->E, err);
  if (st != MO_OK) return st;
  w->E->interrupt = S->o->hooks.interrupt;
  return make_opt(w, err);
}

static void w_fini(void *user, void *ctx) {
  (void)user;
  worker *w = ctx;
  if (!w) return;
  if (w->opt) nlopt_destroy(w->opt);
  mo_evaluator_free(w->E);
  free(w->x);
  free(w->ulast);
  free(w);
}

static int w_task(void *user, void *ctx, int task, mo_error *err) {
  search *S = user;
  worker *w = ctx;
  const mo_problem *P = S->P;
  task += S->batch_first;
  mo_task_result *t = &S->R->task[task];
  int n = P->design.ncont;
  w->cur = t;
  w->memo = 0;
  w->stop_status = MO_OK;
  t->f_best = MO_PENALTY;
  t->viol_best = INFINITY;
  if (mo_stop_requested(&S->o->hooks)) return MO_EINTERRUPTED; /* not run */
  t->ran = 1;
  double tstart = mo_now_s();
  if (n == 0) {
    int st = evaluate_u(w, NULL);
    if (st == MO_EINTERRUPTED) {
      t->ran = 0;
      return st;
    }
    if (st != MO_OK) return mo_fail(err, st, "evaluation failed: %s", mo_strerror(st));
    t->nlopt_code = 0;
  } else {
    nlopt_srand(S->R->seed + (unsigned long)task); /* per-thread generator */
    double *u = calloc((size_t)n, sizeof *u);
    if (!u) return mo_fail(err, MO_ENOMEM, "out of memory");
    memcpy(u, t->u0, (size_t)n * sizeof *u);
    if (isfinite(S->deadline)) nlopt_set_maxtime(w->opt, fmax(S->deadline - mo_now_s(), 1e-3));
    double fmin = 0.0;
    t->nlopt_code = (int)nlopt_optimize(w->opt, u, &fmin);
    free(u);
    if (t->nlopt_code == NLOPT_OUT_OF_MEMORY && w->stop_status == MO_OK) w->stop_status = MO_ENOMEM; /* not a finished start */
    if (w->stop_status == MO_EINTERRUPTED) {
      /* keep what it found: the best so far is still valid */
    } else if (w->stop_status != MO_OK) {
      return mo_fail(err, w->stop_status, "evaluation failed: %s", mo_strerror(w->stop_status));
    }
  }
  t->wall_s = mo_now_s() - tstart;
  atomic_fetch_add(&S->tasks_done, 1);
  /* a run cut short is kept but not journaled: a resume runs it again */
  int partial = w->stop_status == MO_EINTERRUPTED || t->nlopt_code == NLOPT_MAXTIME_REACHED ||
                (t->nlopt_code == NLOPT_FORCED_STOP && atomic_load(&S->timed_out));
  return partial ? MO_EINTERRUPTED : MO_OK;
}

/* A task's record (design/tasks.h): its design, evaluation and history. */
static void w_pack(void *user, int task, mo_strbuf *b) {
  search *S = user;
  const mo_task_result *t = &S->R->task[task + S->batch_first];
  int n = S->R->ncont;
  mo_rec_int(b, t->ran);
  mo_rec_int(b, t->nlopt_code);
  mo_rec_int(b, t->evals);
  mo_rec_int(b, t->failures);
  mo_rec_dbl(b, t->f_best);
  mo_rec_dbl(b, t->viol_best);
  mo_rec_dbl(b, t->wall_s);
  mo_rec_dbls(b, t->x_best, n);
  mo_rec_eval(b, &t->best);
  mo_rec_int(b, t->nhist);
  mo_rec_dbls(b, t->hf, t->nhist);
  mo_rec_dbls(b, t->hv, t->nhist);
  mo_rec_dbls(b, t->hx, t->nhist * n);
}

/* Add a task read back to the progress counts.  Rank 0 reads back only
 * tasks it did not run (the journal's, other ranks' results), so each is
 * counted once; the other ranks read back every task after the batch,
 * their own included, and report no progress, so they count nothing. */
static void count_unpacked(search *S, const mo_task_result *t) {
  if (mo_dist_rank() != 0) return;
  atomic_fetch_add(&S->tasks_done, 1);
  atomic_fetch_add_explicit(&S->evals_in, t->evals, memory_order_relaxed);
  double cur = atomic_load_explicit(&S->best_in, memory_order_relaxed);
  if (t->ran && t->evals > 0 && t->viol_best <= MO_FEASIBILITY_TOL && t->f_best < cur)
    atomic_store_explicit(&S->best_in, t->f_best, memory_order_relaxed);
}

static int w_unpack(void *user, int task, const char *rec) {
  search *S = user;
  mo_task_result *t = &S->R->task[task + S->batch_first];
  int n = S->R->ncont;
  mo_rec_in in = {rec, 0};
  t->ran = (int)mo_rec_get_int(&in);
  t->nlopt_code = (int)mo_rec_get_int(&in);
  t->evals = mo_rec_get_int(&in);
  t->failures = mo_rec_get_int(&in);
  t->f_best = mo_rec_get_dbl(&in);
  t->viol_best = mo_rec_get_dbl(&in);
  t->wall_s = mo_rec_get_dbl(&in);
  mo_rec_get_dbls(&in, t->x_best, n);
  mo_rec_get_eval(&in, &t->best);
  long nh = mo_rec_get_int(&in);
  if (in.bad || nh < 0 || nh > INT_MAX / (n + 1)) return -1;
  double *hf = realloc(t->hf, (size_t)(nh + 1) * sizeof *hf);
  if (hf) t->hf = hf;
  double *hv = realloc(t->hv, (size_t)(nh + 1) * sizeof *hv);
  if (hv) t->hv = hv;
  double *hx = realloc(t->hx, (size_t)(nh * n + 1) * sizeof *hx);
  if (hx) t->hx = hx;
  if (!hf || !hv || !hx) return -1;
  t->nhist = t->hcap = (int)nh;
  mo_rec_get_dbls(&in, t->hf, t->nhist);
  mo_rec_get_dbls(&in, t->hv, t->nhist);
  mo_rec_get_dbls(&in, t->hx, t->nhist * n);
  if (in.bad) return -1;
  count_unpacked(S, t);
  return 0;
}

/* What defines the tasks besides the scene, for the journal's checksum. */
static void task_settings(const search *S, char *buf, size_t len) {
  snprintf(buf, len, "algorithm=%s local=%d strategy=%d starts=%d seed=%u max_evals=%d max_total_evals=%ld",
           S->R->algorithm, S->local, S->R->strategy, S->R->starts, S->R->seed, S->max_evals, S->R->budget);
}

static void progress(void *user) {
  search *S = user;
  long ev = atomic_load_explicit(&S->evals_in, memory_order_relaxed);
  double best = atomic_load_explicit(&S->best_in, memory_order_relaxed);
  for (int i = 0; i < S->R->threads; ++i) {
    ev += atomic_load_explicit(&S->evals[i], memory_order_relaxed);
    double b = atomic_load_explicit(&S->best[i], memory_order_relaxed);
    if (b < best) best = b;
  }
  char detail[256] = "no feasible design yet";
  if (isfinite(best))
    snprintf(detail, sizeof detail, "best %s %.5g after %ld evaluations", mo_objective_label(&S->P->obj),
             mo_objective_display(&S->P->obj, best), ev);
  char task[300];
  snprintf(task, sizeof task, "optimize %s (starts)", mo_problem_name(S->P));
  mo_ticker_report(&S->ticker, &S->o->hooks, 0, task, atomic_load(&S->tasks_done), S->R->ntask, detail);
}

/* Starts per combination of the fixed strategy when a search has no
 * continuous variable: one evaluation each. */
#define MO_STARTS_NO_CONT 1
/* The race's default budget, in starts of max_evals per combination. */
#define MO_RACE_DEFAULT_BUDGET_STARTS 8

/* Strategy and outer budget: --starts alone selects the fixed strategy. */
static int configure_strategy(search *S, mo_error *err) {
  const mo_problem *P = S->P;
  const mo_optimize_options *o = S->o;
  mo_opt_result *R = S->R;
  R->strategy = P->set.strategy;
  if (o->strategy) R->strategy = mo_strategy_parse(o->strategy);
  else if (o->starts > 0) R->strategy = MO_STRATEGY_FIXED;
  if (R->strategy < 0) return mo_fail(err, MO_EARG, "unknown strategy '%s', expected race or fixed", o->strategy);
  if (P->design.ncont == 0) R->strategy = MO_STRATEGY_FIXED; /* nothing to race: one evaluation per combination */
  R->starts = P->design.ncont == 0 ? MO_STARTS_NO_CONT : (o->starts > 0 ? o->starts : P->set.starts);
  R->budget = o->max_total_evals > 0 ? o->max_total_evals : P->set.max_total_evals;
  if (R->budget <= 0 && R->strategy == MO_STRATEGY_RACE)
    R->budget = (long)MO_RACE_DEFAULT_BUDGET_STARTS * P->design.ncomb * S->max_evals;
  return MO_OK;
}

/* Algorithm, budgets and AUGLAG from the block and the options. */
static int configure(search *S, mo_error *err) {
  const mo_problem *P = S->P;
  const mo_optimize_options *o = S->o;
  mo_opt_result *R = S->R;
  int n = P->design.ncont;
  R->ncont = n;
  R->threads = o->threads < 1 ? 1 : (o->threads > MAX_WORKERS ? MAX_WORKERS : o->threads);
  R->seed = o->seed_set ? o->seed : P->set.seed;
  S->max_evals = o->max_evals > 0 ? o->max_evals : P->set.max_evals;
  int st = configure_strategy(S, err);
  if (st != MO_OK) return st;
  S->alg = o->algorithm ? mo_algorithm_parse(o->algorithm) : P->set.algorithm;
  S->local = P->set.local;
  if (S->alg < 0) return mo_fail(err, MO_EARG, "unknown algorithm '%s', expected one of %s", o->algorithm, mo_algorithm_names(0));
  const mo_algorithm *a = mo_algorithm_get(S->alg);
  snprintf(R->algorithm, sizeof R->algorithm, "%s", a->name);
  char why[MO_ERROR_MAX];
  if (mo_algorithm_unfit(S->alg, n, P->obj.ncons, why, sizeof why) != 0)
    return mo_fail(err, MO_EARG, "%s: %s", o->algorithm ? "options.algorithm" : "optimize.algorithm", why);
  if (P->obj.ncons > 0 && !a->constraints) S->auglag = 1;
  R->auglag = S->auglag;
  if (n > MAX_SOBOL_DIM)
    return mo_fail(err, MO_EARG, "%d continuous variables: Sobol starts support at most %d", n, MAX_SOBOL_DIM);
  return MO_OK;
}

/* SplitMix64 (Steele, Lea and Flood 2014): the i-th output of the stream seeded with seed, as a
 * double in [0, 1) from its top 53 bits.  Used only to draw the seed's shift below. */
static double splitmix_uniform(uint64_t seed, int i) {
  uint64_t z = seed + (uint64_t)(i + 1) * 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return (double)(z >> 11) * 0x1.0p-53;
}

/* The seed's shift: every start point is the Sobol point plus this vector, modulo 1 in each
 * coordinate (a Cranley-Patterson rotation, 1976).  The rotated sequence keeps the Sobol
 * sequence's discrepancy on the torus, and different seeds give different, equally spread
 * starts, so a multistart repeated over seeds samples the spread of its result. */
static void draw_shift(search *S, int n) {
  for (int i = 0; i < n; ++i) S->shift[i] = splitmix_uniform(S->R->seed, i);
}

static void rotate(const double *shift, double *u, int n) {
  for (int i = 0; i < n; ++i) {
    u[i] += shift[i];
    if (u[i] >= 1.0) u[i] -= 1.0;
  }
}

/* Start points up to start k: Sobol points (the first, a corner of the box, skipped), shifted by the seed. */
static int sobol_upto(search *S, int k, mo_error *err) {
  int n = S->R->ncont;
  if (n == 0 || k < S->npts) return MO_OK;
  if (!S->sobol) {
    double skip[MAX_SOBOL_DIM];
    S->sobol = gsl_qrng_alloc(gsl_qrng_sobol, (unsigned)n);
    if (!S->sobol) return mo_fail(err, MO_ENOMEM, "out of memory");
    gsl_qrng_get(S->sobol, skip);
    draw_shift(S, n);
  }
  int np = k + 1 > 2 * S->npts ? k + 1 : 2 * S->npts;
  double *p = realloc(S->pts, (size_t)np * (size_t)n * sizeof *p);
  if (!p) return mo_fail(err, MO_ENOMEM, "out of memory");
  S->pts = p;
  for (; S->npts < np; ++S->npts) {
    double *u = S->pts + (size_t)S->npts * n;
    gsl_qrng_get(S->sobol, u);
    rotate(S->shift, u, n);
  }
  return MO_OK;
}

/* Append start `start` of combination comb as the next task. */
static int add_task(search *S, int comb, int start, long cap, mo_error *err) {
  mo_opt_result *R = S->R;
  int n = R->ncont;
  int st = sobol_upto(S, start, err);
  if (st != MO_OK) return st;
  mo_task_result *T = &R->task[R->ntask];
  memset(T, 0, sizeof *T);
  T->comb = comb;
  T->start = start;
  T->round = R->rounds;
  T->cap = cap;
  T->u0 = calloc((size_t)(n + 1), sizeof *T->u0);
  T->x_best = calloc((size_t)(n + 1), sizeof *T->x_best);
  T->f_best = MO_PENALTY;
  T->viol_best = INFINITY;
  R->ntask++;
  if (!T->u0 || !T->x_best) return mo_fail(err, MO_ENOMEM, "out of memory");
  if (n > 0) memcpy(T->u0, S->pts + (size_t)start * n, (size_t)n * sizeof *T->u0);
  return MO_OK;
}

/* The race's order of the combinations, best first (ties by number): who keeps starts when a round is cut. */
static void rank_combinations(const mo_race *race, int *order) {
  for (int i = 0; i < race->ncomb; ++i) {
    int j = i;
    while (j > 0 && race->c[order[j - 1]].best > race->c[i].best) {
      order[j] = order[j - 1];
      --j;
    }
    order[j] = i;
  }
}

/* Fewest evaluations a start of a round cut to the budget is given
 * (BOBYQA's initial model of n <= 10 variables needs 2n + 1 of them). */
#define MO_MIN_START_EVALS 25

/* Cut a planned round to the evaluations left: each start gets an equal
 * share of them, at most max_evals; if that is below MO_MIN_START_EVALS,
 * fewer starts, the best-ranked combinations first.  Returns the cap. */
static long fit_budget(search *S, int *plan, int total, int *order) {
  mo_opt_result *R = S->R;
  if (R->budget <= 0) return S->max_evals;
  long left = R->budget - R->evals;
  if (left >= (long)total * S->max_evals) return S->max_evals;
  long keep = left / MO_MIN_START_EVALS;
  if (keep < total) {
    rank_combinations(&R->race, order);
    long kept = 0;
    for (int i = 0; i < R->race.ncomb; ++i) {
      int c = order[i];
      if (plan[c] > keep - kept) plan[c] = (int)(keep - kept);
      kept += plan[c];
    }
    total = (int)kept;
  }
  return total > 0 ? left / total : 0;
}

/* The dispatch point: run tasks [first, first + count) as one batch of
 * independent tasks.  Each stores its result in R->task[its number]; the
 * caller reads them in task order, so neither the number of workers nor the
 * order of completion changes the outcome. */
static int run_batch(search *S, int first, int count, mo_error *err) {
  S->batch_first = first;
  /* global id = task number: a resumed search plans the same rounds from
   * the journaled results, so the numbers mean the same tasks; share = 1:
   * with MPI every rank gets every result and plans the next round alike */
  mo_tasks batch = {count, first, NULL, S->R->threads, 1, S->journal, S, w_init, w_task, w_fini, w_pack, w_unpack, progress};
  return mo_tasks_run(&batch, err);
}

/* The tasks of a planned round, combination by combination. */
static int plan_round(search *S, const int *plan, long cap, int *count, mo_error *err) {
  mo_opt_result *R = S->R;
  int total = 0;
  for (int c = 0; c < R->race.ncomb; ++c) total += plan[c];
  mo_task_result *nt = realloc(R->task, (size_t)(R->ntask + total) * sizeof *nt);
  if (!nt) return mo_fail(err, MO_ENOMEM, "out of memory");
  R->task = nt;
  int st = MO_OK;
  for (int c = 0; st == MO_OK && c < R->race.ncomb; ++c)
    for (int k = 0; st == MO_OK && k < plan[c]; ++k) st = add_task(S, c, R->race.c[c].starts + k, cap, err);
  *count = total;
  return st;
}

/* Add a finished round to the race, in task order. */
static int score_round(search *S, int first, int count, mo_error *err) {
  mo_opt_result *R = S->R;
  for (int t = first; t < first + count; ++t) {
    mo_task_result *T = &R->task[t];
    R->evals += T->evals;
    R->failures += T->failures;
    if (!T->ran || T->evals == 0) continue;
    double key = mo_race_key(T->f_best, T->viol_best, MO_FEASIBILITY_TOL, MO_PENALTY);
    if (mo_race_add(&R->race, T->comb, key) != 0) return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  return MO_OK;
}

/* Rounds until the race is over or an outer limit is reached. */
static int run_rounds(search *S, mo_error *err) {
  mo_opt_result *R = S->R;
  int ncomb = S->P->design.ncomb;
  int *plan = calloc((size_t)ncomb, sizeof *plan), *order = calloc((size_t)ncomb, sizeof *order);
  int st = !plan || !order ? mo_fail(err, MO_ENOMEM, "out of memory") : MO_OK;
  while (st == MO_OK) {
    int total = mo_race_next(&R->race, plan);
    if (total == 0) {
      R->stop = R->strategy == MO_STRATEGY_FIXED ? MO_STOP_STARTS : MO_STOP_RULE;
      break;
    }
    long cap = fit_budget(S, plan, total, order);
    if (cap <= 0) {
      R->stop = MO_STOP_BUDGET;
      break;
    }
    R->rounds++;
    int first = R->ntask, count = 0;
    st = plan_round(S, plan, cap, &count, err);
    if (st == MO_OK) st = run_batch(S, first, count, err);
    if (st == MO_OK) st = score_round(S, first, count, err);
    if (mo_stop_requested(&S->o->hooks)) R->stop = MO_STOP_INTERRUPTED;
    else if (atomic_load(&S->timed_out)) R->stop = MO_STOP_TIME;
    else continue;
    break;
  }
  free(plan);
  free(order);
  return st;
}

/* Run the search: clocks, the rounds, the totals. */
static int run_tasks(search *S, mo_error *err) {
  mo_opt_result *R = S->R;
  double max_time = S->o->max_time > 0 ? S->o->max_time : S->P->set.max_time;
  for (int i = 0; i < MAX_WORKERS; ++i) {
    atomic_init(&S->evals[i], 0);
    atomic_init(&S->best[i], INFINITY);
  }
  atomic_init(&S->evals_in, 0);
  atomic_init(&S->best_in, INFINITY);
  atomic_init(&S->tasks_done, 0);
  atomic_init(&S->timed_out, 0);
  S->t0 = mo_now_s();
  mo_ticker_start(&S->ticker);
  S->deadline = max_time > 0 ? S->t0 + max_time : INFINITY;
  char settings[256];
  task_settings(S, settings, sizeof settings);
  int st = mo_tasks_journal_open(S->P, "optimize", settings, S->o->journal, S->o->resume, &S->journal, err);
  if (st != MO_OK) return st;
  if (mo_race_make(&R->race, S->P->design.ncomb, R->strategy == MO_STRATEGY_FIXED ? R->starts : 0) != 0)
    st = mo_fail(err, MO_ENOMEM, "out of memory");
  if (st == MO_OK) st = run_rounds(S, err);
  int jst = mo_journal_close(S->journal, st == MO_OK ? err : NULL);
  S->journal = NULL;
  if (st == MO_OK) st = mo_dist_agree(jst, err);
  R->wall_s = mo_now_s() - S->t0;
  R->interrupted = mo_stop_requested(&S->o->hooks);
  R->timed_out = atomic_load(&S->timed_out);
  return st;
}

/* The best task, in task order. */
static void reduce(mo_opt_result *R) {
  R->best = -1;
  for (int t = 0; t < R->ntask; ++t) {
    mo_task_result *T = &R->task[t];
    if (!T->ran || T->evals == 0) continue;
    if (R->best < 0 || better(T->f_best, T->viol_best, R->task[R->best].f_best, R->task[R->best].viol_best)) R->best = t;
  }
}

int mo_opt_comb_best(const mo_opt_result *R, int comb) {
  int best = -1;
  for (int t = 0; t < R->ntask; ++t) {
    const mo_task_result *T = &R->task[t];
    if (T->comb != comb || !T->ran || !T->evals) continue;
    if (best < 0 || better(T->f_best, T->viol_best, R->task[best].f_best, R->task[best].viol_best)) best = t;
  }
  return best;
}

int mo_optimize(const mo_problem *P, const mo_optimize_options *o, mo_opt_result **out, mo_error *err) {
  if (!out) return mo_fail(err, MO_EARG, "mo_optimize: no place for the result (out is NULL)");
  *out = NULL;
  if (!P) return mo_fail(err, MO_EARG, "mo_optimize: no problem given");
  if (P->is_sweep) return mo_fail(err, MO_EARG, "mo_optimize: the problem was loaded from a sweep block");
  mo_optimize_options dflt = mo_default_optimize_options();
  search *S = calloc(1, sizeof *S);
  mo_opt_result *R = calloc(1, sizeof *R);
  if (!S || !R) {
    free(S);
    free(R);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  S->P = P;
  S->o = o ? o : &dflt;
  S->R = R;
  int st = configure(S, err);
  if (st == MO_OK) st = run_tasks(S, err);
  if (st == MO_OK) reduce(R);
  if (S->sobol) gsl_qrng_free(S->sobol);
  free(S->pts);
  free(S);
  if (st != MO_OK) {
    mo_opt_result_free(R);
    return st;
  }
  *out = R;
  return MO_OK;
}

/* ---- files -------------------------------------------------------------------- */

void mo_opt_comb_label(const mo_problem *P, int comb, char *buf, size_t len) {
  const mo_design *D = &P->design;
  int idx[64];
  mo_design_combination(D, comb, idx);
  buf[0] = '\0';
  size_t used = 0;
  for (int k = 0; k < D->ncat && k < 64; ++k) {
    char v[128];
    mo_value_text(D->var[D->cat[k]].val[idx[k]], v, sizeof v);
    int w = snprintf(buf + used, len - used, "%s%s", k ? "+" : "", v);
    if (w < 0 || (size_t)w >= len - used) break;
    used += (size_t)w;
  }
  if (!D->ncat) snprintf(buf, len, "-");
}

/* A conductance's bore and length, as "<name>.diameter_m" and "<name>.length_m". */
static void geometry_json(const mo_var *v, double G, json_t *o) {
  double d, L;
  mo_var_geometry(v, G, &d, &L);
  char key[300];
  snprintf(key, sizeof key, "%s.diameter_m", v->name);
  mo_json_put(o, key, mo_json_num(d));
  snprintf(key, sizeof key, "%s.length_m", v->name);
  mo_json_put(o, key, mo_json_num(L));
}

static json_t *design_json(const mo_problem *P, int comb, const double *x) {
  const mo_design *D = &P->design;
  json_t *o = json_object();
  int idx[64];
  mo_design_combination(D, comb, idx);
  int kc = 0, kk = 0;
  for (int i = 0; i < D->nvar; ++i) {
    const mo_var *v = &D->var[i];
    if (v->categorical) {
      mo_json_put(o, v->name, json_deep_copy(v->val[idx[kk++]]));
      continue;
    }
    mo_json_put(o, v->name, mo_json_num(x[kc]));
    if (v->conductance) geometry_json(v, x[kc], o);
    kc++;
  }
  return o;
}

static const char *nlopt_code_name(int c) {
  switch (c) {
  case NLOPT_SUCCESS: return "success";
  case NLOPT_STOPVAL_REACHED: return "stopval reached";
  case NLOPT_FTOL_REACHED: return "ftol reached";
  case NLOPT_XTOL_REACHED: return "xtol reached";
  case NLOPT_MAXEVAL_REACHED: return "maxeval reached";
  case NLOPT_MAXTIME_REACHED: return "maxtime reached";
  case NLOPT_FAILURE: return "failure";
  case NLOPT_INVALID_ARGS: return "invalid arguments";
  case NLOPT_OUT_OF_MEMORY: return "out of memory";
  case NLOPT_ROUNDOFF_LIMITED: return "roundoff limited";
  case NLOPT_FORCED_STOP: return "forced stop";
  }
  return "single evaluation";
}

static int cmp_rank_ctx_cmp(const mo_opt_result *R, int a, int b) {
  const mo_task_result *x = &R->task[a], *y = &R->task[b];
  if (better(x->f_best, x->viol_best, y->f_best, y->viol_best)) return -1;
  if (better(y->f_best, y->viol_best, x->f_best, x->viol_best)) return 1;
  return a - b;
}

/* The head of a ranked entry of optimum.json: rank and combination. */
static json_t *ranked_json(const mo_problem *P, const mo_task_result *T, int rank) {
  json_t *j = json_object();
  char lab[512];
  mo_opt_comb_label(P, T->comb, lab, sizeof lab);
  mo_json_put(j, "rank", json_integer(rank));
  mo_json_put(j, "combination", json_string(lab));
  return j;
}

/* insertion sort by rank (stable, deterministic; task counts are small) */
static void rank_tasks(const mo_opt_result *R, int *order, int n) {
  for (int i = 1; i < n; ++i) {
    int v = order[i], j = i - 1;
    while (j >= 0 && cmp_rank_ctx_cmp(R, order[j], v) > 0) {
      order[j + 1] = order[j];
      --j;
    }
    order[j + 1] = v;
  }
}

/* The per-start cap of the search (the largest any task had). */
static long max_evals_of(const mo_problem *P, const mo_opt_result *R) {
  long m = 0;
  for (int t = 0; t < R->ntask; ++t)
    if (R->task[t].cap > m) m = R->task[t].cap;
  return m > 0 ? m : P->set.max_evals;
}

/* The head of optimum.json: the search as configured and its totals. */
static void head_json(const mo_problem *P, const mo_opt_result *R, int timings, json_t *o) {
  const mo_design *D = &P->design;
  mo_json_put(o, "scene", json_string(P->file));
  json_t *ob = json_object();
  mo_json_put(ob, "kind", json_string(mo_objective_name(P->obj.kind)));
  mo_json_put(ob, "minimised", json_string("f (see README: scaled, negative for maximised metrics)"));
  mo_json_put(ob, "display", json_string(mo_objective_label(&P->obj)));
  mo_json_put(o, "objective", ob);
  mo_json_put(o, "algorithm", json_string(R->algorithm));
  mo_json_put(o, "auglag", json_boolean(R->auglag));
  if (R->auglag || !strcmp(R->algorithm, "GN_MLSL_LDS"))
    mo_json_put(o, "local_algorithm", json_string(R->auglag ? R->algorithm : mo_algorithm_get(P->set.local)->name));
  mo_json_put(o, "strategy", json_string(mo_strategy_name(R->strategy)));
  if (R->strategy == MO_STRATEGY_FIXED) mo_json_put(o, "starts_per_combination", json_integer(R->starts));
  mo_json_put(o, "max_evals_per_start", json_integer(max_evals_of(P, R)));
  if (R->budget > 0) mo_json_put(o, "max_total_evals", json_integer(R->budget));
  mo_json_put(o, "combinations", json_integer(D->ncomb));
  mo_json_put(o, "starts", json_integer(R->ntask));
  mo_json_put(o, "rounds", json_integer(R->rounds));
  json_t *stop = json_object();
  mo_json_put(stop, "reason", json_string(mo_stop_name(R->stop)));
  mo_json_put(stop, "detail", json_string(stop_text(R->stop)));
  mo_json_put(o, "stop", stop);
  mo_json_put(o, "seed", json_integer(R->seed));
  mo_json_put(o, "evaluations", json_integer(R->evals));
  mo_json_put(o, "failures", json_integer(R->failures));
  mo_json_put(o, "interrupted", json_boolean(R->interrupted));
  mo_json_put(o, "timed_out", json_boolean(R->timed_out));
  if (timings) {
    mo_json_put(o, "threads", json_integer(R->threads));
    mo_json_put(o, "wall_s", json_real(R->wall_s));
  }
}

static json_t *variables_json(const mo_problem *P) {
  const mo_design *D = &P->design;
  json_t *vars = json_array();
  for (int i = 0; i < D->nvar; ++i) {
    const mo_var *v = &D->var[i];
    json_t *jv = json_object();
    mo_json_put(jv, "name", json_string(v->name));
    json_t *paths = json_array();
    for (int p = 0; p < v->npath; ++p) mo_json_push(paths, json_string(v->paths[p]));
    mo_json_put(jv, "paths", paths);
    if (v->categorical) {
      json_t *vals = json_array();
      for (int k = 0; k < v->nval; ++k) json_array_append(vals, v->val[k]);
      mo_json_put(jv, "values", vals);
    } else {
      if (v->conductance) {
        char rp[600];
        snprintf(rp, sizeof rp, "%.*s", (int)(strlen(v->paths[0]) - strlen(".diameter")), v->paths[0]);
        mo_json_put(jv, "conductance", json_string(rp));
        static const char *const keeps[] = {
#define MO_COND_KEEP_KEY(id, key, what) key,
            MO_COND_KEEP_LIST(MO_COND_KEEP_KEY)
#undef MO_COND_KEEP_KEY
        };
        mo_json_put(jv, v->keep == MO_COND_KEEP_ASPECT ? "aspect_ratio" : "keep",
                            v->keep == MO_COND_KEEP_ASPECT ? json_real(v->kept) : json_string(keeps[v->keep]));
        if (v->keep != MO_COND_KEEP_ASPECT) mo_json_put(jv, "kept_m", json_real(v->kept));
      }
      mo_json_put(jv, "min", json_real(v->lo));
      mo_json_put(jv, "max", json_real(v->hi));
      mo_json_put(jv, "scale", json_string(v->log ? "log" : "linear"));
    }
    mo_json_push(vars, jv);
  }
  return vars;
}

/* The best design with the full summary of its run, simulated again. */
static json_t *best_json(const mo_problem *P, const mo_opt_result *R) {
  const mo_task_result *B = &R->task[R->best];
  json_t *b = json_object();
  mo_json_put(b, "combination", json_integer(B->comb));
  mo_json_put(b, "start", json_integer(B->start));
  mo_json_put(b, "design", design_json(P, B->comb, B->x_best));
  mo_json_put(b, "on_bounds", mo_bounds_json(P, B->x_best));
  mo_json_put(b, "evaluation", mo_eval_json(P, &B->best));
  mo_evaluator *E = NULL;
  mo_eval e;
  mo_error err;
  if (mo_evaluator_make(P, &E, &err) == MO_OK && mo_evaluate(E, B->comb, B->x_best, &e) == MO_OK && e.ok) {
    json_t *sum = mo_summary_json(E->model, E->data, E->metrics);
    json_t *sv = sum ? json_object_get(sum, "solver") : NULL;
    if (sv) json_object_del(sv, "wall_s"); /* the time of this re-simulation, not of the search */
    mo_json_put(b, "summary", sum);
  }
  mo_evaluator_free(E);
  return b;
}

/* Every task that ran, ranked best first. */
static json_t *local_optima_json(const mo_problem *P, const mo_opt_result *R, int timings) {
  const mo_design *D = &P->design;
  int n = D->ncont;
  json_t *lo = json_array();
  int *order = malloc((size_t)(R->ntask > 0 ? R->ntask : 1) * sizeof *order);
  int nr = 0;
  for (int t = 0; order && t < R->ntask; ++t)
    if (R->task[t].ran && R->task[t].evals > 0) order[nr++] = t;
  if (order) rank_tasks(R, order, nr);
  for (int i = 0; order && i < nr; ++i) {
    const mo_task_result *T = &R->task[order[i]];
    json_t *j = ranked_json(P, T, i + 1);
    mo_json_put(j, "start", json_integer(T->start));
    mo_json_put(j, "round", json_integer(T->round));
    double *x0 = calloc((size_t)(n + 1), sizeof *x0);
    for (int k = 0; x0 && k < n; ++k) x0[k] = mo_var_unscale(&D->var[D->cont[k]], T->u0[k]);
    if (x0) mo_json_put(j, "start_point", design_json(P, T->comb, x0));
    free(x0);
    mo_json_put(j, "design", design_json(P, T->comb, T->x_best));
    mo_json_put(j, "objective", mo_json_num(T->f_best));
    mo_json_put(j, "objective_display", mo_json_num(mo_objective_display(&P->obj, T->f_best)));
    mo_json_put(j, "feasible", json_boolean(T->viol_best <= MO_FEASIBILITY_TOL));
    mo_json_put(j, "converged", json_boolean(T->best.ok && T->best.converged));
    mo_json_put(j, "warning_count", json_integer(T->best.nwarn));
    mo_json_put(j, "on_bounds", mo_bounds_json(P, T->x_best));
    mo_json_put(j, "evaluations", json_integer(T->evals));
    mo_json_put(j, "failures", json_integer(T->failures));
    mo_json_put(j, "nlopt_result", json_string(nlopt_code_name(T->nlopt_code)));
    if (timings) mo_json_put(j, "wall_s", json_real(T->wall_s));
    mo_json_push(lo, j);
  }
  free(order);
  return lo;
}

/* How the race treated a combination: starts, basins, state. */
static void race_json(const mo_opt_result *R, int comb, json_t *j) {
  const mo_race_comb *c = &R->race.c[comb];
  long ev = 0;
  for (int t = 0; t < R->ntask; ++t)
    if (R->task[t].comb == comb) ev += R->task[t].evals;
  mo_json_put(j, "evaluations", json_integer(ev));
  mo_json_put(j, "starts", json_integer(c->starts));
  mo_json_put(j, "distinct_local_optima", json_integer(c->nbasin));
  mo_json_put(j, "unfound_basin_volume", mo_json_num(mo_race_unfound_volume(c->starts, c->nbasin)));
  mo_json_put(j, "state", json_string(mo_race_state_name(c->state)));
  if (c->round_out) mo_json_put(j, "after_round", json_integer(c->round_out));
}

/* The best task of each categorical combination, ranked. */
static json_t *per_combination_json(const mo_problem *P, const mo_opt_result *R) {
  const mo_design *D = &P->design;
  json_t *ca = json_array();
  int *cb = malloc((size_t)D->ncomb * sizeof *cb);
  int ncb = 0;
  for (int c = 0; cb && c < D->ncomb; ++c) {
    int best = mo_opt_comb_best(R, c);
    if (best >= 0) cb[ncb++] = best;
  }
  if (cb) rank_tasks(R, cb, ncb);
  for (int i = 0; cb && i < ncb; ++i) {
    const mo_task_result *T = &R->task[cb[i]];
    json_t *j = ranked_json(P, T, i + 1);
    mo_json_put(j, "design", design_json(P, T->comb, T->x_best));
    mo_json_put(j, "evaluation", mo_eval_json(P, &T->best));
    race_json(R, T->comb, j);
    mo_json_push(ca, j);
  }
  free(cb);
  return ca;
}

/* optimum.json's object. */
static json_t *optimum_json(const mo_problem *P, const mo_opt_result *R, int timings) {
  json_t *o = json_object();
  if (!o) return NULL;
  head_json(P, R, timings, o);
  mo_json_put(o, "variables", variables_json(P));
  if (P->design.period_on) mo_json_put(o, "fixed_period_s", json_real(P->design.period));
  if (R->best >= 0) mo_json_put(o, "best", best_json(P, R));
  mo_json_put(o, "local_optima", local_optima_json(P, R, timings));
  if (P->design.ncat > 0) mo_json_put(o, "per_combination", per_combination_json(P, R));
  return o;
}

/* An actuator's (or actuator template's) curve file made absolute: it was relative to the scene. */
static void absolute_curve(const mo_problem *P, json_t *act) {
  json_t *cv = json_object_get(act, "curve");
  if (!cv || !json_is_string(cv) || json_string_value(cv)[0] == '/') return;
  const char *slash = strrchr(P->file, '/');
  char rel[4096], abs[PATH_MAX];
  snprintf(rel, sizeof rel, "%.*s/%s", slash ? (int)(slash - P->file) : 1, slash ? P->file : ".", json_string_value(cv));
  if (realpath(rel, abs)) mo_json_put(act, "curve", json_string(abs));
}

/* best-scene.json: the scene with the optimum substituted, its curve files
 * made absolute (they were relative to the original scene). */
/* A JSON document, built since the failure count was since (base/jsonpath.h), as file i of the set. */
static int put_json(mo_outset *set, int i, const json_t *v, long since, mo_error *err) {
  char *text = mo_json_failures() == since ? mo_json_text(v) : NULL;
  if (!text) return mo_fail(err, MO_ENOMEM, "out of memory");
  int st = mo_outset_put(set, i, text, strlen(text), 0, err);
  free(text);
  return st;
}

static int write_best_scene(const mo_problem *P, const mo_opt_result *R, mo_outset *set, int file, mo_error *err) {
  if (R->best < 0) return MO_OK;
  const mo_task_result *B = &R->task[R->best];
  long since = mo_json_failures();
  json_t *scene = mo_problem_scene_of(P, B->comb, B->x_best);
  if (!scene) return MO_OK;
  json_t *acts = json_object_get(scene, "actuators"), *pats = json_object_get(scene, "patterns");
  for (size_t i = 0; i < json_array_size(acts); ++i) absolute_curve(P, json_array_get(acts, i));
  for (size_t i = 0; i < json_array_size(pats); ++i) {
    /* the actuator templates of patterns (load/pattern.h) */
    static const char *const templates[] = {"actuator", "base", "tip"};
    for (int k = 0; k < 3; ++k) absolute_curve(P, json_object_get(json_array_get(pats, i), templates[k]));
  }
  json_t *nm = json_object_get(scene, "name");
  char name[256];
  snprintf(name, sizeof name, "%s-best", nm && json_is_string(nm) ? json_string_value(nm) : "scene");
  mo_json_put(scene, "name", json_string(name));
  int st = put_json(set, file, scene, since, err);
  json_decref(scene);
  return st;
}

/* history.csv: every evaluation in task order. */
static void history_csv(const mo_problem *P, const mo_opt_result *R, mo_strbuf *h) {
  const mo_design *D = &P->design;
  int n = D->ncont;
  /* best_so_far_display: the best feasible evaluation so far (constraints within MO_FEASIBILITY_TOL, a
   * periodic state reached), as the optimum is chosen; nan until the first feasible one */
  mo_sb_printf(h, "evaluation,combination,start,objective,objective_display,best_so_far_display");
  for (int k = 0; k < n; ++k) mo_sb_printf(h, ",%s", D->var[D->cont[k]].name);
  mo_sb_printf(h, ",violation\n"); /* mo_eval_violation: <= MO_FEASIBILITY_TOL feasible (design/problem.h) */
  long ev = 0;
  double bf = INFINITY;
  for (int t = 0; t < R->ntask; ++t) {
    const mo_task_result *T = &R->task[t];
    char lab[512];
    mo_opt_comb_label(P, T->comb, lab, sizeof lab);
    for (int i = 0; i < T->nhist; ++i) {
      double f = T->hf[i];
      if (T->hv[i] <= MO_FEASIBILITY_TOL && f < bf) bf = f;
      mo_sb_printf(h, "%ld,%s,%d,%.10g,%.10g,%.10g", ++ev, lab, T->start, f, mo_objective_display(&P->obj, f),
                   isfinite(bf) ? mo_objective_display(&P->obj, bf) : NAN);
      for (int k = 0; k < n; ++k) mo_sb_printf(h, ",%.10g", T->hx[(size_t)i * n + k]);
      mo_sb_printf(h, ",%.10g\n", T->hv[i]);
    }
  }
}

/* Evaluations the convergence chart leaves out: failed, or without a periodic state (their objective is
 * MO_UNCONVERGED_F or more, design/problem.h), which would stretch its scale by an order of magnitude. */
static long unplotted(const mo_opt_result *R) {
  long n = 0;
  for (int t = 0; t < R->ntask; ++t)
    for (int i = 0; i < R->task[t].nhist; ++i) n += R->task[t].hf[i] >= MO_UNCONVERGED_F;
  return n;
}

static int write_convergence_plot(const mo_problem *P, const mo_opt_result *R, const char *dir, const mo_hooks *hooks,
                                  mo_error *err) {
  if (!mo_plot_available() || R->evals == 0) return MO_OK;
  const mo_design *D = &P->design;
  mo_strbuf s = {0};
  int lsq = mo_objective_least_squares(&P->obj), vcol = 7 + D->ncont; /* history.csv's violation column */
  long hidden = unplotted(R);
  char shown[96] = "";
  if (hidden > 0) snprintf(shown, sizeof shown, "; %ld failed or without a periodic state, not shown", hidden);
  mo_sb_printf(&s,
               "set datafile separator ','\nset grid\nset key bottom right\n"
               "set title 'Convergence: %s (%s, %d start%s over %d combination%s)' noenhanced\n"
               "set xlabel 'evaluation (in task order%s)'\nset ylabel '%s' noenhanced\n%s"
               "plot 'history.csv' skip 1 u 1:($4 < %g && $%d <= %g ? $5 : 1/0) w p pt 7 ps 0.3 lc rgb '#9ecae1' "
               "t 'feasible evaluation', ",
               mo_objective_label(&P->obj), R->algorithm, R->ntask, R->ntask == 1 ? "" : "s", D->ncomb,
               D->ncomb == 1 ? "" : "s", shown, mo_objective_label(&P->obj), lsq ? "set logscale y\n" : "", MO_UNCONVERGED_F,
               vcol, MO_FEASIBILITY_TOL);
  if (P->obj.ncons > 0)
    mo_sb_printf(&s, "'' skip 1 u 1:($4 < %g && $%d > %g ? $5 : 1/0) w p pt 7 ps 0.3 lc rgb '#fdae6b' "
                     "t 'infeasible (a constraint violated)', ",
                 MO_UNCONVERGED_F, vcol, MO_FEASIBILITY_TOL);
  mo_sb_printf(&s, "'' skip 1 u 1:6 w l lw 2 lc rgb '#08519c' t 'best feasible so far'\n");
  char path[4096];
  int st = mo_path_join(path, sizeof path, dir, "convergence.png") != 0 ? mo_fail(err, MO_EIO, "%s: path too long", dir)
           : s.oom                                                      ? mo_fail(err, MO_ENOMEM, "out of memory")
                                                                        : mo_plot(path, 1000, 500, mo_sb_str(&s), hooks, err);
  mo_sb_free(&s);
  return st;
}

size_t mo_opt_json(const mo_problem *P, const mo_opt_result *R, char *buf, size_t cap) {
  long since = mo_json_failures();
  json_t *o = P && R ? optimum_json(P, R, 1) : NULL;
  char *text = o && mo_json_failures() == since ? mo_json_text(o) : NULL; /* "" rather than a document that lost a member */
  json_decref(o);
  size_t n = mo_text_out(text ? text : "", buf, cap);
  free(text);
  return n;
}

size_t mo_opt_history_csv(const mo_problem *P, const mo_opt_result *R, char *buf, size_t cap) {
  mo_strbuf h = {0};
  if (P && R) history_csv(P, R, &h);
  size_t n = mo_text_out(h.oom ? "" : mo_sb_str(&h), buf, cap);
  mo_sb_free(&h);
  return n;
}

/* The search's files, one set (base/outset.h): in commit order. */
enum { OPT_BEST, OPT_HISTORY, OPT_OPTIMUM, OPT_COUNT };
static const char *const opt_files[OPT_COUNT] = {"best-scene.json", "history.csv", "optimum.json"};

static int opt_stage(const mo_problem *P, const mo_opt_result *R, int timings, mo_outset *set, mo_error *err) {
  int st = write_best_scene(P, R, set, OPT_BEST, err);
  if (st != MO_OK) return st;
  mo_strbuf h = {0};
  history_csv(P, R, &h);
  st = h.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_outset_put(set, OPT_HISTORY, mo_sb_str(&h), h.n, 0, err);
  mo_sb_free(&h);
  if (st != MO_OK) return st;
  long since = mo_json_failures();
  json_t *o = optimum_json(P, R, timings);
  if (!o) return mo_fail(err, MO_ENOMEM, "out of memory");
  st = put_json(set, OPT_OPTIMUM, o, since, err);
  json_decref(o);
  return st;
}

int mo_opt_write_files(const mo_problem *P, const mo_opt_result *R, const char *dir, int timings, const mo_hooks *hooks,
                       mo_error *err) {
  mo_outset set;
  int st = mo_outset_begin(&set, dir, opt_files, OPT_COUNT, NULL, err); /* an interrupted search still writes its best */
  if (st == MO_OK) st = opt_stage(P, R, timings, &set, err);
  if (st == MO_OK) st = mo_outset_commit(&set, err);
  mo_outset_abort(&set);
  if (st != MO_OK) return st;
  return write_convergence_plot(P, R, dir, hooks, err);
}

int mo_opt_write(const mo_problem *P, const mo_opt_result *R, const char *dir, mo_error *err) {
  if (!P || !R || !dir) return mo_fail(err, MO_EARG, "mo_opt_write: NULL argument");
  return mo_opt_write_files(P, R, dir, 1, NULL, err);
}
