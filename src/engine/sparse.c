/*
 * engine/sparse.c: CSR patterns from an assembly's add calls (see
 * engine/sparse.h).  Building costs O(calls log(row length)) once per
 * model; filling is one indexed add per call.
 */
#include "engine/sparse.h"

#include <stdlib.h>
#include <string.h>

/* What the two passes over the add calls collect. */
typedef struct recorder {
  int k;      /* calls seen */
  int cap;    /* room in ci and cj (the first pass's count) */
  int *ci, *cj; /* their (i, j), second pass only */
} recorder;

static void record_call(void *ctx, int i, int j, double value) {
  (void)value;
  recorder *r = ctx;
  if (r->ci && r->k < r->cap) {
    r->ci[r->k] = i;
    r->cj[r->k] = j;
  }
  r->k++;
}

static int cmp_int(const void *a, const void *b) {
  int x = *(const int *)a, y = *(const int *)b;
  return (x > y) - (x < y);
}

int mo_csr_find(const mo_csr *p, int i, int j) {
  int lo = p->rowptr[i], hi = p->rowptr[i + 1];
  while (lo < hi) {
    int mid = lo + (hi - lo) / 2;
    if (p->col[mid] < j) lo = mid + 1;
    else hi = mid;
  }
  return lo < p->rowptr[i + 1] && p->col[lo] == j ? lo : -1;
}

/* Rows of the calls plus the diagonal, sorted and de-duplicated, into p. */
static int compress_rows(mo_csr *p, const recorder *r) {
  int n = p->n;
  int *count = calloc((size_t)n + 1, sizeof *count);
  int *cols = malloc(((size_t)r->k + (size_t)n) * sizeof *cols);
  p->rowptr = calloc((size_t)n + 1, sizeof *p->rowptr);
  if (!count || !cols || !p->rowptr) {
    free(count);
    free(cols);
    return -1;
  }
  for (int k = 0; k < r->k; ++k) count[r->ci[k] + 1]++;
  for (int i = 0; i < n; ++i) count[i + 1] += count[i] + 1; /* + the diagonal */
  int *next = p->rowptr; /* borrowed as the fill cursor of each row */
  for (int i = 0; i < n; ++i) {
    next[i] = count[i];
    cols[next[i]++] = i;
  }
  for (int k = 0; k < r->k; ++k) cols[next[r->ci[k]]++] = r->cj[k];
  int nnz = 0;
  p->rowptr[0] = 0;
  for (int i = 0; i < n; ++i) {
    int a = count[i], b = count[i + 1];
    qsort(cols + a, (size_t)(b - a), sizeof *cols, cmp_int);
    int start = nnz;
    for (int q = a; q < b; ++q)
      if (nnz == start || cols[nnz - 1] != cols[q]) cols[nnz++] = cols[q];
    p->rowptr[i + 1] = nnz; /* rowptr[i + 1] is not read again as a cursor */
  }
  free(count);
  p->nnz = nnz;
  p->col = realloc(cols, ((size_t)nnz > 0 ? (size_t)nnz : 1) * sizeof *cols);
  if (!p->col) {
    free(cols);
    return -1;
  }
  return 0;
}

static void bandwidths(mo_csr *p) {
  p->mu = p->ml = 0;
  for (int i = 0; i < p->n; ++i)
    for (int q = p->rowptr[i]; q < p->rowptr[i + 1]; ++q) {
      int d = p->col[q] - i;
      if (d > p->mu) p->mu = d;
      if (-d > p->ml) p->ml = -d;
    }
}

int mo_csr_build(mo_csr *p, int n, mo_csr_emit_fn emit, const void *src, mo_error *err) {
  memset(p, 0, sizeof *p);
  p->n = n;
  recorder r = {0, 0, NULL, NULL};
  emit(src, record_call, &r);
  p->ncall = r.k;
  r.ci = malloc(((size_t)r.k + 1) * sizeof *r.ci);
  r.cj = malloc(((size_t)r.k + 1) * sizeof *r.cj);
  p->slot = malloc(((size_t)r.k + 1) * sizeof *p->slot);
  int ok = r.ci && r.cj && p->slot, same = 1;
  if (ok) {
    r.cap = r.k;
    r.k = 0;
    emit(src, record_call, &r);
    same = r.k == p->ncall;
    ok = same && compress_rows(p, &r) == 0;
  }
  for (int k = 0; ok && k < p->ncall; ++k) p->slot[k] = mo_csr_find(p, r.ci[k], r.cj[k]);
  free(r.ci);
  free(r.cj);
  int ncall = p->ncall;
  if (!ok) mo_csr_free(p);
  if (!same)
    return mo_fail(err, MO_EINTERNAL, "the Jacobian's add calls changed between two passes (%d, then %d calls), expected a sequence fixed by the structure",
                   ncall, r.k);
  if (!ok) return mo_fail(err, MO_ENOMEM, "out of memory for the Jacobian's sparsity pattern (%d calls)", ncall);
  bandwidths(p);
  return MO_OK;
}

void mo_csr_free(mo_csr *p) {
  free(p->rowptr);
  free(p->col);
  free(p->slot);
  p->rowptr = p->col = p->slot = NULL;
  p->nnz = p->ncall = 0;
}

void mo_csr_fill_begin(mo_csr_fill *f, const mo_csr *p, double *data) {
  memset(data, 0, (size_t)p->nnz * sizeof *data);
  f->data = data;
  f->slot = p->slot;
  f->k = 0;
}

void mo_csr_add(void *ctx, int i, int j, double value) {
  (void)i;
  (void)j;
  mo_csr_fill *f = ctx;
  f->data[f->slot[f->k++]] += value;
}
