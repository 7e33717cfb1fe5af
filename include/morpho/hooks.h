/*
 * morpho/hooks.h: how the library talks back to its caller.
 *
 * The library prints nothing.  Notes, warnings and progress go to
 * callbacks the caller gives (each may be NULL), and a long run stops when
 * the caller raises an interrupt flag it owns.
 *
 *   mo_hooks h = mo_default_hooks();
 *   h.log = my_log;            // void my_log(void *user, mo_log_level, const char *line)
 *   h.progress = my_progress;  // about every h.progress_interval_s seconds
 *   h.interrupt = &my_flag;    // mo_interrupt_raise(&my_flag) from anywhere
 *
 * Callbacks are called only on the thread that made the library call
 * (worker threads of a search never call them), so they need no locking.
 * The interrupt flag may be raised from a signal handler or from another
 * thread.
 */
#ifndef MORPHO_HOOKS_H
#define MORPHO_HOOKS_H

#include "morpho/export.h"

MO_BEGIN_DECLS

/** Levels of a log line. */
typedef enum mo_log_level {
  MO_LOG_DEBUG,   /**< detail for developers */
  MO_LOG_INFO,    /**< what a run is doing (a part starts, a file was written) */
  MO_LOG_WARNING, /**< something the user should know: the result may be doubtful */
  MO_LOG_ERROR    /**< a failure that the call's status also reports */
} mo_log_level;

/** Receives one line of text, without a trailing newline. */
typedef void (*mo_log_fn)(void *user, mo_log_level level, const char *line);

/** The state of a long run. */
typedef struct mo_progress {
  const char *task;  /**< what runs, e.g. "optimize opt-waveform-area" */
  long done;         /**< units finished (tasks, points, runs) */
  long total;        /**< units in all (0: unknown) */
  double elapsed_s;  /**< wall time so far, s */
  double eta_s;      /**< estimated time to go, s (negative: unknown) */
  const char *detail; /**< e.g. "best 354.7 mm^2 after 3989 evaluations" ("" if none) */
} mo_progress;

/** Receives the state of a long run. */
typedef void (*mo_progress_fn)(void *user, const mo_progress *progress);

/** A flag owned by the caller that asks a run to stop. */
typedef struct mo_interrupt {
  int raised; /**< read and written atomically: use the functions below */
} mo_interrupt;

/** Raise the flag.  Async-signal-safe and thread-safe. */
MO_API void mo_interrupt_raise(mo_interrupt *flag);

/** Lower the flag. */
MO_API void mo_interrupt_clear(mo_interrupt *flag);

/** True once the flag is raised (NULL: never). */
MO_API int mo_interrupt_raised(const mo_interrupt *flag);

/** Callbacks and the interrupt flag of a call. */
typedef struct mo_hooks {
  mo_log_fn log;               /**< log lines (NULL: dropped) */
  mo_progress_fn progress;     /**< progress (NULL: none) */
  void *user;                  /**< passed to both callbacks */
  mo_interrupt *interrupt;     /**< stop when raised (NULL: never) */
  double progress_interval_s;  /**< seconds between progress calls (default 10) */
} mo_hooks;

/** No callbacks, no interrupt flag, progress every 10 s. */
MO_API mo_hooks mo_default_hooks(void);

MO_END_DECLS

#endif
