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
 */
#ifndef MORPHO_RESTRICTOR_H
#define MORPHO_RESTRICTOR_H

/** Restrictor flow laws. */
typedef enum mo_law {
  MO_LAW_NONE = 0, /**< rigid connection */
  MO_LAW_LAMINAR,  /**< Hagen-Poiseuille */
  MO_LAW_DARCY,    /**< Darcy-Weisbach with constant friction factor */
  MO_LAW_REGIME    /**< laminar/transition/turbulent by Reynolds number */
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

/** Set up a law for a tube of bore d and length L (dp0 used by darcy). */
mo_flow_law mo_flow_law_make(mo_law law, double d, double L, const mo_fluid *fluid, double dp0);

/**
 * The same law for a fluid of density rho (the compressible model evaluates
 * each tube at the mean density of its ends): Darcy's K and the regime law's
 * Reynolds number scale with rho; the laminar law does not depend on it.
 */
mo_flow_law mo_flow_law_at_density(const mo_flow_law *r, double rho);

/** Flow q(dp), m^3/s, and its slope dq/ddp (may be NULL). */
double mo_flow(const mo_flow_law *r, double dp, double *dq_ddp);

/** Pressure drop dp(q) of the law (exact inverse of mo_flow). */
double mo_flow_dp(const mo_flow_law *r, double q);

/** Reynolds number 4 rho |q| / (pi mu d) of a flow through the restrictor. */
double mo_flow_reynolds(const mo_flow_law *r, double q);

/** Darcy friction factor of the regime law at Reynolds number Re. */
double mo_regime_friction(double Re);

#endif
