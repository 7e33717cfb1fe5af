/*
 * design/sweep.h: evaluate a scene on a one- or two-dimensional grid.
 *
 * The "sweep" block lists one or two variables (design/design.h); a
 * continuous one has n points from min to max (both included), spaced
 * linearly or logarithmically; a categorical one takes each of its values.
 * Point k of a 2-D grid has indices (k / n2, k % n2): the first variable
 * varies slowest.  Points are evaluated in parallel over worker threads and
 * stored by index.  With "reference": {"scene": FILE, "metric": NAME} the
 * reference scene is simulated once and a column NAME_percent = 100 x
 * value / reference is added (the paper's "% of configuration 1").
 */
#ifndef MORPHO_DESIGN_SWEEP_H
#define MORPHO_DESIGN_SWEEP_H

#include "design/problem.h"
#include "base/error.h"
#include "morpho/search.h"

/** One grid point. */
typedef struct mo_sweep_point {
  int i1, i2;           /**< grid indices (i2 = 0 for a 1-D sweep) */
  double v1, v2;        /**< continuous values (NaN for categorical) */
  int comb;             /**< categorical combination */
  mo_eval eval;         /**< the evaluation */
  double metric[MO_MAX_SWEEP_METRICS]; /**< the block's metrics */
  int ran;              /**< evaluated */
} mo_sweep_point;

/** A finished sweep. */
struct mo_sweep_result {
  int n1, n2;               /**< grid sizes (n2 = 1 for 1-D) */
  int npoint;
  mo_sweep_point *pt;       /**< by index */
  double reference;         /**< reference metric value (NaN if none) */
  double wall_s;            /**< wall time of the grid */
  int threads;
  int interrupted;
};

/** Grid value k of n of a continuous variable (endpoints exact). */
double mo_sweep_value(const mo_var *v, int k, int n);

/* mo_sweep, mo_sweep_result_free, mo_sweep_point_count, mo_sweep_csv and
 * mo_sweep_write: morpho/search.h. */

/**
 * Write sweep.csv and sweep.png (a line per category for 1-D or
 * continuous x categorical grids, a heat map for 2-D continuous ones).
 * title names the plot ("" for none); gnuplot's messages go to hooks.
 */
int mo_sweep_write_files(const mo_problem *P, const mo_sweep_result *R, const char *dir, const char *title,
                         const mo_hooks *hooks, mo_error *err);

#endif
