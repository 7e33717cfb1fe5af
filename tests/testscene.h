/*
 * testscene.h: scene helpers shared by the C tests (after testutil.h).
 */
#ifndef MORPHO_TESTSCENE_H
#define MORPHO_TESTSCENE_H

#include <stdlib.h>
#include <string.h>

#include "morpho/scene.h"

/* Whether the scene has a "simulate" block (mo_scene_set needs the parent). */
static int test_has_simulate(const mo_scene *sc) {
  size_t n = mo_scene_json(sc, NULL, 0);
  char *text = malloc(n + 1);
  if (!text) return 1;
  mo_scene_json(sc, text, n + 1);
  int has = strstr(text, "\"simulate\"") != NULL;
  free(text);
  return has;
}

#endif
