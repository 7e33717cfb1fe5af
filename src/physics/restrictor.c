/*
 * physics/restrictor.c: restrictor flow laws (equations in
 * physics/restrictor.h), one set of functions per law of MO_LAW_LIST.
 */
#include "physics/restrictor.h"

#include <string.h>

/* Newton on a law's monotone inverse stops within a few ulps of the variable (quadratic convergence gets there in a
 * handful of iterations; the caps only guard against a law without a root): the Darcy core's cubic to 1e-15 of dp0,
 * the regime law's flow to 1e-14 of itself.  Central differences of the regime law take this relative step (their
 * truncation error ~1e-12, their rounding ~1e-10), plus an absolute one at zero flow. */
#define DARCY_NEWTON_TOL 1e-15
#define DARCY_NEWTON_ITERS 60
#define REGIME_NEWTON_TOL 1e-14
#define REGIME_NEWTON_ITERS 100
#define DIFF_REL_STEP 1e-6
#define DIFF_ABS_STEP 1e-30

mo_fluid mo_fluid_default(void) {
  mo_fluid f = {1.81e-5, 1.78, 0.04};
  return f;
}

/* ---- none: a rigid connection (the model merges its ends) --------------------------- */

static double flow_none(const mo_flow_law *r, double dp, double *g) {
  (void)r;
  (void)dp;
  if (g) *g = 0.0;
  return 0.0;
}

static double dp_none(const mo_flow_law *r, double q) {
  (void)r;
  (void)q;
  return 0.0;
}

static double slope_none(const mo_flow_law *r, double q) {
  (void)r;
  (void)q;
  return 0.0;
}

/* ---- laminar: Hagen-Poiseuille --------------------------------------------------------- */

static double flow_laminar(const mo_flow_law *r, double dp, double *g) { return mo_flow_laminar(r, dp, g); }

static double dp_laminar(const mo_flow_law *r, double q) { return q / r->G; }

static double slope_laminar(const mo_flow_law *r, double q) {
  (void)q;
  return 1.0 / r->G;
}

/* ---- darcy: Darcy-Weisbach, constant friction factor, laminar core ----------------------- */

static double flow_darcy(const mo_flow_law *r, double dp, double *g) {
  double a = fabs(dp), s = dp < 0.0 ? -1.0 : 1.0;
  if (a < r->dp0) {
    double x2 = dp * dp / (r->dp0 * r->dp0);
    if (g) *g = r->s0 * (1.25 - 0.75 * x2);
    return r->s0 * dp * (1.25 - 0.25 * x2);
  }
  double q = sqrt(a / r->K);
  if (g) *g = q / (2.0 * a);
  return s * q;
}

static double dp_darcy(const mo_flow_law *r, double q) {
  double a = fabs(q), s = q < 0.0 ? -1.0 : 1.0;
  double q0 = r->s0 * r->dp0;
  if (a >= q0) return s * r->K * a * a;
  /* invert the core cubic q = s0 dp (5/4 - dp^2/(4 dp0^2)) by Newton */
  double dp = a / (1.25 * r->s0);
  for (int it = 0; it < DARCY_NEWTON_ITERS; ++it) {
    double f = r->s0 * dp * (1.25 - dp * dp / (4.0 * r->dp0 * r->dp0)) - a;
    double d = r->s0 * (1.25 - 0.75 * dp * dp / (r->dp0 * r->dp0));
    double step = f / d;
    dp -= step;
    if (fabs(step) <= DARCY_NEWTON_TOL * r->dp0) break;
  }
  return s * dp;
}

static double slope_darcy(const mo_flow_law *r, double q) {
  double a = fabs(q);
  if (a >= r->s0 * r->dp0) return 2.0 * r->K * a; /* dp = sgn(q) K q^2 */
  double x = dp_darcy(r, q) / r->dp0;             /* inside the core */
  return 1.0 / (r->s0 * (1.25 - 0.75 * x * x));
}

/* ---- regime: laminar / transitional / turbulent by Reynolds number ------------------------- */

/* Regime law, friction factor: 64/Re (laminar), Blasius (turbulent), and a
 * smoothstep blend for MO_RE_LAMINAR < Re < MO_RE_TURBULENT.  At Re -> 0 the
 * laminar branch makes dp linear in q, so the law needs no regularisation. */
double mo_regime_friction(double Re) {
  const double r1 = MO_RE_LAMINAR, r2 = MO_RE_TURBULENT;
  if (Re <= r1) return 64.0 / (Re > 0.0 ? Re : 1e-300);
  double ft = 0.316 * pow(Re, -0.25);
  if (Re >= r2) return ft;
  double fl = 64.0 / Re;
  double x = (Re - r1) / (r2 - r1);
  double w = x * x * (3.0 - 2.0 * x);
  return (1.0 - w) * fl + w * ft;
}

/* Pressure drop and its slope for a flow magnitude q >= 0:
 * dp = f(Re) rho L u^2 / (2 d) with u = 4 q / (pi d^2). */
static double regime_dp(const mo_flow_law *r, double q, double *ddp_dq) {
  double A = M_PI * r->diameter * r->diameter / 4.0;
  double Re = r->rho * (q / A) * r->diameter / r->mu;
  if (Re <= MO_RE_LAMINAR) {
    double R = 1.0 / r->G;
    if (ddp_dq) *ddp_dq = R;
    return R * q;
  }
  double c = r->rho * r->length / (2.0 * r->diameter * A * A);
  double f = mo_regime_friction(Re);
  if (ddp_dq) {
    double h = DIFF_REL_STEP * Re;
    double df = (mo_regime_friction(Re + h) - mo_regime_friction(Re - h)) / (2.0 * h);
    double dRe_dq = Re / q;
    *ddp_dq = c * (2.0 * f * q + df * dRe_dq * q * q);
  }
  return c * f * q * q;
}

static double flow_regime(const mo_flow_law *r, double dp, double *g) {
  double a = fabs(dp), s = dp < 0.0 ? -1.0 : 1.0;
  /* laminar guess, then Newton on the monotone dp(q) = a */
  double q = r->G * a;
  double qlam_max = MO_RE_LAMINAR * M_PI * r->diameter * r->mu / (4.0 * r->rho);
  if (q > qlam_max) {
    q = sqrt(a / r->K);
    if (q < qlam_max) q = qlam_max;
    for (int it = 0; it < REGIME_NEWTON_ITERS; ++it) {
      double d;
      double f = regime_dp(r, q, &d) - a;
      double qn = q - f / d;
      if (qn <= 0.5 * q) qn = 0.5 * q;
      if (fabs(qn - q) <= REGIME_NEWTON_TOL * q) {
        q = qn;
        break;
      }
      q = qn;
    }
  }
  if (g) {
    double d;
    regime_dp(r, q, &d);
    *g = 1.0 / d;
  }
  return s * q;
}

static double dp_regime(const mo_flow_law *r, double q) {
  double s = q < 0.0 ? -1.0 : 1.0;
  return s * regime_dp(r, fabs(q), NULL);
}

/* From the flow's slope at dp(q); a central difference of the drop if that
 * slope is not a positive finite number. */
static double slope_regime(const mo_flow_law *r, double q) {
  double g;
  flow_regime(r, dp_regime(r, q), &g);
  if (isfinite(g) && g > 0.0) return 1.0 / g;
  double h = DIFF_REL_STEP * fabs(q) + DIFF_ABS_STEP;
  return (dp_regime(r, q + h) - dp_regime(r, q - h)) / (2.0 * h);
}

/* ---- the registry -------------------------------------------------------------------------- */

typedef struct law_info {
  const char *name, *desc;
  int core, fixed;
  double re_max;
  double (*flow)(const mo_flow_law *r, double dp, double *g);
  double (*dp)(const mo_flow_law *r, double q);
  double (*slope)(const mo_flow_law *r, double q);
} law_info;

static const law_info laws[MO_LAW_COUNT] = {
#define MO_LAW_INFO(id, name, core, fixed, re_max, desc) {#name, desc, core, fixed, re_max, flow_##name, dp_##name, slope_##name},
    MO_LAW_LIST(MO_LAW_INFO)
#undef MO_LAW_INFO
};

static const char *const law_names[MO_LAW_COUNT + 1] = {
#define MO_LAW_NAME(id, name, core, fixed, re_max, desc) #name,
    MO_LAW_LIST(MO_LAW_NAME) NULL
#undef MO_LAW_NAME
};

static const char law_name_text[] =
#define MO_LAW_TEXT(id, name, core, fixed, re_max, desc) ", \"" #name "\""
    MO_LAW_LIST(MO_LAW_TEXT)
#undef MO_LAW_TEXT
    ;

static const law_info *info(mo_law law) { return law >= 0 && law < MO_LAW_COUNT ? &laws[law] : &laws[MO_LAW_NONE]; }

const char *mo_law_name(mo_law law) { return law >= 0 && law < MO_LAW_COUNT ? laws[law].name : "?"; }

int mo_law_parse(const char *name, mo_law *law) {
  for (int i = 0; i < MO_LAW_COUNT; ++i) {
    if (strcmp(name, laws[i].name) == 0) {
      *law = (mo_law)i;
      return 0;
    }
  }
  return -1;
}

const char *const *mo_law_name_list(void) { return law_names; }

const char *mo_law_names(void) { return law_name_text + 2; }

int mo_law_has_core(mo_law law) { return info(law)->core; }

int mo_law_fixed_friction(mo_law law) { return info(law)->fixed; }

double mo_law_re_max(mo_law law) { return info(law)->re_max; }

double mo_laminar_conductance(double d, double L, double mu) { return M_PI * pow(d, 4) / (128.0 * mu * L); }

mo_flow_law mo_flow_law_make(mo_law law, double d, double L, const mo_fluid *fluid, double dp0) {
  mo_flow_law r;
  memset(&r, 0, sizeof r);
  r.law = law;
  r.diameter = d;
  r.length = L;
  r.mu = fluid->viscosity;
  r.rho = fluid->density;
  if (law == MO_LAW_NONE) return r;
  r.G = mo_laminar_conductance(d, L, fluid->viscosity);
  r.K = 8.0 * fluid->density * fluid->friction_factor * L / (M_PI * M_PI * pow(d, 5));
  r.dp0 = dp0 > 0.0 ? dp0 : 0.0;
  r.s0 = r.dp0 > 0.0 ? sqrt(r.dp0 / r.K) / r.dp0 : 0.0;
  return r;
}

mo_flow_law mo_flow_law_at_density(const mo_flow_law *r, double rho) {
  mo_flow_law t = *r;
  if (r->law == MO_LAW_NONE || !(rho > 0.0)) return t;
  t.K = r->K * rho / r->rho;
  t.rho = rho;
  t.s0 = t.dp0 > 0.0 ? sqrt(t.dp0 / t.K) / t.dp0 : 0.0;
  return t;
}

int mo_flow_density_dependent(const mo_flow_law *r) { return r->law != MO_LAW_LAMINAR && r->law != MO_LAW_NONE; }

double mo_flow_by_law(const mo_flow_law *r, double dp, double *dq_ddp) { return info(r->law)->flow(r, dp, dq_ddp); }

double mo_flow_dp(const mo_flow_law *r, double q) { return info(r->law)->dp(r, q); }

double mo_flow_ddp_dq(const mo_flow_law *r, double q) { return info(r->law)->slope(r, q); }

double mo_flow_reynolds(const mo_flow_law *r, double q) {
  if (!(r->diameter > 0.0)) return 0.0;
  return 4.0 * r->rho * fabs(q) / (M_PI * r->mu * r->diameter);
}
