/*
 * cli/reproduce/carpet.h: the carpet's part of `morpho reproduce`.
 *
 * problems/carpet-16x16.json (512 actuators: 16 rows of 16 configuration-4
 * cilia, a bore gradient along the rows and a delay between them) simulated
 * with its timeseries reduced to the sources (the full table would be
 * 5.8 MB), written to results/carpet-16x16/ with its phase map
 * (phase-map.csv, phase-map.png), and a section of REPRODUCTION.md: the
 * wave along and across the rows, the swept areas, what the run cost.
 */
#ifndef MORPHO_REPRO_CARPET_H
#define MORPHO_REPRO_CARPET_H

#include "cli/reproduce/reproduce.h"

/** The carpet, its phase map and its REPRODUCTION.md section. */
int mo_repro_carpet(mo_repro *R, mo_error *err);

#endif
