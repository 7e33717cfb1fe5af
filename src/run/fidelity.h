/*
 * run/fidelity.h: the model-fidelity ladder and "model": "auto".
 *
 * Levels (each adds one effect to the one below):
 *   0  quasi-static: every restrictor is rigid, every actuator sits at its
 *      source's pressure on its current rising branch (paper Eq. 5);
 *   1  the paper's model: incompressible flow through the scene's laws;
 *   2  regime-aware restrictors: laminar f = 64/Re below Re 2300, Blasius
 *      above 4000, a smooth blend in between (physics/restrictor.h);
 *   3  compressible isothermal gas: the state is the gas mass of each
 *      dynamic actuator, whose gas volume is its unpressurised inner volume
 *      plus dv, with the regime-aware laws at each tube's mean density
 *      (laminar compressible Hagen-Poiseuille flow at low Re).
 * The ladder simulates every level and reports the headline metrics (swept
 * area; phase shifts and stroke ratio of an array; else the strokes), their
 * change from the level below, the cost and each restrictor's largest
 * Reynolds number.  "model": "auto" picks the cheapest level whose headline
 * metrics agree with those of every more detailed level within model_tol
 * (relative; default 1 %).  Comparing with the next level only would be
 * fooled when a level adds nothing for this scene but a later one does
 * (laminar tubes: level 2 = level 1, yet compressibility moves level 3).
 */
#ifndef MORPHO_RUN_FIDELITY_H
#define MORPHO_RUN_FIDELITY_H

#include "base/error.h"
#include "load/spec.h"

/* X(level, name, what it adds to the level below) */
#define MO_FIDELITY_LEVELS(X)                                                          \
  X(0, "quasi-static", "every restrictor rigid")                                       \
  X(1, "incompressible (paper)", "flow through the scene's restrictor laws")          \
  X(2, "regime-aware tubes", "laminar, transitional and turbulent friction by Re")   \
  X(3, "compressible gas", "isothermal air: gas mass as state")

/** Number of fidelity levels. */
#define MO_LEVEL_COUNT 4

/** Name of a level, e.g. "regime-aware tubes". */
const char *mo_fidelity_level_name(int level);

/** Headline metrics kept per level. */
#define MO_FID_METRICS 8

/** One level of the ladder. */
typedef struct mo_level_result {
  int level;                      /**< 0..3 */
  int ok;                         /**< it compiled and simulated */
  char msg[MO_ERROR_MAX];         /**< why not */
  double wall_s;                  /**< simulation wall time, s */
  long steps;                     /**< integrator steps */
  int cycles;                     /**< cycles to periodic steady state */
  int nmetric;
  char metric_name[MO_FID_METRICS][48];
  double metric[MO_FID_METRICS];
  int nedge;                      /**< active restrictors */
  char edge_id[32][64];           /**< their ids (first 32) */
  double re_max[32];              /**< their largest Reynolds numbers */
} mo_level_result;

/** The whole ladder. */
typedef struct mo_fidelity {
  mo_level_result lv[MO_LEVEL_COUNT];
  double tol;       /**< tolerance of the automatic choice */
  int chosen;       /**< the cheapest adequate level */
  char why[512];    /**< the reason, in words */
} mo_fidelity;

/** Relative difference of two levels' headline metrics (max over metrics). */
double mo_fidelity_diff(const mo_level_result *a, const mo_level_result *b);

/**
 * Run levels 0..3 of a spec (its "model" setting ignored) and choose.
 * A level that cannot be built for the scene (e.g. level 0 joining two
 * sources) is reported as not ok and skipped by the choice.
 */
int mo_fidelity_run(const mo_spec *spec, double tol, mo_fidelity *out, mo_error *err);

#endif
