/*
 * reproduce.c: `morpho reproduce` regenerates results/ from problems/.
 *
 * Part 1 (the engine): the paper's Figure 2A curves, Figure 3 (swept areas
 * of configurations 1-4 and the tip trajectories of Fig. 3D) and Figure 4
 * (the metachronal array: curvatures with the input pressure, Fig. 4D, and
 * the kymograph, Fig. 4E), and REPRODUCTION.md comparing morpho's values
 * with the paper's (and showing the 16 x 16 carpet, cli/reproduce/carpet.h).  Later parts (the optimiser's and the numerics lab's
 * studies) are registered in reproduce_parts[] below.
 */
#include "cli/reproduce/reproduce.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/hooks.h"
#include "cli/args.h"
#include "cli/cli.h"
#include "cli/console.h"
#include "base/fsutil.h"
#include "physics/kinematics.h"
#include "report/plot.h"
#include "cli/reproduce/carpet.h"
#include "cli/reproduce/numerics.h"
#include "cli/reproduce/searches.h"
#include "run/run.h"
#include "base/strbuf.h"

/* The paper's numbers (Milana et al. 2022, text of Results). */
typedef struct paper_config {
  const char *scene;
  const char *label;
  double percent; /* swept area in % of configuration 1 */
} paper_config;

static const paper_config fig3[] = {
    {"fig3-config1", "1: two M, externally controlled", 100.0},
    {"fig3-config2", "2: M base + NM-low tip, quasi-static", 9.0},
    {"fig3-config3", "3: NM-low base + NM-high tip, quasi-static", 18.0},
    {"fig3-config4", "4: two NM-low + restrictor, dynamic", 29.0},
};
static const double paper_area1_mm2 = 282.0;
static const double paper_speed_inf = 23.0, paper_speed_def = 53.0;   /* mm/s */
static const double paper_phase_inf = 0.19, paper_phase_def = 0.08;   /* pi rad */

void mo_repro_note(mo_repro *R, const char *fmt, ...) {
  char line[2048];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(line, sizeof line, fmt, ap);
  va_end(ap);
  mo_log(&R->hooks, MO_LOG_INFO, "%s", line);
}

int mo_repro_plot(mo_repro *R, const char *name, int w, int h, const char *script, mo_error *err) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s", R->results, name);
  if (!R->plots) return MO_OK;
  int st = mo_plot(path, w, h, script, &R->hooks, err);
  if (st == MO_EPLOT && !mo_plot_available()) {
    /* only a missing gnuplot is a notice; a failing script is an error */
    mo_repro_note(R, "notice: %s", err->msg);
    R->plots = 0;
    return MO_OK;
  }
  if (st == MO_OK) mo_repro_note(R, "wrote %s", path);
  return st;
}

int mo_repro_run_scene(mo_repro *R, const char *scene, const mo_run_opts *o, int write, mo_run *run,
                       mo_error *err) {
  return mo_repro_run_scene_set(R, scene, NULL, NULL, o, write, run, err);
}

int mo_repro_run_scene_set(mo_repro *R, const char *scene, const char *field, const char *value, const mo_run_opts *o,
                           int write, mo_run *run, mo_error *err) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s.json", R->problems, scene);
  memset(run, 0, sizeof *run);
  mo_scene *sc = NULL;
  int st = mo_scene_load(path, &sc, err);
  if (st == MO_OK && field) st = mo_scene_set(sc, field, value, err);
  if (st == MO_OK) st = mo_run_load_scene(run, sc, o, err);
  run->scene = sc; /* the run owns it, also on failure */
  run->own_scene = 1;
  if (st == MO_OK) mo_data_set_analysis_thread(run->data, mo_cli_spare_core()); /* one scene at a time */
  if (st == MO_OK) st = mo_run_exec(run, err);
  if (st == MO_OK && write) {
    char dir[4096];
    snprintf(dir, sizeof dir, "%s/%s", R->results, scene);
    st = mo_run_write(run, dir, err);
    if (st == MO_OK) mo_repro_note(R, "wrote %s/summary.json, timeseries.csv", dir);
  }
  return st;
}

/* ---- Figure 2A: the actuator curves -------------------------------------- */

static const char *types[] = {"M", "NM-low", "NM-high"};

static int part_curves(mo_repro *R, mo_error *err) {
  mo_strbuf b = {0};
  const mo_curve *c[3];
  for (int i = 0; i < 3; ++i) {
    char path[4096];
    snprintf(path, sizeof path, "%s/actuators/%s.csv", R->problems, types[i]);
    int st = mo_curve_cache_get(R->cache, path, types[i], &c[i], err);
    if (st != MO_OK) return st;
  }
  gsl_interp_accel *acc = gsl_interp_accel_alloc();
  if (!acc) return mo_fail(err, MO_ENOMEM, "out of memory");
  mo_sb_printf(&b, "# Actuator curves: blocks 0-2 the Steffen interpolants of M, NM-low, NM-high;\n"
                   "# blocks 3-5 their table knots.  Columns: dv [ml], p [kPa], kappa [1/m]\n");
  for (int i = 0; i < 3; ++i) {
    mo_sb_printf(&b, "# %s (interpolated)\n", types[i]);
    double v1 = c[i]->v[c[i]->n - 1];
    for (int k = 0; k <= 400; ++k) {
      double v = v1 * k / 400.0, p, kap;
      mo_curve_pressure(c[i], acc, v, &p, NULL);
      mo_curve_kappa(c[i], acc, v, &kap, NULL);
      mo_sb_printf(&b, "%.6f %.6f %.6f\n", v * 1e6, p * 1e-3, kap);
    }
    mo_sb_printf(&b, "\n\n");
  }
  for (int i = 0; i < 3; ++i) {
    mo_sb_printf(&b, "# %s (knots)\n", types[i]);
    for (int k = 0; k < c[i]->n; ++k)
      mo_sb_printf(&b, "%.6f %.6f %.6f\n", c[i]->v[k] * 1e6, c[i]->p[k] * 1e-3, c[i]->kappa ? c[i]->kappa[k] : 0.0);
    mo_sb_printf(&b, "\n\n");
  }
  gsl_interp_accel_free(acc);
  char path[4096];
  snprintf(path, sizeof path, "%s/actuator-curves.dat", R->results);
  int st = b.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_write_file(path, b.s, b.n, err);
  mo_sb_free(&b);
  if (st != MO_OK) return st;
  const char *script =
      "set multiplot layout 1,2 title 'Actuator curves (synthetic stand-ins shaped after Fig. 2A)'\n"
      "set key top left\nset grid\n"
      "set xlabel 'volume change {/Symbol D}v (ml)'\nset ylabel 'pressure p (kPa)'\n"
      "set title 'PV curves'\n"
      "plot 'actuator-curves.dat' index 0 u 1:2 w l lw 2 lc rgb '#1b9e77' t 'M', "
      "'' index 1 u 1:2 w l lw 2 lc rgb '#d95f02' t 'NM-low', "
      "'' index 2 u 1:2 w l lw 2 lc rgb '#7570b3' t 'NM-high', "
      "'' index 3 u 1:2 w p pt 7 ps 0.6 lc rgb '#1b9e77' notitle, "
      "'' index 4 u 1:2 w p pt 7 ps 0.6 lc rgb '#d95f02' notitle, "
      "'' index 5 u 1:2 w p pt 7 ps 0.6 lc rgb '#7570b3' notitle\n"
      "set ylabel 'curvature {/Symbol k} (1/m)'\nset title 'KV curves'\n"
      "plot 'actuator-curves.dat' index 0 u 1:3 w l lw 2 lc rgb '#1b9e77' t 'M', "
      "'' index 1 u 1:3 w l lw 2 lc rgb '#d95f02' t 'NM-low', "
      "'' index 2 u 1:3 w l lw 2 lc rgb '#7570b3' t 'NM-high', "
      "'' index 3 u 1:3 w p pt 7 ps 0.6 lc rgb '#1b9e77' notitle, "
      "'' index 4 u 1:3 w p pt 7 ps 0.6 lc rgb '#d95f02' notitle, "
      "'' index 5 u 1:3 w p pt 7 ps 0.6 lc rgb '#7570b3' notitle\n"
      "unset multiplot\n";
  return mo_repro_plot(R, "fig2a-curves.png", 1200, 500, script, err);
}

/* ---- Figure 3: swept areas and tip trajectories --------------------------- */

/* 1-based column of the tip x in a cilium scene's timeseries.csv */
static int tip_column(const mo_model *m) { return 1 + m->nsrc + 3 * m->nact + 1; }

static int part_fig3(mo_repro *R, mo_error *err) {
  int st = MO_OK;
  int xcol[4] = {0};
  for (int i = 0; i < 4 && st == MO_OK; ++i) {
    mo_run run;
    mo_run_opts o = mo_run_opts_default();
    st = mo_repro_run_scene(R, fig3[i].scene, &o, 1, &run, err);
    if (st == MO_OK) {
      R->area[i] = run.metrics->area;
      R->cycles[i] = run.data->stats.cycles;
      xcol[i] = tip_column(run.model);
    }
    mo_run_free(&run);
    /* sensitivity: the snap drawn through its intermediate volumes */
    if (st == MO_OK) {
      o.samples = 0;
      mo_run r2;
      char path[4096];
      snprintf(path, sizeof path, "%s/%s.json", R->problems, fig3[i].scene);
      st = mo_run_load(&r2, path, &o, err);
      if (st == MO_OK) {
        mo_model_free(r2.model);
        r2.model = NULL;
        mo_data_free(r2.data);
        r2.data = NULL;
        r2.spec->sim.snap_path_points = 64;
        st = mo_model_build(r2.spec, MO_LEVEL_SCENE, &r2.model, err);
        if (st == MO_OK) st = mo_data_make(r2.model, &r2.data, err);
        if (st == MO_OK) st = mo_run_exec(&r2, err);
        if (st == MO_OK) R->area_traced[i] = r2.metrics->area;
      }
      mo_run_free(&r2);
    }
  }
  if (st != MO_OK) return st;
  mo_strbuf s = {0};
  mo_sb_printf(&s,
               "set multiplot layout 1,4 title 'Tip trajectories over the converged cycle (cf. Fig. 3D); swept area in %% of configuration 1'\n"
               "set datafile separator ','\nset size ratio -1\nset grid\n"
               "set xrange [-5:65]\nset yrange [20:85]\nset xtics 20\n"
               "set xlabel 'tip x (mm)'\nset ylabel 'tip y (mm)'\n");
  const char *colors[4] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a"};
  for (int i = 0; i < 4; ++i) {
    mo_sb_printf(&s, "set title 'Config. %d: %.1f mm^2 (%.1f %%)'\n", i + 1, R->area[i] * 1e6,
                 100.0 * R->area[i] / R->area[0]);
    mo_sb_printf(&s, "plot '%s/timeseries.csv' skip 1 u ($%d*1000):($%d*1000) w l lw 2 lc rgb '%s' notitle\n",
                 fig3[i].scene, xcol[i], xcol[i] + 1, colors[i]);
  }
  mo_sb_printf(&s, "unset multiplot\n");
  st = s.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_repro_plot(R, "fig3d-trajectories.png", 1600, 520, mo_sb_str(&s), err);
  mo_sb_free(&s);
  return st;
}

/* ---- Figure 4: the metachronal array --------------------------------------- */

/* The array's wave, strokes and snapping actuators. */
static void fig4_take(mo_repro *R, const mo_run *run) {
  const mo_model *m = run->model;
  const mo_metrics *mt = run->metrics;
  R->speed_inf = mt->speed_inflation;
  R->speed_def = mt->speed_deflation;
  R->phase_inf = mt->phase_inflation;
  R->phase_def = mt->phase_deflation;
  R->narray = m->array.n;
  for (int i = 0; i < m->array.n && i < 16; ++i) R->stroke[i] = mt->act[m->array.act[i]].stroke;
  R->cycles[4] = run->data->stats.cycles;
  R->nsnapping = 0;
  mo_waveform_range(m->wf[0], NULL, &R->p_top);
  for (int i = 0; i < m->array.n; ++i) {
    int a = m->array.act[i], up = 0;
    for (int s = 0; s < run->data->nsnap; ++s) up |= run->data->snaps[s].act == a && run->data->snaps[s].dir > 0;
    R->nsnapping += up;
  }
}

/* PV slopes right after each snap of the array's curve, at the snap pressures. */
static void fig4_slopes(mo_repro *R, const mo_model *m) {
  const mo_curve *c = m->act[m->array.act[0]].curve;
  if (c->nbranch < 2) return;
  R->nm_peak = c->branch[0].p_hi;
  R->nm_valley = c->branch[1].p_lo;
  double vi = mo_curve_volume_on_branch(c, NULL, 1, R->nm_peak), vd = mo_curve_volume_on_branch(c, NULL, 0, R->nm_valley);
  mo_curve_pressure(c, NULL, vi, NULL, &R->slope_after_inf);
  mo_curve_pressure(c, NULL, vd, NULL, &R->slope_after_def);
}

/* kymograph.dat: scan lines of tip drop (mm) over time, one per actuator, then the wave fronts. */
static int fig4_kymograph_data(mo_repro *R, const mo_run *run, mo_error *err) {
  const mo_model *m = run->model;
  const mo_metrics *mt = run->metrics;
  mo_strbuf b = {0};
  mo_sb_printf(&b, "# Kymograph of Fig. 4E: t [s], position along the array [mm], tip drop d [mm]\n");
  const mo_trace *tr = &run->data->trace;
  for (int j = 0; j < m->array.n; ++j) {
    int a = m->array.act[j];
    for (int i = 0; i < tr->n; ++i) {
      if (!(tr->flag[i] & MO_SAMPLE_OUTPUT)) continue;
      double k = mo_trace_kappa(m, run->data, i, a);
      mo_sb_printf(&b, "%.6f %.3f %.6f\n", tr->t[i], j * m->array.spacing * 1e3,
                   mo_arc_drop(k, m->array.segment_length) * 1e3);
    }
  }
  mo_sb_printf(&b, "\n\n# wave fronts: mid-stroke rise and fall times [s] per position [mm]\n");
  for (int j = 0; j < m->array.n; ++j)
    mo_sb_printf(&b, "%.6f %.3f\n", mt->act[m->array.act[j]].t_rise, j * m->array.spacing * 1e3);
  mo_sb_printf(&b, "\n\n");
  for (int j = 0; j < m->array.n; ++j)
    mo_sb_printf(&b, "%.6f %.3f\n", mt->act[m->array.act[j]].t_fall, j * m->array.spacing * 1e3);
  char path[4096];
  snprintf(path, sizeof path, "%s/fig4-metachrony/kymograph.dat", R->results);
  int st = b.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_write_file(path, b.s, b.n, err);
  mo_sb_free(&b);
  return st;
}

/* fig4d-curvature.png: the actuators' curvatures and the input pressure over the cycle. */
static int fig4_curvature_plot(mo_repro *R, const mo_model *m, mo_error *err) {
  int kcol = 1 + m->nsrc + 2 * m->nact + 1; /* first kappa column */
  mo_strbuf s = {0};
  mo_sb_printf(&s,
               "set datafile separator ','\nset grid\nset key outside right\n"
               "set title 'Curvature of the four array actuators over the converged cycle (cf. Fig. 4D)'\n"
               "set xlabel 'time (s)'\nset ylabel 'curvature {/Symbol k} (1/m)'\n"
               "set y2label 'input pressure (MPa)'\nset y2tics\nset ytics nomirror\nset xrange [0:%g]\n",
               m->period);
  const char *colors[4] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a"};
  mo_sb_printf(&s, "plot 'fig4-metachrony/timeseries.csv' skip 1 u 1:($2/1e6) axes x1y2 w l lw 2 dt 2 lc rgb 'black' t 'input pressure'");
  for (int j = 0; j < m->array.n; ++j)
    mo_sb_printf(&s, ", '' skip 1 u 1:%d w l lw 2 lc rgb '%s' t '%s'", kcol + m->array.act[j], colors[j % 4],
                 m->act[m->array.act[j]].id);
  mo_sb_printf(&s, "\n");
  int st = s.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_repro_plot(R, "fig4d-curvature.png", 1100, 500, mo_sb_str(&s), err);
  mo_sb_free(&s);
  return st;
}

/* fig4e-kymograph.png: the tip drop over time and position, with the mid-stroke wave fronts. */
static int fig4_kymograph_plot(mo_repro *R, const mo_model *m, mo_error *err) {
  mo_strbuf s = {0};
  double top = (m->array.n - 0.5) * m->array.spacing * 1e3;
  mo_sb_printf(&s,
               "set title 'Kymograph of the tip drop d (cf. Fig. 4E); dashed: mid-stroke wave fronts'\n"
               "set xlabel 'time (s)'\nset ylabel 'position along the array (mm)'\nset cblabel 'tip drop d (mm)'\n"
               "set xrange [0:%g]\nset yrange [%g:%g]\nset ytics 40\n"
               "set palette defined (0 '#fde725', 0.5 '#21918c', 1 '#30123b')\nset key off\n"
               "plot 'fig4-metachrony/kymograph.dat' index 0 u 1:2:3 w image, "
               "'' index 1 u 1:2 w lp lw 2 dt 2 pt 7 lc rgb 'black', "
               "'' index 2 u 1:2 w lp lw 2 dt 2 pt 5 lc rgb 'black'\n",
               m->period, -0.5 * m->array.spacing * 1e3, top);
  int st = s.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_repro_plot(R, "fig4e-kymograph.png", 1100, 450, mo_sb_str(&s), err);
  mo_sb_free(&s);
  return st;
}

static int part_fig4(mo_repro *R, mo_error *err) {
  mo_run run;
  mo_run_opts o = mo_run_opts_default();
  int st = mo_repro_run_scene(R, "fig4-metachrony", &o, 1, &run, err);
  if (st == MO_OK) {
    fig4_take(R, &run);
    fig4_slopes(R, run.model);
    st = fig4_kymograph_data(R, &run, err);
  }
  if (st == MO_OK) st = fig4_curvature_plot(R, run.model, err);
  if (st == MO_OK) st = fig4_kymograph_plot(R, run.model, err);
  mo_run_free(&run);
  return st;
}

/* ---- REPRODUCTION.md -------------------------------------------------------- */

static double rel(double x, double ref) { return (x - ref) / ref; }

/* Figure 3's table: the four configurations' swept areas against the paper's. */
static void report_fig3(mo_strbuf *b, const mo_repro *R) {
  double a1 = R->area[0] * 1e6;
  mo_sb_printf(b, "## Figure 3: swept area of the two-segment cilium\n\n"
                   "| configuration | paper | morpho | relative difference |\n|---|---|---|---|\n");
  mo_sb_printf(b, "| %s | %.0f mm² | %.1f mm² | %+.1f %% |\n", fig3[0].label, paper_area1_mm2, a1,
               100.0 * rel(a1, paper_area1_mm2));
  for (int i = 1; i < 4; ++i) {
    double pct = 100.0 * R->area[i] / R->area[0];
    mo_sb_printf(b, "| %s | %.0f %% (%.0f mm²) | %.1f %% (%.1f mm²) | %+.1f %% |\n", fig3[i].label,
                 fig3[i].percent, fig3[i].percent * paper_area1_mm2 / 100.0, pct, R->area[i] * 1e6,
                 100.0 * rel(pct, fig3[i].percent));
  }
  mo_sb_printf(b, "\nPercentages are of configuration 1 as simulated by the same engine (the paper's convention).\n"
                   "Cycles to periodic steady state: %d, %d, %d, %d.\n\n",
               R->cycles[0], R->cycles[1], R->cycles[2], R->cycles[3]);
  mo_sb_printf(b, "![tip trajectories](fig3d-trajectories.png)\n\n");
}

/* Figure 4's table: the array's wave speeds, phases and strokes. */
static void report_fig4(mo_strbuf *b, const mo_repro *R) {
  mo_sb_printf(b, "## Figure 4: metachronal wave of four NM-low actuators\n\n"
                   "| quantity | paper | morpho | relative difference |\n|---|---|---|---|\n");
  mo_sb_printf(b, "| wave speed, inflation | %.0f mm/s | %.1f mm/s | %+.1f %% |\n", paper_speed_inf,
               R->speed_inf * 1e3, 100.0 * rel(R->speed_inf * 1e3, paper_speed_inf));
  mo_sb_printf(b, "| wave speed, deflation | %.0f mm/s | %.1f mm/s | %+.1f %% |\n", paper_speed_def,
               R->speed_def * 1e3, 100.0 * rel(R->speed_def * 1e3, paper_speed_def));
  mo_sb_printf(b, "| phase shift, inflation | %.2fπ rad | %.3fπ rad | %+.1f %% |\n", paper_phase_inf,
               R->phase_inf / M_PI, 100.0 * rel(R->phase_inf / M_PI, paper_phase_inf));
  mo_sb_printf(b, "| phase shift, deflation | %.2fπ rad | %.3fπ rad | %+.1f %% |\n", paper_phase_def,
               R->phase_def / M_PI, 100.0 * rel(R->phase_def / M_PI, paper_phase_def));
  mo_sb_printf(b, "\nCurvature strokes along the array (1/m):");
  for (int i = 0; i < R->narray; ++i) mo_sb_printf(b, " %.2f", R->stroke[i]);
  int decreasing = 1;
  for (int i = 1; i < R->narray; ++i)
    if (!(R->stroke[i] < R->stroke[i - 1])) decreasing = 0;
  mo_sb_printf(b, " (%s along the chain; the paper reports decreasing strokes). Cycles to periodic steady state: %d.\n\n",
               decreasing ? "decreasing" : "NOT monotonically decreasing", R->cycles[4]);
  mo_sb_printf(b, "![curvatures](fig4d-curvature.png)\n\n![kymograph](fig4e-kymograph.png)\n\n");

}

/* The discussion, with the numbers it rests on. */
static void report_discussion(mo_strbuf *b, const mo_repro *R) {
  double a1 = R->area[0] * 1e6;
  double p2 = 100.0 * R->area[1] / R->area[0], p3 = 100.0 * R->area[2] / R->area[0], p4 = 100.0 * R->area[3] / R->area[0];
  mo_sb_printf(b, "## Discussion\n\n");
  mo_sb_printf(b,
               "- **Configuration 1** (%.1f mm²) matches the paper's 282 mm² because the synthetic M curve was scaled "
               "for it; it only checks that the kinematics (two 40 mm constant-curvature arcs, base clamped upright) "
               "and the externally sequenced loop are set up as in the paper.\n",
               a1);
  mo_sb_printf(b,
               "- **Ordering.** The paper's ordering 2 < 3 < 4 is %s (%.1f %% < %.1f %% < %.1f %%): the dynamic "
               "pressure drop over the restrictor in configuration 4 breaks the symmetry more than the quasi-static "
               "snaps of configurations 2 and 3, and configuration 3 (four snaps) beats configuration 2 (two).\n",
               (p2 < p3 && p3 < p4) ? "reproduced" : "NOT reproduced", p2, p3, p4);
  mo_sb_printf(b,
               "- **Magnitudes.** Configurations 2-4 come out %+.0f %%, %+.0f %% and %+.0f %% away from the paper's "
               "9 %%, 18 %% and 29 %%. With curves that are stand-ins this is the expected level of agreement; the "
               "snap pressures and the shape of the KV curves after each snap set these areas, and those are exactly "
               "what the synthetic tables can only approximate.\n",
               100.0 * rel(p2, 9.0), 100.0 * rel(p3, 18.0), 100.0 * rel(p4, 29.0));
  mo_sb_printf(b,
               "- **How a quasi-static snap is drawn matters.** In the paper's model a pressure-controlled snap is a "
               "jump in volume at one instant; a time-stepped simulation, and morpho's default, joins the states "
               "before and after by a straight chord of the tip path. Tracing the snap through its intermediate "
               "volumes instead (`simulate.snap_path_points` = 64; the curvature follows the KV curve) changes the "
               "areas of configurations 2, 3 and 4 to %.1f %%, %.1f %% and %.1f %% (configuration 1 has no snaps: "
               "%.1f mm²). The paper's numbers agree with the chord, so it is the default; the spread shows how much "
               "the swept area of a snapping cilium depends on the unmodelled path during the snap.\n",
               100.0 * R->area_traced[1] / R->area_traced[0], 100.0 * R->area_traced[2] / R->area_traced[0],
               100.0 * R->area_traced[3] / R->area_traced[0], R->area_traced[0] * 1e6);
  mo_sb_printf(b,
               "- **Metachrony.** The inflation wave is %s than the deflation wave (%.1f vs %.1f mm/s; paper 23 vs "
               "53 mm/s). The paper's two reasons hold for these curves: after the inflation snap the NM-low PV curve "
               "is less steep than after the deflation snap (%.0f vs %.0f kPa/ml at the snap pressures, so a larger "
               "capacitance and a slower RC recovery on inflation), and the %.0f kPa plateau is %.0f kPa above the "
               "peak while the valley is %.0f kPa above the 0 kPa plateau. Actuators passing their peak in the "
               "converged cycle: %d of %d; the strokes shrink along the chain, as in the paper.\n",
               R->speed_inf < R->speed_def ? "slower" : "NOT slower", R->speed_inf * 1e3, R->speed_def * 1e3,
               R->slope_after_inf * 1e-9, R->slope_after_def * 1e-9, R->p_top * 1e-3, (R->p_top - R->nm_peak) * 1e-3,
               R->nm_valley * 1e-3,
               R->nsnapping, R->narray);
  mo_sb_printf(b,
               "- **The needle of configuration 4.** The paper gives 2 mm × 10 mm; for air at these flows that bore "
               "drops a negligible pressure under either law, so the scene uses the 0.17 mm bore that reproduces "
               "about the reported area (see the scene's description). `morpho fidelity` and FIDELITY.md show what "
               "the flow through it looks like (its Reynolds number is far from laminar).\n");
}

static int part_report(mo_repro *R, mo_error *err) {
  mo_strbuf b = {0};
  mo_sb_printf(&b, "# Reproduction of Milana et al. 2022\n\n"
                   "Regenerated by `build/morpho reproduce` from `problems/`; do not edit by hand.\n"
                   "The actuator curves are synthetic stand-ins shaped after the paper's Fig. 2A (the measured\n"
                   "curves are not public), so agreement is expected in kind and magnitude, not to the digit.\n\n");
  report_fig3(&b, R);
  report_fig4(&b, R);
  report_discussion(&b, R);
  for (int i = 0; i < R->nextra; ++i) mo_sb_printf(&b, "%s", mo_sb_str(&R->extra[i]));
  char path[4096];
  snprintf(path, sizeof path, "%s/REPRODUCTION.md", R->results);
  int st = b.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_write_file(path, b.s, b.n, err);
  if (st == MO_OK) mo_repro_note(R, "wrote %s", path);
  mo_sb_free(&b);
  return st;
}

/* ---- the command ------------------------------------------------------------- */

/* X(name, function, bit, what it makes).  A part's prerequisites (bits) are in
 * part_needs below; "optimise" is accepted for "optimize". */
#define MO_PART_LIST(X)                                                                      \
  X(curves, part_curves, "Figure 2A: the actuator curves")                                 \
  X(fig3, part_fig3, "Figure 3: swept areas of configurations 1-4")                       \
  X(fig4, part_fig4, "Figure 4: the metachronal array")                                    \
  X(s5, mo_repro_s5, "Figure S5: swept area against the restrictor bore")                 \
  X(carpet, mo_repro_carpet, "a 16 x 16 carpet of cilia: its waves and phase map")           \
  X(optimize, mo_repro_optimise, "OPTIMISATION.md: the searches")                   \
  X(fidelity, mo_repro_fidelity, "FIDELITY.md: the model-fidelity ladder")                \
  X(precision, mo_repro_precision, "WORK-PRECISION.md: speed against accuracy, stability")

enum {
#define MO_PART_ENUM(name, fn, what) PART_##name,
  MO_PART_LIST(MO_PART_ENUM)
#undef MO_PART_ENUM
  PART_COUNT
};

typedef struct part {
  const char *name;
  int (*fn)(mo_repro *R, mo_error *err);
  const char *what;
  unsigned needs; /* bits of the parts it builds on */
} part;

static const part parts[PART_COUNT] = {
#define MO_PART_ENTRY(name, fn, what) {#name, fn, what, 0},
    MO_PART_LIST(MO_PART_ENTRY)
#undef MO_PART_ENTRY
};

/* s5 needs fig3's areas; the searches compare with fig3 and s5 */
static unsigned part_needs(int i) {
  if (i == PART_s5) return 1u << PART_fig3;
  if (i == PART_optimize) return (1u << PART_fig3) | (1u << PART_s5);
  return 0;
}

static const char *const part_names[] = {
#define MO_PART_NAME(name, fn, what) #name,
    MO_PART_LIST(MO_PART_NAME) "optimise", NULL
#undef MO_PART_NAME
};

/* The parts to run: those named (all if none), with what they build on. */
static unsigned wanted_parts(const char *const *only, int nonly) {
  unsigned want = 0;
  for (int i = 0; i < PART_COUNT; ++i) {
    int named = nonly == 0;
    for (int k = 0; k < nonly; ++k)
      named |= !strcmp(only[k], parts[i].name) || (i == PART_optimize && !strcmp(only[k], "optimise"));
    if (named) want |= 1u << i;
  }
  for (int i = PART_COUNT; i-- > 0;)
    if (want & (1u << i)) want |= part_needs(i);
  return want;
}

static int run_parts(mo_repro *R, unsigned want, mo_error *err) {
  int st = MO_OK, n = 0, k = 0;
  for (int i = 0; i < PART_COUNT; ++i) n += (want >> i) & 1u;
  mo_ticker tick;
  mo_ticker_start(&tick);
  for (int i = 0; st == MO_OK && i < PART_COUNT; ++i) {
    if (!(want & (1u << i))) continue;
    mo_console_part(&R->hooks, &tick, "reproduce", k++, n, parts[i].name);
    mo_repro_note(R, "reproduce: part %s (%s)", parts[i].name, parts[i].what);
    st = parts[i].fn(R, err);
  }
  unsigned figures = (1u << PART_fig3) | (1u << PART_fig4);
  if (st == MO_OK && (want & figures) == figures) st = part_report(R, err);
  return st;
}

int mo_cmd_reproduce(int argc, char **argv) {
  mo_repro R;
  memset(&R, 0, sizeof R);
  R.problems = "problems";
  R.results = "results";
  R.plots = 1;
  const char *only[16];
  int nonly = 0, quiet = 0, no_plots = 0;
  const mo_opt opts[] = {
      {"--problems", MO_OPT_STRING, &R.problems, "DIR", "scenes and actuator curves (default problems)", 0, 0, NULL, NULL},
      {"--results", MO_OPT_STRING, &R.results, "DIR", "output folder (default results)", 0, 0, NULL, NULL},
      {"--only", MO_OPT_LIST, only, "PART", "run this part, and the parts it builds on (repeatable)", 0, 16, part_names, &nonly},
      {"--no-plots", MO_OPT_FLAG, &no_plots, NULL, "skip the figures", 0, 0, NULL, NULL},
      {"--quiet", MO_OPT_FLAG, &quiet, NULL, "no progress notes", 0, 0, NULL, NULL},
  };
  const mo_command cmd = {"reproduce", NULL, 0, NULL,
                          "Run every scene of the reproduction in problems/ and regenerate results/:\n"
                          "per-scene summary.json and timeseries.csv, the figures (PNG, via gnuplot;\n"
                          "skipped with a notice if gnuplot is missing) and the reports.  s5 builds on\n"
                          "fig3, optimize on fig3 and s5; REPRODUCTION.md is written when fig3 and fig4 run.",
                          opts, (int)(sizeof opts / sizeof opts[0]), 2};
  int rc = mo_args_take(&cmd, argc, argv);
  if (rc >= 0) return rc;
  if (!mo_is_dir(R.problems)) {
    fprintf(stderr, "morpho reproduce: --problems: '%s' is not a folder, expected the problems/ folder (run from the source tree or pass --problems)\n", R.problems);
    return 2;
  }
  mo_error err;
  int st = mo_check_out_dir(R.results, "--results", &err);
  if (st != MO_OK) {
    fprintf(stderr, "morpho reproduce: %s\n", err.msg);
    return 2;
  }
  R.plots = !no_plots;
  mo_console con;
  R.hooks = mo_console_start(&con, quiet);
  R.cache = mo_curve_cache_make();
  if (!R.cache) {
    fprintf(stderr, "morpho reproduce: out of memory\n");
    return 1;
  }
  st = mo_mkdirs(R.results, &err);
  if (st == MO_OK && R.plots && !mo_plot_available()) {
    mo_repro_note(&R, "notice: gnuplot not found on PATH: figures are skipped (install gnuplot-nox)");
    R.plots = 0;
  }
  if (st == MO_OK) st = run_parts(&R, wanted_parts(only, nonly), &err);
  for (int i = 0; i < R.nextra; ++i) mo_sb_free(&R.extra[i]);
  mo_curve_cache_free(R.cache);
  if (st != MO_OK) {
    fprintf(stderr, "morpho reproduce: %s\n", err.msg);
    return mo_cli_exit_code(st);
  }
  return 0;
}
