/* engine/trueperiod.c: simulate over the true period of a subharmonic (see engine/trueperiod.h). */
#include "engine/trueperiod.h"

#include "engine/fallback.h"

int mo_simulate_over_subharmonic(mo_spec *spec, mo_model **model, mo_data **data, mo_error *err) {
  int k = (*data)->stats.subharmonic;
  if (k < 2 || spec->sim.period_multiple > 1) return MO_OK;
  mo_model *m = NULL;
  spec->sim.period_multiple = k;
  int st = mo_model_rebuild(spec, *model, &m, err); /* a fallback's model keeps its method */
  spec->sim.period_multiple = 1;                    /* the spec stays the scene's */
  if (st != MO_OK) return st;
  mo_data *d = NULL;
  if ((st = mo_data_make(m, &d, err)) != MO_OK) {
    mo_model_free(m);
    return st;
  }
  mo_data_take_settings(d, *data);
  mo_data_free(*data);
  mo_model_free(*model);
  *data = d;
  *model = m;
  return mo_simulate(*model, *data, err);
}

int mo_simulate_true_period(mo_spec *spec, mo_model **model, mo_data **data, mo_error *err) {
  int st = mo_simulate_or_fall_back(spec, model, data, err);
  return st == MO_OK ? mo_simulate_over_subharmonic(spec, model, data, err) : st;
}
