/*
 * report/phasemap.h: the heat map of a carpet's phases (phase-map.png).
 */
#ifndef MORPHO_REPORT_PHASEMAP_H
#define MORPHO_REPORT_PHASEMAP_H

#include "base/error.h"
#include "engine/model.h"
#include "morpho/hooks.h"

/**
 * Draw dir/phase-map.png from dir/phase-map.csv (written by
 * mo_result_write for a scene with a carpet).  MO_EPLOT without gnuplot.
 */
int mo_phase_map_plot(const mo_model *m, const char *dir, const mo_hooks *hooks, mo_error *err);

#endif
