/*
 * design/design.h: design variables of the "optimize" and "sweep" blocks.
 *
 * A variable names any numeric field of the scene by its path, e.g.
 *   {"path": "restrictors[1].diameter", "min": 5e-5, "max": 1e-3, "scale": "log"}
 * and may tie further paths to the same value ("tie": [...]).  A
 * categorical variable lists its values instead of bounds:
 *   {"path": "actuators[0].type", "values": ["M", "NM-low", "NM-high"]}
 * and the search enumerates every combination of the categorical values.
 * In a sweep a continuous variable also has "n" (grid points).
 * A conductance variable searches a laminar restrictor's hydraulic
 * conductance G = pi d^4 / (128 mu L) (m^3 / (Pa s), mu the scene's
 * viscosity) instead of its bore d and length L, the only combination the
 * Hagen-Poiseuille law sees:
 *   {"conductance": "restrictors[1]", "min": 1e-13, "max": 1e-9, "keep": "length"}
 * "keep": "length" holds L at the scene's value, d = (128 mu L G / pi)^(1/4);
 * "keep": "diameter" holds d, L = pi d^4 / (128 mu G); "aspect_ratio": r
 * ties L = r d, d = (128 mu r G / pi)^(1/3).  Both paths are written, so a
 * design (best-scene.json) has a physical bore and length.  Scale: log
 * unless given.  The restrictor's law must be laminar (Darcy and regime
 * laws depend on d and L separately: give them separate variables).  Continuous
 * variables are searched in a scaled coordinate u in [0, 1]:
 *   linear: x = min + u (max - min),  log: x = min (max / min)^u.
 * A fixed period couples a trapezoid's phases:
 *   "period": {"value": 18, "source": "supply"}
 * sets rest = T - rise - hold - fall, and when rise + hold + fall exceeds T
 * scales the three down to sum T (rest = 0), so every point of the box is a
 * valid waveform with period T.
 */
#ifndef MORPHO_DESIGN_H
#define MORPHO_DESIGN_H

#include <jansson.h>

#include "base/jsonloc.h"
#include "load/spec.h"
#include "base/error.h"

/** One design variable. */
typedef struct mo_var {
  char *name;          /**< label (the "name" key, else the first path) */
  char *where;         /**< its JSON path in the block, for messages */
  int npath;           /**< paths set to the value (the path and its ties) */
  char **paths;
  int categorical;     /**< 1: values; 0: continuous bounds */
  double lo, hi;       /**< bounds (continuous) */
  int log;             /**< log scale */
  int n;               /**< grid points (sweeps) */
  int nval;            /**< categorical values */
  json_t **val;        /**< owned references */
  double baseline;     /**< the scene's own value (continuous, NaN if absent) */
  int conductance;     /**< a laminar conductance: paths[0] the diameter, paths[1] the length */
  int keep;            /**< mo_cond_keep */
  double kept;         /**< the kept length or diameter (m), or the aspect ratio */
  double mu;           /**< viscosity, Pa s */
} mo_var;

/* X(id, key, what stays fixed) */
#define MO_COND_KEEP_LIST(X)                    \
  X(LENGTH, "length", "the length")             \
  X(DIAMETER, "diameter", "the bore")           \
  X(ASPECT, "aspect_ratio", "length / bore")

typedef enum mo_cond_keep {
#define MO_COND_KEEP_ENUM(id, key, what) MO_COND_KEEP_##id,
  MO_COND_KEEP_LIST(MO_COND_KEEP_ENUM)
#undef MO_COND_KEEP_ENUM
} mo_cond_keep;

/** Bore and length (m) of conductance G of a conductance variable. */
void mo_var_geometry(const mo_var *v, double G, double *d, double *L);

/** A design space. */
typedef struct mo_design {
  int nvar;
  mo_var *var;
  int ncont, ncat;     /**< continuous and categorical counts */
  int *cont, *cat;     /**< indices into var */
  int ncomb;           /**< product of the categorical value counts (1 if none) */
  int period_on;       /**< fixed-period coupling */
  double period;       /**< T, s */
  char *period_src;    /**< path of the coupled waveform, e.g. "sources[0].waveform" */
} mo_design;

/**
 * Parse the array vars (at JSON path `where` in file, positions from L)
 * against the scene tree; sweep = 1 requires "n" for continuous variables.
 * Paths must name numeric fields (or, for categorical variables, any field)
 * of the scene: each is checked by applying a value and loading the scene
 * (every categorical combination, up to 10^4 of them), which also loads
 * every curve a design needs into cache.
 * Errors: MO_ESCENE with `file:line:col: path: what is wrong, expected ...`.
 */
int mo_design_parse(const json_t *vars, const json_t *period, const char *where, const char *file,
                    const mo_jsonloc *L, json_t *scene, int sweep, mo_curve_cache *cache,
                    mo_design *out, mo_error *err);

/** Free a design's contents (safe on a zeroed design). */
void mo_design_free(mo_design *d);

/** Physical value of continuous variable v at scaled u in [0, 1]. */
double mo_var_unscale(const mo_var *v, double u);

/** Scaled coordinate of a physical value. */
double mo_var_scale(const mo_var *v, double x);

/** Categorical value indices (ncat of them) of combination comb. */
void mo_design_combination(const mo_design *d, int comb, int *idx);

/**
 * Write a design into a scene tree: x holds the ncont physical values,
 * idx the ncat categorical choices (may be NULL when ncat = 0).  Applies
 * the period coupling last.  Returns 0, or -1 with a reason in why.
 */
int mo_design_apply(const mo_design *d, json_t *scene, const double *x, const int *idx, char *why,
                    size_t whylen);

/** Text of a categorical value (string, or number formatted). */
void mo_value_text(const json_t *v, char *buf, size_t len);

#endif
