/*
 * analysis/pipe.h: a sink that hands its samples to a thread of its own.
 *
 * A streamed cycle is analysed while it is integrated (analysis/stream.h):
 * the integrator calls its sink at every step, and on a carpet the analysis
 * of a sample costs more than the step that made it (perf on carpet-16x16:
 * the first pass 23 % of the run; the integration of its cycle, estimated as
 * one of the run's 7 cycle-equivalents of the integration's share, 10 %).
 * A pipe runs the wrapped sink on a worker thread, so that the two overlap
 * on two cores:
 *   - sample() copies the sample (t, flags, the nact volumes and the nsrc
 *     source pressures) into the next free slot of a ring and returns;
 *     begin() puts a marker in the ring;
 *   - the worker takes the slots in order and calls the wrapped sink's
 *     sample or begin with the copy;
 *   - each side sleeps only when it cannot go on: the integrator when the
 *     ring is full (woken when half of it is free), the worker when it
 *     holds less than half a ring (woken at half full, or at the end), so
 *     that one wake-up serves many samples.
 * The wrapped sink sees the same calls in the same order as without the
 * pipe, one at a time, so its results are the same bit for bit.  It must
 * not touch the data while sampling (the analyser evaluates the curves
 * with accelerators of its own), and its results may be read only after
 * mo_pipe_stop.
 */
#ifndef MORPHO_ANALYSIS_PIPE_H
#define MORPHO_ANALYSIS_PIPE_H

#include "engine/data.h"
#include "engine/model.h"

/** Bytes of samples the ring holds at most (its slots: MO_PIPE_SLOTS_MIN to _MAX). */
#define MO_PIPE_RING_BYTES (1L << 20)
#define MO_PIPE_SLOTS_MIN 8
#define MO_PIPE_SLOTS_MAX 256

/**
 * Actuators from which a streamed analysis goes through a pipe when the
 * data asks for one (mo_data_set_analysis_thread); below it the analysis of
 * a sample is too short for the hand-over to pay.  Measured on this 2-core
 * machine: whole `morpho simulate` processes of streamed chains, binary
 * trees and carpets (the `bench scale` families, two cycles), with and
 * without the pipe, 5 runs in turn, medians; the pipe against inline:
 *   16 actuators   chain +2.1 %, tree +2.0 %, carpet -1.5 %
 *   32             chain -3.5 %, tree +0.4 %, carpet -8.8 %
 *   64             chain -6.8 %, tree -4.7 %, carpet -12.5 %
 *   256            chain -11 %,  tree -10 %,  carpet -22 %
 */
#define MO_PIPE_MIN_ACTUATORS 32

typedef struct mo_pipe mo_pipe;

/**
 * Start a pipe in front of inner (copied) for samples of nact volumes and
 * nsrc pressures; d is passed on to inner's calls.  MO_ENOMEM, or MO_EIO
 * when the thread cannot start (the caller then uses inner itself).
 */
int mo_pipe_start(const mo_sink *inner, mo_data *d, int nact, int nsrc, mo_pipe **out);

/** The sink that feeds the pipe. */
mo_sink mo_pipe_sink(mo_pipe *p);

/**
 * Wait until the worker has taken every sample, join it and free the pipe;
 * NULL is a no-op.  MO_EINTERNAL (with the call and its error) when a
 * pthread call of the pipe failed, although every sample was taken
 * (pipe.c); else MO_OK.
 */
int mo_pipe_stop(mo_pipe *p, mo_error *err);

/** Whether the data asks for an analysis thread and the model has at least MO_PIPE_MIN_ACTUATORS actuators. */
int mo_pipe_wanted(const mo_model *m, const mo_data *d);

/** An engine run that feeds a sink (mo_sim_run, mo_sim_replay). */
typedef int (*mo_pipe_run_fn)(const mo_model *m, mo_data *d, const mo_sink *sink, mo_error *err);

/**
 * run(m, d, sink) for a pass taken while the engine integrates: through a
 * pipe in front of inner when mo_pipe_wanted (stopped before it returns),
 * else into inner itself, also when the pipe cannot start.  A run that
 * succeeded returns mo_pipe_stop's failure.
 */
int mo_pipe_run(const mo_model *m, mo_data *d, const mo_sink *inner, mo_pipe_run_fn run, mo_error *err);

#endif
