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
 *  - dense, band, sparse and tree give the same periodic start state on the
 *    same scene (CVODE BDF), and dense, sparse and tree the same for ARKODE's
 *    DIRK and IDA: within 1e-5 of each curve's volume range, 100 times the
 *    rtol of 1e-7 the runs use.  The solvers' round-off only changes the
 *    Newton iterates, so the runs differ by the integrators' global errors:
 *    measured 1e-18 to 1.2e-6 at rtol 1e-7 on these scenes, and on the chain
 *    1.8e-7 at 1e-8 and 3e-8 at 1e-9, falling with rtol as an integration
 *    error does.  (A linear solver that is slightly wrong would not show
 *    here: a modified Newton iteration converges with an inexact matrix.
 *    The direct check of the tree solver's solutions against KLU's below is
 *    the sharp one.);
 *  - "auto" is deterministic and follows the rule of engine/model.c; an
 *    explicit choice is kept; with cvode-bdf-dq (CVODE's own difference
 *    quotients, dense and band only) auto is never sparse and an explicit
 *    sparse is a located error;
 *  - the tree solver (engine/tree.h): the patterns of chains, trees and
 *    carpets are forests and a network with a loop is not ("tree" on it is
 *    a located error); on M = I - gamma J of real Jacobians it solves as KLU
 *    does, within 1e-12 of the solution's largest entry (both are backward
 *    stable direct solves of a well-conditioned matrix: round-off of a few
 *    ulps times the growth, which the pivot test bounds by 1/MO_TREE_PIVOT_TOL
 *    per level); a poor pivot hands the setup to KLU (counted) with the same
 *    answer; and its runs give the same periodic state as dense and KLU;
 *  - CVODE's Newton matrix from morpho's linear-system function
 *    (mo_csr_system, engine/steppers/sunglue.h) equals CVLS's own way of
 *    forming it (the assembled J, then SUNMatScaleAddI), values and pattern,
 *    bit for bit (the same operations on the same numbers), from a fresh J
 *    and again from the kept one at another gamma (called at another state,
 *    which a kept J must ignore).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/data.h"
#include "engine/model.h"
#include "engine/sparse.h"
#include "engine/steppers/method.h"
#include "engine/steppers/sunglue.h"
#include "engine/system.h"
#include "engine/tree.h"
#include "morpho/scene.h"

#include <sundials/sundials_context.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include "morpho/simulate.h"
#include "testutil.h"

#define JAC_RTOL 1e-6
#define SOLVE_RTOL 1e-12
#define STATE_TOL 1e-5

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
static mo_scene *random_network(int n, unsigned long seed, int loop) {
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
  if (loop) /* a tube from the last actuator back to the first closes a loop */
    w += (size_t)snprintf(js + w, cap - w, ", {\"id\": \"loop\", \"from\": \"a%d\", \"to\": \"a0\", \"law\": \"laminar\", "
                          "\"diameter\": 3e-4, \"length\": 0.1}", n - 1);
  snprintf(js + w, cap - w, "], \"simulate\": {\"max_cycles\": 3, \"samples\": 50, \"record\": \"sources\"}}");
  mo_scene *sc = NULL;
  mo_error err;
  if (mo_scene_parse(js, strlen(js), "random-tree", &sc, &err) != MO_OK) fprintf(stderr, "random tree: %s\n", err.msg);
  free(js);
  return sc;
}

static mo_scene *random_tree(int n, unsigned long seed) { return random_network(n, seed, 0); }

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


/* ---- the tree solver ------------------------------------------------------------------ */

/* The largest difference of x from ref, relative to ref's largest entry. */
static double solve_difference(N_Vector x, N_Vector ref, int n) {
  const double *a = N_VGetArrayPointer(x), *b = N_VGetArrayPointer(ref);
  double big = 0.0, diff = 0.0;
  for (int i = 0; i < n; ++i) {
    big = fmax(big, fabs(b[i]));
    diff = fmax(diff, fabs(a[i] - b[i]));
  }
  return big > 0.0 ? diff / big : diff;
}

/* M = I - gamma J at a state on the rise into A; the entry of a leaf's diagonal times shrink
 * (1: unchanged) makes its pivot as poor as wanted. */
static void reference_matrix(const mo_model *m, mo_data *d, const double *y, double gamma, SUNMatrix R);

static void newton_matrix(const mo_model *m, mo_data *d, SUNMatrix A, double gamma, unsigned long seed) {
  int n = m->ndyn;
  double *y = malloc((size_t)n * sizeof *y);
  for (int i = 0; i < n; ++i) y[i] = (0.1 + 0.8 * uniform(&seed)) * m->act[m->dyn_act[i]].vscale;
  mo_system_segment(m, d, 0.0, 1.0);
  reference_matrix(m, d, y, gamma, A);
  free(y);
}

/* Solve M x = b by the tree solver and by KLU; the largest relative difference. */
static double tree_against_klu(const mo_model *m, SUNMatrix A, N_Vector b, SUNContext ctx, long *fallbacks) {
  int n = m->ndyn;
  N_Vector x = N_VClone(b), ref = N_VClone(b);
  SUNLinearSolver T = mo_tree_solver(b, A, &m->jac, ctx), K = SUNLinSol_KLU(b, A, ctx);
  double diff = INFINITY;
  CHECK(T && K);
  if (T && K && SUNLinSolInitialize(T) == 0 && SUNLinSolInitialize(K) == 0 && SUNLinSolSetup(T, A) == 0 &&
      SUNLinSolSetup(K, A) == 0 && SUNLinSolSolve(T, A, x, b, 0.0) == 0 && SUNLinSolSolve(K, A, ref, b, 0.0) == 0)
    diff = solve_difference(x, ref, n);
  *fallbacks = mo_tree_fallbacks(T);
  if (T) SUNLinSolFree(T);
  if (K) SUNLinSolFree(K);
  N_VDestroy(x);
  N_VDestroy(ref);
  return diff;
}

/* A leaf of the pattern (a row with one off-diagonal entry), the last one: the
 * elimination's roots are the first rows of their trees. */
static int a_leaf(const mo_csr *p) {
  for (int i = p->n - 1; i >= 0; --i)
    if (p->rowptr[i + 1] - p->rowptr[i] == 2) return i;
  return -1;
}

/* A case's model (level 1), data and SUNDIALS context from sc; 0 when any is missing. */
static int case_begin(mo_scene *sc, mo_model **m, mo_data **d, SUNContext *ctx) {
  mo_error err;
  CHECK(sc != NULL);
  if (!sc) return 0;
  CHECK_OK(mo_model_compile(sc, 1, m, &err), err);
  if (*m) CHECK_OK(mo_data_make(*m, d, &err), err);
  CHECK(SUNContext_Create(NULL, ctx) == 0);
  return *m && *d && *ctx;
}

static void case_end(mo_scene *sc, mo_model *m, mo_data *d, SUNContext ctx) {
  if (ctx) SUNContext_Free(&ctx);
  mo_data_free(d);
  mo_model_free(m);
  mo_scene_free(sc);
}

static void tree_solve_case(const char *what, mo_scene *sc, unsigned long seed) {
  mo_model *m = NULL;
  mo_data *d = NULL;
  SUNContext ctx = NULL;
  if (!case_begin(sc, &m, &d, &ctx)) goto done;
  int n = m->ndyn;
  CHECK(mo_csr_is_forest(&m->jac));
  SUNMatrix A = SUNSparseMatrix(n, n, m->jac.nnz, CSR_MAT, ctx);
  N_Vector b = N_VNew_Serial(n, ctx);
  for (int i = 0; i < n; ++i) NV_Ith_S(b, i) = uniform(&seed) - 0.5;
  double worst = 0.0;
  long fb = 0, fb_all = 0;
  /* gamma from a short step to a long one (the slopes are O(1e3-1e5) 1/s) */
  const double gammas[] = {1e-5, 1e-3, 1e-1, 10.0};
  for (int g = 0; g < 4; ++g) {
    newton_matrix(m, d, A, gammas[g], seed + (unsigned long)g);
    worst = fmax(worst, tree_against_klu(m, A, b, ctx, &fb));
    fb_all += fb;
  }
  printf("%s: n = %d, tree solver against KLU: largest difference %.2g of the solution, %ld setups to KLU\n", what, n,
         worst, fb_all);
  CHECK(worst <= SOLVE_RTOL);
  /* a leaf whose diagonal is far below its column's other entry: KLU does that setup, same answer */
  int leaf = a_leaf(&m->jac);
  CHECK(leaf >= 0);
  if (leaf >= 0) {
    newton_matrix(m, d, A, 1e-1, seed);
    int q = mo_csr_find(&m->jac, leaf, leaf), r = m->jac.rowptr[leaf] + (m->jac.col[m->jac.rowptr[leaf]] == leaf);
    int parent = m->jac.col[r];
    SM_DATA_S(A)[q] = 1e-6 * fabs(SM_DATA_S(A)[mo_csr_find(&m->jac, parent, leaf)]);
    double diff = tree_against_klu(m, A, b, ctx, &fb);
    printf("%s: a poor pivot at leaf %d: %ld setup to KLU, difference %.2g\n", what, leaf, fb, diff);
    CHECK(fb == 1);
    CHECK(diff == 0.0);
  }
  N_VDestroy(b);
  SUNMatDestroy(A);
done:
  case_end(sc, m, d, ctx);
}

/* mo_csr_system_fill against the assembled J and SUNMatScaleAddI at a random state on the rise. */
static int same_csr(SUNMatrix A, SUNMatrix B, int n, int nnz) {
  int same = memcmp(SM_DATA_S(A), SM_DATA_S(B), (size_t)nnz * sizeof(double)) == 0;
  same &= memcmp(SM_INDEXVALS_S(A), SM_INDEXVALS_S(B), (size_t)nnz * sizeof(sunindextype)) == 0;
  return same && memcmp(SM_INDEXPTRS_S(A), SM_INDEXPTRS_S(B), (size_t)(n + 1) * sizeof(sunindextype)) == 0;
}

/* M = I - gamma J at (0.4 s, y) the way CVLS forms it: the assembled J, then SUNMatScaleAddI. */
static void reference_matrix(const mo_model *m, mo_data *d, const double *y, double gamma, SUNMatrix R) {
  double *f = malloc((size_t)m->ndyn * sizeof *f);
  mo_system_rhs(m, d, 0.4, y, f);
  mo_csr_fill fill;
  CHECK(mo_sun_sparse_begin(R, &m->jac, &fill) == 0);
  mo_system_jacobian(m, d, 0.4, y, mo_csr_add, &fill);
  CHECK(SUNMatScaleAddI(-gamma, R) == SUNMAT_SUCCESS);
  free(f);
}

static void csr_system_case(const char *what, mo_scene *sc, unsigned long seed) {
  mo_model *m = NULL;
  mo_data *d = NULL;
  SUNContext ctx = NULL;
  if (!case_begin(sc, &m, &d, &ctx)) goto done;
  int n = m->ndyn, nnz = m->jac.nnz;
  SUNMatrix A = SUNSparseMatrix(n, n, nnz, CSR_MAT, ctx), R = SUNSparseMatrix(n, n, nnz, CSR_MAT, ctx);
  N_Vector y = N_VNew_Serial(n, ctx), tmp = N_VNew_Serial(n, ctx);
  mo_csr_system cs;
  CHECK(mo_csr_system_make(&cs, &m->jac, A) == MO_OK);
  for (int i = 0; i < n; ++i) NV_Ith_S(y, i) = (0.1 + 0.8 * uniform(&seed)) * m->act[m->dyn_act[i]].vscale;
  mo_system_segment(m, d, 0.0, 1.0);
  int fresh = mo_csr_system_fill(&cs, d, 0.4, y, tmp, A, 0, 0.03);
  reference_matrix(m, d, N_VGetArrayPointer(y), 0.03, R);
  int same_fresh = fresh == 0 && same_csr(A, R, n, nnz);
  N_Vector y2 = N_VClone(y); /* a kept J is not evaluated again: another state must not change it */
  for (int i = 0; i < n; ++i) NV_Ith_S(y2, i) = 0.9 * NV_Ith_S(y, i);
  int kept = mo_csr_system_fill(&cs, d, 0.4, y2, tmp, A, 1, 2.5);
  N_VDestroy(y2);
  reference_matrix(m, d, N_VGetArrayPointer(y), 2.5, R);
  int same_kept = kept == 0 && same_csr(A, R, n, nnz);
  printf("%s: Newton matrix of the linear-system function against CVLS's way: fresh J %s, kept J %s\n", what,
         same_fresh ? "identical" : "DIFFERENT", same_kept ? "identical" : "DIFFERENT");
  CHECK(same_fresh && same_kept);
  mo_csr_system_free(&cs);
  N_VDestroy(y);
  N_VDestroy(tmp);
  SUNMatDestroy(A);
  SUNMatDestroy(R);
done:
  case_end(sc, m, d, ctx);
}

/* A network with a loop is no forest, and "tree" on it is a located error. */
static void loop_refused(void) {
  mo_scene *sc = random_network(10, 3UL, 1);
  CHECK(sc != NULL);
  if (!sc) return;
  mo_error err;
  mo_model *m = NULL;
  CHECK_OK(mo_model_compile(sc, 1, &m, &err), err);
  if (m) CHECK(!mo_csr_is_forest(&m->jac));
  mo_model_free(m);
  m = NULL;
  CHECK_OK(mo_scene_set(sc, "simulate.linear_solver", "\"tree\"", &err), err);
  CHECK(mo_model_compile(sc, 1, &m, &err) == MO_ESCENE && strstr(err.msg, "simulate.linear_solver") && strstr(err.msg, "loop"));
  printf("loop: %s\n", err.msg);
  mo_model_free(m);
  mo_scene_free(sc);
}

/* ---- the automatic choice ------------------------------------------------------------ */

static int auto_choice(mo_scene *sc) {
  mo_error err;
  mo_model *m = NULL;
  int ls = -1;
  if (mo_scene_set(sc, "simulate.linear_solver", "\"auto\"", &err) == MO_OK && mo_model_compile(sc, 1, &m, &err) == MO_OK) {
    ls = m->set.linsol;
    if (m->set.method != MO_METHOD_CVODE_BDF_DQ)
      CHECK(ls == mo_model_auto_linsol(m->ndyn, mo_csr_is_forest(&m->jac)));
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
    /* a tree past the dense range (31 actuators) gets the tree solver, and so do chains and carpets */
    CHECK(auto_choice(tree) == MO_LINSOL_TREE);
    CHECK(auto_choice(chain) == MO_LINSOL_TREE);
    CHECK(auto_choice(carpet) == MO_LINSOL_TREE);
    const char *big[] = {"patterns[0].n", "200", NULL};
    mo_scene *long_chain = problem_scene("chain-1000", big);
    CHECK(long_chain && auto_choice(long_chain) == mo_model_auto_linsol(200, 1));
    mo_scene_free(long_chain);
  }
  /* cvode-bdf-dq has CVODE's difference-quotient Jacobian (dense and band
   * only): auto keeps to those, and an explicit sparse is a located error */
  if (tree) {
    mo_error err;
    mo_model *m = NULL;
    CHECK_OK(mo_scene_set(tree, "simulate.method", "\"cvode-bdf-dq\"", &err), err);
    CHECK(auto_choice(tree) != MO_LINSOL_SPARSE && auto_choice(tree) != MO_LINSOL_TREE);
    const char *needs_j[] = {"\"sparse\"", "\"tree\""};
    for (int k = 0; k < 2; ++k) {
      CHECK_OK(mo_scene_set(tree, "simulate.linear_solver", needs_j[k], &err), err);
      m = NULL;
      CHECK(mo_model_compile(tree, 1, &m, &err) == MO_ESCENE && strstr(err.msg, "simulate.linear_solver") != NULL);
      mo_model_free(m);
    }
  }
  /* the rule at its ends */
  CHECK(mo_model_auto_linsol(2, 1) == MO_LINSOL_DENSE);
  CHECK(mo_model_auto_linsol(5000, 0) == MO_LINSOL_SPARSE);
  CHECK(mo_model_auto_linsol(5000, 1) == MO_LINSOL_TREE);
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

  tree_solve_case("random tree", random_tree(60, 9UL), 21UL);
  tree_solve_case("chain", small_chain(), 22UL);
  tree_solve_case("carpet", small_carpet(), 23UL);
  tree_solve_case("tree pattern", small_tree(), 24UL);
  loop_refused();

  csr_system_case("random tree", random_tree(40, 3UL), 31UL);
  csr_system_case("carpet", small_carpet(), 32UL);

  const char *all[] = {"dense", "band", "sparse", "tree", NULL};
  const char *two[] = {"dense", "sparse", "tree", NULL};
  mo_scene *chain = small_chain();
  same_trajectory("chain", chain, "cvode-bdf", all);
  same_trajectory("chain", chain, "arkode-dirk", two);
  same_trajectory("chain", chain, "ida", two);
  mo_scene_free(chain);
  mo_scene *tree = random_tree(20, 5UL);
  same_trajectory("random tree", tree, "cvode-bdf", all);
  mo_scene_free(tree);
  mo_scene *carpet = small_carpet();
  same_trajectory("carpet", carpet, "cvode-bdf", two);
  mo_scene_free(carpet);

  automatic_choice();
  TEST_MAIN_END();
}
