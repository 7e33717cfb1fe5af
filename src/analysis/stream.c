/* analysis/stream.c: the two-pass analyser (method in analysis/stream.h). */
#include "analysis/stream.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "physics/kinematics.h"
#include "physics/waveform.h"

/* ---- make and free ------------------------------------------------------------ */

static void analyzer_free(mo_analyzer *an) {
  if (!an) return;
  mo_metrics_free(an->mt);
  free(an->acc);
  free(an->delta);
  free(an->moved);
  free(an->ac.p);
  free(an->dp_lo);
  free(an->dp_hi);
  free(an->kbuf);
  free(an->ctip);
  free(an->ck);
  free(an->part_v);
  free(an->part_ps);
  free(an->out_t);
  free(an->out_v);
  free(an->out_ps);
  mo_rows_free(&an->rows);
  mo_rows_free(&an->kymo);
  free(an);
}

/* The analyser's buffers fit a model with as many actuators and segments
 * (its model pointer may be stale: models of one data come and go). */
static int ncilia(const mo_model *m) { return m->carpet.rows * m->carpet.cols; }

/* What the analyser holds for its shape, without the output rows. */
static size_t fixed_bytes(const mo_analyzer *an) {
  size_t na = (size_t)(an->nact > 0 ? an->nact : 1), ne = (size_t)(an->nedge > 0 ? an->nedge : 1);
  size_t nc = (size_t)(an->ncil0 > 0 ? an->ncil0 : 1);
  return sizeof *an + na * (sizeof *an->acc + 2 * sizeof *an->ac.p + sizeof *an->delta + 1) + 2 * ne * sizeof *an->dp_lo +
         nc * (sizeof *an->ctip + 2 * sizeof *an->ck);
}

static int fits(const mo_analyzer *an, const mo_model *m) {
  return an->nact == m->nact && an->nseg == m->cilium.nseg && an->ncil0 == ncilia(m) && an->nedge == m->nedge;
}

int mo_analyzer_get(const mo_model *m, mo_data *d, mo_analyzer **out, mo_error *err) {
  mo_analyzer *an = d->analyzer;
  if (an && fits(an, m)) {
    if (an->m != m) an->serial = 0;
    an->m = m;
    *out = an;
    return MO_OK;
  }
  if (an) d->analyzer_free(an);
  d->analyzer = NULL;
  an = calloc(1, sizeof *an);
  size_t na = (size_t)(m->nact > 0 ? m->nact : 1), ne = (size_t)(m->nedge > 0 ? m->nedge : 1);
  if (an) {
    an->acc = calloc(na, sizeof *an->acc);
    an->delta = calloc(na, sizeof *an->delta);
    an->moved = calloc(na, 1);
    an->ac.p = calloc(2 * na, sizeof *an->ac.p);
    an->dp_lo = calloc(ne, sizeof *an->dp_lo);
    an->dp_hi = calloc(ne, sizeof *an->dp_hi);
    an->kbuf = calloc((size_t)(m->cilium.nseg > 2 ? m->cilium.nseg : 2), sizeof *an->kbuf);
    an->ctip = calloc((size_t)(ncilia(m) > 0 ? ncilia(m) : 1), sizeof *an->ctip);
    an->ck = calloc(2 * (size_t)(ncilia(m) > 0 ? ncilia(m) : 1), sizeof *an->ck);
  }
  if (!an || !an->acc || !an->delta || !an->moved || !an->ac.p || !an->dp_lo || !an->dp_hi || !an->kbuf || !an->ctip || !an->ck) {
    analyzer_free(an);
    return mo_fail(err, MO_ENOMEM, "out of memory for the analysis");
  }
  an->m = m;
  an->ac.k = an->ac.p + na;
  an->nact = m->nact;
  an->nseg = m->cilium.nseg;
  an->nedge = m->nedge;
  an->ncil0 = an->ncil = ncilia(m);
  an->bytes = fixed_bytes(an);
  d->analyzer = an;
  d->analyzer_free = analyzer_free;
  *out = an;
  return MO_OK;
}

/* ---- passes ------------------------------------------------------------------- */

static void act_metrics_reset(mo_act_metrics *am) {
  memset(am, 0, sizeof *am);
  am->v_min = am->p_min = am->kappa_min = INFINITY;
  am->v_max = am->p_max = am->kappa_max = -INFINITY;
  am->t_rise = am->t_fall = NAN;
}

static mo_metrics *metrics_new(const mo_model *m) {
  mo_metrics *mt = calloc(1, sizeof *mt);
  if (!mt) return NULL;
  mt->nact = m->nact;
  mt->act = calloc((size_t)(m->nact > 0 ? m->nact : 1), sizeof *mt->act);
  mt->nedge = m->nedge;
  mt->re_max = calloc((size_t)(m->nedge > 0 ? m->nedge : 1), sizeof *mt->re_max);
  if (!mt->act || !mt->re_max) {
    mo_metrics_free(mt);
    return NULL;
  }
  if (mo_carpet_metrics_make(m, &mt->carpet) != MO_OK) {
    mo_metrics_free(mt);
    return NULL;
  }
  mt->has_carpet = mt->carpet.rows > 0;
  for (int a = 0; a < m->nact; ++a) act_metrics_reset(&mt->act[a]);
  return mt;
}

static int begin_outputs(mo_analyzer *an) {
  const mo_model *m = an->m;
  an->out_rows = 0;
  an->kymo_stride = mo_kymo_stride(m);
  an->kymo_from = an->want_rows ? mo_record_array_column(m) : -1;
  long nout = (long)m->set.samples + 2;
  int st = an->want_rows ? mo_rows_reset(&an->rows, mo_record_ncol(m), nout) : mo_rows_reset(&an->rows, 0, 0);
  if (st == MO_OK) st = mo_rows_reset(&an->kymo, mo_kymo_ncol(m), nout / an->kymo_stride + 2);
  an->bytes = fixed_bytes(an) + (an->rows.room + an->kymo.room) * sizeof(double);
  return st;
}

/* The carpet cilia's paths start empty; the vertex rule's weights (see stream.h). */
static void carpet_begin(mo_analyzer *an) {
  const mo_model_carpet *k = &an->m->carpet;
  double lb = k->seg_length[0], lt = k->seg_length[1];
  an->cw[0] = 0.5 * lb * lb + lb * (k->gap + lt);
  an->cw[1] = 0.5 * lt * lt;
  an->cvertex = MO_CARPET_VERTEX_DX * (lb + k->gap + lt);
  for (int i = 0; i < an->ncil; ++i) {
    mo_tip_reset(&an->ctip[i]);
    an->ck[2 * i] = an->ck[2 * i + 1] = NAN;
  }
}

/* Actuator a's accumulators at a pass's start (resolution fraction dv). */
static void acc_reset(mo_analyzer *an, int a, double dv) {
  mo_act_acc *ac = &an->acc[a];
  ac->ord = 0;
  an->mt->act[a].n_rise = an->mt->act[a].n_fall = 0;
  ac->rise_at = ac->rise_before = ac->fall_at = ac->fall_before = NAN;
  ac->t_prev = NAN;
  an->delta[a] = dv * an->m->act[a].vscale;
}

int mo_analyzer_begin(mo_analyzer *an, mo_data *d, int pass, double dv, mo_error *err) {
  const mo_model *m = an->m;
  (void)d;
  if (pass == 1) {
    mo_metrics_free(an->mt);
    an->mt = metrics_new(m);
    if (!an->mt) return mo_fail(err, MO_ENOMEM, "out of memory for the metrics");
    an->serial = 0;
    mo_tip_reset(&an->tip);
    mo_tip_reset(&an->tip_half);
    an->tip_plain = 0;
    carpet_begin(an);
    for (int e = 0; e < m->nedge; ++e) {
      an->dp_lo[e] = INFINITY;
      an->dp_hi[e] = -INFINITY;
    }
    an->mt->nsamples = 0;
  } else if (!an->mt) {
    return mo_fail(err, MO_EINTERNAL, "analysis pass 2 without pass 1");
  } else if (begin_outputs(an) != MO_OK) {
    return mo_fail(err, MO_ENOMEM, "out of memory for the timeseries (%d columns x %d rows)", mo_record_ncol(m),
                   m->set.samples);
  }
  for (int a = 0; a < m->nact; ++a) acc_reset(an, a, dv);
  an->part = NULL; /* the whole model's samples, until a part's sink is made */
  an->pass = pass;
  an->dv = dv;
  an->failed = 0;
  return MO_OK;
}

/* Whether actuator a's sample is analysed (see the resolution rule). */
static int takes(const mo_analyzer *an, int a, double v, unsigned flags) {
  const mo_act_acc *ac = &an->acc[a];
  return ac->ord == 0 || (flags & MO_SAMPLE_LAST) || fabs(v - ac->v_last) > an->delta[a];
}

static void note_outside(mo_act_metrics *am, const mo_curve *c, double v, double tol) {
  if (!(v < c->v[0] - tol || v > c->v[c->n - 1] + tol)) return;
  double far = v < c->v[0] ? c->v[0] - v : v - c->v[c->n - 1];
  double prev = am->outside ? (am->outside_v < c->v[0] ? c->v[0] - am->outside_v : am->outside_v - c->v[c->n - 1]) : -1.0;
  if (far > prev) am->outside_v = v;
  am->outside++;
}

/* The per-sample work of one element (actuator, restrictor, carpet cilium), inlined into both loops that
 * take it, the whole model's and a part's (measured: left to the compiler, the second loop kept it from
 * being inlined in the first, and a whole 1024-actuator carpet took 4-6 % longer). */
#define MO_SAMPLE_INLINE static inline __attribute__((always_inline))

MO_SAMPLE_INLINE void range_actuator(mo_analyzer *an, int a, double v) {
  const mo_model *m = an->m;
  const mo_curve *c = m->act[a].curve;
  mo_act_acc *ac = &an->acc[a];
  mo_act_metrics *am = &an->mt->act[a];
  double p, k;
  mo_curve_pressure_kappa(c, &an->ac.p[a], v, &p, &k);
  if (v < am->v_min) am->v_min = v;
  if (v > am->v_max) am->v_max = v;
  if (p < am->p_min) am->p_min = p;
  if (p > am->p_max) am->p_max = p;
  if (k < am->kappa_min) {
    am->kappa_min = k;
    ac->ord_kmin = ac->ord;
  }
  if (k > am->kappa_max) {
    am->kappa_max = k;
    ac->ord_kmax = ac->ord;
  }
  note_outside(am, c, v, 1e-6 * m->act[a].vscale);
  ac->v_last = v;
  ac->p_last = p;
  ac->k_last = k;
  ac->ord++;
}

/* Pressure at an edge end for the Reynolds number: a dynamic actuator's
 * from its curve, anything else its source's. */
static double end_pressure(const mo_analyzer *an, int act, int src, const double *ps) {
  if (act >= 0 && an->m->act[act].kind == MO_ACT_DYNAMIC) return an->acc[act].p_last;
  return ps[src];
}

static int end_moved(const mo_analyzer *an, int act) {
  return act < 0 || an->m->act[act].kind != MO_ACT_DYNAMIC || an->moved[act];
}

MO_SAMPLE_INLINE void range_edge(mo_analyzer *an, int e, const double *ps) {
  const mo_edge *ed = &an->m->edge[e];
  if (!end_moved(an, ed->act_a) && !end_moved(an, ed->act_b)) return;
  double dp = end_pressure(an, ed->act_a, ed->a.src, ps) - end_pressure(an, ed->act_b, ed->b.src, ps);
  if (dp < an->dp_lo[e]) an->dp_lo[e] = dp;
  if (dp > an->dp_hi[e]) an->dp_hi[e] = dp;
}

/* Each loop below takes the current part's elements (their model indices) or,
 * without a part, all of the model's: two loops, so that the whole model's
 * stays a plain loop over 0 .. n - 1. */
static void range_edges(mo_analyzer *an, const double *ps) {
  const mo_part_view *p = an->part;
  if (p)
    for (int j = 0; j < p->nedge; ++j) range_edge(an, p->edge[j], ps);
  else
    for (int e = 0; e < an->m->nedge; ++e) range_edge(an, e, ps);
}

/* Each restrictor's largest Reynolds number over the samples: at its least
 * or its greatest pressure drop, every law's flow being odd and monotone in
 * the drop (physics/restrictor.h). */
static void reynolds_max(mo_analyzer *an) {
  const mo_model *m = an->m;
  for (int e = 0; e < m->nedge; ++e) {
    const mo_flow_law *law = &m->edge[e].law;
    double re = 0.0;
    if (an->dp_lo[e] <= an->dp_hi[e]) {
      double lo = mo_flow_reynolds(law, mo_flow(law, an->dp_lo[e], NULL));
      double hi = mo_flow_reynolds(law, mo_flow(law, an->dp_hi[e], NULL));
      re = lo > hi ? lo : hi;
    }
    an->mt->re_max[e] = re;
  }
}

/* An event sample (a snap, a branch crossing, the cycle's first or last): every tip path keeps it. */
static int event_sample(unsigned flags) {
  return (flags & (MO_SAMPLE_SNAP | MO_SAMPLE_ROOT | MO_SAMPLE_FIRST | MO_SAMPLE_LAST)) != 0;
}

/* The cilium tip path's next vertex, when a segment moved. */
static void range_tip(mo_analyzer *an) {
  const mo_model_cilium *c = &an->m->cilium;
  int moved = 0;
  for (int s = 0; s < c->nseg; ++s) {
    an->kbuf[s] = an->acc[c->act[s]].k_last;
    moved |= an->moved[c->act[s]];
  }
  if (!moved) return;
  double x, y;
  mo_chain_tip(c->nseg, an->kbuf, c->length, c->gap, &x, &y);
  /* the coarse path keeps every event vertex and every other plain one */
  int event = event_sample(an->flags);
  if (event || an->tip_plain++ % 2 == 0) mo_tip_add(&an->tip_half, x, y);
  mo_tip_add(&an->tip, x, y);
}

/* Every carpet cilium's tip path: a vertex at an event sample, or where the
 * tip may have moved more than cvertex since the last one (stream.h). */
MO_SAMPLE_INLINE void range_cilium(mo_analyzer *an, int i, int event) {
  const mo_model_carpet *k = &an->m->carpet;
  int b = k->base[i], t = k->tip[i];
  if (!an->moved[b] && !an->moved[t]) return;
  double kap[2] = {an->acc[b].k_last, an->acc[t].k_last}, *last = &an->ck[2 * i];
  double moved = an->cw[0] * fabs(kap[0] - last[0]) + an->cw[1] * fabs(kap[1] - last[1]);
  if (!event && moved <= an->cvertex) return; /* NAN (no vertex yet) fails the test */
  double x, y;
  mo_chain_tip(2, kap, k->seg_length, k->gap, &x, &y);
  mo_tip_add(&an->ctip[i], x, y);
  last[0] = kap[0];
  last[1] = kap[1];
}

static void range_carpet(mo_analyzer *an) {
  const mo_part_view *p = an->part;
  int event = event_sample(an->flags);
  if (p)
    for (int j = 0; j < p->ncil; ++j) range_cilium(an, p->cil[j], event);
  else
    for (int i = 0; i < an->ncil; ++i) range_cilium(an, i, event);
}

MO_SAMPLE_INLINE void pass1_actuator(mo_analyzer *an, int a, double v, unsigned flags) {
  an->moved[a] = (unsigned char)takes(an, a, v, flags);
  if (an->moved[a]) range_actuator(an, a, v);
}

static void pass1_sample(mo_analyzer *an, unsigned flags, const double *v, const double *ps) {
  const mo_model *m = an->m;
  const mo_part_view *p = an->part;
  an->flags = flags;
  if (p)
    for (int j = 0; j < p->nact; ++j) pass1_actuator(an, p->act[j], v[p->act[j]], flags);
  else
    for (int a = 0; a < m->nact; ++a) pass1_actuator(an, a, v[a], flags);
  range_edges(an, ps);
  if (m->cilium.nseg > 0 && !an->part) range_tip(an); /* parts are never made of a scene with a cilium (run/parts.h) */
  if (an->ncil > 0) range_carpet(an);
  an->mt->nsamples++;
}

/* Time at which kappa passes mid on the interval (ta, ka) - (tb, kb). */
static double interpolate(double ta, double ka, double tb, double kb, double mid) {
  double w = (kb != ka) ? (mid - ka) / (kb - ka) : 0.0;
  return ta + w * (tb - ta);
}

/* The crossing found between the last analysed sample and this one lies on
 * the last sample interval (from the latest, skipped sample) unless that
 * sample is already past mid; then it lies before it. */
static double crossing_time(const mo_analyzer *an, int a, double t, double k, double mid, int up) {
  const mo_act_acc *ac = &an->acc[a];
  if (!(ac->t_prev > ac->t_last)) return interpolate(ac->t_last, ac->k_last, t, k, mid);
  double kp;
  mo_curve_kappa(an->m->act[a].curve, &an->ac.k[a], ac->v_prev, &kp, NULL);
  int before = up ? kp < mid : kp > mid;
  return before ? interpolate(ac->t_prev, kp, t, k, mid) : interpolate(ac->t_last, ac->k_last, ac->t_prev, kp, mid);
}

/* Count a crossing at tc after analysed sample i (up: a rise) and keep the
 * first one at/after the curvature extreme and the first before it. */
static void note_crossing(mo_act_acc *ac, mo_act_metrics *am, long i, int up, double tc) {
  if (up) {
    am->n_rise++;
    if (i >= ac->ord_kmin && isnan(ac->rise_at)) ac->rise_at = tc;
    if (i < ac->ord_kmin && isnan(ac->rise_before)) ac->rise_before = tc;
  } else {
    am->n_fall++;
    if (i >= ac->ord_kmax && isnan(ac->fall_at)) ac->fall_at = tc;
    if (i < ac->ord_kmax && isnan(ac->fall_before)) ac->fall_before = tc;
  }
}

/* A mid-stroke crossing between the previous analysed sample (pair index
 * i) and this one. */
MO_SAMPLE_INLINE void cross_actuator(mo_analyzer *an, int a, double t, double v) {
  const mo_model *m = an->m;
  mo_act_acc *ac = &an->acc[a];
  mo_act_metrics *am = &an->mt->act[a];
  double k;
  mo_curve_kappa(m->act[a].curve, &an->ac.k[a], v, &k, NULL);
  if (ac->ord > 0 && am->stroke > 0.0) {
    double mid = 0.5 * (am->kappa_min + am->kappa_max), ki = ac->k_last;
    long i = ac->ord - 1;
    int up = ki < mid && k >= mid, down = ki > mid && k <= mid;
    if (up || down) note_crossing(ac, am, i, up, crossing_time(an, a, t, k, mid, up));
  }
  if (ac->ord == 0) {
    ac->k_first = k;
    ac->t_first = t;
  }
  ac->v_last = v;
  ac->k_last = k;
  ac->t_last = t;
  ac->ord++;
}

/* The output row and the kymograph's, which copies the row's tip drops when it holds them all. */
static void pass2_outputs(mo_analyzer *an, double t, const double *v, const double *ps) {
  const mo_model *m = an->m;
  double *row = an->want_rows ? mo_rows_next(&an->rows) : NULL;
  if (row) mo_record_row(m, an->ac, t, v, ps, an->kbuf, row);
  if (an->kymo.ncol > 0 && an->out_rows % an->kymo_stride == 0) {
    double *kr = mo_rows_next(&an->kymo);
    if (kr && row && an->kymo_from >= 0) mo_kymo_row_from(m, row, an->kymo_from, kr);
    else if (kr) mo_kymo_row(m, an->ac, t, v, kr);
  }
  an->out_rows++;
}

/* A part's output sample: its actuators' volumes and its sources'
 * pressures into the state of output sample part_out (the first part sets
 * the times, the others must meet them). */
static void keep_part_output(mo_analyzer *an, double t, const double *v, const double *ps) {
  const mo_part_view *p = an->part;
  long k = an->part_out++;
  if (k >= an->out_cap) {
    an->part_mismatch = 1;
    return;
  }
  if (k >= an->out_n) {
    an->out_t[k] = t;
    an->out_n = k + 1;
  } else if (fabs(t - an->out_t[k]) > MO_TIME_RESOLUTION * an->m->period) {
    an->part_mismatch = 1;
  }
  double *ov = an->out_v + (size_t)k * (size_t)an->m->nact, *ops = an->out_ps + (size_t)k * (size_t)an->m->nsrc;
  for (int j = 0; j < p->nact; ++j) ov[p->act[j]] = v[p->act[j]];
  for (int j = 0; j < p->nsrc; ++j) ops[p->src[j]] = ps[p->src[j]];
}

MO_SAMPLE_INLINE void pass2_actuator(mo_analyzer *an, int a, double t, double v, unsigned flags) {
  if (takes(an, a, v, flags)) cross_actuator(an, a, t, v);
  an->acc[a].v_prev = v;
  an->acc[a].t_prev = t;
}

static void pass2_sample(mo_analyzer *an, double t, unsigned flags, const double *v, const double *ps) {
  const mo_part_view *p = an->part;
  if (p)
    for (int j = 0; j < p->nact; ++j) pass2_actuator(an, p->act[j], t, v[p->act[j]], flags);
  else
    for (int a = 0; a < an->m->nact; ++a) pass2_actuator(an, a, t, v[a], flags);
  if (!(flags & MO_SAMPLE_OUTPUT)) return;
  if (an->part) keep_part_output(an, t, v, ps);
  else pass2_outputs(an, t, v, ps);
}

void mo_analyzer_sample(mo_analyzer *an, double t, unsigned flags, const double *v, const double *ps) {
  if (an->pass == 1) pass1_sample(an, flags, v, ps);
  else if (an->pass == 2) pass2_sample(an, t, flags, v, ps);
}

static void sink_sample(void *ctx, mo_data *d, double t, unsigned flags, const double *v, const double *ps) {
  (void)d;
  mo_analyzer_sample(ctx, t, flags, v, ps);
}

/* A new recorded cycle replaces the one the pass has taken so far. */
static void sink_begin(void *ctx, mo_data *d) {
  mo_analyzer *an = ctx;
  mo_error err;
  if (an->pass && mo_analyzer_begin(an, d, an->pass, an->dv, &err) != MO_OK) {
    an->failed = 1; /* reported by mo_metrics_compute_rows */
    an->pass = 0;   /* no metrics to take the cycle's samples into */
  }
}

mo_sink mo_analyzer_sink(mo_analyzer *an) {
  mo_sink s = {sink_sample, sink_begin, an};
  return s;
}

/* ---- parts (stream.h) --------------------------------------------------------------- */

/* A part's sample: its values scattered into the whole model's sample, then taken as one. */
static void part_sample(void *ctx, mo_data *d, double t, unsigned flags, const double *v, const double *ps) {
  (void)d;
  mo_analyzer *an = ctx;
  const mo_part_view *p = an->part;
  for (int j = 0; j < p->nact; ++j) an->part_v[p->act[j]] = v[j];
  for (int j = 0; j < p->nsrc; ++j) an->part_ps[p->src[j]] = ps[j];
  if (an->pass) an->part_samples++;
  mo_analyzer_sample(an, t, flags, an->part_v, an->part_ps);
}

/* Pass 1 of the current part from its start again: a later recorded cycle of its run replaces the one it took. */
static void part_restart(mo_analyzer *an) {
  const mo_part_view *p = an->part;
  for (int j = 0; j < p->nact; ++j) {
    act_metrics_reset(&an->mt->act[p->act[j]]);
    acc_reset(an, p->act[j], an->dv);
  }
  for (int j = 0; j < p->nedge; ++j) {
    an->dp_lo[p->edge[j]] = INFINITY;
    an->dp_hi[p->edge[j]] = -INFINITY;
  }
  for (int j = 0; j < p->ncil; ++j) {
    int i = p->cil[j];
    mo_tip_reset(&an->ctip[i]);
    an->ck[2 * i] = an->ck[2 * i + 1] = NAN;
  }
  an->mt->nsamples -= an->part_samples;
  an->part_samples = 0;
}

/* A part's recorded cycle begins: once in a replay (pass 2 may not begin again: its output samples would be
 * taken twice), and in pass 1 taken live again for every later recorded cycle of the part's run. */
static void part_begin(void *ctx, mo_data *d) {
  (void)d;
  mo_analyzer *an = ctx;
  if (an->part_began++ == 0 || !an->pass) return;
  if (an->pass == 1) part_restart(an);
  else an->part_mismatch = 1;
}

mo_sink mo_analyzer_part_sink(mo_analyzer *an, const mo_part_view *p) {
  an->part = p;
  an->part_out = 0;
  an->part_began = 0;
  an->part_samples = 0;
  mo_sink s = {part_sample, part_begin, an};
  return s;
}

/* Output samples 0 .. n of part from's actuators, copied to part to's. */
static void copy_part_outputs(mo_analyzer *an, const mo_part_view *from, const mo_part_view *to, long n) {
  size_t na = (size_t)an->m->nact;
  for (long k = 0; k < n; ++k) {
    double *ov = an->out_v + (size_t)k * na;
    for (int j = 0; j < from->nact; ++j) ov[to->act[j]] = ov[from->act[j]];
  }
}

void mo_analyzer_copy_part(mo_analyzer *an, const mo_part_view *from, const mo_part_view *to) {
  for (int j = 0; j < from->nact; ++j) {
    int a = from->act[j], b = to->act[j];
    an->acc[b] = an->acc[a];
    an->mt->act[b] = an->mt->act[a];
  }
  for (int j = 0; j < from->nedge; ++j) {
    an->dp_lo[to->edge[j]] = an->dp_lo[from->edge[j]];
    an->dp_hi[to->edge[j]] = an->dp_hi[from->edge[j]];
  }
  for (int j = 0; j < from->ncil; ++j) {
    int c = from->cil[j], e = to->cil[j];
    an->ctip[e] = an->ctip[c];
    an->ck[2 * e] = an->ck[2 * c];
    an->ck[2 * e + 1] = an->ck[2 * c + 1];
  }
  if (an->pass == 2 && an->part == from) copy_part_outputs(an, from, to, an->part_out < an->out_n ? an->part_out : an->out_n);
  if (an->pass == 1 && an->part == from) an->mt->nsamples += an->part_samples; /* pass 1 counts them */
}

static int parts_room(mo_analyzer *an, long nout) {
  const mo_model *m = an->m;
  size_t na = (size_t)(m->nact > 0 ? m->nact : 1), ns = (size_t)(m->nsrc > 0 ? m->nsrc : 1), k = (size_t)nout;
  free(an->out_t);
  free(an->out_v);
  free(an->out_ps);
  an->out_t = malloc(k * sizeof *an->out_t);
  an->out_v = malloc(k * na * sizeof *an->out_v);
  an->out_ps = malloc(k * ns * sizeof *an->out_ps);
  an->out_cap = an->out_t && an->out_v && an->out_ps ? nout : 0;
  return an->out_cap == nout ? MO_OK : MO_ENOMEM;
}

int mo_analyzer_parts_begin(mo_analyzer *an, long nout, mo_error *err) {
  const mo_model *m = an->m;
  size_t na = (size_t)(m->nact > 0 ? m->nact : 1), ns = (size_t)(m->nsrc > 0 ? m->nsrc : 1);
  an->part = NULL;
  an->out_n = 0;
  an->part_mismatch = 0;
  if (!an->part_v) an->part_v = calloc(na, sizeof *an->part_v);
  if (!an->part_ps) an->part_ps = calloc(ns, sizeof *an->part_ps);
  if (!an->part_v || !an->part_ps) return mo_fail(err, MO_ENOMEM, "out of memory for the analysis of the parts");
  if (an->pass != 2) return MO_OK;
  if (nout < 1 || (double)nout * (double)na > (double)MO_PARTS_MAX_OUT_CELLS)
    return mo_fail(err, MO_EINTERNAL, "the parts' output samples (%ld x %d actuators) exceed the analysis's room", nout,
                   m->nact);
  if (parts_room(an, nout) != MO_OK)
    return mo_fail(err, MO_ENOMEM, "out of memory for the parts' output samples (%ld x %d actuators)", nout, m->nact);
  for (size_t i = 0; i < (size_t)nout * ns; ++i) an->out_ps[i] = NAN; /* a source no part holds */
  an->bytes += (size_t)nout * (1 + na + ns) * sizeof(double);
  return MO_OK;
}

int mo_analyzer_parts_outputs(mo_analyzer *an, mo_error *err) {
  const mo_model *m = an->m;
  an->part = NULL;
  if (an->part_mismatch)
    return mo_fail(err, MO_EINTERNAL, "the parts of the network gave their output samples at different times");
  for (long k = 0; k < an->out_n; ++k) {
    double *ps = an->out_ps + (size_t)k * (size_t)m->nsrc;
    for (int s = 0; s < m->nsrc; ++s)
      if (isnan(ps[s])) ps[s] = mo_waveform_eval(m->wf[s], an->out_t[k]);
    pass2_outputs(an, an->out_t[k], an->out_v + (size_t)k * (size_t)m->nact, ps);
  }
  return MO_OK;
}

/* ---- ends of the passes ------------------------------------------------------------ */

static double segment_length_of(const mo_model *m, int a) {
  double L = m->array.n > 0 ? m->array.segment_length : MO_SEGMENT_LENGTH_DEFAULT;
  for (int s = 0; s < m->cilium.nseg; ++s)
    if (m->cilium.act[s] == a) L = m->cilium.length[s];
  return L;
}

static void end_pass1(mo_analyzer *an, mo_data *d) {
  const mo_model *m = an->m;
  mo_metrics *mt = an->mt;
  for (int a = 0; a < m->nact; ++a) {
    mo_act_metrics *am = &mt->act[a];
    am->stroke = am->kappa_max - am->kappa_min;
    am->stroke_volume = am->v_max - am->v_min;
    am->drop_max = mo_arc_drop(am->kappa_max, segment_length_of(m, a));
    am->nsnap = 0;
  }
  reynolds_max(an);
  for (int s = 0; s < d->nsnap; ++s) mt->act[d->snaps[s].act].nsnap++;
  if (m->cilium.nseg > 0 && mt->nsamples >= 3) {
    mt->has_cilium = 1;
    mt->area_signed = mo_tip_area(&an->tip);
    double half = mo_tip_area(&an->tip_half);
    /* the polygon's area converges at second order in the sample spacing:
     * halving it removes three quarters of the error (Richardson) */
    mt->area_error = mt->area_signed != 0.0 ? fabs(mt->area_signed - half) / (3.0 * fabs(mt->area_signed)) : 0.0;
    mt->area = fabs(mt->area_signed);
    mt->flow_speed = 0.5 * mt->area / (m->period * m->cilium.channel_height);
  }
  an->serial = d->run_serial;
}

/* A crossing from the cycle's last analysed sample to its first one a
 * period later: a source that jumps at the cycle's start (a square wave at
 * t = 0) takes the actuator across mid there, between two samples at the
 * same time of the cycle, which no pair inside the cycle holds.  Its time is
 * taken modulo T (the jump's: the cycle's start). */
static void cross_wrap(mo_analyzer *an, int a) {
  mo_act_acc *ac = &an->acc[a];
  mo_act_metrics *am = &an->mt->act[a];
  double T = an->m->period;
  if (ac->ord < 2 || !(am->stroke > 0.0)) return;
  double mid = 0.5 * (am->kappa_min + am->kappa_max), k0 = ac->k_first, ki = ac->k_last;
  int up = ki < mid && k0 >= mid, down = ki > mid && k0 <= mid;
  if (!up && !down) return;
  double tc = fmod(interpolate(ac->t_last, ki, ac->t_first + T, k0, mid), T);
  note_crossing(ac, am, ac->ord - 1, up, tc < 0.0 ? tc + T : tc);
}

static void end_pass2(mo_analyzer *an) {
  mo_metrics *mt = an->mt;
  const mo_model *m = an->m;
  for (int a = 0; a < m->nact; ++a) {
    const mo_act_acc *ac = &an->acc[a];
    mo_act_metrics *am = &an->mt->act[a];
    cross_wrap(an, a);
    if (!(am->stroke > 0.0) || an->mt->nsamples < 2) {
      am->t_rise = am->t_fall = NAN;
      am->n_rise = am->n_fall = 0;
      continue;
    }
    am->t_rise = isnan(ac->rise_at) ? ac->rise_before : ac->rise_at;
    am->t_fall = isnan(ac->fall_at) ? ac->fall_before : ac->fall_at;
  }
  if (an->ncil > 0 && mt->carpet.rows > 0) {
    for (int i = 0; i < an->ncil; ++i) mt->carpet.t_rise[i] = mt->act[m->carpet.base[i]].t_rise;
    mo_carpet_finish(m, an->ctip, &mt->carpet);
  }
}

void mo_analyzer_end(mo_analyzer *an, mo_data *d) {
  if (an->pass == 1) end_pass1(an, d);
  else if (an->pass == 2) end_pass2(an);
  an->pass = 0;
}

mo_metrics *mo_analyzer_take(mo_analyzer *an) {
  mo_metrics *mt = an->mt;
  an->mt = NULL;
  an->serial = 0;
  return mt;
}
