/*
 * cli/bench/scale.c: `morpho bench scale`, the cost of large networks.
 *
 * Three families of generated scenes (load/pattern.c), all with the NM-low
 * curve (V0 3.217e-7 m^3), 0.8 mm x 0.1 m laminar tubes and the Fig. 4
 * trapezoid (0-0.32 MPa, rise 1 s, hold 9 s, fall 4 s, rest 4 s):
 *   chain   N actuators in series from the supply;
 *   tree    a binary tree of N actuators in heap order fed from the supply;
 *   carpet  N / 2 two-segment cilia in rows x cols (rows = floor(sqrt(N/4)),
 *           cols = N / (2 rows)), each row a chain of bases from the supply
 *           and each tip behind its base's 0.17 mm x 10 mm needle (uniform
 *           bores, no row delay).  Its rows are twins (alike but for their
 *           ids), so morpho integrates one for all of them (run/parts.h);
 *           beside each point the same carpet whole (`--point carpetwhole:N`,
 *           "split": false), timed on one thread, shows the integrator's
 *           cost of every row;
 *   staggered  the same carpet with each row fed from its own copy of the
 *           supply delayed SCALE_ROW_DELAY_S per row, as problems/carpet-16x16's
 *           rows are.  Not one of the three families: it shows what
 *           rows that snap at their own times cost: morpho integrates its
 *           rows apart (run/parts.h), and beside each point the same carpet
 *           whole (`--point staggeredwhole:N`, "split": false, one integrator
 *           whose steps every row pays for), timed on one thread.  Its
 *           points stop at SCALE_STAGGERED_MAX_N.
 * Each point (family, N) runs in its own child process (`morpho bench scale
 * --point FAMILY:N[:SOLVER][:thread]`), so that the peak resident memory
 * (getrusage ru_maxrss) is the point's own: default accuracy (cvode-bdf,
 * rtol 1e-7, linear_solver auto), the timeseries reduced to the sources,
 * SCALE_CYCLES cycles by plain cycling, the whole run (simulation and
 * analysis) timed.  Reported per point: wall and CPU time per simulated
 * cycle, steps per cycle, CPU time per step per actuator, peak RSS, the
 * solver chosen.  Each point runs twice, in turn: on one thread (the
 * engine's own cost, which the fits and the goals use) and with the
 * analysis on a thread of its own (`:thread`, analysis/pipe.h, as
 * `morpho simulate` runs a large scene on two cores): its wall time per
 * cycle is reported beside.  Fitted exponents: least squares of log(time per cycle)
 * and log(peak RSS) against log N over each family's points with
 * N >= SCALE_FIT_MIN_N (below that fixed costs dominate).
 *
 * `--crossover` measures what engine/model.c's "auto" rule rests on: CPU
 * time per step of dense, band, sparse (KLU) and tree on chains and trees of
 * N = 4 ... 256, the solvers in turn at every N, best of --runs runs.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

#include "base/clock.h"
#include "base/fsutil.h"
#include "base/strbuf.h"
#include "cli/bench/bench.h"
#include "morpho/scene.h"
#include "report/plot.h"
#include "run/run.h"

#define SCALE_CYCLES 2      /* cycles per point: from rest, then one from the first cycle's end */
#define SCALE_FIT_MIN_N 64  /* smallest N in the exponent fits */

/* The exponents fitted per family (the first four over N >= SCALE_FIT_MIN_N):
 * time per cycle = steps per cycle x N x time per step per actuator, so the
 * time's exponent is the steps' plus 1 plus the per-step cost's; "last" is
 * the time's local exponent between the two largest N, where a family whose
 * steps per cycle have stopped growing shows its asymptotic cost. */
#define SCALE_SLOPE_LIST(X)                                        \
  X(TIME, "time per cycle")                                        \
  X(CPU, "CPU per cycle")                                          \
  X(MEMORY, "peak RSS")                                            \
  X(THREAD, "time per cycle, analysis thread")                     \
  X(STEPS, "steps per cycle")                                      \
  X(PER_STEP, "CPU per step per actuator")                         \
  X(LAST, "time per cycle between the two largest N")
#define SCALE_SLOPE_ID(id, title) SLOPE_##id,
enum { SCALE_SLOPE_LIST(SCALE_SLOPE_ID) NSLOPE };
#undef SCALE_SLOPE_ID

#define SCALE_ROW_DELAY_S 0.3       /* staggered: delay of each row's supply behind the previous row's, s */
#define SCALE_STAGGERED_MAX_N 4096  /* staggered: largest N (measured whole: 112 s a cycle at 4096, so 10^4 would take minutes) */

/* The families run whole beside each point ("split": false): the family, the point's name, and what its table
 * says of the family apart. */
#define SCALE_WHOLE_LIST(X)                                                                                              \
  X(CARPET, "carpetwhole",                                                                                               \
    "The carpet's rows are twins (alike but for their ids): one row is integrated for all of them (run/parts.h), and "   \
    "the analysis copies what its samples left to the other rows. Against the same carpet whole (\"split\": false: one " \
    "integrator over every row), both on one thread; apart, the steps are the one row's")                              \
  X(STAGGERED, "staggeredwhole",                                                                                         \
    "The staggered carpet's rows integrated apart (the default, run/parts.h) against the same carpet whole (\"split\": " \
    "false: one integrator), both on one thread; apart, the steps are the rows' summed, each over its own row's "        \
    "actuators")

/* The families: name, and whether the goals (issue 7) cover it. */
#define SCALE_FAMILY_LIST(X) \
  X(CHAIN, "chain", 1)       \
  X(TREE, "tree", 1)         \
  X(CARPET, "carpet", 1)     \
  X(STAGGERED, "staggered", 0)
#define SCALE_FAMILY_ID(id, name, goal) FAMILY_##id,
enum { SCALE_FAMILY_LIST(SCALE_FAMILY_ID) NFAMILY };
#undef SCALE_FAMILY_ID
#define SCALE_FAMILY_NAME(id, name, goal) name,
static const char *const families[] = {SCALE_FAMILY_LIST(SCALE_FAMILY_NAME)};
#undef SCALE_FAMILY_NAME
#define SCALE_FAMILY_GOAL(id, name, goal) goal,
static const int family_in_goals[] = {SCALE_FAMILY_LIST(SCALE_FAMILY_GOAL)};
#undef SCALE_FAMILY_GOAL
#define SCALE_WHOLE_ID(fam, name, intro) WHOLE_##fam,
enum { SCALE_WHOLE_LIST(SCALE_WHOLE_ID) NWHOLE };
#undef SCALE_WHOLE_ID
#define SCALE_WHOLE_FAMILY(fam, name, intro) FAMILY_##fam,
static const int whole_family[] = {SCALE_WHOLE_LIST(SCALE_WHOLE_FAMILY)};
#undef SCALE_WHOLE_FAMILY
#define SCALE_WHOLE_NAME(fam, name, intro) name,
static const char *const whole_names[] = {SCALE_WHOLE_LIST(SCALE_WHOLE_NAME)};
#undef SCALE_WHOLE_NAME
#define SCALE_WHOLE_INTRO(fam, name, intro) intro,
static const char *const whole_intro[] = {SCALE_WHOLE_LIST(SCALE_WHOLE_INTRO)};
#undef SCALE_WHOLE_INTRO
static const int sizes[] = {16, 64, 256, 1024, 4096, 10000};
#define NSIZE ((int)(sizeof sizes / sizeof sizes[0]))
static const int cross_sizes[] = {4, 8, 16, 32, 64, 128, 256};
#define NCROSS ((int)(sizeof cross_sizes / sizeof cross_sizes[0]))
static const char *const solvers[] = {"dense", "band", "sparse", "tree"};
#define NSOLVER 4

#define SCALE_ACTUATOR "{\"type\": \"NM-low\", \"unpressurised_volume\": 3.217e-07}"
#define SCALE_TUBE "{\"law\": \"laminar\", \"diameter\": 0.0008, \"length\": 0.1}"

/* The carpet of N actuators: rows = floor(sqrt(N / 4)), cols = N / (2 rows). */
static void carpet_shape(int n, int *rows, int *cols) {
  *rows = (int)floor(sqrt(n / 4.0));
  if (*rows < 1) *rows = 1;
  *cols = n / (2 * *rows);
  if (*cols < 1) *cols = 1;
}

/* The scene of a point as JSON text (malloc'd). */
static char *scene_json(const char *family, int n, const char *solver, int cycles) {
  mo_strbuf s = {0};
  mo_sb_printf(&s, "{\"name\": \"scale-%s-%d\", \"sources\": [{\"id\": \"supply\", \"waveform\": {\"shape\": \"trapezoid\", "
                   "\"low\": 0, \"high\": 320000.0, \"rise\": 1, \"hold\": 9, \"fall\": 4, \"rest\": 4}}], \"patterns\": [",
               family, n);
  if (!strcmp(family, "chain")) {
    mo_sb_printf(&s, "{\"pattern\": \"chain\", \"id\": \"c\", \"from\": \"supply\", \"n\": %d, \"actuator\": %s, \"tube\": %s}",
                 n, SCALE_ACTUATOR, SCALE_TUBE);
  } else if (!strcmp(family, "tree")) {
    mo_sb_printf(&s, "{\"pattern\": \"tree\", \"id\": \"f\", \"from\": \"supply\", \"arity\": 2, \"n\": %d, \"actuator\": %s, "
                     "\"tube\": %s}", n, SCALE_ACTUATOR, SCALE_TUBE);
  } else { /* carpet, staggered and their wholes */
    int rows, cols;
    carpet_shape(n, &rows, &cols);
    mo_sb_printf(&s, "{\"pattern\": \"carpet\", \"id\": \"cp\", \"from\": \"supply\", \"rows\": %d, \"cols\": %d, "
                     "\"base\": %s, \"tip\": %s, \"feed\": %s, \"row_tube\": %s, "
                     "\"needle\": {\"law\": \"laminar\", \"diameter\": 0.00017, \"length\": 0.01}",
                 rows, cols, SCALE_ACTUATOR, SCALE_ACTUATOR, SCALE_TUBE, SCALE_TUBE);
    if (strncmp(family, "staggered", 9) == 0) mo_sb_printf(&s, ", \"row_delay\": %.17g", SCALE_ROW_DELAY_S);
    mo_sb_printf(&s, "}");
  }
  mo_sb_printf(&s, "], \"simulate\": {\"max_cycles\": %d, \"periodic\": \"cycle\", \"record\": \"sources\", \"samples\": 200, "
                   "\"linear_solver\": \"%s\", \"split\": %s}}", cycles, solver ? solver : "auto",
               strstr(family, "whole") ? "false" : "true");
  if (s.oom) {
    mo_sb_free(&s);
    return NULL;
  }
  return s.s;
}

/* What one point measured. */
typedef struct point {
  int n, ndyn, cycles;
  double wall_s, cpu_s;
  double thread_wall_s; /* the same point with the analysis thread (NAN: not run) */
  long steps;
  long maxrss_kb;
  char solver[16];
} point;

static double self_cpu_s(void) {
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return (double)(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * (double)(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

/* Run one scene in this process. */
static int run_point(const char *family, int n, const char *solver, int thread, int cycles, point *p, mo_error *err) {
  memset(p, 0, sizeof *p);
  p->n = n;
  char *js = scene_json(family, n, solver, cycles);
  if (!js) return mo_fail(err, MO_ENOMEM, "out of memory");
  mo_scene *sc = NULL;
  int st = mo_scene_parse(js, strlen(js), "bench scale", &sc, err);
  free(js);
  mo_run r;
  memset(&r, 0, sizeof r);
  mo_run_opts o = mo_run_opts_default();
  if (st == MO_OK) st = mo_run_load_scene(&r, sc, &o, err);
  if (st == MO_OK) mo_data_set_analysis_thread(r.data, thread);
  double c0 = self_cpu_s(), t0 = mo_now_s();
  if (st == MO_OK) st = mo_run_exec(&r, err);
  p->wall_s = mo_now_s() - t0;
  p->cpu_s = self_cpu_s() - c0;
  if (st == MO_OK) {
    p->ndyn = r.model->ndyn;
    p->cycles = r.data->stats.cycles;
    p->steps = r.data->stats.steps;
    snprintf(p->solver, sizeof p->solver, "%s", mo_linsol_name(r.model->set.linsol));
  }
  mo_run_free(&r);
  mo_scene_free(sc);
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  p->maxrss_kb = ru.ru_maxrss;
  return st;
}

/* ---- the child: one point, one CSV line -------------------------------------------- */

int mo_bench_scale_point(const char *spec) {
  char family[16] = "", solver[16] = "", flag[16] = "";
  int n = 0;
  int k = sscanf(spec, "%15[a-z]:%d:%15[a-z]:%15[a-z]", family, &n, solver, flag);
  int thread = (k == 3 && !strcmp(solver, "thread")) || (k == 4 && !strcmp(flag, "thread"));
  if (k == 3 && thread) solver[0] = '\0';
  int known = 0;
  for (int i = 0; i < NFAMILY; ++i) known |= !strcmp(family, families[i]);
  for (int i = 0; i < NWHOLE; ++i) known |= !strcmp(family, whole_names[i]);
  if (k < 2 || !known || n < 1 || (k == 4 && !thread)) {
    fprintf(stderr, "morpho bench scale --point: '%s', expected FAMILY:N[:SOLVER][:thread] with FAMILY chain, tree, carpet, "
                    "staggered, carpetwhole or staggeredwhole\n", spec);
    return 2;
  }
  point p;
  mo_error err;
  if (run_point(family, n, solver[0] ? solver : NULL, thread, SCALE_CYCLES, &p, &err) != MO_OK) {
    fprintf(stderr, "morpho bench scale --point %s: %s\n", spec, err.msg);
    return 1;
  }
  printf("%d,%d,%s,%d,%.9g,%.9g,%ld,%ld\n", p.n, p.ndyn, p.solver, p.cycles, p.wall_s, p.cpu_s, p.steps, p.maxrss_kb);
  return 0;
}

/* ---- the parent ---------------------------------------------------------------------- */

static int spawn_point(const char *family, int n, int thread, point *p, mo_error *err) {
  char spec[64], out[64];
  snprintf(spec, sizeof spec, "%s:%d%s", family, n, thread ? ":thread" : "");
  snprintf(out, sizeof out, "/tmp/morpho-scale-XXXXXX");
  int fd = mkstemp(out);
  if (fd < 0) return mo_fail(err, MO_EIO, "cannot make a temporary file in /tmp");
  close(fd);
  char *argv[] = {MO_BENCH_SELF_EXE, "bench", "scale", "--point", spec, NULL};
  mo_spawn_cost cost;
  int st = mo_bench_spawn(argv, out, &cost, err);
  FILE *fp = st == MO_OK ? fopen(out, "r") : NULL;
  memset(p, 0, sizeof *p);
  p->thread_wall_s = NAN;
  if (st == MO_OK && (!fp || fscanf(fp, "%d,%d,%15[^,],%d,%lf,%lf,%ld,%ld", &p->n, &p->ndyn, p->solver, &p->cycles, &p->wall_s,
                                    &p->cpu_s, &p->steps, &p->maxrss_kb) != 8))
    st = mo_fail(err, MO_EIO, "bench scale --point %s: no result line", spec);
  if (fp) fclose(fp);
  remove(out);
  return st;
}

/* A point on one thread and with the analysis thread, in turn (the threaded
 * run first when thread_first): the first's counters, the other's wall time. */
static int spawn_both(const char *family, int n, int thread_first, point *p, mo_error *err) {
  point q;
  int st = spawn_point(family, n, thread_first, thread_first ? &q : p, err);
  if (st == MO_OK) st = spawn_point(family, n, !thread_first, thread_first ? p : &q, err);
  if (st == MO_OK) p->thread_wall_s = q.wall_s;
  return st;
}

/* Least-squares slope of log y against log x over the points with x >= xmin. */
static double loglog_slope(const double *x, const double *y, int n, double xmin) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int k = 0;
  for (int i = 0; i < n; ++i) {
    if (x[i] < xmin || !(y[i] > 0.0)) continue;
    double lx = log(x[i]), ly = log(y[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
    k++;
  }
  if (k < 2) return NAN;
  return (k * sxy - sx * sy) / (k * sxx - sx * sx);
}

static double per_cycle(const point *p) { return p->cycles > 0 ? p->wall_s / p->cycles : NAN; }

/* How many of the run's nsize sizes family f runs (the staggered carpet stops early). */
static int family_nsize(int f, int nsize) {
  int k = 0;
  while (k < nsize && (f != FAMILY_STAGGERED || sizes[k] <= SCALE_STAGGERED_MAX_N)) k++;
  return k;
}

/* One gnuplot datablock per family ($f0, $f1, ...): N, wall and CPU time
 * per cycle, peak RSS in MB, then one per whole run ($w0, $w1, ...): N and the
 * carpet's wall time per cycle whole.  Per-family blocks keep each family's points joined (a
 * filtered using-expression would break the lines). */
static void chart_data(mo_strbuf *s, const point P[NFAMILY][NSIZE], const point whole[NWHOLE][NSIZE], int nsize) {
  for (int f = 0; f < NFAMILY; ++f) {
    mo_sb_printf(s, "$f%d << EOD\n", f);
    for (int i = 0; i < family_nsize(f, nsize); ++i) {
      const point *p = &P[f][i];
      double c = p->cycles > 0 ? p->cycles : 1;
      mo_sb_printf(s, "%d %.6g %.6g %.6g %.6g %.6g\n", p->ndyn, p->wall_s / c, p->cpu_s / c, p->maxrss_kb / 1024.0,
                   p->thread_wall_s / c, p->steps / c);
    }
    mo_sb_printf(s, "EOD\n");
  }
  for (int w = 0; w < NWHOLE; ++w) {
    mo_sb_printf(s, "$w%d << EOD\n", w);
    for (int i = 0; i < family_nsize(whole_family[w], nsize); ++i) {
      const point *q = &whole[w][i];
      mo_sb_printf(s, "%d %.6g %.6g\n", q->ndyn, per_cycle(q), q->steps / (double)(q->cycles > 0 ? q->cycles : 1));
    }
    mo_sb_printf(s, "EOD\n");
  }
}

static int write_chart(const bench_ctx *B, const point P[NFAMILY][NSIZE], const point whole[NWHOLE][NSIZE], int nsize,
                       const double slope[NFAMILY][NSLOPE], mo_error *err) {
  if (!mo_plot_available()) return MO_OK;
  mo_strbuf s = {0};
  chart_data(&s, P, whole, nsize);
  mo_sb_printf(&s, "set logscale xy\nset grid\nset key top left\nset multiplot layout 1,3\n"
                   "set xlabel 'actuators N'\nset ylabel 'time per simulated cycle (s)'\n"
                   "set title 'time per cycle: CPU (solid), wall (dashed), wall with the analysis thread (dotted)'\nplot ");
  for (int f = 0; f < NFAMILY; ++f)
    mo_sb_printf(&s, "%s$f%d using 1:3 with linespoints lw 2 pt 7 lc %d title '%s (CPU exponent %.2f)', "
                 "$f%d using 1:2 with linespoints lw 1 dt 2 pt 6 lc %d notitle, "
                 "$f%d using 1:5 with linespoints lw 1 dt 3 pt 4 lc %d notitle",
                 f ? ", " : "", f, f + 1, families[f], slope[f][SLOPE_CPU], f, f + 1, f, f + 1);
  for (int w = 0; w < NWHOLE; ++w)
    mo_sb_printf(&s, ", $w%d using 1:2 with linespoints lw 2 dt 4 pt 8 lc %d title '%s whole, one integrator (wall)'", w,
                 whole_family[w] + 1, families[whole_family[w]]);
  mo_sb_printf(&s, "\nset ylabel 'integrator steps per cycle'\nset title 'steps per cycle'\nplot ");
  for (int f = 0; f < NFAMILY; ++f)
    mo_sb_printf(&s, "%s$f%d using 1:6 with linespoints lw 2 pt 7 lc %d title '%s (exponent %.2f)'", f ? ", " : "", f, f + 1,
                 families[f], slope[f][SLOPE_STEPS]);
  mo_sb_printf(&s, "\nset ylabel 'peak resident memory (MB)'\nset title 'peak memory'\nplot ");
  for (int f = 0; f < NFAMILY; ++f)
    mo_sb_printf(&s, "%s$f%d using 1:4 with linespoints lw 2 pt 7 lc %d title '%s (exponent %.2f)'", f ? ", " : "", f, f + 1,
                 families[f], slope[f][SLOPE_MEMORY]);
  mo_sb_printf(&s, "\nunset multiplot\n");
  char path[4200];
  snprintf(path, sizeof path, "%s/scale.png", B->out);
  int st = s.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_plot(path, 1800, 560, mo_sb_str(&s), NULL, err);
  mo_sb_free(&s);
  if (st == MO_OK) printf("wrote %s\n", path);
  return st;
}

static double fit_value(const point *p, int which);
static void fit_family(const point *P, int nsize, double *slope);

/* The goals against the measured points. */
static void goals(bench_ctx *B, const point P[NFAMILY][NSIZE], const point whole[NWHOLE][NSIZE], int nsize,
                  const double slope[NFAMILY][NSLOPE]) {
  mo_sb_printf(&B->md, "\nGoals (issue 7):\n\n");
  double worst = 0.0;
  int fitted = 1; /* a fit needs two sizes of N >= SCALE_FIT_MIN_N (fmax would take a NaN for 0: "met") */
  for (int f = 0; f < NFAMILY; ++f) {
    if (!family_in_goals[f]) continue;
    fitted = fitted && !isnan(slope[f][SLOPE_TIME]);
    worst = fmax(worst, slope[f][SLOPE_TIME]);
  }
  if (fitted)
    mo_sb_printf(&B->md, "- time per cycle exponent <= 1.15 for the chain, tree and carpet: largest %.2f (%s)\n", worst,
                 worst <= 1.15 ? "met" : "not met");
  else
    mo_sb_printf(&B->md, "- time per cycle exponent <= 1.15 for the chain, tree and carpet: not assessed (the fit needs two sizes of "
                         "N >= %d; this run's largest N is %d)\n", SCALE_FIT_MIN_N, sizes[nsize > 0 ? nsize - 1 : 0]);
  if (nsize >= 2) {
    mo_sb_printf(&B->md, "  - between each family's two largest N, not the goal's fit:");
    for (int f = 0; f < NFAMILY; ++f) {
      int k = family_nsize(f, nsize);
      if (k < 2) continue;
      mo_sb_printf(&B->md, "%s %s %.2f (N %d to %d, steps per cycle %.0f to %.0f)", f ? "," : "", families[f],
                   slope[f][SLOPE_LAST], sizes[k - 2], sizes[k - 1], fit_value(&P[f][k - 2], SLOPE_STEPS),
                   fit_value(&P[f][k - 1], SLOPE_STEPS));
    }
    mo_sb_printf(&B->md, "\n");
  }
  double ws[NSLOPE];
  fit_family(whole[WHOLE_CARPET], family_nsize(FAMILY_CARPET, nsize), ws);
  if (fitted && !isnan(ws[SLOPE_TIME]))
    mo_sb_printf(&B->md, "  - the carpet's rows are twins, one integrated for all; whole (one integrator over every row, the "
                         "integrator's cost without the twins) its time per cycle grows with exponent %.2f, its steps with %.2f\n",
                 ws[SLOPE_TIME], ws[SLOPE_STEPS]);
  if (family_nsize(FAMILY_STAGGERED, nsize) >= 2 && !isnan(slope[FAMILY_STAGGERED][SLOPE_TIME]))
    mo_sb_printf(&B->md, "- not a goal: the staggered carpet (rows fed %.2g s apart, N <= %d, its rows apart) grows with "
                         "exponent %.2f, its steps per cycle with %.2f\n",
                 SCALE_ROW_DELAY_S, SCALE_STAGGERED_MAX_N, slope[FAMILY_STAGGERED][SLOPE_TIME],
                 slope[FAMILY_STAGGERED][SLOPE_STEPS]);
  int i1024 = -1, i10k = -1;
  for (int i = 0; i < nsize; ++i) {
    if (sizes[i] == 1024) i1024 = i;
    if (sizes[i] == 10000) i10k = i;
  }
  if (i1024 >= 0) {
    double r = per_cycle(&P[FAMILY_TREE][i1024]) / per_cycle(&P[FAMILY_CHAIN][i1024]);
    mo_sb_printf(&B->md, "- tree of 1024 per cycle <= 2x chain of 1024: %.2fx (%s)\n", r, r <= 2.0 ? "met" : "not met");
  }
  if (i10k >= 0) {
    double t = per_cycle(&P[FAMILY_CHAIN][i10k]), mb = P[FAMILY_CHAIN][i10k].maxrss_kb / 1024.0;
    mo_sb_printf(&B->md, "- chain of 10^4 <= 15 s per cycle: %.1f s (%s); peak memory <= 200 MB: %.0f MB (%s)\n", t,
                 t <= 15.0 ? "met" : "not met", mb, mb <= 200.0 ? "met" : "not met");
  }
}

/* A point's value for the fits: time, CPU, memory, threaded time, steps, CPU per step per actuator. */
static double fit_value(const point *p, int which) {
  double c = p->cycles > 0 ? p->cycles : 1;
  switch (which) {
  case SLOPE_TIME: case SLOPE_LAST: return per_cycle(p);
  case SLOPE_CPU: return p->cpu_s / c;
  case SLOPE_MEMORY: return (double)p->maxrss_kb;
  case SLOPE_THREAD: return p->thread_wall_s / c;
  case SLOPE_STEPS: return p->steps / c;
  default: return p->cpu_s / (double)(p->steps > 0 ? p->steps : 1) / (p->ndyn > 0 ? p->ndyn : 1);
  }
}

/* The exponents of one family's points (row P[0..nsize)). */
static void fit_family(const point *P, int nsize, double *slope) {
  double x[NSIZE], y[NSIZE];
  for (int k = 0; k < NSLOPE; ++k) {
    for (int i = 0; i < nsize; ++i) {
      x[i] = P[i].ndyn;
      y[i] = fit_value(&P[i], k);
    }
    double xmin = k == SLOPE_LAST ? (nsize >= 2 ? x[nsize - 2] : INFINITY) : SCALE_FIT_MIN_N;
    slope[k] = loglog_slope(x, y, nsize, xmin);
  }
}

/* The exponents of every family, to the console and the markdown. */
static void exponents_table(bench_ctx *B, const point P[NFAMILY][NSIZE], int nsize, double slope[NFAMILY][NSLOPE]) {
#define SCALE_SLOPE_TITLE(id, title) title,
  static const char *const title[NSLOPE] = {SCALE_SLOPE_LIST(SCALE_SLOPE_TITLE)};
#undef SCALE_SLOPE_TITLE
  mo_sb_printf(&B->md, "\nFitted exponents (least squares in log-log, N >= %d; the last column from the two largest N only; "
                       "time = steps x N x cost per step per actuator, so the time's exponent is the steps' + 1 + the "
                       "cost's):\n\n| family |", SCALE_FIT_MIN_N);
  for (int k = 0; k < NSLOPE; ++k) mo_sb_printf(&B->md, " %s |", title[k]);
  mo_sb_printf(&B->md, "\n|---|");
  for (int k = 0; k < NSLOPE; ++k) mo_sb_printf(&B->md, "---|");
  mo_sb_printf(&B->md, "\n");
  for (int f = 0; f < NFAMILY; ++f) {
    fit_family(P[f], family_nsize(f, nsize), slope[f]);
    printf("%-9s exponents:", families[f]);
    mo_sb_printf(&B->md, "| %s |", families[f]);
    for (int k = 0; k < NSLOPE; ++k) {
      printf("%s %s %.2f", k ? "," : "", title[k], slope[f][k]);
      mo_sb_printf(&B->md, " %.2f |", slope[f][k]);
    }
    printf("\n");
    mo_sb_printf(&B->md, "\n");
  }
}

/* A carpet apart (the default) against whole, to the markdown. */
static void whole_table(bench_ctx *B, int w, const point *apart, const point *whole, int nsize) {
  int k = family_nsize(whole_family[w], nsize);
  if (k == 0) return;
  mo_sb_printf(&B->md, "\n%s:\n\n| N | rows x cols | whole, wall / cycle | its steps / cycle | "
                       "apart, wall / cycle | steps / cycle | whole / apart |\n|---|---|---|---|---|---|---|\n", whole_intro[w]);
  for (int i = 0; i < k; ++i) {
    int rows, cols;
    carpet_shape(sizes[i], &rows, &cols);
    double tw = per_cycle(&whole[i]), ta = per_cycle(&apart[i]);
    mo_sb_printf(&B->md, "| %d | %d x %d | %.3f s | %.0f | %.3f s | %.0f | %.1f |\n", sizes[i], rows, cols, tw,
                 fit_value(&whole[i], SLOPE_STEPS), ta, fit_value(&apart[i], SLOPE_STEPS), tw / ta);
  }
}

/* Whole run w at size i: spawned, to the console and the CSV (family index NFAMILY + w). */
static int spawn_whole(int w, int i, point *q, mo_strbuf *csv, mo_error *err) {
  int st = spawn_point(whole_names[w], sizes[i], 0, q, err);
  if (st != MO_OK) return st;
  double cq = q->cycles > 0 ? q->cycles : 1;
  printf("%-9s %6d %-7s %10.3f s %10.3f s %10.0f   (the %s whole)\n", "whole", sizes[i], q->solver, q->wall_s / cq,
         q->cpu_s / cq, q->steps / cq, families[whole_family[w]]);
  mo_sb_printf(csv, "%d,%s,%d,%d,%s,%d,%.6g,%.6g,%.6g,%.6g,%ld,\n", NFAMILY + w, whole_names[w], sizes[i], q->ndyn, q->solver,
               q->cycles, q->wall_s / cq, q->cpu_s / cq, q->steps / cq,
               q->cpu_s / (double)(q->steps > 0 ? q->steps : 1) / (q->ndyn > 0 ? q->ndyn : 1) * 1e9, q->maxrss_kb);
  return MO_OK;
}

static int bench_points(bench_ctx *B, int max_n, mo_error *err) {
  static point P[NFAMILY][NSIZE];
  static point whole[NWHOLE][NSIZE]; /* the carpets whole ("split": false), at the same sizes */
  int nsize = 0;
  while (nsize < NSIZE && sizes[nsize] <= max_n) nsize++;
  mo_strbuf csv = {0};
  mo_sb_printf(&csv, "family_index,family,n,ndyn,solver,cycles,wall_per_cycle_s,cpu_per_cycle_s,steps_per_cycle,"
                     "cpu_per_step_per_actuator_ns,maxrss_kb,wall_per_cycle_analysis_thread_s\n");
  mo_sb_printf(&B->md, "## Scale: chains, trees and carpets of N actuators\n\nThe chain, the binary tree and the carpet (N / 2 "
                       "two-segment cilia, each row a chain of bases from the one supply: the rows are twins, and one is "
                       "integrated for all) are the issue's families; the staggered carpet feeds each row from the supply delayed %.2g s behind the row "
                       "before, as problems/carpet-16x16 does, and stops at N = %d. Each point in its own process: default "
                       "accuracy, linear_solver auto, record sources, %d cycles by cycling, simulation and analysis "
                       "timed; peak RSS from getrusage. Each point runs twice, in turn: on one thread (the columns that the fits "
                       "and the goals use) and with the analysis on a thread of its own, as `morpho simulate` runs a large "
                       "scene on two cores (its wall time in the last column).\n\n| family | N | solver | wall / cycle | CPU / "
                       "cycle | steps / cycle | CPU / step / actuator | peak RSS | wall / cycle, analysis thread |\n"
                       "|---|---|---|---|---|---|---|---|---|\n",
               SCALE_ROW_DELAY_S, SCALE_STAGGERED_MAX_N, SCALE_CYCLES);
  printf("%-9s %6s %-7s %12s %12s %10s %14s %10s %12s\n", "family", "N", "solver", "wall/cycle", "cpu/cycle", "steps/cyc",
         "ns/step/act", "peak RSS", "thread wall");
  int st = MO_OK;
  /* sizes outer, families inner: the machine's drift spreads over the families alike */
  for (int i = 0; st == MO_OK && i < nsize; ++i)
    for (int f = 0; st == MO_OK && f < NFAMILY; ++f) {
      if (i >= family_nsize(f, nsize)) continue;
      point *p = &P[f][i];
      st = spawn_both(families[f], sizes[i], (i + f) % 2, p, err);
      if (st != MO_OK) break;
      double c = p->cycles > 0 ? p->cycles : 1;
      double nsa = p->cpu_s / (double)(p->steps > 0 ? p->steps : 1) / (p->ndyn > 0 ? p->ndyn : 1) * 1e9;
      double tw = p->thread_wall_s / c;
      printf("%-9s %6d %-7s %10.3f s %10.3f s %10.0f %14.1f %7.1f MB %10.3f s\n", families[f], p->n, p->solver, p->wall_s / c,
             p->cpu_s / c, p->steps / c, nsa, p->maxrss_kb / 1024.0, tw);
      fflush(stdout);
      mo_sb_printf(&csv, "%d,%s,%d,%d,%s,%d,%.6g,%.6g,%.6g,%.6g,%ld,%.6g\n", f, families[f], p->n, p->ndyn, p->solver,
                   p->cycles, p->wall_s / c, p->cpu_s / c, p->steps / c, nsa, p->maxrss_kb, tw);
      mo_sb_printf(&B->md, "| %s | %d | %s | %.3f s | %.3f s | %.0f | %.1f ns | %.1f MB | %.3f s (%+.0f %%) |\n", families[f],
                   p->n, p->solver, p->wall_s / c, p->cpu_s / c, p->steps / c, nsa, p->maxrss_kb / 1024.0, tw,
                   100.0 * (p->thread_wall_s / p->wall_s - 1.0));
      for (int w = 0; st == MO_OK && w < NWHOLE; ++w)
        if (whole_family[w] == f) st = spawn_whole(w, i, &whole[w][i], &csv, err);
    }
  double slope[NFAMILY][NSLOPE];
  if (st == MO_OK) {
    exponents_table(B, P, nsize, slope);
    for (int w = 0; w < NWHOLE; ++w) whole_table(B, w, P[whole_family[w]], whole[w], nsize);
    goals(B, P, whole, nsize, slope);
    char path[4200];
    snprintf(path, sizeof path, "%s/scale.csv", B->out);
    st = csv.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_write_file(path, mo_sb_str(&csv), csv.n, err);
    if (st == MO_OK) printf("wrote %s\n", path);
  }
  if (st == MO_OK) st = write_chart(B, P, whole, nsize, slope, err);
  mo_sb_free(&csv);
  return st;
}

/* ---- the crossovers of "auto" --------------------------------------------------------- */

static int bench_crossover(bench_ctx *B, mo_error *err) {
  static const char *const fam[] = {"chain", "tree"};
  int runs = B->runs_given ? B->runs : 3;
  mo_strbuf csv = {0};
  mo_sb_printf(&csv, "family,n,solver,steps,best_cpu_s,cpu_per_step_us\n");
  mo_sb_printf(&B->md, "## Linear-solver crossovers\n\nCPU time per step of one cycle (cvode-bdf, rtol 1e-7), best of %d "
                       "runs, the solvers in turn at every N.\n\n| family | N | dense | band | sparse | tree |\n|---|---|---|---|---|---|\n",
               runs);
  printf("%-6s %5s %12s %12s %12s %12s   (CPU us per step)\n", "family", "N", "dense", "band", "sparse", "tree");
  int st = MO_OK;
  for (int f = 0; f < 2 && st == MO_OK; ++f)
    for (int i = 0; i < NCROSS && st == MO_OK; ++i) {
      double best[NSOLVER];
      long steps[NSOLVER] = {0};
      for (int s = 0; s < NSOLVER; ++s) best[s] = INFINITY;
      for (int k = 0; k < runs && st == MO_OK; ++k)
        for (int s = 0; s < NSOLVER && st == MO_OK; ++s) {
          point p;
          st = run_point(fam[f], cross_sizes[i], solvers[s], 0, 1, &p, err);
          if (st == MO_OK && p.cpu_s < best[s]) best[s] = p.cpu_s;
          steps[s] = p.steps;
        }
      if (st != MO_OK) break;
      double us[NSOLVER];
      for (int s = 0; s < NSOLVER; ++s) {
        us[s] = best[s] / (double)(steps[s] > 0 ? steps[s] : 1) * 1e6;
        mo_sb_printf(&csv, "%s,%d,%s,%ld,%.6g,%.6g\n", fam[f], cross_sizes[i], solvers[s], steps[s], best[s], us[s]);
      }
      printf("%-6s %5d %12.2f %12.2f %12.2f %12.2f\n", fam[f], cross_sizes[i], us[0], us[1], us[2], us[3]);
      fflush(stdout);
      mo_sb_printf(&B->md, "| %s | %d | %.2f us | %.2f us | %.2f us | %.2f us |\n", fam[f], cross_sizes[i], us[0], us[1], us[2],
                   us[3]);
    }
  if (st == MO_OK) {
    char path[4200];
    snprintf(path, sizeof path, "%s/crossover.csv", B->out);
    st = csv.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_write_file(path, mo_sb_str(&csv), csv.n, err);
    if (st == MO_OK) printf("wrote %s\n", path);
  }
  mo_sb_free(&csv);
  return st;
}

int mo_bench_scale(bench_ctx *B, mo_error *err) {
  if (B->crossover) return bench_crossover(B, err);
  return bench_points(B, B->max_n > 0 ? B->max_n : sizes[NSIZE - 1], err);
}
