/*
 * engine/tree.c: leaf-first elimination on a forest pattern, with KLU for a
 * setup whose pivot is poor (see engine/tree.h).
 *
 * Positions k = 0..n-1 are the elimination order: the reverse of a
 * breadth-first order of each tree, so every node comes after its children
 * and before its parent.  Per position: the matrix row node[k], the
 * position par[k] of its parent (k itself for a root, whose l and u are 0,
 * so the loops need no branch), and the CSR data positions of M_ii, M_ip
 * and M_pi.
 *
 * Speed.  Both passes are recurrences along the tree: on a chain every
 * step waits for the one before it, so a pass costs the latency of a
 * multiply-add and a store-to-load forward per actuator, not its
 * throughput.  Two choices shorten that critical path: each tree is rooted
 * at its centre (the middle of a longest path, found by two breadth-first
 * searches), which halves the longest chain of dependent updates and, on a
 * chain, interleaves two independent ones (the two arms from the centre);
 * and the solve multiplies by the pivots' reciprocals, taken once per
 * setup, instead of dividing (a division's latency is 3-4 times a
 * multiply's).  On a chain of 10^4 (`morpho bench scale --point
 * chain:10000:tree`, two cycles) these took the solve from 33 % of the
 * samples (perf) to 17 %, and the run from 51.0 and 48.8 s of CPU to 38.8
 * and 40.9 s, against KLU's 52.9, 50.8, 53.2 and 52.6 s in turn with them.
 */
#include "engine/tree.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>

typedef struct tree {
  int n;
  int *node, *par;          /* row of position k; position of its parent */
  int *pii, *pip, *ppi;     /* CSR data positions of M_ii, M_ip, M_pi */
  double *d, *l, *u, *w;    /* reciprocal pivots, multipliers, M_ip / pivot, work (by position) */
  SUNLinearSolver klu;      /* for setups with a poor pivot */
  int use_klu;              /* the last setup went to KLU */
  long fallbacks;
  sunindextype last_flag;
} tree;

#define TREE(LS) ((tree *)(LS)->content)

/* Breadth-first search of one tree from r over the unmarked nodes, marking them with mark:
 * the visiting order into bfs (returns the count), parents' rows into parent (-1 for r).
 * -1 if the tree has a cycle or an asymmetric entry. */
static int search_from(const mo_csr *p, int r, int *stamp, int mark, int *bfs, int *parent) {
  int head = 0, tail = 0;
  stamp[r] = mark;
  parent[r] = -1;
  bfs[tail++] = r;
  while (head < tail) {
    int i = bfs[head++];
    for (int e = p->rowptr[i]; e < p->rowptr[i + 1]; ++e) {
      int j = p->col[e];
      if (j == i || j == parent[i]) continue;
      if (stamp[j] == mark || mo_csr_find(p, j, i) < 0) return -1; /* reached twice: a cycle */
      stamp[j] = mark;
      parent[j] = i;
      bfs[tail++] = j;
    }
  }
  return tail;
}

/* The centre of the tree whose breadth-first order from some node is bfs[0..m):
 * the middle of the path from its last node a (a farthest one) to the node
 * farthest from a. */
static int centre(const mo_csr *p, int *bfs, int m, int *stamp, int mark, int *parent) {
  int a = bfs[m - 1];
  search_from(p, a, stamp, mark, bfs, parent); /* the same nodes: no cycle now */
  int len = 0;
  for (int v = bfs[m - 1]; v != a; v = parent[v]) len++;
  int c = bfs[m - 1];
  for (int k = 0; k < len / 2; ++k) c = parent[c];
  return c;
}

/* Breadth-first order of every tree of the pattern's graph from its centre into bfs,
 * parents' rows into parent (-1 for a root).  -1 if the graph has a cycle or an
 * asymmetric entry.  stamp: n ints of scratch. */
static int breadth_first(const mo_csr *p, int *bfs, int *parent, int *stamp) {
  int n = p->n, done = 0, mark = 0;
  for (int i = 0; i < n; ++i) stamp[i] = -1;
  for (int r = 0; r < n; ++r) {
    if (stamp[r] >= 0) continue; /* in an earlier tree */
    int *tree_bfs = bfs + done;
    int m = search_from(p, r, stamp, mark++, tree_bfs, parent);
    if (m < 0) return -1;
    int c = centre(p, tree_bfs, m, stamp, mark++, parent);
    search_from(p, c, stamp, mark++, tree_bfs, parent);
    done += m;
  }
  return 0;
}

int mo_csr_is_forest(const mo_csr *p) {
  if (p->n <= 0) return 0;
  int *bfs = malloc((size_t)p->n * sizeof *bfs), *parent = malloc((size_t)p->n * sizeof *parent);
  int *stamp = malloc((size_t)p->n * sizeof *stamp);
  int ok = !bfs || !parent || !stamp ? -1 : breadth_first(p, bfs, parent, stamp) == 0;
  free(bfs);
  free(parent);
  free(stamp);
  return ok;
}

static void tree_free_content(tree *T) {
  if (!T) return;
  free(T->node);
  free(T->par);
  free(T->pii);
  free(T->pip);
  free(T->ppi);
  free(T->d);
  free(T->l);
  free(T->u);
  free(T->w);
  if (T->klu) SUNLinSolFree(T->klu);
  free(T);
}

static int alloc_arrays(tree *T, int n) {
  size_t ni = (size_t)n * sizeof(int), nd = (size_t)n * sizeof(double);
  T->node = malloc(ni), T->par = malloc(ni), T->pii = malloc(ni), T->pip = malloc(ni), T->ppi = malloc(ni);
  T->d = malloc(nd), T->l = calloc((size_t)n, sizeof(double)), T->u = calloc((size_t)n, sizeof(double));
  T->w = malloc(nd);
  return T->node && T->par && T->pii && T->pip && T->ppi && T->d && T->l && T->u && T->w ? 0 : -1;
}

/* The elimination order and the CSR positions of every position's entries. */
static int plan(tree *T, const mo_csr *p) {
  int n = p->n;
  int *bfs = malloc((size_t)n * sizeof *bfs), *parent = malloc((size_t)n * sizeof *parent);
  int *pos = malloc((size_t)n * sizeof *pos); /* position of each row; first the search's stamps */
  int st = bfs && parent && pos ? breadth_first(p, bfs, parent, pos) : -1;
  for (int k = 0; st == 0 && k < n; ++k) {
    T->node[k] = bfs[n - 1 - k];
    pos[T->node[k]] = k;
  }
  for (int k = 0; st == 0 && k < n; ++k) {
    int i = T->node[k], q = parent[i];
    T->pii[k] = mo_csr_find(p, i, i);
    T->par[k] = q < 0 ? k : pos[q];
    T->pip[k] = q < 0 ? T->pii[k] : mo_csr_find(p, i, q);
    T->ppi[k] = q < 0 ? T->pii[k] : mo_csr_find(p, q, i);
    if (T->pii[k] < 0 || T->pip[k] < 0 || T->ppi[k] < 0) st = -1;
  }
  free(bfs);
  free(parent);
  free(pos);
  return st;
}

/* Leaf-first elimination of the matrix values a; 0, or -1 at a poor or zero pivot. */
static int factor(tree *T, const double *a) {
  int n = T->n;
  for (int k = 0; k < n; ++k) T->d[k] = a[T->pii[k]];
  for (int k = 0; k < n; ++k) {
    double dk = T->d[k];
    if (T->par[k] == k) {
      if (!(dk != 0.0 && isfinite(dk))) return -1;
      continue;
    }
    double a_pi = a[T->ppi[k]];
    if (!(fabs(dk) >= MO_TREE_PIVOT_TOL * fabs(a_pi)) || dk == 0.0) return -1;
    T->l[k] = a_pi / dk;
    T->u[k] = a[T->pip[k]];
    T->d[T->par[k]] -= T->l[k] * T->u[k];
  }
  for (int k = 0; k < n; ++k) {
    T->d[k] = 1.0 / T->d[k];
    T->u[k] *= T->d[k];
  }
  return 0;
}

static SUNLinearSolver_Type tree_gettype(SUNLinearSolver LS) {
  (void)LS;
  return SUNLINEARSOLVER_DIRECT;
}

static SUNLinearSolver_ID tree_getid(SUNLinearSolver LS) {
  (void)LS;
  return SUNLINEARSOLVER_CUSTOM;
}

static int tree_initialize(SUNLinearSolver LS) {
  tree *T = TREE(LS);
  T->use_klu = 0;
  T->last_flag = SUNLinSolInitialize(T->klu);
  return (int)T->last_flag;
}

static int matches(const tree *T, SUNMatrix A) {
  return SUNMatGetID(A) == SUNMATRIX_SPARSE && SM_SPARSETYPE_S(A) == CSR_MAT && SM_ROWS_S(A) == T->n;
}

static int tree_setup(SUNLinearSolver LS, SUNMatrix A) {
  tree *T = TREE(LS);
  if (!matches(T, A)) return (int)(T->last_flag = SUNLS_ILL_INPUT);
  T->use_klu = factor(T, SM_DATA_S(A)) != 0;
  if (!T->use_klu) return (int)(T->last_flag = SUNLS_SUCCESS);
  T->fallbacks++;
  T->last_flag = SUNLinSolSetup(T->klu, A);
  return (int)T->last_flag;
}

/* x = M^-1 b from the factors (d holding 1 / pivot, u holding M_ip / pivot): gather, then up
 * the tree, scaling each value once it has been passed on to its parent, then down the tree,
 * scattering each value once it is final.  The scaling and the scattering sit off the
 * recurrences' critical paths (a value is neither read again on the way up once scaled nor
 * on the way down once scattered), so the ways up and down carry one multiply and one
 * subtraction per step of their recurrences, and two passes over the arrays are saved. */
static void substitute(tree *T, const double *b, double *x) {
  int n = T->n;
  const int *node = T->node, *par = T->par;
  const double *l = T->l, *u = T->u, *d = T->d;
  double *w = T->w;
  for (int k = 0; k < n; ++k) w[k] = b[node[k]];
  for (int k = 0; k < n; ++k) {
    double wk = w[k];
    w[par[k]] -= l[k] * wk; /* a root is its own parent, with l = 0 */
    w[k] = wk * d[k];
  }
  for (int k = n - 1; k >= 0; --k) {
    double wk = w[k] - u[k] * w[par[k]];
    w[k] = wk;
    x[node[k]] = wk;
  }
}

static int tree_solve(SUNLinearSolver LS, SUNMatrix A, N_Vector x, N_Vector b, realtype tol) {
  tree *T = TREE(LS);
  if (T->use_klu) return (int)(T->last_flag = SUNLinSolSolve(T->klu, A, x, b, tol));
  substitute(T, N_VGetArrayPointer(b), N_VGetArrayPointer(x));
  return (int)(T->last_flag = SUNLS_SUCCESS);
}

static sunindextype tree_lastflag(SUNLinearSolver LS) { return TREE(LS)->last_flag; }

static int tree_space(SUNLinearSolver LS, long *lenrw, long *leniw) {
  tree *T = TREE(LS);
  long krw = 0, kiw = 0;
  int f = SUNLinSolSpace(T->klu, &krw, &kiw);
  if (f != SUNLS_SUCCESS) return f;
  *lenrw = 4L * T->n + krw;
  *leniw = 5L * T->n + kiw;
  return SUNLS_SUCCESS;
}

static int tree_free(SUNLinearSolver LS) {
  if (!LS) return SUNLS_SUCCESS;
  tree_free_content(TREE(LS));
  LS->content = NULL;
  SUNLinSolFreeEmpty(LS);
  return SUNLS_SUCCESS;
}

SUNLinearSolver mo_tree_solver(N_Vector tmpl, SUNMatrix A, const mo_csr *p, SUNContext ctx) {
  tree *T = calloc(1, sizeof *T);
  if (!T) return NULL;
  T->n = p->n;
  if (alloc_arrays(T, p->n) != 0 || plan(T, p) != 0 || !(T->klu = SUNLinSol_KLU(tmpl, A, ctx))) {
    tree_free_content(T);
    return NULL;
  }
  SUNLinearSolver LS = SUNLinSolNewEmpty(ctx);
  if (!LS) {
    tree_free_content(T);
    return NULL;
  }
  LS->content = T;
  LS->ops->gettype = tree_gettype;
  LS->ops->getid = tree_getid;
  LS->ops->initialize = tree_initialize;
  LS->ops->setup = tree_setup;
  LS->ops->solve = tree_solve;
  LS->ops->lastflag = tree_lastflag;
  LS->ops->space = tree_space;
  LS->ops->free = tree_free;
  return LS;
}

long mo_tree_fallbacks(SUNLinearSolver LS) {
  return LS && LS->ops && LS->ops->setup == tree_setup ? TREE(LS)->fallbacks : 0;
}
