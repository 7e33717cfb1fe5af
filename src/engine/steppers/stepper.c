/*
 * engine/steppers/stepper.c: method dispatch (see engine/steppers/stepper.h):
 * each method of the registry is made by its family's maker.
 */
#include "engine/steppers/stepper.h"

#include "engine/steppers/arkode.h"
#include "engine/steppers/cvode.h"
#include "engine/steppers/fixed.h"
#include "engine/steppers/gsl.h"
#include "engine/steppers/ida.h"
#include "engine/steppers/method.h"

typedef int (*stepper_maker)(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err);

static const stepper_maker makers[MO_METHOD_COUNT] = {
#define MO_METHOD_MAKER(id, name, family, adaptive, implicit, desc) mo_stepper_make_##family,
    MO_METHOD_LIST(MO_METHOD_MAKER)
#undef MO_METHOD_MAKER
};

int mo_stepper_make(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err) {
  *out = NULL;
  if (m->set.method < 0 || m->set.method >= MO_METHOD_COUNT)
    return mo_fail(err, MO_EINTERNAL, "unknown method id %d", m->set.method);
  return makers[m->set.method](m, d, out, err);
}

void mo_stepper_free(mo_stepper *s) {
  if (s) s->ops->free(s);
}
