/*
 * engine/growth.h: how far the recorded cycle's growing modes amplify an
 * error, from the Jacobian along the steps.
 *
 * Levels 1 and 2: J = df/dy = -L D, where L is the network's linearised
 * conductance matrix (a weighted graph Laplacian plus each source link's
 * conductance on its diagonal: symmetric, positive definite when every
 * actuator reaches a source) and D = diag(dp_i/dv_i), the slopes of the
 * dynamic actuators' PV curves.  J is similar to the symmetric
 * -L^(1/2) D L^(1/2), so its eigenvalues are real, and by Sylvester's law
 * of inertia it has as many positive ones as D has negative slopes: a mode
 * grows only while some actuator sits on a falling part of its curve
 * (between its peak and its valley).
 *
 * Along the recorded cycle's steps (t_k -> t_k+1, state y_k+1), the
 * largest eigenvalue lambda_+ of J at the step's end gives the growth
 *     E = sum over a stretch of consecutive growing steps of lambda_+ h.
 * It bounds the amplification of a perturbation over the stretch from
 * above: with the laminar law (L constant) z = L^(-1/2) dy obeys
 * dz/dt = S z with S = L^(1/2) (-D) L^(1/2) symmetric, so |z| grows at most
 * as exp(integral of lambda_max(S) dt), and lambda_max(S) = lambda_+.  A
 * perturbation at the rounding level of the state (unit roundoff 1.1e-16
 * of the stroke) reaches the stroke after ln(1 / 1.1e-16) = 36.7
 * e-foldings, so a resolved snap grows by less than that before it leaves
 * the falling part.  A stretch whose bound exceeds it has either stayed
 * near a state the system would have left (an implicit method whose steps
 * are far longer than 1 / lambda_+ damps the growing mode, and, on two
 * actuators joined by a wide tube, carries both over their peak together
 * although one must snap first), or met a growing direction that turned
 * before it could grow, where the bound is loose.  Its metrics are
 * doubtful (the check "unstable-growth" and its limit
 * MO_GROWTH_EFOLDS_MAX, engine/check.h).  Measured: no right run exceeds
 * it (below, and engine/check.h); a per-actuator variant on neighbourhoods,
 * tried for larger networks, read 361 on problems/tree-1023.json at rtol
 * 1e-7, 1e-8 and 1e-9 alike, a loose bound, and was not kept.
 *
 * Computed for implicit methods only (engine/steppers/method.h): an
 * explicit method's steps stay within its stability limit, h lambda_+ of a
 * few at most, so it amplifies a growing mode rather than damping it.  And
 * for up to MO_GROWTH_MAX_N states at levels 1 and 2 (a dense eigenvalue
 * solve on a falling part, none elsewhere).
 */
#ifndef MORPHO_ENGINE_GROWTH_H
#define MORPHO_ENGINE_GROWTH_H

#include <stdint.h>

#include "base/error.h"
#include "engine/model.h"

struct mo_data;

/** Largest ODE size for which the growth is computed (a dense eigenvalue solve, O(n^3); one bit per state in a word). */
#define MO_GROWTH_MAX_N 32

/**
 * When lambda_+ is solved for again within a stretch: at every change of
 * the falling set, once the kept value has grown the stretch by
 * MO_GROWTH_SOLVE_EFOLDS since its solve, and once a curve slope dp/dv or a
 * restrictor's dq/dp (the entries of D and L) has moved by more than
 * MO_GROWTH_SLOPE_CHANGE of itself; in between the kept value stands.  So
 * the solves follow the changes of J rather than the steps, and a step
 * longer than the growth's time scale (where an implicit method damps the
 * mode) gets a solve of its own.  Measured against a solve at every
 * growing step (efolds of the largest stretch and solves, every step ->
 * this rule): the stiff chain (cvode-bdf) 9.38 with 909 -> 9.23 with 301;
 * the Fig. 4 array with a 10 mm tube t2 by ida at rtol 1e-9 13.95 with
 * 1756 -> 13.64 with 367, gsl-bsimp 14.78 with 3013 -> 14.74 with 286,
 * gsl-msbdf 13.86 with 33083 -> 13.49 with 453, and by ida at rtol 1e-7
 * (the run that carries a1 and a2 over their peak together) 1.44e7 with
 * 519 -> the same with 247.  The efolds move by at most 2.7 %.
 */
#define MO_GROWTH_SOLVE_EFOLDS 0.5
#define MO_GROWTH_SLOPE_CHANGE 0.1

/** The growth of one recorded cycle, and the scratch that measures it. */
typedef struct mo_growth {
  int n;               /**< ODE size (0: not computed) */
  double *J;           /**< n x n Jacobian, row-major */
  int nedge;           /**< restrictors */
  double *f;           /**< n: the right-hand side at the step's end */
  double *slopes;      /**< n + 2 nedge: dp/dv and dq/dp at both ends of each restrictor, at the last solve */
  void *eval, *ws;     /**< gsl_vector_complex, gsl_eigen_nonsymm_workspace */
  int computed;        /**< this cycle's growth was computed (levels 1-2, n <= MO_GROWTH_MAX_N) */
  int solves;          /**< eigenvalue solves (when due, MO_GROWTH_SOLVE_EFOLDS) */
  int eig_failures;    /**< of them, those that failed (not counted in the growth) */
  double run;          /**< the current stretch's e-foldings */
  double run_from;     /**< and its start, s */
  double efolds;       /**< the largest stretch's e-foldings */
  double from, to;     /**< its start and end in the cycle, s */
  double rate_max;     /**< largest lambda_+ met, 1/s */
  double lambda;       /**< the last lambda_+ solved for, 1/s */
  double t_solved;     /**< and when, s */
  uint32_t falling;    /**< the actuators on a falling part at the last step, one bit per state */
} mo_growth;

#define MO_GROWTH_STR_(x) #x
#define MO_GROWTH_STR(x) MO_GROWTH_STR_(x)

/** Why the growth is not computed for a model (NULL: it is: levels 1-2, 1 to MO_GROWTH_MAX_N states, an implicit method). */
const char *mo_growth_why_not(const mo_model *m);

/** Scratch for an ODE of n states and nedge restrictors (nothing for n > MO_GROWTH_MAX_N or n == 0); MO_ENOMEM. */
int mo_growth_make(mo_growth *g, int n, int nedge, mo_error *err);

/** Free the scratch (the struct itself is the caller's). */
void mo_growth_free(mo_growth *g);

/** A recorded cycle begins: the results start afresh; computed if the model allows it. */
void mo_growth_begin(mo_growth *g, const mo_model *m);

/**
 * The step t_prev -> t (s) of the recorded cycle that started at t0, ending
 * at state y: its growth.  Evaluates the right-hand side at (t, y) on d
 * (between steps, where no integrator reads d's scratch).
 */
void mo_growth_step(mo_growth *g, const mo_model *m, struct mo_data *d, double t0, double t_prev, double t, const double *y);

#endif
