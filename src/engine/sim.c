/*
 * sim.c: the periodic-steady-state simulator (method in engine/sim.h).
 *
 * Cycles are integrated without recording until the periodic residual is
 * below tolerance, or is predicted to be at the next cycle (recording
 * ahead, engine/periodic.h); then one more cycle is integrated and recorded,
 * the result when its own residual is below tolerance.  The
 * recorded cycle's samples are the union of
 *   - a uniform analysis grid (analysis_samples per period),
 *   - the uniform output grid (samples per period),
 *   - points following the integrator: each step's end and analysis_substeps
 *     - 1 interior points from its dense output, at most one per cell of a
 *     fine grid (analysis_fine per period), so the samples concentrate where
 *     the solution changes fast but stay bounded for tiny steps,
 *   - every quasi-static snap (before, optional traced path, after) and every
 *     root of the branch-boundary functions,
 *   - each corner's left limit, and its right limit where a source jumps
 *     there, so that the jump lies between two samples at its time.
 */
#include "engine/sim.h"

#include "engine/cycle.h"
#include "engine/periodic.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/clock.h"
#include "base/hooks.h"
#include "engine/steppers/method.h"
#include "engine/steppers/stepper.h"
#include "engine/system.h"

double mo_sim_pc_volume(const mo_model *m, mo_data *d, int a, double P) {
  return mo_curve_volume_on_branch(m->act[a].curve, &d->acc_p[a], d->branch[a], P);
}

typedef mo_cycle run;

/* ---- recording -------------------------------------------------------------- */

/* Volumes of all actuators from a dynamic state y and the branches, with
 * the sources evaluated at the sample's time (d->p_src). */
static void fill_volumes(run *r, const double *y) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  if (m->ndyn > 0) {
    mo_system_volumes(m, d, y, d->ydot);
    for (int i = 0; i < m->ndyn; ++i) d->v[m->dyn_act[i]] = d->ydot[i];
  }
  for (int k = 0; k < m->npc; ++k) {
    int a = m->pc_act[k];
    d->v[a] = mo_sim_pc_volume(m, d, a, d->p_src[m->act[a].src]);
  }
}

/* Store a sample in the trace (when the cycle is kept whole). */
static void keep_sample(run *r, double t, unsigned char flag) {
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
}

static void record(run *r, double t, unsigned char flag) {
  if (r->nrec++ == 0) flag |= MO_SAMPLE_FIRST;
  if (r->m->set.keep == MO_KEEP_TRACE) keep_sample(r, t, flag);
  if (r->sink && r->sink->sample) r->sink->sample(r->sink->ctx, r->d, t - r->t0, flag, r->d->v, r->d->p_src);
}

/* Sample the state y (at time t) into the trace. */
static void sample(run *r, double t, const double *y, unsigned char flag) {
  mo_system_sources(r->m, r->d, t);
  fill_volumes(r, y);
  record(r, t, flag);
}

/* ---- quasi-static events -------------------------------------------------- */

static int cmp_event(const void *x, const void *y) {
  const mo_snap *a = x, *b = y;
  if (a->t != b->t) return a->t < b->t ? -1 : 1;
  if (a->act != b->act) return a->act - b->act;
  /* events of one actuator keep their order (monotone branch index) */
  return a->dir > 0 ? a->from - b->from : b->from - a->from;
}

static int push_event(run *r, double t, int a, int from, int to, int dir, double P) {
  mo_data *d = r->d;
  if (d->nq >= d->qcap) return mo_fail(r->err, MO_EINTERNAL, "quasi-static event buffer full (%d)", d->qcap);
  mo_snap *e = &d->qev[d->nq++];
  memset(e, 0, sizeof *e);
  e->t = t;
  e->t_end = t;
  e->act = a;
  e->from = from;
  e->to = to;
  e->dir = dir;
  e->p = P;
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
    double P0 = d->global_sources ? mo_waveform_eval(m->wf[s], ta) : d->seg_p0[s] + d->seg_slope[s] * (ta - d->seg_t0);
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

/* Apply one event with the dynamic state y at its time: switch the branch
 * and, when recording, sample before, along the snap's path and after. */
static void apply_event(run *r, const mo_snap *e, const double *y) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  int a = e->act;
  if (!r->record) {
    d->branch[a] = e->to;
    return;
  }
  const mo_curve *c = m->act[a].curve;
  double vb = mo_curve_volume_on_branch(c, &d->acc_p[a], e->from, e->p);
  double va = mo_curve_volume_on_branch(c, &d->acc_p[a], e->to, e->p);
  mo_system_sources(m, d, e->t);
  d->branch[a] = e->from;
  fill_volumes(r, y);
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
}

/* ---- checks ------------------------------------------------------------------ */

static int check_work(run *r) {
  mo_data *d = r->d;
  long used = d->stepper->ops->steps(d->stepper) - r->cycle_steps0;
  if (used > r->m->set.max_steps)
    return mo_fail(r->err, MO_EWORK, "method %s: too much work at t = %.6g s (more than %d steps in one cycle)",
                   mo_method_name(r->m->set.method), r->t_dyn, r->m->set.max_steps);
  if (mo_stop_requested(&d->hooks)) return mo_fail(r->err, MO_EINTERRUPTED, "interrupted at t = %.6g s", r->t_dyn);
  if (used < r->wall_read_at) r->wall_read_at = 0; /* a new cycle */
  if (used - r->wall_read_at < MO_WALL_CHECK_STEPS) return MO_OK;
  r->wall_read_at = used; /* a call that takes many steps is read at its return */
  if (mo_data_past_wall_limit(d))
    return mo_fail(r->err, MO_EWORK, "method %s: too much work at t = %.6g s (more than the %.3g s wall-time limit)",
                   mo_method_name(r->m->set.method), r->t_dyn, d->wall_limit);
  return MO_OK;
}

/* Whether every volume lies within ten volume ranges of its curve's table
 * (NaN does not): the common case, checked on the state itself when the
 * state is the volumes (model levels 1-2), without a copy. */
static int volumes_in_bounds(const mo_model *m, const double *v) {
  int in = 1;
  for (int i = 0; i < m->ndyn; ++i) in &= v[i] >= m->dyn_vlo[i] && v[i] <= m->dyn_vhi[i]; /* NaN is out */
  return in;
}

/* A volume far beyond every curve's table means the integration diverged
 * (an unstable explicit step, for instance). */
static int check_bounded(run *r) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  if (m->set.model_level != 3 && volumes_in_bounds(m, d->y)) return MO_OK;
  for (int i = 0; i < m->ndyn; ++i)
    if (!isfinite(d->y[i]))
      return mo_fail(r->err, MO_EDIVERGED, "method %s: solution diverged at t = %.6g s (state is not finite)",
                     mo_method_name(m->set.method), r->t_dyn);
  mo_system_volumes(m, d, d->y, d->ydot);
  for (int i = 0; i < m->ndyn; ++i) {
    double v = d->ydot[i];
    if (!(v >= m->dyn_vlo[i] && v <= m->dyn_vhi[i]))
      return mo_fail(r->err, MO_EDIVERGED,
                     "method %s: solution diverged at t = %.6g s (actuator '%s' at %g m^3, ten volume ranges outside its curve)",
                     mo_method_name(m->set.method), r->t_dyn, m->act[m->dyn_act[i]].id, v);
  }
  return MO_OK;
}

/* The crossings of a root return: the stepper's list of flagged functions
 * when it keeps one (O(1) per crossing), else every flag. */
static void note_roots(run *r, double t) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  int listed = d->nroot_list >= 0, n = listed ? d->nroot_list : m->nroot;
  for (int j = 0; j < n; ++j) {
    int k = listed ? d->root_list[j] : j;
    if (!d->root_flags[k] || d->ncross >= d->cross_cap) continue;
    mo_crossing *c = &d->cross[d->ncross++];
    c->t = t - r->t0;
    c->root = k;
    c->dir = d->root_flags[k] > 0 ? +1 : -1;
  }
}

/* ---- unrecorded integration -------------------------------------------------- */

/* Advance the dynamic state to t (roots are only noted when recording). */
static int advance_to(run *r, double t, double tstop) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  if (m->ndyn == 0 || t <= r->t_dyn + r->eps) {
    if (t > r->t_dyn) r->t_dyn = t;
    return MO_OK;
  }
  while (r->t_dyn < t - r->eps) {
    double tret;
    int root = 0;
    int st = d->stepper->ops->advance(d->stepper, t, tstop, d->y, &tret, &root, r->err);
    r->t_dyn = tret;
    if (st != MO_OK) return st;
    if ((st = check_work(r)) != MO_OK) return st;
    if ((st = check_bounded(r)) != MO_OK) return st;
    if (!root) break;
  }
  r->t_dyn = t;
  return MO_OK;
}

/* ---- recorded integration ---------------------------------------------------- */

typedef struct grid {
  int na, no; /* points on the analysis and output grids */
  int ka, ko; /* next index on each */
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

/* The dynamic state at time t: the current state if t is its time, else the
 * integrator's dense output over its last step (into d->ytmp). */
static int state_at(run *r, double t, const double **y) {
  mo_data *d = r->d;
  *y = d->y;
  if (r->m->ndyn == 0 || fabs(t - r->t_dyn) <= r->eps) return MO_OK;
  int st = d->stepper->ops->dense(d->stepper, t, d->ytmp, r->err);
  *y = d->ytmp;
  return st;
}

/* Emit, in time order, every pending grid point and event with time up to
 * t_hi, merged with the step samples tsub[0..nsub-1]. */
static int emit_until(run *r, grid *g, int *iq, double t_hi, const double *tsub, int nsub) {
  mo_data *d = r->d;
  int js = 0;
  for (;;) {
    unsigned char gflag;
    double tg = grid_time(r, g, &gflag);
    double tq = *iq < d->nq ? d->qev[*iq].t : INFINITY;
    double ts = js < nsub ? tsub[js] : INFINITY;
    double t = tg;
    int kind = 0; /* 0 grid point, 1 event, 2 step sample */
    if (tq <= t) {
      t = tq;
      kind = 1;
    }
    if (ts < t) {
      t = ts;
      kind = 2;
    }
    if (!(t <= t_hi + r->eps)) break;
    const double *y;
    int st = state_at(r, t, &y);
    if (st != MO_OK) return st;
    if (kind == 1) {
      double te = d->qev[*iq].t;
      while (*iq < d->nq && d->qev[*iq].t <= te) apply_event(r, &d->qev[(*iq)++], y);
    } else if (kind == 0) {
      sample(r, t, y, gflag);
      grid_next(g, gflag);
    } else {
      sample(r, t, y, MO_SAMPLE_STEP);
      ++js;
    }
  }
  return MO_OK;
}

/* How far the actuators that move a tip path (model path_dyn) moved since
 * the last sample (d->v holds its volumes), as the largest fraction of a
 * curve's volume range, at the state y of the step's end. */
static double state_move(run *r, const double *y) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  const double *v = y;
  if (m->set.model_level == 3) {
    mo_system_volumes(m, d, y, d->ytmp);
    v = d->ytmp;
  }
  double move = 0.0;
  for (int k = 0; k < m->npath; ++k) {
    int i = m->path_dyn[k], a = m->dyn_act[i];
    double f = fabs(v[i] - d->v[a]) / m->act[a].vscale;
    if (f > move) move = f;
  }
  return move;
}

/* Step sample times inside (t_prev, t_new].  By state change: a step over
 * which some actuator moved more than sample_dv of its volume range gets
 * ceil(move / sample_dv) evenly spaced samples (at least the substeps, at
 * most cap), so a snap of any speed is traced through its intermediate
 * states.  Otherwise by time: the substeps, at most one per fine cell. */
static int step_samples(run *r, double t_prev, double t_new, double *out, int cap) {
  const mo_model *m = r->m;
  int K = m->set.analysis_substeps, n = 0;
  double cell = r->T / (double)m->set.analysis_fine;
  double dv = m->set.sample_dv / r->d->sample_refine;
  double move = dv > 0.0 && m->npath > 0 ? state_move(r, r->d->y) : 0.0;
  if (move > dv && dv > 0.0) {
    double want = ceil(move / dv);
    int ns = want > cap ? cap : (want < K ? K : (int)want);
    for (int j = 1; j <= ns; ++j) out[n++] = t_prev + (t_new - t_prev) * (double)j / (double)ns;
    r->fine_last = (long)floor((t_new - r->t0) / cell);
    return n;
  }
  for (int j = 1; j <= K && n < cap; ++j) {
    double t = t_prev + (t_new - t_prev) * (double)j / (double)K;
    long c = (long)floor((t - r->t0) / cell);
    if (c <= r->fine_last) continue;
    r->fine_last = c;
    out[n++] = t;
  }
  return n;
}

/* The right limit at a segment's start where a source jumps: the grid
 * points and events at ta, and a sample of its own unless they took one, so
 * that a pressure-controlled actuator jumps between two samples at ta (its
 * left limit, record_left_limit) and a mid-stroke crossing lands on ta
 * itself, not on the interval to the next sample. */
static int record_right_limit(run *r, grid *g, int *iq, double ta) {
  long n0 = r->nrec;
  int st = emit_until(r, g, iq, ta, NULL, 0);
  if (st != MO_OK || r->nrec > n0) return st;
  const double *y;
  if ((st = state_at(r, ta, &y)) != MO_OK) return st;
  sample(r, ta, y, MO_SAMPLE_ANALYSIS);
  return MO_OK;
}

/* Integrate and record the segment [ta, tb) (jump: a source jumps at ta);
 * samples at tb itself belong to the next segment (or to the cycle's
 * closing sample). */
static int record_segment(run *r, grid *g, double ta, double tb, double tstop, int jump) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  int iq = 0, st;
  double t_end = tb - 2.0 * r->eps;
  if (jump && (st = record_right_limit(r, g, &iq, ta)) != MO_OK) return st;
  if (m->ndyn == 0) return emit_until(r, g, &iq, t_end, NULL, 0);
  double now = r->t_dyn < t_end ? r->t_dyn : t_end;
  if ((st = emit_until(r, g, &iq, now > ta ? now : ta, NULL, 0)) != MO_OK) return st;
  double tsub[64];
  while (r->t_dyn < tb - r->eps) {
    double t_prev = r->t_dyn, tret;
    int root = 0;
    st = d->stepper->ops->step(d->stepper, tstop, d->y, &tret, &root, r->err);
    if (st != MO_OK) return st;
    r->t_dyn = tret;
    if ((st = check_work(r)) != MO_OK) return st;
    if ((st = check_bounded(r)) != MO_OK) return st;
    double t_hi = tret < t_end ? tret : t_end;
    int ns = step_samples(r, t_prev, tret, tsub, 64);
    while (ns > 0 && tsub[ns - 1] > t_hi) --ns;
    if ((st = emit_until(r, g, &iq, t_hi, tsub, ns)) != MO_OK) return st;
    if (root) {
      note_roots(r, tret);
      if (tret <= t_end) sample(r, tret, d->y, MO_SAMPLE_ROOT);
    }
    mo_growth_step(&d->growth, m, d, r->t0, t_prev, tret, d->y);
  }
  return emit_until(r, g, &iq, t_end, NULL, 0);
}

/* The left limit at a segment's end: a source may jump at the corner, and
 * without this sample the jump would be drawn as a ramp from the previous
 * sample.  Where one jumps (jump), its pressure is the segment line's end
 * even when the sources are evaluated globally (a waveform at its jump's
 * time gives the value after it). */
static int record_left_limit(run *r, double tb, int jump) {
  const double *y;
  int st = state_at(r, tb, &y);
  if (st != MO_OK) return st;
  if (jump) mo_system_sources_on_segment(r->m, r->d, tb);
  else mo_system_sources(r->m, r->d, tb);
  fill_volumes(r, y);
  record(r, tb, MO_SAMPLE_ANALYSIS);
  return MO_OK;
}

/* Whether a source jumps at corner j of the cycle (m->corner_jump; the
 * jump at the cycle's start is the analysis's wrap, analysis/stream.c). */
static int jumps_at_corner(const run *r, int j) { return j > 0 && j < r->m->ncorner && r->m->corner_jump[j]; }

/* ---- one cycle ------------------------------------------------------------- */

/* Remember where the recorded cycle starts, for a replay. */
static void save_cycle_start(run *r) {
  mo_data *d = r->d;
  d->rec_t0 = r->t0;
  memcpy(d->rec_y, d->y, (size_t)r->m->ndyn * sizeof *d->y);
  memcpy(d->rec_branch, d->branch, (size_t)r->m->nact * sizeof *d->branch);
}

/* Whether the roots must be located from a restart on: in a recorded cycle
 * (its crossings are noted), and in an unrecorded one unless every recorded
 * cycle begins with a restart of its own (corner restarts, or a streamed
 * cycle, which starts afresh), where they would be switched back on.
 * Unrecorded integration ignores the roots (advance_to). */
static int roots_needed(const run *r) {
  return r->record || !(r->m->set.corner_reinit || r->m->set.keep == MO_KEEP_STREAM);
}

/* Restart the integrator at ta (collecting the supplied volume so far).
 * At a state set from outside (set_state: shooting's iterates, its
 * recorded cycle and the cycling after it) the mass balance starts again
 * from that state: the jump to it is no flow, and counted as stored it
 * was reported as a mismatch (Fig. 4 shot from its settled state: 0.57). */
static int restart_at(run *r, double ta, int set_state) {
  mo_data *d = r->d;
  d->roots_needed = roots_needed(r);
  if (d->stats.restarts > 0) {
    double s = d->stepper->ops->supplied(d->stepper);
    if (isfinite(s)) d->stats.supplied += s;
  }
  if (set_state) {
    d->stats.supplied = 0.0;
    memcpy(d->y_first, d->y, (size_t)r->m->ndyn * sizeof *d->y);
  }
  int st = d->stepper->ops->start(d->stepper, ta, d->y, r->err);
  if (st == MO_OK) d->stats.restarts++;
  return st;
}

/* Integrate [ta, tb) without recording, applying the quasi-static events. */
static int advance_segment(run *r, double ta, double tb, double tstop) {
  mo_data *d = r->d;
  int st = qs_events(r, ta, tb);
  for (int iq = 0; st == MO_OK && iq < d->nq; ++iq) {
    if ((st = advance_to(r, d->qev[iq].t, tstop)) == MO_OK) apply_event(r, &d->qev[iq], d->y);
  }
  return st == MO_OK ? advance_to(r, tb, tstop) : st;
}

static int run_cycle(run *r, int first) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  grid g = {m->set.analysis_samples, m->set.samples, 0, 0};
  if (r->record) {
    d->trace.n = 0;
    d->trace.overflow = 0;
    d->nsnap = 0;
    d->ncross = 0;
    r->fine_last = -1;
    r->nrec = 0;
    save_cycle_start(r);
    mo_growth_begin(&d->growth, m);
    if (r->sink && r->sink->begin) r->sink->begin(r->sink->ctx, d);
  }
  /* a streamed cycle starts afresh, so that a replay repeats it exactly;
   * so does every evaluation of the cycle map when shooting */
  int fresh = r->fresh || r->retol || (r->record && m->set.keep == MO_KEEP_STREAM);
  if (m->ndyn > 0) r->cycle_steps0 = d->stepper->ops->steps(d->stepper);
  for (int j = 0; j < m->ncorner; ++j) {
    double ta = r->t0 + m->corner[j];
    double tb = r->t0 + (j + 1 < m->ncorner ? m->corner[j + 1] : r->T);
    mo_system_segment(m, d, ta, tb);
    int st;
    if (m->ndyn > 0 && ((first && j == 0) || m->set.corner_reinit || (fresh && j == 0)) &&
        (st = restart_at(r, ta, r->fresh && j == 0)) != MO_OK)
      return st;
    double tstop = m->set.corner_stop ? tb : INFINITY;
    if (r->record) {
      if ((st = qs_events(r, ta, tb)) != MO_OK) return st;
      if ((st = record_segment(r, &g, ta, tb, tstop, jumps_at_corner(r, j))) != MO_OK) return st;
      if (j + 1 < m->ncorner && (st = record_left_limit(r, tb, jumps_at_corner(r, j + 1))) != MO_OK) return st;
    } else if ((st = advance_segment(r, ta, tb, tstop)) != MO_OK) {
      return st;
    }
    if (mo_stop_requested(&d->hooks)) return mo_fail(r->err, MO_EINTERRUPTED, "interrupted at t = %.6g s", tb);
  }
  if (r->record) {
    /* the closing sample at t0 + T, on both grids */
    const double *y;
    int st = state_at(r, r->t0 + r->T, &y);
    if (st != MO_OK) return st;
    sample(r, r->t0 + r->T, y, MO_SAMPLE_ANALYSIS | MO_SAMPLE_OUTPUT | MO_SAMPLE_LAST);
  }
  d->stats.integrated_s += r->T;
  return MO_OK;
}

/* Start time of corner segment k of the cycle that starts at t0 (k may run
 * past the cycle's corners into the next cycle). */
static double corner_time(const run *r, int k) {
  int nc = r->m->ncorner;
  return r->t0 + (double)(k / nc) * r->T + r->m->corner[k % nc];
}

int mo_cycle_span(run *r, double t0, int k0, int nseg, double *y_zero, int *b_zero) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  r->t0 = t0;
  if (r->fresh) r->t_dyn = corner_time(r, k0);
  if (m->ndyn > 0) r->cycle_steps0 = d->stepper->ops->steps(d->stepper);
  for (int k = k0; k < k0 + nseg; ++k) {
    double ta = corner_time(r, k), tb = corner_time(r, k + 1);
    if (k % m->ncorner == 0 && y_zero) {
      memcpy(y_zero, d->y, (size_t)m->ndyn * sizeof *y_zero);
      memcpy(b_zero, d->branch, (size_t)m->nact * sizeof *b_zero);
    }
    mo_system_segment(m, d, ta, tb);
    int st;
    if (m->ndyn > 0 && ((r->fresh && k == k0) || m->set.corner_reinit) && (st = restart_at(r, ta, r->fresh && k == k0)) != MO_OK) return st;
    if ((st = advance_segment(r, ta, tb, m->set.corner_stop ? tb : INFINITY)) != MO_OK) return st;
    if (mo_stop_requested(&d->hooks)) return mo_fail(r->err, MO_EINTERRUPTED, "interrupted at t = %.6g s", tb);
    d->stats.integrated_s += tb - ta;
  }
  r->fresh = 0;
  return MO_OK;
}


/* ---- dynamic snap pairing ------------------------------------------------- */

/* Pair the recorded cycle's root crossings into snaps: entering an unstable
 * region (a peak crossed upwards, or a valley downwards) followed, for the
 * same actuator, by leaving it on the far side.  Circular in the cycle. */
static void pair_dynamic_snaps(run *r) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  int nc = d->ncross;
  for (int i = 0; i < nc; ++i) {
    const mo_crossing *c = &d->cross[i];
    int k = c->root;
    int dir = c->dir;
    int enter = (m->root_kind[k] == +1 && dir == +1) || (m->root_kind[k] == -1 && dir == -1);
    if (!enter) continue;
    int dyn = m->root_dyn[k];
    for (int s = 1; s <= nc; ++s) {
      const mo_crossing *x = &d->cross[(i + s) % nc];
      if (m->root_dyn[x->root] != dyn) continue;
      int kx = m->root_kind[x->root], bx = m->root_branch[x->root], bk = m->root_branch[k];
      int exit_ok = (dir == +1 && kx == -1 && x->dir == +1 && bx == bk + 1) ||
                    (dir == -1 && kx == +1 && x->dir == -1 && bx == bk - 1);
      if (exit_ok && d->nsnap < d->snap_cap) {
        mo_snap *sn = &d->snaps[d->nsnap++];
        memset(sn, 0, sizeof *sn);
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
      break; /* the actuator's next crossing decides: through or back */
    }
  }
}

/* ---- the periodic loop -------------------------------------------------------- */

/* Volumes of all actuators at the current time into out (sources at t). */
void mo_cycle_volumes(run *r, double t, double *out) {
  mo_system_sources(r->m, r->d, t);
  fill_volumes(r, r->d->y);
  memcpy(out, r->d->v, (size_t)r->m->nact * sizeof *out);
}

/* The volumes at the section, corner k's time ts, seen from the left: with the
 * sources of the segment that ends there, and the branches as they are before
 * ts's consistency snaps.  The cycle's end ts + T is seen from the left too
 * (its last segment's sources and branches), so both ends see the same
 * pressures where a source jumps at the section (a square wave starting at
 * t = 0): from the right, the start of a pressure-controlled actuator would
 * differ from its end by the jump's stroke in every cycle. */
static void volumes_before(run *r, int k, double *out) {
  double ts = corner_time(r, k);
  mo_system_segment(r->m, r->d, corner_time(r, k + r->m->ncorner - 1) - r->T, ts);
  mo_cycle_volumes(r, ts, out);
}

static int begin_run(run *r, const mo_model *m, mo_data *d, const mo_sink *sink, mo_error *err) {
  memset(r, 0, sizeof *r);
  r->m = m;
  r->d = d;
  r->err = err;
  r->sink = sink;
  r->T = m->period;
  r->eps = MO_TIME_RESOLUTION * m->period;
  d->global_sources = !m->set.corner_stop;
  d->run_serial++;
  if (m->ndyn > 0 && !d->stepper) {
    int st = mo_stepper_make(m, d, &d->stepper, err);
    if (st != MO_OK) return st;
    d->stepper_method = m->set.method;
    d->stepper_level = m->set.model_level;
  }
  return MO_OK;
}

static int initial_state(run *r) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  for (int i = 0; i < m->nact; ++i) d->v[i] = m->act[i].v0;
  for (int k = 0; k < m->npc; ++k) {
    int a = m->pc_act[k];
    int b = mo_curve_branch_at(m->act[a].curve, m->act[a].v0);
    if (b < 0)
      return mo_fail(r->err, MO_ESCENE,
                     "%s: actuators: initial volume %g m^3 of pressure-controlled '%s' lies in an unstable part of its PV curve, expected a volume on a rising branch",
                     m->file, m->act[a].v0, m->act[a].id);
    d->branch[a] = b;
  }
  if (m->ndyn > 0) {
    for (int i = 0; i < m->ndyn; ++i) {
      d->ydot[i] = m->act[m->dyn_act[i]].v0;
      d->v_guess[i] = d->ydot[i];
    }
    mo_system_state(m, d, d->ydot, d->y);
  }
  memcpy(d->y_first, d->y, (size_t)m->ndyn * sizeof *d->y);
  r->t_dyn = 0.0;
  return MO_OK;
}

/* The periodic residual from the volumes at a cycle's start and end, into
 * d->stats: the max over actuators of |dv(T) - dv(0)| / volume range (a
 * pressure-controlled actuator on another branch counts as 1). */
static void residual_of(run *r, const double *v_start, const double *v_end) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  double res = 0.0;
  for (int i = 0; i < m->nact; ++i) {
    double e = fabs(v_end[i] - v_start[i]) / m->act[i].vscale;
    if (e > res) res = e;
    if (m->act[i].kind == MO_ACT_PRESSURE && d->b_cycle[i] != d->branch[i] && res < 1.0) res = 1.0;
  }
  d->stats.residual = res;
  d->stats.converged = res < m->set.periodic_tol;
}

int mo_cycle_run(run *r, int c) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  size_t na = (size_t)m->nact;
  double *v_start = d->v_cycle, *v_end = d->v_cycle + na;
  r->t0 = c * r->T;
  if (r->fresh) r->t_dyn = r->t0; /* a state set from outside: the integrator restarts there */
  volumes_before(r, 0, v_start);
  memcpy(d->b_cycle, d->branch, na * sizeof *d->b_cycle);
  int st = run_cycle(r, c == 0);
  if (st != MO_OK) return st;
  d->stats.cycles++;
  mo_cycle_volumes(r, r->t0 + r->T, v_end);
  residual_of(r, v_start, v_end);
  return MO_OK;
}

int mo_cycle_map(run *r, int c, int k0, double *y_zero, int *b_zero) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  size_t na = (size_t)m->nact;
  double *v_start = d->v_cycle, *v_end = d->v_cycle + na;
  r->t0 = c * r->T;
  double ts = corner_time(r, k0);
  volumes_before(r, k0, v_start);
  memcpy(d->b_cycle, d->branch, na * sizeof *d->b_cycle);
  int st = mo_cycle_span(r, c * r->T, k0, m->ncorner, y_zero, b_zero);
  if (st != MO_OK) return st;
  d->stats.cycles++;
  mo_cycle_volumes(r, ts + r->T, v_end);
  residual_of(r, v_start, v_end);
  return MO_OK;
}

/* This run's counters (the stepper lives across runs; d->stats was zeroed
 * by mo_data_bind), the mass balance and the recorded cycle's work. */
static void finish_stats(run *r, const mo_stats *s0) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  double s = d->stepper->ops->supplied(d->stepper);
  d->stats.supplied += s;
  double stored = 0.0;
  for (int i = 0; i < m->ndyn; ++i) stored += d->y[i] - d->y_first[i];
  d->stats.stored = stored;
  d->stats.mass_balance_ok = isfinite(d->stats.supplied);
  d->stats.cycle_steps = d->stepper->ops->steps(d->stepper) - r->cycle_steps0;
  mo_stats s1;
  memset(&s1, 0, sizeof s1);
  d->stepper->ops->stats(d->stepper, &s1);
  mo_stats_add_counters(&d->stats, &s1, 1);
  mo_stats_add_counters(&d->stats, s0, -1);
  d->stats.worst_stability = s1.worst_stability;
  d->stats.worst_stability_t = s1.worst_stability_t;
}

int mo_sim_run(const mo_model *m, mo_data *d, const mo_sink *sink, mo_error *err) {
  int st = mo_data_bind(d, m, err);
  if (st != MO_OK) return st;
  double wall0 = mo_now_s();
  d->wall_start = wall0;
  run r;
  if ((st = begin_run(&r, m, d, sink, err)) != MO_OK) return st;
  if ((st = initial_state(&r)) != MO_OK) return st;
  mo_stats s0;
  memset(&s0, 0, sizeof s0);
  if (m->ndyn > 0) d->stepper->ops->stats(d->stepper, &s0);
  mo_system_segment(m, d, 0.0, m->ncorner > 1 ? m->corner[1] : m->period);
  st = mo_periodic_solve(&r);
  if (st == MO_OK && m->ndyn > 0) finish_stats(&r, &s0);
  if (st == MO_OK) pair_dynamic_snaps(&r);
  d->stats.wall_s = mo_now_s() - wall0;
  return st;
}

int mo_sim_replay(const mo_model *m, mo_data *d, const mo_sink *sink, mo_error *err) {
  if (d->model != m || d->run_serial == 0)
    return mo_fail(err, MO_EINTERNAL, "replay of model '%s' without a recorded cycle", m->name);
  double wall0 = mo_now_s();
  d->wall_start = wall0;
  mo_stats keep = d->stats;
  long serial = d->run_serial;
  run r;
  int st = begin_run(&r, m, d, sink, err);
  if (st != MO_OK) return st;
  d->run_serial = serial; /* the same recorded cycle */
  memcpy(d->y, d->rec_y, (size_t)m->ndyn * sizeof *d->y);
  memcpy(d->branch, d->rec_branch, (size_t)m->nact * sizeof *d->branch);
  r.t0 = d->rec_t0;
  r.t_dyn = r.t0;
  r.record = 1;
  mo_system_segment(m, d, r.t0, r.t0 + (m->ncorner > 1 ? m->corner[1] : r.T));
  mo_stats s0, s1;
  memset(&s0, 0, sizeof s0);
  memset(&s1, 0, sizeof s1);
  if (m->ndyn > 0) d->stepper->ops->stats(d->stepper, &s0);
  st = run_cycle(&r, 1);
  if (m->ndyn > 0) d->stepper->ops->stats(d->stepper, &s1);
  if (st == MO_OK) pair_dynamic_snaps(&r);
  /* the run's statistics stay those of the run, plus the replay's work */
  double integrated = d->stats.integrated_s;
  d->stats = keep;
  mo_stats_add_counters(&d->stats, &s1, 1);
  mo_stats_add_counters(&d->stats, &s0, -1);
  d->stats.integrated_s = integrated;
  d->stats.replays++;
  d->stats.wall_s += mo_now_s() - wall0;
  return st;
}

int mo_sim_monodromy(const mo_model *m, mo_data *d, int k0, const double *u, const int *branch, double *phi,
                     double *M, mo_error *err) {
  int st = mo_data_bind(d, m, err);
  run r;
  if (st == MO_OK) st = begin_run(&r, m, d, NULL, err);
  if (st != MO_OK) return st;
  if (M && !d->stepper->ops->sens_seed)
    return mo_fail(err, MO_EARG, "method %s has no sensitivities", mo_method_name(m->set.method));
  memcpy(d->y, u, (size_t)m->ndyn * sizeof *u);
  memcpy(d->branch, branch, (size_t)m->nact * sizeof *branch);
  double *seed = NULL;
  if (M) {
    seed = calloc((size_t)m->ndyn * (size_t)m->ndyn, sizeof *seed);
    if (!seed) return mo_fail(err, MO_ENOMEM, "out of memory");
    for (int i = 0; i < m->ndyn; ++i) seed[(size_t)i * m->ndyn + i] = 1.0;
    st = d->stepper->ops->sens_seed(d->stepper, m->ndyn, seed, err);
  }
  r.fresh = 1;
  if (st == MO_OK) st = mo_cycle_map(&r, 0, k0, NULL, NULL);
  if (st == MO_OK && M) st = d->stepper->ops->sens_get(d->stepper, M, err);
  if (M) d->stepper->ops->sens_off(d->stepper);
  if (st == MO_OK) memcpy(phi, d->y, (size_t)m->ndyn * sizeof *phi);
  free(seed);
  return st;
}
