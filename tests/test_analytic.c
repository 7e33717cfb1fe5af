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
 * quadrature of the supply flow), to the integration tolerance.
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

static void mass_balance(double rtol, double bound) {
  mo_run r;
  mo_error err;
  mo_run_opts o = mo_run_opts_default();
  o.rtol = rtol;
  int st = mo_run_load(&r, data("network.json"), &o, &err);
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
    printf("mass balance at rtol %g: supplied %.12g, stored %.12g m^3, error %.3g of %.3g\n", rtol, sup, sto,
           fabs(sup - sto) / scale, scale);
    CHECK(fabs(sto) > 1e-3 * scale); /* the run does store volume: the check is not 0 = 0 */
    CHECK(fabs(sup - sto) <= bound * scale);
  }
  mo_run_free(&r);
}

int main(void) {
  TEST_INIT();
  rc("rc-step.json", 0);
  rc("rc-ramp.json", 1);
  /* error bounds: a few times the tolerance, times the run's throughput */
  mass_balance(1e-10, 1e-8);
  mass_balance(1e-6, 1e-4);
  TEST_MAIN_END();
}
