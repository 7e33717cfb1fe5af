/*
 * base/fsutil.h: atomic file output and directory creation.
 *
 * Results are written to a temporary file in the target's directory and
 * moved onto the target only when complete (mo_move_into_place: an atomic
 * exchange or rename), so an interrupted run never leaves a half-written
 * result.  The data is
 * also forced to disk (fsync) before the rename, so that a power cut
 * cannot leave an empty file under the final name either; a file marked
 * unsynced skips that, for results that are quick to compute again (a
 * simulation's and its manifest: the fsync took longer than the solver on
 * the paper's scenes, see `morpho bench process`).
 */
#ifndef MORPHO_FSUTIL_H
#define MORPHO_FSUTIL_H

#include <stdio.h>

#include "base/error.h"

/** A file being written atomically. */
typedef struct mo_afile {
  FILE *fp;        /**< write here */
  int unsynced;    /**< commit without fsync (set after open) */
  char tmp[4096];  /**< temporary path (next to fp: clearing an unopened file touches one page) */
  char path[4096]; /**< final path */
} mo_afile;

/** An unopened file (what mo_afile_abort may be called on), without touching the path buffers. */
void mo_afile_clear(mo_afile *f);

/** Open a temporary file next to path for writing. */
int mo_afile_open(mo_afile *f, const char *path, mo_error *err);

/** Flush, sync (unless unsynced) and close the temporary file, not yet renamed (removed on failure). */
int mo_afile_close(mo_afile *f, mo_error *err);

/** Flush, sync (unless unsynced), close and rename the temporary file onto its path. */
int mo_afile_commit(mo_afile *f, mo_error *err);

/**
 * Move the complete file tmp onto path (same folder): 0, or -1 with errno as
 * rename(2) sets it.  An existing regular file at path is exchanged with tmp
 * (renameat2 RENAME_EXCHANGE) and then removed under tmp's name; anything
 * else, or a system without the exchange, takes rename(2).  Readers see the
 * old file or the new one, as with rename, but ext4 does not flush the new
 * file's data on the exchange as it does on a rename over an existing file
 * (its auto_da_alloc rule), which cost 0.8 ms of a Fig. 4 simulate (11.2 ms
 * into a used folder against 10.4 ms into a fresh one).
 */
int mo_move_into_place(const char *tmp, const char *path);

/** Close and remove the temporary file (safe to call after a commit). */
void mo_afile_abort(mo_afile *f);

/** Write a whole buffer to path atomically, forced to disk. */
int mo_write_file(const char *path, const char *data, size_t len, mo_error *err);

/**
 * Read a whole regular file of at most max_bytes into a new NUL-terminated
 * buffer (*out, to be freed; *len without the NUL).  A missing, unreadable,
 * non-regular (a device, a FIFO, a folder) or larger file is refused with
 * status and a message naming path and `what` ("scene file", "curve file").
 */
int mo_read_file(const char *path, long max_bytes, const char *what, int status, char **out, size_t *len,
                 mo_error *err);

/** Bytes of a buffer that holds any path the system takes (Linux's PATH_MAX). */
#define MO_PATH_BUF 4096

/** Room kept in an output folder's path for the file names put in it (and their temporaries). */
#define MO_OUT_NAME_RESERVE 64

/**
 * Check, before a run, that its outputs can be written into folder dir:
 * dir fits (with MO_OUT_NAME_RESERVE to spare for the file names), is a
 * folder or can be made one (no component too long, the nearest existing
 * one above it is a writable folder in which an entry can really be made:
 * a probe folder is made there and removed again).  Fails with MO_EARG (an
 * input error, exit status 2) and a message starting with `what` (e.g. "--out").
 */
int mo_check_out_dir(const char *dir, const char *what, mo_error *err);

/** Create a directory and its parents (like mkdir -p). */
int mo_mkdirs(const char *path, mo_error *err);

/** dir + "/" + name into buf; returns 0, or -1 if it does not fit. */
int mo_path_join(char *buf, size_t len, const char *dir, const char *name);

/** True if path exists and is a directory. */
int mo_is_dir(const char *path);

/** True if path exists and is a regular file. */
int mo_is_file(const char *path);

/** Bytes of a UTF-8 byte-order mark at the start of a text of len bytes (as some editors save
 *  one): 3, else 0.  Scenes and curve files skip it. */
size_t mo_bom_length(const char *text, size_t len);

#endif
