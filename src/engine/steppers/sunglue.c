/* sunglue.c: callbacks shared by the SUNDIALS steppers (see engine/steppers/sunglue.h). */
#include "engine/steppers/sunglue.h"

#include <stdio.h>

#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "engine/steppers/method.h"
#include "engine/system.h"

int mo_sun_rhs(realtype t, N_Vector y, N_Vector ydot, void *data) {
  mo_data *d = data;
  return mo_system_rhs(d->model, d, t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
}

static void add_dense(void *ctx, int i, int j, double v) {
  SUNMatrix J = ctx;
  SM_ELEMENT_D(J, i, j) += v;
}

static void add_band(void *ctx, int i, int j, double v) {
  SUNMatrix J = ctx;
  SM_ELEMENT_B(J, i, j) += v;
}

int mo_sun_assemble(mo_data *d, double t, const double *y, SUNMatrix J) {
  if (SUNMatZero(J) != SUNMAT_SUCCESS) return -1;
  int band = SUNMatGetID(J) == SUNMATRIX_BAND;
  mo_system_jacobian(d->model, d, t, y, band ? add_band : add_dense, J);
  return 0;
}

int mo_sun_jac(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *data, N_Vector tmp1, N_Vector tmp2,
               N_Vector tmp3) {
  (void)fy;
  (void)tmp2;
  (void)tmp3;
  mo_data *d = data;
  /* refresh the edge slopes at (t, y): fy may come from another point */
  int r = mo_system_rhs(d->model, d, t, N_VGetArrayPointer(y), N_VGetArrayPointer(tmp1));
  if (r) return r;
  return mo_sun_assemble(d, t, N_VGetArrayPointer(y), J);
}

int mo_sun_roots(realtype t, N_Vector y, realtype *g, void *data) {
  (void)t;
  mo_data *d = data;
  mo_system_roots(d->model, d, N_VGetArrayPointer(y), g);
  return 0;
}

void mo_sun_errh(int code, const char *module, const char *function, char *msg, void *data) {
  mo_data *d = data;
  snprintf(d->solver_msg, sizeof d->solver_msg, "%s %s (%d): %s", module, function, code, msg);
}

int mo_sun_fail(const mo_data *d, int method, mo_error *err, int status, const char *what, double t) {
  return mo_fail(err, status, "method %s: %s at t = %.6g s%s%s", mo_method_name(method), what, t,
                 d->solver_msg[0] ? ": " : "", d->solver_msg);
}
