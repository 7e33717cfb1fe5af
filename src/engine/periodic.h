/*
 * engine/periodic.h: the periodic steady state, by cycling or by shooting.
 *
 * Cycling ("periodic": "cycle"): whole cycles from the current state until
 * one has a periodic residual below periodic_tol (engine/cycle.h), then
 * one more, recorded.  Recording ahead: where the last cycle's residual is
 * still at or above periodic_tol but the contraction just measured, rho =
 * r_k / r_(k-1) with both above periodic_tol, is steady (it and the ratio
 * before, r_(k-1) / r_(k-2), at most MO_AHEAD_RHO_MAX) or a plunge (at
 * most MO_AHEAD_RHO_SINGLE) and predicts a next residual rho r_k (and its
 * distance estimate) below periodic_tol, the next cycle is recorded at
 * once.  If it converges it is
 * the result, one cycle sooner; if not, it counts as an unrecorded one and
 * cycling goes on (the next recorded cycle replaces its samples).  Either
 * way the recorded cycle must pass the convergence test itself.
 *
 * Shooting ("shoot"): Newton's method on F(u) = Phi(u) - u, where Phi maps
 * the dynamic state u at the cycle start t0 to the state one period later
 * (the pressure-controlled actuators start every evaluation on the
 * branches they had at t0).  The Newton matrix is M - I with the monodromy
 * M = dPhi/du from CVODES forward sensitivities (one integration over T
 * with ndyn sensitivity columns), for CVODE methods and ndyn <=
 * MO_SHOOT_DENSE_MAX; otherwise Newton-Krylov (KINSOL, GMRES, J v by a
 * difference quotient of Phi, preconditioned with (T J)^-1 - I, J the
 * ODE's Jacobian at u, which inverts M - I = e^{T J} - I mode by mode to
 * first order).  A Newton step is accepted when it lowers the residual,
 * halved up to MO_SHOOT_BACKTRACKS times otherwise; when Newton fails
 * (no decrease, an integration that fails from the trial state, or
 * MO_SHOOT_MAX_ITERS iterations), cycling continues from the end state of
 * the best evaluation and the run says so (d->periodic_note).  The cycle
 * map is only piecewise smooth: a step that changes which actuators snap
 * makes the residual jump, which the acceptance test catches.  Whatever
 * the method, the run is converged only when its recorded cycle's own
 * residual is below periodic_tol.
 *
 * Start.  Newton iterates at the section: the corner that ends the
 * longest hold, where the network is nearest rest and the cycle map
 * smoothest.  "shoot_start": "trajectory" starts from the trajectory of
 * the scene's initial state integrated to the section, so that Newton
 * converges to the periodic state that cycling from the initial state
 * reaches.  "settled" starts from the settled state at the section (every
 * actuator at the steady pressure on the branch the last ramp left it
 * on): cheaper where the network forgets its past within the hold, but a
 * network that does not may settle into another periodic state
 * (problems/stiff-chain.json does: its last actuator snaps 1 s later).
 * "auto" (the default) takes the settled state when the slowest mode of
 * the Jacobian at the corners (|lambda|_min, engine/steppers/choose.h)
 * decays over at least MO_SHOOT_SETTLE_TIME_CONSTANTS time constants in
 * that hold, |lambda|_min x hold >= MO_SHOOT_SETTLE_TIME_CONSTANTS, and
 * the trajectory otherwise, also when |lambda|_min is not known (more
 * than MO_AUTO_EXPLICIT_MAX_N states).
 *
 * Anderson mixing ("anderson"): cycle as auto does until cycling creeps
 * (below), then start each cycle from a mix of the last cycles' ends
 * instead of the last one's (Anderson acceleration of the fixed-point
 * iteration u <- Phi(u), Walker and Ni's form): with f = Phi(u) - u, g =
 * Phi(u) and the differences dF, dG of the last MO_ANDERSON_DEPTH cycles'
 * f and g, the next start is g - dG gamma, gamma minimising |W (f - dF
 * gamma)|_2 (W: one over each state's volume range; modified Gram-Schmidt,
 * dropping a difference within MO_ANDERSON_DEPENDENT of the others' span).
 * It costs no integration beyond the cycles (O(N MO_ANDERSON_DEPTH^2) a
 * cycle, the buffers made once per run) and, on a linear map u <- M u + b,
 * is equivalent to GMRES on (I - M) u = b (Walker and Ni): it removes the
 * slow modes that cycling creeps along.  The
 * map is only piecewise smooth: a cycle whose residual rises by more than
 * MO_ANDERSON_RISE (a mixed step that met another snap pattern, or an
 * actuator that starts to snap) forgets the differences, and the next
 * cycle runs on from its end.  Mixing starts where cycling creeps steadily:
 * the criteria of auto's shooting (below) and the last two ratios within
 * MO_ANDERSON_STEADY of each other and below 1, so that the ratios have
 * settled (their contraction is the distance estimate's first value, which
 * the Ritz values below raise; starting at any two ratios above
 * MO_AUTO_STALL was no faster:
 * on the slow chain at 0.2, 0.15 and 0.1 mm and the slow array 32, 35, 80
 * and 22 cycles against 32, 59, 52 and 31).  A mixed cycle has converged when
 * its residual is below periodic_tol and so is the distance estimate: the
 * larger of the mixing's own prediction, the length of the next mixed step
 * from the cycle's end, and residual x rho / (1 - rho) at the slowest
 * mode's contraction rho (below; the mixed residuals' ratios say nothing of
 * it).  One more cycle, run on from its end unmixed, is recorded, and must
 * converge by the same test.  Measured (test_periodic case 11, cvode-bdf):
 * the slow chain 481 cycles by cycling, 62 mixed; the slow array 156
 * against 22; their recorded starts lie 2.7e-8 and 7.8e-8 (of the volume
 * range) from a state mixed to periodic_tol 1e-10, where their estimates
 * read 1.7e-7 and 2.4e-7.  The chain-1000 of
 * problems/ (rtol 1e-8): cycling 199 cycles, 206 s; auto mixes from cycle
 * 92 (a new actuator starts to snap every few cycles until then, each a
 * residual of 0.73 that no mix survives), stalls at the floor (1.3e-7 to
 * 9.3e-7, where its distance test needs 7.2e-8), tightens once and
 * converges in 117, 121 s, its delays within 1.9e-6 s of a run mixed at
 * rtol 1e-10 (to periodic_tol 1e-8, within 4e-8 of it), where cycling's
 * are 3.6e-5 s off, and its largest curvature-stroke difference from that
 * run under half cycling's (1.5e-4 against 3.5e-4 1/m; morpho bench
 * periodic, and runs by hand).  "anderson" named does not tighten, and
 * stalls there unconverged through its 300 cycles.
 * The contraction of the estimate's second term.  The ratios cycling
 * measured before mixing understate the slowest mode: 0.898 on the slow
 * array, 0.914 on the slow chain and 0.851 on the chain-1000, where the
 * Ritz values of the mix's differences (the eigenvalues of H = I + QU' dF
 * RU^-1, dU = W dG - dF = QU RU: the cycle map projected on their span)
 * read 0.935, 0.970 and 0.933, and the slow array's monodromy (CVODES
 * sensitivities) has 0.9347.  So the estimate takes the largest Ritz value
 * below 1 seen while the mix holds at least MO_ANDERSON_RITZ_MIN_K
 * differences and the residual is at least MO_ANDERSON_RITZ_ABOVE x
 * periodic_tol: nearer the integrator's floor the differences are noise
 * and so are their Ritz values (the chain-1000 read up to 209 there).
 * summary.json reports it (periodic.anderson_contraction).
 * Where auto tightens at a
 * floor, so does mixing, against the residual its distance test needs,
 * tol (1 - rho) / rho, and only while the residuals stay below
 * MO_ANDERSON_FLOOR_MAX x periodic_tol (above, a mix that overshoots
 * wanders too, and no tolerance helps it).
 *
 * Auto ("auto", the default): cycle, and keep cycling while the residual
 * shrinks; after at least MO_AUTO_PROBE_CYCLES cycles, once the residual is
 * below MO_AUTO_ASYMPTOTIC and has shrunk by less than a factor
 * MO_AUTO_STALL twice in a row and the cycles still
 * needed at that rate exceed MO_AUTO_GAIN times shooting's predicted cost
 * (plain-cycle equivalents of wall time), shoot (densely, from the
 * trajectory).  With more states than shooting densely takes
 * (MO_SHOOT_DENSE_MAX), where the cycles still needed exceed
 * MO_AUTO_MIX_CYCLES, mix (as "anderson").  The early cycles from rest are often not monotone (the
 * Fig. 4 array: 0.63, 0.43, 0.60, 0.26, 0.05, ...), so no prediction is
 * made from them alone.  Auto never uses Newton-Krylov: on chains of
 * snapping actuators its line search stalls at the integrator's noise
 * floor (a 128-actuator chain: KINSOL stopped after 2 iterations, and
 * the fallback took 8x the cycling's wall time), so it stays an explicit
 * choice.  Where auto's cycling (also after a fallback from shooting)
 * stalls at a floor well above periodic_tol, it tightens the tolerances
 * and cycles on (MO_AUTO_TIGHTEN, below).  So it does where a converged
 * recorded cycle grew a perturbation by more than e^MO_GROWTH_EFOLDS_MAX
 * without twins (engine/growth.h: the check unstable-growth, whose remedy
 * is a tighter rtol): that cycle is not the result, and cycling goes on at
 * the tighter tolerances to a recorded cycle of its own.  Measured on the
 * Fig. 4 array with its tube a1-a2 widened to 5-30 mm (laminar and regime
 * laws, 12 scenes) by ida at rtol 1e-7: the 8 of 5-20 mm converge to the
 * delay of ida at rtol 1e-10 within 1e-6 s (tightened up to twice),
 * without a growth warning; the 4 of 25 and 30 mm end flagged after two
 * tightenings (unstable-growth, subharmonic or not-periodic), 8e-5 to
 * 3e-4 s off.  The build before converged 6 of the 12 to a delay 0.6 s
 * or more off (flagged unstable-growth, 3 of them as twins).
 *
 * Subharmonics.  While cycling (cycle and auto) the states at the start
 * of the last MO_SUBHARMONIC_MAX cycles are kept (engine/data.h).  When
 * the one-period residual stays above MO_SUBHARMONIC_GAP x periodic_tol but
 * the state k periods back (2 <= k <= MO_SUBHARMONIC_MAX, the smallest
 * such k) is within periodic_tol of the current one at two cycle ends in a
 * row, the state repeats every k periods and not every one: cycling stops
 * after one more, recorded, cycle with d->stats.subharmonic = k and the run
 * unconverged at period T.  run/run.h then simulates the scene at the true
 * period k T (spec sim.period_multiple), where the k-periodic state is a
 * fixed point, and analyses it over k T.  Shooting looks for T-periodic
 * states only (a subharmonic's T-periodic orbit, if any, is unstable).
 *
 * Work is counted in cycle-equivalents: time integrated / T
 * (d->stats.integrated_s), whatever the integration carries.
 */
#ifndef MORPHO_ENGINE_PERIODIC_H
#define MORPHO_ENGINE_PERIODIC_H

#include "engine/cycle.h"

/* The methods' names and enum (mo_periodic, MO_PERIODIC_LIST) are load/spec.h's: the setting is the scene's. */

/** What a run used (d->stats.periodic_used), and its name in summary.json. */
#define MO_PERIODIC_USED_LIST(X)                                                        \
  X(MO_USED_CYCLE, "cycle")                /* cycling only */                          \
  X(MO_USED_SHOOT, "shoot")                /* shooting converged */                    \
  X(MO_USED_FALLBACK, "shoot, then cycle") /* shooting failed; cycling from its best state */ \
  X(MO_USED_ANDERSON, "anderson")          /* cycling, accelerated by Anderson mixing */
typedef enum mo_periodic_used {
#define MO_USED_ENUM(id, name) id,
  MO_PERIODIC_USED_LIST(MO_USED_ENUM)
#undef MO_USED_ENUM
  MO_USED_COUNT
} mo_periodic_used;

/** Name of what a run used ("?" if out of range). */
const char *mo_periodic_used_name(int used);

/** Largest dynamic state shot with the full monodromy (sensitivities). */
#define MO_SHOOT_DENSE_MAX 16
/** Newton iterations before shooting gives up. */
#define MO_SHOOT_MAX_ITERS 8
/** Halvings of a Newton step that does not lower the residual. */
#define MO_SHOOT_BACKTRACKS 2
/** Cycles auto runs before it considers shooting. */
#define MO_AUTO_PROBE_CYCLES 4
/** Residual below which the cycles are in their asymptotic (linear) regime. */
#define MO_AUTO_ASYMPTOTIC 0.1
/** Auto considers shooting only when the residual shrinks by less than this per cycle. */
#define MO_AUTO_STALL 0.5
/** A subharmonic is looked for only while the one-period residual is above this many periodic_tol:
 * below, cycling is converging to a T-periodic state (its contraction test decides). */
#define MO_SUBHARMONIC_GAP 100.0

/** Auto shoots only when cycling is predicted to cost this many times more. */
#define MO_AUTO_GAIN 3.0

/**
 * Anderson mixing (above).  Measured (before the Ritz contraction) on the
 * slow chain at diameters 0.2, 0.15 and 0.1 mm (cycling: 127, 481 and 1873
 * cycles), cycles of
 * "anderson" and auto: depth 3 with a rise of 2 took 29/33, 90/57 and
 * 162/72; depth 5 32/33, 60/76 and 54/59; depth 8 32/33, 59/61 and 52/50;
 * forgetting at any rise (1) or only at a tenfold one (10) took up to 505
 * and 940.  Keeping the older differences at a rise (skipping only the
 * pair across it) took 400 cycles on the slow array without converging.
 * Auto mixes when cycling at its last contraction would need more than
 * MO_AUTO_MIX_CYCLES cycles.
 */
#define MO_ANDERSON_DEPTH 8
#define MO_ANDERSON_DEPENDENT 1e-8
#define MO_ANDERSON_RISE 2.0
#define MO_ANDERSON_STEADY 0.05
#define MO_ANDERSON_FLOOR_MAX 10.0
#define MO_ANDERSON_RITZ_MIN_K 2
#define MO_ANDERSON_RITZ_ABOVE 10.0
#define MO_AUTO_MIX_CYCLES 30.0

/**
 * Recording ahead (above) trusts two ratios in a row of at most
 * MO_AHEAD_RHO_MAX, or one of at most MO_AHEAD_RHO_SINGLE.  Measured
 * residual ratios (cycle by cycle, the default rtol 1e-7): the Fig. 4
 * array 0.118, 0.114, 0.113, 0.113 in its geometric phase; the stiff chain
 * 0.032, 0.053, 0.067; the carpet-16x16 5e-6 (0.77 to 3.9e-6 in one
 * cycle).  At a floor the residual wanders: by a factor 2-5 where the
 * floor lies near periodic_tol (the stiff chain started from its rtol
 * 1e-12 periodic state: ratios 0.49, 0.88, 1.03; the chain-1000 between
 * 2.4e-7 and 2e-6), but the stiff chain at periodic_tol 1e-7, ten times
 * below its floor, read 2.38e-6 then 1.68e-7 (0.070), and a single ratio
 * of 0.3 recorded its next cycle ahead into a lucky convergence
 * (tests/test_periodic.c case 9 caught it).  Two ratios of 0.3 or less
 * need the residual to fall by 11 over three cycles, and one of 0.01 by
 * 100 in one (MO_SUBHARMONIC_GAP's margin), more than any wander measured.
 */
#define MO_AHEAD_RHO_MAX 0.3
#define MO_AHEAD_RHO_SINGLE 0.01

/**
 * The distance estimate residual x rho / (1 - rho) assumes that the
 * residual shrinks by rho every cycle.  Near a periodic state it may not:
 * the map an integrator at rtol computes is no more exact than its error,
 * and modes that decay at different rates can raise the largest
 * actuator's change for a cycle.  Cycling notes the last rise of
 * the residual to a value between periodic_tol and MO_RISE_BAND x
 * periodic_tol; a run whose residual so rose within its last
 * MO_RISE_WINDOW residuals is converged only by the luck of the wander (its
 * residual and distance estimate claim more than the run resolves), and
 * the analysis warns (periodic-unsteady).  A wander below periodic_tol
 * (the chain-64 reads 1.8e-9 then 7.8e-9) is resolved at the tolerance.  Measured
 * on problems/ (cycle by cycle): the carpet-16x16 at rtol 1e-7 falls from
 * 0.77 to 3.9e-6 in two cycles, then reads 1.38e-6, 1.41e-6, 7.0e-7 and
 * converges at 4.8e-7; at rtol 1e-8 it reads 1.4e-7, 1.0e-6, 3.8e-7,
 * 5.6e-7, 7.1e-7, 1.1e-7, 4.5e-7, 8.8e-8, that scene setting periodic_tol
 * 3e-6.  Its wander is one actuator's: the base of cilium 13 of row 13
 * (delay 3.6 s) snaps back at the cycle start, its volume then moving 221
 * volume ranges per period, so 1.1e-7 s of jitter in the snap's timing is
 * 1.4e-6 of its range at the section.  The chain-1000 (rtol 1e-8)
 * shrinks steadily (ratio about 0.9) to 1e-5 by cycle 150, then wanders
 * between 2.4e-7 and 2e-6 for 45 cycles before two lucky residuals in a
 * row converge it; further above periodic_tol the rises are the
 * transient's own (the chain-1000's snap pattern: 0.73 at changes), which
 * the verdict does not rest on.  A rise earlier than the window, followed
 * by MO_RISE_WINDOW falling residuals, does not bear on the verdict.
 */
#define MO_RISE_BAND 10.0
#define MO_RISE_WINDOW 5

/**
 * "shoot_start": "auto" starts from the settled state when the slowest
 * mode decays by at least this many time constants over the hold before
 * the section.  Measured ("periodic": "shoot", first residuals and
 * cycle-equivalents of the settled start against the trajectory's):
 * the Fig. 4 array 1.93 (0.10 against 0.68; 4.0 against 6.6, the same
 * delays within 3e-6), the stiff chain 0.21 (the settled start converges
 * to another periodic state, in 7.0 against 4.5).  1 sits between.
 */
#define MO_SHOOT_SETTLE_TIME_CONSTANTS 1.0

/** The section: the corner that ends the longest stretch over which every source is constant;
 * *hold (unless NULL) gets that stretch's length, s (0: no source is ever constant). */
int mo_periodic_section(const mo_model *m, double *hold);

/**
 * The order k of a subharmonic seen at one cycle end (0: none): hist is the
 * ring of the last n cycle starts (slot i % MO_SUBHARMONIC_MAX, the latest
 * the start of the cycle just run), v_end its end, residual its one-period
 * residual; the smallest k in [2, min(n, MO_SUBHARMONIC_MAX)] whose start
 * (k - 1 starts back) is within periodic_tol of v_end, while residual is
 * above MO_SUBHARMONIC_GAP periodic_tol.  *rk: the last k-period residual
 * computed.  Cycling requires the same k at two cycle ends in a row.
 */
int mo_subharmonic_order(const mo_model *m, const double *hist, int n, const double *v_end, double residual, double *rk);

/**
 * The trend of a run of cycles that has not converged, read from its last
 * residuals (at most MO_RESIDUAL_HISTORY, d->stats.residuals), so that the
 * warning can say what would converge it:
 *   changing   the last residual is at least MO_TREND_CHANGING_RESIDUAL: the state
 *              still moves by a sizeable part of a volume range per cycle
 *              (snaps that differ from one cycle to the next, a front still
 *              filling a long chain: the chain-1000 of problems/ reads 0.73
 *              for 48 cycles from rest), so only more cycles help;
 *   stalled    the residuals no longer shrink: their fitted contraction
 *              per cycle (least squares of log residual against the cycle)
 *              is at least MO_TREND_STALL_RATE, or its fall is within
 *              MO_TREND_SIGNIFICANCE standard errors of none (the scatter
 *              about the line explains it: a wander of 8 residuals by a
 *              factor 2 fits rates from 0.85 to 1.2 by chance), or more
 *              than half of the steps between them rise.  The cycle map an integrator
 *              computes at rtol is no more exact than its error, so the
 *              residual wanders at a floor the tolerances set (the stiff
 *              chain at rtol 1e-7 near 5e-7 through 50 cycles at
 *              periodic_tol 1e-10; the chain-1000 near 5e-6 after 200 at
 *              rtol 1e-7, and between 2.4e-7 and 2e-6 at 1e-8);
 *   shrinking  otherwise: more_cycles more cycles at the fitted rate rho
 *              bring the residual to periodic_tol, and to the
 *              tol (1 - rho) / rho that cycling's distance test asks for
 *              where that is smaller (engine/periodic.c: the residual
 *              and the distance estimate it implies are both below tol);
 *   none       fewer than MO_TREND_MIN_RESIDUALS residuals, or one that
 *              is zero or not finite.
 * Measured: tests/test_periodic.c.
 */
#define MO_TREND_LIST(X)                                                 \
  X(MO_TREND_NONE, "none")           /* too few residuals to tell */    \
  X(MO_TREND_CHANGING, "changing")   /* still far from periodic */      \
  X(MO_TREND_SHRINKING, "shrinking") /* converging, more cycles needed */ \
  X(MO_TREND_STALLED, "stalled")     /* wandering at a floor */
#define MO_TREND_ENUM(id, name) id,
enum mo_trend_kind { MO_TREND_LIST(MO_TREND_ENUM) MO_TREND_COUNT };
#undef MO_TREND_ENUM

/** Residuals the trend needs: three steps between them, so that one rise cannot decide it. */
#define MO_TREND_MIN_RESIDUALS 4
/** A last residual at least this large is a state still changing (the asymptotic regime starts below, as for auto). */
#define MO_TREND_CHANGING_RESIDUAL MO_AUTO_ASYMPTOTIC
/** A fitted contraction per cycle at least this close to 1 is no progress: 0.98 takes 35 cycles to halve the residual. */
#define MO_TREND_STALL_RATE 0.98
/** Standard errors of the fitted slope by which a fall must exceed none to count. */
#define MO_TREND_SIGNIFICANCE 2.0

/** What mo_periodic_trend reads from a run's residuals. */
typedef struct mo_trend {
  int kind;        /**< enum mo_trend_kind */
  int n;           /**< residuals read */
  double window[MO_RESIDUAL_HISTORY]; /**< they, oldest first */
  double rate;     /**< fitted contraction per cycle */
  double last;     /**< the last residual */
  double lo, hi;   /**< the smallest and largest of them */
  double level;    /**< their geometric mean */
  int more_cycles; /**< shrinking: cycles still needed at the rate to reach tol */
} mo_trend;

/** The trend of the run of cycles behind s (tol: periodic_tol). */
mo_trend mo_periodic_trend(const mo_stats *s, double tol);

/** The name of a trend kind in summary.json ("changing", ...). */
const char *mo_trend_name(int kind);

/**
 * Auto's cycling at a floor.  When the last MO_RESIDUAL_HISTORY residuals
 * of a run of cycles under "periodic": "auto" are all below
 * MO_AUTO_ASYMPTOTIC and stalled (mo_periodic_trend) at a level
 * (their geometric mean) of at least MO_AUTO_FLOOR_MARGIN x periodic_tol,
 * more cycles at these tolerances will not converge the run: an adaptive
 * method's rtol and atol are multiplied by MO_AUTO_TIGHTEN (d->tol_scale)
 * unless the scene says "periodic_tighten": false (the numerics lab does:
 * it measures each method at its own tolerances),
 * at most MO_AUTO_TIGHTEN_MAX times and never below MO_AUTO_RTOL_MIN, the
 * integrator restarts at the next cycle's start from the state it has, and
 * cycling goes on (the contraction measured afresh).  summary.json says so
 * (periodic.tightened, rtol_used, and the note).  The floor falls with the
 * tolerances: the stiff chain at periodic_tol 1e-10 stalls below 2.7e-6,
 * 5.6e-7 and 7.5e-8 at rtol 1e-7, 1e-8 and 1e-9 (its default atol is rtol
 * times the smallest volume range, so both move; tests/test_periodic.c).
 * Both are tightened because either may set the floor: the stiff chain's
 * is atol's (at periodic_tol 1e-7, auto tightening rtol alone stays
 * stalled through 40 cycles, atol alone converges),
 * where plain cycling would run to max_cycles, or converge only by the luck
 * of a wander (warning periodic-unsteady).
 */
#define MO_AUTO_TIGHTEN 0.1
#define MO_AUTO_TIGHTEN_MAX 2
/**
 * A floor nearer periodic_tol than this factor is left to cycling, whose
 * wander can still meet the tolerance: the chain-1000 of problems/ (rtol
 * 1e-8) stalls between 1.6e-6 and 3.1e-6 (level about 2 x periodic_tol);
 * tightened there it converged in 220 cycles and 242 s against cycling's
 * 199 cycles and 200 s (the two run side by side), because its slowest mode
 * (0.93 a cycle) must again cover the distance between the two tolerances'
 * periodic states; cycling converges by a lucky pair of residuals, which
 * the periodic-unsteady warning reports.
 */
#define MO_AUTO_FLOOR_MARGIN 3.0
/** The lab's reference tolerance (results/WORK-PRECISION.md): tighter, the cycle map meets its rounding. */
#define MO_AUTO_RTOL_MIN 1e-12

/** Whether a trend is auto's floor (above): stalled, every residual below MO_AUTO_ASYMPTOTIC, the level at least
 * MO_AUTO_FLOOR_MARGIN x tol. */
int mo_trend_at_floor(const mo_trend *t, double tol);

/** Find the periodic state from the initial state and record its cycle. */
int mo_periodic_solve(mo_cycle *r);


#endif
