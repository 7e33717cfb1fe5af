/*
 * stepper.c: method dispatch (see morpho/stepper.h).
 */
#include "morpho/stepper.h"

#include "morpho/method.h"
#include "morpho/step_cvode.h"

int mo_stepper_make(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err) {
  *out = NULL;
  switch (m->set.method) {
  case MO_METHOD_CVODE_BDF:
  case MO_METHOD_CVODE_BDF_DQ:
  case MO_METHOD_CVODE_ADAMS:
    return mo_stepper_make_cvode(m, d, out, err);
  default:
    break;
  }
  return mo_fail(err, MO_EARG, "method %s is not available", mo_method_name(m->set.method));
}

void mo_stepper_free(mo_stepper *s) {
  if (s) s->ops->free(s);
}
