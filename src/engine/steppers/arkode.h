/*
 * engine/steppers/arkode.h: SUNDIALS ARKODE steppers.
 *
 * arkode-erk   ERKStep explicit Runge-Kutta, 4th order (ARKODE default table).
 * arkode-dirk  ARKStep fully implicit (ARKODE's default 4th-order table, the
 *              5-stage SDIRK 5-3-4), Newton, dense or band
 *              direct solver with the analytic Jacobian.
 */
#ifndef MORPHO_STEP_ARKODE_H
#define MORPHO_STEP_ARKODE_H

#include "engine/steppers/stepper.h"

/** Make a stepper of this family for the model's method. */
int mo_stepper_make_arkode(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err);

#endif
