/* step_gsl.c: placeholder until the gsl steppers land (see morpho/step_gsl.h). */
#include "morpho/step_gsl.h"

#include "morpho/method.h"

int mo_stepper_make_gsl(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err) {
  (void)d;
  *out = NULL;
  return mo_fail(err, MO_EARG, "method %s is not available yet", mo_method_name(m->set.method));
}
