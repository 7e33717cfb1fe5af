/*
 * analysis/carpet.h: the metachronal wave of a carpet of cilia.
 *
 * A carpet (engine/model.h, mo_model_carpet) is a rows x cols grid of
 * two-segment cilia.  Per cilium: the swept area of its tip path (shoelace,
 * m^2, from the streamed samples as for the scene's cilium) and the phase of
 * its base, 2 pi ((t_rise - t_rise of cilium (0, 0)) / T mod 1) in
 * [0, 2 pi), t_rise the base's mid-stroke rise (analysis/analysis.h).
 * The wave along the rows: the mean delay between neighbouring cilia of a
 * row (c to c + 1, wrapped into (-T/2, T/2]), its phase 2 pi delay / T and
 * speed spacing / delay; across the rows the same for r to r + 1.  Cilia
 * whose base has no stroke are left out of the means (their phase is NaN).
 */
#ifndef MORPHO_ANALYSIS_CARPET_H
#define MORPHO_ANALYSIS_CARPET_H

#include "engine/model.h"

/** What the analysis reports of a carpet (mo_metrics.carpet). */
typedef struct mo_carpet_metrics {
  int rows, cols;        /**< 0 without a carpet */
  double *area;          /**< swept area of each cilium's tip, m^2 (row-major) */
  double *phase;         /**< phase of each cilium's base, rad (NaN without a stroke) */
  double *t_rise;        /**< mid-stroke rise of each base, s */
  double row_delay;      /**< mean neighbour delay along the rows, s */
  double row_phase;      /**< 2 pi row_delay / T, rad */
  double row_speed;      /**< spacing / row_delay, m/s */
  double across_delay;   /**< mean delay between neighbouring rows, s */
  double area_mean;      /**< mean swept area, m^2 */
  double area_min;       /**< smallest swept area, m^2 */
  int nflat;             /**< cilia whose base has no stroke */
} mo_carpet_metrics;

/** Shoelace state of one cilium's tip path (streamed, analysis/stream.h). */
typedef struct mo_tip_acc {
  long n;                     /**< vertices so far */
  double x0, y0, xp, yp, sum; /**< first and previous vertex, sum relative to the first */
} mo_tip_acc;

/** Start a tip path. */
void mo_tip_reset(mo_tip_acc *t);

/** Add a vertex (x, y) to a tip path. */
void mo_tip_add(mo_tip_acc *t, double x, double y);

/** Signed area of a closed tip path (0 with fewer than 3 vertices), m^2. */
double mo_tip_area(const mo_tip_acc *t);

/** Make the carpet's arrays (NULL-safe free below); 0 or MO_ENOMEM. */
int mo_carpet_metrics_make(const mo_model *m, mo_carpet_metrics *c);

/** Free the arrays. */
void mo_carpet_metrics_free(mo_carpet_metrics *c);

/**
 * Fill the phases and the wave from the bases' rise times (c->t_rise, set
 * by the caller; NaN without a stroke) and the areas from the tip paths.
 */
void mo_carpet_finish(const mo_model *m, const mo_tip_acc *tips, mo_carpet_metrics *c);

#endif
