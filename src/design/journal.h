/*
 * design/journal.h: the append-only journal of a sweep or search, for
 * --resume.
 *
 * Text, one line per finished task, in the order tasks finish:
 *
 *   morpho-journal 1 kind=sweep morpho=0.2.0 scene=89ab...ef tasks=625   (header)
 *   17 <the task's record: design, metrics, ...> #1a2b3c4d                 (a task)
 *
 * The header carries the morpho version and a 64-bit FNV-1a checksum of
 * the scene, its search block and the settings that define the tasks
 * (design/tasks.h, mo_tasks_checksum); a journal whose header differs is
 * refused.  Each task line ends with the FNV-1a 32-bit checksum of what
 * precedes it, so a line cut by a kill (or a disk that lost the tail
 * after a power cut) is detected: the last line, if damaged, is dropped
 * and the file is cut back to the last good line before appending; a
 * damaged line followed by good ones is refused (the journal was edited
 * or the disk is failing).
 *
 * Every line goes to the kernel with one write(2) as soon as it is
 * appended, so a killed process loses nothing; fsync(2) runs in batches
 * (JOURNAL_SYNC_TASKS lines or JOURNAL_SYNC_S seconds, whichever first),
 * which bounds what a power cut can lose without paying a disk flush per
 * task (results/DISTRIBUTED.md measures the cost).  One writer: the
 * thread that owns the journal (rank 0's main thread).
 */
#ifndef MORPHO_DESIGN_JOURNAL_H
#define MORPHO_DESIGN_JOURNAL_H

#include <stdint.h>

#include "base/error.h"

/** An open journal. */
typedef struct mo_journal mo_journal;

/**
 * Open path for a run of ntask tasks of kind ("sweep", "optimize") whose
 * scene and settings hash to sum.  resume = 0 starts a new journal (an old
 * one is replaced); resume = 1 reads the finished tasks of an existing one
 * (a missing journal starts a new one) and refuses, with MO_EARG and a
 * message, a journal of another kind, scene, settings or morpho version.
 */
int mo_journal_open(mo_journal **out, const char *path, const char *kind, uint64_t sum, long ntask, int resume,
                    mo_error *err);

/** The record of finished task id read from the journal, or NULL. */
const char *mo_journal_find(const mo_journal *J, long id);

/** Tasks read back from the journal, and whether a damaged last line was dropped. */
long mo_journal_replayed(const mo_journal *J);
int mo_journal_dropped_tail(const mo_journal *J);

/** Append finished task id with its record (no newline in it). */
int mo_journal_append(mo_journal *J, long id, const char *record, size_t len, mo_error *err);

/** Sync what is left and close; returns the first failure of a deferred sync. NULL is a no-op. */
int mo_journal_close(mo_journal *J, mo_error *err);

/** Seconds spent in write and fsync so far (for the cost measurement). */
double mo_journal_io_s(const mo_journal *J);

/** FNV-1a 64-bit hash of len bytes, continued from h (start with MO_FNV64_INIT). */
#define MO_FNV64_INIT 0xcbf29ce484222325ULL
uint64_t mo_fnv64(uint64_t h, const void *data, size_t len);

#endif
