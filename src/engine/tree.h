/*
 * engine/tree.h: a direct linear solver for Newton matrices whose pattern
 * is a forest (chains, k-ary trees, cilia carpets on a tree of tubes).
 *
 * The Newton matrix M = I - gamma J of the network ODE has the pattern of
 * the graph of dynamic actuators (engine/sparse.h).  When that graph has no
 * cycle, Gaussian elimination in an order that takes every node after all
 * of its children (leaves first) creates no fill: eliminating node i with
 * parent p changes only p's diagonal,
 *     l_i = M_pi / d_i,   d_p <- d_p - l_i M_ip,
 * and a solve is one pass up the tree and one pass down,
 *     w_p <- w_p - l_i w_i (leaves first),   x_i = (w_i - M_ip x_p) / d_i (root first).
 * That is O(n) flops and memory with unit-stride loops, against KLU's
 * general sparse LU with its permutations and scaling.
 *
 * Elimination without pivoting is stable while no |d_i| is small against
 * the column entry it eliminates.  A setup with some
 * |d_i| < MO_TREE_PIVOT_TOL |M_pi| (KLU's own threshold for leaving the
 * diagonal; it can happen on the negative-slope branch of a PV curve, where
 * dp/dv < 0 makes M lose diagonal dominance at a long step), or a zero root
 * pivot, hands that setup and its solves to KLU on the same matrix, so the
 * answer never rests on a poor pivot.  The count of such setups is kept
 * (mo_tree_fallbacks).
 */
#ifndef MORPHO_ENGINE_TREE_H
#define MORPHO_ENGINE_TREE_H

#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nvector.h>

#include "engine/sparse.h"

/** KLU's default partial-pivoting tolerance (klu_defaults: Common->tol = 0.001). */
#define MO_TREE_PIVOT_TOL 1e-3

/** 1 if the pattern's off-diagonal entries form a forest (symmetric, no cycle), else 0; -1 out of memory. */
int mo_csr_is_forest(const mo_csr *p);

/**
 * The tree solver for the CSR matrix A (a SUNSparseMatrix with pattern p,
 * which must be a forest and must outlive the solver).  NULL when out of
 * memory.  Freed with SUNLinSolFree.
 */
SUNLinearSolver mo_tree_solver(N_Vector tmpl, SUNMatrix A, const mo_csr *p, SUNContext ctx);

/** Setups of a tree solver that went to KLU (poor pivot), or 0 for another solver. */
long mo_tree_fallbacks(SUNLinearSolver LS);

#endif
