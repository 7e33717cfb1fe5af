/*
 * test_quasistatic.c: branch tracking of pressure-controlled actuators.
 *
 * Under a piecewise-linear pressure the snap times are exact: an NM-low
 * (peak 215 kPa, valley 135 kPa) and an NM-high (250 / 95 kPa) driven at
 * 7 kPa/s up to 310 kPa and 3 kPa/s down, delayed by 2 s, snap at
 *   t_up = 2 + p_peak / 7000,   t_down = 2 + 310000/7000 + (310000 - p_valley) / 3000
 * in every cycle.  Asserted to 1e-12 relative (floating-point evaluation of
 * the same formula; an output-grid resolution would be ~0.06 s).  The
 * volumes before and after are on the right branches at the snap pressure.
 * A plateau exactly at the peak does not snap; 1 kPa above it does.
 */
#include <math.h>
#include <stdio.h>

#include "run/run.h"
#include "engine/sim.h"
#include "testutil.h"

static const char *data(const char *name) { return test_source("tests/data/%s", name); }

static void check_snaps(const mo_run *r, int a, double peak, double valley) {
  double T = r->model->period;
  double t_up = 2.0 + peak / 7000.0, t_down = 2.0 + 310000.0 / 7000.0 + (310000.0 - valley) / 3000.0;
  t_up = fmod(t_up, T);
  t_down = fmod(t_down, T);
  int nup = 0, ndown = 0;
  const mo_curve *c = r->model->act[a].curve;
  for (int s = 0; s < r->data->nsnap; ++s) {
    const mo_snap *x = &r->data->snaps[s];
    if (x->act != a) continue;
    CHECK(!x->dynamic);
    double p, pa;
    mo_curve_pressure(c, NULL, x->v_before, &p, NULL);
    mo_curve_pressure(c, NULL, x->v_after, &pa, NULL);
    if (x->dir > 0) {
      ++nup;
      CHECK_CLOSE(x->t, t_up, 1e-12, 0.0);
      CHECK_CLOSE(x->p, peak, 1e-12, 0.0);
      CHECK(x->from == 0 && x->to == 1);
      CHECK_CLOSE(p, peak, 1e-9, 0.0);
      CHECK_CLOSE(pa, peak, 1e-9, 0.0);
      CHECK(x->v_after > c->branch[1].v_lo); /* landed on the upper branch */
    } else {
      ++ndown;
      CHECK_CLOSE(x->t, t_down, 1e-12, 0.0);
      CHECK_CLOSE(x->p, valley, 1e-12, 0.0);
      CHECK(x->from == 1 && x->to == 0);
      CHECK_CLOSE(pa, valley, 1e-9, 0.0);
      CHECK(x->v_after < c->branch[0].v_hi);
    }
    printf("actuator %d: %s snap at t = %.15g s (exact %.15g)\n", a, x->dir > 0 ? "up" : "down", x->t,
           x->dir > 0 ? t_up : t_down);
  }
  CHECK(nup == 1);
  CHECK(ndown == 1);
}

static void triangle(void) {
  mo_run r;
  mo_error err;
  mo_run_opts o = mo_run_opts_default();
  int st = mo_run_load(&r, data("qs-triangle.json"), &o, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) CHECK_OK(st = mo_run_exec(&r, &err), err);
  if (st == MO_OK) {
    CHECK(r.model->npc == 2 && r.model->ndyn == 0);
    CHECK(r.data->stats.converged);
    check_snaps(&r, 0, 215e3, 135e3);
    check_snaps(&r, 1, 250e3, 95e3);
    /* the volume follows p(v) = P on the current branch between snaps */
    const mo_trace *tr = &r.data->trace;
    for (int i = 0; i < tr->n; i += 97) {
      if (tr->flag[i] & MO_SAMPLE_SNAP) continue;
      double p;
      mo_curve_pressure(r.model->act[0].curve, NULL, tr->v[(size_t)i * 2], &p, NULL);
      CHECK_CLOSE(p, tr->ps[i], 1e-9, 1e-6);
    }
  }
  mo_run_free(&r);
}

static void plateau(void) {
  mo_run r;
  mo_error err;
  mo_run_opts o = mo_run_opts_default();
  int st = mo_run_load(&r, data("qs-plateau.json"), &o, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) CHECK_OK(st = mo_run_exec(&r, &err), err);
  if (st == MO_OK) {
    int na = 0, nb = 0;
    double tb = -1.0;
    for (int s = 0; s < r.data->nsnap; ++s) {
      if (r.data->snaps[s].act == 0) ++na;
      if (r.data->snaps[s].act == 1 && r.data->snaps[s].dir > 0) {
        ++nb;
        tb = r.data->snaps[s].t;
      }
    }
    CHECK(na == 0);
    CHECK(nb == 1);
    CHECK_CLOSE(tb, 10.0, 1e-12, 1e-12); /* leaves the peak as soon as the ramp above it starts */
  }
  mo_run_free(&r);
}

int main(void) {
  TEST_INIT();
  triangle();
  plateau();
  TEST_MAIN_END();
}
