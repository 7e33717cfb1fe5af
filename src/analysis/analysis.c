/*
 * analysis.c: metrics of the converged cycle (definitions in
 * analysis/analysis.h).
 */
#include "analysis/analysis.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "physics/kinematics.h"
#include "engine/system.h"

double mo_wrap_delay(double delay, double T) {
  double x = fmod(delay, T);
  if (x > 0.5 * T) x -= T;
  if (x <= -0.5 * T) x += T;
  return x;
}

double mo_trace_kappa(const mo_model *m, mo_data *d, int i, int a) {
  double k;
  mo_curve_kappa(m->act[a].curve, d->acc_k[a], d->trace.v[(size_t)i * m->nact + a], &k, NULL);
  return k;
}

static double node_pressure(const mo_model *m, mo_data *d, int i, int act, int src) {
  if (act >= 0 && m->act[act].kind == MO_ACT_DYNAMIC) {
    double p;
    mo_curve_pressure(m->act[act].curve, d->acc_p[act], d->trace.v[(size_t)i * m->nact + act], &p, NULL);
    return p;
  }
  return d->trace.ps[(size_t)i * m->nsrc + src];
}

double mo_trace_flow(const mo_model *m, mo_data *d, int i, int e) {
  const mo_edge *ed = &m->edge[e];
  double pa = node_pressure(m, d, i, ed->act_a, ed->a.src), pb = node_pressure(m, d, i, ed->act_b, ed->b.src);
  return mo_flow(&ed->law, pa - pb, NULL);
}

void mo_trace_tip(const mo_model *m, mo_data *d, int i, double *kbuf, double *x, double *y) {
  const mo_model_cilium *c = &m->cilium;
  for (int s = 0; s < c->nseg; ++s) kbuf[s] = mo_trace_kappa(m, d, i, c->act[s]);
  mo_chain_tip(c->nseg, kbuf, c->length, c->gap, x, y);
}

void mo_metrics_free(mo_metrics *mt) {
  if (!mt) return;
  free(mt->act);
  free(mt->re_max);
  for (int i = 0; i < mt->nwarn; ++i) free(mt->warn[i]);
  free(mt->warn);
  free(mt);
}

static void warn(mo_metrics *mt, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void warn(mo_metrics *mt, const char *fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  char **nw = realloc(mt->warn, (size_t)(mt->nwarn + 1) * sizeof *nw);
  if (!nw) return;
  mt->warn = nw;
  mt->warn[mt->nwarn] = strdup(buf);
  if (mt->warn[mt->nwarn]) mt->nwarn++;
}

/* Mid-stroke crossings of one actuator's curvature series k[0..n-1]. */
static void crossings(const double *t, const double *k, int n, double T, mo_act_metrics *am) {
  double mid = 0.5 * (am->kappa_min + am->kappa_max);
  int imin = 0, imax = 0;
  for (int i = 1; i < n; ++i) {
    if (k[i] < k[imin]) imin = i;
    if (k[i] > k[imax]) imax = i;
  }
  am->t_rise = am->t_fall = NAN;
  am->n_rise = am->n_fall = 0;
  if (!(am->stroke > 0.0)) return;
  double first_rise = NAN, first_fall = NAN;
  /* walk circularly from the minimum for rises and from the maximum for falls */
  for (int pass = 0; pass < 2; ++pass) {
    int start = pass == 0 ? imin : imax;
    for (int s = 0; s < n - 1; ++s) {
      int i = (start + s) % (n - 1); /* sample n-1 repeats sample 0 (periodic) */
      int j = i + 1;
      double ki = k[i], kj = k[j];
      int up = ki < mid && kj >= mid, down = ki > mid && kj <= mid;
      if ((pass == 0 && up) || (pass == 1 && down)) {
        double w = (kj != ki) ? (mid - ki) / (kj - ki) : 0.0;
        double tc = t[i] + w * (t[j] - t[i]);
        if (pass == 0) {
          if (am->n_rise == 0) first_rise = tc;
          am->n_rise++;
        } else {
          if (am->n_fall == 0) first_fall = tc;
          am->n_fall++;
        }
      }
    }
  }
  am->t_rise = first_rise;
  am->t_fall = first_fall;
  (void)T;
}

int mo_metrics_compute(const mo_model *m, mo_data *d, mo_metrics **out, mo_error *err) {
  *out = NULL;
  const mo_trace *tr = &d->trace;
  int n = tr->n;
  mo_metrics *mt = calloc(1, sizeof *mt);
  if (!mt) return mo_fail(err, MO_ENOMEM, "out of memory");
  mt->nact = m->nact;
  mt->act = calloc((size_t)m->nact, sizeof *mt->act);
  mt->nedge = m->nedge;
  mt->re_max = calloc((size_t)(m->nedge > 0 ? m->nedge : 1), sizeof *mt->re_max);
  double *kser = malloc((size_t)(n > 0 ? n : 1) * sizeof *kser);
  double *xs = malloc((size_t)(n > 0 ? n : 1) * sizeof *xs);
  double *ys = malloc((size_t)(n > 0 ? n : 1) * sizeof *ys);
  double *kbuf = malloc((size_t)(m->cilium.nseg > 0 ? m->cilium.nseg : 1) * sizeof *kbuf);
  if (!mt->act || !mt->re_max || !kser || !xs || !ys || !kbuf) {
    free(kser);
    free(xs);
    free(ys);
    free(kbuf);
    mo_metrics_free(mt);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  double T = m->period;

  /* per actuator */
  for (int a = 0; a < m->nact; ++a) {
    mo_act_metrics *am = &mt->act[a];
    const mo_curve *c = m->act[a].curve;
    am->v_min = am->p_min = am->kappa_min = INFINITY;
    am->v_max = am->p_max = am->kappa_max = -INFINITY;
    double tol = 1e-6 * m->act[a].vscale;
    for (int i = 0; i < n; ++i) {
      double v = tr->v[(size_t)i * m->nact + a];
      double p, k;
      mo_curve_pressure(c, d->acc_p[a], v, &p, NULL);
      mo_curve_kappa(c, d->acc_k[a], v, &k, NULL);
      kser[i] = k;
      if (v < am->v_min) am->v_min = v;
      if (v > am->v_max) am->v_max = v;
      if (p < am->p_min) am->p_min = p;
      if (p > am->p_max) am->p_max = p;
      if (k < am->kappa_min) am->kappa_min = k;
      if (k > am->kappa_max) am->kappa_max = k;
      if (v < c->v[0] - tol || v > c->v[c->n - 1] + tol) {
        double far = v < c->v[0] ? c->v[0] - v : v - c->v[c->n - 1];
        double prev = am->outside ? (am->outside_v < c->v[0] ? c->v[0] - am->outside_v : am->outside_v - c->v[c->n - 1]) : -1.0;
        if (far > prev) am->outside_v = v;
        am->outside++;
      }
    }
    am->stroke = am->kappa_max - am->kappa_min;
    am->stroke_volume = am->v_max - am->v_min;
    double L = m->array.n > 0 ? m->array.segment_length : MO_SEGMENT_LENGTH_DEFAULT;
    for (int s = 0; s < m->cilium.nseg; ++s)
      if (m->cilium.act[s] == a) L = m->cilium.length[s];
    am->drop_max = mo_arc_drop(am->kappa_max, L);
    if (n >= 2) crossings(tr->t, kser, n, T, am);
    for (int s = 0; s < d->nsnap; ++s)
      if (d->snaps[s].act == a) am->nsnap++;
    if (am->outside)
      warn(mt, "actuator '%s': %d sample%s outside its curve table [%g, %g] ml (farthest %g ml), linearly extrapolated",
           m->act[a].id, am->outside, am->outside == 1 ? "" : "s", c->v[0] * 1e6, c->v[c->n - 1] * 1e6,
           am->outside_v * 1e6);
  }

  /* cilium */
  if (m->cilium.nseg > 0 && n >= 3) {
    mt->has_cilium = 1;
    for (int i = 0; i < n; ++i) mo_trace_tip(m, d, i, kbuf, &xs[i], &ys[i]);
    mt->area_signed = mo_shoelace(n, xs, ys, 1);
    mt->area = fabs(mt->area_signed);
    mt->flow_speed = 0.5 * mt->area / (T * m->cilium.channel_height);
  }

  /* array */
  if (m->array.n > 0) {
    mt->has_array = 1;
    double si = 0.0, sd = 0.0;
    int ni = 0, nd = 0;
    for (int i = 1; i < m->array.n; ++i) {
      const mo_act_metrics *p = &mt->act[m->array.act[i - 1]], *q = &mt->act[m->array.act[i]];
      if (isfinite(p->t_rise) && isfinite(q->t_rise)) {
        si += mo_wrap_delay(q->t_rise - p->t_rise, T);
        ni++;
      }
      if (isfinite(p->t_fall) && isfinite(q->t_fall)) {
        sd += mo_wrap_delay(q->t_fall - p->t_fall, T);
        nd++;
      }
    }
    mt->delay_inflation = ni ? si / ni : NAN;
    mt->delay_deflation = nd ? sd / nd : NAN;
    mt->speed_inflation = (ni && mt->delay_inflation != 0.0) ? m->array.spacing / mt->delay_inflation : NAN;
    mt->speed_deflation = (nd && mt->delay_deflation != 0.0) ? m->array.spacing / mt->delay_deflation : NAN;
    mt->phase_inflation = ni ? 2.0 * M_PI * mt->delay_inflation / T : NAN;
    mt->phase_deflation = nd ? 2.0 * M_PI * mt->delay_deflation / T : NAN;
    for (int i = 0; i < m->array.n; ++i) {
      const mo_act_metrics *am = &mt->act[m->array.act[i]];
      if (am->n_rise > 1 || am->n_fall > 1)
        warn(mt, "array actuator '%s' crosses the middle of its stroke %d times rising and %d times falling in a cycle; the first after its minimum/maximum is used",
             m->act[m->array.act[i]].id, am->n_rise, am->n_fall);
      if (am->n_rise == 0)
        warn(mt, "array actuator '%s' has no curvature stroke; its delays are undefined", m->act[m->array.act[i]].id);
    }
  }

  /* Reynolds numbers */
  for (int e = 0; e < m->nedge; ++e) {
    double re = 0.0;
    for (int i = 0; i < n; ++i) {
      double r = mo_flow_reynolds(&m->edge[e].law, mo_trace_flow(m, d, i, e));
      if (r > re) re = r;
    }
    mt->re_max[e] = re;
  }

  /* mass balance of the dynamic part over the whole run */
  mt->mass_balance_error = NAN;
  if (m->ndyn > 0 && d->stats.mass_balance_ok) {
    double scale = 0.0;
    for (int i = 0; i < m->ndyn; ++i) scale += m->act[m->dyn_act[i]].vscale * mo_system_scale(m, i);
    double mag = fabs(d->stats.stored) > scale ? fabs(d->stats.stored) : scale;
    mt->mass_balance_error = fabs(d->stats.supplied - d->stats.stored) / mag;
    if (mt->mass_balance_error > 1e-3)
      warn(mt, "mass balance: supplied %g and stored %g differ by %.3g of the volume scale",
           d->stats.supplied, d->stats.stored, mt->mass_balance_error);
  }

  if (!d->stats.converged)
    warn(mt, "no periodic steady state after %d cycle%s: residual %.3g >= periodic_tol %.3g; metrics are from the last cycle",
         d->stats.cycles, d->stats.cycles == 1 ? "" : "s", d->stats.residual, m->set.periodic_tol);
  if (tr->overflow) warn(mt, "trace full: %d samples were not recorded", tr->overflow);
  if (d->stats.unstable_steps > 0)
    warn(mt, "%ld of %ld explicit steps exceeded the linear stability limit (worst h|lambda| %.3g times the limit, at t = %.6g s): the result may be dominated by a numerical oscillation; use a smaller step or an implicit method",
         d->stats.unstable_steps, d->stats.steps, d->stats.worst_stability, fmod(d->stats.worst_stability_t, m->period));
  if (d->ncross >= d->cross_cap) warn(mt, "too many branch-boundary crossings in one cycle; some dynamic snaps were not recorded");
  for (int i = 0; i < m->nwarn; ++i) warn(mt, "%s", m->warn[i]);

  free(kser);
  free(xs);
  free(ys);
  free(kbuf);
  *out = mt;
  return MO_OK;
}
