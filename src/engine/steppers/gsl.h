/*
 * engine/steppers/gsl.h: GSL odeiv2 steppers: rkf45, rk8pd (explicit), msbdf and bsimp (implicit,
 * analytic Jacobian), with gsl_odeiv2_evolve and the standard error control.
 * Dense output: cubic Hermite from the state and derivative at both ends of a
 * step; roots: sign changes of the branch-boundary functions between step
 * ends, located on that interpolant.
 */
#ifndef MORPHO_STEP_GSL_H
#define MORPHO_STEP_GSL_H

#include "engine/steppers/stepper.h"

/** Make a stepper of this family for the model's method. */
int mo_stepper_make_gsl(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err);

#endif
