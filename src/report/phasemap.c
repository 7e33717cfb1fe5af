/*
 * report/phasemap.c: the carpet's phase map as a heat map (report/phasemap.h).
 *
 * phase-map.csv (report/series.h) drawn by gnuplot: one cell per cilium at
 * (column, row), coloured by its base's phase in [0, 2 pi) on a cyclic
 * palette (hue), so that phases near 0 and near 2 pi look alike, as they
 * are.  A carpet of one row or one column is drawn as boxes (gnuplot's
 * image needs 2 x 2 points).
 */
#include "report/phasemap.h"

#include <stdio.h>

#include "base/fsutil.h"
#include "base/strbuf.h"
#include "report/plot.h"

/* gnuplot's "with image" needs a grid of at least 2 x 2 points; a single
 * row or column of cilia is drawn as one filled box per cilium instead. */
static const char *cell_style(const mo_model *m) {
  if (m->carpet.rows >= 2 && m->carpet.cols >= 2) return "using 2:1:6 with image";
  return "using 2:1:(0.5):(0.5):6 with boxxyerror fillstyle solid noborder lc palette";
}

int mo_phase_map_plot(const mo_model *m, const char *dir, const mo_hooks *hooks, mo_error *err) {
  char png[4096];
  if (mo_path_join(png, sizeof png, dir, "phase-map.png") != 0) return mo_fail(err, MO_EIO, "%s: path too long", dir);
  mo_strbuf s = {0};
  mo_sb_printf(&s, "set datafile separator ','\n"
                   "set title \"%s: phase of each cilium's base (mid-stroke rise), rad\"\n"
                   "set xlabel 'cilium along the row'\nset ylabel 'row'\n"
                   "set xrange [0.5:%d.5]\nset yrange [0.5:%d.5]\nset size ratio %g\n"
                   "set palette model HSV defined (0 0 1 0.9, 1 1 1 0.9)\nset cbrange [0:2*pi]\n"
                   "set cbtics ('0' 0, 'pi/2' pi/2, 'pi' pi, '3pi/2' 3*pi/2, '2pi' 2*pi)\n"
                   "plot 'phase-map.csv' skip 1 %s notitle\n",
               m->name, m->carpet.cols, m->carpet.rows, (double)m->carpet.rows / (double)m->carpet.cols, cell_style(m));
  if (s.oom) {
    mo_sb_free(&s);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  int st = mo_plot(png, 900, 700, s.s, hooks, err);
  mo_sb_free(&s);
  return st;
}
