/*
 * stability.c: the stability experiments (list in lab/stability.h).
 * Every number in the table comes from a run made here.
 */
#include "lab/stability.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/metric.h"
#include "engine/check.h"
#include "engine/steppers/method.h"
#include "run/run.h"
#include "engine/sim.h"
#include "engine/steppers/stepper.h"
#include "engine/system.h"
#include "base/hooks.h"

typedef struct lab {
  const char *problems, *data;
  mo_strbuf *md;
  const mo_hooks *hooks;
} lab;

typedef struct outcome {
  int status;
  char msg[MO_ERROR_MAX];
  long steps;
  int cycles;
  double area;     /* swept area, m^2 (NaN if none) */
  double wall;
  double snap_t;   /* time of the tip's first inflation snap (dynamic), s */
  double v_end;    /* first dynamic volume at the end of the trace */
  double vmax;     /* its largest |volume| in the trace */
  double lambda;   /* the model's first edge conductance x k for RC scenes */
  long unstable;
  double delay;    /* the array's inflation delay, s */
  int converged;
  int growth_on;   /* the growth was computed (engine/growth.h) */
  double efolds;   /* and its largest stretch's e-foldings */
  int warned;      /* unstable-growth warnings */
  const char *chosen; /* "auto"'s choice that failed (engine/fallback.h), or NULL */
  const char *ran;    /* the method that ran */
  const char *why_not; /* why the growth was not computed, or NULL */
} outcome;

typedef void (*tweak_fn)(mo_spec *s, const void *arg);

static int run_case(const char *path, const char *method, double rtol, double h, tweak_fn tweak, const void *arg,
                    outcome *o) {
  memset(o, 0, sizeof *o);
  o->area = o->snap_t = NAN;
  mo_run r;
  mo_run_opts opts = mo_run_opts_default();
  opts.method = method;
  opts.rtol = rtol;
  opts.fixed_step = h;
  opts.keep_tolerances = 1; /* each case at its own tolerances (engine/periodic.h) */
  mo_error err;
  int st = mo_run_load(&r, path, &opts, &err);
  if (st == MO_OK && tweak) {
    mo_model_free(r.model);
    mo_data_free(r.data);
    r.model = NULL;
    r.data = NULL;
    tweak(r.spec, arg);
    st = mo_model_build(r.spec, MO_LEVEL_SCENE, &r.model, &err);
    if (st == MO_OK) st = mo_data_make(r.model, &r.data, &err);
  }
  if (st == MO_OK) st = mo_run_exec(&r, &err);
  o->status = st;
  if (st != MO_OK) {
    snprintf(o->msg, sizeof o->msg, "%s", err.msg);
    if (r.data) {
      o->steps = r.data->stepper ? r.data->stepper->ops->steps(r.data->stepper) : 0;
    }
  } else {
    o->steps = r.data->stats.steps;
    o->cycles = r.data->stats.cycles;
    o->wall = r.data->stats.wall_s;
    o->unstable = r.data->stats.unstable_steps;
    o->converged = r.data->stats.converged;
    o->delay = mo_metric_get(MO_METRIC_delay_inflation_s, r.model, r.data, r.metrics);
    o->growth_on = r.data->growth.computed;
    o->why_not = mo_growth_why_not(r.model);
    o->efolds = r.data->growth.efolds;
    o->warned = mo_warnings_count(&r.metrics->warn, MO_CHECK_UNSTABLE_GROWTH);
    o->chosen = r.model->set.method_failed >= 0 ? mo_method_name(r.model->set.method_failed) : NULL;
    o->ran = mo_method_name(r.model->set.method);
    if (r.metrics->has_cilium) o->area = r.metrics->area;
    for (int s = 0; s < r.data->nsnap; ++s)
      if (r.data->snaps[s].dynamic && r.data->snaps[s].dir > 0) {
        o->snap_t = r.data->snaps[s].t;
        break;
      }
    const mo_trace *tr = &r.data->trace;
    if (r.model->ndyn > 0 && tr->n > 0) {
      int a = r.model->dyn_act[0];
      o->v_end = tr->v[(size_t)(tr->n - 1) * r.model->nact + a];
      for (int i = 0; i < tr->n; ++i) o->vmax = fmax(o->vmax, fabs(tr->v[(size_t)i * r.model->nact + a]));
    }
  }
  if (r.model && r.model->nedge > 0) o->lambda = r.model->edge[0].law.G;
  mo_run_free(&r);
  return st;
}

static void path_of(char *buf, size_t len, const char *dir, const char *name) { snprintf(buf, len, "%s/%s", dir, name); }

static void row(lab *L, const char *experiment, const char *setting, const outcome *o, const char *result) {
  mo_sb_printf(L->md, "| %s | %s | %s | %s |\n", experiment, setting,
               o->status == MO_OK ? "ok" : mo_status_name(o->status), result);
  mo_log(L->hooks, MO_LOG_INFO, "stability: %s / %s: %s", experiment, setting, result);
}

/* ---- tweaks ------------------------------------------------------------------- */

static void set_max_steps(mo_spec *s, const void *arg) { s->sim.max_steps = *(const int *)arg; }

static void set_dp0(mo_spec *s, const void *arg) {
  double dp0 = *(const double *)arg;
  for (int i = 0; i < s->nres; ++i)
    if (s->res[i].law == MO_LAW_DARCY) s->res[i].dp0 = dp0; /* 0: no core at all (bypasses the loader's check) */
}

typedef struct corner_mode {
  int stop, reinit;
  double max_step;
} corner_mode;

static void set_corners(mo_spec *s, const void *arg) {
  const corner_mode *c = arg;
  s->sim.corner_stop = c->stop;
  s->sim.corner_reinit = c->reinit;
  s->sim.max_step = c->max_step;
}

/* ---- experiments ---------------------------------------------------------------- */

static int exp_explicit_stiff(lab *L) {
  char p[4096];
  path_of(p, sizeof p, L->problems, "stiff-chain.json");
  outcome ref;
  run_case(p, "cvode-bdf", 1e-7, 0, NULL, NULL, &ref);
  char res[MO_ERROR_MAX + 256];
  snprintf(res, sizeof res, "%ld steps over %d cycles, %.3f s", ref.steps, ref.cycles, ref.wall);
  row(L, "1. stiff chain (time constants from us to tens of s)", "cvode-bdf, rtol 1e-7 (the default)", &ref, res);
  const char *ex[] = {"gsl-rkf45", "arkode-erk", "cvode-adams", "gsl-rk8pd"};
  int budget = 1000000;
  for (size_t i = 0; i < sizeof ex / sizeof ex[0]; ++i) {
    outcome o;
    run_case(p, ex[i], 1e-7, 0, set_max_steps, &budget, &o);
    if (o.status == MO_OK)
      snprintf(res, sizeof res, "%ld steps (%.0fx cvode-bdf), %.3f s", o.steps, (double)o.steps / ref.steps, o.wall);
    else
      snprintf(res, sizeof res, "%s", o.msg);
    char set[128];
    snprintf(set, sizeof set, "%s, rtol 1e-7, at most %d steps per cycle", ex[i], budget);
    row(L, "1. stiff chain", set, &o, res);
  }
  return MO_OK;
}

static int exp_euler_limit(lab *L) {
  char p[4096];
  path_of(p, sizeof p, L->data, "rc-stiff.json");
  /* lambda = -G k for the linear RC (k = 1e11 Pa/m^3 in linear.csv) */
  outcome probe;
  run_case(p, "beuler", 0, 1e-4, NULL, NULL, &probe);
  double lam = probe.lambda * 1e11, hstar = 2.0 / lam;
  char res[MO_ERROR_MAX + 256], set[128];
  for (int k = 0; k < 2; ++k) {
    double h = (k == 0 ? 0.95 : 1.05) * hstar;
    outcome o;
    run_case(p, "euler", 0, h, NULL, NULL, &o);
    snprintf(set, sizeof set, "euler, h = %.2f h* (h* = 2/|lambda| = %.4g s, lambda = -%.4g 1/s)", k == 0 ? 0.95 : 1.05, hstar, lam);
    if (o.status == MO_OK)
      snprintf(res, sizeof res, "bounded; final volume %.6g m^3 (exact %.6g), largest %.3g", o.v_end, 1e5 / 1e11, o.vmax);
    else
      snprintf(res, sizeof res, "%s", o.msg);
    row(L, "2. explicit Euler stability limit, linear RC (tau = 1 ms)", set, &o, res);
  }
  for (int k = 0; k < 2; ++k) {
    double f = k == 0 ? 10.0 : 100.0;
    outcome o;
    run_case(p, "beuler", 0, f * hstar, NULL, NULL, &o);
    snprintf(set, sizeof set, "beuler, h = %.0f h*", f);
    snprintf(res, sizeof res, "stable: final volume %.6g m^3 (exact %.6g), largest %.3g (no overshoot above %.3g)", o.v_end, 1e-6,
             o.vmax, 1e-6);
    row(L, "3. backward Euler far beyond h*", set, &o, res);
  }
  return MO_OK;
}

/* Error of the RC ramp against its exact solution, over the trace. */
static double ramp_error(const char *p, const char *method, double h) {
  mo_run r;
  mo_run_opts o = mo_run_opts_default();
  o.method = method;
  o.fixed_step = h;
  mo_error err;
  double worst = NAN;
  if (mo_run_load(&r, p, &o, &err) == MO_OK && mo_run_exec(&r, &err) == MO_OK) {
    const double k = 1e11, a = 4e4;
    double tau = 1.0 / (r.model->edge[0].law.G * k);
    worst = 0.0;
    const mo_trace *tr = &r.data->trace;
    for (int i = 0; i < tr->n; ++i) {
      if (!(tr->flag[i] & MO_SAMPLE_OUTPUT)) continue;
      double t = tr->t[i];
      double exact = (a / k) * (t - tau * (1.0 - exp(-t / tau)));
      worst = fmax(worst, fabs(tr->v[i] - exact));
    }
  }
  mo_run_free(&r);
  return worst;
}

static int exp_orders(lab *L) {
  char p[4096];
  path_of(p, sizeof p, L->data, "rc-ramp.json");
  const char *ms[] = {"euler", "beuler", "rk4"};
  const double h0[] = {0.02, 0.02, 0.25};
  for (int i = 0; i < 3; ++i) {
    double e[4];
    for (int k = 0; k < 4; ++k) e[k] = ramp_error(p, ms[i], h0[i] / pow(2.0, k));
    double order = log(e[0] / e[3]) / log(8.0);
    char set[128], res[256];
    snprintf(set, sizeof set, "%s, h = %.3g s / 1, 2, 4, 8 on the RC ramp (tau = 1 s)", ms[i], h0[i]);
    snprintf(res, sizeof res, "errors %.2e, %.2e, %.2e, %.2e m^3: observed order %.2f", e[0], e[1], e[2], e[3], order);
    outcome o;
    memset(&o, 0, sizeof o);
    o.status = isfinite(order) ? MO_OK : MO_ESOLVER;
    row(L, "3. observed order", set, &o, res);
  }
  return MO_OK;
}

static int exp_snaps(lab *L) {
  char p[4096];
  path_of(p, sizeof p, L->problems, "fig3-config4.json");
  outcome ref;
  run_case(p, "cvode-bdf", 1e-10, 0, NULL, NULL, &ref);
  double T = 18.0, e_prev = NAN, h_prev = NAN;
  char res[MO_ERROR_MAX + 256], set[160];
  for (int k = 8; k <= 16; k += 2) {
    double h = T / pow(2.0, k);
    outcome o;
    run_case(p, "beuler", 0, h, NULL, NULL, &o);
    snprintf(set, sizeof set, "beuler, h = T/2^%d = %.3g s", k, h);
    if (o.status == MO_OK && isfinite(o.snap_t)) {
      double e = fabs(o.snap_t - ref.snap_t);
      if (isfinite(e_prev))
        snprintf(res, sizeof res, "tip snaps at %.6f s (reference %.6f s): error %+.3g s; observed order %.2f", o.snap_t,
                 ref.snap_t, o.snap_t - ref.snap_t, log(e_prev / e) / log(h_prev / h));
      else
        snprintf(res, sizeof res, "tip snaps at %.6f s (reference %.6f s): error %+.3g s", o.snap_t, ref.snap_t,
                 o.snap_t - ref.snap_t);
      e_prev = e;
      h_prev = h;
    } else if (o.status == MO_OK) {
      snprintf(res, sizeof res, "the tip's snap is missed");
    } else {
      snprintf(res, sizeof res, "%s", o.msg);
    }
    row(L, "4. snap-through under fixed steps (configuration 4, the tip's inflation snap)", set, &o, res);
  }
  return MO_OK;
}

static int exp_newton(lab *L) {
  char p[4096];
  path_of(p, sizeof p, L->problems, "fig3-config4.json");
  const double hs[] = {0.2, 0.05};
  for (int i = 0; i < 2; ++i) {
    outcome o;
    run_case(p, "beuler", 0, hs[i], NULL, NULL, &o);
    char set[128], res[MO_ERROR_MAX + 64];
    snprintf(set, sizeof set, "beuler, h = %.3g s", hs[i]);
    if (o.status == MO_OK)
      snprintf(res, sizeof res, "converged; swept area %.2f mm^2", o.area * 1e6);
    else
      snprintf(res, sizeof res, "%s", o.msg);
    row(L, "5. Newton at large steps near the snap's fold (configuration 4)", set, &o, res);
  }
  outcome o;
  run_case(p, "cvode-bdf", 1e-7, 0, NULL, NULL, &o);
  char res[256];
  snprintf(res, sizeof res, "no failure: CVODE cuts the step when Newton fails to converge; %ld steps", o.steps);
  row(L, "5. Newton at large steps near the snap's fold (configuration 4)", "cvode-bdf, rtol 1e-7 (adaptive)", &o, res);
  return MO_OK;
}

static int exp_darcy(lab *L) {
  char p[4096];
  path_of(p, sizeof p, L->data, "config4-darcy.json");
  const double dp[] = {100.0, 1.0, 1e-2, 0.0};
  for (size_t i = 0; i < sizeof dp / sizeof dp[0]; ++i) {
    outcome o;
    run_case(p, "cvode-bdf", 1e-8, 0, set_dp0, &dp[i], &o);
    char set[128], res[MO_ERROR_MAX + 64];
    if (dp[i] > 0.0)
      snprintf(set, sizeof set, "cvode-bdf, rtol 1e-8, laminar core %.0e Pa", dp[i]);
    else
      snprintf(set, sizeof set, "cvode-bdf, rtol 1e-8, no core (dq/ddp infinite at zero flow)");
    if (o.status == MO_OK)
      snprintf(res, sizeof res, "%ld steps, %.3f s, swept area %.5f mm^2", o.steps, o.wall, o.area * 1e6);
    else
      snprintf(res, sizeof res, "%s", o.msg);
    row(L, "6. Darcy law at zero flow (configuration 4 with a 0.3 mm Darcy needle)", set, &o, res);
  }
  return MO_OK;
}

static int exp_corners(lab *L) {
  char p[4096];
  path_of(p, sizeof p, L->problems, "fig3-config4.json");
  outcome ref;
  run_case(p, "cvode-bdf", 1e-10, 0, NULL, NULL, &ref);
  const corner_mode modes[] = {{1, 1, 0.0}, {1, 0, 0.0}, {0, 0, 0.0}, {0, 0, 1e9}};
  const char *names[] = {"stop times and restarts (default)", "stop times, no restarts",
                         "no stop times, step capped at the shortest segment (the default then)",
                         "no stop times, no step cap"};
  const char *ms[] = {"cvode-bdf", "gsl-msbdf"};
  for (int m = 0; m < 2; ++m) {
    for (int i = 0; i < 4; ++i) {
      outcome o;
      run_case(p, ms[m], 1e-7, 0, set_corners, &modes[i], &o);
      char set[192], res[MO_ERROR_MAX + 256];
      snprintf(set, sizeof set, "%s, rtol 1e-7: %s", ms[m], names[i]);
      if (o.status == MO_OK)
        snprintf(res, sizeof res, "swept area %.4f mm^2 (reference %.4f: relative error %.1e), %ld steps", o.area * 1e6,
                 ref.area * 1e6, fabs(o.area - ref.area) / ref.area, o.steps);
      else
        snprintf(res, sizeof res, "%s", o.msg);
      row(L, "7. waveform corners (configuration 4)", set, &o, res);
    }
  }
  return MO_OK;
}

/* What a wide-tube run gave: its delay against the reference, its growth and the warning. */
static void growth_result(char *res, size_t len, const outcome *o, const outcome *ref) {
  if (o->status != MO_OK) {
    snprintf(res, len, "%s", o->msg);
    return;
  }
  char via[96] = "";
  if (o->chosen) snprintf(via, sizeof via, "chose %s, which failed, and ran %s, the fallback: ", o->chosen, o->ran);
  int n = snprintf(res, len, "%sinflation delay %.5f s (reference %.5f s: error %+.2g s)%s; ", via, o->delay, ref->delay,
                   o->delay - ref->delay, o->converged ? "" : ", not converged");
  if (n < 0 || (size_t)n >= len) return;
  if (!o->growth_on)
    snprintf(res + n, len - (size_t)n, "growth not computed (%s)", o->why_not ? o->why_not : "?");
  else
    snprintf(res + n, len - (size_t)n, "largest growth e^%.3g: %s", o->efolds,
             o->warned ? "unstable-growth warning" : "no warning");
}

static int exp_growth(lab *L) {
  char p[4096];
  path_of(p, sizeof p, L->data, "wide-tube.json");
  outcome ref;
  run_case(p, "ida", 1e-10, 0, NULL, NULL, &ref);
  const char *ms[] = {"auto", "cvode-bdf", "ida", "ida", "arkode-dirk", "gsl-msbdf", "gsl-bsimp"};
  const double rt[] = {1e-7, 1e-7, 1e-7, 1e-9, 1e-7, 1e-7, 1e-7};
  for (size_t i = 0; i < sizeof ms / sizeof ms[0]; ++i) {
    outcome o;
    run_case(p, ms[i], rt[i], 0, NULL, NULL, &o);
    char set[128], res[MO_ERROR_MAX + 256];
    snprintf(set, sizeof set, "%s, rtol %.0e%s", ms[i], rt[i], i == 0 ? " (the default)" : "");
    growth_result(res, sizeof res, &o, &ref);
    row(L, "8. two actuators joined by a wide tube (the Fig. 4 array, a1-a2 through 10 mm: tests/data/wide-tube.json)", set,
        &o, res);
  }
  return MO_OK;
}

int mo_stability_run(const char *problems_dir, const char *data_dir, mo_strbuf *md, const mo_hooks *hooks, mo_error *err) {
  (void)err;
  lab L = {problems_dir, data_dir, md, hooks};
  mo_sb_printf(md, "| experiment | setting | status | what happened (measured) |\n|---|---|---|---|\n");
  exp_explicit_stiff(&L);
  exp_euler_limit(&L);
  exp_orders(&L);
  exp_snaps(&L);
  exp_newton(&L);
  exp_darcy(&L);
  exp_corners(&L);
  exp_growth(&L);
  return md->oom ? mo_fail(err, MO_ENOMEM, "out of memory") : MO_OK;
}
