/* engine/fallback.c: "method": "auto" again with its fallback method (see engine/fallback.h). */
#include "engine/fallback.h"

#include <stdio.h>
#include <string.h>

#include "engine/check.h"
#include "engine/steppers/choose.h"
#include "engine/steppers/method.h"

static int falls_back(const mo_model *m, int st) {
  return st == MO_ESOLVER && m->set.method_auto && m->set.method_failed < 0 && m->set.method != MO_AUTO_FALLBACK_METHOD &&
         m->ndyn > 0 && m->ndyn <= MO_AUTO_FALLBACK_MAX_N;
}

/* spec compiled at level with the method named (NULL: the spec's own), through a shallow copy that names it. */
static int build_with(const mo_spec *spec, int level, const char *method, mo_model **out, mo_error *err) {
  if (!method) return mo_model_build(spec, level, out, err);
  mo_spec named = *spec;
  snprintf(named.sim.method, sizeof named.sim.method, "%s", method);
  return mo_model_build(&named, level, out, err);
}

/* The fallback's own step budget per cycle (choose.h), over the model's drive periods as max_steps is. */
static void budget_fallback(mo_model *m) {
  long cap = (long)MO_AUTO_FALLBACK_MAX_STEPS * m->period_multiple;
  if (cap < m->set.max_steps) m->set.max_steps = (int)cap;
}

/* The fallback's model m takes the choice of first (or of the model it is rebuilt like), says what failed
 * and gets the fallback's step budget. */
static int mark_fallback(mo_model *m, const mo_settings *first, int failed, const char *failure, mo_error *err) {
  mo_settings *s = &m->set;
  budget_fallback(m);
  s->method_auto = 1;
  s->method_lambda = first->method_lambda;
  s->method_nstab = first->method_nstab;
  s->method_cycles = first->method_cycles;
  s->method_lambda_min = first->method_lambda_min;
  snprintf(s->method_why, sizeof s->method_why, "%s", first->method_why);
  s->method_failed = failed;
  snprintf(s->method_failure, sizeof s->method_failure, "%s", failure);
  if (mo_warn(&m->warn, MO_CHECK_METHOD_FALLBACK, "",
              "method \"auto\" chose %s, which failed (%s); the results are %s's, its fallback for networks of up to %d states",
              mo_method_name(failed), failure, mo_method_name(s->method), MO_AUTO_FALLBACK_MAX_N) != 0)
    return mo_fail(err, MO_ENOMEM, "out of memory");
  return MO_OK;
}

int mo_model_rebuild(const mo_spec *spec, const mo_model *like, mo_model **out, mo_error *err) {
  const mo_settings *ls = &like->set;
  int fell_back = ls->method_failed >= 0;
  int st = build_with(spec, ls->model_level, fell_back ? mo_method_name(ls->method) : NULL, out, err);
  if (st == MO_OK && fell_back) st = mark_fallback(*out, ls, ls->method_failed, ls->method_failure, err);
  if (st != MO_OK) {
    mo_model_free(*out);
    *out = NULL;
  }
  return st;
}

/* The fallback's model and data in place of *model and *data (freed); MO_OK, or the error that kept them. */
static int swap_in_fallback(const mo_spec *spec, mo_model **model, mo_data **data, const char *failure, mo_error *err) {
  mo_model *m = NULL;
  mo_data *d = NULL;
  int st = build_with(spec, (*model)->set.model_level, mo_method_name(MO_AUTO_FALLBACK_METHOD), &m, err);
  if (st == MO_OK) st = mark_fallback(m, &(*model)->set, (*model)->set.method, failure, err);
  if (st == MO_OK) st = mo_data_make(m, &d, err);
  if (st != MO_OK) {
    mo_model_free(m);
    return st;
  }
  mo_data_take_settings(d, *data);
  mo_data_free(*data);
  mo_model_free(*model);
  *data = d;
  *model = m;
  return MO_OK;
}

int mo_simulate_or_fall_back(const mo_spec *spec, mo_model **model, mo_data **data, mo_error *err) {
  mo_error first;
  int st = mo_simulate(*model, *data, &first);
  if (!falls_back(*model, st)) {
    if (st != MO_OK && err) *err = first;
    return st;
  }
  const char *chosen = mo_method_name((*model)->set.method);
  mo_error e2;
  if (swap_in_fallback(spec, model, data, first.msg, &e2) != MO_OK) {
    if (err) *err = first; /* the first failure stands */
    return st;
  }
  st = mo_simulate(*model, *data, &e2);
  int budgeted = spec->sim.max_steps > MO_AUTO_FALLBACK_MAX_STEPS; /* the budget, not the scene's max_steps, bounded it */
  if (st == MO_EWORK && budgeted && !mo_data_past_wall_limit(*data))
    mo_fail(err, st, "%s (method \"auto\" ran %s, within its budget of %d steps a cycle, after %s had failed: %s; naming "
                     "the method gives it the scene's max_steps)",
            e2.msg, mo_method_name(MO_AUTO_FALLBACK_METHOD), MO_AUTO_FALLBACK_MAX_STEPS, chosen, first.msg);
  else if (st != MO_OK)
    mo_fail(err, st, "%s (method \"auto\" ran %s after %s had failed: %s)", e2.msg, mo_method_name(MO_AUTO_FALLBACK_METHOD),
            chosen, first.msg);
  return st;
}
