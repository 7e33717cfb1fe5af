/*
 * design/race.h: how a multistart search spends its starts over the
 * combinations of categorical values, and when it stops.
 *
 * The search runs in rounds; each round is one batch of independent starts
 * (design/optimize.c dispatches it).  After a round the results are added
 * here in task order, and the race decides the next round, so the plan
 * depends only on the results, never on threads or completion order.
 *
 * Racing (successive reduction of the field, a gentle successive halving).  Round 1 gives every combination
 * MO_RACE_FIRST_STARTS starts.  After each round the contenders (combinations
 * not dropped) are ranked by their best objective; the last
 * MO_RACE_DROP_FRACTION of them (at least one) are dropped, except a combination that has
 * had fewer than MO_RACE_MIN_EVIDENCE starts (never dropped on one start's
 * evidence) or that is within MO_RACE_CLOSE_REL of the leader (close
 * leaders race to the end).  Every contender that has not met the stopping
 * rule gets MO_RACE_ROUND_STARTS more starts in the next round.
 *
 * Stopping rule (Boender & Rinnooy Kan 1987, the Bayesian estimate of the
 * relative volume of the basins not yet found).  After n starts of one
 * combination that found w distinct local optima, the posterior expected
 * volume of the unfound basins is
 *     V = w (w + 1) / (n (n - 1)),
 * and the combination is settled once V <= MO_RACE_UNFOUND_VOLUME.  Two
 * local optima are the same basin when their objectives agree within
 * MO_BASIN_FTOL_REL (relative, with the floor MO_RACE_F_FLOOR).  A unimodal
 * combination settles after 7 starts; one with K equal basins needs about
 * sqrt(K (K + 1) / V) starts, and has found nearly all of them by then.
 * The search stops when no contender is unsettled, or at the outer budget
 * (total evaluations, wall time), which optimize.c enforces.
 *
 * The fixed strategy (today's multistart) is one round of `starts` starts
 * per combination.
 */
#ifndef MORPHO_DESIGN_RACE_H
#define MORPHO_DESIGN_RACE_H

/** Starts per combination in round 1 (several: the landscapes are rugged, and no drop rests on one start). */
#define MO_RACE_FIRST_STARTS 4
/** Starts per unsettled contender in each later round. */
#define MO_RACE_ROUND_STARTS 2
/** Fewest starts a combination has had before it may be dropped. */
#define MO_RACE_MIN_EVIDENCE 2
/** Fraction of the contenders (at least one) that may be dropped after each round: a gentle
 * successive halving, as a poor first round is common on rugged landscapes. */
#define MO_RACE_DROP_FRACTION (1.0 / 3.0)
/** A combination within this fraction of the leader's |f| is never dropped. */
#define MO_RACE_CLOSE_REL 0.01
/** Floor of |f| in the relative tolerances (f is scaled to order 1; least-squares f tends to 0). */
#define MO_RACE_F_FLOOR 1e-2
/** Local optima whose f agree within this fraction are one basin. */
#define MO_BASIN_FTOL_REL 1e-3
/** Settle a combination when the expected volume of unfound basins is below this. */
#define MO_RACE_UNFOUND_VOLUME 0.05

/* X(id, name in optimum.json) */
#define MO_RACE_STATE_LIST(X) \
  X(ALIVE, "searching")       \
  X(SETTLED, "settled")       \
  X(DROPPED, "dropped")

typedef enum mo_race_state {
#define MO_RACE_STATE_ENUM(id, name) MO_RACE_##id,
  MO_RACE_STATE_LIST(MO_RACE_STATE_ENUM)
#undef MO_RACE_STATE_ENUM
} mo_race_state;

/** One combination in the race. */
typedef struct mo_race_comb {
  int starts;          /**< starts added */
  double best;         /**< best rank key (lower is better) */
  int nbasin, bcap;    /**< distinct local optima found */
  double *basin;       /**< their keys */
  mo_race_state state;
  int round_out;       /**< round after which it was settled or dropped (0: still searching) */
} mo_race_comb;

/** The race over ncomb combinations. */
typedef struct mo_race {
  int ncomb;
  int rounds;          /**< rounds decided so far */
  int fixed;           /**< fixed strategy: one round of fixed_starts each */
  int fixed_starts;
  mo_race_comb *c;
} mo_race;

/** Make a race (fixed_starts > 0: the fixed strategy).  Returns 0, or -1 out of memory. */
int mo_race_make(mo_race *r, int ncomb, int fixed_starts);

/** Free its contents. */
void mo_race_free(mo_race *r);

/** Add one start's local optimum (its rank key) to combination comb.  Returns 0, or -1 out of memory. */
int mo_race_add(mo_race *r, int comb, double key);

/**
 * Close the round just run (none before the first call) and plan the next:
 * plan[c] starts for combination c.  Returns the total planned, 0 when the
 * race is over (every contender settled, or the fixed round done).
 */
int mo_race_next(mo_race *r, int *plan);

/** Expected relative volume of the basins not found after n starts that found w. */
double mo_race_unfound_volume(int n, int w);

/** Name of a state. */
const char *mo_race_state_name(mo_race_state s);

/** Rank key of a result: f if feasible, else above every feasible f by the violation. */
double mo_race_key(double f, double violation, double feasibility_tol, double penalty);

#endif
