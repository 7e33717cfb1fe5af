/*
 * sim.c: the periodic-steady-state simulator (method in morpho/sim.h).
 */
#include "morpho/sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "morpho/method.h"
#include "morpho/stepper.h"
#include "morpho/system.h"

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double mo_sim_pc_volume(const mo_model *m, mo_data *d, int a, double P) {
  return mo_curve_volume_on_branch(m->act[a].curve, d->acc_p[a], d->branch[a], P);
}

/* ---- recording -------------------------------------------------------------- */

typedef struct run {
  const mo_model *m;
  mo_data *d;
  mo_error *err;
  double t0, T, eps; /* cycle start, period, time tolerance */
  double t_dyn;      /* time the dynamic state is at */
  long cycle_steps0; /* stepper steps at the cycle's start */
} run;

/* Fill the volumes of all actuators at time t from the dynamic state and
 * the branches (sources must be evaluated at t). */
static void fill_volumes(run *r) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  if (m->ndyn > 0) {
    mo_system_volumes(m, d, d->y, d->ytmp);
    for (int i = 0; i < m->ndyn; ++i) d->v[m->dyn_act[i]] = d->ytmp[i];
  }
  for (int k = 0; k < m->npc; ++k) {
    int a = m->pc_act[k];
    d->v[a] = mo_sim_pc_volume(m, d, a, d->p_src[m->act[a].src]);
  }
}

/* Append a sample of the current d->v and d->p_src at absolute time t. */
static void record(run *r, double t, unsigned char flag) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  mo_trace *tr = &d->trace;
  if (tr->n >= tr->cap) {
    tr->overflow++;
    return;
  }
  int n = tr->n++;
  tr->t[n] = t - r->t0;
  tr->flag[n] = flag;
  memcpy(tr->v + (size_t)n * m->nact, d->v, (size_t)m->nact * sizeof *d->v);
  memcpy(tr->ps + (size_t)n * m->nsrc, d->p_src, (size_t)m->nsrc * sizeof *d->p_src);
  /* volumetric edge flows from the node pressures (level-independent) */
  for (int e = 0; e < m->nedge; ++e) {
    const mo_edge *ed = &m->edge[e];
    double pa, pb;
    if (ed->act_a >= 0 && m->act[ed->act_a].kind == MO_ACT_DYNAMIC)
      mo_curve_pressure(m->act[ed->act_a].curve, d->acc_p[ed->act_a], d->v[ed->act_a], &pa, NULL);
    else
      pa = d->p_src[ed->a.src];
    if (ed->act_b >= 0 && m->act[ed->act_b].kind == MO_ACT_DYNAMIC)
      mo_curve_pressure(m->act[ed->act_b].curve, d->acc_p[ed->act_b], d->v[ed->act_b], &pb, NULL);
    else
      pb = d->p_src[ed->b.src];
    tr->q[(size_t)n * m->nedge + e] = mo_flow(&ed->law, pa - pb, NULL);
  }
}

/* ---- quasi-static events -------------------------------------------------- */

static int cmp_event(const void *x, const void *y) {
  const mo_snap *a = x, *b = y;
  if (a->t != b->t) return a->t < b->t ? -1 : 1;
  if (a->act != b->act) return a->act - b->act;
  /* events of one actuator keep their order: they carry increasing from/to
   * when inflating and decreasing when deflating */
  return a->dir > 0 ? a->from - b->from : b->from - a->from;
}

static int push_event(run *r, double t, int a, int from, int to, int dir, double P) {
  mo_data *d = r->d;
  if (d->nq >= d->qcap)
    return mo_fail(r->err, MO_EINTERNAL, "quasi-static event buffer full (%d)", d->qcap);
  mo_snap *e = &d->qev[d->nq++];
  e->t = t;
  e->t_end = t;
  e->act = a;
  e->from = from;
  e->to = to;
  e->dir = dir;
  e->p = P;
  e->dynamic = 0;
  return MO_OK;
}

static int no_state(run *r, int a, double P, double t) {
  const mo_curve *c = r->m->act[a].curve;
  return mo_fail(r->err, MO_ENOSTATE,
                 "actuator '%s': no stable branch of curve %s at %g Pa (t = %.6g s), expected the imposed pressure within its rising branches",
                 r->m->act[a].id, c->name, P, t);
}

/* Events of every pressure-controlled actuator on [ta, tb): consistency
 * snaps at ta, then exact crossings of branch peaks/valleys. */
static int qs_events(run *r, double ta, double tb) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  d->nq = 0;
  for (int k = 0; k < m->npc; ++k) {
    int a = m->pc_act[k];
    int s = m->act[a].src;
    const mo_curve *c = m->act[a].curve;
    double P0 = d->seg_p0[s] + d->seg_slope[s] * (ta - d->seg_t0);
    double slope = d->seg_slope[s];
    double Pend = P0 + slope * (tb - ta);
    int b = d->branch[a];
    int st;
    while (P0 > c->branch[b].p_hi) {
      int b2 = mo_curve_snap_target(c, b, P0, +1);
      if (b2 < 0) return no_state(r, a, P0, ta);
      if ((st = push_event(r, ta, a, b, b2, +1, P0)) != MO_OK) return st;
      b = b2;
    }
    while (P0 < c->branch[b].p_lo) {
      int b2 = mo_curve_snap_target(c, b, P0, -1);
      if (b2 < 0) return no_state(r, a, P0, ta);
      if ((st = push_event(r, ta, a, b, b2, -1, P0)) != MO_OK) return st;
      b = b2;
    }
    if (slope > 0.0) {
      while (isfinite(c->branch[b].p_hi) && Pend > c->branch[b].p_hi) {
        double Ps = c->branch[b].p_hi;
        double ts = ta + (Ps - P0) / slope;
        if (ts < ta) ts = ta;
        if (ts >= tb - r->eps) break; /* the next segment's consistency check takes it */
        int b2 = mo_curve_snap_target(c, b, Ps, +1);
        if (b2 < 0) return no_state(r, a, Pend, ts);
        if ((st = push_event(r, ts, a, b, b2, +1, Ps)) != MO_OK) return st;
        b = b2;
      }
    } else if (slope < 0.0) {
      while (isfinite(c->branch[b].p_lo) && Pend < c->branch[b].p_lo) {
        double Ps = c->branch[b].p_lo;
        double ts = ta + (Ps - P0) / slope;
        if (ts < ta) ts = ta;
        if (ts >= tb - r->eps) break;
        int b2 = mo_curve_snap_target(c, b, Ps, -1);
        if (b2 < 0) return no_state(r, a, Pend, ts);
        if ((st = push_event(r, ts, a, b, b2, -1, Ps)) != MO_OK) return st;
        b = b2;
      }
    }
  }
  qsort(d->qev, (size_t)d->nq, sizeof *d->qev, cmp_event);
  return MO_OK;
}

/* Apply one event at its time: sample before, the traced path, after. */
static int apply_event(run *r, mo_snap *e) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  int a = e->act;
  const mo_curve *c = m->act[a].curve;
  double vb = mo_curve_volume_on_branch(c, d->acc_p[a], e->from, e->p);
  double va = mo_curve_volume_on_branch(c, d->acc_p[a], e->to, e->p);
  d->branch[a] = e->from;
  fill_volumes(r);
  d->v[a] = vb;
  record(r, e->t, MO_SAMPLE_SNAP);
  int np = m->set.snap_path_points;
  for (int j = 1; j <= np; ++j) {
    d->v[a] = vb + (va - vb) * (double)j / (double)(np + 1);
    record(r, e->t, MO_SAMPLE_SNAP);
  }
  d->branch[a] = e->to;
  d->v[a] = va;
  record(r, e->t, MO_SAMPLE_SNAP);
  if (d->nsnap < d->snap_cap) {
    mo_snap *s = &d->snaps[d->nsnap++];
    *s = *e;
    s->t = e->t - r->t0;
    s->t_end = s->t;
    s->v_before = vb;
    s->v_after = va;
  }
  return MO_OK;
}

/* ---- dynamic part ----------------------------------------------------------- */

static int check_work(run *r) {
  mo_data *d = r->d;
  long used = d->stepper->ops->steps(d->stepper) - r->cycle_steps0;
  if (used > r->m->set.max_steps)
    return mo_fail(r->err, MO_EWORK, "method %s: too much work at t = %.6g s (more than %d steps in one cycle)",
                   mo_method_name(r->m->set.method), r->t_dyn, r->m->set.max_steps);
  return MO_OK;
}

static int state_finite(const mo_model *m, const mo_data *d) {
  for (int i = 0; i < m->ndyn; ++i)
    if (!isfinite(d->y[i])) return 0;
  return 1;
}

/* Bounded-state check: a volume far beyond every curve's table means the
 * integration has diverged (an unstable explicit step, for instance). */
static int check_bounded(run *r) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  if (!state_finite(m, d))
    return mo_fail(r->err, MO_EDIVERGED, "method %s: solution diverged at t = %.6g s (state is not finite)",
                   mo_method_name(m->set.method), r->t_dyn);
  for (int i = 0; i < m->ndyn; ++i) {
    const mo_actuator *a = &m->act[m->dyn_act[i]];
    double v = d->v[m->dyn_act[i]];
    double lo = a->curve->v[0] - 10.0 * a->vscale, hi = a->curve->v[a->curve->n - 1] + 10.0 * a->vscale;
    if (v < lo || v > hi)
      return mo_fail(r->err, MO_EDIVERGED,
                     "method %s: solution diverged at t = %.6g s (actuator '%s' at %g m^3, ten volume ranges outside its curve)",
                     mo_method_name(m->set.method), r->t_dyn, a->id, v);
  }
  return MO_OK;
}

/* Advance the dynamic state to t (recording root crossings on the way). */
static int advance_to(run *r, double t, double tstop) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  if (m->ndyn == 0 || t <= r->t_dyn + r->eps) {
    r->t_dyn = t > r->t_dyn ? t : r->t_dyn;
    mo_system_sources(m, d, t);
    fill_volumes(r);
    return MO_OK;
  }
  while (r->t_dyn < t - r->eps) {
    double tret;
    int root = 0;
    int st = d->stepper->ops->advance(d->stepper, t, tstop, d->y, &tret, &root, r->err);
    r->t_dyn = tret;
    if (st != MO_OK) return st;
    if ((st = check_work(r)) != MO_OK) return st;
    if (d->interrupt && *d->interrupt)
      return mo_fail(r->err, MO_EINTERRUPTED, "interrupted at t = %.6g s", tret);
    if (!root) break;
    for (int k = 0; k < m->nroot; ++k) {
      if (!d->root_flags[k]) continue;
      if (d->ncross < d->cross_cap) {
        mo_crossing *c = &d->cross[d->ncross++];
        c->t = tret - r->t0;
        c->root = k;
        c->dir = d->root_flags[k] > 0 ? +1 : -1;
      }
    }
    mo_system_sources(m, d, tret);
    fill_volumes(r);
    if ((st = check_bounded(r)) != MO_OK) return st;
    record(r, tret, MO_SAMPLE_ROOT);
  }
  r->t_dyn = t;
  mo_system_sources(m, d, t);
  fill_volumes(r);
  return check_bounded(r);
}

/* ---- one cycle ------------------------------------------------------------- */

typedef struct grid {
  int na, no; /* points on each grid */
  int ka, ko; /* next index on each grid */
} grid;

static double grid_time(const run *r, const grid *g, unsigned char *flag) {
  double ta = g->ka < g->na ? r->t0 + r->T * (double)g->ka / (double)(g->na - 1) : INFINITY;
  double to = g->ko < g->no ? r->t0 + r->T * (double)g->ko / (double)(g->no - 1) : INFINITY;
  double t = ta < to ? ta : to;
  *flag = 0;
  if (fabs(ta - t) <= r->eps) *flag |= MO_SAMPLE_ANALYSIS;
  if (fabs(to - t) <= r->eps) *flag |= MO_SAMPLE_OUTPUT;
  return t;
}

static void grid_next(grid *g, unsigned char flag) {
  if (flag & MO_SAMPLE_ANALYSIS) g->ka++;
  if (flag & MO_SAMPLE_OUTPUT) g->ko++;
}

static int run_cycle(run *r, int first) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  grid g = {m->set.analysis_samples, m->set.samples, 0, 0};
  d->trace.n = 0;
  d->trace.overflow = 0;
  d->nsnap = 0;
  d->ncross = 0;
  if (m->ndyn > 0) r->cycle_steps0 = d->stepper->ops->steps(d->stepper);
  for (int j = 0; j < m->ncorner; ++j) {
    double ta = r->t0 + m->corner[j];
    double tb = r->t0 + (j + 1 < m->ncorner ? m->corner[j + 1] : r->T);
    mo_system_segment(m, d, ta, tb);
    mo_system_sources(m, d, ta);
    int st;
    if (m->ndyn > 0 && ((first && j == 0) || m->set.corner_reinit)) {
      if (d->stats.restarts > 0 && d->stepper->ops->supplied) {
        double s = d->stepper->ops->supplied(d->stepper);
        if (isfinite(s)) d->stats.supplied += s;
      }
      if ((st = d->stepper->ops->start(d->stepper, ta, d->y, r->err)) != MO_OK) return st;
      d->stats.restarts++;
    }
    if ((st = qs_events(r, ta, tb)) != MO_OK) return st;
    double tstop = m->set.corner_stop ? tb : INFINITY;
    int iq = 0;
    for (;;) {
      unsigned char gflag;
      double tg = grid_time(r, &g, &gflag);
      if (tg < ta) tg = ta;
      double tq = iq < d->nq ? d->qev[iq].t : INFINITY;
      double target = tg < tq ? tg : tq;
      int at_end = target >= tb - r->eps;
      if (at_end) target = tb;
      if ((st = advance_to(r, target, tstop)) != MO_OK) return st;
      if (at_end) break;
      if (tq <= target) {
        /* all events at this instant, in order */
        double te = d->qev[iq].t;
        while (iq < d->nq && d->qev[iq].t <= te) {
          if ((st = apply_event(r, &d->qev[iq])) != MO_OK) return st;
          ++iq;
        }
        continue;
      }
      fill_volumes(r);
      record(r, tg, gflag);
      grid_next(&g, gflag);
    }
    /* apply the segment's remaining events (none by construction) */
    for (; iq < d->nq; ++iq) {
      int st2 = apply_event(r, &d->qev[iq]);
      if (st2 != MO_OK) return st2;
    }
    if (d->interrupt && *d->interrupt)
      return mo_fail(r->err, MO_EINTERRUPTED, "interrupted at t = %.6g s", tb);
  }
  /* the closing sample at t0 + T: the end of the last segment */
  unsigned char gflag;
  double tg = grid_time(r, &g, &gflag);
  (void)tg;
  mo_system_sources(m, d, r->t0 + r->T);
  fill_volumes(r);
  record(r, r->t0 + r->T, gflag ? gflag : MO_SAMPLE_ANALYSIS);
  return MO_OK;
}

/* ---- dynamic snap pairing ------------------------------------------------- */

/* Pair the cycle's root crossings into snaps: entering an unstable region
 * (a peak crossed upwards, or a valley downwards) followed, for the same
 * actuator, by leaving it on the far side. Crossings are circular in the
 * periodic cycle. */
static void pair_dynamic_snaps(run *r) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  int nc = d->ncross;
  for (int i = 0; i < nc; ++i) {
    const mo_crossing *c = &d->cross[i];
    int k = c->root;
    int kind = m->root_kind[k], dir = c->dir;
    int enter = (kind == +1 && dir == +1) || (kind == -1 && dir == -1);
    if (!enter) continue;
    int dyn = m->root_dyn[k];
    for (int s = 1; s <= nc; ++s) {
      const mo_crossing *x = &d->cross[(i + s) % nc];
      if (m->root_dyn[x->root] != dyn) continue;
      int kx = m->root_kind[x->root];
      int bx = m->root_branch[x->root], bk = m->root_branch[k];
      int exit_ok = (dir == +1 && kx == -1 && x->dir == +1 && bx == bk + 1) ||
                    (dir == -1 && kx == +1 && x->dir == -1 && bx == bk - 1);
      if (exit_ok && d->nsnap < d->snap_cap) {
        mo_snap *sn = &d->snaps[d->nsnap++];
        sn->t = c->t;
        sn->t_end = x->t;
        sn->act = m->dyn_act[dyn];
        sn->dir = dir;
        sn->from = bk;
        sn->to = bx;
        sn->v_before = m->root_v[k];
        sn->v_after = m->root_v[x->root];
        sn->p = NAN;
        sn->dynamic = 1;
      }
      break; /* the next crossing of this actuator decides: exit or return */
    }
  }
}

/* ---- the periodic loop -------------------------------------------------------- */

int mo_simulate(const mo_model *m, mo_data *d, mo_error *err) {
  int st = mo_data_bind(d, m, err);
  if (st != MO_OK) return st;
  double wall0 = now_s();
  run r;
  memset(&r, 0, sizeof r);
  r.m = m;
  r.d = d;
  r.err = err;
  r.T = m->period;
  r.eps = 1e-12 * m->period;
  d->global_sources = !m->set.corner_stop;
  if (m->ndyn > 0 && !d->stepper) {
    if ((st = mo_stepper_make(m, d, &d->stepper, err)) != MO_OK) return st;
    d->stepper_method = m->set.method;
  }
  /* initial state */
  for (int i = 0; i < m->nact; ++i) d->v[i] = m->act[i].v0;
  for (int k = 0; k < m->npc; ++k) {
    int a = m->pc_act[k];
    int b = mo_curve_branch_at(m->act[a].curve, m->act[a].v0);
    if (b < 0)
      return mo_fail(err, MO_ESCENE, "%s: actuators: initial volume %g m^3 of pressure-controlled '%s' lies in an unstable part of its PV curve, expected a volume on a rising branch",
                     m->file, m->act[a].v0, m->act[a].id);
    d->branch[a] = b;
  }
  for (int i = 0; i < m->ndyn; ++i) d->ydot[i] = m->act[m->dyn_act[i]].v0;
  if (m->ndyn > 0) {
    mo_system_state(m, d, d->ydot, d->y);
    for (int i = 0; i < m->ndyn; ++i) d->v_guess[i] = d->ydot[i];
  }
  /* start-of-cycle branches and the initial state, for the residual and
   * the mass balance */
  int *bs = malloc((size_t)m->nact * sizeof *bs);
  double *y_first = malloc((size_t)(m->ndyn > 0 ? m->ndyn : 1) * sizeof *y_first);
  if (!bs || !y_first) {
    free(bs);
    free(y_first);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  mo_stats s0;
  memset(&s0, 0, sizeof s0);
  if (m->ndyn > 0) d->stepper->ops->stats(d->stepper, &s0);
  memcpy(y_first, d->y, (size_t)m->ndyn * sizeof *d->y);
  mo_system_segment(m, d, 0.0, m->ncorner > 1 ? m->corner[1] : m->period);
  mo_system_sources(m, d, 0.0);
  r.t_dyn = 0.0;
  for (int c = 0; c < m->set.max_cycles; ++c) {
    r.t0 = c * r.T;
    /* start-of-cycle state (pressure-controlled volumes at the start are
     * taken after the first segment's consistency snaps: from the trace) */
    for (int i = 0; i < m->nact; ++i) bs[i] = d->branch[i];
    st = run_cycle(&r, c == 0);
    if (st != MO_OK) break;
    d->stats.cycles = c + 1;
    /* residual: the cycle's first and last recorded samples */
    const mo_trace *tr = &d->trace;
    double res = 0.0;
    if (tr->n >= 2) {
      const double *v0 = tr->v, *v1 = tr->v + (size_t)(tr->n - 1) * m->nact;
      for (int i = 0; i < m->nact; ++i) {
        double e = fabs(v1[i] - v0[i]) / m->act[i].vscale;
        if (e > res) res = e;
      }
    }
    for (int i = 0; i < m->nact; ++i)
      if (m->act[i].kind == MO_ACT_PRESSURE && bs[i] != d->branch[i] && res < 1.0) res = 1.0;
    d->stats.residual = res;
    if (res < m->set.periodic_tol) {
      d->stats.converged = 1;
      break;
    }
  }
  if (st == MO_OK && m->ndyn > 0) {
    double s = d->stepper->ops->supplied ? d->stepper->ops->supplied(d->stepper) : NAN;
    d->stats.supplied += s;
    double stored = 0.0;
    for (int i = 0; i < m->ndyn; ++i) stored += d->y[i] - y_first[i];
    d->stats.stored = stored;
    d->stats.mass_balance_ok = isfinite(d->stats.supplied);
    d->stats.cycle_steps = d->stepper->ops->steps(d->stepper) - r.cycle_steps0;
    mo_stats s1;
    memset(&s1, 0, sizeof s1);
    d->stepper->ops->stats(d->stepper, &s1);
    d->stats.steps = s1.steps - s0.steps;
    d->stats.rhs_evals = s1.rhs_evals - s0.rhs_evals;
    d->stats.jac_evals = s1.jac_evals - s0.jac_evals;
    d->stats.lin_setups = s1.lin_setups - s0.lin_setups;
    d->stats.err_fails = s1.err_fails - s0.err_fails;
    d->stats.nl_iters = s1.nl_iters - s0.nl_iters;
    d->stats.nl_fails = s1.nl_fails - s0.nl_fails;
  }
  if (st == MO_OK) pair_dynamic_snaps(&r);
  free(bs);
  free(y_first);
  d->stats.wall_s = now_s() - wall0;
  return st;
}
