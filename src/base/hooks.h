/*
 * base/hooks.h: the library's side of morpho/hooks.h.
 *
 * mo_log formats a line for the caller's log callback; mo_stop_requested
 * reads the interrupt flag (NULL hooks or flag: never); a mo_ticker paces
 * progress calls to the hooks' interval.
 */
#ifndef MORPHO_BASE_HOOKS_H
#define MORPHO_BASE_HOOKS_H

#include "morpho/hooks.h"

/** Format a line for hooks->log (nothing if hooks or the callback is NULL). */
void mo_log(const mo_hooks *hooks, mo_log_level level, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/** True once the flag is raised (NULL: never): mo_interrupt_raised's load, inline. */
static inline int mo_flag_raised(const mo_interrupt *flag) {
  return flag ? __atomic_load_n(&flag->raised, __ATOMIC_RELAXED) != 0 : 0;
}

/** True once the hooks' interrupt flag is raised; inline, since the right-hand side asks at every call. */
static inline int mo_stop_requested(const mo_hooks *hooks) { return hooks && mo_flag_raised(hooks->interrupt); }

/** Paces progress calls. */
typedef struct mo_ticker {
  double start;  /**< monotonic start time, s */
  double next;   /**< time of the next progress call, s */
} mo_ticker;

/** Start a ticker now. */
void mo_ticker_start(mo_ticker *t);

/**
 * Call hooks->progress with (task, done, total, detail) if its interval has
 * passed since the last call, or always when force is set; the elapsed
 * time and the estimate to go come from the ticker.
 */
void mo_ticker_report(mo_ticker *t, const mo_hooks *hooks, int force, const char *task, long done, long total,
                      const char *detail);

#endif
