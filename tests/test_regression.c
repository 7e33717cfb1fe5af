/*
 * test_regression.c: the paper's scenes against committed answer files.
 *
 * Each scene of problems/ that the reproduction runs is simulated with its
 * own settings and its headline metrics are compared with
 * tests/answers/<scene>.json.  Tolerance: 1e-4 relative (plus 1e-9 s on
 * times).  The default solver and analysis settings converge these metrics
 * to about 1e-5 (test_convergence shows it), so 1e-4 passes under
 * floating-point differences between compilers and builds (the sanitizer
 * build is -O0) yet catches any change of the model or of the numerics
 * that moves a fourth significant digit.
 * MORPHO_UPDATE_ANSWERS=1 rewrites the answer files instead (after a
 * deliberate, reviewed change of the engine).
 *
 * The timeseries, byte for byte: the table's CSV (report/series.c, written
 * with base/fmt.h) must be the bytes of a plain snprintf("%.10g") writer, and
 * the timeseries.csv that mo_run_write writes the bytes of the committed
 * results/<scene>/timeseries.csv.  The
 * release and the -O0 sanitizer builds produce the same doubles on x86-64
 * (SSE arithmetic, no contraction), so this holds in both; a deliberate
 * change of the numerics regenerates results/ (morpho reproduce) with it.
 */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "base/fsutil.h"
#include "base/jsonpath.h"
#include "base/strbuf.h"
#include "report/result.h"
#include "report/series.h"
#include "report/summary.h"
#include "run/run.h"
#include "testutil.h"

static const char *scenes[] = {"fig3-config1", "fig3-config2", "fig3-config3", "fig3-config4", "fig4-metachrony"};

/* The metrics that are compared, as a flat JSON object. */
static json_t *metrics_of(const mo_run *r) {
  json_t *o = json_object();
  const mo_metrics *mt = r->metrics;
  const mo_model *m = r->model;
  json_object_set_new(o, "cycles_simulated", json_integer(r->data->stats.cycles));
  if (mt->has_cilium) json_object_set_new(o, "swept_area_m2", json_real(mt->area));
  if (mt->has_array) {
    json_object_set_new(o, "delay_inflation_s", json_real(mt->delay_inflation));
    json_object_set_new(o, "delay_deflation_s", json_real(mt->delay_deflation));
    json_object_set_new(o, "phase_inflation_rad", json_real(mt->phase_inflation));
    json_object_set_new(o, "phase_deflation_rad", json_real(mt->phase_deflation));
  }
  for (int a = 0; a < m->nact; ++a) {
    char key[128];
    snprintf(key, sizeof key, "stroke_%s", m->act[a].id);
    json_object_set_new(o, key, json_real(mt->act[a].stroke));
    int k = 0;
    for (int s = 0; s < r->data->nsnap; ++s) {
      const mo_snap *x = &r->data->snaps[s];
      if (x->act != a) continue;
      snprintf(key, sizeof key, "snap_%s_%d_t_s", m->act[a].id, k++);
      json_object_set_new(o, key, json_real(x->t));
    }
  }
  return o;
}

/* The reference writer: the CSV as printf writes it. */
static char *csv_by_printf(const mo_series *t) {
  mo_strbuf b = {0};
  for (int j = 0; j < t->ncol; ++j) mo_sb_printf(&b, "%s%s", j ? "," : "", t->name[j]);
  mo_sb_printf(&b, "\n");
  for (int i = 0; i < t->nrow; ++i) {
    for (int j = 0; j < t->ncol; ++j) mo_sb_printf(&b, "%s%.10g", j ? "," : "", t->v[(size_t)i * (size_t)t->ncol + (size_t)j]);
    mo_sb_printf(&b, "\n");
  }
  return b.oom ? NULL : b.s;
}

/* 1-based line of the first byte where a and b differ, or 0 if they are equal. */
static long first_difference(const char *a, size_t na, const char *b, size_t nb) {
  long line = 1;
  for (size_t k = 0; k < na && k < nb; ++k) {
    if (a[k] != b[k]) return line;
    line += a[k] == '\n';
  }
  return na == nb ? 0 : line;
}

/* What mo_run_write put into dir/timeseries.csv (then removed with the summary), or NULL. */
static char *written_timeseries(const mo_run *r, const char *scene, size_t *n) {
  char dir[512], path[600];
  mo_error err;
  snprintf(dir, sizeof dir, "regression-out-%s", scene);
  char *text = NULL;
  CHECK_OK(mo_run_write(r, dir, &err), err);
  snprintf(path, sizeof path, "%s/timeseries.csv", dir);
  CHECK_OK(mo_read_file(path, MO_MAX_INPUT_BYTES, "timeseries", MO_EIO, &text, n, &err), err);
  remove(path);
  snprintf(path, sizeof path, "%s/summary.json", dir);
  remove(path);
  snprintf(path, sizeof path, "%s/manifest.json", dir);
  remove(path);
  remove(dir);
  return text;
}

static void check_timeseries(const char *src, const char *scene, const mo_run *r) {
  size_t n = 0, nw = 0, nc = 0;
  char *text = mo_series_csv(&r->result->series, &n), *ref = csv_by_printf(&r->result->series), *committed = NULL;
  char *file = written_timeseries(r, scene, &nw);
  char path[4096];
  mo_error err;
  snprintf(path, sizeof path, "%s/results/%s/timeseries.csv", src, scene);
  CHECK_OK(mo_read_file(path, MO_MAX_INPUT_BYTES, "timeseries", MO_EIO, &committed, &nc, &err), err);
  CHECK(text && ref && file);
  if (text && ref) {
    long d = first_difference(text, n, ref, strlen(ref));
    if (d) fprintf(stderr, "%s: timeseries differs from snprintf(\"%%.10g\") at line %ld\n", scene, d);
    CHECK(d == 0);
  }
  if (file && committed) {
    long d = first_difference(file, nw, committed, nc);
    if (d) fprintf(stderr, "%s: the timeseries.csv written differs from %s at line %ld\n", scene, path, d);
    CHECK(d == 0);
    if (!d) printf("%s: timeseries.csv byte-identical (%zu bytes)\n", scene, nw);
  }
  free(text);
  free(ref);
  free(file);
  free(committed);
}

int main(void) {
  TEST_INIT();
  const char *src = getenv("MORPHO_SOURCE");
  int update = getenv("MORPHO_UPDATE_ANSWERS") && !strcmp(getenv("MORPHO_UPDATE_ANSWERS"), "1");
  for (size_t i = 0; i < sizeof scenes / sizeof scenes[0]; ++i) {
    char path[4096], ans[4096];
    snprintf(path, sizeof path, "%s/problems/%s.json", src, scenes[i]);
    snprintf(ans, sizeof ans, "%s/tests/answers/%s.json", src, scenes[i]);
    mo_run r;
    mo_error err;
    mo_run_opts o = mo_run_opts_default();
    int st = mo_run_load(&r, path, &o, &err);
    CHECK_OK(st, err);
    if (st == MO_OK) CHECK_OK(st = mo_run_exec(&r, &err), err);
    if (st != MO_OK) {
      mo_run_free(&r);
      continue;
    }
    long since = mo_json_failures();
    json_t *got = metrics_of(&r);
    if (update) {
      CHECK_OK(mo_write_json(ans, got, since, &err), err);
      printf("wrote %s\n", ans);
    } else {
      json_error_t je;
      json_t *want = json_load_file(ans, 0, &je);
      CHECK(want != NULL);
      if (want) {
        CHECK(json_object_size(want) == json_object_size(got));
        const char *key;
        json_t *wv;
        json_object_foreach(want, key, wv) {
          json_t *gv = json_object_get(got, key);
          if (!gv) {
            fprintf(stderr, "%s: metric %s missing\n", scenes[i], key);
            test_failures++;
            continue;
          }
          double w = json_number_value(wv), g = json_number_value(gv);
          int is_time = strstr(key, "_t_s") != NULL;
          double tol = 1e-4 * fabs(w) + (is_time ? 1e-9 : 0.0);
          if (!strcmp(key, "cycles_simulated")) tol = 1.0; /* a cycle more or less at the tolerance edge */
          if (!(fabs(g - w) <= tol)) {
            fprintf(stderr, "%s: %s = %.10g, answer %.10g (rel diff %.2e)\n", scenes[i], key, g, w,
                    fabs(g - w) / (fabs(w) > 0 ? fabs(w) : 1.0));
            test_failures++;
          }
        }
        printf("%s: %zu metrics compared\n", scenes[i], json_object_size(want));
        json_decref(want);
      }
      check_timeseries(src, scenes[i], &r);
    }
    json_decref(got);
    mo_run_free(&r);
  }
  TEST_MAIN_END();
}
