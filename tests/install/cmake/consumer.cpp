// consumer.cpp: morpho's C API from C++, through find_package(morpho).
//   consumer SCENE.json   prints "swept area <m^2>" of the scene
#include <morpho/morpho.h>

#include <cstdio>

int main(int argc, char **argv) {
  if (argc != 2) return 2;
  mo_error err;
  mo_scene *scene = nullptr;
  mo_result *result = nullptr;
  double area = 0.0;
  int st = mo_scene_load(argv[1], &scene, &err);
  if (st == MO_OK) st = mo_simulate_scene(scene, nullptr, &result, &err);
  if (st == MO_OK) st = mo_result_metric(result, "swept_area_m2", &area, &err);
  if (st != MO_OK) {
    std::fprintf(stderr, "%s\n", err.msg);
    mo_scene_free(scene);
    return 1;
  }
  std::printf("morpho %s: swept area %.12g\n", mo_version_string(), area);
  mo_result_free(result);
  mo_scene_free(scene);
  return 0;
}
