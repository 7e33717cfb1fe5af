/*
 * engine/sparse.h: compressed-sparse-row (CSR) patterns of the Jacobians
 * that morpho assembles through add(i, j, value) calls.
 *
 * A Jacobian assembly (mo_system_jacobian, IDA's residual Jacobian) is a
 * fixed sequence of add calls whose (i, j) depend on the network's
 * structure only, never on the state.  The pattern is built once from that
 * sequence (mo_csr_build): the sorted, de-duplicated entries of each row,
 * the diagonal always included (the integrators add gamma * I in place),
 * and slot[k], the position in the CSR arrays of the k-th add call.  An
 * assembly then fills the values with data[slot[k++]] += value
 * (mo_csr_add): O(calls), no search and no allocation.
 *
 * For the network ODE the pattern is the graph Laplacian's: one row per
 * dynamic actuator, the diagonal plus one entry per restrictor end that is
 * another dynamic actuator, so nnz = ndyn + 2 * (dynamic-dynamic edges).
 */
#ifndef MORPHO_ENGINE_SPARSE_H
#define MORPHO_ENGINE_SPARSE_H

#include "base/error.h"

/** Adds value to entry (i, j) of the matrix behind ctx. */
typedef void (*mo_add_fn)(void *ctx, int i, int j, double value);

/** One assembly's add calls from src (the values are not used for the pattern). */
typedef void (*mo_csr_emit_fn)(const void *src, mo_add_fn add, void *ctx);

/** The pattern of an n x n Jacobian. */
typedef struct mo_csr {
  int n;       /**< rows (= columns) */
  int nnz;     /**< stored entries */
  int ncall;   /**< add calls of one assembly */
  int *rowptr; /**< n + 1 row starts */
  int *col;    /**< nnz column indices, ascending within each row */
  int *slot;   /**< ncall CSR positions, one per add call in order */
  int mu, ml;  /**< upper and lower bandwidths: max(j - i), max(i - j) over the entries */
} mo_csr;

/** Build the pattern of an n x n matrix from the add calls of emit(src). */
int mo_csr_build(mo_csr *p, int n, mo_csr_emit_fn emit, const void *src, mo_error *err);

/** Free the arrays of a pattern (a zeroed pattern is fine). */
void mo_csr_free(mo_csr *p);

/** The fill state of one assembly: values go to data[slot[k++]]. */
typedef struct mo_csr_fill {
  double *data;
  const int *slot;
  int k;
} mo_csr_fill;

/** Start an assembly into the nnz values data (zeroed here). */
void mo_csr_fill_begin(mo_csr_fill *f, const mo_csr *p, double *data);

/** mo_add_fn of a fill (ctx: mo_csr_fill *); i and j are implied by the call's place. */
void mo_csr_add(void *ctx, int i, int j, double value);

/** Position of entry (i, j) in the pattern, or -1 when it is not stored. */
int mo_csr_find(const mo_csr *p, int i, int j);

#endif
