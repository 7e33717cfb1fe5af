/*
 * test_scene_set.c: a value that mo_scene_set (and Python's set=) puts into
 * a loaded scene and the check refuses.
 *
 * The check's message is located where the file had its own value
 * (fig3-config4.json:45:19 holds 0.00017): it must also say which value
 * was set, or the user reads "restrictors[1].diameter: is -1" against a file
 * that says 0.00017.  The scene is left as it was (README, "The C
 * library"): it still takes a good value and simulates.
 */
#include <string.h>

#include "morpho/morpho.h"
#include "testutil.h"

static void refused(mo_scene *s, const char *path, const char *value, const char *note) {
  mo_error err;
  err.msg[0] = '\0';
  int st = mo_scene_set(s, path, value, &err);
  CHECK(st == MO_ESCENE);
  if (!strstr(err.msg, note)) {
    fprintf(stderr, "message lacks '%s': %s\n", note, err.msg);
    test_failures++;
  }
}

int main(void) {
  mo_error err;
  mo_scene *s = NULL;
  CHECK_OK(mo_scene_load(test_source("problems/fig3-config4.json"), &s, &err), err);
  if (!s) return 1;
  refused(s, "restrictors[1].diameter", "-1", "(after setting restrictors[1].diameter to -1)");
  refused(s, "actuators[0].type", "\"NM-lo\"", "(after setting actuators[0].type to \"NM-lo\")");
  refused(s, "simulate.rtol", "5", "(after setting simulate.rtol to 5)");
  /* unchanged, and a good value still goes in */
  CHECK_OK(mo_scene_set(s, "restrictors[1].diameter", "2e-4", &err), err);
  mo_result *r = NULL;
  CHECK_OK(mo_simulate_scene(s, NULL, &r, &err), err);
  double area = 0.0;
  if (r) CHECK_OK(mo_result_metric(r, "swept_area_m2", &area, &err), err);
  CHECK(area > 0.0);
  mo_result_free(r);
  mo_scene_free(s);
  TEST_MAIN_END();
}
