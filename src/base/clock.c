/* base/clock.c: the monotonic clock (see base/clock.h). */
#include "base/clock.h"

#include <time.h>

double mo_now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
