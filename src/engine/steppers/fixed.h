/*
 * engine/steppers/fixed.h: Fixed-step steppers: explicit Euler, classical RK4 and backward Euler
 * with Newton (analytic Jacobian, dense LU), all at the step h =
 * settings.fixed_step (the last step of a segment is shortened to land on
 * its end).  Dense output and roots as for the GSL steppers.
 */
#ifndef MORPHO_STEP_FIXED_H
#define MORPHO_STEP_FIXED_H

#include "engine/steppers/stepper.h"

/** Make a stepper of this family for the model's method. */
int mo_stepper_make_fixed(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err);

#endif
