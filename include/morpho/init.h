/*
 * morpho/init.h: the one optional set-up call.
 *
 * mo_init() turns GSL's error handler off (it aborts by default; morpho
 * checks every GSL return value instead).  GSL has one handler per process,
 * so this is process-wide.  Calling it is optional: the first call that
 * loads a scene, a curve or makes simulation data does the same, once.  A
 * program that installs its own GSL handler should do so after its first
 * morpho call.  Safe to call from several threads, and more than once.
 */
#ifndef MORPHO_INIT_H
#define MORPHO_INIT_H

#include "morpho/export.h"

MO_BEGIN_DECLS

/** Prepare the process for morpho (optional; see above).  Returns MO_OK. */
MO_API int mo_init(void);

MO_END_DECLS

#endif
