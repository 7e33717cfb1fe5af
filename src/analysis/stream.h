/*
 * analysis/stream.h: the metrics of the recorded cycle from its samples,
 * taken in time order, in two passes.
 *
 * Pass 1 finds, per actuator, the volume, pressure and curvature ranges
 * (and where the curvature is first at its extremes), the samples outside
 * its curve table, each restrictor's largest Reynolds number and the
 * cilium's tip-path area (shoelace, relative to the first vertex).  Pass 2
 * knows each stroke's middle and finds the mid-stroke crossings (first
 * rise at or after the curvature minimum, first fall at or after the
 * maximum, circularly; linear interpolation between samples), and fills
 * the timeseries and kymograph rows (analysis/record.h).
 *
 * The samples come either from the kept trace (engine/data.h, both passes
 * read it) or from the integration itself: pass 1 while the cycle is
 * integrated, pass 2 while it is replayed from its saved start (which
 * repeats it exactly: both start the integrator afresh at the same state).
 * Memory is then O(N) plus the output tables, whatever the steps.
 *
 * Carpet cilia.  Each cilium's tip path gets a vertex at every event
 * sample (snap, root, the cycle's first and last) and otherwise only when
 * its tip may have moved more than MO_CARPET_VERTEX_DX of the cilium's
 * length since its last vertex, by the bound
 *     |dtip| <= (Lb^2 / 2 + Lb (gap + Lt)) |dkb| + (Lt^2 / 2) |dkt|
 * (an arc's end moves at most L^2/2 per unit curvature change, and bending
 * the base turns the rest of the cilium about its end).  Chords of length s
 * on a curved path cost area in proportion to s^2: measured on a 4 x 16
 * carpet of 40 mm segments, 1.3e-7 of a swept area at DX 1e-5, 2e-6 at
 * 1e-4 and 1.9e-4 at 1e-3 (streamed and kept samples differ by 1.5e-7),
 * where the trigonometry of every sample's tip was a fifth of the run.
 *
 * Resolution.  An actuator's sample is analysed only when its volume has
 * moved more than delta = stream_dv x (its curve's volume range) since the
 * last sample analysed for it (its first and the closing sample always
 * are).  Skipped samples lie within delta of an analysed one, so ranges are
 * exact to delta |dkappa/dv|.  A crossing found between two analysed
 * samples is interpolated on the sample interval that holds it (pass 2
 * keeps each actuator's latest sample, analysed or not), so it is exact
 * when the skipped samples repeat the analysed value and otherwise within
 * the time the actuator takes to move delta.  A kept trace uses delta = 0 (only repeats are skipped,
 * which changes nothing); a streamed cycle uses the periodic tolerance,
 * below which the cycle itself is not determined.
 *
 * Parts.  A network whose parts share no restrictor (run/parts.h) may be
 * integrated part by part, each by a model of its own.  Every quantity the
 * passes accumulate belongs to one actuator, one restrictor or one carpet
 * cilium, and each of those to one part, so a pass may take the parts'
 * samples one part after another (each in its own time order): a part's
 * sample touches only its own accumulators.  The output rows need every
 * actuator at one time, so pass 2 keeps each output sample's state
 * (MO_PARTS_MAX_OUT_CELLS values at most) and makes the rows when every part
 * has filled it in.
 */
#ifndef MORPHO_ANALYSIS_STREAM_H
#define MORPHO_ANALYSIS_STREAM_H

#include "analysis/analysis.h"
#include "analysis/carpet.h"
#include "analysis/record.h"
#include "base/error.h"
#include "engine/data.h"
#include "engine/model.h"

/** A carpet cilium's tip-path vertex spacing, as a fraction of its length (see above). */
#define MO_CARPET_VERTEX_DX 1e-4

/** Most values (output samples x actuators) the output rows of parts keep, as MO_KYMO_MAX_CELLS. */
#define MO_PARTS_MAX_OUT_CELLS (1L << 22)

/** Per-actuator state of the two passes. */
typedef struct mo_act_acc {
  double v_last, p_last, k_last, t_last; /**< the last analysed sample */
  double v_prev, t_prev;                 /**< pass 2: the latest sample, analysed or not */
  double k_first, t_first;               /**< pass 2: the first analysed sample (the crossing across the wrap) */
  long ord;                              /**< samples analysed so far in this pass */
  long ord_kmin, ord_kmax;               /**< pass 1: first sample at the curvature extremes */
  double rise_at, rise_before;           /**< pass 2: first rise at/after the minimum, and before it */
  double fall_at, fall_before;           /**< the same for falls after the maximum */
} mo_act_acc;

/** The analyser of one data (per thread). */
struct mo_analyzer {
  const mo_model *m;     /**< model of the current passes */
  int nact, nseg, ncil0; /**< shape its buffers have (actuators, cilium segments, carpet cilia) */
  int nedge;             /**< and restrictors with a computed flow */
  long serial;           /**< run (d->run_serial) whose pass 1 it holds; 0: none */
  int pass;              /**< 1 or 2 while taking samples */
  double dv;             /**< the pass's resolution fraction */
  int failed;            /**< restarting the pass for a later recorded cycle ran out of memory */
  mo_metrics *mt;        /**< metrics being filled (handed out by mo_analyzer_take) */
  mo_act_acc *acc;       /**< per actuator */
  double *delta;         /**< per actuator resolution, m^3 */
  unsigned char *moved;  /**< analysed at the current sample */
  mo_accels ac;          /**< its spline accelerators, not the integrator's (one block: ac.k = ac.p + nact) */
  double *dp_lo, *dp_hi; /**< pass 1: each restrictor's least and greatest pressure drop, Pa (its flow and its
                              Reynolds number grow with |dp|, so the largest Reynolds number is at one of them) */
  double *kbuf;          /**< scratch: one curvature per cilium segment */
  mo_tip_acc tip;        /**< the cilium's tip path */
  mo_tip_acc tip_half;   /**< the same over every event vertex and every other plain one (error estimate) */
  long tip_plain;        /**< plain (not event) vertices so far */
  int ncil;              /**< carpet cilia */
  mo_tip_acc *ctip;      /**< each carpet cilium's tip path */
  double *ck;            /**< each carpet cilium's base and tip curvature at its path's last vertex (2 per cilium; NAN: none yet) */
  double cw[2];          /**< tip displacement per unit curvature change of the base and of the tip segment, m^2 */
  double cvertex;        /**< a carpet cilium's next vertex: when its tip may have moved this far, m */
  long out_rows;         /**< output samples seen in pass 2 */
  unsigned flags;        /**< flags of the sample being taken */
  int want_rows;         /**< fill the timeseries rows */
  mo_rows rows;          /**< timeseries rows (analysis/record.h) */
  long rows_serial;      /**< run the rows belong to (0: none) */
  mo_rows kymo;          /**< kymograph rows */
  int kymo_stride;       /**< every how many output samples a kymograph row is taken (mo_kymo_stride) */
  int kymo_from;         /**< the timeseries column its drops are copied from, or -1: evaluated (mo_record_array_column) */
  size_t bytes;          /**< what it holds */
  /* parts (see above) */
  const mo_part_view *part; /**< the part whose samples the pass takes (NULL: the whole model's) */
  double *part_v, *part_ps; /**< the whole model's sample that a part's values are scattered into */
  double *out_t, *out_v, *out_ps; /**< pass 2: each output sample's time, volumes and source pressures */
  long out_cap, out_n;      /**< output samples they hold room for, and have (the first part's count) */
  long part_out;            /**< output samples of the current part so far */
  int part_began;           /**< times the current part's recorded cycle began (its replay: once) */
  long part_samples;        /**< samples of the current part taken in this pass (a restart takes them back) */
  int part_mismatch;        /**< a part's output samples did not fall at the first part's times */
};

/** The data's analyser, made or resized for m (d->analyzer). */
int mo_analyzer_get(const mo_model *m, mo_data *d, mo_analyzer **out, mo_error *err);

/** Begin a pass (1 or 2) at resolution fraction dv (0: every distinct sample). */
int mo_analyzer_begin(mo_analyzer *an, mo_data *d, int pass, double dv, mo_error *err);

/** The sink that feeds the analyser's current pass (engine/data.h). */
mo_sink mo_analyzer_sink(mo_analyzer *an);

/** Feed one sample to the current pass. */
void mo_analyzer_sample(mo_analyzer *an, double t, unsigned flags, const double *v, const double *ps);

/** End the current pass (pass 1: strokes, drops, area; pass 2: crossings). */
void mo_analyzer_end(mo_analyzer *an, mo_data *d);

/**
 * Take parts' samples in the current pass (begun): room, in pass 2, for
 * nout output samples of the whole model; MO_ENOMEM, or MO_EINTERNAL
 * beyond MO_PARTS_MAX_OUT_CELLS (which run/parts.h's rule keeps to).
 */
int mo_analyzer_parts_begin(mo_analyzer *an, long nout, mo_error *err);

/** The sink that feeds the current pass with part p's samples (p must outlive the pass). */
mo_sink mo_analyzer_part_sink(mo_analyzer *an, const mo_part_view *p);

/**
 * What part from's samples left in the current pass, copied to the elements
 * of part to, its twin (analysis.h, mo_part_group): its actuators',
 * restrictors' and carpet cilia's accumulators and metrics, one by one in
 * order, their output samples (pass 2), and its count of samples.  After
 * from's samples; to's are then as if it had taken the same samples.
 */
void mo_analyzer_copy_part(mo_analyzer *an, const mo_part_view *from, const mo_part_view *to);

/**
 * After every part's samples of pass 2: the output rows (and kymograph rows)
 * from the states they left, the sources that no part holds evaluated at
 * each sample's time.  MO_EINTERNAL if the parts' output samples differ.
 */
int mo_analyzer_parts_outputs(mo_analyzer *an, mo_error *err);

/** Hand the filled metrics to the caller (the analyser forgets them). */
mo_metrics *mo_analyzer_take(mo_analyzer *an);

#endif
