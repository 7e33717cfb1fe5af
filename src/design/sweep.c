/* design/sweep.c: grid evaluation (see design/sweep.h). */
#include "design/sweep.h"


#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "base/clock.h"
#include "base/fsutil.h"
#include "base/outset.h"
#include "base/hooks.h"
#include "base/strbuf.h"
#include "design/tasks.h"
#include "report/plot.h"
#include "run/run.h"
#include <stdatomic.h>

double mo_sweep_value(const mo_var *v, int k, int n) {
  if (k <= 0) return v->lo;
  if (k >= n - 1) return v->hi;
  return mo_var_unscale(v, (double)k / (double)(n - 1));
}

void mo_sweep_result_free(mo_sweep_result *r) {
  if (!r) return;
  free(r->pt);
  free(r);
}

static int dim_size(const mo_var *v) { return v->categorical ? v->nval : v->n; }

typedef struct sweep_job {
  const mo_problem *P;
  mo_sweep_result *R;
  const mo_hooks *hooks;
  atomic_long done;  /* points evaluated */
  mo_ticker ticker;  /* paces progress calls */
} sweep_job;

static int s_init(void *user, int id, void **ctx, mo_error *err) {
  (void)id;
  sweep_job *J = user;
  mo_evaluator *E = NULL;
  int st = mo_evaluator_make(J->P, &E, err);
  if (st == MO_OK) E->interrupt = J->hooks->interrupt;
  *ctx = E;
  return st;
}

static void s_fini(void *user, void *ctx) {
  (void)user;
  mo_evaluator_free(ctx);
}

static int s_task(void *user, void *ctx, int k, mo_error *err) {
  sweep_job *J = user;
  const mo_problem *P = J->P;
  const mo_design *D = &P->design;
  mo_evaluator *E = ctx;
  mo_sweep_point *p = &J->R->pt[k];
  if (mo_stop_requested(J->hooks)) return MO_EINTERRUPTED; /* not run */
  int n2 = J->R->n2;
  p->i1 = k / n2;
  p->i2 = k % n2;
  p->v1 = p->v2 = NAN;
  /* continuous values and the categorical combination of this point */
  double x[2];
  int nc = 0;
  int idx[2] = {0, 0}, ncat = 0;
  for (int d = 0; d < D->nvar; ++d) {
    const mo_var *v = &D->var[d];
    int i = d == 0 ? p->i1 : p->i2;
    if (v->categorical) {
      idx[ncat++] = i;
    } else {
      double val = mo_sweep_value(v, i, v->n);
      x[nc++] = val;
      if (d == 0) p->v1 = val;
      else p->v2 = val;
    }
  }
  int comb = 0;
  for (int c = 0; c < ncat; ++c) comb = comb * D->var[D->cat[c]].nval + idx[c];
  p->comb = comb;
  int st = mo_evaluate(E, comb, x, &p->eval);
  if (st == MO_EINTERRUPTED) return st;
  if (st != MO_OK) return mo_fail(err, st, "sweep point %d: %s", k, mo_strerror(st));
  for (int m = 0; m < P->nmetrics; ++m)
    p->metric[m] = p->eval.ok ? mo_metric_value(&P->metric[m], E->model, E->data, E->metrics) : NAN;
  p->ran = 1;
  atomic_fetch_add(&J->done, 1);
  return MO_OK;
}

/* A point's record (design/tasks.h): its grid place, design and evaluation. */
static void s_pack(void *user, int k, mo_strbuf *b) {
  sweep_job *J = user;
  const mo_sweep_point *p = &J->R->pt[k];
  mo_rec_int(b, p->i1);
  mo_rec_int(b, p->i2);
  mo_rec_dbl(b, p->v1);
  mo_rec_dbl(b, p->v2);
  mo_rec_int(b, p->comb);
  mo_rec_int(b, p->ran);
  mo_rec_dbls(b, p->metric, J->P->nmetrics);
  mo_rec_eval(b, &p->eval);
}

static int s_unpack(void *user, int k, const char *rec) {
  sweep_job *J = user;
  mo_sweep_point *p = &J->R->pt[k];
  mo_rec_in in = {rec, 0};
  p->i1 = (int)mo_rec_get_int(&in);
  p->i2 = (int)mo_rec_get_int(&in);
  p->v1 = mo_rec_get_dbl(&in);
  p->v2 = mo_rec_get_dbl(&in);
  p->comb = (int)mo_rec_get_int(&in);
  p->ran = (int)mo_rec_get_int(&in);
  mo_rec_get_dbls(&in, p->metric, J->P->nmetrics);
  mo_rec_get_eval(&in, &p->eval);
  if (in.bad) return -1;
  if (p->ran) atomic_fetch_add(&J->done, 1);
  return 0;
}

static void s_progress(void *user) {
  sweep_job *J = user;
  char task[300];
  snprintf(task, sizeof task, "sweep %s (points)", mo_problem_name(J->P));
  mo_ticker_report(&J->ticker, J->hooks, 0, task, atomic_load(&J->done), J->R->npoint, "");
}

mo_sweep_options mo_default_sweep_options(void) {
  mo_sweep_options o;
  memset(&o, 0, sizeof o);
  o.threads = 2;
  o.hooks = mo_default_hooks();
  return o;
}

int mo_sweep_point_count(const mo_sweep_result *r) { return r ? r->npoint : 0; }

int mo_sweep(const mo_problem *P, const mo_sweep_options *o, mo_sweep_result **out, mo_error *err) {
  if (!out) return mo_fail(err, MO_EARG, "mo_sweep: no place for the result (out is NULL)");
  *out = NULL;
  if (!P) return mo_fail(err, MO_EARG, "mo_sweep: no problem given");
  if (!P->is_sweep) return mo_fail(err, MO_EARG, "mo_sweep: the problem was loaded from an optimize block");
  mo_sweep_options dflt = mo_default_sweep_options();
  if (!o) o = &dflt;
  int threads = o->threads;
  const mo_design *D = &P->design;
  mo_sweep_result *R = calloc(1, sizeof *R);
  if (!R) return mo_fail(err, MO_ENOMEM, "out of memory");
  R->n1 = dim_size(&D->var[0]);
  R->n2 = D->nvar > 1 ? dim_size(&D->var[1]) : 1;
  R->npoint = R->n1 * R->n2;
  R->threads = threads < 1 ? 1 : threads;
  R->reference = NAN;
  R->pt = calloc((size_t)R->npoint, sizeof *R->pt);
  if (!R->pt) {
    free(R);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  /* a point that is not run (Ctrl-C, --max-time) has no metrics: nan in sweep.csv, as a failed one, not 0 */
  for (int k = 0; k < R->npoint; ++k)
    for (int m = 0; m < P->nmetrics; ++m) R->pt[k].metric[m] = NAN;
  int st = MO_OK;
  if (P->ref_scene[0]) {
    mo_run r;
    mo_run_opts ro = mo_run_opts_default();
    st = mo_run_load(&r, P->ref_scene, &ro, err);
    if (st == MO_OK) st = mo_run_exec(&r, err);
    if (st == MO_OK) R->reference = mo_metric_value(&P->ref_ref, r.model, r.data, r.metrics);
    mo_run_free(&r);
    if (st != MO_OK) {
      mo_sweep_result_free(R);
      return st;
    }
  }
  mo_journal *jn = NULL;
  st = mo_tasks_journal_open(P, "sweep", "", o->journal, o->resume, &jn, err);
  if (st != MO_OK) {
    mo_sweep_result_free(R);
    return st;
  }
  double t0 = mo_now_s();
  sweep_job J;
  J.P = P;
  J.R = R;
  J.hooks = &o->hooks;
  atomic_init(&J.done, 0);
  mo_ticker_start(&J.ticker);
  mo_tasks batch = {R->npoint, 0, NULL, R->threads, 0, jn, &J, s_init, s_task, s_fini, s_pack, s_unpack, s_progress};
  st = mo_tasks_run(&batch, err);
  int jst = mo_journal_close(jn, st == MO_OK ? err : NULL);
  if (st == MO_OK) st = mo_dist_agree(jst, err);
  R->wall_s = mo_now_s() - t0;
  R->interrupted = mo_stop_requested(&o->hooks);
  if (st != MO_OK) {
    mo_sweep_result_free(R);
    return st;
  }
  *out = R;
  return MO_OK;
}

static void value_label(const mo_var *v, int i, char *buf, size_t len) {
  if (v->categorical)
    mo_value_text(v->val[i], buf, len);
  else
    snprintf(buf, len, "%.10g", mo_sweep_value(v, i, v->n));
}

/* Whether the block's metrics list name: "cycles" listed is its column, not a second one. */
static int lists_metric(const mo_problem *P, const char *name) {
  for (int m = 0; m < P->nmetrics; ++m)
    if (!strcmp(P->metric_name[m], name)) return 1;
  return 0;
}

/* sweep.csv's text. */
static void sweep_csv(const mo_problem *P, const mo_sweep_result *R, mo_strbuf *b) {
  const mo_design *D = &P->design;
  int has_ref = isfinite(R->reference);
  int own_cycles = !lists_metric(P, "cycles");
  mo_sb_printf(b, "index,%s", D->var[0].name);
  if (D->nvar > 1) mo_sb_printf(b, ",%s", D->var[1].name);
  for (int m = 0; m < P->nmetrics; ++m) mo_sb_printf(b, ",%s", P->metric_name[m]);
  if (has_ref) mo_sb_printf(b, ",%s_percent", P->ref_metric);
  mo_sb_printf(b, "%s,ok,converged,warnings,warning_codes,message\n", own_cycles ? ",cycles" : "");
  int ref_col = -1;
  for (int m = 0; m < P->nmetrics; ++m)
    if (!strcmp(P->metric_name[m], P->ref_metric)) ref_col = m;
  for (int k = 0; k < R->npoint; ++k) {
    const mo_sweep_point *p = &R->pt[k];
    char a[128], c[128];
    value_label(&D->var[0], k / R->n2, a, sizeof a);
    mo_sb_printf(b, "%d,%s", k, a);
    if (D->nvar > 1) {
      value_label(&D->var[1], k % R->n2, c, sizeof c);
      mo_sb_printf(b, ",%s", c);
    }
    for (int m = 0; m < P->nmetrics; ++m) mo_sb_printf(b, ",%.10g", p->metric[m]);
    if (has_ref) {
      double v = ref_col >= 0 ? p->metric[ref_col] : NAN;
      mo_sb_printf(b, ",%.10g", 100.0 * v / R->reference);
    }
    /* a message without commas or quotes, so the CSV stays simple */
    char msg[MO_ERROR_MAX];
    snprintf(msg, sizeof msg, "%s", p->ran ? (p->eval.ok ? "" : p->eval.msg) : "not run");
    for (char *q = msg; *q; ++q)
      if (*q == ',' || *q == '"' || *q == '\n') *q = ';';
    if (own_cycles) mo_sb_printf(b, ",%d", p->eval.cycles);
    mo_sb_printf(b, ",%d,%d,%d,%s,%s\n", p->ran && p->eval.ok, p->ran && p->eval.converged, p->eval.nwarn, p->eval.warn_codes,
                 msg);
  }
}

size_t mo_sweep_csv(const mo_problem *P, const mo_sweep_result *R, char *buf, size_t cap) {
  mo_strbuf b = {0};
  if (P && R) sweep_csv(P, R, &b);
  size_t n = mo_text_out(b.oom ? "" : mo_sb_str(&b), buf, cap);
  mo_sb_free(&b);
  return n;
}

int mo_sweep_write(const mo_problem *P, const mo_sweep_result *R, const char *dir, mo_error *err) {
  if (!P || !R || !dir) return mo_fail(err, MO_EARG, "mo_sweep_write: NULL argument");
  return mo_sweep_write_files(P, R, dir, "", NULL, err);
}

/* sweep.csv as a committed set with its manifest (base/outset.h); the
 * plot is drawn from it afterwards, like simulate's phase map. */
static int write_table(const mo_problem *P, const mo_sweep_result *R, const char *dir, mo_error *err) {
  static const char *const names[] = {"sweep.csv"};
  mo_strbuf b = {0};
  sweep_csv(P, R, &b);
  mo_outset set;
  int st = b.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_outset_begin(&set, dir, names, 1, NULL, err);
  if (st == MO_OK) {
    st = mo_outset_put(&set, 0, mo_sb_str(&b), b.n, 0, err);
    if (st == MO_OK) st = mo_outset_commit(&set, err);
    mo_outset_abort(&set);
  }
  mo_sb_free(&b);
  return st;
}

int mo_sweep_write_files(const mo_problem *P, const mo_sweep_result *R, const char *dir, const char *title,
                         const mo_hooks *hooks, mo_error *err) {
  int st = write_table(P, R, dir, err);
  if (st != MO_OK || !mo_plot_available()) return st;
  const mo_design *D = &P->design;
  int has_ref = isfinite(R->reference);

  /* the plot: y is the reference-normalised metric if there is one */
  int ycol = 3 + (D->nvar > 1) + (has_ref ? P->nmetrics : 0); /* 1-based column of y */
  const char *ylab = has_ref ? "% of reference" : P->metric_name[0];
  char ylabel[256];
  if (has_ref)
    snprintf(ylabel, sizeof ylabel, "%s (%% of the reference scene)", P->ref_metric);
  else
    snprintf(ylabel, sizeof ylabel, "%s", ylab);
  mo_strbuf s = {0};
  mo_sb_printf(&s, "set datafile separator ','\nset grid\n");
  if (title && title[0]) mo_sb_printf(&s, "set title '%s' noenhanced\n", title);
  const mo_var *v1 = &D->var[0], *v2 = D->nvar > 1 ? &D->var[1] : NULL;
  if (!v2 || v2->categorical || v1->categorical) {
    const mo_var *xv = v1->categorical && v2 && !v2->categorical ? v2 : v1;
    const mo_var *cv = xv == v1 ? v2 : v1;
    int xcol = xv == v1 ? 2 : 3;
    mo_sb_printf(&s, "set xlabel '%s' noenhanced\nset ylabel '%s' noenhanced\nset key top left noenhanced\n", xv->name, ylabel);
    if (!xv->categorical && xv->log) mo_sb_printf(&s, "set logscale x\n");
    if (!xv->categorical) mo_sb_printf(&s, "set xrange [%.10g:%.10g]\n", xv->lo, xv->hi);
    const char *colors[6] = {"#d95f02", "#1b9e77", "#7570b3", "#e7298a", "#66a61e", "#e6ab02"};
    mo_sb_printf(&s, "plot ");
    int ncurve = cv && cv->categorical ? cv->nval : 1;
    for (int c = 0; c < ncurve; ++c) {
      char lab[128] = "";
      if (cv && cv->categorical) mo_value_text(cv->val[c], lab, sizeof lab);
      /* rows of this category: by grid order, category index = row's index of cv */
      if (cv && cv->categorical) {
        if (cv == v2)
          mo_sb_printf(&s, "%s'sweep.csv' skip 1 u %d:(int($1)%%%d == %d ? $%d : 1/0) w lp lw 2 pt 7 lc rgb '%s' t '%s'", c ? ", " : "",
                       xcol, R->n2, c, ycol, colors[c % 6], lab);
        else
          mo_sb_printf(&s, "%s'sweep.csv' skip 1 u %d:(int($1)/%d == %d ? $%d : 1/0) w lp lw 2 pt 7 lc rgb '%s' t '%s'", c ? ", " : "",
                       xcol, R->n2, c, ycol, colors[c % 6], lab);
      } else {
        mo_sb_printf(&s, "'sweep.csv' skip 1 u %d:%d w lp lw 2 pt 7 lc rgb '%s' notitle", xcol, ycol, colors[0]);
      }
    }
    mo_sb_printf(&s, "\n");
  } else {
    /* heat map of two continuous variables: image pixels on log axes need
     * the axes in log coordinates, so plot the log10 values */
    mo_sb_printf(&s, "set xlabel '%s%s' noenhanced\nset ylabel '%s%s' noenhanced\nset cblabel '%s' noenhanced\nset palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21918c', 0.75 '#5ec962', 1 '#fde725')\nset key off\n",
                 v1->log ? "log10 " : "", v1->name, v2->log ? "log10 " : "", v2->name, ylabel);
    mo_sb_printf(&s, "plot 'sweep.csv' skip 1 u (%s):(%s):%d w image\n", v1->log ? "log10($2)" : "$2",
                 v2->log ? "log10($3)" : "$3", ycol);
  }
  char path[4096];
  if (mo_path_join(path, sizeof path, dir, "sweep.png") != 0) st = mo_fail(err, MO_EIO, "%s: path too long", dir);
  else st = s.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_plot(path, 1000, 560, mo_sb_str(&s), hooks, err);
  mo_sb_free(&s);
  return st;
}
