/* base/hooks.c: log lines, the interrupt flag and paced progress (see base/hooks.h). */
#include "base/hooks.h"

#include <stdarg.h>
#include <stdio.h>

#include "base/clock.h"

#define MO_PROGRESS_INTERVAL_DEFAULT_S 10.0

mo_hooks mo_default_hooks(void) {
  mo_hooks h = {NULL, NULL, NULL, NULL, MO_PROGRESS_INTERVAL_DEFAULT_S};
  return h;
}

void mo_interrupt_raise(mo_interrupt *flag) {
  if (flag) __atomic_store_n(&flag->raised, 1, __ATOMIC_SEQ_CST);
}

void mo_interrupt_clear(mo_interrupt *flag) {
  if (flag) __atomic_store_n(&flag->raised, 0, __ATOMIC_SEQ_CST);
}

int mo_interrupt_raised(const mo_interrupt *flag) { return mo_flag_raised(flag); }

void mo_log(const mo_hooks *hooks, mo_log_level level, const char *fmt, ...) {
  if (!hooks || !hooks->log) return;
  char line[2048];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(line, sizeof line, fmt, ap);
  va_end(ap);
  hooks->log(hooks->user, level, line);
}

void mo_ticker_start(mo_ticker *t) {
  t->start = mo_now_s();
  t->next = t->start;
}

void mo_ticker_report(mo_ticker *t, const mo_hooks *hooks, int force, const char *task, long done, long total,
                      const char *detail) {
  if (!hooks || !hooks->progress) return;
  double now = mo_now_s();
  if (!force && now < t->next) return;
  double interval = hooks->progress_interval_s > 0.0 ? hooks->progress_interval_s : MO_PROGRESS_INTERVAL_DEFAULT_S;
  t->next = now + interval;
  mo_progress p;
  p.task = task;
  p.done = done;
  p.total = total;
  p.elapsed_s = now - t->start;
  p.eta_s = (done > 0 && total > 0) ? p.elapsed_s * (double)(total - done) / (double)done : -1.0;
  p.detail = detail ? detail : "";
  hooks->progress(hooks->user, &p);
}
