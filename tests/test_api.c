/*
 * test_api.c: the public C API (include/morpho/), used as an embedding
 * program uses it: only <morpho/morpho.h>, no internal header.
 *
 *  1. Configuration 4 loaded from its file, parsed from JSON text, and built
 *     with definition structs give the same swept area, bit for bit (the
 *     three paths make the same scene), equal to the committed answer
 *     within 1e-4 (the regression tolerance, tests/test_regression.c).
 *  2. The low-level path (compile, data, simulate, analyse) gives the same
 *     result as mo_simulate_scene; a data object is reused for a second run.
 *  3. Metrics by name, series by column, the summary text, warnings.
 *  4. Bad input: a located message and MO_ESCENE; an unknown metric MO_EARG;
 *     an edit the scene rejects leaves it unchanged.
 *  5. The interrupt flag stops a run with MO_EINTERRUPTED; a log callback
 *     receives the lines a run reports.
 *  6. A search through the API: a sweep's CSV and an optimum's JSON.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "morpho/morpho.h"
#include "testutil.h"

static const char *src_dir(void) {
  const char *s = getenv("MORPHO_SOURCE");
  return s ? s : "..";
}

/* problems/NAME.json, loaded (NULL, with the check failed, if it does not load). */
static mo_scene *load_problem(const char *name) {
  char path[4096];
  snprintf(path, sizeof path, "%s/problems/%s.json", src_dir(), name);
  mo_error err;
  mo_scene *s = NULL;
  CHECK_OK(mo_scene_load(path, &s, &err), err);
  return s;
}

static double area_of(mo_scene *s) {
  mo_error err;
  mo_result *r = NULL;
  double a = NAN;
  CHECK_OK(mo_simulate_scene(s, NULL, &r, &err), err);
  if (r) CHECK_OK(mo_result_metric(r, "swept_area_m2", &a, &err), err);
  mo_result_free(r);
  return a;
}

/* Configuration 4 of the paper, built with definitions. */
static mo_scene *build_config4(mo_error *err) {
  mo_scene_def sd = mo_default_scene_def();
  sd.name = "fig3-config4";
  mo_scene *s = NULL;
  if (mo_scene_create(&sd, &s, err) != MO_OK) return NULL;
  mo_source_def src = mo_default_source_def();
  src.id = "supply";
  src.trapezoid.high = 3.0e5;
  src.trapezoid.rise = 1.0;
  src.trapezoid.hold = 12.0;
  src.trapezoid.fall = 5.0;
  mo_actuator_def base = mo_default_actuator_def(), tip = mo_default_actuator_def();
  base.id = "base";
  base.type = "NM-low";
  tip.id = "tip";
  tip.type = "NM-low";
  tip.unpressurised_volume = 3.217e-7;
  mo_restrictor_def rigid = mo_default_restrictor_def(), needle = mo_default_restrictor_def();
  rigid.from = "supply";
  rigid.to = "base";
  rigid.law = "none";
  needle.from = "base";
  needle.to = "tip";
  needle.diameter = 1.7e-4;
  needle.length = 0.010;
  const char *segs[] = {"base", "tip"};
  mo_cilium_def cil = mo_default_cilium_def();
  cil.nseg = 2;
  cil.segments = segs;
  mo_simulate_def sim = mo_default_simulate_def();
  sim.max_cycles = 20;
  int st = mo_scene_add_source(s, &src, err);
  if (st == MO_OK) st = mo_scene_add_actuator(s, &base, err);
  if (st == MO_OK) st = mo_scene_add_actuator(s, &tip, err);
  if (st == MO_OK) st = mo_scene_add_restrictor(s, &rigid, err);
  if (st == MO_OK) st = mo_scene_add_restrictor(s, &needle, err);
  if (st == MO_OK) st = mo_scene_set_cilium(s, &cil, err);
  if (st == MO_OK) st = mo_scene_set_simulate(s, &sim, err);
  if (st != MO_OK) {
    mo_scene_free(s);
    return NULL;
  }
  return s;
}

static double committed_area(void) {
  char path[4096];
  snprintf(path, sizeof path, "%s/tests/answers/fig3-config4.json", src_dir());
  char *t = test_read_text(path);
  const char *k = t ? strstr(t, "\"swept_area_m2\":") : NULL;
  double a = k ? atof(k + strlen("\"swept_area_m2\":")) : NAN;
  free(t);
  return a;
}

static void test_three_ways(void) {
  mo_error err;
  char path[4096];
  snprintf(path, sizeof path, "%s/problems/fig3-config4.json", src_dir());
  mo_scene *loaded = NULL, *parsed = NULL, *built = NULL;
  CHECK_OK(mo_scene_load(path, &loaded, &err), err);
  char *text = test_read_text(path);
  CHECK(text != NULL);
  if (text) CHECK_OK(mo_scene_parse(text, strlen(text), path, &parsed, &err), err);
  built = build_config4(&err);
  CHECK(built != NULL);
  if (!built) fprintf(stderr, "build: %s\n", err.msg);
  if (!loaded || !parsed || !built) return;
  CHECK(!strcmp(mo_scene_name(built), "fig3-config4"));
  double a1 = area_of(loaded), a2 = area_of(parsed), a3 = area_of(built);
  printf("config 4: loaded %.12g, parsed %.12g, built %.12g m^2\n", a1, a2, a3);
  CHECK(a1 == a2);
  CHECK(a1 == a3);
  CHECK_CLOSE(a1, committed_area(), 1e-4, 0.0);
  /* the built scene round-trips through its JSON text */
  size_t n = mo_scene_json(built, NULL, 0);
  char *json = malloc(n + 1);
  CHECK(json && mo_scene_json(built, json, n + 1) == n && strlen(json) == n);
  mo_scene *again = NULL;
  if (json) CHECK_OK(mo_scene_parse(json, n, "<round trip>", &again, &err), err);
  if (again) CHECK(area_of(again) == a3);
  free(json);
  free(text);
  mo_scene_free(again);
  mo_scene_free(loaded);
  mo_scene_free(parsed);
  mo_scene_free(built);
}

static void test_low_level(void) {
  mo_error err;
  mo_scene *s = load_problem("fig4-metachrony");
  if (!s) return;
  mo_model *m = NULL;
  mo_data *d = NULL;
  mo_result *r1 = NULL, *r2 = NULL, *r3 = NULL;
  CHECK_OK(mo_model_compile(s, MO_LEVEL_SCENE, &m, &err), err);
  mo_scene_free(s); /* the model keeps what it needs of the scene */
  s = NULL;
  if (!m) return;
  CHECK(mo_model_actuator_count(m) == 4);
  CHECK(mo_model_state_size(m) == 4);
  CHECK(mo_model_level(m) == 1);
  CHECK(!strcmp(mo_model_actuator_id(m, 0), "a1"));
  CHECK(mo_model_actuator_id(m, 4) == NULL);
  CHECK_OK(mo_data_make(m, &d, &err), err);
  CHECK_OK(mo_simulate(m, d, &err), err);
  CHECK_OK(mo_analyze(m, d, &r1, &err), err);
  CHECK_OK(mo_simulate(m, d, &err), err); /* the data again */
  CHECK_OK(mo_analyze(m, d, &r2, &err), err);
  s = load_problem("fig4-metachrony");
  if (s) CHECK_OK(mo_simulate_scene(s, NULL, &r3, &err), err);
  if (r1 && r2 && r3) {
    double p1, p2, p3;
    CHECK_OK(mo_result_metric(r1, "phase_inflation_rad", &p1, &err), err);
    CHECK_OK(mo_result_metric(r2, "phase_inflation_rad", &p2, &err), err);
    CHECK_OK(mo_result_metric(r3, "phase_inflation_rad", &p3, &err), err);
    printf("array: phase %.12g, again %.12g, one call %.12g rad\n", p1, p2, p3);
    CHECK(p1 == p2 && p1 == p3);
    CHECK(mo_result_converged(r1));
    double st2;
    CHECK_OK(mo_result_metric(r1, "stroke[2]", &st2, &err), err);
    CHECK(st2 > 0.0);
    double area;
    CHECK_OK(mo_result_metric(r1, "swept_area_m2", &area, &err), err);
    CHECK(isnan(area)); /* no cilium */
    CHECK(mo_result_metric(r1, "swept_areaa_m2", &area, &err) == MO_EARG);
    CHECK(strstr(err.msg, "swept_areaa_m2") != NULL);
    /* series: names and columns */
    int nrow = mo_result_series_rows(r1), j = mo_result_series_find(r1, "t_s");
    CHECK(nrow == 2000);
    CHECK(j == 0);
    CHECK(mo_result_series_find(r1, "d_a4_m") > 0);
    CHECK(mo_result_series_find(r1, "no_such_column") == -1);
    double *t = malloc((size_t)nrow * sizeof *t);
    CHECK(t && mo_result_series_column(r1, 0, t, (size_t)nrow) == nrow);
    if (t) CHECK(t[0] == 0.0 && fabs(t[nrow - 1] - 18.0) < 1e-9);
    free(t);
    CHECK(mo_result_series_data(r1)[(size_t)(nrow - 1) * (size_t)mo_result_series_columns(r1)] == 18.0);
    size_t n = mo_result_summary_json(r1, NULL, 0);
    char *sum = malloc(n + 1);
    CHECK(sum && mo_result_summary_json(r1, sum, n + 1) == n);
    if (sum) CHECK(strstr(sum, "\"metachrony\"") != NULL);
    char small[8];
    CHECK(mo_result_summary_json(r1, small, sizeof small) == n && strlen(small) == 7);
    free(sum);
  }
  /* the metric registry */
  int found = 0;
  for (int i = 0; i < mo_metric_count(); ++i) found += !strcmp(mo_metric_name(i), "stroke[i]") && !strcmp(mo_metric_unit(i), "1/m");
  CHECK(found == 1);
  CHECK(mo_metric_name(mo_metric_count()) == NULL);
  mo_result_free(r1);
  mo_result_free(r2);
  mo_result_free(r3);
  mo_data_free(d);
  mo_model_free(m);
  mo_scene_free(s);
}

static void test_bad_input(void) {
  mo_error err;
  mo_scene *s = NULL;
  const char *bad = "{\n  \"name\": \"bad\",\n  \"sources\": [{\"id\": \"s\", \"waveform\": {\"shape\": \"trapezoid\", \"high\": 1e5, \"rise\": -1}}],\n"
                    "  \"actuators\": [{\"id\": \"a\", \"type\": \"NM-low\"}]\n}\n";
  CHECK(mo_scene_parse(bad, strlen(bad), "inline.json", &s, &err) == MO_ESCENE);
  printf("bad scene: %s\n", err.msg);
  CHECK(!strncmp(err.msg, "inline.json:3:", 14) && strstr(err.msg, "sources[0].waveform.rise") != NULL);
  CHECK(s == NULL);
  CHECK(mo_scene_load("/nonexistent/scene.json", &s, &err) == MO_ESCENE);
  CHECK(mo_status_is_input(MO_ESCENE) && !mo_status_is_input(MO_ESOLVER));
  /* an edit the scene rejects leaves it as it was */
  char path[4096];
  snprintf(path, sizeof path, "%s/problems/fig3-config4.json", src_dir());
  CHECK_OK(mo_scene_load(path, &s, &err), err);
  if (!s) return;
  double a0 = area_of(s);
  CHECK(mo_scene_set_number(s, "restrictors[1].diameter", -1e-4, &err) == MO_ESCENE);
  CHECK(strstr(err.msg, "restrictors[1].diameter") != NULL);
  CHECK(area_of(s) == a0);
  CHECK(mo_scene_set(s, "restrictors[1].diameter", "not json", &err) == MO_EARG);
  CHECK_OK(mo_scene_set_number(s, "restrictors[1].diameter", 2.0e-4, &err), err);
  double a1 = area_of(s);
  CHECK(a1 != a0 && a1 > 0.0);
  /* a built scene with a dangling restrictor is caught when it is compiled */
  mo_scene_def sd = mo_default_scene_def();
  sd.name = "dangling";
  mo_scene *b = NULL;
  CHECK_OK(mo_scene_create(&sd, &b, &err), err);
  mo_source_def src = mo_default_source_def();
  src.id = "s";
  src.trapezoid.high = 1e5;
  src.trapezoid.rise = 1.0;
  mo_actuator_def a = mo_default_actuator_def();
  a.id = "a";
  a.type = "NM-low";
  mo_restrictor_def r = mo_default_restrictor_def();
  r.from = "s";
  r.to = "nowhere";
  CHECK_OK(mo_scene_add_source(b, &src, &err), err);
  CHECK_OK(mo_scene_add_actuator(b, &a, &err), err);
  CHECK_OK(mo_scene_add_restrictor(b, &r, &err), err);
  mo_model *m = NULL;
  CHECK(mo_model_compile(b, MO_LEVEL_SCENE, &m, &err) == MO_ESCENE);
  printf("dangling: %s\n", err.msg);
  CHECK(strstr(err.msg, "restrictors[0].to") != NULL && strstr(err.msg, "nowhere") != NULL);
  mo_model_free(m);
  mo_scene_free(b);
  mo_scene_free(s);
}

typedef struct log_count {
  int lines, warnings;
} log_count;

static void count_log(void *user, mo_log_level level, const char *line) {
  log_count *c = user;
  c->lines++;
  c->warnings += level == MO_LOG_WARNING;
  (void)line;
}

static void test_hooks(void) {
  mo_error err;
  mo_scene *s = load_problem("fig3-config4");
  if (!s) return;
  mo_interrupt flag = {0};
  mo_interrupt_raise(&flag);
  CHECK(mo_interrupt_raised(&flag));
  mo_hooks h = mo_default_hooks();
  h.interrupt = &flag;
  mo_result *r = NULL;
  CHECK(mo_simulate_scene(s, &h, &r, &err) == MO_EINTERRUPTED);
  CHECK(r == NULL);
  mo_interrupt_clear(&flag);
  CHECK_OK(mo_simulate_scene(s, &h, &r, &err), err);
  mo_result_free(r);
  mo_scene_free(s);
  /* a search reports through the log callback (gnuplot's notes) or not at all,
   * but never prints: the count only checks the callback is wired */
  log_count c = {0, 0};
  mo_hooks hl = mo_default_hooks();
  hl.log = count_log;
  hl.user = &c;
  char path[4096];
  snprintf(path, sizeof path, "%s/tests/data/sweep-grid.json", src_dir());
  mo_problem *P = NULL;
  CHECK_OK(mo_problem_load(path, MO_PROBLEM_SWEEP, &P, &err), err);
  if (!P) return;
  mo_sweep_options o = mo_default_sweep_options();
  o.hooks = hl;
  mo_sweep_result *R = NULL;
  CHECK_OK(mo_sweep(P, &o, &R, &err), err);
  if (R) {
    size_t n = mo_sweep_csv(P, R, NULL, 0);
    char *csv = malloc(n + 1);
    CHECK(csv && mo_sweep_csv(P, R, csv, n + 1) == n);
    if (csv) CHECK(!strncmp(csv, "index,", 6));
    int lines = 0;
    for (size_t i = 0; csv && i < n; ++i) lines += csv[i] == '\n';
    CHECK(lines == mo_sweep_point_count(R) + 1);
    free(csv);
  }
  CHECK(c.warnings == 0);
  mo_sweep_result_free(R);
  mo_problem_free(P);
}

/* The threaded analysis passes a result's summary reports (-1: none found). */
static int threaded_passes(const mo_result *r) {
  size_t n = mo_result_summary_json(r, NULL, 0);
  char *text = malloc(n + 1);
  int k = -1;
  if (text && mo_result_summary_json(r, text, n + 1) == n) {
    const char *at = strstr(text, "\"threaded_analysis_passes\":");
    if (at) sscanf(at + strlen("\"threaded_analysis_passes\":"), "%d", &k);
  }
  free(text);
  return k;
}

/* One run of the 4 x 5 carpet (40 actuators) with def: its mean cilium area and threaded passes. */
static void carpet_run(mo_scene *s, const mo_simulate_options *def, double *area, int *passes) {
  mo_error err;
  mo_result *r = NULL;
  *area = NAN;
  *passes = -1;
  CHECK_OK(mo_simulate_scene_with(s, def, &r, &err), err);
  if (!r) return;
  CHECK_OK(mo_result_metric(r, "carpet_area_mean_m2", area, &err), err);
  *passes = threaded_passes(r);
  mo_result_free(r);
}

/* mo_simulate_scene_with: the analysis thread gives the same area bit for bit
 * and says it ran, also where "model": "auto" makes the data of its own. */
static void test_simulate_with(void) {
  mo_error err;
  mo_scene *s = load_problem("carpet-16x16");
  if (!s) return;
  CHECK_OK(mo_scene_set(s, "patterns[0].rows", "4", &err), err);
  CHECK_OK(mo_scene_set(s, "patterns[0].cols", "5", &err), err);
  CHECK_OK(mo_scene_set(s, "simulate.split", "false", &err), err); /* whole: the rows apart are tests/test_parts.c's */
  mo_simulate_options def = mo_default_simulate_options();
  CHECK(def.analysis_thread == 0 && def.hooks.interrupt == NULL && def.hooks.log == NULL);
  for (int automatic = 0; automatic <= 1; ++automatic) {
    if (automatic) CHECK_OK(mo_scene_set(s, "model", "\"auto\"", &err), err);
    double a0, a1;
    int p0, p1;
    def.analysis_thread = 0;
    carpet_run(s, &def, &a0, &p0);
    def.analysis_thread = 1;
    carpet_run(s, &def, &a1, &p1);
    CHECK(p0 == 0);
    CHECK(p1 >= 1);
    CHECK(a0 == a1 && a0 > 0.0);
  }
  double a;
  int p;
  carpet_run(s, NULL, &a, &p); /* NULL: the defaults */
  CHECK(p == 0);
  mo_scene_free(s);
}

static void test_optimize(void) {
  mo_error err;
  char path[4096];
  snprintf(path, sizeof path, "%s/tests/data/opt-small.json", src_dir());
  mo_problem *P = NULL;
  CHECK_OK(mo_problem_load(path, MO_PROBLEM_OPTIMIZE, &P, &err), err);
  if (!P) return;
  mo_problem *Q = NULL;
  CHECK(mo_problem_load(path, (mo_problem_kind)7, &Q, &err) == MO_EARG && Q == NULL);
  mo_optimize_options o = mo_default_optimize_options();
  o.starts = 2;
  o.max_evals = 10;
  mo_opt_result *R = NULL;
  CHECK_OK(mo_optimize(P, &o, &R, &err), err);
  if (R) {
    size_t n = mo_opt_json(P, R, NULL, 0);
    char *js = malloc(n + 1);
    CHECK(js && mo_opt_json(P, R, js, n + 1) == n);
    if (js) CHECK(strstr(js, "\"best\"") != NULL && strstr(js, "\"local_optima\"") != NULL);
    free(js);
    CHECK(mo_opt_history_csv(P, R, NULL, 0) > 0);
  }
  o.algorithm = "LN_NOSUCH";
  mo_opt_result *R2 = NULL;
  CHECK(mo_optimize(P, &o, &R2, &err) == MO_EARG);
  mo_opt_result_free(R);
  mo_problem_free(P);
}

int main(void) {
  /* no TEST_INIT: the library needs no set-up from its caller */
  CHECK(mo_version() == MORPHO_VERSION_NUMBER);
  CHECK(!strcmp(mo_version_string(), MORPHO_VERSION_STRING));
  test_three_ways();
  test_low_level();
  test_bad_input();
  test_hooks();
  test_simulate_with();
  test_optimize();
  TEST_MAIN_END();
}
