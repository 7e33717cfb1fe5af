/*
 * engine/steppers/nvector.h: the N_Vector of morpho's SUNDIALS steppers.
 *
 * A standard serial vector (N_VNew_Serial: its ID is SUNDIALS_NVEC_SERIAL,
 * so the dense, band and KLU linear solvers, N_VGetArrayPointer and
 * NV_DATA_S work on it as on any serial vector) whose arithmetic operations
 * are morpho's own, compiled with the project's optimisation: Debian 12's
 * SUNDIALS 6.4.1 is built without optimisation, and on a 1024-actuator chain
 * its serial vector operations took about a third of the solver's time.
 *
 * Every operation returns exactly the doubles of SUNDIALS 6.4.1's serial
 * vector (the same formulas, special cases and summation order; see
 * nvector.c), so a simulation is the same bit for bit with either vector.
 * The integrators clone their work vectors from the ones they are given
 * (N_VClone copies the operations table), so those inherit the operations.
 *
 * mo_data.nvector (engine/data.h) chooses, for the tests and `morpho bench
 * nvector`, which vector the steppers make: morpho's (the default) or the
 * stock serial one.
 */
#ifndef MORPHO_STEPPERS_NVECTOR_H
#define MORPHO_STEPPERS_NVECTOR_H

#include <nvector/nvector_serial.h>

/** Which operations a stepper's vectors carry (mo_data.nvector). */
typedef enum mo_nvector_kind {
  MO_NVECTOR_MORPHO = 0, /**< mo_nvector_new: morpho's operations (the default) */
  MO_NVECTOR_STOCK = 1   /**< N_VNew_Serial: SUNDIALS' serial operations */
} mo_nvector_kind;

/**
 * A serial vector of length n with morpho's operations (fused and vector
 * array operations off, as N_VNew_Serial leaves them); NULL when out of
 * memory.  Free it with N_VDestroy.
 */
N_Vector mo_nvector_new(sunindextype n, SUNContext ctx);

/** mo_nvector_new, or N_VNew_Serial for MO_NVECTOR_STOCK. */
N_Vector mo_nvector_make(int kind, sunindextype n, SUNContext ctx);

/**
 * Turn the fused and vector array operations on or off, as
 * N_VEnableFusedOps_Serial does: morpho's for a vector of mo_nvector_new,
 * SUNDIALS' for a stock serial vector.  0 on success, -1 without a vector.
 */
int mo_nvector_enable_fused(N_Vector v, int on);

/** True if v carries morpho's operations. */
int mo_nvector_is_morpho(N_Vector v);

#endif
