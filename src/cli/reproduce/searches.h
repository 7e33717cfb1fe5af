/*
 * cli/reproduce/searches.h: the optimiser's part of `morpho reproduce`.
 *
 *  - Figure S5: problems/figS5-sweep.json (bore x actuator pair) and
 *    problems/figS5-sweep-2d.json (bore x length, NM-low), their figure and a
 *    section of REPRODUCTION.md comparing them with the paper's claims;
 *  - the waveform searches (problems/opt-waveform-area.json, fixed 18 s
 *    period, and problems/opt-waveform-flow.json, free period), each run with
 *    1 and with 2 threads, and the metachronal phase tuning
 *    (problems/opt-metachrony-phase.json, and -waveform.json with the
 *    waveform free as well), all written to results/<name>/ and summarised in
 *    results/OPTIMISATION.md.
 */
#ifndef MORPHO_REPRO_OPT_H
#define MORPHO_REPRO_OPT_H

#include "cli/reproduce/reproduce.h"

/** Figure S5 sweeps, figure and REPRODUCTION.md section (needs part fig3). */
int mo_repro_s5(mo_repro *R, mo_error *err);

/** The three searches and OPTIMISATION.md (needs parts fig3 and s5). */
int mo_repro_optimise(mo_repro *R, mo_error *err);

#endif
