/*
 * engine/steppers/choose.h: "method": "auto", the integration method chosen
 * from what the compiled model shows before the run.
 *
 * Stiffness.  The Jacobian J = df/dy of the network ODE (engine/system.h)
 * is evaluated at each waveform corner t_k, at the quasi-static state there:
 * every dynamic actuator on its rising branch b at the highest source
 * pressure P(t_k) (clamped into the branch), for every branch b of the
 * curves, so that both the soft and the stiff parts of each curve count.
 * Its dominant eigenvalue |lambda| comes from power iteration on the
 * Jacobian-vector product (no matrix is assembled; an RC network's
 * eigenvalues are real and negative).  An explicit Runge-Kutta method is
 * stable only for h |lambda| <= MO_AUTO_ERK_STABILITY, so it needs at least
 *     n_stab = |lambda|_max T / MO_AUTO_ERK_STABILITY
 * steps per period T.  The rule:
 *   - n_stab <= MO_AUTO_STIFF_STEPS and ndyn <= MO_AUTO_EXPLICIT_MAX_N:
 *     arkode-erk (non-stiff: its steps are set by accuracy, and it needs
 *     neither Jacobian nor linear solve);
 *     unless shooting may be needed: "periodic": "shoot", or "auto" when the
 *     slowest mode |lambda|_min (inverse iteration on the assembled J)
 *     predicts more than MO_AUTO_SLOW_CYCLES cycles of cycling,
 *     ln(1 / periodic_tol) / (|lambda|_min T); dense shooting needs CVODES;
 *   - otherwise (or with "mass_balance", a CVODES quadrature) cvode-bdf with the analytic Jacobian and the linear solver
 *     of "linear_solver": "auto" (dense up to 8 dynamic actuators, the
 *     tree solver for a network without a loop, KLU otherwise).
 * The numbers behind the thresholds are in the #defines below and in
 * results/WORK-PRECISION.md.  The choice is deterministic: it depends on the
 * model only.
 */
#ifndef MORPHO_STEPPERS_CHOOSE_H
#define MORPHO_STEPPERS_CHOOSE_H

#include "base/error.h"
#include "engine/model.h"

/** Stability interval of ARKODE's default explicit 4th-order RK on the negative real axis (|h lambda|). */
#define MO_AUTO_ERK_STABILITY 2.8

/**
 * Largest stability-limited explicit step count per period for which the
 * explicit method is chosen.  Measured (this rule on problems/, see
 * WORK-PRECISION.md): configuration 4 has n_stab = 2.5e3 (|lambda| 396 1/s)
 * and the Fig. 4 array 3.4e2 (53.5 1/s), where arkode-erk at rtol 1e-7 takes
 * about 1.3e3 and 5.6e2 steps per period and is the fastest run at its
 * accuracy; the stiff chain has 6.1e6 (9.5e5 1/s) and chain-64 4.9e5
 * (7.7e4 1/s), where every explicit method runs out of work.  1e4 sits
 * between: 4x above configuration 4, 49x below chain-64.
 */
#define MO_AUTO_STIFF_STEPS 1e4

/** Largest ODE size for the explicit method (larger networks: BDF with a structured solver). */
#define MO_AUTO_EXPLICIT_MAX_N 32

/**
 * Predicted cycles (from the slowest mode) above which "periodic": "auto"
 * may shoot, which needs CVODES: the explicit method is then not chosen.
 * Measured: the Fig. 4 array predicts 3.6 (it cycles 11 times from rest,
 * the transient included), configuration 4 0.02 (3 cycles);
 * tests/data/slow-array.json predicts 139 (cycling takes about 150, and
 * "auto" shoots).  60 sits between.
 */
#define MO_AUTO_SLOW_CYCLES 60

/**
 * The method "auto" runs a scene with after its choice failed with a solver
 * error (engine/fallback.h), on networks of up to MO_AUTO_FALLBACK_MAX_N
 * states; the growth of the fallback's run is measured (engine/growth.h).  Measured on the Fig. 4 array with its tube t2 between
 * a1 and a2 widened to 5, 8, 10, 15, 20 and 30 mm, with the laminar and the
 * regime law (12 scenes), against ida at rtol 1e-10 (inflation delay
 * 1.77946 s on all 12, growth 7.9 to 17.8 e-foldings): cvode-bdf fails on
 * 10 (error-test or corrector failures within the first cycle); gsl-bsimp
 * runs all 12 to the reference's delay within 1e-5 s, growing 8.5 to 19.7;
 * ida converges on 10, but on 8 of them to a state where a1 and a2 cross
 * together (delay 1.17 s or -4.8 s, growth 5.9e6 to 1.2e9, each with the
 * unstable-growth warning).  gsl-bsimp's dense linear algebra keeps it to
 * small networks.
 */
#define MO_AUTO_FALLBACK_METHOD MO_METHOD_GSL_BSIMP
#define MO_AUTO_FALLBACK_MAX_N 32

/**
 * Steps per cycle the fallback may take (the scene's max_steps if lower):
 * its run ends with too much work past them, as a run past max_steps does.
 * Without a budget of its own a fallback could take minutes to fail where
 * the choice had failed in milliseconds: a fuzzed scene (tests/fuzz/
 * regressions/simulate/fallback-budget.json, a carpet whose needles are
 * 0.17 m wide) failed cvode-bdf in 10 ms, then ran gsl-bsimp for 529 s
 * without reaching t = 0.073 s (some 100 us a step); with this budget it
 * fails in about 20 s.  Measured per cycle with gsl-bsimp on the Fig. 4
 * array with its tube t2 widened: 10 mm 7.8e3 steps (1.4 s in all), 20 mm
 * 2.7e4, 30 mm 9.6e4 (18 s), the widest of the 12 scenes behind
 * MO_AUTO_FALLBACK_METHOD, half the budget.  The stiff chain with a 40 mm
 * tube t3 (fuzzed; its dominant eigenvalue is 1e11 1/s) takes 2.5e5 and
 * now fails after 5 s, where it ran 28 s to an answer: a scene that needs
 * more names the method, which then has the scene's max_steps.
 */
#define MO_AUTO_FALLBACK_MAX_STEPS 200000

/** Power iterations for the dominant eigenvalue. */
#define MO_AUTO_POWER_ITERS 60

/** What the choice saw and why it chose. */
typedef struct mo_method_choice {
  int method;        /**< the chosen mo_method */
  double lambda;     /**< dominant |eigenvalue| over the corners, 1/s */
  double t_lambda;   /**< the corner where it was largest, s */
  double n_stab;     /**< |lambda| T / MO_AUTO_ERK_STABILITY */
  double lambda_min; /**< slowest |eigenvalue| over the corners, 1/s (ODE size <= MO_AUTO_EXPLICIT_MAX_N) */
  double n_cycles;   /**< cycles cycling needs at that rate: ln(1 / periodic_tol) / (lambda_min T) */
  char why[400];     /**< the rule's verdict in words */
} mo_method_choice;

/**
 * Choose the method of a compiled model (its settings otherwise final).
 * Does not change the model.
 */
int mo_method_choose(const mo_model *m, mo_method_choice *out, mo_error *err);

#endif
