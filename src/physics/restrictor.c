/*
 * restrictor.c: restrictor flow laws (equations in physics/restrictor.h).
 */
#include "physics/restrictor.h"

#include <math.h>
#include <string.h>

mo_fluid mo_fluid_default(void) {
  mo_fluid f = {1.81e-5, 1.78, 0.04};
  return f;
}

const char *mo_law_name(mo_law law) {
  switch (law) {
  case MO_LAW_NONE: return "none";
  case MO_LAW_LAMINAR: return "laminar";
  case MO_LAW_DARCY: return "darcy";
  case MO_LAW_REGIME: return "regime";
  }
  return "?";
}

int mo_law_parse(const char *name, mo_law *law) {
  static const mo_law all[] = {MO_LAW_NONE, MO_LAW_LAMINAR, MO_LAW_DARCY, MO_LAW_REGIME};
  for (size_t i = 0; i < sizeof all / sizeof all[0]; ++i) {
    if (strcmp(name, mo_law_name(all[i])) == 0) {
      *law = all[i];
      return 0;
    }
  }
  return -1;
}

mo_flow_law mo_flow_law_make(mo_law law, double d, double L, const mo_fluid *fluid, double dp0) {
  mo_flow_law r;
  memset(&r, 0, sizeof r);
  r.law = law;
  r.diameter = d;
  r.length = L;
  r.mu = fluid->viscosity;
  r.rho = fluid->density;
  if (law == MO_LAW_NONE) return r;
  r.G = M_PI * pow(d, 4) / (128.0 * fluid->viscosity * L);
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

/* Regime law, friction factor: 64/Re (laminar), Blasius (turbulent), and a
 * smoothstep blend for 2300 < Re < 4000.  At Re -> 0 the laminar branch
 * makes dp linear in q, so the law needs no regularisation. */
double mo_regime_friction(double Re) {
  const double r1 = 2300.0, r2 = 4000.0;
  if (Re <= r1) return 64.0 / (Re > 0.0 ? Re : 1e-300);
  double ft = 0.316 * pow(Re, -0.25);
  if (Re >= r2) return ft;
  double fl = 64.0 / Re;
  double x = (Re - r1) / (r2 - r1);
  double w = x * x * (3.0 - 2.0 * x);
  return (1.0 - w) * fl + w * ft;
}

/* Regime law, pressure drop and its slope for a flow magnitude q >= 0:
 * dp = f(Re) rho L u^2 / (2 d) with u = 4 q / (pi d^2). */
static double regime_dp(const mo_flow_law *r, double q, double *ddp_dq) {
  double A = M_PI * r->diameter * r->diameter / 4.0;
  double Re = r->rho * (q / A) * r->diameter / r->mu;
  if (Re <= 2300.0) {
    double R = 1.0 / r->G;
    if (ddp_dq) *ddp_dq = R;
    return R * q;
  }
  double c = r->rho * r->length / (2.0 * r->diameter * A * A);
  double f = mo_regime_friction(Re);
  if (ddp_dq) {
    double h = 1e-6 * Re;
    double df = (mo_regime_friction(Re + h) - mo_regime_friction(Re - h)) / (2.0 * h);
    double dRe_dq = Re / q;
    *ddp_dq = c * (2.0 * f * q + df * dRe_dq * q * q);
  }
  return c * f * q * q;
}

double mo_flow_dp(const mo_flow_law *r, double q) {
  double a = fabs(q), s = q < 0.0 ? -1.0 : 1.0;
  switch (r->law) {
  case MO_LAW_NONE: return 0.0;
  case MO_LAW_LAMINAR: return q / r->G;
  case MO_LAW_DARCY: {
    double q0 = r->s0 * r->dp0;
    if (a >= q0) return s * r->K * a * a;
    /* invert the core cubic q = s0 dp (5/4 - dp^2/(4 dp0^2)) by Newton */
    double dp = a / (1.25 * r->s0);
    for (int it = 0; it < 60; ++it) {
      double f = r->s0 * dp * (1.25 - dp * dp / (4.0 * r->dp0 * r->dp0)) - a;
      double d = r->s0 * (1.25 - 0.75 * dp * dp / (r->dp0 * r->dp0));
      double step = f / d;
      dp -= step;
      if (fabs(step) <= 1e-15 * r->dp0) break;
    }
    return s * dp;
  }
  case MO_LAW_REGIME: return s * regime_dp(r, a, NULL);
  }
  return 0.0;
}

double mo_flow(const mo_flow_law *r, double dp, double *dq_ddp) {
  double a = fabs(dp), s = dp < 0.0 ? -1.0 : 1.0;
  switch (r->law) {
  case MO_LAW_NONE:
    if (dq_ddp) *dq_ddp = 0.0;
    return 0.0;
  case MO_LAW_LAMINAR:
    if (dq_ddp) *dq_ddp = r->G;
    return r->G * dp;
  case MO_LAW_DARCY:
    if (a < r->dp0) {
      double x2 = dp * dp / (r->dp0 * r->dp0);
      if (dq_ddp) *dq_ddp = r->s0 * (1.25 - 0.75 * x2);
      return r->s0 * dp * (1.25 - 0.25 * x2);
    } else {
      double q = sqrt(a / r->K);
      if (dq_ddp) *dq_ddp = q / (2.0 * a);
      return s * q;
    }
  case MO_LAW_REGIME: {
    /* laminar guess, then Newton on the monotone dp(q) = a */
    double q = r->G * a;
    double qlam_max = 2300.0 * M_PI * r->diameter * r->mu / (4.0 * r->rho);
    if (q > qlam_max) {
      q = sqrt(a / r->K);
      if (q < qlam_max) q = qlam_max;
      for (int it = 0; it < 100; ++it) {
        double d;
        double f = regime_dp(r, q, &d) - a;
        double step = f / d;
        double qn = q - step;
        if (qn <= 0.5 * q) qn = 0.5 * q;
        if (fabs(qn - q) <= 1e-14 * q) {
          q = qn;
          break;
        }
        q = qn;
      }
    }
    if (dq_ddp) {
      double d;
      regime_dp(r, q, &d);
      *dq_ddp = 1.0 / d;
    }
    return s * q;
  }
  }
  if (dq_ddp) *dq_ddp = 0.0;
  return 0.0;
}

double mo_flow_reynolds(const mo_flow_law *r, double q) {
  if (!(r->diameter > 0.0)) return 0.0;
  return 4.0 * r->rho * fabs(q) / (M_PI * r->mu * r->diameter);
}
