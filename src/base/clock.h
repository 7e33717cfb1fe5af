/*
 * base/clock.h: the monotonic clock and the calling thread's CPU time, in seconds.
 */
#ifndef MORPHO_BASE_CLOCK_H
#define MORPHO_BASE_CLOCK_H

/** Seconds on CLOCK_MONOTONIC (an arbitrary origin; differences are wall time). */
double mo_now_s(void);

/** CPU seconds of the calling thread (CLOCK_THREAD_CPUTIME_ID; an arbitrary origin). */
double mo_thread_cpu_s(void);

#endif
