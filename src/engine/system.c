/*
 * system.c: the network ODE (equations in engine/system.h).
 *
 * Hot path: no allocation, no branching on strings; pressures and slopes
 * of each dynamic actuator are evaluated once per call, then every active
 * edge adds its flow to its two ends.
 */
#include "engine/system.h"

#include <math.h>

static const double RT = MO_R_AIR * MO_T_GAS;

/* Level 3's error scale: the mass of 1 m^3 of gas at this gauge pressure
 * (1 bar, the order of the actuators' pressures), so that atol keeps its
 * meaning in m^3. */
#define MO_GAS_SCALE_GAUGE 1e5
/* volume_of_mass's Newton: at most this many iterations (a safeguard: it
 * starts from the last volume), each step at most this fraction of the gas
 * volume (V0 + |v|; plus MO_GAS_STEP_FLOOR m^3 for an empty one), stopping
 * when a step is below MO_GAS_STEP_TOL of it (about 45 ulps of the gas volume). */
#define MO_GAS_NEWTON_MAX 50
#define MO_GAS_STEP_FRACTION 0.25
#define MO_GAS_STEP_FLOOR 1e-12
#define MO_GAS_STEP_TOL 1e-14
/* A source jumps at a corner when its two segment lines meet more than
 * this fraction of its largest |pressure| apart: at a kink they meet to
 * round-off (a few 1e-16 of it), and a smaller jump moves no actuator
 * measurably. */
#define MO_SOURCE_JUMP_REL 1e-9
/* Relative step of the central difference of a flow law in the density. */
#define MO_DENSITY_DIFF_STEP 1e-6

/* Source s's line on the segment [t0, t1]: evaluated at the segment's
 * midpoint, with its slope there, exact on the segment (every source is
 * linear between corners) and immune to the left/right ambiguity at the
 * corners themselves. */
static void segment_line(const mo_model *m, int s, double t0, double t1, double *p0, double *slope) {
  double tm = 0.5 * (t0 + t1);
  *slope = mo_waveform_slope(m->wf[s], tm);
  *p0 = mo_waveform_eval(m->wf[s], tm) - *slope * (tm - t0);
}

void mo_system_segment(const mo_model *m, mo_data *d, double t0, double t1) {
  d->seg_t0 = t0;
  for (int s = 0; s < m->nsrc; ++s) segment_line(m, s, t0, t1, &d->seg_p0[s], &d->seg_slope[s]);
}

void mo_system_sources_on_segment(const mo_model *m, mo_data *d, double t) {
  double dt = t - d->seg_t0;
  for (int s = 0; s < m->nsrc; ++s) d->p_src[s] = d->seg_p0[s] + d->seg_slope[s] * dt;
}

void mo_system_sources(const mo_model *m, mo_data *d, double t) {
  if (!d->global_sources) {
    mo_system_sources_on_segment(m, d, t);
    return;
  }
  for (int s = 0; s < m->nsrc; ++s) d->p_src[s] = mo_waveform_eval(m->wf[s], t);
}

int mo_system_source_jumps(const mo_model *m, double t0, double t1, double t2) {
  for (int s = 0; s < m->nsrc; ++s) {
    double pa, sa, pb, sb, lo, hi;
    segment_line(m, s, t0, t1, &pa, &sa);
    segment_line(m, s, t1, t2, &pb, &sb);
    mo_waveform_range(m->wf[s], &lo, &hi);
    double scale = fmax(fabs(lo), fabs(hi));
    if (fabs(pa + sa * (t1 - t0) - pb) > MO_SOURCE_JUMP_REL * scale) return 1;
  }
  return 0;
}

double mo_system_scale(const mo_model *m, int dyn) {
  (void)dyn;
  if (m->set.model_level == 3) return (MO_P_ATM + MO_GAS_SCALE_GAUGE) / RT;
  return 1.0;
}

/* Level 3: volume dv with rho(p(dv)) (V0 + dv) = mass, by safeguarded Newton
 * from the guess, into *vout; dm/ddv is returned for the chain rule.
 * Returns 0, or 1 when the iteration did not converge within
 * MO_GAS_NEWTON_MAX steps (a mass far from the guess's: the steps are capped
 * at a quarter of the gas volume).  The right-hand side hands that on to the
 * integrator as a recoverable failure, as it does a state that is not
 * finite: CVODE and ARKODE retry the step with a smaller one, whose trial
 * state lies nearer the last converged volume, GSL's and the fixed-step
 * methods fail with their message of a state that is not finite
 * (engine/steppers), and IDA takes no level 3.  A recoverable failure and
 * not a warning, since a volume that did not converge is not the state's,
 * and no step may be taken from it.  The samples and the root functions
 * evaluate states the right-hand side has taken (or their dense output), so
 * they keep the last iterate. */
static int volume_of_mass(const mo_model *m, mo_data *d, int dyn, double mass, double guess, double *vout,
                          double *dmdv) {
  int a = m->dyn_act[dyn];
  const mo_curve *c = m->dyn_curve[dyn];
  double V0 = m->act[a].V0;
  double v = guess;
  double p, dp;
  int converged = 0;
  for (int it = 0; it < MO_GAS_NEWTON_MAX && !converged; ++it) {
    mo_curve_pressure(c, &d->acc_p[a], v, &p, &dp);
    double F = (p + MO_P_ATM) * (V0 + v) / RT - mass;
    double Fp = ((p + MO_P_ATM) + (V0 + v) * dp) / RT;
    if (!(Fp > 0.0)) Fp = (p + MO_P_ATM) / RT; /* gas-spring instability: damped step */
    double step = F / Fp;
    double lim = MO_GAS_STEP_FRACTION * (V0 + fabs(v)) + MO_GAS_STEP_FLOOR;
    if (step > lim) step = lim;
    if (step < -lim) step = -lim;
    v -= step;
    converged = fabs(step) <= MO_GAS_STEP_TOL * (V0 + fabs(v));
  }
  mo_curve_pressure(c, &d->acc_p[a], v, &p, &dp);
  if (dmdv) *dmdv = ((p + MO_P_ATM) + (V0 + v) * dp) / RT;
  *vout = v;
  return !converged;
}

/* The volume of mass for a sample or a root function: the last iterate
 * (see volume_of_mass). */
static double volume_of(const mo_model *m, mo_data *d, int dyn, double mass, double guess) {
  double v;
  (void)volume_of_mass(m, d, dyn, mass, guess, &v, NULL);
  return v;
}

void mo_system_volumes(const mo_model *m, mo_data *d, const double *y, double *v_dyn) {
  if (m->set.model_level != 3) {
    for (int i = 0; i < m->ndyn; ++i) v_dyn[i] = y[i];
    return;
  }
  for (int i = 0; i < m->ndyn; ++i) {
    double guess = d->v[m->dyn_act[i]];
    v_dyn[i] = volume_of(m, d, i, y[i], guess);
  }
}

void mo_system_state(const mo_model *m, mo_data *d, const double *v_dyn, double *y) {
  if (m->set.model_level != 3) {
    for (int i = 0; i < m->ndyn; ++i) y[i] = v_dyn[i];
    return;
  }
  for (int i = 0; i < m->ndyn; ++i) {
    int a = m->dyn_act[i];
    double p;
    mo_curve_pressure(m->dyn_curve[i], &d->acc_p[a], v_dyn[i], &p, NULL);
    y[i] = (p + MO_P_ATM) * (m->act[a].V0 + v_dyn[i]) / RT;
  }
}

/* An incompressible restrictor's flow from pa to pb, and its slopes dq/dpa, dq/dpb into d (levels 1-2). */
static double edge_flow(const mo_edge *ed, mo_data *d, int e, double pa, double pb) {
  double g, q = mo_flow(&ed->law, pa - pb, &g);
  d->ga_edge[e] = g;
  d->gb_edge[e] = -g;
  return q;
}

/* The right-hand side's curve evaluation (mo_system_rhs makes the same call in its loop, where a call through
 * this function would add a level on the hottest path). */
void mo_system_pressure_one(const mo_model *m, mo_data *d, int i, double yi) {
  mo_curve_pressure(m->dyn_curve[i], &d->acc_p[m->dyn_act[i]], yi, &d->p_dyn[i], &d->dp_dyn[i]);
}

/* The pressure at one end of a restrictor: a dynamic actuator's (d->p_dyn) or a source's (d->p_src). */
static double end_pressure(const mo_data *d, int dyn, int src) { return dyn >= 0 ? d->p_dyn[dyn] : d->p_src[src]; }

void mo_system_edge_slopes(const mo_model *m, mo_data *d, int e) {
  const mo_edge *ed = &m->edge[e];
  d->q_edge[e] = edge_flow(ed, d, e, end_pressure(d, ed->a.dyn, ed->a.src), end_pressure(d, ed->b.dyn, ed->b.src));
}

int mo_system_rhs(const mo_model *m, mo_data *d, double t, const double *y, double *ydot) {
  int compressible = m->set.model_level == 3;
  mo_system_sources(m, d, t);
  for (int i = 0; i < m->ndyn; ++i) {
    if (!isfinite(y[i])) return 1;
    int a = m->dyn_act[i];
    if (compressible) {
      double dmdv, v;
      if (volume_of_mass(m, d, i, y[i], d->v_guess[i], &v, &dmdv)) return 1; /* the guess stays the last converged one */
      d->v_guess[i] = v;
      mo_curve_pressure(m->dyn_curve[i], &d->acc_p[a], v, &d->p_dyn[i], &d->dp_dyn[i]);
      d->dp_dyn[i] /= dmdv; /* dp/dm */
    } else {
      mo_curve_pressure(m->dyn_curve[i], &d->acc_p[a], y[i], &d->p_dyn[i], &d->dp_dyn[i]);
    }
    ydot[i] = 0.0;
  }
  for (int e = 0; e < m->nedge; ++e) {
    const mo_edge *ed = &m->edge[e];
    double pa = end_pressure(d, ed->a.dyn, ed->a.src), pb = end_pressure(d, ed->b.dyn, ed->b.src);
    double g, q;
    if (compressible) {
      /* mass flow rho_mean q(dp; rho_mean), rho_mean = (pa + pb + 2 p_atm) / (2RT):
       * d/dp_a = rho g + (q + rho dq/drho) / (2RT), d/dp_b = -rho g + (q + rho dq/drho) / (2RT);
       * dq/drho (nonzero for darcy and regime laws) by a central difference */
      double rho = (pa + pb + 2.0 * MO_P_ATM) / (2.0 * RT);
      mo_flow_law law = mo_flow_law_at_density(&ed->law, rho);
      q = mo_flow(&law, pa - pb, &g);
      double dqdr = 0.0;
      if (mo_flow_density_dependent(&ed->law)) {
        double h = MO_DENSITY_DIFF_STEP * rho;
        mo_flow_law lp = mo_flow_law_at_density(&ed->law, rho + h), lm = mo_flow_law_at_density(&ed->law, rho - h);
        dqdr = (mo_flow(&lp, pa - pb, NULL) - mo_flow(&lm, pa - pb, NULL)) / (2.0 * h);
      }
      double side = (q + rho * dqdr) / (2.0 * RT);
      d->ga_edge[e] = rho * g + side;
      d->gb_edge[e] = -rho * g + side;
      q *= rho;
    } else {
      q = edge_flow(ed, d, e, pa, pb);
    }
    d->q_edge[e] = q;
    if (ed->a.dyn >= 0) ydot[ed->a.dyn] -= q;
    if (ed->b.dyn >= 0) ydot[ed->b.dyn] += q;
  }
  return 0;
}

/* The add calls of df/dy, edge by edge; without slopes (ga NULL) every value
 * is 0 and only the sequence of (i, j) counts (the sparsity pattern).  The
 * sequence depends on the structure alone, as engine/sparse.h requires. */
static void jacobian_edge(const mo_model *m, int e, const double *ga, const double *gb, const double *dp, mo_add_fn add,
                          void *ctx) {
  const mo_edge *ed = &m->edge[e];
  int ia = ed->a.dyn, ib = ed->b.dyn;
  /* dq/dy_a and dq/dy_b through the ends' pressures */
  if (ia >= 0) {
    double dq = ga ? ga[e] * dp[ia] : 0.0;
    add(ctx, ia, ia, -dq);
    if (ib >= 0) add(ctx, ib, ia, dq);
  }
  if (ib >= 0) {
    double dq = ga ? gb[e] * dp[ib] : 0.0;
    add(ctx, ib, ib, dq);
    if (ia >= 0) add(ctx, ia, ib, -dq);
  }
}

static void jacobian_edges(const mo_model *m, const double *ga, const double *gb, const double *dp, mo_add_fn add,
                           void *ctx) {
  for (int e = 0; e < m->nedge; ++e) jacobian_edge(m, e, ga, gb, dp, add, ctx);
}

void mo_system_jacobian_edge(const mo_model *m, const mo_data *d, int e, mo_add_fn add, void *ctx) {
  jacobian_edge(m, e, d->ga_edge, d->gb_edge, d->dp_dyn, add, ctx);
}

void mo_system_jacobian(const mo_model *m, mo_data *d, double t, const double *y, mo_add_fn add, void *ctx) {
  (void)t;
  (void)y;
  jacobian_edges(m, d->ga_edge, d->gb_edge, d->dp_dyn, add, ctx);
}

void mo_system_jacobian_calls(const void *model, mo_add_fn add, void *ctx) {
  jacobian_edges(model, NULL, NULL, NULL, add, ctx);
}

void mo_system_dfdt(const mo_model *m, mo_data *d, double t, double *dfdt) {
  for (int i = 0; i < m->ndyn; ++i) dfdt[i] = 0.0;
  for (int e = 0; e < m->nedge; ++e) {
    const mo_edge *ed = &m->edge[e];
    double dq = 0.0;
    if (ed->a.dyn < 0)
      dq += d->ga_edge[e] * (d->global_sources ? mo_waveform_slope(m->wf[ed->a.src], t) : d->seg_slope[ed->a.src]);
    if (ed->b.dyn < 0)
      dq += d->gb_edge[e] * (d->global_sources ? mo_waveform_slope(m->wf[ed->b.src], t) : d->seg_slope[ed->b.src]);
    if (ed->a.dyn >= 0) dfdt[ed->a.dyn] -= dq;
    if (ed->b.dyn >= 0) dfdt[ed->b.dyn] += dq;
  }
}

void mo_system_jvp(const mo_model *m, const mo_data *d, const double *x, double *out) {
  for (int i = 0; i < m->ndyn; ++i) out[i] = 0.0;
  for (int e = 0; e < m->nedge; ++e) {
    const mo_edge *ed = &m->edge[e];
    int ia = ed->a.dyn, ib = ed->b.dyn;
    double dq = 0.0;
    if (ia >= 0) dq += d->ga_edge[e] * d->dp_dyn[ia] * x[ia];
    if (ib >= 0) dq += d->gb_edge[e] * d->dp_dyn[ib] * x[ib];
    if (ia >= 0) out[ia] -= dq;
    if (ib >= 0) out[ib] += dq;
  }
}

double mo_system_root_one(const mo_model *m, mo_data *d, int k, double yi) {
  int i = m->root_dyn[k];
  if (m->set.model_level == 3) return volume_of(m, d, i, yi, d->v_guess[i]) - m->root_v[k];
  return yi - m->root_v[k];
}

void mo_system_roots(const mo_model *m, mo_data *d, const double *y, double *g) {
  for (int k = 0; k < m->nroot; ++k) g[k] = mo_system_root_one(m, d, k, y[m->root_dyn[k]]);
}

double mo_system_supply(const mo_model *m, const mo_data *d) {
  double s = 0.0;
  for (int e = 0; e < m->nedge; ++e) {
    const mo_edge *ed = &m->edge[e];
    if (ed->a.dyn < 0) s += d->q_edge[e];
    if (ed->b.dyn < 0) s -= d->q_edge[e];
  }
  return s;
}
