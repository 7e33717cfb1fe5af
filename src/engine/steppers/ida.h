/*
 * engine/steppers/ida.h: SUNDIALS IDA on the paper's DAE form.
 *
 * Unknowns: the dynamic volumes dv_i and the flows q_e of the active edges.
 * Residuals: F_i = dv_i' - sum_e s_ie q_e (paper Eq. 2, differential) and
 * F_e = dp_e(q_e) - (p_a - p_b) (paper Eq. 1, algebraic), solved by BDF with
 * a dense direct solver and the analytic Jacobian.  The local error test
 * covers the volumes only (IDASetSuppressAlg), as CVODE's does on the ODE
 * form; after a Newton failure near a Darcy flow reversal the stepper
 * restarts from the last good volumes with consistent flows (counted as a
 * restart; at most 100 per run).
 */
#ifndef MORPHO_STEP_IDA_H
#define MORPHO_STEP_IDA_H

#include "engine/steppers/stepper.h"

/** Make a stepper of this family for the model's method. */
int mo_stepper_make_ida(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err);

#endif
