/*
 * fuzz_simulate.c: libFuzzer harness of the engine behind the loader.  Each
 * scene that loads and compiles (fuzz_scene.c's path) is simulated as a run
 * is (engine/trueperiod.h: the method fallback, a subharmonic's true
 * period), cut short to at most FUZZ_CYCLES cycles, FUZZ_SAMPLES timeseries
 * samples and FUZZ_WALL_S of wall time per simulation, then analysed into a
 * result.  Any input must end in MO_OK or in a status with a message: never
 * a crash, a leak, undefined behaviour or a hang.
 */
#include <stdint.h>
#include <stdlib.h>

#include "analysis/analysis.h"
#include "engine/data.h"
#include "engine/model.h"
#include "engine/trueperiod.h"
#include "load/scene.h"
#include "report/result.h"
#include "fuzz.h"

#define FUZZ_CYCLES 2          /* the periodic loop's first two cycles: every path but convergence's end */
#define FUZZ_SAMPLES 64        /* timeseries samples per period */
#define FUZZ_WALL_S 0.25       /* per simulation (MO_EWORK past it) */
#define FUZZ_MAX_ACTUATORS 64  /* larger networks only slow the search */

static void shorten(mo_spec *spec) {
  if (spec->sim.max_cycles > FUZZ_CYCLES) spec->sim.max_cycles = FUZZ_CYCLES;
  if (spec->sim.samples > FUZZ_SAMPLES) spec->sim.samples = FUZZ_SAMPLES;
}

/* A failure must say what failed. */
static void check_message(int st, const mo_error *err) {
  if (st != MO_OK && !err->msg[0]) abort();
}

static void analyse(const mo_model *m, mo_data *d) {
  mo_error err;
  mo_metrics *mt = NULL;
  int st = mo_metrics_compute_rows(m, d, 1, &mt, &err);
  check_message(st, &err);
  mo_result *r = NULL;
  if (st == MO_OK && (st = mo_result_make(m, d, mt, NULL, &r, &err)) == MO_OK) mo_result_free(r);
  check_message(st, &err);
  mo_metrics_free(mt);
}

static void simulate(mo_spec *spec) {
  mo_error err;
  mo_model *m = NULL;
  mo_data *d = NULL;
  if (mo_model_build(spec, MO_LEVEL_SCENE, &m, &err) != MO_OK) return;
  int st = mo_data_make(m, &d, &err);
  if (st == MO_OK) {
    d->wall_limit = FUZZ_WALL_S;
    st = mo_simulate_true_period(spec, &m, &d, &err);
    check_message(st, &err);
    if (st == MO_OK) analyse(m, d);
  }
  mo_data_free(d);
  mo_model_free(m);
}

static void shorten_and_simulate(mo_spec *spec) {
  if (spec->nact > FUZZ_MAX_ACTUATORS) return;
  shorten(spec);
  simulate(spec);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fuzz_with_spec(data, size, shorten_and_simulate);
  return 0;
}
