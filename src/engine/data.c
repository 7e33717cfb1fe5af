/*
 * data.c: allocation of all mutable simulation state (see engine/data.h).
 * Buffer sizes follow from the model: the trace holds one cycle's analysis
 * and output grids plus room for every quasi-static snap (with its traced
 * path) and a bounded number of root crossings.
 */
#include "engine/data.h"

#include "base/clock.h"

#include <stdlib.h>
#include <string.h>

#include "engine/steppers/stepper.h"
#include "morpho/init.h"

/* Root crossings (and so dynamic snaps) room per root function and cycle:
 * a branch boundary is crossed twice in a plain periodic cycle; beyond
 * this many the analysis warns that some were not recorded. */
#define MO_CROSSINGS_PER_ROOT 4

static int max_branches(const mo_model *m) {
  int b = 1;
  for (int i = 0; i < m->nact; ++i)
    if (m->act[i].curve->nbranch > b) b = m->act[i].curve->nbranch;
  return b;
}

/* Quasi-static events per segment: every pressure-controlled actuator can
 * cross each of its branch boundaries once, plus one consistency snap at
 * the segment's start. */
static int qcap_of(const mo_model *m) { return m->npc * (max_branches(m) + 1) + 1; }

/* The buffers a data holds for the model's shape, with their element
 * counts: one list for making, freeing and counting them.  Counts come
 * from a data_sizes (ODE states, edges and root functions at least 1, so
 * that every buffer exists; na1: actuators, at least 1). */
typedef struct data_sizes {
  size_t nd, na, na1, ns, ne, nr;
} data_sizes;

static data_sizes sizes_of(const mo_data *d) {
  data_sizes z;
  z.nd = (size_t)(d->ndyn > 0 ? d->ndyn : 1);
  z.na = (size_t)d->nact;
  z.na1 = z.na > 0 ? z.na : 1;
  z.ns = (size_t)d->nsrc;
  z.ne = (size_t)(d->nedge > 0 ? d->nedge : 1);
  z.nr = (size_t)(d->nroot > 0 ? d->nroot : 1);
  return z;
}

/* The accelerators are one block, PV then KV (acc_k points into it). */
#define MO_DATA_BUFFERS(X)                                                                            \
  X(y, z.nd) X(v, z.na) X(branch, z.na) X(seg_p0, z.ns) X(seg_slope, z.ns) X(p_dyn, z.nd)              \
  X(dp_dyn, z.nd) X(p_src, z.ns) X(q_edge, z.ne) X(ga_edge, z.ne) X(gb_edge, z.ne) X(v_guess, z.nd)    \
  X(ydot, z.nd) X(ytmp, z.nd) X(v_cycle, 2 * z.na1) X(b_cycle, z.na1)                                  \
  X(v_hist, (size_t)MO_SUBHARMONIC_MAX * z.na1) X(y_first, z.nd) X(rec_y, z.nd) X(rec_branch, z.na1)  \
  X(acc_p, 2 * z.na1) X(root_flags, z.nr) X(root_list, z.nr)

/* State-change samples per path actuator (engine/model.h, path_dyn) and
 * cycle, per unit of sample resolution: an actuator that sweeps its whole
 * volume range up and back takes 2 / sample_dv of them; allow twice that. */
#define MO_STATE_SAMPLES_PER_RANGE 4.0

long mo_trace_samples_bound(const mo_model *m, double refine) {
  long qs = (long)m->ncorner * qcap_of(m);
  double dv = m->set.sample_dv / (refine > 1.0 ? refine : 1.0);
  double by_state = m->npath > 0 && dv > 0.0 ? MO_STATE_SAMPLES_PER_RANGE * m->npath / dv : 0.0;
  if (by_state > 1e9) by_state = 1e9;
  return (long)m->set.analysis_samples + m->set.samples + (m->ndyn > 0 ? m->set.analysis_fine : 0) + 8 +
         qs * (m->set.snap_path_points + 2) + (long)m->nroot * MO_CROSSINGS_PER_ROOT + 64 + (long)by_state;
}

/* Samples the trace must hold: none when the cycle is streamed. */
static int trace_cap_of(const mo_model *m, double refine) {
  if (m->set.keep == MO_KEEP_STREAM) return 0;
  long cap = mo_trace_samples_bound(m, refine);
  return cap > 2000000000L ? 2000000000 : (int)cap;
}


static void trace_free(mo_trace *tr) {
  free(tr->t);
  free(tr->v);
  free(tr->ps);
  free(tr->flag);
  memset(tr, 0, sizeof *tr);
}

static int trace_alloc(mo_trace *tr, const mo_model *m, int cap) {
  trace_free(tr);
  size_t c = (size_t)cap;
  tr->t = malloc(c * sizeof *tr->t);
  tr->v = malloc(c * (size_t)(m->nact > 0 ? m->nact : 1) * sizeof *tr->v);
  tr->ps = malloc(c * (size_t)(m->nsrc > 0 ? m->nsrc : 1) * sizeof *tr->ps);
  tr->flag = malloc(c);
  if (!tr->t || !tr->v || !tr->ps || !tr->flag) {
    trace_free(tr);
    return MO_ENOMEM;
  }
  tr->cap = cap;
  return MO_OK;
}

int mo_data_refine_sampling(mo_data *d, const mo_model *m, double refine, mo_error *err) {
  int cap = trace_cap_of(m, refine);
  if (cap > d->trace.cap && trace_alloc(&d->trace, m, cap) != MO_OK)
    return mo_fail(err, MO_ENOMEM, "out of memory for the trace (%d samples)", cap);
  d->sample_refine = refine;
  return MO_OK;
}

void mo_data_free(mo_data *d) {
  if (!d) return;
  mo_stepper_free(d->stepper);
  mo_growth_free(&d->growth);
#define MO_DATA_FREE(f, n) free(d->f);
  MO_DATA_BUFFERS(MO_DATA_FREE)
#undef MO_DATA_FREE
  if (d->analyzer && d->analyzer_free) d->analyzer_free(d->analyzer);
  free(d->qev);
  trace_free(&d->trace);
  free(d->snaps);
  free(d->cross);
  if (d->sunctx) SUNContext_Free(&d->sunctx);
  free(d);
}

size_t mo_data_bytes(const mo_data *d) {
  if (!d) return 0;
  data_sizes z = sizes_of(d);
  size_t b = sizeof *d;
#define MO_DATA_BYTES(f, n) b += (n) * sizeof *d->f;
  MO_DATA_BUFFERS(MO_DATA_BYTES)
#undef MO_DATA_BYTES
  b += (size_t)d->qcap * sizeof *d->qev + (size_t)d->snap_cap * sizeof *d->snaps;
  b += (size_t)d->cross_cap * sizeof *d->cross;
  size_t tc = (size_t)d->trace.cap;
  b += tc * (sizeof(double) * (1 + z.na + z.ns) + 1);
  return b;
}

int mo_data_compatible(const mo_data *d, const mo_model *m) {
  return d->nact == m->nact && d->ndyn == m->ndyn && d->nsrc == m->nsrc &&
         d->nedge == m->nedge && d->npc == m->npc && d->nroot == m->nroot &&
         d->qcap >= qcap_of(m);
}

static void reset_state(mo_data *d) {
  memset(&d->stats, 0, sizeof d->stats);
  d->trace.n = 0;
  d->trace.overflow = 0;
  d->nsnap = 0;
  d->ncross = 0;
  d->nq = 0;
  d->t = 0.0;
  d->solver_msg[0] = '\0';
  for (int i = 0; i < d->nact; ++i) {
    gsl_interp_accel_reset(&d->acc_p[i]);
    gsl_interp_accel_reset(&d->acc_k[i]);
  }
}

int mo_data_bind(mo_data *d, const mo_model *m, mo_error *err) {
  if (!mo_data_compatible(d, m))
    return mo_fail(err, MO_EINTERNAL, "data of another shape cannot be bound to model '%s'", m->name);
  int cap = trace_cap_of(m, 1.0);
  d->sample_refine = 1.0;
  d->tol_scale = 1.0;
  if (cap > d->trace.cap && trace_alloc(&d->trace, m, cap) != MO_OK)
    return mo_fail(err, MO_ENOMEM, "out of memory for the trace (%d samples)", cap);
  int scap = m->ncorner * d->qcap + m->nroot * MO_CROSSINGS_PER_ROOT + 16;
  if (scap > d->snap_cap) {
    mo_snap *ns = realloc(d->snaps, (size_t)scap * sizeof *ns);
    if (!ns) return mo_fail(err, MO_ENOMEM, "out of memory");
    d->snaps = ns;
    d->snap_cap = scap;
  }
  if (d->stepper && (d->stepper_method != m->set.method || d->stepper_level != m->set.model_level)) {
    mo_stepper_free(d->stepper);
    d->stepper = NULL;
    d->stepper_method = -1;
  }
  if (d->stepper) d->stepper->m = m;
  d->model = m;
  reset_state(d);
  return MO_OK;
}

int mo_data_make(const mo_model *m, mo_data **out, mo_error *err) {
  if (!out) return mo_fail(err, MO_EARG, "mo_data_make: no place for the data (out is NULL)");
  *out = NULL;
  if (!m) return mo_fail(err, MO_EARG, "mo_data_make: no model given");
  mo_data *d = calloc(1, sizeof *d);
  if (!d) return mo_fail(err, MO_ENOMEM, "out of memory");
  d->nact = m->nact;
  d->ndyn = m->ndyn;
  d->nsrc = m->nsrc;
  d->nedge = m->nedge;
  d->npc = m->npc;
  d->nroot = m->nroot;
  d->stepper_method = -1;
  d->hooks = mo_default_hooks();
  mo_init();
  if (SUNContext_Create(NULL, &d->sunctx) != 0) {
    free(d);
    return mo_fail(err, MO_ENOMEM, "SUNContext_Create failed");
  }
  /* every buffer zeroed (the accelerators as gsl_interp_accel_alloc leaves
   * them: the right-hand side reads one per actuator, side by side) */
  data_sizes z = sizes_of(d);
  int bad = 0;
#define MO_DATA_ALLOC(f, n)             \
  d->f = calloc((n), sizeof *d->f);     \
  bad |= !d->f;
  MO_DATA_BUFFERS(MO_DATA_ALLOC)
#undef MO_DATA_ALLOC
  d->acc_k = d->acc_p ? d->acc_p + z.na : NULL;
  d->qcap = qcap_of(m);
  d->qev = calloc((size_t)d->qcap, sizeof *d->qev);
  d->cross_cap = m->nroot * MO_CROSSINGS_PER_ROOT + 16;
  d->cross = calloc((size_t)d->cross_cap, sizeof *d->cross);
  d->nroot_list = -1;
  d->roots_needed = 1;
  bad |= !d->qev || !d->cross || mo_growth_make(&d->growth, m->ndyn, m->nedge, err) != MO_OK;
  if (bad) {
    mo_data_free(d);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  int st = mo_data_bind(d, m, err);
  if (st != MO_OK) {
    mo_data_free(d);
    return st;
  }
  *out = d;
  return MO_OK;
}

void mo_data_set_hooks(mo_data *d, const mo_hooks *hooks) {
  if (d) d->hooks = hooks ? *hooks : mo_default_hooks();
}

void mo_data_set_analysis_thread(mo_data *d, int on) {
  if (d) d->analysis_thread = on != 0;
}

int mo_data_past_wall_limit(const mo_data *d) { return d->wall_limit > 0.0 && mo_now_s() - d->wall_start > d->wall_limit; }

void mo_data_take_settings(mo_data *to, const mo_data *from) {
  to->hooks = from->hooks;
  to->analysis_thread = from->analysis_thread;
  to->wall_limit = from->wall_limit;
}

void mo_stats_add_counters(mo_stats *to, const mo_stats *from, long k) {
  to->steps += k * from->steps;
  to->rhs_evals += k * from->rhs_evals;
  to->jac_evals += k * from->jac_evals;
  to->lin_setups += k * from->lin_setups;
  to->err_fails += k * from->err_fails;
  to->nl_iters += k * from->nl_iters;
  to->nl_fails += k * from->nl_fails;
  to->unstable_steps += k * from->unstable_steps;
}
