/*
 * morpho/version.h: the version of the API and of the library.
 *
 * MORPHO_VERSION_* describe the headers a program was compiled with;
 * mo_version() and mo_version_string() the library it runs with.  The
 * build reads the version from this file (CMakeLists.txt), so it is
 * written in one place.
 */
#ifndef MORPHO_VERSION_H
#define MORPHO_VERSION_H

#include "morpho/export.h"

#define MORPHO_VERSION_MAJOR 0
#define MORPHO_VERSION_MINOR 2
#define MORPHO_VERSION_PATCH 0
#define MORPHO_VERSION_STRING "0.2.0"

/** The version as one number, e.g. 200 for 0.2.0: major * 10000 + minor * 100 + patch. */
#define MORPHO_VERSION_NUMBER (MORPHO_VERSION_MAJOR * 10000 + MORPHO_VERSION_MINOR * 100 + MORPHO_VERSION_PATCH)

MO_BEGIN_DECLS

/** The library's version as MORPHO_VERSION_NUMBER. */
MO_API int mo_version(void);

/** The library's version as text, e.g. "0.2.0". */
MO_API const char *mo_version_string(void);

MO_END_DECLS

#endif
