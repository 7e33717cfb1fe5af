/* base/version.c: the library's version (see morpho/version.h). */
#include "morpho/version.h"

int mo_version(void) { return MORPHO_VERSION_NUMBER; }

const char *mo_version_string(void) { return MORPHO_VERSION_STRING; }
