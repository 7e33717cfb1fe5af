/*
 * stepper.c: method dispatch (see engine/steppers/stepper.h).
 */
#include "engine/steppers/stepper.h"

#include "engine/steppers/method.h"
#include "engine/steppers/arkode.h"
#include "engine/steppers/cvode.h"
#include "engine/steppers/fixed.h"
#include "engine/steppers/gsl.h"
#include "engine/steppers/ida.h"

int mo_stepper_make(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err) {
  *out = NULL;
  switch (m->set.method) {
  case MO_METHOD_CVODE_BDF:
  case MO_METHOD_CVODE_BDF_DQ:
  case MO_METHOD_CVODE_ADAMS:
    return mo_stepper_make_cvode(m, d, out, err);
  case MO_METHOD_ARKODE_ERK:
  case MO_METHOD_ARKODE_DIRK:
    return mo_stepper_make_arkode(m, d, out, err);
  case MO_METHOD_IDA:
    return mo_stepper_make_ida(m, d, out, err);
  case MO_METHOD_GSL_RKF45:
  case MO_METHOD_GSL_RK8PD:
  case MO_METHOD_GSL_MSBDF:
  case MO_METHOD_GSL_BSIMP:
    return mo_stepper_make_gsl(m, d, out, err);
  case MO_METHOD_EULER:
  case MO_METHOD_RK4:
  case MO_METHOD_BEULER:
    return mo_stepper_make_fixed(m, d, out, err);
  }
  return mo_fail(err, MO_EINTERNAL, "unknown method id %d", m->set.method);
}

void mo_stepper_free(mo_stepper *s) {
  if (s) s->ops->free(s);
}
