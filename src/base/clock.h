/*
 * base/clock.h: the monotonic clock, in seconds.
 */
#ifndef MORPHO_BASE_CLOCK_H
#define MORPHO_BASE_CLOCK_H

/** Seconds on CLOCK_MONOTONIC (an arbitrary origin; differences are wall time). */
double mo_now_s(void);

#endif
