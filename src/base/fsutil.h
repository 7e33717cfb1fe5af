/*
 * base/fsutil.h: atomic file output and directory creation.
 *
 * Results are written to a temporary file in the target's directory and
 * renamed over the target only when complete (rename is atomic on POSIX),
 * so an interrupted run never leaves a half-written result.
 */
#ifndef MORPHO_FSUTIL_H
#define MORPHO_FSUTIL_H

#include <stdio.h>

#include "morpho/status.h"

/** A file being written atomically. */
typedef struct mo_afile {
  FILE *fp;        /**< write here */
  char path[4096]; /**< final path */
  char tmp[4096];  /**< temporary path */
} mo_afile;

/** Open a temporary file next to path for writing. */
int mo_afile_open(mo_afile *f, const char *path, mo_error *err);

/** Flush, sync, close and rename the temporary file onto its path. */
int mo_afile_commit(mo_afile *f, mo_error *err);

/** Close and remove the temporary file (safe to call after a commit). */
void mo_afile_abort(mo_afile *f);

/** Write a whole buffer to path atomically. */
int mo_write_file(const char *path, const char *data, size_t len, mo_error *err);

/** Create a directory and its parents (like mkdir -p). */
int mo_mkdirs(const char *path, mo_error *err);

/** True if path exists and is a directory. */
int mo_is_dir(const char *path);

/** True if path exists and is a regular file. */
int mo_is_file(const char *path);

#endif
