/*
 * test_embed_threads.c: morpho embedded in a threaded program, through the
 * shared library and <morpho/morpho.h> only.
 *
 *  1. Two scenes are loaded once, compiled once and freed before their
 *     models (morpho/scene.h allows it); NJOBS runs of them are spread over
 *     NTHREADS pthreads, each with data of its own on the shared const
 *     models (morpho/simulate.h).  Every run equals the single-threaded run
 *     of its scene bit for bit: every metric, the whole series table, the
 *     cycles and the warnings.
 *  2. While the library runs, file descriptors 1 and 2 go to a file that
 *     must stay empty: the library prints nothing (morpho/status.h).  Log
 *     and progress callbacks are called only on the thread that made the
 *     call (morpho/hooks.h), also for a sweep on worker threads.
 *  3. An interrupt flag raised from another thread stops a long run
 *     (chain-1000, minutes) with MO_EINTERRUPTED and "interrupted at t =",
 *     inside a waveform segment rather than at its end (one integrator
 *     call spans a segment: up to 1.8 s of chain-1000 before the RHS read
 *     the flag); the delay is printed, not asserted.
 *  4. NULL arguments, a NULL mo_error, and too small caller-owned buffers:
 *     a status or a truncated NUL-terminated text, never a crash.
 *  5. Results outlive their model and data, which may be freed in either
 *     order; every make has its free, and the frees accept NULL
 *     (LeakSanitizer checks the pairs in CI).
 * Under ThreadSanitizer in CI (.ci/run).
 */
#define _POSIX_C_SOURCE 200809L
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "morpho/morpho.h"
#include "testutil.h"

#define NTHREADS 3 /* more workers than the 2 cores of CI: they interleave */
#define NJOBS 8    /* runs in all, alternating the two scenes */
#define NSCENES 2
#define INTERRUPT_AFTER_S 0.3 /* let the long run get into its cycles first */
#define CHAIN_PERIOD_S 18.0   /* chain-1000's trapezoid: rise 1, hold 9, fall 4, rest 4 s */
static const double chain_corners[] = {0.0, 1.0, 10.0, 14.0, 18.0};

static const char *const scene_names[NSCENES] = {"fig3-config4", "fig4-metachrony"};

/* ---- silence of fds 1 and 2 ------------------------------------------------------ */

typedef struct capture {
  int saved[2];
  char path[64];
  int fd;
} capture;

static void capture_begin(capture *c) {
  fflush(stdout);
  fflush(stderr);
  snprintf(c->path, sizeof c->path, "/tmp/morpho-embed-XXXXXX");
  c->fd = mkstemp(c->path);
  for (int i = 0; i < 2; ++i) {
    c->saved[i] = dup(i + 1);
    if (c->fd >= 0) dup2(c->fd, i + 1);
  }
}

/* Restore fds 1 and 2; the bytes the library wrote meanwhile (-1: no capture). */
static long capture_end(capture *c, const char *what) {
  fflush(stdout);
  fflush(stderr);
  for (int i = 0; i < 2; ++i) {
    dup2(c->saved[i], i + 1);
    close(c->saved[i]);
  }
  if (c->fd < 0) return -1;
  long n = (long)lseek(c->fd, 0, SEEK_END);
  if (n > 0) {
    char buf[512];
    lseek(c->fd, 0, SEEK_SET);
    ssize_t k = read(c->fd, buf, sizeof buf - 1);
    buf[k > 0 ? k : 0] = '\0';
    fprintf(stderr, "%s: the library wrote %ld bytes to stdout/stderr: %s\n", what, n, buf);
  }
  close(c->fd);
  unlink(c->path);
  return n;
}

/* ---- one run, kept for comparison ------------------------------------------------- */

typedef struct run_out {
  int status, cycles, nwarn, nrow, ncol;
  double *metrics; /* mo_metric_count() values */
  double *table;   /* nrow x ncol */
} run_out;

static void run_out_free(run_out *o) {
  free(o->metrics);
  free(o->table);
  memset(o, 0, sizeof *o);
}

/* The result r into o (r freed). */
static void keep_result(mo_result *r, run_out *o) {
  mo_error err;
  int nm = mo_metric_count();
  o->metrics = calloc((size_t)nm, sizeof *o->metrics);
  for (int i = 0; o->metrics && i < nm; ++i) {
    const char *name = mo_metric_name(i);
    char fixed[128];
    /* an indexed metric: its first element */
    if (strstr(name, "[i]")) snprintf(fixed, sizeof fixed, "%.*s[0]", (int)(strstr(name, "[i]") - name), name);
    else snprintf(fixed, sizeof fixed, "%s", name);
    if (mo_result_metric(r, fixed, &o->metrics[i], &err) != MO_OK) o->status = -1;
  }
  o->cycles = mo_result_cycles(r);
  o->nwarn = mo_result_warning_count(r);
  o->nrow = mo_result_series_rows(r);
  o->ncol = mo_result_series_columns(r);
  size_t n = (size_t)o->nrow * (size_t)o->ncol;
  o->table = malloc((n ? n : 1) * sizeof *o->table);
  if (o->table && n) memcpy(o->table, mo_result_series_data(r), n * sizeof *o->table);
  mo_result_free(r);
}

/* Bit for bit (NaN equal to NaN of the same bits). */
static int same_run(const run_out *a, const run_out *b) {
  size_t n = (size_t)a->nrow * (size_t)a->ncol;
  return a->status == b->status && a->cycles == b->cycles && a->nwarn == b->nwarn && a->nrow == b->nrow &&
         a->ncol == b->ncol && a->metrics && b->metrics &&
         !memcmp(a->metrics, b->metrics, (size_t)mo_metric_count() * sizeof *a->metrics) && a->table && b->table &&
         !memcmp(a->table, b->table, n * sizeof *a->table);
}

/* ---- callbacks that note their thread ---------------------------------------------- */

typedef struct hook_seen {
  pthread_t owner;
  int calls, foreign; /* callbacks, and those on another thread than owner */
} hook_seen;

static void note_log(void *user, mo_log_level level, const char *line) {
  hook_seen *h = user;
  h->calls++;
  h->foreign += !pthread_equal(pthread_self(), h->owner);
  (void)level;
  (void)line;
}

static void note_progress(void *user, const mo_progress *p) {
  hook_seen *h = user;
  h->calls++;
  h->foreign += !pthread_equal(pthread_self(), h->owner);
  (void)p;
}

static mo_hooks hooks_for(hook_seen *seen, mo_interrupt *flag) {
  seen->owner = pthread_self();
  mo_hooks h = mo_default_hooks();
  h.log = note_log;
  h.progress = note_progress;
  h.user = seen;
  h.interrupt = flag;
  h.progress_interval_s = 1e-3;
  return h;
}

/* ---- the runs ------------------------------------------------------------------------ */

static int simulate_into(const mo_model *m, mo_data *d, run_out *o) {
  mo_error err;
  mo_result *r = NULL;
  o->status = mo_simulate(m, d, &err);
  if (o->status == MO_OK) o->status = mo_analyze(m, d, &r, &err);
  if (o->status == MO_OK) keep_result(r, o);
  return o->status;
}

typedef struct worker {
  int index;
  const mo_model *const *models;
  run_out *out; /* NJOBS */
  hook_seen seen;
  int failed;
} worker;

static void *work(void *arg) {
  worker *w = arg;
  mo_error err;
  mo_data *d[NSCENES] = {NULL};
  mo_hooks h = hooks_for(&w->seen, NULL);
  for (int k = 0; k < NSCENES; ++k) {
    if (mo_data_make(w->models[k], &d[k], &err) != MO_OK) w->failed = 1;
    mo_data_set_hooks(d[k], &h);
  }
  for (int j = w->index; j < NJOBS && !w->failed; j += NTHREADS)
    if (simulate_into(w->models[j % NSCENES], d[j % NSCENES], &w->out[j]) != MO_OK) w->failed = 1;
  for (int k = 0; k < NSCENES; ++k) mo_data_free(d[k]);
  return NULL;
}

static mo_model *compile_problem(const char *name) {
  mo_error err;
  mo_scene *s = NULL;
  mo_model *m = NULL;
  if (mo_scene_load(test_source("problems/%s.json", name), &s, &err) == MO_OK)
    mo_model_compile(s, MO_LEVEL_SCENE, &m, &err);
  mo_scene_free(s); /* before its model */
  return m;
}

/* A result outlives its model and data, freed in either order (morpho/result.h). */
static void test_free_order(const mo_model *shared) {
  mo_error err;
  mo_scene *s = NULL;
  mo_model *m = NULL;
  mo_data *d = NULL;
  mo_result *r = NULL;
  double area_shared = NAN, area = NAN;
  CHECK_OK(mo_scene_load(test_source("problems/%s.json", scene_names[0]), &s, &err), err);
  if (s) CHECK_OK(mo_model_compile(s, MO_LEVEL_SCENE, &m, &err), err);
  if (m) CHECK_OK(mo_data_make(m, &d, &err), err);
  if (d) CHECK_OK(mo_simulate(m, d, &err), err);
  if (d) CHECK_OK(mo_analyze(m, d, &r, &err), err);
  mo_model_free(m); /* the model before its data and its scene */
  mo_data_free(d);
  mo_scene_free(s);
  if (!r) return;
  CHECK_OK(mo_result_metric(r, "swept_area_m2", &area, &err), err);
  CHECK(mo_result_summary_json(r, NULL, 0) > 0 && mo_result_series_rows(r) > 0);
  mo_result_free(r);
  /* the same run on the model compiled once and shared by the threads */
  d = NULL;
  r = NULL;
  CHECK_OK(mo_data_make(shared, &d, &err), err);
  if (d && mo_simulate(shared, d, &err) == MO_OK && mo_analyze(shared, d, &r, &err) == MO_OK)
    mo_result_metric(r, "swept_area_m2", &area_shared, &err);
  mo_data_free(d);
  mo_result_free(r);
  CHECK(area == area_shared && area > 0.0);
}

static void test_threads(void) {
  mo_model *models[NSCENES];
  for (int k = 0; k < NSCENES; ++k) {
    models[k] = compile_problem(scene_names[k]);
    CHECK(models[k] != NULL);
    if (!models[k]) return;
  }
  run_out ref[NSCENES], out[NJOBS];
  memset(ref, 0, sizeof ref);
  memset(out, 0, sizeof out);
  worker w[NTHREADS];
  pthread_t tid[NTHREADS];
  int started[NTHREADS] = {0};
  capture c;
  capture_begin(&c);
  for (int k = 0; k < NSCENES; ++k) {
    mo_error err;
    mo_data *d = NULL;
    if (mo_data_make(models[k], &d, &err) == MO_OK) simulate_into(models[k], d, &ref[k]);
    mo_data_free(d);
  }
  for (int t = 0; t < NTHREADS; ++t) {
    w[t] = (worker){t, (const mo_model *const *)models, out, {0}, 0};
    started[t] = pthread_create(&tid[t], NULL, work, &w[t]) == 0;
  }
  for (int t = 0; t < NTHREADS; ++t)
    if (started[t]) pthread_join(tid[t], NULL);
  CHECK(capture_end(&c, "threaded runs") == 0);
  for (int k = 0; k < NSCENES; ++k) {
    CHECK(ref[k].status == MO_OK && ref[k].nrow > 0);
    printf("%s: %d cycles, %d x %d series\n", scene_names[k], ref[k].cycles, ref[k].nrow, ref[k].ncol);
  }
  for (int t = 0; t < NTHREADS; ++t) {
    CHECK(started[t] && !w[t].failed);
    CHECK(w[t].seen.foreign == 0);
  }
  int same = 0;
  for (int j = 0; j < NJOBS; ++j) same += same_run(&out[j], &ref[j % NSCENES]);
  printf("%d of %d runs on %d threads equal the single-threaded runs bit for bit\n", same, NJOBS, NTHREADS);
  CHECK(same == NJOBS);
  test_free_order(models[0]);
  for (int k = 0; k < NSCENES; ++k) mo_model_free(models[k]);
  for (int k = 0; k < NSCENES; ++k) run_out_free(&ref[k]);
  for (int j = 0; j < NJOBS; ++j) run_out_free(&out[j]);
}

/* A sweep runs on worker threads; its progress and log reach the caller's thread only. */
static void test_sweep_hooks(void) {
  mo_error err;
  mo_problem *P = NULL;
  mo_sweep_result *R = NULL;
  hook_seen seen = {0};
  capture c;
  capture_begin(&c);
  int st = mo_problem_load(test_source("tests/data/sweep-grid.json"), MO_PROBLEM_SWEEP, &P, &err);
  mo_sweep_options o = mo_default_sweep_options();
  o.threads = NTHREADS;
  o.hooks = hooks_for(&seen, NULL);
  if (st == MO_OK) st = mo_sweep(P, &o, &R, &err);
  CHECK(capture_end(&c, "sweep") == 0);
  CHECK_OK(st, err);
  printf("sweep: %d callbacks, %d on another thread\n", seen.calls, seen.foreign);
  CHECK(seen.calls > 0);
  CHECK(seen.foreign == 0);
  mo_problem_free(P); /* before its result: the result is its own */
  CHECK(mo_sweep_point_count(R) == 12);
  mo_sweep_result_free(R);
}

/* ---- the interrupt ----------------------------------------------------------------- */

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct raiser {
  mo_interrupt *flag;
  double raised_at;
} raiser;

static void *raise_later(void *arg) {
  raiser *r = arg;
  struct timespec ts = {0, (long)(INTERRUPT_AFTER_S * 1e9)};
  nanosleep(&ts, NULL);
  r->raised_at = now_s();
  mo_interrupt_raise(r->flag);
  return NULL;
}

static void test_interrupt(void) {
  mo_model *m = compile_problem("chain-1000");
  CHECK(m != NULL);
  if (!m) return;
  mo_error err;
  mo_data *d = NULL;
  CHECK_OK(mo_data_make(m, &d, &err), err);
  mo_interrupt flag = {0};
  hook_seen seen = {0};
  mo_hooks h = hooks_for(&seen, &flag);
  mo_data_set_hooks(d, &h);
  raiser r = {&flag, 0.0};
  pthread_t tid;
  capture c;
  capture_begin(&c);
  int started = pthread_create(&tid, NULL, raise_later, &r) == 0;
  int st = d ? mo_simulate(m, d, &err) : MO_EARG;
  double back = now_s();
  if (started) pthread_join(tid, NULL);
  CHECK(capture_end(&c, "interrupt") == 0);
  printf("chain-1000 interrupted: %s (%s) %.3f s after the flag was raised\n", mo_status_name(st), err.msg,
         back - r.raised_at);
  CHECK(started && st == MO_EINTERRUPTED);
  CHECK(strstr(err.msg, "interrupted at t = ") != NULL);
  /* inside a waveform segment, not at its end: the flag is read within the
   * integrator's calls, which each span a whole segment (chain-1000's
   * corners: 0, 1, 10, 14 and 18 s, then every 18 s) */
  double t_stop = -1.0;
  const char *at = strstr(err.msg, "t = ");
  if (at) sscanf(at + 4, "%lf", &t_stop);
  double in_cycle = fmod(t_stop, CHAIN_PERIOD_S);
  int at_corner = 0;
  for (int k = 0; k < (int)(sizeof chain_corners / sizeof chain_corners[0]); ++k)
    at_corner |= fabs(in_cycle - chain_corners[k]) < 1e-9;
  CHECK(t_stop > 0.0 && !at_corner);
  /* analysing an interrupted run is refused or gives a result, never a crash */
  mo_result *res = NULL;
  int sa = mo_analyze(m, d, &res, &err);
  CHECK(sa != MO_OK || res != NULL);
  mo_result_free(res);
  mo_data_free(d); /* data before its model */
  mo_model_free(m);
}

/* ---- NULL arguments and small buffers --------------------------------------------------- */

static void test_null_arguments(void) {
  const char *text = "{\"name\": \"x\"";
  mo_scene *s = (mo_scene *)&s; /* must be set to NULL on failure */
  mo_model *m = NULL;
  mo_data *d = NULL;
  mo_result *r = NULL;
  mo_error err;
  capture c;
  capture_begin(&c);
  int st_parse_null = mo_scene_parse(NULL, 3, NULL, &s, &err);
  int st_no_out = mo_scene_parse(text, strlen(text), NULL, NULL, &err);
  int st_no_err = mo_scene_parse(text, strlen(text), NULL, &s, NULL);
  int st_load = mo_scene_load(NULL, &s, NULL);
  int st_compile = mo_model_compile(NULL, MO_LEVEL_SCENE, &m, &err);
  int st_make = mo_data_make(NULL, &d, &err);
  int st_sim = mo_simulate(NULL, NULL, NULL);
  int st_an = mo_analyze(NULL, NULL, &r, &err);
  int st_set = mo_scene_set(NULL, "name", "\"y\"", NULL);
  int st_create = mo_scene_create(NULL, &s, &err);
  double v = 0.0;
  int st_metric = mo_result_metric(NULL, "swept_area_m2", &v, NULL);
  int st_scene = mo_simulate_scene(NULL, NULL, &r, &err);
  int st_prob = mo_problem_parse(NULL, 0, NULL, MO_PROBLEM_SWEEP, NULL, NULL);
  int st_sweep = mo_sweep(NULL, NULL, NULL, &err);
  int st_opt = mo_optimize(NULL, NULL, NULL, &err);
  size_t n_json = mo_scene_json(NULL, NULL, 0);
  size_t n_sum = mo_result_summary_json(NULL, NULL, 0);
  mo_scene_free(NULL);
  mo_model_free(NULL);
  mo_data_free(NULL);
  mo_result_free(NULL);
  mo_problem_free(NULL);
  mo_sweep_result_free(NULL);
  mo_opt_result_free(NULL);
  mo_data_set_hooks(NULL, NULL);
  mo_interrupt_raise(NULL);
  long printed = capture_end(&c, "NULL arguments");
  CHECK(printed == 0);
  CHECK(st_parse_null == MO_EARG && s == NULL);
  CHECK(st_no_out == MO_EARG);
  CHECK(st_no_err == MO_ESCENE && s == NULL);
  CHECK(st_load == MO_EARG);
  CHECK(st_compile == MO_EARG && m == NULL);
  CHECK(st_make == MO_EARG && d == NULL);
  CHECK(st_sim == MO_EARG);
  CHECK(st_an == MO_EARG && r == NULL);
  CHECK(st_set == MO_EARG);
  CHECK(st_create == MO_EARG && s == NULL);
  CHECK(st_metric == MO_EARG && isnan(v));
  CHECK(st_scene == MO_EARG && r == NULL);
  CHECK(st_prob == MO_EARG);
  CHECK(st_sweep == MO_EARG);
  CHECK(st_opt == MO_EARG);
  CHECK(n_json == 0 && n_sum == 0);
}

/* A refused edit with no mo_error, and texts into buffers too small for them. */
static void test_small_buffers(void) {
  mo_error err;
  mo_scene *s = NULL;
  CHECK_OK(mo_scene_load(test_source("problems/fig3-config4.json"), &s, &err), err);
  if (!s) return;
  capture c;
  capture_begin(&c);
  int st_bad = mo_scene_set(s, "restrictors[1].diameter", "-1", NULL);
  int st_num = mo_scene_set_number(s, "restrictors[1].diameter", -1.0, NULL);
  size_t n = mo_scene_json(s, NULL, 0);
  char small[5] = "xxxx";
  size_t n4 = mo_scene_json(s, small, sizeof small);
  char one[1] = {'x'};
  size_t n1 = mo_scene_json(s, one, sizeof one);
  mo_result *r = NULL;
  int st_run = mo_simulate_scene(s, NULL, &r, &err);
  double col[3] = {0, 0, 0};
  int got = r ? mo_result_series_column(r, 0, col, 2) : -2;
  int got0 = r ? mo_result_series_column(r, 0, NULL, 0) : -2;
  CHECK(capture_end(&c, "small buffers") == 0);
  CHECK(st_bad == MO_ESCENE && st_num == MO_ESCENE);
  CHECK(n > 100 && n4 == n && n1 == n);
  CHECK(small[4] == '\0' && strlen(small) == 4 && small[0] == '{');
  CHECK(one[0] == '\0');
  CHECK_OK(st_run, err);
  CHECK(got == 2 && col[2] == 0.0 && col[0] == 0.0 && col[1] > 0.0);
  CHECK(got0 == 0);
  mo_result_free(r);
  mo_scene_free(s);
}

/* Bad scene text through the string loader: the located message and MO_ESCENE. */
static void test_bad_text(void) {
  const char *cut = "{\n  \"name\": \"cut\",\n  \"sources\": [\n";
  const char *typo = "{\n  \"name\": \"typo\",\n  \"sourcse\": []\n}\n";
  mo_error e1, e2, e3;
  mo_scene *s = NULL;
  capture c;
  capture_begin(&c);
  int st1 = mo_scene_parse(cut, strlen(cut), "mem.json", &s, &e1);
  int st2 = mo_scene_parse(typo, strlen(typo), NULL, &s, &e2);
  int st3 = mo_scene_parse("", 0, NULL, &s, &e3);
  CHECK(capture_end(&c, "bad text") == 0);
  printf("cut: %s\ntypo: %s\nempty: %s\n", e1.msg, e2.msg, e3.msg);
  CHECK(st1 == MO_ESCENE && !strncmp(e1.msg, "mem.json:", 9) && s == NULL);
  CHECK(st2 == MO_ESCENE && !strncmp(e2.msg, "<string>:3:3: ", 14) && strstr(e2.msg, "sourcse") != NULL);
  CHECK(st3 == MO_ESCENE && !strncmp(e3.msg, "<string>:", 9));
  CHECK(mo_status_is_input(st1) && strchr(e1.msg, '\n') == NULL);
}

/* The status list (morpho/status.h) in its order: the Python package and
 * programs built against older headers rely on the numbers and names. */
static void test_status_names(void) {
  static const char *const names[] = {"MO_OK",        "MO_ESCENE",   "MO_ECURVE",    "MO_EARG",     "MO_EIO",
                                      "MO_ENOMEM",    "MO_ESOLVER",  "MO_EWORK",     "MO_EDIVERGED", "MO_ENOSTATE",
                                      "MO_EINTERRUPTED", "MO_EPLOT", "MO_EINTERNAL"};
  int n = (int)(sizeof names / sizeof names[0]);
  CHECK(MO_STATUS_COUNT == n);
  for (int i = 0; i < n && i < MO_STATUS_COUNT; ++i) {
    CHECK(!strcmp(mo_status_name(i), names[i]));
    CHECK(strcmp(mo_strerror(i), "unknown status") != 0);
  }
  CHECK(!strcmp(mo_status_name(MO_STATUS_COUNT), "MO_UNKNOWN") && !strcmp(mo_status_name(-1), "MO_UNKNOWN"));
  CHECK(!strcmp(mo_strerror(MO_STATUS_COUNT), "unknown status"));
  CHECK(mo_status_is_input(MO_EARG) && !mo_status_is_input(MO_EINTERRUPTED) && !mo_status_is_input(MO_STATUS_COUNT));
}

int main(void) {
  /* no TEST_INIT: the library needs no set-up from its caller */
  test_status_names();
  test_null_arguments();
  test_bad_text();
  test_small_buffers();
  test_threads();
  test_sweep_hooks();
  test_interrupt();
  TEST_MAIN_END();
}
