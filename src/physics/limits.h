/*
 * physics/limits.h: the largest sizes of the physical inputs, SI units.
 *
 * Beyond these a number is no soft-actuator design but a slip (a unit, an
 * exponent), and left in it failed the solver at t = 0 (exit 1, not
 * located).  The loaders refuse it as bad input (exit 2) at its place: a
 * source's waveform (physics/waveform.c) and a curve file's rows
 * (physics/curve.c).  Tubes have their ranges in load/spec.h.
 */
#ifndef MORPHO_PHYSICS_LIMITS_H
#define MORPHO_PHYSICS_LIMITS_H

/**
 * Largest magnitude of a pressure, Pa: 1000 bar, some 300 times the supply
 * of any soft actuator here (0.3 MPa) and beyond any elastomer's burst.  A
 * waveform `high` of 1e300 Pa passed with a pressure-high warning, then
 * every method failed; so did a curve row of 1e300 kPa.
 */
#define MO_PRESSURE_MAX 1e8

/** Largest actuator volume in a curve table, m^3: 1 m^3, over 5e5 times NM-low's 1.75 ml range. */
#define MO_CURVE_VOLUME_MAX 1.0

/** Largest magnitude of a curvature in a curve table, 1/m: a bend radius of 1 um. */
#define MO_CURVATURE_MAX 1e6

#endif
