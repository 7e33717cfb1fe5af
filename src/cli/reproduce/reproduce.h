/*
 * cli/reproduce/reproduce.h: the `morpho reproduce` command and its shared state.
 *
 * Each part of the reproduction (curves, Figure 3, Figure 4, and the
 * optimiser's and numerics lab's studies) writes its files into
 * results/ and records the numbers the reports need in mo_repro.
 */
#ifndef MORPHO_REPRODUCE_H
#define MORPHO_REPRODUCE_H

#include <stdarg.h>

#include "run/run.h"
#include "load/spec.h"
#include "base/error.h"
#include "base/strbuf.h"
#include "morpho/hooks.h"

/** Sections the parts may add to REPRODUCTION.md (S5, the carpet). */
#define MO_REPRO_EXTRA_MAX 4

/** State shared by the parts of one reproduction. */
typedef struct mo_repro {
  const char *problems;    /**< scenes and curves folder */
  const char *results;     /**< output folder */
  int plots;               /**< render figures */
  mo_hooks hooks;          /**< the console (progress notes unless --quiet) */
  mo_curve_cache *cache;   /**< curves shared by all runs */
  double area[4];          /**< swept areas of configurations 1-4, m^2 */
  double area_traced[4];   /**< the same with snaps traced through their volumes */
  int cycles[5];           /**< cycles to periodic steady state (configs 1-4, array) */
  double speed_inf, speed_def, phase_inf, phase_def; /**< array metrics (SI) */
  int narray;              /**< actuators in the array */
  double stroke[16];       /**< their curvature strokes, 1/m */
  int nsnapping;           /**< array actuators that snap on inflation */
  double nm_peak, nm_valley;               /**< peak and valley of the array's curve, Pa */
  double p_top;                            /**< the array's top pressure plateau, Pa */
  double slope_after_inf, slope_after_def; /**< dp/dv after the inflation / deflation snap, Pa/m^3 */
  int s5_n;                /**< bores in the S5 sweep */
  double s5_best_pct[2];   /**< best % of configuration 1: NM-low pair, M pair */
  double s5_best_bore[2];  /**< at these bores, m */
  double s5_best_area;     /**< best S5 area of either pair, m^2 */
  int s5_nm_above;         /**< bores where NM-low sweeps more than M */
  double s5_wide_nm, s5_wide_m; /**< mean % for bores >= 0.5 mm */
  double s5_2d_best, s5_2d_bore, s5_2d_length; /**< best of the bore x length map */
  int s5_fine_n;           /**< fine scan points */
  double s5_fine_step;     /**< their relative spacing */
  double s5_fine_tol;      /**< largest relative difference between rtol 1e-6 and 1e-9 */
  double s5_jump, s5_jump_bore; /**< largest neighbour step (% points) and where, m */
  int nextra;              /**< extra sections for REPRODUCTION.md */
  mo_strbuf extra[MO_REPRO_EXTRA_MAX];
} mo_repro;

/** A progress note (MO_LOG_INFO to the console hooks). */
void mo_repro_note(mo_repro *R, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/** Render a figure into results/NAME (skipped with a notice without gnuplot). */
int mo_repro_plot(mo_repro *R, const char *name, int w, int h, const char *script, mo_error *err);

/**
 * Run problems/SCENE.json with overrides; with write, its files go to
 * results/SCENE/.  The caller frees run (also on failure).
 */
int mo_repro_run_scene(mo_repro *R, const char *scene, const mo_run_opts *o, int write, mo_run *run,
                       mo_error *err);

/** The same with one scene field set first (mo_scene_set: field, a JSON value), e.g.
 * "simulate.record" to "\"sources\"". */
int mo_repro_run_scene_set(mo_repro *R, const char *scene, const char *field, const char *value, const mo_run_opts *o,
                           int write, mo_run *run, mo_error *err);

#endif
