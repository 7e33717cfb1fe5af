/*
 * cli/bench/process.c: `morpho bench process`, the whole command against
 * the solver (see cli/bench/bench.h).
 *
 * For each paper scene, --runs times in turn (medians reported), the tool
 * spawns itself (/proc/self/exe, or the --against binary as well,
 * alternately, so that drift in the machine's speed hits both alike):
 *   whole    `morpho simulate SCENE --out TMP --quiet`, wall time from
 *            posix_spawn to waitpid, and the solver's wall_s from the
 *            summary.json it wrote (mo_simulate: the periodic loop);
 *   phases   `morpho bench process --phases SCENE --out TMP`: one fresh
 *            process runs simulate's pipeline with each phase timed and
 *            prints them: load (scene file, JSON, checks, curve files and
 *            splines), compile (model and data), solve (mo_simulate),
 *            analysis (metrics, series table, summary), format (the
 *            timeseries CSV text alone, written once more to /dev/null) and
 *            write (summary.json and timeseries.csv: text, files, fsync);
 *   start-up `morpho --version`: exec, dynamic loading, exit; the floor of
 *            any command.
 * whole minus the phases is the process's own cost (exec, loading of the
 * shared libraries, exit).  The goal checked: whole <= 2 x solver.
 * Pages: the minor page faults of the simulate and of /bin/true (wait4),
 * and what the first touch of a fresh anonymous page costs in this
 * process (PAGE_PROBE pages mapped, touched and timed, each run), so that
 * the table shows how much of the whole is the pages the command touches
 * beyond the floor.
 * Writes process.csv and a markdown table (process.md, or a section of
 * BENCH.md).  Nothing here is asserted by the tests.
 */
#define _DEFAULT_SOURCE /* MAP_ANONYMOUS */
#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "base/clock.h"
#include "base/fsutil.h"
#include "cli/heap.h"
#include "cli/bench/bench.h"
#include "engine/sim.h"
#include "report/result.h"
#include "report/series.h"
#include "run/run.h"

extern char **environ;

#define PROCESS_GOAL 2.0 /* whole-process time / solver time to reach */
#define PROCESS_RUNS 11  /* default repetitions: at least 10, odd for a plain median */
#define SELF_EXE MO_BENCH_SELF_EXE
#define FLOOR_EXE "/bin/true" /* the least a process costs on this machine */
#define PAGE_PROBE 256         /* fresh pages touched to time a first touch (1 MB) */

/* The phases of one simulate, s (NAN when not measured). */
#define MO_PHASE_LIST(X) \
  X(load)                \
  X(compile)             \
  X(solve)               \
  X(analysis)            \
  X(format)              \
  X(write)

enum {
#define MO_PHASE_ENUM(name) PHASE_##name,
  MO_PHASE_LIST(MO_PHASE_ENUM)
#undef MO_PHASE_ENUM
      NPHASE
};

static const char *phase_name[NPHASE] = {
#define MO_PHASE_NAME(name) #name,
    MO_PHASE_LIST(MO_PHASE_NAME)
#undef MO_PHASE_NAME
};

/* ---- the child: one simulate, its phases timed -------------------------------- */

static int timed_pipeline(const char *scene, const char *out, double *ph, mo_error *err) {
  for (int k = 0; k < NPHASE; ++k) ph[k] = NAN;
  mo_run r;
  memset(&r, 0, sizeof r);
  mo_scene *sc = NULL;
  mo_run_opts o = mo_run_opts_default();
  double t0 = mo_now_s();
  int st = mo_scene_load(scene, &sc, err);
  double t1 = mo_now_s();
  ph[PHASE_load] = t1 - t0;
  if (st != MO_OK) return st;
  st = mo_run_load_scene(&r, sc, &o, err);
  r.scene = sc;
  r.own_scene = 1;
  double t2 = mo_now_s();
  ph[PHASE_compile] = t2 - t1;
  if (st == MO_OK && r.spec->sim.model_level == -1) { /* "model": "auto": the ladder, solve and analysis in one */
    st = mo_run_exec(&r, err);
    ph[PHASE_solve] = mo_now_s() - t2;
  } else if (st == MO_OK) {
    st = mo_simulate(r.model, r.data, err);
    double t3 = mo_now_s();
    ph[PHASE_solve] = t3 - t2;
    if (st == MO_OK && (st = mo_metrics_compute(r.model, r.data, &r.metrics, err)) == MO_OK)
      st = mo_result_make(r.model, r.data, r.metrics, NULL, &r.result, err);
    ph[PHASE_analysis] = mo_now_s() - t3;
  }
  if (st == MO_OK) {
    FILE *null = fopen("/dev/null", "w");
    double t4 = mo_now_s();
    if (null) mo_series_write_csv(&r.result->series, null);
    double t5 = mo_now_s();
    if (null) fclose(null);
    ph[PHASE_format] = t5 - t4;
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", out ? out : ".");
    st = mo_run_write(&r, dir, err);
    ph[PHASE_write] = mo_now_s() - t5;
  }
  mo_run_free(&r);
  return st;
}

int mo_bench_process_phases(const char *scene, const char *out) {
  double ph[NPHASE];
  mo_error err;
  mo_cli_heap_for_one_run(); /* as morpho simulate */
  int st = timed_pipeline(scene, out, ph, &err);
  if (st != MO_OK) {
    fprintf(stderr, "morpho bench process --phases: %s\n", err.msg);
    return 1;
  }
  for (int k = 0; k < NPHASE; ++k) printf("%s%.9g", k ? "," : "", ph[k]);
  printf("\n");
  return 0;
}

/* ---- the parent: spawn, time, read back ----------------------------------------- */

static int read_solver_wall(const char *dir, double *wall, mo_error *err) {
  char path[4200];
  snprintf(path, sizeof path, "%s/summary.json", dir);
  json_error_t je;
  json_t *j = json_load_file(path, 0, &je);
  json_t *w = j ? json_object_get(json_object_get(j, "solver"), "wall_s") : NULL;
  int ok = w && json_is_number(w);
  if (ok) *wall = json_number_value(w);
  json_decref(j);
  return ok ? MO_OK : mo_fail(err, MO_EIO, "%s: no solver.wall_s", path);
}

static int read_phases(const char *path, double *ph, mo_error *err) {
  FILE *fp = fopen(path, "r");
  int n = 0;
  for (; fp && n < NPHASE; ++n) {
    char word[64];
    if (fscanf(fp, "%63[^,\n]%*c", word) != 1) break;
    ph[n] = strtod(word, NULL);
  }
  if (fp) fclose(fp);
  return n == NPHASE ? MO_OK : mo_fail(err, MO_EIO, "%s: expected %d phase times", path, NPHASE);
}

/* One tool's samples for one scene: runs x (whole, solver, start-up, phases). */
#define MO_SAMPLE_SERIES(X) X(whole) X(cpu) X(solver) X(startup) X(floor_s) X(faults) X(floor_faults) X(touch_s)

typedef struct samples {
#define MO_SAMPLE_FIELD(f) double *f;
  MO_SAMPLE_SERIES(MO_SAMPLE_FIELD)
#undef MO_SAMPLE_FIELD
  double *phase[NPHASE];
} samples;

static int samples_make(samples *s, int runs) {
  memset(s, 0, sizeof *s);
  int bad = 0;
#define MO_SAMPLE_MAKE(f) bad |= (s->f = calloc((size_t)runs, sizeof(double))) == NULL;
  MO_SAMPLE_SERIES(MO_SAMPLE_MAKE)
#undef MO_SAMPLE_MAKE
  for (int k = 0; k < NPHASE; ++k) bad |= (s->phase[k] = calloc((size_t)runs, sizeof(double))) == NULL;
  return bad ? -1 : 0;
}

static void samples_free(samples *s) {
#define MO_SAMPLE_FREE(f) free(s->f);
  MO_SAMPLE_SERIES(MO_SAMPLE_FREE)
#undef MO_SAMPLE_FREE
  for (int k = 0; k < NPHASE; ++k) free(s->phase[k]);
}

/* The first touch of one fresh anonymous page here, s (NAN if it cannot map). */
static double page_touch_s(void) {
  long page = sysconf(_SC_PAGESIZE);
  size_t len = (size_t)PAGE_PROBE * (size_t)page;
  volatile char *p = mmap(NULL, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) return NAN;
  double t0 = mo_now_s();
  for (size_t i = 0; i < len; i += (size_t)page) p[i] = 1;
  double t = (mo_now_s() - t0) / PAGE_PROBE;
  munmap((void *)p, len);
  return t;
}

/* Run k of tool t on one scene: the three spawns.  Each tool writes into a folder of its own
 * (out-T): one tool's files replaced by the other's make the second pay for the first's ways of
 * writing (ext4 flushes a file renamed over an old one, and the next unlink waits for that flush),
 * which hid the exchange of outputs (base/fsutil.h) when both wrote one folder. */
static int measure_once(const char *tool, int t, const char *scene, const char *tmp, samples *s, int k,
                        mo_error *err) {
  char outdir[4096], phfile[4200];
  snprintf(outdir, sizeof outdir, "%s/out-%d", tmp, t);
  snprintf(phfile, sizeof phfile, "%s/phases.txt", tmp);
  char *sim[] = {(char *)tool, "simulate", (char *)scene, "--out", outdir, "--quiet", NULL};
  char *phs[] = {(char *)tool, "bench", "process", "--phases", (char *)scene, "--out", outdir, NULL};
  char *ver[] = {(char *)tool, "--version", NULL};
  mo_spawn_cost c;
  int st = mo_bench_spawn(sim, NULL, &c, err);
  s->whole[k] = c.wall;
  s->cpu[k] = c.cpu;
  s->faults[k] = (double)c.minflt;
  if (st == MO_OK) st = read_solver_wall(outdir, &s->solver[k], err);
  if (st == MO_OK) st = mo_bench_spawn(phs, phfile, &c, err);
  double ph[NPHASE];
  if (st == MO_OK) st = read_phases(phfile, ph, err);
  for (int p = 0; st == MO_OK && p < NPHASE; ++p) s->phase[p][k] = ph[p];
  if (st == MO_OK) st = mo_bench_spawn(ver, NULL, &c, err);
  s->startup[k] = c.wall;
  char *nothing[] = {FLOOR_EXE, NULL};
  s->floor_s[k] = s->floor_faults[k] = NAN;
  if (st == MO_OK && access(FLOOR_EXE, X_OK) == 0 && (st = mo_bench_spawn(nothing, NULL, &c, err)) == MO_OK) {
    s->floor_s[k] = c.wall;
    s->floor_faults[k] = (double)c.minflt;
  }
  s->touch_s[k] = page_touch_s();
  return st;
}

static void remove_outputs(const char *tmp, int ntool) {
  const char *files[] = {"summary.json", "timeseries.csv", "kymograph.csv", "phase-map.csv", "manifest.json"};
  char path[4200];
  for (int t = 0; t < ntool; ++t) {
    for (size_t i = 0; i < sizeof files / sizeof files[0]; ++i) {
      snprintf(path, sizeof path, "%s/out-%d/%s", tmp, t, files[i]);
      unlink(path);
    }
    snprintf(path, sizeof path, "%s/out-%d", tmp, t);
    rmdir(path);
  }
  snprintf(path, sizeof path, "%s/phases.txt", tmp);
  unlink(path);
  rmdir(tmp);
}

/* Medians of one tool on one scene into the CSV, the markdown table and stdout. */
static void report(bench_ctx *B, int runs, mo_strbuf *csv, const char *scene, const char *label, const samples *s) {
  double whole = mo_median(s->whole, runs), cpu = mo_median(s->cpu, runs), solver = mo_median(s->solver, runs);
  double floor_s = mo_median(s->floor_s, runs), startup = mo_median(s->startup, runs), ph[NPHASE], sum = 0.0;
  for (int k = 0; k < NPHASE; ++k) {
    ph[k] = mo_median(s->phase[k], runs);
    if (k != PHASE_format && isfinite(ph[k])) sum += ph[k];
  }
  double ratio = whole / solver;
  const char *ok = ratio <= PROCESS_GOAL ? "yes" : "no";
  mo_sb_printf(csv, "%s,%s,%d,%.6g,%.6g,%.6g,%.4g,%.6g,%.6g", scene, label, runs, whole, cpu, solver, ratio, floor_s, startup);
  printf("%-16s %-6s %8.2f %8.2f %8.2f %6.2f %-3s %8.2f %8.2f", scene, label, whole * 1e3, cpu * 1e3, solver * 1e3, ratio, ok,
         floor_s * 1e3, startup * 1e3);
  mo_sb_printf(&B->md, "| %s | %s | %.2f | %.2f | %.2f | %.2f (%s) | %.2f | %.2f |", scene, label, whole * 1e3, cpu * 1e3,
               solver * 1e3, ratio, ok, floor_s * 1e3, startup * 1e3);
  for (int k = 0; k < NPHASE; ++k) {
    mo_sb_printf(csv, ",%.6g", ph[k]);
    printf(" %8.2f", ph[k] * 1e3);
    mo_sb_printf(&B->md, " %.2f |", ph[k] * 1e3);
  }
  double faults = mo_median(s->faults, runs), floor_faults = mo_median(s->floor_faults, runs);
  double touch = mo_median(s->touch_s, runs), pages_s = (faults - floor_faults) * touch;
  mo_sb_printf(csv, ",%.6g,%.0f,%.0f,%.4g,%.4g\n", whole - sum, faults, floor_faults, touch, pages_s);
  printf(" %8.2f %6.0f %6.0f %6.2f %8.2f\n", (whole - sum) * 1e3, faults, floor_faults, touch * 1e6, pages_s * 1e3);
  mo_sb_printf(&B->md, " %.2f | %.0f | %.0f | %.2f | %.2f |\n", (whole - sum) * 1e3, faults, floor_faults, touch * 1e6,
               pages_s * 1e3);
}

/* The 1, 5 and 15 minute load averages (Linux), or "unknown". */
static const char *load_average(char *buf, size_t len) {
  FILE *fp = fopen("/proc/loadavg", "r");
  double a[3];
  if (fp && fscanf(fp, "%lf %lf %lf", &a[0], &a[1], &a[2]) == 3)
    snprintf(buf, len, "%.2f, %.2f, %.2f", a[0], a[1], a[2]);
  else
    snprintf(buf, len, "unknown");
  if (fp) fclose(fp);
  return buf;
}

static void headers(bench_ctx *B, int runs, mo_strbuf *csv) {
  char la[64];
  mo_sb_printf(csv,
               "scene,tool,runs,median_whole_s,median_whole_cpu_s,median_solver_s,whole_over_solver,median_bin_true_s,"
               "median_startup_s");
  mo_sb_printf(&B->md,
               "## The whole command\n\nMedian of %d runs of `morpho simulate SCENE --quiet` as a process (spawn to exit) "
               "against the solver's time in its summary.json (mo_simulate), the goal being at most %g x; its CPU time (user + "
               "system) is less sensitive to other load on the machine. /bin/true is the "
               "least any process costs here; start-up is `morpho --version`; the phases come from a process of their own "
               "each run (`morpho bench process --phases`), and format (the timeseries text alone) is a part of write; "
               "rest = whole - the phases (exec, dynamic loading, exit). Pages: the minor page faults of the simulate and of "
               "/bin/true (the pages each touched first), the cost of a first touch of a fresh page measured in the bench "
               "itself (%d pages each run, in us), and what the pages the simulate touches beyond /bin/true's cost at that "
               "rate (ms; they fall in every phase). Times in ms; load average %s when it started.%s%s%s\n\n"
               "| scene | tool | whole | whole, CPU | solver | whole / solver (<= %g) | /bin/true | start-up |",
               runs, PROCESS_GOAL, PAGE_PROBE, load_average(la, sizeof la), B->against ? " Tool this: this build; other: `" : "",
               B->against ? B->against : "", B->against ? "`, timed in turn with it." : "", PROCESS_GOAL);
  printf("%-16s %-6s %8s %8s %8s %6s %-3s %8s %8s", "scene", "tool", "whole", "cpu", "solver", "ratio", "2x", "bin/true",
         "start-up");
  for (int k = 0; k < NPHASE; ++k) {
    mo_sb_printf(csv, ",median_%s_s", phase_name[k]);
    mo_sb_printf(&B->md, " %s |", phase_name[k]);
    printf(" %8s", phase_name[k]);
  }
  mo_sb_printf(csv, ",process_rest_s,median_faults,median_bin_true_faults,median_page_touch_s,pages_beyond_floor_s\n");
  mo_sb_printf(&B->md, " rest | pages | /bin/true pages | touch (us) | pages' cost |\n|---|---|---|---|---|---|---|---|");
  for (int k = 0; k < NPHASE; ++k) mo_sb_printf(&B->md, "---|");
  mo_sb_printf(&B->md, "---|---|---|---|---|\n");
  printf(" %8s %6s %6s %6s %8s  (ms; touch us)\n", "rest", "pages", "floor", "touch", "pg cost");
}

int mo_bench_process(bench_ctx *B, mo_error *err) {
  char self[4096];
  ssize_t n = readlink(SELF_EXE, self, sizeof self - 1);
  if (n <= 0) return mo_fail(err, MO_EIO, "%s: cannot read the tool's own path (%s)", SELF_EXE, strerror(errno));
  self[n] = '\0';
  const char *tools[2] = {self, B->against}, *labels[2] = {"this", "other"};
  int ntool = B->against ? 2 : 1;
  char tmp[] = "/tmp/morpho-bench-process-XXXXXX";
  if (!mkdtemp(tmp)) return mo_fail(err, MO_EIO, "cannot make a temporary folder in /tmp (%s)", strerror(errno));
  mo_strbuf csv = {0};
  int runs = B->runs_given ? B->runs : PROCESS_RUNS;
  headers(B, runs, &csv);
  int st = MO_OK;
  for (int i = 0; st == MO_OK && i < mo_paper_scene_count; ++i) {
    char scene[4096];
    snprintf(scene, sizeof scene, "%s/%s.json", B->problems, mo_paper_scenes[i]);
    samples s[2];
    int bad = samples_make(&s[0], runs) | samples_make(&s[1], runs);
    if (bad) st = mo_fail(err, MO_ENOMEM, "out of memory");
    for (int k = 0; st == MO_OK && k < runs; ++k)
      for (int t = 0; st == MO_OK && t < ntool; ++t)
        st = measure_once(tools[(t + k) % ntool], (t + k) % ntool, scene, tmp, &s[(t + k) % ntool], k, err);
    for (int t = 0; st == MO_OK && t < ntool; ++t) report(B, runs, &csv, mo_paper_scenes[i], labels[t], &s[t]);
    samples_free(&s[0]);
    samples_free(&s[1]);
  }
  remove_outputs(tmp, ntool);
  mo_sb_printf(&B->md, "\n");
  if (st == MO_OK) {
    char path[4096];
    snprintf(path, sizeof path, "%s/process.csv", B->out);
    st = csv.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_write_file(path, mo_sb_str(&csv), csv.n, err);
  }
  mo_sb_free(&csv);
  return st;
}
