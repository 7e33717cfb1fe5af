/*
 * test_kinematics.c: constant-curvature arcs, chains and the shoelace area
 * (physics/kinematics.h).
 */
#include <stdio.h>

#include "physics/kinematics.h"
#include "testutil.h"

/* Closed forms of one arc from heading 0 (pointing +y, bending to +x for
 * kappa > 0): x = (1 - cos kL)/k, y = sin(kL)/k.  The library's chord form
 * L sinc(kL/2) (sin, cos)(kL/2) is the same by the half-angle identities;
 * agreement up to rounding: 1e-14 relative to L. */
static void test_single_arc(void) {
  const double Ls[] = {0.04, 0.013};
  const double ks[] = {0.5, 10.0, 25.0, 60.0, -25.0, -100.0};
  for (size_t i = 0; i < sizeof Ls / sizeof Ls[0]; ++i) {
    for (size_t j = 0; j < sizeof ks / sizeof ks[0]; ++j) {
      double Lx = Ls[i], k = ks[j], dx, dy, phi;
      mo_arc(0.0, k, Lx, &dx, &dy, &phi);
      CHECK_CLOSE(dx, (1.0 - cos(k * Lx)) / k, 0.0, 1e-14 * Lx);
      CHECK_CLOSE(dy, sin(k * Lx) / k, 0.0, 1e-14 * Lx);
      CHECK_CLOSE(phi, k * Lx, 1e-15, 0.0);
      /* the chord length is 2 sin(kL/2)/k */
      CHECK_CLOSE(hypot(dx, dy), fabs(2.0 * sin(0.5 * k * Lx) / k), 0.0, 1e-14 * Lx);
      /* drop = L - y_tip */
      CHECK_CLOSE(mo_arc_drop(k, Lx), Lx - sin(k * Lx) / k, 0.0, 1e-14 * Lx);
    }
  }
  /* a semicircle (kL = pi) ends at (2/k, 0), heading pi (pointing down) */
  {
    double k = 50.0, Lx = M_PI / k, dx, dy, phi;
    mo_arc(0.0, k, Lx, &dx, &dy, &phi);
    CHECK_CLOSE(dx, 2.0 / k, 1e-14, 0.0);
    CHECK_CLOSE(dy, 0.0, 0.0, 1e-15 * Lx);
    CHECK_CLOSE(phi, M_PI, 1e-15, 0.0);
    CHECK_CLOSE(mo_arc_drop(k, Lx), Lx, 1e-14, 0.0);
  }
  /* a full circle (kL = 2 pi) returns to the origin */
  {
    double k = 40.0, Lx = 2.0 * M_PI / k, dx, dy, phi;
    mo_arc(0.0, k, Lx, &dx, &dy, &phi);
    CHECK_CLOSE(dx, 0.0, 0.0, 1e-15);
    CHECK_CLOSE(dy, 0.0, 0.0, 1e-15);
  }
  /* a nonzero start heading rotates the chord (clockwise from +y):
   * heading pi/2 points +x, so a straight segment goes along +x */
  {
    double dx, dy, phi;
    mo_arc(M_PI / 2, 0.0, 0.03, &dx, &dy, &phi);
    CHECK_CLOSE(dx, 0.03, 1e-15, 0.0);
    CHECK_CLOSE(dy, 0.0, 0.0, 1e-17);
    CHECK(phi == M_PI / 2);
    /* an arc from heading phi0 is the heading-0 arc rotated by phi0 */
    double k = 30.0, Lx = 0.04, phi0 = 0.7, ax, ay, bx, by, p1, p2;
    mo_arc(0.0, k, Lx, &ax, &ay, &p1);
    mo_arc(phi0, k, Lx, &bx, &by, &p2);
    /* clockwise rotation by phi0: (x, y) -> (x cos + y sin, -x sin + y cos) */
    CHECK_CLOSE(bx, ax * cos(phi0) + ay * sin(phi0), 0.0, 1e-14 * Lx);
    CHECK_CLOSE(by, -ax * sin(phi0) + ay * cos(phi0), 0.0, 1e-14 * Lx);
    CHECK_CLOSE(p2, phi0 + k * Lx, 1e-15, 0.0);
  }
}

static void test_chain(void) {
  /* straight chain: tip at (0, sum of lengths + gaps), exact up to the
   * rounding of the sums: 1e-15 relative */
  {
    const double k[3] = {0.0, 0.0, 0.0}, len[3] = {0.04, 0.03, 0.02};
    double x, y;
    mo_chain_tip(3, k, len, 0.005, &x, &y);
    CHECK(x == 0.0);
    CHECK_CLOSE(y, 0.04 + 0.03 + 0.02 + 2 * 0.005, 1e-15, 0.0);
    mo_chain_tip(3, k, len, 0.0, &x, &y);
    CHECK(x == 0.0);
    CHECK_CLOSE(y, 0.09, 1e-15, 0.0);
    mo_chain_tip(1, k, len, 0.005, &x, &y); /* no gap after a single segment */
    CHECK_CLOSE(y, 0.04, 1e-15, 0.0);
    mo_chain_tip(0, k, len, 0.005, &x, &y); /* empty chain: the base */
    CHECK(x == 0.0 && y == 0.0);
  }
  /* one segment: the chain is mo_arc from heading 0 */
  {
    const double k[1] = {22.0}, len[1] = {0.04};
    double x, y, dx, dy, phi;
    mo_chain_tip(1, k, len, 0.01, &x, &y);
    mo_arc(0.0, 22.0, 0.04, &dx, &dy, &phi);
    CHECK(x == dx && y == dy);
  }
  /* two segments of opposite curvature and equal length: an S whose second
   * half is the first half translated (point symmetry about the joint):
   * tip = 2 (x1, y1), final heading 0.  With a gap g the joint is followed
   * by a straight piece along the joint heading kL.  Rounding: 1e-14 L. */
  {
    double kk = 25.0, Lx = 0.04, g = 0.006;
    const double k[2] = {kk, -kk}, len[2] = {Lx, Lx};
    double x1 = (1.0 - cos(kk * Lx)) / kk, y1 = sin(kk * Lx) / kk, x, y;
    mo_chain_tip(2, k, len, 0.0, &x, &y);
    CHECK_CLOSE(x, 2.0 * x1, 0.0, 1e-14 * Lx);
    CHECK_CLOSE(y, 2.0 * y1, 0.0, 1e-14 * Lx);
    mo_chain_tip(2, k, len, g, &x, &y);
    CHECK_CLOSE(x, 2.0 * x1 + g * sin(kk * Lx), 0.0, 1e-14 * Lx);
    CHECK_CLOSE(y, 2.0 * y1 + g * cos(kk * Lx), 0.0, 1e-14 * Lx);
    /* mirror image: curvatures negated -> x negated */
    const double km[2] = {-kk, kk};
    double xm, ym;
    mo_chain_tip(2, km, len, g, &xm, &ym);
    CHECK_CLOSE(xm, -x, 0.0, 1e-15 * Lx);
    CHECK_CLOSE(ym, y, 0.0, 1e-15 * Lx);
  }
  /* two segments of the same curvature = one arc of twice the length */
  {
    const double k[2] = {15.0, 15.0}, len[2] = {0.03, 0.05};
    double x, y, dx, dy, phi;
    mo_chain_tip(2, k, len, 0.0, &x, &y);
    mo_arc(0.0, 15.0, 0.08, &dx, &dy, &phi);
    CHECK_CLOSE(x, dx, 0.0, 1e-14 * 0.08);
    CHECK_CLOSE(y, dy, 0.0, 1e-14 * 0.08);
  }
}

static void test_small_curvature(void) {
  /* sinc: exactly 1 at 0, even, matches sin(x)/x (which is accurate in
   * double for every x != 0) to 2 ulp on both sides of the series switch */
  CHECK(mo_sinc(0.0) == 1.0);
  const double xs[] = {1e-300, 1e-12, 1e-8, 1e-5, 9.999e-5, 1e-4, 1.0001e-4, 1e-3, 0.5, 2.0, 10.0};
  for (size_t i = 0; i < sizeof xs / sizeof xs[0]; ++i) {
    double x = xs[i];
    CHECK_CLOSE(mo_sinc(x), sin(x) / x, 4.5e-16, 0.0);
    CHECK(mo_sinc(-x) == mo_sinc(x));
  }
  /* continuity through the switch at 1e-4: values a hair apart agree to
   * 1e-15 (the true function changes by ~1e-20 there) */
  CHECK_CLOSE(mo_sinc(1e-4 * (1.0 - 1e-12)), mo_sinc(1e-4 * (1.0 + 1e-12)), 1e-15, 0.0);
  CHECK_CLOSE(mo_sinc(M_PI), 0.0, 0.0, 1e-16);

  /* arcs through kappa -> 0: continuous, approaching the straight segment
   * with x ~ kL^2/2, drop ~ k^2 L^3 / 6 */
  double Lx = 0.04, dx0, dy0, phi0;
  mo_arc(0.0, 0.0, Lx, &dx0, &dy0, &phi0);
  CHECK(dx0 == 0.0 && dy0 == Lx && phi0 == 0.0);
  CHECK(mo_arc_drop(0.0, Lx) == 0.0);
  const double ks[] = {1e-12, 1e-9, 1e-6, 1e-3, -1e-6};
  for (size_t i = 0; i < sizeof ks / sizeof ks[0]; ++i) {
    double k = ks[i], dx, dy, phi;
    mo_arc(0.0, k, Lx, &dx, &dy, &phi);
    /* x = (1 - cos kL)/k = k L^2/2 (1 - (kL)^2/12 + ...): relative 1e-7 at
     * kL = 4e-5 covers the series' next term and rounding */
    CHECK_CLOSE(dx, 0.5 * k * Lx * Lx, 1e-7, 0.0);
    /* y = L (1 - (kL)^2/6 + ...): within 1e-15 L of L for these kL */
    CHECK_CLOSE(dy, Lx * (1.0 - (k * Lx) * (k * Lx) / 6.0), 1e-15, 0.0);
    CHECK(!isnan(dx) && !isnan(dy));
  }
  /* drop for small curvature: k^2 L^3/6 (next term (kL)^2/20 relative,
   * 8e-11 here; L - y loses ~eps L absolute = 9e-18 of ~1e-11: 1e-5) */
  CHECK_CLOSE(mo_arc_drop(1e-3, Lx), 1e-6 * Lx * Lx * Lx / 6.0, 1e-5, 0.0);
  CHECK(mo_arc_drop(1e-3, Lx) > 0.0);
  CHECK(mo_arc_drop(-1e-3, Lx) == mo_arc_drop(1e-3, Lx));
}

static void test_shoelace(void) {
  /* unit square: counter-clockwise +1, clockwise -1 (exact) */
  const double sx[4] = {0, 1, 1, 0}, sy[4] = {0, 0, 1, 1};
  CHECK(mo_shoelace(4, sx, sy, 1) == 1.0);
  const double cx[4] = {0, 0, 1, 1}, cy[4] = {0, 1, 1, 0};
  CHECK(mo_shoelace(4, cx, cy, 1) == -1.0);
  /* a starting vertex other than the first changes nothing */
  const double rx[4] = {1, 1, 0, 0}, ry[4] = {0, 1, 1, 0};
  CHECK(mo_shoelace(4, rx, ry, 1) == 1.0);
  /* right triangle with legs 4 and 3: area 6 */
  const double tx[3] = {0, 4, 0}, ty[3] = {0, 0, 3};
  CHECK(mo_shoelace(3, tx, ty, 1) == 6.0);
  const double tx2[3] = {0, 0, 4}, ty2[3] = {0, 3, 0};
  CHECK(mo_shoelace(3, tx2, ty2, 1) == -6.0);
  /* degenerate inputs */
  CHECK(mo_shoelace(2, tx, ty, 1) == 0.0);
  CHECK(mo_shoelace(0, tx, ty, 1) == 0.0);
  const double lx[3] = {0, 1, 2}, ly[3] = {0, 1, 2}; /* collinear */
  CHECK(mo_shoelace(3, lx, ly, 1) == 0.0);

  /* a regular hexagon of circumradius 1 mm translated 1 km from the origin:
   * area 3 sqrt(3)/2 r^2 = 2.598e-6 m^2.  A naive shoelace would lose it to
   * cancellation (terms ~1e6 m^2, eps 2e-16 -> errors ~1e-10 m^2, i.e.
   * ~1e-4 relative); relative to the first vertex the coordinates are
   * exact to ~1e3 eps = 2e-13 m on 1e-3 m: 1e-8 relative. */
  {
    double hx[6], hy[6], r = 1e-3;
    for (int i = 0; i < 6; ++i) {
      hx[i] = 1e3 + r * cos(M_PI / 3 * i);
      hy[i] = -2e3 + r * sin(M_PI / 3 * i);
    }
    double want = 1.5 * sqrt(3.0) * r * r;
    CHECK_CLOSE(mo_shoelace(6, hx, hy, 1), want, 1e-8, 0.0);
    /* integer polygon far away: exactly representable differences */
    const double fx[4] = {1e8, 1e8 + 3, 1e8 + 3, 1e8}, fy[4] = {1e8, 1e8, 1e8 + 2, 1e8 + 2};
    CHECK(mo_shoelace(4, fx, fy, 1) == 6.0);
  }
  /* stride: interleaved (x, y) pairs, and every other row of a table */
  {
    const double xy[8] = {0, 0, 1, 0, 1, 1, 0, 1};
    CHECK(mo_shoelace(4, xy, xy + 1, 2) == 1.0);
    /* rows of (x, y, junk): stride 3 */
    const double t3[12] = {0, 0, 99, 4, 0, -99, 4, 3, 99, 0, 3, -99};
    CHECK(mo_shoelace(4, t3, t3 + 1, 3) == 12.0);
  }
  /* a polygon of 720 points on a
   * circle of radius 2 cm -> pi r^2 to O((2 pi / 720)^2 / 6) = 1.3e-5 */
  {
    enum { NP = 720 };
    static double px[NP], py[NP];
    double r = 0.02;
    for (int i = 0; i < NP; ++i) {
      px[i] = r * cos(2.0 * M_PI * i / NP);
      py[i] = r * sin(2.0 * M_PI * i / NP);
    }
    double a = mo_shoelace(NP, px, py, 1);
    double exact = 0.5 * NP * r * r * sin(2.0 * M_PI / NP); /* inscribed polygon */
    CHECK_CLOSE(a, exact, 1e-13, 0.0);
    CHECK_CLOSE(a, M_PI * r * r, 2e-5, 0.0);
  }
}

int main(void) {
  TEST_INIT();
  test_single_arc();
  test_chain();
  test_small_curvature();
  test_shoelace();
  TEST_MAIN_END();
}
