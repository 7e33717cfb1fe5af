/*
 * test_sweep_partial.c: the table of a sweep stopped before its points ran.
 *
 * `morpho sweep` interrupted (Ctrl-C, exit 130) still writes sweep.csv with
 * every grid point; a point that did not run says "not run" and, like a
 * failed one, has no metrics: nan, not 0 (a 0 swept area is a value, and a
 * plot or a reader of the table would take it for one).  Here the interrupt
 * is raised before the sweep starts, so that no point runs.
 */
#include <string.h>

#include "morpho/morpho.h"
#include "testutil.h"

int main(void) {
  mo_error err;
  mo_problem *P = NULL;
  CHECK_OK(mo_problem_load(test_source("tests/data/sweep-grid.json"), MO_PROBLEM_SWEEP, &P, &err), err);
  if (!P) return 1;
  mo_interrupt stop;
  memset(&stop, 0, sizeof stop);
  mo_interrupt_raise(&stop);
  mo_sweep_options o = mo_default_sweep_options();
  o.threads = 1;
  o.hooks.interrupt = &stop;
  mo_sweep_result *R = NULL;
  int st = mo_sweep(P, &o, &R, &err);
  CHECK(st == MO_OK || st == MO_EINTERRUPTED);
  if (R) {
    size_t n = mo_sweep_csv(P, R, NULL, 0);
    char *csv = malloc(n + 1);
    if (!csv) return 1;
    mo_sweep_csv(P, R, csv, n + 1);
    /* header, then per point: index,bore,rise,swept_area_m2,cycles,ok,converged,warnings,codes,message
     * ("cycles" listed in metrics is its one column) */
    CHECK(!strncmp(csv, "index,bore,rise,swept_area_m2,cycles,ok,", 40));
    int rows = 0;
    for (char *line = strchr(csv, '\n'); line && line[1]; line = strchr(line + 1, '\n')) {
      rows++;
      char f[10][64] = {{0}};
      int k = 0;
      for (const char *q = line + 1; *q && *q != '\n' && k < 10; ++q) {
        if (*q == ',') {
          k++;
          continue;
        }
        size_t l = strlen(f[k]);
        if (l + 1 < sizeof f[k]) f[k][l] = *q;
      }
      CHECK(!strcmp(f[9], "not run"));
      if (strcmp(f[3], "nan") || strcmp(f[4], "nan")) {
        fprintf(stderr, "a point that did not run has metrics %s, %s, expected nan\n", f[3], f[4]);
        test_failures++;
      }
    }
    CHECK(rows == 12);
    free(csv);
  }
  mo_sweep_result_free(R);
  mo_problem_free(P);
  TEST_MAIN_END();
}
