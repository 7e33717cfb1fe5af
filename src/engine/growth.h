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
 * it (below, and engine/check.h) but where a symmetry holds twins together
 * (below): the 361 that an earlier per-actuator variant read on
 * problems/tree-1023.json at rtol 1e-7, 1e-8 and 1e-9 alike, once taken
 * for a loose bound, is its leaves' synchrony.
 *
 * Larger networks (more than MO_GROWTH_EXACT_MAX_N states): the growth of each
 * actuator's falling episode.  A global stretch would not end on a long
 * chain or a tree, where some actuator is always snapping, and would add
 * up growths that happen far apart.  So each dynamic actuator f carries
 * its own sum, E_f += lambda_C h, over the steps it stays on a falling
 * part, and starts again from 0 when it leaves it.  Here lambda_C is the
 * largest eigenvalue of J_KK, the Jacobian restricted to K, where
 * K = the falling set F with its neighbours (one ring), split into its
 * connected components C.  It bounds lambda_+ from above: in the quotient
 * lambda_+ = max over x of x'(-D)x / x'L^(-1)x, dropping the terms of the
 * actuators outside K (all rising, so -D_ii x_i^2 <= 0) and minimising the
 * denominator over their x_i (which gives x_K' L_KK^(-1) x_K) can only raise
 * it; J_KK = -L_KK D_K has the block of each component on its diagonal.
 * Measured against the exact stretch, with the episodes forced on the
 * scenes of up to 4 states (an experimental build that solved at every
 * step): the stiff chain 9.38 (exact 9.23), configuration 4 with cvode-bdf
 * 1.76 (1.73), the wide tube by ida at rtol 1e-9 13.95 (13.64) and by ida
 * at rtol 1e-7 1.44e7 (the same), binary trees of 7, 15 and 31 actuators
 * 14.6, 23.3 and 35.7 (14.3, 23.2 and 35.6); and by this code on
 * tests/data/wide-tube-33.json (the wide tube and 29 actuators more on the
 * supply) 13.58 by ida at 1e-9 and 14.71 by gsl-bsimp.  A step costs a
 * branch lookup per actuator; a solve (when the falling set changes or a
 * slope of K moves by MO_GROWTH_SLOPE_CHANGE) the pressures, restrictors
 * and blocks of K alone.  Measured, in turn with the build before: 2-9 %
 * more run time (chain of 10^4 and carpet-16x16 5 %, tree-1023 9 %).  A component larger than
 * MO_GROWTH_BLOCK_MAX takes the Gershgorin bound of its block instead (a
 * real eigenvalue lies below its largest row sum; counted in the summary).
 *
 * Twins.  Where a growing episode carries two actuators of one component
 * that are on a falling part with volumes equal to MO_GROWTH_TWIN_RTOL,
 * and swapping the two maps the restrictors at one onto those at the other
 * (the same law and coefficients, the same far end or each other: siblings
 * of a tree), the
 * scene's symmetry holds them together: the mode that would split them
 * (one inflating, one deflating: two balloons on one supply) grows, but
 * nothing in the computation excites it.  No tolerance changes that; in a
 * real network the smallest difference between them decides which snaps
 * first.  Measured: binary trees of identical NM-low actuators behind
 * 0.8 mm x 0.1 m tubes grow by 14.3 (7 actuators), 23.2 (15) and 35.6
 * (31); with one leaf's tube made 1e-6 longer, that leaf's deflation snap
 * moves by 0.056 s (15) and 0.082 s (31) of the 18 s period, and the
 * 1023-actuator tree of problems/ grows by 352, its 512 leaves falling in
 * step (an experimental build read 361 at rtol 1e-7 and 1e-9 alike).  That is the check
 * "unstable-synchrony" (engine/check.h), kept apart from "unstable-growth",
 * whose remedy is a tighter rtol.  Two neighbours joined by a wide tube (the
 * Fig. 4 array with its tube a1-a2 25 mm wide) also fall with equal volumes,
 * but they do not mirror each other (one is fed from the supply, the other
 * feeds the rest of the chain): the computation's asymmetry excites the
 * split, a tight enough rtol resolves it (ida at rtol 1e-10 splits them,
 * 1e-7 does not: a delay 0.6 s off), and the check is unstable-growth.
 *
 * Computed for implicit methods only (engine/steppers/method.h): an
 * explicit method's steps stay within its stability limit, h lambda_+ of a
 * few at most, so it amplifies a growing mode rather than damping it (twins
 * stay twins under any method, but the check is the implicit methods').
 * Levels 1 and 2 only (at level 3 the state is gas mass).
 */
#ifndef MORPHO_ENGINE_GROWTH_H
#define MORPHO_ENGINE_GROWTH_H

#include <stdint.h>

#include "base/error.h"
#include "engine/model.h"

struct mo_data;

/**
 * Largest ODE size of the exact stretch (a dense eigenvalue solve, O(n^3)); beyond it the episodes.  The paper's
 * scenes (1 to 4 states) keep the whole Jacobian's bound; above, the dense solve costs more than it tells:
 * measured with `morpho bench scale --point chain:N` in turn against a build with the episodes for every size,
 * chain of 4 7.0 ms against 6.4 ms (2 cycles), of 8 16.8 against 12.5, of 12 30.4 against 16.1, of 16 55.4
 * against 22.9.
 */
#define MO_GROWTH_EXACT_MAX_N 4

/** Largest component of K solved for its eigenvalues (beyond it the Gershgorin bound; the scratch is this squared). */
#define MO_GROWTH_BLOCK_MAX 256

/** Size classes of the eigenvalue workspaces: 1, 2, 4, ..., MO_GROWTH_BLOCK_MAX (a block is padded up to its class). */
#define MO_GROWTH_CLASSES 9

/** Largest component solved through its symmetric form (engine/growth.c). */
#define MO_GROWTH_SMALL_MAX 8

/** Two falling actuators whose volumes agree to this fraction are twins (a symmetry holds them; engine/growth.h). */
#define MO_GROWTH_TWIN_RTOL 1e-9

/** Most restrictors at an actuator that the twins' mirror test compares (more: not twins). */
#define MO_GROWTH_MIRROR_DEGREE_MAX 16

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
  int computed;        /**< this cycle's growth was computed (levels 1-2, an implicit method) */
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
  int twin_a, twin_b;  /**< the largest growth's pair of twins (states), or -1 */
  /* the episodes of larger networks (n > MO_GROWTH_EXACT_MAX_N), in scratch made for n states */
  int local;           /**< this cycle's growth is by episodes */
  int nfall, nk, ncomp;/**< falling actuators, K's members and its components at the last solve */
  int *fall;           /**< n: the actuators in an unstable region of their curves at the last step, ascending */
  int *fall_old;       /**< n: the list before it changed (scratch) */
  int *comp;           /**< n: K's component of each state at the last solve, -1 outside K */
  int *kpos;           /**< n: the position of each member of K within its component */
  int *klist;          /**< n: K's members, component by component */
  int *kwork;          /**< n: K's members as they were found */
  int *cstart;         /**< n + 1: where each component starts in klist */
  double *kslope;      /**< n: dp/dv of K's members at the last solve (in klist's order) */
  double *rate;        /**< n: lambda_C of each member's component at the last solve */
  double *episode;     /**< n: e-foldings of each actuator's current falling episode */
  double *episode_from;/**< n: and its start in the cycle, s */
  int *inc_start;      /**< n + 1: where each state's restrictors start in inc_edge */
  int *inc_edge;       /**< 2 nedge: the restrictors at each state (the model's incidence, built at each begin) */
  int *estamp, stamp;  /**< nedge: the last pass (an evaluation of K, a component's block) that took each restrictor, and the counter */
  double *rowsum;      /**< n: Gershgorin row sums of an oversized component */
  double *block;       /**< MO_GROWTH_BLOCK_MAX^2: one component's block, padded */
  void *class_eval[MO_GROWTH_CLASSES], *class_ws[MO_GROWTH_CLASSES]; /**< eigenvalue workspaces by size class */
  int gershgorin;      /**< solves that bounded an oversized component by Gershgorin */
  int last_size;       /**< the last small block solved in this solve (0: none), its values, slopes and eigenvalue */
  double last_block[MO_GROWTH_SMALL_MAX * MO_GROWTH_SMALL_MAX], last_slope[MO_GROWTH_SMALL_MAX], last_top;
} mo_growth;

#define MO_GROWTH_STR_(x) #x
#define MO_GROWTH_STR(x) MO_GROWTH_STR_(x)

/** Why the growth is not computed for a model (NULL: it is: levels 1-2, dynamic actuators, an implicit method). */
const char *mo_growth_why_not(const mo_model *m);

/** Scratch for an ODE of n states and nedge restrictors (the episodes' for n > MO_GROWTH_EXACT_MAX_N; nothing for n == 0); MO_ENOMEM. */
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
