/* kinematics.c: arc chains and the shoelace formula (see physics/kinematics.h). */
#include "physics/kinematics.h"

#include <math.h>

/* sin(x) / x from sin(x), by its series near 0. */
static double sinc_of(double x, double sin_x) {
  if (fabs(x) < 1e-4) {
    double x2 = x * x;
    return 1.0 - x2 / 6.0 + x2 * x2 / 120.0;
  }
  return sin_x / x;
}

double mo_sinc(double x) { return sinc_of(x, sin(x)); }

void mo_arc(double phi0, double kappa, double L, double *dx, double *dy, double *phi1) {
  double half = 0.5 * kappa * L, mid = phi0 + half;
  double s = sin(mid), c = cos(mid);
  /* a base segment (phi0 = 0) has mid == half: its sine serves the chord too
   * (the analysis evaluates this for every cilium at every sample) */
  double chord = L * sinc_of(half, mid == half ? s : sin(half));
  *dx = chord * s;
  *dy = chord * c;
  *phi1 = phi0 + kappa * L;
}

void mo_chain_tip(int nseg, const double *kappa, const double *len, double gap, double *x,
                  double *y) {
  double px = 0.0, py = 0.0, phi = 0.0;
  for (int i = 0; i < nseg; ++i) {
    if (i > 0 && gap > 0.0) {
      px += gap * sin(phi);
      py += gap * cos(phi);
    }
    double dx, dy;
    mo_arc(phi, kappa[i], len[i], &dx, &dy, &phi);
    px += dx;
    py += dy;
  }
  *x = px;
  *y = py;
}

double mo_arc_drop(double kappa, double L) {
  double dx, dy, phi;
  mo_arc(0.0, kappa, L, &dx, &dy, &phi);
  return L - dy;
}

double mo_shoelace(int n, const double *x, const double *y, int stride) {
  if (n < 3) return 0.0;
  /* relative to the first vertex, to limit cancellation */
  double x0 = x[0], y0 = y[0];
  double s = 0.0;
  for (int i = 1; i + 1 < n; ++i) {
    double xa = x[(long)i * stride] - x0, ya = y[(long)i * stride] - y0;
    double xb = x[(long)(i + 1) * stride] - x0, yb = y[(long)(i + 1) * stride] - y0;
    s += xa * yb - xb * ya;
  }
  return 0.5 * s;
}
