/*
 * test_sens_fail.c: CVODE's sensitivities switched off after a monodromy
 * (engine/steppers/cvode.c, sens_off) when CVodeSensToggleOff fails.  This
 * program defines CVodeSensToggleOff itself, in front of the SUNDIALS
 * library's (called through dlsym(RTLD_NEXT)), failing with CV_MEM_NULL as
 * many times as asked.  Shooting on tests/data/rc-plateau.json with
 * cvode-bdf switches the sensitivities off after each of its monodromies:
 *   - a toggle that fails once is retried at the stepper's next use and
 *     succeeds: the run ends as one without a failure, bit for bit;
 *   - a toggle that always fails makes the run fail with MO_ESOLVER naming
 *     CVodeSensToggleOff, instead of integrating stale sensitivities on.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cvodes/cvodes.h>

#include "run/run.h"
#include "testscene.h"
#include "testutil.h"

static int fails_left; /* toggles still to fail (-1: all) */
static int toggles;    /* toggles asked for */

int CVodeSensToggleOff(void *mem) {
  static int (*real)(void *);
  toggles++;
  if (fails_left != 0) {
    if (fails_left > 0) fails_left--;
    return CV_MEM_NULL;
  }
  if (!real) *(void **)&real = dlsym(RTLD_NEXT, "CVodeSensToggleOff");
  return real ? real(mem) : CV_MEM_NULL;
}

/* rc-plateau shot with cvode-bdf, with `fails` toggles failing; its status and message. */
static int shoot(int fails, mo_run *r, mo_error *err) {
  memset(r, 0, sizeof *r);
  fails_left = fails;
  toggles = 0;
  mo_scene *sc = NULL;
  int st = mo_scene_load(test_source("tests/data/rc-plateau.json"), &sc, err);
  if (st == MO_OK && !test_has_simulate(sc)) st = mo_scene_set(sc, "simulate", "{}", err);
  if (st == MO_OK) st = mo_scene_set(sc, "simulate.periodic", "\"shoot\"", err);
  if (st == MO_OK) st = mo_scene_set(sc, "simulate.method", "\"cvode-bdf\"", err);
  if (st == MO_OK) st = mo_run_load_scene(r, sc, NULL, err);
  r->own_scene = 1;
  if (!r->scene) r->scene = sc;
  if (st == MO_OK) st = mo_run_exec(r, err);
  fails_left = 0;
  return st;
}

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

int main(void) {
  TEST_INIT();
  mo_run a, b, c;
  mo_error ea, eb, ec;
  int sa = shoot(0, &a, &ea);
  int na = toggles;
  int sb = shoot(1, &b, &eb);
  int sc = shoot(-1, &c, &ec);
  printf("toggles without failures %d; one failing: %s; all failing: %s\n", na, sb == MO_OK ? "ok" : eb.msg,
         sc == MO_OK ? "ok" : ec.msg);
  CHECK(sa == MO_OK && na > 0);
  CHECK(sb == MO_OK);
  if (sa == MO_OK && sb == MO_OK) {
    CHECK(a.data->stats.periodic_used == b.data->stats.periodic_used && a.data->stats.cycles == b.data->stats.cycles);
    CHECK(same_bits(a.data->stats.residual, b.data->stats.residual));
    for (int i = 0; i < a.model->nact; ++i) {
      CHECK(same_bits(a.metrics->act[i].stroke, b.metrics->act[i].stroke));
      CHECK(same_bits(a.metrics->act[i].t_rise, b.metrics->act[i].t_rise));
    }
  }
  CHECK(sc == MO_ESOLVER && strstr(ec.msg, "CVodeSensToggleOff") != NULL);
  mo_run_free(&a);
  mo_run_free(&b);
  mo_run_free(&c);
  TEST_MAIN_END();
}
