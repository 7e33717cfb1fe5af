/*
 * engine/steppers/cvode.h: SUNDIALS CVODES steppers (the CVODE integrator of
 * the CVODES package, used for its quadrature support).
 *
 * cvode-bdf     BDF orders 1-5, Newton iteration, dense or band direct
 *               linear solver, analytic Jacobian (engine/system.h).
 * cvode-bdf-dq  the same with CVODE's difference-quotient Jacobian.
 * cvode-adams   Adams-Moulton orders 1-12 with fixed-point (functional)
 *               iteration: the classic non-stiff pairing.
 * Roots: CVODE's root finding on the branch-boundary functions.
 * With simulate.mass_balance on, the volume supplied by the sources is a
 * CVODES quadrature (error-controlled, outside the Newton system); it costs
 * one more right-hand side per step, so it is off by default.
 */
#ifndef MORPHO_STEP_CVODE_H
#define MORPHO_STEP_CVODE_H

#include "engine/steppers/stepper.h"

/** Make a CVODE stepper for the model's method (one of the cvode-*). */
int mo_stepper_make_cvode(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err);

#endif
