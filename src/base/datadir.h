/*
 * base/datadir.h: where the shipped data (share/morpho) is.
 *
 * No path of the source tree is compiled in.  The data folder is found, in
 * order, at
 *   1. $MORPHO_DATA_DIR;
 *   2. next to the module that holds this code (the shared library, or the
 *      executable it is linked into): DIR/share/morpho, DIR/../share/morpho
 *      or DIR/../../share/morpho (the build tree stages share/morpho beside
 *      its binaries; an install has bin/ or lib/[multiarch/] beside share/);
 *   3. the install prefix's data folder, MORPHO_INSTALL_DATADIR (set by the
 *      build; the fallback for a library loaded from an unusual place).
 * A candidate counts if it holds actuators/.
 */
#ifndef MORPHO_BASE_DATADIR_H
#define MORPHO_BASE_DATADIR_H

#include <stddef.h>

/** The data folder into buf; returns 0, or -1 (buf then lists what was tried). */
int mo_data_dir(char *buf, size_t len);

/** The folder of the file (shared library or executable) that holds the code at code; 0 or -1. */
int mo_module_dir(const void *code, char *buf, size_t len);

#endif
