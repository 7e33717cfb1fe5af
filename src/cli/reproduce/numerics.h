/*
 * cli/reproduce/numerics.h: the numerics lab's part of `morpho reproduce`.
 *
 *  - FIDELITY.md: the model-fidelity ladder on the paper's scenes;
 *  - WORK-PRECISION.md: work-precision charts of every method on
 *    configuration 4, the Fig. 4 array, a stiff scene and a 64-actuator
 *    chain, the Pareto check of the default method, and the stability table.
 */
#ifndef MORPHO_REPRO_NUM_H
#define MORPHO_REPRO_NUM_H

#include "cli/reproduce/reproduce.h"

/** FIDELITY.md (self-contained). */
int mo_repro_fidelity(mo_repro *R, mo_error *err);

/** WORK-PRECISION.md with its charts and the stability table. */
int mo_repro_precision(mo_repro *R, mo_error *err);

#endif
