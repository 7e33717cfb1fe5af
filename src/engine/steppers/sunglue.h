/*
 * engine/steppers/sunglue.h: what the SUNDIALS steppers (CVODE, ARKODE, IDA) share.
 *
 * Callbacks take the mo_data as user data.  The right-hand side and root
 * functions are those of engine/system.h; the Jacobian refreshes the edge
 * slopes at (t, y) and assembles df/dy into a dense or band SUNMatrix; the
 * error handler keeps SUNDIALS' last message in data->solver_msg so that a
 * failure can name it.  The signatures match CVRhsFn/ARKRhsFn,
 * CVLsJacFn/ARKLsJacFn, CVRootFn/ARKRootFn and the *ErrHandlerFn types.
 */
#ifndef MORPHO_SUNGLUE_H
#define MORPHO_SUNGLUE_H

#include <nvector/nvector_serial.h>
#include <sundials/sundials_matrix.h>

#include "engine/data.h"
#include "base/error.h"

/** f(t, y) into ydot (user data: the mo_data). */
int mo_sun_rhs(realtype t, N_Vector y, N_Vector ydot, void *data);

/** df/dy at (t, y) into J, dense or band; tmp1 receives f (the other temporaries are unused). */
int mo_sun_jac(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *data, N_Vector tmp1, N_Vector tmp2,
               N_Vector tmp3);

/** Assemble df/dy into J from the edge slopes of the last right-hand side. */
int mo_sun_assemble(mo_data *d, double t, const double *y, SUNMatrix J);

/** The branch-boundary root functions at y. */
int mo_sun_roots(realtype t, N_Vector y, realtype *g, void *data);

/** Keep SUNDIALS' message in data->solver_msg. */
void mo_sun_errh(int code, const char *module, const char *function, char *msg, void *data);

/** "method NAME: what at t = ... s: <SUNDIALS' message>" with status. */
int mo_sun_fail(const mo_data *d, int method, mo_error *err, int status, const char *what, double t);

#endif
