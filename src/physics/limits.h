/*
 * physics/limits.h: the sizes the physical inputs may have, SI units.
 *
 * Outside these a number is no soft-actuator design but a slip (a unit, an
 * exponent), and left in it failed the solver at t = 0 (exit 1, not
 * located).  The loaders refuse it as bad input (exit 2) at its place: a
 * restrictor's bore and length (load/spec.c), a source's waveform
 * (physics/waveform.c) and a curve file's rows (physics/curve.c).
 */
#ifndef MORPHO_PHYSICS_LIMITS_H
#define MORPHO_PHYSICS_LIMITS_H

/**
 * Narrowest and widest tube bore that a scene may give, m (bad input
 * outside).  Below 1 um the mean free path of air (68 nm at 1 atm) is over
 * 1/15 of the bore (Knudsen number > 0.07): the gas is no longer a
 * continuum and no tube law here describes it; a tube of 1 m bore is no
 * restrictor.  Between these and the plausible sizes of engine/check.h
 * (10 um to 50 mm) a scene runs with a bore-size warning.
 */
#define MO_TUBE_BORE_MIN 1e-6
#define MO_TUBE_BORE_MAX 1.0

/**
 * Shortest and longest tube that a scene may give, m (bad input outside):
 * from 1 um, a film of no extent (the stiff RC test's 25 um tube is well
 * above it), to 10 km, no bench network (above 100 m a scene runs with a
 * tube-length warning, engine/check.h).  The 1e-300 m of a slip gave a
 * finite conductance of 1e290 m^3/(s Pa) that no method could integrate
 * (the run failed, exit 1, not located).
 */
#define MO_TUBE_LENGTH_MIN 1e-6
#define MO_TUBE_LENGTH_MAX 1e4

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
