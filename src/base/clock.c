/* base/clock.c: the monotonic clock and thread CPU time (see base/clock.h). */
#include "base/clock.h"

#include <time.h>

static double seconds_on(clockid_t clock) {
  struct timespec ts;
  clock_gettime(clock, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double mo_now_s(void) { return seconds_on(CLOCK_MONOTONIC); }

double mo_thread_cpu_s(void) { return seconds_on(CLOCK_THREAD_CPUTIME_ID); }
