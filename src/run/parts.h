/*
 * run/parts.h: a network's independent parts, integrated apart.
 *
 * Sources impose their pressures, so two groups of actuators that no
 * restrictor joins (other than through a source) are independent ODE
 * systems.  One integrator over all of them takes the union of every
 * part's steps: each snap anywhere shortens the steps of every part.  When
 * the parts snap at their own times (a carpet whose rows are fed from
 * delayed copies of the supply), that union grows with the number of parts;
 * integrated apart, each part takes only its own steps.  Measured with
 * `morpho bench scale` (the staggered carpet, rows fed 0.3 s apart, whole
 * against apart, on one thread): 1.6x faster at 64 actuators, 2.6x at 256,
 * 4.1x at 1024 and 7.5x at 4096 (15 s a cycle against 114 s); 3.9x on
 * problems/carpet-16x16 (1.4 s against 5.5 s, `morpho simulate`).
 *
 * The rule ("simulate.split", default true): a run is made part by part
 * when the network has at least MO_PARTS_MIN_ACTUATORS actuators, all of
 * them dynamic (none pressure-controlled), no "cilium" block, no wall-time
 * limit on the run (one integrator keeps it), and two parts or more with at
 * most MO_PARTS_MAX_PARTS distinct ones (below).  The output samples of the
 * whole (samples x actuators) must also fit MO_PARTS_MAX_OUT_CELLS
 * (analysis/stream.h).  Parts fed by the same sources are made apart too:
 * the rule once ran them whole, on the uniform carpet (1.9 s a cycle whole
 * at 1024 actuators, 2.6 s with its 16 rows apart), whose rows are twins now.
 * Measured on 16 chains of 64 from one supply (`morpho simulate`, one thread,
 * 2 cycles): tubes graded 0.70-0.85 mm, whole 12.8 s, apart 4.7 s; tubes
 * alike to 1e-9, snapping together, whole 3.4 s, apart 4.6 s; alike, twins,
 * 0.38 s.
 *
 * Twins.  Two parts fed by the same sources whose actuators (curve, initial
 * volume, gas volume) and restrictors (law and coefficients, ends at the same
 * places in their parts) are alike in order, whose tip-path flags are the
 * same and whose carpet cilia (in the carpet's order) have their base and tip
 * at the same places, compile to the same model but for the ids: their runs
 * are the same bit for bit, and the analysis may copy element j of one to
 * element j of the other.  A uniform carpet's rows are twins, as are identical actuators
 * each hung on the supply.  Only the first of each kind is integrated (and
 * replayed); its samples are taken by the analysis once for each twin, each
 * at its own actuators (mo_part_group), and its snaps copied to theirs.  Its
 * work is counted once: the counters and the cycle-equivalents are those of
 * the parts integrated.  The uniform carpet of 1024 actuators took 1.9 s a
 * cycle whole and 2.6 s with each of its 16 rows integrated; with one
 * integrated for all, see `morpho bench scale` (results/bench/scale.md).
 *
 * Method.  Each part is a scene of its own (its actuators, the restrictors
 * between them and the sources that feed them) compiled at the run's level
 * with the whole model's method, linear solver and tolerances, and
 * simulated to its own periodic state (its own cycles, its own periodic
 * method's choices).  The parts' runs are merged into the whole model's
 * data: counters summed, the cycles the largest, converged only if every
 * part converged, and the periodic fields (residual, its history, the
 * distance estimate, the tolerances auto's cycling tightened to) those of
 * the part that converged worst (unconverged, else the largest residual),
 * so that the warnings speak of it; the
 * cycle-equivalents of work are the parts' weighted by their share of the
 * actuators.  The analysis then takes every part's replayed cycle in two
 * passes over the whole model (analysis/stream.h, "Parts"), so the metrics,
 * warnings, timeseries and kymograph are the whole model's.  A part that
 * fails to integrate, or is subharmonic, sends the run back whole (the whole
 * run has the method fallbacks and the true-period rerun).  A part's scene
 * has no carpet block, so its model takes the whole's tip-path actuators
 * (engine/record.h) to sample its snaps by state change as the whole does.
 * mo_run_exec (run/run.h) makes runs so, and with it mo_simulate_scene,
 * `morpho simulate` and sweeps, and so do the optimiser's evaluations
 * (design/problem.c, metrics only); "model": "auto" and the public
 * mo_simulate on a compiled model integrate whole.
 */
#ifndef MORPHO_RUN_PARTS_H
#define MORPHO_RUN_PARTS_H

#include "run/run.h"

/** Fewest actuators a network made part by part has (estimated from one row alone x rows: the staggered carpet
 *  of 16 would gain 1.1x, of 64 1.8x; measured apart at 64: 1.6x). */
#define MO_PARTS_MIN_ACTUATORS 32

/** Most distinct parts a network is made in: each holds a model, an integrator and data of its own while the analysis
 *  replays it (measured: the staggered carpet of 4096 in 32 parts peaked 12 MB above its whole run, about
 *  0.4 MB a part, so 256 parts may take some 100 MB beyond the whole's). */
#define MO_PARTS_MAX_PARTS 256

/**
 * How many parts the run's model would be made in (1: it runs whole), and
 * why or why not (why: cap bytes, may be NULL).
 */
int mo_parts_count(const mo_run *r, char *why, size_t cap);

/**
 * Make the run part by part when the rule above says so: *used is then the
 * number of parts it ran in, and r->metrics and r->result are set as mo_run_exec sets them (r->metrics
 * alone with r->metrics_only).  *used 0
 * with MO_OK: run it whole (the rule said no, or a part failed or was
 * subharmonic).  A network of two parts or more (and MO_PARTS_MIN_ACTUATORS
 * actuators or more) gets *note, the summary's
 * "parts" block (count, apart, why; with integrated (the distinct parts),
 * cycles_min, cycles_max, unconverged and tightened, the parts whose
 * tolerances auto tightened, when apart), for the caller to add to the result.  A failure
 * to make the parts (out of memory) or an interrupt returns its status.
 */
int mo_parts_exec(mo_run *r, int *used, json_t **note, mo_error *err);

#endif
