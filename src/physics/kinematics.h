/*
 * physics/kinematics.h: planar constant-curvature kinematics and polygon area.
 *
 * A segment of length L and curvature kappa is a circular arc.  Its heading
 * phi is measured clockwise from +y (so positive curvature bends towards
 * +x); starting at heading phi0 its end is displaced by the chord
 *     dx = L sinc(kappa L / 2) sin(phi0 + kappa L / 2)
 *     dy = L sinc(kappa L / 2) cos(phi0 + kappa L / 2)
 * (sinc x = sin x / x), which is exact and smooth through kappa = 0, and
 * its end heading is phi0 + kappa L.  A cilium is a chain of such arcs from
 * a base clamped at the origin pointing up (+y), with an optional straight
 * rigid gap between segments.  Lengths in m, curvature in 1/m.
 */
#ifndef MORPHO_KINEMATICS_H
#define MORPHO_KINEMATICS_H

/** sin(x)/x, accurate near 0. */
double mo_sinc(double x);

/** Chord of an arc: end displacement (dx, dy) and end heading from phi0. */
void mo_arc(double phi0, double kappa, double L, double *dx, double *dy, double *phi1);

/**
 * Tip of a chain of nseg arcs (base at the origin pointing +y), with a rigid
 * straight gap between consecutive segments.
 */
void mo_chain_tip(int nseg, const double *kappa, const double *len, double gap, double *x,
                  double *y);

/** Vertical drop L - y_tip of a single arc clamped pointing up, m. */
double mo_arc_drop(double kappa, double L);

/**
 * Signed area of the closed polygon (x_i, y_i), i = 0..n-1 (the last vertex
 * joins the first): positive when traversed counter-clockwise (shoelace).
 */
double mo_shoelace(int n, const double *x, const double *y, int stride);

#endif
