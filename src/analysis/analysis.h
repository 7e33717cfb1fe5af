/*
 * analysis/analysis.h: metrics of the converged cycle.
 *
 * From the recorded trace (engine/data.h):
 *  - per actuator: volume, pressure and curvature ranges, the curvature
 *    stroke kappa_max - kappa_min (1/m), snap events, samples outside its
 *    curve table (linearly extrapolated: counted as a warning);
 *  - cilium: the tip path (physics/kinematics.h) and its enclosed area by the
 *    shoelace formula over every sample (grid, snap paths, roots), signed
 *    (counter-clockwise positive) and absolute, in m^2; the net flow speed
 *    estimate 0.5 A f / h of the paper (efficiency 0.5, frequency f = 1/T,
 *    channel height h);
 *  - array: for each actuator the times its curvature rises through and
 *    falls back through the middle of its stroke (first up-crossing after
 *    the curvature minimum, first down-crossing after the maximum, linear
 *    interpolation between samples); neighbour delays wrapped into
 *    (-T/2, T/2] and averaged along the array; wave speed = spacing / delay;
 *    phase shift = 2 pi delay / T; the tips' vertical drop for the kymograph;
 *  - each restrictor's largest Reynolds number over the cycle;
 *  - warnings (engine/check.h): the model's own, then the run's checks: a
 *    restrictor beyond its law's Reynolds range (flow-regime), volumes far
 *    outside a curve table (volume-far) or outside it at all
 *    (curve-extrapolated), no periodic convergence, ambiguous crossings,
 *    a mass-balance mismatch, the analysis's limits.
 */
#ifndef MORPHO_ANALYSIS_H
#define MORPHO_ANALYSIS_H

#include "analysis/carpet.h"
#include "base/error.h"
#include "engine/data.h"
#include "engine/model.h"

/** Per-actuator metrics. */
typedef struct mo_act_metrics {
  double v_min, v_max;         /**< volume range, m^3 */
  double p_min, p_max;         /**< pressure range, Pa */
  double kappa_min, kappa_max; /**< curvature range, 1/m */
  double stroke;               /**< curvature stroke, 1/m */
  double stroke_volume;        /**< volume stroke, m^3 */
  int outside;                 /**< samples outside the curve table */
  double outside_v;            /**< the farthest such volume, m^3 */
  double drop_max;             /**< largest tip drop as a single arc, m */
  double t_rise, t_fall;       /**< mid-stroke crossing times, s (NaN if none) */
  int n_rise, n_fall;          /**< how many such crossings the cycle has */
  int nsnap;                   /**< snaps in the cycle */
} mo_act_metrics;

/** All metrics of a run. */
typedef struct mo_metrics {
  int nact;
  mo_act_metrics *act;          /**< per actuator */
  int has_cilium;
  double area_signed;           /**< m^2 */
  double area;                  /**< |area_signed|, m^2 */
  double flow_speed;            /**< 0.5 A / (T h), m/s */
  double area_error;            /**< analysis error estimate of the area (analysis/stream.h), relative */
  int refinements;              /**< times the state-change sampling was refined for analysis_tol */
  double sample_dv;             /**< the state-change resolution finally used */
  int has_array;
  double delay_inflation;       /**< mean neighbour delay on inflation, s */
  double delay_deflation;       /**< ... on deflation, s */
  double speed_inflation;       /**< spacing / delay, m/s (NaN if delay 0) */
  double speed_deflation;
  double phase_inflation;       /**< 2 pi delay / T, rad */
  double phase_deflation;
  int nedge;
  double *re_max;               /**< largest Reynolds number per active edge */
  double mass_balance_error;    /**< |supplied - stored| / scale (NaN if not tracked) */
  long nsamples;                /**< samples of the recorded cycle */
  int has_carpet;
  mo_carpet_metrics carpet;     /**< the carpet's wave and phase map (analysis/carpet.h) */
  mo_warnings warn;             /**< warnings (engine/check.h): the model's and the run's */
} mo_metrics;

/** Compute the metrics of the run in d (after mo_simulate). */
int mo_metrics_compute(const mo_model *m, mo_data *d, mo_metrics **out, mo_error *err);

/**
 * The same, and (rows nonzero) the timeseries and kymograph rows, which
 * report/series.h then takes.  A streamed cycle is replayed once (twice if
 * its first pass was not taken while it was integrated).
 */
int mo_metrics_compute_rows(const mo_model *m, mo_data *d, int rows, mo_metrics **out, mo_error *err);

/** A part of the model (run/parts.h): the model's indices of its actuators,
 * active restrictors, sources and carpet cilia.  Value j of a part's sample
 * of volumes is actuator act[j]'s, pressure s source src[s]'s. */
typedef struct mo_part_view {
  int nact, nedge, nsrc, ncil;
  const int *act, *edge, *src, *cil;
} mo_part_view;

/**
 * A part and its twins (run/parts.h: parts alike but for their ids, whose
 * runs would be the same bit for bit): the analysis takes the samples of
 * the first, view[0], and after its run mo_metrics_group_end copies what
 * they left (each actuator's, restrictor's and carpet cilium's state of the
 * pass, and its output samples) to the twins' own, view[1 .. n).  n >= 1.
 */
typedef struct mo_part_group {
  int n;
  const mo_part_view *const *view;
} mo_part_group;

/** How a run made part by part takes part p's recorded cycle again: its samples, in time order, into the sink
 *  mo_metrics_group_sink(d, group) gives, then mo_metrics_group_end (p a part integrated; its twins take
 *  the copy). */
typedef int (*mo_part_replay_fn)(void *ctx, int p, mo_error *err);

/**
 * Begin the first pass of a run made part by part (run/parts.h), taken
 * while each part records its cycle, its samples through
 * mo_metrics_group_sink(d, group), then mo_metrics_group_end(d, group) for
 * its twins (d: the whole model's data; the group must outlive the pass).
 */
int mo_metrics_parts_begin(const mo_model *m, mo_data *d, mo_error *err);
mo_sink mo_metrics_group_sink(mo_data *d, const mo_part_group *g);
void mo_metrics_group_end(mo_data *d, const mo_part_group *g);

/**
 * The metrics and rows of that run: d is the whole model's data, into
 * which the parts' runs were merged (stats, snaps); the first pass is
 * closed, and the second takes every part's samples through replay(ctx,
 * p), with room for nout output samples (analysis/stream.h, "Parts").
 */
int mo_metrics_compute_parts(const mo_model *m, mo_data *d, int nparts, long nout, mo_part_replay_fn replay, void *ctx,
                             mo_metrics **out, mo_error *err);

/**
 * Start the first analysis pass of a run while it records its cycle (a
 * streamed one, or a kept one whose pass goes to the analysis thread):
 * *sink then takes the samples while mo_sim_run integrates the cycle;
 * mo_metrics_end_live closes the pass (a no-op if none is open).
 */
int mo_metrics_begin_live(const mo_model *m, mo_data *d, mo_sink *sink, mo_error *err);
void mo_metrics_end_live(mo_data *d);

/** The spline accelerators a thread evaluates the curves with: one per
 * actuator for pressure (p) and one for curvature (k).  The data's own serve
 * its integrator; an analysis on a thread of its own has its own. */
typedef struct mo_accels {
  gsl_interp_accel *p, *k;
} mo_accels;

/** The data's accelerators. */
static inline mo_accels mo_data_accels(mo_data *d) {
  mo_accels ac = {d->acc_p, d->acc_k};
  return ac;
}

/** Curvature of actuator a in a sample of volumes v, 1/m. */
double mo_sample_kappa(const mo_model *m, mo_accels ac, const double *v, int a);

/** Flow through active edge e in a sample (volumes v, source pressures ps), m^3/s. */
double mo_sample_flow(const mo_model *m, mo_accels ac, const double *v, const double *ps, int e);

/** Tip of the cilium in a sample (kbuf: one double per segment of scratch), m. */
void mo_sample_tip(const mo_model *m, mo_accels ac, const double *v, double *kbuf, double *x, double *y);

/** Free metrics; NULL is a no-op. */
void mo_metrics_free(mo_metrics *mt);

/** Curvature of actuator a at trace sample i. */
double mo_trace_kappa(const mo_model *m, mo_data *d, int i, int a);

/** Tip position of the cilium at trace sample i (kbuf: nseg doubles of scratch). */
void mo_trace_tip(const mo_model *m, mo_data *d, int i, double *kbuf, double *x, double *y);

/**
 * Volumetric flow through active edge e at trace sample i, m^3/s, from the
 * sample's node pressures (the flow law at the scene's density).
 */
double mo_trace_flow(const mo_model *m, mo_data *d, int i, int e);

/** Wrap a delay into (-T/2, T/2]. */
double mo_wrap_delay(double delay, double T);

#endif
