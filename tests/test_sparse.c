/*
 * test_sparse.c: the sparse (CSR) Jacobian and the linear-solver choice.
 *
 *  - pattern: one row per dynamic actuator, the diagonal plus one entry per
 *    restrictor end that is another dynamic actuator (nnz = n + 2 E_dd);
 *  - the CSR Jacobian filled from the edge slopes (mo_system_jacobian into
 *    mo_csr_add) agrees entry by entry, zeros outside the pattern included,
 *    with a central difference quotient of the right-hand side, on a random
 *    tree, a chain and a carpet (small versions of problems/).  Central
 *    differences with h = 1e-6 of each curve's volume range have a
 *    truncation error O(h^2 |f'''|), about 1e-10 of the row's scale on the
 *    smooth PV branches, so 1e-6 of the largest entry of the row (plus a
 *    tiny absolute floor) is a safe and still sharp bound;
 *  - dense, band and sparse give the same periodic start state on the same
 *    scene (CVODE BDF), and dense and sparse the same for ARKODE's DIRK and
 *    IDA: within 1e-6 of each curve's volume range, ten times the
 *    rtol of 1e-7 the runs use (the solvers' round-off only changes the
 *    Newton iterates, so the runs differ by the integrators' local errors);
 *  - "auto" is deterministic and follows the rule of engine/model.c; an
 *    explicit choice is kept; with cvode-bdf-dq (CVODE's own difference
 *    quotients, dense and band only) auto is never sparse and an explicit
 *    sparse is a located error.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/data.h"
#include "engine/model.h"
#include "engine/sparse.h"
#include "engine/steppers/method.h"
#include "engine/system.h"
#include "morpho/scene.h"
#include "morpho/simulate.h"
#include "testutil.h"

#define JAC_RTOL 1e-6
#define STATE_TOL 1e-6

static char path[4096];
static const char *problem(const char *name) {
  snprintf(path, sizeof path, "%s/problems/%s.json", getenv("MORPHO_SOURCE"), name);
  return path;
}

/* A deterministic linear congruential generator (no global state). */
static double uniform(unsigned long *seed) {
  *seed = *seed * 6364136223846793005UL + 1442695040888963407UL;
  return (double)(*seed >> 11) / 9007199254740992.0;
}

/* A random tree of n actuators: actuator i is fed from a random earlier one
 * (or from the supply), through tubes of random bore. */
static mo_scene *random_tree(int n, unsigned long seed) {
  size_t cap = 4096 + (size_t)n * 256;
  char *js = malloc(cap);
  size_t w = (size_t)snprintf(js, cap,
                              "{\"name\": \"random-tree\", \"sources\": [{\"id\": \"supply\", \"waveform\": "
                              "{\"shape\": \"trapezoid\", \"low\": 0, \"high\": 3.2e5, \"rise\": 1, \"hold\": 9, "
                              "\"fall\": 4, \"rest\": 4}}], \"actuators\": [");
  for (int i = 0; i < n; ++i) w += (size_t)snprintf(js + w, cap - w, "%s{\"id\": \"a%d\", \"type\": \"NM-low\"}", i ? ", " : "", i);
  w += (size_t)snprintf(js + w, cap - w, "], \"restrictors\": [");
  for (int i = 0; i < n; ++i) {
    /* one in ten (and the first) fed from the supply */
    int parent = i == 0 || uniform(&seed) < 0.1 ? -1 : (int)(uniform(&seed) * i);
    char from[32];
    if (parent < 0) snprintf(from, sizeof from, "supply");
    else snprintf(from, sizeof from, "a%d", parent);
    double bore = 2e-4 + 4e-4 * uniform(&seed);
    w += (size_t)snprintf(js + w, cap - w, "%s{\"id\": \"t%d\", \"from\": \"%s\", \"to\": \"a%d\", \"law\": \"laminar\", "
                          "\"diameter\": %.6g, \"length\": 0.1}", i ? ", " : "", i, from, i, bore);
  }
  snprintf(js + w, cap - w, "], \"simulate\": {\"max_cycles\": 3, \"samples\": 50, \"record\": \"sources\"}}");
  mo_scene *sc = NULL;
  mo_error err;
  if (mo_scene_parse(js, strlen(js), "random-tree", &sc, &err) != MO_OK) fprintf(stderr, "random tree: %s\n", err.msg);
  free(js);
  return sc;
}

/* problems/NAME.json with the given edits (path, JSON value pairs, NULL-terminated). */
static mo_scene *problem_scene(const char *name, const char *const *edits) {
  mo_scene *sc = NULL;
  mo_error err;
  if (mo_scene_load(problem(name), &sc, &err) != MO_OK) {
    fprintf(stderr, "%s: %s\n", name, err.msg);
    return NULL;
  }
  for (int k = 0; edits[k]; k += 2)
    if (mo_scene_set(sc, edits[k], edits[k + 1], &err) != MO_OK) {
      fprintf(stderr, "%s: %s = %s: %s\n", name, edits[k], edits[k + 1], err.msg);
      mo_scene_free(sc);
      return NULL;
    }
  return sc;
}

static mo_scene *small_chain(void) {
  const char *e[] = {"patterns[0].n", "12", "patterns[0].tube.diameter", "3e-4", "simulate.max_cycles", "3",
                     "simulate.samples", "50", "simulate.record", "\"sources\"", NULL};
  return problem_scene("chain-1000", e);
}

static mo_scene *small_carpet(void) {
  const char *e[] = {"patterns[0].rows", "3", "patterns[0].cols", "4", "simulate.max_cycles", "2",
                     "simulate.samples", "50", "simulate.record", "\"sources\"", NULL};
  return problem_scene("carpet-16x16", e);
}

static mo_scene *small_tree(void) {
  const char *e[] = {"patterns[0].depth", "5", NULL};
  return problem_scene("tree-1023", e);
}

/* ---- the Jacobian against a difference quotient ------------------------------------- */

static int dyn_dyn_edges(const mo_model *m) {
  int k = 0;
  for (int e = 0; e < m->nedge; ++e) k += m->edge[e].a.dyn >= 0 && m->edge[e].b.dyn >= 0;
  return k;
}

/* dense J from the CSR values (0 outside the pattern) */
static void csr_to_dense(const mo_csr *p, const double *val, double *J) {
  memset(J, 0, (size_t)p->n * (size_t)p->n * sizeof *J);
  for (int i = 0; i < p->n; ++i)
    for (int q = p->rowptr[i]; q < p->rowptr[i + 1]; ++q) J[(size_t)i * p->n + p->col[q]] += val[q];
}

/* central difference of f at (t, y), column by column */
static void dq_jacobian(const mo_model *m, mo_data *d, double t, const double *y, double *Jdq) {
  int n = m->ndyn;
  double *yp = malloc((size_t)n * sizeof *yp), *fp = malloc((size_t)n * sizeof *fp), *fm = malloc((size_t)n * sizeof *fm);
  memcpy(yp, y, (size_t)n * sizeof *y);
  for (int j = 0; j < n; ++j) {
    double h = 1e-6 * m->act[m->dyn_act[j]].vscale;
    yp[j] = y[j] + h;
    mo_system_rhs(m, d, t, yp, fp);
    yp[j] = y[j] - h;
    mo_system_rhs(m, d, t, yp, fm);
    yp[j] = y[j];
    for (int i = 0; i < n; ++i) Jdq[(size_t)i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
  }
  free(yp);
  free(fp);
  free(fm);
}

static void jacobian_case(const char *what, mo_scene *sc, unsigned long seed) {
  mo_error err;
  mo_model *m = NULL;
  mo_data *d = NULL;
  CHECK(sc != NULL);
  if (!sc) return;
  CHECK_OK(mo_model_compile(sc, 1, &m, &err), err);
  if (m) CHECK_OK(mo_data_make(m, &d, &err), err);
  if (!m || !d) goto done;
  int n = m->ndyn;
  const mo_csr *p = &m->jac;
  CHECK(p->n == n);
  CHECK(p->nnz == n + 2 * dyn_dyn_edges(m));
  /* a random state inside every curve's range, during the rise */
  double *y = malloc((size_t)n * sizeof *y), *f = malloc((size_t)n * sizeof *f);
  double *val = malloc((size_t)(p->nnz + 1) * sizeof *val);
  double *J = malloc((size_t)n * n * sizeof *J), *Jdq = malloc((size_t)n * n * sizeof *Jdq);
  for (int i = 0; i < n; ++i) y[i] = (0.1 + 0.8 * uniform(&seed)) * m->act[m->dyn_act[i]].vscale;
  double t = 0.4;
  mo_system_segment(m, d, 0.0, 1.0);
  CHECK(mo_system_rhs(m, d, t, y, f) == 0);
  mo_csr_fill fill;
  for (int q = 0; q < p->nnz; ++q) val[q] = NAN; /* mo_csr_fill_begin must clear them */
  mo_csr_fill_begin(&fill, p, val);
  mo_system_jacobian(m, d, t, y, mo_csr_add, &fill);
  CHECK(fill.k == p->ncall);
  csr_to_dense(p, val, J);
  dq_jacobian(m, d, t, y, Jdq);
  int bad = 0;
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    double scale = 0.0;
    for (int j = 0; j < n; ++j) scale = fmax(scale, fabs(Jdq[(size_t)i * n + j]));
    for (int j = 0; j < n; ++j) {
      double diff = fabs(J[(size_t)i * n + j] - Jdq[(size_t)i * n + j]);
      if (scale > 0.0) worst = fmax(worst, diff / scale);
      if (!(diff <= JAC_RTOL * scale + 1e-300)) {
        if (bad < 5) fprintf(stderr, "%s: J[%d][%d] = %.9g, difference quotient %.9g\n", what, i, j, J[(size_t)i * n + j], Jdq[(size_t)i * n + j]);
        bad++;
      }
    }
  }
  printf("%s: n = %d, nnz = %d, bandwidth %d/%d, worst relative entry error %.2g\n", what, n, p->nnz, p->mu, p->ml, worst);
  CHECK(bad == 0);
  free(y);
  free(f);
  free(val);
  free(J);
  free(Jdq);
done:
  mo_data_free(d);
  mo_model_free(m);
  mo_scene_free(sc);
}

/* ---- dense, band and sparse runs ---------------------------------------------------- */

/* The periodic start state of sc run with method and linear solver ls, into y (n). */
static int run_with(mo_scene *sc, const char *method, const char *ls, double *y, int n) {
  mo_error err;
  char v[64];
  snprintf(v, sizeof v, "\"%s\"", ls);
  CHECK_OK(mo_scene_set(sc, "simulate.linear_solver", v, &err), err);
  snprintf(v, sizeof v, "\"%s\"", method);
  CHECK_OK(mo_scene_set(sc, "simulate.method", v, &err), err);
  mo_model *m = NULL;
  mo_data *d = NULL;
  int st = mo_model_compile(sc, 1, &m, &err);
  if (st == MO_OK) st = mo_data_make(m, &d, &err);
  if (st == MO_OK) st = mo_simulate(m, d, &err);
  if (st == MO_OK) {
    CHECK(m->set.linsol == mo_linsol_parse(ls));
    CHECK(m->ndyn == n);
    memcpy(y, d->y, (size_t)n * sizeof *y);
  } else {
    fprintf(stderr, "%s %s: %s\n", method, ls, err.msg);
    test_failures++;
  }
  mo_data_free(d);
  mo_model_free(m);
  return st;
}

static void same_trajectory(const char *what, mo_scene *sc, const char *method, const char *const *solvers) {
  CHECK(sc != NULL);
  if (!sc) return;
  mo_error err;
  mo_model *m = NULL;
  CHECK_OK(mo_model_compile(sc, 1, &m, &err), err);
  if (!m) return;
  int n = m->ndyn;
  double *ref = malloc((size_t)n * sizeof *ref), *y = malloc((size_t)n * sizeof *y);
  if (run_with(sc, method, solvers[0], ref, n) == MO_OK) {
    for (int k = 1; solvers[k]; ++k) {
      if (run_with(sc, method, solvers[k], y, n) != MO_OK) continue;
      double worst = 0.0;
      for (int i = 0; i < n; ++i) worst = fmax(worst, fabs(y[i] - ref[i]) / m->act[m->dyn_act[i]].vscale);
      printf("%s, %s: %s vs %s: largest difference %.2g of a volume range\n", what, method, solvers[k], solvers[0], worst);
      CHECK(worst <= STATE_TOL);
    }
  }
  free(ref);
  free(y);
  mo_model_free(m);
}

/* ---- the automatic choice ------------------------------------------------------------ */

static int auto_choice(mo_scene *sc) {
  mo_error err;
  mo_model *m = NULL;
  int ls = -1;
  if (mo_scene_set(sc, "simulate.linear_solver", "\"auto\"", &err) == MO_OK && mo_model_compile(sc, 1, &m, &err) == MO_OK) {
    ls = m->set.linsol;
    if (m->set.method != MO_METHOD_CVODE_BDF_DQ) CHECK(ls == mo_model_auto_linsol(m->ndyn, m->set.mu, m->set.ml));
  }
  mo_model_free(m);
  return ls;
}

static void automatic_choice(void) {
  mo_scene *chain = small_chain(), *tree = small_tree(), *carpet = small_carpet();
  CHECK(chain && tree && carpet);
  if (chain && tree && carpet) {
    for (int rep = 0; rep < 3; ++rep) {
      CHECK(auto_choice(chain) == auto_choice(chain));
      CHECK(auto_choice(tree) == auto_choice(tree));
      CHECK(auto_choice(carpet) == auto_choice(carpet));
    }
    /* a tree's heap order has a wide band: never band; its 31 actuators are past the dense range */
    CHECK(auto_choice(tree) == MO_LINSOL_SPARSE);
    const char *big[] = {"patterns[0].n", "200", NULL};
    mo_scene *long_chain = problem_scene("chain-1000", big);
    CHECK(long_chain && auto_choice(long_chain) == mo_model_auto_linsol(200, 1, 1));
    mo_scene_free(long_chain);
  }
  /* cvode-bdf-dq has CVODE's difference-quotient Jacobian (dense and band
   * only): auto keeps to those, and an explicit sparse is a located error */
  if (tree) {
    mo_error err;
    mo_model *m = NULL;
    CHECK_OK(mo_scene_set(tree, "simulate.method", "\"cvode-bdf-dq\"", &err), err);
    CHECK(auto_choice(tree) != MO_LINSOL_SPARSE);
    CHECK_OK(mo_scene_set(tree, "simulate.linear_solver", "\"sparse\"", &err), err);
    CHECK(mo_model_compile(tree, 1, &m, &err) == MO_ESCENE && strstr(err.msg, "simulate.linear_solver") != NULL);
    mo_model_free(m);
  }
  /* the rule at its ends */
  CHECK(mo_model_auto_linsol(2, 1, 1) == MO_LINSOL_DENSE);
  CHECK(mo_model_auto_linsol(5000, 4999, 4999) == MO_LINSOL_SPARSE);
  mo_scene_free(chain);
  mo_scene_free(tree);
  mo_scene_free(carpet);
}

int main(void) {
  TEST_INIT();
  jacobian_case("random tree", random_tree(40, 7UL), 11UL);
  jacobian_case("chain", small_chain(), 12UL);
  jacobian_case("carpet", small_carpet(), 13UL);
  jacobian_case("tree pattern", small_tree(), 14UL);

  const char *all[] = {"dense", "band", "sparse", NULL};
  const char *two[] = {"dense", "sparse", NULL};
  mo_scene *chain = small_chain();
  same_trajectory("chain", chain, "cvode-bdf", all);
  same_trajectory("chain", chain, "arkode-dirk", two);
  same_trajectory("chain", chain, "ida", two);
  mo_scene_free(chain);
  mo_scene *tree = random_tree(20, 5UL);
  same_trajectory("random tree", tree, "cvode-bdf", all);
  mo_scene_free(tree);

  automatic_choice();
  TEST_MAIN_END();
}
