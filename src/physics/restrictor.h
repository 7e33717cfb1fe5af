/*
 * physics/restrictor.h: flow laws of passive restrictors (tubes, needles).
 *
 * A restrictor between nodes a and b carries the flow q (m^3/s, positive
 * from a to b) driven by dp = p_a - p_b (Pa).  Laws (paper Eqs. 3-4):
 *   laminar  (Hagen-Poiseuille)  q = G dp,           G = pi d^4 / (128 mu L)
 *   darcy    (Darcy-Weisbach, constant rho and f_d)
 *            dp = sgn(q) K q^2,   K = 8 rho f_d L / (pi^2 d^5)
 *            so q = sgn(dp) sqrt(|dp| / K), whose slope is infinite at dp = 0.
 *            Regularised by a laminar core of half-width dp0: for |dp| < dp0
 *            q = s dp (5/4 - dp^2 / (4 dp0^2)),  s = sqrt(dp0 / K) / dp0,
 *            the odd cubic that matches q and dq/ddp at |dp| = dp0 (C1), is
 *            monotone, and has the finite slope 5 s / 4 at zero flow.
 *   regime   (fidelity level 2) laminar f_d = 64/Re below Re = 2300,
 *            Blasius f_d = 0.316 Re^-1/4 above Re = 4000, and a cubic
 *            (smoothstep) blend of the two friction factors in between.
 *            Solved for q at given dp by Newton on the monotone dp(q).
 *   none     a rigid connection (no law; handled by the model as shared
 *            pressure).
 * Reynolds number: Re = 4 rho |q| / (pi mu d).
 *
 * The laws are one list (MO_LAW_LIST): adding a law is a line there and its
 * three functions (flow, pressure drop, and the slope of the drop) in
 * restrictor.c, plus its test.
 */
#ifndef MORPHO_PHYSICS_RESTRICTOR_H
#define MORPHO_PHYSICS_RESTRICTOR_H

#include <math.h>

/** Reynolds number up to which a tube's flow is laminar. */
#define MO_RE_LAMINAR 2300.0
/** Reynolds number from which it is turbulent (Blasius); blended in between. */
#define MO_RE_TURBULENT 4000.0

/*
 * X(id, name, core, fixed friction, Re valid up to, description):
 *   core            takes regularization_dp (a laminar core around zero flow)
 *   fixed friction  its friction does not follow the Reynolds number: the
 *                   regime-aware law replaces it from fidelity level 2
 *   Re valid up to  the largest Reynolds number the law describes (a flow
 *                   beyond it is a plausibility warning)
 */
#define MO_LAW_LIST(X)                                                                               \
  X(NONE, none, 0, 0, INFINITY, "a rigid connection: both ends at one pressure")                    \
  X(LAMINAR, laminar, 0, 1, MO_RE_LAMINAR, "Hagen-Poiseuille, q = G dp")                           \
  X(DARCY, darcy, 1, 1, INFINITY, "Darcy-Weisbach with a constant friction factor")                \
  X(REGIME, regime, 0, 0, INFINITY, "laminar, transitional or turbulent friction by Reynolds number")

/** Restrictor flow laws. */
typedef enum mo_law {
#define MO_LAW_ENUM(id, name, core, fixed, re_max, desc) MO_LAW_##id,
  MO_LAW_LIST(MO_LAW_ENUM)
#undef MO_LAW_ENUM
  MO_LAW_COUNT
} mo_law;

/** Fluid properties (SI). */
typedef struct mo_fluid {
  double viscosity;       /**< dynamic viscosity mu, Pa s */
  double density;         /**< density rho, kg/m^3 */
  double friction_factor; /**< constant Darcy friction factor f_d */
} mo_fluid;

/** Air as in the paper: mu 1.81e-5 Pa s, rho 1.78 kg/m^3, f_d 0.04. */
mo_fluid mo_fluid_default(void);

/** Default half-width of the Darcy law's laminar core, Pa. */
#define MO_DARCY_DP0_DEFAULT 1.0

/** A compiled restrictor law with its coefficients. */
typedef struct mo_flow_law {
  mo_law law;      /**< which law */
  double diameter; /**< bore d, m */
  double length;   /**< length L, m */
  double mu, rho;  /**< fluid viscosity (Pa s) and density (kg/m^3) */
  double G;        /**< laminar conductance, m^3/(s Pa) */
  double K;        /**< Darcy coefficient, Pa s^2/m^6 */
  double dp0;      /**< Darcy core half-width, Pa (0: no core) */
  double s0;       /**< Darcy core secant slope sqrt(dp0/K)/dp0 */
} mo_flow_law;

/** Law name ("none", "laminar", "darcy", "regime"). */
const char *mo_law_name(mo_law law);

/** Parse a law name; returns 0 on success, -1 if unknown. */
int mo_law_parse(const char *name, mo_law *law);

/** The law names as a NULL-terminated list (suggestions) and as text for messages. */
const char *const *mo_law_name_list(void);
const char *mo_law_names(void);

/** Whether the law takes a laminar core (regularization_dp). */
int mo_law_has_core(mo_law law);

/** Whether the law's friction is fixed (the regime-aware law replaces it from fidelity level 2). */
int mo_law_fixed_friction(mo_law law);

/** The largest Reynolds number the law describes. */
double mo_law_re_max(mo_law law);

/** Hagen-Poiseuille conductance G = pi d^4 / (128 mu L), m^3/(s Pa), of a tube of bore d and length L (m). */
double mo_laminar_conductance(double d, double L, double mu);

/** Set up a law for a tube of bore d and length L (dp0 used by darcy). */
mo_flow_law mo_flow_law_make(mo_law law, double d, double L, const mo_fluid *fluid, double dp0);

/**
 * The same law for a fluid of density rho (the compressible model evaluates
 * each tube at the mean density of its ends): Darcy's K and the regime law's
 * Reynolds number scale with rho; the laminar law does not depend on it.
 */
mo_flow_law mo_flow_law_at_density(const mo_flow_law *r, double rho);

/** Whether the law's flow depends on the density (all but laminar and none). */
int mo_flow_density_dependent(const mo_flow_law *r);

/** Flow q(dp), m^3/s, and its slope dq/ddp (may be NULL), through the law table. */
double mo_flow_by_law(const mo_flow_law *r, double dp, double *dq_ddp);

/** The laminar law, q = G dp (the table's entry for it). */
static inline double mo_flow_laminar(const mo_flow_law *r, double dp, double *dq_ddp) {
  if (dq_ddp) *dq_ddp = r->G;
  return r->G * dp;
}

/** Flow q(dp), m^3/s, and its slope dq/ddp (may be NULL).  Inline, with the
 * laminar law without the table's indirect call: the right-hand side calls it
 * for every restrictor (4 % of a 2048-chain's samples went to the call). */
static inline double mo_flow(const mo_flow_law *r, double dp, double *dq_ddp) {
  return r->law == MO_LAW_LAMINAR ? mo_flow_laminar(r, dp, dq_ddp) : mo_flow_by_law(r, dp, dq_ddp);
}

/** Pressure drop dp(q) of the law (exact inverse of mo_flow). */
double mo_flow_dp(const mo_flow_law *r, double q);

/** d dp / dq at flow q: the slope of the drop (1 / (dq/ddp) at dp(q)). */
double mo_flow_ddp_dq(const mo_flow_law *r, double q);

/** Reynolds number 4 rho |q| / (pi mu d) of a flow through the restrictor. */
double mo_flow_reynolds(const mo_flow_law *r, double q);

/** Darcy friction factor of the regime law at Reynolds number Re. */
double mo_regime_friction(double Re);

#endif
