/*
 * engine/check.h: the registry of warnings and plausibility checks.
 *
 * Every warning morpho reports has an entry in MO_CHECK_LIST: a code (the
 * name summary.json, optimum.json and the console show), what it checks,
 * and a hint at the likely fix.  A warning names its element (an actuator,
 * restrictor or source id; "" for the scene) and the value that triggered
 * it.  Checks run twice:
 *  - on the compiled model (mo_check_model, a phase of mo_model_build):
 *    topology, sizes, the sources' pressures against the curves they drive;
 *    and, once the method is chosen, the settings (mo_check_settings);
 *  - after the run (analysis/analysis.c): the flow regime each restrictor
 *    reached, the volumes the actuators reached, periodic convergence,
 *    and the analysis's own limits.
 * Tolerances that cannot give an answer are not warnings but load errors
 * (load/spec.c, MO_RTOL_MIN / MO_RTOL_MAX).  The library never prints a
 * warning: it keeps them in the model and the metrics (and the result,
 * morpho/result.h); the command-line tool prints them to stderr, always.
 */
#ifndef MORPHO_ENGINE_CHECK_H
#define MORPHO_ENGINE_CHECK_H

#include <stddef.h>

#include "base/error.h"

struct mo_spec;
struct mo_model;

/* Plausible sizes (a warning outside; bad input outside the wider ranges of
 * physics/limits.h, MO_TUBE_BORE_MIN etc.).  Below 10 um the mean free path of
 * air (68 nm at 1 atm) is over 1/150 of the bore (Knudsen number > 0.007),
 * where slip starts to bend the no-slip tube laws (the first-order slip
 * correction raises a tube's flow by about 8 Kn, some 5 % there); above
 * 50 mm is wider than any soft actuator's supply line (the paper's widest
 * is 2 mm), and the usual slip, mm read as m, gives values of 0.1 to 10.
 * A tube longer than 100 m is a slip of the same kind (cm or mm read as m). */
#define MO_BORE_MIN_M 1e-5
#define MO_BORE_MAX_M 50e-3
#define MO_TUBE_MAX_M 100.0
/* A source pressure beyond MO_PRESSURE_FAR_FACTOR times the highest
 * pressure of a driven actuator's table: an order of magnitude, while a
 * unit slip (bar, kPa or MPa read as Pa) is a factor of 1000 or more and a
 * real overdrive rarely exceeds 2-3x.  A curve without a snap is "not
 * reached" below MO_PRESSURE_LOW_FRACTION of its table's highest pressure
 * (the 1 % at which its stroke is lost in the table's first knots). */
#define MO_PRESSURE_FAR_FACTOR 10.0
#define MO_PRESSURE_LOW_FRACTION 0.01
/* A volume further outside a curve table than MO_VOLUME_FAR_FACTOR times
 * the table's volume range: a linear extrapolation that far means nothing. */
#define MO_VOLUME_FAR_FACTOR 1.0
/* At most this many elements are named one by one in warnings of one
 * check; the rest are counted in one more line. */
#define MO_WARN_NAMED_MAX 8
/* Supplied and stored volume (simulate.mass_balance) may differ by this
 * fraction of the volume scale: both are integrated to rtol (1e-7 by
 * default), so a gap of 1e-3 is a leak or a lost step, not the integration's
 * own error at any tolerance a scene would use. */
#define MO_MASS_BALANCE_TOL 1e-3
/* A growing stretch of the recorded cycle may bound a perturbation's
 * amplification by at most e^MO_GROWTH_EFOLDS_MAX (engine/growth.h): a
 * rounding error of the state (unit roundoff 1.1e-16 of the stroke) reaches
 * the stroke after ln(1 / 1.1e-16) = 36.7 e-foldings, so a bound above it
 * means the trajectory may have stayed near a state the system would have
 * left.  Measured: the scenes of problems/ reach at most 9.2 (the stiff
 * chain) by the exact stretch and 6.8 by the episodes (chain-64, chain-1000,
 * the carpet), but for tree-1023, whose twins grow by 352 (the check
 * unstable-synchrony); the Fig. 4 array with a 10 mm tube between a1 and a2
 * reaches 14 where the run is right (ida at rtol 1e-9, gsl-bsimp at 1e-7)
 * and 1.4e7 where ida at rtol 1e-7 carries both over their peak together. */
#define MO_GROWTH_EFOLDS_MAX 40
#define MO_CHECK_STR_(x) #x
#define MO_CHECK_STR(x) MO_CHECK_STR_(x)

/*
 * X(id, code, what it checks, hint).  Adding a check: one line here and its
 * test where the others are (engine/check.c for the model, analysis.c
 * after the run).
 */
#define MO_CHECK_LIST(X)                                                                                           \
  X(FLOW_REGIME, "flow-regime", "each restrictor's largest Reynolds number against the range of its flow law",    \
    "use \"law\": \"regime\", or run `morpho fidelity SCENE` to see whether the regime-aware "  \
    "level changes the answer")                                                                                    \
  X(PRESSURE_LOW, "pressure-low", "the sources' highest pressure against the first snap of each actuator they drive", \
    "pressures are in Pa (1 bar = 1e5 Pa, 1 kPa = 1e3 Pa)")                                                        \
  X(PRESSURE_HIGH, "pressure-high", "the sources' highest pressure against the top of each driven actuator's table", \
    "pressures are in Pa: a value in Pa that was meant in a smaller unit is far too high")                        \
  X(BORE_SIZE, "bore-size", "restrictor bores between 10 um and 50 mm",                                            \
    "diameters are in metres (0.17 mm is 1.7e-4)")                                                                 \
  X(TUBE_LENGTH, "tube-length", "restrictor lengths up to 100 m", "lengths are in metres (10 cm is 0.1)")          \
  X(VOLUME_FAR, "volume-far", "initial and reached volumes against each curve table (far beyond: more than its range)", \
    "volumes are in m^3 (1 ml = 1e-6 m^3); check initial_volume and the sources' pressures")                      \
  X(NOT_PERIODIC, "not-periodic", "periodic convergence within simulate.max_cycles",                               \
    "raise simulate.max_cycles, or use \"periodic\": \"shoot\"; the metrics are from a transient")                 \
  X(PERIODIC_UNSTEADY, "periodic-unsteady", "a converged run's residual did not rise above periodic_tol in its last cycles (engine/periodic.h)", \
    "the periodic state is resolved only to about the level of the rise: loosen simulate.periodic_tol to it, or "  \
    "tighten simulate.rtol if the integration's error holds the residual up (a rise that a tighter rtol lowers)")  \
  X(SUBHARMONIC, "subharmonic", "whether the state repeats every period or only every k periods",                  \
    "the metrics are over the true period k T; check the design if a response at the drive period was expected")  \
  X(SEGMENTS_APART, "segments-apart", "consecutive cilium segments joined by a restrictor, or each fed by a source", \
    "check the restrictors' from/to ids: consecutive segments are usually neighbours in the network")            \
  X(SOURCE_UNCONNECTED, "source-unconnected", "every source is an end of some restrictor",                         \
    "connect the source with a restrictor, or remove it")                                                          \
  X(PARALLEL_RESTRICTORS, "parallel-restrictors", "two identical restrictors (law, bore, length) between the same nodes", \
    "remove the duplicate, or say so with one restrictor of the combined conductance")                             \
  X(RESTRICTOR_INERT, "restrictor-inert", "restrictors whose both ends have imposed pressures",                    \
    "the restrictor has no effect on the motion; remove it or check its ends")                                     \
  X(CURVE_EXTRAPOLATED, "curve-extrapolated", "samples outside an actuator's curve table",                         \
    "extend the curve table, or check the pressures that drive the actuator")                                      \
  X(ARRAY_CROSSINGS, "array-crossings", "array actuators cross the middle of their stroke once each way per cycle", \
    "the delays use the first crossing after the minimum/maximum; check the waveform")                            \
  X(ARRAY_FLAT, "array-flat", "every array actuator has a curvature stroke", "its delays are undefined; check its feed") \
  X(MASS_BALANCE, "mass-balance", "supplied and stored volumes agree within " MO_CHECK_STR(MO_MASS_BALANCE_TOL)   \
    " of the volume scale",                                                                                        \
    "tighten simulate.rtol")                                                                                       \
  X(ANALYSIS_ERROR, "analysis-error", "the swept area's analysis error estimate against simulate.analysis_tol",     \
    "use a smaller simulate.sample_dv")                                                                            \
  X(ANALYSIS_REFINE, "analysis-refine", "the refined replays of the analysis succeed",                              \
    "the metrics are from a coarser sampling; try \"corner_stop\": true")                                          \
  X(TRACE_FULL, "trace-full", "the recorded cycle fits the trace", "use \"analysis\": \"stream\"")                  \
  X(UNSTABLE_STEPS, "unstable-steps", "explicit steps within the linear stability limit",                          \
    "use a smaller step or an implicit method")                                                                    \
  X(UNSTABLE_GROWTH, "unstable-growth", "each growing stretch of the recorded cycle amplifies a perturbation by at most e^" \
    MO_CHECK_STR(MO_GROWTH_EFOLDS_MAX) " (engine/growth.h)",                                                      \
    "tighten simulate.rtol until the warning goes, so that the steps follow the growth (two actuators joined "      \
    "through a wide tube are the usual cause)")                                                                    \
  X(UNSTABLE_SYNCHRONY, "unstable-synchrony", "identical actuators that stay in step through a growing stretch (engine/growth.h)", \
    "no tolerance changes it: make one of the twins differ a little (a tube 0.1 % longer) to see the order in "     \
    "which a real network snaps; the metrics hold for exactly identical actuators only")                          \
  X(SNAPS_CAPPED, "snaps-capped", "branch-boundary crossings per cycle within the trace's capacity",               \
    "the snap paths are incomplete; shorten the period or use fewer actuators per snap")                          \
  X(METHOD_FALLBACK, "method-fallback", "the method that \"method\": \"auto\" chose ran without a solver failure", \
    "nothing to fix if the run has no other warning (the fallback is slower; engine/fallback.h); summary.json's solver.method_choice has "  \
    "the first method's failure")                                                                                  \
  X(STEP_UNUSED, "step-unused", "simulate.fixed_step (--step) given with a method that takes it",                 \
    "an adaptive method's steps follow rtol and atol: set those, or choose euler, rk4 or beuler")

/** Check ids. */
typedef enum mo_check_id {
#define MO_CHECK_ENUM(id, code, what, hint) MO_CHECK_##id,
  MO_CHECK_LIST(MO_CHECK_ENUM)
#undef MO_CHECK_ENUM
  MO_CHECK_COUNT
} mo_check_id;

/** One warning. */
typedef struct mo_warning {
  int check;     /**< mo_check_id */
  char *element; /**< the element's id ("" for the scene) */
  char *msg;     /**< one line naming the element and the value */
} mo_warning;

/** A list of warnings. */
typedef struct mo_warnings {
  int n;
  mo_warning *w;
  int lost; /**< warnings that could not be stored (out of memory): a result must not be handed out without them */
} mo_warnings;

/** The code of a check ("flow-regime"), what it checks, its hint ("?" / "" out of range). */
const char *mo_check_code(int check);
const char *mo_check_what(int check);
const char *mo_check_hint(int check);

/** Add a warning; MO_ENOMEM if it could not be stored (counted in L->lost). */
int mo_warn(mo_warnings *L, int check, const char *element, const char *fmt, ...) __attribute__((format(printf, 4, 5)));

/** Append copies of src's warnings to dst (and its count of lost ones). */
int mo_warnings_append(mo_warnings *dst, const mo_warnings *src);

/** Warnings of one check in L. */
int mo_warnings_count(const mo_warnings *L, int check);

/**
 * A warning of a check that has named MO_WARN_NAMED_MAX elements already is
 * counted, not stored: *seen counts the calls, and mo_warn_more adds the
 * one line "N more ...".  Returns 1 when the caller should add its warning.
 */
int mo_warn_named(int *seen);
int mo_warn_more(mo_warnings *L, int check, int seen, const char *what);

/** Free the list's contents (the list itself is the caller's). */
void mo_warnings_free(mo_warnings *L);

/** The console form: "message [code]; hint: ..." into buf. */
void mo_warning_line(const mo_warning *w, char *buf, size_t len);

/**
 * The checks on a compiled model (sizes, topology, pressures against the
 * curves), into m->warn.  node_res holds the two end nodes of each
 * restrictor (sources 0..nsrc-1, then actuators).
 */
int mo_check_model(const struct mo_spec *s, const int *node_res, struct mo_model *m, mo_error *err);

/**
 * The checks on the compiled settings, once the method is chosen ("auto"
 * too): a fixed step the method does not take.  Into m->warn.
 */
int mo_check_settings(const struct mo_spec *s, struct mo_model *m, mo_error *err);

#endif
