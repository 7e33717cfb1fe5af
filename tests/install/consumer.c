/*
 * consumer.c: a program outside morpho's tree that uses the installed
 * library, built with `pkg-config --cflags --libs morpho`.
 *
 *   consumer SCENE.json   prints "swept area <m^2>" of the scene
 */
#include <morpho/morpho.h>
#include <stdio.h>

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: consumer SCENE.json\n");
    return 2;
  }
  mo_error err;
  mo_scene *scene = NULL;
  mo_result *result = NULL;
  double area = 0.0;
  int st = mo_scene_load(argv[1], &scene, &err);
  if (st == MO_OK) st = mo_simulate_scene(scene, NULL, &result, &err);
  if (st == MO_OK) st = mo_result_metric(result, "swept_area_m2", &area, &err);
  if (st != MO_OK) {
    fprintf(stderr, "%s\n", err.msg);
    mo_scene_free(scene);
    return mo_status_is_input(st) ? 2 : 1;
  }
  printf("morpho %s: swept area %.12g\n", mo_version_string(), area);
  mo_result_free(result);
  mo_scene_free(scene);
  return 0;
}
