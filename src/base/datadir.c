/* base/datadir.c: locate share/morpho (see base/datadir.h). */
#define _GNU_SOURCE /* dladdr */
#include "base/datadir.h"

#include <dlfcn.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/fsutil.h"

static int has_actuators(const char *dir) {
  char p[4200];
  return mo_path_join(p, sizeof p, dir, "actuators") == 0 && mo_is_dir(p);
}

int mo_module_dir(const void *code, char *buf, size_t len) {
  Dl_info info;
  if (!dladdr(code, &info) || !info.dli_fname) return -1;
  char real[PATH_MAX]; /* the caller's buffer: realpath allocates nothing, so it cannot fail for want of memory */
  if (!realpath(info.dli_fname, real)) return -1;
  char *slash = strrchr(real, '/');
  if (slash) *slash = '\0';
  snprintf(buf, len, "%s", real);
  return 0;
}

int mo_data_dir(char *buf, size_t len) {
  const char *env = getenv("MORPHO_DATA_DIR");
  if (env && *env && has_actuators(env)) {
    snprintf(buf, len, "%s", env);
    return 0;
  }
  char mod[4096];
  if (mo_module_dir((const void *)&mo_data_dir, mod, sizeof mod) == 0) {
    static const char *const rel[] = {"share/morpho", "../share/morpho", "../../share/morpho"};
    for (size_t i = 0; i < sizeof rel / sizeof rel[0]; ++i) {
      char cand[4200];
      if (mo_path_join(cand, sizeof cand, mod, rel[i]) == 0 && has_actuators(cand)) {
        char real[PATH_MAX]; /* as above: the same path every call (the curve cache keys on it) */
        snprintf(buf, len, "%s", realpath(cand, real) ? real : cand);
        return 0;
      }
    }
  }
#ifdef MORPHO_INSTALL_DATADIR
  if (has_actuators(MORPHO_INSTALL_DATADIR)) {
    snprintf(buf, len, "%s", MORPHO_INSTALL_DATADIR);
    return 0;
  }
#endif
#ifdef MORPHO_INSTALL_DATADIR
  snprintf(buf, len, "$MORPHO_DATA_DIR, share/morpho beside the library, %s", MORPHO_INSTALL_DATADIR);
#else
  snprintf(buf, len, "$MORPHO_DATA_DIR, share/morpho beside the library");
#endif
  return -1;
}
