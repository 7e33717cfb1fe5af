/*
 * design/algorithm.h: the registry of NLopt algorithms morpho offers.
 *
 * One list gives each algorithm its NLopt id and what the optimiser needs
 * to know: local (started from a point, with an initial step) or global
 * (over the whole box), whether it takes inequality constraints itself
 * (the others but GN_MLSL_LDS run inside NLopt's augmented Lagrangian,
 * AUGLAG, when there are constraints; GN_MLSL_LDS is refused with them) and
 * the fewest continuous variables it works with.  The block's validation,
 * the command line and the help texts use this list.
 * GN_MLSL_LDS runs a local algorithm (local_algorithm) from its points.
 */
#ifndef MORPHO_DESIGN_ALGORITHM_H
#define MORPHO_DESIGN_ALGORITHM_H

#include <stddef.h>

#include <nlopt.h>

/* X(name, NLopt id, global, takes constraints, fewest variables) */
#define MO_ALGORITHM_LIST(X)                          \
  X(LN_BOBYQA, NLOPT_LN_BOBYQA, 0, 0, 2)              \
  X(LN_SBPLX, NLOPT_LN_SBPLX, 0, 0, 1)                \
  X(LN_NELDERMEAD, NLOPT_LN_NELDERMEAD, 0, 0, 1)      \
  X(LN_COBYLA, NLOPT_LN_COBYLA, 0, 1, 1)              \
  X(GN_DIRECT_L, NLOPT_GN_DIRECT_L, 1, 0, 1)          \
  X(GN_CRS2_LM, NLOPT_GN_CRS2_LM, 1, 0, 1)            \
  X(GN_ISRES, NLOPT_GN_ISRES, 1, 1, 1)                \
  X(GN_MLSL_LDS, NLOPT_GN_MLSL_LDS, 1, 0, 1)

/** Algorithm identifiers (indices into the list, not NLopt's ids). */
typedef enum mo_algorithm_id {
#define MO_ALGORITHM_ENUM(name, id, global, cons, mindim) MO_ALG_##name,
  MO_ALGORITHM_LIST(MO_ALGORITHM_ENUM)
#undef MO_ALGORITHM_ENUM
  MO_ALGORITHM_COUNT
} mo_algorithm_id;

/** What the optimiser needs to know of an algorithm. */
typedef struct mo_algorithm {
  const char *name;     /**< e.g. "LN_BOBYQA" */
  nlopt_algorithm nlopt;
  int global;           /**< searches the box; no initial point or step */
  int constraints;      /**< takes inequality constraints itself */
  int min_dim;          /**< fewest continuous variables */
} mo_algorithm;

/** The algorithm of a name ("LN_BOBYQA" or "NLOPT_LN_BOBYQA"), or -1. */
int mo_algorithm_parse(const char *name);

/** Its description (id in range). */
const mo_algorithm *mo_algorithm_get(int id);

/** The names, comma-separated (local ones only if local_only). */
const char *mo_algorithm_names(int local_only);

/** The names as a NULL-terminated list (for suggestions and option choices). */
const char *const *mo_algorithm_name_list(void);

/**
 * Whether algorithm id can run a search of ncont continuous variables and
 * ncons constraints: 0 if it can, else -1 with what is wrong and what was
 * expected in why (too few variables for it, e.g. LN_BOBYQA with one;
 * GN_MLSL_LDS with constraints).  The block's check, the command line's
 * --algorithm and mo_optimize's options say the same.
 */
int mo_algorithm_unfit(int id, int ncont, int ncons, char *why, size_t n);

#endif
