/* cli/reproduce/carpet.c: the 16 x 16 carpet in `morpho reproduce` (see carpet.h). */
#include "cli/reproduce/carpet.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "engine/steppers/method.h"
#include "report/phasemap.h"
#include "report/plot.h"

#define CARPET_SCENE "carpet-16x16"

/* The phase map, unless figures are off or gnuplot is missing (then a notice). */
static int draw_map(mo_repro *R, const mo_run *run, const char *dir, mo_error *err) {
  if (!R->plots) return MO_OK;
  if (!mo_plot_available()) { /* as mo_repro_plot: a missing gnuplot is a notice, and no figure follows */
    mo_repro_note(R, "notice: gnuplot not found; %s/phase-map.png not drawn", dir);
    R->plots = 0;
    return MO_OK;
  }
  int st = mo_phase_map_plot(run->model, dir, &R->hooks, err);
  if (st == MO_OK) mo_repro_note(R, "wrote %s/phase-map.png", dir);
  return st;
}

/* The REPRODUCTION.md section. */
static void section(mo_strbuf *b, const mo_run *run) {
  const mo_model *m = run->model;
  const mo_stats *s = &run->data->stats;
  const mo_carpet_metrics *k = &run->metrics->carpet;
  mo_sb_printf(b, "\n## Scale: a 16 × 16 carpet of cilia\n\n"
                  "`problems/%s.json`: %d rows of %d two-segment cilia (configuration 4: %d actuators), each row a "
                  "metachronal chain whose row tubes narrow by `bore_ratio` 0.92 per column, row r fed from the supply "
                  "delayed by (r − 1) × 0.3 s (see the scene's description). The timeseries is reduced to the sources "
                  "here; the summary and the phase map cover every cilium.\n\n"
                  "| quantity | morpho |\n|---|---|\n",
               CARPET_SCENE, k->rows, k->cols, m->nact);
  mo_sb_printf(b, "| wave along the rows: neighbour delay, phase, speed | %.3f s, %.3fπ rad, %.1f mm/s |\n", k->row_delay,
               k->row_phase / M_PI, k->row_speed * 1e3);
  mo_sb_printf(b, "| delay between neighbouring rows | %.3f s |\n", k->across_delay);
  mo_sb_printf(b, "| swept area per cilium: mean, smallest | %.1f mm², %.1f mm² |\n", k->area_mean * 1e6, k->area_min * 1e6);
  mo_sb_printf(b, "| cilia whose base has no stroke | %d |\n", k->nflat);
  mo_sb_printf(b, "| cost | %d cycles to the periodic state (residual %.1e), %ld steps of %s with the %s solver |\n\n",
               s->cycles, s->residual, s->steps, mo_method_name(m->set.method), mo_linsol_name(m->set.linsol));
  mo_sb_printf(b, "![phase map](%s/phase-map.png)\n\n", CARPET_SCENE);
}

int mo_repro_carpet(mo_repro *R, mo_error *err) {
  mo_run run;
  char dir[4096];
  snprintf(dir, sizeof dir, "%s/%s", R->results, CARPET_SCENE);
  mo_run_opts o = mo_run_opts_default();
  /* the whole timeseries would be 5.8 MB: the sources only (the summary and phase map cover every cilium) */
  int st = mo_repro_run_scene_set(R, CARPET_SCENE, "simulate.record", "\"sources\"", &o, 1, &run, err);
  if (st == MO_OK) st = draw_map(R, &run, dir, err);
  if (st == MO_OK) {
    mo_strbuf *b = R->nextra < MO_REPRO_EXTRA_MAX ? &R->extra[R->nextra++] : NULL;
    if (b) section(b, &run);
  }
  mo_run_free(&run);
  return st;
}
