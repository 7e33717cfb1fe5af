/* cli/console.c: log, progress and signals for the tool (see cli/console.h). */
#include "cli/console.h"
#include "base/hooks.h"
#include "engine/check.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "morpho/status.h"

/* Seconds between progress lines on a terminal, and otherwise. */
#define PROGRESS_TTY_S 0.5
#define PROGRESS_PLAIN_S 10.0

static mo_interrupt g_interrupt; /* the one place a signal lands */

static void on_signal(int sig) {
  (void)sig;
  int saved = errno;
  mo_interrupt_raise(&g_interrupt);
  errno = saved;
}

mo_interrupt *mo_cli_interrupt(void) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  return &g_interrupt;
}

int mo_cli_spare_core(void) { return sysconf(_SC_NPROCESSORS_ONLN) > 1; }

int mo_cli_exit_code(int status) {
  if (status == MO_OK) return 0;
  if (mo_status_is_input(status)) return 2;
  if (status == MO_EINTERRUPTED) return 130;
  return 1;
}

void mo_cli_print_failure(const char *cmd, int status, const char *msg) {
  if (mo_status_is_input(status))
    fprintf(stderr, "%s\n", msg);
  else
    fprintf(stderr, "morpho %s: %s\n", cmd, msg);
}

void mo_console_end_line(mo_console *c) {
  if (c->line_open) fputc('\n', stderr);
  c->line_open = 0;
}

static void console_log(void *user, mo_log_level level, const char *line) {
  mo_console *c = user;
  if (c->quiet && level < MO_LOG_WARNING) return;
  mo_console_end_line(c);
  const char *prefix = level == MO_LOG_WARNING ? "warning: " : level == MO_LOG_ERROR ? "error: " : "";
  fprintf(stderr, "%s%s\n", prefix, line);
}

static void format_duration(double s, char *buf, size_t len) {
  if (!(s >= 0.0) || !isfinite(s)) snprintf(buf, len, "?");
  else if (s < 120.0) snprintf(buf, len, "%.0f s", s);
  else if (s < 7200.0) snprintf(buf, len, "%.1f min", s / 60.0);
  else snprintf(buf, len, "%.1f h", s / 3600.0);
}

static void console_progress(void *user, const mo_progress *p) {
  mo_console *c = user;
  if (c->quiet) return;
  char el[32], eta[32], share[64];
  format_duration(p->elapsed_s, el, sizeof el);
  format_duration(p->eta_s, eta, sizeof eta);
  if (p->total > 0)
    snprintf(share, sizeof share, "%ld/%ld (%.0f%%)", p->done, p->total, 100.0 * (double)p->done / (double)p->total);
  else
    snprintf(share, sizeof share, "%ld", p->done);
  if (c->tty) {
    fprintf(stderr, "\r  %s: %s, %s elapsed, ETA %s%s%s   ", p->task, share, el, eta, p->detail[0] ? "; " : "", p->detail);
    c->line_open = 1;
  } else {
    fprintf(stderr, "progress: %s: %s, %s elapsed, ETA %s%s%s\n", p->task, share, el, eta, p->detail[0] ? "; " : "", p->detail);
  }
  fflush(stderr);
}

void mo_console_part(const mo_hooks *hooks, mo_ticker *t, const char *command, int i, int n, const char *part) {
  char detail[128];
  snprintf(detail, sizeof detail, "part %s", part);
  mo_ticker_report(t, hooks, 1, command, i, n, detail);
}

mo_hooks mo_console_print(mo_console *c, int quiet) {
  c->quiet = quiet;
  c->tty = isatty(STDERR_FILENO);
  c->line_open = 0;
  mo_hooks h = mo_default_hooks();
  h.log = console_log;
  h.progress = console_progress;
  h.user = c;
  h.progress_interval_s = c->tty ? PROGRESS_TTY_S : PROGRESS_PLAIN_S;
  return h;
}

int mo_console_warnings(const mo_hooks *hooks, const mo_warnings *L) {
  for (int i = 0; i < L->n; ++i) {
    char line[2048];
    mo_warning_line(&L->w[i], line, sizeof line);
    mo_log(hooks, MO_LOG_WARNING, "%s", line);
  }
  return L->n;
}

mo_hooks mo_console_start(mo_console *c, int quiet) {
  mo_hooks h = mo_console_print(c, quiet);
  h.interrupt = mo_cli_interrupt();
  return h;
}
