/*
 * morpho/precision.h: work-precision charts (`morpho bench precision`).
 * (Declared here so that `morpho bench` can dispatch to it.)
 */
#ifndef MORPHO_PRECISION_H
#define MORPHO_PRECISION_H

/** `morpho bench precision ARGS`; returns the exit status. */
int mo_cmd_precision(int argc, char **argv);

#endif
