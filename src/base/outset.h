/*
 * base/outset.h: a run's output files, committed as one set.
 *
 * Every file of the set is written to a temporary beside its final name
 * (base/fsutil.h).  The commit then
 *   1. flushes and closes every temporary and takes its size and XXH64
 *      checksum (base/xxh64.h; summed as it was written when every byte
 *      went through mo_outset_write, else read back),
 *   2. writes the new manifest.json to a temporary, listing each file, its
 *      size and its checksum (so that what can fail for want of memory or
 *      space fails here, while the old set still stands: nothing renamed),
 *   3. removes the folder's old manifest.json (the old set is no longer
 *      vouched for),
 *   4. renames each temporary onto its name,
 *   5. renames the manifest's temporary onto manifest.json.
 * So a folder whose manifest.json exists holds exactly the set it lists;
 * a run killed anywhere in between leaves no manifest (the files may then
 * be a mix of two runs, and mo_outset_check says so), never a manifest
 * beside files it does not describe.  Temporaries a killed run left behind
 * (.NAME.XXXXXX for the set's names) are removed when the next set is
 * begun in the folder.  An interrupt flag raised while the files are being
 * written or before the commit aborts the set: nothing is renamed.
 *
 * The manifest:
 *   {"format": "morpho-outputs-2",
 *    "files": [{"name": "summary.json", "bytes": 1234, "xxh64": "9f3c..."}, ...]}
 * (format 1 had FNV-1a checksums under "fnv1a64"; `xxhsum -H1 FILE` prints the same XXH64).
 */
#ifndef MORPHO_BASE_OUTSET_H
#define MORPHO_BASE_OUTSET_H

#include <stdio.h>

#include "base/error.h"
#include "base/fsutil.h"
#include "base/xxh64.h"
#include "morpho/hooks.h"

/** Most files in one set. */
#define MO_OUTSET_MAX 16

/** The manifest's file name. */
#define MO_OUTSET_MANIFEST "manifest.json"

/** A set of output files being written. */
typedef struct mo_outset {
  char dir[4096];
  int n;
  mo_afile file[MO_OUTSET_MAX];
  const char *name[MO_OUTSET_MAX]; /**< file names in dir (static strings) */
  long long written[MO_OUTSET_MAX]; /**< bytes that went through mo_outset_write */
  mo_xxh64_state sum[MO_OUTSET_MAX]; /**< their checksum so far */
  const mo_interrupt *stop;        /**< aborts the set when raised (NULL: never) */
  int made_dir;                    /**< mo_outset_begin created dir (an aborted set removes it if empty) */
  /** Test hook: called before each commit step k = 0, 1, ... ("remove manifest", "rename NAME",
   *  "write manifest"); a test ends the process there to check what a kill leaves (NULL: none). */
  void (*at_step)(void *user, int k, const char *step);
  void *user;
} mo_outset;

/**
 * Begin a set in dir (created if needed): removes the temporaries of the
 * given names (and of the manifest) that an earlier killed run left.
 */
int mo_outset_begin(mo_outset *o, const char *dir, const char *const *names, int n, const mo_interrupt *stop,
                    mo_error *err);

/** Open the next file of the set (names[i] of mo_outset_begin, in order); returns its stream or NULL (err set). */
FILE *mo_outset_open(mo_outset *o, int i, int unsynced, mo_error *err);

/**
 * Write len bytes to open file i of the set, checksumming them on the way:
 * a file written only through here is not read back at the commit (one
 * written to its stream directly is).  0, or -1 on a write error.
 */
int mo_outset_write(mo_outset *o, int i, const void *data, size_t len);

/** Open file i of the set and write data into it (forced to disk at the commit unless unsynced). */
int mo_outset_put(mo_outset *o, int i, const char *data, size_t len, int unsynced, mo_error *err);

/** True once the set's interrupt flag is raised. */
int mo_outset_stopped(const mo_outset *o);

/** Commit every opened file and the manifest (see above); on failure or interrupt nothing new is renamed. */
int mo_outset_commit(mo_outset *o, mo_error *err);

/** Remove every temporary of the set (safe after a commit), and the folder if the set made it and it is empty. */
void mo_outset_abort(mo_outset *o);

/**
 * What a folder holds: 1 if its manifest exists and every file it lists
 * has the listed size and checksum, 0 if there is no manifest, -1 (and a
 * message in err) if the manifest and the files disagree.
 */
int mo_outset_check(const char *dir, mo_error *err);

#endif
