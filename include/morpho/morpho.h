/*
 * morpho/morpho.h: the whole public API of morpho.
 *
 * morpho designs networks of soft inflatable actuators sequenced by their
 * own mechanics (Milana et al. 2022).  Link with `pkg-config --cflags
 * --libs morpho` or CMake's find_package(morpho) and target morpho::morpho.
 *
 *   morpho/init.h       the optional mo_init()
 *   morpho/version.h    MORPHO_VERSION_* and mo_version()
 *   morpho/status.h     status codes and mo_error
 *   morpho/hooks.h      log and progress callbacks, the interrupt flag
 *   morpho/scene.h      scenes: load, parse, build, edit
 *   morpho/simulate.h   model, data, mo_simulate, mo_simulate_scene
 *   morpho/result.h     metrics, warnings, series, summary, files
 *   morpho/search.h     sweeps and optimisation
 */
#ifndef MORPHO_MORPHO_H
#define MORPHO_MORPHO_H

#include "morpho/export.h"
#include "morpho/hooks.h"
#include "morpho/init.h"
#include "morpho/result.h"
#include "morpho/scene.h"
#include "morpho/search.h"
#include "morpho/simulate.h"
#include "morpho/status.h"
#include "morpho/version.h"

#endif
