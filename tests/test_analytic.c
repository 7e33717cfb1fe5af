/*
 * test_analytic.c: the simulator against exact solutions.
 *
 * A linear PV curve p = k dv behind a laminar tube of conductance G is an RC
 * circuit with time constant tau = 1 / (G k):
 *   step  P(t) = P0:    dv(t) = (P0 / k) (1 - exp(-t / tau))
 *   ramp  P(t) = a t:   dv(t) = (a / k) (t - tau (1 - exp(-t / tau)))
 * At rtol 1e-11 CVODE's global error is far below the asserted 1e-6 of the
 * response scale (P0/k, resp. a T/k), which leaves room for error growth
 * over the ~1000 steps while still catching any error in the flow law, the
 * sign conventions or the waveform.
 *
 * Mass balance: on a branching network with pressure-controlled, laminar,
 * darcy and two-source parts, the volume stored in the dynamic actuators
 * equals the volume supplied by the imposed-pressure nodes (a CVODES
 * quadrature of the supply flow), to the integration tolerance.  The same
 * with the restrictor from s2 written the other way round (from c to s2):
 * the laws are odd in the pressure drop, so the run is the same one (stored
 * volume within 1e-8 of the scale at rtol 1e-10), and the supply through an
 * edge whose far end is the source counts with the opposite sign of its
 * flow.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "physics/restrictor.h"
#include "run/run.h"
#include "testutil.h"

static const char *data(const char *name) { return test_source("tests/data/%s", name); }

static void rc(const char *scene, int ramp) {
  mo_run r;
  mo_error err;
  mo_run_opts o = mo_run_opts_default();
  int st = mo_run_load(&r, data(scene), &o, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) {
    st = mo_run_exec(&r, &err);
    CHECK_OK(st, err);
  }
  if (st != MO_OK) {
    mo_run_free(&r);
    return;
  }
  const double k = 1e11;
  const mo_flow_law *law = &r.model->edge[0].law;
  double tau = 1.0 / (law->G * k);
  CHECK_CLOSE(tau, 1.0, 1e-9, 0.0); /* the scene is built for tau = 1 s */
  double P0 = 1e5, a = 4e4, T = r.model->period;
  double scale = ramp ? a * T / k : P0 / k;
  double maxerr = 0.0;
  int n = 0;
  const mo_trace *tr = &r.data->trace;
  for (int i = 0; i < tr->n; ++i) {
    double t = tr->t[i], v = tr->v[i];
    double exact = ramp ? (a / k) * (t - tau * (1.0 - exp(-t / tau))) : (P0 / k) * (1.0 - exp(-t / tau));
    double e = fabs(v - exact) / scale;
    if (e > maxerr) maxerr = e;
    ++n;
  }
  printf("%s: %d samples, max relative error %.3g (steps %ld)\n", scene, n, maxerr, r.data->stats.steps);
  CHECK(n > 500);
  CHECK(maxerr < 1e-6);
  mo_run_free(&r);
}

/* network.json, with the restrictor from s2 (restrictors[4]) reversed when asked. */
static int load_network(mo_run *r, const mo_run_opts *o, int reversed, mo_error *err) {
  memset(r, 0, sizeof *r);
  if (!reversed) return mo_run_load(r, data("network.json"), o, err);
  mo_scene *sc = NULL;
  int st = mo_scene_load(data("network.json"), &sc, err);
  if (st == MO_OK) st = mo_scene_set(sc, "restrictors[4].from", "\"c\"", err);
  if (st == MO_OK) st = mo_scene_set(sc, "restrictors[4].to", "\"s2\"", err);
  if (st == MO_OK) st = mo_run_load_scene(r, sc, o, err);
  r->own_scene = 1;
  if (!r->scene) r->scene = sc;
  return st;
}

static double mass_balance(double rtol, double bound, int reversed) {
  mo_run r;
  mo_error err;
  mo_run_opts o = mo_run_opts_default();
  o.rtol = rtol;
  double stored = NAN;
  int st = load_network(&r, &o, reversed, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) {
    st = mo_run_exec(&r, &err);
    CHECK_OK(st, err);
  }
  if (st == MO_OK) {
    CHECK(r.model->ndyn == 3 && r.model->npc == 1);
    CHECK(r.data->stats.mass_balance_ok);
    double sup = r.data->stats.supplied, sto = r.data->stats.stored;
    double scale = 0.0;
    for (int i = 0; i < r.model->ndyn; ++i) scale += r.model->act[r.model->dyn_act[i]].vscale;
    printf("mass balance at rtol %g%s: supplied %.12g, stored %.12g m^3, error %.3g of %.3g\n", rtol,
           reversed ? " (s2's restrictor reversed)" : "", sup, sto, fabs(sup - sto) / scale, scale);
    stored = sto / scale;
    CHECK(fabs(sto) > 1e-3 * scale); /* the run does store volume: the check is not 0 = 0 */
    CHECK(fabs(sup - sto) <= bound * scale);
  }
  mo_run_free(&r);
  return stored;
}

int main(void) {
  TEST_INIT();
  rc("rc-step.json", 0);
  rc("rc-ramp.json", 1);
  /* error bounds: a few times the tolerance, times the run's throughput */
  double forward = mass_balance(1e-10, 1e-8, 0);
  mass_balance(1e-6, 1e-4, 0);
  double reversed = mass_balance(1e-10, 1e-8, 1);
  CHECK(fabs(reversed - forward) <= 1e-8);
  TEST_MAIN_END();
}
