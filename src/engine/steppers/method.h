/*
 * engine/steppers/method.h: the registry of time-integration methods.
 *
 * Every method integrates the same ODE (engine/system.h) behind one
 * interface (engine/steppers/stepper.h) and shares the waveform-corner handling and
 * the periodic-steady-state loop of the simulator.  Adaptive methods take
 * rtol/atol; fixed-step methods take a step h (settings.fixed_step).
 */
#ifndef MORPHO_STEPPERS_METHOD_H
#define MORPHO_STEPPERS_METHOD_H

/* X-macro: id, name, family (the stepper that implements it:
 * mo_stepper_make_<family> in <family>.c), adaptive, implicit (its steps
 * may be far longer than the time scale of a growing mode, which they then
 * damp: engine/growth.h; an explicit method's stability keeps h lambda
 * below a few, and cvode-adams's fixed-point iteration converges only for
 * h |lambda| < 1), description.  Adding a method: a line here and its
 * family's code; a family: one file. */
#define MO_METHOD_LIST(X)                                                                  \
  X(MO_METHOD_CVODE_BDF, "cvode-bdf", cvode, 1, 1, "SUNDIALS CVODE, BDF orders 1-5, Newton, analytic Jacobian") \
  X(MO_METHOD_CVODE_BDF_DQ, "cvode-bdf-dq", cvode, 1, 1, "CVODE BDF, Newton, difference-quotient Jacobian") \
  X(MO_METHOD_CVODE_ADAMS, "cvode-adams", cvode, 1, 0, "CVODE Adams-Moulton orders 1-12, fixed-point iteration") \
  X(MO_METHOD_ARKODE_ERK, "arkode-erk", arkode, 1, 0, "SUNDIALS ARKODE explicit Runge-Kutta (ERKStep, default 4th order)") \
  X(MO_METHOD_ARKODE_DIRK, "arkode-dirk", arkode, 1, 1, "ARKODE diagonally implicit RK (ARKStep, default 4th-order SDIRK 5-3-4), Newton") \
  X(MO_METHOD_IDA, "ida", ida, 1, 1, "SUNDIALS IDA on the DAE form: volumes and restrictor flows as unknowns") \
  X(MO_METHOD_GSL_RKF45, "gsl-rkf45", gsl, 1, 0, "GSL odeiv2 Runge-Kutta-Fehlberg 4(5)") \
  X(MO_METHOD_GSL_RK8PD, "gsl-rk8pd", gsl, 1, 0, "GSL odeiv2 Runge-Kutta Prince-Dormand 8(9)") \
  X(MO_METHOD_GSL_MSBDF, "gsl-msbdf", gsl, 1, 1, "GSL odeiv2 multistep BDF (variable order), analytic Jacobian") \
  X(MO_METHOD_GSL_BSIMP, "gsl-bsimp", gsl, 1, 1, "GSL odeiv2 implicit Bulirsch-Stoer (Bader-Deuflhard), analytic Jacobian") \
  X(MO_METHOD_EULER, "euler", fixed, 0, 0, "explicit Euler, fixed step") \
  X(MO_METHOD_RK4, "rk4", fixed, 0, 0, "classical Runge-Kutta 4, fixed step") \
  X(MO_METHOD_BEULER, "beuler", fixed, 0, 1, "backward Euler with Newton, fixed step (as FONSim)")

/** Method identifiers. */
typedef enum mo_method {
#define MO_METHOD_ENUM(id, name, family, adaptive, implicit, desc) id,
  MO_METHOD_LIST(MO_METHOD_ENUM)
#undef MO_METHOD_ENUM
  MO_METHOD_COUNT
} mo_method;

/** Name of a method ("?" if out of range). */
const char *mo_method_name(int method);

/** One-line description of a method. */
const char *mo_method_description(int method);

/** The family of a method ("cvode", "gsl", ...). */
const char *mo_method_family(int method);

/** True for adaptive (tolerance-driven) methods, false for fixed-step ones. */
int mo_method_adaptive(int method);

/** True for implicit methods with unbounded steps (the list's implicit column). */
int mo_method_implicit(int method);

/** Method id of a name, or -1. */
int mo_method_parse(const char *name);

/** The method names as a NULL-terminated list (option choices, suggestions). */
const char *const *mo_method_name_list(void);

/** The values of "simulate.method": "auto" (engine/steppers/choose.h), then the names; NULL-terminated. */
const char *const *mo_method_setting_list(void);

/** The method names, comma-separated (messages). */
const char *mo_method_names(void);

/**
 * Default relative tolerance of the adaptive methods: an order below the
 * default periodic tolerance (1e-6), so that cycle-to-cycle integration
 * noise cannot pass for a non-periodic state.
 */
#define MO_DEFAULT_RTOL 1e-7

#endif
